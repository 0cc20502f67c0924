//! Several synchronized, calibrated views of one scene:
//! `--input A --camera A.ron --input B --camera B.ron ...`, or one calibration
//! TOML holding every camera.
//!
//! Each view's people are tracked as for one view; the tracks are matched
//! across views by their epipolar distance when every camera is placed in a
//! world frame (or, with one person in every view, trivially); Step 1 runs
//! over every view of each person, as the paper's does; each view is lifted in
//! its own camera frame and, with extrinsics, also in the world frame, where
//! the views' Waists are triangulated and each view's pose is scaled about its
//! camera to meet them (docs/cli.md).

use camera::Camera;
use formats::camera_file::{self, Extrinsics, View};
use formats::keypoints::{Input, ReadOptions};
use formats::track::{Track, assign};
use nalgebra::{Matrix3, Point2, Point3, Vector3};
use skeleton::{Joint, NUM_BONES, Pose2};

use crate::error::Error;
use crate::people::{self, LiftedClip, Who};
use crate::{LiftArgs, lift, note, output};

/// Tracks of two views are one person only when their mean epipolar distance
/// is under this, in normalized image units (about 20 pixels at a focal length
/// of 1000 px).
const EPIPOLAR_GATE: f64 = 0.02;

/// The views of `a`: each `--input` with its camera.
fn views_of(a: &LiftArgs) -> Result<Vec<View>, Error> {
    let n = a.input.len();
    let usage = |m: String| Err(Error::Usage(m));
    if !(a.view.is_empty() || a.view.len() == n) {
        return usage(format!(
            "{} --view for {n} --input: give one per input, or none",
            a.view.len()
        ));
    }
    let view = |i: usize| a.view.get(i).map(String::as_str);
    match a.camera.len() {
        c if c == n => (0..n)
            .map(|i| camera_file::read_calibrated(&a.camera[i], view(i)).map_err(Error::from))
            .collect(),
        1 if !a.view.is_empty() => (0..n)
            .map(|i| camera_file::read_calibrated(&a.camera[0], view(i)).map_err(Error::from))
            .collect(),
        1 => {
            let all = camera_file::read_views(&a.camera[0])?;
            if all.len() < n {
                return Err(Error::input(
                    &a.camera[0],
                    format!("holds {} camera(s) for {n} --input", all.len()),
                ));
            }
            Ok(all.into_iter().take(n).collect())
        }
        c => usage(format!(
            "{c} --camera for {n} --input: give one camera per input, or one calibration .toml holding them all"
        )),
    }
}

/// The normalized, undistorted image point of a keypoint.
fn normalized(camera: &Camera, pose: &Pose2, j: usize) -> Option<Point2<f64>> {
    pose.joints[j].and_then(|k| camera.normalized(&k.pixel()).ok())
}

/// The mean symmetric epipolar distance between two tracks of views `a` and
/// `b` over the frames and joints both show, normalized image units; `None`
/// when they share too little.
fn epipolar_cost(a: (&View, &Track), b: (&View, &Track)) -> Option<f64> {
    let (ea, eb) = (a.0.extrinsics?, b.0.extrinsics?);
    // x_b^T E x_a = 0 with E = [t]x R, R and t taking view a's frame to b's.
    let r = eb.rotation * ea.rotation.inverse();
    let t = eb.translation - r * ea.translation;
    let e = t.cross_matrix() * r.matrix();
    let (mut sum, mut n) = (0.0, 0usize);
    for (pa, pb) in a.1.frames.iter().zip(&b.1.frames) {
        for j in 0..skeleton::NUM_JOINTS {
            let (Some(xa), Some(xb)) =
                (normalized(&a.0.camera, pa, j), normalized(&b.0.camera, pb, j))
            else {
                continue;
            };
            let (xa, xb) = (xa.to_homogeneous(), xb.to_homogeneous());
            let lb = e * xa;
            let la = e.transpose() * xb;
            let d = xb.dot(&lb).abs();
            let (na, nb) = (la.xy().norm(), lb.xy().norm());
            if na > 1e-12 && nb > 1e-12 {
                sum += 0.5 * (d / na + d / nb);
                n += 1;
            }
        }
    }
    (n >= 20).then(|| sum / n as f64)
}

/// Matches every view's tracks to the first view's; returns per view its
/// tracks with ids made common (a track seen in no other view keeps an id of
/// its own, after the first view's), and a note.
fn match_people(
    views: &[View],
    mut tracks: Vec<Vec<Track>>,
) -> Result<(Vec<Vec<Track>>, String), Error> {
    if tracks.iter().all(|t| t.len() == 1) {
        for t in tracks.iter_mut().flatten() {
            t.id = 0;
        }
        return Ok((tracks, "one person in every view: the same person".into()));
    }
    if let Some(v) = views.iter().find(|v| v.extrinsics.is_none()) {
        return Err(Error::Usage(format!(
            "view {}: several people in several views can only be matched across views with every camera's rotation and translation (a calibration .toml, or rotation and translation in the camera file)",
            v.name
        )));
    }
    let mut next = tracks[0].iter().map(|t| t.id).max().unwrap_or(0) + 1;
    let mut matched = 0;
    let (first, rest) = tracks.split_at_mut(1);
    for (k, view_tracks) in rest.iter_mut().enumerate() {
        let v = k + 1;
        let (rows, cols) = (first[0].len(), view_tracks.len());
        const FAR: f64 = 1e6;
        let mut cost = vec![FAR; rows * cols];
        for (r, ta) in first[0].iter().enumerate() {
            for (c, tb) in view_tracks.iter().enumerate() {
                if let Some(x) =
                    epipolar_cost((&views[0], ta), (&views[v], tb)).filter(|x| *x < EPIPOLAR_GATE)
                {
                    cost[r * cols + c] = x;
                }
            }
        }
        let pairs = assign(&cost, rows, cols);
        let mut ids = vec![None; cols];
        for (r, c) in pairs.iter().enumerate() {
            if let Some(c) = *c
                && cost[r * cols + c] < FAR
            {
                ids[c] = Some(first[0][r].id);
                matched += 1;
            }
        }
        for (t, id) in view_tracks.iter_mut().zip(ids) {
            t.id = id.unwrap_or_else(|| {
                next += 1;
                next - 1
            });
        }
    }
    Ok((
        tracks,
        format!("{matched} track(s) matched to the first view's people by epipolar distance"),
    ))
}

/// The point nearest every ray `(centre, direction)` in the least-squares
/// sense; `None` for fewer than two rays or parallel ones.
fn triangulate(rays: &[(Point3<f64>, Vector3<f64>)]) -> Option<Point3<f64>> {
    if rays.len() < 2 {
        return None;
    }
    let (mut a, mut b) = (Matrix3::zeros(), Vector3::zeros());
    for (c, d) in rays {
        let d = d.normalize();
        let p = Matrix3::identity() - d * d.transpose();
        a += p;
        b += p * c.coords;
    }
    a.try_inverse().map(|inv| Point3::from(inv * b))
}

/// Lifts several views together (`--input` given more than once).
pub(crate) fn run(
    a: &LiftArgs,
    params: pipeline::Params,
    kind: output::Kind,
    read: &ReadOptions,
) -> Result<(), Error> {
    let views = views_of(a)?;
    let Some(out) = a.output.as_deref() else {
        return Err(Error::Usage(
            "several views write one file per view: give --output NAME.json (written as NAME.VIEW.json)"
                .into(),
        ));
    };
    let mut inputs: Vec<Input> = Vec::with_capacity(views.len());
    for (path, view) in a.input.iter().zip(&views) {
        if path.as_os_str() == "-" {
            return Err(Error::Usage(
                "several views are read from files, not standard input".into(),
            ));
        }
        output::refuse_overwriting_input(&output::tagged_path(out, &view.name), path)?;
        let mut input = formats::keypoints::read(path, read)?;
        for n in &input.notes {
            note(a.quiet, &format!("view {}: {n}", view.name));
        }
        if a.fps.is_some() {
            input.fps = a.fps;
        }
        inputs.push(input);
    }
    let mut tracks = Vec::with_capacity(views.len());
    for input in &inputs {
        tracks.push(people::choose(input, Who::All)?.0);
    }
    let (tracks, how) = match_people(&views, tracks)?;
    note(a.quiet, &how);
    // The people to lift: the first view's ids, and any seen only elsewhere.
    let mut ids: Vec<i64> = tracks.iter().flatten().map(|t| t.id).collect();
    ids.sort_unstable();
    ids.dedup();
    let ids: Vec<i64> = match a.person {
        Who::All => ids,
        Who::Id(id) if ids.contains(&id) => vec![id],
        Who::Id(id) => {
            return Err(Error::Usage(format!(
                "--person {id}: no such person; the people are {}",
                ids.iter().map(i64::to_string).collect::<Vec<_>>().join(", ")
            )));
        }
        Who::Largest => tracks[0]
            .iter()
            .max_by(|x, y| x.mean_size_px.total_cmp(&y.mean_size_px))
            .map(|t| t.id)
            .into_iter()
            .collect(),
    };
    // Per view, per person lifted: (id, lifted).
    let mut lifted: Vec<Vec<(i64, lift::Lifted)>> = vec![Vec::new(); views.len()];
    for &id in &ids {
        // Step 1 over every view of this person, on undistorted pixels.
        let seen: Vec<(usize, &Track)> = tracks
            .iter()
            .enumerate()
            .filter_map(|(v, ts)| ts.iter().find(|t| t.id == id).map(|t| (v, t)))
            .collect();
        // As each view is lifted, once (its notes come with its lift).
        let mut notes: Vec<Vec<String>> = vec![Vec::new(); seen.len()];
        let prepared: Vec<_> = seen
            .iter()
            .zip(&mut notes)
            .map(|((v, t), n)| lift::prepare(&inputs[*v], &t.frames, &views[*v].camera, &params, n))
            .collect();
        let undistorted: Vec<&[Pose2]> = prepared.iter().map(|p| p.0.as_slice()).collect();
        let proportions: Option<[f64; NUM_BONES]> =
            pipeline::recover_proportions(&[undistorted.as_slice()], &params).ok();
        let mut options = lift::Options {
            params: params.clone(),
            height_m: a.height,
            mounting: None,
            progress: false,
            proportions,
            reach_gains: None,
        };
        // Step 1 of each view with the shared proportions.
        let prepared = seen
            .iter()
            .zip(prepared)
            .zip(&mut notes)
            .map(|(((v, _), p), n)| {
                lift::Prepared::with_step1(&inputs[*v], p, &views[*v].camera, &options, n)
            })
            .collect::<Result<Vec<_>, Error>>()?;
        // The legs' reach over every view: each bone the longest any view asks for.
        let mut gains = [1.0f64; NUM_BONES];
        for ((v, _), p) in seen.iter().zip(&prepared) {
            let g = lift::reach_gains(&inputs[*v], &views[*v].camera, &options, p)?;
            for (a, b) in gains.iter_mut().zip(g) {
                *a = a.max(b);
            }
        }
        options.reach_gains = Some(gains);
        for (((v, t), p), mut notes) in seen.iter().zip(prepared).zip(notes) {
            let camera = &views[*v].camera;
            let l = lift::lift_prepared(&inputs[*v], &t.frames, camera, &options, p, &mut notes)?;
            for n in &notes {
                note(a.quiet, &format!("view {}, person {id}: {n}", views[*v].name));
            }
            lifted[*v].push((id, l));
        }
    }
    if views.iter().all(|v| v.extrinsics.is_some()) {
        world_frame(&views, &mut lifted);
    } else {
        note(a.quiet, "not every camera has a rotation and translation: no world frame");
    }
    for (v, people) in lifted.into_iter().enumerate() {
        if people.is_empty() {
            note(a.quiet, &format!("view {}: nobody to lift", views[v].name));
            continue;
        }
        let clip = LiftedClip::of(people);
        crate::write_clip(
            &clip,
            kind,
            Some(&output::tagged_path(out, &views[v].name)),
            &a.input[v],
            a.quiet,
        )?;
    }
    Ok(())
}

/// Sets every frame's `joints_world_m`: per person and frame, the Waist
/// triangulated from every view that shows it, each view's pose scaled about
/// its camera so that its Waist meets that point, and taken to the world frame.
fn world_frame(views: &[View], lifted: &mut [Vec<(i64, lift::Lifted)>]) {
    let extrinsics: Vec<Extrinsics> = views.iter().filter_map(|v| v.extrinsics).collect();
    let ids: Vec<i64> = lifted.iter().flatten().map(|(id, _)| *id).collect();
    let waist = Joint::Waist.index();
    for id in ids {
        let frames = lifted
            .iter()
            .flatten()
            .filter(|(i, _)| *i == id)
            .map(|(_, l)| l.frames.len())
            .min()
            .unwrap_or(0);
        for f in 0..frames {
            let mut rays = Vec::new();
            for (v, people) in lifted.iter().enumerate() {
                let Some((_, l)) = people.iter().find(|(i, _)| *i == id) else { continue };
                let Some([u, w, _]) = l.frames[f].keypoints_px[waist] else { continue };
                let Ok(n) = views[v].camera.normalized(&Point2::new(u, w)) else { continue };
                let e = &extrinsics[v];
                rays.push((e.centre(), e.rotation.inverse() * n.to_homogeneous()));
            }
            let Some(x) = triangulate(&rays) else { continue };
            for (v, people) in lifted.iter_mut().enumerate() {
                let Some((_, l)) = people.iter_mut().find(|(i, _)| *i == id) else { continue };
                let frame = &mut l.frames[f];
                let Some(joints) = &frame.joints_m else { continue };
                let e = &extrinsics[v];
                let target = e.to_camera(&x);
                let z = joints[waist][2];
                if !(z > 1e-9 && target.z > 1e-9) {
                    continue;
                }
                let s = target.z / z;
                frame.joints_world_m = Some(
                    joints
                        .iter()
                        .map(|p| e.to_world(&Point3::from(Vector3::from(*p) * s)).coords.into())
                        .collect(),
                );
            }
        }
    }
}
