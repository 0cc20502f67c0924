//! Camera files (RON or JSON) and the default camera for an image size.

use std::path::Path;

use camera::{Camera, DEFAULT_HORIZONTAL_FOV_DEG, Distortion, Intrinsics};
use nalgebra::{Point3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::keypoints::read_capped;

/// A camera as written in a `--camera` file, in pixels.
///
/// RON:
///
/// ```text
/// (fx: 1145.0, fy: 1144.0, cx: 512.5, cy: 515.5, width: 1000, height: 1002,
///  distortion: opencv(radial: (-0.2, 0.24, -0.002), tangential: (-0.0002, -0.0001)))
/// ```
///
/// JSON: the same keys; `"distortion": {"opencv": {"radial": [..], "tangential": [..]}}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    /// Horizontal focal length, pixels.
    pub fx: f64,
    /// Vertical focal length, pixels.
    pub fy: f64,
    /// Principal point, pixels from the left.
    pub cx: f64,
    /// Principal point, pixels from the top.
    pub cy: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// The lens model (default: none).
    #[serde(default)]
    pub distortion: DistortionFile,
    /// The world-to-camera rotation as a Rodrigues vector (OpenCV's `rvec`), if
    /// the camera is placed in a world frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<[f64; 3]>,
    /// The world-to-camera translation (OpenCV's `tvec`), metres.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub translation: Option<[f64; 3]>,
}

/// Where a camera sits in a world frame: `X_camera = rotation * X_world + translation`
/// (OpenCV's convention), metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extrinsics {
    /// World to camera.
    pub rotation: Rotation3<f64>,
    /// World to camera, metres.
    pub translation: Vector3<f64>,
}

impl Extrinsics {
    /// From OpenCV's `rvec` (Rodrigues) and `tvec`.
    pub fn from_rodrigues(rvec: [f64; 3], tvec: [f64; 3]) -> Self {
        Self {
            rotation: Rotation3::from_scaled_axis(Vector3::from(rvec)),
            translation: Vector3::from(tvec),
        }
    }

    /// A camera-frame point in the world frame.
    pub fn to_world(&self, p: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation.inverse() * (p.coords - self.translation))
    }

    /// A world point in the camera frame.
    pub fn to_camera(&self, p: &Point3<f64>) -> Point3<f64> {
        Point3::from(self.rotation * p.coords + self.translation)
    }

    /// The camera centre in the world frame.
    pub fn centre(&self) -> Point3<f64> {
        self.to_world(&Point3::origin())
    }
}

/// One camera of a calibration: its name, intrinsics and lens, and where it
/// sits, if the file says.
#[derive(Clone, Debug)]
pub struct View {
    /// The section name of a calibration TOML, else the file's stem.
    pub name: String,
    /// The camera.
    pub camera: Camera,
    /// Its place in the world frame.
    pub extrinsics: Option<Extrinsics>,
}

/// The lens model of a camera file.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistortionFile {
    /// A pinhole.
    #[default]
    None,
    /// OpenCV's `k1 k2 p1 p2 k3`, as `radial: [k1, k2, k3]`, `tangential: [p1, p2]`.
    Opencv {
        /// `k1 k2 k3`.
        radial: [f64; 3],
        /// `p1 p2`.
        tangential: [f64; 2],
    },
    /// The Human3.6M model (VideoPose3D's coefficient order).
    H36m {
        /// Radial coefficients.
        radial: [f64; 3],
        /// Tangential coefficients.
        tangential: [f64; 2],
    },
}

impl CameraFile {
    /// The camera file of a checked camera.
    pub fn of(camera: &Camera) -> Self {
        let k = camera.intrinsics();
        let distortion = match *camera.distortion() {
            Distortion::None => DistortionFile::None,
            Distortion::BrownConrady { radial, tangential } => {
                DistortionFile::Opencv { radial, tangential }
            }
            Distortion::H36m { radial, tangential } => DistortionFile::H36m { radial, tangential },
        };
        Self {
            fx: k.fx(),
            fy: k.fy(),
            cx: k.cx(),
            cy: k.cy(),
            width: k.width(),
            height: k.height(),
            distortion,
            rotation: None,
            translation: None,
        }
    }

    /// The checked camera; `path` names the file in the error.
    ///
    /// Beyond the camera crate's own checks (finite, positive), the focal lengths
    /// must lie within [`FOCAL_RANGE`] times the image size along their axis (a
    /// horizontal field of view between about 157° and 0.6°), and the principal
    /// point inside the image: values outside are typos or another unit, and
    /// lifting through them gives nonsense far from the error's cause.
    pub fn to_camera(&self, path: &Path) -> Result<Camera, Error> {
        let (lo, hi) = FOCAL_RANGE;
        for (name, f, size, axis) in
            [("fx", self.fx, self.width, "width"), ("fy", self.fy, self.height, "height")]
        {
            let size = f64::from(size);
            if f.is_finite() && f > 0.0 && size > 0.0 && !(lo * size..=hi * size).contains(&f) {
                return Err(Error::input(
                    path,
                    format!(
                        "camera: {name} = {f} px is not within {lo}-{hi} times the image {axis} ({size} px); focal lengths are in pixels"
                    ),
                ));
            }
        }
        for (name, c, size, axis) in
            [("cx", self.cx, self.width, "width"), ("cy", self.cy, self.height, "height")]
        {
            if c.is_finite() && size > 0 && !(0.0..=f64::from(size)).contains(&c) {
                return Err(Error::input(
                    path,
                    format!(
                        "camera: {name} = {c} px lies outside the image (0-{size} px, its {axis})"
                    ),
                ));
            }
        }
        let bad = |e: camera::Error| Error::input(path, format!("camera: {e}"));
        let k = Intrinsics::new(self.fx, self.fy, self.cx, self.cy, self.width, self.height)
            .map_err(bad)?;
        let d = match self.distortion {
            DistortionFile::None => Distortion::None,
            DistortionFile::Opencv { radial, tangential } => {
                Distortion::BrownConrady { radial, tangential }
            }
            DistortionFile::H36m { radial, tangential } => Distortion::H36m { radial, tangential },
        };
        Camera::new(k, d).map_err(bad)
    }

    /// The extrinsics, when both `rotation` and `translation` are given.
    ///
    /// # Errors
    ///
    /// [`Error::Input`] naming `path` when one is given without the other or
    /// either is not finite.
    pub fn extrinsics(&self, path: &Path) -> Result<Option<Extrinsics>, Error> {
        extrinsics_of(self.rotation, self.translation).map_err(|m| Error::input(path, m))
    }
}

fn extrinsics_of(
    rotation: Option<[f64; 3]>,
    translation: Option<[f64; 3]>,
) -> Result<Option<Extrinsics>, String> {
    for (name, v) in [("rotation", rotation), ("translation", translation)] {
        if v.is_some_and(|v| !v.iter().all(|x| x.is_finite())) {
            return Err(format!("{name} is not finite"));
        }
    }
    match (rotation, translation) {
        (Some(r), Some(t)) => Ok(Some(Extrinsics::from_rodrigues(r, t))),
        (None, None) => Ok(None),
        _ => Err("rotation and translation go together: give both or neither".into()),
    }
}

/// One camera section of a calibration TOML.
#[derive(Debug, Deserialize)]
struct TomlCamera {
    name: Option<String>,
    size: [f64; 2],
    matrix: [[f64; 3]; 3],
    distortions: Vec<f64>,
    rotation: Option<[f64; 3]>,
    translation: Option<[f64; 3]>,
    #[serde(default)]
    fisheye: bool,
}

/// The camera sections of a calibration TOML (those with a `matrix`), sorted
/// by section name.
fn toml_sections(path: &Path) -> Result<Vec<(String, TomlCamera)>, Error> {
    let text = read_capped(path, 1 << 20)?;
    let table: toml::Table =
        toml::from_str(&text).map_err(|e| Error::input(path, format!("calibration TOML: {e}")))?;
    let mut cameras = Vec::new();
    for (section, value) in &table {
        let Some(t) = value.as_table().filter(|t| t.contains_key("matrix")) else { continue };
        let camera: TomlCamera =
            t.clone().try_into().map_err(|e| Error::input(path, format!("[{section}]: {e}")))?;
        cameras.push((section.clone(), camera));
    }
    Ok(cameras)
}

fn read_toml(path: &Path, view: Option<&str>) -> Result<View, Error> {
    let cameras = toml_sections(path)?;
    let names: Vec<String> = cameras
        .iter()
        .map(|(s, c)| {
            c.name.clone().filter(|n| n != s).map_or_else(|| s.clone(), |n| format!("{s} ({n})"))
        })
        .collect();
    let chosen = match view {
        Some(v) => cameras
            .iter()
            .find(|(s, c)| s == v || c.name.as_deref() == Some(v))
            .ok_or_else(|| {
                Error::input(
                    path,
                    format!("--view {v}: no such camera; the file has {}", names.join(", ")),
                )
            })?,
        None if cameras.len() == 1 => &cameras[0],
        None if cameras.is_empty() => {
            return Err(Error::input(path, "calibration TOML: no camera section (with a matrix)"));
        }
        None => {
            return Err(Error::input(
                path,
                format!("holds {} cameras ({}); give --view NAME", cameras.len(), names.join(", ")),
            ));
        }
    };
    toml_view(path, &chosen.0, &chosen.1)
}

/// Every camera of a calibration TOML, sorted by section name.
fn toml_views(path: &Path) -> Result<Vec<View>, Error> {
    let mut out = Vec::new();
    for (section, camera) in toml_sections(path)? {
        out.push(toml_view(path, &section, &camera)?);
    }
    if out.is_empty() {
        return Err(Error::input(path, "calibration TOML: no camera section (with a matrix)"));
    }
    Ok(out)
}

fn toml_view(path: &Path, section: &str, c: &TomlCamera) -> Result<View, Error> {
    let bad = |m: String| Error::input(path, format!("[{section}]: {m}"));
    if c.fisheye {
        return Err(bad("fisheye cameras are not supported".into()));
    }
    let m = c.matrix;
    if m[1][0] != 0.0 || m[2] != [0.0, 0.0, 1.0] || m[0][1].abs() > 1e-9 * m[0][0].abs().max(1.0) {
        return Err(bad("matrix must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew)".into()));
    }
    let d = &c.distortions;
    let (radial, tangential) = match d.len() {
        4 => ([d[0], d[1], 0.0], [d[2], d[3]]),
        5 => ([d[0], d[1], d[4]], [d[2], d[3]]),
        n => return Err(bad(format!("distortions has {n} values; expected k1 k2 p1 p2 [k3]"))),
    };
    let extrinsics = extrinsics_of(c.rotation, c.translation).map_err(bad)?;
    let size = |v: f64, what: &str| {
        (v.fract() == 0.0 && v >= 1.0 && v <= f64::from(u32::MAX))
            .then_some(v as u32)
            .ok_or_else(|| bad(format!("size: the {what} {v} is not a whole number of pixels")))
    };
    let distortion = if radial == [0.0; 3] && tangential == [0.0; 2] {
        DistortionFile::None
    } else {
        DistortionFile::Opencv { radial, tangential }
    };
    let file = CameraFile {
        fx: m[0][0],
        fy: m[1][1],
        cx: m[0][2],
        cy: m[1][2],
        width: size(c.size[0], "width")?,
        height: size(c.size[1], "height")?,
        distortion,
        rotation: None,
        translation: None,
    };
    let camera = file.to_camera(path).map_err(|e| match e {
        Error::Input { message, .. } => bad(message),
        other => other,
    })?;
    Ok(View { name: section.to_string(), camera, extrinsics })
}

/// The accepted focal lengths, as multiples of the image size along their axis.
pub const FOCAL_RANGE: (f64, f64) = (0.1, 100.0);

/// Reads a camera file: JSON if its name ends in `.json`, an OpenCV/Pose2Sim
/// calibration if it ends in `.toml` (which must then hold one camera, else
/// use [`read_view`]), RON otherwise.
pub fn read(path: &Path) -> Result<Camera, Error> {
    read_view(path, None)
}

/// Reads a camera file as [`read`] does; for a calibration TOML holding several
/// cameras, `view` names the one wanted (its section, or its `name`).
///
/// The TOML is the one Pose2Sim and OpenCV-based calibration tools write: a
/// section per camera with `size = [w, h]`, `matrix` (the 3x3 intrinsics),
/// `distortions = [k1, k2, p1, p2]` (optionally `k3`), `rotation` (Rodrigues)
/// and `translation`, and a `[metadata]` section. [`read_calibrated`] gives
/// the extrinsics too, [`read_views`] every camera.
pub fn read_view(path: &Path, view: Option<&str>) -> Result<Camera, Error> {
    read_calibrated(path, view).map(|v| v.camera)
}

/// Reads one camera as [`read_view`] does, with its name and extrinsics: a
/// TOML section's `rotation` and `translation`, or a RON/JSON file's optional
/// `rotation` (Rodrigues) and `translation` fields.
pub fn read_calibrated(path: &Path, view: Option<&str>) -> Result<View, Error> {
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml")) {
        return read_toml(path, view);
    }
    if let Some(v) = view {
        return Err(Error::input(
            path,
            format!("--view {v}: only a calibration .toml holds several cameras"),
        ));
    }
    let text = read_capped(path, 1 << 20)?;
    let file: CameraFile = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
        serde_json::from_str(&text).map_err(|e| Error::input(path, format!("camera JSON: {e}")))?
    } else {
        // `rotation: (..)` without `Some(..)`: RON's implicit-Some extension.
        ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(&text)
            .map_err(|e| Error::input(path, format!("camera RON: {e}")))?
    };
    let name =
        path.file_stem().map_or_else(|| "camera".into(), |s| s.to_string_lossy().into_owned());
    Ok(View { name, camera: file.to_camera(path)?, extrinsics: file.extrinsics(path)? })
}

/// Every camera of a camera file: all of a calibration TOML's, sorted by
/// section name (Pose2Sim's `cam_01`, `cam_02`, ...);
/// a RON or JSON file's one.
pub fn read_views(path: &Path) -> Result<Vec<View>, Error> {
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml")) {
        return toml_views(path);
    }
    Ok(vec![read_calibrated(path, None)?])
}

/// A pinhole for an uncalibrated camera of `width x height` pixels with the
/// default horizontal field of view.
pub fn default_for(width: u32, height: u32) -> Result<Camera, Error> {
    Intrinsics::from_fov(width, height, DEFAULT_HORIZONTAL_FOV_DEG)
        .map(Camera::pinhole)
        .map_err(|e| Error::ImageSize(e.to_string()))
}

/// Parses `WxH`.
pub fn parse_image_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, e.g. 1920x1080, got {text:?}"))?;
    let parse = |s: &str| {
        s.trim().parse::<u32>().map_err(|_| format!("{s:?} is not a whole number of pixels"))
    };
    let (w, h) = (parse(w)?, parse(h)?);
    if w == 0 || h == 0 {
        return Err(format!("image size must be positive, got {w}x{h}"));
    }
    Ok((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("g2opose-camera-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn ron_and_json_give_the_same_camera() {
        let ron = tmp(
            "c.ron",
            "(fx: 1000.0, fy: 1001.0, cx: 500.0, cy: 400.0, width: 1000, height: 800,\
             distortion: opencv(radial: (-0.1, 0.01, 0.0), tangential: (0.001, 0.0)))",
        );
        let json = tmp(
            "c.json",
            r#"{"fx": 1000, "fy": 1001, "cx": 500, "cy": 400, "width": 1000, "height": 800,
               "distortion": {"opencv": {"radial": [-0.1, 0.01, 0.0], "tangential": [0.001, 0.0]}}}"#,
        );
        let a = read(&ron).unwrap();
        let b = read(&json).unwrap();
        assert_eq!(CameraFile::of(&a), CameraFile::of(&b));
        assert_eq!(a.intrinsics().fy(), 1001.0);
        assert!(matches!(a.distortion(), Distortion::BrownConrady { .. }));
        // Round trip through the file type.
        let again = CameraFile::of(&a).to_camera(&ron).unwrap();
        assert_eq!(CameraFile::of(&again), CameraFile::of(&a));
    }

    #[test]
    fn bad_cameras_name_the_file_and_the_problem() {
        for (text, needle) in [
            ("(fx: 0.0, fy: 1.0, cx: 1.0, cy: 1.0, width: 10, height: 10)", "focal"),
            ("(fx: 1.0, fy: 1.0, cx: 1.0, cy: 1.0, width: 0, height: 10)", "image size"),
            ("(fx: 1.0, fy: 1.0, cx: 1.0, cy: 1.0)", "width"),
            ("(fx: 1.0, fy: 1.0, cx: 1.0, cy: 1.0, width: 1, height: 1, zoom: 2.0)", "zoom"),
            // Absurd but positive: a focal length in millimetres, a principal point
            // in another image's pixels.
            ("(fx: 35.0, fy: 35.0, cx: 960.0, cy: 540.0, width: 1920, height: 1080)", "fx = 35"),
            (
                "(fx: 1400.0, fy: 2e6, cx: 960.0, cy: 540.0, width: 1920, height: 1080)",
                "fy = 2000000",
            ),
            (
                "(fx: 1400.0, fy: 1400.0, cx: 2960.0, cy: 540.0, width: 1920, height: 1080)",
                "cx = 2960",
            ),
            ("(fx: 1400.0, fy: 1400.0, cx: 960.0, cy: -5.0, width: 1920, height: 1080)", "cy = -5"),
        ] {
            let p = tmp("bad.ron", text);
            let e = read(&p).unwrap_err().to_string();
            assert!(e.contains("bad.ron") && e.contains(needle), "{e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn calibration_toml_gives_each_camera_by_name() {
        let p = tmp(
            "Calib.toml",
            "[cam_01]\nname = \"cam_01\"\nsize = [ 1920.0, 1080.0,]\n\
             matrix = [ [ 1400.0, 0.0, 960.0,], [ 0.0, 1401.0, 540.0,], [ 0.0, 0.0, 1.0,],]\n\
             distortions = [ -0.05, 0.01, 0.001, 0.0,]\nrotation = [ 1.6, 0.9, -0.7,]\n\
             translation = [ 0.5, 0.9, 4.1,]\nfisheye = false\n\n\
             [cam_02]\nname = \"side\"\nsize = [ 1280.0, 720.0,]\n\
             matrix = [ [ 900.0, 0.0, 640.0,], [ 0.0, 900.0, 360.0,], [ 0.0, 0.0, 1.0,],]\n\
             distortions = [ 0.0, 0.0, 0.0, 0.0,]\nrotation = [ 0.0, 0.0, 0.0,]\n\
             translation = [ 0.0, 0.0, 0.0,]\nfisheye = false\n\n[metadata]\nadjusted = false\nerror = 0.0\n",
        );
        let e = read(&p).unwrap_err().to_string();
        assert!(e.contains("holds 2 cameras") && e.contains("cam_02 (side)"), "{e}");
        let a = read_view(&p, Some("cam_01")).unwrap();
        let k = a.intrinsics();
        assert_eq!(
            (k.fx(), k.fy(), k.cx(), k.cy(), k.width(), k.height()),
            (1400.0, 1401.0, 960.0, 540.0, 1920, 1080)
        );
        assert_eq!(
            *a.distortion(),
            Distortion::BrownConrady { radial: [-0.05, 0.01, 0.0], tangential: [0.001, 0.0] }
        );
        let b = read_view(&p, Some("side")).unwrap();
        assert_eq!(b.intrinsics().width(), 1280);
        assert_eq!(*b.distortion(), Distortion::None);
        let e = read_view(&p, Some("cam_09")).unwrap_err().to_string();
        assert!(e.contains("Calib.toml") && e.contains("no such camera"), "{e}");
        // Every camera in the file's order, with its extrinsics (OpenCV's
        // X_camera = R X_world + t, R from the Rodrigues vector).
        let all = read_views(&p).unwrap();
        assert_eq!(all.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(), ["cam_01", "cam_02"]);
        let e = all[0].extrinsics.unwrap();
        let r = nalgebra::Rotation3::from_scaled_axis(nalgebra::Vector3::new(1.6, 0.9, -0.7));
        assert!((e.rotation.matrix() - r.matrix()).norm() < 1e-12);
        let x = Point3::new(0.3, -1.2, 2.0);
        assert!(
            (e.to_camera(&x).coords - (r * x.coords + Vector3::new(0.5, 0.9, 4.1))).norm() < 1e-12
        );
        assert!((e.to_world(&e.to_camera(&x)) - x).norm() < 1e-12);
        assert!(e.to_camera(&e.centre()).coords.norm() < 1e-12);
        // A bad section names the file and the section.
        let bad = tmp(
            "bad.toml",
            "[c]\nsize = [100.0, 100.0]\nmatrix = [[5.0, 0, 50], [0, 5, 50], [0, 0, 1]]\ndistortions = [0, 0, 0, 0]\n",
        );
        let e = read(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains("[c]") && e.contains("fx = 5"), "{e}");
    }

    #[test]
    fn a_ron_camera_may_carry_extrinsics_both_or_neither() {
        let base = "fx: 1400.0, fy: 1400.0, cx: 960.0, cy: 540.0, width: 1920, height: 1080";
        let p = tmp(
            "placed.ron",
            &format!("({base}, rotation: (0.0, 0.5, 0.0), translation: (0.0, 0.0, 3.0))"),
        );
        let v = read_calibrated(&p, None).unwrap();
        assert_eq!(v.name, "placed");
        assert!((v.extrinsics.unwrap().centre() - Point3::new(1.438, 0.0, -2.633)).norm() < 1e-3);
        assert!(
            read_calibrated(&tmp("plain.ron", &format!("({base})")), None)
                .unwrap()
                .extrinsics
                .is_none()
        );
        let half = tmp("half.ron", &format!("({base}, rotation: (0.0, 0.5, 0.0))"));
        let e = read_calibrated(&half, None).unwrap_err().to_string();
        assert!(e.contains("half.ron") && e.contains("give both or neither"), "{e}");
    }

    #[test]
    fn image_sizes_parse_or_say_why_not() {
        assert_eq!(parse_image_size("1920x1080"), Ok((1920, 1080)));
        assert!(parse_image_size("0x10").unwrap_err().contains("positive"));
        assert!(parse_image_size("1920").is_err());
        assert!(parse_image_size("ax10").is_err());
        let c = default_for(1920, 1080).unwrap();
        assert!((c.intrinsics().horizontal_fov_deg() - DEFAULT_HORIZONTAL_FOV_DEG).abs() < 1e-9);
    }
}
