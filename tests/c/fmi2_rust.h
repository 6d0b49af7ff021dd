#ifndef THERMOREG_FMI2_RUST_H
#define THERMOREG_FMI2_RUST_H

/* Generated from fmi2/src/lib.rs by cbindgen (fmi2/tests/c_header.rs): do not edit.
 * Checked against the official fmi2Functions.h by tests/c/signature_check.c. */

#include <stddef.h>

typedef int rs_fmi2Boolean;

typedef void *rs_fmi2Component;

typedef void *rs_fmi2ComponentEnvironment;

typedef void *rs_fmi2FMUstate;

typedef unsigned int rs_fmi2ValueReference;

typedef double rs_fmi2Real;

typedef int rs_fmi2Integer;

typedef char rs_fmi2Char;

typedef const rs_fmi2Char *rs_fmi2String;

typedef char rs_fmi2Byte;

typedef void (*rs_fmi2CallbackLogger)(rs_fmi2ComponentEnvironment componentEnvironment,
                                      rs_fmi2String instanceName,
                                      fmi2Status status,
                                      rs_fmi2String category,
                                      rs_fmi2String message,
                                      ...);

typedef void *(*rs_fmi2CallbackAllocateMemory)(size_t nobj, size_t size);

typedef void (*rs_fmi2CallbackFreeMemory)(void *obj);

typedef void (*rs_fmi2StepFinished)(rs_fmi2ComponentEnvironment componentEnvironment,
                                    fmi2Status status);

typedef const char *(*rs_fmi2GetTypesPlatformTYPE)(void);

typedef const char *(*rs_fmi2GetVersionTYPE)(void);

typedef fmi2Status (*rs_fmi2SetDebugLoggingTYPE)(rs_fmi2Component,
                                                 rs_fmi2Boolean,
                                                 size_t,
                                                 const rs_fmi2String*);

typedef rs_fmi2Component (*rs_fmi2InstantiateTYPE)(rs_fmi2String instanceName,
                                                   fmi2Type fmuType,
                                                   rs_fmi2String fmuGUID,
                                                   rs_fmi2String fmuResourceLocation,
                                                   const fmi2CallbackFunctions *functions,
                                                   rs_fmi2Boolean visible,
                                                   rs_fmi2Boolean loggingOn);

typedef void (*rs_fmi2FreeInstanceTYPE)(rs_fmi2Component);

typedef fmi2Status (*rs_fmi2SetupExperimentTYPE)(rs_fmi2Component,
                                                 rs_fmi2Boolean toleranceDefined,
                                                 rs_fmi2Real tolerance,
                                                 rs_fmi2Real startTime,
                                                 rs_fmi2Boolean stopTimeDefined,
                                                 rs_fmi2Real stopTime);

typedef fmi2Status (*rs_fmi2EnterInitializationModeTYPE)(rs_fmi2Component);

typedef fmi2Status (*rs_fmi2ExitInitializationModeTYPE)(rs_fmi2Component);

typedef fmi2Status (*rs_fmi2TerminateTYPE)(rs_fmi2Component);

typedef fmi2Status (*rs_fmi2ResetTYPE)(rs_fmi2Component);

typedef fmi2Status (*rs_fmi2GetRealTYPE)(rs_fmi2Component,
                                         const rs_fmi2ValueReference*,
                                         size_t,
                                         rs_fmi2Real*);

typedef fmi2Status (*rs_fmi2GetIntegerTYPE)(rs_fmi2Component,
                                            const rs_fmi2ValueReference*,
                                            size_t,
                                            rs_fmi2Integer*);

typedef fmi2Status (*rs_fmi2GetBooleanTYPE)(rs_fmi2Component,
                                            const rs_fmi2ValueReference*,
                                            size_t,
                                            rs_fmi2Boolean*);

typedef fmi2Status (*rs_fmi2GetStringTYPE)(rs_fmi2Component,
                                           const rs_fmi2ValueReference*,
                                           size_t,
                                           rs_fmi2String*);

typedef fmi2Status (*rs_fmi2SetRealTYPE)(rs_fmi2Component,
                                         const rs_fmi2ValueReference*,
                                         size_t,
                                         const rs_fmi2Real*);

typedef fmi2Status (*rs_fmi2SetIntegerTYPE)(rs_fmi2Component,
                                            const rs_fmi2ValueReference*,
                                            size_t,
                                            const rs_fmi2Integer*);

typedef fmi2Status (*rs_fmi2SetBooleanTYPE)(rs_fmi2Component,
                                            const rs_fmi2ValueReference*,
                                            size_t,
                                            const rs_fmi2Boolean*);

typedef fmi2Status (*rs_fmi2SetStringTYPE)(rs_fmi2Component,
                                           const rs_fmi2ValueReference*,
                                           size_t,
                                           const rs_fmi2String*);

typedef fmi2Status (*rs_fmi2GetFMUstateTYPE)(rs_fmi2Component, rs_fmi2FMUstate*);

typedef fmi2Status (*rs_fmi2SetFMUstateTYPE)(rs_fmi2Component, rs_fmi2FMUstate);

typedef fmi2Status (*rs_fmi2FreeFMUstateTYPE)(rs_fmi2Component, rs_fmi2FMUstate*);

typedef fmi2Status (*rs_fmi2SerializedFMUstateSizeTYPE)(rs_fmi2Component, rs_fmi2FMUstate, size_t*);

typedef fmi2Status (*rs_fmi2SerializeFMUstateTYPE)(rs_fmi2Component,
                                                   rs_fmi2FMUstate,
                                                   rs_fmi2Byte*,
                                                   size_t);

typedef fmi2Status (*rs_fmi2DeSerializeFMUstateTYPE)(rs_fmi2Component,
                                                     const rs_fmi2Byte*,
                                                     size_t,
                                                     rs_fmi2FMUstate*);

typedef fmi2Status (*rs_fmi2GetDirectionalDerivativeTYPE)(rs_fmi2Component,
                                                          const rs_fmi2ValueReference *vUnknown_ref,
                                                          size_t nUnknown,
                                                          const rs_fmi2ValueReference *vKnown_ref,
                                                          size_t nKnown,
                                                          const rs_fmi2Real *dvKnown,
                                                          rs_fmi2Real *dvUnknown);

typedef fmi2Status (*rs_fmi2SetRealInputDerivativesTYPE)(rs_fmi2Component,
                                                         const rs_fmi2ValueReference *vr,
                                                         size_t nvr,
                                                         const rs_fmi2Integer *order,
                                                         const rs_fmi2Real *value);

typedef fmi2Status (*rs_fmi2GetRealOutputDerivativesTYPE)(rs_fmi2Component,
                                                          const rs_fmi2ValueReference *vr,
                                                          size_t nvr,
                                                          const rs_fmi2Integer *order,
                                                          rs_fmi2Real *value);

typedef fmi2Status (*rs_fmi2DoStepTYPE)(rs_fmi2Component,
                                        rs_fmi2Real currentCommunicationPoint,
                                        rs_fmi2Real communicationStepSize,
                                        rs_fmi2Boolean noSetFMUStatePriorToCurrentPoint);

typedef fmi2Status (*rs_fmi2CancelStepTYPE)(rs_fmi2Component);

typedef fmi2Status (*rs_fmi2GetStatusTYPE)(rs_fmi2Component, fmi2StatusKind, fmi2Status*);

typedef fmi2Status (*rs_fmi2GetRealStatusTYPE)(rs_fmi2Component, fmi2StatusKind, rs_fmi2Real*);

typedef fmi2Status (*rs_fmi2GetIntegerStatusTYPE)(rs_fmi2Component, fmi2StatusKind, rs_fmi2Integer*);

typedef fmi2Status (*rs_fmi2GetBooleanStatusTYPE)(rs_fmi2Component, fmi2StatusKind, rs_fmi2Boolean*);

typedef fmi2Status (*rs_fmi2GetStringStatusTYPE)(rs_fmi2Component, fmi2StatusKind, rs_fmi2String*);

typedef fmi2Status (*rs_fmi2EnterEventModeTYPE)(rs_fmi2Component);

typedef fmi2Status (*rs_fmi2NewDiscreteStatesTYPE)(rs_fmi2Component, fmi2EventInfo *fmi2eventInfo);

typedef fmi2Status (*rs_fmi2EnterContinuousTimeModeTYPE)(rs_fmi2Component);

typedef fmi2Status (*rs_fmi2CompletedIntegratorStepTYPE)(rs_fmi2Component,
                                                         rs_fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                                         rs_fmi2Boolean *enterEventMode,
                                                         rs_fmi2Boolean *terminateSimulation);

typedef fmi2Status (*rs_fmi2SetTimeTYPE)(rs_fmi2Component, rs_fmi2Real time);

typedef fmi2Status (*rs_fmi2SetContinuousStatesTYPE)(rs_fmi2Component,
                                                     const rs_fmi2Real *x,
                                                     size_t nx);

typedef fmi2Status (*rs_fmi2GetDerivativesTYPE)(rs_fmi2Component,
                                                rs_fmi2Real *derivatives,
                                                size_t nx);

typedef fmi2Status (*rs_fmi2GetEventIndicatorsTYPE)(rs_fmi2Component,
                                                    rs_fmi2Real *eventIndicators,
                                                    size_t ni);

typedef fmi2Status (*rs_fmi2GetContinuousStatesTYPE)(rs_fmi2Component, rs_fmi2Real *x, size_t nx);

typedef fmi2Status (*rs_fmi2GetNominalsOfContinuousStatesTYPE)(rs_fmi2Component,
                                                               rs_fmi2Real *x_nominal,
                                                               size_t nx);

#define rs_fmi2True 1

#define rs_fmi2False 0

/* Values and layout as the Rust compiler sees them. */
#define rs_fmi2OK 0
#define rs_fmi2Warning 1
#define rs_fmi2Discard 2
#define rs_fmi2Error 3
#define rs_fmi2Fatal 4
#define rs_fmi2Pending 5
#define rs_fmi2ModelExchange 0
#define rs_fmi2CoSimulation 1
#define rs_fmi2DoStepStatus 0
#define rs_fmi2PendingStatus 1
#define rs_fmi2LastSuccessfulTime 2
#define rs_fmi2Terminated 3
#define rs_sizeof_int_wrapper 4
#define rs_sizeof_fmi2CallbackFunctions 40
#define rs_offsetof_fmi2CallbackFunctions_logger 0
#define rs_offsetof_fmi2CallbackFunctions_allocateMemory 8
#define rs_offsetof_fmi2CallbackFunctions_freeMemory 16
#define rs_offsetof_fmi2CallbackFunctions_stepFinished 24
#define rs_offsetof_fmi2CallbackFunctions_componentEnvironment 32
#define rs_sizeof_fmi2EventInfo 32
#define rs_offsetof_fmi2EventInfo_newDiscreteStatesNeeded 0
#define rs_offsetof_fmi2EventInfo_terminateSimulation 4
#define rs_offsetof_fmi2EventInfo_nominalsOfContinuousStatesChanged 8
#define rs_offsetof_fmi2EventInfo_valuesOfContinuousStatesChanged 12
#define rs_offsetof_fmi2EventInfo_nextEventTimeDefined 16
#define rs_offsetof_fmi2EventInfo_nextEventTime 24

#endif  /* THERMOREG_FMI2_RUST_H */
