"""dynamics_node: publishes the simulated suspension forces of one bogie on bogie/forces
(bogie_msgs/ForceBlock) and the wheel-rail contact forces on bogie/contact_forces
(bogie_msgs/ContactForceBlock: float32 whole newtons), block by block; relative names, so
/bogie/... in the root namespace and /<ns>/bogie/... in a bogie's namespace.

Parameters (``DynamicsNode.PARAMETERS``, read-only, described): config_file ('' = Table 8.2),
speed_m_s, irregularities / right_irregularities (YAML list or YAML file path; '' = perfect
rail / same as left), seed (for random profiles), bogie (leading | trailing, or
leading,trailing: both bogies from one simulation, on leading/bogie/forces and
trailing/bogie/forces), block_size (samples per message, default 1000 = 0.1 s), pacing
(wall_clock | as_fast_as_possible), publish_clock, duration_s (0: unlimited),
wait_for_subscribers (start only once this many subscribers of /bogie/forces are matched, so
a finite run across processes loses no first block). The model runs incrementally, one
block per tick. Every block carries the node's name as ``source_name`` and this start's
``run_id`` (a UUID), sequence from 0 (docs/conventions.md, "Stream identity"). The model's
kernels are compiled (or loaded from numba's cache) at start (``simulator.warm_up``), so the
first block's callback waits for no compiler.
"""
from __future__ import annotations

import sys
import time
import uuid

from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from bogie_common import topics
from bogie_common.diagnostics import OK, Diagnostics
from bogie_common.forwarding import forwarded
from bogie_common.node_main import run_node
from bogie_common.node_parameters import declare_parameters
from bogie_common.parameters import ParameterSpec
from bogie_common.qos import BLOCK_QOS
from bogie_common.stream_integrity import BlockId
from bogie_common.timers import steady_timer
from bogie_msgs.msg import ContactForceBlock as ContactForceBlockMsg
from bogie_msgs.msg import ForceBlock as ForceBlockMsg

from .errors import DynamicsInputError
from .force_source import SimulatedForceSource, parse_irregularities
from .ros_blocks import ASAP_BLOCKS_PER_TICK, ASAP_TICK_S, finish, stamp, to_contact_msg, to_msg
from .simulator import warm_up


class DynamicsNode(Node):
    """Publishes the simulated forces block by block (see the module docstring)."""

    PARAMETERS = (
        ParameterSpec("config_file", "", "vehicle-track model YAML; empty: the thesis's Table 8.2 vehicle"),
        ParameterSpec("speed_m_s", 60.0 / 3.6, "running speed [m/s]", 0.0, 1000.0),
        ParameterSpec("seed", 0, "seed of random irregularity profiles (right rail: seed + 1)", 0, 2 ** 31 - 1),
        ParameterSpec("irregularities", "", "left-rail irregularities: YAML list or YAML file path; "
                                            "empty: perfect rail"),
        ParameterSpec("right_irregularities", "", "right-rail irregularities (as irregularities); empty: "
                                                  "the same as the left rail"),
        ParameterSpec("bogie", "leading", "bogie whose forces are published: leading | trailing; "
                                          "leading,trailing: both from one simulation, on <bogie>/bogie/forces"),
        ParameterSpec("block_size", 1000, "samples per message", 1, 10 ** 7),
        ParameterSpec("pacing", "wall_clock", "wall_clock (real time) or as_fast_as_possible",
                      choices=("wall_clock", "as_fast_as_possible")),
        ParameterSpec("publish_clock", False, "publish simulated time on /clock"),
        ParameterSpec("duration_s", 0.0, "simulated time to run [s]; 0: unlimited", 0.0, 1e9),
        ParameterSpec("wait_for_subscribers", 0, "start once this many subscribers of /bogie/forces are "
                                                 "matched", 0, 1000),
    )

    def __init__(self, **kwargs):
        super().__init__("dynamics_node", **kwargs)
        p = declare_parameters(self, self.PARAMETERS)
        left = parse_irregularities(p["irregularities"], p["seed"], "irregularities")
        right = parse_irregularities(p["right_irregularities"], p["seed"] + 1, "right_irregularities") \
            if p["right_irregularities"] else None
        self.bogies = tuple(name.strip() for name in p["bogie"].split(","))
        if len(set(self.bogies)) != len(self.bogies):
            raise DynamicsInputError(f"bogie: a bogie named twice in {p['bogie']!r}")
        self.block_size = p["block_size"]
        pacing = p["pacing"]
        publish_clock = p["publish_clock"]
        self.duration_s = p["duration_s"]
        self.wait_for_subscribers = p["wait_for_subscribers"]
        self.source = SimulatedForceSource(p["config_file"] or None, p["speed_m_s"], left, right, self.bogies[0])
        self.run_id = str(uuid.uuid4())
        # One bogie: its forces in the node's namespace; several: each in a namespace of its name.
        force_topics = [topics.FORCES] if len(self.bogies) == 1 else [f"{b}/{topics.FORCES}" for b in self.bogies]
        self.pubs_forces = [self.create_publisher(ForceBlockMsg, name, BLOCK_QOS) for name in force_topics]
        self.pub_forces = self.pubs_forces[0]
        self.pub_contact = self.create_publisher(ContactForceBlockMsg, topics.CONTACT_FORCES, BLOCK_QOS)
        self.pub_clock = self.create_publisher(Clock, topics.CLOCK, 10) if publish_clock else None
        self._report = Diagnostics(self)
        self.sequence = 0  # = blocks_published (docs/conventions.md counters)
        self.finished = False
        # In-process runners may hold the source back while consumers catch up
        # (docs/conventions.md, flow control); None = publish whenever the timer fires.
        self.flow_gate = None
        self._wall_start = time.monotonic()
        self._last_diag = 0.0
        # As fast as possible: bursts of blocks every few ms (a faster timer only churns the executor).
        period = self.block_size * self.source.dt if pacing == "wall_clock" else ASAP_TICK_S
        self._blocks_per_tick = 1 if pacing == "wall_clock" else ASAP_BLOCKS_PER_TICK
        self.timer = steady_timer(self, period, self._tick)
        warm_s = warm_up()   # the kernels compiled (or loaded from numba's cache) before spinning
        solver = self.source.left.config.solver
        self.get_logger().info(f"{solver.modes} rail modes on {solver.sleepers} sleepers, dt {solver.time_step_s:g} s; "
                               f"kernels ready in {warm_s:.2f} s")

    def _remaining_steps(self) -> int:
        if self.duration_s <= 0:
            return self.block_size
        total = int(round(self.duration_s / self.source.dt))
        return min(self.block_size, total - self.source.left.steps)

    blocks_published = forwarded("sequence")

    @property
    def total_distance_m(self) -> float | None:
        """Distance of a finite run [m] (None when unlimited), for progress displays."""
        return self.source.speed_m_s * self.duration_s if self.duration_s > 0 else None

    def _tick(self) -> None:
        for _ in range(self._blocks_per_tick):
            if not self._publish_block():
                break

    def _publish_block(self) -> bool:
        """Simulate and publish one block; False when held back by the flow gate or finished."""
        if self.flow_gate is not None and not self.flow_gate():
            return False
        if self.sequence == 0 and min(p.get_subscription_count() for p in self.pubs_forces) < self.wait_for_subscribers:
            return False
        n = self._remaining_steps()
        if n <= 0:
            self._finish()
            return False
        blocks, contact = self.source.advance_bogies(n, self.bogies)
        block_id = BlockId(self.get_fully_qualified_name(), self.run_id, self.sequence)
        for publisher, forces in zip(self.pubs_forces, blocks):
            publisher.publish(to_msg(forces, block_id))
        self.pub_contact.publish(to_contact_msg(contact, block_id))
        self.sequence += 1
        if self.pub_clock is not None:
            self.pub_clock.publish(Clock(clock=stamp(self.source.time_s)))
        now = time.monotonic()
        if now - self._last_diag >= 1.0:
            self._last_diag = now
            self._diagnostics(now)
        if self._remaining_steps() <= 0:
            self._finish()
            return False
        return True

    def _diagnostics(self, now: float) -> None:
        sim = self.source.left
        rtf = sim.time_s / max(now - self._wall_start, 1e-9)
        self._report(OK, "dynamics_node", "simulating", {
            "simulated_time_s": f"{sim.time_s:.4f}", "real_time_factor": f"{rtf:.2f}",
            "max_newton_iterations": int(sim.stats[0]), "window_moves": int(sim.stats[1]),
            "run_id": self.run_id, "blocks_published": self.sequence}, hardware_id=self.source.bogie)

    def _finish(self) -> None:
        finish(self, f"finished: {self.source.time_s:.4f} s simulated, {self.sequence} blocks")


def main(args=None) -> int:
    return run_node(DynamicsNode, "dynamics_node", args)


if __name__ == "__main__":
    sys.exit(main())
