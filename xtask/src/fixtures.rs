//! `cargo xtask fixtures`: writes the files under `fixtures/` from the
//! project's own code, so that nothing in the repository comes from
//! ../shared/data. `cargo xtask fixtures --check` fails if a committed fixture
//! differs from what the code makes now (a test runs the same comparison).
//!
//! - `fixtures/demo/keypoints.json`: `g2opose demo`'s input, in the CLI's own
//!   format (`g2opose-keypoints-v1`, layout `g2opose15`, with its camera): the
//!   synthetic motion of `pipeline::synthetic` (walking in place, a turn, an arm
//!   raise) at 4.5 m, projected through a Human3.6M-like camera, with seeded
//!   1.5 px Gaussian noise.
//! - `fixtures/demo/truth.json`: its ground truth, the 15 joints per frame in
//!   the camera frame, metres.

use std::fmt::Write as _;
use std::path::Path;

use camera::{Camera, Intrinsics};
use graphopt::testing::Rng;
use skeleton::Joint;

/// Frames of the demo: 12 s at 50 Hz.
const FRAMES: usize = 600;
/// The Waist's distance from the camera, metres.
const DEPTH_M: f64 = 4.5;
/// Pixel noise, standard deviation.
const NOISE_PX: f64 = 1.5;

/// Every fixture: (path under the root, content).
pub(crate) fn all() -> Result<Vec<(&'static str, String)>, String> {
    let camera = Camera::pinhole(
        Intrinsics::new(1145.0, 1144.0, 512.0, 515.0, 1000, 1000).map_err(|e| e.to_string())?,
    );
    let truth = pipeline::synthetic::motion(FRAMES, DEPTH_M);
    let mut rng = Rng::new(20221);
    let mut keypoints = String::new();
    let k = camera.intrinsics();
    let _ = write!(
        keypoints,
        "{{\"format\": \"g2opose-keypoints-v1\", \"layout\": \"g2opose15\", \"image_size\": [{}, {}], \"fps\": 50,\n\
         \"note\": \"made by cargo xtask fixtures: pipeline::synthetic::motion at {DEPTH_M} m, {NOISE_PX} px noise\",\n\
         \"camera\": {{\"fx\": {}, \"fy\": {}, \"cx\": {}, \"cy\": {}, \"width\": {}, \"height\": {}, \"distortion\": \"none\"}},\n\"frames\": [\n",
        k.width(),
        k.height(),
        k.fx(),
        k.fy(),
        k.cx(),
        k.cy(),
        k.width(),
        k.height()
    );
    let mut truth_text = String::from(
        "{\"format\": \"g2opose-truth-v1\", \"units\": \"m\", \"coordinate_frame\": \"camera: x right, y down, z forward\",\n\"joints\": [",
    );
    let names: Vec<String> = Joint::ALL.iter().map(|j| format!("\"{}\"", j.name())).collect();
    let _ = write!(truth_text, "{}],\n\"frames\": [\n", names.join(", "));
    for (f, pose) in truth.iter().enumerate() {
        let sep = if f + 1 < truth.len() { ",\n" } else { "\n" };
        let pose2 = pipeline::observe(&camera, &pose.positions_m);
        let points: Vec<String> = pose2
            .joints
            .iter()
            .map(|k| match k {
                Some(k) => format!(
                    "[{:.2},{:.2},0.9]",
                    k.pixel().x + NOISE_PX * rng.normal(),
                    k.pixel().y + NOISE_PX * rng.normal()
                ),
                None => "[0,0,0]".to_string(),
            })
            .collect();
        let _ = write!(keypoints, "[{}]{sep}", points.join(","));
        let joints: Vec<String> = pose
            .positions_m
            .iter()
            .map(|p| format!("[{:.5},{:.5},{:.5}]", p.x, p.y, p.z))
            .collect();
        let _ = write!(truth_text, "[{}]{sep}", joints.join(","));
    }
    keypoints.push_str("]}\n");
    truth_text.push_str("]}\n");
    Ok(vec![("fixtures/demo/keypoints.json", keypoints), ("fixtures/demo/truth.json", truth_text)])
}

/// Writes the fixtures, or with `check` compares them with the committed ones.
pub(crate) fn run(root: &Path, args: &[String]) -> Result<(), String> {
    let check = match args {
        [] => false,
        [a] if a == "--check" => true,
        _ => return Err("usage: cargo xtask fixtures [--check]".into()),
    };
    let mut stale = Vec::new();
    for (path, text) in all()? {
        let full = root.join(path);
        if check {
            if std::fs::read_to_string(&full).ok().as_deref() != Some(text.as_str()) {
                stale.push(path);
            }
        } else {
            if let Some(dir) = full.parent() {
                std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            }
            std::fs::write(&full, text).map_err(|e| format!("{}: {e}", full.display()))?;
            println!("wrote {path}");
        }
    }
    if stale.is_empty() {
        Ok(())
    } else {
        Err(format!("stale fixtures (run `cargo xtask fixtures`): {}", stale.join(", ")))
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn committed_fixtures_are_what_the_code_makes() {
        super::run(&crate::project_root(), &["--check".to_string()]).unwrap();
    }
}
