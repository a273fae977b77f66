"""bogie_recording.cdr_writer against rclpy's own serialization (rosidl + Fast DDS's CDR): the
bytes of ``rclpy.serialization.serialize_message`` of the same message, byte for byte but for
the padding (rclpy leaves pad bytes uninitialised: whatever the buffer held; ours are 0), read
back by rclpy's ``deserialize_message``, mcap-ros2-support's decoder and bogie_recording.cdr."""
import numpy as np
import pytest
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import deserialize_message, serialize_message

from bogie_common.message_arrays import set_array
from bogie_msgs.msg import FatigueState, ForceBlock, StressBlock, StressEnvelope
from bogie_recording import cdr_writer
from bogie_recording.cdr import CdrError, decoder_for
from bogie_recording.cdr_writer import encoder_for
from bogie_recording.message_definitions import full_message_definition

TYPES = {"StressBlock": StressBlock, "ForceBlock": ForceBlock, "StressEnvelope": StressEnvelope,
         "FatigueState": FatigueState}


def name_of(kind):
    return f"bogie_msgs/msg/{kind}"


def encoder(kind):
    return encoder_for(full_message_definition(name_of(kind)), name_of(kind))


def pads(kind, message):
    """Positions of the pad bytes of our encoding (they change when the writer's pad bytes do)."""
    zero = encoder(kind)(message)
    saved = cdr_writer._PADS
    try:
        cdr_writer._PADS = tuple(b"\xff" * k for k in range(8))
        marked = encoder(kind)(message)
    finally:
        cdr_writer._PADS = saved
    assert len(marked) == len(zero)
    return np.frombuffer(marked, np.uint8) != np.frombuffer(zero, np.uint8)


def random_message(kind, rng, n=None):
    """A message of ``kind`` with every field set: strings of odd lengths (unaligned fields
    after them), arrays of random values, stamps, counters."""
    msg = TYPES[kind]()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9))
    msg.header.frame_id = "leading_bogie"[:int(rng.integers(0, 14))]
    n = int(rng.integers(0, 9)) if n is None else n
    hotspots = int(rng.integers(1, 6))
    text = ["", "a", "run-ü", "/dynamics_node", "0123456789abcdef-uuid"]
    for name, field_type in msg.get_fields_and_field_types().items():
        if name == "header":
            continue
        if field_type == "string":
            setattr(msg, name, text[int(rng.integers(0, len(text)))])
        elif field_type == "sequence<string>":
            setattr(msg, name, [f"ch{k}" * (k + 1) for k in range(int(rng.integers(0, 7)))])
        elif field_type == "sequence<double>":
            set_array(msg, name, rng.normal(0.0, 1e8, n * hotspots), "d")
        elif field_type == "sequence<float>":
            set_array(msg, name, rng.normal(0.0, 1e8, n * hotspots).astype(np.float32), "f")
        elif field_type == "sequence<uint32>":
            set_array(msg, name, rng.integers(0, 2**32, hotspots, dtype=np.uint32), "I")
        elif field_type == "double":
            setattr(msg, name, float(rng.normal(0.0, 1e3)))
        elif field_type in ("uint32", "uint64"):
            setattr(msg, name, int(rng.integers(0, 2**31)) * (2**32 + 1 if field_type == "uint64" else 1))
        else:
            raise AssertionError(f"{kind}.{name}: {field_type} not covered by the test")
    return msg


@pytest.mark.parametrize("kind", sorted(TYPES))
@pytest.mark.parametrize("seed", range(6))
def test_the_bytes_of_rclpys_serialization_of_the_same_message(kind, seed):
    msg = random_message(kind, np.random.default_rng(seed))
    ours, theirs = encoder(kind)(msg), serialize_message(msg)
    pad = pads(kind, msg)
    # rclpy's FatigueState carries 24 trailing bytes beyond its last field (never read)
    assert len(ours) == len(theirs) or (kind == "FatigueState" and len(theirs) > len(ours))
    a, b = np.frombuffer(ours, np.uint8), np.frombuffer(theirs[:len(ours)], np.uint8)
    np.testing.assert_array_equal(a[~pad], b[~pad])
    assert not a[pad].any() and pad.sum() < 8 * 30       # zero pads, only a few


@pytest.mark.parametrize("kind", sorted(TYPES))
def test_read_back_by_rclpy_mcap_ros2_and_our_reader(kind):
    msg = random_message(kind, np.random.default_rng(42), n=5)
    data = encoder(kind)(msg)
    assert deserialize_message(data, TYPES[kind]) == msg
    definition = full_message_definition(name_of(kind))
    schema = type("Schema", (), {"id": 1, "name": name_of(kind), "encoding": "ros2msg",
                                 "data": definition.encode()})()
    peer = DecoderFactory().decoder_for("cdr", schema)(data)
    ours = decoder_for(definition, name_of(kind))(data)
    for name in msg.get_fields_and_field_types():
        if name == "header":
            assert peer.header.frame_id == ours.header.frame_id == msg.header.frame_id
            assert peer.header.stamp.nanosec == ours.header.stamp.nanosec == msg.header.stamp.nanosec
            continue
        expected = getattr(msg, name)
        for got in (getattr(peer, name), getattr(ours, name)):
            if isinstance(expected, (str, int, float)):
                assert got == expected, name
            else:
                np.testing.assert_array_equal(np.asarray(got), np.asarray(expected), err_msg=name)


def test_numpy_arrays_dicts_and_decoded_messages_give_the_same_bytes():
    """The stress node's way (a dict of the values, the stress as a 2-D numpy array) and a decoded
    message give the bytes of the rosidl message."""
    rng = np.random.default_rng(3)
    msg = random_message("StressBlock", rng, n=4)
    stress = np.asarray(msg.data_pa).reshape(4, -1)
    values = {name: getattr(msg, name) for name in msg.get_fields_and_field_types()}
    values["header"] = {"stamp": {"sec": msg.header.stamp.sec, "nanosec": msg.header.stamp.nanosec},
                        "frame_id": msg.header.frame_id}
    values["data_pa"] = stress
    values["element_ids"] = np.asarray(msg.element_ids, dtype=np.uint32)
    data = encoder("StressBlock")(msg)
    assert encoder("StressBlock")(values) == data
    decoded = decoder_for(full_message_definition(name_of("StressBlock")), name_of("StressBlock"))(data)
    assert encoder("StressBlock")(decoded) == data


def test_a_value_that_does_not_fit_its_field_is_an_error():
    msg = random_message("ForceBlock", np.random.default_rng(1))
    msg_values = {name: getattr(msg, name) for name in msg.get_fields_and_field_types()}
    with pytest.raises(Exception):      # noqa: B017 - struct.error: a negative uint64
        encoder("ForceBlock")({**msg_values, "sequence": -1})
    with pytest.raises(CdrError):
        encoder_for("float64[3] xyz\n", "x/msg/Point3")({"xyz": np.zeros(2)})
    assert encoder_for("float64[3] xyz\n", "x/msg/Point3")({"xyz": np.ones(3)}) == \
        b"\x00\x01\x00\x00" + np.ones(3).tobytes()
