"""What the dashboard shows, kept in bounded memory and turned into JSON-ready snapshots.

The ROS node feeds this from four topics (converted to the plain values below, so this
module needs no ROS); the HTTP server asks for :meth:`DashboardState.snapshot_json` a few
times a second and sends it to every open page. Everything is bounded: the latest fatigue
state, two :class:`~.trace_buffer.MinMaxTraceBuffer` traces (stress and suspension forces)
of a fixed window per bogie, and at most ``max_diagnostics`` diagnostic statuses (the least
recently updated one is dropped first).

The stress trace comes decimated upstream: the stress node's min/max envelope
(bogie_msgs/StressEnvelope, about 200 windows a second), never the full-rate stress blocks. What
an envelope costs does not grow with the number of hotspots either: the page draws the
critical hotspot's trace, so only ``trace_hotspots`` columns of each message are kept (the
critical hotspot and the next most damaged of the latest fatigue state, so that a hotspot
that becomes critical has its trace already; before the first state, the block's first
columns). Nor does what a snapshot costs grow with the number of its readers or of the
states received: a fatigue state is turned into JSON once, on the first snapshot after it
arrived, and that text is used for the top level and the ``bogies`` entry alike.

Blocks carry their run and sequence number; a gap within a run is a block the dashboard
never saw (its block subscriptions keep only the latest block, so a busy dashboard drops
blocks rather than holding the graph back). Each topic's ``dropped`` counts them.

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

import json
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
BOGIE_TOPICS = {"fatigue": topics.FATIGUE_STATE, "stress": topics.STRESS_ENVELOPE, "forces": topics.FORCES}

_MAX_VALUES_PER_STATUS = 16
_ROWS_PER_CALL = 100      # hotspots per json.dumps call (see DashboardState._fatigue_text)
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


def encode_json(value) -> str:
    """Compact JSON on one line (an SSE ``data:`` field ends at a newline); no NaN/inf allowed."""
    return json.dumps(value, separators=(",", ":"), allow_nan=False)


def _json_object(items: Sequence[tuple[str, str]]) -> str:
    """A JSON object from keys and their values' JSON text (encoded once, used where needed)."""
    return "{" + ",".join(f"{encode_json(key)}:{text}" for key, text in items) + "}"


def _json_values(values) -> list:
    """An array's values for JSON: floats as they are, non-finite ones as :func:`json_number`."""
    array = np.asarray(values, dtype=float)
    if np.isfinite(array).all():
        return array.tolist()
    return [json_number(v) for v in array.tolist()]


def hotspot_key(element_id: int, point: str) -> str:
    """The identity of a hotspot shared by StressEnvelope columns and FatigueState entries."""
    return f"{int(element_id)}/{point}"


def table_rows(f: "FatigueSummary", n_rows: int) -> np.ndarray:
    """The indices (ascending: the state's order) of the ``n_rows`` hotspots the page's table
    lists: the critical one and the most damaged (``damage_with_residue``; ties, as when every
    damage is 0, go to the larger ``max_range_pa``: the stress range nearest to doing damage)."""
    n = len(f.element_ids)
    if n <= n_rows:
        return np.arange(n)
    damage = np.nan_to_num(np.asarray(f.damage_with_residue, dtype=float), nan=-np.inf)
    max_range = np.nan_to_num(np.asarray(f.max_range_pa, dtype=float), nan=-np.inf)
    order = np.lexsort((-max_range, -damage))
    chosen = [int(f.critical_index)] + [int(i) for i in order[:n_rows] if i != f.critical_index][:n_rows - 1]
    return np.sort(np.array(chosen, dtype=np.intp))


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


class _StressColumns:
    """The hotspots of a stress envelope's columns: their keys, labels and column numbers. Made
    again only when a message names other columns (the node passes the same lists while the
    names are unchanged, so that is an identity test per block)."""

    def __init__(self, element_ids: Sequence[int], points: Sequence[str], labels: Sequence[str]):
        if not len(element_ids) == len(points) == len(labels):
            raise DashboardInputError(
                f"StressEnvelope: element_ids ({len(element_ids)}), points ({len(points)}) and "
                f"labels ({len(labels)}) must have one entry per hotspot")
        self.names = (element_ids, points, labels)
        self.keys = tuple(hotspot_key(e, p) for e, p in zip(element_ids, points))
        self.labels = dict(zip(self.keys, labels))
        self.column = {key: column for column, key in enumerate(self.keys)}

    def same(self, element_ids, points, labels) -> bool:
        if all(a is b for a, b in zip(self.names, (element_ids, points, labels))):
            return True
        return (list(points) == list(self.names[1]) and list(labels) == list(self.names[2])
                and np.array_equal(np.asarray(element_ids), np.asarray(self.names[0])))


class _TopicCount:
    """Messages received on a topic, when the last one came and the blocks never seen (gaps
    in the sequence numbers of one run)."""

    __slots__ = ("count", "seen", "dropped", "run_id", "sequence")

    def __init__(self):
        self.count, self.seen, self.dropped = 0, None, 0
        self.run_id, self.sequence = None, None

    def received(self, now: float, stream: tuple[str, int] | None) -> None:
        self.count += 1
        self.seen = now
        if stream is None:
            return
        run_id, sequence = stream
        if run_id == self.run_id and self.sequence is not None and sequence > self.sequence:
            self.dropped += sequence - self.sequence - 1
        self.run_id, self.sequence = run_id, sequence

    def json(self, now: float) -> dict:
        return {"count": self.count, "age_s": None if self.seen is None else now - self.seen,
                "dropped": self.dropped}


class _BogieView:
    """What the page shows of one bogie: its fatigue state, traces, motion and topic counts."""

    def __init__(self, name: str, window_s: float, n_buckets: int):
        self.name = name
        self.stress = MinMaxTraceBuffer(window_s, n_buckets)
        self.forces = MinMaxTraceBuffer(window_s, n_buckets)
        self.stress_labels: dict[str, str] = {}
        self.stress_columns: _StressColumns | None = None
        self.stress_measure = ""
        self.fatigue: FatigueSummary | None = None
        self.fatigue_text: str | None = None      # the state's JSON (its table's rows) without age_s, on demand
        self.full_text: str | None = None         # the same with every hotspot (hotspots_json), on demand
        self.traced: tuple[str, ...] | None = None  # hotspot keys whose stress is kept (None: no state yet)
        self.pending: Callable[[], FatigueSummary] | None = None  # the newest state offered, not read yet
        self.motion: dict | None = None
        self.topic = {kind: bogie_topic(name, kind) for kind in BOGIE_TOPICS}


class DashboardState:
    """Thread-safe, bounded store of the latest values (written by ROS callbacks, read by HTTP).

    ``bogies`` names the bogies shown (namespaces without the slash; ``""`` the root
    namespace); the ``bogie`` argument of the update methods picks one (None: the first).
    ``trace_hotspots``: how many hotspots' stress is kept per bogie (the critical one first).
    ``table_hotspots``: how many hotspots the snapshot's table lists per bogie (the critical one and
    the most damaged, see :func:`table_rows`); :meth:`hotspots_json` has them all.
    """

    def __init__(self, window_s: float = 20.0, n_buckets: int = 300, max_diagnostics: int = 32,
                 clock: Callable[[], float] = time.monotonic, bogies: Sequence[str] = ("",),
                 trace_hotspots: int = 8, table_hotspots: int = 20,
                 on_unreadable: Callable[[str, ValueError], None] | None = None):
        if not (isinstance(max_diagnostics, int) and max_diagnostics >= 1):
            raise DashboardInputError(f"max_diagnostics: must be an integer >= 1, got {max_diagnostics!r}")
        if not (isinstance(trace_hotspots, int) and trace_hotspots >= 1):
            raise DashboardInputError(f"trace_hotspots: must be an integer >= 1, got {trace_hotspots!r}")
        if not (isinstance(table_hotspots, int) and table_hotspots >= 1):
            raise DashboardInputError(f"table_hotspots: must be an integer >= 1, got {table_hotspots!r}")
        if not bogies or len(set(bogies)) != len(bogies) or any(not isinstance(b, str) for b in bogies):
            raise DashboardInputError(f"bogies: one or more distinct names expected, got {list(bogies)!r}")
        self._lock = threading.Lock()
        self._settling = threading.Lock()   # one reader of the offered states at a time (settle)
        self._clock = clock
        self._bogies = {name: _BogieView(name, window_s, n_buckets) for name in bogies}
        self._window_s = next(iter(self._bogies.values())).stress.window_s
        self._diagnostics: OrderedDict[str, tuple[DiagnosticEntry, float]] = OrderedDict()
        self._max_diagnostics = max_diagnostics
        self._trace_hotspots = trace_hotspots
        self._table_hotspots = table_hotspots
        self._received = {topic: _TopicCount() for view in self._bogies.values() for topic in view.topic.values()}
        self._received[topics.DIAGNOSTICS] = _TopicCount()
        self._on_unreadable = on_unreadable   # a state offered that cannot be read (the node: a warning)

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

    def _count(self, topic: str, stream: tuple[str, int] | None = None) -> None:
        self._received[topic].received(self._clock(), stream)

    def update_fatigue(self, summary: FatigueSummary, bogie: str | None = None) -> None:
        """Keep the newest fatigue state of a bogie (a bad one raises and is not kept)."""
        view = self._view(bogie)
        self._keep_fatigue(view, summary)
        with self._lock:
            self._count(view.topic["fatigue"])

    def _keep_fatigue(self, view: _BogieView, summary: FatigueSummary) -> None:
        summary.validate()
        traced = self._most_damaged(summary)
        with self._lock:
            view.fatigue, view.fatigue_text, view.full_text, view.traced = summary, None, None, traced

    def offer_fatigue(self, load: Callable[[], FatigueSummary], bogie: str | None = None) -> None:
        """A fatigue state received (counted now) and read later: ``load()`` makes its summary
        when :meth:`settle` runs (the snapshots call it), and only the newest state offered by
        then is read. States come up to once per force block (67-100 a second), pages ask a
        few times a second: reading each state as it came cost the dashboard 0.4 ms per state of
        1,000 hotspots (its CDR decoding, the checks, the ranking of the traced hotspots)."""
        view = self._view(bogie)
        with self._lock:
            view.pending = load
            self._count(view.topic["fatigue"])

    def settle(self) -> None:
        """Read the newest fatigue state offered to each bogie since the last call (as
        :meth:`update_fatigue`); one that cannot be read (``load`` or the checks raise a
        ValueError) is not kept and goes to ``on_unreadable(topic, error)`` (raised without it)."""
        with self._settling:
            for view in self._bogies.values():
                with self._lock:
                    load, view.pending = view.pending, None
                if load is None:
                    continue
                try:
                    self._keep_fatigue(view, load())
                except ValueError as error:
                    if self._on_unreadable is None:
                        raise
                    self._on_unreadable(view.topic["fatigue"], error)

    def _most_damaged(self, f: FatigueSummary) -> tuple[str, ...]:
        """The keys of the critical hotspot and the next most damaged, ``trace_hotspots`` in all
        (:func:`table_rows`)."""
        return tuple(hotspot_key(f.element_ids[i], f.points[i]) for i in table_rows(f, self._trace_hotspots))

    def add_stress_envelope(self, stamp_s: float, window_period_s: float, element_ids: Sequence[int],
                            points: Sequence[str], labels: Sequence[str], measure: str,
                            minimum_pa: np.ndarray, maximum_pa: np.ndarray, bogie: str | None = None,
                            stream: tuple[str, int] | None = None) -> None:
        """Add a StressEnvelope: ``minimum_pa`` and ``maximum_pa`` shaped (n_windows, n_hotspots)
        [Pa], window i starting at ``stamp_s + i * window_period_s``, of which only the traced
        hotspots' columns are read. ``stream``: the message's (run_id, sequence)."""
        view = self._view(bogie)
        if view.traced is None and view.pending is not None:
            # the first envelopes come before the first state is read: read it now, or the
            # traced columns stay the first ones until the page's timer (a short run can end
            # before it ticks, and the critical hotspot would never be traced)
            self.settle()
        columns = view.stress_columns
        if columns is None or not columns.same(element_ids, points, labels):
            columns = _StressColumns(element_ids, points, labels)
        low, high = np.asarray(minimum_pa), np.asarray(maximum_pa)
        if low.ndim != 2 or low.shape[1] != len(columns.keys) or high.shape != low.shape:
            raise DashboardInputError(f"StressEnvelope: min of shape {low.shape}, max of shape {high.shape} "
                                      f"for {len(columns.keys)} hotspots")
        with self._lock:
            traced = view.traced
            if traced is None:
                picked = list(range(min(self._trace_hotspots, len(columns.keys))))
            else:
                picked = sorted(columns.column[key] for key in traced if key in columns.column)
            view.stress.add_envelope(stamp_s, window_period_s, tuple(columns.keys[c] for c in picked),
                                     low[:, picked], high[:, picked])
            view.stress_columns = columns
            view.stress_labels = columns.labels
            view.stress_measure = measure
            self._count(view.topic["stress"], stream)

    def add_force_block(self, stamp_s: float, sample_period_s: float, channel_names: Sequence[str],
                        data_n: np.ndarray, speed_m_s: float, distance_m: float,
                        bogie: str | None = None, stream: tuple[str, int] | None = None) -> None:
        """Add a ForceBlock: ``data_n`` shaped (n_samples, n_channels) [N]. ``stream``: the
        block's (run_id, sequence)."""
        view = self._view(bogie)
        with self._lock:
            view.forces.add_block(stamp_s, sample_period_s, tuple(channel_names), data_n)
            # Speed and distance come from the forces (the start of the graph).
            view.motion = {"topic": view.topic["forces"], "stamp_s": stamp_s, "speed_m_s": json_number(speed_m_s),
                           "distance_m": json_number(distance_m)}
            self._count(view.topic["forces"], stream)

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

    def snapshot_json(self) -> str:
        """Everything the page shows, as JSON text (SI units): per bogie under ``bogies`` (in
        order), the first bogie's also at the top level. A fatigue state's part is encoded
        once (on the first snapshot after it arrived) and its ``age_s`` added each time. The
        states offered (:meth:`offer_fatigue`) are read first (:meth:`settle`)."""
        self.settle()
        with self._lock:
            now = self._clock()
            taken = [(view, view.fatigue, view.fatigue_text, view.stress.window(), view.forces.window(),
                      view.stress_labels, view.stress_measure, dict(view.motion) if view.motion else None)
                     for view in self._bogies.values()]
            # Sorted by name, so that rows keep their place on the page.
            diagnostics = sorted(((status, now - seen) for status, seen in self._diagnostics.values()),
                                 key=lambda item: item[0].name)
            seen = self._topics(now)
        bogies = []
        for view, fatigue, text, stress, forces, labels, measure, motion in taken:
            if fatigue is not None and text is None:
                text = self._fatigue_text(fatigue, table_rows(fatigue, self._table_hotspots))
                with self._lock:
                    if view.fatigue is fatigue:
                        view.fatigue_text = text
            age = seen[view.topic["fatigue"]]["age_s"]
            bogies.append((view, [
                ("fatigue", "null" if fatigue is None else f'{text[:-1]},"age_s":{encode_json(age)}}}'),
                ("stress", encode_json(self._stress_json(stress, fatigue, labels, measure))),
                ("forces", encode_json(self._forces_json(forces))),
                ("motion", encode_json(motion))]))
        listed = ",".join(_json_object([("name", encode_json(view.name)), *parts, (
            "topics", encode_json({topic: seen[topic] for topic in view.topic.values()}))]) for view, parts in bogies)
        return _json_object([
            ("window_s", encode_json(self._window_s)),
            *bogies[0][1],
            ("bogies", f"[{listed}]"),
            ("diagnostics", encode_json([self._status_json(status, age) for status, age in diagnostics])),
            ("topics", encode_json(seen))])

    def hotspots_json(self) -> str:
        """Every hotspot of each bogie's latest fatigue state (what the snapshot's table lists and
        the rest), as ``{"fatigue": <the first bogie's>, "bogies": [{"name", "fatigue"}, ...]}``:
        the page's "all hotspots" (``/hotspots.json``). Encoded once per state, when asked."""
        self.settle()
        with self._lock:
            taken = [(view, view.fatigue, view.full_text) for view in self._bogies.values()]
        parts = []
        for view, fatigue, text in taken:
            if fatigue is not None and text is None:
                text = self._fatigue_text(fatigue)
                with self._lock:
                    if view.fatigue is fatigue:
                        view.full_text = text
            parts.append((view.name, "null" if fatigue is None else text))
        listed = ",".join(_json_object([("name", encode_json(name)), ("fatigue", text)]) for name, text in parts)
        return _json_object([("fatigue", parts[0][1]), ("bogies", f"[{listed}]")])

    def snapshot(self) -> dict:
        """:meth:`snapshot_json` read back: the same content as plain values (for tests and scripts)."""
        return json.loads(self.snapshot_json())

    def topics(self) -> dict[str, dict]:
        """Per topic: messages received, seconds since the last one (None: never) and blocks
        never seen (``dropped``: gaps in the sequence numbers of a run)."""
        with self._lock:
            return self._topics(self._clock())

    def _topics(self, now: float) -> dict[str, dict]:
        return {topic: entry.json(now) for topic, entry in self._received.items()}

    @classmethod
    def _fatigue_text(cls, f: FatigueSummary, rows: np.ndarray | None = None) -> str:
        """:meth:`_fatigue_json` as JSON text, its hotspots encoded ``_ROWS_PER_CALL`` at a time:
        json.dumps holds the GIL for the whole of one call (16 ms for 1,000 hotspots on a loaded
        core), which a web request or, in one process, the graph would wait for."""
        fatigue = cls._fatigue_json(f, rows)
        rows = fatigue.pop("hotspots")
        listed = ",".join(encode_json(rows[i:i + _ROWS_PER_CALL])[1:-1] for i in range(0, len(rows), _ROWS_PER_CALL))
        return f'{encode_json(fatigue)[:-1]},"hotspots":[{listed}]}}'

    @staticmethod
    def _fatigue_json(f: FatigueSummary, rows: np.ndarray | None = None) -> dict:
        """A fatigue state for the page (without ``age_s``): an entry per hotspot of ``rows``
        (ascending indices; None: every hotspot), ``critical_index`` the critical one's place among
        them, ``hotspots_total`` the state's hotspots."""
        n = len(f.element_ids)
        rows = np.arange(n) if rows is None else np.asarray(rows, dtype=np.intp)
        damage = np.asarray(f.damage_with_residue, dtype=float)[rows]
        with np.errstate(invalid="ignore", over="ignore"):
            fraction = damage / f.critical_damage
        ids = np.asarray(f.element_ids)[rows].tolist()
        listed = rows.tolist()
        columns = zip(ids, [f.points[i] for i in listed], [f.labels[i] for i in listed], *(
            _json_values(v) for v in (damage, fraction, *(np.asarray(a, dtype=float)[rows] for a in (
                f.damage_closed, f.cycles_counted, f.max_range_pa, f.damage_rate_per_km, f.damage_rate_per_hour,
                f.remaining_life_km, f.remaining_life_hours)))))
        hotspots = [{
            "key": hotspot_key(element, point), "element_id": element, "point": point, "label": label,
            "damage": d, "fraction": fr, "damage_closed": dc, "cycles": cycles, "max_range_pa": max_range,
            "rate_per_km": per_km, "rate_per_hour": per_hour, "life_km": life_km, "life_hours": life_hours,
        } for element, point, label, d, fr, dc, cycles, max_range, per_km, per_hour, life_km, life_hours
            in columns]
        return {
            "stamp_s": f.stamp_s, "frame_id": f.frame_id,
            "critical_damage": f.critical_damage,
            "critical_index": int(np.searchsorted(rows, f.critical_index)) if n else int(f.critical_index),
            "hotspots_total": n,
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
