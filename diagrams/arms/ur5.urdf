<?xml version="1.0"?>
<!-- UR5 (CB3), written by scripts/dh_to_urdf.py from published parameters:
     kinematics, masses and centres of mass: Universal Robots, "DH Parameters for calculations
     of kinematics and dynamics" (universal-robots.com, UR5 row);
     inertia tensors (cylinder approximations) and joint limits: Universal Robots'
     Universal_Robots_ROS2_Description, config/ur5/physical_parameters.yaml and joint_limits.yaml.
     Link i is DH frame i-1 turned by q_i (standard DH); tool0 is DH frame 6 (the flange).
     The mesh references are placeholders: blocksim ignores visual geometry. -->
<robot name="ur5">
  <link name="base_link"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="150.0" velocity="3.14159265359"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0.0 -0.00193 0.063549" rpy="1.570796326795 0.0 0.0"/>
      <mass value="3.7"/>
      <inertia ixx="0.014972358333" ixy="0.0" ixz="0.0" iyy="0.014972358333" iyz="0.0" izz="0.01040625"/>
    </inertial>
    <visual><geometry><mesh filename="package://not_used/shoulder_link.dae"/></geometry></visual>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0.0 0.0 0.089159" rpy="1.570796326795 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="150.0" velocity="3.14159265359"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0.0 0.11336" rpy="0.0 1.570796326795 0.0"/>
      <mass value="8.393"/>
      <inertia ixx="0.133885835417" ixy="0.0" ixz="0.0" iyy="0.133885835417" iyz="0.0" izz="0.0151074"/>
    </inertial>
    <visual><geometry><mesh filename="package://not_used/upper_arm_link.dae"/></geometry></visual>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265359" upper="3.14159265359" effort="150.0" velocity="3.14159265359"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.24225 0.0 0.0265" rpy="0.0 1.570796326795 0.0"/>
      <mass value="2.33"/>
      <inertia ixx="0.031216803516" ixy="0.0" ixz="0.0" iyy="0.031216803516" iyz="0.0" izz="0.004095"/>
    </inertial>
    <visual><geometry><mesh filename="package://not_used/forearm_link.dae"/></geometry></visual>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28.0" velocity="3.14159265359"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0.0 -0.01634 0.10735" rpy="1.570796326795 0.0 0.0"/>
      <mass value="1.219"/>
      <inertia ixx="0.002013889583" ixy="0.0" ixz="0.0" iyy="0.002013889583" iyz="0.0" izz="0.0021942"/>
    </inertial>
    <visual><geometry><mesh filename="package://not_used/wrist_1_link.dae"/></geometry></visual>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0.0 0.0 0.10915" rpy="1.570796326795 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28.0" velocity="3.14159265359"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0.0 0.01634 0.09285" rpy="-1.570796326795 0.0 0.0"/>
      <mass value="1.219"/>
      <inertia ixx="0.001831039583" ixy="0.0" ixz="0.0" iyy="0.001831039583" iyz="0.0" izz="0.0021942"/>
    </inertial>
    <visual><geometry><mesh filename="package://not_used/wrist_2_link.dae"/></geometry></visual>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0.0 0.0 0.09465" rpy="-1.570796326795 0.0 0.0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318530718" upper="6.28318530718" effort="28.0" velocity="3.14159265359"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0.0 0.0 0.081141" rpy="0.0 0.0 0.0"/>
      <mass value="0.1879"/>
      <inertia ixx="8.0624758e-05" ixy="0.0" ixz="0.0" iyy="8.0624758e-05" iyz="0.0" izz="0.000132117187"/>
    </inertial>
    <visual><geometry><mesh filename="package://not_used/wrist_3_link.dae"/></geometry></visual>
  </link>
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
  <transmission name="shoulder_pan_trans"><type>transmission_interface/SimpleTransmission</type></transmission>
  <gazebo reference="base_link"><selfCollide>false</selfCollide></gazebo>
</robot>
