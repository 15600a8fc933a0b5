#define FMU_TOKEN "@{token}"
#define FMU_STEP 1.0          /* the one communication step size: one sample */
#define FMU_TIME_TOL 1e-9     /* relative tolerance on the step size and the communication point */

typedef enum { FMU_INSTANTIATED, FMU_INITIALIZATION, FMU_STEP_MODE, FMU_TERMINATED } fmu_mode;

typedef struct {
    fmu_model m;
    double start_time;
    fmu_mode mode;
    int logging;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    char name[128];
} fmu_instance;

/* errors are always logged; other messages only with logging on */
static void fmu_log(const fmu_instance *c, fmi3Status status, const char *message)
{
    if (c != NULL && c->log != NULL && (c->logging || status >= fmi3Error)) {
        c->log(c->env, status, status >= fmi3Error ? "logStatusError" : "logEvents", message);
    }
}

static fmi3Status fmu_error(const fmu_instance *c, const char *message)
{
    fmu_log(c, fmi3Error, message);
    return fmi3Error;
}

static fmi3Status fmu_unsupported(fmi3Instance instance, const char *function)
{
    char msg[160];
    snprintf(msg, sizeof msg, "%s: not supported by this FMU (a co-simulation FMU of Float64 and Int32 "
             "variables)", function);
    return fmu_error((const fmu_instance *)instance, msg);
}

static double fmu_time(const fmu_instance *c)
{
    return c->start_time + (double)c->m.t;
}

static fmi3Status fmu_compute(fmu_instance *c)
{
    char msg[400];
    if (model_compute(&c->m, msg, sizeof msg) != 0) {
        return fmu_error(c, msg);
    }
    return fmi3OK;
}

/* the setter's checks: a known variable of the right kind for the mode; a finite value */
static fmi3Status fmu_settable(fmu_instance *c, unsigned vr, int kind, double value)
{
    char msg[240];
    if (kind == FMU_OUTPUT || kind == FMU_INDEPENDENT) {
        snprintf(msg, sizeof msg, "%s: expected an input or a parameter to set, received an output", fmu_name(vr));
        return fmu_error(c, msg);
    }
    if (kind == FMU_PARAMETER && c->mode != FMU_INSTANTIATED && c->mode != FMU_INITIALIZATION) {
        snprintf(msg, sizeof msg, "%s: expected a parameter set before exitInitializationMode (it is fixed), "
                 "received a value in step mode", fmu_name(vr));
        return fmu_error(c, msg);
    }
    if (!fmu_finite(value)) {
        snprintf(msg, sizeof msg, "%s: expected a finite value, received %g; the state is unchanged",
                 fmu_name(vr), value);
        return fmu_error(c, msg);
    }
    return fmi3OK;
}

const char *fmi3GetVersion(void)
{
    return fmi3Version;
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    fmu_instance *c = (fmu_instance *)instance;
    (void)nCategories;
    (void)categories;
    if (c == NULL) {
        return fmi3Error;
    }
    c->logging = loggingOn ? 1 : 0;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    if (logMessage != NULL) {
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateModelExchange: this FMU is for co-simulation only");
    }
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    fmu_instance *c;
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    if (instantiationToken == NULL || strcmp(instantiationToken, FMU_TOKEN) != 0) {
        if (logMessage != NULL) {
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "instantiationToken: expected the token of modelDescription.xml (" FMU_TOKEN "), received "
                       "another");
        }
        return NULL;
    }
    if (eventModeUsed) {
        if (logMessage != NULL) {
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "eventModeUsed: expected false (hasEventMode is false), received true");
        }
        return NULL;
    }
    c = (fmu_instance *)calloc(1, sizeof *c);
    if (c == NULL) {
        return NULL;
    }
    model_reset(&c->m);
    c->mode = FMU_INSTANTIATED;
    c->logging = loggingOn ? 1 : 0;
    c->env = instanceEnvironment;
    c->log = logMessage;
    if (instanceName != NULL) {
        strncpy(c->name, instanceName, sizeof c->name - 1);
    }
    return c;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage != NULL) {
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU is for co-simulation only");
    }
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    free(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    fmu_instance *c = (fmu_instance *)instance;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (c == NULL) {
        return fmi3Error;
    }
    if (c->mode != FMU_INSTANTIATED) {
        return fmu_error(c, "fmi3EnterInitializationMode: expected an instantiated FMU (or one after fmi3Reset)");
    }
    if (!fmu_finite(startTime)) {
        return fmu_error(c, "startTime: expected a finite time, received a NaN or inf");
    }
    c->start_time = startTime;
    c->mode = FMU_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    fmu_instance *c = (fmu_instance *)instance;
    if (c == NULL) {
        return fmi3Error;
    }
    if (c->mode != FMU_INITIALIZATION) {
        return fmu_error(c, "fmi3ExitInitializationMode: expected initialization mode");
    }
    c->mode = FMU_STEP_MODE;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return fmu_unsupported(instance, "fmi3EnterEventMode");
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    fmu_instance *c = (fmu_instance *)instance;
    if (c == NULL) {
        return fmi3Error;
    }
    c->mode = FMU_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    fmu_instance *c = (fmu_instance *)instance;
    if (c == NULL) {
        return fmi3Error;
    }
    model_reset(&c->m);
    c->start_time = 0;
    c->mode = FMU_INSTANTIATED;
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues)
{
    fmu_instance *c = (fmu_instance *)instance;
    size_t i;
    int kind;
    double *p;
    if (c == NULL) {
        return fmi3Error;
    }
    if (nValues != nValueReferences) {
        return fmu_error(c, "nValues: expected one value per value reference (scalar variables only)");
    }
    for (i = 0; i < nValueReferences; ++i) {
        if (valueReferences[i] == 0) {
            values[i] = fmu_time(c);
            continue;
        }
        p = fmu_real_variable(&c->m, valueReferences[i], &kind);
        if (p == NULL) {
            return fmu_error(c, "valueReferences: expected the value reference of a Float64 variable");
        }
        if (kind == FMU_OUTPUT && c->mode != FMU_INSTANTIATED && fmu_compute(c) != fmi3OK) {
            return fmi3Error;
        }
        values[i] = *p;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues)
{
    fmu_instance *c = (fmu_instance *)instance;
    size_t i;
    int kind = FMU_INDEPENDENT;
    double *p;
    if (c == NULL) {
        return fmi3Error;
    }
    if (nValues != nValueReferences) {
        return fmu_error(c, "nValues: expected one value per value reference (scalar variables only)");
    }
    for (i = 0; i < nValueReferences; ++i) {   /* every value is checked before any is stored */
        p = valueReferences[i] == 0 ? NULL : fmu_real_variable(&c->m, valueReferences[i], &kind);
        if (p == NULL) {
            return fmu_error(c, "valueReferences: expected the value reference of a Float64 input or parameter");
        }
        if (fmu_settable(c, valueReferences[i], kind, values[i]) != fmi3OK) {
            return fmi3Error;
        }
    }
    for (i = 0; i < nValueReferences; ++i) {
        *fmu_real_variable(&c->m, valueReferences[i], &kind) = values[i];
    }
    model_changed(&c->m);
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int32 values[], size_t nValues)
{
    fmu_instance *c = (fmu_instance *)instance;
    size_t i;
    int kind;
    int *p;
    if (c == NULL) {
        return fmi3Error;
    }
    if (nValues != nValueReferences) {
        return fmu_error(c, "nValues: expected one value per value reference (scalar variables only)");
    }
    for (i = 0; i < nValueReferences; ++i) {
        p = fmu_int_variable(&c->m, valueReferences[i], &kind);
        if (p == NULL) {
            return fmu_error(c, "valueReferences: expected the value reference of an Int32 variable");
        }
        /* the status output reports a failed step, so a failed computation still returns it */
        if (kind == FMU_OUTPUT && c->mode != FMU_INSTANTIATED && fmu_compute(c) != fmi3OK) {
            values[i] = *p;
            return fmi3Error;
        }
        values[i] = *p;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int32 values[], size_t nValues)
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)values;
    (void)nValues;
    return fmu_error((fmu_instance *)instance, "valueReferences: expected a Float64 input or parameter (the "
                     "Int32 variables are outputs)");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    fmu_instance *c = (fmu_instance *)instance;
    char msg[400];
    double now;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c == NULL) {
        return fmi3Error;
    }
    now = fmu_time(c);
    if (eventHandlingNeeded != NULL) {
        *eventHandlingNeeded = fmi3False;
    }
    if (terminateSimulation != NULL) {
        *terminateSimulation = fmi3False;
    }
    if (earlyReturn != NULL) {
        *earlyReturn = fmi3False;
    }
    if (lastSuccessfulTime != NULL) {
        *lastSuccessfulTime = now;
    }
    if (c->mode != FMU_STEP_MODE) {
        return fmu_error(c, "fmi3DoStep: expected step mode (after fmi3ExitInitializationMode)");
    }
    if (!(fabs(communicationStepSize - FMU_STEP) <= FMU_TIME_TOL)) {
        snprintf(msg, sizeof msg, "communicationStepSize: expected 1 (one sample, the fixed communication step "
                 "of this FMU), received %.17g; the state is unchanged", communicationStepSize);
        return fmu_error(c, msg);
    }
    if (!(fabs(currentCommunicationPoint - now) <= FMU_TIME_TOL * (1.0 + fabs(now)))) {
        snprintf(msg, sizeof msg, "currentCommunicationPoint: expected %.17g (the FMU's time), received %.17g; "
                 "the state is unchanged", now, currentCommunicationPoint);
        return fmu_error(c, msg);
    }
    if (model_commit(&c->m, msg, sizeof msg) != 0) {
        return fmu_error(c, msg);
    }
    if (lastSuccessfulTime != NULL) {
        *lastSuccessfulTime = fmu_time(c);
    }
    return fmi3OK;
}

/* the FMU state: a copy of the model (serialized as its bytes, for this binary) */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    fmu_instance *c = (fmu_instance *)instance;
    fmu_model *copy;
    if (c == NULL || FMUState == NULL) {
        return fmi3Error;
    }
    copy = *FMUState != NULL ? (fmu_model *)*FMUState : (fmu_model *)malloc(sizeof *copy);
    if (copy == NULL) {
        return fmu_error(c, "fmi3GetFMUState: out of memory");
    }
    *copy = c->m;
    *FMUState = copy;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    fmu_instance *c = (fmu_instance *)instance;
    if (c == NULL || FMUState == NULL) {
        return fmi3Error;
    }
    c->m = *(const fmu_model *)FMUState;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    (void)instance;
    if (FMUState != NULL) {
        free(*FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    (void)instance;
    (void)FMUState;
    *size = sizeof(fmu_model);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    if (FMUState == NULL || size != sizeof(fmu_model)) {
        return fmu_error((fmu_instance *)instance, "size: expected the size of fmi3SerializedFMUStateSize");
    }
    memcpy(serializedState, FMUState, sizeof(fmu_model));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    fmu_model *copy;
    if (size != sizeof(fmu_model)) {
        return fmu_error((fmu_instance *)instance, "size: expected the size of fmi3SerializedFMUStateSize");
    }
    copy = (fmu_model *)malloc(sizeof *copy);
    if (copy == NULL) {
        return fmu_error((fmu_instance *)instance, "fmi3DeserializeFMUState: out of memory");
    }
    memcpy(copy, serializedState, sizeof *copy);
    *FMUState = copy;
    return fmi3OK;
}

/* ---- not supported: other types, clocks, derivatives, model exchange, scheduled execution ---- */
@{unsupported}
