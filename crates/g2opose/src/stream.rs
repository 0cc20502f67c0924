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
use pipeline::{Lifter, Params, bone_lengths};
use serde_json::json;
use skeleton::{HeadPoint, Joint, Layout, Pose2};

use formats::camera_file::CameraFile;
use formats::keypoints::{self, MAX_PIXEL};

use crate::error::Error;
use crate::lift::{self, LiftedFrame};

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
    /// The camera's mounting: the scale from the floor under the warm-up's
    /// lifted ankles.
    pub(crate) mounting: Option<lift::Mounting>,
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
    let mut lines_read = keypoints::JsonLines::new(o.layout);
    let mut held: Vec<(Pose2, Pose2)> = Vec::new();
    let mut people = 0usize;
    let mut lifter: Option<(Lifter, f64)> = None;
    let mut written = 0usize;
    let mut normalized_noted = false;
    let mut lines = reader.lines().enumerate();
    loop {
        let next = lines.next();
        let frame = match &next {
            None => None,
            Some((n, line)) => {
                let line = line.as_ref().map_err(|e| Error::input(path, e.to_string()))?;
                let what = format!("line {}", n + 1);
                let Some(parsed) = lines_read.frame(path, n + 1, line)? else { continue };
                let mut raw = Pose2::default();
                if let (Some(l), Some(mut k)) = (lines_read.layout, parsed) {
                    if l == Layout::MediaPipe33 && keypoints::are_normalized(&k) {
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
        let undistorted = frame.map(|raw| (lift::undistorted(camera, &raw).0, raw));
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
            let (proportions, spine) =
                lift::step1(path, &frames, &pinhole, &o.params, false, None, &mut *note)?;
            let lengths = bone_lengths(&proportions, spine);
            let mut l = Lifter::new(pinhole, lengths, o.params.clone())
                .map_err(|e| Error::input(path, format!("lifting: {e}")))?;
            // The held frames are lifted before the header: with a mounting,
            // the floor under them sets the scale of the whole stream.
            let lifted = held
                .iter()
                .enumerate()
                .map(|(i, (f, _))| {
                    l.lift(f).map_err(|e| Error::input(path, format!("frame {i}: {e}")))
                })
                .collect::<Result<Vec<_>, _>>()?;
            let (scale, k, floor) = lift::choose_scale(
                &lifted,
                &frames,
                &lengths,
                &o.params,
                (o.height_m, o.mounting),
                false,
                &format!(" in the {} warm-up frame(s)", held.len()),
                &mut *note,
            );
            let mut header = json!({
                "format": STREAM_FORMAT,
                "units": "m",
                "coordinate_frame": "camera: x right, y down, z forward (depth), origin at the camera centre",
                "scale": scale,
                "camera": CameraFile::of(camera),
                "layout": lines_read.layout.map(Layout::name),
                "joints": Joint::ALL.iter().map(|j| j.name()).collect::<Vec<_>>(),
                "parents": Joint::ALL.iter().map(|j| j.parent().map(Joint::index)).collect::<Vec<_>>(),
                "bone_lengths_m": lengths.iter().map(|l| l * k).collect::<Vec<_>>(),
                "warmup_frames": held.len(),
            });
            if let Some(f) = &floor {
                header["floor"] = json!(f);
            }
            if !write_line(&mut out, &header)? {
                return Ok(written);
            }
            note(format!(
                "Step 1 from the first {} frame(s) ({people} with a person); lifting on arrival from here",
                held.len()
            ));
            for ((_, raw), f) in std::mem::take(&mut held).iter().zip(&lifted) {
                if !write_line(&mut out, &LiftedFrame::new(written, None, f, raw, k))? {
                    return Ok(written);
                }
                written += 1;
            }
            lifter = Some((l, k));
            continue;
        }
        let Some((f, raw)) = undistorted else { break };
        if let Some((l, k)) = lifter.as_mut() {
            if !lift_and_write(l, *k, written, &f, &raw, &mut out)? {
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
) -> Result<bool, Error> {
    let lifted = lifter
        .lift(frame)
        .map_err(|e| Error::input(Path::new("<stdin>"), format!("frame {index}: {e}")))?;
    write_line(out, &LiftedFrame::new(index, None, &lifted, raw, scale))
}

/// Writes `value` as one JSON line and flushes; `false` when the reader went
/// away (a closed pipe ends the stream quietly).
fn write_line(out: &mut dyn Write, value: &impl serde::Serialize) -> Result<bool, Error> {
    let line =
        serde_json::to_string(value).map_err(|e| Error::Usage(format!("cannot serialize: {e}")))?;
    match writeln!(out, "{line}").and_then(|()| out.flush()) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(Error::Output { path: "<stdout>".into(), source: e }),
    }
}
