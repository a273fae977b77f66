"""The fleet ledger folder: damage per bogie and hotspot, and what is needed to go on.

Layout of ``DIR``:

* ``ledger.parquet`` / ``ledger.csv`` - one row per bogie and hotspot (:data:`COLUMNS`);
* ``errors.csv`` - bags left out (bag, reason), of the last run;
* ``bags.csv`` - the counted bags: digest, bogie, start, path;
* ``settings.json`` - the fatigue model's parameter hash and description, the stress
  setup's digest (table file, points, measure), the critical damage, the kind of the bags'
  digests;
* ``state/<n>.npz`` - per bogie the counter state (``StreamingRainflow.get_state``) and its
  exposure, written with ``bogie_fatigue.checkpoint`` (atomic, versioned, model hash).

A later run with new bags joins them to the stored states (``combine``): the same as a
count of everything at once.  A model or stress setup other than the stored one, or bag
digests of another kind (a ledger written before ``inputs.DIGEST_KIND``), makes the run
count its bags from nothing, with a message.
"""
from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass
from pathlib import Path

from bogie_fatigue import checkpoint
from bogie_fatigue.damage import damage_rate, remaining
from bogie_fatigue.rainflow import StreamingRainflow

COLUMNS = ("vehicle", "bogie", "hotspot", "element_id", "point", "d_closed", "d_with_residue", "cycles",
           "max_range_pa", "km", "hours", "damage_per_km", "remaining_km", "remaining_hours", "bags")
SETTINGS = "settings.json"
BAG_COLUMNS = ("digest", "unit", "start_ns", "bag")


@dataclass
class UnitState:
    """A bogie's counted history: its counter and exposure, and the bags in it."""

    unit: str
    counter: StreamingRainflow
    distance_m: float
    elapsed_s: float
    last_start_ns: int
    n_bags: int


class Ledger:
    """Read and write a ledger folder (see the module docstring)."""

    def __init__(self, directory):
        self.dir = Path(directory)

    # ------------------------------------------------------------------ reading
    def settings(self) -> dict:
        path = self.dir / SETTINGS
        return json.loads(path.read_text()) if path.is_file() else {}

    def counted(self) -> dict[str, dict]:
        """digest -> the row of ``bags.csv`` of each bag already counted."""
        path = self.dir / "bags.csv"
        if not path.is_file():
            return {}
        with path.open(newline="") as stream:
            return {row["digest"]: row for row in csv.DictReader(stream)}

    def states(self, model) -> dict[str, UnitState]:
        """The stored bogie states (their model hash checked against ``model``)."""
        out = {}
        for path in sorted((self.dir / "state").glob("*.npz")):
            arrays, meta = checkpoint.read(path)
            checkpoint.check_model(path, meta, model)
            counter = StreamingRainflow.from_state(arrays, model=model, threads=1)
            out[meta["unit"]] = UnitState(meta["unit"], counter, meta["distance_m"], meta["elapsed_s"],
                                          meta["last_start_ns"], meta["n_bags"])
        return out

    # ------------------------------------------------------------------ writing
    def write(self, settings: dict, states: dict[str, UnitState], counted: dict[str, dict], errors: list,
              hotspots, critical_damage: float) -> list[dict]:
        """Write everything (see the module docstring); returns the ledger rows."""
        (self.dir / "state").mkdir(parents=True, exist_ok=True)
        for old in (self.dir / "state").glob("*.npz"):
            if old.stem not in {file_name(u) for u in states}:
                old.unlink()
        for unit, state in states.items():
            meta = dict(checkpoint.model_meta(state.counter.model), unit=unit, distance_m=state.distance_m,
                        elapsed_s=state.elapsed_s, last_start_ns=state.last_start_ns, n_bags=state.n_bags)
            checkpoint.write(self.dir / "state" / f"{file_name(unit)}.npz", state.counter.get_state(), meta)
        rows = [row for unit in sorted(states) for row in ledger_rows(states[unit], hotspots, critical_damage)]
        _write_table(self.dir / "ledger", rows, COLUMNS)
        _write_csv(self.dir / "errors.csv", [{"bag": b, "reason": r} for b, r in errors], ("bag", "reason"))
        _write_csv(self.dir / "bags.csv", list(counted.values()), BAG_COLUMNS)
        (self.dir / SETTINGS).write_text(json.dumps(settings, indent=2, sort_keys=True))
        return rows


def settings_of(setup, monitor) -> dict:
    """What the ledger's numbers depend on: the fatigue model, the stress setup, D_crit; and
    what its bags' digests are (``inputs.DIGEST_KIND``)."""
    from .inputs import DIGEST_KIND

    model = monitor.model
    return {"model_hash": model.parameter_hash(), "model": model.parameters(), "stress_setup": setup.digest(),
            "bag_digest": DIGEST_KIND,
            "table": setup.table_path, "measure": setup.measure, "points": list(map(str, setup.points)),
            "critical_damage": monitor.critical_damage}


def file_name(unit: str) -> str:
    """A bogie's ``vehicle/bogie`` as a file name (state file, frame VTU)."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in unit.replace("/", "__"))


def ledger_rows(state: UnitState, hotspots, critical_damage: float) -> list[dict]:
    """One row per hotspot of a bogie's state (``hotspots``: element ids, points, labels)."""
    counter = state.counter
    d_closed, d_all = counter.damage, counter.damage_with_residue
    km, hours = state.distance_m / 1e3, state.elapsed_s / 3600.0
    per_km, per_h = damage_rate(d_all, km), damage_rate(d_all, hours)
    left_km, left_h = remaining(d_all, per_km, critical_damage), remaining(d_all, per_h, critical_damage)
    vehicle, _, bogie = state.unit.partition("/")
    ids, points, labels = hotspots
    return [dict(vehicle=vehicle, bogie=bogie, hotspot=labels[i], element_id=int(ids[i]), point=str(points[i]),
                 d_closed=float(d_closed[i]), d_with_residue=float(d_all[i]),
                 cycles=float(counter.cycles_counted[i]), max_range_pa=float(counter.max_range[i]), km=km,
                 hours=hours, damage_per_km=float(per_km[i]), remaining_km=float(left_km[i]),
                 remaining_hours=float(left_h[i]), bags=state.n_bags)
            for i in range(counter.n_channels)]


def _write_csv(path: Path, rows: list[dict], columns) -> None:
    tmp = path.with_suffix(".tmp")
    with tmp.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(columns))
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp, path)


def _write_table(stem: Path, rows: list[dict], columns) -> None:
    """``stem``.parquet (pyarrow) and ``stem``.csv of the same rows."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({c: [r[c] for r in rows] for c in columns}) if rows else \
        pa.table({c: pa.array([], pa.string()) for c in columns})
    tmp = stem.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, stem.with_suffix(".parquet"))
    _write_csv(stem.with_suffix(".csv"), rows, columns)
