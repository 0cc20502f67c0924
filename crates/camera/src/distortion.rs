//! Lens distortion models on the normalized image plane, and their inverse.

use nalgebra::{Matrix2, Point2, Vector2};

use crate::error::Error;

/// A lens distortion model, mapping an ideal normalized image point `(x, y)`
/// (`X / Z`, `Y / Z`) to the distorted one `(xd, yd)` that the pixels show.
///
/// With `r2 = x^2 + y^2` and `radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3`:
///
/// - [`Distortion::H36m`] (Human3.6M / VideoPose3D, `tan = p1 x + p2 y`):
///   `xd = x (radial + tan) + p1 r2`, `yd = y (radial + tan) + p2 r2`.
/// - [`Distortion::BrownConrady`] (OpenCV's five coefficients):
///   `xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2)`,
///   `yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Distortion {
    /// An ideal pinhole: `xd = x`.
    #[default]
    None,
    /// The Human3.6M model, in VideoPose3D's coefficient order (`p` = `[p1, p2]`
    /// as in ../shared/data/h36m/cameras.json).
    H36m {
        /// `[k1, k2, k3]`.
        radial: [f64; 3],
        /// `[p1, p2]`.
        tangential: [f64; 2],
    },
    /// OpenCV's Brown–Conrady model with `(k1, k2, p1, p2, k3)`.
    BrownConrady {
        /// `[k1, k2, k3]`.
        radial: [f64; 3],
        /// `[p1, p2]`.
        tangential: [f64; 2],
    },
}

/// Undistortion stops when `|distort(x) - xd| < UNDISTORT_TOLERANCE` in
/// normalized units (about `1e-9` px for a 1000 px focal length).
pub const UNDISTORT_TOLERANCE: f64 = 1e-12;

impl Distortion {
    /// Whether every coefficient is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Distortion::None => true,
            Distortion::H36m { radial, tangential }
            | Distortion::BrownConrady { radial, tangential } => {
                radial.iter().chain(tangential).all(|c| c.is_finite())
            }
        }
    }

    /// The distorted point of an ideal normalized point.
    ///
    /// The same expressions as [`Distortion::distort_with_jacobian`]'s point,
    /// so the two agree to the bit, without the Jacobian's arithmetic.
    pub fn distort(&self, p: &Point2<f64>) -> Point2<f64> {
        let (x, y) = (p.x, p.y);
        match *self {
            Distortion::None => *p,
            Distortion::H36m { radial: [k1, k2, k3], tangential: [p1, p2] } => {
                let r2 = x * x + y * y;
                let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                let s = radial + (p1 * x + p2 * y);
                Point2::new(x * s + p1 * r2, y * s + p2 * r2)
            }
            Distortion::BrownConrady { radial: [k1, k2, k3], tangential: [p1, p2] } => {
                let r2 = x * x + y * y;
                let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
                let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
                Point2::new(xd, yd)
            }
        }
    }

    /// The distorted point and the Jacobian `d(xd, yd) / d(x, y)`.
    pub fn distort_with_jacobian(&self, p: &Point2<f64>) -> (Point2<f64>, Matrix2<f64>) {
        let (x, y) = (p.x, p.y);
        match *self {
            Distortion::None => (*p, Matrix2::identity()),
            Distortion::H36m { radial: [k1, k2, k3], tangential: [p1, p2] } => {
                let r2 = x * x + y * y;
                let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                // d radial / d r2.
                let dr = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3);
                let tan = p1 * x + p2 * y;
                let s = radial + tan;
                let xd = x * s + p1 * r2;
                let yd = y * s + p2 * r2;
                let j = Matrix2::new(
                    s + x * (2.0 * x * dr + p1) + 2.0 * p1 * x,
                    x * (2.0 * y * dr + p2) + 2.0 * p1 * y,
                    y * (2.0 * x * dr + p1) + 2.0 * p2 * x,
                    s + y * (2.0 * y * dr + p2) + 2.0 * p2 * y,
                );
                (Point2::new(xd, yd), j)
            }
            Distortion::BrownConrady { radial: [k1, k2, k3], tangential: [p1, p2] } => {
                let r2 = x * x + y * y;
                let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
                let dr = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3);
                let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
                let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
                let j = Matrix2::new(
                    radial + 2.0 * x * x * dr + 2.0 * p1 * y + 6.0 * p2 * x,
                    2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y,
                    2.0 * x * y * dr + 2.0 * p1 * x + 2.0 * p2 * y,
                    radial + 2.0 * y * y * dr + 6.0 * p1 * y + 2.0 * p2 * x,
                );
                (Point2::new(xd, yd), j)
            }
        }
    }

    /// The ideal point whose distortion is `distorted`, by Newton's method from
    /// `distorted`, to [`UNDISTORT_TOLERANCE`].
    ///
    /// # Errors
    ///
    /// [`Error::Undistortion`] if it does not converge in 50 iterations or meets
    /// a singular Jacobian, which happens outside the radius where the radial
    /// polynomial is monotonic ([`Distortion::monotonic_radius`]).
    pub fn undistort(&self, distorted: &Point2<f64>) -> Result<Point2<f64>, Error> {
        if matches!(self, Distortion::None) {
            return Ok(*distorted);
        }
        let mut p = *distorted;
        for _ in 0..50 {
            let (d, j) = self.distort_with_jacobian(&p);
            let r: Vector2<f64> = d - distorted;
            if r.norm() < UNDISTORT_TOLERANCE {
                // A root beyond a fold of the lens model is not the pixel's ray:
                // keep only one on the same side as the distorted point, where
                // the radial part still increases.
                let same_side = p.coords.dot(&distorted.coords) >= 0.0;
                return if same_side && self.radial_slope(p.coords.norm()) > 0.0 {
                    Ok(p)
                } else {
                    Err(Error::Undistortion(*distorted))
                };
            }
            let step = j.try_inverse().map(|inv| inv * r);
            match step {
                Some(s) if s.iter().all(|v| v.is_finite()) => p -= s,
                _ => break,
            }
        }
        Err(Error::Undistortion(*distorted))
    }

    /// `d/dr [r (1 + k1 r^2 + k2 r^4 + k3 r^6)]`.
    fn radial_slope(&self, r: f64) -> f64 {
        let [k1, k2, k3] = match *self {
            Distortion::None => return 1.0,
            Distortion::H36m { radial, .. } | Distortion::BrownConrady { radial, .. } => radial,
        };
        let r2 = r * r;
        1.0 + r2 * (3.0 * k1 + r2 * (5.0 * k2 + r2 * 7.0 * k3))
    }

    /// The radius on the normalized plane up to which the radial part
    /// `r (1 + k1 r^2 + k2 r^4 + k3 r^6)` increases (its derivative
    /// `1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6` stays positive), searched up to 10;
    /// beyond it two ideal points share a distorted one.
    pub fn monotonic_radius(&self) -> f64 {
        if matches!(self, Distortion::None) {
            return f64::INFINITY;
        }
        let derivative = |r: f64| self.radial_slope(r);
        let step = 1e-3;
        let mut r = 0.0;
        while r < 10.0 {
            if derivative(r + step) <= 0.0 {
                // Bisect the sign change in [r, r + step].
                let (mut lo, mut hi) = (r, r + step);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if derivative(mid) > 0.0 { lo = mid } else { hi = mid }
                }
                return lo;
            }
            r += step;
        }
        f64::INFINITY
    }
}
