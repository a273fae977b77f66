"""What the dashboard shows, kept in bounded memory and turned into JSON-ready snapshots.

The ROS node feeds this from four topics (converted to the plain values below, so this
module needs no ROS); the HTTP server asks for :meth:`DashboardState.snapshot` a few
times a second and sends it to every open page. Everything is bounded: the latest fatigue
state, two :class:`~.trace_buffer.MinMaxTraceBuffer` traces (stress of every hotspot and
the suspension forces) of a fixed window per bogie, and at most ``max_diagnostics``
diagnostic statuses (the least recently updated one is dropped first).

Several bogies (``bogies=("leading", "trailing")``: the chains of ``bogie run --bogies``, one
namespace each) are kept apart: each has its own fatigue state, traces, motion and topic
counts, and the snapshot lists them all under ``bogies`` (the first one's values also stand at
the top level, as with one bogie). The default, one bogie named ``""``, is the root namespace's
``/bogie/...`` topics.

Derived values are kept to one: a hotspot's damage as a fraction of the critical Miner sum,
``damage_with_residue / critical_damage`` (Palmgren-Miner rule: failure is predicted when
the damage sum reaches D_crit; see e.g. Haibach, *Betriebsfestigkeit*, 3rd ed., sec. 3.4).
Every other value is copied from a message, so a ROS tool plotting the topics sees the same
numbers. Snapshots use SI units; the page converts for display (MPa, kN, km, km/h).
"""
from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from bogie_common import topics

from .trace_buffer import MinMaxTraceBuffer, TraceWindow

#: diagnostic_msgs/DiagnosticStatus levels (OK, WARN, ERROR, STALE) by their byte value.
LEVEL_NAMES = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}

#: What each bogie's topics carry, by kind: the relative names of bogie_common.topics.
BOGIE_TOPICS = {"fatigue": topics.FATIGUE_STATE, "stress": topics.STRESS, "forces": topics.FORCES}

_MAX_VALUES_PER_STATUS = 16
_MAX_TEXT = 200


class DashboardInputError(ValueError):
    """A message whose content the dashboard cannot show (names the field and the problem)."""


@dataclass(frozen=True)
class FatigueSummary:
    """The fields of a bogie_msgs/FatigueState the dashboard shows (same names and units)."""

    stamp_s: float
    frame_id: str
    element_ids: Sequence[int]
    points: Sequence[str]
    labels: Sequence[str]
    damage_closed: Sequence[float]
    damage_with_residue: Sequence[float]
    cycles_counted: Sequence[float]
    max_range_pa: Sequence[float]
    damage_rate_per_km: Sequence[float]
    damage_rate_per_hour: Sequence[float]
    remaining_life_km: Sequence[float]
    remaining_life_hours: Sequence[float]
    sn_curve: str
    mean_stress_model: str
    critical_damage: float
    critical_index: int
    elapsed_s: float
    distance_m: float
    last_source_name: str
    last_run_id: str
    last_sequence: int
    blocks_accepted: int
    blocks_rejected: int
    sequence_gaps: int

    def validate(self) -> None:
        """Raise :class:`DashboardInputError` unless the arrays agree and the indices fit."""
        n = len(self.element_ids)
        for name in ("points", "labels", "damage_closed", "damage_with_residue", "cycles_counted",
                     "max_range_pa", "damage_rate_per_km", "damage_rate_per_hour",
                     "remaining_life_km", "remaining_life_hours"):
            if len(getattr(self, name)) != n:
                raise DashboardInputError(
                    f"FatigueState.{name}: {len(getattr(self, name))} entries, "
                    f"but element_ids has {n}")
        if n and not 0 <= self.critical_index < n:
            raise DashboardInputError(
                f"FatigueState.critical_index: {self.critical_index} is not an index of {n} hotspots")
        if not (math.isfinite(self.critical_damage) and self.critical_damage > 0):
            raise DashboardInputError(
                f"FatigueState.critical_damage: must be finite and > 0, got {self.critical_damage!r}")


@dataclass(frozen=True)
class DiagnosticEntry:
    """One diagnostic_msgs/DiagnosticStatus: level 0..3, name, message, hardware id, key/values."""

    name: str
    level: int
    message: str
    hardware_id: str
    values: tuple[tuple[str, str], ...]


def hotspot_key(element_id: int, point: str) -> str:
    """The identity of a hotspot shared by StressBlock columns and FatigueState entries."""
    return f"{int(element_id)}/{point}"


def json_number(value: float) -> float | str | None:
    """A float for JSON: finite as is, +-inf as "Infinity"/"-Infinity" (JS ``Number()``
    reads them back), NaN as None. Plain JSON has no non-finite numbers."""
    value = float(value)
    if math.isfinite(value):
        return value
    if math.isnan(value):
        return None
    return "Infinity" if value > 0 else "-Infinity"


def _rounded_series(values: np.ndarray, significant: int = 5) -> list:
    """A trace column as a JSON list rounded to ``significant`` digits of its largest magnitude
    (the plot cannot show more; it keeps the page's messages small). NaN becomes None."""
    scale = float(np.nanmax(np.abs(values))) if values.size and not np.all(np.isnan(values)) else 0.0
    decimals = significant - 1 - math.floor(math.log10(scale)) if scale > 0 else 0
    rounded = np.round(values, decimals).tolist()
    if np.isnan(values).any():
        rounded = [None if v != v else v for v in rounded]
    return rounded


def _clip_text(text: str) -> str:
    text = str(text)
    return text if len(text) <= _MAX_TEXT else text[:_MAX_TEXT - 1] + "\u2026"


def bogie_topic(bogie: str, kind: str) -> str:
    """The absolute topic of a bogie's ``kind`` ("fatigue", "stress", "forces"): the relative
    name in the bogie's namespace (``""``: the root namespace)."""
    return topics.absolute(BOGIE_TOPICS[kind], "/" + bogie)


class _BogieView:
    """What the page shows of one bogie: its fatigue state, traces, motion and topic counts."""

    def __init__(self, name: str, window_s: float, n_buckets: int):
        self.name = name
        self.stress = MinMaxTraceBuffer(window_s, n_buckets)
        self.forces = MinMaxTraceBuffer(window_s, n_buckets)
        self.stress_labels: dict[str, str] = {}
        self.stress_measure = ""
        self.fatigue: FatigueSummary | None = None
        self.motion: dict | None = None
        self.topic = {kind: bogie_topic(name, kind) for kind in BOGIE_TOPICS}


class DashboardState:
    """Thread-safe, bounded store of the latest values (written by ROS callbacks, read by HTTP).

    ``bogies`` names the bogies shown (namespaces without the slash; ``""`` the root
    namespace); the ``bogie`` argument of the update methods picks one (None: the first).
    """

    def __init__(self, window_s: float = 20.0, n_buckets: int = 300, max_diagnostics: int = 32,
                 clock: Callable[[], float] = time.monotonic, bogies: Sequence[str] = ("",)):
        if not (isinstance(max_diagnostics, int) and max_diagnostics >= 1):
            raise DashboardInputError(f"max_diagnostics: must be an integer >= 1, got {max_diagnostics!r}")
        if not bogies or len(set(bogies)) != len(bogies) or any(not isinstance(b, str) for b in bogies):
            raise DashboardInputError(f"bogies: one or more distinct names expected, got {list(bogies)!r}")
        self._lock = threading.Lock()
        self._clock = clock
        self._bogies = {name: _BogieView(name, window_s, n_buckets) for name in bogies}
        self._window_s = next(iter(self._bogies.values())).stress.window_s
        self._diagnostics: OrderedDict[str, tuple[DiagnosticEntry, float]] = OrderedDict()
        self._max_diagnostics = max_diagnostics
        self._received = {topic: [0, None] for view in self._bogies.values() for topic in view.topic.values()}
        self._received[topics.DIAGNOSTICS] = [0, None]

    @property
    def bogies(self) -> tuple[str, ...]:
        """The bogies shown, in the order given."""
        return tuple(self._bogies)

    def _view(self, bogie: str | None) -> _BogieView:
        if bogie is None:
            return next(iter(self._bogies.values()))
        if bogie not in self._bogies:
            raise DashboardInputError(f"bogie {bogie!r}: not one of the bogies shown {list(self._bogies)}")
        return self._bogies[bogie]

    def _count(self, topic: str) -> None:
        entry = self._received[topic]
        entry[0] += 1
        entry[1] = self._clock()

    def update_fatigue(self, summary: FatigueSummary, bogie: str | None = None) -> None:
        """Keep the newest fatigue state of a bogie (a bad one raises and is not kept)."""
        summary.validate()
        view = self._view(bogie)
        with self._lock:
            view.fatigue = summary
            self._count(view.topic["fatigue"])

    def add_stress_block(self, stamp_s: float, sample_period_s: float, element_ids: Sequence[int],
                         points: Sequence[str], labels: Sequence[str], measure: str,
                         data_pa: np.ndarray, speed_m_s: float, distance_m: float,
                         bogie: str | None = None) -> None:
        """Add a StressBlock: ``data_pa`` shaped (n_samples, n_hotspots) [Pa]."""
        if not len(element_ids) == len(points) == len(labels):
            raise DashboardInputError(
                f"StressBlock: element_ids ({len(element_ids)}), points ({len(points)}) and "
                f"labels ({len(labels)}) must have one entry per hotspot")
        keys = tuple(hotspot_key(e, p) for e, p in zip(element_ids, points))
        view = self._view(bogie)
        with self._lock:
            view.stress.add_block(stamp_s, sample_period_s, keys, data_pa)
            view.stress_labels = dict(zip(keys, labels))
            view.stress_measure = measure
            self._set_motion(view, "stress", stamp_s, speed_m_s, distance_m)
            self._count(view.topic["stress"])

    def add_force_block(self, stamp_s: float, sample_period_s: float, channel_names: Sequence[str],
                        data_n: np.ndarray, speed_m_s: float, distance_m: float,
                        bogie: str | None = None) -> None:
        """Add a ForceBlock: ``data_n`` shaped (n_samples, n_channels) [N]."""
        view = self._view(bogie)
        with self._lock:
            view.forces.add_block(stamp_s, sample_period_s, tuple(channel_names), data_n)
            self._set_motion(view, "forces", stamp_s, speed_m_s, distance_m)
            self._count(view.topic["forces"])

    def _set_motion(self, view: _BogieView, kind: str, stamp_s: float, speed_m_s: float,
                    distance_m: float) -> None:
        # Speed and distance come from the forces (the start of the graph); from the stress
        # blocks (which copy them) only while no force block has been seen.
        if kind == "stress" and self._received[view.topic["forces"]][1] is not None:
            return
        view.motion = {"topic": view.topic[kind], "stamp_s": stamp_s, "speed_m_s": json_number(speed_m_s),
                       "distance_m": json_number(distance_m)}

    def update_diagnostics(self, statuses: Sequence[DiagnosticEntry]) -> None:
        """Keep the newest status of each name; past ``max_diagnostics`` names drop the one
        updated longest ago. Snapshots list them sorted by name."""
        now = self._clock()
        with self._lock:
            for status in statuses:
                self._diagnostics.pop(status.name, None)
                self._diagnostics[status.name] = (status, now)
                while len(self._diagnostics) > self._max_diagnostics:
                    self._diagnostics.popitem(last=False)
            self._count(topics.DIAGNOSTICS)

    def snapshot(self) -> dict:
        """Everything the page shows, as plain JSON-ready values (SI units): per bogie under
        ``bogies`` (in order), the first bogie's also at the top level."""
        with self._lock:
            now = self._clock()
            taken = [(view, view.fatigue, view.stress.window(), view.forces.window(), dict(view.stress_labels),
                      view.stress_measure, dict(view.motion) if view.motion else None)
                     for view in self._bogies.values()]
            # Sorted by name, so that rows keep their place on the page.
            diagnostics = sorted(((status, now - seen) for status, seen in self._diagnostics.values()),
                                 key=lambda item: item[0].name)
            seen = self._topics(now)
        bogies = [{
            "name": view.name,
            "fatigue": self._fatigue_json(fatigue, seen[view.topic["fatigue"]]["age_s"]),
            "stress": self._stress_json(stress, fatigue, labels, measure),
            "forces": self._forces_json(forces),
            "motion": motion,
            "topics": {topic: seen[topic] for topic in view.topic.values()},
        } for view, fatigue, stress, forces, labels, measure, motion in taken]
        first = {key: value for key, value in bogies[0].items() if key not in ("name", "topics")}
        return {
            "window_s": self._window_s,
            **first,
            "bogies": bogies,
            "diagnostics": [self._status_json(status, age) for status, age in diagnostics],
            "topics": seen,
        }

    def topics(self) -> dict[str, dict]:
        """Per topic: messages received and seconds since the last one (None: never)."""
        with self._lock:
            return self._topics(self._clock())

    def _topics(self, now: float) -> dict[str, dict]:
        return {topic: {"count": count, "age_s": None if seen is None else now - seen}
                for topic, (count, seen) in self._received.items()}

    @staticmethod
    def _fatigue_json(f: FatigueSummary | None, age_s: float | None) -> dict | None:
        if f is None:
            return None
        hotspots = []
        for i in range(len(f.element_ids)):
            damage = float(f.damage_with_residue[i])
            hotspots.append({
                "key": hotspot_key(f.element_ids[i], f.points[i]),
                "element_id": int(f.element_ids[i]), "point": f.points[i], "label": f.labels[i],
                "damage": json_number(damage),
                "fraction": json_number(damage / f.critical_damage),
                "damage_closed": json_number(f.damage_closed[i]),
                "cycles": json_number(f.cycles_counted[i]),
                "max_range_pa": json_number(f.max_range_pa[i]),
                "rate_per_km": json_number(f.damage_rate_per_km[i]),
                "rate_per_hour": json_number(f.damage_rate_per_hour[i]),
                "life_km": json_number(f.remaining_life_km[i]),
                "life_hours": json_number(f.remaining_life_hours[i]),
            })
        return {
            "stamp_s": f.stamp_s, "frame_id": f.frame_id, "age_s": age_s,
            "critical_damage": f.critical_damage, "critical_index": int(f.critical_index),
            "sn_curve": f.sn_curve, "mean_stress_model": f.mean_stress_model,
            "elapsed_s": json_number(f.elapsed_s), "distance_m": json_number(f.distance_m),
            "last_source_name": f.last_source_name, "last_run_id": f.last_run_id,
            "last_sequence": int(f.last_sequence), "blocks_accepted": int(f.blocks_accepted),
            "blocks_rejected": int(f.blocks_rejected), "sequence_gaps": int(f.sequence_gaps),
            "hotspots": hotspots,
        }

    @staticmethod
    def _stress_json(window: TraceWindow, fatigue: FatigueSummary | None,
                     labels: dict[str, str], measure: str) -> dict | None:
        """The trace of the critical hotspot (None before both stress and fatigue arrived)."""
        if fatigue is None or window.latest_s is None or not len(fatigue.element_ids):
            return None
        ci = fatigue.critical_index
        key = hotspot_key(fatigue.element_ids[ci], fatigue.points[ci])
        if key not in window.channels:
            return None
        column = window.channels.index(key)
        return {
            "key": key, "label": labels.get(key, key), "measure": measure,
            "latest_s": window.latest_s,
            "t_s": _rounded_series(window.start_s - window.latest_s, 6),
            "min_pa": _rounded_series(window.minimum[:, column]),
            "max_pa": _rounded_series(window.maximum[:, column]),
        }

    @staticmethod
    def _forces_json(window: TraceWindow) -> dict | None:
        if window.latest_s is None:
            return None
        return {
            "channels": list(window.channels), "latest_s": window.latest_s,
            "t_s": _rounded_series(window.start_s - window.latest_s, 6),
            "min_n": [_rounded_series(window.minimum[:, c]) for c in range(len(window.channels))],
            "max_n": [_rounded_series(window.maximum[:, c]) for c in range(len(window.channels))],
        }

    @staticmethod
    def _status_json(status: DiagnosticEntry, age_s: float) -> dict:
        return {
            "name": _clip_text(status.name), "level": status.level,
            "level_name": LEVEL_NAMES.get(status.level, str(status.level)),
            "message": _clip_text(status.message), "hardware_id": _clip_text(status.hardware_id),
            "values": [[_clip_text(k), _clip_text(v)] for k, v in status.values[:_MAX_VALUES_PER_STATUS]],
            "age_s": age_s,
        }
