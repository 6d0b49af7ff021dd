//! The slaves with their exchange buffers and the routes between them: what the algorithms
//! step. The transfer of values ([`Coupling::feed`]) and the two kinds of step (Jacobi and
//! Gauss–Seidel) are here, once, for every algorithm and for any [`Slave`].

use fmi2_import::{FmuError, StepOutcome, VariableType};

use crate::connections::{ExternalRoute, Layout, Route};
use crate::error::RunError;
use crate::input::InputTable;
use crate::slave::{Batch, Calls, Slave};

/// A slave with its exchange buffers, side by side in memory: the stepping loop reaches all
/// four with one index (keeping them in separate vectors cost 1.4% more instructions per
/// Gauss–Seidel step, callgrind).
///
/// The batches' layouts, and so their lengths, are fixed when the coupling is built.
/// `Coupling::feed_all` relies on it for its unchecked indexing, and this module alone makes
/// sure of it: the batches are private fields, lent out of this module only as `&Batch` (the
/// accessors below) or as slices ([`Batch::values_mut`]), and written here by index or
/// `copy_from_slice`.
pub(crate) struct Simulator<S> {
    pub(crate) slave: S,
    /// Read after every step: the outputs that feed connections or are observed.
    outputs: Batch,
    /// Written before every step: the connected inputs.
    inputs: Batch,
    /// Read only when a row is recorded: observed variables that feed no connection.
    observed: Batch,
    /// The calls that move `inputs`, `outputs` and `observed` ([`Batch::calls`]; the
    /// batches' layout is fixed when the coupling is built, only their values change).
    set_inputs: Calls,
    get_outputs: Calls,
    get_observed: Calls,
}

impl<S> Simulator<S> {
    pub(crate) fn outputs(&self) -> &Batch {
        &self.outputs
    }

    pub(crate) fn inputs(&self) -> &Batch {
        &self.inputs
    }

    pub(crate) fn observed(&self) -> &Batch {
        &self.observed
    }
}

/// `slave.get_values` of a batch by the calls it needs (`calls` is `batch.calls()`), as
/// [`Calls::set`]: a batch of Reals, what the stepping loop reads, by one `fmi2GetReal`
/// into its slice, the others out of line, lent as slices ([`Batch::values_mut`]).
#[inline(always)]
fn get_batch<S: Slave>(calls: Calls, slave: &mut S, batch: &mut Batch) -> Result<(), FmuError> {
    match calls {
        Calls::Reals => slave.get_reals(&batch.real_vrs, &mut batch.real),
        Calls::None => Ok(()),
        Calls::All => get_all(slave, batch),
    }
}

#[cold]
#[inline(never)]
fn get_all<S: Slave>(slave: &mut S, batch: &mut Batch) -> Result<(), FmuError> {
    slave.get_values(batch.values_mut())
}

/// A connection from a Real output to a Real input without a linear transformation, what
/// nearly every connection is: Jacobi's exchange copies them all in one flat pass
/// ([`Coupling::feed_all`]).
#[derive(Debug, Clone, Copy)]
struct RealCopy {
    from_slave: u32,
    from_index: u32,
    to_slave: u32,
    to_index: u32,
}

impl RealCopy {
    /// Whether the copy reads and writes inside `simulators`' batches: what
    /// [`Coupling::feed_all`] relies on.
    fn in_range<S>(&self, simulators: &[Simulator<S>]) -> bool {
        let from = simulators.get(self.from_slave as usize);
        let to = simulators.get(self.to_slave as usize);
        from.is_some_and(|f| (self.from_index as usize) < f.outputs.real.len())
            && to.is_some_and(|t| (self.to_index as usize) < t.inputs.real.len())
    }
}

pub(crate) struct Coupling<'a, S: Slave> {
    // Slaves first: dropped (freed) before anything they might point into. Private, and
    // neither resized nor reordered after `new`, nor lent out mutably (the accessors lend
    // the slaves, `&[Simulator]`, or slices of the batches): `feed_all` relies on it.
    simulators: Vec<Simulator<S>>,
    /// routes[s]: the values copied into slave s's inputs.
    routes: Vec<Vec<Route>>,
    /// The same routes for the exchange of all slaves at once: the plain Real ones, and
    /// the others (transformed, or of another type) with the slave they feed.
    copies: Vec<RealCopy>,
    other_routes: Vec<(usize, Route)>,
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
        let buffers = layout
            .outputs
            .drain(..)
            .zip(layout.inputs.drain(..))
            .zip(layout.observed.drain(..));
        let simulators: Vec<Simulator<S>> = slaves
            .into_iter()
            .zip(buffers)
            .map(|(slave, ((outputs, inputs), observed))| Simulator {
                slave,
                set_inputs: inputs.calls(),
                get_outputs: outputs.calls(),
                get_observed: observed.calls(),
                outputs,
                inputs,
                observed,
            })
            .collect();
        let routes = std::mem::take(&mut layout.routes);
        let mut copies = Vec::new();
        let mut other_routes = Vec::new();
        for (s, slave_routes) in routes.iter().enumerate() {
            for r in slave_routes {
                let index = |i: usize| u32::try_from(i).expect("fewer than 2^32 variables");
                if r.ty == VariableType::Real && r.transformation.is_none() {
                    copies.push(RealCopy {
                        from_slave: index(r.from_slave),
                        from_index: index(r.from_index),
                        to_slave: index(s),
                        to_index: index(r.to_index),
                    });
                } else {
                    other_routes.push((s, *r));
                }
            }
        }
        // What `feed_all` relies on, checked once here (the batches keep their lengths:
        // `Simulator`).
        assert!(
            copies.iter().all(|c| c.in_range(&simulators)),
            "a connection outside the exchange buffers"
        );
        Coupling {
            simulators,
            copies,
            other_routes,
            routes,
            external: std::mem::take(&mut layout.external),
            table,
            order,
            coupled: std::mem::take(&mut layout.coupled),
        }
    }

    /// The slaves with their batches, to read.
    pub(crate) fn simulators(&self) -> &[Simulator<S>] {
        &self.simulators
    }

    pub(crate) fn slave(&self, s: usize) -> &S {
        &self.simulators[s].slave
    }

    pub(crate) fn slave_mut(&mut self, s: usize) -> &mut S {
        &mut self.simulators[s].slave
    }

    /// The slaves in declaration order.
    pub(crate) fn slaves_mut(&mut self) -> impl Iterator<Item = &mut S> {
        self.simulators
            .iter_mut()
            .map(|simulator| &mut simulator.slave)
    }

    /// The slaves, the coupling gone.
    #[cfg(test)]
    pub(crate) fn into_slaves(self) -> Vec<S> {
        self.simulators.into_iter().map(|s| s.slave).collect()
    }

    /// The Real outputs of slave `s`, to write: a slice, of the length the batch keeps.
    pub(crate) fn real_outputs_mut(&mut self, s: usize) -> (&mut S, &mut [f64]) {
        let simulator = &mut self.simulators[s];
        (&mut simulator.slave, &mut simulator.outputs.real)
    }

    /// An FMI call of slave `s` at `t` failed.
    pub(crate) fn fmu_error(&self, t: f64, s: usize, error: FmuError) -> RunError {
        failure(&self.simulators[s].slave, t, error)
    }

    /// Copies the current outputs (and the input table at `t`) into slave `s`'s inputs.
    pub(crate) fn feed(&mut self, s: usize, t: f64) {
        for r in &self.routes[s] {
            copy_route(&mut self.simulators, s, r);
        }
        if let Some(table) = self.table {
            for r in &self.external[s] {
                copy_external(&mut self.simulators[s], table, r, t);
            }
        }
    }

    /// Copies the current outputs (and the input table at `t`) into every slave's inputs, as
    /// [`Self::feed`] of each slave would, in one pass (a Jacobi step feeds all slaves from the
    /// same outputs; one call per slave cost about 40 instructions each, callgrind).
    #[inline]
    pub(crate) fn feed_all(&mut self, t: f64) {
        for c in &self.copies {
            debug_assert!(c.in_range(&self.simulators), "{c:?} outside the batches");
            // SAFETY: every index of `c` is in range: `Coupling::new` checks each copy
            // against the batches when it builds them (`RealCopy::in_range`, asserted), and
            // neither the number of simulators nor a batch's length changes from then on, by
            // this module alone: `simulators` and the batches are private, never resized or
            // swapped here, and lent out only as shared references or slices (`Simulator`,
            // `Batch::values_mut`). With the four bounds checks a connection cost 26 instructions,
            // without them 10 (callgrind, the thermoregulator's Jacobi step).
            unsafe {
                let value = *self
                    .simulators
                    .get_unchecked(c.from_slave as usize)
                    .outputs
                    .real
                    .get_unchecked(c.from_index as usize);
                *self
                    .simulators
                    .get_unchecked_mut(c.to_slave as usize)
                    .inputs
                    .real
                    .get_unchecked_mut(c.to_index as usize) = value;
            }
        }
        for (s, r) in &self.other_routes {
            copy_route(&mut self.simulators, *s, r);
        }
        if let Some(table) = self.table {
            for (s, routes) in self.external.iter().enumerate() {
                for r in routes {
                    copy_external(&mut self.simulators[s], table, r, t);
                }
            }
        }
    }

    /// The input-table columns held (not interpolated) into slave `s`'s inputs.
    pub(crate) fn held_columns(&self, s: usize) -> Vec<usize> {
        self.external[s]
            .iter()
            .filter(|r| !r.interpolate)
            .map(|r| r.column)
            .collect()
    }

    pub(crate) fn input_table(&self) -> Option<&'a InputTable> {
        self.table
    }

    pub(crate) fn set_inputs(&mut self, s: usize, t: f64) -> Result<(), RunError> {
        let simulator = &mut self.simulators[s];
        (simulator.set_inputs)
            .set(&mut simulator.slave, &simulator.inputs)
            .map_err(|e| self.fmu_error(t, s, e))
    }

    pub(crate) fn get_outputs(&mut self, s: usize, t: f64) -> Result<(), RunError> {
        let simulator = &mut self.simulators[s];
        get_batch(
            simulator.get_outputs,
            &mut simulator.slave,
            &mut simulator.outputs,
        )
        .map_err(|e| self.fmu_error(t, s, e))
    }

    pub(crate) fn get_observed(&mut self, s: usize, t: f64) -> Result<(), RunError> {
        let simulator = &mut self.simulators[s];
        get_batch(
            simulator.get_observed,
            &mut simulator.slave,
            &mut simulator.observed,
        )
        .map_err(|e| self.fmu_error(t, s, e))
    }

    /// One Jacobi step from t: every input is copied from the outputs at t first, then each
    /// slave, in declaration order, has its inputs set, steps and has its outputs read.
    /// Returns the first slave that discarded the step, if one did. From that slave on no
    /// outputs are read: FMI 2.0 section 4.2.4 allows fmi2Get* in stepFailed, but after a
    /// discard the outputs of t + h are not used (a fixed-step run ends, its rows at t; the
    /// adaptive algorithm restores the outputs it saved), and a failed read would turn the
    /// end that an fmi2Terminated discard asks for into an error. The slaves before it were
    /// read already.
    // Inlined into the loops that call it: a call per step cost 0.7% of the instructions
    // (callgrind).
    #[inline(always)]
    pub(crate) fn jacobi_step(
        &mut self,
        t: f64,
        h: f64,
        no_set_state_prior: bool,
    ) -> Result<Option<usize>, RunError> {
        // Every input is copied from the outputs at t before any call, so each slave's set,
        // step and get can follow each other in one pass (no FMU sees another's outputs
        // of t + h; one loop over the slaves, where there were three).
        self.feed_all(t);
        let mut rest = self.simulators.iter_mut().enumerate();
        while let Some((
            s,
            Simulator {
                slave,
                inputs,
                outputs,
                set_inputs,
                get_outputs,
                ..
            },
        )) = rest.next()
        {
            set_inputs
                .set(slave, inputs)
                .map_err(|e| failure(slave, t, e))?;
            match slave.do_step(t, h, no_set_state_prior) {
                Ok(StepOutcome::Completed) => {}
                // The rest out of line, so that the loop tests no flag of its own.
                Ok(StepOutcome::Discarded) => {
                    return step_unread(
                        rest.map(|(_, simulator)| simulator),
                        s,
                        t,
                        h,
                        no_set_state_prior,
                    )
                }
                Err(e) => return Err(failure(slave, t, e)),
            }
            // The outputs are those at the end of the step: a failure to read them is at
            // t + h.
            get_batch(*get_outputs, slave, outputs).map_err(|e| failure(slave, t + h, e))?;
        }
        Ok(None)
    }

    /// One Gauss–Seidel step from t in `order`: each slave takes the outputs of those before
    /// it at t + h, of those after it at t. Returns the slave that discarded the step, if one
    /// did; the slaves after it are not stepped.
    // Inlined into the fixed-step loop, as `jacobi_step` (1% of the instructions per step).
    #[inline(always)]
    pub(crate) fn gauss_seidel_step(&mut self, t: f64, h: f64) -> Result<Option<usize>, RunError> {
        for k in 0..self.order.len() {
            let s = self.order[k];
            self.feed(s, t);
            let Simulator {
                slave,
                inputs,
                outputs,
                set_inputs,
                get_outputs,
                ..
            } = &mut self.simulators[s];
            set_inputs
                .set(slave, inputs)
                .map_err(|e| failure(slave, t, e))?;
            match slave.do_step(t, h, true) {
                Ok(StepOutcome::Completed) => {}
                Ok(StepOutcome::Discarded) => return Ok(Some(s)),
                Err(e) => return Err(failure(slave, t, e)),
            }
            get_batch(*get_outputs, slave, outputs).map_err(|e| failure(slave, t + h, e))?;
        }
        Ok(None)
    }

    /// N Gauss–Seidel sweeps at `t` without stepping (N = number of slaves, enough to carry
    /// a value along any chain of direct dependencies): set inputs, get outputs.
    pub(crate) fn sweep(&mut self, t: f64) -> Result<(), RunError> {
        for _ in 0..self.simulators.len().max(1) {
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
        for s in 0..self.simulators.len() {
            self.simulators[s]
                .slave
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
            self.simulators[s]
                .slave
                .restore_state()
                .map_err(|e| self.fmu_error(t, s, e))?;
            self.simulators[s].outputs.values_mut().copy_from(saved);
        }
        Ok(())
    }
}

/// The rest of a Jacobi step after slave `discarded` discarded it ([`Coupling::jacobi_step`]):
/// the slaves after it have their inputs set and step, and are not read.
#[cold]
#[inline(never)]
fn step_unread<'a, S: Slave + 'a>(
    rest: impl Iterator<Item = &'a mut Simulator<S>>,
    discarded: usize,
    t: f64,
    h: f64,
    no_set_state_prior: bool,
) -> Result<Option<usize>, RunError> {
    for Simulator {
        slave,
        inputs,
        set_inputs,
        ..
    } in rest
    {
        set_inputs
            .set(slave, inputs)
            .map_err(|e| failure(slave, t, e))?;
        slave
            .do_step(t, h, no_set_state_prior)
            .map_err(|e| failure(slave, t, e))?;
    }
    Ok(Some(discarded))
}

/// An FMI call of `slave` at `t` failed. The rows are counted by the execution, which fills
/// them in (`RunError::after_rows`). Cold: kept out of the stepping loop's code.
#[cold]
#[inline(never)]
fn failure<S: Slave>(slave: &S, t: f64, error: FmuError) -> RunError {
    RunError::Fmu {
        time: t,
        component: slave.name().to_string(),
        error,
        rows: 0,
    }
}

/// One connection: the output of `r.from_slave` into input `r.to_index` of slave `s`.
#[inline(always)]
fn copy_route<S>(simulators: &mut [Simulator<S>], s: usize, r: &Route) {
    if r.ty == VariableType::Real {
        // The common case, without the conversions through f64 of `Batch::get/set`.
        let mut value = simulators[r.from_slave].outputs.real[r.from_index];
        if let Some(t) = r.transformation {
            value = t.factor * value + t.offset;
        }
        simulators[s].inputs.real[r.to_index] = value;
    } else if r.ty == VariableType::String {
        // Taken out and put back (no allocation), so that a slave may feed itself; the
        // input's String keeps its capacity.
        let text = std::mem::take(&mut simulators[r.from_slave].outputs.string[r.from_index]);
        simulators[s].inputs.string[r.to_index].clone_from(&text);
        simulators[r.from_slave].outputs.string[r.from_index] = text;
    } else {
        let value = simulators[r.from_slave].outputs.get(r.ty, r.from_index);
        simulators[s]
            .inputs
            .values_mut()
            .set(r.ty, r.to_index, value);
    }
}

/// One system input from the input table at `t`.
#[inline(always)]
fn copy_external<S>(simulator: &mut Simulator<S>, table: &InputTable, r: &ExternalRoute, t: f64) {
    let mut value = table.value(r.column, t, r.interpolate);
    if let Some(tr) = r.transformation {
        value = tr.factor * value + tr.offset;
    }
    simulator.inputs.values_mut().set(r.ty, r.to_index, value);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::connections::Layout;
    use crate::ssd::LinearTransformation;
    use crate::testing::MockSlave;

    /// Three slaves wired with every kind of route: plain Real connections (one of a slave
    /// into itself), a transformed Real, an Integer, a Boolean and a String. The
    /// outputs hold distinct values, so a value copied to the wrong place shows.
    fn wired() -> Coupling<'static, MockSlave> {
        let mut layout = Layout {
            outputs: vec![Batch::default(); 3],
            inputs: vec![Batch::default(); 3],
            observed: vec![Batch::default(); 3],
            routes: vec![Vec::new(); 3],
            external: vec![Vec::new(); 3],
            edges: Vec::new(),
            coupled: Vec::new(),
            probes: Vec::new(),
            columns: Vec::new(),
        };
        let doubled = Some(LinearTransformation {
            factor: 2.0,
            offset: 1.0,
        });
        // (from slave, type, from vr, to slave, type, to vr, transformation)
        let connections = [
            (1, VariableType::Real, 10, 0, VariableType::Real, 20, None),
            (
                0,
                VariableType::Real,
                11,
                1,
                VariableType::Real,
                21,
                doubled,
            ),
            (2, VariableType::Real, 12, 1, VariableType::Real, 22, None),
            (0, VariableType::Real, 13, 0, VariableType::Real, 23, None),
            (
                1,
                VariableType::Integer,
                14,
                2,
                VariableType::Integer,
                24,
                None,
            ),
            (
                2,
                VariableType::Boolean,
                15,
                0,
                VariableType::Boolean,
                25,
                None,
            ),
            (
                1,
                VariableType::String,
                16,
                2,
                VariableType::String,
                26,
                None,
            ),
            (2, VariableType::Real, 17, 2, VariableType::Real, 27, None),
        ];
        for (from, from_ty, from_vr, to, to_ty, to_vr, transformation) in connections {
            let from_index = layout.outputs[from].index(from_ty, from_vr);
            let to_index = layout.inputs[to].index(to_ty, to_vr);
            // The route's type is the input's, as connections.rs makes it.
            layout.routes[to].push(Route {
                ty: to_ty,
                transformation,
                from_slave: from,
                from_index,
                to_index,
            });
        }
        let slaves = (0..3)
            .map(|i| MockSlave::new(&format!("s{i}"), 1.0, 0.0, 0.0))
            .collect();
        let mut coupling = Coupling::new(slaves, &mut layout, None, vec![0, 1, 2]);
        let mut x = 0.1;
        for simulator in &mut coupling.simulators {
            for value in &mut simulator.outputs.real {
                x = x * 7.3 + 0.37;
                *value = x;
            }
            for value in &mut simulator.outputs.integer {
                *value = -17;
            }
            for value in &mut simulator.outputs.boolean {
                *value = 1;
            }
            for value in &mut simulator.outputs.string {
                *value = "a, \"label\"".into();
            }
        }
        coupling
    }

    /// Jacobi's exchange of all slaves in one pass (plain Real connections flat, the others
    /// as routes) writes every input exactly as the exchange slave by slave does.
    #[test]
    fn the_flat_exchange_is_the_exchange_slave_by_slave() {
        let mut flat = wired();
        let mut by_slave = wired();
        assert_eq!(flat.copies.len(), 4, "the plain Real connections");
        assert_eq!(flat.other_routes.len(), 4);
        flat.feed_all(0.0);
        for s in 0..3 {
            by_slave.feed(s, 0.0);
        }
        for (a, b) in flat.simulators.iter().zip(&by_slave.simulators) {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.inputs.real), bits(&b.inputs.real));
            assert_eq!(a.inputs.integer, b.inputs.integer);
            assert_eq!(a.inputs.boolean, b.inputs.boolean);
            assert_eq!(a.inputs.string, b.inputs.string);
        }
        // And the values are the outputs': spot checks of each kind.
        let out = |s: usize, i: usize| flat.simulators[s].outputs.real[i];
        let inputs = &flat.simulators;
        assert_eq!(inputs[0].inputs.real, [out(1, 0), out(0, 1)]);
        assert_eq!(inputs[1].inputs.real, [2.0 * out(0, 0) + 1.0, out(2, 0)]);
        assert_eq!(inputs[2].inputs.integer, [-17]);
        assert_eq!(inputs[0].inputs.boolean, [1]);
        assert_eq!(inputs[2].inputs.string, ["a, \"label\""]);
        assert_eq!(inputs[2].inputs.real, [out(2, 1)]);
    }

    /// A Jacobi step sets, steps and reads each slave in one pass, all from the outputs at t:
    /// each slave's new output is its own step from the other's old output. A slave that
    /// discards is not read, nor are those after it (they still step); those before it were.
    #[test]
    fn a_jacobi_step_reads_each_slave_after_its_own_step() {
        let a = MockSlave::new("a", 1.0, 1.0, 0.0);
        let b = MockSlave::new("b", -1.0, 2.0, 0.0);
        let (mut coupling, _) = crate::testing::two_plants(a, b);
        // The outputs at t = 0 (x_a = 1, x_b = 2) as the initialization leaves them.
        coupling.simulators[0].outputs.real[0] = 1.0;
        coupling.simulators[1].outputs.real[0] = 2.0;
        assert_eq!(coupling.jacobi_step(0.0, 0.5, true).unwrap(), None);
        // x_a = 1 + 1 * x_b(0) * 0.5 and x_b = 2 - x_a(0) * 0.5: both from the old values,
        // though b was set after a had stepped and been read.
        assert_eq!(coupling.simulators[0].outputs.real, [2.0]);
        assert_eq!(coupling.simulators[1].outputs.real, [1.5]);
        assert_eq!(coupling.simulators[1].inputs.real, [1.0]);
        // a discards the next step after reaching its end at 0.75, where x_a = 2 + 1.5 * 0.25
        // = 2.375: a read would show. Neither a nor b (stepped to x_b = 1.5 - 2 * 0.5) is read.
        coupling.simulators[0].slave.ends_at = Some(0.75);
        assert_eq!(coupling.jacobi_step(0.5, 0.5, true).unwrap(), Some(0));
        assert_eq!(coupling.simulators[0].outputs.real, [2.0]);
        assert_eq!(coupling.simulators[1].outputs.real, [1.5]);
        assert_eq!(coupling.simulators[1].slave.time(), 1.0, "b stepped");

        // b discards in the same way (x_b would be 2 - 1 * 0.25 = 1.75): a, before it, is
        // read (x_a = 1 + 2 * 0.5), b is not.
        let a = MockSlave::new("a", 1.0, 1.0, 0.0);
        let mut b = MockSlave::new("b", -1.0, 2.0, 0.0);
        b.ends_at = Some(0.25);
        let (mut coupling, _) = crate::testing::two_plants(a, b);
        coupling.simulators[0].outputs.real[0] = 1.0;
        coupling.simulators[1].outputs.real[0] = 2.0;
        assert_eq!(coupling.jacobi_step(0.0, 0.5, true).unwrap(), Some(1));
        assert_eq!(coupling.simulators[0].outputs.real, [2.0]);
        assert_eq!(coupling.simulators[1].outputs.real, [2.0]);
    }

    /// A slave after the one that discarded is not read: its fmi2GetReal, which fails from
    /// the end of the step on, is not called, so the discard's own outcome (here the end the
    /// slave asks for, fmi2Terminated) is what the step returns, as when no slave was read
    /// after a discard.
    #[test]
    fn a_failing_read_after_a_discard_is_not_made() {
        let mut a = MockSlave::new("a", 1.0, 1.0, 0.0);
        a.ends_at = Some(0.25);
        let mut b = MockSlave::new("b", -1.0, 2.0, 0.0);
        b.reads_fail_from = Some(0.5);
        let (mut coupling, _) = crate::testing::two_plants(a, b);
        assert_eq!(coupling.jacobi_step(0.0, 0.5, true).unwrap(), Some(0));
        assert!(
            coupling.simulators[0]
                .slave
                .after_discard()
                .unwrap()
                .terminated
        );
        // And the mock's read does fail there: what the step did not call.
        let mut y = [0.0];
        let e = coupling.simulators[1]
            .slave
            .get_reals(&[0], &mut y)
            .unwrap_err();
        assert!(e.to_string().contains("fails from"), "{e}");
    }

    /// The calls of a batch: none when empty, one fmi2GetReal/fmi2SetReal for Reals alone,
    /// all four types' otherwise.
    #[test]
    fn a_batch_of_reals_alone_needs_one_call() {
        let coupling = wired();
        let calls = |s: usize| {
            let simulator = &coupling.simulators[s];
            (
                simulator.set_inputs,
                simulator.get_outputs,
                simulator.get_observed,
            )
        };
        assert_eq!(calls(0), (Calls::All, Calls::Reals, Calls::None));
        assert_eq!(calls(1), (Calls::Reals, Calls::All, Calls::None));
        assert_eq!(calls(2), (Calls::All, Calls::All, Calls::None));
        assert_eq!(Batch::default().calls(), Calls::None);
    }
}
