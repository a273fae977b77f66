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


def test_spin_wait_sees_another_thread_write_and_gives_up_after_its_budget():
    import time

    import numpy as np

    from bogie_common.channel_threads import _spin_budget, _spin_until

    signal = np.zeros(1, dtype=np.int64)
    budget = _spin_budget(10e-6)
    assert budget >= 1
    t = time.perf_counter()
    assert not _spin_until(signal, 0, 1, budget)       # nobody writes: it gives up
    assert time.perf_counter() - t < 1.0
    # The write must be seen within one call that would otherwise poll for ever (a value read
    # once would never change): the poll runs GIL-free in a thread of its own, so the test
    # waits for it with a timeout instead of trusting the calibrated polls per second (a
    # calibration preempted under load makes "2 s of polls" a fraction of that).
    seen = []
    poller = threading.Thread(target=lambda: seen.append(_spin_until(signal, 0, 3, 1 << 62)), daemon=True)
    poller.start()
    time.sleep(0.02)
    signal[0] = 3
    poller.join(timeout=30.0)
    assert seen == [True]


# A compiled job for run_shared: items claimed one at a time; item k records the slot that ran
# it; with ``hold`` slot 0's item 0 waits (10 s at most) until a worker has run an item.
from numba import njit  # noqa: E402

from bogie_common.channel_threads import _load_acquire, _store_release, _usleep, claim, wait_for  # noqa: E402


@njit(nogil=True)
def _shared_job(slot, board, generation, shared, ran, hold):
    if slot == 0:
        _store_release(board, 0, generation)
    n = ran.size
    while True:
        k = claim(shared, 0)
        if k >= n:
            break
        if k == 0 and hold and slot == 0:
            for _ in range(200_000):
                if _load_acquire(shared, 2) > 0:
                    break
                _usleep(50)
        ran[k] = slot
        if slot > 0:
            _store_release(shared, 2, 1)
        claim(shared, 1)
    if slot == 0:
        wait_for(shared, 1, n)
    return 7


def _run_shared(pool, n_items, hold, work):
    import numpy as np

    shared = np.zeros(4, dtype=np.int64)
    ran = np.full(n_items, -1, dtype=np.int64)
    out = pool.run_shared(lambda slot, board, generation: _shared_job(slot, board, generation, shared, ran, hold),
                          work)
    return out, shared, ran


@pytest.mark.parametrize("threads", [2, 3])
def test_run_shared_workers_join_the_job_and_every_item_runs_once(threads):
    pool = ChannelPool(threads)
    for _ in range(3):       # the crew's workers serve job after job (polling, or woken from sleep)
        out, shared, ran = _run_shared(pool, 16, True, MIN_ITEMS_PER_THREAD * threads)
        assert out == 7 and shared[0] >= 16 and shared[1] == 16
        assert ran.min() >= 0 and ran.max() < threads     # every item ran, on a slot of this pool
        assert (ran > 0).any()                            # a worker joined (item 0 waited for it)
        threading.Event().wait(0.01)


def test_run_shared_runs_small_jobs_and_jobs_of_a_busy_crew_in_the_calling_thread():
    from bogie_common.channel_threads import _crew

    pool = ChannelPool(2)
    out, _, ran = _run_shared(pool, 8, False, MIN_ITEMS_PER_THREAD * 2 - 1)      # small
    assert out == 7 and (ran == 0).all()
    crew = _crew(1)
    assert crew.lock.acquire()       # another thread's job holds the crew
    try:
        out, _, ran = _run_shared(pool, 8, False, MIN_ITEMS_PER_THREAD * 2)
    finally:
        crew.lock.release()
    assert out == 7 and (ran == 0).all()
    assert not crew.errors
