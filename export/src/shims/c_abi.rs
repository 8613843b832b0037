//! The C ABI of one generated kernel (the sibling module `kernel`) and its names (the
//! sibling `names`: NUL-terminated tables and the build id). `eom export c` copies this
//! file verbatim into the library's scratch crate (export/src/c.rs), whose root defines
//! `exported!` to prefix each symbol with the model's name (`rig_validate`); the workspace
//! compiles and calls it against bundled kernels in tests/tests/shims.rs, where the
//! functions are plain Rust (`cfg(test)`: no exported symbol, so two instances can link).
//!
//! Every pointer may be NULL (-1, nothing read or written); arrays are row-major `double`
//! of the sizes the header states. Nothing here can panic: no index is unchecked and no
//! value unwrapped.

use super::kernel;
use super::names::{BUILD_ID, COORDS_C, INPUTS_C, OUTPUTS_C, PARAMS_C};
use core::ffi::c_char;

#[cfg_attr(not(test), unsafe(export_name = exported!("_build_id")))]
pub extern "C" fn build_id() -> *const c_char {
    BUILD_ID.as_ptr().cast()
}

/// Entry `i` of a table of NUL-terminated names, or NULL past its end.
fn c_name(names: &[&'static [u8]], i: usize) -> *const c_char {
    names.get(i).map_or(core::ptr::null(), |n| n.as_ptr().cast())
}

unsafe fn params(p: *const f64) -> Option<kernel::Params> {
    if p.is_null() {
        return None;
    }
    kernel::Params::from_slice(unsafe { core::slice::from_raw_parts(p, kernel::NP) })
}

unsafe fn put(src: &[f64], dst: *mut f64) {
    unsafe { core::ptr::copy_nonoverlapping(src.as_ptr(), dst, src.len()) };
}

fn any_null(ptrs: &[*mut f64]) -> bool {
    ptrs.iter().any(|p| p.is_null())
}

#[cfg_attr(not(test), unsafe(export_name = exported!("_param_name")))]
pub extern "C" fn param_name(i: usize) -> *const c_char {
    c_name(&PARAMS_C, i)
}

#[cfg_attr(not(test), unsafe(export_name = exported!("_coord_name")))]
pub extern "C" fn coord_name(i: usize) -> *const c_char {
    c_name(&COORDS_C, i)
}

#[cfg_attr(not(test), unsafe(export_name = exported!("_input_name")))]
pub extern "C" fn input_name(i: usize) -> *const c_char {
    c_name(&INPUTS_C, i)
}

#[cfg_attr(not(test), unsafe(export_name = exported!("_output_name")))]
pub extern "C" fn output_name(i: usize) -> *const c_char {
    c_name(&OUTPUTS_C, i)
}

#[cfg_attr(not(test), unsafe(export_name = exported!("_validate")))]
pub unsafe extern "C" fn validate(p: *const f64, msg: *mut c_char, len: usize) -> i32 {
    let Some(p) = (unsafe { params(p) }) else { return -1 };
    match p.validate() {
        Ok(()) => 0,
        Err(e) => {
            if !msg.is_null() && len > 0 {
                let text = e.to_string();
                let n = text.len().min(len - 1);
                unsafe {
                    core::ptr::copy_nonoverlapping(text.as_ptr().cast::<c_char>(), msg, n);
                    *msg.add(n) = 0;
                }
            }
            1
        }
    }
}

unsafe fn write_matrices(x: &kernel::Matrices, out: [*mut f64; 5]) {
    unsafe {
        put(x.m.as_flattened(), out[0]);
        put(x.c.as_flattened(), out[1]);
        put(x.k.as_flattened(), out[2]);
        put(x.b0.as_flattened(), out[3]);
        put(x.b1.as_flattened(), out[4]);
    }
}

#[cfg_attr(not(test), unsafe(export_name = exported!("_assemble")))]
pub unsafe extern "C" fn assemble(p: *const f64, m: *mut f64, c: *mut f64, k: *mut f64, b0: *mut f64, b1: *mut f64) -> i32 {
    let out = [m, c, k, b0, b1];
    let Some(p) = (unsafe { params(p) }) else { return -1 };
    if any_null(&out) {
        return -1;
    }
    let mut x = kernel::Matrices::zeros();
    kernel::assemble(&p, &mut x);
    unsafe { write_matrices(&x, out) };
    0
}

#[cfg_attr(not(test), unsafe(export_name = exported!("_assemble_derivative")))]
pub unsafe extern "C" fn assemble_derivative(
    p: *const f64,
    param: usize,
    m: *mut f64,
    c: *mut f64,
    k: *mut f64,
    b0: *mut f64,
    b1: *mut f64,
) -> i32 {
    let out = [m, c, k, b0, b1];
    let Some(p) = (unsafe { params(p) }) else { return -1 };
    if any_null(&out) {
        return -1;
    }
    let mut x = kernel::Matrices::zeros();
    let known = kernel::assemble_derivative(&p, param, &mut x);
    unsafe { write_matrices(&x, out) };
    if known { 0 } else { 1 }
}

#[cfg_attr(not(test), unsafe(export_name = exported!("_assemble_load")))]
pub unsafe extern "C" fn assemble_load(p: *const f64, q0: *mut f64) -> i32 {
    let Some(p) = (unsafe { params(p) }) else { return -1 };
    if q0.is_null() {
        return -1;
    }
    let mut x = [0.0; kernel::N];
    kernel::assemble_load(&p, &mut x);
    unsafe { put(&x, q0) };
    0
}

#[cfg_attr(not(test), unsafe(export_name = exported!("_assemble_outputs")))]
pub unsafe extern "C" fn assemble_outputs(p: *const f64, cq: *mut f64, cv: *mut f64, ca: *mut f64, d: *mut f64) -> i32 {
    let Some(p) = (unsafe { params(p) }) else { return -1 };
    if any_null(&[cq, cv, ca, d]) {
        return -1;
    }
    let (mut a, mut b, mut e, mut f) =
        ([[0.0; kernel::N]; kernel::NY], [[0.0; kernel::N]; kernel::NY], [[0.0; kernel::N]; kernel::NY], [[0.0; kernel::NU]; kernel::NY]);
    kernel::assemble_outputs(&p, &mut a, &mut b, &mut e, &mut f);
    unsafe {
        put(a.as_flattened(), cq);
        put(b.as_flattened(), cv);
        put(e.as_flattened(), ca);
        put(f.as_flattened(), d);
    }
    0
}

#[cfg_attr(not(test), unsafe(export_name = exported!("_assemble_friction")))]
pub unsafe extern "C" fn assemble_friction(p: *const f64, f: *mut f64, dq: *mut f64, du: *mut f64) -> i32 {
    let Some(p) = (unsafe { params(p) }) else { return -1 };
    if any_null(&[f, dq, du]) {
        return -1;
    }
    let (mut a, mut b, mut e) = ([0.0; kernel::NF], [[0.0; kernel::N]; kernel::NF], [[0.0; kernel::NU]; kernel::NF]);
    kernel::assemble_friction(&p, &mut a, &mut b, &mut e);
    unsafe {
        put(&a, f);
        put(b.as_flattened(), dq);
        put(e.as_flattened(), du);
    }
    0
}
