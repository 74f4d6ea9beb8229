"""Numba-compiled hot loops of the nonlinear solver (private).

Everything here works on plain float64 arrays; see ``model.py`` for the meaning of the
packed arrays and ``docs/nonlinear_model.md`` for the derivations.

Packed parameter array ``par``:
    0 l, 1 sigma, 2 a, 3 J_A, 4 k, 5 b, 6 b_t, 7 m, 8 l_c, 9 h (mesh spacing)
State ``y``: y[0] = psi, y[1] = psidot, y[2:] = q at the nodes x_i = -a + i h
(node 0 is the trailing edge R, node n-1 the leading edge L).
Accumulators ``acc``: 0 W_tow, 1 W_visc, 2 W_slip, 3 W_edge, 4 W_string (J).
Outputs ``out`` (see model.OUTPUT_NAMES for the order).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

NOUT = 17  # length of the per-step output vector (model.OUTPUT_NAMES)
SIXTH = 1.0 / 6.0


@njit(cache=True)
def rhs(psi, om, q, v, w, wdot, x, W, par, order, qt, Dq, xd, d):
    """Semi-discrete right-hand side of eqs. (1)-(3) with the tails (5).

    Fills qt (dq/dt at the nodes, eq. (2) with upwinding by the sign of xdot, eq. (3)),
    Dq (material derivative of sticking points), xd (xdot), d (upwind dq/dx).
    Returns (psiddot, F_y, M_z, P_tow, P_visc, P_edge).
    """
    n = q.shape[0]
    l = par[0]; sig = par[1]; a = par[2]; J = par[3]; k = par[4]; b = par[5]
    bt = par[6]; m = par[7]; lc = par[8]; h = par[9]
    sp = math.sin(psi); cp = math.cos(psi)
    u = v * sp - w * cp          # lateral (caster y) speed of the king pin, negated
    c = v * cp + w * sp          # longitudinal (caster x) speed of the king pin
    for i in range(n):
        xd[i] = -c + q[i] * om                    # eq. (3)
        Dq[i] = u + (l - x[i]) * om               # eq. (2): material derivative
    inv6h = 1.0 / (6.0 * h); inv2h = 1.0 / (2.0 * h)
    for i in range(n):
        if xd[i] < 0.0:            # material moves towards R: information from +x
            if i == n - 1:
                d[i] = -q[i] / sig                # no kink at the inflow edge L
            elif order == 3 and i >= 1 and i <= n - 3:
                d[i] = (-2.0 * q[i - 1] - 3.0 * q[i] + 6.0 * q[i + 1] - q[i + 2]) * inv6h
            elif i <= n - 3:
                d[i] = (-3.0 * q[i] + 4.0 * q[i + 1] - q[i + 2]) * inv2h
            else:                   # i == n-2
                if xd[n - 1] < 0.0:
                    d[i] = 2.0 * (q[n - 1] - q[n - 2]) / h + q[n - 1] / sig
                else:
                    d[i] = (q[n - 1] - q[n - 2]) / h
        elif xd[i] > 0.0:          # material moves towards L: information from -x
            if i == 0:
                d[i] = q[0] / sig                 # no kink at the inflow edge R
            elif order == 3 and i >= 2 and i <= n - 2:
                d[i] = (q[i - 2] - 6.0 * q[i - 1] + 3.0 * q[i] + 2.0 * q[i + 1]) * inv6h
            elif i >= 2:
                d[i] = (3.0 * q[i] - 4.0 * q[i - 1] + q[i - 2]) * inv2h
            else:                   # i == 1
                if xd[0] > 0.0:
                    d[i] = 2.0 * (q[1] - q[0]) / h - q[0] / sig
                else:
                    d[i] = (q[1] - q[0]) / h
        else:
            d[i] = 0.0
        qt[i] = Dq[i] - xd[i] * d[i]
    q0 = q[0]; qN = q[n - 1]
    # tail velocities: material derivative of the imposed exponential tails (5)
    wR = Dq[0] - xd[0] * (d[0] - q0 / sig)
    wL = Dq[n - 1] - xd[n - 1] * (d[n - 1] + qN / sig)
    Fp = 0.0; Mp = 0.0; Mzp = 0.0; Pv = 0.0
    for i in range(n):
        f = k * q[i] + b * Dq[i]
        Fp += W[i] * f
        Mp += W[i] * (l - x[i]) * f
        Mzp += W[i] * x[i] * f
        Pv += W[i] * b * Dq[i] * Dq[i]
    Fy = Fp + k * sig * (q0 + qN) + b * sig * (wR + wL)
    Mt = Mp + k * sig * ((l + a + sig) * q0 + (l - a - sig) * qN) \
        + b * sig * ((l + a + sig) * wR + (l - a - sig) * wL)
    Mz = Mzp + sig * (a + sig) * (k * (qN - q0) + b * (wL - wR))
    omdot = (-bt * om - Mt + m * lc * wdot * cp) / J
    P_tow = u * Fy + m * lc * wdot * cp * om
    P_visc = bt * om * om + Pv + 0.5 * b * sig * (wR * wR + wL * wL)
    F_adv = 0.5 * k * (qN * qN * xd[n - 1] - q0 * q0 * xd[0]) \
        - k * om * (qN ** 3 - q0 ** 3) / 6.0
    P_edge = F_adv + k * sig * (q0 * xd[0] * d[0] + qN * xd[n - 1] * d[n - 1]) \
        + k * sig * sig * om * (q0 - qN) + b * sig * sig * om * (wR - wL) \
        + b * sig * (wR * Dq[0] + wL * Dq[n - 1]) - 0.5 * b * sig * (wR * wR + wL * wL)
    return omdot, Fy, Mz, P_tow, P_visc, P_edge


@njit(cache=True, inline='always')
def _edge_d(q, xd0, xdN, sig, h, order):
    """Upwind dq/dx at R and L as used by rhs (no-kink value at an inflow edge)."""
    n = q.shape[0]
    if xd0 > 0.0:
        d0 = q[0] / sig
    elif order == 2:
        d0 = (-3.0 * q[0] + 4.0 * q[1] - q[2]) / (2.0 * h)
    else:
        d0 = (-25.0 * q[0] + 48.0 * q[1] - 36.0 * q[2] + 16.0 * q[3] - 3.0 * q[4]) / (12.0 * h)
    if xdN < 0.0:
        dN = -q[n - 1] / sig
    elif order == 2:
        dN = (3.0 * q[n - 1] - 4.0 * q[n - 2] + q[n - 3]) / (2.0 * h)
    else:
        dN = (25.0 * q[n - 1] - 48.0 * q[n - 2] + 36.0 * q[n - 3] - 16.0 * q[n - 4]
              + 3.0 * q[n - 5]) / (12.0 * h)
    return d0, dN


@njit(cache=True)
def moment(psi, om, q, v, w, wdot, x, W, par, order):
    """psiddot, F_y, M_z and the powers of rhs() without the field derivative (O(n)
    sums only; identical values)."""
    n = q.shape[0]
    l = par[0]; sig = par[1]; a = par[2]; J = par[3]; k = par[4]; b = par[5]
    bt = par[6]; m = par[7]; lc = par[8]; h = par[9]
    sp = math.sin(psi); cp = math.cos(psi)
    u = v * sp - w * cp
    c = v * cp + w * sp
    Fp = 0.0; Mp = 0.0; Mzp = 0.0; Pv = 0.0
    for i in range(n):
        Dqi = u + (l - x[i]) * om
        f = k * q[i] + b * Dqi
        wf = W[i] * f
        Fp += wf
        Mp += (l - x[i]) * wf
        Mzp += x[i] * wf
        Pv += W[i] * b * Dqi * Dqi
    q0 = q[0]; qN = q[n - 1]
    xd0 = -c + q0 * om; xdN = -c + qN * om
    Dq0 = u + (l + a) * om; DqN = u + (l - a) * om
    d0, dN = _edge_d(q, xd0, xdN, sig, h, order)
    wR = Dq0 - xd0 * (d0 - q0 / sig)
    wL = DqN - xdN * (dN + qN / sig)
    Fy = Fp + k * sig * (q0 + qN) + b * sig * (wR + wL)
    Mt = Mp + k * sig * ((l + a + sig) * q0 + (l - a - sig) * qN) \
        + b * sig * ((l + a + sig) * wR + (l - a - sig) * wL)
    Mz = Mzp + sig * (a + sig) * (k * (qN - q0) + b * (wL - wR))
    omdot = (-bt * om - Mt + m * lc * wdot * cp) / J
    P_tow = u * Fy + m * lc * wdot * cp * om
    P_visc = bt * om * om + Pv + 0.5 * b * sig * (wR * wR + wL * wL)
    F_adv = 0.5 * k * (qN * qN * xdN - q0 * q0 * xd0) - k * om * (qN ** 3 - q0 ** 3) / 6.0
    P_edge = F_adv + k * sig * (q0 * xd0 * d0 + qN * xdN * dN) \
        + k * sig * sig * om * (q0 - qN) + b * sig * sig * om * (wR - wL) \
        + b * sig * (wR * Dq0 + wL * DqN) - 0.5 * b * sig * (wR * wR + wL * wL)
    return omdot, Fy, Mz, P_tow, P_visc, P_edge


@njit(cache=True)
def stored_energy(om, q, W, par):
    """E = J_A psidot^2/2 + k/2 int_patch q^2 + k sigma/2 (q_R^2 + q_L^2)."""
    n = q.shape[0]
    k = par[4]; sig = par[1]; J = par[3]
    s = 0.0
    for i in range(n):
        s += W[i] * q[i] * q[i]
    return 0.5 * J * om * om + 0.5 * k * s + 0.5 * k * sig * (q[0] ** 2 + q[n - 1] ** 2)


@njit(cache=True)
def string_energy(q, par):
    """k sigma^2/2 int_patch q'^2 (discrete), the string part of the sliding potential."""
    n = q.shape[0]
    k = par[4]; sig = par[1]; h = par[9]
    s = 0.0
    for i in range(n - 1):
        dq = q[i + 1] - q[i]
        s += dq * dq
    return 0.5 * k * sig * sig * s / h


@njit(cache=True, inline='always')
def grad_pi(q, i, W, par):
    """d Pi/d q_i of Pi = foundation + tails + string energy (discrete)."""
    n = q.shape[0]
    k = par[4]; sig = par[1]; h = par[9]
    ks = k * sig * sig / h
    g = k * W[i] * q[i]
    if i == 0:
        g += k * sig * q[0] + ks * (q[0] - q[1])
    elif i == n - 1:
        g += k * sig * q[i] + ks * (q[i] - q[i - 1])
    else:
        g += ks * (2.0 * q[i] - q[i - 1] - q[i + 1])
    return g


@njit(cache=True)
def quad_H(dl, W, par):
    """dl^T H dl with H the Hessian of Pi."""
    n = dl.shape[0]
    k = par[4]; sig = par[1]; h = par[9]
    s = 0.0
    for i in range(n):
        s += k * W[i] * dl[i] * dl[i]
    s += k * sig * (dl[0] ** 2 + dl[n - 1] ** 2)
    t = 0.0
    for i in range(n - 1):
        e = dl[i + 1] - dl[i]
        t += e * e
    return s + k * sig * sig / h * t


@njit(cache=True)
def detect(q, Dq, W, pcr, par, A, S, sgn, tiny):
    """Activate the nodes where |p_req| > p_cr, eq. (21) (sliding starts); returns their
    number.  A: moving now, S: has slid during this relaxation, sgn: sign of the
    friction force on the tyre, sign(p_req)."""
    n = q.shape[0]
    k = par[4]; sig = par[1]; h = par[9]; b = par[5]
    ks = k * sig * sig / h
    new = 0
    for i in range(n):
        if A[i]:
            continue
        if i == 0:
            g = k * W[0] * q[0] + k * sig * q[0] + ks * (q[0] - q[1])
        elif i == n - 1:
            g = k * W[i] * q[i] + k * sig * q[i] + ks * (q[i] - q[i - 1])
        else:
            g = k * W[i] * q[i] + ks * (2.0 * q[i] - q[i - 1] - q[i + 1])
        preq = g / W[i] + b * Dq[i]
        if abs(preq) > pcr[i] + tiny:
            A[i] = True
            S[i] = True
            sgn[i] = 1.0 if preq > 0.0 else -1.0
            new += 1
    return new


@njit(cache=True, inline='always')
def _preq(q, j, W, Dq, k, sig, ks, b):
    """p_req at node j, eq. (21) (discrete), constants precomputed."""
    n = q.shape[0]
    if j == 0:
        g = k * W[0] * q[0] + k * sig * q[0] + ks * (q[0] - q[1])
    elif j == n - 1:
        g = k * W[j] * q[j] + k * sig * q[j] + ks * (q[j] - q[j - 1])
    else:
        g = k * W[j] * q[j] + ks * (2.0 * q[j] - q[j - 1] - q[j + 1])
    return g / W[j] + b * Dq[j]


@njit(cache=True, inline='always')
def _solve_run(q, q0, Dq, W, pd, par, sgn, r0, r1, lo, di, up, rr):
    """Tridiagonal solve of the moving run r0..r1 (all active) with its sticking
    neighbours fixed (Dirichlet) and the tails' no-kink terms at R, L (Thomas)."""
    n = q.shape[0]
    k = par[4]; sig = par[1]; h = par[9]; b = par[5]
    ks = k * sig * sig / h
    for i in range(r0, r1 + 1):
        q0[i] = q[i]
    for i in range(r0, r1 + 1):
        dg = k * W[i]
        if i == 0 or i == n - 1:
            dg += k * sig + ks
        else:
            dg += 2.0 * ks
        di[i] = dg
        rhs_i = W[i] * (sgn[i] * pd[i] - b * Dq[i])
        lo[i] = -ks if i > r0 else 0.0
        up[i] = -ks if i < r1 else 0.0
        if i == r0 and i > 0:
            rhs_i += ks * q[i - 1]
        if i == r1 and i < n - 1:
            rhs_i += ks * q[i + 1]
        rr[i] = rhs_i
    for i in range(r0 + 1, r1 + 1):
        f = lo[i] / di[i - 1]
        di[i] -= f * up[i - 1]
        rr[i] -= f * rr[i - 1]
    q[r1] = rr[r1] / di[r1]
    for i in range(r1 - 1, r0 - 1, -1):
        q[i] = (rr[i] - up[i] * q[i + 1]) / di[i]


@njit(cache=True, inline='always')
def _run_energy(q, q0, Dq, W, pd, par, r0, r1):
    """Energies of the accepted solve of run r0..r1: (W_slip, W_jumpvisc, dE_string).
    D = q0 - q on the run, zero outside; H the Hessian of Pi."""
    n = q.shape[0]
    k = par[4]; sig = par[1]; h = par[9]; b = par[5]
    ks = k * sig * sig / h
    sw = 0.0; sd = 0.0; qh = 0.0; tq = 0.0; des = 0.0
    dprev = 0.0
    for i in range(r0, r1 + 1):
        dli = q0[i] - q[i]
        sw += W[i] * pd[i] * abs(dli)
        sd -= W[i] * b * Dq[i] * dli
        qh += W[i] * dli * dli
        e = dli - dprev
        tq += e * e
        dprev = dli
        if i > r0:
            des += (q[i] - q[i - 1]) ** 2 - (q0[i] - q0[i - 1]) ** 2
    if r1 < n - 1:
        tq += dprev * dprev                      # edge (r1, r1+1)
        des += (q[r1 + 1] - q[r1]) ** 2 - (q[r1 + 1] - q0[r1]) ** 2
    if r0 > 0:
        des += (q[r0] - q[r0 - 1]) ** 2 - (q0[r0] - q[r0 - 1]) ** 2
    else:
        tq -= (q0[0] - q[0]) ** 2                # no edge (-1, 0)
    qh = k * qh + ks * tq
    if r0 == 0:
        qh += k * sig * (q0[0] - q[0]) ** 2
    if r1 == n - 1:
        qh += k * sig * (q0[n - 1] - q[n - 1]) ** 2
    return sw, 0.5 * qh + sd, 0.5 * ks * des


@njit(cache=True)
def _grow_right(q, q0, Dq, W, pcr, pd, A, S, sgn, r0, r1, j, sj, lo, di, up, rr, k, sig,
                ks, b, tiny):
    """Grow the committed run r0..r1 (forward elimination still in lo, di, up, rr) by
    node j = r1 + 1 and following nodes, one elimination row each, while the joining
    node slides in the run's direction sj and moves consistently.  Then every node
    of the run is pulled along its own sliding direction (the Dirichlet Green's
    function of the M-matrix is positive), so this equals solving, checking and
    re-solving node by node, including the energies.  Returns the new end of the
    run after back substitution (r1 if no node could be added)."""
    n = q.shape[0]
    for jj in range(r0, r1 + 1):
        q0[jj] = q[jj]
    cur = r1
    while True:
        if j + 1 < n and A[j + 1]:
            break                         # j would merge two runs: full solve instead
        q0[j] = q[j]
        rr[cur] -= ks * q[j]              # row cur: node j becomes an unknown
        up[cur] = -ks
        if j == n - 1:
            dg = k * W[j] + k * sig + ks
            rhs_j = W[j] * (sj * pd[j] - b * Dq[j])
        else:
            dg = k * W[j] + 2.0 * ks
            rhs_j = W[j] * (sj * pd[j] - b * Dq[j]) + ks * q[j + 1]
        lo[j] = -ks; up[j] = 0.0
        f = lo[j] / di[cur]
        di[j] = dg - f * up[cur]
        rr[j] = rhs_j - f * rr[cur]
        qj = rr[j] / di[j]
        if (q[j] - qj) * sj < 0.0:
            rr[cur] += ks * q[j]          # j would move against its friction: undo
            up[cur] = 0.0
            break
        A[j] = True; S[j] = True; sgn[j] = sj
        cur = j
        nx = j + 1
        if nx >= n:
            break
        if nx == n - 1:
            g = k * W[nx] * q[nx] + k * sig * q[nx] + ks * (q[nx] - qj)
        else:
            g = k * W[nx] * q[nx] + ks * (2.0 * q[nx] - qj - q[nx + 1])
        preq = g / W[nx] + b * Dq[nx]
        if not abs(preq) > pcr[nx] + tiny:
            break
        if (1.0 if preq > 0.0 else -1.0) != sj:
            break
        j = nx
    if cur > r1:
        q[cur] = rr[cur] / di[cur]
        for jj in range(cur - 1, r0 - 1, -1):
            q[jj] = (rr[jj] - up[jj] * q[jj + 1]) / di[jj]
    return cur


@njit(cache=True)
def relax_direct(q, Dq, W, pcr, pd, par, A, S, sgn, q0, dirty, lo, di, up, rr, tiny,
                 maxit):
    """Sliding relaxation, eq. (20) to its fast equilibrium, solved directly.

    Moving nodes satisfy k(q - sigma^2 q'') + b Dq = sign * p_d (discrete: the no-kink
    terms of the tails at R and L, Dirichlet at sticking neighbours): a tridiagonal
    solve per contiguous run.  A node whose solution moves against its friction force
    stops (sticks) and its run is solved again; nodes whose |p_req| exceeds p_cr join
    (only neighbours of changed runs need checking).  Each accepted solve satisfies
    Pi(q0) - Pi(q1) = 1/2 D^T H D + sum W p_d |D| + sum W b Dq (q0 - q1) exactly
    (D = q0 - q1).  Returns (W_slip, W_jumpvisc, dE_string, solves)."""
    n = q.shape[0]
    b = par[5]; k = par[4]; sig = par[1]
    ks = k * sig * sig / par[9]
    Wsl = 0.0; Wjv = 0.0; dEs = 0.0
    nsolve = 0
    for i in range(n):
        A[i] = False
        S[i] = False
        sgn[i] = 0.0
        dirty[i] = False
    new = detect(q, Dq, W, pcr, par, A, S, sgn, tiny)   # onset of sliding, (21) > (18)
    for i in range(n):
        dirty[i] = A[i]
    it = 0
    while new > 0 and it < maxit:
        it += 1
        # solve every run containing a dirty node
        i = 0
        while i < n:
            if not A[i]:
                i += 1
                continue
            r0 = i
            dd = False
            while i < n and A[i]:
                if dirty[i]:
                    dd = True
                i += 1
            r1 = i - 1
            if not dd:
                continue
            rejected = False
            skip_solve = False
            while True:                  # solve the run, let it grow, solve again
                for j in range(r0, r1 + 1):
                    dirty[j] = False
                if not skip_solve:
                    _solve_run(q, q0, Dq, W, pd, par, sgn, r0, r1, lo, di, up, rr)
                    nsolve += 1
                bad = False
                if not skip_solve:
                    for j in range(r0, r1 + 1):
                        if (q0[j] - q[j]) * sgn[j] < 0.0:
                            bad = True
                if bad:
                    # nodes that would move against their friction force stick; the
                    # remaining pieces are solved again in the next sweep
                    for j in range(r0, r1 + 1):
                        if (q0[j] - q[j]) * sgn[j] < 0.0:
                            A[j] = False
                        else:
                            dirty[j] = True
                        q[j] = q0[j]
                    rejected = True
                    break
                if not skip_solve:
                    sw, sv, de = _run_energy(q, q0, Dq, W, pd, par, r0, r1)
                    Wsl += sw; Wjv += sv; dEs += de
                skip_solve = False
                # neighbours of the run may now exceed p_cr: they join
                grown = False
                j = r0 - 1
                if j >= 0 and not A[j]:
                    preq = _preq(q, j, W, Dq, k, sig, ks, b)
                    if abs(preq) > pcr[j] + tiny:
                        A[j] = True; S[j] = True
                        sgn[j] = 1.0 if preq > 0.0 else -1.0
                        grown = True
                        r0 = j
                        while r0 > 0 and A[r0 - 1]:
                            r0 -= 1
                j = r1 + 1
                if j < n and not A[j]:
                    preq = _preq(q, j, W, Dq, k, sig, ks, b)
                    if abs(preq) > pcr[j] + tiny:
                        sj = 1.0 if preq > 0.0 else -1.0
                        same = not grown
                        for jj in range(r0, r1 + 1):
                            if sgn[jj] != sj:
                                same = False
                        if same:
                            # growth in one sliding direction: continue the elimination
                            # of the committed solve (Thomas arrays still hold it)
                            r1n = _grow_right(q, q0, Dq, W, pcr, pd, A, S, sgn, r0, r1,
                                              j, sj, lo, di, up, rr, k, sig, ks, b, tiny)
                            if r1n > r1:
                                sw, sv, de = _run_energy(q, q0, Dq, W, pd, par, r0, r1n)
                                Wsl += sw; Wjv += sv; dEs += de
                                nsolve += 1
                                r1 = r1n
                                skip_solve = True
                                if nsolve > maxit:
                                    break
                                continue
                        A[j] = True; S[j] = True
                        sgn[j] = sj
                        grown = True
                        r1 = j
                        while r1 < n - 1 and A[r1 + 1]:
                            r1 += 1
                if not grown or nsolve > maxit:
                    break
            i = r0 if rejected else r1 + 1
        new = 0
        for j in range(n):
            if dirty[j]:
                new += 1
    return Wsl, Wjv, dEs, nsolve


@njit(cache=True)
def relax_explicit(q, Dq, W, pcr, pd, par, A, S, sgn, dl, ds, tol, pscale, tiny, maxit,
                   maxsub):
    """Sliding relaxation by explicit (forward Euler) steps of eq. (20) in fast time.

    The paper's method: psi, psidot frozen; on the sliding nodes b dq/ds = g - p_d
    sign(g), g = -(p_req(q)) the driving force, a node sticks while |g| <= p_d;
    until no node moves by more than the force residual tol * pscale; then nodes
    with |p_req| > p_cr join and the relaxation continues.  Per sub-step
    Pi^m - Pi^{m+1} = sum b W dl^2/ds + sum W b Dq dl - 1/2 dl^T H dl + sum W p_d |dl|.
    Returns (W_slip, W_jumpvisc, dE_string, substeps)."""
    n = q.shape[0]
    b = par[5]; k = par[4]; sig = par[1]; h = par[9]
    ks = k * sig * sig / h
    ksig = k * sig
    kW = k * W
    Wsl = 0.0; Wjv = 0.0; dEs = 0.0
    nsub = 0
    for i in range(n):
        A[i] = False
        S[i] = False
        sgn[i] = 0.0
    it = 0
    Es0 = string_energy(q, par)
    while it < maxit:
        new = detect(q, Dq, W, pcr, par, A, S, sgn, tiny)
        if new == 0:
            break
        it += 1
        while nsub < maxsub:
            res = 0.0
            for i in range(n):
                dl[i] = 0.0
                if A[i]:
                    if i == 0:
                        gp = kW[0] * q[0] + ksig * q[0] + ks * (q[0] - q[1])
                    elif i == n - 1:
                        gp = kW[i] * q[i] + ksig * q[i] + ks * (q[i] - q[i - 1])
                    else:
                        gp = kW[i] * q[i] + ks * (2.0 * q[i] - q[i - 1] - q[i + 1])
                    g = -gp - W[i] * b * Dq[i]
                    fr = W[i] * pd[i]
                    if abs(g) > fr:
                        gg = g - fr if g > 0.0 else g + fr
                        r = abs(gg) / W[i]
                        if r > res:
                            res = r
                        dl[i] = ds * gg / (b * W[i])
            if res < tol * pscale:
                break
            nsub += 1
            sw = 0.0; sv = 0.0
            for i in range(n):
                if dl[i] != 0.0:
                    sw += W[i] * pd[i] * abs(dl[i])
                    sv += b * W[i] * dl[i] * dl[i] / ds + W[i] * b * Dq[i] * dl[i]
            Wsl += sw
            Wjv += sv - 0.5 * quad_H(dl, W, par)
            for i in range(n):
                q[i] += dl[i]
    dEs = string_energy(q, par) - Es0
    return Wsl, Wjv, dEs, nsub


@njit(cache=True, inline='always')
def interp(q, xq, a, sig, h):
    """q at xq: cubic Lagrange inside the patch, the tails (5) outside."""
    n = q.shape[0]
    if xq >= a:
        return q[n - 1] * math.exp(-(xq - a) / sig)
    if xq <= -a:
        return q[0] * math.exp((xq + a) / sig)
    s = (xq + a) / h
    j = int(math.floor(s)) - 1
    if j < 0:
        j = 0
    if j > n - 4:
        j = n - 4
    t = s - j          # position relative to node j, in [0, 3]
    t0 = t; t1 = t - 1.0; t2 = t - 2.0; t3 = t - 3.0
    return (-q[j] * t1 * t2 * t3 / 6.0 + q[j + 1] * t0 * t2 * t3 / 2.0
            - q[j + 2] * t0 * t1 * t3 / 2.0 + q[j + 3] * t0 * t1 * t2 / 6.0)


@njit(cache=True, inline='always')
def interp2(q, xq, a, sig, h):
    """(q, dq/dx) at xq: cubic Lagrange inside the patch, the tails (5) outside."""
    n = q.shape[0]
    if xq >= a:
        val = q[n - 1] * math.exp(-(xq - a) / sig)
        return val, -val / sig
    if xq <= -a:
        val = q[0] * math.exp((xq + a) / sig)
        return val, val / sig
    s = (xq + a) / h
    j = int(s) - 1
    if j < 0:
        j = 0
    if j > n - 4:
        j = n - 4
    t0 = s - j; t1 = t0 - 1.0; t2 = t0 - 2.0; t3 = t0 - 3.0
    q0 = q[j]; q1 = q[j + 1]; q2 = q[j + 2]; q3 = q[j + 3]
    val = (-q0 * t1 * t2 * t3 + q3 * t0 * t1 * t2) / 6.0 \
        + (q1 * t0 * t2 * t3 - q2 * t0 * t1 * t3) / 2.0
    der = (-q0 * (t2 * t3 + t1 * t3 + t1 * t2) + q3 * (t1 * t2 + t0 * t2 + t0 * t1)) / 6.0 \
        + (q1 * (t2 * t3 + t0 * t3 + t0 * t2) - q2 * (t1 * t3 + t0 * t3 + t0 * t1)) / 2.0
    return val, der / h


@njit(cache=True)
def sl_transport(q, qn, x, par, u, c, om, dt, niter):
    """Semi-Lagrangian transport of q over one step along the exact characteristics.

    With u, c, om held at their mid-step values, a sticking material point obeys
    d(x - l)/dt = -c + q om, dq/dt = u - (x - l) om: a rigid rotation, solved exactly
    in complex form Z = (x - l) + i q: Z(t+dt) = e^{-i om dt} Z(t) + (-c + i u) dt phi,
    phi = (1 - e^{-i theta})/(i theta).  The departure point of each node follows from
    Newton steps on Re Z_arrival(x_d) = x_i - l (the last one applied to the arrival
    value to first order: one interpolation per node for niter = 1); characteristics
    from beyond an inflow edge start on the edge-value ODE (no-kink condition)."""
    n = q.shape[0]
    l = par[0]; sig = par[1]; a = par[2]; h = par[9]
    th = om * dt
    ct = math.cos(th); st = math.sin(th)
    if abs(th) < 1e-4:
        phr = 1.0 - th * th / 6.0
        phi = -th / 2.0 + th ** 3 / 24.0
    else:
        phr = st / th
        phi = -(1.0 - ct) / th
    # F = (-c + i u) dt (phr + i phi)
    Fr = dt * (-c * phr - u * phi)
    Fi = dt * (-c * phi + u * phr)
    # inflow edges: the edge value obeys the no-kink ODE dq_e/dt = Dq_e - xdot_e q'_e
    # (q'_e = -q_L/sigma at L, +q_R/sigma at R), solved exactly with frozen coefficients
    # edge speeds xdot = -c + q om at mid-step (q_e advanced by half a step)
    ih = 1.0 / h
    ict = 1.0 / ct
    xdL = -c + q[n - 1] * om
    xdR = -c + q[0] * om
    xdL = -c + (q[n - 1] + 0.5 * dt * (u + (l - a) * om + xdL * q[n - 1] / sig)) * om
    xdR = -c + (q[0] + 0.5 * dt * (u + (l + a) * om - xdR * q[0] / sig)) * om
    for i in range(n):
        Xi = x[i] - l
        xdp = x[i] + (c - q[i] * om) * dt
        # Newton on X_arrival(x_d) = X_i (niter - 1 full iterations) ...
        for it in range(niter - 1):
            qd, qp = interp2(q, xdp, a, sig, h)
            Xd = xdp - l
            xdp -= (ct * Xd + st * qd + Fr - Xi) / (ct + st * qp)
        # ... and a last one whose result is applied to q by first-order Taylor
        if xdp > -a and xdp < a:
            # cubic Lagrange, inlined (same formulas as interp2)
            sx = (xdp + a) * ih
            j = int(sx) - 1
            if j < 0:
                j = 0
            if j > n - 4:
                j = n - 4
            t0 = sx - j; t1 = t0 - 1.0; t2 = t0 - 2.0; t3 = t0 - 3.0
            c0 = q[j]; c1 = q[j + 1]; c2 = q[j + 2]; c3 = q[j + 3]
            t01 = t0 * t1; t23 = t2 * t3
            qd = (c3 * t01 * t2 - c0 * t1 * t23) * SIXTH \
                + (c1 * t0 * t23 - c2 * t01 * t3) * 0.5
            qp = ((c3 * (t1 * t2 + t0 * t2 + t01) - c0 * (t23 + t1 * t3 + t1 * t2)) * SIXTH
                  + (c1 * (t23 + t0 * t3 + t0 * t2) - c2 * (t1 * t3 + t0 * t3 + t01))
                  * 0.5) * ih
        else:
            qd, qp = interp2(q, xdp, a, sig, h)
        Xd = xdp - l
        eps = st * qp * ict          # 1/(ct + st qp) = ict (1 - eps + eps^2 - ...)
        dlt = -(ct * Xd + st * qd + Fr - Xi) * ict * (1.0 - eps + eps * eps)
        qarr = -st * Xd + ct * qd + Fi + (ct * qp - st) * dlt
        xdp += dlt
        if xdp > a and xdL < 0.0:
            # entered through L during the step: time spent before entry, then the edge
            # value at entry, then the characteristic from (a, q_e) to the node
            tau = dt if i == n - 1 else min(dt, (xdp - a) / (-xdL))
            qn[i] = _edge_then_char(q[n - 1], xdL / sig, u + (l - a) * om, tau, dt,
                                    a - l, om, c, u)
        elif xdp < -a and xdR > 0.0:
            tau = dt if i == 0 else min(dt, (-a - xdp) / xdR)
            qn[i] = _edge_then_char(q[0], -xdR / sig, u + (l + a) * om, tau, dt,
                                    -a - l, om, c, u)
        else:
            qn[i] = qarr


@njit(cache=True, inline='always')
def _edge_then_char(qe0, r, De, tau, dt, Xe, om, c, u):
    """Edge ODE dq/dt = De + r q over tau, then the sticking characteristic (rigid
    rotation) from (Xe, q_e) over the rest of the step; returns q at the end."""
    rt = r * tau
    if abs(rt) < 0.02:
        # series (truncation < 1e-13 relative)
        em1 = rt * (1.0 + rt * (0.5 + rt * (SIXTH + rt * (1.0 / 24.0 + rt * (1.0 / 120.0
                                                                            + rt / 720.0)))))
        g = tau * (1.0 + rt * (0.5 + rt * (SIXTH + rt * (1.0 / 24.0 + rt * (1.0 / 120.0
                                                                            + rt / 720.0)))))
        ert = 1.0 + em1
    else:
        g = math.expm1(rt) / r
        ert = math.exp(rt)
    qe = qe0 * ert + De * g
    s = dt - tau
    if s <= 0.0:
        return qe
    th = om * s
    if abs(th) < 0.02:
        t2 = th * th
        ct = 1.0 - t2 * (0.5 - t2 * (1.0 / 24.0 - t2 / 720.0))
        st = th * (1.0 - t2 * (SIXTH - t2 * (1.0 / 120.0 - t2 / 5040.0)))
    else:
        ct = math.cos(th); st = math.sin(th)
    if abs(th) < 1e-4:
        phr = 1.0 - th * th / 6.0
        phi = -th / 2.0 + th ** 3 / 24.0
    else:
        phr = st / th
        phi = -(1.0 - ct) / th
    Fi = s * (-c * phi + u * phr)
    return -st * Xe + ct * qe + Fi


@njit(cache=True)
def fill_outputs(out, psi, om, omdot, q, Fy, Mz, P_tow, P_visc, P_edge, P_slip, P_str,
                 slide_frac, E, v, w, wdot, par):
    n = q.shape[0]
    m = par[7]; lc = par[8]
    sp = math.sin(psi); cp = math.cos(psi)
    qa = 0.0
    for i in range(n):
        aq = abs(q[i])
        if aq > qa:
            qa = aq
    # force of the hitch on the towed structure, ground frame (X towing direction)
    FAX = m * (lc * omdot * sp + lc * om * om * cp) + Fy * sp
    FAY = m * (wdot - lc * omdot * cp + lc * om * om * sp) - Fy * cp
    out[0] = psi; out[1] = om; out[2] = q[n - 1]; out[3] = q[0]
    out[4] = Fy; out[5] = Mz; out[6] = FAX; out[7] = FAY; out[8] = slide_frac
    out[9] = P_tow; out[10] = P_visc; out[11] = P_slip; out[12] = P_edge
    out[13] = P_str; out[14] = E; out[15] = qa; out[16] = omdot


@njit(cache=True)
def _jump_and_outputs(y, acc, out, v, w, wdot, dt, x, W, pcr, pd, par, sliding, explicit,
                      tol, pscale, ds, maxsub, order, qt, Dq, xd, d, S, sgn, q0, dl, lo,
                      di, up, rr, maxit, cache, bw):
    """Sliding relaxation after a step (if enabled), then the per-step outputs.
    bw: boolean work array of length 2n."""
    n = y.shape[0] - 2
    q = y[2:]
    Wsl = 0.0; Wjv = 0.0; dEs = 0.0; nsub = 0
    if sliding:
        Aw = bw[:n]
        Dw = bw[n:]
        sp = math.sin(y[0]); cp = math.cos(y[0])
        u = v * sp - w * cp
        for j in range(n):
            Dq[j] = u + (par[0] - x[j]) * y[1]     # sticking material derivative
        if explicit:
            Wsl, Wjv, dEs, nsub = relax_explicit(q, Dq, W, pcr, pd, par, Aw, S, sgn, dl, ds,
                                                 tol, pscale, 1e-9 * pscale, maxit, maxsub)
        else:
            Wsl, Wjv, dEs, nsub = relax_direct(q, Dq, W, pcr, pd, par, Aw, S, sgn, q0, Dw, lo,
                                               di, up, rr, 1e-9 * pscale, maxit)
        acc[1] += Wjv; acc[2] += Wsl; acc[4] += dEs
    jumped = False
    if sliding:
        for j in range(n):
            if S[j]:
                jumped = True
                break
    if cache[0] == 2.0 and not jumped:
        # unchanged state: the values the step computed at its end
        omdot = cache[4]; Fy = cache[5]; Mz = cache[6]; Pt = cache[7]; Pv = cache[8]
        Pe = cache[9]
    else:
        omdot, Fy, Mz, Pt, Pv, Pe = moment(y[0], y[1], q, v, w, wdot, x, W, par, order)
    # cache for the next step (fast scheme): right-hand side at the state after the step
    cache[0] = 1.0; cache[1] = v; cache[2] = w; cache[3] = wdot
    cache[4] = omdot; cache[5] = Fy; cache[6] = Mz; cache[7] = Pt; cache[8] = Pv
    cache[9] = Pe
    sf = 0.0
    if sliding:
        for j in range(n):
            if S[j]:
                sf += W[j]
        sf /= 2.0 * par[2]
    fill_outputs(out, y[0], y[1], omdot, q, Fy, Mz, Pt, Pv + Wjv / dt, Pe, Wsl / dt,
                 dEs / dt, sf, stored_energy(y[1], q, W, par), v, w, wdot, par)
    return nsub


@njit(cache=True)
def step_reference(y, acc, out, v, w, wdot, dt, x, W, pcr, pd, par, sliding,
                   tol, pscale, ds, maxsub, rk_a, rk_b, y0, yk, f, ak, fa,
                   qt, Dq, xd, d, S, sgn, q0, dl, lo, di, up, rr, maxit, cache, bw):
    """One step of the reference scheme (section 4 of the paper).

    Explicit Runge-Kutta in Shu-Osher form u_{s+1} = rk_a[s] u_0 + rk_b[s] (u_s +
    dt f(u_s)) (SSP-RK3 by default) of the method of lines with 2nd-order upwind
    differences; the energy accumulators are integrated as extra ODE components; then
    the explicit sliding relaxation.  Returns the number of relaxation sub-steps."""
    n = y.shape[0] - 2
    cache[0] = 0.0
    for j in range(n + 2):
        y0[j] = y[j]
        yk[j] = y[j]
    for j in range(3):
        ak[j] = 0.0
    for s in range(rk_a.shape[0]):
        omdot, Fy, Mz, Pt, Pv, Pe = rhs(yk[0], yk[1], yk[2:], v, w, wdot, x, W, par, 2,
                                        qt, Dq, xd, d)
        f[0] = yk[1]; f[1] = omdot
        for j in range(n):
            f[j + 2] = qt[j]
        fa[0] = Pt; fa[1] = Pv; fa[2] = Pe
        for j in range(n + 2):
            yk[j] = rk_a[s] * y0[j] + rk_b[s] * (yk[j] + dt * f[j])
        for j in range(3):
            ak[j] = rk_b[s] * (ak[j] + dt * fa[j])
    for j in range(n + 2):
        y[j] = yk[j]
    acc[0] += ak[0]; acc[1] += ak[1]; acc[3] += ak[2]
    return _jump_and_outputs(y, acc, out, v, w, wdot, dt, x, W, pcr, pd, par, sliding,
                             True, tol, pscale, ds, maxsub, 2, qt, Dq, xd, d, S, sgn, q0,
                             dl, lo, di, up, rr, maxit, cache, bw)


@njit(cache=True)
def step_fast(y, acc, out, v, w, wdot, dt, x, W, pcr, pd, par, sliding, cf, qn,
              qt, Dq, xd, d, S, sgn, q0, dl, lo, di, up, rr, maxit, niter, passes, cache,
              bw):
    """One step of the fast scheme: semi-Lagrangian transport of q along the exact
    (mid-step frozen) characteristics, a predictor-corrector (Hermite) step of the
    rigid-body ODE (coefficients cf), trapezoidal energy accumulators, then the direct
    (tridiagonal) sliding relaxation.  Returns the number of relaxation solves."""
    n = y.shape[0] - 2
    psi = y[0]; om = y[1]
    q = y[2:]
    if cache[0] == 1.0 and cache[1] == v and cache[2] == w and cache[3] == wdot:
        a0 = cache[4]; Pt0 = cache[7]; Pv0 = cache[8]; Pe0 = cache[9]
    else:
        a0, Fy, Mz, Pt0, Pv0, Pe0 = moment(psi, om, q, v, w, wdot, x, W, par, 4)
    # predictor (Taylor) and mid-step values
    psip = psi + dt * om + cf[0] * dt * dt * a0
    omp = om + dt * a0
    psim = psi + 0.5 * dt * om + cf[1] * dt * dt * a0
    omm = om + 0.5 * dt * a0
    a1 = a0
    for ps in range(passes):
        sp = math.sin(psim); cp = math.cos(psim)
        sl_transport(q, qn, x, par, v * sp - w * cp, v * cp + w * sp, omm, dt, niter)
        a1, Fy, Mz, Pt, Pv, Pe = moment(psip, omp, qn, v, w, wdot, x, W, par, 4)
        # corrector (Hermite quadrature for psi, trapezoid for psidot)
        omp = om + 0.5 * dt * (a0 + a1)
        psip = psi + dt * om + dt * dt * (cf[2] * a0 + cf[3] * a1)
        psim = psi + 0.5 * dt * om + dt * dt * (a0 / 8.0 + (a1 - a0) / 48.0)
        omm = om + 0.5 * dt * a0 + dt * (a1 - a0) / 8.0
    y[0] = psip; y[1] = omp
    for j in range(n):
        q[j] = qn[j]
    a2, Fy, Mz, Pt1, Pv1, Pe1 = moment(y[0], y[1], q, v, w, wdot, x, W, par, 4)
    cache[0] = 2.0
    cache[4] = a2; cache[5] = Fy; cache[6] = Mz; cache[7] = Pt1; cache[8] = Pv1
    cache[9] = Pe1
    acc[0] += 0.5 * dt * (Pt0 + Pt1)
    acc[1] += 0.5 * dt * (Pv0 + Pv1)
    acc[3] += 0.5 * dt * (Pe0 + Pe1)
    return _jump_and_outputs(y, acc, out, v, w, wdot, dt, x, W, pcr, pd, par, sliding,
                             False, 0.0, 1.0, 0.0, 0, 4, qt, Dq, xd, d, S, sgn, q0, dl, lo,
                             di, up, rr, maxit, cache, bw)


@njit(cache=True)
def run_reference(nsteps, every, rec, y, acc, out, v, w, wdot, dt, x, W, pcr, pd, par,
                  sliding, tol, pscale, ds, maxsub, rk_a, rk_b, y0, yk, f, ak, fa,
                  qt, Dq, xd, d, S, sgn, q0, dl, lo, di, up, rr, maxit, cache, bw):
    """nsteps reference steps with constant inputs; every k-th output row into rec.
    Stops early (returning the steps done, negated) on a non-finite state."""
    nsub = 0
    r = 0
    for s in range(nsteps):
        nsub += step_reference(y, acc, out, v, w, wdot, dt, x, W, pcr, pd, par, sliding,
                               tol, pscale, ds, maxsub, rk_a, rk_b, y0, yk, f, ak, fa,
                               qt, Dq, xd, d, S, sgn, q0, dl, lo, di, up, rr, maxit,
                               cache, bw)
        if not (math.isfinite(y[0]) and math.isfinite(y[1]) and math.isfinite(out[14])):
            return -(s + 1), nsub
        if (s + 1) % every == 0:
            for j in range(NOUT):
                rec[r, j] = out[j]
            r += 1
    return nsteps, nsub


@njit(cache=True)
def run_fast(nsteps, every, rec, y, acc, out, v, w, wdot, dt, x, W, pcr, pd, par, sliding,
             cf, qn, qt, Dq, xd, d, S, sgn, q0, dl, lo, di, up, rr, maxit, niter, passes,
             cache, bw):
    """nsteps fast steps with constant inputs; every k-th output row into rec."""
    nrel = 0
    r = 0
    for s in range(nsteps):
        nrel += step_fast(y, acc, out, v, w, wdot, dt, x, W, pcr, pd, par, sliding, cf, qn,
                          qt, Dq, xd, d, S, sgn, q0, dl, lo, di, up, rr, maxit, niter,
                          passes, cache, bw)
        if not (math.isfinite(y[0]) and math.isfinite(y[1]) and math.isfinite(out[14])):
            return -(s + 1), nrel
        if (s + 1) % every == 0:
            for j in range(NOUT):
                rec[r, j] = out[j]
            r += 1
    return nsteps, nrel
