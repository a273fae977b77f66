"""fatigue_node before its first stress block (issue 13): no state goes out while the hotspots
are unknown, ``~/get_state`` answers with an empty state, and a ``~/reset`` announces itself
with one. On a cold start (numba compiling, a stress node starting late) the node's timer
used to publish a state without hotspots, which the demo's report then indexed and crashed on.
And its rate limit (``publish_rate_hz``): a state right after an accepted block, unless one
went out less than a period ago; then the block held back goes out when that period ends (the
trailing publication), not at the next tick of a timer of its own phase, which could make it
wait almost two periods (bench_graph's latency: a state per block wanted live).
"""
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (rclpy) is not on the path: source env.sh")
bogie_msgs = pytest.importorskip("bogie_msgs.msg", reason="bogie_msgs is not built: make build")

from bogie_msgs.srv import GetFatigueState, ResetFatigue  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from bogie_common.qos import BLOCK_QOS, STATE_QOS  # noqa: E402
from bogie_common.testing import spin_until  # noqa: E402
from bogie_fatigue.fatigue_node import KEEPALIVE_S, FatigueNode  # noqa: E402

N_HOT = 4
RATE_LIMIT_PERIOD_S = 0.25
ARRAYS = ("damage_closed", "damage_with_residue", "cycles_counted", "max_range_pa", "damage_rate_per_km",
          "damage_rate_per_hour", "remaining_life_km", "remaining_life_hours")


def _block(sequence):
    msg = bogie_msgs.StressBlock()
    msg.sequence = sequence
    msg.source_name, msg.source_run_id, msg.source_sequence = "/replay_node", "run", sequence
    msg.sample_period_s = 1e-3
    msg.n_samples = 50
    msg.element_ids = list(range(10, 10 + N_HOT))
    msg.points_joined = "\n".join(["centroid"] * N_HOT)
    msg.labels_joined = "\n".join(f"hotspot {i}" for i in range(N_HOT))
    msg.measure = "signed_von_mises"
    t = np.arange(50)[:, None] * 1e-3  # 300 MPa amplitude: above Se (199 MPa), damaging
    msg.data_pa = (300e6 * np.sin(2 * np.pi * 40 * t + np.arange(N_HOT))).ravel().tolist()
    msg.speed_m_s = 20.0
    return msg


def _call(executor, client, request):
    assert client.wait_for_service(timeout_sec=20.0)
    future = client.call_async(request)
    assert spin_until(executor, future.done)
    return future.result()


def _spin_for(executor, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)


def test_no_state_without_hotspots_until_the_first_block_and_an_empty_one_on_reset(ros_context):
    node = FatigueNode(context=ros_context, parameter_overrides=[Parameter("publish_rate_hz", value=20.0)])
    peer = rclpy.create_node("first_state_peer", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    executor.add_node(peer)
    try:
        states = []
        peer.create_subscription(bogie_msgs.FatigueState, "/bogie/fatigue_state", states.append, STATE_QOS)
        pub = peer.create_publisher(bogie_msgs.StressBlock, "/bogie/stress", BLOCK_QOS)
        get = peer.create_client(GetFatigueState, "/fatigue_node/get_state")
        reset = peer.create_client(ResetFatigue, "/fatigue_node/reset")
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0)
        # Many publication periods and more than one keep-alive period without a block.
        _spin_for(executor, 2.5 * KEEPALIVE_S)
        assert states == [], "a fatigue state went out before the node knew its hotspots"
        empty = _call(executor, get, GetFatigueState.Request()).state
        assert (len(empty.element_ids), empty.blocks_accepted) == (0, 0)
        assert all(len(getattr(empty, name)) == 0 for name in ARRAYS)
        _spin_for(executor, 0.3)
        assert states == [], "get_state before the first block published an empty state"

        pub.publish(_block(0))
        assert spin_until(executor, lambda: len(states) > 0)
        first = states[0]
        assert list(first.element_ids) == list(range(10, 10 + N_HOT)) and first.blocks_accepted == 1
        assert all(len(getattr(first, name)) == N_HOT for name in ARRAYS)
        assert min(first.damage_with_residue) > 0

        count = len(states)
        assert _call(executor, reset, ResetFatigue.Request(reason="test")).success
        assert spin_until(executor, lambda: len(states) > count)
        announced = states[count]
        assert (len(announced.element_ids), announced.blocks_accepted) == (0, 0)
        count = len(states)
        _spin_for(executor, 1.5 * KEEPALIVE_S)
        assert len(states) == count, "keep-alive states without hotspots after the reset"
    finally:
        executor.shutdown()
        node.destroy_node()
        peer.destroy_node()


def test_a_block_held_back_by_the_rate_limit_goes_out_one_period_after_the_last_state(ros_context):
    node = FatigueNode(context=ros_context,
                       parameter_overrides=[Parameter("publish_rate_hz", value=1 / RATE_LIMIT_PERIOD_S)])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    published, ticks = [], []
    publish, on_timer = node._state_pub.publish, node._on_timer
    from rclpy.serialization import deserialize_message

    def recorded(data):   # the node publishes its state's CDR bytes
        published.append((time.monotonic(), deserialize_message(data, bogie_msgs.FatigueState).last_sequence))
        publish(data)
    node._state_pub.publish = recorded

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
        # one period after the first state, not two
        assert RATE_LIMIT_PERIOD_S <= t1 - sent < 1.5 * RATE_LIMIT_PERIOD_S, t1 - sent
    finally:
        executor.shutdown()
        node.destroy_node()


def test_the_published_bytes_are_the_state_message(ros_context):
    """What goes out after a block (``state_bytes``: the CDR writer's bytes) is, read back by
    rclpy, the message the services answer with (``state_message``), field by field, before
    the hotspots are known and after blocks."""
    from rclpy.serialization import deserialize_message

    node = FatigueNode(context=ros_context)
    try:
        for blocks in (0, 2):
            for sequence in range(blocks):
                node._on_stress(_block(sequence))
            sent, expected = deserialize_message(node.state_bytes(), bogie_msgs.FatigueState), node.state_message()
            for field in expected.get_fields_and_field_types():
                assert getattr(sent, field) == getattr(expected, field), field
            assert len(sent.element_ids) == (N_HOT if blocks else 0) and sent.last_sequence == blocks - 1 + (not blocks)
    finally:
        node.destroy_node()
