//! Ring laws of the exact symbolic core, and evaluation as a ring homomorphism.

// A test's unwrap is its assertion: the workspace's no-unwrap lint is for shipped code.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use model_spec::poly::{Monomial, Poly};
use model_spec::rational::Rational;
use proptest::prelude::*;

const SYMBOLS: u32 = 3;

fn rational() -> impl Strategy<Value = Rational> {
    (-20i128..=20, 1i128..=12).prop_map(|(n, d)| Rational::new(n, d).unwrap())
}

/// A monomial built through the public API: a product of symbol powers.
fn monomial_poly() -> impl Strategy<Value = Poly> {
    (rational(), proptest::collection::vec((0..SYMBOLS, -2i32..=3), 0..3)).prop_map(|(q, factors)| {
        factors.into_iter().fold(Poly::constant(q), |acc, (s, e)| acc.mul(&Poly::symbol(s).pow(e).unwrap()).unwrap())
    })
}

fn poly() -> impl Strategy<Value = Poly> {
    proptest::collection::vec(monomial_poly(), 0..4).prop_map(|ts| ts.iter().fold(Poly::zero(), |acc, t| acc.add(t).unwrap()))
}

fn values() -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(0.3f64..3.0, SYMBOLS as usize)
}

/// |x − y| within 1e-12 of the magnitude of the terms that produced them.
fn close(x: f64, y: f64, scale: f64) -> bool {
    (x - y).abs() <= 1e-12 * scale.max(f64::MIN_POSITIVE)
}

proptest! {
    #[test]
    fn addition_commutes(a in poly(), b in poly()) {
        prop_assert_eq!(a.add(&b).unwrap(), b.add(&a).unwrap());
    }

    #[test]
    fn multiplication_commutes(a in poly(), b in poly()) {
        prop_assert_eq!(a.mul(&b).unwrap(), b.mul(&a).unwrap());
    }

    #[test]
    fn addition_associates(a in poly(), b in poly(), c in poly()) {
        prop_assert_eq!(a.add(&b).unwrap().add(&c).unwrap(), a.add(&b.add(&c).unwrap()).unwrap());
    }

    #[test]
    fn multiplication_associates(a in poly(), b in poly(), c in poly()) {
        prop_assert_eq!(a.mul(&b).unwrap().mul(&c).unwrap(), a.mul(&b.mul(&c).unwrap()).unwrap());
    }

    #[test]
    fn multiplication_distributes(a in poly(), b in poly(), c in poly()) {
        let lhs = a.mul(&b.add(&c).unwrap()).unwrap();
        let rhs = a.mul(&b).unwrap().add(&a.mul(&c).unwrap()).unwrap();
        prop_assert_eq!(lhs, rhs);
    }

    #[test]
    fn canonical_form_is_unique(a in poly(), b in poly()) {
        // (a + b)² − (a² + 2ab + b²) is exactly zero, not merely small.
        let square = a.add(&b).unwrap().pow(2).unwrap();
        let expanded = a.pow(2).unwrap().add(&a.mul(&b).unwrap().scale(Rational::int(2)).unwrap()).unwrap().add(&b.pow(2).unwrap()).unwrap();
        prop_assert!(square.sub(&expanded).unwrap().is_zero());
        prop_assert_eq!(square.display(&["a".into(), "b".into(), "c".into()]).to_string(), expanded.display(&["a".into(), "b".into(), "c".into()]).to_string());
    }

    #[test]
    fn identities_and_inverses(a in poly()) {
        prop_assert_eq!(a.add(&Poly::zero()).unwrap(), a.clone());
        prop_assert_eq!(a.mul(&Poly::int(1)).unwrap(), a.clone());
        prop_assert!(a.sub(&a).unwrap().is_zero());
        prop_assert!(a.add(&a.neg().unwrap()).unwrap().is_zero());
    }

    #[test]
    fn division_by_a_monomial_inverts_multiplication(a in poly(), m in monomial_poly()) {
        prop_assume!(!m.is_zero());
        prop_assert_eq!(a.mul(&m).unwrap().div(&m).unwrap(), a);
    }

    #[test]
    fn evaluation_is_a_ring_homomorphism(a in poly(), b in poly(), m in monomial_poly(), n in 0i32..4, v in values()) {
        let (ea, eb) = (a.eval(&v), b.eval(&v));
        let (sa, sb) = (a.eval_abs(&v), b.eval_abs(&v));
        prop_assert!(close(a.add(&b).unwrap().eval(&v), ea + eb, sa + sb));
        prop_assert!(close(a.sub(&b).unwrap().eval(&v), ea - eb, sa + sb));
        prop_assert!(close(a.mul(&b).unwrap().eval(&v), ea * eb, sa * sb));
        prop_assert!(close(a.neg().unwrap().eval(&v), -ea, sa));
        prop_assert!(close(a.pow(n).unwrap().eval(&v), ea.powi(n), sa.powi(n).max(1.0)));
        if !m.is_zero() {
            let em = m.eval(&v);
            prop_assert!(close(a.div(&m).unwrap().eval(&v), ea / em, sa / em.abs()));
        }
    }

    #[test]
    fn squares_of_a_cosine_as_sines_keep_the_value_and_leave_no_square(a in poly(), t in -3.0f64..3.0, w in 0.3f64..3.0) {
        // Symbol 0 is cos t, symbol 1 sin t, symbol 2 anything.
        let v = [t.cos(), t.sin(), w];
        let r = a.with_squares_of(0, 1).unwrap();
        prop_assert!(close(r.eval(&v), a.eval(&v), 16.0 * a.eval_abs(&v).max(r.eval_abs(&v))));
        prop_assert!(r.terms().all(|(m, _)| m.factors().iter().all(|&(s, e)| s != 0 || e < 2)));
        // sin² + cos² − 1 times a is zero exactly, where a has no negative power of the
        // cosine (those are left alone: s²/c is not rewritten).
        prop_assume!(a.terms().all(|(m, _)| m.factors().iter().all(|&(s, e)| s != 0 || e > 0)));
        let one = Poly::symbol(0).pow(2).unwrap().add(&Poly::symbol(1).pow(2).unwrap()).unwrap().sub(&Poly::int(1)).unwrap();
        prop_assert!(one.mul(&a).unwrap().with_squares_of(0, 1).unwrap().is_zero());
    }

    #[test]
    fn printing_is_deterministic_and_injective_on_samples(a in poly(), b in poly()) {
        let names: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        let (pa, pb) = (a.display(&names).to_string(), b.display(&names).to_string());
        prop_assert_eq!(&pa, &a.clone().display(&names).to_string());
        prop_assert_eq!(pa == pb, a == b);
    }
}

#[test]
fn monomial_order_is_lexicographic_with_higher_powers_first() {
    let names: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
    let (a, b) = (Poly::symbol(0), Poly::symbol(1));
    let p = Poly::int(1).add(&b).unwrap().add(&a).unwrap().add(&a.mul(&b).unwrap()).unwrap().add(&a.pow(2).unwrap()).unwrap();
    assert_eq!(p.display(&names).to_string(), "a^2 + a*b + a + b + 1");
    assert!(Monomial::one().is_one());
}
