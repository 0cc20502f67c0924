//! Every edge's analytic Jacobian agrees with central differences, also near
//! the knees of the softplus losses, and its combined residual and Jacobians
//! equal the separate ones to the bit.

use constraints::{
    AxisOrder, BoneLength, DepthOrder, LegSuppression, Reprojection, ShoulderHipParallel, Softplus,
    SquareToAxis,
};
use graphopt::testing::{check_combined, check_jacobians, check_second_order};
use graphopt::{Edge, Graph, VertexId};
use nalgebra::{Point2, Vector3};
use proptest::prelude::*;

fn point() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, 2.0..6.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn graph(points: &[Vector3<f64>]) -> (Graph, Vec<VertexId>) {
    let mut g = Graph::new();
    let ids = points.iter().map(|p| g.add_vertex(*p)).collect();
    (g, ids)
}

#[track_caller]
fn check<E: Edge>(edge: &E, graph: &Graph) -> Result<(), TestCaseError> {
    match check_jacobians(edge, graph, 1e-5) {
        Ok(true) => Ok(()),
        Ok(false) => Err(TestCaseError::fail(format!("{edge:?} is not analytic"))),
        Err(m) => Err(TestCaseError::fail(format!("{edge:?}: {m}"))),
    }?;
    check_combined(edge, graph).map_err(|m| TestCaseError::fail(format!("{edge:?}: {m}")))
}

proptest! {
    #[test]
    fn reprojection(p in point(), distorted in any::<bool>()) {
        let camera = if distorted {
            let k = camera::Intrinsics::new(1145.0, 1144.0, 512.0, 515.0, 1000, 1002).unwrap();
            camera::Camera::new(k, camera::Distortion::H36m { radial: [-0.2, 0.25, -0.003], tangential: [-0.001, -0.0014] }).unwrap()
        } else {
            camera::Camera::pinhole(camera::Intrinsics::new(1000.0, 1000.0, 500.0, 500.0, 1000, 1000).unwrap())
        };
        let (g, ids) = graph(&[p]);
        check(&Reprojection::new(ids[0], camera, Some((Point2::new(510.0, 490.0), 0.8)), 1.0), &g)?;
    }

    #[test]
    fn bone_length(a in point(), b in point()) {
        prop_assume!((a - b).norm() > 1e-3);
        let (g, ids) = graph(&[a, b]);
        check(&BoneLength::new(ids[0], ids[1], 0.3, 1.0), &g)?;
    }

    /// A stretched bone's curvature is Newton's term; a compressed bone, or
    /// one whose `second_order` is off, gives none (Gauss–Newton's alone).
    #[test]
    fn bone_length_second_order(a in point(), b in point(), ratio in 0.5..1.5f64, w in 0.1..100.0f64) {
        let d = (a - b).norm();
        prop_assume!(d > 1e-2);
        let (g, ids) = graph(&[a, b]);
        let mut bone = BoneLength::new(ids[0], ids[1], ratio * d, w);
        prop_assert_eq!(check_second_order(&bone, &g, 1e-5), Ok(false));
        bone.second_order = true;
        let stretched = ratio < 1.0;
        match check_second_order(&bone, &g, 1e-5) {
            Ok(provided) => prop_assert_eq!(provided, stretched),
            Err(m) => return Err(TestCaseError::fail(m.to_string())),
        }
    }

    #[test]
    fn depth_order_near_its_knee(a in point(), dz in -0.3..0.3f64, r in -3.0..3.0f64) {
        // x = r dz spans the knee of S2 at 0.
        let (g, ids) = graph(&[a, a + Vector3::new(0.1, 0.0, -dz)]);
        check(&DepthOrder::new(ids[0], ids[1], r, Softplus::paper_s2(), 1.0), &g)?;
    }

    #[test]
    fn axis_order_and_square_to_axis_near_their_knees(
        a in point(),
        d in -0.3..0.3f64,
        theta in 0.0..std::f64::consts::TAU,
        tilt in -1.0..1.0f64,
    ) {
        // The axis in any direction, and `b` off `a` along it by `d`, so that
        // `x = axis . (a - b) = -d` spans the knee of S2 at 0 (both knees of
        // `SquareToAxis`, from either side).
        let axis = Vector3::new(theta.cos() * tilt.acos().sin(), theta.sin() * tilt.acos().sin(), tilt);
        let (g, ids) = graph(&[a, a + d * axis + Vector3::new(0.05, -0.02, 0.03).cross(&axis)]);
        check(&AxisOrder::new(ids[0], ids[1], axis, Softplus::paper_s2(), 1.0), &g)?;
        check(&SquareToAxis::new(ids[0], ids[1], axis, Softplus::paper_s2(), 1.0), &g)?;
    }

    #[test]
    fn square_to_axis_is_the_softplus_both_ways(
        a in point(),
        along in -3.0..3.0f64,
        across in -0.3..0.3f64,
        theta in 0.0..std::f64::consts::TAU,
        beta in 1.0..2000.0f64,
    ) {
        // `b` off `a` by `along` along the axis (and by `across` square to
        // it): the cost is `S2(x) + S2(-x)`, least at 0, from there to the
        // far tails (`beta x` up to 6000).
        let axis = Vector3::new(theta.cos(), theta.sin(), 0.3).normalize();
        let square = Vector3::new(-theta.sin(), theta.cos(), 0.0) * across;
        let s2 = Softplus::Falling { gamma: 100.0, beta };
        let chi2 = |along: f64| {
            let (mut g, ids) = graph(&[a, a + square + along * axis]);
            g.add_edge(SquareToAxis::new(ids[0], ids[1], axis, s2, 1.0)).unwrap();
            g.chi2().unwrap()
        };
        let x = -along;
        let even = s2.evaluate(x).0 + s2.evaluate(-x).0;
        // chi2 is twice the cost.
        let cost = 0.5 * chi2(along);
        prop_assert!((cost - even).abs() <= 1e-9 * even + 1e-15, "{cost} against {even}");
        prop_assert!((chi2(along) - chi2(-along)).abs() <= 1e-12 * chi2(along));
        // Least where square, and growing away from it.
        let (zero, half, full) = (chi2(0.0), chi2(0.5 * along), chi2(along));
        prop_assert!(zero <= half && half <= full, "{zero} {half} {full}");
    }

    #[test]
    fn shoulder_hip_parallel_near_its_knee(ls in point(), angle in -0.6..0.6f64, tilt in -0.5..0.5f64) {
        // The shoulder line at `angle` from the hip line: cos(angle) spans t5 = 0.9.
        let rs = ls - 0.35 * Vector3::new(angle.cos(), tilt, angle.sin());
        let lh = ls + Vector3::new(0.0, 0.5, 0.0);
        let rh = lh - Vector3::new(0.2, 0.0, 0.0);
        let (g, ids) = graph(&[ls, rs, lh, rh]);
        check(&ShoulderHipParallel::new(ids[0], ids[1], ids[2], ids[3]), &g)?;
    }

    #[test]
    fn leg_suppression_near_its_knee(hip in point(), angle in 1.2..1.9f64, twist in -1.0..1.0f64) {
        // The thigh at `angle` from the hip line: cos^2 spans t4 = cos^2 80 deg.
        let other = hip - Vector3::new(0.2, 0.0, 0.0);
        let dir = Vector3::new(angle.cos(), angle.sin() * twist.cos(), angle.sin() * twist.sin());
        let knee = hip + 0.45 * dir;
        let (g, ids) = graph(&[knee, hip, other]);
        check(&LegSuppression::new(ids[0], ids[1], ids[2]), &g)?;
        let mut s1 = LegSuppression::new(ids[0], ids[1], ids[2]);
        s1.loss = Softplus::Rising { gamma: 1.0, beta: 50.0, threshold: 0.03 };
        check(&s1, &g)?;
    }
}

#[test]
fn a_missing_keypoint_contributes_nothing() {
    let (g, ids) = graph(&[Vector3::new(0.1, 0.2, 3.0)]);
    let camera = camera::Camera::pinhole(
        camera::Intrinsics::new(1000.0, 1000.0, 500.0, 500.0, 1000, 1000).unwrap(),
    );
    let e = Reprojection::new(ids[0], camera, None, 1.0);
    let mut r = [1.0, 1.0];
    e.residual(&g.vertices(), &mut r);
    assert_eq!(r, [0.0, 0.0]);
    assert_eq!(e.information(), graphopt::Information::Scalar(0.0));
    let e = Reprojection::new(ids[0], camera, Some((Point2::new(0.0, 0.0), 0.25)), 2.0);
    assert_eq!(e.information(), graphopt::Information::Scalar(0.5));
}
