"""``bogie bag info`` and ``bogie bag recover`` (registered by the bogie CLI).

``info`` lists a bag's files (complete or cut short), topics, types, message counts and
time range, reading files front to back (so it works on a killed recording too).
``recover`` makes a killed recording whole: a bag folder in place (:func:`recover_bag`,
damaged originals kept as ``*.truncated``), or one ``.mcap`` file into ``--out``.
"""
from __future__ import annotations

import json
import os
import warnings

from mcap.records import Channel, Message, Schema

from .bag_reader import bag_files, is_complete, iter_records
from .recover import recover, recover_bag
from .errors import RecordingError


def register(subparsers) -> None:
    """Add the ``bag`` command group (``info``, ``recover``) to the bogie CLI."""
    bag = subparsers.add_parser("bag", help="inspect and recover MCAP recordings")
    commands = bag.add_subparsers(dest="bag_command", required=True)
    info = commands.add_parser("info", help="files, topics, counts and times of a bag")
    info.add_argument("path", help="bag folder or .mcap file")
    info.add_argument("--json", action="store_true", help="print JSON on stdout")
    info.set_defaults(func=run_info)
    fix = commands.add_parser("recover", help="make a killed recording readable by every tool")
    fix.add_argument("path", help="bag folder (fixed in place) or .mcap file")
    fix.add_argument("--out", help="for a .mcap file: the recovered file to write")
    fix.set_defaults(func=run_recover)


def bag_info(path: str) -> dict:
    """What :func:`run_info` prints, as a dict (times in ns since the epoch)."""
    files, topics = [], {}
    for file_path in bag_files(path):
        schemas, channels, count = {}, {}, 0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # reported as "complete"
            for record in iter_records(file_path):
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = record.topic
                    topics.setdefault(record.topic, {
                        "type": schemas.get(record.schema_id, ""), "messages": 0,
                        "first_ns": None, "last_ns": None})
                elif isinstance(record, Message):
                    entry = topics[channels[record.channel_id]]
                    entry["messages"] += 1
                    entry["first_ns"] = min(record.log_time, entry["first_ns"] or record.log_time)
                    entry["last_ns"] = max(record.log_time, entry["last_ns"] or 0)
                    count += 1
        files.append({"path": file_path, "bytes": os.path.getsize(file_path),
                      "complete": is_complete(file_path), "messages": count})
    return {"files": files, "topics": topics}


def run_info(args) -> int:
    info = bag_info(args.path)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    for f in info["files"]:
        state = "complete" if f["complete"] else "CUT SHORT (run: bogie bag recover)"
        print(f"{f['path']}  {f['bytes']} bytes  {f['messages']} messages  {state}")
    for topic, t in sorted(info["topics"].items()):
        span = ((t["last_ns"] - t["first_ns"]) / 1e9) if t["messages"] else 0.0
        print(f"  {topic:32s} {t['type']:40s} {t['messages']:8d} msgs  {span:9.3f} s")
    return 0


def run_recover(args) -> int:
    if os.path.isdir(args.path):
        if args.out:
            raise RecordingError("--out: only for a single .mcap file; a folder is fixed in place")
        fixed = recover_bag(args.path)
        print(f"recovered {len(fixed)} file(s): {' '.join(fixed) or '(none was cut short)'}")
        return 0
    if not args.out:
        raise RecordingError(f"{args.path}: give --out FILE for the recovered copy")
    summary = recover(args.path, args.out)
    print(f"{args.out}: {summary.message_count} messages recovered")
    return 0
