//! Sparse nonlinear least squares on manifolds, in the style of g2o.
//!
//! A [`Graph`] holds *vertices* (variables on a manifold, [`Vertex`]) and *edges*
//! (residuals over one, two or N vertices, [`Edge`]). [`optimize`] minimizes
//!
//! ```text
//! F(x) = sum_edges rho(e_k(x)^T Omega_k e_k(x))
//! ```
//!
//! by Levenberg–Marquardt or Gauss–Newton, with robust kernels `rho`
//! ([`Kernel`]). The normal equations are built block by block from the graph and
//! solved by a dense Cholesky for small problems and faer's sparse supernodal
//! Cholesky, with a block AMD ordering and a symbolic factorization computed once,
//! for large ones ([`LinearSolver`]). A [`Workspace`] keeps that analysis between
//! calls so that re-optimizing the same graph (one frame after another) allocates
//! nothing.
//!
//! Built in: R^N vertices (`nalgebra::SVector<f64, N>`), [`Se2`] and [`Se3`]
//! vertices with proper exp/log, SE(2)/SE(3) between-edges and priors with g2o's
//! own error definitions ([`edges`]), and the g2o text format ([`g2o`]).
//! [`testing::check_jacobians`] checks any edge's analytic Jacobians.
//!
//! This crate knows nothing of skeletons, cameras or images. It is not a
//! general sparse linear algebra library (that is faer) and has no
//! automatic differentiation: edges give analytic Jacobians or opt into central
//! differences.
//!
//! # Examples
//!
//! A noisy square of four 2D poses, closed by a loop edge:
//!
//! ```
//! use graphopt::{Graph, Params, Se2, edges::EdgeSe2, optimize};
//! use nalgebra::Matrix3;
//!
//! let mut graph = Graph::new();
//! let guesses = [(0.0, 0.0, 0.0), (1.1, 0.1, 1.5), (0.9, 1.2, 3.0), (-0.1, 0.9, -1.6)];
//! let ids: Vec<_> = guesses.iter().map(|&(x, y, t)| graph.add_vertex(Se2::new(x, y, t))).collect();
//! graph.set_fixed(ids[0], true);
//! let step = Se2::new(1.0, 0.0, std::f64::consts::FRAC_PI_2);
//! for k in 0..4 {
//!     graph.add_edge(EdgeSe2::new(ids[k], ids[(k + 1) % 4], step, Matrix3::identity()))?;
//! }
//! let report = optimize(&mut graph, &Params::default())?;
//! assert!(report.final_chi2 < 1e-10);
//! let p = graph.vertex::<Se2>(ids[2]).ok_or("missing vertex")?;
//! assert!((p.translation.x - 1.0).abs() < 1e-6 && (p.translation.y - 1.0).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(clippy::print_stdout, clippy::print_stderr, clippy::unwrap_used)]

pub use crate::edge::{Derivatives, Edge, Information, Jacobians, Vertices};
pub use crate::error::{Error, NonFiniteKind};
pub use crate::graph::{EdgeId, Graph, VertexId};
pub use crate::kernel::Kernel;
pub use crate::linear::{DENSE_MAX_DIM, LinearSolver, LinearSolverKind};
pub use crate::optimize::{Algorithm, Params, Report, Termination, Workspace, optimize};
pub use crate::se2::Se2;
pub use crate::se3::Se3;
pub use crate::vertex::Vertex;

pub mod edges;
pub mod g2o;
pub mod init;
pub mod math;
pub mod testing;

mod edge;
mod error;
mod graph;
mod kernel;
mod linear;
mod optimize;
mod se2;
mod se3;
mod vertex;

#[cfg(test)]
mod tests;
