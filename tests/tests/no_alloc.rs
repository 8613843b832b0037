//! `assemble` and the frequency-response sweep allocate nothing: a counting global
//! allocator watches them.
// A global allocator is `unsafe impl` by nature; it only forwards to `System` and counts.
#![allow(unsafe_code)]

use kernels::Model;
use kernels::generated::{single_truck_lateral as truck, two_mass_chain as chain};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while `f` runs.
fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

fn assemble_many<M: Model>(values: &[f64]) -> usize {
    let p = M::params_from_slice(values).unwrap();
    let mut out = M::Matrices::default();
    allocations_in(|| {
        for _ in 0..1000 {
            M::assemble(std::hint::black_box(&p), &mut out);
        }
        std::hint::black_box(&out);
    })
}

#[test]
fn the_counter_sees_allocations() {
    // Guard against a counter that cannot fail.
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 64]))) >= 1);
}

#[test]
fn assemble_does_not_allocate() {
    assert_eq!(assemble_many::<chain::Kernel>(&[1.0; chain::NP]), 0);
    assert_eq!(assemble_many::<truck::Kernel>(&[1.5; truck::NP]), 0);
}

#[test]
fn assemble_derivative_does_not_allocate() {
    use kernels::generated::freight_car_13dof as car;
    let p = freightcar::data::params::<car::Kernel>(freightcar::data::LOADED_100T, "loaded").unwrap();
    let (mut dense, mut values) = (car::Matrices::zeros(), car::Values::zeros());
    let mut acc = 0.0;
    let n = allocations_in(|| {
        for k in 0..=car::NP {
            assert_eq!(car::assemble_derivative(std::hint::black_box(&p), k, &mut dense), k < car::NP);
            assert_eq!(car::assemble_derivative_values(std::hint::black_box(&p), k, &mut values), k < car::NP);
            acc += dense.k[3][3] + values.k.iter().sum::<f64>();
        }
    });
    assert_eq!(n, 0);
    assert!(acc.is_finite());
}

#[test]
fn validate_does_not_allocate() {
    let p = truck::Params::from_slice(&[2.0; truck::NP]).unwrap();
    assert_eq!(allocations_in(|| assert!(std::hint::black_box(&p).validate().is_ok())), 0);
}

#[test]
fn frf_sweep_points_do_not_allocate() {
    use analysis::System;
    use analysis::frf::FrfWorkspace;
    use kernels::generated::freight_car_13dof as car;
    let p = freightcar::data::params::<car::Kernel>(freightcar::data::LOADED_100T, "loaded").unwrap();
    let sys = System::of::<car::Kernel>(&p);
    let mut ws = FrfWorkspace::new(&sys);
    let mut acc = 0.0;
    let n = allocations_in(|| {
        for k in 0..1000 {
            acc += ws.solve(0.5 + 0.2 * k as f64).unwrap().get(10, 0).re;
        }
    });
    assert_eq!(n, 0, "allocations during the sweep");
    assert!(acc.is_finite());
}
