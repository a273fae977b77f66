"""Incremental vehicle-track simulation: ``Simulator(...).advance(n_steps)`` returns the next
n_steps samples as a ``SimulationBlock``; ``simulate(...)`` runs a whole duration through it.

The state (vehicle, track window, contact) lives in fixed-size arrays, so a run of any length
uses constant memory; the node, the batch runs and the benchmark all use this one object.

Outputs per step t_k = k dt (k = 1, 2, ...; the initial static state at t = 0 is not a sample):
- ``contact_force`` (n, 4): wheel-rail forces of wheelsets 1..4 from the front [N], positive in
  compression (total, static load included);
- ``primary_force`` (n, 4): primary springs + dampers of wheelsets 1..4 [N], positive in
  compression (total including the static preload);
- ``secondary_force`` (n, 2): secondary springs + dampers, leading bogie first [N], idem;
- ``distance_m`` (n): distance travelled; ``speed_m_s`` (n);
- ``vehicle_displacement_m`` (n, 10) (vehicle.DOF_NAMES, positive down / front-down) and
  ``rail_displacement_m`` (n, 4) under the wheels: diagnostics.
The run starts from the static equilibrium on the rail as it is at t = 0 (no start transient).
"""
from __future__ import annotations

import dataclasses
import math
import time
from typing import Iterable, Sequence

import numpy as np

from . import newmark_kernel as nk
from .config import ModelConfig, default_config
from .errors import DynamicsInputError, SolverConvergenceError
from .irregularities import irregularity_from_dict, total_irregularity_m
from .track import TrackBlocks, rail_displacement_m, static_solution, track_blocks
from .vehicle import (WHEEL_DOFS, VehicleMatrices, static_body_displacements_m, static_wheel_loads_n,
                      vehicle_matrices)

# Fraction of the linearised wheel-rail contact period one time step may take (see check_time_step).
STEPS_PER_CONTACT_PERIOD = 8


@dataclasses.dataclass
class SimulationBlock:
    """Consecutive time steps of a simulation: time, forces [N], distance, speed, displacements [m]."""

    time: np.ndarray
    contact_force: np.ndarray
    primary_force: np.ndarray
    secondary_force: np.ndarray
    distance_m: np.ndarray
    speed_m_s: np.ndarray
    vehicle_displacement_m: np.ndarray
    rail_displacement_m: np.ndarray

    @classmethod
    def concatenate(cls, blocks: Sequence["SimulationBlock"]) -> "SimulationBlock":
        return cls(*(np.concatenate([getattr(b, f.name) for b in blocks])
                     for f in dataclasses.fields(cls)))


def _as_irregularities(items, wheel_radius_m: float) -> list:
    out = []
    for item in items or ():
        out.append(irregularity_from_dict(item, wheel_radius_m) if isinstance(item, dict) else item)
    return out


def contact_period_s(cfg: ModelConfig, static_load_n: float) -> float:
    """Period of the wheel-rail contact mode: the Hertz spring linearised at the static load,
    k_H = 1.5 C_H^(2/3) P0^(1/3) (Johnson 1985, sec. 4.2), between the half wheelset and the
    rail mass of one sleeper bay (the mass that governs the P1 impact)."""
    if cfg.contact.law == "linear":
        k = cfg.contact.linear_stiffness_n_m
    else:
        k = 1.5 * cfg.contact.hertz_coefficient_n_m1_5 ** (2 / 3) * static_load_n ** (1 / 3)
    m_w = cfg.vehicle.wheelset_mass_kg / 2
    m_r = cfg.track.rail_mass_kg_m * cfg.track.sleeper_spacing_m
    mu = m_w * m_r / (m_w + m_r)
    return 2 * math.pi * math.sqrt(mu / k)


def check_inputs(cfg: ModelConfig, speed_m_s: float, static_load_n: float | None) -> None:
    """Reject a speed the model cannot represent and a time step that cannot resolve the contact
    (no contact check when ``static_load_n`` is None: moving prescribed loads)."""
    if not (math.isfinite(speed_m_s) and speed_m_s >= 0):
        raise DynamicsInputError(f"speed: must be a finite speed >= 0 m/s, got {speed_m_s!r}")
    v_cr = cfg.track.critical_speed_m_s()
    if speed_m_s >= v_cr:
        raise DynamicsInputError(f"speed: {speed_m_s:.1f} m/s is at or above the track's critical speed "
                                 f"{v_cr:.1f} m/s (beam on elastic foundation, (4 k EI/m^2)^(1/4))")
    dt = cfg.solver.time_step_s
    if speed_m_s * dt >= cfg.track.sleeper_spacing_m:
        raise DynamicsInputError(f"{cfg.source}: solver.time_step_s: {dt} s moves the vehicle more than "
                                 f"one sleeper spacing per step at {speed_m_s} m/s")
    if static_load_n is None:
        return
    period = contact_period_s(cfg, static_load_n)
    limit = period / STEPS_PER_CONTACT_PERIOD
    if dt > limit:
        raise SolverConvergenceError(
            f"{cfg.source}: solver.time_step_s: {dt:g} s is too large for the wheel-rail contact "
            f"(period {period * 1e3:.3f} ms); the contact solution needs dt <= {limit:.3g} s")


class Simulator:
    """Vehicle on the moving track window; ``advance(n)`` runs n steps and returns their samples.

    ``moving_loads_n``: if given (one constant force per contact point), the vehicle is left out
    and these loads move over the track at ``speed`` (used to verify the track alone); the contact
    points are then at ``load_offsets_m`` ahead of the window centre."""

    def __init__(self, config: ModelConfig | None = None, speed: float = 0.0, irregularities=(),
                 *, initial: str = "static", moving_loads_n: Sequence[float] | None = None,
                 load_offsets_m: Sequence[float] = (0.0,)):
        self.config = cfg = config or default_config()
        self.speed = float(speed)
        self.vehicle: VehicleMatrices = vehicle_matrices(cfg)
        self.blocks: TrackBlocks = track_blocks(cfg)
        self.irregularities = _as_irregularities(irregularities, cfg.vehicle.wheel_radius_m)
        self.vehicle_active = moving_loads_n is None
        self.static_load_n = static_wheel_loads_n(self.vehicle)
        if self.vehicle_active:
            check_inputs(cfg, self.speed, float(self.static_load_n.mean()))
            offsets = self.vehicle.wheel_offsets_m
            self.wheel_behind_m = offsets[0] - offsets
        else:
            check_inputs(cfg, self.speed, None)
            offsets = np.asarray(load_offsets_m, float)
            self.wheel_behind_m = offsets.max() - offsets
        self.x_ref = self.blocks.length_m / 2 + offsets  # contact positions in the window at s = 0
        self.n_contacts = len(offsets)
        self._prescribed = np.asarray(moving_loads_n if moving_loads_n is not None
                                      else np.zeros(self.n_contacts), float)
        self._build_matrices()
        self.steps = 0
        self.stats = np.array([0, 0, -1, 0], dtype=np.int64)
        self._init_state(initial)

    # -- set-up ---------------------------------------------------------------------------
    def _build_matrices(self) -> None:
        cfg, v, t = self.config, self.vehicle, self.blocks
        dt = cfg.solver.time_step_s
        a0, a1 = 4.0 / dt ** 2, 2.0 / dt
        Mv = np.diag(v.mass)
        keff_v = v.stiffness + a0 * Mv + a1 * v.damping
        kinv_v = np.linalg.inv(keff_v)
        self._v = dict(BM=kinv_v @ Mv, BC=kinv_v @ v.damping, xg=kinv_v @ v.gravity_force,
                       W=kinv_v[:, WHEEL_DOFS].copy(), S=kinv_v[np.ix_(WHEEL_DOFS, WHEEL_DOFS)].copy())
        if not self.vehicle_active:
            self._v["W"] = np.zeros((10, self.n_contacts))
            self._v["S"] = np.zeros((self.n_contacts, self.n_contacts))
        Mt = t.mass[..., None] * np.eye(t.block_size)
        keff_t = t.stiffness + a0 * Mt + a1 * t.damping
        kinv_t = np.linalg.inv(keff_t)

        def slot_major(a):  # (nb, b, b) -> (b, b, nb) contiguous, see newmark_kernel.run_chunk
            return np.ascontiguousarray(np.moveaxis(a, 0, -1))

        index = (t.mode_slot * t.n_blocks + t.mode_block).astype(np.int64)
        # static correction of the modes left out (newmark_kernel): tail / n^4 = 1/k_n of the free rail
        tail = (2.0 * t.length_m ** 3 / (cfg.track.rail_bending_stiffness_n_m2 * math.pi ** 4)
                if cfg.solver.static_correction else 0.0)
        winv = np.zeros((t.rail_slots, t.n_blocks))
        winv.reshape(-1)[index] = tail / np.arange(1, t.n_modes + 1, dtype=float) ** 4
        Kinv = slot_major(kinv_t)
        H = Kinv[:t.rail_slots, :t.rail_slots].copy()
        for p in range(t.rail_slots):
            H[p, p] -= winv[p]
        n_of_slot = np.zeros((t.rail_slots, t.n_blocks))
        n_of_slot[t.mode_slot, t.mode_block] = np.arange(1, t.n_modes + 1)
        # the track's contact compliance over two sleeper bays of travel (the window moves after one)
        h = t.sleeper_spacing_m / nk.COMPLIANCE_NODES_PER_BAY
        ctable = np.zeros((2 * nk.COMPLIANCE_NODES_PER_BAY + 2, 2, self.n_contacts, self.n_contacts))
        nk.compliance_table(math.pi / t.length_m, self.x_ref, t.n_modes, index, n_of_slot, H, tail, t.rail_slots,
                            h, ctable)
        # the displacement-velocity step of newmark_kernel.run_chunk: x' = x + B v - E x + K_eff^-1 (f + f')
        self._t = dict(B=slot_major(4.0 / dt * kinv_t @ Mt), E=slot_major(2.0 * kinv_t @ t.stiffness), Kinv=Kinv,
                       ctable=ctable, inv_h=1.0 / h, winv=winv, tail=tail, K=slot_major(t.stiffness),
                       index=index, TqT=np.ascontiguousarray(t.shift.T))
        # rotation of the mode shapes at the contacts by one step's travel (block layout)
        angle = n_of_slot * math.pi / t.length_m * self.speed * dt
        self._t["rot_c"], self._t["rot_s"] = np.cos(angle), np.sin(angle)

    def _init_state(self, initial: str) -> None:
        cfg, t = self.config, self.blocks
        nb, b = t.mass.shape
        self.xv, self.vv, self.av = np.zeros(10), np.zeros(10), np.zeros(10)
        # track state in slot-major layout (b, nb): row p holds slot p of every block
        # ct: the track's response K_eff^-1 G P to the contact forces of the last step (run_chunk)
        self.xt, self.vt, self.ct = np.zeros((b, nb)), np.zeros((b, nb)), np.zeros((b, nb))
        self.s = np.zeros(1)
        # mode shapes at the contacts, in the kernel's block layout (see newmark_kernel.run_chunk)
        self.phi = np.zeros((self.n_contacts, t.rail_slots, nb))
        self.psi = np.zeros_like(self.phi)
        nk._mode_shapes(math.pi / t.length_m, self.x_ref, 0.0, t.n_modes, self._t["index"], self.phi, self.psi)
        self.P = np.zeros(self.n_contacts)
        self.delta = np.zeros(self.n_contacts)
        irr0 = self._irregularity(np.zeros(1))[0]
        if initial == "static":
            # quasi-static start: the static state and its rate of change as it travels at the
            # speed (central difference of two static states), so that the run starts without the
            # transient of a bowl of deflection suddenly set in motion
            P0 = self.static_load_n if self.vehicle_active else self._prescribed
            self.P = np.array(P0, float)
            h = 1e-3 * t.sleeper_spacing_m
            states = [self._static_state(P0, dx) for dx in (-h, 0.0, h)]
            self.xv, self.xt = states[1]
            self.vv = (states[2][0] - states[0][0]) * self.speed / (2 * h)
            self.vt = (states[2][1] - states[0][1]) * self.speed / (2 * h)
            if self.vehicle_active:
                self.delta = self._compression_for(P0)
            self._equilibrium_accelerations()
        elif initial == "rest":   # undeformed, released under gravity (free vibration tests)
            if self.vehicle_active:
                self.delta = -irr0
                self.P = np.array([nk._contact_force(self._law, cfg.contact.hertz_coefficient_n_m1_5,
                                                     cfg.contact.linear_stiffness_n_m, d)[0] for d in self.delta])
        else:
            raise DynamicsInputError(f"initial: expected 'static' or 'rest', got {initial!r}")
        if initial == "rest":
            self._equilibrium_accelerations()
        self.delta_prev = self.delta.copy()   # the compressions a step before: Newton's extrapolated start

    def _static_state(self, P0: np.ndarray, dx_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Static vehicle and track displacements with the vehicle dx_m further along."""
        t = self.blocks
        static = static_solution(t, self.x_ref + dx_m, P0)
        xv = np.zeros(10)
        if self.vehicle_active:
            wr = rail_displacement_m(t, static, self.x_ref + dx_m) + self.truncated_flexibility(dx_m) @ P0
            irr = self._irregularity(np.array([dx_m / self.speed]) if self.speed > 0 else np.zeros(1))[0]
            xv = static_body_displacements_m(self.vehicle, wr + irr + self._compression_for(P0))
        return xv, np.ascontiguousarray(static.T)

    def truncated_flexibility(self, s_m: float | None = None) -> np.ndarray:
        """(n_c, n_c) static flexibility [m/N] of the rail modes left out between the contact
        points with the window travelled ``s_m`` (default: now): the static correction the
        kernel adds to the contact compliance (0 with ``solver.static_correction: false``)."""
        t = self.blocks
        s = float(self.s[0]) if s_m is None else float(s_m)
        phi, psi = np.zeros_like(self.phi), np.zeros_like(self.phi)
        nk._mode_shapes(math.pi / t.length_m, self.x_ref, s, t.n_modes, self._t["index"], phi, psi)
        R = np.zeros((self.n_contacts, self.n_contacts))
        nk._truncated_flexibility(phi, self._t["winv"], math.pi / t.length_m, self.x_ref, s, self._t["tail"],
                                  t.rail_slots, R)
        return R

    def _equilibrium_accelerations(self) -> None:
        """The contact forces' part of the next step: the track's response K_eff^-1 G P and the
        vehicle's accelerations a = M^-1 (f - C v - K x) with the current contact forces."""
        nk.track_force_response(self.phi, self.P, self._t["Kinv"], np.empty(self.phi.shape[1:]), self.ct,
                                self.blocks.rail_slots)
        if self.vehicle_active:
            vm = self.vehicle
            nk.vehicle_accelerations(self.xv, self.vv, self.av, self.P, vm.mass, vm.stiffness, vm.damping,
                                     vm.gravity_force, WHEEL_DOFS)

    @property
    def _law(self) -> int:
        return nk.LAW_LINEAR if self.config.contact.law == "linear" else nk.LAW_HERTZ

    def _compression_for(self, P: np.ndarray) -> np.ndarray:
        c = self.config.contact
        if c.law == "linear":
            return P / c.linear_stiffness_n_m
        return (np.maximum(P, 0) / c.hertz_coefficient_n_m1_5) ** (2.0 / 3.0)

    def _irregularity(self, time_s: np.ndarray) -> np.ndarray:
        x = self.speed * time_s[:, None] - self.wheel_behind_m[None, :]
        if not self.vehicle_active or not self.irregularities:
            return np.zeros(x.shape)
        return total_irregularity_m(self.irregularities, x)

    # -- running ---------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        return self.steps * self.config.solver.time_step_s

    def advance(self, n_steps: int) -> SimulationBlock:
        """Run ``n_steps`` time steps; returns their samples (arrays of length n_steps)."""
        n = int(n_steps)
        if n < 0:
            raise DynamicsInputError(f"n_steps: must be >= 0, got {n_steps!r}")
        cfg, v, t = self.config, self._v, self._t
        dt = cfg.solver.time_step_s
        time = (self.steps + 1 + np.arange(n)) * dt
        irr = self._irregularity(time)
        nc = self.n_contacts
        out_P, out_wr = np.zeros((n, nc)), np.zeros((n, nc))
        out_prim, out_sec, out_xv = np.zeros((n, 4)), np.zeros((n, 2)), np.zeros((n, 10))
        vm = self.vehicle
        state = ("xv", "vv", "av", "xt", "vt", "ct", "s", "P", "delta", "delta_prev", "phi", "psi", "stats")
        saved = {name: getattr(self, name).copy() for name in state}  # restored if the step fails
        nk.run_chunk(n, dt, self.speed,
                     v["BM"], v["BC"], v["xg"], v["W"], v["S"], WHEEL_DOFS[:nc].astype(np.int64),
                     vm.mass, vm.stiffness, vm.damping, vm.gravity_force, vm.connectivity,
                     vm.spring_stiffness, vm.spring_damping, self.vehicle_active,
                     t["B"], t["E"], t["Kinv"], t["ctable"], t["inv_h"], t["winv"], t["tail"], t["index"],
                     math.pi / self.blocks.length_m, t["rot_c"], t["rot_s"],
                     self.x_ref, self.blocks.sleeper_spacing_m, t["TqT"], self.blocks.dst,
                     self.blocks.rail_slots,
                     self._law, cfg.contact.hertz_coefficient_n_m1_5, cfg.contact.linear_stiffness_n_m,
                     cfg.solver.newton_tolerance_m, cfg.solver.newton_max_iterations,
                     not self.vehicle_active, self._prescribed,
                     self.xv, self.vv, self.av, self.xt, self.vt, self.ct, self.s, self.P, self.delta, self.delta_prev,
                     self.phi, self.psi, irr, out_P, out_prim, out_sec, out_xv, out_wr, self.stats)
        if self.stats[2] >= 0:
            failed = self.steps + int(self.stats[2]) + 1
            for name, value in saved.items():
                getattr(self, name)[...] = value
            raise SolverConvergenceError(
                f"{cfg.source}: solver.time_step_s: the wheel-rail contact did not converge within "
                f"{cfg.solver.newton_max_iterations} Newton iterations to {cfg.solver.newton_tolerance_m} m "
                f"at t = {failed * dt:.6f} s; reduce the time step")
        self.steps += n
        return SimulationBlock(time, out_P, out_prim, out_sec, self.speed * time,
                               np.full(n, self.speed), out_xv, out_wr)

    def run(self, duration_s: float, chunk_steps: int = 20000) -> Iterable[SimulationBlock]:
        """Yield blocks of at most ``chunk_steps`` until ``duration_s`` more seconds are simulated."""
        total = int(round(duration_s / self.config.solver.time_step_s))
        while total > 0:
            n = min(chunk_steps, total)
            total -= n
            yield self.advance(n)

    # -- diagnostics -----------------------------------------------------------------------
    def mechanical_energy_j(self) -> float:
        """Kinetic + strain energy of vehicle and track (the modes left out included: P R P / 2)
        + contact energy - work potential of gravity (conserved by the Newmark
        average-acceleration rule for a linear undamped system with a constant load; Hughes,
        The Finite Element Method, 1987, sec. 9.1)."""
        vm, t = self.vehicle, self.blocks
        e = 0.5 * np.sum(vm.mass * self.vv ** 2) + 0.5 * self.xv @ vm.stiffness @ self.xv
        e -= vm.gravity_force @ self.xv
        e += 0.5 * np.sum(t.mass.T * self.vt ** 2)
        e += 0.5 * np.einsum("ik,ijk,jk->", self.xt, self._t["K"], self.xt)
        e += 0.5 * self.P @ self.truncated_flexibility() @ self.P
        c = self.config.contact
        d = self.delta
        if c.law == "linear":
            e += 0.5 * c.linear_stiffness_n_m * np.sum(d ** 2)
        else:
            e += 0.4 * c.hertz_coefficient_n_m1_5 * np.sum(np.maximum(d, 0) ** 2.5)
        return float(e)


def warm_up() -> float:
    """Compile, or load from numba's cache, every kernel a Simulator runs (its set-up, the steps,
    the window moves: ``run_chunk`` compiles with all it calls) on a throwaway run of the
    default model; the argument types, not the sizes, decide what numba compiles, so any
    model's simulator then starts without the compiler. A node calls it before spinning, so
    that its first block's callback does not sit in the compiler for tens of seconds on a cold
    machine. Returns the seconds it took."""
    started = time.perf_counter()
    Simulator(None, 20.0).advance(1)
    return time.perf_counter() - started


def simulate(config: ModelConfig | str | None = None, duration: float = 1.0, speed: float = 20.0,
             irregularities=(), *, chunk_steps: int = 20000, **overrides) -> SimulationBlock:
    """Run the vehicle-track model for ``duration`` s at constant ``speed`` m/s.

    ``config``: a ModelConfig, a YAML path, or None for Table 8.2 on a perfect rail;
    ``irregularities``: objects of ``irregularities`` / ``track_psd`` or dicts with a ``type``;
    ``overrides``: solver settings (time_step_s, modes, sleepers, ...) replacing the config's.
    Returns a ``SimulationBlock`` (``.time``, ``.contact_force``, ``.primary_force``,
    ``.secondary_force``, ...), forces in N, totals including the static preload."""
    from .config import load_config

    if isinstance(config, (str, bytes)) or hasattr(config, "__fspath__"):
        config = load_config(config)
    cfg = config or default_config()
    if overrides:
        unknown = set(overrides) - {f.name for f in dataclasses.fields(cfg.solver)}
        if unknown:
            raise DynamicsInputError(f"simulate: unknown argument(s) {', '.join(sorted(unknown))}")
        cfg = cfg.replace(solver=overrides)
    sim = Simulator(cfg, speed, irregularities)
    return SimulationBlock.concatenate(list(sim.run(duration, chunk_steps)) or [sim.advance(0)])
