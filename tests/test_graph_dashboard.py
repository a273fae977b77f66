"""The graph with the dashboard (bogie run --dashboard), in one process and one process per node:
the dashboard draws the stress node's envelope (bogie_msgs/StressEnvelope) and never takes the
full-rate stress blocks: by the ROS graph's own endpoint lists, the dashboard node subscribes
to /bogie/stress_envelope and not to /bogie/stress, whose readers are the fatigue node alone."""
from __future__ import annotations

import json
import urllib.request

import numpy as np
import pytest

from bogie_common.testing import COLD_START_S, wait_for


def _get_json(url: str):
    with urllib.request.urlopen(url, timeout=10) as response:
        return json.loads(response.read())


@pytest.mark.slow
@pytest.mark.parametrize("processes", [False, True], ids=["one process", "processes"])
def test_the_dashboard_shows_the_envelope_and_never_subscribes_to_the_stress_blocks(
        processes, ros_domain_id, tmp_path, make_config):
    import rclpy

    from bogie_bringup.graph import Graph
    from bogie_bringup.monitor import GraphMonitor
    from bogie_bringup.process_graph import ProcessGraph

    config = make_config(tmp_path / "dashboard.yaml")
    kind = ProcessGraph if processes else Graph
    graph = kind(config, domain_id=ros_domain_id, overrides={"dashboard_node": {"port": 0}},
                 extra_nodes=("dashboard_node",))
    with graph:
        monitor = GraphMonitor(context=graph.context)     # as bogie run: the source waits for it
        graph.executor.add_node(monitor)
        if processes:
            graph.start()
        url = graph.dashboard_url() if processes else graph.nodes["dashboard_node"].url
        probe = rclpy.create_node("probe", context=graph.context)

        def readers(topic):
            return {(info.node_name, info.topic_type) for info in probe.get_subscriptions_info_by_topic(topic)}

        envelope_readers = wait_for(lambda: readers("/bogie/stress_envelope") or None, COLD_START_S,
                                    what="the dashboard's envelope subscription")
        assert envelope_readers == {("dashboard_node", "bogie_msgs/msg/StressEnvelope")}
        assert readers("/bogie/stress") == {("fatigue_node", "bogie_msgs/msg/StressBlock")}
        assert graph.run(timeout_s=COLD_START_S)

        final = monitor.fetch_state(graph.executor)
        assert final.blocks_accepted == 20

        def drawn():
            snap = _get_json(url + "state.json")
            return snap if snap["stress"] and snap["fatigue"] else None
        snap = wait_for(drawn, 60, what="the stress envelope on the page")
        assert readers("/bogie/stress") == {("fatigue_node", "bogie_msgs/msg/StressBlock")}
        probe.destroy_node()
        graph.executor.remove_node(monitor)
        monitor.destroy_node()
    stress, fatigue = snap["stress"], snap["fatigue"]
    critical = fatigue["hotspots"][fatigue["critical_index"]]
    assert stress["key"] == critical["key"]
    at_end = final.max_range_pa[[h["key"] for h in fatigue["hotspots"]].index(critical["key"])]
    low, high = (np.array(stress[k], dtype=float) for k in ("min_pa", "max_pa"))
    drawn_at = ~np.isnan(low)   # a bucket before the hotspot was traced (its first state) is empty
    assert drawn_at.any() and np.array_equal(drawn_at, ~np.isnan(high))
    assert np.all(low[drawn_at] <= high[drawn_at]) and np.any(low[drawn_at] < high[drawn_at])
    # Part of the run's stress: within the critical hotspot's largest range of the whole run.
    assert np.nanmax(high) - np.nanmin(low) <= at_end * (1 + 1e-6)
    assert snap["topics"]["/bogie/stress_envelope"]["count"] >= 1
    assert "/bogie/stress" not in snap["topics"]
