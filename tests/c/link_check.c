/* Links against an FMU's shared object through the prototypes of the official fmi2Functions.h
 * (fmpy's c-code/ copy, no FMI2_FUNCTION_PREFIX). Taking the address of every Co-Simulation
 * function makes the linker resolve each header name against the .so's exported symbols: a
 * function missing or exported under another name is an "undefined reference" link error.
 * Each address is stored in a pointer of the header's fmi2XxxTYPE, so the header's declaration
 * and its function type agree as well (-Wall -Werror).
 *
 * C symbols carry no types, so the link cannot see a mismatch of the arguments themselves.
 * That is checked by compilers, in two steps: signature_check.c asserts that each function
 * type of the Rust `fmi2` crate (fmi2_rust.h, generated from it by cbindgen) is the official
 * one, and export_fmu! asserts in Rust that each exported symbol has exactly that type.
 *
 * At run time it prints the number of functions and the FMU's fmi2GetVersion() / platform,
 * called through the directly linked symbols.
 */
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

#include "fmi2_table.h"

/* Not static: an external definition must be emitted whole, with a relocation for every
 * member, whatever the optimization level (a static table would be optimized down to the
 * members main() reads, and the link would check only those). */
extern const Fmi2 linked;
const Fmi2 linked = {
    fmi2GetTypesPlatform, fmi2GetVersion, fmi2SetDebugLogging, fmi2Instantiate,
    fmi2FreeInstance, fmi2SetupExperiment, fmi2EnterInitializationMode,
    fmi2ExitInitializationMode, fmi2Terminate, fmi2Reset, fmi2GetReal, fmi2GetInteger,
    fmi2GetBoolean, fmi2GetString, fmi2SetReal, fmi2SetInteger, fmi2SetBoolean,
    fmi2SetString, fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate,
    fmi2SerializedFMUstateSize, fmi2SerializeFMUstate, fmi2DeSerializeFMUstate,
    fmi2GetDirectionalDerivative, fmi2SetRealInputDerivatives, fmi2GetRealOutputDerivatives,
    fmi2DoStep, fmi2CancelStep, fmi2GetStatus, fmi2GetRealStatus, fmi2GetIntegerStatus,
    fmi2GetBooleanStatus, fmi2GetStringStatus,
};

int main(void) {
    /* Every member is a function pointer of the same size. */
    printf("linked %zu\n", sizeof linked / sizeof linked.DoStep);
    printf("version %s\n", linked.GetVersion());
    printf("platform %s\n", linked.GetTypesPlatform());
    return strcmp(linked.GetVersion(), fmi2Version) == 0 &&
                   strcmp(linked.GetTypesPlatform(), fmi2TypesPlatform) == 0
               ? 0
               : 1;
}
