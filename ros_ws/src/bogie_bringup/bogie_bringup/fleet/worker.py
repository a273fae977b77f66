"""A fleet worker made ready before its first task: the :class:`FleetWorker` Dask plugin.

Registered by every fleet run (``engine.run``) on every worker of the cluster, embedded or
remote, and on each worker that joins later, before it takes a task. ``setup`` does three
things, measured on one worker process counting 60 s bags of 50 hotspots against the
serial ``bogie life`` path in one process (CPU time):

* **glibc's allocator as in a plain process.** Dask's nanny starts each worker with
  ``MALLOC_TRIM_THRESHOLD_=65536`` (``distributed.nanny.pre-spawn-environ``). Setting any
  of glibc's thresholds switches off its dynamic mmap threshold (mallopt(3)), so every
  array above 128 KiB (a 2 MB batch of stress, a decompressed chunk) is a fresh ``mmap``
  whose pages fault in zeroed, and is unmapped when freed: on a 10 kHz bag the task's
  system time went from 0.007 s to 0.29 s (69,000 page faults instead of none), 40 % of
  its CPU. :func:`allocate_like_a_plain_process` sets the thresholds the dynamic rule
  reaches (mmap 32 MiB, trim twice that): the faults are gone, and a worker keeps at most
  64 MiB of freed heap.
* **no statistical profiler.** Each worker samples every thread's stack every 10 ms, under
  the GIL the counting thread needs: 17 % of the worker's CPU (2.47 s against 2.05 s for
  the same six tasks). Its two periodic callbacks are stopped (the dashboard's task
  stream, progress and memory stay).
* **warm kernels.** The first task of a fresh process imports the packages, loads the
  unit-stress table and loads every numba kernel from the on-disk cache (about 1 s of CPU,
  more when the cache is cold); :func:`warm_up` counts a bag of a few blocks through
  exactly the task's path (``work.count_bag``) once, at start, so no task waits for it.

One thread per worker: the embedded cluster has ``threads_per_worker=1`` and
``NUMBA_NUM_THREADS=1`` (:data:`WORKER_ENV`); Dask's nanny already gives each worker
``OMP_NUM_THREADS`` / ``OPENBLAS_NUM_THREADS`` / ``MKL_NUM_THREADS`` = 1; the counting
kernels run on the task's own thread (``threads=1``). On a remote cluster start workers
with ``--nthreads 1`` (README).
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

from distributed import WorkerPlugin

from ..allocator import allocate_like_a_plain_process

#: Environment of the embedded cluster's worker processes (on top of Dask's own).
WORKER_ENV = {"NUMBA_NUM_THREADS": "1"}
#: Samples of the warm-up bag (blocks of :data:`WARM_BLOCK`): a few blocks, so that both the
#: first push and a later one run.
WARM_SAMPLES, WARM_BLOCK = 40, 10
PROFILER_CALLBACKS = ("profile", "profile-cycle")


def stop_profiler(worker) -> list[str]:
    """Stop the worker's statistical profiler (its periodic callbacks); returns their names."""
    stopped = []
    for name in PROFILER_CALLBACKS:
        callback = worker.periodic_callbacks.pop(name, None)
        if callback is not None:
            callback.stop()
            stopped.append(name)
    return stopped


def warm_up(setup, monitor_prototype) -> float:
    """Count a bag of :data:`WARM_SAMPLES` samples of synthetic forces through the task's
    path (``count_bag``: reader, the stress node's checks and superposition, the fatigue
    node's counting into a SegmentRainflow); returns the seconds it took."""
    from .inputs import BagIdentity
    from .synthetic import forces, write_bag
    from .work import BagFailure, count_bag

    started = time.perf_counter()
    dt_s = 1e-3
    with tempfile.TemporaryDirectory(prefix="bogie_fleet_warm_") as tmp:
        bag = Path(tmp) / "warm"
        write_bag(bag, forces(WARM_SAMPLES, dt_s, seed=0), dt_s, block_size=WARM_BLOCK)
        result = count_bag(BagIdentity(str(bag), "warm", "up", 0, ""), setup, monitor_prototype)
    if isinstance(result, BagFailure):
        raise RuntimeError(f"fleet worker warm-up: {result.reason}")
    return time.perf_counter() - started


class FleetWorker(WorkerPlugin):
    """The Dask worker plugin of the module docstring; ``report`` after setup: what it did.
    Idempotent: registered again under its name (``engine.prepare_workers``: one per stress
    setup and fatigue model), it is not set up again."""

    name = "bogie-fleet-worker"
    idempotent = True

    def __init__(self, setup, monitor_prototype):
        self.setup_of_stress, self.monitor_prototype = setup, monitor_prototype
        self.report: dict = {}

    def setup(self, worker):
        self.report = {"allocator": allocate_like_a_plain_process(), "profiler_stopped": stop_profiler(worker),
                       "warm_up_s": warm_up(self.setup_of_stress, self.monitor_prototype)}
        worker.bogie_fleet_report = self.report
