"""dashboard_node in-process (no browser): parameters, start-up policy, topics -> /state.json.

The expected values are the ones this test publishes on the topics; the policy is issue 8's
(loopback by default, any other address only with a token).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from bogie_msgs.msg import FatigueState, StressEnvelope  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from bogie_dashboard import DashboardConfigError  # noqa: E402
from bogie_dashboard.dashboard_node import PARAMETERS, DashboardNode  # noqa: E402
from bogie_common.qos import STATE_QOS  # noqa: E402
from bogie_common.testing import wait_for  # noqa: E402

TOKEN = "node-test-token-abcdefghijk"


def fatigue_message() -> FatigueState:
    msg = FatigueState(
        element_ids=[501, 502], points_joined="z1\ncentroid", labels_joined="weld 501\nweld 502",
        damage_closed=[1.0e-4, 3.0e-4], damage_with_residue=[1.25e-4, 3.5e-4],
        cycles_counted=[120.0, 340.5], max_range_pa=[5.5e7, 8.25e7],
        damage_rate_per_km=[1e-6, 3e-6], damage_rate_per_hour=[1e-4, 3e-4],
        remaining_life_km=[999875.0, float("inf")], remaining_life_hours=[9998.75, float("inf")],
        sn_curve="FAT 90", mean_stress_model="Goodman", critical_damage=1.0, critical_index=1,
        elapsed_s=3600.0, distance_m=100e3, last_sequence=99, blocks_accepted=100,
        blocks_rejected=2, sequence_gaps=1)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 3600, 250_000_000
    msg.header.frame_id = "trailing_bogie"
    return msg


def get_json(url: str, headers: dict | None = None):
    with urllib.request.urlopen(urllib.request.Request(url, headers=headers or {}), timeout=10) as r:
        return json.loads(r.read())


@pytest.fixture
def spun(ros_context):
    """Start nodes in one executor spun in a thread; everything is torn down afterwards."""
    executor = SingleThreadedExecutor(context=ros_context)
    nodes = []

    def add(node):
        nodes.append(node)
        executor.add_node(node)
        return node

    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    yield add
    executor.shutdown()
    thread.join(timeout=10)
    for node in nodes:
        node.destroy_node()


def test_parameters_are_declared_read_only_with_descriptions(ros_context, spun):
    node = spun(DashboardNode(context=ros_context, parameter_overrides=[Parameter("port", value=0)]))
    descriptors = node.describe_parameters([p.name for p in PARAMETERS])
    assert {"address", "port", "token", "token_file", "update_rate_hz", "window_s"} <= {p.name for p in PARAMETERS}
    assert all(d.description and d.read_only for d in descriptors)
    assert node.get_parameter("address").value == "127.0.0.1"
    assert node.url == f"http://127.0.0.1:{node._server.port}/"


def test_non_loopback_address_without_token_refuses_to_start(ros_context):
    with pytest.raises(DashboardConfigError, match="requires an access token"):
        DashboardNode(context=ros_context, parameter_overrides=[Parameter("address", value="0.0.0.0"),
                                                                Parameter("port", value=0)])


def test_the_program_exits_with_status_2_and_one_line_error(ros_domain_id):
    env = {**os.environ, "ROS_DOMAIN_ID": str(ros_domain_id)}
    result = subprocess.run(
        [sys.executable, "-m", "bogie_dashboard.dashboard_node", "--ros-args", "-p", "address:=0.0.0.0"],
        capture_output=True, text=True, timeout=60, env=env)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines()[-1].startswith(
        "dashboard_node: error: address: '0.0.0.0' is not a loopback address")


def test_token_file_protects_every_request(ros_context, spun, tmp_path):
    token_file = tmp_path / "token"
    token_file.write_text(TOKEN + "\n")
    node = spun(DashboardNode(context=ros_context, parameter_overrides=[
        Parameter("port", value=0), Parameter("token_file", value=str(token_file))]))
    assert node.login_url == node.url + "?token=" + TOKEN
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(node.url + "state.json", timeout=10)
    assert refused.value.code == 401
    assert "fatigue" in get_json(node.url + "state.json", {"Authorization": "Bearer " + TOKEN})


def test_topics_reach_the_page_state_unchanged(ros_context, spun):
    node = spun(DashboardNode(context=ros_context, parameter_overrides=[Parameter("port", value=0)]))
    publisher = spun(rclpy.create_node("publisher", context=ros_context))
    fatigue_pub = publisher.create_publisher(FatigueState, "/bogie/fatigue_state", STATE_QOS)  # as fatigue_node
    stress_pub = publisher.create_publisher(StressEnvelope, "/bogie/stress_envelope", 10)
    diagnostics_pub = publisher.create_publisher(DiagnosticArray, "/diagnostics", 10)
    recorder = DiagnosticStatus(level=DiagnosticStatus.WARN, name="recorder_node: recording",
                                message="1 topic(s) not recorded",
                                values=[KeyValue(key="file_path", value="bags/run/run_0.mcap")])
    bad_block = StressEnvelope(element_ids=[501], points_joined="z1", labels_joined="w", n_windows=3,
                               window_samples=5, sample_period_s=0.01, min_pa=[1.0, 2.0],
                               max_pa=[1.0, 2.0, 3.0])  # 2 values for 3 windows

    def published_and_shown():
        fatigue_pub.publish(fatigue_message())
        diagnostics_pub.publish(DiagnosticArray(status=[recorder]))
        stress_pub.publish(bad_block)
        snap = get_json(node.url + "state.json")
        names = [d["name"] for d in snap["diagnostics"]]
        return snap if snap["fatigue"] and recorder.name in names and "dashboard_node" in names else None

    snap = wait_for(published_and_shown, what="the published messages in /state.json")
    f, sent = snap["fatigue"], fatigue_message()
    assert f["stamp_s"] == 3600.25 and f["frame_id"] == "trailing_bogie"
    assert f["critical_index"] == 1 and f["critical_damage"] == 1.0
    assert [h["damage"] for h in f["hotspots"]] == list(sent.damage_with_residue)
    assert [h["damage_closed"] for h in f["hotspots"]] == list(sent.damage_closed)
    assert [h["rate_per_km"] for h in f["hotspots"]] == list(sent.damage_rate_per_km)
    assert [h["life_km"] for h in f["hotspots"]] == [999875.0, "Infinity"]
    assert [h["label"] for h in f["hotspots"]] == ["weld 501", "weld 502"]
    assert (f["blocks_accepted"], f["blocks_rejected"], f["sequence_gaps"]) == (100, 2, 1)
    shown = {d["name"]: d for d in snap["diagnostics"]}
    assert shown[recorder.name]["level_name"] == "WARN"
    assert shown[recorder.name]["values"] == [["file_path", "bags/run/run_0.mcap"]]
    assert ["url", node.url] in shown["dashboard_node"]["values"]
    assert snap["stress"] is None  # the malformed block was refused
    everything = get_json(node.url + "hotspots.json")["fatigue"]
    assert [h["damage"] for h in everything["hotspots"]] == list(sent.damage_with_residue)
    assert everything["hotspots_total"] == 2 and f["hotspots_total"] == 2


def test_the_state_json_carries_both_bogies_with_their_stream_identity(ros_context, spun):
    """bogies: leading,trailing: each bogie's state from its namespace's topic, kept apart, each with
    the run identity (source, run_id, sequence) its FatigueState carries; a root topic is not shown."""
    node = spun(DashboardNode(context=ros_context, parameter_overrides=[
        Parameter("port", value=0), Parameter("bogies", value="leading,trailing")]))
    publisher = spun(rclpy.create_node("publisher", context=ros_context))
    pubs = {ns: publisher.create_publisher(FatigueState, f"{ns}/bogie/fatigue_state", STATE_QOS)
            for ns in ("/leading", "/trailing", "")}
    sent = {}
    for index, ns in enumerate(("/leading", "/trailing", "")):
        msg = fatigue_message()
        msg.header.frame_id = f"{ns.strip('/') or 'root'}_bogie"
        msg.damage_with_residue = [1e-4 * (index + 1), 2e-4 * (index + 1)]
        msg.last_source_name, msg.last_run_id, msg.last_sequence = "/dynamics_node", f"run-{index}", 10 + index
        pubs[ns].publish(msg)
        sent[ns] = msg

    def both_shown():
        snap = get_json(node.url + "state.json")
        return snap if all(b["fatigue"] for b in snap["bogies"]) else None

    snap = wait_for(both_shown, what="both bogies' states in /state.json")
    assert [b["name"] for b in snap["bogies"]] == ["leading", "trailing"]
    for bogie, ns in zip(snap["bogies"], ("/leading", "/trailing")):
        f = bogie["fatigue"]
        assert f["frame_id"] == sent[ns].header.frame_id
        assert [h["damage"] for h in f["hotspots"]] == list(sent[ns].damage_with_residue)
        assert (f["last_source_name"], f["last_run_id"], f["last_sequence"]) == (
            "/dynamics_node", sent[ns].last_run_id, sent[ns].last_sequence)
        assert bogie["topics"][f"{ns}/bogie/fatigue_state"]["count"] >= 1
    assert snap["fatigue"] == snap["bogies"][0]["fatigue"]
    assert "/bogie/fatigue_state" not in snap["topics"]  # the root namespace's is not one of the bogies


def test_bogies_resolve_below_the_node_namespace():
    from bogie_dashboard.dashboard_node import bogie_namespaces

    assert bogie_namespaces("/", "") == ("",)
    assert bogie_namespaces("/", "leading, trailing") == ("leading", "trailing")
    assert bogie_namespaces("/train7", "leading,trailing") == ("train7/leading", "train7/trailing")
    assert bogie_namespaces("/train7/leading", "") == ("train7/leading",)
    with pytest.raises(DashboardConfigError, match="empty name"):
        bogie_namespaces("/", "leading,,trailing")


def test_a_dashboard_that_joins_late_shows_the_latched_state(ros_context, spun):
    """The fatigue node publishes with STATE_QOS (TRANSIENT_LOCAL, depth 1); a dashboard started
    afterwards gets the last state of the two sent, without a new publication."""
    publisher = spun(rclpy.create_node("fatigue_node", context=ros_context))
    state_pub = publisher.create_publisher(FatigueState, "/bogie/fatigue_state", STATE_QOS)
    older, latest = fatigue_message(), fatigue_message()
    older.blocks_accepted, latest.blocks_accepted = 7, 8
    state_pub.publish(older)
    state_pub.publish(latest)
    node = spun(DashboardNode(context=ros_context, parameter_overrides=[Parameter("port", value=0)]))
    snap = wait_for(lambda: get_json(node.url + "state.json")["fatigue"] or None, what="the latched state")
    assert snap["blocks_accepted"] == 8
    assert state_pub.get_subscription_count() >= 1


def stress_envelope(n_windows: int, n_hotspots: int, sequence: int, run_id: str = "run-1") -> StressEnvelope:
    """An envelope as stress_node publishes it: windows of 50 samples of 10 kHz stress."""
    from bogie_common.message_arrays import set_array

    msg = StressEnvelope(run_id=run_id, sequence=sequence, source_name="/dynamics_node", source_run_id="forces-1",
                         source_sequence=sequence, first_sample=sequence * n_windows * 50, sample_period_s=1e-4,
                         window_samples=50, n_windows=n_windows,
                         points_joined="\n".join(f"p{i}" for i in range(n_hotspots)),
                         labels_joined="\n".join(f"weld {i}" for i in range(n_hotspots)), measure="signed_von_mises")
    set_array(msg, "element_ids", range(7, 7 + n_hotspots), "I")
    low = np.random.default_rng(sequence).normal(5e7, 2e7, n_windows * n_hotspots)
    set_array(msg, "min_pa", low, "f")
    set_array(msg, "max_pa", low + 3e7, "f")
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(sequence * n_windows * 5_000_000, 1_000_000_000)
    return msg


def test_the_decoded_bytes_equal_the_deserialised_message():
    """The node reads envelopes and states from their CDR bytes with bogie_recording's reader:
    every field it uses equals rclpy's deserialisation of the same bytes."""
    from bogie_dashboard.dashboard_node import block_array, cdr_decoder, fatigue_summary
    from bogie_common.hotspot_names import hotspot_names
    from rclpy.serialization import deserialize_message, serialize_message

    block = stress_envelope(20, 50, 3)
    wire = serialize_message(block)
    ours, theirs = cdr_decoder(StressEnvelope)(wire), deserialize_message(wire, StressEnvelope)
    for field in ("min_pa", "max_pa"):
        assert block_array(getattr(ours, field), ours.n_windows, 50, "x").tolist() == \
            np.asarray(getattr(theirs, field), dtype=float).reshape(20, 50).tolist()
    assert ours.element_ids.tolist() == list(theirs.element_ids)
    assert hotspot_names(ours) == hotspot_names(theirs)
    for field in ("run_id", "sequence", "source_name", "source_run_id", "source_sequence", "first_sample",
                  "sample_period_s", "window_samples", "n_windows", "measure"):
        assert getattr(ours, field) == getattr(theirs, field), field
    assert (ours.header.stamp.sec, ours.header.stamp.nanosec) == (theirs.header.stamp.sec, theirs.header.stamp.nanosec)
    state = fatigue_message()
    wire = serialize_message(state)
    ours = fatigue_summary(cdr_decoder(FatigueState)(wire))
    theirs = fatigue_summary(deserialize_message(wire, FatigueState))
    for field, value in vars(theirs).items():
        mine = getattr(ours, field)
        assert (mine.tolist() == value.tolist()) if isinstance(value, np.ndarray) else mine == value, field


def test_it_keeps_answering_while_blocks_arrive_faster_than_it_handles_them(ros_context, spun, monkeypatch):
    """Stress envelopes of 1,000 hotspots at several hundred a second into a dashboard that takes
    20 ms over each: it keeps the latest message only, in order, drops the rest without holding
    the publisher back, counts exactly the ones it never saw, and /state.json answers throughout."""
    from bogie_common.qos import BLOCK_QOS
    from bogie_dashboard.state import DashboardState

    handled, slow = [], DashboardState.add_stress_envelope

    def add_slowly(self, *args, stream=None, **kwargs):
        time.sleep(0.02)
        handled.append(stream[1])
        return slow(self, *args, stream=stream, **kwargs)

    monkeypatch.setattr(DashboardState, "add_stress_envelope", add_slowly)
    node = spun(DashboardNode(context=ros_context, parameter_overrides=[Parameter("port", value=0)]))
    publisher = rclpy.create_node("stress_node", context=ros_context)
    stress_pub = publisher.create_publisher(StressEnvelope, "/bogie/stress_envelope", BLOCK_QOS)   # as stress_node
    blocks = [stress_envelope(20, 1000, k) for k in range(8)]
    wait_for(lambda: stress_pub.get_subscription_count() >= 1 or None, what="the dashboard's subscription")
    answers, stop = [], threading.Event()

    def ask():
        while not stop.is_set():
            get_json(node.url + "state.json")
            answers.append(time.monotonic())

    asker = threading.Thread(target=ask, daemon=True)
    asker.start()
    n = 400
    try:
        started = time.monotonic()
        for k in range(n):
            msg = blocks[k % len(blocks)]
            msg.sequence = k
            stress_pub.publish(msg)
            time.sleep(0.002)
        ended = time.monotonic()

        def settled():
            before = len(handled)
            time.sleep(0.5)
            return len(handled) == before or None
        wait_for(settled, 30, what="the dashboard to catch up")
    finally:
        stop.set()
        asker.join(timeout=20)
        publisher.destroy_node()
    seen = get_json(node.url + "state.json")["topics"]["/bogie/stress_envelope"]
    assert handled == sorted(handled) and len(handled) == seen["count"] < n
    assert seen["dropped"] == handled[-1] - handled[0] + 1 - len(handled) > 0
    assert sum(started <= t <= ended for t in answers) >= 5
