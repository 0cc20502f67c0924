//! Criterion benchmark of the streaming lifter, and of a whole clip lifted in
//! both directions (`pipeline::lift_clip`), on real Human3.6M input: S1
//! Directions 1 through the first camera, the ground truth projected through the
//! real, distorted camera (as `cargo xtask eval`'s `gt`) and the real Stacked
//! Hourglass detections (as `sh`), the first 2000 frames each (the clip has
//! 1612, so all of them), one thread, the lifter and
//! Step 1 built outside the timed loop; the stream as `g2opose lift --to jsonl
//! --lag 0.2` lifts it (the depth follower, the lifter, the fixed lag, the
//! refit); and
//! the whole-clip smoothing and refit that follow a clip's lift.
//!
//! `cargo bench -p xtask --bench lifter_h36m`; it reads ../shared/data/h36m and
//! says `skipped` when the data is absent. Numbers in docs/benchmarks.md.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use eval::h36m::Dataset;
use pipeline::{
    Lifter, Params, bone_lengths, lift_clip, reach_legs, recover_proportions, spine_length_at_depth,
};
use skeleton::{HeadPoint, Layout, Pose2, RawKeypoint};

const FRAMES: usize = 2000;

/// One benchmark input: name, lifting camera, 2D frames, frames per second.
type Input = (&'static str, camera::Camera, Vec<Pose2>, f64);

/// The two inputs; `None` without data.
fn inputs() -> Option<Vec<Input>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/h36m");
    let data = Dataset::open(&root).ok()?;
    let entry = data.sequences.iter().find(|e| e.subject == "S1" && e.action == "Directions")?;
    let seq = data.load_sequence(entry).ok()?;
    let cam = data.cameras("S1").ok()?.into_iter().next()?;
    let gt: Vec<Pose2> = seq
        .frames_mm
        .iter()
        .take(FRAMES)
        .map(|f| {
            let mm: Vec<_> =
                f.iter().map(|p| cam.camera_from_world_mm.transform_point(p)).collect();
            let m = Layout::H36m17.to_points3(&mm, HeadPoint::Face).ok()?;
            Some(pipeline::observe(
                &cam.camera,
                &m.map(|p| nalgebra::Point3::from(p.coords / 1000.0)),
            ))
        })
        .collect::<Option<_>>()?;
    let det = data.load_detections(data.detection_entry(entry, &cam.id)?).ok()?;
    let pinhole = cam.camera.without_distortion();
    let sh: Vec<Pose2> = det
        .frames_px
        .iter()
        .take(FRAMES)
        .map(|row| {
            let raw: Vec<RawKeypoint> = row
                .iter()
                .map(|p| {
                    let u = cam.camera.undistort_pixel(p).ok()?;
                    Some(RawKeypoint { x: u.x, y: u.y, confidence: 1.0 })
                })
                .collect::<Option<_>>()?;
            Layout::StackedHourglass16.to_pose2(&raw, HeadPoint::Top).ok()
        })
        .collect::<Option<_>>()?;
    let fps = entry.fps;
    Some(vec![("gt_distorted", cam.camera, gt, fps), ("sh_detections", pinhole, sh, fps)])
}

fn lifter(c: &mut Criterion) {
    let Some(inputs) = inputs() else {
        eprintln!("skipped: ../shared/data/h36m is absent");
        return;
    };
    let mut group = c.benchmark_group("lifter_h36m");
    group.sample_size(10);
    for (name, camera, frames, fps) in &inputs {
        let params = Params::default();
        let props = recover_proportions(&[[frames.as_slice()]], &params).unwrap();
        let spine =
            spine_length_at_depth(frames, camera, params.supposed_depth_m, params.spine_quantile)
                .unwrap();
        let lengths = bone_lengths(&props, spine);
        group.throughput(Throughput::Elements(frames.len() as u64));
        // The streaming lifter, one pass over the clip with `p`.
        let stream = |p: &Params| {
            let mut lifter = Lifter::new(*camera, lengths, p.clone()).unwrap();
            for f in frames {
                black_box(lifter.lift(f).unwrap());
            }
        };
        // A stream's lifter: `Params::streaming()` (its warm starts take
        // `stream_velocity_warm_start`, its solves `stream_start_damping`),
        // as `g2opose lift --to jsonl` lifts.
        let streaming = Params::streaming();
        group.bench_function(*name, |b| b.iter(|| stream(&streaming)));
        // The stream as `g2opose lift --input - --to jsonl --lag 0.2` lifts
        // it: `Params::streaming()`, each frame's depth from the frames so far
        // (`scene::DepthFollower`), the fixed-lag smoothing after the lift and
        // the refit of each frame that leaves it, with the keypoint noise of
        // the first 50 frames, as a stream has it; the legs' reach aside).
        let follow = || {
            let mut lifter = Lifter::new(*camera, lengths, streaming.clone()).unwrap();
            let mut depth =
                pipeline::scene::DepthFollower::new(camera, &lengths, &streaming, *fps).unwrap();
            let lag = (0.2 * fps).round() as usize;
            let sigma = streaming.clip_smoothing_s;
            let mut smoother = pipeline::scene::FixedLag::new(*fps, sigma, lag, lengths);
            let noise = pipeline::scene::keypoint_noise_px(&frames[..50]);
            let mut refit =
                pipeline::refit::Refitter::new(camera, &lengths, &streaming, noise).unwrap();
            for (i, f) in frames.iter().enumerate() {
                if let Some(d) = depth.push(f) {
                    lifter.set_depth(d);
                }
                if let Some(mut out) = smoother.push(lifter.lift(f).unwrap()) {
                    refit.refit(&mut out, &frames[i - lag]);
                    black_box(out);
                }
            }
        };
        group.bench_function(format!("{name}_follow_lag"), |b| b.iter(follow));
        // The same without the warm damping (`solver_warm_damping: None`), for
        // the comparison in docs/benchmarks.md.
        let cold = Params { solver_warm_damping: None, ..streaming.clone() };
        group.bench_function(format!("{name}_cold_damping"), |b| b.iter(|| stream(&cold)));
        // With the bones' curvature (`solver_bone_curvature`), docs/benchmarks.md.
        let curved = Params { solver_bone_curvature: true, ..streaming.clone() };
        group.bench_function(format!("{name}_curvature"), |b| b.iter(|| stream(&curved)));
        // The whole-clip mode as `g2opose lift` runs it: the thighs' reach (one
        // forward pass of the legs, `reach_legs`), then both directions
        // (`lift_clip`); frames per second of the clip: on one thread, and with
        // the two passes of `lift_clip` on two.
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let clip = || {
            let lengths = reach_legs(camera, &lengths, &params, frames, *fps).unwrap();
            black_box(lift_clip(camera, &lengths, &params, frames, *fps, &|| {}).unwrap())
        };
        // The reach alone: one forward pass of the legs.
        group.bench_function(format!("{name}_reach"), |b| {
            b.iter(|| black_box(reach_legs(camera, &lengths, &params, frames, *fps).unwrap()))
        });
        group.bench_function(format!("{name}_clip"), |b| b.iter(|| one.install(clip)));
        group.bench_function(format!("{name}_clip_two_threads"), |b| b.iter(clip));
        // What follows the lift of a whole clip: the smoothing
        // (`smooth_clip`) and the refit (`refit_clip`), on the lifted clip.
        let reached = reach_legs(camera, &lengths, &params, frames, *fps).unwrap();
        let lifted = lift_clip(camera, &reached, &params, frames, *fps, &|| {}).unwrap();
        let noise = pipeline::scene::keypoint_noise_px(frames);
        group.bench_function(format!("{name}_smooth_refit"), |b| {
            b.iter(|| {
                let mut out = lifted.clone();
                let (sigma, outliers) = (params.clip_smoothing_s, params.clip_smoothing_outliers);
                pipeline::scene::smooth_clip(&mut out, *fps, sigma, outliers, &reached);
                pipeline::refit::refit_clip(&mut out, frames, camera, &reached, &params, noise);
                black_box(out)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, lifter);
criterion_main!(benches);
