<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bogie_recording</name>
  <version>0.1.0</version>
  <description>MCAP recording the way rosbag2 records it (bag writer, metadata.yaml, recover, recorder_node) and the one tolerant bag reader every package uses (CDR arrays decoded straight into numpy).</description>
  <maintainer email="maintainers@bogie-fatigue.invalid">bogie-fatigue maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>bogie_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-lz4</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- pip-only (no rosdep key): isal mcap zstandard -->

  <test_depend>bogie_msgs</test_depend>
  <test_depend>std_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
