"""A restarted graph loses no damage and counts nothing twice (issue 16).

``bogie run --one-process`` (replay -> stress -> fatigue, with a checkpoint) is killed with SIGKILL at a
random moment of its run, ten times, and started again each time on the same recorded
input; then it runs to the end. Every start replays the bag from its first block, with the
blocks' recorded stream identity: what the checkpoint already holds is refused as repeats,
what the kill lost since the last checkpoint is counted again, once. The total damage must
equal that of one uninterrupted pass over the same input (``bogie life``, the same
libraries without DDS) to 1e-12.
"""
from __future__ import annotations

import array
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (rclpy) is not on the path: source env.sh")

from bogie_msgs.msg import ForceBlock  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402

from bogie_bringup.life_cli import life  # noqa: E402
from bogie_recording import BagWriter, TopicInfo, full_message_definition  # noqa: E402
from bogie_fatigue import checkpoint  # noqa: E402

RESTARTS = 10
N_BLOCKS, N_SAMPLES, DT = 120, 50, 2e-3   # 0.1 s per block; replayed at 2x: 20 blocks/s
TYPE = "bogie_msgs/msg/ForceBlock"


def write_bag(folder) -> None:
    """N_BLOCKS force blocks of one recorded run (identity kept), 0.1 s each."""
    rng = np.random.default_rng(5)
    t = np.arange(N_BLOCKS * N_SAMPLES)[:, None] * DT
    forces = (np.array([60e3, 60e3, 120e3, 60e3, 60e3, 120e3]) + 8e3 * np.sin(2 * np.pi * 3.0 * t + np.arange(6))
              + rng.normal(0.0, 2e3, (len(t), 6)))
    writer = BagWriter(str(folder))
    writer.add_topic(TopicInfo("/bogie/forces", TYPE, full_message_definition(TYPE), True))
    for k in range(N_BLOCKS):
        msg = ForceBlock(source_name="/dynamics_node", run_id="5e0c1f8a-run-on-the-train", sequence=k,
                         sample_period_s=DT, n_samples=N_SAMPLES,
                         channel_names=["primary_front_left", "primary_rear_left", "secondary_left",
                                        "primary_front_right", "primary_rear_right", "secondary_right"],
                         speed_m_s=20.0, distance_m=20.0 * k * N_SAMPLES * DT)
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1000 + k // 10, (k % 10) * 100_000_000  # 0.1 s apart
        msg.data_n = array.array("d", forces[k * N_SAMPLES:(k + 1) * N_SAMPLES].ravel().tobytes())
        writer.write("/bogie/forces", serialize_message(msg), 10 ** 18 + k * 10 ** 8)
    writer.close()


def write_config(path, bag, ckpt, small_table, damaging_sn, *, rate: float, every_blocks: int):
    """replay (at ``rate``) -> stress -> fatigue with a checkpoint every ``every_blocks`` blocks."""
    path.write_text(yaml.safe_dump({
        "replay_node": {"ros__parameters": {"file": str(bag), "rate": rate, "wait_for_subscribers": 2}},
        "stress_node": {"ros__parameters": {"table_path": str(small_table)}},
        "fatigue_node": {"ros__parameters": {"sn": dict(damaging_sn), "publish_rate_hz": 5.0, "checkpoint": {
            "path": str(ckpt), "every_blocks": every_blocks, "interval_s": 0.0}}},
    }, sort_keys=False))
    return path


@pytest.mark.slow
def test_ten_kills_and_restarts_give_the_damage_of_one_uninterrupted_run(ros_domain_id, tmp_path, small_table,
                                                                          damaging_sn):
    bag, ckpt = tmp_path / "bag", tmp_path / "state" / "fatigue.ckpt"
    write_bag(bag)
    config = write_config(tmp_path / "restart.yaml", bag, ckpt, small_table, damaging_sn, rate=2.0, every_blocks=3)
    reference = life(bag, config)
    assert reference.blocks_accepted == N_BLOCKS and max(reference.damage_with_residue) > 0
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain_id))
    command = [sys.executable, "-m", "bogie_bringup.cli", "run", "--one-process", "--config", str(config), "--json",
               "--timeout", "120"]
    rng = np.random.default_rng(16)
    kills = []
    for _ in range(RESTARTS):
        before = checkpoint.blocks_accepted(ckpt)
        process = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 90
        # Kill mid-run: once this start has counted something new, after a random delay.
        while (checkpoint.blocks_accepted(ckpt) <= before and process.poll() is None
               and time.monotonic() < deadline):
            time.sleep(0.02)
        time.sleep(float(rng.uniform(0.0, 0.25)))
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)
        kills.append(checkpoint.blocks_accepted(ckpt))
        assert process.returncode == -signal.SIGKILL, process.stderr.read().decode()
    assert kills[-1] < N_BLOCKS, f"the kills came too late to test anything: {kills}"
    done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    final = json.loads(done.stdout)
    np.testing.assert_allclose([h["damage_with_residue"] for h in final["hotspots"]],
                               reference.damage_with_residue, rtol=1e-12, atol=0)
    np.testing.assert_allclose([h["damage_closed"] for h in final["hotspots"]],
                               reference.damage_closed, rtol=1e-12, atol=0)
    assert [h["cycles_counted"] for h in final["hotspots"]] == list(reference.cycles_counted)
    counters = checkpoint.read(ckpt)[1]["counters"]
    assert counters["blocks_accepted"] == N_BLOCKS, kills
    assert counters["distance_m"] == pytest.approx(reference.distance_m, rel=1e-12)


# The one-process graph of `bogie run --one-process`, in a fresh interpreter: a SIGINT comes
# while the fatigue node's third stress callback runs (0.3 s of Python are left in it, where
# Python's own KeyboardInterrupt would land). The script prints how many callbacks had started
# and returned when the node was destroyed (where it writes its checkpoint) and how the run ended.
_INTERRUPTED_GRAPH = r"""
import json, os, signal, sys, time
from pathlib import Path
from bogie_bringup.run_cli import run_graph
from bogie_fatigue.fatigue_node import FatigueNode

seen = {"started": 0, "returned": 0}
on_stress, destroy_node = FatigueNode._on_stress, FatigueNode.destroy_node

def interrupted_on_stress(self, msg):
    seen["started"] += 1
    if seen["started"] == 3:
        os.kill(os.getpid(), signal.SIGINT)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.3:
            pass
    on_stress(self, msg)
    seen["returned"] += 1

def counted_destroy_node(self):
    seen["at_destroy"] = [seen["started"], seen["returned"]]
    destroy_node(self)

FatigueNode._on_stress, FatigueNode.destroy_node = interrupted_on_stress, counted_destroy_node
try:
    run_graph(Path(sys.argv[1]), quiet=True, processes=False, timeout_s=120)
    status = "finished"
except KeyboardInterrupt:
    status = "interrupted"
print(json.dumps({"at_destroy": seen["at_destroy"], "status": status}))
"""


def test_a_sigint_stops_the_one_process_graph_between_callbacks_and_the_resumed_run_counts_once(
        ros_domain_id, tmp_path, small_table, damaging_sn, monkeypatch):
    from bogie_common.testing import run_fresh_interpreter

    bag, ckpt = tmp_path / "bag", tmp_path / "state" / "fatigue.ckpt"
    write_bag(bag)
    # The checkpoint written when the node ends, not before.
    config = write_config(tmp_path / "interrupted.yaml", bag, ckpt, small_table, damaging_sn, rate=4.0,
                          every_blocks=1000)
    monkeypatch.setenv("ROS_DOMAIN_ID", str(ros_domain_id))
    ended = run_fresh_interpreter(_INTERRUPTED_GRAPH, config, timeout_s=300)
    started, returned = ended["at_destroy"]
    assert ended["status"] == "interrupted" and started == returned >= 3, ended
    assert checkpoint.blocks_accepted(ckpt) == returned < N_BLOCKS
    # The resumed run replays the bag from its first block: the checkpoint's blocks are refused
    # as repeats, the rest counted once; the total is one uninterrupted pass (bogie life).
    done = subprocess.run([sys.executable, "-m", "bogie_bringup.cli", "run", "--one-process", "--config", str(config),
                           "--json", "--timeout", "120"], capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    final, reference = json.loads(done.stdout), life(bag, config)
    np.testing.assert_allclose([h["damage_with_residue"] for h in final["hotspots"]],
                               reference.damage_with_residue, rtol=1e-12, atol=0)
    assert [h["cycles_counted"] for h in final["hotspots"]] == list(reference.cycles_counted)
    assert checkpoint.read(ckpt)[1]["counters"]["blocks_accepted"] == N_BLOCKS
