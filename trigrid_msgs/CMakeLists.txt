cmake_minimum_required(VERSION 3.16)
project(trigrid_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Grid.msg"
  "msg/Neighbour.msg"
  "msg/SensedVertices.msg"
  "msg/Observation.msg"
  "msg/MapFragment.msg"
  "msg/ValueFragment.msg"
  "msg/RadioMessage.msg"
  "msg/RadioBatch.msg"
  "msg/RobotState.msg"
  "msg/WorldState.msg"
  "msg/RunInfo.msg"
  "msg/RunSummary.msg"
  DEPENDENCIES builtin_interfaces geometry_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
