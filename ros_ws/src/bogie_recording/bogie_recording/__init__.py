"""MCAP recording of the graph's traffic, the way rosbag2 records it, and its one tolerant reader.

ROS-free library (rclpy only in ``recorder_node``):

``message_definitions``  complete ros2msg schemas from the installed .msg files
``cdr_stamp``            header stamp of a serialized message (publish time)
``bag_writer``           rosbag2-style bag folder of chunked, compressed, split MCAP files
``bag_metadata``         the folder's metadata.yaml (rosbag2 format 9)
``bag_reader``           the tolerant reader every package uses (replay, ``bogie life``, fleet, demo)
``cdr``                  CDR payloads decoded straight into numpy (the reader's fast path)
``recover``              killed recordings made whole (``mcap recover`` for a bag folder)
``topic_selection``      all topics, a list or a pattern
``retention``            oldest files removed past a size or age budget
``bag_cli``              ``bogie bag info`` / ``bogie bag recover``
``recorder_node``        the ROS shell; README.md says what a bag holds.
"""
from .bag_metadata import FileSummary, TopicInfo
from .bag_reader import (RecordedMessage, bag_files, block_array, is_complete, iter_records,
                         read_messages)
from .bag_writer import BagWriter, RecordingSettings, RecordingStatus
from .errors import MessageDefinitionError, RecordingError, TruncatedBagError
from .message_definitions import (full_message_definition, starts_with_header,
                                  type_description_hash)
from .recover import recover, recover_bag
from .topic_selection import TopicSelection

__all__ = [
    "BagWriter", "FileSummary", "MessageDefinitionError", "RecordedMessage", "RecordingError",
    "RecordingSettings", "RecordingStatus", "TopicInfo", "TopicSelection", "TruncatedBagError",
    "bag_files", "block_array", "full_message_definition", "is_complete", "iter_records",
    "read_messages", "recover", "recover_bag", "starts_with_header", "type_description_hash",
]
