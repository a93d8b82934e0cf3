/* The FMI 2.0 co-simulation functions of the standalone crane FMU: a thin layer that maps
 * each call onto the instance (instance.c) over the crane's C core (crane.h). The FMI
 * headers are the official ones, taken at build time from an installed package (fmpy's
 * c-code/). CRANE_FMU_GUID is the modelDescription's guid, defined by the build. */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"

#ifndef CRANE_FMU_GUID
#error "CRANE_FMU_GUID (the modelDescription's guid) must be defined by the build"
#endif

static const inst_dialect FMI2 = {"fmi2", {"Real", "Integer", "Boolean"},
                                  "fmi2ExitInitializationMode", -1};

#define INST ((instance *)c)
#define CHECK_INSTANCE \
    if (!c) return fmi2Error
#define STACK_VALUES 128

/* The importer's logger: its message is a printf format, so a '%' of ours is doubled. */
static void log_fmi2(void *env, const char *name, inst_status status, const char *category,
                     const char *message)
{
    const fmi2CallbackFunctions *cb = env;
    char text[4096];
    size_t k = 0;
    for (const char *p = message; *p && k + 2 < sizeof text; p++) {
        if (*p == '%') text[k++] = '%';
        text[k++] = *p;
    }
    text[k] = 0;
    cb->logger(cb->componentEnvironment, name, (fmi2Status)status, category, text);
}

/* ------------------------------------------------------------------ common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_set_debug_logging(INST, "fmi2SetDebugLogging", loggingOn,
                                                  nCategories, categories);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation;   /* the FMU needs no resources */
    (void)visible;
    fmi2CallbackFunctions *cb = calloc(1, sizeof *cb);
    if (!cb) return NULL;
    if (functions) *cb = *functions;
    instance *inst = instance_new(instanceName, &FMI2, cb->logger ? log_fmi2 : NULL, cb, loggingOn);
    if (!inst) {
        free(cb);
        return NULL;
    }
    const char *problem = NULL;
    if (fmuType != fmi2CoSimulation)
        problem = "this FMU is for co-simulation (fmi2CoSimulation) only";
    else if (!fmuGUID || strcmp(fmuGUID, CRANE_FMU_GUID) != 0)
        problem = "the GUID is not this FMU's (was the modelDescription.xml of another build read?)";
    if (problem) {
        instance_error(inst, "fmi2Instantiate: %s; expected GUID %s, got %s", problem,
                       CRANE_FMU_GUID, fmuGUID ? fmuGUID : "(null)");
        instance_free(inst);
        free(cb);
        return NULL;
    }
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    if (!c) return;
    void *cb = INST->logger_env;
    instance_free(INST);
    free(cb);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK_INSTANCE;
    const inst_status status = instance_setup(INST, "fmi2SetupExperiment", startTime);
    if (status != INST_OK) return (fmi2Status)status;
    return (fmi2Status)instance_set_tolerance(INST, "fmi2SetupExperiment", toleranceDefined,
                                              tolerance);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_enter_initialization(INST, "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_exit_initialization(INST, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_terminate(INST, "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component c)
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_reset(INST, "fmi2Reset");
}

/* ------------------------------------------------------------------ variables */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_get(INST, "fmi2GetReal", CRANE_REAL, vr, nvr, value);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_set(INST, "fmi2SetReal", CRANE_REAL, vr, nvr, value);
}

/* Integer and Boolean values pass through the instance as doubles (whole numbers). */
static fmi2Status get_as(fmi2Component c, const char *fn, int kind, const fmi2ValueReference vr[],
                         size_t nvr, fmi2Integer *ints)
{
    double stack[STACK_VALUES], *values = nvr <= STACK_VALUES ? stack : malloc(nvr * sizeof *values);
    if (!values) return (fmi2Status)instance_error(INST, "%s: out of memory", fn);
    const inst_status status = instance_get(INST, fn, kind, vr, nvr, values);
    if (status <= INST_WARNING)
        for (size_t i = 0; i < nvr; i++) ints[i] = (fmi2Integer)values[i];
    if (values != stack) free(values);
    return (fmi2Status)status;
}

static fmi2Status set_as(fmi2Component c, const char *fn, int kind, const fmi2ValueReference vr[],
                         size_t nvr, const fmi2Integer *ints)
{
    double stack[STACK_VALUES], *values = nvr <= STACK_VALUES ? stack : malloc(nvr * sizeof *values);
    if (!values) return (fmi2Status)instance_error(INST, "%s: out of memory", fn);
    for (size_t i = 0; i < nvr; i++) values[i] = ints[i];
    const inst_status status = instance_set(INST, fn, kind, vr, nvr, values);
    if (values != stack) free(values);
    return (fmi2Status)status;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    CHECK_INSTANCE;
    return get_as(c, "fmi2GetInteger", CRANE_INTEGER, vr, nvr, value);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    CHECK_INSTANCE;
    return get_as(c, "fmi2GetBoolean", CRANE_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    CHECK_INSTANCE;
    return set_as(c, "fmi2SetInteger", CRANE_INTEGER, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    CHECK_INSTANCE;
    return set_as(c, "fmi2SetBoolean", CRANE_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    (void)value;
    CHECK_INSTANCE;
    return (fmi2Status)instance_wrong_type(INST, "fmi2GetString", "String", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    (void)value;
    CHECK_INSTANCE;
    return (fmi2Status)instance_wrong_type(INST, "fmi2SetString", "String", vr, nvr);
}

/* ------------------------------------------------------------------ states */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_get_state(INST, "fmi2GetFMUstate", (inst_saved **)FMUstate);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_set_state(INST, "fmi2SetFMUstate", FMUstate);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECK_INSTANCE;
    if (FMUstate) {
        instance_free_state(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)FMUstate;
    CHECK_INSTANCE;
    *size = instance_serialized_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_serialize(INST, "fmi2SerializeFMUstate", FMUstate,
                                          (unsigned char *)serializedState, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_deserialize(INST, "fmi2DeSerializeFMUstate",
                                            (const unsigned char *)serializedState, size,
                                            (inst_saved **)FMUstate);
}

/* ------------------------------------------------------------------ co-simulation */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    double reached;
    CHECK_INSTANCE;
    return (fmi2Status)instance_do_step(INST, "fmi2DoStep", currentCommunicationPoint,
                                        communicationStepSize, &reached);
}

/* What this FMU does not offer (its modelDescription says so): an error that says it. */
static fmi2Status unsupported(fmi2Component c, const char *fn, const char *why)
{
    CHECK_INSTANCE;
    return (fmi2Status)instance_error(INST, "%s: not supported: %s", fn, why);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives",
                       "canInterpolateInputs is false (inputs are held over a step)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return unsupported(c, "fmi2CancelStep", "fmi2DoStep always completes before it returns");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s, (void)value;
    return unsupported(c, "fmi2GetStatus", "fmi2DoStep always completes before it returns");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    CHECK_INSTANCE;
    if (s != fmi2LastSuccessfulTime)
        return unsupported(c, "fmi2GetRealStatus", "only fmi2LastSuccessfulTime is known");
    *value = instance_time(INST);   /* doStep is synchronous */
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s, (void)value;
    return unsupported(c, "fmi2GetIntegerStatus", "fmi2DoStep always completes before it returns");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)s, (void)value;
    return unsupported(c, "fmi2GetBooleanStatus", "fmi2DoStep always completes before it returns");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s, (void)value;
    return unsupported(c, "fmi2GetStringStatus", "fmi2DoStep always completes before it returns");
}
