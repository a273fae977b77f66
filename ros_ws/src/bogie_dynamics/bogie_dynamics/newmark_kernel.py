"""Compiled time-stepping kernel: Newmark average acceleration (gamma = 1/2, beta = 1/4; Newmark
1959) for the vehicle (dense 10 x 10) and the block-diagonal track, coupled only through the
wheel-rail contact forces, with the contact condensed onto n_c unknowns per step.

Per step (Bathe, Finite Element Procedures, 2nd ed., sec. 9.2.4, with the non-linear contact
force moved to the right-hand side):
  K_eff x_{t+dt} = r + G P(delta),   K_eff = K + 4/dt^2 M + 2/dt C (constant, inverted once),
  r = M (4/dt^2 x + 4/dt v + a) + C (2/dt x + v) (+ gravity for the vehicle),
  delta_j = z_wj - w_r(x_j) - irr_j  (compression of contact j, positive down = into the rail),
with G the (time-varying) contact directions: -1 on wheel j, +sin(n pi x_j / L) on rail mode n.
With x0 = K_eff^-1 r the predictor, delta = delta0 - S P(delta), S = G^T K_eff^-1 G (n_c x n_c,
vehicle part constant, track part phi_j^T H phi_l with H the rail-mode part of the block
inverses), solved by Newton with backtracking to |d delta| <= tol from the compressions
extrapolated linearly from the last two steps. Then x = x0 + K_eff^-1 G P and v (and the vehicle's
a) from the Newmark relations; the track steps in displacement-velocity form (``run_chunk``).
Everything is O(N) per step (no dense solve).

The track part of S depends on the window travel s alone (the contacts keep their spacing, H
is constant): ``compliance_table`` evaluates it and its derivative once per simulator at
``COMPLIANCE_NODES_PER_BAY`` nodes per sleeper bay over two bays (s < L_s + v dt), and each step
interpolates it by cubic Hermite (error ~ (h k_max)^4 / 384 of the highest mode's share,
k_max = 2 N_m pi / L). At 256 nodes the interpolation is within the round-off of the direct
sum (6e-9 of S: the static correction's closed form cancels ~8 digits of the kept modes),
and the step does not pay the 4 (H phi) products and 10 dot products over the rail slots
(about a third of its cost).

Static correction of the truncated rail modes (mode-acceleration method; e.g. Craig & Kurdila,
Fundamentals of Structural Dynamics, 2nd ed., sec. 14.3; Dickens, Nakagawa & Wittbrodt, "A
critique of mode acceleration and modal truncation augmentation methods", J. Sound Vib. 200,
1997): the rail modes n > N_m respond quasi-statically (their natural frequencies are far above
what the contact excites: 15 kHz at n = 186 on the default 34.3 m window), so their deflection
under the contact forces is R P, with R the static flexibility of the modes left out,
  R_jl = sum_{n > N_m} sin(n t_j) sin(n t_l) / k_n,   t_j = pi x_j / L,   k_n = EI (n pi / L)^4 L/2,
the pinned rail's full series minus the modes kept. The full series is closed form:
  sum_{n >= 1} sin(n a) sin(n b) / n^4 = (F(|a - b|) - F(a + b)) / 2,
  F(t) = sum_{n >= 1} cos(n t) / n^4 = pi^4/90 - pi^2 t^2/12 + pi t^3/12 - t^4/48   (0 <= t <= 2 pi)
(the Fourier series of the Bernoulli polynomial B_4; Abramowitz & Stegun 23.1.18 / 23.2.16).
R adds to the contact compliance S (it is the same for the Newmark step: no mass, no state);
the pad coupling of the modes left out (K_p (N_s+1)/2 against k_n: 4e-4 at n = 186 on 62 sleepers) is
neglected. The kept modes' part (sum over n <= N_m of phi_j phi_l / k_n) is folded into the
block inverses used for S (``tH`` = K_eff^-1 minus diag(1/k_n) on the rail slots).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

LAW_HERTZ = 0
LAW_LINEAR = 1
# Nodes per sleeper bay of travel of the tabulated contact compliance (``compliance_table``):
# at 256 the cubic Hermite interpolation is within the round-off of the direct sum (module docstring).
COMPLIANCE_NODES_PER_BAY = 256


@njit(cache=True, inline="always")
def _contact_force(law, ch, klin, d):
    """Force and its derivative: Hertz C_H d^1.5 (0 in separation) or bilateral linear k d."""
    if law == LAW_LINEAR:
        return klin * d, klin
    if d <= 0.0:
        return 0.0, 0.0
    r = math.sqrt(d)
    return ch * d * r, 1.5 * ch * r


@njit(cache=True)
def _mode_shapes(kn0, x_ref, s, nm, mode_index, phi, psi):
    """Fresh phi[j] = sin(n kn0 x_j), psi[j] = cos(n kn0 x_j), x_j = x_ref[j] + s, for the modes
    n = 1..nm, stored in the track's slot-major block layout (flat index mode_index[n-1]; the
    entries of inert slots stay 0). Chebyshev recurrences f((n+1)t) = 2 cos t f(nt) - f((n-1)t)."""
    nc = x_ref.shape[0]
    for j in range(nc):
        t = kn0 * (x_ref[j] + s)
        c2 = 2.0 * math.cos(t)
        sf = phi[j].reshape(-1)
        cf = psi[j].reshape(-1)
        s0, s1 = 0.0, math.sin(t)
        k0, k1 = 1.0, math.cos(t)
        for n in range(nm):
            sf[mode_index[n]] = s1
            cf[mode_index[n]] = k1
            s0, s1 = s1, c2 * s1 - s0
            k0, k1 = k1, c2 * k1 - k0


@njit(cache=True, inline="always")
def _solve_small(A, b, n):
    """Gaussian elimination with partial pivoting on the leading n x n of A (overwritten)."""
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            b[k], b[p] = b[p], b[k]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            for j in range(k, n):
                A[i, j] -= f * A[k, j]
            b[i] -= f * b[k]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]


@njit(cache=True, inline="always")
def _residual(S, d0, d, P, out, nc):
    """out = d - d0 + S P (the contact equations' residual); returns its squared norm."""
    res = 0.0
    for j in range(nc):
        r = d[j] - d0[j]
        for l in range(nc):
            r += S[j, l] * P[l]
        out[j] = r
        res += r * r
    return res


@njit(cache=True, inline="always")
def _newton(S, d0, d, P, law, ch, klin, tol, max_iter, nc, J, w):
    """Solve d + S P(d) = d0 for the contact compressions d (in place, P updated): Newton with
    step halving on the residual norm; converged when the last update is <= tol [m], or when
    the residual is <= tol / 2 in every contact (the next update, J^-1 R with J = I + S P' and
    S P' of non-negative eigenvalues, would then be below tol: the iteration that only confirms
    convergence is saved). Returns the number of iterations (0: the start already converged),
    or -1. ``w`` is a (6, nc) work array."""
    R, dP, dn, dt_, Pt, dPt = w[0], w[1], w[2], w[3], w[4], w[5]
    for j in range(nc):
        P[j], dP[j] = _contact_force(law, ch, klin, d[j])
    res = _residual(S, d0, d, P, R, nc)
    if _below(R, 0.5 * tol, nc):
        return 0
    for it in range(1, max_iter + 1):
        for j in range(nc):
            for l in range(nc):
                J[j, l] = S[j, l] * dP[l]
            J[j, j] += 1.0
            dn[j] = -R[j]
        _solve_small(J, dn, nc)
        step = 1.0
        for _ in range(40):
            for j in range(nc):
                dt_[j] = d[j] + step * dn[j]
                Pt[j], dPt[j] = _contact_force(law, ch, klin, dt_[j])
            new_res = _residual(S, d0, dt_, Pt, R, nc)   # R is recomputed once a step is taken
            if new_res <= res or step < 1e-9:
                break
            step *= 0.5
        big = 0.0
        for j in range(nc):
            big = max(big, abs(dt_[j] - d[j]))
            d[j] = dt_[j]
            P[j] = Pt[j]
            dP[j] = dPt[j]
        res = new_res           # R holds the residual of the point just accepted
        if big <= tol or _below(R, 0.5 * tol, nc):
            return it
    return -1


@njit(cache=True, inline="always")
def _below(R, bound, nc):
    """Every |R_j| <= bound."""
    for j in range(nc):
        if abs(R[j]) > bound:
            return False
    return True


@njit(cache=True, inline="always")
def _dot_slots(a, b, r):
    """sum over p < r, k of a[p, k] b[p, k] (two arrays in the block layout), in 8 running
    sums that the compiler keeps in one vector register: without reassociation allowed (no
    fastmath, for reproducible results) a single running sum would be a chain of dependent
    additions, one per block."""
    nb = a.shape[1]
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    for p in range(r):
        k = 0
        while k + 8 <= nb:
            s0 += a[p, k] * b[p, k]
            s1 += a[p, k + 1] * b[p, k + 1]
            s2 += a[p, k + 2] * b[p, k + 2]
            s3 += a[p, k + 3] * b[p, k + 3]
            s4 += a[p, k + 4] * b[p, k + 4]
            s5 += a[p, k + 5] * b[p, k + 5]
            s6 += a[p, k + 6] * b[p, k + 6]
            s7 += a[p, k + 7] * b[p, k + 7]
            k += 8
        while k < nb:
            s0 += a[p, k] * b[p, k]
            k += 1
    return ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))


@njit(cache=True)
def _rail_at(phi_j, x, r):
    """Rail deflection at a contact from the kept modes: sum over the rail slots of phi_j * q."""
    return _dot_slots(phi_j, x, r)


@njit(cache=True, inline="always")
def _cosine_series_4(t):
    """F(t) = sum_{n >= 1} cos(n t) / n^4 for 0 <= t <= 2 pi (closed form, module docstring)."""
    t2 = t * t
    return math.pi ** 4 / 90.0 - math.pi ** 2 * t2 / 12.0 + math.pi * t2 * t / 12.0 - t2 * t2 / 48.0


@njit(cache=True, inline="always")
def _full_series(a, b):
    """sum_{n >= 1} sin(n a) sin(n b) / n^4 for 0 <= a, b <= pi."""
    return 0.5 * (_cosine_series_4(abs(a - b)) - _cosine_series_4(a + b))


@njit(cache=True)
def _truncated_flexibility(phi, winv, kn0, x_ref, s, tail, r, R):
    """R[j, l] [m/N]: static flexibility of the rail modes left out between contacts j and l
    at x_ref + s (module docstring): ``tail`` times the full series (``tail`` / n^4 = 1/k_n)
    minus the kept modes' phi_j phi_l / k_n (``winv`` = 1/k_n in the block layout, 0 in inert
    slots). ``tail`` = 0: no correction (R = 0)."""
    nc = x_ref.shape[0]
    for j in range(nc):
        for l in range(j, nc):
            kept = 0.0
            if tail != 0.0:
                for p in range(r):
                    for k in range(phi.shape[2]):
                        kept += phi[j, p, k] * winv[p, k] * phi[l, p, k]
            acc = tail * _full_series(kn0 * (x_ref[j] + s), kn0 * (x_ref[l] + s)) - kept
            R[j, l] = acc
            R[l, j] = acc


@njit(cache=True, inline="always")
def _cosine_series_4_slope(t):
    """F'(t), the derivative of ``_cosine_series_4``."""
    return -math.pi ** 2 * t / 6.0 + math.pi * t * t / 4.0 - t * t * t / 12.0


@njit(cache=True)
def compliance_table(kn0, x_ref, nm, mode_index, n_of_slot, tH, tail, r, h, table):
    """table[i, 0] = C(s_i), table[i, 1] = h C'(s_i) at s_i = i h: the track part of the contact
    compliance C(s) = phi(s)^T tH phi(s) + tail * full series [m/N] (module docstring) with the
    contacts at x_ref + s, and its derivative (d phi_n / ds = n kn0 psi_n; d/ds of the full
    series = -kn0 F'(a + b)), for ``compliance_at``."""
    nc = x_ref.shape[0]
    nb = tH.shape[2]
    phi = np.zeros((nc, r, nb))
    psi = np.zeros((nc, r, nb))
    u = np.zeros((nc, r, nb))
    for i in range(table.shape[0]):
        s = i * h
        _mode_shapes(kn0, x_ref, s, nm, mode_index, phi, psi)
        for j in range(nc):
            for p in range(r):
                for k in range(nb):
                    u[j, p, k] = tH[p, 0, k] * phi[j, 0, k]
                for q in range(1, r):
                    for k in range(nb):
                        u[j, p, k] += tH[p, q, k] * phi[j, q, k]
        for j in range(nc):
            for l in range(j, nc):
                a, b = kn0 * (x_ref[j] + s), kn0 * (x_ref[l] + s)
                c = _dot_slots(phi[j], u[l], r) + tail * _full_series(a, b)
                slope = -tail * kn0 * _cosine_series_4_slope(a + b)
                for p in range(r):
                    for k in range(nb):
                        w = n_of_slot[p, k] * kn0
                        slope += w * (psi[j, p, k] * u[l, p, k] + u[j, p, k] * psi[l, p, k])
                table[i, 0, j, l] = table[i, 0, l, j] = c
                table[i, 1, j, l] = table[i, 1, l, j] = h * slope


@njit(cache=True, inline="always")
def compliance_at(table, inv_h, s, j, l):
    """C_jl(s) by cubic Hermite interpolation of ``compliance_table`` (values and slopes at the
    two nodes around s)."""
    x = s * inv_h
    i = min(int(x), table.shape[0] - 2)
    t = x - i
    t2 = t * t
    t3 = t2 * t
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * table[i, 0, j, l] + (t3 - 2.0 * t2 + t) * table[i, 1, j, l]
            + (3.0 * t2 - 2.0 * t3) * table[i + 1, 0, j, l] + (t3 - t2) * table[i + 1, 1, j, l])


@njit(cache=True)
def vehicle_accelerations(xv, vv, av, P, vM, vK, vC, vF, wheel_dof):
    """a = M^-1 (f - C v - K x) of the vehicle with the current contact forces (at the start and
    after a window move)."""
    nv = xv.shape[0]
    for p in range(nv):
        s = vF[p]
        for q in range(nv):
            s -= vK[p, q] * xv[q] + vC[p, q] * vv[q]
        av[p] = s
    for j in range(wheel_dof.shape[0]):
        av[wheel_dof[j]] -= P[j]
    for p in range(nv):
        av[p] /= vM[p]


@njit(cache=True, inline="always")
def _rail_forces(phi, P, g, r, nc):
    """g = G P on the rail slots: the generalised forces of the contact forces P at the
    contacts' mode shapes phi (block layout)."""
    nb = g.shape[1]
    for q in range(r):
        for k in range(nb):
            g[q, k] = phi[0, q, k] * P[0]
        for j in range(1, nc):
            for k in range(nb):
                g[q, k] += phi[j, q, k] * P[j]


@njit(cache=True, inline="always")
def _force_response_row(tKinv, g, c, p, r):
    """c[p] = row p of K_eff^-1 G P (K_eff^-1's rail columns times the rail forces g)."""
    nb = g.shape[1]
    for k in range(nb):
        c[p, k] = tKinv[p, 0, k] * g[0, k]
    for q in range(1, r):
        for k in range(nb):
            c[p, k] += tKinv[p, q, k] * g[q, k]


@njit(cache=True)
def track_force_response(phi, P, tKinv, g, c, r):
    """c = K_eff^-1 G P for every slot: the track's response to the contact forces P at the
    contacts' mode shapes phi (the force term of the next step's predictor, run_chunk)."""
    _rail_forces(phi, P, g, r, phi.shape[0])
    for p in range(c.shape[0]):
        _force_response_row(tKinv, g, c, p, r)


@njit(cache=True, inline="always")
def _sum_lanes(acc):
    """sum of acc in 8 running sums (one vector register; the order is fixed: no fastmath)."""
    nb = acc.shape[0]
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    k = 0
    while k + 8 <= nb:
        s0 += acc[k]
        s1 += acc[k + 1]
        s2 += acc[k + 2]
        s3 += acc[k + 3]
        s4 += acc[k + 4]
        s5 += acc[k + 5]
        s6 += acc[k + 6]
        s7 += acc[k + 7]
        k += 8
    while k < nb:
        s0 += acc[k]
        k += 1
    return ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))


@njit(cache=True, inline="always")
def _advance_and_project(phi_j, psi_j, rot_c, rot_s, x, acc, r):
    """Move contact j by v dt: sin(a + b) = sin a cos b + cos a sin b, cos(a + b) = cos a cos b
    - sin a sin b, with b = n kn0 v dt per mode (rot_c, rot_s in block layout); return the rail
    deflection there, sum over the rail slots of phi_j * x, in the same pass: the products
    are added per block (``acc``, vectorised), then over the blocks."""
    nb = acc.shape[0]
    for k in range(nb):
        acc[k] = 0.0
    for p in range(r):
        for k in range(nb):
            a = phi_j[p, k]
            b = psi_j[p, k]
            a2 = a * rot_c[p, k] + b * rot_s[p, k]
            phi_j[p, k] = a2
            psi_j[p, k] = b * rot_c[p, k] - a * rot_s[p, k]
            acc[k] += a2 * x[p, k]
    return _sum_lanes(acc)


@njit(cache=True, inline="always")
def _matvec_t(At, x, y, n):
    """y = A x for A = At^T (n x n): the columns of A (rows of At) added in turn, so that the
    inner loop is contiguous and vectorised while every y[i] sums its terms in the order of
    the plain dot product (identical results)."""
    for i in range(n):
        y[i] = 0.0
    for m in range(n):
        xm = x[m]
        for i in range(n):
            y[i] += At[m, i] * xm


@njit(cache=True)
def _shift_window(xt, vt, TqT, Q, mode_index, nm, ns, r, qbuf, qnew, pbuf, pnew):
    """Move the window one sleeper bay forward: project the rail field (``TqT`` = the shift
    matrix transposed), re-index the supports (DST, drop the rear one, DST back; Q = Q^T)."""
    for field in (xt, vt):
        flat = field.reshape(-1)
        for n in range(nm):
            qbuf[n] = flat[mode_index[n]]
        _matvec_t(TqT, qbuf, qnew, nm)
        for n in range(nm):
            flat[mode_index[n]] = qnew[n]
        for slot in (r, r + 1):
            _matvec_t(Q, field[slot, :ns], pbuf, ns)
            for i in range(ns - 1):
                pbuf[i] = pbuf[i + 1]
            pbuf[ns - 1] = 0.0
            _matvec_t(Q, pbuf, pnew, ns)
            for k in range(ns):
                field[slot, k] = pnew[k]


@njit(cache=True)
def run_chunk(n_steps, dt, speed,
              vBM, vBC, vx_grav, vW, vS, wheel_dof, vM, vK, vC, vF, conn, kspr, cspr, vehicle_active,
              tB, tE, tKinv, ctable, inv_h, winv, tail, mode_index, kn0, rot_c, rot_s,
              x_ref, spacing, TqT, Q, r,
              law, ch, klin, tol, max_iter, prescribed, P_given,
              xv, vv, av, xt, vt, ct, s_arr, P, delta, delta_prev, phi, psi,
              irr,
              out_P, out_prim, out_sec, out_xv, out_wr, stats):
    """Advance ``n_steps`` steps in place; write per-step outputs; stats = [max Newton iterations,
    window moves, index of a step whose contact iteration failed or -1, Newton iterations in all].

    The track steps in displacement-velocity form: with M a = f - C v - K x at every step (which
    the average-acceleration rule keeps), K_eff x' = M (a0 x + a2 v + a) + C (a1 x + v) + f' is
    x' = x + D + K_eff^-1 f',  D = tB v - tE x + K_eff^-1 f,  tB = a2 K_eff^-1 M,  tE = 2 K_eff^-1 K
    (as a0 M + a1 C - K = K_eff - 2 K), and v' = a1 (x' - x) - v; ``ct`` = K_eff^-1 f carries the
    last step's contact forces (``track_force_response``). Two block products per step, no
    acceleration state, and the increment x' - x formed without cancellation.

    Track arrays are slot-major: state (b, nb), block matrices (b, b, nb), so that the loops over
    the blocks are contiguous; mode n sits at flat index mode_index[n] = slot * nb + block, the
    rail slots are the first r rows. The mode shapes at the contacts (phi, psi: (nc, r, nb)) are
    kept in the same layout and rotated by the travel of one step (exactly re-seeded at every
    window move and every 1024 steps). ``ctable``, ``inv_h``: the track's contact compliance
    (``compliance_table``, node spacing 1 / inv_h). ``winv``, ``tail``: the static correction of
    the modes left out (module docstring; ``tail`` = 0 and ``winv`` = 0 without it)."""
    nv = xv.shape[0]
    b, nb = xt.shape[0], xt.shape[1]
    nm = mode_index.shape[0]
    ns = Q.shape[0]
    nc = x_ref.shape[0]
    a0 = 4.0 / (dt * dt)
    a1 = 2.0 / dt
    a2 = 4.0 / dt
    x0v = np.empty(nv)
    yv = np.empty(nv)
    zv = np.empty(nv)
    d_inc = np.empty((b, nb))
    x0r = np.empty((r, nb))
    lanes = np.empty(nb)
    g = np.empty((r, nb))
    S = np.empty((nc, nc))
    d0 = np.empty(nc)
    J = np.empty((nc, nc))
    work = np.empty((6, nc))
    dP = np.empty(nc)
    w0s = np.empty(nc)
    qbuf = np.empty(nm)
    qnew = np.empty(nm)
    pbuf = np.empty(ns)
    pnew = np.empty(ns)
    R = np.empty((nc, nc))
    s = s_arr[0]
    since_seed = 0
    for step in range(n_steps):
        s += speed * dt
        # --- linear predictors x0 = K_eff^-1 r
        if vehicle_active:
            for p in range(nv):
                yv[p] = a0 * xv[p] + a2 * vv[p] + av[p]
                zv[p] = a1 * xv[p] + vv[p]
            for p in range(nv):
                acc = vx_grav[p]
                for q in range(nv):
                    acc += vBM[p, q] * yv[q] + vBC[p, q] * zv[q]
                x0v[p] = acc
        for p in range(b):   # the increment without this step's contact forces, D
            for k in range(nb):
                d_inc[p, k] = ct[p, k]
            for q in range(b):
                for k in range(nb):
                    d_inc[p, k] += tB[p, q, k] * vt[q, k] - tE[p, q, k] * xt[q, k]
        for p in range(r):
            for k in range(nb):
                x0r[p, k] = xt[p, k] + d_inc[p, k]
        # --- contact geometry, rail under the contacts and condensed compliance S
        since_seed += 1
        reseed = since_seed >= 1024
        if reseed:
            _mode_shapes(kn0, x_ref, s, nm, mode_index, phi, psi)
            since_seed = 0
        for j in range(nc):
            if reseed:
                w0s[j] = _rail_at(phi[j], x0r, r)
            else:
                w0s[j] = _advance_and_project(phi[j], psi[j], rot_c, rot_s, x0r, lanes, r)
            zw = x0v[wheel_dof[j]] if vehicle_active else 0.0
            d0[j] = zw - w0s[j] - irr[step, j]
        for j in range(nc):
            for l in range(j, nc):
                acc = compliance_at(ctable, inv_h, s, j, l)
                if vehicle_active:
                    acc += vS[j, l]
                S[j, l] = acc
                S[l, j] = acc
        if prescribed:
            for j in range(nc):
                P[j] = P_given[j]
        else:
            for j in range(nc):   # start from the compressions extrapolated from the last two steps
                d_last = delta[j]
                delta[j] += delta[j] - delta_prev[j]
                delta_prev[j] = d_last
            it = _newton(S, d0, delta, P, law, ch, klin, tol, max_iter, nc, J, work)
            if it < 0:
                stats[2] = step
                s_arr[0] = s
                return
            if it > stats[0]:
                stats[0] = it
            stats[3] += it
        # --- corrections x = x0 + K_eff^-1 G P and the Newmark update
        if vehicle_active:
            for p in range(nv):
                acc = x0v[p]
                for j in range(nc):
                    acc -= vW[p, j] * P[j]
                anew = a0 * (acc - xv[p]) - a2 * vv[p] - av[p]
                vv[p] += 0.5 * dt * (av[p] + anew)
                av[p] = anew
                xv[p] = acc
        _rail_forces(phi, P, g, r, nc)
        for p in range(b):
            _force_response_row(tKinv, g, ct, p, r)
            for k in range(nb):
                inc = d_inc[p, k] + ct[p, k]
                xt[p, k] += inc
                vt[p, k] = a1 * inc - vt[p, k]
        # --- outputs
        for j in range(nc):   # rail under contact j: predictor + track compliance x contact forces
            out_P[step, j] = P[j]
            acc = w0s[j]
            for l in range(nc):
                acc += (S[j, l] - (vS[j, l] if vehicle_active else 0.0)) * P[l]
            out_wr[step, j] = acc
        if vehicle_active:
            for i in range(conn.shape[0]):
                e = 0.0
                ed = 0.0
                for p in range(nv):
                    e += conn[i, p] * xv[p]
                    ed += conn[i, p] * vv[p]
                f = kspr[i] * e + cspr[i] * ed
                if i < 4:
                    out_prim[step, i] = f
                else:
                    out_sec[step, i - 4] = f
            for p in range(nv):
                out_xv[step, p] = xv[p]
        # --- moving window
        if s >= spacing:
            s -= spacing
            stats[1] += 1
            _shift_window(xt, vt, TqT, Q, mode_index, nm, ns, r, qbuf, qnew, pbuf, pnew)
            _mode_shapes(kn0, x_ref, s, nm, mode_index, phi, psi)
            since_seed = 0
            if not prescribed:    # the contacts on the moved window; the modes left out carry R P
                _truncated_flexibility(phi, winv, kn0, x_ref, s, tail, r, R)
                for j in range(nc):
                    wr = _rail_at(phi[j], xt, r)
                    for l in range(nc):
                        wr += R[j, l] * P[l]
                    zw = xv[wheel_dof[j]] if vehicle_active else 0.0
                    delta[j] = zw - wr - irr[step, j]
                for j in range(nc):
                    P[j], dP[j] = _contact_force(law, ch, klin, delta[j])
            track_force_response(phi, P, tKinv, g, ct, r)
            if vehicle_active:
                vehicle_accelerations(xv, vv, av, P, vM, vK, vC, vF, wheel_dof)
    s_arr[0] = s
