//! A frequency sweep makes no allocation per point: the workspace owns every buffer.
// A counting global allocator is `unsafe impl` by nature; it forwards to `System`.
#![allow(unsafe_code)]

use kernels::analysis::System;
use kernels::analysis::frf::FrfWorkspace;
use kernels::generated::freight_car_13dof as car;
use std::alloc::{GlobalAlloc, Layout};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards every call unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract.
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract.
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn sweep_points_do_not_allocate() {
    let p = kernels::paramfile::parse::<car::Kernel>(kernels::data::LOADED_100T, "loaded").unwrap().params;
    let sys = System::of::<car::Kernel>(&p);
    let mut ws = FrfWorkspace::new(&sys);
    let _ = ws.solve(1.0).unwrap(); // warm
    let before = COUNT.with(Cell::get);
    let mut acc = 0.0;
    for k in 0..1000 {
        let h = ws.solve(0.5 + 0.2 * k as f64).unwrap();
        acc += h.get(10, 0).re;
    }
    assert_eq!(COUNT.with(Cell::get) - before, 0, "allocations during the sweep");
    assert!(acc.is_finite());
    // The counter works.
    let before = COUNT.with(Cell::get);
    drop(std::hint::black_box(vec![0u8; 32]));
    assert!(COUNT.with(Cell::get) > before);
}
