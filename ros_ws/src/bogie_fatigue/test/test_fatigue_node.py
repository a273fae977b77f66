"""fatigue_node: in-process with an executor, and a real SIGKILL / restart of a node process.

Expected damage comes from the library fed the same samples in one piece
(``damage.damage_table``): streaming is exact for any block split, so the node must agree
to the last bit.
"""
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (rclpy) is not on the path: source env.sh")
bogie_msgs = pytest.importorskip("bogie_msgs.msg", reason="bogie_msgs is not built: make build")

from bogie_msgs.srv import GetFatigueState, ResetFatigue  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from bogie_fatigue import checkpoint, damage  # noqa: E402
from bogie_common.qos import BLOCK_QOS, STATE_QOS  # noqa: E402
from bogie_common.testing import spin_until  # noqa: E402
from bogie_fatigue.fatigue_node import FatigueNode  # noqa: E402
from bogie_fatigue.model_config import build_model  # noqa: E402

N_HOT, N_SAMPLES, DT = 6, 120, 1e-3
MODEL = {"sn.continuation": "haibach"}      # every cycle damages: a strict comparison


def stress_blocks(n_blocks, seed=0):
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal((n_blocks * N_SAMPLES, N_HOT))
    smooth = np.cumsum(noise, axis=0)                                    # random walk
    wiggle = np.apply_along_axis(lambda c: np.convolve(c, np.ones(6) / 6, mode="same"), 0, noise)
    y = smooth / np.abs(smooth).max(axis=0) + wiggle / np.abs(wiggle).max(axis=0)
    x = 60e6 + 170e6 * y
    return [x[i * N_SAMPLES:(i + 1) * N_SAMPLES] for i in range(n_blocks)]


def message(seq, block, element_ids=None, run_id="run-1"):
    msg = bogie_msgs.StressBlock()
    msg.header.frame_id = "leading_bogie"
    msg.header.stamp.sec = seq
    msg.run_id, msg.sequence = "stress-run", seq
    msg.source_name, msg.source_run_id, msg.source_sequence = "/dynamics_node", run_id, seq
    msg.sample_period_s = DT
    msg.n_samples = block.shape[0]
    msg.element_ids = list(element_ids or range(100, 100 + N_HOT))
    msg.points_joined = "\n".join(["centroid"] * N_HOT)
    msg.labels_joined = "\n".join(f"hotspot {i}" for i in range(N_HOT))
    msg.measure = "signed_von_mises"
    msg.data_pa = block.ravel().tolist()
    msg.speed_m_s = 25.0
    msg.distance_m = 25.0 * seq * N_SAMPLES * DT
    return msg


def call(executor, client, request, timeout_s=20.0, attempts=1):
    """Call a service; with ``attempts`` > 1 resend when unanswered (a server just (re)started
    may not have been matched when the first request went out)."""
    assert client.wait_for_service(timeout_sec=timeout_s), f"service {client.srv_name} not available"
    for _ in range(attempts):
        future = client.call_async(request)
        if spin_until(executor, future.done, timeout_s):
            return future.result()
    raise AssertionError(f"no answer from {client.srv_name}")


def stress_peer(context, node):
    """(peer node, executor spinning both, the peer's StressBlock publisher matched with the node,
    the diagnostics the peer receives)."""
    peer = rclpy.create_node("fatigue_test_peer", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(peer)
    pub = peer.create_publisher(bogie_msgs.StressBlock, "/bogie/stress", BLOCK_QOS)
    diags = []
    peer.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    assert spin_until(executor, lambda: pub.get_subscription_count() > 0)
    return peer, executor, pub, diags


def test_node_in_process(ros_context, tmp_path):
    ckpt = tmp_path / "fatigue.ckpt"
    node = FatigueNode(context=ros_context, parameter_overrides=[
        Parameter("checkpoint.path", value=str(ckpt)), Parameter("checkpoint.every_blocks", value=4),
        Parameter("publish_rate_hz", value=20.0), Parameter("damage.warn", value=1e-12),
        Parameter("sn.continuation", value="haibach")])
    peer, executor, pub, diags = stress_peer(ros_context, node)
    try:
        states = []
        peer.create_subscription(bogie_msgs.FatigueState, "/bogie/fatigue_state", states.append, STATE_QOS)
        get = peer.create_client(GetFatigueState, "/fatigue_node/get_state")
        reset = peer.create_client(ResetFatigue, "/fatigue_node/reset")
        bl = stress_blocks(10)
        for i, b in enumerate(bl):
            pub.publish(message(i, b))
        bad = bl[0].copy()
        bad[5, 2] = np.nan
        pub.publish(message(10, bad))                                  # NaN: rejected
        pub.publish(message(9, bl[9]))                                 # duplicate: rejected
        pub.publish(message(10, bl[0], element_ids=range(200, 200 + N_HOT)))   # other hotspots: rejected
        assert spin_until(executor, lambda: node.blocks_received == 13)
        expected = damage.damage_table(np.vstack(bl), build_model(MODEL))
        assert np.all(expected.damage_closed > 0)
        resp = call(executor, get, GetFatigueState.Request(write_checkpoint=True))
        st = resp.state
        np.testing.assert_array_equal(np.array(st.damage_with_residue), expected.damage_with_residue)
        np.testing.assert_array_equal(np.array(st.damage_closed), expected.damage_closed)
        np.testing.assert_array_equal(np.array(st.cycles_counted), expected.cycles_counted)
        assert (st.last_sequence, st.blocks_accepted, st.blocks_rejected) == (9, 10, 3)
        assert (st.last_source_name, st.last_run_id, st.blocks_missing) == ("/dynamics_node", "run-1", 0)
        assert st.distance_m == pytest.approx(25.0 * 10 * N_SAMPLES * DT)
        assert st.critical_index == int(np.argmax(expected.damage_with_residue))
        assert list(st.element_ids) == list(range(100, 100 + N_HOT))
        assert resp.checkpoint_path == str(ckpt) and ckpt.exists()
        assert spin_until(executor, lambda: any(s.blocks_accepted == 10 for s in states))
        assert spin_until(executor, lambda: any(d.status[0].level == DiagnosticStatus.ERROR for d in diags))
        last = [d for d in diags if d.status[0].name.startswith("fatigue_node")][-1].status[0]
        values = {kv.key: kv.value for kv in last.values}
        assert values["rejected_non_finite"] == "1" and values["rejected_repeat"] == "1"
        assert values["rejected_hotspot_set"] == "1"
        # reset: the old checkpoint is kept as .bak, a new hotspot set is accepted
        r = call(executor, reset, ResetFatigue.Request(reason="frame repaired"))
        assert r.success and (tmp_path / "fatigue.ckpt.bak").exists()
        pub.publish(message(0, bl[0], element_ids=range(200, 200 + N_HOT)))
        assert spin_until(executor, lambda: node.monitor.blocks_accepted == 1)
        st = call(executor, get, GetFatigueState.Request()).state
        assert list(st.element_ids) == list(range(200, 200 + N_HOT)) and st.blocks_rejected == 0
    finally:
        executor.shutdown()
        node.destroy_node()
        peer.destroy_node()


def test_bytes_that_are_no_stress_block_are_refused_and_the_damage_is_unchanged(ros_context):
    """The stress blocks are taken as CDR bytes: bytes cut short, of another encapsulation or with
    a count past their end are each a refused block (reason ``shape``, on /diagnostics); the good
    blocks around them give the library's damage bit for bit."""
    from rclpy.serialization import serialize_message
    node = FatigueNode(context=ros_context, parameter_overrides=[Parameter("sn.continuation", value="haibach")])
    peer, executor, pub, diags = stress_peer(ros_context, node)
    try:
        bl = stress_blocks(3, seed=4)
        data = serialize_message(message(1, bl[1]))
        past_end = bytearray(data)
        n_at = data.index(b"stress-run") - 4
        past_end[n_at:n_at + 4] = (10 ** 7).to_bytes(4, "little")
        pub.publish(message(0, bl[0]))
        for payload in (data[:len(data) // 2], b"\x00\x03\x00\x00" + data[4:], bytes(past_end)):
            pub.publish(payload)                                 # published as they are
        pub.publish(data)
        pub.publish(message(2, bl[2]))
        assert spin_until(executor, lambda: node.blocks_received == 6)
        mon = node.monitor
        assert (mon.blocks_accepted, mon.blocks_rejected, mon.rejections["shape"]) == (3, 3, 3)
        assert "stress block refused" in mon.last_rejection
        expected = damage.damage_table(np.vstack(bl), build_model(MODEL))
        np.testing.assert_array_equal(mon.snapshot()["damage_with_residue"], expected.damage_with_residue)
        assert spin_until(executor, lambda: any("3 block(s) rejected" in d.status[0].message for d in diags
                                                 if d.status[0].name.startswith("fatigue_node")))
    finally:
        executor.shutdown()
        node.destroy_node()
        peer.destroy_node()


def test_node_refuses_checkpoint_of_other_model(ros_context, tmp_path):
    ckpt = tmp_path / "fatigue.ckpt"
    node = FatigueNode(context=ros_context, parameter_overrides=[Parameter("checkpoint.path", value=str(ckpt))])
    node.monitor.accept(0, ([1], ["z1"], ["a"]), np.array([1e6, 2e6, 0.0]), 3, DT)
    node.write_checkpoint()
    node.destroy_node()
    with pytest.raises(ValueError, match="other fatigue model parameters"):
        FatigueNode(context=ros_context, parameter_overrides=[Parameter("checkpoint.path", value=str(ckpt)),
                                                              Parameter("sn.reliability", value=0.9)])
    again = FatigueNode(context=ros_context, parameter_overrides=[
        Parameter("checkpoint.path", value=str(ckpt)), Parameter("sn.reliability", value=0.9),
        Parameter("checkpoint.reset_on_start", value=True)])
    assert again.monitor.blocks_accepted == 0 and (tmp_path / "fatigue.ckpt.bak").exists()
    again.destroy_node()


class NodeProcess:
    """fatigue_node in a subprocess; ``ready()`` once it logged its start line."""

    def __init__(self, ckpt, domain_id):
        self.lines = []
        self.proc = start_node(ckpt, domain_id)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stderr:
            self.lines.append(line.decode(errors="replace"))

    def ready(self, timeout_s=60.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and self.proc.poll() is None:
            if any("S-N:" in line for line in self.lines):
                return True
            time.sleep(0.05)
        raise AssertionError(f"fatigue_node did not start: {''.join(self.lines)}")


def start_node(ckpt, domain_id):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    return subprocess.Popen([sys.executable, "-m", "bogie_fatigue.fatigue_node", "--ros-args",
                             "-p", f"checkpoint.path:={ckpt}", "-p", "checkpoint.every_blocks:=3",
                             "-p", "checkpoint.interval_s:=0.0", "-p", "publish_rate_hz:=2.0",
                             "-p", "sn.continuation:=haibach"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_sigkill_restart_equals_uninterrupted_run(ros_context, ros_domain_id, tmp_path, seed):
    rng = np.random.default_rng(seed)
    bl = stress_blocks(40, seed=seed)
    expected = damage.damage_table(np.vstack(bl), build_model(MODEL))
    ckpt = tmp_path / "fatigue.ckpt"
    peer = rclpy.create_node("kill_test_peer", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(peer)
    pub = peer.create_publisher(bogie_msgs.StressBlock, "/bogie/stress", BLOCK_QOS)
    get = peer.create_client(GetFatigueState, "/fatigue_node/get_state")
    node = NodeProcess(ckpt, ros_domain_id)
    try:
        node.ready()
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 30.0)
        kill_after = int(rng.integers(8, 30))
        for i, b in enumerate(bl[:kill_after]):
            pub.publish(message(i, b))
            executor.spin_once(timeout_sec=0.005)
            if i == 3:                                    # the first checkpoint (after block 2) is on disk
                assert spin_until(executor, lambda: checkpoint.blocks_accepted(ckpt) >= 3, 30.0)
        time.sleep(float(rng.uniform(0.0, 0.3)))          # an arbitrary moment, mid-stream
        node.proc.send_signal(signal.SIGKILL)
        assert node.proc.wait(timeout=10) == -signal.SIGKILL
        node = NodeProcess(ckpt, ros_domain_id)
        node.ready()
        st = call(executor, get, GetFatigueState.Request(), timeout_s=3.0, attempts=20).state
        resumed = st.blocks_accepted
        assert 3 <= resumed <= kill_after         # resumed from a checkpoint (every 3 blocks), not from 0
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0, 30.0)
        # Upstream resends everything from block 0 (same run): what the checkpoint holds is refused
        # as repeats, what was lost with the kill is counted once.
        for i in range(len(bl)):
            pub.publish(message(i, bl[i]))
            executor.spin_once(timeout_sec=0.002)

        def done():
            return call(executor, get, GetFatigueState.Request(), 3.0, 5).state.last_sequence == len(bl) - 1
        assert spin_until(executor, done, 60.0)
        st = call(executor, get, GetFatigueState.Request(), 3.0, 5).state
        assert st.blocks_accepted == len(bl) and st.blocks_rejected == resumed
        np.testing.assert_array_equal(np.array(st.damage_with_residue), expected.damage_with_residue)
        np.testing.assert_array_equal(np.array(st.damage_closed), expected.damage_closed)
        np.testing.assert_array_equal(np.array(st.cycles_counted), expected.cycles_counted)
        node.proc.send_signal(signal.SIGTERM)                 # clean shutdown writes the checkpoint
        assert node.proc.wait(timeout=20) == 0, "".join(node.lines)
        assert ckpt.exists()
    finally:
        if node.proc.poll() is None:
            node.proc.kill()
            node.proc.wait()
        executor.shutdown()
        peer.destroy_node()
