/* tw_relax.c: the direct sliding relaxation, eqs. (18)-(21) (twi_relax_direct; the
 * test entry point tw_relax_direct): the detection of the sliding nodes (detect, the
 * vectorised detect_interior), the tridiagonal solve of each moving run with the
 * precomputed inverse pivots (twi_pivots, solve_run; a run that ends at L, or grows to the
 * left, eliminated from its right end: eliminate_back, solve_run_back), its growth one row
 * at a time (grow) and each solve's energies (run_energy).  Equations:
 * fmu_src/native/README.md ("Partial sliding").
 */
#include "tw_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Once a relaxation has taken more than maxit / TW_REJOIN_AFTER solves, a node it has
 * stopped (its solve would move it against its friction force) does not join again.  On a
 * deformation rough from node to node a node can be pushed beyond its limit while
 * sticking and move against its friction force while sliding with its neighbours, and the
 * active set cycled between the two until the cap (docs/nonlinear_model.md section 5,
 * "Rough profiles").  It then sticks, as a stopped node does where the iteration ends.
 * Below that many solves nothing changes: the relaxations of the transported states take
 * 5 or so (more only where sliding is gross). */
#ifndef TW_REJOIN_AFTER
#define TW_REJOIN_AFTER 4
#endif

/* the first i <= j < n with f[j] != 0 (n if none), eight flags at a time */
static int next_set(const unsigned char *f, int i, int n)
{
    while (i + 8 <= n) {
        uint64_t w;
        memcpy(&w, f + i, 8);
        if (w) break;
        i += 8;
    }
    while (i < n && !f[i]) i++;
    return i;
}

/* The runs' tridiagonal matrices H_run = k W + k sigma e_edge + ks (2 I - shifts): the
 * off-diagonal is -ks everywhere and the diagonal depends only on the node (k h + 2 ks
 * inside the uniform mesh, k W_0 + k sigma + ks at R, dgL at L), so the pivots of the
 * elimination of a run depend only on its start (node 0 or an interior node) and the
 * row's offset: ip0[i] (run from node 0), ipI[j] (run from an interior node, row r0 + j)
 * are their inverses, computed once (no division in the relaxation but the L row's). */
void twi_pivots(int n, const double *W, const double *par, double *ip0, double *ipI,
                double *dgL, double *ks_o)
{
    double k = par[TW_K], sig = par[TW_SIG], ks = k * sig * sig / par[TW_H];
    double D = k * W[1] + 2.0 * ks, ks2 = ks * ks;
    int i;
    ip0[0] = 1.0 / (k * W[0] + k * sig + ks);
    ipI[0] = 1.0 / D;
    for (i = 1; i < n; i++) {
        ip0[i] = 1.0 / (D - ks2 * ip0[i - 1]);
        ipI[i] = 1.0 / (D - ks2 * ipI[i - 1]);
    }
    *dgL = k * W[n - 1] + k * sig + ks;
    *ks_o = ks;
}

/* inverse pivot of row i of the run starting at r0; ipp: that of row i - 1 */
static double inv_pivot(const relax_ws *r, int r0, int i, double ipp, double ks)
{
    if (i == r->n - 1)
        return 1.0 / (i > r0 ? r->dgL - ks * ks * ipp : r->dgL);
    return r0 == 0 ? r->ip0[i] : r->ipI[i - r0];
}

/* p_req at node j, eq. (21) (discrete) */
static double preq_at(const double *q, int n, int j, const double *W, const double *iW,
                      const double *Dq, double k, double sig, double ks, double b)
{
    double g;
    if (j == 0)
        g = k * W[0] * q[0] + k * sig * q[0] + ks * (q[0] - q[1]);
    else if (j == n - 1)
        g = k * W[j] * q[j] + k * sig * q[j] + ks * (q[j] - q[j - 1]);
    else
        g = k * W[j] * q[j] + ks * (2.0 * q[j] - q[j - 1] - q[j + 1]);
    return g * iW[j] + b * Dq[j];
}

/* The friction limit a node must exceed to slide.  The paper's rule: every node starts
 * the step sticking, so the static limit p_cr (18).  The kinetic rule: a node that slid
 * in the step before and is pushed the same way keeps sliding against p_d (19) (it has
 * not stuck again: eq. (2) is relaxed until the point sticks); otherwise p_cr. */
static double slide_limit(const relax_ws *r, int i, double preq)
{
    if (r->prev && r->prev[i] != 0.0 && (r->prev[i] > 0.0) == (preq > 0.0))
        return r->pd[i];
    return r->pcr[i];
}

/* the sliding flag of a node that slides in direction s: 1 (paper's rule) or s */
static double slide_flag(const relax_ws *r, double s)
{
    return r->prev ? s : 1.0;
}

/* The start of the relaxation in one pass (it was four array clears, a copy of the
 * sliding flags and a detection pass): every node starts sticking (A, dirty, sgn, S
 * cleared); under the kinetic rule, prev receives the node's sliding direction of the
 * step before (the S it had); then the nodes where |p_req| exceeds the friction limit,
 * eq. (21) > (18) (or > (19) for a node that keeps sliding, slide_limit), are activated:
 * sliding starts.  The interior nodes in a branch-free loop (vectorised; the same
 * operations as preq_at and slide_limit, so the same values), the two edge nodes as
 * before.  Returns the number of activated nodes. */
static int detect_node(relax_ws *r, int i, double tiny, double k, double sig, double ks,
                       double b, double *prev)
{
    double old = r->S[i], preq = preq_at(r->q, r->n, i, r->W, r->iW, r->Dq, k, sig, ks, b);
    double lim;
    if (prev) prev[i] = old;
    lim = (prev && old != 0.0 && (old > 0.0) == (preq > 0.0)) ? r->pd[i] : r->pcr[i];
    r->A[i] = r->dirty[i] = 0; r->sgn[i] = 0.0; r->S[i] = 0.0;
    if (fabs(preq) > lim + tiny) {
        r->A[i] = r->dirty[i] = 1;
        r->sgn[i] = preq > 0.0 ? 1.0 : -1.0;
        r->S[i] = slide_flag(r, r->sgn[i]);
        return 1;
    }
    return 0;
}

TW_HOT static int detect_interior(int n, const double *restrict q,
                                  const double *restrict Dq, const double *restrict W,
                                  const double *restrict iW, const double *restrict pcr,
                                  const double *restrict pd, double *restrict S,
                                  double *restrict prev, double *restrict sgn,
                                  unsigned char *restrict A, unsigned char *restrict dirty,
                                  int kin, double tiny, double k, double ks, double b)
{
    /* the flags and the count in 64-bit integers: the lanes of the doubles in the
     * vector loop (no narrowing but the byte stores) */
    long long nw = 0, kl = kin;
    int i;
    for (i = 1; i < n - 1; i++) {
        double g = k * W[i] * q[i] + ks * (2.0 * q[i] - q[i - 1] - q[i + 1]);
        double preq = g * iW[i] + b * Dq[i], old = S[i], sg = preq > 0.0 ? 1.0 : -1.0;
        long long keep = kl & (old != 0.0) & ((old > 0.0) == (preq > 0.0));
        double lim = keep ? pd[i] : pcr[i];
        long long act = fabs(preq) > lim + tiny;
        prev[i] = old;
        sgn[i] = act ? sg : 0.0;
        S[i] = act ? (kin ? sg : 1.0) : 0.0;
        nw += act;
    }
    /* the byte marks in a loop of their own: in the loop above they would make it 32
     * nodes wide (most of a mesh in its remainder loops) */
    for (i = 1; i < n - 1; i++) A[i] = dirty[i] = (unsigned char)(sgn[i] != 0.0);
    return (int)nw;
}

static int detect(relax_ws *r, double tiny, double *prevbuf)
{
    int n = r->n, nw;
    const double *par = r->par;
    double k = par[TW_K], sig = par[TW_SIG], b = par[TW_B], ks = r->ks;
    double *prev = r->prev ? prevbuf : NULL;
#ifdef TW_REFERENCE_PATHS
    /* a test build (tests/test_kernel_paths.py): every node through detect_node */
    int i;
    for (i = 0, nw = 0; i < n; i++) nw += detect_node(r, i, tiny, k, sig, ks, b, prev);
    return nw;
#endif
    nw = detect_node(r, 0, tiny, k, sig, ks, b, prev);
    nw += detect_interior(n, r->q, r->Dq, r->W, r->iW, r->pcr, r->pd, r->S, prevbuf,
                          r->sgn, r->A, r->dirty, prev != NULL, tiny, k, ks, b);
    nw += detect_node(r, n - 1, tiny, k, sig, ks, b, prev);
    return nw;
}

/* the right-hand side of row i of a run's system: W (sgn p_d - b Dq) */
static inline double run_rhs(const double *restrict W, const double *restrict sgn,
                             const double *restrict pd, const double *restrict Dq, double b,
                             int i)
{
    return W[i] * (sgn[i] * pd[i] - b * Dq[i]);
}

/* Tridiagonal solve (Thomas, with the precomputed inverse pivots) of the moving run
 * r0..r1 with its sticking neighbours fixed and the tails' no-kink terms at R, L; di
 * keeps the inverse pivots and rr the eliminated right-hand side (grow).  Returns 1
 * if a node of the run moved against its friction force (sgn).  ks = k sigma^2 / h. */
TW_HOT static int solve_run(relax_ws *r, int r0, int r1, double ks)
{
    int n = r->n, i;
    double *restrict q = r->q, *restrict di = r->di, *restrict rr = r->rr;
    double *restrict q0 = r->q0;
    const double *restrict W = r->W, *restrict sgn = r->sgn, *restrict pd = r->pd;
    const double *restrict Dq = r->Dq, *par = r->par;
    /* the rows' inverse pivots from the table of the run's start (inv_pivot): piv[i] */
    const double *restrict piv = r0 == 0 ? r->ip0 : r->ipI - r0;
    double b = par[TW_B], ip, rp, qn, rhs_i;
    int bad;
    /* The elimination and the back substitution are recurrences: the previous row's
     * value is carried in a register (rp, qn), not reloaded from the array just stored
     * (a store-to-load forwarding on the critical path each row).  The substitution as
     * q_i = rr_i di_i + (ks di_i) q_{i+1}: one product and one sum on the critical path
     * (it was (rr_i + ks q_{i+1}) di_i, two products and a sum).  The first and the last
     * row (the sticking neighbours' terms, the L edge row's pivot) outside the loop, so
     * that the rows between have no branch. */
    for (i = r0; i <= r1; i++) q0[i] = q[i];
    rhs_i = run_rhs(W, sgn, pd, Dq, b, r0);
    if (r0 > 0) rhs_i += ks * q[r0 - 1];
    if (r0 == r1 && r1 < n - 1) rhs_i += ks * q[r1 + 1];
    di[r0] = ip = inv_pivot(r, r0, r0, 0.0, ks);
    rr[r0] = rp = rhs_i;
    for (i = r0 + 1; i < r1; i++) {
        rhs_i = run_rhs(W, sgn, pd, Dq, b, i);
        rhs_i += ks * ip * rp;   /* row i - (-ks / pivot) row i-1 */
        di[i] = ip = piv[i];
        rr[i] = rp = rhs_i;
    }
    if (r1 > r0) {
        rhs_i = run_rhs(W, sgn, pd, Dq, b, r1);
        if (r1 < n - 1) rhs_i += ks * q[r1 + 1];
        rhs_i += ks * ip * rp;
        di[r1] = inv_pivot(r, r0, r1, ip, ks);
        rr[r1] = rhs_i;
    }
    q[r1] = qn = rr[r1] * di[r1];
    bad = (q0[r1] - qn) * sgn[r1] < 0.0;
    for (i = r1 - 1; i >= r0; i--) {
        q[i] = qn = rr[i] * di[i] + ks * di[i] * qn;
        bad |= (q0[i] - qn) * sgn[i] < 0.0;
    }
    return bad;
}

/* Energies of the accepted solve of run r0..r1: W_slip, W_jumpvisc, dE_string.  The
 * sums over the run in the four lanes of tw_internal.h (q_stats_of: independent chains,
 * the order written out, the same in every build); the differences to the node before
 * loaded from q, q0 (not carried), so that the lanes are independent. */
TW_HOT static void run_energy(relax_ws *r, int r0, int r1, double *Wsl, double *Wjv, double *dEs)
{
    int n = r->n, i, j;
    const double *restrict q = r->q, *restrict q0 = r->q0, *restrict W = r->W;
    const double *restrict pd = r->pd, *restrict Dq = r->Dq, *par = r->par;
    double k = par[TW_K], sig = par[TW_SIG], b = par[TW_B], ks = r->ks;
    double sw[TW_LANES] = {0.0}, sd[TW_LANES] = {0.0}, qh[TW_LANES] = {0.0};
    double tq[TW_LANES] = {0.0}, de[TW_LANES] = {0.0};
    double sws, sds, qhs, tqs, des, dprev;
    /* the first node: no difference to the node before within the run */
    {
        double dli = q0[r0] - q[r0];
        sw[0] = W[r0] * pd[r0] * fabs(dli);
        sd[0] = -(W[r0] * b * Dq[r0] * dli);
        qh[0] = W[r0] * dli * dli;
        tq[0] = dli * dli;
    }
    i = r0 + 1;
#if TW_VEC
    {
        /* the lanes start from the first node's terms, as in the plain loop below */
        tw_v4 vw = {sw[0], 0.0, 0.0, 0.0}, vd = {sd[0], 0.0, 0.0, 0.0};
        tw_v4 vh = {qh[0], 0.0, 0.0, 0.0}, vt = {tq[0], 0.0, 0.0, 0.0};
        tw_v4 ve = {0.0, 0.0, 0.0, 0.0};
        const tw_v4i absm = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL,
                             0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
        for (; i + TW_LANES <= r1 + 1; i += TW_LANES) {
            tw_v4 qi = TW_V4(q, i), q0i = TW_V4(q0, i), qm = TW_V4(q, i - 1);
            tw_v4 q0m = TW_V4(q0, i - 1), ww = TW_V4(W, i);
            tw_v4 dli = q0i - qi, e = dli - (q0m - qm), a1 = qi - qm, a0 = q0i - q0m;
            vw += ww * TW_V4(pd, i) * (tw_v4)((tw_v4i)dli & absm);
            vd -= ww * b * TW_V4(Dq, i) * dli;
            vh += ww * dli * dli;
            vt += e * e;
            ve += a1 * a1 - a0 * a0;
        }
        for (j = 0; j < TW_LANES; j++) {
            sw[j] = vw[j]; sd[j] = vd[j]; qh[j] = vh[j]; tq[j] = vt[j]; de[j] = ve[j];
        }
    }
#endif
    for (j = 0; i <= r1; i++, j = (j + 1) % TW_LANES) {
        double dli = q0[i] - q[i], e = dli - (q0[i - 1] - q[i - 1]);
        double a1 = q[i] - q[i - 1], a0 = q0[i] - q0[i - 1];
        sw[j] += W[i] * pd[i] * fabs(dli);
        sd[j] -= W[i] * b * Dq[i] * dli;
        qh[j] += W[i] * dli * dli;
        tq[j] += e * e;
        de[j] += a1 * a1 - a0 * a0;
    }
    sws = lanes_sum(sw); sds = lanes_sum(sd); qhs = lanes_sum(qh);
    tqs = lanes_sum(tq); des = lanes_sum(de);
    dprev = q0[r1] - q[r1];
    if (r1 < n - 1) {
        double a1 = q[r1 + 1] - q[r1], a0 = q[r1 + 1] - q0[r1];
        tqs += dprev * dprev;   /* edge (r1, r1+1) */
        des += a1 * a1 - a0 * a0;
    }
    if (r0 > 0) {
        double a1 = q[r0] - q[r0 - 1], a0 = q0[r0] - q[r0 - 1];
        des += a1 * a1 - a0 * a0;
    } else {
        double d0 = q0[0] - q[0];
        tqs -= d0 * d0;           /* no edge (-1, 0) */
    }
    qhs = k * qhs + ks * tqs;
    if (r0 == 0) {
        double d0 = q0[0] - q[0];
        qhs += k * sig * d0 * d0;
    }
    if (r1 == n - 1) {
        double dN = q0[n - 1] - q[n - 1];
        qhs += k * sig * dN * dN;
    }
    /* the jump's loss 1/2 D^T H D beyond the friction work is dissipated by the sliding
     * too (the work of the driving force above p_d on the slip, which the fast dynamics
     * (20) turns into heat at the contact): slip; only the rolling-kinematics share of the
     * viscous force, b Dq, stays viscous (docs/nonlinear_model.md, energy split) */
    *Wsl += sws + 0.5 * qhs;
    *Wjv += sds;
    *dEs += 0.5 * ks * des;
}

/* inverse pivot of row i of run r0..r1 eliminated from its right end (eliminate_back);
 * ipp: that of row i + 1.  The mesh is uniform and W_0 = W_{n-1}, so the pivots of a run
 * eliminated from L (or from an interior node) leftwards are those of a run eliminated
 * from R (or an interior node) rightwards: ip0, ipI read from r1; the R row has the edge
 * diagonal dgL = k W_0 + k sigma + ks. */
static double inv_pivot_back(const relax_ws *r, int r1, int i, double ipp, double ks)
{
    if (i == 0)
        return 1.0 / (i < r1 ? r->dgL - ks * ks * ipp : r->dgL);
    return r1 == r->n - 1 ? r->ip0[r1 - i] : r->ipI[r1 - i];
}

/* The forward elimination of solve_run's system, but from the run's right end r1 down to
 * r0 (no substitution: the run's values are those of its accepted solve), so that the run
 * can grow to the left one row at a time (grow).  di, rr as in solve_run. */
TW_HOT static void eliminate_back(relax_ws *r, int r0, int r1, double ks)
{
    int n = r->n, i;
    const double *q = r->q, *W = r->W, *sgn = r->sgn, *pd = r->pd, *Dq = r->Dq;
    double *di = r->di, *rr = r->rr, b = r->par[TW_B], ip, rp, rhs_i;
    rhs_i = run_rhs(W, sgn, pd, Dq, b, r1);
    if (r1 < n - 1) rhs_i += ks * q[r1 + 1];
    if (r0 == r1 && r0 > 0) rhs_i += ks * q[r0 - 1];
    di[r1] = ip = inv_pivot_back(r, r1, r1, 0.0, ks);
    rr[r1] = rp = rhs_i;
    for (i = r1 - 1; i >= r0; i--) {
        rhs_i = run_rhs(W, sgn, pd, Dq, b, i);
        if (i == r0 && r0 > 0) rhs_i += ks * q[r0 - 1];
        rhs_i += ks * ip * rp;
        di[i] = ip = inv_pivot_back(r, r1, i, ip, ks);
        rr[i] = rp = rhs_i;
    }
}

/* solve_run for a run eliminated from its right end (eliminate_back, then the
 * substitution from r0 up): the runs that end at L, which grow to the left (grow then
 * continues their elimination).  Returns 1 if a node moved against its friction
 * force, as solve_run. */
TW_HOT static int solve_run_back(relax_ws *r, int r0, int r1, double ks)
{
    int i, bad;
    double *restrict q = r->q, *restrict q0 = r->q0;
    const double *restrict di = r->di, *restrict rr = r->rr, *restrict sgn = r->sgn;
    double qn;
    for (i = r0; i <= r1; i++) q0[i] = q[i];
    eliminate_back(r, r0, r1, ks);
    q[r0] = qn = rr[r0] * di[r0];
    bad = (q0[r0] - qn) * sgn[r0] < 0.0;
    for (i = r0 + 1; i <= r1; i++) {
        q[i] = qn = rr[i] * di[i] + ks * di[i] * qn;
        bad |= (q0[i] - qn) * sgn[i] < 0.0;
    }
    return bad;
}

/* Grow the committed run r0..r1 by node j and the following nodes in direction dir, one
 * elimination row each, while the joining node slides in the run's direction sj and
 * moves consistently (the Dirichlet Green's function of the M-matrix is positive, so
 * this equals solving node by node).  dir = +1: j = r1 + 1 onwards, the run's forward
 * elimination (solve_run) still in di, rr; dir = -1: j = r0 - 1 onwards, the run
 * eliminated from its right end (eliminate_back, solve_run_back).  (Before the left
 * growth, each node joining on the left re-solved the whole run: at n = 600 thirteen
 * solves of the run a step.)  Returns the run's new end in direction dir after the
 * substitution (r1 or r0 if no node could be added). */
static int grow(relax_ws *r, int r0, int r1, int j, int dir, double sj, double k,
                double sig, double ks, double b, double tiny)
{
    int n = r->n, jj, end = dir > 0 ? r1 : r0, cur = end, edge = dir > 0 ? n - 1 : 0;
    double *q = r->q, *q0 = r->q0, *di = r->di, *rr = r->rr;
    const double *W = r->W, *Dq = r->Dq, *pd = r->pd;
    for (jj = r0; jj <= r1; jj++) q0[jj] = q[jj];
    for (;;) {
        double rhs_j, qj, g, preq, rr_cur = rr[cur];
        int nx;
        if (j != edge && r->A[j + dir]) break;  /* j would merge two runs */
        q0[j] = q[j];
        rr[cur] -= ks * q[j];                   /* row cur: node j becomes an unknown */
        rhs_j = W[j] * (sj * pd[j] - b * Dq[j]);
        if (j != edge) rhs_j += ks * q[j + dir];
        di[j] = dir > 0 ? inv_pivot(r, r0, j, di[cur], ks)
                        : inv_pivot_back(r, r1, j, di[cur], ks);
        rr[j] = rhs_j + ks * di[cur] * rr[cur];
        qj = rr[j] * di[j];
        if ((q[j] - qj) * sj < 0.0) {
            rr[cur] = rr_cur;                   /* j would move against friction: undo */
            break;
        }
        r->A[j] = 1; r->S[j] = slide_flag(r, sj); r->sgn[j] = sj;
        cur = j;
        if (j == edge) break;
        nx = j + dir;
        if (nx == edge)
            g = k * W[nx] * q[nx] + k * sig * q[nx] + ks * (q[nx] - qj);
        else
            g = k * W[nx] * q[nx] + ks * (2.0 * q[nx] - qj - q[nx + dir]);
        preq = g * r->iW[nx] + b * Dq[nx];
        if (!(fabs(preq) > slide_limit(r, nx, preq) + tiny)) break;
        if ((preq > 0.0 ? 1.0 : -1.0) != sj) break;
        j = nx;
    }
    if (cur != end) {
        double qn;   /* carried in a register, as in solve_run */
        q[cur] = qn = rr[cur] * di[cur];
        if (dir > 0)
            for (jj = cur - 1; jj >= r0; jj--) q[jj] = qn = rr[jj] * di[jj] + ks * di[jj] * qn;
        else
            for (jj = cur + 1; jj <= r1; jj++) q[jj] = qn = rr[jj] * di[jj] + ks * di[jj] * qn;
    }
    return cur;
}

/* 1 if every node of the run r0..r1 slides in direction sj (no early exit: a loop
 * without a branch, vectorised) */
TW_HOT static int same_sign(const double *restrict sgn, int r0, int r1, double sj)
{
    long long d = 0;
    int i;
    for (i = r0; i <= r1; i++) d |= sgn[i] != sj;
    return !d;
}

/* Is q the relaxation's fixed point?  Every moving node at its friction force (p_req =
 * sign p_d: a run solved), and no node that has not slid beyond its limit (the onset
 * test of detect; a node that slid and was stopped, moving against its friction force,
 * sticks whatever its force).  Taken only where the iteration was cut at its cap (one
 * pass of preq_at): a cut can leave a run grown and not solved again, or a node that
 * should join unseen, but also, by chance, the fixed point itself. */
static int at_fixed_point(const relax_ws *r, double tiny)
{
    int n = r->n, j;
    const double *par = r->par;
    double k = par[TW_K], sig = par[TW_SIG], b = par[TW_B];
    for (j = 0; j < n; j++) {
        double pq = preq_at(r->q, n, j, r->W, r->iW, r->Dq, k, sig, r->ks, b);
        if (r->A[j] ? fabs(pq - r->sgn[j] * r->pd[j]) > tiny
                    : r->S[j] == 0.0 && fabs(pq) > slide_limit(r, j, pq) + tiny)
            return 0;
    }
    return 1;
}

/* Sliding relaxation, eq. (20) to its fast equilibrium, solved directly: moving nodes
 * satisfy k(q - sigma^2 q'') + b Dq = sign p_d (a tridiagonal solve per contiguous
 * run); a node whose solution moves against its friction force sticks and its run is
 * solved again; nodes whose |p_req| exceeds p_cr join.  Each accepted solve satisfies
 * Pi(q0) - Pi(q1) = 1/2 D^T H D + sum W p_d |D| + sum W b Dq (q0 - q1) exactly. */
int twi_relax_direct(relax_ws *r, double tiny, int maxit, double *prevbuf, double *Wsl_o,
                     double *Wjv_o, double *dEs_o)
{
    int n = r->n, j, jj, nw, it = 0, nsolve = 0, anyrej = 0;
    double *q = r->q;
    const double *par = r->par, *W = r->W, *Dq = r->Dq;
    double b = par[TW_B], k = par[TW_K], sig = par[TW_SIG], ks = r->ks;
    double Wsl = 0.0, Wjv = 0.0, dEs = 0.0;
    nw = detect(r, tiny, prevbuf);   /* onset of sliding, (21) > (18) */
    while (nw > 0 && it < maxit) {
        int i = 0;
        it++;
        while (i < n) {
            int r0, r1, dd = 0, rejected = 0, skip_solve = 0;
            int back = 0;   /* di, rr hold eliminate_back's rows, not solve_run's */
            if (!r->A[i]) {
                i = next_set(r->A, i, n);
                continue;
            }
            r0 = i;
            while (i < n && r->A[i]) dd |= r->dirty[i++];
            r1 = i - 1;
            if (!dd) continue;
            for (;;) {   /* solve the run, let it grow, solve again */
                int bad = 0, grown = 0, dir, grew;
                memset(r->dirty + r0, 0, (size_t)(r1 - r0 + 1));
                if (!skip_solve) {
                    /* a run that ends at L is eliminated from there (it grows to the
                     * left), every other run from its left end */
                    back = r1 == n - 1 && r0 > 0;
                    bad = back ? solve_run_back(r, r0, r1, ks) : solve_run(r, r0, r1, ks);
                    nsolve++;
                }
                if (bad) {
                    /* nodes that would move against their friction force stick; the
                     * remaining pieces are solved again in the next sweep */
                    for (jj = r0; jj <= r1; jj++) {
                        if ((r->q0[jj] - q[jj]) * r->sgn[jj] < 0.0) {
                            r->A[jj] = 0;
                            if (r->nrej[jj] < 255) r->nrej[jj]++;
                            anyrej = 1;
                        } else
                            r->dirty[jj] = 1;
                        q[jj] = r->q0[jj];
                    }
                    rejected = 1;
                    break;
                }
                if (!skip_solve) run_energy(r, r0, r1, &Wsl, &Wjv, &dEs);
                skip_solve = 0;
                /* neighbours of the run may now exceed p_cr: they join, on the left
                 * (dir = -1), then on the right.  In the run's one sliding direction the
                 * run grows a row at a time (grow: on the left from an elimination from
                 * its right end, on the right from solve_run's); otherwise, or where
                 * the first row cannot be added, the node joins and the run is solved
                 * again. */
                for (dir = -1, grew = 0; dir <= 1 && !grew; dir += 2) {
                    int end = dir < 0 ? r0 : r1;
                    double pq, sj;
                    j = end + dir;
                    if (j < 0 || j >= n || r->A[j]) continue;
                    if (r->nrej[j] && nsolve > maxit / TW_REJOIN_AFTER) continue;
                    pq = preq_at(q, n, j, W, r->iW, Dq, k, sig, ks, b);
                    if (!(fabs(pq) > slide_limit(r, j, pq) + tiny)) continue;
                    sj = pq > 0.0 ? 1.0 : -1.0;
                    if (!grown && same_sign(r->sgn, r0, r1, sj)
                        && (dir < 0 ? !(j > 0 && r->A[j - 1]) : !back)) {
                        int ne;
                        if (dir < 0 && !back) eliminate_back(r, r0, r1, ks);
                        if (dir < 0) back = 1;
                        ne = grow(r, r0, r1, j, dir, sj, k, sig, ks, b, tiny);
                        if (ne != end) {
                            if (dir < 0) r0 = ne; else r1 = ne;
                            run_energy(r, r0, r1, &Wsl, &Wjv, &dEs);
                            nsolve++;
                            skip_solve = 1;
                            grew = 1;
                            continue;
                        }
                    }
                    r->A[j] = 1; r->sgn[j] = sj; r->S[j] = slide_flag(r, sj);
                    grown = 1;
                    if (dir < 0) {
                        r0 = j;
                        while (r0 > 0 && r->A[r0 - 1]) r0--;
                    } else {
                        r1 = j;
                        while (r1 < n - 1 && r->A[r1 + 1]) r1++;
                    }
                }
                if (grew) {
                    if (nsolve > maxit) break;
                    continue;
                }
                if (!grown || nsolve > maxit) break;
            }
            i = rejected ? r0 : r1 + 1;
        }
        nw = next_set(r->dirty, 0, n) < n;   /* a dirty node left: another sweep */
    }
    /* cut at the cap and not at the fixed point.  A cut: a dirty node left after maxit
     * sweeps (every sweep with a dirty node solves at least once: nsolve >= maxit), or a
     * run's loop broken by the solve count above maxit */
    r->capped = nsolve >= maxit && !at_fixed_point(r, tiny);
    if (anyrej) memset(r->nrej, 0, (size_t)n);
    *Wsl_o = Wsl; *Wjv_o = Wjv; *dEs_o = dEs;
    return nsolve;
}

void tw_relax_direct(int n, double *q, const double *Dq, const double *W, const double *pcr,
                     const double *pd, const double *par, unsigned char *A, double *S,
                     double *sgn, double *q0, unsigned char *dirty, double *lo, double *di,
                     double *up, double *rr, double tiny, int maxit, double *res)
{
    relax_ws r;
    int i, uniform = 1;
    /* a test entry point, not on the stepping path: the reciprocal weights and the
     * pivots are made here; lo and up (work of an earlier version) are not needed */
    double *iW = (double *)malloc(4 * (size_t)n * sizeof(double));
    unsigned char *nrej = (unsigned char *)calloc((size_t)n, 1);
    (void)lo; (void)up;
    for (i = 2; i < n - 1; i++)
        if (W[i] != W[1]) uniform = 0;
    if (!iW || !nrej || !uniform) {
        /* res[4] tells the two apart: -1 a non-uniform mesh (the pivots assume the
         * uniform one), NaN out of memory */
        res[0] = res[1] = res[2] = res[3] = NAN;
        res[4] = uniform ? NAN : -1.0;
        free(iW); free(nrej);
        return;
    }
    for (i = 0; i < n; i++) iW[i] = 1.0 / W[i];
    twi_pivots(n, W, par, iW + n, iW + 2 * n, &r.dgL, &r.ks);
    r.n = n; r.q = q; r.Dq = Dq; r.W = W; r.iW = iW; r.pcr = pcr; r.pd = pd; r.par = par;
    r.A = A; r.dirty = dirty; r.S = S; r.sgn = sgn; r.q0 = q0; r.di = di; r.rr = rr;
    r.ip0 = iW + n; r.ipI = iW + 2 * n; r.prev = NULL; r.capped = 0; r.nrej = nrej;
    res[3] = twi_relax_direct(&r, tiny, maxit, iW + 3 * n, &res[0], &res[1], &res[2]);
    res[4] = r.capped;
    free(iW); free(nrej);
}

