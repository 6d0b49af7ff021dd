//! The FMU side of the master loop allocates nothing per step: 10,000 steps of 1 ms of
//! `fmi2SetReal(T_core, T_amb)`, `fmi2DoStep`, `fmi2GetReal(V_out)` and an in-place
//! `fmi2GetFMUstate` (an adaptive master's rollback point), logging off, with the inputs
//! changing every step (the rates are re-derived each step, and neurons spike), under a
//! counting global allocator in this test binary that counts the test thread only.

use fmi2_export::fmi2::fmi2Status::fmi2OK;
use fmi2_export::{fmu_api, testing};
use spiking_regulator::{vr, SpikingRegulator};

#[global_allocator]
static ALLOCATOR: testing::CountingAllocator = testing::CountingAllocator::new();

#[test]
fn ten_thousand_steps_allocate_nothing_after_the_first() {
    let counted = testing::check_no_allocation_per_step::<SpikingRegulator>(
        &fmu_api!(spiking_regulator),
        || ALLOCATOR.allocations(),
        // With feedforward, so that both inputs' rates are re-derived every step (without
        // it T_amb feeds no neuron).
        |s| {
            assert_eq!(s.set_boolean(vr::FEEDFORWARD, true), fmi2OK);
            assert_eq!(s.init(0.0), fmi2OK);
        },
        &[vr::T_CORE, vr::T_AMB],
        // T_core swings around the set point, T_amb follows a ramp: both change every step.
        |k, t| {
            if k == 0 {
                39.83 + 0.5 * (t / 2.0).sin()
            } else {
                25.0 + t
            }
        },
        &[vr::V_OUT, vr::U],
        1e-3,
    );
    // The model holds no heap data: saving its state in place copies it into the saved one.
    assert_eq!(counted.state_saves, 0, "{counted:?}");
}
