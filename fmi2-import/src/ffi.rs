//! Every `unsafe` line of the import side: loading the FMU's shared library, resolving its
//! functions, the callbacks handed to it, and the calls into it. Everything outside this
//! module is safe Rust.
//!
//! Every C type, function-pointer type included, is the `fmi2` crate's: this module declares
//! none of its own. Statuses arrive as `fmi2StatusRaw` (any `c_int`), so a foreign FMU that
//! returns a value outside the six the standard defines is reported, not undefined behaviour.
//!
//! The four typed getters and setters are one generic pair over [`Scalar`]
//! (`fmi2GetReal`/`Integer`/`Boolean`/`String` differ only in the element type and the symbol).

// Every unsafe block says why it is sound; under clippy -D warnings a block without a SAFETY
// comment is an error.
#![warn(clippy::undocumented_unsafe_blocks)]

use std::collections::VecDeque;
use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::ptr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use fmi2::*;
use libloading::Library;

use crate::error::{FmuError, FmuFailure, ImportError};

extern "C" {
    /// csrc/logger.c: the variadic logger, which formats and calls `log_sink`.
    fn fmi2_import_logger(
        environment: fmi2ComponentEnvironment,
        instance_name: fmi2String,
        status: fmi2StatusRaw,
        category: fmi2String,
        message: fmi2String,
        ...
    );
    fn calloc(count: usize, size: usize) -> *mut c_void;
    fn free(pointer: *mut c_void);
}

/// The functions of one loaded binary. Required ones are plain pointers; those only some
/// FMUs implement (`canGetAndSetFMUstate`, `canSerializeFMUstate`) are options.
#[derive(Clone, Copy)]
struct Functions {
    instantiate: fmi2InstantiateTYPE,
    free_instance: fmi2FreeInstanceTYPE,
    setup_experiment: fmi2SetupExperimentTYPE,
    enter_initialization_mode: fmi2EnterInitializationModeTYPE,
    exit_initialization_mode: fmi2ExitInitializationModeTYPE,
    terminate: fmi2TerminateTYPE,
    get_real: fmi2GetRealTYPE,
    get_integer: fmi2GetIntegerTYPE,
    get_boolean: fmi2GetBooleanTYPE,
    get_string: fmi2GetStringTYPE,
    set_real: fmi2SetRealTYPE,
    set_integer: fmi2SetIntegerTYPE,
    set_boolean: fmi2SetBooleanTYPE,
    set_string: fmi2SetStringTYPE,
    /// Absent only from the binary of a Model-Exchange-only FMU (FMI 2.0 section 2.2.1: it
    /// need not export the Co-Simulation functions).
    do_step: Option<fmi2DoStepTYPE>,
    get_fmu_state: Option<fmi2GetFMUstateTYPE>,
    set_fmu_state: Option<fmi2SetFMUstateTYPE>,
    free_fmu_state: Option<fmi2FreeFMUstateTYPE>,
    serialized_fmu_state_size: Option<fmi2SerializedFMUstateSizeTYPE>,
    serialize_fmu_state: Option<fmi2SerializeFMUstateTYPE>,
    get_real_status: Option<fmi2GetRealStatusTYPE>,
    get_boolean_status: Option<fmi2GetBooleanStatusTYPE>,
    get_version: Option<fmi2GetVersionTYPE>,
}

/// The Model Exchange functions (FMI 2.0 section 3.2), resolved only when an instance of
/// type fmi2ModelExchange is made: a Co-Simulation FMU need not export them.
#[derive(Clone, Copy)]
struct MeFunctions {
    set_time: fmi2SetTimeTYPE,
    set_continuous_states: fmi2SetContinuousStatesTYPE,
    get_derivatives: fmi2GetDerivativesTYPE,
    get_event_indicators: fmi2GetEventIndicatorsTYPE,
    get_continuous_states: fmi2GetContinuousStatesTYPE,
    get_nominals_of_continuous_states: fmi2GetNominalsOfContinuousStatesTYPE,
    enter_event_mode: fmi2EnterEventModeTYPE,
    new_discrete_states: fmi2NewDiscreteStatesTYPE,
    enter_continuous_time_mode: fmi2EnterContinuousTimeModeTYPE,
    completed_integrator_step: fmi2CompletedIntegratorStepTYPE,
}

/// What `fmi2NewDiscreteStates` reported (`fmi2EventInfo`, FMI 2.0 section 3.2.2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    /// `nextEventTime` when `nextEventTimeDefined` is true: a time event.
    pub next_event_time: Option<f64>,
}

/// What `fmi2CompletedIntegratorStep` reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepCompleted {
    /// `enterEventMode`: the FMU asks for event mode now (a step event).
    pub enter_event_mode: bool,
    pub terminate_simulation: bool,
}

/// `fmi2GetXxxTYPE` and `fmi2SetXxxTYPE` of `fmi2FunctionTypes.h` for element type `T` (the
/// same types as the `fmi2` crate's, which differ only in `T`).
type GetFn<T> =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut T) -> fmi2StatusRaw;
type SetFn<T> = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const T,
) -> fmi2StatusRaw;

/// An FMI 2.0 scalar type as the typed get/set functions move it (section 2.1.7): the C
/// element type and which two functions of the binary move it.
trait Scalar {
    type C: Copy;
    const GET: &'static str;
    const SET: &'static str;
    fn getter(functions: &Functions) -> GetFn<Self::C>;
    fn setter(functions: &Functions) -> SetFn<Self::C>;
}

macro_rules! scalar {
    ($kind:ident, $fmi:literal, $c:ty, $get:ident, $set:ident) => {
        enum $kind {}
        impl Scalar for $kind {
            type C = $c;
            const GET: &'static str = concat!("fmi2Get", $fmi);
            const SET: &'static str = concat!("fmi2Set", $fmi);
            fn getter(functions: &Functions) -> GetFn<$c> {
                functions.$get
            }
            fn setter(functions: &Functions) -> SetFn<$c> {
                functions.$set
            }
        }
    };
}

scalar!(Real, "Real", fmi2Real, get_real, set_real);
scalar!(Integer, "Integer", fmi2Integer, get_integer, set_integer);
scalar!(Boolean, "Boolean", fmi2Boolean, get_boolean, set_boolean);
scalar!(Text, "String", fmi2String, get_string, set_string);

/// A loaded FMU binary. The library stays loaded as long as any instance of it lives.
pub(crate) struct Binary {
    functions: Functions,
    /// Set when any instance of this binary returned fmi2Fatal: FMI 2.0 section 2.1.3 allows
    /// no further call of any function of the FMU, so every instance sharing the binary
    /// tests it on its cold paths (the calls outside the stepping path, and `Drop`).
    fatal: AtomicBool,
    // Declared last so the function pointers above never outlive it.
    library: Library,
}

impl Binary {
    /// Loads `path` and resolves the functions; `fmu` and `binary` name them in errors.
    /// `co_simulation`: the FMU declares Co-Simulation, so `fmi2DoStep` is required.
    pub(crate) fn load(
        path: &Path,
        fmu: &str,
        binary: &str,
        co_simulation: bool,
    ) -> Result<Binary, ImportError> {
        if !path.is_file() {
            return Err(ImportError::MissingBinary {
                fmu: fmu.into(),
                binary: binary.into(),
            });
        }
        let bytes = std::fs::read(path).map_err(|e| ImportError::Load {
            fmu: fmu.into(),
            binary: binary.into(),
            reason: format!("cannot be read ({e})"),
        })?;
        crate::elf::check(&bytes).map_err(|problem| ImportError::Load {
            fmu: fmu.into(),
            binary: binary.into(),
            reason: format!("it {problem}"),
        })?;
        drop(bytes);
        // SAFETY: loading a library runs its initialisers; that is the contract of importing
        // an FMU. The library is loaded with RTLD_LOCAL (libloading's default), so the fmi2*
        // symbols of several FMUs do not clash.
        let library = unsafe { Library::new(path) }.map_err(|e| ImportError::Load {
            fmu: fmu.into(),
            binary: binary.into(),
            reason: with_preload_hint(e.to_string()),
        })?;
        let mut missing = Vec::new();
        // Each name is a function of FMI 2.0 and each field's type the `fmi2` crate's type of
        // that function (the types `resolve` needs), checked against fmi2FunctionTypes.h by
        // tests/c/signature_check.c.
        macro_rules! required {
            ($name:literal) => {{
                // SAFETY: see above: the field's type is the standard's type of `$name`.
                let function = unsafe { resolve(&library, $name) };
                if function.is_none() {
                    missing.push($name.to_string());
                }
                function
            }};
        }
        macro_rules! optional {
            ($name:literal) => {
                // SAFETY: see above: the field's type is the standard's type of `$name`.
                unsafe { resolve(&library, $name) }
            };
        }
        let instantiate = required!("fmi2Instantiate");
        let free_instance = required!("fmi2FreeInstance");
        let setup_experiment = required!("fmi2SetupExperiment");
        let enter_initialization_mode = required!("fmi2EnterInitializationMode");
        let exit_initialization_mode = required!("fmi2ExitInitializationMode");
        let terminate = required!("fmi2Terminate");
        let get_real = required!("fmi2GetReal");
        let get_integer = required!("fmi2GetInteger");
        let get_boolean = required!("fmi2GetBoolean");
        let get_string = required!("fmi2GetString");
        let set_real = required!("fmi2SetReal");
        let set_integer = required!("fmi2SetInteger");
        let set_boolean = required!("fmi2SetBoolean");
        let set_string = required!("fmi2SetString");
        let do_step = if co_simulation {
            required!("fmi2DoStep").map(Some)
        } else {
            Some(optional!("fmi2DoStep"))
        };
        let functions = match (
            instantiate,
            free_instance,
            setup_experiment,
            enter_initialization_mode,
            exit_initialization_mode,
            terminate,
            get_real,
            get_integer,
            get_boolean,
            get_string,
            set_real,
            set_integer,
            set_boolean,
            set_string,
            do_step,
        ) {
            (
                Some(instantiate),
                Some(free_instance),
                Some(setup_experiment),
                Some(enter_initialization_mode),
                Some(exit_initialization_mode),
                Some(terminate),
                Some(get_real),
                Some(get_integer),
                Some(get_boolean),
                Some(get_string),
                Some(set_real),
                Some(set_integer),
                Some(set_boolean),
                Some(set_string),
                Some(do_step),
            ) => Functions {
                instantiate,
                free_instance,
                setup_experiment,
                enter_initialization_mode,
                exit_initialization_mode,
                terminate,
                get_real,
                get_integer,
                get_boolean,
                get_string,
                set_real,
                set_integer,
                set_boolean,
                set_string,
                do_step,
                get_fmu_state: optional!("fmi2GetFMUstate"),
                set_fmu_state: optional!("fmi2SetFMUstate"),
                free_fmu_state: optional!("fmi2FreeFMUstate"),
                serialized_fmu_state_size: optional!("fmi2SerializedFMUstateSize"),
                serialize_fmu_state: optional!("fmi2SerializeFMUstate"),
                get_real_status: optional!("fmi2GetRealStatus"),
                get_boolean_status: optional!("fmi2GetBooleanStatus"),
                get_version: optional!("fmi2GetVersion"),
            },
            _ => {
                return Err(ImportError::MissingSymbol {
                    fmu: fmu.into(),
                    binary: binary.into(),
                    symbols: missing,
                })
            }
        };
        Ok(Binary {
            functions,
            fatal: AtomicBool::new(false),
            library,
        })
    }

    /// Resolves the Model Exchange functions; the names of those the binary lacks.
    fn model_exchange_functions(&self) -> Result<MeFunctions, Vec<String>> {
        let mut missing = Vec::new();
        macro_rules! required {
            ($name:literal) => {{
                // SAFETY: as in `load`: each field's type is the `fmi2` crate's type of
                // `$name` (fmi2/src/lib.rs, checked against fmi2FunctionTypes.h).
                let function = unsafe { resolve(&self.library, $name) };
                if function.is_none() {
                    missing.push($name.to_string());
                }
                function
            }};
        }
        let functions = (
            required!("fmi2SetTime"),
            required!("fmi2SetContinuousStates"),
            required!("fmi2GetDerivatives"),
            required!("fmi2GetEventIndicators"),
            required!("fmi2GetContinuousStates"),
            required!("fmi2GetNominalsOfContinuousStates"),
            required!("fmi2EnterEventMode"),
            required!("fmi2NewDiscreteStates"),
            required!("fmi2EnterContinuousTimeMode"),
            required!("fmi2CompletedIntegratorStep"),
        );
        match functions {
            (
                Some(set_time),
                Some(set_continuous_states),
                Some(get_derivatives),
                Some(get_event_indicators),
                Some(get_continuous_states),
                Some(get_nominals_of_continuous_states),
                Some(enter_event_mode),
                Some(new_discrete_states),
                Some(enter_continuous_time_mode),
                Some(completed_integrator_step),
            ) => Ok(MeFunctions {
                set_time,
                set_continuous_states,
                get_derivatives,
                get_event_indicators,
                get_continuous_states,
                get_nominals_of_continuous_states,
                enter_event_mode,
                new_discrete_states,
                enter_continuous_time_mode,
                completed_integrator_step,
            }),
            _ => Err(missing),
        }
    }

    pub(crate) fn has_fmu_state_functions(&self) -> bool {
        let f = &self.functions;
        f.get_fmu_state.is_some() && f.set_fmu_state.is_some() && f.free_fmu_state.is_some()
    }

    /// What `fmi2GetVersion()` returns (FMI 2.0 section 2.1.4: "2.0" for this standard), or
    /// `None` when the binary does not export it or returns NULL.
    pub(crate) fn version(&self) -> Option<String> {
        let function = self.functions.get_version?;
        // SAFETY: the function takes nothing and returns a static NUL-terminated string
        // (or NULL, checked).
        let text = unsafe { function() };
        if text.is_null() {
            return None;
        }
        // SAFETY: non-null, NUL-terminated, owned by the library, which stays loaded.
        Some(
            unsafe { CStr::from_ptr(text) }
                .to_string_lossy()
                .into_owned(),
        )
    }
}

/// Resolves the function `name` of `library` as a pointer of type `F`; `None` if the library
/// does not export it (or exports NULL).
///
/// # Safety
/// `F` must be the C function-pointer type of the function the library exports as `name`.
unsafe fn resolve<F: Copy>(library: &Library, name: &str) -> Option<F> {
    assert_eq!(
        std::mem::size_of::<F>(),
        std::mem::size_of::<*const c_void>()
    );
    let symbol = format!("{name}\0");
    // SAFETY: reading a symbol's address has no precondition; it is typed as a plain pointer
    // here and only turned into a function pointer below.
    let address: *const c_void =
        *unsafe { library.get::<*const c_void>(symbol.as_bytes()) }.ok()?;
    if address.is_null() {
        return None;
    }
    // SAFETY: `F` is pointer-sized (asserted) and, as the caller promises, the type of the
    // function at `address`; a function pointer from a symbol address is how dlsym is used.
    Some(unsafe { std::mem::transmute_copy::<*const c_void, F>(&address) })
}

/// The component environment given to `fmi2Instantiate`: the logger's sink (first, as
/// csrc/logger.c expects) and the instance's log.
#[repr(C)]
struct LogEnvironment {
    sink: unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char),
    instance: String,
    capacity: usize,
    last: Mutex<VecDeque<String>>,
}

/// Receives each formatted message from csrc/logger.c: forwards it to the `log` crate with
/// the instance name and keeps it for error reports. Never unwinds into C.
unsafe extern "C" fn log_sink(
    environment: *mut c_void,
    instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `environment` is the `LogEnvironment` this module passed to fmi2Instantiate
        // (csrc/logger.c drops messages without one); it lives as long as the instance.
        let env = unsafe { &*(environment as *const LogEnvironment) };
        let text = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: the FMU passes NUL-terminated strings, as the standard requires.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        let (name, category, message) = (text(instance_name), text(category), text(message));
        let name = if name.is_empty() {
            env.instance.clone()
        } else {
            name
        };
        let status = fmi2Status::from_raw(status);
        let level = match status {
            Some(fmi2Status::fmi2OK) | Some(fmi2Status::fmi2Pending) => log::Level::Info,
            Some(fmi2Status::fmi2Warning) | Some(fmi2Status::fmi2Discard) => log::Level::Warn,
            _ => log::Level::Error,
        };
        let status_name = status.map(fmi2Status::name).unwrap_or("invalid status");
        log::log!(target: "fmu", level, "[{name}] {status_name} {category}: {message}");
        if let Ok(mut last) = env.last.lock() {
            if last.len() == env.capacity {
                last.pop_front();
            }
            last.push_back(format!("[{status_name}] {category}: {message}"));
        }
    }));
}

unsafe extern "C" fn allocate_memory(count: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc with any arguments is sound; FMI requires zeroed memory, as calloc gives.
    unsafe { calloc(count, size) }
}

unsafe extern "C" fn free_memory(pointer: *mut c_void) {
    // SAFETY: the FMU frees only what allocate_memory returned (or NULL).
    unsafe { free(pointer) }
}

/// What the stubs of [`Instance::refuse_after_fatal`] answer. Never read as the FMU's
/// status: the caller's cold path decides by the instance's state (the fatal flag, whether
/// the binary has fmi2DoStep) that the FMU was not called.
const REFUSED: fmi2StatusRaw = fmi2StatusRaw::fmi2Error;

/// A typed get function that calls nothing (after fmi2Fatal).
unsafe extern "C" fn refused_get<T>(
    _: fmi2Component,
    _: *const fmi2ValueReference,
    _: usize,
    _: *mut T,
) -> fmi2StatusRaw {
    REFUSED
}

/// A typed set function that calls nothing (after fmi2Fatal).
unsafe extern "C" fn refused_set<T>(
    _: fmi2Component,
    _: *const fmi2ValueReference,
    _: usize,
    _: *const T,
) -> fmi2StatusRaw {
    REFUSED
}

/// fmi2DoStep where the binary has none (a Model Exchange FMU) or after fmi2Fatal: calls
/// nothing.
unsafe extern "C" fn refused_do_step(
    _: fmi2Component,
    _: fmi2Real,
    _: fmi2Real,
    _: fmi2Boolean,
) -> fmi2StatusRaw {
    REFUSED
}

/// What `fmi2DoStep` reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOutcome {
    /// fmi2OK or fmi2Warning: the FMU reached the end of the step.
    Completed,
    /// fmi2Discard: the FMU could not complete the step; the master may retry a shorter one.
    Discarded,
}

/// Handle to a state saved by [`Instance::get_fmu_state`]; valid for that instance only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FmuState(usize);

/// One instance of an FMU (one `fmi2Component`). Every method maps the returned status to a
/// `Result`: fmi2OK is `Ok`, fmi2Warning is `Ok` and logged, fmi2Discard is an error except
/// from `do_step`, and fmi2Error/fmi2Fatal are errors carrying the FMU's last log lines.
/// Dropping the instance frees its saved states and the instance itself.
pub struct Instance {
    /// The binary's functions, copied: a call loads its pointer from the instance itself.
    /// After fmi2Fatal the get and set functions here are replaced by stubs that call
    /// nothing ([`Self::refuse_after_fatal`]), so that the stepping path needs no test of
    /// the fatal flag; `binary.functions` keeps the originals.
    functions: Functions,
    /// `fmi2DoStep`, or a stub that calls nothing when the binary has none or after
    /// fmi2Fatal (as `functions`).
    do_step: fmi2DoStepTYPE,
    /// Keeps the library loaded while the instance lives.
    binary: Arc<Binary>,
    component: fmi2Component,
    fmu: String,
    name: String,
    environment: Box<LogEnvironment>,
    // fmi2Instantiate may keep these pointers for the life of the instance.
    _callbacks: Box<fmi2CallbackFunctions>,
    _c_strings: [CString; 3],
    states: Vec<fmi2FMUstate>,
    /// The Model Exchange functions, for an instance of type fmi2ModelExchange.
    me: Option<MeFunctions>,
    /// After fmi2Fatal no function may be called any more, not even fmi2FreeInstance. This
    /// instance's own fmi2Fatal; another instance's is `binary.fatal` ([`Self::is_fatal`]).
    fatal: bool,
}

impl Instance {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn instantiate(
        binary: Arc<Binary>,
        fmu: &str,
        instance_name: &str,
        guid: &str,
        resource_uri: &str,
        visible: bool,
        logging_on: bool,
        log_capacity: usize,
        model_exchange: bool,
    ) -> Result<Instance, FmuError> {
        let refused = |detail: String| {
            FmuError::new(FmuFailure {
                fmu: fmu.into(),
                instance: instance_name.into(),
                function: "fmi2Instantiate",
                status: None,
                raw_status: None,
                detail: Some(detail),
                last_log: Vec::new(),
            })
        };
        if binary.fatal.load(Ordering::Relaxed) {
            return Err(refused(
                "not called: an instance of the FMU returned fmi2Fatal before (FMI 2.0 section 2.1.3: no function of the FMU may be called again)".into(),
            ));
        }
        let c_string = |s: &str, what: &str| {
            CString::new(s).map_err(|_| refused(format!("the {what} contains a NUL byte")))
        };
        let me = if model_exchange {
            let functions = binary.model_exchange_functions().map_err(|missing| {
                refused(format!(
                    "not called: Model Exchange needs functions the binary does not export: {}",
                    missing.join(", ")
                ))
            })?;
            Some(functions)
        } else {
            None
        };
        let kind = if model_exchange {
            fmi2Type::fmi2ModelExchange
        } else {
            fmi2Type::fmi2CoSimulation
        };
        let c_strings = [
            c_string(instance_name, "instance name")?,
            c_string(guid, "GUID")?,
            c_string(resource_uri, "resource location")?,
        ];
        let mut environment = Box::new(LogEnvironment {
            sink: log_sink,
            instance: instance_name.into(),
            capacity: log_capacity.max(1),
            last: Mutex::new(VecDeque::with_capacity(log_capacity.max(1))),
        });
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger: Some(fmi2_import_logger),
            allocateMemory: Some(allocate_memory),
            freeMemory: Some(free_memory),
            stepFinished: None,
            componentEnvironment: (&mut *environment as *mut LogEnvironment).cast(),
        });
        // SAFETY: all strings are NUL-terminated and, like the callbacks and the environment,
        // owned by the returned Instance, so they outlive the component.
        let component = unsafe {
            (binary.functions.instantiate)(
                c_strings[0].as_ptr(),
                kind,
                c_strings[1].as_ptr(),
                c_strings[2].as_ptr(),
                &*callbacks,
                visible as fmi2Boolean,
                logging_on as fmi2Boolean,
            )
        };
        if component.is_null() {
            let mut error = refused("it returned NULL".into());
            error.last_log = snapshot(&environment);
            return Err(error);
        }
        Ok(Instance {
            functions: binary.functions,
            do_step: binary.functions.do_step.unwrap_or(refused_do_step),
            binary,
            component,
            fmu: fmu.into(),
            name: instance_name.into(),
            environment,
            _callbacks: callbacks,
            _c_strings: c_strings,
            states: Vec::new(),
            me,
            fatal: false,
        })
    }

    /// The instance name given at instantiation.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The FMU's last log messages (oldest first).
    pub fn last_log(&self) -> Vec<String> {
        snapshot(&self.environment)
    }

    fn error(
        &self,
        function: &'static str,
        raw: Option<c_int>,
        detail: Option<String>,
    ) -> FmuError {
        let status = raw.and_then(fmi2Status::from_raw);
        FmuError::new(FmuFailure {
            fmu: self.fmu.clone(),
            instance: self.name.clone(),
            function,
            status,
            raw_status: if status.is_none() { raw } else { None },
            detail,
            last_log: self.last_log(),
        })
    }

    /// Whether this instance or another of the same binary returned fmi2Fatal (FMI 2.0
    /// section 2.1.3 forbids any further call of the FMU's functions). Tested on the cold
    /// paths only: the stepping path of this instance reaches stubs after its own fmi2Fatal
    /// ([`Self::refuse_after_fatal`]), another instance's is seen at the next call off it.
    #[inline]
    fn is_fatal(&self) -> bool {
        self.fatal || self.binary.fatal.load(Ordering::Relaxed)
    }

    #[inline]
    fn usable(&mut self, function: &'static str) -> Result<(), FmuError> {
        if self.is_fatal() {
            return Err(self.refuse_now(function));
        }
        Ok(())
    }

    /// The refusal of a call after fmi2Fatal of this instance or of another one of the same
    /// binary; in the latter case the stepping path's stubs are put in too, so that this
    /// instance's get, set and fmi2DoStep stop reaching the FMU as well.
    #[cold]
    #[inline(never)]
    fn refuse_now(&mut self, function: &'static str) -> FmuError {
        if !self.fatal {
            self.refuse_after_fatal();
        }
        self.after_fatal(function)
    }

    /// The refusal of a call after fmi2Fatal. Cold, like every message of this type: the
    /// calls of the stepping path are their tests alone (docs/speed-history.md, "master side").
    #[cold]
    #[inline(never)]
    fn after_fatal(&self, function: &'static str) -> FmuError {
        self.error(
            function,
            None,
            Some("the FMU returned fmi2Fatal before; it may not be called again".into()),
        )
    }

    /// Maps a status; `discard_ok` lets fmi2Discard through (fmi2DoStep only). fmi2OK, what
    /// nearly every call returns, is one comparison inline; the rest is out of line.
    #[inline(always)]
    fn check(
        &mut self,
        function: &'static str,
        raw: fmi2StatusRaw,
        discard_ok: bool,
    ) -> Result<fmi2Status, FmuError> {
        if raw == fmi2Status::fmi2OK {
            return Ok(fmi2Status::fmi2OK);
        }
        self.check_not_ok(function, raw, discard_ok)
    }

    /// [`Self::check`] of any status but fmi2OK.
    #[cold]
    #[inline(never)]
    fn check_not_ok(
        &mut self,
        function: &'static str,
        raw: fmi2StatusRaw,
        discard_ok: bool,
    ) -> Result<fmi2Status, FmuError> {
        match raw.known() {
            Some(fmi2Status::fmi2OK) => Ok(fmi2Status::fmi2OK),
            Some(fmi2Status::fmi2Warning) => {
                log::warn!(target: "fmu", "[{}] {function} returned fmi2Warning", self.name);
                Ok(fmi2Status::fmi2Warning)
            }
            Some(fmi2Status::fmi2Discard) if discard_ok => Ok(fmi2Status::fmi2Discard),
            status => {
                if status == Some(fmi2Status::fmi2Fatal) {
                    self.refuse_after_fatal();
                }
                Err(self.error(function, Some(raw.0), None))
            }
        }
    }

    /// FMI 2.0 section 2.1.3 (fmi2Fatal): after fmi2Fatal no function may be called. Sets
    /// the fatal flag, which every call that is not on the stepping path tests, and replaces
    /// the functions of the stepping path (the typed get and set functions, fmi2DoStep) by stubs
    /// that call nothing: their callers learn of the refusal in the cold path of the status
    /// test ([`Self::after_call`], [`Self::after_step`]), which looks at the flag first, so
    /// the common path has no test of its own.
    fn refuse_after_fatal(&mut self) {
        self.fatal = true;
        self.binary.fatal.store(true, Ordering::Relaxed);
        self.functions.get_real = refused_get;
        self.functions.get_integer = refused_get;
        self.functions.get_boolean = refused_get;
        self.functions.get_string = refused_get;
        self.functions.set_real = refused_set;
        self.functions.set_integer = refused_set;
        self.functions.set_boolean = refused_set;
        self.functions.set_string = refused_set;
        self.do_step = refused_do_step;
    }

    /// The answer of a typed get or set function that did not return fmi2OK: after
    /// fmi2Fatal the stub answered and the FMU was not called ([`Self::refuse_after_fatal`]);
    /// otherwise the status as [`Self::check`] maps it.
    #[cold]
    #[inline(never)]
    fn after_call(&mut self, function: &'static str, raw: fmi2StatusRaw) -> Result<(), FmuError> {
        if self.fatal {
            return Err(self.after_fatal(function));
        }
        self.check_not_ok(function, raw, false).map(drop)
    }

    #[inline]
    fn check_lengths(
        &self,
        function: &'static str,
        vrs: usize,
        values: usize,
    ) -> Result<(), FmuError> {
        if vrs != values {
            return Err(self.unequal_lengths(function, vrs, values));
        }
        Ok(())
    }

    #[cold]
    #[inline(never)]
    fn unequal_lengths(&self, function: &'static str, vrs: usize, values: usize) -> FmuError {
        // After fmi2Fatal that is the refusal, as it was before the lengths were looked at.
        if self.fatal {
            return self.after_fatal(function);
        }
        self.error(
            function,
            None,
            Some(format!(
                "{vrs} value references but {values} values (not called)"
            )),
        )
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), FmuError> {
        self.usable("fmi2SetupExperiment")?;
        // SAFETY: a live component and plain values.
        let raw = unsafe {
            (self.functions.setup_experiment)(
                self.component,
                tolerance.is_some() as fmi2Boolean,
                tolerance.unwrap_or(0.0),
                start_time,
                stop_time.is_some() as fmi2Boolean,
                stop_time.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", raw, false).map(drop)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmuError> {
        self.usable("fmi2EnterInitializationMode")?;
        // SAFETY: a live component.
        let raw = unsafe { (self.functions.enter_initialization_mode)(self.component) };
        self.check("fmi2EnterInitializationMode", raw, false)
            .map(drop)
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        self.usable("fmi2ExitInitializationMode")?;
        // SAFETY: a live component.
        let raw = unsafe { (self.functions.exit_initialization_mode)(self.component) };
        self.check("fmi2ExitInitializationMode", raw, false)
            .map(drop)
    }

    pub fn terminate(&mut self) -> Result<(), FmuError> {
        self.usable("fmi2Terminate")?;
        // SAFETY: a live component.
        let raw = unsafe { (self.functions.terminate)(self.component) };
        self.check("fmi2Terminate", raw, false).map(drop)
    }

    /// `fmi2GetReal`/`Integer`/`Boolean`/`String` into `values` (one element per value
    /// reference). Inline, with its messages out of line: on the stepping path it is the
    /// length test, the call and one comparison of the status (after fmi2Fatal the call
    /// reaches a stub, [`Self::refuse_after_fatal`]).
    #[inline]
    fn get<K: Scalar>(&mut self, vrs: &[u32], values: &mut [K::C]) -> Result<(), FmuError> {
        self.check_lengths(K::GET, vrs.len(), values.len())?;
        // SAFETY: a live component, and both arrays have vrs.len() elements, as the
        // function's nvr argument says (FMI 2.0 section 2.1.7); after fmi2Fatal the stub,
        // which reads nothing.
        let raw = unsafe {
            K::getter(&self.functions)(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        if raw == fmi2Status::fmi2OK {
            return Ok(());
        }
        self.after_call(K::GET, raw)
    }

    /// `fmi2SetReal`/`Integer`/`Boolean`/`String` from `values` (inline, as [`Self::get`]).
    #[inline]
    fn set<K: Scalar>(&mut self, vrs: &[u32], values: &[K::C]) -> Result<(), FmuError> {
        self.check_lengths(K::SET, vrs.len(), values.len())?;
        // SAFETY: a live component, and both arrays have vrs.len() elements, as the
        // function's nvr argument says (FMI 2.0 section 2.1.7); after fmi2Fatal the stub,
        // which reads nothing.
        let raw = unsafe {
            K::setter(&self.functions)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        };
        if raw == fmi2Status::fmi2OK {
            return Ok(());
        }
        self.after_call(K::SET, raw)
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        self.get::<Real>(vrs, values)
    }

    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        self.get::<Integer>(vrs, values)
    }

    /// Booleans as FMI passes them: 0 is false, anything else true.
    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), FmuError> {
        self.get::<Boolean>(vrs, values)
    }

    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, FmuError> {
        let mut pointers: Vec<fmi2String> = vec![ptr::null(); vrs.len()];
        self.get::<Text>(vrs, &mut pointers)?;
        Ok(pointers
            .into_iter()
            .map(|p| {
                if p.is_null() {
                    String::new()
                } else {
                    // SAFETY: non-null, and the FMU returns NUL-terminated strings that stay
                    // valid until its next call (FMI 2.0 section 2.1.7); copied at once.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect())
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        self.set::<Real>(vrs, values)
    }

    #[inline]
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        self.set::<Integer>(vrs, values)
    }

    /// Booleans as FMI passes them: 0 is false, 1 true.
    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmuError> {
        self.set::<Boolean>(vrs, values)
    }

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        self.check_lengths(Text::SET, vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|v| CString::new(*v))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| {
                self.error(
                    Text::SET,
                    None,
                    Some("a value contains a NUL byte (not called)".into()),
                )
            })?;
        // The strings in `owned` outlive the call that reads these pointers.
        let pointers: Vec<fmi2String> = owned.iter().map(|s| s.as_ptr()).collect();
        self.set::<Text>(vrs, &pointers)
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint)`. Inline, with its messages out
    /// of line, as [`Self::get`]: the call and one comparison of the status.
    #[inline]
    pub fn do_step(
        &mut self,
        t: f64,
        h: f64,
        no_set_state_prior: bool,
    ) -> Result<StepOutcome, FmuError> {
        // SAFETY: a live component and plain values (or the stub, which reads nothing).
        let raw =
            unsafe { (self.do_step)(self.component, t, h, no_set_state_prior as fmi2Boolean) };
        if raw == fmi2Status::fmi2OK {
            return Ok(StepOutcome::Completed);
        }
        self.after_step(raw)
    }

    /// [`Self::do_step`] when the answer was not fmi2OK: the stub's (no fmi2DoStep in the
    /// binary, or fmi2Fatal before: the FMU was not called), or the FMU's status.
    #[cold]
    #[inline(never)]
    fn after_step(&mut self, raw: fmi2StatusRaw) -> Result<StepOutcome, FmuError> {
        if self.fatal || self.functions.do_step.is_none() {
            return Err(self.do_step_refused());
        }
        match self.check_not_ok("fmi2DoStep", raw, true)? {
            fmi2Status::fmi2Discard => Ok(StepOutcome::Discarded),
            _ => Ok(StepOutcome::Completed),
        }
    }

    /// Why fmi2DoStep was not called: fmi2Fatal before, or no such function.
    #[cold]
    #[inline(never)]
    fn do_step_refused(&self) -> FmuError {
        if self.fatal {
            return self.after_fatal("fmi2DoStep");
        }
        self.error(
            "fmi2DoStep",
            None,
            Some("not called: the binary does not export it (a Model Exchange FMU)".into()),
        )
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)` after a discarded step, if the FMU has it.
    /// The status is mapped as every call's ([`Self::check`]): fmi2Warning is logged and the
    /// answer used; fmi2Fatal (now or before) is the error, and every later call is refused
    /// (the adaptive algorithm would restore a state next); any other status is no answer
    /// (`Ok(None)`: the FMU need not support the query).
    pub fn last_successful_time(&mut self) -> Result<Option<f64>, FmuError> {
        let Some(function) = self.functions.get_real_status else {
            return Ok(None);
        };
        self.usable("fmi2GetRealStatus")?;
        let mut time = f64::NAN;
        // SAFETY: a live component and a valid out pointer.
        let raw = unsafe {
            function(
                self.component,
                fmi2StatusKind::fmi2LastSuccessfulTime,
                &mut time,
            )
        };
        match self.check("fmi2GetRealStatus", raw, false) {
            Ok(_) => Ok(time.is_finite().then_some(time)),
            Err(e) if self.is_fatal() => Err(e),
            Err(_) => Ok(None),
        }
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)` after a discarded step: whether the FMU wants
    /// the simulation to end (FMI 2.0 section 4.2.3: the slave "wants to terminate the
    /// simulation", e.g. its model reached an end condition). `None` when the FMU does not
    /// export the function or does not answer with fmi2OK or fmi2Warning (it need not support
    /// the query); the status is mapped as in [`Self::last_successful_time`] (fmi2Fatal is the
    /// error).
    pub fn terminated(&mut self) -> Result<Option<bool>, FmuError> {
        let Some(function) = self.functions.get_boolean_status else {
            return Ok(None);
        };
        self.usable("fmi2GetBooleanStatus")?;
        let mut value: fmi2Boolean = 0;
        // SAFETY: a live component and a valid out pointer.
        let raw = unsafe { function(self.component, fmi2StatusKind::fmi2Terminated, &mut value) };
        match self.check("fmi2GetBooleanStatus", raw, false) {
            Ok(_) => Ok(Some(value != 0)),
            Err(e) if self.is_fatal() => Err(e),
            Err(_) => Ok(None),
        }
    }

    /// Whether the binary exports fmi2GetFMUstate, fmi2SetFMUstate and fmi2FreeFMUstate (the
    /// model description's canGetAndSetFMUstate must say so too before a master relies on it).
    pub fn has_fmu_state_functions(&self) -> bool {
        self.binary.has_fmu_state_functions()
    }

    fn state_function<T>(&self, function: &'static str, f: Option<T>) -> Result<T, FmuError> {
        f.ok_or_else(|| self.error(function, None, Some("the binary does not export it".into())))
    }

    fn state_pointer(
        &self,
        function: &'static str,
        state: FmuState,
    ) -> Result<fmi2FMUstate, FmuError> {
        match self.states.get(state.0) {
            Some(&p) if !p.is_null() => Ok(p),
            _ => Err(self.error(
                function,
                None,
                Some("no such saved state of this instance".into()),
            )),
        }
    }

    /// Saves the current state in a new slot.
    pub fn get_fmu_state(&mut self) -> Result<FmuState, FmuError> {
        self.usable("fmi2GetFMUstate")?;
        let function = self.state_function("fmi2GetFMUstate", self.functions.get_fmu_state)?;
        let mut state: fmi2FMUstate = ptr::null_mut();
        // SAFETY: a live component; a NULL state asks the FMU to allocate a new one.
        let raw = unsafe { function(self.component, &mut state) };
        self.check("fmi2GetFMUstate", raw, false)?;
        let slot = self
            .states
            .iter()
            .position(|p| p.is_null())
            .unwrap_or(self.states.len());
        if slot == self.states.len() {
            self.states.push(state);
        } else {
            self.states[slot] = state;
        }
        Ok(FmuState(slot))
    }

    /// Overwrites a saved state with the current one; the FMU may reuse its memory, so a
    /// master that saves every step allocates nothing after the first save.
    pub fn update_fmu_state(&mut self, state: FmuState) -> Result<(), FmuError> {
        self.usable("fmi2GetFMUstate")?;
        let function = self.state_function("fmi2GetFMUstate", self.functions.get_fmu_state)?;
        let mut pointer = self.state_pointer("fmi2GetFMUstate", state)?;
        // SAFETY: a live component and a state it returned before.
        let raw = unsafe { function(self.component, &mut pointer) };
        self.states[state.0] = pointer;
        self.check("fmi2GetFMUstate", raw, false).map(drop)
    }

    /// Restores a saved state.
    pub fn set_fmu_state(&mut self, state: FmuState) -> Result<(), FmuError> {
        self.usable("fmi2SetFMUstate")?;
        let function = self.state_function("fmi2SetFMUstate", self.functions.set_fmu_state)?;
        let pointer = self.state_pointer("fmi2SetFMUstate", state)?;
        // SAFETY: a live component and a state it returned before.
        let raw = unsafe { function(self.component, pointer) };
        self.check("fmi2SetFMUstate", raw, false).map(drop)
    }

    /// Frees a saved state; its handle is invalid afterwards.
    pub fn free_fmu_state(&mut self, state: FmuState) -> Result<(), FmuError> {
        self.usable("fmi2FreeFMUstate")?;
        let function = self.state_function("fmi2FreeFMUstate", self.functions.free_fmu_state)?;
        let mut pointer = self.state_pointer("fmi2FreeFMUstate", state)?;
        // SAFETY: a live component and a state it returned before, freed once.
        let raw = unsafe { function(self.component, &mut pointer) };
        self.states[state.0] = ptr::null_mut();
        self.check("fmi2FreeFMUstate", raw, false).map(drop)
    }

    /// Serializes a saved state (canSerializeFMUstate).
    pub fn serialize_fmu_state(&mut self, state: FmuState) -> Result<Vec<u8>, FmuError> {
        self.usable("fmi2SerializeFMUstate")?;
        let size_fn = self.state_function(
            "fmi2SerializedFMUstateSize",
            self.functions.serialized_fmu_state_size,
        )?;
        let serialize =
            self.state_function("fmi2SerializeFMUstate", self.functions.serialize_fmu_state)?;
        let pointer = self.state_pointer("fmi2SerializeFMUstate", state)?;
        let mut size = 0usize;
        // SAFETY: a live component, a state of it and a valid out pointer.
        let raw = unsafe { size_fn(self.component, pointer, &mut size) };
        self.check("fmi2SerializedFMUstateSize", raw, false)?;
        let mut bytes = vec![0u8; size];
        // SAFETY: the buffer holds `size` bytes, the size the FMU asked for.
        let raw = unsafe { serialize(self.component, pointer, bytes.as_mut_ptr().cast(), size) };
        self.check("fmi2SerializeFMUstate", raw, false)?;
        Ok(bytes)
    }
}

/// Model Exchange (FMI 2.0 section 3.2): each call returns an error on a status of
/// fmi2Discard or worse, as the Co-Simulation ones do (fmi2Discard of fmi2GetDerivatives or
/// fmi2GetEventIndicators asks the integrator for a smaller step; this master reports it as
/// the FMU's failure, naming it).
impl Instance {
    fn me(&mut self, function: &'static str) -> Result<MeFunctions, FmuError> {
        self.usable(function)?;
        self.me.ok_or_else(|| {
            self.error(
                function,
                None,
                Some("not called: the instance is not of type fmi2ModelExchange".into()),
            )
        })
    }

    /// Whether this is a Model Exchange instance.
    pub fn is_model_exchange(&self) -> bool {
        self.me.is_some()
    }

    pub fn set_time(&mut self, time: f64) -> Result<(), FmuError> {
        let f = self.me("fmi2SetTime")?;
        // SAFETY: a live component and a plain value.
        let raw = unsafe { (f.set_time)(self.component, time) };
        self.check("fmi2SetTime", raw, false).map(drop)
    }

    /// One typed array call of Model Exchange (`x` has `nx` or `ni` elements).
    fn array_call(
        &mut self,
        function: &'static str,
        call: unsafe extern "C" fn(fmi2Component, *mut f64, usize) -> fmi2StatusRaw,
        values: &mut [f64],
    ) -> Result<(), FmuError> {
        // SAFETY: a live component and a buffer of values.len() elements, the count passed.
        let raw = unsafe { call(self.component, values.as_mut_ptr(), values.len()) };
        self.check(function, raw, false).map(drop)
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmuError> {
        let f = self.me("fmi2SetContinuousStates")?;
        // SAFETY: a live component and x.len() elements, the count passed.
        let raw = unsafe { (f.set_continuous_states)(self.component, x.as_ptr(), x.len()) };
        self.check("fmi2SetContinuousStates", raw, false).map(drop)
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmuError> {
        let f = self.me("fmi2GetDerivatives")?;
        self.array_call("fmi2GetDerivatives", f.get_derivatives, dx)
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmuError> {
        let f = self.me("fmi2GetEventIndicators")?;
        self.array_call("fmi2GetEventIndicators", f.get_event_indicators, z)
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        let f = self.me("fmi2GetContinuousStates")?;
        self.array_call("fmi2GetContinuousStates", f.get_continuous_states, x)
    }

    pub fn get_nominals_of_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        let f = self.me("fmi2GetNominalsOfContinuousStates")?;
        self.array_call(
            "fmi2GetNominalsOfContinuousStates",
            f.get_nominals_of_continuous_states,
            x,
        )
    }

    pub fn enter_event_mode(&mut self) -> Result<(), FmuError> {
        let f = self.me("fmi2EnterEventMode")?;
        // SAFETY: a live component.
        let raw = unsafe { (f.enter_event_mode)(self.component) };
        self.check("fmi2EnterEventMode", raw, false).map(drop)
    }

    pub fn new_discrete_states(&mut self) -> Result<EventInfo, FmuError> {
        let f = self.me("fmi2NewDiscreteStates")?;
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: 0,
            nextEventTimeDefined: 0,
            nextEventTime: 0.0,
        };
        // SAFETY: a live component and a valid fmi2EventInfo to fill in.
        let raw = unsafe { (f.new_discrete_states)(self.component, &mut info) };
        self.check("fmi2NewDiscreteStates", raw, false)?;
        Ok(EventInfo {
            new_discrete_states_needed: info.newDiscreteStatesNeeded != 0,
            terminate_simulation: info.terminateSimulation != 0,
            nominals_of_continuous_states_changed: info.nominalsOfContinuousStatesChanged != 0,
            values_of_continuous_states_changed: info.valuesOfContinuousStatesChanged != 0,
            next_event_time: (info.nextEventTimeDefined != 0).then_some(info.nextEventTime),
        })
    }

    pub fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError> {
        let f = self.me("fmi2EnterContinuousTimeMode")?;
        // SAFETY: a live component.
        let raw = unsafe { (f.enter_continuous_time_mode)(self.component) };
        self.check("fmi2EnterContinuousTimeMode", raw, false)
            .map(drop)
    }

    /// `fmi2CompletedIntegratorStep(noSetFMUStatePriorToCurrentPoint)`.
    pub fn completed_integrator_step(
        &mut self,
        no_set_state_prior: bool,
    ) -> Result<StepCompleted, FmuError> {
        let f = self.me("fmi2CompletedIntegratorStep")?;
        let (mut enter, mut terminate): (fmi2Boolean, fmi2Boolean) = (0, 0);
        // SAFETY: a live component and two valid out pointers.
        let raw = unsafe {
            (f.completed_integrator_step)(
                self.component,
                no_set_state_prior as fmi2Boolean,
                &mut enter,
                &mut terminate,
            )
        };
        self.check("fmi2CompletedIntegratorStep", raw, false)?;
        Ok(StepCompleted {
            enter_event_mode: enter != 0,
            terminate_simulation: terminate != 0,
        })
    }
}

fn snapshot(environment: &LogEnvironment) -> Vec<String> {
    environment
        .last
        .lock()
        .map(|l| l.iter().cloned().collect())
        .unwrap_or_default()
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.is_fatal() {
            // The standard allows no call after fmi2Fatal of any instance of the FMU (FMI 2.0
            // section 2.1.3), fmi2FreeInstance included: leak rather than crash.
            return;
        }
        if let Some(free_state) = self.functions.free_fmu_state {
            for pointer in self.states.iter_mut().filter(|p| !p.is_null()) {
                // SAFETY: a live component and a state it returned; each freed once.
                unsafe { free_state(self.component, pointer) };
            }
        }
        // SAFETY: the component is live and freed exactly once; the callbacks and the log
        // environment it may use are dropped only after this call.
        unsafe { (self.functions.free_instance)(self.component) };
    }
}

/// `reason` with a hint when the loader found an undefined Python symbol (`undefined symbol:
/// PyFloat_Type`): the binary expects its host to be Python, as pythonfmu's binaries do, and
/// `--preload` of libpython provides the symbols ([`preload_global`]).
fn with_preload_hint(reason: String) -> String {
    let python = reason
        .split("undefined symbol: ")
        .nth(1)
        .is_some_and(|symbol| symbol.starts_with("Py") || symbol.starts_with("_Py"));
    if !python {
        return reason;
    }
    format!(
        "{reason} (hint: the binary expects its host to provide Python, as pythonfmu FMUs do: \
         give --preload with the libpython of the Python that built it, the LDLIBRARY in the \
         LIBDIR of `python3 -m sysconfig`)"
    )
}

/// Loads a shared library into the global symbol namespace (`RTLD_GLOBAL`) for the rest of
/// the process, for FMUs whose binary expects its host to provide symbols: pythonfmu's
/// binaries are not linked against libpython and need it loaded first (what a Python host
/// such as fmpy provides by being Python).
pub fn preload_global(path: &Path) -> Result<(), ImportError> {
    use libloading::os::unix::{Library as UnixLibrary, RTLD_GLOBAL, RTLD_NOW};
    // SAFETY: loading a library runs its initialisers; the caller names the library.
    let library =
        unsafe { UnixLibrary::open(Some(path), RTLD_NOW | RTLD_GLOBAL) }.map_err(|e| {
            ImportError::Load {
                fmu: "preload".into(),
                binary: path.display().to_string(),
                reason: e.to_string(),
            }
        })?;
    // Never unloaded: FMUs loaded later may hold pointers into it until the process ends.
    std::mem::forget(library);
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_undefined_python_symbol_gets_the_preload_hint() {
        let hinted = super::with_preload_hint(
            "/tmp/x/binaries/linux64/Plant.so: undefined symbol: PyFloat_Type".into(),
        );
        assert!(hinted.contains("--preload"), "{hinted}");
        let plain = super::with_preload_hint("x.so: undefined symbol: cblas_dgemm".into());
        assert!(!plain.contains("--preload"), "{plain}");
    }
}
