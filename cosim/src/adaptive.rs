//! The adaptive algorithm: step doubling with rollback.
//!
//! From t, the system takes one Jacobi step H and, after restoring every slave
//! (fmi2SetFMUstate), two Jacobi steps H/2. The estimate of the coupling error is the largest
//! difference of the coupled Real outputs (`step_size::error_norm`). When the policy accepts,
//! the (more accurate) two-half-step result is kept; otherwise the slaves are restored and
//! the step shrinks (`step_size::decide`). A step an FMU discards (fmi2Discard) counts as a
//! rejection, unless the FMU says it terminated (fmi2Terminated): then the run ends there, as
//! in the fixed-step algorithms (`algorithm.rs`). It needs every FMU to declare canGetAndSetFMUstate and
//! canHandleVariableCommunicationStepSize (checked in `options.rs`).

use crate::algorithm::{Grid, Steps, PROGRESS_EVERY};
use crate::coupling::Coupling;
use crate::error::RunError;
use crate::number::number;
use crate::observer::Recorder;
use crate::slave::{Batch, DiscardStatus, Slave};
use crate::step_size::{self, Attempt, Decision, LEVELS};

/// Step doubling to the stop, rows at the output points (or at every accepted step).
pub(crate) fn run<S: Slave>(
    coupling: &mut Coupling<'_, S>,
    recorder: &mut Recorder<'_>,
    grid: Grid,
    tolerance: f64,
) -> Result<Steps, RunError> {
    let quanta = Quanta::new(grid);
    let mut rollback = Rollback::new(coupling);
    let mut steps = Steps::none();
    let (mut level, mut n, mut attempts) = (LEVELS, 0u64, 0u64);
    while n < quanta.total {
        let t = quanta.time(n);
        let count = step_size::step_quanta(level, n, quanta.total, quanta.per_row);
        rollback.save(coupling, t)?;
        let attempt = match rollback.attempt(coupling, &quanta, n, count, tolerance)? {
            Outcome::Attempt(attempt) => attempt,
            Outcome::Ended(s, status) => {
                crate::algorithm::end_here(coupling, recorder, s, t, status)?;
                return Ok(steps);
            }
        };
        attempts += 1;
        match step_size::decide(level, count, attempt) {
            Decision::Accept { level: next } => {
                n += count;
                steps.accept(quanta.length(count));
                if quanta.per_row == 0 || n % quanta.per_row == 0 || n == quanta.total {
                    recorder.record(coupling, quanta.time(n))?;
                }
                level = next;
            }
            Decision::Reject { level: next } => {
                steps.rejected += 1;
                rollback.restore(coupling, t)?;
                level = next;
            }
            Decision::GiveUp => {
                rollback.restore(coupling, t)?;
                return Err(too_small(t, 2.0 * quanta.q, tolerance, attempt));
            }
        }
        if attempts % PROGRESS_EVERY == 0 {
            recorder.progress(t);
        }
        if recorder.interrupted(quanta.time(n)) {
            break;
        }
    }
    Ok(steps)
}

/// What an attempt gave: an estimate or a discard for the policy, or the end of the run
/// (slave `s` discarded and said it terminated).
enum Outcome {
    Attempt(Attempt),
    Ended(usize, DiscardStatus),
}

/// A discard by slave `s` at `t`: the end of the run if it says it terminated, else a
/// rejection; an error if asking it failed for good (fmi2Fatal).
fn discarded<S: Slave>(
    coupling: &mut Coupling<'_, S>,
    s: usize,
    t: f64,
) -> Result<Outcome, RunError> {
    let status = coupling
        .slave_mut(s)
        .after_discard()
        .map_err(|e| coupling.fmu_error(t, s, e))?;
    Ok(if status.terminated {
        Outcome::Ended(s, status)
    } else {
        Outcome::Attempt(Attempt::Discarded)
    })
}

/// The adaptive grid: time t0 + n*q, q = h_max / 2^LEVELS.
struct Quanta {
    t0: f64,
    q: f64,
    /// Quanta from start to stop.
    total: u64,
    /// Quanta between rows; 0: a row at every accepted step.
    per_row: u64,
}

impl Quanta {
    fn new(grid: Grid) -> Quanta {
        let per_step = 1u64 << LEVELS;
        Quanta {
            t0: grid.t0,
            q: grid.h / per_step as f64,
            total: grid.steps * per_step,
            per_row: if grid.output_interval {
                grid.every * per_step
            } else {
                0
            },
        }
    }

    fn time(&self, n: u64) -> f64 {
        self.t0 + n as f64 * self.q
    }

    fn length(&self, count: u64) -> f64 {
        count as f64 * self.q
    }
}

/// The buffers of a rollback, allocated once: the outputs at the saved point (restored with
/// the states) and the coupled outputs after the whole step (compared with the two halves).
struct Rollback {
    saved: Vec<Batch>,
    coarse: Vec<f64>,
}

impl Rollback {
    fn new<S: Slave>(coupling: &Coupling<'_, S>) -> Rollback {
        Rollback {
            saved: coupling
                .simulators()
                .iter()
                .map(|s| s.outputs().clone())
                .collect(),
            coarse: vec![0.0; coupling.coupled.len()],
        }
    }

    fn save<S: Slave>(&mut self, coupling: &mut Coupling<'_, S>, t: f64) -> Result<(), RunError> {
        for (saved, simulator) in self.saved.iter_mut().zip(coupling.simulators()) {
            saved.copy_values_from(simulator.outputs());
        }
        coupling.save_states(t)
    }

    fn restore<S: Slave>(&self, coupling: &mut Coupling<'_, S>, t: f64) -> Result<(), RunError> {
        coupling.restore_states(t, &self.saved)
    }

    /// One step of `count` quanta from quantum `n`, then, from the restored state, its two
    /// halves; the slaves are left after the halves (or after a discard).
    fn attempt<S: Slave>(
        &mut self,
        coupling: &mut Coupling<'_, S>,
        quanta: &Quanta,
        n: u64,
        count: u64,
        tolerance: f64,
    ) -> Result<Outcome, RunError> {
        let t = quanta.time(n);
        let half = count / 2;
        if let Some(s) = coupling.jacobi_step(t, quanta.length(count), false)? {
            return discarded(coupling, s, t);
        }
        for (y, &(s, i)) in self.coarse.iter_mut().zip(&coupling.coupled) {
            *y = coupling.simulators()[s].outputs().real[i];
        }
        self.restore(coupling, t)?;
        if let Some(s) = coupling.jacobi_step(t, quanta.length(half), false)? {
            return discarded(coupling, s, t);
        }
        if let Some(s) =
            coupling.jacobi_step(quanta.time(n + half), quanta.length(count - half), false)?
        {
            return discarded(coupling, s, quanta.time(n + half));
        }
        let fine = coupling
            .coupled
            .iter()
            .map(|&(s, i)| coupling.simulators()[s].outputs().real[i]);
        Ok(Outcome::Attempt(Attempt::Estimated(step_size::error_norm(
            self.coarse.iter().copied().zip(fine),
            tolerance,
        ))))
    }
}

fn too_small(t: f64, smallest: f64, tolerance: f64, attempt: Attempt) -> RunError {
    let why = match attempt {
        Attempt::Discarded => "an FMU discards every step".to_string(),
        Attempt::Estimated(error) => format!("error estimate {error:.3e} x tolerance"),
    };
    RunError::Step {
        time: t,
        message: format!(
            "the adaptive step fell below its smallest size {} s ({why}); tolerance {} cannot be met",
            number(smallest),
            number(tolerance)
        ),
        rows: 0,
    }
}
