//! A control step must not allocate: this test binary counts every allocation made by the
//! global allocator while mapping and smoothing a varied stream of inputs.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use torso_core::config::DeviceConfig;
use torso_core::mapping::Mapping;
use torso_core::profile::ProfileFile;
use torso_core::smoothing::Smoother;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn mapping_and_smoothing_allocate_nothing() {
    let device = DeviceConfig::default().validate().unwrap();
    let profile = ProfileFile::neutral(5).validate(&device).unwrap();
    let mapping = Mapping::new(device, profile);
    let mut smoother = Smoother::new(mapping.device().smoothing, mapping.device().smoothing_tau_s);
    let inputs: Vec<(f64, [f64; 5])> = (0..2000)
        .map(|i| {
            let x = i as f64;
            (
                (x * 0.37).sin() * 0.8,
                [x % 7.0, (x * 3.0) % 40.0, 20.0, x % 11.0, 0.0],
            )
        })
        .collect();
    // Sanity: the counter works (this Vec allocated).
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > 0);
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut acc = 0.0;
    for (theta, l) in &inputs {
        let o = mapping.map(*theta, l);
        let (v, w) = smoother.step(o.v, o.w, 0.01);
        acc += v + w;
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(acc.is_finite());
    assert_eq!(after - before, 0, "the control step allocated");
}
