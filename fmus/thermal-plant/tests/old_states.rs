//! FMU states of ThermalPlant serialized by the build of commit 3997542, the last before the
//! outputs became fields of the model kept by every write, read back with today's code: the
//! serialized layout (`fmi2-export/src/state.rs`) and the GUID are unchanged, so
//! fmi2DeSerializeFMUstate accepts them, and the outputs and the steps after them are those
//! that build reported, bit for bit. The fixtures in `tests/fixtures/` are written by
//! `fmi2-export/tests/support/write_old_states.py`; the checks are in
//! `fmi2-export/tests/support/old_states.rs`.

#[path = "../../../fmi2-export/tests/support/old_states.rs"]
mod old_states;

use fmi2_export::fmu_api;
use thermal_plant::ThermalPlant;

/// Saved after five steps (T_start = 30, alpha = 0.5, V_out = 1.5, T_amb = 20), then two more
/// steps, V_out changed between them.
#[test]
fn stepped_state_of_commit_3997542_reads_back_and_continues() {
    old_states::check::<ThermalPlant>(&fmu_api!(thermal_plant), "stepped");
}

/// Saved in initialization mode (T_start = 33, before the state T exists), then the exit of
/// initialization mode and two steps.
#[test]
fn initialization_mode_state_of_commit_3997542_reads_back_and_continues() {
    old_states::check::<ThermalPlant>(&fmu_api!(thermal_plant), "initialization_mode");
}
