"""Benchmark: ``bogie fleet`` on dask.distributed against the serial ``bogie life`` path.

Workload (issue 14): a synthetic fleet of ``--bogies`` bogies x ``--bags`` bags x
``--seconds`` s of the six suspension forces at 1 kHz in blocks of 100 samples, written
as the recorder writes them (``bogie_bringup.fleet.synthetic``), counted with the
built-in frame model's 50 hotspots (``table_path: builtin``), signed von Mises and a
Basquin curve under which every cycle does damage (``bogie_stress.pytest_plugin``'s
DAMAGING_SN, so equal damages are not equal zeros).  Printed side by side:

* bag decoding [MB/s per core]: the project's reader (``read_messages(...,
  numpy_arrays=True)``: CDR arrays as numpy views) against mcap-ros2-support's decoder,
  on one process; MB are the bags' file bytes;
* the pipeline [x real time per core] at 50 hotspots: the serial ``bogie life`` path
  (``life_cli.feed_bag`` bag by bag, one thread) and ``bogie fleet`` on 1 and 2 worker
  processes (its figure divided by the workers), and the 1 -> 2 workers speed-up;
* the whole frame [point-samples/s per core]: every point of the default table (72,448
  stress points) through the same path on one thread, over ``--frame-seconds`` of one bag;
* the ledger against a serial one-pass count of each bogie's whole history (one
  StreamingRainflow over its bags in time order): cycles and max range exact, damage to
  1e-12 relative;
* the peak RSS of each worker process (bags are streamed block by block: it is bounded
  by the table, the counter state and one block, not by the bag's size).

Cluster start-up, each worker's warm-up (one bag counted: imports, table, compiled
kernels) and bag writing are not timed.  The 2 cores of the machine may be shared:
figures are noisy, so ``os.getloadavg()`` is printed with them.  Targets are reported
as met or not, never asserted.

    python bench/bench_fleet.py            # 4 bogies x 20 bags x 60 s (a few minutes)
    python bench/bench_fleet.py --quick    # 2 bogies x 4 bags x 20 s, 2 s of whole frame
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from bogie_bringup.builtin_frame import builtin_hotspot_table
from bogie_bringup.fleet import synthetic
from bogie_bringup.fleet.engine import make_cluster, run
from bogie_bringup.fleet.work import StressSetup
from bogie_bringup.life_cli import FORCE_TOPIC, fatigue_monitor, feed_bag, stress_source
from bogie_bringup.run_cli import default_config
from bogie_recording.bag_reader import read_messages
from bogie_fatigue.rainflow import StreamingRainflow
from bogie_stress import UnitStressTable
from bogie_stress.pytest_plugin import DAMAGING_SN

DT_S = 1e-3
BLOCK = 100
T0_NS = 1_700_000_000 * 10 ** 9
TARGETS = {"decode_mb_s": 200.0, "x_real_time": 150.0, "point_samples_s": 1e8, "speedup": 1.7}


def load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def verdict(value: float, target: float) -> str:
    return f"{'met' if value >= target else 'NOT met'} (target >= {target:g})"


def write_fleet(root: Path, bogies: int, bags: int, seconds: float) -> dict[str, list[Path]]:
    """The synthetic fleet: unit -> its bags in time order."""
    n = int(round(seconds / DT_S))
    units = {}
    for b in range(bogies):
        vehicle, bogie = f"V{b // 2 + 1}", ("leading", "trailing")[b % 2]
        paths = []
        for k in range(bags):
            path = root / f"{vehicle}_{bogie}_{k:03d}"
            synthetic.write_bag(path, synthetic.forces(n, DT_S, seed=1000 * b + k), DT_S, block_size=BLOCK,
                                start_ns=T0_NS + k * 3600 * 10 ** 9, distance0_m=22.2 * seconds * k,
                                identity={"vehicle": vehicle, "bogie": bogie})
            paths.append(path)
        units[f"{vehicle}/{bogie}"] = paths
    return units


def bag_bytes(bags) -> int:
    return sum(f.stat().st_size for bag in bags for f in Path(bag).glob("*.mcap"))


def decode_rate(bags, numpy_arrays: bool) -> float:
    """MB/s of reading and decoding every force block of ``bags`` (one process)."""
    started = time.perf_counter()
    values = 0
    for bag in bags:
        for recorded in read_messages(str(bag), topics=[FORCE_TOPIC], numpy_arrays=numpy_arrays):
            values += len(recorded.message.data_n)
    wall = time.perf_counter() - started
    assert values > 0
    return bag_bytes(bags) / 1e6 / wall


def serial_life(bags, config: Path, table) -> tuple[float, float]:
    """(seconds of signal, wall s) of ``bogie life``'s path over each bag in turn, one thread."""
    signal_s = wall = 0.0
    for bag in bags:
        monitor = fatigue_monitor(config)
        monitor.threads = 1
        started = time.perf_counter()
        feed_bag(str(bag), monitor, table, "signed_von_mises")
        wall += time.perf_counter() - started
        signal_s += monitor.elapsed_s
    return signal_s, wall


def one_pass(bags, table, model) -> StreamingRainflow:
    """A bogie's whole history in one counter: the reference of the ledger."""
    counter = StreamingRainflow(table.n_points, model=model, threads=1)
    for bag in bags:
        for recorded in read_messages(str(bag), topics=[FORCE_TOPIC], numpy_arrays=True):
            msg = recorded.message
            forces = np.asarray(msg.data_n).reshape(msg.n_samples, -1)
            counter.push(table.superpose(forces, "signed_von_mises", threads=1))
    return counter


def fleet_run(workers: int, bag_root: Path, setup: StressSetup, monitor):
    """(result, wall s, peak RSS MB per worker) of the fleet on an embedded cluster."""
    with make_cluster(workers) as client:
        client.run(_warm_up, setup, monitor, str(next(bag_root.iterdir())))   # imports, table, kernels: untimed
        started = time.perf_counter()
        result = run(client, [str(bag_root)], setup, monitor, ledger=None, curves=False)
        wall = time.perf_counter() - started
        rss = client.run(_peak_rss_mb)
    return result, wall, sorted(rss.values())


def _warm_up(setup: StressSetup, monitor, bag: str) -> None:
    """One bag counted in a worker before the clock starts (modules, table, compiled kernels)."""
    from bogie_bringup.fleet.inputs import Listed, identify
    from bogie_bringup.fleet.work import count_bag

    count_bag(identify(Listed(bag)), setup, monitor)


def _peak_rss_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def compare(result, units, table, model) -> tuple[bool, float]:
    """Whether every bogie's ledger state equals the one-pass count: (exact counts, worst
    relative damage difference)."""
    exact, worst = True, 0.0
    for unit, bags in units.items():
        ref, got = one_pass(bags, table, model), result.states[unit].counter
        exact &= bool(np.array_equal(ref.cycles_counted, got.cycles_counted)
                      and np.array_equal(ref.max_range, got.max_range))
        for a, b in ((ref.damage, got.damage), (ref.damage_with_residue, got.damage_with_residue)):
            a, b = np.asarray(a), np.asarray(b)
            assert np.all(a > 0), "the damaging S-N curve should make every hotspot's damage positive"
            worst = max(worst, float(np.max(np.abs(b - a) / np.abs(a))))
    return exact, worst


def whole_frame(bag: Path, config: Path, seconds: float) -> tuple[int, float, float]:
    """(points, point-samples/s, peak RSS MB of this process) of every point of the default
    table over the first ``seconds`` of ``bag``, on one thread."""
    import resource

    path, _points, _measure = stress_source(default_config(), all_points=True)
    table = UnitStressTable.load(path)
    cut = bag.parent / "whole_frame"
    part = synthetic.forces(int(round(seconds / DT_S)), DT_S, seed=0)
    synthetic.write_bag(cut, part, DT_S, block_size=BLOCK, start_ns=T0_NS)
    monitor = fatigue_monitor(config)
    monitor.threads = 1
    started = time.perf_counter()
    feed_bag(str(cut), monitor, table, "signed_von_mises")
    wall = time.perf_counter() - started
    samples = round(monitor.elapsed_s / DT_S)
    return table.n_points, table.n_points * samples / wall, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="2 bogies x 4 bags x 20 s, 2 s of whole frame")
    parser.add_argument("--bogies", type=int)
    parser.add_argument("--bags", type=int, help="bags per bogie")
    parser.add_argument("--seconds", type=float, help="length of each bag [s]")
    parser.add_argument("--frame-seconds", type=float, help="signal through the whole frame [s]")
    args = parser.parse_args()
    bogies = args.bogies or (2 if args.quick else 4)
    n_bags = args.bags or (4 if args.quick else 20)
    seconds = args.seconds or (20.0 if args.quick else 60.0)
    frame_seconds = args.frame_seconds or (2.0 if args.quick else 10.0)

    hotspot_path = str(builtin_hotspot_table())
    table = UnitStressTable.load(hotspot_path)
    print(f"bench_fleet: {bogies} bogies x {n_bags} bags x {seconds:g} s at {1 / DT_S:g} Hz (blocks of {BLOCK}), "
          f"{table.n_points} hotspots of the built-in frame; {os.cpu_count()} cores; {load()}", flush=True)
    with tempfile.TemporaryDirectory(prefix="bench_fleet_") as tmp:
        root = Path(tmp)
        config = root / "fleet.yaml"
        config.write_text(yaml.safe_dump({
            "stress_node": {"ros__parameters": {"table_path": hotspot_path, "measure": "signed_von_mises"}},
            "fatigue_node": {"ros__parameters": {"material": {"sut_pa": 490e6, "sy_pa": 260e6},
                                                 "sn": dict(DAMAGING_SN)}}}))
        units = write_fleet(root / "bags", bogies, n_bags, seconds)
        every_bag = [bag for bags in units.values() for bag in bags]
        total_mb = bag_bytes(every_bag) / 1e6
        print(f"fleet written: {len(every_bag)} bags, {total_mb:.1f} MB, "
              f"{len(every_bag) * seconds / 3600:.2f} h of signal", flush=True)

        ours = decode_rate(every_bag, numpy_arrays=True)
        peer = decode_rate(every_bag[:1], numpy_arrays=False)
        print(f"\nbag decoding, one process:  bogie_recording.cdr {ours:8.1f} MB/s   mcap-ros2-support "
              f"{peer:6.1f} MB/s   ratio {ours / peer:5.1f}x   {verdict(ours, TARGETS['decode_mb_s'])}   "
              f"{load()}", flush=True)

        signal_s, wall = serial_life(every_bag, config, table)
        life_x = signal_s / wall
        print(f"serial bogie life path ({table.n_points} hotspots, 1 thread): {signal_s:.0f} s of signal in "
              f"{wall:.1f} s = {life_x:.0f}x real time per core   {verdict(life_x, TARGETS['x_real_time'])}   "
              f"{load()}", flush=True)

        monitor = fatigue_monitor(config)
        monitor.threads = 1
        setup = StressSetup(*stress_source(config))
        walls = {}
        for workers in (1, 2):
            result, walls[workers], rss = fleet_run(workers, root / "bags", setup, monitor)
            per_core = signal_s / walls[workers] / workers
            print(f"bogie fleet, {workers} worker(s): {walls[workers]:.1f} s = {signal_s / walls[workers]:.0f}x "
                  f"real time, {per_core:.0f}x per core   {verdict(per_core, TARGETS['x_real_time'])}   "
                  f"peak RSS per worker {', '.join(f'{r:.0f}' for r in rss)} MB   {load()}", flush=True)
            assert not result.errors, result.errors
        speedup = walls[1] / walls[2]
        print(f"1 -> 2 workers: {speedup:.2f}x   {verdict(speedup, TARGETS['speedup'])}")
        exact, worst = compare(result, units, table, monitor.model)
        print(f"ledger (2 workers) against a one-pass serial count of each bogie: cycles and max range "
              f"{'exact' if exact else 'DIFFER'}, damage within {worst:.1e} relative   "
              f"{'met' if exact and worst <= 1e-12 else 'NOT met'} (target exact, 1e-12)", flush=True)

        points, rate, rss = whole_frame(every_bag[0], config, frame_seconds)
        print(f"whole frame, {points} points x {frame_seconds:g} s, 1 thread: {rate:.3g} point-samples/s per core   "
              f"{verdict(rate, TARGETS['point_samples_s'])}   peak RSS {rss:.0f} MB   {load()}", flush=True)


if __name__ == "__main__":
    main()
