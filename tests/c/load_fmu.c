/* Loads an FMI 2.0 Co-Simulation FMU's shared object with dlopen(), resolves every function of
 * the official fmi2Functions.h (the copy shipped in fmpy's c-code/ folder) into the header's
 * typed function pointers fmi2XxxTYPE*, and runs it: instantiate, set start values, set up,
 * initialize, step with communication points start + n*h (as fmpy's simulate_fmu does) until
 * the stop time, exercise the FMU-state functions, and print the requested outputs.
 *
 * Because every call goes through a pointer of the header's type, the compiler checks each
 * argument against the official signatures (gcc -Wall -Werror): a wrong type, count or
 * const-ness in this program is a compile error, and a function the FMU lacks is a run error.
 *
 * usage: load_fmu SO GUID STOP STEP [r:VR=VALUE | i:VR=VALUE | b:VR=0/1 ...] -- [r:VR | i:VR ...]
 *   start values (set in initialization mode) before "--", outputs to print after it.
 * Output lines: "platform default", "version 2.0", "resolved N", then "r VR %.17g" /
 * "i VR %d" per output, then "time %.17g". Exit status 0 on success.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

/* Every function a Co-Simulation FMU exports, as the header's types. */
#include "fmi2_table.h"

static int resolved = 0;

/* dlsym into a typed function pointer: the POSIX idiom (an object pointer is not converted
 * to a function pointer, so this is clean C even with -Wpedantic). */
#define RESOLVE(handle, api, Name)                                                        \
    do {                                                                                  \
        *(void **)(&(api)->Name) = dlsym((handle), "fmi2" #Name);                         \
        if ((api)->Name == NULL) {                                                        \
            fprintf(stderr, "missing symbol fmi2" #Name "\n");                            \
            return 0;                                                                     \
        }                                                                                 \
        resolved++;                                                                       \
    } while (0)

static int resolve_all(void *h, Fmi2 *f) {
    RESOLVE(h, f, GetTypesPlatform);
    RESOLVE(h, f, GetVersion);
    RESOLVE(h, f, SetDebugLogging);
    RESOLVE(h, f, Instantiate);
    RESOLVE(h, f, FreeInstance);
    RESOLVE(h, f, SetupExperiment);
    RESOLVE(h, f, EnterInitializationMode);
    RESOLVE(h, f, ExitInitializationMode);
    RESOLVE(h, f, Terminate);
    RESOLVE(h, f, Reset);
    RESOLVE(h, f, GetReal);
    RESOLVE(h, f, GetInteger);
    RESOLVE(h, f, GetBoolean);
    RESOLVE(h, f, GetString);
    RESOLVE(h, f, SetReal);
    RESOLVE(h, f, SetInteger);
    RESOLVE(h, f, SetBoolean);
    RESOLVE(h, f, SetString);
    RESOLVE(h, f, GetFMUstate);
    RESOLVE(h, f, SetFMUstate);
    RESOLVE(h, f, FreeFMUstate);
    RESOLVE(h, f, SerializedFMUstateSize);
    RESOLVE(h, f, SerializeFMUstate);
    RESOLVE(h, f, DeSerializeFMUstate);
    RESOLVE(h, f, GetDirectionalDerivative);
    RESOLVE(h, f, SetRealInputDerivatives);
    RESOLVE(h, f, GetRealOutputDerivatives);
    RESOLVE(h, f, DoStep);
    RESOLVE(h, f, CancelStep);
    RESOLVE(h, f, GetStatus);
    RESOLVE(h, f, GetRealStatus);
    RESOLVE(h, f, GetIntegerStatus);
    RESOLVE(h, f, GetBooleanStatus);
    RESOLVE(h, f, GetStringStatus);
    return 1;
}

/* fmi2CallbackLogger: the message is a printf format with its arguments. */
static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list ap;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", instance ? instance : "?", (int)status,
            category ? category : "?");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

#define CHECK(call)                                                                       \
    do {                                                                                  \
        fmi2Status s_ = (call);                                                           \
        if (s_ != fmi2OK) {                                                               \
            fprintf(stderr, "%s returned %d\n", #call, (int)s_);                          \
            return 1;                                                                     \
        }                                                                                 \
    } while (0)

/* "r:12=3.5" -> kind 'r', vr 12, value text "3.5"; "r:12" -> no value. */
static int parse(const char *arg, char *kind, fmi2ValueReference *vr, const char **value) {
    char *end;
    if (strlen(arg) < 3 || arg[1] != ':' || strchr("rib", arg[0]) == NULL) return 0;
    *kind = arg[0];
    *vr = (fmi2ValueReference)strtoul(arg + 2, &end, 10);
    *value = (*end == '=') ? end + 1 : NULL;
    return end != arg + 2;
}

int main(int argc, char **argv) {
    Fmi2 f;
    void *h;
    fmi2Component c;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    double stop, step, t = 0.0, last = -1.0;
    long n, n_steps;
    int i, sep;
    fmi2FMUstate state = NULL, copy = NULL;
    size_t size = 0;
    fmi2Byte *bytes;

    if (argc < 5) {
        fprintf(stderr, "usage: %s SO GUID STOP STEP [starts] -- [outputs]\n", argv[0]);
        return 2;
    }
    stop = atof(argv[3]);
    step = atof(argv[4]);
    h = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (h == NULL) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 1;
    }
    memset(&f, 0, sizeof f);
    if (!resolve_all(h, &f)) return 1;
    /* The FMU was built for the header's platform and version. */
    printf("platform %s\n", f.GetTypesPlatform());
    printf("version %s\n", f.GetVersion());
    if (strcmp(f.GetTypesPlatform(), fmi2TypesPlatform) != 0) return 1;
    if (strcmp(f.GetVersion(), fmi2Version) != 0) return 1;
    printf("resolved %d\n", resolved);

    c = f.Instantiate("c-loader", fmi2CoSimulation, argv[2], "file:///nonexistent/resources",
                      &callbacks, fmi2False, fmi2False);
    if (c == NULL) {
        fprintf(stderr, "fmi2Instantiate returned NULL\n");
        return 1;
    }
    CHECK(f.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, stop));
    CHECK(f.EnterInitializationMode(c));
    for (sep = 5; sep < argc && strcmp(argv[sep], "--") != 0; sep++) {
        char kind;
        fmi2ValueReference vr;
        const char *value;
        if (!parse(argv[sep], &kind, &vr, &value) || value == NULL) {
            fprintf(stderr, "bad start value %s\n", argv[sep]);
            return 2;
        }
        if (kind == 'r') {
            fmi2Real x = atof(value);
            CHECK(f.SetReal(c, &vr, 1, &x));
        } else if (kind == 'i') {
            fmi2Integer x = atoi(value);
            CHECK(f.SetInteger(c, &vr, 1, &x));
        } else {
            fmi2Boolean x = atoi(value) ? fmi2True : fmi2False;
            CHECK(f.SetBoolean(c, &vr, 1, &x));
        }
    }
    CHECK(f.ExitInitializationMode(c));

    /* Communication points start + n*h, step = next - current: fmpy's simulate_fmu does the
     * same, so both run the FMU through identical calls. */
    n_steps = (long)(stop / step + 0.5);
    for (n = 0; n < n_steps; n++) {
        double next = 0.0 + (double)(n + 1) * step;
        CHECK(f.DoStep(c, t, next - t, fmi2True));
        t = next;
    }
    CHECK(f.GetRealStatus(c, fmi2LastSuccessfulTime, &last));
    if (last != t) {
        fprintf(stderr, "fmi2LastSuccessfulTime %.17g != %.17g\n", last, t);
        return 1;
    }

    /* FMU state through the typed pointers: save, serialize, deserialize, restore, free. */
    CHECK(f.GetFMUstate(c, &state));
    CHECK(f.SerializedFMUstateSize(c, state, &size));
    bytes = (fmi2Byte *)malloc(size);
    if (bytes == NULL) return 1;
    CHECK(f.SerializeFMUstate(c, state, bytes, size));
    CHECK(f.DeSerializeFMUstate(c, bytes, size, &copy));
    CHECK(f.SetFMUstate(c, copy));
    CHECK(f.FreeFMUstate(c, &copy));
    CHECK(f.FreeFMUstate(c, &state));
    free(bytes);
    if (state != NULL || copy != NULL) return 1;

    for (i = sep + 1; i < argc; i++) {
        char kind;
        fmi2ValueReference vr;
        const char *value;
        if (!parse(argv[i], &kind, &vr, &value)) {
            fprintf(stderr, "bad output %s\n", argv[i]);
            return 2;
        }
        if (kind == 'r') {
            fmi2Real x;
            CHECK(f.GetReal(c, &vr, 1, &x));
            printf("r %u %.17g\n", vr, x);
        } else if (kind == 'i') {
            fmi2Integer x;
            CHECK(f.GetInteger(c, &vr, 1, &x));
            printf("i %u %d\n", vr, x);
        } else {
            fmi2Boolean x;
            CHECK(f.GetBoolean(c, &vr, 1, &x));
            printf("b %u %d\n", vr, x);
        }
    }
    printf("time %.17g\n", t);
    CHECK(f.Terminate(c));
    f.FreeInstance(c);
    dlclose(h);
    return 0;
}
