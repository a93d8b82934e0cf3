/* One instance of a standalone FMU, shared by its FMI 2.0 and FMI 3.0 layers
 * (fmi2Functions.c, fmi3Functions.c): the variables by value reference, the mode, the
 * logger, the prepared model and its state, saved states. This plumbing is the same for
 * every model (as in the Modelica Reference FMUs); a model's own part is its fmu_model.h,
 * found on the include path of its build: its variable tables (MODEL_PARAMETERS,
 * MODEL_INPUTS, MODEL_OUTPUTS), its types and its functions (prepare, tolerance,
 * initialize, step, outputs, time, check_state), e.g. the crane's (fmi/crane/fmu_model.h,
 * over its core crane.h) or the anti-sway controller's (control/fmu_model.h). */
#ifndef CRANE_FMU_INSTANCE_H
#define CRANE_FMU_INSTANCE_H

#include <stddef.h>

#include "fmu_model.h"

typedef enum { INST_OK = 0, INST_WARNING = 1, INST_DISCARD = 2, INST_ERROR = 3, INST_FATAL = 4 } inst_status;

/* The FMI life cycle, as far as co-simulation without event mode has one. */
typedef enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEP, MODE_TERMINATED } inst_mode;

/* The layer's logger: message is plain text (the layer adapts it to its FMI version). */
typedef void inst_logger(void *layer_env, const char *instance_name, inst_status status,
                         const char *category, const char *message);

/* What differs between the FMI versions in messages and state names. */
typedef struct {
    const char *prefix;            /* "fmi2" or "fmi3": FMI function names are prefix + name */
    const char *kind[3];           /* type names of CRANE_REAL, CRANE_INTEGER, CRANE_BOOLEAN */
    const char *exit_init;         /* the function that ends initialization mode */
    long time_vr;                  /* value reference of the independent variable time, or -1 */
} inst_dialect;

/* Where a value reference points: CLASS_PAR, CLASS_IN or CLASS_OUT, and the index there. */
enum { CLASS_NONE = -1, CLASS_PAR = 0, CLASS_IN = 1, CLASS_OUT = 2 };

typedef struct instance {
    char *name;
    const inst_dialect *dialect;
    inst_logger *logger;
    void *logger_env;
    int logging_on;
    inst_mode mode;
    double t0;                         /* start time (s) */
    double tolerance;                  /* the importer's relative tolerance, 0: the core's */
    double par[MODEL_NPAR];            /* parameter values, in MODEL_PARAMETERS' order */
    double in[MODEL_NIN];              /* inputs (m/s2), in MODEL_INPUTS' order */
    double out[MODEL_NOUT];            /* outputs, in MODEL_OUTPUTS' order; NaN before initialization */
    /* the model prepared from model_par and its state initialized at model_t0 (ready), or
     * nothing yet (!ready) */
    int ready;
    double model_par[MODEL_NPAR];
    double model_t0;
    double model_tolerance;            /* the tolerance the model was prepared with */
    model_t *model;
    model_state_t *state;
    unsigned log_categories;           /* bit i: category i of instance_categories enabled */
    signed char vr_class[MODEL_NVARS]; /* CLASS_* of each value reference */
    short vr_index[MODEL_NVARS];       /* its index in par, in or out */
} instance;

/* A saved state (fmi2FMUstate, fmi3FMUState): everything that instance_set_state puts back. */
typedef struct inst_saved inst_saved;

instance *instance_new(const char *name, const inst_dialect *dialect, inst_logger *logger,
                       void *logger_env, int logging_on);
void instance_free(instance *inst);

/* Log a message of this status (warnings and errors always, others when logging is on). */
void instance_log(instance *inst, inst_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* Log an error and return INST_ERROR. */
inst_status instance_error(instance *inst, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
const char *instance_mode_name(inst_mode mode);

/* The log categories of the modelDescription, in order (NULL-terminated). */
extern const char *const instance_categories[];
/* fmi2SetDebugLogging, fmi3SetDebugLogging: n = 0 means every category. */
inst_status instance_set_debug_logging(instance *inst, const char *fn, int logging_on, size_t n,
                                       const char *const categories[]);

/* Values of variables of kind `kind` (crane_kind), as doubles; fn names the FMI function. */
inst_status instance_get(instance *inst, const char *fn, int kind, const unsigned *vr, size_t n,
                         double *values);
inst_status instance_set(instance *inst, const char *fn, int kind, const unsigned *vr, size_t n,
                         const double *values);
/* A call with value references of a type this FMU has no variable of (String, Int8, ...):
 * always an error, naming the variable's real type or the unknown reference. */
inst_status instance_wrong_type(instance *inst, const char *fn, const char *type,
                                const unsigned *vr, size_t n);

inst_status instance_setup(instance *inst, const char *fn, double start_time);
/* The importer's tolerance (toleranceDefined, tolerance of fmi2SetupExperiment and
 * fmi3EnterInitializationMode): the integrator's relative tolerance from initialization on
 * (the model's model_set_tolerance: outside its range a warning and the clamped value). */
inst_status instance_set_tolerance(instance *inst, const char *fn, int defined, double tolerance);
inst_status instance_enter_initialization(instance *inst, const char *fn);
inst_status instance_exit_initialization(instance *inst, const char *fn);
/* A communication step [t, t + h]; *t_reached is the time of the state afterwards. */
inst_status instance_do_step(instance *inst, const char *fn, double t, double h,
                             double *t_reached);
/* the instance's time (s): its state's, or the start time before there is one */
double instance_time(const instance *inst);
inst_status instance_terminate(instance *inst, const char *fn);
inst_status instance_reset(instance *inst, const char *fn);

/* Saved states: *saved is NULL (a new one is made) or one made here before (overwritten). */
inst_status instance_get_state(instance *inst, const char *fn, inst_saved **saved);
inst_status instance_set_state(instance *inst, const char *fn, const inst_saved *saved);
void instance_free_state(inst_saved *saved);
size_t instance_serialized_size(void);
inst_status instance_serialize(instance *inst, const char *fn, const inst_saved *saved,
                               unsigned char *bytes, size_t size);
inst_status instance_deserialize(instance *inst, const char *fn, const unsigned char *bytes,
                                 size_t size, inst_saved **saved);

#endif
