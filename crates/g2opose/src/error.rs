//! The program's error: one line, naming the file and what is wrong.

use std::path::{Path, PathBuf};

/// Everything that ends the program with a non-zero exit code.
#[derive(Debug, thiserror::Error)]
pub(crate) enum Error {
    /// An input file is unreadable or malformed.
    #[error("{}: {message}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong, one line.
        message: String,
    },
    /// An output could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The command line asks for something impossible.
    #[error("{0}")]
    Usage(String),
    /// An input or camera file could not be read (the `formats` crate).
    #[error(transparent)]
    Formats(#[from] formats::Error),
    /// The lifter rejected its set-up (parameters, lengths) or failed.
    #[error("lifting: {0}")]
    Pipeline(#[from] pipeline::Error),
}

impl Error {
    /// An input error for `path`.
    pub(crate) fn input(path: &Path, message: impl Into<String>) -> Self {
        let message: String = message.into();
        // One line, whatever the message quotes.
        let message = message.replace(['\n', '\r'], " ");
        Self::Input { path: path.to_path_buf(), message }
    }
}
