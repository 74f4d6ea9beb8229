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
 * t_end in (0, 1e9] s, h in (0, t_end], at most 1e9 steps, psidot0 a finite number (its
 * range the FMU's); anything else a one-line error naming it, exit status 2.
 * inputs.csv: one line "v_hitch_x,v_hitch_y,a_hitch_y" per communication step (held over
 * [t_k, t_k + h); a_hitch_x stays 0; blank lines skipped, any other line not of three
 * numbers an error naming it; rows beyond the round(t_end/h) steps are not read, as
 * fmpy's input table beyond stop_time);
 * "-": the defaults.  "quiet": no CSV, only the timing (the outputs are still read).
 *
 * Any native FMU of the project (the FMI cross-check runs, towedwheel.fmu_build.cross_check):
 *     ./host --run <unzipped FMU dir> <model identifier> <guid> <t_end> <h> <in.csv>
 *            <input vrs> <output vrs>
 * with the parameters at their defaults; in.csv: a header line, then "t,u_1,..,u_m" at
 * t = k h for k = 0 .. (the inputs of the comma-separated value references <input vrs>,
 * set at t_k and held over the step); prints "t,y_1,..,y_n" (the outputs <output vrs>)
 * at t = 0 and after every step; a row whose t is not k h (within 1e-9 relative: rows
 * unsorted, repeated or missing) is an error naming it; rows after the last step's are
 * not read.
 * Exit statuses: 0 done, 2 the arguments, the input file or the binary, 3 the FMU's
 * set-up, 4 a step or a get that failed, 5 the output could not be written (stdout).
 */
#define _POSIX_C_SOURCE 200809L
#include <float.h>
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

/* "1,2,3" -> vr[0..]: the count, or -1 with a one-line error (a value that is not a
 * decimal value reference, an empty item, more than max) */
static long parse_vrs(const char *what, const char *s, fmi2ValueReference *vr, size_t max)
{
    size_t n = 0;
    const char *p = s;
    char *end;
    if (!*p) return 0;
    for (;;) {
        unsigned long v;
        if (*p < '0' || *p > '9' || n == max) break;
        v = strtoul(p, &end, 10);
        if (v > 0xffffffffUL) break;
        vr[n++] = (fmi2ValueReference)v;
        if (*end == '\0') return (long)n;
        if (*end != ',') break;
        p = end + 1;
    }
    fprintf(stderr, "%s = '%s' is not a list of at most %lu comma-separated value "
            "references (decimal integers in [0, 4294967295])\n", what, s,
            (unsigned long)max);
    return -1;
}

/* s in full a number (strtod) in [lo, hi] (lo excluded where lo_open): 0 and *out, or
 * -1 with a one-line error naming the value and the range (NaN is in no range) */
static int parse_num(const char *what, const char *s, double lo, int lo_open, double hi,
                     double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || !(lo_open ? v > lo : v >= lo) || !(v <= hi)) {
        if (lo == -DBL_MAX && hi == DBL_MAX)
            fprintf(stderr, "%s = '%s' is not a finite number\n", what, s);
        else
            fprintf(stderr, "%s = '%s' is not a number in %c%.17g, %.17g]\n", what, s,
                    lo_open ? '(' : '[', lo, hi);
        return -1;
    }
    *out = v;
    return 0;
}

#define ABS(x) ((x) < 0 ? -(x) : (x))
#define MAX_STEPS 1000000000L   /* fits a 32-bit long (Windows) */

/* t_end in (0, 1e9] s, h in (0, t_end], the steps round(t_end/h) in [1, MAX_STEPS]:
 * 0 and *nsteps, or -1 with a one-line error */
static int parse_times(const char *s_end, const char *s_h, double *t_end, double *h,
                       long *nsteps)
{
    double k;
    if (parse_num("t_end", s_end, 0.0, 1, 1e9, t_end) != 0) return -1;
    if (parse_num("h", s_h, 0.0, 1, *t_end, h) != 0) return -1;
    k = *t_end / *h + 0.5;
    if (!(k < (double)MAX_STEPS + 1.0)) {
        fprintf(stderr, "t_end/h = %.17g/%.17g = %.6g steps: at most %ld\n", *t_end, *h,
                k - 0.5, MAX_STEPS);
        return -1;
    }
    *nsteps = (long)k;
    return 0;
}

/* a CSV line: exactly n comma-separated numbers (blanks around them allowed): 1; a
 * blank line: 0; anything else: -1 */
static int parse_row(const char *line, double *u, size_t n)
{
    const char *p = line;
    char *end;
    size_t i;
    while (*p == ' ' || *p == '\t') p++;
    if (*p == '\n' || *p == '\r' || *p == '\0') return 0;
    for (i = 0; i < n; i++) {
        u[i] = strtod(p, &end);
        if (end == p) return -1;
        p = end;
        while (*p == ' ' || *p == '\t') p++;
        if (i + 1 < n) {
            if (*p != ',') return -1;
            p++;
        }
    }
    while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') p++;
    return *p == '\0' ? 1 : -1;
}

/* the next non-blank row of f into u[0..n): 1, 0 at the end of the file, -1 with a
 * one-line error naming the file, the row (1-based line number) and what is wrong */
static int read_row(FILE *f, const char *name, long *line_no, double *u, size_t n)
{
    char line[8192];
    while (fgets(line, sizeof line, f)) {
        int r;
        size_t len = strlen(line);
        ++*line_no;
        if (len == sizeof line - 1 && line[len - 1] != '\n') {
            fprintf(stderr, "%s: line %ld is longer than %lu characters\n", name, *line_no,
                    (unsigned long)(sizeof line - 2));
            return -1;
        }
        r = parse_row(line, u, n);
        if (r == 0) continue;
        if (r < 0) {
            line[strcspn(line, "\r\n")] = '\0';
            fprintf(stderr, "%s: line %ld '%.200s' is not %lu comma-separated numbers\n",
                    name, *line_no, line, (unsigned long)n);
        }
        return r;
    }
    return 0;
}

/* stdout written in full (a full disk, a closed pipe): 0, else 5 with a message */
static int check_stdout(void)
{
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fprintf(stderr, "writing the output (stdout) failed\n");
        return 5;
    }
    return 0;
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
    double t_end, h;
    long nin, nout, nsteps, line_no = 1;
    FILE *f;
    if (argc != 10) {
        fprintf(stderr, "usage: %s --run <fmu dir> <model> <guid> <t_end> <h> <in.csv> "
                "<input vrs> <output vrs>\n", argv[0]);
        return 2;
    }
    if (parse_times(argv[5], argv[6], &t_end, &h, &nsteps) != 0) return 2;
    if ((nin = parse_vrs("<input vrs>", argv[8], vin, MAXV)) < 0) return 2;
    if ((nout = parse_vrs("<output vrs>", argv[9], vout, MAXV)) < 0) return 2;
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
        double y[MAXV], u[MAXV + 1];
        long i, k;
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
            if (api.getr(c, vout, (size_t)nout, y) != fmi2OK) {
                fclose(f);
                return 4;
            }
            printf("%.17g", t);
            for (i = 0; i < nout; i++) printf(",%.17g", y[i]);
            printf("\n");
            if (k == nsteps) break;
            /* the inputs at t_k, held over the step: a row "t_k,u_1,..,u_m" */
            i = read_row(f, argv[7], &line_no, u, (size_t)nin + 1);
            if (i == 0)
                fprintf(stderr, "%s: %ld input rows, %ld needed\n", argv[7], k, nsteps);
            else if (i > 0 && !(ABS(u[0] - t) <= 1e-9 * (t > 1.0 ? t : 1.0))) {
                fprintf(stderr, "%s: line %ld has t = %.17g, the row of step %ld is at t = "
                        "%.17g (k h, within 1e-9 relative)\n", argv[7], line_no, u[0], k, t);
                i = -1;
            }
            if (i <= 0) {
                fclose(f);
                return 2;
            }
            if (nin && api.setr(c, vin, (size_t)nin, u + 1) != fmi2OK) {
                fclose(f);
                return 4;
            }
        }
        api.term(c);
        api.freei(c);
    }
    fclose(f);
    lib_close(lib);
    return check_stdout();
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
    if (argc > 7 || (argc == 7 && strcmp(argv[6], "quiet") != 0)) {
        fprintf(stderr, "usage: %s <fmu dir> <t_end> <h> <psidot0> [inputs.csv|-] [quiet]"
                " (%s)\n", argv[0], argc > 7 ? "too many arguments"
                                                : "the 6th argument can only be 'quiet'");
        return 2;
    }
    if (parse_times(argv[2], argv[3], &t_end, &h, &nsteps) != 0) return 2;
    /* finite here; its range is the FMU's (fmi2Error at initialisation, exit status 3) */
    if (parse_num("psidot0", argv[4], -DBL_MAX, 0, DBL_MAX, &psidot0) != 0) return 2;
    quiet = argc == 7;
    if (argc > 5 && strcmp(argv[5], "-") != 0) {
        FILE *f = fopen(argv[5], "r");
        long cap = 0, line_no = 0;
        int r = 1;
        if (!f) {
            fprintf(stderr, "cannot open %s\n", argv[5]);
            return 2;
        }
        /* grown with the rows read (not nsteps rows up front: a huge t_end/h) */
        while (nu < nsteps) {
            if (nu == cap) {
                double *g;
                cap = cap ? (cap < nsteps / 2 ? 2 * cap : nsteps)
                          : (nsteps < 1024 ? nsteps : 1024);
                if (!(g = (double *)realloc(u, 3 * sizeof(double) * (size_t)cap))) {
                    fprintf(stderr, "%s: no memory for %ld input rows\n", argv[5], cap);
                    r = -1;
                    break;
                }
                u = g;
            }
            if ((r = read_row(f, argv[5], &line_no, &u[3 * nu], 3)) <= 0) break;
            nu++;
        }
        fclose(f);
        if (r < 0) {
            free(u);
            return 2;
        }
        if (nu != nsteps) {
            fprintf(stderr, "%s: %ld input rows, %ld needed\n", argv[5], nu, nsteps);
            free(u);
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
    return check_stdout();
}
