/* The anti-sway controller's part of its standalone FMUs (the shared FMI plumbing,
 * instance.h): its variables (ctl_config.h) and the controller of control.h. */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include <stdio.h>

#include "control.h"

#define MODEL_NPAR CTL_NPAR
#define MODEL_NIN CTL_NIN
#define MODEL_NOUT CTL_NOUT
#define MODEL_NVARS CTL_NVARS
#define MODEL_PARAMETERS CTL_PARAMETERS
#define MODEL_INPUTS CTL_INPUTS
#define MODEL_OUTPUTS CTL_OUTPUTS
#define MODEL_MAGIC "AntiSwayController state\n"

typedef ctl_model model_t;
typedef ctl_state model_state_t;

static inline size_t model_size(void) { return ctl_model_size(); }
static inline size_t model_state_size(void) { return ctl_state_size(); }
static inline int model_prepare(model_t *m, const double *par, crane_message *msg)
{
    return ctl_prepare(m, par, msg);
}
/* the importer's tolerance: the controller integrates nothing, so it only says so */
static inline int model_set_tolerance(model_t *m, double tolerance, crane_message *msg)
{
    (void)m;
    char text[32];
    snprintf(msg->text, sizeof msg->text, "tolerance %s not used: the controller integrates nothing",
             ctl_real_text(text, sizeof text, tolerance));
    return CRANE_OK;
}
static inline int model_initialize(const model_t *m, double t0, model_state_t *s, crane_message *msg)
{
    return ctl_initialize(m, t0, s, msg);
}
/* the communication step [t, t + h]: a sample (ctl_step checks h) */
static inline int model_step(model_t *m, model_state_t *s, double t, double h, const double *in,
                             double *out, crane_message *msg)
{
    (void)t;
    return ctl_step(m, s, h, in, out, msg);
}
static inline int model_outputs(const model_t *m, const model_state_t *s, double *out, crane_message *msg)
{
    return ctl_outputs(m, s, out, msg);
}
static inline double model_time(const model_state_t *s) { return ctl_time(s); }
static inline int model_check_state(const model_t *m, const model_state_t *s, crane_message *msg)
{
    return ctl_check_state(m, s, msg);
}
static inline void model_summary(const model_t *m, const double *par, char *text, size_t size)
{
    (void)m;
    static const char *const modes[] = {"", "lqr", "zvd", "trapezoid"};
    const int mode = (int)par[CTL_PAR_MODE];
    snprintf(text, size, "mode = %s, sampleTime = %g s", mode >= 1 && mode <= 3 ? modes[mode] : "?",
             par[CTL_PAR_SAMPLETIME]);
}

#endif
