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

First, the stress node's work per force block on the built-in frame's 1,000 hotspots at
blocks of 100 / 150 / 200 samples (10 kHz: 10-20 ms of signal, issue 17's latency blocks), CPU
time of the process (``time.process_time``: the superposition's worker threads included; best of the
repeats): the superposition alone
on one thread and on ``--threads``, and the node's whole callback (``StressNode._on_forces``)
from the force block as the subscription hands it over (today CDR bytes, ``raw=True``; before,
the rosidl message rclpy builds from them: ``deserialize_message``) to the stress block and
envelope published (a real publisher, no subscriber); beside it the fatigue node's reading of
the stress block (today the CDR reader and a copy of the stress, before ``deserialize_message``
and a view). ``--before COMMIT`` times the stress node of that commit in the same turns.

Run: . ./env.sh && python bench/bench_stress_superposition.py [--before COMMIT] [--node-only]
"""
from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import time

import blas_one_thread  # noqa: F401  (before numpy)
import numpy as np
from bogie_common.channel_threads import MIN_ITEMS_PER_THREAD, ChannelPool, machine_threads

from bogie_stress import UnitStressTable
from bogie_stress.tensor_invariants import von_mises
from code_at import package_at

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


#: Samples per force block of the node rows (10-20 ms of signal at 10 kHz) and the hotspots.
NODE_BLOCKS = (100, 150, 200)
NODE_HOTSPOTS = 1000
NODE_PERIOD_S = 1e-4


def node_rows(threads: int, before: str | None, repeats: int) -> None:
    """The stress node's CPU per block, today's (and ``before``'s) in the same turns."""
    import rclpy
    from bogie_bringup.builtin_frame import builtin_hotspot_table
    from bogie_common.testing import next_domain_id
    from bogie_msgs.msg import ForceBlock, StressBlock
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from rclpy.serialization import deserialize_message, serialize_message

    from bogie_fatigue.fatigue_node import STRESS_BLOCK
    from bogie_recording.cdr import decoder_for
    from bogie_recording.message_definitions import full_message_definition
    from bogie_stress.stress_node import StressNode

    table_path = builtin_hotspot_table(count=NODE_HOTSPOTS, min_spacing_m=0.0)
    table = UnitStressTable.load(table_path)
    old = None
    if before:
        try:
            old = importlib.import_module(f"{package_at(before, 'ros_ws/src/bogie_stress', 'bogie_stress').__name__}"
                                          ".stress_node").StressNode
        except (OSError, ImportError, subprocess.CalledProcessError) as exc:
            print(f"--before {before}: not importable ({exc}); not timed")
    context = Context()
    rclpy.init(context=context, domain_id=next_domain_id())
    params = [Parameter("table_path", value=str(table_path)), Parameter("threads", value=threads)]
    nodes = {"now": StressNode(context=context, parameter_overrides=params)}
    if old is not None:
        nodes[f"at {before}"] = old(context=context, parameter_overrides=params)
    decode_stress = decoder_for(full_message_definition(STRESS_BLOCK), STRESS_BLOCK)
    rng = np.random.default_rng(1)
    print(f"\nThe stress node per force block, {table.n_points:,} hotspots of the built-in frame, signed von Mises, "
          f"CPU ms of the process (best of {repeats}; load average {os.getloadavg()[0]:.2f}):")
    print(f"{'samples':>7s} {'code':>14s} {'superpose 1 thr':>15s} {f'{threads} thr':>7s} {'callback':>9s} "
          f"{'fatigue read':>12s} {'ns/pt-sample':>12s}")
    try:
        for k, n in enumerate(NODE_BLOCKS):
            forces = 6e4 + rng.normal(0.0, 2e4, (n, len(table.channels)))
            # a block per call (a repeat is refused): the serialized blocks made beforehand
            blocks = []
            for sequence in range(k * (repeats + 1), (k + 1) * (repeats + 1)):
                msg = ForceBlock(source_name="/replay", run_id="bench", sequence=sequence,
                                 sample_period_s=NODE_PERIOD_S, n_samples=n, channel_names=list(table.channels),
                                 speed_m_s=20.0)
                msg.data_n = forces.ravel().tolist()
                blocks.append(serialize_message(msg))
            rows = {}
            for key, node in nodes.items():
                raw = key == "now"
                superpose = importlib.import_module(type(node).__module__.rsplit(".", 1)[0] + ".superposition")
                unit = node.table._by_component
                sent = []
                publish = node._stress_pub.publish
                node._stress_pub.publish = lambda m, publish=publish: (sent.append(m), publish(m))
                calls = {
                    "one": lambda s=superpose, u=unit: s.superpose(u, None, forces, "signed_von_mises", 1),
                    "many": lambda s=superpose, u=unit: s.superpose(u, None, forces, "signed_von_mises", threads),
                    "callback": (lambda nd=node, it=iter(blocks): nd._on_forces(next(it))) if raw else
                    (lambda nd=node, it=iter(blocks): nd._on_forces(deserialize_message(next(it), ForceBlock))),
                }
                calls["callback"]()
                stress_bytes = sent[-1] if raw else serialize_message(sent[-1])
                node._stress_pub.publish = publish
                calls["read"] = (lambda b=stress_bytes: np.array(decode_stress(b).data_pa)) if raw else \
                    (lambda b=stress_bytes: np.frombuffer(deserialize_message(b, StressBlock).data_pa))
                rows[key] = (list(calls), list(calls.values()))
            names = [k for k in rows]
            funcs = [f for k in names for f in rows[k][1]]
            best = best_times(funcs, repeats, clock=time.process_time)
            per = len(rows[names[0]][1])
            for i, key in enumerate(names):
                one, many, callback, read = best[i * per:(i + 1) * per]
                print(f"{n:7d} {key:>14s} {one * 1e3:15.3f} {many * 1e3:7.3f} {callback * 1e3:9.3f} {read * 1e3:12.3f} "
                      f"{one / (n * table.n_points) * 1e9:12.2f}")
            if len(names) == 2:
                a, b = best[per:], best[:per]
                print(f"{'':7s} {'before/now':>14s} {a[0] / b[0]:14.2f}x {a[1] / b[1]:6.2f}x {a[2] / b[2]:8.2f}x "
                      f"{a[3] / b[3]:11.2f}x")
    finally:
        for node in nodes.values():
            node.destroy_node()
        rclpy.shutdown(context=context)
    print(f"(load average now {os.getloadavg()[0]:.2f}; stress + fatigue read per block of 150: the graph's "
          f"3x at 10 kHz needs all processes together <= ~9 ms per 15 ms block on 2 cores)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=machine_threads(),
                    help="threads of the multi-threaded rows (default: every core)")
    ap.add_argument("--before", metavar="COMMIT", help="also time the stress node of COMMIT, in the same turns")
    ap.add_argument("--node-only", action="store_true", help="only the stress node's rows")
    ap.add_argument("--repeats", type=int, default=200, help="repeats of the node rows (best taken)")
    args = ap.parse_args()
    threads = args.threads
    rng = np.random.default_rng(0)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (shared machine: noisy figures)")
    node_rows(threads, args.before, args.repeats)
    if args.node_only:
        return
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
