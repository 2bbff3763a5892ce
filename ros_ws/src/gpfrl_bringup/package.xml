<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gpfrl_bringup</name>
  <version>0.1.0</version>
  <description>Launch files, worlds and recording for the GPFRL experiments.</description>
  <maintainer email="maintainers@users.noreply.gpfrlon.example">GPFRL maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>gpfrl_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- mcap, the recorder's file format, is on PyPI only (requirements.txt pins it; on a ROS
       install: pip install mcap): rosdep's pip-only key. -->
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>khepera_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- what the launch files and `make demo` start -->
  <exec_depend>gpfrl_core</exec_depend>
  <exec_depend>gpfrl_sim</exec_depend>
  <exec_depend>khepera_driver</exec_depend>
  <exec_depend>khepera3</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>python3-websockets-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
