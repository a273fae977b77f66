"""Configuration loading and validation."""
import numpy as np
import pytest

import bogie_dynamics as bd
from bogie_dynamics.ballast import pyramid_mass_kg, pyramid_stiffness_n_m
from bogie_dynamics.errors import ConfigError, DynamicsInputError, SolverConvergenceError
from bogie_dynamics.config import load_config

TABLE_8_2 = {  # thesis Table 8.2
    ("vehicle", "carriage_mass_kg"): 40500, ("vehicle", "carriage_pitch_inertia_kg_m2"): 2.312e6,
    ("vehicle", "bogie_mass_kg"): 2000, ("vehicle", "bogie_pitch_inertia_kg_m2"): 2200,
    ("vehicle", "wheelset_mass_kg"): 1900, ("vehicle", "primary_stiffness_n_m"): 2.312e6,
    ("vehicle", "primary_damping_n_s_m"): 1.2e5, ("vehicle", "secondary_stiffness_n_m"): 8.0e5,
    ("vehicle", "secondary_damping_n_s_m"): 2.174e5, ("vehicle", "bogie_centre_distance_m"): 16,
    ("vehicle", "wheelbase_m"): 2.75, ("track", "rail_bending_stiffness_n_m2"): 6.62e6,
    ("track", "rail_mass_kg_m"): 60.64, ("track", "sleeper_mass_kg"): 118.5,
    ("track", "ballast_mass_kg"): 739, ("track", "pad_stiffness_n_m"): 1.2e8,
    ("track", "pad_damping_n_s_m"): 7.5e4, ("track", "ballast_stiffness_n_m"): 1.82e8,
    ("track", "ballast_damping_n_s_m"): 5.88e4, ("track", "subgrade_stiffness_n_m"): 1.47e8,
    ("track", "subgrade_damping_n_s_m"): 3.115e4, ("track", "shear_stiffness_n_m"): 7.84e7,
    ("track", "shear_damping_n_s_m"): 8.0e4, ("track", "sleeper_spacing_m"): 0.545,
    ("contact", "hertz_coefficient_n_m1_5"): 87.0e9,
}


def test_default_is_table_8_2():
    cfg = bd.default_config()
    for (section, key), value in TABLE_8_2.items():
        assert getattr(getattr(cfg, section), key) == pytest.approx(value), key


def write(tmp_path, text):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    return p


def default_text():
    from importlib import resources
    return resources.files("bogie_dynamics").joinpath("config", "table_8_2.yaml").read_text()


def test_bad_values_name_file_line_and_key(tmp_path):
    text = default_text().replace("bogie_mass_kg: 2000.0", "bogie_mass_kg: -5")
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "bogie_mass_kg: -5" in l)
    with pytest.raises(ConfigError, match=rf"c\.yaml:{line}: vehicle\.bogie_mass_kg: must be > 0"):
        load_config(write(tmp_path, text))
    text = default_text().replace("pad_stiffness_n_m: 1.2e8", "pad_stiffness_n_m: 0")
    with pytest.raises(ConfigError, match=r"track\.pad_stiffness_n_m: must be > 0"):
        load_config(write(tmp_path, text))
    text = default_text().replace("  mass_kg: 739.0", "  mass_kg: heavy")
    with pytest.raises(ConfigError, match=r"track\.ballast\.mass_kg: expected a number"):
        load_config(write(tmp_path, text))
    text = default_text().replace("wheelbase_m: 2.75", "wheelbase_m: 2.75\n  colour: red")
    with pytest.raises(ConfigError, match=r"vehicle\.colour: unknown key"):
        load_config(write(tmp_path, text))


def test_pyramid_ballast_and_default_damping(tmp_path):
    """Ballast from the pyramid model; damping 40 % of critical and shear 0.3 x ballast when not
    given (Sun & Dhanasekar 2002)."""
    text = default_text()
    start = text.index("  ballast:")
    end = text.index("  subgrade_stiffness_n_m")
    text = text[:start] + ("  ballast:\n    pyramid:\n      density_kg_m3: 1900\n      modulus_pa: 1.1e8\n"
                           "      height_m: 0.45\n      effective_length_m: 0.95\n      width_m: 0.273\n") \
        + text[end:]
    text = text.replace("  shear_stiffness_n_m: 7.84e7\n  shear_damping_n_s_m: 8.0e4\n", "")
    cfg = load_config(write(tmp_path, text))
    th = np.radians(20)
    m = pyramid_mass_kg(1900, 0.45, 0.95, 0.273, th)
    k = pyramid_stiffness_n_m(1.1e8, 0.45, 0.95, 0.273, th)
    assert cfg.track.ballast_mass_kg == pytest.approx(m)
    assert cfg.track.ballast_stiffness_n_m == pytest.approx(k)
    assert cfg.track.ballast_damping_n_s_m == pytest.approx(2 * 0.4 * np.sqrt(k * m))
    assert cfg.track.shear_stiffness_n_m == pytest.approx(0.3 * k)
    assert cfg.track.shear_damping_n_s_m == pytest.approx(0.3 * cfg.track.ballast_damping_n_s_m)


def test_speed_above_critical_and_unresolvable_time_step():
    cfg = bd.default_config()
    with pytest.raises(DynamicsInputError, match="critical speed"):
        bd.Simulator(cfg, 1.01 * cfg.track.critical_speed_m_s())
    with pytest.raises(SolverConvergenceError, match=r"solver\.time_step_s"):
        bd.simulate(cfg, duration=0.01, speed=20.0, time_step_s=1e-3)
    with pytest.raises(DynamicsInputError, match="unknown argument"):
        bd.simulate(cfg, duration=0.01, speed=20.0, nodes=3)


def test_newton_failure_is_reported_with_the_time_step():
    """With one Newton iteration allowed the contact cannot converge at an impact: the error
    names the parameter and the time of failure instead of returning wrong forces."""
    from bogie_dynamics.irregularities import RailIndentation

    cfg = bd.default_config().replace(solver={"newton_max_iterations": 1})
    with pytest.raises(SolverConvergenceError, match=r"time_step_s.*did not converge.*t = "):
        bd.simulate(cfg, duration=0.1, speed=15.0,
                    irregularities=[RailIndentation(position_m=0.5, length_m=0.15, depth_m=0.006)])
    sim = bd.Simulator(cfg, 15.0, [RailIndentation(position_m=0.5, length_m=0.15, depth_m=0.006)])
    before = (sim.xv.copy(), sim.xt.copy(), sim.steps)
    with pytest.raises(SolverConvergenceError):
        sim.advance(1000)
    np.testing.assert_array_equal(sim.xv, before[0])   # state untouched by the failed chunk
    np.testing.assert_array_equal(sim.xt, before[1])
    assert sim.steps == before[2]


def test_replace_and_simulate_from_a_path(tmp_path):
    cfg = bd.default_config()
    with pytest.raises(ConfigError, match=r"solver\.nodes: unknown key"):
        cfg.replace(solver={"nodes": 3})
    with pytest.raises(ConfigError, match=r"sleeper_mass_kg: must be > 0"):
        cfg.replace(track={"sleeper_mass_kg": -1.0})
    assert "  modes: 186" in default_text()
    bad = write(tmp_path, default_text().replace("  static_correction: true", "  static_correction: 3"))
    with pytest.raises(ConfigError, match=r"solver\.static_correction: expected true or false"):
        bd.load_config(str(bad))
    path = write(tmp_path, default_text().replace("  modes: 186", "  modes: 60"))
    assert bd.load_config(str(path)).solver.modes == 60
    r = bd.simulate(str(path), duration=0.01, speed=10.0)
    assert r.time.shape == (100,) and r.contact_force.shape == (100, 4)
    assert r.primary_force.shape == (100, 4) and r.secondary_force.shape == (100, 2)
    np.testing.assert_allclose(r.time, np.arange(1, 101) * 1e-4)
    np.testing.assert_allclose(r.distance_m, 10.0 * r.time)
