"""The min/max envelope of hotspot stresses over windows of a fixed number of samples (ROS-free).

A screen cannot draw 10,000 samples a second of 1,000 hotspots, and the dashboard should not
receive them (a stress block of 1,000 samples x 1,000 hotspots is 8 MB): what it draws is the
envelope, per hotspot the smallest and the largest stress of each window of
``window_samples`` consecutive samples (min/max decimation, the "peak detect" of digital
oscilloscopes), which keeps the peaks a fatigue engineer looks for, where picking every k-th
sample or averaging would hide them.

The windows are those of the stream, not of its blocks: window k holds the samples
k*N .. (k+1)*N - 1 counted from the stream's (re)start, whichever blocks they arrived in. A
window that a block leaves incomplete is carried to the next block (its running min and max,
per hotspot), and only complete windows are handed out, so splitting a signal into blocks
anywhere gives the same windows and the same values: minimum and maximum are exact
(no rounding), each equal to numpy's ``min`` / ``max`` over the window's samples (NaN
propagates, as in numpy). :meth:`StressEnvelope.restart` ends the stream (a gap, another run,
another sample period or hotspot set: the signal is not continuous across it) and hands out
its incomplete window, so no sample's peak is lost: that window has fewer samples, and says so.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def window_extremes(data: np.ndarray, size: int, low: np.ndarray, high: np.ndarray) -> None:
    """``low[w]``, ``high[w]`` = the min and max over rows ``w*size .. (w+1)*size - 1`` of ``data``
    (C-contiguous, (n_windows * size, n_columns)), column by column, NaN propagating as in numpy:
    numpy's ``min`` / ``max`` over ``axis=1`` of ``data.reshape(n_windows, size, n_columns)`` in one
    pass over the block instead of two (1.98 -> 1.18 ms CPU for 1,000 samples x 1,000 hotspots)."""
    for w in range(low.shape[0]):
        lo, hi = low[w], high[w]
        lo[:] = data[w * size]
        hi[:] = data[w * size]
        for i in range(w * size + 1, (w + 1) * size):
            row = data[i]
            for j in range(row.shape[0]):
                v = row[j]
                if v < lo[j] or v != v:
                    lo[j] = v
                if v > hi[j] or v != v:
                    hi[j] = v


def warm_up() -> float:
    """Compile :func:`window_extremes` (or load it from numba's cache) for float64 blocks, so that
    the stress node's first block waits for no compiler; the seconds it took."""
    start = time.perf_counter()
    window_extremes(np.zeros((2, 1)), 2, np.empty((1, 1)), np.empty((1, 1)))
    return time.perf_counter() - start


@dataclass(frozen=True)
class EnvelopeWindows:
    """Consecutive windows of one envelope: ``minimum`` and ``maximum`` shaped (n_windows,
    n_columns) in the signal's unit; window i holds ``window_samples`` samples starting at
    sample ``first_sample + i * window_samples`` of the stream (counted from its start), whose
    first sample was taken at ``first_sample_s + i * window_samples * sample_period_s``."""

    first_sample: int
    first_sample_s: float
    sample_period_s: float
    window_samples: int
    minimum: np.ndarray
    maximum: np.ndarray

    @property
    def n_windows(self) -> int:
        return self.minimum.shape[0]


def window_samples_for(rate_hz: float, sample_period_s: float) -> int:
    """Samples per window for about ``rate_hz`` windows per second at ``sample_period_s``
    (at least 1: a rate above the sample rate keeps every sample)."""
    if not (math.isfinite(rate_hz) and rate_hz > 0 and math.isfinite(sample_period_s) and sample_period_s > 0):
        raise ValueError(f"rate {rate_hz!r} Hz, sample period {sample_period_s!r} s: both must be finite and > 0")
    return max(1, round(1.0 / (rate_hz * sample_period_s)))


class StressEnvelope:
    """Min/max of each column over consecutive windows of ``window_samples`` samples of a
    stream fed block by block (see the module docstring)."""

    def __init__(self, window_samples: int):
        if not (isinstance(window_samples, int) and window_samples >= 1):
            raise ValueError(f"window_samples: must be an integer >= 1, got {window_samples!r}")
        self.window_samples = window_samples
        self._clear()

    def _clear(self) -> None:
        self.samples_seen = 0      # of the stream since its (re)start
        self._fill = 0             # samples in the incomplete window
        self._min = self._max = None
        self._start_s = math.nan   # time of the incomplete window's first sample [s]
        self._period_s = math.nan

    def add(self, first_sample_s: float, sample_period_s: float, data: np.ndarray) -> EnvelopeWindows | None:
        """Add a block ``data`` (n_samples, n_columns), sample i taken at ``first_sample_s + i *
        sample_period_s``; returns the windows it completes (None: none). The blocks of one stream
        must have one column count and one period (:meth:`restart` between two that do not)."""
        data = np.asarray(data)
        if data.ndim != 2:
            raise ValueError(f"data: expected (n_samples, n_columns), got shape {data.shape}")
        if self._min is not None and data.shape[1] != self._min.shape[0]:
            raise ValueError(f"data: {data.shape[1]} columns, the stream has {self._min.shape[0]} (restart first)")
        n, size = data.shape[0], self.window_samples
        first_sample = self.samples_seen - self._fill   # of the first window this block may complete
        minima, maxima, start_s = [], [], first_sample_s
        used = 0
        if self._fill:                                # complete the window the last block left open
            used = min(size - self._fill, n)
            if used:
                np.minimum(self._min, data[:used].min(axis=0), out=self._min)
                np.maximum(self._max, data[:used].max(axis=0), out=self._max)
            self._fill += used
            start_s = self._start_s
            if self._fill == size:
                minima.append(self._min[None, :])
                maxima.append(self._max[None, :])
                self._fill, self._min, self._max = 0, None, None
        whole = (n - used) // size
        if whole:
            low, high = np.empty((whole, data.shape[1]), data.dtype), np.empty((whole, data.shape[1]), data.dtype)
            window_extremes(np.ascontiguousarray(data[used:used + whole * size]), size, low, high)
            minima.append(low)
            maxima.append(high)
            used += whole * size
        if used < n:                                  # the new incomplete window
            self._min, self._max = data[used:].min(axis=0), data[used:].max(axis=0)
            self._fill, self._start_s = n - used, first_sample_s + used * sample_period_s
        self.samples_seen += n
        self._period_s = sample_period_s
        if not minima:
            return None
        return EnvelopeWindows(first_sample, start_s, sample_period_s, size,
                               np.concatenate(minima), np.concatenate(maxima))

    def restart(self) -> EnvelopeWindows | None:
        """End the stream: its incomplete window (one window of fewer samples; None if there is
        none), and the next block starts a new stream with window 0."""
        partial = None
        if self._fill:
            partial = EnvelopeWindows(self.samples_seen - self._fill, self._start_s, self._period_s, self._fill,
                                      self._min[None, :], self._max[None, :])
        self._clear()
        return partial


class BlockEnvelope:
    """The envelope of a stress node's blocks, about ``rate_hz`` windows per second: one
    :class:`StressEnvelope` stream while the blocks are continuous (the next sequence number of
    the same force run, the same sample period), restarted where they are not (its incomplete
    window handed out first). Times are kept relative to the stream's first block, so that a
    stamp of 1.7e9 s (wall time) keeps its nanoseconds."""

    def __init__(self, rate_hz: float):
        window_samples_for(rate_hz, 1.0)   # refuses a rate that is not finite and > 0
        self.rate_hz = float(rate_hz)
        self._envelope: StressEnvelope | None = None
        self._last = None                  # (source, run_id, sequence, sample period) of the last block
        self._origin_ns = 0

    def add(self, source: str, run_id: str, sequence: int, stamp_ns: int, sample_period_s: float,
            data: np.ndarray) -> list[tuple[int, EnvelopeWindows]]:
        """(time of the first window's first sample [ns], windows) of the windows that block
        ``sequence`` of the force run (``source``, ``run_id``), first sample at ``stamp_ns`` [ns],
        completes; first the window a discontinuity before it leaves incomplete."""
        out = []
        if self._last != (source, run_id, sequence - 1, sample_period_s):
            partial = self._envelope.restart() if self._envelope is not None else None
            out += [] if partial is None else [(self._origin_ns, partial)]
            if self._last is None or self._last[3] != sample_period_s:
                self._envelope = StressEnvelope(window_samples_for(self.rate_hz, sample_period_s))
            self._origin_ns = stamp_ns
        self._last = (source, run_id, sequence, sample_period_s)
        windows = self._envelope.add((stamp_ns - self._origin_ns) * 1e-9, sample_period_s, data)
        out += [] if windows is None else [(self._origin_ns, windows)]
        return [(origin + round(w.first_sample_s * 1e9), w) for origin, w in out]
