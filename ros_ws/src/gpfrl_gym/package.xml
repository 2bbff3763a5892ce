<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gpfrl_gym</name>
  <version>0.1.0</version>
  <description>Gymnasium environments of the GPFRL plants (the simulated Khepera III with its IR ring, the cart-pole, the DC motor), without ROS; no node imports it.</description>
  <maintainer email="maintainers@users.noreply.gpfrlon.example">GPFRL maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>gpfrl_core</exec_depend>
  <exec_depend>gpfrl_sim</exec_depend>
  <exec_depend>khepera3</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- gymnasium is on PyPI only here (requirements.txt pins it; on a ROS install: pip install
       gymnasium): rosdep's pip-only key. -->
  <exec_depend>python3-gymnasium-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
