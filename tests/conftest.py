"""Fixtures of the system tests (tests/test_graph_*.py): short configs.

The configs are the package's default.yaml with the run made short (2 s of travel), the
small hotspot table and the damaging S-N curve of the bogie_stress pytest plugin.
"""
from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from bogie_bringup.params_file import read_sections

REPO = Path(__file__).resolve().parents[1]
CONFIG_DIR = REPO / "ros_ws/src/bogie_bringup/config"
def default_sections() -> dict:
    """{node name: ros__parameters} of the package's default.yaml."""
    return read_sections(CONFIG_DIR / "default.yaml")


def write_config(path: Path, table: Path, sn: dict, *, source: str = "dynamics_node",
                 source_params: dict | None = None, recorder: dict | None = None) -> Path:
    """A parameter file: the default scenario shortened, ``source`` with ``source_params``
    merged in, the small table, the damaging S-N curve and a recorder only if asked."""
    default = default_sections()
    doc = {}
    if source == "dynamics_node":
        dyn = copy.deepcopy(default["dynamics_node"])
        # wait_for_subscribers: start once the stress node and the runner's monitor are matched.
        dyn.update(duration_s=2.0, pacing="as_fast_as_possible", wait_for_subscribers=2)
        dyn.update(source_params or {})
        doc["dynamics_node"] = {"ros__parameters": dyn}
    else:
        doc[source] = {"ros__parameters": dict(source_params or {})}
    doc["stress_node"] = {"ros__parameters": {"table_path": str(table), "measure": "signed_von_mises"}}
    fatigue = copy.deepcopy(default["fatigue_node"])
    fatigue["sn"] = dict(sn)
    fatigue["publish_rate_hz"] = 5.0
    doc["fatigue_node"] = {"ros__parameters": fatigue}
    if recorder is not None:
        doc["recorder_node"] = {"ros__parameters": recorder}
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


@pytest.fixture
def make_config(small_table, damaging_sn):
    """``make_config(path, source=..., source_params=..., recorder=...)`` -> a parameter file (write_config)."""
    return lambda path, **kwargs: write_config(path, small_table, damaging_sn, **kwargs)


def same_damage(a, b, rtol: float = 1e-12) -> None:
    """Two FatigueState-like results agree: closed and residue damage to ``rtol``, cycles exactly."""
    import numpy as np

    for field in ("damage_closed", "damage_with_residue"):
        x, y = np.asarray(getattr(a, field)), np.asarray(getattr(b, field))
        np.testing.assert_allclose(x, y, rtol=rtol, atol=0, err_msg=field)
    np.testing.assert_array_equal(np.asarray(a.cycles_counted), np.asarray(b.cycles_counted))
    from bogie_common.hotspot_names import hotspot_names

    assert list(a.element_ids) == list(b.element_ids) and hotspot_names(a)[0] == hotspot_names(b)[0]


@pytest.fixture
def assert_same_damage():
    return same_damage
