/* The crane's C core: the whole model (parameter checks, prepared equations, initial
 * states, integration, outputs, energy, saved states), with no Python. Every user of the
 * model calls these functions: the Python package (ctypes), the FMI 2.0 and FMI 3.0 layers
 * of the standalone FMU, the tests.
 *
 * crane_config.h is generated at build time from the variable tables of the Python package
 * (crane/variables.py): the parameter, input and output indices
 * (CRANE_PAR_*, CRANE_IN_*, CRANE_OUT_*), their value references, names, units, ranges and
 * start values. Nothing here restates them.
 *
 * Conventions: all quantities SI. Parameters are passed as one array of doubles indexed by
 * CRANE_PAR_* (Integer and Boolean parameters as whole numbers). Every function returns
 * CRANE_OK (0) or a failure code; on failure it writes a message naming the variable and
 * what to change into *msg and leaves its outputs (model, state, out) as they were.
 */
#ifndef CRANE_H
#define CRANE_H

#include <stddef.h>
#include "crane_config.h"

typedef struct crane_model crane_model;   /* prepared equations of one parameter set */
typedef struct crane_state crane_state;   /* the state in time; plain bytes, copyable */

enum {
    CRANE_OK = 0, CRANE_NONFINITE = 1, CRANE_STEP_UNDERFLOW = 2, CRANE_TOO_MANY_STEPS = 3,
    CRANE_SINGULAR_MASS = 4, CRANE_SINGULAR_CONSTRAINT = 5, CRANE_SWING_OVER = 6,
    CRANE_PROJECTION = 7, CRANE_BAD_INPUT = 8, CRANE_BAD_TIME = 9, CRANE_TROLLEY1_OFF = 10,
    CRANE_TROLLEY2_OFF = 11, CRANE_BAD_PARAMETER = 12, CRANE_NO_STATIC_SOLUTION = 13,
    CRANE_BAD_STATE = 14, CRANE_OUT_OF_RANGE = 15
};

#define CRANE_MESSAGE_SIZE 1024

typedef struct {
    int status;        /* CRANE_OK or the failure code */
    int warning;       /* nonzero: status is CRANE_OK but text holds a warning to log */
    int parameter;     /* CRANE_PAR_* index of the parameter at fault, or -1 */
    char text[CRANE_MESSAGE_SIZE];
} crane_message;

size_t crane_model_size(void);
size_t crane_state_size(void);

/* Check the parameters and prepare the equations (mode-shape integrals, stiffness,
 * solver settings) into m, which must hold crane_model_size() bytes. */
int crane_prepare(crane_model *m, const double *par, crane_message *msg);

/* The initial state at time t0 (equilibrium or undeformed, as the parameters say), with
 * its outputs; s must hold crane_state_size() bytes. May set msg->warning (model range). */
int crane_initialize(const crane_model *m, double t0, crane_state *s, crane_message *msg);

/* One communication step: inputs acc[CRANE_NIN] (m/s2) checked and held constant, the state
 * advanced to t_end, outputs out[CRANE_NOUT] computed there. On failure s and out are
 * unchanged. */
int crane_step(const crane_model *m, crane_state *s, double t_end, const double *acc,
               double *out, crane_message *msg);

/* The outputs at the state s (under the accelerations of its last step). */
int crane_outputs(const crane_model *m, const crane_state *s, double *out, crane_message *msg);

/* Time (s) of a state; whether bytes of crane_state_size() are a state of model m. */
double crane_time(const crane_state *s);
int crane_check_state(const crane_model *m, const crane_state *s, crane_message *msg);

/* The checks of crane_prepare alone; the text of a failure code. */
int crane_check_parameters(const double *par, crane_message *msg);
const char *crane_status_text(int status);

/* The importer's tolerance (FMI's toleranceDefined, tolerance): the integrator's relative
 * tolerance, clamped to [CRANE_RTOL_MIN, CRANE_RTOL_MAX] (then msg->warning is set and
 * msg->text says so), the absolute tolerance scaled with it (the default ratio, 1e-2 in m,
 * rad, m/s, rad/s). Tighter than 1e-12 is round-off for the 8th-order method over many
 * steps; looser than 1e-3 gains nothing (the steps are bounded by the communication step
 * and h_max) and is more error than the model's checks assume. A tolerance that is not a
 * positive number fails (CRANE_BAD_PARAMETER). Call it after crane_prepare; without it the
 * defaults (1e-7, 1e-9) hold. On success msg->text describes what was set. m may be NULL:
 * then only the check and the message. */
#define CRANE_RTOL_MIN 1e-12
#define CRANE_RTOL_MAX 1e-3
int crane_set_relative_tolerance(crane_model *m, double tolerance, crane_message *msg);

/* ---- for the Python package and the tests (not needed by an FMI layer) ---- */

/* integrator tolerances (relative, absolute) and largest step (s); defaults 1e-7, 1e-9, 0.05 */
int crane_set_tolerances(crane_model *m, double rtol, double atol, double h_max);
/* q, q' (n = 2N + 2M + 4 each) and drives (Y - girder.y0, Y', X1, X1', X2, X2') of a state */
void crane_state_vectors(const crane_model *m, const crane_state *s, double *q, double *qd,
                         double *drv);
void crane_make_state(const crane_model *m, double t, const double *q, const double *qd,
                      const double *drv, const double *acc, crane_state *s);
/* the static equilibrium with every coordinate free (no angle held), drives at rest at
 * their initial positions: q (n) and the constraint multiplier; for the linearization */
int crane_free_equilibrium(const crane_model *m, double *q, double *lambda, crane_message *msg);
/* 5 numbers: the integration method (1 explicit, 2 stiff), the highest eigenfrequency
 * (rad/s) at the undeformed state, the coordinate its mode moves most (-1: unknown), and the
 * modes modes.dampAbove damps: how many, the lowest one's frequency (Hz; NaN: none) */
void crane_solver_info(const crane_model *m, double *info);
/* the integrator's counters since initialization, 7 numbers: evaluations of q'', accepted
 * steps, rejected steps, the next step size (s), and the stiff method's Jacobians, LU
 * decompositions and linear solves */
void crane_stats(const crane_state *s, double *stats);
/* mass matrix (n x n), generalized force, constraint gradient and value at a state */
int crane_equations(const crane_model *m, const double *pos, const double *vel,
                    const double *acc, const double *q, const double *qd, double *Mm,
                    double *f, double *Phiq, double *Phi);
/* q'' and the constraint multiplier at a state */
int crane_accelerations(const crane_model *m, const double *pos, const double *vel,
                        const double *acc, const double *q, const double *qd, double *qdd,
                        double *lambda);
/* the drives (Y, Y', X1, X1', X2, X2') tau seconds after drv0 under accelerations acc:
 * positions pos[3] and speeds vel[3] */
void crane_drives_at(const double *drv0, const double *acc, double tau, double *pos,
                     double *vel);
/* lowest and highest position (m) over [0, dt] of a drive at x (m), v (m/s), a (m/s2) */
void crane_drive_range(double x, double v, double a, double dt, double *lo, double *hi);

#endif
