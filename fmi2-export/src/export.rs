//! [`export_fmu!`]: the `#[no_mangle] extern "C"` symbols of one FMU, generated once here.

/// Exports model `$model` (a [`Model`](crate::Model)) as an FMI 2.0 Co-Simulation FMU: every
/// function of `fmi2Functions.h` (Co-Simulation and common) as an unmangled C symbol of the
/// crate, each forwarding to [`ffi`](crate::ffi). Invoke it once, in the model's `cdylib` crate.
///
/// Two extra symbols let `fmu-build` read the model description and documentation from the
/// built library itself (so the packaged XML and the GUID the binary checks come from one
/// build): `thermoregModelDescription(buf, len)` and `thermoregDocumentation(buf, len)`, both
/// `size_t (char*, size_t)` with `snprintf` semantics (0 if the text cannot be generated).
///
/// The signatures are checked at compile time against the function-pointer types of
/// `fmi2FunctionTypes.h` declared in the `fmi2` crate (where those take an enum, the symbol
/// takes the `int` it is passed as, so an out-of-range value from the host is refused instead
/// of being undefined behavior).
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        const _: () = {
            use ::std::os::raw::{c_char, c_int};
            use $crate::ffi;
            use $crate::fmi2::*;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                ffi::get_types_platform()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                ffi::get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                logging_on: fmi2Boolean,
                n: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                ffi::set_debug_logging::<$model>(c, logging_on, n, categories)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                instance_name: fmi2String,
                fmu_type: c_int,
                guid: fmi2String,
                resource_location: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                ffi::instantiate::<$model>(
                    instance_name,
                    fmu_type,
                    guid,
                    resource_location,
                    functions,
                    visible,
                    logging_on,
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                ffi::free_instance::<$model>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tolerance_defined: fmi2Boolean,
                tolerance: fmi2Real,
                start_time: fmi2Real,
                stop_time_defined: fmi2Boolean,
                stop_time: fmi2Real,
            ) -> fmi2Status {
                ffi::setup_experiment::<$model>(
                    c,
                    tolerance_defined,
                    tolerance,
                    start_time,
                    stop_time_defined,
                    stop_time,
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                ffi::enter_initialization_mode::<$model>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                ffi::exit_initialization_mode::<$model>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                ffi::terminate::<$model>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                ffi::reset::<$model>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                ffi::get_real::<$model>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                ffi::get_integer::<$model>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                ffi::get_boolean::<$model>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2String,
            ) -> fmi2Status {
                ffi::get_string::<$model>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Real,
            ) -> fmi2Status {
                ffi::set_real::<$model>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Integer,
            ) -> fmi2Status {
                ffi::set_integer::<$model>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Boolean,
            ) -> fmi2Status {
                ffi::set_boolean::<$model>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2String,
            ) -> fmi2Status {
                ffi::set_string::<$model>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                ffi::get_fmu_state::<$model>(c, state)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
            ) -> fmi2Status {
                ffi::set_fmu_state::<$model>(c, state)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                ffi::free_fmu_state::<$model>(c, state)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                state: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                ffi::serialized_fmu_state_size::<$model>(c, state, size)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                ffi::serialize_fmu_state::<$model>(c, state, bytes, size)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                ffi::deserialize_fmu_state::<$model>(c, bytes, size, state)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                v_unknown_ref: *const fmi2ValueReference,
                n_unknown: usize,
                v_known_ref: *const fmi2ValueReference,
                n_known: usize,
                dv_known: *const fmi2Real,
                dv_unknown: *mut fmi2Real,
            ) -> fmi2Status {
                ffi::get_directional_derivative::<$model>(
                    c,
                    v_unknown_ref,
                    n_unknown,
                    v_known_ref,
                    n_known,
                    dv_known,
                    dv_unknown,
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                order: *const fmi2Integer,
                value: *const fmi2Real,
            ) -> fmi2Status {
                ffi::set_real_input_derivatives::<$model>(c, vr, nvr, order, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                order: *const fmi2Integer,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                ffi::get_real_output_derivatives::<$model>(c, vr, nvr, order, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                current_communication_point: fmi2Real,
                communication_step_size: fmi2Real,
                no_set_fmu_state_prior_to_current_point: fmi2Boolean,
            ) -> fmi2Status {
                ffi::do_step::<$model>(
                    c,
                    current_communication_point,
                    communication_step_size,
                    no_set_fmu_state_prior_to_current_point,
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                ffi::cancel_step::<$model>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                kind: c_int,
                value: *mut fmi2Status,
            ) -> fmi2Status {
                ffi::get_status::<$model>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                kind: c_int,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                ffi::get_real_status::<$model>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                kind: c_int,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                ffi::get_integer_status::<$model>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                kind: c_int,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                ffi::get_boolean_status::<$model>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                kind: c_int,
                value: *mut fmi2String,
            ) -> fmi2Status {
                ffi::get_string_status::<$model>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn thermoregModelDescription(
                buf: *mut c_char,
                len: usize,
            ) -> usize {
                let text =
                    ::std::panic::catch_unwind($crate::description::model_description::<$model>)
                        .unwrap_or_else(|_| Err("panic".into()));
                ffi::copy_text(text, buf, len)
            }
            #[no_mangle]
            pub unsafe extern "C" fn thermoregDocumentation(buf: *mut c_char, len: usize) -> usize {
                let text =
                    ::std::panic::catch_unwind($crate::description::documentation_html::<$model>)
                        .unwrap_or_else(|_| Err("panic".into()));
                ffi::copy_text(text, buf, len)
            }

            // Compile-time signature checks against fmi2FunctionTypes.h (see the doc above for
            // the enum-typed arguments, which are ABI-identical ints).
            const _: fmi2GetTypesPlatformTYPE = fmi2GetTypesPlatform;
            const _: fmi2GetVersionTYPE = fmi2GetVersion;
            const _: fmi2SetDebugLoggingTYPE = fmi2SetDebugLogging;
            const _: fmi2FreeInstanceTYPE = fmi2FreeInstance;
            const _: fmi2SetupExperimentTYPE = fmi2SetupExperiment;
            const _: fmi2EnterInitializationModeTYPE = fmi2EnterInitializationMode;
            const _: fmi2ExitInitializationModeTYPE = fmi2ExitInitializationMode;
            const _: fmi2TerminateTYPE = fmi2Terminate;
            const _: fmi2ResetTYPE = fmi2Reset;
            const _: fmi2GetRealTYPE = fmi2GetReal;
            const _: fmi2GetIntegerTYPE = fmi2GetInteger;
            const _: fmi2GetBooleanTYPE = fmi2GetBoolean;
            const _: fmi2GetStringTYPE = fmi2GetString;
            const _: fmi2SetRealTYPE = fmi2SetReal;
            const _: fmi2SetIntegerTYPE = fmi2SetInteger;
            const _: fmi2SetBooleanTYPE = fmi2SetBoolean;
            const _: fmi2SetStringTYPE = fmi2SetString;
            const _: fmi2GetFMUstateTYPE = fmi2GetFMUstate;
            const _: fmi2SetFMUstateTYPE = fmi2SetFMUstate;
            const _: fmi2FreeFMUstateTYPE = fmi2FreeFMUstate;
            const _: fmi2SerializedFMUstateSizeTYPE = fmi2SerializedFMUstateSize;
            const _: fmi2SerializeFMUstateTYPE = fmi2SerializeFMUstate;
            const _: fmi2DeSerializeFMUstateTYPE = fmi2DeSerializeFMUstate;
            const _: fmi2GetDirectionalDerivativeTYPE = fmi2GetDirectionalDerivative;
            const _: fmi2SetRealInputDerivativesTYPE = fmi2SetRealInputDerivatives;
            const _: fmi2GetRealOutputDerivativesTYPE = fmi2GetRealOutputDerivatives;
            const _: fmi2DoStepTYPE = fmi2DoStep;
            const _: fmi2CancelStepTYPE = fmi2CancelStep;
        };
    };
}
