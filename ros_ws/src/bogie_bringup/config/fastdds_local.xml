<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS (rmw_fastrtps_cpp) for a graph whose node processes are all on this computer:
  shared memory only, with a 32 MiB segment per participant.

  Why (bench/bench_graph.py, ros_ws/src/bogie_bringup/README.md "The transport"): Fast DDS's
  default transports are UDPv4 and shared memory with a 512 KiB segment. A stress block of
  1,000 hotspots x 100 samples is 0.82 MB (x 1,000 samples: 8.2 MB): larger than the segment,
  and with UDP among the transports every sample is cut into fragments of 64 kB (the smallest
  maximum message size of the participant's transports), reassembled by the reader. One hop of
  such blocks took 13-14 ms from publish to callback; with this profile 2-4 ms, and less CPU on
  both sides. The segment's size is also the largest message sent whole, and every segment is
  backed by up to 32 MiB of /dev/shm per node process.

  Used by `bogie run` for its node processes (unless FASTRTPS_DEFAULT_PROFILES_FILE is set, or
  ROS_AUTOMATIC_DISCOVERY_RANGE is not LOCALHOST) and by the launch files (argument
  local_transport). Not for a graph spread over computers: shared memory reaches no other host.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>bogie_shm</transport_id>
      <type>SHM</type>
      <segment_size>33554432</segment_size>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="bogie_local" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>bogie_shm</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
