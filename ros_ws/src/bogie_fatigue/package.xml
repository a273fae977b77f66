<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bogie_fatigue</name>
  <version>0.1.0</version>
  <description>Streaming rainflow counting, S-N curves, mean-stress correction, Palmgren-Miner damage with checkpointed state, and the fatigue node.</description>
  <maintainer email="maintainers@bogie-fatigue.invalid">bogie-fatigue maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <test_depend>diagnostic_msgs</test_depend>
  <exec_depend>bogie_msgs</exec_depend>
  <exec_depend>bogie_common</exec_depend>
  <exec_depend>bogie_recording</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-scipy</test_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- pip-only (no rosdep key): llvmlite rainflow -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
