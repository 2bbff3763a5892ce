cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

# A stand-in for the standard tf2_msgs on the pip path (no wheel on PyPI): TFMessage only, with
# the standard definition. Built only where the underlay lacks tf2_msgs (docs/building.md).
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
