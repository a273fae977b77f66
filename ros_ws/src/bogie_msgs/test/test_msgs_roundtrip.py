"""Every bogie_msgs interface survives the real middleware and CDR serialisation intact.

The reference is the message as built: what arrives through a Fast DDS
publisher -> subscriber pair (or a service call) and what comes back from
``rclpy.serialization`` must equal it field by field, including a force block of
10,000 samples x 20 channels (1.6 MB, which Fast DDS must fragment).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from bogie_common.testing import spin_until  # noqa: E402
from bogie_common.hotspot_names import hotspot_names, join_names  # noqa: E402
from bogie_msgs.msg import ContactForceBlock, FatigueState, ForceBlock, StressBlock, StressEnvelope  # noqa: E402
from bogie_msgs.srv import GetFatigueState, ResetFatigue  # noqa: E402

RNG = np.random.default_rng(20261214)


def force_block(n_samples: int, n_channels: int, message_type=ForceBlock):
    msg = message_type()
    msg.header.stamp.sec = 1_765_000_000
    msg.header.stamp.nanosec = 123_456_789
    msg.header.frame_id = "leading_bogie"
    msg.sequence = 2**63 + 5  # above int64: uint64 must not wrap
    msg.sample_period_s = 1e-3
    msg.n_samples = n_samples
    msg.channel_names = [f"channel_{i}" for i in range(n_channels)]
    msg.data_n = RNG.normal(5e4, 1e4, n_samples * n_channels).tolist()
    msg.speed_m_s = 80 / 3.6
    msg.distance_m = 12_345.678
    return msg


def stress_block(n_samples: int = 7, n_hotspots: int = 5) -> StressBlock:
    msg = StressBlock()
    msg.header.stamp.sec = 42
    msg.header.frame_id = "trailing_bogie"
    msg.sequence = 17
    msg.source_sequence = 16
    msg.sample_period_s = 2.5e-4
    msg.n_samples = n_samples
    msg.element_ids = [101, 2_000_000_000, 7, 8, 9][:n_hotspots]
    msg.points_joined = "\n".join(["centroid", "z1", "z2", "corner:12", "centroid"][:n_hotspots])
    msg.labels_joined = "\n".join(f"hotspot {i}" for i in range(n_hotspots))
    msg.measure = "signed_von_mises"
    msg.data_pa = RNG.normal(0.0, 80e6, n_samples * n_hotspots).tolist()
    msg.speed_m_s = 16.7
    msg.distance_m = 3.25
    return msg


def stress_envelope(n_windows: int = 3, n_hotspots: int = 5) -> StressEnvelope:
    msg = StressEnvelope(run_id="a-stress-run", sequence=2**63 + 1, source_name="/dynamics_node",
                         source_run_id="a-force-run", source_sequence=9, first_sample=2**40, sample_period_s=1e-4,
                         window_samples=50, n_windows=n_windows, measure="signed_von_mises")
    msg.header.stamp.sec = 43
    msg.header.frame_id = "leading_bogie"
    msg.element_ids = [101, 2_000_000_000, 7, 8, 9][:n_hotspots]
    msg.points_joined = "\n".join(["centroid", "z1", "z2", "corner:12", "centroid"][:n_hotspots])
    msg.labels_joined = "\n".join(f"hotspot {i}" for i in range(n_hotspots))
    low = RNG.normal(0.0, 80e6, n_windows * n_hotspots).astype(np.float32)
    msg.min_pa, msg.max_pa = low.tolist(), (low + np.float32(1e6)).tolist()
    return msg


def fatigue_state(n_hotspots: int = 4) -> FatigueState:
    msg = FatigueState()
    msg.header.stamp.sec = 99
    msg.header.frame_id = "leading_bogie"
    msg.element_ids = list(range(1, n_hotspots + 1))
    msg.points_joined = "\n".join(["z1"] * n_hotspots)
    msg.labels_joined = "\n".join(f"joint {i}" for i in range(n_hotspots))
    for field in ("damage_closed", "damage_with_residue", "cycles_counted", "max_range_pa",
                  "damage_rate_per_km", "damage_rate_per_hour", "remaining_life_km"):
        setattr(msg, field, RNG.uniform(0, 1, n_hotspots).tolist())
    msg.remaining_life_hours = [math.inf, 1.0, 2.0, 3.0][:n_hotspots]
    msg.sn_curve = "Shigley estimate, Sut = 490 MPa, 99 % reliability"
    msg.mean_stress_model = "goodman"
    msg.critical_damage = 1.0
    msg.critical_index = 2
    msg.elapsed_s = 3600.5
    msg.distance_m = 80_000.0
    msg.last_sequence = 2**40
    msg.blocks_accepted = 1000
    msg.blocks_rejected = 3
    msg.sequence_gaps = 1
    return msg


MESSAGES = {
    "ForceBlock": lambda: force_block(10, 6),
    "ForceBlock 10000x20": lambda: force_block(10_000, 20),
    "ContactForceBlock": lambda: force_block(1000, 4, ContactForceBlock),
    "StressBlock": stress_block,
    "StressEnvelope": stress_envelope,
    "FatigueState": fatigue_state,
}


def test_hotspot_names_travel_as_one_string_each_and_read_back():
    """A 1,000-hotspot block carries its names in two strings, which split back to its lists."""
    msg = stress_block(n_samples=2, n_hotspots=5)
    points = [f"corner:{i}" for i in range(1000)]
    labels = [f"CQUAD4 {i} corner:{i} – weld toe" for i in range(1000)]   # non-ASCII on purpose
    msg.element_ids = list(range(1000))
    msg.points_joined, msg.labels_joined = join_names(points), join_names(labels)
    msg.data_pa = [0.0] * 2000
    received = deserialize_message(serialize_message(msg), StressBlock)
    assert hotspot_names(received) == (points, labels)


def assert_same(received, sent):
    assert type(received) is type(sent)
    for field in sent.get_fields_and_field_types():
        assert getattr(received, field) == getattr(sent, field), field


@pytest.mark.parametrize("name", MESSAGES)
def test_serialization_round_trip(name):
    sent = MESSAGES[name]()
    assert_same(deserialize_message(serialize_message(sent), type(sent)), sent)


def test_service_types_serialize():
    request = GetFatigueState.Request(write_checkpoint=True)
    response = GetFatigueState.Response(state=fatigue_state(), checkpoint_path="/var/bogie/state.ckpt")
    reset = ResetFatigue.Request(reason="frame repaired")
    reset_response = ResetFatigue.Response(success=True, message="reset")
    for msg in (request, response, reset, reset_response):
        assert_same(deserialize_message(serialize_message(msg), type(msg)), msg)


@pytest.mark.parametrize("name", MESSAGES)
def test_publish_subscribe_round_trip(ros_context, name):
    sent = MESSAGES[name]()
    node = rclpy.create_node("roundtrip", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
    received = []
    node.create_subscription(type(sent), "roundtrip", received.append, qos)
    publisher = node.create_publisher(type(sent), "roundtrip", qos)
    try:
        assert spin_until(executor, lambda: publisher.get_subscription_count() > 0)
        publisher.publish(sent)
        assert spin_until(executor, lambda: received), "nothing received"
        assert_same(received[0], sent)
    finally:
        executor.shutdown()
        node.destroy_node()


def test_service_call_round_trip(ros_context):
    state = fatigue_state()
    node = rclpy.create_node("service_roundtrip", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)

    def answer(request, response):
        response.state = state
        response.checkpoint_path = "written" if request.write_checkpoint else ""
        return response

    node.create_service(GetFatigueState, "get_state", answer)
    client = node.create_client(GetFatigueState, "get_state")
    try:
        assert spin_until(executor, client.service_is_ready)
        future = client.call_async(GetFatigueState.Request(write_checkpoint=True))
        assert spin_until(executor, future.done)
        assert future.result().checkpoint_path == "written"
        assert_same(future.result().state, state)
    finally:
        executor.shutdown()
        node.destroy_node()
