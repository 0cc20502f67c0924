//! A small graph whose reprojection and bone edges alone are ambiguous is driven
//! to the right depth order by the orientation edge.

use constraints::{BoneLength, DepthOrder, OrientationWeights, Reprojection, orientation_score};
use graphopt::{Graph, Params, optimize};
use nalgebra::Vector3;
use skeleton::Joint;

use crate::poses::{Stance, camera, pose, project};

/// Neck fixed at the truth; both shoulders free, started as the paper starts a
/// sequence, back-projected onto their rays at the neck's depth, and nudged 5 mm
/// towards the wrong depth order. There the reprojection and bone edges have
/// two exact solutions per shoulder and pull towards the nearer, wrong one.
/// Returns the left-minus-right shoulder depth after optimizing (positive when
/// right) and the true magnitude.
fn solve(with_orientation: bool) -> (f64, f64) {
    let truth = pose(Stance { yaw_deg: 60.0, ..Stance::default() });
    let pixels = project(&truth);
    let cam = camera();
    let mut g = Graph::new();
    let neck_p = truth.get(Joint::Neck);
    let neck = g.add_vertex(neck_p.coords);
    g.set_fixed(neck, true);
    let mut ids = Vec::new();
    for j in [Joint::LeftShoulder, Joint::RightShoulder] {
        let on_ray = truth.get(j) * (neck_p.z / truth.get(j).z);
        let wrong = -(truth.get(j).z - neck_p.z).signum() * 0.005;
        let start = on_ray * ((on_ray.z + wrong) / on_ray.z);
        let id = g.add_vertex(start.coords);
        let px = pixels.get(j).unwrap().pixel();
        g.add_edge(Reprojection::new(id, cam, Some((px, 1.0)), 1.0)).unwrap();
        g.add_edge(BoneLength::new(id, neck, (truth.get(j) - neck_p).norm(), 1e4)).unwrap();
        ids.push(id);
    }
    if with_orientation {
        let r = orientation_score(&pixels, &OrientationWeights::default()).unwrap();
        // The edge has to outweigh the bones' pull towards the nearer, wrong
        // roots: with weight 1e3 or 1e4 the order comes out right but the
        // shoulders stop short (0.03 and 0.09 m of 0.31), at 1e5 they reach it.
        // Choosing these weights is the pipeline's job (docs/constraints.md).
        let mut e = DepthOrder::upper_body(ids[0], ids[1], r);
        e.weight = 1e5;
        g.add_edge(e).unwrap();
    }
    optimize(&mut g, &Params { max_iterations: 500, ..Params::default() }).unwrap();
    let z = |id| g.vertex::<Vector3<f64>>(id).unwrap().z;
    let truth_order = truth.get(Joint::LeftShoulder).z - truth.get(Joint::RightShoulder).z;
    ((z(ids[0]) - z(ids[1])) * truth_order.signum(), truth_order.abs())
}

#[test]
fn the_orientation_edge_fixes_the_shoulder_depth_order() {
    let (without, _) = solve(false);
    assert!(without < 0.0, "reprojection and bones alone keep the flipped order ({without})");
    let (with, magnitude) = solve(true);
    assert!(
        with > 0.5 * magnitude,
        "with the orientation edge the order is right ({with} of {magnitude})"
    );
}
