//! Reading 2D keypoints: OpenPose, COCO results, MediaPipe (JSON and CSV),
//! Human3.6M detections, JSON Lines and the project's own format, with format
//! guessing.
//!
//! Every reader turns its file into per-frame keypoint lists of one [`Layout`]
//! (or the model's own 15 joints); [`Input`] holds the converted [`Pose2`]
//! frames. A frame without a person is a [`Pose2`] with no joint, which the
//! lifter reports as a gap. docs/cli.md documents every format.

use std::path::{Path, PathBuf};

use camera::Camera;
use serde_json::Value;
use skeleton::{HeadPoint, Layout, Pose2, RawKeypoint};

use crate::camera_file::CameraFile;
use crate::error::Error;

/// The largest input file read, bytes: far above any real keypoint file, and
/// small enough that a wrong path (a video, a disk image) fails at once.
pub const MAX_INPUT_BYTES: u64 = 512 << 20;

/// The most frames (files of an OpenPose directory, or frames of a file).
pub const MAX_FRAMES: usize = 10_000_000;

/// The largest pixel coordinate accepted: a thousand times a large image.
/// Beyond it a value is garbage, and squaring it would overflow the solver.
pub const MAX_PIXEL: f64 = 1e7;

/// The format tag of the project's own keypoint files.
pub const OWN_FORMAT: &str = "g2opose-keypoints-v1";

/// An input format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// OpenPose JSON: a directory of per-frame files or one file (BODY_25 or COCO-18).
    Openpose,
    /// COCO keypoint results: a list of `{image_id, keypoints, score}` (COCO-17 or Halpe-26).
    Coco,
    /// MediaPipe Pose: 33 landmarks per frame, pixels or normalized.
    Mediapipe,
    /// A Human3.6M Stacked Hourglass detection file (`h36m-sh-detections-v1`).
    H36m,
    /// The project's own format (`g2opose-keypoints-v1`).
    G2opose,
}

impl Format {
    /// Every format.
    pub const ALL: [Format; 5] =
        [Format::Openpose, Format::Coco, Format::Mediapipe, Format::H36m, Format::G2opose];

    /// The format with this name (as [`Format::name`] gives it), ignoring case.
    pub fn from_name(name: &str) -> Option<Format> {
        Format::ALL.into_iter().find(|f| f.name().eq_ignore_ascii_case(name))
    }

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Format::Openpose => "openpose",
            Format::Coco => "coco",
            Format::Mediapipe => "mediapipe",
            Format::H36m => "h36m",
            Format::G2opose => "g2opose",
        }
    }
}

/// How to read an input: everything the command line says about it.
#[derive(Clone, Copy, Debug, Default)]
pub struct ReadOptions {
    /// The format; guessed from the content when `None`.
    pub format: Option<Format>,
    /// The image size (normalized MediaPipe coordinates need it).
    pub image_size: Option<(u32, u32)>,
    /// The keypoint layout, overriding the one the format implies.
    pub layout: Option<Layout>,
    /// A corrupt frame file in a directory is an error, not a gap.
    pub strict: bool,
    /// The frames are unrelated still images (COCO results), whatever their ids.
    pub images: bool,
}

/// Every layout by the name the own format and `--layout` use.
const LAYOUT_TAGS: [(&str, Layout); 9] = [
    ("g2opose15", Layout::Model15),
    ("coco17", Layout::Coco17),
    ("body25", Layout::OpenPoseBody25),
    ("body25b", Layout::OpenPoseBody25B),
    ("coco18", Layout::OpenPoseCoco18),
    ("mediapipe33", Layout::MediaPipe33),
    ("halpe26", Layout::Halpe26),
    ("h36m17", Layout::H36m17),
    ("sh16", Layout::StackedHourglass16),
];

fn layout_from_tag(tag: &str) -> Option<Layout> {
    LAYOUT_TAGS.iter().find(|(n, _)| n.eq_ignore_ascii_case(tag)).map(|(_, l)| *l)
}

/// Parses `--layout NAME`.
pub fn parse_layout(text: &str) -> Result<Layout, String> {
    layout_from_tag(text).ok_or_else(|| {
        let names: Vec<&str> = LAYOUT_TAGS.iter().map(|(n, _)| *n).collect();
        format!("unknown layout {text:?}; expected one of {}", names.join(", "))
    })
}

/// A read input.
#[derive(Clone, Debug)]
pub struct Input {
    /// The file or directory read.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
    /// Its keypoint layout.
    pub layout: Layout,
    /// Per frame, the model's joints in pixels (no joint where nobody was seen).
    pub frames: Vec<Pose2>,
    /// Frame names (OpenPose file names, COCO image ids), where the format has them.
    pub frame_names: Vec<String>,
    /// The image size, if the file says.
    pub image_size: Option<(u32, u32)>,
    /// The camera, if the file holds or names one.
    pub camera: Option<Camera>,
    /// Frames per second, if the file says.
    pub fps: Option<f64>,
    /// What the user should know about how the input was read.
    pub notes: Vec<String>,
    /// The frames are unrelated still images, each to be lifted on its own.
    pub stills: bool,
    /// Per frame, every person detected in it, for formats that can hold
    /// several (OpenPose, COCO results); empty for the others, whose one person
    /// is `frames`. `frames` holds the person the readers pick when one is
    /// wanted (the highest confidence, or the longest `track_id`).
    pub people: Vec<Vec<Person>>,
}

/// One detected person in one frame.
#[derive(Clone, Debug)]
pub struct Person {
    /// The model's joints, pixels.
    pub pose: Pose2,
    /// The file's track id (COCO `track_id`, AlphaPose `idx`), if it gives one.
    pub track: Option<i64>,
    /// The detection's score: the file's, else the mean keypoint confidence.
    pub score: f64,
}

/// Reads a file of at most `limit` bytes as text.
pub fn read_capped(path: &Path, limit: u64) -> Result<String, Error> {
    let meta = std::fs::metadata(path).map_err(|e| Error::input(path, e.to_string()))?;
    if meta.is_dir() {
        return Err(Error::input(path, "is a directory, expected a file"));
    }
    if meta.len() > limit {
        return Err(Error::input(
            path,
            format!("file is {} bytes, over the {limit}-byte limit", meta.len()),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| Error::input(path, e.to_string()))?;
    String::from_utf8(bytes).map_err(|_| Error::input(path, "not UTF-8 text"))
}

fn read_json(path: &Path) -> Result<Value, Error> {
    let text = read_capped(path, MAX_INPUT_BYTES)?;
    serde_json::from_str(&text).map_err(|e| Error::input(path, format!("invalid JSON: {e}")))
}

/// Guesses the format of a parsed JSON document.
fn guess(value: &Value) -> Option<Format> {
    match value {
        Value::Object(map) => match map.get("format").and_then(Value::as_str) {
            Some(OWN_FORMAT) => Some(Format::G2opose),
            Some("h36m-sh-detections-v1") => Some(Format::H36m),
            _ if map.contains_key("people") => Some(Format::Openpose),
            _ if map.get("frames").is_some_and(Value::is_array) => Some(Format::Mediapipe),
            _ => None,
        },
        Value::Array(items) => match items.iter().find(|v| !v.is_null()) {
            Some(Value::Object(m)) if m.contains_key("image_id") && m.contains_key("keypoints") => {
                Some(Format::Coco)
            }
            Some(Value::Array(_) | Value::Object(_)) => Some(Format::Mediapipe),
            _ => None,
        },
        _ => None,
    }
}

/// Reads `path` in `format`, or in the format guessed from its content.
pub fn read(path: &Path, o: &ReadOptions) -> Result<Input, Error> {
    let meta = std::fs::metadata(path).map_err(|e| Error::input(path, e.to_string()))?;
    let mut notes = Vec::new();
    let format = o.format;
    let input = if meta.is_dir() {
        if format.is_some_and(|f| f != Format::Openpose) {
            return Err(Error::input(
                path,
                "is a directory; only --format openpose reads directories",
            ));
        }
        if format.is_none() {
            notes.push("format: guessed openpose (a directory)".to_string());
        }
        read_openpose_dir(path, o)?
    } else {
        let text = read_capped(path, MAX_INPUT_BYTES)?;
        if looks_like_csv(path, &text) {
            if format.is_some_and(|f| f != Format::Mediapipe) {
                return Err(Error::input(path, "is CSV; only --format mediapipe reads CSV"));
            }
            if format.is_none() {
                notes.push("format: guessed mediapipe (CSV)".to_string());
            }
            forced_layout(path, read_mediapipe_csv(path, &text, o.image_size)?, o.layout)?
        } else {
            let value = serde_json::from_str(&text)
                .map_err(|e| Error::input(path, format!("invalid JSON: {e}")))?;
            from_value(path, &value, o, &mut notes)?
        }
    };
    finish(path, notes, input)
}

/// Puts the reading notes before the reader's own, and refuses an empty input.
fn finish(path: &Path, mut notes: Vec<String>, mut input: Input) -> Result<Input, Error> {
    notes.append(&mut input.notes);
    input.notes = notes;
    if input.frames.is_empty() {
        return Err(Error::input(path, "no frames"));
    }
    Ok(input)
}

/// Reads a JSON document from standard input (at most [`MAX_INPUT_BYTES`]).
pub fn read_stdin(o: &ReadOptions) -> Result<Input, Error> {
    use std::io::Read;
    let path = Path::new("<stdin>");
    let mut bytes = Vec::new();
    std::io::stdin()
        .take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::input(path, e.to_string()))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(Error::input(path, format!("over the {MAX_INPUT_BYTES}-byte limit")));
    }
    let mut notes = Vec::new();
    let input = match serde_json::from_slice(&bytes) {
        Ok(value) => from_value(path, &value, o, &mut notes)?,
        // Not one document: JSON Lines, one frame per line.
        Err(e) => {
            let text =
                String::from_utf8(bytes).map_err(|_| Error::input(path, "not UTF-8 text"))?;
            if text.lines().filter(|l| !l.trim().is_empty()).count() < 2 {
                return Err(Error::input(path, format!("invalid JSON: {e}")));
            }
            notes.push("format: JSON Lines, one frame per line".to_string());
            read_json_lines(path, &text, o)?
        }
    };
    finish(path, notes, input)
}

/// JSON Lines read whole (for outputs other than a stream): each line one frame
/// in any per-frame shape [`parse_line`] accepts.
fn read_json_lines(path: &Path, text: &str, o: &ReadOptions) -> Result<Input, Error> {
    let mut lines = JsonLines::new(o.layout);
    let mut frames = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let Some(frame) = lines.frame(path, n + 1, line)? else { continue };
        frames.push(frame);
        if frames.len() > MAX_FRAMES {
            return Err(Error::input(path, format!("more than {MAX_FRAMES} frames")));
        }
    }
    let layout = lines.layout.ok_or_else(|| Error::input(path, "no person on any line"))?;
    if layout == Layout::MediaPipe33 {
        return mediapipe_input(path, frames, o.image_size, Vec::new());
    }
    let format = if layout == Layout::OpenPoseBody25
        || layout == Layout::OpenPoseCoco18
        || layout == Layout::OpenPoseBody25B
    {
        Format::Openpose
    } else {
        Format::Coco
    };
    Raw { layout, frames }.into_input(path, format, Vec::new())
}

/// JSON Lines, one line at a time ([`parse_line`] on each), holding the layout
/// the same from line to line.
#[derive(Clone, Copy, Debug, Default)]
pub struct JsonLines {
    /// The layout of the lines so far (`None` until a line shows a person).
    pub layout: Option<Layout>,
    forced: Option<Layout>,
}

impl JsonLines {
    /// A reader whose lines are in `forced` (`--layout`), or in the layout their
    /// shape and count imply.
    pub fn new(forced: Option<Layout>) -> Self {
        Self { layout: None, forced }
    }

    /// Line `number` (1-based): `None` for a blank line, else its frame, `None`
    /// inside when nobody was seen.
    ///
    /// # Errors
    ///
    /// Invalid JSON, a line that is not a frame, or a layout unlike the lines
    /// before it, naming the line.
    pub fn frame(
        &mut self,
        path: &Path,
        number: usize,
        text: &str,
    ) -> Result<Option<Option<Vec<RawKeypoint>>>, Error> {
        if text.trim().is_empty() {
            return Ok(None);
        }
        let what = format!("line {number}");
        let v: Value = serde_json::from_str(text)
            .map_err(|e| Error::input(path, format!("{what}: invalid JSON: {e}")))?;
        let frame = parse_line(path, &what, &v, self.forced)?;
        if let Some((l, _)) = &frame
            && *self.layout.get_or_insert(*l) != *l
        {
            return Err(Error::input(
                path,
                format!("{what}: {} keypoints, unlike the lines before it", l.name()),
            ));
        }
        Ok(Some(frame.map(|(_, k)| k)))
    }
}

/// Reads a parsed document in `format`, or the guessed one (noted).
pub fn from_value(
    path: &Path,
    value: &Value,
    o: &ReadOptions,
    notes: &mut Vec<String>,
) -> Result<Input, Error> {
    let format = match o.format {
        Some(f) => f,
        None => {
            let f = guess(value).ok_or_else(|| {
                Error::input(path, "cannot tell the format from the content; give --format")
            })?;
            notes.push(format!("format: guessed {} from the content", f.name()));
            f
        }
    };
    let input = match format {
        Format::Openpose => {
            let single = ReadOptions { strict: true, ..*o };
            read_openpose_files(path, vec![(path.to_path_buf(), Ok(value.clone()))], &single)
        }
        Format::Coco => read_coco(path, value, o.layout, o.images),
        Format::Mediapipe => read_mediapipe(path, value, o.image_size),
        Format::H36m => read_h36m(path, value),
        Format::G2opose => read_own(path, value, o.layout),
    }?;
    forced_layout(path, input, o.layout)
}

/// Checks `--layout` against what was read: the formats with one fixed layout
/// (MediaPipe, Human3.6M) refuse another; the others honoured it already.
pub fn forced_layout(path: &Path, input: Input, forced: Option<Layout>) -> Result<Input, Error> {
    match forced {
        Some(l) if l != input.layout => Err(Error::input(
            path,
            format!(
                "--layout {}: this {} file is {} ({} keypoints)",
                l.name(),
                input.format.name(),
                input.layout.name(),
                input.layout.keypoint_count()
            ),
        )),
        _ => Ok(input),
    }
}

/// Frames of raw keypoints of one layout, `None` where nobody was seen.
struct Raw {
    layout: Layout,
    frames: Vec<Option<Vec<RawKeypoint>>>,
}

/// One raw detection of a frame that may show several people.
struct RawPerson {
    keypoints: Vec<RawKeypoint>,
    track: Option<i64>,
    score: f64,
}

/// Converts every frame's people to the model's joints.
fn people_of(
    path: &Path,
    layout: Layout,
    raw: Vec<Vec<RawPerson>>,
) -> Result<Vec<Vec<Person>>, Error> {
    raw.into_iter()
        .enumerate()
        .map(|(i, frame)| {
            frame
                .into_iter()
                .map(|p| {
                    let pose = layout
                        .to_pose2(&p.keypoints, HeadPoint::Face)
                        .map_err(|e| Error::input(path, format!("frame {i}: {e}")))?;
                    Ok(Person { pose, track: p.track, score: p.score })
                })
                .collect()
        })
        .collect()
}

impl Raw {
    fn into_input(self, path: &Path, format: Format, names: Vec<String>) -> Result<Input, Error> {
        let frames = self
            .frames
            .iter()
            .enumerate()
            .map(|(i, f)| match f {
                None => Ok(Pose2::default()),
                Some(k) => self
                    .layout
                    .to_pose2(k, HeadPoint::Face)
                    .map_err(|e| Error::input(path, format!("frame {i}: {e}"))),
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Input {
            path: path.to_path_buf(),
            format,
            layout: self.layout,
            frames,
            frame_names: names,
            image_size: None,
            camera: None,
            fps: None,
            notes: Vec::new(),
            stills: false,
            people: Vec::new(),
        })
    }
}

fn number(v: &Value) -> Option<f64> {
    v.as_f64()
}

/// Keypoints from a flat `[x, y, c, x, y, c, ...]` list.
fn triples(values: &[Value], what: &str) -> Result<Vec<RawKeypoint>, String> {
    if !values.len().is_multiple_of(3) {
        return Err(format!(
            "{what}: {} numbers is not a whole number of (x, y, confidence) triples",
            values.len()
        ));
    }
    values
        .chunks(3)
        .enumerate()
        .map(|(i, c)| {
            let n: Option<Vec<f64>> = c.iter().map(number).collect();
            let n =
                n.ok_or_else(|| format!("{what}: keypoint {i} has a value that is not a number"))?;
            keypoint(n[0], n[1], n[2]).map_err(|e| format!("{what}: keypoint {i} {e}"))
        })
        .collect()
}

/// A checked raw keypoint: coordinates of a present keypoint must be finite.
fn keypoint(x: f64, y: f64, confidence: f64) -> Result<RawKeypoint, String> {
    if !confidence.is_finite() {
        return Err("has a non-finite confidence".to_string());
    }
    if confidence > 0.0 && !(x.is_finite() && y.is_finite()) {
        return Err("has a non-finite coordinate".to_string());
    }
    if confidence > 0.0 && (x.abs() > MAX_PIXEL || y.abs() > MAX_PIXEL) {
        return Err(format!("has a coordinate beyond {MAX_PIXEL:e} pixels"));
    }
    Ok(RawKeypoint { x, y, confidence: confidence.max(0.0) })
}

fn layout_for_count(
    count: usize,
    allowed: &[Layout],
    forced: Option<Layout>,
    path: &Path,
    what: &str,
) -> Result<Layout, Error> {
    if let Some(l) = forced {
        return if l.keypoint_count() == count {
            Ok(l)
        } else {
            Err(Error::input(
                path,
                format!(
                    "{what}: {count} keypoints, but --layout {} has {}",
                    l.name(),
                    l.keypoint_count()
                ),
            ))
        };
    }
    allowed.iter().find(|l| l.keypoint_count() == count).copied().ok_or_else(|| {
        let expected: Vec<String> =
            allowed.iter().map(|l| format!("{} ({})", l.keypoint_count(), l.name())).collect();
        Error::input(path, format!("{what}: {count} keypoints, expected {}", expected.join(" or ")))
    })
}

fn read_openpose_dir(dir: &Path, o: &ReadOptions) -> Result<Input, Error> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::input(dir, e.to_string()))?;
    let mut files = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| Error::input(dir, e.to_string()))?;
        let p = entry.path();
        if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) && p.is_file() {
            files.push(p);
            if files.len() > MAX_FRAMES {
                return Err(Error::input(dir, format!("more than {MAX_FRAMES} files")));
            }
        }
    }
    if files.is_empty() {
        return Err(Error::input(dir, "no .json files in the directory"));
    }
    // OpenPose numbers its files with zero padding, so name order is frame order.
    files.sort();
    let docs = files
        .into_iter()
        .map(|p| {
            let v = read_json(&p);
            (p, v)
        })
        .collect();
    read_openpose_files(dir, docs, o)
}

/// OpenPose documents, one per frame: `{"people": [{"pose_keypoints_2d": [...]}]}`.
///
/// A document that cannot be read or is not an OpenPose frame is a gap with a
/// warning naming it, unless `o.strict` (always so for a single file).
fn read_openpose_files(
    path: &Path,
    docs: Vec<(PathBuf, Result<Value, Error>)>,
    o: &ReadOptions,
) -> Result<Input, Error> {
    const ALLOWED: [Layout; 2] = [Layout::OpenPoseBody25, Layout::OpenPoseCoco18];
    let mut layout = None;
    let mut frames = Vec::with_capacity(docs.len());
    let mut names = Vec::with_capacity(docs.len());
    let mut crowded = 0;
    let mut warnings = Vec::new();
    let mut first_error = None;
    let mut everyone = Vec::with_capacity(docs.len());
    for (file, doc) in docs {
        let frame = doc.and_then(|doc| {
            let people = doc
                .get("people")
                .and_then(Value::as_array)
                .ok_or_else(|| Error::input(&file, "no \"people\" list: not an OpenPose file"))?;
            let mut best: Option<(f64, Vec<RawKeypoint>)> = None;
            let mut all = Vec::new();
            for (i, person) in people.iter().enumerate() {
                let what = format!("person {i}");
                let values =
                    person.get("pose_keypoints_2d").and_then(Value::as_array).ok_or_else(|| {
                        Error::input(&file, format!("{what} has no \"pose_keypoints_2d\" list"))
                    })?;
                if values.is_empty() {
                    continue;
                }
                let k = triples(values, &what).map_err(|e| Error::input(&file, e))?;
                // BODY_25 and BODY_25B share a count: BODY_25 unless --layout says.
                let l = layout_for_count(k.len(), &ALLOWED, o.layout, &file, &what)?;
                if *layout.get_or_insert(l) != l {
                    return Err(Error::input(
                        &file,
                        format!(
                            "{} keypoints, but earlier frames have {}",
                            k.len(),
                            layout.map_or(0, Layout::keypoint_count)
                        ),
                    ));
                }
                let score: f64 = k.iter().map(|k| k.confidence).sum();
                all.push(RawPerson {
                    keypoints: k.clone(),
                    track: None,
                    score: score / k.len() as f64,
                });
                if best.as_ref().is_none_or(|(s, _)| score > *s) {
                    best = Some((score, k));
                }
            }
            Ok((all, best.map(|(_, k)| k)))
        });
        match frame {
            Ok((all, k)) => {
                crowded += usize::from(all.len() > 1);
                frames.push(k);
                everyone.push(all);
            }
            Err(e) if !o.strict => {
                warnings
                    .push(format!("warning: {e}; lifted as a gap (--strict makes it an error)"));
                first_error.get_or_insert(e);
                frames.push(None);
                everyone.push(Vec::new());
            }
            Err(e) => return Err(e),
        }
        names.push(file.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned()));
    }
    // Every frame failed: that is no gap but the input's problem.
    let layout = match (layout, first_error) {
        (Some(l), _) => l,
        (None, Some(e)) if frames.iter().all(Option::is_none) && warnings.len() == frames.len() => {
            return Err(e);
        }
        (None, _) => return Err(Error::input(path, "no person in any frame")),
    };
    let misplaced = if layout == Layout::OpenPoseBody25 && o.layout.is_none() {
        misplaced_mid_hip(&frames)
    } else {
        None
    };
    let mut input = Raw { layout, frames }.into_input(path, Format::Openpose, names)?;
    input.people = people_of(path, layout, everyone)?;
    input.notes = warnings;
    if let Some(m) = misplaced {
        input.notes.push(format!(
            "warning: this does not look like BODY_25: its MidHip lies {m:.1} hip widths from the midpoint of its hips (median over frames); if the model was BODY_25B (Pose2Sim), give --layout body25b"
        ));
    }
    if crowded > 0 {
        input.notes.push(format!("{crowded} frame(s) show several people"));
    }
    Ok(input)
}

/// For BODY_25 frames, the median distance of MidHip (8) from the midpoint of
/// RHip (9) and LHip (12), in hip widths, when it is implausible (over 0.5):
/// BODY_25B has an elbow and a wrist at those indices.
fn misplaced_mid_hip(frames: &[Option<Vec<RawKeypoint>>]) -> Option<f64> {
    let mut d: Vec<f64> = frames
        .iter()
        .flatten()
        .filter_map(|k| {
            let [m, r, l] = [k[8], k[9], k[12]];
            if m.confidence <= 0.0 || r.confidence <= 0.0 || l.confidence <= 0.0 {
                return None;
            }
            let width = (r.x - l.x).hypot(r.y - l.y);
            let off = (m.x - 0.5 * (r.x + l.x)).hypot(m.y - 0.5 * (r.y + l.y));
            (width > 1e-6).then(|| off / width)
        })
        .collect();
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    let median = d[d.len() / 2];
    (median > 0.5).then_some(median)
}

/// COCO keypoint results: `[{"image_id", "keypoints": [51 numbers], "score", "track_id"?}]`.
fn read_coco(
    path: &Path,
    value: &Value,
    forced: Option<Layout>,
    images: bool,
) -> Result<Input, Error> {
    const ALLOWED: [Layout; 2] = [Layout::Coco17, Layout::Halpe26];
    let items =
        value.as_array().ok_or_else(|| Error::input(path, "expected a JSON list of detections"))?;
    struct Det {
        image: String,
        numeric: Option<u64>,
        score: f64,
        track: Option<i64>,
        keypoints: Vec<RawKeypoint>,
    }
    let mut dets = Vec::with_capacity(items.len());
    let mut layout = None;
    for (i, item) in items.iter().enumerate() {
        let what = format!("detection {i}");
        let image = item
            .get("image_id")
            .ok_or_else(|| Error::input(path, format!("{what} has no image_id")))?;
        let (image, numeric) = match image {
            Value::Number(n) => (n.to_string(), n.as_u64()),
            Value::String(s) => (s.clone(), None),
            _ => {
                return Err(Error::input(
                    path,
                    format!("{what}: image_id is neither a number nor a string"),
                ));
            }
        };
        let values = item
            .get("keypoints")
            .and_then(Value::as_array)
            .ok_or_else(|| Error::input(path, format!("{what} has no \"keypoints\" list")))?;
        let keypoints = triples(values, &what).map_err(|e| Error::input(path, e))?;
        let l = layout_for_count(keypoints.len(), &ALLOWED, forced, path, &what)?;
        if *layout.get_or_insert(l) != l {
            return Err(Error::input(
                path,
                format!(
                    "{what} has {} keypoints, unlike the detections before it",
                    keypoints.len()
                ),
            ));
        }
        let score = match item.get("score") {
            None => keypoints.iter().map(|k| k.confidence).sum::<f64>() / keypoints.len() as f64,
            Some(s) => number(s).filter(|s| s.is_finite()).ok_or_else(|| {
                Error::input(path, format!("{what}: score is not a finite number"))
            })?,
        };
        let track = item.get("track_id").or_else(|| item.get("idx")).and_then(Value::as_i64);
        dets.push(Det { image, numeric, score, track, keypoints });
    }
    let layout = layout.ok_or_else(|| Error::input(path, "no detections"))?;
    // Frames in image order: numerically when every id is a number.
    let numeric = dets.iter().all(|d| d.numeric.is_some());
    dets.sort_by(|a, b| {
        let by_image =
            if numeric { a.numeric.cmp(&b.numeric) } else { natural_cmp(&a.image, &b.image) };
        by_image.then(b.score.total_cmp(&a.score))
    });
    let ids: Vec<u64> = dets.iter().filter_map(|d| d.numeric).collect();
    if images || (numeric && are_stills(&ids)) {
        // Unrelated images: every detection is a frame of its own, lifted alone.
        let count = dets.chunk_by(|a, b| a.image == b.image).count();
        let names = dets.iter().map(|d| d.image.clone()).collect();
        let frames = dets.iter().map(|d| Some(d.keypoints.clone())).collect();
        let mut input = Raw { layout, frames }.into_input(path, Format::Coco, names)?;
        input.stills = true;
        input.notes.push(format!(
            "still images{}: {} detection(s) in {count} image(s), each lifted on its own from default proportions",
            if images { "" } else { " (the image ids are not a frame sequence; --images says so explicitly)" },
            input.frames.len()
        ));
        return Ok(input);
    }
    let mut notes = Vec::new();
    // With track ids, follow the track seen in the most images.
    let track = {
        let mut tracks: Vec<i64> = dets.iter().filter_map(|d| d.track).collect();
        tracks.sort_unstable();
        let mut best: Option<(usize, i64)> = None;
        for chunk in tracks.chunk_by(|a, b| a == b) {
            if best.is_none_or(|(n, _)| chunk.len() > n) {
                best = Some((chunk.len(), chunk[0]));
            }
        }
        best.map(|(_, t)| t)
    };
    let mut crowded = 0;
    let mut frames = Vec::new();
    let mut names = Vec::new();
    let mut everyone = Vec::new();
    for group in dets.chunk_by(|a, b| a.image == b.image) {
        if group.len() > 1 {
            crowded += 1;
        }
        everyone.push(
            group
                .iter()
                .map(|d| RawPerson {
                    keypoints: d.keypoints.clone(),
                    track: d.track,
                    score: d.score,
                })
                .collect(),
        );
        let best = group
            .iter()
            .filter(|d| track.is_none() || d.track == track)
            .max_by(|a, b| a.score.total_cmp(&b.score));
        frames.push(best.map(|d| d.keypoints.clone()));
        names.push(group[0].image.clone());
    }
    if crowded > 0 {
        notes.push(format!("{crowded} image(s) show several people"));
    }
    let mut input = Raw { layout, frames }.into_input(path, Format::Coco, names)?;
    input.people = people_of(path, layout, everyone)?;
    input.notes = notes;
    Ok(input)
}

/// Orders names as people read them: runs of digits by their value, so that
/// AlphaPose's `2.jpg` comes before `10.jpg`; the rest by character.
pub fn natural_cmp(a: &str, b: &str) -> std::cmp::Ordering {
    use std::cmp::Ordering;
    let (mut x, mut y) = (a.as_bytes(), b.as_bytes());
    loop {
        match (x.first(), y.first()) {
            (None, None) => return a.cmp(b),
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(p), Some(q)) if p.is_ascii_digit() && q.is_ascii_digit() => {
                let run = |s: &[u8]| s.iter().take_while(|c| c.is_ascii_digit()).count();
                let (m, n) = (run(x), run(y));
                let trim = |s: &[u8]| {
                    let z = s.iter().take_while(|c| **c == b'0').count();
                    s[z.min(s.len())..].to_vec()
                };
                let (dx, dy) = (trim(&x[..m]), trim(&y[..n]));
                let by_value = dx.len().cmp(&dy.len()).then_with(|| dx.cmp(&dy));
                if by_value != Ordering::Equal {
                    return by_value;
                }
                (x, y) = (&x[m..], &y[n..]);
            }
            (Some(p), Some(q)) => {
                if p != q {
                    return p.cmp(q);
                }
                (x, y) = (&x[1..], &y[1..]);
            }
        }
    }
}

/// Whether sorted numeric image ids look like unrelated images rather than the
/// frames of a video: a video's ids advance by one step (1, or 5 for every fifth
/// frame) nearly always, so they are stills when under half of the steps equal
/// the most common one, when that step is over 10, or when there is one image.
fn are_stills(ids: &[u64]) -> bool {
    let mut unique = ids.to_vec();
    unique.dedup();
    if unique.len() < 2 {
        return true;
    }
    let mut steps: Vec<u64> = unique.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_unstable();
    let (mut mode, mut best) = (steps[0], 0);
    for run in steps.chunk_by(|a, b| a == b) {
        if run.len() > best {
            (mode, best) = (run[0], run.len());
        }
    }
    mode > 10 || 2 * best < steps.len()
}

/// MediaPipe Pose landmarks.
///
/// The document is a list of frames or `{"image_size": [w, h], "fps"?: f, "frames": [...]}`;
/// a frame is a list of 33 landmarks, or `{"landmarks": [...]}` (also
/// `pose_landmarks`), or `null` / `[]` when nobody was seen. A landmark is
/// `{"x", "y", "z"?, "visibility"?}` or `[x, y, z?, visibility?]`. Coordinates
/// are normalized (MediaPipe's default) when every one lies in `[-1, 2]`, and
/// then need the image size.
fn read_mediapipe(
    path: &Path,
    value: &Value,
    image_size: Option<(u32, u32)>,
) -> Result<Input, Error> {
    let (frames_value, file_size) = match value {
        Value::Array(a) => (a.as_slice(), None),
        Value::Object(m) => (
            m.get("frames")
                .and_then(Value::as_array)
                .map(Vec::as_slice)
                .ok_or_else(|| Error::input(path, "expected a \"frames\" list"))?,
            m.get("image_size").map(|s| image_size_of(path, s)).transpose()?,
        ),
        _ => return Err(Error::input(path, "expected a list of frames")),
    };
    let frames = frames_value
        .iter()
        .enumerate()
        .map(|(i, f)| mediapipe_frame(path, &format!("frame {i}"), f))
        .collect::<Result<Vec<_>, _>>()?;
    let mut input = mediapipe_input(path, frames, image_size.or(file_size), Vec::new())?;
    input.fps = fps_of(path, value.get("fps"))?;
    Ok(input)
}

/// MediaPipe frames read from JSON or CSV: normalized coordinates scaled to
/// pixels, when every present one lies in `[-1, 2]`.
/// One MediaPipe frame: 33 landmarks (`{x, y, z?, visibility?}` or `[x, y, z?,
/// visibility?]`), or `{"landmarks": [...]}`; `None` for `null`, `[]` or no
/// landmarks. `what` names the frame in errors.
pub fn mediapipe_frame(
    path: &Path,
    what: &str,
    f: &Value,
) -> Result<Option<Vec<RawKeypoint>>, Error> {
    let landmarks = match f {
        Value::Null => None,
        Value::Array(a) => Some(a),
        Value::Object(m) => match m.get("landmarks").or_else(|| m.get("pose_landmarks")) {
            Some(Value::Array(a)) => Some(a),
            Some(Value::Null) | None => None,
            Some(_) => {
                return Err(Error::input(path, format!("{what}: landmarks are not a list")));
            }
        },
        _ => {
            return Err(Error::input(path, format!("{what}: expected a list of landmarks")));
        }
    };
    let Some(landmarks) = landmarks.filter(|l| !l.is_empty()) else {
        return Ok(None);
    };
    if landmarks.len() != 33 {
        return Err(Error::input(
            path,
            format!("{what}: {} landmarks, expected 33 (MediaPipe Pose)", landmarks.len()),
        ));
    }
    let k = landmarks
        .iter()
        .enumerate()
        .map(|(j, l)| {
            let get = |key: &str, index: usize| match l {
                Value::Object(m) => m.get(key).map(number),
                Value::Array(a) => a.get(index).map(number),
                _ => Some(None),
            };
            let x = get("x", 0).flatten();
            let y = get("y", 1).flatten();
            let (Some(x), Some(y)) = (x, y) else {
                return Err(Error::input(
                    path,
                    format!("{what}: landmark {j} has no numeric x and y"),
                ));
            };
            let visibility = match get("visibility", 3) {
                None => 1.0,
                Some(Some(v)) => v,
                Some(None) => {
                    return Err(Error::input(
                        path,
                        format!("{what}: landmark {j}: visibility is not a number"),
                    ));
                }
            };
            keypoint(x, y, visibility)
                .map_err(|e| Error::input(path, format!("{what}: landmark {j} {e}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Some(k))
}

/// Whether MediaPipe coordinates are normalized: every present one lies in
/// `[-1, 2]` (MediaPipe's own output is [0, 1] with small overshoots; a real
/// image never has every pixel coordinate below 2).
pub fn are_normalized<'a>(keypoints: impl IntoIterator<Item = &'a RawKeypoint>) -> bool {
    keypoints
        .into_iter()
        .filter(|k| k.confidence > 0.0)
        .all(|k| (-1.0..=2.0).contains(&k.x) && (-1.0..=2.0).contains(&k.y))
}

fn mediapipe_input(
    path: &Path,
    mut frames: Vec<Option<Vec<RawKeypoint>>>,
    size: Option<(u32, u32)>,
    names: Vec<String>,
) -> Result<Input, Error> {
    let normalized = are_normalized(frames.iter().flatten().flatten());
    let mut notes = Vec::new();
    if normalized {
        let (w, h) = size.ok_or_else(|| {
            Error::input(
                path,
                "landmarks are normalized (0-1); give --image-size WxH to turn them into pixels",
            )
        })?;
        for k in frames.iter_mut().flatten().flatten() {
            k.x *= f64::from(w);
            k.y *= f64::from(h);
        }
        notes.push(format!("landmarks are normalized: scaled to {w}x{h} pixels"));
    }
    let mut input =
        Raw { layout: Layout::MediaPipe33, frames }.into_input(path, Format::Mediapipe, names)?;
    input.image_size = size;
    input.notes = notes;
    Ok(input)
}

/// Whether a file is CSV rather than JSON: by its extension, else by its first
/// non-blank character (JSON starts with `{` or `[`).
fn looks_like_csv(path: &Path, text: &str) -> bool {
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
        return true;
    }
    let first = text.trim_start_matches('\u{feff}').trim_start().chars().next();
    !matches!(first, Some('{' | '[') | None) && text.lines().next().is_some_and(|l| l.contains(','))
}

/// MediaPipe Pose landmarks written to CSV, in the three layouts people use,
/// told apart by the header (docs/cli.md):
///
/// - the Tasks API's wide rows: `frame_number,timestamp,landmark_0_x,landmark_0_y,
///   landmark_0_z,landmark_0_visibility,landmark_0_presence,...`;
/// - the legacy wide rows: `frame,L0_x,L0_y,L0_z,L0_visibility,...`;
/// - the long layout: `frame,landmark,x,y,z,visibility`, one row per landmark.
///
/// An empty x or y is a landmark not seen, a row (or frame) with none is
/// nobody, and frame numbers missing between the first and the last are gaps.
fn read_mediapipe_csv(
    path: &Path,
    text: &str,
    image_size: Option<(u32, u32)>,
) -> Result<Input, Error> {
    const N: usize = 33;
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.trim_start_matches('\u{feff}').as_bytes());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| Error::input(path, format!("CSV header: {e}")))?
        .iter()
        .map(str::to_ascii_lowercase)
        .collect();
    let column = |names: &[String]| names.iter().find_map(|n| header.iter().position(|h| h == n));
    let named = |n: &[&str]| column(&n.iter().map(|s| (*s).to_string()).collect::<Vec<_>>());
    let frame_col = named(&["frame_number", "frame", "frame_index", "frame_id", "frame_idx"]);
    let time_col = named(&["timestamp", "timestamp_ms", "time_ms"]);
    // Per landmark: the x, y and visibility columns of a wide layout.
    let wide: Vec<Option<[Option<usize>; 3]>> = (0..N)
        .map(|j| {
            let find = |axis: &str| {
                column(&[
                    format!("landmark_{j}_{axis}"),
                    format!("l{j}_{axis}"),
                    format!("{j}_{axis}"),
                ])
            };
            match (find("x"), find("y")) {
                (Some(x), Some(y)) => Some([Some(x), Some(y), find("visibility")]),
                _ => None,
            }
        })
        .collect();
    let long =
        (named(&["landmark", "landmark_id", "landmark_index"]), named(&["x"]), named(&["y"]));
    enum Shape {
        Wide(Vec<[Option<usize>; 3]>),
        Long { landmark: usize, x: usize, y: usize, visibility: Option<usize> },
    }
    let shape = if wide.iter().all(Option::is_some) {
        Shape::Wide(wide.into_iter().flatten().collect())
    } else if let (Some(landmark), Some(x), Some(y)) = long {
        Shape::Long { landmark, x, y, visibility: named(&["visibility"]) }
    } else {
        return Err(Error::input(
            path,
            "CSV header is not MediaPipe Pose: expected landmark_0_x ... landmark_32_y, L0_x ... L32_y, or frame,landmark,x,y columns",
        ));
    };
    let field = |row: &csv::StringRecord, c: Option<usize>, line: u64, what: &str| match c
        .and_then(|c| row.get(c))
        .filter(|v| !v.is_empty())
    {
        None => Ok(None),
        Some(v) => v
            .parse::<f64>()
            .map(Some)
            .map_err(|_| Error::input(path, format!("line {line}: {what} {v:?} is not a number"))),
    };
    // Frame number -> landmarks (x, y, confidence), and the first timestamp.
    let mut by_frame: std::collections::BTreeMap<i64, (Vec<Option<RawKeypoint>>, Option<f64>)> =
        std::collections::BTreeMap::new();
    let mut duplicates = 0usize;
    for (k, row) in reader.records().enumerate() {
        let row = row.map_err(|e| Error::input(path, format!("CSV: {e}")))?;
        let line = row.position().map_or(k as u64 + 2, csv::Position::line);
        if row.iter().all(str::is_empty) {
            continue;
        }
        let frame = match field(&row, frame_col, line, "frame")? {
            Some(f) if f.fract() == 0.0 && f.abs() < 1e15 => f as i64,
            Some(f) => {
                return Err(Error::input(
                    path,
                    format!("line {line}: frame {f} is not a whole number"),
                ));
            }
            None if frame_col.is_none() => k as i64,
            None => return Err(Error::input(path, format!("line {line}: no frame number"))),
        };
        let time = field(&row, time_col, line, "timestamp")?;
        let point = |x: Option<f64>, y: Option<f64>, v: Option<f64>, j: usize| match (x, y) {
            (Some(x), Some(y)) => keypoint(x, y, v.unwrap_or(1.0))
                .map(Some)
                .map_err(|e| Error::input(path, format!("line {line}: landmark {j} {e}"))),
            _ => Ok(None),
        };
        match &shape {
            Shape::Wide(cols) => {
                let mut marks = Vec::with_capacity(N);
                for (j, [x, y, v]) in cols.iter().enumerate() {
                    let x = field(&row, *x, line, "x")?;
                    let y = field(&row, *y, line, "y")?;
                    let v = field(&row, *v, line, "visibility")?;
                    marks.push(point(x, y, v, j)?);
                }
                if by_frame.contains_key(&frame) {
                    duplicates += 1;
                    continue;
                }
                by_frame.insert(frame, (marks, time));
            }
            Shape::Long { landmark, x, y, visibility } => {
                let j = field(&row, Some(*landmark), line, "landmark")?
                    .filter(|j| j.fract() == 0.0 && (0.0..N as f64).contains(j))
                    .ok_or_else(|| {
                        Error::input(path, format!("line {line}: landmark must be 0-32"))
                    })? as usize;
                let p = point(
                    field(&row, Some(*x), line, "x")?,
                    field(&row, Some(*y), line, "y")?,
                    field(&row, *visibility, line, "visibility")?,
                    j,
                )?;
                let entry = by_frame.entry(frame).or_insert_with(|| (vec![None; N], time));
                if entry.0[j].is_some() {
                    duplicates += 1;
                }
                entry.0[j] = entry.0[j].or(p);
            }
        }
    }
    let (Some(&first), Some(&last)) = (by_frame.keys().next(), by_frame.keys().next_back()) else {
        return Err(Error::input(path, "no rows"));
    };
    if (last - first) as u128 >= MAX_FRAMES as u128 {
        return Err(Error::input(path, format!("frames {first} to {last}: over {MAX_FRAMES}")));
    }
    let mut frames = Vec::with_capacity((last - first + 1) as usize);
    let mut names = Vec::with_capacity(frames.capacity());
    let mut times = Vec::new();
    for n in first..=last {
        names.push(n.to_string());
        match by_frame.get(&n) {
            Some((marks, t)) if marks.iter().any(Option::is_some) => {
                let zero = RawKeypoint { x: 0.0, y: 0.0, confidence: 0.0 };
                frames.push(Some(marks.iter().map(|m| m.unwrap_or(zero)).collect()));
                if let Some(t) = t {
                    times.push((n, *t));
                }
            }
            _ => frames.push(None),
        }
    }
    let mut input = mediapipe_input(path, frames, image_size, names)?;
    // Timestamps (the Tasks API writes milliseconds) give the frame rate.
    let mut steps: Vec<f64> = times
        .windows(2)
        .filter(|w| w[1].1 > w[0].1)
        .map(|w| (w[1].1 - w[0].1) / (w[1].0 - w[0].0) as f64)
        .collect();
    if !steps.is_empty() {
        steps.sort_by(f64::total_cmp);
        let step = steps[steps.len() / 2];
        let (fps, unit) =
            if step >= 1.0 { (1000.0 / step, "milliseconds") } else { (1.0 / step, "seconds") };
        if fps.is_finite() && fps > 0.0 {
            input.fps = Some(fps);
            input
                .notes
                .push(format!("{fps:.2} frames per second from the timestamps (read as {unit})"));
        }
    }
    let nobody = input.frames.iter().filter(|f| f.detected() == 0).count();
    input.notes.insert(
        0,
        format!(
            "MediaPipe CSV: {} frames ({first} to {last}), {nobody} without a person",
            input.frames.len()
        ),
    );
    if duplicates > 0 {
        input.notes.push(format!(
            "{duplicates} repeated row(s) ignored (the first of each frame and landmark is kept)"
        ));
    }
    Ok(input)
}

fn image_size_of(path: &Path, v: &Value) -> Result<(u32, u32), Error> {
    let bad = || Error::input(path, "image_size must be [width, height], positive whole pixels");
    let a = v.as_array().filter(|a| a.len() == 2).ok_or_else(bad)?;
    let dim = |v: &Value| {
        v.as_u64().and_then(|n| u32::try_from(n).ok()).filter(|&n| n > 0).ok_or_else(bad)
    };
    Ok((dim(&a[0])?, dim(&a[1])?))
}

fn fps_of(path: &Path, v: Option<&Value>) -> Result<Option<f64>, Error> {
    v.map(|v| {
        number(v)
            .filter(|f| f.is_finite() && *f > 0.0)
            .ok_or_else(|| Error::input(path, "fps must be a positive number"))
    })
    .transpose()
}

/// A Human3.6M Stacked Hourglass detection file. Its camera comes from the
/// dataset's `cameras.json` two levels up, when it is there.
fn read_h36m(path: &Path, value: &Value) -> Result<Input, Error> {
    let rows = value.get("keypoints_px").and_then(Value::as_array).ok_or_else(|| {
        Error::input(path, "no \"keypoints_px\" list: not an h36m-sh-detections-v1 file")
    })?;
    let mut frames = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let row =
            row.as_array().ok_or_else(|| Error::input(path, format!("row {i} is not a list")))?;
        if row.len() != 32 {
            return Err(Error::input(
                path,
                format!("row {i} has {} numbers, expected 32 (16 joints x 2)", row.len()),
            ));
        }
        let k = row
            .chunks(2)
            .enumerate()
            .map(|(j, c)| match (number(&c[0]), number(&c[1])) {
                (Some(x), Some(y)) => {
                    keypoint(x, y, 1.0).map_err(|e| format!("row {i}: joint {j} {e}"))
                }
                _ => Err(format!("row {i}: joint {j} is not a number")),
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| Error::input(path, e))?;
        frames.push(Some(k));
    }
    let mut input = Raw { layout: Layout::StackedHourglass16, frames }.into_input(
        path,
        Format::H36m,
        Vec::new(),
    )?;
    input.image_size = value.get("image_size").map(|s| image_size_of(path, s)).transpose()?;
    input.fps = fps_of(path, value.get("fps"))?;
    let subject = value.get("subject").and_then(Value::as_str);
    let camera_id = value.get("camera_id").and_then(Value::as_str);
    let root = path.parent().and_then(Path::parent);
    if let (Some(subject), Some(id), Some(root)) = (subject, camera_id, root)
        && root.join("cameras.json").is_file()
    {
        let dataset = eval::h36m::Dataset::open(root)
            .map_err(|e| Error::input(&root.join("cameras.json"), e.to_string()))?;
        let cameras = dataset
            .cameras(subject)
            .map_err(|e| Error::input(&root.join("cameras.json"), e.to_string()))?;
        if let Some(c) = cameras.into_iter().find(|c| c.id == id) {
            input.camera = Some(c.camera);
            input.notes.push(format!(
                "camera {id} of {subject} from {}",
                root.join("cameras.json").display()
            ));
        }
    }
    Ok(input)
}

/// The project's own format:
///
/// ```json
/// {"format": "g2opose-keypoints-v1", "layout": "coco17", "image_size": [1920, 1080],
///  "fps": 30, "camera": {"fx": ..., ...}, "frames": [[[x, y, c], ...], null, ...]}
/// ```
///
/// `layout` is one of `g2opose15 coco17 body25 coco18 mediapipe33 halpe26 h36m17
/// sh16`; `image_size`, `fps` and `camera` are optional; a `null` frame saw nobody.
fn read_own(path: &Path, value: &Value, forced: Option<Layout>) -> Result<Input, Error> {
    if value.get("format").and_then(Value::as_str) != Some(OWN_FORMAT) {
        return Err(Error::input(path, format!("\"format\" must be \"{OWN_FORMAT}\"")));
    }
    let tag = value
        .get("layout")
        .and_then(Value::as_str)
        .ok_or_else(|| Error::input(path, "no \"layout\""))?;
    let layout = parse_layout(tag).map_err(|e| Error::input(path, e))?;
    let layout = match forced {
        Some(l) if l.keypoint_count() != layout.keypoint_count() => {
            return Err(Error::input(
                path,
                format!(
                    "--layout {} has {} keypoints, the file's {} has {}",
                    l.name(),
                    l.keypoint_count(),
                    layout.name(),
                    layout.keypoint_count()
                ),
            ));
        }
        Some(l) => l,
        None => layout,
    };
    let list = value
        .get("frames")
        .and_then(Value::as_array)
        .ok_or_else(|| Error::input(path, "no \"frames\" list"))?;
    let mut frames = Vec::with_capacity(list.len());
    for (i, f) in list.iter().enumerate() {
        match f {
            Value::Null => frames.push(None),
            Value::Array(points) => {
                if points.len() != layout.keypoint_count() {
                    return Err(Error::input(
                        path,
                        format!(
                            "frame {i}: {} keypoints, expected {} ({})",
                            points.len(),
                            layout.keypoint_count(),
                            layout.name()
                        ),
                    ));
                }
                let k = points
                    .iter()
                    .enumerate()
                    .map(|(j, p)| {
                        let n: Option<Vec<f64>> = p
                            .as_array()
                            .filter(|a| a.len() == 3)
                            .and_then(|a| a.iter().map(number).collect());
                        let n = n.ok_or_else(|| {
                            format!("frame {i}: keypoint {j} is not [x, y, confidence]")
                        })?;
                        keypoint(n[0], n[1], n[2])
                            .map_err(|e| format!("frame {i}: keypoint {j} {e}"))
                    })
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| Error::input(path, e))?;
                frames.push(Some(k));
            }
            _ => {
                return Err(Error::input(
                    path,
                    format!("frame {i}: expected a list of keypoints or null"),
                ));
            }
        }
    }
    let mut input = Raw { layout, frames }.into_input(path, Format::G2opose, Vec::new())?;
    input.image_size = value.get("image_size").map(|s| image_size_of(path, s)).transpose()?;
    input.fps = fps_of(path, value.get("fps"))?;
    if let Some(c) = value.get("camera").filter(|c| !c.is_null()) {
        let file: CameraFile = serde_json::from_value(c.clone())
            .map_err(|e| Error::input(path, format!("camera: {e}")))?;
        input.camera = Some(file.to_camera(path)?);
    }
    Ok(input)
}

/// One line's frame: the keypoints of one person in `layout`, or nobody.
///
/// Accepted per line: an OpenPose frame (`{"people": [...]}`, the person with the
/// highest total confidence), a COCO detection (`{"keypoints": [x, y, v, ...]}`,
/// COCO-17 or Halpe-26 by count), our own `{"layout": NAME, "keypoints": [[x, y,
/// c], ...]}`, a MediaPipe frame (33 landmarks, or `{"landmarks": [...]}`), and
/// `null` or `[]` for nobody.
pub fn parse_line(
    path: &Path,
    what: &str,
    v: &Value,
    forced: Option<Layout>,
) -> Result<Option<(Layout, Vec<RawKeypoint>)>, Error> {
    if let Some(people) = v.get("people").and_then(Value::as_array) {
        const ALLOWED: [Layout; 2] = [Layout::OpenPoseBody25, Layout::OpenPoseCoco18];
        let mut best: Option<(f64, Layout, Vec<RawKeypoint>)> = None;
        for (i, person) in people.iter().enumerate() {
            let Some(values) = person.get("pose_keypoints_2d").and_then(Value::as_array) else {
                return Err(Error::input(
                    path,
                    format!("{what}: person {i} has no pose_keypoints_2d"),
                ));
            };
            if values.is_empty() {
                continue;
            }
            let who = format!("{what}: person {i}");
            let k = triples(values, &who).map_err(|e| Error::input(path, e))?;
            let l = layout_for_count(k.len(), &ALLOWED, forced, path, &who)?;
            let score: f64 = k.iter().map(|k| k.confidence).sum();
            if best.as_ref().is_none_or(|(s, _, _)| score > *s) {
                best = Some((score, l, k));
            }
        }
        return Ok(best.map(|(_, l, k)| (l, k)));
    }
    match v {
        Value::Null => Ok(None),
        Value::Array(a) if a.is_empty() => Ok(None),
        Value::Object(m) if m.contains_key("keypoints") => {
            let list = m["keypoints"]
                .as_array()
                .ok_or_else(|| Error::input(path, format!("{what}: keypoints is not a list")))?;
            if let Some(tag) = m.get("layout").and_then(Value::as_str) {
                let layout = forced
                    .map_or_else(|| parse_layout(tag), Ok)
                    .map_err(|e| Error::input(path, format!("{what}: {e}")))?;
                let flat: Vec<Value> = list
                    .iter()
                    .map(|p| p.as_array().filter(|a| a.len() == 3).cloned())
                    .collect::<Option<Vec<_>>>()
                    .ok_or_else(|| {
                        Error::input(
                            path,
                            format!("{what}: keypoints must be [x, y, confidence] triples"),
                        )
                    })?
                    .into_iter()
                    .flatten()
                    .collect();
                let k = triples(&flat, what).map_err(|e| Error::input(path, e))?;
                let l = layout_for_count(k.len(), &[layout], Some(layout), path, what)?;
                return Ok(Some((l, k)));
            }
            const ALLOWED: [Layout; 2] = [Layout::Coco17, Layout::Halpe26];
            let k = triples(list, what).map_err(|e| Error::input(path, e))?;
            let l = layout_for_count(k.len(), &ALLOWED, forced, path, what)?;
            Ok(Some((l, k)))
        }
        _ => {
            let k = mediapipe_frame(path, what, v)?;
            Ok(k.map(|k| (Layout::MediaPipe33, k)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;
    use proptest::prelude::*;
    use skeleton::Joint;

    fn own_doc() -> String {
        let frame: Vec<String> =
            (0..15).map(|j| format!("[{}, {}, 0.9]", 400 + 10 * j, 300 + 20 * j)).collect();
        format!(
            "{{\"format\": \"{OWN_FORMAT}\", \"layout\": \"g2opose15\", \"image_size\": [1000, 800], \"frames\": [[{}], null]}}",
            frame.join(", ")
        )
    }

    fn parse_any(text: &str) -> Result<Input, Error> {
        let path = Path::new("fuzz.json");
        let value: Value =
            serde_json::from_str(text).map_err(|e| Error::input(path, e.to_string()))?;
        let mut notes = Vec::new();
        // Every reader, whatever the document.
        for f in [Format::Openpose, Format::Coco, Format::Mediapipe, Format::H36m, Format::G2opose]
        {
            let o = ReadOptions {
                format: Some(f),
                image_size: Some((640, 480)),
                ..ReadOptions::default()
            };
            let _ = from_value(path, &value, &o, &mut notes);
        }
        from_value(path, &value, &ReadOptions::default(), &mut notes)
    }

    #[test]
    fn the_own_format_reads_back() {
        let input = parse_any(&own_doc()).unwrap();
        assert_eq!(input.format, Format::G2opose);
        assert_eq!(input.frames.len(), 2);
        assert_eq!(input.frames[0].detected(), 15);
        assert_eq!(input.frames[1].detected(), 0);
        assert_eq!(input.image_size, Some((1000, 800)));
        assert_eq!(input.frames[0].get(Joint::Neck).unwrap().pixel(), Point2::new(410.0, 320.0));
    }

    #[test]
    fn names_sort_by_their_numbers() {
        let mut names =
            ["10.jpg", "2.jpg", "1.jpg", "frame_010.png", "frame_9.png", "0.jpg", "b", "a"];
        names.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(
            names,
            ["0.jpg", "1.jpg", "2.jpg", "10.jpg", "a", "b", "frame_9.png", "frame_010.png"]
        );
    }

    proptest::proptest! {
        #[test]
        fn natural_order_is_numeric_order_for_numbered_names(a in 0u32..100_000, b in 0u32..100_000) {
            proptest::prop_assert_eq!(natural_cmp(&format!("{a}.jpg"), &format!("{b}.jpg")), a.cmp(&b));
            if a != b {
                proptest::prop_assert_eq!(natural_cmp(&format!("img_{a:06}"), &format!("img_{b}")).is_lt(), a < b);
            }
        }
    }

    #[test]
    fn formats_are_guessed_from_content() {
        let cases = [
            (r#"{"people": []}"#, Some(Format::Openpose)),
            (r#"[{"image_id": 1, "keypoints": []}]"#, Some(Format::Coco)),
            (r#"[[{"x": 0.5, "y": 0.5}]]"#, Some(Format::Mediapipe)),
            (r#"{"frames": []}"#, Some(Format::Mediapipe)),
            (r#"{"format": "h36m-sh-detections-v1"}"#, Some(Format::H36m)),
            (r#"{"format": "g2opose-keypoints-v1"}"#, Some(Format::G2opose)),
            (r#"{"a": 1}"#, None),
            ("3", None),
        ];
        for (text, want) in cases {
            assert_eq!(guess(&serde_json::from_str(text).unwrap()), want, "{text}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Any text: Ok or a one-line Err naming the file, never a panic.
        #[test]
        fn any_text_is_read_or_refused(text in "\\PC{0,200}") {
            if let Err(e) = parse_any(&text) {
                let e = e.to_string();
                prop_assert!(e.starts_with("fuzz.json: ") && !e.contains('\n'), "{e}");
            }
        }

        /// Valid documents with bytes changed, cut or repeated.
        #[test]
        fn mutated_documents_are_read_or_refused(
            at in 0usize..400,
            cut in 0usize..400,
            byte in proptest::sample::select(b"0123456789-.e,[]{}\":nul ".to_vec()),
        ) {
            let doc = own_doc();
            let mut bytes = doc.into_bytes();
            let at = at % bytes.len();
            bytes[at] = byte;
            bytes.truncate(bytes.len() - cut % bytes.len());
            if let Ok(text) = String::from_utf8(bytes)
                && let Err(e) = parse_any(&text)
            {
                prop_assert!(!e.to_string().contains('\n'));
            }
        }

        /// Documents of the right shape with arbitrary numbers: every
        /// accepted keypoint is finite and within the pixel limit.
        #[test]
        fn accepted_numbers_are_sane(values in proptest::collection::vec(proptest::num::f64::ANY, 45)) {
            let frame: Vec<String> = values.chunks(3).map(|c| format!("[{:e}, {:e}, {:e}]", c[0], c[1], c[2])).collect();
            let text = format!("{{\"format\": \"{OWN_FORMAT}\", \"layout\": \"g2opose15\", \"frames\": [[{}]]}}", frame.join(","));
            if let Ok(input) = parse_any(&text) {
                for k in input.frames[0].joints.iter().flatten() {
                    prop_assert!(k.pixel().x.abs() <= MAX_PIXEL && k.pixel().y.abs() <= MAX_PIXEL);
                    prop_assert!(k.confidence().is_finite() && k.confidence() > 0.0);
                }
            }
        }
    }
}

#[cfg(test)]
mod line_tests {
    use super::*;

    fn parse(text: &str) -> Result<Option<(Layout, Vec<RawKeypoint>)>, Error> {
        parse_line(Path::new("<stdin>"), "line 1", &serde_json::from_str(text).unwrap(), None)
    }

    fn flat(n: usize) -> String {
        let v: Vec<String> = (0..n).map(|i| format!("{}, {}, 0.9", 10 + i, 20 + i)).collect();
        v.join(", ")
    }

    #[test]
    fn every_per_frame_shape_is_read_with_its_layout() {
        let op = format!(r#"{{"people": [{{"pose_keypoints_2d": [{}]}}]}}"#, flat(25));
        assert_eq!(parse(&op).unwrap().unwrap().0, Layout::OpenPoseBody25);
        let coco = format!(r#"{{"image_id": 3, "keypoints": [{}]}}"#, flat(17));
        assert_eq!(parse(&coco).unwrap().unwrap().0, Layout::Coco17);
        let halpe = format!(r#"{{"keypoints": [{}]}}"#, flat(26));
        assert_eq!(parse(&halpe).unwrap().unwrap().0, Layout::Halpe26);
        let own: Vec<String> = (0..15).map(|i| format!("[{i}, {i}, 1]")).collect();
        let own = format!(r#"{{"layout": "g2opose15", "keypoints": [{}]}}"#, own.join(","));
        let (l, k) = parse(&own).unwrap().unwrap();
        assert_eq!((l, k.len(), k[3].x), (Layout::Model15, 15, 3.0));
        let mp: Vec<String> = (0..33).map(|i| format!(r#"{{"x": {i}, "y": 5}}"#)).collect();
        assert_eq!(parse(&format!("[{}]", mp.join(","))).unwrap().unwrap().0, Layout::MediaPipe33);
        for nobody in ["null", "[]", r#"{"people": []}"#, r#"{"landmarks": null}"#] {
            assert!(parse(nobody).unwrap().is_none(), "{nobody}");
        }
    }

    #[test]
    fn wrong_frames_say_which_line_and_why() {
        for (text, needle) in [
            (format!(r#"{{"keypoints": [{}]}}"#, flat(18)), "18 keypoints"),
            (r#"{"layout": "coco17", "keypoints": [[1, 2]]}"#.to_string(), "triples"),
            (r#"{"layout": "nope", "keypoints": []}"#.to_string(), "unknown layout"),
            ("[1, 2, 3]".to_string(), "landmarks"),
            (r#"{"people": [{"x": 1}]}"#.to_string(), "pose_keypoints_2d"),
        ] {
            let e = parse(&text).unwrap_err().to_string();
            assert!(e.contains("line 1") && e.contains(needle), "{text}: {e}");
        }
    }
}
