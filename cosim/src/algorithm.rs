//! How the slaves are stepped and connected, after libcosim's `algorithm`.
//!
//! - **Jacobi** (fixed step h): at each communication point t_n = t0 + n*h, every slave gets
//!   its inputs from the outputs all slaves had at t_n, then all step to t_{n+1}. Every
//!   coupling is delayed by one step (zero-order hold), whatever the order.
//! - **Gauss–Seidel** (fixed step h): the slaves step one after another in an order taken
//!   from the connection graph; a slave takes the outputs of the slaves before it at
//!   t_{n+1}, of those after it at t_n. In an algebraic loop (here regulator <-> plant) one
//!   edge must lag: the order comes from a topological sort that, when every remaining slave
//!   has an unfinished predecessor, takes the one with the fewest inputs from the remaining
//!   slaves, ties by declaration order, so it is deterministic and printed
//!   ([`gauss_seidel_order`]).
//! - **Adaptive** (step doubling with rollback, `adaptive.rs`): one Jacobi step H against two
//!   of H/2 from the same saved state; the step-size policy is in `step_size.rs`.
//!
//! Communication points are always t0 + n*h from an integer counter, never a running sum.
//!
//! fmi2Discard: after a discarded step FMI 2.0 allows no further fmi2DoStep until a saved
//! state is restored (the "stepFailed" state), so a step can be shortened only by an
//! algorithm that saved the states before it: the adaptive one treats the discard as a
//! rejection and retries with half the step. The fixed-step algorithms, which save no state
//! (that would cost every step), stop with a message naming the FMU and its last log line.
//! A discard is not always a failure: an FMU that answers `fmi2GetBooleanStatus(
//! fmi2Terminated)` with true wants the simulation to end (FMI 2.0 section 4.2.3; the
//! Reference FMUs' Stair does so at its end time). Then the run ends there without an error,
//! as in fmpy and fmusim: a lone FMU gets a last row at its `fmi2LastSuccessfulTime` (as fmpy
//! writes one); in a system the rows end at the last point every component completed.
//!
//! Inputs from an input file are sampled at the start of each step (t_n) and held.

pub use crate::connections::gauss_seidel_order;
use crate::coupling::Coupling;
pub use crate::error::RunError;
use crate::number::number;
use crate::observer::Recorder;
pub use crate::options::{Algorithm, Options};
use crate::slave::{DiscardStatus, Slave};

/// The communication grid of a run: t_n = t0 + n*h for n = 0..=steps, a row every `every`
/// steps and at the stop.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Grid {
    pub(crate) t0: f64,
    pub(crate) h: f64,
    pub(crate) steps: u64,
    pub(crate) every: u64,
    /// Whether the options asked for an output interval (the adaptive algorithm then cuts
    /// its steps at the rows; otherwise it writes a row at each accepted step).
    pub(crate) output_interval: bool,
}

impl Grid {
    pub(crate) fn new(options: &Options) -> Grid {
        Grid {
            t0: options.start,
            h: options.step,
            steps: options.steps(),
            every: options.steps_per_row(),
            output_interval: options.output_interval.is_some(),
        }
    }

    pub(crate) fn time(&self, n: u64) -> f64 {
        self.t0 + n as f64 * self.h
    }
}

/// The communication points of a fixed-step run in order: t_n = t0 + n*h with n counted in
/// floating point. The count is exact below 2^53 (`options::check` allows at most 1e11
/// steps), so each t_n is [`Grid::time`]`(n)` to the bit, without an integer conversion per
/// step (tested for n up to 1e6 and near 1e11).
#[derive(Debug, Clone, Copy)]
struct Points {
    t0: f64,
    h: f64,
    /// n as f64: the steps before the current point.
    steps_before: f64,
}

impl Points {
    fn new(grid: &Grid) -> Points {
        Points {
            t0: grid.t0,
            h: grid.h,
            steps_before: 0.0,
        }
    }

    /// t_n.
    #[inline(always)]
    fn current(&self) -> f64 {
        self.t0 + self.steps_before * self.h
    }

    /// From t_n to t_{n+1}.
    #[inline(always)]
    fn advance(&mut self) {
        self.steps_before += 1.0;
    }
}

/// What the stepping did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Steps {
    pub(crate) accepted: u64,
    pub(crate) rejected: u64,
    pub(crate) smallest: f64,
    pub(crate) largest: f64,
}

impl Steps {
    /// No step yet: the smallest and largest step are set by the first [`Steps::accept`].
    pub(crate) fn none() -> Steps {
        Steps {
            accepted: 0,
            rejected: 0,
            smallest: f64::INFINITY,
            largest: 0.0,
        }
    }

    pub(crate) fn accept(&mut self, h: f64) {
        self.accepted += 1;
        self.smallest = self.smallest.min(h);
        self.largest = self.largest.max(h);
    }
}

/// How often (in steps or attempts) the observer hears of the progress.
pub(crate) const PROGRESS_EVERY: u64 = 4096;

/// Jacobi or Gauss–Seidel with a fixed step, to the stop.
pub(crate) fn fixed_step<S: Slave>(
    coupling: &mut Coupling<'_, S>,
    recorder: &mut Recorder<'_>,
    grid: Grid,
    gauss_seidel: bool,
) -> Result<Steps, RunError> {
    // Steps left to the next row: a count down instead of `(n + 1) % every`, a 64-bit
    // division per step (`options::check` makes `every` at least 1).
    let mut to_row = grid.every;
    let mut points = Points::new(&grid);
    for n in 0..grid.steps {
        let t = points.current();
        debug_assert_eq!(t.to_bits(), grid.time(n).to_bits());
        points.advance();
        let discarded = if gauss_seidel {
            coupling.gauss_seidel_step(t, grid.h)?
        } else {
            coupling.jacobi_step(t, grid.h, true)?
        };
        if let Some(s) = discarded {
            let status = coupling
                .slave_mut(s)
                .after_discard()
                .map_err(|e| coupling.fmu_error(t, s, e))?;
            if !status.terminated {
                return Err(cannot_shorten(coupling, s, t, grid.h, gauss_seidel, status));
            }
            end_here(coupling, recorder, s, t, status)?;
            return Ok(Steps {
                accepted: n,
                rejected: 0,
                smallest: grid.h,
                largest: grid.h,
            });
        }
        to_row -= 1;
        if to_row == 0 || n + 1 == grid.steps {
            recorder.record(coupling, points.current())?;
            to_row = grid.every;
        }
        if n % PROGRESS_EVERY == 0 {
            recorder.progress(t);
        }
        if recorder.interrupted(points.current()) {
            return Ok(Steps {
                accepted: n + 1,
                rejected: 0,
                smallest: grid.h,
                largest: grid.h,
            });
        }
    }
    Ok(Steps {
        accepted: grid.steps,
        rejected: 0,
        smallest: grid.h,
        largest: grid.h,
    })
}

/// Slave `s` discarded the step from `t` and said it terminated: the run ends (module doc).
pub(crate) fn end_here<S: Slave>(
    coupling: &mut Coupling<'_, S>,
    recorder: &mut Recorder<'_>,
    s: usize,
    t: f64,
    status: DiscardStatus,
) -> Result<(), RunError> {
    let mut time = t;
    if let (1, Some(last)) = (coupling.simulators().len(), status.last_successful_time) {
        if last > t {
            // FMI 2.0 allows fmi2Get* after a discard; fmpy records these values as the
            // last row, so a lone FMU's run ends the same way.
            coupling.get_outputs(s, last)?;
            recorder.record_after_discard(coupling, last)?;
            time = last;
        }
    }
    let component = coupling.slave(s).name().to_string();
    log::info!(
        "component '{component}' ended the simulation (fmi2Terminated) at t = {} s",
        number(time)
    );
    recorder.ended = Some(crate::execution::Ended {
        component,
        time,
        how: crate::execution::EndedBy::DiscardTerminated,
    });
    Ok(())
}

/// A fixed-step algorithm saved no state, so a discarded step ends the run (module doc). The
/// advice names what can help: the adaptive algorithm only for an FMU it can roll back.
fn cannot_shorten<S: Slave>(
    coupling: &Coupling<'_, S>,
    s: usize,
    t: f64,
    h: f64,
    gauss_seidel: bool,
    status: DiscardStatus,
) -> RunError {
    let slave = coupling.slave(s);
    let algorithm = if gauss_seidel {
        Algorithm::GaussSeidel
    } else {
        Algorithm::Jacobi
    };
    let log = slave
        .last_log()
        .map(|l| format!(" (its last log message: {l})"))
        .unwrap_or_default();
    let reached = status
        .last_successful_time
        .filter(|&last| last > t)
        .map(|last| format!(", having completed it up to t = {} s", number(last)))
        .unwrap_or_default();
    let advice = if slave.can_roll_back() {
        "use --algorithm adaptive or a smaller --step"
    } else {
        "use a smaller --step (--algorithm adaptive needs fmi2GetFMUstate/fmi2SetFMUstate, which this FMU does not offer)"
    };
    RunError::Step {
        time: t,
        message: format!(
            "component '{}' discarded the step of {} s (fmi2Discard{reached}); the fixed-step {} algorithm cannot shorten a step: {advice}{log}",
            slave.name(),
            number(h),
            algorithm.name()
        ),
        rows: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The float counter's t_n against `Grid::time(n)` (t0 + n*h from the integer n), bit
    /// for bit: from n = 0 to 1e6 and the last 1e5 points up to the 1e11 steps that
    /// `options::check` allows, over start times of either sign and steps that are powers
    /// of two and not.
    #[test]
    fn the_float_counter_is_grid_time_to_the_bit() {
        let grids = [
            (0.0, 1e-3),
            (-3.7, 0.1),
            (1e3, 1.0 / 3.0),
            (-1e5, 0.3),
            (0.0, 0.5f64.powi(10)),
            (12.5, 7.0),
        ];
        for (t0, h) in grids {
            let grid = Grid {
                t0,
                h,
                steps: 100_000_000_000,
                every: 1,
                output_interval: false,
            };
            let mut points = Points::new(&grid);
            for n in 0..1_000_000u64 {
                assert_eq!(
                    points.current().to_bits(),
                    grid.time(n).to_bits(),
                    "{t0} + {n} * {h}"
                );
                points.advance();
            }
            let first = grid.steps - 100_000;
            let mut points = Points {
                steps_before: first as f64,
                ..Points::new(&grid)
            };
            for n in first..=grid.steps {
                assert_eq!(
                    points.current().to_bits(),
                    grid.time(n).to_bits(),
                    "{t0} + {n} * {h}"
                );
                points.advance();
            }
        }
    }
}
