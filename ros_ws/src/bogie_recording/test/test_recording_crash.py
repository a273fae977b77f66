"""Crash tolerance: a recorder_node process killed with SIGKILL leaves a readable bag.

The recorder runs as a real separate process (``python -m bogie_recording.recorder_node``)
on the test's own ROS domain; the test publishes and then kills it with SIGKILL.

* Exact case: force blocks of one fixed CDR length L, chunks closed by size only. A
  chunk closes once its content reaches C bytes, i.e. holds k = ceil(C / (31 + L))
  messages (31 = MCAP message record header), so after K messages the file holds
  floor(K / k) complete chunks: exactly that many times k messages must come back.
* Graph rates at the default settings (768 KiB chunks, 1 s chunk age): force blocks
  100 x 6 at 10/s, stress blocks 100 x 1000 hotspots at 10/s, fatigue states (1000
  hotspots) at 2/s, killed mid-stream. What comes back is a prefix of what was sent on
  every topic, equal field by field; the loss is printed (run with ``-s``) and bounded.
In both, ``recover_bag`` then makes the folder readable by rosbags and mcap-ros2-support.
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from bogie_msgs.msg import FatigueState, ForceBlock, StressBlock
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader

from bogie_recording import is_complete, read_messages, recover_bag
from bogie_recording.bag_writer import MESSAGE_RECORD_OVERHEAD

sys.path.insert(0, os.path.dirname(__file__))
import test_recording_reference as ref  # noqa: E402

CHANNELS = ["primary_front_left", "primary_rear_left", "secondary_left",
            "primary_front_right", "primary_rear_right", "secondary_right"]


def start_recorder(tmp_path, domain_id, **parameters):
    args = [sys.executable, "-m", "bogie_recording.recorder_node", "--ros-args"]
    for key, value in {"output_dir": str(tmp_path), "bag_name": "run",
                       "pattern": "/bogie/.*", "discovery_period_s": 0.1,
                       "diagnostics_period_s": 0.1, **parameters}.items():
        args += ["-p", f"{key}:={value}"]
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain_id)}
    # A file, not a pipe: a full pipe would block the recorder.
    with open(tmp_path / "recorder.log", "wb") as log:
        process = subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT)
    process.log_path = tmp_path / "recorder.log"
    return process


def force_block(i: int) -> ForceBlock:
    msg = ForceBlock(sequence=i, sample_period_s=1e-3, n_samples=100, channel_names=CHANNELS,
                     speed_m_s=16.7, distance_m=1.67 * i)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1000 + i // 10, (i % 10) * 100_000_000
    msg.header.frame_id = "leading_bogie"
    msg.data_n = 60e3 + np.sin(np.arange(600) * 0.01 + i)
    return msg


class Graph:
    """Publishers in the test process plus the recorder's /diagnostics status."""

    def __init__(self, context):
        self.node = Node("graph", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.status = {}
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_status, 10)

    def _on_status(self, msg):
        for status in msg.status:
            if status.name == "recorder_node: recording":
                self.status = {kv.key: kv.value for kv in status.values}

    def wait(self, condition, timeout_s=30.0, process=None):
        deadline = time.monotonic() + timeout_s
        while not condition():
            if process is not None and process.poll() is not None:
                pytest.fail(f"recorder exited: {process.log_path.read_text()}")
            assert time.monotonic() < deadline, "timed out"
            self.executor.spin_once(timeout_sec=0.02)


def kill(process):
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=10)


def assert_recovered_bag_matches(bag_dir, readable):
    """recover_bag makes the folder whole: rosbags and mcap-ros2 read the same messages.

    (rosbags merges topics by log time; the file is in arrival order, and DDS receive
    stamps of two topics may interleave differently: compare sorted.)
    """
    with pytest.warns(RuntimeWarning):
        assert recover_bag(str(bag_dir)) == [str(bag_dir / "run_0.mcap")]
    with AnyReader([bag_dir]) as reader:
        assert sorted((c.topic, t) for c, t, _ in reader.messages()) == sorted(readable)
    assert [(t, n) for t, n, _, _ in ref.mcap_ros2_messages(bag_dir / "run_0.mcap")] == readable


def test_sigkill_loses_exactly_the_open_chunk(ros_context, ros_domain_id, tmp_path):
    cdr_length = len(serialize_message(force_block(0)))
    assert all(len(serialize_message(force_block(i))) == cdr_length for i in range(50))
    chunk_size = 5 * (MESSAGE_RECORD_OVERHEAD + cdr_length) - 100  # k = 5 per chunk
    per_chunk = math.ceil(chunk_size / (MESSAGE_RECORD_OVERHEAD + cdr_length))
    sent = 23
    graph = Graph(ros_context)
    publisher = graph.node.create_publisher(ForceBlock, "/bogie/forces", 100)
    recorder = start_recorder(tmp_path, ros_domain_id, chunk_size_bytes=chunk_size,
                              chunk_max_age_s=0.0)
    try:
        graph.wait(lambda: publisher.get_subscription_count() > 0, process=recorder)
        for i in range(sent):
            publisher.publish(force_block(i))
        graph.wait(lambda: graph.status.get("messages_written") == str(sent), process=recorder)
    finally:
        kill(recorder)
    bag = tmp_path / "run"
    assert not is_complete(str(bag / "run_0.mcap"))
    with pytest.warns(RuntimeWarning, match="ends early"):
        back = list(read_messages(str(bag)))
    assert len(back) == (sent // per_chunk) * per_chunk == 20
    for i, message in enumerate(back):
        ref.assert_same_message(force_block(i), message.message)
    assert_recovered_bag_matches(bag, [(m.topic, m.log_time_ns) for m in back])


@pytest.mark.slow
@pytest.mark.parametrize("with_stress", [True, False], ids=["full_graph", "no_stress"])
def test_sigkill_at_graph_rates_keeps_a_prefix_of_every_topic(ros_context, ros_domain_id,
                                                              tmp_path, with_stress):
    n_hotspots, duration_s = 1000, 4.0
    ids = list(range(1, n_hotspots + 1))
    points = "\n".join(f"corner:{i}" for i in ids)
    labels = "\n".join(f"hotspot {i}" for i in ids)
    rng = np.random.default_rng(7)
    stress_data = rng.normal(0.0, 40e6, 100 * n_hotspots)

    def stress_block(i):
        msg = StressBlock(sequence=i, source_sequence=i, sample_period_s=1e-3, n_samples=100,
                          element_ids=ids, points_joined=points, labels_joined=labels,
                          measure="signed_von_mises")
        msg.header = force_block(i).header
        msg.data_pa = stress_data + i
        return msg

    def fatigue_state(i):
        msg = FatigueState(element_ids=ids, points_joined=points, labels_joined=labels,
                           sn_curve="IIW FAT90", mean_stress_model="none",
                           critical_damage=1.0, last_sequence=i, blocks_accepted=i)
        msg.header = force_block(5 * i).header
        msg.damage_with_residue = np.full(n_hotspots, 1e-9 * (i + 1))
        return msg

    graph = Graph(ros_context)
    publishers = {"/bogie/forces": graph.node.create_publisher(ForceBlock, "/bogie/forces", 100),
                  "/bogie/stress": graph.node.create_publisher(StressBlock, "/bogie/stress", 100),
                  "/bogie/fatigue_state": graph.node.create_publisher(
                      FatigueState, "/bogie/fatigue_state", 10)}
    if not with_stress:  # chunks then fill slowly: the age limit bounds the loss
        del publishers["/bogie/stress"]
    recorder = start_recorder(tmp_path, ros_domain_id)  # default chunking
    sent = {topic: 0 for topic in publishers}
    try:
        graph.wait(lambda: all(p.get_subscription_count() > 0 for p in publishers.values()),
                   process=recorder)
        start = time.monotonic()
        for i in range(int(duration_s * 10)):
            time.sleep(max(0.0, start + 0.1 * i - time.monotonic()))
            publishers["/bogie/forces"].publish(force_block(i))
            sent["/bogie/forces"] += 1
            if with_stress:
                publishers["/bogie/stress"].publish(stress_block(i))
                sent["/bogie/stress"] += 1
            if i % 5 == 0:
                publishers["/bogie/fatigue_state"].publish(fatigue_state(i // 5))
                sent["/bogie/fatigue_state"] += 1
    finally:
        kill(recorder)  # mid-stream: right after the last block
    bag = tmp_path / "run"
    with pytest.warns(RuntimeWarning, match="ends early"):
        back = list(read_messages(str(bag)))
    by_topic = {t: [m.message for m in back if m.topic == t] for t in publishers}
    make = {"/bogie/forces": force_block, "/bogie/stress": stress_block,
            "/bogie/fatigue_state": fatigue_state}
    sequence = {"/bogie/forces": "sequence", "/bogie/stress": "sequence",
                "/bogie/fatigue_state": "last_sequence"}
    lost = {}
    for topic, messages in by_topic.items():
        assert messages, f"nothing of {topic} survived"
        assert [getattr(m, sequence[topic]) for m in messages] == list(range(len(messages)))
        for k in (0, len(messages) - 1):
            ref.assert_same_message(make[topic](k), messages[k], f"{topic}#{k}")
        lost[topic] = sent[topic] - len(messages)
    # Time lost: stamps of the last block sent and the last one recovered.
    lost_s = (sent["/bogie/forces"] - len(by_topic["/bogie/forces"])) * 0.1
    print(f"\nSIGKILL at graph rates ({'with' if with_stress else 'without'} stress), "
          f"default chunking: sent {sent}, lost {lost} "
          f"messages, {lost_s:.1f} s of force blocks; {os.path.getsize(bag / 'run_0.mcap')} "
          "bytes on disk")
    # The open chunk holds < 768 KiB (< one stress block) or < 1 s (age limit); allow
    # 1 s more for blocks still in transit on a loaded machine.
    assert lost_s <= 2.0
    assert_recovered_bag_matches(bag, [(m.topic, m.log_time_ns) for m in back])


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_sigint_or_sigterm_finishes_the_file(ros_context, ros_domain_id, tmp_path, signum):
    graph = Graph(ros_context)
    publisher = graph.node.create_publisher(ForceBlock, "/bogie/forces", 100)
    recorder = start_recorder(tmp_path, ros_domain_id)
    try:
        graph.wait(lambda: publisher.get_subscription_count() > 0, process=recorder)
        for i in range(3):
            publisher.publish(force_block(i))
        graph.wait(lambda: graph.status.get("messages_written") == "3", process=recorder)
        recorder.send_signal(signum)
        assert recorder.wait(timeout=20) == 0, recorder.log_path.read_text()
    finally:
        if recorder.poll() is None:
            kill(recorder)
    bag = tmp_path / "run"
    assert is_complete(str(bag / "run_0.mcap"))
    with AnyReader([bag]) as reader:  # needs the final metadata.yaml
        assert reader.message_count == 3
    back = ref.mcap_ros2_messages(bag / "run_0.mcap")
    for i, (_, _, _, message) in enumerate(back):
        ref.assert_same_message(force_block(i), message)
