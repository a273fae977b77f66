"""Topic names of the bogie graph (docs/conventions.md, "Topics"), in one place.

The block and state topics are relative names: they resolve in the node's namespace. In the
root namespace ``bogie/forces`` is ``/bogie/forces`` (the name recorded in the bags); in the
namespace ``/trailing`` it is ``/trailing/bogie/forces``, so one namespace per bogie keeps the
leading and the trailing bogie apart without remapping a topic. ``/diagnostics`` and
``/clock`` stay absolute: one of each per graph, as ROS tools expect. ROS-free (plain names).
"""
FORCES = "bogie/forces"                  # bogie_msgs/ForceBlock: suspension forces
CONTACT_FORCES = "bogie/contact_forces"  # bogie_msgs/ContactForceBlock: wheel-rail contact forces
STRESS = "bogie/stress"                  # bogie_msgs/StressBlock: hotspot stresses
STRESS_ENVELOPE = "bogie/stress_envelope"  # bogie_msgs/StressEnvelope: their min/max envelope, for screens
FATIGUE_STATE = "bogie/fatigue_state"    # bogie_msgs/FatigueState
DIAGNOSTICS = "/diagnostics"             # diagnostic_msgs/DiagnosticArray, every node
CLOCK = "/clock"                         # rosgraph_msgs/Clock: simulated time (dynamics_node)


def absolute(topic: str, namespace: str = "/") -> str:
    """The name ``topic`` resolves to in ``namespace`` (what a bag records, what ``ros2 topic``
    lists): ``absolute(FORCES, "/trailing")`` is ``/trailing/bogie/forces``."""
    if topic.startswith("/"):
        return topic
    return f"{namespace.rstrip('/')}/{topic}" if namespace.strip("/") else f"/{topic}"
