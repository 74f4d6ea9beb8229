/* bench_kernel_bound.c: the lower-bound micro-kernel of benchmarks/bench_kernel.py.
 *
 * What one step of the fast scheme cannot do without, written as fast as C allows:
 * - the transport of twi_sl_transport (fmu_src/native/tw_transport.c): each node's departure point
 *   x_i + (c - q_i om) dt, the same cubic (Newton's forward-difference form) and the same
 *   departure correction and arrival value of the rigid rotation, but the stencil offset
 *   fixed once per step (contiguous loads: the loop vectorises) and no edge logic (the
 *   edge nodes use the clamped stencil, no tails, no inflow-edge ODE);
 * - a friction clamp: p_req from the discrete string operator (3-point stencil) and b Dq,
 *   and the nodes above p_cr pulled back to p_d in one Jacobi step (no runs, no
 *   tridiagonal solve, no energy bookkeeping);
 * - the patch moments sum W q, sum W x q the rigid-body step needs.
 * It is not the scheme (it is not even stable for all inputs); it is a floor for the cost
 * of touching every node with this interpolation.  Timed over many steps on a smooth
 * travelling q at point M's numbers.
 *
 *     gcc -std=c99 -O3 -march=native -ffp-contract=off bench_kernel_bound.c -lm
 *     ./a.out n [n ...]      prints "n ns_transport ns_total checksum" per n
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* one step; clamp = 0: the transport only */
static double step(int n, double *restrict q, double *restrict qn, const double *restrict x,
                   const double *restrict W, const double *restrict pcr,
                   const double *restrict pd, double a, double h, double l, double cc,
                   double u, double om, double dt, double k, double ks, double b, int clamp)
{
    double th = om * dt, ct = cos(th), st = sin(th), ih = 1.0 / h, ict = 1.0 / ct;
    double phr = st / th, phi = -(1.0 - ct) / th;
    double Fr = dt * (-cc * phr - u * phi), Fi = dt * (-cc * phi + u * phr);
    double S0 = 0.0, S1 = 0.0;
    /* the stencil offset of the whole step, from the mean displacement */
    int off = (int)floor(cc * dt * ih) - 1, i, lo, hi;
    lo = off < 0 ? -off : 0;
    hi = n - 3 - off;
    if (hi > n) hi = n;
    for (i = 0; i < lo; i++) qn[i] = q[0];
    for (i = lo; i < hi; i++) {
        const double *c = q + i + off;
        double xdp = x[i] + (cc - q[i] * om) * dt;
        double t = (xdp + a) * ih - (double)(i + off);
        double d1 = c[1] - c[0], d2 = c[2] - 2.0 * c[1] + c[0];
        double d3 = c[3] - 3.0 * (c[2] - c[1]) - c[0];
        double t1 = t - 1.0, A = d2 + (t - 2.0) * d3 * (1.0 / 3.0);
        double qd = c[0] + t * (d1 + 0.5 * t1 * A);
        double qp = (d1 + (t - 0.5) * A + t * t1 * d3 * (1.0 / 6.0)) * ih;
        double Xd = xdp - l, Xi = x[i] - l;
        double eps = st * qp * ict;
        double dlt = -(ct * Xd + st * qd + Fr - Xi) * ict * (1.0 - eps + eps * eps);
        qn[i] = -st * Xd + ct * qd + Fi + (ct * qp - st) * dlt;
    }
    for (i = hi; i < n; i++) qn[i] = q[n - 1];
    if (clamp) {
        double g = 1.0 / (k + 2.0 * ks / h);
        for (i = 1; i < n - 1; i++) {
            double Dq = u + (l - x[i]) * om;
            double p = k * qn[i] + ks * (2.0 * qn[i] - qn[i - 1] - qn[i + 1]) * ih + b * Dq;
            double s = p > 0.0 ? 1.0 : -1.0;
            double over = fabs(p) > pcr[i] ? (p - s * pd[i]) * g : 0.0;
            double wq;
            q[i] = qn[i] - over;
            wq = W[i] * q[i];
            S0 += wq;
            S1 += x[i] * wq;
        }
        q[0] = qn[0]; q[n - 1] = qn[n - 1];
        S0 += W[0] * q[0] + W[n - 1] * q[n - 1];
        S1 += x[0] * W[0] * q[0] + x[n - 1] * W[n - 1] * q[n - 1];
    } else {
        for (i = 0; i < n; i++) q[i] = qn[i];
    }
    return S0 + S1;
}

int main(int argc, char **argv)
{
    /* point M (scenarios/params/table1_point_M.toml) */
    double a = 0.0395, l = 0.1975, sig = 0.079, k = 62600.0, b = 99.63, v = 0.2978;
    double Fz = 200.0, mus = 1.0, mud = 0.7;
    int ai;
    for (ai = 1; ai < argc; ai++) {
        int n = atoi(argv[ai]), i, s, rep, clamp, nsteps;
        double h = 2.0 * a / (n - 1), ks = k * sig * sig / h, best[2] = {1e30, 1e30};
        double dt = 0.5 * h / v, chk = 0.0;
        double *q = malloc(n * sizeof *q), *qn = malloc(n * sizeof *qn);
        double *x = malloc(n * sizeof *x), *W = malloc(n * sizeof *W);
        double *pcr = malloc(n * sizeof *pcr), *pd = malloc(n * sizeof *pd);
        if (n < 8 || !q || !qn || !x || !W || !pcr || !pd) return 1;
        for (i = 0; i < n; i++) {
            double xa;
            x[i] = -a + i * h;
            xa = x[i] / a;
            W[i] = (i == 0 || i == n - 1) ? 0.5 * h : h;
            pcr[i] = 0.75 * mus * Fz / a * (1.0 - xa * xa);
            pd[i] = 0.75 * mud * Fz / a * (1.0 - xa * xa);
        }
        nsteps = (int)(3e7 / n) + 100;
        for (clamp = 0; clamp < 2; clamp++)
            for (rep = 0; rep < 5; rep++) {
                double t0;
                for (i = 0; i < n; i++) q[i] = 1e-4 * sin(40.0 * x[i]);
                t0 = now();
                for (s = 0; s < nsteps; s++) {
                    /* a slowly turning caster: psi = 0.02 sin, inputs as in the scheme */
                    double psi = 0.02 * sin(1e-3 * s), om = 0.5 * cos(1e-3 * s);
                    chk += step(n, q, qn, x, W, pcr, pd, a, h, l, v * cos(psi),
                                v * sin(psi), om, dt, k, ks, b, clamp);
                }
                t0 = (now() - t0) / ((double)nsteps * n) * 1e9;
                if (t0 < best[clamp]) best[clamp] = t0;
            }
        printf("%d %.4f %.4f %.6e\n", n, best[0], best[1], chk);
        free(q); free(qn); free(x); free(W); free(pcr); free(pd);
    }
    return 0;
}
