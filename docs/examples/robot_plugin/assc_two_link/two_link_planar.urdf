<?xml version="1.0"?>
<!-- Two-link planar arm in a vertical plane: the worked example of a user's closed form
     (docs/examples/two_link/two_link_planar.py, Spong, Hutchinson and Vidyasagar 2006, Ch. 7).
     Joint 1's frame is turned +90 deg about x, so the arm moves in the world x-z plane, its x axis
     horizontal and its y axis up: q1 is measured from the horizontal, q2 relative to link 1.
     Links: m1 = 1.0 kg, l1 = 0.5 m; m2 = 0.8 kg, l2 = 0.4 m; centres at mid-length;
     I = m l^2 / 12 about the centre (izz, the joint axis; iyy the same, ixx a thin rod's 1e-4). -->
<robot name="two_link_planar">
  <link name="base_link"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="3.0" effort="50.0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.020833333333333332" iyz="0" izz="0.020833333333333332"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" velocity="3.0" effort="50.0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="0.010666666666666668" iyz="0" izz="0.010666666666666668"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
