/* tvcore: the compiled nonlinear planar towing vehicle of towedwheel.vehicle.planar
 * (C99, no globals, no allocation after tv_core_create, no Python).
 *
 * The model, its equations and their references are the module docstring of
 * fmu_src/towedwheel/vehicle/planar.py: the single-track car with Magic-Formula axles
 * (Pacejka), first-order relaxation of the slip angles, low-speed damping faded out by
 * v_low, the drive/brake force F_x = m a_cmd (braking does not reverse), the trailer's
 * hitch force, the hitch point d = b_r + d_hitch behind the centre of mass; manoeuvres
 * 0 (inputs), 1 (turn, then a braking stop), 2 (constant delta0, a_cmd0) and 3 (the
 * double lane change at the held speed U0).  RK4 with the inputs held over the
 * communication step, m = max(1, ceil(h/h_max - 1e-9)) sub-steps of dt = h/m.
 *
 * The operations and their order are those of planar.py, so that the two give the same
 * doubles (tests/test_vehicle_native.py); powers through pow() as Python's float and
 * numpy's scalar power do, the path length increment by sqrt(dx^2 + dy^2) in both.
 *
 * One instance (tv_core) keeps apart
 *   - parameters: the 30 of PlanarCarParams in its field order (tv_params), the static
 *     axle loads;
 *   - state: one flat double array `st` (layout below): the eight model states, the
 *     clock t = t_base + i dt with an integer sub-step counter i, the manoeuvre's
 *     phase, the heading turned, the path length, and the outputs of the last step;
 *   - work: the RK4 stages (scratch, no meaning between calls).
 */
#ifndef TVCORE_H
#define TVCORE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#define TV_API __declspec(dllexport)
#else
#define TV_API __attribute__((visibility("default")))
#endif

/* the parameters, in the field order of towedwheel.vehicle.params.PlanarCarParams */
enum {
    TV_P_m_car, TV_P_I_z, TV_P_a_f, TV_P_b_r, TV_P_C_f, TV_P_C_r, TV_P_mu, TV_P_mf_C,
    TV_P_mf_E, TV_P_sigma_alpha, TV_P_c_vlow, TV_P_v_low, TV_P_d_hitch, TV_P_U0, TV_P_X0,
    TV_P_Y0, TV_P_psi_c0, TV_P_manoeuvre, TV_P_delta0, TV_P_a_cmd0, TV_P_turn_start,
    TV_P_turn_angle, TV_P_brake_start, TV_P_brake_decel, TV_P_lane_offset,
    TV_P_lane_change_length, TV_P_lane_hold_length, TV_P_lane_start, TV_P_k_speed,
    TV_P_h_max, TV_NPAR
};

/* the outputs, in the order of towedwheel.vehicle.planar.OUTPUTS */
enum {
    TV_O_X, TV_O_Y, TV_O_psi_c, TV_O_U, TV_O_V, TV_O_r, TV_O_X_hitch, TV_O_Y_hitch,
    TV_O_v_hitch_x, TV_O_v_hitch_y, TV_O_a_hitch_x, TV_O_a_hitch_y, TV_O_v, TV_O_w,
    TV_O_wdot, TV_O_delta_applied, TV_O_a_cmd_applied, TV_O_F_yf, TV_O_F_yr, TV_O_P_hitch,
    TV_O_P_drive, TV_NOUT
};

/* the model states (planar.py's _IX .. _IAR) */
enum { TV_X, TV_Y, TV_PSI, TV_U, TV_V, TV_R, TV_AF, TV_AR, TV_NS };

/* the state array */
enum {
    TV_ST_S = 0,                  /* the TV_NS model states */
    TV_ST_T0 = TV_ST_S + TV_NS,   /* start time, s */
    TV_ST_TBASE,                  /* clock: t = t_base + i dt */
    TV_ST_I,                      /* sub-steps since t_base (exact integer in a double) */
    TV_ST_DT,                     /* the current sub-step dt, s (0 before the first step) */
    TV_ST_K,                      /* communication steps taken */
    TV_ST_TURNED,                 /* manoeuvre 1: heading turned so far, rad */
    TV_ST_PHASE,                  /* manoeuvre 1: 0 straight, 1 turning, 2 straight, 3 brake */
    TV_ST_DIST,                   /* path length of the centre of mass, m */
    TV_ST_OUT,                    /* the TV_NOUT outputs of the last step */
    TV_STATE_SIZE = TV_ST_OUT + TV_NOUT
};
#define TV_STATE_LAYOUT 1

enum { TV_OK = 0, TV_DISCARD = 1, TV_ERROR = 2 };

typedef struct { double p[TV_NPAR]; } tv_params;
typedef struct tv_core tv_core;

/* A vehicle at its initial state (planar.py's PlanarCar(c, t0)); NULL with the reason in
 * err when a parameter is not valid (ranges: the variable table; manoeuvre an integer;
 * the damper resolved by RK4: h_max c_vlow (1/m_car + max(a_f, b_r)^2/I_z) <= 1). */
TV_API tv_core *tv_core_create(const tv_params *p, double t0, char *err, size_t errlen);
TV_API void tv_core_free(tv_core *c);
/* The outputs of tv_core_create's vehicle at its initial state, without an instance
 * (no allocation: what an FMU answers before its initialisation ends); TV_OK, or
 * TV_ERROR with the reason as tv_core_create. */
TV_API int tv_initial_outputs(const tv_params *p, double t0, double out[TV_NOUT], char *err,
                              size_t errlen);
/* the most sub-steps of one doStep (planar.MAX_SUBSTEPS): h <= TV_MAX_SUBSTEPS h_max */
#define TV_MAX_SUBSTEPS 1e7
/* the largest forward speed the sub-step follows (planar.U_RATE_MAX, m/s) */
#define TV_U_RATE_MAX 100.0
/* One communication step of length h with the inputs held (PlanarCar.step): TV_OK, or
 * TV_DISCARD with the state unchanged and a message (a non-finite input, h <= 0, h of
 * more than TV_MAX_SUBSTEPS sub-steps, a step whose state or outputs are not finite). */
TV_API int tv_do_step(tv_core *c, double h, double delta, double a_cmd, double F_hitch_x,
                      double F_hitch_y);
TV_API const char *tv_message(const tv_core *c);
TV_API double *tv_state(tv_core *c);
TV_API const double *tv_outputs(const tv_core *c);
/* the end of the last communication step (t_base + i dt) */
TV_API double tv_time(const tv_core *c);
/* a state array valid for this instance?  TV_OK, or TV_ERROR with the reason */
TV_API int tv_check_state(const tv_core *c, const double *st, char *why, size_t len);

#ifdef __cplusplus
}
#endif
#endif
