"""The stress envelope: windows independent of how the signal is split into blocks (as pyLife's
rainflow tests split a signal anywhere), each window's min and max equal to numpy's."""
from __future__ import annotations

import numpy as np
import pytest

from bogie_stress.stress_envelope import BlockEnvelope, StressEnvelope, window_samples_for

RNG = np.random.default_rng(20261215)


def feed(envelope: StressEnvelope, signal: np.ndarray, cuts, t0_s: float = 2.0, period_s: float = 1e-4):
    """The signal in blocks cut at ``cuts``: all windows handed out, concatenated, with their
    first samples and times."""
    minima, maxima, first, start = [], [], [], []
    bounds = [0, *cuts, len(signal)]
    for a, b in zip(bounds[:-1], bounds[1:]):
        out = envelope.add(t0_s + a * period_s, period_s, signal[a:b])
        if out is not None:
            assert out.window_samples == envelope.window_samples and out.sample_period_s == period_s
            minima.append(out.minimum)
            maxima.append(out.maximum)
            first += [out.first_sample + i * out.window_samples for i in range(out.n_windows)]
            start += [out.first_sample_s + i * out.window_samples * period_s for i in range(out.n_windows)]
    return np.concatenate(minima), np.concatenate(maxima), np.array(first), np.array(start)


@pytest.mark.parametrize("window", [1, 7, 50, 333])
def test_windows_equal_numpys_whatever_the_blocks(window):
    signal = RNG.normal(0.0, 80e6, (2000, 5)) + RNG.standard_cauchy((2000, 5)) * 1e6
    whole = len(signal) // window
    expected = signal[:whole * window].reshape(whole, window, 5)
    ways = [[], [1], [window - 1, window, window + 1], list(range(3, 2000, 97)),
            sorted(RNG.choice(np.arange(1, 2000), 40, replace=False).tolist()), list(range(1, 2000))]
    for cuts in ways:
        minimum, maximum, first, start = feed(StressEnvelope(window), signal, cuts)
        np.testing.assert_array_equal(minimum, np.min(expected, axis=1))
        np.testing.assert_array_equal(maximum, np.max(expected, axis=1))
        np.testing.assert_array_equal(first, np.arange(whole) * window)
        np.testing.assert_allclose(start, 2.0 + np.arange(whole) * window * 1e-4, rtol=0, atol=1e-12)


def test_a_block_that_completes_no_window_hands_out_nothing_and_loses_nothing():
    envelope = StressEnvelope(10)
    signal = np.arange(30.0)[:, None] * [1.0, -1.0]
    assert envelope.add(0.0, 1.0, signal[:4]) is None
    assert envelope.add(4.0, 1.0, signal[4:9]) is None
    out = envelope.add(9.0, 1.0, signal[9:30])
    assert (out.first_sample, out.first_sample_s, out.n_windows) == (0, 0.0, 3)
    np.testing.assert_array_equal(out.minimum, [[0, -9], [10, -19], [20, -29]])
    np.testing.assert_array_equal(out.maximum, [[9, 0], [19, -10], [29, -20]])


def test_restart_hands_out_the_incomplete_window_then_counts_afresh():
    envelope = StressEnvelope(4)
    out = envelope.add(10.0, 0.5, np.array([[1.0], [5.0], [2.0], [3.0], [-7.0], [4.0]]))
    assert out.n_windows == 1 and envelope.samples_seen == 6
    partial = envelope.restart()
    assert (partial.first_sample, partial.first_sample_s, partial.window_samples) == (4, 12.0, 2)
    np.testing.assert_array_equal((partial.minimum, partial.maximum), [[[-7.0]], [[4.0]]])
    assert envelope.restart() is None and envelope.samples_seen == 0
    out = envelope.add(100.0, 0.5, np.arange(8.0).reshape(4, 2))   # another column count: a new stream
    assert (out.first_sample, out.first_sample_s) == (0, 100.0)
    np.testing.assert_array_equal(out.maximum, [[6.0, 7.0]])


def test_nan_propagates_as_in_numpy_and_a_wrong_block_is_refused():
    envelope = StressEnvelope(3)
    signal = np.array([[1.0], [np.nan], [2.0], [4.0], [5.0], [6.0]])
    minimum, maximum, _first, _start = feed(envelope, signal, [2])
    np.testing.assert_array_equal(minimum, np.min(signal.reshape(2, 3, 1), axis=1))
    np.testing.assert_array_equal(maximum, np.max(signal.reshape(2, 3, 1), axis=1))
    envelope.add(0.0, 1.0, np.zeros((1, 1)))
    with pytest.raises(ValueError, match="columns"):
        envelope.add(0.0, 1.0, np.zeros((1, 2)))
    with pytest.raises(ValueError, match="window_samples"):
        StressEnvelope(0)


def test_window_samples_for_a_rate():
    assert window_samples_for(200.0, 1e-4) == 50      # 10 kHz
    assert window_samples_for(200.0, 1e-3) == 5       # 1 kHz
    assert window_samples_for(5000.0, 1e-3) == 1      # above the sample rate: every sample
    with pytest.raises(ValueError):
        window_samples_for(0.0, 1e-4)


def test_block_envelope_restarts_where_the_blocks_are_not_continuous():
    """Blocks 0, 1, 3 (a gap), then a new run: the stream restarts at 3 and at the new run,
    each time after handing out the window left incomplete; stamps keep their nanoseconds."""
    envelope = BlockEnvelope(rate_hz=1000.0)            # 1e-4 s samples: windows of 10
    t0 = 1_765_000_000_123_456_789
    block = np.arange(15.0)[:, None]
    got = [envelope.add("/dynamics_node", "run-1", k, t0 + k * 1_500_000, 1e-4, block + 100 * k) for k in (0, 1, 3)]
    got.append(envelope.add("/dynamics_node", "run-2", 4, t0 + 9_000_000, 1e-4, block))
    (s0, w0), = got[0]
    assert (s0, w0.first_sample, w0.window_samples, w0.n_windows) == (t0, 0, 10, 1)
    (s1, w1), = got[1]                       # samples 10..29: from block 0's open window on
    assert (s1, w1.first_sample, w1.n_windows) == (t0 + 1_000_000, 10, 2)
    np.testing.assert_array_equal(w1.minimum[:, 0], [10.0, 105.0])
    np.testing.assert_array_equal(w1.maximum[:, 0], [104.0, 114.0])
    (s3, w3), = got[2]                       # the gap: nothing was open; a new stream from block 3
    assert (s3, w3.first_sample) == (t0 + 4_500_000, 0)
    np.testing.assert_array_equal(w3.maximum[:, 0], [309.0])
    (sp, partial), (s4, w4) = got[3]         # a new run: block 3's open 5 samples first
    assert (sp, partial.first_sample, partial.window_samples) == (t0 + 5_500_000, 10, 5)
    np.testing.assert_array_equal((partial.minimum[0, 0], partial.maximum[0, 0]), (310.0, 314.0))
    assert (s4, w4.first_sample, w4.window_samples) == (t0 + 9_000_000, 0, 10)
