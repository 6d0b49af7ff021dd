//! One FMU instance: the FMI 2.0 state machine of its interface at work (the masks are in
//! [`crate::machine`]; the Model Exchange functions are in [`crate::exchange`]),
//! value-reference dispatch and time keeping, in safe Rust. The unsafe
//! edge (`ffi`) turns C pointers into the slices and strings these methods take.

use std::ffi::CString;

use fmi2::fmi2Status;

use crate::description;
use crate::logging::{emit, Category, Logger, LOG_CATEGORIES};
use crate::machine::{Function, MachineState};
use crate::state::{self, FmuState, Snapshot};
use crate::variables::{self, SetPhase, SetResult, Value, VarType, Variable};
use crate::{Model, StepError, StepReport};

/// Relative tolerance of the check that `currentCommunicationPoint` equals the time the
/// instance has reached: `|t - t_expected| <= TIME_TOLERANCE * max(1, |t_expected|)`.
/// A master that computes `t_n = t0 + n h` and one that adds up `t + h` differ by a few ulps
/// per step (1e-16 relative); 1e-12 leaves room for ten thousand such ulps and still refuses
/// any real mistake (a skipped or repeated step of 1 us at t = 1000 s is 1e-9 relative).
pub const TIME_TOLERANCE: f64 = 1e-12;

/// The last end of a step that `fmi2DoStep` accepts: `stopTime` and its tolerance (the
/// computation the step's check did on every call), the largest finite time without a stop
/// time, so that a step whose end `t + h` overflows to infinity is refused either way.
fn stop_limit(stop_time: Option<f64>) -> f64 {
    match stop_time {
        Some(stop) => (stop + TIME_TOLERANCE * stop.abs().max(1.0)).min(f64::MAX),
        None => f64::MAX,
    }
}

/// One instance of model `M` behind an `fmi2Component`.
pub struct Instance<M: Model> {
    pub(crate) tag: u64,
    /// Whether the calls on this instance keep the thread-local call depth for the panic hook
    /// (`ffi`'s module documentation: not when the library's standard library is private).
    pub(crate) keep_depth: bool,
    /// The last end of a step that `fmi2DoStep` accepts: [`stop_limit`] of the snapshot's
    /// stop time, kept with it (set where the snapshot's stop time changes: setup, reset,
    /// restore), so that a step compares one number.
    stop_limit: f64,
    pub(crate) name: CString,
    logger: Logger,
    logging_on: bool,
    categories: [bool; LOG_CATEGORIES.len()],
    guid: String,
    /// Per type (Real, Integer, Boolean, String): value reference -> its variable, so that a
    /// get or set resolves a value reference by one bounds-checked load, not by a search.
    lookup: [Vec<Option<Entry<M>>>; 4],
    /// The Real variables again, by value reference, in the plain form of [`RealEntry`]:
    /// `fmi2SetReal` and `fmi2GetReal` run every communication step.
    reals: Vec<RealEntry<M>>,
    /// The plain fields among them, eight bytes per value reference, for the quick paths of
    /// `fmi2SetReal` and `fmi2GetReal` ([`Instance::quick_set_real`],
    /// [`Instance::quick_get_field`]): a scaled load reaches an entry.
    plain: Vec<PlainField>,
    /// Strings handed out by the last `fmi2GetString`; valid until the next call (FMI 2.0).
    pub(crate) string_buffer: Vec<CString>,
    pub(crate) snapshot: Snapshot<M>,
    /// Instantiated as `fmi2ModelExchange` (else `fmi2CoSimulation`).
    pub(crate) model_exchange: bool,
    /// The continuous states: `(state, derivative)` indices into `M::VARIABLES`.
    pub(crate) states: Vec<(usize, usize)>,
}

/// A variable of the lookup table, with the machine states (bits of [`MachineState::bit`]) in
/// which it may be set: [`Variable::settable_in`] evaluated once per phase at instantiation,
/// so that the check of every value of a set call is one mask test.
struct Entry<M: 'static> {
    var: &'static Variable<M>,
    settable: u32,
}

impl<M> Clone for Entry<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Entry<M> {}

impl<M> Entry<M> {
    fn new(var: &'static Variable<M>) -> Self {
        let phases = [
            (SetPhase::Instantiated, MachineState::Instantiated.bit()),
            (
                SetPhase::Initialization,
                MachineState::InitializationMode.bit(),
            ),
            (
                SetPhase::Stepping,
                MachineState::StepComplete.bit() | MachineState::EventMode.bit(),
            ),
            (
                SetPhase::ContinuousTime,
                MachineState::ContinuousTimeMode.bit(),
            ),
        ];
        let settable = phases
            .iter()
            .filter(|(phase, _)| var.settable_in(*phase))
            .fold(0, |mask, (_, states)| mask | states);
        Entry { var, settable }
    }
}

/// A Real variable as `fmi2SetReal`/`fmi2GetReal` use it: the states it may be set in, and
/// either the byte offset of its field in the model ([`Value::Real`]'s `place`) or its getter
/// and setter. A value reference without a Real variable has an entry with `settable = 0`,
/// `get = None`: one bounds-checked load decides every value reference.
struct RealEntry<M> {
    /// Bits of [`MachineState::bit`]: as [`Entry::settable`] (0: never settable).
    settable: u32,
    /// `settable` if the variable is a plain field (`field` is its offset), else 0: one mask
    /// test tells the quick path of `fmi2SetReal` ([`Instance::quick_set_real`]) both.
    plain: u32,
    /// Offset of the `f64` in `M`, or [`NO_FIELD`] (then `get`, `set` are called).
    field: usize,
    get: Option<fn(&M) -> f64>,
    set: Option<fn(&mut M, f64) -> SetResult>,
}

impl<M> Clone for RealEntry<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for RealEntry<M> {}

/// A Real by value reference as the quick paths of `fmi2SetReal` and `fmi2GetReal` see it:
/// the states in which it may be set if it is a plain field ([`RealEntry::plain`]; 0
/// otherwise), the states in which it may be read if its value is a field (`fmi2GetReal`'s
/// mask, [`Function::allowed`], for every Real with a place, read-only outputs included; 0
/// otherwise), and the field's offset in the model. The states are bits of
/// [`MachineState::bit`], all below `1 << 16`.
#[derive(Clone, Copy)]
struct PlainField {
    set: u16,
    get: u16,
    offset: u32,
}

impl PlainField {
    const NONE: Self = PlainField {
        set: 0,
        get: 0,
        offset: 0,
    };
}

/// [`RealEntry::field`] of a Real that is not a plain field.
const NO_FIELD: usize = usize::MAX;

impl<M> RealEntry<M> {
    const UNKNOWN: Self = RealEntry {
        settable: 0,
        plain: 0,
        field: NO_FIELD,
        get: None,
        set: None,
    };

    /// The entry of the Real `var` (`settable` as [`Entry::new`]); its `place`, if any, gives
    /// the offset of the field (a Model Exchange instance leaves out a place that is for
    /// Co-Simulation only, and calls the setter).
    fn new(var: &'static Variable<M>, settable: u32, model_exchange: bool) -> Self {
        let Value::Real {
            get,
            set,
            place,
            place_co_simulation_only,
        } = var.value
        else {
            return Self::UNKNOWN;
        };
        let field = place
            .filter(|_| !(model_exchange && place_co_simulation_only))
            .map_or(NO_FIELD, |place| place.offset());
        RealEntry {
            settable,
            plain: if field == NO_FIELD { 0 } else { settable },
            field,
            get: Some(get),
            set,
        }
    }
}

/// Tag of a live [`Instance`], checked before a component pointer from the host is trusted.
pub(crate) const INSTANCE_TAG: u64 = 0x5448_524d_494e_5354; // "THRMINST"

#[inline]
fn type_slot(t: VarType) -> usize {
    match t {
        VarType::Real => 0,
        VarType::Integer => 1,
        VarType::Boolean => 2,
        VarType::String => 3,
    }
}

fn fresh_snapshot<M: Model>() -> Snapshot<M> {
    Snapshot {
        machine: MachineState::Instantiated,
        time: 0.0,
        start_time: 0.0,
        stop_time: None,
        last_successful_time: 0.0,
        model: M::instantiate(),
    }
}

/// How many value references of one set call are kept from the check for the writes
/// ([`Instance::set`]).
const SET_BATCH: usize = 8;

/// Why no variable of type `t` has value reference `vr` (another type's may).
#[cold]
#[inline(never)]
fn unknown<M: Model>(t: VarType, vr: u32) -> String {
    let other = M::VARIABLES.iter().find(|v| v.value_reference == vr);
    match other {
        Some(v) => format!(
            "value reference {vr} is the {} variable `{}`, not a {} variable",
            v.var_type().as_str(),
            v.name,
            t.as_str()
        ),
        None => format!("unknown {} value reference {vr}", t.as_str()),
    }
}

/// A scalar type that the get/set dispatch can move between the C side and the model.
pub trait Scalar<M>: Copy {
    const TYPE: VarType;
    fn read(value: &Value<M>, model: &M) -> Option<Self>;
    fn write(value: &Value<M>, model: &mut M, x: Self) -> Option<SetResult>;
}

impl<M> Scalar<M> for f64 {
    const TYPE: VarType = VarType::Real;
    fn read(value: &Value<M>, model: &M) -> Option<Self> {
        match value {
            Value::Real { get, .. } => Some(get(model)),
            _ => None,
        }
    }
    fn write(value: &Value<M>, model: &mut M, x: Self) -> Option<SetResult> {
        match value {
            Value::Real { set: Some(set), .. } => Some(set(model, x)),
            _ => None,
        }
    }
}

impl<M> Scalar<M> for i32 {
    const TYPE: VarType = VarType::Integer;
    fn read(value: &Value<M>, model: &M) -> Option<Self> {
        match value {
            Value::Integer { get, .. } => Some(get(model)),
            _ => None,
        }
    }
    fn write(value: &Value<M>, model: &mut M, x: Self) -> Option<SetResult> {
        match value {
            Value::Integer { set: Some(set), .. } => Some(set(model, x)),
            _ => None,
        }
    }
}

impl<M> Scalar<M> for bool {
    const TYPE: VarType = VarType::Boolean;
    fn read(value: &Value<M>, model: &M) -> Option<Self> {
        match value {
            Value::Boolean { get, .. } => Some(get(model)),
            _ => None,
        }
    }
    fn write(value: &Value<M>, model: &mut M, x: Self) -> Option<SetResult> {
        match value {
            Value::Boolean { set: Some(set), .. } => Some(set(model, x)),
            _ => None,
        }
    }
}

impl<M: Model> Instance<M> {
    /// `fmi2Instantiate` after the C arguments were checked: refuses a wrong GUID or a broken
    /// variable table (the reason is returned for the caller to log).
    pub fn new(
        name: CString,
        guid_given: &str,
        logger: Logger,
        logging_on: bool,
        model_exchange: bool,
    ) -> Result<Self, String> {
        let guid = description::guid::<M>()?;
        if model_exchange && M::MODEL_EXCHANGE.is_none() {
            return Err(format!(
                "fmi2Instantiate: fmuType = fmi2ModelExchange, but {} is a Co-Simulation FMU \
                 only (fmi2CoSimulation = 1)",
                M::MODEL_IDENTIFIER
            ));
        }
        let states = variables::continuous_states(M::VARIABLES)?;
        if guid_given != guid {
            return Err(format!(
                "fmi2Instantiate: GUID {guid_given} does not match this binary's {guid} \
                 (the modelDescription.xml belongs to another build or model)"
            ));
        }
        let mut lookup: [Vec<Option<Entry<M>>>; 4] = Default::default();
        for v in M::VARIABLES {
            let slot = &mut lookup[type_slot(v.var_type())];
            let vr = v.value_reference as usize;
            if slot.len() <= vr {
                slot.resize(vr + 1, None);
            }
            slot[vr] = Some(Entry::new(v));
        }
        let snapshot = fresh_snapshot::<M>();
        let mut reals = vec![RealEntry::UNKNOWN; lookup[0].len()];
        for (entry, real) in lookup[0].iter().zip(reals.iter_mut()) {
            if let Some(e) = entry {
                *real = RealEntry::new(e.var, e.settable, model_exchange);
            }
        }
        let plain = lookup[0]
            .iter()
            .zip(&reals)
            .map(|(entry, e)| {
                // The place of the variable, also where a Model Exchange instance writes
                // through the setter (`place_co_simulation_only`): the field holds the value
                // in both interfaces, so it is read there in both.
                let place = entry.as_ref().and_then(|entry| match entry.var.value {
                    Value::Real { place, .. } => place,
                    _ => None,
                });
                let (Some(place), Ok(set), Ok(get)) = (
                    place,
                    u16::try_from(e.plain),
                    u16::try_from(Function::GetReal.allowed()),
                ) else {
                    return PlainField::NONE;
                };
                match u32::try_from(place.offset()) {
                    Ok(offset) => PlainField { set, get, offset },
                    Err(_) => PlainField::NONE,
                }
            })
            .collect();
        Ok(Self {
            tag: INSTANCE_TAG,
            keep_depth: true,
            stop_limit: stop_limit(None),
            name,
            logger,
            logging_on,
            categories: [logging_on; LOG_CATEGORIES.len()],
            guid,
            lookup,
            reals,
            plain,
            string_buffer: Vec::new(),
            snapshot,
            model_exchange,
            states,
        })
    }

    /// Refuses a saved state of the other interface (an FMU state saved in eventMode cannot
    /// be continued by fmi2DoStep, nor one saved in stepComplete by an integrator).
    pub fn check_interface(&self, snapshot: &Snapshot<M>) -> Result<(), String> {
        match snapshot.machine.model_exchange_only() {
            Some(me) if me != self.model_exchange => Err(format!(
                "the FMU state was saved in state {} of the other interface (this instance \
                 runs {})",
                snapshot.machine.name(),
                self.interface_name()
            )),
            _ => Ok(()),
        }
    }

    fn interface_name(&self) -> &'static str {
        if self.model_exchange {
            "Model Exchange"
        } else {
            "Co-Simulation"
        }
    }

    pub fn guid(&self) -> &str {
        &self.guid
    }
    pub fn machine_state(&self) -> MachineState {
        self.snapshot.machine
    }
    pub fn time(&self) -> f64 {
        self.snapshot.time
    }
    pub fn model(&self) -> &M {
        &self.snapshot.model
    }

    // ---------------------------------------------------------------- logging

    /// Whether a message of `category` reaches the logger now.
    pub fn logs(&self, category: Category) -> bool {
        matches!(category, Category::StatusError | Category::StatusFatal)
            || (self.logging_on
                && (self.categories[category as usize] || self.categories[Category::All as usize]))
    }

    /// Sends one message to the host's logger (if it reaches it, see [`Self::logs`]).
    pub fn log(&self, status: fmi2Status, category: Category, message: &str) {
        if !self.logs(category) {
            return;
        }
        emit(&self.logger, &self.name, status, category.name(), message);
    }

    /// Logs an error of `function`, moves to the error state (FMI 2.0: after fmi2Error only a
    /// restore, reset or free continues) and returns `fmi2Error`.
    pub fn fail(&mut self, function: Function, reason: &str) -> fmi2Status {
        self.log(
            fmi2Status::fmi2Error,
            Category::StatusError,
            &format!("{}: {reason}", function.name()),
        );
        if self.snapshot.machine != MachineState::Fatal {
            self.snapshot.machine = MachineState::Error;
        }
        fmi2Status::fmi2Error
    }

    /// A panic was caught inside `function`: the instance can no longer be trusted.
    pub fn fatal(&mut self, function: Function, reason: &str) -> fmi2Status {
        self.snapshot.machine = MachineState::Fatal;
        self.log(
            fmi2Status::fmi2Fatal,
            Category::StatusFatal,
            &format!("{}: internal error (panic): {reason}", function.name()),
        );
        fmi2Status::fmi2Fatal
    }

    /// The state-machine check every function starts with; logs the trace line of `logAll`.
    /// Inline, with everything but the two tests of a legal call out of line: with `function`
    /// a constant at each entry point, the interface test folds away and the state test is one
    /// mask test (the masks of [`crate::machine`]).
    #[inline(always)]
    pub fn enter(&mut self, function: Function) -> Result<(), fmi2Status> {
        if self.logging_on {
            self.trace(function);
        }
        // Where the function's states imply its interface the state test refuses a call of
        // the other interface by itself ([`Function::states_imply_interface`]); `refuse`
        // says which test failed.
        let other_interface = !function.states_imply_interface()
            && if self.model_exchange {
                function.co_simulation_only()
            } else {
                function.model_exchange_only()
            };
        if other_interface || function.allowed() & self.snapshot.machine.bit() == 0 {
            return Err(self.refuse(function));
        }
        Ok(())
    }

    /// The trace line of `logAll` for a call of `function`.
    #[cold]
    #[inline(never)]
    fn trace(&self, function: Function) {
        if self.logs(Category::All) {
            self.log(
                fmi2Status::fmi2OK,
                Category::All,
                &format!(
                    "{} (state {})",
                    function.name(),
                    self.snapshot.machine.name()
                ),
            );
        }
    }

    /// Refuses a call of `function` that [`Self::enter`] found illegal, saying why.
    #[cold]
    #[inline(never)]
    fn refuse(&mut self, function: Function) -> fmi2Status {
        let other_interface = if self.model_exchange {
            function.co_simulation_only()
        } else {
            function.model_exchange_only()
        };
        if other_interface {
            let why = format!(
                "illegal call sequence: a function of the other interface (this instance was \
                 instantiated for {})",
                self.interface_name()
            );
            return self.fail(function, &why);
        }
        let state = self.snapshot.machine;
        let allowed: Vec<&str> = MachineState::ALL
            .iter()
            .filter(|s| function.allowed() & s.bit() != 0)
            .map(|s| s.name())
            .collect();
        self.fail(
            function,
            &format!(
                "illegal call sequence: not allowed in state {} (allowed in: {})",
                state.name(),
                allowed.join(", ")
            ),
        )
    }

    // ---------------------------------------------------------------- common functions

    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> fmi2Status {
        let f = Function::SetDebugLogging;
        if categories.is_empty() {
            self.categories = [logging_on; LOG_CATEGORIES.len()];
            self.logging_on = logging_on;
            return fmi2Status::fmi2OK;
        }
        let mut indices = Vec::with_capacity(categories.len());
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(name, _)| name == c) {
                Some(i) => indices.push(i),
                None => {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    return self.fail(
                        f,
                        &format!("unknown log category `{c}` (known: {})", known.join(", ")),
                    );
                }
            }
        }
        for i in indices {
            self.categories[i] = logging_on;
        }
        self.logging_on = self.categories.iter().any(|&on| on);
        fmi2Status::fmi2OK
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> fmi2Status {
        let f = Function::SetupExperiment;
        // The models integrate in closed form: a tolerance has nothing to act on.
        let _ = tolerance;
        if !start_time.is_finite() {
            return self.fail(f, &format!("startTime = {start_time} is not finite"));
        }
        if let Some(stop) = stop_time {
            if stop.is_nan() || stop < start_time {
                return self.fail(
                    f,
                    &format!("stopTime = {stop} is before startTime = {start_time}"),
                );
            }
        }
        self.snapshot.start_time = start_time;
        self.snapshot.stop_time = stop_time;
        self.stop_limit = stop_limit(stop_time);
        self.snapshot.time = start_time;
        self.snapshot.last_successful_time = start_time;
        fmi2Status::fmi2OK
    }

    pub fn enter_initialization_mode(&mut self) -> fmi2Status {
        let t0 = self.snapshot.start_time;
        self.snapshot.time = t0;
        self.snapshot.model.enter_initialization_mode(t0);
        self.snapshot.machine = MachineState::InitializationMode;
        fmi2Status::fmi2OK
    }

    pub fn exit_initialization_mode(&mut self) -> fmi2Status {
        let f = Function::ExitInitializationMode;
        let t0 = self.snapshot.start_time;
        let model = &mut self.snapshot.model;
        let result = model.exit_initialization_mode(t0).and_then(|()| {
            if self.model_exchange {
                model.model_exchange_initialized(t0)
            } else {
                Ok(())
            }
        });
        match result {
            Ok(()) => {
                // FMI 2.0 sections 3.2.3 and 4.2.4: Model Exchange continues in eventMode,
                // Co-Simulation in stepComplete.
                self.snapshot.machine = if self.model_exchange {
                    MachineState::EventMode
                } else {
                    MachineState::StepComplete
                };
                fmi2Status::fmi2OK
            }
            Err(reason) => self.fail(f, &reason),
        }
    }

    pub fn terminate(&mut self) -> fmi2Status {
        self.snapshot.machine = MachineState::Terminated;
        fmi2Status::fmi2OK
    }

    pub fn reset(&mut self) -> fmi2Status {
        self.snapshot = fresh_snapshot();
        self.stop_limit = stop_limit(self.snapshot.stop_time);
        self.string_buffer.clear();
        fmi2Status::fmi2OK
    }

    // ---------------------------------------------------------------- get / set

    /// The variable of type `t` with value reference `vr`, if there is one (one bounds-checked
    /// load: every get and set of every step goes through here).
    #[inline]
    fn find(&self, t: VarType, vr: u32) -> Option<&'static Variable<M>> {
        self.entry(t, vr).map(|e| e.var)
    }

    #[inline]
    fn entry(&self, t: VarType, vr: u32) -> Option<Entry<M>> {
        self.lookup[type_slot(t)]
            .get(vr as usize)
            .copied()
            .flatten()
    }

    /// The variable of type `t` with value reference `vr`, or the reason there is none.
    #[inline]
    fn variable(&self, t: VarType, vr: u32) -> Result<&'static Variable<M>, String> {
        self.find(t, vr).ok_or_else(|| unknown::<M>(t, vr))
    }

    /// `fmi2GetReal`/`Integer`/`Boolean`: `values.len() == vrs.len()`.
    #[inline]
    pub fn get<T: Scalar<M>>(&mut self, f: Function, vrs: &[u32], values: &mut [T]) -> fmi2Status {
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            let Some(var) = self.find(T::TYPE, vr) else {
                return self.fail_unknown(f, T::TYPE, vr);
            };
            match T::read(&var.value, &self.snapshot.model) {
                Some(x) => *value = x,
                None => return self.fail_unreadable(f, var, T::TYPE),
            }
        }
        fmi2Status::fmi2OK
    }

    /// `fmi2GetReal` (`values.len() == vrs.len()`): as [`Self::get`], by [`RealEntry`]: a
    /// plain field is one load.
    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> fmi2Status {
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            let e = match self.reals.get(vr as usize) {
                Some(e) if e.get.is_some() => *e,
                _ => return self.fail_unknown(Function::GetReal, VarType::Real, vr),
            };
            *value = if e.field != NO_FIELD {
                // SAFETY: `field` is the offset of an aligned `f64` field of `M` that may hold
                // any value, fixed for every value of `M` (the contract of
                // [`variables::Place`], made by `real!` from `offset_of!` of a field path);
                // the model is borrowed for the read.
                unsafe { self.real_field(e.field).read() }
            } else {
                match e.get {
                    Some(get) => get(&self.snapshot.model),
                    None => return self.fail_unknown(Function::GetReal, VarType::Real, vr),
                }
            };
        }
        fmi2Status::fmi2OK
    }

    /// `fmi2SetReal` of one or two plain fields ([`RealEntry::plain`]) with logging off, the
    /// call of every communication step: the same checks as the full path (the caller has
    /// checked the component's tag), tested without a branch to a message, and the stores.
    /// `false` if any check does not pass or the call is of another kind (more values, a
    /// setter, logging on): then nothing was written and the caller takes the full path, which
    /// repeats the checks and says which failed. Cannot panic (no call, no indexing that can
    /// fail), so it needs no panic guard.
    ///
    /// # Safety
    /// `vr` and `value` are NULL or point to `n` elements (the host's promise, FMI 2.0
    /// section 2.1.7).
    #[inline(always)]
    pub unsafe fn quick_set_real(&mut self, vr: *const u32, n: usize, value: *const f64) -> bool {
        // The state masks of `plain` lie inside fmi2SetReal's own mask (`Function::allowed`),
        // and fmi2SetReal belongs to both interfaces: the state check is the mask test.
        if self.logging_on || vr.is_null() || value.is_null() {
            return false;
        }
        let state = self.snapshot.machine.bit();
        let plain = |vr: u32| match self.plain.get(vr as usize) {
            Some(e) if u32::from(e.set) & state != 0 => Some(e.offset as usize),
            _ => None,
        };
        // Tested as 1, then 2: the one-value call pays one comparison.
        if n == 1 {
            // SAFETY: one element behind each non-null pointer.
            let (vr0, x0) = unsafe { (*vr, *value) };
            let Some(f0) = plain(vr0) else {
                return false;
            };
            // SAFETY: `f0` is the offset of an aligned `f64` field of the model, fixed for
            // every value of it ([`variables::Place`]), as in `get_real`.
            unsafe { self.real_field(f0).write(x0) };
            return true;
        }
        if n != 2 {
            return false;
        }
        // SAFETY: two elements behind each non-null pointer.
        let (vr0, x0) = unsafe { (*vr, *value) };
        let Some(f0) = plain(vr0) else {
            return false;
        };
        // SAFETY: as above.
        let (vr1, x1) = unsafe { (*vr.add(1), *value.add(1)) };
        let Some(f1) = plain(vr1) else {
            return false;
        };
        // SAFETY: as above, both checked before either is written.
        unsafe {
            self.real_field(f0).write(x0);
            self.real_field(f1).write(x1);
        }
        true
    }

    /// Whether `fmi2SetReal` of these value references passes every check of the full path
    /// with logging off (a few values, each a Real settable in this state, through a field or
    /// a setter): then [`Self::write_reals`] does the rest under the caller's panic guard.
    /// Cannot panic. For a call that [`Self::quick_set_real`] did not take (a setter).
    #[inline(always)]
    pub fn quick_settable(&self, vrs: &[u32]) -> bool {
        let state = self.snapshot.machine.bit();
        !self.logging_on
            && vrs.len() <= 2
            && vrs.iter().all(
                |&vr| matches!(self.reals.get(vr as usize), Some(e) if e.settable & state != 0),
            )
    }

    /// `fmi2GetReal` of one value whose value is a field of the model (a [`Value::Real`] with
    /// a place: parameters and inputs of `real!`, outputs of [`Value::output_field`]) with
    /// logging off, the call of every communication step: the checks of the full path (the
    /// caller has checked the component's tag; the value reference names such a Real and the
    /// state allows `fmi2GetReal`, one mask test as in [`Self::quick_set_real`]) and one load.
    /// `None` for anything else: the caller takes [`Self::quick_get_real`] or the full path.
    /// Cannot panic (no call, no indexing that can fail), so it needs no panic guard.
    ///
    /// # Safety
    /// `vr` is NULL or points to `n` elements (the host's promise, FMI 2.0 section 2.1.7).
    #[inline(always)]
    pub unsafe fn quick_get_field(&self, vr: *const u32, n: usize) -> Option<f64> {
        if self.logging_on || n != 1 || vr.is_null() {
            return None;
        }
        // SAFETY: one element behind a non-null pointer.
        let e = self.plain.get(unsafe { *vr } as usize)?;
        if u32::from(e.get) & self.snapshot.machine.bit() == 0 {
            return None;
        }
        let field = (&self.snapshot.model as *const M as *const u8).wrapping_add(e.offset as usize);
        // SAFETY: `offset` is the offset of an aligned `f64` field of `M` that may hold any
        // value, fixed for every value of `M` ([`variables::Place`]), as in `get_real`; the
        // model is borrowed for the read.
        Some(unsafe { (field as *const f64).read() })
    }

    /// `fmi2GetReal` of one value with logging off: the checks of the full path, and the
    /// variable's getter, which the caller calls under its panic guard. `None` for anything
    /// else: the caller takes the full path.
    ///
    /// # Safety
    /// `vr` is NULL or points to `n` elements (the host's promise, FMI 2.0 section 2.1.7).
    #[inline(always)]
    pub unsafe fn quick_get_real(&self, vr: *const u32, n: usize) -> Option<fn(&M) -> f64> {
        if self.logging_on
            || n != 1
            || vr.is_null()
            || Function::GetReal.allowed() & self.snapshot.machine.bit() == 0
        {
            return None;
        }
        // SAFETY: one element behind a non-null pointer.
        self.reals.get(unsafe { *vr } as usize)?.get
    }

    /// The `f64` at byte offset `field` of the model.
    #[inline(always)]
    fn real_field(&mut self, field: usize) -> *mut f64 {
        (&mut self.snapshot.model as *mut M as *mut u8).wrapping_add(field) as *mut f64
    }

    /// `fmi2SetReal` (`values.len() == vrs.len()`): as [`Self::set`], by [`RealEntry`]. Every
    /// value reference is checked (a Real settable in this state) before any value is written,
    /// so an unknown or unsettable one changes nothing; then a plain field is one store and a
    /// variable with a setter calls it (a value it refuses stops the loop there).
    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        let state = self.snapshot.machine.bit();
        for &vr in vrs {
            match self.reals.get(vr as usize) {
                Some(e) if e.settable & state != 0 => {}
                _ => return self.refuse_real(vr),
            }
        }
        self.write_reals(vrs, values)
    }

    /// The writes of [`Self::set_real`], after its checks: a plain field is one store, a
    /// variable with a setter calls it (a value it refuses stops the loop there).
    #[inline]
    pub fn write_reals(&mut self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        for (&vr, &x) in vrs.iter().zip(values) {
            let Some(&e) = self.reals.get(vr as usize) else {
                return self.refuse_real(vr);
            };
            if e.field != NO_FIELD {
                // SAFETY: as in `get_real`; the model is borrowed mutably for the write.
                unsafe { self.real_field(e.field).write(x) };
            } else if let Some(set) = e.set {
                if let Err(reason) = set(&mut self.snapshot.model, x) {
                    return self.fail_refused_real(vr, &reason);
                }
            } else {
                return self.refuse_real(vr);
            }
        }
        fmi2Status::fmi2OK
    }

    /// Why `fmi2SetReal` refuses the value reference `vr` (unknown, or not settable now).
    #[cold]
    #[inline(never)]
    fn refuse_real(&mut self, vr: u32) -> fmi2Status {
        let var = self.find(VarType::Real, vr);
        self.fail_unsettable(Function::SetReal, VarType::Real, vr, var)
    }

    #[cold]
    #[inline(never)]
    fn fail_refused_real(&mut self, vr: u32, reason: &str) -> fmi2Status {
        match self.find(VarType::Real, vr) {
            Some(var) => self.fail_refused(Function::SetReal, var, reason),
            None => self.fail_unknown(Function::SetReal, VarType::Real, vr),
        }
    }

    /// A get or set named a value reference that has no variable of type `t`.
    #[cold]
    #[inline(never)]
    fn fail_unknown(&mut self, f: Function, t: VarType, vr: u32) -> fmi2Status {
        self.fail(f, &unknown::<M>(t, vr))
    }

    #[cold]
    #[inline(never)]
    fn fail_unreadable(&mut self, f: Function, var: &Variable<M>, t: VarType) -> fmi2Status {
        self.fail(
            f,
            &format!("`{}` cannot be read as {}", var.name, t.as_str()),
        )
    }

    /// `fmi2GetString`: fills `string_buffer` (one C string per value reference).
    pub fn get_strings(&mut self, vrs: &[u32]) -> fmi2Status {
        let f = Function::GetString;
        self.string_buffer.clear();
        for &vr in vrs {
            let var = match self.variable(VarType::String, vr) {
                Ok(v) => v,
                Err(reason) => return self.fail(f, &reason),
            };
            let Value::String { get, .. } = &var.value else {
                return self.fail(f, &format!("`{}` is not a String", var.name));
            };
            let text: String = get(&self.snapshot.model)
                .chars()
                .filter(|&c| c != '\0')
                .collect();
            match CString::new(text) {
                Ok(c) => self.string_buffer.push(c),
                Err(_) => return self.fail(f, &format!("`{}` holds a NUL character", var.name)),
            }
        }
        fmi2Status::fmi2OK
    }

    fn phase(&self) -> Option<SetPhase> {
        match self.snapshot.machine {
            MachineState::Instantiated => Some(SetPhase::Instantiated),
            MachineState::InitializationMode => Some(SetPhase::Initialization),
            MachineState::StepComplete | MachineState::EventMode => Some(SetPhase::Stepping),
            MachineState::ContinuousTimeMode => Some(SetPhase::ContinuousTime),
            _ => None,
        }
    }

    /// The variable of `vr` if it is of type `t` and may be set in the current state (FMI 2.0
    /// section 2.2.7, [`Variable::settable_in`]); else the call fails with the reason.
    #[inline]
    fn settable(
        &mut self,
        f: Function,
        t: VarType,
        vr: u32,
    ) -> Result<&'static Variable<M>, fmi2Status> {
        match self.entry(t, vr) {
            Some(e) if e.settable & self.snapshot.machine.bit() != 0 => Ok(e.var),
            e => Err(self.fail_unsettable(f, t, vr, e.map(|e| e.var))),
        }
    }

    #[cold]
    #[inline(never)]
    fn fail_unsettable(
        &mut self,
        f: Function,
        t: VarType,
        vr: u32,
        var: Option<&Variable<M>>,
    ) -> fmi2Status {
        if self.phase().is_none() {
            return self.fail(f, "not allowed in this state");
        }
        let Some(var) = var else {
            return self.fail_unknown(f, t, vr);
        };
        let why = format!(
            "`{}` (causality {}, variability {}) may not be set in state {}",
            var.name,
            var.causality.as_str(),
            var.variability.as_str(),
            self.snapshot.machine.name()
        );
        self.fail(f, &why)
    }

    /// Checks that every value reference in `vrs` names a variable of type `t` that may be
    /// set in the current state, before any value is written (so an unknown or unsettable
    /// value reference changes nothing; a value that its setter refuses stops the loop
    /// there). Allocation-free on success: `fmi2SetReal` runs every communication step.
    fn check_settable(&mut self, f: Function, t: VarType, vrs: &[u32]) -> Result<(), fmi2Status> {
        for &vr in vrs {
            self.settable(f, t, vr)?;
        }
        Ok(())
    }

    /// Writes `x` through the setter of `var` (which [`Self::settable`] has accepted).
    #[inline]
    fn write<T: Scalar<M>>(&mut self, f: Function, var: &'static Variable<M>, x: T) -> fmi2Status {
        match T::write(&var.value, &mut self.snapshot.model, x) {
            Some(Ok(())) => fmi2Status::fmi2OK,
            Some(Err(reason)) => self.fail_refused(f, var, &reason),
            None => self.fail_no_setter(f, var),
        }
    }

    #[cold]
    #[inline(never)]
    fn fail_refused(&mut self, f: Function, var: &Variable<M>, reason: &str) -> fmi2Status {
        self.fail(f, &format!("`{}`: {reason}", var.name))
    }

    #[cold]
    #[inline(never)]
    fn fail_no_setter(&mut self, f: Function, var: &Variable<M>) -> fmi2Status {
        self.fail(f, &format!("`{}` has no setter", var.name))
    }

    /// `fmi2SetReal`/`Integer`/`Boolean`: `values.len() == vrs.len()`. Each value reference is
    /// looked up once: up to [`SET_BATCH`] variables are kept from the check for the writes
    /// (every set of the stepping loop is that short); a longer call checks all first and
    /// looks them up again to write.
    #[inline]
    pub fn set<T: Scalar<M>>(&mut self, f: Function, vrs: &[u32], values: &[T]) -> fmi2Status {
        if vrs.len() <= SET_BATCH {
            let mut vars: [Option<&'static Variable<M>>; SET_BATCH] = [None; SET_BATCH];
            for (slot, &vr) in vars.iter_mut().zip(vrs) {
                match self.settable(f, T::TYPE, vr) {
                    Ok(var) => *slot = Some(var),
                    Err(s) => return s,
                }
            }
            for (var, &x) in vars.iter().zip(values) {
                if let Some(var) = var {
                    let s = self.write(f, var, x);
                    if s != fmi2Status::fmi2OK {
                        return s;
                    }
                }
            }
            return fmi2Status::fmi2OK;
        }
        if let Err(s) = self.check_settable(f, T::TYPE, vrs) {
            return s;
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            let var = match self.settable(f, T::TYPE, vr) {
                Ok(v) => v,
                Err(s) => return s,
            };
            let s = self.write(f, var, x);
            if s != fmi2Status::fmi2OK {
                return s;
            }
        }
        fmi2Status::fmi2OK
    }

    /// `fmi2SetString`.
    pub fn set_strings(&mut self, vrs: &[u32], values: &[&str]) -> fmi2Status {
        let f = Function::SetString;
        if let Err(s) = self.check_settable(f, VarType::String, vrs) {
            return s;
        }
        for (&vr, x) in vrs.iter().zip(values) {
            let var = match self.variable(VarType::String, vr) {
                Ok(v) => v,
                Err(reason) => return self.fail(f, &reason),
            };
            let result = match &var.value {
                Value::String { set: Some(set), .. } => set(&mut self.snapshot.model, x),
                _ => Err("has no setter".to_string()),
            };
            if let Err(reason) = result {
                return self.fail(f, &format!("`{}`: {reason}", var.name));
            }
        }
        fmi2Status::fmi2OK
    }

    // ---------------------------------------------------------------- FMU state

    pub fn save_state(&self) -> FmuState<M> {
        FmuState::new(self.snapshot.clone())
    }

    pub fn save_state_into(&self, state: &mut FmuState<M>) {
        state.snapshot.clone_from(&self.snapshot);
    }

    pub fn restore_state(&mut self, state: &FmuState<M>) {
        self.snapshot.clone_from(&state.snapshot);
        self.stop_limit = stop_limit(self.snapshot.stop_time);
    }

    pub fn serialize_state(&self, state: &FmuState<M>) -> Result<Vec<u8>, String> {
        state::serialize(&state.snapshot, &self.guid)
    }

    pub fn deserialize_state(&self, bytes: &[u8]) -> Result<FmuState<M>, String> {
        state::deserialize::<M>(bytes, &self.guid).map(FmuState::new)
    }

    // ---------------------------------------------------------------- stepping

    /// `fmi2DoStep`. The checks of the arguments stay on every call; their messages, and the
    /// handling of a refused or discarded step, are out of line.
    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> fmi2Status {
        let expected = self.snapshot.time;
        // FMI 2.0 (fmi2SetupExperiment): "if the environment tries to compute past stopTime
        // the FMU has to return fmi2Error". The limit is at most `f64::MAX`, so a step whose
        // end overflows to infinity is refused too, with or without a stop time (a NaN end
        // comes only from a NaN or infinite argument, which the checks below refuse).
        let past_stop = t + h > self.stop_limit;
        // Floating-point comparisons only, each false for NaN, so that a NaN or infinite
        // argument fails them: `h` positive; `t` within the tolerance of the instance's time,
        // which also refuses a non-finite `t` (the time is finite: the start time is checked,
        // and each accepted step ends at a finite `t + h`, not `past_stop`). An infinite `h`
        // with such a `t` ends at infinity, past the stop limit: `past_stop` refuses it, so
        // `h` needs no test of its own against the largest finite f64. The same calls fail
        // as with `is_finite` tests, which cost twice the instructions (an integer
        // classification of the bits); `refuse_step` says which check failed.
        let on_time = (t - expected).abs() <= TIME_TOLERANCE * expected.abs().max(1.0);
        if !(h > 0.0 && on_time) || past_stop {
            return self.refuse_step(t, h);
        }
        match self.snapshot.model.do_step(t, h) {
            Ok(StepReport { events }) => {
                self.snapshot.time = t + h;
                self.snapshot.last_successful_time = self.snapshot.time;
                if events > 0 {
                    self.log_events(t, h, events);
                }
                fmi2Status::fmi2OK
            }
            Err(error) => self.step_failed(t, h, error),
        }
    }

    /// The reason [`Self::do_step`] refuses its arguments (tested in this order).
    #[cold]
    #[inline(never)]
    fn refuse_step(&mut self, t: f64, h: f64) -> fmi2Status {
        let f = Function::DoStep;
        if !t.is_finite() {
            return self.fail(f, &format!("currentCommunicationPoint = {t} is not finite"));
        }
        if !(h.is_finite() && h > 0.0) {
            return self.fail(
                f,
                &format!("communicationStepSize = {h} must be finite and > 0 (FMI 2.0)"),
            );
        }
        let expected = self.snapshot.time;
        if (t - expected).abs() > TIME_TOLERANCE * expected.abs().max(1.0) {
            return self.fail(
                f,
                &format!(
                    "currentCommunicationPoint = {t} but the instance is at t = {expected} \
                     (steps must follow each other; restore an FMU state to go back)"
                ),
            );
        }
        match self.snapshot.stop_time {
            Some(stop) => self.fail(
                f,
                &format!("the step to t = {} goes past stopTime = {stop}", t + h),
            ),
            None => self.fail(
                f,
                &format!(
                    "the step from t = {t} by h = {h} ends past the largest finite time {}",
                    f64::MAX
                ),
            ),
        }
    }

    /// The `logEvents` line of a step with events (out of line: most steps have none). The
    /// logging flag is tested here, not at the call: tested there it cost 3 to 4 instructions
    /// on every step of every FMU (callgrind), more than this call on the regulator's steps
    /// with a spike (about one in five at 1 ms).
    #[cold]
    #[inline(never)]
    fn log_events(&self, t: f64, h: f64, events: u64) {
        if self.logging_on && self.logs(Category::Events) {
            self.log(
                fmi2Status::fmi2OK,
                Category::Events,
                &format!("fmi2DoStep: {events} event(s) in ({t}, {}]", t + h),
            );
        }
    }

    /// The model refused (fmi2Error) or discarded (fmi2Discard) the step from `t` by `h`.
    #[cold]
    #[inline(never)]
    fn step_failed(&mut self, t: f64, h: f64, error: StepError) -> fmi2Status {
        let f = Function::DoStep;
        match error {
            StepError::Error(reason) => self.fail(
                f,
                &format!("step from t = {t} by h = {h} refused: {reason}"),
            ),
            // FMI 2.0 sections 4.2.2 and 4.2.4: after fmi2Discard the slave is in stepFailed.
            // The model is unchanged, so time and fmi2LastSuccessfulTime stay at t, and
            // fmi2GetBooleanStatus(fmi2Terminated) says fmi2False (a shorter step may do;
            // section 4.2.3).
            StepError::Discard(reason) => {
                self.snapshot.machine = MachineState::StepFailed;
                self.log(
                    fmi2Status::fmi2Discard,
                    Category::StatusDiscard,
                    &format!(
                        "{}: step from t = {t} by h = {h} discarded: {reason} (the instance \
                         stays at t = {t}; restore an FMU state to continue)",
                        f.name()
                    ),
                );
                fmi2Status::fmi2Discard
            }
        }
    }

    pub fn last_successful_time(&self) -> f64 {
        self.snapshot.last_successful_time
    }
}
