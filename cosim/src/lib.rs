//! A co-simulation master for FMI 2.0 Co-Simulation FMUs wired by SSP 1.0 system files.
//!
//! It imports FMUs only through their published interface (`fmi2-import`), so it runs FMUs
//! from any tool. Roles, after libcosim:
//! - [`ssd`]: reading `.ssd` files and `.ssp` archives (and packing `.ssp`);
//! - [`system_structure`]: resolving them against the FMUs and checking them;
//! - [`slave`]: one FMU instance with its preallocated exchange buffers;
//! - [`algorithm`]: Jacobi, Gauss–Seidel and adaptive stepping;
//! - [`observer`]: recording (CSV, memory);
//! - [`input`]: top-level inputs from a CSV file in fmpy's format;
//! - [`logging`]: a small stderr backend for the `log` messages (FMU logs arrive there).
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use cosim::{Algorithm, CsvObserver, Options, SystemDescription, SystemStructure};
//! let description = SystemDescription::open("systems/thermoregulator.ssd".as_ref())?;
//! let system = SystemStructure::load(&description, Some("target/fmu".as_ref()), &[])?;
//! let options = Options {
//!     start: 0.0,
//!     stop: 800.0,
//!     step: 0.001,
//!     algorithm: Algorithm::Jacobi,
//!     output_interval: Some(0.1),
//!     variables: vec!["ambient.T_amb".into(), "plant.T".into()],
//!     fmu_logging: false,
//! };
//! let mut csv = CsvObserver::new(std::fs::File::create("ramp.csv")?);
//! let summary = cosim::simulate(&system, None, options, &mut csv)?;
//! println!("{} steps, {:.0}x real time", summary.steps, summary.real_time_factor());
//! # Ok(()) }
//! ```

pub mod algorithm;
pub mod input;
pub mod loading;
pub mod logging;
pub mod observer;
mod problem;
pub mod slave;
pub mod ssd;
pub mod system_structure;
mod xml;

pub use algorithm::{simulate, Algorithm, Execution, Options, RunError, Summary};
/// Re-exported for tools that run FMUs needing a host library (e.g. pythonfmu: libpython).
pub use fmi2_import::preload_global;
pub use input::InputTable;
pub use logging::log_to_stderr;
pub use observer::{CsvObserver, MemoryObserver, Observer};
pub use problem::{Problem, SystemError};
pub use ssd::{pack_ssp, SystemDescription};
pub use system_structure::{Override, SystemStructure};
