"""``message_arrays.set_array`` stores what the generated setter stores: the message goes over
the wire as one filled through the setter does, for float64[] and uint32[] fields (compared
after a round trip: CDR padding bytes are not defined, so the bytes themselves may differ)."""
import array

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from bogie_common.message_arrays import set_array, typed_array
from bogie_msgs.msg import FatigueState, StressBlock


def test_set_array_goes_over_the_wire_like_the_setter():
    rng = np.random.default_rng(1)
    stress = rng.normal(size=(100, 13)) * 1e8
    ids = np.arange(5, 18, dtype=np.int64)
    by_setter, by_slot = StressBlock(), StressBlock()
    by_setter.data_pa = stress.ravel().tolist()
    by_setter.element_ids = ids.tolist()
    set_array(by_slot, "data_pa", stress, "d")                 # 2-D numpy: flattened row-major
    set_array(by_slot, "element_ids", typed_array(ids, "I"), "I")
    back = deserialize_message(serialize_message(by_slot), StressBlock)
    assert back == deserialize_message(serialize_message(by_setter), StressBlock)
    assert back.element_ids.tolist() == ids.tolist()
    np.testing.assert_array_equal(np.frombuffer(back.data_pa, dtype=np.float64), stress.ravel())


def test_set_array_takes_a_prepared_array_as_it_is_and_refuses_other_fields():
    prepared = typed_array([1.5, 2.5], "d")
    msg = FatigueState()
    set_array(msg, "damage_closed", prepared, "d")
    assert msg.damage_closed is prepared
    with pytest.raises(TypeError, match="labels"):
        set_array(msg, "labels", [1.0], "d")
    with pytest.raises(TypeError, match="element_ids"):
        set_array(msg, "element_ids", [1.0], "d")
    assert typed_array(np.array([3, 4], dtype=np.int64), "I") == array.array("I", [3, 4])
