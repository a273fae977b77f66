"""What the bogie nodes share: QoS profiles (``qos``) and the node entry point (``node_main``)."""
