//! The slaves with their exchange buffers and the routes between them: what the algorithms
//! step. The transfer of values ([`Coupling::feed`]) and the two kinds of step (Jacobi and
//! Gauss–Seidel) are here, once, for every algorithm and for any [`Slave`].

use fmi2_import::{FmuError, StepOutcome, VariableType};

use crate::connections::{ExternalRoute, Layout, Route};
use crate::error::RunError;
use crate::input::InputTable;
use crate::slave::{Batch, Slave};

pub(crate) struct Coupling<'a, S: Slave> {
    // Slaves first: dropped (freed) before anything they might point into.
    pub(crate) slaves: Vec<S>,
    /// Read after every step: the outputs that feed connections or are observed.
    pub(crate) outputs: Vec<Batch>,
    /// Written before every step: the connected inputs.
    pub(crate) inputs: Vec<Batch>,
    /// Read only when a row is recorded: observed variables that feed no connection.
    pub(crate) observed: Vec<Batch>,
    /// routes[s]: the values copied into slave s's inputs.
    routes: Vec<Vec<Route>>,
    external: Vec<Vec<ExternalRoute>>,
    table: Option<&'a InputTable>,
    /// The Gauss–Seidel stepping order.
    pub(crate) order: Vec<usize>,
    /// (slave, index) of the Real outputs that feed connections: the adaptive error norm.
    pub(crate) coupled: Vec<(usize, usize)>,
}

impl<'a, S: Slave> Coupling<'a, S> {
    /// The slaves (in declaration order) wired as `layout` says, stepped in `order` by
    /// Gauss–Seidel; the layout's buffers move into the coupling.
    pub(crate) fn new(
        slaves: Vec<S>,
        layout: &mut Layout,
        table: Option<&'a InputTable>,
        order: Vec<usize>,
    ) -> Self {
        Coupling {
            slaves,
            outputs: std::mem::take(&mut layout.outputs),
            inputs: std::mem::take(&mut layout.inputs),
            observed: std::mem::take(&mut layout.observed),
            routes: std::mem::take(&mut layout.routes),
            external: std::mem::take(&mut layout.external),
            table,
            order,
            coupled: std::mem::take(&mut layout.coupled),
        }
    }

    /// An FMI call of slave `s` at `t` failed. The rows are counted by the execution, which
    /// fills them in (`RunError::after_rows`).
    pub(crate) fn fmu_error(&self, t: f64, s: usize, error: FmuError) -> RunError {
        RunError::Fmu {
            time: t,
            component: self.slaves[s].name().to_string(),
            error,
            rows: 0,
        }
    }

    /// Copies the current outputs (and the input table at `t`) into slave `s`'s inputs.
    pub(crate) fn feed(&mut self, s: usize, t: f64) {
        for r in &self.routes[s] {
            if r.ty == VariableType::Real {
                // The common case, without the conversions through f64 of `Batch::get/set`.
                let mut value = self.outputs[r.from_slave].real[r.from_index];
                if let Some(t) = r.transformation {
                    value = t.factor * value + t.offset;
                }
                self.inputs[s].real[r.to_index] = value;
            } else {
                let value = self.outputs[r.from_slave].get(r.ty, r.from_index);
                self.inputs[s].set(r.ty, r.to_index, value);
            }
        }
        if let Some(table) = self.table {
            for r in &self.external[s] {
                let mut value = table.value(r.column, t, r.ty == VariableType::Real);
                if let Some(tr) = r.transformation {
                    value = tr.factor * value + tr.offset;
                }
                self.inputs[s].set(r.ty, r.to_index, value);
            }
        }
    }

    pub(crate) fn set_inputs(&mut self, s: usize, t: f64) -> Result<(), RunError> {
        self.slaves[s]
            .set_values(&self.inputs[s])
            .map_err(|e| self.fmu_error(t, s, e))
    }

    pub(crate) fn get_outputs(&mut self, s: usize, t: f64) -> Result<(), RunError> {
        self.slaves[s]
            .get_values(&mut self.outputs[s])
            .map_err(|e| self.fmu_error(t, s, e))
    }

    pub(crate) fn get_observed(&mut self, s: usize, t: f64) -> Result<(), RunError> {
        self.slaves[s]
            .get_values(&mut self.observed[s])
            .map_err(|e| self.fmu_error(t, s, e))
    }

    fn do_step(&mut self, s: usize, t: f64, h: f64, no_prior: bool) -> Result<bool, RunError> {
        match self.slaves[s].do_step(t, h, no_prior) {
            Ok(StepOutcome::Completed) => Ok(true),
            Ok(StepOutcome::Discarded) => Ok(false),
            Err(e) => Err(self.fmu_error(t, s, e)),
        }
    }

    /// One Jacobi step from t: all inputs from the outputs at t, then all slaves step in
    /// declaration order. Returns the first slave that discarded the step, if one did; then
    /// no outputs are read (a slave in FMI's stepFailed state answers no fmi2Get).
    pub(crate) fn jacobi_step(
        &mut self,
        t: f64,
        h: f64,
        no_set_state_prior: bool,
    ) -> Result<Option<usize>, RunError> {
        for s in 0..self.slaves.len() {
            self.feed(s, t);
        }
        for s in 0..self.slaves.len() {
            self.set_inputs(s, t)?;
        }
        let mut discarded = None;
        for s in 0..self.slaves.len() {
            if !self.do_step(s, t, h, no_set_state_prior)? {
                discarded = discarded.or(Some(s));
            }
        }
        if discarded.is_some() {
            return Ok(discarded);
        }
        for s in 0..self.slaves.len() {
            self.get_outputs(s, t)?;
        }
        Ok(None)
    }

    /// One Gauss–Seidel step from t in `order`: each slave takes the outputs of those before
    /// it at t + h, of those after it at t. Returns the slave that discarded the step, if one
    /// did; the slaves after it are not stepped.
    pub(crate) fn gauss_seidel_step(&mut self, t: f64, h: f64) -> Result<Option<usize>, RunError> {
        for k in 0..self.order.len() {
            let s = self.order[k];
            self.feed(s, t);
            self.set_inputs(s, t)?;
            if !self.do_step(s, t, h, true)? {
                return Ok(Some(s));
            }
            self.get_outputs(s, t)?;
        }
        Ok(None)
    }

    /// N Gauss–Seidel sweeps at `t` without stepping (N = number of slaves, enough to carry
    /// a value along any chain of direct dependencies): set inputs, get outputs.
    pub(crate) fn sweep(&mut self, t: f64) -> Result<(), RunError> {
        for _ in 0..self.slaves.len().max(1) {
            for k in 0..self.order.len() {
                let s = self.order[k];
                self.feed(s, t);
                self.set_inputs(s, t)?;
                self.get_outputs(s, t)?;
            }
        }
        Ok(())
    }

    pub(crate) fn save_states(&mut self, t: f64) -> Result<(), RunError> {
        for s in 0..self.slaves.len() {
            self.slaves[s]
                .save_state()
                .map_err(|e| self.fmu_error(t, s, e))?;
        }
        Ok(())
    }

    /// Restores every slave's saved state and the outputs it had then (`saved_outputs`).
    pub(crate) fn restore_states(
        &mut self,
        t: f64,
        saved_outputs: &[Batch],
    ) -> Result<(), RunError> {
        for (s, saved) in saved_outputs.iter().enumerate() {
            self.slaves[s]
                .restore_state()
                .map_err(|e| self.fmu_error(t, s, e))?;
            self.outputs[s].copy_values_from(saved);
        }
        Ok(())
    }
}
