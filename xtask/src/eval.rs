//! `cargo xtask eval`: the pipeline on Human3.6M, Eq. 37 MPJPE per action.
//!
//! A first cut of issue 6: ground-truth 2D (the 3D projected through the real
//! camera, with or without distortion), seeded pixel noise, or the real Stacked
//! Hourglass detections (undistorted, then lifted through the pinhole camera);
//! every camera; the paper's protocol for Eq. 37 (frames whose root depth stays
//! within `T` of the first frame) and all frames; PA-MPJPE; per-joint errors.

use std::collections::BTreeMap;
use std::path::PathBuf;

use constraints::Correction as pipeline_correction;
use eval::h36m::Dataset;
use eval::metrics::{bone_length_error, mpjpe_eq37, pa_mpjpe, proportion_error, true_orientation};
use nalgebra::Point3;
use pipeline::{Lifter, Params};
use skeleton::{HeadPoint, Joint, Keypoint, Layout, Pose2};

/// Per action: (MPJPE sum, kept frames, MPJPE sum over all frames, all frames,
/// PA-MPJPE sum), millimetres.
type ActionSums = (f64, usize, f64, usize, f64);

/// The 2D input of the evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Input {
    /// The 3D projected through the real camera, with its distortion.
    Gt,
    /// The 3D projected without distortion.
    GtPinhole,
    /// The real Stacked Hourglass detections, undistorted before lifting.
    Sh,
    /// `Gt` plus seeded Gaussian noise of this standard deviation, pixels.
    Noise(f64),
}

struct Options {
    data: PathBuf,
    subjects: Option<Vec<String>>,
    actions: Vec<String>,
    input: Input,
    quick: bool,
    gt_lengths: bool,
    gt_init: bool,
    print_lengths: bool,
    report: Option<PathBuf>,
    params: Params,
}

const PAPER_ACTIONS: [&str; 6] =
    ["Directions", "Discussion", "Eating", "Posing", "Sitting", "SittingDown"];

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options {
        data: PathBuf::new(),
        subjects: None,
        actions: PAPER_ACTIONS.iter().map(|s| s.to_string()).collect(),
        input: Input::Gt,
        quick: false,
        gt_lengths: false,
        gt_init: false,
        print_lengths: false,
        report: None,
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
                "gt" => o.input = Input::Gt,
                "gt-pinhole" => o.input = Input::GtPinhole,
                "sh" => o.input = Input::Sh,
                v if v.starts_with("noise:") => {
                    let sigma: f64 = v[6..]
                        .parse()
                        .map_err(|_| format!("--input {v}: SIGMA must be a number of pixels"))?;
                    if !(sigma.is_finite() && sigma >= 0.0) {
                        return Err(format!(
                            "--input {v}: SIGMA must be a non-negative number of pixels"
                        ));
                    }
                    o.input = Input::Noise(sigma);
                }
                other => {
                    return Err(format!(
                        "--input {other}: expected gt, gt-pinhole, sh or noise:SIGMA"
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
            "--print-lengths" => o.print_lengths = true,
            "--report" => o.report = Some(PathBuf::from(value()?)),
            other => return Err(format!("unknown option {other}")),
        }
    }
    if o.data.as_os_str().is_empty() {
        return Err("--data DIR is required".into());
    }
    Ok(o)
}

/// The model's 15 joints of one frame in the camera frame, millimetres: the 17
/// world joints through the extrinsics, mapped by `Layout::H36m17`.
fn model_in_camera_mm(
    frame_mm: &[Point3<f64>; 17],
    cam: &eval::h36m::SubjectCamera,
    head: HeadPoint,
) -> [Point3<f64>; 15] {
    let cam_mm: Vec<Point3<f64>> =
        frame_mm.iter().map(|p| cam.camera_from_world_mm.transform_point(p)).collect();
    Layout::H36m17.to_points3(&cam_mm, head).unwrap_or([Point3::origin(); 15])
}

/// The ground-truth 2D pose of one frame: its model joints through `camera`.
fn project_frame(
    frame_mm: &[Point3<f64>; 17],
    cam: &eval::h36m::SubjectCamera,
    camera: &camera::Camera,
    head: HeadPoint,
) -> Pose2 {
    pipeline::observe(camera, &model_in_camera_mm(frame_mm, cam, head))
}

/// The lifting camera and the 2D frames of one sequence and camera for the
/// chosen input; `None` when the input is missing (a detection file not listed).
fn inputs_2d(
    data: &Dataset,
    input: Input,
    entry: &eval::h36m::SequenceEntry,
    seq: &eval::h36m::Sequence,
    frames: usize,
    cam: &eval::h36m::SubjectCamera,
    head: HeadPoint,
) -> Result<Option<(camera::Camera, Vec<Pose2>)>, String> {
    let project_all = |camera: &camera::Camera| -> Vec<Pose2> {
        seq.frames_mm[..frames].iter().map(|f| project_frame(f, cam, camera, head)).collect()
    };
    Ok(Some(match input {
        Input::Gt => (cam.camera, project_all(&cam.camera)),
        Input::GtPinhole => {
            let pinhole = cam.camera.without_distortion();
            (pinhole, project_all(&pinhole))
        }
        Input::Noise(sigma) => {
            // Seeded per sequence and camera, so a run is reproducible.
            let seed =
                entry.file.bytes().chain(cam.id.bytes()).fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
                    (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
                });
            let mut rng = graphopt::testing::Rng::new(seed);
            let mut frames2d = project_all(&cam.camera);
            for f in &mut frames2d {
                for k in f.joints.iter_mut().flatten() {
                    let px = k.pixel()
                        + nalgebra::Vector2::new(sigma * rng.normal(), sigma * rng.normal());
                    *k = Keypoint::new(px, 1.0).unwrap_or(*k);
                }
            }
            (cam.camera, frames2d)
        }
        Input::Sh => {
            let Some(det) = data.detection_entry(entry, &cam.id) else { return Ok(None) };
            let det = data.load_detections(det).map_err(|e| e.to_string())?;
            let pinhole = cam.camera.without_distortion();
            let mut out = Vec::with_capacity(frames);
            for row in det.frames_px.iter().take(frames) {
                let raw: Vec<skeleton::RawKeypoint> = row
                    .iter()
                    .map(|p| match cam.camera.undistort_pixel(p) {
                        Ok(u) => skeleton::RawKeypoint { x: u.x, y: u.y, confidence: 1.0 },
                        Err(_) => skeleton::RawKeypoint { x: 0.0, y: 0.0, confidence: 0.0 },
                    })
                    .collect();
                out.push(
                    Layout::StackedHourglass16
                        .to_pose2(&raw, head)
                        .map_err(|e| format!("{}: {e}", det.entry.file))?,
                );
            }
            (pinhole, out)
        }
    }))
}

pub(crate) fn run(args: &[String]) -> Result<(), String> {
    let o = parse(args)?;
    let data = Dataset::open(&o.data).map_err(|e| e.to_string())?;
    let subjects = o.subjects.clone().unwrap_or_else(|| data.subjects());
    // The detector's Head is the head top; compare it with the mocap head top.
    let head = if o.input == Input::Sh { HeadPoint::Top } else { HeadPoint::Face };
    let mut per_action: BTreeMap<String, ActionSums> = BTreeMap::new();
    let start = std::time::Instant::now();
    let mut lifted_frames = 0usize;
    let mut per_joint = [0.0f64; 15];
    let mut per_joint_n = 0usize;
    // Eq. 30 per subject, Eq. 31 per subject, Eqs. 32-35 per action (correct, scored).
    let mut proportion_errors: Vec<(String, f64)> = Vec::new();
    let mut length_errors: Vec<(String, f64)> = Vec::new();
    let mut orientation: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    // Eq. 36 per correction (left leg, right leg, neck, left arm, right arm):
    // (successes, corrections).
    let mut corrections = [(0usize, 0usize); 5];
    // Every lifting job, kept to time them again on all cores.
    let mut jobs: Vec<(camera::Camera, [f64; 14], Vec<Pose2>)> = Vec::new();
    let mut lift_seconds = 0.0;
    for subject in &subjects {
        let cameras = data.cameras(subject).map_err(|e| e.to_string())?;
        // Each sequence is read and its 2D inputs made once, for Step 1 and
        // then for lifting. Step 1 as the paper runs it: proportions from every
        // action and view of the subject, on the same kind of input.
        let mut loaded = Vec::new();
        for entry in
            data.sequences.iter().filter(|s| &s.subject == subject && o.actions.contains(&s.action))
        {
            let seq = data.load_sequence(entry).map_err(|e| e.to_string())?;
            let frames = if o.quick { seq.frames_mm.len().min(200) } else { seq.frames_mm.len() };
            let mut views = Vec::new();
            for cam in &cameras {
                if let Some((camera, v)) =
                    inputs_2d(&data, o.input, entry, &seq, frames, cam, head)?
                {
                    views.push((cam, camera, v));
                }
            }
            loaded.push((entry, seq, frames, views));
        }
        let actions_2d: Vec<Vec<&[Pose2]>> = loaded
            .iter()
            .map(|(_, _, _, views)| views.iter().map(|(_, _, v)| v.as_slice()).collect())
            .collect();
        let props =
            pipeline::recover_proportions(&actions_2d, &o.params).map_err(|e| e.to_string())?;
        let mut true_props = None;
        let mut length_error = (0.0, 0usize);
        for (entry, seq, frames, views) in loaded {
            for (cam, camera, inputs) in views {
                // Truth in the camera frame, metres, in the model's 15 joints.
                let truth: Vec<[Point3<f64>; 15]> = seq.frames_mm[..frames]
                    .iter()
                    .map(|f| {
                        model_in_camera_mm(f, cam, head).map(|p| Point3::from(p.coords / 1000.0))
                    })
                    .collect();
                if true_props.is_none() {
                    let gt = skeleton::bone_lengths(&truth[0]);
                    true_props = skeleton::proportions(&gt).ok();
                }
                // Eq. 31: lengths from the first 10 frames of each view of
                // Directions and Discussion, against the truth in millimetres.
                if (entry.action == "Directions" || entry.action == "Discussion")
                    && inputs.len() >= 10
                    && let Ok(spine10) = pipeline::spine_length_at_depth(
                        &inputs[..10],
                        &camera,
                        o.params.supposed_depth_m,
                        None,
                    )
                {
                    let est: Vec<f64> = pipeline::bone_lengths(&props, spine10)
                        .iter()
                        .map(|l| l * 1000.0)
                        .collect();
                    let gt: Vec<f64> =
                        skeleton::bone_lengths(&truth[0]).iter().map(|l| l * 1000.0).collect();
                    length_error.0 +=
                        bone_length_error(&est, &gt, o.params.supposed_depth_m, truth[0][0].z);
                    length_error.1 += 1;
                }
                // The spine at the supposed depth from this view's frames (Eq. 5).
                let spine = pipeline::spine_length_at_depth(
                    &inputs,
                    &camera,
                    o.params.supposed_depth_m,
                    o.params.spine_quantile,
                )
                .map_err(|e| e.to_string())?;
                if o.print_lengths {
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
                for (f, t) in out.iter().zip(&truth) {
                    let Some(pose) = f.pose else { continue };
                    let c = &f.diagnostics.corrections;
                    let scale = t[0].z / o.params.supposed_depth_m;
                    let root = pose.positions_m[0];
                    let error = |j: Joint, p: &Point3<f64>| {
                        ((p - root) * scale - (t[j.index()] - t[0])).norm()
                    };
                    for (k, corr) in [c.left_leg, c.right_leg, c.neck, c.left_arm, c.right_arm]
                        .iter()
                        .enumerate()
                    {
                        if let pipeline_correction::Corrected { previous, .. } = corr {
                            let old: f64 =
                                previous.iter().flatten().map(|(j, p)| error(*j, p)).sum();
                            let new: f64 =
                                c.moved[k].iter().flatten().map(|(j, p)| error(*j, p)).sum();
                            corrections[k].1 += 1;
                            corrections[k].0 += usize::from(new < old);
                        }
                    }
                }
                jobs.push((camera, *lifter.lengths(), inputs));
                let o_acc = orientation.entry(entry.action.clone()).or_default();
                for (f, t) in out.iter().zip(&truth) {
                    let (fx, scored) = true_orientation(t);
                    if scored && f.diagnostics.solved {
                        o_acc.1 += 1;
                        o_acc.0 += usize::from(fx * f.diagnostics.orientation > 0.0);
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
        if let Some(t) = true_props {
            proportion_errors.push((subject.clone(), proportion_error(&props, &t)));
        }
        if length_error.1 > 0 {
            length_errors.push((subject.clone(), length_error.0 / length_error.1 as f64));
        }
    }
    // The same jobs on all cores (rayon), lifting alone.
    let t = std::time::Instant::now();
    {
        use rayon::prelude::*;
        let params = &o.params;
        let lifted: usize = jobs
            .par_iter()
            .map(|(camera, lengths, inputs)| {
                Lifter::new(*camera, *lengths, params.clone())
                    .map(|mut l| inputs.iter().filter(|f| l.lift(f).is_ok()).count())
                    .unwrap_or(0)
            })
            .sum();
        debug_assert_eq!(lifted, lifted_frames);
    }
    let all_threads_seconds = t.elapsed().as_secs_f64();
    println!(
        "| action | MPJPE Eq. 37, kept frames (mm) | kept / all frames | MPJPE all frames | PA-MPJPE | orientation accuracy (Eq. 34) |"
    );
    println!("|---|---|---|---|---|---|");
    let (mut s, mut n, mut sa, mut na, mut pa) = (0.0, 0, 0.0, 0, 0.0);
    for (action, (e, k, ea, ka, p)) in &per_action {
        let (oc, on) = orientation.get(action).copied().unwrap_or((0, 0));
        println!(
            "| {action} | {:.1} | {k} / {ka} | {:.1} | {:.1} | {:.3} |",
            e / (*k).max(1) as f64,
            ea / (*ka).max(1) as f64,
            p / (*ka).max(1) as f64,
            oc as f64 / on.max(1) as f64
        );
        (s, n, sa, na, pa) = (s + e, n + k, sa + ea, na + ka, pa + p);
    }
    let (oc, on) = orientation.values().fold((0, 0), |(a, b), (c, d)| (a + c, b + d));
    println!(
        "| average (frame-weighted) | {:.1} | {n} / {na} | {:.1} | {:.1} | {:.3} |",
        s / n.max(1) as f64,
        sa / na.max(1) as f64,
        pa / na.max(1) as f64,
        oc as f64 / on.max(1) as f64
    );
    let joints: Vec<String> = Joint::ALL[1..]
        .iter()
        .map(|j| format!("{} {:.0}", j.name(), per_joint[j.index()] / per_joint_n.max(1) as f64))
        .collect();
    println!("per joint (mm, kept frames): {}", joints.join(", "));
    let list = |v: &[(String, f64)], digits: usize| {
        v.iter().map(|(s, e)| format!("{s} {e:.digits$}")).collect::<Vec<_>>().join(", ")
    };
    println!("bone proportion error (Eq. 30, spine = 1): {}", list(&proportion_errors, 3));
    println!(
        "bone length error (Eq. 31, first 10 frames of each view of Directions and Discussion, mm): {}",
        list(&length_errors, 1)
    );
    println!(
        "lifted {lifted_frames} frames in {lift_seconds:.2} s of lifting ({:.0} frames/s, one thread); {:.1} s in all",
        lifted_frames as f64 / lift_seconds.max(1e-9),
        start.elapsed().as_secs_f64()
    );
    let names = ["left_leg", "right_leg", "neck", "left_arm", "right_arm"];
    let rates: Vec<f64> =
        corrections.iter().map(|(ok, n)| *ok as f64 / (*n).max(1) as f64).collect();
    let counts: Vec<String> =
        names.iter().zip(&corrections).map(|(name, (ok, n))| format!("{name} {ok}/{n}")).collect();
    println!("correction success (Eq. 36): {}", counts.join(", "));
    println!(
        "{:.0} frames/s on all cores ({} threads)",
        lifted_frames as f64 / all_threads_seconds.max(1e-9),
        rayon::current_num_threads()
    );
    if let Some(path) = &o.report {
        let per = |f: &dyn Fn(&ActionSums) -> f64| -> serde_json::Value {
            per_action
                .iter()
                .map(|(a, v)| (a.clone(), serde_json::json!(f(v))))
                .collect::<serde_json::Map<_, _>>()
                .into()
        };
        let weighted = |num: f64, den: usize| num / den.max(1) as f64;
        let (e_sum, k_sum, ea_sum, ka_sum, pa_sum) =
            per_action.values().fold((0.0, 0, 0.0, 0, 0.0), |(a, b, c, d, e), v| {
                (a + v.0, b + v.1, c + v.2, d + v.3, e + v.4)
            });
        let mean =
            |v: &[(String, f64)]| v.iter().map(|(_, e)| e).sum::<f64>() / v.len().max(1) as f64;
        let by_subject = |v: &[(String, f64)]| -> serde_json::Value {
            v.iter()
                .map(|(s, e)| (s.clone(), serde_json::json!(e)))
                .collect::<serde_json::Map<_, _>>()
                .into()
        };
        let orientation_per: serde_json::Map<_, _> = orientation
            .iter()
            .map(|(a, (c, n))| (a.clone(), serde_json::json!(*c as f64 / (*n).max(1) as f64)))
            .collect();
        let (oc, on) = orientation.values().fold((0, 0), |(a, b), (c, d)| (a + c, b + d));
        let mapping: serde_json::Map<_, _> = [Joint::Neck, Joint::Head, Joint::Waist]
            .iter()
            .map(|j| {
                let layout =
                    if o.input == Input::Sh { Layout::StackedHourglass16 } else { Layout::H36m17 };
                (j.name().to_string(), serde_json::json!(layout.describe(*j, head)))
            })
            .collect();
        let report = serde_json::json!({
            "input": format!("{:?}", o.input),
            "subjects": subjects,
            "frames_total": lifted_frames,
            "frames_evaluated": k_sum,
            "mpjpe_mm": { "per_action": per(&|v| v.0 / v.1.max(1) as f64), "average": weighted(e_sum, k_sum) },
            "mpjpe_all_frames_mm": { "per_action": per(&|v| v.2 / v.3.max(1) as f64), "average": weighted(ea_sum, ka_sum) },
            "pa_mpjpe_mm": { "per_action": per(&|v| v.4 / v.3.max(1) as f64), "average": weighted(pa_sum, ka_sum) },
            "proportion_error": { "per_subject": by_subject(&proportion_errors), "average": mean(&proportion_errors) },
            "bone_length_error_mm": { "per_subject": by_subject(&length_errors), "average": mean(&length_errors) },
            "orientation_accuracy": { "per_action": orientation_per, "average": oc as f64 / on.max(1) as f64 },
            "correction_success": {
                "left_leg": rates[0], "right_leg": rates[1], "neck": rates[2], "left_arm": rates[3], "right_arm": rates[4],
                "average": rates.iter().sum::<f64>() / rates.len() as f64,
                "corrections": names.iter().zip(&corrections).map(|(n, (_, c))| (n.to_string(), serde_json::json!(c))).collect::<serde_json::Map<_, _>>(),
            },
            "fps_single_thread": lifted_frames as f64 / lift_seconds.max(1e-9),
            "fps_all_threads": lifted_frames as f64 / all_threads_seconds.max(1e-9),
            "joint_mapping": mapping,
            "params": o.params.to_ron().unwrap_or_default(),
        });
        let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, text).map_err(|e| format!("{}: {e}", tmp.display()))?;
        std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))?;
        println!("report written to {}", path.display());
    }
    Ok(())
}

/// The keys an evaluation report must have (issue 6), as JSON pointers.
const REPORT_KEYS: [&str; 15] = [
    "/input",
    "/subjects",
    "/frames_total",
    "/frames_evaluated",
    "/mpjpe_mm/average",
    "/mpjpe_all_frames_mm/average",
    "/pa_mpjpe_mm/average",
    "/proportion_error/average",
    "/bone_length_error_mm/average",
    "/orientation_accuracy/average",
    "/correction_success/average",
    "/correction_success/left_leg",
    "/fps_single_thread",
    "/fps_all_threads",
    "/joint_mapping",
];

/// `cargo xtask check-report FILE`: fails if a key is missing or any number in
/// the report is not finite.
pub(crate) fn check_report(args: &[String]) -> Result<(), String> {
    let path = args.first().ok_or("usage: cargo xtask check-report REPORT.json")?;
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{path}: {e}"))?;
    for key in REPORT_KEYS {
        if v.pointer(key).is_none() {
            return Err(format!("{path}: missing {key}"));
        }
    }
    for key in
        ["/mpjpe_mm/per_action", "/pa_mpjpe_mm/per_action", "/orientation_accuracy/per_action"]
    {
        if v.pointer(key).and_then(|x| x.as_object()).is_none_or(|o| o.is_empty()) {
            return Err(format!("{path}: {key} is empty"));
        }
    }
    fn numbers(v: &serde_json::Value, at: &str, out: &mut Vec<(String, f64)>) {
        match v {
            serde_json::Value::Number(n) => {
                out.push((at.to_string(), n.as_f64().unwrap_or(f64::NAN)))
            }
            serde_json::Value::Null => out.push((at.to_string(), f64::NAN)),
            serde_json::Value::Object(m) => {
                m.iter().for_each(|(k, x)| numbers(x, &format!("{at}/{k}"), out))
            }
            serde_json::Value::Array(a) => {
                a.iter().enumerate().for_each(|(i, x)| numbers(x, &format!("{at}/{i}"), out))
            }
            _ => {}
        }
    }
    let mut all = Vec::new();
    numbers(&v, "", &mut all);
    if let Some((at, x)) = all.iter().find(|(_, x)| !x.is_finite()) {
        return Err(format!("{path}: {at} is {x}, not a finite number"));
    }
    println!("{path}: every key present, {} numbers, all finite", all.len());
    Ok(())
}
