"""recorder_node: records the graph's topics to a rosbag2-style MCAP bag folder.

A thin ROS shell over :mod:`bogie_recording`. Every ``discovery_period_s`` it
looks at the graph and subscribes, with ``raw=True`` (messages stay the CDR bytes the
publisher sent), to each new topic that the selection takes (all topics, a list
``topics`` and/or a regular expression ``pattern``, minus ``exclude_pattern``). Each
message is written with its receive time (DDS ``received_timestamp``) as MCAP
``log_time`` and, for types starting with ``std_msgs/Header``, its header stamp as
``publish_time``. QoS follows rosbag2: RELIABLE only if every publisher offers it,
TRANSIENT_LOCAL only if every publisher offers it, KEEP_LAST ``qos_depth``.

Status on ``/diagnostics`` every ``diagnostics_period_s``: bag folder, current file,
messages, bytes, chunks and splits, messages dropped; WARN for topics it cannot record
(no ``.msg`` definition installed, several types on one name) and once messages were
dropped, ERROR while writing fails. A failed write (disk full) never stops the node nor
the graph: the open file is abandoned (readable up to its last complete chunk), messages
are dropped and counted, and every ``retry_period_s`` the recorder tries a new file
(after deleting the oldest closed files when ``max_total_bytes`` is set). With ``max_age_s``
the closed files last written longer ago than that are deleted at every split and at least
once a minute.

Stopping (SIGINT/SIGTERM, or :meth:`RecorderNode.close`) finishes the file (summary and
footer) and ``metadata.yaml``. After a SIGKILL the files read back up to the last
completed chunk; ``bogie_recording.recover_bag(folder)`` makes the folder whole.
"""
from __future__ import annotations

import functools
import importlib
import os
import sys
import time

from bogie_common.diagnostics import ERROR, OK, WARN, Diagnostics, status
from bogie_common.node_main import run_node
from bogie_common.node_parameters import declare_parameters
from bogie_common.parameters import ParameterSpec
from bogie_common.timers import steady_timer
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

from bogie_recording import (BagWriter, MessageDefinitionError, RecordingError,
                                     RecordingSettings, TopicInfo, TopicSelection,
                                     full_message_definition, starts_with_header,
                                     type_description_hash)
from bogie_recording.bag_writer import COMPRESSIONS, DEFAULT_CHUNK_SIZE_BYTES

PARAMETERS = (
    ParameterSpec("output_dir", "bags", "Folder in which the bag folder is created (made if missing; "
                                        "must be writable at start)."),
    ParameterSpec("bag_name", "", "Name of the bag folder (and prefix of its .mcap files), a plain name "
                                  "inside output_dir; '' = bogie_YYYY_MM_DD-HH_MM_SS (UTC). Must not exist yet."),
    ParameterSpec("topics", [], "Topic names to record; with 'pattern' also empty, every topic.",
                  type="string_array"),
    ParameterSpec("pattern", "", "Regular expression (whole name) of further topics to record."),
    ParameterSpec("exclude_pattern", "", "Regular expression (whole name) of topics never to record."),
    ParameterSpec("include_hidden_topics", False, "Also record hidden topics (a name part starting "
                                                  "with '_') that 'topics' does not list."),
    ParameterSpec("compression", "zstd", "Chunk compression.", choices=tuple(sorted(COMPRESSIONS))),
    ParameterSpec("chunk_size_bytes", DEFAULT_CHUNK_SIZE_BYTES,
                  "A chunk is closed when its uncompressed content reaches this size [bytes]; what a "
                  "SIGKILL loses at most.", 1, 2 ** 40),
    ParameterSpec("chunk_max_age_s", 1.0, "... or when its first message is this old [s] (0 = no "
                                          "limit); bounds the loss of a crash on slow topics.", 0.0, 86400.0),
    ParameterSpec("split_size_bytes", 0, "Start a new .mcap file at this size [bytes] (0 = never).", 0, 2 ** 50),
    ParameterSpec("split_duration_s", 0.0, "Start a new .mcap file after this long [s] (0 = never).",
                  0.0, 1e9),
    ParameterSpec("max_total_bytes", 0, "Keep the recordings in output_dir under this size [bytes], deleting "
                                        "the oldest closed files first (0 = no limit; needs split_size_bytes "
                                        "of at most half of it).", 0, 2 ** 60),
    ParameterSpec("max_age_s", 0.0, "Delete the closed files in output_dir last written more than this long "
                                    "ago [s] (0 = no limit; the open file is never deleted: split the "
                                    "recording).", 0.0, 1e10),
    ParameterSpec("retry_period_s", 5.0, "After a failed write (disk full), try a new file this often [s].",
                  0.01, 3600.0),
    ParameterSpec("qos_depth", 100, "KEEP_LAST depth of the recorder's subscriptions.", 1, 100000),
    ParameterSpec("discovery_period_s", 0.5, "How often the graph is searched for new topics [s].",
                  0.001, 3600.0),
    ParameterSpec("diagnostics_period_s", 1.0, "How often the status goes to /diagnostics [s].",
                  0.001, 3600.0),
    ParameterSpec("vehicle", "", "Vehicle identity stored in the bag (metadata.yaml custom_data and an MCAP "
                                 "metadata record), read by bogie fleet; '' = not stored."),
    ParameterSpec("bogie", "", "Bogie identity stored in the bag, as 'vehicle'."),
    ParameterSpec("table_digest", "", "SHA-256 of the FE unit-stress table file the graph uses (bogie run "
                                      "sets it), stored as 'vehicle'."),
)
IDENTITY_PARAMETERS = ("vehicle", "bogie", "table_digest")


def message_class(type_name: str):
    """The Python class of ``pkg/msg/Name`` (rosidl-generated module ``pkg.msg``)."""
    package, namespace, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{namespace}"), name)


def qos_dictionary(profile: QoSProfile) -> dict:
    """A publisher's QoS as rosbag2 writes it in metadata format 9."""
    def duration(d):
        return {"sec": d.nanoseconds // 1_000_000_000, "nsec": d.nanoseconds % 1_000_000_000}

    return {"history": profile.history.name.lower(), "depth": profile.depth,
            "reliability": profile.reliability.name.lower(),
            "durability": profile.durability.name.lower(),
            "deadline": duration(profile.deadline), "lifespan": duration(profile.lifespan),
            "liveliness": profile.liveliness.name.lower(),
            "liveliness_lease_duration": duration(profile.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": profile.avoid_ros_namespace_conventions}


def subscription_qos(offered: list[QoSProfile], depth: int) -> QoSProfile:
    """rosbag2's adaptation: the strongest reliability/durability all publishers offer."""
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class RecorderNode(Node):
    """Records the selected topics of the graph into a new bag folder (see module doc)."""

    PARAMETERS = PARAMETERS

    def __init__(self, node_name: str = "recorder_node", **kwargs):
        super().__init__(node_name, **kwargs)
        self.writer = None  # what close() needs, before anything can fail
        self._subscriptions_by_topic = {}
        self._timers = []
        p = declare_parameters(self, self.PARAMETERS)
        self.selection = TopicSelection(tuple(p["topics"] or ()), p["pattern"],
                                        p["exclude_pattern"], p["include_hidden_topics"])
        settings = RecordingSettings(
            compression=p["compression"], chunk_size_bytes=p["chunk_size_bytes"],
            chunk_max_age_s=float(p["chunk_max_age_s"]),
            split_size_bytes=p["split_size_bytes"],
            split_duration_s=float(p["split_duration_s"]),
            max_total_bytes=p["max_total_bytes"], max_age_s=float(p["max_age_s"]),
            custom_data={k: p[k] for k in IDENTITY_PARAMETERS if p[k]})
        self._qos_depth = p["qos_depth"]
        bag_name = p["bag_name"] or time.strftime("bogie_%Y_%m_%d-%H_%M_%S", time.gmtime())
        if os.path.basename(bag_name) != bag_name or bag_name in (".", ".."):
            raise RecordingError(f"bag_name: {bag_name!r} must be a plain folder name inside "
                                 "output_dir (no '/', '.' or '..')")
        self.writer = BagWriter(os.path.join(p["output_dir"], bag_name), settings)
        self._unrecordable: dict[str, str] = {}
        self._diagnostics = Diagnostics(self)
        self._timers += [
            steady_timer(self, p["discovery_period_s"], self.discover),
            steady_timer(self, p["diagnostics_period_s"], self.publish_status),
            steady_timer(self, p["retry_period_s"], self._retry),
        ]
        if settings.chunk_max_age_s:
            self._timers.append(steady_timer(self, settings.chunk_max_age_s / 4, self._flush_if_due))
        if settings.max_age_s:   # files age between splits: look at least once a minute
            self._timers.append(steady_timer(self, min(60.0, max(settings.max_age_s / 10, 0.1)),
                                             self._apply_retention))
        self.discover()
        self.get_logger().info(f"recording to {self.writer.bag_dir}")

    # -- discovery -------------------------------------------------------------------

    def discover(self) -> None:
        """Subscribe to every selected topic that has publishers and no subscription yet."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self._subscriptions_by_topic:
                # A second type can be discovered after the topic's subscription was made (one
                # participant seen before another): its messages never reach the subscription.
                if len(types) != 1:
                    self._unrecordable[topic] = f"several types {types}; only the first discovered is recorded"
                continue
            if not self.selection.takes(topic):
                continue
            if len(types) != 1:
                self._unrecordable[topic] = f"several types {types}"
                continue
            offered = [i.qos_profile for i in self.get_publishers_info_by_topic(topic)]
            if not offered:
                continue  # only subscribers so far; wait for a publisher
            try:
                definition = full_message_definition(types[0])
                info = TopicInfo(
                    name=topic, type_name=types[0], definition=definition,
                    has_header=starts_with_header(definition),
                    qos_profiles=tuple(qos_dictionary(q) for q in offered),
                    type_hash=type_description_hash(types[0]))
                msg_type = message_class(types[0])
            except (MessageDefinitionError, ImportError, AttributeError, ValueError) as exc:
                self._unrecordable[topic] = str(exc)
                continue
            self._unrecordable.pop(topic, None)
            self.writer.add_topic(info)
            self._subscriptions_by_topic[topic] = self.create_subscription(
                msg_type, topic, functools.partial(self._on_message, topic),
                subscription_qos(offered, self._qos_depth), raw=True)
            self.get_logger().info(f"recording {topic} [{types[0]}]")

    # -- messages --------------------------------------------------------------------

    @property
    def healthy(self) -> bool:
        """Whether the recorder is writing (False while a write failure suspends it)."""
        return not self.writer.failure

    def _on_message(self, topic: str, data: bytes, info: dict) -> None:
        log_time_ns = info.get("received_timestamp") or time.time_ns()
        self._checked(self.writer.write, topic, data, log_time_ns)

    def _flush_if_due(self) -> None:
        self._checked(self.writer.flush_if_due)

    def _checked(self, action, *args) -> None:
        """Run a writer operation; report the moment the writer becomes suspended."""
        was_healthy = self.healthy
        action(*args)
        if was_healthy and not self.healthy:
            self.get_logger().error(f"recording suspended, messages are dropped: "
                                    f"{self.writer.failure}")
            self.publish_status()

    def _apply_retention(self) -> None:
        problem = self.writer.apply_retention()
        if problem:
            self.get_logger().warning(problem, throttle_duration_sec=60.0)

    def _retry(self) -> None:
        if not self.healthy and self.writer.retry():
            s = self.writer.status
            self.get_logger().warning(f"recording resumed in {s.file_path}; {s.messages_dropped} "
                                      "message(s) dropped while writing failed")
            self.publish_status()

    # -- status ----------------------------------------------------------------------

    def status_message(self) -> DiagnosticStatus:
        """The recorder's DiagnosticStatus (key/values for the dashboard)."""
        s = self.writer.status
        if s.failure:
            level, text = ERROR, f"not recording: {s.failure}; {s.messages_dropped} message(s) dropped"
        elif s.messages_dropped:
            level, text = WARN, (f"recording {s.topic_count} topic(s); {s.messages_dropped} message(s) dropped "
                                 f"during {s.failures} write failure(s)")
        elif self._unrecordable:
            level, text = WARN, f"{len(self._unrecordable)} topic(s) not recorded"
        else:
            level, text = OK, f"recording {s.topic_count} topic(s)"
        values = {
            "bag_dir": s.bag_dir, "file_path": s.file_path,
            "messages_written": s.messages_written, "bytes_written": s.bytes_written,
            "chunks_written": s.chunks_written, "split_count": s.split_count,
            "topic_count": s.topic_count, "messages_dropped": s.messages_dropped,
            "write_failures": s.failures, "files_deleted": s.files_deleted,
            "topics": " ".join(sorted(self._subscriptions_by_topic)),
            "not_recorded": "; ".join(f"{t}: {why}"
                                      for t, why in sorted(self._unrecordable.items())),
        }
        return status(level, f"{self.get_name()}: recording", text, values, hardware_id=s.bag_dir)

    def publish_status(self) -> None:
        """Publish the status on /diagnostics."""
        self._diagnostics.publish(self.status_message())

    # -- end -------------------------------------------------------------------------

    def messages_recorded(self, topic: str) -> int:
        """How many messages of ``topic`` have been written (for a runner's drain check)."""
        return self.writer.status.messages_by_topic.get(topic, 0)

    def close(self) -> None:
        """Stop recording: drop the subscriptions, finish the file and metadata.yaml.

        Call it (or ``destroy_node``, which calls it) once the executor no longer spins
        this node; calling it again does nothing.
        """
        for subscription in self._subscriptions_by_topic.values():
            self.destroy_subscription(subscription)
        self._subscriptions_by_topic.clear()
        for timer in self._timers:
            self.destroy_timer(timer)
        self._timers.clear()
        if self.writer is not None:
            self.writer.close()

    def destroy_node(self):
        """Finish the bag (:meth:`close`), then destroy the node."""
        self.close()
        return super().destroy_node()


def main(args=None) -> int:
    """Console entry point ``recorder_node`` (ros2 run / separate process); the bag is finished on exit."""
    return run_node(RecorderNode, "recorder_node", args)


if __name__ == "__main__":
    sys.exit(main())
