//! The Human3.6M data of ../shared/data/h36m (its README gives the formats):
//! `index.json`, `cameras.json`, per-sequence 3D joints in world millimetres and
//! Stacked Hourglass 2D detections.
//!
//! Nothing here assumes which subjects, actions or cameras exist: everything is
//! read from `index.json` and `cameras.json`.

use std::path::{Path, PathBuf};

use camera::{Camera, CameraFromWorld, Distortion, Intrinsics};
use nalgebra::{Matrix3, Point2, Point3};
use serde::Deserialize;

use crate::error::Error;

/// Files larger than this are refused rather than read into memory.
pub const MAX_FILE_BYTES: u64 = 512 * 1024 * 1024;

/// A Human3.6M dataset directory.
#[derive(Debug)]
pub struct Dataset {
    root: PathBuf,
    /// The sequences listed in `index.json`.
    pub sequences: Vec<SequenceEntry>,
    /// The detection files listed in `index.json`.
    pub detections: Vec<DetectionEntry>,
    cameras: CamerasFile,
}

/// One 3D sequence of `index.json`.
#[derive(Clone, Debug, Deserialize)]
pub struct SequenceEntry {
    /// File name relative to the dataset directory.
    pub file: String,
    /// Subject, e.g. `"S1"`.
    pub subject: String,
    /// Action, e.g. `"Directions"`.
    pub action: String,
    /// Subaction, 1 or 2.
    pub subaction: u32,
    /// Frames per second of the stored rows.
    pub fps: f64,
    /// Stored rows.
    pub num_frames: usize,
}

/// One detection file of `index.json`.
#[derive(Clone, Debug, Deserialize)]
pub struct DetectionEntry {
    /// File name relative to the dataset directory.
    pub file: String,
    /// Subject.
    pub subject: String,
    /// Action.
    pub action: String,
    /// Subaction.
    pub subaction: u32,
    /// The camera's id.
    pub camera_id: String,
    /// Rows.
    pub num_frames: usize,
}

#[derive(Debug, Deserialize)]
struct IndexFile {
    sequences: Vec<SequenceEntry>,
    #[serde(default)]
    detections: Vec<DetectionEntry>,
}

#[derive(Debug, Deserialize)]
struct CamerasFile {
    intrinsics: Vec<IntrinsicsEntry>,
    extrinsics: std::collections::BTreeMap<String, Vec<ExtrinsicsEntry>>,
}

#[derive(Debug, Deserialize)]
struct IntrinsicsEntry {
    id: String,
    res_w: u32,
    res_h: u32,
    focal_length: [f64; 2],
    center: [f64; 2],
    radial_distortion: [f64; 3],
    tangential_distortion: [f64; 2],
}

#[derive(Debug, Deserialize)]
struct ExtrinsicsEntry {
    camera_id: String,
    #[serde(rename = "R")]
    r: [[f64; 3]; 3],
    center_mm: [f64; 3],
}

/// One camera of one subject: the calibrated camera and where it stands.
#[derive(Clone, Debug)]
pub struct SubjectCamera {
    /// The camera's id, e.g. `"54138969"`.
    pub id: String,
    /// Intrinsics and the H36M distortion model.
    pub camera: Camera,
    /// World (millimetres) to camera (millimetres).
    pub camera_from_world_mm: CameraFromWorld,
}

/// The 3D joints of one sequence: per frame the 17 H36M joints, world millimetres.
#[derive(Clone, Debug)]
pub struct Sequence {
    /// The index entry it was read from.
    pub entry: SequenceEntry,
    /// Per frame, the 17 joints in the order of `skeleton::Layout::H36m17`.
    pub frames_mm: Vec<[Point3<f64>; 17]>,
}

/// Stacked Hourglass detections of one sequence and camera: per frame the 16
/// joints in the order of `skeleton::Layout::StackedHourglass16`, in distorted
/// pixels.
#[derive(Clone, Debug)]
pub struct Detections {
    /// The index entry it was read from.
    pub entry: DetectionEntry,
    /// Per frame, 16 pixels.
    pub frames_px: Vec<[Point2<f64>; 16]>,
}

#[derive(Deserialize)]
struct SequenceFile {
    positions_mm: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct DetectionFile {
    keypoints_px: Vec<Vec<f64>>,
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, Error> {
    let io = |source| Error::Io { path: path.to_path_buf(), source };
    let size = std::fs::metadata(path).map_err(io)?.len();
    if size > MAX_FILE_BYTES {
        return Err(Error::Format {
            path: path.to_path_buf(),
            message: format!("file is {size} bytes, over the limit"),
        });
    }
    let text = std::fs::read_to_string(path).map_err(io)?;
    serde_json::from_str(&text).map_err(|source| Error::Json { path: path.to_path_buf(), source })
}

impl Dataset {
    /// Opens a dataset directory: reads `index.json` and `cameras.json`.
    ///
    /// # Errors
    ///
    /// [`Error`] naming the file that is missing or malformed.
    pub fn open(root: &Path) -> Result<Self, Error> {
        let index: IndexFile = read_json(&root.join("index.json"))?;
        let cameras: CamerasFile = read_json(&root.join("cameras.json"))?;
        Ok(Self {
            root: root.to_path_buf(),
            sequences: index.sequences,
            detections: index.detections,
            cameras,
        })
    }

    /// The dataset directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The subjects that have extrinsics, in name order.
    pub fn subjects(&self) -> Vec<String> {
        self.cameras.extrinsics.keys().cloned().collect()
    }

    /// The cameras of a subject, in `cameras.json` order.
    ///
    /// # Errors
    ///
    /// [`Error::Format`] if the subject has no extrinsics, names a camera without
    /// intrinsics, or a parameter is invalid (camera's own check).
    pub fn cameras(&self, subject: &str) -> Result<Vec<SubjectCamera>, Error> {
        let path = self.root.join("cameras.json");
        let bad = |message: String| Error::Format { path: path.clone(), message };
        let entries = self
            .cameras
            .extrinsics
            .get(subject)
            .ok_or_else(|| bad(format!("no extrinsics for {subject}")))?;
        entries
            .iter()
            .map(|e| {
                let k = self
                    .cameras
                    .intrinsics
                    .iter()
                    .find(|k| k.id == e.camera_id)
                    .ok_or_else(|| bad(format!("camera {} has no intrinsics", e.camera_id)))?;
                let intrinsics = Intrinsics::new(
                    k.focal_length[0],
                    k.focal_length[1],
                    k.center[0],
                    k.center[1],
                    k.res_w,
                    k.res_h,
                )
                .map_err(|err| bad(format!("camera {}: {err}", k.id)))?;
                let distortion = Distortion::H36m {
                    radial: k.radial_distortion,
                    tangential: k.tangential_distortion,
                };
                let camera = Camera::new(intrinsics, distortion)
                    .map_err(|err| bad(format!("camera {}: {err}", k.id)))?;
                let r = Matrix3::from_fn(|i, j| e.r[i][j]);
                let c = Point3::from(e.center_mm);
                let camera_from_world_mm = CameraFromWorld::new(r, c)
                    .map_err(|err| bad(format!("{subject} camera {}: {err}", e.camera_id)))?;
                Ok(SubjectCamera { id: e.camera_id.clone(), camera, camera_from_world_mm })
            })
            .collect()
    }

    /// Reads the 3D joints of a sequence.
    ///
    /// # Errors
    ///
    /// [`Error`] naming the file if it is missing, malformed, or a row does not
    /// hold 51 finite numbers.
    pub fn load_sequence(&self, entry: &SequenceEntry) -> Result<Sequence, Error> {
        let path = self.root.join(&entry.file);
        let file: SequenceFile = read_json(&path)?;
        let frames_mm = rows(&file.positions_mm, &path, |row| {
            std::array::from_fn(|j| Point3::new(row[3 * j], row[3 * j + 1], row[3 * j + 2]))
        })?;
        Ok(Sequence { entry: entry.clone(), frames_mm })
    }

    /// Reads the detections of one sequence and camera.
    ///
    /// # Errors
    ///
    /// [`Error`] naming the file if it is missing, malformed, or a row does not
    /// hold 32 finite numbers.
    pub fn load_detections(&self, entry: &DetectionEntry) -> Result<Detections, Error> {
        let path = self.root.join(&entry.file);
        let file: DetectionFile = read_json(&path)?;
        let frames_px = rows(&file.keypoints_px, &path, |row| {
            std::array::from_fn(|j| Point2::new(row[2 * j], row[2 * j + 1]))
        })?;
        Ok(Detections { entry: entry.clone(), frames_px })
    }

    /// The detection file of a sequence and camera, if `index.json` lists one.
    pub fn detection_entry(
        &self,
        sequence: &SequenceEntry,
        camera_id: &str,
    ) -> Option<&DetectionEntry> {
        self.detections.iter().find(|d| {
            d.subject == sequence.subject
                && d.action == sequence.action
                && d.subaction == sequence.subaction
                && d.camera_id == camera_id
        })
    }
}

/// Parses fixed-width rows of finite numbers.
fn rows<const N: usize, T>(
    data: &[Vec<f64>],
    path: &Path,
    make: impl Fn(&[f64]) -> [T; N],
) -> Result<Vec<[T; N]>, Error> {
    let width = data.first().map_or(0, Vec::len);
    let per = if width.is_multiple_of(N) { width / N } else { 0 };
    data.iter()
        .enumerate()
        .map(|(r, row)| {
            if row.len() != width || per == 0 {
                return Err(Error::Format {
                    path: path.to_path_buf(),
                    message: format!("row {r} has {} numbers", row.len()),
                });
            }
            if row.iter().any(|v| !v.is_finite()) {
                return Err(Error::Format {
                    path: path.to_path_buf(),
                    message: format!("row {r} has a non-finite value"),
                });
            }
            Ok(make(row))
        })
        .collect()
}
