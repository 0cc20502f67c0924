//! The lifter on a synthetic motion, and its contracts.

use constraints::{Side, leg_joints};
use pipeline::{
    Frame, Lifter, Params, bone_lengths, lift_clip, lift_clip_at, lift_sequences,
    recover_proportions, spine_length_at_depth, synthetic,
};
use skeleton::{Joint, Pose2};

use crate::{camera, mpjpe_mm, project};

fn frames(n: usize) -> (Vec<skeleton::Pose3>, Vec<Pose2>) {
    let cam = camera();
    let truth = synthetic::motion(n, 5.0);
    let inputs = truth.iter().map(|t| project(&cam, t)).collect();
    (truth, inputs)
}

#[test]
fn a_synthetic_walk_is_recovered() {
    // Step 1 from the 2D alone, then the streaming lifter over 20 s of walking,
    // turning and arm raises.
    let (truth, inputs) = frames(1000);
    let params = Params::default();
    let proportions = recover_proportions(&[vec![inputs.clone()]], &params).unwrap();
    let spine =
        spine_length_at_depth(&inputs, &camera(), params.supposed_depth_m, params.spine_quantile)
            .unwrap();
    let lengths = bone_lengths(&proportions, spine);
    let mut lifter = Lifter::new(camera(), lengths, params.clone()).unwrap();
    let mut errors = Vec::new();
    let mut worst_bone = 0.0f64;
    for (t, f) in truth.iter().zip(&inputs) {
        let out = lifter.lift(f).unwrap();
        let pose = out.pose.unwrap();
        assert!(pose.positions_m.iter().all(|p| p.coords.iter().all(|v| v.is_finite())));
        errors.push(mpjpe_mm(&pose, t, params.supposed_depth_m));
        for (got, want) in pose.bone_lengths_m().iter().zip(&lengths) {
            worst_bone = worst_bone.max((got - want).abs() / want);
        }
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    eprintln!(
        "synthetic walk: MPJPE {mean:.1} mm, worst bone deviation {:.1} %",
        worst_bone * 100.0
    );
    // Bounds from the measured run, 80 mm and 1.6 % (docs/pipeline.md): this
    // walk in place faces the camera, so every leg swing crosses the image
    // plane where a limb's two depth solutions meet, the hardest monocular case.
    // Mean MPJPE under 100 mm, no bone more than 5 % off its recovered length.
    assert!(mean < 100.0, "mean MPJPE {mean:.1} mm");
    assert!(worst_bone < 0.05, "a bone deviates {:.1} % from its length", worst_bone * 100.0);
}

#[test]
fn lifting_is_deterministic() {
    let (_, inputs) = frames(200);
    let run = || {
        let mut lifter = Lifter::new(camera(), synthetic::LENGTHS_M, Params::default()).unwrap();
        inputs.iter().map(|f| lifter.lift(f).unwrap()).collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

/// Many clips at once are each lifted as one clip is: its own thighs' reach,
/// then the whole clip.
#[test]
fn the_batch_helper_equals_one_by_one() {
    let (_, inputs) = frames(120);
    let sequences = vec![inputs[..60].to_vec(), inputs[60..].to_vec(), inputs[30..90].to_vec()];
    let params = Params::default();
    // Short thighs, so that the reach has work to do.
    let mut lengths = synthetic::LENGTHS_M;
    for t in thighs() {
        lengths[t] *= 0.85;
    }
    let batch = lift_sequences(&camera(), &lengths, &params, &sequences, synthetic::FPS).unwrap();
    let mut reached = 0;
    for (seq, (out, got)) in sequences.iter().zip(&batch) {
        let want = pipeline::reach_legs(&camera(), &lengths, &params, seq, synthetic::FPS).unwrap();
        assert_eq!(&want, got);
        reached += usize::from(thighs().iter().all(|&t| got[t] > lengths[t]));
        let one = lift_clip(&camera(), &want, &params, seq, synthetic::FPS, &|| {}).unwrap();
        assert_eq!(&one, out);
    }
    assert_eq!(reached, sequences.len(), "every clip's thighs were lengthened");
}

/// Lifts `inputs` one frame at a time, in the given order.
fn one_pass<'a>(inputs: impl Iterator<Item = &'a Pose2>, params: &Params) -> Vec<Frame> {
    let mut lifter = Lifter::new(camera(), synthetic::LENGTHS_M, params.clone()).unwrap();
    inputs.map(|f| lifter.lift(f).unwrap()).collect()
}

#[test]
fn a_clip_takes_each_part_from_the_pass_that_solved_it_at_the_lower_cost() {
    use skeleton::Joint::*;
    let (_, inputs) = frames(300);
    // The passes alone, against the plain lifter at the supposed depth.
    let params = Params { depth_window_s: 0.0, ..Params::default() };
    let calls = std::sync::atomic::AtomicUsize::new(0);
    let tick = || {
        calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    };
    let clip = lift_clip(&camera(), &synthetic::LENGTHS_M, &params, &inputs, synthetic::FPS, &tick)
        .unwrap();
    assert_eq!(calls.into_inner(), 2 * inputs.len(), "both passes report progress");
    // On one thread the same, to the bit.
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let alone = one.install(|| {
        lift_clip(&camera(), &synthetic::LENGTHS_M, &params, &inputs, synthetic::FPS, &|| {})
    });
    assert_eq!(alone.unwrap(), clip);
    let forward = one_pass(inputs.iter(), &params);
    let mut backward = one_pass(inputs.iter().rev(), &params);
    backward.reverse();
    let (legs, upper) = (
        [Waist, LeftHip, LeftKnee, LeftAnkle, RightHip, RightKnee, RightAnkle],
        [Neck, Head, LeftShoulder, LeftElbow, LeftWrist, RightShoulder, RightElbow, RightWrist],
    );
    let (mut from_backward, mut mixed, mut blended) = (0, 0, 0);
    let ratio = params.blend_cost_ratio.unwrap();
    for ((c, f), b) in clip.iter().zip(&forward).zip(&backward) {
        let [legs_b, upper_b] = c.diagnostics.backward;
        let (pf, pb) = (f.pose.unwrap(), b.pose.unwrap());
        let differ = |joints: &[skeleton::Joint]| {
            joints.iter().any(|&j| (pf.get(j) - pb.get(j)).norm() > pipeline::AGREE_M)
        };
        let close = |x: f64, y: f64| (x - y).abs() <= ratio * x.min(y);
        let alike = (differ(&legs) || differ(&upper))
            && (!differ(&legs) || close(f.diagnostics.legs.cost, b.diagnostics.legs.cost))
            && (!differ(&upper) || close(f.diagnostics.upper.cost, b.diagnostics.upper.cost));
        // Passes that fit the frame alike give their mean, bones set back.
        assert_eq!(c.diagnostics.blended, alike);
        if alike {
            blended += 1;
            let pose = c.pose.unwrap();
            assert_eq!(c.diagnostics.backward, [false, false]);
            for (got, want) in pose.bone_lengths_m().iter().zip(&synthetic::LENGTHS_M) {
                assert!((got - want).abs() < 1e-6 * want, "bone {got} against {want}");
            }
            // Setting the bones back moves the mean by less than the passes lie apart.
            let apart = (0..skeleton::NUM_JOINTS)
                .map(|k| (pf.positions_m[k] - pb.positions_m[k]).norm())
                .fold(0.0, f64::max);
            for j in skeleton::Joint::ALL {
                let mean = nalgebra::center(&pf.get(j), &pb.get(j));
                assert!((pose.get(j) - mean).norm() <= apart + 1e-9, "{j:?}");
            }
            continue;
        }
        // Where the passes agree on a part, it is the forward pass's.
        assert_eq!(legs_b, differ(&legs) && b.diagnostics.legs.cost < f.diagnostics.legs.cost);
        // Where the input breaks is the forward pass's to say.
        assert_eq!(c.diagnostics.reinitialized, f.diagnostics.reinitialized);
        let pose = c.pose.unwrap();
        let pass = |backward: bool| if backward { b.pose.unwrap() } else { f.pose.unwrap() };
        for j in legs {
            assert!((pose.get(j) - pass(legs_b).get(j)).norm() < 1e-9, "{j:?}");
        }
        if upper_b != legs_b {
            mixed += 1;
            assert_eq!(
                upper_b,
                differ(&upper) && b.diagnostics.upper.cost < f.diagnostics.upper.cost
            );
            // Moved onto the other pass's hips, at most about as far as those lay apart.
            for j in upper {
                let moved = (pose.get(j) - pass(upper_b).get(j)).norm();
                assert!(moved < 3.0 * pipeline::HIP_TOLERANCE_M, "{j:?} moved {moved} m");
            }
        }
        for (got, want) in pose.bone_lengths_m().iter().zip(&synthetic::LENGTHS_M) {
            assert!((got - want).abs() < 1e-6 * want, "bone {got} against {want}");
        }
        from_backward += usize::from(legs_b);
    }
    // The walk crosses the image plane often: the passes disagree somewhere.
    assert!(from_backward > 0 && from_backward < inputs.len(), "{from_backward} backward");
    assert!(mixed > 0, "no frame mixes the passes");
    assert!(blended > 0 && blended < inputs.len(), "{blended} frames blended");
    // Without the option, or with interval sampling, the clip is the forward pass.
    for params in [
        Params { both_directions: false, ..params.clone() },
        Params { interval: 2, ..params.clone() },
    ] {
        let clip =
            lift_clip(&camera(), &synthetic::LENGTHS_M, &params, &inputs, synthetic::FPS, &|| {});
        assert_eq!(clip.unwrap(), one_pass(inputs.iter(), &params));
    }
}

#[test]
fn frames_with_too_few_joints_are_gaps_and_the_lifter_reinitializes() {
    let (_, inputs) = frames(30);
    let mut lifter = Lifter::new(camera(), synthetic::LENGTHS_M, Params::default()).unwrap();
    let first = lifter.lift(&inputs[0]).unwrap();
    assert!(first.diagnostics.reinitialized && first.diagnostics.solved);
    let warm = lifter.lift(&inputs[1]).unwrap();
    assert!(!warm.diagnostics.reinitialized);
    let mut sparse = inputs[2];
    for j in &Joint::ALL[5..] {
        sparse.joints[j.index()] = None;
    }
    let gap = lifter.lift(&sparse).unwrap();
    assert!(gap.pose.is_none() && gap.diagnostics.gap && !gap.diagnostics.solved);
    let after = lifter.lift(&inputs[3]).unwrap();
    assert!(after.pose.is_some() && after.diagnostics.reinitialized);
    // Missing joints within a usable frame are lifted from what is there.
    let mut partial = inputs[4];
    partial.joints[Joint::LeftWrist.index()] = None;
    let out = lifter.lift(&partial).unwrap();
    let p = out.pose.unwrap();
    assert!(p.positions_m.iter().all(|q| q.coords.iter().all(|v| v.is_finite())));
}

#[test]
fn interval_sampling_repeats_the_last_solved_pose() {
    let (_, inputs) = frames(9);
    let params = Params { interval: 4, ..Params::default() };
    let mut lifter = Lifter::new(camera(), synthetic::LENGTHS_M, params).unwrap();
    let out: Vec<_> = inputs.iter().map(|f| lifter.lift(f).unwrap()).collect();
    let solved: Vec<bool> = out.iter().map(|f| f.diagnostics.solved).collect();
    assert_eq!(solved, [true, false, false, false, true, false, false, false, true]);
    assert_eq!(out[1].pose, out[0].pose);
    assert_ne!(out[4].pose, out[0].pose);
}

#[test]
fn every_stage_can_be_switched_off() {
    // With every soft term and correction off the lifter still runs (the first
    // point of the paper's ablation, Figure 16), and the result differs.
    let (truth, inputs) = frames(300);
    let mut bare = Params::default();
    bare.terms.orientation = 0.0;
    bare.terms.shoulder_hip = 0.0;
    bare.terms.leg_suppression = 0.0;
    bare.terms.arm_suppression = 0.0;
    bare.corrections = pipeline::CorrectionSwitches {
        legs: false,
        neck: false,
        arms: false,
        ..Default::default()
    };
    let run = |p: &Params| {
        let mut lifter = Lifter::new(camera(), synthetic::LENGTHS_M, p.clone()).unwrap();
        let e: f64 = inputs
            .iter()
            .zip(&truth)
            .map(|(f, t)| mpjpe_mm(&lifter.lift(f).unwrap().pose.unwrap(), t, p.supposed_depth_m))
            .sum();
        e / inputs.len() as f64
    };
    let (full, none) = (run(&Params::default()), run(&bare));
    assert!(full.is_finite() && none.is_finite() && full != none, "{full} vs {none}");
}

#[test]
fn parameters_round_trip_through_ron_and_are_checked() {
    let mut p = Params { supposed_depth_m: 4.0, ..Params::default() };
    p.terms.bone_length = 3.5;
    p.corrections.arms = false;
    let text = p.to_ron().unwrap();
    assert_eq!(Params::from_ron(&text).unwrap(), p);
    // Missing fields take their defaults.
    let partial = Params::from_ron("(interval: 4)").unwrap();
    assert_eq!(partial, Params { interval: 4, ..Params::default() });
    assert!(
        Params::from_ron("(supposed_depth_m: -1.0)")
            .unwrap_err()
            .to_string()
            .contains("supposed_depth_m")
    );
    assert!(
        Params::from_ron("(terms: (reprojection_cauchy_spine: -0.04))")
            .unwrap_err()
            .to_string()
            .contains("terms.reprojection_cauchy_spine")
    );
    assert!(Params::from_ron("(no_such_field: 1)").is_err());
    assert!(Lifter::new(camera(), [0.0; 14], Params::default()).is_err());
}

#[test]
fn proportions_are_recovered_from_the_2d_alone() {
    // Eqs. 1-4 on the synthetic walk seen from two views.
    let cam = camera();
    let truth = synthetic::motion(500, 5.0);
    let front: Vec<Pose2> = truth.iter().map(|t| project(&cam, t)).collect();
    let shifted: Vec<Pose2> =
        synthetic::motion(500, 6.0).iter().map(|t| project(&cam, t)).collect();
    let s = recover_proportions(&[vec![front, shifted]], &Params::default()).unwrap();
    let true_s = skeleton::proportions(&synthetic::LENGTHS_M).unwrap();
    let err: f64 = s.iter().zip(&true_s).map(|(a, b)| (a - b).abs()).sum::<f64>() / 14.0;
    eprintln!("proportion error {err:.3}");
    // Measured 0.010 (the paper reports 0.012 with ground-truth 2D, Table 3).
    assert!(err < 0.02, "mean proportion error {err:.3}");
    assert!(recover_proportions(&[vec![vec![Pose2::default()]]], &Params::default()).is_err());
}

#[test]
fn a_whole_clip_follows_a_person_who_walks_towards_the_camera() {
    // The walk carried from 6.5 m to 4 m away over 10 s, lifted with its
    // true (metric) bone lengths: the Waist should follow the person.
    let n = 500;
    let truth: Vec<skeleton::Pose3> = synthetic::motion(n, 5.0)
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let dz = 1.5 - 2.5 * k as f64 / (n - 1) as f64;
            skeleton::Pose3 {
                positions_m: p.positions_m.map(|q| q + nalgebra::Vector3::new(0.0, 0.0, dz)),
            }
        })
        .collect();
    let inputs: Vec<Pose2> = truth.iter().map(|t| project(&camera(), t)).collect();
    let lengths = truth[0].bone_lengths_m();
    let relative_mm = |clip: &[Frame]| {
        let mut sum = 0.0;
        for (f, t) in clip.iter().zip(&truth) {
            let p = f.pose.unwrap();
            let (e0, t0) = (p.get(Joint::Waist), t.get(Joint::Waist));
            sum += Joint::ALL[1..]
                .iter()
                .map(|&j| ((p.get(j) - e0) - (t.get(j) - t0)).norm())
                .sum::<f64>()
                / 14.0;
        }
        1000.0 * sum / clip.len() as f64
    };
    let params = Params::default();
    let tracked = lift_clip(&camera(), &lengths, &params, &inputs, synthetic::FPS, &|| {}).unwrap();
    let fixed = Params { depth_window_s: 0.0, ..Params::default() };
    let held = lift_clip(&camera(), &lengths, &fixed, &inputs, synthetic::FPS, &|| {}).unwrap();
    let depth_error = tracked
        .iter()
        .zip(&truth)
        .map(|(f, t)| (f.pose.unwrap().get(Joint::Waist).z / t.get(Joint::Waist).z - 1.0).abs())
        .fold(0.0, f64::max);
    let (a, b) = (relative_mm(&tracked), relative_mm(&held));
    eprintln!("approach: tracked {a:.1} mm, held at 5 m {b:.1} mm, worst depth {depth_error:.3}");
    // Measured: 54.7 mm against 141.6, the Waist within 10.3 % of the person's
    // depth (the window's farthest runs ahead of a person who approaches, and
    // the track's smoothing lags at the clip's ends).
    assert!(depth_error < 0.15, "the Waist strays {:.1} % from the person", depth_error * 100.0);
    assert!(a < 0.6 * b, "tracked {a:.1} mm against {b:.1} held at the supposed depth");
}

#[test]
fn given_depths_must_be_one_positive_depth_per_frame_and_the_supposed_one_changes_nothing() {
    let (_, inputs) = frames(60);
    let params = Params { depth_window_s: 0.0, ..Params::default() };
    let lengths = synthetic::LENGTHS_M;
    let at = |d: &[f64]| lift_clip_at(&camera(), &lengths, &params, &inputs, Some(d), &|| {});
    assert!(at(&[5.0; 59]).is_err());
    let mut bad = vec![5.0; 60];
    bad[7] = f64::NAN;
    assert!(at(&bad).is_err());
    bad[7] = -1.0;
    assert!(at(&bad).is_err());
    let held = lift_clip(&camera(), &lengths, &params, &inputs, synthetic::FPS, &|| {}).unwrap();
    assert_eq!(at(&[params.supposed_depth_m; 60]).unwrap(), held);
}

/// On the synthetic walk seen from `lift_m` higher than the test camera, with
/// the true lengths, the share of frames (where the side matters) in which the
/// lifted `joints` lie on the other side of their parents along their rays
/// than the truth, with the parameters `set` gives.
fn wrong_side(lift_m: f64, joints: [Joint; 2], set: impl Fn(&mut Params)) -> f64 {
    wrong_side_in(&lifted_walk(lift_m, |_, p| p), joints, set)
}

/// The synthetic walk, each frame changed by `change`, seen from `lift_m`
/// higher than the test camera.
fn lifted_walk(
    lift_m: f64,
    change: impl Fn(usize, skeleton::Pose3) -> skeleton::Pose3,
) -> Vec<skeleton::Pose3> {
    synthetic::motion(1000, 5.0)
        .into_iter()
        .enumerate()
        .map(|(k, p)| skeleton::Pose3 {
            positions_m: change(k, p)
                .positions_m
                .map(|q| q + nalgebra::Vector3::new(0.0, lift_m, 0.0)),
        })
        .collect()
}

/// [`wrong_side`] on the motion `truth`.
fn wrong_side_in(truth: &[skeleton::Pose3], joints: [Joint; 2], set: impl Fn(&mut Params)) -> f64 {
    let inputs: Vec<Pose2> = truth.iter().map(|t| project(&camera(), t)).collect();
    let mut params = Params::default();
    set(&mut params);
    let mut lifter = Lifter::new(camera(), truth[0].bone_lengths_m(), params).unwrap();
    let (mut wrong, mut counted) = (0, 0);
    for (t, f) in truth.iter().zip(&inputs) {
        let pose = lifter.lift(f).unwrap().pose.unwrap();
        for j in joints {
            let parent = j.parent().unwrap();
            let ray = t.get(j).coords.normalize();
            let along = (t.get(j) - t.get(parent)).dot(&ray);
            if along.abs() > 0.05 {
                counted += 1;
                wrong += usize::from((pose.get(j) - pose.get(parent)).dot(&ray) * along < 0.0);
            }
        }
    }
    assert!(counted > 100, "only {counted} sides matter");
    wrong as f64 / counted as f64
}

/// [`wrong_side`] with the defaults and with `off` applied: a term's share
/// of wrong sides with it and without it.
fn with_and_without(lift_m: f64, joints: [Joint; 2], off: impl Fn(&mut Params)) -> (f64, f64) {
    (wrong_side(lift_m, joints, |_| {}), wrong_side(lift_m, joints, off))
}

#[test]
fn the_knee_term_puts_more_knees_on_their_true_depth_side() {
    // From a camera 0.8 m higher than the test camera, about Human3.6M's,
    // above the knees: 0.12 against 0.32. From the test camera at waist
    // height, where a knee is as often nearer as deeper, the term is wrong,
    // and it is: 0.41 against 0.36.
    let knees = [Joint::LeftKnee, Joint::RightKnee];
    let (on, off) = with_and_without(0.8, knees, |p| p.terms.knee_deeper = 0.0);
    assert!(on < off, "knees on the wrong side: {on:.3} with the term, {off:.3} without");
}

#[test]
fn the_elbow_term_puts_more_elbows_on_their_true_depth_side() {
    // The walk from a camera 1.5 m higher than the test camera, looking down
    // on the shoulders: 0.13 against 0.29. The term needs a camera above the
    // shoulders: from 0.8 m higher, about level with them, a hanging upper
    // arm barely leaves the image plane, the swinging ones are as often
    // nearer as deeper, and the term is wrong (0.24 against 0.18).
    let elbows = [Joint::LeftElbow, Joint::RightElbow];
    let (on, off) = with_and_without(1.5, elbows, |p| p.terms.elbow_deeper = 0.0);
    assert!(on < off, "elbows on the wrong side: {on:.3} with the term, {off:.3} without");
}

/// The thigh bones' indices.
fn thighs() -> [usize; 2] {
    [Joint::LeftKnee, Joint::RightKnee].map(|j| j.bone().unwrap().index())
}

/// `bones` scaled to `short` and to `long` of the truth, the synthetic walk's
/// legs reached with `params`: the short ones come back longer by more than
/// 2 % of the truth and under `ceiling` of it, the long ones unchanged (never
/// shortened), and no other bone moves.
fn reaches(
    bones: [usize; 2],
    params: &Params,
    short: f64,
    long: f64,
    ceiling: f64,
) -> Result<(), proptest::test_runner::TestCaseError> {
    let (_, inputs) = frames(300);
    for (k, want) in [(short, None), (long, Some(long))] {
        let mut lengths = synthetic::LENGTHS_M;
        for b in bones {
            lengths[b] *= k;
        }
        let got =
            pipeline::reach_legs(&camera(), &lengths, params, &inputs, synthetic::FPS).unwrap();
        for i in (0..lengths.len()).filter(|i| !bones.contains(i)) {
            proptest::prop_assert_eq!(got[i], lengths[i]);
        }
        for b in bones {
            let ratio = got[b] / synthetic::LENGTHS_M[b];
            match want {
                None => proptest::prop_assert!(
                    ratio > short + 0.02 && ratio < ceiling,
                    "bone {b} at {short:.3} of its length came back at {ratio:.3}"
                ),
                Some(long) => proptest::prop_assert!(
                    (ratio - long).abs() < 1e-12,
                    "bone {b} at {long:.3} of its length came back at {ratio:.3}"
                ),
            }
        }
    }
    Ok(())
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: 6,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2026),
        ..proptest::prelude::ProptestConfig::default()
    })]

    /// Thighs too short for the clip come back longer, by what the clip's
    /// depth track leaves the knee short of its ray (on this walk 3 % of the
    /// truth, at any shortfall from 5 to 25 %: the track already puts the
    /// person where the bones about reach), never past the truth.
    #[test]
    fn the_thighs_reach_their_knees(short in 0.75f64..0.95, long in 1.0f64..1.3) {
        let params = Params { shin_reach_quantile: None, ..Params::default() };
        reaches(thighs(), &params, short, long, 1.0)?;
    }

    /// Shins too short come back most of the way to the truth (on this walk
    /// 0.75 -> 0.91, 0.81 -> 0.96, 0.91 -> 1.006 of it): the 0.9 quantile of
    /// the gaps is a little short of the largest. A knee the first pass placed
    /// off its depth can widen a gap past the bone: a shin at its true length
    /// comes back 1.4 % longer, so "long enough" starts at 3 % and the short
    /// ones stay under 2 % past the truth.
    #[test]
    fn the_shins_reach_their_ankles(short in 0.75f64..0.95, long in 1.03f64..1.3) {
        let params = Params { thigh_reach_quantile: None, ..Params::default() };
        reaches(shins(), &params, short, long, 1.02)?;
    }

    /// A pelvis too short comes back most of the way to the truth (on this
    /// walk 0.75 -> 0.90, 0.81 -> 0.94, 0.91 -> 0.98 of it: the hips face the
    /// camera in few of the frames above the 0.9 quantile), never past it;
    /// a long one stays.
    #[test]
    fn the_pelvis_reaches_its_hips(short in 0.75f64..0.95, long in 1.03f64..1.3) {
        let params = Params {
            thigh_reach_quantile: None,
            shin_reach_quantile: None,
            ..Params::default()
        };
        reaches(pelvis(), &params, short, long, 1.0)?;
    }
}

/// The pelvis bones' indices (Waist to hip).
fn pelvis() -> [usize; 2] {
    [Joint::LeftHip, Joint::RightHip].map(|j| j.bone().unwrap().index())
}

/// The shin bones' indices.
fn shins() -> [usize; 2] {
    [Joint::LeftAnkle, Joint::RightAnkle].map(|j| j.bone().unwrap().index())
}

#[test]
fn the_legs_stay_without_the_rules_or_without_knees() {
    let (_, inputs) = frames(100);
    let mut lengths = synthetic::LENGTHS_M;
    for t in thighs() {
        lengths[t] *= 0.8;
    }
    for s in shins() {
        lengths[s] *= 0.8;
    }
    let off = Params {
        thigh_reach_quantile: None,
        shin_reach_quantile: None,
        pelvis_reach_quantile: None,
        ..Params::default()
    };
    let got = pipeline::reach_legs(&camera(), &lengths, &off, &inputs, synthetic::FPS).unwrap();
    assert_eq!(got, lengths);
    let paper = Params::paper();
    assert_eq!(
        (paper.thigh_reach_quantile, paper.shin_reach_quantile, paper.pelvis_reach_quantile),
        (None, None, None)
    );
    // A stream measures the reach on its warm-up alone, as a clip of it
    // with the stream's warm start (and the clip's undamped LM start).
    let (_, long) = frames(pipeline::scene::WARMUP_FRAMES + 60);
    let stream = Params { stream_start_damping: None, ..Params::streaming() };
    assert!(stream.causal && stream.thigh_reach_quantile.is_some());
    let warm_up = &long[..pipeline::scene::WARMUP_FRAMES];
    let as_clip = Params {
        causal: false,
        velocity_warm_start: stream.stream_velocity_warm_start,
        ..stream.clone()
    };
    assert_eq!(
        pipeline::reach_legs(&camera(), &lengths, &stream, &long, synthetic::FPS).unwrap(),
        pipeline::reach_legs(&camera(), &lengths, &as_clip, warm_up, synthetic::FPS).unwrap()
    );
    assert_ne!(
        pipeline::reach_legs(&camera(), &lengths, &as_clip, &long, synthetic::FPS).unwrap(),
        pipeline::reach_legs(&camera(), &lengths, &as_clip, warm_up, synthetic::FPS).unwrap()
    );
    // Knees in fewer than MIN_REACH_FRAMES frames: nothing to measure, for
    // the thighs nor the shins, whose gaps start on the knee's ray (the
    // pelvis at its true length reaches its hips).
    let mut kneeless = inputs.clone();
    for f in &mut kneeless[pipeline::MIN_REACH_FRAMES - 1..] {
        f.joints[Joint::LeftKnee.index()] = None;
    }
    let got =
        pipeline::reach_legs(&camera(), &lengths, &Params::default(), &kneeless, synthetic::FPS)
            .unwrap();
    assert_eq!(got, lengths);
    // Without ankles, the thighs are still raised and the shins are not.
    let mut ankleless = inputs.clone();
    for f in &mut ankleless {
        f.joints[Joint::RightAnkle.index()] = None;
    }
    let got =
        pipeline::reach_legs(&camera(), &lengths, &Params::default(), &ankleless, synthetic::FPS)
            .unwrap();
    assert!(thighs().iter().all(|&t| got[t] > lengths[t]), "{got:?}");
    assert!(shins().iter().all(|&s| got[s] == lengths[s]), "{got:?}");
    // A quantile outside (0, 1] is refused by the lifter's parameter check.
    for q in [0.0, 1.5, f64::NAN] {
        let bad = Params { thigh_reach_quantile: Some(q), ..Params::default() };
        assert!(bad.validate().is_err(), "quantile {q} accepted");
        let bad = Params { shin_reach_quantile: Some(q), ..Params::default() };
        assert!(bad.validate().is_err(), "quantile {q} accepted");
        let bad = Params { pelvis_reach_quantile: Some(q), ..Params::default() };
        assert!(bad.validate().is_err(), "quantile {q} accepted");
    }
}

/// The synthetic walk's 2D, one keypoint in three frames thrown `offset_px`
/// off (a detector's outlier, the joint and direction turning from frame to
/// frame), lifted with the true lengths by the streaming lifter; the mean
/// MPJPE of the joints that were not thrown, with the parameters `set` gives.
fn with_outliers(offset_px: f64, set: impl Fn(&mut Params)) -> f64 {
    let (truth, mut inputs) = frames(600);
    let mut thrown = vec![None; inputs.len()];
    for (k, f) in inputs.iter_mut().enumerate().filter(|(k, _)| k % 3 == 0) {
        let j = Joint::ALL[1 + (k / 3 * 7) % 14];
        let angle = k as f64 * 2.4;
        let kp = f.joints[j.index()].unwrap();
        let moved = kp.pixel() + nalgebra::Vector2::new(angle.cos(), angle.sin()) * offset_px;
        f.joints[j.index()] = skeleton::Keypoint::new(moved, kp.confidence());
        thrown[k] = Some(j);
    }
    let mut params = Params::default();
    set(&mut params);
    let mut lifter = Lifter::new(camera(), truth[0].bone_lengths_m(), params.clone()).unwrap();
    let (mut sum, mut n) = (0.0, 0);
    for ((t, f), thrown) in truth.iter().zip(&inputs).zip(&thrown) {
        let pose = lifter.lift(f).unwrap().pose.unwrap();
        let scale = t.get(Joint::Waist).z / params.supposed_depth_m;
        let (e0, t0) = (pose.get(Joint::Waist), t.get(Joint::Waist));
        for &j in Joint::ALL[1..].iter().filter(|j| Some(**j) != *thrown) {
            sum += ((pose.get(j) - e0) * scale - (t.get(j) - t0)).norm();
            n += 1;
        }
    }
    sum / n as f64 * 1000.0
}

#[test]
fn the_reprojection_kernel_keeps_an_outlier_from_dragging_the_rest() {
    // One keypoint thrown 40 px (0.17 m at the supposed depth, nine times
    // the kernel's scale) in every third frame. Measured: 76.9 mm with the
    // kernel, 90.1 without. On the clean 2D the kernel costs nothing (78.1
    // and 80.9): it weighs residuals under its scale almost as least squares
    // does. (This walk faces the camera, so its error is mostly branch
    // choices, the first test's.)
    let off = |p: &mut Params| p.terms.reprojection_cauchy_spine = 0.0;
    let (with, without) = (with_outliers(40.0, |_| {}), with_outliers(40.0, off));
    assert!(with < without - 5.0, "{with:.1} mm with the kernel, {without:.1} without");
    let (clean_with, clean_without) = (with_outliers(0.0, |_| {}), with_outliers(0.0, off));
    assert!(
        clean_with < clean_without + 1.0,
        "clean 2D: {clean_with:.1} mm with the kernel, {clean_without:.1} without"
    );
}

#[test]
fn the_lateral_elbow_term_puts_more_elbows_on_their_true_depth_side() {
    // From the test camera, level with the waist, where the elbow term has
    // little to say: 0.26 against 0.32. From the cameras above (0.8 and 1.5 m
    // higher) the term changes nothing on this walk (0.24 and 0.13 with and
    // without), and it must not make things worse there.
    let elbows = [Joint::LeftElbow, Joint::RightElbow];
    let (on, off) = with_and_without(0.0, elbows, |p| p.terms.elbow_lateral = 0.0);
    assert!(on < off, "elbows on the wrong side: {on:.3} with the term, {off:.3} without");
    let (above, above_off) = with_and_without(1.5, elbows, |p| p.terms.elbow_lateral = 0.0);
    assert!(above <= above_off + 0.01, "from above: {above:.3} with, {above_off:.3} without");
}

#[test]
fn the_spine_term_puts_more_necks_on_their_true_depth_side() {
    // Unrelated poses one after another, each frame of the walk turned
    // (-90 to 90 degrees) and its upper body bowed (-20 to 40) at random, so
    // that each frame's spine is chosen afresh, seen obliquely as often as
    // not. Measured, wrong with the term and without: 0.30 / 0.36 from the
    // test camera, 0.19 / 0.24 from 0.8 m higher, 0.14 / 0.17 from 1.5 m
    // higher (0.31 / 0.40, 0.20 / 0.25, 0.16 / 0.21 before the rejected
    // steps' damping, `solver_rejection_curvature`). (On the walk as it is, turning within 60 degrees and leaning
    // within 8, the lifter puts 96-100 % of the necks on their true side
    // with or without the term.)
    let necks = [Joint::Neck, Joint::Neck];
    for lift in [0.0, 0.8, 1.5] {
        let truth = lifted_walk(lift, |k, p| {
            turned(bow(p, -20.0 + 60.0 * hashed(k, 1)), -90.0 + 180.0 * hashed(k, 2))
        });
        let off = |p: &mut Params| p.terms.spine_square = 0.0;
        let (on, off) = (wrong_side_in(&truth, necks, |_| {}), wrong_side_in(&truth, necks, off));
        assert!(
            on < off - 0.02,
            "from {lift} m higher, necks on the wrong side: {on:.3} with the term, {off:.3} without"
        );
    }
}

/// A number in [0, 1) from `k` and `salt`, scattered (splitmix64).
fn hashed(k: usize, salt: u64) -> f64 {
    let mut z =
        (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) as f64 / 2f64.powi(64)
}

/// `pose` with its upper body bowed forward by `degrees` about the hips' axis.
fn bow(pose: skeleton::Pose3, degrees: f64) -> skeleton::Pose3 {
    let left = nalgebra::Unit::new_normalize(pose.get(Joint::LeftHip) - pose.get(Joint::RightHip));
    let bow = nalgebra::Rotation3::from_axis_angle(&left, degrees.to_radians());
    let waist = pose.get(Joint::Waist);
    let legs = [Side::Left, Side::Right].map(leg_joints);
    let mut out = pose;
    for j in Joint::ALL[1..].iter().filter(|j| !legs.as_flattened().contains(j)) {
        out.positions_m[j.index()] = waist + bow * (pose.get(*j) - waist);
    }
    out
}

/// `pose` turned by `degrees` about the vertical through its Waist.
fn turned(pose: skeleton::Pose3, degrees: f64) -> skeleton::Pose3 {
    let turn =
        nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), degrees.to_radians());
    let waist = pose.get(Joint::Waist);
    skeleton::Pose3 { positions_m: pose.positions_m.map(|q| waist + turn * (q - waist)) }
}

#[test]
fn the_pelvis_reaches_from_the_waists_ray_or_the_lifted_waist() {
    let (_, inputs) = frames(300);
    let mut lengths = synthetic::LENGTHS_M;
    for p in pelvis() {
        lengths[p] *= 0.8;
    }
    let only =
        Params { thigh_reach_quantile: None, shin_reach_quantile: None, ..Params::default() };
    let reach = |inputs: &[Pose2]| {
        pipeline::reach_legs(&camera(), &lengths, &only, inputs, synthetic::FPS).unwrap()
    };
    let with_waist = reach(&inputs);
    assert!(pelvis().iter().all(|&b| with_waist[b] > lengths[b] * 1.05), "{with_waist:?}");
    // Without the Waist's keypoint, from the lifted Waist.
    let mut waistless = inputs.clone();
    for f in &mut waistless {
        f.joints[Joint::Waist.index()] = None;
    }
    let got = reach(&waistless);
    assert!(pelvis().iter().all(|&b| got[b] > lengths[b] * 1.05), "{got:?} {with_waist:?}");
    // Without a hip there is nothing to measure.
    let mut hipless = inputs.clone();
    for f in &mut hipless {
        f.joints[Joint::LeftHip.index()] = None;
    }
    assert_eq!(reach(&hipless), lengths);
}

/// A stream's lifter (`Params::causal`) warm-starts with
/// `stream_velocity_warm_start`, a clip's with `velocity_warm_start`, and
/// the paper's mode has one value for both.
#[test]
fn a_stream_takes_its_own_warm_start() {
    let (_, inputs) = frames(60);
    let lift = |p: Params| {
        let mut lifter = Lifter::new(camera(), synthetic::LENGTHS_M, p).unwrap();
        let poses: Vec<_> =
            inputs.iter().map(|f| lifter.lift(f).unwrap().pose.unwrap().positions_m).collect();
        poses
    };
    let clip = Params::default();
    assert_ne!(clip.stream_velocity_warm_start, clip.velocity_warm_start);
    // The stream's damped LM start aside (`a_stream_starts_damped`).
    let stream = Params { causal: true, stream_start_damping: None, ..clip.clone() };
    let as_clip = Params { stream_velocity_warm_start: clip.velocity_warm_start, ..stream.clone() };
    assert_eq!(lift(as_clip), lift(clip.clone()));
    assert_ne!(lift(stream), lift(clip));
    let paper = Params::paper();
    assert_eq!(paper.stream_velocity_warm_start, paper.velocity_warm_start);
    for v in [-0.1, 2.5, f64::NAN] {
        let bad = Params { stream_velocity_warm_start: v, ..Params::default() };
        assert!(bad.validate().is_err(), "velocity {v} accepted");
    }
}
