//! The Model Exchange functions of one instance (FMI 2.0 section 3.2), in safe Rust: the
//! unsafe edge ([`crate::ffi`]) has checked the state machine ([`crate::machine`] masks) and
//! turned the C arrays into slices before these run.
//!
//! The states are read through the getters of the variable table (the variables
//! [`Variable::derivative_of`](crate::Variable::derivative_of) pairs), so the state vector, the
//! XML and the values the importer reads by value reference are one declaration; the
//! derivatives come from one evaluation of the model's flow map
//! ([`ModelExchange::derivatives`]), which agrees with their getters.

use fmi2::fmi2Status;

use crate::instance::Instance;
use crate::logging::Category;
use crate::machine::{Function, MachineState};
use crate::variables::Value;
use crate::{EventUpdate, ModelExchange};

impl<M: ModelExchange> Instance<M> {
    /// The number of continuous states (`nx`).
    pub fn number_of_states(&self) -> usize {
        self.states.len()
    }

    /// The number of event indicators (`ni`).
    pub fn number_of_event_indicators(&self) -> usize {
        M::MODEL_EXCHANGE.map_or(0, |me| me.number_of_event_indicators)
    }

    fn check_len(&mut self, f: Function, what: &str, given: usize, expected: usize) -> bool {
        if given == expected {
            return true;
        }
        self.fail(
            f,
            &format!("{what} = {given}, but the model has {expected} (see modelDescription.xml)"),
        );
        false
    }

    /// Reads variable `index` of the table (a Real, checked by `continuous_states`).
    fn read_real(&self, index: usize) -> f64 {
        match &M::VARIABLES[index].value {
            Value::Real { get, .. } => get(&self.snapshot.model),
            _ => f64::NAN,
        }
    }

    pub fn set_time(&mut self, t: f64) -> fmi2Status {
        let f = Function::SetTime;
        if !t.is_finite() {
            return self.fail(f, &format!("time = {t} is not finite"));
        }
        if t < self.snapshot.start_time {
            return self.fail(
                f,
                &format!(
                    "time = {t} is before startTime = {}",
                    self.snapshot.start_time
                ),
            );
        }
        self.snapshot.time = t;
        self.snapshot.last_successful_time = t;
        self.snapshot.model.set_time(t);
        fmi2Status::fmi2OK
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> fmi2Status {
        let f = Function::SetContinuousStates;
        if !self.check_len(f, "nx", x.len(), self.number_of_states()) {
            return fmi2Status::fmi2Error;
        }
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            let name = M::VARIABLES[self.states[k].0].name;
            return self.fail(f, &format!("x[{k}] (`{name}`) = {} is not finite", x[k]));
        }
        match self.snapshot.model.set_continuous_states(x) {
            Ok(()) => fmi2Status::fmi2OK,
            Err(reason) => self.fail(f, &reason),
        }
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> fmi2Status {
        let f = Function::GetContinuousStates;
        if !self.check_len(f, "nx", x.len(), self.number_of_states()) {
            return fmi2Status::fmi2Error;
        }
        for (k, &(s, _)) in self.states.iter().enumerate() {
            x[k] = self.read_real(s);
        }
        fmi2Status::fmi2OK
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> fmi2Status {
        let f = Function::GetDerivatives;
        if !self.check_len(f, "nx", dx.len(), self.number_of_states()) {
            return fmi2Status::fmi2Error;
        }
        self.snapshot.model.derivatives(dx);
        fmi2Status::fmi2OK
    }

    pub fn get_nominals(&mut self, nominal: &mut [f64]) -> fmi2Status {
        let f = Function::GetNominalsOfContinuousStates;
        if !self.check_len(f, "nx", nominal.len(), self.number_of_states()) {
            return fmi2Status::fmi2Error;
        }
        self.snapshot.model.nominals(nominal);
        fmi2Status::fmi2OK
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> fmi2Status {
        let f = Function::GetEventIndicators;
        if !self.check_len(f, "ni", z.len(), self.number_of_event_indicators()) {
            return fmi2Status::fmi2Error;
        }
        self.snapshot.model.event_indicators(z);
        fmi2Status::fmi2OK
    }

    pub fn enter_event_mode(&mut self) -> fmi2Status {
        self.snapshot.machine = MachineState::EventMode;
        fmi2Status::fmi2OK
    }

    pub fn enter_continuous_time_mode(&mut self) -> fmi2Status {
        self.snapshot.machine = MachineState::ContinuousTimeMode;
        fmi2Status::fmi2OK
    }

    /// `fmi2NewDiscreteStates`: one event iteration at the current time.
    pub fn new_discrete_states(&mut self) -> Result<EventUpdate, fmi2Status> {
        let f = Function::NewDiscreteStates;
        let t = self.snapshot.time;
        match self.snapshot.model.update_discrete_states(t) {
            Ok(update) => {
                if let Some(next) = update.next_event_time {
                    if !(next.is_finite() && next > t) {
                        return Err(self.fail(
                            f,
                            &format!("the model's next time event {next} is not after t = {t}"),
                        ));
                    }
                }
                if update.values_of_continuous_states_changed && self.logs(Category::Events) {
                    self.log(
                        fmi2Status::fmi2OK,
                        Category::Events,
                        &format!("fmi2NewDiscreteStates: the states jumped at t = {t}"),
                    );
                }
                Ok(update)
            }
            Err(reason) => Err(self.fail(f, &format!("event at t = {t}: {reason}"))),
        }
    }
}
