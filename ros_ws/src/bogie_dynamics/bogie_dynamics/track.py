"""Track: an Euler-Bernoulli rail by modal superposition on a pinned window of length L, on
discrete rail pads, sleepers, ballast masses (with shear coupling) and subgrade.

Rail (Euler-Bernoulli, modal superposition, e.g. Zhai & Sun 1994; Sun & Dhanasekar 2002):
w_r(x, t) = sum_n sin(n pi x / L) q_n(t), n = 1..N_m, with modal mass m_r L/2 and modal stiffness
EI (n pi / L)^4 L/2 (the L/2 normalisation the thesis's eq. 4.15 leaves out). N_s sleepers sit at
x_i = i L_s (i = 1..N_s) and L = (N_s + 1) L_s. Rail seat i: pad force
F_i = K_p (w_r(x_i) - w_si) + C_p (...)', sleeper on ballast (K_bl, C_bl), ballast on subgrade
(K_sg, C_sg), ballast masses coupled by shear elements K'_bl (2 w_i - w_{i-1} - w_{i+1}) with
w_0 = w_{N_s+1} = 0 (the window's ends are anchored like the pinned rail ends).
All track displacements are positive downward and measured from the track's own-weight
equilibrium (the track's weight is not a load of the model; the vehicle's is).

Exact decoupling. At equally spaced sleepers the sampled modes sin(n pi i /(N_s+1)) are the
columns of the orthogonal DST-I matrix, and the same DST diagonalises the anchored second
difference of the shear coupling (eigenvalue 2 - 2 cos(k pi /(N_s+1))). In the coordinates
(rail modes, DST of sleeper displacements, DST of ballast displacements) the linear track is
block diagonal: block k holds the rail modes that alias to sleeper wavenumber k (n = k, or
2(N_s+1) - k, ... with a sign), the k-th sleeper and ballast coefficients; modes with
n = multiple of N_s+1 have nodes at every sleeper and are free rail modes. No approximation is
involved: this is the same linear system, in a basis where it costs O(N) per time step.

Moving window. When the vehicle has advanced one sleeper spacing the window moves one bay:
sleepers and ballast are re-indexed (the rear one drops out, a new one at rest enters at the
front), and the rail field w(x + L_s) is projected onto the sine modes (``shift_matrix``); the
front bay enters at rest. Memory is constant for runs of any length.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .config import ModelConfig

BLOCK_PAD = 8   # blocks per vector chunk of the kernel's loops (8 doubles: two AVX2 registers)


@dataclasses.dataclass(frozen=True)
class TrackBlocks:
    """The block-diagonal track in (mode, DST sleeper, DST ballast) coordinates.

    Block arrays have shape (n_blocks, b, b) with b = r + 2 slots: r rail-mode slots, then the
    sleeper and the ballast coefficient. Unused slots are inert (mass 1, stiffness 1, never loaded).
    Blocks 0..N_s-1 belong to sleeper wavenumbers k = 1..N_s; further blocks hold free modes, then
    inert ones up to a multiple of ``BLOCK_PAD`` (the kernel's loops over blocks in whole vectors).
    """

    length_m: float
    sleeper_spacing_m: float
    n_modes: int
    n_sleepers: int
    rail_slots: int
    mass: np.ndarray          # (nb, b) diagonal masses
    stiffness: np.ndarray     # (nb, b, b)
    damping: np.ndarray       # (nb, b, b)
    mode_block: np.ndarray    # (N_m,) int: block of mode n+1
    mode_slot: np.ndarray     # (N_m,) int: slot of mode n+1
    dst: np.ndarray           # (N_s, N_s) orthonormal DST-I, symmetric and its own inverse
    shift: np.ndarray         # (N_m, N_m) rail projection for a one-bay window move

    @property
    def n_blocks(self) -> int:
        return self.mass.shape[0]

    @property
    def block_size(self) -> int:
        return self.mass.shape[1]

    def mode_wavenumbers(self) -> np.ndarray:
        """n pi / L for n = 1..N_m [rad/m]."""
        return np.arange(1, self.n_modes + 1) * np.pi / self.length_m


def alias_class(n: int, n_sleepers: int) -> tuple[int, float]:
    """Sleeper wavenumber k (1..N_s, or 0 if mode n has a node at every sleeper) and sign s such
    that sin(n pi i/(N_s+1)) = s sin(k pi i/(N_s+1)) for all integers i."""
    period = 2 * (n_sleepers + 1)
    m = n % period
    if m == 0 or m == n_sleepers + 1:
        return 0, 0.0
    if m <= n_sleepers:
        return m, 1.0
    return period - m, -1.0


def dst_matrix(n: int) -> np.ndarray:
    """Orthonormal DST-I: Q[i, k] = sqrt(2/(n+1)) sin((i+1)(k+1) pi/(n+1)); Q = Q^T = Q^-1."""
    i = np.arange(1, n + 1)
    return np.sqrt(2.0 / (n + 1)) * np.sin(np.outer(i, i) * np.pi / (n + 1))


def shift_matrix(n_modes: int, length_m: float, shift_m: float) -> np.ndarray:
    """T[n, m] = (2/L) int_0^{L - d} sin(m pi (x + d)/L) sin(n pi x/L) dx: the sine coefficients of
    the field w(x + d) on [0, L - d] continued by zero on [L - d, L] (closed form, product to sum)."""
    L, d = length_m, shift_m
    X = L - d
    n = np.arange(1, n_modes + 1)[:, None].astype(float)
    m = np.arange(1, n_modes + 1)[None, :].astype(float)
    phase = m * np.pi * d / L

    def integral_cos(kappa, c):  # int_0^X cos(kappa x + c) dx
        safe = np.where(np.abs(kappa) > 1e-12, kappa, 1.0)
        return np.where(np.abs(kappa) > 1e-12, (np.sin(kappa * X + c) - np.sin(c)) / safe, X * np.cos(c))

    diff = integral_cos((m - n) * np.pi / L, phase)
    summ = integral_cos((m + n) * np.pi / L, phase)
    return (2.0 / L) * 0.5 * (diff - summ)


def track_blocks(cfg: ModelConfig) -> TrackBlocks:
    t, s = cfg.track, cfg.solver
    ns, nm = s.sleepers, s.modes
    L = (ns + 1) * t.sleeper_spacing_m
    c = np.sqrt((ns + 1) / 2.0)
    classes = [alias_class(n, ns) for n in range(1, nm + 1)]
    counts = np.zeros(ns + 1, dtype=int)
    for k, _ in classes:
        counts[k] += 1
    r = max(1, int(counts[1:].max()) if ns else 1)
    free_modes = [n for n, (k, _) in enumerate(classes, start=1) if k == 0]
    nb = ns + int(np.ceil(len(free_modes) / r))
    nb = -(-nb // BLOCK_PAD) * BLOCK_PAD    # inert blocks: no remainder loops in the kernel
    b = r + 2
    mass = np.ones((nb, b))
    stiff = np.zeros((nb, b, b))
    damp = np.zeros((nb, b, b))
    for blk in range(nb):
        stiff[blk] += np.eye(b)         # inert slots; overwritten where used
    mode_block = np.zeros(nm, dtype=np.int64)
    mode_slot = np.zeros(nm, dtype=np.int64)
    fill = np.zeros(nb, dtype=int)
    sl, bl = r, r + 1
    lam = 2.0 - 2.0 * np.cos(np.arange(1, ns + 1) * np.pi / (ns + 1))
    for k in range(1, ns + 1):
        blk = k - 1
        mass[blk, sl] = t.sleeper_mass_kg
        mass[blk, bl] = t.ballast_mass_kg
        stiff[blk, sl, sl] = t.pad_stiffness_n_m + t.ballast_stiffness_n_m
        damp[blk, sl, sl] = t.pad_damping_n_s_m + t.ballast_damping_n_s_m
        stiff[blk, sl, bl] = stiff[blk, bl, sl] = -t.ballast_stiffness_n_m
        damp[blk, sl, bl] = damp[blk, bl, sl] = -t.ballast_damping_n_s_m
        stiff[blk, bl, bl] = t.ballast_stiffness_n_m + t.subgrade_stiffness_n_m + t.shear_stiffness_n_m * lam[k - 1]
        damp[blk, bl, bl] = t.ballast_damping_n_s_m + t.subgrade_damping_n_s_m + t.shear_damping_n_s_m * lam[k - 1]
    free_iter = iter(range(ns, nb))
    free_blk = None
    sign = np.zeros(nm)
    for idx, (k, sg) in enumerate(classes):
        if k == 0:
            if free_blk is None or fill[free_blk] == r:
                free_blk = next(free_iter)
            blk = free_blk
        else:
            blk = k - 1
        slot = fill[blk]
        fill[blk] += 1
        mode_block[idx], mode_slot[idx], sign[idx] = blk, slot, sg
        n = idx + 1
        mass[blk, slot] = t.rail_mass_kg_m * L / 2.0
        stiff[blk, slot, slot] = t.rail_bending_stiffness_n_m2 * (n * np.pi / L) ** 4 * L / 2.0
        damp[blk, slot, slot] = 0.0
    # pad coupling: (Phi_s^T Phi_s)_{nm} = s_n s_m c^2 within a class; rail-sleeper -K_p c s_n
    for i in range(nm):
        for j in range(nm):
            if mode_block[i] == mode_block[j] and sign[i] != 0 and sign[j] != 0:
                blk = mode_block[i]
                stiff[blk, mode_slot[i], mode_slot[j]] += t.pad_stiffness_n_m * c * c * sign[i] * sign[j]
                damp[blk, mode_slot[i], mode_slot[j]] += t.pad_damping_n_s_m * c * c * sign[i] * sign[j]
        if sign[i] != 0:
            blk = mode_block[i]
            stiff[blk, mode_slot[i], sl] = stiff[blk, sl, mode_slot[i]] = -t.pad_stiffness_n_m * c * sign[i]
            damp[blk, mode_slot[i], sl] = damp[blk, sl, mode_slot[i]] = -t.pad_damping_n_s_m * c * sign[i]
    return TrackBlocks(L, t.sleeper_spacing_m, nm, ns, r, mass, stiff, damp, mode_block, mode_slot,
                       dst_matrix(ns), shift_matrix(nm, L, t.sleeper_spacing_m))


def mode_shapes(blocks: TrackBlocks, x_m: np.ndarray) -> np.ndarray:
    """sin(n pi x / L) for n = 1..N_m at positions x (window coordinates): shape (len(x), N_m)."""
    return np.sin(np.outer(np.atleast_1d(x_m), blocks.mode_wavenumbers()))


def load_vector(blocks: TrackBlocks, x_m: np.ndarray, forces_n: np.ndarray) -> np.ndarray:
    """Generalised forces (nb, b) of downward point forces ``forces_n`` at window positions ``x_m``."""
    f = np.zeros(blocks.mass.shape)
    modal = mode_shapes(blocks, x_m).T @ np.asarray(forces_n, float)
    np.add.at(f, (blocks.mode_block, blocks.mode_slot), modal)
    return f


def rail_displacement_m(blocks: TrackBlocks, state: np.ndarray, x_m: np.ndarray) -> np.ndarray:
    """Rail deflection (positive down) at window positions x from block coordinates (nb, b)."""
    q = state[blocks.mode_block, blocks.mode_slot]
    return mode_shapes(blocks, x_m) @ q


def static_solution(blocks: TrackBlocks, x_m: np.ndarray, forces_n: np.ndarray) -> np.ndarray:
    """Static track displacements (nb, b) under downward point forces at window positions x."""
    f = load_vector(blocks, x_m, forces_n)
    return np.linalg.solve(blocks.stiffness, f[..., None])[..., 0]


def physical_support(blocks: TrackBlocks, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sleeper and ballast displacements (N_s each, sleepers 1..N_s from the window's rear end)."""
    r = blocks.rail_slots
    ns = blocks.n_sleepers
    return blocks.dst @ state[:ns, r], blocks.dst @ state[:ns, r + 1]
