"""A passive node of the graph runner: watches progress and fetches the final fatigue state.

It only subscribes (the forces, for distance and speed) and calls the fatigue node's
``get_state`` service; it changes nothing in the graph. Its names are relative: a monitor
made in a bogie's namespace (``namespace="/leading"``) watches that bogie's chain. The
forces are taken as their CDR bytes and read by bogie_recording's CDR reader (the
dashboard's ``cdr_decoder``): 28 against 117 us per block for a rosidl message built in
Python (bench_graph's runner takes every block).
"""
from __future__ import annotations

import time

from rclpy.node import Node

from bogie_common import topics
from bogie_common.qos import BLOCK_QOS
from bogie_dashboard.dashboard_node import cdr_decoder
from bogie_msgs.msg import FatigueState, ForceBlock
from bogie_msgs.srv import GetFatigueState


class GraphMonitor(Node):
    """Latest distance / speed seen on the graph's forces; the fatigue state on request."""

    def __init__(self, fatigue_node: str = "fatigue_node", **node_kwargs):
        super().__init__("bogie_graph_monitor", **node_kwargs)
        self.distance_m = 0.0
        self.speed_m_s = 0.0
        self.stamp_s = 0.0
        self._decode_forces = cdr_decoder(ForceBlock)
        self.create_subscription(ForceBlock, topics.FORCES, self._on_forces, BLOCK_QOS, raw=True)
        self._client = self.create_client(GetFatigueState, f"{fatigue_node}/get_state")

    def _on_forces(self, data: bytes) -> None:
        msg = self._decode_forces(data)
        self.distance_m = msg.distance_m + msg.speed_m_s * msg.sample_period_s * msg.n_samples
        self.speed_m_s = msg.speed_m_s
        self.stamp_s = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec

    def fetch_state(self, executor, timeout_s: float = 10.0, write_checkpoint: bool = True,
                    resend_s: float = 2.0) -> FatigueState:
        """The fatigue node's state now (service call), spinning ``executor`` meanwhile.

        The request is sent again every ``resend_s`` without an answer: a service that was
        just discovered may not have matched the reply path yet, and the first request is
        then lost (DDS), however long one waits.
        """
        deadline = time.monotonic() + timeout_s
        while not self._client.service_is_ready():
            if time.monotonic() > deadline:
                raise RuntimeError(f"service {self._client.srv_name} is not available")
            executor.spin_once(timeout_sec=0.05)
        while time.monotonic() < deadline:
            future = self._client.call_async(GetFatigueState.Request(write_checkpoint=write_checkpoint))
            resend = min(deadline, time.monotonic() + resend_s)
            while not future.done() and time.monotonic() < resend:
                executor.spin_once(timeout_sec=0.05)
            if future.done():
                return future.result().state
            self._client.remove_pending_request(future)
        raise RuntimeError(f"service {self._client.srv_name} did not answer in {timeout_s} s")
