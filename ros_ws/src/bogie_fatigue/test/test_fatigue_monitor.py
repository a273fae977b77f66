"""Monitor input checks and checkpoints (ROS-free)."""
import json

import numpy as np
import pytest

from bogie_common.stream_integrity import BlockId

from bogie_fatigue import checkpoint, damage, mean_stress, sn
from bogie_fatigue.monitor import ERROR, OK, WARN, BlockRejected, FatigueMonitor, Hotspots

HS = Hotspots.of([11, 12, 13], ["z1", "z2", "centroid"], ["a", "b", "c"])


def model(reliability=0.5):
    return damage.FatigueModel(sn.shigley_estimate(490e6, reliability=reliability),
                               mean_stress.MeanStressCorrection("goodman", sut=490e6), material={"sut_pa": 490e6})


def blocks(seed=0, n_blocks=30, n=50):
    rng = np.random.default_rng(seed)
    x = 60e6 + 250e6 * np.cumsum(rng.standard_normal((n_blocks * n, 3)), axis=0) / 40
    return [x[i * n:(i + 1) * n] for i in range(n_blocks)]


def feed(mon, bl, start=0):
    for i, b in enumerate(bl[start:], start=start):
        mon.accept(i, HS, b.ravel(), b.shape[0], 1e-3, speed_m_s=20.0, distance_m=20.0 * i * 0.05)


def test_damage_equals_offline_table():
    bl = blocks()
    mon = FatigueMonitor(model())
    feed(mon, bl)
    table = damage.damage_table(np.vstack(bl), model())
    snap = mon.snapshot()
    np.testing.assert_array_equal(snap["damage_with_residue"], table.damage_with_residue)
    assert mon.elapsed_s == pytest.approx(30 * 50e-3)
    assert mon.distance_m == pytest.approx(20.0 * 1.5)
    np.testing.assert_allclose(snap["damage_rate_per_km"], table.damage_with_residue / 0.03)
    assert snap["critical_index"] == int(np.argmax(table.damage_with_residue))


@pytest.mark.parametrize("bad, reason", [
    (lambda b: dict(block=4, hotspots=HS, data_pa=b.ravel()), "repeat"),
    (lambda b: dict(block=2, hotspots=HS, data_pa=b.ravel()), "repeat"),
    (lambda b: dict(block=10 ** 9, hotspots=HS, data_pa=b.ravel()), "jump"),
    (lambda b: dict(block=2 ** 63, hotspots=HS, data_pa=b.ravel()), "jump"),
    (lambda b: dict(block=5, hotspots=HS, data_pa=np.where(b == b[3, 1], np.nan, b).ravel()), "non_finite"),
    (lambda b: dict(block=5, hotspots=HS, data_pa=np.where(b == b[0, 0], np.inf, b).ravel()), "non_finite"),
    (lambda b: dict(block=5, hotspots=HS, data_pa=(b * 1e3).ravel()), "implausible"),     # ~1e11 Pa > 10 Sut
    (lambda b: dict(block=5, hotspots=HS, data_pa=b.ravel(), speed_m_s=1e300), "implausible"),
    (lambda b: dict(block=5, hotspots=Hotspots.of([11, 12, 14], ["z1", "z2", "centroid"], ["a", "b", "c"]),
                    data_pa=b.ravel()), "hotspot_set"),
    (lambda b: dict(block=5, hotspots=HS, data_pa=b.ravel()[:-1]), "shape"),
    # refused by two rules: the values' rule comes first (the sequence is not looked at)
    (lambda b: dict(block=4, hotspots=HS, data_pa=(b * 1e3).ravel()), "implausible"),
    (lambda b: dict(block=2, hotspots=HS, data_pa=np.where(b == b[3, 1], np.nan, b).ravel()), "non_finite"),
    (lambda b: dict(block=10 ** 9, hotspots=HS, data_pa=(b * 1e3).ravel(), speed_m_s=1e300), "implausible"),
])
def test_rejections_leave_state_untouched(bad, reason):
    bl = blocks()
    mon = FatigueMonitor(model())
    feed(mon, bl[:5])
    before = mon.snapshot()
    state = mon.stream.get_state()
    kwargs = bad(bl[5])
    with pytest.raises(BlockRejected) as exc:
        mon.accept(n_samples=50, sample_period_s=1e-3, **kwargs)
    assert exc.value.reason == reason
    assert mon.blocks_rejected == 1 and mon.rejections[reason] == 1 and mon.blocks_accepted == 5
    assert mon.last_sequence == 4
    after = mon.stream.get_state()
    assert all(np.array_equal(state[k], after[k]) for k in state)
    np.testing.assert_array_equal(before["damage_with_residue"], mon.snapshot()["damage_with_residue"])
    level, message, values = mon.status()
    assert level == (ERROR if reason == "hotspot_set" else WARN) and values[f"rejected_{reason}"] == 1
    # The refused block never moved the expected sequence: the genuine block 5 goes on exactly.
    clean = FatigueMonitor(model())
    feed(clean, bl[:6])
    mon.accept(5, HS, bl[5].ravel(), 50, 1e-3, speed_m_s=20.0, distance_m=20.0 * 5 * 0.05)
    np.testing.assert_array_equal(mon.snapshot()["damage_with_residue"], clean.snapshot()["damage_with_residue"])
    assert (mon.sequence_gaps, mon.distance_m) == (0, clean.distance_m)


def test_a_restarted_source_is_a_new_run_and_a_resend_is_refused():
    bl = blocks()
    mon = FatigueMonitor(model())
    for i in range(10):
        mon.accept(BlockId("/dyn", "run-a", i), HS, bl[i], 50, 1e-3)
    for i in range(10):  # a resend of the same run from 0: all refused
        with pytest.raises(BlockRejected, match="repeated"):
            mon.accept(BlockId("/dyn", "run-a", i), HS, bl[i], 50, 1e-3)
    for i in range(10, 20):  # the restarted source: a new run with its own sequence from 0
        mon.accept(BlockId("/dyn", "run-b", i - 10), HS, bl[i], 50, 1e-3)
    clean = FatigueMonitor(model())
    feed(clean, bl[:20])
    np.testing.assert_array_equal(mon.snapshot()["damage_with_residue"], clean.snapshot()["damage_with_residue"])
    assert (mon.blocks_accepted, mon.rejections["repeat"], mon.sequence_gaps) == (20, 10, 0)
    assert mon.last_block == BlockId("/dyn", "run-b", 9)


def test_gaps_counted_and_reported():
    bl = blocks()
    mon = FatigueMonitor(model(), warn_damage=1e9, error_damage=1e9)
    feed(mon, bl[:3])
    assert mon.status()[0] == OK
    mon.accept(7, HS, bl[3].ravel(), 50, 1e-3, speed_m_s=20.0, distance_m=20.0 * 7 * 0.05)
    assert mon.sequence_gaps == 1 and mon.blocks_missing == 4          # blocks 3, 4, 5, 6
    # Time and distance both count the blocks received, so the rates per hour and per km agree.
    assert mon.elapsed_s == pytest.approx(4 * 0.05) and mon.distance_m == pytest.approx(20.0 * 4 * 0.05)
    snap = mon.snapshot()
    np.testing.assert_allclose(snap["damage_rate_per_km"] * mon.distance_m / 1e3,
                               snap["damage_rate_per_hour"] * mon.elapsed_s / 3600.0, rtol=1e-12)
    level, message, _ = mon.status()
    assert level == WARN and "4 block(s) missing" in message


def test_damage_thresholds():
    bl = blocks()
    mon = FatigueMonitor(model(), warn_damage=1e-30, error_damage=1e9)
    feed(mon, bl)
    assert mon.status()[0] == WARN
    mon.error_damage = 1e-29
    assert mon.status()[0] == ERROR


def test_checkpoint_resume_is_exact(tmp_path):
    bl = blocks()
    ref = FatigueMonitor(model())
    feed(ref, bl)
    path = tmp_path / "state" / "fatigue.ckpt"
    a = FatigueMonitor(model())
    feed(a, bl[:13])
    a.save(path)
    assert [p.name for p in path.parent.iterdir()] == ["fatigue.ckpt"]        # no temporary left
    b = FatigueMonitor(model())
    b.restore(path)
    assert b.last_sequence == 12 and b.hotspots == HS
    feed(b, bl, start=13)
    for k in ("damage_closed", "damage_with_residue", "cycles_counted", "max_range_pa"):
        np.testing.assert_array_equal(b.snapshot()[k], ref.snapshot()[k])
    assert (b.blocks_accepted, b.elapsed_s) == (ref.blocks_accepted, ref.elapsed_s)


def test_version_1_checkpoint_resumes_damage_counts_and_distance(tmp_path):
    bl = blocks()
    a = FatigueMonitor(model())
    feed(a, bl[:13])
    a.save(tmp_path / "v2.ckpt")
    arrays, meta = checkpoint.read(tmp_path / "v2.ckpt")
    # The version-1 layout: one last sequence, the distance as its two ends, the old reasons.
    meta.update(version=1)
    del meta["streams"]
    counters = meta["counters"]
    counters.update(last_sequence=12, sequence_gaps=0, blocks_missing=0, distance_start_m=0.0,
                    distance_end_m=counters.pop("distance_m"))
    counters["rejections"] = {"hotspot_set": 0, "shape": 0, "non_finite": 0, "duplicate": 1, "out_of_order": 2,
                              "residue_overflow": 0}
    raw = dict(arrays, __meta__=np.frombuffer(json.dumps(meta).encode(), np.uint8))
    with open(tmp_path / "v1.ckpt", "wb") as f:
        np.savez(f, **raw)
    b = FatigueMonitor(model())
    b.restore(tmp_path / "v1.ckpt")
    np.testing.assert_array_equal(b.snapshot()["damage_with_residue"], a.snapshot()["damage_with_residue"])
    assert (b.distance_m, b.rejections["repeat"], b.last_sequence) == (a.distance_m, 3, None)


def test_checkpoint_refuses_other_model_and_bad_files(tmp_path):
    path = tmp_path / "fatigue.ckpt"
    a = FatigueMonitor(model())
    feed(a, blocks()[:3])
    a.save(path)
    with pytest.raises(checkpoint.CheckpointModelMismatch, match="other fatigue model parameters"):
        FatigueMonitor(model(reliability=0.99)).restore(path)
    arrays, meta = checkpoint.read(path)
    meta["version"] = 99
    raw = dict(arrays, __meta__=np.frombuffer(json.dumps(meta).encode(), np.uint8))
    with open(tmp_path / "v99.ckpt", "wb") as f:
        np.savez(f, **raw)
    with pytest.raises(checkpoint.CheckpointError, match="version 99"):
        FatigueMonitor(model()).restore(tmp_path / "v99.ckpt")
    (tmp_path / "junk.ckpt").write_bytes(path.read_bytes()[:100])
    with pytest.raises(checkpoint.CheckpointError, match="not a readable checkpoint"):
        FatigueMonitor(model()).restore(tmp_path / "junk.ckpt")


def test_empty_monitor_checkpoint(tmp_path):
    a = FatigueMonitor(model())
    a.save(tmp_path / "e.ckpt")
    b = FatigueMonitor(model())
    b.restore(tmp_path / "e.ckpt")
    assert b.hotspots is None and b.stream is None and b.last_sequence is None


def dirty_stream(seed=3):
    """accept()'s arguments for a stream with every kind of refusal, a gap and a restarted run."""
    bl = blocks(seed, n_blocks=40)
    args = [[BlockId("/s", "run1", i), HS, b.ravel(), b.shape[0], 1e-3, 20.0, 1.0 * i, 10 ** 9 * i]
            for i, b in enumerate(bl)]
    args[5][0] = BlockId("/s", "run1", 4)                                     # repeat
    args[9][2] = np.where(bl[9] == bl[9][2, 1], np.nan, bl[9]).ravel()       # NaN
    args[13][2] = (bl[13] * 1e3).ravel()                                      # implausible
    args[17][1] = Hotspots.of([11, 12, 14], ["z1", "z2", "centroid"], ["a", "b", "c"])
    args[21][0] = BlockId("/s", "run1", 10 ** 9)                              # jump
    for i in range(25, 40):
        args[i][0] = BlockId("/s", "run1", i + 3)                             # a gap of 3
    for i in range(33, 40):
        args[i][0] = BlockId("/s", "run2", i - 33)                            # a restarted source
    converging = 60e6 + 100e6 * (-1.0) ** np.arange(50)[:, None] / (1 + np.arange(50)[:, None]) * np.ones(3)
    args[28][2] = converging.ravel()                        # a residue that grows by one point per sample
    return [tuple(a) for a in args]


def monitor_state(mon):
    return (mon.stream.get_state(), mon.blocks_accepted, mon.blocks_rejected, mon.rejections, mon.last_rejection,
            mon.elapsed_s, mon.distance_m, mon.last_stamp_ns, mon.sequence_gaps, mon.blocks_missing,
            mon.last_block, mon.hotspots)


def assert_same_state(a, b):
    (sa, *ra), (sb, *rb) = monitor_state(a), monitor_state(b)
    assert ra == rb
    assert sa.keys() == sb.keys()
    for key in sa:
        np.testing.assert_array_equal(np.asarray(sa[key]), np.asarray(sb[key]), err_msg=key)


@pytest.mark.parametrize("batch", [1, 3, 7, 40])
@pytest.mark.parametrize("max_residue", [1 << 20, 40])
def test_accept_blocks_is_accept_one_by_one(batch, max_residue):
    """Batches of any size give the state of one block at a time, bit for bit: damage, cycles,
    residue, counts per refusal, stream identity, time and distance; also when a block's residue
    overflows inside a batch (max_residue 40: the batch is undone and replayed block by block)."""
    args = dirty_stream()
    one, many = (FatigueMonitor(model(), max_residue=max_residue) for _ in range(2))
    for a in args:
        try:
            one.accept(*a)
        except BlockRejected:
            pass
    accepted = sum(many.accept_blocks(args[i:i + batch]) for i in range(0, len(args), batch))
    assert accepted == one.blocks_accepted == many.blocks_accepted
    assert one.rejections["residue_overflow"] == (max_residue == 40)
    assert_same_state(one, many)
    assert set(k for k, v in one.rejections.items() if v) >= {"repeat", "non_finite", "implausible", "hotspot_set",
                                                               "jump"}


def test_float32_blocks_give_the_damage_of_their_float64_values():
    # The monitor hands float32 samples to the counter as they are (no float64 copy); every
    # float32 is a float64 exactly, so the damage is that of the same values in float64.
    bl = [b.astype(np.float32) for b in blocks(seed=3)]
    as32, as64 = FatigueMonitor(model()), FatigueMonitor(model())
    feed(as32, bl)
    feed(as64, [b.astype(np.float64) for b in bl])
    np.testing.assert_array_equal(as32.snapshot()["damage_with_residue"], as64.snapshot()["damage_with_residue"])
    assert np.any(as32.snapshot()["damage_with_residue"] > 0)
    with pytest.raises(BlockRejected) as exc:
        as32.accept(len(bl), HS, (bl[0] * np.float32(1e3)).ravel(), 50, 1e-3)
    assert exc.value.reason == "implausible"
