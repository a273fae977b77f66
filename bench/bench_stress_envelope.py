"""Benchmark: what the stress envelope for screens costs the stress node, per block.

The stress node publishes beside each StressBlock the min/max envelope of its stresses
(bogie_msgs/StressEnvelope, ``bogie_stress.stress_envelope``). Per force block of bench_graph's
workload (1,000 hotspots, 10 kHz, blocks of 100 and 1,000 samples; also 2,000 hotspots), in CPU
time of this thread (``time.thread_time``, best of ``--repeats`` rounds taken in turn):

* the stress node's work without the envelope: the superposition (signed von Mises, one
  thread), the StressBlock built and serialised (what ``publish`` does before the middleware);
* the envelope's: ``BlockEnvelope.add`` (min and max over windows of 50 samples, 200 a second)
  and its StressEnvelope built and serialised;

and the bytes of each message (what a subscriber to each topic receives). The target: the
envelope costs the stress node little (a few per cent of its work per block).

    . ./env.sh && python bench/bench_stress_envelope.py [--repeats 7]
"""
from __future__ import annotations

import argparse
import os
import time

import blas_one_thread  # noqa: F401  (before numpy)
import numpy as np
from bench_stress_superposition import CHANNELS, best_times, make_table
from bogie_common.hotspot_names import join_names
from bogie_common.message_arrays import set_array

from bogie_stress.stress_envelope import BlockEnvelope

CASES = [(100, 1000), (1000, 1000), (1000, 2000)]   # (samples per block, hotspots)
PERIOD_S, RATE_HZ = 1e-4, 200.0
TARGET_SHARE = 0.05


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args(argv)
    from bogie_msgs.msg import StressBlock, StressEnvelope
    from rclpy.serialization import serialize_message

    rng = np.random.default_rng(0)
    print(f"bench_stress_envelope: load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; CPU ms of "
          f"this thread per block, best of {args.repeats}; envelope {RATE_HZ:g} windows/s of {1 / PERIOD_S:g} Hz "
          f"stress (windows of {round(1 / (RATE_HZ * PERIOD_S))} samples)")
    print(f"{'samples':>7} {'hotspots':>8} {'superpose':>9} {'StressBlk':>9} {'envelope':>8} {'Envelope':>8} "
          f"{'share':>6} {'MB block':>8} {'kB env.':>7} {'bytes':>6}  target")
    failed = False
    for n_samples, n_points in CASES:
        table = make_table(n_points, rng)
        forces = rng.normal(scale=3e4, size=(n_samples, len(CHANNELS)))
        stress = table.superpose(forces, threads=1)
        ids, names = np.arange(1, n_points + 1), join_names(f"z{i % 2 + 1}" for i in range(n_points))
        labels = join_names(f"element {i}" for i in range(n_points))
        envelope, sequence = BlockEnvelope(RATE_HZ), iter(range(10 ** 9))

        def stress_block():
            msg = StressBlock(n_samples=n_samples, sample_period_s=PERIOD_S, points_joined=names,
                              labels_joined=labels, measure="signed_von_mises")
            set_array(msg, "element_ids", ids, "I")
            set_array(msg, "data_pa", stress, "d")
            return serialize_message(msg)

        def stress_envelope():
            k = next(sequence)
            wire = b""
            for first_ns, windows in envelope.add("/dynamics_node", "run", k, k * n_samples * 100_000, PERIOD_S,
                                                  stress):
                msg = StressEnvelope(first_sample=windows.first_sample, sample_period_s=PERIOD_S,
                                     window_samples=windows.window_samples, n_windows=windows.n_windows,
                                     points_joined=names, labels_joined=labels, measure="signed_von_mises")
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(first_ns, 1_000_000_000)
                set_array(msg, "element_ids", ids, "I")
                set_array(msg, "min_pa", windows.minimum, "f")
                set_array(msg, "max_pa", windows.maximum, "f")
                wire = serialize_message(msg)
            return wire

        def envelope_only():
            k = next(sequence)
            envelope.add("/dynamics_node", "run", k, k * n_samples * 100_000, PERIOD_S, stress)

        sup, block, env, env_msg = best_times([lambda: table.superpose(forces, threads=1), stress_block,
                                               envelope_only, stress_envelope], args.repeats, time.thread_time)
        share = env_msg / (sup + block)
        ok = share <= TARGET_SHARE
        failed |= not ok
        block_bytes, env_bytes = len(stress_block()), len(stress_envelope())
        print(f"{n_samples:7d} {n_points:8d} {sup * 1e3:9.3f} {block * 1e3:9.3f} {env * 1e3:8.3f} "
              f"{env_msg * 1e3:8.3f} {share * 100:5.1f}% {block_bytes / 1e6:8.2f} {env_bytes / 1e3:7.1f} "
              f"{block_bytes / env_bytes:5.0f}x  <= {TARGET_SHARE * 100:g} %: {'met' if ok else 'NOT met'}")
    print("  superpose = signed von Mises on one thread; StressBlk = the StressBlock built and serialised; "
          "envelope = BlockEnvelope.add alone; Envelope = that and its message built and serialised; share = "
          "Envelope / (superpose + StressBlk); bytes = StressBlock / StressEnvelope (names included)")
    return 0


if __name__ == "__main__":
    import sys
    sys.exit(main())
