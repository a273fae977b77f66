"""The dashboard's bounded state without ROS: min/max traces, snapshot content, bounds.

Independent references: the min/max envelope is recomputed here by a plain loop over the
samples (bucket = floor(t / bucket length)); fractions of D_crit are computed here from the
inputs (Palmgren-Miner: D / D_crit); JSON validity is checked with ``json.dumps(...,
allow_nan=False)`` (RFC 8259 has no NaN or infinity).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bogie_dashboard.state import (DashboardInputError, DashboardState, DiagnosticEntry,
                                           FatigueSummary)
from bogie_dashboard.trace_buffer import MinMaxTraceBuffer, TraceInputError


def brute_force_envelope(times, values, bucket_s, newest_bucket, n_buckets):
    """{bucket number: (min, max)} of the samples in the last n_buckets buckets, by a loop."""
    out = {}
    for t, v in zip(times, values):
        b = math.floor(t / bucket_s + 1e-6)  # the buffer's documented boundary tolerance
        if b > newest_bucket - n_buckets:
            lo, hi = out.get(b, (math.inf, -math.inf))
            out[b] = (min(lo, v), max(hi, v))
    return out


def test_envelope_equals_a_plain_loop_over_the_samples():
    rng = np.random.default_rng(3)
    buffer = MinMaxTraceBuffer(window_s=2.0, n_buckets=40)
    period = 1 / 333.0
    all_t, all_v = [], []
    first = 0
    for n in rng.integers(1, 90, size=60):  # blocks of uneven length, 11 s in all
        t = (first + np.arange(n)) * period
        v = rng.normal(size=(n, 2)) * [1.0, 1e7]
        buffer.add_block(float(t[0]), period, ("a", "b"), v)
        all_t.extend(t)
        all_v.extend(v)
        first += n
    window = buffer.window()
    newest = math.floor(all_t[-1] / buffer.bucket_s + 1e-6)
    for column in range(2):
        expected = brute_force_envelope(all_t, [v[column] for v in all_v], buffer.bucket_s, newest, 40)
        assert len(window.start_s) == len(expected) == 40
        numbers = np.round(window.start_s / buffer.bucket_s).astype(int)
        assert list(numbers) == sorted(expected)
        assert window.minimum[:, column].tolist() == [expected[b][0] for b in numbers]
        assert window.maximum[:, column].tolist() == [expected[b][1] for b in numbers]
    assert window.latest_s == all_t[-1]


def test_memory_does_not_grow_with_run_length_or_sample_rate():
    buffer = MinMaxTraceBuffer(window_s=1.0, n_buckets=50)
    buffer.add_block(0.0, 1e-3, ("x",), np.zeros((10, 1)))
    arrays = (buffer._ids, buffer._min, buffer._max)
    sizes = [a.nbytes for a in arrays]
    for k in range(200):  # 200 s at 10 kHz
        buffer.add_block(k * 1.0, 1e-4, ("x",), np.sin(np.arange(10_000))[:, None])
    assert [a.nbytes for a in (buffer._ids, buffer._min, buffer._max)] == sizes
    window = buffer.window()
    assert len(window.start_s) <= 50
    assert window.start_s[0] > window.latest_s - 1.0 - buffer.bucket_s


def test_nan_samples_are_ignored_and_an_all_nan_bucket_is_nan():
    buffer = MinMaxTraceBuffer(window_s=1.0, n_buckets=10)  # 0.1 s buckets
    data = np.array([[np.nan], [2.0], [-1.0], [np.nan], [np.nan]])
    buffer.add_block(0.05, 0.05, ("x",), data)  # t = 0.05 .. 0.25: buckets 0, 1, 1, 2, 2
    window = buffer.window()
    assert np.isnan(window.minimum[0, 0])
    assert window.minimum[1, 0] == -1.0 and window.maximum[1, 0] == 2.0
    assert np.isnan(window.maximum[2, 0])


def test_clock_jumping_back_or_new_channels_restart_the_trace():
    buffer = MinMaxTraceBuffer(window_s=1.0, n_buckets=10)
    buffer.add_block(100.0, 0.01, ("x",), np.ones((50, 1)))
    buffer.add_block(0.0, 0.01, ("x",), np.full((20, 1), 7.0))  # replay restarted at t = 0
    window = buffer.window()
    assert window.latest_s == pytest.approx(0.19) and set(window.maximum[:, 0]) == {7.0}
    buffer.add_block(0.2, 0.01, ("y", "z"), np.full((5, 2), 3.0))
    assert buffer.window().channels == ("y", "z") and len(buffer.window().start_s) == 1


@pytest.mark.parametrize("args, problem", [
    ((0.0, 0.01, ("x",), np.ones((3, 2))), "shape"),
    ((0.0, 0.0, ("x",), np.ones((3, 1))), "sample_period_s"),
    ((float("nan"), 0.01, ("x",), np.ones((3, 1))), "first_sample_s"),
])
def test_bad_blocks_raise_and_leave_the_trace_unchanged(args, problem):
    buffer = MinMaxTraceBuffer(window_s=1.0, n_buckets=10)
    buffer.add_block(0.0, 0.01, ("x",), np.arange(10.0)[:, None])
    before = buffer.window()
    with pytest.raises(TraceInputError, match=problem):
        buffer.add_block(*args)
    after = buffer.window()
    assert after.channels == before.channels and np.array_equal(after.maximum, before.maximum)


def summary(**changes) -> FatigueSummary:
    fields = dict(
        stamp_s=12.5, frame_id="leading_bogie", element_ids=[11, 22, 33],
        points=["centroid", "z1", "corner:9"], labels=["weld A", "weld B", "weld C"],
        damage_closed=[0.01, 0.2, 0.0], damage_with_residue=[0.02, 0.3, 0.0],
        cycles_counted=[10, 20, 0], max_range_pa=[4e7, 9e7, 0.0],
        damage_rate_per_km=[1e-4, 1e-3, 0.0], damage_rate_per_hour=[1e-2, 1e-1, 0.0],
        remaining_life_km=[4780.0, 200.0, math.inf], remaining_life_hours=[47.8, 2.0, math.inf],
        sn_curve="FAT 71", mean_stress_model="none", critical_damage=0.5, critical_index=1,
        elapsed_s=60.0, distance_m=1200.0, last_source_name="/dynamics_node",
        last_run_id="6f1c2a9e-0000-4000-8000-000000000001", last_sequence=41, blocks_accepted=40,
        blocks_rejected=1, sequence_gaps=2)
    fields.update(changes)
    return FatigueSummary(**fields)


def test_snapshot_carries_the_fatigue_values_and_fractions_of_d_crit():
    state = DashboardState()
    state.update_fatigue(summary())
    snap = state.snapshot()
    json.dumps(snap, allow_nan=False)  # valid JSON: no NaN / inf numbers
    f = snap["fatigue"]
    assert f["critical_index"] == 1 and f["critical_damage"] == 0.5
    assert [h["damage"] for h in f["hotspots"]] == [0.02, 0.3, 0.0]
    assert [h["fraction"] for h in f["hotspots"]] == [0.02 / 0.5, 0.3 / 0.5, 0.0]
    assert [h["key"] for h in f["hotspots"]] == ["11/centroid", "22/z1", "33/corner:9"]
    assert f["hotspots"][2]["life_km"] == "Infinity" and f["hotspots"][2]["life_hours"] == "Infinity"
    assert (f["blocks_accepted"], f["blocks_rejected"], f["sequence_gaps"]) == (40, 1, 2)
    assert (f["last_source_name"], f["last_run_id"], f["last_sequence"]) == (
        "/dynamics_node", "6f1c2a9e-0000-4000-8000-000000000001", 41)
    assert snap["topics"]["/bogie/fatigue_state"]["count"] == 1
    assert [b["name"] for b in snap["bogies"]] == [""] and snap["bogies"][0]["fatigue"] == f


def test_two_bogies_are_kept_apart_each_with_its_stream_identity():
    """Each bogie's state, traces and counts under its namespace's topics; the first one's also at the top."""
    state = DashboardState(bogies=("leading", "trailing"))
    state.update_fatigue(summary(frame_id="leading_bogie", last_run_id="run-a", last_sequence=7), bogie="leading")
    state.update_fatigue(summary(frame_id="trailing_bogie", damage_with_residue=[0.1, 0.4, 0.0], last_run_id="run-b",
                                 last_sequence=9), bogie="trailing")
    state.add_force_block(1.0, 0.01, ["f1"], np.array([[5.0], [7.0]]), 20.0, 100.0, bogie="trailing")
    snap = state.snapshot()
    json.dumps(snap, allow_nan=False)
    leading, trailing = snap["bogies"]
    assert (leading["name"], trailing["name"]) == ("leading", "trailing")
    assert (leading["fatigue"]["frame_id"], leading["fatigue"]["last_run_id"], leading["fatigue"]["last_sequence"]) \
        == ("leading_bogie", "run-a", 7)
    assert (trailing["fatigue"]["last_run_id"], trailing["fatigue"]["last_sequence"]) == ("run-b", 9)
    assert [h["damage"] for h in trailing["fatigue"]["hotspots"]] == [0.1, 0.4, 0.0]
    assert leading["forces"] is None and trailing["forces"]["channels"] == ["f1"]
    assert trailing["motion"]["topic"] == "/trailing/bogie/forces"
    assert trailing["topics"] == {"/trailing/bogie/fatigue_state": snap["topics"]["/trailing/bogie/fatigue_state"],
                                  "/trailing/bogie/stress_envelope": snap["topics"]["/trailing/bogie/stress_envelope"],
                                  "/trailing/bogie/forces": snap["topics"]["/trailing/bogie/forces"]}
    assert snap["topics"]["/leading/bogie/forces"]["count"] == 0
    assert snap["topics"]["/trailing/bogie/forces"]["count"] == 1
    assert snap["fatigue"] == leading["fatigue"] and "/bogie/fatigue_state" not in snap["topics"]
    with pytest.raises(DashboardInputError, match="not one of the bogies"):
        state.update_fatigue(summary(), bogie="middle")


@pytest.mark.parametrize("changes, field", [
    (dict(labels=["a", "b"]), "labels"), (dict(critical_index=3), "critical_index"),
    (dict(critical_damage=0.0), "critical_damage"), (dict(critical_damage=math.nan), "critical_damage")])
def test_a_bad_fatigue_state_is_refused_and_the_last_good_one_kept(changes, field):
    state = DashboardState()
    state.update_fatigue(summary())
    with pytest.raises(DashboardInputError, match=field):
        state.update_fatigue(summary(stamp_s=99.0, **changes))
    assert state.snapshot()["fatigue"]["stamp_s"] == 12.5


def test_offered_states_are_counted_on_arrival_and_only_the_newest_is_read():
    """offer_fatigue: every state counts as received, but a snapshot reads only the newest
    offered since the last one; a state that cannot be read goes to on_unreadable and the last
    good one stays."""
    unreadable, loaded = [], []
    state = DashboardState(on_unreadable=lambda topic, error: unreadable.append((topic, str(error))))

    def offered(**changes):
        def load():
            loaded.append(changes.get("stamp_s"))
            return summary(**changes)
        state.offer_fatigue(load)
    for stamp in (1.0, 2.0, 3.0):
        offered(stamp_s=stamp)
    snap = state.snapshot()
    assert snap["fatigue"]["stamp_s"] == 3.0 and loaded == [3.0]
    assert snap["topics"]["/bogie/fatigue_state"]["count"] == 3
    offered(stamp_s=4.0, critical_index=7)   # not an index of 3 hotspots
    snap = state.snapshot()
    assert snap["fatigue"]["stamp_s"] == 3.0 and snap["topics"]["/bogie/fatigue_state"]["count"] == 4
    assert unreadable == [("/bogie/fatigue_state", unreadable[0][1])] and "critical_index" in unreadable[0][1]
    state.settle()   # nothing new offered: nothing read again
    assert loaded == [3.0, 4.0]
    with pytest.raises(DashboardInputError, match="critical_index"):   # without on_unreadable: raised
        plain = DashboardState()
        plain.offer_fatigue(lambda: summary(critical_index=7))
        plain.settle()

def test_an_envelope_after_a_state_offered_but_not_yet_read_traces_that_states_critical_hotspot():
    """The first envelopes come before the first state is read (a state is read at the page's
    rate): an envelope that finds a state offered and no traced hotspots reads it first, so the
    critical hotspot (22/z1, the envelope's last column) is traced from then on, also in a run
    that ends before the page's timer ticks (tests/test_graph_dashboard.py)."""
    state = DashboardState(window_s=1.0, n_buckets=10, trace_hotspots=1)
    ids, points, labels = [11, 33, 22], ["centroid", "corner:9", "z1"], ["weld A", "weld C", "weld B"]
    low, high = np.zeros((5, 3)), np.tile([1e6, 2e6, 5e7], (5, 1))
    state.add_stress_envelope(0.0, 0.05, ids, points, labels, "signed_von_mises", low, high)  # no state yet
    state.offer_fatigue(summary)
    state.add_stress_envelope(0.25, 0.05, ids, points, labels, "signed_von_mises", low, high)
    stress = state.snapshot()["stress"]
    assert stress is not None and stress["key"] == "22/z1"
    assert np.nanmax(np.array(stress["max_pa"], dtype=float)) == 5e7


def test_stress_trace_is_the_critical_hotspots_column_found_by_identity():
    state = DashboardState(window_s=1.0, n_buckets=10)
    # Columns in another order than the fatigue arrays: the critical one (22/z1) is column 0.
    data = np.column_stack([np.sin(np.arange(100.0)) * 5e7, np.full(100, 1e6), np.full(100, 2e6)])
    windows = data.reshape(20, 5, 3)   # the stress node's envelope: windows of 5 samples (0.05 s)
    state.add_stress_envelope(0.0, 0.05, [22, 33, 11], ["z1", "corner:9", "centroid"],
                              ["weld B", "weld C", "weld A"], "signed_von_mises", windows.min(axis=1),
                              windows.max(axis=1))
    assert state.snapshot()["stress"] is None  # no fatigue state yet: no critical hotspot known
    state.update_fatigue(summary())
    stress = state.snapshot()["stress"]
    assert stress["key"] == "22/z1" and stress["label"] == "weld B"
    assert stress["measure"] == "signed_von_mises"
    buckets = data[:, 0].reshape(10, 10)
    assert stress["min_pa"] == pytest.approx(buckets.min(axis=1), rel=1e-4)
    assert stress["max_pa"] == pytest.approx(buckets.max(axis=1), rel=1e-4)
    assert stress["t_s"] == pytest.approx(np.arange(10) * 0.1 - 1.0)   # before the last window's end


def test_states_without_hotspots_and_with_another_set_replace_the_shown_one():
    """docs/conventions.md: a reset publishes a state without hotspots; the next block may
    bring another (here smaller) set. Each replaces what is shown; the trace follows by identity."""
    state = DashboardState(window_s=1.0, n_buckets=10)
    state.add_stress_envelope(0.0, 0.01, [22, 33, 11], ["z1", "corner:9", "centroid"], ["B", "C", "A"],
                              "signed_von_mises", np.ones((100, 3)), np.ones((100, 3)))
    state.update_fatigue(summary())
    assert state.snapshot()["stress"]["key"] == "22/z1"
    empty = dict(element_ids=[], points=[], labels=[], damage_closed=[], damage_with_residue=[],
                 cycles_counted=[], max_range_pa=[], damage_rate_per_km=[], damage_rate_per_hour=[],
                 remaining_life_km=[], remaining_life_hours=[], critical_index=0, blocks_accepted=0,
                 blocks_rejected=0, sequence_gaps=0, elapsed_s=0.0, distance_m=0.0)
    state.update_fatigue(summary(**empty))
    snap = state.snapshot()
    json.dumps(snap, allow_nan=False)
    assert snap["fatigue"]["hotspots"] == [] and snap["fatigue"]["blocks_accepted"] == 0
    assert snap["stress"] is None  # nothing is critical
    one = {k: v[:1] if isinstance(v, list) and v else v for k, v in summary().__dict__.items()}
    state.update_fatigue(summary(**{**one, "element_ids": [44], "critical_index": 0}))
    snap = state.snapshot()
    assert [h["key"] for h in snap["fatigue"]["hotspots"]] == ["44/centroid"]
    assert snap["stress"] is None  # 44/centroid is not a column of the trace
    with pytest.raises(DashboardInputError, match="critical_index"):
        state.update_fatigue(summary(**{**one, "critical_index": 1}))


def test_forces_and_motion_from_the_force_blocks():
    state = DashboardState(window_s=2.0, n_buckets=20)
    channels = ["primary_front_left", "secondary_left"]
    forces = np.column_stack([60e3 + 5e3 * np.sin(np.arange(200) / 7), np.full(200, 100e3)])
    state.add_stress_envelope(0.0, 0.01, [1], ["z1"], ["w"], "von_mises", np.ones((5, 1)), np.ones((5, 1)))
    assert state.snapshot()["motion"] is None     # the envelope carries no motion
    state.add_force_block(4.0, 0.01, channels, forces, 33.0, 2000.0)
    state.add_stress_envelope(4.0, 0.01, [1], ["z1"], ["w"], "von_mises", np.ones((5, 1)), np.ones((5, 1)))
    snap = state.snapshot()
    assert snap["motion"] == {"topic": "/bogie/forces", "stamp_s": 4.0, "speed_m_s": 33.0, "distance_m": 2000.0}
    assert snap["forces"]["channels"] == channels
    buckets = forces.reshape(20, 10, 2)
    assert snap["forces"]["max_n"][0] == pytest.approx(buckets[:, :, 0].max(axis=1), rel=1e-4)
    assert snap["forces"]["min_n"][1] == [100e3] * 20


def test_diagnostics_are_bounded_by_dropping_the_stalest_and_clipped():
    clock = iter(range(1000))
    state = DashboardState(max_diagnostics=5, clock=lambda: float(next(clock)))
    for i in (3, 11, 5, 0, 8, 1, 7, 10, 2, 9, 6, 4):  # updated in this order
        values = tuple((f"k{j}", "v" * 500) for j in range(40))
        state.update_diagnostics([DiagnosticEntry(f"node_{i:02d}", i % 4, "m" * 1000, "", values)])
    diagnostics = state.snapshot()["diagnostics"]
    # The five updated last, listed by name.
    assert [d["name"] for d in diagnostics] == ["node_02", "node_04", "node_06", "node_09", "node_10"]
    assert [d["level_name"] for d in diagnostics] == ["ERROR", "OK", "ERROR", "WARN", "ERROR"]
    assert len(diagnostics[0]["values"]) == 16
    assert len(diagnostics[0]["message"]) == 200 and len(diagnostics[0]["values"][0][1]) == 200
    # A known name is replaced (no duplicate) and counts as fresh: node_10 is now the stalest.
    state.update_diagnostics([DiagnosticEntry("node_02", 0, "again", "", ())])
    state.update_diagnostics([DiagnosticEntry("node_00", 0, "new", "", ())])
    names = [d["name"] for d in state.snapshot()["diagnostics"]]
    assert names == ["node_00", "node_02", "node_04", "node_06", "node_09"]


def test_snapshot_size_does_not_grow_with_the_run():
    state = DashboardState(window_s=5.0, n_buckets=100)
    sizes = []
    for k in range(60):
        t0 = k * 0.5
        state.add_force_block(t0, 0.005, ["a", "b"], np.random.default_rng(k).normal(6e4, 5e3, (100, 2)),
                              30.0, 30.0 * t0)
        stress = np.random.default_rng(k).normal(5e7, 1e7, (100, 3))
        state.add_stress_envelope(t0, 0.005, [11, 22, 33], ["centroid", "z1", "corner:9"], ["a", "b", "c"],
                                  "von_mises", stress - 1e6, stress)
        state.update_fatigue(summary(stamp_s=t0))
        if k >= 20:
            sizes.append(len(json.dumps(state.snapshot(), allow_nan=False)))
    assert max(sizes) < 1.05 * min(sizes)


def test_a_new_channel_list_keeps_the_buckets_of_the_channels_it_shares():
    buffer = MinMaxTraceBuffer(window_s=1.0, n_buckets=10)
    buffer.add_block(0.0, 0.01, ("a", "b"), np.column_stack([np.arange(50.0), -np.arange(50.0)]))
    buffer.add_block(0.5, 0.01, ("b", "c"), np.full((50, 2), 100.0))
    window = buffer.window()
    assert window.channels == ("b", "c")
    # b: the first half second from the first block (-i), the second from the second (100).
    assert window.minimum[:5, 0].tolist() == [-9.0, -19.0, -29.0, -39.0, -49.0]
    assert window.maximum[5:, 0].tolist() == [100.0] * 5
    assert np.isnan(window.maximum[:5, 1]).all() and window.maximum[5:, 1].tolist() == [100.0] * 5


def test_only_the_traced_hotspots_columns_are_kept_and_a_new_critical_has_its_trace():
    """trace_hotspots = 2 of 5 columns: the critical hotspot and the next most damaged. When
    the second one becomes critical its trace is already there; the others are not kept."""
    state = DashboardState(window_s=1.0, n_buckets=10, trace_hotspots=2)
    ids, points = [1, 2, 3, 4, 5], ["z1"] * 5
    five = dict(element_ids=ids, points=points, labels=[f"w{i}" for i in ids],
                damage_closed=[0.0] * 5, cycles_counted=[1] * 5, max_range_pa=[1e7] * 5,
                damage_rate_per_km=[0.0] * 5, damage_rate_per_hour=[0.0] * 5,
                remaining_life_km=[1.0] * 5, remaining_life_hours=[1.0] * 5)
    state.update_fatigue(summary(**five, damage_with_residue=[0.1, 0.5, 0.0, 0.3, 0.2], critical_index=1))
    data = np.arange(50 * 5, dtype=float).reshape(50, 5)   # column j holds 5 i + j
    state.add_stress_envelope(0.0, 0.01, ids, points, five["labels"], "von_mises", data, data)
    view = state._bogies[""]
    assert view.stress.channels == ("2/z1", "4/z1")
    state.update_fatigue(summary(**five, damage_with_residue=[0.1, 0.5, 0.0, 0.7, 0.2], critical_index=3))
    stress = state.snapshot()["stress"]
    assert stress["key"] == "4/z1" and stress["label"] == "w4"
    assert stress["max_pa"] == data[:, 3].reshape(5, 10).max(axis=1).tolist()
    state.add_stress_envelope(0.5, 0.01, ids, points, five["labels"], "von_mises", data, data)
    assert set(view.stress.channels) == {"2/z1", "4/z1"}


def test_dropped_blocks_are_the_gaps_in_a_runs_sequence_numbers():
    state = DashboardState(window_s=1.0, n_buckets=10)
    for k, (run, sequence) in enumerate([("a", 0), ("a", 1), ("a", 4), ("a", 5), ("b", 0), ("b", 2)]):
        state.add_stress_envelope(k * 0.02, 0.01, [1], ["z1"], ["w"], "von_mises", np.ones((2, 1)), np.ones((2, 1)),
                                  stream=(run, sequence))
    seen = state.snapshot()["topics"]["/bogie/stress_envelope"]
    assert seen["count"] == 6 and seen["dropped"] == 2 + 1   # 2 and 3 of run a, 1 of run b
    assert state.snapshot()["topics"]["/bogie/forces"]["dropped"] == 0


@pytest.mark.parametrize("n", [0, 1, 100, 250])
def test_the_fatigue_text_encoded_in_pieces_is_the_json_of_the_whole(n):
    rng = np.random.default_rng(n)
    values = {name: rng.random(n).tolist() for name in (
        "damage_closed", "damage_with_residue", "cycles_counted", "max_range_pa", "damage_rate_per_km",
        "damage_rate_per_hour", "remaining_life_km", "remaining_life_hours")}
    values["remaining_life_km"][:1] = [math.inf] * min(n, 1)
    f = summary(element_ids=list(range(n)), points=[f"z{i}" for i in range(n)], labels=[f"w{i}" for i in range(n)],
                critical_index=0, **values)
    text = DashboardState._fatigue_text(f)
    assert json.loads(text) == json.loads(json.dumps(DashboardState._fatigue_json(f), allow_nan=False))
    assert len(json.loads(text)["hotspots"]) == n


def test_the_table_lists_the_critical_and_the_most_damaged_and_hotspots_json_all():
    """table_hotspots = 3 of 8: the critical hotspot (not the most damaged here: the fatigue node
    names it) and the two most damaged, ties broken by the larger stress range, in the state's
    order, critical_index pointing at it among them; hotspots_json has all 8 rows, each equal to
    the table's row of the same hotspot."""
    ids = list(range(1, 9))
    damage = [0.1, 0.0, 0.4, 0.0, 0.2, 0.0, 0.0, 0.3]
    ranges = [1e7, 5e7, 2e7, 9e7, 3e7, 8e7, 1e6, 4e7]
    eight = dict(element_ids=ids, points=["z1"] * 8, labels=[f"w{i}" for i in ids], damage_closed=damage,
                 damage_with_residue=damage, cycles_counted=[1] * 8, max_range_pa=ranges,
                 damage_rate_per_km=[0.0] * 8, damage_rate_per_hour=[0.0] * 8, remaining_life_km=[1.0] * 8,
                 remaining_life_hours=[1.0] * 8)
    state = DashboardState(table_hotspots=3, bogies=("a", "b"))
    state.update_fatigue(summary(**eight, critical_index=4), bogie="a")
    f = state.snapshot()["fatigue"]
    assert [h["key"] for h in f["hotspots"]] == ["3/z1", "5/z1", "8/z1"]   # 0.4, the critical 0.2, 0.3
    assert f["hotspots_total"] == 8 and f["hotspots"][f["critical_index"]]["key"] == "5/z1"
    zero = dict(eight, damage_with_residue=[0.0] * 8, damage_closed=[0.0] * 8)
    state.update_fatigue(summary(**zero, critical_index=0), bogie="a")
    f = state.snapshot()["fatigue"]   # no damage anywhere: the largest ranges (9e7, 8e7) beside the critical
    assert [h["key"] for h in f["hotspots"]] == ["1/z1", "4/z1", "6/z1"] and f["critical_index"] == 0
    everything = json.loads(state.hotspots_json())
    assert everything["bogies"][1] == {"name": "b", "fatigue": None}
    full = everything["fatigue"]
    assert everything["bogies"][0] == {"name": "a", "fatigue": full}
    assert [h["key"] for h in full["hotspots"]] == [f"{i}/z1" for i in ids] and full["critical_index"] == 0
    assert full["hotspots_total"] == 8
    rows = {h["key"]: h for h in full["hotspots"]}
    assert all(rows[h["key"]] == h for h in f["hotspots"])
    assert [h["max_range_pa"] for h in full["hotspots"]] == ranges
