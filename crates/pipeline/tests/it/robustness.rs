//! The lifter under detector faults (issue 8): dropouts, jitter, left/right
//! label swaps, jumps to another person, and absurd coordinates. The output
//! never holds a NaN, gaps are reported, and the accuracy stays within a
//! stated bound of the clean run (docs/reliability.md).

use nalgebra::{Point2, Vector2};
use pipeline::{Frame, Lifter, Params, synthetic};
use proptest::prelude::*;
use skeleton::{Joint, Keypoint, Pose2, Pose3};

use crate::{camera, mpjpe_mm, project};

const FRAMES: usize = 300;

fn clean() -> (Vec<Pose3>, Vec<Pose2>) {
    let cam = camera();
    let truth = synthetic::motion(FRAMES, 5.0);
    let inputs = truth.iter().map(|t| project(&cam, t)).collect();
    (truth, inputs)
}

fn lift(inputs: &[Pose2]) -> Vec<Frame> {
    let mut lifter = Lifter::new(camera(), synthetic::LENGTHS_M, Params::default()).unwrap();
    inputs.iter().map(|f| lifter.lift(f).unwrap()).collect()
}

/// Mean Eq. 37 MPJPE over the frames with a pose, skipping `skip`.
fn mean_mpjpe(out: &[Frame], truth: &[Pose3], skip: &dyn Fn(usize) -> bool) -> f64 {
    let errors: Vec<f64> = out
        .iter()
        .zip(truth)
        .enumerate()
        .filter(|(k, _)| !skip(*k))
        .filter_map(|(_, (f, t))| f.pose.map(|p| mpjpe_mm(&p, t, 5.0)))
        .collect();
    errors.iter().sum::<f64>() / errors.len().max(1) as f64
}

fn all_finite(out: &[Frame]) -> bool {
    out.iter()
        .flat_map(|f| f.pose)
        .all(|p| p.positions_m.iter().all(|q| q.coords.iter().all(|v| v.is_finite())))
}

fn swap_labels(f: &mut Pose2, legs: bool) {
    let pairs = if legs {
        [
            (Joint::LeftHip, Joint::RightHip),
            (Joint::LeftKnee, Joint::RightKnee),
            (Joint::LeftAnkle, Joint::RightAnkle),
        ]
    } else {
        [
            (Joint::LeftShoulder, Joint::RightShoulder),
            (Joint::LeftElbow, Joint::RightElbow),
            (Joint::LeftWrist, Joint::RightWrist),
        ]
    };
    for (l, r) in pairs {
        f.joints.swap(l.index(), r.index());
    }
}

fn shifted(f: &Pose2, by: Vector2<f64>) -> Pose2 {
    let mut out = *f;
    for k in out.joints.iter_mut().flatten() {
        *k = Keypoint::new(k.pixel() + by, k.confidence()).unwrap();
    }
    out
}

/// A seeded generator: a 64-bit LCG, with Box-Muller for normal samples.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
}

#[test]
fn swapped_labels_are_undone_and_flagged() {
    let (truth, mut inputs) = clean();
    let base = mean_mpjpe(&lift(&inputs), &truth, &|_| false);
    for f in &mut inputs[100..140] {
        swap_labels(f, false);
    }
    for f in &mut inputs[200..230] {
        swap_labels(f, true);
    }
    let out = lift(&inputs);
    for (k, f) in out.iter().enumerate() {
        let want = [(100..140).contains(&k), (200..230).contains(&k)];
        assert_eq!(f.diagnostics.swaps, want, "frame {k}");
    }
    let with_swaps = mean_mpjpe(&out, &truth, &|_| false);
    assert!((with_swaps - base).abs() < 1.0, "{with_swaps:.1} mm against {base:.1} mm clean");
    // Without the correction the swaps cost accuracy: the check is worth having
    // (with the orientation weight at 0.1 the solve itself undoes some of the
    // swapped hips: 93.3 against 73.5 mm, where it was more than 20 mm worse
    // at 0.03).
    let mut lifter = Lifter::new(
        camera(),
        synthetic::LENGTHS_M,
        Params { swap_correction: false, ..Params::default() },
    )
    .unwrap();
    let raw: Vec<Frame> = inputs.iter().map(|f| lifter.lift(f).unwrap()).collect();
    let uncorrected = mean_mpjpe(&raw, &truth, &|_| false);
    assert!(uncorrected > base + 10.0, "{uncorrected:.1} mm against {base:.1} mm");
}

#[test]
fn a_jump_to_another_person_reinitializes_and_is_flagged() {
    let (truth, mut inputs) = clean();
    // Frames 150-159: the detector follows someone 300 px to the right, in
    // another pose.
    let other = inputs[40];
    for f in &mut inputs[150..160] {
        *f = shifted(&other, Vector2::new(300.0, 0.0));
    }
    let out = lift(&inputs);
    for k in [150, 160] {
        assert!(
            out[k].diagnostics.jump && out[k].diagnostics.reinitialized,
            "frame {k}: {:?}",
            out[k].diagnostics
        );
    }
    assert_eq!(out.iter().filter(|f| f.diagnostics.jump).count(), 2);
    assert!(all_finite(&out));
    // After the return the lifter is back on the person within a few frames.
    let after = mean_mpjpe(&out[165..], &truth[165..], &|_| false);
    let clean_after = mean_mpjpe(&lift(&clean().1)[165..], &truth[165..], &|_| false);
    assert!(after < clean_after + 10.0, "{after:.1} mm after the jump, {clean_after:.1} mm clean");
}

#[test]
fn a_bad_warm_start_is_retried_from_scratch() {
    let (truth, inputs) = clean();
    // A retry threshold of 5 px; the default (docs/reliability.md) is set from
    // the reprojection errors of real runs. Without the warm damping: with it,
    // LM climbs out of the start below within its ten iterations (1.6 px), and
    // there is nothing left to retry.
    let params =
        Params { retry_reprojection_px: Some(5.0), solver_warm_damping: None, ..Params::default() };
    let mut lifter = Lifter::new(camera(), synthetic::LENGTHS_M, params).unwrap();
    let _ = lifter.lift(&inputs[0]).unwrap();
    // Seed the next frame upside down about the Waist: ten LM iterations from
    // there do not reach a pose that reprojects.
    let mut wrong = truth[1];
    let w = wrong.positions_m[0];
    for p in &mut wrong.positions_m {
        p.y = 2.0 * w.y - p.y;
        p.x = 2.0 * w.x - p.x;
    }
    lifter.seed(Some(wrong));
    let out = lifter.lift(&inputs[1]).unwrap();
    assert!(out.diagnostics.retried && out.diagnostics.reinitialized, "{:?}", out.diagnostics);
    assert!(out.diagnostics.reprojection_px < 1.0, "{:?}", out.diagnostics);
    // Without the retry the same start ends 13 px off.
    let mut lifter = Lifter::new(
        camera(),
        synthetic::LENGTHS_M,
        Params { retry_reprojection_px: None, solver_warm_damping: None, ..Params::default() },
    )
    .unwrap();
    let _ = lifter.lift(&inputs[0]).unwrap();
    lifter.seed(Some(wrong));
    let plain = lifter.lift(&inputs[1]).unwrap();
    assert!(
        !plain.diagnostics.retried && plain.diagnostics.reprojection_px > 5.0,
        "{:?}",
        plain.diagnostics
    );
    assert!(mpjpe_mm(&out.pose.unwrap(), &truth[1], 5.0) < 150.0);
}

#[test]
fn one_outlying_keypoint_is_not_a_bad_start() {
    // The reprojection kernel leaves a keypoint thrown 150 px unfit on
    // purpose, which alone puts the RMS above 20 px (150 / sqrt(15) = 39);
    // the retry judges the median, which the other joints keep low.
    let (_, inputs) = clean();
    let mut lifter = Lifter::new(camera(), synthetic::LENGTHS_M, Params::default()).unwrap();
    for f in &inputs[..10] {
        let _ = lifter.lift(f).unwrap();
    }
    let mut f = inputs[10];
    let j = Joint::LeftWrist.index();
    let k = f.joints[j].unwrap();
    f.joints[j] = Keypoint::new(k.pixel() + Vector2::new(150.0, 0.0), k.confidence());
    let out = lifter.lift(&f).unwrap();
    assert!(out.diagnostics.reprojection_px > 20.0, "{:?}", out.diagnostics);
    assert!(!out.diagnostics.retried, "{:?}", out.diagnostics);
}

#[test]
fn absurd_coordinates_give_gaps_or_finite_poses_never_nan() {
    let (_, inputs) = clean();
    let mut lifter = Lifter::new(camera(), synthetic::LENGTHS_M, Params::default()).unwrap();
    for (k, f) in inputs.iter().take(60).enumerate() {
        let mut f = *f;
        if k % 3 == 1 {
            let big = [1e300, -1e300, 1e12, 1e-300][k % 4];
            f.joints[Joint::LeftWrist.index()] = Keypoint::new(Point2::new(big, big), 1.0);
            f.joints[Joint::Head.index()] = Keypoint::new(Point2::new(-big, 0.0), 1.0);
        }
        let out = lifter.lift(&f).unwrap();
        match out.pose {
            Some(p) => assert!(
                p.positions_m.iter().all(|q| q.coords.iter().all(|v| v.is_finite())),
                "frame {k}"
            ),
            None => assert!(out.diagnostics.gap, "frame {k}"),
        }
    }
}

proptest! {
    // A fixed seed: the bounds below come from measured tails, and the test
    // must not turn on the luck of a draw.
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2022),
        ..ProptestConfig::default()
    })]

    /// Random dropouts (up to 15 % of joints), label swaps (up to three runs
    /// of 5-19 frames, after the first frame) and a 10-frame jump to another
    /// person, on top of jitter (up to 4 px). Jitter alone is the method's
    /// sensitivity to noise, so the faults are judged against the run with the
    /// same jitter and no fault. Bounds (docs/reliability.md): no NaN; every
    /// frame without enough joints is a gap; over the frames outside the jump
    /// and the 10 after it, MPJPE stays below the jitter-only run plus 75 mm,
    /// and the jitter-only run below the clean run plus 40 mm per pixel plus
    /// 100 mm. Over 224 random cases the largest excesses were 60 mm (faults
    /// over jitter alone) and 94 mm (jitter of 1.1 px over clean: a limb held
    /// on its mirrored depth branch for a long stretch).
    #[test]
    fn faults_keep_the_output_finite_and_accuracy_bounded(
        seed in 0u64..10_000,
        dropout in 0.0f64..0.15,
        jitter in 0.0f64..4.0,
        swaps in proptest::collection::vec((1usize..FRAMES - 20, 5usize..20, any::<bool>()), 0..4),
        jump in proptest::option::of(30usize..FRAMES - 40),
    ) {
        let (truth, clean_inputs) = clean();
        let base = mean_mpjpe(&lift(&clean_inputs), &truth, &|_| false);
        let mut rng = Rng(seed);
        let mut jittered = clean_inputs.clone();
        for f in &mut jittered {
            for kp in f.joints.iter_mut().flatten() {
                let d = Vector2::new(rng.normal(), rng.normal()) * jitter;
                *kp = Keypoint::new(kp.pixel() + d, kp.confidence()).unwrap();
            }
        }
        let mut rng = Rng(seed ^ 0x9e37_79b9_7f4a_7c15);
        let mut inputs = jittered.clone();
        for f in &mut inputs {
            for k in f.joints.iter_mut() {
                if rng.uniform() < dropout {
                    *k = None;
                }
            }
        }
        for (start, len, legs) in &swaps {
            for f in &mut inputs[*start..*start + len] {
                swap_labels(f, *legs);
            }
        }
        if let Some(j) = jump {
            let other = clean_inputs[(j + 100) % FRAMES];
            for f in &mut inputs[j..j + 10] {
                *f = shifted(&other, Vector2::new(-250.0, 30.0));
            }
        }
        let out = lift(&inputs);
        prop_assert!(all_finite(&out));
        for (f, i) in out.iter().zip(&inputs) {
            if i.detected() < Params::default().min_joints {
                prop_assert!(f.diagnostics.gap && f.pose.is_none());
            }
        }
        let skip = |k: usize| jump.is_some_and(|j| (j..j + 20).contains(&k));
        let noisy = mean_mpjpe(&lift(&jittered), &truth, &skip);
        let faulty = mean_mpjpe(&out, &truth, &skip);
        prop_assert!(faulty <= noisy + 75.0, "{faulty:.1} mm with faults, {noisy:.1} mm with the jitter alone");
        prop_assert!(noisy <= base + 40.0 * jitter + 100.0, "{noisy:.1} mm with {jitter:.1} px jitter, {base:.1} mm clean");
    }
}
