"""The whole frame (``--all-points`` of ``bogie life`` and ``bogie fleet``): every stress
point of the table counted, written as a VTU file of the frame mesh for ParaView, and the
points the live hotspot selection missed.

VTU cell data, one cell per FE element (an element's worst stress point: for the built-in
shell model the worse of its two fibres z1, z2):

* ``damage``: Miner damage with the residue's half cycles [-] (max over the points);
* ``log10_life_km``: log10 of the remaining life [km] at the run's damage rate (min over
  the points; NaN where no point has damage or the run has no distance: no finite life);
* ``max_range_pa``: the largest stress range counted [Pa] (max);
* ``is_hotspot``: 1 where a point of the element is one of the live graph's hotspots;
* ``element_id``: the FE element id.

A point is *missed* when its damage exceeds the largest damage of the live hotspot set:
the hotspots, chosen from unit loads, do not contain the worst point of this history. A map
counted by the float32 screening kernel (``--screening``, ``bogie_stress.superposed_rainflow``)
compares with a margin (:data:`SCREENING_TOLERANCE`): missed is then above the worst live
hotspot's damage by more than the margin, and the points within it either way are listed
as undecided at that precision (count them in float64, without ``--screening``).

Beside the VTU, a PNG of the same frame (:func:`write_picture`), drawn as the demo draws its
life map (``report.plot_frame_life``): every element coloured by log10 of its remaining
life [km] (:data:`LIFE_CAP_KM` and beyond in the top colour, no finite life grey), the worst
point marked, seen from above and from inside the frame around that point.  Any mix of
element types is drawn: shells as their polygon, solids by their faces
(:func:`cell_faces`), a triangle as a quad whose last corner repeats.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

#: Remaining lives [km] coloured up to this value (longer lives in the top colour): about 300
#: years at 1,000 km a day, beyond any service life of a bogie frame.
LIFE_CAP_KM = 1e8
#: Relative margin on damage of the float32 screening map. bench_whole_frame measures how far its
#: damages move from the float64 ones where the missed flag is decided (points with a tenth of
#: the worst live hotspot's damage or more): 4e-7 relative on the built-in frame's track forces
#: (0 of the 100 most damaged points change rank); over every point of a random plane-stress
#: table, 1.5e-5 (the bogie_stress tests). This margin is several times the larger.
SCREENING_TOLERANCE = 1e-4
SCREENING_HELP = ("with --all-points: count the frame by the float32 screening kernel (about 1.5x faster; damage "
                  f"within a few 1e-6 of float64 at the most damaged points; missed points flagged with a margin of "
                  f"{SCREENING_TOLERANCE:.0e}, the undecided ones listed); the live hotspots stay float64")
#: Radius [m] of the close-up view around the worst point.
CLOSE_UP_M = 0.25
#: Corner lists of the faces of each cell type (VTK corner order), for the picture.
FACES = {"triangle": ((0, 1, 2),), "quad": ((0, 1, 2, 3),),
         "tetra": ((0, 1, 2), (0, 1, 3), (1, 2, 3), (0, 2, 3)),
         "wedge": ((0, 1, 2), (3, 4, 5), (0, 1, 4, 3), (1, 2, 5, 4), (2, 0, 3, 5)),
         "hexahedron": ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7))}


def hotspot_mask(table, hotspot_table) -> np.ndarray:
    """Per point of ``table``: whether it is one of ``hotspot_table``'s points."""
    live = set(zip(hotspot_table.element_ids.tolist(), hotspot_table.point_labels.tolist()))
    return np.array([(e, p) in live for e, p in zip(table.element_ids.tolist(), table.point_labels.tolist())])


def missed_points(damage, is_hotspot, tolerance: float = 0.0, undecided: bool = False) -> np.ndarray:
    """Indices of the points whose damage exceeds every live hotspot's by more than the relative
    ``tolerance``, worst first; ``undecided``: instead, those of the other points within the
    tolerance of it either way."""
    damage = np.asarray(damage, dtype=float)
    is_hotspot = np.asarray(is_hotspot, dtype=bool)
    if not is_hotspot.any() or is_hotspot.all():
        return np.zeros(0, dtype=np.int64)
    worst_live = damage[is_hotspot].max()
    above = damage > worst_live * (1.0 + tolerance)
    if undecided:
        above = ~above & (damage >= worst_live * (1.0 - tolerance))
    index = np.flatnonzero(above & ~is_hotspot)
    return index[np.argsort(-damage[index], kind="stable")]


def write_vtu(path, mesh, damage, max_range_pa, remaining_km, is_hotspot) -> Path:
    """The VTU file of the module docstring; the per-point arrays are in the order of the
    points of the table whose mesh ``mesh`` is (``bogie_stress.table_mesh.table_mesh``)."""
    import meshio
    from bogie_stress.table_mesh import element_reduce

    with np.errstate(divide="ignore"):
        log_life = np.log10(np.asarray(remaining_km, dtype=float))
    log_life[~np.isfinite(log_life)] = np.nan
    per_cell = {"damage": element_reduce(mesh, damage, "max"),
                "log10_life_km": element_reduce(mesh, np.where(np.isnan(log_life), np.inf, log_life), "min"),
                "max_range_pa": element_reduce(mesh, max_range_pa, "max"),
                "is_hotspot": element_reduce(mesh, np.asarray(is_hotspot, dtype=float), "max"),
                "element_id": mesh.element_ids.astype(float)}
    per_cell["log10_life_km"][~np.isfinite(per_cell["log10_life_km"])] = np.nan
    sizes = np.cumsum([0] + [len(rows) for _type, rows in mesh.blocks])
    cell_data = {name: [values[sizes[k]:sizes[k + 1]] for k in range(len(mesh.blocks))]
                 for name, values in per_cell.items()}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meshio.write(path, meshio.Mesh(mesh.points_m, mesh.blocks, cell_data=cell_data))
    return path


def missed_summary(damage, is_hotspot, names, top: int = 5, tolerance: float = 0.0) -> list[str]:
    """Console lines on the points the hotspot selection missed (``names``: per point; with a
    ``tolerance``, :func:`missed_points`' margin, also the undecided points)."""
    damage = np.asarray(damage, dtype=float)
    is_hotspot = np.asarray(is_hotspot, dtype=bool)
    n_live = int(np.count_nonzero(is_hotspot))
    if n_live in (0, damage.size):
        return [f"every point is a hotspot here ({damage.size} points): nothing to compare"]
    worst_live = damage[is_hotspot].max()
    missed = missed_points(damage, is_hotspot, tolerance)
    margin = f" by more than {tolerance:.0e} (the float32 screening's margin)" if tolerance else ""
    undecided = missed_points(damage, is_hotspot, tolerance, undecided=True) if tolerance else missed[:0]
    lines = [f"float32 screening: {undecided.size} points within {tolerance:.0e} of the worst live hotspot's damage "
             f"are undecided at this precision (count them in float64, without --screening): "
             + ", ".join(names[i] for i in undecided[:top]) + (" ..." if undecided.size > top else "")
             ] if undecided.size else []
    if missed.size == 0:
        return [f"hotspot selection: no point of the {damage.size} exceeds the worst of the {n_live} live "
                f"hotspots (D = {worst_live:.3e}){margin}"] + lines
    listed = ", ".join(f"{names[i]} (D = {damage[i]:.3e})" for i in missed[:top])
    return [f"MISSED BY THE HOTSPOT SELECTION: {missed.size} of {damage.size} points exceed the worst of the "
            f"{n_live} live hotspots (D = {worst_live:.3e}){margin}: {listed}"
            + (" ..." if missed.size > top else "")] + lines


def cell_faces(mesh) -> tuple[np.ndarray, np.ndarray]:
    """(corners [m] (n_faces, 4, 3), cell index of each face) of every cell of ``mesh``, in
    the order of ``mesh.element_ids``: a shell cell is one face, a solid one its faces
    (:data:`FACES`); a face of three corners repeats its last one (a quad with a side of
    length zero draws as the triangle)."""
    corners, cells, first = [], [], 0
    for cell_type, rows in mesh.blocks:
        for face in FACES[cell_type]:
            picked = list(face) + [face[-1]] * (4 - len(face))
            corners.append(mesh.points_m[rows[:, picked]])
            cells.append(first + np.arange(len(rows)))
        first += len(rows)
    return np.concatenate(corners), np.concatenate(cells)


def write_picture(path, mesh, remaining_km, worst_point_m, title: str) -> Path:
    """The PNG of the module docstring (``remaining_km``: per point of the table)."""
    from bogie_stress.table_mesh import element_reduce

    from .report import plot_frame_life

    corners, cell = cell_faces(mesh)
    life = element_reduce(mesh, remaining_km, "min")[cell]
    centres = corners.mean(axis=1)
    h = np.asarray(worst_point_m, float)
    inward = mesh.points_m.mean(axis=0) - h
    inward[2] = 0.0
    towards_inside = inward / (np.linalg.norm(inward) or 1.0) + np.array([0.0, 0.0, 0.5])
    views = [("from above", (0.0, 0.0, 1.0), np.ones(len(cell), bool)),
             (f"from inside the frame, {CLOSE_UP_M} m around the worst point", towards_inside,
              np.linalg.norm(centres - h, axis=1) < CLOSE_UP_M)]
    return plot_frame_life(corners, life, h, views, Path(path), title, LIFE_CAP_KM, quantity="remaining life [km]",
                           beyond="no failure in service", marker="worst point")


def frame_outputs(vtu, table, hotspot_table, damage, max_range_pa, remaining_km, mesh=None,
                  title: str = "", tolerance: float = 0.0) -> list[str]:
    """Write the VTU and the picture (the VTU's name with ``.png``) of ``table``'s points
    (``hotspot_table``: the live hotspots; ``mesh``: the table's, read if not given) and
    return the summary lines: the missed points (``tolerance``: :func:`missed_summary`'s;
    :data:`SCREENING_TOLERANCE` for a float32 screening map), then where the files are."""
    from bogie_stress.table_mesh import table_mesh

    mesh = table_mesh(table) if mesh is None else mesh
    is_hotspot = hotspot_mask(table, hotspot_table)
    path = write_vtu(vtu, mesh, damage, max_range_pa, remaining_km, is_hotspot)
    worst = int(np.argmax(np.asarray(damage, dtype=float)))
    names = [f"{e}:{p}" for e, p in zip(table.element_ids.tolist(), table.point_labels.tolist())]
    picture = write_picture(path.with_suffix(".png"), mesh, remaining_km, table.coordinates_m[worst],
                            f"{title or path.stem}: remaining life of every element (worst point {names[worst]})")
    return missed_summary(damage, is_hotspot, names, tolerance=tolerance) + [
        f"whole frame: {path} (cell data damage, log10_life_km, max_range_pa, is_hotspot; open in ParaView), "
        f"picture {picture}"]
