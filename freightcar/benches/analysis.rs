//! Analysis benchmarks on the loaded freight car: modes, one FRF point, a 1000-point sweep
//! of all 24 inputs, a rail-joint speed sweep, the band scan and a study, one gradient of
//! the truck-hunting speed (exact beside central differences) and one optimisation run.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use analysis::frf::{FrfWorkspace, log_sweep};
use analysis::track::{self, Output, RailJoints, TrackResponse};
use analysis::{System, modes};
use criterion::{Criterion, criterion_group, criterion_main};
use kernels::generated::freight_car_13dof as car;
use std::hint::black_box;

fn loaded() -> car::Params {
    freightcar::data::params::<car::Kernel>(freightcar::data::LOADED_100T, "loaded").expect("bundled data")
}

fn benches(c: &mut Criterion) {
    let p = loaded();
    let sys = System::of::<car::Kernel>(&p);
    c.bench_function("modes/undamped", |b| b.iter(|| black_box(modes::undamped(black_box(&sys)).expect("modes"))));
    c.bench_function("modes/damped", |b| b.iter(|| black_box(modes::damped(black_box(&sys)).expect("modes"))));
    // The Monte Carlo quantity from the eigenvalues alone, beside `damped` (shapes and labels).
    c.bench_function("modes/least_damping_eigenvalues_only", |b| {
        b.iter(|| black_box(modes::least_damping(black_box(&sys)).expect("modes")))
    });
    let mut ws = FrfWorkspace::new(&sys);
    c.bench_function("frf/point_all_24_inputs", |b| {
        b.iter(|| {
            let h = ws.solve(black_box(2.0 * std::f64::consts::PI * 1.7)).expect("regular");
            black_box(h.get(0, 0));
        })
    });
    let freqs: Vec<f64> = log_sweep(0.1, 30.0, 1000).expect("sweep").iter().map(|f| 2.0 * std::f64::consts::PI * f).collect();
    c.bench_function("frf/sweep_1000_points_all_24_inputs", |b| {
        b.iter(|| {
            for &w in &freqs {
                let h = ws.solve(w).expect("regular");
                black_box(h.get(12, 23));
            }
        })
    });
    let wheels = freightcar::car::wheels(&sys, p.l, p.a).expect("wheels");
    let outputs = vec![Output {
        name: "theta_f".into(),
        unit: "rad".into(),
        q: vec![(sys.coord("theta_f").expect("coord"), 1.0)],
        u: vec![],
        derivative: 0,
    }];
    let mut tr = TrackResponse::new(&sys, wheels, outputs);
    let joints = RailJoints::staggered_39ft();
    c.bench_function("track/speed_sweep_100_speeds_20_harmonics", |b| {
        let speeds: Vec<f64> = (0..100).map(|i| 2.0 + 0.3 * i as f64).collect();
        b.iter(|| black_box(track::speed_sweep(&mut tr, &joints, &speeds, |_| {}).expect("response")))
    });
}

fn hunting(c: &mut Criterion) {
    use analysis::Generated;
    use analysis::stability::SpeedFamily;
    use kernels::generated::freight_car_13dof_creep as creep;
    let p = freightcar::data::layered::<car::Kernel, creep::Kernel>(
        (freightcar::data::LOADED_100T, "loaded"),
        (freightcar::data::CREEP_LOADED_100T, "creep"),
    )
    .expect("bundled data");
    let model = Generated::<creep::Kernel>::new();
    let family = |p: &creep::Params| SpeedFamily::new(&model, Generated::<creep::Kernel>::values(p), "V").expect("valid set");
    let f = family(&p);
    let spec = analysis::bands::ScanSpec { v_min: 1.0, v_max: 60.0, step: 0.5, tol: 0.01 };
    c.bench_function("stability/bands_1_to_60_m_s", |b| {
        b.iter(|| black_box(analysis::bands::scan(black_box(&f), spec, &[], |_| {}).expect("scan")))
    });
    // A band map's unit of work, a full solve at one speed, beside what following one root
    // to the next speed by Newton costs (one factorisation of Z(λ) for its null vectors).
    let at_30 = f.checked_at(30.0).expect("matrices");
    c.bench_function("stability/eigenvalues_one_speed", |b| {
        b.iter(|| black_box(analysis::stability::eigenvalues(black_box(&f), 30.0).expect("roots")))
    });
    let lam = analysis::stability::eigenvalues(&f, 30.0)
        .expect("roots")
        .into_iter()
        .filter(|l| l.im > 0.0)
        .max_by(|a, b| a.re.total_cmp(&b.re))
        .expect("a pair");
    c.bench_function("stability/null_vectors_one_root", |b| {
        b.iter(|| black_box(analysis::sensitivity::null_vectors(black_box(&at_30), black_box(lam)).expect("vectors")))
    });
    let near: Vec<usize> = (0..=118)
        .map(|i| {
            let ev = analysis::stability::eigenvalues(&f, 1.0 + 0.5 * i as f64).expect("roots");
            ev.iter().filter(|l| l.im >= 0.0 && l.re > -2.0).count()
        })
        .collect();
    eprintln!(
        "band map grid: {}–{} roots (Im λ ≥ 0) within 2 1/s of the imaginary axis at each of the 119 grid speeds",
        near.iter().min().expect("speeds"),
        near.iter().max().expect("speeds")
    );
    let sets: Vec<SpeedFamily<'_>> =
        (0..8).map(|i| family(&creep::Params { K_bf: 1e6 + 1e6 * i as f64, K_ba: 1e6 + 1e6 * i as f64, ..p })).collect();
    let mut group = c.benchmark_group("study");
    group.sample_size(10);
    group.throughput(criterion::Throughput::Elements(sets.len() as u64));
    group.bench_function("8_parameter_sets_all_cores", |b| b.iter(|| black_box(analysis::study::study(&sets, 1.0, 60.0, &[], |_| {}))));
    group.finish();
}

/// A model that counts its kernel evaluations (assemblies and derivative assemblies).
struct Counting<'a> {
    inner: &'a dyn analysis::Parametric,
    assembles: std::sync::atomic::AtomicUsize,
    derivatives: std::sync::atomic::AtomicUsize,
}

impl Counting<'_> {
    fn take(&self) -> (usize, usize) {
        use std::sync::atomic::Ordering::Relaxed;
        (self.assembles.swap(0, Relaxed), self.derivatives.swap(0, Relaxed))
    }
}

impl analysis::Parametric for Counting<'_> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn param_names(&self) -> &[String] {
        self.inner.param_names()
    }
    fn param_units(&self) -> &[String] {
        self.inner.param_units()
    }
    fn validate(&self, values: &[f64]) -> Result<(), String> {
        self.inner.validate(values)
    }
    fn assemble_unchecked(&self, values: &[f64]) -> System {
        self.assembles.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.inner.assemble_unchecked(values)
    }
    fn derivative_unchecked(&self, values: &[f64], param: usize) -> System {
        self.derivatives.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.inner.derivative_unchecked(values, param)
    }
    fn sensitive_params(&self) -> Vec<usize> {
        self.inner.sensitive_params()
    }
    fn mass_params(&self) -> Vec<usize> {
        self.inner.mass_params()
    }
    fn load_unchecked(&self, values: &[f64]) -> Vec<f64> {
        self.inner.load_unchecked(values)
    }
    fn outputs_unchecked(&self, values: &[f64]) -> analysis::Outputs {
        self.inner.outputs_unchecked(values)
    }
    fn friction_unchecked(&self, values: &[f64]) -> analysis::Friction {
        self.inner.friction_unchecked(values)
    }
}

/// The gradient of the truck-hunting speed of the loaded car with respect to five truck
/// parameters: exact (implicit function theorem on the crossing, one null-vector pair
/// and five derivative assemblies) beside its peer, central differences by rescans of
/// ±1 m/s around the crossing (the cheapest honest difference: a full-range rescan costs
/// more). Kernel evaluations of each are printed once.
fn gradient(c: &mut Criterion) {
    use analysis::bands::{self, BandClass, ScanSpec};
    use analysis::stability::SpeedFamily;
    use analysis::{Generated, Parametric, sensitivity};
    use kernels::generated::freight_car_13dof_creep as creep;
    let p = freightcar::data::layered::<car::Kernel, creep::Kernel>(
        (freightcar::data::LOADED_100T, "loaded"),
        (freightcar::data::CREEP_LOADED_100T, "creep"),
    )
    .expect("bundled data");
    let kernel = Generated::<creep::Kernel>::new();
    let model = Counting { inner: &kernel, assembles: 0.into(), derivatives: 0.into() };
    let values = Generated::<creep::Kernel>::values(&p);
    let f = SpeedFamily::new(&model, values.clone(), "V").expect("valid set");
    let body = freightcar::car::body_coords(&model.system(&values).expect("system")).expect("body");
    let spec = ScanSpec { v_min: 1.0, v_max: 60.0, step: 0.5, tol: 0.01 };
    model.take();
    let map = bands::scan(&f, spec, &body, |_| {}).expect("scan");
    let (sa, sd) = model.take();
    eprintln!(
        "band map 1–60 m/s: {} grid speeds, {} crossings; {sa} assemblies (as many eigenproblems) + {sd} derivative assemblies",
        map.speeds.len(),
        map.crossings.len()
    );
    let onset = map.first(BandClass::TruckHunting).and_then(|b| b.onset.clone()).expect("truck hunting below 60 m/s");
    let vars: Vec<usize> = ["K_bf", "K_cf", "C_lf", "C_cf", "K_lf"].iter().map(|n| model.param(n).expect("param")).collect();
    let near = ScanSpec { v_min: onset.speed - 1.0, v_max: onset.speed + 1.0, ..spec };
    let differences = || -> Vec<f64> {
        vars.iter()
            .map(|&k| {
                let h = 1e-4 * values[k];
                let at = |s: f64| {
                    let mut v = values.clone();
                    v[k] += s * h;
                    let map = bands::scan(&SpeedFamily::new(&model, v, "V").expect("valid"), near, &body, |_| {}).expect("scan");
                    map.first(BandClass::TruckHunting).and_then(|b| b.onset.as_ref()).map_or(f64::NAN, |c| c.speed)
                };
                (at(1.0) - at(-1.0)) / (2.0 * h)
            })
            .collect()
    };
    model.take();
    let exact = sensitivity::crossing_gradient(&f, (onset.speed, onset.eigenvalue), &vars).expect("gradient");
    let (ea, ed) = model.take();
    let fd = differences();
    let (fa, fdd) = model.take();
    eprintln!(
        "gradient of the truck-hunting speed ({:.4} m/s) in 5 variables: exact {ea} assemblies + {ed} derivative assemblies; \
         central differences {fa} assemblies + {fdd} (and as many eigenproblems); exact {exact:?}, differences {fd:?}",
        onset.speed
    );
    let mut group = c.benchmark_group("gradient");
    group.bench_function("truck_hunting_speed_exact_5_vars", |b| {
        b.iter(|| black_box(sensitivity::crossing_gradient(black_box(&f), (onset.speed, onset.eigenvalue), &vars).expect("gradient")))
    });
    group.bench_function("truck_hunting_speed_central_differences_5_vars", |b| b.iter(|| black_box(differences())));
    group.finish();
}

/// One optimisation run on the 13-DOF creep car: five truck variables, every mode stable
/// over 1–30 m/s, one start (the base design), at most 20 L-BFGS iterations.
fn optimisation(c: &mut Criterion) {
    use analysis::bands::ScanSpec;
    use analysis::stability::SpeedFamily;
    use analysis::{Generated, Parametric};
    use kernels::generated::freight_car_13dof_creep as creep;
    use optimize::{Constraint, Damping, Problem, Variable};
    let p = freightcar::data::layered::<car::Kernel, creep::Kernel>(
        (freightcar::data::LOADED_100T, "loaded"),
        (freightcar::data::CREEP_LOADED_100T, "creep"),
    )
    .expect("bundled data");
    let model = Generated::<creep::Kernel>::new();
    let values = Generated::<creep::Kernel>::values(&p);
    let family = SpeedFamily::new(&model, values.clone(), "V").expect("valid set");
    let body = freightcar::car::body_coords(&model.system(&values).expect("system")).expect("body");
    let vars: Vec<Variable> =
        ["K_bf", "K_cf", "C_lf", "C_cf", "K_lf"].iter().map(|n| Variable::parse(n, model.param_names(), &values).expect("var")).collect();
    let damping = Damping { family: family.clone(), body: Vec::new(), speeds: optimize::speeds(1.0, 30.0, 1.0), zeta: 0.0 };
    let constraints: Vec<Box<dyn Constraint + '_>> = vec![Box::new(damping)];
    let problem = Problem {
        family,
        vars,
        scan: ScanSpec { v_min: 1.0, v_max: 60.0, step: 0.5, tol: 0.01 },
        body,
        constraints,
        at_amplitude: None,
        over_amplitudes: None,
    };
    let start: Vec<f64> = problem.vars.iter().map(|v| values[v.index]).collect();
    let run = optimize::run(&problem, &start, 20).expect("run");
    eprintln!(
        "optimisation run: hunting speed {:.4} → {:.4} m/s in {} iterations, {} cost evaluations ({})",
        problem.evaluate(&start).expect("base").speed,
        run.end.speed,
        run.iterations,
        run.evaluations,
        run.stop
    );
    let mut group = c.benchmark_group("optimize");
    group.sample_size(10);
    group.bench_function("creep_car_5_vars_1_start_20_iters", |b| b.iter(|| black_box(optimize::run(&problem, &start, 20).expect("run"))));
    group.finish();
}

criterion_group!(analysis, benches, hunting, gradient, optimisation);
criterion_main!(analysis);
