"""Read the project's MCAP bags (and any rosbag2 MCAP bag) tolerantly, ROS-free.

One reader serves the replay node, ``bogie life``, ``bogie fleet``, the demo and the
tests: :func:`bag_files` lists a bag's files in the order its ``metadata.yaml`` gives
(or by their ``_<index>.mcap`` suffix when the recorder was killed before writing it),
:func:`iter_raw_records` walks each file front to back, and :func:`read_messages`
decodes the messages, either with ``mcap-ros2-support`` (fields as Python values) or,
with ``numpy_arrays=True``, with :mod:`bogie_recording.cdr` (arrays of numbers as numpy
views of the payload: the fast path for force and stress blocks).

Speed. A force block of 100 x 6 samples is a 4.8 kB message, so the cost per message
decides: the walk frames each record with one ``struct`` call on a ``memoryview`` of the
decompressed chunk (no record objects, no copies of payloads) and a run of messages of one
channel and length with one numpy comparison, skips the channels not asked for before
decoding, and decodes a chunk's messages of one channel and size at once
(:mod:`bogie_recording.cdr_batch`), the others with a function generated for the type
(:mod:`bogie_recording.cdr`). A chunk's CRC-32 is ISA-L's (``isal``, ~5x zlib's).
``bench/bench_bag_decoding.py`` measures it beside the decompression alone, message by
message, mcap's reader and mcap-ros2-support, and says where a MB of file goes.

Crash tolerance. A file whose writer was killed has no summary section and no footer;
the ``mcap`` package's indexed reader needs the footer, and this version (1.6) has no
tolerant mode. The walk therefore reads the file front to back and stops at the first
record that is incomplete or whose chunk fails its CRC: everything up to the last
completed chunk comes back (``bogie bag recover`` rewrites such a file whole).
"""
from __future__ import annotations

import glob
import io
import os
import re
import struct
import threading
import warnings
from typing import Any, Iterable, Iterator, NamedTuple

import lz4.frame
import numpy as np
import yaml
import zstandard
from isal.isal_zlib import crc32
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap_ros2.decoder import DecoderFactory

from .cdr import CdrError, decoder_for
from .cdr_batch import Wrap, batch_decoder_for
from .errors import RecordingError, TruncatedBagError

METADATA_FILE = "metadata.yaml"
#: Name of the MCAP metadata record holding a bag's identity (vehicle, bogie, table digest).
IDENTITY_RECORD = "bogie_fleet"


_MAGIC = bytes((137, 77, 67, 65, 80, 48, 13, 10))
MAGIC_SIZE = len(_MAGIC)
# MCAP opcodes (specification, "Records") and the fixed parts of the records parsed here.
_OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_METADATA, _OP_DATA_END = 2, 3, 4, 5, 6, 12, 15
_WANTED = frozenset((_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_METADATA))
_RECORD_HEAD = struct.Struct("<BQ")          # opcode, body length
_MESSAGE_HEAD = struct.Struct("<HIQQ")       # channel id, sequence, log time, publish time; then the data
_CHUNK_HEAD = struct.Struct("<QII")          # uncompressed size, uncompressed CRC, compression's length
_U64 = struct.Struct("<Q")
_UNSEEN = object()
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
# What a damaged tail can raise while it is parsed or decompressed (lz4: RuntimeError).
DAMAGE_ERRORS = (McapError, struct.error, ValueError, EOFError, RuntimeError,
           zstandard.ZstdError)


class RecordedMessage(NamedTuple):
    """One decoded message: topic, receive time and header stamp [ns since the epoch].

    ``message`` has the type's fields as attributes (arrays are Python lists: use
    ``numpy.asarray(m.message.data_n).reshape(m.message.n_samples, -1)`` for a block).
    """

    topic: str
    log_time_ns: int
    publish_time_ns: int
    message: Any
    type_name: str = ""


def block_array(message) -> np.ndarray:
    """The samples of a decoded ForceBlock [N] or StressBlock [Pa] as an array.

    Shape ``(n_samples, n_columns)``: columns are ``channel_names`` (forces) or the
    hotspots (stress), row-major as in the message (docs/conventions.md).
    """
    for field in ("data_n", "data_pa"):
        if hasattr(message, field):
            data = np.asarray(getattr(message, field), dtype=np.float64)
            break
    else:
        raise RecordingError(f"{type(message).__name__}: neither data_n nor data_pa: not a block")
    n_samples = int(message.n_samples)
    if n_samples == 0 or data.size % n_samples:
        raise RecordingError(f"{type(message).__name__}: {data.size} values do not make "
                             f"{n_samples} rows")
    return data.reshape(n_samples, data.size // n_samples)


def is_complete(path: str) -> bool:
    """Whether an MCAP file ends with its footer's magic (was closed by its writer)."""
    try:
        with open(path, "rb") as stream:
            head = stream.read(MAGIC_SIZE)
            stream.seek(0, os.SEEK_END)
            if stream.tell() < 2 * MAGIC_SIZE:
                return False
            stream.seek(-MAGIC_SIZE, os.SEEK_END)
            return head == _MAGIC and stream.read(MAGIC_SIZE) == _MAGIC
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror}") from None


class _Damage(Exception):
    """A record of the file that is cut short or fails its check (the reader stops there)."""


def _read(stream, n: int) -> bytes:
    data = stream.read(n)
    if len(data) != n:
        raise _Damage(f"ends inside a record ({len(data)} of {n} bytes)")
    return data


_SCRATCH = threading.local()


def _read_chunk(stream, n: int, file_size: int) -> memoryview:
    """The next ``n`` bytes of ``stream`` (a compressed chunk, only needed until it is
    decompressed) in this thread's scratch buffer, grown as needed and reused from chunk
    to chunk and file to file (no fresh allocation per chunk)."""
    left = file_size - stream.tell()
    if n > left:                        # a cut file, or a damaged length: nothing to allocate
        raise _Damage(f"ends inside a record ({left} of {n} bytes)")
    scratch = getattr(_SCRATCH, "buffer", None)
    if n > POOLED_BYTES:
        scratch = bytearray(n)          # a huge chunk (another writer's): not kept
    elif scratch is None or len(scratch) < n:
        scratch = _SCRATCH.buffer = bytearray(min(max(n, 2 * len(scratch or b"")), POOLED_BYTES))
    view = memoryview(scratch)[:n]
    got = stream.readinto(view)
    if got != n:
        raise _Damage(f"ends inside a record ({got} of {n} bytes)")
    return view


def _chunk_parts(body: memoryview) -> tuple[int, int, str, memoryview]:
    """(uncompressed size, uncompressed CRC-32 (0: none), compression, compressed records) of
    a Chunk record's body: message start and end time (u64, u64), uncompressed size (u64),
    CRC (u32), compression (string), records (u64 length + bytes); MCAP specification,
    "Chunk (op=0x06)"."""
    size, crc, n = _CHUNK_HEAD.unpack_from(body, 16)
    compression = bytes(body[32:32 + n]).decode("ascii", "replace")
    (length,) = _U64.unpack_from(body, 32 + n)
    start = 40 + n
    if start + length != len(body):
        raise _Damage(f"a chunk's records take {length} bytes, its record {len(body) - start}")
    return size, crc, compression, body[start:]


def _decompress_into(view: memoryview, crc: int, compression: str, packed: memoryview,
                     zstd: zstandard.ZstdDecompressor) -> None:
    """A chunk's records decompressed into ``view`` (exactly their size), checked against
    the chunk's CRC."""
    size = len(view)
    if compression == "zstd":
        reader = zstd.stream_reader(packed)
        got = 0
        while got < size:
            n = reader.readinto(view[got:])
            if not n:
                break
            got += n
        if got != size or reader.readinto(bytearray(1)):
            raise _Damage(f"a chunk decompresses to {'more than ' if got == size else ''}{got} bytes, "
                          f"its record says {size}")
    elif compression in ("lz4", ""):
        data = lz4.frame.decompress(packed) if compression else packed
        if len(data) != size:
            raise _Damage(f"a chunk decompresses to {len(data)} bytes, its record says {size}")
        view[:] = data
    else:
        raise _Damage(f"a chunk compressed with {compression!r} (this reader knows zstd, lz4, none)")
    if crc and crc32(view) != crc:     # ISA-L's CRC-32/IEEE (zlib's polynomial), ~5x zlib's speed
        raise _Damage("a chunk fails its CRC")


#: Decompression buffers kept per thread for reuse, and the largest chunk kept in one (this
#: recorder's chunks are 768 KiB; a larger chunk of another writer gets buffers of its own).
POOL_SIZE, POOLED_BYTES = 3, 16 << 20
#: Consecutive chunks are decompressed into one buffer until the next would take it past
#: this size, and their records framed and decoded together (:class:`_Gather`).
GATHER_BYTES = 1 << 20


def _free_buffer(size: int) -> bytearray:
    """A buffer of at least ``size`` bytes from this thread's pool that nothing refers to
    any more, or a new one (kept in the pool while it has room).

    A fresh buffer per chunk costs its page faults (~40 % of the decompression itself for
    768 KiB chunks). A pooled buffer is reused only when nothing refers to it any more: the
    views of the messages decoded from it (their numpy arrays) export its memory, and a
    bytearray with exports refuses to change size, which is the test; a message kept by
    its reader therefore keeps its buffer, as with a buffer of its own."""
    pool = getattr(_SCRATCH, "pool", None)
    if pool is None:
        pool = _SCRATCH.pool = []
    for buffer in pool if size <= POOLED_BYTES else ():
        try:
            if len(buffer) < size:
                buffer.extend(bytes(size - len(buffer)))
            else:
                buffer.append(0)
                del buffer[-1]
            return buffer
        except BufferError:         # exported: still in use
            continue
    buffer = bytearray(size)
    if len(pool) < POOL_SIZE and size <= POOLED_BYTES:
        pool.append(buffer)
    return buffer


class _Gather:
    """Consecutive chunks' records decompressed back to back into one pooled buffer, framed
    and handed out together (:meth:`flush`).

    A chunk's records are a sequence of whole records, so the records of consecutive chunks
    are too; a run of one channel's messages then spans the chunks and is framed and
    decoded as one (:func:`_frames`, ``cdr_batch``). What this saves is the Python per
    chunk: a live recorder closes a chunk each second (``chunk_max_age_s``: ~10 force
    blocks, 55 kB at 1 kHz), where a run per chunk cost ~115 us of framing and batch
    decoding, a third of the chunk's decompression. A chunk is added only once it has
    decompressed and passed its CRC, and each chunk's records must end at its end (checked
    at the chunks' bounds), so what is handed out is whole chunks, as before."""

    def __init__(self):
        self.buffer: bytearray | None = None
        self.capacity = self.used = 0
        self.bounds: list[int] = []       # where each chunk after the first starts

    def add(self, size: int, crc: int, compression: str, packed: memoryview, zstd) -> Iterator:
        """Decompress a chunk of ``size`` bytes of records after the others (the gathered
        ones handed out first when it does not fit)."""
        if self.buffer is not None and self.used + size > self.capacity:
            yield from self.flush()
        if self.buffer is None:
            self.capacity = max(size, GATHER_BYTES)
            self.buffer = _free_buffer(self.capacity)
        _decompress_into(memoryview(self.buffer)[self.used:self.used + size], crc, compression, packed, zstd)
        if self.used:
            self.bounds.append(self.used)
        self.used += size

    def flush(self) -> Iterator[tuple[memoryview, list]]:
        """``(records, frames)`` of the chunks gathered (none: nothing), then empty; a
        chunk whose records overrun its end raises :class:`_Damage` after the chunks before
        it are handed out one by one."""
        if not self.used:
            return
        records, bounds = memoryview(self.buffer)[:self.used].toreadonly(), self.bounds
        self.buffer, self.used, self.bounds = None, 0, []
        try:
            frames = _frames(records, bounds)
        except _Damage:
            for a, b in zip([0, *bounds], [*bounds, len(records)]):
                yield records[a:b], _frames(records[a:b])
            raise
        yield records, frames


def iter_raw_records(path: str, strict: bool = False, chunks: bool = True) -> Iterator[tuple[int, memoryview]]:
    """``(opcode, body)`` of the schema, channel, message and metadata records of an MCAP
    file's data section, in file order, the chunks opened: the one walk over a file that
    every reader of the project goes through (no per-record objects: ``body`` is a view
    of the decompressed chunk, or of the record read from the file).

    The walk is MCAP's record framing (opcode u8, length u64, body; MCAP specification,
    "Records"); other records (indexes, attachments, the summary section) are skipped.
    The file is read record by record, so memory is a few chunks (:func:`_free_buffer`, :class:`_Gather`).
    A file that ends early (no footer, a cut record, a chunk failing its CRC or not
    decompressing) yields what precedes the damage, a whole chunk or nothing of it; then, with ``strict``,
    :class:`TruncatedBagError` is raised, else a :class:`RuntimeWarning` names the file.
    ``chunks=False`` skips the chunks unopened (the records outside them only).
    """
    for buffer, frames in _walk(path, strict, chunks):
        for opcode, start, size, count, step in frames:
            for at in range(start, start + count * step, step):
                yield opcode, buffer[at:at + size]


def _walk(path: str, strict: bool, chunks: bool = True) -> Iterator[tuple[memoryview, list]]:
    """The walk of :func:`iter_raw_records` a buffer at a time: ``(buffer, frames)``, the
    records of consecutive decompressed chunks (:class:`_Gather`: whole chunks up to
    :data:`GATHER_BYTES`) or one record's body outside chunks, and the frames of the wanted
    records in it (:func:`_frames`), a buffer's frames all found before it is yielded (a
    chunk is whole or not at all)."""
    if not os.path.isfile(path):
        raise RecordingError(f"{path}: no such MCAP file")
    zstd = zstandard.ZstdDecompressor()     # one per walk: a decompressor is not thread-safe
    gather = _Gather()
    with open(path, "rb") as stream:
        try:
            yield from _walk_records(stream, chunks, zstd, gather)
        except (_Damage,) + DAMAGE_ERRORS as exc:
            damage = exc
            try:                            # the whole chunks before the damage
                yield from gather.flush()
            except _Damage as earlier:
                damage = earlier
            problem = f"{path}: MCAP file ends early or is damaged ({damage})"
            if strict:
                raise TruncatedBagError(problem + "; run recover() on it") from None
            warnings.warn(problem + "; read up to the last complete chunk", RuntimeWarning, stacklevel=3)


def _walk_records(stream, chunks: bool, zstd: zstandard.ZstdDecompressor,
                  gather: _Gather) -> Iterator[tuple[memoryview, list]]:
    """:func:`_walk` over an open file; raises at the first damage (the chunks gathered
    before it are left in ``gather``)."""
    file_size = os.fstat(stream.fileno()).st_size
    if stream.read(MAGIC_SIZE) != _MAGIC:
        raise _Damage("does not start with the MCAP magic")
    while True:
        head = stream.read(9)
        if len(head) < 9:
            raise _Damage("ends before its footer" if not head else "ends inside a record header")
        opcode, length = _RECORD_HEAD.unpack(head)
        if opcode == _OP_CHUNK and chunks:
            yield from gather.add(*_chunk_parts(_read_chunk(stream, length, file_size)), zstd)
            continue
        if opcode not in _WANTED and opcode != _OP_FOOTER and opcode != _OP_DATA_END:
            stream.seek(length, os.SEEK_CUR)     # message indexes between chunks, attachments, ...
            continue
        yield from gather.flush()               # the records before this one first
        if opcode in _WANTED:
            yield memoryview(_read(stream, length)), [(opcode, 0, length, 1, 1)]
        elif opcode == _OP_FOOTER:
            _read(stream, length)
            if stream.read(MAGIC_SIZE) != _MAGIC:
                raise _Damage("ends inside its closing magic")
            return
        else:
            _read(stream, length)
            _check_footer(stream)   # the summary section holds nothing this walk yields
            return


# The end of a whole MCAP file: the footer record (opcode, length 20, summary start and offset
# start u64, summary CRC u32; MCAP specification, "Footer (op=0x02)"), then the magic.
_FOOTER_END = struct.Struct("<BQ20x8s")


def _check_footer(stream) -> None:
    """Raise :class:`_Damage` unless the file ends with a footer record and the magic. The
    summary section before them (schemas, channels, statistics and indexes again: 13
    records in this recorder's files) is not walked."""
    end = os.fstat(stream.fileno()).st_size
    if end - stream.tell() < _FOOTER_END.size:
        raise _Damage("ends before its footer")
    stream.seek(end - _FOOTER_END.size)
    if _FOOTER_END.unpack(stream.read(_FOOTER_END.size)) != (_OP_FOOTER, 20, _MAGIC):
        raise _Damage("ends before its footer (no footer record and closing magic at its end)")


# A record's opcode and length and, for a message, its channel id: what a run shares.
_RUN_KEY = struct.Struct("<BQH")


def _frames(records: memoryview, bounds: list[int] = ()) -> list[tuple[int, int, int, int, int]]:
    """The wanted records of decompressed chunks as ``(opcode, start, size, count, step)``:
    ``count`` records whose bodies of ``size`` bytes start at ``start``, ``start + step``, ...

    Consecutive message records of one channel and one length (a chunk of force blocks)
    are one frame, found with one numpy comparison of their heads' bytes (11 each: opcode,
    length, channel) instead of a Python step per record; any other record is a frame of
    its own (count 1). ``bounds``: where the chunks after the first start (in order), each
    of which must be a record's start (a chunk's records end at its end)."""
    unpack, key = _RECORD_HEAD.unpack_from, _RUN_KEY.unpack_from
    end, at, found = len(records), 0, []
    bounds = list(bounds)
    bound = bounds.pop(0) if bounds else end
    while at < end:
        op, n = unpack(records, at)
        step = 9 + n
        if op == _OP_MESSAGE and n >= _MESSAGE_HEAD.size and at + 2 * step <= end \
                and key(records, at) == key(records, at + step):
            heads = np.ndarray(((end - at) // step, _RUN_KEY.size), np.uint8, records, at, (step, 1))
            same = heads == heads[0]
            count = len(same) if same.all() else int(np.argmin(same.all(axis=1)))
            found.append((op, at + 9, n, count, step))
            start, at = at, at + count * step
        else:
            start, at = at, at + step
            if op in _WANTED:
                found.append((op, at - n, n, 1, step))
        while bound < at:               # a chunk starting inside this frame: at one of its records
            if (bound - start) % step:
                raise _Damage("a record runs past the end of its chunk")
            bound = bounds.pop(0) if bounds else end
    if at > end:
        raise _Damage("a record runs past the end of its chunk")
    return found


def iter_records(path: str, strict: bool = False) -> Iterator[Schema | Channel | Message]:
    """The schema, channel and message records of an MCAP file, in file order, as ``mcap``
    record objects (for copying a file: ``recover``; to read messages use
    :func:`read_messages`). Damage as :func:`iter_raw_records`."""
    for opcode, body in iter_raw_records(path, strict):
        if opcode == _OP_MESSAGE:
            channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(body)
            yield Message(channel_id=channel_id, sequence=sequence, log_time=log_time, publish_time=publish_time,
                          data=bytes(body[_MESSAGE_HEAD.size:]))
        elif opcode != _OP_METADATA:
            yield _parse(opcode, body)


class ChannelRecord(NamedTuple):
    """A channel of an MCAP file with its schema, and one of its messages (or None)."""

    channel: Channel
    schema: Schema | None
    message: Message | None  # None: the channel record itself, where the file first names it


def iter_channel_records(path: str, strict: bool = False) -> Iterator[ChannelRecord]:
    """The channels and messages of one MCAP file in file order, each with its channel and schema
    (for rewriting or summing up a file: ``recover_bag``; to read messages use :func:`read_messages`).

    Each channel comes once with ``message=None`` where its record stands (so a topic with no
    message is seen too), then with each of its messages; ``strict`` as in :func:`iter_raw_records`.
    A message before its channel record raises :class:`RecordingError`.
    """
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    for record in iter_records(path, strict=strict):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
            yield ChannelRecord(record, schemas.get(record.schema_id), None)
        else:
            channel = channels.get(record.channel_id)
            if channel is None:
                raise RecordingError(f"{path}: message on channel {record.channel_id} before its channel record")
            yield ChannelRecord(channel, schemas.get(channel.schema_id), record)


def _parse(opcode: int, body: memoryview):
    """A Schema, Channel or Metadata record object of its body (mcap's parsers)."""
    stream = ReadDataStream(io.BytesIO(body))
    return {_OP_SCHEMA: Schema, _OP_CHANNEL: Channel, _OP_METADATA: Metadata}[opcode].read(stream)


def read_metadata(path: str, name: str) -> dict | None:
    """The first MCAP metadata record called ``name`` of a file (its key/value map), or
    None; a damaged file is read up to the damage, quietly."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for opcode, body in iter_raw_records(path, chunks=False):
            if opcode == _OP_METADATA:
                record = _parse(opcode, body)
                if record.name == name:
                    return dict(record.metadata)
    return None


def bag_information(bag_dir: str) -> dict | None:
    """``rosbag2_bagfile_information`` of a bag folder's ``metadata.yaml`` (None without one).

    Read with libyaml's loader where PyYAML has it (a bag's metadata takes ~10 ms to the
    pure-Python one: more than decoding a minute of force blocks)."""
    metadata_path = os.path.join(bag_dir, METADATA_FILE)
    if not os.path.isfile(metadata_path):
        return None
    try:
        with open(metadata_path, encoding="utf-8") as stream:
            info = yaml.load(stream, Loader=_YAML_LOADER)["rosbag2_bagfile_information"]
    except (OSError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise RecordingError(f"{metadata_path}: not a rosbag2 metadata file: {exc}") from None
    if not isinstance(info, dict):
        raise RecordingError(f"{metadata_path}: not a rosbag2 metadata file")
    return info


def bag_files(path: str) -> list[str]:
    """The MCAP files of a bag: ``path`` itself, or a bag folder's files in order.

    A folder's order comes from its ``metadata.yaml``, or, when that is missing (the
    recorder was killed before writing it), from the ``_<index>.mcap`` suffixes.
    """
    if os.path.isfile(path):
        return [path]
    if not os.path.isdir(path):
        raise RecordingError(f"{path}: no such MCAP file or bag folder")
    listed = _listed_files(os.path.join(path, METADATA_FILE))
    info = None if listed is not None else bag_information(path)
    if info is not None:
        try:
            listed = list(info["relative_file_paths"])
        except (KeyError, TypeError) as exc:
            raise RecordingError(f"{os.path.join(path, METADATA_FILE)}: not a rosbag2 metadata file: "
                                 f"{exc}") from None
    if listed is not None:
        return [os.path.join(path, p) for p in listed]

    def index(name: str) -> tuple[int, str]:
        match = re.search(r"_(\d+)\.mcap$", name)
        return (int(match.group(1)) if match else -1, name)

    files = sorted(glob.glob(os.path.join(glob.escape(path), "*.mcap")), key=index)
    if not files:
        raise RecordingError(f"{path}: bag folder holds no .mcap file")
    return files


# ``relative_file_paths`` as a block sequence of plain ``.mcap`` names (as this recorder and
# rosbag2 write it), the next line back at the key's indentation or less.
_FILE_LIST = re.compile(r"^( *)relative_file_paths:[ ]*\n((?:\1 *- [\w.\-/]+\.mcap[ ]*\n)+)(?!\1 +\S| *- )", re.M)


def _listed_files(metadata_path: str) -> list[str] | None:
    """A ``metadata.yaml``'s ``relative_file_paths`` read without a YAML parser (a bag's
    metadata takes ~1-2 ms to PyYAML even with libyaml: as long as decoding a bag of
    a minute of force blocks), when they stand in the plain form this recorder and rosbag2
    write; None for anything else (the file is then parsed as YAML)."""
    try:
        with open(metadata_path, encoding="utf-8") as stream:
            text = stream.read()
    except (OSError, UnicodeDecodeError):
        return None
    match = _FILE_LIST.search(text)
    if (match is None or text.count("relative_file_paths") != 1
            or not text.startswith("rosbag2_bagfile_information:")):
        return None
    return [line.strip()[2:].strip() for line in match.group(2).splitlines()]


def read_messages(path: str, topics: Iterable[str] | None = None, strict: bool = False,
                  numpy_arrays: bool = False) -> Iterator[RecordedMessage]:
    """Decoded messages of a bag (an ``.mcap`` file or a bag folder), in recorded order.

    Recorded order is arrival order; receive stamps (``log_time_ns``) of different
    topics can interleave slightly differently. Each topic's messages are in order.

    ``topics`` limits the output to these topic names (the others are not decoded). A
    truncated file is read up to its last complete chunk (see :func:`iter_raw_records`
    for ``strict``). With ``numpy_arrays`` the messages are decoded by
    :mod:`bogie_recording.cdr` (arrays of numbers as read-only numpy views of the chunk
    they were read from: a message kept keeps its chunk, some hundred kB, alive), a
    chunk's messages of one channel and size at once where they share one layout
    (:mod:`bogie_recording.cdr_batch`), else by mcap-ros2-support (Python lists). A
    channel whose encoding is not CDR with a ``ros2msg`` schema, or a payload that does
    not fit its schema, raises :class:`RecordingError`.
    """
    wanted = None if topics is None else set([topics] if isinstance(topics, str) else topics)
    channel_of = _U16.unpack_from
    for file_path in bag_files(path):
        factory = DecoderFactory()  # schema ids are per file
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        # channel id -> _Channel, or None: a channel not asked for
        decoding: dict[int, _Channel | None] = {}
        for buffer, frames in _walk(file_path, strict):
            pending: list = []      # (channel, start, size) of single wanted messages not yet decoded
            for opcode, start, size, count, step in frames:
                if opcode == _OP_MESSAGE:
                    (channel_id,) = channel_of(buffer, start)
                    entry = decoding.get(channel_id, _UNSEEN)
                    if entry is _UNSEEN:
                        entry = decoding[channel_id] = _channel_decoding(file_path, channel_id, channels, schemas,
                                                                         wanted, factory, numpy_arrays)
                    if entry is None:
                        continue
                    starts = range(start, start + count * step, step)
                    run = _batch(buffer, entry, starts, size) if count >= MIN_GROUP and entry.decode_group else None
                    if run is None:
                        pending.extend((entry, at, size) for at in starts)
                        continue
                    if pending:
                        yield from _decoded(file_path, buffer, pending)
                        pending = []
                    yield from run
                    continue
                if pending:
                    yield from _decoded(file_path, buffer, pending)
                    pending = []
                if opcode == _OP_SCHEMA:
                    schema = _parse(opcode, buffer[start:start + size])
                    schemas[schema.id] = schema
                elif opcode == _OP_CHANNEL:
                    channel = _parse(opcode, buffer[start:start + size])
                    channels[channel.id] = channel
                    decoding.pop(channel.id, None)
            if pending:
                yield from _decoded(file_path, buffer, pending)


class _Channel(NamedTuple):
    """How a wanted channel's messages are decoded: one at a time, and (numpy path) a group
    of one size at once (None: never), handed out as ``wrap`` says."""

    topic: str
    type_name: str
    decode: Any
    decode_group: Any
    wrap: Wrap | None = None


#: Fewer messages of one channel and size in a chunk than this are decoded one by one.
MIN_GROUP = 4
_U16 = struct.Struct("<H")
# A message record's log and publish time (u64 each, the last 16 bytes of _MESSAGE_HEAD), from
# the start of its data: what a batch reads for each RecordedMessage.
_TIMES_LEAD = ((-16, np.dtype("<u8")), (-8, np.dtype("<u8")))


def _batch(buffer: memoryview, entry: _Channel, starts: Iterable[int], size: int) -> list[RecordedMessage] | None:
    """The messages of one channel whose records (of ``size`` bytes) start at ``starts`` in
    ``buffer``, decoded at once (:mod:`bogie_recording.cdr_batch`, which makes the
    RecordedMessage tuples too, the times read from the records' heads), or None when they
    do not share one layout."""
    head = _MESSAGE_HEAD.size
    if isinstance(starts, range):
        payloads = range(starts.start + head, starts.stop + head, starts.step)
    else:
        payloads = [at + head for at in starts]
    return entry.decode_group(buffer, payloads, size - head, entry.wrap)


def _decoded(file_path: str, buffer: memoryview, pending: list) -> Iterator[RecordedMessage]:
    """The messages of ``pending`` (``(channel, start, size)`` of message records of one
    buffer), in their order: a channel's messages of one size at once where :func:`_batch`
    can (several of them, topics interleaved in a chunk), the others one by one."""
    groups: dict[tuple, list[int]] = {}
    for index, (entry, start, size) in enumerate(pending):
        if entry.decode_group is not None:
            groups.setdefault((entry, size), []).append(index)
    decoded: list = [None] * len(pending)
    for (entry, size), members in groups.items():
        if len(members) >= MIN_GROUP:
            for index, recorded in zip(members, _batch(buffer, entry, [pending[i][1] for i in members], size) or ()):
                decoded[index] = recorded
    head = _MESSAGE_HEAD.size
    for (entry, start, size), recorded in zip(pending, decoded):
        if recorded is None:
            sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(buffer, start)[1:]
            try:
                message = entry.decode(buffer[start + head:start + size])
            except (CdrError, struct.error, ValueError, TypeError) as exc:
                raise RecordingError(f"{file_path}: {entry.topic}: message {sequence} does not decode: "
                                     f"{exc}") from None
            recorded = RecordedMessage(entry.topic, log_time, publish_time, message, entry.type_name)
        yield recorded


def _channel_decoding(file_path: str, channel_id: int, channels: dict, schemas: dict, wanted, factory,
                      numpy_arrays: bool) -> _Channel | None:
    """How a channel's messages are decoded, or None when its topic is not wanted."""
    channel = channels.get(channel_id)
    if channel is None:
        raise RecordingError(f"{file_path}: message on channel {channel_id} before its channel record")
    if wanted is not None and channel.topic not in wanted:
        return None
    schema = schemas.get(channel.schema_id)
    if channel.message_encoding != "cdr" or schema is None or schema.encoding != "ros2msg":
        raise RecordingError(f"{file_path}: topic {channel.topic} is not CDR with a ros2msg schema")
    if numpy_arrays:
        try:
            definition = schema.data.decode("utf-8")
            decoder = decoder_for(definition, schema.name)
            group = batch_decoder_for(definition, schema.name)
        except (CdrError, UnicodeDecodeError) as exc:
            raise RecordingError(f"{file_path}: topic {channel.topic}: schema {schema.name}: {exc}") from None
        return _Channel(channel.topic, schema.name, decoder, group if group.batchable else None,
                        Wrap(RecordedMessage, (channel.topic,), _TIMES_LEAD, (schema.name,)))
    decode_bytes = factory.decoder_for(channel.message_encoding, schema)

    def decoder(data: memoryview):
        return decode_bytes(bytes(data))
    return _Channel(channel.topic, schema.name, decoder, None)
