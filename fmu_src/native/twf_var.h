/* twf_var.h: a row of a native FMU's variable table (the generated tw_vars.h of the
 * towed wheel, tv_vars.h of the towing vehicle); the generic half of the FMI wrappers
 * (tw_fmu.c) reads every model's table through it. */
#ifndef TWF_VAR_H
#define TWF_VAR_H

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

#endif
