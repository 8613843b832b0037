//! Shared helpers of the integration tests: the independent transcription of the
//! report's equations ([`report`]), physically plausible parameter sets ([`plausible`])
//! and the bundled models compiled once ([`bundled`]); and the generator's own verification:
//! random valid models ([`random_model`]), an interpreter of the emitted kernel text
//! ([`interp`]), a reader of the equation listing ([`listing_check`]) and the check that
//! ties them together ([`differential`]).

pub mod differential;
pub mod interp;
pub mod listing_check;
pub mod random_model;
pub mod report;

use kernels::generated::freight_car_13dof::Params;

/// Whether this is a deep run (`EOM_DEEP=1`, as `.ci/run` sets it for its second pass):
/// the random-model tests then take their long depth instead of the default run's.
pub fn deep() -> bool {
    std::env::var("EOM_DEEP").is_ok_and(|v| v == "1")
}

/// A bundled model (`model_spec/models/<name>.eom`), compiled once per test binary.
pub fn bundled(name: &str) -> &'static model_spec::Compiled {
    static ALL: std::sync::OnceLock<Vec<(String, model_spec::Compiled)>> = std::sync::OnceLock::new();
    let all = ALL.get_or_init(|| {
        let dir = xtask::workspace_root().join(xtask::MODELS_DIR);
        xtask::model_files(&dir)
            .unwrap_or_default()
            .iter()
            .map(|p| {
                let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                (stem, model_spec::compile_path(p).unwrap_or_else(|r| panic!("{r}")))
            })
            .collect()
    });
    &all.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no bundled model `{name}`")).1
}

/// How many uniform draws [`plausible`] consumes.
pub const DRAWS: usize = 46;

/// A physically plausible, deliberately asymmetric parameter set of the 13-DOF car from
/// uniform draws in [0, 1): fore and aft trucks differ, left and right spring groups
/// differ, drawbar forces are non-zero. The three `require` relations hold by
/// construction; `None` when the draws put the aft section's C.G. outside the section.
pub fn plausible(x: &[f64; DRAWS]) -> Option<Params> {
    let used = std::cell::Cell::new(0);
    let r = |lo: f64, hi: f64| {
        let i = used.get();
        used.set(i + 1);
        lo + (hi - lo) * x.get(i).copied().unwrap_or(0.5)
    };
    let (m_f, m_a) = (r(1.0e4, 6.0e4), r(1.0e4, 6.0e4));
    let l = r(10.0, 15.0);
    let x_f = l * r(0.4, 0.6);
    let x_a = l - x_f;
    let x_cf = x_f * r(0.2, 0.6);
    // m_f (x_f − x_cf) = m_a (x_a − x_ca)
    let x_ca = x_a - m_f * (x_f - x_cf) / m_a;
    if x_ca <= 0.1 * x_a || x_ca.is_nan() {
        return None;
    }
    let p = Params {
        m_s: r(3.0e3, 6.0e3),
        J_s: r(2.0e3, 5.0e3),
        J_b: r(3.0e3, 6.0e3),
        m_c: m_f + m_a,
        J_c: r(1.0e5, 3.0e6),
        J_rf: r(2.0e4, 2.0e5),
        J_ra: r(2.0e4, 2.0e5),
        m_f,
        m_a,
        J_pf: r(5.0e4, 5.0e5),
        J_pa: r(5.0e4, 5.0e5),
        K_lf: r(1.0e6, 5.0e6),
        K_la: r(1.0e6, 5.0e6),
        C_lf: r(1.0e4, 1.0e5),
        C_la: r(1.0e4, 1.0e5),
        K_bf: r(1.0e6, 1.0e7),
        K_ba: r(1.0e6, 1.0e7),
        C_bf: r(1.0e3, 1.0e5),
        C_ba: r(1.0e3, 1.0e5),
        K_cf: r(1.0e4, 1.0e6),
        K_ca: r(1.0e4, 1.0e6),
        C_cf: r(1.0e4, 1.0e6),
        C_ca: r(1.0e4, 1.0e6),
        K_of: r(2.0e6, 6.0e6),
        K_ef: r(2.0e6, 6.0e6),
        K_oa: r(2.0e6, 6.0e6),
        K_ea: r(2.0e6, 6.0e6),
        C_of: r(1.0e4, 1.0e5),
        C_ef: r(1.0e4, 1.0e5),
        C_oa: r(1.0e4, 1.0e5),
        C_ea: r(1.0e4, 1.0e5),
        K_r: r(1.0e7, 1.0e9),
        C_r: r(1.0e4, 1.0e6),
        K_a: r(1.0e8, 1.0e9),
        C_a: r(1.0e5, 1.0e6),
        h: r(0.5, 2.0),
        a: r(1.6, 1.9),
        b: r(1.8, 2.1),
        w: r(1.9, 2.2),
        l,
        x_f,
        x_a,
        x_cf,
        x_ca,
        x_df: r(7.0, 10.0),
        x_da: r(7.0, 10.0),
        d: r(0.5, 1.5),
        D_f: r(-2.0e5, 2.0e5),
        D_a: r(-2.0e5, 2.0e5),
    };
    debug_assert_eq!(used.get(), DRAWS, "DRAWS must equal the number of draws");
    Some(p)
}
