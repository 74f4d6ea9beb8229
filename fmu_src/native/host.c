/* host.c: a minimal FMI 2.0 co-simulation host for TowedWheelNative (tests, benchmark).
 *
 * Loads the FMU's binary (binaries/linux64/TowedWheelNative.so with dlopen; on Windows
 * binaries/win64/TowedWheelNative.dll with LoadLibrary: no Python in this process), runs
 * it from t = 0 to t_end with communication step h, prints t and the outputs psi, W_slip,
 * P_slip after every step as CSV (%.17g, exact round trip), and the wall time of the
 * stepping loop on stderr.
 *
 *     cc -std=c99 -O2 -I<fmi2 headers> -I fmu_src/native host.c -o host -ldl
 *     x86_64-w64-mingw32-gcc -std=c99 -O2 -D__USE_MINGW_ANSI_STDIO=1 -I<fmi2 headers> \
 *        -I fmu_src/native host.c -o host.exe -static       (Windows; runs under Wine)
 *     ./host <unzipped FMU dir> <t_end> <h> <psidot0> [inputs.csv|-] [quiet]
 *
 * inputs.csv: one line "v_hitch_x,v_hitch_y,a_hitch_y" per communication step (held over
 * [t_k, t_k + h); a_hitch_x stays 0);
 * "-": the defaults.  "quiet": no CSV, only the timing (the outputs are still read).
 *
 * Any native FMU of the project (the FMI cross-check runs, towedwheel.fmu_build.cross_check):
 *     ./host --run <unzipped FMU dir> <model identifier> <guid> <t_end> <h> <in.csv>
 *            <input vrs> <output vrs>
 * with the parameters at their defaults; in.csv: a header line, then "t,u_1,..,u_m" at
 * t = k h for k = 0 .. (the inputs of the comma-separated value references <input vrs>,
 * set at t_k and held over the step); prints "t,y_1,..,y_n" (the outputs <output vrs>)
 * at t = 0 and after every step.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef _WIN32
#include <windows.h>
#define BINARY "binaries/win64/TowedWheelNative.dll"
#define BINARY_OF "binaries/win64/%s.dll"
typedef HMODULE lib_t;
static lib_t lib_open(const char *path) { return LoadLibraryA(path); }
static void *lib_sym(lib_t lib, const char *name)
{
    void *p;
    FARPROC f = GetProcAddress(lib, name);
    memcpy(&p, &f, sizeof p);   /* a function pointer as an object pointer, as dlsym */
    return p;
}
static const char *lib_error(void) { return "LoadLibrary failed"; }
static void lib_close(lib_t lib) { FreeLibrary(lib); }
static double now(void)
{
    LARGE_INTEGER c, f;
    QueryPerformanceCounter(&c);
    QueryPerformanceFrequency(&f);
    return (double)c.QuadPart / (double)f.QuadPart;
}
#else
#include <dlfcn.h>
#define BINARY "binaries/linux64/TowedWheelNative.so"
#define BINARY_OF "binaries/linux64/%s.so"
typedef void *lib_t;
static lib_t lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_t lib, const char *name) { return dlsym(lib, name); }
static const char *lib_error(void) { return dlerror(); }
static void lib_close(lib_t lib) { dlclose(lib); }
static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
#endif

#include "fmi2Functions.h"
#include "tw_vars.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s] status %d %s: ", name, (int)status, category);
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fprintf(stderr, "\n");
}

/* the FMI functions the host calls */
typedef struct {
    fmi2InstantiateTYPE *inst;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_;
    fmi2SetRealTYPE *setr;
    fmi2GetRealTYPE *getr;
    fmi2DoStepTYPE *step;
    fmi2TerminateTYPE *term;
    fmi2FreeInstanceTYPE *freei;
} api_t;

#define LOAD(field, type, name)                                                        \
    if (!(a->field = (type)lib_sym(lib, name))) {                                      \
        fprintf(stderr, "missing symbol %s\n", name);                                  \
        return 2;                                                                      \
    }

/* 0, or 2 with a message naming the missing symbol */
static int load_api(lib_t lib, api_t *a)
{
    LOAD(inst, fmi2InstantiateTYPE *, "fmi2Instantiate");
    LOAD(setup, fmi2SetupExperimentTYPE *, "fmi2SetupExperiment");
    LOAD(enter, fmi2EnterInitializationModeTYPE *, "fmi2EnterInitializationMode");
    LOAD(exit_, fmi2ExitInitializationModeTYPE *, "fmi2ExitInitializationMode");
    LOAD(setr, fmi2SetRealTYPE *, "fmi2SetReal");
    LOAD(getr, fmi2GetRealTYPE *, "fmi2GetReal");
    LOAD(step, fmi2DoStepTYPE *, "fmi2DoStep");
    LOAD(term, fmi2TerminateTYPE *, "fmi2Terminate");
    LOAD(freei, fmi2FreeInstanceTYPE *, "fmi2FreeInstance");
    return 0;
}

/* "1,2,3" -> vr[0..], the count (at most max) */
static size_t parse_vrs(const char *s, fmi2ValueReference *vr, size_t max)
{
    size_t n = 0;
    char *end;
    while (*s && n < max) {
        vr[n++] = (fmi2ValueReference)strtoul(s, &end, 10);
        if (end == s) return 0;
        s = *end == ',' ? end + 1 : end;
    }
    return n;
}

#define MAXV 64

/* Load the binary at path, instantiate it (guid) and set it up for [0, t_end] up to
 * Initialization Mode (the caller sets its start values, then exit_): the instance, or
 * NULL with *rc the exit status (2 the binary, 3 the FMU). */
static fmi2Component open_fmu(const char *path, const char *guid, double t_end,
                              const fmi2CallbackFunctions *cb, lib_t *lib, api_t *api,
                              int *rc)
{
    fmi2Component c;
    *rc = 2;
    *lib = lib_open(path);
    if (!*lib) {
        fprintf(stderr, "loading %s: %s\n", path, lib_error());
        return NULL;
    }
    if (load_api(*lib, api) != 0) return NULL;
    *rc = 3;
    c = api->inst("host", fmi2CoSimulation, guid, "", cb, fmi2False, fmi2False);
    if (!c) return NULL;
    if (api->setup(c, fmi2False, 0.0, 0.0, fmi2True, t_end) != fmi2OK) return NULL;
    if (api->enter(c) != fmi2OK) return NULL;
    return c;
}

/* --run: any native FMU, the inputs of a CSV file (the usage at the top) */
static int run_any(int argc, char **argv)
{
    char path[4096], line[8192];
    lib_t lib;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference vin[MAXV], vout[MAXV];
    double t_end, h, u[MAXV + 1];
    size_t nin, nout;
    long nsteps;
    FILE *f;
    if (argc != 10) {
        fprintf(stderr, "usage: %s --run <fmu dir> <model> <guid> <t_end> <h> <in.csv> "
                "<input vrs> <output vrs>\n", argv[0]);
        return 2;
    }
    t_end = atof(argv[5]);
    h = atof(argv[6]);
    nsteps = (long)(t_end / h + 0.5);
    nin = parse_vrs(argv[8], vin, MAXV);
    nout = parse_vrs(argv[9], vout, MAXV);
    f = fopen(argv[7], "r");
    if (!f || !fgets(line, sizeof line, f)) {   /* the header */
        fprintf(stderr, "cannot read %s\n", argv[7]);
        if (f) fclose(f);
        return 2;
    }
    snprintf(path, sizeof path, "%s/" BINARY_OF, argv[2], argv[3]);
    {
        api_t api;
        int rc;
        fmi2Component c;
        double y[MAXV];
        size_t i;
        long k;
        /* the input file is closed on every way out (exit statuses as before) */
        if (!(c = open_fmu(path, argv[4], t_end, &cb, &lib, &api, &rc))) {
            fclose(f);
            return rc;
        }
        if (api.exit_(c) != fmi2OK) {
            fclose(f);
            return 3;
        }
        for (k = 0; k <= nsteps; k++) {
            double t = (double)k * h;
            if (k > 0) {
                fmi2Status st = api.step(c, (double)(k - 1) * h, h, fmi2True);
                if (st != fmi2OK && st != fmi2Warning) {
                    fclose(f);
                    return 4;
                }
            }
            if (api.getr(c, vout, nout, y) != fmi2OK) {
                fclose(f);
                return 4;
            }
            printf("%.17g", t);
            for (i = 0; i < nout; i++) printf(",%.17g", y[i]);
            printf("\n");
            if (k == nsteps) break;
            /* the inputs at t_k, held over the step */
            for (i = 0; i <= nin; i++)
                if (fscanf(f, i ? ",%lf" : "%lf", &u[i]) != 1) {
                    fprintf(stderr, "%s: row %ld is short\n", argv[7], k + 1);
                    fclose(f);
                    return 2;
                }
            if (nin && api.setr(c, vin, nin, u + 1) != fmi2OK) {
                fclose(f);
                return 4;
            }
        }
        api.term(c);
        api.freei(c);
    }
    fclose(f);
    lib_close(lib);
    return 0;
}

int main(int argc, char **argv)
{
    char path[4096];
    lib_t lib;
    double t_end, h, psidot0, *u = NULL;
    long nsteps, nu = 0;
    int quiet;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    const fmi2ValueReference vr_out[3] = {TW_VR_psi, TW_VR_W_slip, TW_VR_P_slip};
    const fmi2ValueReference vr_in[3] = {TW_VR_v_hitch_x, TW_VR_v_hitch_y, TW_VR_a_hitch_y};
    fmi2ValueReference vr_pd = TW_VR_psidot0;
    if (argc > 1 && strcmp(argv[1], "--run") == 0) return run_any(argc, argv);
    if (argc < 5) {
        fprintf(stderr, "usage: %s <fmu dir> <t_end> <h> <psidot0> [inputs.csv|-] [quiet]\n",
                argv[0]);
        return 2;
    }
    t_end = atof(argv[2]);
    h = atof(argv[3]);
    psidot0 = atof(argv[4]);
    quiet = argc > 6 && strcmp(argv[6], "quiet") == 0;
    nsteps = (long)(t_end / h + 0.5);
    if (argc > 5 && strcmp(argv[5], "-") != 0) {
        FILE *f = fopen(argv[5], "r");
        if (!f) {
            fprintf(stderr, "cannot open %s\n", argv[5]);
            return 2;
        }
        u = (double *)malloc(3 * sizeof(double) * (size_t)nsteps);
        while (nu < nsteps && fscanf(f, "%lf,%lf,%lf", &u[3 * nu], &u[3 * nu + 1],
                                     &u[3 * nu + 2]) == 3)
            nu++;
        fclose(f);
        if (nu != nsteps) {
            fprintf(stderr, "%s: %ld input rows, %ld needed\n", argv[5], nu, nsteps);
            return 2;
        }
    }
    snprintf(path, sizeof path, "%s/" BINARY, argv[1]);
    {
        api_t api;
        int rc;
        fmi2Component c;
        double t0, t1, y[3];
        long k;
        if (!(c = open_fmu(path, TW_GUID, t_end, &cb, &lib, &api, &rc))) return rc;
        if (api.setr(c, &vr_pd, 1, &psidot0) != fmi2OK) return 3;
        if (api.exit_(c) != fmi2OK) return 3;
        t0 = now();
        for (k = 0; k < nsteps; k++) {
            double t = (double)k * h;
            fmi2Status st;
            if (u && api.setr(c, vr_in, 3, &u[3 * k]) != fmi2OK) return 4;
            st = api.step(c, t, h, fmi2True);
            if (st != fmi2OK && st != fmi2Warning) return 4;   /* Warning: a step done */
            if (api.getr(c, vr_out, 3, y) != fmi2OK) return 4;
            if (!quiet) printf("%.17g,%.17g,%.17g,%.17g\n", (double)(k + 1) * h, y[0], y[1], y[2]);
        }
        t1 = now();
        fprintf(stderr, "wall %.6f s\n", t1 - t0);
        api.term(c);
        api.freei(c);
    }
    lib_close(lib);
    free(u);
    return 0;
}
