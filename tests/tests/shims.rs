//! The C ABI and the FMI runtime that exports copy into their scratch crates
//! (export/src/shims/), compiled here against two kernels — the bundled two-mass chain,
//! whose FMU layout carries an amplitude law, and the Coulomb oscillator, whose FMU steps
//! its friction by Moreau's method — and driven through their `extern "C"` functions. The
//! per-model glue (names.rs, layout.rs, the oscillator's kernel) is export's own output,
//! committed under tests/shims/ and kept current by `cargo xtask gen`/`check`. Under
//! `cfg(test)` the functions are not exported by name, so both instances link into one
//! binary; clippy sees both files here.
// The sources are loaded once per kernel, on purpose.
#![allow(unsafe_code, clippy::duplicate_mod)]

use analysis::time::Drive;
use analysis::{Generated, Parametric, ValidSet};
use core::ffi::{CStr, c_char, c_int, c_uint, c_void};

// Each instance is whole; the tests call part of it.
#[path = "shims/chain.rs"]
#[allow(dead_code)]
mod chain;
#[path = "shims/friction.rs"]
#[allow(dead_code)]
mod friction;

const OK: c_int = 0;
const ERROR: c_int = 3;

fn text(p: *const c_char) -> Option<String> {
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

#[test]
fn the_committed_glue_is_what_the_export_writes() {
    let root = xtask::workspace_root();
    for (path, text) in xtask::shim_fixtures(&root).unwrap_or_else(|r| panic!("{}", r.render_plain())) {
        let committed = std::fs::read_to_string(root.join(&path)).unwrap_or_default();
        assert!(committed == text, "{} is stale: run `cargo xtask gen`", path.display());
    }
}

#[test]
fn the_c_abi_names_validates_and_assembles_as_the_kernel() {
    use chain::{c_abi, kernel};
    assert_eq!(text(c_abi::build_id()).as_deref(), Some("eom-build:two_mass_chain:fixture"));
    let params: Vec<String> = (0..kernel::NP).filter_map(|i| text(c_abi::param_name(i))).collect();
    assert_eq!(params, kernel::PARAMS.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    assert!(c_abi::param_name(kernel::NP).is_null() && c_abi::coord_name(kernel::N).is_null());
    assert_eq!(text(c_abi::coord_name(1)).as_deref(), Some(kernel::COORDS[1]));
    assert_eq!(text(c_abi::input_name(0)).as_deref(), Some(kernel::INPUTS[0]));
    let p = [1.0, 2.0, 100.0, 50.0, 1.0, 0.5];
    let mut msg = [0 as c_char; 128];
    assert_eq!(unsafe { c_abi::validate(p.as_ptr(), msg.as_mut_ptr(), msg.len()) }, 0);
    let bad = [f64::NAN, 2.0, 100.0, 50.0, 1.0, 0.5];
    assert_eq!(unsafe { c_abi::validate(bad.as_ptr(), msg.as_mut_ptr(), msg.len()) }, 1);
    assert!(text(msg.as_ptr()).is_some_and(|m| m.contains("m1")), "{:?}", text(msg.as_ptr()));
    assert_eq!(unsafe { c_abi::validate(core::ptr::null(), msg.as_mut_ptr(), msg.len()) }, -1);
    let (n, nu) = (kernel::N, kernel::NU);
    let (mut m, mut c, mut k, mut b0, mut b1) =
        (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * nu], vec![0.0; n * nu]);
    let status = unsafe { c_abi::assemble(p.as_ptr(), m.as_mut_ptr(), c.as_mut_ptr(), k.as_mut_ptr(), b0.as_mut_ptr(), b1.as_mut_ptr()) };
    assert_eq!(status, 0);
    let mut x = kernel::Matrices::zeros();
    kernel::assemble(&kernel::Params::from_slice(&p).unwrap(), &mut x);
    assert_eq!((m.as_slice(), k.as_slice(), b1.as_slice()), (x.m.as_flattened(), x.k.as_flattened(), x.b1.as_flattened()));
    let null = core::ptr::null_mut();
    assert_eq!(unsafe { c_abi::assemble(p.as_ptr(), m.as_mut_ptr(), null, k.as_mut_ptr(), b0.as_mut_ptr(), b1.as_mut_ptr()) }, -1);
    let mut derivative = |param| unsafe {
        c_abi::assemble_derivative(p.as_ptr(), param, m.as_mut_ptr(), c.as_mut_ptr(), k.as_mut_ptr(), b0.as_mut_ptr(), b1.as_mut_ptr())
    };
    assert_eq!((derivative(2), derivative(kernel::NP)), (0, 1));
}

#[test]
fn the_c_abi_gives_the_friction_elements() {
    use friction::c_abi;
    let p = [1.5, 600.0, 30.0];
    let (mut f, mut dq, mut du) = ([0.0], [0.0], [7.0]);
    assert_eq!(unsafe { c_abi::assemble_friction(p.as_ptr(), f.as_mut_ptr(), dq.as_mut_ptr(), du.as_mut_ptr()) }, 0);
    assert_eq!((f, dq, du), ([30.0], [1.0], [0.0]));
}

/// FMI callbacks with no logger.
fn callbacks<C: Default>() -> C {
    C::default()
}

/// An instance of an FMU module (`$m`), instantiated with its GUID.
macro_rules! instance {
    ($m:ident) => {{
        let cb = callbacks::<$m::fmi::Callbacks>();
        let guid = std::ffi::CString::new($m::layout::GUID).unwrap();
        let c = unsafe { $m::fmi::fmi2Instantiate(c"test".as_ptr(), 1, guid.as_ptr(), core::ptr::null(), &cb, 0, 0) };
        assert!(!c.is_null());
        c
    }};
}

/// Steps of `dt` over `steps` by `fmi2DoStep`, the displacements after each.
fn co_simulate(
    step: unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> c_int,
    get: &dyn Fn() -> Vec<f64>,
    c: *mut c_void,
    dt: f64,
    steps: usize,
) -> Vec<Vec<f64>> {
    (0..steps)
        .map(|k| {
            assert_eq!(unsafe { step(c, k as f64 * dt, dt, 1) }, OK);
            get()
        })
        .collect()
}

#[test]
fn the_fmu_runtime_follows_its_law_and_equals_the_newmark_response() {
    use chain::{fmi, layout};
    let c = instance!(chain);
    let wrong = unsafe { fmi::fmi2Instantiate(c"test".as_ptr(), 1, c"{not-it}".as_ptr(), core::ptr::null(), &callbacks(), 0, 0) };
    assert!(wrong.is_null(), "a foreign GUID is refused");
    // Before initialisation, a derivative needs the factorised matrices: an error, not a panic.
    let mut dx = [0.0; 4];
    assert_eq!(unsafe { fmi::fmi2GetReal(c, [layout::VR_DER_Q as c_uint].as_ptr(), 1, dx.as_mut_ptr()) }, OK, "ensured on demand");
    let x0 = 0.01;
    assert_eq!(unsafe { fmi::fmi2SetReal(c, [layout::VR_Q as c_uint].as_ptr(), 1, [x0].as_ptr()) }, OK);
    assert_eq!(unsafe { fmi::fmi2ExitInitializationMode(c) }, OK);
    let get = || {
        let mut q = [0.0; 2];
        let vr = [layout::VR_Q as c_uint, layout::VR_Q as c_uint + 1];
        assert_eq!(unsafe { fmi::fmi2GetReal(c, vr.as_ptr(), 2, q.as_mut_ptr()) }, OK);
        q.to_vec()
    };
    let (dt, steps) = (0.01, 100);
    let fmu = co_simulate(fmi::fmi2DoStep, &get, c, dt, steps);
    unsafe { fmi::fmi2FreeInstance(c) };
    // The law holds k2 at 70 (its instantaneous value at every |x2|), where the set says 50.
    let model = Generated::<kernels::generated::two_mass_chain::Kernel>::new();
    let set = ValidSet::new(&model, vec![1.0, 2.0, 100.0, 70.0, 1.0, 0.5]).unwrap();
    let newmark = |set: &ValidSet, fine: usize| {
        let q0 = nalgebra::DVector::from_vec(vec![x0, 0.0]);
        analysis::time::response_from(
            &set.checked().unwrap(),
            &set.friction(),
            &Drive::Free,
            Some(q0),
            (dt / fine as f64, steps * fine, fine),
        )
        .unwrap()
        .0
    };
    let off = |h: &analysis::time::TimeHistory| {
        (0..steps).map(|k| (fmu[k][0] - h.q[k + 1][0]).abs().max((fmu[k][1] - h.q[k + 1][1]).abs())).fold(0.0, f64::max)
    };
    // Newmark's error is second order in its step: halving it quarters the distance to the
    // FMU's RK4 (5e-4 s sub-steps, error of fourth order), so the two converge on one curve.
    let (coarse, fine) = (off(&newmark(&set, 100)), off(&newmark(&set, 200)));
    assert!(coarse < 2e-6 * x0 && fine < 0.3 * coarse, "the FMU against Newmark at dt/100 and dt/200: {coarse:e}, {fine:e} m");
    let worst = coarse;
    let with_set_value = ValidSet::new(&model, vec![1.0, 2.0, 100.0, 50.0, 1.0, 0.5]).unwrap();
    assert!(off(&newmark(&with_set_value, 100)) > 1e3 * worst, "the law is what moved the response");
}

#[test]
fn the_fmu_runtime_steps_friction_to_rest_in_the_dead_band_and_refuses_model_exchange() {
    use friction::{fmi, layout};
    let c = instance!(friction);
    let x0 = 0.2;
    assert_eq!(unsafe { fmi::fmi2SetReal(c, [layout::VR_Q as c_uint].as_ptr(), 1, [x0].as_ptr()) }, OK);
    assert_eq!(unsafe { fmi::fmi2ExitInitializationMode(c) }, OK);
    let mut dx = [0.0; 2];
    assert_eq!(unsafe { fmi::fmi2GetDerivatives(c, dx.as_mut_ptr(), 2) }, ERROR, "Co-Simulation only");
    let get = || {
        let mut q = [0.0];
        assert_eq!(unsafe { fmi::fmi2GetReal(c, [layout::VR_Q as c_uint].as_ptr(), 1, q.as_mut_ptr()) }, OK);
        q.to_vec()
    };
    let fmu = co_simulate(fmi::fmi2DoStep, &get, c, 0.01, 300);
    unsafe { fmi::fmi2FreeInstance(c) };
    // The exact stick–slip response: each half cycle loses 2F/k; it stops where |k x| ≤ F.
    let model = runtime::Runtime::load(&xtask::workspace_root().join("tests/models/coulomb_oscillator.eom")).unwrap();
    let set = ValidSet::new(&model as &dyn Parametric, vec![1.5, 600.0, 30.0]).unwrap();
    let q0 = nalgebra::DVector::from_vec(vec![x0]);
    let (h, _) =
        analysis::time::response_from(&set.checked().unwrap(), &set.friction(), &Drive::Free, Some(q0), (1e-4, 30_000, 100)).unwrap();
    let rest = h.q.last().unwrap()[0];
    assert!((600.0 * rest).abs() <= 30.0 * (1.0 + 1e-9), "{rest}");
    assert!((fmu[299][0] - rest).abs() < 2e-3 * x0, "Moreau's first-order rest {} against the exact {rest}", fmu[299][0]);
    let worst = (0..300).map(|k| (fmu[k][0] - h.q[k + 1][0]).abs()).fold(0.0, f64::max);
    assert!(worst < 0.02 * x0, "Moreau against the exact stick–slip: {worst:e} m");
}

#[test]
fn a_null_or_unready_instance_is_an_error_status_and_a_panic_is_fatal() {
    use chain::fmi;
    assert_eq!(unsafe { fmi::fmi2DoStep(core::ptr::null_mut(), 0.0, 0.01, 1) }, ERROR);
    let c = instance!(chain);
    assert_eq!(unsafe { fmi::fmi2DoStep(c, 0.0, -1.0, 1) }, ERROR, "a negative step");
    assert_eq!(unsafe { fmi::fmi2SetReal(c, [9999].as_ptr(), 1, [1.0].as_ptr()) }, ERROR, "no such value reference");
    assert_eq!(unsafe { fmi::fmi2GetReal(c, [9999].as_ptr(), 1, [0.0].as_mut_ptr()) }, ERROR, "no such value reference");
    // A parameter set the kernel refuses: validated at initialisation, an error status.
    assert_eq!(unsafe { fmi::fmi2SetReal(c, [0].as_ptr(), 1, [f64::NAN].as_ptr()) }, OK);
    assert_eq!(unsafe { fmi::fmi2ExitInitializationMode(c) }, ERROR);
    unsafe { fmi::fmi2FreeInstance(c) };
    assert_eq!(fmi::guard(4, || -> c_int { panic!("a bug") }), 4, "a panic inside an entry point is fmi2Fatal");
}
