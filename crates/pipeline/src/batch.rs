//! Whole clips: one lifter forward and, with [`Params::both_directions`], one
//! backward, combined frame by frame; many independent clips in parallel;
//! the pelvis, thighs and shins lengthened to reach their keypoints' rays over a clip
//! ([`reach_legs`]).

use camera::Camera;
use nalgebra::Point3;
use rayon::prelude::*;
use skeleton::{Joint, NUM_BONES, Pose2, Pose3};

use crate::error::Error;
use crate::lifter::{Frame, LEG_JOINTS, Lifter, UPPER_FIXED, UPPER_JOINTS};
use crate::params::Params;

/// The upper body of one pass goes onto the other pass's legs only when the
/// Waist and hips of the two lie within this distance, metres at the supposed
/// depth's scale (a tenth of a hip width): it was solved with its own hips
/// fixed. On Human3.6M any tolerance from 1 cm up scores within 0.1 mm of
/// another; on the synthetic demo 3 cm gave 84.5 mm and no limit 86.1
/// (docs/pipeline.md).
pub const HIP_TOLERANCE_M: f64 = 0.03;

/// Two passes agree on a part of the pose when each of its joints lies within
/// this distance in both, metres at the supposed depth's scale. Such a part is
/// the forward pass's: the passes found the same solution, up to the solver's
/// tolerance, and a choice between them by cost would only follow rounding.
pub const AGREE_M: f64 = 0.01;

/// Lifts one whole clip (a person seen by `camera`, with bone lengths
/// `lengths_m`, at `fps` frames per second) frame by frame in order, and with
/// [`Params::both_directions`] (and `interval` 1) a second time from the last
/// frame to the first. With [`Params::depth_window_s`] each frame's Waist is
/// held at its depth from [`crate::scene::depth_track`] (at the scale of
/// `lengths_m`; at the supposed depth if the clip gives none), or with
/// [`Params::causal`] from [`crate::scene::DepthFollower`], as a stream
/// follows it; else at the supposed depth.
///
/// Each frame then takes its legs (the Waist, hips, knees and ankles) from the
/// pass whose leg solve ended at the lower cost, and its upper body from the
/// pass whose upper-body solve did ([`crate::StageReport::cost`]), where the
/// passes differ on that part (by more than [`AGREE_M`]), provided the
/// two passes' Waist and hips lie within [`HIP_TOLERANCE_M`]; otherwise the whole
/// pose comes from the legs' pass. Where the passes differ and, on every part
/// where they do, the two costs lie within [`Params::blend_cost_ratio`] of the
/// lower, the frame is the mean of the two poses instead, its bones set back
/// to `lengths_m` with [`Params::exact_bone_lengths`] (`diagnostics.blended`).
/// The two passes are independent and run in
/// parallel (`rayon::join`: on one thread inside a one-thread pool), so the
/// result does not depend on the threads. `diagnostics.backward` says which parts came
/// from the backward pass; the other diagnostics are those of the legs' pass,
/// but `reinitialized` and `jump`, which say where the input itself breaks, are
/// the forward pass's. A frame that only one pass could solve keeps that pass's
/// pose. `progress` is called once per frame lifted, by either pass, from
/// either thread. It lifts with `lengths_m` as given: [`reach_legs`] first
/// gives the lengths that [`Params::thigh_reach_quantile`],
/// [`Params::shin_reach_quantile`] and [`Params::pelvis_reach_quantile`] ask
/// for, as
/// `g2opose lift`, `cargo xtask eval` and [`lift_sequences`] do.
///
/// # Errors
///
/// A lifter's error ([`Lifter::new`], [`Lifter::lift`]).
pub fn lift_clip(
    camera: &Camera,
    lengths_m: &[f64; NUM_BONES],
    params: &Params,
    frames: &[Pose2],
    fps: f64,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Frame>, Error> {
    let depths = clip_depths(camera, lengths_m, params, frames, fps);
    lift_clip_at(camera, lengths_m, params, frames, depths.as_deref(), progress)
}

/// The clip's depth track where `params` asks for one ([`Params::tracks_depth`]).
fn clip_depths(
    camera: &Camera,
    lengths_m: &[f64; NUM_BONES],
    params: &Params,
    frames: &[Pose2],
    fps: f64,
) -> Option<Vec<f64>> {
    if !params.tracks_depth() {
        None
    } else if params.causal {
        // As a stream: its warm-up's depths as a clip's, then each frame's
        // from the frames so far (the supposed depth before any has one).
        let mut f = crate::scene::DepthFollower::new(camera, lengths_m, params, fps)?;
        let d = params.supposed_depth_m;
        let held = crate::scene::warm_up_of(frames);
        let mut out = f.warm_up(held).unwrap_or_else(|| vec![d; held.len()]);
        out.extend(frames[held.len()..].iter().map(|frame| f.push(frame).unwrap_or(d)));
        Some(out)
    } else {
        crate::scene::depth_track(frames, camera, lengths_m, params, fps)
    }
}

/// One pass of `lifter` over `frames` in `order`, each frame's Waist held at
/// its depth from `depths_m` when given; `progress` once per frame.
fn pass(
    mut lifter: Lifter,
    frames: &[Pose2],
    depths_m: Option<&[f64]>,
    order: impl Iterator<Item = usize>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Frame>, Error> {
    order
        .map(|i| {
            progress();
            if let Some(d) = depths_m {
                lifter.set_depth(d[i]);
            }
            lifter.lift(&frames[i])
        })
        .collect()
}

/// The bone lengths `lengths_m` with both thighs, both shins and both pelvis
/// bones raised for this clip ([`Params::thigh_reach_quantile`],
/// [`Params::shin_reach_quantile`], [`Params::pelvis_reach_quantile`];
/// unchanged where those are `None`).
///
/// The clip's legs are lifted once forward, as [`lift_clip`] would lift them
/// but without its backward pass and without the upper body (about half a
/// pass; the legs as a full lifter's but for what the leg rule takes from the
/// unsolved Neck). In each lifted frame the gap between the hip and
/// the knee's camera ray is the shortest the thigh can be and still put the
/// knee on its ray; each thigh's ratio of that gap to its length is taken at
/// its quantile over the frames, the two thighs' ratios are averaged (the
/// skeleton is symmetric), and both thighs are lengthened by it when it is
/// above 1. The shins likewise, from the knee's ray to the ankle's: the gap
/// from the point of the knee's ray nearest the lifted knee (the pass placed
/// the knee with the thighs before their reach, so it may lie off its ray)
/// to the ankle's ray. The pelvis bones likewise, from the Waist's ray (at its
/// point nearest the lifted Waist, which a short pelvis pulls off it) to each
/// hip's ray, or from the lifted Waist when its keypoint is missing. Bones are
/// never shortened: a gap only bounds a bone
/// from below. A bone pair with fewer than [`MIN_REACH_FRAMES`] solved frames
/// that show both of its joints' keypoints keeps its lengths. With
/// [`Params::causal`] only the first [`crate::scene::WARMUP_FRAMES`] count,
/// as a stream has them before it lifts.
///
/// # Errors
///
/// A lifter's error ([`Lifter::new`], [`Lifter::lift`]).
pub fn reach_legs(
    camera: &Camera,
    lengths_m: &[f64; NUM_BONES],
    params: &Params,
    frames: &[Pose2],
    fps: f64,
) -> Result<[f64; NUM_BONES], Error> {
    let (thighs_q, shins_q, pelvis_q) =
        (params.thigh_reach_quantile, params.shin_reach_quantile, params.pelvis_reach_quantile);
    if thighs_q.is_none() && shins_q.is_none() && pelvis_q.is_none() {
        return Ok(*lengths_m);
    }
    let frames = if params.causal { crate::scene::warm_up_of(frames) } else { frames };
    let once = Params {
        both_directions: false,
        thigh_reach_quantile: None,
        shin_reach_quantile: None,
        pelvis_reach_quantile: None,
        ..params.clone()
    };
    let depths = clip_depths(camera, lengths_m, &once, frames, fps);
    let lifter = Lifter::new(*camera, *lengths_m, once)?.legs_only();
    let out = pass(lifter, frames, depths.as_deref(), 0..frames.len(), &|| {})?;
    let sides = [
        (Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle),
        (Joint::RightHip, Joint::RightKnee, Joint::RightAnkle),
    ];
    let bone = |j: Joint| j.bone().map_or(0, |b| b.index());
    // Per side: the pelvis bone's, the thigh's and the shin's ratios of gap
    // to length.
    let mut pelvis: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let mut thighs: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let mut shins: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for (f, p2) in out.iter().zip(frames) {
        let Some(pose) = f.pose.as_ref().filter(|_| f.diagnostics.solved) else { continue };
        let ray = |j: Joint| p2.get(j).and_then(|k| camera.back_project(&k.pixel()).ok());
        let waist = pose.get(Joint::Waist);
        let waist = ray(Joint::Waist).map_or(waist, |w| nearest_on(&w, &waist));
        for (k, &(hip, knee, ankle)) in sides.iter().enumerate() {
            if let Some(hip_ray) = ray(hip) {
                let r = hip_ray.distance_to(&waist) / lengths_m[bone(hip)];
                if r.is_finite() {
                    pelvis[k].push(r);
                }
            }
            let Some(knee_ray) = ray(knee) else { continue };
            let r = knee_ray.distance_to(&pose.get(hip)) / lengths_m[bone(knee)];
            if r.is_finite() {
                thighs[k].push(r);
            }
            let Some(ankle_ray) = ray(ankle) else { continue };
            let on_ray = nearest_on(&knee_ray, &pose.get(knee));
            let r = ankle_ray.distance_to(&on_ray) / lengths_m[bone(ankle)];
            if r.is_finite() {
                shins[k].push(r);
            }
        }
    }
    let mut reached = *lengths_m;
    let (hips, knees, ankles) = (sides.map(|s| s.0), sides.map(|s| s.1), sides.map(|s| s.2));
    for (q, ratios, children) in
        [(pelvis_q, pelvis, hips), (thighs_q, thighs, knees), (shins_q, shins, ankles)]
    {
        let Some(q) = q else { continue };
        if ratios.iter().any(|r| r.len() < MIN_REACH_FRAMES) {
            continue;
        }
        let [left, right] = ratios.map(|mut r| crate::proportions::quantile_of(&mut r, q));
        let (Some(left), Some(right)) = (left, right) else { continue };
        let gain = (0.5 * (left + right)).max(1.0);
        for j in children {
            reached[bone(j)] *= gain;
        }
    }
    Ok(reached)
}

/// The point of `ray` nearest `point` (the camera's centre if `point` lies
/// behind it).
fn nearest_on(ray: &camera::Ray, point: &Point3<f64>) -> Point3<f64> {
    ray.at(ray.direction.dot(&point.coords).max(0.0))
}

/// The fewest solved frames showing a bone's joints from which [`reach_legs`]
/// lengthens it.
pub const MIN_REACH_FRAMES: usize = 10;

/// [`lift_clip`] with the Waist of each frame held at `depths_m[i]`
/// ([`Lifter::set_depth`]; one per frame) instead of a depth track or the
/// supposed depth (`None`), e.g. a known depth.
///
/// # Errors
///
/// A lifter's error, or [`Error::BadParameter`] if `depths_m` does not have
/// one finite positive depth per frame.
pub fn lift_clip_at(
    camera: &Camera,
    lengths_m: &[f64; NUM_BONES],
    params: &Params,
    frames: &[Pose2],
    depths_m: Option<&[f64]>,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Frame>, Error> {
    if let Some(d) = depths_m
        && (d.len() != frames.len() || d.iter().any(|z| !(z.is_finite() && *z > 0.0)))
    {
        return Err(Error::BadParameter {
            name: "depths_m",
            message: "one finite positive depth per frame".into(),
        });
    }
    let lifter = || Lifter::new(*camera, *lengths_m, params.clone());
    let forward = || pass(lifter()?, frames, depths_m, 0..frames.len(), progress);
    if !params.lifts_backward() {
        return forward();
    }
    let (out, backward) = rayon::join(forward, || {
        pass(lifter()?, frames, depths_m, (0..frames.len()).rev(), progress)
    });
    let mut out = out?;
    for (f, b) in out.iter_mut().zip(backward?.into_iter().rev()) {
        *f =
            combine(f, &b, params.exact_bone_lengths.then_some(lengths_m), params.blend_cost_ratio);
    }
    Ok(out)
}

/// One frame of the forward pass `f` and of the backward pass `b`, combined as
/// [`lift_clip`] says; `lengths` re-exacts the bones of a combined pose;
/// `blend` is [`Params::blend_cost_ratio`].
fn combine(f: &Frame, b: &Frame, lengths: Option<&[f64; NUM_BONES]>, blend: Option<f64>) -> Frame {
    let (pf, pb) = match (f.pose, b.pose) {
        (Some(pf), Some(pb)) => (pf, pb),
        (None, Some(_)) => return from_backward(f, b, [true, true]),
        _ => return *f,
    };
    let differ =
        |joints: &[Joint]| joints.iter().any(|&j| (pf.get(j) - pb.get(j)).norm() > AGREE_M);
    let (legs_differ, upper_differ) = (differ(&LEG_JOINTS), differ(&UPPER_JOINTS[UPPER_FIXED..]));
    let (df, db) = (&f.diagnostics, &b.diagnostics);
    if let Some(ratio) = blend {
        let close = |x: f64, y: f64| (x - y).abs() <= ratio * x.min(y);
        let legs_close = !legs_differ || close(df.legs.cost, db.legs.cost);
        let upper_close = !upper_differ || close(df.upper.cost, db.upper.cost);
        if (legs_differ || upper_differ) && legs_close && upper_close {
            return blended(f, &pf, &pb, lengths);
        }
    }
    let legs_b = legs_differ && db.legs.cost < df.legs.cost;
    let upper_b = upper_differ && db.upper.cost < df.upper.cost;
    let (legs, upper) = if legs_b { (&pb, &pf) } else { (&pf, &pb) };
    if legs_b == upper_b || hips_apart(legs, upper) > HIP_TOLERANCE_M {
        return if legs_b { from_backward(f, b, [true, true]) } else { *f };
    }
    let mut pose = *legs;
    for &j in &UPPER_JOINTS[UPPER_FIXED..] {
        pose.positions_m[j.index()] = upper.get(j);
    }
    if let Some(lengths) = lengths {
        crate::scene::exact_lengths(&mut pose, lengths);
    }
    let mut out = if legs_b { from_backward(f, b, [true, false]) } else { *f };
    out.diagnostics.backward = [legs_b, upper_b];
    out.pose = Some(pose);
    out
}

/// The forward frame `f` with the mean of its pose `pf` and the backward
/// pass's `pb`, its bones set back to `lengths`.
fn blended(f: &Frame, pf: &Pose3, pb: &Pose3, lengths: Option<&[f64; NUM_BONES]>) -> Frame {
    let mut pose = *pf;
    for (p, q) in pose.positions_m.iter_mut().zip(&pb.positions_m) {
        *p = nalgebra::center(p, q);
    }
    if let Some(lengths) = lengths {
        crate::scene::exact_lengths(&mut pose, lengths);
    }
    let mut out = *f;
    out.pose = Some(pose);
    out.diagnostics.blended = true;
    out
}

/// The backward frame `b` with the forward frame `f`'s input flags.
fn from_backward(f: &Frame, b: &Frame, parts: [bool; 2]) -> Frame {
    let mut out = *b;
    out.diagnostics.reinitialized = f.diagnostics.reinitialized;
    out.diagnostics.jump = f.diagnostics.jump;
    out.diagnostics.backward = parts;
    out
}

/// The largest distance between the two poses' Waists and hips.
fn hips_apart(a: &Pose3, b: &Pose3) -> f64 {
    [Joint::Waist, Joint::LeftHip, Joint::RightHip]
        .iter()
        .map(|&j| (a.get(j) - b.get(j)).norm())
        .fold(0.0, f64::max)
}

/// A clip's lifted frames and the bone lengths they were lifted with
/// ([`lift_sequences`]).
pub type LiftedClip = (Vec<Frame>, [f64; NUM_BONES]);

/// Lifts independent clips (each a person seen by `camera`, with Step 1's bone
/// lengths `lengths_m`, at `fps`) in parallel across the cores, each as
/// `g2opose lift` lifts one: [`reach_legs`], then [`lift_clip`] with the
/// lengths it gives. The output is in input order, each clip's frames with the
/// lengths they were lifted with, and the same as lifting the clips one by one.
///
/// # Errors
///
/// The first error of any clip.
pub fn lift_sequences(
    camera: &Camera,
    lengths_m: &[f64; NUM_BONES],
    params: &Params,
    sequences: &[Vec<Pose2>],
    fps: f64,
) -> Result<Vec<LiftedClip>, Error> {
    sequences
        .par_iter()
        .map(|frames| {
            let lengths = reach_legs(camera, lengths_m, params, frames, fps)?;
            Ok((lift_clip(camera, &lengths, params, frames, fps, &|| {})?, lengths))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lifter::Diagnostics;
    use proptest::prelude::*;

    /// A frame of `pose` whose leg and upper-body solves ended at `costs`.
    fn frame(pose: Pose3, costs: [f64; 2]) -> Frame {
        let mut diagnostics = Diagnostics::default();
        diagnostics.legs.cost = costs[0];
        diagnostics.upper.cost = costs[1];
        Frame { pose: Some(pose), diagnostics }
    }

    /// The synthetic pose with its left arm moved by `by` metres.
    fn arm_moved(by: f64) -> Pose3 {
        let mut p = crate::synthetic::frame(3, 5.0);
        for j in [Joint::LeftElbow, Joint::LeftWrist] {
            p.positions_m[j.index()].z += by;
        }
        p
    }

    proptest! {
        /// Where the passes differ on the upper body only, the frame is their
        /// mean exactly when the two upper-body costs lie within the ratio of
        /// the lower (the legs' costs do not count where the legs agree), and
        /// otherwise the pose of the pass with the lower upper-body cost.
        #[test]
        fn passes_that_fit_alike_are_averaged(
            cf in 0.01f64..10.0,
            rel in 0.0f64..1.0,
            backward_lower in any::<bool>(),
            legs in (0.01f64..10.0, 0.01f64..10.0),
            ratio in 0.0f64..0.6,
            by in 0.02f64..0.3,
        ) {
            let cb = if backward_lower { cf / (1.0 + rel) } else { cf * (1.0 + rel) };
            let (pf, pb) = (crate::synthetic::frame(3, 5.0), arm_moved(by));
            let (f, b) = (frame(pf, [legs.0, cf]), frame(pb, [legs.1, cb]));
            let out = combine(&f, &b, None, Some(ratio));
            let pose = out.pose.unwrap();
            let close = (cf - cb).abs() <= ratio * cf.min(cb);
            prop_assert_eq!(out.diagnostics.blended, close);
            for j in Joint::ALL {
                let expected = if close {
                    nalgebra::center(&pf.get(j), &pb.get(j))
                } else if backward_lower {
                    pb.get(j)
                } else {
                    pf.get(j)
                };
                prop_assert!((pose.get(j) - expected).norm() < 1e-12, "{:?}", j);
            }
            // Without the ratio no frame is a mean.
            let plain = combine(&f, &b, None, None);
            prop_assert!(!plain.diagnostics.blended);
            let chosen = if backward_lower { pb } else { pf };
            prop_assert_eq!(plain.pose.unwrap(), chosen);
        }
    }

    /// A mean of two poses has bones a little short where the two disagree;
    /// with lengths given they are set back, and passes that agree are never
    /// averaged.
    #[test]
    fn a_mean_keeps_its_bones_and_agreeing_passes_stay_as_they_are() {
        let pf = crate::synthetic::frame(3, 5.0);
        let lengths = pf.bone_lengths_m();
        let pb = arm_moved(0.2);
        let out =
            combine(&frame(pf, [1.0, 1.0]), &frame(pb, [1.0, 1.1]), Some(&lengths), Some(0.25));
        assert!(out.diagnostics.blended);
        let got = out.pose.unwrap().bone_lengths_m();
        for (g, l) in got.iter().zip(&lengths) {
            assert!((g - l).abs() < 1e-9, "{g} against {l}");
        }
        let mean = nalgebra::center(&pf.get(Joint::LeftElbow), &pb.get(Joint::LeftElbow));
        assert!((out.pose.unwrap().get(Joint::LeftElbow) - mean).norm() > 1e-4);
        // Within AGREE_M the forward pass is kept as it is, whatever the costs.
        let near = arm_moved(0.5 * AGREE_M);
        let out =
            combine(&frame(pf, [1.0, 1.0]), &frame(near, [1.0, 1.0]), Some(&lengths), Some(0.25));
        assert!(!out.diagnostics.blended);
        assert_eq!(out.pose.unwrap(), pf);
    }
}
