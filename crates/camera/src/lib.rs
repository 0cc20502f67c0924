//! Pinhole camera geometry with lens distortion: projection, back-projection,
//! and the depth-direction "dual point" of the pose constraints.
//!
//! A [`Camera`] is checked [`Intrinsics`] plus a [`Distortion`] model (none,
//! the Human3.6M/VideoPose3D model, or OpenCV's Brown–Conrady); it maps points of
//! the camera frame (x right, y down, z forward) to pixels with the analytic
//! Jacobian ([`Camera::project_with_jacobian`]) and pixels back to rays and to
//! points at a given depth (paper Eq. 5). [`dual_point`] is paper Eq. 13.
//! [`CameraFromWorld`] is the Human3.6M extrinsics convention
//! `X_cam = R (X_world - C)`. [`Intrinsics::from_fov`] with
//! [`DEFAULT_HORIZONTAL_FOV_DEG`] is the default for users without calibration.
//!
//! This crate knows nothing of skeletons, optimization or file formats.
//!
//! # Examples
//!
//! ```
//! use camera::{Camera, Distortion, Intrinsics, dual_point};
//! use nalgebra::{Point2, Point3};
//!
//! let intrinsics = Intrinsics::new(1145.0, 1144.0, 512.5, 515.5, 1000, 1002)?;
//! let distortion = Distortion::H36m { radial: [-0.207, 0.248, -0.003], tangential: [-0.001, -0.0014] };
//! let camera = Camera::new(intrinsics, distortion)?;
//! let elbow = Point3::new(0.3, 0.1, 4.0);
//! let shoulder = Point3::new(0.2, -0.15, 4.1);
//! let pixel = camera.project(&elbow).ok_or("behind the camera")?;
//! // The elbow flipped in depth about the shoulder: same pixel, same bone length.
//! let flipped = dual_point(&elbow, &shoulder).ok_or("no dual point")?;
//! let again = camera.project(&flipped).ok_or("behind the camera")?;
//! assert!((pixel - again).norm() < 1e-9);
//! assert!(((flipped - shoulder).norm() - (elbow - shoulder).norm()).abs() < 1e-12);
//! # let _ = Point2::<f64>::origin();
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(clippy::print_stdout, clippy::print_stderr, clippy::unwrap_used)]

pub use crate::camera::{Camera, Intersections, Ray, dual_point};
pub use crate::distortion::{Distortion, UNDISTORT_TOLERANCE};
pub use crate::error::Error;
pub use crate::extrinsics::CameraFromWorld;
pub use crate::intrinsics::{DEFAULT_HORIZONTAL_FOV_DEG, Intrinsics};

mod camera;
mod distortion;
mod error;
mod extrinsics;
mod intrinsics;
