//! Errors of the import layer.

use std::fmt;
use std::path::PathBuf;

use fmi2::fmi2Status;

/// Something that prevents an FMU from being opened: its archive, its model description or
/// its binary. Each message names the FMU (its file name) and the problem.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{archive}: {problem}")]
    Archive { archive: String, problem: String },
    /// `file` is e.g. `ThermalPlant.fmu: modelDescription.xml`; `line` is 1-based.
    #[error("{file}{}: {problem}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    ModelDescription {
        file: String,
        line: Option<usize>,
        problem: String,
    },
    #[error(
        "{fmu}: {binary} is missing (this master loads the linux64 binary of a Co-Simulation FMU)"
    )]
    MissingBinary { fmu: String, binary: String },
    #[error("{fmu}: {binary} cannot be loaded: {reason}")]
    Load {
        fmu: String,
        binary: String,
        reason: String,
    },
    #[error("{fmu}: {binary} lacks {}", symbols.join(", "))]
    MissingSymbol {
        fmu: String,
        binary: String,
        symbols: Vec<String>,
    },
}

/// An FMI function call that did not succeed. Boxed, so that the `Result`s of the calls the
/// master makes every step stay small.
#[derive(Debug, Clone)]
pub struct FmuError(Box<FmuFailure>);

impl FmuError {
    pub fn new(failure: FmuFailure) -> FmuError {
        FmuError(Box::new(failure))
    }
}

impl std::ops::Deref for FmuError {
    type Target = FmuFailure;
    fn deref(&self) -> &FmuFailure {
        &self.0
    }
}

impl std::ops::DerefMut for FmuError {
    fn deref_mut(&mut self) -> &mut FmuFailure {
        &mut self.0
    }
}

/// What failed: which FMU and instance, which function, the status it returned (`None`
/// when the call itself was refused, e.g. `fmi2Instantiate` returned NULL or an argument was
/// invalid), and the FMU's last log messages.
#[derive(Debug, Clone)]
pub struct FmuFailure {
    pub fmu: String,
    pub instance: String,
    pub function: &'static str,
    pub status: Option<fmi2Status>,
    /// The raw status when it is not one of the six the standard defines.
    pub raw_status: Option<i32>,
    pub detail: Option<String>,
    pub last_log: Vec<String>,
}

impl fmt::Display for FmuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl fmt::Display for FmuFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (instance '{}'): {}",
            self.fmu, self.instance, self.function
        )?;
        match (self.status, self.raw_status) {
            (Some(status), _) => write!(f, " returned {}", status.name())?,
            (None, Some(raw)) => write!(f, " returned {raw}, which is no fmi2Status")?,
            (None, None) => write!(f, " failed")?,
        }
        if let Some(detail) = &self.detail {
            write!(f, ": {detail}")?;
        }
        if self.last_log.is_empty() {
            write!(f, " (the FMU logged nothing)")?;
        } else {
            write!(f, "; its last log messages:")?;
            for line in &self.last_log {
                write!(f, "\n    {line}")?;
            }
        }
        Ok(())
    }
}

impl std::error::Error for FmuError {}
