//! The crate's error type.

use nalgebra::Point2;

/// What is wrong with camera parameters or a geometric request.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A focal length is zero, negative or not finite.
    #[error("focal length must be positive, got {0}")]
    NonPositiveFocal(f64),
    /// A parameter is NaN or infinite.
    #[error("{0} is not finite")]
    NonFinite(&'static str),
    /// The image has no pixels.
    #[error("image size must be positive, got {width}x{height}")]
    EmptyImage {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// A field of view outside `(0, 180)` degrees.
    #[error("field of view must be between 0 and 180 degrees, got {0}")]
    BadFieldOfView(f64),
    /// A matrix that should be a rotation is not orthonormal with determinant 1.
    #[error("the camera rotation is not a rotation matrix (|R R^T - I| = {0:.2e})")]
    NotARotation(f64),
    /// Undistortion did not converge (the pixel is outside the region where the
    /// distortion model can be inverted).
    #[error("cannot undistort pixel ({}, {}): outside the invertible region of the lens model", .0.x, .0.y)]
    Undistortion(Point2<f64>),
}
