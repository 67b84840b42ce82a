cmake_minimum_required(VERSION 3.16)
project(sarathi_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(shape_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)
find_package(diagnostic_msgs REQUIRED)
find_package(lifecycle_msgs REQUIRED)

# Listed, not globbed: a new file must change this file so that CMake reconfigures.
set(_interfaces
  "msg/ComponentStatus.msg"
  "msg/ErrorCode.msg"
  "msg/Event.msg"
  "msg/JointCommand.msg"
  "msg/JointEstimate.msg"
  "msg/KeyPoint.msg"
  "msg/PayloadEstimate.msg"
  "msg/Report.msg"
  "msg/SceneObject.msg"
  "msg/SceneUpdate.msg"
  "msg/Tracking.msg"
  "srv/Abort.srv"
  "srv/CheckPath.srv"
  "srv/GenerateTrajectory.srv"
  "srv/GetPosition.srv"
  "srv/GetScene.srv"
  "srv/GetStatus.srv"
  "srv/InjectFault.srv"
  "srv/Interpolate.srv"
  "srv/SetPath.srv"
  "srv/SetScene.srv"
  "srv/SetSpeed.srv"
  "srv/SolveFK.srv"
  "srv/SolveIK.srv"
  "action/ExecutePath.action"
  "action/FreeMotion.action"
  "action/GotoPosition.action"
  "action/MoveTo.action"
  "action/PlanPath.action"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${_interfaces}
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs sensor_msgs shape_msgs
               trajectory_msgs diagnostic_msgs lifecycle_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
