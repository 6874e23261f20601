# LEAP hand (right), 16 DoF: the paper's point set (Sec. III-C) and the initialisation data.
# Schema: robots/README.md. Frames are bodies or sites of leap.xml; offsets in metres in the frame's
# coordinates. Palm frame at the rest pose: fingers along +x, pads and palm face towards -z, thumb along +y.
# Point set: generated from the collision geoms of leap.xml and checked by
# g4g_torch/hand/envelope.py (tests/test_envelope.py). Each capsule is covered by spheres at its end
# points (and where a long capsule is split) and link ellipsoids between them, with foci at the
# segment end points; radius = capsule radius + margin, the segment lengths chosen so that the union
# never dips below the capsule. Each of a flat link's two parallel capsules is covered on its own.
# The fill box between the palm capsules is not covered on its own: the palm capsules' primitives
# meet 0.2 mm below its faces. Margins: palm 1.57 mm, distal links 1.0 mm, the rest 2.5 mm. So the
# envelope stands at most 2.5 mm outside the collision geometry on the grasping faces and covers all
# of it (within 2 mm; spheres contained in others and primitives whose removal leaves every sampled
# surface point as covered are left out).
name: leap
model: leap.xml
base: palm

spheres:
  # palm_row0
  - {frame: palm, offset: [-0.0765, 0.0015, -0.0115], radius: 0.02507}
  - {frame: palm, offset: [-0.0765, -0.03685, -0.0115], radius: 0.02507}
  - {frame: palm, offset: [-0.0765, -0.0752, -0.0115], radius: 0.02507}
  # palm_row1
  - {frame: palm, offset: [-0.0485, 0.0015, -0.0115], radius: 0.02507}
  - {frame: palm, offset: [-0.0485, -0.03685, -0.0115], radius: 0.02507}
  - {frame: palm, offset: [-0.0485, -0.0752, -0.0115], radius: 0.02507}
  # palm_row2
  - {frame: palm, offset: [-0.0205, 0.0015, -0.0115], radius: 0.02507}
  - {frame: palm, offset: [-0.0205, -0.03685, -0.0115], radius: 0.02507}
  - {frame: palm, offset: [-0.0205, -0.0752, -0.0115], radius: 0.02507}
  # geom4
  - {frame: if_bs, offset: [0.0008, 0.0381, 0.008], radius: 0.0135}
  - {frame: if_bs, offset: [0, 0, 0.008], radius: 0.0135}
  # geom6
  - {frame: if_bs, offset: [-0.0272, 0.0515, 0.0145], radius: 0.015}
  - {frame: if_bs, offset: [-0.0272, 0.0325, 0.0145], radius: 0.015}
  # geom7
  - {frame: if_px, offset: [0.015, 0.004, -0.013], radius: 0.014}
  # geom8
  - {frame: if_px, offset: [0.015, -0.004, -0.013], radius: 0.014}
  - {frame: if_px, offset: [0, -0.004, -0.013], radius: 0.014}
  # geom9
  - {frame: if_md, offset: [0, -0.0361, 0.0078], radius: 0.0135}
  # geom10
  - {frame: if_md, offset: [0, -0.0361, 0.0208], radius: 0.0135}
  # geom11
  - {frame: if_md, offset: [0.0125, -0.0349, 0.0143], radius: 0.0145}
  # geom12
  - {frame: if_ds, offset: [-0.0005, -0.0395, 0.0076], radius: 0.0115}
  - {frame: if_ds, offset: [-0.00025, -0.01975, 0.0076], radius: 0.0115}
  # geom13
  - {frame: if_ds, offset: [-0.0005, -0.0395, 0.0206], radius: 0.0115}
  - {frame: if_ds, offset: [-0.00025, -0.01975, 0.0206], radius: 0.0115}
  # geom14
  - {frame: mf_bs, offset: [0.0008, 0.0381, 0.008], radius: 0.0135}
  # geom16
  - {frame: mf_bs, offset: [-0.0272, 0.0516, 0.0145], radius: 0.015}
  - {frame: mf_bs, offset: [-0.0272, 0.0326, 0.0145], radius: 0.015}
  # geom17
  - {frame: mf_px, offset: [0.015, 0.004, -0.013], radius: 0.014}
  # geom18
  - {frame: mf_px, offset: [0.015, -0.004, -0.013], radius: 0.014}
  - {frame: mf_px, offset: [0, -0.004, -0.013], radius: 0.014}
  # geom19
  - {frame: mf_md, offset: [0, -0.0361, 0.0078], radius: 0.0135}
  # geom20
  - {frame: mf_md, offset: [0, -0.0361, 0.0208], radius: 0.0135}
  # geom21
  - {frame: mf_md, offset: [0.0125, -0.035, 0.0143], radius: 0.0145}
  # geom22
  - {frame: mf_ds, offset: [-0.0005, -0.0396, 0.0076], radius: 0.0115}
  - {frame: mf_ds, offset: [-0.00025, -0.0198, 0.0076], radius: 0.0115}
  # geom23
  - {frame: mf_ds, offset: [-0.0005, -0.0396, 0.0206], radius: 0.0115}
  - {frame: mf_ds, offset: [-0.00025, -0.0198, 0.0206], radius: 0.0115}
  # geom24
  - {frame: rf_bs, offset: [0.0008, 0.0381, 0.008], radius: 0.0135}
  # geom25
  - {frame: rf_bs, offset: [0, 0, 0.021], radius: 0.0135}
  # geom26
  - {frame: rf_bs, offset: [-0.0272, 0.05159, 0.0145], radius: 0.015}
  - {frame: rf_bs, offset: [-0.0272, 0.03259, 0.0145], radius: 0.015}
  # geom27
  - {frame: rf_px, offset: [0.015, 0.004, -0.013], radius: 0.014}
  # geom28
  - {frame: rf_px, offset: [0.015, -0.004, -0.013], radius: 0.014}
  - {frame: rf_px, offset: [0, -0.004, -0.013], radius: 0.014}
  # geom29
  - {frame: rf_md, offset: [0, -0.03609, 0.0078], radius: 0.0135}
  # geom30
  - {frame: rf_md, offset: [0, -0.03609, 0.0208], radius: 0.0135}
  # geom31
  - {frame: rf_md, offset: [0.0125, -0.03499, 0.0143], radius: 0.0145}
  # geom32
  - {frame: rf_ds, offset: [-0.0005, -0.0396, 0.0076], radius: 0.0115}
  - {frame: rf_ds, offset: [-0.00025, -0.0198, 0.0076], radius: 0.0115}
  # geom33
  - {frame: rf_ds, offset: [-0.0005, -0.0396, 0.0206], radius: 0.0115}
  - {frame: rf_ds, offset: [-0.00025, -0.0198, 0.0206], radius: 0.0115}
  # geom34
  - {frame: th_mp, offset: [-0.0141, 0.0002, -0.0112], radius: 0.015}
  # geom36
  - {frame: th_bs, offset: [0, -0.0064, -0.0104], radius: 0.013}
  # geom37
  - {frame: th_px, offset: [0, 0.0466, -0.0079], radius: 0.013}
  - {frame: th_px, offset: [0, 0.0233, -0.0079], radius: 0.013}
  # geom38
  - {frame: th_px, offset: [0, 0.0466, -0.0209], radius: 0.013}
  - {frame: th_px, offset: [0, 0.0233, -0.0209], radius: 0.013}
  # geom39
  - {frame: th_px, offset: [-0.0135, 0.0245, -0.0117], radius: 0.0075}
  - {frame: th_px, offset: [-0.0135, 0.0105, -0.0117], radius: 0.0075}
  # geom40
  - {frame: th_ds, offset: [0, -0.0517, -0.0091], radius: 0.0115}
  - {frame: th_ds, offset: [0, -0.03447, -0.0091], radius: 0.0115}
  - {frame: th_ds, offset: [0, -0.01723, -0.0091], radius: 0.0115}
  # geom41
  - {frame: th_ds, offset: [0, -0.0517, -0.0201], radius: 0.0115}
  - {frame: th_ds, offset: [0, -0.03447, -0.0201], radius: 0.0115}
  - {frame: th_ds, offset: [0, -0.01723, -0.0201], radius: 0.0115}
  # geom42
  - {frame: th_ds, offset: [0.0145, -0.0245, -0.0115], radius: 0.0055}
  - {frame: th_ds, offset: [0.0145, -0.0105, -0.0115], radius: 0.0055}
ellipsoids:
  # palm_row0
  - {frames: [palm, palm], offsets: [[-0.0765, 0.0015, -0.0115], [-0.0765, -0.03685, -0.0115]], radius: 0.02507}
  - {frames: [palm, palm], offsets: [[-0.0765, -0.03685, -0.0115], [-0.0765, -0.0752, -0.0115]], radius: 0.02507}
  # palm_row1
  - {frames: [palm, palm], offsets: [[-0.0485, 0.0015, -0.0115], [-0.0485, -0.03685, -0.0115]], radius: 0.02507}
  - {frames: [palm, palm], offsets: [[-0.0485, -0.03685, -0.0115], [-0.0485, -0.0752, -0.0115]], radius: 0.02507}
  # palm_row2
  - {frames: [palm, palm], offsets: [[-0.0205, 0.0015, -0.0115], [-0.0205, -0.03685, -0.0115]], radius: 0.02507}
  - {frames: [palm, palm], offsets: [[-0.0205, -0.03685, -0.0115], [-0.0205, -0.0752, -0.0115]], radius: 0.02507}
  # geom4
  - {frames: [if_bs, if_bs], offsets: [[0.0008, 0.0381, 0.008], [0, 0, 0.008]], radius: 0.0135}
  # geom5
  - {frames: [if_bs, if_bs], offsets: [[0.0008, 0.0381, 0.021], [0, 0, 0.021]], radius: 0.0135}
  # geom6
  - {frames: [if_bs, if_bs], offsets: [[-0.0272, 0.0515, 0.0145], [-0.0272, 0.0325, 0.0145]], radius: 0.015}
  # geom9
  - {frames: [if_md, if_md], offsets: [[0, -0.0361, 0.0078], [0, 0, 0.0078]], radius: 0.0135}
  # geom10
  - {frames: [if_md, if_md], offsets: [[0, -0.0361, 0.0208], [0, 0, 0.0208]], radius: 0.0135}
  # geom12
  - {frames: [if_ds, if_ds], offsets: [[-0.0005, -0.0395, 0.0076], [-0.00025, -0.01975, 0.0076]], radius: 0.0115}
  - {frames: [if_ds, if_ds], offsets: [[-0.00025, -0.01975, 0.0076], [0, 0, 0.0076]], radius: 0.0115}
  # geom13
  - {frames: [if_ds, if_ds], offsets: [[-0.0005, -0.0395, 0.0206], [-0.00025, -0.01975, 0.0206]], radius: 0.0115}
  - {frames: [if_ds, if_ds], offsets: [[-0.00025, -0.01975, 0.0206], [0, 0, 0.0206]], radius: 0.0115}
  # geom14
  - {frames: [mf_bs, mf_bs], offsets: [[0.0008, 0.0381, 0.008], [0, 0, 0.008]], radius: 0.0135}
  # geom15
  - {frames: [mf_bs, mf_bs], offsets: [[0.0008, 0.0381, 0.021], [0, 0, 0.021]], radius: 0.0135}
  # geom16
  - {frames: [mf_bs, mf_bs], offsets: [[-0.0272, 0.0516, 0.0145], [-0.0272, 0.0326, 0.0145]], radius: 0.015}
  # geom17
  - {frames: [mf_px, mf_px], offsets: [[0.015, 0.004, -0.013], [0, 0.004, -0.013]], radius: 0.014}
  # geom19
  - {frames: [mf_md, mf_md], offsets: [[0, -0.0361, 0.0078], [0, 0, 0.0078]], radius: 0.0135}
  # geom20
  - {frames: [mf_md, mf_md], offsets: [[0, -0.0361, 0.0208], [0, 0, 0.0208]], radius: 0.0135}
  # geom22
  - {frames: [mf_ds, mf_ds], offsets: [[-0.0005, -0.0396, 0.0076], [-0.00025, -0.0198, 0.0076]], radius: 0.0115}
  - {frames: [mf_ds, mf_ds], offsets: [[-0.00025, -0.0198, 0.0076], [0, 0, 0.0076]], radius: 0.0115}
  # geom23
  - {frames: [mf_ds, mf_ds], offsets: [[-0.0005, -0.0396, 0.0206], [-0.00025, -0.0198, 0.0206]], radius: 0.0115}
  - {frames: [mf_ds, mf_ds], offsets: [[-0.00025, -0.0198, 0.0206], [0, 0, 0.0206]], radius: 0.0115}
  # geom24
  - {frames: [rf_bs, rf_bs], offsets: [[0.0008, 0.0381, 0.008], [0, 0, 0.008]], radius: 0.0135}
  # geom25
  - {frames: [rf_bs, rf_bs], offsets: [[0.0008, 0.0381, 0.021], [0, 0, 0.021]], radius: 0.0135}
  # geom26
  - {frames: [rf_bs, rf_bs], offsets: [[-0.0272, 0.05159, 0.0145], [-0.0272, 0.03259, 0.0145]], radius: 0.015}
  # geom29
  - {frames: [rf_md, rf_md], offsets: [[0, -0.03609, 0.0078], [0, 0, 0.0078]], radius: 0.0135}
  # geom30
  - {frames: [rf_md, rf_md], offsets: [[0, -0.03609, 0.0208], [0, 0, 0.0208]], radius: 0.0135}
  # geom32
  - {frames: [rf_ds, rf_ds], offsets: [[-0.0005, -0.0396, 0.0076], [-0.00025, -0.0198, 0.0076]], radius: 0.0115}
  - {frames: [rf_ds, rf_ds], offsets: [[-0.00025, -0.0198, 0.0076], [0, 0, 0.0076]], radius: 0.0115}
  # geom33
  - {frames: [rf_ds, rf_ds], offsets: [[-0.0005, -0.0396, 0.0206], [-0.00025, -0.0198, 0.0206]], radius: 0.0115}
  - {frames: [rf_ds, rf_ds], offsets: [[-0.00025, -0.0198, 0.0206], [0, 0, 0.0206]], radius: 0.0115}
  # geom35
  - {frames: [th_bs, th_bs], offsets: [[0, 0.0066, -0.017], [0, 0.0066, -0.0104]], radius: 0.013}
  # geom36
  - {frames: [th_bs, th_bs], offsets: [[0, -0.0064, -0.017], [0, -0.0064, -0.0104]], radius: 0.013}
  # geom37
  - {frames: [th_px, th_px], offsets: [[0, 0.0466, -0.0079], [0, 0.0233, -0.0079]], radius: 0.013}
  - {frames: [th_px, th_px], offsets: [[0, 0.0233, -0.0079], [0, 0, -0.0079]], radius: 0.013}
  # geom38
  - {frames: [th_px, th_px], offsets: [[0, 0.0466, -0.0209], [0, 0.0233, -0.0209]], radius: 0.013}
  - {frames: [th_px, th_px], offsets: [[0, 0.0233, -0.0209], [0, 0, -0.0209]], radius: 0.013}
  # geom39
  - {frames: [th_px, th_px], offsets: [[-0.0135, 0.0245, -0.0117], [-0.0135, 0.0105, -0.0117]], radius: 0.0075}
  # geom40
  - {frames: [th_ds, th_ds], offsets: [[0, -0.0517, -0.0091], [0, -0.03447, -0.0091]], radius: 0.0115}
  - {frames: [th_ds, th_ds], offsets: [[0, -0.03447, -0.0091], [0, -0.01723, -0.0091]], radius: 0.0115}
  - {frames: [th_ds, th_ds], offsets: [[0, -0.01723, -0.0091], [0, 0, -0.0091]], radius: 0.0115}
  # geom41
  - {frames: [th_ds, th_ds], offsets: [[0, -0.0517, -0.0201], [0, -0.03447, -0.0201]], radius: 0.0115}
  - {frames: [th_ds, th_ds], offsets: [[0, -0.03447, -0.0201], [0, -0.01723, -0.0201]], radius: 0.0115}
  - {frames: [th_ds, th_ds], offsets: [[0, -0.01723, -0.0201], [0, 0, -0.0201]], radius: 0.0115}
  # geom42
  - {frames: [th_ds, th_ds], offsets: [[0.0145, -0.0245, -0.0115], [0.0145, -0.0105, -0.0115]], radius: 0.0055}
contacts:
  # fingertip centres moved 4 mm towards the pad, in the groove between the tip's two capsules;
  # r' (6.6 mm, thumb 7.1 mm) set so that a contact counts as touching up to 1.9 mm beyond the real
  # pad (<= 2 mm, tests/test_envelope.py); the distal links' margin is 1.0 mm
  - {frame: if_tip, offset: [-0.004, 0, 0], radius: 0.00656}
  - {frame: mf_tip, offset: [-0.004, 0, 0], radius: 0.00656}
  - {frame: rf_tip, offset: [-0.004, 0, 0], radius: 0.00656}
  - {frame: th_tip, offset: [-0.004, 0, 0], radius: 0.00711}
  # palm touch point (as the official code's palm/finger-base touch points): 5 mm inside the palm
  # face (the fill box's face, z = -0.0325), in the groove between palm capsules 1 and 2 (the
  # envelope lies 0.2 mm inside the face there); r' = 6.9 mm reaches 1.9 mm beyond the real face
  # and 2.1 mm beyond the envelope, so J also pulls the palm onto the object (a power grasp)
  - {frame: palm, offset: [-0.0345, -0.037, -0.0275], radius: 0.00690}
self_collision:
  exclude:
    - [palm, th_bs]   # the thumb's axial bracket lies against the palm by design
    - [palm, th_px]   # and so does its MCP motor
    - [palm, if_px]   # the proximal links start 2 cm from the palm's edge (the reference filters these too)
    - [palm, mf_px]
    - [palm, rf_px]
    - [if_bs, if_md]  # across the short (15 mm) proximal link: the knuckle motor and the medial link
    - [mf_bs, mf_md]
    - [rf_bs, rf_md]

palm:
  frame: palm
  offset: [0.01, -0.037, -0.0425]   # grasp centre: under the middle finger's knuckle, just off the palm face
  axes: [y, x, -z]             # across-palm on PCA 1, fingers on PCA 2, palm normal on PCA 3 (official R=[o2,o1,o3])
  approach: -z

init:
  joints: {if_mcp: 0.4, if_rot: 0.0, if_pip: 0.3, if_dip: 0.3,
           mf_mcp: 0.4, mf_rot: 0.0, mf_pip: 0.3, mf_dip: 0.3,
           rf_mcp: 0.4, rf_rot: 0.0, rf_pip: 0.3, rf_dip: 0.3,
           th_cmc: 1.3, th_axl: 0.0, th_mcp: 0.4, th_ipl: 0.3}
  rotation_window: 1.5708      # pi/2, as the official code re-sets it around the PCA initialisation
  translation_window: 0.05
  standoff: 0.01

spread_joints: [if_rot, mf_rot, rf_rot, th_axl]   # abduction joints; th_axl is D(R,O)'s leap joint "13"

reference:
  model: hands/leaphand/mjcf/right_hand.xml
  base: palm
  joints: {}
