"""Benchmark: streaming rainflow + Miner damage throughput, against pyLife, fatpack, rainflow.

Workload (issue 3): 10,000 hotspots x 100,000 samples; hotspot stress = six suspension-force
histories times random unit-stress factors [Pa/N] per hotspot (the stress node's
superposition).  Two force sets:

* simulated: the project's own vehicle-track model (bogie_dynamics, Table 8.2 vehicle,
  FRA class 4 random track at 80 km/h, its native 10 kHz), leading bogie's two primary and
  the secondary spring forces, left rail seed 1 and right rail seed 2;
* rough: band-limited noise (2nd-order Butterworth 0.5-30 Hz on a preload) sampled at 1 kHz,
  six times more turning points per sample: a stress test of the counting loop.

Our StreamingRainflow (one channel per hotspot, damage model attached) is pushed blocks of
100 and 1,000 samples; block generation is not timed. The model (``model()``) continues the S-N
curve below the endurance limit (Haibach), so every cycle costs its damage; the fatigue node's
default model (infinite life below Se, whose cycles skip the damage passes) is timed beside it.
The peers count the same signals one hotspot at a time over the whole history (their fastest
mode): pyLife's FourPointDetector (its C extension), fatpack (numpy), the PyPI rainflow package
(pure Python); pyLife is also run as a streaming counter (one detector per hotspot, fed the
same blocks), the job the fatigue node does.  They are timed on a subset of hotspots and the rate is extrapolated per
hotspot-sample (it is per-hotspot work, linear in the samples).  Their damage, computed
with the same fatigue model from their cycles (residue as half cycles), is compared with
ours.  Ours runs on 1 thread and on every core (``--threads``; the shards of hotspots
on threads, bit-identical damage, checked here): the scaling is printed.  The peers run
on one core. The stress and the peers' products use one BLAS thread (``blas_one_thread``:
OpenBLAS's idle workers would otherwise spin on the second core through the timed pushes).

The machine may be shared: figures are noisy; the load average is printed. ``--repeats N``
times every configuration of ours N times, 1 thread and every core in turn, and keeps the
best of each (a shared VM's per-core speed swings between runs).

    python bench/bench_fatigue.py            # full workload (a few minutes)
    python bench/bench_fatigue.py --quick    # 1,000 hotspots x 20,000 samples
    python bench/bench_fatigue.py --quick --hotspots 2000   # issue 17's rough load: 2,000 x 20,000
    python bench/bench_fatigue.py --quick --hotspots 2000 --workload rough --repeats 3   # that load alone, best of 3
    python bench/bench_fatigue.py --quick --hotspots 2000 --workload rough --repeats 3 --before 16c5fde

``--before COMMIT`` also times StreamingRainflow as it was at COMMIT (bogie_fatigue and
bogie_common of that commit, ``code_at.package_at``) in the same turns as today's, 1 thread
and every core, blocks of 100 and 1,000, and checks that its damage is today's bit for bit.
"""
import argparse
import importlib
import os
import subprocess
import sys
import threading
import time

import blas_one_thread  # noqa: F401  (before numpy)
import numpy as np
from bogie_common.channel_threads import machine_threads
from scipy import signal

from bogie_common.stream_integrity import BlockId
from bogie_fatigue import _kernel, damage, mean_stress, model_config, sn
from bogie_fatigue.monitor import FatigueMonitor, Hotspots
from bogie_fatigue.rainflow import StreamingRainflow

FS_ROUGH_HZ = 1000.0
TARGET_RATE = 2e8
TARGET_VS_PYLIFE = 10.0
TARGET_SCALING_2_THREADS = 1.7


def rough_forces(n_samples, rng):
    """Six suspension forces [N]: preload + band-limited random load at 1 kHz."""
    b, a = signal.butter(2, [0.5, 30.0], btype="band", fs=FS_ROUGH_HZ)
    white = rng.standard_normal((n_samples + 4000, 6))
    return 60e3 + 25e3 * signal.lfilter(b, a, white, axis=0)[4000:] / 0.17


def simulated_forces(n_samples):
    """Leading-bogie spring forces [N] from bogie_dynamics on FRA class 4 track, 80 km/h."""
    import bogie_dynamics as bd
    sides = []
    for seed in (1, 2):
        r = bd.simulate(None, duration=n_samples * 1e-4 + 1e-9, speed=80 / 3.6,
                        irregularities=[{"type": "random", "spectrum": "fra4", "seed": seed}])
        p, q = np.asarray(r.primary_force), np.asarray(r.secondary_force)
        sides.append(np.column_stack([p[:n_samples, 0], p[:n_samples, 1], q[:n_samples, 0]]))
    return np.hstack(sides)


def model():
    """Thesis steel, Shigley estimate at 99 %, Goodman; Haibach below Se so every cycle counts."""
    return damage.FatigueModel(sn.shigley_estimate(490e6, reliability=0.99, continuation="haibach"),
                               mean_stress.MeanStressCorrection("goodman", sut=490e6))


def streaming_rainflow_at(commit):
    """``StreamingRainflow`` of bogie_fatigue at ``commit``, with bogie_common of that commit
    (its absolute imports of bogie_common are pointed at the old copy while it is imported)."""
    from code_at import package_at
    common = package_at(commit, "ros_ws/src/bogie_common", "bogie_common")
    threads_module = importlib.import_module(f"{common.__name__}.channel_threads")
    saved = {k: sys.modules[k] for k in ("bogie_common", "bogie_common.channel_threads")}
    sys.modules.update({"bogie_common": common, "bogie_common.channel_threads": threads_module})
    try:
        fatigue = package_at(commit, "ros_ws/src/bogie_fatigue", "bogie_fatigue")
        return importlib.import_module(f"{fatigue.__name__}.rainflow").StreamingRainflow
    finally:
        sys.modules.update(saved)


def ours(forces, unit, block, fm, threads, dtype=np.float64, counter_class=StreamingRainflow):
    """Push the stress in blocks; returns (seconds in push, counter).

    The stress is generated in chunks of 1,000 rows whatever the block size (BLAS results
    depend in the last bit on the matrix shape), so every run counts the same numbers;
    ``dtype`` float32: the stress rounded to float32 (off the clock) and pushed as such.
    """
    counter = counter_class(unit.shape[1], model=fm, threads=threads)
    busy = 0.0
    for part in stress_blocks(forces, unit, block, dtype):
        t = time.perf_counter()
        counter.push(part)
        busy += time.perf_counter() - t
    return busy, counter


def stress_blocks(forces, unit, block, dtype=np.float64):
    """The hotspots' stress [Pa] in blocks of ``block`` rows, generated 1,000 rows at a time
    (see ``ours``)."""
    for c0 in range(0, forces.shape[0], 1000):
        stress = (forces[c0:c0 + 1000] @ unit).astype(dtype, copy=False)
        for r0 in range(0, stress.shape[0], block):
            yield stress[r0:r0 + block]


class KernelClock:
    """CPU time spent inside the compiled kernel of a push (it holds no GIL once called), per
    thread: wraps ``_kernel.count_block`` (the module attribute every thread of a push calls)
    while the ``with`` block runs; ``by_kernel``: the same CPU by the call's phases, all threads
    ("scan", "count": a push with a ``check`` runs them in two calls; "scan+count": one). The
    time of a call includes numba's dispatch of its arguments (which holds the GIL).
    ``calls`` counts the wrapped calls and ``clock_s`` is the CPU cost of one reading of the
    clock (a system call on some VMs): each call's two readings put about one reading's cost
    inside and one outside."""

    KERNELS = ("count_block",)
    PHASES = {_kernel.SCAN: "scan", _kernel.COUNT: "count", _kernel.SCAN | _kernel.COUNT: "scan+count"}

    def __enter__(self):
        self.seconds, self.calls, self.by_kernel = {}, 0, dict.fromkeys(self.PHASES.values(), 0.0)
        t = time.thread_time()
        for _ in range(1000):
            time.thread_time()
        self.clock_s = (time.thread_time() - t) / 1000
        self._saved = {name: getattr(_kernel, name) for name in self.KERNELS}
        for name, fn in self._saved.items():
            setattr(_kernel, name, self._timed(fn))
        return self

    def _timed(self, fn):
        def timed(*args):
            t = time.thread_time()
            out = fn(*args)
            dt = time.thread_time() - t
            key = threading.get_ident()
            self.seconds[key] = self.seconds.get(key, 0.0) + dt
            self.by_kernel[self.PHASES[args[0]]] += dt
            self.calls += 1
            return out
        return timed

    def __exit__(self, *exc):
        for name, fn in self._saved.items():
            setattr(_kernel, name, fn)


def serial_fraction(forces, unit, block, fm, through_monitor):
    """Serial fraction s of a push on one thread: the CPU time outside the GIL-free kernels
    (Python, numpy, buffer growth, argument passing: what one thread does while the others
    wait) over all the push's CPU time, and the bound on the speed-up it leaves with 2
    threads, 1 / (s + (1 - s) / 2). ``through_monitor``: through ``FatigueMonitor.accept``,
    the fatigue node's and ``bogie life``'s path (block checks, sequence; the hotspot set is
    passed as the node passes a block whose names it recognised: the running set itself)."""
    n_hot = unit.shape[1]
    hotspots = Hotspots.of(list(range(n_hot)), [f"p{j}" for j in range(n_hot)], [""] * n_hot)   # as the node
    monitor = FatigueMonitor(fm, threads=1)
    counter = StreamingRainflow(n_hot, model=fm, threads=1)
    cpu, seq = 0.0, 0
    with KernelClock() as clock:
        for part in stress_blocks(forces, unit, block):
            t = time.thread_time()
            if through_monitor:
                monitor.accept(BlockId("bench", "run", seq), hotspots, part, part.shape[0], 1e-3)
            else:
                counter.push(part)
            cpu += time.thread_time() - t
            seq += 1
    kernels = sum(clock.seconds.values()) - clock.calls * clock.clock_s
    outside = cpu - sum(clock.seconds.values()) - clock.calls * clock.clock_s
    s = max(0.0, outside / (outside + kernels))
    return s, 1.0 / (s + (1.0 - s) / 2.0)


def phase_cpu(forces, unit, block, fm):
    """Where one thread's CPU goes in a push, in ns per hotspot-sample (thread_time), the
    phases apart (pushes with a ``check``, which run the scan and the counting in two calls):
    the scan (``scan_reversals``: reversals listed as events, values checked), the counting
    of the events (``serve_events`` of a counter without a model), the damage of the closed
    cycles (``serve_events`` with the model less without: buffering the cycles, S-N, mean
    stress, exp/log, compensated sums) and the rest (Python, outside the kernels: that of a
    push in two calls); also the events and closed cycles per sample, and the counting's cost
    per event and the damage's per closed cycle."""
    n_hot = unit.shape[1]
    out = {}
    for label, model in (("with model", fm), ("without", None)):
        counter = StreamingRainflow(n_hot, model=model, threads=1)
        cpu, events = 0.0, 0
        with KernelClock() as clock:
            for part in stress_blocks(forces, unit, block):
                t = time.thread_time()
                counter.push(part, check=lambda peak: None)
                cpu += time.thread_time() - t
                events += int(counter._nev.sum())
        out[label] = cpu, dict(clock.by_kernel), events, counter.cycles_counted.sum()
    samples = n_hot * forces.shape[0]
    cpu, kernels, events, cycles = out["with model"]
    count_only = out["without"][1]["count"]
    damage_s = kernels["count"] - count_only
    phases = {"scan": kernels["scan"], "count": count_only, "damage": damage_s,
              "outside": cpu - sum(kernels.values())}
    return ({k: 1e9 * v / samples for k, v in phases.items()}, events / samples, cycles / samples,
            1e9 * count_only / events, 1e9 * damage_s / cycles)


def thread_breakdown(forces, unit, block, fm, threads):
    """Where the wall time of ``threads``-thread pushes goes: (wall, the calling thread's CPU
    in and outside the kernels, the other threads' kernel CPU, the share of the wall that no
    thread's CPU accounts for). That share is waiting (hand-overs, a worker waiting for a
    core); if it is small and the scaling still poor, the kernels themselves run slower side
    by side (shared caches, memory)."""
    counter = StreamingRainflow(unit.shape[1], model=fm, threads=threads)
    wall = cpu = 0.0
    with KernelClock() as clock:
        for part in stress_blocks(forces, unit, block):
            t, p = time.thread_time(), time.perf_counter()
            counter.push(part)
            cpu += time.thread_time() - t
            wall += time.perf_counter() - p
    me = threading.get_ident()
    main_kernels = clock.seconds.get(me, 0.0)
    others = [v for k, v in clock.seconds.items() if k != me]
    busiest = max([cpu] + others)
    return wall, main_kernels, cpu - main_kernels, sum(others), max(0.0, 1.0 - busiest / wall)


def damage_from_pairs(fm, a, b, count):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return fm.cycle_damage(np.abs(a - b), 0.5 * (a + b), count).sum()


def peer_pylife(x, fm):
    from pylife.stress.rainflow import FourPointDetector, LoopValueRecorder
    det = FourPointDetector(recorder=LoopValueRecorder()).process(x)
    res = det.residuals
    return (damage_from_pairs(fm, det.recorder.values_from, det.recorder.values_to, 1.0)
            + damage_from_pairs(fm, res[:-1], res[1:], 0.5))


def peer_pylife_blocks(block):
    """pyLife used as a streaming counter: one detector per hotspot fed block by block."""
    def run(x, fm):
        from pylife.stress.rainflow import FourPointDetector, LoopValueRecorder
        det = FourPointDetector(recorder=LoopValueRecorder())
        for r0 in range(0, x.size, block):
            det.process(x[r0:r0 + block])
        res = det.residuals
        return (damage_from_pairs(fm, det.recorder.values_from, det.recorder.values_to, 1.0)
                + damage_from_pairs(fm, res[:-1], res[1:], 0.5))
    return run


def peer_fatpack(x, fm):
    import fatpack
    rev, _ = fatpack.find_reversals(x, k=2 ** 16)
    cycles, res = fatpack.find_rainflow_cycles(rev)
    return damage_from_pairs(fm, cycles[:, 0], cycles[:, 1], 1.0) + damage_from_pairs(fm, res[:-1], res[1:], 0.5)


def peer_rainflow(x, fm):
    import rainflow
    rows = np.array([c[:3] for c in rainflow.extract_cycles(x)], dtype=float)
    return fm.damage(rows)


def warm_up(fm, counter_class=StreamingRainflow):
    for threads in (1, 2):
        c = counter_class(2000, model=fm, threads=threads)
        c.push(np.random.default_rng(0).standard_normal((200, 2000)) * 1e8)


def run_workload(title, forces, n_hot, n_peer, fm, rng, threads, repeats, before=None):
    """Time ours (1 thread and ``threads``, best of ``repeats``; ``before``: (commit, its
    StreamingRainflow) in the same turns) and the peers on one force set; print the table."""
    n_samp = forces.shape[0]
    unit = rng.uniform(-1.0, 1.0, (6, n_hot)) * 300e6 / (6 * np.abs(forces).max())     # Pa per N
    load0 = os.getloadavg()[0]
    rows = []
    rate = {}
    counters = {}
    for block in (100, 1000):
        for _ in range(repeats):
            for t in sorted({1, threads}):      # in turn, so that both see the same machine
                busy, counters[block, t] = ours(forces, unit, block, fm, t)
                rate[block, t] = max(rate.get((block, t), 0.0), n_hot * n_samp / busy)
                if before:
                    busy, counters["before", block, t] = ours(forces, unit, block, fm, t, counter_class=before[1])
                    rate["before", block, t] = max(rate.get(("before", block, t), 0.0), n_hot * n_samp / busy)
        for t in sorted({1, threads}):
            rows.append((f"bogie_fatigue StreamingRainflow, {t} thr.", f"{block}", rate[block, t], n_hot, None))
            if before:
                rows.append((f"  same at {before[0]}, {t} thr.", f"{block}", rate["before", block, t], n_hot, None))
    ref = counters[1000, 1]
    for key, counter in counters.items():
        assert np.array_equal(counter.damage_with_residue, ref.damage_with_residue), f"{key} changed the damage"
    for _ in range(repeats):
        busy, single = ours(forces, unit, 1000, fm, threads, np.float32)
        rate["float32"] = max(rate.get("float32", 0.0), n_hot * n_samp / busy)
    rows.append((f"  same, float32 stress, {threads} thr.", "1000", rate["float32"], n_hot,
                 float(np.max(np.abs(single.damage_with_residue / ref.damage_with_residue - 1)))))
    node_model = model_config.build_model({})     # the fatigue node's default: infinite life below Se
    for _ in range(repeats):
        for t in sorted({1, threads}):
            busy, _counter = ours(forces, unit, 1000, node_model, t)
            rate["node model", t] = max(rate.get(("node model", t), 0.0), n_hot * n_samp / busy)
    for t in sorted({1, threads}):
        rows.append((f"  same, the node's default model, {t} thr.", "1000", rate["node model", t], n_hot, None))
    peer_ids = rng.choice(n_hot, size=n_peer, replace=False)
    hist = np.vstack([(forces[c0:c0 + 1000] @ unit)[:, peer_ids] for c0 in range(0, n_samp, 1000)])
    columns = [np.ascontiguousarray(hist[:, j]) for j in range(n_peer)]   # each peer's input, off the clock
    peers = (("pyLife FourPointDetector", peer_pylife, n_peer, "whole history"),
             ("pyLife FourPointDetector, streaming", peer_pylife_blocks(1000), n_peer, "1000"),
             ("pyLife FourPointDetector, streaming", peer_pylife_blocks(100), max(1, n_peer // 4), "100"),
             ("fatpack (k=2^16 bins)", peer_fatpack, n_peer, "whole history"),
             ("rainflow (PyPI)", peer_rainflow, max(1, n_peer // 5), "whole history"))
    for name, fn, k, how in peers:
        fn(hist[:2000, 0].copy(), fm)                            # import / first-call cost off the clock
        t = time.perf_counter()
        d = np.array([fn(columns[j], fm) for j in range(k)])
        rate[name, how] = k * n_samp / (time.perf_counter() - t)
        ours_d = ref.damage_with_residue[peer_ids[:k]]
        rows.append((name, how, rate[name, how], k, float(np.max(np.abs(d - ours_d) / ours_d))))
    pylife_rate = rate["pyLife FourPointDetector", "whole history"]     # its fastest mode
    load1 = os.getloadavg()[0]
    turning = np.mean(np.diff(np.sign(np.diff(hist, axis=0)), axis=0) != 0)
    print(f"\n## {title}: {n_hot} hotspots x {n_samp} samples")
    print(f"signal: {turning:.3f} turning points per sample, {ref.cycles_counted.mean() / n_samp:.4f} closed "
          f"cycles per sample; residue max {ref.residue_lengths().max()} points; "
          f"damage min/max {ref.damage_with_residue.min():.2e}/{ref.damage_with_residue.max():.2e}")
    print(f"load average {load0:.2f} -> {load1:.2f} on {os.cpu_count()} cores (shared machine: noisy figures); "
          f"ours: best of {repeats}\n")
    print(f"| {'method':40s} | {'block':>13s} | {'hotspot-samples/s':>17s} | {'vs pyLife':>9s} | "
          f"{'damage rel. diff':>16s} | {'timed on':>9s} |")
    print(f"|{'-' * 42}|{'-' * 15}|{'-' * 19}|{'-' * 11}|{'-' * 18}|{'-' * 11}|")
    for name, block, r, k, diff in rows:
        diff_text = ("other model" if "default model" in name else "reference") if diff is None else f"{diff:.1e}"
        print(f"| {name:40s} | {block:>13s} | {r:17.3e} | {r / pylife_rate:9.2f} | {diff_text:>16s} | "
              f"{k:>6d} hs |")
    mem = ref.memory_bytes() / n_hot
    print(f"\nmemory per hotspot: {mem:.0f} bytes of counting state incl. residue storage "
          f"({8 * ref.residue_lengths().mean():.0f} bytes of residue in use on average), plus "
          f"{counters[100, 1].scratch_bytes() / n_hot:.0f} / {ref.scratch_bytes() / n_hot:.0f} bytes of working "
          f"memory for blocks of 100 / 1000 samples (1 thread)")
    print(f"damage bit-identical on 1 and {threads} threads, blocks of 100 and 1000: yes"
          + (f" (and to {before[0]}'s)" if before else ""))
    print(f"the node's default model ({node_model.sn.description}; Goodman): cycles below the endurance limit "
          f"add no damage and skip the damage passes; "
          f"{rate['node model', threads] / rate[1000, threads]:.2f}x the benchmark model's rate on {threads} threads")
    print(f"float32 stress (blocks of 1000, {threads} threads): {rate['float32'] / rate[1000, threads]:.2f}x the "
          f"float64 rate; its damage differs from float64's by the rounding of the stress to float32 (the column); "
          f"the kernel counts float32 as the float64 of the same values, bit for bit (tested)")
    for block in (100, 1000):
        for path, through_monitor in (("StreamingRainflow.push", False), ("FatigueMonitor.accept", True)):
            s, bound = min(serial_fraction(forces, unit, block, fm, through_monitor) for _ in range(repeats))
            print(f"blocks of {block}, {path}: serial fraction s = {100 * s:.2f} % of one thread's CPU outside the "
                  f"GIL-free kernels (best of {repeats}): 2 threads at most {bound:.2f}x")
    for block in (100, 1000):
        ns, ev, cyc, per_event, per_cycle = min((phase_cpu(forces, unit, block, fm) for _ in range(repeats)),
                                                key=lambda p: sum(p[0].values()))
        print(f"blocks of {block}, one thread's CPU per hotspot-sample (best of {repeats}): "
              + ", ".join(f"{k} {v:.2f} ns" for k, v in ns.items())
              + f" (total {sum(ns.values()):.2f} ns); {ev:.3f} events and {cyc:.4f} closed cycles per sample: "
              f"counting {per_event:.1f} ns per event, damage {per_cycle:.1f} ns per closed cycle; "
              f"load {os.getloadavg()[0]:.2f}")
    if threads > 1:
        for block in (100, 1000):
            wall, kern, outside, others, waiting = thread_breakdown(forces, unit, block, fm, threads)
            print(f"blocks of {block}, {threads} threads: wall {wall:.3f} s; calling thread CPU {kern:.3f} s in the "
                  f"kernels + {outside:.3f} s outside; other threads {others:.3f} s in the kernels; "
                  f"{100 * waiting:.0f} % of the wall not covered by the busiest thread's CPU (waiting); "
                  f"load {os.getloadavg()[0]:.2f}")
    for block in (100, 1000):
        if before:
            print(f"blocks of {block}: today / {before[0]}: 1 thread {rate[block, 1] / rate['before', block, 1]:.2f}x, "
                  f"{threads} threads {rate[block, threads] / rate['before', block, threads]:.2f}x; {before[0]}'s "
                  f"1 -> {threads} threads {rate['before', block, threads] / rate['before', block, 1]:.2f}x")
    for block in (100, 1000):
        best = rate[block, threads]
        scaling = best / rate[block, 1]
        print(f"blocks of {block}: 1 -> {threads} threads {scaling:.2f}x"
              + (f" (target >= {TARGET_SCALING_2_THREADS}x: "
                 f"{'met' if scaling >= TARGET_SCALING_2_THREADS else 'NOT met'})" if threads == 2 else "")
              + f"; {best:.2e} hotspot-samples/s on {threads} threads (target >= {TARGET_RATE:.0e}: "
              f"{'met' if best >= TARGET_RATE else 'NOT met'}), {best / pylife_rate:.1f}x pyLife on whole histories, "
              f"{best / rate['pyLife FourPointDetector, streaming', str(block)]:.1f}x pyLife streaming the same "
              f"blocks (target >= {TARGET_VS_PYLIFE:g}x)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small run: 1,000 hotspots x 20,000 samples")
    ap.add_argument("--hotspots", type=int, help="number of hotspots (default 10,000; quick 1,000)")
    ap.add_argument("--samples", type=int, help="samples per hotspot (default 100,000; quick 20,000)")
    ap.add_argument("--peer-hotspots", type=int, help="hotspots timed per peer (default 20; quick 4)")
    ap.add_argument("--threads", type=int, default=machine_threads(),
                    help="threads of the multi-threaded runs (default: every core)")
    ap.add_argument("--workload", choices=("both", "simulated", "rough"), default="both",
                    help="force sets to run (rough: issue 17's load)")
    ap.add_argument("--repeats", type=int, default=1, help="runs of each configuration of ours; the best is kept")
    ap.add_argument("--before", metavar="COMMIT", help="also time StreamingRainflow at COMMIT, in the same turns")
    args = ap.parse_args()
    n_hot = args.hotspots or (1000 if args.quick else 10_000)
    n_samp = args.samples or (20_000 if args.quick else 100_000)
    n_peer = args.peer_hotspots or (4 if args.quick else 20)
    rng = np.random.default_rng(42)
    fm = model()
    warm_up(fm)
    before = None
    if args.before:
        try:
            before = (args.before, streaming_rainflow_at(args.before))
            warm_up(fm, before[1])      # (its kernels compiled here: a fresh copy has no numba cache)
        except (OSError, subprocess.CalledProcessError) as exc:
            print(f"--before {args.before}: git archive failed ({exc}); not timed")
    print(f"fatigue model: {fm.sn.description}; Goodman")
    if args.workload in ("both", "simulated"):
        run_workload("simulated forces (bogie_dynamics, FRA 4, 80 km/h, 10 kHz)", simulated_forces(n_samp), n_hot,
                     n_peer, fm, rng, args.threads, args.repeats, before)
    if args.workload in ("both", "rough"):
        run_workload("rough forces (band-limited noise, 1 kHz)", rough_forces(n_samp, rng), n_hot, n_peer, fm, rng,
                     args.threads, args.repeats, before)
    print("\nfatpack bins the signal into k intervals before counting (hysteresis filter), so its ranges, and its "
          "damage, differ slightly; pyLife and rainflow count the exact signal.")


if __name__ == "__main__":
    main()
