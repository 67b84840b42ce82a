<?xml version="1.0"?>
<package format="3">
  <name>sarathi_planner</name>
  <version>0.1.0</version>
  <description>Sarathi's scene model, collision checking, path planner and trajectory generator components.</description>
  <maintainer email="sarathi@example.org">Sarathi engineers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sarathi_msgs</exec_depend>
  <exec_depend>sarathi_core</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>shape_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
