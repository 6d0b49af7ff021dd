//! A co-simulation master for FMI 2.0 Co-Simulation FMUs wired by SSP 1.0 system files, which
//! also integrates Model Exchange FMUs as one hybrid ODE ([`model_exchange`]).
//!
//! It imports FMUs only through their published interface (`fmi2-import`), so it runs FMUs
//! from any tool. Roles, after libcosim:
//! - [`ssd`]: reading `.ssd` files and `.ssp` archives (and packing `.ssp`);
//! - [`system_structure`]: resolving them against the FMUs and checking them;
//! - [`options`]: what a run is asked to do, checked against the system;
//! - `connections`: routing, which value goes where at each exchange, and the Gauss–Seidel
//!   order;
//! - [`slave`]: the [`Slave`](slave::Slave) interface the algorithms step, and the FMU
//!   instance behind it;
//! - `coupling`: the slaves with their exchange buffers; the Jacobi and Gauss–Seidel steps;
//! - [`algorithm`]: Jacobi and Gauss–Seidel stepping; `adaptive`: step doubling with
//!   rollback, whose step-size policy is the pure functions of `step_size`;
//! - [`execution`]: a run, instantiation to termination, with the FMI call sequence;
//! - [`model_exchange`]: a run through FMI Model Exchange: the components' states integrated
//!   together by the DOPRI5 and event location of package thermoreg-hybrid;
//! - [`observer`]: recording (CSV, memory);
//! - [`error`]: why a run stopped;
//! - [`input`]: top-level inputs from a CSV file in fmpy's format;
//! - [`mod@number`]: the one way every message prints an f64;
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

// The documentation is written for the maintainers too: it links private items, which
// `cargo doc --document-private-items` resolves (a link from public docs to a private
// item is then wanted, not a mistake).
#![allow(rustdoc::private_intra_doc_links)]

mod adaptive;
pub mod algorithm;
mod connections;
mod coupling;
pub mod error;
pub mod execution;
pub mod input;
pub mod loading;
pub mod logging;
pub mod model_exchange;
pub mod number;
pub mod observer;
pub mod options;
mod problem;
pub mod slave;
pub mod ssd;
mod step_size;
pub mod system_structure;
#[cfg(test)]
mod testing;
mod xml;

pub use error::RunError;
pub use execution::{simulate, Ended, EndedBy, Execution, Summary};
/// Re-exported for tools that run FMUs needing a host library (e.g. pythonfmu: libpython).
pub use fmi2_import::preload_global;
/// The types of the values [`Observer::layout`] is told.
pub use fmi2_import::VariableType;
pub use input::InputTable;
pub use logging::log_to_stderr;
pub use number::number;
pub use observer::{CsvObserver, MemoryObserver, Observer, TimeGrid};
pub use options::{Algorithm, ModelExchangeOptions, Options};
pub use problem::{Problem, SystemError};
pub use ssd::{pack_ssp, SystemDescription};
pub use system_structure::{Override, SystemStructure};
