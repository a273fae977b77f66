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
    </include>
  </group>
  <group>
    <include file="$(find-pkg-share bogie_bringup)/launch/monitor.launch.xml">
      <arg name="namespace" value="trailing"/>
      <arg name="source" value="none"/>
      <arg name="record" value="false"/>
      <arg name="params_file" value="$(var params_file)"/>
      <arg name="table_path" value="$(var table_path)"/>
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
