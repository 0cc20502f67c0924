//! Soak test: one lifter, one process, a million frames. Memory must stay flat.
//!
//! ```text
//! cargo bench -p pipeline --bench soak [-- FRAMES]
//! ```
//!
//! Prints the resident set size (VmRSS) and its peak (VmHWM) from
//! /proc/self/status after 10 thousand frames and at the end, and the speed.
//! The input is the synthetic motion of `pipeline::synthetic` (1000 frames,
//! replayed) with seeded 1 px jitter, so every frame is a new solve; every
//! 5000th frame is a gap, to exercise re-initialization. Not a unit test: it
//! takes about a minute (docs/benchmarks.md records its numbers).

use camera::{Camera, Intrinsics};
use nalgebra::Vector2;
use pipeline::{Lifter, Params, observe, synthetic};
use skeleton::{Keypoint, Pose2};

/// `(VmRSS, VmHWM)` in KiB, where /proc exists.
fn memory_kib() -> Option<(u64, u64)> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| {
        status
            .lines()
            .find(|l| l.starts_with(name))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse().ok())
    };
    Some((field("VmRSS:")?, field("VmHWM:")?))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let frames: usize = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(1_000_000);
    let camera = Camera::pinhole(Intrinsics::new(1145.0, 1144.0, 500.0, 500.0, 1000, 1000)?);
    let clip: Vec<Pose2> =
        synthetic::motion(1000, 5.0).iter().map(|p| observe(&camera, &p.positions_m)).collect();
    let mut lifter = Lifter::new(camera, synthetic::LENGTHS_M, Params::default())?;
    let mut state = 0x2022u64;
    let mut normal = move || {
        // A 64-bit LCG and Box-Muller: no dependency for noise.
        let mut uniform = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (uniform(), uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let start = std::time::Instant::now();
    let (mut posed, mut gaps, mut nonfinite) = (0usize, 0usize, 0usize);
    let mut at_10k = None;
    for k in 0..frames {
        let mut f = if k % 5000 == 4999 { Pose2::default() } else { clip[k % clip.len()] };
        for kp in f.joints.iter_mut().flatten() {
            let d = Vector2::new(normal(), normal());
            *kp = Keypoint::new(kp.pixel() + d, kp.confidence()).unwrap_or(*kp);
        }
        let out = lifter.lift(&f)?;
        match out.pose {
            Some(p) => {
                posed += 1;
                nonfinite += usize::from(
                    p.positions_m.iter().any(|q| q.coords.iter().any(|v| !v.is_finite())),
                );
            }
            None => gaps += 1,
        }
        if k + 1 == 10_000 {
            at_10k = memory_kib();
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    let end = memory_kib();
    println!(
        "soak: {frames} frames ({posed} posed, {gaps} gaps, {nonfinite} non-finite) in {seconds:.1} s, {:.0} frames/s",
        frames as f64 / seconds
    );
    if let (Some((rss_10k, hwm_10k)), Some((rss, hwm))) = (at_10k, end) {
        println!("  after 10k frames: RSS {rss_10k} KiB, peak {hwm_10k} KiB");
        println!("  after {frames} frames: RSS {rss} KiB, peak {hwm} KiB");
        if hwm > hwm_10k + 1024 {
            return Err(format!("peak RSS grew by {} KiB after 10k frames", hwm - hwm_10k).into());
        }
    }
    if nonfinite > 0 {
        return Err(format!("{nonfinite} poses had non-finite coordinates").into());
    }
    Ok(())
}
