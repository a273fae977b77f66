"""``bogie life --all-points``: every point of the coarse built-in frame model counted, the
VTU read back with meshio against the table and the build's own element count, and the
points the hotspot selection missed."""
import json
from collections import defaultdict

import meshio
import numpy as np
import pytest
import yaml

from bogie_common.hotspot_names import hotspot_names
from bogie_bringup.fleet import synthetic
from bogie_bringup.frame_life import SCREENING_TOLERANCE, missed_points
from bogie_bringup.life_cli import LifeInputError, life, write_frame
from bogie_stress import UnitStressTable
from bogie_stress.table_mesh import geometry_file

DT = 1e-3


@pytest.fixture(scope="module")
def frame_run(tmp_path_factory, small_table, damaging_sn):
    """The coarse model's full table, its 10 hotspots as the config's, one bag counted on all points."""
    root = tmp_path_factory.mktemp("frame")
    full_path = small_table.parent / "unit_stress_table.npz"
    hotspots = UnitStressTable.load(small_table)
    config = root / "frame.yaml"
    config.write_text(yaml.safe_dump({
        "stress_node": {"ros__parameters": {
            "table_path": str(full_path), "measure": "signed_von_mises",
            "hotspots": [f"{e}:{p}" for e, p in zip(hotspots.element_ids.tolist(), hotspots.point_labels.tolist())]}},
        "fatigue_node": {"ros__parameters": {"material": {"sut_pa": 490e6, "sy_pa": 260e6}, "sn": damaging_sn}}}))
    bag = root / "run"
    synthetic.write_bag(bag, synthetic.forces(1500, DT, 3), DT, identity={"vehicle": "V1", "bogie": "leading"})
    state = life(bag, config, all_points=True)
    vtu = root / "frame.vtu"
    lines = write_frame(state, config, None, vtu)
    return UnitStressTable.load(full_path), hotspots, config, bag, state, vtu, lines


def test_vtu_has_one_cell_per_element_with_the_points_values(frame_run, small_table):
    table, hotspots, _config, _bag, state, vtu, _lines = frame_run
    manifest = json.loads(next(small_table.parent.glob("frame-*/manifest.json")).read_text())
    mesh = meshio.read(vtu)
    cells = np.concatenate([block.data for block in mesh.cells])
    assert len(cells) == manifest["elements"] == len(set(table.element_ids.tolist()))
    data = {name: np.concatenate(values) for name, values in mesh.cell_data.items()}
    eids = data["element_id"].astype(int)
    # Each cell's centre is its element's centre point in the table (the connectivity is right).
    centre = {e: xyz for e, xyz in zip(table.element_ids.tolist(), table.coordinates_m)}
    np.testing.assert_allclose(mesh.points[cells].mean(axis=1), [centre[e] for e in eids], atol=1e-9)
    worst = defaultdict(lambda: (-np.inf, -np.inf))
    for e, d, r in zip(state.element_ids, state.damage_with_residue, state.max_range_pa):
        worst[e] = (max(worst[e][0], d), max(worst[e][1], r))
    np.testing.assert_array_equal(data["damage"], [worst[e][0] for e in eids])
    np.testing.assert_array_equal(data["max_range_pa"], [worst[e][1] for e in eids])
    assert np.all(data["damage"] > 0)
    life_km = defaultdict(lambda: np.inf)
    for e, km in zip(state.element_ids, state.remaining_life_km):
        life_km[e] = min(life_km[e], km)
    np.testing.assert_allclose(data["log10_life_km"], np.log10([life_km[e] for e in eids]), rtol=1e-12)
    live = set(hotspots.element_ids.tolist())
    np.testing.assert_array_equal(data["is_hotspot"], [float(e in live) for e in eids])


def test_all_points_equal_the_hotspot_run_at_the_hotspots(frame_run):
    table, hotspots, config, bag, state, _vtu, lines = frame_run
    assert len(state.element_ids) == table.n_points
    only = life(bag, config)
    index = {(e, p): i for i, (e, p) in enumerate(zip(state.element_ids, hotspot_names(state)[0]))}
    at = [index[(e, p)] for e, p in zip(only.element_ids, hotspot_names(only)[0])]
    np.testing.assert_allclose(np.asarray(state.damage_with_residue)[at], only.damage_with_residue, rtol=1e-12)
    np.testing.assert_array_equal(np.asarray(state.cycles_counted)[at], only.cycles_counted)
    damage = np.asarray(state.damage_with_residue)
    missed = damage > max(only.damage_with_residue)
    assert (f"{missed.sum()} of {table.n_points} points exceed" in lines[0]) if missed.any() else \
        "no point" in lines[0]


def test_missed_points_are_those_above_every_hotspot():
    damage = np.array([0.1, 0.5, 0.3, 0.7, 0.2, 0.6])
    live = np.array([False, True, False, False, True, False])
    np.testing.assert_array_equal(missed_points(damage, live), [3, 5])
    assert missed_points(damage, np.ones(6, bool)).size == 0


def test_missed_points_with_the_screening_margin_and_the_undecided_ones():
    """A float32 screening map: missed only beyond the margin, the points within it either way undecided."""
    damage = np.array([1.0, 1.0 + 1e-5, 1.0 - 1e-5, 1.001, 0.998, 1.0])
    live = np.array([True, False, False, False, False, False])
    np.testing.assert_array_equal(missed_points(damage, live), [3, 1])
    np.testing.assert_array_equal(missed_points(damage, live, 1e-4), [3])
    np.testing.assert_array_equal(missed_points(damage, live, 1e-4, undecided=True), [1, 5, 2])


def test_all_points_float32_screening_is_near_the_float64_map(frame_run):
    """``life(..., precision="float32")`` (``bogie life --all-points --screening``): the same cycles
    at the hotspots' worst points, damage within 1e-4 relative of the float64 map where it matters
    (a tenth of the worst live damage and more), and its summary flags with the margin."""
    table, hotspots, config, bag, state, vtu, _lines = frame_run
    screened = life(bag, config, all_points=True, precision="float32")
    a, b = np.asarray(state.damage_with_residue), np.asarray(screened.damage_with_residue)
    assert not np.array_equal(a, b)
    near = a >= a.max() / 100
    np.testing.assert_allclose(b[near], a[near], rtol=1e-4)
    lines = write_frame(screened, config, None, vtu.with_name("screened.vtu"), SCREENING_TOLERANCE)
    assert f"{SCREENING_TOLERANCE:.0e}" in lines[0]
    with pytest.raises(LifeInputError, match="--all-points"):
        life(bag, config, precision="float32")


def test_geometry_of_a_renamed_partial_build_is_found(frame_run):
    table = frame_run[0]
    recorded = table.provenance["geometry"]
    kind, path = geometry_file(table.provenance)
    assert kind == "bdf" and path.is_file()
    if ".partial" in recorded:            # the build wrote it in its work folder, since renamed
        assert ".partial" not in str(path)


#: Columns of the pictures' two views (the colour bar, which shows every colour, is right of them).
VIEWS_PX = slice(0, 1100)


def shows_colour_of(png, lives, index, columns=VIEWS_PX) -> int:
    """Pixels of the views (``columns``) of the picture ``png`` in the colour of
    ``lives[index]`` (report.frame_colours)."""
    from matplotlib.image import imread

    from bogie_bringup.frame_life import LIFE_CAP_KM
    from bogie_bringup.report import frame_colours

    colour = frame_colours(lives, LIFE_CAP_KM)[0][index, :3]
    views = imread(png)[:, columns, :3]
    return int(np.count_nonzero(np.all(np.abs(views - colour) < 2.5 / 255, axis=-1)))


def test_picture_colours_the_frame_by_each_elements_remaining_life(frame_run):
    """The PNG beside the VTU, read back: the demo's picture size, and the colour of the
    element of shortest life is on it (in the close-up around the worst point)."""
    from matplotlib.image import imread

    table, _hotspots, _config, _bag, state, vtu, lines = frame_run
    png = vtu.with_suffix(".png")
    assert f"picture {png}" in lines[-1]
    assert imread(png).shape[:2] == (605, 1430)              # 13 x 5.5 in at 110 dpi, two views
    life_km = np.asarray(state.remaining_life_km)
    assert np.isfinite(life_km).all() and life_km.min() < life_km.max()
    shortest = int(np.argmin(life_km))
    assert shows_colour_of(png, life_km, shortest) > 50
    assert shows_colour_of(png, life_km, shortest, columns=slice(600, 1100)) > 50   # in the close-up too
    median = int(np.argsort(life_km)[life_km.size // 2])
    assert shows_colour_of(png, life_km, median) > 50


def test_picture_draws_a_mesh_of_mixed_element_types(tmp_path):
    """Triangles, quads and a hexahedron in one mesh (the case that stopped the picture): each
    shell cell is one face, the solid its six; a triangle repeats its last corner."""
    from matplotlib.image import imread

    from bogie_bringup.frame_life import cell_faces, write_picture
    from bogie_stress.table_mesh import TableMesh

    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0],
                       [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float) * 0.1
    blocks = [("triangle", np.array([[1, 4, 5]])), ("quad", np.array([[1, 5, 2, 1]])),
              ("hexahedron", np.array([[0, 1, 2, 3, 6, 7, 8, 9]]))]
    mesh = TableMesh(points, blocks, np.array([11, 12, 13]), np.array([0, 1, 2, 2]))
    corners, cell = cell_faces(mesh)
    np.testing.assert_array_equal(cell, [0, 1] + [2] * 6)
    np.testing.assert_array_equal(corners[0], points[[1, 4, 5, 5]])
    np.testing.assert_array_equal(corners[2], points[[0, 1, 2, 3]])
    png = write_picture(tmp_path / "mixed.png", mesh, [1e3, 1e5, 1e7, 1e6], points[4], "mixed")
    assert imread(png).shape[:2] == (605, 1430)
    assert shows_colour_of(png, [1e3, 1e5, 1e7, 1e6], 0) > 50         # the triangle, in its own colour
