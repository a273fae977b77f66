"""Complete ros2msg definitions and header stamps (library, no rclpy).

Independent sources: rosidl's type description hashes (installed .json, computed by
rosidl at build time) against the hash rosbags computes from our text; rosbag2's
documented concatenation (docs/message_definition_encoding.md and
LocalMessageDefinitionSource), worked by hand for DiagnosticArray; the installed .msg
files verbatim; CDR bytes made by the rosbags serializer.
"""
from __future__ import annotations

import os
import sys

import pytest
from mcap_ros2._dynamic import generate_dynamic
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

from bogie_recording import (MessageDefinitionError, full_message_definition,
                                     starts_with_header)
from bogie_recording.cdr_stamp import header_stamp_ns

sys.path.insert(0, os.path.dirname(__file__))
import test_recording_reference as ref  # noqa: E402

SEPARATOR = "\n" + "=" * 80 + "\nMSG: "
# Types with nesting several levels deep, arrays of messages and bare-name references.
TYPES = sorted(set(ref.TOPIC_TYPES.values()) | {
    "diagnostic_msgs/msg/DiagnosticStatus", "sensor_msgs/msg/Imu", "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/PoseWithCovarianceStamped"})


@pytest.mark.parametrize("type_name", TYPES)
def test_definition_describes_the_type_rosidl_built(type_name):
    # The RIHS01 hash covers every field of every nested type: equal hashes mean the
    # text holds all dependencies, each with its true fields.
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(full_message_definition(type_name), type_name))
    assert store.hash_rihs01(type_name) == ref.rosidl_type_hash(type_name)


@pytest.mark.parametrize("type_name", TYPES)
def test_definition_is_the_msg_files_concatenated_the_rosbag2_way(type_name):
    text = full_message_definition(type_name)
    sections = text.split(SEPARATOR)
    with open(ref.installed_file(type_name, ".msg"), encoding="utf-8") as stream:
        assert sections[0] == stream.read()
    names = []
    for section in sections[1:]:
        name, body = section.split("\n", 1)
        package, base = name.split("/")
        with open(ref.installed_file(f"{package}/msg/{base}", ".msg"), encoding="utf-8") as f:
            assert body == f.read(), name
        names.append(name)
    assert len(names) == len(set(names)), "a dependency appears twice"
    # mcap-ros2-support's parser finds every type in it.
    parsed = generate_dynamic(type_name, text)
    assert type_name in parsed and set(names) <= set(parsed)


def test_dependency_order_is_rosbag2s_depth_first_sorted_walk():
    # By hand from LocalMessageDefinitionSource::get_full_text: DiagnosticArray's field
    # types, sorted, are diagnostic_msgs/DiagnosticStatus (written bare: qualified with
    # the package) and std_msgs/Header; each is followed at once by its own.
    text = full_message_definition("diagnostic_msgs/msg/DiagnosticArray")
    names = [s.split("\n", 1)[0] for s in text.split(SEPARATOR)[1:]]
    assert names == ["diagnostic_msgs/DiagnosticStatus", "diagnostic_msgs/KeyValue",
                     "std_msgs/Header", "builtin_interfaces/Time"]


def test_unknown_package_type_or_bad_name_is_a_clear_error():
    with pytest.raises(MessageDefinitionError, match="no_such_msgs"):
        full_message_definition("no_such_msgs/msg/Thing")
    with pytest.raises(MessageDefinitionError, match="NoSuchType"):
        full_message_definition("std_msgs/msg/NoSuchType")
    with pytest.raises(MessageDefinitionError, match="not of the form"):
        full_message_definition("ForceBlock")


def test_header_detection():
    assert starts_with_header(full_message_definition("bogie_msgs/msg/ForceBlock"))
    assert starts_with_header(full_message_definition("diagnostic_msgs/msg/DiagnosticArray"))
    assert not starts_with_header(full_message_definition("diagnostic_msgs/msg/KeyValue"))
    # Constants and comments before the first field do not count as fields.
    assert starts_with_header("# c\nuint8 A=1\n\nstd_msgs/Header header\nfloat64 x\n")
    assert not starts_with_header("float64 x\nstd_msgs/Header header\n")


@pytest.mark.parametrize("little_endian", [True, False])
def test_header_stamp_read_from_cdr_bytes_of_either_byte_order(little_endian):
    store = ref.reference_typestore()
    msg = ref.sample_messages(store, 5)["/bogie/forces"]
    cdr = bytes(store.serialize_cdr(msg, "bogie_msgs/msg/ForceBlock",
                                    little_endian=little_endian))
    assert header_stamp_ns(cdr) == (1_700_000_005 * 1_000_000_000 + 123_456_789)


def test_invalid_stamps_give_none():
    store = ref.reference_typestore()
    msg = ref.sample_messages(store, 0)["/diagnostics"]
    msg.header.stamp.sec = -1
    assert header_stamp_ns(bytes(store.serialize_cdr(
        msg, "diagnostic_msgs/msg/DiagnosticArray"))) is None
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1, 1_000_000_000
    assert header_stamp_ns(bytes(store.serialize_cdr(
        msg, "diagnostic_msgs/msg/DiagnosticArray"))) is None
    assert header_stamp_ns(b"\x00\x01\x00\x00\x01") is None  # too short
    assert header_stamp_ns(b"\x00\x03\x00\x00" + bytes(8)) is None  # not plain CDR
