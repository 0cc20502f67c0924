//! The [`Graph`]: vertices, edges, which vertices are fixed, and edge kernels.

use std::any::Any;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::edge::{Edge, Vertices};
use crate::error::Error;
use crate::kernel::Kernel;
use crate::vertex::{DynVertex, Vertex};

/// The handle of a vertex in a [`Graph`]: its index in insertion order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VertexId(pub(crate) u32);

impl VertexId {
    /// The handle of the `index`-th vertex added to a graph.
    pub fn from_index(index: usize) -> Self {
        Self(u32::try_from(index).unwrap_or(u32::MAX))
    }

    /// The vertex's index in insertion order.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The handle of an edge in a [`Graph`]: its index in insertion order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct EdgeId(pub(crate) u32);

impl EdgeId {
    /// The handle of the `index`-th edge added to a graph.
    pub fn from_index(index: usize) -> Self {
        Self(u32::try_from(index).unwrap_or(u32::MAX))
    }

    /// The edge's index in insertion order.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A factor graph: heterogeneous vertices joined by edges.
///
/// # Invariants
///
/// Every edge names vertices that exist in the graph ([`Graph::add_edge`] checks),
/// and its information has the size of its dimension.
#[derive(Debug)]
pub struct Graph {
    id: u64,
    structure_version: u64,
    pub(crate) values: Vec<Box<dyn DynVertex>>,
    pub(crate) fixed: Vec<bool>,
    pub(crate) edges: Vec<Box<dyn Edge>>,
    pub(crate) kernels: Vec<Option<Kernel>>,
}

impl Default for Graph {
    fn default() -> Self {
        Self::new()
    }
}

static NEXT_GRAPH_ID: AtomicU64 = AtomicU64::new(1);

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self {
            id: NEXT_GRAPH_ID.fetch_add(1, Ordering::Relaxed),
            structure_version: 0,
            values: Vec::new(),
            fixed: Vec::new(),
            edges: Vec::new(),
            kernels: Vec::new(),
        }
    }

    /// Adds a free vertex and returns its handle.
    pub fn add_vertex<V: Vertex>(&mut self, value: V) -> VertexId {
        let id = VertexId(u32::try_from(self.values.len()).unwrap_or(u32::MAX));
        self.values.push(Box::new(value));
        self.fixed.push(false);
        self.structure_version += 1;
        id
    }

    /// Adds an edge and returns its handle.
    ///
    /// # Errors
    ///
    /// [`Error::MissingVertex`] if the edge names a vertex not in the graph,
    /// [`Error::InformationSize`] if its information does not fit its dimension,
    /// [`Error::EdgeWithoutVertices`] if it names none.
    pub fn add_edge<E: Edge>(&mut self, edge: E) -> Result<EdgeId, Error> {
        let index = self.edges.len();
        if edge.vertices().is_empty() {
            return Err(Error::EdgeWithoutVertices { edge: index });
        }
        for v in edge.vertices() {
            if v.index() >= self.values.len() {
                return Err(Error::MissingVertex { edge: index, vertex: v.index() });
            }
        }
        if let Some((got, expected)) = edge.information().expected_len(edge.dim())
            && got != expected
        {
            return Err(Error::InformationSize { edge: index, got, expected });
        }
        self.edges.push(Box::new(edge));
        self.kernels.push(None);
        self.structure_version += 1;
        Ok(EdgeId(u32::try_from(index).unwrap_or(u32::MAX)))
    }

    /// Fixes a vertex (the optimizer will not move it) or frees it again.
    ///
    /// # Panics
    ///
    /// If `id` is not a vertex of this graph.
    #[track_caller]
    pub fn set_fixed(&mut self, id: VertexId, fixed: bool) {
        if self.fixed[id.index()] != fixed {
            self.fixed[id.index()] = fixed;
            self.structure_version += 1;
        }
    }

    /// Whether a vertex is fixed.
    pub fn is_fixed(&self, id: VertexId) -> bool {
        self.fixed.get(id.index()).copied().unwrap_or(false)
    }

    /// Sets or clears the robust kernel of an edge.
    ///
    /// # Panics
    ///
    /// If `id` is not an edge of this graph.
    #[track_caller]
    pub fn set_kernel(&mut self, id: EdgeId, kernel: Option<Kernel>) {
        self.kernels[id.index()] = kernel;
    }

    /// The robust kernel of an edge.
    pub fn kernel(&self, id: EdgeId) -> Option<&Kernel> {
        self.kernels.get(id.index()).and_then(Option::as_ref)
    }

    /// The number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.values.len()
    }

    /// The number of edges.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// The value of a vertex, if it exists and is a `V`.
    pub fn vertex<V: Vertex>(&self, id: VertexId) -> Option<&V> {
        let any: &dyn Any = &**self.values.get(id.index())?;
        any.downcast_ref()
    }

    /// The value of a vertex for modification, if it exists and is a `V`.
    pub fn vertex_mut<V: Vertex>(&mut self, id: VertexId) -> Option<&mut V> {
        let any: &mut dyn Any = &mut **self.values.get_mut(id.index())?;
        any.downcast_mut()
    }

    /// An edge, if it exists and is an `E`.
    pub fn edge<E: Edge>(&self, id: EdgeId) -> Option<&E> {
        let any: &dyn Any = &**self.edges.get(id.index())?;
        any.downcast_ref()
    }

    /// An edge for modification (e.g. a new measurement), if it exists and is an `E`.
    ///
    /// The edge must keep its dimension and its vertices: an optimizer
    /// [`crate::Workspace`] caches the graph's structure.
    pub fn edge_mut<E: Edge>(&mut self, id: EdgeId) -> Option<&mut E> {
        let any: &mut dyn Any = &mut **self.edges.get_mut(id.index())?;
        any.downcast_mut()
    }

    /// All edges, in insertion order.
    pub fn edges(&self) -> impl ExactSizeIterator<Item = &dyn Edge> {
        self.edges.iter().map(|e| &**e)
    }

    /// The vertices as an edge sees them.
    pub fn vertices(&self) -> Vertices<'_> {
        Vertices::new(&self.values)
    }

    /// The tangent dimension of a vertex.
    pub fn vertex_dim(&self, id: VertexId) -> Option<usize> {
        self.values.get(id.index()).map(|v| v.dim())
    }

    /// `chi2 = sum_edges e^T Omega e` at the current values, without robust kernels
    /// (g2o's `chi2()`).
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] if an edge's residual is NaN or infinite.
    pub fn chi2(&self) -> Result<f64, Error> {
        let mut total = 0.0;
        let mut r = Vec::new();
        let mut w = Vec::new();
        let vertices = self.vertices();
        for (i, e) in self.edges.iter().enumerate() {
            r.clear();
            r.resize(e.dim(), 0.0);
            w.clear();
            w.resize(e.dim(), 0.0);
            e.residual(&vertices, &mut r);
            e.information().apply(&r, &mut w);
            let s: f64 = r.iter().zip(&w).map(|(a, b)| a * b).sum();
            if !s.is_finite() {
                return Err(Error::NonFinite {
                    edge: i,
                    iteration: 0,
                    what: crate::error::NonFiniteKind::Residual,
                });
            }
            total += s;
        }
        Ok(total)
    }

    pub(crate) fn identity(&self) -> (u64, u64) {
        (self.id, self.structure_version)
    }
}
