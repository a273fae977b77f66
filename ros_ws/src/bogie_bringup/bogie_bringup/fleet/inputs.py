"""Which bags a fleet run counts, and whose they are (vehicle, bogie, start time, digest).

Input: bag folders, ``.mcap`` files, glob patterns, folders holding bag folders, or a
manifest CSV with the columns ``bag,vehicle,bogie,start_time`` (start time ISO 8601 or
ns since the epoch; a relative bag path is taken from the manifest's folder).  Without
a manifest the identity comes from the bag itself: the recorder writes ``vehicle``,
``bogie`` and ``table_digest`` into ``metadata.yaml``'s ``custom_data`` and into an MCAP
metadata record named ``bogie_fleet`` (:data:`IDENTITY_RECORD`); a bag without them is
vehicle ``unknown``, bogie = the force blocks' ``header.frame_id``.  The start time is
then the first force block's stamp.  The digest (:func:`bag_digest`) is a SHA-256 of the
bag's files in order, each chunk's compressed records standing in by the CRC-32 of their
uncompressed bytes that the chunk carries: a bag copied or renamed is still the same bag,
one with other content is not.
"""
from __future__ import annotations

import csv
import glob
import hashlib
import os
import struct
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from bogie_recording.bag_reader import (IDENTITY_RECORD, METADATA_FILE, RecordingError, bag_files, bag_information,
                                       read_messages, read_metadata)

IDENTITY_KEYS = ("vehicle", "bogie", "table_digest")
#: What :func:`bag_digest` computes (the ledger keeps it: digests of another kind force a recount).
DIGEST_KIND = "sha256 of the mcap files, chunk records by their crc-32, v1"
MCAP_MAGIC = b"\x89MCAP0\r\n"
_RECORD_HEAD = struct.Struct("<BQ")           # opcode, content length
_CHUNK_HEAD = struct.Struct("<QQQII")         # start and end time, uncompressed size and CRC-32, compression's length
_CHUNK_OPCODE = 0x06
_READ = 1 << 22
FORCE_TOPIC = "/bogie/forces"
UNKNOWN = "unknown"


class FleetInputError(ValueError):
    """An input the fleet run cannot use at all (names it); a bad bag is an error row instead."""


@dataclass(frozen=True)
class BagIdentity:
    """A bag of the fleet: where it is, whose it is, when it starts, what it holds."""

    bag: str
    vehicle: str
    bogie: str
    start_ns: int
    digest: str
    table_digest: str = ""

    @property
    def unit(self) -> str:
        """The bogie's name in the ledger: ``vehicle/bogie``."""
        return f"{self.vehicle}/{self.bogie}"


@dataclass(frozen=True)
class Listed:
    """A bag named by the input, with what a manifest says of it (None: ask the bag)."""

    bag: str
    vehicle: str | None = None
    bogie: str | None = None
    start_ns: int | None = None


def expand(inputs: list[str]) -> list[Listed]:
    """The bags named by ``inputs`` (see the module docstring), each once, in input order."""
    listed: list[Listed] = []
    for item in inputs:
        if item.lower().endswith(".csv") and os.path.isfile(item):
            listed.extend(read_manifest(item))
            continue
        matches = sorted(glob.glob(item)) if glob.has_magic(item) else [item]
        if not matches:
            raise FleetInputError(f"{item}: matches no bag")
        for path in matches:
            listed.extend(Listed(bag) for bag in _bags_under(path))
    seen, unique = set(), []
    for entry in listed:
        key = os.path.realpath(entry.bag)
        if key not in seen:
            seen.add(key)
            unique.append(entry)
    return unique


def _bags_under(path: str) -> list[str]:
    """``path`` if it is a bag (an .mcap file, or a folder with .mcap files or a metadata.yaml),
    else the bags in its sub-folders."""
    if not os.path.exists(path):
        raise FleetInputError(f"{path}: no such bag, folder or manifest")
    if os.path.isfile(path) or os.path.isfile(os.path.join(path, METADATA_FILE)) or \
            glob.glob(os.path.join(glob.escape(path), "*.mcap")):
        return [path]
    found = sorted(str(p) for p in Path(path).iterdir() if p.is_dir() and _bags_under_quiet(str(p)))
    if not found:
        raise FleetInputError(f"{path}: holds no bag")
    return found


def _bags_under_quiet(path: str) -> bool:
    return os.path.isfile(os.path.join(path, METADATA_FILE)) or bool(glob.glob(os.path.join(glob.escape(path),
                                                                                             "*.mcap")))


def read_manifest(path: str) -> list[Listed]:
    """Rows ``bag,vehicle,bogie,start_time`` of a manifest CSV (FleetInputError names the line)."""
    base = os.path.dirname(os.path.abspath(path))
    try:
        with open(path, newline="", encoding="utf-8") as stream:
            rows = list(csv.DictReader(stream))
    except OSError as exc:
        raise FleetInputError(f"{path}: cannot read the manifest: {exc.strerror}") from None
    out = []
    for line, row in enumerate(rows, start=2):
        if not row.get("bag"):
            raise FleetInputError(f"{path}:{line}: expected the columns bag,vehicle,bogie,start_time")
        bag = row["bag"] if os.path.isabs(row["bag"]) else os.path.join(base, row["bag"])
        start = (row.get("start_time") or "").strip()
        try:
            start_ns = parse_time_ns(start) if start else None
        except ValueError as exc:
            raise FleetInputError(f"{path}:{line}: start_time {start!r}: {exc}") from None
        out.append(Listed(bag, (row.get("vehicle") or "").strip() or None, (row.get("bogie") or "").strip() or None,
                          start_ns))
    return out


def parse_time_ns(text: str) -> int:
    """ns since the epoch from an integer or an ISO 8601 time (UTC when no zone is given)."""
    if text.lstrip("-").isdigit():
        return int(text)
    moment = datetime.fromisoformat(text)
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=timezone.utc)
    return int(round(moment.timestamp() * 1e9))


def bag_digest(bag: str) -> str:
    """The bag's identity: SHA-256 of :data:`DIGEST_KIND`, then per MCAP file (in order) its
    size and its bytes, less the compressed records of each chunk that carries the CRC-32 of
    its uncompressed records (that CRC, in the chunk's header, is hashed in their place).

    What a fleet run needs of it: equal bytes give equal digests (a bag copied, renamed,
    given twice, is counted once), and two recordings do not share one: every other byte
    is hashed (headers, schemas, channels, message indexes, the summary with each chunk's
    time range, offsets and sizes, metadata, attachments), and chunks of equal place, size
    and time range would have to carry equal CRC-32s of different records. A chunk's
    records are most of a bag, and SHA-256 (~280 MB/s here) cost 40 % of counting the
    demo's 10 kHz bag; the chunk headers are read, the records skipped. Records damaged
    after the CRC was written do not change the digest: the count task's CRC check refuses
    them (a bag error), so a damaged copy of a counted bag is skipped, not counted twice.
    A chunk without a CRC (0: its writer made none), a file that is not MCAP or is cut
    short within a record: those bytes are hashed as they are.
    """
    digest = hashlib.sha256(DIGEST_KIND.encode())
    for path in bag_files(bag):
        with open(path, "rb") as stream:
            size = os.fstat(stream.fileno()).st_size
            digest.update(size.to_bytes(8, "little"))
            _hash_mcap(stream, size, digest)
    return digest.hexdigest()


def _hash_mcap(stream, size: int, digest) -> None:
    """Hash ``stream``'s ``size`` bytes into ``digest`` as :func:`bag_digest` says. Every
    choice (skip a chunk's records or not) is made from bytes already hashed, so equal
    hashed streams mean files of the same layout with equal CRCs where records were skipped."""
    head = stream.read(len(MCAP_MAGIC))
    digest.update(head)
    at = len(head)
    if head == MCAP_MAGIC:
        while at + _RECORD_HEAD.size <= size:
            record = stream.read(_RECORD_HEAD.size)
            opcode, length = _RECORD_HEAD.unpack(record)
            digest.update(record)
            at += _RECORD_HEAD.size
            end = at + length
            if end > size:                  # cut short within this record: the rest as it is
                break
            if opcode == _CHUNK_OPCODE and length >= _CHUNK_HEAD.size:
                fixed = stream.read(_CHUNK_HEAD.size)
                *_, crc, name_length = _CHUNK_HEAD.unpack(fixed)
                digest.update(fixed)
                at += _CHUNK_HEAD.size
                if crc and at + name_length + 8 <= end:
                    named = stream.read(name_length + 8)      # compression, records' length
                    digest.update(named)
                    at = stream.seek(end)   # the records: their CRC is hashed
                    continue
            _hash_bytes(stream, end - at, digest)
            at = end
    _hash_bytes(stream, size - at, digest)


def _hash_bytes(stream, n: int, digest) -> None:
    """Hash the next ``n`` bytes of ``stream`` (or up to its end)."""
    while n > 0 and (data := stream.read(min(n, _READ))):
        digest.update(data)
        n -= len(data)


def recorded_identity(bag: str) -> dict:
    """``vehicle``, ``bogie``, ``table_digest`` as the recorder stored them ({} if not): from
    ``metadata.yaml``'s custom data, else from the first file's ``bogie_fleet`` record."""
    try:
        custom = (bag_information(bag) or {}).get("custom_data") if os.path.isdir(bag) else None
    except RecordingError:      # an unreadable metadata.yaml: the count task reports it
        custom = None
    if isinstance(custom, dict) and any(k in custom for k in IDENTITY_KEYS):
        return {k: str(custom[k]) for k in IDENTITY_KEYS if k in custom}
    return read_metadata(bag_files(bag)[0], IDENTITY_RECORD) or {}


def identify(listed: Listed) -> BagIdentity:
    """The identity of a listed bag (reads its metadata, first force block and bytes).

    Raises RecordingError (or ValueError) for a bag that cannot be read at all."""
    recorded = recorded_identity(listed.bag)
    start_ns, frame_id = listed.start_ns, ""
    if start_ns is None or not (listed.bogie or recorded.get("bogie")):
        first = next(iter(read_messages(listed.bag, topics=[FORCE_TOPIC], strict=True, numpy_arrays=True)), None)
        if first is None:
            raise RecordingError(f"{listed.bag}: no messages on {FORCE_TOPIC}")
        start_ns = first.publish_time_ns if start_ns is None else start_ns
        frame_id = getattr(getattr(first.message, "header", None), "frame_id", "")
    return BagIdentity(listed.bag, listed.vehicle or recorded.get("vehicle") or UNKNOWN,
                       listed.bogie or recorded.get("bogie") or frame_id or UNKNOWN, int(start_ns),
                       bag_digest(listed.bag), recorded.get("table_digest", ""))
