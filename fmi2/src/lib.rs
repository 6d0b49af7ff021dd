//! The C types of FMI 2.0 (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`), declared once for
//! both sides of this project and checked against the official headers.
//!
//! Why by hand and not `fmi-sys`: `fmi-sys` runs bindgen at build time, which needs libclang on
//! every machine that builds this project (DESIGN.md section 6), and its FMI 2.0 layer is all we
//! would take from it. The declarations below are few and fixed by the standard, and they are
//! not trusted: `tests/c_header.rs` generates a C header from this file with cbindgen
//! (`tests/c/fmi2_rust.h`, kept in the repository and checked to be up to date), and
//! `tests/c/signature_check.c` compiles it together with the official `fmi2Functions.h` (fmpy's
//! `c-code/`), asserting that every `fmi2XxxTYPE` here is the very C type of the standard's. The
//! export side then asserts at compile time that each exported symbol has exactly the type
//! declared here (`export_fmu!`), and the import side resolves symbols into these types.
//!
//! Values that cross the C boundary from the other side are never Rust enums: a foreign FMU or
//! host may pass any `int` where the header says `fmi2Status`, `fmi2Type` or `fmi2StatusKind`,
//! and an out-of-range value in a Rust enum is undefined behaviour. So the function types use
//! [`fmi2StatusRaw`], [`fmi2Type`] and [`fmi2StatusKind`], transparent wrappers of `c_int` with
//! the standard's values as associated constants; [`fmi2Status`] is the Rust enum of the six
//! values (FMI 2.0 section 2.1.3) that code on either side matches on after
//! [`fmi2StatusRaw::known`].
//!
//! This crate is the bottom layer of both sides: `fmi2-export` (our FMUs) and `fmi2-import`
//! (the master) depend on it and on nothing of each other.
#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::os::raw::{c_char, c_int, c_uint, c_void};

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;

pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;

/// `fmi2TypesPlatform` of the standard headers.
pub const fmi2TypesPlatform: &str = "default";
/// `fmi2Version` of the standard headers.
pub const fmi2Version: &str = "2.0";

/// `fmi2Status` as Rust code matches on it: the six values of FMI 2.0 section 2.1.3. Never
/// received from C as this type (see [`fmi2StatusRaw`]).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum fmi2Status {
    fmi2OK = 0,
    fmi2Warning = 1,
    fmi2Discard = 2,
    fmi2Error = 3,
    fmi2Fatal = 4,
    fmi2Pending = 5,
}

impl fmi2Status {
    /// Converts a raw status returned by a foreign FMU; an out-of-range value is `None`.
    pub fn from_raw(raw: c_int) -> Option<Self> {
        Some(match raw {
            0 => Self::fmi2OK,
            1 => Self::fmi2Warning,
            2 => Self::fmi2Discard,
            3 => Self::fmi2Error,
            4 => Self::fmi2Fatal,
            5 => Self::fmi2Pending,
            _ => return None,
        })
    }

    /// The name the standard gives the status, for log messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::fmi2OK => "fmi2OK",
            Self::fmi2Warning => "fmi2Warning",
            Self::fmi2Discard => "fmi2Discard",
            Self::fmi2Error => "fmi2Error",
            Self::fmi2Fatal => "fmi2Fatal",
            Self::fmi2Pending => "fmi2Pending",
        }
    }
}

/// `fmi2Status` as it crosses the C boundary: any `int`, so that a foreign FMU returning a
/// value outside the six of the standard is a value to report, not undefined behaviour. The
/// C enum `fmi2Status` has the size and passing of an `int` on every platform FMI 2.0 supports
/// (`tests/c/signature_check.c` asserts the size).
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct fmi2StatusRaw(pub c_int);

impl fmi2StatusRaw {
    pub const fmi2OK: Self = Self(fmi2Status::fmi2OK as c_int);
    pub const fmi2Warning: Self = Self(fmi2Status::fmi2Warning as c_int);
    pub const fmi2Discard: Self = Self(fmi2Status::fmi2Discard as c_int);
    pub const fmi2Error: Self = Self(fmi2Status::fmi2Error as c_int);
    pub const fmi2Fatal: Self = Self(fmi2Status::fmi2Fatal as c_int);
    pub const fmi2Pending: Self = Self(fmi2Status::fmi2Pending as c_int);

    /// The status as one of the six the standard defines, or `None` for any other value.
    pub fn known(self) -> Option<fmi2Status> {
        fmi2Status::from_raw(self.0)
    }
}

impl From<fmi2Status> for fmi2StatusRaw {
    fn from(status: fmi2Status) -> Self {
        Self(status as c_int)
    }
}

impl PartialEq<fmi2Status> for fmi2StatusRaw {
    fn eq(&self, other: &fmi2Status) -> bool {
        self.0 == *other as c_int
    }
}

impl PartialEq<fmi2StatusRaw> for fmi2Status {
    fn eq(&self, other: &fmi2StatusRaw) -> bool {
        *self as c_int == other.0
    }
}

/// `fmi2Type` (an `int` at the boundary, see the crate doc): what `fmi2Instantiate` is asked
/// to instantiate (FMI 2.0 section 2.1.5).
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct fmi2Type(pub c_int);

impl fmi2Type {
    pub const fmi2ModelExchange: Self = Self(0);
    pub const fmi2CoSimulation: Self = Self(1);
}

/// `fmi2StatusKind` (an `int` at the boundary, see the crate doc): the status a master asks
/// for with `fmi2GetXxxStatus` (FMI 2.0 section 4.2.3).
#[repr(transparent)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct fmi2StatusKind(pub c_int);

impl fmi2StatusKind {
    pub const fmi2DoStepStatus: Self = Self(0);
    pub const fmi2PendingStatus: Self = Self(1);
    pub const fmi2LastSuccessfulTime: Self = Self(2);
    pub const fmi2Terminated: Self = Self(3);
}

/// The logger is variadic in C (`const char* message, ...`). Rust can call a variadic C
/// function but cannot define one on stable, which is all the export side needs: it formats
/// the message itself and passes it as the format with no further arguments (after escaping
/// every `%` as `%%`).
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        componentEnvironment: fmi2ComponentEnvironment,
        instanceName: fmi2String,
        status: fmi2StatusRaw,
        category: fmi2String,
        message: fmi2String,
        ...
    ),
>;
pub type fmi2CallbackAllocateMemory =
    Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
pub type fmi2StepFinished = Option<
    unsafe extern "C" fn(componentEnvironment: fmi2ComponentEnvironment, status: fmi2StatusRaw),
>;

#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct fmi2CallbackFunctions {
    pub logger: fmi2CallbackLogger,
    pub allocateMemory: fmi2CallbackAllocateMemory,
    pub freeMemory: fmi2CallbackFreeMemory,
    pub stepFinished: fmi2StepFinished,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

// Function pointer types of `fmi2FunctionTypes.h` (which declares function types; these are
// pointers to them), used by the import side to resolve symbols and by the export side's
// compile-time signature checks. tests/c/signature_check.c checks each against the header.
pub type fmi2GetTypesPlatformTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi2GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi2SetDebugLoggingTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2StatusRaw;
pub type fmi2InstantiateTYPE = unsafe extern "C" fn(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component;
pub type fmi2FreeInstanceTYPE = unsafe extern "C" fn(fmi2Component);
pub type fmi2SetupExperimentTYPE = unsafe extern "C" fn(
    fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2StatusRaw;
pub type fmi2EnterInitializationModeTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2StatusRaw;
pub type fmi2ExitInitializationModeTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2StatusRaw;
pub type fmi2TerminateTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2StatusRaw;
pub type fmi2ResetTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2StatusRaw;
pub type fmi2GetRealTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *mut fmi2Real,
) -> fmi2StatusRaw;
pub type fmi2GetIntegerTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *mut fmi2Integer,
) -> fmi2StatusRaw;
pub type fmi2GetBooleanTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *mut fmi2Boolean,
) -> fmi2StatusRaw;
pub type fmi2GetStringTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *mut fmi2String,
) -> fmi2StatusRaw;
pub type fmi2SetRealTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Real,
) -> fmi2StatusRaw;
pub type fmi2SetIntegerTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
) -> fmi2StatusRaw;
pub type fmi2SetBooleanTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Boolean,
) -> fmi2StatusRaw;
pub type fmi2SetStringTYPE = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2String,
) -> fmi2StatusRaw;
pub type fmi2GetFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2StatusRaw;
pub type fmi2SetFMUstateTYPE = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2StatusRaw;
pub type fmi2FreeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2StatusRaw;
pub type fmi2SerializedFMUstateSizeTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2StatusRaw;
pub type fmi2SerializeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2StatusRaw;
pub type fmi2DeSerializeFMUstateTYPE =
    unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2StatusRaw;
pub type fmi2GetDirectionalDerivativeTYPE = unsafe extern "C" fn(
    fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2StatusRaw;
pub type fmi2SetRealInputDerivativesTYPE = unsafe extern "C" fn(
    fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2StatusRaw;
pub type fmi2GetRealOutputDerivativesTYPE = unsafe extern "C" fn(
    fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2StatusRaw;
pub type fmi2DoStepTYPE = unsafe extern "C" fn(
    fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2StatusRaw;
pub type fmi2CancelStepTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2StatusRaw;
pub type fmi2GetStatusTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2StatusRaw) -> fmi2StatusRaw;
pub type fmi2GetRealStatusTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Real) -> fmi2StatusRaw;
pub type fmi2GetIntegerStatusTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Integer) -> fmi2StatusRaw;
pub type fmi2GetBooleanStatusTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2Boolean) -> fmi2StatusRaw;
pub type fmi2GetStringStatusTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2StatusKind, *mut fmi2String) -> fmi2StatusRaw;

// Model Exchange (FMI 2.0 section 3.2): the event information `fmi2NewDiscreteStates` fills
// in, and the function types of the Model Exchange functions.

/// `fmi2EventInfo` of `fmi2FunctionTypes.h` (FMI 2.0 section 3.2.2): six fields, the Booleans
/// as `int`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

pub type fmi2EnterEventModeTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2StatusRaw;
pub type fmi2NewDiscreteStatesTYPE =
    unsafe extern "C" fn(fmi2Component, fmi2eventInfo: *mut fmi2EventInfo) -> fmi2StatusRaw;
pub type fmi2EnterContinuousTimeModeTYPE = unsafe extern "C" fn(fmi2Component) -> fmi2StatusRaw;
pub type fmi2CompletedIntegratorStepTYPE = unsafe extern "C" fn(
    fmi2Component,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
    enterEventMode: *mut fmi2Boolean,
    terminateSimulation: *mut fmi2Boolean,
) -> fmi2StatusRaw;
pub type fmi2SetTimeTYPE = unsafe extern "C" fn(fmi2Component, time: fmi2Real) -> fmi2StatusRaw;
pub type fmi2SetContinuousStatesTYPE =
    unsafe extern "C" fn(fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2StatusRaw;
pub type fmi2GetDerivativesTYPE =
    unsafe extern "C" fn(fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2StatusRaw;
pub type fmi2GetEventIndicatorsTYPE =
    unsafe extern "C" fn(fmi2Component, eventIndicators: *mut fmi2Real, ni: usize) -> fmi2StatusRaw;
pub type fmi2GetContinuousStatesTYPE =
    unsafe extern "C" fn(fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2StatusRaw;
pub type fmi2GetNominalsOfContinuousStatesTYPE =
    unsafe extern "C" fn(fmi2Component, x_nominal: *mut fmi2Real, nx: usize) -> fmi2StatusRaw;
