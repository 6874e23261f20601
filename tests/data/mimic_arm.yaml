name: mimic_arm
model: mimic_arm.urdf
spheres:
  - {frame: left, radius: 0.01}
  - {frame: right, radius: 0.01}
  - {frame: left_tip, radius: 0.01}
ellipsoids:
  - {frames: [left, left_tip], radius: 0.008}
  - {frames: [right, right_tip_frame], radius: 0.008}
contacts:
  - {frame: left_tip, offset: [0, 0, 0.02], radius: 0.01}
  - {frame: right_tip_frame, radius: 0.01}
palm: {frame: base, offset: [0, 0, 0.05], axes: [x, y, z], approach: z}
init:
  joints: {left_joint: 0.2}
spread_joints: []
