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
inverses), solved by Newton with backtracking to |d delta| <= tol. Then x = x0 + K_eff^-1 G P and
a, v from the Newmark relations. Everything is O(N) per step (no dense solve).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

LAW_HERTZ = 0
LAW_LINEAR = 1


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


@njit(cache=True)
def _advance_mode_shapes(phi, psi, rot_c, rot_s):
    """Move every contact by v dt: sin(a + b) = sin a cos b + cos a sin b, cos(a + b) = cos a cos b
    - sin a sin b, with b = n kn0 v dt per mode (rot_c, rot_s in block layout)."""
    nc, r, nb = phi.shape
    for j in range(nc):
        for p in range(r):
            for k in range(nb):
                a = phi[j, p, k]
                b = psi[j, p, k]
                phi[j, p, k] = a * rot_c[p, k] + b * rot_s[p, k]
                psi[j, p, k] = b * rot_c[p, k] - a * rot_s[p, k]


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def _newton(S, d0, d, P, law, ch, klin, tol, max_iter, nc, J, w):
    """Solve d + S P(d) = d0 for the contact compressions d (in place, P updated): Newton with
    step halving on the residual norm; converged when the last update is <= tol [m].
    Returns the number of iterations, or -1. ``w`` is a (6, nc) work array."""
    R, dP, dn, dt_, Pt, dPt = w[0], w[1], w[2], w[3], w[4], w[5]
    for j in range(nc):
        P[j], dP[j] = _contact_force(law, ch, klin, d[j])
    res = _residual(S, d0, d, P, R, nc)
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
        res = _residual(S, d0, d, P, R, nc)
        if big <= tol:
            return it
    return -1


@njit(cache=True)
def _rail_at(phi_j, x, r):
    """Rail deflection at a contact: sum over the rail slots of phi_j * q (block layout)."""
    acc = 0.0
    for p in range(r):
        for k in range(x.shape[1]):
            acc += phi_j[p, k] * x[p, k]
    return acc


@njit(cache=True)
def _equilibrium_accelerations(xv, vv, av, xt, vt, at, P, phi, vM, vK, vC, vF, wheel_dof,
                               tM, tK, tC, r, nc, vehicle_active):
    """a = M^-1 (f - C v - K x) with the current contact forces (used after a window move)."""
    b, nb = xt.shape[0], xt.shape[1]
    for p in range(b):
        for k in range(nb):
            at[p, k] = 0.0
        for q in range(b):
            for k in range(nb):
                at[p, k] -= tK[p, q, k] * xt[q, k] + tC[p, q, k] * vt[q, k]
    for j in range(nc):
        for p in range(r):
            for k in range(nb):
                at[p, k] += phi[j, p, k] * P[j]
    for p in range(b):
        for k in range(nb):
            at[p, k] /= tM[p, k]
    if vehicle_active:
        nv = xv.shape[0]
        for p in range(nv):
            s = vF[p]
            for q in range(nv):
                s -= vK[p, q] * xv[q] + vC[p, q] * vv[q]
            av[p] = s
        for j in range(nc):
            av[wheel_dof[j]] -= P[j]
        for p in range(nv):
            av[p] /= vM[p]


@njit(cache=True)
def _shift_window(xt, vt, Tq, Q, mode_index, nm, ns, r, qbuf, qnew, pbuf):
    """Move the window one sleeper bay forward: project the rail field, re-index the supports."""
    for field in (xt, vt):
        flat = field.reshape(-1)
        for n in range(nm):
            qbuf[n] = flat[mode_index[n]]
        for n in range(nm):
            s = 0.0
            for m in range(nm):
                s += Tq[n, m] * qbuf[m]
            qnew[n] = s
        for n in range(nm):
            flat[mode_index[n]] = qnew[n]
        for slot in (r, r + 1):
            for i in range(ns):
                s = 0.0
                for k in range(ns):
                    s += Q[i, k] * field[slot, k]
                pbuf[i] = s
            for i in range(ns - 1):
                pbuf[i] = pbuf[i + 1]
            pbuf[ns - 1] = 0.0
            for k in range(ns):
                s = 0.0
                for i in range(ns):
                    s += Q[k, i] * pbuf[i]
                field[slot, k] = s


@njit(cache=True)
def run_chunk(n_steps, dt, speed,
              vBM, vBC, vx_grav, vW, vS, wheel_dof, vM, vK, vC, vF, conn, kspr, cspr, vehicle_active,
              tBM, tBC, tKinv, tM, tK, tC, mode_index, kn0, rot_c, rot_s,
              x_ref, spacing, Tq, Q, r,
              law, ch, klin, tol, max_iter, prescribed, P_given,
              xv, vv, av, xt, vt, at, s_arr, P, delta, phi, psi,
              irr,
              out_P, out_prim, out_sec, out_xv, out_wr, stats):
    """Advance ``n_steps`` steps in place; write per-step outputs; stats = [max Newton iterations,
    window moves, index of a step whose contact iteration failed or -1].

    Track arrays are slot-major: state (b, nb), block matrices (b, b, nb), so that the loops over
    the blocks are contiguous; mode n sits at flat index mode_index[n] = slot * nb + block, the
    rail slots are the first r rows. The mode shapes at the contacts (phi, psi: (nc, r, nb)) are
    kept in the same layout and rotated by the travel of one step (exactly re-seeded at every
    window move and every 1024 steps)."""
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
    x0t = np.empty((b, nb))
    yt = np.empty((b, nb))
    zt = np.empty((b, nb))
    u = np.empty((nc, r, nb))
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
        for q in range(b):
            for k in range(nb):
                yt[q, k] = a0 * xt[q, k] + a2 * vt[q, k] + at[q, k]
                zt[q, k] = a1 * xt[q, k] + vt[q, k]
        for p in range(b):
            for k in range(nb):
                x0t[p, k] = 0.0
            for q in range(b):
                for k in range(nb):
                    x0t[p, k] += tBM[p, q, k] * yt[q, k] + tBC[p, q, k] * zt[q, k]
        # --- contact geometry and condensed compliance S = S_vehicle + phi^T H phi
        since_seed += 1
        if since_seed >= 1024:
            _mode_shapes(kn0, x_ref, s, nm, mode_index, phi, psi)
            since_seed = 0
        else:
            _advance_mode_shapes(phi, psi, rot_c, rot_s)
        for j in range(nc):
            for p in range(r):
                for k in range(nb):
                    u[j, p, k] = 0.0
                for q in range(r):
                    for k in range(nb):
                        u[j, p, k] += tKinv[p, q, k] * phi[j, q, k]
        for j in range(nc):
            for l in range(j, nc):
                acc = 0.0
                for p in range(r):
                    for k in range(nb):
                        acc += phi[j, p, k] * u[l, p, k]
                if vehicle_active:
                    acc += vS[j, l]
                S[j, l] = acc
                S[l, j] = acc
        for j in range(nc):
            w0s[j] = _rail_at(phi[j], x0t, r)
            zw = x0v[wheel_dof[j]] if vehicle_active else 0.0
            d0[j] = zw - w0s[j] - irr[step, j]
        if prescribed:
            for j in range(nc):
                P[j] = P_given[j]
        else:
            it = _newton(S, d0, delta, P, law, ch, klin, tol, max_iter, nc, J, work)
            if it < 0:
                stats[2] = step
                s_arr[0] = s
                return
            if it > stats[0]:
                stats[0] = it
        # --- corrections x = x0 + K_eff^-1 G P and the Newmark update of a, v
        if vehicle_active:
            for p in range(nv):
                acc = x0v[p]
                for j in range(nc):
                    acc -= vW[p, j] * P[j]
                anew = a0 * (acc - xv[p]) - a2 * vv[p] - av[p]
                vv[p] += 0.5 * dt * (av[p] + anew)
                av[p] = anew
                xv[p] = acc
        for q in range(r):
            for k in range(nb):
                g[q, k] = 0.0
            for j in range(nc):
                for k in range(nb):
                    g[q, k] += phi[j, q, k] * P[j]
        for p in range(b):
            for q in range(r):
                for k in range(nb):
                    x0t[p, k] += tKinv[p, q, k] * g[q, k]
        for p in range(b):
            for k in range(nb):
                anew = a0 * (x0t[p, k] - xt[p, k]) - a2 * vt[p, k] - at[p, k]
                vt[p, k] += 0.5 * dt * (at[p, k] + anew)
                at[p, k] = anew
                xt[p, k] = x0t[p, k]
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
            _shift_window(xt, vt, Tq, Q, mode_index, nm, ns, r, qbuf, qnew, pbuf)
            _mode_shapes(kn0, x_ref, s, nm, mode_index, phi, psi)
            since_seed = 0
            if not prescribed:
                for j in range(nc):
                    wr = _rail_at(phi[j], xt, r)
                    zw = xv[wheel_dof[j]] if vehicle_active else 0.0
                    delta[j] = zw - wr - irr[step, j]
                    P[j], dP[j] = _contact_force(law, ch, klin, delta[j])
            _equilibrium_accelerations(xv, vv, av, xt, vt, at, P, phi, vM, vK, vC, vF, wheel_dof,
                                       tM, tK, tC, r, nc, vehicle_active)
    s_arr[0] = s
