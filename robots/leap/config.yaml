# LEAP hand (right), 16 DoF: the paper's point set (Sec. III-C) and the initialisation data.
# Schema: robots/README.md. Frames are bodies or sites of leap.xml; offsets in metres in the frame's
# coordinates. Palm frame at the rest pose: fingers along +x, pads and palm face towards -z, thumb along +y.
# Radii follow the official code (joints and links 0.019, touch 0.022, palm 0.015), adapted to the links:
# the fingers are 35 mm wide and 21 mm thick (pairs of 10.5-11 mm capsules), so joint spheres are 20 mm and
# link ellipsoids 19.5 mm; the palm is 47 mm thick (three 23.5 mm capsules), so its spheres are 27 mm.
name: leap
model: leap.xml
base: palm

spheres:
  # palm: one sphere at each end of the three palm capsules (palm coordinates)
  - {frame: palm, offset: [-0.0765, -0.0752, -0.0115], radius: 0.0275}
  - {frame: palm, offset: [-0.0765, 0.0015, -0.0115], radius: 0.0275}
  - {frame: palm, offset: [-0.0485, -0.0752, -0.0115], radius: 0.0275}
  - {frame: palm, offset: [-0.0485, 0.0015, -0.0115], radius: 0.0275}
  - {frame: palm, offset: [-0.0205, -0.0752, -0.0115], radius: 0.0275}
  - {frame: palm, offset: [-0.0205, 0.0015, -0.0115], radius: 0.0275}
  # if: MCP, abduction motor, abduction axis, PIP, DIP motor (also covers the DIP), tip centre
  - {frame: if_bs, offset: [0, 0, 0.0145], radius: 0.02}
  - {frame: if_bs, offset: [-0.0272, 0.042, 0.0145], radius: 0.0225}
  - {frame: if_px, offset: [0, 0, -0.013], radius: 0.02}
  - {frame: if_md, offset: [0, 0, 0.0143], radius: 0.02}
  - {frame: if_md, offset: [0.0075, -0.0349, 0.0143], radius: 0.0215}
  - {frame: if_tip, radius: 0.0195}
  # mf: MCP, abduction motor, abduction axis, PIP, DIP motor (also covers the DIP), tip centre
  - {frame: mf_bs, offset: [0, 0, 0.0145], radius: 0.02}
  - {frame: mf_bs, offset: [-0.0272, 0.0421, 0.0145], radius: 0.0225}
  - {frame: mf_px, offset: [0, 0, -0.013], radius: 0.02}
  - {frame: mf_md, offset: [0, 0, 0.0143], radius: 0.02}
  - {frame: mf_md, offset: [0.0075, -0.035, 0.0143], radius: 0.0215}
  - {frame: mf_tip, radius: 0.0195}
  # rf: MCP, abduction motor, abduction axis, PIP, DIP motor (also covers the DIP), tip centre
  - {frame: rf_bs, offset: [0, 0, 0.0145], radius: 0.02}
  - {frame: rf_bs, offset: [-0.0272, 0.04209, 0.0145], radius: 0.0225}
  - {frame: rf_px, offset: [0, 0, -0.013], radius: 0.02}
  - {frame: rf_md, offset: [0, 0, 0.0143], radius: 0.02}
  - {frame: rf_md, offset: [0.0075, -0.03499, 0.0143], radius: 0.0215}
  - {frame: rf_tip, radius: 0.0195}
  # thumb: CMC block, MCP (also covers the axial bracket), IP, tip centre
  - {frame: th_mp, offset: [-0.0076, 0.0002, -0.0112], radius: 0.021}
  - {frame: th_bs, offset: [0, 0.0001, -0.017], radius: 0.02}
  - {frame: th_px, offset: [0, 0.0466, -0.0144], radius: 0.02}
  - {frame: th_tip, radius: 0.0195}

ellipsoids:
  # palm capsules
  - {frames: [palm, palm], offsets: [[-0.0765, -0.0752, -0.0115], [-0.0765, 0.0015, -0.0115]], radius: 0.0275}
  - {frames: [palm, palm], offsets: [[-0.0485, -0.0752, -0.0115], [-0.0485, 0.0015, -0.0115]], radius: 0.0275}
  - {frames: [palm, palm], offsets: [[-0.0205, -0.0752, -0.0115], [-0.0205, 0.0015, -0.0115]], radius: 0.0275}
  # if: MCP bracket, medial link, distal link
  - {frames: [if_bs, if_px], offsets: [[0, 0, 0.0145], [0, 0, -0.013]], radius: 0.0195}
  - {frames: [if_md, if_ds], offsets: [[0, 0, 0.0143], [0, 0, 0.0141]], radius: 0.0195}
  - {frames: [if_ds, if_tip], offsets: [[0, 0, 0.0141], [0, 0, 0]], radius: 0.0195}
  # mf: MCP bracket, medial link, distal link
  - {frames: [mf_bs, mf_px], offsets: [[0, 0, 0.0145], [0, 0, -0.013]], radius: 0.0195}
  - {frames: [mf_md, mf_ds], offsets: [[0, 0, 0.0143], [0, 0, 0.0141]], radius: 0.0195}
  - {frames: [mf_ds, mf_tip], offsets: [[0, 0, 0.0141], [0, 0, 0]], radius: 0.0195}
  # rf: MCP bracket, medial link, distal link
  - {frames: [rf_bs, rf_px], offsets: [[0, 0, 0.0145], [0, 0, -0.013]], radius: 0.0195}
  - {frames: [rf_md, rf_ds], offsets: [[0, 0, 0.0143], [0, 0, 0.0141]], radius: 0.0195}
  - {frames: [rf_ds, rf_tip], offsets: [[0, 0, 0.0141], [0, 0, 0]], radius: 0.0195}
  # thumb: proximal link, distal link
  - {frames: [th_px, th_ds], offsets: [[0, 0, -0.0144], [0, 0, -0.0146]], radius: 0.0195}
  - {frames: [th_ds, th_tip], offsets: [[0, 0, -0.0146], [0, 0, 0]], radius: 0.0195}

contacts:
  # fingertip centres moved 4 mm towards the pad; r' reaches 3 mm beyond the tip sphere's pad
  # surface (as the official code's touch radius reaches 3 mm beyond its joint sphere)
  - {frame: if_tip, offset: [-0.004, 0, 0], radius: 0.0185}
  - {frame: mf_tip, offset: [-0.004, 0, 0], radius: 0.0185}
  - {frame: rf_tip, offset: [-0.004, 0, 0], radius: 0.0185}
  - {frame: th_tip, offset: [-0.004, 0, 0], radius: 0.0185}
  # palm touch point (as the official code's palm/finger-base touch points): 5 mm inside the palm
  # face, r' reaches 3 mm beyond it, so J also pulls the palm onto the object (a power grasp)
  - {frame: palm, offset: [-0.035, -0.037, -0.0304], radius: 0.008}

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
