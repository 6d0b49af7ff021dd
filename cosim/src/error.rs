//! Why a run stopped early. Every failure after the first row says how many rows reached the
//! observer, so a user knows how much of the output file to trust.

use fmi2_import::FmuError;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An FMI call failed.
    #[error("at t = {time} s, component '{component}' failed: {error}\n({rows} output rows up to the failure were written)")]
    Fmu {
        time: f64,
        component: String,
        error: FmuError,
        rows: u64,
    },
    /// A step was discarded where the algorithm cannot shorten it, or the adaptive step
    /// fell below its smallest size.
    #[error("at t = {time} s: {message}\n({rows} output rows up to the failure were written)")]
    Step {
        time: f64,
        message: String,
        rows: u64,
    },
    /// The options do not fit the system.
    #[error("{0}")]
    Setup(String),
    /// An observer could not write.
    #[error("at t = {time} s: cannot write the output ({error}); {rows} rows written")]
    Output {
        time: f64,
        error: std::io::Error,
        rows: u64,
    },
}

impl RunError {
    /// The same error with the number of rows written before it. The algorithms, which do
    /// not count rows, leave it 0; the execution, which does, sets it where the run returns,
    /// which is the moment of the failure.
    pub(crate) fn after_rows(mut self, written: u64) -> RunError {
        match &mut self {
            RunError::Fmu { rows, .. }
            | RunError::Step { rows, .. }
            | RunError::Output { rows, .. } => *rows = written,
            RunError::Setup(_) => {}
        }
        self
    }
}
