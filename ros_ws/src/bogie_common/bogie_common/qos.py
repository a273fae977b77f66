"""QoS profiles of the bogie topics (docs/conventions.md, "QoS").

* ``BLOCK_QOS``: force and stress blocks, RELIABLE, KEEP_LAST 100, VOLATILE: every block
  counts for the damage, so none may be dropped while a subscriber is slow for a moment.
* ``STATE_QOS``: the fatigue state, RELIABLE, KEEP_LAST 10, TRANSIENT_LOCAL: a dashboard
  that joins late gets the last state at once.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

BLOCK_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100,
                       durability=DurabilityPolicy.VOLATILE)
STATE_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
