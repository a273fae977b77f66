"""The fleet run on dask.distributed: identify bags, count each bag in one task, join the
bags of each bogie in time order by a tree of ``combine`` tasks, join that to the ledger.

The graph, per bogie with bags b1 < b2 < ... < bn in time:

    identify_quietly(bi) -> identity(bi)                 one small task per bag, anywhere
    count_identified(identity(bi)) -> count(bi)          on the worker that holds the identity
    join_all(join_all(c1, .., c4), join_all(c5, .., c8), ...)   a tree of fan-in FAN_IN
    join_to_ledger(stored state, root)                   on the client

plus, for the plot of damage against distance, the running joins c1, c1+c2, ... (each
one small task).  A bag's count task follows its identity task on the worker that holds
the identity, without a round trip to the client, unless the ledger has the bag or it
starts before the ledger's last bag of its bogie (``work.Known``, sent with the task:
the count is then None); only identities go back to the client, and a count moves only
to its join.  Two tasks per bag and one join per FAN_IN - 1 bags (an identity and a
count in one task took four: its two items each a task, and a binary tree): fewer tasks
for the client and scheduler in this process, whose CPU the workers' cores share.  A
copy of another bag of the run is counted too (the work is wasted; such copies are rare)
and left out.  The trees are laid once every identity is known (their order needs every
start time).  A bag that fails is carried up
its tree (``work.join``), so the root of each bogie names every bag left out.  Tasks are
pure functions of their inputs, so a task lost with its worker is run again by Dask
elsewhere and the result is the same.  Every worker is made ready by the
:class:`~bogie_bringup.fleet.worker.FleetWorker` plugin before its first task.
"""
from __future__ import annotations

import logging
import os
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from bogie_fatigue.rainflow import SegmentRainflow, StreamingRainflow, combine

from .inputs import BagIdentity, expand
from .ledger import Ledger, UnitState, settings_of
from .work import (BagCount, BagFailure, Known, StressSetup, count_identified, failures_of, file_digest,
                   identify_quietly, join, join_all)
from .worker import WORKER_ENV, FleetWorker


@dataclass
class FleetResult:
    """What a run did: states per bogie (all bags), errors, skipped bags, the plot's curves."""

    states: dict
    errors: list = field(default_factory=list)             # (bag, reason)
    skipped: list = field(default_factory=list)            # bags already in the ledger
    curves: dict = field(default_factory=dict)             # unit -> (km, damage of each hotspot) after each bag
    counted: dict = field(default_factory=dict)            # digest -> bags.csv row
    messages: list = field(default_factory=list)


#: Digests of a ledger sent inline with each bag's task; more are scattered to the workers once.
KNOWN_INLINE = 256


#: Dask settings of the embedded cluster (its scheduler, nannies and workers read them at
#: start), for fewer wake-ups of every Dask server's event loop (the scheduler and client
#: in this process, each nanny, each worker), which share the cores and, in a worker, the
#: GIL with the counting:
#:
#: * no statistical profiler: each server starts a thread that samples its event loop's
#:   stack every 10 ms, and each worker two callbacks that sample its task thread (the
#:   worker plugin stops the callbacks on any cluster, ``worker.stop_profiler``);
#: * the event loop's health tick every 200 ms, not 20 (it only warns of a loop blocked
#:   for 3 s), the system monitor (psutil: CPU, memory, file descriptors, network and
#:   disk counters, for the dashboard) every 2 s, not 0.5, a worker's memory check
#:   (spill, pause, the nanny's restart at 95 %) every 0.5 s, not 0.1 (a task's memory is
#:   bounded: streamed bags), the cluster's description to the scheduler every 5 s.
#:
#: An idle one-worker cluster took 32 ms of CPU a second in this process and 21 in the
#: worker before (load 5, per-thread CPU from /proc).
EMBEDDED_CONFIG = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "200ms",
                   "distributed.admin.system-monitor.interval": "2s",
                   "distributed.worker.memory.monitor-interval": "500ms",
                   "distributed.deploy.cluster-repr-interval": "5s"}


@contextmanager
def make_cluster(workers: int | None = None, scheduler: str | None = None):
    """``with make_cluster(...) as client``: a Client of ``scheduler`` (tcp://HOST:8786), or
    of an embedded LocalCluster with one single-threaded worker process per core
    (``workers``), the cluster closed with the client (``Client(cluster)`` alone leaves a
    cluster it did not start running: its worker processes and scheduler stayed up, idle
    but heartbeating and profiling, until the process ended)."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    with dask.config.set(EMBEDDED_CONFIG):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.ERROR, env=dict(WORKER_ENV))
    with cluster, Client(cluster) as client:
        yield client


def prepare_workers(client, setup: StressSetup, monitor) -> None:
    """Register the :class:`FleetWorker` plugin of this stress setup and fatigue model on
    every worker (and every worker that joins later); a no-op when it already is."""
    name = f"{FleetWorker.name}-{setup.digest()[:16]}-{monitor.model.parameter_hash()[:16]}"
    client.register_plugin(FleetWorker(setup, monitor), name=name)


#: Results joined by one task of a bogie's tree (a whole-frame count is ~15 MB: four of them
#: and their join fit any worker).
FAN_IN = 4


def tree(client, items: list):
    """A balanced tree of ``join_all`` tasks of up to :data:`FAN_IN` ``items`` (futures) each,
    order kept."""
    while len(items) > 1:
        items = [client.submit(join_all, *items[i:i + FAN_IN], pure=False) if i + 1 < len(items) else items[i]
                 for i in range(0, len(items), FAN_IN)]
    return items[0]


def running(client, items: list) -> list:
    """Futures of (km, damage with residue per hotspot) after each of ``items`` in turn."""
    out, acc = [], None
    for item in items:
        acc = item if acc is None else client.submit(join, acc, item, pure=False)
        out.append(client.submit(_curve_point, acc, pure=False))
    return out


def _curve_point(result):
    if not isinstance(result, BagCount):
        return None
    return result.distance_m / 1e3, np.asarray(result.counter.damage_with_residue)


def to_counter(counter) -> StreamingRainflow:
    """A plain counter of the same state (what the ledger stores and joins later bags to)."""
    state = counter.plain_state() if isinstance(counter, SegmentRainflow) else counter.get_state()
    return StreamingRainflow.from_state(state, model=counter.model, max_residue=counter.max_residue, threads=1)


def join_to_state(state: UnitState | None, root: BagCount) -> UnitState:
    """A bogie's stored history followed by the newly counted bags."""
    if state is None:
        return UnitState(root.unit, to_counter(root.counter), root.distance_m, root.elapsed_s,
                         root.bags[-1].start_ns, len(root.bags))
    return UnitState(state.unit, to_counter(combine(state.counter, root.counter)),
                     state.distance_m + root.distance_m, state.elapsed_s + root.elapsed_s, root.bags[-1].start_ns,
                     state.n_bags + len(root.bags))


def run(client, inputs: list[str], setup: StressSetup, monitor, ledger: Ledger | None = None,
        recount: bool = False, show_progress: bool = False, curves: bool = True) -> FleetResult:
    """Count the bags named by ``inputs`` on ``client``'s cluster (see the module docstring)."""
    from distributed import progress, wait

    model = monitor.model
    settings = settings_of(setup, monitor)
    result = FleetResult(states={})
    stored, counted = {}, {}
    if ledger is not None and not recount:
        old = ledger.settings()
        changed = [what for key, what in (("model_hash", "fatigue model"), ("stress_setup", "stress table or points"),
                                          ("bag_digest", "kind of bag digest"))
                   if old.get(key) != settings[key]]
        if old and changed:
            result.messages.append(f"{ledger.dir}: the {changed[0]} differs from the ledger's: counting every given "
                                   f"bag again (a full recount; bags not given now leave the ledger)")
        elif old:
            stored, counted = ledger.states(model), ledger.counted()
    listed = expand(inputs)
    prepare_workers(client, setup, monitor)
    table_digest = file_digest(setup.table_path)
    order = {entry.bag: k for k, entry in enumerate(listed)}
    units: dict[str, dict[str, tuple]] = {}     # unit -> digest -> (identity, count future)
    kept: dict[str, str] = {}                   # digest -> unit of the bag counted for it
    copies: list[BagIdentity] = []
    known = Known(frozenset(counted), {unit: state.last_start_ns for unit, state in stored.items()})
    for (identity, count) in _identities(client, listed, setup, monitor, known):
        if isinstance(identity, BagFailure):
            result.errors.append((identity.bag, identity.reason))
        elif known.counted(identity):
            result.skipped.append(identity.bag)
        elif known.too_old(identity):
            result.errors.append((identity.bag, f"starts before the last bag the ledger counted for "
                                                f"{identity.unit}: count everything again with --recount"))
        elif identity.digest in kept:      # a copy of a bag of this run: the first in the input is counted
            other = units[kept[identity.digest]][identity.digest][0]
            first, duplicate = sorted((other, identity), key=lambda i: order[i.bag])
            copies.append(duplicate)
            if first is identity:
                del units[kept[identity.digest]][identity.digest]
                _count(units, kept, identity, count)
        else:
            _count(units, kept, identity, count)
    result.errors.sort(key=lambda error: order[error[0]])     # in input order, however they came back
    result.skipped.sort(key=order.get)
    for duplicate in sorted(copies, key=lambda i: order[i.bag]):
        first = units[kept[duplicate.digest]][duplicate.digest][0]
        result.skipped.append(duplicate.bag)
        result.messages.append(f"{duplicate.bag}: the same bytes as {first.bag} (digest "
                               f"{duplicate.digest[:12]}...): counted once")
    other_table = sorted((i.bag for bags in units.values() for i, _ in bags.values()
                          if i.table_digest and i.table_digest != table_digest), key=order.get)
    if other_table:
        result.messages.append(f"bags recorded by a graph using another unit-stress table than {setup.table_path} "
                               f"(their table_digest): {len(other_table)}, counted with this one, so their damage "
                               f"differs from the live graph's (first: {other_table[0]})")
    roots, lines, everything = {}, {}, []
    for unit, bags in units.items():
        ordered = sorted(bags.values(), key=lambda b: (b[0].start_ns, b[0].bag))
        futures = [future for _, future in ordered]
        roots[unit] = tree(client, futures)
        everything += futures + [roots[unit]]
        if curves:
            lines[unit] = running(client, futures)
            everything += lines[unit]
    if show_progress and everything:
        progress(everything)
    wait(everything)
    result.counted = dict(counted)
    result.states = dict(stored)
    for unit, root in roots.items():
        root = root.result()
        result.errors += [(f.bag, f.reason) for f in failures_of(root)]
        if not isinstance(root, BagCount):
            continue
        result.states[unit] = join_to_state(stored.get(unit), root)
        for bag in root.bags:
            result.counted[bag.digest] = {"digest": bag.digest, "unit": unit, "start_ns": bag.start_ns,
                                          "bag": bag.bag}
        if curves:
            points = [p for p in client.gather(lines[unit]) if p is not None]
            result.curves[unit] = points
    return result


def _identities(client, listed: list, setup: StressSetup, monitor, known: Known):
    """(identity or BagFailure, future of its count) of each listed bag, as each identity
    comes back (``work.identify_quietly``, then ``work.count_identified`` on the worker that
    holds the identity)."""
    from distributed import as_completed

    if len(known.digests) > KNOWN_INLINE:      # a big ledger's digests sent to each worker once
        known = client.scatter(known, broadcast=True, hash=False)
    identities = client.map(identify_quietly, listed, pure=False)
    counts = client.map(count_identified, identities, setup=setup, monitor_prototype=monitor, known=known, pure=False)
    count_of = {future.key: count for future, count in zip(identities, counts)}
    for future, identity in as_completed(identities, with_results=True):
        yield identity, count_of[future.key]


def _count(units: dict, kept: dict, identity: BagIdentity, count) -> None:
    """The count of a new bag (a future, on the worker that made it)."""
    units.setdefault(identity.unit, {})[identity.digest] = (identity, count)
    kept[identity.digest] = identity.unit
