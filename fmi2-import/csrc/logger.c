/*
 * The FMI 2.0 logger callback of the master.
 *
 * fmi2CallbackLogger is a C variadic function (printf-style format and arguments). Rust can
 * call variadic functions but cannot define one on stable Rust, so this file defines it: it
 * formats the message with vsnprintf and hands the finished string to a Rust function. The
 * Rust function is not linked by name; its address is the first member of the component
 * environment the master passes to fmi2Instantiate, so this file needs no Rust symbol and the
 * environment tells which instance's log the message belongs to.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*fmi2_import_sink)(void *environment, const char *instance_name, int status,
                                 const char *category, const char *message);

/* Mirrors the head of the Rust `LogEnvironment` (#[repr(C)]). */
struct fmi2_import_environment {
    fmi2_import_sink sink;
};

void fmi2_import_logger(void *environment, const char *instance_name, int status,
                        const char *category, const char *format, ...)
{
    struct fmi2_import_environment *env = environment;
    char small[1024];
    va_list args;
    int length;

    if (env == NULL || env->sink == NULL || format == NULL) {
        return; /* an FMU that passes no environment back cannot be routed */
    }
    va_start(args, format);
    length = vsnprintf(small, sizeof small, format, args);
    va_end(args);
    if (length < 0) {
        env->sink(environment, instance_name, status, category, format);
        return;
    }
    if ((size_t)length < sizeof small) {
        env->sink(environment, instance_name, status, category, small);
        return;
    }
    {
        char *large = malloc((size_t)length + 1);
        if (large == NULL) {
            env->sink(environment, instance_name, status, category, small); /* truncated */
            return;
        }
        va_start(args, format);
        vsnprintf(large, (size_t)length + 1, format, args);
        va_end(args);
        env->sink(environment, instance_name, status, category, large);
        free(large);
    }
}
