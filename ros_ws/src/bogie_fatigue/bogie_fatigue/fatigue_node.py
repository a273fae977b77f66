"""fatigue_node: stress blocks in, accumulated fatigue damage out (thin shell over ``monitor``).

Subscribes bogie_msgs/StressBlock on /bogie/stress (as its CDR bytes, ``raw=True``, read by
bogie_recording's CDR reader: no rosidl message built; bytes that are no StressBlock are a
refused block like any other, reason ``shape``); publishes bogie_msgs/FatigueState on
/bogie/fatigue_state (right after an accepted block unless a state went out less than a
period of ``publish_rate_hz`` ago; then news left over by the rate limit goes out when that
period ends, so no accepted block waits more than a period for its state; once a second
without news, and after each service call) and
diagnostic_msgs/DiagnosticArray on /diagnostics; services ``~/get_state``
(bogie_msgs/srv/GetFatigueState) and ``~/reset`` (bogie_msgs/srv/ResetFatigue).
Nothing is published on /bogie/fatigue_state while the hotspots are unknown (no block
accepted and no checkpoint restored), except the empty state that announces a ``~/reset``
(docs/conventions.md, "Fatigue state before the first block").

Parameters (``FatigueNode.PARAMETERS``, read-only): the fatigue model
(``model_config.PARAMETERS``: material, S-N curve, Marin factors, mean-stress model, D_crit
and the WARN/ERROR damage thresholds) and
  checkpoint.path          file of the damage state ("" = no persistence)
  checkpoint.every_blocks  write after this many accepted blocks (0 = never by count)
  checkpoint.interval_s    write when this much time passed since the last write (0 = never)
  checkpoint.reset_on_start  discard (keep as .bak) an existing checkpoint instead of resuming
  publish_rate_hz          largest fatigue state publication rate (diagnostics: 1 Hz)
  max_residue              refuse blocks that would grow a rainflow residue beyond this
  threads                  threads of the rainflow kernel (0 = every core of the machine)
  plausibility.max_stress_over_sut  refuse blocks with a stress above this x Sut
  max_sequence_jump        refuse blocks this far ahead of their stream (stream_integrity)
The checkpoint (damage, counts and the position of every input stream) is written at start
(so an unwritable path stops the node at once, status 2), on schedule and on shutdown
(SIGINT/SIGTERM), and restored on start; one written with other model parameters, or
unreadable, stops the node with an error unless ``checkpoint.reset_on_start`` is set. A
write that fails later (disk full) is an ERROR on /diagnostics and is retried every
CHECKPOINT_RETRY_S; the previous checkpoint stays as it was.
The numba kernels are compiled (or loaded from numba's cache) at start, before spinning
(``FatigueMonitor.warm_up``), so the first block's callback waits for no compiler.
"""
import array
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from bogie_common import diagnostics, topics
from bogie_common.hotspot_names import hotspot_names, join_names
from bogie_common.message_arrays import set_array, typed_array
from bogie_common.node_main import run_node
from bogie_common.node_parameters import declare_parameters
from bogie_common.parameters import ParameterSpec
from bogie_common.qos import BLOCK_QOS, STATE_QOS
from bogie_common.stream_integrity import LegacyRuns
from bogie_common.timers import steady_timer
from bogie_msgs.msg import FatigueState, StressBlock
from bogie_msgs.srv import GetFatigueState, ResetFatigue
from bogie_recording.cdr import CdrError, decoder_for
from bogie_recording.cdr_writer import encoder_for
from bogie_recording.message_definitions import full_message_definition
from rclpy.node import Node

from . import checkpoint
from .model_config import MONITOR_PARAMETERS
from .model_config import PARAMETERS as MODEL_PARAMETERS
from .model_config import build_monitor
from .monitor import ERROR, OK, WARN, BlockRejected

STRESS_BLOCK, FATIGUE_STATE = "bogie_msgs/msg/StressBlock", "bogie_msgs/msg/FatigueState"
NO_IDS = np.zeros(0, dtype=np.uint32)   # element_ids of a state before the hotspots are known
DIAGNOSTICS_PERIOD_S = 1.0
KEEPALIVE_S = 1.0  # the state is republished at least this often without news
CHECKPOINT_RETRY_S = 5.0  # after a failed checkpoint write
# docs/conventions.md, QoS.
_LEVELS = {OK: diagnostics.OK, WARN: diagnostics.WARN, ERROR: diagnostics.ERROR}

#: The per-hotspot float64[] fields of FatigueState, named as the monitor's snapshot keys.
STATE_ARRAYS = ("damage_closed", "damage_with_residue", "cycles_counted", "max_range_pa", "damage_rate_per_km",
                "damage_rate_per_hour", "remaining_life_km", "remaining_life_hours")

NODE_PARAMETERS = (
    ParameterSpec("checkpoint.path", "", "checkpoint file of the damage state (empty: no persistence)"),
    ParameterSpec("checkpoint.every_blocks", 100, "write the checkpoint every N accepted blocks (0: not by count)",
                  0, 10 ** 9),
    ParameterSpec("checkpoint.interval_s", 30.0, "write the checkpoint when this many seconds passed (0: not by "
                                                 "time)", 0.0, 86400.0),
    ParameterSpec("checkpoint.reset_on_start", False, "discard an existing checkpoint (kept as .bak) instead of "
                                                      "resuming"),
    ParameterSpec("publish_rate_hz", 1.0, "largest fatigue state publication rate [Hz]: a state goes out right "
                                          "after an accepted block unless one went out less than 1/rate ago, "
                                          "else 1/rate after that one",
                  0.01, 1000.0),
)


class FatigueNode(Node):
    """One streaming fatigue state per hotspot, checkpointed; see the module docstring."""

    PARAMETERS = MODEL_PARAMETERS + MONITOR_PARAMETERS + NODE_PARAMETERS

    def __init__(self, **node_kwargs):
        super().__init__("fatigue_node", **node_kwargs)
        values = declare_parameters(self, self.PARAMETERS)
        node_values = {p.name: values.pop(p.name) for p in NODE_PARAMETERS}
        self.monitor = build_monitor(values)
        self.model = self.monitor.model
        self._ids = LegacyRuns()
        path = node_values["checkpoint.path"]
        self.checkpoint_path = Path(path) if path else None
        self.every_blocks = node_values["checkpoint.every_blocks"]
        self.interval_s = node_values["checkpoint.interval_s"]
        self._since_checkpoint = 0
        self._last_checkpoint = time.monotonic()
        self._checkpoint_error = ""
        self._checkpoint_retry_at = 0.0
        self.checkpoint_failures = 0
        self.blocks_received = 0
        self._identity_of = self._identity = None   # _identity_fields
        self._block_key = self._block_hotspots = None   # _hotspots_of
        self._restore(node_values["checkpoint.reset_on_start"])
        if self.checkpoint_path is not None:
            try:  # fail at start, not mid-run: the path must be writable now
                self.monitor.save(self.checkpoint_path)
            except OSError as error:
                raise ValueError(f"checkpoint.path {self.checkpoint_path}: cannot write the checkpoint: "
                                 f"{error.strerror or error}") from None
        # Compile the kernels now, not in the first block's callback (tens of seconds on a cold
        # machine, with services and diagnostics silent); from numba's cache: milliseconds.
        warm_s = self.monitor.warm_up()
        self._state_pub = self.create_publisher(FatigueState, topics.FATIGUE_STATE, STATE_QOS)
        self._report = diagnostics.Diagnostics(self)
        self._decode_stress = decoder_for(full_message_definition(STRESS_BLOCK), STRESS_BLOCK)
        self._encode_state = encoder_for(full_message_definition(FATIGUE_STATE), FATIGUE_STATE)
        self.create_subscription(StressBlock, topics.STRESS, self._on_stress, BLOCK_QOS, raw=True)
        self.create_service(GetFatigueState, "~/get_state", self._on_get_state)
        self.create_service(ResetFatigue, "~/reset", self._on_reset)
        self._publish_period_s = 1.0 / node_values["publish_rate_hz"]
        self._last_publish = -math.inf
        self._news = False  # blocks accepted since the last publication
        # Reset at each publication: it fires one period after the last state (the trailing
        # publication of what the rate limit held back), then every period (keep-alive, checkpoint).
        self._state_timer = steady_timer(self, self._publish_period_s, self._on_timer)
        steady_timer(self, DIAGNOSTICS_PERIOD_S, self._publish_diagnostics)
        sn_text, ms_text = self.model.describe()
        self.get_logger().info(f"S-N: {sn_text}; mean stress: {ms_text}; checkpoint: {path or 'none'}; "
                               f"kernels ready in {warm_s:.2f} s")

    # ------------------------------------------------------------ persistence
    def _restore(self, reset_on_start):
        p = self.checkpoint_path
        if p is None or not p.exists():
            return
        if reset_on_start:
            os.replace(p, p.with_name(p.name + ".bak"))
            self.get_logger().warning(f"checkpoint {p} discarded on request (kept as {p.name}.bak)")
            return
        try:
            self.monitor.restore(p)
        except checkpoint.CheckpointError as error:
            raise ValueError(f"{error} (set checkpoint.reset_on_start to start anew)") from None
        self.get_logger().info(f"resumed from {p}: last sequence {self.monitor.last_sequence}, "
                               f"{self.monitor.blocks_accepted} blocks")

    def destroy_node(self):
        """Write the checkpoint (a shutdown loses nothing), then destroy the node."""
        self.write_checkpoint()
        return super().destroy_node()

    def write_checkpoint(self):
        """Write the checkpoint now (if one is configured); returns its path, or '' when none
        is configured or the write failed (an ERROR diagnostic; the previous file is kept and
        the write retried after CHECKPOINT_RETRY_S)."""
        if self.checkpoint_path is None:
            return ""
        try:
            self.monitor.save(self.checkpoint_path)
        except OSError as error:
            self.checkpoint_failures += 1
            self._checkpoint_error = f"checkpoint {self.checkpoint_path} not written: {error.strerror or error}"
            self._checkpoint_retry_at = time.monotonic() + CHECKPOINT_RETRY_S
            self.get_logger().error(f"{self._checkpoint_error} (the previous one is kept; retry in "
                                    f"{CHECKPOINT_RETRY_S:g} s)", throttle_duration_sec=CHECKPOINT_RETRY_S)
            self._publish_diagnostics()
            return ""
        if self._checkpoint_error:
            self.get_logger().warning(f"checkpoint {self.checkpoint_path} written again")
        self._checkpoint_error = ""
        self._since_checkpoint = 0
        self._last_checkpoint = time.monotonic()
        return str(self.checkpoint_path)

    def _checkpoint_due(self):
        if self.checkpoint_path is None or self._since_checkpoint == 0:
            return False
        if self._checkpoint_error:
            return time.monotonic() >= self._checkpoint_retry_at
        if self.every_blocks and self._since_checkpoint >= self.every_blocks:
            return True
        return bool(self.interval_s) and time.monotonic() - self._last_checkpoint >= self.interval_s

    # ------------------------------------------------------------------ input
    def _on_stress(self, msg):
        """A stress block: its CDR bytes (the subscription's) or a StressBlock message."""
        self.blocks_received += 1
        try:
            if isinstance(msg, bytes):
                msg = self._read_stress(msg)
            data = np.frombuffer(msg.data_pa, dtype=np.float64) if isinstance(msg.data_pa, array.array) \
                else np.asarray(msg.data_pa, dtype=np.float64)
            # the CDR reader's arrays are read-only views of the bytes: copied, so that the kernels
            # keep one compiled version (a read-only array is another type to numba)
            data = data if data.flags.writeable else data.copy()
            stamp_ns = msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec
            block = self._ids.block_id(msg.source_name, msg.source_run_id, msg.source_sequence)
            key, hotspots = self._hotspots_of(msg)
            verdict = self.monitor.accept(block, hotspots, data, msg.n_samples,
                                          msg.sample_period_s, msg.speed_m_s, msg.distance_m, stamp_ns)
        except BlockRejected as error:
            self.get_logger().warning(f"rejected stress block: {error}", throttle_duration_sec=5.0)
            self._publish_diagnostics()
            return
        self._block_key, self._block_hotspots = key, self.monitor.hotspots
        if verdict.missing:
            self.get_logger().warning(verdict.message, throttle_duration_sec=1.0)
        self._frame_id = msg.header.frame_id
        self._since_checkpoint += 1
        if self._checkpoint_due():
            self.write_checkpoint()
        self._news = True
        self._publish_state_if_due()

    def _read_stress(self, data: bytes):
        """The StressBlock of CDR bytes, or BlockRejected (counted, reason ``shape``)."""
        try:
            return self._decode_stress(data)
        except CdrError as error:
            self.monitor.unreadable(f"stress block refused: {error}")

    def _hotspots_of(self, msg):
        """(key, hotspots) of a stress block: the monitor's :class:`~.monitor.Hotspots` when the
        block names its columns as the last accepted one did (one comparison of the joined
        names and of the ids' bytes), else (element_ids, points, labels) for the monitor to
        check."""
        key = (bytes(msg.element_ids), msg.points_joined, msg.labels_joined)
        if key == self._block_key and self._block_hotspots is not None:
            return key, self._block_hotspots
        return key, (msg.element_ids, *hotspot_names(msg))

    # ---------------------------------------------------------------- output
    def state_fields(self) -> dict:
        """The current FatigueState's fields by name (the state's arrays as numpy arrays; the
        header as a mapping): what :meth:`state_message` holds and what is published."""
        mon = self.monitor
        snap = mon.snapshot()
        sec, nanosec = divmod(mon.last_stamp_ns, 10 ** 9)
        element_ids, points, labels = (NO_IDS, "", "") if mon.hotspots is None else self._identity_fields(mon.hotspots)
        sn_curve, mean_stress_model = self.model.describe()
        source, run_id, sequence = mon.last_block if mon.last_block is not None else ("", "", 0)
        return {"header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": getattr(self, "_frame_id", "")},
                "element_ids": element_ids, "points_joined": points, "labels_joined": labels,
                **{key: snap[key] for key in STATE_ARRAYS}, "sn_curve": sn_curve,
                "mean_stress_model": mean_stress_model, "critical_damage": mon.critical_damage,
                "critical_index": snap["critical_index"], "elapsed_s": mon.elapsed_s, "distance_m": mon.distance_m,
                "last_source_name": source, "last_run_id": run_id, "last_sequence": sequence,
                "blocks_accepted": mon.blocks_accepted, "blocks_rejected": mon.blocks_rejected,
                "sequence_gaps": mon.sequence_gaps, "blocks_missing": mon.blocks_missing}

    def state_message(self):
        """The current FatigueState message (the services' answer)."""
        fields = self.state_fields()
        msg = FatigueState()
        header = fields.pop("header")
        msg.header.frame_id = header["frame_id"]
        msg.header.stamp.sec, msg.header.stamp.nanosec = header["stamp"]["sec"], header["stamp"]["nanosec"]
        set_array(msg, "element_ids", fields.pop("element_ids"), "I")
        for key in STATE_ARRAYS:
            set_array(msg, key, fields.pop(key), "d")
        for key, value in fields.items():
            setattr(msg, key, value)
        return msg

    def state_bytes(self) -> bytes:
        """The current FatigueState as its CDR bytes (``bogie_recording.cdr_writer``), what the
        node publishes after a block: the same message as :meth:`state_message` without a rosidl
        message built in Python, converted to C and serialised (0.3 of 0.8 ms per state of
        1,000 hotspots, bench_graph "Work per block")."""
        return self._encode_state(self.state_fields())

    def _identity_fields(self, hotspots):
        """(element_ids array, joined points, joined labels) of ``hotspots``, built once per
        set: every state message shares them (nobody changes a message once published)."""
        if self._identity_of is not hotspots:
            self._identity = (typed_array(hotspots.element_ids, "I"), join_names(hotspots.points, "hotspot points"),
                              join_names(hotspots.labels, "hotspot labels"))
            self._identity_of = hotspots
        return self._identity

    def _publish_diagnostics(self):
        level, message, values = self.monitor.status()
        if self._checkpoint_error:
            level, message = ERROR, f"{self._checkpoint_error}; {message}"
        values["checkpoint_failures"] = self.checkpoint_failures
        self._report(_LEVELS[level], "fatigue_node: fatigue damage", message, values)

    def _publish_state_if_due(self):
        """Publish when there is news and the rate allows, or as a keep-alive every KEEPALIVE_S;
        never while the hotspots are unknown (a state without them is not worth recording)."""
        if self.monitor.hotspots is None:
            return
        now = time.monotonic()
        since = now - self._last_publish
        if (self._news and since >= self._publish_period_s) or since >= KEEPALIVE_S:
            self._last_publish = now
            self._news = False
            self._state_timer.reset()
            self._state_pub.publish(self.state_bytes())

    def _on_timer(self):
        self._publish_state_if_due()
        if self._checkpoint_due():
            self.write_checkpoint()

    def _on_get_state(self, request, response):
        response.checkpoint_path = self.write_checkpoint() if request.write_checkpoint else ""
        response.state = self.state_message()
        if self.monitor.hotspots is not None:
            self._state_pub.publish(response.state)
        return response

    def _on_reset(self, request, response):
        p = self.checkpoint_path
        if p is not None and p.exists():
            os.replace(p, p.with_name(p.name + ".bak"))
        self.monitor.reset()
        self.write_checkpoint()
        response.success = True
        response.message = f"fatigue state reset ({request.reason or 'no reason given'})" + \
            (f"; old checkpoint kept as {p.name}.bak" if p is not None else "")
        self.get_logger().warning(response.message)
        self._state_pub.publish(self.state_message())
        self._publish_diagnostics()
        return response


def main(argv=None):
    """Entry point of ``ros2 run bogie_fatigue fatigue_node``; exit status 2 on bad parameters."""
    return run_node(FatigueNode, "fatigue_node", argv)


if __name__ == "__main__":
    sys.exit(main())
