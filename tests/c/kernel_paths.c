/* kernel_paths.c: trajectories of the fast step for tests/test_kernel_paths.py.
 *
 * Built twice from the core's files (fmu_src/native/twcore.c, tw_step.c, tw_transport.c,
 * tw_relax.c, ...: CORE_SOURCES of towedwheel.fmu_build.native): as shipped (the vectorised transport and
 * detection with their fix-ups, run-time dispatch) and with -DTW_REFERENCE_PATHS (every
 * node on the general path).  Runs one case given on the command line and writes every
 * step's 17 outputs, then the final state (psi, psidot, q, S) and the accumulated works,
 * as raw doubles to stdout; the test compares the two builds' bytes.
 *
 *   kernel_paths l sigma a J_A k b b_t F_z mu_s mu_d m l_c  n sliding cfl psidot0
 *                t_end v_x v_y a_x a_y
 */
#include "twcore.h"

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv)
{
    tw_params p;
    tw_core *c;
    char err[1024];
    int n, sliding;
    double cfl, psidot0, t_end, vx, vy, ax, ay, dt, *rec, *st;
    long nsteps, nrel = 0, done;
    if (argc != 22) {
        fprintf(stderr, "kernel_paths: 21 arguments expected\n");
        return 2;
    }
    p.l = atof(argv[1]); p.sigma = atof(argv[2]); p.a = atof(argv[3]);
    p.J_A = atof(argv[4]); p.k = atof(argv[5]); p.b = atof(argv[6]);
    p.b_t = atof(argv[7]); p.F_z = atof(argv[8]); p.mu_s = atof(argv[9]);
    p.mu_d = atof(argv[10]); p.m = atof(argv[11]); p.l_c = atof(argv[12]);
    n = atoi(argv[13]); sliding = atoi(argv[14]); cfl = atof(argv[15]);
    psidot0 = atof(argv[16]); t_end = atof(argv[17]);
    vx = atof(argv[18]); vy = atof(argv[19]); ax = atof(argv[20]); ay = atof(argv[21]);
    c = tw_core_create(&p, n, sliding, err, sizeof err);
    if (!c) {
        fprintf(stderr, "kernel_paths: %s\n", err);
        return 1;
    }
    dt = tw_default_dt(c, tw_speed(vx, vy), cfl, 1.0);
    if (tw_core_start(c, 0.0, 0.0, psidot0, NULL, vx, vy, ax, ay, dt) != TW_OK) {
        fprintf(stderr, "kernel_paths: %s\n", tw_message(c));
        return 1;
    }
    nsteps = (long)(t_end / dt);
    rec = (double *)malloc((size_t)nsteps * TW_NOUT * sizeof(double));
    if (!rec) return 1;
    done = tw_run(c, nsteps, 1, rec, vx, vy, ax, ay, &nrel);
    if (done < 0) done = -done - 1;
    fwrite(rec, sizeof(double), (size_t)done * TW_NOUT, stdout);
    st = tw_state(c);
    fwrite(st + TW_ST_Y, sizeof(double), (size_t)(2 * n + 2), stdout);
    fwrite(st + TW_ST_ACC, sizeof(double), 5, stdout);
    fwrite(&nrel, sizeof nrel, 1, stdout);
    free(rec);
    tw_core_free(c);
    return 0;
}
