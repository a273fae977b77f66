"""The unit-stress table: stress tensors of each force channel's unit load case.

Built once from a static FE run (:meth:`UnitStressTable.from_op2`), saved as a compressed
``.npz`` (:meth:`save` / :meth:`load`, format version :data:`FORMAT_VERSION`), and used on
line to turn force histories into stress histories (:meth:`superpose`). Per stress point it
holds the element id, the point label (``centroid``, ``corner:<grid>``, ``z1``, ``z2``,
``corner:<grid>:z1`` ...), element type, tensor frame, coordinates [m] and, per channel,
the 6-component tensor [Pa] of the unit load; plus provenance (OP2 path and SHA-256,
subcases, unit loads, solver, geometry source, unit factors).
"""
from __future__ import annotations

import json
import zipfile
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from .channel_map import parse_channels
from .errors import OP2Error, TableFileError
from .geometry import point_coordinates, read_bdf_geometry
from .op2_file import check_not_failed, check_op2_structure, identify_solver, sha256_of
from .op2_stress import check_invariants, read_op2_stress
from .superposition import MEASURES, superpose, superpose_tensors, unit_matrix
from .tensor_invariants import component_major, von_mises

#: Version of the npz layout; :meth:`UnitStressTable.load` refuses any other.
FORMAT_VERSION = 1
_ARRAYS = ("element_ids", "point_labels", "element_types", "frames", "coordinates_m",
           "unit_tensors_pa", "unit_loads_n")


class UnitStressTable:
    """Unit-load stress tensors at FE stress points, ready for superposition.

    ``unit_tensors_pa[k, i]`` is the tensor ``(sxx, syy, szz, txy, tyz, tzx)`` [Pa] at
    point ``i`` under channel ``k``'s unit load ``unit_loads_n[k]`` [N], in the frame
    ``frames[i]`` (the same for every channel).
    """

    def __init__(self, channels: Iterable[str], element_ids, point_labels, element_types,
                 frames, coordinates_m, unit_tensors_pa, unit_loads_n,
                 provenance: Mapping) -> None:
        self.channels = tuple(channels)
        self.element_ids = np.asarray(element_ids, dtype=np.int64)
        self.point_labels = np.asarray(point_labels, dtype=str)
        self.element_types = np.asarray(element_types, dtype=str)
        self.frames = np.asarray(frames, dtype=str)
        self.coordinates_m = np.asarray(coordinates_m, dtype=float).reshape(-1, 3)
        self.unit_tensors_pa = np.asarray(unit_tensors_pa, dtype=float)
        self.unit_loads_n = np.asarray(unit_loads_n, dtype=float)
        self.provenance = dict(provenance)
        self._labels = None        # made on first use (labels)
        n_points, n_channels = len(self.element_ids), len(self.channels)
        for name in ("point_labels", "element_types", "frames", "coordinates_m"):
            if len(getattr(self, name)) != n_points:
                raise ValueError(f"{name}: {len(getattr(self, name))} entries for "
                                 f"{n_points} stress points")
        if self.unit_tensors_pa.shape != (n_channels, n_points, 6):
            raise ValueError(f"unit_tensors_pa: shape {self.unit_tensors_pa.shape}, expected "
                             f"{(n_channels, n_points, 6)} (channels, points, 6)")
        if self.unit_loads_n.shape != (n_channels,) or not np.all(self.unit_loads_n != 0):
            raise ValueError(f"unit_loads_n: need {n_channels} non-zero unit loads")
        if len(set(self.channels)) != n_channels:
            raise ValueError(f"channels: duplicate names in {list(self.channels)}")
        self._matrix = unit_matrix(self.unit_tensors_pa, self.unit_loads_n)
        self._by_component = component_major(self._matrix.reshape(self._matrix.shape[0], -1, 6))
        self._unit_vm = von_mises(self.unit_tensors_pa) / self.unit_loads_n[:, None]

    # ----------------------------------------------------------------- building
    @classmethod
    def from_op2(cls, op2_path, channels, *, bdf_path=None, stress_unit_pa: float = 1.0,
                 length_unit_m: float = 1.0) -> "UnitStressTable":
        """Table of the static subcases in ``op2_path`` named by ``channels``.

        ``channels``: ``{name: {"subcase": id, "unit_load": newtons}}`` or a YAML file of
        it. ``stress_unit_pa`` / ``length_unit_m``: size of the model's stress and length
        units (1.0 for an N-m-Pa model, 1e6 / 1e-3 for N-mm-MPa). Geometry for the point
        coordinates comes from ``bdf_path`` if given, else from the OP2's geometry tables,
        else from a BDF with the OP2's stem next to it; without any, coordinates are NaN.
        Raises :class:`OP2Error` naming the file and the problem.
        """
        op2_path = Path(op2_path)
        for name, value in (("stress_unit_pa", stress_unit_pa), ("length_unit_m", length_unit_m)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a finite positive factor (got {value!r})")
        parsed = parse_channels(channels)
        header_label = check_op2_structure(op2_path)
        check_not_failed(op2_path)
        subcases = sorted({channel.subcase for channel in parsed})
        stress = read_op2_stress(op2_path, subcases)
        deviations = {}
        for subcase, values in stress.subcases.items():
            try:
                deviations[subcase] = check_invariants(values)
            except OP2Error as error:
                raise OP2Error(f"{op2_path}: {error}") from error
        model, geometry = _geometry_model(op2_path, stress.model, bdf_path)
        coordinates = point_coordinates(stress.points, model, length_unit_m)
        tensors = np.stack([stress.subcases[c.subcase].tensors for c in parsed]) * stress_unit_pa
        provenance = {
            "op2_path": str(op2_path.resolve()),
            "op2_sha256": sha256_of(op2_path),
            "subcases": {c.name: c.subcase for c in parsed},
            "unit_loads_n": {c.name: c.unit_load_n for c in parsed},
            "solver": identify_solver(op2_path, header_label),
            "geometry": geometry,
            "stress_unit_pa": float(stress_unit_pa),
            "length_unit_m": float(length_unit_m),
            "invariant_check_max_deviation": max(deviations.values()),
        }
        p = stress.points
        return cls([c.name for c in parsed], p.element_ids, p.point_labels, p.element_types,
                   p.frames, coordinates, tensors, [c.unit_load_n for c in parsed], provenance)

    # ---------------------------------------------------------------- using
    @property
    def n_points(self) -> int:
        """Number of stress points (columns of :meth:`superpose`)."""
        return len(self.element_ids)

    def labels(self) -> list[str]:
        """Human-readable name per point, e.g. ``"CHEXA 1 corner:5"`` (a new list each call).

        Made from Python values, not numpy scalars (4x faster for the whole frame's 72,448
        points), once: ``bogie life`` / ``bogie fleet --all-points`` ask for them per bag."""
        if self._labels is None:
            self._labels = [f"{t} {e} {p}" for t, e, p in zip(self.element_types.tolist(), self.element_ids.tolist(),
                                                              self.point_labels.tolist())]
        return list(self._labels)

    def superpose(self, forces, measure: str = "signed_von_mises", threads: int | None = None) -> np.ndarray:
        """Stress [Pa], shape (n_samples, n_points), under ``forces`` [N] shaped
        (n_samples, n_channels) in :attr:`channels` order; ``measure`` one of
        ``signed_von_mises``, ``max_principal``, ``von_mises``, ``thesis_von_mises_sum``
        (see :mod:`bogie_stress.superposition`); the points shared out over ``threads``
        threads (None or 0: every core; the result is bit-identical for any count)."""
        if measure not in MEASURES:
            raise ValueError(f"measure: {measure!r} is not one of {list(MEASURES)}")
        return superpose(self._by_component, self._unit_vm, self._check_forces(forces), measure, threads)

    def superpose_tensors(self, forces) -> np.ndarray:
        """Stress tensors [Pa], shape (n_samples, n_points, 6), under ``forces`` [N]."""
        return superpose_tensors(self._matrix, self._check_forces(forces))

    def _check_forces(self, forces) -> np.ndarray:
        forces = np.asarray(forces, dtype=float)
        if forces.ndim != 2 or forces.shape[1] != len(self.channels):
            raise ValueError(f"forces: shape {forces.shape}, expected (n_samples, "
                             f"{len(self.channels)}) with columns {list(self.channels)}")
        if not np.all(np.isfinite(forces)):
            raise ValueError("forces: contains NaN or Inf")
        return forces

    # ---------------------------------------------------------------- subsets
    def point_index(self, element_id: int, point_label: str | None = None) -> list[int]:
        """Indices of the points of ``element_id`` (only ``point_label`` if given)."""
        mask = self.element_ids == int(element_id)
        if point_label is not None:
            mask &= self.point_labels == point_label
        found = np.flatnonzero(mask).tolist()
        if not found:
            what = f"element {element_id}" + (f" point {point_label!r}" if point_label else "")
            raise ValueError(f"hotspots: {what} is not in the table")
        return found

    def subset(self, indices: Iterable[int]) -> "UnitStressTable":
        """A table of the points ``indices`` only (e.g. the hotspots), in that order."""
        index = np.asarray(list(indices), dtype=np.int64)
        if index.size == 0:
            raise ValueError("hotspots: an empty selection")
        if index.min() < 0 or index.max() >= self.n_points or len(set(index.tolist())) != index.size:
            raise ValueError(f"hotspots: indices must be distinct and in [0, {self.n_points})")
        return UnitStressTable(self.channels, self.element_ids[index], self.point_labels[index],
                               self.element_types[index], self.frames[index],
                               self.coordinates_m[index], self.unit_tensors_pa[:, index],
                               self.unit_loads_n, self.provenance)

    def with_stress_concentration(self, element_ids: Iterable[int], factor: float,
                                  description: Mapping) -> "UnitStressTable":
        """A copy in which every point of ``element_ids`` has its tensors times ``factor``.

        For a notch factor Kt that the FE model's geometry does not resolve (a fillet a shell
        model has not got): applied to the unit tensors, so every measure and every force
        history sees it. Recorded in the provenance (``stress_concentration``: the factor, the
        number of elements and points, and ``description``).
        """
        if not (np.isfinite(factor) and factor > 0):
            raise ValueError(f"stress concentration factor: must be finite and positive (got {factor!r})")
        mask = np.isin(self.element_ids, np.asarray(list(element_ids), dtype=np.int64))
        tensors = self.unit_tensors_pa.copy()
        tensors[:, mask] *= factor
        entry = {"factor": float(factor), "elements": int(len(np.unique(self.element_ids[mask]))),
                 "points": int(mask.sum()), **dict(description)}
        provenance = {**self.provenance,
                      "stress_concentration": [*self.provenance.get("stress_concentration", []), entry]}
        return UnitStressTable(self.channels, self.element_ids, self.point_labels, self.element_types,
                               self.frames, self.coordinates_m, tensors, self.unit_loads_n, provenance)

    def select(self, points: Iterable) -> "UnitStressTable":
        """A table of the given points: each an element id (all its points) or an
        ``(element_id, point_label)`` pair, or a string ``"<eid>"`` / ``"<eid>:<label>"``."""
        indices: list[int] = []
        for point in points:
            if isinstance(point, str):
                eid, _, label = point.partition(":")
                point = (int(eid), label) if label else int(eid)
            found = (self.point_index(*point) if isinstance(point, tuple)
                     else self.point_index(point))
            indices.extend(i for i in found if i not in indices)
        return self.subset(indices)

    # ---------------------------------------------------------------- files
    def save(self, path) -> None:
        """Write the table as a compressed npz (format version :data:`FORMAT_VERSION`)."""
        meta = {"format_version": FORMAT_VERSION, "channels": list(self.channels),
                "provenance": self.provenance}
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        with open(Path(path), "wb") as stream:
            np.savez_compressed(stream, meta_json=np.array(json.dumps(meta)), **arrays)

    @classmethod
    def load(cls, path) -> "UnitStressTable":
        """Read a table written by :meth:`save`; :class:`TableFileError` if incompatible."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as npz:
                contents = {name: npz[name] for name in npz.files}
        except FileNotFoundError:
            raise TableFileError(f"{path}: no such table file") from None
        except (zipfile.BadZipFile, ValueError, OSError, EOFError) as error:
            raise TableFileError(f"{path}: not a unit-stress table (npz) file ({error})") from error
        if "meta_json" not in contents:
            raise TableFileError(f"{path}: not a unit-stress table (no meta_json entry)")
        try:
            meta = json.loads(str(contents["meta_json"]))
            version = meta["format_version"]
        except (ValueError, KeyError, TypeError) as error:
            raise TableFileError(f"{path}: damaged table metadata ({error})") from error
        if version != FORMAT_VERSION:
            raise TableFileError(f"{path}: table format version {version!r} is incompatible "
                                 f"with this bogie_stress (reads version {FORMAT_VERSION}); "
                                 f"rebuild it with 'bogie stress table'")
        missing = [name for name in _ARRAYS if name not in contents]
        if missing:
            raise TableFileError(f"{path}: table lacks the arrays {missing}")
        try:
            return cls(meta["channels"], *(contents[name] for name in _ARRAYS),
                       provenance=meta.get("provenance", {}))
        except ValueError as error:
            raise TableFileError(f"{path}: inconsistent table ({error})") from error


def _geometry_model(op2_path: Path, op2_model, bdf_path):
    """(model, description) of the geometry source for the point coordinates."""
    if bdf_path is not None:
        return read_bdf_geometry(Path(bdf_path)), f"BDF {Path(bdf_path).resolve()}"
    if getattr(op2_model, "nodes", None) and getattr(op2_model, "elements", None):
        return op2_model, "OP2 geometry tables"
    sibling = op2_path.with_suffix(".bdf")
    if sibling.is_file():
        return read_bdf_geometry(sibling), f"BDF {sibling.resolve()} (next to the OP2)"
    return None, "none (coordinates are NaN)"
