<?xml version="1.0"?>
<!--
  KUKA KR 5 sixx R850 with a Schunk SDH three-finger hand: 13 DOF, 6 active (arm)
  and 7 passive (hand), thesis 5.5.1. Hand-authored for Sarathi from the public
  figures in shared/reference/robot-facts.md.

  Units: metres, radians, kilograms, seconds.

  Arm, in the style of ros-industrial's KR6 R900 sixx description: every link frame
  sits on its joint axis; at zero the arm points forward (+x) horizontally, the
  flange at (0.925, 0, 0.425) with its x axis forward (the tool direction).

  Sign convention (our choice): the URDF joint value equals the KUKA axis value.
  KUKA's positive senses of A1, A4 and A6 are clockwise about the upward / outward
  axis, hence the axes (0 0 -1) and (-1 0 0); A2, A3 and A5 turn about +y. So the
  controller's limits are used unchanged (A2 = -90 deg raises the upper arm to
  vertical, KUKA's home [0, -90, 90, 0, 90, 0] deg points the flange down).
  Speed limits: the conservative set (Golem) 250, 250, 250, 410, 410, 660 deg/s.
  Efforts are plausible figures, not KUKA data.

  Hand: the palm's z axis points along the flange's x axis (fixed joint sdh_mount,
  rpy 0 pi/2 0, no adapter plate modelled). The three finger bases sit on a circle
  of radius 0.0381 m on top of the palm (z 0.0745): fingers 1 and 2 at
  (0.019, +/-0.033), the thumb opposite at (-0.0381, 0). sdh_knuckle (0..90 deg)
  turns finger 1's base about the palm z axis; finger 2's base turns the opposite
  way through the mimic joint sdh_knuckle_mirror. At knuckle 0 fingers 1 and 2
  face the thumb, at 60 deg all three point to the centre, at 90 deg fingers 1 and
  2 face each other. A positive flex (proximal, distal, about local y) closes a
  finger towards the palm centre. tcp: the grasp centre, 0.15 m along the palm z
  axis from the palm base.

  Geometry: simple primitives (visual = collision), good enough to plan around a
  table; inertials from those primitives (arm about 29 kg, hand 1.95 kg).
-->
<robot name="kr5_sixx_r850_sdh">

  <material name="kuka_orange"><color rgba="0.96 0.47 0.0 1.0"/></material>
  <material name="kuka_black"><color rgba="0.1 0.1 0.1 1.0"/></material>
  <material name="sdh_grey"><color rgba="0.6 0.6 0.62 1.0"/></material>

  <!-- ============================== arm ============================== -->

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="6.5"/>
      <inertia ixx="0.02687" ixy="0" ixz="0" iyy="0.02687" iyz="0" izz="0.0325"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.10" length="0.14"/></geometry>
      <material name="kuka_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><cylinder radius="0.10" length="0.14"/></geometry>
    </collision>
  </link>

  <!-- rotating column; frame at the height of A2 (0.335 m). The A2 housing is a 0.12 m
       cylinder (top 0.395 m): the appendix B cylinder hangs 0.40 m above the base plate. -->
  <link name="link_1">
    <inertial>
      <origin xyz="0.03 0 -0.06" rpy="0 0 0"/>
      <mass value="6.5"/>
      <inertia ixx="0.06191" ixy="0" ixz="0" iyy="0.06191" iyz="0" izz="0.02632"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.195"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual>
      <origin xyz="0.075 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.17"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.195"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.075 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.17"/></geometry>
    </collision>
  </link>

  <!-- upper arm, A2 to A3 along +x -->
  <link name="link_2">
    <inertial>
      <origin xyz="0.1825 0 0" rpy="0 0 0"/>
      <mass value="7.0"/>
      <inertia ixx="0.01479" ixy="0" ixz="0" iyy="0.08511" iyz="0" izz="0.08511"/>
    </inertial>
    <visual>
      <origin xyz="0.1825 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.065" length="0.365"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision>
      <origin xyz="0.1825 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.065" length="0.365"/></geometry>
    </collision>
  </link>

  <!-- elbow: A3 housing and the A4 drive behind the forearm -->
  <link name="link_3">
    <inertial>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <mass value="4.5"/>
      <inertia ixx="0.02344" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.02344"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.075" length="0.15"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.09" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.065" length="0.20"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.075" length="0.15"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.09" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.065" length="0.20"/></geometry>
    </collision>
  </link>

  <!-- forearm, A4 along +x to the wrist (A5) -->
  <link name="link_4">
    <inertial>
      <origin xyz="0.22 0 0" rpy="0 0 0"/>
      <mass value="2.8"/>
      <inertia ixx="0.004235" ixy="0" ixz="0" iyy="0.02312" iyz="0" izz="0.02312"/>
    </inertial>
    <visual>
      <origin xyz="0.225 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.25"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision>
      <origin xyz="0.225 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.25"/></geometry>
    </collision>
  </link>

  <!-- wrist: A5 housing and the neck to the flange -->
  <link name="link_5">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <mass value="1.4"/>
      <inertia ixx="0.002578" ixy="0" ixz="0" iyy="0.002847" iyz="0" izz="0.003092"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <visual>
      <origin xyz="0.0325 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.065"/></geometry>
      <material name="kuka_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0325 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.065"/></geometry>
    </collision>
  </link>

  <!-- flange disc; frame at the flange face (= the A6 origin) -->
  <link name="link_6">
    <inertial>
      <origin xyz="-0.0075 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000375" ixy="0" ixz="0" iyy="0.0001931" iyz="0" izz="0.0001931"/>
    </inertial>
    <visual>
      <origin xyz="-0.0075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.015"/></geometry>
      <material name="kuka_black"/>
    </visual>
    <collision>
      <origin xyz="-0.0075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.015"/></geometry>
    </collision>
  </link>

  <link name="flange"/>
  <link name="tool0"/>

  <joint name="a1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.335" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <!-- +/-170 deg, 250 deg/s -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="4.363323129985824" effort="150"/>
  </joint>

  <joint name="a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.075 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- -190 / +45 deg, 250 deg/s -->
    <limit lower="-3.3161255787892263" upper="0.7853981633974483" velocity="4.363323129985824" effort="150"/>
  </joint>

  <joint name="a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.365 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- -119 / +165 deg, 250 deg/s -->
    <limit lower="-2.076941809873252" upper="2.8797932657906435" velocity="4.363323129985824" effort="80"/>
  </joint>

  <joint name="a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.090" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <!-- +/-190 deg, 410 deg/s -->
    <limit lower="-3.3161255787892263" upper="3.3161255787892263" velocity="7.155849933176751" effort="30"/>
  </joint>

  <joint name="a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.405 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- +/-120 deg, 410 deg/s -->
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="7.155849933176751" effort="30"/>
  </joint>

  <joint name="a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.080 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <!-- +/-358 deg, 660 deg/s -->
    <limit lower="-6.2482787221397" upper="6.2482787221397" velocity="11.519173063162574" effort="20"/>
  </joint>

  <!-- the flange frame equals link_6's frame: x out of the flange -->
  <joint name="flange_fixed" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- ROS-Industrial tool0: z out of the flange -->
  <joint name="flange_tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>

  <!-- ============================== hand ============================= -->

  <joint name="sdh_mount" type="fixed">
    <parent link="flange"/>
    <child link="sdh_palm"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>

  <link name="sdh_palm">
    <inertial>
      <origin xyz="0 0 0.03725" rpy="0 0 0"/>
      <mass value="1.19"/>
      <inertia ixx="0.001153" ixy="0" ixz="0" iyy="0.001153" iyz="0" izz="0.001205"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03725" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.0745"/></geometry>
      <material name="sdh_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03725" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.0745"/></geometry>
    </collision>
  </link>

  <link name="tcp"/>

  <joint name="sdh_tcp" type="fixed">
    <parent link="sdh_palm"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
  </joint>

  <!-- finger 1 -->
  <link name="sdh_finger1_base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="4.479e-06" ixy="0" ixz="0" iyy="4.479e-06" iyz="0" izz="5.625e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.015" length="0.02"/></geometry>
      <material name="sdh_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.015" length="0.02"/></geometry>
    </collision>
  </link>

  <link name="sdh_finger1_proximal_link">
    <inertial>
      <origin xyz="0 0 0.04325" rpy="0 0 0"/>
      <mass value="0.13"/>
      <inertia ixx="8.539e-05" ixy="0" ixz="0" iyy="8.539e-05" iyz="0" izz="8.667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04325" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0865"/></geometry>
      <material name="sdh_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04325" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0865"/></geometry>
    </collision>
  </link>

  <link name="sdh_finger1_distal_link">
    <inertial>
      <origin xyz="0 0 0.03425" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="3.819e-05" ixy="0" ixz="0" iyy="3.819e-05" iyz="0" izz="6.0e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03425" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0685"/></geometry>
      <material name="sdh_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03425" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0685"/></geometry>
    </collision>
  </link>

  <link name="sdh_finger1_tip"/>

  <joint name="sdh_knuckle" type="revolute">
    <parent link="sdh_palm"/>
    <child link="sdh_finger1_base_link"/>
    <!-- turned half a turn so that local +x points to the palm centre side -->
    <origin xyz="0.0190525 0.033 0.0745" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <!-- 0..90 deg, 80 deg/s -->
    <limit lower="0" upper="1.5707963267948966" velocity="1.3962634015954636" effort="2.0"/>
  </joint>

  <joint name="sdh_finger1_proximal" type="revolute">
    <parent link="sdh_finger1_base_link"/>
    <child link="sdh_finger1_proximal_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- +/-90 deg, 100 deg/s -->
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" velocity="1.7453292519943295" effort="2.1"/>
  </joint>

  <joint name="sdh_finger1_distal" type="revolute">
    <parent link="sdh_finger1_proximal_link"/>
    <child link="sdh_finger1_distal_link"/>
    <origin xyz="0 0 0.0865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" velocity="1.7453292519943295" effort="1.4"/>
  </joint>

  <joint name="sdh_finger1_tip_fixed" type="fixed">
    <parent link="sdh_finger1_distal_link"/>
    <child link="sdh_finger1_tip"/>
    <origin xyz="0 0 0.0685" rpy="0 0 0"/>
  </joint>

  <!-- finger 2: mirror image of finger 1 across the palm's x-z plane -->
  <link name="sdh_finger2_base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="4.479e-06" ixy="0" ixz="0" iyy="4.479e-06" iyz="0" izz="5.625e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.015" length="0.02"/></geometry>
      <material name="sdh_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.015" length="0.02"/></geometry>
    </collision>
  </link>

  <link name="sdh_finger2_proximal_link">
    <inertial>
      <origin xyz="0 0 0.04325" rpy="0 0 0"/>
      <mass value="0.13"/>
      <inertia ixx="8.539e-05" ixy="0" ixz="0" iyy="8.539e-05" iyz="0" izz="8.667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04325" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0865"/></geometry>
      <material name="sdh_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04325" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0865"/></geometry>
    </collision>
  </link>

  <link name="sdh_finger2_distal_link">
    <inertial>
      <origin xyz="0 0 0.03425" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="3.819e-05" ixy="0" ixz="0" iyy="3.819e-05" iyz="0" izz="6.0e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03425" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0685"/></geometry>
      <material name="sdh_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03425" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0685"/></geometry>
    </collision>
  </link>

  <link name="sdh_finger2_tip"/>

  <joint name="sdh_knuckle_mirror" type="revolute">
    <parent link="sdh_palm"/>
    <child link="sdh_finger2_base_link"/>
    <origin xyz="0.0190525 -0.033 0.0745" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="0" velocity="1.3962634015954636" effort="2.0"/>
    <mimic joint="sdh_knuckle" multiplier="-1" offset="0"/>
  </joint>

  <joint name="sdh_finger2_proximal" type="revolute">
    <parent link="sdh_finger2_base_link"/>
    <child link="sdh_finger2_proximal_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" velocity="1.7453292519943295" effort="2.1"/>
  </joint>

  <joint name="sdh_finger2_distal" type="revolute">
    <parent link="sdh_finger2_proximal_link"/>
    <child link="sdh_finger2_distal_link"/>
    <origin xyz="0 0 0.0865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" velocity="1.7453292519943295" effort="1.4"/>
  </joint>

  <joint name="sdh_finger2_tip_fixed" type="fixed">
    <parent link="sdh_finger2_distal_link"/>
    <child link="sdh_finger2_tip"/>
    <origin xyz="0 0 0.0685" rpy="0 0 0"/>
  </joint>

  <!-- thumb: opposite fingers 1 and 2, its base does not turn -->
  <link name="sdh_thumb_proximal_link">
    <inertial>
      <origin xyz="0 0 0.04325" rpy="0 0 0"/>
      <mass value="0.13"/>
      <inertia ixx="8.539e-05" ixy="0" ixz="0" iyy="8.539e-05" iyz="0" izz="8.667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04325" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0865"/></geometry>
      <material name="sdh_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04325" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0865"/></geometry>
    </collision>
  </link>

  <link name="sdh_thumb_distal_link">
    <inertial>
      <origin xyz="0 0 0.03425" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="3.819e-05" ixy="0" ixz="0" iyy="3.819e-05" iyz="0" izz="6.0e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03425" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0685"/></geometry>
      <material name="sdh_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03425" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.0685"/></geometry>
    </collision>
  </link>

  <link name="sdh_thumb_tip"/>

  <joint name="sdh_thumb_proximal" type="revolute">
    <parent link="sdh_palm"/>
    <child link="sdh_thumb_proximal_link"/>
    <origin xyz="-0.038105 0 0.0745" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" velocity="1.7453292519943295" effort="2.1"/>
  </joint>

  <joint name="sdh_thumb_distal" type="revolute">
    <parent link="sdh_thumb_proximal_link"/>
    <child link="sdh_thumb_distal_link"/>
    <origin xyz="0 0 0.0865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" velocity="1.7453292519943295" effort="1.4"/>
  </joint>

  <joint name="sdh_thumb_tip_fixed" type="fixed">
    <parent link="sdh_thumb_distal_link"/>
    <child link="sdh_thumb_tip"/>
    <origin xyz="0 0 0.0685" rpy="0 0 0"/>
  </joint>

</robot>
