"""Benchmark: ``bogie fleet`` on dask.distributed against the serial ``bogie life`` path.

Workload (issue 14): a synthetic fleet of ``--bogies`` bogies x ``--bags`` bags x
``--seconds`` s of the six suspension forces at 1 kHz in blocks of 100 samples, written
as the recorder writes them (``bogie_bringup.fleet.synthetic``), counted with the
built-in frame model's 50 hotspots (``table_path: builtin``), signed von Mises and a
Basquin curve under which every cycle does damage (``bogie_stress.pytest_plugin``'s
DAMAGING_SN, so equal damages are not equal zeros).  Printed side by side:

* bag decoding [MB/s per core]: the project's reader (``read_messages(...,
  numpy_arrays=True)``: CDR arrays as numpy views) against mcap-ros2-support's decoder,
  on one process, and the floor under it: the walk over the records alone (the chunks'
  zstd decompression and CRC); MB are the bags' file bytes, per CPU-second; best of 3
  (``bench_bag_decoding.py`` says where the reader's time goes); of the fleet's bags
  (chunks closed at 768 KiB), of live-recorded copies of the first bogie's bags (the same
  forces, a chunk closed each second as the recorder's ``chunk_max_age_s`` 1.0 closes it:
  10 blocks, 51 kB a chunk) and of the demo's bag;
* the pipeline [x real time per core] at 50 hotspots: the serial ``bogie life`` path
  (``life_cli.read_bag`` bag by bag, one thread) and ``bogie fleet`` on 1 and 2 worker
  processes (its figure divided by the workers), and the 1 -> 2 workers speed-up; each
  also per CPU-second (signal seconds over the CPU time the process or the workers used:
  less sensitive to other processes on a shared machine than the wall clock);
* the demo's 10 kHz bag (``--demo-bag``, default ``bags/random_fra4_80kmh`` as ``make
  demo`` records it; without it a synthetic bag of 10 kHz forces in blocks of 1,000, as
  the demo's dynamics node publishes them, of ``--demo-seconds``): decoding, serial
  ``bogie life``, and ``bogie fleet`` on one worker against serial ``bogie life`` in turns,
  the best of 3 each (target: the fleet at least the serial rate);
* the whole frame [point-samples/s per core]: every point of the default table (72,448
  stress points) over ``--frame-seconds`` of one bag's forces on one thread, two ways side
  by side, in turns: the fused kernel alone (``bench_whole_frame.py``'s fused path on the
  same forces: no bag, a plain StreamingRainflow) and a fleet task (``count_bag``:
  ``read_bag`` as ``bogie life --all-points``, the counter a SegmentRainflow), per
  CPU-second (wall clock beside it), and the task's share of the kernel's rate (target:
  within 10 %), after an untimed short bag (a cold numba cache compiles there); the CPU
  time a bogie's tree adds per bag (the count pickled, unpickled and combined); the
  counter's state and scratch; and ``bogie fleet --all-points`` of that bag on a
  one-worker cluster: the worker's peak RSS (and its RSS once ready, before the job);
* the ledger against a serial one-pass count of each bogie's whole history (one
  StreamingRainflow over its bags in time order): cycles and max range exact, damage to
  1e-12 relative;
* one bag's count task in a worker (CPU of its thread and of the worker process) against the
  serial path on the same bag (a fleet bag and the demo's bag): what the cluster adds to a task;
* the peak RSS of each worker process, for the fleet's bags and for the demo's bag (bags
  are streamed: one chunk and one batch of blocks at a time, so it is bounded by the
  table, the counter state and the batch, not by the bag's size);
* at the end, every target with its figure and met / NOT met.

Cluster start-up, each worker's warm-up (one bag counted: imports, table, compiled
kernels), the first fleet job of each cluster (one bag: the client's and scheduler's
first graph, the client's kernels loaded to unpickle a count; ~0.5 s of wall clock on a
fresh process) and bag writing are not timed.  The 2 cores of the machine may be shared:
figures are noisy, so ``os.getloadavg()`` is printed with them.  Targets are reported
as met or not, never asserted.

    python bench/bench_fleet.py            # 4 bogies x 20 bags x 60 s, 180 s demo bag (several minutes)
    python bench/bench_fleet.py --quick    # 2 bogies x 4 bags x 20 s, 2 s of whole frame, 20 s demo bag
    python bench/bench_fleet.py --whole-frame-only    # the whole frame's lines alone (10 s; --quick: 2 s)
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
from bogie_bringup.fleet.engine import make_cluster, prepare_workers, run
from bogie_bringup.fleet.work import StressSetup
from bogie_bringup.life_cli import BATCH_VALUES, FORCE_TOPIC, fatigue_monitor, read_bag, stress_setup, stress_source
from bogie_bringup.run_cli import default_config
from bogie_recording.bag_reader import bag_files, iter_raw_records, read_messages
from bogie_fatigue.rainflow import StreamingRainflow
from bogie_stress import UnitStressTable
from bogie_stress.pytest_plugin import DAMAGING_SN

DT_S = 1e-3
BLOCK = 100
#: The live recorder's chunk_max_age_s (bogie_recording's RecordingSettings default).
LIVE_CHUNK_AGE_S = 1.0
DEMO_BAG = Path("bags/random_fra4_80kmh")
DEMO_DT_S, DEMO_BLOCK = 1e-4, 1000
T0_NS = 1_700_000_000 * 10 ** 9
TARGETS = {"decode_mb_s": 200.0, "x_real_time": 150.0, "point_samples_s": 1e8, "speedup": 1.7,
           "task_vs_kernel": 0.9, "demo_vs_serial": 1.0}


def load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


SUMMARY: list[str] = []


def verdict(value: float, target: float, what: str = "") -> str:
    """'met' / 'NOT met' against the target; with ``what``, also a line of the final summary."""
    text = f"{'met' if value >= target else 'NOT met'} (target >= {target:g})"
    if what:
        SUMMARY.append(f"  {what:<58} {value:10.4g}   {text}")
    return text


def write_fleet(root: Path, bogies: int, bags: int, seconds: float,
                chunk_max_age_s: float = 0.0) -> dict[str, list[Path]]:
    """The synthetic fleet: unit -> its bags in time order (chunks closed by size; with
    ``chunk_max_age_s``, also by age as the live recorder closes them)."""
    n = int(round(seconds / DT_S))
    units = {}
    for b in range(bogies):
        vehicle, bogie = f"V{b // 2 + 1}", ("leading", "trailing")[b % 2]
        paths = []
        for k in range(bags):
            path = root / f"{vehicle}_{bogie}_{k:03d}"
            synthetic.write_bag(path, synthetic.forces(n, DT_S, seed=1000 * b + k), DT_S, block_size=BLOCK,
                                start_ns=T0_NS + k * 3600 * 10 ** 9, distance0_m=22.2 * seconds * k,
                                identity={"vehicle": vehicle, "bogie": bogie}, chunk_max_age_s=chunk_max_age_s)
            paths.append(path)
        units[f"{vehicle}/{bogie}"] = paths
    return units


def chunk_count(bag) -> int:
    """The chunks of a bag's files (their records, from the file's summary)."""
    from mcap.reader import make_reader

    count = 0
    for path in bag_files(str(bag)):
        with open(path, "rb") as stream:
            count += len(make_reader(stream).get_summary().chunk_indexes)
    return count


def bag_bytes(bags) -> int:
    return sum(os.path.getsize(f) for bag in bags for f in bag_files(str(bag)))


def best_rate(bags, run, repeats: int = 3) -> float:
    """MB/s of ``run(bag)`` over every bag per CPU-second of this (one-threaded) process, the
    best of ``repeats`` passes: per core, and less sensitive to other processes than the wall."""
    best = float("inf")
    for _ in range(repeats):
        started = time.process_time()
        for bag in bags:
            run(bag)
        best = min(best, time.process_time() - started)
    return bag_bytes(bags) / 1e6 / best


def decode(bag, numpy_arrays: bool = True, topics=(FORCE_TOPIC,)) -> None:
    """Read and decode every message of ``topics`` (None: all) of a bag."""
    values = 0
    for recorded in read_messages(str(bag), topics=topics, numpy_arrays=numpy_arrays):
        values += 1
    assert values > 0


def walk(bag) -> None:
    """The records of a bag's files, chunks decompressed and checked, nothing decoded."""
    for path in bag_files(str(bag)):
        for _ in iter_raw_records(path):
            pass


def decoding_lines(name: str, bags, peer_bags) -> float:
    """Print the decoding rates of ``bags`` (ours, mcap-ros2-support's on ``peer_bags``, the
    walk alone); returns ours."""
    ours = best_rate(bags, decode)
    floor = best_rate(bags, walk)
    peer = best_rate(peer_bags, lambda bag: decode(bag, numpy_arrays=False), repeats=1)
    print(f"bag decoding, {name}, one process: bogie_recording.cdr {ours:8.1f} MB/s   mcap-ros2-support "
          f"{peer:6.1f} MB/s"
          f"   ratio {ours / peer:5.1f}x   records walked alone (decompression, CRC) {floor:7.1f} MB/s   "
          f"{verdict(ours, TARGETS['decode_mb_s'], f'bag decoding, {name} [MB/s per core]')}   {load()}", flush=True)
    return ours


def serial_life(bags, config: Path) -> tuple[float, float, float]:
    """(seconds of signal, wall s, CPU s) of ``bogie life``'s path over each bag in turn, one thread."""
    signal_s = wall = cpu = 0.0
    for bag in bags:
        monitor = fatigue_monitor(config)
        monitor.threads = 1
        stage = stress_setup(config).stage(threads=1)
        started, started_cpu = time.perf_counter(), time.process_time()
        read_bag(str(bag), monitor, stage)
        wall += time.perf_counter() - started
        cpu += time.process_time() - started_cpu
        signal_s += monitor.elapsed_s
    return signal_s, wall, cpu


def serial_lines(name: str, bags, config: Path) -> float:
    """Print the serial bogie life figures of ``bags``; returns the seconds of signal."""
    signal_s, wall, cpu = serial_life(bags, config)
    x = signal_s / wall
    print(f"serial bogie life path, {name} (50 hotspots, 1 thread): {signal_s:.0f} s of signal in {wall:.1f} s = "
          f"{x:.0f}x real time per core ({signal_s / cpu:.0f}x per CPU-second)   "
          f"{verdict(x, TARGETS['x_real_time'], f'serial bogie life, {name} [x real time per core]')}   {load()}",
          flush=True)
    return signal_s


def one_pass(bags, table, model) -> StreamingRainflow:
    """A bogie's whole history in one counter: the reference of the ledger."""
    counter = StreamingRainflow(table.n_points, model=model, threads=1)
    for bag in bags:
        for recorded in read_messages(str(bag), topics=[FORCE_TOPIC], numpy_arrays=True):
            msg = recorded.message
            forces = np.asarray(msg.data_n).reshape(msg.n_samples, -1)
            counter.push(table.superpose(forces, "signed_von_mises", threads=1))
    return counter


def fleet_run(workers: int, inputs: list[str], setup: StressSetup, monitor, warm_bag: str):
    """(result, wall s, CPU s of the workers, peak RSS MB per worker) of the fleet on an
    embedded cluster."""
    with make_cluster(workers) as client:
        prepare_workers(client, setup, monitor)         # the worker plugin: allocator, profiler, warm kernels
        client.run(_warm_up, setup, monitor, warm_bag)   # and one real bag: untimed
        run(client, [warm_bag], setup, monitor, ledger=None, curves=False)   # the client's first job: untimed
        cpu0 = client.run(_cpu_s)
        started = time.perf_counter()
        result = run(client, inputs, setup, monitor, ledger=None, curves=False)
        wall = time.perf_counter() - started
        cpu = sum(client.run(_cpu_s).values()) - sum(cpu0.values())
        rss = client.run(_peak_rss_mb)
    return result, wall, cpu, sorted(rss.values())


def _cpu_s() -> float:
    return time.process_time()


def _task_cpu(identity, setup: StressSetup, monitor) -> tuple[float, float]:
    """(CPU s of the task's thread, of the whole worker process) of one bag's count task."""
    from bogie_bringup.fleet.work import count_bag

    thread, process = time.thread_time(), time.process_time()
    count_bag(identity, setup, monitor)
    return time.thread_time() - thread, time.process_time() - process


def task_against_serial(bags: dict, config: Path, setup: StressSetup, monitor) -> None:
    """Print, per bag of ``bags`` (name -> bag), the CPU time of its count task in a worker of
    a one-worker cluster (the task's thread, and the worker process: its event loop too)
    against the serial bogie life path's on the same bag in this process; best of 3 each."""
    from bogie_bringup.fleet.inputs import Listed, identify

    with make_cluster(1) as client:
        prepare_workers(client, setup, monitor)
        for name, bag in bags.items():
            identity = identify(Listed(str(bag)))
            runs = [client.submit(_task_cpu, identity, setup, monitor, pure=False).result() for _ in range(4)][1:]
            thread, process = min(r[0] for r in runs), min(r[1] for r in runs)
            serial = min(serial_life([bag], config)[2] for _ in range(3))
            print(f"one bag's task, {name}: {thread:.3f} CPU s on the task's thread, {process:.3f} in the worker "
                  f"process, against {serial:.3f} on the serial bogie life path: {process / serial:.2f}x   "
                  f"{load()}", flush=True)


def _warm_up(setup: StressSetup, monitor, bag: str) -> None:
    """One bag counted in a worker before the clock starts (modules, table, compiled kernels)."""
    from bogie_bringup.fleet.inputs import Listed, identify
    from bogie_bringup.fleet.work import count_bag

    count_bag(identify(Listed(bag)), setup, monitor)


def _peak_rss_mb() -> float:
    """The worker's own peak RSS: VmHWM of /proc/self/status, which starts afresh at exec.
    (getrusage's ru_maxrss survives exec on Linux: a spawned worker reported the RSS its
    parent had when it forked, the benchmark's own, 684 MB after the full fleet's bags.)"""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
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


def fused_kernel(table, forces: np.ndarray, config: Path) -> tuple[float, float]:
    """(CPU s, wall s) of ``forces`` through the fused whole-frame kernel alone, as
    ``bench_whole_frame.py`` times it: the fatigue monitor of ``config`` on one thread, a
    plain StreamingRainflow, every block of BLOCK samples a ``SuperposedStress`` to
    ``FatigueMonitor.accept`` (no bag, no fleet task, no head kept for a later join)."""
    from bogie_fatigue.monitor import Hotspots
    from bogie_stress.superposed_rainflow import SuperposedStress

    monitor = fatigue_monitor(config)
    monitor.stream = StreamingRainflow(table.n_points, model=monitor.model, max_residue=monitor.max_residue, threads=1)
    hotspots = Hotspots.of(table.element_ids, table.point_labels, table.labels())
    started, cpu = time.perf_counter(), time.process_time()
    for k, r0 in enumerate(range(0, forces.shape[0], BLOCK)):
        part = forces[r0:r0 + BLOCK]
        monitor.accept(k, hotspots, SuperposedStress(table, part, "signed_von_mises", threads=1), part.shape[0],
                       DT_S, 22.2, 22.2 * r0 * DT_S)
    return time.process_time() - cpu, time.perf_counter() - started


def whole_frame(bag: Path, config: Path, seconds: float, repeats: int) -> dict:
    """Every point of the default table over ``seconds`` of synthetic forces in a bag beside
    ``bag``, on one thread, two ways side by side (in turns, the best of ``repeats`` each):
    the fused kernel alone (:func:`fused_kernel`) and a fleet task (``count_bag``:
    ``read_bag`` as ``bogie life --all-points`` reads the bag, the counter a
    SegmentRainflow). A first short bag is counted untimed by both (with a cold numba cache
    the kernels compile then, seconds); then what a tree reduction adds per bag: the count
    pickled and unpickled (a worker's result moved) and joined to the short one's. Returns
    the figures (point-samples/s per CPU-second and per wall-clock second of both, ...)."""
    import pickle

    from bogie_bringup.fleet.inputs import Listed, identify
    from bogie_bringup.fleet.work import count_bag, join

    path, _points, _measure = stress_source(default_config(), all_points=True)
    table = UnitStressTable.load(path)
    monitor = fatigue_monitor(config)
    monitor.threads = 1
    bags, forces = {}, {}
    for name, length in (("whole_frame_warm", min(seconds, 0.2)), ("whole_frame", seconds)):
        forces[name] = synthetic.forces(int(round(length / DT_S)), DT_S, seed=0)
        bags[name] = bag.parent / name
        synthetic.write_bag(bags[name], forces[name], DT_S, block_size=BLOCK, start_ns=T0_NS)
    warm = count_bag(identify(Listed(str(bags["whole_frame_warm"]))), StressSetup(path), monitor)
    fused_kernel(table, forces["whole_frame_warm"], config)
    identity = identify(Listed(str(bags["whole_frame"])))
    samples = forces["whole_frame"].shape[0]
    kernel, task, count = (float("inf"),) * 2, (float("inf"),) * 2, None
    for _ in range(repeats):
        kernel = min(kernel, fused_kernel(table, forces["whole_frame"], config))
        started, cpu = time.perf_counter(), time.process_time()
        count = count_bag(identity, StressSetup(path), monitor)
        task = min(task, (time.process_time() - cpu, time.perf_counter() - started))
        assert round(count.elapsed_s / DT_S) == samples
    cpu = time.process_time()
    blob = pickle.dumps(count, protocol=pickle.HIGHEST_PROTOCOL)
    join(warm, pickle.loads(blob))
    work = table.n_points * samples
    return {"points": table.n_points, "kernel": work / kernel[0], "kernel_wall": work / kernel[1],
            "task": work / task[0], "task_wall": work / task[1], "join_s": time.process_time() - cpu,
            "moved_mb": len(blob) / 1e6, "state_mb": count.counter.memory_bytes() / 1e6,
            "scratch_mb": count.counter.scratch_bytes() / 1e6, "bag": str(bags["whole_frame"]), "table": path}


def whole_frame_worker(bag: str, table_path: str, monitor) -> dict:
    """The whole frame's fleet job (``bogie fleet --all-points`` of one bag) on a one-worker
    embedded cluster: the worker's peak RSS (VmHWM) and its RSS once ready (plugin set up,
    kernels warm, before the job), and the job's point-samples per CPU-second of the worker."""
    setup = StressSetup(table_path)
    with make_cluster(1) as client:
        prepare_workers(client, setup, monitor)
        ready = max(client.run(_rss_mb).values())
        cpu0 = sum(client.run(_cpu_s).values())
        started = time.perf_counter()
        result = run(client, [bag], setup, monitor, ledger=None, curves=False)
        wall = time.perf_counter() - started
        cpu = sum(client.run(_cpu_s).values()) - cpu0
        peak = max(client.run(_peak_rss_mb).values())
    assert not result.errors, result.errors
    state = next(iter(result.states.values()))
    work = state.counter.n_channels * state.counter.n_samples
    return {"ready_mb": ready, "peak_mb": peak, "rate": work / cpu, "rate_wall": work / wall}


def _rss_mb() -> float:
    """The worker's resident set now (VmRSS)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def demo_bag(args, root: Path) -> tuple[Path, str]:
    """The demo's 10 kHz bag, or a synthetic one like it (forces alone) when it is not there."""
    if args.demo_bag.is_dir() or args.demo_bag.is_file():
        return args.demo_bag, f"{args.demo_bag} (recorded by the demo: every topic)"
    seconds = args.demo_seconds or (20.0 if args.quick else 180.0)
    path = root / "demo_10khz"
    synthetic.write_bag(path, synthetic.forces(int(round(seconds / DEMO_DT_S)), DEMO_DT_S, seed=99), DEMO_DT_S,
                        block_size=DEMO_BLOCK, start_ns=T0_NS, identity={"vehicle": "DEMO", "bogie": "leading"})
    return path, (f"synthetic {seconds:g} s of forces at 10 kHz in blocks of {DEMO_BLOCK} ({args.demo_bag} not found: "
                  f"'make demo' records it)")


def fleet_lines(name: str, workers: int, inputs, setup, monitor, signal_s: float, warm_bag: str):
    """Print a fleet run's figures; returns (result, wall s)."""
    result, wall, cpu, rss = fleet_run(workers, inputs, setup, monitor, warm_bag)
    assert not result.errors, result.errors
    per_core = signal_s / wall / workers
    print(f"bogie fleet, {name}, {workers} worker(s): {wall:.1f} s = {signal_s / wall:.0f}x real time, {per_core:.0f}x "
          f"per core ({signal_s / cpu:.0f}x per CPU-second of the workers)   "
          f"{verdict(per_core, TARGETS['x_real_time'], f'bogie fleet, {name}, {workers} worker(s) [x real time/core]')}"
          f"   peak RSS per worker {', '.join(f'{r:.0f}' for r in rss)} MB   {load()}", flush=True)
    return result, wall, rss


def demo_against_serial(demo: Path, config: Path, setup: StressSetup, monitor, warm_bag: str,
                        repeats: int = 3) -> list[float]:
    """Print the demo's bag through ``bogie fleet`` on one worker against the serial ``bogie
    life`` path, in turns, the best of ``repeats`` each (a bag of a few seconds: the fleet's
    fixed costs, identity and task round trips, weigh most), as x real time per core (wall
    clock) and per CPU-second (the worker's CPU against this process's); returns the
    worker's peak RSS."""
    with make_cluster(1) as client:
        prepare_workers(client, setup, monitor)
        client.run(_warm_up, setup, monitor, warm_bag)
        fleet, serial = (float("inf"),) * 2, (float("inf"),) * 2
        for _ in range(repeats):
            cpu0 = sum(client.run(_cpu_s).values())
            started = time.perf_counter()
            result = run(client, [str(demo)], setup, monitor, ledger=None, curves=False)
            wall = time.perf_counter() - started
            fleet = min(fleet, (wall, sum(client.run(_cpu_s).values()) - cpu0))
            assert not result.errors, result.errors
            signal_s, wall, cpu = serial_life([demo], config)
            serial = min(serial, (wall, cpu))
        rss = sorted(client.run(_peak_rss_mb).values())
    x_fleet, x_serial = signal_s / fleet[0], signal_s / serial[0]
    print(f"demo bag, {signal_s:.0f} s of signal, best of {repeats} in turns: bogie fleet on 1 worker "
          f"{x_fleet:.0f}x real time ({signal_s / fleet[1]:.0f}x per CPU-second of the worker), serial bogie life "
          f"{x_serial:.0f}x ({signal_s / serial[1]:.0f}x per CPU-second): fleet / serial {x_fleet / x_serial:.2f}x "
          f"(per CPU-second {serial[1] / fleet[1]:.2f}x)   "
          f"{verdict(x_fleet / x_serial, TARGETS['demo_vs_serial'], 'demo bag, bogie fleet (1 worker) / serial')}   "
          f"peak RSS of the worker {rss[0]:.0f} MB   {load()}", flush=True)
    return rss


def whole_frame_lines(bag: Path, config: Path, frame_seconds: float, quick: bool, monitor) -> None:
    """Print the whole frame's figures (:func:`whole_frame`, :func:`whole_frame_worker`)."""
    frame = whole_frame(bag, config, frame_seconds, repeats=1 if quick else 2)
    ratio = frame["task"] / frame["kernel"]
    print(f"whole frame, {frame['points']} points x {frame_seconds:g} s, 1 thread, point-samples/s per CPU-second "
          f"(per wall-clock second): fused kernel alone {frame['kernel']:.3g} ({frame['kernel_wall']:.3g}), "
          f"through a fleet task {frame['task']:.3g} ({frame['task_wall']:.3g}): {ratio:.2f}x the kernel's   "
          f"{verdict(ratio, TARGETS['task_vs_kernel'], 'whole frame, fleet task / fused kernel [CPU time]')}   "
          f"{verdict(frame['task'], TARGETS['point_samples_s'], 'whole frame, fleet task [point-samples/s/core]')}"
          f"   {load()}", flush=True)
    print(f"whole frame, per bag of a bogie's tree: the count moved ({frame['moved_mb']:.1f} MB pickled) and "
          f"joined: {frame['join_s']:.2f} CPU s; the counter's state {frame['state_mb']:.0f} MB and scratch "
          f"{frame['scratch_mb']:.0f} MB", flush=True)
    worker = whole_frame_worker(frame["bag"], frame["table"], monitor)
    print(f"whole frame, bogie fleet --all-points on 1 worker: peak RSS of the worker {worker['peak_mb']:.0f} MB "
          f"({worker['ready_mb']:.0f} MB once ready, before the job: table, kernels, Dask); "
          f"{worker['rate']:.3g} point-samples/s per CPU-second of the worker ({worker['rate_wall']:.3g} per "
          f"wall-clock second)   {load()}", flush=True)


def summary() -> None:
    print(f"\ntargets ({load()}; figures taken under load are low):")
    print("\n".join(SUMMARY))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="2 bogies x 4 bags x 20 s, 2 s of whole frame, 20 s demo bag")
    parser.add_argument("--bogies", type=int)
    parser.add_argument("--bags", type=int, help="bags per bogie")
    parser.add_argument("--seconds", type=float, help="length of each bag [s]")
    parser.add_argument("--frame-seconds", type=float, help="signal through the whole frame [s]")
    parser.add_argument("--whole-frame-only", action="store_true", help="only the whole frame's figures")
    parser.add_argument("--demo-bag", type=Path, default=DEMO_BAG, help=f"the demo's 10 kHz bag (default {DEMO_BAG})")
    parser.add_argument("--demo-seconds", type=float, help="length of the synthetic 10 kHz bag when --demo-bag is "
                                                           "not there [s] (default 180, 20 with --quick)")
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
        if args.whole_frame_only:
            (root / "bags").mkdir()
            monitor = fatigue_monitor(config)
            monitor.threads = 1
            whole_frame_lines(root / "bags" / "x", config, frame_seconds, args.quick, monitor)
            return summary()
        units = write_fleet(root / "bags", bogies, n_bags, seconds)
        every_bag = [bag for bags in units.values() for bag in bags]
        total_mb = bag_bytes(every_bag) / 1e6
        demo, demo_what = demo_bag(args, root)
        demo_mb = bag_bytes([demo]) / 1e6
        print(f"fleet written: {len(every_bag)} bags, {total_mb:.1f} MB, "
              f"{len(every_bag) * seconds / 3600:.2f} h of signal; demo bag: {demo_what}, {demo_mb:.1f} MB", flush=True)

        live = write_fleet(root / "live", 1, n_bags, seconds, chunk_max_age_s=LIVE_CHUNK_AGE_S)
        live_bags = [bag for bags in live.values() for bag in bags]
        print(f"live-recorded copies of the first bogie's bags (a chunk closed each {LIVE_CHUNK_AGE_S:g} s, as the "
              f"recorder's chunk_max_age_s: {len(live_bags)} bags, {bag_bytes(live_bags) / 1e6:.1f} MB, "
              f"{sum(chunk_count(b) for b in live_bags) / len(live_bags):.0f} chunks a bag against "
              f"{sum(chunk_count(b) for b in every_bag[:n_bags]) / n_bags:.0f})", flush=True)

        print()
        decoding_lines("synthetic fleet", every_bag, every_bag[:1])
        decoding_lines("live-recorded bags", live_bags, live_bags[:1])
        decoding_lines("demo bag", [demo], [demo])
        signal_s = serial_lines("synthetic fleet", every_bag, config)
        serial_lines("demo bag", [demo], config)

        monitor = fatigue_monitor(config)
        monitor.threads = 1
        setup = stress_setup(config)
        walls = {}
        for workers in (1, 2):
            result, walls[workers], rss = fleet_lines("synthetic fleet", workers, [str(root / "bags")], setup, monitor,
                                                      signal_s, str(every_bag[0]))
        task_against_serial({"synthetic fleet": every_bag[0], "demo bag": demo}, config, setup, monitor)
        speedup = walls[1] / walls[2]
        print(f"1 -> 2 workers: {speedup:.2f}x   {verdict(speedup, TARGETS['speedup'], '1 -> 2 workers [speed-up]')}")
        exact, worst = compare(result, units, table, monitor.model)
        ledger_met = exact and worst <= 1e-12
        print(f"ledger (2 workers) against a one-pass serial count of each bogie: cycles and max range "
              f"{'exact' if exact else 'DIFFER'}, damage within {worst:.1e} relative   "
              f"{'met' if ledger_met else 'NOT met'} (target exact, 1e-12)", flush=True)
        SUMMARY.append(f"  {'ledger = serial (cycles exact, damage 1e-12)':<58} {worst:10.2g}   "
                       f"{'met' if ledger_met else 'NOT met'}")
        demo_rss = demo_against_serial(demo, config, setup, monitor, str(every_bag[0]))
        print(f"memory per worker: peak RSS {max(rss):.0f} MB counting bags of {total_mb / len(every_bag):.1f} MB, "
              f"{demo_rss[0]:.0f} MB counting the {demo_mb:.0f} MB demo bag: blocks are streamed (one chunk of the "
              f"file, at most {BATCH_VALUES * 8 / 2 ** 20:.0f} MB of stress per batch), never a whole bag", flush=True)

        whole_frame_lines(every_bag[0], config, frame_seconds, args.quick, monitor)
    summary()


if __name__ == "__main__":
    main()
