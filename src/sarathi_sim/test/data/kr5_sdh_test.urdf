<?xml version="1.0"?>
<!-- Test model for sarathi_sim: a simplified KUKA KR5 sixx R850 with a Schunk SDH hand.
     Geometry from shared/reference/robot-facts.md; masses and inertias are rough
     guesses (boxes and cylinders), good enough to exercise the simulator. Not the
     real robot description (that is sarathi_robot_kuka/urdf/kr5_sixx_r850_sdh.urdf). -->
<robot name="kr5_sdh_test">
  <link name="world">

  </link>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/>
    </inertial>
    <visual><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><cylinder radius="0.1" length="0.2"/></geometry></visual>
    <collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><cylinder radius="0.1" length="0.2"/></geometry></collision>
  </link>
  <joint name="world_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="a1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.335" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.967060" upper="2.967060" velocity="4.363323" effort="200"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.04"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.075 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.316126" upper="0.785398" velocity="4.363323" effort="200"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.18 0 0" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.08"/>
    </inertial>
    <visual><origin xyz="0.18 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></visual>
    <collision><origin xyz="0.18 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.365 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.076942" upper="2.879793" velocity="4.363323" effort="200"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0.05 0 0.05" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>
    </inertial>
    <visual><origin xyz="0.05 0 0.05" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></visual>
    <collision><origin xyz="0.05 0 0.05" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.090" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.316126" upper="3.316126" velocity="7.155850" effort="200"/>
  </joint>
  <link name="link_4">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
    <visual><origin xyz="0.2 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></visual>
    <collision><origin xyz="0.2 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.405 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" velocity="7.155850" effort="200"/>
  </joint>
  <link name="link_5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.080 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.248279" upper="6.248279" velocity="11.519173" effort="200"/>
  </joint>
  <link name="link_6">
    <inertial>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/>
    </inertial>
    <visual><origin xyz="-0.01 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></visual>
    <collision><origin xyz="-0.01 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="flange">

  </link>
  <joint name="a6_flange" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="sdh_palm_link">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
    <visual><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.08"/></geometry></visual>
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.08"/></geometry></collision>
  </link>
  <joint name="sdh_mount" type="fixed">
    <parent link="flange"/>
    <child link="sdh_palm_link"/>
    <origin xyz="0 0 0" rpy="0 1.570796 0"/>
  </joint>
  <joint name="sdh_knuckle" type="revolute">
    <parent link="sdh_palm_link"/>
    <child link="sdh_finger1_knuckle_link"/>
    <origin xyz="0.019 0.033 0.0745" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.000000" upper="1.570796" velocity="1.396263" effort="5"/>
  </joint>
  <link name="sdh_finger1_knuckle_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="sdh_finger1_proximal" type="revolute">
    <parent link="sdh_finger1_knuckle_link"/>
    <child link="sdh_finger1_proximal_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="1.570796" velocity="1.745329" effort="5"/>
  </joint>
  <link name="sdh_finger1_proximal_link">
    <inertial>
      <origin xyz="0 0 0.043" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="2e-05"/>
    </inertial>
    <visual><origin xyz="0 0 0.043" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0865"/></geometry></visual>
    <collision><origin xyz="0 0 0.043" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0865"/></geometry></collision>
  </link>
  <joint name="sdh_finger1_distal" type="revolute">
    <parent link="sdh_finger1_proximal_link"/>
    <child link="sdh_finger1_distal_link"/>
    <origin xyz="0 0 0.0865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="1.570796" velocity="1.745329" effort="5"/>
  </joint>
  <link name="sdh_finger1_distal_link">
    <inertial>
      <origin xyz="0 0 0.034" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual><origin xyz="0 0 0.034" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0685"/></geometry></visual>
    <collision><origin xyz="0 0 0.034" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0685"/></geometry></collision>
  </link>
  <joint name="sdh_knuckle_mirror" type="revolute">
    <parent link="sdh_palm_link"/>
    <child link="sdh_finger2_knuckle_link"/>
    <origin xyz="0.019 -0.033 0.0745" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.570796" upper="0.000000" velocity="1.396263" effort="5"/>
    <mimic joint="sdh_knuckle" multiplier="-1" offset="0"/>
  </joint>
  <link name="sdh_finger2_knuckle_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="sdh_finger2_proximal" type="revolute">
    <parent link="sdh_finger2_knuckle_link"/>
    <child link="sdh_finger2_proximal_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="1.570796" velocity="1.745329" effort="5"/>
  </joint>
  <link name="sdh_finger2_proximal_link">
    <inertial>
      <origin xyz="0 0 0.043" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="2e-05"/>
    </inertial>
    <visual><origin xyz="0 0 0.043" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0865"/></geometry></visual>
    <collision><origin xyz="0 0 0.043" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0865"/></geometry></collision>
  </link>
  <joint name="sdh_finger2_distal" type="revolute">
    <parent link="sdh_finger2_proximal_link"/>
    <child link="sdh_finger2_distal_link"/>
    <origin xyz="0 0 0.0865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="1.570796" velocity="1.745329" effort="5"/>
  </joint>
  <link name="sdh_finger2_distal_link">
    <inertial>
      <origin xyz="0 0 0.034" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual><origin xyz="0 0 0.034" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0685"/></geometry></visual>
    <collision><origin xyz="0 0 0.034" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0685"/></geometry></collision>
  </link>
  <joint name="sdh_thumb_base" type="fixed">
    <parent link="sdh_palm_link"/>
    <child link="sdh_thumb_knuckle_link"/>
    <origin xyz="-0.038 0 0.0745" rpy="0 0 0"/>
  </joint>
  <link name="sdh_thumb_knuckle_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
  </link>
  <joint name="sdh_thumb_proximal" type="revolute">
    <parent link="sdh_thumb_knuckle_link"/>
    <child link="sdh_thumb_proximal_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="1.570796" velocity="1.745329" effort="5"/>
  </joint>
  <link name="sdh_thumb_proximal_link">
    <inertial>
      <origin xyz="0 0 0.043" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="2e-05"/>
    </inertial>
    <visual><origin xyz="0 0 0.043" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0865"/></geometry></visual>
    <collision><origin xyz="0 0 0.043" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0865"/></geometry></collision>
  </link>
  <joint name="sdh_thumb_distal" type="revolute">
    <parent link="sdh_thumb_proximal_link"/>
    <child link="sdh_thumb_distal_link"/>
    <origin xyz="0 0 0.0865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="1.570796" velocity="1.745329" effort="5"/>
  </joint>
  <link name="sdh_thumb_distal_link">
    <inertial>
      <origin xyz="0 0 0.034" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="1e-05"/>
    </inertial>
    <visual><origin xyz="0 0 0.034" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0685"/></geometry></visual>
    <collision><origin xyz="0 0 0.034" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.0685"/></geometry></collision>
  </link>
</robot>
