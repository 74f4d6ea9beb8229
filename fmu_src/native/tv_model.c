/* tv_model.c: TowingVehicleNative behind the model interface of tw_fmu.h: the variable
 * table tv_vars.h and the car tvcore.  The inputs delta, a_cmd, F_hitch_x, F_hitch_y
 * held over a step; the 30 parameters of PlanarCarParams; the outputs of
 * towedwheel.vehicle.planar.OUTPUTS, before initialisation those of the vehicle at its
 * initial state (as TowingVehicle.fmu: a master that transfers values in
 * initialisation mode hands the trailer the right hitch speed).  No String parameters,
 * no structural parameter.  No physics (tvcore.c).
 */
#include <stdio.h>

#include "tv_vars.h"
#include "tvcore.h"
#include "tw_fmu.h"

/* the value references of the parameters, in tv_params' order */
static const int PAR_VR[TV_NPAR] = {
    TV_VR_m_car, TV_VR_I_z, TV_VR_a_f, TV_VR_b_r, TV_VR_C_f, TV_VR_C_r, TV_VR_mu, TV_VR_mf_C,
    TV_VR_mf_E, TV_VR_sigma_alpha, TV_VR_c_vlow, TV_VR_v_low, TV_VR_d_hitch, TV_VR_U0,
    TV_VR_X0, TV_VR_Y0, TV_VR_psi_c0, TV_VR_manoeuvre, TV_VR_delta0, TV_VR_a_cmd0,
    TV_VR_turn_start, TV_VR_turn_angle, TV_VR_brake_start, TV_VR_brake_decel,
    TV_VR_lane_offset, TV_VR_lane_change_length, TV_VR_lane_hold_length, TV_VR_lane_start,
    TV_VR_k_speed, TV_VR_h_max};

static void params_of(const double *val, tv_params *p)
{
    int i;
    for (i = 0; i < TV_NPAR; i++) p->p[i] = val[PAR_VR[i]];
}

static int build(const double *val, char str[TWF_NSTR][TWF_STR], double t0, void **out,
                 char *err)
{
    tv_params p;
    (void)str;
    params_of(val, &p);
    *out = tv_core_create(&p, t0, err, TWF_MSG);
    return *out ? TWF_OK : TWF_ERROR;
}

static void core_free(void *core) { tv_core_free((tv_core *)core); }

static int do_step(void *core, const double *val, double t, double h)
{
    (void)t;   /* the car's clock is its own step counter (tvcore.h) */
    return tv_do_step((tv_core *)core, h, val[TV_VR_delta], val[TV_VR_a_cmd],
                      val[TV_VR_F_hitch_x], val[TV_VR_F_hitch_y]) == TV_OK ? TWF_OK
                                                                           : TWF_DISCARD;
}

static const char *message(const void *core) { return tv_message((const tv_core *)core); }
static double comm_time(const void *core) { return tv_time((const tv_core *)core); }

static double output(const void *core, const double *val, double t0, unsigned vr)
{
    int k = TV_VARS[vr].yidx;
    double out[TV_NOUT];
    tv_params p;
    if (core) return tv_outputs((const tv_core *)core)[k];
    /* before initialisation: the vehicle at its initial state (0 if the parameters are
     * not valid yet; initialisation then says why) */
    params_of(val, &p);
    return tv_initial_outputs(&p, t0, out, NULL, 0) == TV_OK ? out[k] : 0.0;
}

static size_t state_size(const void *core)
{
    (void)core;
    return TV_STATE_SIZE;
}

static double *state(void *core) { return tv_state((tv_core *)core); }

static unsigned long core_n(const void *core)
{
    (void)core;
    return 0;
}

static int check_header(unsigned long n, unsigned long long nst, char *why)
{
    if (n != 0 || nst != (unsigned long long)TV_STATE_SIZE)
        return snprintf(why, TWF_MSG, "header fields n = %lu, nst = %llu: the vehicle's "
                        "state has n = 0, nst = %d (layout %d)", n, nst, TV_STATE_SIZE,
                        TV_STATE_LAYOUT), TWF_ERROR;
    return TWF_OK;
}

static int check_state(void *core, const double *val, const double *st, char *why)
{
    (void)val;
    return tv_check_state((const tv_core *)core, st, why, TWF_MSG) == TV_OK ? TWF_OK
                                                                            : TWF_ERROR;
}

static size_t max_nst(void) { return TV_STATE_SIZE; }

const twf_model TWF_MODEL = {
    "TowingVehicleNative", TV_GUID, "TVNSTATE", TV_STATE_LAYOUT, TV_VARS, TV_NVARS, 0, 0, -1,
    max_nst, NULL, NULL, build, core_free, do_step, message, comm_time, output,
    state_size, state, core_n, check_header, NULL, check_state, NULL, NULL};
