"""``message_arrays.set_array`` stores what the generated setter stores: the message goes over
the wire as one filled through the setter does, for float64[] and uint32[] fields (compared
after a round trip: CDR padding bytes are not defined, so the bytes themselves may differ).
std_msgs' arrays stand for the bogie_msgs blocks: bogie_common sits below bogie_msgs
(tests/test_workspace_manifests.py, LAYERS)."""
import array

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray, UInt32MultiArray

from bogie_common.message_arrays import set_array, typed_array


def test_set_array_goes_over_the_wire_like_the_setter():
    rng = np.random.default_rng(1)
    stress = rng.normal(size=(100, 13)) * 1e8
    ids = np.arange(5, 18, dtype=np.int64)
    for message_type, values, typecode in ((Float64MultiArray, stress, "d"), (UInt32MultiArray, ids, "I")):
        by_setter, by_slot = message_type(), message_type()
        by_setter.data = values.ravel().tolist()
        set_array(by_slot, "data", values if typecode == "d" else typed_array(values, typecode), typecode)
        back = deserialize_message(serialize_message(by_slot), message_type)
        assert back == deserialize_message(serialize_message(by_setter), message_type)
        np.testing.assert_array_equal(np.asarray(back.data), values.ravel())  # 2-D numpy: flattened row-major


def test_set_array_takes_a_prepared_array_as_it_is_and_refuses_other_fields():
    prepared = typed_array([1.5, 2.5], "d")
    msg = Float64MultiArray()
    set_array(msg, "data", prepared, "d")
    assert msg.data is prepared
    with pytest.raises(TypeError, match="layout"):
        set_array(msg, "layout", [1.0], "d")
    with pytest.raises(TypeError, match="data"):
        set_array(UInt32MultiArray(), "data", [1.0], "d")
    assert typed_array(np.array([3, 4], dtype=np.int64), "I") == array.array("I", [3, 4])
