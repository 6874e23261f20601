# Allegro hand (right), 16 DoF: the paper's point set (Sec. III-C) and the initialisation data.
# Schema: robots/README.md. Frames are bodies or sites of allegro.xml; offsets in metres in the frame's
# coordinates. Palm frame: x = palm normal (fingers close towards +x), z = finger direction, y = across.
# Radii follow the official code (joints and links 0.018, touch 0.021), adapted to the links: finger links
# are 19.6 x 27 mm (capsules of 12.5 mm), so joint spheres are 17 mm and link ellipsoids 15 mm.
name: allegro
model: allegro.xml
base: palm

spheres:
  # palm: one sphere at each end of the three palm capsules
  - {frame: palm, offset: [-0.0091, -0.0361, -0.0204], radius: 0.025}
  - {frame: palm, offset: [-0.0091, 0.0361, -0.0204], radius: 0.025}
  - {frame: palm, offset: [-0.0091, -0.0361, -0.0475], radius: 0.025}
  - {frame: palm, offset: [-0.0091, 0.0361, -0.0475], radius: 0.025}
  - {frame: palm, offset: [-0.0091, -0.0361, -0.0746], radius: 0.025}
  - {frame: palm, offset: [-0.0091, -0.005, -0.0746], radius: 0.025}
  # ff: knuckle (on the abduction axis), PIP, DIP, fingertip centre
  - {frame: ff_base, offset: [0, 0, 0.0164], radius: 0.017}
  - {frame: ff_medial, radius: 0.017}
  - {frame: ff_distal, radius: 0.017}
  - {frame: ff_tip, radius: 0.015}
  # mf: knuckle (on the abduction axis), PIP, DIP, fingertip centre
  - {frame: mf_base, offset: [0, 0, 0.0164], radius: 0.017}
  - {frame: mf_medial, radius: 0.017}
  - {frame: mf_distal, radius: 0.017}
  - {frame: mf_tip, radius: 0.015}
  # rf: knuckle (on the abduction axis), PIP, DIP, fingertip centre
  - {frame: rf_base, offset: [0, 0, 0.0164], radius: 0.017}
  - {frame: rf_medial, radius: 0.017}
  - {frame: rf_distal, radius: 0.017}
  - {frame: rf_tip, radius: 0.015}
  # thumb: metacarpal block (two), MCP, PIP, DIP, tip centre
  - {frame: th_base, offset: [-0.019, 0.009, 0.009], radius: 0.0195}
  - {frame: th_base, offset: [-0.019, 0.009, 0.024], radius: 0.0195}
  - {frame: th_proximal, radius: 0.017}
  - {frame: th_medial, radius: 0.017}
  - {frame: th_distal, radius: 0.017}
  - {frame: th_tip, radius: 0.015}

ellipsoids:
  # palm capsules
  - {frames: [palm, palm], offsets: [[-0.0091, -0.0361, -0.0204], [-0.0091, 0.0361, -0.0204]], radius: 0.025}
  - {frames: [palm, palm], offsets: [[-0.0091, -0.0361, -0.0475], [-0.0091, 0.0361, -0.0475]], radius: 0.025}
  - {frames: [palm, palm], offsets: [[-0.0091, -0.0361, -0.0746], [-0.0091, -0.005, -0.0746]], radius: 0.025}
  # ff: proximal, medial, distal links
  - {frames: [ff_proximal, ff_medial], radius: 0.015}
  - {frames: [ff_medial, ff_distal], radius: 0.015}
  - {frames: [ff_distal, ff_tip], radius: 0.015}
  # mf: proximal, medial, distal links
  - {frames: [mf_proximal, mf_medial], radius: 0.015}
  - {frames: [mf_medial, mf_distal], radius: 0.015}
  - {frames: [mf_distal, mf_tip], radius: 0.015}
  # rf: proximal, medial, distal links
  - {frames: [rf_proximal, rf_medial], radius: 0.015}
  - {frames: [rf_medial, rf_distal], radius: 0.015}
  - {frames: [rf_distal, rf_tip], radius: 0.015}
  # thumb: medial and distal links (the short proximal link is covered by its two end spheres)
  - {frames: [th_medial, th_distal], radius: 0.015}
  - {frames: [th_distal, th_tip], radius: 0.015}

contacts:
  # fingertip centres moved 4 mm towards the pad (+x of the distal frame); r' reaches 3 mm
  # beyond the tip sphere's pad surface (the official code's touch radius reaches 3 mm beyond its
  # joint sphere)
  - {frame: ff_tip, offset: [0.004, 0, 0], radius: 0.014}
  - {frame: mf_tip, offset: [0.004, 0, 0], radius: 0.014}
  - {frame: rf_tip, offset: [0.004, 0, 0], radius: 0.014}
  - {frame: th_tip, offset: [0.004, 0, 0], radius: 0.014}
  # palm touch point (as the official code's palm/finger-base touch points): 5 mm inside the palm
  # face, r' reaches 3 mm beyond it, so J also pulls the palm onto the object (a power grasp)
  - {frame: palm, offset: [0.0109, 0, -0.0475], radius: 0.008}

self_collision:
  exclude:
    - [palm, th_proximal]   # the thumb's proximal joint sits against the palm's side by design
    - [th_base, th_medial]  # across the short (17.7 mm) thumb proximal link

palm:
  frame: palm
  offset: [0.02, 0, 0.03]      # grasp centre: in front of the finger roots, level with the proximal links
  axes: [y, z, x]              # across-palm on PCA 1, fingers on PCA 2, palm normal on PCA 3 (official R=[o3,o1,o2])
  approach: x

init:
  joints: {ffj0: 0.0, ffj1: 0.3, ffj2: 0.3, ffj3: 0.3,
           mfj0: 0.0, mfj1: 0.3, mfj2: 0.3, mfj3: 0.3,
           rfj0: 0.0, rfj1: 0.3, rfj2: 0.3, rfj3: 0.3,
           thj0: 1.2, thj1: 0.3, thj2: 0.3, thj3: 0.3}
  rotation_window: 0.2618      # pi/12, as the official code re-sets it around the PCA initialisation
  translation_window: 0.05
  standoff: 0.01

spread_joints: [ffj0, mfj0, rfj0, thj1]   # D(R,O) controller skips joints 0.0, 4.0, 8.0, 13.0

solver:
  # Player 1's L-BFGS iterations per AL step (GraspSolverCfg.p1_inner_iters left unset: 30).
  # Measured at commit 15c9398 (experiments/game_report.py, 6 built-in objects x 16 grasps, seeds 500 and 600, 32-start
  # certificate; experiments/pool_reports.py, both since replaced by experiments/compare.py): the median normalised escape 1.955 -> 1.743, 90 %
  # interval of the difference (-0.276, -0.015) over the 12 solves (g4g bench: 56 -> 41 of 768 games
  # 'infeasible'; its time per grasp changed by less than the VM's drift). On
  # ShadowHand 20 iterations lost escape (+0.084) and on Barrett the change was within the noise,
  # so only Allegro sets it (docs/departures.md).
  p1_inner_iters: 20

reference:
  model: hands/allegro/mjcf/right_hand.xml
  base: palm
  joints: {}
