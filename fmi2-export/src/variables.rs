//! The one declaration of a model's variables.
//!
//! Each model lists its variables once, as a `const` table of [`Variable`]s. Everything else
//! about a variable comes from that entry: its value reference, its `<ScalarVariable>` element,
//! its unit definition, its place in `<ModelStructure>`, and the getter and setter that
//! `fmi2GetReal`/`fmi2SetReal`/... dispatch to. Start values are not written in the table: they
//! are read through the getter from a freshly instantiated model, so the XML cannot disagree
//! with what the binary starts from.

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

/// Type, getter and optional setter of a variable. Plain function pointers, so a table is a
/// `const` and costs nothing at run time.
pub enum Value<M> {
    Real {
        get: fn(&M) -> f64,
        set: Option<fn(&mut M, f64) -> SetResult>,
        /// For a Real that is a plain field of the model, read and written with no side
        /// effect ([`real!`]): the field itself. The instance turns it into the field's offset
        /// at instantiation, so that `fmi2SetReal`/`fmi2GetReal` move the value by one load
        /// and one store instead of an indirect call (a setter with side effects or a check
        /// leaves it `None` and is called).
        place: Option<fn(&mut M) -> &mut f64>,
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

    /// A Real input that a Co-Simulation instance stores in `place` (a field path, as in
    /// [`real!`]) and a Model Exchange instance sets through `set`, which may check the value
    /// there (Model Exchange has no step at which to check inputs). `set` must do nothing in
    /// a Co-Simulation instance but store the value in `place`.
    pub const fn real_checked_in_model_exchange(
        get: fn(&M) -> f64,
        set: fn(&mut M, f64) -> SetResult,
        place: fn(&mut M) -> &mut f64,
    ) -> Self {
        Self::Real {
            get,
            set: Some(set),
            place: Some(place),
            place_co_simulation_only: true,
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

/// `real!(Model, |m| m.place)`: a Real read from and written to a place of the model.
/// Read-only variables use [`Value::real`] and friends instead.
///
/// `place` is a field path of the model (fields and constant array indices, no method call,
/// no pointer or `Box` on the way): the instance reads and writes it at its offset in the
/// model, taken once at instantiation. A place outside the model's own bytes (behind a
/// pointer) is found at instantiation and goes through the setter instead.
#[macro_export]
macro_rules! real {
    ($m:ty, |$x:ident| $place:expr) => {
        $crate::Value::Real {
            get: |$x: &$m| $place,
            set: Some(|$x: &mut $m, v: f64| {
                $place = v;
                Ok(())
            }),
            place: Some(|$x: &mut $m| &mut $place),
            place_co_simulation_only: false,
        }
    };
}

/// `integer!(Model, |m| m.place)`, like [`real!`].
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

/// `boolean!(Model, |m| m.place)`, like [`real!`].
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
