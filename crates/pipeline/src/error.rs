//! The crate's error type.

/// What can go wrong setting up or configuring a lifter.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is out of its range.
    #[error("parameter {name}: {message}")]
    BadParameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong.
        message: String,
    },
    /// Bone proportions could not be recovered (no frame shows the spine and a bone).
    #[error("cannot recover bone proportions: {0}")]
    Proportions(String),
    /// The parameters could not be read or written as RON.
    #[error("parameters: {0}")]
    Ron(String),
    /// The optimizer failed.
    #[error(transparent)]
    Optimizer(#[from] graphopt::Error),
}
