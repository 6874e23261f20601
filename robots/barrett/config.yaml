# Barrett BH8-282: the paper's point set for g4g_torch.
# Spheres sit at the flexion joints and fingertip sites, ellipsoids span the links; the base
# (motor housing, spine, palm plate) and the spread brackets carry their own primitives.
# Radii follow the official code (joint 0.020, touch 0.023), adapted to the link sizes.
name: barrett
model: barrett.xml
base: base_link
spheres:
  - {frame: base_link, offset: [0, 0, 0.021], radius: 0.049}
  - {frame: finger_1_prox_link, offset: [-0.05, 0, 0.0339], radius: 0.018}
  - {frame: finger_1_dist_link, offset: [0, 0, 0], radius: 0.015}
  - {frame: finger_1_tip, offset: [0, 0, 0], radius: 0.0128}
  - {frame: finger_2_prox_link, offset: [-0.05, 0, 0.0339], radius: 0.018}
  - {frame: finger_2_dist_link, offset: [0, 0, 0], radius: 0.015}
  - {frame: finger_2_tip, offset: [0, 0, 0], radius: 0.0128}
  - {frame: finger_3_med_link, offset: [0, 0, 0], radius: 0.018}
  - {frame: finger_3_dist_link, offset: [0, 0, 0], radius: 0.015}
  - {frame: finger_3_tip, offset: [0, 0, 0], radius: 0.0128}
ellipsoids:
  - {frames: [base_link, base_link], offsets: [[0, -0.0513, 0.054], [0, 0.0213, 0.054]], radius: 0.0178}
  - {frames: [base_link, base_link], offsets: [[-0.0475, -0.01725, 0.0705], [0.0475, -0.01725, 0.0705]], radius: 0.0135}
  - {frames: [base_link, base_link], offsets: [[-0.0475, -0.00575, 0.0705], [0.0475, -0.00575, 0.0705]], radius: 0.0135}
  - {frames: [base_link, base_link], offsets: [[-0.0475, 0.00575, 0.0705], [0.0475, 0.00575, 0.0705]], radius: 0.0135}
  - {frames: [base_link, base_link], offsets: [[-0.0475, 0.01725, 0.0705], [0.0475, 0.01725, 0.0705]], radius: 0.0135}
  - {frames: [finger_1_prox_link, finger_1_prox_link], offsets: [[0.0048, 0, 0.012], [-0.0628, 0, 0.012]], radius: 0.0173}
  - {frames: [finger_1_med_link, finger_1_dist_link], radius: 0.015}
  - {frames: [finger_1_dist_link, finger_1_tip], radius: 0.0125}
  - {frames: [finger_2_prox_link, finger_2_prox_link], offsets: [[0.0048, 0, 0.012], [-0.0628, 0, 0.012]], radius: 0.0173}
  - {frames: [finger_2_med_link, finger_2_dist_link], radius: 0.015}
  - {frames: [finger_2_dist_link, finger_2_tip], radius: 0.0125}
  - {frames: [finger_3_med_link, finger_3_dist_link], radius: 0.015}
  - {frames: [finger_3_dist_link, finger_3_tip], radius: 0.0125}
contacts:                     # in the fingertip pads (inner side of the distal curl); r' reaches
                              # 3 mm beyond the pad (the official code's touch radius reaches 3 mm
                              # beyond its joint sphere)
  - {frame: finger_1_tip, offset: [0.004328, -0.001125, 0], radius: 0.0115}
  - {frame: finger_2_tip, offset: [0.004328, -0.001125, 0], radius: 0.0115}
  - {frame: finger_3_tip, offset: [0.004328, -0.001125, 0], radius: 0.0115}
  # palm touch point (as the official code's palm/finger-base touch points): 5 mm inside the palm
  # face, r' reaches 3 mm beyond it, so J also pulls the palm onto the object (a power grasp)
  - {frame: base_link, offset: [0, 0, 0.0777], radius: 0.008}
palm:
  frame: base_link
  offset: [0, 0, 0.079]         # centre of the palm face
  axes: [x, y, z]               # F1/F2 side-by-side axis on PCA 1, F1/F2-vs-F3 closing axis on PCA 2, palm normal on PCA 3
  approach: z                   # the palm faces +z; the fingers close towards it
init:
  joints: {finger_1_prox_joint: -0.4, finger_2_prox_joint: 0.4, finger_1_med_joint: -1, finger_2_med_joint: -1, finger_3_med_joint: -1, finger_1_dist_joint: -0.4, finger_2_dist_joint: -0.4, finger_3_dist_joint: -0.4}
  rotation_window: 3.14159265
  translation_window: 0.05
  standoff: 0.01
spread_joints: [finger_1_prox_joint, finger_2_prox_joint]
reference:
  model: hands/barrett/mjcf/bhand_from_dexurdf_generated.xml
  base: base_link
  joints: {}
