"""Benchmark: what the recorder costs on a train computer (issue 16): disk per 24 h and memory.

1. Volume. The default live configuration (``config/default.yaml``: dynamics at 80 km/h on
   FRA class 4, paced to wall-clock time, the built-in frame model's hotspots, the fatigue
   model, the recorder) runs ``--sim-s`` seconds, with the recorder of today's
   configuration (the suspension and contact forces, the fatigue state and /diagnostics in
   full; printed against the target of 30 GB per 24 h) and with the recorder configured as
   before issue 16 (every /bogie topic: also the stress blocks; the contact forces are
   float32 now). Printed: bytes per second
   and GB per 24 h of each and their ratio, and, for the three block topics, what each
   costs alone (runs as fast as possible: their volume follows simulated time). The fatigue
   model's S-N curve is given the Haibach continuation for these runs, so that 60 s of
   track do damage; then the recorded forces are replayed offline (``bogie life``, the
   library path the replay node takes) and the damage compared with the live run's: it
   must be identical.
   Then the choices behind the live configuration, on the same traffic: the contact forces
   of the default scenario (simulated by the library, serialized by rclpy) as float64
   (bogie_msgs/ForceBlock, before), float32 as computed, and float32 whole newtons
   (bogie_msgs/ContactForceBlock, now), with the largest error against float64 and the P1
   peak that every second sample alone would read; and the live bag's messages
   recompressed with zstd levels 1 to 19 and chunks of 768 KiB and 4 MiB (size, and the
   compression's CPU time as a share of real time: a train computer's budget).
2. Memory. ``recorder_node`` in-process records one hour of the live traffic (force
   blocks of 1000 x 6 samples and contact force blocks of 1000 x 4 at 10 blocks/s, of
   random content so that zstd cannot shrink them away and the files really split; fatigue states of 50 hotspots at 2/s;
   diagnostics at 5/s), published as fast as possible through DDS from a peer node, with
   the live configuration's 256 MiB splits (and 1 GiB of retention) and without splitting;
   and, for comparison, ``--before-h`` hours of the traffic before issue 16 (stress blocks
   of 50 hotspots at 10/s too: each closes a chunk, whose index a file keeps until it is
   finished), without and with splitting. The process's resident memory is sampled 20 times;
   printed: the slope of a least-squares line [MiB per simulated hour] over the
   second half (after the warm-up).

    python bench/bench_recording.py               # 60 s live, 1 h soaks (~25 min on a loaded machine)
    python bench/bench_recording.py --quick       # 20 s live, 15 min soaks
    python bench/bench_recording.py --quick --skip-soak   # the volume and its choices only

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
TARGET_GB_PER_DAY = 30.0      # issue 16: what a train computer can keep
BEFORE_ISSUE_16_B_S = 3.3e6   # every /bogie topic, contact forces float64 (issue 16: ~290 GB/24 h)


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


def volume(work: Path, sim_s: float) -> Path:
    """Returns the live configuration's bag."""
    from bogie_bringup.life_cli import life
    from bogie_recording.bag_cli import bag_info
    from bogie_bringup.run_cli import run_graph

    print(f"== volume: default live configuration, {sim_s:g} s paced to wall-clock time")
    work.mkdir(parents=True, exist_ok=True)
    rows = {}
    for name, recorder in (("live (default)", {}), ("every /bogie topic", BEFORE)):
        started = time.monotonic()
        config = live_config(work, sim_s, dict(recorder, bag_name=name.split()[0]))
        state = run_graph(config, quiet=True, timeout_s=20 * sim_s + 600)
        bag = work / name.split()[0]
        size = bag_bytes(bag)
        info = bag_info(str(bag))
        rows[name] = size
        per_day_gb = size / sim_s * DAY_S / 1e9
        met = "met" if per_day_gb <= TARGET_GB_PER_DAY else "NOT met"
        verdict = f"  target <= {TARGET_GB_PER_DAY:g} GB/24h: {met}" if name.startswith("live") else ""
        print(f"{name:18s} {size / sim_s / 1e3:9.1f} kB/s  {per_day_gb:7.1f} GB/24h  {size / sim_s * 3600 / 1e9:5.2f} "
              f"GB/h  ({time.monotonic() - started:.0f} s wall){verdict}")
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
    live = rows["live (default)"] / sim_s
    print(f"reduction: {rows['every /bogie topic'] / sim_s / live:.1f}x against every /bogie topic now (contact "
          f"forces float32), {BEFORE_ISSUE_16_B_S / live:.1f}x against the {BEFORE_ISSUE_16_B_S / 1e6:g} MB/s "
          "measured before issue 16 (contact forces float64)")
    return work / "live"


def _chunks(messages: list, chunk_size: int) -> list:
    """The recorder's chunks of ``messages`` (raw CDR): closed at ``chunk_size`` bytes of
    content, each message with its MCAP record overhead."""
    from bogie_recording.bag_writer import MESSAGE_RECORD_OVERHEAD

    chunks, current = [], bytearray()
    for data in messages:
        current += bytes(MESSAGE_RECORD_OVERHEAD) + data
        if len(current) >= chunk_size:
            chunks.append(bytes(current))
            current = bytearray()
    return chunks + ([bytes(current)] if current else [])


def _zstd(messages: list, level: int, chunk_size: int) -> tuple[int, float]:
    """(compressed bytes, CPU seconds) of ``messages`` in the recorder's chunks at ``level``."""
    import zstandard

    compressor = zstandard.ZstdCompressor(level=level)
    chunks = _chunks(messages, chunk_size)
    started = time.process_time()
    size = sum(len(compressor.compress(c)) for c in chunks)
    return size, time.process_time() - started


def contact_encodings(sim_s: float) -> None:
    """The contact forces of the default scenario as float64, float32 and float32 whole newtons."""
    from bogie_dynamics.force_source import SimulatedForceSource, parse_irregularities
    from bogie_dynamics.ros_blocks import to_contact_msg, to_msg
    from bogie_common.stream_integrity import BlockId
    from rclpy.serialization import serialize_message

    from bogie_bringup.params_file import read_sections

    p = read_sections(CONFIG)["dynamics_node"]
    source = SimulatedForceSource(None, p["speed_m_s"], parse_irregularities(p["irregularities"], 0))
    variants = {"float64 (ForceBlock)": [], "float32 as computed": [], "float32 whole N (now)": []}
    exact, rounded = [], []
    for k in range(int(round(sim_s / (p["block_size"] * source.dt)))):
        _, contact = source.advance(p["block_size"])
        block_id = BlockId("/dynamics_node", "00000000-0000-0000-0000-000000000000", k)
        as_f64, now = to_msg(contact, block_id), to_contact_msg(contact, block_id)
        variants["float64 (ForceBlock)"].append(serialize_message(as_f64))
        variants["float32 whole N (now)"].append(serialize_message(now))
        now.data_n = contact.data_n.astype(np.float32).ravel()
        variants["float32 as computed"].append(serialize_message(now))
        exact.append(contact.data_n)
        rounded.append(to_contact_msg(contact, block_id).data_n)
    exact = np.concatenate(exact)
    error = np.abs(np.reshape(np.concatenate(rounded), exact.shape) - exact).max()
    print(f"== contact forces of the default scenario, {sim_s:g} s at 10 kHz (zstd 3, 768 KiB chunks)")
    for name, messages in variants.items():
        size, _ = _zstd(messages, 3, 768 * 1024)
        raw = sum(len(m) for m in messages)
        print(f"    {name:24s} raw {raw / sim_s / 1e3:6.1f} kB/s  zstd {size / sim_s / 1e3:6.1f} kB/s  "
              f"{size / sim_s * DAY_S / 1e9:5.1f} GB/24h")
    print(f"    largest error of the published samples against float64: {error:.3f} N "
          f"(static wheel load {exact.mean():.0f} N)")
    front = exact[:, 0] - exact[:, 0].mean()
    spectrum = np.abs(np.fft.rfft(front)) ** 2
    freq = np.fft.rfftfreq(front.size, source.dt)
    print("    variance of the front contact force above 1 / 2.5 kHz: "
          f"{spectrum[freq > 1e3].sum() / spectrum.sum():.1e} / {spectrum[freq > 2.5e3].sum() / spectrum.sum():.1e}")
    import bogie_dynamics as bd
    for kmh in (50.0, 80.0):       # the thesis's indentation: P1 at full rate and every second sample
        c = bd.simulate(None, duration=0.1, speed=kmh / 3.6, irregularities=[
            {"type": "indentation", "position_m": 0.7, "length_m": 0.15, "depth_m": 0.006}]).contact_force[:, 0]
        half = min(c[0::2].max(), c[1::2].max())
        print(f"    P1 at {kmh:.0f} km/h: {c.max() / 1e3:.1f} kN at 10 kHz; every second sample (5 kHz) reads "
              f"{half / 1e3:.1f} kN at worst ({half / c.max() - 1:+.1%})")


def compression_settings(bag: Path, sim_s: float) -> None:
    """The live bag's messages per topic recompressed at zstd levels and chunk sizes."""
    from mcap.reader import make_reader

    by_topic: dict = {}
    for path in sorted(bag.glob("*.mcap")):
        with open(path, "rb") as stream:
            for _, channel, message in make_reader(stream).iter_messages():
                by_topic.setdefault(channel.topic, []).append(message.data)
    everything = [m for messages in by_topic.values() for m in messages]
    print(f"== the live bag recompressed ({sim_s:g} s; CPU as a share of real time, load {os.getloadavg()[0]:.1f})")
    for level in (1, 3, 9, 19):
        for chunk in (768 * 1024, 4 << 20):
            size, cpu = _zstd(everything, level, chunk)
            print(f"    zstd {level:2d}, chunks {chunk >> 10:5d} KiB: {size / sim_s / 1e3:6.1f} kB/s  "
                  f"{size / sim_s * DAY_S / 1e9:5.1f} GB/24h  CPU {cpu / sim_s:6.2%}")


def soak(work: Path, hours: float, split_size_bytes: int, with_stress: bool = False) -> float:
    """RSS slope [MiB per simulated hour] of recorder_node recording ``hours`` of live traffic
    (``with_stress``: the traffic recorded before issue 16, stress blocks too)."""
    import rclpy
    import array

    from bogie_msgs.msg import ContactForceBlock, FatigueState, ForceBlock, StressBlock
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from bogie_recording.recorder_node import RecorderNode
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
    contact = ContactForceBlock(source_name="/dynamics_node", run_id="soak", sample_period_s=1e-4, n_samples=1000,
                                channel_names=["contact_w1", "contact_w2", "contact_w3", "contact_w4"], speed_m_s=22.2)
    contact_noise = np.rint(noise[: 4000 * 64]).astype(np.float32)
    n_hot = 50
    stress = StressBlock(run_id="soak", source_name="/dynamics_node", source_run_id="soak", sample_period_s=1e-4,
                         n_samples=1000, element_ids=list(range(1, n_hot + 1)),
                         points_joined="\n".join(["centroid"] * n_hot),
                         labels_joined="\n".join(f"hotspot {i}" for i in range(n_hot)), measure="signed_von_mises")
    stress_noise = rng.normal(0, 40e6, n_hot * 1000 * 8)
    state = FatigueState(element_ids=list(range(1, n_hot + 1)), points_joined="\n".join(["centroid"] * n_hot),
                         labels_joined="\n".join(f"hotspot {i} weld toe" for i in range(n_hot)),
                         sn_curve="Shigley estimate",
                         mean_stress_model="goodman", critical_damage=1.0)
    for field in ("damage_closed", "damage_with_residue", "cycles_counted", "max_range_pa", "damage_rate_per_km",
                  "damage_rate_per_hour", "remaining_life_km", "remaining_life_hours"):
        setattr(state, field, rng.random(n_hot).tolist())
    diag = DiagnosticArray(status=[DiagnosticStatus(name="fatigue_node: fatigue damage", message="OK", values=[
        KeyValue(key=f"key_{i}", value=str(i)) for i in range(15)])])
    recorder = RecorderNode(context=context, parameter_overrides=[
        Parameter("output_dir", value=str(work)), Parameter("bag_name", value=f"soak_{split_size_bytes}"),
        Parameter("topics", value=["/bogie/forces", "/bogie/contact_forces", "/bogie/fatigue_state", "/diagnostics"]
                  + (["/bogie/stress"] if with_stress else [])),
        Parameter("split_size_bytes", value=split_size_bytes),
        Parameter("max_total_bytes", value=4 * split_size_bytes if split_size_bytes else 0),
        Parameter("discovery_period_s", value=0.1)])
    peer = rclpy.create_node("soak_peer", context=context)
    pubs = {"/bogie/forces": peer.create_publisher(ForceBlock, "/bogie/forces", BLOCK_QOS),
            "/bogie/contact_forces": peer.create_publisher(ContactForceBlock, "/bogie/contact_forces", BLOCK_QOS),
            "/bogie/fatigue_state": peer.create_publisher(FatigueState, "/bogie/fatigue_state", STATE_QOS),
            "/diagnostics": peer.create_publisher(DiagnosticArray, "/diagnostics", 10)}
    if with_stress:
        pubs["/bogie/stress"] = peer.create_publisher(StressBlock, "/bogie/stress", BLOCK_QOS)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(recorder)
    executor.add_node(peer)
    assert spin_until(executor, lambda: all(p.get_subscription_count() for p in pubs.values()), 30.0)
    block_topics = ["/bogie/forces", "/bogie/contact_forces"] + (["/bogie/stress"] if with_stress else [])
    blocks = int(hours * 36000)
    every = max(1, blocks // 20)    # 20 samples of the resident memory
    samples, written = [], 0
    try:
        for k in range(blocks):
            force.sequence = k
            start = (k * 6007) % (len(noise) - 6000)
            force.data_n = array.array("d", noise[start:start + 6000].tobytes())
            pubs["/bogie/forces"].publish(force)
            contact.sequence = k
            start = (k * 4001) % (len(contact_noise) - 4000)
            contact.data_n = array.array("f", contact_noise[start:start + 4000].tobytes())
            pubs["/bogie/contact_forces"].publish(contact)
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
    parser.add_argument("--skip-soak", action="store_true", help="the volume and its choices only")
    args = parser.parse_args(argv)
    sim_s = args.sim_s or (20.0 if args.quick else 60.0)
    hours = args.soak_h or (0.25 if args.quick else 1.0)
    before_h = args.before_h or (0.05 if args.quick else 0.2)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    work = Path(tempfile.mkdtemp(prefix="bench_recording_"))
    try:
        live_bag = volume(work / "volume", sim_s)
        compression_settings(live_bag, sim_s)
        contact_encodings(sim_s)
        if args.skip_soak:
            return 0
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
