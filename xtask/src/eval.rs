//! `cargo xtask eval`: the paper's tables and figures on Human3.6M.
//!
//! 2D inputs: ground truth (the 3D projected through the real camera, with or
//! without distortion), seeded pixel noise, or the real Stacked Hourglass
//! detections (undistorted, then lifted through the pinhole camera); every
//! camera. Measured: Eq. 37 MPJPE on the paper's kept frames (root depth within
//! `T` of the first frame) and on all frames, PA-MPJPE, per-joint errors, Eqs.
//! 30, 31, 32-35 and 36, speed on one thread and on all cores; with flags the
//! ablation of Figure 16 (`--ablation`), the depth-range sensitivity of Figure
//! 17 (`--depth-range`, a re-scoring of the same lifted frames) and the
//! initial-depth sensitivity of Figure 18 (`--initial-depth`, a re-lifting per
//! `d_s`). The report (`--report OUT.json`) is JSON, Markdown and SVG plots:
//! `report.rs`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use constraints::Correction as pipeline_correction;
use eval::h36m::Dataset;
use eval::metrics::{bone_length_error, mpjpe_eq37, pa_mpjpe, proportion_error, true_orientation};
use nalgebra::Point3;
use pipeline::{Lifter, Params};
use skeleton::{HeadPoint, Joint, Keypoint, Layout, Pose2};

/// The 2D input of the evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Input {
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
    /// `--oracle-branches` (every joint) or `--oracle-only JOINTS`: the joints
    /// whose depth branch the oracle chooses by the truth; `None`: no oracle.
    oracle_branches: Option<[bool; 15]>,
    /// `--oracle-depth`: each frame's Waist held at its true depth, at the
    /// scale of the recovered bones (a diagnostic of the depth track).
    oracle_depth: bool,
    oracle_floor: Option<f64>,
    per_clip: bool,
    /// Fixed-lag smoothing instead of whole-clip smoothing, the lag in seconds.
    lag: Option<f64>,
    print_lengths: bool,
    report: Option<PathBuf>,
    params: Params,
    ablation: bool,
    depth_range: bool,
    initial_depth: bool,
    /// `--prior`: `Some(true)` gives each subject the others' mean true
    /// proportions as `Params::proportion_prior`, `Some(false)` none; `None`:
    /// the default, on for motion-capture 2D outside `--mode paper`.
    prior: Option<bool>,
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
        oracle_branches: None,
        oracle_depth: false,
        oracle_floor: None,
        per_clip: false,
        lag: None,
        print_lengths: false,
        report: None,
        params: Params::default(),
        ablation: false,
        depth_range: false,
        initial_depth: false,
        prior: None,
    };
    let mut it = args.iter();
    // `--mode` and `--params` both set every parameter; the later would
    // silently undo the earlier.
    let mut parameters_from: Option<&str> = None;
    while let Some(a) = it.next() {
        if matches!(a.as_str(), "--mode" | "--params") {
            if let Some(first) = parameters_from.filter(|f| *f != a.as_str()) {
                return Err(format!(
                    "{a} and {first} both set every parameter: give one (for a mode with a \
                     change, write the mode's values and the change into the --params file)"
                ));
            }
            parameters_from = Some(a.as_str());
        }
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
            "--mode" => match value()?.as_str() {
                "paper" => o.params = Params::paper(),
                "streaming" => o.params = Params::streaming(),
                "default" | "clip" => o.params = Params::default(),
                other => {
                    return Err(format!("--mode {other}: expected paper, streaming or clip"));
                }
            },
            "--params" => {
                let path = value()?;
                let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
                o.params = Params::from_ron(&text).map_err(|e| format!("{path}: {e}"))?;
            }
            "--prior" => match value()?.as_str() {
                "others" => o.prior = Some(true),
                "off" => o.prior = Some(false),
                other => return Err(format!("--prior {other}: expected others or off")),
            },
            "--quick" => o.quick = true,
            "--per-clip" => o.per_clip = true,
            "--lag" => {
                let lag: f64 = value()?.parse().map_err(|_| "--lag SECONDS")?;
                if !(lag.is_finite() && lag >= 0.0) {
                    return Err("--lag SECONDS must be a non-negative number".into());
                }
                o.lag = Some(lag);
            }
            "--gt-lengths" => o.gt_lengths = true,
            "--gt-init" => o.gt_init = true,
            "--oracle-branches" => o.oracle_branches = Some([true; 15]),
            "--oracle-only" => {
                let mut only = [false; 15];
                for name in value()?.split(',') {
                    let j = Joint::ALL.into_iter().find(|j| j.name() == name).ok_or(format!(
                        "--oracle-only: {name} is not a joint (e.g. Neck,LeftElbow,RightWrist)"
                    ))?;
                    only[j.index()] = true;
                }
                o.oracle_branches = Some(only);
            }
            "--oracle-depth" => o.oracle_depth = true,
            "--oracle-floor" => {
                o.oracle_floor = Some(value()?.parse().map_err(|_| "--oracle-floor DEGREES")?)
            }
            "--print-lengths" => o.print_lengths = true,
            "--report" => o.report = Some(PathBuf::from(value()?)),
            "--ablation" => o.ablation = true,
            "--depth-range" => o.depth_range = true,
            "--initial-depth" => o.initial_depth = true,
            "--all-figures" => (o.ablation, o.depth_range, o.initial_depth) = (true, true, true),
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

/// One sequence seen by one camera: the lifting camera, the 2D input and the
/// truth (model joints, camera frame, metres).
struct View {
    action: String,
    camera: camera::Camera,
    /// The 2D as the input gives it.
    raw: Vec<Pose2>,
    /// `raw` smoothed by `pipeline::scene::prepare_keypoints` with the run's
    /// parameters, where its jitter asked for it.
    smoothed: Option<Vec<Pose2>>,
    /// `raw`'s keypoint noise (`pipeline::scene::keypoint_noise_px`), for the
    /// refit (`Params::refit_anchor`).
    noise_px: Option<f64>,
    truth: Vec<[Point3<f64>; 15]>,
    /// The world's up (H36M world z) in the camera frame, for the scene diagnostics.
    up: nalgebra::Vector3<f64>,
    /// The floor (world z = 0) in the camera frame: `up . X = floor_m`, metres.
    floor_m: f64,
    /// Frames per second of the sequence.
    fps: f64,
}

impl View {
    /// The 2D that `params` lift: smoothed where the run's parameters smoothed
    /// it, unless `params` switch keypoint smoothing off (an ablation step).
    fn inputs(&self, params: &Params) -> &[Pose2] {
        match &self.smoothed {
            Some(s) if params.keypoint_smoothing_s > 0.0 => s,
            _ => &self.raw,
        }
    }
}

/// A subject's views, grouped by sequence for Step 1.
struct SubjectData {
    name: String,
    /// The mean true proportions of every other subject of the dataset.
    prior: Option<[f64; 14]>,
    views: Vec<View>,
    /// Per sequence, the indices of its views.
    sequences: Vec<Vec<usize>>,
}

/// Every subject's true bone proportions (spine 1), from the first frame of its
/// first sequence: Human3.6M's skeleton keeps its lengths, so one frame gives
/// them. Subjects without a readable sequence are left out.
fn true_proportions(data: &Dataset, head: HeadPoint) -> Result<Vec<(String, [f64; 14])>, String> {
    let mut out = Vec::new();
    for subject in data.subjects() {
        let (Some(entry), Some(cam)) = (
            data.sequences.iter().find(|e| e.subject == subject),
            data.cameras(&subject).map_err(|e| e.to_string())?.into_iter().next(),
        ) else {
            continue;
        };
        let seq = data.load_sequence(entry).map_err(|e| e.to_string())?;
        let Some(first) = seq.frames_mm.first() else { continue };
        let joints = model_in_camera_mm(first, &cam, head);
        if let Ok(p) = skeleton::proportions(&skeleton::bone_lengths(&joints)) {
            out.push((subject, p));
        }
    }
    Ok(out)
}

/// The bone-by-bone mean of some proportions; `None` for none.
fn mean_proportions<'a>(all: impl Iterator<Item = &'a [f64; 14]>) -> Option<[f64; 14]> {
    let all: Vec<&[f64; 14]> = all.collect();
    (!all.is_empty())
        .then(|| std::array::from_fn(|i| all.iter().map(|p| p[i]).sum::<f64>() / all.len() as f64))
}

/// Reads every selected sequence and makes its 2D inputs, once.
fn load(
    data: &Dataset,
    o: &Options,
    subjects: &[String],
    head: HeadPoint,
) -> Result<Vec<SubjectData>, String> {
    let truth = true_proportions(data, head)?;
    let mut out = Vec::new();
    for subject in subjects {
        let cameras = data.cameras(subject).map_err(|e| e.to_string())?;
        let prior = mean_proportions(truth.iter().filter(|(n, _)| n != subject).map(|(_, p)| p));
        let mut s =
            SubjectData { name: subject.clone(), prior, views: Vec::new(), sequences: Vec::new() };
        for entry in
            data.sequences.iter().filter(|e| &e.subject == subject && o.actions.contains(&e.action))
        {
            let seq = data.load_sequence(entry).map_err(|e| e.to_string())?;
            let frames =
                if o.quick { seq.frames_mm.len().min(QUICK_FRAMES) } else { seq.frames_mm.len() };
            let mut indices = Vec::new();
            for cam in &cameras {
                let Some((camera, inputs)) =
                    inputs_2d(data, o.input, entry, &seq, frames, cam, head)?
                else {
                    continue;
                };
                let mut smoothed = inputs.clone();
                let kp = pipeline::scene::prepare_keypoints(&mut smoothed, entry.fps, &o.params);
                let smoothed = kp.sigma_s.is_some().then_some(smoothed);
                let truth = seq.frames_mm[..frames]
                    .iter()
                    .map(|f| {
                        model_in_camera_mm(f, cam, head).map(|p| Point3::from(p.coords / 1000.0))
                    })
                    .collect();
                let origin = cam.camera_from_world_mm.transform_point(&Point3::origin());
                let up = (cam.camera_from_world_mm.transform_point(&Point3::new(0.0, 0.0, 1000.0))
                    - origin)
                    .normalize();
                let floor_m = up.dot(&origin.coords) / 1000.0;
                indices.push(s.views.len());
                s.views.push(View {
                    action: entry.action.clone(),
                    camera,
                    noise_px: pipeline::scene::keypoint_noise_px(&inputs),
                    raw: inputs,
                    smoothed,
                    truth,
                    up,
                    floor_m,
                    fps: entry.fps,
                });
            }
            s.sequences.push(indices);
        }
        out.push(s);
    }
    Ok(out)
}

/// Per action sums, millimetres.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ActionSums {
    pub(crate) kept_sum: f64,
    pub(crate) kept: usize,
    pub(crate) all_sum: f64,
    pub(crate) all: usize,
    pub(crate) pa_sum: f64,
}

impl ActionSums {
    /// Eq. 37 MPJPE over the kept frames, mm.
    pub(crate) fn kept_mm(&self) -> f64 {
        self.kept_sum / self.kept.max(1) as f64
    }

    /// Eq. 37 MPJPE over all frames, mm.
    pub(crate) fn all_mm(&self) -> f64 {
        self.all_sum / self.all.max(1) as f64
    }

    /// PA-MPJPE over all frames, mm.
    pub(crate) fn pa_mm(&self) -> f64 {
        self.pa_sum / self.all.max(1) as f64
    }
}

/// Everything one evaluation pass measures.
#[derive(Debug, Default)]
pub(crate) struct Scores {
    pub(crate) per_action: BTreeMap<String, ActionSums>,
    pub(crate) per_joint: [f64; 15],
    pub(crate) per_joint_n: usize,
    /// Per action, (correct, scored) of Eqs. 32-35.
    pub(crate) orientation: BTreeMap<String, (usize, usize)>,
    /// Eq. 36 per correction (left leg, right leg, neck, left arm, right arm):
    /// (successes, corrections).
    pub(crate) corrections: [(usize, usize); 5],
    pub(crate) proportion_errors: Vec<(String, f64)>,
    pub(crate) length_errors: Vec<(String, f64)>,
    /// Per frame with a pose: (action, |true root depth - first frame's|, m;
    /// Eq. 37 error, mm), for the depth-range sensitivity.
    pub(crate) frames: Vec<(u16, f32, f32)>,
    pub(crate) actions: Vec<String>,
    pub(crate) lifted_frames: usize,
    pub(crate) lift_seconds: f64,
    /// Step 1's bone lengths of each view, in load order: what `lift_view`
    /// starts from, so that the all-cores pass repeats the timed one's work
    /// (the thighs' reach included).
    pub(crate) lengths: Vec<[f64; 14]>,
    pub(crate) reinitialized: usize,
    pub(crate) gaps: usize,
    pub(crate) out_of_regime: usize,
    /// Frames flagged by the lifter's guards (docs/reliability.md).
    pub(crate) jumps: usize,
    pub(crate) retried: usize,
    pub(crate) swapped_arms: usize,
    pub(crate) swapped_legs: usize,
    pub(crate) failed: usize,
    /// RMS reprojection error of every solved frame, pixels.
    pub(crate) reprojection_px: Vec<f32>,
    /// Per bone (indexed by its child joint), (frames whose depth side is
    /// wrong, frames where the side matters): see [`wrong_sides`].
    pub(crate) wrong_side: [(usize, usize); 15],
    /// Per subject, the Eq. 37 sums over the kept frames (sum mm, frames).
    pub(crate) per_subject: BTreeMap<String, (f64, usize)>,
    /// Per joint, the summed signed and absolute depth (camera z) error, mm.
    pub(crate) depth_bias: [f64; 15],
    pub(crate) depth_abs: [f64; 15],
    /// Frames whose largest bone deviates from the lifter's length by more than
    /// 1 %, and the largest relative deviation seen.
    pub(crate) bone_off: (usize, f64),
    /// Per view with a floor: the metric scale from the true camera height
    /// over the true scale, less 1, with the floor's normal (a) the truth's,
    /// (b) from the true pitch without roll, (c) from [`pipeline::scene::torso_up`];
    /// then (c)'s pitch error, degrees.
    pub(crate) floor_scale: Vec<[f64; 4]>,
    /// Seconds spent in whole-clip smoothing (`clip_smoothing_s`) and the refit
    /// after it (`refit_anchor`).
    pub(crate) smooth_seconds: f64,
    /// LM iterations summed over the solved frames: legs, upper body.
    pub(crate) iterations: [usize; 2],
    /// LM steps rejected, summed over the solved frames: legs, upper body.
    pub(crate) rejected: [usize; 2],
    /// Head corrections made (`corrections.head_front`).
    pub(crate) head_flips: usize,
    /// How a whole clip's two passes made its frames (`both_directions`,
    /// `blend_cost_ratio`): frames whose legs, and whose upper body, came from
    /// the backward pass, and frames that are the mean of the two.
    pub(crate) backward_legs: usize,
    pub(crate) backward_upper: usize,
    pub(crate) blended: usize,
    /// Eq. 37 over the kept frames with each frame scaled by its own lifted
    /// Waist depth (`d_gt / z`) instead of the supposed depth: (sum mm, frames).
    pub(crate) own_depth: (f64, usize),
}

/// The `qs` quantiles of `values` at the nearest rank, `round((n - 1) q)`;
/// 0 for no values.
fn nearest_rank(mut values: Vec<f64>, qs: &[f64]) -> Vec<f64> {
    values.sort_by(f64::total_cmp);
    qs.iter()
        .map(|q| {
            values
                .get(((values.len().max(1) - 1) as f64 * q).round() as usize)
                .copied()
                .unwrap_or(0.0)
        })
        .collect()
}

impl Scores {
    /// For each column of [`Scores::floor_scale`], its 10th, 50th and 90th
    /// percentiles over the views and the median of its absolute value; the
    /// scale errors in percent, the pitch error in degrees. `None` without a
    /// view with a floor.
    pub(crate) fn floor_scale_percentiles(&self) -> Option<[[f64; 4]; 4]> {
        if self.floor_scale.is_empty() {
            return None;
        }
        Some(std::array::from_fn(|i| {
            let unit = if i < 3 { 100.0 } else { 1.0 };
            let v: Vec<f64> = self.floor_scale.iter().map(|e| unit * e[i]).collect();
            let abs = nearest_rank(v.iter().map(|x| x.abs()).collect(), &[0.5]);
            let q = nearest_rank(v, &[0.1, 0.5, 0.9]);
            [q[0], q[1], q[2], abs[0]]
        }))
    }

    /// Eq. 37 over the kept frames, each frame scaled by its own lifted Waist
    /// depth, mm.
    pub(crate) fn own_depth_average(&self) -> f64 {
        self.own_depth.0 / self.own_depth.1.max(1) as f64
    }

    pub(crate) fn kept_average(&self) -> f64 {
        let (s, n) =
            self.per_action.values().fold((0.0, 0), |(s, n), a| (s + a.kept_sum, n + a.kept));
        s / n.max(1) as f64
    }

    /// Mean LM iterations per solved frame: legs, upper body.
    pub(crate) fn iterations_per_frame(&self) -> [f64; 2] {
        self.per_solved_frame(self.iterations)
    }

    /// Mean LM steps rejected per solved frame: legs, upper body.
    pub(crate) fn rejected_per_frame(&self) -> [f64; 2] {
        self.per_solved_frame(self.rejected)
    }

    /// `counts` summed over the solved frames, per solved frame.
    fn per_solved_frame(&self, counts: [usize; 2]) -> [f64; 2] {
        let solved = self.reprojection_px.len().max(1) as f64;
        counts.map(|i| i as f64 / solved)
    }

    /// Per joint, the mean signed and mean absolute depth error over the kept
    /// frames, mm.
    pub(crate) fn depth_errors(&self) -> [(f64, f64); 15] {
        let n = self.per_joint_n.max(1) as f64;
        std::array::from_fn(|j| (self.depth_bias[j] / n, self.depth_abs[j] / n))
    }

    /// Per subject, Eq. 37 MPJPE over the kept frames, mm.
    pub(crate) fn per_subject_kept(&self) -> Vec<(String, f64)> {
        self.per_subject.iter().map(|(k, (s, n))| (k.clone(), s / (*n).max(1) as f64)).collect()
    }

    pub(crate) fn kept_frames(&self) -> usize {
        self.per_action.values().map(|a| a.kept).sum()
    }

    pub(crate) fn per_action_kept(&self) -> Vec<(String, f64)> {
        self.per_action.iter().map(|(a, v)| (a.clone(), v.kept_mm())).collect()
    }

    /// Eq. 37 MPJPE over the frames whose true root depth stays within `t`
    /// metres of the first frame: (average, per action, frames).
    pub(crate) fn within(&self, t: f64) -> Within {
        let mut sums = vec![(0.0f64, 0usize); self.actions.len()];
        for &(a, d, e) in &self.frames {
            if f64::from(d) < t {
                sums[usize::from(a)].0 += f64::from(e);
                sums[usize::from(a)].1 += 1;
            }
        }
        let (s, n) = sums.iter().fold((0.0, 0), |(s, n), x| (s + x.0, n + x.1));
        let per = self
            .actions
            .iter()
            .zip(&sums)
            .map(|(a, (s, n))| (a.clone(), if *n > 0 { s / *n as f64 } else { f64::NAN }))
            .collect();
        (s / n.max(1) as f64, per, n)
    }

    pub(crate) fn orientation_average(&self) -> f64 {
        let (c, n) = self.orientation.values().fold((0, 0), |(a, b), (c, d)| (a + c, b + d));
        c as f64 / n.max(1) as f64
    }

    /// Quantiles of the per-frame RMS reprojection error, pixels.
    pub(crate) fn reprojection_quantiles(&self, qs: &[f64]) -> Vec<f64> {
        nearest_rank(self.reprojection_px.iter().map(|x| f64::from(*x)).collect(), qs)
    }

    /// Per bone (by child joint), the share of frames whose depth side is wrong.
    pub(crate) fn wrong_side_rates(&self) -> [f64; 15] {
        self.wrong_side.map(|(w, n)| w as f64 / n.max(1) as f64)
    }

    pub(crate) fn correction_rates(&self) -> [f64; 5] {
        self.corrections.map(|(ok, n)| ok as f64 / n.max(1) as f64)
    }
}

/// MPJPE within a depth range: (average, per action, frames).
pub(crate) type Within = (f64, Vec<(String, f64)>, usize);

/// How a pass lifts.
#[derive(Clone, Copy, PartialEq)]
enum Pass {
    /// One view after another on this thread, timed (Table 7).
    Timed,
    /// Views in parallel, untimed (ablation and sensitivity passes).
    Parallel,
}

/// Lifts one view with bone lengths `lengths` and returns its frames, the
/// seconds it took and the lengths it was lifted with: those of the clip's
/// legs' reach (`pipeline::reach_legs`, timed with the lift) unless a
/// diagnostic gives the start or the depth.
fn lift_view(
    view: &View,
    lengths: [f64; 14],
    params: &Params,
    gt_init: bool,
    oracle_depth: bool,
) -> Result<(Vec<pipeline::Frame>, f64, [f64; 14]), String> {
    let t = std::time::Instant::now();
    if !gt_init && !oracle_depth {
        let inputs = view.inputs(params);
        let lengths = pipeline::reach_legs(&view.camera, &lengths, params, inputs, view.fps)
            .map_err(|e| e.to_string())?;
        let out = pipeline::lift_clip(&view.camera, &lengths, params, inputs, view.fps, &|| {});
        return Ok((out.map_err(|e| e.to_string())?, t.elapsed().as_secs_f64(), lengths));
    }
    if oracle_depth {
        let inputs = view.inputs(params);
        // Diagnostic: the true depth of each frame's Waist, at the scale at
        // which the recovered spine is the true first frame's.
        let k = lengths[0] / (view.truth[0][1] - view.truth[0][0]).norm();
        let depths: Vec<f64> = view.truth.iter().map(|t| k * t[0].z).collect();
        let out =
            pipeline::lift_clip_at(&view.camera, &lengths, params, inputs, Some(&depths), &|| {});
        return Ok((out.map_err(|e| e.to_string())?, t.elapsed().as_secs_f64(), lengths));
    }
    // Diagnostic: one forward pass from the true first pose at the supposed scale.
    let mut lifter =
        Lifter::new(view.camera, lengths, params.clone()).map_err(|e| e.to_string())?;
    let scale = params.supposed_depth_m / view.truth[0][0].z;
    lifter.seed(Some(skeleton::Pose3 {
        positions_m: view.truth[0].map(|p| Point3::from(p.coords * scale)),
    }));
    let out = view
        .inputs(params)
        .iter()
        .map(|f| lifter.lift(f))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    Ok((out, t.elapsed().as_secs_f64(), lengths))
}

/// One evaluation of `params` over every loaded view.
fn evaluate(
    loaded: &[SubjectData],
    params: &Params,
    o: &Options,
    pass: Pass,
    bar: &indicatif::ProgressBar,
) -> Result<Scores, String> {
    use rayon::prelude::*;
    let mut sc = Scores::default();
    for s in loaded {
        // A prior in `params` stands for "the other subjects' mean" (`--prior`).
        let params =
            &Params { proportion_prior: params.proportion_prior.and(s.prior), ..params.clone() };
        let actions_2d: Vec<Vec<&[Pose2]>> = s
            .sequences
            .iter()
            .map(|idx| idx.iter().map(|&i| s.views[i].inputs(params)).collect())
            .collect();
        let props =
            pipeline::recover_proportions(&actions_2d, params).map_err(|e| e.to_string())?;
        if let Some(v) = s.views.first()
            && let Ok(t) = skeleton::proportions(&skeleton::bone_lengths(&v.truth[0]))
        {
            if o.print_lengths && pass == Pass::Timed {
                let t: Vec<String> = t.iter().map(|x| format!("{x:.3}")).collect();
                eprintln!("{}: true proportions: {}", s.name, t.join(" "));
            }
            sc.proportion_errors.push((s.name.clone(), proportion_error(&props, &t)));
        }
        // Eq. 31: lengths from the first 10 frames of each view of Directions
        // and Discussion, against the truth in millimetres.
        let mut length_error = (0.0, 0usize);
        for v in s.views.iter().filter(|v| v.action == "Directions" || v.action == "Discussion") {
            if v.inputs(params).len() < 10 {
                continue;
            }
            if let Ok(spine10) = pipeline::spine_length_at_depth(
                &v.inputs(params)[..10],
                &v.camera,
                params.supposed_depth_m,
                None,
            ) {
                let est: Vec<f64> =
                    pipeline::bone_lengths(&props, spine10).iter().map(|l| l * 1000.0).collect();
                let gt: Vec<f64> =
                    skeleton::bone_lengths(&v.truth[0]).iter().map(|l| l * 1000.0).collect();
                length_error.0 +=
                    bone_length_error(&est, &gt, params.supposed_depth_m, v.truth[0][0].z);
                length_error.1 += 1;
            }
        }
        if length_error.1 > 0 {
            sc.length_errors.push((s.name.clone(), length_error.0 / length_error.1 as f64));
        }
        // Bone lengths per view: the spine at the supposed depth from the
        // view's own frames (Eq. 5).
        let lengths: Vec<[f64; 14]> = s
            .views
            .iter()
            .map(|v| {
                let scale = params.supposed_depth_m / v.truth[0][0].z;
                if o.gt_lengths {
                    // Diagnostic: the true lengths, scaled to the supposed depth.
                    return Ok(skeleton::bone_lengths(&v.truth[0]).map(|l| l * scale));
                }
                // Per clip, as the command line does: Step 1 from this view
                // alone, and for a stream (`Params::causal`) from its warm-up.
                let own = match (o.per_clip, params.causal) {
                    (true, true) => pipeline::scene::warm_up_of(v.inputs(params)),
                    _ => v.inputs(params),
                };
                let props = if o.per_clip {
                    pipeline::recover_proportions(&[[own]], params).map_err(|e| e.to_string())?
                } else {
                    props
                };
                let spine = pipeline::spine_length_at_depth(
                    own,
                    &v.camera,
                    params.supposed_depth_m,
                    params.spine_quantile,
                )
                .map_err(|e| e.to_string())?;
                let est = pipeline::bone_lengths(&props, spine);
                if o.print_lengths && pass == Pass::Timed {
                    let gt = skeleton::bone_lengths(&v.truth[0]).map(|l| l * scale);
                    let ratios: Vec<String> =
                        (0..14).map(|i| format!("{:.2}", est[i] / gt[i])).collect();
                    eprintln!(
                        "{} {}: recovered / true length per bone: {}",
                        s.name,
                        v.action,
                        ratios.join(" ")
                    );
                }
                Ok(est)
            })
            .collect::<Result<_, String>>()?;
        let job = |(v, l): (&View, &[f64; 14])| {
            let r = lift_view(v, *l, params, o.gt_init, o.oracle_depth);
            bar.inc(1);
            r
        };
        let lifted: Vec<(Vec<pipeline::Frame>, f64, [f64; 14])> = match pass {
            Pass::Timed => s.views.iter().zip(&lengths).map(job).collect::<Result<_, _>>()?,
            Pass::Parallel => {
                s.views.par_iter().zip(&lengths).map(job).collect::<Result<_, _>>()?
            }
        };
        sc.lengths.extend_from_slice(&lengths);
        for (view, (out, seconds, lengths)) in s.views.iter().zip(&lifted) {
            sc.lift_seconds += seconds;
            let mut out = finish_view(&mut sc, view, out, lengths, params, o);
            let mut lengths = *lengths;
            if params.tracks_depth() || o.oracle_depth {
                first_at_supposed_depth(&mut out, &mut lengths, params.supposed_depth_m);
            }
            sc.floor_scale.extend(floor_scale(view, &out, &lengths, params));
            score_view(&mut sc, &s.name, view, &out, &lengths, params, o.oracle_branches.as_ref());
        }
    }
    Ok(sc)
}

/// What follows the lifter for one view: the whole-clip smoothing (or, with
/// `--lag`, the fixed-lag one, and for a stream, `Params::causal`, the refit
/// of each frame after it; off when `clip_smoothing_s` is 0, and for a
/// stream without `--lag`), the refit
/// after a whole clip's smoothing (`Params::refit_anchor`), then the
/// `--oracle-floor` diagnostic. The smoothing and the refit are timed into `sc`.
fn finish_view(
    sc: &mut Scores,
    view: &View,
    out: &[pipeline::Frame],
    lengths: &[f64; 14],
    params: &Params,
    o: &Options,
) -> Vec<pipeline::Frame> {
    let mut frames = out.to_vec();
    // The ankles above the floor, as `g2opose lift` without `--camera-pitch`
    // places it: under the whole clip, or in a stream under the frames so far.
    if let Some(pitch) = params.floor_ankles_pitch_deg {
        let up = pipeline::scene::mounting_up(pitch, 0.0);
        if params.causal {
            let mut floor = pipeline::scene::FloorFollower::new(up, lengths[0]);
            for (f, k) in frames.iter_mut().zip(view.inputs(params)) {
                floor.push(f, k);
            }
        } else {
            pipeline::scene::floor_ankles(&mut frames, view.inputs(params), up, lengths[0]);
        }
    }
    // A stream (`Params::causal`) is smoothed only when written late.
    if params.clip_smoothing_s > 0.0 && (o.lag.is_some() || !params.causal) {
        let t = std::time::Instant::now();
        match o.lag {
            // Streaming with a fixed lag: each frame smoothed with at most
            // `lag` seconds after it.
            Some(lag) => {
                let lag = (lag * view.fps).round() as usize;
                let mut s = pipeline::scene::FixedLag::new(
                    view.fps,
                    params.clip_smoothing_s,
                    lag,
                    *lengths,
                );
                let mut v: Vec<pipeline::Frame> =
                    frames.iter().filter_map(|f| s.push(*f)).collect();
                v.extend(s.finish());
                // A stream refits each frame as it leaves the smoothing, with
                // the keypoint noise of its warm-up's raw 2D.
                if params.causal {
                    let inputs = view.inputs(params);
                    let warm_up = pipeline::scene::warm_up_of(&view.raw);
                    let noise = pipeline::scene::keypoint_noise_px(warm_up);
                    pipeline::refit::refit_clip(
                        &mut v,
                        inputs,
                        &view.camera,
                        lengths,
                        params,
                        noise,
                    );
                }
                frames = v;
            }
            // The whole clip, then the refit after its smoothing
            // (Params::refit_anchor).
            None => {
                pipeline::scene::smooth_clip(
                    &mut frames,
                    view.fps,
                    params.clip_smoothing_s,
                    params.clip_smoothing_outliers,
                    lengths,
                );
                pipeline::refit::refit_clip(
                    &mut frames,
                    view.inputs(params),
                    &view.camera,
                    lengths,
                    params,
                    view.noise_px,
                );
            }
        }
        sc.smooth_seconds += t.elapsed().as_secs_f64();
    }
    match o.oracle_floor {
        Some(pitch_error) => oracle_floor(view, &frames, params, pitch_error),
        None => frames,
    }
}

/// Scales a clip about the camera centre, and its bone lengths with it, so
/// that its first lifted Waist lies at `d_s`. Eq. 37 scales a lifted pose by
/// `d_gt / d_s`: it supposes the lift's first frame at the supposed depth, as
/// a lifter that holds the Waist there has it. A clip whose Waist follows the
/// person's depth (`Params::depth_window_s`) is at the scale of its bone
/// lengths instead; this puts it in the units Eq. 37 supposes. Every
/// projection is unchanged.
fn first_at_supposed_depth(out: &mut [pipeline::Frame], lengths: &mut [f64; 14], d_s: f64) {
    let Some(z0) = out.iter().find_map(|f| f.pose.map(|p| p.positions_m[0].z)) else { return };
    let k = d_s / z0;
    for p in out.iter_mut().filter_map(|f| f.pose.as_mut()) {
        for q in &mut p.positions_m {
            *q = Point3::from(q.coords * k);
        }
    }
    for l in lengths {
        *l *= k;
    }
}

/// Diagnostic (`--oracle-branches`): every joint, parent first, moved to
/// whichever of the two points on its camera ray at its lifted bone length
/// from its (possibly moved) parent is closer to the truth, after Eq. 37's
/// alignment. The error left is what the rays and lengths allow with every
/// depth branch chosen right. A joint not in `only` (`--oracle-only`) keeps
/// its lifted side: of the two points, the one whose offset from the moved
/// parent is nearer its lifted offset.
fn oracle_branches(
    pose: &skeleton::Pose3,
    t: &[Point3<f64>; 15],
    d_s: f64,
    only: &[bool; 15],
) -> skeleton::Pose3 {
    use camera::{Intersections, Ray};
    let scale = t[0].z / d_s;
    let mut out = *pose;
    for j in &Joint::ALL[1..] {
        let Some(parent) = j.parent() else { continue };
        let length = (pose.get(*j) - pose.get(parent)).norm();
        let Some(ray) = Ray::through(&pose.get(*j)) else { continue };
        let base = out.get(parent);
        let root = out.positions_m[0];
        let error = |p: &Point3<f64>| ((p - root) * scale - (t[j.index()] - t[0])).norm();
        let lifted = pose.get(*j) - pose.get(parent);
        let keep = |p: &Point3<f64>| ((p - base) - lifted).norm();
        let best = match ray.sphere_intersections(&base, length) {
            Intersections::Two(a, b) => {
                let (a, b) = (ray.at(a), ray.at(b));
                let cost: &dyn Fn(&Point3<f64>) -> f64 =
                    if only[j.index()] { &error } else { &keep };
                if cost(&a) <= cost(&b) { a } else { b }
            }
            Intersections::One(a) => ray.at(a),
            Intersections::None => pose.get(*j),
        };
        out.positions_m[j.index()] = best;
    }
    out
}

/// The metric scale that a known camera height gives a lifted view, against
/// the true scale ([`Scores::floor_scale`]). The true scale is the median over
/// the frames of the true Waist depth over the lifted one.
fn floor_scale(
    view: &View,
    out: &[pipeline::Frame],
    lengths: &[f64; 14],
    params: &Params,
) -> Option<[f64; 4]> {
    use pipeline::scene::{Floor, floor_under_clip, mounting_up, torso_up};
    let inputs = view.inputs(params);
    let mut ratios: Vec<f64> = out
        .iter()
        .zip(&view.truth)
        .filter_map(|(f, t)| f.pose.map(|p| t[0].z / p.positions_m[0].z))
        .filter(|k| k.is_finite())
        .collect();
    ratios.sort_by(f64::total_cmp);
    let k_true = *ratios.get(ratios.len() / 2)?;
    let height_m = -view.floor_m;
    let error = |up: nalgebra::Unit<nalgebra::Vector3<f64>>| {
        floor_under_clip(out, inputs, up, lengths[0])
            .map(|f| height_m / f.camera_height() / k_true - 1.0)
    };
    let truth = Floor { up: nalgebra::Unit::new_normalize(view.up), offset: view.floor_m };
    let estimated = torso_up(out.iter().filter_map(|f| f.pose.as_ref()))?;
    let pitch_error = Floor { up: estimated, offset: 0.0 }.pitch_deg() - truth.pitch_deg();
    Some([
        error(truth.up)?,
        error(mounting_up(truth.pitch_deg(), 0.0))?,
        error(estimated)?,
        pitch_error,
    ])
}

/// Diagnostic (`--oracle-floor PITCH_ERROR_DEG`): each frame's legs re-chosen
/// by `pipeline::scene::choose_legs` against the true floor, moved to the
/// lifted root's true height and tilted by the given pitch error.
fn oracle_floor(
    view: &View,
    out: &[pipeline::Frame],
    params: &Params,
    pitch_error_deg: f64,
) -> Vec<pipeline::Frame> {
    let tilt = nalgebra::Rotation3::from_axis_angle(
        &nalgebra::Vector3::x_axis(),
        pitch_error_deg.to_radians(),
    );
    let up = nalgebra::Unit::new_normalize(tilt * view.up);
    out.iter()
        .zip(&view.truth)
        .map(|(f, t)| {
            let mut f = *f;
            if let Some(pose) = &mut f.pose {
                let k = t[0].z / params.supposed_depth_m;
                let root_height = (view.up.dot(&t[0].coords) - view.floor_m) / k;
                let floor = pipeline::scene::Floor {
                    up,
                    offset: up.dot(&pose.positions_m[0].coords) - root_height,
                };
                pipeline::scene::choose_legs(pose, &floor, &pipeline::scene::LegChoice::default());
            }
            f
        })
        .collect()
}

/// A bone's depth side counts only where its true child lies farther than this
/// from its parent along the child's camera ray, metres: nearer, the two sides
/// are close and the choice hardly matters (issue 14's diagnostic).
const SIDE_MATTERS_M: f64 = 0.05;

/// Adds to `counts`, per bone (by child joint), whether the lifted pose puts
/// the child on the wrong side of its parent along the child's camera ray,
/// counting only bones whose true along-ray extent exceeds [`SIDE_MATTERS_M`].
fn wrong_sides(pose: &skeleton::Pose3, t: &[Point3<f64>; 15], counts: &mut [(usize, usize); 15]) {
    for j in &Joint::ALL[1..] {
        let Some(parent) = j.parent() else { continue };
        let ray = t[j.index()].coords.normalize();
        let truth = (t[j.index()] - t[parent.index()]).dot(&ray);
        if truth.abs() <= SIDE_MATTERS_M {
            continue;
        }
        let lifted = (pose.get(*j) - pose.get(parent)).dot(&ray);
        counts[j.index()].1 += 1;
        counts[j.index()].0 += usize::from(lifted * truth < 0.0);
    }
}

/// Adds one lifted view of `subject`, lifted with bone lengths `lengths`, to
/// the scores.
fn score_view(
    sc: &mut Scores,
    subject: &str,
    view: &View,
    out: &[pipeline::Frame],
    lengths: &[f64; 14],
    params: &Params,
    oracle: Option<&[bool; 15]>,
) {
    let action = match sc.actions.iter().position(|a| *a == view.action) {
        Some(i) => i,
        None => {
            sc.actions.push(view.action.clone());
            sc.actions.len() - 1
        }
    };
    sc.lifted_frames += out.len();
    let d0 = view.truth[0][0].z;
    let acc = sc.per_action.entry(view.action.clone()).or_default();
    let o_acc = sc.orientation.entry(view.action.clone()).or_default();
    for (f, t) in out.iter().zip(&view.truth) {
        let d = &f.diagnostics;
        sc.reinitialized += usize::from(d.reinitialized);
        sc.gaps += usize::from(d.gap);
        sc.out_of_regime += usize::from(d.solved && !d.in_regime);
        sc.jumps += usize::from(d.jump);
        sc.retried += usize::from(d.retried);
        sc.swapped_arms += usize::from(d.swaps[0]);
        sc.swapped_legs += usize::from(d.swaps[1]);
        sc.failed += usize::from(d.failed);
        sc.head_flips += usize::from(d.corrections.head.changed());
        sc.backward_legs += usize::from(d.backward[0]);
        sc.backward_upper += usize::from(d.backward[1]);
        sc.blended += usize::from(d.blended);
        if d.solved {
            sc.iterations[0] += d.legs.iterations;
            sc.iterations[1] += d.upper.iterations;
            sc.rejected[0] += d.legs.rejected_steps;
            sc.rejected[1] += d.upper.rejected_steps;
        }
        if d.solved && f.pose.is_some() {
            sc.reprojection_px.push(d.reprojection_px as f32);
        }
        let (fx, scored) = true_orientation(t);
        if scored && d.solved {
            o_acc.1 += 1;
            o_acc.0 += usize::from(fx * d.orientation > 0.0);
        }
        let Some(pose) = f.pose else { continue };
        let worst = pose
            .bone_lengths_m()
            .iter()
            .zip(lengths)
            .map(|(a, b)| (a - b).abs() / b)
            .fold(0.0, f64::max);
        sc.bone_off.0 += usize::from(worst > 0.01);
        sc.bone_off.1 = sc.bone_off.1.max(worst);
        let pose = match oracle {
            Some(only) => oracle_branches(&pose, t, params.supposed_depth_m, only),
            None => pose,
        };
        wrong_sides(&pose, t, &mut sc.wrong_side);
        let scale = t[0].z / params.supposed_depth_m;
        let root = pose.positions_m[0];
        let error = |j: Joint, p: &Point3<f64>| ((p - root) * scale - (t[j.index()] - t[0])).norm();
        let c = &d.corrections;
        for (k, corr) in
            [c.left_leg, c.right_leg, c.neck, c.left_arm, c.right_arm].iter().enumerate()
        {
            if let pipeline_correction::Corrected { previous, .. } = corr {
                let old: f64 = previous.iter().flatten().map(|(j, p)| error(*j, p)).sum();
                let new: f64 = c.moved[k].iter().flatten().map(|(j, p)| error(*j, p)).sum();
                sc.corrections[k].1 += 1;
                sc.corrections[k].0 += usize::from(new < old);
            }
        }
        let e = mpjpe_eq37(&pose.positions_m, t, params.supposed_depth_m, t[0].z) * 1000.0;
        acc.all_sum += e;
        acc.all += 1;
        acc.pa_sum += pa_mpjpe(&pose.positions_m, t) * 1000.0;
        let change = (t[0].z - d0).abs();
        sc.frames.push((action as u16, change as f32, e as f32));
        if change < params.depth_threshold_m {
            acc.kept_sum += e;
            acc.kept += 1;
            sc.own_depth.0 += mpjpe_eq37(&pose.positions_m, t, root.z, t[0].z) * 1000.0;
            sc.own_depth.1 += 1;
            let by_subject = sc.per_subject.entry(subject.to_string()).or_default();
            by_subject.0 += e;
            by_subject.1 += 1;
            for j in 1..15 {
                let d = (pose.positions_m[j] - root) * scale - (t[j] - t[0]);
                sc.per_joint[j] += d.norm() * 1000.0;
                sc.depth_bias[j] += d.z * 1000.0;
                sc.depth_abs[j] += d.z.abs() * 1000.0;
            }
            sc.per_joint_n += 1;
        }
    }
}

/// The ablation of Figure 16: the loss terms of Eq. 21, then the corrections
/// of Section 3.3, added one by one, then the rules beyond the paper (the Head
/// rule, the ankle rule, the limb bounds); the last step is `base`.
fn ablation_steps(base: &Params) -> Vec<(&'static str, Params)> {
    let mut p = base.without_extensions();
    let paper = p.clone();
    p.terms.bone_length = 0.0;
    p.terms.orientation = 0.0;
    p.terms.shoulder_hip = 0.0;
    p.terms.leg_suppression = 0.0;
    p.terms.arm_suppression = 0.0;
    p.corrections.legs = false;
    p.corrections.neck = false;
    p.corrections.arms = false;
    let mut steps = vec![("E_R", p.clone())];
    p.terms.bone_length = base.terms.bone_length;
    steps.push(("+E_L", p.clone()));
    p.terms.orientation = paper.terms.orientation;
    p.terms.shoulder_hip = base.terms.shoulder_hip;
    steps.push(("+E_O", p.clone()));
    p.terms.leg_suppression = base.terms.leg_suppression;
    steps.push(("+E_leg", p.clone()));
    p.terms.arm_suppression = base.terms.arm_suppression;
    steps.push(("+E_arm", p.clone()));
    p.corrections.legs = base.corrections.legs;
    steps.push(("+R_leg", p.clone()));
    p.corrections.neck = base.corrections.neck;
    p.corrections.arms = base.corrections.arms;
    debug_assert_eq!(p, paper);
    steps.push(("+R_up", p.clone()));
    // Beyond the paper, each taken from `base`: a step only where it changes something.
    let beyond: [(&'static str, TakeFromBase); 29] = [
        ("+head", |p, b| p.corrections.head_front = b.corrections.head_front),
        ("+ankle", |p, b| p.corrections.ankle_deeper = b.corrections.ankle_deeper),
        ("+wrist", |p, b| p.corrections.wrist_front = b.corrections.wrist_front),
        ("+wrist torso", |p, b| p.corrections.wrist_in_torso = b.corrections.wrist_in_torso),
        ("+knee", |p, b| p.terms.knee_deeper = b.terms.knee_deeper),
        ("+elbow", |p, b| p.terms.elbow_deeper = b.terms.elbow_deeper),
        ("+orientation", |p, b| p.terms.orientation = b.terms.orientation),
        ("+bounds", |p, b| p.proportion_bounds = b.proportion_bounds),
        ("+prior", |p, b| p.proportion_prior = b.proportion_prior),
        ("+exact", |p, b| p.exact_bone_lengths = b.exact_bone_lengths),
        ("+smooth", |p, b| p.clip_smoothing_s = b.clip_smoothing_s),
        ("+robust", |p, b| p.clip_smoothing_outliers = b.clip_smoothing_outliers),
        ("+smooth 2D", |p, b| p.keypoint_smoothing_s = b.keypoint_smoothing_s),
        ("+backward", |p, b| p.both_directions = b.both_directions),
        ("+depth", |p, b| {
            p.depth_window_s = b.depth_window_s;
            p.depth_quantile = b.depth_quantile;
            p.depth_smoothing_s = b.depth_smoothing_s;
        }),
        ("+thighs", |p, b| p.thigh_reach_quantile = b.thigh_reach_quantile),
        ("+damping", |p, b| p.solver_warm_damping = b.solver_warm_damping),
        ("+kernel", |p, b| p.terms.reprojection_cauchy_spine = b.terms.reprojection_cauchy_spine),
        ("+lateral", |p, b| p.terms.elbow_lateral = b.terms.elbow_lateral),
        ("+square", |p, b| p.terms.spine_square = b.terms.spine_square),
        ("+refit", |p, b| p.refit_anchor = b.refit_anchor),
        ("+tolerance", |p, b| p.solver_rel_tol = b.solver_rel_tol),
        ("+shins", |p, b| p.shin_reach_quantile = b.shin_reach_quantile),
        ("+shorter", |p, b| p.solver_rejection_curvature = b.solver_rejection_curvature),
        ("+floor", |p, b| p.floor_ankles_pitch_deg = b.floor_ankles_pitch_deg),
        ("+pelvis", |p, b| p.pelvis_reach_quantile = b.pelvis_reach_quantile),
        ("+blend", |p, b| p.blend_cost_ratio = b.blend_cost_ratio),
        // A stream's warm start and first damping: each the same as the step
        // before for a whole clip.
        ("+stream start", |p, b| p.stream_velocity_warm_start = b.stream_velocity_warm_start),
        ("+stream damping", |p, b| p.stream_start_damping = b.stream_start_damping),
    ];
    for (name, add) in beyond {
        let before = p.clone();
        add(&mut p, base);
        if p != before {
            steps.push((name, p.clone()));
        }
    }
    steps
}

/// Sets one of `Params`' fields to the base's value (an ablation step).
type TakeFromBase = fn(&mut Params, &Params);

/// Depth ranges `T` of Figure 17, metres.
const DEPTH_RANGES_M: [f64; 8] = [0.3, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0];
/// Supposed initial depths `d_s` of Figure 18, metres.
const INITIAL_DEPTHS_M: [f64; 7] = [2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0];
/// Frames per sequence with `--quick`.
const QUICK_FRAMES: usize = 200;

pub(crate) fn run(args: &[String]) -> Result<(), String> {
    use std::io::IsTerminal;
    let o = parse(args)?;
    let start = std::time::Instant::now();
    let data = Dataset::open(&o.data).map_err(|e| e.to_string())?;
    let subjects = o.subjects.clone().unwrap_or_else(|| data.subjects());
    // The detector's Head is the head top; compare it with the mocap head top.
    let head = if o.input == Input::Sh { HeadPoint::Top } else { HeadPoint::Face };
    let mut o = o;
    if head == HeadPoint::Top {
        // The Head rule is for a face point (docs/pipeline.md).
        o.params.corrections.head_front = false;
    }
    let loaded = load(&data, &o, &subjects, head)?;
    // The prior stands for each subject's "other subjects' mean": on by
    // default for motion-capture 2D, whose convention the prior shares; off for
    // the detections and the paper's algorithm (docs/pipeline.md).
    let paper_mode = o.params == Params::paper();
    if o.prior.unwrap_or(o.input != Input::Sh && !paper_mode) {
        // Shown in the report's parameters: the mean of the subjects' priors.
        o.params.proportion_prior =
            mean_proportions(loaded.iter().filter_map(|s| s.prior.as_ref()));
        if o.params.proportion_prior.is_none() {
            eprintln!("--prior others: no other subject in {}: no prior", o.data.display());
        }
    } else {
        o.params.proportion_prior = None;
    }
    let views: usize = loaded.iter().map(|s| s.views.len()).sum();
    if views == 0 {
        return Err(format!(
            "{}: no sequence matches the subjects and actions asked for",
            o.data.display()
        ));
    }
    let passes = 2
        + if o.ablation { ablation_steps(&o.params).len() } else { 0 }
        + if o.initial_depth { INITIAL_DEPTHS_M.len() } else { 0 };
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new((passes * views) as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:>16} {bar:40} {pos}/{len} sequence-cameras {elapsed}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message("lifting");
    // One thread, `lift_clip`'s two passes included.
    let main = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| e.to_string())?
        .install(|| evaluate(&loaded, &o.params, &o, Pass::Timed, &bar))?;
    // The same lifting on all cores (rayon), timed alone.
    bar.set_message("all cores");
    let all_threads_seconds = {
        use rayon::prelude::*;
        let jobs: Vec<(&View, &[f64; 14])> =
            loaded.iter().flat_map(|s| &s.views).zip(&main.lengths).collect();
        let t = std::time::Instant::now();
        jobs.par_iter().for_each(|(v, l)| {
            let _ = lift_view(v, **l, &o.params, o.gt_init, o.oracle_depth);
            bar.inc(1);
        });
        t.elapsed().as_secs_f64()
    };
    let ablation = if o.ablation {
        let mut out = Vec::new();
        for (name, p) in ablation_steps(&o.params) {
            bar.set_message(format!("ablation {name}"));
            out.push((name, evaluate(&loaded, &p, &o, Pass::Parallel, &bar)?));
        }
        Some(out)
    } else {
        None
    };
    let initial_depth = if o.initial_depth {
        let mut out = Vec::new();
        for d in INITIAL_DEPTHS_M {
            bar.set_message(format!("d_s = {d} m"));
            let p = Params { supposed_depth_m: d, ..o.params.clone() };
            out.push((d, evaluate(&loaded, &p, &o, Pass::Parallel, &bar)?));
        }
        Some(out)
    } else {
        None
    };
    bar.finish_and_clear();
    let summary = Summary {
        input: o.input,
        subjects: &subjects,
        head,
        main: &main,
        fps_single: main.lifted_frames as f64 / main.lift_seconds.max(1e-9),
        fps_all: main.lifted_frames as f64 / all_threads_seconds.max(1e-9),
        ablation: ablation.as_deref(),
        depth_range: o
            .depth_range
            .then(|| DEPTH_RANGES_M.iter().map(|&t| (t, main.within(t))).collect()),
        initial_depth: initial_depth.as_deref(),
        params: &o.params,
        quick: o.quick,
    };
    print!("{}", crate::report::markdown(&summary, None));
    println!("{:.1} s in all", start.elapsed().as_secs_f64());
    if let Some(path) = &o.report {
        crate::report::write(&summary, path)?;
        println!("report written to {} (and its .md and .svg files)", path.display());
    }
    Ok(())
}

/// What the report shows.
pub(crate) struct Summary<'a> {
    pub(crate) input: Input,
    pub(crate) subjects: &'a [String],
    pub(crate) head: HeadPoint,
    pub(crate) main: &'a Scores,
    pub(crate) fps_single: f64,
    pub(crate) fps_all: f64,
    pub(crate) ablation: Option<&'a [(&'static str, Scores)]>,
    /// Per `T`: (average, per action, frames).
    pub(crate) depth_range: Option<Vec<(f64, Within)>>,
    pub(crate) initial_depth: Option<&'a [(f64, Scores)]>,
    pub(crate) params: &'a Params,
    pub(crate) quick: bool,
}

/// The keys an evaluation report must have (issue 6), as JSON pointers.
const REPORT_KEYS: [&str; 18] = [
    "/input",
    "/passes/blended",
    "/floor_scale_error/true_pitch_no_roll/p50",
    "/subjects",
    "/frames_total",
    "/frames_evaluated",
    "/mpjpe_mm/average",
    "/mpjpe_all_frames_mm/average",
    "/pa_mpjpe_mm/average",
    "/mpjpe_own_depth_mm",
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ablation_starts_from_reprojection_alone_and_ends_at_the_base() {
        let base = Params::default();
        let steps = ablation_steps(&base);
        let names: Vec<&str> = steps.iter().map(|(n, _)| *n).collect();
        assert_eq!(
            names,
            [
                "E_R",
                "+E_L",
                "+E_O",
                "+E_leg",
                "+E_arm",
                "+R_leg",
                "+R_up",
                "+head",
                "+ankle",
                "+wrist",
                "+wrist torso",
                "+knee",
                "+elbow",
                "+orientation",
                "+bounds",
                "+exact",
                "+smooth",
                "+robust",
                "+smooth 2D",
                "+backward",
                "+depth",
                "+thighs",
                "+damping",
                "+kernel",
                "+lateral",
                "+square",
                "+refit",
                "+tolerance",
                "+shins",
                "+shorter",
                "+floor",
                "+pelvis",
                "+blend",
                "+stream start",
                "+stream damping",
            ]
        );
        // The paper's steps end at the paper's mode.
        assert_eq!(steps[6].1, Params::paper());
        let paper_steps = ablation_steps(&Params::paper());
        assert_eq!(paper_steps.len(), 7);
        assert_eq!(paper_steps.last().unwrap().1, Params::paper());
        let first = &steps[0].1;
        assert_eq!(first.terms.reprojection, base.terms.reprojection);
        assert_eq!(
            [
                first.terms.bone_length,
                first.terms.orientation,
                first.terms.leg_suppression,
                first.terms.arm_suppression
            ],
            [0.0; 4]
        );
        assert!(!first.corrections.legs && !first.corrections.neck && !first.corrections.arms);
        assert_eq!(steps.last().unwrap().1, base);
        // Each step changes something.
        for w in steps.windows(2) {
            assert_ne!(w[0].1, w[1].1, "{} -> {}", w[0].0, w[1].0);
        }
    }

    /// Each subject's MPJPE (kept frames, mm) from `cargo xtask eval` with
    /// `extra` arguments, through its JSON report.
    fn per_subject(data: &std::path::Path, extra: &[&str]) -> Vec<(String, f64)> {
        let dir = std::env::temp_dir().join(format!("g2opose-xtask-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // One report per call: tests run in parallel in one process.
        static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let report = dir.join(format!("{n}.json"));
        let mut a = vec!["--data", data.to_str().unwrap(), "--report", report.to_str().unwrap()];
        a.extend_from_slice(extra);
        run(&a.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        let by_subject = v["mpjpe_per_subject_mm"].as_object().unwrap();
        by_subject.iter().map(|(k, e)| (k.clone(), e.as_f64().unwrap())).collect()
    }

    /// On the real data (`None` when ../shared is absent): each subject's
    /// MPJPE on ground truth for `action` with the defaults, and with `change`
    /// (a RON `Params`) instead, paired by subject.
    fn defaults_against(action: &str, change: &str) -> Option<Vec<(String, f64, f64)>> {
        let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/h36m");
        if !data.join("index.json").exists() {
            eprintln!("skipped: {} is absent", data.display());
            return None;
        }
        static FILES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = FILES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let ron =
            std::env::temp_dir().join(format!("g2opose-params-{}-{n}.ron", std::process::id()));
        std::fs::write(&ron, change).unwrap();
        let common = ["--input", "gt", "--actions", action];
        let defaults = per_subject(&data, &common);
        let mut other = common.to_vec();
        other.extend(["--params", ron.to_str().unwrap()]);
        let other = per_subject(&data, &other);
        assert_eq!(defaults.len(), other.len());
        assert!(!defaults.is_empty());
        Some(defaults.into_iter().zip(other).map(|((s, d), (_, o))| (s, d, o)).collect())
    }

    #[test]
    fn the_backward_pass_lowers_the_error_on_real_data() {
        let Some(pairs) = defaults_against("Directions,Eating", "(both_directions: false)") else {
            return;
        };
        // Measured with the reprojection kernel (session 14), both directions
        // against forward only: S1 64.5 / 72.6, S5 50.5 / 51.6, S6 75.0 / 75.6,
        // S7 62.0 / 64.0, S8 61.7 / 61.6 mm; over the six actions every
        // subject gains (docs/results.md). Before the kernel every subject
        // gained on Directions alone; with it, Directions alone is even.
        let mean = |k: fn(&(String, f64, f64)) -> f64| {
            pairs.iter().map(k).sum::<f64>() / pairs.len() as f64
        };
        let (both, forward) = (mean(|p| p.1), mean(|p| p.2));
        assert!(both < forward, "both directions {both:.1} mm, forward only {forward:.1} mm");
        for (s, both, forward) in &pairs {
            assert!(
                *both < forward + 1.0,
                "{s}: both directions {both:.1} mm, forward only {forward:.1} mm"
            );
        }
    }

    #[test]
    fn the_depth_track_lowers_every_subjects_error_on_real_data() {
        // Eating: the person walks to the table, so the clip's Step 1 and the
        // kept frames see them at different depths.
        let Some(pairs) = defaults_against("Eating", "(depth_window_s: 0.0)") else { return };
        for (s, tracked, held) in pairs {
            assert!(tracked < held, "{s}: depth track {tracked:.1} mm, held at d_s {held:.1} mm");
        }
    }

    #[test]
    fn the_branch_oracle_undoes_depth_flips_and_keeps_rays_and_lengths() {
        let truth = pipeline::synthetic::frame(40, 5.0);
        let t = truth.positions_m;
        let mut flipped = truth;
        for j in [Joint::LeftWrist, Joint::RightAnkle, Joint::Head] {
            let parent = j.parent().unwrap();
            flipped.positions_m[j.index()] =
                camera::dual_point(&truth.get(j), &truth.get(parent)).unwrap();
        }
        assert!(mpjpe_eq37(&flipped.positions_m, &t, 5.0, t[0].z) > 0.01);
        let back = oracle_branches(&flipped, &t, 5.0, &[true; 15]);
        for j in Joint::ALL {
            assert!((back.get(j) - truth.get(j)).norm() < 1e-9, "{}", j.name());
        }
        // Already right: nothing moves.
        let same = oracle_branches(&truth, &t, 5.0, &[true; 15]);
        assert!(same.positions_m.iter().zip(&t).all(|(a, b)| (a - b).norm() < 1e-9));
        // Only the wrist: it goes back, the ankle and Head stay flipped.
        let mut only = [false; 15];
        only[Joint::LeftWrist.index()] = true;
        let wrist = oracle_branches(&flipped, &t, 5.0, &only);
        for j in Joint::ALL {
            let expected = if j == Joint::LeftWrist { truth.get(j) } else { flipped.get(j) };
            assert!((wrist.get(j) - expected).norm() < 1e-9, "{}", j.name());
        }
    }

    #[test]
    fn depth_ranges_rescore_the_frames_within_each_range() {
        let sc = Scores {
            actions: vec!["A".into(), "B".into()],
            frames: vec![(0, 0.1, 10.0), (0, 0.4, 30.0), (1, 0.2, 20.0), (1, 1.5, 100.0)],
            ..Scores::default()
        };
        let (avg, per, n) = sc.within(0.3);
        assert_eq!(n, 2);
        assert!((avg - 15.0).abs() < 1e-9);
        assert_eq!(per, vec![("A".to_string(), 10.0), ("B".to_string(), 20.0)]);
        let (avg, _, n) = sc.within(2.0);
        assert_eq!(n, 4);
        assert!((avg - 40.0).abs() < 1e-9);
        // An action without a frame in range has no value, not zero.
        let (_, per, _) = sc.within(0.15);
        assert!(per[1].1.is_nan());
    }

    #[test]
    fn options_parse_the_figure_flags_and_refuse_unknown_ones() {
        let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let o = parse(&args(&["--data", "x", "--all-figures"])).unwrap();
        assert!(o.ablation && o.depth_range && o.initial_depth);
        let o = parse(&args(&["--data", "x", "--depth-range", "--input", "noise:2"])).unwrap();
        assert!(!o.ablation && o.depth_range && o.input == Input::Noise(2.0));
        let o = parse(&args(&["--data", "x", "--per-clip", "--oracle-floor", "2.5"])).unwrap();
        assert!(o.per_clip && o.oracle_floor == Some(2.5));
        assert_eq!(parse(&args(&["--data", "x", "--lag", "0.2"])).unwrap().lag, Some(0.2));
        assert!(parse(&args(&["--data", "x", "--lag", "-1"])).is_err());
        assert!(parse(&args(&["--data", "x", "--oracle-floor", "up"])).is_err());
        assert_eq!(
            parse(&args(&["--data", "x", "--mode", "paper"])).unwrap().params,
            Params::paper()
        );
        assert!(parse(&args(&["--data", "x", "--mode", "scene"])).is_err());
        // Either order of --mode and --params would silently drop one of them.
        let ron = std::env::temp_dir().join(format!("g2opose-parse-{}.ron", std::process::id()));
        std::fs::write(&ron, "()").unwrap();
        let ron = ron.to_str().unwrap();
        assert_eq!(
            parse(&args(&["--data", "x", "--params", ron])).unwrap().params,
            Params::default()
        );
        for pair in [["--mode", "streaming", "--params", ron], ["--params", ron, "--mode", "paper"]]
        {
            let Err(e) = parse(&args(&[&["--data", "x"][..], &pair[..]].concat())) else {
                panic!("{pair:?} accepted");
            };
            assert!(e.contains("both set every parameter"), "{e}");
        }
        std::fs::remove_file(ron).unwrap();
        assert!(parse(&args(&["--data", "x", "--mode", "paper", "--mode", "streaming"])).is_ok());
        assert_eq!(
            parse(&args(&["--data", "x", "--mode", "streaming"])).unwrap().params,
            Params::streaming()
        );
        assert!(parse(&args(&["--data", "x", "--figures"])).is_err());
        assert_eq!(parse(&args(&["--data", "x", "--prior", "off"])).unwrap().prior, Some(false));
        assert_eq!(parse(&args(&["--data", "x", "--prior", "others"])).unwrap().prior, Some(true));
        assert!(parse(&args(&["--data", "x", "--prior", "winter"])).is_err());
        assert!(parse(&args(&["--quick"])).is_err());
        assert!(parse(&args(&["--data", "x", "--input", "noise:-1"])).is_err());
        let only = parse(&args(&["--data", "x", "--oracle-only", "Neck,RightWrist"])).unwrap();
        let only = only.oracle_branches.unwrap();
        assert!(only[Joint::Neck.index()] && only[Joint::RightWrist.index()]);
        assert_eq!(only.iter().filter(|&&b| b).count(), 2);
        assert!(parse(&args(&["--data", "x", "--oracle-only", "Neck,Nose"])).is_err());
        assert_eq!(
            parse(&args(&["--data", "x", "--oracle-branches"])).unwrap().oracle_branches,
            Some([true; 15])
        );
    }
}
