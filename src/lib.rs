//! Bio-inspired spiking temperature regulator (Rosito, Petri, Steur, Heemels): the circuit,
//! hybrid models A and B, the exact event engine, the averaged model and the paper's named scenarios.
//!
//! Layers, each depending only on those above it:
//! - [`params`]: Table I and the validation rules;
//! - [`circuit`]: the paper's physics, one module per part;
//! - [`state`]: the regulator's state and spike counts, shared by the models and the engine;
//! - [`hybrid`] (general hybrid integrator, the package thermoreg-hybrid below the physics,
//!   re-exported), [`models`] (models A and B on it) and [`exact`]
//!   (the closed-form engine for the regulator with held inputs);
//! - [`averaged`] (paper section IV) and [`scenarios`] (paper section V: the named runs).
//!
//! The studies built on these runs (package thermoreg-studies) and the command line (package
//! thermoreg-cli) depend on this crate, never the other way round.

pub mod averaged;
pub mod circuit;
pub mod exact;
pub mod models;
pub mod params;
pub mod scenarios;
pub mod state;

/// The general hybrid integrator, package thermoreg-hybrid (the master uses it too).
pub use thermoreg_hybrid as hybrid;

pub use params::{ParamError, PlantParams, RegulatorParams, SpikeModel, Thermistor};
