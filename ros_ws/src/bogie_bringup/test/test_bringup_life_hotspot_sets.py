"""``bogie life --stress`` on a recording whose hotspot set changes part-way (a stress node
restarted with another table; issue 13): the blocks of the second set are rejected, as the
live fatigue node rejects them, counted, and the reason is printed; the damage is that of the
first set's blocks alone (the library on the same samples in one piece).
"""
from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy", reason="ROS 2 (rclpy) is not on the path: source env.sh")

from bogie_msgs.msg import StressBlock  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402

from bogie_bringup.cli import main as bogie  # noqa: E402
from bogie_bringup.life_cli import fatigue_monitor  # noqa: E402
from bogie_recording import (BagWriter, TopicInfo, full_message_definition,  # noqa: E402
                                     starts_with_header, type_description_hash)

N_HOT, N_SAMPLES, DT = 3, 200, 1e-3
TYPE = "bogie_msgs/msg/StressBlock"


def _stress(block: int) -> np.ndarray:
    t = (block * N_SAMPLES + np.arange(N_SAMPLES))[:, None] * DT
    return 50e6 + 40e6 * np.sin(2 * np.pi * 7 * t + np.arange(N_HOT)) + 10e6 * np.sin(2 * np.pi * 31 * t)


def _message(sequence: int, first_id: int, data: np.ndarray) -> StressBlock:
    msg = StressBlock()
    msg.run_id, msg.sequence = "stress-run", sequence
    msg.source_name, msg.source_run_id, msg.source_sequence = "/dynamics_node", "force-run", sequence
    msg.header.stamp.sec = sequence
    msg.sample_period_s = DT
    msg.n_samples = N_SAMPLES
    msg.element_ids = list(range(first_id, first_id + N_HOT))
    msg.points_joined = "\n".join(["centroid"] * N_HOT)
    msg.labels_joined = "\n".join([""] * N_HOT)
    msg.measure = "signed_von_mises"
    msg.data_pa = data.ravel().tolist()
    msg.speed_m_s = 20.0
    msg.distance_m = 20.0 * sequence * N_SAMPLES * DT
    return msg


def test_blocks_of_another_hotspot_set_are_rejected_counted_and_explained(tmp_path, damaging_sn, capsys):
    config = tmp_path / "life.yaml"
    config.write_text(yaml.safe_dump({"fatigue_node": {"ros__parameters": {"sn": dict(damaging_sn)}}}))
    bag = tmp_path / "two_sets"
    writer = BagWriter(str(bag))
    definition = full_message_definition(TYPE)
    qos = ({"history": "keep_last", "depth": 100, "reliability": "reliable", "durability": "volatile"},)
    writer.add_topic(TopicInfo("/bogie/stress", TYPE, definition, starts_with_header(definition), qos,
                               type_description_hash(TYPE)))
    blocks = [_stress(k) for k in range(5)]
    for k, data in enumerate(blocks):  # blocks 3 and 4: other hotspots, the sequence goes on
        writer.write("/bogie/stress", serialize_message(_message(k, 10 if k < 3 else 20, data)), 10 ** 9 * (k + 1))
    writer.close()

    assert bogie(["life", "--bag", str(bag), "--stress", "--config", str(config)]) == 0
    out = capsys.readouterr().out
    assert "5 blocks read, 3 accepted (2 rejected, 0 sequence gaps" in out
    assert "last rejected block /dynamics_node/force-ru#4: hotspot set changed" in out

    assert bogie(["life", "--bag", str(bag), "--stress", "--config", str(config), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert (printed["blocks_accepted"], printed["blocks_rejected"]) == (3, 2)
    assert printed["last_rejection"].startswith("block /dynamics_node/force-ru#4: hotspot set changed")
    assert [h["element_id"] for h in printed["hotspots"]] == [10, 11, 12]
    from bogie_fatigue.damage import damage_table

    expected = damage_table(np.vstack(blocks[:3]), fatigue_monitor(config).model)
    assert np.all(expected.damage_with_residue > 0)
    np.testing.assert_allclose([h["damage_with_residue"] for h in printed["hotspots"]],
                               expected.damage_with_residue, rtol=1e-12, atol=0)
