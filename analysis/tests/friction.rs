//! Coulomb friction against closed forms no one here derived: J. P. Den Hartog, "Forced
//! vibrations with combined Coulomb and viscous friction", Trans. ASME 53 (1931) (also
//! Phil. Mag. 9, 1930): the exact steady amplitude of m ẍ + k x + F sgn ẋ = F0 sin ωt
//! for motion without stops, X = (F0/k)·sqrt(V0² − (F/F0)²·U²), V0 = 1/(1 − r²),
//! U = tan(π/(2r))/r, r = ω/ωn; and the describing function's
//! X = (F0/k)·sqrt(1 − (4F/(πF0))²)/|1 − r²|.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use analysis::harmonic::{self, ElementState};
use analysis::track::Output;
use analysis::{AnalysisError, Friction, Outputs, System, statistical, stick_slip};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

fn oscillator(m: f64, k: f64, f: f64) -> (System, Friction) {
    let d = |v: f64| DMatrix::from_element(1, 1, v);
    let sys = System {
        m: d(m),
        c: d(0.0),
        k: d(k),
        b0: d(1.0),
        b1: d(0.0),
        coords: vec!["x".into()],
        coord_units: vec!["m".into()],
        inputs: vec!["F".into()],
        input_units: vec!["N".into()],
    };
    (sys, Friction { labels: vec!["x".into()], magnitude: vec![f], dq: d(1.0), du: DMatrix::zeros(1, 1) })
}

fn den_hartog(f0: f64, k: f64, f: f64, r: f64) -> f64 {
    let v0 = 1.0 / (1.0 - r * r);
    let u = (PI / (2.0 * r)).tan() / r;
    f0 / k * (v0 * v0 - (f / f0 * u).powi(2)).sqrt()
}

/// The largest |x| over the last period of `periods` periods of the drive from rest.
fn steady_amplitude(sys: &System, fr: &Friction, f0: f64, omega: f64, per_period: usize, periods: usize) -> (f64, f64) {
    let dt = 2.0 * PI / omega / per_period as f64;
    let mut amp = vec![0.0_f64; periods + 1];
    stick_slip::integrate(
        sys,
        fr,
        dt,
        per_period * periods,
        (DVector::zeros(1), DVector::zeros(1)),
        &mut |t, u, ud| {
            u[0] = f0 * (omega * t).sin();
            ud[0] = f0 * omega * (omega * t).cos();
        },
        &mut |s, _, q, _, _| {
            let p = (s / per_period).min(periods - 1);
            amp[p] = amp[p].max(q[0].abs());
        },
    )
    .unwrap();
    (amp[periods - 2], amp[periods - 1])
}

#[test]
fn the_time_response_reaches_den_hartogs_exact_amplitude_and_the_describing_function_is_within_five_percent() {
    let (m, k, f, f0) = (1.5, 600.0, 30.0, 100.0);
    let (sys, fr) = oscillator(m, k, f);
    let wn = (k / m).sqrt();
    for r in [0.8, 1.6, 2.5] {
        let exact = den_hartog(f0, k, f, r);
        // 1000 steps a period: Newmark's and the sampling's errors are ~1e-5 of X.
        let (before, last) = steady_amplitude(&sys, &fr, f0, r * wn, 1000, 150);
        assert!((last - before).abs() < 1e-7 * exact, "r = {r}: not yet steady ({before} → {last})");
        assert!((last - exact).abs() < 1e-4 * exact, "r = {r}: time domain {last}, Den Hartog {exact}");
        let h = harmonic::response(&sys, &Outputs::default(), &fr, "F", f0, &["x".into()], vec![r * wn / (2.0 * PI)]).unwrap();
        let df = h.response.h[0][0].norm() * f0;
        let closed = f0 / k * (1.0 - (4.0 * f / (PI * f0)).powi(2)).sqrt() / (1.0 - r * r).abs();
        assert!((df - closed).abs() < 1e-9 * closed, "r = {r}: describing function {df}, its closed form {closed}");
        // Measured: 2.2 %, 2.8 %, 3.9 % from the exact amplitude at r = 0.8, 1.6, 2.5.
        assert!((df - exact).abs() < 0.05 * exact, "r = {r}: describing function {df}, exact {exact}");
    }
}

#[test]
fn a_drive_below_the_friction_moves_nothing_in_either_model() {
    // F0 < F: the drive never overcomes the friction; 4F/π > F0: neither does its first harmonic.
    let (m, k, f, f0) = (1.5, 600.0, 30.0, 25.0);
    let (sys, fr) = oscillator(m, k, f);
    let omega = 0.7 * (k / m).sqrt();
    let (_, last) = steady_amplitude(&sys, &fr, f0, omega, 200, 5);
    // Stuck from the start: at rest but for rounding.
    assert!(last < 1e-15 * f0 / k, "{last}");
    let h = harmonic::response(&sys, &Outputs::default(), &fr, "F", f0, &["x".into()], vec![omega / (2.0 * PI)]).unwrap();
    assert!(h.response.h[0][0].norm() < 1e-15, "{}", h.response.h[0][0]);
    assert!(matches!(h.states[0][0], ElementState::Stuck { force } if force <= 4.0 * f / PI));
}

/// Gaussian samples (splitmix64 and Box–Muller), deterministic.
fn gaussians(n: usize, sigma: f64, seed: u64) -> Vec<f64> {
    let mut state = seed;
    let mut unit = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n).map(|_| sigma * (-2.0 * unit().max(1e-300).ln()).sqrt() * (2.0 * PI * unit()).cos()).collect()
}

/// The RMS of x over 20 batches after the transient, and the standard error of that RMS
/// from the batches' spread, for a force that interpolates `samples` linearly at `tau`.
fn monte_carlo_rms(sys: &System, fr: &Friction, samples: &[f64], tau: f64, total: f64, dt: f64) -> (f64, f64) {
    let (skip, n) = (50.0, samples.len());
    let steps = (total / dt) as usize;
    let mut batches = [(0.0_f64, 0_usize); 20];
    stick_slip::integrate(
        sys,
        fr,
        dt,
        steps,
        (DVector::zeros(1), DVector::zeros(1)),
        &mut |t, u, ud| {
            let k = ((t / tau).floor() as usize).min(n - 2);
            let a = t / tau - k as f64;
            u[0] = samples[k] + a * (samples[k + 1] - samples[k]);
            ud[0] = (samples[k + 1] - samples[k]) / tau;
        },
        &mut |_, t, q, _, _| {
            if t > skip {
                let b = &mut batches[(((t - skip) / (total - skip)) * 20.0).min(19.0) as usize];
                b.0 += q[0] * q[0];
                b.1 += 1;
            }
        },
    )
    .unwrap();
    let rms: Vec<f64> = batches.iter().map(|(s, c)| (s / *c as f64).sqrt()).collect();
    let mean = rms.iter().sum::<f64>() / 20.0;
    let sd = (rms.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / 19.0).sqrt();
    (mean, sd / 20f64.sqrt())
}

#[test]
fn statistical_linearisation_is_within_fifteen_percent_of_monte_carlo_under_white_noise() {
    // m = 1 kg, 1 Hz, F = 2 N; the force interpolates Gaussian samples of σ = 10 N every
    // τ = 10 ms linearly: its one-sided PSD is 2σ²τ·sinc⁴(fτ), flat to 0.1 % below 3 Hz.
    let wn = 2.0 * PI;
    let (sys, fr) = oscillator(1.0, wn * wn, 2.0);
    let (sigma, tau) = (10.0, 0.01);
    let freqs: Vec<f64> = (1..=20_000).map(|k| k as f64 * 0.0025).collect();
    let sinc = |x: f64| if x == 0.0 { 1.0 } else { (PI * x).sin() / (PI * x) };
    let psd: Vec<f64> = freqs.iter().map(|f| 2.0 * sigma * sigma * tau * sinc(f * tau).powi(4)).collect();
    let x = [Output { name: "x".into(), unit: "m".into(), q: vec![(0, 1.0)], u: vec![], derivative: 0 }];
    let (rms, lin) = statistical::input_response(&sys, &fr, 0, &psd, &x, &freqs).unwrap();
    // σ_v and c are consistent: c = sqrt(2/π)·F/σ_v.
    assert!((lin.damping[0] * lin.sigma_v[0] - statistical::GAUSSIAN * 2.0).abs() < 1e-8, "{lin:?}");
    let (total, dt) = (1000.0, 4e-3);
    let samples = gaussians((total / tau) as usize + 2, sigma, 0x1234_5678_9abc_def0);
    // The Monte-Carlo machinery on the linearised (viscous) model, whose RMS the spectral
    // calculation gives exactly: agreement within four standard errors (measured: 0.5 %).
    let linear = fr.damped(&sys, &lin.damping);
    let (mc_linear, se_linear) = monte_carlo_rms(&linear, &Friction::none(1, 1), &samples, tau, total, dt);
    assert!((mc_linear - rms[0]).abs() < 4.0 * se_linear, "linear: Monte Carlo {mc_linear} ± {se_linear}, spectral {}", rms[0]);
    // The nonlinear model: statistical linearisation assumes a Gaussian Δ̇, which dry
    // friction makes it not; measured, it underestimates the RMS by 10 % (Monte Carlo
    // standard error 2 %). Tolerance 15 %: that approximation error and the sampling error.
    let (mc, se) = monte_carlo_rms(&sys, &fr, &samples, tau, total, dt);
    assert!((rms[0] / mc - 1.0).abs() < 0.15, "friction: Monte Carlo {mc} ± {se}, statistical linearisation {}", rms[0]);
}

#[test]
fn one_mass_matches_the_closed_form_and_sticks_below_the_threshold() {
    let (m, k, f, f0) = (2.0, 800.0, 30.0, 100.0);
    let (sys, fr) = oscillator(m, k, f);
    let wn = (k / m).sqrt();
    for r in [0.3, 0.7, 1.3, 2.5] {
        let hz = r * wn / (2.0 * PI);
        let h = harmonic::response(&sys, &Outputs::default(), &fr, "F", f0, &["x".into()], vec![hz]).unwrap();
        let x = h.response.h[0][0].norm() * f0;
        let a = 4.0 * f / (PI * f0);
        let want = f0 / k * (1.0 - a * a).sqrt() / (1.0 - r * r).abs();
        assert!((x - want).abs() <= 1e-9 * want, "r = {r}: {x} vs {want}");
        assert!(matches!(h.states[0][0], ElementState::Slipping { amplitude, .. } if (amplitude - x).abs() <= 1e-9 * x));
    }
    // F0 ≤ 4F/π: the drive cannot overcome the friction's first harmonic.
    let hz = 0.7 * wn / (2.0 * PI);
    let h = harmonic::response(&sys, &Outputs::default(), &fr, "F", 35.0, &["x".into()], vec![hz]).unwrap();
    assert!(h.response.h[0][0].norm() < 1e-15, "{}", h.response.h[0][0]);
    assert!(matches!(h.states[0][0], ElementState::Stuck { force } if (force - 35.0).abs() < 1e-12));
}

#[test]
fn bad_amplitudes_and_frequencies_are_named() {
    let (sys, fr) = oscillator(1.0, 1.0, 0.1);
    let o = Outputs::default();
    for (a, f) in [(0.0, 1.0), (f64::NAN, 1.0), (1.0, 0.0), (1.0, -2.0)] {
        let e = harmonic::response(&sys, &o, &fr, "F", a, &["x".into()], vec![f]).unwrap_err();
        assert!(matches!(e, AnalysisError::OutOfRange(_)), "{e}");
    }
}

#[test]
fn free_decay_loses_four_f_over_k_per_cycle_and_stops_in_the_dead_band() {
    // x0 = 1, F/k = 0.03: each half cycle is a cosine about ±F/k, so the turning points
    // are x_{j+1} = −x_j + 2F/k·sgn(x_j): −0.94, 0.88, …, +0.04 (j = 16), then +0.02,
    // inside |x| ≤ F/k, where the spring cannot overcome the friction: it stops there.
    let (m, k, f) = (1.0, 100.0, 3.0);
    let (sys, fr) = oscillator(m, k, f);
    let dt = 1e-4;
    let mut last = (0.0, 0.0);
    let mut turning = Vec::new();
    let mut prev_v = 0.0_f64;
    stick_slip::integrate(
        &sys,
        &fr,
        dt,
        80_000,
        (DVector::from_element(1, 1.0), DVector::zeros(1)),
        &mut |_, u, ud| {
            u[0] = 0.0;
            ud[0] = 0.0;
        },
        &mut |_, _, q, v, _| {
            if prev_v != 0.0 && (v[0] == 0.0 || v[0].signum() != prev_v.signum()) {
                turning.push(q[0]);
            }
            prev_v = v[0];
            last = (q[0], v[0]);
        },
    )
    .unwrap();
    // Amplitudes 1 − 0.06·j at the turning points, alternating in sign.
    for (j, x) in turning.iter().enumerate().take(16) {
        let want = (1.0 - 0.06 * (j + 1) as f64) * if j % 2 == 0 { -1.0 } else { 1.0 };
        assert!((x - want).abs() < 1e-5, "turning point {j}: {x} vs {want}");
    }
    assert!((last.0 - 0.02).abs() < 1e-9 && last.1 == 0.0, "{last:?}");
}

#[test]
fn without_friction_the_describing_function_is_the_linear_frf() {
    // Two masses on a moving base with viscous dampers and no friction: H(jω)·A / A.
    let d = |rows: usize, cols: usize, v: &[f64]| DMatrix::from_row_slice(rows, cols, v);
    let sys = System {
        m: d(2, 2, &[2.0, 0.0, 0.0, 1.0]),
        c: d(2, 2, &[11.0, -1.0, -1.0, 1.0]),
        k: d(2, 2, &[600.0, -200.0, -200.0, 200.0]),
        b0: d(2, 1, &[400.0, 0.0]),
        b1: d(2, 1, &[10.0, 0.0]),
        coords: vec!["x1".into(), "x2".into()],
        coord_units: vec!["m".into(), "m".into()],
        inputs: vec!["u".into()],
        input_units: vec!["m".into()],
    };
    let rows = vec!["x1".to_string(), "x2".to_string()];
    let freqs = vec![0.5, 2.0, 3.1, 8.0];
    let linear = analysis::frf::response(&sys, &Outputs::default(), &["u".into()], &rows, freqs.clone()).unwrap();
    let df = harmonic::response(&sys, &Outputs::default(), &Friction::none(2, 1), "u", 0.01, &rows, freqs).unwrap();
    for (a, b) in linear.h.iter().flatten().zip(df.response.h.iter().flatten()) {
        assert!((a - b).norm() <= 1e-12 * a.norm(), "{a} vs {b}");
    }
    assert!(df.states.iter().all(|s| s.is_empty()));
}

#[test]
fn an_element_that_pushes_on_nothing_here_changes_nothing() {
    // `friction F on a*x` with a = 0 at this set: ∂Δ/∂q is a zero row. The time response
    // is the frictionless one, the statistical damper 0 (not a singular stuck system, not
    // an infinite effective mass).
    let (sys, mut fr) = oscillator(1.0, 100.0, 2.0);
    fr.dq = DMatrix::zeros(1, 1);
    let drive = |t: f64, u: &mut [f64], ud: &mut [f64]| {
        u[0] = (7.0 * t).sin();
        ud[0] = 7.0 * (7.0 * t).cos();
    };
    let run = |fr: &Friction| {
        let mut xs = Vec::new();
        let mut input = drive;
        stick_slip::integrate(&sys, fr, 1e-3, 500, (DVector::zeros(1), DVector::zeros(1)), &mut input, &mut |_, _, q, _, _| xs.push(q[0]))
            .unwrap();
        xs
    };
    assert_eq!(run(&fr), run(&Friction::none(1, 1)));
    let x = [Output { name: "x".into(), unit: "m".into(), q: vec![(0, 1.0)], u: vec![], derivative: 0 }];
    let freqs: Vec<f64> = (1..=100).map(|k| k as f64 * 0.1).collect();
    let (_, lin) = statistical::input_response(&sys, &fr, 0, &vec![1.0; 100], &x, &freqs).unwrap();
    assert_eq!((lin.damping[0], lin.locked[0]), (0.0, false));
}
