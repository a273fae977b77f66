"""The graph of one configuration with every node in its own process (``bogie run --processes``).

Each node named in the parameter file runs in a process of its own
(``python -m bogie_bringup.node_process <name> --ros-args --params-file FILE``: the node's
own parameters and shutdown, as its console entry point), so the source, the stress and
fatigue kernels, the recorder and the dashboard each have a core and a GIL of their own,
and the dashboard answers while the graph runs as fast as possible.

The run has the finish semantics of one process (``graph.Graph``): it is over when the
source has finished and every block it published has reached every node downstream, decided
by ``graph_counters.drained`` on the counters each node process publishes; the source is
held back by the same flow gate (``node_process``). Start: the nodes downstream first; the
source once they report and the stress publisher is matched by its subscribers, and it
waits for its own subscribers (``wait_for_subscribers``), so no block goes out before
every hop is connected. End: SIGINT to every process, source first (the fatigue node writes
its checkpoint, the recorder closes its bag); a process that failed is an error naming its
log. The runner's own node (the caller's, e.g. ``monitor.GraphMonitor``) lives in
``context`` and is spun by ``executor``, as with ``Graph``. The node processes run in
:func:`node_environment` (one BLAS thread; Fast DDS over shared memory with a segment that
takes a stress block whole; fixed glibc malloc thresholds).
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

import yaml

from bogie_common import topics
from bogie_common.node_main import GRAPH_EXECUTOR, localhost_discovery_by_default

from .allocator import GLIBC_TUNABLES
from .graph import CHAIN_NODES, FiniteRun, GraphConfigError, chain_overrides, executor_for, node_names_in
from .graph_counters import SOURCES, chain_node, matched_key

START_TIMEOUT_S = 300.0    # for every node process to report (imports, numba compiling on a cold start, DDS)
STOP_TIMEOUT_S = 20.0      # for a process to end after SIGINT (checkpoint, bag summary)
LOCAL_TRANSPORT_PROFILE = "fastdds_local.xml"   # in the package's share/config


def ros_argument(name: str, value) -> list[str]:
    """``-p name:=value`` with the value in YAML (what ``--ros-args -p`` parses)."""
    text = yaml.safe_dump(value, default_flow_style=True).strip()
    return ["-p", f"{name}:={text.removesuffix('...').strip()}"]


def local_transport_profile() -> Path:
    """The Fast DDS profile of a graph on one computer (``config/fastdds_local.xml``: shared
    memory only, a 32 MiB segment), as installed with the package."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("bogie_bringup")) / "config" / LOCAL_TRANSPORT_PROFILE


def node_environment(environ: dict, tuned: bool = True) -> dict:
    """The environment of the node processes: ``environ`` with, where it does not set them,

    * ``OPENBLAS_NUM_THREADS=1``: the kernels share their channels over their own threads
      (``threads``), and an idle OpenBLAS worker spins on a core for a while after every matrix
      product (the thesis measure's superposition), taking it from the other node processes;
    * with ``tuned`` (the default; False: Fast DDS's and glibc's own defaults, for comparison):
      ``GLIBC_TUNABLES`` with fixed malloc thresholds (``allocator``: a received 0.8 MB stress
      block no longer faults its pages in) and, while discovery stays on this computer
      (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) and neither ``FASTRTPS_DEFAULT_PROFILES_FILE``
      nor ``FASTDDS_BUILTIN_TRANSPORTS`` is set, the shared-memory profile
      (:func:`local_transport_profile`, once installed by ``make build``: stress blocks go
      whole, not in 64 kB fragments).
      bench/bench_graph.py measures both against the defaults in one run.
    """
    env = dict(environ)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    if tuned:
        env.setdefault("GLIBC_TUNABLES", GLIBC_TUNABLES)
        own_transport = {"FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_BUILTIN_TRANSPORTS"} & set(env)
        profile = local_transport_profile()
        if env.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST" and not own_transport and profile.is_file():
            env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    return env


class ProcessGraph(FiniteRun):
    """The nodes of one configuration, one process each; ``run()`` to the end as ``Graph.run``
    (``FiniteRun``), on the counters the node processes publish; ``tuned``: the node processes'
    environment of :func:`node_environment`."""

    def __init__(self, config_path, domain_id: int | None = None, overrides: dict | None = None,
                 extra_nodes: tuple[str, ...] = (), log_dir: Path | None = None, executor: str = GRAPH_EXECUTOR,
                 bogies: tuple[str, ...] = (), tuned: bool = True):
        import rclpy
        from rclpy.context import Context

        from bogie_common.node_main import make_executor

        from .node_process import CountersBoard

        self.config_path = Path(config_path)
        names = node_names_in(self.config_path, extra_nodes, overrides)
        self.source_name = next(name for name in names if name in SOURCES)
        #: Several bogies (``Graph``'s ``bogies``): a stress and a fatigue process per bogie in its
        #: namespace, keyed ``<bogie>/<node name>`` as in one process; the chains' namespaces.
        self.bogies = tuple(bogies)
        self.chains = self.bogies or ("",)
        self.overrides = chain_overrides(self.config_path, self.bogies, overrides) if self.bogies else (overrides or {})
        self.names = [chain_node(bogie, name) for name in names
                      for bogie in (self.bogies if self.bogies and name in CHAIN_NODES else ("",))]
        self.node_executor = executor   # of every node process (bogie_common.node_main.EXECUTORS)
        self.log_dir = Path(log_dir) if log_dir is not None else Path(tempfile.mkdtemp(prefix="bogie_processes_"))
        self.log_dir.mkdir(parents=True, exist_ok=True)
        localhost_discovery_by_default()      # before the environment is copied: the nodes run with it
        self.env = node_environment(dict(os.environ, **({"ROS_DOMAIN_ID": str(domain_id)} if domain_id is not None
                                                        else {})), tuned=tuned)
        self.context = Context()
        rclpy.init(context=self.context, **({"domain_id": domain_id} if domain_id is not None else {}))
        self.executor = make_executor(executor_for(executor, ()), self.context)
        self._node = rclpy.create_node("bogie_process_graph", context=self.context)
        self.executor.add_node(self._node)
        self.board = CountersBoard(self._node)
        self.processes: dict[str, subprocess.Popen] = {}
        self._logs = {}

    # ----------------------------------------------------------------------- processes
    def _start(self, name: str, extra: dict | None = None) -> None:
        """Start the process of node ``name`` (``<bogie>/<node name>``: in the bogie's namespace)."""
        params = {**self.overrides.get(name, {}), **(extra or {})}
        bogie, _, node = name.rpartition("/")
        command = [sys.executable, "-m", "bogie_bringup.node_process", name, "--graph", ",".join(self.names),
                   "--executor", executor_for(self.node_executor, (node,)),
                   "--ros-args", "--params-file", str(self.config_path)] + (["-r", f"__ns:=/{bogie}"] if bogie else [])
        for key, value in params.items():
            command += ros_argument(key, value)
        self._logs[name] = self.log_dir / f"{name.replace('/', '.')}.log"
        self.processes[name] = subprocess.Popen(command, env=self.env, stdout=self._logs[name].open("w"),
                                                stderr=subprocess.STDOUT, start_new_session=True)

    def counters(self) -> dict[str, dict]:
        """Every node's counters, as its process last published them."""
        return self.board.counters

    def _check(self) -> None:
        """Raise when a node process has ended before the run did (its log's last lines)."""
        for name, process in self.processes.items():
            if process.poll() is not None:
                tail = self._logs[name].read_text(errors="replace").strip().splitlines()[-5:]
                raise (GraphConfigError if process.returncode == 2 else RuntimeError)(
                    f"{name} exited with status {process.returncode} (log {self._logs[name]}): " + " | ".join(tail))

    def _spin_until(self, condition: Callable[[], bool], timeout_s: float, what: str) -> None:
        deadline = time.monotonic() + timeout_s
        while not condition():
            self._check()
            if time.monotonic() > deadline:
                raise RuntimeError(f"timed out after {timeout_s:g} s waiting for {what} (logs in {self.log_dir})")
            self.executor.spin_once(timeout_sec=0.02)

    def start(self, runner_subscribes_forces: bool = True) -> "ProcessGraph":
        """Start the nodes downstream, wait for them and their links, then the source.

        ``runner_subscribes_forces``: the caller's node subscribes to the forces (as
        ``GraphMonitor`` does): the source waits for it too.
        """
        downstream = [name for name in self.names if name != self.source_name]
        for name in downstream:
            self._start(name)
        counters = self.board.counters
        self._spin_until(lambda: all(name in counters for name in downstream), START_TIMEOUT_S,
                         f"the node processes {downstream}")
        recorder = counters.get("recorder_node", {})
        for bogie in self.chains:   # each chain's stress topic: its fatigue node and the recorder
            stress = chain_node(bogie, "stress_node")
            readers = (chain_node(bogie, "fatigue_node") in self.names) + ("takes_stress" in recorder)
            if stress in counters:
                self._spin_until(lambda: counters[stress].get(matched_key(topics.STRESS), 0) >= readers,  # noqa: B023
                                 START_TIMEOUT_S, f"the subscribers of {topics.absolute(topics.STRESS, '/' + bogie)}")
        # Each force topic (one per chain): its stress node, the recorder, the runner's monitor.
        force_readers = (chain_node(self.chains[0], "stress_node") in self.names) + ("takes_forces" in recorder) \
            + int(runner_subscribes_forces)
        self._start(self.source_name, {"wait_for_subscribers": force_readers})
        return self

    def dashboard_url(self, timeout_s: float = START_TIMEOUT_S) -> str:
        """The dashboard's URL, as its process reports it."""
        self._spin_until(lambda: "url" in self.board.counters.get("dashboard_node", {}), timeout_s, "the dashboard")
        return self.board.counters["dashboard_node"]["url"]

    # ------------------------------------------------------------------------- running
    def run(self, timeout_s: float | None = None, on_tick: Callable | None = None, settle_s: float = 0.2) -> bool:
        """Start (if not yet), then spin the runner's nodes until drained (True) or until
        ``timeout_s`` (False), as ``Graph.run``."""
        if self.source_name not in self.processes:
            self.start()
        return super().run(timeout_s, on_tick, settle_s)

    def close(self) -> dict[str, int]:
        """SIGINT to every process, the source first; their exit statuses (killed: -9)."""
        import rclpy

        order = [self.source_name] + [name for name in self.names if name != self.source_name]
        for name in order:
            process = self.processes.get(name)
            if process is not None and process.poll() is None:
                process.send_signal(signal.SIGINT)
        status = {}
        for name in order:
            process = self.processes.get(name)
            if process is None:
                continue
            try:
                status[name] = process.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                process.kill()
                status[name] = process.wait()
        self.executor.shutdown()
        self._node.destroy_node()
        if self.context.ok():
            rclpy.shutdown(context=self.context)
        return status

    def __enter__(self) -> "ProcessGraph":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
