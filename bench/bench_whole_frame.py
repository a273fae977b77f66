"""Benchmark: the whole frame (``--all-points``) counted with and without forming its stress.

Workload (issue 14, item 4): every point of the default unit-stress table (the built-in
frame: 72,448 stress points), signed von Mises, the fatigue monitor of ``bogie life`` with
a Basquin curve under which every cycle does damage (``bogie_stress.pytest_plugin``'s
DAMAGING_SN, so equal damages are not equal zeros), blocks of 100 samples of six
suspension forces at 1 kHz, one thread. Two force sets:

* ``track``: the project's vehicle-track model (bogie_dynamics, FRA class 4 random track at
  80 km/h, left rail seed 1, right rail seed 2; leading bogie's primary and secondary spring
  forces), every 10th sample of its native 10 kHz: smooth suspension loads, about 9 % of
  the point-samples are turning points;
* ``fleet``: ``bogie_bringup.fleet.synthetic.forces`` (waves and a random walk, the fleet
  benchmark's bags): about 22 % turning points, a stress test of the counting loop.

Two paths through ``FatigueMonitor.accept``, side by side in one run, in turns:

* formed (before): ``UnitStressTable.superpose`` forms each block's stress (n_samples x
  n_points), the monitor checks it and ``StreamingRainflow.push`` scans and counts it;
* fused (``bogie life`` / ``bogie fleet`` now): a ``SuperposedStress`` goes to
  ``StreamingRainflow.push_source``, whose scan superposes and finds the turning points in
  one pass per tile of points (``bogie_stress.superposed_rainflow``): the stress is never
  written to memory.

Printed: point-samples/s per core (wall clock of one thread; CPU time beside it, as the
machine may be shared), the fused / formed ratio, the target (>= 1e8 point-samples/s per
core, in CPU time) met or NOT met, the phases in CPU ns per point-sample (the fused scan,
the counting loop and damage, the formed path's superposition alone), whether the two
paths' damage, cycles and max range are bit-identical, how far the damage moves if the
stress were rounded to float32 (a measured reason not to) and whether any of the 100 most
damaged points changes rank then, and the memory: the counter's
state and scratch, the formed block, the process's peak RSS.
Force generation is not timed, nor a first short run of each path (compilation). Each
path is timed ``--repeat`` times; the best is kept (per-core speed on a shared VM swings by
up to 1.4x between runs).

    python bench/bench_whole_frame.py              # 5 s of each force set, 3 repeats (a few minutes)
    python bench/bench_whole_frame.py --quick      # 1 s of the track forces, 1 repeat
    python bench/bench_whole_frame.py --quick --before c0fbacb   # also the fused path at that commit, in turns

``--before COMMIT`` also times the fused path of bogie_stress as it was at COMMIT
(``code_at.package_at``, imported beside today's), in the same turns, and prints today's
against it and whether the two count the same bits.
"""
from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import resource
import time

import numpy as np

from bogie_bringup.fleet import synthetic
from bogie_bringup.life_cli import stress_source
from bogie_bringup.builtin_frame import builtin_hotspot_table
from bogie_bringup.frame_life import SCREENING_TOLERANCE, hotspot_mask, missed_points
from bogie_bringup.run_cli import default_config
from bogie_fatigue.model_config import build_monitor
from bogie_fatigue.rainflow import StreamingRainflow
from bogie_fatigue.monitor import Hotspots
from bogie_stress import UnitStressTable
from bogie_stress.pytest_plugin import DAMAGING_SN
from bogie_stress.superposed_rainflow import SuperposedStress
from code_at import package_at

DT_S = 1e-3
BLOCK = 100
MEASURE = "signed_von_mises"
TARGET = 1e8
SCREENING = "fused float32 screening"
TOP = 100


def load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def track_forces(n_samples: int) -> np.ndarray:
    """Leading-bogie spring forces [N] at 1 kHz: every 10th sample of bogie_dynamics' 10 kHz on
    FRA class 4 track at 80 km/h (left rail seed 1, right rail seed 2)."""
    import bogie_dynamics as bd

    sides = []
    for seed in (1, 2):
        run = bd.simulate(None, duration=n_samples * DT_S + 1e-9, speed=80 / 3.6,
                          irregularities=[{"type": "random", "spectrum": "fra4", "seed": seed}])
        p, q = np.asarray(run.primary_force)[::10], np.asarray(run.secondary_force)[::10]
        sides.append(np.column_stack([p[:n_samples, 0], p[:n_samples, 1], q[:n_samples, 0]]))
    return np.hstack(sides)


def timed(cpu_s: dict, key: str, call, *args):
    """``call(*args)``, its CPU time added to ``cpu_s[key]``."""
    started = time.process_time()
    try:
        return call(*args)
    finally:
        cpu_s[key] += time.process_time() - started


class TimedRainflow(StreamingRainflow):
    """The counter, with the CPU time of its stress sources' scans (superposition, measure
    and reversal scan, :class:`TimedSource`) and of its counting passes (the counting loop
    and damage) kept in ``cpu_s``."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.cpu_s = {"scan": 0.0, "count": 0.0}

    def _count(self, *args):
        return timed(self.cpu_s, "count", super()._count, *args)


def timed_source(source_class, **options):
    """A subclass of the stress source ``source_class`` (a SuperposedStress, today's or a
    commit's; ``options``: more of its keyword arguments) whose scans add their CPU time to
    ``cpu_s["scan"]``."""
    class TimedSource(source_class):
        def __init__(self, cpu_s, *args, **kwargs):
            super().__init__(*args, **kwargs, **options)
            self.cpu_s = cpu_s

        def scan(self, *args):
            return timed(self.cpu_s, "scan", super().scan, *args)
    return TimedSource


def count(table, forces, fused):
    """(wall s, CPU s, monitor, CPU s of the superposition alone) of every block of ``forces``
    through the monitor on one thread (the counter a :class:`TimedRainflow`); ``fused``: a
    :func:`timed_source` class (the fused path), or None (formed)."""
    monitor = build_monitor({"material.sut_pa": 490e6, "material.sy_pa": 260e6,
                             **{f"sn.{k}": v for k, v in DAMAGING_SN.items()}, "threads": 1})
    monitor.stream = TimedRainflow(table.n_points, model=monitor.model, max_residue=monitor.max_residue, threads=1)
    hotspots = Hotspots.of(table.element_ids, table.point_labels, table.labels())
    wall = cpu = superposing = 0.0
    for k, r0 in enumerate(range(0, forces.shape[0], BLOCK)):
        part = forces[r0:r0 + BLOCK]
        t0, c0 = time.perf_counter(), time.process_time()
        if fused:
            stress = fused(monitor.stream.cpu_s, table, part, MEASURE, threads=1)
        else:
            stress = table.superpose(part, MEASURE, threads=1)
            superposing += time.process_time() - c0
        monitor.accept(k, hotspots, stress, part.shape[0], DT_S, 22.2, 22.2 * r0 * DT_S)
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
    return wall, cpu, monitor, superposing


def same_counts(a, b) -> bool:
    """Whether two counters' damage, damage with residue, cycles and max range are the same bits."""
    return all(np.array_equal(getattr(a, k), getattr(b, k))
               for k in ("damage", "damage_with_residue", "cycles_counted", "max_range"))


def events_per_point_sample(stream, n_samples) -> float:
    """Turning points per point-sample: twice the closed cycles, plus the residue's points."""
    return (2 * stream.cycles_counted.sum() + stream.residue_lengths().sum()) / (stream.n_channels * n_samples)


def hotspots_of(table) -> np.ndarray:
    """Per point of ``table``: whether it is one of the built-in frame's live hotspots."""
    return hotspot_mask(table, UnitStressTable.load(builtin_hotspot_table()))


def screening_error(exact, screened, is_hotspot) -> str:
    """How the float32 screening's counts differ from the float64 ones over the frame: the
    largest relative change of damage (with residue) over all points and over those with at
    least a tenth of the worst live hotspot's damage (where the missed flag is decided), the
    points whose cycle counts differ, how many of the TOP most damaged points change rank, and
    the points the hotspot selection missed (``frame_life.missed_points``) in float64 against
    the float32 ones with the screening margin (missed, and undecided within it)."""
    a, b = exact.damage_with_residue, screened.damage_with_residue
    hit = a > 0
    change = np.abs(b[hit] - a[hit]) / a[hit]
    near = a[hit] >= a[is_hotspot].max() / 10
    top_a, top_b = np.argsort(-a, kind="stable")[:TOP], np.argsort(-b, kind="stable")[:TOP]
    moved = int(np.count_nonzero(top_a != top_b))
    cycles = int(np.count_nonzero(exact.cycles_counted != screened.cycles_counted))
    missed = missed_points(a, is_hotspot)
    flagged = missed_points(b, is_hotspot, SCREENING_TOLERANCE)
    undecided = missed_points(b, is_hotspot, SCREENING_TOLERANCE, undecided=True)
    covered = "all of them" if np.isin(missed, np.concatenate([flagged, undecided])).all() else "NOT all of them"
    return (f"float32 screening against float64: damage moves by up to {change.max(initial=0.0):.2e} relative "
            f"over the {hit.sum()} points with damage, {change[near].max(initial=0.0):.2e} over the {near.sum()} with "
            f"at least a tenth of the worst live hotspot's; {cycles} points count other cycles; {moved} of the {TOP} "
            f"most damaged points change rank; missed by the {int(is_hotspot.sum())} hotspots: {missed.size} in "
            f"float64; in float32 with the margin {SCREENING_TOLERANCE:.0e}: {flagged.size} missed + "
            f"{undecided.size} undecided, {covered}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="1 s of the track forces, 1 repeat")
    parser.add_argument("--seconds", type=float, help="forces per set [s] (default 5; --quick 1)")
    parser.add_argument("--repeat", type=int, help="timings per path, the best kept (default 3; --quick 1)")
    parser.add_argument("--forces", choices=("track", "fleet", "both"), help="force sets (default both; --quick track)")
    parser.add_argument("--table", help="unit-stress table (npz; default: the built-in frame's, built if needed)")
    parser.add_argument("--before", metavar="COMMIT", help="also time the fused path of bogie_stress at COMMIT")
    args = parser.parse_args()
    paths = {"formed (superpose, then push)": None, "fused (push_source)": timed_source(SuperposedStress),
             SCREENING: timed_source(SuperposedStress, precision="float32")}
    if args.before:
        try:
            before = package_at(args.before, "ros_ws/src/bogie_stress", "bogie_stress")
            paths[f"fused at {args.before}"] = timed_source(
                importlib.import_module(f"{before.__name__}.superposed_rainflow").SuperposedStress)
        except (OSError, subprocess.CalledProcessError) as exc:
            print(f"--before {args.before}: git archive failed ({exc}); not timed")
    seconds = args.seconds or (1.0 if args.quick else 5.0)
    repeat = args.repeat or (1 if args.quick else 3)
    sets = {"both": ("track", "fleet"), "track": ("track",), "fleet": ("fleet",)}[args.forces or
                                                                                  ("track" if args.quick else "both")]
    path = args.table or stress_source(default_config(), all_points=True)[0]
    table = UnitStressTable.load(path)
    n = int(round(seconds / DT_S))
    print(f"bench_whole_frame: {table.n_points} points of {path}, {MEASURE}, {seconds:g} s at {1 / DT_S:g} Hz "
          f"in blocks of {BLOCK}, 1 thread, best of {repeat}; {os.cpu_count()} cores; {load()}", flush=True)
    for name in sets:
        forces = track_forces(n) if name == "track" else synthetic.forces(n, DT_S, seed=0)
        best = {}
        for path in paths.values():          # untimed: a cold numba cache compiles here
            count(table, forces[:2 * BLOCK], path)
        for _ in range(repeat):
            for name_, path in paths.items():      # in turns: a change of load hits every path
                wall, cpu, monitor, superposing = count(table, forces, path)
                if name_ not in best or wall < best[name_][0]:
                    best[name_] = (wall, cpu, monitor, superposing)
        rate = {k: table.n_points * n / best[k][0] for k in best}
        cpu_rate = {k: table.n_points * n / best[k][1] for k in best}
        formed_key, fused_key, screening_key, *before_key = paths
        formed, fused, screened = (best[k][2].stream for k in (formed_key, fused_key, screening_key))
        events = formed.cycles_counted.sum()
        print(f"\n{name} forces: {events / table.n_points:.0f} closed cycles per point; {load()}")
        for key in paths:
            print(f"  {key:<30} {rate[key]:.3g} point-samples/s per core (CPU time {cpu_rate[key]:.3g})")
        print(f"  fused / formed {rate[fused_key] / rate[formed_key]:.2f}x (CPU time "
              f"{cpu_rate[fused_key] / cpu_rate[formed_key]:.2f}x)   "
              f"fused {'met' if cpu_rate[fused_key] >= TARGET else 'NOT met'}, float32 screening "
              f"{'met' if cpu_rate[screening_key] >= TARGET else 'NOT met'} "
              f"(target >= {TARGET:g} point-samples/s per core, CPU time)")
        for key in before_key:
            scans = [best[k][2].stream.cpu_s["scan"] for k in (key, fused_key)]
            counts = "bit-identical" if same_counts(best[key][2].stream, fused) else "DIFFER"
            print(f"  fused now / {key}: {cpu_rate[fused_key] / cpu_rate[key]:.2f}x CPU time, the scan alone "
                  f"{scans[0] / scans[1]:.2f}x; counts {counts}")
        ns = 1e9 / (table.n_points * n)
        for key in (fused_key, screening_key):
            scan_s, count_s = (best[key][2].stream.cpu_s[k] for k in ("scan", "count"))
            print(f"  CPU ns per point-sample (1e8 point-samples/s is 10), {key}: scan (superposition, measure "
                  f"and reversal scan in one pass) {scan_s * ns:.2f}, counting loop and damage {count_s * ns:.2f}, "
                  f"the rest {(best[key][1] - scan_s - count_s) * ns:.2f}")
        print(f"  the formed path's superposition and measure alone {best[formed_key][3] * ns:.2f} (it also stores "
              f"the block); {events_per_point_sample(fused, n):.3f} turning points per point-sample")
        print(f"  damage, damage with residue, cycles, max range of the two float64 paths: "
              f"{'bit-identical' if same_counts(formed, fused) else 'DIFFER'}")
        print("  " + screening_error(fused, screened, hotspots_of(table)))
        print(f"  memory: counter state {fused.memory_bytes() / 1e6:.0f} MB, scratch "
              f"{fused.scratch_bytes() / 1e6:.0f} MB; a formed block {BLOCK * table.n_points * 8 / 1e6:.0f} MB "
              f"(float64), not made by the fused path; "
              f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB", flush=True)


if __name__ == "__main__":
    main()
