//! The FMU side of the master loop allocates nothing per step: 10,000 steps of 1 ms of
//! `fmi2SetReal(V_out, T_amb)`, `fmi2DoStep`, `fmi2GetReal(T)` and an in-place
//! `fmi2GetFMUstate` (an adaptive master's rollback point), logging off, with the inputs
//! changing every step, under a counting global allocator in this test binary that counts the
//! test thread only.

use fmi2_export::fmi2::fmi2Status::fmi2OK;
use fmi2_export::{fmu_api, testing};
use thermal_plant::{vr, ThermalPlant};

#[global_allocator]
static ALLOCATOR: testing::CountingAllocator = testing::CountingAllocator::new();

#[test]
fn ten_thousand_steps_allocate_nothing_after_the_first() {
    let counted = testing::check_no_allocation_per_step::<ThermalPlant>(
        &fmu_api!(thermal_plant),
        || ALLOCATOR.allocations(),
        |s| assert_eq!(s.init(0.0), fmi2OK),
        &[vr::V_OUT, vr::T_AMB],
        |k, t| if k == 0 { (t * 3.0).sin() } else { 25.0 + t },
        &[vr::T],
        1e-3,
    );
    // The model holds no heap data: saving its state in place copies it into the saved one.
    assert_eq!(counted.state_saves, 0, "{counted:?}");
}
