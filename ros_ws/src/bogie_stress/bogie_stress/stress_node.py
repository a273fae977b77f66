"""stress_node: force blocks in, hotspot stress blocks out (a thin shell over the library).

Parameters (``StressNode.PARAMETERS``, read-only): ``table_path`` (required: the
unit-stress table file, npz), ``hotspots`` ("<eid>" or "<eid>:<point>"; default every
point of the table), ``measure`` (see bogie_stress.superposition), ``threads`` (0 = every
core of the machine: threads the superposition shares the hotspots out over, the stresses
are bit-identical for any count), ``max_abs_force_n`` (plausibility bound),
``max_sequence_jump`` (see bogie_common.stream_integrity), ``envelope_rate_hz`` (windows
per second of the stress envelope; 0: none published).

Subscribes bogie_msgs/ForceBlock on /bogie/forces, publishes bogie_msgs/StressBlock on
/bogie/stress: one stress block per accepted force block (``force_stage.ForceStage``:
content first, then the block's stream identity), header / speed / distance / sample
period copied, the force block's identity (``source_name``, ``source_run_id``,
``source_sequence``) carried, its own ``run_id`` (a UUID of this start) and ``sequence``
(from 0); the hotspots' points and labels go as one newline-joined string each
(``points_joined``, ``labels_joined``). Both ways the messages are CDR bytes: the force
block taken raw (``raw=True``) and read by bogie_recording's CDR reader (numpy views of the
bytes, no rosidl message built), the stress block and the envelope written by its CDR writer
(``bogie_recording.cdr_writer``: the stress array copied once, into the message) and
published serialized; bytes that cannot be read as a ForceBlock are a refused block like any
other (ERROR on /diagnostics, counted, the node keeps running). Beside them, on /bogie/stress_envelope, the
bogie_msgs/StressEnvelope of the same stresses for screens (the dashboard): per hotspot the
min and max over windows of about 1 / ``envelope_rate_hz`` s (``stress_envelope.BlockEnvelope``:
the windows of the stream, whatever its blocks), one message per stress block that completes
a window, 1/50 of the bytes at the default 200 windows per second of 10 kHz stress. A refused
block (wrong channels, shape or period,
NaN/Inf, an implausible force, a repeat, an implausible sequence jump) and a gap are
reported on /diagnostics (ERROR / WARN) and the node keeps running. The superposition
kernel is compiled (or loaded from numba's cache) at start, before spinning
(``ForceStage.warm_up``), so the first block's callback waits for no compiler.
"""
from __future__ import annotations

import sys
import uuid

import numpy as np

from bogie_common.channel_threads import resolve_threads
from bogie_common import topics
from bogie_common.diagnostics import ERROR, WARN, Diagnostics
from bogie_common.forwarding import forwarded
from bogie_common.hotspot_names import join_names
from bogie_common.node_main import run_node
from bogie_common.node_parameters import declare_parameters
from bogie_common.parameters import ParameterSpec
from bogie_common.qos import BLOCK_QOS
from bogie_common.stream_integrity import MAX_JUMP_BLOCKS, BlockId, LegacyRuns, SequenceTracker
from bogie_msgs.msg import ForceBlock, StressBlock, StressEnvelope
from bogie_recording.cdr import CdrError, decoder_for
from bogie_recording.cdr_writer import encoder_for
from bogie_recording.message_definitions import full_message_definition
from rclpy.node import Node

from .force_blocks import MAX_ABS_FORCE_N
from .force_stage import ForceBlockRejected, ForceStage
from .stress_envelope import BlockEnvelope, warm_up as warm_up_envelope
from .superposition import MEASURES
from .unit_stress_table import UnitStressTable

# docs/conventions.md: blocks RELIABLE, KEEP_LAST 100, VOLATILE (never dropped silently).

#: The identity reported with bytes that are no ForceBlock (they have none).
UNREADABLE_BLOCK = BlockId("", "", -1)


def cdr_codec(message_type, make):
    """``make(definition, type name)`` (``decoder_for`` or ``encoder_for``) of a message type,
    from its installed definition (``bogie_msgs.msg.StressBlock`` -> ``bogie_msgs/msg/StressBlock``)."""
    name = f"{message_type.__module__.split('.')[0]}/msg/{message_type.__name__}"
    return make(full_message_definition(name), name)


class StressNode(Node):
    """Superposes each force block on the table's hotspots and publishes the stresses."""

    PARAMETERS = (
        ParameterSpec("table_path", "", "unit-stress table file (npz) to load at start (required)"),
        ParameterSpec("hotspots", [], "hotspots to compute, '<eid>' or '<eid>:<point>' (empty: every "
                                      "point of the table)", type="string_array"),
        ParameterSpec("measure", "signed_von_mises", "scalar stress measure of the columns",
                      choices=tuple(MEASURES)),
        ParameterSpec("threads", 0, "threads the superposition shares the hotspots out over (0: every core "
                                "of the machine); the stresses are bit-identical for any count", 0, 1024),
        ParameterSpec("max_abs_force_n", MAX_ABS_FORCE_N, "plausibility bound: a block with a force "
                                                          "|F| above this [N] is refused", 1.0, 1e12),
        ParameterSpec("max_sequence_jump", MAX_JUMP_BLOCKS, "a block more than this many sequence "
                                                            "numbers ahead is refused as implausible "
                                                            "(docs/conventions.md)", 1, 2 ** 62),
        ParameterSpec("envelope_rate_hz", 200.0, "windows per second of the stress envelope for screens "
                                                 "(/bogie/stress_envelope: min and max per hotspot and "
                                                 "window); 0: not published", 0.0, 1e9),
    )

    def __init__(self, **node_kwargs) -> None:
        super().__init__("stress_node", **node_kwargs)
        p = declare_parameters(self, self.PARAMETERS)
        if not p["table_path"]:
            raise ValueError("parameter table_path (the unit-stress table file) is required")
        table = UnitStressTable.load(p["table_path"])
        self.table = table.select(p["hotspots"]) if p["hotspots"] else table
        self.measure = p["measure"]
        self.threads = resolve_threads(p["threads"])
        self.stage = ForceStage(self.table, self.measure, p["max_abs_force_n"],
                                SequenceTracker(max_jump=p["max_sequence_jump"]), self.threads)
        self._ids = LegacyRuns()
        self.run_id = str(uuid.uuid4())
        # The hotspot identity of every outgoing block, built once (1,000s of entries) and
        # shared by the blocks (nothing changes a message once published); the names as one
        # joined string each (bogie_common.hotspot_names).
        self._element_ids = np.ascontiguousarray(self.table.element_ids, dtype=np.uint32)
        self._points = join_names(self.table.point_labels.tolist(), "hotspot points")
        self._labels = join_names(self.table.labels(), "hotspot labels")
        self._sequence = 0
        # Compile the kernels now, not in the first block's callback (seconds on a cold
        # machine); from numba's cache: milliseconds.
        warm_s = self.stage.warm_up()
        self._decode_forces = cdr_codec(ForceBlock, decoder_for)
        self._encode_stress = cdr_codec(StressBlock, encoder_for)
        self._encode_envelope = cdr_codec(StressEnvelope, encoder_for)
        self._stress_pub = self.create_publisher(StressBlock, topics.STRESS, BLOCK_QOS)
        self._envelope = BlockEnvelope(p["envelope_rate_hz"]) if p["envelope_rate_hz"] > 0 else None
        if self._envelope is not None:
            warm_s += warm_up_envelope()
        self._envelope_pub = None if self._envelope is None else self.create_publisher(
            StressEnvelope, topics.STRESS_ENVELOPE, BLOCK_QOS)
        self._envelope_sequence = 0
        self._report = Diagnostics(self)
        self.create_subscription(ForceBlock, topics.FORCES, self._on_forces, BLOCK_QOS, raw=True)
        self.get_logger().info(f"{self.table.n_points} hotspots from {p['table_path']}, "
                               f"channels {list(self.table.channels)}, measure {self.measure}, "
                               f"{self.threads} threads, run {self.run_id}, kernels ready in {warm_s:.2f} s")

    blocks_accepted = forwarded("stage.blocks_accepted")
    blocks_rejected = forwarded("stage.blocks_rejected")
    sequence_gaps = forwarded("stage.tracker.gaps")
    blocks_published = forwarded("_sequence")

    @property
    def blocks_received(self) -> int:
        """Force blocks received, accepted or rejected (docs/conventions.md counters)."""
        return self.blocks_accepted + self.blocks_rejected

    def _on_forces(self, block) -> None:
        """A force block: its CDR bytes (the subscription's) or a ForceBlock (or any object with
        its fields); its stress block and envelope published as CDR bytes."""
        if isinstance(block, bytes):
            try:
                block = self._decode_forces(block)
            except CdrError as error:
                self.stage.unreadable(f"block refused: {error}")
                self._diagnose(ERROR, f"rejected force block: {error}", UNREADABLE_BLOCK)
                return
        block_id = self._ids.block_id(block.source_name, block.run_id, block.sequence)
        try:
            stress, verdict = self.stage.process(block_id, block.channel_names, block.n_samples,
                                                 block.data_n, block.sample_period_s)
        except ForceBlockRejected as error:
            self._diagnose(ERROR, f"rejected force block: {error}", block_id)
            return
        if verdict.missing:
            self._diagnose(WARN, verdict.message, block_id)
        self._stress_pub.publish(self._encode_stress({
            "header": block.header, "run_id": self.run_id, "sequence": self._sequence,
            "source_name": block_id.source, "source_run_id": block_id.run_id, "source_sequence": block_id.sequence,
            "sample_period_s": block.sample_period_s, "n_samples": stress.shape[0],
            "element_ids": self._element_ids, "points_joined": self._points, "labels_joined": self._labels,
            "measure": self.measure, "data_pa": stress, "speed_m_s": block.speed_m_s,
            "distance_m": block.distance_m}))
        self._sequence += 1
        if self._envelope is not None:
            self._publish_envelope(block, block_id, stress)

    def _publish_envelope(self, block, block_id, stress) -> None:
        """The envelope windows this block's stress completes, one message for each stream they
        belong to (two only after a discontinuity: the window it left incomplete first)."""
        stamp_ns = block.header.stamp.sec * 1_000_000_000 + block.header.stamp.nanosec
        for first_ns, windows in self._envelope.add(*block_id, stamp_ns, block.sample_period_s, stress):
            sec, nanosec = divmod(first_ns, 1_000_000_000)
            self._envelope_pub.publish(self._encode_envelope({
                "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": block.header.frame_id},
                "run_id": self.run_id, "sequence": self._envelope_sequence, "source_name": block_id.source,
                "source_run_id": block_id.run_id, "source_sequence": block_id.sequence,
                "first_sample": windows.first_sample, "sample_period_s": windows.sample_period_s,
                "window_samples": windows.window_samples, "n_windows": windows.n_windows,
                "element_ids": self._element_ids, "points_joined": self._points, "labels_joined": self._labels,
                "measure": self.measure, "min_pa": windows.minimum,
                "max_pa": windows.maximum}))
            self._envelope_sequence += 1

    def _diagnose(self, level, message: str, block_id) -> None:
        self._report(level, "stress_node: force blocks", message, {
            "source_name": block_id.source, "source_run_id": block_id.run_id,
            "source_sequence": block_id.sequence, "blocks_accepted": self.blocks_accepted,
            "blocks_rejected": self.blocks_rejected, "sequence_gaps": self.sequence_gaps,
            "blocks_missing": self.stage.tracker.blocks_missing})
        self.get_logger().warning(message, throttle_duration_sec=1.0)


def main(argv=None) -> int:
    """Entry point of ``ros2 run bogie_stress stress_node``; exit status 2 on bad parameters."""
    return run_node(StressNode, "stress_node", argv)


if __name__ == "__main__":
    sys.exit(main())
