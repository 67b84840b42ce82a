<?xml version="1.0"?>
<package format="3">
  <name>sarathi_sim</name>
  <version>0.1.0</version>
  <description>Simulator of the KUKA arm server and Schunk SDH hand server (MuJoCo, UDP on loopback).</description>
  <maintainer email="sarathi@example.org">Sarathi engineers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
