"""The hotspot superposition's plane-stress signed von Mises loop (``_plane_signed_tile``) gives
the bits of the sample-by-sample route it replaced (``start_tile`` + ``tile_measure`` per
sample and tile, run here from Python), on the built-in frame (every point) and on random tables:
plane stress, tensors outside the fast form's range (the careful route), zero tensors, and
tables with 3-D points, whose tiles keep the general path; 1 to 7 channels, point counts that
are not a multiple of the tile, 1 and 2 threads."""
import numpy as np
import pytest

from bogie_stress.tensor_invariants import (TILE_POINTS, MEASURE_CODES, component_major, start_tile,
                                            superposed_measure_by_component, tile_measure, tile_scratch)


def sample_by_sample(unit, forces, measure):
    """The stress by ``tile_measure``, one sample of one tile at a time (the route of every tile
    before the plane-stress loop)."""
    out = np.empty((forces.shape[0], unit.shape[2]))
    tile = tile_scratch(unit.shape[0])
    for t0 in range(0, unit.shape[2], TILE_POINTS):
        w = min(unit.shape[2], t0 + TILE_POINTS) - t0
        n_active = start_tile(unit, t0, w, tile)
        for i in range(forces.shape[0]):
            row = np.empty(w)
            tile_measure(tile, n_active, np.ascontiguousarray(forces[i]), w, MEASURE_CODES[measure], row)
            out[i, t0:t0 + w] = row
    return out


def assert_same_bits(unit, forces, measure="signed_von_mises"):
    expected = sample_by_sample(unit, forces, measure)
    for threads in (1, 2):
        got = superposed_measure_by_component(unit, forces, measure, threads)
        np.testing.assert_array_equal(got.view(np.int64), expected.view(np.int64))
    return expected


def plane_unit(rng, n_channels, n_points, scale=2e6):
    unit = rng.normal(0.0, scale, (n_channels, n_points, 6))
    unit[:, :, [2, 4, 5]] = 0.0
    return unit


def test_the_builtin_frame_like_the_sample_by_sample_route(builtin_frame):
    from bogie_stress import UnitStressTable
    unit = UnitStressTable.load(builtin_frame.table)._by_component     # every point of the frame
    assert not np.any(unit[:, [2, 4, 5]])           # shells: plane stress, the new loop runs
    rng = np.random.default_rng(11)
    forces = 6e4 + rng.normal(0.0, 2e4, (40, unit.shape[0]))
    stress = assert_same_bits(unit, forces)
    assert np.all(np.isfinite(stress)) and np.any(stress < 0) and np.any(stress > 0)


@pytest.mark.parametrize("n_channels", [1, 2, 3, 6, 7])
@pytest.mark.parametrize("n_points", [1, 37, TILE_POINTS, TILE_POINTS + 89])
def test_random_plane_tables_like_the_sample_by_sample_route(n_channels, n_points):
    rng = np.random.default_rng(n_channels * 1000 + n_points)
    unit = plane_unit(rng, n_channels, n_points)
    forces = rng.normal(0.0, 3e4, (23, n_channels))
    forces[3] = 0.0                                  # zero tensors: von Mises 0, the careful route
    assert_same_bits(component_major(unit), forces)


def test_tensors_out_of_the_fast_forms_range_take_the_careful_route_like_before():
    rng = np.random.default_rng(5)
    unit = plane_unit(rng, 6, 300)
    unit[:, 10:20] *= 1e-170                        # squares underflow: NaN-marked, then scaled
    unit[:, 40:45] *= 1e160                         # squares overflow
    unit[:, 60, :] = [1e3, -1e3, 0.0, 0.0, 0.0, 0.0]  # a tie of |s1| and |s3| at some samples
    forces = rng.normal(0.0, 3e4, (17, 6))
    stress = assert_same_bits(component_major(unit), forces)
    assert np.all(np.isfinite(stress)) and np.all(stress[:, 10:20] != 0.0)


@pytest.mark.parametrize("measure", ["signed_von_mises", "von_mises", "max_principal"])
def test_tables_with_3d_points_keep_the_general_path_bit_for_bit(measure):
    rng = np.random.default_rng(9)
    unit = plane_unit(rng, 6, 2 * TILE_POINTS + 30)
    unit[:, TILE_POINTS + 7, 2] = 1e5               # one 3-D point: its tile takes tile_measure
    unit[:, 2 * TILE_POINTS:, :] = rng.normal(0.0, 2e6, (6, 30, 6))
    unit[:, 5, 3] = 0.0                             # txy of one point zero: the tile is still plane
    forces = rng.normal(0.0, 3e4, (19, 6))
    assert_same_bits(component_major(unit), forces, measure)


def test_a_tile_without_shear_keeps_the_general_path_bit_for_bit():
    rng = np.random.default_rng(13)
    unit = plane_unit(rng, 3, 50)
    unit[:, :, 3] = 0.0                              # sxx, syy only: not the 3-component loop
    assert_same_bits(component_major(unit), rng.normal(0.0, 3e4, (9, 3)))


def test_read_only_forces_give_the_same_bits_without_another_compilation():
    from bogie_stress.tensor_invariants import _superposed_measure
    rng = np.random.default_rng(17)
    unit = component_major(plane_unit(rng, 6, 40))
    forces = rng.normal(0.0, 3e4, (8, 6))
    expected = superposed_measure_by_component(unit, forces, "signed_von_mises", 1)
    signatures = len(_superposed_measure.signatures)
    view = np.frombuffer(forces.tobytes(), dtype=np.float64).reshape(8, 6)   # read-only, as a raw message's
    assert not view.flags.writeable
    got = superposed_measure_by_component(unit, view, "signed_von_mises", 1)
    np.testing.assert_array_equal(got.view(np.int64), expected.view(np.int64))
    assert len(_superposed_measure.signatures) == signatures
