"""Benchmark of the vehicle-track model (bogie_dynamics): cost per step and real-time factor on
one core at the default (Table 8.2: 186 rail modes with the static correction of the modes left
out, 62 sleepers, dt = 1e-4 s) against the issue-17 target of 20x real time (<= 5 us/step),
side by side with the code before the speed work (``--before``, default the main commit
776067a: 300 modes + correction on 100 sleepers, 13.61 us/step on the idle machine), both
codes on both discretisations, timed in turns in one run; then the scaling of today's code with
modes and sleepers, a ratio against a dense implicit Newmark step (scipy LU back-substitution
of the full system with the 4 contact columns, the cost a straightforward implementation pays
per step), and memory over a 600 s simulated run (RSS from /proc and tracemalloc peak).

    .venv/bin/python bench/bench_dynamics.py            # full (a few minutes)
    .venv/bin/python bench/bench_dynamics.py --quick    # 60 s memory run, fewer sizes and turns

The code before is read from git (``git archive <commit>`` of ros_ws/src/bogie_dynamics into a
temporary directory, imported under its own name); without git history that row is left out.
Timings are process CPU time (best of the turns), pinned to one core where possible; the
machine may be shared, so the absolute figures are noisy: the ratios of one run are not.
"""
from __future__ import annotations

import argparse
import gc
import importlib
import os
import subprocess
import sys
import tarfile
import tempfile

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")    # one core: no BLAS / numba worker threads
import io  # noqa: E402 (after the thread variables)
import time  # noqa: E402 (after the thread variables)
import tracemalloc  # noqa: E402 (after the thread variables)
from pathlib import Path  # noqa: E402 (after the thread variables)

import numpy as np  # noqa: E402 (after the thread variables)

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "ros_ws/src/bogie_dynamics"
sys.path.insert(0, str(REPO / PACKAGE))

import bogie_dynamics as bd  # noqa: E402
from bogie_dynamics.track_psd import RandomProfile  # noqa: E402

SPEED = 80 / 3.6


def rss_mib() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


TARGET_REAL_TIME = 20.0   # issue 17: the converged default at >= 20x real time on one core
BEFORE_COMMIT = "776067a"  # main before issue 17 item 3's speed work
OLD_DEFAULT = {"modes": 300, "sleepers": 100, "static_correction": True}   # the default at BEFORE_COMMIT


def load_before(commit: str):
    """bogie_dynamics as it was at ``commit`` (``git archive`` into a temporary directory),
    imported beside today's as ``bogie_dynamics_before`` (its own module names, so that numba's
    compiled functions of the two codes cannot stand in for one another); returns (package,
    RandomProfile) or (None, reason)."""
    try:
        tar = subprocess.run(["git", "-C", str(REPO), "archive", commit, f"{PACKAGE}/bogie_dynamics"],
                             check=True, capture_output=True).stdout
    except (OSError, subprocess.CalledProcessError) as exc:
        return None, f"git archive {commit} failed ({exc})"
    root = Path(tempfile.mkdtemp(prefix="bench_dynamics_before_"))
    with tarfile.open(fileobj=io.BytesIO(tar)) as archive:
        archive.extractall(root, filter="data")
    (root / PACKAGE / "bogie_dynamics").rename(root / "bogie_dynamics_before")
    sys.path.insert(0, str(root))
    before = importlib.import_module("bogie_dynamics_before")
    return before, importlib.import_module("bogie_dynamics_before.track_psd").RandomProfile


def time_in_turns(sims, steps: int, turns: int) -> list[float]:
    """CPU seconds per step of each simulator, best of ``turns`` rounds that run every
    simulator in turn (so that a slow spell of a shared machine hits them all alike)."""
    for sim in sims:
        sim.advance(200)  # compile / warm up
    best = [float("inf")] * len(sims)
    for _ in range(turns):
        for i, sim in enumerate(sims):
            t = time.process_time()
            sim.advance(steps)
            best[i] = min(best[i], (time.process_time() - t) / steps)
    return best


def before_and_after(commit: str, steps: int, turns: int) -> None:
    """Today's code and the code at ``commit`` on today's default and on the old one."""
    before, profile = load_before(commit)
    today_default = bd.default_config().solver
    new = {"modes": today_default.modes, "sleepers": today_default.sleepers,
           "static_correction": today_default.static_correction}
    rows = []
    for code, package, rp in (("before", before, profile), ("today", bd, RandomProfile)):
        if package is None:
            continue
        for label, solver in (("300 modes + correction, 100 sleepers", OLD_DEFAULT),
                              (f"{new['modes']} modes + correction, {new['sleepers']} sleepers", new)):
            cfg = package.default_config().replace(solver=solver)
            rows.append((code, label, package.Simulator(cfg, SPEED, [rp("fra5", seed=1)]), solver))
    per = time_in_turns([r[2] for r in rows], steps, turns)
    dt = today_default.time_step_s
    print(f"before (code at {commit}) and today, in turns: best of {turns} x {steps} steps each")
    if before is None:
        print(f"(before left out: {profile})")
    print()
    print("| code | discretisation | us/step | real-time factor | speed-up vs before's default | Newton its/step |")
    print("|---|---|---:|---:|---:|---:|")
    ref = per[0] if before is not None else float("nan")
    for (code, label, sim, solver), t in zip(rows, per):
        its = sim.stats[3] / sim.steps if sim.stats.size > 3 else float("nan")
        tag = " (its default)" if (code == "before") == (solver is OLD_DEFAULT) else ""
        print(f"| {code} | {label}{tag} | {t * 1e6:.2f} | {dt / t:.1f} | {ref / t:.2f} | "
              f"{'' if its != its else f'{its:.2f}'} |")
    t = per[-1]
    verdict = "met" if dt / t >= TARGET_REAL_TIME else "NOT met"
    print()
    print(f"default: {t * 1e6:.2f} us/step = {dt / t:.1f}x real time; target >= {TARGET_REAL_TIME:.0f}x "
          f"(<= {dt / TARGET_REAL_TIME * 1e6:.1f} us/step): {verdict} "
          f"(load average {os.getloadavg()[0]:.2f}{'' if os.getloadavg()[0] < 0.5 else ': a loaded machine'})")
    print()


def time_per_step(cfg, steps: int, repeats: int) -> float:
    sim = bd.Simulator(cfg, SPEED, [RandomProfile("fra5", seed=1)])
    sim.advance(200)  # compile / warm up
    best = float("inf")
    for _ in range(repeats):
        t = time.process_time()
        sim.advance(steps)
        best = min(best, time.process_time() - t)
    return best / steps


def dense_step_time(cfg, repeats: int = 2000) -> float:
    """One dense implicit step: LU back-substitution of the (10 + N_m + 2 N_s) system for the
    right-hand side and the 4 moving contact columns (the factorisation itself excluded)."""
    from scipy.linalg import lu_factor, lu_solve

    n = 10 + cfg.solver.modes + 2 * cfg.solver.sleepers
    rng = np.random.default_rng(0)
    a = rng.standard_normal((n, n))
    lu = lu_factor(a @ a.T + n * np.eye(n))
    rhs = rng.standard_normal((n, 5))
    lu_solve(lu, rhs, check_finite=False)
    t = time.process_time()
    for _ in range(repeats):
        lu_solve(lu, rhs, check_finite=False)
    return (time.process_time() - t) / repeats


def memory_run(sim_seconds: float) -> list[tuple[float, float, float]]:
    """(simulated s, RSS MiB, tracemalloc current KiB) every tenth of the run."""
    cfg = bd.default_config()
    sim = bd.Simulator(cfg, SPEED, [RandomProfile("fra5", seed=2)])
    sim.advance(10)
    gc.collect()
    tracemalloc.start()
    rows = []
    chunk = 10000                      # 1 s per chunk, like the node's blocks but bigger
    total = int(sim_seconds / cfg.solver.time_step_s)
    report_every = total // 10
    done = 0
    while done < total:
        block = sim.advance(chunk)
        done += chunk
        del block
        if done % report_every == 0 or done == total:
            gc.collect()
            rows.append((sim.time_s, rss_mib(), tracemalloc.get_traced_memory()[0] / 2 ** 10))
    tracemalloc.stop()
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="60 s memory run, fewer sizes and turns")
    parser.add_argument("--before", default=BEFORE_COMMIT, help="git commit of the code to compare with")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    steps, repeats, turns = (5000, 3, 10) if args.quick else (20000, 5, 30)
    base = bd.default_config()
    dt = base.solver.time_step_s

    print(f"bogie_dynamics benchmark: {SPEED * 3.6:.0f} km/h on an FRA class 5 profile, dt = {dt:g} s, "
          f"CPU time, one core")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (shared machine: noisy figures)")
    print()
    before_and_after(args.before, 2000, turns)
    print(f"today's code, scaling (best of {repeats} x {steps} steps)")
    print()
    print("| modes | static correction | sleepers | us/step | real-time factor | dense LU step [us] "
          "| speed-up vs dense |")
    print("|---:|---|---:|---:|---:|---:|---:|")
    sizes = [(base.solver.modes, True, base.solver.sleepers), (200, False, 100), (300, True, 100),
             (100, True, 50), (400, True, 100), (800, True, 100), (300, True, 200), (400, True, 400)]
    if args.quick:
        sizes = sizes[:3] + [(400, True, 100)]
    for modes, correction, sleepers in sizes:
        cfg = base.replace(solver={"modes": modes, "sleepers": sleepers, "static_correction": correction})
        per = time_per_step(cfg, steps, repeats)
        dense = dense_step_time(cfg)
        tag = (" (default)" if cfg.solver == base.solver else
               " (default before issue 17)" if (modes, correction, sleepers) == (200, False, 100) else "")
        print(f"| {modes}{tag} | {'yes' if correction else 'no'} | {sleepers} | {per * 1e6:.2f} | {dt / per:.1f} | "
              f"{dense * 1e6:.1f} | {dense / per:.1f} |")
    print()
    seconds = 60.0 if args.quick else 600.0
    wall = time.perf_counter()
    rows = memory_run(seconds)
    wall = time.perf_counter() - wall
    print(f"memory over a {seconds:.0f} s simulated run (default model, 1 s chunks; wall {wall:.1f} s, "
          f"real-time factor {seconds / wall:.1f} including chunk handling)")
    print()
    print("| simulated [s] | RSS [MiB] | Python heap allocated since start (tracemalloc) [KiB] |")
    print("|---:|---:|---:|")
    for t, rss, traced in rows:
        print(f"| {t:.0f} | {rss:.1f} | {traced:.1f} |")
    growth = rows[-1][1] - rows[0][1]
    print()
    print(f"RSS growth from {rows[0][0]:.0f} s to {rows[-1][0]:.0f} s: {growth:+.1f} MiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
