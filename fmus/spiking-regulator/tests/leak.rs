//! A thousand instantiate/free cycles leak nothing: a counting global allocator in this test
//! binary, counting only the test thread's allocations, sees the same live bytes
//! before and after.

use fmi2_export::fmi2::fmi2Status::fmi2OK;
use fmi2_export::{fmu_api, testing};
use spiking_regulator::{vr, SpikingRegulator};

#[global_allocator]
static ALLOCATOR: testing::CountingAllocator = testing::CountingAllocator::new();

#[test]
fn thousand_cycles_leak_nothing() {
    testing::check_no_leak::<SpikingRegulator>(
        &fmu_api!(spiking_regulator),
        || ALLOCATOR.live(),
        |s| {
            assert_eq!(s.set_boolean(vr::FEEDFORWARD, true), fmi2OK);
            assert_eq!(s.init(0.0), fmi2OK);
            assert_eq!(s.set_real(vr::T_CORE, 39.83), fmi2OK);
        },
    );
}
