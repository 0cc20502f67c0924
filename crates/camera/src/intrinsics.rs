//! Pinhole intrinsics and the default camera.

use nalgebra::{Point2, Vector2};

use crate::error::Error;

/// The horizontal field of view assumed when the user has no calibration:
/// 60 degrees, between a typical webcam (55–65) and a phone's main camera
/// (65–75). Human3.6M's cameras have about 47 degrees (docs/camera.md).
pub const DEFAULT_HORIZONTAL_FOV_DEG: f64 = 60.0;

/// Pinhole intrinsics: focal lengths and principal point in pixels, and the
/// image size.
///
/// A point `(x, y)` on the normalized image plane (`z = 1`) maps to the pixel
/// `(fx x + cx, fy y + cy)`; pixel `(0, 0)` is the top-left corner.
///
/// # Invariants
///
/// `fx > 0`, `fy > 0`, all values finite, width and height positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    width: u32,
    height: u32,
}

impl Intrinsics {
    /// Checked intrinsics.
    ///
    /// # Errors
    ///
    /// [`Error::NonPositiveFocal`], [`Error::NonFinite`] or [`Error::EmptyImage`].
    pub fn new(fx: f64, fy: f64, cx: f64, cy: f64, width: u32, height: u32) -> Result<Self, Error> {
        for f in [fx, fy] {
            if !f.is_finite() || f <= 0.0 {
                return Err(Error::NonPositiveFocal(f));
            }
        }
        if !cx.is_finite() || !cy.is_finite() {
            return Err(Error::NonFinite("principal point"));
        }
        if width == 0 || height == 0 {
            return Err(Error::EmptyImage { width, height });
        }
        Ok(Self { fx, fy, cx, cy, width, height })
    }

    /// Intrinsics for an uncalibrated camera: square pixels, the principal point
    /// at the image centre, and `fx = fy = (width / 2) / tan(hfov / 2)`.
    ///
    /// # Errors
    ///
    /// [`Error::EmptyImage`] or [`Error::BadFieldOfView`].
    pub fn from_fov(width: u32, height: u32, horizontal_fov_deg: f64) -> Result<Self, Error> {
        if !(horizontal_fov_deg > 0.0 && horizontal_fov_deg < 180.0) {
            return Err(Error::BadFieldOfView(horizontal_fov_deg));
        }
        if width == 0 || height == 0 {
            return Err(Error::EmptyImage { width, height });
        }
        let f = 0.5 * f64::from(width) / (0.5 * horizontal_fov_deg.to_radians()).tan();
        Self::new(f, f, 0.5 * f64::from(width), 0.5 * f64::from(height), width, height)
    }

    /// Horizontal focal length, pixels.
    pub fn fx(&self) -> f64 {
        self.fx
    }
    /// Vertical focal length, pixels.
    pub fn fy(&self) -> f64 {
        self.fy
    }
    /// Principal point column, pixels.
    pub fn cx(&self) -> f64 {
        self.cx
    }
    /// Principal point row, pixels.
    pub fn cy(&self) -> f64 {
        self.cy
    }
    /// Image width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Image height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The horizontal field of view, degrees.
    pub fn horizontal_fov_deg(&self) -> f64 {
        2.0 * (0.5 * f64::from(self.width) / self.fx).atan().to_degrees()
    }

    /// Normalized image coordinates to pixels.
    pub fn to_pixel(&self, normalized: &Point2<f64>) -> Point2<f64> {
        Point2::new(self.fx * normalized.x + self.cx, self.fy * normalized.y + self.cy)
    }

    /// Pixels to normalized image coordinates.
    pub fn to_normalized(&self, pixel: &Point2<f64>) -> Point2<f64> {
        Point2::new((pixel.x - self.cx) / self.fx, (pixel.y - self.cy) / self.fy)
    }

    /// Whether a pixel lies inside the image, `[0, width) x [0, height)`.
    pub fn contains(&self, pixel: &Point2<f64>) -> bool {
        pixel.x >= 0.0
            && pixel.y >= 0.0
            && pixel.x < f64::from(self.width)
            && pixel.y < f64::from(self.height)
    }

    /// `(fx, fy)`.
    pub(crate) fn focal(&self) -> Vector2<f64> {
        Vector2::new(self.fx, self.fy)
    }
}
