"""Benchmark: what the recorder costs on a train computer (issue 16): disk per 24 h and memory.

1. Volume. The default live configuration (``config/default.yaml``: dynamics at 80 km/h on
   FRA class 4, paced to wall-clock time, the built-in frame model's hotspots, the fatigue
   model, the recorder) runs ``--sim-s`` seconds, with the recorder of today's
   configuration (the suspension forces, the fatigue state and /diagnostics in full) and
   with the recorder of the configuration before issue 16 (every /bogie topic: also the
   contact forces and the stress blocks). Printed: bytes per second and GB per 24 h of
   each and their ratio, and, for the three block topics, what each costs alone (runs as
   fast as possible: their volume follows simulated time). The fatigue model's S-N curve is
   given the Haibach continuation for these runs, so that 60 s of track do damage; then the
   recorded forces are replayed offline (``bogie life``, the library path the replay node
   takes) and the damage compared with the live run's: it must be identical.
2. Memory. ``recorder_node`` in-process records one hour of the live traffic (force
   blocks of 1000 x 6 samples at 10 blocks/s, of random content so that zstd cannot shrink
   them away and the files really split; fatigue states of 50 hotspots at 2/s;
   diagnostics at 5/s), published as fast as possible through DDS from a peer node, with
   the live configuration's 256 MiB splits (and 1 GiB of retention) and without splitting;
   and, for comparison, ``--before-h`` hours of the traffic before issue 16 (stress blocks
   of 50 hotspots at 10/s too: each closes a chunk, whose index a file keeps until it is
   finished), without and with splitting. The process's resident memory is sampled 20 times;
   printed: the slope of a least-squares line [MiB per simulated hour] over the
   second half (after the warm-up).

    python bench/bench_recording.py               # 60 s live, 1 h soaks (~25 min on a loaded machine)
    python bench/bench_recording.py --quick       # 20 s live, 15 min soaks

The machine is shared (2 cores, other engineers' jobs): timings are not the point here;
the load average is printed anyway.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "ros_ws/src/bogie_bringup/config/default.yaml"
BEFORE = {"pattern": "/bogie/.*", "topics": ["/diagnostics"], "split_size_bytes": 0, "max_total_bytes": 0}
DAY_S = 86400.0


def rss_mib() -> float:
    with open("/proc/self/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS in /proc/self/status")


def bag_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.glob("*.mcap"))


def live_config(work: Path, sim_s: float, recorder: dict, pacing: str = "wall_clock") -> Path:
    """The default configuration for ``sim_s`` (Haibach continuation), recording into ``work``."""
    from bogie_bringup.params_file import read_sections

    sections = read_sections(CONFIG)
    sections["dynamics_node"].update(pacing=pacing, duration_s=sim_s, wait_for_subscribers=2)
    sections["fatigue_node"].setdefault("sn", {})["continuation"] = "haibach"
    sections["recorder_node"].update(output_dir=str(work), **recorder)
    path = work / f"{recorder['bag_name']}.yaml"
    path.write_text(yaml.safe_dump({f"/**/{k}": {"ros__parameters": v} for k, v in sections.items()},
                                   sort_keys=False))
    return path


def volume(work: Path, sim_s: float) -> None:
    from bogie_bringup.life_cli import life
    from bogie_bringup.recording.bag_cli import bag_info
    from bogie_bringup.run_cli import run_graph

    print(f"== volume: default live configuration, {sim_s:g} s paced to wall-clock time")
    work.mkdir(parents=True, exist_ok=True)
    rows = {}
    for name, recorder in (("live (issue 16)", {}), ("before issue 16", BEFORE)):
        started = time.monotonic()
        config = live_config(work, sim_s, dict(recorder, bag_name=name.split()[0]))
        state = run_graph(config, quiet=True, timeout_s=20 * sim_s + 600)
        bag = work / name.split()[0]
        size = bag_bytes(bag)
        info = bag_info(str(bag))
        rows[name] = size
        print(f"{name:18s} {size / sim_s / 1e3:9.1f} kB/s  {size / sim_s * DAY_S / 1e9:7.1f} GB/24h   "
              f"({time.monotonic() - started:.0f} s wall)")
        for topic, t in sorted(info["topics"].items()):
            print(f"    {topic:24s} {t['messages']:6d} messages")
        if name.startswith("live"):
            replayed = life(bag, config)
            same = (np.array_equal(replayed.damage_with_residue, state.damage_with_residue)
                    and np.array_equal(replayed.damage_closed, state.damage_closed))
            verdict = "IDENTICAL" if same else "DIFFERENT"
            print(f"    replay of the recorded forces (bogie life): {replayed.blocks_accepted} blocks, damage "
                  f"{verdict} to the live run (max D {max(state.damage_with_residue):.3e})")
            if not same:
                raise SystemExit("replay differs from the live run")
    per_topic = {}
    for topic in ("/bogie/forces", "/bogie/contact_forces", "/bogie/stress"):
        name = topic.strip("/").replace("/", "_")
        config = live_config(work, sim_s, {"bag_name": name, "topics": [topic], "pattern": "",
                                           "split_size_bytes": 0, "max_total_bytes": 0}, "as_fast_as_possible")
        run_graph(config, quiet=True, timeout_s=20 * sim_s + 600)
        per_topic[topic] = bag_bytes(work / name)
    print("block topics alone (zstd, per simulated second):")
    for topic, size in per_topic.items():
        print(f"    {topic:24s} {size / sim_s / 1e3:9.1f} kB/s  {size / sim_s * DAY_S / 1e9:7.1f} GB/24h")
    print(f"reduction: {rows['before issue 16'] / rows['live (issue 16)']:.1f}x")


def soak(work: Path, hours: float, split_size_bytes: int, with_stress: bool = False) -> float:
    """RSS slope [MiB per simulated hour] of recorder_node recording ``hours`` of live traffic
    (``with_stress``: the traffic recorded before issue 16, stress blocks too)."""
    import rclpy
    import array

    from bogie_msgs.msg import FatigueState, ForceBlock, StressBlock
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from bogie_bringup.recorder_node import RecorderNode
    from bogie_common.qos import BLOCK_QOS, STATE_QOS
    from bogie_common.testing import next_domain_id, spin_until

    context = Context()
    rclpy.init(context=context, domain_id=next_domain_id())
    rng = np.random.default_rng(1)
    force = ForceBlock(source_name="/dynamics_node", run_id="soak", sample_period_s=1e-4, n_samples=1000,
                       channel_names=["primary_front_left", "primary_rear_left", "secondary_left",
                                      "primary_front_right", "primary_rear_right", "secondary_right"],
                       speed_m_s=22.2)
    noise = 60e3 + rng.normal(0, 5e3, 6000 * 64)          # random: zstd cannot shrink it away
    n_hot = 50
    stress = StressBlock(run_id="soak", source_name="/dynamics_node", source_run_id="soak", sample_period_s=1e-4,
                         n_samples=1000, element_ids=list(range(1, n_hot + 1)), points=["centroid"] * n_hot,
                         labels=[f"hotspot {i}" for i in range(n_hot)], measure="signed_von_mises")
    stress_noise = rng.normal(0, 40e6, n_hot * 1000 * 8)
    state = FatigueState(element_ids=list(range(1, n_hot + 1)), points=["centroid"] * n_hot,
                         labels=[f"hotspot {i} weld toe" for i in range(n_hot)], sn_curve="Shigley estimate",
                         mean_stress_model="goodman", critical_damage=1.0)
    for field in ("damage_closed", "damage_with_residue", "cycles_counted", "max_range_pa", "damage_rate_per_km",
                  "damage_rate_per_hour", "remaining_life_km", "remaining_life_hours"):
        setattr(state, field, rng.random(n_hot).tolist())
    diag = DiagnosticArray(status=[DiagnosticStatus(name="fatigue_node: fatigue damage", message="OK", values=[
        KeyValue(key=f"key_{i}", value=str(i)) for i in range(15)])])
    recorder = RecorderNode(context=context, parameter_overrides=[
        Parameter("output_dir", value=str(work)), Parameter("bag_name", value=f"soak_{split_size_bytes}"),
        Parameter("topics", value=["/bogie/forces", "/bogie/fatigue_state", "/diagnostics"]
                  + (["/bogie/stress"] if with_stress else [])),
        Parameter("split_size_bytes", value=split_size_bytes),
        Parameter("max_total_bytes", value=4 * split_size_bytes if split_size_bytes else 0),
        Parameter("discovery_period_s", value=0.1)])
    peer = rclpy.create_node("soak_peer", context=context)
    pubs = {"/bogie/forces": peer.create_publisher(ForceBlock, "/bogie/forces", BLOCK_QOS),
            "/bogie/fatigue_state": peer.create_publisher(FatigueState, "/bogie/fatigue_state", STATE_QOS),
            "/diagnostics": peer.create_publisher(DiagnosticArray, "/diagnostics", 10)}
    if with_stress:
        pubs["/bogie/stress"] = peer.create_publisher(StressBlock, "/bogie/stress", BLOCK_QOS)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(recorder)
    executor.add_node(peer)
    assert spin_until(executor, lambda: all(p.get_subscription_count() for p in pubs.values()), 30.0)
    block_topics = ["/bogie/forces"] + (["/bogie/stress"] if with_stress else [])
    blocks = int(hours * 36000)
    every = max(1, blocks // 20)    # 20 samples of the resident memory
    samples, written = [], 0
    try:
        for k in range(blocks):
            force.sequence = k
            start = (k * 6007) % (len(noise) - 6000)
            force.data_n = array.array("d", noise[start:start + 6000].tobytes())
            pubs["/bogie/forces"].publish(force)
            if with_stress:
                stress.source_sequence = stress.sequence = k
                start = (k * 50021) % (len(stress_noise) - 50000)
                stress.data_pa = array.array("d", stress_noise[start:start + 50000].tobytes())
                pubs["/bogie/stress"].publish(stress)
            if k % 5 == 0:
                state.blocks_accepted = k
                pubs["/bogie/fatigue_state"].publish(state)
            if k % 2 == 0:
                pubs["/diagnostics"].publish(diag)
            # Keep up: spin until the recorder has written what was sent (no queue overflow).
            while min(recorder.messages_recorded(t) for t in block_topics) < k + 1 - 50:
                executor.spin_once(timeout_sec=0.01)
            executor.spin_once(timeout_sec=0)
            if k % every == 0:
                samples.append((k / 36000, rss_mib()))
        spin_until(executor, lambda: min(recorder.messages_recorded(t) for t in block_topics) >= blocks, 60.0)
        samples.append((blocks / 36000, rss_mib()))
        written = recorder.writer.status.bytes_written
    finally:
        executor.shutdown()
        recorder.destroy_node()
        peer.destroy_node()
        rclpy.shutdown(context=context)
    h, mib = np.array(samples).T
    half = h >= h[-1] / 2
    slope = float(np.polyfit(h[half], mib[half], 1)[0])
    label = (("stress too, " if with_stress else "")
             + (f"split {split_size_bytes >> 20} MiB" if split_size_bytes else "no split"))
    print(f"{label:14s} RSS {mib[0]:.0f} -> {mib[-1]:.0f} MiB over {h[-1]:.2f} h simulated; slope over the second "
          f"half {slope:+.1f} MiB/h ({slope * 24:+.0f} MiB/day); {written / 1e9:.2f} GB written")
    return slope


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="20 s simulated, a 15 min soak")
    parser.add_argument("--sim-s", type=float, default=None, help="simulated seconds of the volume runs")
    parser.add_argument("--soak-h", type=float, default=None, help="simulated hours of the memory soak")
    parser.add_argument("--before-h", type=float, default=None, help="simulated hours of the soak with stress")
    args = parser.parse_args(argv)
    sim_s = args.sim_s or (20.0 if args.quick else 60.0)
    hours = args.soak_h or (0.25 if args.quick else 1.0)
    before_h = args.before_h or (0.05 if args.quick else 0.2)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    work = Path(tempfile.mkdtemp(prefix="bench_recording_"))
    try:
        volume(work / "volume", sim_s)
        print(f"== memory: recorder_node, {hours:g} h of live traffic as fast as possible")
        for split in (256 << 20, 0):
            soak(work / f"soak{split}", hours, split)
            shutil.rmtree(work / f"soak{split}", ignore_errors=True)
        print(f"== memory: the same with the traffic before issue 16 (stress blocks too), {before_h:g} h")
        for split in (0, 256 << 20):
            soak(work / f"soak_before{split}", before_h, split, with_stress=True)
            shutil.rmtree(work / f"soak_before{split}", ignore_errors=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
