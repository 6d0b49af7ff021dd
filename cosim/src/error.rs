//! Why a run stopped early. Every failure after the first row says how many rows reached the
//! observer, so a user knows how much of the output file to trust.

use fmi2_import::FmuError;

use crate::number::number;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An FMI call failed.
    #[error("at t = {} s, component '{component}' failed: {error}{}", number(*time), written(*rows))]
    Fmu {
        time: f64,
        component: String,
        error: FmuError,
        rows: u64,
    },
    /// A step was discarded where the algorithm cannot shorten it, or the adaptive step
    /// fell below its smallest size.
    #[error("at t = {} s: {message}{}", number(*time), written(*rows))]
    Step {
        time: f64,
        message: String,
        rows: u64,
    },
    /// The options do not fit the system.
    #[error("{0}")]
    Setup(String),
    /// An observer could not write.
    #[error("at t = {} s: cannot write the output ({error}); {rows} rows written", number(*time))]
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

/// What a failure says about the output: the rows written before it, nothing when there were
/// none (a failure at instantiation or initialization, before any output was opened).
fn written(rows: u64) -> String {
    match rows {
        0 => String::new(),
        1 => "\n(1 output row, the one at the start, was written)".into(),
        n => format!("\n({n} output rows up to the failure were written)"),
    }
}
