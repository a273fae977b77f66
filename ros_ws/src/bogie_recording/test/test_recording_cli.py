"""``bogie bag info`` / ``bogie bag recover`` on a recording cut short (library, no rclpy).

The cut file is made as a SIGKILL leaves it (writer never closed); the expected counts
come from the mcap library's chunk index of the complete file, and the recovered file is
read by rosbags.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

import pytest
from rosbags.highlevel import AnyReader

from bogie_recording import RecordingError, RecordingSettings
from bogie_recording.bag_cli import register

sys.path.insert(0, os.path.dirname(__file__))
import test_recording_writer as recording  # noqa: E402


def bogie(*argv):
    parser = argparse.ArgumentParser(prog="bogie")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_info_and_recover_of_a_killed_recording(tmp_path, capsys):
    bag = tmp_path / "b"
    writer, written = recording.record(bag, 8, RecordingSettings(chunk_size_bytes=9000),
                                       close=False)
    capsys.readouterr()
    assert bogie("bag", "info", str(bag), "--json") == 0
    info = json.loads(capsys.readouterr().out)
    (f,) = info["files"]
    assert not f["complete"] and 0 < f["messages"] < len(written)
    assert sum(t["messages"] for t in info["topics"].values()) == f["messages"]
    with pytest.warns(RuntimeWarning):
        assert bogie("bag", "recover", str(bag)) == 0
    assert "recovered 1 file(s)" in capsys.readouterr().out
    assert bogie("bag", "info", str(bag), "--json") == 0
    after = json.loads(capsys.readouterr().out)
    assert after["files"][0]["complete"] and after["files"][0]["messages"] == f["messages"]
    with AnyReader([bag]) as reader:
        assert reader.message_count == f["messages"]
    assert bogie("bag", "info", str(bag)) == 0
    assert "/bogie/stress" in capsys.readouterr().out
    with pytest.raises(RecordingError, match="--out"):
        bogie("bag", "recover", str(bag / "b_0.mcap"))
