"""combine(a, b): the counts of consecutive segments joined equal one pass over the whole
history, for any split and any grouping (left fold, right fold, balanced tree)."""
import pickle

import numpy as np
import pytest
import rainflow as pypi_rainflow
from hypothesis import given, settings

from bogie_fatigue.model_config import build_model
from bogie_fatigue.rainflow import SegmentRainflow, StreamingRainflow, combine
from bogie_common.pytest_plugin import split_histories

# the fatigue node's model (Shigley estimate, Goodman), with the Haibach tail below Se so that
# small cycles count too
MODEL = build_model({"material.sut_pa": 490e6, "mean_stress.model": "goodman", "sn.continuation": "haibach"})


def history(rng, n, n_channels, kind):
    """Random walks, quantised walks (plateaus, ties), decaying oscillations; 20-220 MPa."""
    steps = rng.standard_normal((n, n_channels))
    if kind == "walk":
        x = np.cumsum(steps, axis=0)
    elif kind == "plateaus":
        x = np.round(np.cumsum(steps, axis=0) / 2)
    else:
        t = np.arange(n)[:, None]
        x = np.exp(-t * rng.uniform(0.001, 0.05, n_channels)) * np.cos(t * rng.uniform(0.3, 2.5, n_channels))
        x = x + 0.05 * rng.standard_normal((n, n_channels))
    x = x / max(np.abs(x).max(initial=0.0), 1e-9)
    return 120e6 + 100e6 * x


def segments(x, cuts, record=True):
    out = []
    for block in np.split(x, cuts):
        s = SegmentRainflow(x.shape[1], record_cycles=record, model=MODEL)
        for part in np.array_split(block, 3):     # each segment itself in blocks
            s.push(part)
        out.append(s)
    return out


def left_fold(parts):
    acc = parts[0]
    for p in parts[1:]:
        acc = combine(acc, p)
    return acc


def right_fold(parts):
    acc = parts[-1]
    for p in reversed(parts[:-1]):
        acc = combine(p, acc)
    return acc


def tree(parts):
    while len(parts) > 1:
        parts = [combine(parts[i], parts[i + 1]) if i + 1 < len(parts) else parts[i]
                 for i in range(0, len(parts), 2)]
    return parts[0]


def rows(counter, c):
    r = counter._recorded(c)
    return r[np.lexsort(r.T[::-1])]


def assert_same(one, got):
    """Everything a counter shows, and the state it goes on from, equal to one pass."""
    assert got.n_samples == one.n_samples
    for c in range(one.n_channels):
        np.testing.assert_array_equal(got.residue(c), one.residue(c))
        np.testing.assert_array_equal(got.residue_indices(c), one.residue_indices(c))
        np.testing.assert_array_equal(rows(got, c), rows(one, c))      # closed cycles with sample indices
    np.testing.assert_array_equal(got.cycles_counted, one.cycles_counted)
    np.testing.assert_array_equal(got.max_range, one.max_range)
    for key in ("dirn", "top_v", "top_i", "v", "Y", "start_i", "plen", "maxrng"):
        np.testing.assert_array_equal(getattr(got, "_" + key), getattr(one, "_" + key), err_msg=key)
    np.testing.assert_allclose(got.damage, one.damage, rtol=1e-12, atol=0)
    np.testing.assert_allclose(got.damage_with_residue, one.damage_with_residue, rtol=1e-12, atol=0)


@settings(max_examples=40, deadline=None)
@given(split_histories(history, ["walk", "plateaus", "decaying"], max_samples=400, max_channels=17, max_cuts=12))
def test_any_split_and_grouping_equals_one_pass(split):
    x, cuts = split                                         # empty and one-sample segments too
    one = StreamingRainflow(x.shape[1], record_cycles=True, model=MODEL)
    one.push(x)
    parts = segments(x, cuts)
    for combined in (left_fold(parts), right_fold(parts), tree(parts)):
        assert isinstance(combined, SegmentRainflow)
        assert_same(one, combined)
    # a plain counter of the first segment as the left operand gives a plain counter
    first = StreamingRainflow(x.shape[1], record_cycles=True, model=MODEL)
    first.push(x[:cuts[0]] if cuts.size else x)
    plain = left_fold([first] + parts[1:])
    assert type(plain) is StreamingRainflow
    assert_same(one, plain)
    # and every combination goes on counting exactly as the one pass does
    more = history(np.random.default_rng(x.size), 50, x.shape[1], "plateaus")
    for counter in (one, plain, tree(parts)):
        counter.push(more)
    assert_same(one, plain)


def test_segment_head_and_damage_split():
    """The docstring's example: H2 = (0, 5, -5) alone counts the half cycle (0, 5), which
    the whole (-3, -1, 0, 5, -5) does not have; combine gives the whole's count."""
    h1, h2 = np.array([-3.0, -1.0]) * 1e7 + 1e8, np.array([0.0, 5.0, -5.0]) * 1e7 + 1e8
    b = SegmentRainflow(1, record_cycles=True, model=MODEL)
    b.push(h2[:, None])
    np.testing.assert_array_equal(b.extended_residue(0), h2)       # head (0) + residue (5, -5)
    np.testing.assert_array_equal(b.cycles(0), [[5e7, 1.25e8, 0.5]])
    a = StreamingRainflow(1, record_cycles=True, model=MODEL)
    a.push(h1[:, None])
    whole = combine(a, b)
    assert whole.cycles(0).tolist() == [[8e7, 1.1e8, 0.5]]          # (-3, 5) only; (5, -5) stays open
    np.testing.assert_array_equal(whole.residue(0), [1.5e8, 5e7])
    np.testing.assert_array_equal(whole.residue_indices(0), [3, 4])
    with pytest.raises(TypeError, match="start-point half cycles"):
        combine(b, a)


def test_same_count_as_pypi_rainflow_on_the_whole():
    """Closed cycles plus the residue's half cycles, as the PyPI ``rainflow`` package counts
    the whole history (ranges, means, counts, sample indices)."""
    rng = np.random.default_rng(7)
    x = history(rng, 3000, 3, "plateaus")
    combined = tree(segments(x, np.sort(rng.integers(0, 3001, size=25))))
    for c in range(3):
        ours = rows(combined, c)
        res, idx = combined.residue(c), combined.residue_indices(c)
        half = np.column_stack([np.abs(np.diff(res)), 0.5 * (res[:-1] + res[1:]), np.full(res.size - 1, 0.5),
                                idx[:-1], idx[1:]])
        ours = np.vstack([ours, half])
        peer = np.array(list(pypi_rainflow.extract_cycles(x[:, c])))

        def key(r):
            return r[np.lexsort(r.T[::-1])]

        np.testing.assert_allclose(key(ours)[:, :3], key(peer)[:, :3], rtol=1e-15)
        np.testing.assert_array_equal(key(ours)[:, 3:], key(peer)[:, 3:])


def test_segments_pickle_compactly_and_combine_the_same():
    rng = np.random.default_rng(3)
    x = history(rng, 20000, 50, "walk")
    parts = segments(x, [7000, 13000], record=False)
    moved = [pickle.loads(pickle.dumps(p)) for p in parts]
    assert len(pickle.dumps(parts[0])) < 60_000          # state only, not the working buffers
    one = StreamingRainflow(50, model=MODEL)
    one.push(x)
    for combined in (tree(parts), tree(moved)):
        np.testing.assert_allclose(combined.damage_with_residue, one.damage_with_residue, rtol=1e-12)
        np.testing.assert_array_equal(combined.cycles_counted, one.cycles_counted)
        np.testing.assert_array_equal(combined.get_state()["pool_v"], one.get_state()["pool_v"])
        plain = StreamingRainflow.from_state(combined.plain_state(), model=MODEL)
        np.testing.assert_allclose(plain.damage, one.damage, rtol=1e-12)
        np.testing.assert_allclose(plain.damage_with_residue, one.damage_with_residue, rtol=1e-12)


def test_refuses_what_cannot_be_joined():
    a, b = SegmentRainflow(2, model=MODEL), SegmentRainflow(3, model=MODEL)
    with pytest.raises(ValueError, match="channel counts differ"):
        combine(a, b)
    with pytest.raises(ValueError, match="different damage models"):
        combine(a, SegmentRainflow(2))
    with pytest.raises(ValueError, match="records cycles, b does not"):
        combine(SegmentRainflow(2, record_cycles=True, model=MODEL), a)


def test_head_log_on_threads_and_over_many_closure_buffers():
    """Growing oscillations drop the start point at every reversal: 700 channels' heads
    (~140,000 points) outgrow the head log's first size and fill many closure buffers with
    half cycles, on 2 threads at once (blocks large enough to be split) and on 1. The heads
    are the same on both, equal to the reversals each channel dropped, and the segments
    joined equal one pass."""
    rng = np.random.default_rng(11)
    n, n_channels = 800, 700
    t = np.arange(n)[:, None]
    x = 120e6 + 1e5 * (t + 1) * (-1.0) ** t * rng.uniform(0.5, 1.0, n_channels)
    x[:, ::3] = history(rng, n, x[:, ::3].shape[1], "walk")      # and ordinary channels between them
    parts = {}
    for threads in (1, 2):
        parts[threads] = []
        for block in np.split(x, [300, 550]):
            s = SegmentRainflow(n_channels, model=MODEL, threads=threads)
            s.push(block)
            parts[threads].append(s)
    assert parts[2][0].threads == 2 and len(parts[2][0]._shards) == 2
    for one, two in zip(*parts.values()):
        state1, state2 = one.get_state(), two.get_state()
        assert state1.keys() == state2.keys()
        for key in state1:
            np.testing.assert_array_equal(state1[key], state2[key], err_msg=key)
    first = parts[2][0]
    growing = np.flatnonzero(np.arange(n_channels) % 3)
    assert first.head_lengths()[growing].min() >= 290 and first.head_lengths().sum() > 130_000
    c = growing[0]
    np.testing.assert_array_equal(first.extended_residue(c), x[:300, c])     # every sample a turning point
    one = StreamingRainflow(n_channels, model=MODEL, threads=1)
    one.push(x)
    for combined in (tree(parts[2]), left_fold(parts[1]), right_fold(parts[2])):
        np.testing.assert_allclose(combined.damage_with_residue, one.damage_with_residue, rtol=1e-12, atol=0)
        np.testing.assert_array_equal(combined.cycles_counted, one.cycles_counted)
        np.testing.assert_array_equal(combined.max_range, one.max_range)
        np.testing.assert_array_equal(combined.get_state()["pool_v"], one.get_state()["pool_v"])
