/*
 * A Model Exchange FMU in plain C for the master's tests of event location and of the point
 * held after an event iteration (FMI 2.0 sections 3.1 and 3.2.2): one state, two event
 * indicators that depend on time only, a time event that may reset the state.
 *
 *   x        output Real, the continuous state: dx/dt = -k x, x(0) = 1
 *   k        parameter: the decay rate (default 0: a state the solver steps over in long,
 *            error-free steps)
 *   nominal  parameter: fmi2GetNominalsOfContinuousStates of x (default 1)
 *   t_a      parameter: indicator 0 is t - t_a (crosses once, at t_a)
 *   c_b, r_b parameters: indicator 1 is |t - c_b| - r_b (down at c_b - r_b, up at c_b + r_b)
 *   t_event  parameter: a time event there (none from 1e299 on, the default)
 *   reset    parameter: when not 0, the time event sets x to x_reset
 *            (valuesOfContinuousStatesChanged)
 *   a_time   output Real (discrete): the first event instant at which indicator 0 is > 0,
 *            -1 before
 *   b_time   output Real (discrete): the first event instant at which indicator 1 is <= 0,
 *            -1 before
 *   x_restart output Real: the state at the first fmi2GetDerivatives after the last
 *            fmi2EnterContinuousTimeMode (the importer's restart after an event), -1 before
 * Calls out of the Model Exchange state machine are not checked: it is a test double.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define EXPORT FMI2_Export
#define NONE 1e299

enum {
    VR_X,
    VR_DER_X,
    VR_K,
    VR_NOMINAL,
    VR_T_A,
    VR_C_B,
    VR_R_B,
    VR_T_EVENT,
    VR_RESET,
    VR_X_RESET,
    VR_A_TIME,
    VR_B_TIME,
    VR_X_RESTART,
    N_REALS
};

typedef struct {
    double r[N_REALS];
    double time;
    int fired;
    int restarting;
} Events;

static double indicator_a(const Events *m) { return m->time - m->r[VR_T_A]; }
static double indicator_b(const Events *m) { return fabs(m->time - m->r[VR_C_B]) - m->r[VR_R_B]; }

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { return fmi2OK; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging)
{
    Events *m;
    if (type != fmi2ModelExchange || strcmp(guid, "{events-guid}") != 0) return NULL;
    m = calloc(1, sizeof(Events));
    if (!m) return NULL;
    m->r[VR_X] = 1.0;
    m->r[VR_NOMINAL] = 1.0;
    m->r[VR_T_A] = 1e6;
    m->r[VR_C_B] = 1e6;
    m->r[VR_R_B] = 1.0;
    m->r[VR_T_EVENT] = NONE;
    m->r[VR_A_TIME] = -1.0;
    m->r[VR_B_TIME] = -1.0;
    m->r[VR_X_RESTART] = -1.0;
    return m;
}

EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean stopDef, fmi2Real stop)
{
    ((Events *)c)->time = start;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { return fmi2Error; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Events *m = c;
    size_t i;
    m->r[VR_DER_X] = -m->r[VR_K] * m->r[VR_X];
    for (i = 0; i < n; i++) {
        if (vr[i] >= N_REALS) return fmi2Error;
        v[i] = m->r[vr[i]];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    Events *m = c;
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] < VR_K || vr[i] > VR_X_RESET) return fmi2Error;
        m->r[vr[i]] = v[i];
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
    ((Events *)c)->time = t;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    if (nx != 1) return fmi2Error;
    ((Events *)c)->r[VR_X] = x[0];
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    if (nx != 1) return fmi2Error;
    x[0] = ((Events *)c)->r[VR_X];
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx)
{
    Events *m = c;
    if (nx != 1) return fmi2Error;
    if (m->restarting) {
        m->r[VR_X_RESTART] = m->r[VR_X];
        m->restarting = 0;
    }
    dx[0] = -m->r[VR_K] * m->r[VR_X];
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz)
{
    if (nz != 2) return fmi2Error;
    z[0] = indicator_a(c);
    z[1] = indicator_b(c);
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    if (nx != 1) return fmi2Error;
    x[0] = ((Events *)c)->r[VR_NOMINAL];
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    Events *m = c;
    int scheduled = m->r[VR_T_EVENT] < NONE;
    info->valuesOfContinuousStatesChanged = fmi2False;
    if (m->r[VR_A_TIME] < 0.0 && indicator_a(m) > 0.0) m->r[VR_A_TIME] = m->time;
    if (m->r[VR_B_TIME] < 0.0 && indicator_b(m) <= 0.0) m->r[VR_B_TIME] = m->time;
    if (scheduled && !m->fired && m->time >= m->r[VR_T_EVENT]) {
        m->fired = 1;
        if (m->r[VR_RESET] != 0.0) {
            m->r[VR_X] = m->r[VR_X_RESET];
            info->valuesOfContinuousStatesChanged = fmi2True;
        }
    }
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = scheduled && !m->fired;
    info->nextEventTime = m->r[VR_T_EVENT];
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    ((Events *)c)->restarting = 1;
    return fmi2OK;
}
EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior, fmi2Boolean *enterEventMode,
                                              fmi2Boolean *terminateSimulation)
{
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}
