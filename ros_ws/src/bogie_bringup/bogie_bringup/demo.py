"""``bogie demo``: the thesis's scenario on built-in defaults, end to end (the main job).

1. The built-in frame model's unit-load stresses (``bogie fe build``, cached) and its
   hotspots (:mod:`builtin_frame`). The demo leads with the thesis's Figure 8.4 beside ours:
   passes to failure at 50, 60 and 80 km/h with the thesis's method and with the tensor
   method, the hotspot, and a picture of the frame coloured by passes to failure
   (:mod:`thesis_comparison`); ``--method`` chooses the live graph's method.
2. The thesis scenario (chapter 8): the Table 8.2 Class 5M vehicle over a rail indentation
   150 mm long and 6 mm deep at 50, 60 and 80 km/h, each pass through the live graph
   (dynamics -> stress -> fatigue, recorder) and recorded to ``bags/``.
3. A longer run on a random FRA class 4 track (several minutes of travel).
4. Per scenario, a table of the worst hotspots (damage per pass, passes to failure, damage
   per km, remaining life), PNG plots and a one-page HTML report in the output folder.

The graph runs as fast as possible (held back only by its slowest node). Damage follows the
thesis's model (Shigley S-N estimate for Sut = 490 MPa at 99 % reliability, Goodman,
infinite life below the endurance limit); because cycles below the endurance limit do damage
once larger cycles have started a crack, the tables also give passes to failure with
Haibach's continuation of the S-N line (slope 2m - 1 below the knee; FKM guideline,
EN 1993-1-9), computed offline from the same
recorded forces with the same library code. Every table and console line of a scenario
lists the hotspots in one order (damage, then passes with Haibach's continuation), named
``<element id>:<stress point>``, so each number can be traced to its hotspot even when
every damage is zero.

``--quick`` (``DEMO_QUICK=1 make demo``; what CI runs cold) is the same code path with
QUICK_RANDOM_DURATION_S of random track instead of RANDOM_DURATION_S.
"""
from __future__ import annotations

import math
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from bogie_recording import block_array, read_messages

from . import thesis_comparison as tc
from .builtin_frame import builtin_hotspot_table
from .damage_table import damage_history, format_table, hotspot_name, rows_from_state, worst
from .methods import add_argument as add_method_argument
from .methods import node_parameters_with
from .report import (ReportSection, plot_damage_over_distance, plot_forces, plot_rainflow_histogram,
                     plot_sn_curve, plot_stress, write_html_report)
from .run_cli import run_graph

KMH = 1 / 3.6
SPEEDS_KMH = (50.0, 60.0, 80.0)
INDENTATION = tc.INDENTATION  # the thesis's 150 mm x 6 mm indentation (Sec. 8.2)
RANDOM_TRACK = {"type": "random", "spectrum": "fra4", "seed": 2026}
RANDOM_SPEED_KMH = 80.0
RANDOM_DURATION_S = 180.0
QUICK_RANDOM_DURATION_S = 10.0
TOP = 5


@dataclass
class ScenarioResult:
    """What one scenario of the demo produced: its bag, final state and offline figures."""

    name: str
    bag: Path
    state: object            # final bogie_msgs/FatigueState
    ranked: list             # its rows (damage_table), worst first, each with "haibach_passes"
    wall_s: float


def _haibach_rank(row: dict) -> float:
    """Tie-break of equal damages (larger is worse): fewer passes with Haibach's continuation."""
    return -row["haibach_passes"]


def ranked_rows(state, table, haibach_passes) -> list[dict]:
    """The rows of a final FatigueState, worst first (:func:`damage_table.worst` with
    Haibach's passes as tie-break), each with ``haibach_passes`` of its hotspot (matched by
    identity to the table's columns). Raises ValueError if the state carries no hotspots."""
    rows = rows_from_state(state)
    if not rows:
        raise ValueError("the fatigue state carries no hotspots: no stress block was accepted")
    passes = dict(zip(zip(table.element_ids.tolist(), table.point_labels.tolist()), haibach_passes))
    for row in rows:
        row["haibach_passes"] = float(passes.get((row["element_id"], row["point"]), math.nan))
    return worst(rows, len(rows), _haibach_rank)


def _package_config(name: str) -> Path:
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("bogie_bringup")) / "config" / name


def _fatigue_values(config: Path, method: str | None = None) -> dict:
    """The fatigue_node section of a parameter file (with a method preset over it) as flat dotted names."""
    from bogie_fatigue.model_config import DEFAULTS
    return {k: v for k, v in node_parameters_with(config, "fatigue_node", method).items() if k in DEFAULTS}


def _recorded_forces(bag: Path, topic: str):
    """(time [s], forces [N] (n, n_channels), distance [m], channel names) from a bag."""
    times, blocks, distance, names = [], [], [], None
    for record in read_messages(str(bag), [topic]):
        msg = record.message
        block = block_array(msg)
        t0 = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        steps = np.arange(block.shape[0])
        times.append(t0 + steps * msg.sample_period_s)
        distance.append(msg.distance_m + steps * msg.sample_period_s * msg.speed_m_s)
        blocks.append(block)
        names = list(msg.channel_names)
    if not blocks:
        raise ValueError(f"{bag}: no messages on {topic}")
    return np.concatenate(times), np.vstack(blocks), np.concatenate(distance), names


def _haibach_passes(forces_n, table, measure, values, critical):
    """Passes to failure per hotspot with Haibach's continuation, from the recorded forces."""
    from bogie_fatigue.damage import damage_table, life
    from bogie_fatigue.model_config import build_model

    model = build_model({**values, "sn.continuation": "haibach"})
    return life(damage_table(table.superpose(forces_n, measure), model).damage_with_residue, critical)


def _run_scenario(name, config, overrides, bags_dir, table, measure, values, quiet, method=None):
    bag = bags_dir / name
    shutil.rmtree(bag, ignore_errors=True)
    overrides = {**overrides, "recorder_node": {"output_dir": str(bags_dir), "bag_name": name},
                 "stress_node": {"table_path": str(table.path)}}
    started = time.perf_counter()
    state = run_graph(config, overrides=overrides, quiet=quiet, method=method)
    wall = time.perf_counter() - started
    _, forces = _table_forces(bag, table.table)
    passes = _haibach_passes(forces, table.table, measure, values, state.critical_damage)
    try:
        ranked = ranked_rows(state, table.table, passes)
    except ValueError as error:
        raise RuntimeError(f"{name}: {error} (bag {bag})") from None
    return ScenarioResult(name, bag, state, ranked, wall)


def _table_forces(bag: Path, table) -> tuple[np.ndarray, np.ndarray]:
    """(time [s], recorded forces [N] with columns in the table's channel order) of a bag."""
    time_s, forces, _, names = _recorded_forces(bag, "/bogie/forces")
    return time_s, forces[:, [names.index(c) for c in table.channels]]


@dataclass
class _Table:
    path: Path
    table: object


def _section(result: ScenarioResult, title: str, per_pass: bool, figures, notes: str) -> ReportSection:
    state = result.state
    header = ["hotspot", "D per pass" if per_pass else "D", "passes to failure" if per_pass else "runs to failure",
              "passes, Haibach" if per_pass else "runs, Haibach", "max range [MPa]", "D per km",
              "remaining life [km]", "remaining life [h]"]
    table_rows = []
    for row in result.ranked[:TOP]:
        damage = row["damage_with_residue"]
        passes = state.critical_damage / damage if damage > 0 else math.inf
        table_rows.append([hotspot_name(row), f"{damage:.3e}", _fmt_life(passes),
                           _fmt_life(row["haibach_passes"]), f"{row['max_range_pa'] / 1e6:.2f}",
                           f"{row['damage_rate_per_km']:.3e}", _fmt_life(row["remaining_life_km"]),
                           _fmt_life(row["remaining_life_hours"])])
    notes = " ".join(filter(None, (notes, zero_damage_note(result))))
    return ReportSection(title, header, table_rows, figures, notes)


def zero_damage_note(result: ScenarioResult) -> str:
    """Why a table of zeros is one ('' when some hotspot has damage)."""
    if any(row["damage_with_residue"] > 0 for row in result.ranked):
        return ""
    return ("Every hotspot has D = 0: no counted cycle reaches the S-N curve's endurance limit (infinite "
            "life below it in the thesis's model). Hotspots are ordered by their life with Haibach's "
            "continuation of the S-N line below it (the Haibach column), which tells them apart.")


def _console_table(result: ScenarioResult, per_pass: bool) -> str:
    """The scenario's table as printed, its Haibach line, and the zero-damage note if any."""
    lines = [format_table(result.ranked, top=TOP, critical_damage=result.state.critical_damage,
                          tiebreak=_haibach_rank),
             f"{'passes' if per_pass else 'runs'} to failure with Haibach's continuation (worst 3, as in the table): "
             + ", ".join(f"{hotspot_name(row)} {_fmt_life(row['haibach_passes'])}" for row in result.ranked[:3])]
    note = zero_damage_note(result)
    return "\n".join(lines + ([note] if note else []))


def _fmt_life(value: float) -> str:
    return "no failure" if not math.isfinite(value) else f"{value:.3g}"


def _figures(result: ScenarioResult, out: Path, table: _Table, measure: str, values: dict, window_s=None):
    """Forces, hotspot stress, rainflow histogram, S-N curve and damage over distance."""
    from bogie_fatigue.model_config import build_model
    from bogie_fatigue.rainflow import count_cycles

    t, forces, _, names = _recorded_forces(result.bag, "/bogie/forces")
    tc, contact, _, _ = _recorded_forces(result.bag, "/bogie/contact_forces")
    shown = slice(None) if window_s is None else t - t[0] <= window_s
    shown_c = slice(None) if window_s is None else tc - tc[0] <= window_s
    primary = forces[:, [names.index("primary_front_left"), names.index("primary_rear_left")]]
    secondary = forces[:, [names.index("secondary_left")]]
    figures = [plot_forces(t[shown] - t[0], contact[shown_c], primary[shown], secondary[shown],
                           out / f"{result.name}_forces.png",
                           f"{result.name}: contact (left rail) and suspension forces, leading bogie")]
    top = result.ranked[:3]
    identities = zip(table.table.element_ids.tolist(), table.table.point_labels.tolist())
    index = {key: i for i, key in enumerate(identities)}
    ordered = forces[:, [names.index(c) for c in table.table.channels]]
    stress = table.table.superpose(ordered, measure)
    columns = [index[(r["element_id"], r["point"])] for r in top]
    labels = [hotspot_name(r) for r in top]
    figures.append(plot_stress(t[shown] - t[0], stress[shown][:, columns], labels,
                               out / f"{result.name}_stress.png", f"{result.name}: {measure} at the worst hotspots"))
    critical = stress[:, columns[0]]
    cycles = count_cycles(critical, residue="half")
    figures.append(plot_rainflow_histogram(cycles[:, 0], cycles[:, 1], cycles[:, 2],
                                           out / f"{result.name}_rainflow.png",
                                           f"{result.name}: rainflow matrix, hotspot {labels[0]}"))
    model = build_model(values)
    # The grid holds the curve's knots, so the line ends exactly at the endurance limit.
    amplitudes = np.union1d(np.geomspace(1e6, float(values.get("material.sut_pa", 490e6)), 200),
                            model.sn.s_knots_pa)
    amplitude_eq = model.mean_stress.equivalent_amplitude(cycles[:, 0] / 2, cycles[:, 1]) if len(cycles) else []
    figures.append(plot_sn_curve(amplitudes, model.sn.cycles_to_failure(amplitudes), amplitude_eq,
                                 cycles[:, 2] if len(cycles) else [], out / f"{result.name}_sn.png",
                                 f"{result.name}: S-N curve and counted cycles, hotspot {labels[0]}",
                                 endurance_limit_pa=model.sn.endurance_limit_pa))
    states = [r.message for r in read_messages(str(result.bag), ["/bogie/fatigue_state"])]
    if states:
        distance = np.array([s.distance_m for s in states])
        figures.append(plot_damage_over_distance(distance, damage_history(states, top), labels,
                                                 out / f"{result.name}_damage.png",
                                                 f"{result.name}: damage over distance"))
    return figures


def _thesis_comparison(passes, table: _Table, out_dir: Path):
    """The comparison with the thesis's Figure 8.4 (ReportSection, console text), from the recorded passes.

    Both methods on the demo's hotspots (the thesis method's worst point of the whole frame away from the
    seats is among them: tested), the frame picture under the thesis method at the first speed (every
    element), and the explanation with this run's numbers.
    """
    from bogie_stress.frame_model import FrameParameters
    from bogie_stress.frame_model.mesh import describe_point
    from bogie_stress.frame_model.pipeline import cached_build

    build = cached_build()
    frame = FrameParameters.from_dict(build.manifest["parameters"])
    comparisons, peaks, lags = [], {}, {}
    front, rear = (table.table.channels.index(c) for c in ("primary_front_left", "primary_rear_left"))
    for speed, result in passes:
        time_s, forces = _table_forces(result.bag, table.table)
        comparisons.append(tc.compare_pass(table.table, forces, speed))
        peaks[speed] = forces[:, front].max() / 1e3
        lags[speed] = time_s[forces[:, rear].argmax()] - time_s[forces[:, front].argmax()]
    first = comparisons[0]
    _, forces = _table_forces(passes[0][1].bag, table.table)
    sensitivity = tc.stress_sensitivity(table.table, first.thesis.index, forces)
    exponent = tc.basquin_exponent(tc.method_model("thesis")[1])
    rows = tc.comparison_rows(comparisons, lambda xyz: describe_point(frame, xyz))
    figure = tc.frame_life_figure(build, forces, first.thesis, out_dir / "frame_life_thesis.png",
                                  f"passes to failure, thesis method, {first.speed_kmh:.0f} km/h "
                                  "(cf. thesis Fig. 8.3 / 8.4)")
    notes = tc.explanation(comparisons, sensitivity, exponent, peaks, lags)
    one_kn = build.manifest["hotspot"]
    notes.insert(1, f"1 kN at every attachment point (thesis Tables 5.3 / 5.4: 2.15 MPa shells, 3.53 MPa solids at "
                    f"the joint): {one_kn['von_mises_pa'] / 1e6:.2f} MPa at element {one_kn['element_id']} (shell "
                    f"{one_kn['shell_von_mises_pa'] / 1e6:.2f} MPa x Kt {one_kn['joint_kt']:.2f}); frame mass "
                    f"{build.manifest['model_mass_kg']:.0f} kg (Table 8.2: 2,000 kg).")
    section = ReportSection("The thesis's Figure 8.4 and ours (one pass over the indentation)", tc.HEADER, rows,
                            [figure], "\n\n".join(notes[:2]))
    return section, tc.format_console(tc.HEADER, rows), notes


def _random_contrast(result: ScenarioResult, table: _Table) -> str:
    """Thesis against tensor method on the random run: damage per km at each method's worst hotspot,
    with the thesis's S-N curve and with Haibach's continuation below Se."""
    _, forces = _table_forces(result.bag, table.table)
    km = result.state.distance_m / 1e3
    parts = []
    for method, (w, haibach) in tc.compare(table.table, forces).items():
        per_km, haibach_per_km = (1.0 / (passes * km) for passes in (w.passes, haibach))
        life = "no failure" if per_km == 0 else f"{1 / per_km:.3g} km to failure"
        parts.append(f"{method} method: D per km {per_km:.3g} ({life}), {haibach_per_km:.3g} with Haibach's "
                     f"continuation, at {w.element_id}:{w.point}")
    return f"Random FRA class 4 track, {km:.2f} km at {RANDOM_SPEED_KMH:.0f} km/h: " + "; ".join(parts) + "."


def run_demo(out_dir: Path, bags_dir: Path, random_duration_s: float = RANDOM_DURATION_S,
             quiet: bool = False, method: str | None = None) -> Path:
    """Run every scenario, print the tables, write the report; returns the report's path.

    ``method``: the preset the live graph runs with (default: demo.yaml's, the tensor method);
    the comparison with the thesis's Figure 8.4 shows both methods whatever it is.
    """
    from bogie_stress import UnitStressTable

    out_dir.mkdir(parents=True, exist_ok=True)
    bags_dir.mkdir(parents=True, exist_ok=True)
    table_path = builtin_hotspot_table()
    table = _Table(table_path, UnitStressTable.load(table_path))
    config = _package_config("demo.yaml")
    values = _fatigue_values(config, method)
    measure = node_parameters_with(config, "stress_node", method)["measure"]
    sections, passes, printed = [], [], []
    for speed in SPEEDS_KMH:
        name = f"indentation_{speed:.0f}kmh"
        v = speed * KMH
        duration = tc.pass_duration_s(v)
        result = _run_scenario(name, config, {"dynamics_node": {
            "speed_m_s": v, "duration_s": duration, "irregularities": yaml.safe_dump([INDENTATION])}},
            bags_dir, table, measure, values, quiet, method)
        passes.append((speed, result))
        printed.append(f"\n== {name}: one pass over the 150 mm x 6 mm indentation at {speed:.0f} km/h "
                       f"({duration:.2f} s simulated in {result.wall_s:.1f} s; bag {result.bag}; {measure})\n"
                       + _console_table(result, per_pass=True))
        sections.append(_section(result, f"Indentation at {speed:.0f} km/h (one pass)", True,
                                 _figures(result, out_dir, table, measure, values),
                                 f"{duration:.2f} s simulated; bag {result.bag}; stress measure {measure}"))
    comparison, console, notes = _thesis_comparison(passes, table, out_dir)
    print("\n== The thesis's Figure 8.4 and ours: passes to failure, one pass over the indentation")
    print(console)
    print("\n".join(notes[:2]))
    print("\n".join(printed))
    name = "random_fra4_80kmh"
    v = RANDOM_SPEED_KMH * KMH
    result = _run_scenario(name, config, {"dynamics_node": {
        "speed_m_s": v, "duration_s": random_duration_s, "irregularities": yaml.safe_dump([RANDOM_TRACK])}},
        bags_dir, table, measure, values, quiet, method)
    km = result.state.distance_m / 1e3
    print(f"\n== {name}: random FRA class 4 track at {RANDOM_SPEED_KMH:.0f} km/h, {random_duration_s:.0f} s, "
          f"{km:.2f} km ({random_duration_s / result.wall_s:.1f}x real time; bag {result.bag}; {measure})")
    print(_console_table(result, per_pass=False))
    random_line = _random_contrast(result, table)
    print(random_line)
    print("\n".join(notes[2:]))
    comparison.notes = "\n\n".join([comparison.notes, random_line])
    sections.append(_section(result, f"Random FRA class 4 track at {RANDOM_SPEED_KMH:.0f} km/h", False,
                             _figures(result, out_dir, table, measure, values, window_s=5.0),
                             f"{random_duration_s:.0f} s simulated ({km:.2f} km); plots of forces and stress "
                             f"show the first 5 s; bag {result.bag}; stress measure {measure}"))
    comparison_notes = ReportSection("Why the two methods differ, and how sensitive the life is", [], [], [],
                                     "\n\n".join(notes[2:]))
    report = write_html_report([comparison, comparison_notes, *sections], out_dir / "report.html",
                               "Bogie frame fatigue: thesis scenario (Class 5M, built-in frame model)")
    print(f"\nreport: {report}\nplots: {out_dir}\nbags: {bags_dir}")
    return report


def cmd_demo(args) -> int:
    duration = args.random_duration if args.random_duration is not None else (
        QUICK_RANDOM_DURATION_S if args.quick else RANDOM_DURATION_S)
    run_demo(Path(args.out), Path(args.bags), duration, quiet=args.quiet, method=args.method)
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser("demo", help="run the thesis scenario on built-in defaults",
                                   description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="build/demo", help="folder of the plots and the report")
    parser.add_argument("--bags", default="bags", help="folder of the recordings")
    parser.add_argument("--random-duration", type=float, default=None,
                        help=f"simulated time on the random track [s] (default {RANDOM_DURATION_S:g}, "
                             f"{QUICK_RANDOM_DURATION_S:g} with --quick)")
    parser.add_argument("--quick", action="store_true",
                        help=f"short mode, same code path: the three passes and {QUICK_RANDOM_DURATION_S:g} s "
                             "of random track (what CI runs; also DEMO_QUICK=1 make demo)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    add_method_argument(parser)
    parser.set_defaults(func=cmd_demo)
