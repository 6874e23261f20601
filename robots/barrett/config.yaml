# Barrett BH8-282: the paper's point set for g4g_torch.
# Point set: generated from the collision geoms of barrett.xml and checked by
# g4g_torch/hand/envelope.py (tests/test_envelope.py). Each capsule is covered by spheres at its end
# points (and where a long capsule is split) and link ellipsoids between them, with foci at the
# segment end points; radius = capsule radius + margin, the segment lengths chosen so that the union
# never dips below the capsule. The palm plate (a box) is four rows of such capsules across its
# width, meeting 0.3 mm below its face. The motor housing is a sphere in barrett.xml, so it is a
# sphere here (2 mm larger); ellipsoids would leave that geom uncovered. Margins: palm plate 1.89
# mm, distal links 1.0 mm, the rest 1.5 mm. So the envelope stands at most 1.9 mm outside the
# collision geometry on the grasping faces and covers all of it (within 2 mm; spheres contained in
# others and primitives whose removal leaves every sampled surface point as covered are left out).
name: barrett
model: barrett.xml
base: base_link
spheres:
  # base_housing_c
  - {frame: base_link, offset: [0, 0, 0.021], radius: 0.0485}
  # base_spine_c
  - {frame: base_link, offset: [0, -0.04, 0.054], radius: 0.014}
  # base_plate_c
  - {frame: base_link, offset: [-0.03252, -0.01752, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [0, -0.01752, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [0.03252, -0.01752, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [-0.03252, -0.00584, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [0, -0.00584, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [0.03252, -0.00584, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [-0.03252, 0.00584, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [0, 0.00584, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [0.03252, 0.00584, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [-0.03252, 0.01752, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [0, 0.01752, 0.072], radius: 0.00889}
  - {frame: base_link, offset: [0.03252, 0.01752, 0.072], radius: 0.00889}
  # base_f3_housing_c
  - {frame: base_link, offset: [0, -0.05, 0.0754], radius: 0.0175}
  # finger_1_prox_arm_c
  - {frame: finger_1_prox_link, offset: [-0.0515, 0, 0.012], radius: 0.014}
  - {frame: finger_1_prox_link, offset: [-0.029, 0, 0.012], radius: 0.014}
  - {frame: finger_1_prox_link, offset: [-0.0065, 0, 0.012], radius: 0.014}
  # finger_1_prox_housing_c
  - {frame: finger_1_prox_link, offset: [-0.05, 0, 0.0339], radius: 0.0175}
  # finger_1_med_c
  - {frame: finger_1_med_link, offset: [-0.06994, 0.003, 0], radius: 0.013}
  - {frame: finger_1_med_link, offset: [-0.04662, 0.002, 0], radius: 0.013}
  - {frame: finger_1_med_link, offset: [-0.02331, 0.001, 0], radius: 0.013}
  # finger_1_dist_c
  - {frame: finger_1_dist_link, offset: [-0.0355, 0.031, 0], radius: 0.011}
  - {frame: finger_1_dist_link, offset: [-0.02367, 0.02067, 0], radius: 0.011}
  - {frame: finger_1_dist_link, offset: [-0.01183, 0.01033, 0], radius: 0.011}
  # finger_2_prox_arm_c
  - {frame: finger_2_prox_link, offset: [-0.0515, 0, 0.012], radius: 0.014}
  - {frame: finger_2_prox_link, offset: [-0.029, 0, 0.012], radius: 0.014}
  - {frame: finger_2_prox_link, offset: [-0.0065, 0, 0.012], radius: 0.014}
  # finger_2_prox_housing_c
  - {frame: finger_2_prox_link, offset: [-0.05, 0, 0.0339], radius: 0.0175}
  # finger_2_med_c
  - {frame: finger_2_med_link, offset: [-0.06992, 0.00341, 0], radius: 0.013}
  - {frame: finger_2_med_link, offset: [-0.04661, 0.00227, 0], radius: 0.013}
  - {frame: finger_2_med_link, offset: [-0.02331, 0.00114, 0], radius: 0.013}
  # finger_2_dist_c
  - {frame: finger_2_dist_link, offset: [-0.0355, 0.031, 0], radius: 0.011}
  - {frame: finger_2_dist_link, offset: [-0.02367, 0.02067, 0], radius: 0.011}
  - {frame: finger_2_dist_link, offset: [-0.01183, 0.01033, 0], radius: 0.011}
  # finger_3_med_c
  - {frame: finger_3_med_link, offset: [-0.06994, 0.003, 0], radius: 0.013}
  - {frame: finger_3_med_link, offset: [-0.04662, 0.002, 0], radius: 0.013}
  - {frame: finger_3_med_link, offset: [-0.02331, 0.001, 0], radius: 0.013}
  # finger_3_dist_c
  - {frame: finger_3_dist_link, offset: [-0.0355, 0.031, 0], radius: 0.011}
  - {frame: finger_3_dist_link, offset: [-0.02367, 0.02067, 0], radius: 0.011}
  - {frame: finger_3_dist_link, offset: [-0.01183, 0.01033, 0], radius: 0.011}
ellipsoids:
  # base_spine_c
  - {frames: [base_link, base_link], offsets: [[0, -0.015, 0.054], [0, -0.04, 0.054]], radius: 0.014}
  # base_plate_c
  - {frames: [base_link, base_link], offsets: [[-0.03252, -0.01752, 0.072], [0, -0.01752, 0.072]], radius: 0.00889}
  - {frames: [base_link, base_link], offsets: [[0, -0.01752, 0.072], [0.03252, -0.01752, 0.072]], radius: 0.00889}
  - {frames: [base_link, base_link], offsets: [[-0.03252, -0.00584, 0.072], [0, -0.00584, 0.072]], radius: 0.00889}
  - {frames: [base_link, base_link], offsets: [[0, -0.00584, 0.072], [0.03252, -0.00584, 0.072]], radius: 0.00889}
  - {frames: [base_link, base_link], offsets: [[-0.03252, 0.00584, 0.072], [0, 0.00584, 0.072]], radius: 0.00889}
  - {frames: [base_link, base_link], offsets: [[0, 0.00584, 0.072], [0.03252, 0.00584, 0.072]], radius: 0.00889}
  - {frames: [base_link, base_link], offsets: [[-0.03252, 0.01752, 0.072], [0, 0.01752, 0.072]], radius: 0.00889}
  - {frames: [base_link, base_link], offsets: [[0, 0.01752, 0.072], [0.03252, 0.01752, 0.072]], radius: 0.00889}
  # finger_1_prox_arm_c
  - {frames: [finger_1_prox_link, finger_1_prox_link], offsets: [[-0.0515, 0, 0.012], [-0.029, 0, 0.012]], radius: 0.014}
  - {frames: [finger_1_prox_link, finger_1_prox_link], offsets: [[-0.029, 0, 0.012], [-0.0065, 0, 0.012]], radius: 0.014}
  # finger_1_med_c
  - {frames: [finger_1_med_link, finger_1_med_link], offsets: [[-0.06994, 0.003, 0], [-0.04662, 0.002, 0]], radius: 0.013}
  - {frames: [finger_1_med_link, finger_1_med_link], offsets: [[-0.04662, 0.002, 0], [-0.02331, 0.001, 0]], radius: 0.013}
  - {frames: [finger_1_med_link, finger_1_med_link], offsets: [[-0.02331, 0.001, 0], [0, 0, 0]], radius: 0.013}
  # finger_1_dist_c
  - {frames: [finger_1_dist_link, finger_1_dist_link], offsets: [[-0.0355, 0.031, 0], [-0.02367, 0.02067, 0]], radius: 0.011}
  - {frames: [finger_1_dist_link, finger_1_dist_link], offsets: [[-0.02367, 0.02067, 0], [-0.01183, 0.01033, 0]], radius: 0.011}
  - {frames: [finger_1_dist_link, finger_1_dist_link], offsets: [[-0.01183, 0.01033, 0], [0, 0, 0]], radius: 0.011}
  # finger_2_prox_arm_c
  - {frames: [finger_2_prox_link, finger_2_prox_link], offsets: [[-0.0515, 0, 0.012], [-0.029, 0, 0.012]], radius: 0.014}
  - {frames: [finger_2_prox_link, finger_2_prox_link], offsets: [[-0.029, 0, 0.012], [-0.0065, 0, 0.012]], radius: 0.014}
  # finger_2_med_c
  - {frames: [finger_2_med_link, finger_2_med_link], offsets: [[-0.06992, 0.00341, 0], [-0.04661, 0.00227, 0]], radius: 0.013}
  - {frames: [finger_2_med_link, finger_2_med_link], offsets: [[-0.04661, 0.00227, 0], [-0.02331, 0.00114, 0]], radius: 0.013}
  - {frames: [finger_2_med_link, finger_2_med_link], offsets: [[-0.02331, 0.00114, 0], [0, 0, 0]], radius: 0.013}
  # finger_2_dist_c
  - {frames: [finger_2_dist_link, finger_2_dist_link], offsets: [[-0.0355, 0.031, 0], [-0.02367, 0.02067, 0]], radius: 0.011}
  - {frames: [finger_2_dist_link, finger_2_dist_link], offsets: [[-0.02367, 0.02067, 0], [-0.01183, 0.01033, 0]], radius: 0.011}
  - {frames: [finger_2_dist_link, finger_2_dist_link], offsets: [[-0.01183, 0.01033, 0], [0, 0, 0]], radius: 0.011}
  # finger_3_med_c
  - {frames: [finger_3_med_link, finger_3_med_link], offsets: [[-0.06994, 0.003, 0], [-0.04662, 0.002, 0]], radius: 0.013}
  - {frames: [finger_3_med_link, finger_3_med_link], offsets: [[-0.04662, 0.002, 0], [-0.02331, 0.001, 0]], radius: 0.013}
  - {frames: [finger_3_med_link, finger_3_med_link], offsets: [[-0.02331, 0.001, 0], [0, 0, 0]], radius: 0.013}
  # finger_3_dist_c
  - {frames: [finger_3_dist_link, finger_3_dist_link], offsets: [[-0.0355, 0.031, 0], [-0.02367, 0.02067, 0]], radius: 0.011}
  - {frames: [finger_3_dist_link, finger_3_dist_link], offsets: [[-0.02367, 0.02067, 0], [-0.01183, 0.01033, 0]], radius: 0.011}
  - {frames: [finger_3_dist_link, finger_3_dist_link], offsets: [[-0.01183, 0.01033, 0], [0, 0, 0]], radius: 0.011}
contacts:                     # in the fingertip pads (inner side of the distal curl), 8 mm below
                              # the pad surface; r' = 9.9 mm: touching up to 1.9 mm beyond the real
                              # pad (<= 2 mm, tests/test_envelope.py), 0.9 mm beyond the envelope
  - {frame: finger_1_tip, offset: [0.004328, -0.001125, 0], radius: 0.00990}
  - {frame: finger_2_tip, offset: [0.004328, -0.001125, 0], radius: 0.00990}
  - {frame: finger_3_tip, offset: [0.004328, -0.001125, 0], radius: 0.00990}
  # palm touch point (as the official code's palm/finger-base touch points): 5 mm inside the palm
  # face (z = 0.079), in the groove between the plate's middle rows of primitives (the envelope lies
  # 0.3 mm inside the face there); r' = 6.9 mm reaches 1.9 mm beyond the real face and 2.2 mm
  # beyond the envelope, so J also pulls the palm onto the object (a power grasp)
  - {frame: base_link, offset: [0, 0, 0.074], radius: 0.00690}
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
