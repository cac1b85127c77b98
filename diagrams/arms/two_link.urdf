<?xml version="1.0"?>
<!-- The paper's two-link planar arm (section 7): m1 = 10 kg, m2 = 5 kg, l1 = l2 = 1 m,
     centres of mass at the links' middles (lc = 0.5 m), I1 = m1 l1^2 / 12, I2 = m2 l2^2 / 12
     about the centres of mass (uniform rods), the same numbers as the two_link model's
     defaults. The joints turn about z; q = 0 points a link along +x, so gravity is -y
     (the model's "gravity": [0, -9.81, 0]). Only izz enters a planar arm's dynamics; ixx
     (the rod's thin axis) is a small positive number so that the inertia is a valid body's. -->
<robot name="paper_two_link">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.8333333333333334" iyz="0" izz="0.8333333333333334"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1000" velocity="10"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.4166666666666667" iyz="0" izz="0.4166666666666667"/>
    </inertial>
  </link>
</robot>
