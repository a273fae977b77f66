"""stress_node in-process: force blocks in, stress blocks out equal to the library's.

The table is built from the MYSTRAN linearity model (subcases A, B); the node follows
two hotspots. Bad blocks (missing/extra channel, NaN, wrong shape) each produce an ERROR
status on /diagnostics and no stress block; the next good block is still served.
"""
from __future__ import annotations

import contextlib
from types import SimpleNamespace

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 (rclpy) is not on the path: source env.sh")
bogie_msgs = pytest.importorskip("bogie_msgs.msg", reason="bogie_msgs is not built: make build")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from bogie_common.testing import spin_until  # noqa: E402
from bogie_stress import UnitStressTable  # noqa: E402
from bogie_stress.stress_node import StressNode  # noqa: E402

CHANNELS = {"A": {"subcase": 1, "unit_load": 1000.0}, "B": {"subcase": 2, "unit_load": 1000.0}}
HOTSPOTS = ["1:centroid", "20:z1"]


@pytest.fixture
def table_file(run_mystran, mixed_model, tmp_path):
    _bdf, op2, _f06 = run_mystran(mixed_model(), "node")
    path = tmp_path / "table.npz"
    UnitStressTable.from_op2(op2, CHANNELS).save(path)
    return path


def force_block(sequence, channels, forces, n_samples=None, run_id="run-1"):
    block = bogie_msgs.ForceBlock()
    block.header.frame_id = "leading_bogie"
    block.header.stamp.sec = 100 + sequence % 1000
    block.source_name, block.run_id = "/dynamics_node", run_id
    block.sequence = sequence
    block.sample_period_s = 0.002
    block.n_samples = len(forces) if n_samples is None else n_samples
    block.channel_names = list(channels)
    block.data_n = np.asarray(forces, dtype=float).ravel().tolist()
    block.speed_m_s = 20.0
    block.distance_m = 1.5 * sequence
    return block


@contextlib.contextmanager
def stress_graph(context, table_file, **parameters):
    """A StressNode (``table_path`` = table_file, further parameters as given) and a peer
    that publishes force blocks and collects stress blocks and diagnostics, matched."""
    node = StressNode(context=context, parameter_overrides=[Parameter("table_path", value=str(table_file))] + [
        Parameter(name, value=value) for name, value in parameters.items()])
    peer = rclpy.create_node("peer", context=context)
    graph = SimpleNamespace(node=node, received=[], diagnostics=[], envelopes=[],
                            pub=peer.create_publisher(bogie_msgs.ForceBlock, "/bogie/forces", 100),
                            executor=SingleThreadedExecutor(context=context))
    peer.create_subscription(bogie_msgs.StressBlock, "/bogie/stress", graph.received.append, 100)
    peer.create_subscription(DiagnosticArray, "/diagnostics", graph.diagnostics.append, 100)
    peer.create_subscription(bogie_msgs.StressEnvelope, "/bogie/stress_envelope", graph.envelopes.append, 100)
    graph.executor.add_node(node)
    graph.executor.add_node(peer)
    try:
        assert spin_until(graph.executor, lambda: graph.pub.get_subscription_count() > 0)
        assert spin_until(graph.executor, lambda: node.count_publishers("/bogie/forces") > 0)
        yield graph
    finally:
        graph.executor.shutdown()
        node.destroy_node()
        peer.destroy_node()


def test_force_blocks_in_stress_blocks_out(ros_context, table_file):
    with stress_graph(ros_context, table_file, hotspots=HOTSPOTS, measure="max_principal") as graph:
        received, diagnostics = graph.received, graph.diagnostics
        rng = np.random.default_rng(7)
        good = [rng.normal(scale=5e4, size=(50, 2)) + 4e4 for _ in range(2)]
        # Block 1 lists the channels in the other order: the node must reorder columns.
        blocks = [force_block(0, ["A", "B"], good[0]),
                  force_block(1, ["B", "A"], good[1][:, ::-1]),
                  force_block(2, ["A"], good[0][:, :1]),                      # missing B
                  force_block(3, ["A", "B", "C"], np.zeros((4, 3))),          # extra C
                  force_block(4, ["A", "B"], np.full((3, 2), np.nan)),        # NaN
                  force_block(5, ["A", "B"], np.zeros((3, 2)), n_samples=4),  # shape
                  force_block(6, ["A", "B"], good[0])]                        # still served
        for block in blocks:
            graph.pub.publish(block)
        assert spin_until(graph.executor, lambda: len(received) == 3 and len(diagnostics) >= 4)

    library = UnitStressTable.load(table_file).select(HOTSPOTS)
    for out, (sequence, forces) in zip(received, [(0, good[0]), (1, good[1]), (6, good[0])]):
        expected = library.superpose(forces, "max_principal")
        assert out.source_sequence == sequence and out.n_samples == len(forces)
        np.testing.assert_array_equal(np.asarray(out.data_pa).reshape(out.n_samples, -1), expected)
        assert out.header.stamp.sec == 100 + sequence and out.header.frame_id == "leading_bogie"
        assert out.speed_m_s == 20.0 and out.distance_m == 1.5 * sequence
        assert out.sample_period_s == 0.002 and out.measure == "max_principal"
        assert list(out.element_ids) == [1, 20] and out.points_joined == "centroid\nz1"
    assert [out.sequence for out in received] == [0, 1, 2]
    messages = [status.message for report in diagnostics for status in report.status
                if status.level == DiagnosticStatus.ERROR]
    assert "missing ['B']" in messages[0] and "extra ['C']" in messages[1]
    assert "NaN or Inf" in messages[2] and "n_samples=4" in messages[3]


def test_the_envelope_is_numpys_min_max_of_the_published_stress_over_windows(ros_context, table_file):
    """Blocks of 50 samples at 500 Hz, 25 windows a second: windows of 20 samples, which straddle
    the blocks; the envelope messages hold numpy's min and max of the stress blocks' samples over
    each window (float32), with their stamps, identity and names; a gap restarts the windows
    after the window it left incomplete (10 samples)."""
    rng = np.random.default_rng(11)
    forces = [rng.normal(scale=5e4, size=(50, 2)) for _ in range(5)]
    with stress_graph(ros_context, table_file, hotspots=HOTSPOTS, envelope_rate_hz=25.0) as graph:
        for sequence in (0, 1, 2, 4, 5):
            graph.pub.publish(force_block(sequence, ["A", "B"], forces[min(sequence, 4)]))
        assert spin_until(graph.executor, lambda: len(graph.received) == 5 and len(graph.envelopes) == 6)
    stress = [np.asarray(out.data_pa).reshape(50, 2) for out in graph.received]
    envelopes = graph.envelopes
    assert [e.sequence for e in envelopes] == list(range(6))
    assert {e.run_id for e in envelopes} == {graph.received[0].run_id}
    assert [(e.source_sequence, e.first_sample, e.window_samples, e.n_windows) for e in envelopes] == [
        (0, 0, 20, 2), (1, 40, 20, 3), (2, 100, 20, 2), (4, 140, 10, 1), (4, 0, 20, 2), (5, 40, 20, 3)]
    streams = (np.concatenate(stress[:3]), np.concatenate(stress[3:]))
    for e in envelopes:
        signal = streams[0 if e.source_sequence < 4 or e.window_samples == 10 else 1]
        rows = signal[e.first_sample:e.first_sample + e.n_windows * e.window_samples].reshape(
            e.n_windows, e.window_samples, 2)
        for field, extreme in (("min_pa", np.min), ("max_pa", np.max)):
            np.testing.assert_array_equal(np.asarray(getattr(e, field), np.float32).reshape(-1, 2),
                                          extreme(rows, axis=1).astype(np.float32))
        block, offset = divmod(e.first_sample, 50)
        sequence = (0, 1, 2)[block] if signal is streams[0] else (4, 5)[block]
        assert (e.header.stamp.sec, e.header.stamp.nanosec) == (100 + sequence, offset * 2_000_000)
        assert e.sample_period_s == 0.002 and e.measure == "signed_von_mises" and e.header.frame_id == "leading_bogie"
        assert list(e.element_ids) == [1, 20] and e.points_joined == "centroid\nz1"


def test_no_envelope_at_rate_zero(ros_context, table_file):
    with stress_graph(ros_context, table_file, hotspots=HOTSPOTS, envelope_rate_hz=0.0) as graph:
        assert graph.node.count_publishers("/bogie/stress_envelope") == 0
        graph.pub.publish(force_block(0, ["A", "B"], np.zeros((50, 2))))
        assert spin_until(graph.executor, lambda: len(graph.received) == 1)
    assert graph.envelopes == []


def test_bad_parameters_are_errors(ros_context, table_file, tmp_path):
    with pytest.raises(ValueError, match="table_path"):
        StressNode(context=ros_context)
    with pytest.raises(ValueError, match="measure: 'tresca' is not one of"):
        StressNode(context=ros_context, parameter_overrides=[
            Parameter("table_path", value=str(table_file)), Parameter("measure", value="tresca")])
    with pytest.raises(ValueError, match="mesure: unknown parameter of stress_node; did you mean measure?"):
        StressNode(context=ros_context, parameter_overrides=[
            Parameter("table_path", value=str(table_file)), Parameter("mesure", value="von_mises")])
    with pytest.raises(ValueError, match="element 999 is not in the table"):
        StressNode(context=ros_context, parameter_overrides=[
            Parameter("table_path", value=str(table_file)), Parameter("hotspots", value=["999"])])
    with pytest.raises(ValueError, match="threads"):
        StressNode(context=ros_context, parameter_overrides=[
            Parameter("table_path", value=str(table_file)), Parameter("threads", value=-1)])


def test_sequence_gaps_reported_and_repeats_rejected(ros_context, table_file):
    """Stream integrity (docs/conventions.md): a gap is counted and reported (WARN); a
    repeat, a resend from 0 and an absurd jump are refused (ERROR) and never move the
    expected sequence; a bad block carrying the next sequence is refused before its
    sequence is looked at; a restarted source (new run) starts its own sequence space.
    Each accepted block carries its force block's identity."""
    forces = np.full((5, 2), 1e4)
    sent = [(0, "run-1"), (1, "run-1"), (4, "run-1"), (4, "run-1"), (2, "run-1"),  # gap 2..3, repeat, old
            (0, "run-1"), (10 ** 9, "run-1"), (2 ** 63, "run-1"),                    # resend from 0, jumps
            (5, "run-1"), (0, "run-2"), (1, "run-2")]                                # genuine, restarted source
    with stress_graph(ros_context, table_file, hotspots=HOTSPOTS) as graph:
        node, received, diagnostics = graph.node, graph.received, graph.diagnostics
        for sequence, run in sent[:8]:
            graph.pub.publish(force_block(sequence, ["A", "B"], forces, run_id=run))
        graph.pub.publish(force_block(5, ["A", "B"], np.full((5, 2), np.nan)))      # bad, next sequence
        graph.pub.publish(force_block(5, ["A", "B"], np.full((5, 2), 2e7)))         # implausible, |F| > 10 MN
        for sequence, run in sent[8:]:
            graph.pub.publish(force_block(sequence, ["A", "B"], forces, run_id=run))
        assert spin_until(graph.executor, lambda: node.blocks_received == len(sent) + 2 and len(received) == 6)
    assert [(out.source_run_id, out.source_sequence) for out in received] == \
        [("run-1", 0), ("run-1", 1), ("run-1", 4), ("run-1", 5), ("run-2", 0), ("run-2", 1)]
    assert {out.source_name for out in received} == {"/dynamics_node"}
    assert [out.sequence for out in received] == list(range(6)) and len({out.run_id for out in received}) == 1
    assert node.sequence_gaps == 1 and node.blocks_rejected == 7 and node.blocks_published == 6
    levels = [(status.level, status.message) for report in diagnostics for status in report.status]
    assert any(level == DiagnosticStatus.WARN and "2 block(s) missing (2..3)" in text for level, text in levels)
    errors = [text for level, text in levels if level == DiagnosticStatus.ERROR]
    assert sum("repeated or older" in text for text in errors) == 3
    assert sum("jumps" in text for text in errors) == 2
    assert any("NaN or Inf" in text for text in errors) and any("implausible force" in text for text in errors)


def test_parameters_are_read_only_and_described(ros_context, table_file):
    """`ros2 param set stress_node measure von_mises` used to succeed and change nothing: refused now."""
    with stress_graph(ros_context, table_file) as graph:
        result = graph.node.set_parameters([Parameter("measure", value="von_mises")])[0]
        assert not result.successful and "read-only" in result.reason
        assert graph.node.get_parameter("measure").value == "signed_von_mises"
        (descriptor,) = graph.node.describe_parameters(["max_abs_force_n"])
        assert descriptor.read_only and descriptor.description
        assert descriptor.floating_point_range[0].to_value == 1e12


def test_bytes_that_are_no_force_block_are_refused_and_the_node_keeps_running(ros_context, table_file):
    """The force blocks are taken as CDR bytes: bytes cut short, of another encapsulation, with a
    count past their end or a name that is no UTF-8 are each a refused block (ERROR on
    /diagnostics, counted), and the next good block is still served."""
    from rclpy.serialization import serialize_message
    good = force_block(0, ["A", "B"], np.full((5, 2), 1e4))
    data = serialize_message(good)
    bad_count = bytearray(data)
    n_at = data.index(b"/dynamics_node") - 4          # the source name's length: past the end
    bad_count[n_at:n_at + 4] = (10 ** 6).to_bytes(4, "little")
    bad_text = data.replace(b"/dynamics_node", b"/dynamics_nod\xff")
    broken = [data[:40], b"\x00\x03\x00\x00" + data[4:], bytes(bad_count), bad_text]
    with stress_graph(ros_context, table_file, hotspots=HOTSPOTS) as graph:
        for payload in broken:
            graph.pub.publish(payload)                  # published as they are (serialized)
        graph.pub.publish(good)
        assert spin_until(graph.executor, lambda: len(graph.received) == 1 and len(graph.diagnostics) >= 4)
        node = graph.node
    assert node.blocks_rejected == 4 and node.blocks_accepted == 1 and node.blocks_published == 1
    assert graph.received[0].source_sequence == 0
    errors = [status.message for report in graph.diagnostics for status in report.status
              if status.level == DiagnosticStatus.ERROR]
    assert len(errors) == 4 and all("rejected force block" in text for text in errors)
    assert "cut short" in errors[0] and "not a plain CDR payload" in errors[1]
