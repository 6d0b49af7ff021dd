//! The FMU side of the master loop allocates nothing per step: 10,000 steps of 1 ms of
//! `fmi2DoStep`, `fmi2GetReal(T_amb)` and an in-place `fmi2GetFMUstate` (an adaptive master's
//! rollback point), logging off, under a counting global allocator in this test binary that
//! counts the test thread only. The profile has no inputs. The state saves are counted apart:
//! the model's `clone_from` copies the `table` String and the profile's points into the buffers
//! of the state saved before, so they allocate nothing either.

use ambient_profile::{vr, AmbientProfile, MODE_TABLE};
use fmi2_export::fmi2::fmi2Status::fmi2OK;
use fmi2_export::{fmu_api, testing};

#[global_allocator]
static ALLOCATOR: testing::CountingAllocator = testing::CountingAllocator::new();

/// The steps of the ramp (the default mode), with the `table` parameter at its default.
#[test]
fn ten_thousand_steps_allocate_nothing_after_the_first() {
    let counted = testing::check_no_allocation_per_step::<AmbientProfile>(
        &fmu_api!(ambient_profile),
        || ALLOCATOR.allocations(),
        |s| assert_eq!(s.init(0.0), fmi2OK),
        &[],
        |_, _| 0.0,
        &[vr::T_AMB],
        1e-3,
    );
    assert_eq!(counted.state_saves, 0, "{counted:?}");
}

/// The table mode, whose profile holds the parsed points in a `Vec` next to the `table`
/// String: a save copies both in place.
#[test]
fn a_table_profile_saves_its_state_without_allocating() {
    let counted = testing::check_no_allocation_per_step::<AmbientProfile>(
        &fmu_api!(ambient_profile),
        || ALLOCATOR.allocations(),
        |s| {
            assert_eq!(s.set_integer(vr::MODE, MODE_TABLE), fmi2OK);
            assert_eq!(s.set_string(vr::TABLE, "0:20; 2:30; 5:25; 9:40"), fmi2OK);
            assert_eq!(s.init(0.0), fmi2OK);
        },
        &[],
        |_, _| 0.0,
        &[vr::T_AMB],
        1e-3,
    );
    assert_eq!(counted.state_saves, 0, "{counted:?}");
}
