"""Track model: the block-diagonal basis against a dense physical assembly, Test 1 (static
deflection vs the beam on elastic foundation), the window-shift projection, the Ahlbeck pyramid."""
import math

import numpy as np
import pytest
from scipy import integrate, linalg

import bogie_dynamics as bd
from bogie_dynamics import ballast, validation
from bogie_dynamics.track import rail_displacement_m, shift_matrix, static_solution, track_blocks


def dense_track(cfg):
    """Physical-coordinate assembly [q_1..q_Nm, w_s1..w_sNs, w_b1..w_bNs] written from the
    equations of motion (modal rail, pads at x_i = i L_s, anchored shear chain)."""
    t, s = cfg.track, cfg.solver
    ns, nm = s.sleepers, s.modes
    L = (ns + 1) * t.sleeper_spacing_m
    n = np.arange(1, nm + 1)
    phi = np.sin(np.outer(np.arange(1, ns + 1) * t.sleeper_spacing_m, n * np.pi / L))  # (ns, nm)
    N = nm + 2 * ns
    K = np.zeros((N, N))
    q, sl, bl = slice(0, nm), slice(nm, nm + ns), slice(nm + ns, N)
    K[q, q] = np.diag(t.rail_bending_stiffness_n_m2 * (n * np.pi / L) ** 4 * L / 2) + t.pad_stiffness_n_m * phi.T @ phi
    K[q, sl] = -t.pad_stiffness_n_m * phi.T
    K[sl, q] = K[q, sl].T
    K[sl, sl] = np.eye(ns) * (t.pad_stiffness_n_m + t.ballast_stiffness_n_m)
    K[sl, bl] = K[bl, sl] = -np.eye(ns) * t.ballast_stiffness_n_m
    chain = 2 * np.eye(ns) - np.eye(ns, k=1) - np.eye(ns, k=-1)
    K[bl, bl] = np.eye(ns) * (t.ballast_stiffness_n_m + t.subgrade_stiffness_n_m) + t.shear_stiffness_n_m * chain
    M = np.diag(np.r_[np.full(nm, t.rail_mass_kg_m * L / 2), np.full(ns, t.sleeper_mass_kg),
                      np.full(ns, t.ballast_mass_kg)])
    return M, K, L, n


@pytest.fixture(scope="module")
def small_cfg():
    # 14 sleepers at 2 m and 33 modes: aliased modes (n > N_s) and modes with nodes at all sleepers
    return bd.default_config().replace(track={"sleeper_spacing_m": 2.0}, solver={"sleepers": 14, "modes": 33})


def test_block_basis_has_the_dense_eigenfrequencies(small_cfg):
    M, K, _, _ = dense_track(small_cfg)
    dense = np.sort(linalg.eigh(K, M, eigvals_only=True))
    blocks = track_blocks(small_cfg)
    eig = []
    for blk in range(blocks.n_blocks):
        used = [p for p in range(blocks.block_size)
                if not (blocks.mass[blk, p] == 1.0 and blocks.stiffness[blk, p, p] == 1.0)]
        Kb = blocks.stiffness[blk][np.ix_(used, used)]
        eig.extend(linalg.eigh(Kb, np.diag(blocks.mass[blk, used]), eigvals_only=True))
    np.testing.assert_allclose(np.sort(eig), dense, rtol=1e-9)


def test_block_basis_static_deflection_equals_dense(small_cfg):
    M, K, L, n = dense_track(small_cfg)
    x = np.array([0.37 * L, 0.61 * L])
    P = np.array([8e4, 5e4])
    f = np.zeros(K.shape[0])
    f[:len(n)] = np.sin(np.outer(x, n * np.pi / L)).T @ P
    sol = np.linalg.solve(K, f)
    xs = np.linspace(0.1, L - 0.1, 57)
    dense_w = np.sin(np.outer(xs, n * np.pi / L)) @ sol[:len(n)]
    blocks = track_blocks(small_cfg)
    block_w = rail_displacement_m(blocks, static_solution(blocks, x, P), xs)
    np.testing.assert_allclose(block_w, dense_w, rtol=1e-9, atol=1e-12 * np.abs(dense_w).max())


@pytest.mark.parametrize("offset_m", [0.0, 0.2725])  # midway between sleepers, above a sleeper
def test_1_static_rail_deflection_vs_beam_on_elastic_foundation(offset_m):
    """Test 1: w0 = P beta / (2k), beta = (k / 4EI)^(1/4) (Hetenyi 1946), k = the rail seat's
    pad-ballast-subgrade series stiffness per sleeper spacing, shear coupling off. Tolerance 2.5 %:
    discrete supports at beta L_s = 0.74 (deflection between sleepers > above them) and modal
    truncation (200 modes on the 55 m window, < 0.5 %)."""
    case = validation.static_deflection_case(offset_m)
    assert case.computed == pytest.approx(case.reference, rel=0.025)


def test_truncated_flexibility_equals_the_sum_of_the_modes_left_out():
    """The static correction's closed form (Bernoulli polynomial B_4 minus the kept modes)
    against the series of the modes n = N_m+1 .. 10^6 summed term by term: 1/k_n =
    2 / (EI L (n pi / L)^4) of the pinned rail (remainder beyond 10^6 below 1e-10). The closed
    form subtracts the kept modes (~5e-4 m/N) from the full series to leave ~3e-12 m/N: the
    8 digits that cancel leave about 1e-7 of R."""
    cfg = bd.default_config()
    sim = bd.Simulator(cfg, 20.0)
    s = 0.123
    R = sim.truncated_flexibility(s)
    L, EI = sim.blocks.length_m, cfg.track.rail_bending_stiffness_n_m2
    n = np.arange(cfg.solver.modes + 1, 10 ** 6 + 1, dtype=float)
    shapes = np.sin(np.outer(sim.x_ref + s, n * np.pi / L))          # (n_c, modes left out)
    direct = (shapes / (EI * L / 2 * (n * np.pi / L) ** 4)) @ shapes.T
    assert np.all(np.diag(R) > 0)
    np.testing.assert_allclose(R, direct, rtol=1e-6, atol=1e-6 * np.abs(direct).max())
    off = bd.Simulator(cfg.replace(solver={"static_correction": False}), 20.0).truncated_flexibility(s)
    np.testing.assert_array_equal(off, 0.0)


def test_tabulated_contact_compliance_equals_the_direct_sum():
    """The kernel interpolates the track's contact compliance C(s) = G^T K_eff^-1 G + R(s)
    (rail part of the Newmark block inverses at the contacts, plus the static flexibility of
    the modes left out) from a table over two sleeper bays of travel. Against the sum written
    out from the dense blocks (numpy inverse of K + 4/dt^2 M + 2/dt C, mode shapes by np.sin)
    at 40 positions between the nodes: within 2e-8 of its largest entry (found 6e-9, the
    round-off of the direct sums, R cancelling ~8 digits (test above); 32 nodes per bay give
    5e-7, 8 give 1e-4)."""
    from bogie_dynamics import newmark_kernel as nk
    from bogie_dynamics.track import mode_shapes

    cfg = bd.default_config()
    sim = bd.Simulator(cfg, 20.0)
    t, dt = sim.blocks, cfg.solver.time_step_s
    keff = t.stiffness + (4 / dt ** 2) * t.mass[..., None] * np.eye(t.block_size) + (2 / dt) * t.damping
    kinv = np.linalg.inv(keff)
    same = t.mode_block[:, None] == t.mode_block[None, :]
    rail = np.where(same, kinv[t.mode_block[:, None], t.mode_slot[:, None], t.mode_slot[None, :]], 0.0)
    for s in np.random.default_rng(5).uniform(0, 2 * t.sleeper_spacing_m, 40):
        phi = mode_shapes(t, sim.x_ref + s)
        direct = phi @ rail @ phi.T + sim.truncated_flexibility(s)
        table = np.array([[nk.compliance_at(sim._t["ctable"], sim._t["inv_h"], s, j, l) for l in range(4)]
                          for j in range(4)])
        np.testing.assert_allclose(table, direct, rtol=0, atol=2e-8 * np.abs(direct).max())


@pytest.mark.parametrize("offset_m", [0.0, 0.1, 0.2725])
def test_static_correction_brings_300_modes_to_the_deflection_of_3000(offset_m):
    """Static rail deflection under a 100 kN wheel: 300 modes plus the static correction are
    closer to 3,000 modes (converged to 5e-7) than 300 modes alone, within 3e-4 (what the
    correction leaves out: the pads' coupling of the modes above 300)."""
    load = 1.0e5

    def deflection(modes):
        sim = bd.Simulator(bd.default_config().replace(solver={"modes": modes}), 0.0, moving_loads_n=[load],
                           load_offsets_m=(offset_m,))
        w = rail_displacement_m(sim.blocks, static_solution(sim.blocks, sim.x_ref, [load]), sim.x_ref)[0]
        return w, w + sim.truncated_flexibility(0.0)[0, 0] * load

    plain, corrected = deflection(300)
    reference = deflection(3000)[1]
    assert abs(corrected / reference - 1) < min(3e-4, abs(plain / reference - 1))


def test_shift_matrix_translates_a_field_that_vanishes_at_the_ends():
    L, d, nm = 30.0, 0.5, 120
    x = np.linspace(0, L, 3001)

    def shape(u):
        return np.exp(-((u - 15.0) / 1.5) ** 2)

    n = np.arange(1, nm + 1)
    basis = np.sin(np.outer(x, n * np.pi / L))
    q = np.linalg.lstsq(basis, shape(x), rcond=None)[0]
    moved = basis @ (shift_matrix(nm, L, d) @ q)
    np.testing.assert_allclose(moved, shape(x + d), atol=1e-6)


def test_pyramid_model_against_numerical_integration():
    rho, E, h, le, lb, th = 1900.0, 1.1e8, 0.45, 0.95, 0.273, math.radians(20)

    def area(z):
        return (le + 2 * z * math.tan(th)) * (lb + 2 * z * math.tan(th))

    mass = rho * integrate.quad(area, 0, h)[0]
    stiffness = 1.0 / integrate.quad(lambda z: 1.0 / (E * area(z)), 0, h)[0]
    assert ballast.pyramid_mass_kg(rho, h, le, lb, th) == pytest.approx(mass, rel=1e-10)
    assert ballast.pyramid_stiffness_n_m(E, h, le, lb, th) == pytest.approx(stiffness, rel=1e-10)
    assert ballast.pyramid_stiffness_n_m(E, h, 0.5, 0.5, th) == pytest.approx(
        1.0 / integrate.quad(lambda z: 1 / (E * (0.5 + 2 * z * math.tan(th)) ** 2), 0, h)[0], rel=1e-10)
