"""``bogie fleet``: count months of bags of many bogies on Dask into a ledger.

    bogie fleet bags/                                  # every bag under bags/, embedded LocalCluster
    bogie fleet --manifest runs.csv --ledger L         # identities from a manifest
    bogie fleet --ledger L new/*.mcap                  # add next month's bags to the ledger
    bogie fleet --scheduler tcp://HOST:8786 /shared/bags   # on an existing cluster

Prints the Dask dashboard's address, a progress bar, then the worst bogies and the
worst hotspots; writes the ledger folder (``ledger.parquet``/``.csv``, ``errors.csv``,
``bags.csv``, states) and ``damage_vs_distance.png``; with ``--all-points`` per bogie the
frame's VTU and the picture of its remaining life.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from ..frame_life import SCREENING_HELP, SCREENING_TOLERANCE

DEFAULT_LEDGER = "build/fleet"


def register(subparsers) -> None:
    parser = subparsers.add_parser("fleet", help="damage of every bogie from many bags, on Dask (ledger, incremental)",
                                   description="Count force bags of many vehicles and bogies (bag folders, .mcap "
                                               "files, globs, or a manifest CSV bag,vehicle,bogie,start_time) "
                                               "with the stress and fatigue settings of a parameter file, on a "
                                               "Dask cluster, into a ledger folder that later runs add to.")
    parser.add_argument("bags", nargs="*", help="bag folders, .mcap files, globs, folders of bags, manifest .csv")
    parser.add_argument("--manifest", help="manifest CSV: bag,vehicle,bogie,start_time")
    parser.add_argument("--config", help="ROS 2 parameter file (default: the package's default.yaml)")
    parser.add_argument("--table", help="unit-stress table (npz) instead of stress_node.table_path")
    parser.add_argument("--ledger", default=DEFAULT_LEDGER, help=f"ledger folder (default {DEFAULT_LEDGER})")
    parser.add_argument("--recount", action="store_true", help="ignore the ledger's states: count the bags given")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. tcp://HOST:8786")
    parser.add_argument("--workers", type=int, help="worker processes of the embedded cluster (default: cores)")
    parser.add_argument("--top", type=int, default=10, help="rows of the printed tables")
    parser.add_argument("--all-points", action="store_true",
                        help="every point of the table, not only the hotspots; per bogie a frame VTU and its "
                             "picture in the ledger")
    parser.add_argument("--screening", action="store_true", help=SCREENING_HELP)
    parser.set_defaults(func=cmd_fleet)


def cmd_fleet(args) -> int:
    from ..life_cli import fatigue_monitor, stress_model, stress_setup
    from ..run_cli import default_config
    from .engine import make_cluster, run
    from .ledger import Ledger, settings_of

    inputs = list(args.bags) + ([args.manifest] if args.manifest else [])
    if not inputs:
        raise ValueError("fleet: no bags given (bag folders, .mcap files, globs or --manifest)")
    config = Path(args.config) if args.config else default_config()
    if args.screening and not args.all_points:
        raise ValueError("fleet: --screening applies to --all-points (the live hotspots are counted in float64)")
    setup = stress_setup(config, args.table, args.all_points, precision="float32" if args.screening else "float64")
    table = setup.table()                       # fails here, once, for a bad table
    monitor = fatigue_monitor(config)
    monitor.threads = 1                          # one worker process per core: no kernel threads
    ledger = Ledger(args.ledger)
    started = time.perf_counter()
    with make_cluster(args.workers, args.scheduler) as client:
        print(f"dask: {len(client.scheduler_info()['workers'])} workers, dashboard {client.dashboard_link}",
              flush=True)
        result = run(client, inputs, setup, monitor, ledger, recount=args.recount, show_progress=sys.stdout.isatty())
    wall_s = time.perf_counter() - started
    print()
    for message in result.messages:
        print(message)
    for bag in result.skipped:
        print(f"skipped (already in the ledger): {bag}")
    hotspots = (table.element_ids, table.point_labels, table.labels())
    rows = ledger.write(settings_of(setup, monitor), result.states, result.counted, result.errors, hotspots,
                        monitor.critical_damage)
    hours = sum(s.elapsed_s for s in result.states.values()) / 3600
    print(f"{len(result.counted)} bags of {len(result.states)} bogies in the ledger {ledger.dir} "
          f"({hours:.2f} h of running); this run: {wall_s:.1f} s, {len(result.errors)} bags left out")
    print_summary(rows, result.errors, args.top)
    if args.all_points:
        print_frames(rows, table, stress_model(config, args.table)[0], ledger.dir,
                     SCREENING_TOLERANCE if args.screening else 0.0)
    if result.curves:
        plot = ledger.dir / "damage_vs_distance.png"
        plot_curves(result.curves, plot)
        print(f"plot: {plot}")
    return 0


def _e(value: float) -> str:
    return "inf" if math.isinf(value) else f"{value:.3e}"


def print_summary(rows: list[dict], errors: list, top: int) -> None:
    """The worst bogies (by their worst hotspot), then the worst hotspots, then the errors."""
    by_unit: dict[str, dict] = {}
    for row in rows:
        unit = f"{row['vehicle']}/{row['bogie']}"
        if unit not in by_unit or row["d_with_residue"] > by_unit[unit]["d_with_residue"]:
            by_unit[unit] = row
    print(f"\n{'bogie':<28} {'km':>9} {'hours':>8} {'bags':>5} {'worst hotspot':<24} {'D +resid.':>10} "
          f"{'life km':>10} {'life h':>10}")
    for unit, row in sorted(by_unit.items(), key=lambda item: -item[1]["d_with_residue"])[:top]:
        print(f"{unit[:28]:<28} {row['km']:>9.2f} {row['hours']:>8.2f} {row['bags']:>5} {row['hotspot'][:24]:<24} "
              f"{_e(row['d_with_residue']):>10} {_e(row['remaining_km']):>10} {_e(row['remaining_hours']):>10}")
    print(f"\n{'bogie':<28} {'hotspot':<24} {'D closed':>10} {'D +resid.':>10} {'cycles':>10} {'max MPa':>8} "
          f"{'D per km':>10}")
    for row in sorted(rows, key=lambda r: -r["d_with_residue"])[:top]:
        unit = f"{row['vehicle']}/{row['bogie']}"
        print(f"{unit[:28]:<28} {row['hotspot'][:24]:<24} {_e(row['d_closed']):>10} {_e(row['d_with_residue']):>10} "
              f"{row['cycles']:>10.1f} {row['max_range_pa'] / 1e6:>8.2f} {_e(row['damage_per_km']):>10}")
    for bag, reason in errors:
        print(f"left out: {bag}: {reason}")


def print_frames(rows: list[dict], table, hotspot_table, directory: Path, tolerance: float = 0.0) -> None:
    """Per bogie of an ``--all-points`` ledger: its frame VTU ``frame_<bogie>.vtu``, the
    picture of its frame's remaining life ``frame_<bogie>.png`` and the points the live
    hotspots missed (:mod:`bogie_bringup.frame_life`, its ``tolerance``; the table's mesh read once)."""
    import numpy as np

    from bogie_stress.table_mesh import table_mesh

    from ..frame_life import frame_outputs
    from .ledger import file_name

    units: dict[str, list[dict]] = {}
    for row in rows:
        units.setdefault(f"{row['vehicle']}/{row['bogie']}", []).append(row)
    mesh = table_mesh(table) if units else None
    for unit, unit_rows in sorted(units.items()):
        column = {name: np.array([r[name] for r in unit_rows]) for name in ("d_with_residue", "max_range_pa",
                                                                           "remaining_km")}
        km = unit_rows[0]["km"]
        print(f"\n{unit}:")
        for line in frame_outputs(directory / f"frame_{file_name(unit)}.vtu", table, hotspot_table,
                                  column["d_with_residue"], column["max_range_pa"], column["remaining_km"], mesh,
                                  title=f"bogie {unit} after {km:.1f} km", tolerance=tolerance):
            print(f"  {line}")


def plot_curves(curves: dict, path: Path) -> None:
    """Damage (with residue) of each bogie's worst hotspot against distance, one line per bogie."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(8, 5))
    for unit, points in sorted(curves.items()):
        if not points:
            continue
        worst = int(np.argmax(points[-1][1]))
        km = [0.0] + [p[0] for p in points]
        ax.plot(km, [0.0] + [p[1][worst] for p in points], marker="o", markersize=3, label=f"{unit} (#{worst})")
    ax.set_xlabel("distance [km]")
    ax.set_ylabel("damage D of the worst hotspot [-]")
    ax.set_title("Damage against distance per bogie (after each bag)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

