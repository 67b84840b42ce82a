<?xml version="1.0"?>
<package format="3">
  <name>sarathi_robot_kuka</name>
  <version>0.1.0</version>
  <description>The KUKA KR5 sixx R850 + Schunk SDH for Sarathi: URDF, arm/hand server protocol, UDP links, robot plugins.</description>
  <maintainer email="sarathi@example.org">Sarathi engineers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sarathi_msgs</exec_depend>
  <exec_depend>sarathi_core</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
