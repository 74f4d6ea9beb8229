/* twf_var.h: a row of a native FMU's variable table (the generated tw_vars.h of the
 * towed wheel, tv_vars.h of the towing vehicle); the generic half of the FMI wrappers
 * (tw_fmu.c) reads every model's table through it. */
#ifndef TWF_VAR_H
#define TWF_VAR_H

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct {
    const char *name;
    int vr;             /* value reference */
    char type;          /* 'R' Real, 'I' Integer, 'B' Boolean, 'S' String */
    char causality;     /* 'i' input, 'p' parameter, 'o' output */
    double lo, hi;      /* valid range (inf: none) */
    int lo_open, hi_open;
    double start;       /* default (Real, Integer, Boolean) */
    const char *start_str; /* default (String) */
    int yidx;           /* outputs: index in the core's outputs, -1 none */
    const char *unit;
    const char *description;
    const char *what;   /* 'name (description, unit)' as in the messages */
    const char *range;  /* the range as printed in messages */
} tw_var;

/* x in the row's range (lo, hi, open or closed at each end): the one range check of the
 * tables (the core's validation, twf_check_value below; the FMU's structural parameters,
 * tw_fmu.c; a state's header, tw_model.c) */
static inline int twf_in_range(const tw_var *v, double x)
{
    int lo = v->lo_open ? (x > v->lo) : (x >= v->lo);
    int hi = v->hi_open ? (x < v->hi) : (x <= v->hi);
    return lo && hi;
}

/* x as %g if that reads back to x, else with the fewest more digits that do (at most
 * 17): towedwheel.fields.format_value, the same text.  A value just outside its range
 * (0.6000000000000001 of an importer's input interpolation against [-0.6, 0.6]) is
 * printed as it is, not as the bound: before the twenty-first session "'delta' = 0.6 is
 * out of range: ... must be in [-0.6, 0.6]". */
static inline void twf_format_value(char *buf, size_t n, double x)
{
    for (int p = 6; p <= 17; ++p) {
        snprintf(buf, n, "%.*g", p, x);
        if (strtod(buf, NULL) == x) return;
    }
}

/* x finite and in the row's range: 1; else 0 and, if err is given, the message in the
 * words of towedwheel.params ("<kind> 'k' = 0 is out of range: k (lateral tyre stiffness
 * per unit length, N/m^2) must be in [1, 1e+10]"; kind "parameter" or "input").  The one
 * check of a value against its row, for the core (twcore.c tw_check_params,
 * tw_check_inputs) and the FMU's parameters (tw_fmu.c). */
static inline int twf_check_value(const tw_var *v, double x, const char *kind, char *err,
                                  size_t errlen)
{
    const char *why = !isfinite(x) ? "is not finite" : !twf_in_range(v, x)
                      ? "is out of range" : NULL;
    if (!why) return 1;
    if (err) {
        char xs[32];
        twf_format_value(xs, sizeof xs, x);
        snprintf(err, errlen, "%s '%s' = %s %s: %s must be in %s", kind, v->name, xs, why,
                 v->what, v->range);
    }
    return 0;
}

#endif
