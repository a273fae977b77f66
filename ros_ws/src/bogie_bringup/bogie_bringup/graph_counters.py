"""The counters a run's flow gate and end are decided on, the same in one process and across
processes.

The gate and the end count the damage path only (source -> stress_node -> fatigue_node):
monitoring never waits on recording. At the end a healthy recorder is given time to write
what is queued for it (``recorded_blocks``: the runner waits until it stops changing).

Every node of the graph counts what it received and published (docs/conventions.md). In one
process (``graph.Graph``) the counters are read off the node objects; across processes
(``process_graph.ProcessGraph``) each node's process publishes its own on ``COUNTERS_TOPIC``
(``node_process``) and the source's gate and the runner read them there. Both decide with
``blocks_in_flight`` and ``drained`` below, on the same snapshot: ``{node name: {counter:
value}}`` as ``node_counters`` makes it. A graph of several bogies (``Graph(bogies=...)``) names
its chains' nodes ``<bogie>/stress_node`` and ``<bogie>/fatigue_node``: every chain is a hop.
"""
from __future__ import annotations

from bogie_common import topics

SOURCES = ("dynamics_node", "replay_node")
#: The damage path's block topics, relative: each chain's resolve in its namespace
#: (``/bogie/forces``, ``/leading/bogie/forces``, ...).
BLOCK_TOPICS = (topics.FORCES, topics.STRESS)
#: Flow control of an as-fast-as-possible run: the source waits while a hop of the damage
#: path has this many blocks under way, so nothing queues up without bound and no queue
#: overflows.
MAX_BLOCKS_IN_FLIGHT = 8
#: End of a finite run: how long the recorder may take to write what is queued for it, and
#: how long its block counts must stay unchanged to count as caught up [s].
RECORDER_GRACE_S = 10.0
RECORDER_QUIET_S = 0.3
#: Where the node processes of a graph across processes publish their counters
#: (diagnostic_msgs/DiagnosticStatus: name = node name, values = the counters).
COUNTERS_TOPIC = "/bogie/_graph_counters"   # hidden (a "_" name): not recorded, not listed by default


def matched_key(topic: str) -> str:
    """The counter of the subscriptions matched by a node's publisher of the block topic
    ``topic`` (relative, BLOCK_TOPICS), whatever the node's namespace."""
    return f"matched:{topic}"


def matched_counters(node) -> dict[str, int]:
    """``{matched_key(topic): subscriptions matched}`` of ``node``'s publishers of a block topic
    in its own namespace (a stress node in ``/leading``: ``/leading/bogie/stress``)."""
    own = {topics.absolute(topic, node.get_namespace()): topic for topic in BLOCK_TOPICS}
    return {matched_key(own[pub.topic_name]): pub.get_subscription_count() for pub in node.publishers
            if pub.topic_name in own}


def chain_node(bogie: str, name: str) -> str:
    """The key of node ``name`` of ``bogie``'s chain in a graph: ``<bogie>/<name>``, or ``name``
    for the one chain in the root namespace (``bogie`` "")."""
    return f"{bogie}/{name}" if bogie else name


def chains_of(names) -> tuple[str, ...]:
    """The chains' namespaces of a graph's node names (``<bogie>/<name>``), ``("",)`` for one chain
    in the root namespace."""
    return tuple(dict.fromkeys(name.rpartition("/")[0] for name in names if "/" in name)) or ("",)


def node_counters(name: str, node, bogies: tuple[str, ...] = ("",)) -> dict[str, int]:
    """The counters of node ``name`` (``<bogie>/<name>`` in a chain) that ``blocks_in_flight``
    reads (integers); the recorder's count the blocks of every bogie's namespace (``""``: root),
    and it ``takes_forces`` (``takes_stress``) when it records them in every one."""
    kind = name.rsplit("/", 1)[-1]
    if kind in SOURCES:
        return {"published": node.blocks_published, "finished": int(bool(getattr(node, "finished", False)))}
    if kind == "stress_node":
        return {"received": node.blocks_received, "published": node.blocks_published}
    if kind == "fatigue_node":
        return {"received": node.blocks_received}
    if kind == "recorder_node":
        return {"recorded": sum(node.messages_recorded(topics.absolute(topic, "/" + bogie))
                                for bogie in bogies for topic in (topics.FORCES, topics.STRESS)),
                "healthy": int(bool(node.healthy)),
                **{key: 1 for key, topic in (("takes_forces", topics.FORCES), ("takes_stress", topics.STRESS))
                   if all(node.selection.takes(topics.absolute(topic, "/" + bogie)) for bogie in bogies)}}
    return {}


def blocks_in_flight(counters: dict[str, dict[str, int]]) -> int:
    """Largest number of blocks published on a hop of the damage path (source -> stress_node,
    stress_node -> fatigue_node) and not yet received at its end (0 while the source has not
    reported)."""
    source = next((counters[name] for name in SOURCES if name in counters), None)
    if source is None:
        return 0
    lags = [0]
    for name, stress in counters.items():
        if name.rsplit("/", 1)[-1] == "stress_node":   # a chain: its fatigue node has its prefix
            lags.append(source["published"] - stress["received"])
            fatigue = counters.get(name.removesuffix("stress_node") + "fatigue_node")
            if fatigue is not None:
                lags.append(stress["published"] - fatigue["received"])
    return max(lags)


def recorded_blocks(counters: dict[str, dict[str, int]]) -> int:
    """Blocks the recorder has written (-1: no recorder, or one that is not healthy)."""
    recorder = counters.get("recorder_node")
    if recorder is None or not recorder.get("healthy", 1):
        return -1
    return recorder["recorded"]


def drained(counters: dict[str, dict[str, int]]) -> bool:
    """The source finished and every block it published has gone through the damage path."""
    source = next((counters[name] for name in SOURCES if name in counters), None)
    return source is not None and bool(source["finished"]) and blocks_in_flight(counters) == 0
