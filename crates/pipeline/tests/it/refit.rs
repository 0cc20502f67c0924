//! The whole-clip refit: smoothed joints back towards their keypoints' rays,
//! on their bones, on the depth branches they had.

use camera::dual_point;
use pipeline::refit::{Refitter, anchor_weight, refit_clip};
use pipeline::{Diagnostics, Frame, Params, synthetic};
use proptest::prelude::*;
use skeleton::{Joint, Pose2, Pose3};

use crate::{camera, jittered, posed, project};

/// Mean pixel distance of every joint's projection from its keypoint.
fn reprojection_px(frames: &[Frame], keypoints: &[Pose2]) -> f64 {
    let cam = camera();
    let mut sum = 0.0;
    for (f, k) in frames.iter().zip(keypoints) {
        let p = f.pose.unwrap();
        for j in Joint::ALL {
            let px = cam.project(&p.get(j)).unwrap();
            sum += (px - k.get(j).unwrap().pixel()).norm();
        }
    }
    sum / (15 * frames.len()) as f64
}

/// Mean distance of every joint from the truth, metres.
fn error_m(frames: &[Frame], truth: &[Pose3]) -> f64 {
    let sum: f64 = frames
        .iter()
        .zip(truth)
        .map(|(f, t)| {
            let p = f.pose.unwrap();
            Joint::ALL.iter().map(|&j| (p.get(j) - t.get(j)).norm()).sum::<f64>()
        })
        .sum();
    sum / (15 * frames.len()) as f64
}

/// Which side of its parent each child lies along its camera ray, where it
/// lies more than `margin_m` from it: +1 deeper, -1 nearer, 0 too close.
fn sides(pose: &Pose3, margin_m: f64) -> Vec<i8> {
    Joint::ALL[1..]
        .iter()
        .map(|&j| {
            let (c, p) = (pose.get(j), pose.get(j.parent().unwrap()));
            let along = (c - p).dot(&c.coords.normalize());
            if along > margin_m {
                1
            } else if along < -margin_m {
                -1
            } else {
                0
            }
        })
        .collect()
}

/// Whether `joint` is `root` or hangs from it.
fn hangs_from(joint: Joint, root: Joint) -> bool {
    std::iter::successors(Some(joint), |j| j.parent()).any(|j| j == root)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// On clean 2D, a clip blurred off its rays comes back to them, nearer
    /// the truth, with exact bones and every bone that was clearly on one
    /// side of its parent still on that side.
    #[test]
    fn the_refit_brings_a_blurred_clip_back_to_its_keypoints(
        seed in 0u64..1000,
        depth in 3.5f64..7.0,
        blur_cm in 1.0f64..3.0,
    ) {
        let truth = synthetic::motion(60, depth);
        let keypoints: Vec<Pose2> = truth.iter().map(|t| project(&camera(), t)).collect();
        let lengths = synthetic::LENGTHS_M;
        let params = Params::default();
        let before = jittered(&truth, blur_cm / 100.0 / 3f64.sqrt(), seed);
        let mut after = before.clone();
        refit_clip(&mut after, &keypoints, &camera(), &lengths, &params, Some(0.0));
        let (r0, r1) = (reprojection_px(&before, &keypoints), reprojection_px(&after, &keypoints));
        prop_assert!(r1 < 0.5 * r0, "reprojection {r1:.2} px after, {r0:.2} before");
        let (e0, e1) = (error_m(&before, &truth), error_m(&after, &truth));
        prop_assert!(e1 < e0, "error {e1:.4} m after, {e0:.4} before");
        for (a, b) in after.iter().zip(&before) {
            let (a, b) = (a.pose.unwrap(), b.pose.unwrap());
            for (got, want) in a.bone_lengths_m().iter().zip(&lengths) {
                prop_assert!((got - want).abs() < 1e-9);
            }
            for (x, y) in sides(&a, 0.0).iter().zip(sides(&b, 0.08)) {
                prop_assert!(y == 0 || *x == y, "a bone changed its depth side");
            }
        }
    }

    /// A pose on its rays with its bones exact is a fixed point, on whichever
    /// depth branch each limb lies: the refit re-chooses no branch.
    #[test]
    fn a_pose_on_its_rays_stays_on_its_branches(
        k in 0usize..1000,
        depth in 3.5f64..7.0,
        flips in proptest::collection::vec(any::<bool>(), 14),
    ) {
        let mut pose = synthetic::frame(k, depth);
        for (&j, &flip) in Joint::ALL[1..].iter().zip(&flips) {
            let parent = pose.get(j.parent().unwrap());
            if let (true, Some(d)) = (flip, dual_point(&pose.get(j), &parent)) {
                // The subtree moves with the joint it hangs from; the keypoints are
        // the flipped pose's own projections.
                let shift = d - pose.get(j);
                for c in Joint::ALL {
                    if hangs_from(c, j) {
                        pose.positions_m[c.index()] += shift;
                    }
                }
            }
        }
        let keypoints = [project(&camera(), &pose)];
        let mut clip = [posed(pose)];
        refit_clip(&mut clip, &keypoints, &camera(), &pose.bone_lengths_m(), &Params::default(), Some(0.0));
        let got = clip[0].pose.unwrap();
        for j in Joint::ALL {
            prop_assert!((got.get(j) - pose.get(j)).norm() < 1e-6, "{j:?} moved");
        }
    }
}

/// The noisier the 2D, the heavier the anchor and the less the keypoints
/// move the clip; off, nothing moves; gaps stay gaps.
#[test]
fn jittery_keypoints_pull_less_and_off_is_off() {
    let params = Params::default();
    let n0 = params.refit_noise_px;
    let w: Vec<f64> =
        [0.0, n0, 2.0, 5.0].iter().map(|&j| anchor_weight(&params, Some(j)).unwrap()).collect();
    assert!(w.windows(2).all(|p| p[0] < p[1]), "{w:?}");
    assert_eq!(anchor_weight(&params, None), anchor_weight(&params, Some(0.0)));
    assert!((w[1] / w[0] - 2.0).abs() < 1e-12, "twice at refit_noise_px");

    let truth = synthetic::motion(30, 5.0);
    let keypoints: Vec<Pose2> = truth.iter().map(|t| project(&camera(), t)).collect();
    let lengths = synthetic::LENGTHS_M;
    let mut before = jittered(&truth, 0.02, 3);
    before[10] = Frame { pose: None, diagnostics: Diagnostics::default() };
    // How far the refit clip projects from its keypoints, pixels, and how
    // far it moved, metres.
    let refit = |jitter: Option<f64>, params: &Params| {
        let mut clip = before.clone();
        refit_clip(&mut clip, &keypoints, &camera(), &lengths, params, jitter);
        assert!(clip[10].pose.is_none(), "a gap got a pose");
        let posed: Vec<usize> = (0..clip.len()).filter(|&i| i != 10).collect();
        let pick = |c: &[Frame]| posed.iter().map(|&i| c[i]).collect::<Vec<_>>();
        let kp: Vec<Pose2> = posed.iter().map(|&i| keypoints[i]).collect();
        let moved: f64 = pick(&clip)
            .iter()
            .zip(pick(&before))
            .map(|(a, b)| {
                let (a, b) = (a.pose.unwrap(), b.pose.unwrap());
                Joint::ALL.iter().map(|&j| (a.get(j) - b.get(j)).norm()).sum::<f64>()
            })
            .sum();
        (reprojection_px(&pick(&clip), &kp), moved)
    };
    let (clean, noisy) = (refit(Some(0.0), &params), refit(Some(5.0), &params));
    assert!(
        clean.0 < 0.7 * noisy.0,
        "{:.2} px from the keypoints on clean 2D, {:.2} px on 5 px of jitter",
        clean.0,
        noisy.0
    );
    let off = Params { refit_anchor: None, ..Params::default() };
    assert_eq!(refit(Some(0.0), &off).1, 0.0);
    assert!(Params::paper().refit_anchor.is_none());
    // One frame at a time, as a stream refits, it is the whole clip's refit;
    // with no smoothing to undo there is none.
    let mut whole = before.clone();
    refit_clip(&mut whole, &keypoints, &camera(), &lengths, &params, Some(1.0));
    let mut r = Refitter::new(&camera(), &lengths, &params, Some(1.0)).unwrap();
    let mut one = before.clone();
    for (f, k) in one.iter_mut().zip(&keypoints) {
        r.refit(f, k);
    }
    assert_eq!(
        one.iter().map(|f| f.pose).collect::<Vec<_>>(),
        whole.iter().map(|f| f.pose).collect::<Vec<_>>()
    );
    let unsmoothed = Params { clip_smoothing_s: 0.0, ..params.clone() };
    assert!(Refitter::new(&camera(), &lengths, &unsmoothed, None).is_none());
    assert!(Refitter::new(&camera(), &lengths, &off, None).is_none());
}
