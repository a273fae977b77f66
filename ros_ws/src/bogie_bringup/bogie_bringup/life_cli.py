"""``bogie life``: the damage table of a recorded run, offline, without DDS.

The same library code and the same input rules as the live graph, fed from a bag instead
of topics:

    force blocks (/bogie/forces) -> ForceStage (stress_node: content, plausibility, stream
                                    identity; superposition)
                                 -> build_monitor(...) (fatigue_node: content, plausibility,
                                    stream identity; rainflow, Miner)

block by block, in the bag's order (a topic's messages are recorded in arrival order, i.e.
the order the live stress node received them). A refused block is counted and skipped, as
the nodes do (docs/conventions.md, "Stream identity"). With ``--stress`` the recorded
stress blocks (/bogie/stress) go straight to the fatigue monitor. The monitor's streaming
rainflow is exact for any block split, so the damage equals the live fatigue node's for
the same blocks.

The configuration is the ROS 2 parameter file of ``bogie run``, checked by the same rules
(``graph.check_config``: unknown names, types, ranges; one line, status 2). A bag cut
short (its recorder was killed) is read up to its last complete chunk and said so:
``truncated`` and the blocks read, in the table's header line and in the JSON. A topic
holding another message type is one line. Output: the table of ``bogie run``
(``damage_table``), or its JSON.
"""
from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from bogie_common.hotspot_names import hotspot_names, join_names
from bogie_common.parameters import with_defaults
from bogie_common.stream_integrity import LegacyRuns
from bogie_recording import bag_files, block_array, iter_records, read_messages

from .builtin_frame import BUILTIN, DEFAULT_FE_DIR, builtin_hotspot_table
from .damage_table import FIELDS, print_state
from .frame_life import SCREENING_HELP, SCREENING_TOLERANCE
from .graph import check_config
from .methods import add_argument as add_method_argument
from .methods import method_overrides
from .params_file import node_parameters

FORCE_TOPIC = "/bogie/forces"
DEFAULT_FRAME_DIR = "build/life"
STRESS_TOPIC = "/bogie/stress"
# fatigue_node parameters that steer the node's I/O (persistence, publication), not the damage.
FATIGUE_IO_PARAMETERS = ("checkpoint.", "publish_rate_hz", "use_sim_time")
TOPIC_TYPES = {FORCE_TOPIC: "bogie_msgs/msg/ForceBlock", STRESS_TOPIC: "bogie_msgs/msg/StressBlock"}
#: Stress values (samples x points) gathered before one superposition and one rainflow push:
#: 2 MB of float64, about 50 blocks of 100 samples at 50 hotspots; a whole-frame block alone.
BATCH_VALUES = 1 << 18


class LifeInputError(ValueError):
    """A bag, configuration or table ``bogie life`` cannot use (names it and the problem)."""


def stress_source(config: Path, table_path: str | None = None, all_points: bool = False,
                  method: str | None = None):
    """(table file, points, measure) as the stress node resolves them: ``table_path`` (or
    stress_node.table_path; ``builtin``: the built-in frame model, built if needed), its
    ``hotspots`` (``all_points``: every point of the table, for the built-in model its full
    table) and ``measure`` (the ``method`` preset's, if given)."""
    values = stress_values(config, method)
    path = table_path or values["table_path"]
    if not path:
        raise LifeInputError(f"{config}: stress_node.table_path is not set (or give --table)")
    if path == BUILTIN:
        if all_points:
            from bogie_stress.frame_model.pipeline import build

            path = build(out_dir=DEFAULT_FE_DIR).table
        else:
            path = builtin_hotspot_table()
    points = () if all_points else tuple(tuple(p) if isinstance(p, list) else p for p in values["hotspots"])
    return str(path), points, values["measure"]


def checked_config(config: Path, method: str | None = None) -> dict[str, dict]:
    """``graph.check_config`` of ``config`` with the ``method`` preset laid over it (its values win)."""
    return check_config(config, method_overrides(method))


def stress_values(config: Path, method: str | None = None) -> dict:
    """The stress node's checked parameters in ``config`` (and the preset's), defaults filled in."""
    from bogie_stress.stress_node import StressNode

    return with_defaults(StressNode.PARAMETERS, checked_config(config, method).get("stress_node", {}))


def stress_setup(config: Path, table_path: str | None = None, all_points: bool = False,
                 method: str | None = None, precision: str = "float64"):
    """The stress node's :class:`~bogie_bringup.fleet.work.StressSetup` in ``config``: table
    file, points, measure (:func:`stress_source`) and its input rules (max_abs_force_n,
    max_sequence_jump); ``setup.stage(threads)`` is its ForceStage (``precision``: float32 for
    the whole frame's screening map)."""
    from .fleet.work import StressSetup

    values = stress_values(config, method)
    return StressSetup(*stress_source(config, table_path, all_points, method), values["max_abs_force_n"],
                       values["max_sequence_jump"], precision)


def stress_model(config: Path, table_path: str | None = None, all_points: bool = False,
                 method: str | None = None):
    """(table restricted to the hotspots, measure) as the stress node builds them."""
    from bogie_stress import UnitStressTable

    path, points, measure = stress_source(config, table_path, all_points, method)
    table = UnitStressTable.load(path)
    return (table.select(points) if points else table), measure


def fatigue_monitor(config: Path, method: str | None = None):
    """The fatigue node's FatigueMonitor from the config's (checked) fatigue_node section and the
    ``method`` preset's."""
    from bogie_fatigue.model_config import build_monitor

    values = checked_config(config, method).get("fatigue_node", {})
    return build_monitor({k: v for k, v in values.items() if not k.startswith(FATIGUE_IO_PARAMETERS)})


def _topics_in(bag: str) -> list[str]:
    from mcap.records import Channel

    return sorted({r.topic for path in bag_files(bag) for r in iter_records(path) if isinstance(r, Channel)})


def accumulate(bag: str, config: Path, table_path: str | None = None, stress: bool = False,
               all_points: bool = False, method: str | None = None, precision: str = "float64"):
    """Feed every block of the bag through stress (unless ``stress``) and fatigue (every point
    of the table with ``all_points``; the ``method`` preset laid over the configuration);
    returns (monitor, reading) as :func:`read_bag`."""
    if not Path(bag).exists():
        raise LifeInputError(f"{bag}: no such bag (an .mcap file or a bag folder)")
    if stress and (table_path or all_points):
        raise LifeInputError("--table and --all-points apply to force blocks; --stress reads the recorded stresses")
    monitor = fatigue_monitor(config, method)
    if precision != "float64" and not all_points:
        raise LifeInputError("--screening applies to --all-points (the live hotspots are counted in float64)")
    stage = None if stress else stress_setup(config, table_path, all_points, method, precision).stage(monitor.threads)
    return read_bag(bag, monitor, stage)


def read_bag(bag: str, monitor, stage=None, strict: bool = False):
    """Every block of a bag into ``monitor``, through the stress ``stage`` (a ForceStage)
    for force blocks, or, without one, the recorded stress blocks, by the rules of the live
    nodes: a block either refuses is counted and skipped.

    Blocks are checked one by one (content, plausibility, stream identity) and counted in
    batches of about :data:`BATCH_VALUES` stress values: one superposition and one rainflow
    push per batch instead of per block (the per-call costs dominate blocks of 100 x 50).
    The damage is the same: the superposition is per sample, the counting exact under any
    split (:meth:`FatigueMonitor.accept_blocks`).

    ``strict``: a file cut short raises TruncatedBagError instead of being read up to its
    last complete chunk. Returns (monitor, reading): ``reading.blocks_read``,
    ``reading.truncated`` (what the cut was, '' for a whole bag), and the stage's
    rejections; LifeInputError for a bag without usable blocks or a topic of another type.
    """
    from bogie_fatigue.monitor import Hotspots
    from bogie_stress.force_stage import ForceBlockRejected

    if stage is not None:
        hotspots = Hotspots.of(stage.table.element_ids, stage.table.point_labels.tolist(), stage.table.labels())
    topic = STRESS_TOPIC if stage is None else FORCE_TOPIC
    ids = LegacyRuns()
    batch = _Batch(monitor, stage)
    count = 0
    with warnings.catch_warnings(record=True) as cut:
        warnings.simplefilter("always", RuntimeWarning)
        for recorded in read_messages(bag, topics=[topic], strict=strict, numpy_arrays=True):
            msg = recorded.message
            count += 1
            if recorded.type_name != TOPIC_TYPES[topic]:
                raise LifeInputError(f"{bag}: {topic} holds {recorded.type_name or 'untyped'} messages, not "
                                     f"{TOPIC_TYPES[topic]}")
            if stage is None:
                block = ids.block_id(getattr(msg, "source_name", ""), getattr(msg, "source_run_id", ""),
                                     msg.source_sequence)
                batch.add(block, (msg.element_ids, *hotspot_names(msg)), block_array(msg), msg)
                continue
            block = ids.block_id(getattr(msg, "source_name", ""), getattr(msg, "run_id", ""), msg.sequence)
            try:
                forces, _ = stage.check(block, msg.channel_names, msg.n_samples, msg.data_n, msg.sample_period_s)
            except ForceBlockRejected:
                continue  # counted by the stage, as the live stress node counts it
            batch.add(block, hotspots, forces, msg)
        batch.flush()
    if count == 0:
        raise LifeInputError(f"{bag}: no messages on topic {topic}; topics in the bag: {_topics_in(bag) or 'none'}")
    upstream = stage.last_rejection if stage is not None else ""
    if monitor.blocks_accepted == 0:
        raise LifeInputError(f"{bag}: none of the {count} blocks on {topic} was accepted: "
                             f"{monitor.last_rejection or upstream}")
    truncated = "; ".join(str(w.message) for w in cut if issubclass(w.category, RuntimeWarning))
    return monitor, SimpleNamespace(blocks_read=count, truncated=truncated, last_upstream=upstream,
                                    rejected_upstream=stage.blocks_rejected if stage is not None else 0)


class _Batch:
    """Blocks waiting for one superposition (force blocks, through ``stage``) or none (stress
    blocks) and one :meth:`FatigueMonitor.accept_blocks`; flushed at :data:`BATCH_VALUES`."""

    def __init__(self, monitor, stage=None):
        self.monitor, self.stage = monitor, stage
        self.items: list = []           # (block, hotspots, forces [N] or stress [Pa], message)
        self.values = 0

    def add(self, block, hotspots, samples: np.ndarray, msg) -> None:
        self.items.append((block, hotspots, samples, msg))
        self.values += samples.shape[0] * (self.stage.table.n_points if self.stage else samples.shape[1])
        if self.values >= BATCH_VALUES:
            self.flush()

    def flush(self) -> None:
        if not self.items:
            return
        if self.stage is None:
            data = [samples for _, _, samples, _ in self.items]
        else:
            stress = self.stage.superpose_blocks([forces for _, _, forces, _ in self.items])
            rows = np.cumsum([0] + [forces.shape[0] for _, _, forces, _ in self.items])
            data = [stress] if len(self.items) == 1 else [stress[r0:r1] for r0, r1 in zip(rows[:-1], rows[1:])]
        self.monitor.accept_blocks([(block, hotspots, samples, msg.n_samples, msg.sample_period_s, msg.speed_m_s,
                                     msg.distance_m, msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec)
                                    for (block, hotspots, _, msg), samples in zip(self.items, data)])
        self.items, self.values = [], 0


def state_of(monitor, reading=None) -> SimpleNamespace:
    """The monitor's state with the fields of bogie_msgs/FatigueState that the damage table
    reads (no hotspots before an accepted block), the reason of the last rejected block, and
    how the bag was read (``reading`` of :func:`read_bag`: blocks read, truncated)."""
    snap = monitor.snapshot()
    hs = monitor.hotspots
    arrays = {field: np.asarray(snap[field]).tolist() for field in FIELDS if field in snap}
    sn_curve, mean_stress_model = monitor.model.describe()
    return SimpleNamespace(element_ids=list(hs.element_ids) if hs else [],
                           points_joined=join_names(hs.points if hs else ()),
                           labels_joined=join_names(hs.labels if hs else ()),
                           sn_curve=sn_curve, mean_stress_model=mean_stress_model,
                           critical_damage=monitor.critical_damage, elapsed_s=monitor.elapsed_s,
                           distance_m=monitor.distance_m, blocks_accepted=monitor.blocks_accepted,
                           blocks_rejected=monitor.blocks_rejected + (reading.rejected_upstream if reading else 0),
                           sequence_gaps=monitor.sequence_gaps, blocks_missing=monitor.blocks_missing,
                           last_rejection=monitor.last_rejection or (reading.last_upstream if reading else ""),
                           blocks_read=reading.blocks_read if reading else monitor.blocks_accepted,
                           truncated=reading.truncated if reading else "", **arrays)


def life(bag: str, config: Path | None = None, table_path: str | None = None, stress: bool = False,
         all_points: bool = False, method: str | None = None, precision: str = "float64"):
    """State (see :func:`state_of`) of a bag's run under a configuration (default: the package's)
    and a method preset (default: the configuration's own); ``precision``: of ``all_points``."""
    from .run_cli import default_config

    return state_of(*accumulate(str(bag), Path(config) if config else default_config(), table_path, stress,
                                all_points, method, precision))


def write_frame(state, config: Path, table_path: str | None, vtu: Path, tolerance: float = 0.0) -> list[str]:
    """The whole frame's VTU and picture (``vtu`` with ``.png``) of an ``--all-points`` state
    and the summary lines (:func:`bogie_bringup.frame_life.frame_outputs`, its ``tolerance``)."""
    from .frame_life import frame_outputs

    table, _measure = stress_model(config, table_path, all_points=True)
    live, _measure = stress_model(config, table_path)
    return frame_outputs(vtu, table, live, state.damage_with_residue, state.max_range_pa, state.remaining_life_km,
                         title=f"{Path(vtu).stem} ({state.distance_m / 1e3:.2f} km)", tolerance=tolerance)


def cmd_life(args) -> int:
    from .run_cli import default_config

    config = Path(args.config) if args.config else default_config()
    table = args.table
    if not (args.stress or table) and node_parameters(config, "stress_node").get("table_path") == BUILTIN:
        hotspots = str(builtin_hotspot_table())  # a first build is announced, and not timed below
        table = None if args.all_points else hotspots
    started = time.perf_counter()
    state = life(args.bag, config, table, args.stress, args.all_points, args.method,
                 "float32" if args.screening else "float64")
    wall_s = time.perf_counter() - started
    counts = dict(blocks_read=state.blocks_read, blocks_accepted=state.blocks_accepted,
                  blocks_rejected=state.blocks_rejected, sequence_gaps=state.sequence_gaps,
                  blocks_missing=state.blocks_missing, truncated=bool(state.truncated),
                  last_rejection=state.last_rejection)
    # A recording across a fatigue_node reset may change the hotspot set: those blocks are
    # rejected (as the live node rejects them) and the last reason is printed.
    rejected = f"; last rejected {state.last_rejection}" if state.blocks_rejected else ""
    cut = f"; TRUNCATED, read up to the cut: {state.truncated}" if state.truncated else ""
    source = f"{args.bag} (method {args.method})" if args.method else str(args.bag)
    print_state(state, source, as_json=args.json, top=args.top,
                extra_line=f"{state.blocks_read} blocks read, {state.blocks_accepted} accepted "
                           f"({state.blocks_rejected} rejected, {state.sequence_gaps} sequence gaps, "
                           f"{state.blocks_missing} blocks missing) in {wall_s:.2f} s: "
                           f"{state.elapsed_s / max(wall_s, 1e-9):.3g}x real time{rejected}{cut}",
                bag=str(args.bag), config=str(config), method=args.method, **counts)
    if args.all_points:
        vtu = Path(args.vtu or Path(DEFAULT_FRAME_DIR) / f"{Path(args.bag).name}.vtu")
        for line in write_frame(state, config, args.table, vtu, SCREENING_TOLERANCE if args.screening else 0.0):
            print(line, file=sys.stderr if args.json else sys.stdout)
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("life", help="damage table of a recorded run (offline, no DDS)",
                                   description="Read force blocks (or, with --stress, stress blocks) from a "
                                               "bag and compute the damage table with the stress and fatigue "
                                               "settings of a parameter file, as fast as possible.")
    parser.add_argument("--bag", required=True, help="bag folder or .mcap file written by the recorder")
    parser.add_argument("--config", help="ROS 2 parameter file (default: the package's default.yaml)")
    add_method_argument(parser)
    parser.add_argument("--table", help="unit-stress table (npz) instead of stress_node.table_path")
    parser.add_argument("--stress", action="store_true", help=f"read {STRESS_TOPIC} instead of {FORCE_TOPIC}")
    parser.add_argument("--top", type=int, default=10, help="hotspots in the table")
    parser.add_argument("--json", action="store_true", help="print JSON instead of the table")
    parser.add_argument("--all-points", action="store_true",
                        help="every point of the table, not only the hotspots; writes the frame's VTU and its picture")
    parser.add_argument("--vtu", help=f"VTU file of --all-points (default {DEFAULT_FRAME_DIR}/<bag name>.vtu)")
    parser.add_argument("--screening", action="store_true", help=SCREENING_HELP)
    parser.set_defaults(func=cmd_life)
