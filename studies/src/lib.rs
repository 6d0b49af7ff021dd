//! The studies of this project, on the physics of the `thermoreg` crate and the master of the
//! `cosim` crate: plain options in, typed results out. Writing CSV, JSON, Markdown and figures
//! is the command line's business (package thermoreg-cli).
//!
//! - [`reproduce`]: the paper's study on the monolithic models, scenarios `ubar`, `models`
//!   and `ramp` (DESIGN.md 4), with the ripple and the beat of the feedback pair;
//! - [`paper`]: the ramp experiment co-simulated through the FMUs and the master, beside the
//!   monolithic runs of [`reproduce`];
//! - [`coupling`]: the master's coupling error against the monolithic models and against a
//!   system with a closed form (docs/coupling.md);
//! - [`analysis`] and [`beat`]: the helpers they share.

pub mod analysis;
pub mod beat;
pub mod coupling;
pub mod paper;
pub mod reproduce;

use thermoreg::averaged::AveragedError;
use thermoreg::models::SimError;

/// Why a study stopped.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(transparent)]
    Simulation(#[from] SimError),
    #[error(transparent)]
    Averaged(#[from] AveragedError),
    #[error(transparent)]
    Load(#[from] cosim::loading::LoadError),
    /// A co-simulation failed; the string names the system file.
    #[error("{0}: {1}")]
    Cosim(String, cosim::RunError),
    /// An option out of range, or results that cannot be compared (e.g. different grids).
    #[error("{0}")]
    Invalid(String),
}

/// What a study reports while it runs, for a progress bar or a log. Every method does nothing
/// by default, so `&mut ()` is a silent observer.
pub trait Progress {
    /// A stage begins (`total`: its length in the stage's own unit: levels, samples, seconds).
    fn stage(&mut self, _name: &str, _total: u64) {}
    /// The current stage has reached `done` of its total.
    fn position(&mut self, _done: u64, _total: u64) {}
    /// The current stage is over.
    fn finish(&mut self) {}
    /// A line worth showing as it happens (one run of a long study done).
    fn note(&mut self, _line: &str) {}
}

impl Progress for () {}
