//! FMU states of SpikingRegulator serialized by the build of commit 3997542, the last before the
//! outputs became fields of the model kept by every write, read back with today's code: the
//! serialized layout (`fmi2-export/src/state.rs`) and the GUID are unchanged, so
//! fmi2DeSerializeFMUstate accepts them, and the outputs and the steps after them are those
//! that build reported, bit for bit. The fixtures in `tests/fixtures/` are written by
//! `fmi2-export/tests/support/write_old_states.py`; the checks are in
//! `fmi2-export/tests/support/old_states.rs`.

#[path = "../../../fmi2-export/tests/support/old_states.rs"]
mod old_states;

use fmi2_export::fmu_api;
use spiking_regulator::SpikingRegulator;

/// Model B with feedforward, saved at t = 1 s after every neuron fired, then two steps, T_core
/// changed between them.
#[test]
fn model_b_mid_run_state_of_commit_3997542_reads_back_and_continues() {
    old_states::check::<SpikingRegulator>(&fmu_api!(spiking_regulator), "model_b_mid_run");
}

/// Saved in initialization mode (model B, K = 2, T_core = 37, T_amb = 22, before the engine
/// exists), then the exit of initialization mode and two steps.
#[test]
fn initialization_mode_state_of_commit_3997542_reads_back_and_continues() {
    old_states::check::<SpikingRegulator>(&fmu_api!(spiking_regulator), "initialization_mode");
}
