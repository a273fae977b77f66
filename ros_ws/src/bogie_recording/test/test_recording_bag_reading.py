"""bogie_recording.bag_reader's own walk over MCAP files, on files the ``mcap`` package wrote:
metadata records, chunks left unopened, topics not asked for left undecoded, and the same
records as mcap's own stream reader (every compression)."""
import io
import warnings

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from bogie_recording.bag_reader import (RecordingError, TruncatedBagError, iter_raw_records, iter_records,
                                       read_messages, read_metadata)

TIME_DEFINITION = "int32 sec\nuint32 nanosec\n"


def write_file(path, compression=CompressionType.ZSTD, chunk_size=200):
    """Two topics (one with a schema our decoder cannot read), three metadata records, small chunks."""
    with open(path, "wb") as stream:
        writer = Writer(stream, chunk_size=chunk_size, compression=compression)
        writer.start(profile="ros2", library="test")
        writer.add_metadata("other", {"a": "1"})
        writer.add_metadata("bogie_fleet", {"vehicle": "V7", "bogie": "trailing"})
        good = writer.register_schema("builtin_interfaces/msg/Time", "ros2msg", TIME_DEFINITION.encode())
        bad = writer.register_schema("x/msg/Broken", "ros2msg", b"Undefined thing\n")
        time_channel = writer.register_channel("/time", "cdr", good)
        broken_channel = writer.register_channel("/broken", "cdr", bad)
        for k in range(40):
            payload = b"\x00\x01\x00\x00" + k.to_bytes(4, "little", signed=True) + (7 * k).to_bytes(4, "little")
            writer.add_message(time_channel, log_time=k, data=payload, publish_time=k + 1, sequence=k)
            writer.add_message(broken_channel, log_time=k, data=b"\x00\x01\x00\x00", publish_time=k, sequence=k)
        writer.add_metadata("bogie_fleet", {"vehicle": "later"})
        writer.finish()
    return path


@pytest.mark.parametrize("compression", [CompressionType.ZSTD, CompressionType.LZ4, CompressionType.NONE])
def test_the_walk_yields_the_records_mcap_reads(tmp_path, compression):
    path = write_file(tmp_path / "f.mcap", compression)
    with open(path, "rb") as stream:
        theirs = [(c.topic, m.log_time, m.publish_time, m.sequence, m.data)
                  for _, c, m in make_reader(stream).iter_messages(log_time_order=False)]
    channels = {}
    ours = []
    for record in iter_records(str(path)):
        if hasattr(record, "topic"):
            channels[record.id] = record.topic
        elif hasattr(record, "channel_id"):
            ours.append((channels[record.channel_id], record.log_time, record.publish_time, record.sequence,
                         record.data))
    assert ours == theirs and len(ours) == 80


def test_only_the_topics_asked_for_are_decoded(tmp_path):
    path = write_file(tmp_path / "f.mcap")
    got = [(m.message.sec, m.message.nanosec, m.publish_time_ns) for m in
           read_messages(str(path), topics=["/time"], numpy_arrays=True)]
    assert got == [(k, 7 * k, k + 1) for k in range(40)]
    with pytest.raises(RecordingError, match="Broken"):        # asked for: its schema is reported
        list(read_messages(str(path), numpy_arrays=True))


def test_metadata_records_are_found_without_opening_a_chunk(tmp_path):
    path = write_file(tmp_path / "f.mcap")
    assert read_metadata(str(path), "bogie_fleet") == {"vehicle": "V7", "bogie": "trailing"}   # the first
    assert read_metadata(str(path), "absent") is None
    opcodes = {opcode for opcode, _ in iter_raw_records(str(path), chunks=False)}
    assert opcodes == {12}                              # metadata only: schemas, channels, messages are in chunks


def test_a_cut_file_gives_its_whole_chunks_then_says_so(tmp_path):
    whole = write_file(tmp_path / "f.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole[:len(whole) // 2])
    with pytest.warns(RuntimeWarning, match="ends early"):
        got = [m.message.sec for m in read_messages(str(cut), topics=["/time"], numpy_arrays=True)]
    assert 0 < len(got) < 40 and got == list(range(len(got)))
    with pytest.raises(TruncatedBagError, match="cut.mcap"):
        list(read_messages(str(cut), topics=["/time"], strict=True, numpy_arrays=True))
    with warnings.catch_warnings():
        warnings.simplefilter("error")                   # quiet: the identity of a damaged bag is optional
        assert read_metadata(str(cut), "bogie_fleet") == {"vehicle": "V7", "bogie": "trailing"}
    foreign = tmp_path / "foreign.mcap"
    foreign.write_bytes(io.BytesIO(b"not an MCAP file at all").getvalue())
    with pytest.warns(RuntimeWarning, match="magic"):
        assert list(read_messages(str(foreign))) == []


def test_a_file_cut_in_its_summary_gives_every_message_then_says_so(tmp_path):
    """The walk stops at the data section's end and checks the footer at the file's end, so a
    file cut anywhere after its last chunk (the summary section, the footer, the magic) still
    gives all its messages and is reported; a whole file is read quietly."""
    path = write_file(tmp_path / "f.mcap")
    whole = path.read_bytes()
    summary_start = _summary_start(whole)
    assert 0 < summary_start < len(whole) - 37
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert [m.message.sec for m in read_messages(str(path), topics=["/time"], numpy_arrays=True)] == list(range(40))
    for end in (summary_start + 5, len(whole) - 30, len(whole) - 3):
        cut = tmp_path / f"cut_{end}.mcap"
        cut.write_bytes(whole[:end])
        with pytest.warns(RuntimeWarning, match="ends early"):
            got = [m.message.sec for m in read_messages(str(cut), topics=["/time"], numpy_arrays=True)]
        assert got == list(range(40))
        with pytest.raises(TruncatedBagError):
            list(read_messages(str(cut), topics=["/time"], strict=True, numpy_arrays=True))


def _summary_start(data: bytes) -> int:
    """The footer's summary_start (MCAP specification, "Footer"): the last 8 + 20 bytes."""
    return int.from_bytes(data[-28:-20], "little")
