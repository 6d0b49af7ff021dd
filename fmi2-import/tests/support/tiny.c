/*
 * A tiny FMI 2.0 Co-Simulation FMU written in plain C, for the import and master tests: it is
 * not built by this project's exporter, so it exercises the master on a foreign binary.
 *
 *   x  output Real, dx/dt = u over each step (exact with u held):  x(t+h) = x(t) + u*h
 *   y  output Real, y = k*u (direct feedthrough, as a gain)
 *   u  input Real;  k, x0, fail_at, max_step  parameters;  n  output Integer (steps done);
 *   flag  input Boolean (unused, for type checks).
 * fmi2DoStep returns fmi2Error (and logs why) once t >= fail_at, and fmi2Discard for a step
 * longer than max_step. FMU state: get/set/free (a copy of the model data, no pointers).
 * Compile with -DOMIT_DO_STEP / -DOMIT_GET_REAL to leave functions out (the header still
 * declares them; only the definitions, and so the exported symbols, are missing).
 * -DCRASH_AT_FAIL: at t >= fail_at fmi2DoStep raises SIGSEGV instead of returning fmi2Error
 * (a crashing FMU, for the master's tests that rows reach the disk); -DSTEP_SLEEP_US=N: each
 * step sleeps N microseconds (a slow FMU); -DGET_REAL_FAILS_FROM=T: fmi2GetReal returns
 * fmi2Error once the FMU's time is T or later; -DFATAL_AT_FAIL: at t >= fail_at fmi2DoStep
 * returns fmi2Fatal, and every function called after that (but fmi2FreeInstance) logs that it
 * was called and returns fmi2OK (so a master that calls it is seen, and not refused by the FMU);
 * -DSTATUS_ANSWER=S: fmi2GetRealStatus(fmi2LastSuccessfulTime) and
 * fmi2GetBooleanStatus(fmi2Terminated) answer (the time, true) with status S (fmi2Fatal makes
 * the instance fatal as above); -DFREE_LOG=\"path\": fmi2FreeInstance appends
 * "fmi2FreeInstance <instance name>" to the file `path` (what the master frees after the
 * instance's log is gone).
 */
#define _POSIX_C_SOURCE 199309L
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* The official FMI 2.0 header (fmpy's c-code/ copy, found by support/mod.rs): it declares every
 * function below with its official type, and FMI2_Export (default visibility, so the symbols
 * are exported although the file is compiled with -fvisibility=hidden). A definition that
 * disagrees with the standard's prototype is a compile error. */
#include "fmi2Functions.h"

#define EXPORT FMI2_Export

enum { VR_X, VR_Y, VR_U, VR_K, VR_X0, VR_FAIL_AT, VR_MAX_STEP, VR_N, VR_FLAG, N_REALS = 7 };

typedef struct {
    double r[N_REALS];
    int n;
    int flag;
    double time;
    int initialized;
} Data;

typedef struct {
    Data data;
    char name[128];
    fmi2CallbackFunctions cb;
    int fatal;
} Tiny;

/* FMI 2.0 section 2.1.3 (fmi2Fatal): after fmi2Fatal the master may call nothing; a call is
 * logged (`fatal` is set only with FATAL_AT_FAIL or STATUS_ANSWER=fmi2Fatal). */
#define CALLED_AFTER_FATAL(c, function)                                                          \
    do {                                                                                         \
        Tiny *t_ = (c);                                                                          \
        if (t_->fatal) {                                                                         \
            t_->cb.logger(t_->cb.componentEnvironment, t_->name, fmi2Error, "error",             \
                          "%s called after fmi2Fatal", function);                                \
            return fmi2OK;                                                                       \
        }                                                                                        \
    } while (0)

static void update_outputs(Data *d) { d->r[VR_Y] = d->r[VR_K] * d->r[VR_U]; }

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { return fmi2OK; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging)
{
    Tiny *t;
    if (strcmp(guid, "{tiny-guid}") != 0) {
        if (cb && cb->logger) cb->logger(cb->componentEnvironment, name, fmi2Error, "error", "wrong GUID %s", guid);
        return NULL;
    }
    if (strncmp(resources, "file:///", 8) != 0) {
        if (cb && cb->logger) cb->logger(cb->componentEnvironment, name, fmi2Error, "error", "bad resource URI %s", resources);
        return NULL;
    }
    t = calloc(1, sizeof *t);
    strncpy(t->name, name, sizeof t->name - 1);
    t->cb = *cb;
    t->data.r[VR_K] = 1.0;
    t->data.r[VR_FAIL_AT] = 1e300;
    t->data.r[VR_MAX_STEP] = 1e300;
    if (cb->logger) cb->logger(cb->componentEnvironment, name, fmi2OK, "info", "instantiated with resources at %s", resources);
    return t;
}

EXPORT void fmi2FreeInstance(fmi2Component c)
{
#ifdef FREE_LOG
    FILE *log = fopen(FREE_LOG, "a");
    if (log) {
        fprintf(log, "fmi2FreeInstance %s\n", ((Tiny *)c)->name);
        fclose(log);
    }
#endif
    free(c);
}
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real start, fmi2Boolean sd, fmi2Real stop)
{
    CALLED_AFTER_FATAL(c, "fmi2SetupExperiment");
    ((Tiny *)c)->data.time = start;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Tiny *t = c;
    t->data.r[VR_X] = t->data.r[VR_X0];
    t->data.initialized = 1;
    update_outputs(&t->data);
    return fmi2OK;
}
EXPORT fmi2Status fmi2Terminate(fmi2Component c)
{
    CALLED_AFTER_FATAL(c, "fmi2Terminate");
    return fmi2OK;
}
EXPORT fmi2Status fmi2Reset(fmi2Component c) { return fmi2OK; }

#ifndef OMIT_GET_REAL
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    CALLED_AFTER_FATAL(c, "fmi2GetReal");
    Tiny *t = c;
#ifdef GET_REAL_FAILS_FROM
    if (t->data.time >= GET_REAL_FAILS_FROM) {
        t->cb.logger(t->cb.componentEnvironment, t->name, fmi2Error, "error", "fmi2GetReal fails on purpose at t=%g", t->data.time);
        return fmi2Error;
    }
#endif
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_REALS) return fmi2Error;
        v[i] = t->data.r[vr[i]];
    }
    return fmi2OK;
}
#endif
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    CALLED_AFTER_FATAL(c, "fmi2GetInteger");
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_N) return fmi2Error;
        v[i] = ((Tiny *)c)->data.n;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{
    CALLED_AFTER_FATAL(c, "fmi2GetBoolean");
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_FLAG) return fmi2Error;
        v[i] = ((Tiny *)c)->data.flag;
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{
    CALLED_AFTER_FATAL(c, "fmi2GetString");
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    CALLED_AFTER_FATAL(c, "fmi2SetReal");
    Tiny *t = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_REALS || vr[i] == VR_X || vr[i] == VR_Y) {
            t->cb.logger(t->cb.componentEnvironment, t->name, fmi2Error, "error", "cannot set value reference %u", vr[i]);
            return fmi2Error;
        }
        t->data.r[vr[i]] = v[i];
        if (vr[i] == VR_X0 && !t->data.initialized) t->data.r[VR_X] = v[i]; /* x starts at x0 */
    }
    update_outputs(&t->data);
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{
    CALLED_AFTER_FATAL(c, "fmi2SetInteger");
    return n ? fmi2Error : fmi2OK;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{
    CALLED_AFTER_FATAL(c, "fmi2SetBoolean");
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_FLAG) return fmi2Error;
        ((Tiny *)c)->data.flag = v[i];
    }
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{
    CALLED_AFTER_FATAL(c, "fmi2SetString");
    return n ? fmi2Error : fmi2OK;
}

#ifndef OMIT_DO_STEP
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t0, fmi2Real h, fmi2Boolean no_prior)
{
    Tiny *t = c;
    Data *d = &t->data;
    CALLED_AFTER_FATAL(c, "fmi2DoStep");
#ifdef STEP_SLEEP_US
    {
        struct timespec pause = {(long)STEP_SLEEP_US / 1000000L, ((long)STEP_SLEEP_US % 1000000L) * 1000L};
        while (nanosleep(&pause, &pause) != 0) {} /* resumed after a signal (EINTR) */
    }
#endif
    if (t0 >= d->r[VR_FAIL_AT]) {
#ifdef CRASH_AT_FAIL
        /* A real fault, not raise(): the Rust runtime's SIGSEGV handler (stack overflow
         * detection) returns from a raised signal, and re-executing this store crashes. */
        *(volatile int *)(size_t)d->n = 0;
#endif
#ifdef FATAL_AT_FAIL
        t->fatal = 1;
        t->cb.logger(t->cb.componentEnvironment, t->name, fmi2Fatal, "error", "%s is beyond repair", t->name);
        return fmi2Fatal;
#endif
        t->cb.logger(t->cb.componentEnvironment, t->name, fmi2Error, "error",
                     "%s fails on purpose at t=%g (fail_at=%g), 100%% sure", t->name, t0, d->r[VR_FAIL_AT]);
        return fmi2Error;
    }
    if (h > d->r[VR_MAX_STEP]) {
        t->cb.logger(t->cb.componentEnvironment, t->name, fmi2Discard, "warning", "step %g longer than max_step %g", h, d->r[VR_MAX_STEP]);
        return fmi2Discard;
    }
    d->r[VR_X] += d->r[VR_U] * h;
    d->n += 1;
    d->time = t0 + h;
    update_outputs(d);
    return fmi2OK;
}
#endif
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, fmi2StatusKind s, fmi2Status *v) { return fmi2Error; }
#ifdef STATUS_ANSWER
/* The answer of the status functions, logged; fmi2Fatal makes the instance fatal. */
static fmi2Status status_answer(Tiny *t, const char *function)
{
    if (STATUS_ANSWER == fmi2Fatal) t->fatal = 1;
    t->cb.logger(t->cb.componentEnvironment, t->name, STATUS_ANSWER, "status", "%s answers with status %d", function, (int)STATUS_ANSWER);
    return STATUS_ANSWER;
}
#endif
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, fmi2StatusKind s, fmi2Real *v)
{
    CALLED_AFTER_FATAL(c, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime) return fmi2Error;
    *v = ((Tiny *)c)->data.time;
#ifdef STATUS_ANSWER
    return status_answer(c, "fmi2GetRealStatus");
#else
    return fmi2OK;
#endif
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, fmi2StatusKind s, fmi2Integer *v) { return fmi2Error; }
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, fmi2StatusKind s, fmi2Boolean *v)
{
    CALLED_AFTER_FATAL(c, "fmi2GetBooleanStatus");
#ifdef STATUS_ANSWER
    if (s != fmi2Terminated) return fmi2Error;
    *v = fmi2True;
    return status_answer(c, "fmi2GetBooleanStatus");
#else
    return fmi2Error;
#endif
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, fmi2StatusKind s, fmi2String *v) { return fmi2Error; }

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    CALLED_AFTER_FATAL(c, "fmi2GetFMUstate");
    if (*state == NULL) *state = malloc(sizeof(Data));
    memcpy(*state, &((Tiny *)c)->data, sizeof(Data));
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    CALLED_AFTER_FATAL(c, "fmi2SetFMUstate");
    memcpy(&((Tiny *)c)->data, state, sizeof(Data));
    return fmi2OK;
}
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    CALLED_AFTER_FATAL(c, "fmi2FreeFMUstate");
    free(*state);
    *state = NULL;
    return fmi2OK;
}
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { *n = sizeof(Data); return fmi2OK; }
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, char *b, size_t n) { memcpy(b, s, sizeof(Data)); return fmi2OK; }
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const char *b, size_t n, fmi2FMUstate *s) { return fmi2Error; }
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu, const fmi2ValueReference k[], size_t nk, const fmi2Real dk[], fmi2Real du[]) { return fmi2Error; }
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { return fmi2Error; }
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { return fmi2Error; }
