"""The method presets (issue 12): ``--method thesis`` lays the thesis's method over a configuration
for ``bogie life`` (and, through the same overrides, ``bogie run`` and ``bogie demo``).

Checked on the recorded 50 km/h indentation pass of bags/samples against the library applied
directly to the bag's forces: the thesis preset's stress is the von Mises sum of the unit cases,
the tensor preset's the signed von Mises of the summed tensors; the preset's values win over the
configuration's.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy", reason="ROS 2 (rclpy) is not on the path: source env.sh")

from bogie_bringup.cli import main as bogie  # noqa: E402
from bogie_bringup.methods import method_overrides, with_method  # noqa: E402
from bogie_recording.bag_reader import block_array, read_messages  # noqa: E402

SAMPLE = Path(__file__).resolve().parents[4] / "bags" / "samples" / "indentation_50kmh"


def _forces(channels):
    blocks, names = [], None
    for record in read_messages(str(SAMPLE), ["/bogie/forces"]):
        blocks.append(block_array(record.message))
        names = list(record.message.channel_names)
    return np.vstack(blocks)[:, [names.index(c) for c in channels]]


def test_presets_differ_in_the_measure_only_and_explicit_overrides_win():
    thesis, tensor = method_overrides("thesis"), method_overrides("tensor")
    assert thesis["stress_node"] == {"measure": "thesis_von_mises_sum"}
    assert tensor["stress_node"] == {"measure": "signed_von_mises"}
    assert thesis["fatigue_node"] == tensor["fatigue_node"]
    assert thesis["fatigue_node"]["sn.reliability"] == 0.99 and thesis["fatigue_node"]["material.sut_pa"] == 490e6
    merged = with_method("thesis", {"stress_node": {"table_path": "x.npz"}, "fatigue_node": {"sn.curve": "basquin"}})
    assert merged["stress_node"] == {"measure": "thesis_von_mises_sum", "table_path": "x.npz"}
    assert merged["fatigue_node"]["sn.curve"] == "basquin"
    with pytest.raises(ValueError, match="method"):
        method_overrides("thesys")


def test_life_with_the_thesis_method_counts_the_von_mises_sum(small_table, tmp_path, damaging_sn, capsys):
    from bogie_stress import UnitStressTable

    config = tmp_path / "life.yaml"  # a configuration of another measure and S-N curve: the preset wins
    config.write_text(yaml.safe_dump({"stress_node": {"ros__parameters": {"measure": "max_principal"}},
                                      "fatigue_node": {"ros__parameters": {"sn": dict(damaging_sn)}}}))
    table = UnitStressTable.load(small_table)
    forces = _forces(table.channels)
    ranges = {}
    for method, measure in (("thesis", "thesis_von_mises_sum"), ("tensor", "signed_von_mises")):
        assert bogie(["life", "--bag", str(SAMPLE), "--config", str(config), "--table", str(small_table),
                      "--method", method, "--json"]) == 0
        printed = json.loads(capsys.readouterr().out)
        assert printed["method"] == method and printed["sn_curve"].lower().startswith("shigley")
        stress = table.superpose(forces, measure)
        ranges[method] = np.array([h["max_range_pa"] for h in printed["hotspots"]])
        np.testing.assert_allclose(ranges[method], stress.max(axis=0) - stress.min(axis=0), rtol=1e-9)
    assert not np.allclose(ranges["thesis"], ranges["tensor"])
