"""``bogie run``: the whole graph in one process per node (``--processes``) or in one process
(``--one-process``), to the end of a finite run, then the damage table.

Without either flag the core count decides (``processes_by_default``): one process per node
from PROCESSES_FROM_CORES cores on, one process below. bench/bench_graph.py measured why
(README, "One process or one per node"): across processes the graph scales with the cores
and the dashboard answers while the graph runs as fast as possible; in one process it does
not scale (the GIL) and the dashboard waits on the graph; on one core, one process saves
the node processes' own overhead (their spinning, counters and transport: about half the
CPU per block).

``--bogies leading,trailing``: both bogies of the half vehicle from one simulation, a chain
each in its namespace (graph.py; across processes a stress and a fatigue process per bogie),
recorded in one bag, a checkpoint and a table per bogie (JSON: ``bogies``).
"""
from __future__ import annotations

import os
from pathlib import Path


from .builtin_frame import BUILTIN, builtin_hotspot_table
from .damage_table import print_bogie_states, print_state
from .graph import EXECUTORS, GRAPH_EXECUTOR, Graph, GraphConfigError, node_names_in
from .methods import add_argument as add_method_argument
from .methods import with_method
from .params_file import node_parameters
from .progress import Progress


#: From this many usable cores on, ``bogie run`` runs one process per node unless told otherwise.
PROCESSES_FROM_CORES = 2


def processes_by_default(executor: str = GRAPH_EXECUTOR, cores: int | None = None) -> bool:
    """Whether ``bogie run`` without ``--processes`` / ``--one-process`` runs one process per
    node: with PROCESSES_FROM_CORES usable cores or more (this process's CPU affinity), and
    not with ``--executor multi`` (an executor of the one-process graph)."""
    cores = len(os.sched_getaffinity(0)) if cores is None else cores
    return executor != "multi" and cores >= PROCESSES_FROM_CORES


def default_config() -> Path:
    """The default scenario's parameter file installed with the package."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("bogie_bringup")) / "config" / "default.yaml"


def resolve_builtin_table(config: Path, overrides: dict | None) -> dict:
    """Overrides with ``stress_node.table_path`` set when the config asks for the built-in model."""
    overrides = {name: dict(values) for name, values in (overrides or {}).items()}
    configured = node_parameters(config, "stress_node").get("table_path")
    wanted = overrides.get("stress_node", {}).get("table_path", configured)
    if wanted == BUILTIN:
        overrides.setdefault("stress_node", {})["table_path"] = str(builtin_hotspot_table())
    return overrides


def with_table_digest(config: Path, overrides: dict) -> dict:
    """Overrides with ``recorder_node.table_digest`` set to the SHA-256 of the stress node's
    table file (unless the file or the overrides set it), so each bag names the table its
    stresses came from and ``bogie fleet`` can tell a count with another table."""
    from bogie_stress.op2_file import sha256_of

    path = overrides.get("stress_node", {}).get("table_path", node_parameters(config, "stress_node").get("table_path"))
    recorder = overrides.get("recorder_node", {})
    if not path or not Path(path).is_file() or recorder.get("table_digest") or \
            node_parameters(config, "recorder_node").get("table_digest"):
        return overrides
    return {**overrides, "recorder_node": {**recorder, "table_digest": sha256_of(Path(path))}}


def run_graph(config: Path, **options):
    """Run one configuration (see :func:`run_graph_states`); returns the final FatigueState message."""
    return run_graph_states(config, **options)[""]


def run_graph_states(config: Path, *, dashboard: bool = False, timeout_s: float | None = None,
                     overrides: dict | None = None, domain_id: int | None = None, quiet: bool = False,
                     executor: str = GRAPH_EXECUTOR, method: str | None = None, processes: bool = False,
                     bogies: tuple[str, ...] = ()) -> dict:
    """Run one configuration (with the ``method`` preset laid over it, if given; in one process, or
    one process per node), with a chain per bogie of ``bogies`` (none: one chain in the root
    namespace); returns the final FatigueState message of each chain, ``{bogie: state}``
    (``{"": state}`` for one chain). Each state is fetched with ``write_checkpoint``, so each
    chain's checkpoint is written."""
    from .monitor import GraphMonitor
    from .process_graph import ProcessGraph

    if "fatigue_node" not in node_names_in(config):
        raise GraphConfigError(f"{config}: no fatigue_node section: bogie run ends with the fatigue node's "
                               "damage table (run the nodes alone to record without one)")
    overrides = with_table_digest(config, resolve_builtin_table(config, with_method(method, overrides)))
    extra = ("dashboard_node",) if dashboard else ()
    if processes:
        graph = ProcessGraph(config, domain_id=domain_id, overrides=overrides, extra_nodes=extra, executor=executor,
                             bogies=tuple(bogies))
    else:
        graph = Graph(config, domain_id=domain_id, overrides=overrides, extra_nodes=extra, executor=executor,
                      bogies=tuple(bogies))
    with graph:
        chains = graph.chains
        monitors = {bogie: GraphMonitor(context=graph.context, **({"namespace": "/" + bogie} if bogie else {}))
                    for bogie in chains}
        for monitor in monitors.values():
            graph.executor.add_node(monitor)
        monitor = next(iter(monitors.values()))   # progress: the first chain's distance
        if processes:
            graph.start()
        if dashboard:
            url = graph.dashboard_url() if processes else graph.nodes["dashboard_node"].url
            print(f"dashboard: {url}", flush=True)
        total = None if processes else getattr(graph.source, "total_distance_m", None)
        progress = Progress(total=total, unit="m", label=config.stem, enabled=not quiet)
        finished = graph.run(timeout_s=timeout_s, on_tick=lambda g: progress.update(monitor.distance_m))
        progress.close()
        if not finished:
            raise TimeoutError(f"the run of {config} did not finish within {timeout_s} s")
        states = {bogie: monitor.fetch_state(graph.executor) for bogie, monitor in monitors.items()}
        for monitor in monitors.values():
            graph.executor.remove_node(monitor)
            monitor.destroy_node()
    return states


def parse_bogies(text: str | None) -> tuple[str, ...]:
    """``--bogies leading,trailing`` as names (namespaces); None or "" = one chain, no namespace."""
    names = tuple(name.strip() for name in (text or "").split(",") if name.strip())
    if len(set(names)) != len(names):
        raise GraphConfigError(f"--bogies: a bogie named twice in {text!r}")
    if any(not name.isidentifier() for name in names):
        raise GraphConfigError(f"--bogies: {text!r}: names must be namespace names (letters, digits, _)")
    return names


def cmd_run(args) -> int:
    config = Path(args.config) if args.config else default_config()
    bogies = parse_bogies(args.bogies)
    processes = processes_by_default(args.executor) if args.processes is None else args.processes
    if processes and args.executor == "multi":
        raise ValueError(f"--executor {args.executor} is an executor of the one-process graph: add --one-process")
    states = run_graph_states(config, dashboard=args.dashboard, timeout_s=args.timeout, quiet=args.json,
                              executor=args.executor, method=args.method, processes=processes, bogies=bogies)
    source = f"{config} (method {args.method})" if args.method else str(config)
    if bogies:
        print_bogie_states(states, source, as_json=args.json, top=args.top, config=str(config), method=args.method)
    else:
        print_state(states[""], source, as_json=args.json, top=args.top, config=str(config), method=args.method)
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("run", help="run the monitoring graph",
                                   description="Run the nodes of a parameter file one process per node "
                                               f"(default from {PROCESSES_FROM_CORES} cores on) or in one process "
                                               "(one executor; default on one core), to the end, print the damage "
                                               "table.")
    parser.add_argument("--config", help="ROS 2 parameter file (default: the package's default.yaml)")
    parser.add_argument("--dashboard", action="store_true", help="also start the dashboard and print its URL")
    parser.add_argument("--bogies", metavar="LIST",
                        help="several bogies from one simulation, a stress -> fatigue chain each in its namespace "
                             "(leading,trailing: the half vehicle), one bag, a checkpoint and a table per bogie")
    parser.add_argument("--executor", choices=EXECUTORS, default=GRAPH_EXECUTOR,
                        help="of the graph and of every node process: events (default): rclpy's EventsExecutor "
                             "(waits and dispatches in C++, one thread; less CPU per block, bench/bench_graph.py); "
                             "single: rclpy's SingleThreadedExecutor; multi: rclpy's MultiThreadedExecutor, "
                             "measured far slower under the GIL, one process only")
    add_method_argument(parser)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--processes", action="store_true", default=None,
                      help="every node in its own process (a core and a GIL each; same flow gate, end and damage "
                           f"as one process); the default from {PROCESSES_FROM_CORES} usable cores on")
    mode.add_argument("--one-process", dest="processes", action="store_false",
                      help="every node in this process, one executor; the default on one core")
    parser.add_argument("--timeout", type=float, default=None, help="give up after this many seconds")
    parser.add_argument("--top", type=int, default=10, help="hotspots in the table")
    parser.add_argument("--json", action="store_true", help="print JSON instead of the table")
    parser.set_defaults(func=cmd_run)

