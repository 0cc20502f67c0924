//! The pose of a camera in the world.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use crate::error::Error;

/// The rigid map from a world frame to a camera frame, in the Human3.6M
/// convention: `X_cam = R (X_world - C)`, `R` world-to-camera and `C` the
/// camera centre in the world. Lengths are in whatever unit `C` is given in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraFromWorld {
    rotation: Rotation3<f64>,
    center_in_world: Point3<f64>,
}

impl CameraFromWorld {
    /// From the world-to-camera rotation matrix and the camera centre.
    ///
    /// # Errors
    ///
    /// [`Error::NotARotation`] if `|R R^T - I| > 1e-6` or `det R < 0`,
    /// [`Error::NonFinite`] for a NaN or infinite entry.
    pub fn new(rotation: Matrix3<f64>, center_in_world: Point3<f64>) -> Result<Self, Error> {
        if rotation.iter().chain(center_in_world.coords.iter()).any(|v| !v.is_finite()) {
            return Err(Error::NonFinite("camera extrinsics"));
        }
        let err = (rotation * rotation.transpose() - Matrix3::identity()).norm();
        if err > 1e-6 || rotation.determinant() < 0.0 {
            return Err(Error::NotARotation(err));
        }
        Ok(Self { rotation: Rotation3::from_matrix_unchecked(rotation), center_in_world })
    }

    /// The identity: the world frame is the camera frame.
    pub fn identity() -> Self {
        Self { rotation: Rotation3::identity(), center_in_world: Point3::origin() }
    }

    /// `R`, world to camera.
    pub fn rotation(&self) -> &Rotation3<f64> {
        &self.rotation
    }

    /// `C`, the camera centre in the world.
    pub fn center_in_world(&self) -> Point3<f64> {
        self.center_in_world
    }

    /// `t = -R C`, so that `X_cam = R X_world + t`.
    pub fn translation(&self) -> Vector3<f64> {
        -(self.rotation * self.center_in_world.coords)
    }

    /// A world point in the camera frame.
    pub fn transform_point(&self, point_in_world: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation * (point_in_world - self.center_in_world))
    }

    /// A camera-frame point in the world frame.
    pub fn inverse_transform_point(&self, point_in_camera: &Point3<f64>) -> Point3<f64> {
        self.center_in_world + self.rotation.inverse() * point_in_camera.coords
    }
}
