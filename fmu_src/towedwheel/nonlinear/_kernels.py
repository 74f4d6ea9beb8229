"""Numba-compiled hot loops of the reference scheme (private).

The fast scheme runs in the compiled C core (fmu_src/native, twcore.h); these kernels are
the paper's method kept as the independent oracle, and numba is imported only when the
reference scheme is used.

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

from numba import njit

NOUT = 17  # length of the per-step output vector (model.OUTPUT_NAMES)


@njit(cache=True)
def rhs(psi, om, q, v, w, wdot, vdot, x, W, par, order, qt, Dq, xd, d):
    """Semi-discrete right-hand side of eqs. (1)-(3) with the tails (5).

    Fills qt (dq/dt at the nodes, eq. (2) with upwinding by the sign of xdot, eq. (3)),
    Dq (material derivative of sticking points), xd (xdot), d (upwind dq/dx).
    Returns (psiddot, F_y, M_z, P_tow, P_visc, P_edge).  (v, w): hitch velocity, (vdot,
    wdot): its acceleration, ground frame X, Y.
    """
    n = q.shape[0]
    l = par[0]; sig = par[1]; k = par[4]; b = par[5]; h = par[9]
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
    Fp = 0.0; Mp = 0.0; Mzp = 0.0; Pv = 0.0
    for i in range(n):
        f = k * q[i] + b * Dq[i]
        Fp += W[i] * f
        Mp += W[i] * (l - x[i]) * f
        Mzp += W[i] * x[i] * f
        Pv += W[i] * b * Dq[i] * Dq[i]
    return _assemble(Fp, Mp, Mzp, Pv, q[0], q[n - 1], xd[0], xd[n - 1], d[0], d[n - 1],
                     Dq[0], Dq[n - 1], u, om, cp, sp, wdot, vdot, par)


@njit(cache=True, inline='always')
def _assemble(Fp, Mp, Mzp, Pv, q0, qN, xd0, xdN, d0, dN, Dq0, DqN, u, om, cp, sp, wdot,
              vdot, par):
    """The patch sums plus the tails (5): psiddot (eq. (1)), F_y, M_z and the powers of
    the energy balance, from the edge values; shared by rhs() and moment()."""
    l = par[0]; sig = par[1]; a = par[2]; J = par[3]; k = par[4]; b = par[5]
    bt = par[6]; m = par[7]; lc = par[8]
    # tail velocities: material derivative of the imposed exponential tails (5)
    wR = Dq0 - xd0 * (d0 - q0 / sig)
    wL = DqN - xdN * (dN + qN / sig)
    Fy = Fp + k * sig * (q0 + qN) + b * sig * (wR + wL)
    Mt = Mp + k * sig * ((l + a + sig) * q0 + (l - a - sig) * qN) \
        + b * sig * ((l + a + sig) * wR + (l - a - sig) * wL)
    Mz = Mzp + sig * (a + sig) * (k * (qN - q0) + b * (wL - wR))
    Mi = m * lc * (wdot * cp - vdot * sp)    # inertia moment m l_c (e_psi x a_A)
    omdot = (-bt * om - Mt + Mi) / J
    P_tow = u * Fy + Mi * om
    P_visc = bt * om * om + Pv + 0.5 * b * sig * (wR * wR + wL * wL)
    F_adv = 0.5 * k * (qN * qN * xdN - q0 * q0 * xd0) - k * om * (qN ** 3 - q0 ** 3) / 6.0
    P_edge = F_adv + k * sig * (q0 * xd0 * d0 + qN * xdN * dN) \
        + k * sig * sig * om * (q0 - qN) + b * sig * sig * om * (wR - wL) \
        + b * sig * (wR * Dq0 + wL * DqN) - 0.5 * b * sig * (wR * wR + wL * wL)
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
def moment(psi, om, q, v, w, wdot, vdot, x, W, par, order):
    """psiddot, F_y, M_z and the powers of rhs() without the field derivative (O(n)
    sums only; identical values)."""
    n = q.shape[0]
    l = par[0]; sig = par[1]; a = par[2]; k = par[4]; b = par[5]; h = par[9]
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
    return _assemble(Fp, Mp, Mzp, Pv, q0, qN, xd0, xdN, d0, dN, Dq0, DqN, u, om, cp, sp,
                     wdot, vdot, par)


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
def detect(q, Dq, W, pcr, pd, par, A, S, sgn, tiny, prev, kinetic):
    """Activate the nodes where |p_req| > p_cr, eq. (21) (sliding starts); returns their
    number.  A: moving now, S: has slid during this relaxation (1; under the kinetic rule
    its direction +-1), sgn: sign of the friction force on the tyre, sign(p_req).
    Kinetic rule: a node that slid in the step before (prev, +-1) and is pushed the same
    way keeps sliding against p_d, eq. (19) (tw_relax.c slide_limit)."""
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
        lim = pcr[i]
        if kinetic and prev[i] != 0.0 and (prev[i] > 0.0) == (preq > 0.0):
            lim = pd[i]
        if abs(preq) > lim + tiny:
            A[i] = True
            sgn[i] = 1.0 if preq > 0.0 else -1.0
            S[i] = sgn[i] if kinetic else 1.0
            new += 1
    return new


@njit(cache=True)
def relax_explicit(q, Dq, W, pcr, pd, par, A, S, sgn, dl, ds, tol, pscale, tiny, maxit,
                   maxsub, prev, kinetic):
    """Sliding relaxation by explicit (forward Euler) steps of eq. (20) in fast time.

    The paper's method: psi, psidot frozen; on the sliding nodes b dq/ds = g - p_d
    sign(g), g = -(p_req(q)) the driving force, a node sticks while |g| <= p_d;
    until no node moves by more than the force residual tol * pscale; then nodes
    with |p_req| > p_cr join and the relaxation continues.  Per sub-step
    Pi^m - Pi^{m+1} = sum b W dl^2/ds + sum W b Dq dl - 1/2 dl^T H dl + sum W p_d |dl|.
    Returns (W_slip, W_jumpvisc, dE_string, substeps, capped): capped is 1 where the
    sub-steps ran out (maxsub) before the force residual fell below tol, i.e. the
    relaxation was cut before its friction equilibrium (0 otherwise)."""
    n = q.shape[0]
    b = par[5]; k = par[4]; sig = par[1]; h = par[9]
    ks = k * sig * sig / h
    ksig = k * sig
    kW = k * W
    Wsl = 0.0; Wjv = 0.0; dEs = 0.0
    nsub = 0
    for i in range(n):
        prev[i] = S[i]       # the sliding directions of the step before (kinetic rule)
        A[i] = False
        S[i] = 0.0
        sgn[i] = 0.0
    it = 0
    capped = 0
    Es0 = string_energy(q, par)
    while it < maxit:
        new = detect(q, Dq, W, pcr, pd, par, A, S, sgn, tiny, prev, kinetic)
        if new == 0:
            break
        it += 1
        # cut at the sub-step cap unless the residual test below ends this round
        capped = 1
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
                capped = 0
                break
            nsub += 1
            sw = 0.0; sv = 0.0
            for i in range(n):
                if dl[i] != 0.0:
                    # friction work and the fast dynamics' dissipation: slip; the rolling
                    # kinematics' share of the viscous force, b Dq: viscous (tw_relax.c
                    # run_energy, docs/nonlinear_model.md)
                    sw += W[i] * pd[i] * abs(dl[i]) + b * W[i] * dl[i] * dl[i] / ds
                    sv += W[i] * b * Dq[i] * dl[i]
            Wsl += sw - 0.5 * quad_H(dl, W, par)
            Wjv += sv
            for i in range(n):
                q[i] += dl[i]
    dEs = string_energy(q, par) - Es0
    return Wsl, Wjv, dEs, nsub, capped


@njit(cache=True)
def fill_outputs(out, psi, om, omdot, q, Fy, Mz, P_tow, P_visc, P_edge, P_slip, P_str,
                 slide_frac, E, v, w, wdot, vdot, par):
    n = q.shape[0]
    m = par[7]; lc = par[8]
    sp = math.sin(psi); cp = math.cos(psi)
    qa = 0.0
    for i in range(n):
        aq = abs(q[i])
        if aq > qa:
            qa = aq
    # force of the hitch on the towed structure, ground frame: m a_G + tyre force
    FAX = m * (vdot + lc * omdot * sp + lc * om * om * cp) + Fy * sp
    FAY = m * (wdot - lc * omdot * cp + lc * om * om * sp) - Fy * cp
    out[0] = psi; out[1] = om; out[2] = q[n - 1]; out[3] = q[0]
    out[4] = Fy; out[5] = Mz; out[6] = FAX; out[7] = FAY; out[8] = slide_frac
    out[9] = P_tow; out[10] = P_visc; out[11] = P_slip; out[12] = P_edge
    out[13] = P_str; out[14] = E; out[15] = qa; out[16] = omdot


@njit(cache=True)
def _jump_and_outputs(y, acc, out, v, w, wdot, vdot, dt, x, W, pcr, pd, par, sliding,
                      explicit,
                      tol, pscale, ds, maxsub, order, qt, Dq, xd, d, S, sgn, q0, dl, lo,
                      di, up, rr, maxit, cache, bw):
    """Sliding relaxation after a step (if enabled), then the per-step outputs.
    bw: boolean work array of length 2n."""
    n = y.shape[0] - 2
    q = y[2:]
    Wsl = 0.0; Wjv = 0.0; dEs = 0.0; nsub = 0; capped = 0
    if sliding:
        Aw = bw[:n]
        sp = math.sin(y[0]); cp = math.cos(y[0])
        u = v * sp - w * cp
        for j in range(n):
            Dq[j] = u + (par[0] - x[j]) * y[1]     # sticking material derivative
        # the reference's explicit relaxation (the fast scheme's direct one is in C)
        # sliding: 1 the paper's rule, 2 the kinetic rule (q0: work for the directions)
        Wsl, Wjv, dEs, nsub, capped = relax_explicit(
            q, Dq, W, pcr, pd, par, Aw, S, sgn, dl, ds, tol, pscale, 1e-9 * pscale, maxit,
            maxsub, q0, sliding == 2)
        acc[1] += Wjv; acc[2] += Wsl; acc[4] += dEs
    jumped = False
    if sliding:
        for j in range(n):
            if S[j] != 0.0:
                jumped = True
                break
    if cache[0] == 2.0 and not jumped:
        # unchanged state: the values the step computed at its end
        omdot = cache[4]; Fy = cache[5]; Mz = cache[6]; Pt = cache[7]; Pv = cache[8]
        Pe = cache[9]
    else:
        omdot, Fy, Mz, Pt, Pv, Pe = moment(y[0], y[1], q, v, w, wdot, vdot, x, W, par, order)
    # cache for the next step (fast scheme): right-hand side at the state after the step
    cache[0] = 1.0; cache[1] = v; cache[2] = w; cache[3] = wdot; cache[10] = vdot
    cache[4] = omdot; cache[5] = Fy; cache[6] = Mz; cache[7] = Pt; cache[8] = Pv
    cache[9] = Pe
    sf = 0.0
    if sliding:
        for j in range(n):
            if S[j] != 0.0:
                sf += W[j]
        sf /= 2.0 * par[2]
    fill_outputs(out, y[0], y[1], omdot, q, Fy, Mz, Pt, Pv + Wjv / dt, Pe, Wsl / dt,
                 dEs / dt, sf, stored_energy(y[1], q, W, par), v, w, wdot, vdot, par)
    return nsub, capped


@njit(cache=True)
def step_reference(y, acc, out, v, w, wdot, vdot, dt, x, W, pcr, pd, par, sliding,
                   tol, pscale, ds, maxsub, rk_a, rk_b, y0, yk, f, ak, fa,
                   qt, Dq, xd, d, S, sgn, q0, dl, lo, di, up, rr, maxit, cache, bw):
    """One step of the reference scheme (section 4 of the paper).

    Explicit Runge-Kutta in Shu-Osher form u_{s+1} = rk_a[s] u_0 + rk_b[s] (u_s +
    dt f(u_s)) (SSP-RK3 by default) of the method of lines with 2nd-order upwind
    differences; the energy accumulators are integrated as extra ODE components; then
    the explicit sliding relaxation.  Returns the number of relaxation sub-steps and 1
    where the relaxation was cut at its sub-step cap (relax_explicit), else 0."""
    n = y.shape[0] - 2
    cache[0] = 0.0
    for j in range(n + 2):
        y0[j] = y[j]
        yk[j] = y[j]
    for j in range(3):
        ak[j] = 0.0
    for s in range(rk_a.shape[0]):
        omdot, Fy, Mz, Pt, Pv, Pe = rhs(yk[0], yk[1], yk[2:], v, w, wdot, vdot, x, W, par, 2,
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
    return _jump_and_outputs(y, acc, out, v, w, wdot, vdot, dt, x, W, pcr, pd, par, sliding,
                             True, tol, pscale, ds, maxsub, 2, qt, Dq, xd, d, S, sgn, q0,
                             dl, lo, di, up, rr, maxit, cache, bw)


@njit(cache=True)
def run_reference(nsteps, every, rec, y, acc, out, v, w, wdot, vdot, dt, x, W, pcr, pd, par,
                  sliding, tol, pscale, ds, maxsub, rk_a, rk_b, y0, yk, f, ak, fa,
                  qt, Dq, xd, d, S, sgn, q0, dl, lo, di, up, rr, maxit, cache, bw):
    """nsteps reference steps with constant inputs; every k-th output row into rec.
    Returns (steps done, relaxation sub-steps, steps whose relaxation was cut at its
    cap); stops early (the steps done negated) on a non-finite state."""
    nsub = 0
    ncap = 0
    r = 0
    for s in range(nsteps):
        ns, cut = step_reference(y, acc, out, v, w, wdot, vdot, dt, x, W, pcr, pd, par,
                                 sliding, tol, pscale, ds, maxsub, rk_a, rk_b, y0, yk, f,
                                 ak, fa, qt, Dq, xd, d, S, sgn, q0, dl, lo, di, up, rr,
                                 maxit, cache, bw)
        nsub += ns
        ncap += cut
        if not (math.isfinite(y[0]) and math.isfinite(y[1]) and math.isfinite(out[14])):
            return -(s + 1), nsub, ncap
        if (s + 1) % every == 0:
            for j in range(NOUT):
                rec[r, j] = out[j]
            r += 1
    return nsteps, nsub, ncap

