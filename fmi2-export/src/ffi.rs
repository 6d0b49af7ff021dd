//! The unsafe edge of the export side: every FMI 2.0 Co-Simulation and Model Exchange function
//! as a generic Rust
//! function with the C signature, called by the `#[no_mangle]` symbols that [`crate::export_fmu!`]
//! generates. Each one
//!
//! 1. checks the component pointer (null, or not a live instance of this model: `fmi2Error`);
//! 2. runs the FMI 2.0 state-machine check of [`Instance::enter`];
//! 3. checks every pointer argument and turns it into a slice or string;
//! 4. calls the safe method of [`Instance`];
//!
//! all inside `catch_unwind`, so that a panic anywhere becomes `fmi2Fatal` and a log message,
//! never an unwind into the host.
//!
//! A caught panic still runs the process's panic hook, whose default prints the message and a
//! backtrace on the host's stderr. So the first `fmi2Instantiate` installs, once per process, a hook that
//! keeps quiet about panics inside an FMU call: it stores the message and its location for the
//! wrapper, which sends them to the logger of the instance with `fmi2Fatal`. Panics outside an
//! FMU call (the host's own, when the FMU is linked into a Rust host) go to the hook that was
//! installed before, unchanged. Everything is per thread, so instances on many threads do not
//! see each other's panics.
//!
//! Which panics are inside an FMU call: an FMU built as a shared library (`cdylib`) links its own
//! private copy of the standard library, so its hook only ever sees the library's own panics, and
//! all of the library's code that can panic runs inside a guarded FMU call (what runs outside a
//! guard, the component's tag check and the quick paths of `fmi2SetReal` and `fmi2GetReal`, cannot
//! panic: loads,
//! comparisons and stores); there the hook is quiet about every
//! panic and the calls keep no count ([`std_is_private`], decided once per process: the library's
//! code and its standard library's code lie in one loaded object, not the program's; a `cdylib`
//! built with `-C prefer-dynamic` shares `libstd-*.so`, and its hook, with a Rust host, and keeps
//! the count). Linked into a Rust program (the `rlib` of the tests and of a Rust host), the
//! standard library and its hook are shared with the host, and each call keeps a thread-local depth
//! that the hook reads ([`guarded`]). The difference matters for speed only: the address of a
//! thread-local in a shared library costs a `__tls_get_addr` call on every FMU call.
//! `fmi2-export/tests/panicking-fmu` tests the first case: a real `cdylib` whose model panics on
//! demand, loaded with dlopen through fmi2-import.
//!
//! Not checkable and so not checked: that a non-null pointer points to as many elements as the
//! count says, and that a component or FMU-state pointer is not dangling. A live instance or
//! state carries a tag that is checked, which catches a pointer of another kind or model.
#![allow(clippy::missing_safety_doc)]
// Every unsafe block says why it is sound; under clippy -D warnings a block without a SAFETY
// comment is an error.
#![warn(clippy::undocumented_unsafe_blocks)]

use std::any::Any;
use std::cell::{Cell, RefCell};
use std::ffi::{CStr, CString};
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;
use std::sync::Once;

use fmi2::*;

use crate::instance::{Instance, INSTANCE_TAG};
use crate::logging::{emit, Category, Logger};
use crate::machine::Function;
use crate::state::FmuState;
use crate::{Model, ModelExchange};

/// Longest array a get/set call accepts. Larger counts are certainly wrong (a table has at
/// most 65536 variables of a type) and would make a slice over memory the host does not own.
pub const MAX_ARRAY: usize = 1 << 20;

fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

thread_local! {
    /// How many FMU calls this thread is inside (an FMU call may reach another through the
    /// host's logger).
    static FMU_CALL_DEPTH: Cell<u32> = const { Cell::new(0) };
    /// The message and location of the last panic inside an FMU call on this thread, stored
    /// by the panic hook for [`guarded`] to return.
    static PANIC_MESSAGE: RefCell<Option<String>> = const { RefCell::new(None) };
}

static PANIC_HOOK: Once = Once::new();

/// Whether this library's standard library (and so its panic hook) is its own, not shared with
/// the host: set once by [`install_panic_hook`], read by the hook and by `fmi2Instantiate`.
static PRIVATE_STD: std::sync::OnceLock<bool> = std::sync::OnceLock::new();

/// Whether this library's standard library is its own: the code of this library is in a
/// shared object other than the main program's (a `cdylib` the host loaded), and so is the
/// code of its standard library (a Rust `cdylib` links std statically and exports none of it;
/// one built with `-C prefer-dynamic` shares `libstd-*.so`, and with it the panic hook, with a
/// Rust host). Compared by the loaded objects that hold this library's code, the code of
/// `std::panic::set_hook` (the function that installs the hook; a pointer to a function of
/// another object is read from the GOT, so it is the function's address, not a PLT stub) and
/// the program's entry point (`AT_ENTRY`), [`objects_of_code`]; decided by
/// [`private_std_of`]. Anything
/// uncertain (the lookups fail, another operating system) answers `false`, which keeps the
/// thread-local depth: correct everywhere, only slower.
#[cfg(target_os = "linux")]
fn std_is_private() -> bool {
    let (ours, std, main) = objects_of_code();
    private_std_of(ours, std, main)
}

/// The base addresses of the loaded objects that hold this function, `std::panic::set_hook`
/// and the program's entry point, for [`std_is_private`]; `None` where a lookup fails.
#[cfg(target_os = "linux")]
fn objects_of_code() -> (Option<usize>, Option<usize>, Option<usize>) {
    use std::os::raw::{c_int, c_ulong, c_void};
    #[repr(C)]
    struct DlInfo {
        fname: *const c_char,
        fbase: *mut c_void,
        sname: *const c_char,
        saddr: *mut c_void,
    }
    extern "C" {
        fn dladdr(addr: *const c_void, info: *mut DlInfo) -> c_int;
        fn getauxval(kind: c_ulong) -> c_ulong;
    }
    const AT_ENTRY: c_ulong = 9;
    let object_of = |addr: *const c_void| {
        if addr.is_null() {
            return None;
        }
        let mut info = DlInfo {
            fname: ptr::null(),
            fbase: ptr::null_mut(),
            sname: ptr::null(),
            saddr: ptr::null_mut(),
        };
        // SAFETY: dladdr only reads the loader's tables and writes `info`; any address may be
        // asked (0 when it lies in no loaded object).
        let found = unsafe { dladdr(addr, &mut info) } != 0;
        (found && !info.fbase.is_null()).then_some(info.fbase as usize)
    };
    // SAFETY: getauxval reads the auxiliary vector the kernel passed; 0 if there is no entry.
    let entry = unsafe { getauxval(AT_ENTRY) } as *const c_void;
    let set_hook: fn(PanicHook) = std::panic::set_hook;
    (
        object_of(objects_of_code as *const c_void),
        object_of(set_hook as *const c_void),
        object_of(entry),
    )
}

/// The decision of [`std_is_private`] from the base addresses of the loaded objects that hold
/// this library's code (`ours`), its standard library's code (`std`) and the program's entry
/// point (`main`), `None` where the lookup failed: private only if std is in our object and
/// that is not the program.
#[cfg_attr(not(target_os = "linux"), allow(dead_code))]
fn private_std_of(ours: Option<usize>, std: Option<usize>, main: Option<usize>) -> bool {
    match (ours, std, main) {
        (Some(ours), Some(std), Some(main)) => ours == std && ours != main,
        _ => false,
    }
}

#[cfg(not(target_os = "linux"))]
fn std_is_private() -> bool {
    false
}

/// Whether the calls of this library keep the thread-local depth for the panic hook: not when
/// its standard library is private (module documentation). Read by `fmi2Instantiate` into the
/// instance, so that a call on an instance decides by a field of it.
fn calls_keep_depth() -> bool {
    !PRIVATE_STD.get().copied().unwrap_or(false)
}

/// The hook that was installed before ours, for panics outside an FMU call. In a static, not
/// captured by our hook's closure: a capturing closure is a 16-byte heap block (the boxed
/// previous hook's fat pointer) that no one frees, and once the host unloads the library
/// (dlclose) memcheck reports it as definitely lost. The default hook and our non-capturing
/// closure are zero-sized, so installing the hook allocates nothing.
type PanicHook = Box<dyn Fn(&std::panic::PanicHookInfo<'_>) + Sync + Send + 'static>;
static PREVIOUS_HOOK: std::sync::OnceLock<PanicHook> = std::sync::OnceLock::new();

/// Installs the panic hook of the module documentation (once per process).
fn install_panic_hook() {
    PANIC_HOOK.call_once(|| {
        let _ = PRIVATE_STD.set(std_is_private());
        let _ = PREVIOUS_HOOK.set(std::panic::take_hook());
        std::panic::set_hook(Box::new(|info| {
            let inside = PRIVATE_STD.get().copied().unwrap_or(false)
                || FMU_CALL_DEPTH.try_with(|d| d.get() > 0).unwrap_or(false);
            if !inside {
                if let Some(previous) = PREVIOUS_HOOK.get() {
                    previous(info);
                }
                return;
            }
            let mut text = panic_text(info.payload());
            if let Some(at) = info.location() {
                text = format!("{text} (at {}:{}:{})", at.file(), at.line(), at.column());
            }
            let _ = PANIC_MESSAGE.try_with(|m| {
                if let Ok(mut slot) = m.try_borrow_mut() {
                    *slot = Some(text);
                }
            });
        }));
    });
}

/// Runs `body` as (part of) an FMU call: a panic is caught, kept off stderr by the panic hook
/// (installed by `fmi2Instantiate`, which every call on an instance follows), and returned as
/// its message with its location.
#[inline(always)]
fn guarded<T>(body: impl FnOnce() -> T) -> Result<T, String> {
    guarded_if(true, body).map_err(panic_report)
}

/// [`guarded`], keeping the thread-local depth for the hook only if `keep_depth` (the
/// instance's [`Instance::keep_depth`], module documentation). The depth is reached once per
/// call: the address of a thread-local in a shared library costs a `__tls_get_addr` call.
///
/// A panic comes back as its payload, for [`report_panic`] to turn into the message out of
/// line: a `Result` with a `String` in it would be assembled on every call's way out.
#[inline(always)]
fn guarded_if<T>(keep_depth: bool, body: impl FnOnce() -> T) -> Result<T, Box<dyn Any + Send>> {
    // The address is taken out of `with` so that this function (and with it the whole call)
    // stays inline in the entry point: a closure through `LocalKey::with` was not inlined,
    // and the constants of the call (its `Function`) were lost in it.
    let depth: Option<&Cell<u32>> = if keep_depth {
        let depth: *const Cell<u32> = FMU_CALL_DEPTH.with(|d| d as *const Cell<u32>);
        // SAFETY: a `const` thread-local without destructor lives as long as its thread, and
        // the pointer is used on this thread only, within this call.
        Some(unsafe { &*depth })
    } else {
        None
    };
    if let Some(depth) = depth {
        depth.set(depth.get() + 1);
    }
    let result = catch_unwind(AssertUnwindSafe(body));
    if let Some(depth) = depth {
        // At least 1: this call added it, and every call takes back only its own.
        depth.set(depth.get().wrapping_sub(1));
    }
    result
}

/// The message of a caught panic: the one the hook stored, else the payload's own.
#[cold]
#[inline(never)]
fn panic_report(payload: Box<dyn Any + Send>) -> String {
    let stored = PANIC_MESSAGE
        .try_with(|m| m.try_borrow_mut().ok().and_then(|mut slot| slot.take()))
        .ok()
        .flatten();
    let text = stored.unwrap_or_else(|| panic_text(payload.as_ref()));
    // Dropping a payload can itself panic (a payload with a panicking Drop): keep that in.
    let _ = catch_unwind(AssertUnwindSafe(move || drop(payload)));
    text
}

/// The live instance behind `c`, if it is one of model `M`.
#[inline]
unsafe fn instance<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    let p = c as *mut Instance<M>;
    if p.is_null() {
        return None;
    }
    // SAFETY: the host passes the pointer fmi2Instantiate returned; the tag catches pointers to
    // something else that still point to readable memory.
    if (*p).tag != INSTANCE_TAG {
        return None;
    }
    Some(&mut *p)
}

/// Runs `body` on the instance behind `c` after the state-machine check of `f`; catches panics.
/// Inline into each entry point, so that `f` is a constant there (see [`Instance::enter`]).
#[inline(always)]
unsafe fn with<M: Model>(
    c: fmi2Component,
    f: Function,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2StatusRaw {
    // The component check only reads the tag: it cannot panic, so it runs before the guard,
    // which then knows from the instance whether to keep the depth.
    // SAFETY: see `instance`.
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        // No instance, so no logger to tell: the status is all the host gets.
        return fmi2Status::fmi2Error.into();
    };
    let outcome = guarded_if(inst.keep_depth, || {
        if let Err(s) = inst.enter(f) {
            return s;
        }
        body(inst)
    });
    match outcome {
        Ok(status) => status.into(),
        // SAFETY: `c` was checked to be a live instance before `body` ran.
        Err(payload) => unsafe { report_panic::<M>(c, f, payload) },
    }
}

/// [`with`] for the call of every communication step (`fmi2DoStep`): the instance that keeps
/// the thread-local depth (a library whose standard library is shared with the host) takes
/// [`with`] out of line, so that the other, the `cdylib` a host loads, runs with no call but
/// the model's on its way and its arguments stay in registers (the address of the
/// thread-local is a `__tls_get_addr` call, across which they were kept on the stack).
#[inline(always)]
unsafe fn with_step<M: Model>(
    c: fmi2Component,
    f: Function,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2StatusRaw {
    // SAFETY: see `instance`.
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        return fmi2Status::fmi2Error.into();
    };
    if inst.keep_depth {
        // SAFETY: the caller's arguments, unchanged.
        return unsafe { with_out_of_line::<M, _>(c, f, body) };
    }
    let outcome = guarded_if(false, || {
        if let Err(s) = inst.enter(f) {
            return s;
        }
        body(inst)
    });
    match outcome {
        Ok(status) => status.into(),
        // SAFETY: `c` was checked to be a live instance before `body` ran.
        Err(payload) => unsafe { report_panic::<M>(c, f, payload) },
    }
}

/// [`with`], out of line (for [`with_step`]).
#[inline(never)]
unsafe fn with_out_of_line<M: Model, B: FnOnce(&mut Instance<M>) -> fmi2Status>(
    c: fmi2Component,
    f: Function,
    body: B,
) -> fmi2StatusRaw {
    // SAFETY: the caller's arguments, unchanged.
    unsafe { with::<M>(c, f, body) }
}

/// A panic was caught in `f` on the instance behind `c`: logged with `fmi2Fatal`.
#[cold]
#[inline(never)]
unsafe fn report_panic<M: Model>(
    c: fmi2Component,
    f: Function,
    payload: Box<dyn Any + Send>,
) -> fmi2StatusRaw {
    let reason = panic_report(payload);
    let reason = reason.as_str();
    // SAFETY: `c` is checked again by `instance` (NULL and tag).
    let logged = guarded(|| unsafe {
        match instance::<M>(c) {
            Some(inst) => inst.fatal(f, reason),
            None => fmi2Status::fmi2Fatal,
        }
    });
    logged.unwrap_or(fmi2Status::fmi2Fatal).into()
}

/// A C array of `n` elements as a slice; `None` if `n > 0` and the pointer is null or `n` is
/// absurd.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() || n > MAX_ARRAY {
        None
    } else {
        // SAFETY: non-null, and the host promises `n` elements (FMI 2.0).
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() || n > MAX_ARRAY {
        None
    } else {
        // SAFETY: as in `slice`.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// A C string as UTF-8 (lossy), or `None` if null.
unsafe fn text<'a>(p: fmi2String) -> Option<std::borrow::Cow<'a, str>> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the host passes NUL-terminated strings (FMI 2.0).
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy())
    }
}

#[cold]
#[inline(never)]
fn null_error<M: Model>(inst: &mut Instance<M>, f: Function, what: &str) -> fmi2Status {
    inst.fail(
        f,
        &format!("argument `{what}` is NULL (or its count is above {MAX_ARRAY})"),
    )
}

// ------------------------------------------------------------------------- common functions

static TYPES_PLATFORM: &CStr = c"default";
static VERSION: &CStr = c"2.0";

pub fn get_types_platform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

pub fn get_version() -> *const c_char {
    VERSION.as_ptr()
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2StatusRaw {
    let f = Function::SetDebugLogging;
    with::<M>(c, f, |inst| {
        // SAFETY: `categories` points to nCategories strings (FMI 2.0 section 2.1.5); `slice`
        // refuses NULL and absurd counts.
        let Some(raw) = (unsafe { slice(categories, n_categories) }) else {
            return null_error(inst, f, "categories");
        };
        let mut names = Vec::with_capacity(raw.len());
        for &p in raw {
            // SAFETY: each element is NULL (refused by `text`) or a NUL-terminated string the
            // host owns for the duration of the call (FMI 2.0 section 2.1.5).
            match unsafe { text(p) } {
                Some(t) => names.push(t.into_owned()),
                None => return null_error(inst, f, "categories[i]"),
            }
        }
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        inst.set_debug_logging(logging_on != fmi2False, &names)
    })
}

pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    _fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let made = guarded(|| {
        // Every later call on an instance follows this one, so the hook is in place for them.
        install_panic_hook();
        if functions.is_null() {
            // Without the callback functions there is no logger to say why.
            return ptr::null_mut();
        }
        // SAFETY: non-null; the host owns the struct for the duration of the call and we copy
        // the two fields we keep.
        let cb = unsafe { &*functions };
        let logger = Logger {
            callback: cb.logger,
            environment: cb.componentEnvironment,
        };
        // SAFETY: NULL is refused by `text`; otherwise a NUL-terminated string the host owns
        // during the call (FMI 2.0 section 2.1.5, fmi2Instantiate).
        let name = match unsafe { text(instance_name) } {
            Some(n) => CString::new(n.into_owned()).unwrap_or_default(),
            None => {
                emit(
                    &logger,
                    c"",
                    fmi2Status::fmi2Error,
                    Category::StatusError.name(),
                    "fmi2Instantiate: instanceName is NULL",
                );
                return ptr::null_mut();
            }
        };
        let refuse = |reason: &str| {
            emit(
                &logger,
                &name,
                fmi2Status::fmi2Error,
                Category::StatusError.name(),
                &format!("fmi2Instantiate: {reason}"),
            );
            ptr::null_mut()
        };
        let model_exchange = match fmu_type {
            fmi2Type::fmi2CoSimulation => false,
            fmi2Type::fmi2ModelExchange if M::MODEL_EXCHANGE.is_some() => true,
            _ => {
                let offered = if M::MODEL_EXCHANGE.is_some() {
                    "fmi2ModelExchange = 0 or fmi2CoSimulation = 1"
                } else {
                    "it is a Co-Simulation FMU only, fmi2CoSimulation = 1"
                };
                return refuse(&format!(
                    "fmuType = {}: {} offers {offered}",
                    fmu_type.0,
                    M::MODEL_IDENTIFIER
                ));
            }
        };
        // SAFETY: NULL is refused by `text`; otherwise a NUL-terminated string the host owns
        // during the call (FMI 2.0 section 2.1.5, fmi2Instantiate).
        let Some(guid) = (unsafe { text(fmu_guid) }) else {
            return refuse("fmuGUID is NULL");
        };
        let made = Instance::<M>::new(
            name.clone(),
            &guid,
            logger,
            logging_on != fmi2False,
            model_exchange,
        );
        match made {
            Ok(mut inst) => {
                inst.keep_depth = calls_keep_depth();
                Box::into_raw(Box::new(inst)) as fmi2Component
            }
            Err(reason) => refuse(reason.trim_start_matches("fmi2Instantiate: ")),
        }
    });
    made.unwrap_or_else(|reason| {
        // No instance to log through, but the host's logger, if it gave one, hears why.
        let _ = guarded(|| {
            if !functions.is_null() {
                // SAFETY: non-null; the host owns the struct for the duration of the call.
                let cb = unsafe { &*functions };
                let logger = Logger {
                    callback: cb.logger,
                    environment: cb.componentEnvironment,
                };
                emit(
                    &logger,
                    c"",
                    fmi2Status::fmi2Fatal,
                    Category::StatusFatal.name(),
                    &format!("fmi2Instantiate: internal error (panic): {reason}"),
                );
            }
        });
        ptr::null_mut()
    })
}

pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    let _ = guarded(|| {
        // SAFETY: `c` is what the host got from fmi2Instantiate (FMI 2.0 section 2.1.5);
        // `instance` refuses NULL and checks the tag.
        let Some(inst) = (unsafe { instance::<M>(c) }) else {
            return;
        };
        if inst.enter(Function::FreeInstance).is_err() {
            return;
        }
        inst.tag = 0;
        // SAFETY: `c` came from Box::into_raw in `instantiate` and is freed once (the tag is
        // cleared first, so a second free of the same pointer is refused while the memory is
        // still mapped).
        drop(unsafe { Box::from_raw(c as *mut Instance<M>) });
    });
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2StatusRaw {
    with::<M>(c, Function::SetupExperiment, |inst| {
        inst.setup_experiment(
            (tolerance_defined != fmi2False).then_some(tolerance),
            start_time,
            (stop_time_defined != fmi2False).then_some(stop_time),
        )
    })
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2StatusRaw {
    with::<M>(c, Function::EnterInitializationMode, |inst| {
        inst.enter_initialization_mode()
    })
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2StatusRaw {
    with::<M>(c, Function::ExitInitializationMode, |inst| {
        inst.exit_initialization_mode()
    })
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2StatusRaw {
    with::<M>(c, Function::Terminate, |inst| inst.terminate())
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2StatusRaw {
    with::<M>(c, Function::Reset, |inst| inst.reset())
}

// ------------------------------------------------------------------------- get / set

/// Inline in the entry point: the quick path of a Real that is a field (one load, no call,
/// no guard: [`Instance::quick_get_field`]), else the getter's (out of line), else the full
/// one (out of line).
#[inline(always)]
pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2StatusRaw {
    // SAFETY: see `instance`.
    if let Some(inst) = unsafe { instance::<M>(c) } {
        // SAFETY: `vr` points to nvr elements (FMI 2.0 section 2.1.7), or is NULL.
        if let Some(x) = unsafe { inst.quick_get_field(vr, nvr) } {
            if !value.is_null() {
                // SAFETY: non-null, nvr == 1 element.
                unsafe { *value = x };
                return fmi2Status::fmi2OK.into();
            }
        }
    }
    // SAFETY: the caller's arguments, unchanged.
    unsafe { get_real_getter::<M>(c, vr, nvr, value) }
}

/// `fmi2GetReal` of one value through its getter, logging off: the checks without messages,
/// the getter under the panic guard (a getter is model code and may panic); any other call
/// takes the full path. Out of line, so that the quick path of [`get_real`], which calls
/// nothing, keeps its entry point free of the guard's frame.
#[inline(never)]
unsafe extern "C" fn get_real_getter<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2StatusRaw {
    let f = Function::GetReal;
    // SAFETY: see `instance`.
    if let Some(inst) = unsafe { instance::<M>(c) } {
        // SAFETY: `vr` points to nvr elements (FMI 2.0 section 2.1.7), or is NULL.
        if let Some(get) = unsafe { inst.quick_get_real(vr, nvr) } {
            if !value.is_null() {
                match guarded_if(inst.keep_depth, || get(inst.model())) {
                    Ok(x) => {
                        // SAFETY: non-null, nvr == 1 element.
                        unsafe { *value = x };
                        return fmi2Status::fmi2OK.into();
                    }
                    // SAFETY: `c` is a live instance (checked above).
                    Err(payload) => return unsafe { report_panic::<M>(c, f, payload) },
                }
            }
        }
    }
    // SAFETY: the caller's arguments, unchanged.
    unsafe { get_real_full::<M>(c, vr, nvr, value) }
}

/// The full path: every case, with the message of every failure.
#[inline(never)]
unsafe extern "C" fn get_real_full<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2StatusRaw {
    let f = Function::GetReal;
    with::<M>(c, f, |inst| {
        // SAFETY: the host passes arrays of nvr elements (FMI 2.0 section 2.1.7); `slice`
        // refuses NULL and absurd counts, the length itself is the host's promise (module doc).
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
        else {
            return null_error(inst, f, "vr or value");
        };
        inst.get_real(vrs, out)
    })
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2StatusRaw {
    let f = Function::GetInteger;
    with::<M>(c, f, |inst| {
        // SAFETY: the host passes arrays of nvr elements (FMI 2.0 section 2.1.7); `slice`
        // refuses NULL and absurd counts, the length itself is the host's promise (module doc).
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
        else {
            return null_error(inst, f, "vr or value");
        };
        inst.get::<i32>(f, vrs, out)
    })
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2StatusRaw {
    let f = Function::GetBoolean;
    with::<M>(c, f, |inst| {
        // SAFETY: the host passes arrays of nvr elements (FMI 2.0 section 2.1.7); `slice`
        // refuses NULL and absurd counts, the length itself is the host's promise (module doc).
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
        else {
            return null_error(inst, f, "vr or value");
        };
        let mut tmp = vec![false; vrs.len()];
        let status = inst.get::<bool>(f, vrs, &mut tmp);
        if status == fmi2Status::fmi2OK {
            for (o, b) in out.iter_mut().zip(tmp) {
                *o = if b { fmi2True } else { fmi2False };
            }
        }
        status
    })
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2StatusRaw {
    let f = Function::GetString;
    with::<M>(c, f, |inst| {
        // SAFETY: the host passes arrays of nvr elements (FMI 2.0 section 2.1.7); `slice`
        // refuses NULL and absurd counts, the length itself is the host's promise (module doc).
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, nvr) }, unsafe { slice_mut(value, nvr) })
        else {
            return null_error(inst, f, "vr or value");
        };
        let status = inst.get_strings(vrs);
        if status == fmi2Status::fmi2OK {
            for (o, s) in out.iter_mut().zip(&inst.string_buffer) {
                *o = s.as_ptr();
            }
        }
        status
    })
}

/// Inline in the entry point: the quick path, else the full one (out of line).
#[inline(always)]
pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2StatusRaw {
    // SAFETY: see `instance`; `vr` and `value` point to nvr elements (FMI 2.0 section
    // 2.1.7) or are NULL, which the quick path refuses.
    if let Some(inst) = unsafe { instance::<M>(c) } {
        // SAFETY: as above (the quick path refuses NULL).
        if unsafe { inst.quick_set_real(vr, nvr, value) } {
            return fmi2Status::fmi2OK.into();
        }
    }
    // SAFETY: the caller's arguments, unchanged.
    unsafe { set_real_setters::<M>(c, vr, nvr, value) }
}

/// `fmi2SetReal` of a few values of which one has a setter (the regulator's inputs), logging
/// off: the checks without messages, then the writes under the panic guard; any other call
/// (or a failed check) takes the full path.
#[inline(never)]
unsafe extern "C" fn set_real_setters<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2StatusRaw {
    // SAFETY: see `instance`; `slice` refuses NULL and absurd counts, the length itself is
    // the host's promise (FMI 2.0 section 2.1.7).
    let quick = unsafe { (instance::<M>(c), slice(vr, nvr), slice(value, nvr)) };
    if let (Some(inst), Some(vrs), Some(values)) = quick {
        if nvr > 0 && inst.quick_settable(vrs) {
            return match guarded_if(inst.keep_depth, || inst.write_reals(vrs, values)) {
                Ok(status) => status.into(),
                // SAFETY: `c` is a live instance (checked above).
                Err(payload) => unsafe { report_panic::<M>(c, Function::SetReal, payload) },
            };
        }
    }
    // SAFETY: the caller's arguments, unchanged.
    unsafe { set_real_full::<M>(c, vr, nvr, value) }
}

/// The full path: every case, with the message of every failure.
#[inline(never)]
unsafe extern "C" fn set_real_full<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2StatusRaw {
    let f = Function::SetReal;
    with::<M>(c, f, |inst| {
        // SAFETY: the host passes arrays of nvr elements (FMI 2.0 section 2.1.7); `slice`
        // refuses NULL and absurd counts, the length itself is the host's promise (module doc).
        let (Some(vrs), Some(values)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
        else {
            return null_error(inst, f, "vr or value");
        };
        inst.set_real(vrs, values)
    })
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2StatusRaw {
    let f = Function::SetInteger;
    with::<M>(c, f, |inst| {
        // SAFETY: the host passes arrays of nvr elements (FMI 2.0 section 2.1.7); `slice`
        // refuses NULL and absurd counts, the length itself is the host's promise (module doc).
        let (Some(vrs), Some(values)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
        else {
            return null_error(inst, f, "vr or value");
        };
        inst.set::<i32>(f, vrs, values)
    })
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2StatusRaw {
    let f = Function::SetBoolean;
    with::<M>(c, f, |inst| {
        // SAFETY: the host passes arrays of nvr elements (FMI 2.0 section 2.1.7); `slice`
        // refuses NULL and absurd counts, the length itself is the host's promise (module doc).
        let (Some(vrs), Some(values)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
        else {
            return null_error(inst, f, "vr or value");
        };
        let values: Vec<bool> = values.iter().map(|&b| b != fmi2False).collect();
        inst.set::<bool>(f, vrs, &values)
    })
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2StatusRaw {
    let f = Function::SetString;
    with::<M>(c, f, |inst| {
        // SAFETY: the host passes arrays of nvr elements (FMI 2.0 section 2.1.7); `slice`
        // refuses NULL and absurd counts, the length itself is the host's promise (module doc).
        let (Some(vrs), Some(raw)) = (unsafe { slice(vr, nvr) }, unsafe { slice(value, nvr) })
        else {
            return null_error(inst, f, "vr or value");
        };
        let mut owned = Vec::with_capacity(raw.len());
        for &p in raw {
            // SAFETY: each element is NULL (refused by `text`) or a NUL-terminated string the
            // host owns for the duration of the call (FMI 2.0 section 2.1.5).
            match unsafe { text(p) } {
                Some(t) => owned.push(t.into_owned()),
                None => return null_error(inst, f, "value[i]"),
            }
        }
        let values: Vec<&str> = owned.iter().map(String::as_str).collect();
        inst.set_strings(vrs, &values)
    })
}

// ------------------------------------------------------------------------- FMU state

/// The FMU state behind `s`, if it is one of model `M`.
unsafe fn fmu_state<'a, M: Model>(s: fmi2FMUstate) -> Option<&'a mut FmuState<M>> {
    let p = s as *mut FmuState<M>;
    if p.is_null() {
        return None;
    }
    // SAFETY: the host passes a pointer this library returned; the tag catches others.
    let st = unsafe { &mut *p };
    st.is_ours().then_some(st)
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2StatusRaw {
    let f = Function::GetFMUstate;
    with::<M>(c, f, |inst| {
        if state.is_null() {
            return null_error(inst, f, "FMUstate");
        }
        // SAFETY: non-null pointer to the host's fmi2FMUstate variable.
        let current = unsafe { *state };
        if current.is_null() {
            let boxed = Box::new(inst.save_state());
            // SAFETY: `state` was checked non-null: it points to the host's fmi2FMUstate
            // variable (FMI 2.0 section 2.1.8).
            unsafe { *state = Box::into_raw(boxed) as fmi2FMUstate };
            return fmi2Status::fmi2OK;
        }
        // FMI 2.0: a non-NULL *FMUstate is a state returned before; it is overwritten in place.
        // SAFETY: a non-NULL FMU state comes from this library's fmi2GetFMUstate or
        // fmi2DeSerializeFMUstate (FMI 2.0 section 2.1.8); `fmu_state` refuses NULL and checks
        // the tag.
        match unsafe { fmu_state::<M>(current) } {
            Some(st) => {
                inst.save_state_into(st);
                fmi2Status::fmi2OK
            }
            None => inst.fail(
                f,
                "*FMUstate is neither NULL nor an FMU state of this model",
            ),
        }
    })
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2StatusRaw {
    let f = Function::SetFMUstate;
    // SAFETY: a non-NULL FMU state comes from this library's fmi2GetFMUstate or
    // fmi2DeSerializeFMUstate (FMI 2.0 section 2.1.8); `fmu_state` refuses NULL and checks the
    // tag.
    with::<M>(c, f, |inst| match unsafe { fmu_state::<M>(state) } {
        Some(st) => {
            if let Err(reason) = inst.check_interface(&st.snapshot) {
                return inst.fail(f, &reason);
            }
            inst.restore_state(st);
            fmi2Status::fmi2OK
        }
        None => inst.fail(f, "FMUstate is NULL or not an FMU state of this model"),
    })
}

pub unsafe fn free_fmu_state<M: Model>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2StatusRaw {
    let f = Function::FreeFMUstate;
    with::<M>(c, f, |inst| {
        if state.is_null() {
            return null_error(inst, f, "FMUstate");
        }
        // SAFETY: `state` was checked non-null: it points to the host's fmi2FMUstate variable
        // (FMI 2.0 section 2.1.8).
        let current = unsafe { *state };
        if current.is_null() {
            // FMI 2.0: freeing a NULL state is a no-op.
            return fmi2Status::fmi2OK;
        }
        // SAFETY: a non-NULL FMU state comes from this library's fmi2GetFMUstate or
        // fmi2DeSerializeFMUstate (FMI 2.0 section 2.1.8); `fmu_state` refuses NULL and checks
        // the tag.
        match unsafe { fmu_state::<M>(current) } {
            Some(st) => {
                st.tag = 0;
                // SAFETY: allocated by Box::into_raw in get/deserialize; the host gives up its
                // pointer here (set to NULL below).
                drop(unsafe { Box::from_raw(current as *mut FmuState<M>) });
                // SAFETY: `state` is the host's non-null fmi2FMUstate variable (checked above);
                // cleared so that the state cannot be freed twice.
                unsafe { *state = ptr::null_mut() };
                fmi2Status::fmi2OK
            }
            None => inst.fail(f, "*FMUstate is not an FMU state of this model"),
        }
    })
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2StatusRaw {
    let f = Function::SerializedFMUstateSize;
    with::<M>(c, f, |inst| {
        if size.is_null() {
            return null_error(inst, f, "size");
        }
        // SAFETY: a non-NULL FMU state comes from this library's fmi2GetFMUstate or
        // fmi2DeSerializeFMUstate (FMI 2.0 section 2.1.8); `fmu_state` refuses NULL and checks
        // the tag.
        let Some(st) = (unsafe { fmu_state::<M>(state) }) else {
            return inst.fail(f, "FMUstate is NULL or not an FMU state of this model");
        };
        match inst.serialize_state(st) {
            Ok(bytes) => {
                // SAFETY: `size` was checked non-null: the host's size_t variable (FMI 2.0
                // section 2.1.8).
                unsafe { *size = bytes.len() };
                fmi2Status::fmi2OK
            }
            Err(reason) => inst.fail(f, &reason),
        }
    })
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    serialized_state: *mut fmi2Byte,
    size: usize,
) -> fmi2StatusRaw {
    let f = Function::SerializeFMUstate;
    with::<M>(c, f, |inst| {
        // SAFETY: a non-NULL FMU state comes from this library's fmi2GetFMUstate or
        // fmi2DeSerializeFMUstate (FMI 2.0 section 2.1.8); `fmu_state` refuses NULL and checks
        // the tag.
        let Some(st) = (unsafe { fmu_state::<M>(state) }) else {
            return inst.fail(f, "FMUstate is NULL or not an FMU state of this model");
        };
        let bytes = match inst.serialize_state(st) {
            Ok(b) => b,
            Err(reason) => return inst.fail(f, &reason),
        };
        if size < bytes.len() {
            return inst.fail(
                f,
                &format!(
                    "size = {size} is below fmi2SerializedFMUstateSize = {}",
                    bytes.len()
                ),
            );
        }
        if serialized_state.is_null() {
            return null_error(inst, f, "serializedState");
        }
        // SAFETY: the host's buffer holds `size >= bytes.len()` bytes.
        unsafe {
            ptr::copy_nonoverlapping(bytes.as_ptr(), serialized_state as *mut u8, bytes.len())
        };
        fmi2Status::fmi2OK
    })
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    serialized_state: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2StatusRaw {
    let f = Function::DeSerializeFMUstate;
    with::<M>(c, f, |inst| {
        if state.is_null() {
            return null_error(inst, f, "FMUstate");
        }
        // SAFETY: the host's buffer holds `size` bytes (FMI 2.0 section 2.1.8); `slice` refuses
        // NULL and absurd sizes.
        let Some(bytes) = (unsafe { slice(serialized_state as *const u8, size) }) else {
            return null_error(inst, f, "serializedState");
        };
        let restored = inst
            .deserialize_state(bytes)
            .and_then(|st| inst.check_interface(&st.snapshot).map(|()| st));
        match restored {
            Ok(st) => {
                // SAFETY: `state` was checked non-null: it points to the host's fmi2FMUstate
                // variable (FMI 2.0 section 2.1.8).
                unsafe { *state = Box::into_raw(Box::new(st)) as fmi2FMUstate };
                fmi2Status::fmi2OK
            }
            Err(reason) => inst.fail(f, &reason),
        }
    })
}

// ------------------------------------------------------------------------- derivatives

pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    _v_unknown_ref: *const fmi2ValueReference,
    _n_unknown: usize,
    _v_known_ref: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2StatusRaw {
    let f = Function::GetDirectionalDerivative;
    with::<M>(c, f, |inst| {
        inst.fail(f, "not provided (providesDirectionalDerivative = false)")
    })
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2StatusRaw {
    let f = Function::SetRealInputDerivatives;
    // canInterpolateInputs = false: inputs are held constant over a step, and FMI 2.0 lets a
    // master call this function only when the flag is true. Accepting and ignoring derivatives
    // would silently compute something else than the master asked for.
    with::<M>(c, f, |inst| {
        inst.fail(
            f,
            "not supported (canInterpolateInputs = false: inputs are held over a step)",
        )
    })
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2StatusRaw {
    let f = Function::GetRealOutputDerivatives;
    with::<M>(c, f, |inst| {
        inst.fail(f, "not supported (maxOutputDerivativeOrder = 0)")
    })
}

// ------------------------------------------------------------------------- stepping

pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2StatusRaw {
    // `move`: the closure holds the two numbers, not references to them (which would keep
    // them on the stack).
    with_step::<M>(c, Function::DoStep, move |inst| {
        inst.do_step(current_communication_point, communication_step_size)
    })
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2StatusRaw {
    // Allowed only in stepInProgress, which this synchronous FMU never enters: the state check
    // of `with` refuses every call with a message.
    with::<M>(c, Function::CancelStep, |_| fmi2Status::fmi2OK)
}

fn discard<M: Model>(inst: &mut Instance<M>, f: Function, reason: &str) -> fmi2Status {
    inst.log(
        fmi2Status::fmi2Discard,
        Category::StatusDiscard,
        &format!("{}: {reason}", f.name()),
    );
    fmi2Status::fmi2Discard
}

/// `kind` if it is one of the four kinds of FMI 2.0 section 4.2.3.
fn known_kind(kind: fmi2StatusKind) -> Option<fmi2StatusKind> {
    match kind {
        fmi2StatusKind::fmi2DoStepStatus
        | fmi2StatusKind::fmi2PendingStatus
        | fmi2StatusKind::fmi2LastSuccessfulTime
        | fmi2StatusKind::fmi2Terminated => Some(kind),
        _ => None,
    }
}

/// Shared start of the status functions: state check, kind and value pointer.
unsafe fn status_query<M: Model, T>(
    c: fmi2Component,
    f: Function,
    kind: fmi2StatusKind,
    value: *mut T,
    answer: impl FnOnce(&mut Instance<M>, fmi2StatusKind) -> Result<T, fmi2Status>,
) -> fmi2StatusRaw {
    with::<M>(c, f, |inst| {
        if value.is_null() {
            return null_error(inst, f, "value");
        }
        let Some(kind) = known_kind(kind) else {
            return inst.fail(f, &format!("unknown fmi2StatusKind {}", kind.0));
        };
        match answer(inst, kind) {
            Ok(v) => {
                // SAFETY: `value` was checked non-null and points to the host's variable of the
                // status's type (FMI 2.0 section 4.2.3).
                unsafe { *value = v };
                fmi2Status::fmi2OK
            }
            Err(s) => s,
        }
    })
}

pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2StatusRaw,
) -> fmi2StatusRaw {
    let f = Function::GetStatus;
    status_query::<M, fmi2StatusRaw>(c, f, kind, value, |inst, _| {
        Err(discard(
            inst,
            f,
            "no asynchronous fmi2DoStep is pending (this FMU never returns fmi2Pending)",
        ))
    })
}

pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2StatusRaw {
    let f = Function::GetRealStatus;
    status_query::<M, fmi2Real>(c, f, kind, value, |inst, kind| match kind {
        fmi2StatusKind::fmi2LastSuccessfulTime => Ok(inst.last_successful_time()),
        _ => Err(discard(
            inst,
            f,
            "only fmi2LastSuccessfulTime is available as a Real status",
        )),
    })
}

pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2StatusRaw {
    let f = Function::GetIntegerStatus;
    status_query::<M, fmi2Integer>(c, f, kind, value, |inst, _| {
        Err(discard(inst, f, "FMI 2.0 defines no Integer status"))
    })
}

pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2StatusRaw {
    let f = Function::GetBooleanStatus;
    status_query::<M, fmi2Boolean>(c, f, kind, value, |inst, kind| match kind {
        // The slave never asks to end the simulation.
        fmi2StatusKind::fmi2Terminated => Ok(fmi2False),
        _ => Err(discard(
            inst,
            f,
            "only fmi2Terminated is available as a Boolean status",
        )),
    })
}

pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2StatusRaw {
    let f = Function::GetStringStatus;
    status_query::<M, fmi2String>(c, f, kind, value, |inst, _| {
        Err(discard(
            inst,
            f,
            "no asynchronous fmi2DoStep is pending, so there is no fmi2PendingStatus",
        ))
    })
}

// ------------------------------------------------------------------------- Model Exchange

pub unsafe fn set_time<M: ModelExchange>(c: fmi2Component, time: fmi2Real) -> fmi2StatusRaw {
    with::<M>(c, Function::SetTime, |inst| inst.set_time(time))
}

pub unsafe fn set_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2StatusRaw {
    let f = Function::SetContinuousStates;
    with::<M>(c, f, |inst| {
        // SAFETY: the host passes an array of nx states (FMI 2.0 section 3.2.2); `slice`
        // refuses NULL and absurd counts.
        let Some(x) = (unsafe { slice(x, nx) }) else {
            return null_error(inst, f, "x");
        };
        inst.set_continuous_states(x)
    })
}

/// The four functions that fill an array of Reals of a length the model fixes.
unsafe fn fill_reals<M: ModelExchange>(
    c: fmi2Component,
    f: Function,
    what: &str,
    out: *mut fmi2Real,
    n: usize,
    body: impl FnOnce(&mut Instance<M>, &mut [f64]) -> fmi2Status,
) -> fmi2StatusRaw {
    with::<M>(c, f, |inst| {
        // SAFETY: the host passes an array of n elements to fill (FMI 2.0 section 3.2.2);
        // `slice_mut` refuses NULL and absurd counts.
        let Some(out) = (unsafe { slice_mut(out, n) }) else {
            return null_error(inst, f, what);
        };
        body(inst, out)
    })
}

pub unsafe fn get_derivatives<M: ModelExchange>(
    c: fmi2Component,
    derivatives: *mut fmi2Real,
    nx: usize,
) -> fmi2StatusRaw {
    let f = Function::GetDerivatives;
    fill_reals::<M>(c, f, "derivatives", derivatives, nx, |inst, dx| {
        inst.get_derivatives(dx)
    })
}

pub unsafe fn get_event_indicators<M: ModelExchange>(
    c: fmi2Component,
    event_indicators: *mut fmi2Real,
    ni: usize,
) -> fmi2StatusRaw {
    let f = Function::GetEventIndicators;
    fill_reals::<M>(c, f, "eventIndicators", event_indicators, ni, |inst, z| {
        inst.get_event_indicators(z)
    })
}

pub unsafe fn get_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2StatusRaw {
    let f = Function::GetContinuousStates;
    fill_reals::<M>(c, f, "x", x, nx, |inst, x| inst.get_continuous_states(x))
}

pub unsafe fn get_nominals_of_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2StatusRaw {
    let f = Function::GetNominalsOfContinuousStates;
    fill_reals::<M>(c, f, "x_nominal", x_nominal, nx, |inst, n| {
        inst.get_nominals(n)
    })
}

pub unsafe fn enter_event_mode<M: ModelExchange>(c: fmi2Component) -> fmi2StatusRaw {
    with::<M>(c, Function::EnterEventMode, |inst| inst.enter_event_mode())
}

pub unsafe fn enter_continuous_time_mode<M: ModelExchange>(c: fmi2Component) -> fmi2StatusRaw {
    with::<M>(c, Function::EnterContinuousTimeMode, |inst| {
        inst.enter_continuous_time_mode()
    })
}

pub unsafe fn new_discrete_states<M: ModelExchange>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2StatusRaw {
    let f = Function::NewDiscreteStates;
    with::<M>(c, f, |inst| {
        if event_info.is_null() {
            return null_error(inst, f, "fmi2eventInfo");
        }
        match inst.new_discrete_states() {
            Ok(update) => {
                let b = |x: bool| if x { fmi2True } else { fmi2False };
                let info = fmi2EventInfo {
                    newDiscreteStatesNeeded: b(update.new_discrete_states_needed),
                    terminateSimulation: b(update.terminate_simulation),
                    nominalsOfContinuousStatesChanged: fmi2False,
                    valuesOfContinuousStatesChanged: b(update.values_of_continuous_states_changed),
                    nextEventTimeDefined: b(update.next_event_time.is_some()),
                    nextEventTime: update.next_event_time.unwrap_or(0.0),
                };
                // SAFETY: `event_info` was checked non-null: the host's fmi2EventInfo struct
                // (FMI 2.0 section 3.2.2).
                unsafe { *event_info = info };
                fmi2Status::fmi2OK
            }
            Err(status) => status,
        }
    })
}

pub unsafe fn completed_integrator_step<M: ModelExchange>(
    c: fmi2Component,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2StatusRaw {
    let f = Function::CompletedIntegratorStep;
    with::<M>(c, f, |inst| {
        if enter_event_mode.is_null() || terminate_simulation.is_null() {
            return null_error(inst, f, "enterEventMode or terminateSimulation");
        }
        // Every event of these models is a state or time event the importer locates: a
        // completed step never asks for event mode (completedIntegratorStepNotNeeded).
        // SAFETY: both pointers were checked non-null: the host's fmi2Boolean variables (FMI
        // 2.0 section 3.2.2).
        unsafe {
            *enter_event_mode = fmi2False;
            *terminate_simulation = fmi2False;
        }
        fmi2Status::fmi2OK
    })
}

// ------------------------------------------------------------------------- extra symbols

/// Copies `text` into the caller's buffer of `len` bytes (NUL-terminated, truncated if short)
/// and returns the full length without the NUL: the C idiom `snprintf` uses.
pub unsafe fn copy_text(text: Result<String, String>, buf: *mut c_char, len: usize) -> usize {
    let Ok(text) = text else { return 0 };
    if !buf.is_null() && len > 0 {
        let n = text.len().min(len - 1);
        // SAFETY: the caller's buffer holds `len` bytes.
        unsafe {
            ptr::copy_nonoverlapping(text.as_ptr(), buf as *mut u8, n);
            *buf.add(n) = 0;
        }
    }
    text.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit test is one program with the library: the standard library is shared with the
    /// host (the test harness), so the calls must keep the depth that tells the hook which
    /// panics are the FMU's (a `true` here would silence the harness's own panics).
    #[test]
    fn std_is_shared_when_linked_into_the_program() {
        assert!(!std_is_private());
        install_panic_hook();
        assert!(calls_keep_depth());
    }

    /// Every combination of the three objects: private only for a library (not the program)
    /// that holds its own std; a shared `libstd-*.so` (`-C prefer-dynamic`), the program
    /// itself, or any failed lookup keeps the depth.
    #[test]
    fn std_is_private_only_inside_a_library_with_its_own_std() {
        let (program, library, libstd) = (0x5555_0000, 0x7f00_0000, 0x7f10_0000);
        // A cdylib with std linked in, loaded by any host.
        assert!(private_std_of(Some(library), Some(library), Some(program)));
        // A cdylib that shares libstd-*.so with a Rust host.
        assert!(!private_std_of(Some(library), Some(libstd), Some(program)));
        // The rlib linked into the program (the tests, a Rust host), std static or shared.
        assert!(!private_std_of(Some(program), Some(program), Some(program)));
        assert!(!private_std_of(Some(program), Some(libstd), Some(program)));
        // Uncertain: any lookup that failed.
        for missing in 0..3 {
            let mut objects = [Some(library), Some(library), Some(program)];
            objects[missing] = None;
            let [ours, std, main] = objects;
            assert!(!private_std_of(ours, std, main), "{objects:?}");
        }
    }

    /// In this test program the lookups of [`std_is_private`] succeed and find the three
    /// objects to be one, the program: the decision is made from real addresses, not from a
    /// failed lookup, and the address of `set_hook` is in std's code linked into the program.
    #[cfg(target_os = "linux")]
    #[test]
    fn the_three_objects_of_a_test_program_are_the_program() {
        let (ours, std, main) = objects_of_code();
        assert!(ours.is_some(), "dladdr of our code failed");
        assert_eq!((std, main), (ours, ours));
    }
}
