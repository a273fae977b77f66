"""The reader's fast path (a chunk's messages of one channel and size decoded at once,
``bogie_recording.cdr_batch``) against mcap-ros2-support's decoder of the same files, written
by mcap-ros2-support's own writer: runs of equal blocks, and every case where it must fall
back to one message at a time (sizes mixed in a chunk, topics interleaved, strings or lengths
that differ under one size, a cut chunk, a chunk failing its CRC, big-endian payloads), and
small chunks gathered into one buffer (the live recorder's chunks closed each second)."""
import os
import struct
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer

from bogie_recording import bag_reader
from bogie_recording.bag_reader import TruncatedBagError, _walk, iter_raw_records, read_messages
from bogie_recording.cdr import decoder_for
from bogie_recording.cdr_batch import batch_decoder_for

sys.path.insert(0, os.path.dirname(__file__))
from test_recording_cdr import EVERY_KIND, HEADER, MSG_DIR, VALUE, assert_same  # noqa: E402

FORCE_TYPE = "bogie_msgs/msg/ForceBlock"
FORCE_DEFINITION = (MSG_DIR / "ForceBlock.msg").read_text() + HEADER
# EVERY_KIND without its sequence and array of nested messages (their layout varies per message)
FLAT_KINDS = EVERY_KIND.replace("builtin_interfaces/Time[] times\n", "").replace("Inner[2] inners\n", "")
FLAT_VALUE = {k: v for k, v in VALUE.items() if k not in ("times", "inners")}


def force_block(k: int, n_samples: int = 100, run_id: str = "run-1", frame_id: str = "leading_bogie") -> dict:
    rng = np.random.default_rng(k)
    return {"header": {"stamp": {"sec": 100 + k // 10, "nanosec": (k % 10) * 10 ** 8}, "frame_id": frame_id},
            "source_name": "/dynamics_node", "run_id": run_id, "sequence": k, "sample_period_s": 1e-3,
            "n_samples": n_samples, "channel_names": [f"c{i}" for i in range(6)],
            "data_n": list(6e4 + 1e3 * rng.standard_normal(6 * n_samples)), "speed_m_s": 20.0 + k,
            "distance_m": 0.5 * k}


def write(path: Path, messages, compression=CompressionType.ZSTD, chunk_size=1 << 20) -> Path:
    """``messages``: (topic, type name, definition, value) in order, one schema per type."""
    with open(path, "wb") as stream:
        writer = Writer(stream, chunk_size=chunk_size, compression=compression)
        schemas = {}
        for k, (topic, type_name, definition, value) in enumerate(messages):
            if type_name not in schemas:
                schemas[type_name] = writer.register_msgdef(type_name, definition)
            writer.write_message(topic, schemas[type_name], value, log_time=10 * k, publish_time=10 * k + 1, sequence=k)
        writer.finish()
    return path


def assert_as_mcap_ros2(path: Path, topics=None) -> list:
    """Every message of the file, ours (numpy) equal to mcap-ros2-support's, in the same order."""
    ours = list(read_messages(str(path), topics=topics, numpy_arrays=True))
    theirs = list(read_messages(str(path), topics=topics))
    assert len(ours) == len(theirs) > 0
    for a, b in zip(ours, theirs):
        assert a[:3] == b[:3] and a.type_name == b.type_name
        assert_same(a.message, b.message, a.type_name)
    return ours


def batched(recorded) -> bool:
    """Whether a force block came out of the fast path (its data a row of a numpy view of the
    chunk, where one by one it is a view of the message's memoryview)."""
    return isinstance(recorded.message.data_n.base, np.ndarray)


def test_a_chunk_of_equal_blocks_decodes_at_once_as_mcap_ros2_does(tmp_path):
    path = write(tmp_path / "f.mcap", [("/bogie/forces", FORCE_TYPE, FORCE_DEFINITION, force_block(k))
                                      for k in range(50)]
                 + [("/kinds", "test_msgs/msg/Kinds", FLAT_KINDS, dict(FLAT_VALUE, i32=-k, f64=0.5 * k))
                    for k in range(10)])
    ours = assert_as_mcap_ros2(path)
    forces = [m for m in ours if m.topic == "/bogie/forces"]
    assert all(batched(m) for m in forces)
    assert [m.message.sequence for m in forces] == list(range(50))
    assert not forces[0].message.data_n.flags.writeable and forces[0].message.data_n.dtype == np.float64
    assert forces[3].message.channel_names is not forces[4].message.channel_names    # a list each
    kinds = [m.message for m in ours if m.topic == "/kinds"]
    assert [m.i32 for m in kinds] == [-k for k in range(10)] and kinds[2].text == "Größe"


def test_mixed_sizes_interleaved_topics_and_nested_sequences_fall_back_where_they_must(tmp_path):
    """Blocks of 100 and 37 samples, a topic of another type between them, diagnostics-like
    messages whose layout varies (a sequence of nested messages): each message as mcap-ros2
    decodes it; the blocks that do form groups are still decoded at once."""
    messages = []
    for k in range(60):
        messages.append(("/bogie/forces", FORCE_TYPE, FORCE_DEFINITION, force_block(k, 37 if k % 3 == 2 else 100)))
        if k % 4 == 0:
            messages.append(("/every", "test_msgs/msg/Kinds", EVERY_KIND, dict(VALUE, u16=k)))
    path = write(tmp_path / "f.mcap", messages)
    ours = assert_as_mcap_ros2(path)
    assert any(batched(m) for m in ours if m.topic == "/bogie/forces")
    assert [m.message.sequence for m in ours if m.topic == "/bogie/forces"] == list(range(60))
    assert_as_mcap_ros2(path, topics=["/bogie/forces"])


@pytest.mark.parametrize("change", ["run_id", "lengths"])
def test_one_size_with_other_strings_or_lengths_is_decoded_one_by_one(tmp_path, change):
    """Same payload size, not the same layout or strings: a restarted source (another run id of
    the same length) or two strings whose lengths trade places (CDR pads both to 12 bytes)."""
    def block(k):
        if change == "run_id":
            return force_block(k, run_id="run-1" if k < 7 else "run-2")
        return force_block(k, run_id="ab" if k % 2 else "abcdef", frame_id="abcdef" if k % 2 else "ab")
    path = write(tmp_path / "f.mcap", [("/bogie/forces", FORCE_TYPE, FORCE_DEFINITION, block(k)) for k in range(12)])
    ours = assert_as_mcap_ros2(path)
    assert len({len(body) for op, body in iter_raw_records(str(path)) if op == 5}) == 1    # one size
    assert not any(batched(m) for m in ours)
    if change == "run_id":
        assert [m.message.run_id for m in ours] == ["run-1"] * 7 + ["run-2"] * 5
    else:
        assert [m.message.header.frame_id for m in ours[:2]] == ["ab", "abcdef"]


def messages_per_chunk(path: Path, monkeypatch) -> list[int]:
    """The message records of each chunk of a file (chunks not gathered: each its own buffer)."""
    with monkeypatch.context() as patch:
        patch.setattr(bag_reader, "GATHER_BYTES", 0)
        return [sum(count for op, _, _, count, _ in frames if op == 5) for _, frames in _walk(str(path), False)]


def test_a_cut_chunk_and_a_chunk_failing_its_crc_end_the_read_after_the_whole_chunks(tmp_path, monkeypatch):
    blocks = [("/bogie/forces", FORCE_TYPE, FORCE_DEFINITION, force_block(k)) for k in range(40)]
    path = write(tmp_path / "f.mcap", blocks, compression=CompressionType.NONE, chunk_size=50_000)
    whole = path.read_bytes()
    reference = assert_as_mcap_ros2(path)
    per_chunk = messages_per_chunk(path, monkeypatch)
    ends = list(np.cumsum([n for n in per_chunk if n]))          # messages read up to each chunk's end
    first = ends[0]
    assert 4 <= first and len(ends) > 3

    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole[:len(whole) // 2])
    with pytest.warns(RuntimeWarning, match="ends early"):
        got = list(read_messages(str(cut), numpy_arrays=True))
    assert len(got) in ends[:-1]
    for a, b in zip(got, reference):
        assert a.log_time_ns == b.log_time_ns and np.array_equal(a.message.data_n, b.message.data_n)
    with pytest.raises(TruncatedBagError):
        list(read_messages(str(cut), strict=True, numpy_arrays=True))

    second_chunk = _nth(whole, b"\x06", 2)            # a data byte of the second chunk, flipped
    damaged = bytearray(whole)
    damaged[second_chunk + 3000] ^= 0xFF
    bad = tmp_path / "crc.mcap"
    bad.write_bytes(bytes(damaged))
    with pytest.warns(RuntimeWarning, match="CRC"):
        got = list(read_messages(str(bad), numpy_arrays=True))
    assert len(got) == first and all(np.array_equal(a.message.data_n, b.message.data_n)
                                      for a, b in zip(got, reference))
    with pytest.raises(TruncatedBagError, match="CRC"):
        list(read_messages(str(bad), strict=True, numpy_arrays=True))


def test_big_endian_payloads_decode_at_once_as_one_by_one():
    definition = "int32 sec\nuint32 nanosec\nstring name\nfloat64[] values\n"
    decode_one, decode_group = decoder_for(definition, "t/msg/T"), batch_decoder_for(definition, "t/msg/T")
    # encapsulation 0 (big endian); sec, nanosec; "ab" (length 3 with its NUL, 1 pad byte);
    # 2 values (4 pad bytes: doubles align to 8 from the end of the encapsulation)
    payloads = [b"\x00\x00\x00\x00" + struct.pack(">iII", -k, 7 * k, 3) + b"ab\x00\x00" + struct.pack(">I", 2)
                + b"\x00" * 4 + struct.pack(">2d", k + 0.25, -k) for k in range(6)]
    assert len({len(p) for p in payloads}) == 1
    chunk = memoryview(b"".join(b"\xee" * 9 + p for p in payloads))        # records of 9 + size bytes
    size, step = len(payloads[0]), 9 + len(payloads[0])
    group = decode_group(chunk, range(9, 9 + 6 * step, step), size)
    assert group is not None
    for k, message in enumerate(group):
        one = decode_one(payloads[k])
        assert (message.sec, message.nanosec, message.name) == (one.sec, one.nanosec, one.name)
        np.testing.assert_array_equal(message.values, one.values)
        assert message.values.dtype == np.dtype(">f8")
        assert (message.sec, message.name, message.values.tolist()) == (-k, "ab", [k + 0.25, -k])
    listed = decode_group(chunk, [9 + i * step for i in (0, 2, 5, 1)], size)    # any order: a copy
    assert [m.nanosec for m in listed] == [0, 14, 35, 7]


def _nth(data: bytes, opcode: bytes, n: int) -> int:
    """Offset of the body of the ``n``-th record of ``opcode`` in an MCAP file (record framing)."""
    at, seen = 8, 0
    while at < len(data):
        op, length = data[at:at + 1], struct.unpack_from("<Q", data, at + 1)[0]
        if op == opcode:
            seen += 1
            if seen == n:
                return at + 9
        at += 9 + length
    raise AssertionError("no such record")


def test_kept_messages_keep_their_chunk_while_later_chunks_reuse_the_free_buffers(tmp_path, monkeypatch):
    """zstd chunks are decompressed into a per-thread pool of buffers (two chunks gathered in
    one here): a buffer goes back to use only when no message of its chunks is held. Kept
    messages (all of them, or every tenth) read the same after the whole file as when they
    were read."""
    blocks = [("/bogie/forces", FORCE_TYPE, FORCE_DEFINITION, force_block(k)) for k in range(60)]
    path = write(tmp_path / "f.mcap", blocks, chunk_size=20_000)
    monkeypatch.setattr(bag_reader, "GATHER_BYTES", 40_000)
    assert sum(1 for _ in _walk(str(path), False)) > 5                     # many buffers
    expected = [np.asarray(value["data_n"]) for _, _, _, value in blocks]
    assert_as_mcap_ros2(path)                                             # every message kept
    kept = []
    for k, recorded in enumerate(read_messages(str(path), numpy_arrays=True)):
        np.testing.assert_array_equal(recorded.message.data_n, expected[k])
        if k % 10 == 0:
            kept.append((k, recorded))
    for k, recorded in kept:
        assert recorded.message.sequence == k and not recorded.message.data_n.flags.writeable
        np.testing.assert_array_equal(recorded.message.data_n, expected[k])


def test_a_damaged_chunk_length_ends_the_read_without_allocating_it(tmp_path):
    blocks = [("/bogie/forces", FORCE_TYPE, FORCE_DEFINITION, force_block(k)) for k in range(30)]
    whole = bytearray(write(tmp_path / "f.mcap", blocks, chunk_size=50_000).read_bytes())
    second = _nth(bytes(whole), b"\x06", 2) - 9                 # the second chunk's record head
    struct.pack_into("<Q", whole, second + 1, 2 ** 60)          # its length: 1 EiB
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(whole))
    with pytest.warns(RuntimeWarning, match="ends inside a record"):
        got = list(read_messages(str(bad), numpy_arrays=True))
    assert 0 < len(got) < 30 and [m.message.sequence for m in got] == list(range(len(got)))


def test_small_chunks_are_gathered_into_runs_across_chunks_and_read_as_mcap_ros2(tmp_path, monkeypatch):
    """Chunks of 3 force blocks (the live recorder closes a chunk each second) with another
    topic now and then: the chunks' records are framed and decoded together, a run of blocks
    spanning chunks decoded at once, every message as mcap-ros2-support decodes it."""
    messages = []
    for k in range(120):
        messages.append(("/bogie/forces", FORCE_TYPE, FORCE_DEFINITION, force_block(k)))
        if k % 50 == 49:
            messages.append(("/kinds", "test_msgs/msg/Kinds", FLAT_KINDS, dict(FLAT_VALUE, i32=k)))
    path = write(tmp_path / "f.mcap", messages, chunk_size=15_000)
    chunks = messages_per_chunk(path, monkeypatch)
    assert len(chunks) > 25 and max(chunks) <= 4
    walked = list(_walk(str(path), True))
    assert len(walked) < len(chunks) / 10                         # gathered
    assert max(count for _, frames in walked for op, _, _, count, _ in frames if op == 5) > 20
    ours = assert_as_mcap_ros2(path)
    forces = [m for m in ours if m.topic == "/bogie/forces"]
    assert [m.message.sequence for m in forces] == list(range(120)) and all(batched(m) for m in forces)
    assert [m.message.i32 for m in ours if m.topic == "/kinds"] == [49, 99]


def test_a_chunk_whose_records_run_past_its_end_ends_the_read_after_the_chunks_before_it(tmp_path, monkeypatch):
    """The third chunk's last record made one byte longer than the chunk holds (its CRC set to
    none, so only the framing can tell): the two chunks before it are read, whole, then the
    damage is reported, as when each chunk was framed alone."""
    blocks = [("/bogie/forces", FORCE_TYPE, FORCE_DEFINITION, force_block(k)) for k in range(30)]
    path = write(tmp_path / "f.mcap", blocks, compression=CompressionType.NONE, chunk_size=15_000)
    per_chunk = messages_per_chunk(path, monkeypatch)
    whole = bytearray(path.read_bytes())
    body = _nth(bytes(whole), b"\x06", 3)
    struct.pack_into("<I", whole, body + 24, 0)                  # no CRC
    (length,) = struct.unpack_from("<Q", whole, body + 32)       # compression "": records from body + 40
    at = body + 40
    while at + 9 + struct.unpack_from("<Q", whole, at + 1)[0] < body + 40 + length:
        at += 9 + struct.unpack_from("<Q", whole, at + 1)[0]
    struct.pack_into("<Q", whole, at + 1, struct.unpack_from("<Q", whole, at + 1)[0] + 1)
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(whole))
    with pytest.warns(RuntimeWarning, match="runs past the end of its chunk"):
        got = list(read_messages(str(bad), numpy_arrays=True))
    assert [m.message.sequence for m in got] == list(range(per_chunk[0] + per_chunk[1]))
    with pytest.raises(TruncatedBagError, match="runs past"):
        list(read_messages(str(bad), strict=True, numpy_arrays=True))
