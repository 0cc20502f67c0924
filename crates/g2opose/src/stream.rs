//! Streams: `g2opose lift --input - --to jsonl` reads one frame per line (JSON
//! Lines) and writes each lifted frame as one line as soon as it is solved,
//! flushed, with memory bounded by the warm-up.
//!
//! Step 1 (the proportions and the spine length) needs frames before the first
//! pose can be lifted, so the first `warmup` frames with a person are held, Step 1
//! runs over them, and from then on every frame is lifted and written on arrival.
//! The output is the streaming lifter's (no whole-clip smoothing, which would need
//! the future), its legs' reach measured on the warm-up (`pipeline::reach_legs`),
//! its Waist following the person's depth from the frames so far
//! (`pipeline::scene::DepthFollower`), and, where the warm-up's 2D jitters,
//! each frame's keypoints smoothed over the frames before it
//! (`pipeline::scene::KeypointFollower`), and its ankles above the floor under
//! the frames so far (`pipeline::scene::FloorFollower`).

use std::collections::VecDeque;
use std::io::{BufRead, Write};
use std::path::Path;

use camera::Camera;
use pipeline::refit::Refitter;
use pipeline::scene::{DepthFollower, FixedLag, FloorFollower, KeypointFollower};
use pipeline::{Frame, Lifter, Params, bone_lengths};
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
    /// Frames per second (`--fps`), for the depth follower's windows and the lag.
    pub(crate) fps: Option<f64>,
    /// Seconds each frame is written late, smoothed (`--lag`); 0 on arrival.
    pub(crate) lag_s: f64,
}

/// Writes the lifted frames in order: each on arrival, or through the
/// fixed-lag smoother (`pipeline::scene::FixedLag`) that many frames late,
/// each then refit to its keypoints (`pipeline::refit::Refitter`).
struct Emitter {
    scale: f64,
    smoother: Option<(FixedLag, Option<Refitter>)>,
    /// The lifter's (undistorted) and the input keypoints of the frames the
    /// smoother holds, oldest first.
    held: VecDeque<(Pose2, Pose2)>,
    written: usize,
}

impl Emitter {
    /// Takes the next lifted frame, the keypoints it was lifted from and the
    /// input's; `false` when the reader went away.
    fn push(
        &mut self,
        out: &mut dyn Write,
        lifted: Frame,
        keypoints: (Pose2, Pose2),
    ) -> Result<bool, Error> {
        let Some((smoother, _)) = self.smoother.as_mut() else {
            return self.write(out, &lifted, &keypoints.1);
        };
        self.held.push_back(keypoints);
        match smoother.push(lifted) {
            Some(f) => self.refit_and_write(out, f),
            None => Ok(true),
        }
    }

    /// Writes the frames still held, at the end of the stream.
    fn finish(&mut self, out: &mut dyn Write) -> Result<bool, Error> {
        let Some((smoother, _)) = self.smoother.as_mut() else { return Ok(true) };
        let rest: Vec<Frame> = smoother.finish().collect();
        for f in rest {
            if !self.refit_and_write(out, f)? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Refits a frame that left the smoother to its keypoints and writes it.
    fn refit_and_write(&mut self, out: &mut dyn Write, mut f: Frame) -> Result<bool, Error> {
        let (keypoints, raw) = self.held.pop_front().unwrap_or_default();
        if let Some((_, Some(r))) = self.smoother.as_mut() {
            r.refit(&mut f, &keypoints);
        }
        self.write(out, &f, &raw)
    }

    fn write(&mut self, out: &mut dyn Write, f: &Frame, raw: &Pose2) -> Result<bool, Error> {
        let more = write_line(out, &LiftedFrame::new(self.written, None, f, raw, self.scale))?;
        self.written += usize::from(more);
        Ok(more)
    }
}

/// The streaming lifter with its depth follower (where the parameters track
/// the depth): each frame's Waist held at the depth the frames so far give;
/// and, for jittery 2D, its keypoint smoothing over the frames so far.
struct Tracked {
    lifter: Lifter,
    depth: Option<DepthFollower>,
    keypoints: Option<KeypointFollower>,
    /// The ankles above the floor under the frames so far
    /// (`Params::floor_ankles_pitch_deg`).
    floor: Option<FloorFollower>,
    /// Frames lifted so far, the warm-up's included.
    lifted: usize,
}

impl Tracked {
    /// Lifts the held warm-up `frames`, each at the depth a clip of them
    /// gives ([`DepthFollower::warm_up`]); the follower goes on from there.
    fn warm_up(&mut self, frames: &[Pose2]) -> Result<Vec<Frame>, Error> {
        let depths = self.depth.as_mut().and_then(|f| f.warm_up(frames));
        frames
            .iter()
            .enumerate()
            .map(|(i, f)| {
                if let Some(d) = &depths {
                    self.lifter.set_depth(d[i]);
                }
                self.lift_next(f)
            })
            .collect()
    }

    /// The next frame after the warm-up, its keypoints smoothed first where
    /// the stream's are (in place), at the follower's depth.
    fn lift(&mut self, frame: &mut Pose2) -> Result<Frame, Error> {
        if let Some(k) = self.keypoints.as_mut() {
            k.push(frame);
        }
        if let Some(d) = self.depth.as_mut().and_then(|f| f.push(frame)) {
            self.lifter.set_depth(d);
        }
        self.lift_next(frame)
    }

    /// Lifts `frame` at the depth set, naming its index in an error.
    fn lift_next(&mut self, frame: &Pose2) -> Result<Frame, Error> {
        let index = self.lifted;
        self.lifted += 1;
        let mut lifted = self
            .lifter
            .lift(frame)
            .map_err(|e| Error::input(Path::new("<stdin>"), format!("frame {index}: {e}")))?;
        if let Some(floor) = self.floor.as_mut() {
            floor.push(&mut lifted, frame);
        }
        Ok(lifted)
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
    let mut lines_read = keypoints::JsonLines::new(o.layout);
    let mut held: Vec<(Pose2, Pose2)> = Vec::new();
    let mut people = 0usize;
    let mut lifter: Option<(Tracked, Emitter)> = None;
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
            // Jittery 2D is smoothed over the frames so far, the warm-up's
            // too, as they arrive (measured on the warm-up's raw 2D, whose
            // noise also weighs the refit).
            let fps = o.fps.unwrap_or(lift::ASSUMED_FPS);
            let unsmoothed: Vec<Pose2> = held.iter().map(|(f, _)| *f).collect();
            let noise = pipeline::scene::keypoint_noise_px(&unsmoothed);
            let (mut keypoints, smoothing) =
                pipeline::scene::follow_keypoints(&unsmoothed, fps, &o.params);
            if let Some(k) = keypoints.as_mut() {
                held.iter_mut().for_each(|(f, _)| k.push(f));
            }
            if let (Some(sigma), Some(jitter)) = (smoothing.sigma_s, smoothing.jitter_px) {
                note(format!(
                    "the 2D jitters by {jitter:.1} px from frame to frame in the warm-up: each frame's keypoints smoothed over the {:.2} s before it (keypoint_smoothing_s {sigma})",
                    2.0 * sigma
                ));
            }
            // Step 1 over the held frames, then the header line.
            let frames: Vec<Pose2> = held.iter().map(|(f, _)| *f).collect();
            let (proportions, spine) =
                lift::step1(path, &frames, &pinhole, &o.params, false, None, &mut *note)?;
            // The legs' reach over the warm-up, as a clip of it.
            let lengths = pipeline::reach_legs(
                &pinhole,
                &bone_lengths(&proportions, spine),
                &o.params,
                &frames,
                fps,
            )
            .map_err(|e| Error::input(path, format!("lifting: {e}")))?;
            // A stream's lifter (`Params::causal`: its warm starts take
            // `stream_velocity_warm_start`, its solves
            // `stream_start_damping`), as `cargo xtask eval --mode streaming`
            // lifts.
            let streamed = Params { causal: true, ..o.params.clone() };
            let l = Lifter::new(pinhole, lengths, streamed)
                .map_err(|e| Error::input(path, format!("lifting: {e}")))?;
            let depth = DepthFollower::new(&pinhole, &lengths, &o.params, fps);
            if (depth.is_some() || o.lag_s > 0.0 || keypoints.is_some()) && o.fps.is_none() {
                note(format!(
                    "the stream gives no frame rate: its windows in seconds (the depth over {} s, the lag, any keypoint smoothing) assume {} frames per second (--fps)",
                    o.params.depth_window_s,
                    lift::ASSUMED_FPS
                ));
            }
            let lag = (o.lag_s * fps).round() as usize;
            let floor = lift::floor_ankles_up(&o.params, o.mounting)
                .map(|up| FloorFollower::new(up, lengths[0]));
            let mut l = Tracked { lifter: l, depth, keypoints, floor, lifted: 0 };
            // The held frames are lifted before the header: with a mounting,
            // the floor under them sets the scale of the whole stream.
            let lifted = l.warm_up(&frames)?;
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
                "lag_frames": lag,
            });
            if let Some(f) = &floor {
                header["floor"] = json!(f);
            }
            if !write_line(&mut out, &header)? {
                return Ok(0);
            }
            let when = match lag {
                0 => "lifting on arrival from here".to_string(),
                n => format!("lifting on arrival, each frame written {n} frame(s) late, smoothed"),
            };
            note(format!(
                "Step 1 from the first {} frame(s) ({people} with a person); {when}",
                held.len()
            ));
            let smoother = (lag > 0).then(|| {
                let refit = Refitter::new(&pinhole, &lengths, &o.params, noise);
                (FixedLag::new(fps, o.params.clip_smoothing_s, lag, lengths), refit)
            });
            let mut e =
                Emitter { scale: k, smoother, held: VecDeque::with_capacity(lag + 1), written: 0 };
            for (pair, f) in std::mem::take(&mut held).into_iter().zip(lifted) {
                if !e.push(&mut out, f, pair)? {
                    return Ok(e.written);
                }
            }
            lifter = Some((l, e));
            continue;
        }
        let Some((mut f, raw)) = undistorted else { break };
        if let Some((l, e)) = lifter.as_mut() {
            let lifted = l.lift(&mut f)?;
            if !e.push(&mut out, lifted, (f, raw))? {
                return Ok(e.written);
            }
        }
    }
    match lifter {
        Some((_, mut e)) => {
            e.finish(&mut out)?;
            Ok(e.written)
        }
        None => Ok(0),
    }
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
