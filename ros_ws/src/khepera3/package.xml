<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>khepera3</name>
  <version>0.1.0</version>
  <description>The K-Team Khepera III without ROS: its physical facts and both sides of its serial protocol.</description>
  <maintainer email="maintainers@users.noreply.gpfrlon.example">GPFRL maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
