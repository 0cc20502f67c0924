//! Lifts a generated 2D sequence to 3D and reports accuracy and speed: the
//! whole of Algorithm 1 on an embedded default, with nothing to download.
//!
//! ```text
//! cargo run --release -p pipeline --example demo
//! ```
//!
//! The sequence is `pipeline::synthetic::motion` (20 s of walking in place,
//! turning and an arm raise at 50 Hz) seen by a Human3.6M-like camera; Step 1
//! recovers the bone proportions and lengths from the 2D alone.

use camera::{Camera, Intrinsics};
use pipeline::{
    Lifter, Params, bone_lengths, observe, recover_proportions, spine_length_at_depth, synthetic,
};
use skeleton::{Joint, Pose2};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let camera = Camera::pinhole(Intrinsics::new(1145.0, 1144.0, 500.0, 500.0, 1000, 1000)?);
    let truth = synthetic::motion(1000, 5.0);
    let frames: Vec<Pose2> = truth.iter().map(|t| observe(&camera, &t.positions_m)).collect();
    let params = Params::default();
    let proportions = recover_proportions(&[vec![frames.clone()]], &params)?;
    let spine =
        spine_length_at_depth(&frames, &camera, params.supposed_depth_m, params.spine_quantile)?;
    let mut lifter = Lifter::new(camera, bone_lengths(&proportions, spine), params.clone())?;
    let start = std::time::Instant::now();
    let lifted = frames.iter().map(|f| lifter.lift(f)).collect::<Result<Vec<_>, _>>()?;
    let seconds = start.elapsed().as_secs_f64();
    // Eq. 37: root-aligned, scaled by true over supposed root depth.
    let mut error = 0.0;
    let mut corrections = 0;
    for (f, t) in lifted.iter().zip(&truth) {
        let pose = f.pose.ok_or("a frame was a gap")?;
        let scale = t.get(Joint::Waist).z / params.supposed_depth_m;
        let (p0, t0) = (pose.get(Joint::Waist), t.get(Joint::Waist));
        error += Joint::ALL[1..]
            .iter()
            .map(|&j| ((pose.get(j) - p0) * scale - (t.get(j) - t0)).norm())
            .sum::<f64>()
            / 14.0;
        let c = f.diagnostics.corrections;
        corrections += [c.left_leg, c.right_leg, c.neck, c.left_arm, c.right_arm]
            .iter()
            .filter(|c| c.changed())
            .count();
    }
    println!(
        "lifted {} frames: MPJPE {:.1} mm (Eq. 37), {} reverse-joint corrections, {:.0} frames/s on one thread",
        lifted.len(),
        error / lifted.len() as f64 * 1000.0,
        corrections,
        lifted.len() as f64 / seconds
    );
    let last = lifted.last().and_then(|f| f.pose).ok_or("no pose")?;
    println!("last frame, camera frame (metres):");
    for j in Joint::ALL {
        let p = last.get(j);
        println!("  {:<14} {:>7.3} {:>7.3} {:>7.3}", j.name(), p.x, p.y, p.z);
    }
    Ok(())
}
