//! `assemble` per bundled model beside its physical floor (a memset of the same output),
//! `assemble_values` beside its floor and the ideal flat kernel (SymPy's cse), and the whole generator (parse + derive + codegen)
//! per bundled model and for chains of 200 and 2,000 coordinates.

use criterion::{Criterion, criterion_group, criterion_main};
use kernels::Model;
use kernels::generated::{
    freight_car_13dof as car, freight_car_13dof_creep as creep, rigid_truck_creep as rigid, single_truck_lateral as truck,
    two_mass_chain as chain, wheelset_creep as wheelset,
};
use std::hint::black_box;

fn assemble<M: Model>(c: &mut Criterion, values: &[f64]) {
    let p = M::params_from_slice(values).expect("parameter count");
    let mut out = M::Matrices::default();
    c.bench_function(&format!("assemble/{}", M::NAME), |b| {
        b.iter(|| {
            M::assemble(black_box(&p), &mut out);
            black_box(&out);
        })
    });
}

/// The physical floor of `assemble`: writing zeros over the same output once (a memset
/// of `size_of::<Matrices>()` bytes), measured in the same run.
fn zero_fill<M: Model>(c: &mut Criterion) {
    let mut out = M::Matrices::default();
    let bytes = size_of::<M::Matrices>();
    c.bench_function(&format!("floor/zero_fill_{bytes}_bytes/{}", M::NAME), |b| {
        b.iter(|| {
            *black_box(&mut out) = M::Matrices::default();
            black_box(&out);
        })
    });
}

/// The sparse entry point, and its floor: zeros over the same `Values` (a memset of
/// 8 bytes per non-zero), in the same run.
fn values<M: Model>(c: &mut Criterion, values: &[f64]) {
    let p = M::params_from_slice(values).expect("parameter count");
    let mut out = M::Values::default();
    c.bench_function(&format!("assemble_values/{}", M::NAME), |b| {
        b.iter(|| {
            M::assemble_values(black_box(&p), &mut out);
            black_box(&out);
        })
    });
    let bytes = size_of::<M::Values>();
    c.bench_function(&format!("floor/zero_fill_{bytes}_bytes/values/{}", M::NAME), |b| {
        b.iter(|| {
            *black_box(&mut out) = M::Values::default();
            black_box(&out);
        })
    });
}

/// The 13-DOF car's `assemble` without its arithmetic: the same zero fill and the same
/// 173 stores, of a constant (`codegen::store_floor_source`, expanded at compile time).
mod car_floor {
    use kernels::generated::freight_car_13dof::{Matrices, coord, input};
    macros::include_store_floor!("../model_spec/models/freight_car_13dof.eom");
}

/// The 13-DOF car's non-zeros by a peer: SymPy's cse and Rust printer over the same
/// entries (tests/sympy/ideal_kernel.py; `tests/tests/generated.rs` checks its values).
mod car_ideal {
    use kernels::generated::freight_car_13dof::{Params, Values};
    include!("ideal/freight_car_13dof.rs");
}

/// `assemble_values` of the car beside the ideal flat kernel, in the same run.
fn ideal(c: &mut Criterion, values: &[f64]) {
    let p = car::Kernel::params_from_slice(values).expect("parameter count");
    let mut out = car::Values::default();
    c.bench_function("ideal/sympy_cse/freight_car_13dof", |b| {
        b.iter(|| {
            car_ideal::ideal(black_box(&p), &mut out);
            black_box(&out);
        })
    });
}

/// The second floor of the dense layout, in the same run: writing each output once with
/// scattered non-zeros costs the zero fill and one store per non-zero.
fn zero_fill_and_stores(c: &mut Criterion) {
    let mut out = car::Matrices::zeros();
    let stores: usize = car::Kernel::PATTERNS.iter().map(|p| p.len()).sum();
    c.bench_function(&format!("floor/zero_fill_and_{stores}_stores/freight_car_13dof"), |b| {
        b.iter(|| {
            car_floor::store_floor(black_box(&mut out));
            black_box(&out);
        })
    });
}

fn kernels(c: &mut Criterion) {
    assemble::<chain::Kernel>(c, &[1.25; chain::NP]);
    assemble::<truck::Kernel>(c, &[1.25; truck::NP]);
    let loaded = freightcar::data::params::<car::Kernel>(freightcar::data::LOADED_100T, "loaded").expect("bundled data");
    assemble::<car::Kernel>(c, &loaded.to_array());
    zero_fill::<car::Kernel>(c);
    zero_fill_and_stores(c);
    values::<car::Kernel>(c, &loaded.to_array());
    ideal(c, &loaded.to_array());
    assemble::<creep::Kernel>(c, &[1.25; creep::NP]);
    assemble::<wheelset::Kernel>(c, &[1.25; wheelset::NP]);
    assemble::<rigid::Kernel>(c, &[1.25; rigid::NP]);
}

fn generator(c: &mut Criterion) {
    let root = xtask::workspace_root();
    for path in xtask::model_files(&root.join(xtask::MODELS_DIR)).expect("models directory") {
        let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
        let text = std::fs::read_to_string(&path).expect("model file");
        generate(c, &name, &text);
    }
    for n in [200, 2000] {
        generate(c, &format!("chain_{n}"), &tests::random_model::chain_model(n));
    }
}

/// Text to kernel and listing: parse, elaborate, derive, check, generate.
fn generate(c: &mut Criterion, name: &str, text: &str) {
    c.bench_function(&format!("generate/{name}"), |b| {
        b.iter(|| {
            let compiled = model_spec::compile("bench.eom", black_box(text)).expect("the model compiles");
            black_box(codegen::generate(&compiled, "bench.eom"))
        })
    });
}

criterion_group!(benches, kernels, generator);
criterion_main!(benches);
