/* The FMI 3.0 co-simulation functions of the standalone crane FMU: a thin layer that maps
 * each call onto the instance (instance.c) over the crane's C core (crane.h), beside the
 * FMI 2.0 layer (fmi2Functions.c). The FMI headers are the official ones, taken at build
 * time from an installed package (fmpy's c-code/). CRANE_FMU_TOKEN is the
 * modelDescription's instantiationToken, CRANE_FMU_TIME_VR the value reference of its
 * independent variable time, both defined by the build.
 *
 * Co-simulation without event mode: Float64, Int32 (the mode counts) and Boolean variables;
 * everything the modelDescription does not offer (model exchange, scheduled execution,
 * event mode, clocks, derivatives) is an error that says so. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "instance.h"

#if !defined(CRANE_FMU_TOKEN) || !defined(CRANE_FMU_TIME_VR)
#error "the build defines CRANE_FMU_TOKEN (the instantiationToken) and CRANE_FMU_TIME_VR"
#endif

static const inst_dialect FMI3 = {"fmi3", {"Float64", "Int32", "Boolean"},
                                  "fmi3ExitInitializationMode", CRANE_FMU_TIME_VR};

typedef struct {
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
} fmi3_logger;

#define INST ((instance *)c)
#define CHECK_INSTANCE \
    if (!c) return fmi3Error
#define STACK_VALUES 128

static void log_fmi3(void *env, const char *name, inst_status status, const char *category,
                     const char *message)
{
    (void)name;   /* FMI 3 loggers know their instance by its environment */
    const fmi3_logger *l = env;
    l->log(l->env, (fmi3Status)status, category, message);
}

/* What this FMU does not offer (its modelDescription says so): an error that says it. */
static fmi3Status unsupported(fmi3Instance c, const char *fn, const char *why)
{
    CHECK_INSTANCE;
    return (fmi3Status)instance_error(INST, "%s: not supported: %s", fn, why);
}

/* ------------------------------------------------------------------ common functions */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    CHECK_INSTANCE;
    return (fmi3Status)instance_set_debug_logging(INST, "fmi3SetDebugLogging", loggingOn,
                                                  nCategories, categories);
}

fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    /* no resources, nothing visible; doStep never returns early and makes no intermediate
     * updates (providesIntermediateUpdate is false) */
    (void)resourcePath, (void)visible, (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables, (void)nRequiredIntermediateVariables, (void)intermediateUpdate;
    fmi3_logger *l = malloc(sizeof *l);
    if (!l) return NULL;
    l->log = logMessage;
    l->env = instanceEnvironment;
    instance *inst = instance_new(instanceName, &FMI3, logMessage ? log_fmi3 : NULL, l, loggingOn);
    if (!inst) {
        free(l);
        return NULL;
    }
    const char *problem = NULL;
    if (!instantiationToken || strcmp(instantiationToken, CRANE_FMU_TOKEN) != 0)
        problem = "the instantiationToken is not this FMU's (was the modelDescription.xml of "
                  "another build read?)";
    else if (eventModeUsed)
        problem = "this FMU has no event mode (hasEventMode is false): instantiate it with "
                  "eventModeUsed = false";
    if (problem) {
        instance_error(inst, "fmi3InstantiateCoSimulation: %s; expected token %s, got %s", problem,
                       CRANE_FMU_TOKEN, instantiationToken ? instantiationToken : "(null)");
        instance_free(inst);
        free(l);
        return NULL;
    }
    return inst;
}

/* Other interface types: only a log message through the given logger, then NULL. */
static void refuse_instantiation(const char *fn, fmi3InstanceEnvironment env,
                                 fmi3LogMessageCallback log)
{
    char text[160];
    snprintf(text, sizeof text, "%s: this FMU is for co-simulation only: call "
             "fmi3InstantiateCoSimulation", fn);
    if (log) log(env, fmi3Error, "logStatusError", text);
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    refuse_instantiation("fmi3InstantiateModelExchange", instanceEnvironment, logMessage);
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    refuse_instantiation("fmi3InstantiateScheduledExecution", instanceEnvironment, logMessage);
    return NULL;
}

void fmi3FreeInstance(fmi3Instance c)
{
    if (!c) return;
    void *l = INST->logger_env;
    instance_free(INST);
    free(l);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)stopTimeDefined, (void)stopTime;
    CHECK_INSTANCE;
    const char *fn = "fmi3EnterInitializationMode";
    inst_status status = instance_setup(INST, fn, startTime);
    if (status != INST_OK) return (fmi3Status)status;
    status = instance_set_tolerance(INST, fn, toleranceDefined, tolerance);
    if (status > INST_WARNING) return (fmi3Status)status;
    const inst_status entered = instance_enter_initialization(INST, fn);
    return (fmi3Status)(entered != INST_OK ? entered : status);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    CHECK_INSTANCE;
    return (fmi3Status)instance_exit_initialization(INST, "fmi3ExitInitializationMode");
}

fmi3Status fmi3Terminate(fmi3Instance c)
{
    CHECK_INSTANCE;
    return (fmi3Status)instance_terminate(INST, "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance c)
{
    CHECK_INSTANCE;
    return (fmi3Status)instance_reset(INST, "fmi3Reset");
}

/* ------------------------------------------------------------------ variables */

/* Every variable is a scalar: one value per value reference. */
static int counts_differ(fmi3Instance c, const char *fn, size_t nvr, size_t nValues)
{
    if (nvr == nValues) return 0;
    instance_error(INST, "%s: %zu values for %zu value references (every variable of this FMU "
                   "is a scalar)", fn, nValues, nvr);
    return 1;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
{
    CHECK_INSTANCE;
    if (counts_differ(c, "fmi3GetFloat64", nvr, nValues)) return fmi3Error;
    return (fmi3Status)instance_get(INST, "fmi3GetFloat64", CRANE_REAL, vr, nvr, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    CHECK_INSTANCE;
    if (counts_differ(c, "fmi3SetFloat64", nvr, nValues)) return fmi3Error;
    return (fmi3Status)instance_set(INST, "fmi3SetFloat64", CRANE_REAL, vr, nvr, values);
}

/* Int32 and Boolean values pass through the instance as doubles (whole numbers). */
#define GET_AS(NAME, TYPE, KIND)                                                               \
    fmi3Status NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, TYPE values[],    \
                    size_t nValues)                                                            \
    {                                                                                          \
        CHECK_INSTANCE;                                                                        \
        if (counts_differ(c, #NAME, nvr, nValues)) return fmi3Error;                           \
        double stack[STACK_VALUES], *v = nvr <= STACK_VALUES ? stack : malloc(nvr * sizeof *v); \
        if (!v) return (fmi3Status)instance_error(INST, "%s: out of memory", #NAME);           \
        const inst_status status = instance_get(INST, #NAME, KIND, vr, nvr, v);                \
        if (status <= INST_WARNING)                                                            \
            for (size_t i = 0; i < nvr; i++) values[i] = (TYPE)v[i];                           \
        if (v != stack) free(v);                                                               \
        return (fmi3Status)status;                                                             \
    }

#define SET_AS(NAME, TYPE, KIND)                                                               \
    fmi3Status NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,                  \
                    const TYPE values[], size_t nValues)                                       \
    {                                                                                          \
        CHECK_INSTANCE;                                                                        \
        if (counts_differ(c, #NAME, nvr, nValues)) return fmi3Error;                           \
        double stack[STACK_VALUES], *v = nvr <= STACK_VALUES ? stack : malloc(nvr * sizeof *v); \
        if (!v) return (fmi3Status)instance_error(INST, "%s: out of memory", #NAME);           \
        for (size_t i = 0; i < nvr; i++) v[i] = (double)values[i];                             \
        const inst_status status = instance_set(INST, #NAME, KIND, vr, nvr, v);                \
        if (v != stack) free(v);                                                               \
        return (fmi3Status)status;                                                             \
    }

GET_AS(fmi3GetInt32, fmi3Int32, CRANE_INTEGER)
GET_AS(fmi3GetBoolean, fmi3Boolean, CRANE_BOOLEAN)
SET_AS(fmi3SetInt32, fmi3Int32, CRANE_INTEGER)
SET_AS(fmi3SetBoolean, fmi3Boolean, CRANE_BOOLEAN)

/* Types this FMU has no variable of: an error naming the variable's type. */
#define WRONG_TYPE(NAME, TYPE, TYPENAME)                                                       \
    fmi3Status NAME(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, TYPE values[],    \
                    size_t nValues)                                                            \
    {                                                                                          \
        (void)values, (void)nValues;                                                           \
        CHECK_INSTANCE;                                                                        \
        return (fmi3Status)instance_wrong_type(INST, #NAME, TYPENAME, vr, nvr);                \
    }

WRONG_TYPE(fmi3GetFloat32, fmi3Float32, "Float32")
WRONG_TYPE(fmi3GetInt8, fmi3Int8, "Int8")
WRONG_TYPE(fmi3GetUInt8, fmi3UInt8, "UInt8")
WRONG_TYPE(fmi3GetInt16, fmi3Int16, "Int16")
WRONG_TYPE(fmi3GetUInt16, fmi3UInt16, "UInt16")
WRONG_TYPE(fmi3GetUInt32, fmi3UInt32, "UInt32")
WRONG_TYPE(fmi3GetInt64, fmi3Int64, "Int64")
WRONG_TYPE(fmi3GetUInt64, fmi3UInt64, "UInt64")
WRONG_TYPE(fmi3GetString, fmi3String, "String")
WRONG_TYPE(fmi3SetFloat32, const fmi3Float32, "Float32")
WRONG_TYPE(fmi3SetInt8, const fmi3Int8, "Int8")
WRONG_TYPE(fmi3SetUInt8, const fmi3UInt8, "UInt8")
WRONG_TYPE(fmi3SetInt16, const fmi3Int16, "Int16")
WRONG_TYPE(fmi3SetUInt16, const fmi3UInt16, "UInt16")
WRONG_TYPE(fmi3SetUInt32, const fmi3UInt32, "UInt32")
WRONG_TYPE(fmi3SetInt64, const fmi3Int64, "Int64")
WRONG_TYPE(fmi3SetUInt64, const fmi3UInt64, "UInt64")
WRONG_TYPE(fmi3SetString, const fmi3String, "String")

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)valueSizes, (void)values, (void)nValues;
    CHECK_INSTANCE;
    return (fmi3Status)instance_wrong_type(INST, "fmi3GetBinary", "Binary", vr, nvr);
}

fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes, (void)values, (void)nValues;
    CHECK_INSTANCE;
    return (fmi3Status)instance_wrong_type(INST, "fmi3SetBinary", "Binary", vr, nvr);
}

fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[])
{
    (void)values;
    CHECK_INSTANCE;
    return (fmi3Status)instance_wrong_type(INST, "fmi3GetClock", "Clock", vr, nvr);
}

fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[])
{
    (void)values;
    CHECK_INSTANCE;
    return (fmi3Status)instance_wrong_type(INST, "fmi3SetClock", "Clock", vr, nvr);
}

/* ------------------------------------------------------------------ states */

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    CHECK_INSTANCE;
    return (fmi3Status)instance_get_state(INST, "fmi3GetFMUState", (inst_saved **)FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState)
{
    CHECK_INSTANCE;
    return (fmi3Status)instance_set_state(INST, "fmi3SetFMUState", FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    CHECK_INSTANCE;
    if (FMUState) {
        instance_free_state(*FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t *size)
{
    (void)FMUState;
    CHECK_INSTANCE;
    *size = instance_serialized_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    CHECK_INSTANCE;
    return (fmi3Status)instance_serialize(INST, "fmi3SerializeFMUState", FMUState,
                                          serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    CHECK_INSTANCE;
    return (fmi3Status)instance_deserialize(INST, "fmi3DeserializeFMUState", serializedState, size,
                                            (inst_saved **)FMUState);
}

/* ------------------------------------------------------------------ co-simulation */

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    double reached;
    CHECK_INSTANCE;
    const inst_status status = instance_do_step(INST, "fmi3DoStep", currentCommunicationPoint,
                                                communicationStepSize, &reached);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = reached;
    return (fmi3Status)status;
}

/* ------------------------------------------------------------------ not offered */

#define NO_EVENTS "this FMU has no event mode (hasEventMode is false)"
#define NOT_ME "this FMU is for co-simulation only (no model exchange)"
#define NO_CLOCKS "this FMU has no clocks"

fmi3Status fmi3EnterEventMode(fmi3Instance c) { return unsupported(c, "fmi3EnterEventMode", NO_EVENTS); }
fmi3Status fmi3EnterStepMode(fmi3Instance c) { return unsupported(c, "fmi3EnterStepMode", NO_EVENTS); }
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c)
{
    return unsupported(c, "fmi3EvaluateDiscreteStates", NO_EVENTS);
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate, (void)terminateSimulation, (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged, (void)nextEventTimeDefined, (void)nextEventTime;
    return unsupported(c, "fmi3UpdateDiscreteStates", NO_EVENTS);
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c)
{
    return unsupported(c, "fmi3EnterConfigurationMode", "this FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance c)
{
    return unsupported(c, "fmi3ExitConfigurationMode", "this FMU has no structural parameters");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference, (void)nDependencies;
    return unsupported(c, "fmi3GetNumberOfVariableDependencies",
                       "the modelDescription's ModelStructure gives the dependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    (void)dependent, (void)elementIndicesOfDependent, (void)independents;
    (void)elementIndicesOfIndependents, (void)dependencyKinds, (void)nDependencies;
    return unsupported(c, "fmi3GetVariableDependencies",
                       "the modelDescription's ModelStructure gives the dependencies");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed;
    (void)sensitivity, (void)nSensitivity;
    return unsupported(c, "fmi3GetDirectionalDerivative", "providesDirectionalDerivatives is false");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed;
    (void)sensitivity, (void)nSensitivity;
    return unsupported(c, "fmi3GetAdjointDerivative", "providesAdjointDerivatives is false");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    (void)vr, (void)nvr, (void)orders, (void)values, (void)nValues;
    return unsupported(c, "fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)vr, (void)nvr, (void)intervals, (void)qualifiers;
    return unsupported(c, "fmi3GetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions, (void)qualifiers;
    return unsupported(c, "fmi3GetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Float64 shifts[])
{
    (void)vr, (void)nvr, (void)shifts;
    return unsupported(c, "fmi3GetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions;
    return unsupported(c, "fmi3GetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[])
{
    (void)vr, (void)nvr, (void)intervals;
    return unsupported(c, "fmi3SetIntervalDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions;
    return unsupported(c, "fmi3SetIntervalFraction", NO_CLOCKS);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{
    (void)vr, (void)nvr, (void)shifts;
    return unsupported(c, "fmi3SetShiftDecimal", NO_CLOCKS);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr, (void)nvr, (void)counters, (void)resolutions;
    return unsupported(c, "fmi3SetShiftFraction", NO_CLOCKS);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference, (void)activationTime;
    return unsupported(c, "fmi3ActivateModelPartition", NO_CLOCKS);
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c)
{
    return unsupported(c, "fmi3EnterContinuousTimeMode", NOT_ME);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint, (void)enterEventMode, (void)terminateSimulation;
    return unsupported(c, "fmi3CompletedIntegratorStep", NOT_ME);
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time)
{
    (void)time;
    return unsupported(c, "fmi3SetTime", NOT_ME);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx)
{
    (void)x, (void)nx;
    return unsupported(c, "fmi3SetContinuousStates", NOT_ME);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 derivatives[], size_t nx)
{
    (void)derivatives, (void)nx;
    return unsupported(c, "fmi3GetContinuousStateDerivatives", NOT_ME);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 eventIndicators[], size_t ni)
{
    (void)eventIndicators, (void)ni;
    return unsupported(c, "fmi3GetEventIndicators", NOT_ME);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx)
{
    (void)x, (void)nx;
    return unsupported(c, "fmi3GetContinuousStates", NOT_ME);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 nominals[], size_t nx)
{
    (void)nominals, (void)nx;
    return unsupported(c, "fmi3GetNominalsOfContinuousStates", NOT_ME);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n)
{
    (void)n;
    return unsupported(c, "fmi3GetNumberOfEventIndicators", NOT_ME);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n)
{
    (void)n;
    return unsupported(c, "fmi3GetNumberOfContinuousStates", NOT_ME);
}
