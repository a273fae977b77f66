"""A hostile or faulty publisher on /bogie/forces and /bogie/stress (issue 16): every class of
bad input is refused, only the bad block is lost, and the damage equals the clean run's.

The stress and fatigue nodes run in-process on one executor; a peer node publishes a clean
stream of force blocks (one run of one source) with bad blocks mixed in: absurd sequence
jumps (1e9, 2^63), a repeat, a resend of earlier blocks from sequence 0, a block with bad
content carrying the next sequence number, extreme forces (x 1e7) and, straight on
/bogie/stress, an extreme stress (1e15 Pa) and a stress block whose force sequence jumps.
The expected damage comes from the libraries on the clean force history in one piece
(superposition, then the batch damage table): an independent path with no streaming and
no sequence logic.
"""
from __future__ import annotations

import array

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (rclpy) is not on the path: source env.sh")

from bogie_msgs.msg import FatigueState, ForceBlock, StressBlock  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from bogie_common.qos import BLOCK_QOS, STATE_QOS  # noqa: E402
from bogie_common.testing import spin_until  # noqa: E402

FORCE_CHANNELS = ("primary_front_left", "primary_rear_left", "secondary_left",
                  "primary_front_right", "primary_rear_right", "secondary_right")
N_BLOCKS, N_SAMPLES, DT = 24, 200, 1e-3
SOURCE, RUN = "/dynamics_node", "3b9f7e52-1c0d-4e57-a4c2-77b5f7d0e001"


def clean_forces() -> list[np.ndarray]:
    """Suspension forces [N] (n, 6) per block: preloads, 2 Hz and 9 Hz swings, seeded noise."""
    rng = np.random.default_rng(16)
    t = np.arange(N_BLOCKS * N_SAMPLES)[:, None] * DT
    f = (np.array([60e3, 60e3, 120e3, 60e3, 60e3, 120e3]) + 8e3 * np.sin(2 * np.pi * 2.0 * t + np.arange(6))
         + 3e3 * np.sin(2 * np.pi * 9.0 * t) + rng.normal(0.0, 1e3, t.shape[:1] + (6,)))
    return [f[k * N_SAMPLES:(k + 1) * N_SAMPLES] for k in range(N_BLOCKS)]


def force_msg(sequence: int, forces: np.ndarray, run_id: str = RUN, n_samples: int | None = None) -> ForceBlock:
    msg = ForceBlock(source_name=SOURCE, run_id=run_id, sequence=sequence, sample_period_s=DT,
                     n_samples=len(forces) if n_samples is None else n_samples,
                     channel_names=list(FORCE_CHANNELS), speed_m_s=20.0,
                     distance_m=20.0 * (sequence % N_BLOCKS) * N_SAMPLES * DT)
    msg.header.frame_id = "leading_bogie"
    msg.header.stamp.sec = sequence % 1000
    msg.data_n = array.array("d", np.ascontiguousarray(forces).ravel().tobytes())
    return msg


def stress_msg(sequence: int, data: np.ndarray, element_ids, points, labels) -> StressBlock:
    msg = StressBlock(run_id="forged", sequence=0, source_name=SOURCE, source_run_id=RUN,
                      source_sequence=sequence, sample_period_s=DT, n_samples=len(data),
                      element_ids=list(element_ids), points_joined="\n".join(points), labels_joined="\n".join(labels),
                      measure="signed_von_mises", speed_m_s=20.0, distance_m=0.0)
    msg.data_pa = array.array("d", np.ascontiguousarray(data).ravel().tobytes())
    return msg


@pytest.mark.slow
def test_only_the_bad_blocks_are_lost(ros_context, small_table, damaging_sn):
    from bogie_fatigue.damage import damage_table
    from bogie_fatigue.fatigue_node import FatigueNode
    from bogie_stress import UnitStressTable
    from bogie_stress.stress_node import StressNode

    stress = StressNode(context=ros_context, parameter_overrides=[Parameter("table_path", value=str(small_table))])
    fatigue = FatigueNode(context=ros_context, parameter_overrides=[
        Parameter(f"sn.{k}", value=v) for k, v in damaging_sn.items()])
    peer = rclpy.create_node("hostile_peer", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (stress, fatigue, peer):
        executor.add_node(node)
    states = []
    forces_pub = peer.create_publisher(ForceBlock, "/bogie/forces", BLOCK_QOS)
    stress_pub = peer.create_publisher(StressBlock, "/bogie/stress", BLOCK_QOS)
    peer.create_subscription(FatigueState, "/bogie/fatigue_state", states.append, STATE_QOS)
    try:
        assert spin_until(executor, lambda: forces_pub.get_subscription_count() >= 1
                          and stress_pub.get_subscription_count() >= 1)
        clean = clean_forces()
        table = UnitStressTable.load(small_table)
        ids = (table.element_ids.tolist(), table.point_labels.tolist(), table.labels())
        bad_forces, bad_stress = 0, 0

        def publish(msg, hostile=False):
            nonlocal bad_forces
            forces_pub.publish(msg)
            bad_forces += hostile
            executor.spin_once(timeout_sec=0.001)

        for k, block in enumerate(clean):
            if k == 3:
                publish(force_msg(10 ** 9, clean[4]), hostile=True)            # absurd jump
                publish(force_msg(2 ** 63, clean[4]), hostile=True)            # and the one of the issue
            if k == 6:
                publish(force_msg(5, clean[5]), hostile=True)                  # repeat
            if k == 9:
                for j in range(4):                                            # resend from 0
                    publish(force_msg(j, clean[j]), hostile=True)
            if k == 12:
                nan = block.copy()
                nan[7, 2] = np.nan
                publish(force_msg(12, nan), hostile=True)                     # bad content, next sequence
                publish(force_msg(12, block[:-1], n_samples=N_SAMPLES), hostile=True)  # short data, next sequence
            if k == 15:
                publish(force_msg(15, block * 1e7), hostile=True)             # extreme forces, next sequence
            if k == 18:
                stress_pub.publish(stress_msg(18, np.full((N_SAMPLES, len(ids[0])), 1e15), *ids))
                stress_pub.publish(stress_msg(2 ** 63, np.zeros((N_SAMPLES, len(ids[0]))), *ids))
                bad_stress += 2
            publish(force_msg(k, block))
        assert spin_until(executor, lambda: fatigue.blocks_received == N_BLOCKS + bad_stress, 60.0)
        mon = fatigue.monitor
        assert (stress.blocks_accepted, stress.blocks_rejected) == (N_BLOCKS, bad_forces)
        assert (mon.blocks_accepted, mon.blocks_rejected, mon.sequence_gaps) == (N_BLOCKS, bad_stress, 0)
        assert mon.rejections["implausible"] == 1 and mon.rejections["jump"] == 1
        # The damage of the clean history, by the libraries in one piece.
        expected = damage_table(table.superpose(np.vstack(clean), "signed_von_mises"), mon.model)
        assert np.all(expected.damage_with_residue > 0)
        snap = mon.snapshot()
        np.testing.assert_allclose(snap["damage_with_residue"], expected.damage_with_residue, rtol=1e-12, atol=0)
        np.testing.assert_allclose(snap["damage_closed"], expected.damage_closed, rtol=1e-12, atol=0)
        assert mon.distance_m == pytest.approx(20.0 * N_BLOCKS * N_SAMPLES * DT, rel=1e-12)
        # A restarted source (a new run) after all this is accepted at once.
        publish(force_msg(0, clean[0], run_id="a-new-run"))
        assert spin_until(executor, lambda: mon.blocks_accepted == N_BLOCKS + 1)
    finally:
        executor.shutdown()
        for node in (stress, fatigue, peer):
            node.destroy_node()


@pytest.mark.slow
def test_a_dirty_bag_gives_the_same_damage_replayed_and_offline(ros_domain_id, tmp_path, make_config,
                                                               assert_same_damage):
    """A recording with a restarted source (a second run), a repeat, a resend from 0 and a jump:
    replayed through the graph (blocks keep their recorded identity) and read by ``bogie life``,
    the same rules count the same blocks, so the damage is the same."""
    from rclpy.serialization import serialize_message

    from bogie_bringup.life_cli import life
    from bogie_recording import BagWriter, TopicInfo, full_message_definition
    from bogie_bringup.run_cli import run_graph

    clean = clean_forces()
    sent = ([(k, RUN) for k in range(10)] + [(5, RUN), (0, RUN), (1, RUN), (10 ** 9, RUN)]
            + [(k - 10, "second-run") for k in range(10, N_BLOCKS)])
    bag = tmp_path / "dirty"
    writer = BagWriter(str(bag))
    kind = "bogie_msgs/msg/ForceBlock"
    writer.add_topic(TopicInfo("/bogie/forces", kind, full_message_definition(kind), True))
    for i, (sequence, run) in enumerate(sent):
        block = clean[sequence + 10 if run != RUN else min(sequence, N_BLOCKS - 1)]
        msg = force_msg(sequence, block, run_id=run)
        msg.header.stamp.sec = 1000 + i // 10
        msg.header.stamp.nanosec = (i % 10) * 100_000_000
        writer.write("/bogie/forces", serialize_message(msg), 10 ** 18 + i * 10 ** 8)
    writer.close()
    config = make_config(tmp_path / "replay.yaml", source="replay_node",
                         source_params={"file": str(bag), "rate": 0.0, "wait_for_subscribers": 2})
    replayed = run_graph(config, domain_id=ros_domain_id, quiet=True, timeout_s=300)
    offline = life(bag, config)
    assert (replayed.blocks_accepted, offline.blocks_accepted) == (N_BLOCKS, N_BLOCKS)
    assert offline.blocks_rejected == 4 and offline.sequence_gaps == 0
    assert_same_damage(replayed, offline)
    assert replayed.distance_m == pytest.approx(offline.distance_m, rel=1e-12)
