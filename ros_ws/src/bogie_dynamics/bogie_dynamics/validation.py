"""Validation cases of the vehicle-track model (issue tests 1-5): each returns the model's value
next to the analytical / standard reference. The tests assert on them; ``python -m
bogie_dynamics.validation`` prints the table.

References (closed forms, coded independently of the model):
1. beam on elastic foundation under a point load, w0 = P beta/(2k), beta = (k/4EI)^(1/4)
   (Hetenyi, Beams on Elastic Foundation, 1946);
2. constant load moving on it, steady state w0/sqrt(1 - (v/v_cr)^2), v_cr = (4 k EI/m^2)^(1/4)
   (Fryba, Vibration of Solids and Structures under Moving Loads, 1999, ch. 3; undamped);
3. dipped joint P2 force (Jenkins et al. 1974, British Rail):
   P2 = P0 + 2a V sqrt(Mu/(Mu+Mt)) [1 - pi Ct/(4 sqrt(Kt(Mu+Mt)))] sqrt(Kt Mu); its undamped part
   is exact for a mass Mu striking a mass Mt on a spring Kt at the velocity 2a V (plastic impact,
   then a half sine); the bracket is the first-order damping correction 1 - (pi/2) zeta.
   Equivalent track per wheel from the low-frequency expansion of the point receptance of a beam
   on an elastic foundation, 8EI beta^3 ((k + i w c - w^2 m)/k)^(3/4):
   Kt = 2k/beta, Mt = 3m/(2 beta), Ct = 3c/(2 beta);
4. the thesis scenario (ch. 8): contact loss then P1, P1 rising with speed;
5. convergence in modes, dt and window (P1 of the thesis scenario, and the sleeper-passing
   amplitude of the contact force on a perfect rail, against 800 modes); energy conservation
   of Newmark's average-acceleration rule for linear undamped systems (Hughes, The Finite
   Element Method, 1987, sec. 9.1.2).
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.signal import butter, sosfiltfilt

from .config import ModelConfig, default_config
from .irregularities import DippedJoint, RailIndentation
from .simulator import Simulator, simulate
from .track import rail_displacement_m, static_solution, track_blocks


@dataclasses.dataclass(frozen=True)
class Case:
    """One validation case: our computed value beside its reference value."""

    name: str
    computed: float
    reference: float
    unit: str

    @property
    def error(self) -> float:
        return self.computed / self.reference - 1.0


def boef_deflection_m(cfg: ModelConfig, load_n: float) -> float:
    t = cfg.track
    k = t.foundation_modulus_n_m2()
    beta = (k / (4 * t.rail_bending_stiffness_n_m2)) ** 0.25
    return load_n * beta / (2 * k)


def static_deflection_case(offset_m: float, modes: int = 200) -> Case:
    """Test 1: Table 8.2 track without shear coupling (the Winkler model has independent
    springs) on a 100-sleeper window; the load midway between sleepers (offset 0) or above one
    (offset L_s/2)."""
    cfg = default_config().replace(track={"shear_stiffness_n_m": 0.0}, solver={"modes": modes, "sleepers": 100})
    blocks = track_blocks(cfg)
    load = 1.0e5
    x = np.array([blocks.length_m / 2 + offset_m])
    w = rail_displacement_m(blocks, static_solution(blocks, x, [load]), x)[0]
    where = "between sleepers" if offset_m == 0 else "above a sleeper"
    return Case(f"1 static rail deflection, {where}", w, boef_deflection_m(cfg, load), "m")


def winkler_track(k_n_m2: float = 8.9e7, spacing_m: float = 0.2, zeta: float = 0.05) -> ModelConfig:
    """A beam on a (nearly massless) Winkler foundation: pads of stiffness k L_s on practically
    rigid supports, light pad damping zeta of critical (2 zeta sqrt(k m) per metre)."""
    base = default_config()
    m = base.track.rail_mass_kg_m
    return base.replace(
        track=dict(sleeper_spacing_m=spacing_m, pad_stiffness_n_m=k_n_m2 * spacing_m,
                   pad_damping_n_s_m=2 * zeta * np.sqrt(k_n_m2 * m) * spacing_m, sleeper_mass_kg=1e-3,
                   ballast_mass_kg=1e-3, ballast_stiffness_n_m=1e12, ballast_damping_n_s_m=0.0,
                   subgrade_stiffness_n_m=1e12, subgrade_damping_n_s_m=0.0, shear_stiffness_n_m=0.0,
                   shear_damping_n_s_m=0.0),
        solver=dict(modes=200, sleepers=200, time_step_s=2e-5))


def moving_load_case(ratio: float) -> Case:
    """Test 2: deflection under the load at v = ratio v_cr over the model's own static deflection
    (so that the small discretisation error cancels), vs 1/sqrt(1 - ratio^2)."""
    cfg = winkler_track()
    load = 1.0e5
    static = Simulator(cfg, 0.0, moving_loads_n=[load]).advance(5).rail_displacement_m[-1, 0]
    v = ratio * cfg.track.critical_speed_m_s()
    w = Simulator(cfg, v, moving_loads_n=[load]).advance(3000).rail_displacement_m[:, 0]
    return Case(f"2 moving-load amplification, v/v_cr = {ratio}", w[-600:].mean() / static,
                1 / np.sqrt(1 - ratio ** 2), "-")


def jenkins_track() -> ModelConfig:
    """Table 8.2 rail on a single-layer foundation, so that Jenkins' equivalent track follows
    unambiguously: stiff pads (rail and sleepers move together), sleepers on a ballast spring of
    the Table 8.2 series support stiffness (4.85e7 N/m per seat) and damping (5.88e4 N s/m),
    rigid subgrade, no shear coupling, negligible ballast mass."""
    return default_config().replace(track=dict(
        pad_stiffness_n_m=1e11, pad_damping_n_s_m=0.0, ballast_mass_kg=1.0, ballast_stiffness_n_m=4.85e7,
        ballast_damping_n_s_m=5.88e4, subgrade_stiffness_n_m=1e11, subgrade_damping_n_s_m=0.0,
        shear_stiffness_n_m=0.0, shear_damping_n_s_m=0.0))


def jenkins_p2_n(cfg: ModelConfig, p0_n: float, two_alpha: float, speed_m_s: float) -> tuple[float, float]:
    """Jenkins' P2 [N] and the P2 frequency [Hz] for the single-layer track of ``cfg``."""
    t = cfg.track
    k = t.foundation_modulus_n_m2()
    beta = (k / (4 * t.rail_bending_stiffness_n_m2)) ** 0.25
    m = t.rail_mass_kg_m + (t.sleeper_mass_kg + t.ballast_mass_kg) / t.sleeper_spacing_m
    c = t.ballast_damping_n_s_m / t.sleeper_spacing_m
    kt, mt, ct = 2 * k / beta, 1.5 * m / beta, 1.5 * c / beta
    mu = cfg.vehicle.wheelset_mass_kg / 2
    p2 = p0_n + two_alpha * speed_m_s * np.sqrt(mu / (mu + mt)) \
        * (1 - np.pi * ct / (4 * np.sqrt(kt * (mu + mt)))) * np.sqrt(kt * mu)
    return float(p2), float(np.sqrt(kt / (mu + mt)) / (2 * np.pi))


def dipped_joint_case(speed_m_s: float, alpha: float) -> tuple[Case, float]:
    """Test 3: P2 of the front wheel at a dipped joint (both angles alpha, 2 m ramps) vs Jenkins.
    P2 is the low-frequency peak, separated from the P1 spike by a zero-phase low-pass at 3 f2.
    Returns the case and the (unfiltered) P1 peak."""
    cfg = jenkins_track()
    joint = DippedJoint(position_m=3.0, angle_before_rad=alpha, angle_after_rad=alpha, ramp_length_m=2.0)
    r = simulate(cfg, duration=3.0 / speed_m_s + 0.02, speed=speed_m_s, irregularities=[joint])
    p0 = float(Simulator(cfg, speed_m_s).static_load_n[0])
    ref, f2 = jenkins_p2_n(cfg, p0, 2 * alpha, speed_m_s)
    sos = butter(4, 3 * f2, fs=1 / cfg.solver.time_step_s, output="sos")
    after = r.time > 3.0 / speed_m_s
    p = r.contact_force[:, 0]
    return (Case(f"3 dipped joint P2, V = {speed_m_s:g} m/s, 2a = {2 * alpha:g} rad",
                 float(sosfiltfilt(sos, p)[after].max()), ref, "N"), float(p[after].max()))


def thesis_scenario(speed_kmh: float, **solver) -> dict:
    """Test 4: 150 mm x 6 mm indentation 0.7 m ahead of the front wheelset (reached at 0.05 s at
    50 km/h, as in the thesis's Figure 8.1), Table 8.2; front wheelset and its primary spring."""
    v = speed_kmh / 3.6
    ind = RailIndentation(position_m=0.7, length_m=0.15, depth_m=0.006)
    r = simulate(None, duration=0.7 / v + 0.04, speed=v, irregularities=[ind], **solver)
    p = r.contact_force[:, 0]
    lost = np.flatnonzero(p == 0.0)
    first = int(lost[0]) if lost.size else None
    peak = first + int(np.argmax(p[first:])) if first is not None else int(np.argmax(p))
    return {"speed_kmh": speed_kmh, "static_n": float(p[0]), "contact_lost": lost.size > 0,
            "loss_time_s": float(r.time[first]) if first is not None else None,
            "entry_time_s": 0.7 / v, "lost_samples": int(lost.size),
            "loss_intervals": int(np.count_nonzero(np.diff((p == 0.0).astype(int)) == 1) + (p[0] == 0.0)),
            "p1_n": float(p[peak]), "p1_time_s": float(r.time[peak]),
            "primary_max_n": float(r.primary_force[:, 0].max()),
            "primary_min_n": float(r.primary_force[:, 0].min())}


def sleeper_passing_amplitude_n(speed_m_s: float = 25.0, **solver) -> float:
    """Test 5: amplitude [N] of the sleeper-passing harmonic (frequency v / L_s) of the front
    wheel's contact force on a perfect rail, Table 8.2, after a 0.4 s run-in: the Fourier
    coefficient over a whole number of sleeper periods of the next 0.4 s."""
    cfg = default_config().replace(solver=solver) if solver else default_config()
    dt, spacing = cfg.solver.time_step_s, cfg.track.sleeper_spacing_m
    sim = Simulator(cfg, speed_m_s)
    sim.advance(int(round(0.4 / dt)))
    r = sim.advance(int(round(0.4 / dt)))
    n = int(round(int(0.4 * speed_m_s / spacing) * spacing / (speed_m_s * dt)))
    p, t = r.contact_force[-n:, 0], r.time[-n:]
    phase = np.exp(-2j * np.pi * speed_m_s / spacing * t)
    return float(2.0 / n * abs(np.sum((p - p.mean()) * phase)))


def energy_drift() -> tuple[float, float]:
    """Test 5 (energy): undamped vehicle and track, bilateral linear contact, released at rest
    under gravity at standstill; (energy change over 5000 steps, energy scale) in J."""
    zero = dict.fromkeys(("pad_damping_n_s_m", "ballast_damping_n_s_m", "subgrade_damping_n_s_m",
                          "shear_damping_n_s_m"), 0.0)
    cfg = default_config().replace(track=zero, vehicle=dict(primary_damping_n_s_m=0.0,
                                                            secondary_damping_n_s_m=0.0),
                                   contact=dict(law="linear", linear_stiffness_n_m=1.0e9))
    sim = Simulator(cfg, 0.0, initial="rest")
    e0 = sim.mechanical_energy_j()
    r = sim.advance(5000)
    scale = float(sim.vehicle.gravity_force @ np.abs(r.vehicle_displacement_m).max(axis=0))
    return sim.mechanical_energy_j() - e0, scale


def main() -> int:
    rows = [static_deflection_case(0.0), static_deflection_case(0.2725),
            moving_load_case(0.3), moving_load_case(0.5)]
    for v, a in ((20.0, 0.005), (30.0, 0.005), (40.0, 0.003)):
        rows.append(dipped_joint_case(v, a)[0])
    print("| case | computed | reference | error |")
    print("|---|---:|---:|---:|")
    for c in rows:
        print(f"| {c.name} | {c.computed:.6g} {c.unit} | {c.reference:.6g} {c.unit} | {100 * c.error:+.2f} % |")
    print()
    print("| 4: speed [km/h] | contact lost | separations | loss at [s] (entry) | P1 [kN] at [s] | primary max [kN] |")
    print("|---:|---|---:|---|---:|---:|")
    for kmh in (50, 60, 80):
        s = thesis_scenario(kmh)
        print(f"| {kmh} | {s['contact_lost']} ({s['lost_samples']} samples) | {s['loss_intervals']} | "
              f"{s['loss_time_s']:.4f} ({s['entry_time_s']:.4f}) | {s['p1_n'] / 1e3:.1f} at {s['p1_time_s']:.4f} | "
              f"{s['primary_max_n'] / 1e3:.2f} |")
    print()
    print("| 5: modes (100 sleepers) | static correction | sleeper passing at 25 m/s [N] | P1 50 / 60 / 80 km/h [kN] "
          "| primary max 60 km/h [kN] |")
    print("|---:|---|---:|---:|---:|")
    rows = [(f"{n}", {"modes": n, "sleepers": 100, "static_correction": correction})
            for n in (100, 200, 250, 300, 400, 800) for correction in (False, True)]
    default = default_config().solver
    rows.append((f"{default.modes} on {default.sleepers} sleepers (default)", {}))
    for label, kw in rows:
        correction = kw.get("static_correction", default.static_correction)
        p1 = " / ".join(f"{thesis_scenario(kmh, **kw)['p1_n'] / 1e3:.2f}" for kmh in (50, 60, 80))
        print(f"| {label} | {'yes' if correction else 'no'} | {sleeper_passing_amplitude_n(**kw):.1f} | {p1} | "
              f"{thesis_scenario(60, **kw)['primary_max_n'] / 1e3:.3f} |")
    print()
    print("| 5: setting (60 km/h scenario, default modes) | P1 [kN] | primary max [kN] |")
    print("|---|---:|---:|")
    for label, kw in ([(f"dt {dt:g} s", {"time_step_s": dt}) for dt in (1e-4, 5e-5, 2.5e-5, 1.25e-5)]
                      + [(f"window {n} sleepers, {3 * n} modes", {"sleepers": n, "modes": 3 * n})
                         for n in (60, 62, 63, 100, 140)]):
        s = thesis_scenario(60, **kw)
        print(f"| {label} | {s['p1_n'] / 1e3:.1f} | {s['primary_max_n'] / 1e3:.3f} |")
    drift, scale = energy_drift()
    print()
    print(f"5 energy: change {drift:.3g} J over 5000 steps, relative to the energy scale {scale:.3g} J: "
          f"{drift / scale:.2g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
