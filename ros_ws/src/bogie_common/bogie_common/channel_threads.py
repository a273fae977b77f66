"""Channels sharded over threads, for the compiled per-channel kernels (ROS-free).

The stress superposition (bogie_stress) and the streaming rainflow counter (bogie_fatigue)
compute every channel (hotspot) from its own inputs alone, by the same floating-point
operations in the same order whatever other channels are computed with it. Splitting the
channels into contiguous ranges (*shards*) and running the ranges at once on threads (the
numba kernels release the GIL) therefore changes no bit of any result, for any number of
threads; the tests of both packages check it against the single-threaded result.

A ``ChannelPool(threads)`` splits ``n_channels`` into at most ``threads`` shards and runs
a function on every shard, one in the calling thread and the others on a process-wide pool
of worker threads (created on first use, shared by every ``ChannelPool`` of the same
size), and returns when all are done. A shard that no worker has started by the time the
calling thread is done with its own is taken back and run by the calling thread: on a
machine busy with other work (a worker waiting for a core) the call costs at most about
what one thread would, never the scheduler's delay. Small jobs (less than
``MIN_ITEMS_PER_THREAD`` channel-samples per shard) run the shards one after the other in
the calling thread: a hand-over to a worker costs tens of microseconds.
``run_phases`` runs two functions on every shard, the second once the first is done on all
(a kernel that checks a block, then one that changes state), in one hand-over per shard.
``channel_array`` gives per-channel arrays that start at a cache line, so shards whose
bounds are multiples of ``ALIGN_CHANNELS`` never write the same line (false sharing).
"""
from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Sequence

import numpy as np

#: Bytes of a cache line (x86-64 and most ARM cores).
CACHE_LINE_BYTES = 64
#: Shard bounds are multiples of this many channels (64 bytes of float64): no two threads
#: write the same cache line of a per-channel array that starts at a line (``channel_array``).
ALIGN_CHANNELS = 8
#: Channel-samples per shard below which the shards run in the calling thread, one after
#: the other (about 0.7 ms of rainflow kernel time, 1.2 ms of stress superposition, on one
#: core): a hand-over to a worker costs tens of microseconds on an idle machine, but
#: milliseconds when the cores are busy with other processes (the woken worker and the
#: caller contend for the GIL and a core), as bench_graph measured. Blocks of 100 samples
#: go to the threads from about 1,300 channels on 2 threads.
MIN_ITEMS_PER_THREAD = 1 << 16

_executors: dict[int, ThreadPoolExecutor] = {}
_executors_lock = threading.Lock()


def machine_threads() -> int:
    """The number of cores this process may run on (its CPU affinity; at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:   # not Linux
        return os.cpu_count() or 1


def resolve_threads(threads: int | None) -> int:
    """``threads`` as a count: None or 0 mean every core of ``machine_threads()``."""
    if threads is None or threads == 0:
        return machine_threads()
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 0:
        raise ValueError(f"threads: expected an integer >= 0 (0: every core), got {threads!r}")
    return threads


def shard_bounds(n_channels: int, n_shards: int) -> list[tuple[int, int]]:
    """Contiguous ranges ``(c0, c1)`` covering ``0..n_channels``: at most ``n_shards`` of
    them, of nearly equal width, inner bounds at multiples of ``ALIGN_CHANNELS``, none empty."""
    units = -(-n_channels // ALIGN_CHANNELS)
    n = max(1, min(n_shards, units))
    bounds = [min(n_channels, ALIGN_CHANNELS * (units * k // n)) for k in range(n + 1)]
    return [(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def channel_array(n_channels: int, fill=0, dtype=np.float64) -> np.ndarray:
    """A 1-D array of ``n_channels`` items of ``dtype`` (8 bytes or less) set to ``fill``,
    whose item 0 starts a cache line: numpy's allocator aligns to 16 bytes only, so the line
    at a shard bound would otherwise hold the last channels of one shard and the first of
    the next, written by two threads (the rainflow scan writes every channel's direction
    at every sample)."""
    itemsize = np.dtype(dtype).itemsize
    raw = np.empty(n_channels * itemsize + CACHE_LINE_BYTES, dtype=np.uint8)
    start = -raw.ctypes.data % CACHE_LINE_BYTES
    out = raw[start:start + n_channels * itemsize].view(dtype)
    out[:] = fill
    return out


def _executor(workers: int) -> ThreadPoolExecutor:
    with _executors_lock:
        if workers not in _executors:
            _executors[workers] = ThreadPoolExecutor(workers, thread_name_prefix="bogie-channels")
        return _executors[workers]


class ChannelPool:
    """Runs a function on the shards of a set of channels, on ``threads`` threads at once."""

    def __init__(self, threads: int | None = None):
        self.threads = resolve_threads(threads)

    def shards(self, n_channels: int) -> list[tuple[int, int]]:
        """The shards of ``n_channels`` channels (see ``shard_bounds``)."""
        return shard_bounds(n_channels, self.threads)

    def run(self, function: Callable, items: Sequence, work: int) -> list:
        """``[function(item) for item in items]``, the items at once on the pool's threads
        when ``work`` (channel-samples in all) gives each at least MIN_ITEMS_PER_THREAD;
        items not yet started by a worker when the calling thread is free are run by it.

        Returns when every call has returned; then re-raises the first item's exception,
        if any (no call is still running when the caller goes on).
        """
        if self.threads < 2 or len(items) < 2 or work < MIN_ITEMS_PER_THREAD * len(items):
            return [function(item) for item in items]
        futures = [_executor(self.threads - 1).submit(function, item) for item in items[1:]]
        results, error = [None] * len(items), None
        try:
            results[0] = function(items[0])
        except BaseException as exc:   # noqa: BLE001 - re-raised below, after the others finished
            error = exc
        for k, future in enumerate(futures, start=1):
            try:
                results[k] = function(items[k]) if future.cancel() else future.result()
            except BaseException as exc:   # noqa: BLE001
                error = error or exc
        if error is not None:
            raise error
        return results

    def run_phases(self, first: Callable, second: Callable, items: Sequence, work: int,
                   between: Callable = lambda: None) -> None:
        """``first(item)`` for every item, then ``between()`` in the calling thread, then
        ``second(item)`` for every item; nothing of the second phase runs if a ``first`` or
        ``between`` raised (the first error is re-raised once every thread is done).

        On threads (the rule of :meth:`run`), each item's two calls go to a worker in one
        hand-over, the worker waiting between them for the calling thread's go (one wake-up
        per item instead of two calls of :meth:`run`); an item no worker has started when
        the calling thread is done with its own first call is run by the calling thread.
        """
        if self.threads < 2 or len(items) < 2 or work < MIN_ITEMS_PER_THREAD * len(items):
            for item in items:
                first(item)
            between()
            for item in items:
                second(item)
            return
        gate = threading.Condition()
        state = {"firsts": 0, "go": None, "errors": []}

        def both(item):
            try:
                first(item)
            except BaseException as exc:   # noqa: BLE001 - the calling thread re-raises it
                state["errors"].append(exc)
            with gate:
                state["firsts"] += 1
                gate.notify_all()
                gate.wait_for(lambda: state["go"] is not None)
            if state["go"]:
                second(item)

        futures = [_executor(self.threads - 1).submit(both, item) for item in items[1:]]
        mine, running, error = [items[0]], [], None
        try:
            first(items[0])
        except BaseException as exc:   # noqa: BLE001
            error = exc
        for item, future in zip(items[1:], futures):
            if not future.cancel():
                running.append(future)
                continue
            mine.append(item)
            try:
                if error is None:
                    first(item)
            except BaseException as exc:   # noqa: BLE001
                error = exc
        try:
            with gate:
                gate.wait_for(lambda: state["firsts"] == len(running))
            error = error or (state["errors"][0] if state["errors"] else None)
            if error is None:
                between()
        except BaseException as exc:   # noqa: BLE001
            error = error or exc
        finally:
            with gate:
                state["go"] = error is None
                gate.notify_all()
        for item in mine if error is None else ():
            try:
                second(item)
            except BaseException as exc:   # noqa: BLE001
                error = error or exc
        for future in running:
            try:
                future.result()
            except BaseException as exc:   # noqa: BLE001
                error = error or exc
        if error is not None:
            raise error
