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
(a kernel that checks a block, then one that changes state), in one hand-over per worker:
the threads take the shards of a phase one at a time (``phase_shards`` gives several per
thread for wide channel sets), so a late or descheduled thread holds back one shard, not a
share; a thread that waits for the others polls without the GIL for SPIN_SECONDS before it
sleeps (waking a sleeping thread's idle virtual CPU is the slow part of a hand-over on a VM).
``channel_array`` gives per-channel arrays that start at a cache line, so shards whose
bounds are multiples of ``ALIGN_CHANNELS`` never write the same line (false sharing).
"""
from __future__ import annotations

import os
import platform
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Sequence

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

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
#: ``ChannelPool.phase_shards``: shards per thread (taken one at a time by whichever thread is
#: free) and their least width in channels: a shard costs two kernel calls of Python (~20 us),
#: and 1,024 channels is a tile of the rainflow scan (2,000 hotspots: one shard per thread).
SHARDS_PER_THREAD = 4
MIN_SHARD_CHANNELS = 1024
#: A thread of ``run_phases`` that waits for the others polls, without the GIL, this long
#: before it sleeps: a sleeping thread's core goes idle, and on a virtual machine waking an
#: idle virtual CPU costs tens to hundreds of microseconds (the host schedules it again). It
#: polls in SPIN_ROUNDS rounds with a ``sched_yield`` after each, so that on a busy machine a
#: thread waiting for this core (the one it waits for, say) gets it.
SPIN_SECONDS = 100e-6
SPIN_ROUNDS = 10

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


@intrinsic
def _load_acquire(typingctx, array, index):
    """``array[index]`` (int64) read by an atomic load (acquire): a loop that polls it reads
    memory every time (a plain load may be hoisted out of the loop by the compiler)."""
    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        return builder.load_atomic(builder.gep(data, [args[1]]), "acquire", 8)
    return types.int64(array, types.intp), codegen


_PAUSE = {"x86_64": "llvm.x86.sse2.pause", "AMD64": "llvm.x86.sse2.pause"}.get(platform.machine())


@intrinsic
def _pause(typingctx):
    """The CPU's spin-wait hint (x86 ``pause``: lets the core's other thread run and spares the
    memory pipeline); nothing elsewhere."""
    def codegen(context, builder, signature, args):
        if _PAUSE:
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), []), _PAUSE)
            builder.call(fn, [])
        return context.get_dummy_value()
    return types.void(), codegen


@njit(cache=True, nogil=True)
def _spin_until(signal, index, target, spins):
    """Whether ``signal[index] >= target`` within ``spins`` polls (GIL released)."""
    for _ in range(spins):
        if _load_acquire(signal, index) >= target:
            return True
        _pause()
    return _load_acquire(signal, index) >= target


_spins_per_second: list[float] = []


def _spin_budget() -> int:
    """Polls of ``_spin_until`` in one round, SPIN_SECONDS / SPIN_ROUNDS (measured once per
    process: a pause lasts from a few to 150 cycles, by CPU)."""
    if not _spins_per_second:
        never = np.zeros(1, dtype=np.int64)
        _spin_until(never, 0, 1, 10)
        t = time.perf_counter()
        _spin_until(never, 0, 1, 20_000)
        _spins_per_second.append(20_000 / max(time.perf_counter() - t, 1e-6))
    return max(1, int(SPIN_SECONDS / SPIN_ROUNDS * _spins_per_second[0]))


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

    def phase_shards(self, n_channels: int) -> list[tuple[int, int]]:
        """Shards for :meth:`run_phases`: with threads, up to ``SHARDS_PER_THREAD`` per thread,
        each at least ``MIN_SHARD_CHANNELS`` wide (see ``shard_bounds``); one thread, one shard.

        The threads take the shards one by one, so a thread that starts late or loses its core
        to another process holds the others back by one small shard, not by half the work."""
        if self.threads < 2:
            return shard_bounds(n_channels, 1)
        per_thread = max(1, min(SHARDS_PER_THREAD, n_channels // (self.threads * MIN_SHARD_CHANNELS)))
        return shard_bounds(n_channels, self.threads * per_thread)

    def run_phases(self, first: Callable, second: Callable, items: Sequence, work: int,
                   between: Callable = lambda: None) -> None:
        """``first(item)`` for every item, then ``between()`` in the calling thread, then
        ``second(item)`` for every item; nothing of the second phase runs if a ``first`` or
        ``between`` raised (the first error is re-raised once no call is running).

        On threads (when ``work`` gives each thread at least MIN_ITEMS_PER_THREAD), the calling
        thread and up to ``threads - 1`` workers take the items of a phase one at a time, the
        next not yet taken (:class:`_Phases`): whichever thread is free takes the next item, so
        a worker that starts late (waiting for a core) or not at all costs at most the item it
        runs, and items of unequal cost even out. One hand-over per worker and call: the
        workers wait between the phases for the calling thread's go.
        """
        threads = min(self.threads, len(items))
        if threads < 2 or work < MIN_ITEMS_PER_THREAD * threads:
            for item in items:
                first(item)
            between()
            for item in items:
                second(item)
            return
        phases = _Phases((first, second), items)
        for _ in range(threads - 1):
            _executor(self.threads - 1).submit(phases.help)
        phases.lead(between)


class _Phases:
    """One ``run_phases`` call: its items, taken one at a time by the threads in each phase.

    ``signal`` holds, per phase, the items finished (0, 1) and the go (2: 1 go, 2 cancelled),
    changed under ``gate`` and announced by ``notify_all``; a waiting thread polls it first
    (``_spin_until``, no GIL) and sleeps on ``gate`` only after SPIN_SECONDS."""

    GO, CANCELLED = 1, 2

    def __init__(self, functions: tuple[Callable, Callable], items: Sequence):
        self.functions, self.items = functions, items
        self.taken = [0, 0]      # per phase: items taken (the next to take)
        self.signal = np.zeros(3, dtype=np.int64)
        self.errors: list[BaseException] = []
        self.gate = threading.Condition()

    def _set(self, index: int, value: int) -> None:
        with self.gate:
            self.signal[index] = value
            self.gate.notify_all()

    def _wait(self, index: int, target: int) -> None:
        """Until ``signal[index] >= target``: polling (yielding the core between rounds), then
        asleep on the gate."""
        budget = _spin_budget()
        for _ in range(SPIN_ROUNDS):
            if _spin_until(self.signal, index, target, budget):
                return
            os.sched_yield()
        with self.gate:
            self.gate.wait_for(lambda: self.signal[index] >= target)

    def _serve(self, phase: int) -> None:
        """Run the items of ``phase`` no thread has taken yet, one at a time, until none is left."""
        function, n = self.functions[phase], len(self.items)
        while True:
            with self.gate:
                k = self.taken[phase]
                if k == n:
                    return
                self.taken[phase] = k + 1
            try:
                function(self.items[k])
            except BaseException as exc:   # noqa: BLE001 - the calling thread re-raises it
                with self.gate:
                    self.errors.append(exc)
            with self.gate:
                self.signal[phase] += 1
                if self.signal[phase] == n:
                    self.gate.notify_all()

    def help(self) -> None:
        """A worker's part: items of the first phase, then, after the go, of the second (a
        worker that starts after the call has finished finds nothing left to take)."""
        self._serve(0)
        self._wait(2, self.GO)
        if self.signal[2] == self.GO:
            self._serve(1)

    def lead(self, between: Callable) -> None:
        """The calling thread's part: items of the first phase, the wait for the others' last,
        ``between()``, the go, items of the second phase and the wait for its last."""
        n = len(self.items)
        try:
            self._serve(0)
            self._wait(0, n)
            if not self.errors:
                between()
        except BaseException as exc:   # noqa: BLE001
            self.errors.append(exc)
        go = not self.errors
        self._set(2, self.GO if go else self.CANCELLED)
        if go:
            self._serve(1)
            self._wait(1, n)
        if self.errors:
            raise self.errors[0]
