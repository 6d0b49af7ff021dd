//! The FMU side of the master loop allocates nothing per step: 10,000 steps of 1 ms of
//! `fmi2DoStep`, `fmi2GetReal(T_amb)` and an in-place `fmi2GetFMUstate` (an adaptive master's
//! rollback point), logging off, under a counting global allocator in this test binary that
//! counts the test thread only. The profile has no inputs. The state saves are counted apart.

use ambient_profile::{vr, AmbientProfile};
use fmi2_export::fmi2::fmi2Status::fmi2OK;
use fmi2_export::{fmu_api, testing};

#[global_allocator]
static ALLOCATOR: testing::CountingAllocator = testing::CountingAllocator::new();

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
    // Saving the state clones the model, and with it the `table` parameter (a String whose
    // default is not empty): one allocation per save, none per step.
    assert_eq!(
        counted.state_saves,
        testing::ALLOCATION_STEPS as u64 - 1,
        "{counted:?}"
    );
}
