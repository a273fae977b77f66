"""Streaming equals batch for any split into blocks (hypothesis), cycles, residue and damage."""
import numpy as np
import pytest
import rainflow as pypi_rainflow
from hypothesis import given, settings, strategies as st
from scipy import signal as sps

from bogie_fatigue import damage, mean_stress, sn
from bogie_fatigue.rainflow import StreamingRainflow, count_cycles
from bogie_common.pytest_plugin import split_histories

SUT = 490e6
MODEL = damage.FatigueModel(sn.shigley_estimate(SUT, reliability=0.99, continuation="haibach"),
                            mean_stress.MeanStressCorrection("goodman", sut=SUT))


def histories(rng, n, n_channels, kind):
    """Random walks, filtered noise and signals with plateaus, scaled to damaging stresses [Pa]."""
    if kind == "walk":
        x = np.cumsum(rng.standard_normal((n, n_channels)), axis=0)
    elif kind == "filtered":
        b, a = sps.butter(2, 0.1)
        x = sps.lfilter(b, a, rng.standard_normal((n + 50, n_channels)), axis=0)[50:] * 4
    else:
        x = np.round(np.cumsum(rng.standard_normal((n, n_channels)), axis=0))
    x = x / max(np.abs(x).max(initial=0.0), 1e-9)
    return 120e6 + 260e6 * x


def batch_residue(x):
    """Residue turning points from the batch half-cycle rows (their sample indices)."""
    half = count_cycles(x, residue="half")
    closed = count_cycles(x, residue="none")
    res = half[closed.shape[0]:]
    if res.shape[0] == 0:
        return x[-1:] if x.size else x[:0]
    idx = np.append(res[:, 3], res[-1, 4]).astype(int)
    return x[idx]


def sorted_rows(rows):
    rows = np.asarray(rows)[:, :3]
    return rows[np.lexsort(rows.T[::-1])] if rows.size else rows.reshape(0, 3)


@settings(max_examples=150, deadline=None)
@given(split_histories(histories, ["walk", "filtered", "plateaus"], max_samples=600, max_channels=12, max_cuts=30))
def test_streaming_equals_batch_for_any_split(split):
    x, cuts = split
    n_channels = x.shape[1]
    s = StreamingRainflow(n_channels, record_cycles=True, model=MODEL)
    for block in np.split(x, cuts):
        s.push(block)                      # blocks of 0, 1 and many samples
    for c in range(n_channels):
        col = x[:, c]
        np.testing.assert_array_equal(sorted_rows(s.cycles(c)), sorted_rows(count_cycles(col, residue="none")))
        np.testing.assert_array_equal(s.residue(c), batch_residue(col))
        d_closed = MODEL.damage(count_cycles(col, residue="none"))
        d_half = MODEL.damage(count_cycles(col, residue="half"))
        assert abs(s.damage[c] - d_closed) <= 1e-12 * max(d_closed, 1e-300)
        assert abs(s.damage_with_residue[c] - d_half) <= 1e-12 * max(d_half, 1e-300)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n_cuts=st.integers(1, 40))
def test_damage_state_identical_for_any_split_many_channels(seed, n_cuts):
    """Damage-only counters (no recording), 64 channels: every split gives the same state."""
    rng = np.random.default_rng(seed)
    x = histories(rng, 3000, 64, "filtered")
    one = StreamingRainflow(64, model=MODEL)
    one.push(x)
    cuts = np.sort(rng.integers(0, 3001, size=n_cuts))
    many = StreamingRainflow(64, model=MODEL)
    for block in np.split(x, cuts):
        many.push(block)
    assert np.all(one.damage > 0)
    np.testing.assert_allclose(many.damage, one.damage, rtol=1e-12, atol=0)
    np.testing.assert_allclose(many.damage_with_residue, one.damage_with_residue, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(many.cycles_counted, one.cycles_counted)
    for c in (0, 31, 63):
        np.testing.assert_array_equal(many.residue(c), one.residue(c))


def test_state_round_trip_continues_exactly():
    rng = np.random.default_rng(7)
    x = histories(rng, 2000, 5, "walk")
    ref = StreamingRainflow(5, model=MODEL)
    ref.push(x)
    a = StreamingRainflow(5, model=MODEL)
    a.push(x[:777])
    b = StreamingRainflow.from_state(a.get_state(), model=MODEL)
    b.push(x[777:])
    np.testing.assert_array_equal(b.damage, ref.damage)
    np.testing.assert_array_equal(b.damage_with_residue, ref.damage_with_residue)
    np.testing.assert_array_equal(b.residue(3), ref.residue(3))


@pytest.mark.parametrize("key", ["top_v", "v", "pool_v"])
def test_a_state_with_non_finite_residue_values_is_refused(key):
    # a push checks only the new samples: the pending points it continues from must be finite
    a = StreamingRainflow(3, model=MODEL)
    a.push(histories(np.random.default_rng(3), 300, 3, "walk"))
    state = a.get_state()
    state[key] = state[key].copy()
    state[key][-1] = np.nan
    with pytest.raises(ValueError, match="NaN or Inf"):
        StreamingRainflow.from_state(state, model=MODEL)


def alternating(n_reversals, start=0.0):
    """A history whose every sample after the first is a reversal (growing amplitude)."""
    k = np.arange(n_reversals + 1)
    return start + (-1.0) ** k * (1.0 + k)


@pytest.mark.parametrize("n_channels", [1, 3, 9, 17])
def test_event_buffer_boundaries(n_channels):
    # The event buffer starts at 4 events per channel and grows when a block needs more
    # (the scan is repeated): blocks with 0..13 reversals per channel, around every
    # boundary, must count as the whole history at once does.
    blocks = [np.column_stack([alternating(k, 10.0 * c)[1:] + 100.0 * k for c in range(n_channels)])
              for k in range(14)]
    x = np.vstack([np.zeros((1, n_channels))] + blocks)
    streaming = StreamingRainflow(n_channels, record_cycles=True, model=MODEL)
    streaming.push(x[:1])
    for b in blocks:
        streaming.push(b)
    for c in range(n_channels):
        theirs = np.array(list(pypi_rainflow.extract_cycles(x[:, c])), dtype=float).reshape(-1, 5)
        res = streaming.residue(c)
        half = np.column_stack([np.abs(np.diff(res)), 0.5 * (res[:-1] + res[1:]), np.full(res.size - 1, 0.5)])
        ours = np.vstack([streaming.cycles(c), half])
        np.testing.assert_array_equal(sorted_rows(ours), sorted_rows(theirs))


def test_pool_growth_inside_a_block():
    # A decaying oscillation adds a residue point at every reversal: from a capacity of 2
    # the pool grows many times within single blocks (the kernel stops at a full pool and
    # resumes after the growth); the result must not depend on it.
    n = 3000
    x = (0.999 ** np.arange(n)) * (-1.0) ** np.arange(n) * 200e6 + 100e6
    xs = np.column_stack([x, x[::-1], np.roll(x, 7)])
    small = StreamingRainflow(3, model=MODEL, initial_capacity=2)
    large = StreamingRainflow(3, model=MODEL, initial_capacity=4096)
    for r0 in range(0, n, 700):
        small.push(xs[r0:r0 + 700])
    large.push(xs)
    assert small.residue_lengths().max() > 1000
    for c in range(3):
        np.testing.assert_array_equal(small.residue(c), large.residue(c))
        np.testing.assert_array_equal(small.residue(c), batch_residue(xs[:, c]))
    np.testing.assert_array_equal(small.damage_with_residue, large.damage_with_residue)


def test_nan_in_a_late_tile_leaves_the_state_untouched():
    # The reversal scan goes tile by tile (1,024 channels); a NaN in the last row of a
    # later tile must refuse the block before any channel's state changes.
    rng = np.random.default_rng(3)
    n_channels = 2500
    x = histories(rng, 300, n_channels, "walk")
    s = StreamingRainflow(n_channels, model=MODEL)
    s.push(x[:100])
    before = s.get_state()
    bad = x[100:200].copy()
    bad[-1, 2400] = np.nan
    with pytest.raises(ValueError, match="NaN or Inf at sample 99, channel 2400"):
        s.push(bad)
    after = s.get_state()
    assert all(np.array_equal(before[k], after[k]) for k in before)
    s.push(x[100:])
    ref = StreamingRainflow(n_channels, model=MODEL)
    ref.push(x)
    np.testing.assert_array_equal(s.damage_with_residue, ref.damage_with_residue)
