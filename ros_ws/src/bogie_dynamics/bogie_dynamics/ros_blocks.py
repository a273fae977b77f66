"""Conversion of library ForceBlocks to bogie_msgs/ForceBlock (suspension forces) and
bogie_msgs/ContactForceBlock (wheel-rail contact forces), and the end of a finite run,
shared by the two source nodes (imports ROS message types; the library modules never do)."""
from __future__ import annotations

import math

import numpy as np
from bogie_msgs.msg import ContactForceBlock as ContactForceBlockMsg
from bogie_msgs.msg import ForceBlock as ForceBlockMsg
from bogie_common.message_arrays import set_array
from bogie_common.stream_integrity import BlockId
from builtin_interfaces.msg import Time

from .force_log import ForceBlock, contact_samples


# As-fast-as-possible mode of the sources: a timer tick every ASAP_TICK_S [s] publishes up
# to ASAP_BLOCKS_PER_TICK blocks (fewer while a runner's flow gate holds the source back).
# Bursts keep the rclpy executor's per-tick overhead off the hot path. Behind the gate most
# ticks find the damage path full and publish nothing (60-100 us each with the gate's check
# and a node process's counters): 2 ms made 2.5 such ticks per block of 15 ms at 3x real
# time; 5 ms still refills the gate's MAX_BLOCKS_IN_FLIGHT (8 blocks, ~40 ms of the graph's
# work) long before it runs dry. The paced replay ticks once per block instead.
ASAP_TICK_S = 5e-3
ASAP_BLOCKS_PER_TICK = 8


def stamp(t_s: float) -> Time:
    sec = math.floor(t_s)
    nanosec = int(round((t_s - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nanosec)


def to_msg(block: ForceBlock, block_id: BlockId, frame_id: str | None = None) -> ForceBlockMsg:
    """The suspension force message of ``block`` (float64, as computed) with the stream
    identity ``block_id``."""
    msg = _with_block_fields(ForceBlockMsg(), block, block_id, frame_id)
    set_array(msg, "data_n", np.asarray(block.data_n, dtype=np.float64), "d")
    return msg


def to_contact_msg(block: ForceBlock, block_id: BlockId) -> ContactForceBlockMsg:
    """The contact force message of ``block``: samples in whole newtons, float32
    (``force_log.contact_samples``)."""
    msg = _with_block_fields(ContactForceBlockMsg(), block, block_id, None)
    set_array(msg, "data_n", contact_samples(block.data_n), "f")
    return msg


def _with_block_fields(msg, block: ForceBlock, block_id: BlockId, frame_id: str | None):
    """``msg`` with every field of ``block`` but its samples."""
    msg.header.stamp = stamp(block.stamp_s)
    msg.header.frame_id = frame_id if frame_id is not None else block.frame_id
    msg.source_name, msg.run_id, msg.sequence = block_id
    msg.sample_period_s = float(block.sample_period_s)
    msg.n_samples = block.n_samples
    msg.channel_names = list(block.channel_names)
    msg.speed_m_s = float(block.speed_m_s)
    msg.distance_m = float(block.distance_m)
    return msg


def finish(node, message: str) -> None:
    """End a finite source once: ``finished`` set (``run_node`` then waits for the last
    blocks to be acknowledged and exits), its timer stopped, ``message`` logged."""
    if not node.finished:
        node.finished = True
        node.timer.cancel()
        node.get_logger().info(message)
