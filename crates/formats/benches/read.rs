//! Criterion benchmark of the readers, in bytes per second: an OpenPose
//! directory (one JSON file per frame, BODY_25, as OpenPose writes them) and a
//! MediaPipe Tasks-API CSV, each of 2,000 frames of the synthetic motion; and,
//! in frames per second, tracking nine people through 2,000 frames.
//!
//! `cargo bench -p formats --bench read`; numbers in docs/benchmarks.md.

use std::hint::black_box;
use std::path::{Path, PathBuf};

use camera::{Camera, Intrinsics};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use formats::keypoints::{Person, ReadOptions, read};
use formats::track::{TrackParams, track};
use skeleton::{HeadPoint, Joint, Layout, Pose2, Source};

const FRAMES: usize = 2000;

fn poses() -> Vec<Pose2> {
    let camera =
        Camera::pinhole(Intrinsics::new(1145.0, 1144.0, 500.0, 500.0, 1000, 1000).unwrap());
    pipeline::synthetic::motion(FRAMES, 4.5)
        .iter()
        .map(|p| pipeline::observe(&camera, &p.positions_m))
        .collect()
}

/// The layout's keypoints that give back `pose`, the rest at confidence 0.
fn keypoints(layout: Layout, pose: &Pose2) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; layout.keypoint_count()];
    for joint in Joint::ALL {
        let Some(k) = pose.get(joint) else { continue };
        if let Some(Source::Keypoint(i)) = layout.sources(joint, HeadPoint::Face).first() {
            out[*i] = [k.pixel().x, k.pixel().y, 0.9];
        }
    }
    out
}

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("formats-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn size(path: &Path) -> u64 {
    if path.is_dir() {
        std::fs::read_dir(path).unwrap().map(|e| e.unwrap().metadata().unwrap().len()).sum()
    } else {
        std::fs::metadata(path).unwrap().len()
    }
}

fn readers(c: &mut Criterion) {
    let frames = poses();
    let dir = scratch();
    let openpose = dir.join("openpose");
    std::fs::create_dir_all(&openpose).unwrap();
    for (i, p) in frames.iter().enumerate() {
        let k: Vec<String> = keypoints(Layout::OpenPoseBody25, p)
            .iter()
            .map(|k| format!("{:.3},{:.3},{:.4}", k[0], k[1], k[2]))
            .collect();
        let doc = format!(
            "{{\"version\":1.3,\"people\":[{{\"person_id\":[-1],\"pose_keypoints_2d\":[{}],\"face_keypoints_2d\":[],\"hand_left_keypoints_2d\":[],\"hand_right_keypoints_2d\":[]}}]}}",
            k.join(",")
        );
        std::fs::write(openpose.join(format!("clip_{i:012}_keypoints.json")), doc).unwrap();
    }
    let csv = dir.join("landmarks.csv");
    let mut text = String::from("frame_number,timestamp");
    for j in 0..33 {
        for a in ["x", "y", "z", "visibility", "presence"] {
            text += &format!(",landmark_{j}_{a}");
        }
    }
    for (i, p) in frames.iter().enumerate() {
        text += &format!("\r\n{i},{}", i * 33);
        for k in keypoints(Layout::MediaPipe33, p) {
            text += &format!(",{:.6},{:.6},-0.1,{:.4},0.99", k[0] / 1000.0, k[1] / 1000.0, k[2]);
        }
    }
    std::fs::write(&csv, text).unwrap();

    let mut group = c.benchmark_group("read");
    group.sample_size(20);
    group.throughput(Throughput::Bytes(size(&openpose)));
    group.bench_function("openpose_dir_2000_frames", |b| {
        b.iter(|| black_box(read(&openpose, &ReadOptions::default()).unwrap()))
    });
    let options = ReadOptions { image_size: Some((1000, 1000)), ..ReadOptions::default() };
    group.throughput(Throughput::Bytes(size(&csv)));
    group.bench_function("mediapipe_csv_2000_frames", |b| {
        b.iter(|| black_box(read(&csv, &options).unwrap()))
    });
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

/// Nine people of the synthetic motion side by side on a 1920-pixel-wide
/// image, each at its own phase, listed in a new order in every frame.
fn crowd() -> Vec<Vec<Person>> {
    let camera =
        Camera::pinhole(Intrinsics::new(1500.0, 1500.0, 960.0, 540.0, 1920, 1080).unwrap());
    (0..FRAMES)
        .map(|t| {
            let mut frame: Vec<Person> = (0..9)
                .map(|p| {
                    let pose = pipeline::synthetic::frame(t + 211 * p, 8.0);
                    let shift = nalgebra::Vector3::new(-4.0 + p as f64, 0.0, 0.0);
                    let joints = pose.positions_m.map(|q| q + shift);
                    Person { pose: pipeline::observe(&camera, &joints), track: None, score: 1.0 }
                })
                .collect();
            frame.rotate_left(t % 9);
            frame
        })
        .collect()
}

fn tracking(c: &mut Criterion) {
    let people = crowd();
    let mut group = c.benchmark_group("track");
    group.sample_size(20);
    group.throughput(Throughput::Elements(FRAMES as u64));
    group.bench_function("nine_people_2000_frames", |b| {
        b.iter(|| {
            let tracks = track(black_box(&people), &TrackParams::default());
            assert_eq!(tracks.len(), 9);
            black_box(tracks)
        })
    });
    group.finish();
}

criterion_group!(benches, readers, tracking);
criterion_main!(benches);
