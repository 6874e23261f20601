# Point set fitted by `g4g robots fit barrett.xml` to the model's collision geometry.
# Schema: robots/README.md (installed as g4g_torch/robots/README.md). Check it with
# `g4g robots check THIS.yaml`; edit freely, the fit is a starting point.
name: barrett_fitted
model: ../../../../../robots/barrett/barrett.xml
base: base_link
spheres:                      # joint spheres at the hinges, one in each fingertip, round parts
  - {frame: base_link, offset: [0.0, 0.0, 0.021], radius: 0.0482}   # capsules
  - {frame: base_link, offset: [0.0, 0.01, 0.054], radius: 0.0137}   # capsules
  - {frame: base_link, offset: [0.0, -0.015, 0.054], radius: 0.0137}   # capsules
  - {frame: base_link, offset: [0.0, -0.04, 0.054], radius: 0.0137}   # capsules
  - {frame: base_link, offset: [0.0, -0.05, 0.0754], radius: 0.0172}   # capsules
  - {frame: base_link, offset: [-0.03612, -0.01917, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.01806, -0.01917, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.0, -0.01917, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.01806, -0.01917, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.03612, -0.01917, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.03612, -0.0115, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.01806, -0.0115, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.0, -0.0115, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.01806, -0.0115, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.03612, -0.0115, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.03612, -0.00383, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.01806, -0.00383, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.0, -0.00383, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.01806, -0.00383, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.03612, -0.00383, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.03612, 0.00383, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.01806, 0.00383, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.0, 0.00383, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.01806, 0.00383, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.03612, 0.00383, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.03612, 0.0115, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.01806, 0.0115, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.0, 0.0115, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.01806, 0.0115, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.03612, 0.0115, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.03612, 0.01917, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [-0.01806, 0.01917, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.0, 0.01917, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.01806, 0.01917, 0.072], radius: 0.0082}   # box
  - {frame: base_link, offset: [0.03612, 0.01917, 0.072], radius: 0.0082}   # box
  - {frame: finger_1_prox_link, offset: [-0.0515, 0.0, 0.012], radius: 0.0137}   # capsules
  - {frame: finger_1_prox_link, offset: [-0.029, 0.0, 0.012], radius: 0.0137}   # capsules
  - {frame: finger_1_prox_link, offset: [-0.0065, 0.0, 0.012], radius: 0.0137}   # capsules
  - {frame: finger_1_prox_link, offset: [-0.05, 0.0, 0.0339], radius: 0.0172}   # capsules
  - {frame: finger_1_med_link, offset: [-0.06994, 0.003, 0.0], radius: 0.0127}   # capsules
  - {frame: finger_1_med_link, offset: [-0.04662, 0.002, 0.0], radius: 0.0127}   # capsules
  - {frame: finger_1_med_link, offset: [-0.02331, 0.001, 0.0], radius: 0.0127}   # capsules
  - {frame: finger_1_dist_link, offset: [-0.0355, 0.031, 0.0], radius: 0.0112}   # capsules
  - {frame: finger_1_dist_link, offset: [-0.01775, 0.0155, 0.0], radius: 0.0112}   # capsules
  - {frame: finger_2_prox_link, offset: [-0.0515, 0.0, 0.012], radius: 0.0137}   # capsules
  - {frame: finger_2_prox_link, offset: [-0.029, 0.0, 0.012], radius: 0.0137}   # capsules
  - {frame: finger_2_prox_link, offset: [-0.0065, 0.0, 0.012], radius: 0.0137}   # capsules
  - {frame: finger_2_prox_link, offset: [-0.05, 0.0, 0.0339], radius: 0.0172}   # capsules
  - {frame: finger_2_med_link, offset: [-0.06992, 0.00341, 0.0], radius: 0.0127}   # capsules
  - {frame: finger_2_med_link, offset: [-0.04661, 0.00227, 0.0], radius: 0.0127}   # capsules
  - {frame: finger_2_med_link, offset: [-0.02331, 0.00114, 0.0], radius: 0.0127}   # capsules
  - {frame: finger_2_dist_link, offset: [-0.0355, 0.031, 0.0], radius: 0.0112}   # capsules
  - {frame: finger_2_dist_link, offset: [-0.01775, 0.0155, 0.0], radius: 0.0112}   # capsules
  - {frame: finger_3_med_link, offset: [-0.06994, 0.003, 0.0], radius: 0.0127}   # capsules
  - {frame: finger_3_med_link, offset: [-0.04662, 0.002, 0.0], radius: 0.0127}   # capsules
  - {frame: finger_3_med_link, offset: [-0.02331, 0.001, 0.0], radius: 0.0127}   # capsules
  - {frame: finger_3_dist_link, offset: [-0.0355, 0.031, 0.0], radius: 0.0112}   # capsules
  - {frame: finger_3_dist_link, offset: [-0.01775, 0.0155, 0.0], radius: 0.0112}   # capsules
ellipsoids:                   # enclosing each link's collision geometry (foci in the link frame)
  - {frames: [base_link, base_link], offsets: [[0.0, 0.01, 0.054], [0.0, -0.015, 0.054]], radius: 0.0137}   # capsules
  - {frames: [base_link, base_link], offsets: [[0.0, -0.015, 0.054], [0.0, -0.04, 0.054]], radius: 0.0137}   # capsules
  - {frames: [base_link, base_link], offsets: [[-0.03612, -0.01917, 0.072], [-0.01806, -0.01917, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.01806, -0.01917, 0.072], [0.0, -0.01917, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.0, -0.01917, 0.072], [0.01806, -0.01917, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.01806, -0.01917, 0.072], [0.03612, -0.01917, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.03612, -0.0115, 0.072], [-0.01806, -0.0115, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.01806, -0.0115, 0.072], [0.0, -0.0115, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.0, -0.0115, 0.072], [0.01806, -0.0115, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.01806, -0.0115, 0.072], [0.03612, -0.0115, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.03612, -0.00383, 0.072], [-0.01806, -0.00383, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.01806, -0.00383, 0.072], [0.0, -0.00383, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.0, -0.00383, 0.072], [0.01806, -0.00383, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.01806, -0.00383, 0.072], [0.03612, -0.00383, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.03612, 0.00383, 0.072], [-0.01806, 0.00383, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.01806, 0.00383, 0.072], [0.0, 0.00383, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.0, 0.00383, 0.072], [0.01806, 0.00383, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.01806, 0.00383, 0.072], [0.03612, 0.00383, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.03612, 0.0115, 0.072], [-0.01806, 0.0115, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.01806, 0.0115, 0.072], [0.0, 0.0115, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.0, 0.0115, 0.072], [0.01806, 0.0115, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.01806, 0.0115, 0.072], [0.03612, 0.0115, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.03612, 0.01917, 0.072], [-0.01806, 0.01917, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[-0.01806, 0.01917, 0.072], [0.0, 0.01917, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.0, 0.01917, 0.072], [0.01806, 0.01917, 0.072]], radius: 0.0082}   # box
  - {frames: [base_link, base_link], offsets: [[0.01806, 0.01917, 0.072], [0.03612, 0.01917, 0.072]], radius: 0.0082}   # box
  - {frames: [finger_1_prox_link, finger_1_prox_link], offsets: [[-0.0515, 0.0, 0.012], [-0.029, 0.0, 0.012]], radius: 0.0137}   # capsules
  - {frames: [finger_1_prox_link, finger_1_prox_link], offsets: [[-0.029, 0.0, 0.012], [-0.0065, 0.0, 0.012]], radius: 0.0137}   # capsules
  - {frames: [finger_1_med_link, finger_1_med_link], offsets: [[-0.06994, 0.003, 0.0], [-0.04662, 0.002, 0.0]], radius: 0.0127}   # capsules
  - {frames: [finger_1_med_link, finger_1_med_link], offsets: [[-0.04662, 0.002, 0.0], [-0.02331, 0.001, 0.0]], radius: 0.0127}   # capsules
  - {frames: [finger_1_med_link, finger_1_med_link], offsets: [[-0.02331, 0.001, 0.0], [0.0, 0.0, 0.0]], radius: 0.0127}   # capsules
  - {frames: [finger_1_dist_link, finger_1_dist_link], offsets: [[-0.0355, 0.031, 0.0], [-0.01775, 0.0155, 0.0]], radius: 0.0112}   # capsules
  - {frames: [finger_1_dist_link, finger_1_dist_link], offsets: [[-0.01775, 0.0155, 0.0], [0.0, 0.0, 0.0]], radius: 0.0112}   # capsules
  - {frames: [finger_2_prox_link, finger_2_prox_link], offsets: [[-0.0515, 0.0, 0.012], [-0.029, 0.0, 0.012]], radius: 0.0137}   # capsules
  - {frames: [finger_2_prox_link, finger_2_prox_link], offsets: [[-0.029, 0.0, 0.012], [-0.0065, 0.0, 0.012]], radius: 0.0137}   # capsules
  - {frames: [finger_2_med_link, finger_2_med_link], offsets: [[-0.06992, 0.00341, 0.0], [-0.04661, 0.00227, 0.0]], radius: 0.0127}   # capsules
  - {frames: [finger_2_med_link, finger_2_med_link], offsets: [[-0.04661, 0.00227, 0.0], [-0.02331, 0.00114, 0.0]], radius: 0.0127}   # capsules
  - {frames: [finger_2_med_link, finger_2_med_link], offsets: [[-0.02331, 0.00114, 0.0], [0.0, 0.0, 0.0]], radius: 0.0127}   # capsules
  - {frames: [finger_2_dist_link, finger_2_dist_link], offsets: [[-0.0355, 0.031, 0.0], [-0.01775, 0.0155, 0.0]], radius: 0.0112}   # capsules
  - {frames: [finger_2_dist_link, finger_2_dist_link], offsets: [[-0.01775, 0.0155, 0.0], [0.0, 0.0, 0.0]], radius: 0.0112}   # capsules
  - {frames: [finger_3_med_link, finger_3_med_link], offsets: [[-0.06994, 0.003, 0.0], [-0.04662, 0.002, 0.0]], radius: 0.0127}   # capsules
  - {frames: [finger_3_med_link, finger_3_med_link], offsets: [[-0.04662, 0.002, 0.0], [-0.02331, 0.001, 0.0]], radius: 0.0127}   # capsules
  - {frames: [finger_3_med_link, finger_3_med_link], offsets: [[-0.02331, 0.001, 0.0], [0.0, 0.0, 0.0]], radius: 0.0127}   # capsules
  - {frames: [finger_3_dist_link, finger_3_dist_link], offsets: [[-0.0355, 0.031, 0.0], [-0.01775, 0.0155, 0.0]], radius: 0.0112}   # capsules
  - {frames: [finger_3_dist_link, finger_3_dist_link], offsets: [[-0.01775, 0.0155, 0.0], [0.0, 0.0, 0.0]], radius: 0.0112}   # capsules
contacts:                     # just inside the fingertip pads and the palm face; r' reaches 1.8 mm beyond
  - {frame: finger_1_dist_link, offset: [-0.03032, 0.0317, 8.0e-05], radius: 0.0078}   # pad, 6.0 mm inside
  - {frame: finger_2_dist_link, offset: [-0.03053, 0.03186, 0.00028], radius: 0.0078}   # pad, 6.0 mm inside
  - {frame: finger_3_dist_link, offset: [-0.03013, 0.03154, 2.0e-05], radius: 0.0078}   # pad, 6.0 mm inside
  - {frame: base_link, offset: [0.00294, 0.00747, 0.074], radius: 0.0068}   # palm touch point
self_collision:                # nearby links whose primitives overlap at rest
  exclude: []
palm:
  frame: base_link
  offset: [-0.00018, 3.0e-05, 0.079]   # on the palm face, below the centre of the contacts at init
  axes: [x, y, z]   # across the palm, finger direction, palm normal on PCA 1, 2, 3
  approach: z   # palm normal, towards where the fingers curl (17 deg off)
init:
  joints: {finger_1_dist_joint: -0.157, finger_1_med_joint: -0.488, finger_2_dist_joint: -0.157, finger_2_med_joint: -0.488, finger_3_dist_joint: -0.157, finger_3_med_joint: -0.488}   # flexion joints a fifth of the way closed
  rotation_window: 3.14159265
  translation_window: 0.05
  standoff: 0.01
spread_joints: [finger_1_prox_joint, finger_2_prox_joint]   # spread and wrist joints: held by the simulated controller
