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
``run_shared`` runs a compiled job in the calling thread and on a crew of worker threads at
once, each thread's part one call that holds no GIL: the job shares its items out itself
(``claim`` an item, ``wait_for`` the others' items: a kernel that checks a block on every
shard, then one that changes state), so a late or descheduled thread holds back at most the
item it runs (``phase_shards`` gives several per thread for wide channel sets), and no
Python runs between the phases. A worker polls for the next job without the GIL for
CREW_SPIN_SECONDS before it sleeps (waking a sleeping thread's idle virtual CPU is the slow
part of a hand-over on a VM).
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
#: free) and their least width in channels: a thread's last shard is what the others may wait
#: for at the end of a pass, so shards are small (2,000 hotspots on 2 threads: 6 shards, ~40 us
#: of a pass each at blocks of 100), but a shard is a rainflow scan's tile, whose rows cost a
#: little more when narrow.
SHARDS_PER_THREAD = 4
MIN_SHARD_CHANNELS = 256
#: A worker of ``ChannelPool.run_shared`` polls for the next job, without the GIL, this long
#: after one before it sleeps until posted: a sleeping thread's core goes idle, and on a
#: virtual machine waking an idle virtual CPU costs tens to hundreds of microseconds (the
#: host schedules it again). Pushes of blocks of 100-200 samples come every 10-20 ms in the
#: live graph (0.5-1 % of a core polled) and back to back in a batch run. Polls yield the core
#: now and then (``sched_yield``), so that on a busy machine a thread waiting for it gets it.
CREW_SPIN_SECONDS = 100e-6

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


@intrinsic
def _fetch_add(typingctx, array, index, value):
    """``array[index] += value`` (int64) as one atomic step; returns the value before."""
    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        return builder.atomic_rmw("add", builder.gep(data, [args[1]]), args[2], "seq_cst")
    return types.int64(array, types.intp, types.int64), codegen


@intrinsic
def _store_release(typingctx, array, index, value):
    """``array[index] = value`` (int64) by an atomic store (release): what this thread wrote
    before is visible to a thread that reads the value with ``_load_acquire``."""
    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        builder.store_atomic(args[2], builder.gep(data, [args[1]]), "release", 8)
        return context.get_dummy_value()
    return types.void(array, types.intp, types.int64), codegen


def _libc(builder, name, values):
    """Call the C library's ``int name(int, ...)`` for its effect (resolved by name when the
    compiled code is loaded, so that numba's on-disk cache keeps it)."""
    i32 = ir.IntType(32)
    fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i32, [i32] * len(values)), name)
    builder.call(fn, [builder.trunc(v, i32) for v in values])


@intrinsic
def _sched_yield(typingctx):
    """``sched_yield()``: another thread waiting for this core runs first."""
    def codegen(context, builder, signature, args):
        _libc(builder, "sched_yield", [])
        return context.get_dummy_value()
    return types.void(), codegen


@intrinsic
def _usleep(typingctx, microseconds):
    """``usleep(microseconds)``."""
    def codegen(context, builder, signature, args):
        _libc(builder, "usleep", args)
        return context.get_dummy_value()
    return types.void(types.int64), codegen


#: ``wait_for`` yields the core every YIELD_POLLS polls, and after SLEEP_POLLS polls sleeps
#: SLEEP_US at a time (a thread it waits for that lost its core gets it back).
YIELD_POLLS = 64
SLEEP_POLLS = 1 << 16
SLEEP_US = 50


@njit(cache=True, nogil=True)
def _spin_until(signal, index, target, spins):
    """Whether ``signal[index] >= target`` within ``spins`` polls (GIL released; the core is
    yielded every YIELD_POLLS polls)."""
    for k in range(spins):
        if _load_acquire(signal, index) >= target:
            return True
        _pause()
        if k % YIELD_POLLS == YIELD_POLLS - 1:
            _sched_yield()
    return _load_acquire(signal, index) >= target


@njit(cache=True, nogil=True, error_model="numpy")
def claim(counter, index):
    """The next item of a job shared out by threads: ``counter[index]`` before it is raised
    by one (atomically: each item goes to exactly one thread)."""
    return _fetch_add(counter, index, 1)


@njit(cache=True, nogil=True, error_model="numpy")
def wait_for(counter, index, target):
    """Until ``counter[index] >= target`` (items finished by other threads): polls, yielding
    the core now and then, and sleeps SLEEP_US at a time after SLEEP_POLLS polls."""
    k = 0
    while _load_acquire(counter, index) < target:
        _pause()
        k += 1
        if k >= SLEEP_POLLS:
            _usleep(SLEEP_US)
        elif k % YIELD_POLLS == 0:
            _sched_yield()


_spins_per_second: list[float] = []
_NO_BOARD = np.zeros(1, dtype=np.int64)     # the board of a job run without a crew


def _spin_budget(seconds: float) -> int:
    """Polls of ``_spin_until`` in ``seconds`` (measured once per process: a pause lasts from a
    few to 150 cycles, by CPU)."""
    if not _spins_per_second:
        never = np.zeros(1, dtype=np.int64)
        _spin_until(never, 0, 1, 10)
        t = time.perf_counter()
        _spin_until(never, 0, 1, 20_000)
        _spins_per_second.append(20_000 / max(time.perf_counter() - t, 1e-6))
    return max(1, int(seconds * _spins_per_second[0]))


class _Crew:
    """Worker threads that join compiled jobs of the calling thread (``ChannelPool.run_shared``).

    A worker runs ``job(slot, board, generation)`` for each job posted, then polls ``board[0]``
    without the GIL for CREW_SPIN_SECONDS (yielding the core now and then), where the job's
    compiled code publishes its generation as it starts, and after that sleeps until the next
    post. A job shares its work out by itself (``claim``): the caller's thread does all of it
    if no worker comes, so a worker that is late, busy or asleep costs nothing but its help.
    One job at a time (``lock``)."""

    def __init__(self, workers: int):
        self.board = np.zeros(CACHE_LINE_BYTES // 8, dtype=np.int64)   # [0]: the generation running
        self.generation = 0
        self.job: Callable | None = None
        self.lock = threading.Lock()
        self.posted = threading.Condition()
        self.sleeping = 0
        self.errors: list[BaseException] = []
        for slot in range(1, workers + 1):
            threading.Thread(target=self._work, args=(slot,), name=f"bogie-crew-{slot}", daemon=True).start()

    def post(self, job: Callable) -> int:
        """Make ``job`` the one the workers run next; returns its generation."""
        with self.posted:
            self.generation += 1
            self.job = job
            if self.sleeping:
                self.posted.notify_all()
            return self.generation

    def _work(self, slot: int) -> None:
        done, spins = 0, _spin_budget(CREW_SPIN_SECONDS)
        while True:
            if not _spin_until(self.board, 0, done + 1, spins):
                with self.posted:
                    self.sleeping += 1
                    self.posted.wait_for(lambda: self.generation > done)
                    self.sleeping -= 1
            with self.posted:
                job, done = self.job, self.generation
            try:
                job(slot, self.board, done)
            except BaseException as exc:   # noqa: BLE001 - the caller's thread does the work without it
                self.errors.append(exc)


_crews: dict[int, _Crew] = {}


def _crew(workers: int) -> _Crew:
    with _executors_lock:
        if workers not in _crews:
            _crews[workers] = _Crew(workers)
        return _crews[workers]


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

    def run_shared(self, job: Callable, work: int):
        """``job(0, board, generation)`` in the calling thread, joined by up to ``threads - 1``
        workers running ``job(slot, board, generation)`` (slots 1, 2, ...) when ``work``
        (channel-samples) gives each thread at least MIN_ITEMS_PER_THREAD; returns what the
        calling thread's call returned.

        ``job`` is compiled code (it holds no GIL) that shares its items out itself (``claim``,
        ``wait_for``), so that the calling thread's call does every item no worker took and
        returns once all are done, and that writes ``generation`` to ``board[0]`` (with
        ``_store_release``) as it starts in slot 0: a worker polling the board (it does for
        CREW_SPIN_SECONDS after a job) then joins within microseconds. A worker that comes
        after the calling thread's call returned must find nothing left to do.
        """
        if self.threads < 2 or work < MIN_ITEMS_PER_THREAD * self.threads:
            return job(0, _NO_BOARD, 0)
        crew = _crew(self.threads - 1)
        if not crew.lock.acquire(blocking=False):      # another thread's job has the crew: alone
            return job(0, _NO_BOARD, 0)
        try:
            return job(0, crew.board, crew.post(job))
        finally:
            crew.lock.release()

    def phase_shards(self, n_channels: int) -> list[tuple[int, int]]:
        """Shards for :meth:`run_shared`'s jobs: with threads, up to ``SHARDS_PER_THREAD`` per thread,
        each at least ``MIN_SHARD_CHANNELS`` wide (see ``shard_bounds``); one thread, one shard.

        The threads take the shards one by one, so a thread that starts late or loses its core
        to another process holds the others back by one small shard, not by half the work."""
        if self.threads < 2:
            return shard_bounds(n_channels, 1)
        per_thread = max(1, min(SHARDS_PER_THREAD, n_channels // (self.threads * MIN_SHARD_CHANNELS)))
        return shard_bounds(n_channels, self.threads * per_thread)
