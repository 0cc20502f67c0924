//! `g2opose demo`: the whole pipeline on the embedded sequence of
//! `fixtures/demo/` (made by `cargo xtask fixtures`), scored against its
//! ground truth.

use std::path::Path;

use nalgebra::Point3;
use serde::Deserialize;
use skeleton::{Joint, NUM_JOINTS};

use crate::error::Error;
use crate::{input, lift, output, render};

const KEYPOINTS: &str = include_str!("../../../fixtures/demo/keypoints.json");
const TRUTH: &str = include_str!("../../../fixtures/demo/truth.json");

#[derive(Deserialize)]
struct Truth {
    frames: Vec<[[f64; 3]; NUM_JOINTS]>,
}

/// The demo's numbers.
#[derive(Debug)]
pub(crate) struct Summary {
    /// Frames lifted.
    pub(crate) frames: usize,
    /// Eq. 37 MPJPE over the frames with a pose, mm.
    pub(crate) mpjpe_mm: f64,
    /// Frames with a correction.
    pub(crate) corrected: usize,
    /// Lifting speed, frames per second, one thread.
    pub(crate) fps: f64,
    /// The lifted sequence.
    pub(crate) lifted: lift::Lifted,
}

/// Lifts the embedded sequence.
pub(crate) fn lift_demo() -> Result<Summary, Error> {
    let path = Path::new("fixtures/demo/keypoints.json");
    let value = serde_json::from_str(KEYPOINTS).map_err(|e| Error::input(path, e.to_string()))?;
    let input = input::from_value(
        path,
        &value,
        &input::ReadOptions { format: Some(input::Format::G2opose), ..Default::default() },
        &mut Vec::new(),
    )?;
    let camera = input.camera.ok_or_else(|| Error::input(path, "the demo has no camera"))?;
    let truth: Truth = serde_json::from_str(TRUTH)
        .map_err(|e| Error::input(Path::new("fixtures/demo/truth.json"), e.to_string()))?;
    let params = pipeline::Params::default();
    let tracks_depth = params.tracks_depth();
    let mut d_s = params.supposed_depth_m;
    let options = lift::Options {
        params,
        height_m: None,
        mounting: None,
        progress: false,
        proportions: None,
        reach_gains: None,
    };
    let lifted = lift::lift(&input, &input.frames, &camera, &options, &mut Vec::new())?;
    // A Waist that follows the person's depth puts the clip at the scale of its
    // bones: Eq. 37 then takes the first frame's Waist as the supposed depth,
    // as `cargo xtask eval` does (docs/pipeline.md).
    if tracks_depth && let Some(first) = lifted.frames.iter().find_map(|f| f.pose()) {
        d_s = first.positions_m[Joint::Waist.index()].z;
    }
    let mut total = 0.0;
    let mut scored = 0;
    for (f, t) in lifted.frames.iter().zip(&truth.frames) {
        if let Some(pose) = f.pose() {
            let truth: Vec<Point3<f64>> = t.iter().map(|p| Point3::from(*p)).collect();
            let d_gt = truth[Joint::Waist.index()].z;
            total += eval::metrics::mpjpe_eq37(&pose.positions_m, &truth, d_s, d_gt);
            scored += 1;
        }
    }
    let corrected = lifted.frames.iter().filter(|f| !f.diagnostics.corrections.is_empty()).count();
    Ok(Summary {
        frames: lifted.frames.len(),
        mpjpe_mm: 1000.0 * total / f64::from(scored.max(1)),
        corrected,
        fps: lifted.lifting_fps,
        lifted,
    })
}

/// Runs the demo and draws its middle frame to `picture`.
pub(crate) fn run(picture: &Path) -> Result<(), Error> {
    // Check the picture's type before the work.
    render::Picture::of(picture)?;
    let s = lift_demo()?;
    say(&format!(
        "g2opose demo: lifted {} frames of a synthetic walk, turn and arm raise (1.5 px noise)\n\
         \x20 MPJPE (Eq. 37, root-aligned): {:.1} mm\n\
         \x20 frames with a reverse-joint correction: {}\n\
         \x20 speed: {:.0} frames/s, forward and backward on up to two threads (the paper: 32)\n",
        s.frames, s.mpjpe_mm, s.corrected, s.fps
    ));
    let middle = &s.lifted.frames[s.frames / 2];
    let camera = s.lifted.camera.to_camera(Path::new("fixtures/demo/keypoints.json"))?;
    let scene = render::frame_scene(
        &camera,
        &[(middle.pose2(), middle.pose())],
        None,
        &format!("g2opose demo, frame {}", middle.index),
    );
    output::write_atomic(picture, &render::encode(&scene, picture)?)?;
    say(&format!("  picture: {}\n", picture.display()));
    Ok(())
}

/// Writes `text` to stdout. A reader that went away (`g2opose demo | head -1`)
/// is not an error: the picture is still drawn.
fn say(text: &str) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
}
