"""Benchmark of the vehicle-track model (bogie_dynamics): cost per step and real-time factor on
one core at the default (Table 8.2: 186 rail modes with the static correction of the modes left
out, 62 sleepers, dt = 1e-4 s) against the issue-17 target of 20x real time (<= 5 us/step; aim
<= 4.4 us/step, the 15 % margin a shared VM's per-core speed swings need), and the issue's
convergence criteria for that default (sleeper-passing amplitude within 2 % and P1 of the thesis
indentation within 0.5 % of 800 modes on 100 sleepers: met / NOT met); side by side with the
code before the speed work (``--before``, default the main commits 776067a: 300 modes +
correction on 100 sleepers, 13.61 us/step on the idle machine; and d8942ca, before the second
round: today's discretisation, 5.15 us/step), every code on every code's default
discretisation, timed in turns in one run; then the scaling of today's code with modes and
sleepers, a ratio against a dense implicit Newmark step (scipy LU back-substitution of the full
system with the 4 contact columns, the cost a straightforward implementation pays per step),
and memory over a 600 s simulated run (RSS from /proc and tracemalloc peak).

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

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")    # one core: no BLAS / numba worker threads
import time  # noqa: E402 (after the thread variables)
import tracemalloc  # noqa: E402 (after the thread variables)
from pathlib import Path  # noqa: E402 (after the thread variables)

import numpy as np  # noqa: E402 (after the thread variables)

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "ros_ws/src/bogie_dynamics"
sys.path.insert(0, str(REPO / PACKAGE))

import bogie_dynamics as bd  # noqa: E402
from code_at import package_at  # noqa: E402
from bogie_dynamics.track_psd import RandomProfile  # noqa: E402

SPEED = 80 / 3.6


def rss_mib() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


TARGET_REAL_TIME = 20.0   # issue 17: the converged default at >= 20x real time on one core
AIM_MARGIN = 1.15         # per-core speed on the shared VM swings up to 1.4x: aim 15 % below the target
BEFORE_COMMITS = ("776067a", "d8942ca")   # main before issue 17 item 3's speed work; before its second round
REFERENCE = {"modes": 800, "sleepers": 100, "static_correction": False}     # the converged reference


def load_before(commit: str):
    """bogie_dynamics as it was at ``commit``, imported beside today's as ``bogie_dynamics_<commit>``
    (``code_at.package_at``: its own module names, so that numba's compiled functions of the codes
    cannot stand in for one another); returns (package, RandomProfile) or (None, reason)."""
    try:
        before = package_at(commit, PACKAGE, "bogie_dynamics")
    except (OSError, subprocess.CalledProcessError) as exc:
        return None, f"git archive {commit} failed ({exc})"
    return before, importlib.import_module(f"{before.__name__}.track_psd").RandomProfile


def time_in_turns(sims, steps: int, turns: int) -> np.ndarray:
    """CPU seconds per step, (turns, simulators): ``turns`` rounds that run every simulator in
    turn, the order reversed every other round (so that a slow spell of a shared machine hits
    them all alike)."""
    for sim in sims:
        sim.advance(200)  # compile / warm up
    per = np.empty((turns, len(sims)))
    for k in range(turns):
        for i in (range(len(sims)) if k % 2 == 0 else reversed(range(len(sims)))):
            t = time.process_time()
            sims[i].advance(steps)
            per[k, i] = (time.process_time() - t) / steps
    return per


def before_and_after(commits, steps: int, turns: int) -> None:
    """Today's code and the code at each of ``commits``, each on every code's default."""
    today_default = bd.default_config().solver
    codes = []
    for commit in commits:
        package, profile = load_before(commit)
        if package is None:
            print(f"(code at {commit} left out: {profile})")
        else:
            codes.append((commit, package, profile))
    codes.append(("today", bd, RandomProfile))
    own = [{name: getattr(package.default_config().solver, name) for name in ("modes", "sleepers", "static_correction")}
           for _, package, _ in codes]                      # each code's own default discretisation
    defaults = [d for i, d in enumerate(own) if d not in own[:i]]
    rows = []
    for (code, package, rp), its_own in zip(codes, own):
        for solver in defaults:
            cfg = package.default_config().replace(solver=solver)
            label = (f"{solver['modes']} modes{' + correction' if solver['static_correction'] else ''}, "
                     f"{solver['sleepers']} sleepers")
            rows.append((code, label, package.Simulator(cfg, SPEED, [rp("fra5", seed=1)]), solver == its_own))
    turn_times = time_in_turns([r[2] for r in rows], steps, turns)
    per = turn_times.min(axis=0)
    dt = today_default.time_step_s
    print(f"codes at {', '.join(commits)} and today, in turns: best of {turns} x {steps} steps each")
    print("(the ratios per round, below the table, are the figure to trust under load)")
    print()
    print("| code | discretisation | us/step | real-time factor | speed-up vs the first code's default "
          "| Newton its/step |")
    print("|---|---|---:|---:|---:|---:|")
    ref = next(t for (_, _, _, own), t in zip(rows, per) if own)
    for (code, label, sim, own), t in zip(rows, per):
        its = sim.stats[3] / sim.steps if sim.stats.size > 3 else float("nan")
        print(f"| {code} | {label}{' (its default)' if own else ''} | {t * 1e6:.2f} | {dt / t:.1f} | {ref / t:.2f} | "
              f"{'' if its != its else f'{its:.2f}'} |")
    t = per[-1]
    verdict = "met" if dt / t >= TARGET_REAL_TIME else "NOT met"
    aim = dt / (TARGET_REAL_TIME * AIM_MARGIN)
    load = os.getloadavg()[0]
    print()
    print(f"default: {t * 1e6:.2f} us/step = {dt / t:.1f}x real time; target >= {TARGET_REAL_TIME:.0f}x "
          f"(<= {dt / TARGET_REAL_TIME * 1e6:.1f} us/step): {verdict}; aim with a 15 % margin <= {aim * 1e6:.2f} "
          f"us/step: {'met' if t <= aim else 'NOT met'} "
          f"(load average {load:.2f}{'' if load < 0.5 else ': a loaded machine'})")
    for i, ((code, _, _, own), tc) in enumerate(zip(rows, per)):
        if own and code != "today":
            paired = turn_times[:, i] / turn_times[:, -1]   # the ratio within each round: robust to load
            q1, median, q3 = np.percentile(paired, [25, 50, 75])
            print(f"today's default against the default of the code at {code}: {tc / t:.2f}x faster per step "
                  f"(best of the turns); per round: median {median:.2f}x, quartiles {q1:.2f}-{q3:.2f}")
    print()


def convergence() -> None:
    """The issue-17 criteria for the default: sleeper-passing amplitude within 2 % and P1 of the
    thesis indentation at 50 / 60 / 80 km/h within 0.5 % of 800 plain modes on 100 sleepers."""
    from bogie_dynamics import validation as val

    sp, sp_ref = val.sleeper_passing_amplitude_n(), val.sleeper_passing_amplitude_n(**REFERENCE)
    rows = [("sleeper passing at 25 m/s [N]", sp, sp_ref, 0.02)]
    rows += [(f"P1 at {kmh} km/h [kN]", val.thesis_scenario(kmh)["p1_n"] / 1e3,
              val.thesis_scenario(kmh, **REFERENCE)["p1_n"] / 1e3, 0.005) for kmh in (50, 60, 80)]
    print("convergence of the default against 800 modes on 100 sleepers (issue 17)")
    print()
    print("| quantity | default | 800 modes | error | criterion | |")
    print("|---|---:|---:|---:|---:|---|")
    for name, value, ref, bound in rows:
        err = value / ref - 1
        print(f"| {name} | {value:.2f} | {ref:.2f} | {100 * err:+.2f} % | {100 * bound:.1f} % | "
              f"{'met' if abs(err) <= bound else 'NOT met'} |")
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
    parser.add_argument("--before", nargs="*", default=list(BEFORE_COMMITS),
                        help="git commits of the codes to compare with (each with its own default)")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    steps, repeats, turns = (5000, 3, 30) if args.quick else (20000, 5, 60)
    base = bd.default_config()
    dt = base.solver.time_step_s

    print(f"bogie_dynamics benchmark: {SPEED * 3.6:.0f} km/h on an FRA class 5 profile, dt = {dt:g} s, "
          f"CPU time, one core")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (shared machine: noisy figures)")
    print()
    before_and_after(args.before, 2000, turns)
    convergence()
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
