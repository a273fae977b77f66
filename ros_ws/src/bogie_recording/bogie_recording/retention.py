"""Retention: keep the recordings of one output folder under a size and an age limit (no rclpy).

A train computer records for months into one ``output_dir``; every start of the graph
makes a new bag folder there. :func:`enforce` deletes the oldest *closed* MCAP files of
the bag folders in ``output_dir`` (by modification time, oldest first): every file last
written more than ``max_age_s`` ago, then more until all of them together take at most
``max_total_bytes``. A file's modification time is the time of its last message, so a
file goes only once all it holds is older than the age limit. It never deletes a file it is told to protect
(the recorder's open file) and never anything but ``.mcap`` files listed in a bag
folder (a folder with a ``metadata.yaml``): a checkpoint or any other file in
``output_dir`` is never touched. The ``metadata.yaml`` of a bag that lost files is
rewritten without them, and a bag folder left without files is removed.
"""
from __future__ import annotations

import math
import os
import time

import yaml

from .bag_metadata import METADATA_FILE


def recorded_files(output_dir: str) -> list[tuple[float, int, str]]:
    """(mtime, size, path) of every MCAP file of the bag folders directly in ``output_dir``."""
    found = []
    try:
        entries = list(os.scandir(output_dir))
    except OSError:
        return found
    for entry in entries:
        if not entry.is_dir(follow_symlinks=False) or not os.path.isfile(
                os.path.join(entry.path, METADATA_FILE)):
            continue
        for name in os.listdir(entry.path):
            path = os.path.join(entry.path, name)
            if name.endswith(".mcap") and os.path.isfile(path):
                stat = os.stat(path)
                found.append((stat.st_mtime, stat.st_size, path))
    return sorted(found)


def enforce(output_dir: str, max_total_bytes: int, protect: frozenset = frozenset(),
            max_age_s: float = 0.0, now_s: float | None = None) -> list[str]:
    """Delete the oldest unprotected recorded files: those last written more than
    ``max_age_s`` before ``now_s`` (default: now, wall clock), then more until the total is
    <= max_total_bytes.

    Returns the paths deleted. ``max_total_bytes`` or ``max_age_s`` 0 means no such limit.
    Protected files (the open one) count towards the total but are never deleted.
    """
    if not max_total_bytes and not max_age_s:
        return []
    files = recorded_files(output_dir)
    total = sum(size for _, size, _ in files)
    protected = {os.path.abspath(p) for p in protect}
    oldest_kept = (time.time() if now_s is None else now_s) - max_age_s if max_age_s else -math.inf
    deleted = []
    for mtime, size, path in files:
        if mtime >= oldest_kept and (not max_total_bytes or total <= max_total_bytes):
            break
        if os.path.abspath(path) in protected:
            continue
        os.remove(path)
        total -= size
        deleted.append(path)
    for bag_dir in sorted({os.path.dirname(p) for p in deleted}):
        _forget(bag_dir, {os.path.basename(p) for p in deleted if os.path.dirname(p) == bag_dir})
    return deleted


def _forget(bag_dir: str, names: set[str]) -> None:
    """Drop deleted files from a bag's metadata.yaml; remove a bag folder left empty."""
    metadata_path = os.path.join(bag_dir, METADATA_FILE)
    if not any(n.endswith(".mcap") for n in os.listdir(bag_dir)):
        os.remove(metadata_path)
        if not os.listdir(bag_dir):
            os.rmdir(bag_dir)
        return
    try:
        with open(metadata_path, encoding="utf-8") as stream:
            document = yaml.safe_load(stream)
        info = document["rosbag2_bagfile_information"]
        info["relative_file_paths"] = [p for p in info["relative_file_paths"] if p not in names]
        info["files"] = [f for f in info.get("files", []) if f.get("path") not in names]
        info["message_count"] = sum(int(f.get("message_count", 0)) for f in info["files"])
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return  # not ours to repair; the reader falls back to the file names
    tmp = metadata_path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as stream:
        yaml.safe_dump(document, stream, sort_keys=False, default_flow_style=False)
    os.replace(tmp, metadata_path)
