"""ROS 2 node ``dashboard_node``: the live damage dashboard in a browser.

Subscribes to ``bogie/fatigue_state`` (bogie_msgs/FatigueState), ``bogie/stress_envelope``
(StressEnvelope: the stress node's min/max envelope of the stresses, decimated for screens;
never the full-rate StressBlocks, 0.8-8 MB each), ``bogie/forces`` (ForceBlock) of each bogie
shown and ``/diagnostics``
(diagnostic_msgs/DiagnosticArray), keeps what the page shows in a bounded
:class:`~bogie_dashboard.state.DashboardState` and serves the page with
:class:`~bogie_dashboard.server.DashboardServer`. It publishes its own status
(URL, open viewers) on ``/diagnostics`` once a second, like every node of the graph.

The fatigue state is subscribed with the state's own QoS (``bogie_common.qos.STATE_QOS``:
RELIABLE, TRANSIENT_LOCAL, depth 1), so a dashboard that starts after the fatigue node shows
the latest damage at once. The block and envelope subscriptions are best-effort and keep the latest block
only (``VIEWER_BLOCK_QOS``): a busy dashboard drops blocks, which the page counts (each
topic's ``dropped``: gaps in the blocks' sequence numbers), and never holds a publisher
back (a reliable writer does not wait for best-effort readers; a best-effort subscription
matches reliable and best-effort publishers alike). Diagnostics are best-effort too, with
room for a burst from every node.

Blocks and states are taken as their CDR bytes (``raw=True``: no rosidl message built, no
Python object per value) and read with the project's one CDR reader
(``bogie_recording.cdr.decoder_for``), whose arrays are numpy views of the bytes: of an
envelope of 1,000 hotspots only the traced hotspots' columns are read. A state's bytes are
kept as they come and only the newest is read, when a page asks or at the page's rate
(``DashboardState.offer_fatigue``): up to a state per force block arrives, 67-100 a second.

Parameters (read-only, set at start): ``address`` (default 127.0.0.1), ``port`` (0 picks a
free port), ``token`` or ``token_file`` (required for a non-loopback address),
``update_rate_hz``, ``window_s``, ``trace_hotspots``, ``table_hotspots`` (the page's table: the
critical hotspot and the most damaged; ``/hotspots.json`` lists every hotspot) and ``bogies``
("": the node's own namespace's topics; "leading,trailing": the chains in those namespaces, below
the node's, as ``bogie run --bogies`` and two_bogies.launch.xml run them; the page then has a
selector per bogie). A refused setting ends the program with status 2 and a one-line error.
"""
from __future__ import annotations

import functools
import sys
from pathlib import Path

import numpy as np
from bogie_common import topics
from bogie_common.diagnostics import OK, Diagnostics
from bogie_common.forwarding import forwarded
from bogie_common.hotspot_names import hotspot_names
from bogie_common.node_main import run_node
from bogie_common.node_parameters import declare_parameters
from bogie_common.parameters import ParameterSpec
from bogie_common.qos import STATE_QOS
from bogie_common.timers import steady_timer
from bogie_msgs.msg import FatigueState, ForceBlock, StressEnvelope
from bogie_recording.cdr import CdrError, decoder_for
from bogie_recording.message_definitions import full_message_definition
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from . import (DashboardConfigError, DashboardInputError, DashboardServer, DashboardState, DiagnosticEntry,
               FatigueSummary)
from .state import bogie_topic
from . import trace_buffer
from .trace_buffer import TraceInputError

#: Stress envelopes and force blocks: the latest only, best-effort (see the module's docstring).
VIEWER_BLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
_DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)

#: All read-only: the server is built once at start.
PARAMETERS = (
    ParameterSpec("address", "127.0.0.1", "Address to listen on. 127.0.0.1 (default) serves this computer only; "
                             "any other address (e.g. 0.0.0.0 for the train network) requires a token."),
    ParameterSpec("port", 8765, "TCP port to listen on; 0 picks a free port (see the logged URL).", 0, 65535),
    ParameterSpec("token", "", "Access token (>= 16 characters of A-Z a-z 0-9 . _ ~ -); when set, every request must "
                  "carry it (?token=, Authorization: Bearer, X-Access-Token or the cookie). Note that "
                  "ROS parameters can be read by anyone on the ROS domain: prefer token_file."),
    ParameterSpec("token_file", "", "File holding the access token (first line), instead of the token parameter."),
    ParameterSpec("update_rate_hz", 4.0, "Page updates per second (server-sent events).", 0.1, 100.0),
    ParameterSpec("window_s", 20.0, "Length of the stress and force traces shown [s].", 0.1, 3600.0),
    ParameterSpec("trace_hotspots", 8, "Hotspots whose stress trace is kept: the critical one and the next most "
                  "damaged (a hotspot that becomes critical has its trace already).", 1, 1000),
    ParameterSpec("table_hotspots", 20, "Hotspots the page's damage table lists, the critical one and the most "
                  "damaged (every page update carries them); /hotspots.json has them all.", 1, 100000),
    ParameterSpec("bogies", "", "Bogies shown: \"\" = the topics of the node's own namespace; a comma-separated "
                  "list (leading,trailing) = the bogie/... topics of each namespace of that name."),
)


def stamp_seconds(stamp) -> float:
    """A builtin_interfaces/Time as seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def block_array(values, n_samples: int, n_columns: int, what: str) -> np.ndarray:
    """A row-major message array as (n_samples, n_columns) (a view of a decoded message's
    float64 values); a wrong length raises."""
    data = np.asarray(values, dtype=float)
    if data.size != n_samples * n_columns:
        raise DashboardInputError(
            f"{what}: {data.size} values, expected n_samples ({n_samples}) x {n_columns} columns")
    return data.reshape(n_samples, n_columns)


def fatigue_summary(msg, names: HotspotNames | None = None) -> FatigueSummary:
    """What the dashboard library keeps of a FatigueState (decoded from its CDR bytes, or an
    rclpy message): the arrays as numpy arrays over the message's values, not copied; the
    hotspots' names from ``names`` (the topic's last ones) when given."""
    element_ids, points, labels = (names or HotspotNames()).of(msg)
    return FatigueSummary(
        stamp_s=stamp_seconds(msg.header.stamp), frame_id=msg.header.frame_id,
        element_ids=element_ids, points=points, labels=labels,
        damage_closed=np.asarray(msg.damage_closed), damage_with_residue=np.asarray(msg.damage_with_residue),
        cycles_counted=np.asarray(msg.cycles_counted), max_range_pa=np.asarray(msg.max_range_pa),
        damage_rate_per_km=np.asarray(msg.damage_rate_per_km),
        damage_rate_per_hour=np.asarray(msg.damage_rate_per_hour),
        remaining_life_km=np.asarray(msg.remaining_life_km),
        remaining_life_hours=np.asarray(msg.remaining_life_hours),
        sn_curve=msg.sn_curve, mean_stress_model=msg.mean_stress_model,
        critical_damage=msg.critical_damage, critical_index=msg.critical_index,
        elapsed_s=msg.elapsed_s, distance_m=msg.distance_m, last_sequence=msg.last_sequence,
        blocks_accepted=msg.blocks_accepted, blocks_rejected=msg.blocks_rejected,
        last_source_name=msg.last_source_name, last_run_id=msg.last_run_id, sequence_gaps=msg.sequence_gaps)


def bogie_namespaces(node_namespace: str, bogies: str) -> tuple[str, ...]:
    """The namespaces (without the leading slash) whose bogie/... topics the node shows:
    its own for ``bogies`` "", else each comma-separated name below its own."""
    own = node_namespace.strip("/")
    names = [name.strip().strip("/") for name in bogies.split(",")] if bogies.strip() else [""]
    if any(not name for name in names) and len(names) > 1:
        raise DashboardConfigError(f"bogies: an empty name in {bogies!r}")
    return tuple("/".join(part for part in (own, name) if part) for name in names)


def cdr_decoder(message_type):
    """The CDR reader's decoder of a message type (``bogie_msgs.msg.StressEnvelope`` ->
    ``bogie_msgs/msg/StressEnvelope``), from its installed definition."""
    name = f"{message_type.__module__.split('.')[0]}/msg/{message_type.__name__}"
    return decoder_for(full_message_definition(name), name)


class HotspotNames:
    """The hotspots of the last block or state of a topic: split again only when its joined
    names or element ids change (the same lists are passed on while they do not: a block's
    and a state's 1,000 names cost more to split than the rest of their handling)."""

    def __init__(self):
        self._key, self.element_ids, self.points, self.labels = None, [], [], []

    def of(self, msg) -> tuple[list[int], list[str], list[str]]:
        """(element ids, points, labels) of a StressEnvelope or FatigueState."""
        ids = np.asarray(msg.element_ids)
        key = (msg.points_joined, msg.labels_joined, ids.dtype.str, ids.tobytes())
        if key != self._key:
            self.points, self.labels = hotspot_names(msg)
            self.element_ids, self._key = ids.tolist(), key
        return self.element_ids, self.points, self.labels


def diagnostic_entries(msg: DiagnosticArray) -> list[DiagnosticEntry]:
    """The statuses of a DiagnosticArray (``level`` is a one-byte ``bytes`` in rclpy)."""
    return [DiagnosticEntry(
        name=s.name, level=s.level[0] if isinstance(s.level, (bytes, bytearray)) else int(s.level),
        message=s.message, hardware_id=s.hardware_id,
        values=tuple((kv.key, kv.value) for kv in s.values)) for s in msg.status]


class DashboardNode(Node):
    """Subscribes to the graph's outputs and serves them as a live web page (read-only)."""

    PARAMETERS = PARAMETERS

    def __init__(self, node_name: str = "dashboard_node", **node_kwargs):
        super().__init__(node_name, **node_kwargs)
        values = declare_parameters(self, self.PARAMETERS)
        try:
            token = self._token(values["token"], values["token_file"])
            namespaces = bogie_namespaces(self.get_namespace(), values["bogies"])
            self._state = DashboardState(window_s=float(values["window_s"]), bogies=namespaces,
                                         trace_hotspots=int(values["trace_hotspots"]),
                                         table_hotspots=int(values["table_hotspots"]), on_unreadable=self._warn)
            self._server = DashboardServer(
                self._state.snapshot_json, address=values["address"], port=values["port"], token=token,
                update_rate_hz=float(values["update_rate_hz"]), log=self.get_logger().debug,
                documents={"/hotspots.json": self._state.hotspots_json})
        except (DashboardConfigError, DashboardInputError, TraceInputError) as error:
            self.destroy_node()
            raise DashboardConfigError(str(error)) from error
        trace_buffer.warm_up()   # the traces' compiled kernel: from numba's cache, or compiled now
        self._decode = {kind: cdr_decoder(message_type) for kind, message_type in
                        (("fatigue", FatigueState), ("stress", StressEnvelope), ("forces", ForceBlock))}
        self._names = {(bogie, kind): HotspotNames() for bogie in namespaces for kind in ("fatigue", "stress")}
        for bogie in namespaces:
            self.create_subscription(FatigueState, bogie_topic(bogie, "fatigue"),
                                     functools.partial(self._on_fatigue, bogie), STATE_QOS, raw=True)
            for kind, message_type, callback, qos in (
                    ("stress", StressEnvelope, self._on_stress, VIEWER_BLOCK_QOS),
                    ("forces", ForceBlock, self._on_forces, VIEWER_BLOCK_QOS)):
                self.create_subscription(message_type, bogie_topic(bogie, kind),
                                         functools.partial(self._on_raw, bogie, kind, callback), qos, raw=True)
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics, _DIAGNOSTICS_QOS)
        self._report = Diagnostics(self)
        steady_timer(self, 1.0, self._publish_status)
        # The newest fatigue state read at the page's rate, viewers or not (the traced hotspots follow it).
        steady_timer(self, 1.0 / float(values["update_rate_hz"]), self._state.settle)
        self._server.start()
        protected = " (access token required: open the URL with ?token=<token>)" if token else ""
        self.get_logger().info(f"dashboard at {self.url}{protected}")

    @staticmethod
    def _token(token: str, token_file: str) -> str:
        if token and token_file:
            raise DashboardConfigError("token, token_file: set one of them, not both")
        if not token_file:
            return token
        try:
            lines = Path(token_file).read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as error:
            raise DashboardConfigError(f"token_file: cannot read {token_file}: {error}") from error
        if not lines or not lines[0].strip():
            raise DashboardConfigError(f"token_file: {token_file} is empty")
        return lines[0].strip()

    url = forwarded("_server.url", "The dashboard's URL (without the token); what ``bogie run`` prints.")
    login_url = forwarded("_server.login_url",
                          "The URL with ``?token=`` when a token is set (give it to the viewer only).")

    def _warn(self, topic: str, error: Exception) -> None:
        self.get_logger().warning(f"{topic}: message not shown: {error}", throttle_duration_sec=5.0)

    def _on_raw(self, bogie: str, kind: str, callback, data: bytes) -> None:
        """A message's CDR bytes decoded and handed on; anything it cannot show is a warning."""
        try:
            callback(bogie, self._decode[kind](data))
        except (CdrError, DashboardInputError, TraceInputError) as error:
            self._warn(bogie_topic(bogie, kind), error)

    def _on_fatigue(self, bogie: str, data: bytes) -> None:
        """A state's CDR bytes kept as they came, read when a page (or the page's timer) needs
        the newest (``DashboardState.offer_fatigue``)."""
        self._state.offer_fatigue(functools.partial(self._fatigue_summary, bogie, data), bogie=bogie)

    def _fatigue_summary(self, bogie: str, data: bytes) -> FatigueSummary:
        return fatigue_summary(self._decode["fatigue"](data), self._names[bogie, "fatigue"])

    def _on_stress(self, bogie: str, msg) -> None:
        element_ids, points, labels = self._names[bogie, "stress"].of(msg)
        low = block_array(msg.min_pa, msg.n_windows, len(element_ids), "StressEnvelope.min_pa")
        high = block_array(msg.max_pa, msg.n_windows, len(element_ids), "StressEnvelope.max_pa")
        self._state.add_stress_envelope(
            stamp_seconds(msg.header.stamp), msg.window_samples * msg.sample_period_s, element_ids, points, labels,
            msg.measure, low, high, bogie=bogie, stream=(msg.run_id, msg.sequence))

    def _on_forces(self, bogie: str, msg) -> None:
        data = block_array(msg.data_n, msg.n_samples, len(msg.channel_names), "ForceBlock.data_n")
        self._state.add_force_block(stamp_seconds(msg.header.stamp), msg.sample_period_s, msg.channel_names,
                                    data, msg.speed_m_s, msg.distance_m, bogie=bogie,
                                    stream=(msg.run_id, msg.sequence))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        self._state.update_diagnostics(diagnostic_entries(msg))

    def _publish_status(self) -> None:
        """Its URL and what it receives, so that the page's health table is on a topic too."""
        values = {"url": self.url, "open_viewers": self._server.open_streams,
                  "update_rate_hz": f"{self._server.update_rate_hz:g}"}
        for topic, seen in self._state.topics().items():
            values[f"messages {topic}"] = seen["count"]
            if seen["dropped"]:
                values[f"dropped {topic}"] = seen["dropped"]
            values[f"age_s {topic}"] = "never" if seen["age_s"] is None else f"{seen['age_s']:.3f}"
        self._report(OK, self.get_name(), f"serving {self.url}", values, hardware_id="")

    def destroy_node(self) -> None:
        """Stop the web server (closing every open page's stream), then the node."""
        server = getattr(self, "_server", None)
        if server is not None:
            server.stop()
            self._server = None
        super().destroy_node()


def main(args=None) -> int:
    """Entry point of ``ros2 run bogie_dashboard dashboard_node``; exit status 2 on bad parameters."""
    return run_node(DashboardNode, "dashboard_node", args)


if __name__ == "__main__":
    sys.exit(main())
