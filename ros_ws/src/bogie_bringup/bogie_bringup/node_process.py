"""One node of the graph in its own process, for ``bogie run --processes`` (``process_graph``).

    python -m bogie_bringup.node_process <node name> [--graph NAME,NAME,...] [--executor KIND] \
        --ros-args --params-file FILE [-p ...]

A chain's node of a graph of several bogies is named ``<bogie>/<node name>`` (its counters go
out under that name; the runner puts it in the bogie's namespace with ``-r __ns:=/<bogie>``).
The node is built and spun as its console entry point does (``bogie_common.node_main.run_node``:
same parameters, same exit status on a bad one, ``destroy_node`` on the way out), with a
companion (``GraphCompanion``) that

* publishes the node's counters (``graph_counters.node_counters``) on
  ``graph_counters.COUNTERS_TOPIC`` when they changed (``counters_due``: a block count by
  COUNTERS_STEP_BLOCKS, any other counter at once, whatever changed after COUNTERS_PERIOD_S),
  with the number of subscriptions matched by each of its block publishers
  (``matched:<topic>``, asked every ``MATCHED_PERIOD_S``) and the dashboard's URL, so that
  the runner decides the start and the end of the run on the same counters as in one process;
* for the source, reads every node's counters there and holds the source back until every
  node of ``--graph`` has reported and while a hop has ``MAX_BLOCKS_IN_FLIGHT`` blocks under
  way (the in-process flow gate, across processes), and keeps the finished source's process
  up until the runner ends the run (its last blocks stay deliverable).

The process asks Linux for SIGTERM when its parent ends (``end_with_parent``), so a node
never outlives a runner that was killed (SIGKILL included): it shuts down as on SIGINT
(the fatigue node writes its checkpoint).

Counters go out RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per node: each message holds the
totals, so only the newest counts, and a reader that joins late gets it at once.
"""
from __future__ import annotations

import os
import signal
import sys
import time

from bogie_common.node_main import GRAPH_EXECUTOR, run_node
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .graph import node_class
from .graph_counters import (COUNTERS_TOPIC, MAX_BLOCKS_IN_FLIGHT, SOURCES, blocks_in_flight, chains_of,
                             matched_counters, node_counters)

COUNTERS_PUB_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
# One writer per node process: a reader keeps enough for every writer's newest message.
COUNTERS_SUB_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=64,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)


def counters_message(name: str, counters: dict, extra: dict | None = None) -> DiagnosticStatus:
    values = [KeyValue(key=k, value=str(v)) for k, v in {**counters, **(extra or {})}.items()]
    return DiagnosticStatus(level=DiagnosticStatus.OK, name=name, message="counters", values=values)


def read_counters(msg: DiagnosticStatus) -> dict:
    """The counters of a counters message: integers, and the other values as strings."""
    return {kv.key: int(kv.value) if kv.value.lstrip("-").isdigit() else kv.value for kv in msg.values}


class CountersBoard:
    """The newest counters of every node of the graph, from ``COUNTERS_TOPIC``."""

    def __init__(self, node):
        self.counters: dict[str, dict] = {}
        node.create_subscription(DiagnosticStatus, COUNTERS_TOPIC, self._on_counters, COUNTERS_SUB_QOS)

    def _on_counters(self, msg: DiagnosticStatus) -> None:
        self.counters[msg.name] = read_counters(msg)


#: How often the companion asks rcl how many subscriptions each block publisher has matched
#: [s]: they change with discovery only (the runner waits for them at start), and asking
#: after every spin took two thirds of an unchanged tick's CPU (23 of 34 us).
MATCHED_PERIOD_S = 0.2


#: Counters go out when a block count has moved by COUNTERS_STEP_BLOCKS since the last
#: publication, when another counter changed (finished, matched, healthy), and when anything
#: changed COUNTERS_PERIOD_S after the last one [s]: a publication after every block cost each
#: node process 0.26 ms of CPU per block (and every reader a message to take), 0.8 ms of the
#: graph's ~12 ms per block of 100 samples. The flow gate's view of a hop lags by less than
#: COUNTERS_STEP_BLOCKS (MAX_BLOCKS_IN_FLIGHT is 8), the end of a run is seen at most
#: COUNTERS_PERIOD_S later.
COUNTERS_STEP_BLOCKS = 4
COUNTERS_PERIOD_S = 0.05
BLOCK_COUNTS = ("received", "published", "recorded")


def counters_due(counters: dict, last: dict | None, since_s: float) -> bool:
    """Whether ``counters`` should go out, ``last`` having gone out ``since_s`` ago (None: never)."""
    if counters == last:
        return False
    if last is None or since_s >= COUNTERS_PERIOD_S:
        return True
    return any(abs(value - last.get(key, 0)) >= COUNTERS_STEP_BLOCKS if key in BLOCK_COUNTS
               else value != last.get(key) for key, value in counters.items())


class GraphCompanion:
    """Publishes ``node``'s counters; for a source also its flow gate (module docstring)."""

    def __init__(self, name: str, node, graph: tuple[str, ...] = ()):
        self.name, self.node, self.graph = name, node, graph
        self._pub = node.create_publisher(DiagnosticStatus, COUNTERS_TOPIC, COUNTERS_PUB_QOS)
        self._last, self._last_s = None, 0.0
        self._matched, self._matched_due = {}, 0.0
        self.stay = name in SOURCES
        if self.stay:
            self.board = CountersBoard(node)
            node.flow_gate = self.gate
        self.tick()

    def gate(self) -> bool:
        """True when the source may publish: no hop has MAX_BLOCKS_IN_FLIGHT blocks under way."""
        counters = dict(self.board.counters)
        if any(name not in counters for name in self.graph if name != self.name):
            return False
        counters[self.name] = node_counters(self.name, self.node, chains_of(self.graph))   # its own, up to date
        return blocks_in_flight(counters) < MAX_BLOCKS_IN_FLIGHT

    def tick(self) -> None:
        now = time.monotonic()
        if now >= self._matched_due:
            self._matched, self._matched_due = matched_counters(self.node), now + MATCHED_PERIOD_S
        counters = node_counters(self.name, self.node, chains_of(self.graph))
        counters.update(self._matched)
        if counters_due(counters, self._last, now - self._last_s):
            extra = {"url": self.node.url} if hasattr(self.node, "url") else None
            self._pub.publish(counters_message(self.name, counters, extra))
            self._last, self._last_s = counters, now


PR_SET_PDEATHSIG = 1   # prctl(2) option: the signal this process gets when its parent ends


def end_with_parent() -> None:
    """SIGTERM to this process when its parent (the runner) ends, however it ends (Linux
    prctl PR_SET_PDEATHSIG; elsewhere nothing). A parent already gone is honoured at once."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    parent = os.getppid()
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent:   # the parent ended before the request
        os.kill(os.getpid(), signal.SIGTERM)


def main(argv=None) -> int:
    end_with_parent()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0].startswith("-"):
        print("usage: python -m bogie_bringup.node_process <node name> --ros-args ...", file=sys.stderr)
        return 2
    name = argv.pop(0)
    options = {"--graph": "", "--executor": GRAPH_EXECUTOR}
    while argv and argv[0] in options:
        options[argv[0]] = argv[1]
        del argv[:2]
    graph = tuple(filter(None, options["--graph"].split(",")))
    node = name.rpartition("/")[2]   # <bogie>/<node name>: a chain's node (the namespace is a --ros-args remap)
    return run_node(node_class(node), node, argv, companion=lambda made: GraphCompanion(name, made, graph),
                    executor=options["--executor"])


if __name__ == "__main__":
    sys.exit(main())
