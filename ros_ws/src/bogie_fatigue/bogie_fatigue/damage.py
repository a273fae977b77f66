"""Palmgren-Miner damage, life and remaining life; the offline damage table.

Miner's rule (Miner 1945; thesis eq. 6.5): D = sum_i n_i / N_i, with N_i the cycles to
failure at the mean-stress corrected amplitude of cycle i; cycles of infinite life add 0.
Failure is predicted at D = D_crit (1.0 by default).  From a damage D accumulated over an
exposure (one event, a distance, a time):

* life in repetitions of the event = D_crit / D (the thesis's "cycles to failure" of the
  load history; inf for D = 0);
* damage rate = D / exposure; remaining exposure = (D_crit - D) / rate (0 once D >= D_crit,
  inf for a zero rate).
"""
import hashlib
import json
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from . import _kernel
from .mean_stress import MeanStressCorrection
from .rainflow import StreamingRainflow


class FatigueModel:
    """An S-N curve (``sn.SNCurve``), an optional mean-stress correction, and optionally the
    material data they were derived from (``material``: plain dict, part of the parameters)."""

    def __init__(self, sn_curve, mean_stress=None, material=None):
        if mean_stress is not None and not isinstance(mean_stress, MeanStressCorrection):
            raise ValueError(f"mean_stress: expected a MeanStressCorrection or None, got {type(mean_stress).__name__}")
        self.sn = sn_curve
        self.mean_stress = mean_stress
        self.material = dict(material) if material else None

    def kernel_model(self):
        """The numeric model tuple of ``_kernel`` (see its module docstring)."""
        ms = self.mean_stress.kernel_params() if self.mean_stress else (_kernel.MS_NONE, 1.0, 0.5, True)
        return ms + self.sn.kernel_arrays()

    def parameters(self):
        """Plain-data description of every parameter that changes the damage."""
        out = {"sn_curve": self.sn.parameters(),
               "mean_stress": self.mean_stress.parameters() if self.mean_stress else {"model": "none"}}
        if self.material:
            out["material"] = self.material
        return out

    def parameter_hash(self):
        """SHA-256 of the canonical JSON of ``parameters()`` (floats written exactly by repr)."""
        text = json.dumps(self.parameters(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def cycle_damage(self, range_pa, mean_pa, count=1.0):
        """Damage count / N of each cycle (vectorised; inf for static failure)."""
        shaped = np.broadcast_arrays(np.asarray(range_pa, np.float64), np.asarray(mean_pa, np.float64),
                                     np.asarray(count, np.float64))
        r, m, c = (np.array(a, dtype=np.float64).ravel() for a in shaped)
        if np.isnan(r).any() or (r < 0).any() or np.isnan(m).any():
            raise ValueError("range_pa/mean_pa: ranges must be >= 0 and nothing NaN")
        out = np.empty(r.size)
        _kernel.cycle_damage_vec(r, m, c, self.kernel_model(), out)
        return out.reshape(shaped[0].shape)

    def damage(self, cycles):
        """Miner damage of cycle rows (range, mean, count, ...) as from ``rainflow.count_cycles``."""
        rows = np.asarray(cycles, dtype=np.float64)
        if rows.size == 0:
            return 0.0
        if rows.ndim != 2 or rows.shape[1] < 3:
            raise ValueError(f"cycles: expected rows (range, mean, count, ...), got shape {rows.shape}")
        return math.fsum(self.cycle_damage(rows[:, 0], rows[:, 1], rows[:, 2]))

    def describe(self):
        ms = self.mean_stress.model if self.mean_stress else "none"
        return self.sn.description, ms


def miner_damage(counts, cycles_to_failure):
    """D = sum n_i / N_i; N_i = inf contributes 0, N_i = 0 (static failure) gives inf."""
    n = np.asarray(counts, dtype=np.float64)
    big_n = np.asarray(cycles_to_failure, dtype=np.float64)
    if n.shape != big_n.shape or (n < 0).any() or (big_n < 0).any() or np.isnan(n).any() or np.isnan(big_n).any():
        raise ValueError("counts/cycles_to_failure: need equal shapes, values >= 0, no NaN")
    with np.errstate(divide="ignore"):
        ratio = np.where(np.isinf(big_n), 0.0, n / big_n)
    return math.fsum(ratio.ravel())


def _check_critical(critical_damage):
    if not (math.isfinite(critical_damage) and critical_damage > 0):
        raise ValueError(f"critical_damage: must be finite and > 0, got {critical_damage}")


def life(damage, critical_damage=1.0):
    """Repetitions of the damaging event to failure: D_crit / D (inf where D = 0)."""
    _check_critical(critical_damage)
    d = np.asarray(damage, dtype=np.float64)
    if np.isnan(d).any() or (d < 0).any():
        raise ValueError("damage: must be >= 0 and not NaN")
    with np.errstate(divide="ignore"):
        out = np.where(d > 0, critical_damage / np.where(d > 0, d, 1.0), np.inf)
    return out if out.ndim else float(out)


def damage_rate(damage, exposure):
    """Damage per unit of exposure (per km, per hour, ...); 0 where the exposure is 0."""
    d = np.asarray(damage, dtype=np.float64)
    if not (math.isfinite(exposure) and exposure >= 0):
        raise ValueError(f"exposure: must be finite and >= 0, got {exposure}")
    out = d / exposure if exposure > 0 else np.zeros_like(d)
    return out if np.ndim(out) else float(out)


def remaining(damage, rate, critical_damage=1.0):
    """Exposure left until D_crit at the given damage rate: (D_crit - D) / rate.

    0 where D >= D_crit, inf where the rate is 0 and D < D_crit. One compiled pass
    (:func:`_remaining`): a fatigue state asks for two per 1,000 hotspots, which cost 0.27 ms
    as a dozen numpy passes with their checks (bench_graph "Work per block").
    """
    _check_critical(critical_damage)
    d, r = np.broadcast_arrays(np.asarray(damage, np.float64), np.asarray(rate, np.float64))
    out = np.empty(d.shape)
    if not _remaining(d.ravel(), r.ravel(), float(critical_damage), out.reshape(-1)):
        raise ValueError("damage/rate: rates must be >= 0 and nothing NaN")
    return out if out.ndim else float(out)


@njit(cache=True, nogil=True, error_model="numpy")
def _remaining(d, r, critical_damage, out):
    """``out[i]`` = max(D_crit - d[i], 0) / r[i] (0 where nothing is left, inf where the rate is 0);
    False (``out`` unfinished) at a NaN damage or a rate that is NaN or < 0."""
    for i in range(d.size):
        if math.isnan(d[i]) or not r[i] >= 0.0:
            return False
        left = max(critical_damage - d[i], 0.0)
        out[i] = 0.0 if left == 0.0 else (left / r[i] if r[i] > 0.0 else math.inf)
    return True


@dataclass
class DamageTable:
    """Per-hotspot damage of a stress history (arrays of length n_hotspots)."""
    damage_closed: np.ndarray        # closed cycles only [-]
    damage_with_residue: np.ndarray  # residue counted as half cycles [-]
    cycles_counted: np.ndarray       # closed cycles (full 1, half 0.5)
    max_range_pa: np.ndarray         # largest range seen [Pa]
    n_samples: int

    def life_repetitions(self, critical_damage=1.0):
        """Repetitions of the history to failure, from the damage with residue."""
        return life(self.damage_with_residue, critical_damage)


def damage_table(stress_pa, model, chunk_rows=65536, threads=None):
    """Damage table of a stress history ``stress_pa`` (n_samples, n_hotspots) [Pa].

    The streaming kernel run over the history (on ``threads`` threads; None or 0: every
    core); identical to what the fatigue node accumulates from the same samples, whatever
    their block structure and thread count.
    """
    x = np.asarray(stress_pa, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] < 1:
        raise ValueError(f"stress_pa: expected shape (n_samples, n_hotspots), got {x.shape}")
    counter = StreamingRainflow(x.shape[1], model=model, threads=threads)
    for r0 in range(0, x.shape[0], chunk_rows):
        counter.push(x[r0:r0 + chunk_rows])
    return DamageTable(counter.damage, counter.damage_with_residue, counter.cycles_counted, counter.max_range,
                       x.shape[0])
