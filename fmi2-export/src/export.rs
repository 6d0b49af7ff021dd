//! [`export_fmu!`]: the `#[no_mangle] extern "C"` symbols of one FMU, generated once here.

/// Exports model `$model` (a [`Model`](crate::Model)) as an FMI 2.0 Co-Simulation FMU: every
/// function of `fmi2Functions.h` (Co-Simulation and common) as an unmangled C symbol of the
/// crate, each forwarding to [`ffi`](crate::ffi). Invoke it once, in the model's `cdylib` crate.
///
/// `export_fmu!(M, ModelExchange)` exports the Model Exchange functions too (section 3.2), for
/// a model that implements [`ModelExchange`](crate::ModelExchange) and sets
/// [`Model::MODEL_EXCHANGE`](crate::Model::MODEL_EXCHANGE); each form checks at compile time
/// that `MODEL_EXCHANGE` agrees with it, so the XML never declares functions the binary lacks.
///
/// Two extra symbols let `fmu-build` read the model description and documentation from the
/// built library itself (so the packaged XML and the GUID the binary checks come from one
/// build): `thermoregModelDescription(buf, len)` and `thermoregDocumentation(buf, len)`, both
/// `size_t (char*, size_t)` with `snprintf` semantics (0 if the text cannot be generated).
///
/// Every signature is checked at compile time to be exactly the function-pointer type the
/// `fmi2` crate declares (`const _: fmi2DoStepTYPE = fmi2DoStep;`), and those types are checked
/// against the official `fmi2FunctionTypes.h` by a C compiler (`fmi2/tests/c_header.rs`,
/// `tests/c/signature_check.c`). Statuses, `fmi2Type` and `fmi2StatusKind` are the `fmi2`
/// crate's `int` wrappers, so an out-of-range value from the host is refused instead of being
/// undefined behaviour.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::export_fmu!(@module $model, {
            // A model that declares Model Exchange must be exported with its functions.
            const _: () = assert!(
                <M as $crate::Model>::MODEL_EXCHANGE.is_none(),
                "Model::MODEL_EXCHANGE is Some: export the model with export_fmu!(M, ModelExchange)"
            );
        });
    };
    ($model:ty, ModelExchange) => {
        $crate::export_fmu!(@module $model, {
            const _: () = assert!(
                <M as $crate::Model>::MODEL_EXCHANGE.is_some(),
                "export_fmu!(M, ModelExchange) needs Model::MODEL_EXCHANGE = Some(..)"
            );

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2StatusRaw {
                ffi::set_time::<M>(c, time)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: fmi2Component,
                x: *const fmi2Real,
                nx: usize,
            ) -> fmi2StatusRaw {
                ffi::set_continuous_states::<M>(c, x, nx)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: fmi2Component,
                derivatives: *mut fmi2Real,
                nx: usize,
            ) -> fmi2StatusRaw {
                ffi::get_derivatives::<M>(c, derivatives, nx)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: fmi2Component,
                event_indicators: *mut fmi2Real,
                ni: usize,
            ) -> fmi2StatusRaw {
                ffi::get_event_indicators::<M>(c, event_indicators, ni)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: fmi2Component,
                x: *mut fmi2Real,
                nx: usize,
            ) -> fmi2StatusRaw {
                ffi::get_continuous_states::<M>(c, x, nx)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: fmi2Component,
                x_nominal: *mut fmi2Real,
                nx: usize,
            ) -> fmi2StatusRaw {
                ffi::get_nominals_of_continuous_states::<M>(c, x_nominal, nx)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2StatusRaw {
                ffi::enter_event_mode::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: fmi2Component,
                event_info: *mut fmi2EventInfo,
            ) -> fmi2StatusRaw {
                ffi::new_discrete_states::<M>(c, event_info)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(
                c: fmi2Component,
            ) -> fmi2StatusRaw {
                ffi::enter_continuous_time_mode::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: fmi2Component,
                no_set_fmu_state_prior_to_current_point: fmi2Boolean,
                enter_event_mode: *mut fmi2Boolean,
                terminate_simulation: *mut fmi2Boolean,
            ) -> fmi2StatusRaw {
                ffi::completed_integrator_step::<M>(
                    c,
                    no_set_fmu_state_prior_to_current_point,
                    enter_event_mode,
                    terminate_simulation,
                )
            }

            const _: fmi2SetTimeTYPE = fmi2SetTime;
            const _: fmi2SetContinuousStatesTYPE = fmi2SetContinuousStates;
            const _: fmi2GetDerivativesTYPE = fmi2GetDerivatives;
            const _: fmi2GetEventIndicatorsTYPE = fmi2GetEventIndicators;
            const _: fmi2GetContinuousStatesTYPE = fmi2GetContinuousStates;
            const _: fmi2GetNominalsOfContinuousStatesTYPE = fmi2GetNominalsOfContinuousStates;
            const _: fmi2EnterEventModeTYPE = fmi2EnterEventMode;
            const _: fmi2NewDiscreteStatesTYPE = fmi2NewDiscreteStates;
            const _: fmi2EnterContinuousTimeModeTYPE = fmi2EnterContinuousTimeMode;
            const _: fmi2CompletedIntegratorStepTYPE = fmi2CompletedIntegratorStep;
        });
    };
    (@module $model:ty, { $($extra:tt)* }) => {
        #[doc(hidden)]
        pub type __Fmi2ExportedModel = $model;

        /// The FMI 2.0 Co-Simulation functions of this FMU, exported as unmangled C symbols
        /// (generated by `fmi2_export::export_fmu!`; the tests call them through this path).
        #[allow(clippy::missing_safety_doc)]
        pub mod fmi2_functions {
            use ::std::os::raw::c_char;
            use $crate::ffi;
            use $crate::fmi2::*;
            type M = super::__Fmi2ExportedModel;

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
            ) -> fmi2StatusRaw {
                ffi::set_debug_logging::<M>(c, logging_on, n, categories)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                instance_name: fmi2String,
                fmu_type: fmi2Type,
                guid: fmi2String,
                resource_location: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                ffi::instantiate::<M>(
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
                ffi::free_instance::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tolerance_defined: fmi2Boolean,
                tolerance: fmi2Real,
                start_time: fmi2Real,
                stop_time_defined: fmi2Boolean,
                stop_time: fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::setup_experiment::<M>(
                    c,
                    tolerance_defined,
                    tolerance,
                    start_time,
                    stop_time_defined,
                    stop_time,
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(
                c: fmi2Component,
            ) -> fmi2StatusRaw {
                ffi::enter_initialization_mode::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2StatusRaw {
                ffi::exit_initialization_mode::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2StatusRaw {
                ffi::terminate::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2StatusRaw {
                ffi::reset::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::get_real::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Integer,
            ) -> fmi2StatusRaw {
                ffi::get_integer::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Boolean,
            ) -> fmi2StatusRaw {
                ffi::get_boolean::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2String,
            ) -> fmi2StatusRaw {
                ffi::get_string::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::set_real::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Integer,
            ) -> fmi2StatusRaw {
                ffi::set_integer::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Boolean,
            ) -> fmi2StatusRaw {
                ffi::set_boolean::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2String,
            ) -> fmi2StatusRaw {
                ffi::set_string::<M>(c, vr, nvr, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                state: *mut fmi2FMUstate,
            ) -> fmi2StatusRaw {
                ffi::get_fmu_state::<M>(c, state)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
            ) -> fmi2StatusRaw {
                ffi::set_fmu_state::<M>(c, state)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                state: *mut fmi2FMUstate,
            ) -> fmi2StatusRaw {
                ffi::free_fmu_state::<M>(c, state)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                state: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2StatusRaw {
                ffi::serialized_fmu_state_size::<M>(c, state, size)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2StatusRaw {
                ffi::serialize_fmu_state::<M>(c, state, bytes, size)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                state: *mut fmi2FMUstate,
            ) -> fmi2StatusRaw {
                ffi::deserialize_fmu_state::<M>(c, bytes, size, state)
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
            ) -> fmi2StatusRaw {
                ffi::get_directional_derivative::<M>(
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
            ) -> fmi2StatusRaw {
                ffi::set_real_input_derivatives::<M>(c, vr, nvr, order, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                order: *const fmi2Integer,
                value: *mut fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::get_real_output_derivatives::<M>(c, vr, nvr, order, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                current_communication_point: fmi2Real,
                communication_step_size: fmi2Real,
                no_set_fmu_state_prior_to_current_point: fmi2Boolean,
            ) -> fmi2StatusRaw {
                ffi::do_step::<M>(
                    c,
                    current_communication_point,
                    communication_step_size,
                    no_set_fmu_state_prior_to_current_point,
                )
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2StatusRaw {
                ffi::cancel_step::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2StatusRaw,
            ) -> fmi2StatusRaw {
                ffi::get_status::<M>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Real,
            ) -> fmi2StatusRaw {
                ffi::get_real_status::<M>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Integer,
            ) -> fmi2StatusRaw {
                ffi::get_integer_status::<M>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2Boolean,
            ) -> fmi2StatusRaw {
                ffi::get_boolean_status::<M>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                value: *mut fmi2String,
            ) -> fmi2StatusRaw {
                ffi::get_string_status::<M>(c, kind, value)
            }
            #[no_mangle]
            pub unsafe extern "C" fn thermoregModelDescription(
                buf: *mut c_char,
                len: usize,
            ) -> usize {
                let text = ::std::panic::catch_unwind($crate::description::model_description::<M>)
                    .unwrap_or_else(|_| Err("panic".into()));
                ffi::copy_text(text, buf, len)
            }
            #[no_mangle]
            pub unsafe extern "C" fn thermoregDocumentation(buf: *mut c_char, len: usize) -> usize {
                let text = ::std::panic::catch_unwind($crate::description::documentation_html::<M>)
                    .unwrap_or_else(|_| Err("panic".into()));
                ffi::copy_text(text, buf, len)
            }

            // Compile-time signature checks: each symbol has exactly the function-pointer type
            // the `fmi2` crate declares, which tests/c/signature_check.c compares with the
            // official fmi2FunctionTypes.h. A wrong parameter type here is a compile error.
            const _: fmi2GetTypesPlatformTYPE = fmi2GetTypesPlatform;
            const _: fmi2GetVersionTYPE = fmi2GetVersion;
            const _: fmi2SetDebugLoggingTYPE = fmi2SetDebugLogging;
            const _: fmi2InstantiateTYPE = fmi2Instantiate;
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
            const _: fmi2GetStatusTYPE = fmi2GetStatus;
            const _: fmi2GetRealStatusTYPE = fmi2GetRealStatus;
            const _: fmi2GetIntegerStatusTYPE = fmi2GetIntegerStatus;
            const _: fmi2GetBooleanStatusTYPE = fmi2GetBooleanStatus;
            const _: fmi2GetStringStatusTYPE = fmi2GetStringStatus;

            $($extra)*
        }
    };
}
