//! Group laws of SE(2) and SE(3): exp/log, oplus/ominus, inverse, adjoint.

use graphopt::math::{Vector2, Vector3};
use graphopt::{Se2, Se3, Vertex};
use proptest::prelude::*;

use crate::strategies::{se2, se2_tangent, se3, se3_tangent, vector3};

#[track_caller]
fn close(a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= tol * (1.0 + y.abs()), "{a:?} != {b:?}");
    }
}

fn same_se2(a: &Se2, b: &Se2, tol: f64) {
    close(a.translation.as_slice(), b.translation.as_slice(), tol);
    assert!(graphopt::math::wrap_angle(a.angle() - b.angle()).abs() <= tol, "{a:?} != {b:?}");
}

fn same_se3(a: &Se3, b: &Se3, tol: f64) {
    close(a.translation.as_slice(), b.translation.as_slice(), tol);
    assert!(a.rotation.angle_to(&b.rotation) <= tol, "{a:?} != {b:?}");
}

proptest! {
    #[test]
    fn se2_log_inverts_exp(xi in se2_tangent(3.1)) {
        close(Se2::exp(&xi).log().as_slice(), xi.as_slice(), 1e-9);
    }

    #[test]
    fn se2_exp_inverts_log(x in se2()) {
        same_se2(&Se2::exp(&x.log()), &x, 1e-9);
    }

    #[test]
    fn se2_oplus_then_ominus_recovers_the_step(x in se2(), xi in se2_tangent(3.0)) {
        let mut y = x;
        y.oplus(xi.as_slice());
        close(y.ominus(&x).as_slice(), xi.as_slice(), 1e-8);
    }

    #[test]
    fn se2_inverse_and_adjoint(x in se2(), xi in se2_tangent(1.0), p in (-5.0..5.0f64, -5.0..5.0f64)) {
        let p = Vector2::new(p.0, p.1);
        close(x.inverse().transform_point(&x.transform_point(&p)).as_slice(), p.as_slice(), 1e-9);
        let lhs = x.compose(&Se2::exp(&xi)).compose(&x.inverse());
        same_se2(&lhs, &Se2::exp(&(x.adjoint() * xi)), 1e-9);
    }

    #[test]
    fn se3_log_inverts_exp(xi in se3_tangent(3.0)) {
        close(Se3::exp(&xi).log().as_slice(), xi.as_slice(), 1e-8);
    }

    #[test]
    fn se3_exp_inverts_log(x in se3()) {
        same_se3(&Se3::exp(&x.log()), &x, 1e-9);
    }

    #[test]
    fn se3_oplus_then_ominus_recovers_the_step(x in se3(), xi in se3_tangent(2.5)) {
        let mut y = x;
        y.oplus(xi.as_slice());
        close(y.ominus(&x).as_slice(), xi.as_slice(), 1e-7);
    }

    #[test]
    fn se3_inverse_and_adjoint(x in se3(), xi in se3_tangent(1.0), p in vector3(5.0)) {
        close(x.inverse().transform_point(&x.transform_point(&p)).as_slice(), p.as_slice(), 1e-9);
        let lhs = x.compose(&Se3::exp(&xi)).compose(&x.inverse());
        same_se3(&lhs, &Se3::exp(&(x.adjoint() * xi)), 1e-8);
    }

    #[test]
    fn vector_vertices_add(x in vector3(10.0), d in vector3(10.0)) {
        let mut y = x;
        y.oplus(d.as_slice());
        close(y.as_slice(), (x + d).as_slice(), 1e-15);
    }
}

#[test]
fn small_angle_series_are_continuous() {
    // The exp/log coefficient switches to a Taylor series near zero; both sides
    // of the switch must agree.
    for phi in [1e-3, 1e-5 * 0.99, 1e-5 * 1.01, 1e-8, 0.0] {
        let xi = Vector3::new(0.3, -0.2, phi);
        close(Se2::exp(&xi).log().as_slice(), xi.as_slice(), 1e-12);
        let xi6 = graphopt::math::Vector6::new(0.3, -0.2, 0.1, phi, -phi, 0.5 * phi);
        close(Se3::exp(&xi6).log().as_slice(), xi6.as_slice(), 1e-10);
    }
}
