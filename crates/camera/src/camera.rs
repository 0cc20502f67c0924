//! A calibrated camera: projection with its Jacobian, back-projection, and the
//! depth-direction geometry the pose constraints use.

use nalgebra::{Matrix2x3, Point2, Point3, Unit, Vector3};

use crate::distortion::Distortion;
use crate::error::Error;
use crate::intrinsics::Intrinsics;

/// Intrinsics and lens distortion of one camera. Points are in the camera frame
/// (x right, y down, z forward, the centre at the origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    intrinsics: Intrinsics,
    distortion: Distortion,
    /// [`Distortion::monotonic_radius`], computed once.
    valid_radius: f64,
}

impl Camera {
    /// A camera from checked intrinsics and a distortion model.
    ///
    /// # Errors
    ///
    /// [`Error::NonFinite`] if a distortion coefficient is NaN or infinite.
    pub fn new(intrinsics: Intrinsics, distortion: Distortion) -> Result<Self, Error> {
        if !distortion.is_finite() {
            return Err(Error::NonFinite("distortion coefficient"));
        }
        Ok(Self { intrinsics, distortion, valid_radius: distortion.monotonic_radius() })
    }

    /// An ideal pinhole camera.
    pub fn pinhole(intrinsics: Intrinsics) -> Self {
        Self { intrinsics, distortion: Distortion::None, valid_radius: f64::INFINITY }
    }

    /// The intrinsics.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// The distortion model.
    pub fn distortion(&self) -> &Distortion {
        &self.distortion
    }

    /// The same camera without distortion (for undistorted pixels).
    pub fn without_distortion(&self) -> Camera {
        Camera::pinhole(self.intrinsics)
    }

    /// The pixel of a point in the camera frame, or `None` if the point is not in
    /// front of the camera (`z <= 0`).
    ///
    /// The pixel of [`Camera::project_with_jacobian`], to the bit, without
    /// the Jacobian's arithmetic.
    pub fn project(&self, point_in_camera: &Point3<f64>) -> Option<Point2<f64>> {
        let p = point_in_camera;
        if p.z.is_nan() || p.z <= 0.0 {
            return None;
        }
        let iz = 1.0 / p.z;
        let normalized = Point2::new(p.x * iz, p.y * iz);
        Some(self.intrinsics.to_pixel(&self.distortion.distort(&normalized)))
    }

    /// The pixel and its Jacobian `d pixel / d point` (2x3), or `None` for
    /// `z <= 0`.
    pub fn project_with_jacobian(
        &self,
        point_in_camera: &Point3<f64>,
    ) -> Option<(Point2<f64>, Matrix2x3<f64>)> {
        let p = point_in_camera;
        if p.z.is_nan() || p.z <= 0.0 {
            return None;
        }
        let iz = 1.0 / p.z;
        let normalized = Point2::new(p.x * iz, p.y * iz);
        // d normalized / d point.
        let dn = Matrix2x3::new(iz, 0.0, -p.x * iz * iz, 0.0, iz, -p.y * iz * iz);
        let (distorted, jd) = self.distortion.distort_with_jacobian(&normalized);
        let f = self.intrinsics.focal();
        let pixel = self.intrinsics.to_pixel(&distorted);
        let mut j = jd * dn;
        j.row_mut(0).scale_mut(f.x);
        j.row_mut(1).scale_mut(f.y);
        Some((pixel, j))
    }

    /// The ideal (undistorted) normalized image point of a pixel: `(X/Z, Y/Z)` of
    /// every point that projects to it.
    ///
    /// # Errors
    ///
    /// [`Error::Undistortion`] if the lens model cannot be inverted there, or the
    /// solution lies beyond the radius where the model is monotonic.
    pub fn normalized(&self, pixel: &Point2<f64>) -> Result<Point2<f64>, Error> {
        let n = self.distortion.undistort(&self.intrinsics.to_normalized(pixel))?;
        if n.coords.norm() > self.valid_radius {
            return Err(Error::Undistortion(*pixel));
        }
        Ok(n)
    }

    /// The radius on the normalized plane within which pixels can be undistorted
    /// ([`Distortion::monotonic_radius`]).
    pub fn valid_radius(&self) -> f64 {
        self.valid_radius
    }

    /// The pixel an ideal pinhole camera with the same intrinsics would see:
    /// removes the lens distortion from a pixel.
    ///
    /// # Errors
    ///
    /// As [`Camera::normalized`].
    pub fn undistort_pixel(&self, pixel: &Point2<f64>) -> Result<Point2<f64>, Error> {
        Ok(self.intrinsics.to_pixel(&self.normalized(pixel)?))
    }

    /// The ray of points that project to `pixel`.
    ///
    /// # Errors
    ///
    /// As [`Camera::normalized`].
    pub fn back_project(&self, pixel: &Point2<f64>) -> Result<Ray, Error> {
        let n = self.normalized(pixel)?;
        Ok(Ray { direction: Unit::new_normalize(Vector3::new(n.x, n.y, 1.0)) })
    }

    /// The point that projects to `pixel` at depth `z = depth` (paper Eq. 5:
    /// `d K^-1 [u v 1]^T`, with the distortion removed first).
    ///
    /// # Errors
    ///
    /// As [`Camera::normalized`].
    pub fn point_at_depth(&self, pixel: &Point2<f64>, depth: f64) -> Result<Point3<f64>, Error> {
        let n = self.normalized(pixel)?;
        Ok(Point3::new(n.x * depth, n.y * depth, depth))
    }
}

/// A ray from the camera centre: the points `t * direction`, `t > 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Unit direction, `z > 0`.
    pub direction: Unit<Vector3<f64>>,
}

impl Ray {
    /// The ray through a point (which must not be the camera centre).
    pub fn through(point_in_camera: &Point3<f64>) -> Option<Ray> {
        Unit::try_new(point_in_camera.coords, 1e-15).map(|direction| Ray { direction })
    }

    /// The point at distance `t` from the camera centre.
    pub fn at(&self, t: f64) -> Point3<f64> {
        Point3::from(self.direction.into_inner() * t)
    }

    /// The distance from `point` to the ray's line: the shortest bone from
    /// `point` that can end on the ray (`|p - (u.p) u|`).
    pub fn distance_to(&self, point: &Point3<f64>) -> f64 {
        let p = point.coords;
        (p - self.direction.into_inner() * p.dot(&self.direction)).norm()
    }

    /// Where the ray meets the sphere of `radius` around `center`: the distances
    /// `t` along the ray of its intersections in front of the camera, nearest
    /// first. `t = u.c +- sqrt((u.c)^2 - |c|^2 + radius^2)`.
    pub fn sphere_intersections(&self, center: &Point3<f64>, radius: f64) -> Intersections {
        let b = self.direction.dot(&center.coords);
        let disc = b * b - center.coords.norm_squared() + radius * radius;
        if disc.is_nan() || disc < 0.0 {
            return Intersections::None;
        }
        let root = disc.sqrt();
        let (near, far) = (b - root, b + root);
        match (near > 0.0, far > 0.0) {
            (true, true) if root > 0.0 => Intersections::Two(near, far),
            (true, true) => Intersections::One(near),
            (false, true) => Intersections::One(far),
            _ => Intersections::None,
        }
    }
}

/// The intersections of a ray with a sphere, in front of the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Intersections {
    /// The ray misses the sphere (or meets it only behind the camera).
    None,
    /// One intersection (tangent, or the other is behind the camera), at this `t`.
    One(f64),
    /// Two intersections, nearest first.
    Two(f64, f64),
}

/// The dual point of paper Eq. 13: given a joint `a` and its parent `c` (camera
/// frame), the other point on `a`'s camera ray at the same distance from `c`.
/// It projects to the same pixel as `a` through any camera model (same ray) and
/// keeps the bone length `|a - c|`: the joint flipped in depth about its parent.
///
/// With `u = a / |a|`, the points `t u` at distance `|a - c|` from `c` solve
/// `t^2 - 2 t (u.c) + |c|^2 - |a - c|^2 = 0`, whose roots are `|a|` and
/// `2 (u.c) - |a|`, so the dual point is `(2 (u.c) - |a|) u`.
///
/// Returns `None` when no second solution exists in front of the camera
/// (`2 (u.c) - |a| <= 0`) or `a` is the camera centre. When the ray is tangent to
/// the sphere the dual point is `a` itself.
pub fn dual_point(a: &Point3<f64>, c: &Point3<f64>) -> Option<Point3<f64>> {
    let ray = Ray::through(a)?;
    let t = 2.0 * ray.direction.dot(&c.coords) - a.coords.norm();
    (t > 0.0).then(|| ray.at(t))
}
