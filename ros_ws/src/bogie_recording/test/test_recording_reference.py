"""Reference tools of the recording tests, independent of the code under test, and their checks.

* :func:`reference_typestore`: a ``rosbags`` type store with the Jazzy standard types
  (shipped with rosbags) and ``bogie_msgs`` registered from the installed ``.msg`` files
  by ``rosbags.typesys`` — a second, independent reader of the message definitions.
* :func:`assert_same_message`: field-by-field equality of two messages from different
  libraries (rclpy, rosbags, mcap-ros2-support), exact for floats (bytes are stored).
* :func:`sample_messages`: ForceBlock, StressBlock, FatigueState and DiagnosticArray
  with known, non-trivial content (rosbags objects, serialized by rosbags).

The other test files import this module by path (``load_reference()``).
"""
from __future__ import annotations

import dataclasses
import json
import math
import os

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from ament_index_python.packages import get_package_share_directory
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

BOGIE_TYPES = ("bogie_msgs/msg/ForceBlock", "bogie_msgs/msg/StressBlock",
               "bogie_msgs/msg/FatigueState")
TOPIC_TYPES = {"/bogie/forces": "bogie_msgs/msg/ForceBlock",
               "/bogie/stress": "bogie_msgs/msg/StressBlock",
               "/bogie/fatigue_state": "bogie_msgs/msg/FatigueState",
               "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray"}


def installed_file(type_name: str, suffix: str) -> str:
    """``<share>/<pkg>/msg/<Name><suffix>`` of an installed type (ament index)."""
    package, namespace, name = type_name.split("/")
    return os.path.join(get_package_share_directory(package), namespace, name + suffix)


def rosidl_type_hash(type_name: str) -> str:
    """The RIHS01 hash rosidl computed at build time (the type's installed .json)."""
    with open(installed_file(type_name, ".json"), encoding="utf-8") as stream:
        hashes = json.load(stream)["type_hashes"]
    return next(h["hash_string"] for h in hashes if h["type_name"] == type_name)


def reference_typestore():
    """rosbags' Jazzy store plus bogie_msgs parsed by rosbags from the .msg files."""
    store = get_typestore(Stores.ROS2_JAZZY)
    for type_name in BOGIE_TYPES:
        with open(installed_file(type_name, ".msg"), encoding="utf-8") as stream:
            store.register(get_types_from_msg(stream.read(), type_name))
    return store


def _fields(msg) -> list[str]:
    if hasattr(msg, "get_fields_and_field_types"):  # rclpy
        return list(msg.get_fields_and_field_types())
    if dataclasses.is_dataclass(msg):  # rosbags; constants (UPPER_CASE by rule) are no fields
        return [f.name for f in dataclasses.fields(msg)
                if f.name != "__msgtype__" and not f.name.isupper()]
    return list(msg.__slots__)  # mcap-ros2-support dynamic class


def _byte(value):
    """A ROS ``byte`` field: rclpy gives ``bytes`` of length 1, the others an int."""
    return value[0] if isinstance(value, bytes) and len(value) == 1 else value


def assert_same_message(expected, actual, path: str = "msg") -> None:
    """Every field of ``expected`` equals the same field of ``actual`` (recursively)."""
    names = _fields(expected)
    assert sorted(names) == sorted(_fields(actual)), path
    for name in names:
        a, b = _byte(getattr(expected, name)), _byte(getattr(actual, name))
        where = f"{path}.{name}"
        if isinstance(a, (list, tuple, np.ndarray)) or hasattr(a, "typecode"):
            a_list, b_list = list(a), list(b)
            assert len(a_list) == len(b_list), where
            if a_list and not isinstance(a_list[0], (int, float, str, bytes, np.generic)):
                for i, (x, y) in enumerate(zip(a_list, b_list)):
                    assert_same_message(x, y, f"{where}[{i}]")
            else:
                np.testing.assert_array_equal(np.asarray(b_list), np.asarray(a_list),
                                              err_msg=where)
        elif isinstance(a, (int, float, str, bytes, np.generic)):
            assert b == a or (isinstance(a, float) and math.isnan(a) and math.isnan(b)), \
                f"{where}: {b!r} != {a!r}"
        else:
            assert_same_message(a, b, where)


def mcap_ros2_messages(path) -> list:
    """(topic, log_time_ns, publish_time_ns, message) of an MCAP file, decoded by
    mcap-ros2-support from the file's schemas (the indexed reader: needs the footer)."""
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        return [(c.topic, m.log_time, m.publish_time, decoded)
                for _, c, m, decoded in reader.iter_decoded_messages(log_time_order=False)]


def sample_messages(store, index: int, n_hotspots: int = 7) -> dict:
    """One message of each recorded type, with content that depends on ``index``."""
    t = store.types
    rng = np.random.default_rng(index)
    stamp = t["builtin_interfaces/msg/Time"](sec=1_700_000_000 + index, nanosec=123_456_789)
    header = t["std_msgs/msg/Header"](stamp=stamp, frame_id="leading_bogie")
    channels = ["primary_front_left", "primary_rear_left", "secondary_left",
                "primary_front_right", "primary_rear_right", "secondary_right"]
    force = t["bogie_msgs/msg/ForceBlock"](
        header=header, source_name="/dynamics_node", run_id="3f2c8a60-0d8e-4c57-9a4e-2b1f6c7d8e90",
        sequence=index, sample_period_s=1e-3, n_samples=100,
        channel_names=channels, data_n=rng.normal(60e3, 5e3, 600),
        speed_m_s=16.666666666666668, distance_m=index * 1.6666666666666667)
    ids = np.arange(1000, 1000 + n_hotspots, dtype=np.uint32)
    points = "\n".join(["centroid"] + [f"corner:{i}" for i in range(1, n_hotspots)])
    labels = "\n".join(f"weld toe {i} – Ø" for i in range(n_hotspots))  # non-ASCII on purpose
    stress = t["bogie_msgs/msg/StressBlock"](
        header=header, run_id="5d1e4b2a-7c3f-4e8d-b9a0-1f2e3d4c5b6a", sequence=index,
        source_name="/dynamics_node", source_run_id="3f2c8a60-0d8e-4c57-9a4e-2b1f6c7d8e90",
        source_sequence=index, sample_period_s=1e-3,
        n_samples=100, element_ids=ids, points_joined=points, labels_joined=labels,
        measure="signed_von_mises", data_pa=rng.normal(0, 40e6, 100 * n_hotspots),
        speed_m_s=16.666666666666668, distance_m=index * 1.6666666666666667)
    fatigue = t["bogie_msgs/msg/FatigueState"](
        header=header, element_ids=ids, points_joined=points, labels_joined=labels,
        damage_closed=rng.random(n_hotspots) * 1e-9,
        damage_with_residue=rng.random(n_hotspots) * 1e-9,
        cycles_counted=np.arange(n_hotspots) + 0.5,
        max_range_pa=rng.random(n_hotspots) * 1e8,
        damage_rate_per_km=rng.random(n_hotspots), damage_rate_per_hour=rng.random(n_hotspots),
        remaining_life_km=np.full(n_hotspots, np.inf),
        remaining_life_hours=np.full(n_hotspots, 1e9),
        sn_curve="IIW FAT90 m=3", mean_stress_model="none", critical_damage=1.0,
        critical_index=2, elapsed_s=index * 0.1, distance_m=index * 1.6666666666666667,
        last_source_name="/dynamics_node", last_run_id="3f2c8a60-0d8e-4c57-9a4e-2b1f6c7d8e90",
        last_sequence=index, blocks_accepted=index + 1, blocks_rejected=0, sequence_gaps=1, blocks_missing=2)
    key_value = t["diagnostic_msgs/msg/KeyValue"]
    diagnostics = t["diagnostic_msgs/msg/DiagnosticArray"](header=header, status=[
        t["diagnostic_msgs/msg/DiagnosticStatus"](
            level=1, name="stress_node: input", message="1 sequence gap",
            hardware_id="leading_bogie",
            values=[key_value(key="blocks", value=str(index)), key_value(key="gaps", value="1")]),
    ])
    return {"/bogie/forces": force, "/bogie/stress": stress, "/bogie/fatigue_state": fatigue,
            "/diagnostics": diagnostics}


# -- checks of the reference itself ------------------------------------------------------

@pytest.mark.parametrize("type_name", list(TOPIC_TYPES.values()))
def test_reference_typestore_matches_rosidl_type_hash(type_name):
    # rosbags' reading of the .msg files describes the same type rosidl built.
    assert reference_typestore().hash_rihs01(type_name) == rosidl_type_hash(type_name)


def test_assert_same_message_detects_a_changed_element():
    store = reference_typestore()
    a = sample_messages(store, 3)["/bogie/stress"]
    b = sample_messages(store, 3)["/bogie/stress"]
    assert_same_message(a, b)
    b.data_pa[17] = np.nextafter(b.data_pa[17], np.inf)
    with pytest.raises(AssertionError, match="data_pa"):
        assert_same_message(a, b)
    c = sample_messages(store, 3)["/diagnostics"]
    c.status[0].values[1].value = "2"
    with pytest.raises(AssertionError, match=r"status\[0\]\.values\[1\]\.value"):
        assert_same_message(sample_messages(store, 3)["/diagnostics"], c)
