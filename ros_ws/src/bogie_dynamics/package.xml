<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bogie_dynamics</name>
  <version>0.1.0</version>
  <description>Vehicle-track interaction model (10-DOF half vehicle on a modal rail over discrete sleepers, Hertz contact, Newmark-beta) and the nodes that publish suspension forces, simulated or replayed from logs.</description>
  <maintainer email="maintainers@bogie-fatigue.invalid">bogie-fatigue maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>bogie_msgs</exec_depend>
  <exec_depend>bogie_common</exec_depend>
  <exec_depend>bogie_recording</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>mcap-ros2-support</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
