/* Loads an FMI 2.0 Co-Simulation FMU's binary (dlopen() of the .so on POSIX, LoadLibrary() of
 * the .dll on Windows: the same file builds with gcc and with mingw-w64, and the Windows
 * build runs under Wine in the tests), resolves every function of the official
 * fmi2Functions.h (the copy shipped in fmpy's c-code/ folder) into the header's typed function
 * pointers fmi2XxxTYPE*, and runs it: instantiate, set start values, set up, initialize, step
 * with communication points start + n*h (as fmpy's simulate_fmu does) until the stop time,
 * exercise the FMU-state functions, print the requested outputs, terminate and free.
 *
 * Because every call goes through a pointer of the header's type, the compiler checks each
 * argument against the official signatures (gcc -Wall -Werror): a wrong type, count or
 * const-ness in this program is a compile error, and a function the FMU lacks is a run error.
 *
 * usage: load_fmu [-n CYCLES] LIB GUID STOP STEP [r:VR=VALUE | i:VR=VALUE | b:VR=0/1 ...]
 *                 -- [r:VR | i:VR | b:VR ...]
 *   start values (set in initialization mode) before "--", outputs to print after it.
 *   -n CYCLES repeats the whole instance life (instantiate ... free) CYCLES times in the one
 *   loaded library (default 1; the valgrind test runs 1000): every cycle must read the same
 *   outputs, bit for bit, and those of the last are printed.
 * Output lines: "platform default", "version 2.0", "resolved N", then "r VR %.17g" /
 * "i VR %d" / "b VR %d" per output, then "time %.17g". Exit status 0 on success.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Library;
#else
#include <dlfcn.h>
typedef void *Library;
#endif

#include "fmi2Functions.h"

/* Every function a Co-Simulation FMU exports, as the header's types. */
#include "fmi2_table.h"

static int resolved = 0;

/* The symbol's address copied into a typed function pointer with memcpy: no conversion
 * between object and function pointers, no type-punned store, so this is clean C with
 * -Wpedantic and strict aliasing. POSIX (for dlsym's void *) and Win64 (for
 * GetProcAddress's FARPROC) give the pointers the size of the header's function pointers. */
static int lookup(Library h, const char *symbol, void *slot, size_t size) {
#ifdef _WIN32
    FARPROC p = GetProcAddress(h, symbol);
#else
    void *p = dlsym(h, symbol);
#endif
    if (p == NULL || sizeof p != size) return 0;
    memcpy(slot, &p, size);
    return 1;
}

#define RESOLVE(handle, api, Name)                                                        \
    do {                                                                                  \
        if (!lookup((handle), "fmi2" #Name, &(api)->Name, sizeof (api)->Name)) {          \
            fprintf(stderr, "missing symbol fmi2" #Name "\n");                            \
            return 0;                                                                     \
        }                                                                                 \
        resolved++;                                                                       \
    } while (0)

static int resolve_all(Library h, Fmi2 *f) {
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

static Library open_library(const char *path) {
#ifdef _WIN32
    Library h = LoadLibraryA(path);
    if (h == NULL) fprintf(stderr, "LoadLibrary(%s): error %lu\n", path, GetLastError());
#else
    Library h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (h == NULL) fprintf(stderr, "dlopen: %s\n", dlerror());
#endif
    return h;
}

static void close_library(Library h) {
#ifdef _WIN32
    FreeLibrary(h);
#else
    dlclose(h);
#endif
}

/* One output read back: kind 'r', 'i' or 'b' and the value (an Integer or Boolean is exact as
 * a double). */
typedef struct {
    char kind;
    fmi2ValueReference vr;
    double value;
} Output;

/* One instance life: instantiate, set up, start values, initialize, steps, FMU state, outputs
 * into out[], terminate, free. Returns 0 on success. */
static int run_instance(const Fmi2 *f, const char *guid, double stop, double step,
                        char **starts, int n_starts, Output *out, int n_out, double *t_end) {
    fmi2Component c;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    double t = 0.0, last = -1.0;
    long n, n_steps;
    int i;
    fmi2FMUstate state = NULL, copy = NULL;
    size_t size = 0;
    fmi2Byte *bytes;

    c = f->Instantiate("c-loader", fmi2CoSimulation, guid, "file:///nonexistent/resources",
                       &callbacks, fmi2False, fmi2False);
    if (c == NULL) {
        fprintf(stderr, "fmi2Instantiate returned NULL\n");
        return 1;
    }
    CHECK(f->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, stop));
    CHECK(f->EnterInitializationMode(c));
    for (i = 0; i < n_starts; i++) {
        char kind;
        fmi2ValueReference vr;
        const char *value;
        if (!parse(starts[i], &kind, &vr, &value) || value == NULL) {
            fprintf(stderr, "bad start value %s\n", starts[i]);
            return 2;
        }
        if (kind == 'r') {
            fmi2Real x = atof(value);
            CHECK(f->SetReal(c, &vr, 1, &x));
        } else if (kind == 'i') {
            fmi2Integer x = atoi(value);
            CHECK(f->SetInteger(c, &vr, 1, &x));
        } else {
            fmi2Boolean x = atoi(value) ? fmi2True : fmi2False;
            CHECK(f->SetBoolean(c, &vr, 1, &x));
        }
    }
    CHECK(f->ExitInitializationMode(c));

    /* Communication points start + n*h, step = next - current: fmpy's simulate_fmu does the
     * same, so both run the FMU through identical calls. */
    n_steps = (long)(stop / step + 0.5);
    for (n = 0; n < n_steps; n++) {
        double next = 0.0 + (double)(n + 1) * step;
        CHECK(f->DoStep(c, t, next - t, fmi2True));
        t = next;
    }
    CHECK(f->GetRealStatus(c, fmi2LastSuccessfulTime, &last));
    if (last != t) {
        fprintf(stderr, "fmi2LastSuccessfulTime %.17g != %.17g\n", last, t);
        return 1;
    }

    /* FMU state through the typed pointers: save, serialize, deserialize, restore, free. */
    CHECK(f->GetFMUstate(c, &state));
    CHECK(f->SerializedFMUstateSize(c, state, &size));
    bytes = (fmi2Byte *)malloc(size);
    if (bytes == NULL) return 1;
    CHECK(f->SerializeFMUstate(c, state, bytes, size));
    CHECK(f->DeSerializeFMUstate(c, bytes, size, &copy));
    CHECK(f->SetFMUstate(c, copy));
    CHECK(f->FreeFMUstate(c, &copy));
    CHECK(f->FreeFMUstate(c, &state));
    free(bytes);
    if (state != NULL || copy != NULL) return 1;

    for (i = 0; i < n_out; i++) {
        fmi2ValueReference vr = out[i].vr;
        if (out[i].kind == 'r') {
            fmi2Real x;
            CHECK(f->GetReal(c, &vr, 1, &x));
            out[i].value = x;
        } else if (out[i].kind == 'i') {
            fmi2Integer x;
            CHECK(f->GetInteger(c, &vr, 1, &x));
            out[i].value = x;
        } else {
            fmi2Boolean x;
            CHECK(f->GetBoolean(c, &vr, 1, &x));
            out[i].value = x;
        }
    }
    *t_end = t;
    CHECK(f->Terminate(c));
    f->FreeInstance(c);
    return 0;
}

int main(int argc, char **argv) {
    Fmi2 f;
    Library h;
    double stop, step, t = 0.0;
    long cycles = 1, k;
    int a = 1, i, sep, n_out, rc;
    Output *out, *first;

    if (argc > 2 && strcmp(argv[1], "-n") == 0) {
        cycles = atol(argv[2]);
        a = 3;
        if (cycles < 1) {
            fprintf(stderr, "bad cycle count %s\n", argv[2]);
            return 2;
        }
    }
    if (argc - a < 4) {
        fprintf(stderr, "usage: %s [-n CYCLES] LIB GUID STOP STEP [starts] -- [outputs]\n",
                argv[0]);
        return 2;
    }
    stop = atof(argv[a + 2]);
    step = atof(argv[a + 3]);
    for (sep = a + 4; sep < argc && strcmp(argv[sep], "--") != 0; sep++) {
    }
    n_out = sep + 1 < argc ? argc - sep - 1 : 0;
    out = (Output *)calloc((size_t)n_out + 1, sizeof *out);
    first = (Output *)calloc((size_t)n_out + 1, sizeof *first);
    if (out == NULL || first == NULL) return 1;
    for (i = 0; i < n_out; i++) {
        const char *value;
        if (!parse(argv[sep + 1 + i], &out[i].kind, &out[i].vr, &value)) {
            fprintf(stderr, "bad output %s\n", argv[sep + 1 + i]);
            return 2;
        }
    }

    h = open_library(argv[a]);
    if (h == NULL) return 1;
    memset(&f, 0, sizeof f);
    if (!resolve_all(h, &f)) return 1;
    /* The FMU was built for the header's platform and version. */
    printf("platform %s\n", f.GetTypesPlatform());
    printf("version %s\n", f.GetVersion());
    if (strcmp(f.GetTypesPlatform(), fmi2TypesPlatform) != 0) return 1;
    if (strcmp(f.GetVersion(), fmi2Version) != 0) return 1;
    printf("resolved %d\n", resolved);

    for (k = 0; k < cycles; k++) {
        rc = run_instance(&f, argv[a + 1], stop, step, argv + a + 4, sep - (a + 4), out, n_out,
                          &t);
        if (rc != 0) {
            fprintf(stderr, "cycle %ld failed\n", k + 1);
            return rc;
        }
        /* Instances share nothing: every cycle computes the same values, to the bit. */
        for (i = 0; i < n_out; i++) {
            if (k == 0) {
                first[i] = out[i];
            } else if (memcmp(&first[i].value, &out[i].value, sizeof out[i].value) != 0) {
                fprintf(stderr, "cycle %ld: output %c:%u is %.17g, cycle 1 read %.17g\n",
                        k + 1, out[i].kind, out[i].vr, out[i].value, first[i].value);
                return 1;
            }
        }
    }
    for (i = 0; i < n_out; i++) {
        if (out[i].kind == 'r') {
            printf("r %u %.17g\n", out[i].vr, out[i].value);
        } else {
            printf("%c %u %d\n", out[i].kind, out[i].vr, (int)out[i].value);
        }
    }
    printf("time %.17g\n", t);
    free(out);
    free(first);
    close_library(h);
    return 0;
}
