//! FMU states of AmbientProfile serialized by the build of commit 3997542, the last before the
//! outputs became fields of the model kept by every write, read back with today's code: the
//! serialized layout (`fmi2-export/src/state.rs`) and the GUID are unchanged, so
//! fmi2DeSerializeFMUstate accepts them, and the outputs and the steps after them are those
//! that build reported, bit for bit. The fixtures in `tests/fixtures/` are written by
//! `fmi2-export/tests/support/write_old_states.py`; the checks are in
//! `fmi2-export/tests/support/old_states.rs`.

#[path = "../../../fmi2-export/tests/support/old_states.rs"]
mod old_states;

use ambient_profile::AmbientProfile;
use fmi2_export::fmu_api;

/// Ramp mode (the paper's ramp, section V), saved at t = 150 s, then a step inside the ramp and one
/// past its end.
#[test]
fn ramp_state_of_commit_3997542_reads_back_and_continues() {
    old_states::check::<AmbientProfile>(&fmu_api!(ambient_profile), "ramp");
}

/// Table mode through three points, saved at t = 120 s, then a step between the last two points and
/// one past the last.
#[test]
fn table_state_of_commit_3997542_reads_back_and_continues() {
    old_states::check::<AmbientProfile>(&fmu_api!(ambient_profile), "table");
}
