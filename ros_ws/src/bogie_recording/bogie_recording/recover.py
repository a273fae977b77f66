"""Recover killed recordings (the tolerant reading itself is :mod:`bogie_recording.bag_reader`).

No rclpy. :func:`recover` rewrites the readable part of a file that was cut short (up
to its last complete chunk, as the tolerant reader sees it) as a complete MCAP file
(summary, indexes, footer) — the equivalent of ``mcap recover`` — and
:func:`recover_bag` does so for every truncated file of a bag folder and rewrites its
``metadata.yaml``.
"""
from __future__ import annotations

import os
from typing import NamedTuple

import yaml
from mcap.records import Channel, Chunk, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC, Writer

from .bag_metadata import ROSBAG2_RECORD, FileSummary, TopicInfo, rosbag2_record, write_metadata
from .bag_reader import DAMAGE_ERRORS, bag_files, is_complete, iter_channel_records, iter_records
from .bag_writer import COMPRESSIONS, DEFAULT_CHUNK_SIZE_BYTES, LIBRARY, PROFILE
from .errors import RecordingError
from .message_definitions import starts_with_header

__all__ = ["recover", "recover_bag"]


class FileSettings(NamedTuple):
    """What a recording's file says about how it was written (read up to any damage)."""

    compression: str | None   # its first chunk's: "zstd", "lz4" or "none"; None without a chunk
    custom_data: dict         # custom_data of its last rosbag2 record, less chunk_compression
    metadata: list            # its MCAP metadata records other than rosbag2's


def file_settings(path: str) -> FileSettings:
    """Compression, custom data and metadata records of an MCAP file, whole or cut short."""
    compression, custom_data, metadata = None, {}, []
    with open(path, "rb") as stream:
        try:
            for record in StreamReader(stream, emit_chunks=True).records:
                if isinstance(record, Chunk) and compression is None:
                    compression = record.compression or "none"
                elif isinstance(record, Metadata) and record.name == ROSBAG2_RECORD:
                    document = yaml.safe_load(record.metadata.get("serialized_metadata") or "{}") or {}
                    custom_data = dict(document.get("custom_data") or {})
                    custom_data.pop("chunk_compression", None)
                elif isinstance(record, Metadata):
                    metadata.append(record)
        except DAMAGE_ERRORS:
            pass
    return FileSettings(compression, custom_data, metadata)


def recover(source: str, destination: str, compression: str | None = None,
            chunk_size_bytes: int = DEFAULT_CHUNK_SIZE_BYTES) -> FileSummary:
    """Rewrite the readable part of an MCAP file as a complete file (``mcap recover``).

    Schemas, channels and messages (times, sequence, bytes) are copied unchanged in file
    order, up to the last complete chunk of ``source``, and so are its metadata records;
    ``destination`` gets a summary section, chunk and message indexes, a new ``rosbag2``
    metadata record and a footer. Its chunks are compressed like the source's unless
    ``compression`` says otherwise. ``destination`` must not exist. Returns what was
    recovered (message count, time range, counts per topic).
    """
    if os.path.exists(destination):
        raise RecordingError(f"{destination}: exists already; recover() does not overwrite")
    try:
        with open(source, "rb") as stream:
            head = stream.read(len(MCAP0_MAGIC))
    except OSError as exc:
        raise RecordingError(f"{source}: cannot read: {exc.strerror}") from None
    if head != MCAP0_MAGIC:
        raise RecordingError(f"{source}: not an MCAP file (it does not start with the MCAP magic); "
                             "nothing to recover")
    found = file_settings(source)
    compression = compression or found.compression or "zstd"
    summary = FileSummary(path=os.path.basename(destination))
    schemas: dict[int, Schema] = {}
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    topics: dict[int, TopicInfo] = {}
    with open(destination, "wb") as stream:
        writer = Writer(stream, chunk_size=chunk_size_bytes,
                        compression=COMPRESSIONS[compression])
        writer.start(profile=PROFILE, library=LIBRARY + " recover")
        for record in found.metadata:
            writer.add_metadata(record.name, record.metadata)
        for record in iter_records(source, strict=False):
            if isinstance(record, Schema):
                schemas[record.id] = record
                schema_ids[record.id] = writer.register_schema(
                    record.name, record.encoding, record.data)
            elif isinstance(record, Channel):
                channel_ids[record.id] = writer.register_channel(
                    record.topic, record.message_encoding,
                    schema_ids.get(record.schema_id, 0), record.metadata)
                topics[record.id] = _topic_info(record, schemas.get(record.schema_id))
            else:
                writer.add_message(channel_ids[record.channel_id], record.log_time,
                                   record.data, record.publish_time, record.sequence)
                summary.add(topics[record.channel_id].name, record.log_time)
        writer.add_metadata(ROSBAG2_RECORD, rosbag2_record([summary], list(topics.values()), compression,
                                                           found.custom_data))
        writer.finish()
    return summary


def recover_bag(bag_dir: str) -> list[str]:
    """Make a killed recording's bag folder whole again; returns the files recovered.

    Every truncated ``.mcap`` file is rewritten in place by :func:`recover` (the damaged
    original is kept as ``<file>.truncated``); then ``metadata.yaml`` is rewritten from
    the files' contents, so ``ros2 bag``, ``rosbags`` and :func:`read_messages` read the
    whole bag.
    """
    if not os.path.isdir(bag_dir):
        raise RecordingError(f"{bag_dir}: not a bag folder")
    recovered = []
    summaries: list[FileSummary] = []
    topics: dict[str, TopicInfo] = {}
    files = bag_files(bag_dir)
    settings = file_settings(files[0]) if files else FileSettings(None, {}, [])
    for file_path in files:
        if not is_complete(file_path):
            partial = file_path + ".recovering"
            if os.path.exists(partial):
                os.remove(partial)  # left by an interrupted earlier attempt
            recover(file_path, partial)
            os.replace(file_path, file_path + ".truncated")
            os.replace(partial, file_path)
            recovered.append(file_path)
        summary = FileSummary(path=os.path.basename(file_path))
        for channel, schema, message in iter_channel_records(file_path, strict=True):
            if message is None:
                topics.setdefault(channel.topic, _topic_info(channel, schema))
            else:
                summary.add(channel.topic, message.log_time)
        summaries.append(summary)
    write_metadata(bag_dir, summaries, list(topics.values()), settings.compression or "zstd", settings.custom_data)
    return recovered


def _topic_info(channel: Channel, schema: Schema | None) -> TopicInfo:
    """A bag topic's description rebuilt from its MCAP channel and schema."""
    definition = schema.data.decode("utf-8") if schema else ""
    qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles") or "[]") or []
    return TopicInfo(name=channel.topic, type_name=schema.name if schema else "",
                     definition=definition, has_header=starts_with_header(definition),
                     qos_profiles=tuple(qos),
                     type_hash=channel.metadata.get("topic_type_hash", ""))
