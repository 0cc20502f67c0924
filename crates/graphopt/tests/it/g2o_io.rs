//! The g2o text format: what real files contain, and what must be an error.

use graphopt::g2o::{self, G2o};
use graphopt::{Error, Params, Se2, Se3, VertexId, optimize};

fn parse(text: &str) -> G2o {
    g2o::parse(text).unwrap_or_else(|e| panic!("{e}"))
}

#[track_caller]
fn parse_error(text: &str, line: usize, fragment: &str) {
    match g2o::parse(text) {
        Err(Error::Parse { line: l, message }) => {
            assert_eq!(l, line, "wrong line for {message:?}");
            assert!(message.contains(fragment), "{message:?} does not mention {fragment:?}");
        }
        other => panic!("expected a parse error on line {line}, got {other:?}"),
    }
}

#[test]
fn edges_before_vertices_tabs_blank_lines_and_comments() {
    let text = "# a comment\n\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n\
                VERTEX_SE2\t0 0 0 0\n   VERTEX_SE2 1   0.9 0.1\t0.05\n\nFIX 0\n";
    let mut g = parse(text);
    assert_eq!((g.graph.vertex_count(), g.graph.edge_count()), (2, 1));
    assert!(g.graph.is_fixed(VertexId::from_index(0)));
    assert!(g.skipped.is_empty());
    optimize(&mut g.graph, &Params::default()).unwrap();
    // The gauge: FIX keeps vertex 0 exactly where the file put it.
    assert_eq!(*g.graph.vertex::<Se2>(g.vertex_id(0).unwrap()).unwrap(), Se2::new(0.0, 0.0, 0.0));
    let p = g.graph.vertex::<Se2>(g.vertex_id(1).unwrap()).unwrap();
    assert!((p.translation.x - 1.0).abs() < 1e-9 && p.translation.y.abs() < 1e-9);
}

#[test]
fn unknown_tags_are_counted_not_silently_dropped() {
    let text = "VERTEX_SE2 0 0 0 0\nVERTEX_XY 5 1 2\nVERTEX_XY 6 1 2\nEDGE_SE2_XY 0 5 1 1 1 0 1\nPARAMS_SE2OFFSET 0 0 0 0\n";
    let g = parse(text);
    assert_eq!(g.graph.vertex_count(), 1);
    assert_eq!(g.skipped.get("VERTEX_XY"), Some(&2));
    assert_eq!(g.skipped.get("EDGE_SE2_XY"), Some(&1));
    assert_eq!(g.skipped.get("PARAMS_SE2OFFSET"), Some(&1));
}

#[test]
fn malformed_lines_name_their_line_number() {
    parse_error("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0\n", 2, "takes 4 fields");
    parse_error("VERTEX_SE2 0 0 0 abc\n", 1, "not a number");
    parse_error("VERTEX_SE2 0 0 0 nan\n", 1, "not finite");
    parse_error("VERTEX_SE2 x 0 0 0\n", 1, "bad vertex id");
    parse_error("VERTEX_SE2 0 0 0 0\n\nVERTEX_SE2 0 1 1 1\n", 3, "defined twice");
    parse_error(
        "EDGE_SE2 0 7 1 0 0 1 0 0 1 0 1\nEDGE_SE3:QUAT 7 8 0 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n",
        2,
        "both SE2 and SE3 edges",
    );
    parse_error("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 0\n", 1, "zero length");
    parse_error(
        "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE2 1 0 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n",
        3,
        "not an SE2 vertex",
    );
    parse_error("VERTEX_SE2 0 0 0 0\nFIX 3\n", 2, "FIX names vertex 3");
    parse_error("EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nFIX 3\n", 2, "FIX names vertex 3");
    parse_error("FIX\n", 1, "at least one");
}

#[test]
fn indefinite_information_is_clamped_and_counted() {
    // Eigenvalues of [[1, 2], [2, 1]] are 3 and -1.
    let text = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1 2 0 1 0 1\n";
    let g = parse(text);
    assert_eq!(g.clamped_information, 1);
    let e = g.graph.edges().next().unwrap();
    let any: &dyn std::any::Any = e;
    let e = any.downcast_ref::<graphopt::edges::EdgeSe2>().unwrap();
    let eig = e.information.symmetric_eigenvalues();
    assert!(eig.iter().all(|&l| l >= -1e-12), "{eig:?}");
    assert!((e.information[(0, 1)] - 1.5).abs() < 1e-12, "{}", e.information);
}

#[test]
fn write_then_read_round_trips() {
    let text = "VERTEX_SE3:QUAT 3 1 2 3 0 0 0.38268343236 0.92387953251\n\
                VERTEX_SE3:QUAT 8 1.5 2 3 0.1 0 0 0.99498743710\n\
                EDGE_SE3:QUAT 3 8 0.5 0 0 0 0 0 1 \
                10 0 0 0 0 0 10 0 0 0 0 10 0 0 0 40 0 0 40 0 40\nFIX 3\n";
    let a = parse(text);
    let mut out = Vec::new();
    assert_eq!(g2o::write(&a, &mut out).unwrap(), 0);
    let b = parse(std::str::from_utf8(&out).unwrap());
    assert_eq!(a.ids, b.ids);
    assert!(b.graph.is_fixed(b.vertex_id(3).unwrap()));
    assert_eq!(a.graph.chi2().unwrap(), b.graph.chi2().unwrap());
    for id in [3, 8] {
        let (p, q) = (
            a.graph.vertex::<Se3>(a.vertex_id(id).unwrap()).unwrap(),
            b.graph.vertex::<Se3>(b.vertex_id(id).unwrap()).unwrap(),
        );
        assert_eq!(p, q);
    }
}

#[test]
fn non_unit_quaternions_are_normalized() {
    let g = parse("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 2\n");
    let p = g.graph.vertex::<Se3>(VertexId::from_index(0)).unwrap();
    assert!((p.rotation.quaternion().norm() - 1.0).abs() < 1e-15);
}
