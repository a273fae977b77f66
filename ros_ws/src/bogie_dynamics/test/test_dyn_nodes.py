"""Node tests (launch-free): the nodes are built in-process and spun with an rclpy executor on
the test's own context (conftest.py: ros_context)."""
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (rclpy) not on the path: source env.sh")
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from bogie_dynamics.errors import DynamicsInputError, ForceLogError  # noqa: E402

G = 9.81


def params(**values):
    return [Parameter(k, value=v) for k, v in values.items()]


def spin_collect(ctx, node, topics, until, timeout=20.0):
    from bogie_msgs.msg import ContactForceBlock, ForceBlock
    from rosgraph_msgs.msg import Clock

    listener = rclpy.create_node("listener", context=ctx)
    got = {t: [] for t in topics}
    types = {"/clock": Clock, "/bogie/contact_forces": ContactForceBlock}
    for t in topics:
        listener.create_subscription(types.get(t, ForceBlock), t, got[t].append, 1000)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(listener)
    end = time.monotonic() + timeout
    while time.monotonic() < end and not until(got):
        ex.spin_once(timeout_sec=0.05)
    ex.shutdown()
    listener.destroy_node()
    node.destroy_node()
    return got


def test_dynamics_node_publishes_static_forces_on_a_perfect_rail(ros_context):
    from bogie_dynamics.dynamics_node import DynamicsNode

    node = DynamicsNode(context=ros_context, parameter_overrides=params(
        block_size=50, pacing="as_fast_as_possible", duration_s=0.02, bogie="trailing", publish_clock=True,
        speed_m_s=20.0, wait_for_subscribers=1))
    got = spin_collect(ros_context, node, ["/bogie/forces", "/bogie/contact_forces", "/clock"],
                       lambda g: len(g["/bogie/forces"]) >= 4 and len(g["/bogie/contact_forces"]) >= 4
                       and len(g["/clock"]) >= 4 and node.finished)
    forces = got["/bogie/forces"]
    assert [m.sequence for m in forces] == [0, 1, 2, 3]
    assert {(m.source_name, m.run_id) for m in forces} == {("/dynamics_node", node.run_id)}
    assert [(m.run_id, m.sequence) for m in got["/bogie/contact_forces"]] == [(node.run_id, i) for i in range(4)]
    assert forces[0].header.frame_id == "trailing_bogie"
    assert list(forces[0].channel_names) == ["primary_front_left", "primary_rear_left", "secondary_left",
                                             "primary_front_right", "primary_rear_right", "secondary_right"]
    assert forces[1].header.stamp.nanosec == pytest.approx(51e-4 * 1e9, abs=10)
    assert forces[1].distance_m == pytest.approx(20.0 * 51e-4)
    data = np.concatenate([np.reshape(m.data_n, (m.n_samples, 6)) for m in forces])
    assert data.shape == (200, 6)
    # Table 8.2: primary = (M_c/8 + M_b/4) g, secondary = M_c/4 g (weight shares, perfect rail;
    # at 20 m/s the sleeper-passing amplitude of the contact force is 0.3 %)
    np.testing.assert_allclose(data[:, [0, 1, 3, 4]], G * (40500 / 8 + 2000 / 4), rtol=2e-3)
    np.testing.assert_allclose(data[:, [2, 5]], G * 40500 / 4, rtol=2e-3)
    contact = np.concatenate([np.reshape(m.data_n, (m.n_samples, 4)) for m in got["/bogie/contact_forces"]])
    np.testing.assert_allclose(contact, G * (40500 / 8 + 2000 / 4 + 1900 / 2), rtol=4e-3)
    assert got["/clock"] and got["/clock"][-1].clock.nanosec == pytest.approx(0.02e9, abs=10)


def test_dynamics_node_right_rail_and_impact(ros_context):
    from bogie_dynamics.dynamics_node import DynamicsNode

    node = DynamicsNode(context=ros_context, parameter_overrides=params(
        block_size=200, pacing="as_fast_as_possible", duration_s=0.08, speed_m_s=15.0,
        irregularities="[{type: indentation, position_m: 0.5, length_m: 0.15, depth_m: 0.006}]",
        right_irregularities="[{type: random, spectrum: fra6}]"))
    got = spin_collect(ros_context, node, ["/bogie/forces", "/bogie/contact_forces"],
                       lambda g: len(g["/bogie/contact_forces"]) >= 4 and node.finished)
    contact = np.concatenate([np.reshape(m.data_n, (m.n_samples, 4)) for m in got["/bogie/contact_forces"]])
    assert contact[:, 0].min() == 0.0 and contact[:, 0].max() > 3e5   # loss of contact, then P1
    # Contact forces travel as float32 whole newtons: within 0.5 N of the float64 model.
    from bogie_dynamics.force_source import SimulatedForceSource, parse_irregularities
    model = SimulatedForceSource(None, 15.0, parse_irregularities(
        "[{type: indentation, position_m: 0.5, length_m: 0.15, depth_m: 0.006}]", 0))
    exact = np.vstack([model.advance(200)[1].data_n for _ in range(4)])
    assert got["/bogie/contact_forces"][0].data_n.typecode == "f"
    assert np.array_equal(contact, np.rint(contact)) and np.abs(contact - exact).max() <= 0.5
    forces = np.concatenate([np.reshape(m.data_n, (m.n_samples, 6)) for m in got["/bogie/forces"]])
    assert not np.allclose(forces[:, 0], forces[:, 3])                # the right rail differs


@pytest.mark.parametrize("overrides, message", [
    (dict(bogie="middle"), "bogie"),
    (dict(speed_m_s=900.0), "critical speed"),
    (dict(speed_m_s=2000.0), r"speed_m_s: 2000.0 is out of range \[0, 1000\]"),
    (dict(block_size=0), r"block_size: 0 is out of range \[1, 1e\+07\]"),
    (dict(pacing="sometimes"), "pacing"),
    (dict(sped_m_s=3.0), "sped_m_s: unknown parameter of dynamics_node; did you mean speed_m_s?"),
    (dict(irregularities="[{type: indentation, position_m: 1, length_m: 0.1}]"), "irregularities: entry 1"),
])
def test_dynamics_node_bad_parameters(ros_context, overrides, message):
    from bogie_dynamics.dynamics_node import DynamicsNode

    with pytest.raises(ValueError, match=message):
        DynamicsNode(context=ros_context, parameter_overrides=params(**overrides))


def test_dynamics_node_bad_config_file_names_file_and_line(ros_context, tmp_path):
    from importlib import resources

    from bogie_dynamics.dynamics_node import DynamicsNode

    text = resources.files("bogie_dynamics").joinpath("config", "table_8_2.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("sleeper_mass_kg: 118.5", "sleeper_mass_kg: 0"))
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if "sleeper_mass_kg: 0" in l)
    with pytest.raises(DynamicsInputError, match=rf"bad\.yaml:{line}: track\.sleeper_mass_kg: must be > 0"):
        DynamicsNode(context=ros_context, parameter_overrides=params(config_file=str(bad)))


def write_csv(path, n=10, t0=1000.0, period=1e-3):
    rows = ["time [s],primary_front_left [kN],secondary_left [kN]"]
    rows += [f"{t0 + i * period:.6f},{50 + i},{99 + i}" for i in range(n)]
    path.write_text("\n".join(rows) + "\n")


def test_replay_node_csv_keeps_original_stamps(ros_context, tmp_path):
    from bogie_dynamics.replay_node import ReplayNode, csv_run_id

    log = tmp_path / "run.csv"
    write_csv(log)
    node = ReplayNode(context=ros_context, parameter_overrides=params(file=str(log), block_size=4, rate=0.0))
    assert node.timer.timer_period_ns == 5_000_000   # as fast as possible: ros_blocks.ASAP_TICK_S
    got = spin_collect(ros_context, node, ["/bogie/forces"], lambda g: len(g["/bogie/forces"]) >= 3)
    msgs = got["/bogie/forces"]
    assert [m.n_samples for m in msgs] == [4, 4, 2]
    assert msgs[0].header.stamp.sec == 1000 and msgs[1].header.stamp.nanosec == pytest.approx(4e6, abs=1e3)
    np.testing.assert_allclose(np.reshape(msgs[2].data_n, (2, 2)), [[58e3, 107e3], [59e3, 108e3]])
    assert [m.sequence for m in msgs] == [0, 1, 2]
    # A CSV log is one run whose id follows from its content: replaying it again is the same run.
    assert {(m.source_name, m.run_id) for m in msgs} == {("/replay_node", csv_run_id(str(log), 4))}
    assert csv_run_id(str(log), 4) != csv_run_id(str(log), 5)


def test_replay_node_replays_the_blocks_its_check_read_while_they_are_small(ros_context, tmp_path, monkeypatch):
    """A log whose samples fit KEEP_PARSED_BYTES is parsed once, at the start's check (the file
    can go afterwards); a larger one is read again as it is replayed: the same blocks."""
    from bogie_dynamics import replay_node

    log = tmp_path / "run.csv"
    write_csv(log, n=30)
    replayed = {}
    for keep_bytes in (2 ** 20, 8):
        monkeypatch.setattr(replay_node, "KEEP_PARSED_BYTES", keep_bytes)
        node = replay_node.ReplayNode(context=ros_context, parameter_overrides=params(file=str(log), block_size=4,
                                                                                       rate=0.0))
        if keep_bytes > 8:
            moved = log.rename(tmp_path / "gone.csv")
        got = spin_collect(ros_context, node, ["/bogie/forces"], lambda g: len(g["/bogie/forces"]) >= 8)
        replayed[keep_bytes] = [(m.sequence, m.header.stamp.nanosec, list(m.data_n)) for m in got["/bogie/forces"]]
        if keep_bytes > 8:
            moved.rename(log)
        node.destroy_node()
    assert len(replayed[8]) == 8 and replayed[2 ** 20] == replayed[8]
    assert replayed[8][7][2][-2:] == [79e3, 128e3]   # the last row: 50 + 29 kN, 99 + 29 kN

def test_replay_node_paces_to_the_log_time(ros_context, tmp_path):
    from bogie_dynamics.replay_node import ReplayNode

    log = tmp_path / "slow.csv"
    write_csv(log, n=41, period=0.01)        # 0.4 s of log
    node = ReplayNode(context=ros_context, parameter_overrides=params(file=str(log), block_size=10, rate=2.0))
    assert node.timer.timer_period_ns == 50_000_000   # a tick per block: 10 samples x 10 ms at 2x
    start = time.monotonic()
    got = spin_collect(ros_context, node, ["/bogie/forces"], lambda g: len(g["/bogie/forces"]) >= 5)
    assert len(got["/bogie/forces"]) == 5
    assert time.monotonic() - start >= 0.19   # last block at log time 0.4 s, at 2x: 0.2 s


def test_replay_node_bad_csv_names_file_and_line(ros_context, tmp_path):
    from bogie_dynamics.replay_node import ReplayNode

    log = tmp_path / "bad.csv"
    write_csv(log)
    lines = log.read_text().splitlines()
    lines[6] = lines[4]                        # time goes back at line 7
    log.write_text("\n".join(lines) + "\n")
    with pytest.raises(ForceLogError, match=r"bad\.csv:7: time .* does not increase"):
        ReplayNode(context=ros_context, parameter_overrides=params(file=str(log)))
    with pytest.raises(DynamicsInputError, match="file: no log file"):
        ReplayNode(context=ros_context)


def test_console_entry_point_reports_bad_parameter(ros_domain_id):
    import os
    import subprocess
    import sys

    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain_id))
    package_dir = str(__import__("pathlib").Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = package_dir + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-m", "bogie_dynamics.dynamics_node", "--ros-args", "-p",
                          "speed_m_s:=2000.0"], capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode == 2
    assert out.stderr == ("dynamics_node: error: command line: dynamics_node: speed_m_s: 2000.0 is out of "
                          "range [0, 1000]\n")
    out = subprocess.run([sys.executable, "-m", "bogie_dynamics.dynamics_node", "--ros-args", "-p",
                          "speed_m_s:=900.0"], capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode == 2
    assert out.stderr.startswith("dynamics_node: error: speed: ") and "critical speed" in out.stderr


def test_dynamics_node_counters_for_the_graph_runner(ros_context):
    from bogie_dynamics.dynamics_node import DynamicsNode

    node = DynamicsNode(context=ros_context, parameter_overrides=params(
        pacing="as_fast_as_possible", duration_s=0.25))
    got = spin_collect(ros_context, node, ["/bogie/forces"], lambda g: node.finished and len(g["/bogie/forces"]) >= 3)
    assert node.finished and node.blocks_published == 3            # 1000-sample blocks, the last 500
    assert [m.n_samples for m in got["/bogie/forces"]] == [1000, 1000, 500]


def test_replay_node_mcap_with_channel_map(ros_context, tmp_path, force_block_msgdef):
    """A rosbag2-style MCAP written by mcap-ros2-support with foreign channel names: replayed
    with the mapping, original stamps and frame ids kept."""
    from mcap_ros2.writer import Writer

    from bogie_dynamics.replay_node import ReplayNode

    path = tmp_path / "measured.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        schema = w.register_msgdef("bogie_msgs/msg/ForceBlock", force_block_msgdef)
        for i in range(3):
            w.write_message("/measured/forces", schema, {
                "header": {"stamp": {"sec": 50, "nanosec": i * 100_000_000}, "frame_id": "trailing_bogie"},
                "sequence": 7 + i, "sample_period_s": 0.05, "n_samples": 2, "channel_names": ["a", "b"],
                "data_n": [1.0 + i, 2.0, 3.0, 4.0], "speed_m_s": 12.0, "distance_m": 1.2 * i},
                log_time=50 * 10 ** 9 + i * 10 ** 8)
        w.finish()
    node = ReplayNode(context=ros_context, parameter_overrides=params(
        file=str(path), topic="/measured/forces", rate=0.0,
        channel_map="{a: primary_front_left, b: secondary_left}"))
    got = spin_collect(ros_context, node, ["/bogie/forces"], lambda g: len(g["/bogie/forces"]) >= 3)
    msgs = got["/bogie/forces"]
    # The recorded sequence; a recording made without run ids is one legacy run.
    assert [(m.run_id, m.sequence) for m in msgs] == [("legacy-0", 7), ("legacy-0", 8), ("legacy-0", 9)]
    assert [m.header.stamp.nanosec for m in msgs] == [0, 100_000_000, 200_000_000]
    assert msgs[0].header.frame_id == "trailing_bogie"
    assert list(msgs[2].channel_names) == ["primary_front_left", "secondary_left"]
    assert list(msgs[2].data_n) == [3.0, 2.0, 3.0, 4.0]
    assert node.finished and node.blocks_published == 3


def test_replay_node_plays_a_recording_cut_short_up_to_its_last_chunk(ros_context, tmp_path, force_block_msgdef):
    """A recorder killed mid-file leaves no summary: the replay plays the complete chunks (one
    block each here), keeps their recorded identity, and says where the file was cut."""
    from mcap_ros2.writer import Writer

    from bogie_dynamics.replay_node import ReplayNode

    path = tmp_path / "killed.mcap"
    with path.open("wb") as f:
        w = Writer(f, chunk_size=64)                    # every message closes its own chunk
        schema = w.register_msgdef("bogie_msgs/msg/ForceBlock", force_block_msgdef)
        for i in range(6):
            w.write_message("/bogie/forces", schema, {
                "header": {"stamp": {"sec": 50 + i, "nanosec": 0}, "frame_id": "leading_bogie"},
                "source_name": "/dynamics_node", "run_id": "run-9", "sequence": i, "sample_period_s": 0.05,
                "n_samples": 2, "channel_names": ["primary_front_left", "secondary_left"],
                "data_n": [1.0 + i, 2.0, 3.0, 4.0], "speed_m_s": 12.0, "distance_m": 1.2 * i},
                log_time=(50 + i) * 10 ** 9)
        w.finish()
    data = path.read_bytes()
    path.write_bytes(data[:int(len(data) * 0.3)])          # no footer, no summary, a cut chunk
    node = ReplayNode(context=ros_context, parameter_overrides=params(file=str(path), rate=0.0,
                                                                      wait_for_subscribers=1))
    got = spin_collect(ros_context, node, ["/bogie/forces"],
                       lambda g: node.finished and len(g["/bogie/forces"]) >= node.blocks_published)
    msgs = got["/bogie/forces"]
    assert 0 < len(msgs) == node.blocks_published < 6
    assert [(m.run_id, m.sequence) for m in msgs] == [("run-9", i) for i in range(len(msgs))]


def test_parameters_are_described_and_read_only(ros_context, tmp_path):
    from bogie_dynamics.dynamics_node import DynamicsNode
    from bogie_dynamics.replay_node import ReplayNode

    log = tmp_path / "forces.csv"
    write_csv(log)
    for node in (DynamicsNode(context=ros_context), ReplayNode(context=ros_context, parameter_overrides=params(
            file=str(log)))):
        names = [n for n in node._parameters if n != "use_sim_time"]
        assert len(names) >= 7
        for descriptor in node.describe_parameters(names):
            assert descriptor.description and descriptor.read_only, descriptor.name
        node.destroy_node()
