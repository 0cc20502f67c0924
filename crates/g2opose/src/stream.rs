//! Streams: `g2opose lift --input - --to jsonl` reads one frame per line (JSON
//! Lines) and writes each lifted frame as one line as soon as it is solved,
//! flushed, with memory bounded by the warm-up.
//!
//! Step 1 (the proportions and the spine length) needs frames before the first
//! pose can be lifted, so the first `warmup` frames with a person are held, Step 1
//! runs over them, and from then on every frame is lifted and written on arrival.
//! The output is the streaming lifter's (no whole-clip smoothing, which would need
//! the future).

use std::io::{BufRead, Write};
use std::path::Path;

use camera::Camera;
use pipeline::{Lifter, Params, bone_lengths, lengths_for_height, recover_proportions};
use serde_json::{Value, json};
use skeleton::{HeadPoint, Joint, Keypoint, Layout, Pose2, RawKeypoint};

use crate::camera_file::CameraFile;
use crate::error::Error;
use crate::input::{self, MAX_PIXEL};
use crate::lift::{FrameDiagnostics, LiftedFrame};

/// The format tag of the first line of a lifted stream.
pub(crate) const STREAM_FORMAT: &str = "g2opose-lifted-jsonl-v1";

/// How to read and lift a stream.
#[derive(Clone, Debug)]
pub(crate) struct StreamOptions {
    pub(crate) params: Params,
    pub(crate) image_size: Option<(u32, u32)>,
    pub(crate) layout: Option<Layout>,
    /// Frames with a person held for Step 1 before the first output.
    pub(crate) warmup: usize,
    pub(crate) height_m: Option<f64>,
}

/// One line's frame: the keypoints of one person in `layout`, or nobody.
///
/// Accepted per line: an OpenPose frame (`{"people": [...]}`, the person with the
/// highest total confidence), a COCO detection (`{"keypoints": [x, y, v, ...]}`,
/// COCO-17 or Halpe-26 by count), our own `{"layout": NAME, "keypoints": [[x, y,
/// c], ...]}`, a MediaPipe frame (33 landmarks, or `{"landmarks": [...]}`), and
/// `null` or `[]` for nobody.
pub(crate) fn parse_frame(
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
            let k = input::triples(values, &who).map_err(|e| Error::input(path, e))?;
            let l = input::layout_for_count(k.len(), &ALLOWED, forced, path, &who)?;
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
                    .map_or_else(|| input::parse_layout(tag), Ok)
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
                let k = input::triples(&flat, what).map_err(|e| Error::input(path, e))?;
                let l = input::layout_for_count(k.len(), &[layout], Some(layout), path, what)?;
                return Ok(Some((l, k)));
            }
            const ALLOWED: [Layout; 2] = [Layout::Coco17, Layout::Halpe26];
            let k = input::triples(list, what).map_err(|e| Error::input(path, e))?;
            let l = input::layout_for_count(k.len(), &ALLOWED, forced, path, what)?;
            Ok(Some((l, k)))
        }
        _ => {
            let k = input::mediapipe_frame(path, what, v)?;
            Ok(k.map(|k| (Layout::MediaPipe33, k)))
        }
    }
}

/// Lifts a JSON Lines stream from `reader` to `out`; returns the frames written.
///
/// # Errors
///
/// A line that is not JSON or not a frame, a layout that changes between lines,
/// normalized MediaPipe landmarks without an image size, a failed write (a closed
/// pipe ends the stream quietly instead).
pub(crate) fn run(
    reader: impl BufRead,
    mut out: impl Write,
    camera: &Camera,
    o: &StreamOptions,
    note: &mut dyn FnMut(String),
) -> Result<usize, Error> {
    let path = Path::new("<stdin>");
    let pinhole = camera.without_distortion();
    let mut layout: Option<Layout> = None;
    let mut held: Vec<(Pose2, Pose2)> = Vec::new();
    let mut people = 0usize;
    let mut lifter: Option<(Lifter, f64)> = None;
    let mut written = 0usize;
    let mut normalized_noted = false;
    let write = |out: &mut dyn Write, v: &Value| -> Result<bool, Error> {
        let line =
            serde_json::to_string(v).map_err(|e| Error::Usage(format!("cannot serialize: {e}")))?;
        match writeln!(out, "{line}").and_then(|()| out.flush()) {
            Ok(()) => Ok(true),
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(false),
            Err(e) => Err(Error::Output { path: "<stdout>".into(), source: e }),
        }
    };
    let mut lines = reader.lines().enumerate();
    loop {
        let next = lines.next();
        let frame = match &next {
            None => None,
            Some((n, line)) => {
                let line = line.as_ref().map_err(|e| Error::input(path, e.to_string()))?;
                let what = format!("line {}", n + 1);
                if line.trim().is_empty() {
                    continue;
                }
                let v: Value = serde_json::from_str(line)
                    .map_err(|e| Error::input(path, format!("{what}: invalid JSON: {e}")))?;
                let parsed = parse_frame(path, &what, &v, o.layout)?;
                let mut raw = Pose2::default();
                if let Some((l, mut k)) = parsed {
                    if *layout.get_or_insert(l) != l {
                        return Err(Error::input(
                            path,
                            format!("{what}: {} keypoints, unlike the lines before it", l.name()),
                        ));
                    }
                    if l == Layout::MediaPipe33
                        && k.iter()
                            .filter(|k| k.confidence > 0.0)
                            .all(|k| (-1.0..=2.0).contains(&k.x) && (-1.0..=2.0).contains(&k.y))
                    {
                        let (w, h) = o.image_size.ok_or_else(|| {
                            Error::input(
                                path,
                                format!(
                                    "{what}: landmarks are normalized (0-1); give --image-size WxH"
                                ),
                            )
                        })?;
                        for p in &mut k {
                            p.x *= f64::from(w);
                            p.y *= f64::from(h);
                        }
                        if !normalized_noted {
                            note(format!("landmarks are normalized: scaled to {w}x{h} pixels"));
                            normalized_noted = true;
                        }
                    }
                    if k.iter().any(|p| {
                        p.confidence > 0.0 && (p.x.abs() > MAX_PIXEL || p.y.abs() > MAX_PIXEL)
                    }) {
                        return Err(Error::input(
                            path,
                            format!("{what}: a coordinate beyond {MAX_PIXEL:e} pixels"),
                        ));
                    }
                    raw = l
                        .to_pose2(&k, HeadPoint::Face)
                        .map_err(|e| Error::input(path, format!("{what}: {e}")))?;
                }
                Some(raw)
            }
        };
        // Undistorted copy for the lifter; the raw one goes to the output.
        let undistorted = frame.map(|raw| {
            let mut f = raw;
            if *camera.distortion() != camera::Distortion::None {
                for k in f.joints.iter_mut() {
                    if let Some(kp) = *k {
                        *k = camera
                            .undistort_pixel(&kp.pixel())
                            .ok()
                            .and_then(|p| Keypoint::new(p, kp.confidence()));
                    }
                }
            }
            (f, raw)
        });
        if lifter.is_none() {
            if let Some(pair) = undistorted {
                people += usize::from(pair.0.detected() >= o.params.min_joints);
                held.push(pair);
                if people < o.warmup {
                    continue;
                }
            }
            if people == 0 {
                if next.is_none() {
                    return Err(Error::input(
                        path,
                        format!("no frame has the {} joints needed to lift", o.params.min_joints),
                    ));
                }
                continue;
            }
            // Step 1 over the held frames, then the header line.
            let frames: Vec<Pose2> = held.iter().map(|(f, _)| *f).collect();
            let bad = |e: pipeline::Error| Error::input(path, e.to_string());
            let proportions = if people < crate::lift::MIN_STEP1_FRAMES {
                note(format!(
                    "only {people} frame(s) with a person before lifting, under the {} Step 1 needs: default human proportions",
                    crate::lift::MIN_STEP1_FRAMES
                ));
                pipeline::default_proportions(HeadPoint::Face)
            } else {
                recover_proportions(&[[frames.as_slice()]], &o.params).map_err(bad)?
            };
            let spine = pipeline::spine_length_at_depth(
                &frames,
                &pinhole,
                o.params.supposed_depth_m,
                o.params.spine_quantile,
            )
            .map_err(bad)?;
            let lengths = bone_lengths(&proportions, spine);
            let k = o.height_m.map_or(1.0, |h| lengths_for_height(&proportions, h)[0] / lengths[0]);
            let l = Lifter::new(pinhole, lengths, o.params.clone())
                .map_err(|e| Error::input(path, format!("lifting: {e}")))?;
            let scale = match o.height_m {
                Some(h) => json!({"kind": "height", "value": h}),
                None => json!({"kind": "supposed_depth", "value": o.params.supposed_depth_m}),
            };
            let header = json!({
                "format": STREAM_FORMAT,
                "units": "m",
                "coordinate_frame": "camera: x right, y down, z forward (depth), origin at the camera centre",
                "scale": scale,
                "camera": CameraFile::of(camera),
                "layout": layout.map(Layout::name),
                "joints": Joint::ALL.iter().map(|j| j.name()).collect::<Vec<_>>(),
                "parents": Joint::ALL.iter().map(|j| j.parent().map(Joint::index)).collect::<Vec<_>>(),
                "bone_lengths_m": lengths.iter().map(|l| l * k).collect::<Vec<_>>(),
                "warmup_frames": held.len(),
            });
            if !write(&mut out, &header)? {
                return Ok(written);
            }
            note(format!(
                "Step 1 from the first {} frame(s) ({people} with a person); lifting on arrival from here",
                held.len()
            ));
            lifter = Some((l, k));
            for (f, raw) in std::mem::take(&mut held) {
                let (l, k) = lifter
                    .as_mut()
                    .map(|(l, k)| (l, *k))
                    .ok_or_else(|| Error::Usage("no lifter".into()))?;
                if !lift_and_write(l, k, written, &f, &raw, &mut out, &write)? {
                    return Ok(written);
                }
                written += 1;
            }
            continue;
        }
        let Some((f, raw)) = undistorted else { break };
        if let Some((l, k)) = lifter.as_mut() {
            if !lift_and_write(l, *k, written, &f, &raw, &mut out, &write)? {
                return Ok(written);
            }
            written += 1;
        }
    }
    Ok(written)
}

/// Lifts one frame and writes its line; `false` when the reader went away.
fn lift_and_write(
    lifter: &mut Lifter,
    scale: f64,
    index: usize,
    frame: &Pose2,
    raw: &Pose2,
    out: &mut dyn Write,
    write: &dyn Fn(&mut dyn Write, &Value) -> Result<bool, Error>,
) -> Result<bool, Error> {
    let lifted = lifter
        .lift(frame)
        .map_err(|e| Error::input(Path::new("<stdin>"), format!("frame {index}: {e}")))?;
    let line = LiftedFrame {
        index,
        name: None,
        gap: lifted.diagnostics.gap,
        joints_m: lifted
            .pose
            .map(|p| p.positions_m.iter().map(|q| (q.coords * scale).into()).collect()),
        keypoints_px: raw
            .joints
            .iter()
            .map(|k| k.map(|k| [k.pixel().x, k.pixel().y, k.confidence()]))
            .collect(),
        diagnostics: FrameDiagnostics::of(&lifted.diagnostics),
    };
    let v =
        serde_json::to_value(&line).map_err(|e| Error::Usage(format!("cannot serialize: {e}")))?;
    write(out, &v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Option<(Layout, Vec<RawKeypoint>)>, Error> {
        parse_frame(Path::new("<stdin>"), "line 1", &serde_json::from_str(text).unwrap(), None)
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
