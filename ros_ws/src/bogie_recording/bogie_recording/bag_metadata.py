"""``metadata.yaml`` of a rosbag2 bag folder (format version 9, ROS 2 Jazzy).

A rosbag2 bag is a folder holding the storage files (here ``<bag>_<i>.mcap``) and a
``metadata.yaml`` that lists them with their time ranges and the topics with their
message counts (rosbag2_storage ``metadata_io.cpp``; rosbag2 ``README.md``, "Bag
metadata"). ``ros2 bag info/play`` and the ``rosbags`` directory reader need it; the
MCAP files themselves are complete without it.
"""
from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass, field

import yaml

from .bag_reader import METADATA_FILE

METADATA_VERSION = 9
#: The MCAP metadata record rosbag2_storage_mcap (Jazzy) writes into every file and reads back.
ROSBAG2_RECORD = "rosbag2"


@dataclass(frozen=True)
class TopicInfo:
    """What a bag records about a topic (rosbag2 ``TopicMetadata``).

    ``definition`` is the complete ``ros2msg`` text; ``has_header`` says whether the
    first field is a ``std_msgs/Header`` (publish time taken from its stamp);
    ``qos_profiles`` are the publishers' offered QoS as rosbag2 v9 dictionaries;
    ``type_hash`` the publishers' ``RIHS01_...`` type description hash ('' if unknown).
    """

    name: str
    type_name: str
    definition: str
    has_header: bool = False
    qos_profiles: tuple = ()
    type_hash: str = ""


@dataclass
class FileSummary:
    """One storage file of a bag: relative path, log-time range [ns] and message count."""

    path: str
    start_ns: int = 0
    end_ns: int = 0
    message_count: int = 0
    topic_counts: dict = field(default_factory=dict)

    def add(self, topic: str, log_time_ns: int) -> None:
        """Account for one message of ``topic`` at ``log_time_ns``."""
        if self.message_count == 0:
            self.start_ns = self.end_ns = log_time_ns
        else:
            self.start_ns = min(self.start_ns, log_time_ns)
            self.end_ns = max(self.end_ns, log_time_ns)
        self.message_count += 1
        self.topic_counts[topic] = self.topic_counts.get(topic, 0) + 1


def metadata_document(files: list[FileSummary], topics: list[TopicInfo],
                      compression: str, custom_data: dict | None = None) -> dict:
    """The ``metadata.yaml`` content (as a dict) of a bag made of ``files``.

    ``compression`` is the MCAP chunk compression; it is internal to the storage
    plugin, so, as for rosbag2's ``storage_preset_profile`` compression, the bag-level
    ``compression_format``/``compression_mode`` stay empty.
    """
    used = [f for f in files if f.message_count]
    start = min((f.start_ns for f in used), default=0)
    end = max((f.end_ns for f in used), default=0)
    total = sum(f.message_count for f in files)
    return {"rosbag2_bagfile_information": {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": end - start},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {
                "name": t.name,
                "type": t.type_name,
                "serialization_format": "cdr",
                "offered_qos_profiles": [dict(q) for q in t.qos_profiles],
                "type_description_hash": t.type_hash,
             },
             "message_count": sum(f.topic_counts.get(t.name, 0) for f in files)}
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in files],
        "files": [
            {"path": f.path,
             "starting_time": {"nanoseconds_since_epoch": f.start_ns},
             "duration": {"nanoseconds": f.end_ns - f.start_ns},
             "message_count": f.message_count}
            for f in files
        ],
        "custom_data": {"chunk_compression": compression,
                        **{str(k): str(v) for k, v in (custom_data or {}).items()}},
        "ros_distro": os.environ.get("ROS_DISTRO", "jazzy"),
    }}


def rosbag2_record(files: list[FileSummary], topics: list[TopicInfo], compression: str,
                   custom_data: dict | None = None) -> dict[str, str]:
    """The ``rosbag2`` MCAP metadata record: ``{"serialized_metadata": YAML}``.

    rosbag2 Jazzy's MCAP storage (``MCAPStorage::update_metadata``, called by the
    sequential writer when a file is opened, before a split and at close) stores the bag's
    metadata, encoded as in ``metadata.yaml`` without its ``rosbag2_bagfile_information``
    key (``YAML::convert<BagMetadata>``); its ``read_metadata`` takes the last such record of
    a file for version, ROS distribution, custom data and QoS format. A lone .mcap without
    it is taken as metadata version 8.
    """
    document = metadata_document(files, topics, compression, custom_data)["rosbag2_bagfile_information"]
    return {"serialized_metadata": yaml.safe_dump(document, sort_keys=False, default_flow_style=False)}


def write_metadata(bag_dir: str, files: list[FileSummary], topics: list[TopicInfo],
                   compression: str, custom_data: dict | None = None) -> None:
    """Write ``bag_dir/metadata.yaml`` atomically (a kill never leaves half a file); a write
    that fails (a full disk) leaves the previous file and no ``metadata.yaml.tmp``."""
    path = os.path.join(bag_dir, METADATA_FILE)
    tmp = path + ".tmp"
    try:
        with open(tmp, "w", encoding="utf-8") as stream:
            yaml.safe_dump(metadata_document(files, topics, compression, custom_data), stream,
                           sort_keys=False, default_flow_style=False)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise
