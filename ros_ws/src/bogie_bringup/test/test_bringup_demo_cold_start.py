"""Issue 13: the demo's report after a run whose source starts late, as on a cold first
``make demo`` (numba compiling the kernels, nothing cached): the fatigue node's timers run for
a second before the first stress block. The state it used to publish then (no hotspots) was
recorded, and the report's damage-over-distance plot indexed it (IndexError). One indentation
pass of the demo through the live graph and the demo's own report code, on the small table.
"""
from __future__ import annotations

import time

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy", reason="ROS 2 (rclpy) is not on the path: source env.sh")

from bogie_bringup import demo  # noqa: E402
from bogie_bringup.params_file import node_parameters  # noqa: E402
from bogie_recording.bag_reader import read_messages  # noqa: E402

LATE_S = 1.5  # the fatigue node publishes at 4 Hz and keeps alive every 1 s


@pytest.fixture
def late_source(monkeypatch):
    """The dynamics node publishes nothing during its first LATE_S seconds (timers still run)."""
    from bogie_dynamics.dynamics_node import DynamicsNode

    original = DynamicsNode._tick

    def tick(self):
        started = self.__dict__.setdefault("_test_started", time.monotonic())
        if time.monotonic() - started >= LATE_S:
            original(self)

    monkeypatch.setattr(DynamicsNode, "_tick", tick)


@pytest.mark.slow
def test_report_of_a_pass_whose_source_starts_late(late_source, small_table, tmp_path, ros_domain_id,
                                                    monkeypatch):
    from bogie_stress import UnitStressTable

    monkeypatch.setenv("ROS_DOMAIN_ID", str(ros_domain_id))  # the demo runs on the default domain
    config = demo._package_config("demo.yaml")
    values = demo._fatigue_values(config)
    measure = node_parameters(config, "stress_node")["measure"]
    table = demo._Table(small_table, UnitStressTable.load(small_table))
    speed = 80.0 * demo.KMH
    result = demo._run_scenario("late_pass", config, {"dynamics_node": {
        "speed_m_s": speed, "duration_s": 0.4, "irregularities": yaml.safe_dump([demo.INDENTATION])}},
        tmp_path / "bags", table, measure, values, quiet=True)

    figures = demo._figures(result, tmp_path / "out", table, measure, values)  # the IndexError of the issue
    assert [f.name for f in figures] == [f"late_pass_{kind}.png" for kind in
                                         ("forces", "stress", "rainflow", "sn", "damage")]
    section = demo._section(result, "late pass", True, figures, "")
    assert len(section.rows) == demo.TOP
    # Under the thesis's curve the frame's stresses are far below Se: every D is zero,
    # and Haibach's continuation gives finite passes, worst first.
    assert np.max(result.state.damage_with_residue) == 0
    haibach = [float(row[3]) for row in section.rows]
    assert haibach == sorted(haibach) and np.isfinite(haibach).all()
    # docs/conventions.md: no state without hotspots goes out before the first block.
    states = [r.message for r in read_messages(str(result.bag), ["/bogie/fatigue_state"])]
    ids = list(table.table.element_ids)
    assert states and all(list(s.element_ids) == ids and len(s.damage_with_residue) == len(ids) for s in states)
