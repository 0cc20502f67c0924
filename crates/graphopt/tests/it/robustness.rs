//! Robustness under hostile numbers and hostile files (issue 8): random graphs
//! with a NaN or infinite residual or Jacobian planted in part of the state
//! space, and random or mutated g2o text. Nothing panics, nothing non-finite
//! is accepted, and every failure names the edge and the iteration or line.

use graphopt::math::Vector3;
use graphopt::testing::point_tree;
use graphopt::{
    Algorithm, Derivatives, Edge, Error, Information, Jacobians, NonFiniteKind, Params, VertexId,
    Vertices, optimize,
};
use proptest::prelude::*;

/// What a poisoned edge returns inside its region.
#[derive(Clone, Copy, Debug)]
enum Poison {
    ResidualNan,
    ResidualInf,
    JacobianNan,
    JacobianInf,
}

/// A distance edge that is poisoned where its first vertex has `x > threshold`.
#[derive(Clone, Debug)]
struct Faulty {
    v: [VertexId; 2],
    length: f64,
    threshold: f64,
    poison: Poison,
}

impl Faulty {
    fn poisoned(&self, v: &Vertices<'_>) -> bool {
        v.get::<Vector3<f64>>(self.v[0]).x > self.threshold
    }
}

impl Edge for Faulty {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.v
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let d = v.get::<Vector3<f64>>(self.v[0]) - v.get::<Vector3<f64>>(self.v[1]);
        out[0] = match (self.poisoned(v), self.poison) {
            (true, Poison::ResidualNan) => f64::NAN,
            (true, Poison::ResidualInf) => f64::INFINITY,
            _ => d.norm() - self.length,
        };
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let d = v.get::<Vector3<f64>>(self.v[0]) - v.get::<Vector3<f64>>(self.v[1]);
        let mut u = d / d.norm().max(1e-12);
        match (self.poisoned(v), self.poison) {
            (true, Poison::JacobianNan) => u.x = f64::NAN,
            (true, Poison::JacobianInf) => u.y = f64::NEG_INFINITY,
            _ => {}
        }
        jac.vertex_mut(0).copy_from_slice(u.as_slice());
        jac.vertex_mut(1).copy_from_slice((-u).as_slice());
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(10.0)
    }
}

fn poison() -> impl Strategy<Value = Poison> {
    prop_oneof![
        Just(Poison::ResidualNan),
        Just(Poison::ResidualInf),
        Just(Poison::JacobianNan),
        Just(Poison::JacobianInf)
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Poisoned at the start: an error naming the edge, iteration 0 and the
    /// quantity. Poisoned elsewhere: the optimizer never accepts a state in
    /// the poisoned region, and ends finite and no worse than it started.
    #[test]
    fn planted_nans_are_reported_or_avoided_never_propagated(
        n in 3usize..16,
        seed in 0u64..1000,
        a in 0usize..16,
        b in 0usize..16,
        offset in -0.5f64..0.5,
        poison in poison(),
        gauss_newton in any::<bool>(),
    ) {
        let mut s = point_tree(n, 0.05, seed);
        let (a, b) = (s.ids[a % n], s.ids[(a % n + 1 + b % (n - 1)) % n]);
        let start = s.graph.vertex::<Vector3<f64>>(a).unwrap().x;
        let threshold = start + offset;
        let faulty = s.graph.add_edge(Faulty { v: [a, b], length: 0.3, threshold, poison }).unwrap();
        let params = Params {
            algorithm: if gauss_newton { Algorithm::GaussNewton } else { Algorithm::LevenbergMarquardt },
            ..Params::default()
        };
        let result = optimize(&mut s.graph, &params);
        let x = s.graph.vertex::<Vector3<f64>>(a).unwrap().x;
        if start > threshold {
            let Err(Error::NonFinite { edge, iteration, what }) = result else {
                return Err(TestCaseError::fail(format!("expected NonFinite, got {result:?}")));
            };
            prop_assert_eq!(edge, faulty.index());
            prop_assert_eq!(iteration, 0);
            let want = match poison {
                Poison::ResidualNan | Poison::ResidualInf => NonFiniteKind::Residual,
                _ => NonFiniteKind::Jacobian,
            };
            prop_assert_eq!(what, want);
            // Nothing moved.
            prop_assert_eq!(x, start);
        } else {
            let report = result.map_err(|e| TestCaseError::fail(format!("{e}")))?;
            prop_assert!(report.final_cost.is_finite());
            if !gauss_newton {
                // LM only accepts steps that lower the cost.
                prop_assert!(report.final_cost <= report.initial_cost);
            }
            prop_assert!(x <= threshold, "accepted a poisoned state: x = {x} > {threshold}");
            for id in &s.ids {
                let p = s.graph.vertex::<Vector3<f64>>(*id).unwrap();
                prop_assert!(p.iter().all(|c| c.is_finite()));
            }
        }
    }

    /// Any text: Ok or an error with a line number; never a panic or a hang.
    #[test]
    fn any_text_parses_or_fails_with_a_line(text in "\\PC{0,300}") {
        match graphopt::g2o::parse(&text) {
            Ok(_) | Err(Error::Parse { .. }) => {}
            Err(e) => return Err(TestCaseError::fail(format!("unexpected error kind: {e}"))),
        }
    }

    /// g2o-shaped lines with hostile values: huge ids, NaN, inf, missing or
    /// extra fields, unknown tags, duplicated vertices.
    #[test]
    fn hostile_g2o_lines_parse_or_fail_with_a_line(lines in proptest::collection::vec(g2o_line(), 0..12)) {
        let text = lines.join("\n");
        match graphopt::g2o::parse(&text) {
            Ok(g) => {
                // An accepted file optimizes or reports an error; never panics.
                let mut graph = g.graph;
                let _ = optimize(&mut graph, &Params { max_iterations: 5, ..Params::default() });
            }
            Err(Error::Parse { line, .. }) => prop_assert!(line >= 1 && line <= lines.len().max(1)),
            Err(e) => return Err(TestCaseError::fail(format!("unexpected error kind: {e}"))),
        }
    }
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (-10.0f64..10.0).prop_map(|x| format!("{x}")),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e400".to_string()),
        Just("0".to_string()),
        Just("abc".to_string()),
    ]
}

fn id() -> impl Strategy<Value = String> {
    prop_oneof![
        (0u64..4).prop_map(|i| i.to_string()),
        Just("18446744073709551615".to_string()),
        Just("-1".to_string()),
        Just("99999999999999999999999".to_string()),
    ]
}

fn g2o_line() -> impl Strategy<Value = String> {
    let tag = prop_oneof![
        Just("VERTEX_SE2"),
        Just("EDGE_SE2"),
        Just("VERTEX_SE3:QUAT"),
        Just("EDGE_SE3:QUAT"),
        Just("FIX"),
        Just("VERTEX_XY"),
        Just("#"),
    ];
    (tag, proptest::collection::vec(id(), 0..3), proptest::collection::vec(number(), 0..32))
        .prop_map(|(t, ids, nums)| format!("{t} {} {}", ids.join(" "), nums.join(" ")))
}
