"""The fleet run on dask.distributed: identify bags, count each bag in one task, join the
bags of each bogie in time order by a tree of ``combine`` tasks, join that to the ledger.

The graph, per bogie with bags b1 < b2 < ... < bn in time:

    identify(bi) -> count_bag(bi)          one task per bag, anywhere on the cluster
    join(join(c1, c2), join(c3, c4)) ...   a balanced tree, left before right
    join_to_ledger(stored state, root)     on the client

plus, for the plot of damage against distance, the running joins c1, c1+c2, ... (each
one small task).  Tasks are pure functions of their inputs, so a task lost with its
worker is run again by Dask elsewhere and the result is the same.
"""
from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field

import numpy as np

from bogie_fatigue.rainflow import SegmentRainflow, StreamingRainflow, combine

from .inputs import BagIdentity, Listed, expand, identify
from .ledger import Ledger, UnitState, settings_of
from .work import BagCount, BagFailure, StressSetup, count_bag, file_digest, join


@dataclass
class FleetResult:
    """What a run did: states per bogie (all bags), errors, skipped bags, the plot's curves."""

    states: dict
    errors: list = field(default_factory=list)             # (bag, reason)
    skipped: list = field(default_factory=list)            # bags already in the ledger
    curves: dict = field(default_factory=dict)             # unit -> (km, damage of each hotspot) after each bag
    counted: dict = field(default_factory=dict)            # digest -> bags.csv row
    messages: list = field(default_factory=list)


def make_cluster(workers: int | None = None, scheduler: str | None = None):
    """A Client of ``scheduler`` (tcp://HOST:8786), or of an embedded LocalCluster with one
    single-threaded worker process per core (``workers``)."""
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler)
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=logging.ERROR)
    return Client(cluster)


def _identify(listed: Listed):
    try:
        return identify(listed)
    except (ValueError, OSError, EOFError, RuntimeError) as exc:
        return BagFailure(listed.bag, f"{type(exc).__name__}: {exc}")


def tree(client, items: list):
    """A balanced binary tree of ``join`` tasks over ``items`` (futures), order kept."""
    while len(items) > 1:
        items = [client.submit(join, items[i], items[i + 1], pure=False) if i + 1 < len(items) else items[i]
                 for i in range(0, len(items), 2)]
    return items[0]


def running(client, items: list) -> list:
    """Futures of (km, damage with residue per hotspot) after each of ``items`` in turn."""
    out, acc = [], None
    for item in items:
        acc = item if acc is None else client.submit(join, acc, item, pure=False)
        out.append(client.submit(_curve_point, acc, pure=False))
    return out


def _failure(result):
    return (result.bag, result.reason) if isinstance(result, BagFailure) else None


def _curve_point(result):
    if isinstance(result, BagFailure):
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
        if old and (old.get("model_hash"), old.get("stress_setup")) != (settings["model_hash"],
                                                                          settings["stress_setup"]):
            what = "fatigue model" if old.get("model_hash") != settings["model_hash"] else "stress table or points"
            result.messages.append(f"{ledger.dir}: the {what} differs from the ledger's: counting every given bag "
                                   f"again (a full recount; bags not given now leave the ledger)")
        elif old:
            stored, counted = ledger.states(model), ledger.counted()
    listed = expand(inputs)
    identities = client.gather(client.map(_identify, listed, pure=False))
    units: dict[str, list[BagIdentity]] = {}
    for identity in identities:
        if isinstance(identity, BagFailure):
            result.errors.append((identity.bag, identity.reason))
        elif identity.digest in counted:
            result.skipped.append(identity.bag)
        elif identity.unit in stored and identity.start_ns <= stored[identity.unit].last_start_ns:
            result.errors.append((identity.bag, f"starts before the last bag the ledger counted for "
                                                f"{identity.unit}: count everything again with --recount"))
        else:
            units.setdefault(identity.unit, []).append(identity)
    other_table = [i.bag for bags in units.values() for i in bags
                   if i.table_digest and i.table_digest != file_digest(setup.table_path)]
    if other_table:
        result.messages.append(f"bags recorded by a graph using another unit-stress table than {setup.table_path} "
                               f"(their table_digest): {len(other_table)}, counted with this one, so their damage "
                               f"differs from the live graph's (first: {other_table[0]})")
    roots, lines, failures, everything = {}, {}, {}, []
    for unit, bags in units.items():
        bags.sort(key=lambda b: (b.start_ns, b.bag))
        futures = client.map(count_bag, bags, setup=setup, monitor_prototype=monitor, pure=False)
        roots[unit] = tree(client, futures)
        failures[unit] = [client.submit(_failure, f, pure=False) for f in futures]
        everything += futures + failures[unit] + [roots[unit]]
        if curves:
            lines[unit] = running(client, futures)
            everything += lines[unit]
    if show_progress and everything:
        progress(everything)
    wait(everything)
    result.counted = dict(counted)
    result.states = dict(stored)
    for unit, root in roots.items():
        result.errors += [f for f in client.gather(failures[unit]) if f is not None]
        root = root.result()
        if isinstance(root, BagFailure):
            continue
        result.states[unit] = join_to_state(stored.get(unit), root)
        for bag in root.bags:
            result.counted[bag.digest] = {"digest": bag.digest, "unit": unit, "start_ns": bag.start_ns,
                                          "bag": bag.bag}
        if curves:
            points = [p for p in client.gather(lines[unit]) if p is not None]
            result.curves[unit] = points
    return result
