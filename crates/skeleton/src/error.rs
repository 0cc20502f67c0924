//! The crate's error type.

/// What is wrong with keypoint input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The input has the wrong number of keypoints for its layout.
    #[error("{layout} has {expected} keypoints, got {got}")]
    WrongCount {
        /// The layout's name.
        layout: &'static str,
        /// Its keypoint count.
        expected: usize,
        /// The count given.
        got: usize,
    },
    /// A coordinate or confidence is NaN or infinite.
    #[error("keypoint {index} has a non-finite coordinate or confidence")]
    NonFinite {
        /// Index of the keypoint in the input layout.
        index: usize,
    },
    /// A confidence is negative.
    #[error("keypoint {index} has confidence {confidence}, which is negative")]
    BadConfidence {
        /// Index of the keypoint in the input layout.
        index: usize,
        /// The value given.
        confidence: f64,
    },
    /// The spine length, the reference of the proportions, is zero or not finite.
    #[error("the spine length is {0}, so proportions are undefined")]
    DegenerateSpine(f64),
}
