"""Model configuration: YAML files validated on load into frozen dataclasses (SI units).

The file layout is the one of ``config/table_8_2.yaml`` (the thesis's Table 8.2 vehicle and
track, which is also the default). Every entry is checked: unknown keys, missing keys,
non-numeric values and non-positive masses / stiffnesses are reported as ``ConfigError`` naming
the file, the line and the dotted key, e.g. ``table.yaml:12: track.pad_stiffness_n_m: must be > 0``.

Conventions (also see ``vehicle.py`` and ``track.py``):
- vehicle masses and inertias are those of the WHOLE bodies; the half-vehicle model on one rail
  takes half of each (``vehicle.py``);
- suspension and track values are per rail side (one primary spring per wheel on that rail,
  one secondary spring per bogie side, one rail seat per sleeper), as in Zhai et al. (2001);
- ``bogie_centre_distance_m`` and ``wheelbase_m`` are full distances; the lever arms are halves.
"""
from __future__ import annotations

import dataclasses
import math
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import yaml

from .errors import ConfigError, DynamicsInputError

DEFAULT_CONFIG_NAME = "table_8_2.yaml"


@dataclasses.dataclass(frozen=True)
class VehicleParams:
    """Whole-vehicle masses (kg), inertias (kg m^2), per-side suspension (N/m, N s/m), lengths (m)."""

    carriage_mass_kg: float
    carriage_pitch_inertia_kg_m2: float
    bogie_mass_kg: float
    bogie_pitch_inertia_kg_m2: float
    wheelset_mass_kg: float
    primary_stiffness_n_m: float
    primary_damping_n_s_m: float
    secondary_stiffness_n_m: float
    secondary_damping_n_s_m: float
    bogie_centre_distance_m: float
    wheelbase_m: float
    wheel_radius_m: float


@dataclasses.dataclass(frozen=True)
class TrackParams:
    """Per-rail-seat track values (Table 8.2 / Zhai et al. 2001), SI units."""

    rail_bending_stiffness_n_m2: float
    rail_mass_kg_m: float
    sleeper_mass_kg: float
    sleeper_spacing_m: float
    pad_stiffness_n_m: float
    pad_damping_n_s_m: float
    ballast_mass_kg: float
    ballast_stiffness_n_m: float
    ballast_damping_n_s_m: float
    subgrade_stiffness_n_m: float
    subgrade_damping_n_s_m: float
    shear_stiffness_n_m: float
    shear_damping_n_s_m: float

    def support_stiffness_per_sleeper_n_m(self) -> float:
        """Static stiffness of one rail seat: pad, ballast and subgrade in series (N/m)."""
        return 1.0 / (1.0 / self.pad_stiffness_n_m + 1.0 / self.ballast_stiffness_n_m
                      + 1.0 / self.subgrade_stiffness_n_m)

    def foundation_modulus_n_m2(self) -> float:
        """Winkler modulus k of the equivalent continuous support (N/m per m of rail)."""
        return self.support_stiffness_per_sleeper_n_m() / self.sleeper_spacing_m

    def critical_speed_m_s(self) -> float:
        """Critical speed of a beam on a Winkler foundation, v_cr = (4 k EI / m^2)^(1/4)
        (Fryba, Vibration of solids and structures under moving loads, 1999, ch. 3)."""
        k = self.foundation_modulus_n_m2()
        return (4.0 * k * self.rail_bending_stiffness_n_m2 / self.rail_mass_kg_m ** 2) ** 0.25


@dataclasses.dataclass(frozen=True)
class ContactParams:
    """Wheel-rail contact: Hertz P = C_H delta^1.5 (``law: hertz``), or a bilateral linear
    spring P = k delta (``law: linear``, only for verification, e.g. the energy test)."""

    hertz_coefficient_n_m1_5: float
    law: str = "hertz"
    linear_stiffness_n_m: float = 0.0


@dataclasses.dataclass(frozen=True)
class SolverParams:
    """Discretisation: time step (s), rail modes, sleepers in the moving window, the
    Newton tolerance on the contact compressions (m), and whether the rail modes left out
    are added as a static correction (``newmark_kernel``: the mode-acceleration method)."""

    time_step_s: float = 1.0e-4
    modes: int = 186
    sleepers: int = 62
    newton_tolerance_m: float = 1.0e-12
    newton_max_iterations: int = 50
    static_correction: bool = True


@dataclasses.dataclass(frozen=True)
class ModelConfig:
    """The whole vehicle-track model: vehicle, track and solver parameters (SI units)."""

    vehicle: VehicleParams
    track: TrackParams
    contact: ContactParams
    solver: SolverParams
    gravity_m_s2: float = 9.81
    source: str = "<dict>"

    def replace(self, **sections: Any) -> "ModelConfig":
        """Copy with some fields of some sections replaced: ``cfg.replace(solver={'modes': 50})``."""
        changes = {}
        for name, value in sections.items():
            if name not in ("vehicle", "track", "contact", "solver"):
                raise ConfigError(f"{self.source}: {name}: unknown section")
            current = getattr(self, name)
            if isinstance(value, dict):
                known = {f.name for f in dataclasses.fields(current)}
                unknown = sorted(set(value) - known)
                if unknown:
                    raise ConfigError(f"{self.source}: {name}.{unknown[0]}: unknown key")
                value = {k: (float(v) if isinstance(v, int) and not isinstance(v, bool)
                             and isinstance(getattr(current, k), float) else v) for k, v in value.items()}
                changes[name] = dataclasses.replace(current, **value)
            else:
                changes[name] = value
        new = dataclasses.replace(self, **changes)
        validate(new)
        return new


# ---------------------------------------------------------------------------------------------
# YAML with line numbers

def _to_python(node: yaml.Node, path: tuple, lines: dict) -> Any:
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        out = {}
        for key_node, value_node in node.value:
            key = key_node.value
            lines[path + (key,)] = key_node.start_mark.line + 1
            out[key] = _to_python(value_node, path + (key,), lines)
            lines[path + (key,)] = key_node.start_mark.line + 1
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_to_python(v, path + (i,), lines) for i, v in enumerate(node.value)]
    value = yaml.safe_load(yaml.serialize(node))
    if isinstance(value, str) and node.style is None:
        try:  # YAML 1.1 reads 2.312e6 (no '.' or sign in the exponent) as a string
            return float(value)
        except ValueError:
            pass
    return value


def _where(source: str, lines: Mapping, path: tuple) -> str:
    line = lines.get(path)
    while line is None and path:
        path = path[:-1]
        line = lines.get(path)
    return f"{source}:{line}" if line is not None else source


_POSITIVE = "positive"
_NONNEG = "nonnegative"

_VEHICLE_FIELDS = {f.name: _POSITIVE for f in dataclasses.fields(VehicleParams)}
_VEHICLE_FIELDS.update(primary_damping_n_s_m=_NONNEG, secondary_damping_n_s_m=_NONNEG)
_VEHICLE_FIELDS["wheel_radius_m"] = (_POSITIVE, 0.46)

# Sun & Dhanasekar (2002): ballast and subgrade damping at 40 % of critical, shear coupling
# elements 0.3 x the ballast stiffness / damping, when not given.
DEFAULT_DAMPING_RATIO = 0.4
DEFAULT_SHEAR_FACTOR = 0.3


def _number(value: Any, where: str, key: str, rule: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}: {key}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{where}: {key}: must be finite, got {value!r}")
    if rule == _POSITIVE and value <= 0.0:
        raise ConfigError(f"{where}: {key}: must be > 0, got {value!r}")
    if rule == _NONNEG and value < 0.0:
        raise ConfigError(f"{where}: {key}: must be >= 0, got {value!r}")
    return value


def _section(data: Any, path: tuple, fields: dict, source: str, lines: dict) -> dict:
    """Check one mapping of the document at ``path`` against ``fields`` {key: rule or (rule, default)}."""
    name = ".".join(path)
    where = _where(source, lines, path)
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: {name}: expected a mapping")
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"{_where(source, lines, path + (unknown[0],))}: {name}.{unknown[0]}: "
                          f"unknown key (expected one of {', '.join(sorted(fields))})")
    out = {}
    for key, spec in fields.items():
        rule, default = spec if isinstance(spec, tuple) else (spec, None)
        if key not in data:
            if default is None:
                raise ConfigError(f"{where}: {name}.{key}: missing")
            out[key] = default
            continue
        out[key] = _number(data[key], _where(source, lines, path + (key,)), f"{name}.{key}", rule)
    return out


def _ballast(data: Any, source: str, lines: dict) -> dict:
    """Ballast given directly (mass_kg, stiffness_n_m) or by the Ahlbeck pyramid model."""
    from .ballast import pyramid_mass_kg, pyramid_stiffness_n_m

    path = ("track", "ballast")
    if not isinstance(data, dict):
        raise ConfigError(f"{_where(source, lines, path)}: track.ballast: expected a mapping")
    damping = {"damping_n_s_m": (_NONNEG, -1.0)}
    if "pyramid" in data:
        geo = _section(data["pyramid"], path + ("pyramid",), {
            "density_kg_m3": _POSITIVE, "modulus_pa": _POSITIVE, "height_m": _POSITIVE,
            "effective_length_m": _POSITIVE, "width_m": _POSITIVE,
            "friction_angle_deg": (_POSITIVE, 20.0)}, source, lines)
        extra = _section({k: v for k, v in data.items() if k != "pyramid"}, path, damping, source, lines)
        angle = math.radians(geo["friction_angle_deg"])
        args = (geo["height_m"], geo["effective_length_m"], geo["width_m"], angle)
        return {"mass_kg": pyramid_mass_kg(geo["density_kg_m3"], *args),
                "stiffness_n_m": pyramid_stiffness_n_m(geo["modulus_pa"], *args),
                "damping_n_s_m": extra["damping_n_s_m"]}
    return _section(data, path, {"mass_kg": _POSITIVE, "stiffness_n_m": _POSITIVE, **damping},
                    source, lines)


def config_from_dict(data: Mapping, source: str = "<dict>", lines: dict | None = None) -> ModelConfig:
    """Validate a configuration mapping (the parsed YAML) and build a ``ModelConfig``."""
    lines = lines or {}
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    known = {"vehicle", "track", "contact", "solver", "gravity_m_s2"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"{_where(source, lines, (unknown[0],))}: {unknown[0]}: unknown section "
                          f"(expected {', '.join(sorted(known))})")
    for required in ("vehicle", "track", "contact"):
        if required not in data:
            raise ConfigError(f"{source}: {required}: missing section")
    vehicle = VehicleParams(**_section(data["vehicle"], ("vehicle",), _VEHICLE_FIELDS, source, lines))

    track_raw = data["track"]
    if not isinstance(track_raw, dict):
        raise ConfigError(f"{_where(source, lines, ('track',))}: track: expected a mapping")
    if "ballast" not in track_raw:
        raise ConfigError(f"{_where(source, lines, ('track',))}: track.ballast: missing")
    ballast = _ballast(track_raw["ballast"], source, lines)
    track_fields = {"rail_bending_stiffness_n_m2": _POSITIVE, "rail_mass_kg_m": _POSITIVE,
                    "sleeper_mass_kg": _POSITIVE, "sleeper_spacing_m": _POSITIVE,
                    "pad_stiffness_n_m": _POSITIVE, "pad_damping_n_s_m": _NONNEG,
                    "subgrade_stiffness_n_m": _POSITIVE, "subgrade_damping_n_s_m": (_NONNEG, -1.0),
                    "shear_stiffness_n_m": (_NONNEG, -1.0), "shear_damping_n_s_m": (_NONNEG, -1.0),
                    "damping_ratio": (_NONNEG, DEFAULT_DAMPING_RATIO),
                    "shear_factor": (_NONNEG, DEFAULT_SHEAR_FACTOR)}
    t = _section({k: v for k, v in track_raw.items() if k != "ballast"}, ("track",), track_fields,
                 source, lines)
    from .ballast import critical_damping_n_s_m

    ratio, shear = t.pop("damping_ratio"), t.pop("shear_factor")
    if ballast["damping_n_s_m"] < 0:
        ballast["damping_n_s_m"] = critical_damping_n_s_m(ratio, ballast["stiffness_n_m"], ballast["mass_kg"])
    if t["subgrade_damping_n_s_m"] < 0:
        t["subgrade_damping_n_s_m"] = critical_damping_n_s_m(ratio, t["subgrade_stiffness_n_m"],
                                                             ballast["mass_kg"])
    if t["shear_stiffness_n_m"] < 0:
        t["shear_stiffness_n_m"] = shear * ballast["stiffness_n_m"]
    if t["shear_damping_n_s_m"] < 0:
        t["shear_damping_n_s_m"] = shear * ballast["damping_n_s_m"]
    track = TrackParams(ballast_mass_kg=ballast["mass_kg"], ballast_stiffness_n_m=ballast["stiffness_n_m"],
                        ballast_damping_n_s_m=ballast["damping_n_s_m"], **t)

    c = data["contact"]
    if isinstance(c, dict) and c.get("law", "hertz") not in ("hertz", "linear"):
        raise ConfigError(f"{_where(source, lines, ('contact', 'law'))}: contact.law: expected "
                          f"'hertz' or 'linear', got {c.get('law')!r}")
    law = c.get("law", "hertz") if isinstance(c, dict) else "hertz"
    cnum = _section({k: v for k, v in c.items() if k != "law"} if isinstance(c, dict) else c, ("contact",),
                    {"hertz_coefficient_n_m1_5": _POSITIVE,
                     "linear_stiffness_n_m": _POSITIVE if law == "linear" else (_NONNEG, 0.0)},
                    source, lines)
    contact = ContactParams(law=law, **cnum)

    solver_raw = data.get("solver", {})
    correction = solver_raw.get("static_correction", True) if isinstance(solver_raw, dict) else True
    if not isinstance(correction, bool):
        raise ConfigError(f"{_where(source, lines, ('solver', 'static_correction'))}: solver.static_correction: "
                          f"expected true or false, got {correction!r}")
    s = _section({k: v for k, v in solver_raw.items() if k != "static_correction"}
                 if isinstance(solver_raw, dict) else solver_raw, ("solver",), {
        "time_step_s": (_POSITIVE, 1.0e-4), "modes": (_POSITIVE, 186), "sleepers": (_POSITIVE, 62),
        "newton_tolerance_m": (_POSITIVE, 1.0e-12), "newton_max_iterations": (_POSITIVE, 50)},
        source, lines)
    for key in ("modes", "sleepers", "newton_max_iterations"):
        if s[key] != int(s[key]):
            raise ConfigError(f"{_where(source, lines, ('solver', key))}: solver.{key}: expected an "
                              f"integer, got {s[key]!r}")
        s[key] = int(s[key])
    solver = SolverParams(static_correction=correction, **s)
    gravity = _number(data.get("gravity_m_s2", 9.81), _where(source, lines, ("gravity_m_s2",)),
                      "gravity_m_s2", _NONNEG)
    cfg = ModelConfig(vehicle=vehicle, track=track, contact=contact, solver=solver,
                      gravity_m_s2=gravity, source=source)
    validate(cfg)
    return cfg


def validate(cfg: ModelConfig) -> None:
    """Cross-field checks that a single entry cannot express."""
    where = cfg.source
    if cfg.solver.sleepers < 10:
        raise ConfigError(f"{where}: solver.sleepers: at least 10 sleepers needed, got {cfg.solver.sleepers}")
    window = (cfg.solver.sleepers + 1) * cfg.track.sleeper_spacing_m
    length = cfg.vehicle.bogie_centre_distance_m + cfg.vehicle.wheelbase_m
    if window < length + 4 * cfg.track.sleeper_spacing_m:
        raise ConfigError(f"{where}: solver.sleepers: the track window ({window:.2f} m) must be longer "
                          f"than the vehicle ({length:.2f} m) plus 4 sleeper bays")
    for section in (cfg.vehicle, cfg.track):
        for f in dataclasses.fields(section):
            value = getattr(section, f.name)
            if not (isinstance(value, float) and math.isfinite(value)):
                raise ConfigError(f"{where}: {f.name}: must be a finite number, got {value!r}")
            if value < 0 or (value == 0 and "damping" not in f.name and "shear" not in f.name):
                raise ConfigError(f"{where}: {f.name}: must be > 0, got {value!r}")
    if cfg.vehicle.wheelbase_m >= cfg.vehicle.bogie_centre_distance_m:
        raise ConfigError(f"{where}: vehicle.wheelbase_m: must be shorter than bogie_centre_distance_m")


def invalid_yaml(source: str, exc: yaml.YAMLError, error: type = ConfigError) -> DynamicsInputError:
    """The error for text that is not YAML: ``<source>:<line>: invalid YAML: <problem>``."""
    mark = getattr(exc, "problem_mark", None)
    line = f":{mark.line + 1}" if mark else ""
    return error(f"{source}{line}: invalid YAML: {getattr(exc, 'problem', exc)}")


def load_config(path: str | Path | None = None) -> ModelConfig:
    """Load and validate a YAML model configuration; ``None`` gives the Table 8.2 default."""
    if path is None:
        text = resources.files(__package__).joinpath("config", DEFAULT_CONFIG_NAME).read_text()
        source = DEFAULT_CONFIG_NAME
    else:
        p = Path(path)
        try:
            text = p.read_text()
        except OSError as exc:
            raise ConfigError(f"{p}: cannot read configuration: {exc.strerror}") from None
        source = str(p)
    try:
        node = yaml.compose(text)
    except yaml.YAMLError as exc:
        raise invalid_yaml(source, exc) from None
    if node is None:
        raise ConfigError(f"{source}: empty configuration")
    lines: dict = {}
    data = _to_python(node, (), lines)
    return config_from_dict(data, source, lines)


def default_config() -> ModelConfig:
    """The Table 8.2 vehicle on the Table 8.2 track (thesis chapter 8, from Zhai et al. 2001)."""
    return load_config(None)
