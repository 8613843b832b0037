//! Analysis benchmarks on the loaded freight car: modes, one FRF point, a 1000-point sweep
//! of all 24 inputs, and a rail-joint speed sweep.

use criterion::{Criterion, criterion_group, criterion_main};
use eom_analysis::frf::{FrfWorkspace, log_sweep};
use eom_analysis::track::{self, Output, RailJoints, TrackResponse};
use eom_analysis::{System, modes};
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
    use eom_analysis::Generated;
    use eom_analysis::stability::{self, SpeedFamily};
    use kernels::generated::freight_car_13dof_creep as creep;
    let p = freightcar::data::layered::<car::Kernel, creep::Kernel>(
        (freightcar::data::LOADED_100T, "loaded"),
        (freightcar::data::CREEP_LOADED_100T, "creep"),
    )
    .expect("bundled data");
    let model = Generated::<creep::Kernel>::new();
    let family = |p: &creep::Params| SpeedFamily::new(&model, Generated::<creep::Kernel>::values(p), "V").expect("valid set");
    let f = family(&p);
    let spec = eom_analysis::bands::ScanSpec { v_min: 1.0, v_max: 60.0, step: 0.5, tol: 0.01 };
    c.bench_function("stability/bands_1_to_60_m_s", |b| {
        b.iter(|| black_box(eom_analysis::bands::scan(black_box(&f), spec, &[], |_| {}).expect("scan")))
    });
    let sets: Vec<SpeedFamily<'_>> =
        (0..8).map(|i| family(&creep::Params { K_bf: 1e6 + 1e6 * i as f64, K_ba: 1e6 + 1e6 * i as f64, ..p })).collect();
    let mut group = c.benchmark_group("study");
    group.sample_size(10);
    group.throughput(criterion::Throughput::Elements(sets.len() as u64));
    group.bench_function("8_parameter_sets_all_cores", |b| b.iter(|| black_box(stability::study(&sets, 1.0, 60.0, &[], |_| {}))));
    group.finish();
}

criterion_group!(analysis, benches, hunting);
criterion_main!(analysis);
