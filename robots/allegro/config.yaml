# Allegro hand (right), 16 DoF: the paper's point set (Sec. III-C) and the initialisation data.
# Schema: robots/README.md. Frames are bodies or sites of allegro.xml; offsets in metres in the frame's
# coordinates. Palm frame: x = palm normal (fingers close towards +x), z = finger direction, y = across.
# Radii follow the official code (joints and links 0.018, touch 0.021), adapted to the links: finger links
# Point set: generated from the collision geoms of allegro.xml and checked by
# g4g_torch/hand/envelope.py (tests/test_envelope.py). Each capsule is covered by spheres at its end
# points (and where a long capsule is split) and link ellipsoids between them, with foci at the
# segment end points; radius = capsule radius + margin, the segment lengths chosen so that the union
# never dips below the capsule. The fill boxes between the palm capsules are not covered on their
# own: the palm capsules' primitives meet 0.2 mm below their faces. Margins: palm 1.89 mm, distal
# links 1.0 mm, the rest 1.5 mm. So the envelope stands at most 1.9 mm outside the collision
# geometry on the grasping faces and covers all of it (within 2 mm; spheres contained in others and
# primitives whose removal leaves every sampled surface point as covered are left out).
name: allegro
model: allegro.xml
base: palm

spheres:
  # palm_row0
  - {frame: palm, offset: [-0.0091, 0.0361, -0.0204], radius: 0.02229}
  - {frame: palm, offset: [-0.0091, 0, -0.0204], radius: 0.02229}
  - {frame: palm, offset: [-0.0091, -0.0361, -0.0204], radius: 0.02229}
  # palm_row1
  - {frame: palm, offset: [-0.0091, 0.0361, -0.0475], radius: 0.02229}
  - {frame: palm, offset: [-0.0091, 0, -0.0475], radius: 0.02229}
  - {frame: palm, offset: [-0.0091, -0.0361, -0.0475], radius: 0.02229}
  # palm_row2
  - {frame: palm, offset: [-0.0091, -0.005, -0.0746], radius: 0.02229}
  - {frame: palm, offset: [-0.0091, -0.0361, -0.0746], radius: 0.02229}
  # geom5
  - {frame: ff_base, offset: [0, 0, 0.0164], radius: 0.015}
  # geom6
  - {frame: ff_proximal, offset: [0, 0, 0.054], radius: 0.014}
  - {frame: ff_proximal, offset: [0, 0, 0.027], radius: 0.014}
  # geom7
  - {frame: ff_medial, offset: [0, 0, 0.0384], radius: 0.014}
  - {frame: ff_medial, offset: [0, 0, 0.0192], radius: 0.014}
  # geom8
  - {frame: ff_distal, offset: [0, 0, 0.0267], radius: 0.013}
  - {frame: ff_distal, offset: [0, 0, 0.01335], radius: 0.013}
  # geom9
  - {frame: mf_base, offset: [0, 0, 0.0164], radius: 0.015}
  # geom10
  - {frame: mf_proximal, offset: [0, 0, 0.054], radius: 0.014}
  - {frame: mf_proximal, offset: [0, 0, 0.027], radius: 0.014}
  # geom11
  - {frame: mf_medial, offset: [0, 0, 0.0384], radius: 0.014}
  - {frame: mf_medial, offset: [0, 0, 0.0192], radius: 0.014}
  # geom12
  - {frame: mf_distal, offset: [0, 0, 0.0267], radius: 0.013}
  - {frame: mf_distal, offset: [0, 0, 0.01335], radius: 0.013}
  # geom13
  - {frame: rf_base, offset: [0, 0, 0.0164], radius: 0.015}
  # geom14
  - {frame: rf_proximal, offset: [0, 0, 0.054], radius: 0.014}
  - {frame: rf_proximal, offset: [0, 0, 0.027], radius: 0.014}
  # geom15
  - {frame: rf_medial, offset: [0, 0, 0.0384], radius: 0.014}
  - {frame: rf_medial, offset: [0, 0, 0.0192], radius: 0.014}
  # geom16
  - {frame: rf_distal, offset: [0, 0, 0.0267], radius: 0.013}
  - {frame: rf_distal, offset: [0, 0, 0.01335], radius: 0.013}
  # geom17
  - {frame: th_base, offset: [-0.019, 0.009, 0.024], radius: 0.0185}
  - {frame: th_base, offset: [-0.019, 0.009, 0.009], radius: 0.0185}
  # geom18
  - {frame: th_proximal, offset: [0, 0, 0.0177], radius: 0.014}
  - {frame: th_proximal, offset: [0, 0, 0], radius: 0.014}
  # geom19
  - {frame: th_medial, offset: [0, 0, 0.0514], radius: 0.014}
  - {frame: th_medial, offset: [0, 0, 0.0257], radius: 0.014}
  # geom20
  - {frame: th_distal, offset: [0, 0, 0.0423], radius: 0.013}
  - {frame: th_distal, offset: [0, 0, 0.02115], radius: 0.013}
ellipsoids:
  # palm_row0
  - {frames: [palm, palm], offsets: [[-0.0091, 0.0361, -0.0204], [-0.0091, 0, -0.0204]], radius: 0.02229}
  - {frames: [palm, palm], offsets: [[-0.0091, 0, -0.0204], [-0.0091, -0.0361, -0.0204]], radius: 0.02229}
  # palm_row1
  - {frames: [palm, palm], offsets: [[-0.0091, 0.0361, -0.0475], [-0.0091, 0, -0.0475]], radius: 0.02229}
  - {frames: [palm, palm], offsets: [[-0.0091, 0, -0.0475], [-0.0091, -0.0361, -0.0475]], radius: 0.02229}
  # palm_row2
  - {frames: [palm, palm], offsets: [[-0.0091, -0.005, -0.0746], [-0.0091, -0.0361, -0.0746]], radius: 0.02229}
  # geom6
  - {frames: [ff_proximal, ff_proximal], offsets: [[0, 0, 0.054], [0, 0, 0.027]], radius: 0.014}
  - {frames: [ff_proximal, ff_proximal], offsets: [[0, 0, 0.027], [0, 0, 0]], radius: 0.014}
  # geom7
  - {frames: [ff_medial, ff_medial], offsets: [[0, 0, 0.0384], [0, 0, 0.0192]], radius: 0.014}
  - {frames: [ff_medial, ff_medial], offsets: [[0, 0, 0.0192], [0, 0, 0]], radius: 0.014}
  # geom8
  - {frames: [ff_distal, ff_distal], offsets: [[0, 0, 0.0267], [0, 0, 0.01335]], radius: 0.013}
  - {frames: [ff_distal, ff_distal], offsets: [[0, 0, 0.01335], [0, 0, 0]], radius: 0.013}
  # geom10
  - {frames: [mf_proximal, mf_proximal], offsets: [[0, 0, 0.054], [0, 0, 0.027]], radius: 0.014}
  - {frames: [mf_proximal, mf_proximal], offsets: [[0, 0, 0.027], [0, 0, 0]], radius: 0.014}
  # geom11
  - {frames: [mf_medial, mf_medial], offsets: [[0, 0, 0.0384], [0, 0, 0.0192]], radius: 0.014}
  - {frames: [mf_medial, mf_medial], offsets: [[0, 0, 0.0192], [0, 0, 0]], radius: 0.014}
  # geom12
  - {frames: [mf_distal, mf_distal], offsets: [[0, 0, 0.0267], [0, 0, 0.01335]], radius: 0.013}
  - {frames: [mf_distal, mf_distal], offsets: [[0, 0, 0.01335], [0, 0, 0]], radius: 0.013}
  # geom14
  - {frames: [rf_proximal, rf_proximal], offsets: [[0, 0, 0.054], [0, 0, 0.027]], radius: 0.014}
  - {frames: [rf_proximal, rf_proximal], offsets: [[0, 0, 0.027], [0, 0, 0]], radius: 0.014}
  # geom15
  - {frames: [rf_medial, rf_medial], offsets: [[0, 0, 0.0384], [0, 0, 0.0192]], radius: 0.014}
  - {frames: [rf_medial, rf_medial], offsets: [[0, 0, 0.0192], [0, 0, 0]], radius: 0.014}
  # geom16
  - {frames: [rf_distal, rf_distal], offsets: [[0, 0, 0.0267], [0, 0, 0.01335]], radius: 0.013}
  - {frames: [rf_distal, rf_distal], offsets: [[0, 0, 0.01335], [0, 0, 0]], radius: 0.013}
  # geom18
  - {frames: [th_proximal, th_proximal], offsets: [[0, 0, 0.0177], [0, 0, 0]], radius: 0.014}
  # geom19
  - {frames: [th_medial, th_medial], offsets: [[0, 0, 0.0514], [0, 0, 0.0257]], radius: 0.014}
  - {frames: [th_medial, th_medial], offsets: [[0, 0, 0.0257], [0, 0, 0]], radius: 0.014}
  # geom20
  - {frames: [th_distal, th_distal], offsets: [[0, 0, 0.0423], [0, 0, 0.02115]], radius: 0.013}
  - {frames: [th_distal, th_distal], offsets: [[0, 0, 0.02115], [0, 0, 0]], radius: 0.013}
contacts:
  # fingertip centres moved 4 mm towards the pad (+x of the distal frame), 8 mm below the pad
  # surface; r' = 9.9 mm: a contact counts as touching up to 1.9 mm beyond the real pad (<= 2 mm,
  # tests/test_envelope.py), 0.9 mm beyond the envelope (the distal links' margin is 1.0 mm)
  - {frame: ff_tip, offset: [0.004, 0, 0], radius: 0.00990}
  - {frame: mf_tip, offset: [0.004, 0, 0], radius: 0.00990}
  - {frame: rf_tip, offset: [0.004, 0, 0], radius: 0.00990}
  - {frame: th_tip, offset: [0.004, 0, 0], radius: 0.00990}
  # palm touch point (as the official code's palm/finger-base touch points): 5 mm inside the palm
  # face, in the groove between palm capsules 0 and 1 (the fill box's face, where the envelope
  # lies 0.2 mm inside the face); r' = 6.9 mm reaches 1.9 mm beyond the real face and 2.1 mm
  # beyond the envelope, so J also pulls the palm onto the object (a power grasp)
  - {frame: palm, offset: [0.0038, 0, -0.03395], radius: 0.00690}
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
  # Player 1's L-BFGS iterations per AL step (GraspSolverCfg.p1.inner_iters left unset: al.inner_iters, 30).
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
