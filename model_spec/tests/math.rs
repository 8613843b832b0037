//! The core-only `sqrt`, `sin` and `cos` that kernels carry, against std's.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use model_spec::math;
use proptest::prelude::*;

/// Units in the last place between `a` and the reference `b`.
fn ulps(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    let key = |x: f64| {
        let bits = x.to_bits() as i64;
        if bits < 0 { i64::MIN - bits } else { bits }
    };
    key(a).abs_diff(key(b))
}

fn close_trig(ours: f64, std: f64) -> bool {
    ulps(ours, std) <= 2 || (ours - std).abs() <= 1e-300
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    #[test]
    fn sqrt_is_within_one_ulp(bits in any::<u64>()) {
        let x = f64::from_bits(bits & !(1 << 63));
        prop_assume!(x.is_finite());
        prop_assert!(ulps(math::sqrt(x), x.sqrt()) <= 1, "sqrt({x:e}) = {} vs {}", math::sqrt(x), x.sqrt());
    }

    #[test]
    fn sin_and_cos_are_within_two_ulps(x in -1.0e6f64..1.0e6) {
        prop_assert!(close_trig(math::sin(x), x.sin()), "sin({x}) = {} vs {}", math::sin(x), x.sin());
        prop_assert!(close_trig(math::cos(x), x.cos()), "cos({x}) = {} vs {}", math::cos(x), x.cos());
    }

    #[test]
    fn small_angles_keep_their_relative_accuracy(e in -60i32..0, m in 1.0f64..2.0) {
        let x = m * 2f64.powi(e);
        for x in [x, -x] {
            prop_assert!(close_trig(math::sin(x), x.sin()), "sin({x:e})");
            prop_assert!(close_trig(math::cos(x), x.cos()), "cos({x:e})");
        }
    }
}

#[test]
fn near_multiples_of_a_quarter_turn() {
    for k in -2000i32..=2000 {
        let x = f64::from(k) * std::f64::consts::FRAC_PI_2;
        for x in [x, f64::from_bits(x.to_bits() + 1), f64::from_bits(x.to_bits().wrapping_sub(1))] {
            if !x.is_finite() {
                continue;
            }
            assert!(close_trig(math::sin(x), x.sin()), "sin({x}) = {} vs {}", math::sin(x), x.sin());
            assert!(close_trig(math::cos(x), x.cos()), "cos({x}) = {} vs {}", math::cos(x), x.cos());
        }
    }
}

#[test]
fn special_values() {
    assert!(math::sqrt(-1.0).is_nan() && math::sqrt(f64::NAN).is_nan());
    assert_eq!(math::sqrt(0.0).to_bits(), 0.0f64.to_bits());
    assert_eq!(math::sqrt(-0.0).to_bits(), (-0.0f64).to_bits());
    assert_eq!(math::sqrt(f64::INFINITY), f64::INFINITY);
    assert_eq!(math::sqrt(4.0), 2.0);
    assert_eq!(math::sqrt(f64::MIN_POSITIVE * f64::EPSILON), (f64::MIN_POSITIVE * f64::EPSILON).sqrt());
    for f in [math::sin, math::cos] {
        for x in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1.0e6 + 1.0, -2.0e7] {
            assert!(f(x).is_nan(), "{x}");
        }
    }
    assert_eq!((math::sin(0.0), math::cos(0.0)), (0.0, 1.0));
    assert_eq!(math::sin(-0.0).to_bits(), (-0.0f64).to_bits());
}
