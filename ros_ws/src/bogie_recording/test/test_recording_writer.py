"""Bag writing, chunking, splitting, tolerant reading and recovery (library, no rclpy).

Messages are made and serialized by rosbags (not by the code under test) and read back
by two independent readers — rosbags (its rosbag2 folder reader, types from the .msg
files; and AnyReader, types from the bag's schemas, checked against the type hash) and
mcap-ros2-support — plus our own ``read_messages``. Chunk boundaries come from the mcap
library's own summary (chunk indexes).
"""
from __future__ import annotations

import math
import os
import sys
import time

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader as Rosbag2Reader

from bogie_recording import (BagWriter, RecordingError, RecordingSettings, TopicInfo,
                                     TopicSelection, TruncatedBagError, block_array,
                                     full_message_definition, is_complete, read_messages,
                                     recover, recover_bag, starts_with_header,
                                     type_description_hash)
from bogie_recording.bag_writer import MESSAGE_RECORD_OVERHEAD

sys.path.insert(0, os.path.dirname(__file__))
import test_recording_reference as ref  # noqa: E402

STORE = ref.reference_typestore()
T0_NS = 1_765_000_000_000_000_000  # a receive time, 2025-12-06
STEP_NS = 25_000_000


def topic_info(name: str, type_name: str) -> TopicInfo:
    definition = full_message_definition(type_name)
    qos = ({"history": "keep_last", "depth": 100, "reliability": "reliable",
            "durability": "volatile", "deadline": {"sec": 0, "nsec": 0},
            "lifespan": {"sec": 0, "nsec": 0}, "liveliness": "automatic",
            "liveliness_lease_duration": {"sec": 0, "nsec": 0},
            "avoid_ros_namespace_conventions": False},)
    return TopicInfo(name, type_name, definition, starts_with_header(definition), qos,
                     type_description_hash(type_name))


def record(bag_dir, rounds: int, settings=RecordingSettings(), close=True, topics=None):
    """Write ``rounds`` rounds of the four sample messages; return [(topic, log_ns, msg)]."""
    writer = BagWriter(str(bag_dir), settings)
    topics = topics or ref.TOPIC_TYPES
    for name in topics:
        writer.add_topic(topic_info(name, ref.TOPIC_TYPES[name]))
    written = []
    for i in range(rounds):
        for name, msg in ref.sample_messages(STORE, i).items():
            if name not in topics:
                continue
            log_ns = T0_NS + len(written) * STEP_NS
            writer.write(name, bytes(STORE.serialize_cdr(msg, ref.TOPIC_TYPES[name])), log_ns)
            written.append((name, log_ns, msg))
    if close:
        writer.close()
    return writer, written


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_every_message_reads_back_equal_with_both_readers_and_ours(tmp_path):
    bag = tmp_path / "run"
    writer, written = record(bag, 6)
    mcap_file = bag / "run_0.mcap"
    assert sorted(os.listdir(bag)) == ["metadata.yaml", "run_0.mcap"]

    # rosbags, rosbag2 folder reader, types parsed from the installed .msg files.
    with Rosbag2Reader(bag) as reader:
        got = [(c.topic, t, STORE.deserialize_cdr(raw, c.msgtype))
               for c, t, raw in reader.messages()]
    # rosbags AnyReader: types from the bag's own schemas, hash-checked by rosbags.
    with AnyReader([bag]) as reader:
        got_any = [(c.topic, t, reader.deserialize(raw, c.msgtype))
                   for c, t, raw in reader.messages()]
        assert {c.topic: c.digest for c in reader.connections} == {
            t: ref.rosidl_type_hash(ty) for t, ty in ref.TOPIC_TYPES.items()}
    # mcap-ros2-support, schemas from the file.
    got_mcap = [(topic, log_ns, msg, publish_ns)
                for topic, log_ns, publish_ns, msg in ref.mcap_ros2_messages(mcap_file)]
    ours = list(read_messages(str(bag)))

    assert len(got) == len(got_any) == len(got_mcap) == len(ours) == len(written) == 24
    for k, (topic, log_ns, msg) in enumerate(written):
        for other in (got[k], got_any[k], got_mcap[k], ours[k]):
            assert other[0] == topic and other[1] == log_ns
        for other in (got[k][2], got_any[k][2], got_mcap[k][2], ours[k].message):
            ref.assert_same_message(msg, other, f"{topic}#{k}")
        assert got_mcap[k][3] == ours[k].publish_time_ns == stamp_ns(msg)
    assert writer.status.messages_written == 24
    # Blocks as arrays: rows are samples, columns channels / hotspots.
    force, stress = ours[4 * 5].message, ours[4 * 5 + 1].message
    assert block_array(force).shape == (100, 6)
    np.testing.assert_array_equal(block_array(force)[:, 2], written[20][2].data_n[2::6])
    np.testing.assert_array_equal(block_array(stress)[7, :], written[21][2].data_pa[49:56])
    with pytest.raises(RecordingError, match="not a block"):
        block_array(ours[4 * 5 + 2].message)
    assert writer.status.bytes_written == os.path.getsize(mcap_file)


def test_file_follows_the_mcap_ros2_profile(tmp_path):
    record(tmp_path / "bag", 2)
    with open(tmp_path / "bag" / "bag_0.mcap", "rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
    schemas = {s.name: s for s in summary.schemas.values()}
    assert set(schemas) == set(ref.TOPIC_TYPES.values())
    assert {s.encoding for s in schemas.values()} == {"ros2msg"}
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr"
        assert summary.schemas[channel.schema_id].name == ref.TOPIC_TYPES[channel.topic]
        assert channel.metadata["topic_type_hash"] == ref.rosidl_type_hash(
            ref.TOPIC_TYPES[channel.topic])
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"])[0]["depth"] == 100


def test_publish_time_is_the_receive_time_for_a_type_without_header(tmp_path):
    writer = BagWriter(str(tmp_path / "b"))
    writer.add_topic(topic_info("/chatter", "std_msgs/msg/String"))
    cdr = bytes(STORE.serialize_cdr(STORE.types["std_msgs/msg/String"](data="hi"),
                                    "std_msgs/msg/String"))
    writer.write("/chatter", cdr, 42)
    writer.close()
    (message,) = read_messages(str(tmp_path / "b"))
    assert (message.log_time_ns, message.publish_time_ns, message.message.data) == (42, 42, "hi")


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_chunks_close_at_the_configured_size(tmp_path, compression):
    # Force blocks only: every CDR message has the same length L, so a chunk holds
    # k = ceil(C / (31 + L)) messages (closed once its content reaches C).
    cdr_length = len(STORE.serialize_cdr(ref.sample_messages(STORE, 0)["/bogie/forces"],
                                         "bogie_msgs/msg/ForceBlock"))
    chunk_size = 3 * (MESSAGE_RECORD_OVERHEAD + cdr_length) - 10
    writer, written = record(tmp_path / "b", 20, RecordingSettings(
        compression=compression, chunk_size_bytes=chunk_size), topics=["/bogie/forces"])
    with open(tmp_path / "b" / "b_0.mcap", "rb") as stream:
        indexes = make_reader(stream).get_summary().chunk_indexes
    assert len(indexes) == math.ceil(20 / 3) == writer.status.chunks_written
    assert {i.compression for i in indexes} == {"" if compression == "none" else compression}
    if compression != "none":
        assert all(i.compressed_size < i.uncompressed_size for i in indexes)


def test_chunk_closes_at_its_age_limit_and_is_then_readable(tmp_path):
    now = [0]
    writer = BagWriter(str(tmp_path / "b"), RecordingSettings(chunk_max_age_s=1.0),
                       clock=lambda: now[0])
    writer.add_topic(topic_info("/bogie/forces", "bogie_msgs/msg/ForceBlock"))
    msg = ref.sample_messages(STORE, 0)["/bogie/forces"]
    writer.write("/bogie/forces", bytes(STORE.serialize_cdr(msg, ref.TOPIC_TYPES[
        "/bogie/forces"])), T0_NS)
    path = str(tmp_path / "b" / "b_0.mcap")
    with pytest.warns(RuntimeWarning, match="ends early"):
        assert list(read_messages(path)) == []
    now[0] = 999_999_999
    assert not writer.flush_if_due()
    now[0] = 1_000_000_000
    assert writer.flush_if_due()
    with pytest.warns(RuntimeWarning):
        (back,) = read_messages(path)  # the writer is still open: no footer yet
    ref.assert_same_message(msg, back.message)
    writer.close()


def test_split_by_duration_starts_a_file_each_period(tmp_path):
    # 4 messages per round, 25 ms apart: 40 messages span 0..0.975 s; with 0.3 s files
    # the splits come at 0.3, 0.6 and 0.9 s: files of 12, 12, 12 and 4 messages.
    bag = tmp_path / "b"
    writer, written = record(bag, 10, RecordingSettings(split_duration_s=0.3))
    files = yaml.safe_load((bag / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]["files"]
    assert [f["message_count"] for f in files] == [12, 12, 12, 4]
    assert [f["path"] for f in files] == [f"b_{i}.mcap" for i in range(4)]
    assert writer.status.split_count == 3
    assert all(is_complete(str(bag / f["path"])) for f in files)
    with Rosbag2Reader(bag) as reader:
        got = [(c.topic, t) for c, t, _ in reader.messages()]
    assert got == [(topic, log_ns) for topic, log_ns, _ in written]


def test_split_by_size_keeps_every_file_complete_and_the_order(tmp_path):
    bag = tmp_path / "b"
    split = 20_000
    writer, written = record(bag, 12, RecordingSettings(chunk_size_bytes=4096,
                                                        split_size_bytes=split))
    files = [bag / p for p in yaml.safe_load((bag / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"]["relative_file_paths"]]
    assert len(files) > 2 and writer.status.split_count == len(files) - 1
    for path in files[:-1]:
        assert os.path.getsize(path) >= split
    assert writer.status.bytes_written == sum(os.path.getsize(p) for p in files)
    with AnyReader([bag]) as reader:
        got = [(c.topic, t, reader.deserialize(raw, c.msgtype))
               for c, t, raw in reader.messages()]
    assert [(t, n) for t, n, _ in got] == [(t, n) for t, n, _ in written]
    for (_, _, a), (_, _, b) in zip(written, got):
        ref.assert_same_message(a, b)


def chunk_ends(path):
    """(end offset of each chunk, log time of its last message), from mcap's summary."""
    with open(path, "rb") as stream:
        indexes = make_reader(stream).get_summary().chunk_indexes
    return [(i.chunk_start_offset + i.chunk_length, i.message_end_time) for i in indexes]


def test_truncated_file_reads_up_to_its_last_complete_chunk_and_recovers(tmp_path):
    bag = tmp_path / "b"
    _, written = record(bag, 10, RecordingSettings(chunk_size_bytes=8000))
    path = bag / "b_0.mcap"
    data = path.read_bytes()
    ends = chunk_ends(path)
    assert len(ends) >= 5
    cuts = [ends[0][0] - 1, ends[1][0], ends[2][0] + 7, (ends[3][0] + ends[4][0]) // 2,
            ends[-1][0] + 3, len(data) - 1, 20]
    for cut in cuts:
        cut_path = tmp_path / f"cut_{cut}.mcap"
        cut_path.write_bytes(data[:cut])
        last = max((t for end, t in ends if end <= cut), default=-1)
        expected = [(n, t) for n, t, _ in written if t <= last]
        with pytest.warns(RuntimeWarning, match="ends early"):
            got = list(read_messages(str(cut_path)))
        assert [(m.topic, m.log_time_ns) for m in got] == expected, cut
        with pytest.raises(TruncatedBagError, match=cut_path.name):
            list(read_messages(str(cut_path), strict=True))
        if not expected:
            continue
        fixed = tmp_path / f"fixed_{cut}.mcap"
        with pytest.warns(RuntimeWarning):
            summary = recover(str(cut_path), str(fixed))
        assert summary.message_count == len(expected)
        # The recovered file has a summary and footer: the indexed readers read it.
        back = [(n, t, m) for n, t, _, m in ref.mcap_ros2_messages(fixed)]
        assert [(n, t) for n, t, _ in back] == expected
        for (_, _, a), (_, _, b) in zip(written, back):
            ref.assert_same_message(a, b)
        with Rosbag2Reader(fixed) as reader:
            assert reader.message_count == len(expected)


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_a_damaged_chunk_ends_the_readable_part(tmp_path, compression):
    # Zeros over the middle of the third chunk (as a crashed file system may leave):
    # decompression or the chunk's CRC fails; the two chunks before it still read.
    bag = tmp_path / "b"
    _, written = record(bag, 10, RecordingSettings(chunk_size_bytes=8000,
                                                   compression=compression))
    path = bag / "b_0.mcap"
    ends = chunk_ends(path)
    data = bytearray(path.read_bytes())
    middle = (ends[1][0] + ends[2][0]) // 2
    data[middle:middle + 64] = bytes(64)
    path.write_bytes(bytes(data))
    with pytest.warns(RuntimeWarning, match="damaged"):
        got = [(m.topic, m.log_time_ns) for m in read_messages(str(path))]
    assert got == [(n, t) for n, t, _ in written if t <= ends[1][1]]


def test_recover_bag_makes_a_killed_folder_readable_by_rosbags(tmp_path):
    bag = tmp_path / "b"
    writer, written = record(bag, 10, RecordingSettings(chunk_size_bytes=6000,
                                                        split_size_bytes=30_000), close=False)
    # The state a SIGKILL leaves: last file without footer, metadata.yaml stale.
    on_disk = writer.status.file_path
    assert not is_complete(on_disk)
    with pytest.warns(RuntimeWarning):
        readable = [(m.topic, m.log_time_ns) for m in read_messages(str(bag))]
    assert readable == [(n, t) for n, t, _ in written[:len(readable)]]
    assert 0 < len(readable) < len(written)
    with pytest.warns(RuntimeWarning):
        assert recover_bag(str(bag)) == [on_disk]
    assert is_complete(on_disk) and os.path.exists(on_disk + ".truncated")
    with AnyReader([bag]) as reader:
        assert reader.message_count == len(readable)
        assert [(c.topic, t) for c, t, _ in reader.messages()] == readable


def test_bad_settings_and_misuse_are_clear_errors(tmp_path):
    for kwargs, name in [({"compression": "gzip"}, "compression"),
                         ({"chunk_size_bytes": 0}, "chunk_size_bytes"),
                         ({"chunk_size_bytes": 1.5}, "chunk_size_bytes"),
                         ({"split_size_bytes": -1}, "split_size_bytes"),
                         ({"chunk_max_age_s": float("nan")}, "chunk_max_age_s"),
                         ({"split_duration_s": -2.0}, "split_duration_s")]:
        with pytest.raises(RecordingError, match=name):
            RecordingSettings(**kwargs)
    writer = BagWriter(str(tmp_path / "b"))
    with pytest.raises(RecordingError, match="exists already"):
        BagWriter(str(tmp_path / "b"))
    with pytest.raises(RecordingError, match="not declared"):
        writer.write("/x", b"\x00\x01\x00\x00", 1)
    writer.add_topic(topic_info("/bogie/forces", "bogie_msgs/msg/ForceBlock"))
    with pytest.raises(RecordingError, match="differs"):
        writer.add_topic(topic_info("/bogie/forces", "bogie_msgs/msg/StressBlock"))
    writer.close()
    with pytest.raises(RecordingError, match="closed"):
        writer.write("/bogie/forces", b"\x00\x01\x00\x00", 1)
    with pytest.raises(RecordingError, match="no such"):
        list(read_messages(str(tmp_path / "nothing")))


def test_topic_selection():
    everything = TopicSelection()
    assert everything.takes("/bogie/forces") and everything.takes("/rosout")
    listed = TopicSelection(topics=("/bogie/forces",), pattern=r"/bogie/stre.*",
                            exclude=r"/bogie/stress_debug")
    assert [listed.takes(t) for t in ("/bogie/forces", "/bogie/stress", "/bogie/stress_debug",
                                      "/diagnostics", "/x/bogie/forces")] == [
        True, True, False, False, False]
    assert not TopicSelection(exclude=r"/rosout|/parameter_events").takes("/rosout")
    # Hidden topics (rosbag2's rule): only when listed or asked for.
    assert not everything.takes("/bogie/_debug") and not everything.takes("/_hidden")
    assert TopicSelection(include_hidden=True).takes("/bogie/_debug")
    assert TopicSelection(topics=("/bogie/_debug",)).takes("/bogie/_debug")
    with pytest.raises(RecordingError, match="pattern"):
        TopicSelection(pattern="(")
    with pytest.raises(RecordingError, match="topics"):
        TopicSelection(topics=("bogie/forces",))


def _forces(i: int) -> bytes:
    return bytes(STORE.serialize_cdr(ref.sample_messages(STORE, i)["/bogie/forces"], ref.TOPIC_TYPES["/bogie/forces"]))


def forces_writer(bag_dir, settings: RecordingSettings, n_messages: int, close: bool) -> BagWriter:
    """A bag of ``n_messages`` force blocks (closed, or left open for more)."""
    writer = BagWriter(str(bag_dir), settings)
    writer.add_topic(topic_info("/bogie/forces", "bogie_msgs/msg/ForceBlock"))
    for i in range(n_messages):
        writer.write("/bogie/forces", _forces(i), T0_NS + i * STEP_NS)
    if close:
        writer.close()
    return writer


def test_a_full_disk_drops_counts_and_records_again_when_space_returns(tiny_tmpfs):
    """A real full disk (a 1 MiB tmpfs): writes fail, nothing raises, messages are dropped and
    counted; the abandoned file reads back up to its last complete chunk; once space is freed
    the writer goes on in the next file, and every message it reports written reads back."""
    disk = tiny_tmpfs(1 << 20)
    filler = disk / "filler"
    filler.write_bytes(b"\0" * (700 << 10))                     # another program took most of it
    writer = BagWriter(str(disk / "run"), RecordingSettings(chunk_size_bytes=64 << 10))
    writer.add_topic(topic_info("/bogie/forces", "bogie_msgs/msg/ForceBlock"))
    results = [writer.write("/bogie/forces", _forces(i), T0_NS + i * STEP_NS) for i in range(200)]
    status = writer.status
    assert not all(results) and status.failure and "No space left" in status.failure
    assert status.messages_dropped == results.count(False) > 0 and status.failures == 1
    assert not writer.retry()                                    # still full
    # the metadata writes that failed left the last good metadata.yaml and no metadata.yaml.tmp
    assert sorted(p.name for p in (disk / "run").iterdir()) == ["metadata.yaml", "run_0.mcap"]
    assert yaml.safe_load((disk / "run" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    filler.unlink()
    assert writer.retry() and not writer.status.failure           # space is back
    for i in range(200, 210):
        assert writer.write("/bogie/forces", _forces(i), T0_NS + i * STEP_NS)
    writer.close()
    files = sorted(p.name for p in (disk / "run").glob("*.mcap"))
    assert files == ["run_0.mcap", "run_1.mcap"] and not is_complete(str(disk / "run" / files[0]))
    with pytest.warns(RuntimeWarning, match="ends early"):
        back = [m.message.sequence for m in read_messages(str(disk / "run"))]
    assert back[-10:] == list(range(200, 210))
    assert len(back) <= writer.status.messages_written and set(back) <= set(range(210))


def test_retention_keeps_the_output_folder_under_its_limit(tmp_path):
    """max_total_bytes: the oldest closed files of every bag in output_dir go first, never the
    open one nor anything that is not a recorded file; a bag left without files disappears."""
    out = tmp_path / "bags"
    out.mkdir()
    (out / "fatigue.ckpt").write_bytes(b"\1" * 300_000)             # a checkpoint beside the bags
    settings = RecordingSettings(split_size_bytes=100_000, max_total_bytes=400_000)
    forces_writer(out / "old", settings, 60, close=True)
    writer = forces_writer(out / "new", settings, 0, close=False)
    sizes = []
    for i in range(300):
        writer.write("/bogie/forces", _forces(i), T0_NS + i * STEP_NS)
        sizes.append(sum(p.stat().st_size for p in out.glob("*/*.mcap")))
    assert max(sizes) <= 400_000 + 60_000          # the limit, give or take the message that splits
    assert writer.status.files_deleted > 0 and not (out / "old").exists()
    assert (out / "fatigue.ckpt").stat().st_size == 300_000
    writer.close()
    kept = yaml.safe_load((out / "new" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert set(kept["relative_file_paths"]) == {p.name for p in (out / "new").glob("*.mcap")}
    assert "new_0.mcap" not in kept["relative_file_paths"]
    assert [m.message.sequence for m in read_messages(str(out / "new"))][-1] == 299
    with pytest.raises(RecordingError, match="max_total_bytes"):
        RecordingSettings(max_total_bytes=100_000)                 # no splitting: nothing to delete


def test_retention_by_age_deletes_the_closed_files_older_than_the_limit(tmp_path):
    """max_age_s: every closed file last written longer ago than the limit goes (whatever the
    size), at a split and when asked; the open one and the files within the limit stay, and
    so does anything that is not a recorded file, however old."""
    out = tmp_path / "bags"
    out.mkdir()
    checkpoint = out / "fatigue.ckpt"
    checkpoint.write_bytes(b"\1" * 1000)
    settings = RecordingSettings(split_size_bytes=100_000, max_age_s=3600.0)
    forces_writer(out / "old", settings, 60, close=True)
    writer = forces_writer(out / "new", settings, 60, close=False)
    files = sorted(out.glob("*/*.mcap"), key=lambda p: p.stat().st_mtime)
    open_file = out / "new" / f"new_{writer.status.split_count}.mcap"
    assert len(files) >= 5 and writer.status.files_deleted == 0       # nothing is old yet
    now = time.time()
    aged = [p for p in files if p.parent.name == "old"] + [out / "new" / "new_0.mcap", open_file]
    for path in aged + [checkpoint]:
        os.utime(path, (now - 7200.0, now - 7200.0))                   # two hours ago
    assert writer.apply_retention() == ""
    left = set(out.glob("*/*.mcap"))
    assert left == set(files) - set(aged) | {open_file}               # the open file stays
    assert not (out / "old").exists() and checkpoint.exists()
    assert writer.status.files_deleted == len(aged) - 1
    for i in range(60, 120):                          # splits: the files within the limit stay
        writer.write("/bogie/forces", _forces(i), T0_NS + i * STEP_NS)
    assert set(out.glob("*/*.mcap")) >= left and writer.status.files_deleted == len(aged) - 1
    writer.close()
    kept = yaml.safe_load((out / "new" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert set(kept["relative_file_paths"]) == {p.name for p in (out / "new").glob("*.mcap")}
    with pytest.raises(RecordingError, match="max_age_s"):
        RecordingSettings(max_age_s=-1.0)


def test_an_unwritable_output_folder_is_one_error_at_start(tmp_path):
    with pytest.raises(RecordingError, match="cannot create it"):
        BagWriter("/proc/bogie/run")
