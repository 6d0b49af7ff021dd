//! Test support for the FMU crates (feature `testing`, enabled only as a dev-dependency, so no
//! FMU binary contains it): a recording logger, the table of an FMU's C functions, a thin
//! driver over them, and conformance checks every FMU of this layer must pass.
//!
//! Everything here goes through the exported `extern "C"` functions, exactly as a host would,
//! except [`Slave::model`], which reads the model behind an instance so that a test can
//! compare what the C functions report with the model's own formulas.
// The FMU-state pointers a test passes go to the FMU, which checks their tag before use.
#![allow(
    clippy::missing_safety_doc,
    clippy::new_without_default,
    clippy::not_unsafe_ptr_arg_deref
)]

use std::ffi::{CStr, CString};
use std::os::raw::{c_int, c_void};
use std::ptr;
use std::sync::Mutex;

use fmi2::*;

use crate::variables::{Causality, VarType, Variability};
use crate::Model;

/// One message the FMU sent to the logger.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub instance: String,
    pub status: c_int,
    pub category: String,
    /// The text as a printf would print it (`%%` -> `%`).
    pub message: String,
    /// The format string exactly as passed.
    pub raw: String,
}

/// A host logger that keeps every message. Boxed, because its address is the
/// `componentEnvironment` the FMU hands back.
pub struct Recorder {
    records: Mutex<Vec<Record>>,
}

/// The logger as this test host defines it: non-variadic. The FMU passes the whole message as
/// the format with every `%` doubled and no further argument, so on the C ABIs of this project
/// (x86-64 System V, AArch64 Linux) a callee that reads only the five named arguments receives
/// exactly what a variadic one would (fmpy's ctypes logger works the same way).
unsafe extern "C" fn record(
    env: *mut c_void,
    instance: fmi2String,
    status: c_int,
    category: fmi2String,
    message: fmi2String,
) {
    let s = |p: fmi2String| {
        if p.is_null() {
            String::from("<NULL>")
        } else {
            // SAFETY: the FMU passes NUL-terminated strings valid for the call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    if env.is_null() {
        return;
    }
    // SAFETY: env is the Recorder registered in `callbacks`, alive while the instance lives.
    let rec = unsafe { &*(env as *const Recorder) };
    let raw = s(message);
    let r = Record {
        instance: s(instance),
        status,
        category: s(category),
        message: raw.replace("%%", "%"),
        raw,
    };
    if let Ok(mut v) = rec.records.lock() {
        v.push(r);
    }
}

impl Recorder {
    pub fn new() -> Box<Self> {
        Box::new(Self {
            records: Mutex::new(Vec::new()),
        })
    }

    /// Callback functions whose logger records into `self`.
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        type Plain = unsafe extern "C" fn(*mut c_void, fmi2String, c_int, fmi2String, fmi2String);
        // SAFETY: see `record`: the FMU calls it with the five named arguments only.
        let logger: unsafe extern "C" fn(
            fmi2ComponentEnvironment,
            fmi2String,
            fmi2StatusRaw,
            fmi2String,
            fmi2String,
            ...
        ) = unsafe { std::mem::transmute::<Plain, _>(record as Plain) };
        fmi2CallbackFunctions {
            logger: Some(logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: self as *const Self as *mut c_void,
        }
    }

    /// Takes every message recorded so far.
    pub fn take(&self) -> Vec<Record> {
        self.records
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }

    /// Takes the messages and asserts that one has error status and contains every needle.
    pub fn expect_error(&self, needles: &[&str]) -> Record {
        let all = self.take();
        match all.iter().find(|r| {
            r.status == fmi2Status::fmi2Error as c_int
                && needles.iter().all(|n| r.message.contains(n))
        }) {
            Some(r) => r.clone(),
            None => panic!("no error message containing {needles:?}; messages: {all:#?}"),
        }
    }
}

pub type TextFn = unsafe extern "C" fn(*mut std::os::raw::c_char, usize) -> usize;

/// Every function an FMU of this layer exports.
#[derive(Clone, Copy)]
pub struct Api {
    pub get_types_platform: fmi2GetTypesPlatformTYPE,
    pub get_version: fmi2GetVersionTYPE,
    pub set_debug_logging: fmi2SetDebugLoggingTYPE,
    pub instantiate: fmi2InstantiateTYPE,
    pub free_instance: fmi2FreeInstanceTYPE,
    pub setup_experiment: fmi2SetupExperimentTYPE,
    pub enter_initialization_mode: fmi2EnterInitializationModeTYPE,
    pub exit_initialization_mode: fmi2ExitInitializationModeTYPE,
    pub terminate: fmi2TerminateTYPE,
    pub reset: fmi2ResetTYPE,
    pub get_real: fmi2GetRealTYPE,
    pub get_integer: fmi2GetIntegerTYPE,
    pub get_boolean: fmi2GetBooleanTYPE,
    pub get_string: fmi2GetStringTYPE,
    pub set_real: fmi2SetRealTYPE,
    pub set_integer: fmi2SetIntegerTYPE,
    pub set_boolean: fmi2SetBooleanTYPE,
    pub set_string: fmi2SetStringTYPE,
    pub get_fmu_state: fmi2GetFMUstateTYPE,
    pub set_fmu_state: fmi2SetFMUstateTYPE,
    pub free_fmu_state: fmi2FreeFMUstateTYPE,
    pub serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE,
    pub serialize_fmu_state: fmi2SerializeFMUstateTYPE,
    pub deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE,
    pub get_directional_derivative: fmi2GetDirectionalDerivativeTYPE,
    pub set_real_input_derivatives: fmi2SetRealInputDerivativesTYPE,
    pub get_real_output_derivatives: fmi2GetRealOutputDerivativesTYPE,
    pub do_step: fmi2DoStepTYPE,
    pub cancel_step: fmi2CancelStepTYPE,
    pub get_status: fmi2GetStatusTYPE,
    pub get_real_status: fmi2GetRealStatusTYPE,
    pub get_integer_status: fmi2GetIntegerStatusTYPE,
    pub get_boolean_status: fmi2GetBooleanStatusTYPE,
    pub get_string_status: fmi2GetStringStatusTYPE,
    pub model_description: TextFn,
}

/// `fmu_api!(my_fmu_crate)`: the [`Api`] of an FMU crate that invoked `export_fmu!`.
#[macro_export]
macro_rules! fmu_api {
    ($krate:tt) => {{
        use $krate::fmi2_functions as f;
        $crate::testing::Api {
            get_types_platform: f::fmi2GetTypesPlatform,
            get_version: f::fmi2GetVersion,
            set_debug_logging: f::fmi2SetDebugLogging,
            instantiate: f::fmi2Instantiate,
            free_instance: f::fmi2FreeInstance,
            setup_experiment: f::fmi2SetupExperiment,
            enter_initialization_mode: f::fmi2EnterInitializationMode,
            exit_initialization_mode: f::fmi2ExitInitializationMode,
            terminate: f::fmi2Terminate,
            reset: f::fmi2Reset,
            get_real: f::fmi2GetReal,
            get_integer: f::fmi2GetInteger,
            get_boolean: f::fmi2GetBoolean,
            get_string: f::fmi2GetString,
            set_real: f::fmi2SetReal,
            set_integer: f::fmi2SetInteger,
            set_boolean: f::fmi2SetBoolean,
            set_string: f::fmi2SetString,
            get_fmu_state: f::fmi2GetFMUstate,
            set_fmu_state: f::fmi2SetFMUstate,
            free_fmu_state: f::fmi2FreeFMUstate,
            serialized_fmu_state_size: f::fmi2SerializedFMUstateSize,
            serialize_fmu_state: f::fmi2SerializeFMUstate,
            deserialize_fmu_state: f::fmi2DeSerializeFMUstate,
            get_directional_derivative: f::fmi2GetDirectionalDerivative,
            set_real_input_derivatives: f::fmi2SetRealInputDerivatives,
            get_real_output_derivatives: f::fmi2GetRealOutputDerivatives,
            do_step: f::fmi2DoStep,
            cancel_step: f::fmi2CancelStep,
            get_status: f::fmi2GetStatus,
            get_real_status: f::fmi2GetRealStatus,
            get_integer_status: f::fmi2GetIntegerStatus,
            get_boolean_status: f::fmi2GetBooleanStatus,
            get_string_status: f::fmi2GetStringStatus,
            model_description: f::thermoregModelDescription,
        }
    }};
}

/// A status returned by the FMU under test, which must be one of the six of FMI 2.0 section
/// 2.1.3 (anything else fails the test).
pub fn known(raw: fmi2StatusRaw) -> fmi2Status {
    raw.known()
        .unwrap_or_else(|| panic!("the FMU returned {}, not an fmi2Status", raw.0))
}

const OK: fmi2Status = fmi2Status::fmi2OK;
const ERROR: fmi2Status = fmi2Status::fmi2Error;

/// One instance, driven through the C functions; freed on drop.
pub struct Slave<'a> {
    pub api: &'a Api,
    pub c: fmi2Component,
}

impl<'a> Slave<'a> {
    /// `fmi2Instantiate` as a Co-Simulation slave with the given GUID; `None` if refused.
    pub fn instantiate(
        api: &'a Api,
        name: &str,
        guid: &str,
        rec: &Recorder,
        logging_on: bool,
    ) -> Option<Self> {
        let name = CString::new(name).ok()?;
        let guid = CString::new(guid).ok()?;
        let cb = rec.callbacks();
        let c = unsafe {
            (api.instantiate)(
                name.as_ptr(),
                fmi2Type::fmi2CoSimulation,
                guid.as_ptr(),
                ptr::null(),
                &cb,
                fmi2False,
                if logging_on { fmi2True } else { fmi2False },
            )
        };
        (!c.is_null()).then_some(Self { api, c })
    }

    /// `fmi2SetupExperiment(start)`, enter and exit initialization mode.
    pub fn setup(&self, start: f64) -> fmi2Status {
        known(unsafe { (self.api.setup_experiment)(self.c, fmi2False, 0.0, start, fmi2False, 0.0) })
    }
    pub fn enter_init(&self) -> fmi2Status {
        known(unsafe { (self.api.enter_initialization_mode)(self.c) })
    }
    pub fn exit_init(&self) -> fmi2Status {
        known(unsafe { (self.api.exit_initialization_mode)(self.c) })
    }
    pub fn init(&self, start: f64) -> fmi2Status {
        for s in [self.setup(start), self.enter_init(), self.exit_init()] {
            if s != OK {
                return s;
            }
        }
        OK
    }
    pub fn reset(&self) -> fmi2Status {
        known(unsafe { (self.api.reset)(self.c) })
    }
    pub fn terminate(&self) -> fmi2Status {
        known(unsafe { (self.api.terminate)(self.c) })
    }
    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        known(unsafe { (self.api.do_step)(self.c, t, h, fmi2True) })
    }
    pub fn set_real(&self, vr: u32, x: f64) -> fmi2Status {
        known(unsafe { (self.api.set_real)(self.c, &vr, 1, &x) })
    }
    pub fn set_integer(&self, vr: u32, x: i32) -> fmi2Status {
        known(unsafe { (self.api.set_integer)(self.c, &vr, 1, &x) })
    }
    pub fn set_boolean(&self, vr: u32, x: bool) -> fmi2Status {
        let b = if x { fmi2True } else { fmi2False };
        known(unsafe { (self.api.set_boolean)(self.c, &vr, 1, &b) })
    }
    pub fn set_string(&self, vr: u32, x: &str) -> fmi2Status {
        let Ok(s) = CString::new(x) else { return ERROR };
        let p = s.as_ptr();
        known(unsafe { (self.api.set_string)(self.c, &vr, 1, &p) })
    }
    pub fn get_reals(&self, vrs: &[u32]) -> Result<Vec<f64>, fmi2Status> {
        let mut out = vec![f64::NAN; vrs.len()];
        match known(unsafe {
            (self.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        }) {
            OK => Ok(out),
            s => Err(s),
        }
    }
    pub fn get_real(&self, vr: u32) -> Result<f64, fmi2Status> {
        self.get_reals(&[vr]).map(|v| v[0])
    }

    /// The model behind this instance: for comparing what `fmi2GetReal` reports with the
    /// model's own functions. Panics if the component does not carry the tag of a live
    /// instance.
    ///
    /// # Safety
    /// The instance must be one of model `M` (made by the `fmi2Instantiate` of an FMU of `M`
    /// linked into the test, `fmu_api!`): `Instance<M>` is not `repr(C)`, so even the tag is
    /// read at `M`'s layout, and the tag check cannot catch a wrong `M`.
    pub unsafe fn model<M: Model>(&self) -> &M {
        let inst = self.c as *const crate::instance::Instance<M>;
        assert!(!inst.is_null());
        // SAFETY: `c` is what fmi2Instantiate of model `M` returned (the caller's promise) and
        // lives as long as `self`; the tag is checked before the model is borrowed.
        let inst = unsafe { &*inst };
        assert_eq!(
            inst.tag,
            crate::instance::INSTANCE_TAG,
            "not a live instance"
        );
        inst.model()
    }
    pub fn get_integers(&self, vrs: &[u32]) -> Result<Vec<i32>, fmi2Status> {
        let mut out = vec![i32::MIN; vrs.len()];
        match known(unsafe {
            (self.api.get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        }) {
            OK => Ok(out),
            s => Err(s),
        }
    }
    pub fn get_booleans(&self, vrs: &[u32]) -> Result<Vec<bool>, fmi2Status> {
        let mut out = vec![-1; vrs.len()];
        match known(unsafe {
            (self.api.get_boolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        }) {
            OK => Ok(out.iter().map(|&b| b != fmi2False).collect()),
            s => Err(s),
        }
    }
    pub fn get_strings(&self, vrs: &[u32]) -> Result<Vec<String>, fmi2Status> {
        let mut out = vec![ptr::null(); vrs.len()];
        match known(unsafe {
            (self.api.get_string)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        }) {
            OK => Ok(out
                .iter()
                .map(|&p| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
                .collect()),
            s => Err(s),
        }
    }
    pub fn get_state(&self) -> Result<fmi2FMUstate, fmi2Status> {
        let mut s: fmi2FMUstate = ptr::null_mut();
        match known(unsafe { (self.api.get_fmu_state)(self.c, &mut s) }) {
            OK => Ok(s),
            e => Err(e),
        }
    }
    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        known(unsafe { (self.api.set_fmu_state)(self.c, s) })
    }
    pub fn free_state(&self, mut s: fmi2FMUstate) -> fmi2Status {
        known(unsafe { (self.api.free_fmu_state)(self.c, &mut s) })
    }
    pub fn serialize(&self, s: fmi2FMUstate) -> Result<Vec<u8>, fmi2Status> {
        let mut n = 0usize;
        let st = known(unsafe { (self.api.serialized_fmu_state_size)(self.c, s, &mut n) });
        if st != OK {
            return Err(st);
        }
        let mut buf = vec![0u8; n];
        match known(unsafe {
            (self.api.serialize_fmu_state)(self.c, s, buf.as_mut_ptr() as *mut fmi2Byte, n)
        }) {
            OK => Ok(buf),
            e => Err(e),
        }
    }
    pub fn deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, fmi2Status> {
        let mut s: fmi2FMUstate = ptr::null_mut();
        match known(unsafe {
            (self.api.deserialize_fmu_state)(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut s,
            )
        }) {
            OK => Ok(s),
            e => Err(e),
        }
    }
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = categories
            .iter()
            .filter_map(|c| CString::new(*c).ok())
            .collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        known(unsafe {
            (self.api.set_debug_logging)(
                self.c,
                if on { fmi2True } else { fmi2False },
                ptrs.len(),
                ptrs.as_ptr(),
            )
        })
    }
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        unsafe { (self.api.free_instance)(self.c) };
    }
}

/// Value references of a model's outputs, by type: (Real, Integer).
pub fn output_refs<M: Model>() -> (Vec<u32>, Vec<u32>) {
    let out = |t: VarType| {
        M::VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Output && v.var_type() == t)
            .map(|v| v.value_reference)
            .collect()
    };
    (out(VarType::Real), out(VarType::Integer))
}

/// Every output of the slave as raw bits (Reals) and values (Integers), for bit-for-bit
/// comparisons.
pub fn output_bits<M: Model>(s: &Slave) -> Vec<u64> {
    let (reals, ints) = output_refs::<M>();
    let mut bits: Vec<u64> = s
        .get_reals(&reals)
        .expect("fmi2GetReal of the outputs")
        .iter()
        .map(|x| x.to_bits())
        .collect();
    bits.extend(
        s.get_integers(&ints)
            .expect("fmi2GetInteger of the outputs")
            .iter()
            .map(|&i| i as u32 as u64),
    );
    bits
}

fn first<M: Model>(
    pred: impl Fn(&crate::Variable<M>) -> bool,
) -> Option<&'static crate::Variable<M>> {
    M::VARIABLES.iter().find(|v| pred(v))
}

/// The conformance checks of the state machine every FMU of this layer must pass: each
/// illegal call returns `fmi2Error` (or NULL) and logs a message naming the function and the
/// reason, and the process and the other instances live on. The instance is reset after each
/// refused call (FMI 2.0: an fmi2Error leaves the instance in the error state).
pub fn check_state_machine<M: Model>(api: &Api) {
    let guid = crate::description::guid::<M>().expect("guid");
    let rec = Recorder::new();

    // fmi2Instantiate: wrong GUID, wrong type, NULL arguments.
    assert!(Slave::instantiate(
        api,
        "bad",
        "{00000000-0000-0000-0000-000000000000}",
        &rec,
        false
    )
    .is_none());
    rec.expect_error(&["fmi2Instantiate", "GUID"]);
    let name = CString::new("x").unwrap_or_default();
    let g = CString::new(guid.clone()).unwrap_or_default();
    let cb = rec.callbacks();
    let me = unsafe {
        (api.instantiate)(
            name.as_ptr(),
            fmi2Type(0),
            g.as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        )
    };
    if M::MODEL_EXCHANGE.is_some() {
        // Both interfaces: fmi2ModelExchange is accepted (crate::testing_me checks its state
        // machine), an unknown type is refused.
        assert!(
            !me.is_null(),
            "{} offers Model Exchange",
            M::MODEL_IDENTIFIER
        );
        unsafe { (api.free_instance)(me) };
        let other = unsafe {
            (api.instantiate)(
                name.as_ptr(),
                fmi2Type(2),
                g.as_ptr(),
                ptr::null(),
                &cb,
                0,
                0,
            )
        };
        assert!(other.is_null());
        rec.expect_error(&["fmi2Instantiate", "fmuType = 2"]);
    } else {
        assert!(me.is_null());
        rec.expect_error(&["fmi2Instantiate", "Co-Simulation"]);
    }
    assert!(unsafe {
        (api.instantiate)(ptr::null(), fmi2Type(1), g.as_ptr(), ptr::null(), &cb, 0, 0)
    }
    .is_null());
    rec.expect_error(&["fmi2Instantiate", "instanceName"]);
    assert!(unsafe {
        (api.instantiate)(
            name.as_ptr(),
            fmi2Type(1),
            ptr::null(),
            ptr::null(),
            &cb,
            0,
            0,
        )
    }
    .is_null());
    rec.expect_error(&["fmi2Instantiate", "GUID"]);
    assert!(unsafe {
        (api.instantiate)(
            name.as_ptr(),
            fmi2Type(1),
            g.as_ptr(),
            ptr::null(),
            ptr::null(),
            0,
            0,
        )
    }
    .is_null());

    // A NULL component: every function answers fmi2Error (there is no logger to tell).
    let null = ptr::null_mut();
    unsafe {
        assert_eq!((api.do_step)(null, 0.0, 1.0, 0), ERROR);
        assert_eq!((api.enter_initialization_mode)(null), ERROR);
        assert_eq!((api.get_real)(null, ptr::null(), 0, ptr::null_mut()), ERROR);
        assert_eq!((api.reset)(null), ERROR);
        (api.free_instance)(null);
    }
    unsafe {
        assert_eq!(CStr::from_ptr((api.get_version)()).to_str(), Ok("2.0"));
        assert_eq!(
            CStr::from_ptr((api.get_types_platform)()).to_str(),
            Ok("default")
        );
    }

    let s =
        Slave::instantiate(api, "sm", &guid, &rec, false).expect("instantiate with the right GUID");
    let bystander =
        Slave::instantiate(api, "bystander", &guid, &rec, false).expect("second instance");
    assert_eq!(bystander.init(0.0), OK);
    let out = first::<M>(|v| v.causality == Causality::Output && v.var_type() == VarType::Real)
        .expect("a Real output");
    let input = first::<M>(|v| v.causality == Causality::Input && v.var_type() == VarType::Real);
    let fixed = first::<M>(|v| {
        v.causality == Causality::Parameter
            && v.variability == Variability::Fixed
            && v.var_type() == VarType::Real
    });
    let integer = first::<M>(|v| v.var_type() == VarType::Integer);
    let unknown = 60_000u32;

    // Calls before initialization.
    let refused = |status: fmi2Status, needles: &[&str]| {
        assert_eq!(status, ERROR, "expected fmi2Error for {needles:?}");
        rec.expect_error(needles);
        assert_eq!(s.reset(), OK, "fmi2Reset after an error");
    };
    refused(
        s.do_step(0.0, 1.0),
        &["fmi2DoStep", "illegal call sequence", "instantiated"],
    );
    refused(
        s.exit_init(),
        &["fmi2ExitInitializationMode", "illegal call sequence"],
    );
    refused(s.terminate(), &["fmi2Terminate", "illegal call sequence"]);
    refused(
        s.get_real(out.value_reference).err().unwrap_or(OK),
        &["fmi2GetReal", "illegal call sequence"],
    );
    refused(
        known(unsafe { (api.cancel_step)(s.c) }),
        &["fmi2CancelStep", "illegal call sequence"],
    );
    refused(
        s.set_real(out.value_reference, 1.0),
        &["fmi2SetReal", "may not be set"],
    );
    refused(
        s.set_real(unknown, 1.0),
        &["fmi2SetReal", "unknown Real value reference 60000"],
    );
    refused(
        known(unsafe { (api.set_real)(s.c, ptr::null(), 1, &1.0) }),
        &["fmi2SetReal", "NULL"],
    );
    refused(
        s.set_debug_logging(true, &["logNothing"]),
        &["fmi2SetDebugLogging", "unknown log category"],
    );
    assert_eq!(s.set_debug_logging(false, &["logEvents"]), OK);
    assert_eq!(s.setup(0.0), OK);
    refused(
        known(unsafe { (api.setup_experiment)(s.c, 0, 0.0, 1.0, 1, 0.5) }),
        &["fmi2SetupExperiment", "stopTime"],
    );

    // In initialization mode.
    assert_eq!(s.enter_init(), OK);
    refused(
        s.enter_init(),
        &[
            "fmi2EnterInitializationMode",
            "illegal call sequence",
            "initializationMode",
        ],
    );
    assert_eq!(s.init(0.0), OK);

    // Step complete.
    let step = |s: &Slave| {
        assert_eq!(s.init(0.0), OK);
    };
    refused(
        s.set_real(out.value_reference, 1.0),
        &["fmi2SetReal", "may not be set", "stepComplete"],
    );
    step(&s);
    if let Some(p) = fixed {
        refused(
            s.set_real(p.value_reference, 1.0),
            &["fmi2SetReal", p.name, "may not be set", "stepComplete"],
        );
        step(&s);
    }
    if let Some(i) = input {
        assert_eq!(s.set_real(i.value_reference, 21.0), OK);
    }
    refused(
        s.get_real(unknown).err().unwrap_or(OK),
        &["fmi2GetReal", "unknown Real value reference"],
    );
    step(&s);
    if let Some(i) = integer {
        refused(
            s.get_real(i.value_reference).err().unwrap_or(OK),
            &["fmi2GetReal", i.name, "not a Real variable"],
        );
        step(&s);
    }
    let mut v = 0.0;
    refused(
        known(unsafe { (api.get_real)(s.c, &out.value_reference, 1, ptr::null_mut()) }),
        &["fmi2GetReal", "NULL"],
    );
    step(&s);
    let vr = out.value_reference;
    assert_eq!(
        known(unsafe { (api.get_real)(s.c, ptr::null(), 0, ptr::null_mut()) }),
        OK,
        "nvr = 0 with NULL arrays is fine"
    );
    assert_eq!(unsafe { (api.get_real)(s.c, &vr, 1, &mut v) }, OK);
    refused(
        s.do_step(0.5, 1.0),
        &["fmi2DoStep", "currentCommunicationPoint = 0.5"],
    );
    step(&s);
    refused(
        s.do_step(0.0, 0.0),
        &["fmi2DoStep", "must be finite and > 0"],
    );
    step(&s);
    refused(
        s.do_step(0.0, -1.0),
        &["fmi2DoStep", "must be finite and > 0"],
    );
    step(&s);
    // Refused by the end of the step past the stop limit (the fast test has no finiteness
    // test of h), with the message about h.
    for h in [f64::INFINITY, f64::NAN, f64::NEG_INFINITY] {
        refused(s.do_step(0.0, h), &["fmi2DoStep", "must be finite and > 0"]);
        step(&s);
    }
    refused(s.do_step(f64::NAN, 1.0), &["fmi2DoStep", "not finite"]);
    step(&s);
    refused(
        known(unsafe { (api.get_directional_derivative)(s.c, &vr, 1, &vr, 1, &1.0, &mut v) }),
        &[
            "fmi2GetDirectionalDerivative",
            "providesDirectionalDerivative",
        ],
    );
    step(&s);
    refused(
        known(unsafe { (api.set_real_input_derivatives)(s.c, &vr, 1, &1, &1.0) }),
        &["fmi2SetRealInputDerivatives", "canInterpolateInputs"],
    );
    step(&s);
    refused(
        known(unsafe { (api.get_real_output_derivatives)(s.c, &vr, 1, &1, &mut v) }),
        &["fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder"],
    );
    step(&s);
    refused(
        known(unsafe { (api.get_fmu_state)(s.c, ptr::null_mut()) }),
        &["fmi2GetFMUstate", "NULL"],
    );
    step(&s);
    refused(s.set_state(ptr::null_mut()), &["fmi2SetFMUstate", "NULL"]);
    step(&s);
    refused(
        s.deserialize(b"not a state").err().unwrap_or(OK),
        &["fmi2DeSerializeFMUstate", "bad magic"],
    );
    step(&s);
    refused(
        s.deserialize(b"THRM").err().unwrap_or(OK),
        &["fmi2DeSerializeFMUstate", "truncated"],
    );
    step(&s);
    refused(
        s.deserialize(b"THRMFMU\0garbage-garbage")
            .err()
            .unwrap_or(OK),
        &["fmi2DeSerializeFMUstate"],
    );
    step(&s);

    // Status functions.
    let mut t_last = f64::NAN;
    assert_eq!(s.do_step(0.0, 0.25), OK);
    assert_eq!(
        unsafe { (api.get_real_status)(s.c, fmi2StatusKind::fmi2LastSuccessfulTime, &mut t_last,) },
        OK
    );
    assert_eq!(t_last, 0.25);
    let mut st = fmi2StatusRaw::fmi2OK;
    assert_eq!(
        known(unsafe { (api.get_status)(s.c, fmi2StatusKind::fmi2DoStepStatus, &mut st) }),
        fmi2Status::fmi2Discard
    );
    let mut b = -1;
    assert_eq!(
        known(unsafe { (api.get_boolean_status)(s.c, fmi2StatusKind::fmi2Terminated, &mut b) }),
        OK
    );
    assert_eq!(b, fmi2False);
    refused(
        known(unsafe { (api.get_real_status)(s.c, fmi2StatusKind(99), &mut t_last) }),
        &["fmi2GetRealStatus", "unknown fmi2StatusKind"],
    );

    // Terminated: no more steps, getters still work; then the error state allows a free.
    assert_eq!(s.init(0.0), OK);
    assert_eq!(s.terminate(), OK);
    assert!(s.get_real(vr).is_ok());
    assert_eq!(s.do_step(0.0, 1.0), ERROR);
    rec.expect_error(&["fmi2DoStep", "terminated"]);

    // A defined stopTime may be reached but not passed.
    let timed = Slave::instantiate(api, "timed", &guid, &rec, false).expect("instantiate");
    assert_eq!(
        known(unsafe { (api.setup_experiment)(timed.c, 0, 0.0, 0.0, 1, 1.0) }),
        OK
    );
    assert_eq!(timed.enter_init(), OK);
    assert_eq!(timed.exit_init(), OK);
    assert_eq!(timed.do_step(0.0, 0.5), OK);
    assert_eq!(timed.do_step(0.5, 0.5), OK);
    assert_eq!(timed.do_step(1.0, 0.5), ERROR);
    rec.expect_error(&["fmi2DoStep", "past stopTime = 1"]);

    // The other instance never noticed.
    assert_eq!(bystander.do_step(0.0, 0.5), OK);
    assert!(bystander.get_real(vr).is_ok());
}

/// Save/restore and serialize/deserialize continue bit for bit: `prepare` brings a fresh slave
/// to an interesting state, `drive(slave, k)` sets the inputs before step `k`.
pub fn check_state_round_trip<M: Model>(
    api: &Api,
    prepare: impl Fn(&Slave),
    drive: impl Fn(&Slave, usize),
    h: f64,
    steps: usize,
) {
    let guid = crate::description::guid::<M>().expect("guid");
    let rec = Recorder::new();
    let s = Slave::instantiate(api, "a", &guid, &rec, false).expect("instantiate");
    prepare(&s);
    let mut t = 0.0;
    let run = |s: &Slave, t0: f64| -> Vec<Vec<u64>> {
        (0..steps)
            .map(|k| {
                drive(s, steps + k);
                assert_eq!(
                    s.do_step(t0 + k as f64 * h, h),
                    OK,
                    "step {k}: {:?}",
                    rec.take()
                );
                output_bits::<M>(s)
            })
            .collect()
    };
    for k in 0..steps {
        drive(&s, k);
        assert_eq!(s.do_step(t, h), OK);
        t += h;
    }
    let saved = s.get_state().expect("fmi2GetFMUstate");
    let bytes = s.serialize(saved).expect("fmi2SerializeFMUstate");
    let first_run = run(&s, t);
    // Restore in place.
    assert_eq!(s.set_state(saved), OK);
    assert_eq!(run(&s, t), first_run, "after fmi2SetFMUstate");
    // Overwrite the saved state in place (non-NULL *FMUstate), restore it.
    let mut again = saved;
    assert_eq!(unsafe { (api.get_fmu_state)(s.c, &mut again) }, OK);
    assert_eq!(
        again, saved,
        "fmi2GetFMUstate with a non-NULL state reuses it"
    );
    // Deserialize into a fresh instance of the same FMU.
    let other = Slave::instantiate(api, "b", &guid, &rec, false).expect("instantiate");
    let restored = other.deserialize(&bytes).expect("fmi2DeSerializeFMUstate");
    assert_eq!(other.set_state(restored), OK);
    assert_eq!(
        run(&other, t),
        first_run,
        "after serialize / deserialize into another instance"
    );
    // The serialized form is stable: serializing the restored state gives the same bytes.
    assert_eq!(other.serialize(restored).expect("serialize"), bytes);
    // A truncated byte string or one with a flipped GUID byte is refused with a message; so is
    // every other corruption.
    assert!(other.deserialize(&bytes[..bytes.len() - 1]).is_err());
    rec.expect_error(&["fmi2DeSerializeFMUstate", "truncated"]);
    let mut flipped = bytes.clone();
    flipped[14] ^= 1;
    assert!(s.deserialize(&flipped).is_err());
    rec.expect_error(&["fmi2DeSerializeFMUstate", "corrupted"]);
    // The same GUID change with a digest that matches: a state of another model.
    assert!(s.deserialize(&resign(&flipped)).is_err());
    rec.expect_error(&["fmi2DeSerializeFMUstate", "belongs to GUID"]);
    // A version-1 state (no digest) is refused, saying so.
    let mut old = bytes.clone();
    old[8..12].copy_from_slice(&1u32.to_le_bytes());
    assert!(s.deserialize(&old).is_err());
    rec.expect_error(&["fmi2DeSerializeFMUstate", "format version 1", "older build"]);
    check_state_integrity(&other, &rec, &bytes);
    for st in [saved, restored] {
        let owner = if st == saved { &s } else { &other };
        assert_eq!(owner.free_state(st), OK);
    }
}

/// `bytes` (a serialized state) with its SHA-256 digest recomputed over its modified content:
/// what a forger (not a corruption) would produce, for the checks after the digest.
pub fn resign(bytes: &[u8]) -> Vec<u8> {
    use sha2::{Digest, Sha256};
    let n = bytes.len() - crate::state::DIGEST_LEN;
    let mut out = bytes[..n].to_vec();
    let digest = Sha256::digest(&out);
    out.extend_from_slice(&digest);
    out
}

/// How many of the corruptions of [`check_state_integrity`] `s` accepted, per kind: every
/// single-byte corruption (each position, each of the 255 other values), every truncation,
/// and extensions by 1 to 64 bytes (zeros and pseudo-random bytes). A refusal must be logged,
/// naming fmi2DeSerializeFMUstate.
pub fn state_corruptions_accepted(s: &Slave, rec: &Recorder, bytes: &[u8]) -> [(usize, usize); 3] {
    let mut tally = [(0, 0); 3];
    let mut try_one = |kind: usize, bad: &[u8]| {
        tally[kind].1 += 1;
        match s.deserialize(bad) {
            Ok(st) => {
                tally[kind].0 += 1;
                assert_eq!(s.free_state(st), OK);
            }
            Err(status) => {
                assert_eq!(status, ERROR);
                let logged = rec.take();
                assert!(
                    logged.iter().any(|r| r.status == ERROR as c_int
                        && r.message.starts_with("fmi2DeSerializeFMUstate: ")),
                    "refused without a message: {logged:?}"
                );
            }
        }
    };
    let mut bad = bytes.to_vec();
    for (k, &original) in bytes.iter().enumerate() {
        for v in (0..=255u8).filter(|&v| v != original) {
            bad[k] = v;
            try_one(0, &bad);
        }
        bad[k] = original;
    }
    for n in 0..bytes.len() {
        try_one(1, &bytes[..n]);
    }
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    for n in 1..=64 {
        let mut longer = bytes.to_vec();
        longer.resize(bytes.len() + n, 0);
        try_one(2, &longer);
        for b in &mut longer[bytes.len()..] {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            *b = x as u8;
        }
        try_one(2, &longer);
    }
    tally
}

/// Every corruption of [`state_corruptions_accepted`] is refused, and `bytes` itself is still
/// accepted afterwards.
pub fn check_state_integrity(s: &Slave, rec: &Recorder, bytes: &[u8]) {
    let tally = state_corruptions_accepted(s, rec, bytes);
    assert_eq!(
        tally.map(|(accepted, _)| accepted),
        [0; 3],
        "accepted / tried (byte, truncation, extension): {tally:?}"
    );
    assert_eq!(tally[0].1, 255 * bytes.len());
    let st = s.deserialize(bytes).expect("the intact state");
    assert_eq!(s.free_state(st), OK);
}

/// `threads` instances on as many threads, each driven like `drive`, give exactly the outputs
/// of the same runs made one after the other on one thread.
pub fn check_threads<M: Model>(
    api: &Api,
    threads: usize,
    prepare: impl Fn(&Slave, usize) + Sync,
    drive: impl Fn(&Slave, usize, usize) + Sync,
    h: f64,
    steps: usize,
) {
    let guid = crate::description::guid::<M>().expect("guid");
    let one = |id: usize| -> Vec<Vec<u64>> {
        let rec = Recorder::new();
        let s = Slave::instantiate(api, &format!("thread{id}"), &guid, &rec, true)
            .expect("instantiate");
        prepare(&s, id);
        (0..steps)
            .map(|k| {
                drive(&s, id, k);
                assert_eq!(s.do_step(k as f64 * h, h), OK);
                output_bits::<M>(&s)
            })
            .collect()
    };
    let sequential: Vec<_> = (0..threads).map(one).collect();
    let parallel: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|id| scope.spawn(move || one(id)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("thread panicked"))
            .collect()
    });
    for id in 0..threads {
        assert_eq!(
            parallel[id], sequential[id],
            "instance {id} differs between threads and sequence"
        );
    }
}

/// Fails when the kept `modelDescription/<id>.xml` differs from what the code generates, and
/// says how to regenerate it (or rewrites it when `FMI2_WRITE_MODEL_DESCRIPTIONS=1`).
pub fn check_model_description_file<M: Model>(path: &std::path::Path) {
    let generated = crate::description::model_description::<M>().expect("model description");
    if std::env::var("FMI2_WRITE_MODEL_DESCRIPTIONS").as_deref() == Ok("1") {
        std::fs::write(path, &generated).expect("write model description");
        return;
    }
    let kept = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        kept == generated,
        "{} is not what the code generates; regenerate it with \
         `cargo run --release -p fmu-build -- --write-model-descriptions` \
         (or FMI2_WRITE_MODEL_DESCRIPTIONS=1 cargo test -p <fmu crate>)",
        path.display()
    );
}

/// A global allocator that counts the live heap bytes of each thread, for [`check_no_leak`].
/// Install it in the leak test's binary:
///
/// ```text
/// #[global_allocator]
/// static ALLOCATOR: fmi2_export::testing::CountingAllocator = fmi2_export::testing::CountingAllocator::new();
/// // ... check_no_leak::<M>(&api, || ALLOCATOR.live(), prepare)
/// ```
///
/// The count is per thread because the test harness allocates on other threads while a test
/// runs (libtest's main thread, output capture): a process-wide count saw their bytes as a
/// 900-byte "leak" in about half the runs. The FMU calls run on the test's thread and the FMUs
/// start no threads, so the calling thread's balance is exactly the FMU's own.
pub struct CountingAllocator {
    _private: (),
}

thread_local! {
    // `const` initialisation and a `Cell` without destructor: reading it allocates nothing,
    // which matters inside the allocator itself.
    static LIVE_BYTES: std::cell::Cell<isize> = const { std::cell::Cell::new(0) };
    static ALLOCATIONS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

impl CountingAllocator {
    pub const fn new() -> Self {
        Self { _private: () }
    }
    /// Bytes allocated and not yet freed by the calling thread (a negative balance means it
    /// freed more than it allocated, e.g. memory another thread had allocated).
    pub fn live(&self) -> isize {
        LIVE_BYTES.with(|c| c.get())
    }
    /// Allocations (and reallocations) made by the calling thread so far.
    pub fn allocations(&self) -> u64 {
        ALLOCATIONS.with(|c| c.get())
    }
    fn add(delta: isize) {
        // `try_with`: during thread teardown the slot may be gone; such bytes are not the FMU's.
        let _ = LIVE_BYTES.try_with(|c| c.set(c.get() + delta));
    }
    fn count() {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
    }
}

impl Default for CountingAllocator {
    fn default() -> Self {
        Self::new()
    }
}

// SAFETY: every call is forwarded to the system allocator unchanged; only a counter is kept.
unsafe impl std::alloc::GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        Self::add(layout.size() as isize);
        Self::count();
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        Self::add(-(layout.size() as isize));
        // SAFETY: `ptr` came from `alloc` above, i.e. from the system allocator.
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, new_size: usize) -> *mut u8 {
        Self::add(new_size as isize - layout.size() as isize);
        Self::count();
        // SAFETY: `ptr` came from this allocator with `layout`, as the caller promises.
        unsafe { std::alloc::System.realloc(ptr, layout, new_size) }
    }
}

/// How many communication steps [`check_no_allocation_per_step`] runs.
pub const ALLOCATION_STEPS: usize = 10_000;

/// What [`check_no_allocation_per_step`] counted besides the stepping (which it asserts is
/// free of allocations after the first step).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Allocations {
    /// In the first step's three calls.
    pub first_step: u64,
    /// In the `ALLOCATION_STEPS - 1` in-place `fmi2GetFMUstate` calls after the first step.
    pub state_saves: u64,
}

/// A master's loop of [`ALLOCATION_STEPS`] steps of `h` on one instance, logging off, makes no
/// heap allocation inside the FMU after the first step: per step `fmi2SetReal` of `inputs`
/// (input `k` at `t` is `input(k, t)`), `fmi2DoStep`, `fmi2GetReal` of `outputs`. Also counted,
/// apart, and returned: `fmi2GetFMUstate` into the state saved before the first step (the
/// rollback point of an adaptive master, overwritten in place), whose cost is the model's
/// `Clone`. `allocations` reads the test binary's counting allocator for the calling thread
/// ([`CountingAllocator::allocations`]); the driver passes the arrays from the stack, so every
/// allocation counted is the FMU's.
pub fn check_no_allocation_per_step<M: Model>(
    api: &Api,
    allocations: fn() -> u64,
    prepare: impl Fn(&Slave),
    inputs: &[u32],
    input: impl Fn(usize, f64) -> f64,
    outputs: &[u32],
    h: f64,
) -> Allocations {
    const MAX: usize = 8;
    assert!(inputs.len() <= MAX && outputs.len() <= MAX);
    let guid = crate::description::guid::<M>().expect("guid");
    let rec = Recorder::new();
    let s = Slave::instantiate(api, M::MODEL_IDENTIFIER, &guid, &rec, false).expect("instantiate");
    prepare(&s);
    let mut saved = s.get_state().expect("get state");
    let mut values = [0.0; MAX];
    let mut out = [0.0; MAX];
    let mut step = |n: usize| {
        let t = n as f64 * h;
        for (k, v) in values.iter_mut().take(inputs.len()).enumerate() {
            *v = input(k, t);
        }
        // SAFETY: arrays of `inputs.len()` and `outputs.len()` elements, as the FMU reads them.
        unsafe {
            assert_eq!(
                known((api.set_real)(
                    s.c,
                    inputs.as_ptr(),
                    inputs.len(),
                    values.as_ptr()
                )),
                OK,
                "fmi2SetReal at t = {t}"
            );
            assert_eq!(
                known((api.do_step)(s.c, t, h, fmi2True)),
                OK,
                "fmi2DoStep at t = {t}"
            );
            assert_eq!(
                known((api.get_real)(
                    s.c,
                    outputs.as_ptr(),
                    outputs.len(),
                    out.as_mut_ptr()
                )),
                OK,
                "fmi2GetReal at t = {t}"
            );
        }
        assert!(
            out[..outputs.len()].iter().all(|v| v.is_finite()),
            "t = {t}: {out:?}"
        );
    };
    let before = allocations();
    step(0);
    let first = allocations() - before;
    let mut stepping = 0;
    let mut saving = 0;
    for n in 1..ALLOCATION_STEPS {
        let a = allocations();
        step(n);
        let b = allocations();
        // SAFETY: `saved` is this instance's FMU state, overwritten in place (FMI 2.0
        // section 2.1.8: a non-NULL *FMUstate given to fmi2GetFMUstate).
        let status = known(unsafe { (api.get_fmu_state)(s.c, &mut saved) });
        assert_eq!(status, OK, "fmi2GetFMUstate at step {n}");
        stepping += b - a;
        saving += allocations() - b;
    }
    assert_eq!(
        stepping,
        0,
        "{}: {stepping} allocations in fmi2SetReal/fmi2DoStep/fmi2GetReal over {} steps after the first",
        M::MODEL_IDENTIFIER,
        ALLOCATION_STEPS - 1
    );
    assert_eq!(s.free_state(saved), OK);
    assert!(rec.take().is_empty(), "logging is off, nothing is logged");
    Allocations {
        first_step: first,
        state_saves: saving,
    }
}

/// 1000 instantiate / initialize / step / save / serialize / free cycles leave the heap as it
/// was. `live_bytes` reads the test binary's counting allocator for the calling thread
/// ([`CountingAllocator::live`]), so the harness's own threads do not count.
pub fn check_no_leak<M: Model>(api: &Api, live_bytes: fn() -> isize, prepare: impl Fn(&Slave)) {
    let guid = crate::description::guid::<M>().expect("guid");
    let rec = Recorder::new();
    let cycle = || {
        let s = Slave::instantiate(api, "leak", &guid, &rec, true).expect("instantiate");
        prepare(&s);
        assert_eq!(s.do_step(0.0, 0.1), OK);
        let st = s.get_state().expect("get state");
        let bytes = s.serialize(st).expect("serialize");
        let st2 = s.deserialize(&bytes).expect("deserialize");
        assert_eq!(s.set_state(st2), OK);
        let _ = s.get_strings(&[]);
        assert_eq!(s.free_state(st), OK);
        assert_eq!(s.free_state(st2), OK);
        // An error path too: the message is formatted and logged.
        assert_eq!(s.do_step(5.0, 0.1), ERROR);
        drop(s);
        rec.take();
    };
    // Warm-up: one-time allocations of this thread (thread-locals, the logger's buffers) happen
    // here, not in the measured cycles.
    for _ in 0..3 {
        cycle();
    }
    let before = live_bytes();
    for _ in 0..1000 {
        cycle();
    }
    let after = live_bytes();
    assert_eq!(
        after,
        before,
        "heap grew by {} bytes over 1000 cycles",
        after - before
    );
}

// The range tests of the FMU crates: a documented range of a Real parameter or input, refused
// outside with the model's own message. The ranges themselves (`thermoreg::params::Range`) are
// the physics crate's, which this layer does not know: the tests pass the values and the
// messages.

/// NaN and the infinities: every documented range refuses them.
pub const NOT_FINITE: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

/// Values far outside every documented range (the ranges span at most 1e30), refused along
/// with [`NOT_FINITE`] by [`check_parameter_range`] and [`check_input_range`].
pub const FAR_OUTSIDE: [f64; 2] = [1e300, -1e300];

/// A fresh instance of `M`, named after the model, logging into `rec`.
pub fn instance<'a, M: Model>(api: &'a Api, rec: &Recorder) -> Slave<'a> {
    let guid = crate::description::guid::<M>().expect("guid");
    Slave::instantiate(api, M::MODEL_IDENTIFIER, &guid, rec, false).expect("instantiate")
}

/// A fresh instance of `M` in initialization mode (start time 0).
pub fn in_initialization_mode<'a, M: Model>(api: &'a Api, rec: &Recorder) -> Slave<'a> {
    let s = instance::<M>(api, rec);
    assert_eq!(s.setup(0.0), OK);
    assert_eq!(s.enter_init(), OK);
    s
}

/// Sets the Real parameter `vr` to `x` in initialization mode, after `prepare` (what the value
/// needs around it), and returns what fmi2ExitInitializationMode returns.
pub fn exit_init_with<M: Model>(
    api: &Api,
    rec: &Recorder,
    prepare: impl Fn(&Slave),
    vr: u32,
    x: f64,
) -> fmi2Status {
    let s = in_initialization_mode::<M>(api, rec);
    prepare(&s);
    assert_eq!(s.set_real(vr, x), OK);
    s.exit_init()
}

/// The description of the variable `name` of `M` contains `text` (its range, as the messages
/// quote it).
pub fn check_description_states<M: Model>(name: &str, text: &str) {
    let v = M::VARIABLES
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable `{name}`"));
    assert!(
        v.description.contains(text),
        "`{name}`: {:?} lacks {text}",
        v.description
    );
}

/// The range of the Real parameter `vr`, checked at fmi2ExitInitializationMode (after
/// `prepare`): each of `inside` passes; each of `refused`, [`FAR_OUTSIDE`] and [`NOT_FINITE`]
/// returns fmi2Error and logs an error of that function containing `message(x)`, the refusal
/// of the model's own range (which names the parameter, the value and the range).
pub fn check_parameter_range<M: Model>(
    api: &Api,
    prepare: impl Fn(&Slave),
    vr: u32,
    inside: &[f64],
    refused: &[f64],
    message: impl Fn(f64) -> String,
) {
    let rec = Recorder::new();
    for &x in inside {
        assert_eq!(
            exit_init_with::<M>(api, &rec, &prepare, vr, x),
            OK,
            "{x:e} is inside: {:#?}",
            rec.take()
        );
    }
    for &x in refused.iter().chain(&FAR_OUTSIDE).chain(&NOT_FINITE) {
        let expected = message(x);
        assert_eq!(
            exit_init_with::<M>(api, &rec, &prepare, vr, x),
            ERROR,
            "{expected}"
        );
        rec.expect_error(&["fmi2ExitInitializationMode", &expected]);
    }
}

/// The range of the Real input `vr`, checked at fmi2DoStep on an instance initialized after
/// `prepare`: each of `inside` steps; each of `refused`, [`FAR_OUTSIDE`] and [`NOT_FINITE`]
/// fails the step with fmi2Error, logs an error of fmi2DoStep containing `message(x)` (the
/// refusal of the model's own range), and leaves `state(slave)` as it was.
pub fn check_input_range<M: Model>(
    api: &Api,
    prepare: impl Fn(&Slave),
    vr: u32,
    inside: &[f64],
    refused: &[f64],
    message: impl Fn(f64) -> String,
    state: impl Fn(&Slave) -> Vec<u64>,
) {
    let rec = Recorder::new();
    let s = instance::<M>(api, &rec);
    prepare(&s);
    assert_eq!(s.init(0.0), OK);
    let h = 0.1;
    let mut t = 0.0;
    for &x in inside {
        assert_eq!(s.set_real(vr, x), OK);
        assert_eq!(s.do_step(t, h), OK, "{x:e} is inside: {:#?}", rec.take());
        t += h;
    }
    let saved = s.get_state().expect("fmi2GetFMUstate");
    let before = state(&s);
    for &x in refused.iter().chain(&FAR_OUTSIDE).chain(&NOT_FINITE) {
        let expected = message(x);
        assert_eq!(s.set_real(vr, x), OK);
        assert_eq!(s.do_step(t, h), ERROR, "{expected}");
        rec.expect_error(&["fmi2DoStep", &expected]);
        assert_eq!(state(&s), before, "the state changed: {expected}");
        assert_eq!(s.set_state(saved), OK);
    }
    assert_eq!(s.free_state(saved), OK);
}

/// Every getter of every variable of `M`, one value reference at a time, each answering fmi2OK:
/// `name = value` (Reals as their bits).
pub fn read_everything<M: Model>(s: &Slave) -> Vec<String> {
    M::VARIABLES
        .iter()
        .map(|v| {
            let vrs = [v.value_reference];
            let value = match v.var_type() {
                VarType::Real => s.get_reals(&vrs).map(|x| format!("{:?}", x[0].to_bits())),
                VarType::Integer => s.get_integers(&vrs).map(|x| format!("{}", x[0])),
                VarType::Boolean => s.get_booleans(&vrs).map(|x| format!("{}", x[0])),
                VarType::String => s.get_strings(&vrs).map(|x| x[0].clone()),
            };
            match value {
                Ok(text) => format!("{} = {text}", v.name),
                Err(status) => panic!("getter of `{}` returned {status:?}", v.name),
            }
        })
        .collect()
}

/// The Real parameter `vr` (named `name`) set to the refused `x` after `prepare`: neither
/// before nor after the refused fmi2ExitInitializationMode are the outputs computed from it
/// (they are those of a fresh instance, and every getter answers), the refusal names the
/// parameter, nothing is logged as fatal, the parameter reads back as set, and after
/// fmi2Reset the instance initializes and steps again.
pub fn check_refused_init_keeps_start_outputs<M: Model>(
    api: &Api,
    prepare: impl Fn(&Slave),
    name: &str,
    vr: u32,
    x: f64,
) {
    let rec = Recorder::new();
    let start = output_bits::<M>(&in_initialization_mode::<M>(api, &rec));
    let s = in_initialization_mode::<M>(api, &rec);
    prepare(&s);
    assert_eq!(s.set_real(vr, x), OK);
    read_everything::<M>(&s);
    assert_eq!(
        output_bits::<M>(&s),
        start,
        "`{name}` = {x} before the exit"
    );
    assert_eq!(s.exit_init(), ERROR, "`{name}` = {x}");
    rec.expect_error(&["fmi2ExitInitializationMode", &format!("`{name}`")]);
    let values = read_everything::<M>(&s);
    assert_eq!(output_bits::<M>(&s), start, "`{name}` = {x}: {values:#?}");
    assert_eq!(s.get_real(vr).map(f64::to_bits), Ok(x.to_bits()));
    let records = rec.take();
    assert!(
        records
            .iter()
            .all(|r| r.status != fmi2Status::fmi2Fatal as c_int),
        "{records:#?}"
    );
    assert_eq!(s.reset(), OK);
    assert_eq!(s.init(0.0), OK);
    assert_eq!(s.do_step(0.0, 0.1), OK);
}
