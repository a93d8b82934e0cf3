/* The crane's part of its standalone FMUs (instance.h): its variables and its model, the
 * C core crane.h, under the names the shared FMI plumbing calls. */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include <stdio.h>

#include "crane.h"

#define MODEL_NPAR CRANE_NPAR
#define MODEL_NIN CRANE_NIN
#define MODEL_NOUT CRANE_NOUT
#define MODEL_NVARS CRANE_NVARS
#define MODEL_PARAMETERS CRANE_PARAMETERS
#define MODEL_INPUTS CRANE_INPUTS
#define MODEL_OUTPUTS CRANE_OUTPUTS
/* the first 32 bytes of a serialized state */
#define MODEL_MAGIC "ElasticDualTrolleyCrane state\n"

typedef crane_model model_t;
typedef crane_state model_state_t;

static inline size_t model_size(void) { return crane_model_size(); }
static inline size_t model_state_size(void) { return crane_state_size(); }
static inline int model_prepare(model_t *m, const double *par, crane_message *msg)
{
    return crane_prepare(m, par, msg);
}
/* the importer's tolerance (m NULL: only the check) */
static inline int model_set_tolerance(model_t *m, double tolerance, crane_message *msg)
{
    return crane_set_relative_tolerance(m, tolerance, msg);
}
static inline int model_initialize(const model_t *m, double t0, model_state_t *s, crane_message *msg)
{
    return crane_initialize(m, t0, s, msg);
}
/* the communication step [t, t + h] */
static inline int model_step(model_t *m, model_state_t *s, double t, double h, const double *in,
                             double *out, crane_message *msg)
{
    return crane_step(m, s, t + h, in, out, msg);
}
static inline int model_outputs(const model_t *m, const model_state_t *s, double *out, crane_message *msg)
{
    return crane_outputs(m, s, out, msg);
}
static inline double model_time(const model_state_t *s) { return crane_time(s); }
static inline int model_check_state(const model_t *m, const model_state_t *s, crane_message *msg)
{
    return crane_check_state(m, s, msg);
}
/* what the log says of a prepared model: its size, its integrator, and the option that
 * changes it (README, "Options that change the model") when it is on */
static inline void model_summary(const model_t *m, const double *par, char *text, size_t size)
{
    double info[5];
    crane_solver_info(m, info);
    const int n = snprintf(text, size, "girder.modes = %g, rope.modes = %g, %s method",
                           par[CRANE_PAR_GIRDER_MODES], par[CRANE_PAR_ROPE_MODES],
                           info[0] == 2 ? "stiff" : "explicit");
    if (info[3] > 0 && n > 0 && (size_t)n < size)
        snprintf(text + n, size - (size_t)n, ", modes.dampAbove = %g Hz damps %g modes, from "
                 "%.3g Hz up", par[CRANE_PAR_MODES_DAMPABOVE], info[3], info[4]);
}

#endif
