//! The scene rules: the ankle's deeper solution, the leg choice against a
//! floor, the floor under a clip and the camera's mounting, the anthropometric
//! bounds of Step 1, and the person's depth.

use camera::dual_point;
use constraints::Side;
use nalgebra::{Point3, Rotation3, Unit, Vector3};
use pipeline::scene::{
    ANKLE_HEIGHT_SPINE, DepthFollower, FLOOR_ANKLE_AMBIGUITY_M, Floor, FloorFollower, LegChoice,
    MIN_FLOOR_FRAMES, choose_legs, deeper_leaf, depth_track, farthest_depth, floor_ankles,
    leg_candidates, mounting_up, torso_up,
};
use pipeline::{Params, recover_proportions, synthetic};
use proptest::prelude::*;
use skeleton::{Joint, Pose3};

use crate::{camera, jittered, posed, project};

/// A floor under a pose's lower ankle, with the camera's up (-y) as its normal.
fn floor_under(pose: &Pose3) -> Floor {
    let up = Unit::new_normalize(Vector3::new(0.0, -1.0, 0.0));
    let lowest = [pose.get(Joint::LeftAnkle), pose.get(Joint::RightAnkle)]
        .iter()
        .map(|a| up.dot(&a.coords))
        .fold(f64::INFINITY, f64::min);
    Floor { up, offset: lowest }
}

proptest! {
    #[test]
    fn the_deeper_ankle_keeps_its_ray_and_shin_and_lies_beyond_its_knee(
        k in 0usize..1000,
        depth in 3.0f64..8.0,
    ) {
        let mut pose = synthetic::frame(k, depth);
        let before = pose;
        for ankle in [Joint::LeftAnkle, Joint::RightAnkle] {
            let knee = ankle.parent().unwrap();
            let moved = deeper_leaf(&mut pose, ankle);
            let (a, a0, kn) = (pose.get(ankle), before.get(ankle), pose.get(knee));
            // Same ray, same shin.
            prop_assert!(a.coords.normalize().cross(&a0.coords.normalize()).norm() < 1e-9);
            prop_assert!(((a - kn).norm() - (a0 - kn).norm()).abs() < 1e-9);
            // Not nearer than the knee along the ray.
            prop_assert!((a - kn).dot(&a.coords.normalize()) >= -1e-9);
            prop_assert_eq!(moved, a != a0);
            // Idempotent.
            let again = pose;
            prop_assert!(!deeper_leaf(&mut pose, ankle));
            prop_assert_eq!(pose, again);
        }
        // Nothing else moved.
        for j in Joint::ALL {
            if j != Joint::LeftAnkle && j != Joint::RightAnkle {
                prop_assert_eq!(pose.get(j), before.get(j));
            }
        }
    }
}

/// Every frame of the synthetic walk, not a random sample: only about one
/// in five has a flip that lifts the foot 5 cm off the floor, so a proptest
/// that drew frames and discarded the rest could run out of draws.
#[test]
fn a_leg_flipped_through_its_knee_is_chosen_back_by_the_floor() {
    let cam = camera();
    let mut decidable = 0;
    for k in 0..1000 {
        let truth = synthetic::frame(k, 5.0);
        let floor = floor_under(&truth);
        // The leg whose ankle is lower stands on the floor.
        let (side, ankle) = if floor.height(&truth.get(Joint::LeftAnkle))
            <= floor.height(&truth.get(Joint::RightAnkle))
        {
            (Side::Left, Joint::LeftAnkle)
        } else {
            (Side::Right, Joint::RightAnkle)
        };
        let knee = ankle.parent().unwrap();
        let mut pose = truth;
        let flipped = dual_point(&truth.get(ankle), &truth.get(knee)).unwrap();
        // Only a flip that lifts the foot off the floor by 5 cm is decidable.
        if floor.height(&flipped) <= 0.05 {
            continue;
        }
        decidable += 1;
        pose.positions_m[ankle.index()] = flipped;
        let w = LegChoice { switch_cost: 0.0, ..LegChoice::default() };
        choose_legs(&mut pose, &floor, &w);
        assert!(
            (pose.get(ankle) - truth.get(ankle)).norm() < 1e-6,
            "frame {k}: {side:?} at {} against {}",
            pose.get(ankle),
            truth.get(ankle)
        );
        // The candidates keep every pixel.
        let (a, b) = (project(&cam, &pose), project(&cam, &truth));
        for j in Joint::ALL {
            let (p, q) = (a.get(j).unwrap().pixel(), b.get(j).unwrap().pixel());
            assert!((p - q).norm() < 1e-6, "frame {k}: {j:?}");
        }
    }
    // The walk must give the rule something to decide.
    assert!(decidable >= 100, "only {decidable} decidable frames");
}

#[test]
fn leg_candidates_start_with_the_pose_and_keep_the_bone_lengths() {
    let pose = synthetic::frame(123, 5.0);
    for side in [Side::Left, Side::Right] {
        let c = leg_candidates(&pose, side);
        let (hip, knee, ankle) = match side {
            Side::Left => (Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle),
            Side::Right => (Joint::RightHip, Joint::RightKnee, Joint::RightAnkle),
        };
        assert_eq!(c[0], Some((pose.get(knee), pose.get(ankle))));
        let (thigh, shin) =
            ((pose.get(knee) - pose.get(hip)).norm(), (pose.get(ankle) - pose.get(knee)).norm());
        for (k, a) in c.iter().flatten() {
            assert!(((k - pose.get(hip)).norm() - thigh).abs() < 1e-9);
            assert!(((a - k).norm() - shin).abs() < 1e-9);
        }
        assert!(c.iter().flatten().count() >= 2);
    }
}

#[test]
fn proportion_bounds_only_raise_a_foreshortened_limb() {
    let cam = camera();
    let poses = synthetic::motion(400, 5.0);
    let mut frames: Vec<_> = poses.iter().map(|p| project(&cam, p)).collect();
    let on = Params::default();
    let off = Params { proportion_bounds: false, ..Params::default() };
    let free = recover_proportions(&[[frames.as_slice()]], &off).unwrap();
    // The bounds do not bind for a normal person seen side-on at times.
    assert_eq!(recover_proportions(&[[frames.as_slice()]], &on).unwrap(), free);
    // Foreshorten both thighs in every frame to 40 % of their 2D length: the
    // bounds bring them back up to 0.9 of the shin.
    for f in &mut frames {
        for (hip, knee) in [(Joint::LeftHip, Joint::LeftKnee), (Joint::RightHip, Joint::RightKnee)]
        {
            if let (Some(h), Some(k)) = (f.get(hip), f.get(knee)) {
                let px = h.pixel() + 0.4 * (k.pixel() - h.pixel());
                f.joints[knee.index()] = Some(skeleton::Keypoint::new(px, 1.0).unwrap());
            }
        }
    }
    let short = recover_proportions(&[[frames.as_slice()]], &off).unwrap();
    let bounded = recover_proportions(&[[frames.as_slice()]], &on).unwrap();
    let (thigh, shin) = (Joint::LeftKnee.index() - 1, Joint::LeftAnkle.index() - 1);
    assert!(short[thigh] < 0.5 * free[thigh]);
    assert!(bounded[thigh] >= 0.9 * bounded[shin] - 1e-12, "{bounded:?}");
    assert!(bounded.iter().zip(&short).all(|(b, s)| b >= s));
}

#[test]
fn clip_smoothing_takes_out_jitter_and_keeps_bones_and_runs() {
    let fps = 50.0;
    let truth = synthetic::motion(300, 5.0);
    let lengths = synthetic::LENGTHS_M;
    // Jitter every joint by 3 cm RMS, seeded.
    let mut frames = jittered(&truth, 0.03 / 3f64.sqrt(), 7);
    let error = |frames: &[pipeline::Frame]| {
        frames
            .iter()
            .zip(&truth)
            .map(|(f, t)| {
                let p = f.pose.unwrap();
                Joint::ALL.iter().map(|&j| (p.get(j) - t.get(j)).norm()).sum::<f64>() / 15.0
            })
            .sum::<f64>()
            / frames.len() as f64
    };
    let noisy = error(&frames);
    pipeline::scene::smooth_clip(&mut frames, fps, 0.1, None, &lengths);
    let smooth = error(&frames);
    assert!(smooth < 0.6 * noisy, "smoothed {smooth} m against noisy {noisy} m");
    for f in &frames {
        for (got, want) in f.pose.unwrap().bone_lengths_m().iter().zip(&lengths) {
            assert!((got - want).abs() < 1e-9);
        }
    }
    // A gap and a re-initialization end a run: a different person after the
    // cut is not averaged into the frames before it.
    let a = synthetic::frame(0, 5.0);
    let b = synthetic::frame(0, 8.0);
    let mut clip: Vec<pipeline::Frame> = (0..10).map(|_| posed(a)).collect();
    clip.push(pipeline::Frame { pose: None, diagnostics: pipeline::Diagnostics::default() });
    for k in 0..10 {
        let mut f = posed(if k < 5 { a } else { b });
        f.diagnostics.reinitialized = k == 5;
        clip.push(f);
    }
    let before = clip.clone();
    // Plain and robust: a still clip has no residual scale, and the robust
    // average falls back to the plain one.
    for outliers in [None, Some(40.0)] {
        let mut clip = clip.clone();
        pipeline::scene::smooth_clip(&mut clip, fps, 0.5, outliers, &lengths);
        for (x, y) in clip.iter().zip(&before) {
            match (x.pose, y.pose) {
                (Some(p), Some(q)) => {
                    for j in Joint::ALL {
                        assert!((p.get(j) - q.get(j)).norm() < 1e-6, "{j:?} moved");
                    }
                }
                (None, None) => {}
                _ => panic!("a gap changed"),
            }
        }
    }
    // Off: unchanged.
    let mut same = before.clone();
    pipeline::scene::smooth_clip(&mut same, fps, 0.0, None, &lengths);
    assert_eq!(same, before);
}

/// `child` moved to its dual point (the other solution of its ray at its
/// bone's length from its parent: the limb on its mirrored depth branch); how
/// far it moved.
fn mirrored(pose: &mut Pose3, child: Joint) -> f64 {
    let (c, p) = (pose.get(child), pose.get(child.parent().unwrap()));
    let moved = dual_point(&c, &p).unwrap_or(c);
    pose.positions_m[child.index()] = moved;
    (moved - c).norm()
}

/// A forearm on its mirrored branch for three frames: the plain average
/// spreads the flip over the frames around it, the robust one trims it (a
/// small multiple takes most of it out); without a flip the robust one is no
/// farther from the truth, with the bones whole.
#[test]
fn robust_clip_smoothing_keeps_a_flipped_limb_out_of_the_frames_around_it() {
    let fps = 50.0;
    let truth = synthetic::motion(300, 5.0);
    let lengths = synthetic::LENGTHS_M;
    let outliers = Params::default().clip_smoothing_outliers;
    assert!(outliers.is_some());
    let clean = jittered(&truth, 0.001, 3);
    let wrist = Joint::LeftWrist;
    // Three frames where the mirrored wrist lies at least 35 cm from the true one.
    let far = |k: usize| mirrored(&mut truth[k].clone(), wrist) > 0.35;
    let start = (20..280).find(|&k| (k..k + 3).all(far)).expect("a forearm out of the image plane");
    let mut flipped = clean.clone();
    for f in &mut flipped[start..start + 3] {
        mirrored(f.pose.as_mut().unwrap(), wrist);
    }
    let around: Vec<usize> = (start - 10..start).chain(start + 3..start + 13).collect();
    let wrist_error = |frames: &[pipeline::Frame]| {
        around
            .iter()
            .map(|&k| (frames[k].pose.unwrap().get(wrist) - truth[k].get(wrist)).norm())
            .sum::<f64>()
            / around.len() as f64
    };
    let smoothed = |frames: &[pipeline::Frame], outliers: Option<f64>| {
        let mut out = frames.to_vec();
        pipeline::scene::smooth_clip(&mut out, fps, 0.2, outliers, &lengths);
        out
    };
    let unflipped = wrist_error(&smoothed(&clean, None));
    let added = |outliers| wrist_error(&smoothed(&flipped, outliers)) - unflipped;
    let (plain, robust, strict) = (added(None), added(outliers), added(Some(5.0)));
    let mm = |x: f64| format!("{:.1} mm", 1e3 * x);
    assert!(plain > 0.01, "the flip adds only {} to the frames around it", mm(plain));
    // The default multiple only trims a flip; a small one takes most of it out.
    assert!(robust < 0.9 * plain, "robust {} against plain {}", mm(robust), mm(plain));
    assert!(strict < 0.5 * plain, "5 times the scale {} against plain {}", mm(strict), mm(plain));
    // Without a flip: bones whole, and no farther from the truth (the swinging
    // ankles' frames far from their average are trimmed too, which follows
    // the swing a little better).
    let error = |frames: &[pipeline::Frame]| {
        let mut sum = 0.0;
        for (f, t) in frames.iter().zip(&truth) {
            let p = f.pose.unwrap();
            for j in Joint::ALL {
                let e = (p.get(j) - p.get(Joint::Waist)) - (t.get(j) - t.get(Joint::Waist));
                sum += e.norm();
            }
        }
        sum / (15 * frames.len()) as f64
    };
    let (plain, robust) = (smoothed(&clean, None), smoothed(&clean, outliers));
    let (e_plain, e_robust) = (error(&plain), error(&robust));
    assert!(e_robust <= e_plain, "{} against {}", mm(e_robust), mm(e_plain));
    for f in &robust {
        for (got, want) in f.pose.unwrap().bone_lengths_m().iter().zip(&lengths) {
            assert!((got - want).abs() < 1e-9);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]
    /// The residual scale of a still pose under Gaussian scatter of `sigma`
    /// on every joint reads about 1.34 `sigma`: the joints are root-relative,
    /// so their scatter is the root's and their own (`sqrt 2`), a little less
    /// since each frame is in its own average.
    #[test]
    fn the_residual_scale_reads_the_scatter(sigma in 0.002f64..0.05, seed in 0u64..1000) {
        let still = vec![synthetic::frame(0, 5.0); 400];
        let frames = jittered(&still, sigma, seed);
        let s = pipeline::scene::residual_scale_m(&frames, 50.0, 0.1).unwrap();
        prop_assert!((1.25 * sigma..1.42 * sigma).contains(&s), "{s} for {sigma}");
    }
}

#[test]
fn fixed_lag_smoothing_delays_by_its_lag_and_matches_the_clip_when_the_lag_covers_the_window() {
    let fps = 50.0;
    let lengths = synthetic::LENGTHS_M;
    let mut frames = jittered(&synthetic::motion(200, 5.0), 0.02, 11);
    frames[80].pose = None;
    frames[81].diagnostics.reinitialized = true;
    let mut clip = frames.clone();
    pipeline::scene::smooth_clip(&mut clip, fps, 0.1, None, &lengths);
    for lag in [0usize, 3, 10, 25] {
        let mut s = pipeline::scene::FixedLag::new(fps, 0.1, lag, lengths);
        let mut out = Vec::new();
        for (k, f) in frames.iter().enumerate() {
            let back = s.push(*f);
            assert_eq!(back.is_some(), k >= lag, "lag {lag}, frame {k}");
            out.extend(back);
        }
        out.extend(s.finish());
        assert_eq!(out.len(), frames.len());
        let worst = out
            .iter()
            .zip(&clip)
            .filter_map(|(a, b)| a.pose.zip(b.pose))
            .map(|(a, b)| {
                Joint::ALL.iter().map(|&j| (a.get(j) - b.get(j)).norm()).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        // 0.1 s at 50 Hz reaches 10 frames: a lag of 10 or more sees the whole window.
        if lag >= 10 {
            assert!(worst < 1e-12, "lag {lag}: {worst} m from the clip's smoothing");
        } else {
            assert!(worst > 1e-6, "lag {lag} cannot see the whole window");
        }
        assert!(out[80].pose.is_none());
        for f in &out {
            if let Some(p) = f.pose {
                for (got, want) in p.bone_lengths_m().iter().zip(&lengths) {
                    assert!((got - want).abs() < 1e-9);
                }
            }
        }
    }
}

/// The projections of `truth` with seeded Gaussian pixel noise of `sigma_px`.
fn noisy_2d(truth: &[Pose3], sigma_px: f64, seed: u64) -> Vec<skeleton::Pose2> {
    let mut rng = graphopt::testing::Rng::new(seed);
    truth
        .iter()
        .map(|t| {
            let mut p = project(&camera(), t);
            for k in p.joints.iter_mut().flatten() {
                let noise = nalgebra::Vector2::new(rng.normal(), rng.normal()) * sigma_px;
                *k = skeleton::Keypoint::new(k.pixel() + noise, k.confidence()).unwrap();
            }
            p
        })
        .collect()
}

/// The mean distance, pixels, of every keypoint of `a` from its twin in `b`.
fn mean_px(a: &[skeleton::Pose2], b: &[skeleton::Pose2]) -> f64 {
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .flat_map(|(p, q)| p.joints.iter().zip(&q.joints))
        .filter_map(|(x, y)| Some((x.as_ref()?.pixel() - y.as_ref()?.pixel()).norm()))
        .collect();
    d.iter().sum::<f64>() / d.len() as f64
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    #[test]
    fn the_jitter_estimate_finds_the_pixel_noise_of_a_moving_person(
        sigma in 0.5f64..8.0,
        seed in 0u64..1000,
    ) {
        let truth = synthetic::motion(500, 5.0);
        let clean: Vec<_> = truth.iter().map(|t| project(&camera(), t)).collect();
        let motion_only = pipeline::scene::keypoint_jitter_px(&clean).unwrap();
        prop_assert!(motion_only < 0.3, "the motion alone reads as {motion_only} px");
        let j = pipeline::scene::keypoint_jitter_px(&noisy_2d(&truth, sigma, seed)).unwrap();
        prop_assert!((j / sigma - 1.0).abs() < 0.15, "{j} px measured for {sigma} px of noise");
    }

    /// The noise estimate of the refit reads white noise as itself on a
    /// moving person: at the synthetic walk's 50 frames per second from half a
    /// pixel, at a fifth of that (where the walk's turns, between second
    /// differences, read as 0.7 px) from 3 px.
    #[test]
    fn the_noise_estimate_finds_the_pixel_noise_of_a_moving_person(
        sigma in 0.5f64..8.0,
        seed in 0u64..1000,
        step in prop_oneof![Just(1usize), Just(5)],
    ) {
        let sigma = if step == 1 { sigma } else { sigma.max(3.0) };
        let truth: Vec<Pose3> = synthetic::motion(2500, 5.0).into_iter().step_by(step).collect();
        if step == 1 {
            let clean: Vec<_> = truth.iter().map(|t| project(&camera(), t)).collect();
            let motion_only = pipeline::scene::keypoint_noise_px(&clean).unwrap();
            prop_assert!(motion_only < 0.05, "the motion alone reads as {motion_only} px");
        }
        let n = pipeline::scene::keypoint_noise_px(&noisy_2d(&truth, sigma, seed)).unwrap();
        prop_assert!((n / sigma - 1.0).abs() < 0.15, "{n} px measured for {sigma} px of noise");
    }
}

/// Whole-pixel keypoints at 50 frames per second: 0.2 px of noise, rounded
/// (0.35 px in all with the rounding's), reads as itself to the refit's
/// estimate, where the jitter estimate, a median of whole-pixel second
/// differences, can only read 0 or 0.61 px (1 / (0.6745 sqrt 6)), by the
/// clip's length. Fewer than five frames give no estimate.
#[test]
fn whole_pixel_keypoints_read_as_noisy() {
    let truth = synthetic::motion(500, 5.0);
    let rounded: Vec<skeleton::Pose2> = noisy_2d(&truth, 0.2, 11)
        .into_iter()
        .map(|mut p| {
            for k in p.joints.iter_mut().flatten() {
                let px = k.pixel().map(f64::round);
                *k = skeleton::Keypoint::new(px, k.confidence()).unwrap();
            }
            p
        })
        .collect();
    let noise = pipeline::scene::keypoint_noise_px(&rounded).unwrap();
    let jitter = pipeline::scene::keypoint_jitter_px(&rounded).unwrap();
    let total = (0.2f64.powi(2) + 1.0 / 12.0).sqrt();
    assert!((noise / total - 1.0).abs() < 0.2, "{noise} px for {total} px of noise");
    let quantum = 1.0 / (0.6745 * 6f64.sqrt());
    assert!(jitter == 0.0 || (jitter - quantum).abs() < 1e-9, "jitter {jitter} px");
    let four: Vec<_> = truth.iter().take(4).map(|t| project(&camera(), t)).collect();
    assert!(pipeline::scene::keypoint_noise_px(&four).is_none());
}

#[test]
fn keypoint_smoothing_takes_out_jitter_only_from_a_jittery_clip_and_never_across_a_gap() {
    let fps = 50.0;
    let truth = synthetic::motion(500, 5.0);
    let clean: Vec<_> = truth.iter().map(|t| project(&camera(), t)).collect();
    let params = Params::default();
    // Jittery: smoothed, and much nearer the clean projections.
    let noisy = noisy_2d(&truth, 5.0, 3);
    let mut smoothed = noisy.clone();
    let done = pipeline::scene::prepare_keypoints(&mut smoothed, fps, &params);
    assert_eq!(done.sigma_s, Some(params.keypoint_smoothing_s));
    let (before, after) = (mean_px(&noisy, &clean), mean_px(&smoothed, &clean));
    assert!(after < 0.5 * before, "{after} px from the truth against {before} unsmoothed");
    // Clean 2D (below `keypoint_jitter_px`): left alone.
    let mut same = noisy_2d(&truth, 1.0, 3);
    let before = same.clone();
    let done = pipeline::scene::prepare_keypoints(&mut same, fps, &params);
    assert!(done.sigma_s.is_none() && done.jitter_px.unwrap() < params.keypoint_jitter_px);
    assert_eq!(same, before);
    // Off: left alone, however jittery.
    let off = Params { keypoint_smoothing_s: 0.0, ..params.clone() };
    let mut same = noisy.clone();
    assert!(pipeline::scene::prepare_keypoints(&mut same, fps, &off).sigma_s.is_none());
    assert_eq!(same, noisy);
    // A still joint is not moved, and a joint missing from one frame splits
    // its windows: the Neck at two places either side of its gap keeps both.
    let mut clip: Vec<skeleton::Pose2> = (0..40).map(|_| clean[0]).collect();
    let neck = Joint::Neck.index();
    for (i, f) in clip.iter_mut().enumerate() {
        let k = f.joints[neck].unwrap();
        let shift = if i < 20 { 0.0 } else { 50.0 };
        f.joints[neck] =
            skeleton::Keypoint::new(k.pixel() + nalgebra::Vector2::new(shift, 0.0), 1.0);
    }
    clip[20].joints[neck] = None;
    let before = clip.clone();
    pipeline::scene::smooth_keypoints(&mut clip, fps, 0.2);
    let moved = clip
        .iter()
        .zip(&before)
        .flat_map(|(p, q)| p.joints.iter().zip(&q.joints))
        .map(|(x, y)| match (x, y) {
            (Some(x), Some(y)) => (x.pixel() - y.pixel()).norm(),
            (None, None) => 0.0,
            _ => f64::INFINITY,
        })
        .fold(0.0, f64::max);
    assert!(moved < 1e-9, "a keypoint moved by {moved} px");
    // Confidence weighs: a low-confidence outlier moves little, and moves its
    // neighbours little.
    let mut clip: Vec<skeleton::Pose2> = (0..40).map(|_| clean[0]).collect();
    let k = clip[20].joints[neck].unwrap();
    clip[20].joints[neck] =
        skeleton::Keypoint::new(k.pixel() + nalgebra::Vector2::new(100.0, 0.0), 0.01);
    pipeline::scene::smooth_keypoints(&mut clip, fps, 0.1);
    for f in &clip {
        let moved = (f.joints[neck].unwrap().pixel() - k.pixel()).norm();
        assert!(moved < 1.5, "the Neck is {moved} px from where it stood");
    }
}

/// A direct computation of the stream's keypoint smoothing of frame `i`:
/// the Gaussian- and confidence-weighted mean of the joint's raw keypoints
/// in frames `i - d`, `d` from 0 while the joint is detected, at most `2 sigma`.
fn causal_mean(
    raw: &[skeleton::Pose2],
    i: usize,
    j: usize,
    fps: f64,
    sigma_s: f64,
) -> Option<nalgebra::Vector2<f64>> {
    raw[i].joints[j]?;
    let sigma = sigma_s * fps;
    let reach = (2.0 * sigma).ceil() as usize;
    let (mut acc, mut total) = (nalgebra::Vector2::zeros(), 0.0);
    for d in 0..=reach.min(i) {
        let Some(k) = raw[i - d].joints[j] else { break };
        let w = (-0.5 * (d as f64 / sigma).powi(2)).exp() * k.confidence();
        acc += w * k.pixel().coords;
        total += w;
    }
    Some(acc / total)
}

proptest! {
    /// The stream's keypoint smoothing is the half Gaussian window before each
    /// frame, cut where the joint was missed, over the raw keypoints: never
    /// a frame after it.
    #[test]
    fn the_keypoint_follower_averages_the_frames_before_and_none_after(
        seed in 0u64..1000,
        sigma_s in 0.01f64..0.3,
        fps in prop_oneof![Just(10.0), Just(25.0), Just(50.0)],
        gaps in proptest::collection::vec((0usize..120, 0usize..15), 0..12),
    ) {
        let truth = synthetic::motion(120, 5.0);
        let mut raw = noisy_2d(&truth, 4.0, seed);
        for (i, j) in gaps {
            raw[i].joints[j] = None;
        }
        let mut f = pipeline::scene::KeypointFollower::new(fps, sigma_s).unwrap();
        let mut out = raw.clone();
        for (i, frame) in out.iter_mut().enumerate() {
            f.push(frame);
            for j in 0..skeleton::NUM_JOINTS {
                let expected = causal_mean(&raw, i, j, fps, sigma_s);
                let got = frame.joints[j].map(|k| k.pixel().coords);
                match (expected, got) {
                    (Some(e), Some(g)) => prop_assert!((e - g).norm() < 1e-9, "frame {i} joint {j}: {g} against {e}"),
                    (None, None) => {}
                    _ => prop_assert!(false, "frame {i} joint {j}: {got:?} against {expected:?}"),
                }
                prop_assert_eq!(frame.joints[j].map(|k| k.confidence()), raw[i].joints[j].map(|k| k.confidence()));
            }
        }
    }
}

/// `prepare_keypoints` with `Params::causal` smooths a clip as a stream
/// does: it measures the jitter on the warm-up alone and smooths each frame
/// from the frames before it, taking out most of the noise without looking
/// ahead; a clean warm-up leaves the whole clip alone.
#[test]
fn a_causal_clip_smooths_its_keypoints_as_a_stream_from_its_warm_up() {
    let fps = 50.0;
    let truth = synthetic::motion(400, 5.0);
    let clean: Vec<_> = truth.iter().map(|t| project(&camera(), t)).collect();
    let params = Params::streaming();
    let noisy = noisy_2d(&truth, 5.0, 7);
    let mut smoothed = noisy.clone();
    let done = pipeline::scene::prepare_keypoints(&mut smoothed, fps, &params);
    assert_eq!(done.sigma_s, Some(params.keypoint_smoothing_s));
    let mut f = pipeline::scene::KeypointFollower::new(fps, params.keypoint_smoothing_s).unwrap();
    let mut streamed = noisy.clone();
    streamed.iter_mut().for_each(|frame| f.push(frame));
    assert_eq!(smoothed, streamed);
    // The jitter goes; the half window lags the motion, so the distance to
    // the truth falls less.
    let jitter = |f: &[skeleton::Pose2]| pipeline::scene::keypoint_jitter_px(f).unwrap();
    assert!(
        jitter(&smoothed) < 0.4 * jitter(&noisy),
        "{} px against {}",
        jitter(&smoothed),
        jitter(&noisy)
    );
    let (before, after) = (mean_px(&noisy, &clean), mean_px(&smoothed, &clean));
    assert!(after < 0.9 * before, "{after} px from the truth against {before} unsmoothed");
    // The whole clip's window is better still: it sees both sides.
    let mut whole = noisy.clone();
    pipeline::scene::prepare_keypoints(&mut whole, fps, &Params::default());
    assert!(mean_px(&whole, &clean) < after);
    // Only the warm-up is measured: a clean warm-up leaves a jittery rest alone.
    let warm = pipeline::scene::WARMUP_FRAMES;
    let mut mixed: Vec<_> =
        clean[..warm].iter().copied().chain(noisy[warm..].iter().copied()).collect();
    let before = mixed.clone();
    let done = pipeline::scene::prepare_keypoints(&mut mixed, fps, &params);
    assert!(done.sigma_s.is_none() && done.jitter_px.unwrap() < params.keypoint_jitter_px);
    assert_eq!(mixed, before);
}

proptest! {
    #[test]
    fn a_person_is_never_farther_than_the_farthest_depth_which_scales_with_the_bones(
        k in 0usize..1000,
        depth in 3.0f64..8.0,
        s in 0.5f64..2.0,
    ) {
        let truth = synthetic::frame(k, depth);
        let frame = project(&camera(), &truth);
        let lengths = truth.bone_lengths_m();
        let far = farthest_depth(&frame, &camera(), &lengths, 0.5, 50.0).unwrap();
        prop_assert!(far >= truth.get(Joint::Waist).z - 1e-4, "{far} nearer than the truth");
        // Bones s times as long reach the same rays s times as far away.
        let scaled = lengths.map(|l| l * s);
        let far_s = farthest_depth(&frame, &camera(), &scaled, 0.5 * s, 50.0 * s).unwrap();
        prop_assert!((far_s - s * far).abs() < 1e-4 * s * far, "{far_s} against {}", s * far);
    }
}

#[test]
fn the_farthest_depth_is_where_a_bone_lies_square_to_its_ray() {
    // Only the Waist and the Neck seen, the spine square to the Neck's ray:
    // N . (N - W) = 0 for W = (0, 0, 5) and N = (0, -0.5, z).
    let waist = Point3::new(0.0, 0.0, 5.0);
    let z = 0.5 * (5.0 + (25.0f64 - 4.0 * 0.25).sqrt());
    let neck = Point3::new(0.0, -0.5, z);
    assert!(neck.coords.dot(&(neck - waist)).abs() < 1e-12);
    let mut positions = synthetic::frame(0, 5.0).positions_m;
    positions[Joint::Waist.index()] = waist;
    positions[Joint::Neck.index()] = neck;
    let mut frame = project(&camera(), &Pose3 { positions_m: positions });
    for j in &Joint::ALL[2..] {
        frame.joints[j.index()] = None;
    }
    let mut lengths = [0.3; skeleton::NUM_BONES];
    lengths[0] = (neck - waist).norm();
    let far = farthest_depth(&frame, &camera(), &lengths, 1.0, 20.0).unwrap();
    assert!((far - 5.0).abs() < 1e-4, "{far}");
    // Without a Waist there is no depth; with bones too short even at `lo`, none.
    let mut no_waist = frame;
    no_waist.joints[0] = None;
    assert_eq!(farthest_depth(&no_waist, &camera(), &lengths, 1.0, 20.0), None);
    assert_eq!(farthest_depth(&frame, &camera(), &lengths.map(|l| l * 0.01), 1.0, 20.0), None);
}

#[test]
fn the_depth_track_follows_the_person_and_ignores_frames_that_miss_a_limb() {
    // The walk carried from 6 m to 4 m away, with its true bone lengths.
    let n = 200;
    let (truth, mut frames) = approaching(n);
    let lengths = truth[0].bone_lengths_m();
    let params = Params::default();
    let track = depth_track(&frames, &camera(), &lengths, &params, synthetic::FPS).unwrap();
    // Within the person's depths over the window and the smoothing's reach.
    let half = ((params.depth_window_s + 2.0 * params.depth_smoothing_s) * synthetic::FPS) as usize;
    for (i, z) in track.iter().enumerate() {
        let near = &truth[i.saturating_sub(half)..(i + half + 1).min(n)];
        let depths = near.iter().map(|t| t.get(Joint::Waist).z);
        let (lo, hi) = depths.fold((f64::INFINITY, 0.0f64), |(a, b), d| (a.min(d), b.max(d)));
        assert!(
            *z > lo - 0.05 && *z < hi * 1.05,
            "frame {i}: {z:.2} m, the person {lo:.2}-{hi:.2}"
        );
    }
    // A frame without its arms reaches at least as far: it counts as no frame.
    let whole = farthest_depth(&frames[100], &camera(), &lengths, 1.0, 50.0).unwrap();
    let mut unseen = frames.clone();
    unseen[100] = skeleton::Pose2::default();
    let without = depth_track(&unseen, &camera(), &lengths, &params, synthetic::FPS).unwrap();
    for j in [Joint::LeftElbow, Joint::LeftWrist, Joint::RightElbow, Joint::RightWrist] {
        frames[100].joints[j.index()] = None;
    }
    let armless = depth_track(&frames, &camera(), &lengths, &params, synthetic::FPS).unwrap();
    assert_eq!(armless, without);
    assert!(farthest_depth(&frames[100], &camera(), &lengths, 1.0, 50.0).unwrap() >= whole);
    // A clip that never shows a whole body still has a track; one without
    // any Waist has none.
    for f in &mut frames {
        f.joints[Joint::LeftWrist.index()] = None;
    }
    assert!(depth_track(&frames, &camera(), &lengths, &params, synthetic::FPS).is_some());
    for f in &mut frames {
        f.joints[Joint::Waist.index()] = None;
    }
    assert_eq!(depth_track(&frames, &camera(), &lengths, &params, synthetic::FPS), None);
}

/// The synthetic motion seen by a camera mounted `pitch_deg` below level and
/// rolled by `roll_deg`: each pose rotated about the camera centre so that the
/// body's up, the level camera's `-y`, becomes [`mounting_up`].
fn mounted(poses: &[Pose3], pitch_deg: f64, roll_deg: f64) -> Vec<Pose3> {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), roll_deg.to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), pitch_deg.to_radians());
    poses.iter().map(|p| Pose3 { positions_m: p.positions_m.map(|x| r * x) }).collect()
}

/// Every pose with both ankles shown.
fn shown(poses: &[Pose3]) -> impl Iterator<Item = (&Pose3, [bool; 2])> {
    poses.iter().map(|p| (p, [true, true]))
}

proptest! {
    #[test]
    fn a_mounting_gives_back_its_pitch_and_roll(pitch in -85.0f64..85.0, roll in -85.0f64..85.0) {
        let up = mounting_up(pitch, roll);
        let floor = Floor { up, offset: -1.5 };
        prop_assert!((floor.pitch_deg() - pitch).abs() < 1e-9);
        prop_assert!((floor.roll_deg() - roll).abs() < 1e-9);
        prop_assert!((floor.camera_height() - 1.5).abs() < 1e-12);
        // The level camera's up, turned as `mounted` turns the poses.
        let turned = mounted(
            &[Pose3 { positions_m: [Point3::new(0.0, -1.0, 0.0); 15] }],
            pitch,
            roll,
        )[0]
        .positions_m[0];
        prop_assert!((turned.coords - up.into_inner()).norm() < 1e-12);
    }

    #[test]
    fn the_floor_under_a_clip_turns_and_scales_with_its_camera(
        pitch in -20.0f64..45.0,
        roll in -15.0f64..15.0,
        scale in 0.3f64..3.0,
    ) {
        let spine = synthetic::LENGTHS_M[0];
        let level = synthetic::motion(200, 4.5);
        let at_level = pipeline::scene::floor_under(shown(&level), mounting_up(0.0, 0.0), spine)
            .unwrap()
            .camera_height();
        // The camera turned about its centre keeps its height above the floor.
        let poses = mounted(&level, pitch, roll);
        let up = mounting_up(pitch, roll);
        let floor = pipeline::scene::floor_under(shown(&poses), up, spine).unwrap();
        prop_assert!((floor.camera_height() - at_level).abs() < 1e-9);
        // The whole scene scaled about the camera centre scales the height.
        let scaled: Vec<Pose3> =
            poses.iter().map(|p| Pose3 { positions_m: p.positions_m.map(|x| x * scale) }).collect();
        let big = pipeline::scene::floor_under(shown(&scaled), up, scale * spine).unwrap();
        prop_assert!((big.camera_height() - scale * at_level).abs() < 1e-9 * scale);
        // No joint of a standing clip lies far below its floor, and the
        // lower ankle rests on it in a quarter of the frames.
        let lowest = |p: &Pose3| {
            floor.height(&p.get(Joint::LeftAnkle)).min(floor.height(&p.get(Joint::RightAnkle)))
        };
        let resting = poses.iter().filter(|p| lowest(p) <= ANKLE_HEIGHT_SPINE * spine + 1e-12).count();
        prop_assert!((45..=55).contains(&resting), "{resting} of 200");
        prop_assert!(poses.iter().all(|p| lowest(p) > 0.0));
    }
}

#[test]
fn the_floor_lies_under_the_lowest_quarter_of_ankles_and_needs_enough_frames() {
    let spine = 0.5;
    let up = mounting_up(10.0, 3.0);
    let base = mounted(&synthetic::motion(1, 4.0), 10.0, 3.0)[0];
    let h0 = [Joint::LeftAnkle, Joint::RightAnkle]
        .map(|j| up.dot(&base.get(j).coords))
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    // Feet on the floor in four frames of five; in the fifth the person
    // jumps 0.3 m.
    let clip: Vec<Pose3> = (0..40)
        .map(|i| {
            let lift = if i % 5 == 0 { 0.3 } else { 0.0 };
            Pose3 { positions_m: base.positions_m.map(|x| x + up.into_inner() * lift) }
        })
        .collect();
    let floor = pipeline::scene::floor_under(shown(&clip), up, spine).unwrap();
    assert!((floor.offset - (h0 - ANKLE_HEIGHT_SPINE * spine)).abs() < 1e-12);
    assert_eq!(floor.up, up);
    // Frames that show no ankle do not count; too few frames give no floor.
    let hidden = clip.iter().map(|p| (p, [false, false]));
    assert_eq!(pipeline::scene::floor_under(hidden, up, spine), None);
    let few = clip.iter().take(MIN_FLOOR_FRAMES - 1).map(|p| (p, [true, false]));
    assert_eq!(pipeline::scene::floor_under(few, up, spine), None);
    let enough = clip.iter().take(MIN_FLOOR_FRAMES).map(|p| (p, [false, true]));
    assert!(pipeline::scene::floor_under(enough, up, spine).is_some());
    assert_eq!(pipeline::scene::floor_under(shown(&clip), up, f64::NAN), None);
}

#[test]
fn the_torsos_give_a_rough_pitch_and_no_roll() {
    let level = synthetic::motion(500, 4.5);
    for pitch in [0.0, 15.0, 30.0] {
        let up = torso_up(&mounted(&level, pitch, 4.0)).unwrap();
        let floor = Floor { up, offset: 0.0 };
        // The synthetic person leans forward by up to 8 degrees as they turn.
        assert!((floor.pitch_deg() - pitch).abs() < 6.0, "{} against {pitch}", floor.pitch_deg());
        assert_eq!(floor.roll_deg(), 0.0);
    }
    assert_eq!(torso_up(&[]), None);
}

/// The walk carried from 6 m to 4 m away over `n` frames, and its 2D.
fn approaching(n: usize) -> (Vec<Pose3>, Vec<skeleton::Pose2>) {
    let truth: Vec<Pose3> = synthetic::motion(n, 5.0)
        .iter()
        .enumerate()
        .map(|(k, p)| Pose3 {
            positions_m: p
                .positions_m
                .map(|q| q + Vector3::new(0.0, 0.0, 1.0 - 2.0 * k as f64 / n as f64)),
        })
        .collect();
    let frames = truth.iter().map(|t| project(&camera(), t)).collect();
    (truth, frames)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    #[test]
    fn the_depth_follower_is_the_quantile_of_the_past_window_averaged_over_the_past(
        window_s in 0.1f64..1.5,
        smoothing_s in prop_oneof![Just(0.0), 0.1f64..1.5],
        quantile in prop_oneof![Just(1.0), 0.5f64..1.0],
        armless in proptest::collection::vec(0usize..120, 0..6),
    ) {
        let (truth, mut frames) = approaching(120);
        // Some frames miss their arms, and the first few their ankles too,
        // before any frame shows the whole body.
        for &i in &armless {
            frames[i].joints[Joint::LeftWrist.index()] = None;
        }
        for f in &mut frames[..4] {
            f.joints[Joint::LeftAnkle.index()] = None;
        }
        let lengths = truth[0].bone_lengths_m();
        let params = Params {
            depth_window_s: window_s,
            depth_smoothing_s: smoothing_s,
            depth_quantile: quantile,
            ..Params::default()
        };
        let fps = synthetic::FPS;
        let mut follower = DepthFollower::new(&camera(), &lengths, &params, fps).unwrap();
        let got: Vec<Option<f64>> = frames.iter().map(|f| follower.push(f)).collect();
        // The reference, frame by frame from the whole clip's past.
        let body = |f: &skeleton::Pose2| {
            Joint::ALL.iter().all(|&j| j == Joint::Head || f.get(j).is_some())
        };
        let first_body = frames.iter().position(body).unwrap();
        let far: Vec<Option<f64>> =
            frames.iter().map(|f| farthest_depth(f, &camera(), &lengths, 0.25, 100.0)).collect();
        let w = (window_s * fps).round() as usize;
        let sigma = smoothing_s * fps;
        let reach = if sigma > 0.0 { (2.0 * sigma).ceil() as usize } else { 0 };
        let mut raw: Vec<f64> = Vec::new();
        let mut last = None;
        for (i, got_i) in got.iter().enumerate() {
            let mut v: Vec<f64> = (i.saturating_sub(w)..=i)
                .filter(|&k| i < first_body || (k >= first_body && body(&frames[k])))
                .filter_map(|k| far[k])
                .collect();
            v.sort_by(f64::total_cmp);
            if !v.is_empty() {
                last = Some(v[((v.len() - 1) as f64 * quantile).round() as usize]);
            }
            let Some(z) = last else {
                prop_assert_eq!(*got_i, None);
                continue;
            };
            raw.push(z);
            let (mut sum, mut total) = (0.0, 0.0);
            for (k, r) in raw.iter().rev().take(reach + 1).enumerate() {
                let wk = if sigma > 0.0 { (-0.5 * (k as f64 / sigma).powi(2)).exp() } else { 1.0 };
                sum += wk * r;
                total += wk;
            }
            let expected = sum / total;
            let z = got_i.unwrap();
            prop_assert!((z - expected).abs() < 1e-9, "frame {}: {} against {}", i, z, expected);
        }
        // It follows the person, late by its windows, never ahead.
        let back = w + reach;
        for (i, z) in got.iter().enumerate().skip(4) {
            let z = z.unwrap();
            let depths = truth[i.saturating_sub(back)..=i].iter().map(|t| t.get(Joint::Waist).z);
            let (lo, hi) = depths.fold((f64::INFINITY, 0.0f64), |(a, b), d| (a.min(d), b.max(d)));
            prop_assert!(z > lo - 0.05 && z < hi * 1.05, "frame {}: {} m, the person {}-{}", i, z, lo, hi);
        }
    }
}

#[test]
fn the_depth_follower_is_off_where_the_depth_is_held_and_waits_for_a_waist() {
    let (truth, frames) = approaching(20);
    let lengths = truth[0].bone_lengths_m();
    let held = Params { depth_window_s: 0.0, ..Params::default() };
    assert!(DepthFollower::new(&camera(), &lengths, &held, synthetic::FPS).is_none());
    let params = Params::default();
    assert!(DepthFollower::new(&camera(), &lengths, &params, 0.0).is_none());
    let mut f = DepthFollower::new(&camera(), &lengths, &params, synthetic::FPS).unwrap();
    let mut no_waist = frames[0];
    no_waist.joints[Joint::Waist.index()] = None;
    assert_eq!(f.push(&no_waist), None);
    assert_eq!(f.push(&skeleton::Pose2::default()), None);
    let z = f.push(&frames[0]).unwrap();
    assert!((z - truth[0].get(Joint::Waist).z).abs() < 0.05, "{z}");
    // A frame without a depth keeps the one before.
    assert_eq!(f.push(&no_waist), Some(z));
}

#[test]
fn a_warmed_up_follower_gives_its_warm_up_a_clips_depths_and_goes_on_as_if_pushed() {
    let (truth, frames) = approaching(150);
    let lengths = truth[0].bone_lengths_m();
    let params = Params::default();
    let fps = synthetic::FPS;
    let (held, rest) = frames.split_at(50);
    let mut warmed = DepthFollower::new(&camera(), &lengths, &params, fps).unwrap();
    let depths = warmed.warm_up(held).unwrap();
    assert_eq!(Some(depths), depth_track(held, &camera(), &lengths, &params, fps));
    let mut pushed = DepthFollower::new(&camera(), &lengths, &params, fps).unwrap();
    for f in held {
        pushed.push(f);
    }
    for f in rest {
        assert_eq!(warmed.push(f), pushed.push(f));
    }
}

/// Lifted frames of `poses`, every joint detected.
fn lifted(poses: &[Pose3]) -> (Vec<pipeline::Frame>, Vec<skeleton::Pose2>) {
    let cam = camera();
    let frames = poses
        .iter()
        .map(|p| pipeline::Frame { pose: Some(*p), diagnostics: Default::default() })
        .collect();
    (frames, poses.iter().map(|p| project(&cam, p)).collect())
}

/// 30 frames of `synthetic::seated_on_floor` lifted with the ankle rule's
/// mistake: the right ankle, whose shin lies along the floor towards the
/// camera, on its deeper solution. The truth, the frames, their keypoints.
fn seated_deeper(pitch: f64) -> (Vec<Pose3>, Vec<pipeline::Frame>, Vec<skeleton::Pose2>) {
    let truth: Vec<Pose3> = (0..30).map(|i| synthetic::seated_on_floor(i, pitch)).collect();
    let (mut frames, keypoints) = lifted(&truth);
    for f in &mut frames {
        let p = f.pose.as_mut().unwrap();
        let (a, k) = (p.get(Joint::RightAnkle), p.get(Joint::RightKnee));
        p.positions_m[Joint::RightAnkle.index()] = dual_point(&a, &k).unwrap();
    }
    (truth, frames, keypoints)
}

proptest! {
    /// The deeper solution of a shin that lies along the floor towards the
    /// camera lies under the floor: it comes back, and nothing else moves.
    #[test]
    fn an_ankle_under_the_floor_comes_back_to_its_other_side(
        pitch in 5.0f64..35.0,
        given in 0.0f64..1.0,
    ) {
        let (truth, mut frames, keypoints) = seated_deeper(pitch);
        // The floor's normal from the mounting, or a rough one: a few degrees
        // off still places the floor near enough at the person.
        let up = mounting_up(pitch + 10.0 * (given - 0.5), 0.0);
        let spine = synthetic::LENGTHS_M[0];
        let done = floor_ankles(&mut frames, &keypoints, up, spine).unwrap();
        prop_assert_eq!(done.moved, truth.len());
        for (f, t) in frames.iter().zip(&truth) {
            let p = f.pose.unwrap();
            for j in Joint::ALL {
                prop_assert!((p.get(j) - t.get(j)).norm() < 1e-9, "{:?}", j);
            }
            prop_assert_eq!(f.diagnostics.corrections.floor_ankles, [false, true]);
        }
        // Again: nothing left under the floor.
        prop_assert_eq!(floor_ankles(&mut frames, &keypoints, up, spine).unwrap().moved, 0);
    }

    /// A stream's floor is the frames' so far: no ankle moves before
    /// `MIN_FLOOR_FRAMES` frames show an unambiguous one, every one after,
    /// and after the last frame the floor is the whole clip's.
    #[test]
    fn a_streams_floor_is_the_frames_so_far_and_ends_at_the_clips(pitch in 5.0f64..35.0) {
        let (_, mut frames, keypoints) = seated_deeper(pitch);
        let (up, spine) = (mounting_up(pitch, 0.0), synthetic::LENGTHS_M[0]);
        let mut clip = frames.clone();
        let whole = floor_ankles(&mut clip, &keypoints, up, spine).unwrap();
        let mut follower = FloorFollower::new(up, spine);
        for (i, (f, k)) in frames.iter_mut().zip(&keypoints).enumerate() {
            let moved = follower.push(f, k);
            prop_assert_eq!(moved, usize::from(i + 1 >= MIN_FLOOR_FRAMES), "frame {}", i);
            prop_assert_eq!(f.diagnostics.corrections.floor_ankles[1], moved == 1);
        }
        prop_assert_eq!(follower.floor(), Some(whole.floor));
        prop_assert_eq!(&frames[MIN_FLOOR_FRAMES..], &clip[MIN_FLOOR_FRAMES..]);
    }

    /// A standing, walking person's ankles stay where they are: their floor
    /// lies under them. (From 5 m on, the walk's shins cross square to their
    /// rays in enough frames to place it; nearer, the rays look down along
    /// them and there is no floor.)
    #[test]
    fn a_walk_keeps_its_ankles(pitch in 0.0f64..30.0, depth in 5.0f64..8.0) {
        let truth = mounted(&synthetic::motion(300, depth), pitch, 0.0);
        let (mut frames, keypoints) = lifted(&truth);
        let up = mounting_up(pitch, 0.0);
        let done = floor_ankles(&mut frames, &keypoints, up, synthetic::LENGTHS_M[0]).unwrap();
        prop_assert_eq!(done.moved, 0);
        prop_assert!(frames.iter().zip(&truth).all(|(f, t)| f.pose.as_ref() == Some(t)));
    }
}

#[test]
fn without_an_unambiguous_ankle_the_floor_is_not_placed_and_nothing_moves() {
    let truth: Vec<Pose3> = (0..30).map(|i| synthetic::seated_on_floor(i, 15.0)).collect();
    let (mut frames, mut keypoints) = lifted(&truth);
    // The left ankles, whose solutions meet, undetected: the right ankles'
    // solutions lie far apart, so no frame places the floor.
    for k in &mut keypoints {
        k.joints[Joint::LeftAnkle.index()] = None;
    }
    let (a, k) = (truth[0].get(Joint::RightAnkle), truth[0].get(Joint::RightKnee));
    assert!((a - dual_point(&a, &k).unwrap()).norm() > FLOOR_ANKLE_AMBIGUITY_M);
    let before = frames.clone();
    assert_eq!(floor_ankles(&mut frames, &keypoints, mounting_up(15.0, 0.0), 0.48), None);
    assert_eq!(frames, before);
    // Too few frames.
    let (mut few, keypoints) = lifted(&truth[..MIN_FLOOR_FRAMES - 1]);
    assert_eq!(floor_ankles(&mut few, &keypoints, mounting_up(15.0, 0.0), 0.48), None);
    // Gaps are skipped, and a spine that is not a number places no floor.
    let (mut frames, keypoints) = lifted(&truth);
    frames[3].pose = None;
    assert!(floor_ankles(&mut frames, &keypoints, mounting_up(15.0, 0.0), 0.48).is_some());
    assert_eq!(floor_ankles(&mut frames, &keypoints, mounting_up(15.0, 0.0), f64::NAN), None);
}
