"""Compose the monitoring graph in one process and run it to the end of a finite run.

The configuration is a standard ROS 2 parameter file keyed by node name
(``dynamics_node``, ``replay_node``, ``stress_node``, ``fatigue_node``,
``recorder_node``, ``dashboard_node``; ``/**/<name>`` for any namespace, see
``params_file``): the nodes named in it are created in one
rclpy Context initialised with ``--params-file`` (so each node reads its own
section, exactly as its console entry point would with ``--ros-args
--params-file``) and spun by one executor.

The executor is rclpy's EventsExecutor, or its SingleThreadedExecutor or
MultiThreadedExecutor on request (see the comment on executors below for why). A finite run is over when the
source (dynamics or replay) reports ``finished`` and every block it published has been
received along the damage path (source -> stress_node -> fatigue_node; the nodes'
counters, see docs/conventions.md), so nothing is cut off at the end. The source is held
back (``flow_gate``) while a hop of the damage path has MAX_BLOCKS_IN_FLIGHT blocks under
way: as fast as possible then means as fast as the slowest damage consumer, with bounded
queues.

Both bogies of the half vehicle (``bogies=("leading", "trailing")``, ``bogie run --bogies``):
the one dynamics simulation publishes each bogie's forces in its namespace (``bogie:
leading,trailing``), a stress -> fatigue chain runs in each namespace (``/leading``,
``/trailing``, as two_bogies.launch.xml runs them; the sections ``/**/stress_node`` apply to
both), each fatigue node with its own checkpoint (``checkpoint.path`` with the bogie's name
before the suffix: ``fatigue.leading.ckpt``), and one recorder and one dashboard in the root
namespace see both. The gate and the end of the run count every chain.

Monitoring never waits on recording: the recorder (and the dashboard) are not in the
gate, so a recorder that fails (disk full), subscribes late or is slow never holds the
damage path back. At the end of a finite run the runner gives a healthy recorder up to
RECORDER_GRACE_S to write the blocks still queued for it (until its block counts stop
changing for RECORDER_QUIET_S), so a bag of a finished run is complete.
"""
from __future__ import annotations

import importlib
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from bogie_common.node_main import (EXECUTORS, GRAPH_EXECUTOR, interrupt_between_callbacks,  # noqa: F401
                                    localhost_discovery_by_default, make_executor)
from bogie_common.parameters import check_parameter_file, check_values, load_parameter_file, node_names

from .graph_counters import (MAX_BLOCKS_IN_FLIGHT, RECORDER_GRACE_S, RECORDER_QUIET_S,  # noqa: F401
                             SOURCES, blocks_in_flight, chain_node, drained, node_counters, recorded_blocks)

# Node name in the parameter file -> "module:Class".
NODE_CLASSES = {
    "dynamics_node": "bogie_dynamics.dynamics_node:DynamicsNode",
    "replay_node": "bogie_dynamics.replay_node:ReplayNode",
    "stress_node": "bogie_stress.stress_node:StressNode",
    "fatigue_node": "bogie_fatigue.fatigue_node:FatigueNode",
    "recorder_node": "bogie_recording.recorder_node:RecorderNode",
    "dashboard_node": "bogie_dashboard.dashboard_node:DashboardNode",
}
#: The nodes of a bogie's chain: one of each per bogie, in the bogie's namespace.
CHAIN_NODES = ("stress_node", "fatigue_node")


# Executors (bogie_common.node_main.EXECUTORS). "events" (GRAPH_EXECUTOR, the default): rclpy's
# EventsExecutor, one thread, the wait and the dispatch in C++; bench/bench_graph.py measured
# less CPU per block than "single" (rclpy's SingleThreadedExecutor, whose wait set is rebuilt
# in Python on every spin). "multi": rclpy's MultiThreadedExecutor, callbacks on a thread pool;
# under the GIL its scheduling thread and its workers contend: bench/bench_graph.py measured
# (1,000 hotspots, 1 kHz forces in blocks of 100) p50 latency 1.4 s and p99 2.8 s against
# 8.7 / 15.7 ms single-threaded, and 0.9x against 15.4x real time as fast as possible. It is
# kept for callbacks that block (and for comparison), not as the default.
#: Nodes with callbacks that take the message info (the recorder: each message's DDS reception
#: time is its log time), which rclpy's EventsExecutor (rclpy 7.1.6) cannot call ("SystemError:
#: null argument to internal routine" at the first message): a graph or node process with one
#: of them is spun by the SingleThreadedExecutor instead (``executor_for``).
NEEDS_WAIT_SET_EXECUTOR = ("recorder_node",)


def executor_for(kind: str, names) -> str:
    """The executor a graph (or a node process) of the nodes ``names`` asked for ``kind`` is
    spun by: "single" instead of "events" when a node of NEEDS_WAIT_SET_EXECUTOR is there."""
    if kind == "events" and any(name in NEEDS_WAIT_SET_EXECUTOR for name in names):
        return "single"
    return kind


class GraphConfigError(ValueError):
    """The graph's parameter file cannot be used (names the file and the problem)."""


def node_class(name: str):
    """The node class of a node name of NODE_CLASSES (imported on first use)."""
    module, cls = NODE_CLASSES[name].split(":")
    return getattr(importlib.import_module(module), cls)


def check_config(config_path: Path, overrides: dict[str, dict] | None = None) -> dict[str, dict]:
    """Every node section of a parameter file checked against its node's parameters
    (bogie_common.parameters: unknown names with a suggestion, types, ranges), with
    ``overrides`` applied; ``{node: values}`` in the file's order. ParameterFileError
    (a ValueError, one line) otherwise — before rclpy ever reads the file."""
    names = node_names(load_parameter_file(config_path))
    unknown = [name for name in names if name not in NODE_CLASSES]
    if unknown:
        raise GraphConfigError(f"{config_path}: unknown node section(s) {unknown}; known: {sorted(NODE_CLASSES)}")
    checked = {}
    for name in names:
        specs = node_class(name).PARAMETERS
        checked[name] = check_parameter_file(config_path, name, specs)
        extra = (overrides or {}).get(name, {})
        checked[name].update(check_values(name, specs, extra, f"{config_path}: override: "))
    return checked


def node_names_in(config_path: Path, extra_nodes: tuple[str, ...] = (),
                  overrides: dict[str, dict] | None = None) -> list[str]:
    """The node sections of a parameter file (checked, see :func:`check_config`), in the
    file's order, plus ``extra_nodes``."""
    names = list(check_config(config_path, overrides))
    names += [name for name in extra_nodes if name not in names]
    sources = [name for name in names if name in SOURCES]
    if len(sources) != 1:
        raise GraphConfigError(f"{config_path}: needs exactly one source node of {SOURCES}, found {sources}")
    return names


def bogie_checkpoint(path: str, bogie: str) -> str:
    """A bogie's own checkpoint file: the bogie's name before the suffix ("" stays "")."""
    if not path:
        return path
    path_ = Path(path)
    return str(path_.with_name(f"{path_.stem}.{bogie}{path_.suffix}"))


def chain_overrides(config_path: Path, bogies: tuple[str, ...], overrides: dict | None) -> dict[str, dict]:
    """Per node key of a several-bogie graph ("dynamics_node", "leading/fatigue_node", ...), the
    overrides that make it: the source simulates every bogie, each fatigue node keeps its own
    checkpoint, the dashboard shows every bogie; the chains' other overrides apply to each. A
    chain node gets its whole section as overrides: a section keyed ``stress_node`` (not
    ``/**/stress_node``) would not reach ``/leading/stress_node`` through ``--params-file``."""
    checked = check_config(config_path, overrides)
    source = next((name for name in checked if name in SOURCES), None)
    if source != "dynamics_node":
        raise GraphConfigError(f"{config_path}: several bogies ({','.join(bogies)}) need the dynamics simulation "
                               f"(dynamics_node), which computes them together; found {source}")
    out = {name: dict((overrides or {}).get(name, {})) for name in checked if name not in CHAIN_NODES}
    out["dynamics_node"]["bogie"] = ",".join(bogies)
    out.setdefault("dashboard_node", {}).setdefault("bogies", ",".join(bogies))
    for name in CHAIN_NODES:
        for bogie in bogies:
            values = dict(checked.get(name, {}))   # the file's section, with the overrides applied
            if name == "fatigue_node":
                values["checkpoint.path"] = bogie_checkpoint(checked.get(name, {}).get("checkpoint.path", ""), bogie)
            out[f"{bogie}/{name}"] = values
    return out


#: How often the runner checks its node processes, its tick and the end of the run while
#: messages keep its spins short [s]: after every spin (2-3 per block) they cost the runner
#: 45 us each.
CHECK_PERIOD_S = 0.01


class FiniteRun:
    """``run()`` of a graph to the end of a finite run, on its ``counters()`` (graph_counters):
    spin ``executor`` until the damage path is drained, then let a healthy recorder catch up.

    ``interrupt()`` (what a first SIGINT calls while ``run`` is under way, see
    ``bogie_common.node_main.interrupt_between_callbacks``) makes ``run`` raise
    KeyboardInterrupt after the callback in progress has returned, never inside it: a
    KeyboardInterrupt raised by Python's own handler could land in the fatigue node's
    callback between the rainflow push and its bookkeeping, and the checkpoint the node writes
    when it is destroyed would hold half a block.
    """

    interrupted = False

    def interrupt(self) -> None:
        """Ask ``run`` to stop between callbacks (safe to call from a signal handler)."""
        self.interrupted = True

    def _spin_once(self, timeout_s: float) -> None:
        self.executor.spin_once(timeout_sec=timeout_s)
        if self.interrupted:
            raise KeyboardInterrupt

    def _check(self) -> None:
        """Raise if the graph cannot go on (a node process died); nothing in one process."""

    def drained(self) -> bool:
        """Source finished and every block it published has gone through the damage path."""
        return drained(self.counters())

    def _let_recorder_catch_up(self, settle_s: float) -> None:
        """Spin until the recorder's block counts stop changing (or RECORDER_GRACE_S)."""
        start = time.monotonic()
        last, since = recorded_blocks(self.counters()), start
        while time.monotonic() - start < max(settle_s, 0.0) or (
                last >= 0 and time.monotonic() - since < RECORDER_QUIET_S
                and time.monotonic() - start < RECORDER_GRACE_S):
            self._spin_once(0.02)
            now_count = recorded_blocks(self.counters())
            if now_count != last:
                last, since = now_count, time.monotonic()

    def run(self, timeout_s: float | None = None, on_tick: Callable | None = None, settle_s: float = 0.2) -> bool:
        """Spin until drained (True) or until ``timeout_s`` (False); KeyboardInterrupt, between
        callbacks, once interrupted. In the main thread a first SIGINT interrupts it (a second
        raises at once)."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        in_main_thread = threading.current_thread() is threading.main_thread()
        previous_sigint = interrupt_between_callbacks(self.interrupt) if in_main_thread else None
        try:
            return self._run_until(deadline, on_tick, settle_s)
        finally:
            if in_main_thread:
                signal.signal(signal.SIGINT, previous_sigint)

    def _run_until(self, deadline: float | None, on_tick: Callable | None, settle_s: float) -> bool:
        next_check = 0.0
        while self.context.ok():
            self._spin_once(0.05)
            now = time.monotonic()
            if now < next_check:   # a spin per message: the checks at most every CHECK_PERIOD_S
                continue
            next_check = now + CHECK_PERIOD_S
            self._check()
            if on_tick is not None:
                on_tick(self)
            if self.drained():
                # Let the last fatigue-state publication and recorder writes go out.
                self._let_recorder_catch_up(settle_s)
                return True
            if deadline is not None and time.monotonic() > deadline:
                return False
        return False


@dataclass
class Graph(FiniteRun):
    """The nodes of one configuration living in their own rclpy Context."""

    config_path: Path
    domain_id: int | None = None
    overrides: dict[str, dict] | None = None
    extra_nodes: tuple[str, ...] = ()
    executor: str = GRAPH_EXECUTOR
    bogies: tuple[str, ...] = ()   # several bogies' chains, one namespace each (module doc); () = one chain

    def __post_init__(self) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.parameter import Parameter

        self.config_path = Path(self.config_path)
        names = node_names_in(self.config_path, self.extra_nodes, self.overrides)
        self.bogies = tuple(self.bogies)
        per_node = chain_overrides(self.config_path, self.bogies, self.overrides) if self.bogies else self.overrides
        localhost_discovery_by_default()
        self.context = Context()
        init_kwargs = {"domain_id": self.domain_id} if self.domain_id is not None else {}
        rclpy.init(context=self.context, args=["--ros-args", "--params-file", str(self.config_path)],
                   **init_kwargs)
        if self.executor not in EXECUTORS:
            raise GraphConfigError(f"executor: {self.executor!r} is not one of {EXECUTORS}")
        self.executor = make_executor(executor_for(self.executor, names), self.context)
        self.nodes = {}
        try:
            for name in names:
                for bogie in (self.bogies if self.bogies and name in CHAIN_NODES else ("",)):
                    key = chain_node(bogie, name)
                    extra = [Parameter(k, value=v) for k, v in (per_node or {}).get(key, {}).items()]
                    namespace = {"namespace": "/" + bogie} if bogie else {}
                    node = node_class(name)(context=self.context, parameter_overrides=extra, **namespace)
                    self.nodes[key] = node
                    self.executor.add_node(node)
        except BaseException:
            self.close()
            raise
        self.source_name = next(name for name in names if name in SOURCES)
        #: The namespaces of the chains: the bogies, or "" (the root namespace) for one chain.
        self.chains = self.bogies or ("",)

        self.source.flow_gate = lambda: self.blocks_in_flight() < MAX_BLOCKS_IN_FLIGHT

    @property
    def source(self):
        return self.nodes[self.source_name]

    def counters(self) -> dict[str, dict[str, int]]:
        """Every node's counters (``graph_counters.node_counters``), read off the nodes."""
        return {name: node_counters(name, node, self.chains) for name, node in self.nodes.items()}

    def blocks_in_flight(self) -> int:
        """Largest number of blocks published on a hop of the damage path and not yet received
        at its end (source -> stress_node, stress_node -> fatigue_node), over every chain."""
        return blocks_in_flight(self.counters())

    def close(self) -> None:
        import rclpy

        for node in reversed(list(self.nodes.values())):
            node.destroy_node()
        self.nodes.clear()
        self.executor.shutdown()
        if self.context.ok():
            rclpy.shutdown(context=self.context)

    def __enter__(self) -> "Graph":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
