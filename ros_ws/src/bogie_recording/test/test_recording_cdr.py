"""bogie_recording.cdr against mcap-ros2-support's decoder: the CDR bytes Fast DDS wrote into the
sample bag, and payloads that mcap-ros2-support's own encoder wrote for definitions with
every kind of field (and a field added to ForceBlock)."""
import io
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer

from bogie_recording.bag_reader import read_messages
from bogie_recording.cdr import CdrError, decoder_for

REPO = Path(__file__).resolve().parents[4]
SAMPLE_BAG = REPO / "bags" / "samples" / "indentation_50kmh"
MSG_DIR = REPO / "ros_ws" / "src" / "bogie_msgs" / "msg"
SEP = "=" * 80
HEADER = f"\n{SEP}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n" \
         f"{SEP}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"


def assert_same(ours, theirs, where="message"):
    """Field by field: numpy arrays against lists (or bytes), nested messages recursively."""
    if hasattr(theirs, "__slots__") and not isinstance(theirs, (str, bytes)):
        names = [n for n in theirs.__slots__ if not n.startswith("_")]
        assert sorted(names) == sorted(vars(ours)), where
        for name in names:
            assert_same(getattr(ours, name), getattr(theirs, name), f"{where}.{name}")
    elif isinstance(ours, np.ndarray):
        expected = np.frombuffer(theirs, np.uint8) if isinstance(theirs, bytes) else np.asarray(theirs)
        kind = {"u": "i"}.get                           # signed or unsigned: both integers
        assert kind(ours.dtype.kind, ours.dtype.kind) == kind(expected.dtype.kind, expected.dtype.kind) \
            or expected.size == 0, where
        np.testing.assert_array_equal(ours, expected, err_msg=where)
    elif isinstance(theirs, list) and theirs and hasattr(theirs[0], "__slots__"):
        assert len(ours) == len(theirs), where
        for i, (a, b) in enumerate(zip(ours, theirs)):
            assert_same(a, b, f"{where}[{i}]")
    else:
        assert ours == theirs, where


def test_every_message_of_the_sample_bag_decodes_as_mcap_ros2_does():
    ours = list(read_messages(str(SAMPLE_BAG), numpy_arrays=True))
    theirs = list(read_messages(str(SAMPLE_BAG)))
    types = {m.type_name for m in ours}
    assert {"bogie_msgs/msg/ForceBlock", "bogie_msgs/msg/StressBlock", "bogie_msgs/msg/FatigueState",
            "diagnostic_msgs/msg/DiagnosticArray"} <= types
    assert len(ours) == len(theirs) > 20
    for a, b in zip(ours, theirs):
        assert a[:3] == b[:3]
        assert_same(a.message, b.message, a.type_name)
    force = next(m.message for m in ours if m.type_name.endswith("ForceBlock"))
    assert force.data_n.dtype == np.float64 and force.data_n.size == force.n_samples * len(force.channel_names)
    assert not force.data_n.flags.writeable           # a view of the payload, not a copy


EVERY_KIND = """# every kind of field ROS 2 messages have
int8 CONSTANT=3
string NAME="x" # a string constant
bool flag
byte raw
char letter
int8 i8
uint8 u8
int16 i16
uint16 u16
int32 i32
uint32 u32
int64 i64
uint64 u64
float32 f32
float64 f64
string text
string<=8 bounded_text
float64[3] fixed
int16[] sequence
float32[<=4] bounded
uint8[] raw_bytes
string[] words
string[2] pair
std_msgs/Header header
builtin_interfaces/Time[] times
Inner[2] inners
""" + f"{SEP}\nMSG: test_msgs/Inner\nuint8 tag\nfloat64[] values\nstring name\n" + HEADER.lstrip("\n")

VALUE = {"flag": True, "raw": 7, "letter": 65, "i8": -5, "u8": 250, "i16": -300, "u16": 60000, "i32": -70000,
         "u32": 4_000_000_000, "i64": -2 ** 40, "u64": 2 ** 63 + 5, "f32": 1.5, "f64": -2.25e-300, "text": "Größe",
         "bounded_text": "short", "fixed": [1.0, 2.0, 3.0], "sequence": [1, -2, 3], "bounded": [0.5],
         "raw_bytes": b"\x00\x01\xff", "words": ["a", "", "ccc"], "pair": ["left", "right"],
         "header": {"stamp": {"sec": 12, "nanosec": 34}, "frame_id": "leading_bogie"},
         "times": [{"sec": 1, "nanosec": 2}, {"sec": 3, "nanosec": 4}],
         "inners": [{"tag": 1, "values": [1.0, 2.0], "name": "one"}, {"tag": 2, "values": [], "name": ""}]}


def encoded(type_name, definition, value):
    """(payload, mcap-ros2-support's decoding of it) for one message written by its encoder."""
    stream = io.BytesIO()
    writer = Writer(stream)
    schema = writer.register_msgdef(type_name, definition)
    writer.write_message("/t", schema, value, log_time=0, publish_time=0)
    writer.finish()
    stream.seek(0)
    ((_, _, message, decoded),) = make_reader(stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages()
    return message.data, decoded


def test_every_kind_of_field_as_mcap_ros2_writes_it():
    payload, theirs = encoded("test_msgs/msg/Kinds", EVERY_KIND, VALUE)
    ours = decoder_for(EVERY_KIND, "test_msgs/msg/Kinds")(payload)
    assert_same(ours, theirs)
    assert ours.text == "Größe" and ours.u64 == 2 ** 63 + 5 and ours.inners[0].values.tolist() == [1.0, 2.0]


def test_a_field_added_to_force_block_changes_nothing_else():
    """A vehicle identity added to ForceBlock (a string and a uint64 before the data): the
    offsets follow from the definition, the arrays still come out exact."""
    definition = (MSG_DIR / "ForceBlock.msg").read_text().replace(
        "uint64 sequence", "string vehicle_id\nuint64 odometer_m\nuint64 sequence") + HEADER
    value = {"header": {"stamp": {"sec": 5, "nanosec": 6}, "frame_id": "b"}, "source_name": "/dyn",
             "run_id": "0b3e-run", "vehicle_id": "5M-0042", "odometer_m": 123456, "sequence": 9,
             "sample_period_s": 1e-3, "n_samples": 2, "channel_names": list("abcdef"),
             "data_n": list(np.arange(12.0) * 1e3 + 0.125), "speed_m_s": 20.0, "distance_m": 1.5}
    payload, theirs = encoded("bogie_msgs/msg/ForceBlock", definition, value)
    ours = decoder_for(definition, "bogie_msgs/msg/ForceBlock")(payload)
    assert_same(ours, theirs)
    assert ours.run_id == "0b3e-run"
    np.testing.assert_array_equal(ours.data_n, value["data_n"])


def test_bad_payloads_are_one_error():
    definition = (MSG_DIR / "ForceBlock.msg").read_text() + HEADER
    decode = decoder_for(definition, "bogie_msgs/msg/ForceBlock")
    payload, _ = encoded("bogie_msgs/msg/ForceBlock", definition, {
        "header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": ""}, "sequence": 0, "sample_period_s": 1e-3,
        "n_samples": 100, "channel_names": list("abcdef"), "data_n": [1.0] * 600, "speed_m_s": 0.0,
        "distance_m": 0.0})
    for cut in (2, 20, 100, len(payload) - 9):
        with pytest.raises(CdrError, match="ForceBlock"):
            decode(payload[:cut])
    with pytest.raises(CdrError, match="not a plain CDR payload"):
        decode(b"\x00\x07" + payload[2:])
    with pytest.raises(CdrError, match="Missing.*not defined"):
        decoder_for("Missing thing\n", "a/Msg")
