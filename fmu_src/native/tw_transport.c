/* tw_transport.c: the semi-Lagrangian transport of the string, q along the exact
 * (mid-step frozen) characteristics of the sticking points (twi_sl_transport: the
 * general per-node code transport_node, the vectorised transport_interior and
 * transport_gather, the edge-value ODE of an inflow edge edge_then_char).  Equations:
 * fmu_src/native/README.md ("Transport"); derivation: docs/nonlinear_model.md.
 */
#include "tw_internal.h"

#include <math.h>

/* The cubic through (0, c0), (1, c1), (2, c2), (3, c3) and its derivative at t, in
 * Newton's forward-difference form (the Lagrange cubic, fewer operations; the
 * derivative is tw_internal.h's cubic4_der, the same operations). */
static inline void cubic4(double c0, double c1, double c2, double c3, double t,
                          double *val, double *der)
{
    double d1 = c1 - c0, d2 = c2 - 2.0 * c1 + c0, d3 = c3 - 3.0 * (c2 - c1) - c0;
    double t1 = t - 1.0, A = d2 + (t - 2.0) * d3 * (1.0 / 3.0);
    *val = c0 + t * (d1 + 0.5 * t1 * A);
    *der = cubic4_der(c0, c1, c2, c3, t);
}

/* (q, dq/dx) at xq: cubic Lagrange inside the patch, the tails (5) outside */
static void interp2(const double *q, int n, double xq, double a, double sig, double h,
                    double *val, double *der)
{
    double s, d;
    int j;
    if (xq >= a) {
        *val = q[n - 1] * exp(-(xq - a) / sig);
        *der = -*val / sig;
        return;
    }
    if (xq <= -a) {
        *val = q[0] * exp((xq + a) / sig);
        *der = *val / sig;
        return;
    }
    s = (xq + a) / h;
    /* j = (int)s - 1 clamped to [0, n - 4], clamped before the conversion (a NaN or
     * huge xq from a diverging state must not reach (int): undefined behaviour) */
    if (!(s >= 1.0))
        j = 0;
    else if (s >= n - 3)
        j = n - 4;
    else
        j = (int)s - 1;
    cubic4(q[j], q[j + 1], q[j + 2], q[j + 3], s - j, val, &d);
    *der = d / h;
}

/* series of e^x - 1 for |x| < 0.02 (truncation < 1e-13 relative) */
static double ser(double rt)
{
    return 1.0 + rt * (0.5 + rt * (SIXTH + rt * (1.0 / 24.0 + rt * (1.0 / 120.0 + rt / 720.0))));
}

/* phi = (1 - e^{-i theta})/(i theta) = phr + i phi of the rigid rotation by theta
 * (cos, sin given), by its series for small theta */
static void rotation_phi(double th, double ct, double st, double *phr, double *phi)
{
    if (fabs(th) < 1e-4) {
        *phr = 1.0 - th * th / 6.0;
        *phi = -th / 2.0 + th * th * th / 24.0;
    } else {
        *phr = st / th;
        *phi = -(1.0 - ct) / th;
    }
}

/* Edge ODE dq/dt = De + r q over tau, then the sticking characteristic (a rigid
 * rotation) from (Xe, q_e) over the rest of the step; returns q at the end. */
static double edge_then_char(double qe0, double r, double De, double tau, double dt,
                             double Xe, double om, double c, double u)
{
    double rt = r * tau, g, ert, qe, s, th, ct, st, phr, phi, Fi;
    if (fabs(rt) < 0.02) {
        double sr = ser(rt);
        g = tau * sr;
        ert = 1.0 + rt * sr;
    } else {
        g = expm1(rt) / r;
        ert = exp(rt);
    }
    qe = qe0 * ert + De * g;
    s = dt - tau;
    if (s <= 0.0) return qe;
    th = om * s;
    angle_sincos(th, &st, &ct);
    rotation_phi(th, ct, st, &phr, &phi);
    Fi = s * (-c * phi + u * phr);
    return -st * Xe + ct * qe + Fi;
}



/* One node of the transport, every case (the departure point outside the patch: the
 * tails; a characteristic entering through an inflow edge: edge_then_char). */
static double transport_node(const tw_core *c, const double *q, const tr_step *s, int i)
{
    int n = c->n;
    double l = s->l, a = s->a, ih = s->ih, ct = s->ct, st = s->st, ict = s->ict;
    double om = s->om, dt = s->dt, cc = s->cc, u = s->u;
    double Xi, xdp, qd, qp, Xd, eps, dlt, qarr;
    Xi = c->x[i] - l;
    xdp = c->x[i] + (cc - q[i] * om) * dt;
    if (xdp > -a && xdp < a) {
        /* cubic Lagrange (as interp2, the division by h as a product) */
        double sx = (xdp + a) * ih;
        int j = (int)sx - 1;
        if (j < 0) j = 0;
        if (j > n - 4) j = n - 4;
        cubic4(q[j], q[j + 1], q[j + 2], q[j + 3], sx - j, &qd, &qp);
        qp *= ih;
    } else {
        interp2(q, n, xdp, a, s->sig, s->h, &qd, &qp);
    }
    Xd = xdp - l;
    eps = st * qp * ict;   /* 1/(ct + st qp) = ict (1 - eps + eps^2 - ...) */
    dlt = -(ct * Xd + st * qd + s->Fr - Xi) * ict * (1.0 - eps + eps * eps);
    qarr = -st * Xd + ct * qd + s->Fi + (ct * qp - st) * dlt;
    xdp += dlt;
    if (xdp > a && s->xdL < 0.0) {
        /* entered through L during the step: time before entry, the edge value at
         * entry, then the characteristic from (a, q_e) to the node */
        double tau = dt;
        if (i != n - 1) {
            double tt = (xdp - a) / (-s->xdL);
            tau = tt < dt ? tt : dt;
        }
        return edge_then_char(q[n - 1], s->xdL / s->sig, u + (l - a) * om, tau, dt, a - l,
                              om, cc, u);
    }
    if (xdp < -a && s->xdR > 0.0) {
        double tau = dt;
        if (i != 0) {
            double tt = (-a - xdp) / s->xdR;
            tau = tt < dt ? tt : dt;
        }
        return edge_then_char(q[0], -s->xdR / s->sig, u + (l + a) * om, tau, dt, -a - l, om,
                              cc, u);
    }
    return qarr;
}

/* The common part of transport_interior and transport_gather (inlined in their loops):
 * node i's departure point xdp and its cubic through the stencil values c0..c3 from q[j]
 * (sx the departure point in mesh units), the departure correction, the arrival value
 * into *qn; returns 1 if the node is not on the common path (departure point outside
 * the patch, entry through an inflow edge). */
static inline int arrival(const tr_step *restrict sp, double xi, double xdp, double sx,
                          double j, double c0, double c1, double c2, double c3,
                          double *restrict qn)
{
    const tr_step s = *sp;
    double t = sx - j, d1, d2, d3, t1, A, qd, qp, Xd, eps, dlt, xf;
    /* cubic4 (Newton's forward differences) at t */
    d1 = c1 - c0;
    d2 = c2 - 2.0 * c1 + c0;
    d3 = c3 - 3.0 * (c2 - c1) - c0;
    t1 = t - 1.0;
    A = d2 + (t - 2.0) * d3 * (1.0 / 3.0);
    qd = c0 + t * (d1 + 0.5 * t1 * A);
    qp = (d1 + (t - 0.5) * A + t * t1 * d3 * SIXTH) * s.ih;
    Xd = xdp - s.l;
    eps = s.st * qp * s.ict;
    dlt = -(s.ct * Xd + s.st * qd + s.Fr - (xi - s.l)) * s.ict * (1.0 - eps + eps * eps);
    *qn = -s.st * Xd + s.ct * qd + s.Fi + (s.ct * qp - s.st) * dlt;
    xf = xdp + dlt;
    return (!((xdp > -s.a) & (xdp < s.a))) | ((xf > s.a) & (s.xdL < 0.0))
           | ((xf < -s.a) & (s.xdR > 0.0));
}

/* the stencil index of a node, (int)sx - 1 clamped to [0, n - 4] (hi = n - 3), clamped
 * in double before the conversion: a NaN or huge departure point (a diverging state)
 * never reaches (int) (undefined behaviour) */
static inline int stencil_index(double sx, double hi)
{
    double sc = sx > 1.0 ? sx : 1.0;
    sc = sc < hi ? sc : hi;
    return (int)sc - 1;
}

/* The nodes i0 <= i < i1 of the transport on the common path (the departure point
 * inside the patch, no entry through an edge): the operations of transport_node in the
 * same order, so bitwise the same values, but without a branch, so that the loop
 * vectorises (the cases a mask).  The stencil: each node's own index j = (int)sx - 1
 * clamped to [0, n - 4], as in transport_node, but its values are loaded from the
 * contiguous q[i + off .. i + off + 4] and the four of them selected by j = i + off or
 * i + off + 1 (off fixed for the step, transport_range): a gather of four values per node is
 * slower than the whole cubic on some x86 cores, and selection keeps the result that of
 * the node's own stencil.  The caller keeps q[i + off .. i + off + 4] readable (within
 * q but for one double beyond either end, never selected: transport_range's pad).
 * bad[i] = 1 marks a node not on the common path or whose j is neither (its qn is not
 * valid: the caller redoes it with transport_node); returns their number.  The stencil
 * index is never converted to int here (the selection compares in double), so a NaN or
 * huge departure point (a diverging state) is only marked. */
TW_HOT static int transport_interior(int n, int i0, int i1, int off,
                                     const double *restrict x, const double *restrict q,
                                     double *restrict qn, double *restrict bad,
                                     const tr_step *restrict sp)
{
    double hi = n - 3.0;
    int i;
    long long nbad = 0;
    for (i = i0; i < i1; i++) {
        double xi = x[i], xdp = xi + (sp->cc - q[i] * sp->om) * sp->dt;
        double sx = (xdp + sp->a) * sp->ih, sc = sx > 1.0 ? sx : 1.0, base = i + off;
        const double *p = q + i + off;
        long long up, ok, b;
        /* j = (int)sc - 1 (stencil_index) is base or base + 1 exactly when
         * base + 1 <= sc < base + 3, and base + 1 when sc >= base + 2: compared in
         * double, so that the masks have the lanes of the doubles (no conversion, no
         * narrowing); j in double is exact (a small integer) */
        sc = sc < hi ? sc : hi;
        up = sc >= base + 2.0;
        ok = (sc >= base + 1.0) & (sc < base + 3.0);
        /* c = q[j .. j + 3] where ok */
        b = arrival(sp, xi, xdp, sx, up ? base + 1.0 : base, up ? p[1] : p[0],
                    up ? p[2] : p[1], up ? p[3] : p[2], up ? p[4] : p[3], qn + i) | (!ok);
        bad[i] = b ? 1.0 : 0.0;
        nbad += b;
    }
    return (int)nbad;
}

/* transport_interior with each node's stencil loaded from q[j] (a gather): for the steps
 * where the nodes' offsets j - i spread over more than two values (a fast-turning caster,
 * q psidot comparable to c) */
TW_HOT static int transport_gather(int n, int i0, int i1, const double *restrict x,
                                   const double *restrict q, double *restrict qn,
                                   double *restrict bad, const tr_step *restrict sp)
{
    double hi = n - 3.0;
    int i, nbad = 0;
    for (i = i0; i < i1; i++) {
        double xi = x[i], xdp = xi + (sp->cc - q[i] * sp->om) * sp->dt;
        double sx = (xdp + sp->a) * sp->ih;
        int j = stencil_index(sx, hi);
        int b = arrival(sp, xi, xdp, sx, j, q[j], q[j + 1], q[j + 2], q[j + 3], qn + i);
        bad[i] = b;
        nbad += b;
    }
    return nbad;
}

/* The nodes i0 <= i < i1: transport_interior where its contiguous stencil fits,
 * transport_gather next to the edges (and for all if the offsets spread), then
 * transport_node for the nodes they mark.  The step's stencil offset: node i departs
 * from about i + d, d = c dt / h (the Courant number; the q psidot part of the speed moves
 * it by much less than a node), so j - i is floor(d) - 1 or, with d near an integer, its
 * neighbour: off = floor(d - 1/2) - 1 covers both.  pad: q has a double before q[0]
 * and one after q[n-1] that may be read (the state's q: psidot before it, the sliding
 * flags after it), so that the interior also takes the node -off - 1 (base -1: its
 * stencil is q[0..3], never q[-1], since sc >= 1) and the node n - 4 - off (base n - 4:
 * q[n-4..n-1], never q[n], since sc <= n - 3): two nodes fewer one by one. */
static void transport_range(const tw_core *c, const double *q, double *qn,
                            const tr_step *s, int i0, int i1, int pad)
{
    /* work: the marks as doubles (one per double lane: byte marks made the vector loop
     * 32 nodes wide, most of a short mesh then in its remainder loops); sgn is set
     * afresh by the relaxation (detect) */
    double *bad = c->sgn;
    int n = c->n, i, off, lo, hi, nb = 0;
    double d = s->cc * s->dt * s->ih;
    d = d > n ? n : (d < -n ? -n : d);   /* (NaN: off = 0 below) */
    off = d == d ? (int)floor(d - 0.5) - 1 : 0;
    lo = i0 > -off - pad ? i0 : -off - pad;
    hi = i1 < n - 4 - off + pad ? i1 : n - 4 - off + pad;
    if (hi - lo < 4) {
        nb = transport_gather(n, i0, i1, c->x, q, qn, bad, s);
    } else {
        nb = transport_interior(n, lo, hi, off, c->x, q, qn, bad, s);
        if (nb > 8) nb = transport_gather(n, lo, hi, c->x, q, qn, bad, s);
        /* the few nodes next to the edges: one by one (a vector loop's set-up costs more) */
        for (i = i0; i < lo; i++) qn[i] = transport_node(c, q, s, i);
        for (i = hi; i < i1; i++) qn[i] = transport_node(c, q, s, i);
        i1 = hi; i0 = lo;
    }
    if (nb > 0)
        for (i = i1 - 1; i >= i0 && nb > 0; i--)   /* the marks lie mostly at L: from there */
            if (bad[i] != 0.0) {
                qn[i] = transport_node(c, q, s, i);
                nb--;
            }
}

/* the patch moments of the transported q (q_stats, built as the hot loops are: a pass
 * over the nodes each step whose encoding counts) */
TW_HOT static void transport_stats(const tw_core *c, const double *qn, tw_qstat *qs)
{
    *qs = q_stats(c, qn);
}

/* The step's constants of the transport of q over dt with u, c, om held at their
 * mid-step values (twi_sl_transport; the edge energy flux's mid-step state sets them up
 * once and transports only the nodes it reads, twi_sl_nodes): the rigid rotation by
 * theta = om dt, Z(t+dt) = e^{-i theta} Z(t) + (-c + i u) dt phi,
 * phi = (1 - e^{-i theta})/(i theta), and the edge speeds xdot = -c + q om at mid-step
 * (q_e advanced by half a step). */
void twi_sl_setup(const tw_core *c, const double *q, double u, double cc, double om,
                  double dt, tr_step *sp)
{
    int n = c->n;
    const double *par = c->par;
    tr_step s;
    double phr, phi, xdL, xdR;
    s.l = par[TW_L]; s.sig = par[TW_SIG]; s.a = par[TW_A]; s.h = par[TW_H];
    s.u = u; s.cc = cc; s.om = om; s.dt = dt;
    angle_sincos(om * dt, &s.st, &s.ct);
    rotation_phi(om * dt, s.ct, s.st, &phr, &phi);
    s.Fr = dt * (-cc * phr - u * phi);
    s.Fi = dt * (-cc * phi + u * phr);
    s.ih = 1.0 / s.h;
    s.ict = 1.0 / s.ct;
    xdL = -cc + q[n - 1] * om;
    xdR = -cc + q[0] * om;
    s.xdL = -cc + (q[n - 1] + 0.5 * dt * (u + (s.l - s.a) * om + xdL * q[n - 1] / s.sig)) * om;
    s.xdR = -cc + (q[0] + 0.5 * dt * (u + (s.l + s.a) * om - xdR * q[0] / s.sig)) * om;
    *sp = s;
}

/* The nodes i0 <= i < i1 of the transport set up by twi_sl_setup, into qn[i0..i1-1], one
 * by one (transport_node).  Its callers (the edge flux's mid-step state, edge_flux_mid)
 * take at most 5 nodes at an edge: the vectorised gather it used before cost as much a
 * step at n = 50 as the whole interior transport of 44 nodes (perf, Zen 5: its set-up
 * and masked gathers), twice the nodes one by one.  Bitwise the same values either way
 * (transport_gather's are transport_node's). */
void twi_sl_nodes(const tw_core *c, const double *restrict q, double *restrict qn,
                  const tr_step *s, int i0, int i1)
{
    int i;
    for (i = i0; i < i1; i++) qn[i] = transport_node(c, q, s, i);
}

/* Transport of q over one step along the exact characteristics with u, c, om held at
 * their mid-step values (twi_sl_setup): a sticking point moves by a rigid rotation.
 * The departure point by one Newton step on Re Z_arrival(x_d) = x_i - l (the last step
 * applied to the arrival value to first order); characteristics from beyond an inflow
 * edge start on the edge-value ODE.
 *
 * Speed (issue 25): every node goes through transport_interior (branch-free,
 * vectorised; bitwise the values of transport_node) and the few it marks (next to an
 * inflow edge, departure points beyond an edge) are redone by transport_node, so the
 * result never depends on the split.  qs (if not NULL)
 * receives the patch moments of qn (q_stats, the same sums in the same order). */
void twi_sl_transport(const tw_core *c, const double *restrict q, double *restrict qn,
                      double u, double cc, double om, double dt, tw_qstat *qs)
{
    int n = c->n, i;
    tr_step s;
    twi_sl_setup(c, q, u, cc, om, dt, &s);
#ifdef TW_REFERENCE_PATHS
    /* a test build (tests/test_kernel_paths.py): every node on the general path */
    if (1) {
#else
    if (n < 8) {
#endif
        for (i = 0; i < n; i++) qn[i] = transport_node(c, q, &s, i);
    } else {
        /* the state's q: a double readable before and after it (transport_range) */
        transport_range(c, q, qn, &s, 0, n, q == c->st + TW_ST_Y + 2);
    }
    if (qs) transport_stats(c, qn, qs);
}
