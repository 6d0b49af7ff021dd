//! The one declaration of a model's variables.
//!
//! Each model lists its variables once, as a `const` table of [`Variable`]s. Everything else
//! about a variable comes from that entry: its value reference, its `<ScalarVariable>` element,
//! its unit definition, its place in `<ModelStructure>`, and the getter and setter that
//! `fmi2GetReal`/`fmi2SetReal`/... dispatch to. Start values are not written in the table: they
//! are read through the getter from a freshly instantiated model, so the XML cannot disagree
//! with what the binary starts from.

use std::marker::PhantomData;

/// FMI 2.0 `causality`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Parameter => "parameter",
            Self::CalculatedParameter => "calculatedParameter",
            Self::Input => "input",
            Self::Output => "output",
            Self::Local => "local",
        }
    }
}

/// FMI 2.0 `variability`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Fixed => "fixed",
            Self::Tunable => "tunable",
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Exact => "exact",
            Self::Approx => "approx",
            Self::Calculated => "calculated",
        }
    }
}

/// The four FMI 2.0 base types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl VarType {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Boolean => "Boolean",
            Self::String => "String",
        }
    }
}

/// A setter may refuse a value (e.g. an Integer outside its documented range); the message
/// reaches the host's logger and the call returns `fmi2Error`.
pub type SetResult = Result<(), String>;

/// Where a Real that is a plain field lies in the model `M`: the byte offset of an `f64`
/// inside `M`'s own bytes, at which `fmi2SetReal` stores and `fmi2GetReal` loads it directly
/// (`Instance::quick_set_real`). Made by [`real!`](crate::real!) from a field path, as
/// `core::mem::offset_of!` of that path (fixed at compile time: no enum variant, no index
/// computed at run time, nothing behind a pointer), or by the `unsafe`
/// [`Place::from_offset`].
pub struct Place<M> {
    offset: usize,
    model: PhantomData<fn(&M)>,
}

impl<M> Clone for Place<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Place<M> {}

impl<M> std::fmt::Debug for Place<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Place")
            .field("offset", &self.offset)
            .finish()
    }
}

impl<M> Place<M> {
    /// The place at byte `offset` of `M`. Panics (at compile time in a `const`) unless an
    /// `f64` there lies inside `M`'s bytes and is aligned (`M` aligned for an `f64`, the
    /// offset a multiple of eight).
    ///
    /// # Safety
    /// The eight bytes at `offset` are an `f64` field of `M` that may hold any value and is
    /// always there: reached from `M` through struct, tuple and array fields only (no enum
    /// variant, no union, no `UnsafeCell`), so that a store of any `f64` there through
    /// `&mut M`, at any time, writes that field and nothing else.
    pub const unsafe fn from_offset(offset: usize) -> Self {
        let size = std::mem::size_of::<f64>();
        assert!(
            std::mem::size_of::<M>() >= size && offset <= std::mem::size_of::<M>() - size,
            "an f64 at this offset is not inside the model"
        );
        assert!(
            std::mem::align_of::<M>() >= std::mem::align_of::<f64>()
                && offset.is_multiple_of(std::mem::align_of::<f64>()),
            "an f64 at this offset of the model is not aligned"
        );
        Place {
            offset,
            model: PhantomData,
        }
    }

    /// The byte offset of the `f64` in `M`.
    pub const fn offset(self) -> usize {
        self.offset
    }

    /// [`real!`](crate::real!) of a field path: `offset` is `offset_of!` of the path `field` borrows, which
    /// the compiler checks is an `f64`.
    ///
    /// # Safety
    /// `offset` is `core::mem::offset_of!(M, path)` of the path `field` returns.
    #[doc(hidden)]
    pub const unsafe fn __field(offset: usize, field: fn(&M) -> &f64) -> Self {
        let _ = field;
        // SAFETY: `offset_of!` admits struct and tuple fields only; `field` borrows the path
        // in safe code, so it is an `f64` outside any union (whose fields need `unsafe`) and
        // not packed (a reference to a packed field does not compile).
        unsafe { Self::from_offset(offset) }
    }

    /// [`real!`](crate::real!) of a field path ending in a constant index: `offset` is `offset_of!` of the
    /// array `array` borrows, which the compiler checks is an `[f64; N]`; `index < N`.
    ///
    /// # Safety
    /// `offset` is `core::mem::offset_of!(M, path)` of the path `array` returns.
    #[doc(hidden)]
    pub const unsafe fn __element<const N: usize>(
        offset: usize,
        array: fn(&M) -> &[f64; N],
        index: usize,
    ) -> Self {
        let _ = array;
        assert!(index < N, "the index is past the end of the array");
        // SAFETY: as in `__field`; element `index` of an `[f64; N]` lies `index` f64s after
        // its start (arrays have no padding).
        unsafe { Self::from_offset(offset + index * std::mem::size_of::<f64>()) }
    }
}

/// Type, getter and optional setter of a variable. Plain function pointers, so a table is a
/// `const` and costs nothing at run time.
pub enum Value<M> {
    Real {
        get: fn(&M) -> f64,
        set: Option<fn(&mut M, f64) -> SetResult>,
        /// For a Real that is a plain field of the model, read and written with no side
        /// effect ([`real!`](crate::real!)): the field's offset in the model, so that
        /// `fmi2SetReal`/`fmi2GetReal` move the value by one load and one store instead of an
        /// indirect call (a setter with side effects or a check leaves it `None` and is
        /// called). [`real!`](crate::real!) makes `get`, `set` and the place from one field path;
        /// [`Value::output_field`] keeps the place of a read-only output (no `set`), which
        /// `fmi2GetReal` reads and nothing of the master writes.
        place: Option<Place<M>>,
        /// The place is written directly by Co-Simulation instances only; Model Exchange
        /// instances call `set` ([`Value::real_checked_in_model_exchange`]).
        place_co_simulation_only: bool,
    },
    Integer {
        get: fn(&M) -> i32,
        set: Option<fn(&mut M, i32) -> SetResult>,
    },
    Boolean {
        get: fn(&M) -> bool,
        set: Option<fn(&mut M, bool) -> SetResult>,
    },
    String {
        get: fn(&M) -> &str,
        set: Option<fn(&mut M, &str) -> SetResult>,
    },
}

impl<M> Value<M> {
    pub const fn var_type(&self) -> VarType {
        match self {
            Self::Real { .. } => VarType::Real,
            Self::Integer { .. } => VarType::Integer,
            Self::Boolean { .. } => VarType::Boolean,
            Self::String { .. } => VarType::String,
        }
    }

    /// A read-only Real (an output).
    pub const fn real(get: fn(&M) -> f64) -> Self {
        Self::Real {
            get,
            set: None,
            place: None,
            place_co_simulation_only: false,
        }
    }

    /// A Real with a setter that does more than store the value (a check, a side effect).
    pub const fn real_with_setter(get: fn(&M) -> f64, set: fn(&mut M, f64) -> SetResult) -> Self {
        Self::Real {
            get,
            set: Some(set),
            place: None,
            place_co_simulation_only: false,
        }
    }

    /// A Real input that a Co-Simulation instance stores in its field and a Model Exchange
    /// instance sets through `set`, which may check the value there (Model Exchange has no
    /// step at which to check inputs): `plain` is the [`real!`](crate::real!) of the field, whose getter and
    /// place stay. `set` must do nothing in a Co-Simulation instance but store the value in
    /// that field. A `plain` without a place is refused (at compile time in a `const` table).
    pub const fn real_checked_in_model_exchange(
        plain: Self,
        set: fn(&mut M, f64) -> SetResult,
    ) -> Self {
        match plain {
            Self::Real {
                get,
                place: Some(place),
                ..
            } => Self::Real {
                get,
                set: Some(set),
                place: Some(place),
                place_co_simulation_only: true,
            },
            _ => panic!("real_checked_in_model_exchange takes the `real!` of a field"),
        }
    }

    /// A read-only Real whose value is a field of the model: `plain` is the
    /// [`real!`](crate::real!) of the field, whose getter and place stay and whose setter is
    /// dropped, so that `fmi2GetReal` reads the field by one load and no call of the master
    /// can write it. For an output that the model keeps in a field of its own, equal at every
    /// moment to what a getter would compute (every write of what it depends on updates it).
    /// A `plain` without a place is refused (at compile time in a `const` table).
    pub const fn output_field(plain: Self) -> Self {
        match plain {
            Self::Real {
                get,
                place: Some(place),
                ..
            } => Self::Real {
                get,
                set: None,
                place: Some(place),
                place_co_simulation_only: false,
            },
            _ => panic!("output_field takes the `real!` of a field"),
        }
    }

    /// A read-only Integer (an output).
    pub const fn integer(get: fn(&M) -> i32) -> Self {
        Self::Integer { get, set: None }
    }

    /// A read-only Boolean (an output).
    pub const fn boolean(get: fn(&M) -> bool) -> Self {
        Self::Boolean { get, set: None }
    }

    pub const fn has_setter(&self) -> bool {
        match self {
            Self::Real { set, .. } => set.is_some(),
            Self::Integer { set, .. } => set.is_some(),
            Self::Boolean { set, .. } => set.is_some(),
            Self::String { set, .. } => set.is_some(),
        }
    }
}

/// Which knowns an unknown of `<ModelStructure>` depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dependencies {
    /// The `dependencies` attribute is left out: the unknown may depend on every known.
    All,
    /// Exactly these variables, by name (an empty list: on none).
    On(&'static [&'static str]),
}

/// One scalar variable of a model: the single declaration everything else is derived from.
pub struct Variable<M> {
    pub name: &'static str,
    pub value_reference: u32,
    pub value: Value<M>,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` means the attribute is left out (required for inputs, FMI 2.0 table 4.2.1).
    pub initial: Option<Initial>,
    pub unit: Option<&'static str>,
    pub description: &'static str,
    /// For outputs: which inputs they depend on at the same communication point (direct
    /// feedthrough). An output that is a function of the state only depends on none.
    pub dependencies: Dependencies,
    /// For initial unknowns: which inputs and exact-initial variables they depend on.
    pub initial_dependencies: Dependencies,
    /// For the derivative of a continuous state (Model Exchange): the state's name. The
    /// model description writes `derivative="<index of the state>"` and lists the variable in
    /// `<ModelStructure><Derivatives>`; the states are the variables named here, in the order
    /// of their derivatives in the table.
    pub derivative_of: Option<&'static str>,
}

impl<M> Variable<M> {
    const fn new(
        name: &'static str,
        value_reference: u32,
        value: Value<M>,
        causality: Causality,
    ) -> Self {
        let (variability, initial) = match (causality, value.var_type()) {
            (Causality::Parameter, _) => (Variability::Fixed, Some(Initial::Exact)),
            (Causality::CalculatedParameter, _) => (Variability::Fixed, Some(Initial::Calculated)),
            (Causality::Input, VarType::Real) => (Variability::Continuous, None),
            (Causality::Input, _) => (Variability::Discrete, None),
            (_, VarType::Real) => (Variability::Continuous, Some(Initial::Calculated)),
            (_, _) => (Variability::Discrete, Some(Initial::Calculated)),
        };
        Self {
            name,
            value_reference,
            value,
            causality,
            variability,
            initial,
            unit: None,
            description: "",
            dependencies: Dependencies::On(&[]),
            initial_dependencies: Dependencies::All,
            derivative_of: None,
        }
    }

    /// A local variable (`initial="calculated"`; continuous if Real, discrete otherwise):
    /// visible to the importer, no input or output of the model.
    pub const fn local(name: &'static str, value_reference: u32, value: Value<M>) -> Self {
        Self::new(name, value_reference, value, Causality::Local)
    }

    /// Declares this (continuous, Real, read-only) variable the time derivative of the
    /// continuous state `state` (Model Exchange). Its getter computes the flow map at the
    /// current states, inputs and time; it depends on every known (no `dependencies` list)
    /// unless [`Self::depends_on`] after it names the inputs and states its flow map reads.
    pub const fn derivative_of(mut self, state: &'static str) -> Self {
        self.derivative_of = Some(state);
        self.dependencies = Dependencies::All;
        self
    }

    /// A fixed parameter (`initial="exact"`): set before or during initialization only.
    pub const fn parameter(name: &'static str, value_reference: u32, value: Value<M>) -> Self {
        Self::new(name, value_reference, value, Causality::Parameter)
    }

    /// An input (continuous if Real, discrete otherwise).
    pub const fn input(name: &'static str, value_reference: u32, value: Value<M>) -> Self {
        Self::new(name, value_reference, value, Causality::Input)
    }

    /// An output (`initial="calculated"`; continuous if Real, discrete otherwise), by default
    /// without direct feedthrough from any input.
    pub const fn output(name: &'static str, value_reference: u32, value: Value<M>) -> Self {
        Self::new(name, value_reference, value, Causality::Output)
    }

    /// Makes a parameter tunable: it may also be set between steps.
    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// Makes a Real output piecewise constant (`variability="discrete"`).
    pub const fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }

    pub const fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }

    pub const fn describe(mut self, description: &'static str) -> Self {
        self.description = description;
        self
    }

    pub const fn depends_on(mut self, names: &'static [&'static str]) -> Self {
        self.dependencies = Dependencies::On(names);
        self
    }

    pub const fn initially_depends_on(mut self, names: &'static [&'static str]) -> Self {
        self.initial_dependencies = Dependencies::On(names);
        self
    }

    pub const fn var_type(&self) -> VarType {
        self.value.var_type()
    }

    /// FMI 2.0 section 2.2.7 (and 4.2.4 for Co-Simulation) says which variables a master may
    /// set in which state; `phase` is where the instance is now.
    #[inline]
    pub fn settable_in(&self, phase: SetPhase) -> bool {
        if !self.value.has_setter() {
            return false;
        }
        match (self.causality, phase) {
            (Causality::Input, SetPhase::ContinuousTime) => {
                self.variability == Variability::Continuous
            }
            (Causality::Input, _) => true,
            (Causality::Parameter, SetPhase::Instantiated | SetPhase::Initialization) => {
                self.variability != Variability::Constant
            }
            (Causality::Parameter, SetPhase::Stepping) => self.variability == Variability::Tunable,
            _ => false,
        }
    }
}

/// The states in which `fmi2SetXXX` may be called at all (`Stepping`: Co-Simulation's
/// stepComplete and Model Exchange's eventMode; `ContinuousTime`: Model Exchange's
/// continuousTimeMode, where only continuous inputs may change, FMI 2.0 section 3.2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetPhase {
    Instantiated,
    Initialization,
    Stepping,
    ContinuousTime,
}

/// `real!(Model, |m| m.a.b)` or `real!(Model, |m| m.a.r[I])`: a Real read from and written
/// to a field of the model, directly at the field's offset by `fmi2SetReal`/`fmi2GetReal`
/// ([`Place`]). Read-only variables use [`Value::real`] and friends instead.
///
/// The place is a field path: struct and tuple fields, optionally ending in one index that is
/// a constant into an array `[f64; N]`. The getter, the setter and the offset are all made
/// from that one path (the offset by `core::mem::offset_of!`, in a `const`), so they cannot
/// disagree; the compiler refuses anything else, e.g. an index read from the model, or a
/// field behind a `Box` or another pointer (`offset_of!` does not go through `Deref`):
///
/// ```
/// use fmi2_export::{real, Value};
/// struct Params { r: [f64; 3], k: f64 }
/// struct M { params: Params, v: [f64; 2], i: usize, boxed: Box<Params> }
/// const I: usize = 2;
/// const K: Value<M> = real!(M, |m| m.params.k);
/// const R: Value<M> = real!(M, |m| m.params.r[I]);
/// ```
///
/// ```compile_fail
/// # use fmi2_export::{real, Value};
/// # struct Params { r: [f64; 3], k: f64 }
/// # struct M { params: Params, v: [f64; 2], i: usize, boxed: Box<Params> }
/// // The element chosen at run time: refused.
/// const V: Value<M> = real!(M, |m| m.v[m.i]);
/// ```
///
/// ```compile_fail
/// # use fmi2_export::{real, Value};
/// # struct Params { r: [f64; 3], k: f64 }
/// # struct M { params: Params, v: [f64; 2], i: usize, boxed: Box<Params> }
/// // Behind a pointer (through `Deref`): refused.
/// const B: Value<M> = real!(M, |m| m.boxed.k);
/// ```
///
/// ```compile_fail
/// # use fmi2_export::{real, Value};
/// # struct Params { r: [f64; 3], k: f64 }
/// # struct M { params: Params, v: [f64; 2], i: usize, boxed: Box<Params> }
/// // Past the end of the array: refused.
/// const R: Value<M> = real!(M, |m| m.params.r[3]);
/// ```
#[macro_export]
macro_rules! real {
    ($m:ty, |$x:ident| $base:ident $(. $field:tt)+ [$index:expr]) => {
        $crate::Value::Real {
            get: |$x: &$m| $x $(. $field)+ [$index],
            set: Some(|$x: &mut $m, v: f64| {
                $x $(. $field)+ [$index] = v;
                Ok(())
            }),
            // SAFETY: the offset of the path the closure borrows (`Place::__element`).
            place: Some(const {
                const INDEX: usize = $index;
                unsafe {
                    $crate::variables::Place::<$m>::__element(
                        ::core::mem::offset_of!($m, $($field).+),
                        |$x: &$m| &$x $(. $field)+,
                        INDEX,
                    )
                }
            }),
            place_co_simulation_only: false,
        }
    };
    ($m:ty, |$x:ident| $base:ident $(. $field:tt)+) => {
        $crate::Value::Real {
            get: |$x: &$m| $x $(. $field)+,
            set: Some(|$x: &mut $m, v: f64| {
                $x $(. $field)+ = v;
                Ok(())
            }),
            // SAFETY: the offset of the path the closure borrows (`Place::__field`).
            place: Some(const {
                unsafe {
                    $crate::variables::Place::<$m>::__field(
                        ::core::mem::offset_of!($m, $($field).+),
                        |$x: &$m| &$x $(. $field)+,
                    )
                }
            }),
            place_co_simulation_only: false,
        }
    };
}

/// `integer!(Model, |m| m.place)`, like [`real!`](crate::real!).
#[macro_export]
macro_rules! integer {
    ($m:ty, |$x:ident| $place:expr) => {
        $crate::Value::Integer {
            get: |$x: &$m| $place,
            set: Some(|$x: &mut $m, v: i32| {
                $place = v;
                Ok(())
            }),
        }
    };
}

/// `boolean!(Model, |m| m.place)`, like [`real!`](crate::real!).
#[macro_export]
macro_rules! boolean {
    ($m:ty, |$x:ident| $place:expr) => {
        $crate::Value::Boolean {
            get: |$x: &$m| $place,
            set: Some(|$x: &mut $m, v: bool| {
                $place = v;
                Ok(())
            }),
        }
    };
}

/// The continuous states of a table (Model Exchange): `(state, derivative)` index pairs into
/// `vars`, in the order of the derivative variables, which is the order of the state vector.
/// Refuses a derivative that names no variable, a state named twice, and derivatives or
/// states that are not continuous Real variables, or a derivative that can be set.
pub fn continuous_states<M>(vars: &[Variable<M>]) -> Result<Vec<(usize, usize)>, String> {
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for (j, d) in vars.iter().enumerate() {
        let Some(state) = d.derivative_of else {
            continue;
        };
        let what = format!("derivative `{}` of `{state}`", d.name);
        let i = vars
            .iter()
            .position(|v| v.name == state)
            .ok_or_else(|| format!("{what}: `{state}` is not a variable"))?;
        if pairs.iter().any(|&(s, _)| s == i) {
            return Err(format!("{what}: `{state}` has a derivative already"));
        }
        let continuous_real = |v: &Variable<M>| {
            v.var_type() == VarType::Real && v.variability == Variability::Continuous
        };
        if !continuous_real(d) || !continuous_real(&vars[i]) {
            return Err(format!(
                "{what}: a state and its derivative are continuous Real variables"
            ));
        }
        if d.value.has_setter()
            || !matches!(d.causality, Causality::Local | Causality::Output)
            || d.initial != Some(Initial::Calculated)
        {
            return Err(format!(
                "{what}: a derivative is a calculated local or output without a setter"
            ));
        }
        pairs.push((i, j));
    }
    Ok(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Inner {
        _flag: u8,
        k: f64,
        r: [f64; 3],
    }

    struct Pair(f64, f64);

    struct M {
        _n: u16,
        a: f64,
        inner: Inner,
        pair: Pair,
        _tail: u8,
    }

    const I: usize = 2;
    const A: Value<M> = real!(M, |m| m.a);
    const K: Value<M> = real!(M, |m| m.inner.k);
    const R0: Value<M> = real!(M, |m| m.inner.r[0]);
    const RI: Value<M> = real!(M, |m| m.inner.r[I]);
    const P0: Value<M> = real!(M, |m| m.pair.0);
    const P1: Value<M> = real!(M, |m| m.pair.1);

    fn model() -> M {
        M {
            _n: 0,
            a: 1.0,
            inner: Inner {
                _flag: 0,
                k: 2.0,
                r: [3.0, 4.0, 5.0],
            },
            pair: Pair(-8.0, 6.0),
            _tail: 0,
        }
    }

    fn place(value: &Value<M>) -> Place<M> {
        match value {
            Value::Real {
                place: Some(place), ..
            } => *place,
            _ => panic!("no place"),
        }
    }

    /// The offset `real!` computes is where the field lies: the field's address minus the
    /// model's, taken from a value of the model; and the getter and setter reach that field.
    #[test]
    fn the_offsets_are_the_fields_addresses() {
        let mut m = model();
        let base = &m as *const M as usize;
        let at = |field: &f64| field as *const f64 as usize - base;
        let cases: [(&Value<M>, usize, f64); 6] = [
            (&A, at(&m.a), 1.0),
            (&K, at(&m.inner.k), 2.0),
            (&R0, at(&m.inner.r[0]), 3.0),
            (&RI, at(&m.inner.r[2]), 5.0),
            (&P0, at(&m.pair.0), -8.0),
            (&P1, at(&m.pair.1), 6.0),
        ];
        for (i, (value, offset, start)) in cases.into_iter().enumerate() {
            assert_eq!(place(value).offset(), offset, "case {i}");
            let Value::Real {
                get,
                set: Some(set),
                ..
            } = value
            else {
                panic!("case {i}: no setter");
            };
            assert_eq!(get(&m), start, "case {i}");
            set(&mut m, -start).expect("set");
            // SAFETY: `offset` is the offset of an `f64` field of `m`, from its addresses.
            let stored = unsafe { *((&m as *const M as *const u8).add(offset) as *const f64) };
            assert_eq!(stored, -start, "case {i}");
        }
    }

    /// `real_checked_in_model_exchange` keeps the place and getter of the `real!` it takes,
    /// with the checking setter, for Co-Simulation only.
    #[test]
    fn a_checked_input_keeps_its_place() {
        fn check(m: &mut M, x: f64) -> SetResult {
            if x < 0.0 {
                return Err("negative".into());
            }
            m.inner.k = x;
            Ok(())
        }
        const CHECKED: Value<M> = Value::real_checked_in_model_exchange(K, check);
        let Value::Real {
            get,
            set: Some(set),
            place: Some(p),
            place_co_simulation_only: true,
        } = CHECKED
        else {
            panic!("not a checked input with a place");
        };
        assert_eq!(p.offset(), place(&K).offset());
        let mut m = model();
        assert_eq!(set(&mut m, -1.0), Err("negative".to_string()));
        assert_eq!(set(&mut m, 7.0), Ok(()));
        assert_eq!(get(&m), 7.0);
    }

    /// The checks of `Place::from_offset`: inside the model and aligned.
    #[test]
    fn a_place_outside_the_model_or_unaligned_is_refused() {
        let size = std::mem::size_of::<M>();
        // SAFETY (all three): only the checks run; no place is used.
        let last = unsafe { Place::<M>::from_offset(size - 8) };
        assert_eq!(last.offset(), size - 8);
        for offset in [size - 7, size, 4, usize::MAX] {
            let refused = std::panic::catch_unwind(|| unsafe { Place::<M>::from_offset(offset) });
            assert!(refused.is_err(), "offset {offset}");
        }
        // A model too small for an f64 has no place at all.
        let refused = std::panic::catch_unwind(|| unsafe { Place::<u32>::from_offset(0) });
        assert!(refused.is_err());
    }
}
