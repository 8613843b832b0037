//! Square root, sine and cosine in `core` arithmetic only, for derived parameters.
//!
//! A generated kernel is `no_std` and `core` has no `f64::sqrt`, `sin` or `cos`, so a
//! kernel whose model takes functions of its parameters carries this file as its own
//! `mod __math` (the generator emits the text of this very file). The run-time model and
//! the interpreter of the kernel text call the same functions, so all three compute the
//! same bits. Accuracy against std is tested (model_spec/tests/math.rs): within 1 ulp for
//! `sqrt`, within 2 ulps (or 1e-300 absolutely) for `sin` and `cos` on |x| ≤ 1e6.
//!
//! `sin` and `cos` reduce x = k·π/2 + r with π/2 split in three parts (the first two of
//! 33 bits, so that k·part is exact for |k| < 2²⁰), then sum the Taylor series of sin or
//! cos on |r| ≤ π/4 to the term below half an ulp. Beyond |x| = 1e6 (k would need more
//! bits) they return NaN, which a kernel's `validate` reports by name.

/// π/2 to 33 bits.
const PIO2_1: f64 = 1.5707963267341256;
/// The next 33 bits of π/2.
const PIO2_2: f64 = 6.077100506303966e-11;
/// The rest of π/2, rounded.
const PIO2_3: f64 = 2.0222662487959506e-21;
/// Largest |x| reduced exactly enough.
pub const MAX_ANGLE: f64 = 1.0e6;

/// √x: NaN for x < 0 or NaN, x for ±0 and +∞. Newton's iteration from an estimate that
/// halves the exponent in the bits, with x scaled into the normal range first.
pub fn sqrt(x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x == 0.0 || x == f64::INFINITY {
        return x;
    }
    // Scale by an even power of two (exact) so that the estimate is within 6 % of the root.
    let two500 = f64::from_bits((1023u64 + 500) << 52);
    let two_m500 = f64::from_bits((1023u64 - 500) << 52);
    let (y, back) = if x < 1.0e-290 {
        (x * two500 * two500, two_m500)
    } else if x > 1.0e290 {
        (x * two_m500 * two_m500, two500)
    } else {
        (x, 1.0)
    };
    // Exponent halved, mantissa bits shifted into place: a linear estimate of √y.
    let mut r = f64::from_bits((y.to_bits() >> 1) + (1023u64 << 51));
    for _ in 0..6 {
        r = 0.5 * (r + y / r);
    }
    // One correction toward the nearer of r and its neighbours.
    let below = f64::from_bits(r.to_bits() - 1);
    let above = f64::from_bits(r.to_bits() + 1);
    let err = |c: f64| {
        let d = c * c - y;
        if d < 0.0 { -d } else { d }
    };
    let mut best = r;
    if err(below) < err(best) {
        best = below;
    }
    if err(above) < err(best) {
        best = above;
    }
    best * back
}

/// sin x for |x| ≤ 1e6; NaN beyond and for NaN or ±∞.
pub fn sin(x: f64) -> f64 {
    if x == 0.0 {
        // ±0, sign kept.
        return x;
    }
    match reduce(x) {
        Some((0, r)) => sin_series(r),
        Some((1, r)) => cos_series(r),
        Some((2, r)) => -sin_series(r),
        Some((_, r)) => -cos_series(r),
        None => f64::NAN,
    }
}

/// cos x for |x| ≤ 1e6; NaN beyond and for NaN or ±∞.
pub fn cos(x: f64) -> f64 {
    match reduce(x) {
        Some((0, r)) => cos_series(r),
        Some((1, r)) => -sin_series(r),
        Some((2, r)) => -cos_series(r),
        Some((_, r)) => sin_series(r),
        None => f64::NAN,
    }
}

/// x = k·π/2 + r with |r| ≤ π/4 (to rounding): (k mod 4, r).
fn reduce(x: f64) -> Option<(i64, f64)> {
    if !(-MAX_ANGLE..=MAX_ANGLE).contains(&x) {
        return None;
    }
    let kf = x * core::f64::consts::FRAC_2_PI;
    // Round half away from zero (`as` truncates toward zero).
    let k = if kf >= 0.0 { (kf + 0.5) as i64 } else { (kf - 0.5) as i64 };
    let kd = k as f64;
    let r = ((x - kd * PIO2_1) - kd * PIO2_2) - kd * PIO2_3;
    Some((k & 3, r))
}

/// 1/n! for n = 3, 5, …, 19 (sine) and 2, 4, …, 20 (cosine), nearest f64.
const SIN_COEF: [f64; 9] = [
    0.16666666666666666,
    0.008333333333333333,
    0.0001984126984126984,
    2.7557319223985893e-06,
    2.505210838544172e-08,
    1.6059043836821613e-10,
    7.647163731819816e-13,
    2.8114572543455206e-15,
    8.22063524662433e-18,
];
const COS_COEF: [f64; 10] = [
    0.5,
    0.041666666666666664,
    0.001388888888888889,
    2.48015873015873e-05,
    2.755731922398589e-07,
    2.08767569878681e-09,
    1.1470745597729725e-11,
    4.779477332387385e-14,
    1.5619206968586225e-16,
    4.110317623312165e-19,
];

/// r − r³/3! + r⁵/5! − … (Horner in r², the largest term added last).
fn sin_series(r: f64) -> f64 {
    let z = r * r;
    let mut acc = 0.0;
    for (i, c) in SIN_COEF.iter().enumerate().rev() {
        let sign = if i % 2 == 0 { -1.0 } else { 1.0 };
        acc = z * (sign * c + acc);
    }
    r + r * acc
}

/// 1 − r²/2! + r⁴/4! − … (Horner in r², the largest term added last).
fn cos_series(r: f64) -> f64 {
    let z = r * r;
    let mut acc = 0.0;
    for (i, c) in COS_COEF.iter().enumerate().rev() {
        let sign = if i % 2 == 0 { -1.0 } else { 1.0 };
        acc = z * (sign * c + acc);
    }
    1.0 + acc
}
