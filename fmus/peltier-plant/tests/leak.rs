//! A thousand instantiate/free cycles leak nothing: a counting global allocator in this test
//! binary (its only test, so no other thread allocates meanwhile) sees the same live bytes
//! before and after.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

use fmi2_export::fmi2::fmi2Status::fmi2OK;
use fmi2_export::{fmu_api, testing};
use peltier_plant::PeltierPlant;

struct Counting;
static LIVE: AtomicIsize = AtomicIsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, Ordering::SeqCst);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::SeqCst);
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn thousand_cycles_leak_nothing() {
    testing::check_no_leak::<PeltierPlant>(
        &fmu_api!(peltier_plant),
        || LIVE.load(Ordering::SeqCst),
        |s| {
            assert_eq!(s.init(0.0), fmi2OK);
        },
    );
}
