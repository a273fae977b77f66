"""Benchmark: end-to-end latency and speed of the monitoring graph, in one process and with
every node in its own process (issues 7 and 17, "Benchmark").

Workload: six suspension forces at 10 kHz (the simulator's own rate) in blocks of 150
samples (15 ms of forces per block, 67 blocks/s; ``--block-size``: blocks of 100 were the
default before the per-block overhead was cut, issue 17) through stress (1,000 hotspots of the
built-in frame model, signed von Mises) and fatigue (the default scenario's fatigue model).
The forces are the project's own vehicle-track model (Table 8.2 vehicle, FRA class 4 random
track, 80 km/h, left rail copied to the right as the dynamics node does), simulated once,
written to a CSV force log under build/bench/ and replayed. The 1,000 hotspots are the top
1,000 stress points of the built-in frame model by unit-load von Mises stress away from the
seats (``builtin_hotspot_table(count=1000, min_spacing_m=0)``: no spacing rule; the cost
depends on the number of points, not on which points they are). The kernels use every core
they are given (``threads`` 0), and the graph as many cores as the configuration row says
(CPU affinity of the benchmark and its processes).

Latency = wall-clock time from the moment a force block is published (the replay publishes a
block when its first sample is due, so a block's own length, the time a sensor takes to fill
it, is not in it) to the moment the first
FatigueState whose ``last_sequence`` covers it arrives at an observer node subscribed to
/bogie/fatigue_state. In one process the replay node's publisher is wrapped to time-stamp
each block (and the time to the fatigue monitor having accepted it is reported too); across
processes the observer, in the benchmark's own process, also subscribes to /bogie/forces and
takes a block's arrival as its publication (which leaves out the hand-over of the block to
the observer, well below 1 ms). Stress sequence numbers equal force sequence numbers
because nothing is rejected or lost (checked: every run must end with a state covering the
last block, no gaps, no rejections, and every block after the warm-up accepted; should the
stress node miss a block, its numbering would lag and the latency would come out larger,
never smaller). The fatigue node publishes its state right after an accepted block, at most
``publish_rate_hz`` times a second, a block held back by the limit one period after the last
state (``--state-rate-hz``, default one per block of forces at 1x, 67 at blocks of 150: live,
every block gets its own state, one that comes early by the pacing's jitter waits that
jitter; as fast as possible, at most 67 states a second, a state costing the fatigue node
about as much as a block's counting, so the rate bounds that work). The first
``WARMUP_S`` of each live run (numba cache load, DDS discovery) are not counted.

Configurations
* one process: ``bogie_bringup.graph.Graph`` (replay_node -> stress_node -> fatigue_node, no
  recorder) with each executor of ``--executors`` (default: rclpy's EventsExecutor, the graph
  runner's default, then its SingleThreadedExecutor, the default before; ``--multi`` adds
  rclpy's MultiThreadedExecutor);
* across processes: ``bogie_bringup.process_graph.ProcessGraph`` (``bogie run --processes``):
  replay, stress and fatigue (and the dashboard in the as-fast-as-possible runs) each in its
  own process, spun by each executor of ``--executors``;
* live: the replay node at ``rate: 1`` (paced like the train); as fast as possible: ``rate: 0``
  behind the graph's flow gate (in one process or across processes). Speed-up = force time
  replayed / wall time from the first publication to the arrival of the state covering the
  last block; the real-time margin of the 10 kHz live graph. As fast as possible on 1 core and
  on 2 cores: the scaling.
* the dashboard (``dashboard_node``) is part of the as-fast-as-possible runs and a thread of
  the benchmark's process asks it for ``/state.json`` every 50 ms: its response times are
  printed (target p95 <= 100 ms); one more run in one process and one across processes
  without it show the two modes' own costs;
* rows "DDS + malloc defaults": across processes live and as fast as possible with the node
  processes on Fast DDS's and glibc's own defaults, against the graph runner's transport and
  allocator (``process_graph.node_environment``: shared memory with a segment that takes a
  stress block whole, fixed malloc thresholds) in the same run (``--skip-untuned``: not).

Besides wall time, every run reports the CPU time per block of all the graph's processes
together (this one included, from the first publication to the end; per process across
processes): wall time on a shared machine is stretched by the other jobs, CPU time much less,
so the A/B ratios of a loaded run are read there.

Every run has its own ROS domain id, which no other process of the machine holds
(``bogie_common.testing.next_domain_id``: another benchmark or test suite running at the same
time never shares it). A configuration that fails (stalls, misses blocks) is
a row saying so, and the benchmark goes on. The machine is shared (2 cores, other engineers'
jobs): figures are noisy; the load average is printed.

    python bench/bench_graph.py            # 30 s live per configuration, 60 s of forces AFAP
    python bench/bench_graph.py --quick    # 10 s live, 20 s of forces AFAP
    python bench/bench_graph.py --quick --sample-rate-hz 1000 --block-size 100   # issue 7's workload: 1 kHz
    python bench/bench_graph.py --quick --block-size 100 --skip-processes   # shorter blocks
    python bench/bench_graph.py --work-only    # only "Work per block" (each node's callback, no DDS)
    python bench/bench_graph.py --hop          # only one hop of stress blocks between two processes, both transports
    python bench/bench_graph.py --quick --executors events --skip-in-process --block-size 500   # across processes
"""
from __future__ import annotations

import argparse
import math
import os
import platform
import threading
import urllib.request
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from bogie_common.testing import next_domain_id

REPO = Path(__file__).resolve().parents[1]
CACHE_DIR = REPO / "build" / "bench"
SIMULATED_RATE_HZ = 10000.0   # the simulator's own rate (dt = 1e-4 s)
SAMPLE_RATE_HZ = SIMULATED_RATE_HZ   # of the replayed forces (--sample-rate-hz)
BLOCK_SIZE = 150
HOTSPOTS = 1000
SIMULATED_S = 20.0          # force history simulated once; longer logs repeat it
WARMUP_S = 2.0              # blocks of the first WARMUP_S of a live run are not counted
WARMUP_BLOCKS = int(WARMUP_S * SAMPLE_RATE_HZ / BLOCK_SIZE)
TARGET_P50_S, TARGET_P99_S, TARGET_SPEEDUP, TARGET_DASHBOARD_P95_S = 10e-3, 50e-3, 3.0, 0.1
DASHBOARD_PERIOD_S = 0.05   # /state.json asked this often during the as-fast-as-possible runs
UNTUNED = "DDS + malloc defaults"   # rows of node processes without node_environment's settings
CHANNELS = ("primary_front_left", "primary_rear_left", "secondary_left",
            "primary_front_right", "primary_rear_right", "secondary_right")


# ------------------------------------------------------------------------------- inputs
def simulated_forces() -> np.ndarray:
    """(n, 6) leading-bogie spring forces [N] at 10 kHz from bogie_dynamics."""
    import bogie_dynamics as bd

    r = bd.simulate(None, duration=SIMULATED_S + 1e-9, speed=80 / 3.6,
                    irregularities=[{"type": "random", "spectrum": "fra4", "seed": 4}])
    p, q = np.asarray(r.primary_force), np.asarray(r.secondary_force)
    left = np.column_stack([p[:, 0], p[:, 1], q[:, 0]])
    return np.hstack([left, left])


def force_log(duration_s: float) -> Path:
    """CSV force log of ``duration_s`` at SAMPLE_RATE_HZ (cached): the simulated 10 kHz history,
    decimated (FIR anti-alias filter) for a lower rate, repeated."""
    path = CACHE_DIR / f"forces_{SAMPLE_RATE_HZ:g}hz_{duration_s:g}s.csv"
    if path.is_file():
        return path
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    base_path = CACHE_DIR / f"forces_10khz_base_{SIMULATED_S:g}s.npy"
    if not base_path.is_file():
        print(f"simulating {SIMULATED_S:g} s of forces (once, cached in {CACHE_DIR}) ...", flush=True)
        np.save(base_path, simulated_forces())
    base = np.load(base_path)
    if SAMPLE_RATE_HZ != SIMULATED_RATE_HZ:
        from scipy import signal

        base = signal.decimate(base, int(round(SIMULATED_RATE_HZ / SAMPLE_RATE_HZ)), ftype="fir", axis=0,
                               zero_phase=True)
    n = int(round(duration_s * SAMPLE_RATE_HZ))
    forces = np.tile(base, (n // len(base) + 1, 1))[:n]
    time_s = np.arange(n) / SAMPLE_RATE_HZ
    partial = path.with_suffix(".partial.csv")
    header = "time [s]," + ",".join(f"{c} [N]" for c in CHANNELS)
    np.savetxt(partial, np.column_stack([time_s, forces]), delimiter=",", header=header, comments="",
               fmt=["%.5f"] + ["%.3f"] * 6)
    partial.rename(path)
    return path


def hotspot_table() -> Path:
    from bogie_bringup.builtin_frame import builtin_hotspot_table

    return builtin_hotspot_table(out_dir=REPO / "build" / "fe", count=HOTSPOTS, min_spacing_m=0.0)


def write_params(directory: Path, log: Path, table: Path, rate: float, state_rate_hz: float,
                 measure: str, dashboard: bool) -> Path:
    """A ROS 2 parameter file: replay, stress, the default scenario's fatigue model and, with
    ``dashboard``, the dashboard on a free port."""
    from bogie_bringup.params_file import read_sections

    fatigue = dict(read_sections(REPO / "ros_ws/src/bogie_bringup/config/default.yaml")["fatigue_node"])
    fatigue["publish_rate_hz"] = float(state_rate_hz)
    fatigue["checkpoint"] = {"path": ""}
    params = {
        "replay_node": {"ros__parameters": {"file": str(log), "block_size": BLOCK_SIZE, "rate": float(rate)}},
        "stress_node": {"ros__parameters": {"table_path": str(table), "measure": measure}},
        "fatigue_node": {"ros__parameters": fatigue},
    }
    if dashboard:
        params["dashboard_node"] = {"ros__parameters": {"port": 0}}
    path = directory / f"graph_rate{rate:g}{'_dashboard' if dashboard else ''}.yaml"
    path.write_text(yaml.safe_dump(params, sort_keys=False))
    return path


# ---------------------------------------------------------------------------- measuring
class Timeline:
    """Publication times per force sequence and the fatigue states seen, on time.monotonic()."""

    def __init__(self, cpu_clock: Callable[[], dict[str, float]] | None = None) -> None:
        self.cpu_clock = cpu_clock   # CPU seconds so far per process of the graph (CpuClock)
        self.cpu_at_first: dict[str, float] | None = None
        self.cpu_s: dict[str, float] = {}   # from the first publication to the end of the run
        self.published: dict[int, float] = {}
        self.accepted: dict[int, float] = {}   # in-process only: fatigue monitor accepted
        self.states: list[tuple[float, int, int, int, int]] = []  # t, accepted, last seq, gaps, rejected

    def publication(self, sequence: int) -> None:
        """A force block went out now (the first one also starts the CPU count)."""
        if self.cpu_at_first is None and self.cpu_clock is not None:
            self.cpu_at_first = self.cpu_clock()
        self.published.setdefault(sequence, time.monotonic())

    def cpu_since_first(self) -> dict[str, float]:
        """CPU seconds per process of the graph since the first publication ({} if unknown)."""
        if self.cpu_at_first is None:
            return {}
        now = self.cpu_clock()
        return {name: now[name] - self.cpu_at_first.get(name, 0.0) for name in now}

    def covered_at(self) -> dict[int, float]:
        """For each force sequence, the arrival time of the first state that includes it."""
        out, upto = {}, 0
        for t, accepted, last, _gaps, _rejected in self.states:
            if accepted == 0:
                continue
            while upto <= last:
                out.setdefault(upto, t)
                upto += 1
        return out

    def latencies(self, first_counted: int) -> tuple[np.ndarray, np.ndarray]:
        """(to state, to accept) latencies [s] of the counted blocks."""
        covered = self.covered_at()
        seqs = [s for s in sorted(self.published) if s >= first_counted]
        missing = [s for s in seqs if s not in covered]
        if missing:
            raise RuntimeError(f"{len(missing)} blocks never reached a fatigue state (first {missing[0]})")
        state = np.array([covered[s] - self.published[s] for s in seqs])
        accept = np.array([self.accepted[s] - self.published[s] for s in seqs if s in self.accepted])
        return state, accept

    def check_complete(self, n_blocks: int, warmup_blocks: int) -> None:
        """The last state covers every block; none lost or rejected after the warm-up.

        A block published before DDS discovery between two nodes has completed is lost
        without a gap being counted (the receiver's first block is simply a later one):
        allowed only within the uncounted warm-up.
        """
        if not self.states:
            raise RuntimeError("no fatigue state received")
        _t, accepted, last, gaps, rejected = self.states[-1]
        first = last - accepted + 1
        if last != n_blocks - 1 or gaps or rejected or first > warmup_blocks:
            raise RuntimeError(f"incomplete run: {accepted}/{n_blocks} accepted (from {first}), last sequence "
                               f"{last}, {gaps} gaps, {rejected} rejected")

    def span_s(self) -> float:
        """Wall time [s] from the first publication to the state covering the last block."""
        return self.covered_at()[max(self.published)] - min(self.published.values())

    def last_covered(self) -> int:
        """Highest sequence included in a received state (-1: none)."""
        if not self.states or self.states[-1][1] == 0:
            return -1
        return self.states[-1][2]


def observer_node(context, timeline: Timeline, forces: bool = False):
    """A node that records every FatigueState's arrival time (and, with ``forces``, every
    force block's arrival as its publication: the graph across processes). It takes them as
    their CDR bytes, read by bogie_recording's CDR reader (the dashboard's ``cdr_decoder``),
    the arrival time taken first: a rosidl message built in Python cost the benchmark's
    process 117 us per force block and 163 us per state, against 28 and 48."""
    from bogie_common import topics
    from bogie_common.qos import BLOCK_QOS, STATE_QOS
    from bogie_dashboard.dashboard_node import cdr_decoder
    from bogie_msgs.msg import FatigueState, ForceBlock
    from rclpy.node import Node

    node = Node("bench_state_observer", context=context)
    decode_state, decode_forces = cdr_decoder(FatigueState), cdr_decoder(ForceBlock)

    def on_state(data):
        arrival, msg = time.monotonic(), decode_state(data)
        timeline.states.append((arrival, msg.blocks_accepted, msg.last_sequence, msg.sequence_gaps,
                                msg.blocks_rejected))

    def on_forces(data):
        timeline.publication(decode_forces(data).sequence)

    node.create_subscription(FatigueState, topics.FATIGUE_STATE, on_state, STATE_QOS, raw=True)
    if forces:
        node.create_subscription(ForceBlock, topics.FORCES, on_forces, BLOCK_QOS, raw=True)
    return node


def time_publisher(publisher, timeline: Timeline) -> None:
    """Wrap ``publisher.publish`` so that it records when each block goes out."""
    publish = publisher.publish

    def timed(msg):
        timeline.publication(msg.sequence)
        publish(msg)

    publisher.publish = timed


def time_acceptance(fatigue_node, timeline: Timeline) -> None:
    """Wrap the fatigue monitor's ``accept`` to record when each stress block is in the state."""
    accept = fatigue_node.monitor.accept

    def timed(block, *args, **kwargs):
        result = accept(block, *args, **kwargs)
        timeline.accepted[getattr(block, "sequence", block)] = time.monotonic()   # a BlockId, or a sequence
        return result

    fatigue_node.monitor.accept = timed


def n_blocks_of(duration_s: float) -> int:
    return int(np.ceil(duration_s * SAMPLE_RATE_HZ / BLOCK_SIZE))


class DashboardPoller:
    """A thread asking the dashboard for ``/state.json`` every DASHBOARD_PERIOD_S; response times."""

    def __init__(self, url: str):
        self.url = url.rstrip("/") + "/state.json"
        self.times: list[float] = []
        self.errors = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll, daemon=True)
        self._thread.start()

    def _poll(self) -> None:
        while not self._stop.wait(DASHBOARD_PERIOD_S):
            start = time.monotonic()
            try:
                with urllib.request.urlopen(self.url, timeout=10.0) as response:
                    response.read()
            except OSError:
                self.errors += 1
                continue
            self.times.append(time.monotonic() - start)

    def stop(self) -> "DashboardPoller":
        self._stop.set()
        self._thread.join()
        return self


class Cores:
    """CPU affinity of this process (and so of the processes it starts) for a ``with`` block."""

    def __init__(self, n: int | None):
        self.n = n

    def __enter__(self):
        self.saved = os.sched_getaffinity(0)
        if self.n is not None:
            os.sched_setaffinity(0, set(sorted(self.saved)[:self.n]))
        return self

    def __exit__(self, *exc):
        os.sched_setaffinity(0, self.saved)


def process_cpu_s(pid: int) -> float:
    """CPU seconds (user + system) process ``pid`` has used so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class CpuClock:
    """CPU seconds so far of this process ("runner") and of each node process of ``graph``
    (a ProcessGraph; none for a Graph, whose nodes are in this process): load-proof where wall
    time is not (another job's share of the cores stretches wall time, not CPU time)."""

    def __init__(self, graph=None):
        self.graph = graph

    def __call__(self) -> dict[str, float]:
        out = {"runner": time.process_time()}
        for name, process in getattr(self.graph, "processes", {}).items():
            try:
                out[name] = process_cpu_s(process.pid)
            except (OSError, IndexError, ValueError):   # ended
                pass
        return out


@dataclass
class Run:
    """What one configuration's run measured: its timeline (with the CPU seconds per process,
    ``Timeline.cpu_s``) and the dashboard's response times."""

    timeline: Timeline
    dashboard: DashboardPoller | None = None


def run_to_end(graph, timeout_s: float, dashboard_url: str | None, what: str,
               timeline: Timeline) -> DashboardPoller | None:
    """Run ``graph`` (a Graph or a ProcessGraph) until drained, the dashboard (if any) asked
    all along; its poller. RuntimeError if not finished within ``timeout_s`` (saying how far
    the fatigue states got: a stall or only slow)."""
    poller = DashboardPoller(dashboard_url) if dashboard_url else None
    try:
        if not graph.run(timeout_s=timeout_s, settle_s=0.3):
            raise RuntimeError(f"{what}: not finished within {timeout_s} s ({timeline.last_covered() + 1} of "
                               f"{len(timeline.published)} published blocks in a fatigue state)")
        timeline.cpu_s = timeline.cpu_since_first()
    finally:
        if poller is not None:
            poller.stop()
    return poller


# ------------------------------------------------------------------------- one process
def run_in_process(params: Path, executor: str, duration_s: float, timeout_s: float, cores: int | None = None,
                   dashboard: bool = False) -> Run:
    """Graph(params, executor) to the end (drained) on ``cores`` cores; the timeline."""
    from bogie_bringup.graph import Graph

    timeline = Timeline(CpuClock())
    with Cores(cores), Graph(params, domain_id=next_domain_id(), executor=executor) as graph:
        observer = observer_node(graph.context, timeline)
        graph.executor.add_node(observer)
        time_publisher(graph.source.pub, timeline)
        time_acceptance(graph.nodes["fatigue_node"], timeline)
        # The replay's clock started when it was built; the other nodes took a while to build
        # after it. Restart it so that blocks go out at 1x from now, not in a catch-up burst.
        graph.source.restart_clock()
        poller = run_to_end(graph, timeout_s, graph.nodes["dashboard_node"].url if dashboard else None,
                            f"in-process {executor}", timeline)
    observer.destroy_node()  # after the executor is shut down: no callback in flight
    timeline.check_complete(n_blocks_of(duration_s), WARMUP_BLOCKS)
    return Run(timeline, poller)


# --------------------------------------------------------------------- across processes
def run_across_processes(params: Path, duration_s: float, timeout_s: float, log_dir: Path,
                         cores: int | None = None, dashboard: bool = False, executor: str = "single",
                         tuned: bool = True) -> Run:
    """ProcessGraph(params) (``bogie run --processes``) to the end on ``cores`` cores; the
    observer in this process takes the force blocks' arrival as their publication. ``tuned``
    False: the node processes on Fast DDS's and glibc's defaults (``process_graph.node_environment``)."""
    from bogie_bringup.process_graph import ProcessGraph

    timeline = Timeline()
    with Cores(cores), ProcessGraph(params, domain_id=next_domain_id(), log_dir=log_dir,
                                    executor=executor, tuned=tuned) as graph:
        timeline.cpu_clock = CpuClock(graph)
        observer = observer_node(graph.context, timeline, forces=True)
        graph.executor.add_node(observer)
        graph.start()
        poller = run_to_end(graph, timeout_s, graph.dashboard_url() if dashboard else None,
                            f"across processes (logs in {log_dir})", timeline)
        graph.executor.remove_node(observer)
        observer.destroy_node()
    timeline.check_complete(n_blocks_of(duration_s), WARMUP_BLOCKS)
    return Run(timeline, poller)


# ---------------------------------------------------------------------------- one hop
HOP_BLOCKS = {100: (300, 0.01), 1000: (60, 0.1)}   # samples per block: (blocks, period [s]), live at 1x


def hop_publisher(domain_id: int, n_blocks: int, period_s: float, samples: int) -> None:
    """Publish ``n_blocks`` StressBlocks of ``samples`` x HOTSPOTS, one every ``period_s``, each
    stamped with the wall clock (the subscriber's latency); print the process's CPU per block."""
    import json

    import rclpy
    from bogie_common.message_arrays import set_array
    from bogie_common.qos import BLOCK_QOS
    from bogie_msgs.msg import StressBlock

    rclpy.init(domain_id=domain_id)
    node = rclpy.create_node("bench_hop_publisher")
    pub = node.create_publisher(StressBlock, "/bench/hop", BLOCK_QOS)
    while pub.get_subscription_count() < 1:
        time.sleep(0.01)
    time.sleep(0.5)
    data = np.random.default_rng(0).normal(0.0, 1e8, samples * HOTSPOTS)
    cpu0, t0 = time.process_time(), time.monotonic()
    for i in range(n_blocks):
        msg = StressBlock(n_samples=samples, sequence=i, element_ids=list(range(HOTSPOTS)))
        set_array(msg, "data_pa", data, "d")
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(time.time_ns(), 10 ** 9)
        pub.publish(msg)
        time.sleep(max(0.0, t0 + (i + 1) * period_s - time.monotonic()))
    print(json.dumps({"publisher_cpu_s": (time.process_time() - cpu0) / n_blocks}), flush=True)
    time.sleep(1.0)
    node.destroy_node()
    rclpy.shutdown()


def hop_subscriber(domain_id: int, n_blocks: int) -> None:
    """Receive the publisher's blocks on an EventsExecutor; print latency and CPU per block."""
    import json

    import rclpy
    from bogie_common.node_main import make_executor
    from bogie_common.qos import BLOCK_QOS
    from bogie_msgs.msg import StressBlock

    rclpy.init(domain_id=domain_id)
    node = rclpy.create_node("bench_hop_subscriber")
    latency, cpu0 = [], []

    def on_block(msg):
        latency.append(time.time_ns() - msg.header.stamp.sec * 10 ** 9 - msg.header.stamp.nanosec)
        if not cpu0:
            cpu0.append(time.process_time())

    node.create_subscription(StressBlock, "/bench/hop", on_block, BLOCK_QOS)
    executor = make_executor("events")
    executor.add_node(node)
    deadline = time.monotonic() + 120.0
    while len(latency) < n_blocks and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    counted = np.array(latency[10:] or latency or [np.nan]) / 1e9   # the first 10: discovery, warm-up
    cpu_s = (time.process_time() - cpu0[0]) / (len(latency) - 1) if len(latency) > 1 else np.nan
    print(json.dumps({"received": len(latency), "subscriber_cpu_s": cpu_s, "p50_s": float(np.percentile(counted, 50)),
                      "p99_s": float(np.percentile(counted, 99))}), flush=True)
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown()


def hop(samples: int, tuned: bool) -> dict:
    """One hop of stress blocks between two processes (``--hop-role``), the node processes'
    environment (``tuned``) or Fast DDS's and glibc's defaults; their figures."""
    import json
    import subprocess

    from bogie_bringup.process_graph import node_environment

    n_blocks, period_s = HOP_BLOCKS[samples]
    env = node_environment(dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE=os.environ.get(
        "ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")), tuned=tuned)
    domain = str(next_domain_id())
    me = [sys.executable, __file__, "--hop-role"]
    roles = [subprocess.Popen(me + ["sub", domain, str(n_blocks)], env=env, stdout=subprocess.PIPE, text=True),
             subprocess.Popen(me + ["pub", domain, str(n_blocks), str(period_s), str(samples)], env=env,
                              stdout=subprocess.PIPE, text=True)]
    out = {}
    for role in roles:
        text, _ = role.communicate(timeout=300)
        out.update(json.loads(next(line for line in text.splitlines() if line.startswith("{"))))
    out["sent"] = n_blocks
    return out


def print_hops(rounds: int = 2) -> None:
    """The hop for blocks of 100 and 1000 samples, each environment in turn, ``rounds`` times."""
    import subprocess

    print(f"One hop: a publisher process -> an EventsExecutor subscriber process, StressBlocks of {HOTSPOTS:,} "
          f"hotspots, RELIABLE KEEP_LAST 100, live; load average {os.getloadavg()[0]:.2f}")
    print(f"{'samples/block':>13} {'MB':>5} {'environment':<24} {'p50 [ms]':>9} {'p99 [ms]':>9} "
          f"{'pub CPU/blk':>11} {'sub CPU/blk':>11}")
    for samples in HOP_BLOCKS:
        for _ in range(rounds):
            for tuned in (True, False):
                label = "node_environment" if tuned else UNTUNED
                try:
                    r = hop(samples, tuned)
                except (StopIteration, OSError, ValueError, subprocess.TimeoutExpired) as failure:
                    print(f"{samples:13d} {label:<24} NO: {failure}")
                    continue
                lost = r["sent"] - r["received"]   # RELIABLE, KEEP_LAST 100: a writer's history overflows
                print(f"{samples:13d} {samples * HOTSPOTS * 8 / 1e6:5.2f} {label:<24} {ms(r['p50_s'])} "
                      f" {ms(r['p99_s'])} {ms(r['publisher_cpu_s'])}    {ms(r['subscriber_cpu_s'])}"
                      + (f"   NO: {lost} of {r['sent']} blocks lost" if lost else ""), flush=True)



# --------------------------------------------------------------------------- stage costs
def stage_costs(params: Path, log: Path, n_blocks: int = 30) -> list[tuple[str, float]]:
    """Per-block cost [s] of each node's work, called directly (no DDS, no executor).

    The nodes are built as in the graph; their publishers are replaced by a list so that
    only the callbacks' own work (including building the outgoing message) is timed.
    """
    import rclpy
    from bogie_dynamics.force_log import read_blocks
    from bogie_common.stream_integrity import BlockId
    from bogie_dynamics.ros_blocks import to_msg
    from bogie_fatigue.fatigue_node import FatigueNode
    from bogie_stress.stress_node import StressNode
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=next_domain_id(), args=["--ros-args", "--params-file", str(params)])
    try:
        stress, fatigue = StressNode(context=context), FatigueNode(context=context)
        blocks = [to_msg(b, BlockId("/bench", "bench-run", i), "leading_bogie")
                  for i, b in zip(range(n_blocks + 1), read_blocks(log, BLOCK_SIZE))]
        out = []
        stress._stress_pub.publish = out.append
        stress._on_forces(blocks[0])
        fatigue._on_stress(out[0])  # numba cache load, first-block set-up
        t0 = time.perf_counter()
        for block in blocks[1:]:
            stress._on_forces(block)
        t1 = time.perf_counter()
        fatigue._publish_state_if_due = lambda: None   # the state after each block, timed on its own
        state_s = 0.0
        for block in out[1:]:
            fatigue._on_stress(block)
            t = time.perf_counter()
            state = fatigue.state_bytes()   # what goes out after a block
            state_s += time.perf_counter() - t
        t2 = time.perf_counter()
        # the stress node publishes CDR bytes: rclpy's StressBlock of them for the wire rows
        from bogie_msgs.msg import FatigueState, StressBlock
        from rclpy.serialization import deserialize_message
        wire = wire_costs([deserialize_message(b, StressBlock) for b in out[1:]],
                          [deserialize_message(state, FatigueState)] * n_blocks)
        costs = [("stress_node: superpose + StressBlock", (t1 - t0) / n_blocks),
                 ("fatigue_node: rainflow + Miner (accept)", (t2 - t1 - state_s) / n_blocks),
                 ("fatigue_node: FatigueState as CDR bytes (after each block)", state_s / n_blocks),
                 *wire]
        stress.destroy_node()
        fatigue.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    return costs


def wire_costs(blocks, states, rounds: int = 3) -> list[tuple[str, float]]:
    """CPU time per message [s] of rclpy's serialisation and deserialisation of the stress node's
    blocks and the fatigue node's states, beside layouts the messages do not have (best of
    ``rounds`` rounds, the variants taken in turn in each round, so that the machine's load
    and the allocator's state fall on all of them alike; the calling thread's CPU time, which
    leaves out the kernels' idle pool threads).

    * StressBlock as published, and without its joined names (what the names still cost);
    * before issue 17 (``string[] points``, ``string[] labels``): a ForceBlock with the same
      2,000 names in its ``string[] channel_names`` and the same float64 data has that wire
      layout (names, then the samples);
    * float32 stress (issue 17 item 5, not adopted): a ContactForceBlock (``float32[]``) with
      the block's joined names in ``channel_names`` and the samples converted to float32 (the
      conversion counted with the serialisation);
    * FatigueState as published, and before issue 17 (emulated as the stress block is: its
      names in a ForceBlock's ``channel_names``, its eight float64[] fields in ``data_n``).
    Then the rainflow + Miner push of a fresh counter on the float64 samples and on the same
    samples as float32 (after an untimed push that compiles the float32 kernels)."""
    from bogie_common.hotspot_names import hotspot_names
    from bogie_common.message_arrays import set_array
    from bogie_fatigue.fatigue_node import STATE_ARRAYS
    from bogie_fatigue.model_config import build_model
    from bogie_fatigue.rainflow import StreamingRainflow
    from bogie_msgs.msg import ContactForceBlock, FatigueState, ForceBlock, StressBlock
    from rclpy.serialization import deserialize_message, serialize_message

    names = [n for part in hotspot_names(blocks[0]) for n in part]
    bare, legacy = [], []
    for msg in blocks:
        nameless = StressBlock(n_samples=msg.n_samples, element_ids=msg.element_ids)
        set_array(nameless, "data_pa", msg.data_pa, "d")
        bare.append(nameless)
        old = ForceBlock(channel_names=names, n_samples=msg.n_samples)
        set_array(old, "data_n", msg.data_pa, "d")
        legacy.append(old)

    def float32_wire(msg):
        narrow = ContactForceBlock(channel_names=[msg.points_joined, msg.labels_joined], n_samples=msg.n_samples)
        set_array(narrow, "data_n", np.frombuffer(msg.data_pa, dtype=np.float64).astype(np.float32), "f")
        return serialize_message(narrow)

    state_names = [n for part in hotspot_names(states[0]) for n in part]
    old_states = []
    for state in states:      # its 8 float64[] per hotspot as one array: the same bytes on the wire
        old = ForceBlock(channel_names=state_names)
        set_array(old, "data_n", np.concatenate([np.frombuffer(getattr(state, f), dtype=np.float64)
                                                 for f in STATE_ARRAYS]), "d")
        old_states.append(old)
    variants = {"StressBlock": (blocks, serialize_message, StressBlock),
                "no names": (bare, serialize_message, StressBlock),
                "before": (legacy, serialize_message, ForceBlock),
                "float32": (blocks, float32_wire, ContactForceBlock),
                "FatigueState": (states, serialize_message, FatigueState),
                "FatigueState before": (old_states, serialize_message, ForceBlock)}
    best, size = {}, {}
    for _ in range(rounds):
        for name, (messages, serialize, message_type) in variants.items():
            ser_s = de_s = 0.0
            for m in messages:      # one at a time, as a hop handles them
                t0 = time.thread_time()
                wire = serialize(m)
                t1 = time.thread_time()
                deserialize_message(wire, message_type)
                t2 = time.thread_time()
                ser_s, de_s = ser_s + t1 - t0, de_s + t2 - t1
            ser, de = best.get(name, (math.inf, math.inf))
            best[name] = (min(ser, ser_s / len(messages)), min(de, de_s / len(messages)))
            size[name] = len(wire)
    data = [np.frombuffer(m.data_pa, dtype=np.float64).reshape(m.n_samples, -1) for m in blocks]
    push_s = {}
    for dtype in (np.float64, np.float32):
        typed = [d.astype(dtype) for d in data]
        StreamingRainflow(data[0].shape[1], model=build_model({})).push(typed[0])   # compiled for dtype, untimed
        stream = StreamingRainflow(data[0].shape[1], model=build_model({}))
        t = time.perf_counter()
        for d in typed:
            stream.push(d)
            stream.damage_with_residue
        push_s[dtype] = (time.perf_counter() - t) / len(blocks)
    return [(f"StressBlock serialize ({size['StressBlock'] / 1e6:.2f} MB), CPU", best["StressBlock"][0]),
            ("StressBlock deserialize, CPU", best["StressBlock"][1]),
            ("  the same without the joined names: serialize", best["no names"][0]),
            ("  ... and deserialize", best["no names"][1]),
            ("  before issue 17 (2,000 string[] names): serialize", best["before"][0]),
            ("  ... and deserialize", best["before"][1]),
            (f"  float32 data (not adopted): convert + serialize ({size['float32'] / 1e6:.2f} MB)",
             best["float32"][0]),
            ("  ... and deserialize", best["float32"][1]),
            ("  rainflow + Miner push, fresh counter: float64 (wall)", push_s[np.float64]),
            ("  ... the same samples as float32 (wall)", push_s[np.float32]),
            (f"FatigueState serialize ({size['FatigueState'] / 1e3:.0f} kB), CPU", best["FatigueState"][0]),
            ("FatigueState deserialize (observer), CPU", best["FatigueState"][1]),
            ("  before issue 17 (2,000 string[] names): serialize", best["FatigueState before"][0]),
            ("  ... and deserialize", best["FatigueState before"][1])]


# ------------------------------------------------------------------------------- report
def machine() -> str:
    cpu = platform.processor() or "?"
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    load = os.getloadavg()
    return (f"{cpu}, {os.cpu_count()} cores (shared with other jobs: figures are noisy), load average "
            f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; Python {platform.python_version()}, "
            f"RMW {os.environ.get('RMW_IMPLEMENTATION', 'default (rmw_fastrtps_cpp)')}")


def node_settings() -> str:
    """What the graph runner sets in its node processes' environment, as it would now."""
    from bogie_bringup.process_graph import node_environment

    env = node_environment(dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE=os.environ.get(
        "ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")))
    keys = ("OPENBLAS_NUM_THREADS", "GLIBC_TUNABLES", "FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_BUILTIN_TRANSPORTS")
    return ", ".join(f"{key}={env[key]}" for key in keys if key in env)


def ms(x: float) -> str:
    return f"{x * 1e3:8.2f}"


def cpu_per_block(run: Run, duration_s: float) -> str:
    """CPU [ms] per block of every process of the graph together (the benchmark's own process,
    with the observer, included), from the first publication to the end."""
    cpu = run.timeline.cpu_s
    return f"{ms(sum(cpu.values()) / n_blocks_of(duration_s))}" if cpu else f"{'-':>8}"


def cpu_breakdown(label: str, run: Run, duration_s: float) -> str:
    """CPU [ms] per block of each process, for a graph across processes ('' in one process)."""
    cpu = run.timeline.cpu_s
    if len(cpu) < 2:
        return ""
    parts = ", ".join(f"{name} {cpu[name] * 1e3 / n_blocks_of(duration_s):.2f}" for name in cpu)
    return f"  {label}: CPU per block by process [ms]: {parts}"


def latency_row(label: str, run: Run, duration_s: float) -> str:
    state, accept = run.timeline.latencies(WARMUP_BLOCKS)
    ok = np.percentile(state, 50) <= TARGET_P50_S and np.percentile(state, 99) <= TARGET_P99_S
    acc = (f"{ms(np.percentile(accept, 50))} {ms(np.percentile(accept, 99))}" if len(accept)
           else f"{'-':>8} {'-':>8}")
    return (f"{label:<44} {len(state):6d} {ms(np.percentile(state, 50))} {ms(np.percentile(state, 99))} "
            f"{ms(state.max())} {acc} {cpu_per_block(run, duration_s)}   {'yes' if ok else 'NO'}")


def speed_row(label: str, cores: int, run: Run, afap_s: float) -> tuple[str, float]:
    wall = run.timeline.span_s()
    speedup = afap_s / wall
    d = np.array(run.dashboard.times) if run.dashboard is not None else np.zeros(0)
    dash = (f"{ms(np.percentile(d, 50))} {ms(np.percentile(d, 95))} {ms(d.max())} {d.size:5d}"
            if d.size else f"{'-':>8} {'-':>8} {'-':>8} {0:5d}")
    dash_ok = run.dashboard is None or (d.size and np.percentile(d, 95) <= TARGET_DASHBOARD_P95_S)
    ok = speedup >= TARGET_SPEEDUP and dash_ok
    return (f"{label:<44} {cores:5d} {wall:9.2f} {speedup:12.2f} {n_blocks_of(afap_s) / wall:9.1f} "
            f"{cpu_per_block(run, afap_s)} {dash}   {'yes' if ok else 'NO'}"), speedup


def survived(measure: Callable):
    """(``measure()``, None), or (None, why it failed: a stall, a lost or missing block, nodes
    that did not come up): one configuration's failure is a row of the table saying so, and
    the benchmark goes on with the next."""
    try:
        return measure(), None
    except RuntimeError as failure:
        print(f"  failed: {failure}", flush=True)
        return None, " ".join(str(failure).split())


def failed_row(label: str, reason: str) -> str:
    return f"{label:<44} NO: {reason}"


def print_costs(costs: list[tuple[str, float]]) -> None:
    print(f"Work per block of {BLOCK_SIZE} samples x {HOTSPOTS:,} hotspots, called directly (no DDS) [ms]; load "
          f"average {os.getloadavg()[0]:.2f}")
    for label, cost in costs:
        print(f"  {label:<44} {ms(cost)}")


def main(argv=None) -> int:
    global SAMPLE_RATE_HZ, WARMUP_BLOCKS, BLOCK_SIZE
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--hop-role"]:   # a process of ``hop``
        role, *values = argv[1:]
        (hop_publisher if role == "pub" else hop_subscriber)(*(float(v) if "." in v else int(v) for v in values))
        return 0
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="10 s live runs, 20 s of forces as fast as possible")
    parser.add_argument("--live-s", type=float, help="force time of each live run [s]")
    parser.add_argument("--afap-s", type=float, help="force time of each as-fast-as-possible run [s]")
    parser.add_argument("--state-rate-hz", type=float,
                        help="fatigue_node publish_rate_hz (at most this many states a second; default: one per "
                             "block of forces, so that every live block gets its own state)")
    parser.add_argument("--measure", default="signed_von_mises",
                        help="stress_node measure (default: the default scenario's signed_von_mises)")
    parser.add_argument("--skip-processes", action="store_true", help="only the in-process runs")
    parser.add_argument("--skip-in-process", action="store_true", help="only the runs across processes")
    parser.add_argument("--hop", action="store_true",
                        help="only one hop of stress blocks between two processes, with the node processes' "
                             f"environment and on '{UNTUNED}', in turns, then stop")
    parser.add_argument("--skip-untuned", action="store_true",
                        help=f"no rows '{UNTUNED}' (node processes on Fast DDS's and glibc's own defaults)")
    parser.add_argument("--multi", action="store_true", help="also rclpy's MultiThreadedExecutor in one process")
    parser.add_argument("--executors", default="events,single",
                        help="executors of the graph and its node processes, comma-separated (default "
                             "events,single: the graph runner's default, then rclpy's SingleThreadedExecutor, the "
                             "default before; the first one also runs on 1 core and without the dashboard)")
    parser.add_argument("--block-size", type=int, default=BLOCK_SIZE,
                        help=f"samples per force block (default {BLOCK_SIZE}: {BLOCK_SIZE / SIMULATED_RATE_HZ * 1e3:g} "
                             "ms at 10 kHz)")
    parser.add_argument("--work-only", action="store_true",
                        help="only the work per block (each node's callback called directly, no DDS), then stop")
    parser.add_argument("--sample-rate-hz", type=float, default=SIMULATED_RATE_HZ,
                        help="rate of the replayed forces (default 10000; 1000: the former benchmark's, decimated)")
    args = parser.parse_args(argv)
    SAMPLE_RATE_HZ = args.sample_rate_hz
    BLOCK_SIZE = args.block_size
    WARMUP_BLOCKS = int(WARMUP_S * SAMPLE_RATE_HZ / BLOCK_SIZE)
    if args.state_rate_hz is None:
        args.state_rate_hz = SAMPLE_RATE_HZ / BLOCK_SIZE
    live_s = args.live_s or (10.0 if args.quick else 30.0)
    afap_s = args.afap_s or (20.0 if args.quick else 60.0)
    cores = len(os.sched_getaffinity(0))
    if args.hop:
        print_hops()
        return 0

    table = hotspot_table()
    live_log, afap_log = force_log(live_s), force_log(afap_s)
    work = Path(tempfile.mkdtemp(prefix="bench_graph_"))
    live_params = write_params(work, live_log, table, 1.0, args.state_rate_hz, args.measure, dashboard=False)
    afap_params = write_params(work, afap_log, table, 0.0, args.state_rate_hz, args.measure, dashboard=True)
    load_before = os.getloadavg()

    print("stage costs ...", flush=True)
    costs = stage_costs(live_params, live_log, n_blocks=min(30, n_blocks_of(live_s) - 1))
    if args.work_only:
        print_costs(costs)
        return 0
    executors = tuple(dict.fromkeys(args.executors.split(","))) + (("multi",) if args.multi else ())
    first = executors[0]
    live_runs = [(f"one process, {executor}",
                  lambda executor=executor: run_in_process(live_params, executor, live_s, live_s * 3 + 60))
                 for executor in executors]
    afap_runs = [(f"one process, {executor}", n,
                  lambda executor=executor, n=n: run_in_process(afap_params, executor, afap_s, afap_s * 10 + 120,
                                                                cores=n, dashboard=True))
                 for executor in executors for n in (sorted({1, cores}) if executor == first else (cores,))]
    # Without the dashboard: what the dashboard's share of the one process costs the graph.
    afap_bare = write_params(work, afap_log, table, 0.0, args.state_rate_hz, args.measure, dashboard=False)
    afap_runs.append((f"one process, {first}, no dashboard", cores,
                      lambda: run_in_process(afap_bare, first, afap_s, afap_s * 10 + 120, cores=cores)))
    if args.skip_in_process:
        live_runs, afap_runs = [], []
    if not args.skip_processes:
        node_executors = [executor for executor in executors if executor != "multi"]
        live_runs += [(f"across processes, {executor}",
                       lambda executor=executor: run_across_processes(live_params, live_s, live_s * 3 + 60,
                                                                      work / f"live_{executor}", executor=executor))
                      for executor in node_executors]
        afap_runs += [(f"across processes, {executor}", n,
                       lambda n=n, executor=executor: run_across_processes(
                           afap_params, afap_s, afap_s * 10 + 120, work / f"afap{n}_{executor}", cores=n,
                           dashboard=True, executor=executor))
                      for executor in node_executors
                      for n in (sorted({1, cores}) if executor == first else (cores,))]
        # Without the dashboard, beside the one process's row: the two modes' own costs.
        afap_runs.append((f"across processes, {first}, no dashboard", cores, lambda: run_across_processes(
            afap_bare, afap_s, afap_s * 10 + 120, work / "afap_bare", cores=cores, executor=first)))
    if not args.skip_processes and not args.skip_untuned:
        # The node processes' transport and allocator (process_graph.node_environment) against
        # Fast DDS's and glibc's defaults, in the same run.
        untuned = f"across processes, {first}, {UNTUNED}"
        live_runs.append((untuned, lambda: run_across_processes(live_params, live_s, live_s * 3 + 60,
                                                                work / "live_untuned", executor=first, tuned=False)))
        afap_runs.append((untuned, cores, lambda: run_across_processes(
            afap_params, afap_s, afap_s * 10 + 120, work / "afap_untuned", cores=cores, dashboard=True,
            executor=first, tuned=False)))
    lat_rows, speed_rows, speedups, breakdowns = [], [], {}, []
    for label, run in live_runs:
        print(f"live, {label} ...", flush=True)

        def measure(label=label, run=run):
            result = run()
            breakdowns.append(cpu_breakdown(f"live, {label}", result, live_s))
            return latency_row(label, result, live_s)
        row, failure = survived(measure)
        lat_rows.append(row or failed_row(label, failure))
    for label, n, run in afap_runs:
        print(f"as fast as possible, {label}, {n} core(s) ...", flush=True)

        def measure(label=label, n=n, run=run):
            result = run()
            breakdowns.append(cpu_breakdown(f"as fast as possible, {label}, {n} core(s)", result, afap_s))
            return speed_row(label, n, result, afap_s)
        result, failure = survived(measure)
        speed_rows.append(result[0] if result else failed_row(f"{label} ({n} cores)", failure))
        if result:
            speedups[label, n] = result[1]

    print()
    print(f"bench_graph: replay -> stress ({HOTSPOTS} hotspots, {args.measure}) -> fatigue; forces at "
          f"{SAMPLE_RATE_HZ:g} Hz in blocks of {BLOCK_SIZE} ({BLOCK_SIZE / SAMPLE_RATE_HZ:g} s per block)")
    print(f"machine: {machine()}; load average at the start {load_before[0]:.2f} {load_before[1]:.2f} "
          f"{load_before[2]:.2f}")
    print(f"parameter files and node logs: {work}")
    print(f"node processes' environment (bogie_bringup.process_graph.node_environment; rows '{UNTUNED}': without "
          f"the last two): {node_settings()}")
    print(f"fatigue_node publish_rate_hz = {args.state_rate_hz:g}; no recorder; first {WARMUP_S:g} s of each live "
          f"run not counted; live runs {live_s:g} s of forces paced at 1x")
    print()
    print_costs(costs)
    print()
    print(f"Latency, live: force block published -> first FatigueState including it [ms]   (targets: p50 <= "
          f"{TARGET_P50_S * 1e3:g}, p99 <= {TARGET_P99_S * 1e3:g})")
    print(f"{'configuration':<44} {'blocks':>6} {'p50':>8} {'p99':>8} {'max':>8} {'acc p50':>8} {'acc p99':>8} "
          f"{'CPU/blk':>8}   target met")
    for row in lat_rows:
        print(row)
    print("  (acc = to the fatigue monitor having accepted the block, in-process only: no state timer in it; "
          "CPU/blk = CPU [ms] per block of every process of the graph together, this one included: what a "
          "loaded machine does not stretch)")
    print()
    print(f"Sustained speed, as fast as possible: {afap_s:g} s of forces ({n_blocks_of(afap_s)} blocks), with the "
          f"dashboard asked for /state.json every {DASHBOARD_PERIOD_S * 1e3:g} ms   (targets: >= {TARGET_SPEEDUP:g}x "
          f"real time, dashboard p95 <= {TARGET_DASHBOARD_P95_S * 1e3:g} ms)")
    print(f"{'configuration':<44} {'cores':>5} {'wall [s]':>9} {'x real time':>12} {'blocks/s':>9} "
          f"{'CPU/blk':>8} {'dash p50':>8} {'dash p95':>8} {'dash max':>8} {'asked':>5}   target met")
    for row in speed_rows:
        print(row)
    print()
    for line in filter(None, breakdowns):
        print(line)
    print(f"  (runner = the benchmark's process: the observer of forces and states, the counters, the dashboard "
          f"poller; real time needs at most {BLOCK_SIZE / SAMPLE_RATE_HZ * 1e3:g} ms of CPU per block per core "
          f"used, and {BLOCK_SIZE / SAMPLE_RATE_HZ * 1e3 / TARGET_SPEEDUP:.2f} ms for {TARGET_SPEEDUP:g}x)")
    for label in dict.fromkeys(label for label, _n in speedups):
        if (label, 1) in speedups and (label, cores) in speedups and cores > 1:
            print(f"scaling 1 -> {cores} cores, {label}: {speedups[label, cores] / speedups[label, 1]:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
