"""Benchmark: superposition of unit-load stress tensors and the stress measures.

Prints a table of the time per force block and the throughput (sample x point tensors
per second) of UnitStressTable.superpose for each measure (the tensor measures run the
fused kernel of bogie_stress.tensor_invariants: tensor and measure in one compiled pass),
side by side with a peer path that forms the tensors by numpy's matrix product and takes
the principal stresses from LAPACK (numpy.linalg.eigvalsh); "peer/this" is the peer's
time over the measure's. Synthetic random unit tensors (6 channels) stand in for a table;
timings are the best of several repeats. The measures run on one thread; signed von Mises
also on every core (``--threads``; the points shared out over threads, bit-identical
stresses, checked here), timed in turn with its one-thread row; the scaling is printed
against issue 17's target (>= 1.7x on 2 threads) where the block is large enough to go to
the threads (``MIN_ITEMS_PER_THREAD`` points x samples per thread). Products use one BLAS
thread (``blas_one_thread``: OpenBLAS's idle workers would otherwise spin on the second
core while the threaded row is timed). The machine may be shared: figures are noisy (the
load average is printed).

Run: . ./env.sh && python bench/bench_stress_superposition.py
"""
from __future__ import annotations

import argparse
import os
import time

import blas_one_thread  # noqa: F401  (before numpy)
import numpy as np
from bogie_common.channel_threads import MIN_ITEMS_PER_THREAD, ChannelPool, machine_threads

from bogie_stress import UnitStressTable
from bogie_stress.tensor_invariants import von_mises

CHANNELS = ["primary_front_left", "primary_rear_left", "secondary_left",
            "primary_front_right", "primary_rear_right", "secondary_right"]
#: (n_samples, n_points) per block: the stress node's 100-sample blocks and 1,000-sample
#: blocks, from a few hotspots to a screening-sized set.
CASES = [(n_samples, n_points) for n_samples in (100, 1000) for n_points in (20, 200, 1000, 2000)]
MEASURES = ("signed_von_mises", "von_mises", "max_principal", "thesis_von_mises_sum")
TARGET_SCALING_2_THREADS = 1.7


def make_table(n_points: int, rng) -> UnitStressTable:
    tensors = rng.normal(scale=1e5, size=(len(CHANNELS), n_points, 6))
    return UnitStressTable(CHANNELS, np.arange(1, n_points + 1), ["centroid"] * n_points,
                           ["CHEXA"] * n_points, ["basic"] * n_points, np.zeros((n_points, 3)),
                           tensors, [1000.0] * len(CHANNELS), {})


def best_times(functions, repeats: int, clock=time.perf_counter) -> list[float]:
    """Best time (of ``clock``) of each function over ``repeats`` rounds that run them in turn."""
    best = [float("inf")] * len(functions)
    for _ in range(repeats):
        for k, function in enumerate(functions):
            start = clock()
            function()
            best[k] = min(best[k], clock() - start)
    return best


def best_time(function, repeats: int) -> float:
    return best_times([function], repeats)[0]


def lapack_signed_von_mises(table: UnitStressTable, forces: np.ndarray) -> np.ndarray:
    """Peer: same tensors, principal stresses from numpy.linalg.eigvalsh (LAPACK dsyevd)."""
    t = table.superpose_tensors(forces)
    sx, sy, sz, txy, tyz, tzx = np.moveaxis(t, -1, 0)
    matrices = np.stack([np.stack([sx, txy, tzx], -1), np.stack([txy, sy, tyz], -1),
                         np.stack([tzx, tyz, sz], -1)], -2)
    eig = np.linalg.eigvalsh(matrices)
    sign = np.where(np.abs(eig[..., 2]) >= np.abs(eig[..., 0]), 1.0, -1.0)
    return sign * von_mises(t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=machine_threads(),
                    help="threads of the multi-threaded rows (default: every core)")
    threads = ap.parse_args().threads
    rng = np.random.default_rng(0)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (shared machine: noisy figures)")
    scaling = []
    print(f"{'samples':>7s} {'points':>6s} {'measure':26s} {'ms/block':>9s} {'Mtensor/s':>10s} "
          f"{'peer/this':>9s}")
    for n_samples, n_points in CASES:
        table = make_table(n_points, rng)
        forces = rng.normal(scale=3e4, size=(n_samples, len(CHANNELS)))
        repeats = 30 if n_samples * n_points <= 1e5 else 5
        peer = best_time(lambda: lapack_signed_von_mises(table, forces), repeats)
        np.testing.assert_allclose(table.superpose(forces, "signed_von_mises"),
                                   lapack_signed_von_mises(table, forces), rtol=1e-9, atol=1e-3)
        rows = [(m, best_time(lambda m=m: table.superpose(forces, m, threads=1), repeats))
                for m in MEASURES[1:]]
        assert np.array_equal(table.superpose(forces, threads=threads), table.superpose(forces, threads=1))
        one, many = best_times([lambda: table.superpose(forces, threads=1),
                                lambda: table.superpose(forces, threads=threads)], repeats)
        rows[:0] = [(MEASURES[0], one)]
        rows.append((f"signed_von_mises, {threads} thr.", many))
        rows.append(("signed_vm (eigvalsh peer)", peer))
        scaling.append((n_samples, n_points, one / many))
        for measure, seconds in rows:
            rate = n_samples * n_points / seconds / 1e6
            print(f"{n_samples:7d} {n_points:6d} {measure:26s} {seconds * 1e3:9.3f} {rate:10.2f} "
                  f"{peer / seconds:9.2f}")
    print(f"\nsigned von Mises, 1 -> {threads} threads (load average now {os.getloadavg()[0]:.2f}):")
    for n_samples, n_points, ratio in scaling:
        shards = len(ChannelPool(threads).shards(n_points))
        if threads < 2 or shards < 2 or n_samples * n_points < MIN_ITEMS_PER_THREAD * shards:
            verdict = "one thread by design: the block is below MIN_ITEMS_PER_THREAD points x samples per thread"
        elif threads == 2:
            verdict = (f"target >= {TARGET_SCALING_2_THREADS}x: "
                       f"{'met' if ratio >= TARGET_SCALING_2_THREADS else 'NOT met'}")
        else:
            verdict = f"the {TARGET_SCALING_2_THREADS}x target is for 2 threads"
        print(f"  {n_samples:5d} samples x {n_points:5d} points: {ratio:.2f}x ({verdict})")


if __name__ == "__main__":
    main()
