"""Fixed-size min/max envelope of multichannel signals over a sliding time window.

The dashboard draws the last ``window_s`` seconds of the stress and force signals, which
arrive in blocks at hundreds of samples per second. Storing every sample would make the
memory (and each page update) grow with the sample rate; picking every k-th sample or
averaging would hide the peaks a fatigue engineer looks for. So time is cut into
``n_buckets`` buckets of ``window_s / n_buckets`` seconds, counted from t = 0 of the
signal's own clock (bucket ``floor(t / bucket_s)``, give or take a millionth of a bucket of
rounding at the boundaries), and each bucket keeps, per channel, the smallest and the largest sample
that fell into it (min/max decimation, as digital oscilloscopes do in "peak detect" mode).
Memory is ``n_buckets x n_channels x 2`` floats whatever the rate or the run length.

Buckets live in a ring indexed by ``bucket_number % n_buckets``; a slot whose stored bucket
number is older than the window is ignored on read and overwritten on write. NaN samples
are ignored (``fmin``/``fmax``); a bucket with only NaN samples reads as NaN.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

_EMPTY = np.iinfo(np.int64).min
_BOUNDARY_TOLERANCE = 1e-6  # of a bucket length


@njit(cache=True, nogil=True)
def _fmin(a, b):
    """numpy's ``fmin``: the smaller, a NaN ignored (NaN only if both are)."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a <= b else b


@njit(cache=True, nogil=True)
def _fmax(a, b):
    """numpy's ``fmax``: the larger, a NaN ignored (NaN only if both are); negation is exact."""
    return -_fmin(-a, -b)


@njit(cache=True, nogil=True)
def _bucket_of_row(first_s, period_s, bucket_s, row):
    return np.int64(math.floor((first_s + period_s * row) / bucket_s + _BOUNDARY_TOLERANCE))


@njit(cache=True, nogil=True)
def _add_rows(first_s, period_s, bucket_s, low, high, newest, ids, minimum, maximum):
    """Rows ``low``/``high`` (n, channels), row i at ``first_s + i * period_s``, into the ring
    (``ids``, ``minimum``, ``maximum``) whose newest bucket is ``newest`` (this block's included):
    each run of rows in one bucket reduced with fmin/fmax, merged into the bucket's slot when
    the slot holds that bucket, else written over it; buckets older than the window skipped.
    One compiled pass: the same values as the numpy passes it replaced (a dozen small array
    operations per block, 0.15 ms of the dashboard's CPU per force block and per envelope)."""
    n, channels = low.shape
    n_buckets = ids.size
    row = 0
    while row < n:
        bucket = _bucket_of_row(first_s, period_s, bucket_s, row)
        end = row + 1
        while end < n and _bucket_of_row(first_s, period_s, bucket_s, end) == bucket:
            end += 1
        if bucket > newest - n_buckets:
            slot = bucket % n_buckets
            merge = ids[slot] == bucket
            for c in range(channels):
                lo, hi = low[row, c], high[row, c]
                for r in range(row + 1, end):
                    lo, hi = _fmin(lo, low[r, c]), _fmax(hi, high[r, c])
                if merge:
                    lo, hi = _fmin(minimum[slot, c], lo), _fmax(maximum[slot, c], hi)
                minimum[slot, c], maximum[slot, c] = lo, hi
            ids[slot] = bucket
        row = end


def warm_up() -> None:
    """Compile (or load from numba's cache) the buffer's kernel now, not in a first callback."""
    frozen = np.zeros((3, 1))
    frozen.flags.writeable = False   # a received message's samples: a view of its bytes
    for samples in (np.zeros((3, 1)), frozen):
        MinMaxTraceBuffer(1.0, 2).add_block(0.0, 0.1, ("x",), samples)


class TraceInputError(ValueError):
    """A block that cannot be added to a trace (shape, period or time stamp is wrong)."""


@dataclass(frozen=True)
class TraceWindow:
    """What a trace holds now, oldest bucket first.

    ``start_s`` are the bucket start times on the signal's clock [s]; ``minimum`` and
    ``maximum`` have shape (n_buckets_filled, n_channels) in the signal's unit.
    ``latest_s`` is the time of the newest sample added [s] (None when empty).
    """

    channels: tuple[str, ...]
    start_s: np.ndarray
    minimum: np.ndarray
    maximum: np.ndarray
    latest_s: float | None


class MinMaxTraceBuffer:
    """Sliding-window min/max envelope of signals sampled at a fixed rate, in fixed memory."""

    def __init__(self, window_s: float, n_buckets: int):
        if not (isinstance(window_s, (int, float)) and math.isfinite(window_s) and window_s > 0):
            raise TraceInputError(f"window_s: must be a finite number > 0, got {window_s!r}")
        if not (isinstance(n_buckets, int) and n_buckets >= 2):
            raise TraceInputError(f"n_buckets: must be an integer >= 2, got {n_buckets!r}")
        self.window_s = float(window_s)
        self.n_buckets = n_buckets
        self.bucket_s = self.window_s / n_buckets
        self._reset(())

    def _reset(self, channels: tuple[str, ...]) -> None:
        self._channels = channels
        self._ids = np.full(self.n_buckets, _EMPTY, dtype=np.int64)
        self._min = np.full((self.n_buckets, len(channels)), np.nan)
        self._max = np.full((self.n_buckets, len(channels)), np.nan)
        self._newest_bucket: int | None = None
        self._latest_s: float | None = None

    def _rechannel(self, channels: tuple[str, ...]) -> None:
        """Another channel list: the shared channels' buckets kept, new channels NaN."""
        wanted = set(channels)
        kept = {name: column for column, name in enumerate(self._channels) if name in wanted}
        if not kept:
            self._reset(channels)
            return
        minimum = np.full((self.n_buckets, len(channels)), np.nan)
        maximum = np.full((self.n_buckets, len(channels)), np.nan)
        for column, name in enumerate(channels):
            if name in kept:
                minimum[:, column] = self._min[:, kept[name]]
                maximum[:, column] = self._max[:, kept[name]]
        self._channels, self._min, self._max = channels, minimum, maximum

    @property
    def channels(self) -> tuple[str, ...]:
        return self._channels

    def add_block(self, first_sample_s: float, sample_period_s: float,
                  channels: tuple[str, ...], data: np.ndarray) -> None:
        """Add a block: ``data`` shaped (n_samples, n_channels), sample i at ``first + i*period``.

        A new channel list keeps the buckets of the channels it shares with the old one (a
        channel it adds reads NaN before its first block; the dashboard's traced hotspots
        change as their damage ranks change); one sharing none starts the trace afresh, and
        so does a block that lies wholly before the window (the clock jumped back: a replay
        started again). A bad block raises :class:`TraceInputError` and leaves the trace as
        it was.
        """
        self._add(first_sample_s, sample_period_s, channels, data, data, 0.0)

    def add_envelope(self, first_sample_s: float, sample_period_s: float, channels: tuple[str, ...],
                     minimum: np.ndarray, maximum: np.ndarray) -> None:
        """Add an envelope decimated upstream (bogie_msgs/StressEnvelope): row i the min and max
        of a window that starts at ``first + i*period``, which counts in the bucket of its start
        (a window shorter than a bucket, as the dashboard's are, moves a peak by less than one
        window); the trace's latest time is the end of the last window. Otherwise as
        :meth:`add_block`, which is this with min = max = the samples."""
        self._add(first_sample_s, sample_period_s, channels, minimum, maximum, sample_period_s)

    def _add(self, first_sample_s: float, sample_period_s: float, channels, minimum, maximum,
             last_row_span_s: float) -> None:
        """Rows i at ``first + i*period``; the latest time: the last row's + ``last_row_span_s``."""
        channels = tuple(channels)
        data, upper = np.asarray(minimum, dtype=float), np.asarray(maximum, dtype=float)
        if data.ndim != 2 or data.shape[1] != len(channels) or upper.shape != data.shape:
            raise TraceInputError(
                f"data: expected shape (n_samples, {len(channels)}) for channels {list(channels)}, "
                f"got {data.shape}" + ("" if upper.shape == data.shape else f" (maximum {upper.shape})"))
        if not (math.isfinite(sample_period_s) and sample_period_s > 0):
            raise TraceInputError(f"sample_period_s: must be finite and > 0, got {sample_period_s!r}")
        if not math.isfinite(first_sample_s):
            raise TraceInputError(f"first_sample_s: must be finite, got {first_sample_s!r}")
        if data.shape[0] == 0:
            return
        last_t = first_sample_s + sample_period_s * (data.shape[0] - 1)
        # A sample on a bucket boundary (t0 a whole number of buckets, as is usual) must
        # not fall into the previous bucket through rounding (4.1 / 0.1 = 40.999...).
        last_bucket = math.floor(last_t / self.bucket_s + _BOUNDARY_TOLERANCE)
        if self._newest_bucket is not None and last_bucket <= self._newest_bucket - self.n_buckets:
            self._reset(channels)
        elif channels != self._channels:
            self._rechannel(channels)
        newest = last_bucket if self._newest_bucket is None else max(self._newest_bucket, last_bucket)
        _add_rows(float(first_sample_s), float(sample_period_s), self.bucket_s, np.ascontiguousarray(data),
                  np.ascontiguousarray(upper), newest, self._ids, self._min, self._max)
        self._newest_bucket = newest
        last_s = last_t + last_row_span_s
        self._latest_s = last_s if self._latest_s is None else max(self._latest_s, last_s)

    def window(self) -> TraceWindow:
        """The buckets of the current window, oldest first (copies)."""
        if self._newest_bucket is None:
            empty = np.empty((0, len(self._channels)))
            return TraceWindow(self._channels, np.empty(0), empty, empty.copy(), None)
        live = np.flatnonzero(self._ids > self._newest_bucket - self.n_buckets)
        order = live[np.argsort(self._ids[live])]
        return TraceWindow(self._channels, self._ids[order] * self.bucket_s,
                           self._min[order].copy(), self._max[order].copy(), self._latest_s)
