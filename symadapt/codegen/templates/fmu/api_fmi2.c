#define FMU_GUID "@{token}"
#define FMU_STEP 1.0          /* the one communication step size: one sample */
#define FMU_TIME_TOL 1e-9     /* relative tolerance on the step size and the communication point */

typedef enum { FMU_INSTANTIATED, FMU_INITIALIZATION, FMU_STEP_MODE, FMU_TERMINATED } fmu_mode;

typedef struct {
    fmu_model m;
    double start_time;
    fmu_mode mode;
    int logging;
    fmi2CallbackLogger log;
    fmi2ComponentEnvironment env;
    char name[128];
} fmu_instance;

/* errors are always logged; other messages only with logging on. The message is the logger's
 * format string: it never holds a '%' (replaced by '#') */
static void fmu_log(fmu_instance *c, fmi2Status status, const char *message)
{
    char text[400];
    size_t i;
    if (c == NULL || c->log == NULL || !(c->logging || status >= fmi2Error)) {
        return;
    }
    strncpy(text, message, sizeof text - 1);
    text[sizeof text - 1] = '\0';
    for (i = 0; text[i] != '\0'; ++i) {
        if (text[i] == '%') {
            text[i] = '#';
        }
    }
    c->log(c->env, c->name, status, status >= fmi2Error ? "logStatusError" : "logEvents", text);
}

static fmi2Status fmu_error(fmu_instance *c, const char *message)
{
    fmu_log(c, fmi2Error, message);
    return fmi2Error;
}

static fmi2Status fmu_unsupported(fmi2Component instance, const char *function)
{
    char msg[160];
    snprintf(msg, sizeof msg, "%s: not supported by this FMU (a co-simulation FMU of Real and Integer "
             "variables)", function);
    return fmu_error((fmu_instance *)instance, msg);
}

static double fmu_time(const fmu_instance *c)
{
    return c->start_time + (double)c->m.t;
}

static fmi2Status fmu_compute(fmu_instance *c)
{
    char msg[400];
    if (model_compute(&c->m, msg, sizeof msg) != 0) {
        return fmu_error(c, msg);
    }
    return fmi2OK;
}

/* the setter's checks: a known variable of the right kind for the mode; a finite value */
static fmi2Status fmu_settable(fmu_instance *c, unsigned vr, int kind, double value)
{
    char msg[240];
    if (kind == FMU_OUTPUT || kind == FMU_INDEPENDENT) {
        snprintf(msg, sizeof msg, "%s: expected an input or a parameter to set, received an output", fmu_name(vr));
        return fmu_error(c, msg);
    }
    if (kind == FMU_PARAMETER && c->mode != FMU_INSTANTIATED && c->mode != FMU_INITIALIZATION) {
        snprintf(msg, sizeof msg, "%s: expected a parameter set before fmi2ExitInitializationMode (it is fixed), "
                 "received a value in step mode", fmu_name(vr));
        return fmu_error(c, msg);
    }
    if (!fmu_finite(value)) {
        snprintf(msg, sizeof msg, "%s: expected a finite value, received %g; the state is unchanged",
                 fmu_name(vr), value);
        return fmu_error(c, msg);
    }
    return fmi2OK;
}

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component instance, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    fmu_instance *c = (fmu_instance *)instance;
    (void)nCategories;
    (void)categories;
    if (c == NULL) {
        return fmi2Error;
    }
    c->logging = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    fmu_instance *c;
    fmi2CallbackLogger log = functions != NULL ? functions->logger : NULL;
    fmi2ComponentEnvironment env = functions != NULL ? functions->componentEnvironment : NULL;
    (void)fmuResourceLocation;
    (void)visible;
    if (fmuType != fmi2CoSimulation) {
        if (log != NULL) {
            log(env, instanceName, fmi2Error, "logStatusError", "fmuType: expected fmi2CoSimulation (this FMU "
                "is for co-simulation only), received fmi2ModelExchange");
        }
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, FMU_GUID) != 0) {
        if (log != NULL) {
            log(env, instanceName, fmi2Error, "logStatusError", "fmuGUID: expected the guid of "
                "modelDescription.xml (" FMU_GUID "), received another");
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
    c->log = log;
    c->env = env;
    if (instanceName != NULL) {
        strncpy(c->name, instanceName, sizeof c->name - 1);
    }
    return c;
}

void fmi2FreeInstance(fmi2Component instance)
{
    free(instance);
}

fmi2Status fmi2SetupExperiment(fmi2Component instance, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    fmu_instance *c = (fmu_instance *)instance;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (c == NULL) {
        return fmi2Error;
    }
    if (c->mode != FMU_INSTANTIATED) {
        return fmu_error(c, "fmi2SetupExperiment: expected an instantiated FMU (or one after fmi2Reset)");
    }
    if (!fmu_finite(startTime)) {
        return fmu_error(c, "startTime: expected a finite time, received a NaN or inf");
    }
    c->start_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component instance)
{
    fmu_instance *c = (fmu_instance *)instance;
    if (c == NULL) {
        return fmi2Error;
    }
    if (c->mode != FMU_INSTANTIATED) {
        return fmu_error(c, "fmi2EnterInitializationMode: expected an instantiated FMU (or one after fmi2Reset)");
    }
    c->mode = FMU_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component instance)
{
    fmu_instance *c = (fmu_instance *)instance;
    if (c == NULL) {
        return fmi2Error;
    }
    if (c->mode != FMU_INITIALIZATION) {
        return fmu_error(c, "fmi2ExitInitializationMode: expected initialization mode");
    }
    c->mode = FMU_STEP_MODE;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component instance)
{
    fmu_instance *c = (fmu_instance *)instance;
    if (c == NULL) {
        return fmi2Error;
    }
    c->mode = FMU_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component instance)
{
    fmu_instance *c = (fmu_instance *)instance;
    if (c == NULL) {
        return fmi2Error;
    }
    model_reset(&c->m);
    c->start_time = 0;
    c->mode = FMU_INSTANTIATED;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component instance, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    fmu_instance *c = (fmu_instance *)instance;
    size_t i;
    int kind;
    double *p;
    if (c == NULL) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; ++i) {
        p = fmu_real_variable(&c->m, vr[i], &kind);
        if (p == NULL) {
            return fmu_error(c, "vr: expected the value reference of a Real variable");
        }
        if (kind == FMU_OUTPUT && c->mode != FMU_INSTANTIATED && fmu_compute(c) != fmi2OK) {
            return fmi2Error;
        }
        value[i] = *p;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component instance, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    fmu_instance *c = (fmu_instance *)instance;
    size_t i;
    int kind = FMU_INDEPENDENT;
    double *p;
    if (c == NULL) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; ++i) {   /* every value is checked before any is stored */
        p = fmu_real_variable(&c->m, vr[i], &kind);
        if (p == NULL) {
            return fmu_error(c, "vr: expected the value reference of a Real input or parameter");
        }
        if (fmu_settable(c, vr[i], kind, value[i]) != fmi2OK) {
            return fmi2Error;
        }
    }
    for (i = 0; i < nvr; ++i) {
        *fmu_real_variable(&c->m, vr[i], &kind) = value[i];
    }
    model_changed(&c->m);
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component instance, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    fmu_instance *c = (fmu_instance *)instance;
    size_t i;
    int kind;
    int *p;
    if (c == NULL) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; ++i) {
        p = fmu_int_variable(&c->m, vr[i], &kind);
        if (p == NULL) {
            return fmu_error(c, "vr: expected the value reference of an Integer variable");
        }
        /* the status output reports a failed step, so a failed computation still returns it */
        if (kind == FMU_OUTPUT && c->mode != FMU_INSTANTIATED && fmu_compute(c) != fmi2OK) {
            value[i] = *p;
            return fmi2Error;
        }
        value[i] = *p;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component instance, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    (void)vr;
    (void)nvr;
    (void)value;
    return fmu_error((fmu_instance *)instance, "vr: expected a Real input or parameter (the Integer variables "
                     "are outputs)");
}

fmi2Status fmi2DoStep(fmi2Component instance, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    fmu_instance *c = (fmu_instance *)instance;
    char msg[400];
    double now;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c == NULL) {
        return fmi2Error;
    }
    if (c->mode != FMU_STEP_MODE) {
        return fmu_error(c, "fmi2DoStep: expected step mode (after fmi2ExitInitializationMode)");
    }
    now = fmu_time(c);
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
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component instance, const fmi2StatusKind s, fmi2Real *value)
{
    fmu_instance *c = (fmu_instance *)instance;
    if (c == NULL || s != fmi2LastSuccessfulTime) {
        return fmu_unsupported(instance, "fmi2GetRealStatus (other than fmi2LastSuccessfulTime)");
    }
    *value = fmu_time(c);
    return fmi2OK;
}

/* the FMU state: a copy of the model (serialized as its bytes, for this binary) */
fmi2Status fmi2GetFMUstate(fmi2Component instance, fmi2FMUstate *FMUstate)
{
    fmu_instance *c = (fmu_instance *)instance;
    fmu_model *copy;
    if (c == NULL || FMUstate == NULL) {
        return fmi2Error;
    }
    copy = *FMUstate != NULL ? (fmu_model *)*FMUstate : (fmu_model *)malloc(sizeof *copy);
    if (copy == NULL) {
        return fmu_error(c, "fmi2GetFMUstate: out of memory");
    }
    *copy = c->m;
    *FMUstate = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component instance, fmi2FMUstate FMUstate)
{
    fmu_instance *c = (fmu_instance *)instance;
    if (c == NULL || FMUstate == NULL) {
        return fmi2Error;
    }
    c->m = *(const fmu_model *)FMUstate;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component instance, fmi2FMUstate *FMUstate)
{
    (void)instance;
    if (FMUstate != NULL) {
        free(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component instance, fmi2FMUstate FMUstate, size_t *size)
{
    (void)instance;
    (void)FMUstate;
    *size = sizeof(fmu_model);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component instance, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    if (FMUstate == NULL || size != sizeof(fmu_model)) {
        return fmu_error((fmu_instance *)instance, "size: expected the size of fmi2SerializedFMUstateSize");
    }
    memcpy(serializedState, FMUstate, sizeof(fmu_model));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component instance, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    fmu_model *copy;
    if (size != sizeof(fmu_model)) {
        return fmu_error((fmu_instance *)instance, "size: expected the size of fmi2SerializedFMUstateSize");
    }
    copy = (fmu_model *)malloc(sizeof *copy);
    if (copy == NULL) {
        return fmu_error((fmu_instance *)instance, "fmi2DeSerializeFMUstate: out of memory");
    }
    memcpy(copy, serializedState, sizeof *copy);
    *FMUstate = copy;
    return fmi2OK;
}

/* ---- not supported: Boolean and String variables, derivatives, asynchronous steps ---- */
@{unsupported}
