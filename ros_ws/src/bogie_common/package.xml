<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bogie_common</name>
  <version>0.1.0</version>
  <description>What the bogie nodes share: the topic names and QoS profiles of docs/conventions.md, parameter specs and their declaration, one /diagnostics reporter, the sequence-integrity rules of block streams, one-copy numeric message arrays, the hotspot names of stress blocks and fatigue states (one joined string per field; older bags' string arrays read too), steady-clock timers, the console entry point that runs a node, the thread pool the compiled kernels share their channels out over, and the pytest fixtures of every package.</description>
  <maintainer email="maintainers@bogie-fatigue.invalid">bogie-fatigue maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pip-only (no rosdep key): llvmlite -->

  <test_depend>std_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
