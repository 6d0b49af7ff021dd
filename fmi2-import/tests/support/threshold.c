/*
 * A Model Exchange FMU in plain C whose event indicator depends on its input, for the master's
 * tests of inputs that jump at a communication point (FMI 2.0 section 3.2.2): a comparator
 * that switches an integrator on.
 *
 *   u      input Real (continuous), start 0
 *   above  output Real (discrete): 1 once u > threshold, set at events only (initialization
 *          and fmi2NewDiscreteStates), 0 before
 *   x      output Real, the continuous state: dx/dt = above, x(0) = 0
 *   z      the event indicator u - threshold (threshold 0.5), so the comparator's switch is a
 *          state event of the importer even though no state crosses anything
 * Calls out of the Model Exchange state machine are not checked: it is a test double.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define EXPORT FMI2_Export
#define THRESHOLD 0.5

enum { VR_U, VR_ABOVE, VR_X, VR_DER_X, N_REALS };

typedef struct {
    double r[N_REALS];
    double time;
} Threshold;

static void compare(Threshold *m) { m->r[VR_ABOVE] = m->r[VR_U] > THRESHOLD ? 1.0 : 0.0; }

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { return fmi2OK; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging)
{
    Threshold *m;
    if (type != fmi2ModelExchange || strcmp(guid, "{threshold-guid}") != 0) return NULL;
    m = calloc(1, sizeof(Threshold));
    return m;
}

EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean stopDef, fmi2Real stop)
{
    ((Threshold *)c)->time = start;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    compare(c);
    return fmi2OK;
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { return fmi2Error; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Threshold *m = c;
    size_t i;
    m->r[VR_DER_X] = m->r[VR_ABOVE];
    for (i = 0; i < n; i++) {
        if (vr[i] >= N_REALS) return fmi2Error;
        v[i] = m->r[vr[i]];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    Threshold *m = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != VR_U) return fmi2Error;
        m->r[VR_U] = v[i];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? fmi2Error : fmi2OK; }

EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t)
{
    ((Threshold *)c)->time = t;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    if (nx != 1) return fmi2Error;
    ((Threshold *)c)->r[VR_X] = x[0];
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    if (nx != 1) return fmi2Error;
    x[0] = ((Threshold *)c)->r[VR_X];
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx)
{
    if (nx != 1) return fmi2Error;
    dx[0] = ((Threshold *)c)->r[VR_ABOVE];
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz)
{
    if (nz != 1) return fmi2Error;
    z[0] = ((Threshold *)c)->r[VR_U] - THRESHOLD;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    if (nx != 1) return fmi2Error;
    x[0] = 1.0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    compare(c);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior, fmi2Boolean *enterEventMode,
                                              fmi2Boolean *terminateSimulation)
{
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}
