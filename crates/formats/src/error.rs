//! The crate's error: one line, naming the file and what is wrong.

use std::path::{Path, PathBuf};

/// What went wrong reading an input or camera file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input file is unreadable or malformed.
    #[error("{}: {message}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong, one line.
        message: String,
    },
    /// A default camera cannot be made for the image size given.
    #[error("--image-size: {0}")]
    ImageSize(String),
}

impl Error {
    /// An input error for `path`.
    pub fn input(path: &Path, message: impl Into<String>) -> Self {
        let message: String = message.into();
        // One line, whatever the message quotes.
        let message = message.replace(['\n', '\r'], " ");
        Self::Input { path: path.to_path_buf(), message }
    }
}
