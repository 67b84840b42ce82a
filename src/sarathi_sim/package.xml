<?xml version="1.0"?>
<package format="3">
  <name>sarathi_sim</name>
  <version>0.1.0</version>
  <description>Simulator of the KUKA arm server and Schunk SDH hand server (MuJoCo, UDP on loopback).</description>
  <maintainer email="sarathi@example.org">Sarathi engineers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sarathi_core</exec_depend>
  <exec_depend>sarathi_msgs</exec_depend>
  <!-- data only: the default URDF (simulator.default_urdf); no Python import of it -->
  <exec_depend>sarathi_robot_kuka</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- from PyPI (requirements.lock): mujoco; example-robot-data for tests with other robots -->
  <exec_depend>mujoco</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
