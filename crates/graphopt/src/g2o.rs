//! Reading and writing the g2o text format for 2D and 3D pose graphs.
//!
//! Understood tags: `VERTEX_SE2 id x y theta`, `EDGE_SE2 i j x y theta` + the 6
//! upper-triangle entries of the 3x3 information, `VERTEX_SE3:QUAT id x y z qx qy qz qw`,
//! `EDGE_SE3:QUAT i j x y z qx qy qz qw` + the 21 upper-triangle entries of the 6x6
//! information (for g2o's error `[x y z qx qy qz]`), and `FIX id...`.
//! Any other tag is skipped and counted in [`G2o::skipped`]; a line starting with
//! `#` is a comment. Fields may be separated by any whitespace, blank lines are
//! allowed, and edges may come before the vertices they name.
//!
//! A vertex that only edges name (SE-Sync's files carry no `VERTEX` lines at all)
//! is added, after the given ones in ascending id order, and its value composed
//! along a breadth-first spanning tree from the given vertices (or, in a
//! component with none, from its first vertex at the identity):
//! [`crate::init::Init::AsGiven`]. [`G2o::given`] tells which vertices the file gave.
//!
//! Information matrices that are not positive semi-definite (some public files
//! have them) are projected onto the PSD cone, `Omega <- V max(Lambda, 0) V^T`,
//! so that the cost can never go negative; [`G2o::clamped_information`] counts them.

use std::collections::BTreeMap;
use std::io::Write;

use nalgebra::{Quaternion, SymmetricEigen, UnitQuaternion};

use crate::edges::{EdgeSe2, EdgeSe3};
use crate::error::Error;
use crate::graph::{Graph, VertexId};
use crate::init::{Init, Initialized};
use crate::math::{Matrix3, Matrix6, Vector3};
use crate::se2::Se2;
use crate::se3::Se3;

/// A pose graph read from a g2o file.
#[derive(Debug)]
pub struct G2o {
    /// The graph: vertices in file order, then edges in file order.
    pub graph: Graph,
    /// The file's id of each vertex, indexed by [`VertexId::index`].
    pub ids: Vec<i64>,
    /// Whether the file gave each vertex's value (a `VERTEX` line), indexed by
    /// [`VertexId::index`]; the others were named only by edges.
    pub given: Vec<bool>,
    /// Lines with a tag this reader does not understand, by tag.
    pub skipped: BTreeMap<String, usize>,
    /// Edges whose information was not PSD and was clamped.
    pub clamped_information: usize,
    /// File id to vertex, built while parsing.
    index: BTreeMap<i64, VertexId>,
}

impl G2o {
    /// A graph built in code, to be written with [`write()`]: file ids `0..n` in
    /// vertex order, every vertex given.
    pub fn from_graph(graph: Graph) -> Self {
        let n = graph.vertex_count();
        let ids: Vec<i64> = (0..n as i64).collect();
        let index = ids.iter().map(|&id| (id, VertexId(id as u32))).collect();
        Self {
            graph,
            ids,
            given: vec![true; n],
            skipped: BTreeMap::new(),
            clamped_information: 0,
            index,
        }
    }

    /// The vertex with the given file id.
    pub fn vertex_id(&self, file_id: i64) -> Option<VertexId> {
        self.index.get(&file_id).copied()
    }

    /// Whether any vertex is fixed.
    pub fn has_fixed_vertex(&self) -> bool {
        (0..self.graph.vertex_count()).any(|i| self.graph.is_fixed(VertexId(i as u32)))
    }

    /// Re-initializes the graph's vertices ([`crate::init::initialize`], with
    /// [`G2o::given`]).
    ///
    /// # Errors
    ///
    /// As [`crate::init::initialize`].
    pub fn initialize(&mut self, init: Init) -> Result<Initialized, Error> {
        crate::init::initialize(&mut self.graph, init, &self.given)
    }
}

enum Parsed {
    Se2(Se2),
    Se3(Se3),
}

#[expect(clippy::large_enum_variant, reason = "a short-lived parse buffer")]
enum ParsedEdge {
    Se2 { i: i64, j: i64, z: Se2, info: Matrix3<f64> },
    Se3 { i: i64, j: i64, z: Se3, info: Matrix6<f64> },
}

/// Parses g2o text.
///
/// # Errors
///
/// [`Error::Parse`] naming the 1-based line of a malformed line (wrong field
/// count, a field that is not a finite number, a zero quaternion, a duplicate
/// vertex id, an edge or `FIX` naming a vertex of the wrong type, a `FIX`
/// naming a vertex that no line defines or uses).
pub fn parse(text: &str) -> Result<G2o, Error> {
    let mut vertices: Vec<(i64, Parsed, usize)> = Vec::new();
    let mut edges: Vec<(ParsedEdge, usize)> = Vec::new();
    let mut fixes: Vec<(i64, usize)> = Vec::new();
    let mut skipped = BTreeMap::new();
    let mut clamped = 0;
    for (n, line) in text.lines().enumerate() {
        let line_no = n + 1;
        let mut fields = line.split_whitespace();
        let Some(tag) = fields.next() else { continue };
        if tag.starts_with('#') {
            continue;
        }
        let rest: Vec<&str> = fields.collect();
        let err = |message: String| Error::Parse { line: line_no, message };
        match tag {
            "VERTEX_SE2" => {
                let (id, v) = ids_and_numbers::<1, 3>(&rest, tag).map_err(err)?;
                vertices.push((id[0], Parsed::Se2(Se2::new(v[0], v[1], v[2])), line_no));
            }
            "VERTEX_SE3:QUAT" => {
                let (id, v) = ids_and_numbers::<1, 7>(&rest, tag).map_err(err)?;
                let pose = se3_from(&v).map_err(err)?;
                vertices.push((id[0], Parsed::Se3(pose), line_no));
            }
            "EDGE_SE2" => {
                let (id, v) = ids_and_numbers::<2, 9>(&rest, tag).map_err(err)?;
                let mut info = upper_triangle::<3>(&v[3..]);
                if make_psd3(&mut info) {
                    clamped += 1;
                }
                let z = Se2::new(v[0], v[1], v[2]);
                edges.push((ParsedEdge::Se2 { i: id[0], j: id[1], z, info }, line_no));
            }
            "EDGE_SE3:QUAT" => {
                let (id, v) = ids_and_numbers::<2, 28>(&rest, tag).map_err(err)?;
                let z = se3_from(&v[..7]).map_err(err)?;
                let mut info = upper_triangle::<6>(&v[7..]);
                if make_psd6(&mut info) {
                    clamped += 1;
                }
                edges.push((ParsedEdge::Se3 { i: id[0], j: id[1], z, info }, line_no));
            }
            "FIX" => {
                if rest.is_empty() {
                    return Err(err("FIX needs at least one vertex id".into()));
                }
                for f in &rest {
                    let id =
                        f.parse::<i64>().map_err(|_| err(format!("FIX: bad vertex id {f:?}")))?;
                    fixes.push((id, line_no));
                }
            }
            other => *skipped.entry(other.to_string()).or_insert(0) += 1,
        }
    }

    let mut graph = Graph::new();
    let mut index = BTreeMap::new();
    let mut ids = Vec::with_capacity(vertices.len());
    let mut is_se3 = Vec::with_capacity(vertices.len());
    for (id, v, line) in vertices {
        if index.contains_key(&id) {
            return Err(Error::Parse { line, message: format!("vertex {id} is defined twice") });
        }
        let vid = match v {
            Parsed::Se2(p) => {
                is_se3.push(false);
                graph.add_vertex(p)
            }
            Parsed::Se3(p) => {
                is_se3.push(true);
                graph.add_vertex(p)
            }
        };
        index.insert(id, vid);
        ids.push(id);
    }
    // Vertices named only by edges: added at the identity, typed by the edge.
    let mut missing = BTreeMap::<i64, bool>::new();
    for (e, line) in &edges {
        let (i, j, se3) = match e {
            ParsedEdge::Se2 { i, j, .. } => (*i, *j, false),
            ParsedEdge::Se3 { i, j, .. } => (*i, *j, true),
        };
        for id in [i, j] {
            if index.contains_key(&id) {
                continue;
            }
            if let Some(&was) = missing.get(&id)
                && was != se3
            {
                return Err(Error::Parse {
                    line: *line,
                    message: format!("vertex {id} is named by both SE2 and SE3 edges"),
                });
            }
            missing.insert(id, se3);
        }
    }
    let mut given = vec![true; ids.len()];
    for (&id, &se3) in &missing {
        let vid =
            if se3 { graph.add_vertex(Se3::identity()) } else { graph.add_vertex(Se2::identity()) };
        is_se3.push(se3);
        index.insert(id, vid);
        ids.push(id);
        given.push(false);
    }
    let lookup = |id: i64, want_se3: bool, line: usize| -> Result<VertexId, Error> {
        let v = *index
            .get(&id)
            .ok_or_else(|| Error::Parse { line, message: format!("vertex {id} is not defined") })?;
        if is_se3[v.index()] != want_se3 {
            let kind = if want_se3 { "SE3" } else { "SE2" };
            return Err(Error::Parse {
                line,
                message: format!("vertex {id} is not an {kind} vertex"),
            });
        }
        Ok(v)
    };
    for (e, line) in edges {
        match e {
            ParsedEdge::Se2 { i, j, z, info } => {
                let (a, b) = (lookup(i, false, line)?, lookup(j, false, line)?);
                graph.add_edge(EdgeSe2::new(a, b, z, info))?;
            }
            ParsedEdge::Se3 { i, j, z, info } => {
                let (a, b) = (lookup(i, true, line)?, lookup(j, true, line)?);
                graph.add_edge(EdgeSe3::new(a, b, z, info))?;
            }
        }
    }
    for (id, line) in fixes {
        let v = *index.get(&id).ok_or_else(|| Error::Parse {
            line,
            message: format!("FIX names vertex {id}, which is not defined"),
        })?;
        graph.set_fixed(v, true);
    }
    if !missing.is_empty() {
        crate::init::initialize(&mut graph, Init::AsGiven, &given)?;
    }
    Ok(G2o { graph, ids, given, skipped, clamped_information: clamped, index })
}

/// Reads a g2o file.
///
/// # Errors
///
/// [`Error::Io`] if it cannot be read, otherwise as [`parse`].
pub fn read(path: &std::path::Path) -> Result<G2o, Error> {
    let text = std::fs::read_to_string(path)?;
    parse(&text)
}

/// Writes `g2o`'s graph (current vertex values) in g2o format.
///
/// Only the built-in SE2/SE3 vertices and edges are written; other vertex or edge
/// types are skipped and their number returned.
///
/// # Errors
///
/// [`Error::Io`] if writing fails.
pub fn write(g2o: &G2o, out: &mut dyn Write) -> Result<usize, Error> {
    let graph = &g2o.graph;
    let mut skipped = 0;
    for (i, &id) in g2o.ids.iter().enumerate() {
        let v = VertexId(i as u32);
        if let Some(p) = graph.vertex::<Se2>(v) {
            let t = p.translation;
            writeln!(out, "VERTEX_SE2 {id} {} {} {}", t.x, t.y, p.angle())?;
        } else if let Some(p) = graph.vertex::<Se3>(v) {
            let (t, q) = (p.translation, p.rotation.quaternion());
            writeln!(
                out,
                "VERTEX_SE3:QUAT {id} {} {} {} {} {} {} {}",
                t.x, t.y, t.z, q.i, q.j, q.k, q.w
            )?;
        } else {
            skipped += 1;
        }
    }
    for e in graph.edges() {
        let any: &dyn std::any::Any = e;
        let file_id = |v: VertexId| g2o.ids[v.index()];
        if let Some(e) = any.downcast_ref::<EdgeSe2>() {
            let (i, j) = (file_id(e.vertices_pair().0), file_id(e.vertices_pair().1));
            let z = e.measurement;
            write!(out, "EDGE_SE2 {i} {j} {} {} {}", z.translation.x, z.translation.y, z.angle())?;
            write_upper(out, e.information.as_slice(), 3)?;
        } else if let Some(e) = any.downcast_ref::<EdgeSe3>() {
            let (i, j) = (file_id(e.vertices_pair().0), file_id(e.vertices_pair().1));
            let (t, q) = (e.measurement.translation, e.measurement.rotation.quaternion());
            write!(
                out,
                "EDGE_SE3:QUAT {i} {j} {} {} {} {} {} {} {}",
                t.x, t.y, t.z, q.i, q.j, q.k, q.w
            )?;
            write_upper(out, e.information.as_slice(), 6)?;
        } else {
            skipped += 1;
        }
    }
    for (i, &id) in g2o.ids.iter().enumerate() {
        if graph.is_fixed(VertexId(i as u32)) {
            writeln!(out, "FIX {id}")?;
        }
    }
    Ok(skipped)
}

fn write_upper(out: &mut dyn Write, m: &[f64], n: usize) -> Result<(), Error> {
    for r in 0..n {
        for c in r..n {
            write!(out, " {}", m[r * n + c])?;
        }
    }
    writeln!(out)?;
    Ok(())
}

/// `I` integer ids then the numbers of a line with exactly `I + N`... fields:
/// `N` here is the count of numbers, including the information entries.
fn ids_and_numbers<const I: usize, const N: usize>(
    fields: &[&str],
    tag: &str,
) -> Result<([i64; I], Vec<f64>), String> {
    if fields.len() != I + N {
        return Err(format!("{tag} takes {} fields, found {}", I + N, fields.len()));
    }
    let mut ids = [0i64; I];
    for (k, f) in fields[..I].iter().enumerate() {
        ids[k] = f.parse().map_err(|_| format!("{tag}: bad vertex id {f:?}"))?;
    }
    let mut numbers = Vec::with_capacity(N);
    for f in &fields[I..] {
        let x: f64 = f.parse().map_err(|_| format!("{tag}: {f:?} is not a number"))?;
        if !x.is_finite() {
            return Err(format!("{tag}: {f:?} is not finite"));
        }
        numbers.push(x);
    }
    Ok((ids, numbers))
}

fn se3_from(v: &[f64]) -> Result<Se3, String> {
    let q = Quaternion::new(v[6], v[3], v[4], v[5]);
    let norm = q.norm();
    if norm.is_nan() || norm <= 1e-12 {
        return Err("quaternion has zero length".into());
    }
    Ok(Se3::from_parts(UnitQuaternion::from_quaternion(q), Vector3::new(v[0], v[1], v[2])))
}

fn upper_triangle<const D: usize>(v: &[f64]) -> nalgebra::SMatrix<f64, D, D> {
    let mut m = nalgebra::SMatrix::<f64, D, D>::zeros();
    let mut k = 0;
    for r in 0..D {
        for c in r..D {
            m[(r, c)] = v[k];
            m[(c, r)] = v[k];
            k += 1;
        }
    }
    m
}

macro_rules! psd {
    ($name:ident, $d:literal) => {
        /// Projects a symmetric matrix onto the PSD cone; returns whether it changed.
        fn $name(m: &mut nalgebra::SMatrix<f64, $d, $d>) -> bool {
            // Cheap exit: a diagonal matrix with a non-negative diagonal.
            let diagonal = (0..$d).all(|r| (0..$d).all(|c| r == c || m[(r, c)] == 0.0));
            if diagonal && (0..$d).all(|i| m[(i, i)] >= 0.0) {
                return false;
            }
            let eig = SymmetricEigen::new(*m);
            if eig.eigenvalues.iter().all(|&l| l >= 0.0) {
                return false;
            }
            let clamped = eig.eigenvalues.map(|l| l.max(0.0));
            *m = eig.eigenvectors
                * nalgebra::SMatrix::<f64, $d, $d>::from_diagonal(&clamped)
                * eig.eigenvectors.transpose();
            true
        }
    };
}
psd!(make_psd3, 3);
psd!(make_psd6, 6);
