//! The [`Edge`] trait: a residual over one, two or N vertices, and what edges see.

use std::any::Any;

use crate::graph::VertexId;
use crate::vertex::{DynVertex, Vertex};

/// A term of the objective: a residual `e(x_1, ..., x_n)` of fixed dimension
/// [`Edge::dim`] over the vertices [`Edge::vertices`], weighted by
/// [`Edge::information`] `Omega`.
///
/// The optimizer minimizes `sum_edges rho(e^T Omega e)`, where `rho` is the
/// edge's robust kernel (see [`crate::Kernel`]; by default `rho(s) = s`).
///
/// Jacobians are taken with respect to each vertex's tangent space at the
/// current value, i.e. `d e(x_k oplus delta) / d delta` at `delta = 0`.
/// An edge either writes them analytically in [`Edge::jacobians`] and returns
/// [`Derivatives::Analytic`], or opts into central differences by returning
/// [`Derivatives::Numeric`] without writing anything.
/// Use [`crate::testing::check_jacobians`] to test analytic Jacobians.
///
/// # Examples
///
/// A unary edge pulling an `R^1` vertex towards a target:
///
/// ```
/// use graphopt::{Derivatives, Edge, Jacobians, VertexId, Vertices};
/// use nalgebra::Vector1;
///
/// #[derive(Debug)]
/// struct Target {
///     vertex: [VertexId; 1],
///     target: f64,
/// }
///
/// impl Edge for Target {
///     fn dim(&self) -> usize {
///         1
///     }
///     fn vertices(&self) -> &[VertexId] {
///         &self.vertex
///     }
///     fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
///         out[0] = v.get::<Vector1<f64>>(self.vertex[0]).x - self.target;
///     }
///     fn jacobians(&self, _v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
///         jac.vertex_mut(0)[0] = 1.0;
///         Derivatives::Analytic
///     }
/// }
/// ```
pub trait Edge: Any + Send + Sync + std::fmt::Debug {
    /// The residual dimension. Must not change over the edge's life.
    fn dim(&self) -> usize;

    /// The vertices the residual depends on, in the order its Jacobian blocks use.
    /// Must not change once the edge is in a graph.
    fn vertices(&self) -> &[VertexId];

    /// Writes the residual (`out.len() == self.dim()`).
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]);

    /// Writes the Jacobian block of every vertex into `jac` and returns
    /// [`Derivatives::Analytic`], or returns [`Derivatives::Numeric`] to have the
    /// optimizer use central differences instead.
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives;

    /// Writes the residual and the Jacobians together, as [`Edge::residual`]
    /// and [`Edge::jacobians`] would: the optimizer's linearization calls this,
    /// so that an edge whose two share work (a projection and its derivative)
    /// can do it once. The residual must be the one [`Edge::residual`] writes,
    /// to the bit: the optimizer evaluates trial steps with that alone.
    /// Default: the two calls.
    fn residual_and_jacobians(
        &self,
        v: &Vertices<'_>,
        out: &mut [f64],
        jac: &mut Jacobians<'_>,
    ) -> Derivatives {
        self.residual(v, out);
        self.jacobians(v, jac)
    }

    /// The information matrix `Omega` (symmetric positive semi-definite).
    /// Default: the identity.
    fn information(&self) -> Information<'_> {
        Information::Identity
    }

    /// Whether [`Edge::second_order`] may provide a block. The optimizer asks
    /// once, when it analyzes the graph, and asks `second_order` only of the
    /// edges that answer `true`. Must not change over the edge's life.
    /// Default: `false`.
    fn provides_second_order(&self) -> bool {
        false
    }

    /// Newton's second-order term of the Hessian for the vertex pair `(k, l)`
    /// (indices into [`Edge::vertices`]), the part Gauss–Newton drops:
    /// `sum_i w_i d^2 e_i / (d x_k d x_l)`, with `w = Omega e` the weighted
    /// residual, in the vertices' tangent spaces. It is asked once per pair of
    /// the edge's free vertices (and for each free vertex with itself), in
    /// the order the Hessian stores the pair, so `k > l` happens.
    ///
    /// Return `false` (the default) to keep the Gauss–Newton `J^T Omega J`
    /// here.
    /// Otherwise write the whole `dim(x_k) x dim(x_l)` block, column-major,
    /// into `out` and return `true`; the optimizer adds it, times the robust
    /// kernel's weight, to the Hessian. The term does not change the cost or
    /// its minimum, only the steps towards it.
    ///
    /// Worth providing where a residual is stiff and curved, and nonzero at
    /// the solution: a penalty that holds a distance against other terms is
    /// the case. There the dropped term is the penalty's force times the
    /// curvature of its level set, and without it Gauss–Newton sees no
    /// stiffness across the constraint, overshoots, and LM rejects steps until
    /// the damping makes up for it. The whole Hessian must stay positive
    /// semi-definite for LM's steps to be descent directions, so keep only
    /// the part of the term that is (for example, a stretched distance's and
    /// not a compressed one's).
    fn second_order(
        &self,
        v: &Vertices<'_>,
        weighted_residual: &[f64],
        k: usize,
        l: usize,
        out: &mut [f64],
    ) -> bool {
        let _ = (v, weighted_residual, k, l, out);
        false
    }
}

/// How an edge's Jacobians were provided.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Derivatives {
    /// [`Edge::jacobians`] wrote every block.
    Analytic,
    /// The edge asks for central differences.
    Numeric,
}

/// An information matrix `Omega`, by its structure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Information<'a> {
    /// `Omega = I`.
    Identity,
    /// `Omega = w I`.
    Scalar(f64),
    /// `Omega = diag(d)`, `d.len() == dim`.
    Diagonal(&'a [f64]),
    /// A full symmetric `dim x dim` matrix, row-major (equal to column-major).
    Full(&'a [f64]),
}

impl Information<'_> {
    /// `out = Omega * x` for a vector `x` of the edge dimension.
    #[inline]
    pub(crate) fn apply(&self, x: &[f64], out: &mut [f64]) {
        match *self {
            Information::Identity => out.copy_from_slice(x),
            Information::Scalar(w) => {
                for (o, x) in out.iter_mut().zip(x) {
                    *o = w * x;
                }
            }
            Information::Diagonal(d) => {
                for ((o, x), d) in out.iter_mut().zip(x).zip(d) {
                    *o = d * x;
                }
            }
            Information::Full(m) => {
                let n = x.len();
                for (r, o) in out.iter_mut().enumerate() {
                    let row = &m[r * n..(r + 1) * n];
                    *o = row.iter().zip(x).map(|(a, b)| a * b).sum();
                }
            }
        }
    }

    /// The number of entries the variant expects for an edge of dimension `dim`.
    pub(crate) fn expected_len(&self, dim: usize) -> Option<(usize, usize)> {
        match self {
            Information::Identity | Information::Scalar(_) => None,
            Information::Diagonal(d) => Some((d.len(), dim)),
            Information::Full(m) => Some((m.len(), dim * dim)),
        }
    }
}

/// Read access to the vertices of a graph, as an edge sees them.
#[derive(Clone, Copy, Debug)]
pub struct Vertices<'a> {
    pub(crate) values: &'a [Box<dyn DynVertex>],
    /// One vertex replaced by another value (numeric differentiation).
    pub(crate) replaced: Option<(usize, &'a dyn DynVertex)>,
}

impl<'a> Vertices<'a> {
    pub(crate) fn new(values: &'a [Box<dyn DynVertex>]) -> Self {
        Self { values, replaced: None }
    }

    /// The value of vertex `id`.
    ///
    /// # Panics
    ///
    /// If `id` is not a vertex of the graph or the vertex is not a `V`: both are
    /// bugs of the edge, not data errors.
    #[track_caller]
    #[inline]
    pub fn get<V: Vertex>(&self, id: VertexId) -> &'a V {
        let value: &'a dyn DynVertex = match self.replaced {
            Some((i, v)) if i == id.index() => v,
            _ => &*self.values[id.index()],
        };
        let any: &'a dyn Any = value;
        match any.downcast_ref::<V>() {
            Some(v) => v,
            None => panic!(
                "vertex {} is a {}, not a {}",
                id.index(),
                value.type_name(),
                std::any::type_name::<V>()
            ),
        }
    }
}

/// The Jacobian blocks of one edge: for its `k`-th vertex, a `dim x DIM_k`
/// row-major block, `block[r * DIM_k + c] = d e_r / d delta_c`.
#[derive(Debug)]
pub struct Jacobians<'a> {
    pub(crate) data: &'a mut [f64],
    /// Start of each vertex's block in `data`, plus the end.
    pub(crate) offsets: &'a [usize],
    /// Tangent dimension of each vertex.
    pub(crate) dims: &'a [usize],
    pub(crate) rows: usize,
}

impl Jacobians<'_> {
    /// The residual dimension (rows of every block).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The number of columns of the `k`-th vertex's block.
    pub fn cols(&self, k: usize) -> usize {
        self.dims[k]
    }

    /// The `k`-th vertex's block, row-major, zeroed before [`Edge::jacobians`] runs.
    pub fn vertex_mut(&mut self, k: usize) -> &mut [f64] {
        &mut self.data[self.offsets[k]..self.offsets[k + 1]]
    }

    /// Copies a nalgebra matrix into the `k`-th vertex's block.
    ///
    /// # Panics
    ///
    /// If the matrix shape is not `rows x cols(k)`.
    #[track_caller]
    pub fn set<const R: usize, const C: usize>(
        &mut self,
        k: usize,
        block: &nalgebra::SMatrix<f64, R, C>,
    ) {
        assert!(R == self.rows && C == self.cols(k), "jacobian block has the wrong shape");
        let out = self.vertex_mut(k);
        for r in 0..R {
            for c in 0..C {
                out[r * C + c] = block[(r, c)];
            }
        }
    }
}
