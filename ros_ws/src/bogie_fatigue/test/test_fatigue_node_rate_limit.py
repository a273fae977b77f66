"""fatigue_node's rate limit (``publish_rate_hz``): a state right after an accepted block, unless
one went out less than a period ago; then the block held back goes out when that period ends
(the trailing publication), not at the next tick of a timer of its own phase, which could
make it wait almost two periods (bench_graph's latency: a state per block wanted live).
"""
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (rclpy) is not on the path: source env.sh")
bogie_msgs = pytest.importorskip("bogie_msgs.msg", reason="bogie_msgs is not built: make build")

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from bogie_common.testing import spin_until  # noqa: E402
from bogie_fatigue.fatigue_node import FatigueNode  # noqa: E402

N_HOT, PERIOD_S = 4, 0.25


def _block(sequence):
    msg = bogie_msgs.StressBlock()
    msg.source_name, msg.source_run_id, msg.source_sequence = "/replay_node", "run", sequence
    msg.sample_period_s = 1e-3
    msg.n_samples = 50
    msg.element_ids = list(range(10, 10 + N_HOT))
    msg.points_joined = "\n".join(["centroid"] * N_HOT)
    msg.labels_joined = "\n".join(f"hotspot {i}" for i in range(N_HOT))
    msg.measure = "signed_von_mises"
    t = (sequence * 50 + np.arange(50))[:, None] * 1e-3
    msg.data_pa = (300e6 * np.sin(2 * np.pi * 40 * t + np.arange(N_HOT))).ravel().tolist()
    msg.speed_m_s = 20.0
    return msg


def test_a_block_held_back_by_the_rate_limit_goes_out_one_period_after_the_last_state(ros_context):
    node = FatigueNode(context=ros_context, parameter_overrides=[Parameter("publish_rate_hz", value=1 / PERIOD_S)])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    published, ticks = [], []
    publish, on_timer = node._state_pub.publish, node._on_timer
    node._state_pub.publish = lambda msg: (published.append((time.monotonic(), msg.last_sequence)), publish(msg))

    def ticked():
        ticks.append(time.monotonic())
        on_timer()
    node._on_timer = ticked   # the timer holds the bound method: record its ticks through the node
    node._state_timer.callback = ticked
    try:
        # Right after a tick of the state timer: a timer of fixed phase would next tick less
        # than a period after the first state, find the rate limit still closed and publish
        # the second block a period later again.
        assert spin_until(executor, lambda: len(ticks) >= 2, 10.0)
        sent = time.monotonic()
        node._on_stress(_block(0))
        assert [seq for _t, seq in published] == [0]                  # at once: nothing went out before
        time.sleep(0.05)
        node._on_stress(_block(1))
        assert len(published) == 1                                    # held back by the rate limit
        assert spin_until(executor, lambda: len(published) >= 2, 10.0)
        (t1, seq) = published[1]
        assert seq == 1
        assert PERIOD_S <= t1 - sent < 1.5 * PERIOD_S, t1 - sent   # one period after the first state, not two
    finally:
        executor.shutdown()
        node.destroy_node()
