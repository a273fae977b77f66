"""Fail at start, not mid-run, and say so in one line (issue 16): parameter files, unwritable
paths, foreign and truncated recordings.

Each bad input is made here; each must give exit status 2 (1 for a timeout) and exactly one
line on stderr that names the file, the node and the parameter (or the bag and the topic).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
import yaml

from bogie_bringup.cli import main as bogie


def one_error_line(capsys, argv, status=2) -> str:
    capsys.readouterr()
    assert bogie(argv) == status
    err = capsys.readouterr().err
    assert err.startswith("bogie: error: ") and err.count("\n") == 1, err
    return err


def edited(make_config, path, node, **values):
    """A short graph configuration with ``values`` set in ``node``'s section (None: removed)."""
    config = make_config(path)
    doc = yaml.safe_load(config.read_text())
    section = doc[node]["ros__parameters"]
    for key, value in values.items():
        if value is None:
            section.pop(key, None)
        else:
            section[key] = value
    config.write_text(yaml.safe_dump(doc, sort_keys=False))
    return config


@pytest.mark.parametrize("node, values, fragments", [
    ("dynamics_node", {"sped_m_s": 3.0}, ["dynamics_node: sped_m_s: unknown parameter of dynamics_node; did you "
                                          "mean speed_m_s?"]),
    ("dynamics_node", {"duration_sec": 3.0}, ["duration_sec: unknown parameter", "did you mean duration_s?"]),
    ("dynamics_node", {"duration_s": "long"}, ["dynamics_node: duration_s: expected a double, got str 'long'"]),
    ("dynamics_node", {"block_size": 0}, ["dynamics_node: block_size: 0 is out of range [1, 1e+07]"]),
    ("stress_node", {"measure": "tresca"}, ["stress_node: measure: 'tresca' is not one of"]),
    ("fatigue_node", {"publish_rate_hz": True}, ["fatigue_node: publish_rate_hz: expected a double, got bool"]),
])
def test_parameter_file_errors_are_one_line_for_run_and_life(tmp_path, make_config, capsys, node, values, fragments):
    config = edited(make_config, tmp_path / "bad.yaml", node, **values)
    for argv in (["run", "--config", str(config)], ["life", "--bag", str(tmp_path), "--config", str(config)]):
        err = one_error_line(capsys, argv)
        assert str(config) in err and all(f in err for f in fragments), err


def test_unreadable_and_malformed_files_are_one_line(tmp_path, capsys):
    broken = tmp_path / "broken.yaml"
    broken.write_text("/**/dynamics_node:\n  ros__parameters:\n    speed_m_s: [1.0\n")
    for path, fragment in ((broken, "invalid YAML (line 4"), (tmp_path / "absent.yaml", "No such file"),
                           (tmp_path, "Is a directory")):
        err = one_error_line(capsys, ["run", "--config", str(path)])
        assert str(path) in err and fragment in err, err


def test_an_int_for_a_double_is_taken(tmp_path, make_config):
    from bogie_bringup.graph import check_config

    config = edited(make_config, tmp_path / "int.yaml", "dynamics_node", duration_s=2, speed_m_s=20)
    values = check_config(config)["dynamics_node"]
    assert values["duration_s"] == 2.0 and isinstance(values["duration_s"], float)


def test_a_node_alone_refuses_a_bad_file_in_one_line(tmp_path, make_config, ros_domain_id):
    config = edited(make_config, tmp_path / "alone.yaml", "dynamics_node", sped_m_s=3.0)
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain_id))
    done = subprocess.run([sys.executable, "-m", "bogie_dynamics.dynamics_node", "--ros-args", "--params-file",
                           str(config)], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 2
    assert done.stderr == (f"dynamics_node: error: {config}: dynamics_node: sped_m_s: unknown parameter of "
                           "dynamics_node; did you mean speed_m_s?\n")


@pytest.mark.parametrize("node, values, fragment", [
    ("fatigue_node", {"checkpoint": {"path": "/proc/bogie/fatigue.ckpt"}},
     "checkpoint.path /proc/bogie/fatigue.ckpt: cannot write the checkpoint"),
])
def test_an_unwritable_checkpoint_stops_the_run_at_start(tmp_path, make_config, capsys, node, values, fragment):
    config = edited(make_config, tmp_path / "ckpt.yaml", node, **values)
    assert fragment in one_error_line(capsys, ["run", "--config", str(config)])


def test_recorder_paths_are_checked_at_start(tmp_path, make_config, capsys):
    for recorder, fragment in (({"output_dir": "/proc/bogie"}, "bag folder /proc/bogie/x: cannot create it"),
                               ({"output_dir": str(tmp_path), "bag_name": "../../x"},
                                "bag_name: '../../x' must be a plain folder name inside output_dir")):
        config = make_config(tmp_path / "rec.yaml", recorder=dict({"bag_name": "x"}, **recorder))
        assert fragment in one_error_line(capsys, ["run", "--config", str(config)])
    assert not (tmp_path.parent.parent / "x").exists()


def test_a_config_without_fatigue_node_is_one_line(tmp_path, make_config, capsys):
    config = make_config(tmp_path / "nofatigue.yaml")
    doc = yaml.safe_load(config.read_text())
    del doc["fatigue_node"]
    config.write_text(yaml.safe_dump(doc, sort_keys=False))
    assert "no fatigue_node section" in one_error_line(capsys, ["run", "--config", str(config)])


def _force_bag(folder, blocks: int, type_name="bogie_msgs/msg/ForceBlock"):
    """A bag of ``blocks`` force blocks (or, with another ``type_name``, messages of that type on
    /bogie/forces), written by the project's writer and closed."""
    import numpy as np
    from bogie_msgs.msg import ForceBlock
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import serialize_message

    from bogie_recording import BagWriter, RecordingSettings, TopicInfo, full_message_definition

    writer = BagWriter(str(folder), RecordingSettings(chunk_size_bytes=4096))  # a chunk per block
    writer.add_topic(TopicInfo("/bogie/forces", type_name, full_message_definition(type_name), True))
    rng = np.random.default_rng(3)
    for k in range(blocks):
        if type_name.endswith("ForceBlock"):
            msg = ForceBlock(source_name="/dyn", run_id="r", sequence=k, sample_period_s=1e-3, n_samples=100,
                             channel_names=["primary_front_left", "primary_rear_left", "secondary_left",
                                            "primary_front_right", "primary_rear_right", "secondary_right"],
                             speed_m_s=20.0, distance_m=2.0 * k)
            msg.data_n = (60e3 + 5e3 * rng.standard_normal(600)).tolist()
        else:
            msg = DiagnosticArray()
        msg.header.stamp.sec = 100 + k
        writer.write("/bogie/forces", serialize_message(msg), 10 ** 18 + k * 10 ** 8)
    writer.close()
    return folder


def test_foreign_and_cut_recordings_are_said_so(tmp_path, make_config, capsys):
    config = make_config(tmp_path / "life.yaml")
    wrong = _force_bag(tmp_path / "wrong", 2, "diagnostic_msgs/msg/DiagnosticArray")
    err = one_error_line(capsys, ["life", "--bag", str(wrong), "--config", str(config)])
    assert "/bogie/forces holds diagnostic_msgs/msg/DiagnosticArray messages, not bogie_msgs/msg/ForceBlock" in err
    # A bag whose recorder was killed: its file cut in the middle of the last chunks.
    bag = _force_bag(tmp_path / "cut", 8)
    (mcap,) = bag.glob("*.mcap")
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) * 2 // 3])
    capsys.readouterr()
    assert bogie(["life", "--bag", str(bag), "--config", str(config), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["truncated"] is True and 0 < printed["blocks_read"] < 8
    assert printed["blocks_accepted"] == printed["blocks_read"]
    assert bogie(["life", "--bag", str(bag), "--config", str(config)]) == 0
    out = capsys.readouterr().out
    assert f"{printed['blocks_read']} blocks read" in out and "TRUNCATED" in out
    # recover on something that is not MCAP at all: refused, status 2.
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(os.urandom(4096))
    err = one_error_line(capsys, ["bag", "recover", str(junk), "--out", str(tmp_path / "fixed.mcap")])
    assert "not an MCAP file" in err and not (tmp_path / "fixed.mcap").exists()
