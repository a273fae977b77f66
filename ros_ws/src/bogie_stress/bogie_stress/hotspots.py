"""Hotspot selection: which stress points the on-line monitor follows.

Either an explicit list (:meth:`UnitStressTable.select`) or the top N points by a
screening score, greedily, skipping excluded points and any point closer than a
minimum spacing to one already chosen (so the hotspots are not all neighbours of one
peak element). Exclusions: points within a radius of load introduction points (RBE3
spiders and point loads give artificial local peaks; thesis Sec. 5.2.4) and named element
sets such as the shell-solid interfaces, where the thesis found artificial
concentrations (Secs. 5.2.3 and 8.3).

Screening scores:

* ``stress``: the largest absolute value of a measure under a set of reference loads
  (default: each channel's unit load alone);
* ``damage``: a damage model applied to the stress history under a reference force
  history. Any callable ``(stress (n_samples, n_points) [Pa]) -> damage (n_points,)``
  works (e.g. one from bogie_fatigue); the default, :func:`relative_basquin_damage`,
  ranks by ``sum n_i (range_i)^m``: Miner's sum for a one-slope S-N curve without its
  constant, which does not change the ranking.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping

import numpy as np

from .unit_stress_table import UnitStressTable

DamageModel = Callable[[np.ndarray], np.ndarray]


def reference_unit_loads(table: UnitStressTable) -> np.ndarray:
    """(n_channels, n_channels) forces [N]: each channel's unit load alone, one per row."""
    return np.diag(table.unit_loads_n)


def stress_scores(table: UnitStressTable, reference_forces_n=None,
                  measure: str = "von_mises") -> np.ndarray:
    """Largest |measure| [Pa] per point over the rows of ``reference_forces_n``."""
    forces = reference_unit_loads(table) if reference_forces_n is None else reference_forces_n
    return np.max(np.abs(table.superpose(forces, measure)), axis=0)


def relative_basquin_damage(stress_pa: np.ndarray, slope: float = 3.0) -> np.ndarray:
    """``sum_i n_i * range_i**slope`` per column, cycles by rainflow counting (ASTM
    E1049-85, ``bogie_fatigue.rainflow.count_cycles``; residue as half cycles, 0.5 each).
    Proportional to Miner's damage for an S-N curve ``N = C / range**slope`` (slope 3 for
    welded steel, EN 1993-1-9)."""
    from bogie_fatigue.rainflow import count_cycles

    if not slope > 0:
        raise ValueError(f"slope: must be positive (got {slope!r})")
    damage = np.zeros(stress_pa.shape[1])
    for column in range(stress_pa.shape[1]):
        cycles = count_cycles(stress_pa[:, column])
        damage[column] = np.sum(cycles[:, 2] * cycles[:, 0] ** slope)
    return damage


def damage_scores(table: UnitStressTable, force_history_n, damage_model: DamageModel | None = None,
                  measure: str = "signed_von_mises") -> np.ndarray:
    """Damage per point under ``force_history_n`` (n_samples, n_channels) [N]."""
    stress = table.superpose(force_history_n, measure)
    model = relative_basquin_damage if damage_model is None else damage_model
    damage = np.asarray(model(stress), dtype=float)
    if damage.shape != (table.n_points,):
        raise ValueError(f"damage_model: returned shape {damage.shape}, expected "
                         f"({table.n_points},) (one damage per point)")
    return damage


def exclusion_mask(table: UnitStressTable, near_points_m: Iterable = (), radius_m: float = 0.0,
                   element_sets: Mapping[str, Iterable[int]] | None = None,
                   excluded_sets: Iterable[str] = ()) -> np.ndarray:
    """Boolean (n_points,): True for points to skip, i.e. within ``radius_m`` of any of
    ``near_points_m`` (xyz [m]) or in an element set named in ``excluded_sets``."""
    excluded = np.zeros(table.n_points, dtype=bool)
    near = np.asarray(list(near_points_m), dtype=float).reshape(-1, 3)
    if len(near):
        if not radius_m > 0:
            raise ValueError(f"exclusion radius: must be positive (got {radius_m!r})")
        _require_coordinates(table, "excluding points near load introduction points")
        distance = np.linalg.norm(table.coordinates_m[:, None, :] - near[None], axis=2)
        excluded |= np.any(distance <= radius_m, axis=1)
    element_sets = element_sets or {}
    for name in excluded_sets:
        if name not in element_sets:
            raise ValueError(f"excluded element set {name!r} is not defined "
                             f"(known sets: {sorted(element_sets)})")
        excluded |= np.isin(table.element_ids, np.asarray(list(element_sets[name]), dtype=np.int64))
    return excluded


def pick_top(scores: np.ndarray, coordinates_m: np.ndarray, count: int,
             min_spacing_m: float = 0.0, excluded: np.ndarray | None = None) -> list[int]:
    """Indices of up to ``count`` highest-scoring points, greedily: a point is taken
    unless excluded or closer than ``min_spacing_m`` to one taken before."""
    if count < 1:
        raise ValueError(f"top: the number of hotspots must be at least 1 (got {count})")
    if min_spacing_m < 0:
        raise ValueError(f"minimum spacing: must be >= 0 (got {min_spacing_m!r})")
    chosen: list[int] = []
    for index in np.argsort(-np.asarray(scores), kind="stable"):
        if excluded is not None and excluded[index]:
            continue
        if min_spacing_m > 0 and chosen:
            gaps = np.linalg.norm(coordinates_m[chosen] - coordinates_m[index], axis=1)
            if np.any(gaps < min_spacing_m):
                continue
        chosen.append(int(index))
        if len(chosen) == count:
            break
    return chosen


def select_hotspots(table: UnitStressTable, count: int, *, screening: str = "stress",
                    reference_forces_n=None, damage_model: DamageModel | None = None,
                    measure: str | None = None, near_points_m: Iterable = (),
                    radius_m: float = 0.0, element_sets=None, excluded_sets: Iterable[str] = (),
                    min_spacing_m: float = 0.0) -> tuple[list[int], np.ndarray]:
    """(indices, scores) of the top ``count`` hotspots by ``screening`` (``"stress"``
    or ``"damage"``; damage needs ``reference_forces_n`` as a force history)."""
    if screening == "stress":
        scores = stress_scores(table, reference_forces_n, measure or "von_mises")
    elif screening == "damage":
        if reference_forces_n is None:
            raise ValueError("damage screening: needs a reference force history")
        scores = damage_scores(table, reference_forces_n, damage_model,
                               measure or "signed_von_mises")
    else:
        raise ValueError(f"screening: {screening!r} is not 'stress' or 'damage'")
    excluded = exclusion_mask(table, near_points_m, radius_m, element_sets, excluded_sets)
    if min_spacing_m > 0:
        _require_coordinates(table, "a minimum hotspot spacing")
    chosen = pick_top(scores, table.coordinates_m, count, min_spacing_m, excluded)
    return chosen, scores[chosen]


def _require_coordinates(table: UnitStressTable, purpose: str) -> None:
    if np.isnan(table.coordinates_m).any():
        raise ValueError(f"{purpose} needs point coordinates, but the table has none for "
                         f"{int(np.isnan(table.coordinates_m).any(axis=1).sum())} points "
                         f"(build it with the model's BDF: --bdf)")
