//! Criterion benchmark of the lifter: frames per second on one thread, on a
//! fixed synthetic sequence (`synthetic::motion`, 500 frames, 10 s of walking,
//! turning and arm raises) seen by a Human3.6M-like pinhole camera.
//!
//! `cargo bench -p pipeline --bench lifter`; numbers in docs/benchmarks.md.

use std::hint::black_box;

use camera::{Camera, Intrinsics};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use pipeline::{Lifter, Params, observe, synthetic};
use skeleton::Pose2;

fn sequence() -> (Camera, Vec<Pose2>) {
    let camera =
        Camera::pinhole(Intrinsics::new(1145.0, 1144.0, 500.0, 500.0, 1000, 1000).unwrap());
    let frames =
        synthetic::motion(500, 5.0).iter().map(|t| observe(&camera, &t.positions_m)).collect();
    (camera, frames)
}

fn lifter(c: &mut Criterion) {
    let (camera, frames) = sequence();
    let mut group = c.benchmark_group("lifter");
    group.throughput(Throughput::Elements(frames.len() as u64));
    group.sample_size(20);
    group.bench_function("synthetic_500_frames", |b| {
        b.iter(|| {
            let mut lifter = Lifter::new(camera, synthetic::LENGTHS_M, Params::default()).unwrap();
            for f in &frames {
                black_box(lifter.lift(f).unwrap());
            }
        })
    });
    // The same without the fault guards (docs/reliability.md), to show their cost.
    let unguarded = Params {
        jump_reinit: None,
        retry_reprojection_px: None,
        swap_correction: false,
        ..Params::default()
    };
    group.bench_function("synthetic_500_frames_unguarded", |b| {
        b.iter(|| {
            let mut lifter = Lifter::new(camera, synthetic::LENGTHS_M, unguarded.clone()).unwrap();
            for f in &frames {
                black_box(lifter.lift(f).unwrap());
            }
        })
    });
    group.finish();
}

criterion_group!(benches, lifter);
criterion_main!(benches);
