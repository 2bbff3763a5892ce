<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.1.0</version>
  <description>Stand-in for the standard tf2_msgs on machines whose ROS 2 comes from PyPI (no
    tf2_msgs wheel): the message TFMessage only, with the standard definition and so the same
    type hash. Built only where the underlay lacks tf2_msgs.</description>
  <maintainer email="maintainers@users.noreply.gpfrlon.example">GPFRL maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
