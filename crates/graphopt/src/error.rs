//! The crate's error type.

/// What went wrong building or optimizing a graph, or reading a g2o file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The graph has no vertex.
    #[error("the graph has no vertices")]
    EmptyGraph,
    /// An edge names a vertex that is not in the graph.
    #[error("edge {edge} names vertex {vertex}, which is not in the graph")]
    MissingVertex {
        /// Index of the edge.
        edge: usize,
        /// The missing vertex index.
        vertex: usize,
    },
    /// An edge names no vertex.
    #[error("edge {edge} names no vertex")]
    EdgeWithoutVertices {
        /// Index of the edge.
        edge: usize,
    },
    /// An edge's information has the wrong number of entries.
    #[error("edge {edge} has an information of {got} entries, expected {expected}")]
    InformationSize {
        /// Index of the edge.
        edge: usize,
        /// Entries given.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
    /// A residual or Jacobian evaluated to NaN or infinity at an accepted state.
    #[error("edge {edge} has a non-finite {what} at iteration {iteration}")]
    NonFinite {
        /// Index of the edge.
        edge: usize,
        /// The iteration (0 = the initial state).
        iteration: usize,
        /// Residual or Jacobian.
        what: NonFiniteKind,
    },
    /// The linear solver could not be set up for the graph's structure (faer's
    /// ordering or symbolic factorization failed, e.g. out of memory).
    #[error("linear solver set-up failed: {0}")]
    LinearSolver(String),
    /// A line of a g2o file could not be read.
    #[error("line {line}: {message}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// Which quantity of an edge was not finite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NonFiniteKind {
    /// The residual vector.
    Residual,
    /// A Jacobian block.
    Jacobian,
}

impl std::fmt::Display for NonFiniteKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            NonFiniteKind::Residual => "residual",
            NonFiniteKind::Jacobian => "jacobian",
        })
    }
}
