"""rosbag2 fidelity of the MCAP files: the ``rosbag2`` / ``serialized_metadata`` metadata record
in every file, as rosbag2 Jazzy's MCAP storage writes it, and recovery that keeps how the bag
was written (chunk compression, custom data, metadata records). Library only, no rclpy.

The reference for the record is rosbag2 Jazzy's source: ``MCAPStorage::update_metadata``
(rosbag2_storage_mcap) writes ``YAML::convert<BagMetadata>::encode`` of the bag's metadata
when a file is opened (``SequentialWriter::open``), before and after a split and at close;
``YAML::convert<BagMetadata>::decode`` (rosbag2_storage/yaml.hpp) reads the keys below for
version 9. Messages are serialized by rosbags (the other writer tests' reference tools).
"""
from __future__ import annotations

import os
import sys

import pytest
import yaml
from mcap.reader import make_reader

from bogie_recording import RecordingSettings, is_complete, recover_bag

sys.path.insert(0, os.path.dirname(__file__))
import test_recording_reference as ref  # noqa: E402
from test_recording_writer import record  # noqa: E402

# What rosbag2 Jazzy's decode reads for a version-9 bag (yaml.hpp).
BAG_KEYS = {"version", "storage_identifier", "duration", "starting_time", "message_count",
            "topics_with_message_count", "compression_format", "compression_mode", "relative_file_paths",
            "files", "custom_data", "ros_distro"}
TOPIC_KEYS = {"name", "type", "serialization_format", "offered_qos_profiles", "type_description_hash"}
FILE_KEYS = {"path", "starting_time", "duration", "message_count"}


def rosbag2_records(path):
    """The decoded ``serialized_metadata`` of every ``rosbag2`` record of a complete file, in order."""
    with open(path, "rb") as stream:
        return [yaml.safe_load(m.metadata["serialized_metadata"])
                for m in make_reader(stream).iter_metadata() if m.name == "rosbag2"]


def chunk_compressions(path):
    with open(path, "rb") as stream:
        return {i.compression for i in make_reader(stream).get_summary().chunk_indexes}


def assert_decodable_by_rosbag2(document):
    assert BAG_KEYS <= set(document) and document["version"] == 9
    assert document["storage_identifier"] == "mcap" and document["ros_distro"]
    assert set(document["duration"]) == {"nanoseconds"}
    assert set(document["starting_time"]) == {"nanoseconds_since_epoch"}
    for topic in document["topics_with_message_count"]:
        assert TOPIC_KEYS <= set(topic["topic_metadata"]) and isinstance(topic["message_count"], int)
        assert isinstance(topic["topic_metadata"]["offered_qos_profiles"], list)  # a sequence from v9 on
    assert all(FILE_KEYS <= set(f) for f in document["files"])
    assert all(isinstance(k, str) and isinstance(v, str) for k, v in document["custom_data"].items())


def test_every_file_carries_the_bags_metadata_as_rosbag2_writes_it(tmp_path):
    bag = tmp_path / "b"
    record(bag, 12, RecordingSettings(chunk_size_bytes=4096, split_size_bytes=20_000))
    bag_yaml = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    paths = bag_yaml["relative_file_paths"]
    assert len(paths) >= 3
    for i, name in enumerate(paths):
        opened, *_, finished = rosbag2_records(bag / name)
        for document in (opened, finished):
            assert_decodable_by_rosbag2(document)
        # At its opening a file's record lists the files so far, it included, with no message yet.
        assert opened["relative_file_paths"] == paths[:i + 1] and opened["files"][-1]["message_count"] == 0
        assert finished["relative_file_paths"] == paths[:i + 1]
        assert finished["files"][i] == bag_yaml["files"][i]
    assert rosbag2_records(bag / paths[-1])[-1] == bag_yaml  # at close: metadata.yaml itself


@pytest.mark.parametrize("compression", ["lz4", "none"])
def test_recover_keeps_the_compression_custom_data_and_metadata_records(tmp_path, compression):
    bag = tmp_path / "b"
    settings = RecordingSettings(chunk_size_bytes=6000, compression=compression,
                                 custom_data={"vehicle": "5M-0042", "bogie": "trailing"})
    writer, written = record(bag, 10, settings, close=False)  # what a SIGKILL leaves
    killed = writer.status.file_path
    assert not is_complete(killed)
    with pytest.warns(RuntimeWarning):
        assert recover_bag(str(bag)) == [killed]
    expected = {"none": ""}.get(compression, compression)
    assert chunk_compressions(killed) == {expected}
    custom = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]["custom_data"]
    assert custom == {"chunk_compression": compression, "vehicle": "5M-0042", "bogie": "trailing"}
    with open(killed, "rb") as stream:
        names = [m.name for m in make_reader(stream).iter_metadata()]
    assert "bogie_fleet" in names and names[-1] == "rosbag2"
    final = rosbag2_records(killed)[-1]
    assert_decodable_by_rosbag2(final)
    assert final["custom_data"] == custom
    assert final["message_count"] == sum(1 for _ in ref.mcap_ros2_messages(killed)) < len(written)
