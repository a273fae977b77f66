"""What the bogie nodes share: QoS profiles (``qos``), the node entry point (``node_main``),
parameter specs and their declaration (``parameters``, ``node_parameters``), ``diagnostics``,
relative ``topics``, ``stream_integrity``, and the ROS-free thread pool the compiled kernels share
their channels out over (``channel_threads``). The bag reader is ``bogie_recording.bag_reader``."""
