"""The graph in one process (every executor) gives the damage of the nodes run alone in
separate processes talking over DDS (issue 7: "test both ways and show they give the same damage").

In-process runs are flow-gated; separate processes are not, so the test also checks that
no block was lost on the way: the fatigue node accepted as many blocks as the dynamics node
says it published, without a sequence gap.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import time

import numpy as np
import pytest
import yaml

from bogie_common.testing import COLD_START_S

ENTRY_POINTS = ("dynamics_node", "stress_node", "fatigue_node")


def _other_domain(domain_id: int) -> int:
    """A second domain id for the in-process graph, far from the processes' one."""
    return 1 + (domain_id + 115) % 232


def _spin_until(executor, condition, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        executor.spin_once(timeout_sec=0.05)


def run_in_separate_processes(config, domain_id, context, log_dir):
    """Start stress and fatigue nodes, then dynamics; returns (final FatigueState, blocks published)."""
    from rclpy.executors import SingleThreadedExecutor

    from bogie_bringup.monitor import GraphMonitor

    missing = [name for name in ENTRY_POINTS if shutil.which(name) is None]
    assert not missing, f"console entry points not on PATH (source env.sh): {missing}"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    processes, logs = {}, {}

    def start(name):
        logs[name] = log_dir / f"{name}.log"
        processes[name] = subprocess.Popen([name, "--ros-args", "--params-file", str(config)], env=env,
                                           stdout=logs[name].open("w"), stderr=subprocess.STDOUT)

    monitor = GraphMonitor(context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(monitor)
    try:
        start("stress_node")
        start("fatigue_node")
        # The monitor subscribes to /bogie/forces too: 2 = monitor + stress node.
        _spin_until(executor, lambda: monitor.count_subscribers("/bogie/forces") >= 2
                    and monitor.count_subscribers("/bogie/stress") >= 1
                    and monitor._client.service_is_ready(), COLD_START_S, "stress and fatigue nodes")
        start("dynamics_node")
        _spin_until(executor, lambda: processes["dynamics_node"].poll() is not None, COLD_START_S,
                    "dynamics_node to end")
        dynamics_log = logs["dynamics_node"].read_text()
        assert processes["dynamics_node"].returncode == 0, dynamics_log
        published = int(re.search(r"finished: .* (\d+) blocks", dynamics_log).group(1))
        # On a cold start (CI: nothing compiled) the node processes compile their numba kernels
        # inside their first blocks' callbacks, and on a loaded machine they get a share of a
        # core: every wait is COLD_START_S (each ends as soon as its condition holds, so only a
        # failing run waits that long). The fatigue node is waited for while it makes
        # progress, and up to COLD_START_S without: the stress node may still be compiling.
        accepted, deadline = -1, time.monotonic() + COLD_START_S
        while True:
            state = monitor.fetch_state(executor, timeout_s=COLD_START_S, write_checkpoint=False)
            if state.blocks_accepted > accepted:
                accepted, deadline = state.blocks_accepted, time.monotonic() + COLD_START_S
            if state.blocks_accepted >= published or time.monotonic() > deadline:
                return state, published
            executor.spin_once(timeout_sec=0.2)
    finally:
        for process in processes.values():
            if process.poll() is None:
                process.send_signal(2)  # SIGINT: the nodes' clean shutdown
        for name, process in processes.items():
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        executor.remove_node(monitor)
        monitor.destroy_node()
        executor.shutdown()


@pytest.mark.slow
def test_one_process_and_separate_processes_give_the_same_damage(ros_context, ros_domain_id, tmp_path,
                                                                 make_config, assert_same_damage):
    from bogie_bringup.run_cli import run_graph

    # Paced to wall-clock time across processes (as on the train); the simulation is the same.
    live = make_config(tmp_path / "live.yaml", source_params={"pacing": "wall_clock"})
    batch = make_config(tmp_path / "batch.yaml")
    separate, published = run_in_separate_processes(live, ros_domain_id, ros_context, tmp_path)
    assert published == 20  # 2 s in blocks of 1000 samples at dt = 1e-4 s
    assert (separate.blocks_accepted, separate.blocks_rejected, separate.sequence_gaps) == (published, 0, 0), \
        "blocks lost between the processes"
    assert np.max(separate.damage_with_residue) > 0
    for executor in ("events", "multi", "single"):
        one = run_graph(batch, domain_id=_other_domain(ros_domain_id), quiet=True, executor=executor,
                        timeout_s=120)
        assert (one.blocks_accepted, one.sequence_gaps) == (published, 0), executor
        assert_same_damage(one, separate)
        assert one.distance_m == pytest.approx(separate.distance_m, rel=1e-12)


@pytest.mark.slow
def test_bogie_run_processes_finishes_like_one_process_with_the_same_damage(ros_domain_id, tmp_path, make_config,
                                                                             assert_same_damage):
    """``run_graph(processes=True)`` (bogie run --processes): source, stress, fatigue and
    recorder each in its own process, as fast as possible behind the flow gate across
    processes. It ends when every block has reached every node, as in one process: all 20
    blocks accepted without a gap, every one of them in the bag, the fatigue node's
    checkpoint written on the way out, and the damage of the one-process run."""
    from bogie_recording import read_messages
    from bogie_bringup.run_cli import run_graph
    from bogie_fatigue import checkpoint

    bags = tmp_path / "bags"
    config = make_config(tmp_path / "afap.yaml", recorder={
        "output_dir": str(bags), "bag_name": "separate", "topics": ["/bogie/forces", "/bogie/stress"], "pattern": ""})
    saved = tmp_path / "fatigue.ckpt"
    separate = run_graph(config, processes=True, domain_id=ros_domain_id, quiet=True, timeout_s=COLD_START_S,
                         overrides={"fatigue_node": {"checkpoint.path": str(saved)}})
    assert (separate.blocks_accepted, separate.blocks_rejected, separate.sequence_gaps) == (20, 0, 0)
    assert np.max(separate.damage_with_residue) > 0
    counts = {}
    for record in read_messages(str(bags / "separate")):
        counts[record.topic] = counts.get(record.topic, 0) + 1
    assert counts == {"/bogie/forces": 20, "/bogie/stress": 20}
    _arrays, meta = checkpoint.read(saved)
    assert meta["counters"]["blocks_accepted"] == 20
    one = run_graph(config, domain_id=_other_domain(ros_domain_id), quiet=True, timeout_s=COLD_START_S,
                    overrides={"recorder_node": {"bag_name": "one"}})
    assert_same_damage(one, separate)
    assert one.distance_m == pytest.approx(separate.distance_m, rel=1e-12)


def _node_processes_of(config) -> list[int]:
    """Pids of the live ``node_process`` processes started with ``config`` (from /proc)."""
    pids = []
    for entry in os.listdir("/proc"):
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                args = f.read().split(b"\0")
            with open(f"/proc/{entry}/stat", "rb") as f:
                zombie = f.read().rsplit(b")", 1)[1].split()[0] == b"Z"
        except (OSError, IndexError):
            continue
        if not zombie and b"bogie_bringup.node_process" in args and str(config).encode() in args:
            pids.append(int(entry))
    return pids


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux /proc")
def test_no_node_process_outlives_a_killed_runner(ros_domain_id, tmp_path, make_config):
    """``bogie run --processes`` killed with SIGKILL mid-run (no clean-up of its own): every
    node process ends by itself (node_process.end_with_parent: SIGTERM on the parent's
    death), and the fatigue node's checkpoint holds at least what it held at the kill."""
    import signal
    import sys

    from bogie_fatigue import checkpoint

    saved = tmp_path / "fatigue.ckpt"
    config = make_config(tmp_path / "long.yaml", source_params={"duration_s": 600.0, "pacing": "wall_clock"})
    doc = yaml.safe_load(config.read_text())
    doc["fatigue_node"]["ros__parameters"]["checkpoint"] = {"path": str(saved), "every_blocks": 1, "interval_s": 0.0}
    config.write_text(yaml.safe_dump(doc, sort_keys=False))
    command = [sys.executable, "-m", "bogie_bringup.cli", "run", "--processes", "--config", str(config), "--json"]
    runner = subprocess.Popen(command, env=dict(os.environ, ROS_DOMAIN_ID=str(ros_domain_id)),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + COLD_START_S
        while checkpoint.blocks_accepted(saved) < 3:
            assert runner.poll() is None and time.monotonic() < deadline, "the graph did not get going"
            time.sleep(0.1)
        nodes = _node_processes_of(config)
        assert len(nodes) == 3, nodes   # dynamics, stress, fatigue
        at_kill = checkpoint.blocks_accepted(saved)
        runner.send_signal(signal.SIGKILL)
        runner.wait(timeout=10)
        deadline = time.monotonic() + 30.0
        while _node_processes_of(config) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert _node_processes_of(config) == [], "node processes outlived the runner"
        assert checkpoint.blocks_accepted(saved) >= at_kill
    finally:
        if runner.poll() is None:
            runner.kill()
        for pid in _node_processes_of(config):
            os.kill(pid, 9)
