"""Exact combination of rainflow counts of consecutive segments of one history.

``combine(a, b)`` returns the counter of the history of ``a`` followed by the history of
``b`` (same channels, same damage model), without the samples: the same closed cycles,
cycles counted, maximum range and residue as one ``StreamingRainflow`` that saw both,
and the damage to rounding (compensated sums added in another order).  It is
associative, so months of recordings can be counted bag by bag on many machines and
reduced in any tree that keeps the time order.

Theory
------
Rainflow counting of a sequence of turning points is the four-point rule applied until
nothing changes: an inner pair B, C of four consecutive points A, B, C, D is a closed
cycle when |B - C| <= |A - B| and |B - C| <= |C - D|; it is removed and the test goes
on.  What is left, the *residue*, is irreducible: its ranges first grow, then shrink
(a diverging then a converging part).  The result, cycles and residue, does not depend
on the order in which the pairs are removed (Amzallag, Gerey, Robert & Bahuaud 1994,
"Standardization of the rainflow counting method for fatigue analysis", Int. J.
Fatigue 16 (4), 287-293; the residue and its processing: Marsh, Wignall, Thies et al.
2016, "Review and application of Rainflow residue processing techniques for accurate
fatigue damage estimation", Int. J. Fatigue 82, 757-765).  Two consequences for a
history H = H1 H2:

1. A cycle closed inside a segment is closed in the whole: its four points are still
   there, and a neighbour can only be replaced by a turning point further out (a
   segment's end that is not a turning point of the whole lies between its
   neighbours), which keeps both inequalities.  The first and last points of a
   segment are never inner points.
2. Hence count(H1 H2) = cycles(H1) + cycles(H2) + count(R1 R2), where R1, R2 are the
   segments' residues: the junction's cycles come from the joined residues only, and
   the residue of the whole is the residue of R1 R2.

ASTM E1049-85 5.4.4 (the ``StreamingRainflow`` kernel) is the same count written with a
stack (McInnes & Meehan 2008, Int. J. Fatigue 30, 547-559, prove the three-point and
four-point counts equivalent): the closure test X >= Y on the two most recent ranges
is the four-point test with the stack's invariant supplying the other inequality.  The
difference is the starting-point rule (step 5): when the range that holds the start
point S is closed, ASTM counts it as a *half* cycle at once and moves S forward.  Those
start-point half cycles are exactly the ranges of the diverging part of the residue;
the converging part is what the counter keeps (``residue()``), counted as half cycles
too at the end (step 6).  So a counter of H2 alone has counted as half cycles ranges
that in H1 H2 are not cycles at all: with H1 = (-3, -1) and H2 = (0, 5, -5), H2 alone
gives the half cycles (0, 5), (5, -5); in the whole -1 and 0 are not turning points and
the count is (-3, 5), (5, -5).  A later segment must therefore keep its *head*, the
start points that rule dropped (:class:`SegmentRainflow`), and its half cycles must be
kept apart from its full cycles.  An earlier segment needs nothing more: its head is
the head of the whole (it keeps its place at the start of the history).

``combine(a, b)``, with ``b`` a :class:`SegmentRainflow`:

* starts from a copy of ``a``'s state (residue, pending point and direction);
* feeds it ``b``'s complete residue as samples: head, residue points, pending point.
  The kernel treats them as the whole's samples would be treated: a first point that
  continues ``a``'s last excursion is no turning point, one equal to ``a``'s pending
  point extends a plateau, one that reverses is a turning point (its sample index is
  the end of ``b``'s leading plateau, the index a one-pass count gives it).  The
  junction's closures (full cycles, and start-point half cycles when ``a``'s residue
  is still diverging) are counted as in one pass;
* adds ``b``'s full cycles: their damage (compensated sum), their count, their largest
  range (and, with ``record_cycles``, the rows with indices shifted by ``a``'s samples).

The result has ``a``'s type: combining segments gives a segment (whose head is the
head of the whole), so ``combine`` is associative: a left fold, a right fold and any
balanced tree give the one-pass counter.  The largest range, the residue and the
pending point are exact; cycle counts (multiples of 0.5) are exact; damage differs
from one pass by rounding only (tested to 1e-12 relative).

Plateaus: a run of equal samples is one turning point whose index is its last sample
(``rainflow`` module conventions), the start point keeps index 0; feeding points one
sample each keeps these rules because the pending point's index is set to the last
sample of the whole and the first point of ``b`` is indexed at the end of its leading
plateau.  The head is as long as the number of start-point half cycles: it grows like
the record ranges of the history (tens of points for a stationary load) but by one
point per reversal for an exactly repeating constant amplitude (ties close with
X >= Y), so segments of such signals should be kept short.
"""
import threading

import numpy as np
from numba import njit

from . import _kernel
from .rainflow import StreamingRainflow

_HALF = 0.5
#: Held while a shard's thread appends to a SegmentRainflow's head log (shared by its shards).
_HEAD_LOG_LOCK = threading.Lock()


class SegmentRainflow(StreamingRainflow):
    """A :class:`StreamingRainflow` that also keeps what :func:`combine` needs of a segment
    that follows another: the start points dropped by the ASTM starting-point rule (the
    head of the residue, in order), the damage of those half cycles apart from the full
    cycles', the largest full-cycle range, and (with ``record_cycles``) the index of the
    end of the leading plateau.

    The head is a log of flat arrays (channel, start point and, with ``record_cycles``, its
    sample index), appended to in the order the points are dropped, so in time order per
    channel, by one compiled pass per buffer of closed cycles (the whole frame's 72,448
    channels drop ~149,000 start points in their first second: per-channel Python lists
    took a fifth of the counting's time); :meth:`head` gives it channel by channel.

    Every property (``damage``, ``damage_with_residue``, ``cycles_counted``, ``max_range``,
    ``residue``, ``cycles``) has the meaning and value of ``StreamingRainflow``'s.
    """

    _KEEP_CLOSURES = True

    def __init__(self, n_channels, record_cycles=False, model=None, initial_capacity=96, max_residue=1 << 20,
                 threads=None):
        super().__init__(n_channels, record_cycles=record_cycles, model=model, initial_capacity=initial_capacity,
                         max_residue=max_residue, threads=threads)
        n = self.n_channels
        self._set_head(np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64))
        self._hsum, self._hcomp, self._fullmax = np.zeros(n), np.zeros(n), np.zeros(n)
        self._lead_end = np.zeros(n, dtype=np.int64)

    def _set_head(self, channels, values, indices, capacity=1024):
        """The head log from its entries (each channel's in the order dropped), with room."""
        size = max(capacity, 2 * channels.size)
        self._log_ch, self._log_v = np.zeros(size, np.int64), np.zeros(size)
        self._log_i = np.zeros(size if self.record_cycles else 0, np.int64)
        self._log_n = channels.size
        self._log_ch[:channels.size], self._log_v[:channels.size] = channels, values
        if self.record_cycles:
            self._log_i[:channels.size] = indices

    def push(self, block, check=None):
        """As ``StreamingRainflow.push``; with ``record_cycles`` also tracks the leading plateau."""
        if not self.record_cycles:
            return super().push(block, check)
        block = np.ascontiguousarray(block, dtype=np.float64)
        lead = self._lead_end_after(block) if block.ndim == 2 and block.shape[0] else self._lead_end
        super().push(block, check)
        self._lead_end = lead

    def _needs_values(self, n_rows):
        """With ``record_cycles`` the leading plateau is tracked from the values."""
        return self.record_cycles or super()._needs_values(n_rows)

    def _lead_end_after(self, block):
        """Index of the last sample of each channel's leading plateau after ``block``."""
        lead = self._lead_end.copy()
        start = block[0] if self.n_samples == 0 else self._v
        flat = np.ones(self.n_channels, bool) if self.n_samples == 0 else self._dirn == _kernel.SINGLE
        moved = block != start
        ends = np.where(moved.any(axis=0), np.argmax(moved, axis=0) - 1, block.shape[0] - 1) + self.n_samples
        lead[flat] = ends[flat]
        return lead

    def _take_closures(self, shard, n):
        """Full cycles as the base class does; start-point half cycles to the head log, their
        damage to their own sum (the shards' threads touch disjoint channels of the sums; the
        log, which they share, is appended to under a lock)."""
        with _HEAD_LOG_LOCK:
            if self._log_n + n > self._log_ch.size:
                self._grow_head(self._log_n + n)
            n_full, self._log_n = _split_closures(shard.clo_ch, shard.clo_r, shard.clo_m, shard.clo_w, shard.clo_s,
                                                  shard.clo_i, n, self.record_cycles, self._fullmax, self._log_ch,
                                                  self._log_v, self._log_i, self._log_n)
        super()._take_closures(shard, n_full)
        if n_full == n:
            return
        half = slice(n_full, n)
        if self.model is not None:
            _kernel.add_damage(shard.clo_ch[half], shard.clo_r[half], shard.clo_m[half], shard.clo_w[half],
                               n - n_full, self._m, self._hsum, self._hcomp)
        if self.record_cycles:
            ch = shard.clo_ch[half]
            rows = np.column_stack([shard.clo_r[half], shard.clo_m[half], shard.clo_w[half], shard.clo_i[half]])
            for c in np.unique(ch):
                self._records[c].append(rows[ch == c])

    def _grow_head(self, need):
        """Room for ``need`` entries in the head log (at least doubling)."""
        size = max(need, 2 * self._log_ch.size)
        for name in ("_log_ch", "_log_v") + (("_log_i",) if self.record_cycles else ()):
            old = getattr(self, name)
            grown = np.zeros(size, old.dtype)
            grown[:self._log_n] = old[:self._log_n]
            setattr(self, name, grown)

    @property
    def damage(self):
        """Miner damage of the closed cycles (full and start-point half cycles), per channel [-]."""
        self._need_model("damage")
        return (self._dsum + self._dcomp) + (self._hsum + self._hcomp)

    def head(self):
        """The head channel by channel: (start points dropped per channel, their values and,
        with ``record_cycles``, their sample indices (else None), channel after channel, each
        channel's in the order dropped)."""
        channels = self._log_ch[:self._log_n]
        order = np.argsort(channels, kind="stable")
        lengths = np.bincount(channels, minlength=self.n_channels).astype(np.int64)
        return lengths, self._log_v[:self._log_n][order], \
            self._log_i[:self._log_n][order] if self.record_cycles else None

    def head_lengths(self):
        """Start points dropped so far (= start-point half cycles) per channel."""
        return np.bincount(self._log_ch[:self._log_n], minlength=self.n_channels).astype(np.int64)

    def extended_residue(self, channel):
        """The complete rainflow residue of ``channel``: head, kept residue, pending point."""
        c = self._channel(channel)
        head = self._log_v[:self._log_n][self._log_ch[:self._log_n] == c]
        return np.concatenate([head, self.residue(c)])

    # ------------------------------------------------------------ persistence
    def get_state(self):
        """``StreamingRainflow.get_state`` plus the head, its damage and the largest full range."""
        state = super().get_state()
        head_len, head_v, _ = self.head()
        state.update(head_v=head_v, head_len=head_len, hsum=self._hsum.copy(), hcomp=self._hcomp.copy(),
                     fullmax=self._fullmax.copy())
        return state

    def plain_state(self):
        """The state of the plain ``StreamingRainflow`` that saw the same history (its closed
        damage includes the start-point half cycles): what a later ``combine`` needs of a
        left operand, and what ``StreamingRainflow.from_state`` takes."""
        state = StreamingRainflow.get_state(self)
        state["dsum"], state["dcomp"] = _neumaier_add(self._dsum, self._dcomp, self._hsum, self._hcomp)
        return state

    @classmethod
    def from_state(cls, state, model=None, max_residue=1 << 20, initial_capacity=96, threads=None):
        """Rebuild a segment counter from ``get_state()`` output (raises ValueError if inconsistent)."""
        obj = super().from_state(state, model=model, max_residue=max_residue, initial_capacity=initial_capacity,
                                 threads=threads)
        try:
            head_v, head_len = np.asarray(state["head_v"], np.float64), np.asarray(state["head_len"], np.int64)
            extra = {k: np.asarray(state[k], np.float64) for k in ("hsum", "hcomp", "fullmax")}
        except KeyError as exc:
            raise ValueError(f"state: missing entry {exc.args[0]!r} (not a SegmentRainflow state)") from None
        if head_len.shape != (obj.n_channels,) or head_v.size != head_len.sum() or np.any(head_len < 0) or \
                any(a.shape != (obj.n_channels,) for a in extra.values()):
            raise ValueError("state: head arrays are inconsistent")
        obj._set_head(np.repeat(np.arange(obj.n_channels, dtype=np.int64), head_len), head_v, None)
        obj._hsum, obj._hcomp, obj._fullmax = extra["hsum"], extra["hcomp"], extra["fullmax"]
        return obj

    def __reduce__(self):
        """Pickle (Dask moves segments between processes) as the compact state, without
        the working buffers; a recording counter keeps everything."""
        if self.record_cycles:
            return _restore_attributes, (type(self), self.__dict__)
        return _restore_state, (type(self), self.get_state(), self.model, self.max_residue)


def _restore_state(cls, state, model, max_residue):
    return cls.from_state(state, model=model, max_residue=max_residue, initial_capacity=8)


def _restore_attributes(cls, attributes):
    obj = cls.__new__(cls)
    obj.__dict__.update(attributes)
    return obj


def _check_operands(a, b):
    if not isinstance(a, StreamingRainflow):
        raise TypeError(f"combine: a must be a StreamingRainflow, got {type(a).__name__}")
    if not isinstance(b, SegmentRainflow):
        raise TypeError("combine: b must be a SegmentRainflow: a plain StreamingRainflow has counted the "
                        "start-point half cycles of its segment and forgotten their points, which the whole "
                        "history counts differently (see bogie_fatigue.rainflow_combine)")
    if a.n_channels != b.n_channels:
        raise ValueError(f"combine: channel counts differ ({a.n_channels} and {b.n_channels})")
    hashes = [None if c.model is None else c.model.parameter_hash() for c in (a, b)]
    if hashes[0] != hashes[1]:
        raise ValueError("combine: the counters use different damage models")
    if not a._half_at_start:
        raise ValueError("combine: a counts a repeating history (residue='repeated'); nothing can follow it")
    if a.record_cycles and not b.record_cycles:
        raise ValueError("combine: a records cycles, b does not")


@njit(cache=True, nogil=True, error_model="numpy")
def _split_closures(clo_ch, clo_r, clo_m, clo_w, clo_s, clo_i, n, record, fullmax, log_ch, log_v, log_i, log_n):
    """Split the first ``n`` buffered closures: full cycles first, then the start-point half
    cycles, each in buffer order; each channel's largest full-cycle range raised; each half
    cycle's dropped start point (``clo_s``; with ``record`` its index) appended to the head
    log from ``log_n`` (room for ``n`` more is the caller's).  Returns (full cycles, new
    ``log_n``).  One pass when all are full (the common case), else a second that moves the
    rows (``np.maximum.at`` and boolean masks cost ~5x more per closure)."""
    n_full = 0
    for k in range(n):
        if clo_w[k] != _HALF:
            c = clo_ch[k]
            fullmax[c] = max(fullmax[c], clo_r[k])
            n_full += 1
    if n_full == n:
        return n_full, log_n
    n_half = n - n_full
    h_ch, h_r, h_m, h_w = np.empty(n_half, np.int64), np.empty(n_half), np.empty(n_half), np.empty(n_half)
    h_s, h_i = np.empty(n_half), np.empty((n_half if record else 0, 2), np.int64)
    f = h = 0
    for k in range(n):
        if clo_w[k] != _HALF:
            clo_ch[f], clo_r[f], clo_m[f], clo_w[f], clo_s[f] = clo_ch[k], clo_r[k], clo_m[k], clo_w[k], clo_s[k]
            if record:
                clo_i[f, 0], clo_i[f, 1] = clo_i[k, 0], clo_i[k, 1]
            f += 1
        else:
            h_ch[h], h_r[h], h_m[h], h_w[h], h_s[h] = clo_ch[k], clo_r[k], clo_m[k], clo_w[k], clo_s[k]
            log_ch[log_n + h], log_v[log_n + h] = clo_ch[k], clo_s[k]
            if record:
                h_i[h, 0], h_i[h, 1] = clo_i[k, 0], clo_i[k, 1]
                log_i[log_n + h] = clo_i[k, 0]
            h += 1
    clo_ch[n_full:n], clo_r[n_full:n], clo_m[n_full:n], clo_w[n_full:n], clo_s[n_full:n] = h_ch, h_r, h_m, h_w, h_s
    if record:
        clo_i[n_full:n] = h_i
    return n_full, log_n + n_half


def _neumaier_add(s, comp, s2, comp2):
    """(s, comp) + (s2, comp2), per channel, with one compensated step (see ``_kernel._neumaier``)."""
    s, comp = s.copy(), comp.copy()
    _neumaier_steps(s, comp, s2)
    return s, comp + comp2


@njit(cache=True, nogil=True, error_model="numpy")
def _neumaier_steps(s, comp, x):
    """``_kernel._neumaier`` of every channel in one compiled loop (a Python loop over the whole
    frame's 72,448 channels took 0.4 s per combine)."""
    for c in range(s.size):
        s[c], comp[c] = _kernel._neumaier(s[c], comp[c], x[c])


def _within(lengths):
    """(owner, position) of every item of consecutive runs of ``lengths`` items: the run each
    belongs to and its place in that run (vectorised: no loop over the channels)."""
    owner = np.repeat(np.arange(lengths.size), lengths)
    return owner, np.arange(owner.size) - np.repeat(np.cumsum(lengths) - lengths, lengths)


def _residue_block(b, shift):
    """``b``'s complete residues as a block (rows: points; a short channel repeats its pending
    point, a plateau that changes nothing) and, with ``record_cycles``, each row's global
    sample index in the whole history (``shift`` = samples before ``b``).

    Column c is ``b.extended_residue(c)`` then its last point repeated, built for all the
    channels at once (per channel, the whole frame's 72,448 took seconds per combine)."""
    (head_len, head_v, head_i), plen = b.head(), b._plen
    rows = int((head_len + plen).max()) + 1
    block = np.repeat(b._top_v[None, :], rows, axis=0)      # the pending point, below the rest
    channel, row = _within(head_len)
    block[row, channel] = head_v
    channel, row = _within(plen)
    block[head_len[channel] + row, channel] = b._pool_v[b._offset[channel] + row]
    if not b.record_cycles:
        return block, None
    index = np.empty((rows, b.n_channels), dtype=np.int64)
    head_end = np.cumsum(head_len)
    for c in range(b.n_channels):
        idx = np.concatenate([head_i[head_end[c] - head_len[c]:head_end[c]], b.residue_indices(c)])
        idx[0] = b._lead_end[c] if shift else 0      # b's first point: end of its leading plateau
        index[:idx.size, c], index[idx.size:, c] = idx + shift, idx[-1] + shift
    return block, index


def combine(a, b):
    """The counter of ``a``'s history followed by ``b``'s (``b`` a :class:`SegmentRainflow`).

    Same channels and damage model required.  The result has ``a``'s type and settings;
    ``a`` and ``b`` are left unchanged.  See the module docstring for why it is exact.
    """
    _check_operands(a, b)
    out = _restore_attributes(type(a), {k: _copied(v) for k, v in a.__dict__.items()})
    if b.n_samples == 0:
        return out
    shift = a.n_samples
    block, index = _residue_block(b, shift)
    segment = isinstance(out, SegmentRainflow)
    if out.record_cycles:
        record_marks = [len(parts) for parts in out._records]
        head_mark = out._log_n if segment else None
        if segment and shift:     # a leading plateau that b goes on with
            go_on = (a._dirn == _kernel.SINGLE) & (block[0] == a._v)
            out._lead_end[go_on] = shift + b._lead_end[go_on]
        elif segment:
            out._lead_end = b._lead_end.copy()
    out._feed(block, shift)
    out.n_samples = shift + b.n_samples
    if out.record_cycles:
        _map_new_indices(out, index, shift, record_marks, head_mark)
    # b's full cycles
    full_counted = b._counted - _HALF * b.head_lengths()
    out._counted += full_counted
    out._maxrng = np.maximum(out._maxrng, b._fullmax)
    if segment:
        out._fullmax = np.maximum(out._fullmax, b._fullmax)
    if out.model is not None:
        out._dsum, out._dcomp = _neumaier_add(out._dsum, out._dcomp, b._dsum, b._dcomp)
    if out.record_cycles:
        for c in range(out.n_channels):
            for part in b._records[c]:
                kept = part[part[:, 2] != _HALF].copy()
                kept[:, 3:] += shift
                if kept.shape[0]:
                    out._records[c].append(kept)
    return out


def _copied(value):
    if isinstance(value, np.ndarray):     # the shards' working memory too: no two counters share it
        return value.copy()
    if isinstance(value, list):     # of lists of arrays (records per channel)
        return [_copied(v) for v in value]
    return value


def _map_new_indices(out, index, shift, record_marks, head_mark):
    """Turn the kernel's row indices (``shift + row``) of what the fed block produced into
    the whole history's sample indices (records, head log entries from ``head_mark``,
    residue); the pending point's index is the last sample."""
    def mapped(c, k):       # c: a channel, or one per entry of k
        k = np.asarray(k, dtype=np.int64)
        rows = k - shift
        return np.where(rows >= 0, index[np.clip(rows, 0, index.shape[0] - 1), c], k)

    if head_mark is not None:
        new = slice(head_mark, out._log_n)
        out._log_i[new] = mapped(out._log_ch[new], out._log_i[new])
    for c in range(out.n_channels):
        for j in range(record_marks[c], len(out._records[c])):
            part = out._records[c][j]
            part[:, 3], part[:, 4] = mapped(c, part[:, 3]), mapped(c, part[:, 4])
        o, n = out._offset[c], out._plen[c]
        out._pool_i[o:o + n] = mapped(c, out._pool_i[o:o + n])
    moving = out._dirn != _kernel.SINGLE
    out._top_i[moving] = out.n_samples - 1
