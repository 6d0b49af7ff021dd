//! Test support for the Model Exchange interface (feature `testing`): the table of the ME
//! functions, an instance instantiated as `fmi2ModelExchange`, the ME state-machine checks every
//! ME FMU of this layer must pass, and a small reference importer (classical RK4 with event
//! location by bisection on the event indicators) for tests in Rust.
//!
//! Everything goes through the exported `extern "C"` functions, as a host would.
#![allow(clippy::missing_safety_doc, clippy::not_unsafe_ptr_arg_deref)]

use std::ffi::CString;
use std::ptr;

use fmi2::*;

use crate::testing::{known, Api, Recorder, Slave};
use crate::variables::{continuous_states, Causality, VarType, Variability};
use crate::{Model, ModelExchange};

/// The Model Exchange functions of an FMU exported with `export_fmu!(M, ModelExchange)`.
#[derive(Clone, Copy)]
pub struct MeApi {
    pub set_time: fmi2SetTimeTYPE,
    pub set_continuous_states: fmi2SetContinuousStatesTYPE,
    pub get_derivatives: fmi2GetDerivativesTYPE,
    pub get_event_indicators: fmi2GetEventIndicatorsTYPE,
    pub get_continuous_states: fmi2GetContinuousStatesTYPE,
    pub get_nominals_of_continuous_states: fmi2GetNominalsOfContinuousStatesTYPE,
    pub enter_event_mode: fmi2EnterEventModeTYPE,
    pub new_discrete_states: fmi2NewDiscreteStatesTYPE,
    pub enter_continuous_time_mode: fmi2EnterContinuousTimeModeTYPE,
    pub completed_integrator_step: fmi2CompletedIntegratorStepTYPE,
}

/// `fmu_me_api!(my_fmu_crate)`: the [`MeApi`] of an FMU crate that invoked
/// `export_fmu!(M, ModelExchange)`.
#[macro_export]
macro_rules! fmu_me_api {
    ($krate:tt) => {{
        use $krate::fmi2_functions as f;
        $crate::testing_me::MeApi {
            set_time: f::fmi2SetTime,
            set_continuous_states: f::fmi2SetContinuousStates,
            get_derivatives: f::fmi2GetDerivatives,
            get_event_indicators: f::fmi2GetEventIndicators,
            get_continuous_states: f::fmi2GetContinuousStates,
            get_nominals_of_continuous_states: f::fmi2GetNominalsOfContinuousStates,
            enter_event_mode: f::fmi2EnterEventMode,
            new_discrete_states: f::fmi2NewDiscreteStates,
            enter_continuous_time_mode: f::fmi2EnterContinuousTimeMode,
            completed_integrator_step: f::fmi2CompletedIntegratorStep,
        }
    }};
}

const OK: fmi2Status = fmi2Status::fmi2OK;
const ERROR: fmi2Status = fmi2Status::fmi2Error;

/// `fmi2Instantiate` as `fmi2ModelExchange`; the [`Slave`] wrapper gives the common functions
/// (and frees the instance on drop).
pub fn instantiate<'a>(
    api: &'a Api,
    name: &str,
    guid: &str,
    rec: &Recorder,
    logging_on: bool,
) -> Option<Slave<'a>> {
    let name = CString::new(name).ok()?;
    let guid = CString::new(guid).ok()?;
    let cb = rec.callbacks();
    let c = unsafe {
        (api.instantiate)(
            name.as_ptr(),
            fmi2Type::fmi2ModelExchange,
            guid.as_ptr(),
            ptr::null(),
            &cb,
            fmi2False,
            if logging_on { fmi2True } else { fmi2False },
        )
    };
    (!c.is_null()).then_some(Slave { api, c })
}

/// The ME calls on one instance.
pub struct Me<'a, 'b> {
    pub me: &'a MeApi,
    pub s: &'a Slave<'b>,
}

/// What `fmi2NewDiscreteStates` returned.
pub type EventInfo = fmi2EventInfo;

impl Me<'_, '_> {
    pub fn set_time(&self, t: f64) -> fmi2Status {
        known(unsafe { (self.me.set_time)(self.s.c, t) })
    }
    pub fn set_states(&self, x: &[f64]) -> fmi2Status {
        known(unsafe { (self.me.set_continuous_states)(self.s.c, x.as_ptr(), x.len()) })
    }
    fn fill(
        &self,
        f: unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2StatusRaw,
        n: usize,
    ) -> Result<Vec<f64>, fmi2Status> {
        let mut out = vec![f64::NAN; n];
        match known(unsafe { f(self.s.c, out.as_mut_ptr(), n) }) {
            OK => Ok(out),
            e => Err(e),
        }
    }
    pub fn states(&self, nx: usize) -> Result<Vec<f64>, fmi2Status> {
        self.fill(self.me.get_continuous_states, nx)
    }
    pub fn derivatives(&self, nx: usize) -> Result<Vec<f64>, fmi2Status> {
        self.fill(self.me.get_derivatives, nx)
    }
    pub fn nominals(&self, nx: usize) -> Result<Vec<f64>, fmi2Status> {
        self.fill(self.me.get_nominals_of_continuous_states, nx)
    }
    pub fn indicators(&self, ni: usize) -> Result<Vec<f64>, fmi2Status> {
        self.fill(self.me.get_event_indicators, ni)
    }
    pub fn enter_event_mode(&self) -> fmi2Status {
        known(unsafe { (self.me.enter_event_mode)(self.s.c) })
    }
    pub fn enter_continuous_time_mode(&self) -> fmi2Status {
        known(unsafe { (self.me.enter_continuous_time_mode)(self.s.c) })
    }
    pub fn new_discrete_states(&self) -> Result<EventInfo, fmi2Status> {
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: -1,
            terminateSimulation: -1,
            nominalsOfContinuousStatesChanged: -1,
            valuesOfContinuousStatesChanged: -1,
            nextEventTimeDefined: -1,
            nextEventTime: f64::NAN,
        };
        match known(unsafe { (self.me.new_discrete_states)(self.s.c, &mut info) }) {
            OK => Ok(info),
            e => Err(e),
        }
    }
    pub fn completed_integrator_step(&self) -> Result<(bool, bool), fmi2Status> {
        let (mut enter, mut stop) = (-1, -1);
        match known(unsafe {
            (self.me.completed_integrator_step)(self.s.c, fmi2True, &mut enter, &mut stop)
        }) {
            OK => Ok((enter != fmi2False, stop != fmi2False)),
            e => Err(e),
        }
    }
    /// Event iteration until no further iteration is needed; the last event info.
    pub fn event_iteration(&self) -> Result<EventInfo, fmi2Status> {
        for _ in 0..1000 {
            let info = self.new_discrete_states()?;
            if info.newDiscreteStatesNeeded == fmi2False {
                return Ok(info);
            }
        }
        panic!("event iteration did not converge in 1000 iterations");
    }
}

fn nx<M: Model>() -> usize {
    continuous_states(M::VARIABLES).map_or(0, |s| s.len())
}

fn ni<M: Model>() -> usize {
    M::MODEL_EXCHANGE.map_or(0, |me| me.number_of_event_indicators)
}

/// `fmi2GetDerivatives` equals `fmi2GetReal` of the derivative variables (in state order)
/// bit for bit: the model's [`ModelExchange::derivatives`] and the variables' getters are two
/// ways to read one quantity (FMI 2.0 section 3.2.2). Returns the derivatives.
pub fn assert_derivatives_match_getters<M: Model>(m: &Me) -> Vec<f64> {
    let states = continuous_states(M::VARIABLES).expect("continuous states");
    let vrs: Vec<u32> = states
        .iter()
        .map(|&(_, d)| M::VARIABLES[d].value_reference)
        .collect();
    let dx = m.derivatives(states.len()).expect("fmi2GetDerivatives");
    let by_getter = m.s.get_reals(&vrs).expect("fmi2GetReal of the derivatives");
    assert_eq!(
        dx.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        by_getter.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        "fmi2GetDerivatives {dx:?} against fmi2GetReal of the derivative variables {by_getter:?}"
    );
    dx
}

/// The Model Exchange conformance checks, the counterpart of [`crate::testing::check_state_machine`]:
/// every ME function refused (`fmi2Error` and a message naming it and the reason) outside the
/// states of FMI 2.0 section 3.2.3 (instantiated, initializationMode, terminated, and the
/// mutating ones in the error state, where the state, derivative and indicator getters still
/// answer), on a Co-Simulation instance, with a wrong array length or a NULL array; an output
/// or a fixed parameter set in event mode and a tunable parameter set in continuous-time mode
/// refused (the tunable one accepted in event mode); the Co-Simulation functions refused on a
/// Model Exchange instance; an FMU state of one interface refused by the other; and the legal
/// sequence instantiated -> initialization -> event mode -> continuous-time mode -> event mode
/// -> terminated accepted. The instance is reset after each refused call.
pub fn check_state_machine<M: ModelExchange>(api: &Api, me: &MeApi) {
    let guid = crate::description::guid::<M>().expect("guid");
    let rec = Recorder::new();
    let (nx, ni) = (nx::<M>(), ni::<M>());
    let s = instantiate(api, "me", &guid, &rec, false).expect("instantiate as ModelExchange");
    let m = Me { me, s: &s };
    let refused = |status: fmi2Status, needles: &[&str]| {
        assert_eq!(status, ERROR, "expected fmi2Error for {needles:?}");
        rec.expect_error(needles);
        assert_eq!(s.reset(), OK, "fmi2Reset after an error");
    };
    let err = |r: Result<Vec<f64>, fmi2Status>| r.err().unwrap_or(OK);
    let illegal = "illegal call sequence";

    // Instantiated: only the nominals may be read.
    assert_eq!(m.nominals(nx).map(|v| v.len()), Ok(nx));
    refused(m.set_time(0.0), &["fmi2SetTime", illegal, "instantiated"]);
    refused(
        m.set_states(&vec![0.0; nx]),
        &["fmi2SetContinuousStates", illegal],
    );
    refused(err(m.derivatives(nx)), &["fmi2GetDerivatives", illegal]);
    refused(err(m.indicators(ni)), &["fmi2GetEventIndicators", illegal]);
    refused(err(m.states(nx)), &["fmi2GetContinuousStates", illegal]);
    refused(m.enter_event_mode(), &["fmi2EnterEventMode", illegal]);
    refused(
        m.new_discrete_states().err().unwrap_or(OK),
        &["fmi2NewDiscreteStates", illegal],
    );
    refused(
        m.enter_continuous_time_mode(),
        &["fmi2EnterContinuousTimeMode", illegal],
    );
    refused(
        m.completed_integrator_step().err().unwrap_or(OK),
        &["fmi2CompletedIntegratorStep", illegal],
    );

    // Initialization mode: no Model Exchange function but the nominals (FMI 2.0 section 3.2.3;
    // the derivatives and indicators follow only in event mode).
    let to_init = || {
        assert_eq!(s.setup(0.0), OK);
        assert_eq!(s.enter_init(), OK);
    };
    to_init();
    refused(
        m.set_time(0.0),
        &["fmi2SetTime", illegal, "initializationMode"],
    );
    let in_init = "initializationMode";
    let calls: [(&str, &dyn Fn() -> fmi2Status); 8] = [
        ("fmi2SetContinuousStates", &|| m.set_states(&vec![0.0; nx])),
        ("fmi2GetDerivatives", &|| err(m.derivatives(nx))),
        ("fmi2GetEventIndicators", &|| err(m.indicators(ni))),
        ("fmi2GetContinuousStates", &|| err(m.states(nx))),
        ("fmi2EnterEventMode", &|| m.enter_event_mode()),
        ("fmi2NewDiscreteStates", &|| {
            m.new_discrete_states().err().unwrap_or(OK)
        }),
        ("fmi2EnterContinuousTimeMode", &|| {
            m.enter_continuous_time_mode()
        }),
        ("fmi2CompletedIntegratorStep", &|| {
            m.completed_integrator_step().err().unwrap_or(OK)
        }),
    ];
    for (name, call) in calls {
        to_init();
        refused(call(), &[name, illegal, in_init]);
    }
    let init = || {
        assert_eq!(s.init(0.0), OK);
    };

    // Event mode, right after fmi2ExitInitializationMode.
    init();
    refused(
        s.do_step(0.0, 1.0),
        &["fmi2DoStep", "other interface", "Model Exchange"],
    );
    init();
    refused(
        m.set_states(&vec![0.0; nx]),
        &["fmi2SetContinuousStates", illegal, "eventMode"],
    );
    init();
    refused(
        m.completed_integrator_step().err().unwrap_or(OK),
        &["fmi2CompletedIntegratorStep", illegal, "eventMode"],
    );
    init();
    refused(m.set_time(f64::NAN), &["fmi2SetTime", "not finite"]);
    init();
    refused(m.set_time(-1.0), &["fmi2SetTime", "before startTime"]);
    init();
    refused(
        err(m.derivatives(nx + 1)),
        &["fmi2GetDerivatives", &format!("nx = {}", nx + 1)],
    );
    init();
    refused(
        err(m.indicators(ni + 1)),
        &["fmi2GetEventIndicators", &format!("ni = {}", ni + 1)],
    );
    init();
    refused(
        known(unsafe { (me.get_derivatives)(s.c, ptr::null_mut(), nx.max(1)) }),
        &["fmi2GetDerivatives", "NULL"],
    );
    init();
    refused(
        known(unsafe { (me.new_discrete_states)(s.c, ptr::null_mut()) }),
        &["fmi2NewDiscreteStates", "NULL"],
    );
    // Every array argument NULL, with the model's length (a NULL array of length 0 is legal).
    let null_arrays: [(&str, usize, &dyn Fn() -> fmi2StatusRaw); 4] = [
        ("fmi2GetEventIndicators", ni, &|| unsafe {
            (me.get_event_indicators)(s.c, ptr::null_mut(), ni)
        }),
        ("fmi2GetContinuousStates", nx, &|| unsafe {
            (me.get_continuous_states)(s.c, ptr::null_mut(), nx)
        }),
        ("fmi2GetNominalsOfContinuousStates", nx, &|| unsafe {
            (me.get_nominals_of_continuous_states)(s.c, ptr::null_mut(), nx)
        }),
        ("fmi2SetContinuousStates", nx, &|| unsafe {
            (me.set_continuous_states)(s.c, ptr::null(), nx)
        }),
    ];
    for (name, n, call) in null_arrays {
        if n == 0 {
            continue;
        }
        init();
        if name == "fmi2SetContinuousStates" {
            m.event_iteration().expect("event iteration");
            assert_eq!(m.enter_continuous_time_mode(), OK);
        }
        refused(known(call()), &[name, "NULL"]);
    }
    // Variables that may not be set in event mode (FMI 2.0 section 3.2.3: inputs and tunable
    // parameters only): an output, a fixed parameter.
    if let Some(out) = M::VARIABLES
        .iter()
        .find(|v| v.causality == Causality::Output && v.var_type() == VarType::Real)
    {
        init();
        refused(
            known(unsafe { (api.set_real)(s.c, &out.value_reference, 1, &1.0) }),
            &["fmi2SetReal", out.name, "may not be set", "eventMode"],
        );
    }
    if let Some(p) = M::VARIABLES.iter().find(|v| {
        v.causality == Causality::Parameter
            && v.variability == Variability::Fixed
            && v.var_type() == VarType::Real
    }) {
        init();
        refused(
            known(unsafe { (api.set_real)(s.c, &p.value_reference, 1, &1.0) }),
            &["fmi2SetReal", p.name, "may not be set", "eventMode"],
        );
    }
    // The error state (after a refused call, without fmi2Reset): the getters of the states,
    // derivatives and indicators still answer; nothing else of Model Exchange does.
    init();
    assert_eq!(m.set_time(f64::NAN), ERROR);
    rec.expect_error(&["fmi2SetTime", "not finite"]);
    assert_eq!(
        m.states(nx).map(|x| x.len()),
        Ok(nx),
        "states in the error state"
    );
    assert_eq!(m.derivatives(nx).map(|x| x.len()), Ok(nx));
    assert_eq!(m.indicators(ni).map(|x| x.len()), Ok(ni));
    assert_eq!(m.set_time(0.0), ERROR);
    rec.expect_error(&["fmi2SetTime", illegal, "error"]);
    assert_eq!(m.enter_event_mode(), ERROR);
    rec.expect_error(&["fmi2EnterEventMode", illegal, "error"]);
    assert_eq!(s.reset(), OK, "fmi2Reset leaves the error state");

    init();
    let first = m
        .event_iteration()
        .expect("event iteration after initialization");
    assert_eq!(first.terminateSimulation, fmi2False);
    assert_eq!(m.derivatives(nx).map(|d| d.len()), Ok(nx));
    assert_eq!(m.indicators(ni).map(|z| z.len()), Ok(ni));
    let x0 = m.states(nx).expect("states in event mode");
    // An FMU state saved in event mode cannot be continued by a Co-Simulation instance.
    let saved = s.get_state().expect("fmi2GetFMUstate in eventMode");
    let bytes = s.serialize(saved).expect("serialize in eventMode");
    {
        let cs = Slave::instantiate(api, "cs", &guid, &rec, false).expect("CS instance");
        assert_eq!(
            cs.deserialize(&bytes).err().unwrap_or(OK),
            ERROR,
            "a CS instance refuses a state saved in eventMode"
        );
        rec.expect_error(&["fmi2DeSerializeFMUstate", "other interface"]);
        // And the ME functions are refused on it whatever its state.
        assert_eq!(cs.reset(), OK);
        assert_eq!(cs.init(0.0), OK);
        let on_cs = Me { me, s: &cs };
        assert_eq!(on_cs.set_time(0.0), ERROR);
        rec.expect_error(&["fmi2SetTime", "other interface", "Co-Simulation"]);
    }

    // Continuous-time mode.
    assert_eq!(m.enter_continuous_time_mode(), OK);
    refused(
        m.new_discrete_states().err().unwrap_or(OK),
        &["fmi2NewDiscreteStates", illegal, "continuousTimeMode"],
    );
    let to_ct = || {
        init();
        m.event_iteration().expect("event iteration");
        assert_eq!(m.enter_continuous_time_mode(), OK);
    };
    to_ct();
    refused(
        m.enter_continuous_time_mode(),
        &["fmi2EnterContinuousTimeMode", illegal, "continuousTimeMode"],
    );
    to_ct();
    if nx > 0 {
        refused(
            m.set_states(&vec![0.0; nx + 1]),
            &["fmi2SetContinuousStates", &format!("nx = {}", nx + 1)],
        );
        to_ct();
        let mut bad = x0.clone();
        bad[0] = f64::NAN;
        refused(
            m.set_states(&bad),
            &["fmi2SetContinuousStates", "not finite"],
        );
        to_ct();
    }
    // A discrete input may not change in continuous-time mode (FMI 2.0 section 3.2.3).
    if let Some(v) = M::VARIABLES
        .iter()
        .find(|v| v.causality == Causality::Input && v.var_type() == VarType::Integer)
    {
        refused(
            known(unsafe { (api.set_integer)(s.c, &v.value_reference, 1, &0) }),
            &["fmi2SetInteger", v.name, "continuousTimeMode"],
        );
        to_ct();
    }
    // A tunable parameter changes in event mode only (FMI 2.0 section 3.2.3).
    if let Some(p) = M::VARIABLES.iter().find(|v| {
        v.causality == Causality::Parameter
            && v.variability == Variability::Tunable
            && v.var_type() == VarType::Real
    }) {
        let vr = p.value_reference;
        let mut value = f64::NAN;
        assert_eq!(
            known(unsafe { (api.get_real)(s.c, &vr, 1, &mut value) }),
            OK
        );
        refused(
            known(unsafe { (api.set_real)(s.c, &vr, 1, &value) }),
            &[
                "fmi2SetReal",
                p.name,
                "may not be set",
                "continuousTimeMode",
            ],
        );
        init();
        assert_eq!(
            known(unsafe { (api.set_real)(s.c, &vr, 1, &value) }),
            OK,
            "`{}` in eventMode",
            p.name
        );
        m.event_iteration().expect("event iteration");
        assert_eq!(m.enter_continuous_time_mode(), OK);
    }
    // The legal sequence: set time and states, read back, step completed, event mode, end.
    assert_eq!(m.set_time(0.5), OK);
    assert_eq!(m.set_states(&x0), OK);
    let back = m.states(nx).expect("states");
    assert_eq!(
        back.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        x0.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        "fmi2GetContinuousStates returns what fmi2SetContinuousStates set"
    );
    // fmi2GetDerivatives and fmi2GetReal of the derivative variables agree bit for bit, at
    // the state set and at a state moved off it.
    assert_derivatives_match_getters::<M>(&m);
    if nx > 0 {
        let moved: Vec<f64> = x0.iter().map(|v| 1.01 * v + 0.01).collect();
        assert_eq!(m.set_states(&moved), OK);
        assert_derivatives_match_getters::<M>(&m);
        assert_eq!(m.set_states(&x0), OK);
    }
    assert_eq!(m.completed_integrator_step(), Ok((false, false)));
    // A state saved in continuous-time mode and restored continues there.
    let saved_ct = s
        .get_state()
        .expect("fmi2GetFMUstate in continuousTimeMode");
    assert_eq!(m.enter_event_mode(), OK);
    m.event_iteration().expect("event iteration");
    assert_eq!(s.set_state(saved_ct), OK);
    assert_eq!(m.set_time(0.6), OK, "restored into continuousTimeMode");
    assert_eq!(s.free_state(saved_ct), OK);
    assert_eq!(m.enter_event_mode(), OK);
    assert_eq!(s.terminate(), OK);
    assert_eq!(err(m.derivatives(nx)), OK, "derivatives after terminate");
    refused(m.set_time(1.0), &["fmi2SetTime", illegal, "terminated"]);
    let calls: [(&str, &dyn Fn() -> fmi2Status); 4] = [
        ("fmi2SetContinuousStates", &|| m.set_states(&x0)),
        ("fmi2EnterEventMode", &|| m.enter_event_mode()),
        ("fmi2NewDiscreteStates", &|| {
            m.new_discrete_states().err().unwrap_or(OK)
        }),
        ("fmi2CompletedIntegratorStep", &|| {
            m.completed_integrator_step().err().unwrap_or(OK)
        }),
    ];
    for (name, call) in calls {
        init();
        m.event_iteration().expect("event iteration");
        assert_eq!(s.terminate(), OK);
        refused(call(), &[name, illegal, "terminated"]);
    }
    assert_eq!(s.free_state(saved), OK);
}

/// One result of [`simulate`]: the trajectory at the output times and the event times.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    pub time: Vec<f64>,
    /// The states at each output time.
    pub states: Vec<Vec<f64>>,
    /// The times of the state events that were located (after bisection).
    pub events: Vec<f64>,
}

/// A reference importer for tests: integrates an initialized ME instance (in event mode, after
/// its first event iteration) from `t0` to `t1` with classical RK4 of step `h`, locating a sign
/// change of any event indicator over a step by bisection to `event_tolerance`, then running
/// the event iteration there. Records the states every step.
pub fn simulate(
    m: &Me,
    nx: usize,
    ni: usize,
    t0: f64,
    t1: f64,
    h: f64,
    event_tolerance: f64,
) -> Result<Trajectory, fmi2Status> {
    let mut out = Trajectory::default();
    let mut t = t0;
    assert_eq!(m.enter_continuous_time_mode(), OK);
    let mut x = m.states(nx)?;
    let mut z = m.indicators(ni)?;
    out.time.push(t);
    out.states.push(x.clone());
    // The RK4 step from (t, x) by dt, leaving the instance at the end point.
    let rk4 = |t: f64, x: &[f64], dt: f64| -> Result<Vec<f64>, fmi2Status> {
        let f = |tt: f64, xx: &[f64]| -> Result<Vec<f64>, fmi2Status> {
            assert_eq!(m.set_time(tt), OK);
            assert_eq!(m.set_states(xx), OK);
            m.derivatives(nx)
        };
        let k1 = f(t, x)?;
        let y: Vec<f64> = (0..nx).map(|i| x[i] + 0.5 * dt * k1[i]).collect();
        let k2 = f(t + 0.5 * dt, &y)?;
        let y: Vec<f64> = (0..nx).map(|i| x[i] + 0.5 * dt * k2[i]).collect();
        let k3 = f(t + 0.5 * dt, &y)?;
        let y: Vec<f64> = (0..nx).map(|i| x[i] + dt * k3[i]).collect();
        let k4 = f(t + dt, &y)?;
        let x1: Vec<f64> = (0..nx)
            .map(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect();
        assert_eq!(m.set_time(t + dt), OK);
        assert_eq!(m.set_states(&x1), OK);
        Ok(x1)
    };
    let crossed = |a: &[f64], b: &[f64]| a.iter().zip(b).any(|(&p, &q)| (p > 0.0) != (q > 0.0));
    while t < t1 - 1e-12 * t1.abs().max(1.0) {
        let dt = h.min(t1 - t);
        let mut x1 = rk4(t, &x, dt)?;
        let mut z1 = m.indicators(ni)?;
        let mut t_end = t + dt;
        if crossed(&z, &z1) {
            // Bisection on the step length: the crossing lies in (lo, hi].
            let (mut lo, mut hi) = (0.0, dt);
            while hi - lo > event_tolerance {
                let mid = 0.5 * (lo + hi);
                rk4(t, &x, mid)?;
                let zm = m.indicators(ni)?;
                if crossed(&z, &zm) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            x1 = rk4(t, &x, hi)?;
            t_end = t + hi;
            assert_eq!(m.completed_integrator_step()?, (false, false));
            assert_eq!(m.enter_event_mode(), OK);
            let info = m.event_iteration()?;
            assert_eq!(m.enter_continuous_time_mode(), OK);
            if info.valuesOfContinuousStatesChanged != fmi2False {
                x1 = m.states(nx)?;
            }
            out.events.push(t_end);
            z1 = m.indicators(ni)?;
        } else {
            assert_eq!(m.completed_integrator_step()?, (false, false));
        }
        t = t_end;
        x = x1;
        z = z1;
        out.time.push(t);
        out.states.push(x.clone());
    }
    Ok(out)
}
