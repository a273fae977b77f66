"""Shards of channels and the pool that runs them."""
import threading

import pytest

from bogie_common.channel_threads import (ALIGN_CHANNELS, MIN_ITEMS_PER_THREAD, ChannelPool, machine_threads,
                                          resolve_threads, shard_bounds)


@pytest.mark.parametrize("n_channels", [1, 7, 8, 9, 17, 100, 1001, 2000])
@pytest.mark.parametrize("n_shards", [1, 2, 3, 5])
def test_shards_cover_the_channels_in_aligned_contiguous_ranges(n_channels, n_shards):
    bounds = shard_bounds(n_channels, n_shards)
    assert bounds[0][0] == 0 and bounds[-1][1] == n_channels
    assert all(a < b for a, b in bounds)
    assert all(b == c for (_, b), (c, _) in zip(bounds[:-1], bounds[1:]))
    assert all(b % ALIGN_CHANNELS == 0 for _, b in bounds[:-1])
    assert len(bounds) == min(n_shards, -(-n_channels // ALIGN_CHANNELS))
    widths = [b - a for a, b in bounds[:-1]]
    assert not widths or max(widths) - min(widths) <= ALIGN_CHANNELS


def test_thread_counts():
    assert resolve_threads(None) == resolve_threads(0) == machine_threads() >= 1
    assert resolve_threads(3) == 3
    for bad in (-1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="threads"):
            resolve_threads(bad)


def test_run_uses_other_threads_for_large_jobs_and_reraises_after_all_finished():
    pool = ChannelPool(3)
    items = pool.shards(100)
    seen = []
    big = MIN_ITEMS_PER_THREAD * len(items)
    together = threading.Barrier(3, timeout=10.0)     # passes only if the three run at once

    def meet(item):
        together.wait()
        seen.append(threading.get_ident())
        return item

    assert pool.run(meet, items, big) == items
    assert len(set(seen)) == 3
    seen.clear()
    pool.run(lambda item: seen.append(threading.get_ident()), items, big - 1)   # small: the caller's thread
    assert set(seen) == {threading.get_ident()}
    finished = []

    def fail_first(item):
        if item == items[0]:
            raise RuntimeError("first")
        threading.Event().wait(0.05)
        finished.append(item)

    with pytest.raises(RuntimeError, match="first"):
        pool.run(fail_first, items, big)
    assert sorted(finished) == sorted(items[1:])


def test_shards_no_worker_started_are_run_by_the_calling_thread():
    # Both workers of the 3-thread pool busy elsewhere: the call does not wait for them.
    from bogie_common.channel_threads import _executor

    release = threading.Event()
    blockers = [_executor(2).submit(release.wait, 10.0) for _ in range(2)]
    try:
        pool = ChannelPool(3)
        items = pool.shards(100)
        seen = []
        assert pool.run(lambda item: (seen.append(threading.get_ident()), item)[1], items,
                        MIN_ITEMS_PER_THREAD * len(items)) == items
        assert seen == [threading.get_ident()] * 3
    finally:
        release.set()
        for blocker in blockers:
            blocker.result()


@pytest.mark.parametrize("busy_workers", [0, 1, 2])
def test_run_phases_runs_every_second_call_after_every_first_and_between(busy_workers):
    # On 3 threads at once (or fewer: workers busy elsewhere hand their items back to the
    # calling thread), each item's first call, then between() once, then each second call.
    from bogie_common.channel_threads import _executor

    release = threading.Event()
    blockers = [_executor(2).submit(release.wait, 10.0) for _ in range(busy_workers)]
    try:
        pool = ChannelPool(3)
        items = pool.shards(100)
        log, lock = [], threading.Lock()
        together = threading.Barrier(3, timeout=10.0)     # no busy worker: the three run at once

        def note(what):
            def call(item=None):
                if what == "first" and not busy_workers:
                    together.wait()
                with lock:
                    log.append((what, item, threading.get_ident()))
            return call

        pool.run_phases(note("first"), note("second"), items, MIN_ITEMS_PER_THREAD * len(items), note("between"))
        kinds = [what for what, _, _ in log]
        assert kinds == ["first"] * 3 + ["between"] + ["second"] * 3
        assert sorted(item for what, item, _ in log if what == "second") == sorted(items)
        assert log[3][2] == threading.get_ident()             # between() on the calling thread
        if not busy_workers:
            assert len({t for _, _, t in log}) == 3
    finally:
        release.set()
        for blocker in blockers:
            blocker.result()


@pytest.mark.parametrize("failing", ["first of a worker's item", "first of the caller's item", "between"])
def test_run_phases_runs_no_second_call_after_an_error(failing):
    pool = ChannelPool(3)
    items = pool.shards(100)
    seconds = []

    def first(item):
        if (failing == "first of a worker's item" and item == items[2]) or \
                (failing == "first of the caller's item" and item == items[0]):
            raise RuntimeError(failing)

    def between():
        if failing == "between":
            raise RuntimeError(failing)

    with pytest.raises(RuntimeError, match=failing):
        pool.run_phases(first, seconds.append, items, MIN_ITEMS_PER_THREAD * len(items), between)
    assert seconds == []
    pool.run_phases(first if failing == "between" else lambda item: None, seconds.append, items,
                    MIN_ITEMS_PER_THREAD * len(items))       # the pool is usable after it
    assert sorted(seconds) == sorted(items)


@pytest.mark.parametrize("n_channels", [1, 13, 2000])
def test_channel_arrays_start_at_a_cache_line(n_channels):
    import numpy as np

    from bogie_common.channel_threads import CACHE_LINE_BYTES, channel_array

    for dtype, fill in ((np.float64, -1.0), (np.int64, 3)):
        arrays = [channel_array(n_channels, fill, dtype) for _ in range(5)]    # numpy alone: 16-byte aligned
        for a in arrays:
            assert a.ctypes.data % CACHE_LINE_BYTES == 0
            assert a.shape == (n_channels,) and a.dtype == dtype and np.all(a == fill)
            assert a.flags.c_contiguous and a.flags.writeable


@pytest.mark.parametrize("threads", [1, 2, 3])
@pytest.mark.parametrize("n_channels", [13, 700, 2000, 100_000])
def test_phase_shards_are_several_per_thread_and_wide(threads, n_channels):
    from bogie_common.channel_threads import MIN_SHARD_CHANNELS, SHARDS_PER_THREAD

    bounds = ChannelPool(threads).phase_shards(n_channels)
    assert bounds[0][0] == 0 and bounds[-1][1] == n_channels
    assert all(b == c for (_, b), (c, _) in zip(bounds[:-1], bounds[1:]))
    if threads == 1:
        assert bounds == [(0, n_channels)]
    elif n_channels < threads * MIN_SHARD_CHANNELS:
        assert bounds == shard_bounds(n_channels, threads)
    else:
        assert len(bounds) % threads == 0 and threads <= len(bounds) <= threads * SHARDS_PER_THREAD
        assert min(b - a for a, b in bounds) >= MIN_SHARD_CHANNELS - ALIGN_CHANNELS


def test_run_phases_a_slow_thread_holds_back_only_the_item_it_runs():
    # One of the two threads is slow in its first item (it lost its core, say): the other
    # takes every other item of the phase, and of the next phase.
    pool = ChannelPool(2)
    items = list(range(8))
    ran = {"first": [], "second": []}
    slow = []
    lock = threading.Lock()

    def note(phase):
        def call(item):
            with lock:
                first_of_its_thread = phase == "first" and not slow
                if first_of_its_thread and threading.get_ident() != caller:
                    slow.append(item)
                ran[phase].append((item, threading.get_ident()))
            if slow and slow[0] == item and phase == "first":
                threading.Event().wait(0.3)
        return call

    caller = threading.get_ident()
    pool.run_phases(note("first"), note("second"), items, MIN_ITEMS_PER_THREAD * 2)
    assert sorted(item for item, _ in ran["first"]) == items == sorted(item for item, _ in ran["second"])
    if slow:      # the worker started while items were left: it ran only the slow one
        assert [item for item, t in ran["first"] if t != caller] == slow
    else:         # the worker started after the caller had taken every item
        assert {t for _, t in ran["first"]} == {caller}


def test_spin_wait_sees_another_thread_write_and_gives_up_after_its_budget():
    import time

    import numpy as np

    from bogie_common.channel_threads import _spin_budget, _spin_until

    signal = np.zeros(1, dtype=np.int64)
    budget = _spin_budget()
    assert budget >= 1
    t = time.perf_counter()
    assert not _spin_until(signal, 0, 1, budget)       # nobody writes: it gives up
    assert time.perf_counter() - t < 0.1
    writer = threading.Timer(0.02, signal.__setitem__, (0, 3))
    writer.start()
    try:
        assert _spin_until(signal, 0, 3, 200_000 * budget)   # polls memory (not a value read once), <= 2 s
    finally:
        writer.join()


def test_run_phases_workers_that_wait_longer_than_the_spin_sleep_and_wake():
    # between() outlasts the workers' polling: they fall asleep and the go wakes them.
    pool = ChannelPool(3)
    items = pool.shards(100)
    seconds, lock = [], threading.Lock()

    def second(item):
        with lock:
            seconds.append(threading.get_ident())

    pool.run_phases(lambda item: None, second, items, MIN_ITEMS_PER_THREAD * len(items),
                    lambda: threading.Event().wait(0.05))
    assert len(seconds) == len(items)
