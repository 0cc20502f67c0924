//! The softplus losses of Eqs. 19 and 20.

use constraints::Softplus;
use proptest::prelude::*;

proptest! {
    #[test]
    fn softplus_is_positive_monotone_and_its_derivative_is_right(x in -5.0..5.0f64) {
        for (loss, rising) in [(Softplus::paper_s1(), true), (Softplus::paper_s2(), false)] {
            let (s, ds) = loss.evaluate(x);
            prop_assert!(s > 0.0);
            let h = 1e-6;
            let numeric = (loss.evaluate(x + h).0 - loss.evaluate(x - h).0) / (2.0 * h);
            prop_assert!((numeric - ds).abs() < 1e-7, "{loss:?} at {x}: {ds} vs {numeric}");
            let monotone = if rising { ds > 0.0 } else { ds < 0.0 };
            prop_assert!(monotone, "{loss:?} at {x}: slope {ds}");
            let (e, de) = loss.residual(x);
            prop_assert!((e * e - 2.0 * s).abs() < 1e-12);
            let numeric = (loss.residual(x + h).0 - loss.residual(x - h).0) / (2.0 * h);
            prop_assert!((numeric - de).abs() < 1e-6 * (1.0 + de.abs()));
        }
    }
}

#[test]
fn the_paper_constants() {
    let ln2 = 2f64.ln();
    let t4 = 80f64.to_radians().cos().powi(2);
    assert!((Softplus::paper_s1().evaluate(t4).0 - ln2 / 100.0).abs() < 1e-15);
    assert!((Softplus::paper_s2().evaluate(0.0).0 - ln2 / 100.0).abs() < 1e-15);
    // Far on the steep side the slope is beta / gamma = 0.1.
    assert!((Softplus::paper_s2().evaluate(-10.0).1 + 0.1).abs() < 1e-12);
}

#[test]
fn far_on_the_flat_side_nothing_is_nan() {
    for x in [-1e6, -800.0, 800.0, 1e6] {
        for loss in [Softplus::paper_s1(), Softplus::paper_s2()] {
            let (s, ds) = loss.evaluate(x);
            let (e, de) = loss.residual(x);
            assert!(
                s.is_finite() && ds.is_finite() && e.is_finite() && de.is_finite(),
                "{loss:?} at {x}"
            );
        }
    }
}
