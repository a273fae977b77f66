"""Write serialized ROS 2 messages to a rosbag2-style folder of MCAP files (no rclpy).

The files follow the MCAP ``ros2`` profile as rosbag2's MCAP storage plugin writes it
(MCAP specification, appendix "Well-known profiles / ros2"; rosbag2_storage_mcap):

* header profile ``ros2``; one schema per message type, named ``pkg/msg/Name``,
  encoding ``ros2msg``, holding the complete definition
  (:mod:`.message_definitions`); one channel per topic, message encoding ``cdr``, with
  channel metadata ``offered_qos_profiles`` (YAML) and ``topic_type_hash``;
* messages are stored as the CDR bytes received, never re-serialized;
* ``log_time`` = the time the message was received [ns since the Unix epoch];
  ``publish_time`` = its ``header.stamp`` when the type's first field is a
  ``std_msgs/Header`` (the time of the block's first sample, simulation or replayed time
  — docs/conventions.md "Time"), otherwise the receive time. (rosbag2 puts the DDS
  source timestamp there; the header stamp is what this system's readers need.)
  ``sequence`` counts the messages of each channel in each file from 0.

Chunks are compressed (zstd or lz4) and closed when their uncompressed size reaches
``chunk_size_bytes`` or their first message is ``chunk_max_age_s`` old. Every closed
chunk (with its message indexes) is handed to the operating system at once (the file is
unbuffered), so a recorder killed with SIGKILL loses at most the open chunk: the file
reads back up to the last completed chunk (:mod:`.bag_reader`). The folder is split
into ``<bag>_0.mcap``, ``<bag>_1.mcap``, ... by size or by duration, and its
``metadata.yaml`` (:mod:`.bag_metadata`) is rewritten at each split and at close. As
rosbag2 does, every file also carries the bag's metadata as the MCAP metadata record
``rosbag2`` / ``serialized_metadata``, written when the file is opened and again when it is
finished (:func:`.bag_metadata.rosbag2_record`).

A failed write (disk full, I/O error) never raises to the caller: the writer abandons
the open file (what it holds up to its last complete chunk stays readable), drops every
message until :meth:`BagWriter.retry` manages to open a new file, and counts what it
dropped (:class:`RecordingStatus`). With ``max_total_bytes`` and ``max_age_s`` the oldest
closed files of the output folder are deleted to keep the recordings under that size and
age (:mod:`.retention`).
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from typing import Callable

import yaml
from mcap.writer import CompressionType, Writer

from .bag_metadata import ROSBAG2_RECORD, FileSummary, TopicInfo, rosbag2_record, write_metadata
from .bag_reader import IDENTITY_RECORD
from .cdr_stamp import header_stamp_ns
from .errors import RecordingError
from .message_definitions import SCHEMA_ENCODING
from .retention import enforce as enforce_retention

PROFILE = "ros2"
MESSAGE_ENCODING = "cdr"
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}
#: Default chunk size: 768 KiB, the default of the MCAP C++ writer used by rosbag2.
DEFAULT_CHUNK_SIZE_BYTES = 768 * 1024
#: Size of an MCAP Message record without its data: opcode 1 + length 8 + channel id 2
#: + sequence 4 + log time 8 + publish time 8 (MCAP specification, "Message").
MESSAGE_RECORD_OVERHEAD = 31
_NEVER = 2**62
#: The MCAP header's library field.
LIBRARY = "bogie_recording (mcap-python)"


@dataclass(frozen=True)
class RecordingSettings:
    """How a bag is chunked, compressed and split. Zero disables a limit.

    compression       ``"zstd"``, ``"lz4"`` or ``"none"`` (per chunk)
    chunk_size_bytes  close a chunk once its uncompressed content reaches this size
    chunk_max_age_s   ... or once its first message is this old [s]; bounds what a
                      crash loses on slow topics
    split_size_bytes  start a new file once the current one reaches this size
    split_duration_s  start a new file once the current one spans this long [s]
    custom_data       strings stored in metadata.yaml's ``custom_data`` and, in every
                      file, as an MCAP metadata record named ``bogie_fleet`` (the
                      vehicle and bogie identity and the FE table digest that
                      ``bogie fleet`` reads)
    max_total_bytes   keep the closed files of the output folder (the parent of the bag
                      folder) and the open one under this size, deleting the oldest
                      closed files first (at each split the closed ones are brought under
                      ``max_total_bytes - split_size_bytes``, room for the next file);
                      needs ``split_size_bytes`` of at most half
    max_age_s         ... and delete the closed files last written more than this long
                      ago [s] (wall clock); the open file is never deleted, so split the
                      recording for the limit to hold
    """

    compression: str = "zstd"
    chunk_size_bytes: int = DEFAULT_CHUNK_SIZE_BYTES
    chunk_max_age_s: float = 1.0
    split_size_bytes: int = 0
    split_duration_s: float = 0.0
    custom_data: dict = field(default_factory=dict)
    max_total_bytes: int = 0
    max_age_s: float = 0.0

    def __post_init__(self):
        if self.compression not in COMPRESSIONS:
            raise RecordingError(
                f"compression: {self.compression!r} is not one of {sorted(COMPRESSIONS)}")
        for name in ("chunk_size_bytes", "split_size_bytes", "max_total_bytes"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise RecordingError(f"{name}: {value!r} is not a whole number >= 0")
        if self.chunk_size_bytes == 0:
            raise RecordingError("chunk_size_bytes: must be > 0")
        for name in ("chunk_max_age_s", "split_duration_s", "max_age_s"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not value >= 0 or value == float("inf"):
                raise RecordingError(f"{name}: {value!r} is not a finite number >= 0")
        if self.max_total_bytes and not 0 < self.split_size_bytes <= self.max_total_bytes // 2:
            raise RecordingError(f"max_total_bytes: {self.max_total_bytes} needs split_size_bytes "
                                 f"between 1 and half of it (got {self.split_size_bytes}), so "
                                 "that closed files can be deleted")


@dataclass(frozen=True)
class RecordingStatus:
    """A snapshot of a recording, for /diagnostics."""

    bag_dir: str
    file_path: str
    messages_written: int
    bytes_written: int
    chunks_written: int
    split_count: int
    topic_count: int
    messages_by_topic: dict
    messages_dropped: int = 0
    dropped_by_topic: dict = field(default_factory=dict)
    failure: str = ""
    failures: int = 0
    files_deleted: int = 0


class _UnbufferedFile:
    """A binary file whose every ``write`` goes straight to the operating system.

    The MCAP writer wraps a raw ``FileIO`` in a ``BufferedWriter``, which would keep the
    tail of a finished chunk in process memory, lost on SIGKILL; this class is not a
    ``RawIOBase``, so the writer uses it as it is.
    """

    def __init__(self, path: str):
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._position = 0

    def write(self, data) -> int:
        view = memoryview(data)
        while view:
            written = os.write(self._fd, view)
            view = view[written:]
        self._position += len(data)
        return len(data)

    def tell(self) -> int:
        return self._position

    def flush(self) -> None:
        """Nothing is buffered here; the data are in the OS page cache already."""

    def close(self) -> None:
        os.close(self._fd)


class _McapFile:
    """One open MCAP file of the bag, with its chunk accounting."""

    def __init__(self, path: str, settings: RecordingSettings, library: str, rosbag2_metadata: dict):
        self.stream = _UnbufferedFile(path)
        # Chunks are closed here (size and age), not by the writer's own size check.
        self.writer = Writer(self.stream, chunk_size=_NEVER,
                             compression=COMPRESSIONS[settings.compression])
        try:
            self.writer.start(profile=PROFILE, library=library)
            if settings.custom_data:
                self.writer.add_metadata(IDENTITY_RECORD, {str(k): str(v) for k, v in settings.custom_data.items()})
            self.writer.add_metadata(ROSBAG2_RECORD, rosbag2_metadata)
        except OSError:
            self.stream.close()
            raise
        self.channels: dict[str, int] = {}
        self.sequences: dict[str, int] = {}
        self.pending_bytes = 0
        self.pending_since_ns: int | None = None
        self.chunks = 0

    def register(self, topic: TopicInfo, schema_ids: dict[str, int]) -> None:
        if topic.type_name not in schema_ids:
            schema_ids[topic.type_name] = self.writer.register_schema(
                name=topic.type_name, encoding=SCHEMA_ENCODING,
                data=topic.definition.encode("utf-8"))
        metadata = {"offered_qos_profiles": yaml.safe_dump(
                        [dict(q) for q in topic.qos_profiles], sort_keys=False).strip()
                    if topic.qos_profiles else "",
                    "topic_type_hash": topic.type_hash}
        self.channels[topic.name] = self.writer.register_channel(
            topic=topic.name, message_encoding=MESSAGE_ENCODING,
            schema_id=schema_ids[topic.type_name], metadata=metadata)
        self.sequences[topic.name] = 0

    def add(self, topic: str, cdr: bytes, log_time_ns: int, publish_time_ns: int,
            now_ns: int) -> None:
        self.writer.add_message(channel_id=self.channels[topic], log_time=log_time_ns,
                                data=cdr, publish_time=publish_time_ns,
                                sequence=self.sequences[topic])
        self.sequences[topic] += 1
        self.pending_bytes += MESSAGE_RECORD_OVERHEAD + len(cdr)
        if self.pending_since_ns is None:
            self.pending_since_ns = now_ns

    def close_chunk(self) -> None:
        if self.pending_since_ns is None:
            return
        self.writer.flush()
        self.chunks += 1
        self.pending_bytes = 0
        self.pending_since_ns = None

    def finish(self, rosbag2_metadata: dict) -> None:
        self.close_chunk()
        self.writer.add_metadata(ROSBAG2_RECORD, rosbag2_metadata)
        self.writer.finish()
        self.stream.close()


class BagWriter:
    """Records serialized messages into a new bag folder ``bag_dir``.

    Not thread-safe: call it from one thread (the recorder node's callbacks share one
    mutually exclusive callback group). ``clock`` (monotonic ns) only times chunk ages.
    """

    def __init__(self, bag_dir: str, settings: RecordingSettings = RecordingSettings(),
                 clock: Callable[[], int] = time.monotonic_ns):
        bag_dir = os.path.abspath(bag_dir)
        if os.path.exists(bag_dir):
            raise RecordingError(f"bag folder {bag_dir} exists already; choose a new name")
        try:
            os.makedirs(bag_dir)
        except OSError as exc:
            raise RecordingError(f"bag folder {bag_dir}: cannot create it: "
                                 f"{exc.strerror or exc}") from None
        self.bag_dir = bag_dir
        self.settings = settings
        self._clock = clock
        self._topics: dict[str, TopicInfo] = {}
        self._files: list[FileSummary] = []
        self._closed_bytes = 0
        self._closed_chunks = 0
        self._messages = 0
        self._messages_by_topic: dict[str, int] = {}
        self._file: _McapFile | None = None
        self._next_index = 0     # of the next file, <bag>_<index>.mcap
        self._closed = False
        self.failure = ""        # why the writer is suspended ('' while recording)
        self._failures = 0
        self._dropped = 0
        self._dropped_by_topic: dict[str, int] = {}
        self._files_deleted = 0
        try:
            self._apply_retention()
            self._open_next_file()
        except OSError as exc:
            raise RecordingError(f"bag folder {bag_dir}: cannot write: {exc.strerror or exc}") from None

    # -- topics and messages ---------------------------------------------------------

    def add_topic(self, topic: TopicInfo) -> None:
        """Declare a topic before writing its messages (again: a no-op if unchanged)."""
        known = self._topics.get(topic.name)
        if known is not None:
            if known.type_name != topic.type_name:
                raise RecordingError(
                    f"topic {topic.name}: type {topic.type_name} differs from the "
                    f"recorded {known.type_name}")
            return
        if self._closed:
            raise RecordingError(f"bag {self.bag_dir}: closed, cannot add {topic.name}")
        self._topics[topic.name] = topic
        if self._file is not None:  # else registered in the next file (retry)
            self._guarded(f"adding {topic.name}", self._register_and_describe, topic)

    def _register_and_describe(self, topic: TopicInfo) -> None:
        self._file.register(topic, self._schema_ids)
        self._write_metadata()

    def write(self, topic: str, cdr: bytes, log_time_ns: int) -> bool:
        """Record one message of a declared topic received at ``log_time_ns``.

        The publish time is the header stamp for types starting with a header (when
        valid), else ``log_time_ns``. Returns False when the message was dropped (the
        writer is suspended after a failed write, see :meth:`retry`).
        """
        if self._closed:
            raise RecordingError(f"bag {self.bag_dir}: closed, cannot write {topic}")
        info = self._topics.get(topic)
        if info is None:
            raise RecordingError(f"topic {topic}: not declared with add_topic()")
        if log_time_ns < 0:
            raise RecordingError(f"topic {topic}: log time {log_time_ns} ns is negative")
        if self._file is None or not self._guarded(f"writing {topic}", self._write, topic, info,
                                                   cdr, log_time_ns):
            self._dropped += 1
            self._dropped_by_topic[topic] = self._dropped_by_topic.get(topic, 0) + 1
            return False
        return True

    def _write(self, topic: str, info: TopicInfo, cdr: bytes, log_time_ns: int) -> None:
        publish_time_ns = header_stamp_ns(cdr) if info.has_header else None
        if publish_time_ns is None:
            publish_time_ns = log_time_ns
        summary = self._files[-1]
        if (self.settings.split_duration_s and summary.message_count
                and log_time_ns - summary.start_ns >= self.settings.split_duration_s * 1e9):
            self._split()
            summary = self._files[-1]
        self._file.add(topic, bytes(cdr), log_time_ns, publish_time_ns, self._clock())
        summary.add(topic, log_time_ns)
        self._messages += 1
        self._messages_by_topic[topic] = self._messages_by_topic.get(topic, 0) + 1
        if self._file.pending_bytes >= self.settings.chunk_size_bytes:
            self._file.close_chunk()
        if (self.settings.split_size_bytes and self._file.stream.tell()
                + self._file.pending_bytes >= self.settings.split_size_bytes):
            self._split()

    def _guarded(self, what: str, action, *args) -> bool:
        """Run a file operation; on an OSError suspend the writer (see :meth:`retry`)."""
        try:
            action(*args)
            return True
        except OSError as exc:
            self._suspend(f"{what}: {exc.strerror or exc}")
            return False

    def _suspend(self, problem: str) -> None:
        """Abandon the open file (readable up to its last complete chunk) and stop writing."""
        self.failure = problem
        self._failures += 1
        self._abandon_file()
        try:
            self._write_metadata()
        except OSError:
            pass

    def _abandon_file(self) -> None:
        """Close the open file without its summary; a file that got no message is removed."""
        if self._file is not None:
            try:
                self._file.stream.close()
            except OSError:
                pass
            self._file = None
        if self._files and self._files[-1].message_count == 0:
            self._next_index -= 1  # the next file takes its name
            try:
                os.remove(os.path.join(self.bag_dir, self._files.pop().path))
            except OSError:
                pass
        elif self._files:
            path = os.path.join(self.bag_dir, self._files[-1].path)
            self._closed_bytes += os.path.getsize(path) if os.path.exists(path) else 0

    def retry(self) -> bool:
        """After a failure, try to go on in a new file (after applying retention).

        Returns True when recording again (or never suspended). Call it periodically.
        """
        if self._closed or not self.failure:
            return not self._closed
        try:
            self._apply_retention()
            self._open_next_file()
        except OSError as exc:
            self._abandon_file()
            self.failure = f"{self.failure.split('; retry: ')[0]}; retry: {exc.strerror or exc}"
            return False
        self.failure = ""
        return True

    def flush_if_due(self) -> bool:
        """Close the open chunk if its first message is ``chunk_max_age_s`` old.

        Call it periodically (a timer) so that a quiet topic's last messages do not wait
        in memory; returns whether a chunk was closed.
        """
        f = self._file
        if (f is None or f.pending_since_ns is None or not self.settings.chunk_max_age_s
                or self._clock() - f.pending_since_ns < self.settings.chunk_max_age_s * 1e9):
            return False
        return self._guarded("closing a chunk", f.close_chunk)

    def close(self) -> None:
        """Finish the last file (summary section and footer) and write metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        if self._file is not None:
            self._guarded("finishing the file", self._finish_file)
        try:
            self._write_metadata()
        except OSError:
            pass

    @property
    def status(self) -> RecordingStatus:
        """Counters of the recording so far."""
        current = self._file.stream.tell() if self._file else 0
        chunks = self._file.chunks if self._file else 0
        return RecordingStatus(
            bag_dir=self.bag_dir,
            file_path=os.path.join(self.bag_dir, self._files[-1].path) if self._file else "",
            messages_written=self._messages,
            bytes_written=self._closed_bytes + current,
            chunks_written=self._closed_chunks + chunks,
            split_count=len(self._files) - 1,
            topic_count=len(self._topics),
            messages_by_topic=dict(self._messages_by_topic),
            messages_dropped=self._dropped, dropped_by_topic=dict(self._dropped_by_topic),
            failure=self.failure, failures=self._failures, files_deleted=self._files_deleted)

    # -- files -----------------------------------------------------------------------

    def _open_next_file(self) -> None:
        name = f"{os.path.basename(self.bag_dir)}_{self._next_index}.mcap"
        self._next_index += 1
        self._files.append(FileSummary(path=name))
        self._schema_ids: dict[str, int] = {}
        self._file = _McapFile(os.path.join(self.bag_dir, name), self.settings, LIBRARY, self._rosbag2_record())
        for topic in self._topics.values():
            self._file.register(topic, self._schema_ids)
        self._write_metadata()

    def _finish_file(self) -> None:
        self._file.finish(self._rosbag2_record())
        self._closed_bytes += self._file.stream.tell()
        self._closed_chunks += self._file.chunks
        self._file = None

    def _split(self) -> None:
        self._finish_file()
        self._apply_retention()
        self._open_next_file()

    def _rosbag2_record(self) -> dict:
        return rosbag2_record(self._files, list(self._topics.values()), self.settings.compression,
                              self.settings.custom_data)

    def apply_retention(self) -> str:
        """Delete the closed files beyond the limits now (call it periodically: files age
        between splits). Returns '' or why a file could not be deleted; recording goes on."""
        if self._closed:
            return ""
        try:
            self._apply_retention()
        except OSError as exc:
            return f"retention in {os.path.dirname(self.bag_dir)}: {exc.strerror or exc}"
        return ""

    def _apply_retention(self) -> None:
        """Delete the closed files older than ``max_age_s`` and the oldest closed files
        beyond what leaves room for a whole open file."""
        settings = self.settings
        if not settings.max_total_bytes and not settings.max_age_s:
            return
        protect = frozenset() if self._file is None else frozenset(
            [os.path.join(self.bag_dir, self._files[-1].path)])
        limit = settings.max_total_bytes - settings.split_size_bytes if settings.max_total_bytes else 0
        deleted = enforce_retention(os.path.dirname(self.bag_dir), limit, protect, settings.max_age_s)
        own = {os.path.basename(p) for p in deleted if os.path.dirname(p) == self.bag_dir}
        if own:
            self._files = [f for f in self._files if f.path not in own]
        self._files_deleted += len(deleted)

    def _write_metadata(self) -> None:
        write_metadata(self.bag_dir, self._files, list(self._topics.values()),
                       self.settings.compression, self.settings.custom_data)
