//! `cargo xtask eval`: the pipeline on Human3.6M, Eq. 37 MPJPE per action.
//!
//! A first cut of issue 6: ground-truth 2D (the 3D projected through the real
//! camera, with or without distortion), every camera, the paper's protocol for
//! Eq. 37 (frames whose root depth stays within `T` of the first frame) and all
//! frames.

use std::collections::BTreeMap;
use std::path::PathBuf;

use eval::h36m::Dataset;
use eval::metrics::{mpjpe_eq37, pa_mpjpe};
use nalgebra::Point3;
use pipeline::{Lifter, Params};
use skeleton::{HeadPoint, Joint, Keypoint, Layout, Pose2};

struct Options {
    data: PathBuf,
    subjects: Option<Vec<String>>,
    actions: Vec<String>,
    pinhole: bool,
    quick: bool,
    gt_lengths: bool,
    gt_init: bool,
    params: Params,
}

const PAPER_ACTIONS: [&str; 6] =
    ["Directions", "Discussion", "Eating", "Posing", "Sitting", "SittingDown"];

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        data: PathBuf::new(),
        subjects: None,
        actions: PAPER_ACTIONS.iter().map(|s| s.to_string()).collect(),
        pinhole: false,
        quick: false,
        gt_lengths: false,
        gt_init: false,
        params: Params::default(),
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().cloned().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--data" => o.data = PathBuf::from(value()?),
            "--subjects" => o.subjects = Some(value()?.split(',').map(str::to_string).collect()),
            "--actions" => o.actions = value()?.split(',').map(str::to_string).collect(),
            "--input" => match value()?.as_str() {
                "gt" => o.pinhole = false,
                "gt-pinhole" => o.pinhole = true,
                other => {
                    return Err(format!(
                        "--input {other}: this first cut supports gt and gt-pinhole"
                    ));
                }
            },
            "--params" => {
                let path = value()?;
                let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
                o.params = Params::from_ron(&text).map_err(|e| format!("{path}: {e}"))?;
            }
            "--quick" => o.quick = true,
            "--gt-lengths" => o.gt_lengths = true,
            "--gt-init" => o.gt_init = true,
            other => return Err(format!("unknown option {other}")),
        }
    }
    if o.data.as_os_str().is_empty() {
        return Err("--data DIR is required".into());
    }
    Ok(o)
}

/// The ground-truth 2D pose of one frame: the 17 world joints (mm) through the
/// camera, mapped to the model.
fn project_frame(
    frame_mm: &[Point3<f64>; 17],
    cam: &eval::h36m::SubjectCamera,
    camera: &camera::Camera,
    head: HeadPoint,
) -> Pose2 {
    let cam_mm: Vec<Point3<f64>> =
        frame_mm.iter().map(|p| cam.camera_from_world_mm.transform_point(p)).collect();
    let model = Layout::H36m17.to_points3(&cam_mm, head).unwrap_or([Point3::origin(); 15]);
    let mut p = Pose2::default();
    for j in Joint::ALL {
        p.joints[j.index()] =
            camera.project(&model[j.index()]).and_then(|px| Keypoint::new(px, 1.0));
    }
    p
}

pub(crate) fn run(args: &[String]) -> Result<(), String> {
    let o = parse(args)?;
    let data = Dataset::open(&o.data).map_err(|e| e.to_string())?;
    let subjects = o.subjects.clone().unwrap_or_else(|| data.subjects());
    let head = HeadPoint::Face;
    let mut per_action: BTreeMap<String, (f64, usize, f64, usize, f64)> = BTreeMap::new();
    let start = std::time::Instant::now();
    let mut lifted_frames = 0usize;
    let mut per_joint = [0.0f64; 15];
    let mut per_joint_n = 0usize;
    let mut lift_seconds = 0.0;
    for subject in &subjects {
        let cameras = data.cameras(subject).map_err(|e| e.to_string())?;
        // Step 1 as the paper runs it: proportions from every action and view of
        // the subject (ground-truth 2D).
        let mut actions_2d = Vec::new();
        for entry in
            data.sequences.iter().filter(|s| &s.subject == subject && o.actions.contains(&s.action))
        {
            let seq = data.load_sequence(entry).map_err(|e| e.to_string())?;
            let frames = if o.quick { seq.frames_mm.len().min(200) } else { seq.frames_mm.len() };
            let mut views = Vec::new();
            for cam in &cameras {
                let camera = if o.pinhole { cam.camera.without_distortion() } else { cam.camera };
                views.push(
                    seq.frames_mm[..frames]
                        .iter()
                        .map(|f| project_frame(f, cam, &camera, head))
                        .collect::<Vec<_>>(),
                );
            }
            actions_2d.push(views);
        }
        let props =
            pipeline::recover_proportions(&actions_2d, &o.params).map_err(|e| e.to_string())?;
        for entry in
            data.sequences.iter().filter(|s| &s.subject == subject && o.actions.contains(&s.action))
        {
            let seq = data.load_sequence(entry).map_err(|e| e.to_string())?;
            let frames = if o.quick { seq.frames_mm.len().min(200) } else { seq.frames_mm.len() };
            for cam in &cameras {
                let camera = if o.pinhole { cam.camera.without_distortion() } else { cam.camera };
                // Truth in the camera frame, metres, in the model's 15 joints.
                let truth: Vec<[Point3<f64>; 15]> = seq.frames_mm[..frames]
                    .iter()
                    .map(|f| {
                        let cam_mm: Vec<Point3<f64>> =
                            f.iter().map(|p| cam.camera_from_world_mm.transform_point(p)).collect();
                        let model = Layout::H36m17
                            .to_points3(&cam_mm, head)
                            .unwrap_or([Point3::origin(); 15]);
                        model.map(|p| Point3::from(p.coords / 1000.0))
                    })
                    .collect();
                let inputs: Vec<Pose2> = truth
                    .iter()
                    .map(|t| {
                        let mut p = Pose2::default();
                        for j in Joint::ALL {
                            p.joints[j.index()] =
                                camera.project(&t[j.index()]).and_then(|px| Keypoint::new(px, 1.0));
                        }
                        p
                    })
                    .collect();
                // The spine at the supposed depth from this view's frames (Eq. 5).
                let spine = pipeline::spine_length_at_depth(
                    &inputs,
                    &camera,
                    o.params.supposed_depth_m,
                    o.params.spine_quantile,
                )
                .map_err(|e| e.to_string())?;
                if std::env::var_os("G2OPOSE_PRINT_LENGTHS").is_some() {
                    let scale = o.params.supposed_depth_m / truth[0][0].z;
                    let gt = skeleton::bone_lengths(&truth[0]).map(|l| l * scale);
                    let est = pipeline::bone_lengths(&props, spine);
                    let ratios: Vec<String> =
                        (0..14).map(|i| format!("{:.2}", est[i] / gt[i])).collect();
                    eprintln!(
                        "{} {} cam {}: recovered / true length per bone: {}",
                        entry.subject,
                        entry.action,
                        cam.id,
                        ratios.join(" ")
                    );
                }
                let lengths = if o.gt_lengths {
                    // Diagnostic: the true lengths, scaled to the supposed depth.
                    let scale = o.params.supposed_depth_m / truth[0][0].z;
                    skeleton::bone_lengths(&truth[0]).map(|l| l * scale)
                } else {
                    pipeline::bone_lengths(&props, spine)
                };
                let mut lifter =
                    Lifter::new(camera, lengths, o.params.clone()).map_err(|e| e.to_string())?;
                let d0 = truth[0][0].z;
                if o.gt_init {
                    // Diagnostic: start from the true first pose at the supposed scale.
                    let scale = o.params.supposed_depth_m / d0;
                    lifter.seed(Some(skeleton::Pose3 {
                        positions_m: truth[0].map(|p| nalgebra::Point3::from(p.coords * scale)),
                    }));
                }
                let t = std::time::Instant::now();
                let out: Vec<_> = inputs
                    .iter()
                    .map(|f| lifter.lift(f))
                    .collect::<Result<_, _>>()
                    .map_err(|e| e.to_string())?;
                lift_seconds += t.elapsed().as_secs_f64();
                lifted_frames += out.len();
                if std::env::var_os("G2OPOSE_DEBUG").is_some() && cam.id == cameras[0].id {
                    for k in [0usize, 1, 50, 150] {
                        if let (Some(f), Some(t)) = (out.get(k), truth.get(k)) {
                            let scale = t[0].z / o.params.supposed_depth_m;
                            let p = f.pose.unwrap();
                            let rel = |j: Joint| {
                                (p.positions_m[j.index()] - p.positions_m[0]) * scale * 1000.0
                            };
                            let trel = |j: Joint| (t[j.index()] - t[0]) * 1000.0;
                            eprintln!(
                                "{} frame {k}: waist z {:.2}; LKnee {:.0?} truth {:.0?}; LAnkle {:.0?} truth {:.0?}; legs cost {:.2e} it {}",
                                entry.action,
                                p.positions_m[0].z,
                                rel(Joint::LeftKnee).as_slice(),
                                trel(Joint::LeftKnee).as_slice(),
                                rel(Joint::LeftAnkle).as_slice(),
                                trel(Joint::LeftAnkle).as_slice(),
                                f.diagnostics.legs.cost,
                                f.diagnostics.legs.iterations
                            );
                        }
                    }
                }
                let acc = per_action.entry(entry.action.clone()).or_default();
                for (f, t) in out.iter().zip(&truth) {
                    let Some(pose) = f.pose else { continue };
                    let e = mpjpe_eq37(&pose.positions_m, t, o.params.supposed_depth_m, t[0].z)
                        * 1000.0;
                    acc.2 += e;
                    acc.3 += 1;
                    acc.4 += pa_mpjpe(&pose.positions_m, t) * 1000.0;
                    if (t[0].z - d0).abs() < o.params.depth_threshold_m {
                        acc.0 += e;
                        acc.1 += 1;
                        let scale = t[0].z / o.params.supposed_depth_m;
                        for j in 1..15 {
                            let d =
                                (pose.positions_m[j] - pose.positions_m[0]) * scale - (t[j] - t[0]);
                            per_joint[j] += d.norm() * 1000.0;
                        }
                        per_joint_n += 1;
                    }
                }
            }
        }
    }
    println!(
        "| action | MPJPE Eq. 37, kept frames (mm) | kept / all frames | MPJPE all frames | PA-MPJPE |"
    );
    println!("|---|---|---|---|---|");
    let (mut s, mut n, mut sa, mut na, mut pa) = (0.0, 0, 0.0, 0, 0.0);
    for (action, (e, k, ea, ka, p)) in &per_action {
        println!(
            "| {action} | {:.1} | {k} / {ka} | {:.1} | {:.1} |",
            e / (*k).max(1) as f64,
            ea / (*ka).max(1) as f64,
            p / (*ka).max(1) as f64
        );
        (s, n, sa, na, pa) = (s + e, n + k, sa + ea, na + ka, pa + p);
    }
    println!(
        "| average (frame-weighted) | {:.1} | {n} / {na} | {:.1} | {:.1} |",
        s / n.max(1) as f64,
        sa / na.max(1) as f64,
        pa / na.max(1) as f64
    );
    let joints: Vec<String> = Joint::ALL[1..]
        .iter()
        .map(|j| format!("{} {:.0}", j.name(), per_joint[j.index()] / per_joint_n.max(1) as f64))
        .collect();
    println!("per joint (mm, kept frames): {}", joints.join(", "));
    println!(
        "lifted {lifted_frames} frames in {lift_seconds:.2} s of lifting ({:.0} frames/s, one thread); {:.1} s in all",
        lifted_frames as f64 / lift_seconds.max(1e-9),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
