"""The damage table printed by ``bogie run``, ``bogie life`` and ``bogie demo`` (ROS-free).

Rows are plain dicts with the fields of ``bogie_msgs/FatigueState`` per hotspot, so the
same table comes from a live fatigue state message or from an offline batch run. A state
may carry no hotspots (a ``~/reset`` announces itself with one, docs/conventions.md), and
the hotspot set of one state may differ from another's: hotspots are matched by identity
(element id, stress point), never by position.
"""
from __future__ import annotations

import json
import math

import numpy as np
from bogie_common.hotspot_names import hotspot_names

FIELDS = ("element_id", "point", "label", "damage_closed", "damage_with_residue", "cycles_counted",
          "max_range_pa", "damage_rate_per_km", "damage_rate_per_hour", "remaining_life_km",
          "remaining_life_hours")
_NAMES = ("point", "label")


def rows_from_state(state) -> list[dict]:
    """One row per hotspot of a FatigueState message (or any object with its fields, or a
    recorded one of the older ``string[] points`` layout: ``hotspot_names``)."""
    columns = dict(zip(_NAMES, hotspot_names(state)), element_id=list(state.element_ids))
    columns.update((field, list(getattr(state, field))) for field in FIELDS if field not in columns)
    return [{field: columns[field][i] for field in FIELDS} for i in range(len(columns["element_id"]))]


def hotspot_name(row: dict) -> str:
    """How tables, plots and console lines name a hotspot: ``<element id>:<stress point>``."""
    return f"{row['element_id']}:{row['point']}"


def worst(rows: list[dict], top: int, tiebreak=None) -> list[dict]:
    """The ``top`` rows with the largest damage including the residue.

    Equal damages (all zero when every cycle is below the endurance limit) are ordered by
    ``tiebreak(row)`` if given (larger is worse), then by the largest stress range counted,
    so the order means something even then and every table of a run lists the same hotspots.
    """
    def key(row):
        return (row["damage_with_residue"], tiebreak(row) if tiebreak else 0.0, row["max_range_pa"])
    return sorted(rows, key=key, reverse=True)[:top]


def damage_history(states, hotspots: list[dict]) -> np.ndarray:
    """``damage_with_residue`` of ``hotspots`` (rows) in each of ``states``: (n_states, n_hotspots).

    NaN where a state does not carry the hotspot (a state without hotspots, a reset that
    changed the set) or is malformed (arrays shorter than its hotspot list).
    """
    out = np.full((len(states), len(hotspots)), np.nan)
    for k, state in enumerate(states):
        damage = list(state.damage_with_residue)
        if len(damage) != len(state.element_ids):
            continue
        points, _labels = hotspot_names(state)
        column = {(int(e), str(p)): j for j, (e, p) in enumerate(zip(state.element_ids, points))}
        for i, row in enumerate(hotspots):
            j = column.get((int(row["element_id"]), str(row["point"])))
            if j is not None:
                out[k, i] = damage[j]
    return out


def _fmt(value: float, digits: int = 3) -> str:
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return f"{value:.{digits}e}"


def format_table(rows: list[dict], top: int = 10, critical_damage: float = 1.0, tiebreak=None) -> str:
    """Fixed-width text table of the worst hotspots (order of :func:`worst`), with
    passes-to-failure per run; a state without hotspots gives one line that says so."""
    header = (f"{'hotspot':<28} {'D closed':>10} {'D +resid.':>10} {'runs to D_crit':>14} {'cycles':>9} "
              f"{'max range MPa':>13} {'D per km':>10} {'life km':>10} {'life h':>10}")
    lines = [header, "-" * len(header)]
    if not rows:
        lines.append("(no hotspots: no stress block accepted since the start or the last reset)")
    for row in worst(rows, top, tiebreak):
        damage = row["damage_with_residue"]
        runs = critical_damage / damage if damage > 0 else math.inf
        name = hotspot_name(row) + (f" {row['label']}" if row["label"] else "")
        lines.append(f"{name[:28]:<28} {_fmt(row['damage_closed'], 2):>10} {_fmt(damage, 2):>10} "
                     f"{_fmt(runs, 2):>14} {row['cycles_counted']:>9.1f} {row['max_range_pa'] / 1e6:>13.2f} "
                     f"{_fmt(row['damage_rate_per_km'], 2):>10} {_fmt(row['remaining_life_km'], 2):>10} "
                     f"{_fmt(row['remaining_life_hours'], 2):>10}")
    return "\n".join(lines)


def state_document(state, **extra) -> dict:
    """A FatigueState (or alike) as the JSON document of ``bogie run`` / ``bogie life``: the
    run's context (``extra``), the model, the force stream's identity and the hotspots;
    infinities as null (JSON has no inf)."""
    def clean(value):
        return None if isinstance(value, float) and not math.isfinite(value) else value
    return {**extra, "sn_curve": state.sn_curve, "mean_stress_model": state.mean_stress_model,
            "critical_damage": state.critical_damage, "distance_m": state.distance_m, "elapsed_s": state.elapsed_s,
            "last_source_name": getattr(state, "last_source_name", ""),
            "last_run_id": getattr(state, "last_run_id", ""),
            "last_sequence": int(getattr(state, "last_sequence", 0)),
            "hotspots": [{k: clean(v) for k, v in row.items()} for row in rows_from_state(state)]}


def print_state(state, source: str, *, as_json: bool, top: int, extra_line: str = "", **extra) -> None:
    """Print a FatigueState (or alike) as the table, or as JSON with the run's context."""
    if as_json:
        print(json.dumps(state_document(state, **extra), indent=2))
        return
    print(f"{source}: {state.elapsed_s:.1f} s, {state.distance_m / 1e3:.3f} km, "
          f"S-N: {state.sn_curve}, mean stress: {state.mean_stress_model}")
    if extra_line:
        print(extra_line)
    print(format_table(rows_from_state(state), top=top, critical_damage=state.critical_damage))


def print_bogie_states(states: dict, source: str, *, as_json: bool, top: int, **extra) -> None:
    """Several bogies' FatigueStates (``{bogie: state}``): a table each, headed by the bogie,
    or one JSON document ``{..., "bogies": {bogie: document}}``."""
    if as_json:
        print(json.dumps({**extra, "bogies": {bogie: state_document(state) for bogie, state in states.items()}},
                         indent=2))
        return
    for index, (bogie, state) in enumerate(states.items()):
        if index:
            print()
        print_state(state, f"{source} [{bogie} bogie]", as_json=False, top=top)
