<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bogie_dashboard</name>
  <version>0.1.0</version>
  <description>The live damage dashboard: bounded state, access policy, HTTP/SSE server, the page's assets and dashboard_node.</description>
  <maintainer email="maintainers@bogie-fatigue.invalid">bogie-fatigue maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>bogie_msgs</exec_depend>
  <exec_depend>bogie_common</exec_depend>
  <exec_depend>bogie_recording</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>bogie_dynamics</test_depend>
  <test_depend>bogie_stress</test_depend>
  <test_depend>bogie_fatigue</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
