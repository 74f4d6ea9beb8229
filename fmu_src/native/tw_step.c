/* tw_step.c: the fast step of towedwheel's `fast` scheme.  The tyre forces and powers
 * of eq. (1') with the closed-form tails (5) (moment), the stored energy and the per-step
 * outputs (fill_outputs_sc), one step (fast_step: the transport of tw_transport.c, the
 * Hermite predictor-corrector of the rigid body, the energy accumulators with Simpson's
 * rule for the edge flux, then the relaxation of tw_relax.c), the splitting, the grid
 * step (tw_grid_step) and the batch run (tw_run).  Equations: fmu_src/native/README.md.
 */
#include "tw_internal.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* ---------------------------------------------------------------------------------- */
/* tyre forces, energy, outputs                                                       */

/* The tyre's edge terms of eq. (1') and of the powers at R and L: the edge values, their
 * speeds xdot = -c + q om and rolling kinematics Dq, the 4th-order one-sided edge
 * derivatives (the no-kink value at an inflow edge: then only q_e is read) and the tail
 * dampings w_R, w_L (moment_sc, moment_omdot, edge_power: the same operations). */
typedef struct { double q0, qN, xd0, xdN, Dq0, DqN, d0, dN, wR, wL; } tw_edges;

static inline tw_edges edge_terms(const double *par, int n, double u, double cc, double om,
                                  const double *q)
{
    tw_edges e;
    double l = par[TW_L], sig = par[TW_SIG], a = par[TW_A], h = par[TW_H];
    e.q0 = q[0]; e.qN = q[n - 1];
    e.xd0 = -cc + e.q0 * om; e.xdN = -cc + e.qN * om;
    e.Dq0 = u + (l + a) * om; e.DqN = u + (l - a) * om;
    if (e.xd0 > 0.0)
        e.d0 = q[0] / sig;
    else
        e.d0 = (-25.0 * q[0] + 48.0 * q[1] - 36.0 * q[2] + 16.0 * q[3] - 3.0 * q[4]) / (12.0 * h);
    if (e.xdN < 0.0)
        e.dN = -q[n - 1] / sig;
    else
        e.dN = (25.0 * q[n - 1] - 48.0 * q[n - 2] + 36.0 * q[n - 3] - 16.0 * q[n - 4]
              + 3.0 * q[n - 5]) / (12.0 * h);
    e.wR = e.Dq0 - e.xd0 * (e.d0 - e.q0 / sig);
    e.wL = e.DqN - e.xdN * (e.dN + e.qN / sig);
    return e;
}

/* The slope at an outflow edge that the transport has: the derivative, at the edge node,
 * of the cubic through the four nodes next to it, which tw_transport.c interpolates
 * there (at an inflow edge the no-kink value of edge_terms, which the edge-value ODE
 * uses).  The tails' energy k sigma q_e^2 / 2 is part of E and changes at the rate
 * k sigma q_e dq_e/dt, dq_e/dt = Dq_e - xdot_e q'_e of the transport, so P_edge's tail
 * term takes this q'_e.  The edge_terms' 4th-order slope (the forces' tail velocity) is
 * the more accurate one on a smooth profile, but the relaxation leaves a kink at an edge
 * node every step (p_cr = 0 there: the edge node always slides) and the two differ by
 * the kink: with it, P_edge missed 8 % of the towing work at a small amplitude at any
 * mesh and step (docs/nonlinear_model.md section 6, "The edge flux's slope"). */
static inline void transport_slopes(int n, double h, const double *q, const tw_edges *e,
                                    double *s0, double *sN)
{
    *s0 = e->xd0 > 0.0 ? e->d0
        : (-11.0 * q[0] + 18.0 * q[1] - 9.0 * q[2] + 2.0 * q[3]) / (6.0 * h);
    *sN = e->xdN < 0.0 ? e->dN
        : (11.0 * q[n - 1] - 18.0 * q[n - 2] + 9.0 * q[n - 3] - 2.0 * q[n - 4]) / (6.0 * h);
}

/* The transport's slope at an outflow edge within a step, for Simpson's nodes of W_edge
 * (mid-step and end): the edge node's value tau into the step is the cubic of the step's
 * START nodes qs at the foot of its characteristic, t = |xdot| tau / h cells inside the
 * patch, on the transport's stencil there (tw_transport.c transport_node: nodes j..j+3,
 * j = (int)t - 1 clamped to [0, n - 4], mirrored at L), carried by the rigid rotation th
 * (the psi increment) of a sticking point ((ct g - st)/(ct + st g), g the cubic's slope).
 * So the tails' energy k sigma q_e^2/2 changes at the rate with that slope, not with the
 * slope of the cubic through the transported nodes: after a relaxation the edge node sits
 * at a kink, the two differ at O(1) there, and with the transported nodes' slope the
 * balance missed 4 % of the towing work at M at a small amplitude (only the edges
 * sliding), converging only at first order in dt (docs/nonlinear_model.md section 6,
 * "The slope within the step").  At tau = 0 this is transport_slopes'; on a smooth
 * profile the two differ by O(h^3).  At an inflow edge the no-kink value, as
 * transport_slopes. */
/* the slope per cell of the transport's cubic at t cells inside the patch from R (dir =
 * +1) or L (dir = -1), in the direction of x (a NaN t: the edge cell, no conversion) */
static inline double foot_slope(int n, const double *qs, int dir, double t)
{
    int j = t >= 1.0 ? (int)(t < n - 3 ? t : n - 3) - 1 : 0;
    if (dir > 0)
        return cubic4_der(qs[j], qs[j + 1], qs[j + 2], qs[j + 3], t - j);
    return -cubic4_der(qs[n - 1 - j], qs[n - 2 - j], qs[n - 3 - j], qs[n - 4 - j], t - j);
}

static inline void foot_slopes(int n, double h, const double *qs, const tw_edges *e,
                               double tau, double th, double *s0, double *sN)
{
    double ct, st, g;
    angle_sincos(th, &st, &ct);   /* th is a step's psi increment: the series, not libm */
    if (e->xd0 > 0.0) {
        *s0 = e->d0;
    } else {
        g = foot_slope(n, qs, 1, -e->xd0 * tau / h) / h;
        *s0 = (ct * g - st) / (ct + st * g);
    }
    if (e->xdN < 0.0) {
        *sN = e->dN;
    } else {
        g = foot_slope(n, qs, -1, e->xdN * tau / h) / h;
        *sN = (ct * g - st) / (ct + st * g);
    }
}

static inline double edge_flux_s(const double *par, double om, const tw_edges *e,
                                 double s0, double sN);

/* the edge energy flux P_edge of the edge terms at the rate om (q: the nodes the edge
 * terms were taken from, for the transport's slopes) */
static inline double edge_flux(const double *par, int n, double om, const tw_edges *e,
                               const double *q)
{
    double s0, sN;
    transport_slopes(n, par[TW_H], q, e, &s0, &sN);
    return edge_flux_s(par, om, e, s0, sN);
}

static inline double edge_flux_s(const double *par, double om, const tw_edges *e,
                                 double s0, double sN)
{
    double sig = par[TW_SIG], k = par[TW_K], b = par[TW_B];
    double q0 = e->q0, qN = e->qN, xd0 = e->xd0, xdN = e->xdN, wR = e->wR, wL = e->wL;
    double F_adv = 0.5 * k * (qN * qN * xdN - q0 * q0 * xd0)
        - k * om * (qN * qN * qN - q0 * q0 * q0) / 6.0;
    return F_adv + k * sig * (q0 * xd0 * s0 + qN * xdN * sN)
        + k * sig * sig * om * (q0 - qN) + b * sig * sig * om * (wR - wL)
        + b * sig * (wR * e->Dq0 + wL * e->DqN) - 0.5 * b * sig * (wR * wR + wL * wL);
}

/* the inertia moment of the accelerated hitch about A: m l_c (e_psi x a_A), e_psi the
 * caster axis (docs/planar_hitch.md); sp, cp the sine and cosine of psi */
static inline double hitch_inertia(const double *par, double sp, double cp, double a_hitch_x,
                                   double a_hitch_y)
{
    return par[TW_M] * par[TW_LC] * (a_hitch_y * cp - a_hitch_x * sp);
}

/* psiddot (eq. (1')) of the patch moments, the edge terms and the inertia moment Mi */
static inline double omdot_of(const tw_core *c, double om, const tw_qstat *qs, double Dm,
                              double Mi, const tw_edges *e)
{
    const double *par = c->par;
    double l = par[TW_L], sig = par[TW_SIG], a = par[TW_A], J = par[TW_J], k = par[TW_K];
    double b = par[TW_B], bt = par[TW_BT];
    double mw0 = c->mw0, db = l - c->xb, mwv = c->mwv;
    double Mp = k * (l * qs->S0 - qs->S1) + b * (mw0 * db * Dm + mwv * om);
    double Mt = Mp + k * sig * ((l + a + sig) * e->q0 + (l - a - sig) * e->qN)
        + b * sig * ((l + a + sig) * e->wR + (l - a - sig) * e->wL);
    return (-bt * om - Mt + Mi) / J;
}

/* psiddot (eq. (1')), F_y, M_z and the powers, with the closed-form tails (5) and the
 * 4th-order one-sided edge derivatives (no-kink value at an inflow edge).  The patch
 * integrals are linear in q (the moments S0, S1 of tw_qstat) and in Dq = u + (l - x)
 * psidot (the moments of the weights, fixed by the mesh), so no loop over the mesh. */
/* ep: the edge terms of this state if the caller has them (the step's end), else NULL */
TW_HOT static tw_rhs moment_sc_e(const tw_core *c, double sp, double cp, double om,
                                 const double *q, const tw_qstat *qs, double v_hitch_x,
                                 double v_hitch_y, double a_hitch_x, double a_hitch_y,
                                 const tw_edges *ep)
{
    tw_rhs r;
    const double *par = c->par;
    int n = c->n;
    double l = par[TW_L], sig = par[TW_SIG], a = par[TW_A], k = par[TW_K];
    double b = par[TW_B], bt = par[TW_BT];
    double u = v_hitch_x * sp - v_hitch_y * cp, cc = v_hitch_x * cp + v_hitch_y * sp;
    double Mi = hitch_inertia(par, sp, cp, a_hitch_x, a_hitch_y);
    double mw0 = c->mw0, xb = c->xb, db = l - xb, mwv = c->mwv;
    /* sum W Dq = mw0 (u + db om); sum W (l-x) Dq, sum W x Dq; sum W Dq^2 (>= 0) */
    double Dm = u + db * om;
    double Fp = k * qs->S0 + b * mw0 * Dm;
    double Mzp = k * qs->S1 + b * (mw0 * xb * Dm - mwv * om);
    double Pv = b * (mw0 * Dm * Dm + mwv * om * om);
    double Fy, Mz;
    tw_edges e = ep ? *ep : edge_terms(par, n, u, cc, om, q);
    Fy = Fp + k * sig * (e.q0 + e.qN) + b * sig * (e.wR + e.wL);
    Mz = Mzp + sig * (a + sig) * (k * (e.qN - e.q0) + b * (e.wL - e.wR));
    r.omdot = omdot_of(c, om, qs, Dm, Mi, &e);
    r.Fy = Fy;
    r.Mz = Mz;
    r.Pt = u * Fy + Mi * om;
    r.Pv = bt * om * om + Pv + 0.5 * b * sig * (e.wR * e.wR + e.wL * e.wL);
    r.Pe = edge_flux(par, n, om, &e, q);
    return r;
}

TW_HOT static tw_rhs moment_sc(const tw_core *c, double sp, double cp, double om, const double *q,
                        const tw_qstat *qs, double v_hitch_x, double v_hitch_y,
                        double a_hitch_x, double a_hitch_y)
{
    return moment_sc_e(c, sp, cp, om, q, qs, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y,
                       NULL);
}

/* psiddot alone (moment_sc's, the same operations): the predictor-corrector's a1 */
TW_HOT static double moment_omdot(const tw_core *c, double sp, double cp, double om,
                                  const double *q, const tw_qstat *qs, double v_hitch_x,
                                  double v_hitch_y, double a_hitch_x, double a_hitch_y)
{
    const double *par = c->par;
    double l = par[TW_L];
    double u = v_hitch_x * sp - v_hitch_y * cp, cc = v_hitch_x * cp + v_hitch_y * sp;
    double Mi = hitch_inertia(par, sp, cp, a_hitch_x, a_hitch_y);
    double Dm = u + (l - c->xb) * om;
    tw_edges e = edge_terms(par, c->n, u, cc, om, q);
    return omdot_of(c, om, qs, Dm, Mi, &e);
}

/* moment at psi (sin and cos of psi here; the step passes those it has, moment_sc) */
static tw_rhs moment(const tw_core *c, double psi, double om, const double *q,
                     const tw_qstat *qs, double v_hitch_x, double v_hitch_y,
                     double a_hitch_x, double a_hitch_y)
{
    return moment_sc(c, sin(psi), cos(psi), om, q, qs, v_hitch_x, v_hitch_y, a_hitch_x,
                     a_hitch_y);
}

double tw_stored_energy(const tw_core *c)
{
    const double *y = c->st + TW_ST_Y;
    tw_qstat qs = q_stats(c, y + 2);
    return stored_energy_s(c, y[1], y + 2, &qs);
}

static void fill_outputs_sc(double *out, const double *par, int n, double psi, double sp,
                            double cp, double om, double omdot, const double *q, double qa,
                            tw_rhs r, double P_visc, double P_slip, double P_str,
                            double slide_frac, double E, double a_hitch_x, double a_hitch_y)
{
    double m = par[TW_M], lc = par[TW_LC];
    /* force of the hitch on the towed structure, ground frame: m a_G + tyre force */
    out[0] = psi; out[1] = om; out[2] = q[n - 1]; out[3] = q[0];
    out[4] = r.Fy; out[5] = r.Mz;
    out[6] = m * (a_hitch_x + lc * omdot * sp + lc * om * om * cp) + r.Fy * sp;
    out[7] = m * (a_hitch_y - lc * omdot * cp + lc * om * om * sp) - r.Fy * cp;
    out[8] = slide_frac;
    out[9] = r.Pt; out[10] = P_visc; out[11] = P_slip; out[12] = r.Pe;
    out[13] = P_str; out[14] = E; out[15] = qa; out[16] = omdot;
}

/* the tyre forces and the outputs at psi, for the units that start a state (twcore.c
 * tw_core_start; the step passes the sin and cos of psi it has, moment_sc and
 * fill_outputs_sc) */
tw_rhs twi_moment(const tw_core *c, double psi, double om, const double *q,
                  const tw_qstat *qs, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                  double a_hitch_y)
{
    return moment(c, psi, om, q, qs, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
}

void twi_fill_outputs(double *out, const double *par, int n, double psi, double om,
                      double omdot, const double *q, double qa, tw_rhs r, double P_visc,
                      double P_slip, double P_str, double slide_frac, double E,
                      double a_hitch_x, double a_hitch_y)
{
    fill_outputs_sc(out, par, n, psi, sin(psi), cos(psi), om, omdot, q, qa, r, P_visc,
                    P_slip, P_str, slide_frac, E, a_hitch_x, a_hitch_y);
}

/* the rolling kinematics Dq = u + (l - x) psidot of the relaxation (vectorised) */
TW_HOT static void fill_dq(int n, double *restrict Dq, const double *restrict x, double u,
                           double l, double om)
{
    int j;
    for (j = 0; j < n; j++) Dq[j] = u + (l - x[j]) * om;
}

/* The patch moments after a jump (q_stats' sums) and the sum of W over the sliding
 * nodes, in one pass (a hot loop: built as the others, TW_HOT).  The relaxation leaves S
 * in {0, 1, -1}, so sum W |S| is the sum of W over the sliding nodes with no branch on S
 * (the select S != 0 ? W : 0 was compiled to one, mispredicted at every end of a run). */
TW_HOT static double jump_moments(int n, const double *restrict W, const double *restrict x,
                                  const double *restrict q, const double *restrict S,
                                  tw_qstat *qs)
{
    double sf = 0.0;
    *qs = q_stats_of(n, W, x, q, S, &sf);
    return sf;
}

/* Sliding relaxation after a step (if enabled), then the per-step outputs. */
static int jump_and_outputs(tw_core *c, double v_hitch_x, double v_hitch_y,
                            double a_hitch_x, double a_hitch_y,
                            double dt, tw_qstat qs, double sp, double cp, int part)
{
    int n = c->n, j, nsub = 0, jumped = 0;
    double *y = c->st + TW_ST_Y, *q = y + 2, *S = y + 2 + n, *acc = c->st + TW_ST_ACC;
    double Wsl = 0.0, Wjv = 0.0, dEs = 0.0, sf = 0.0;
    double *cache = c->cache;
    tw_rhs r;
    if (c->sliding && part != 2) {
        relax_ws ws;
        double u = v_hitch_x * sp - v_hitch_y * cp;
        fill_dq(n, c->Dq, c->x, u, c->par[TW_L], y[1]);
        ws.prev = c->kinetic ? c->prev : NULL;   /* filled by detect */
        ws.n = n; ws.q = q; ws.Dq = c->Dq; ws.W = c->W; ws.iW = c->iW; ws.pcr = c->pcr; ws.pd = c->pd;
        ws.par = c->par; ws.A = c->A; ws.dirty = c->dirty; ws.nrej = c->nrej; ws.S = S; ws.sgn = c->sgn;
        ws.q0 = c->q0; ws.di = c->di; ws.rr = c->rr;
        ws.ip0 = c->ip0; ws.ipI = c->ipI; ws.dgL = c->dgL; ws.ks = c->ks; ws.capped = 0;
        nsub = twi_relax_direct(&ws, 1e-9 * c->pscale, c->maxit, c->prev, &Wsl, &Wjv, &dEs);
        c->ncap += ws.capped;
        acc[2] += Wsl;
        if (c->books) { acc[1] += Wjv; acc[4] += dEs; }
        /* a node slid (a flag S set) exactly when a run was solved: the flags are
         * cleared at the start and set only on activation, which solves its run */
        jumped = nsub > 0;
    }
    if (cache[0] == 2.0 && !jumped) {
        /* unchanged state: the values the step computed at its end */
        r.omdot = cache[4]; r.Fy = cache[5]; r.Mz = cache[6]; r.Pt = cache[7];
        r.Pv = cache[8]; r.Pe = cache[9];
    } else {
        if (jumped) {
            sf = jump_moments(n, c->W, c->x, q, S, &qs);
            sf /= 2.0 * c->par[TW_A];
        }
        r = moment_sc(c, sp, cp, y[1], q, &qs, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
    }
    /* cache for the next step: right-hand side at the state after the step */
    cache[0] = 1.0; cache[1] = v_hitch_x; cache[2] = v_hitch_y; cache[3] = a_hitch_y;
    cache[10] = a_hitch_x;
    cache[4] = r.omdot; cache[5] = r.Fy; cache[6] = r.Mz; cache[7] = r.Pt;
    cache[8] = r.Pv; cache[9] = r.Pe;
    /* not jumped: no flag set, sf = 0 (as the sum over no node divided by 2a) */
    if (part == 1) {
        /* Strang, first half: the relaxation's works go to the step's outputs */
        c->carry[0] = Wsl; c->carry[1] = Wjv; c->carry[2] = dEs;
    } else if (part == 2) {
        /* Strang, second half (no relaxation): the step's works over the whole step,
         * the sliding fraction of the step's relaxation */
        Wsl = c->carry[0]; Wjv = c->carry[1]; dEs = c->carry[2];
        dt *= 2.0;
        for (j = 0; j < n; j++)
            if (S[j] != 0.0) sf += c->W[j];
        sf /= 2.0 * c->par[TW_A];
    }
    fill_outputs_sc(c->st + TW_ST_OUT, c->par, n, y[0], sp, cp, y[1], r.omdot, q, qs.qa, r,
                 r.Pv + Wjv / dt, Wsl / dt, dEs / dt, sf, stored_energy_s(c, y[1], q, &qs),
                 a_hitch_x, a_hitch_y);
    return nsub;
}

/* The edge energy flux P_edge at mid-step, for Simpson's rule of W_edge.  P_edge (the
 * advective flux and the tails' terms at R and L, `moment`) varies within a step much
 * more than the other powers: after every relaxation the edge nodes start from their
 * sliding equilibrium, and the trapezoidal rule of P_edge left most of the energy
 * residual (measured: Simpson on P_edge alone took it from 2.5e-4 to 1.45e-4 at M and
 * from 4.3e-4 to 1.9e-4 at the rig, Simpson on P_tow or P_visc changed nothing).  The
 * mid-step state: psi, psidot from the step's cubic Hermite (psi, psidot, psiddot at
 * both ends), q at the nodes next to each edge by a half-step transport with the
 * kinematics frozen at the quarter step.  P_edge reads only q at R and L and, at an edge
 * whose derivative is one-sided (not an inflow edge: edge_terms), the 4 nodes next to it:
 * the transport takes q_R and q_L first and then only the nodes read. */
static double edge_flux_mid(tw_core *c, const double *q, double psi, double s0, double c0,
                            double om, double a0, double psip, double omp, double a1,
                            double v_hitch_x, double v_hitch_y, double dt)
{
    int n = c->n;
    double sq, cq, dq, omq, dh, omh, sh, ch, u, cc, *qm = c->q0, dp = psip - psi;
    tr_step s;
    /* cubic Hermite of psi on the step at s = 1/4, 1/2 (as increments from psi, for
     * near_sincos); psidot from psiddot linear */
    dq = 5.0 * dp / 32.0 + dt * (9.0 * om - 3.0 * omp) / 64.0;
    dh = 0.5 * dp + 0.125 * dt * (om - omp);
    omq = om + 0.25 * dt * a0 + 0.03125 * dt * (a1 - a0);
    omh = om + 0.5 * dt * a0 + 0.125 * dt * (a1 - a0);
    near_sincos(s0, c0, dq, psi + dq, &sq, &cq);
    twi_sl_setup(c, q, v_hitch_x * sq - v_hitch_y * cq, v_hitch_x * cq + v_hitch_y * sq, omq,
                 0.5 * dt, &s);
    twi_sl_nodes(c, q, qm, &s, 0, 5);
    twi_sl_nodes(c, q, qm, &s, n - 1, n);
    /* the edge speeds at mid-step as edge_terms has them: where the derivative is
     * one-sided (xdot_L >= 0, or NaN), the 4 nodes next to L */
    near_sincos(s0, c0, dh, psi + dh, &sh, &ch);
    u = v_hitch_x * sh - v_hitch_y * ch;
    cc = v_hitch_x * ch + v_hitch_y * sh;
    if (!(-cc + qm[n - 1] * omh < 0.0)) twi_sl_nodes(c, q, qm, &s, n - 5, n - 1);
    {
        tw_edges e = edge_terms(c->par, n, u, cc, omh, qm);
        double f0, fN;
        foot_slopes(n, c->par[TW_H], q, &e, 0.5 * dt, dh, &f0, &fN);
        return edge_flux_s(c->par, omh, &e, f0, fN);
    }
}

/* One step of the fast scheme: semi-Lagrangian transport of q along the exact
 * (mid-step frozen) characteristics, a Hermite predictor-corrector step of the
 * rigid-body ODE (1'), trapezoidal energy accumulators, then the direct relaxation. */
static int fast_step(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                     double a_hitch_y, double dt, int part)
{
    int n = c->n, ps;
    double *y = c->st + TW_ST_Y, *q = y + 2, *acc = c->st + TW_ST_ACC, *cache = c->cache;
    const double *cf = c->cf;
    double psi = y[0], om = y[1], a0, Pt0, Pv0, Pe0, psip, omp, dp, dm, omm, a1 = 0.0, Pem;
    double s0, c0;
    double spn, cpn;
    tw_rhs r;
    tw_qstat qs;
    if (cache[0] == 1.0 && cache[1] == v_hitch_x && cache[2] == v_hitch_y
        && cache[3] == a_hitch_y && cache[10] == a_hitch_x) {
        a0 = cache[4]; Pt0 = cache[7]; Pv0 = cache[8]; Pe0 = cache[9];
    } else {
        qs = q_stats(c, q);
        r = moment(c, psi, om, q, &qs, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
        a0 = r.omdot; Pt0 = r.Pt; Pv0 = r.Pv; Pe0 = r.Pe;
    }
    /* sin and cos of psi: those of the last step's end (libm's, of this psi), else libm;
     * the angles within the step from them (near_sincos) */
    if (c->sc_ok && c->sc_psi == psi) {
        s0 = c->sc_s; c0 = c->sc_c;
    } else {
        s0 = sin(psi); c0 = cos(psi);
    }
    /* predictor (Taylor) and mid-step values, psi's as increments dp, dm */
    dp = dt * om + cf[0] * dt * dt * a0;
    omp = om + dt * a0;
    dm = 0.5 * dt * om + cf[1] * dt * dt * a0;
    omm = om + 0.5 * dt * a0;
    for (ps = 0; ps < c->passes; ps++) {
        double sp, cp, spp, cpp;
        near_sincos(s0, c0, dm, psi + dm, &sp, &cp);
        twi_sl_transport(c, q, c->qn, v_hitch_x * sp - v_hitch_y * cp,
                     v_hitch_x * cp + v_hitch_y * sp, omm, dt, &qs);
        near_sincos(s0, c0, dp, psi + dp, &spp, &cpp);
        a1 = moment_omdot(c, spp, cpp, omp, c->qn, &qs, v_hitch_x, v_hitch_y,
                          a_hitch_x, a_hitch_y);
        /* corrector (Hermite quadrature for psi, trapezoid for psidot) */
        omp = om + 0.5 * dt * (a0 + a1);
        dp = dt * om + dt * dt * (cf[2] * a0 + cf[3] * a1);
        dm = 0.5 * dt * om + dt * dt * (a0 / 8.0 + (a1 - a0) / 48.0);
        omm = om + 0.5 * dt * a0 + dt * (a1 - a0) / 8.0;
    }
    psip = psi + dp;
    Pem = c->books ? edge_flux_mid(c, q, psi, s0, c0, om, a0, psip, omp, a1, v_hitch_x,
                                   v_hitch_y, dt) : 0.0;
    y[0] = psip; y[1] = omp;
    /* sin, cos of the new psi once for the step's end (this moment, the relaxation's Dq,
     * the moment after a jump and the outputs) */
    spn = sin(y[0]); cpn = cos(y[0]);
    c->sc_psi = y[0]; c->sc_s = spn; c->sc_c = cpn; c->sc_ok = 1;
    if (c->books) {
        /* the end's edge terms of the transported nodes qn, once (this moment's too), and
         * its foot slopes from the step's start nodes, q before it takes qn (no copy) */
        double u1 = v_hitch_x * spn - v_hitch_y * cpn, c1 = v_hitch_x * cpn + v_hitch_y * spn;
        tw_edges e1 = edge_terms(c->par, n, u1, c1, y[1], c->qn);
        double f0, fN, Pe1;
        foot_slopes(n, c->par[TW_H], q, &e1, dt, dp, &f0, &fN);
        Pe1 = edge_flux_s(c->par, y[1], &e1, f0, fN);
        memcpy(q, c->qn, (size_t)n * sizeof *q);   /* qs: the stats of qn = q */
        r = moment_sc_e(c, spn, cpn, y[1], q, &qs, v_hitch_x, v_hitch_y, a_hitch_x,
                        a_hitch_y, &e1);
        cache[0] = 2.0;
        cache[4] = r.omdot; cache[5] = r.Fy; cache[6] = r.Mz; cache[7] = r.Pt;
        cache[8] = r.Pv; cache[9] = r.Pe;
        acc[0] += 0.5 * dt * (Pt0 + r.Pt);
        acc[1] += 0.5 * dt * (Pv0 + r.Pv);
        acc[3] += dt / 6.0 * (Pe0 + 4.0 * Pem + Pe1);   /* Simpson: edge_flux_mid */
    } else {
        /* the companion: the moment before the relaxation serves only the works it does
         * not book; jump_and_outputs takes the moment after the step (the same operations
         * on the same state where nothing slid) */
        memcpy(q, c->qn, (size_t)n * sizeof *q);
        cache[0] = 0.0;
    }
    return jump_and_outputs(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, dt, qs, spn, cpn,
                            part);
}


/* One step of the fast scheme.  TW_SPLIT_LIE (the default): the transport and rigid-body
 * step over dt, then the relaxation (a first-order splitting).  TW_SPLIT_STRANG: half a
 * step, the relaxation, half a step (the relaxation at mid-step, Strang's symmetric
 * splitting; two transports per step; docs/nonlinear_model.md, "the splitting"). */
int tw_step_impl(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                 double a_hitch_y, double dt)
{
    int ns;
    if (c->splitting != TW_SPLIT_STRANG || !c->sliding)
        return fast_step(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, dt, 0);
    ns = fast_step(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, 0.5 * dt, 1);
    return ns + fast_step(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, 0.5 * dt, 2);
}

int tw_set_splitting(tw_core *c, int splitting)
{
    if (splitting != TW_SPLIT_LIE && splitting != TW_SPLIT_STRANG) {
        snprintf(c->msg, TW_MSG, "splitting = %d is not valid: 0 (Lie, the default) or 1 "
                 "(Strang)", splitting);
        return TW_ERROR;
    }
    c->splitting = splitting;
    return TW_OK;
}

int tw_splitting(const tw_core *c) { return c->splitting; }

/* psi, psidot, q and the outputs all finite (isfinite of each: |v| <= DBL_MAX fails for
 * NaN and +-inf).  Branch-free, an OR of the comparisons, so that the loop vectorises:
 * it runs after every grid step (an early exit per value cost about 8 instructions per
 * value, some 4 % of a driver's step at n = 97). */
TW_HOT static int finite_state(const tw_core *c)
{
    const double *y = c->st + TW_ST_Y, *out = c->st + TW_ST_OUT;
    int j, bad = 0;
    for (j = 0; j < c->n + 2; j++) bad |= !(fabs(y[j]) <= DBL_MAX);
    for (j = 0; j < TW_NOUT; j++) bad |= !(fabs(out[j]) <= DBL_MAX);
    return !bad;
}

int tw_grid_step(tw_core *c, double v_hitch_x, double v_hitch_y, double a_hitch_x,
                 double a_hitch_y)
{
    double *st = c->st;
    if (st[TW_ST_STATUS] != 0.0) {
        snprintf(c->msg, TW_MSG, "attempt to step on a failed solver (non-finite state at "
                 "t = %g s): set a saved state first", grid_time(st));
        return TW_ERROR;
    }
    tw_follow_speed(c, tw_speed(v_hitch_x, v_hitch_y));
    tw_step_impl(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, st[TW_ST_DT]);
    st[TW_ST_I] += 1.0;
    st[TW_ST_NSTEPS] += 1.0;
    if (!finite_state(c)) {
        st[TW_ST_STATUS] = 1.0;
        snprintf(c->msg, TW_MSG, "non-finite state in the nonlinear solver at t = %g s "
                 "(n = %d, dt = %.4g s): the step does not resolve this parameter set; a "
                 "smaller fixed dt (the setting dt) may, else the set lies outside the "
                 "model's range", grid_time(st), c->n, st[TW_ST_DT]);
        return TW_ERROR;
    }
    twi_stats_update(c, st[TW_ST_DT]);
    twi_comp_follow(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
    return TW_OK;
}

long tw_run(tw_core *c, long nsteps, long every, double *rec, double v_hitch_x,
            double v_hitch_y, double a_hitch_x, double a_hitch_y, long *nrel)
{
    long s, r = 0;
    const double *out = c->st + TW_ST_OUT, *y = c->st + TW_ST_Y;
    double dt;
    tw_follow_speed(c, tw_speed(v_hitch_x, v_hitch_y));
    dt = c->st[TW_ST_DT];
    for (s = 0; s < nsteps; s++) {
        *nrel += tw_step_impl(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y, dt);
        if (!(isfinite(y[0]) && isfinite(y[1]) && isfinite(out[14]))) return -(s + 1);
        /* the step counter advances here, so that the companion sees the run's time */
        c->st[TW_ST_I] += 1.0;
        c->st[TW_ST_NSTEPS] += 1.0;
        twi_stats_update(c, dt);
        twi_comp_follow(c, v_hitch_x, v_hitch_y, a_hitch_x, a_hitch_y);
        if ((s + 1) % every == 0) {
            memcpy(rec + r * TW_NOUT, out, TW_NOUT * sizeof(double));
            r++;
        }
    }
    return nsteps;
}

void tw_near_sincos(double psi, double d, double *s, double *c)
{
    near_sincos(sin(psi), cos(psi), d, psi + d, s, c);
}
