<?xml version="1.0"?>
<!--
  The leading and the trailing bogie of one vehicle, each node in its own process:

    ros2 launch bogie_bringup two_bogies.launch.xml table_path:=build/fe/hotspots.npz

  One dynamics_node simulates the half vehicle and publishes both bogies' forces
  (bogie: leading,trailing) on /leading/bogie/forces and /trailing/bogie/forces; each
  namespace runs the stress -> fatigue chain of monitor.launch.xml (source none, no recorder
  of its own); one recorder in the root namespace records both (pattern .*/bogie/.*), and
  the optional dashboard shows both (bogies: leading,trailing: a selector on the page).
  bogie run with the bogies option (leading,trailing) composes the same graph in one process.
  tests/test_bringup_launch.py checks this file without ros2 launch.
-->
<launch>
  <arg name="params_file" default="$(find-pkg-share bogie_bringup)/config/default.yaml"
       description="ROS 2 parameter file keyed by node name (/**/dynamics_node, /**/stress_node, ...)"/>
  <arg name="table_path" description="unit-stress table (npz) of both stress nodes (the same frame)"/>
  <arg name="record" default="true" description="record both bogies' topics and /diagnostics to one MCAP bag"/>
  <arg name="dashboard" default="false" description="serve the live dashboard of both bogies"/>
  <arg name="local_transport" default="true"
       description="Fast DDS over shared memory only, 32 MiB segments (config/fastdds_local.xml; a FASTRTPS_DEFAULT_PROFILES_FILE of your own wins), as bogie run's node processes: stress blocks go whole, not in 64 kB fragments; false for a graph spread over computers"/>

  <!-- As bogie run's node processes (process_graph.node_environment; your own values win): the
       transport above, and glibc malloc thresholds fixed so that received blocks of 0.8-8 MB
       reuse the heap instead of faulting fresh pages in (bogie_bringup.allocator). -->
  <set_env name="FASTRTPS_DEFAULT_PROFILES_FILE" if="$(var local_transport)"
           value="$(env FASTRTPS_DEFAULT_PROFILES_FILE $(find-pkg-share bogie_bringup)/config/fastdds_local.xml)"/>
  <set_env name="GLIBC_TUNABLES"
           value="$(env GLIBC_TUNABLES glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=67108864)"/>

  <node pkg="bogie_dynamics" exec="dynamics_node" name="dynamics_node">
    <param from="$(var params_file)"/>
    <param name="bogie" value="leading,trailing"/>
  </node>

  <group>
    <include file="$(find-pkg-share bogie_bringup)/launch/monitor.launch.xml">
      <arg name="namespace" value="leading"/>
      <arg name="source" value="none"/>
      <arg name="record" value="false"/>
      <arg name="params_file" value="$(var params_file)"/>
      <arg name="table_path" value="$(var table_path)"/>
      <arg name="local_transport" value="$(var local_transport)"/>
    </include>
  </group>
  <group>
    <include file="$(find-pkg-share bogie_bringup)/launch/monitor.launch.xml">
      <arg name="namespace" value="trailing"/>
      <arg name="source" value="none"/>
      <arg name="record" value="false"/>
      <arg name="params_file" value="$(var params_file)"/>
      <arg name="table_path" value="$(var table_path)"/>
      <arg name="local_transport" value="$(var local_transport)"/>
    </include>
  </group>

  <node pkg="bogie_recording" exec="recorder_node" name="recorder_node" if="$(var record)">
    <param from="$(var params_file)"/>
  </node>

  <node pkg="bogie_dashboard" exec="dashboard_node" name="dashboard_node" if="$(var dashboard)">
    <param from="$(var params_file)"/>
    <param name="bogies" value="leading,trailing"/>
  </node>
</launch>
