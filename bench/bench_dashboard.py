"""Benchmark: the dashboard's own work per message and per snapshot, today's code beside the
code before issue 17's dashboard work (``git archive`` of bogie_dashboard at ``--before``,
imported beside today's as ``bogie_dashboard_<commit>``), in one run.

Workload: bench_graph's (1,000 hotspots, 10 kHz forces in blocks of 100: a 0.84 MB StressBlock
and a ForceBlock of six channels 100 times a second of signal, and a FatigueState of 1,000
hotspots). Today's dashboard takes the stress node's StressEnvelope instead of the StressBlock
(its min/max over windows of 50 samples: 2 windows per block of 100, 24 kB with the names), which
is what its "stress" column times. Each code's ``dashboard_node`` is built in this process (its web server on a free
port) and its callbacks are called directly, without DDS, on the CDR bytes of the messages:

* before: rclpy's ``deserialize_message`` (what a typed subscription does), then the callback;
* today: the callback of its ``raw=True`` subscription on the bytes.

CPU time of this thread (``time.thread_time``), best of ``--rounds`` rounds taken in turn.
Per snapshot: what the page's and scripts' JSON costs (before: built and encoded for every
``/state.json`` request and every tick; today: once per tick, the fatigue state's part once per
state). "Dashboard CPU per second of signal" puts them together for bench_graph's load
(100 stress and force blocks and ``--states-hz`` states a second, ``/state.json`` asked 20
times a second, the page's 4 ticks a second). The graph's figures with the dashboard polled
(p95 of ``/state.json``, the dashboard process's CPU per block) come from bench_graph.py.

    python bench/bench_dashboard.py              # before = d51b758 (main before the change)
    python bench/bench_dashboard.py --rounds 5 --states-hz 100
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import time

import numpy as np
from code_at import package_at

PACKAGE = "ros_ws/src/bogie_dashboard"
BEFORE = "d51b758"
HOTSPOTS, SAMPLES, CHANNELS = 1000, 100, 6
BLOCKS_PER_S, REQUESTS_PER_S, TICKS_PER_S = 100, 20, 4   # bench_graph's load at 10 kHz, blocks of 100


def load_before(commit: str):
    """bogie_dashboard's node module as it was at ``commit``, as ``bogie_dashboard_<commit>``."""
    return importlib.import_module(f"{package_at(commit, PACKAGE, 'bogie_dashboard').__name__}.dashboard_node")


def messages(n_blocks: int):
    """CDR bytes of ``n_blocks`` stress blocks, their envelopes, force blocks and fatigue states."""
    from bogie_common.hotspot_names import join_names
    from bogie_common.message_arrays import set_array
    from bogie_msgs.msg import FatigueState, ForceBlock, StressBlock, StressEnvelope
    from rclpy.serialization import serialize_message

    rng = np.random.default_rng(1)
    ids = np.arange(1001, 1001 + HOTSPOTS, dtype=np.uint32)
    points = join_names(f"z{i % 2 + 1}" for i in range(HOTSPOTS))
    labels = join_names(f"element {i}, {'upper' if i % 2 else 'lower'} fibre" for i in ids)
    stress, envelopes, forces, states = [], [], [], []
    for k in range(n_blocks):
        stamp = divmod(k * SAMPLES * 100_000, 1_000_000_000)
        block = StressBlock(run_id="bench", sequence=k, n_samples=SAMPLES, sample_period_s=1e-4,
                            points_joined=points, labels_joined=labels, measure="signed_von_mises",
                            speed_m_s=22.2, distance_m=2.22 * k)
        block.header.stamp.sec, block.header.stamp.nanosec = stamp
        set_array(block, "element_ids", ids, "I")
        set_array(block, "data_pa", rng.normal(4e7, 1.5e7, SAMPLES * HOTSPOTS), "d")
        stress.append(serialize_message(block))
        windows = np.asarray(block.data_pa).reshape(SAMPLES // 50, 50, HOTSPOTS)
        envelope = StressEnvelope(run_id="bench", sequence=k, first_sample=k * SAMPLES, sample_period_s=1e-4,
                                  window_samples=50, n_windows=SAMPLES // 50, points_joined=points,
                                  labels_joined=labels, measure="signed_von_mises")
        envelope.header.stamp.sec, envelope.header.stamp.nanosec = stamp
        set_array(envelope, "element_ids", ids, "I")
        set_array(envelope, "min_pa", windows.min(axis=1), "f")
        set_array(envelope, "max_pa", windows.max(axis=1), "f")
        envelopes.append(serialize_message(envelope))
        force = ForceBlock(run_id="bench", sequence=k, n_samples=SAMPLES, sample_period_s=1e-4,
                           channel_names=[f"channel_{c}" for c in range(CHANNELS)], speed_m_s=22.2,
                           distance_m=2.22 * k)
        force.header.stamp.sec, force.header.stamp.nanosec = stamp
        set_array(force, "data_n", rng.normal(6e4, 5e3, SAMPLES * CHANNELS), "d")
        forces.append(serialize_message(force))
        state = FatigueState(points_joined=points, labels_joined=labels, sn_curve="FAT 71",
                             mean_stress_model="Goodman", critical_damage=1.0, critical_index=k % HOTSPOTS,
                             elapsed_s=0.01 * k, distance_m=2.22 * k, last_sequence=k, blocks_accepted=k + 1)
        state.header.stamp.sec, state.header.stamp.nanosec = stamp
        set_array(state, "element_ids", ids, "I")
        for field in ("damage_closed", "damage_with_residue", "cycles_counted", "max_range_pa",
                      "damage_rate_per_km", "damage_rate_per_hour", "remaining_life_km", "remaining_life_hours"):
            set_array(state, field, rng.random(HOTSPOTS) * 1e-3, "d")
        states.append(serialize_message(state))
    return stress, envelopes, forces, states


class Code:
    """One code's dashboard node and how a message reaches its callbacks."""

    def __init__(self, label: str, module, context, raw: bool):
        from rclpy.parameter import Parameter

        self.label, self.raw = label, raw
        self.node = module.DashboardNode(context=context, parameter_overrides=[Parameter("port", value=0)])
        self.state = self.node._state

    def deliver(self, kind: str, data: bytes) -> None:
        from bogie_msgs.msg import FatigueState, ForceBlock, StressBlock
        from rclpy.serialization import deserialize_message

        if self.raw and kind == "fatigue" and hasattr(self.node, "_fatigue_summary"):
            self.node._on_fatigue("", data)   # the bytes kept, read when a snapshot needs the newest
            return
        if self.raw:
            callback = {"stress": self.node._on_stress, "forces": self.node._on_forces,
                        "fatigue": self.node._on_fatigue}[kind]
            self.node._on_raw("", kind, callback, data)
            return
        message_type = {"stress": StressBlock, "forces": ForceBlock, "fatigue": FatigueState}[kind]
        getattr(self.node, f"_on_{kind}")("", deserialize_message(data, message_type))

    def snapshot_text(self) -> str:
        if self.raw:
            return self.state.snapshot_json()
        from importlib import import_module
        server = import_module(type(self.node).__module__.rsplit(".", 1)[0] + ".server")
        return server.encode_snapshot(self.state.snapshot())


def cpu_per_call(calls, rounds: int) -> float:
    """Best over ``rounds`` of the mean CPU time of this thread per call of ``calls``."""
    best = np.inf
    for _ in range(rounds):
        t = time.thread_time()
        for call in calls:
            call()
        best = min(best, (time.thread_time() - t) / len(calls))
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--before", default=BEFORE, help=f"commit of the code before (default {BEFORE})")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--blocks", type=int, default=40, help="messages of each kind per round")
    parser.add_argument("--states-hz", type=float, default=100.0,
                        help="fatigue states a second in the per-second figure (bench_graph's default 100)")
    args = parser.parse_args(argv)
    import rclpy
    from rclpy.context import Context

    before_module = load_before(args.before)
    today_module = importlib.import_module("bogie_dashboard.dashboard_node")
    stress, envelopes, forces, states = messages(args.blocks)
    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ.get("BENCH_DOMAIN_ID", 171)))
    codes = [Code(f"before ({args.before})", before_module, context, raw=False),
             Code("today", today_module, context, raw=True)]
    try:
        taken = {codes[0].label: stress, codes[1].label: envelopes}   # what each subscribes to
        for code in codes:      # first state and blocks: set-up (trace buffers, decoders), untimed
            code.deliver("fatigue", states[0])
            code.deliver("stress", taken[code.label][0])
            code.deliver("forces", forces[0])
            code.snapshot_text()
        rows = {}
        for code in codes:
            block_s = cpu_per_call([lambda d=d, c=code: c.deliver("stress", d) for d in taken[code.label]],
                                   args.rounds)
            force_s = cpu_per_call([lambda d=d, c=code: c.deliver("forces", d) for d in forces], args.rounds)
            state_s = cpu_per_call([lambda d=d, c=code: c.deliver("fatigue", d) for d in states], args.rounds)
            same_s = cpu_per_call([code.snapshot_text] * 10, args.rounds)

            def after_a_state(c=code, d=states[1]):
                c.deliver("fatigue", d)
                c.snapshot_text()
            fresh_s = cpu_per_call([after_a_state] * 10, args.rounds) - state_s
            size = len(code.snapshot_text())
            rows[code.label] = (block_s, force_s, state_s, same_s, fresh_s, size)
    finally:
        for code in codes:
            code.node.destroy_node()
        rclpy.try_shutdown(context=context)

    print(f"bench_dashboard: {HOTSPOTS:,} hotspots, stress blocks of {SAMPLES} samples "
          f"({len(stress[0]) / 1e6:.2f} MB; today their envelope, {len(envelopes[0]) / 1e3:.0f} kB), "
          f"force blocks of {CHANNELS} channels, fatigue states of {HOTSPOTS:,} "
          f"hotspots ({len(states[0]) / 1e3:.0f} kB); load average {os.getloadavg()[0]:.2f}; CPU ms of this "
          f"thread, best of {args.rounds} rounds")
    print(f"{'code':<22} {'stress blk':>10} {'force blk':>10} {'state':>8} {'snapshot':>9} {'new state':>10} "
          f"{'JSON kB':>8} {'per s of signal':>16}")
    per_s = {}
    for label, (block_s, force_s, state_s, same_s, fresh_s, size) in rows.items():
        today = label == "today"
        # Snapshots a second: before, one per request and one per tick; today one per tick, each
        # after a new state when states come at least as often as ticks.
        n_snapshots = TICKS_PER_S if today else REQUESTS_PER_S + TICKS_PER_S
        snapshot_s = fresh_s if args.states_hz >= n_snapshots or not today else same_s
        per_s[label] = (BLOCKS_PER_S * (block_s + force_s) + args.states_hz * state_s + n_snapshots * snapshot_s)
        print(f"{label:<22} {block_s * 1e3:>10.3f} {force_s * 1e3:>10.3f} {state_s * 1e3:>8.3f} {same_s * 1e3:>9.2f} "
              f"{fresh_s * 1e3:>10.2f} {size / 1e3:>8.0f} {per_s[label] * 1e3:>13.1f} ms")
    before_label = next(iter(rows))
    b, t = rows[before_label], rows["today"]
    print(f"today vs before: stress block {b[0] / t[0]:.1f}x less CPU, fatigue state {b[2] / t[2]:.1f}x, "
          f"snapshot after a new state {b[4] / t[4]:.1f}x; dashboard CPU per second of signal "
          f"{per_s[before_label] / per_s['today']:.1f}x less")
    print(f"  (per s of signal: {BLOCKS_PER_S} stress + force blocks, {args.states_hz:g} states, snapshots: before "
          f"{REQUESTS_PER_S} /state.json requests + {TICKS_PER_S} ticks, today {TICKS_PER_S} ticks; 'snapshot' = "
          f"the JSON with the fatigue state unchanged, 'new state' = after one)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
