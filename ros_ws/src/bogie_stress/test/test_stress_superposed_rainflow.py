"""The whole frame's fused path (superposed_rainflow): the stress of a force block counted
without being formed gives the counts of forming it and pushing it, bit for bit, for any
block split and thread count; checked also against the PyPI ``rainflow`` package. The float32
screening kernel: its rows within float32 round-off of the float64 stress, its counts those of
pushing its own rows, for any split."""
import numpy as np
import pytest
import rainflow as pypi_rainflow

from bogie_fatigue.model_config import build_model, build_monitor
from bogie_fatigue.monitor import BlockRejected
from bogie_fatigue.rainflow import StreamingRainflow
from bogie_stress import UnitStressTable
from bogie_stress.superposed_rainflow import SuperposedStress

RESULTS = ("damage", "damage_with_residue", "cycles_counted", "max_range")


def sn_values(damaging_sn):
    return {f"sn.{k}": v for k, v in damaging_sn.items()}


def forces(n, seed, scale=1.0):
    """Six suspension forces [N]: preload, waves and a random walk (plateaus where rounded)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n)[:, None] * 1e-3
    f = 60e3 + 6e3 * np.sin(2 * np.pi * 1.3 * t + rng.uniform(0, 6, 6)) + np.cumsum(rng.normal(0, 80, (n, 6)), 0)
    return scale * np.round(f, -1 if seed % 2 else 2)     # coarse rounding: equal samples, plateaus


def table_of(tensors, element_type):
    n = tensors.shape[1]
    return UnitStressTable([f"f{k}" for k in range(tensors.shape[0])], np.arange(n), ["centroid"] * n,
                           [element_type] * n, ["element"] * n, np.zeros((n, 3)), tensors,
                           np.full(tensors.shape[0], 1e4), {})


@pytest.fixture(scope="module")
def frame_points():
    """Plane-stress shell points (sxx, syy, txy; szz = tyz = tzx = 0, as every point of the
    built-in frame), 300 of them: a full tile of the kernel and a part of one."""
    tensors = np.random.default_rng(3).normal(0, 2e6, (6, 300, 6))
    tensors[:, :, [2, 4, 5]] = 0.0
    return table_of(tensors, "CQUAD4")


@pytest.fixture(scope="module")
def solid_table():
    """General 3-D tensors (every component non-zero at some points, only some at others), so
    the kernel's general path and its tile-wise skipping of zero components run."""
    tensors = np.random.default_rng(7).normal(0, 2e6, (6, 300, 6))
    tensors[:, :128, 2] = 0.0          # a tile without szz
    tensors[:, 128:200, 3:] = 0.0      # and one without shears in part
    tensors[:, 250:, :] = tensors[:1, 250:, :]     # one unit case's tensors: states of double roots
    return table_of(tensors, "CHEXA")


def counted(table, f, measure, cuts, model, threads, fused, precision="float64"):
    counter = StreamingRainflow(table.n_points, model=model, threads=threads)
    for r0, r1 in zip(cuts[:-1], cuts[1:]):
        if fused:
            counter.push_source(SuperposedStress(table, f[r0:r1], measure, threads, precision))
        else:
            counter.push(table.superpose(f[r0:r1], measure, threads))
    return counter


def assert_same(a, b):
    for name in RESULTS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for c in range(a.n_channels):
        np.testing.assert_array_equal(a.residue(c), b.residue(c))


@pytest.mark.parametrize("measure", ["signed_von_mises", "von_mises", "max_principal"])
@pytest.mark.parametrize("which", ["frame", "solid"])
def test_fused_counts_equal_formed_counts_for_any_split_and_threads(measure, which, frame_points, solid_table,
                                                                    damaging_sn):
    table = frame_points if which == "frame" else solid_table
    model = build_model(sn_values(damaging_sn))
    f = forces(700, seed=len(measure) + len(which), scale=1.0 if which == "frame" else 10.0)
    reference = counted(table, f, measure, [0, 700], model, 1, fused=False)
    assert reference.damage.min() > 0 and reference.cycles_counted.min() > 10
    rng = np.random.default_rng(len(measure))
    for threads in (1, 2):
        for split in range(3):
            inner = sorted(rng.choice(np.arange(1, 700), size=rng.integers(1, 12), replace=False).tolist())
            cuts = [0, 1, *inner, 700] if split == 0 else [0, *inner, inner[-1], 700]   # 1-row and empty blocks
            assert_same(counted(table, f, measure, cuts, model, threads, fused=True), reference)


def test_fused_damage_equals_the_pypi_rainflow_package(frame_points, damaging_sn):
    """The formed history of some points counted by ``rainflow.extract_cycles`` (ASTM, residue as
    half cycles) and Miner-summed with the same model: the fused counter's damage to 1e-12."""
    model = build_model(sn_values(damaging_sn))
    f = forces(2000, seed=3)
    fused = counted(frame_points, f, "signed_von_mises", [0, 333, 1000, 1001, 2000], model, 1, fused=True)
    history = frame_points.superpose(f, "signed_von_mises")
    for c in range(0, frame_points.n_points, 50):
        cycles = np.array([row[:3] for row in pypi_rainflow.extract_cycles(history[:, c])])
        theirs = model.cycle_damage(cycles[:, 0], cycles[:, 1], cycles[:, 2]).sum()
        assert fused.damage_with_residue[c] == pytest.approx(theirs, rel=1e-12)
        assert fused.max_range[c] == cycles[:, 0].max()


def test_monitor_refuses_an_implausible_deferred_block_as_the_formed_one(frame_points, damaging_sn):
    """The fatigue monitor's input rules on a SuperposedStress: the same reason and message as
    for the formed block, and nothing changed."""
    f = forces(200, seed=5)
    hotspots = (frame_points.element_ids, frame_points.point_labels, frame_points.labels())
    results = []
    for deferred in (False, True):
        monitor = build_monitor(sn_values(damaging_sn))

        def block(rows):
            return (SuperposedStress(frame_points, f[rows], "signed_von_mises") if deferred
                    else frame_points.superpose(f[rows], "signed_von_mises"))

        monitor.accept(0, hotspots, block(slice(0, 100)), 100, 1e-3)
        before = monitor.snapshot()
        monitor.max_abs_stress_pa = float(np.abs(frame_points.superpose(f[100:], "signed_von_mises")).max()) / 2
        with pytest.raises(BlockRejected) as refused:
            monitor.accept(1, hotspots, block(slice(100, 200)), 100, 1e-3)
        with pytest.raises(BlockRejected) as repeated:
            monitor.accept(0, hotspots, block(slice(100, 200)), 100, 1e-3)
        for name, value in monitor.snapshot().items():
            np.testing.assert_array_equal(value, before[name])
        monitor.max_abs_stress_pa = np.inf
        monitor.accept(1, hotspots, block(slice(100, 200)), 100, 1e-3)
        results.append((refused.value.reason, str(refused.value), repeated.value.reason, monitor.snapshot()))
    assert results[0][:3] == results[1][:3] and results[0][0] == "implausible"
    for name, value in results[0][3].items():
        np.testing.assert_array_equal(value, results[1][3][name])


@pytest.mark.parametrize("n_channels", [1, 5, 6])
def test_fused_points_outside_the_fast_range_and_any_channel_count_count_as_formed(n_channels, damaging_sn):
    """Plane-stress points whose stress leaves the fast form's range (a point without stress, one
    at 1e-160 of the others' size: von Mises squared would underflow, one near 1e160: it would
    overflow) are measured by the careful route inside the fused loop too, and tables of 1, 5
    and 6 channels (the loop is compiled per channel count) give the formed path's counts."""
    rng = np.random.default_rng(n_channels)
    tensors = rng.normal(0, 2e6, (n_channels, 200, 6))
    tensors[:, :, [2, 4, 5]] = 0.0
    tensors[:, 7] = 0.0
    tensors[:, 130] *= 1e-160
    tensors[:, 140] *= 1e154
    table = table_of(tensors, "CQUAD4")
    model = build_model(sn_values(damaging_sn))
    f = forces(300, seed=11)[:, :n_channels]
    f[40:45] = 0.0                        # a few rows of no load at all: every point out of range
    reference = counted(table, f, "signed_von_mises", [0, 300], model, 1, fused=False)
    assert reference.cycles_counted[7] == 0 and reference.cycles_counted[[130, 140]].min() > 0
    assert_same(counted(table, f, "signed_von_mises", [0, 100, 101, 300], model, 1, fused=True), reference)


def test_fused_largest_stress_of_each_block_is_the_formed_blocks(frame_points, damaging_sn):
    """The largest |stress| a fused scan reports (what the monitor's plausibility rule reads; the
    plane-stress loop takes it from the first row, the last row and the events) equals that of
    the formed block, bit for bit, for blocks of 1 to 700 rows, a tile's point that never
    reverses and one that only falls."""
    model = build_model(sn_values(damaging_sn))
    f = forces(1400, seed=13)
    f[:, 0] = np.linspace(0.0, 1e5, 1400)       # a channel that only rises
    rng = np.random.default_rng(13)
    for cuts in ([0, 700, 1400], [0, 1, 2, 3, *sorted(rng.choice(np.arange(4, 1400), 20, replace=False)), 1400]):
        peaks = {}
        for fused in (False, True):
            counter = StreamingRainflow(frame_points.n_points, model=model)
            peaks[fused] = []
            for r0, r1 in zip(cuts[:-1], cuts[1:]):
                stress = SuperposedStress(frame_points, f[r0:r1], "signed_von_mises") if fused else \
                    frame_points.superpose(f[r0:r1], "signed_von_mises")
                (counter.push_source if fused else counter.push)(stress, peaks[fused].append)
        assert peaks[True] == peaks[False]
        assert peaks[False] == [np.abs(frame_points.superpose(f[r0:r1], "signed_von_mises")).max()
                                for r0, r1 in zip(cuts[:-1], cuts[1:])]


def test_float32_screening_rows_are_the_stress_to_float32_round_off(frame_points):
    """The screening kernel's rows (``array()``: each the last row of a one-row scan) against the
    float64 stress of the same forces: float32 values, apart from the float64 ones, and within
    the round-off of summing six channels in float32 and measuring in float32 (each sum's error
    below 8 u |F| |u| per component, u = 2^-24; von Mises is 1-Lipschitz in the norm
    sqrt(sx^2 + sy^2 - sx sy + 3 txy^2) <= 2 max|component|)."""
    f = forces(300, seed=5)
    exact = frame_points.superpose(f, "signed_von_mises")
    rows = SuperposedStress(frame_points, f, "signed_von_mises", precision="float32").array()
    assert rows.dtype == np.float64 and np.array_equal(rows.astype(np.float32), rows)
    assert np.count_nonzero(rows != exact) > rows.size // 2
    terms = np.abs(f) @ np.abs(frame_points._by_component[:, [0, 1, 3]]).max(axis=1)   # sum_k |F_k| max|u_k| [Pa]
    bound = 2 * 8 * 2.0 ** -24 * terms + 4 * 2.0 ** -24 * np.abs(exact)
    assert np.all(np.abs(rows - exact) <= bound)
    assert np.array_equal(np.sign(rows[np.abs(exact) > bound]), np.sign(exact[np.abs(exact) > bound]))


def test_float32_screening_counts_its_own_rows_for_any_split_and_threads(frame_points, damaging_sn):
    """push_source of the float32 screening: the counts of pushing its rows, bit for bit, for
    any split (1-row and empty blocks) and 1 or 2 threads; its damage near the float64 one."""
    model = build_model(sn_values(damaging_sn))
    f = forces(700, seed=8)
    screening = SuperposedStress(frame_points, f, "signed_von_mises", precision="float32")
    reference = StreamingRainflow(frame_points.n_points, model=model)
    reference.push(screening.array())
    assert reference.cycles_counted.min() > 10
    rng = np.random.default_rng(8)
    for threads in (1, 2):
        inner = sorted(rng.choice(np.arange(1, 700), size=9, replace=False).tolist())
        for cuts in ([0, 700], [0, 1, *inner, 700], [0, *inner, inner[-1], 700]):
            assert_same(counted(frame_points, f, "signed_von_mises", cuts, model, threads, True, "float32"),
                        reference)
    exact = counted(frame_points, f, "signed_von_mises", [0, 700], model, 1, fused=True)
    np.testing.assert_allclose(reference.damage_with_residue, exact.damage_with_residue, rtol=1e-4)


def test_float32_screening_leaves_other_tiles_and_measures_in_float64(solid_table, damaging_sn):
    """Only plane-stress signed von Mises tiles are screened in float32: 3-D tensors, and other
    measures, count as the float64 path, bit for bit; an unknown precision is refused."""
    model = build_model(sn_values(damaging_sn))
    f = 10.0 * forces(300, seed=9)
    for measure in ("signed_von_mises", "von_mises"):
        assert_same(counted(solid_table, f, measure, [0, 150, 300], model, 1, True, "float32"),
                    counted(solid_table, f, measure, [0, 150, 300], model, 1, True))
    with pytest.raises(ValueError, match="precision"):
        SuperposedStress(solid_table, f, "von_mises", precision="float16")
