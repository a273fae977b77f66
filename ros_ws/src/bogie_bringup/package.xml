<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bogie_bringup</name>
  <version>0.1.0</version>
  <description>The bogie command line, the graph runner, configuration and launch files, the demo and its report, bogie life and bogie fleet.</description>
  <maintainer email="maintainers@bogie-fatigue.invalid">bogie-fatigue maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>bogie_msgs</exec_depend>
  <exec_depend>bogie_common</exec_depend>
  <exec_depend>bogie_recording</exec_depend>
  <exec_depend>bogie_dynamics</exec_depend>
  <exec_depend>bogie_stress</exec_depend>
  <exec_depend>bogie_fatigue</exec_depend>
  <exec_depend>bogie_dashboard</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- pip-only (no rosdep key): dask distributed mcap meshio pyarrow -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
