//! The lifter, with the depth follower before it and the fixed-lag smoother
//! and the refit after it, allocates nothing per frame in the steady state.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use pipeline::{Lifter, Params, synthetic};

use crate::{camera, project};

struct Counting;

thread_local! {
    static ON: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; the counter is a thread-local Cell.
#[expect(unsafe_code, reason = "a counting global allocator needs `unsafe impl GlobalAlloc`")]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ON.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        if ON.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn steady_state_lifting_allocates_nothing() {
    let cam = camera();
    let inputs: Vec<_> = synthetic::motion(300, 5.0).iter().map(|t| project(&cam, t)).collect();
    let params = Params::streaming();
    let mut lifter = Lifter::new(cam, synthetic::LENGTHS_M, params.clone()).unwrap();
    let mut follower =
        pipeline::scene::DepthFollower::new(&cam, &synthetic::LENGTHS_M, &params, synthetic::FPS)
            .unwrap();
    let mut follow = |lifter: &mut Lifter, f: &skeleton::Pose2| {
        if let Some(d) = follower.push(f) {
            lifter.set_depth(d);
        }
    };
    for f in &inputs[..50] {
        follow(&mut lifter, f);
        lifter.lift(f).unwrap();
    }
    let mut smoother = pipeline::scene::FixedLag::new(50.0, 0.2, 10, synthetic::LENGTHS_M);
    let mut refit =
        pipeline::refit::Refitter::new(&cam, &synthetic::LENGTHS_M, &params, Some(0.5)).unwrap();
    let mut keypoints =
        pipeline::scene::KeypointFollower::new(synthetic::FPS, params.keypoint_smoothing_s)
            .unwrap();
    for f in &inputs[..50] {
        keypoints.push(&mut f.clone());
    }
    let mut floor = pipeline::scene::FloorFollower::new(
        pipeline::scene::mounting_up(0.0, 0.0),
        synthetic::LENGTHS_M[0],
    );
    COUNT.with(|c| c.set(0));
    ON.with(|c| c.set(true));
    let mut returned = 0;
    for (i, f) in inputs.iter().enumerate().skip(50) {
        let mut f = *f;
        keypoints.push(&mut f);
        follow(&mut lifter, &f);
        let mut lifted = lifter.lift(&f).unwrap();
        floor.push(&mut lifted, &f);
        if let Some(mut out) = smoother.push(lifted) {
            refit.refit(&mut out, &inputs[i - 10]);
            returned += 1;
        }
    }
    ON.with(|c| c.set(false));
    let n = COUNT.with(Cell::get);
    assert_eq!(n, 0, "250 warm frames allocated {n} times");
    assert_eq!(returned, 250 - 10);
}
