"""Validation tests 2-5 of the issue (test 1 is in test_dyn_track.py), each against the analytical
or standard value computed by ``bogie_dynamics.validation`` (closed forms: see its docstring)."""
import numpy as np
import pytest

import bogie_dynamics as bd
from bogie_dynamics import validation as val
from bogie_dynamics.track_psd import RandomProfile


@pytest.mark.parametrize("ratio", [0.3, 0.5])
def test_2_moving_load_amplification(ratio):
    """Steady state under a constant moving load vs w0/sqrt(1 - (v/v_cr)^2) within 1 %
    (5 % damping changes the undamped value by < 0.2 % at these speeds)."""
    case = val.moving_load_case(ratio)
    assert case.computed == pytest.approx(case.reference, rel=0.01)


@pytest.mark.parametrize("speed, alpha", [(20.0, 0.005), (40.0, 0.003)])
def test_3_dipped_joint_p2_vs_jenkins(speed, alpha):
    """P2 within 15 % of Jenkins et al. (1974), both as total force and as dynamic increment.
    Formula P2 = P0 + 2a V sqrt(Mu/(Mu+Mt)) [1 - pi Ct/(4 sqrt(Kt(Mu+Mt)))] sqrt(Kt Mu), with
    Mu = 950 kg (half wheelset) and, for the single-layer test track (k = 8.89e7 N/m^2,
    beta = 1.354 1/m, m = 279.9 kg/m, c = 1.079e5 N s/m^2), Kt = 2k/beta = 1.314e8 N/m,
    Mt = 3m/(2 beta) = 310 kg, Ct = 3c/(2 beta) = 1.196e5 N s/m (validation.jenkins_p2_n)."""
    case, p1 = val.dipped_joint_case(speed, alpha)
    p0 = bd.Simulator(val.jenkins_track(), speed).static_load_n[0]
    assert p1 > case.computed          # the P1 spike comes first and is higher
    assert case.computed == pytest.approx(case.reference, rel=0.15)
    assert case.computed - p0 == pytest.approx(case.reference - p0, rel=0.15)


def test_4_indentation_contact_loss_then_p1_growing_with_speed():
    """Thesis ch. 8: 150 mm x 6 mm indentation at 50, 60, 80 km/h on Table 8.2: contact is lost at
    the indentation (not before the wheel reaches it), then the wheel strikes the rail (P1 several
    times the static load); P1 grows with speed while the primary force peak shrinks."""
    runs = [val.thesis_scenario(kmh) for kmh in (50, 60, 80)]
    for s in runs:
        assert s["contact_lost"], s
        assert s["loss_time_s"] >= s["entry_time_s"]
        assert s["p1_time_s"] > s["loss_time_s"] and s["p1_n"] > 3 * s["static_n"]
    p1 = [s["p1_n"] for s in runs]
    prim = [s["primary_max_n"] for s in runs]
    assert p1[0] < p1[1] < p1[2]
    assert prim[0] > prim[1] > prim[2]
    # thesis Fig. 8.1: several separations at 50 km/h, fewer at higher speed
    assert runs[0]["loss_intervals"] > 1 and runs[0]["loss_intervals"] >= runs[2]["loss_intervals"]


def test_5_default_is_converged_against_800_modes():
    """Issue 17: at the default (62 sleepers, 186 modes with the static correction of the
    modes left out) the sleeper-passing amplitude of the contact force (25 m/s, perfect rail)
    is within 2 % and P1 of the thesis indentation at 50, 60, 80 km/h within 0.5 % of 800
    plain modes on 100 sleepers; 200 plain modes on 100 sleepers (the default before issue 17)
    under-resolve the sleeper passing by ~30 %."""
    reference = {"modes": 800, "sleepers": 100, "static_correction": False}
    sp_ref = val.sleeper_passing_amplitude_n(**reference)
    assert val.sleeper_passing_amplitude_n() == pytest.approx(sp_ref, rel=0.02)
    assert val.sleeper_passing_amplitude_n(modes=200, sleepers=100, static_correction=False) < 0.8 * sp_ref
    for kmh in (50, 60, 80):
        p1 = val.thesis_scenario(kmh)["p1_n"]
        assert p1 == pytest.approx(val.thesis_scenario(kmh, **reference)["p1_n"], rel=0.005)


def test_5_convergence_in_modes():
    """P1 converges with the modal density (100 sleepers): successive changes shrink and 200 ->
    300 modes changes P1 by < 1.5 %; the primary force is converged already at 100 modes (< 0.5 %)."""
    values = {n: val.thesis_scenario(60, modes=n, sleepers=100) for n in (50, 100, 200, 300)}
    p1 = {n: v["p1_n"] for n, v in values.items()}
    steps = [abs(p1[b] - p1[a]) for a, b in ((50, 100), (100, 200), (200, 300))]
    assert steps[0] > steps[1] > steps[2]
    assert abs(p1[300] / p1[200] - 1) < 0.015
    assert abs(values[100]["primary_max_n"] / values[300]["primary_max_n"] - 1) < 0.005


def test_5_convergence_in_time_step():
    ref = val.thesis_scenario(60, time_step_s=1.25e-5)
    for dt in (1e-4, 5e-5):
        s = val.thesis_scenario(60, time_step_s=dt)
        assert s["p1_n"] == pytest.approx(ref["p1_n"], rel=0.02)
        assert s["primary_max_n"] == pytest.approx(ref["primary_max_n"], rel=1e-3)


def test_5_convergence_in_window_length():
    """Window length at the default modal density (3 modes per sleeper bay)."""
    ref = val.thesis_scenario(60, sleepers=140, modes=420)
    for ns in (60, 62, 100):
        s = val.thesis_scenario(60, sleepers=ns, modes=3 * ns)
        assert s["p1_n"] == pytest.approx(ref["p1_n"], rel=0.01)
        assert s["primary_max_n"] == pytest.approx(ref["primary_max_n"], rel=1e-3)


def test_5_energy_conserved_undamped_linear_contact():
    """Released at rest under gravity, undamped, bilateral linear contact: Newmark's average
    acceleration conserves energy; the drift is round-off (< 1e-8 of the energy scale)."""
    drift, scale = val.energy_drift()
    assert scale > 1e4   # it did move: about the work of gravity over the static sag
    assert abs(drift) < 1e-8 * scale


def shift_steps(first_step, n, cfg, v):
    s = (first_step + np.arange(n)) * v * cfg.solver.time_step_s / cfg.track.sleeper_spacing_m
    return np.flatnonzero(np.floor(s[1:]) > np.floor(s[:-1]))


def test_window_moves_leave_no_force_jump():
    """On a perfect rail the forces vary smoothly with the sleeper passing. Across each window
    move the step-to-step change must stay within the ordinary ones, and the kink (second
    difference) of the contact force must stay below 5 N on the 64 kN wheel load (8e-5)."""
    cfg = bd.default_config()
    v = 80 / 3.6
    sim = bd.Simulator(cfg, v)
    sim.advance(3000)
    r = sim.advance(6000)
    moves = shift_steps(3001, 6000, cfg, v)
    assert moves.size > 20
    for forces in (r.contact_force, r.primary_force, r.secondary_force):
        jumps = np.abs(np.diff(forces, axis=0))
        assert jumps[moves].max() <= np.delete(jumps, moves, axis=0).max()
    kink = np.abs(np.diff(r.contact_force, 2, axis=0))
    assert np.maximum(kink[moves - 1], kink[moves]).max() < 5.0


def test_window_moves_on_a_random_profile():
    cfg = bd.default_config()
    v = 80 / 3.6
    r = bd.Simulator(cfg, v, [RandomProfile("fra5", seed=3)]).advance(8000)
    moves = shift_steps(1, 8000, cfg, v)
    jumps = np.abs(np.diff(r.contact_force[:, 0]))
    assert jumps[moves].max() < np.delete(jumps, moves).max()
