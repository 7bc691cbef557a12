<?xml version="1.0"?>
<!-- A 6-DoF arm shaped like the HEBI A-2085-06 (X8-9 base, X8-16 shoulder, X8-9 elbow,
     three X5-4 wrist actuators, two 0.325 m tubes) with a simple parallel two-finger
     gripper. Geometry is primitives only; velocity limits follow the actuators' rated
     output speeds. Frames: z up at zero configuration; tool_tip lies between the finger
     pads, its z axis pointing away from the wrist. -->
<robot name="hebi_a2085">
  <material name="hebi_red"><color rgba="0.75 0.1 0.1 1"/></material>
  <material name="tube_grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="finger_black"><color rgba="0.1 0.1 0.1 1"/></material>

  <link name="base_link">
    <inertial><origin xyz="0 0 0.03"/><mass value="1.2"/>
      <inertia ixx="0.0018" iyy="0.0018" izz="0.0029" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.07" length="0.06"/></geometry><material name="tube_grey"/></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.07" length="0.06"/></geometry></collision>
  </link>

  <joint name="J1_base" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.06"/><axis xyz="0 0 1"/>
    <limit lower="-3.05" upper="3.05" effort="20" velocity="1.4"/>
  </joint>
  <link name="shoulder_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.7"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.0009" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="hebi_red"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
  </link>

  <joint name="J2_shoulder" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="38" velocity="0.9"/>
  </joint>
  <link name="upper_arm_link">
    <inertial><origin xyz="0 0 0.2"/><mass value="0.9"/>
      <inertia ixx="0.009" iyy="0.009" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.17"/><geometry><cylinder radius="0.025" length="0.26"/></geometry><material name="tube_grey"/></visual>
    <visual><origin xyz="0 0 0.325" rpy="1.5708 0 0"/><geometry><cylinder radius="0.045" length="0.09"/></geometry><material name="hebi_red"/></visual>
    <collision><origin xyz="0 0 0.17"/><geometry><cylinder radius="0.025" length="0.26"/></geometry></collision>
    <collision><origin xyz="0 0 0.325" rpy="1.5708 0 0"/><geometry><cylinder radius="0.045" length="0.09"/></geometry></collision>
  </link>

  <joint name="J3_elbow" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 0 0.325"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="20" velocity="1.4"/>
  </joint>
  <link name="forearm_link">
    <inertial><origin xyz="0 0 0.2"/><mass value="0.6"/>
      <inertia ixx="0.006" iyy="0.006" izz="0.0003" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.165"/><geometry><cylinder radius="0.025" length="0.23"/></geometry><material name="tube_grey"/></visual>
    <visual><origin xyz="0 0 0.325" rpy="1.5708 0 0"/><geometry><cylinder radius="0.035" length="0.07"/></geometry><material name="hebi_red"/></visual>
    <collision><origin xyz="0 0 0.165"/><geometry><cylinder radius="0.025" length="0.23"/></geometry></collision>
    <collision><origin xyz="0 0 0.325" rpy="1.5708 0 0"/><geometry><cylinder radius="0.035" length="0.07"/></geometry></collision>
  </link>

  <joint name="J4_wrist1" type="revolute">
    <parent link="forearm_link"/><child link="wrist1_link"/>
    <origin xyz="0 0 0.325"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="7" velocity="3.3"/>
  </joint>
  <link name="wrist1_link">
    <inertial><origin xyz="0 0 0.065"/><mass value="0.35"/>
      <inertia ixx="0.0003" iyy="0.0003" izz="0.0002" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.065"/><geometry><cylinder radius="0.03" length="0.07"/></geometry><material name="hebi_red"/></visual>
    <collision><origin xyz="0 0 0.065"/><geometry><cylinder radius="0.03" length="0.07"/></geometry></collision>
  </link>

  <joint name="J5_wrist2" type="revolute">
    <parent link="wrist1_link"/><child link="wrist2_link"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-3.05" upper="3.05" effort="7" velocity="3.3"/>
  </joint>
  <link name="wrist2_link">
    <inertial><origin xyz="0 0 0.06"/><mass value="0.35"/>
      <inertia ixx="0.0003" iyy="0.0003" izz="0.0002" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.06" rpy="1.5708 0 0"/><geometry><cylinder radius="0.035" length="0.07"/></geometry><material name="hebi_red"/></visual>
    <collision><origin xyz="0 0 0.06" rpy="1.5708 0 0"/><geometry><cylinder radius="0.035" length="0.07"/></geometry></collision>
  </link>

  <joint name="J6_wrist3" type="revolute">
    <parent link="wrist2_link"/><child link="gripper_link"/>
    <origin xyz="0 0 0.06"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="7" velocity="3.3"/>
  </joint>
  <link name="gripper_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.3"/>
      <inertia ixx="0.0004" iyy="0.0001" izz="0.0004" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><box size="0.05 0.12 0.03"/></geometry><material name="finger_black"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.05 0.12 0.03"/></geometry></collision>
  </link>

  <joint name="finger_left_joint" type="prismatic">
    <parent link="gripper_link"/><child link="finger_left"/>
    <origin xyz="0 0 0.065"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.035" effort="40" velocity="0.1"/>
  </joint>
  <link name="finger_left">
    <inertial><origin xyz="0 0.006 0.03"/><mass value="0.03"/>
      <inertia ixx="0.00001" iyy="0.00001" izz="0.000002" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0.006 0.03"/><geometry><box size="0.02 0.012 0.06"/></geometry><material name="finger_black"/></visual>
    <collision><origin xyz="0 0.006 0.03"/><geometry><box size="0.02 0.012 0.06"/></geometry></collision>
  </link>

  <joint name="finger_right_joint" type="prismatic">
    <parent link="gripper_link"/><child link="finger_right"/>
    <origin xyz="0 0 0.065"/><axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.035" effort="40" velocity="0.1"/>
  </joint>
  <link name="finger_right">
    <inertial><origin xyz="0 -0.006 0.03"/><mass value="0.03"/>
      <inertia ixx="0.00001" iyy="0.00001" izz="0.000002" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 -0.006 0.03"/><geometry><box size="0.02 0.012 0.06"/></geometry><material name="finger_black"/></visual>
    <collision><origin xyz="0 -0.006 0.03"/><geometry><box size="0.02 0.012 0.06"/></geometry></collision>
  </link>

  <joint name="tool_tip_joint" type="fixed">
    <parent link="gripper_link"/><child link="tool_tip"/>
    <origin xyz="0 0 0.11"/>
  </joint>
  <link name="tool_tip">
    <inertial><mass value="0.001"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>
