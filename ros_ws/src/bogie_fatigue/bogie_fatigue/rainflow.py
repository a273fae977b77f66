"""Rainflow cycle counting after ASTM E1049-85 (2011), batch and streaming.

``count_cycles`` counts a 1-D history; ``StreamingRainflow`` counts many channels at
once from blocks of any length and gives, after every block, exactly the closed cycles,
residue and damage of ``count_cycles`` on everything pushed so far.  Both run the same
compiled kernel (``bogie_fatigue._kernel``, which documents the algorithm, the proof of
split invariance and the bound of the residue).

Conventions
-----------
* Turning points: the first sample (the starting point S of the standard), every
  reversal and the last sample.  Repeated equal values (plateaus) are one point; its
  index is the last sample of the plateau (as the PyPI ``rainflow`` package does),
  except for the starting point, which keeps index 0.  Points where the signal
  continues in the same direction are not turning points.
* A cycle row is ``(range, mean, count, start_index, end_index)`` with
  range = |a - b|, mean = (a + b) / 2 of its two turning points a, b [input units, Pa
  in this project]; count 1.0 for a full cycle, 0.5 for a half cycle.
* Residue (ranges never closed): ``"half"`` counts each as a half cycle (ASTM step 6),
  ``"none"`` drops them, ``"repeated"`` treats the history as repeating and counts
  full cycles only from the largest peak or deepest valley (ASTM 5.4.5); in that mode a
  cycle spanning the end of the history has ``start_index > end_index``.
* 0 or 1 samples, or a constant signal, give no cycles; 2 distinct samples give one
  half cycle ("half") or one full cycle ("repeated").
"""
import math
import time

import numpy as np
from bogie_common.channel_threads import ChannelPool, channel_array

from . import _kernel
from .residue_damage import ResidueDamage

RESIDUE_MODES = ("half", "none", "repeated")

# Kernel model tuple used when no damage model is given (types must match a real one).
_NO_MODEL = (0, 1.0, 0.5, True, np.ones(1), np.zeros(1), np.zeros(1), 0.0, 0.0, True)


class ResidueOverflowError(ValueError):
    """A channel's rainflow residue would exceed ``max_residue`` points (state untouched)."""


def count_cycles(signal, residue="half"):
    """Rainflow-count a 1-D history (ASTM E1049-85 section 5.4.4; 5.4.5 for ``"repeated"``).

    Returns a float array of shape (k, 5): rows ``(range, mean, count, start_index,
    end_index)`` in the order the cycles are counted (residue half cycles last).
    """
    if residue not in RESIDUE_MODES:
        raise ValueError(f"residue: expected one of {RESIDUE_MODES}, got {residue!r}")
    x = np.asarray(signal, dtype=np.float64)
    if x.ndim != 1:
        raise ValueError(f"signal: expected a 1-D history, got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError(f"signal: contains NaN or Inf at index {int(np.flatnonzero(~np.isfinite(x))[0])}")
    if residue == "repeated":
        return _count_repeating(x)
    counter = StreamingRainflow(1, record_cycles=True, threads=1)
    counter.push(x[:, None])
    rows = counter._recorded(0)
    if residue == "half":
        values, index = counter.residue(0), counter.residue_indices(0)
        a, b = values[:-1], values[1:]
        half = np.column_stack([np.abs(a - b), 0.5 * (a + b), np.full(a.size, 0.5), index[:-1], index[1:]])
        rows = np.vstack([rows, half])
    return rows


def _count_repeating(x):
    """ASTM 5.4.5: rotate the history to start (and end) at its largest absolute extreme."""
    n = x.size
    if n < 2:
        return np.zeros((0, 5))
    k = int(np.argmax(np.abs(x)))
    order = np.concatenate([np.arange(k, n), np.arange(0, k), [k]])
    counter = StreamingRainflow(1, record_cycles=True, threads=1, _half_at_start=False)
    counter.push(x[order][:, None])
    rows = counter._recorded(0)
    rows[:, 3:] = order[rows[:, 3:].astype(np.int64)]
    return rows


def warm_up(model=None, dtype=np.float64):
    """Compile, or load from numba's cache, every kernel that pushes of ``dtype`` blocks and
    the damage readers of a stream with ``model`` run, on a throwaway two-channel stream.

    numba compiles a kernel at its first call for the argument types it meets; a node
    that waits for its first block to do so sits in that callback for tens of seconds on a
    cold machine (its services and diagnostics silent). Called before spinning, this moves
    that wait to the start; with numba's on-disk cache it costs milliseconds. Returns the
    seconds it took.
    """
    started = time.perf_counter()
    stream = StreamingRainflow(2, model=model, initial_capacity=2, threads=1)
    history = np.array([[0.0, 1.0], [3.0, -2.0], [-1.0, 4.0], [2.0, -3.0], [-2.0, 2.0], [1.0, 0.0]], dtype=dtype)
    stream.push(history)          # the first block of a stream ...
    stream.push(history[::-1])    # ... and the next ones (a residue that outgrows its pool)
    stream.max_range
    if model is not None:
        stream.damage_with_residue
    return time.perf_counter() - started


class StreamingRainflow:
    """Exact streaming rainflow counter (and Miner damage) for ``n_channels`` channels.

    ``push(block)`` takes blocks shaped (n_samples, n_channels) of any length (0 and 1
    included).  Memory per channel: the residue storage (8 bytes per turning point, 16
    with ``record_cycles`` which also tracks sample indices; it starts at
    ``initial_capacity`` points and grows, at least doubling, when a turning point finds
    it full) plus 13 scalars; no sample history is kept (see ``memory_bytes``).  Working
    memory of a push (held between pushes but not state, see ``scratch_bytes``): a
    direction per channel, 16 bytes per event of the block (reversal or first move; the
    buffer keeps the largest size a block needed) and, per shard, a buffer of closed cycles
    awaiting their damage (at most 32,768 rows of 32 bytes, or the largest residue).  A push
    that would make a residue exceed ``max_residue`` points raises
    :class:`ResidueOverflowError` before any state changes.

    ``threads`` (None or 0: every core of the machine) splits the channels into that many
    contiguous shards, counted at once on threads (``bogie_common.channel_threads``; the
    kernel releases the GIL).  Every channel is counted by the same operations in the same
    order whichever shard it is in, so all results are bit-identical for any ``threads``.

    With ``model`` (a ``damage.FatigueModel``) every closed cycle adds its Miner damage
    (compensated summation): ``damage`` is the damage of the closed cycles,
    ``damage_with_residue`` adds the open residue counted as half cycles.
    With ``record_cycles`` the closed cycles are kept for ``cycles(channel)`` (tests,
    offline use; this memory grows with the history).
    ``rainflow_combine.SegmentRainflow`` also keeps what ``combine`` needs of a later segment.
    """

    _KEEP_CLOSURES = False   # buffer closed cycles even without a model or records (subclasses)

    def __init__(self, n_channels, record_cycles=False, model=None, initial_capacity=96,
                 max_residue=1 << 20, threads=None, _half_at_start=True):
        n_channels = int(n_channels)
        if n_channels < 1:
            raise ValueError(f"n_channels: must be >= 1, got {n_channels}")
        if int(initial_capacity) < 2 or int(max_residue) < 2:
            raise ValueError(f"initial_capacity/max_residue: need both >= 2, got {initial_capacity}, {max_residue}")
        self.n_channels = n_channels
        self.model = model
        self.max_residue = int(max_residue)
        self.record_cycles = bool(record_cycles)
        self._half_at_start = bool(_half_at_start)
        self._m = _NO_MODEL if model is None else model.kernel_model()
        cap = int(initial_capacity)
        self._cap = np.full(n_channels, cap, dtype=np.int64)
        self._offset = np.arange(n_channels, dtype=np.int64) * cap
        # per-channel arrays the kernels write start at a cache line (channel_array): threads of
        # neighbouring shards never write one line
        self._pool_v = channel_array(n_channels * cap)
        self._pool_i = channel_array(n_channels * cap if self.record_cycles else 0, dtype=np.int64)
        self._plen = channel_array(n_channels, dtype=np.int64)
        self._residue_bound = 0      # >= self._plen.max() (see _needs_values)
        self._top_v = channel_array(n_channels)
        self._top_i = channel_array(n_channels, dtype=np.int64)
        self._dirn = channel_array(n_channels, _kernel.SINGLE, dtype=np.int64)
        self._v = channel_array(n_channels)
        self._Y = channel_array(n_channels, -1.0)
        self._start_i = channel_array(n_channels, dtype=np.int64)
        self._dsum = channel_array(n_channels)
        self._dcomp = channel_array(n_channels)
        self._counted = channel_array(n_channels)
        self._maxrng = channel_array(n_channels)
        # working memory of one push (not state): directions during the scan; per shard the events
        # and the closed cycles
        self._dscr = channel_array(n_channels)
        self._last_row = channel_array(n_channels)      # of a stress source's block (push_source)
        self._pool = ChannelPool(threads)
        self._shards = self._pool.phase_shards(n_channels)         # (c0, c1) of each shard
        self._bounds = np.array([c0 for c0, _ in self._shards] + [n_channels], dtype=np.int64)
        width = max(c1 - c0 for c0, c1 in self._shards)
        n_shards = len(self._shards)
        self._ev_at = np.zeros((n_shards, 4 * width), dtype=np.int64)   # row k: shard k's events
        self._ev_val = np.zeros(self._ev_at.shape)
        self._nev, self._q, self._clo_n = (np.zeros(n_shards, dtype=np.int64) for _ in range(3))
        self._peak = np.zeros(n_shards)
        self._allocate_closures(int(np.clip(16 * width, 4096, 1 << 15)))
        python_takes = self.record_cycles or self._KEEP_CLOSURES     # closed cycles taken by _take_closures
        self._keep = model is not None or python_takes
        self._damage_here = model is not None and not python_takes   # added inside the kernel
        self.n_samples = 0
        self._records = [[] for _ in range(n_channels)] if self.record_cycles else None

    # ------------------------------------------------------------------ input
    def push(self, block, check=None, max_abs=None):
        """Count the samples of ``block`` (n_samples, n_channels); finite values only.

        A block holding a NaN or an infinity raises ValueError and changes nothing.
        float32 blocks are counted as they are (half the bytes to read; every float32 is a
        float64 exactly, so the result is the same bit for bit as for the block converted
        to float64); anything else is converted to float64.

        ``check``: called with the largest |value| of the block (NaN if it holds a NaN or an
        infinity), found by the counting kernel's first pass (on the shards' threads, no pass
        of its own over the block), before anything changes; whatever it raises stops the
        push with nothing changed (the fatigue monitor's input rules). With ``max_abs``,
        ``check`` is called only for a block that holds a NaN or an infinity or a magnitude
        above ``max_abs``: a good block is then scanned and counted in one hand-over to the
        threads, with no Python between (see :meth:`_count_rows`).
        """
        block = np.asarray(block)
        block = np.ascontiguousarray(block, dtype=np.float32 if block.dtype == np.float32 else np.float64)
        if block.ndim != 2 or block.shape[1] != self.n_channels:
            raise ValueError(f"block: expected shape (n_samples, {self.n_channels}), got {block.shape}")
        if block.shape[0] == 0:
            if check is not None:
                check(0.0)
            return
        self._feed(block, self.n_samples, check, self._check_residue_limit, max_abs)
        self.n_samples += block.shape[0]

    def push_source(self, source, check=None):
        """Count the samples of a *stress source*, a block described rather than stored.

        ``source``: an object with ``shape`` (n_samples, n_channels); ``first_row()``, its row
        0 (float64); ``scan(first, c0, c1, prev_row, dirn, dscr, ev_at, ev_val, last_row,
        abs_max)``, which does what ``_kernel.scan_reversals`` does on its rows ``first``..
        (``prev_row`` before them), also writing the last row's channels c0..c1-1 to
        ``last_row`` and the largest magnitude of those rows to ``abs_max[0]``; and
        ``array()``, the block itself (for what needs the values: a residue near
        ``max_residue``). ``bogie_stress.superposed_rainflow.SuperposedStress`` is one: the
        stress of a force block is then never written to memory. The counts are those of
        ``push(source.array())`` bit for bit.

        ``check``: as for :meth:`push`.
        """
        n_rows, n_channels = source.shape
        if n_channels != self.n_channels:
            raise ValueError(f"block: expected shape (n_samples, {self.n_channels}), got {source.shape}")
        if n_rows and self._needs_values(n_rows):
            return self.push(np.ascontiguousarray(source.array(), dtype=np.float64), check)
        if n_rows == 0:
            if check is not None:
                check(0.0)
            return
        start = self.n_samples == 0
        prev = np.ascontiguousarray(source.first_row(), dtype=np.float64) if start else self._top_v
        self._count_rows(source, prev, start, n_rows - start, self._last_row, 1 if start else self.n_samples, check,
                         source.array)
        self._residue_bound += n_rows
        self.n_samples += n_rows

    def _needs_values(self, n_rows):
        """Whether a push of ``n_rows`` rows needs the values themselves: a residue could reach
        ``max_residue`` (``_check_residue_limit`` tries those channels sample by sample)."""
        return self._may_overflow(n_rows)

    def _may_overflow(self, n_rows):
        """Whether a residue could exceed ``max_residue`` within ``n_rows`` more rows.

        Decided from ``_residue_bound``, a bound on the longest residue kept without a pass
        over the channels (the residue grows by at most one point per row): the actual
        longest is taken only when the bound says it might be too long."""
        if self._residue_bound + 1 + n_rows <= self.max_residue:
            return False
        self._residue_bound = int(self._plen.max())
        return self._residue_bound + 1 + n_rows > self.max_residue

    @property
    def threads(self):
        """The number of threads a push may use (the shards are at most this many)."""
        return self._pool.threads

    def _feed(self, block, first_index, check=None, limit=None, max_abs=None):
        """Count ``block`` whose first row has global index ``first_index`` (:meth:`_count_rows`;
        ``limit(block)`` may refuse it once its scan has passed, with nothing changed: tried
        only when a residue could reach ``max_residue``)."""
        whole = block
        if limit is not None and not self._may_overflow(block.shape[0]):
            limit = None
        start = first_index == 0
        prev = block[0] if start else self._top_v
        if not start and block.dtype == np.float32:   # the kernel compares rows of one type
            prev32 = prev.astype(np.float32)
            if np.array_equal(prev32, prev):             # exact: the last samples were float32 too
                prev = prev32
            else:
                block = block.astype(np.float64)
        if start:
            block, first_index = block[1:], 1
        self._count_rows(block, prev, start, block.shape[0], block[-1] if block.shape[0] else prev, first_index,
                         check, lambda: whole, None if limit is None else lambda: limit(whole), max_abs)
        self._residue_bound += block.shape[0]     # a channel stores at most one point per row

    def _count_rows(self, rows, prev, start, n_rows, last_row, first_index, check, values, limit=None,
                    max_abs=None):
        """Count ``rows`` (an array, or a stress source from its row ``start``), ``prev`` the row
        before them (row 0 of the history when ``start``): ``n_rows`` rows from global index
        ``first_index``, ``last_row`` their last.

        ``_kernel.count_block`` on the pool's threads (``ChannelPool.run_shared``), each shard
        of channels scanned and then counted by whichever thread claims it: ``scan_reversals``
        (or the source's scan, on the pool's threads from Python) reads the rows once (events,
        finiteness, largest magnitude) without changing the state, and, once every shard is
        scanned, ``serve_events`` serves the events (and adds the closed cycles' damage). The
        checks between the two passes are the kernel's own (finite, at most ``max_abs``, events
        within their buffers) when nothing else is asked: then the whole push is one call per
        thread. Otherwise, or when the kernel refuses the block, the calling thread checks
        (``check`` of the largest |value|, a NaN or Inf raises ValueError located in
        ``values()``, then ``limit()``) and then runs the counting pass. A residue that needs
        more room stops its shard; the pool is grown (repacked, between the threads' runs) and
        the shard goes on (:meth:`_make_room`).
        """
        work = n_rows * self.n_channels
        array = isinstance(rows, np.ndarray)
        block = rows if array else last_row[None, :]
        fused = array and (check is None or max_abs is not None) and limit is None
        bound = math.inf if max_abs is None else float(max_abs)
        phases = _kernel.SCAN | (_kernel.COUNT if fused else 0)
        if array:
            verdict = self._run(phases, block, prev, start, n_rows, last_row, first_index, bound, work)
            while verdict == _kernel.EVENTS_OVERFLOW:
                self._grow_events(int(self._nev.max()))
                verdict = self._run(phases, block, prev, start, n_rows, last_row, first_index, bound, work)
        else:
            self._scan_source(rows, start, prev, work)
            verdict = None
        if not (fused and verdict in (_kernel.ACCEPTED, _kernel.UNFINISHED)):     # checked here, then counted
            peak = self._block_peak(prev, start)
            if check is not None:
                check(peak)
            if not math.isfinite(peak):
                s, c = np.argwhere(~np.isfinite(np.asarray(values())))[0]
                raise ValueError(f"block: NaN or Inf at sample {s}, channel {c}")
            if limit is not None:
                limit()
            verdict = self._run(_kernel.COUNT, block, prev, start, n_rows, last_row, first_index, bound, work)
        while verdict == _kernel.UNFINISHED:
            self._make_room()
            verdict = self._run(_kernel.COUNT, block, prev, False, n_rows, last_row, first_index, math.inf, work)

    def _run(self, phases, block, prev, start, n_rows, last_row, first_index, bound, work):
        """``_kernel.count_block`` of ``phases`` on the pool's threads; returns its verdict."""
        args = (np.zeros(_kernel.SHARED_COUNTERS, dtype=np.int64), block, prev, start, n_rows, last_row,
                first_index, bound, self._bounds, self._ev_at, self._ev_val, self._nev, self._peak, self._q,
                self._clo_n, self._dscr, self._pool_v, self._pool_i, self._offset, self._cap, self._plen,
                self._top_v, self._top_i, self._dirn, self._v, self._Y, self._start_i, self._counted, self._maxrng,
                self._half_at_start, self._keep, self.record_cycles, self._clo_ch, self._clo_r, self._clo_m,
                self._clo_w, self._clo_s, self._clo_i, self._damage_here, self._m, self._dsum, self._dcomp)

        def job(slot, board, generation):
            return _kernel.count_block(phases, slot, board, generation, *args)
        return self._pool.run_shared(job, work)

    def _scan_source(self, source, start, prev, work):
        """A stress source's scan of every shard (its rows from ``start``), on the pool's threads."""
        def scan(k):
            c0, c1 = self._shards[k]
            self._nev[k] = source.scan(int(start), c0, c1, prev, self._dirn, self._dscr, self._ev_at[k],
                                       self._ev_val[k], self._last_row, self._peak[k:k + 1])
        shards = list(range(len(self._shards)))
        while shards:        # those whose events did not fit are scanned again with more room
            self._pool.run(scan, shards, work)
            shards = [k for k in shards if self._nev[k] > self._ev_at.shape[1]]
            if shards:
                self._grow_events(int(self._nev.max()))
        self._q[:] = 0

    def _block_peak(self, prev, start):
        """The largest |value| of the scanned block (row 0 ``prev`` too when ``start``), NaN if
        it holds a NaN or an infinity."""
        if (self._nev < 0).any():
            return math.nan
        peak = float(self._peak.max())
        if start:       # row 0 is not scanned: it is ``prev``
            peak = max(peak, float(np.abs(prev).max())) if np.isfinite(prev).all() else math.nan
        return peak

    def _make_room(self):
        """After a counting pass that left work (UNFINISHED): the closed cycles left in the
        closure buffers taken (records, a subclass's use; :meth:`_take_closures`), and room
        made where a shard stopped (a channel's pool full, or its closures more than the
        buffer holds), for the pass that goes on from there."""
        for k in np.flatnonzero(self._clo_n):
            self._take_closures(_Shard(self, k), int(self._clo_n[k]))
            self._clo_n[k] = 0
        full, need = [], 0
        for k in np.flatnonzero(self._q < self._nev + np.diff(self._bounds)):
            q, nev = int(self._q[k]), int(self._nev[k])
            c = int(self._ev_at[k, q] & _kernel.CHANNEL_BITS) if q < nev else int(self._bounds[k]) + q - nev
            if q < nev and self._plen[c] >= self._cap[c]:
                full.append(c)
            need = max(need, int(self._plen[c]))
        if full:
            self._grow(np.array(full), self._plen[full] + 1)
        if need > self._clo_ch.shape[1]:
            self._allocate_closures(max(need, 2 * self._clo_ch.shape[1]))

    def _grow_events(self, need):
        """Room for ``need`` events in every shard's row of the event buffers (at least doubled;
        the events held are kept)."""
        size = max(need, 2 * self._ev_at.shape[1])
        ev_at, ev_val = np.zeros((len(self._shards), size), dtype=np.int64), np.zeros((len(self._shards), size))
        ev_at[:, :self._ev_at.shape[1]], ev_val[:, :self._ev_at.shape[1]] = self._ev_at, self._ev_val
        self._ev_at, self._ev_val = ev_at, ev_val

    def _allocate_closures(self, size):
        """Closure buffers of ``size`` rows per shard (closed cycles awaiting their damage or records)."""
        n = len(self._shards)
        self._clo_ch = np.zeros((n, size), dtype=np.int64)
        self._clo_r, self._clo_m, self._clo_w, self._clo_s = (np.zeros((n, size)) for _ in range(4))
        self._clo_i = np.zeros((n, size if self.record_cycles else 0, 2), dtype=np.int64)

    def _take_closures(self, shard, n):
        """Damage and/or records of the first ``n`` closed cycles in a shard's closure buffer."""
        if self.model is not None:
            _kernel.add_damage(shard.clo_ch, shard.clo_r, shard.clo_m, shard.clo_w, n, self._m, self._dsum,
                               self._dcomp)
        if self.record_cycles:
            rows = np.column_stack([shard.clo_r[:n], shard.clo_m[:n], shard.clo_w[:n], shard.clo_i[:n]])
            ch = shard.clo_ch[:n]
            for c in np.unique(ch):
                self._records[c].append(rows[ch == c])

    def _grow(self, channels, need):
        """Give ``channels`` room for ``need`` points (at least doubling; repacks the pool)."""
        cap = self._cap.copy()
        cap[channels] = np.maximum(2 * cap[channels], need)
        offset = np.concatenate([[0], np.cumsum(cap)[:-1]]).astype(np.int64)
        pool_v = channel_array(int(cap.sum()))
        pool_i = channel_array(int(cap.sum()) if self.record_cycles else 0, dtype=np.int64)
        channel = np.repeat(np.arange(self.n_channels), self._plen)
        within = np.arange(channel.size) - np.repeat(np.cumsum(self._plen) - self._plen, self._plen)
        new, old = offset[channel] + within, self._offset[channel] + within
        pool_v[new] = self._pool_v[old]
        if self.record_cycles:
            pool_i[new] = self._pool_i[old]
        self._cap, self._offset, self._pool_v, self._pool_i = cap, offset, pool_v, pool_i

    def _check_residue_limit(self, block):
        """Refuse (before changing anything) a block after which, or within which, a residue
        would exceed ``max_residue`` points.

        Only channels whose residue could reach the limit within this block are tried,
        sample by sample, on a copy of their state.
        """
        if not self._may_overflow(block.shape[0]):     # none can (the common case)
            return
        at_risk = np.flatnonzero(self.residue_lengths() + block.shape[0] > self.max_residue)
        trial = StreamingRainflow(at_risk.size, _half_at_start=self._half_at_start, threads=1,
                                  initial_capacity=int(self._plen[at_risk].max()) + 2)
        for j, c in enumerate(at_risk):
            n = self._plen[c]
            trial._pool_v[trial._offset[j]:trial._offset[j] + n] = self._pool_v[self._offset[c]:self._offset[c] + n]
        for k in ("plen", "top_v", "top_i", "dirn", "v", "Y", "start_i"):
            getattr(trial, "_" + k)[:] = getattr(self, "_" + k)[at_risk]
        trial._residue_bound = int(trial._plen.max())
        sub = np.ascontiguousarray(block[:, at_risk])
        for r in range(sub.shape[0]):
            trial._feed(sub[r:r + 1], self.n_samples + r)
            trial.n_samples = self.n_samples + r + 1
            over = np.flatnonzero(trial.residue_lengths() > self.max_residue)
            if over.size:
                raise ResidueOverflowError(
                    f"channel {int(at_risk[over[0]])}: rainflow residue would exceed max_residue="
                    f"{self.max_residue} turning points at sample {self.n_samples + r} (a slowly decaying "
                    f"oscillation?); block rejected, state unchanged")

    # ---------------------------------------------------------------- results
    def cycles(self, channel):
        """Closed cycles of ``channel`` as rows (range, mean, count) (needs ``record_cycles``)."""
        return self._recorded(channel)[:, :3]

    def _recorded(self, channel):
        if not self.record_cycles:
            raise ValueError("cycles: this StreamingRainflow was built with record_cycles=False")
        parts = self._records[self._channel(channel)]
        return np.vstack(parts) if parts else np.zeros((0, 5))

    def residue(self, channel):
        """Turning points of the residue of ``channel`` in order, the pending last point included."""
        c = self._channel(channel)
        if self.n_samples == 0:
            return np.zeros(0)
        return np.append(self._pool_v[self._offset[c]:self._offset[c] + self._plen[c]], self._top_v[c])

    def residue_indices(self, channel):
        """Global sample indices of the residue's turning points (needs ``record_cycles``)."""
        c = self._channel(channel)
        if not self.record_cycles:
            raise ValueError("residue_indices: sample indices are tracked only with record_cycles=True")
        if self.n_samples == 0:
            return np.zeros(0, dtype=np.int64)
        return np.append(self._pool_i[self._offset[c]:self._offset[c] + self._plen[c]], self._top_i[c])

    def _channel(self, channel):
        c = int(channel)
        if not 0 <= c < self.n_channels:
            raise ValueError(f"channel: must be in 0..{self.n_channels - 1}, got {channel}")
        return c

    def _need_model(self, what):
        if self.model is None:
            raise ValueError(f"{what}: this StreamingRainflow was built without a damage model")

    @property
    def damage(self):
        """Miner damage of the closed cycles, per channel [-]."""
        self._need_model("damage")
        return self._dsum + self._dcomp

    @property
    def damage_with_residue(self):
        """Miner damage with the open residue counted as half cycles, per channel [-]."""
        self._need_model("damage_with_residue")
        if "_residue_damage" not in self.__dict__:   # kept between calls: only the changed ends are summed
            self._residue_damage = ResidueDamage()
        return self.damage + self._residue_damage(self._pool_v, self._offset, self._plen, self._top_v, self._m)

    @property
    def cycles_counted(self):
        """Closed cycles per channel (full = 1, half = 0.5)."""
        return self._counted.copy()

    @property
    def max_range(self):
        """Largest closed-cycle or residue range per channel."""
        out = self._maxrng.copy()
        _kernel.residue_max_range(self._pool_v, self._offset, self._plen, self._top_v, out)
        return out

    def residue_lengths(self):
        """Number of residue turning points per channel (pending point included)."""
        return self._plen + (self.n_samples > 0)

    def memory_bytes(self):
        """Bytes of counting state held (all channels; record buffers excluded)."""
        arrays = (self._pool_v, self._pool_i, self._offset, self._cap, self._plen, self._top_v, self._top_i,
                  self._dirn, self._v, self._Y, self._start_i, self._dsum, self._dcomp, self._counted, self._maxrng)
        return sum(a.nbytes for a in arrays)

    def scratch_bytes(self):
        """Bytes of working memory held for pushes (directions during the scan, the event
        buffers, sized by the block with the most events so far, and the buffers of closed
        cycles awaiting their damage); not part of the state."""
        return self._dscr.nbytes + sum(a.nbytes for a in (
            self._ev_at, self._ev_val, self._clo_ch, self._clo_r, self._clo_m, self._clo_w, self._clo_s, self._clo_i))

    # ------------------------------------------------------------ persistence
    _STATE_KEYS = ("plen", "top_v", "top_i", "dirn", "v", "Y", "start_i", "dsum", "dcomp", "counted", "maxrng")

    def get_state(self):
        """The complete counting state as a dict of arrays (residues packed end to end)."""
        state = {k: getattr(self, "_" + k).copy() for k in self._STATE_KEYS}
        state.update(pool_v=self._pool_v[self._packed_index(self._plen)],
                     n_samples=np.array(self.n_samples, dtype=np.int64))
        return state

    def _packed_index(self, plen):
        """Pool positions of ``plen[c]`` points of every channel, channel after channel: the
        residues packed end to end (no loop over the channels: the whole frame has 72,448)."""
        within = np.arange(int(plen.sum())) - np.repeat(np.cumsum(plen) - plen, plen)
        return np.repeat(self._offset, plen) + within

    @classmethod
    def from_state(cls, state, model=None, max_residue=1 << 20, initial_capacity=96, threads=None):
        """Rebuild a counter from ``get_state()`` output (raises ValueError if inconsistent)."""
        try:
            plen = np.asarray(state["plen"], dtype=np.int64)
            n = plen.size
            arrays = {k: np.asarray(state[k]) for k in cls._STATE_KEYS}
            pool_v = np.asarray(state["pool_v"], dtype=np.float64)
            n_samples = int(state["n_samples"])
        except KeyError as exc:
            raise ValueError(f"state: missing entry {exc.args[0]!r}") from None
        if any(a.shape != (n,) for a in arrays.values()) or pool_v.size != plen.sum():
            raise ValueError("state: array sizes are inconsistent")
        if np.any(plen < 0) or np.any(plen >= max_residue) or not np.isin(arrays["dirn"], (-1, 0, 1)).all():
            raise ValueError("state: residue lengths or directions out of range")
        if not all(np.isfinite(a).all() for a in (arrays["top_v"], arrays["v"], pool_v)):
            raise ValueError("state: NaN or Inf among the residue's values")     # a push trusts them
        cap = max(int(initial_capacity), int(plen.max(initial=0)) + 2)
        obj = cls(n, model=model, initial_capacity=cap, max_residue=max_residue, threads=threads)
        for k in cls._STATE_KEYS:
            getattr(obj, "_" + k)[:] = arrays[k]
        obj._pool_v[obj._packed_index(plen)] = pool_v
        obj.n_samples = n_samples
        obj._residue_bound = int(plen.max(initial=0))
        return obj


class _Shard:
    """Shard k's closure buffer (row views of the counter's): the closed cycles that
    ``StreamingRainflow._take_closures`` takes."""

    def __init__(self, counter, k):
        self.clo_ch, self.clo_r, self.clo_m = counter._clo_ch[k], counter._clo_r[k], counter._clo_m[k]
        self.clo_w, self.clo_s, self.clo_i = counter._clo_w[k], counter._clo_s[k], counter._clo_i[k]


from .rainflow_combine import SegmentRainflow, combine  # noqa: E402, F401  (re-exported; builds on StreamingRainflow)
