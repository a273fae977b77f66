<?xml version="1.0"?>
<!--
  The monitoring graph of one bogie, each node in its own process (what `bogie run` composes
  in one process from the same parameter file):

    ros2 launch bogie_bringup monitor.launch.xml table_path:=build/fe/hotspots.npz
    ros2 launch bogie_bringup monitor.launch.xml namespace:=trailing source:=replay \
        replay_file:=bags/run_42 table_path:=/etc/bogie/hotspots.npz dashboard:=true

  Every node runs in `namespace`, and the topics are relative (bogie/forces, bogie/stress,
  bogie/fatigue_state), so namespaces keep bogies apart; /diagnostics stays global. The
  parameter file's sections are keyed /**/<node name> so that they apply in any namespace.
  tests/test_launch_files.py checks this file without ros2 launch (not installable here).
-->
<launch>
  <arg name="namespace" default="" description="namespace of the nodes and their topics, e.g. leading or trailing"/>
  <arg name="params_file" default="$(find-pkg-share bogie_bringup)/config/default.yaml"
       description="ROS 2 parameter file keyed by node name (/**/dynamics_node, /**/stress_node, ...)"/>
  <arg name="source" default="dynamics"
       description="dynamics (simulated forces), replay (a measured log) or none (forces from outside, as in two_bogies.launch.xml)"/>
  <arg name="replay_file" default="" description="with source:=replay: the .csv, .mcap or bag folder to replay"/>
  <arg name="table_path"
       description="unit-stress table (npz) of stress_node: bogie fe build writes the built-in model's to build/fe/"/>
  <arg name="record" default="true" description="record the bogie topics and /diagnostics to an MCAP bag"/>
  <arg name="dashboard" default="false" description="also serve the live dashboard (http://127.0.0.1:8765/)"/>
  <arg name="local_transport" default="true"
       description="Fast DDS over shared memory only, 32 MiB segments (config/fastdds_local.xml; a FASTRTPS_DEFAULT_PROFILES_FILE of your own wins), as bogie run's node processes: stress blocks go whole, not in 64 kB fragments; false for a graph spread over computers"/>

  <!-- As bogie run's node processes (process_graph.node_environment; your own values win): the
       transport above, and glibc malloc thresholds fixed so that received blocks of 0.8-8 MB
       reuse the heap instead of faulting fresh pages in (bogie_bringup.allocator). -->
  <set_env name="FASTRTPS_DEFAULT_PROFILES_FILE" if="$(var local_transport)"
           value="$(env FASTRTPS_DEFAULT_PROFILES_FILE $(find-pkg-share bogie_bringup)/config/fastdds_local.xml)"/>
  <set_env name="GLIBC_TUNABLES"
           value="$(env GLIBC_TUNABLES glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=67108864)"/>

  <group>
    <push-ros-namespace namespace="$(var namespace)"/>

    <node pkg="bogie_dynamics" exec="dynamics_node" name="dynamics_node" if="$(equals $(var source) dynamics)">
      <param from="$(var params_file)"/>
    </node>
    <node pkg="bogie_dynamics" exec="replay_node" name="replay_node" if="$(equals $(var source) replay)">
      <param from="$(var params_file)"/>
      <param name="file" value="$(var replay_file)"/>
    </node>

    <node pkg="bogie_stress" exec="stress_node" name="stress_node">
      <param from="$(var params_file)"/>
      <param name="table_path" value="$(var table_path)"/>
    </node>

    <node pkg="bogie_fatigue" exec="fatigue_node" name="fatigue_node">
      <param from="$(var params_file)"/>
    </node>

    <node pkg="bogie_recording" exec="recorder_node" name="recorder_node" if="$(var record)">
      <param from="$(var params_file)"/>
    </node>

    <node pkg="bogie_dashboard" exec="dashboard_node" name="dashboard_node" if="$(var dashboard)">
      <param from="$(var params_file)"/>
    </node>
  </group>
</launch>
