//! Every built-in edge's analytic Jacobian agrees with central differences.

use graphopt::edges::{EdgeSe2, EdgeSe2Prior, EdgeSe3, EdgeSe3Prior};
use graphopt::math::{Matrix3, Matrix6, Vector3};
use graphopt::testing::{
    CombinedMismatch, DistanceEdge, JacobianMismatch, PerspectiveEdge, check_combined,
    check_jacobians,
};
use graphopt::{Derivatives, Edge, Graph, Jacobians, Se2, VertexId, Vertices};
use proptest::prelude::*;

use crate::strategies::{se2, se3, vector3};

#[track_caller]
fn check<E: Edge>(edge: &E, graph: &Graph) {
    match check_jacobians(edge, graph, 1e-5) {
        Ok(true) => {}
        Ok(false) => panic!("{edge:?} has no analytic jacobian"),
        Err(m) => panic!("{edge:?}: {m}"),
    }
    if let Err(m) = check_combined(edge, graph) {
        panic!("{edge:?}: {m}");
    }
}

proptest! {
    #[test]
    fn se2_between(a in se2(), b in se2(), z in se2()) {
        let mut g = Graph::new();
        let (i, j) = (g.add_vertex(a), g.add_vertex(b));
        // Stay away from the angle wrap at +-pi, where the error is discontinuous.
        let e = EdgeSe2::new(i, j, z, Matrix3::identity());
        let mut r = [0.0; 3];
        e.residual(&g.vertices(), &mut r);
        prop_assume!(r[2].abs() < 3.0);
        check(&e, &g);
    }

    #[test]
    fn se2_prior(a in se2(), z in se2()) {
        let mut g = Graph::new();
        let i = g.add_vertex(a);
        let e = EdgeSe2Prior::new(i, z, Matrix3::identity());
        let mut r = [0.0; 3];
        e.residual(&g.vertices(), &mut r);
        prop_assume!(r[2].abs() < 3.0);
        check(&e, &g);
    }

    #[test]
    fn se3_between(a in se3(), b in se3(), z in se3()) {
        let mut g = Graph::new();
        let (i, j) = (g.add_vertex(a), g.add_vertex(b));
        let e = EdgeSe3::new(i, j, z, Matrix6::identity());
        // Near q.w = 0 the sign flip of g2o's error is a discontinuity.
        let err = z.inverse().compose(&a.inverse().compose(&b));
        prop_assume!(err.rotation.quaternion().w.abs() > 0.05);
        check(&e, &g);
    }

    #[test]
    fn se3_prior(a in se3(), z in se3()) {
        let mut g = Graph::new();
        let i = g.add_vertex(a);
        let e = EdgeSe3Prior::new(i, z, Matrix6::identity());
        prop_assume!(z.inverse().compose(&a).rotation.quaternion().w.abs() > 0.05);
        check(&e, &g);
    }

    #[test]
    fn distance_edge(a in vector3(3.0), b in vector3(3.0)) {
        prop_assume!((a - b).norm() > 1e-3);
        let mut g = Graph::new();
        let (i, j) = (g.add_vertex(a), g.add_vertex(b));
        check(&DistanceEdge::new(i, j, 0.5, 1.0), &g);
    }

    #[test]
    fn perspective_edge(p in vector3(3.0), depth in 0.5..10.0f64) {
        let mut g = Graph::new();
        let i = g.add_vertex(Vector3::new(p.x, p.y, depth));
        check(&PerspectiveEdge::new(i, [0.1, -0.2], 1.0), &g);
    }
}

#[test]
fn the_checker_catches_a_wrong_jacobian() {
    // A checker that passes everything would make every test above vacuous.
    #[derive(Debug)]
    struct Wrong([VertexId; 1]);
    impl Edge for Wrong {
        fn dim(&self) -> usize {
            1
        }
        fn vertices(&self) -> &[VertexId] {
            &self.0
        }
        fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
            out[0] = v.get::<Vector3<f64>>(self.0[0]).x.powi(2);
        }
        fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
            // d(x^2)/dx is 2x, not x.
            jac.vertex_mut(0)[0] = v.get::<Vector3<f64>>(self.0[0]).x;
            Derivatives::Analytic
        }
    }
    let mut g = Graph::new();
    let i = g.add_vertex(Vector3::new(1.5, 0.0, 0.0));
    let err: JacobianMismatch = check_jacobians(&Wrong([i]), &g, 1e-5).unwrap_err();
    assert_eq!((err.vertex, err.row, err.col), (0, 0, 0));
    assert!((err.numeric - 3.0).abs() < 1e-6 && (err.analytic - 1.5).abs() < 1e-12);
}

#[test]
fn numeric_opt_in_is_reported() {
    #[derive(Debug)]
    struct Numeric([VertexId; 1]);
    impl Edge for Numeric {
        fn dim(&self) -> usize {
            1
        }
        fn vertices(&self) -> &[VertexId] {
            &self.0
        }
        fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
            out[0] = v.get::<Se2>(self.0[0]).angle();
        }
        fn jacobians(&self, _: &Vertices<'_>, _: &mut Jacobians<'_>) -> Derivatives {
            Derivatives::Numeric
        }
    }
    let mut g = Graph::new();
    let i = g.add_vertex(Se2::new(0.0, 0.0, 0.3));
    assert_eq!(check_jacobians(&Numeric([i]), &g, 1e-6), Ok(false));
}

/// An edge whose combined call writes another residual than its own
/// `residual` is caught, entry and values named.
#[test]
fn a_combined_call_that_differs_is_reported() {
    #[derive(Debug)]
    struct Drifting([VertexId; 1]);
    impl Edge for Drifting {
        fn dim(&self) -> usize {
            1
        }
        fn vertices(&self) -> &[VertexId] {
            &self.0
        }
        fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
            out[0] = v.get::<Vector3<f64>>(self.0[0]).x;
        }
        fn jacobians(&self, _: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
            jac.vertex_mut(0)[0] = 1.0;
            Derivatives::Analytic
        }
        fn residual_and_jacobians(
            &self,
            v: &Vertices<'_>,
            out: &mut [f64],
            jac: &mut Jacobians<'_>,
        ) -> Derivatives {
            // Rounded differently: one ulp away.
            out[0] = v.get::<Vector3<f64>>(self.0[0]).x * (1.0 + f64::EPSILON);
            self.jacobians(v, jac)
        }
    }
    let mut g = Graph::new();
    let i = g.add_vertex(Vector3::new(1.5, 0.0, 0.0));
    let err: CombinedMismatch = check_combined(&Drifting([i]), &g).unwrap_err();
    assert_eq!((err.what, err.index, err.separate), ("residual", 0, 1.5));
    assert!(err.combined > 1.5);
    // The default combined call is the separate ones.
    let j = g.add_vertex(Vector3::new(0.0, 1.0, 2.0));
    assert_eq!(check_combined(&DistanceEdge::new(i, j, 1.0, 2.0), &g), Ok(()));
}
