<?xml version="1.0"?>
<!-- A two-finger toy gripper with a mimic joint, for tests. -->
<robot name="mimic_arm">
  <link name="base"/>
  <link name="left"><inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="left_tip"><inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="right"><inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="right_tip_frame"/>
  <joint name="left_joint" type="revolute">
    <parent link="base"/><child link="left"/><origin xyz="0.03 0 0.05" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="1.2" effort="1" velocity="1"/>
  </joint>
  <joint name="left_tip_joint" type="revolute">
    <parent link="left"/><child link="left_tip"/><origin xyz="0 0 0.05" rpy="0 0.1 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="right_joint" type="revolute">
    <parent link="base"/><child link="right"/><origin xyz="-0.03 0 0.05" rpy="0 0 3.14159265"/><axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="0.5" effort="1" velocity="1"/>
    <mimic joint="left_joint" multiplier="-1.0" offset="0.05"/>
  </joint>
  <joint name="right_tip_fixed" type="fixed">
    <parent link="right"/><child link="right_tip_frame"/><origin xyz="0 0 0.06"/>
  </joint>
</robot>
