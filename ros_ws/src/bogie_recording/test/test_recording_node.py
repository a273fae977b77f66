"""recorder_node in-process: real publishers, one executor, read back by two other readers.

Known messages (the reference samples, made by rosbags, turned into rclpy messages) go
through real rclpy publishers created after the recorder (so it must discover them);
the bag is read back with rosbags (types from the .msg files) and mcap-ros2-support
(types from the bag's schemas) and compared field by field with what was published.
"""
from __future__ import annotations

import os
import sys
import time

import pytest
import rclpy
import yaml
from bogie_msgs.msg import FatigueState, ForceBlock, StressBlock
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rosbags.rosbag2 import Reader as Rosbag2Reader
from std_msgs.msg import Int32, String

from bogie_recording.recorder_node import PARAMETERS, RecorderNode
from bogie_common.testing import spin_until
from bogie_recording import is_complete

sys.path.insert(0, os.path.dirname(__file__))
import test_recording_reference as ref  # noqa: E402

STORE = ref.reference_typestore()
RCLPY_TYPES = {"/bogie/forces": ForceBlock, "/bogie/stress": StressBlock,
               "/bogie/fatigue_state": FatigueState, "/diagnostics": DiagnosticArray}


def make_recorder(context, tmp_path, **parameters):
    values = {"output_dir": str(tmp_path), "bag_name": "run", "discovery_period_s": 0.1,
              **parameters}
    return RecorderNode(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in values.items()])


def test_every_published_message_is_recorded_and_reads_back_equal(ros_context, tmp_path):
    executor = SingleThreadedExecutor(context=ros_context)
    # No status of its own on /diagnostics during the test: only ours are compared.
    recorder = make_recorder(ros_context, tmp_path, diagnostics_period_s=1000.0)
    source = Node("source", context=ros_context)
    executor.add_node(recorder)
    executor.add_node(source)
    executor.spin_once(timeout_sec=0.05)
    publishers = {topic: source.create_publisher(cls, topic, 100)
                  for topic, cls in RCLPY_TYPES.items()}  # appear after the recorder
    assert spin_until(executor, lambda: all(p.get_subscription_count() > 0
                                     for p in publishers.values()))
    published = []
    before = time.time_ns()
    for i in range(5):
        for topic, sample in ref.sample_messages(STORE, i).items():
            msg = deserialize_message(
                bytes(STORE.serialize_cdr(sample, ref.TOPIC_TYPES[topic])), RCLPY_TYPES[topic])
            publishers[topic].publish(msg)
            published.append((topic, msg))
        executor.spin_once(timeout_sec=0.05)
    assert spin_until(executor, lambda: all(recorder.writer.status.messages_by_topic.get(t) == 5
                                     for t in RCLPY_TYPES))
    after = time.time_ns()
    type_hashes = {t: str(source.get_publishers_info_by_topic(t)[0].topic_type_hash)
                   for t in RCLPY_TYPES}
    recorder.close()
    executor.shutdown()

    bag = tmp_path / "run"
    with Rosbag2Reader(bag) as reader:
        by_rosbags = [(c.topic, t, STORE.deserialize_cdr(raw, c.msgtype))
                      for c, t, raw in reader.messages()]
    by_mcap = ref.mcap_ros2_messages(bag / "run_0.mcap")
    for topic in RCLPY_TYPES:
        sent = [m for t, m in published if t == topic]
        for back in ([m for t, _, m in by_rosbags if t == topic],
                     [m for t, _, _, m in by_mcap if t == topic]):
            assert len(back) == len(sent) == 5, topic
            for k, (a, b) in enumerate(zip(sent, back)):
                ref.assert_same_message(a, b, f"{topic}#{k}")
    for topic in RCLPY_TYPES:  # receive stamps: in order per topic, within the run
        log_times = [t for name, t, _ in by_rosbags if name == topic]
        assert log_times == sorted(log_times) and before <= log_times[0] <= log_times[-1] <= after
    for topic, _, publish_ns, msg in by_mcap:
        if topic in RCLPY_TYPES:
            assert publish_ns == (msg.header.stamp.sec * 1_000_000_000
                                  + msg.header.stamp.nanosec)
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    recorded = {t["topic_metadata"]["name"]: t for t in metadata["topics_with_message_count"]}
    # Every topic of the graph, the system's own (/rosout, /parameter_events) too.
    assert set(recorded) >= set(RCLPY_TYPES) | {"/rosout", "/parameter_events"}
    for topic in RCLPY_TYPES:
        entry = recorded[topic]
        assert entry["message_count"] == 5
        # The hash rosbag2 would store: the one the publisher advertises.
        assert entry["topic_metadata"]["type_description_hash"] == type_hashes[topic]
        # DDS discovery tells reliability and durability (not history/depth, as in rosbag2).
        (offered,) = entry["topic_metadata"]["offered_qos_profiles"]
        assert (offered["reliability"], offered["durability"]) == ("reliable", "volatile")


def test_status_on_diagnostics_pattern_and_unrecordable_topics(ros_context, ros_domain_id,
                                                               tmp_path):
    executor = SingleThreadedExecutor(context=ros_context)
    recorder = make_recorder(ros_context, tmp_path, pattern=r"/bogie/.*",
                             diagnostics_period_s=0.2, chunk_size_bytes=4096)
    source = Node("source", context=ros_context)
    for node in (recorder, source):
        executor.add_node(node)
    forces = source.create_publisher(ForceBlock, "/bogie/forces", 100)
    # One name, two types (from two participants): not recordable as one channel;
    # reported, not fatal.
    other_context = Context()
    rclpy.init(context=other_context, domain_id=ros_domain_id)
    other = Node("other", context=other_context)
    source.create_publisher(String, "/bogie/mixed", 10)
    other.create_publisher(Int32, "/bogie/mixed", 10)
    statuses = []
    source.create_subscription(DiagnosticArray, "/diagnostics",
                               lambda m: statuses.extend(m.status), 10)
    assert spin_until(executor, lambda: forces.get_subscription_count() > 0)
    sample = ref.sample_messages(STORE, 1)["/bogie/forces"]
    for _ in range(3):
        forces.publish(deserialize_message(
            bytes(STORE.serialize_cdr(sample, "bogie_msgs/msg/ForceBlock")), ForceBlock))

    def latest():
        mine = [s for s in statuses if s.name == "recorder_node: recording"]
        return {kv.key: kv.value for kv in mine[-1].values} if mine else {}

    # Discovery is asynchronous: the second participant's type may be seen after the
    # recorder subscribed with the first; it is reported then.
    assert spin_until(executor, lambda: latest().get("messages_written") == "3"
                      and "/bogie/mixed" in latest().get("not_recorded", ""))
    values = latest()
    status = [s for s in statuses if s.name == "recorder_node: recording"][-1]
    assert status.level == status.WARN and "/bogie/mixed" in values["not_recorded"]
    assert values["topics"] == "/bogie/forces"  # not /diagnostics: outside the pattern
    assert values["file_path"] == str(tmp_path / "run" / "run_0.mcap")
    assert int(values["chunks_written"]) >= 1 and values["split_count"] == "0"
    assert int(values["bytes_written"]) == os.path.getsize(values["file_path"])
    recorder.close()
    executor.shutdown()
    other.destroy_node()
    rclpy.shutdown(context=other_context)


def test_parameters_are_declared_with_descriptions(ros_context, tmp_path):
    recorder = make_recorder(ros_context, tmp_path)
    descriptors = recorder.describe_parameters([p.name for p in PARAMETERS])
    assert all(d.description for d in descriptors)
    assert recorder.get_parameter("chunk_size_bytes").value == 768 * 1024
    recorder.destroy_node()  # what the graph runner does: the bag is finished
    assert is_complete(str(tmp_path / "run" / "run_0.mcap"))
    assert (tmp_path / "run" / "metadata.yaml").exists()
    with pytest.raises(ValueError, match="compression"):
        make_recorder(ros_context, tmp_path / "other", compression="gzip")


def test_retention_by_age_runs_on_a_timer_between_splits(ros_context, tmp_path):
    """max_age_s: a closed file that ages past the limit while the node records goes (no
    split needed, a timer looks); the open file, however old, stays."""
    executor = SingleThreadedExecutor(context=ros_context)
    recorder = make_recorder(ros_context, tmp_path, topics=["/bogie/none"], split_size_bytes=1 << 20,
                             max_age_s=1.0)
    executor.add_node(recorder)
    old = tmp_path / "earlier"                      # a bag of an earlier start, closed
    old.mkdir()
    (old / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (old / "earlier_0.mcap").write_bytes(b"\0" * 1000)
    open_file = tmp_path / "run" / "run_0.mcap"
    two_hours_ago = time.time() - 7200.0
    os.utime(open_file, (two_hours_ago, two_hours_ago))  # as if nothing came for two hours
    try:
        assert spin_until(executor, lambda: not old.exists(), 10.0)
        assert open_file.exists() and recorder.writer.status.files_deleted == 1
    finally:
        recorder.close()
        executor.shutdown()
