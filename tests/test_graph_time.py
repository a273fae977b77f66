"""One clock per run: with the dynamics node's /clock and use_sim_time, every header stamp of
a run (force, stress and state blocks, every node's /diagnostics) is simulation time, and the
nodes' clocks follow the simulation (docs/conventions.md, "Time")."""
from __future__ import annotations

import yaml

from bogie_bringup.graph import Graph
from bogie_recording import read_messages

DURATION_S = 2.0  # the short configs of conftest.py


def test_every_stamp_of_a_simulated_run_is_simulation_time(tmp_path, make_config, ros_domain_id):
    config = make_config(tmp_path / "graph.yaml", source_params={"publish_clock": True},
                         recorder={"output_dir": str(tmp_path), "bag_name": "run", "pattern": ".*/bogie/.*",
                                   "topics": ["/diagnostics"], "discovery_period_s": 0.1})
    document = yaml.safe_load(config.read_text())
    config.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"use_sim_time": True}}, **document}))
    with Graph(config, domain_id=ros_domain_id) as graph:
        assert graph.run(timeout_s=240)
        assert all(node.get_parameter("use_sim_time").value for node in graph.nodes.values())
        simulated_s = graph.source.source.time_s
        fatigue_clock_s = graph.nodes["fatigue_node"].get_clock().now().nanoseconds * 1e-9
    # The fatigue node's clock is the last /clock (the end of the last block), not the wall clock.
    assert abs(fatigue_clock_s - simulated_s) < 1e-6 and abs(simulated_s - DURATION_S) < 1e-3
    stamps = {}
    for record in read_messages(str(tmp_path / "run"), ["/bogie/forces", "/bogie/stress", "/bogie/fatigue_state",
                                                        "/diagnostics"]):
        stamp = record.message.header.stamp
        stamps.setdefault(record.topic, []).append(stamp.sec + stamp.nanosec * 1e-9)
    assert set(stamps) == {"/bogie/forces", "/bogie/stress", "/bogie/fatigue_state", "/diagnostics"}
    for topic, values in stamps.items():
        assert 0.0 <= min(values) and max(values) <= DURATION_S + 1e-6, (topic, min(values), max(values))
