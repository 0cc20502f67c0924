//! Initialization (spanning tree, chordal relaxation) and g2o files with only edges.

use graphopt::edges::{EdgeSe2, EdgeSe3};
use graphopt::init::{Init, initialize};
use graphopt::math::{Matrix3, Matrix6, Vector3, Vector6};
use graphopt::testing::{Rng, se2_grid, se3_grid};
use graphopt::{Algorithm, Graph, Params, Se2, Se3, VertexId, g2o, optimize};
use proptest::prelude::*;

use crate::strategies::{se2, se3};

/// A random connected graph over `truth`: a random tree (each vertex joined to an
/// earlier one) plus `extra` random chords, exact measurements, random positive
/// diagonal information. Vertex 0 is fixed at its truth; the others start at
/// `start(k)`.
fn random_graph<P: graphopt::Vertex + Copy>(
    truth: &[P],
    extra: usize,
    seed: u64,
    between: impl Fn(&P, &P) -> P,
    add: impl Fn(&mut Graph, VertexId, VertexId, P, &mut Rng),
    start: impl Fn(usize) -> P,
) -> (Graph, Vec<VertexId>) {
    let mut rng = Rng::new(seed);
    let mut graph = Graph::new();
    let ids: Vec<_> = (0..truth.len())
        .map(|k| graph.add_vertex(if k == 0 { truth[0] } else { start(k) }))
        .collect();
    graph.set_fixed(ids[0], true);
    let mut pairs: Vec<(usize, usize)> =
        (1..truth.len()).map(|k| ((rng.next_u64() % k as u64) as usize, k)).collect();
    for _ in 0..extra {
        let a = (rng.next_u64() % truth.len() as u64) as usize;
        let b = (rng.next_u64() % truth.len() as u64) as usize;
        if a != b {
            pairs.push((a, b));
        }
    }
    for (a, b) in pairs {
        // Either direction, so that the tree must invert measurements.
        let (i, j) = if rng.uniform() < 0.5 { (a, b) } else { (b, a) };
        add(&mut graph, ids[i], ids[j], between(&truth[i], &truth[j]), &mut rng);
    }
    (graph, ids)
}

fn add_se2(graph: &mut Graph, i: VertexId, j: VertexId, z: Se2, rng: &mut Rng) {
    let info = Matrix3::from_diagonal(&Vector3::new(
        1.0 + 99.0 * rng.uniform(),
        1.0 + 99.0 * rng.uniform(),
        1.0 + 999.0 * rng.uniform(),
    ));
    graph.add_edge(EdgeSe2::new(i, j, z, info)).unwrap();
}

fn add_se3(graph: &mut Graph, i: VertexId, j: VertexId, z: Se3, rng: &mut Rng) {
    let t = 1.0 + 99.0 * rng.uniform();
    let r = 1.0 + 999.0 * rng.uniform();
    let info = Matrix6::from_diagonal(&Vector6::new(t, t, t, r, r, r));
    graph.add_edge(EdgeSe3::new(i, j, z, info)).unwrap();
}

fn se2_angles(graph: &Graph, ids: &[VertexId], truth: &[Se2]) -> Vec<f64> {
    let angle = |(&id, x): (&VertexId, &Se2)| {
        (graph.vertex::<Se2>(id).unwrap().rotation.inverse() * x.rotation).angle().abs()
    };
    ids.iter().zip(truth).map(angle).collect()
}

fn se3_angles(graph: &Graph, ids: &[VertexId], truth: &[Se3]) -> Vec<f64> {
    let angle = |(&id, x): (&VertexId, &Se3)| {
        graph.vertex::<Se3>(id).unwrap().rotation.angle_to(&x.rotation)
    };
    ids.iter().zip(truth).map(angle).collect()
}

fn se2_errors(graph: &Graph, ids: &[VertexId], truth: &[Se2]) -> (f64, f64) {
    ids.iter().zip(truth).fold((0.0f64, 0.0f64), |(r, t), (&id, x)| {
        let p = graph.vertex::<Se2>(id).unwrap();
        let dr = (p.rotation.inverse() * x.rotation).angle().abs();
        (r.max(dr), t.max((p.translation - x.translation).norm()))
    })
}

fn se3_errors(graph: &Graph, ids: &[VertexId], truth: &[Se3]) -> (f64, f64) {
    ids.iter().zip(truth).fold((0.0f64, 0.0f64), |(r, t), (&id, x)| {
        let p = graph.vertex::<Se3>(id).unwrap();
        (r.max(p.rotation.angle_to(&x.rotation)), t.max((p.translation - x.translation).norm()))
    })
}

proptest! {

    /// Noise-free measurements: both the tree and the relaxation recover every
    /// pose from any start.
    #[test]
    fn noise_free_se2_graphs_are_recovered_exactly(
        truth in prop::collection::vec(se2(), 2..40),
        starts in prop::collection::vec(se2(), 40),
        extra in 0usize..40,
        seed in any::<u64>(),
    ) {
        for init in [Init::SpanningTree, Init::Chordal] {
            let (mut graph, ids) = random_graph(
                &truth, extra, seed, |a, b| a.inverse().compose(b), add_se2, |k| starts[k],
            );
            let report = initialize(&mut graph, init, &[]).unwrap();
            prop_assert_eq!(report.components, 1);
            prop_assert_eq!(report.vertices_set, truth.len() - 1);
            let (rot, trans) = se2_errors(&graph, &ids, &truth);
            prop_assert!(rot < 1e-9 && trans < 1e-7, "{init:?}: rotation {rot}, translation {trans}");
        }
    }

    #[test]
    fn noise_free_se3_graphs_are_recovered_exactly(
        truth in prop::collection::vec(se3(), 2..30),
        starts in prop::collection::vec(se3(), 30),
        extra in 0usize..30,
        seed in any::<u64>(),
    ) {
        for init in [Init::SpanningTree, Init::Chordal] {
            let (mut graph, ids) = random_graph(
                &truth, extra, seed, |a, b| a.inverse().compose(b), add_se3, |k| starts[k],
            );
            initialize(&mut graph, init, &[]).unwrap();
            let (rot, trans) = se3_errors(&graph, &ids, &truth);
            prop_assert!(rot < 1e-8 && trans < 1e-7, "{init:?}: rotation {rot}, translation {trans}");
            prop_assert!(graph.chi2().unwrap() < 1e-10);
        }
    }

    /// Under noise, on a grid with loop closures, the chordal rotations are about
    /// as close to the truth as the best estimate from the rotation measurements
    /// alone (the optimum of the same graph with negligible translation
    /// information: the same draws of rotation noise, since the generator draws
    /// translation noise first): RMS error within 1.1 times its RMS plus
    /// 0.1 sigma (over 1000 cases: at most 1.06 times, and 0.08 sigma more).
    #[test]
    fn chordal_rotations_are_as_good_as_rotation_averaging_under_noise(
        sigma_r in 0.002f64..0.05,
        seed in any::<u64>(),
        three_d in any::<bool>(),
    ) {
        let rms = |e: Vec<f64>| (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        let (chordal, averaged) = if three_d {
            let mut s = se3_grid(8, 8, 0.01, sigma_r, seed);
            initialize(&mut s.graph, Init::Chordal, &[]).unwrap();
            let mut r = se3_grid(8, 8, 1e3, sigma_r, seed);
            initialize(&mut r.graph, Init::Chordal, &[]).unwrap();
            optimize(&mut r.graph, &Params::default()).unwrap();
            (rms(se3_angles(&s.graph, &s.ids, &s.truth)), rms(se3_angles(&r.graph, &r.ids, &r.truth)))
        } else {
            let mut s = se2_grid(8, 8, 0.01, sigma_r, seed);
            initialize(&mut s.graph, Init::Chordal, &[]).unwrap();
            let mut r = se2_grid(8, 8, 1e3, sigma_r, seed);
            initialize(&mut r.graph, Init::Chordal, &[]).unwrap();
            optimize(&mut r.graph, &Params::default()).unwrap();
            (rms(se2_angles(&s.graph, &s.ids, &s.truth)), rms(se2_angles(&r.graph, &r.ids, &r.truth)))
        };
        prop_assert!(chordal < 1.1 * averaged + 0.1 * sigma_r,
            "chordal rms {chordal}, rotation averaging rms {averaged}, sigma {sigma_r}");
    }
}

/// The relaxation is a better start than odometry: after it, LM needs fewer
/// iterations and ends at the same optimum.
#[test]
fn chordal_start_reaches_the_same_optimum_in_fewer_iterations() {
    for seed in 0..4 {
        let reference = {
            let mut s = se3_grid(10, 10, 0.05, 0.05, seed);
            optimize(&mut s.graph, &Params::default()).unwrap()
        };
        let mut s = se3_grid(10, 10, 0.05, 0.05, seed);
        let start = s.graph.chi2().unwrap();
        initialize(&mut s.graph, Init::Chordal, &[]).unwrap();
        let relaxed = s.graph.chi2().unwrap();
        assert!(relaxed < 0.1 * start, "seed {seed}: {relaxed} from {start}");
        let report = optimize(&mut s.graph, &Params::default()).unwrap();
        assert!((report.final_chi2 - reference.final_chi2).abs() < 1e-6 * reference.final_chi2);
        assert!(report.iterations <= reference.iterations, "{report:?} against {reference:?}");
    }
}

/// Components without a fixed vertex are anchored at their first vertex, which
/// keeps its value; nothing is fixed or freed.
#[test]
fn every_component_gets_an_anchor_and_the_gauge_is_untouched() {
    let mut graph = Graph::new();
    let a: Vec<_> = (0..3).map(|k| graph.add_vertex(Se2::new(k as f64 * 10.0, 5.0, 0.3))).collect();
    let b: Vec<_> = (0..3).map(|_| graph.add_vertex(Se3::identity())).collect();
    let step = Se2::new(1.0, 0.0, 0.5);
    for k in 0..2 {
        graph.add_edge(EdgeSe2::new(a[k], a[k + 1], step, Matrix3::identity())).unwrap();
        let z = Se3::from_parts(Default::default(), Vector3::new(0.0, 0.0, 2.0));
        graph.add_edge(EdgeSe3::new(b[k], b[k + 1], z, Matrix6::identity())).unwrap();
    }
    let report = initialize(&mut graph, Init::Chordal, &[]).unwrap();
    assert_eq!(report.components, 2);
    assert_eq!(report.anchors, vec![a[0], b[0]]);
    assert!((0..6).all(|v| !graph.is_fixed(VertexId::from_index(v))));
    assert_eq!(*graph.vertex::<Se2>(a[0]).unwrap(), Se2::new(0.0, 5.0, 0.3));
    let expected = Se2::new(0.0, 5.0, 0.3).compose(&step).compose(&step);
    let got = graph.vertex::<Se2>(a[2]).unwrap();
    assert!((got.translation - expected.translation).norm() < 1e-9);
    assert!((graph.vertex::<Se3>(b[2]).unwrap().translation.z - 4.0).abs() < 1e-9);
    assert!(graph.chi2().unwrap() < 1e-18);
}

/// `Init::AsGiven` keeps the given vertices and composes only the missing ones.
#[test]
fn as_given_fills_only_the_vertices_that_were_not_given() {
    let s = se2_grid(5, 5, 0.02, 0.01, 7);
    let mut graph = s.graph;
    let before: Vec<Se2> = s.ids.iter().map(|&v| *graph.vertex::<Se2>(v).unwrap()).collect();
    let given: Vec<bool> = (0..s.ids.len()).map(|k| k % 3 != 1).collect();
    for (k, &v) in s.ids.iter().enumerate() {
        if !given[k] {
            *graph.vertex_mut::<Se2>(v).unwrap() = Se2::new(1e3, -1e3, 2.0);
        }
    }
    let report = initialize(&mut graph, Init::AsGiven, &given).unwrap();
    assert_eq!(report.vertices_set, given.iter().filter(|&&g| !g).count());
    for (k, &v) in s.ids.iter().enumerate() {
        let p = graph.vertex::<Se2>(v).unwrap();
        if given[k] {
            assert_eq!(*p, before[k]);
        } else {
            assert!(p.translation.norm() < 10.0, "vertex {k} was not composed: {p:?}");
        }
    }
}

/// The project's own grid, written as a g2o file in the shape SE-Sync ships
/// (edges only, CRLF, unordered lines, sparse ids), loads and reaches the same
/// optimum as the file with its vertices.
#[test]
fn edge_only_files_load_and_solve() {
    for three_d in [false, true] {
        let (graph, n) = if three_d {
            let s = se3_grid(6, 6, 0.03, 0.02, 3);
            (s.graph, s.ids.len())
        } else {
            let s = se2_grid(6, 6, 0.03, 0.02, 3);
            (s.graph, s.ids.len())
        };
        let mut full = g2o::G2o::from_graph(graph);
        let mut text = Vec::new();
        g2o::write(&full, &mut text).unwrap();
        let text = String::from_utf8(text).unwrap();
        let reference = optimize(&mut full.graph, &Params::default()).unwrap();
        // Edges only, ids remapped to 1000 + 7k, reversed order, CRLF.
        let mut lines: Vec<String> = text
            .lines()
            .filter(|l| l.starts_with("EDGE"))
            .map(|l| {
                let mut f: Vec<String> = l.split(' ').map(str::to_string).collect();
                for k in [1, 2] {
                    f[k] = (1000 + 7 * f[k].parse::<i64>().unwrap()).to_string();
                }
                f.join(" ")
            })
            .collect();
        lines.reverse();
        let edge_only = lines.join("\r\n") + "\r\n";
        let mut loaded = g2o::parse(&edge_only).unwrap();
        assert_eq!(loaded.graph.vertex_count(), n);
        assert!(loaded.given.iter().all(|&g| !g));
        assert_eq!(loaded.ids[0], 1000, "missing vertices are added in ascending id order");
        assert!(loaded.graph.chi2().unwrap().is_finite());
        loaded.graph.set_fixed(VertexId::from_index(0), true);
        for init in [Init::AsGiven, Init::Chordal] {
            loaded.initialize(init).unwrap();
            for algorithm in [Algorithm::LevenbergMarquardt, Algorithm::Dogleg] {
                let mut g = g2o::parse(&edge_only).unwrap();
                g.graph.set_fixed(VertexId::from_index(0), true);
                g.initialize(init).unwrap();
                let params = Params { algorithm, ..Params::default() };
                let report = optimize(&mut g.graph, &params).unwrap();
                assert!(
                    (report.final_chi2 - reference.final_chi2).abs() < 1e-6 * reference.final_chi2,
                    "3d {three_d}, {init:?}, {algorithm:?}: {} against {}",
                    report.final_chi2,
                    reference.final_chi2
                );
            }
        }
    }
}
