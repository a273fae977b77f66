"""replay_node: publishes measured suspension forces from a CSV or MCAP log on bogie/forces
(bogie_msgs/ForceBlock; relative: in the node's namespace) with their original time stamps, at
1x or faster.

Parameters (``ReplayNode.PARAMETERS``, read-only, described): file (.csv, .mcap or a rosbag2
bag folder), topic (MCAP topic to read, default /bogie/forces), channel_map (YAML mapping
source name -> channel name), rate (1.0 = as recorded, 2.0 = twice as fast, 0 = as fast as
possible), block_size (samples per message for CSV), frame_id (for CSV; MCAP keeps its own),
wait_for_subscribers (start once this many subscribers of /bogie/forces are matched). The
whole file is checked before the first block goes out, so a bad line stops the node at start
with the file and line named (and the blocks it read are replayed, not read again, while their
samples take at most KEEP_PARSED_BYTES); publish_clock (the log's time on /clock, like ``ros2 bag play
--clock``: with use_sim_time every node's stamps are then on the log's clock). A recording
cut short (no summary) is played up to its last complete chunk with a WARN that points to ``bogie bag recover``.

Stream identity: blocks of an MCAP recording keep their recorded source name, run id and
sequence, so the stress and fatigue nodes judge them by the rules of the live run (a bag
gives the damage ``bogie life`` gives; a replay restarted against a checkpoint counts
nothing twice). A CSV log is one run whose id is derived from the file's content and the
block size, sequence from 0 — replaying the same log again is the same run.
"""
from __future__ import annotations

import hashlib
import math
import sys
import time
import uuid
import warnings

import yaml
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from bogie_common import topics
from bogie_common.forwarding import forwarded
from bogie_common.node_main import run_node
from bogie_common.node_parameters import declare_parameters
from bogie_common.parameters import ParameterSpec
from bogie_common.qos import BLOCK_QOS
from bogie_common.stream_integrity import BlockId, LegacyRuns
from bogie_common.timers import steady_timer
from bogie_msgs.msg import ForceBlock as ForceBlockMsg

from .errors import DynamicsInputError
from .force_log import FORCE_TOPIC, read_blocks
from .ros_blocks import ASAP_BLOCKS_PER_TICK, ASAP_TICK_S, finish, stamp, to_msg


def parse_channel_map(text: str) -> dict:
    if not text:
        return {}
    try:
        mapping = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise DynamicsInputError(f"channel_map: invalid YAML: {exc}") from None
    if not isinstance(mapping, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in mapping.items()):
        raise DynamicsInputError(f"channel_map: expected a mapping of source name to channel name, got {text!r}")
    return mapping


def csv_run_id(path: str, block_size: int) -> str:
    """The run id of a CSV log: a UUID from its content and the block size (same log, same run)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"bogie-csv:{digest.hexdigest()}:{block_size}"))


#: The blocks read in the start's check of the whole log are kept for the replay when their
#: samples take at most this many bytes (2.3 min of six 10 kHz channels), so a short log is
#: parsed once, not twice; a longer one is read again as it is replayed. Reading a CSV log
#: block by block cost the replay 0.38 ms of CPU per block of 150 samples (numpy's C reader
#: included), eight times the building and publishing of the block.
KEEP_PARSED_BYTES = 64 * 2 ** 20


class ReplayNode(Node):
    """Publishes a log's forces block by block (see the module docstring)."""

    PARAMETERS = (
        ParameterSpec("file", "", "log to replay: .csv, .mcap or a rosbag2 bag folder (required)"),
        ParameterSpec("topic", FORCE_TOPIC, "MCAP topic to read"),
        ParameterSpec("channel_map", "", "YAML mapping: source name -> channel name"),
        ParameterSpec("rate", 1.0, "replay speed: 1 as recorded, 2 twice as fast, 0 as fast as possible",
                      0.0, 1e6),
        ParameterSpec("block_size", 100, "samples per message for CSV logs", 1, 10 ** 7),
        ParameterSpec("frame_id", "leading_bogie", "frame_id of CSV blocks (MCAP keeps its own)"),
        ParameterSpec("wait_for_subscribers", 0, "start once this many subscribers of /bogie/forces are "
                                                 "matched", 0, 1000),
        ParameterSpec("publish_clock", False, "publish the log's time on /clock (each block's first sample)"),
    )

    def __init__(self, **kwargs):
        super().__init__("replay_node", **kwargs)
        p = declare_parameters(self, self.PARAMETERS)
        self.path, self.topic, self.rate = p["file"], p["topic"], p["rate"]
        self.mapping = parse_channel_map(p["channel_map"])
        self.block_size = p["block_size"]
        self.wait_for_subscribers = p["wait_for_subscribers"]
        publish_clock = p["publish_clock"]
        if not self.path:
            raise DynamicsInputError("file: no log file given (a .csv or .mcap path)")
        # Validate the whole log first (streaming); a cut recording is reported once, here.
        kept, kept_bytes = [], 0
        with warnings.catch_warnings(record=True) as cut:
            warnings.simplefilter("always", RuntimeWarning)
            count = 0
            for block in self._blocks():
                count += 1
                if kept is not None:
                    kept_bytes += block.data_n.nbytes
                    if kept_bytes <= KEEP_PARSED_BYTES:
                        kept.append(block)
                    else:
                        kept = None
        for warning in cut:
            self.get_logger().warning(f"{warning.message} (bogie bag recover makes it whole)")
        self.get_logger().info(f"{self.path}: {count} blocks to replay")
        self.frame_csv = p["frame_id"]
        self.csv_run = csv_run_id(self.path, self.block_size) if self.path.lower().endswith(".csv") else ""
        self._ids = LegacyRuns()
        self.pub = self.create_publisher(ForceBlockMsg, topics.FORCES, BLOCK_QOS)
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, 10) if publish_clock else None
        self.blocks = iter(kept) if kept is not None else self._blocks()
        self.next_block = self._next()
        self.sequence = 0  # = blocks_published (docs/conventions.md counters)
        self.finished = self.next_block is None
        self.flow_gate = None  # see DynamicsNode.flow_gate
        self.t_log0 = self.next_block.stamp_s if self.next_block else 0.0
        self.t_wall0 = time.monotonic()
        self.timer = steady_timer(self, self._tick_period_s(), self._tick)

    def _tick_period_s(self) -> float:
        """The timer's period: paced (rate > 0), the first block's duration at that rate, so a
        block is due when its tick fires (the log's clock and the timer start together:
        :meth:`restart_clock`); as fast as possible, ASAP_TICK_S. A tick every ASAP_TICK_S
        while paced cost 40 % of the replay process's CPU on blocks of 10 ms at 1x (5 ticks of
        which 4 found nothing due, each followed by the graph runner's counters tick)."""
        block = self.next_block
        if self.rate > 0 and block is not None:
            # Whole nanoseconds (rclpy's timer period), rounded up: the ticks never run ahead of
            # the blocks' due times; each tick publishes every block that is due.
            return max(ASAP_TICK_S, math.ceil(block.n_samples * block.sample_period_s / self.rate * 1e9) / 1e9)
        return ASAP_TICK_S

    def restart_clock(self) -> None:
        """The log's time starts now with the first block (then the timer, so its ticks are
        never before a block's due time)."""
        self.t_wall0 = time.monotonic()
        self.timer.reset()

    def _blocks(self):
        return read_blocks(self.path, self.block_size, self.topic, self.mapping)

    def _next(self):
        """The next block of the replay (the cut of a recording was reported at start)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return next(self.blocks, None)

    def block_id(self, block) -> BlockId:
        """The identity a block goes out with: the recorded one, or the CSV run's."""
        if block.sequence is None:
            return BlockId(self.get_fully_qualified_name(), self.csv_run, self.sequence)
        return self._ids.block_id(block.source_name, block.run_id, block.sequence)

    blocks_published = forwarded("sequence")

    def _tick(self) -> None:
        burst = 0
        if self.sequence == 0 and self.pub.get_subscription_count() < self.wait_for_subscribers:
            self.restart_clock()  # the log's time starts with the first block sent
            return
        while self.next_block is not None:
            if self.flow_gate is not None and not self.flow_gate():
                return
            block = self.next_block
            if self.rate > 0 and (block.stamp_s - self.t_log0) / self.rate > time.monotonic() - self.t_wall0:
                return
            frame = block.frame_id or self.frame_csv
            if self.pub_clock is not None:
                self.pub_clock.publish(Clock(clock=stamp(block.stamp_s)))
            self.pub.publish(to_msg(block, self.block_id(block), frame))
            self.sequence += 1
            self.next_block = self._next()
            burst += 1
            if self.rate == 0 and burst == ASAP_BLOCKS_PER_TICK:
                break
        if self.next_block is None:
            finish(self, f"replay finished: {self.sequence} blocks")


def main(args=None) -> int:
    return run_node(ReplayNode, "replay_node", args)


if __name__ == "__main__":
    sys.exit(main())
