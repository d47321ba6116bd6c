<?xml version="1.0"?>
<!--
  Reference arm of redundant_toc (docs/theory.md §2; Pang 1991, Table 3.1).

  Plane and axes: the arm moves in the horizontal x-y plane of the world frame. All three joints
  are revolute about +z (parallel vertical axes), so gravity (-z) exerts no torque about them.
  Links are uniform thin rods along their local +x axis: centre of mass at mid-link, inertia about
  the centre m*l^2/12 about the axes normal to the rod (izz matters in the plane; ixx = 0 for a
  thin rod). Each joint sits at the end of the previous rod; the massless end effector frame `tip`
  is at the end of link 3.

  Units: SI throughout. Lengths in m, masses in kg, inertias in kg*m^2, angles in rad, efforts in
  N*m. Joint ranges: |q1| <= 180 deg, |q2| <= 120 deg, |q3| <= 120 deg. Effort limits
  (50, 30, 10) N*m are the reference torque limits T of docs/theory.md §2. The velocity attribute is
  required by the URDF format; it is not a constraint of the reference problem.

  Link data (length l, mass m, izz = m l^2 / 12):
    link1: l = 0.50, m = 30.0, izz = 0.625
    link2: l = 0.43, m = 25.0, izz = 0.38520833333333333
    link3: l = 0.35, m = 20.0, izz = 0.20416666666666667
-->
<robot name="three_link_planar">
  <material name="base_grey"><color rgba="0.3 0.3 0.3 1.0"/></material>
  <material name="link_blue"><color rgba="0.20 0.45 0.80 1.0"/></material>
  <material name="link_orange"><color rgba="0.90 0.55 0.15 1.0"/></material>
  <material name="link_green"><color rgba="0.25 0.65 0.35 1.0"/></material>
  <material name="joint_dark"><color rgba="0.1 0.1 0.1 1.0"/></material>
  <material name="tip_red"><color rgba="0.85 0.15 0.15 1.0"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.06"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50.0" velocity="100.0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="30.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.625" iyz="0.0" izz="0.625"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.50"/></geometry>
      <material name="link_blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="joint_dark"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.50 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="30.0" velocity="100.0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.215 0 0" rpy="0 0 0"/>
      <mass value="25.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.38520833333333333" iyz="0.0" izz="0.38520833333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.215 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.43"/></geometry>
      <material name="link_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint_dark"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.43 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="10.0" velocity="100.0"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.20416666666666667" iyz="0.0" izz="0.20416666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.016" length="0.35"/></geometry>
      <material name="link_green"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="joint_dark"/>
    </visual>
  </link>

  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="tip_red"/>
    </visual>
  </link>
</robot>
