"""Superposition on 1, 2 and 3 threads: bit-identical to one thread, close to numpy + LAPACK."""
from __future__ import annotations

import numpy as np
import pytest

from bogie_common.channel_threads import ALIGN_CHANNELS, MIN_ITEMS_PER_THREAD, ChannelPool
from bogie_stress import UnitStressTable
from bogie_stress.tensor_invariants import superposed_measure

CHANNELS = ["primary_front_left", "primary_rear_left", "secondary_left",
            "primary_front_right", "primary_rear_right", "secondary_right"]


def unit_tensors(rng, n_points):
    """Random unit tensors [Pa/N]; every 7th point uniaxial and every 11th pure shear in all
    channels, so that the kernel's second pass (ties, near-double roots) runs in every shard."""
    unit = rng.normal(scale=1e3, size=(len(CHANNELS), n_points, 6))
    unit[:, ::7] = [1e3, 0.0, 0.0, 0.0, 0.0, 0.0]
    unit[:, ::11] = [0.0, 0.0, 0.0, 1e3, 0.0, 0.0]
    return unit


@pytest.mark.parametrize("n_points", [5, 37, 1001])
@pytest.mark.parametrize("measure", ["signed_von_mises", "max_principal", "von_mises"])
def test_threads_give_the_single_thread_stress_bit_for_bit(n_points, measure):
    rng = np.random.default_rng(n_points)
    unit = unit_tensors(rng, n_points)
    n_samples = max(50, 4 * MIN_ITEMS_PER_THREAD // n_points)   # large enough to run on the threads
    forces = rng.normal(scale=3e4, size=(n_samples, len(CHANNELS)))
    one = superposed_measure(unit, forces, measure, threads=1)
    for threads in (2, 3):
        assert len(ChannelPool(threads).shards(n_points)) == min(threads, -(-n_points // ALIGN_CHANNELS))
        np.testing.assert_array_equal(superposed_measure(unit, forces, measure, threads=threads), one)
    tensors = (forces @ unit.reshape(len(CHANNELS), -1)).reshape(n_samples, n_points, 6)
    m = np.empty(tensors.shape[:-1] + (3, 3))
    for (i, j), k in {(0, 0): 0, (1, 1): 1, (2, 2): 2, (0, 1): 3, (1, 2): 4, (0, 2): 5}.items():
        m[..., i, j] = m[..., j, i] = tensors[..., k]
    s = np.linalg.eigvalsh(m)
    vm = np.sqrt(((s[..., 0] - s[..., 1]) ** 2 + (s[..., 1] - s[..., 2]) ** 2 + (s[..., 2] - s[..., 0]) ** 2) / 2)
    peer = {"von_mises": vm, "signed_von_mises": vm, "max_principal": s[..., 2]}[measure]
    got = np.abs(one) if measure == "signed_von_mises" else one
    np.testing.assert_allclose(got, peer, rtol=0, atol=1e-9 * np.abs(s).max())


def test_table_superpose_takes_threads():
    rng = np.random.default_rng(1)
    n_points = 203
    table = UnitStressTable(CHANNELS, np.arange(1, n_points + 1), ["centroid"] * n_points, ["CHEXA"] * n_points,
                            ["basic"] * n_points, np.zeros((n_points, 3)), unit_tensors(rng, n_points) * 1e3,
                            [1000.0] * len(CHANNELS), {})
    forces = rng.normal(scale=3e4, size=(2 * MIN_ITEMS_PER_THREAD // 10, len(CHANNELS)))
    np.testing.assert_array_equal(table.superpose(forces, threads=3), table.superpose(forces, threads=1))
    with pytest.raises(ValueError, match="threads"):
        table.superpose(forces, threads=-2)


@pytest.mark.parametrize("measure", ["signed_von_mises", "max_principal", "von_mises", "thesis_von_mises_sum"])
@pytest.mark.parametrize("threads", [1, 2])
def test_blocks_superposed_at_once_are_the_blocks_one_by_one(measure, threads):
    """ForceStage.superpose_blocks (bogie life's batches) gives the bits of one superposition per
    block, the live stress node's: the tensor kernel computes each sample alone; the thesis
    measure's BLAS product (whose bits depend on the number of rows) stays one per block."""
    from bogie_common.stream_integrity import BlockId
    from bogie_stress.force_stage import ForceStage

    rng = np.random.default_rng(7)
    n_points = 203
    table = UnitStressTable(CHANNELS, np.arange(1, n_points + 1), ["centroid"] * n_points, ["CHEXA"] * n_points,
                            ["basic"] * n_points, np.zeros((n_points, 3)), unit_tensors(rng, n_points) * 1e3,
                            [1000.0] * len(CHANNELS), {})
    stage = ForceStage(table, measure, threads=threads)
    sizes = [100, 1, 37, 1000, 100]
    forces = [stage.check(BlockId("", "", k), CHANNELS, n, rng.normal(scale=3e4, size=n * len(CHANNELS)), 1e-3)[0]
              for k, n in enumerate(sizes)]
    np.testing.assert_array_equal(stage.superpose_blocks(forces),
                                  np.concatenate([table.superpose(f, measure, threads) for f in forces]))
    assert stage.blocks_accepted == len(sizes)
