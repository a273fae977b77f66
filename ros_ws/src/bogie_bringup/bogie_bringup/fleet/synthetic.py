"""Synthetic force bags, as the recorder writes them, for the fleet's tests and benchmark.

Forces: each suspension channel's static preload plus a few sinusoids of random phase
and band-limited noise (seeded), so that every hotspot sees closed cycles and a residue;
serialized by rclpy (the bytes a live graph records) and written by ``BagWriter`` with
the identity (vehicle, bogie) in ``metadata.yaml`` and in the MCAP metadata record;
chunks closed by size (768 KiB, the default), or, with ``chunk_max_age_s``, also by age
as the live recorder closes them (its ``chunk_max_age_s`` 1.0: ~10 blocks of 100 samples
at 1 kHz, 55 kB a chunk), the age taken on the recording's own clock (the blocks' stamps).
"""
from __future__ import annotations

from array import array

import numpy as np

FORCE_CHANNELS = ("primary_front_left", "primary_rear_left", "secondary_left",
                  "primary_front_right", "primary_rear_right", "secondary_right")
PRELOAD_N = np.array([62e3, 62e3, 110e3, 62e3, 62e3, 110e3])


def forces(n_samples: int, dt_s: float, seed: int) -> np.ndarray:
    """Suspension forces [N] (n_samples, 6) in FORCE_CHANNELS order."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_samples)[:, None] * dt_s
    waves = sum(a * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi, 6))
                for a, f in ((6e3, 1.3), (3e3, 4.7), (1.5e3, 11.0)))
    noise = np.cumsum(rng.standard_normal((n_samples, 6)), axis=0)
    noise -= np.linspace(0, 1, n_samples)[:, None] * noise[-1]          # a bridge: bounded drift
    return PRELOAD_N + waves + 60.0 * noise


def write_bag(bag_dir, forces_n: np.ndarray, dt_s: float, *, block_size: int = 100, start_ns: int = 0,
              speed_m_s: float = 22.2, distance0_m: float = 0.0, frame_id: str = "leading_bogie",
              identity: dict | None = None, channel_names=FORCE_CHANNELS,
              chunk_max_age_s: float = 0.0) -> int:
    """Write ``forces_n`` as ForceBlock messages on /bogie/forces in a new bag folder;
    returns the number of blocks. ``chunk_max_age_s`` > 0: a chunk is also closed once its
    first block is that old when the next one is stamped (the recorder's timer, checked at
    every block: 10 blocks of 0.1 s a chunk at 1.0 s)."""
    from rclpy.serialization import serialize_message

    from bogie_msgs.msg import ForceBlock

    from bogie_recording import BagWriter, RecordingSettings, TopicInfo, full_message_definition

    now_ns = [start_ns]
    writer = BagWriter(str(bag_dir), RecordingSettings(custom_data=dict(identity or {}),
                                                       chunk_max_age_s=chunk_max_age_s),
                       clock=lambda: now_ns[0])
    definition = full_message_definition("bogie_msgs/msg/ForceBlock")
    writer.add_topic(TopicInfo("/bogie/forces", "bogie_msgs/msg/ForceBlock", definition, has_header=True))
    blocks = 0
    for r0 in range(0, forces_n.shape[0], block_size):
        part = forces_n[r0:r0 + block_size]
        stamp_ns = start_ns + int(round(r0 * dt_s * 1e9))
        msg = ForceBlock()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 10 ** 9)
        msg.header.frame_id = frame_id
        msg.sequence = blocks
        msg.sample_period_s = dt_s
        msg.n_samples = part.shape[0]
        msg.channel_names = list(channel_names)
        msg.data_n = array("d", np.ascontiguousarray(part, dtype=np.float64).tobytes())
        msg.speed_m_s = speed_m_s
        msg.distance_m = distance0_m + speed_m_s * r0 * dt_s
        now_ns[0] = stamp_ns
        if chunk_max_age_s:
            writer.flush_if_due()
        writer.write("/bogie/forces", serialize_message(msg), stamp_ns)
        blocks += 1
    writer.close()
    return blocks
