//! Lifting a read input, and the lifted file (`g2opose-lifted-v1`) that
//! `render` reads back.

use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

use camera::Camera;
use nalgebra::Point2;
use pipeline::{
    Diagnostics, Lifter, Params, bone_lengths, lengths_for_height, recover_proportions,
    spine_length_at_depth,
};
use serde::{Deserialize, Serialize};
use skeleton::{HeadPoint, Joint, Keypoint, NUM_BONES, NUM_JOINTS, Pose2, Pose3};

use crate::error::Error;
use formats::camera_file::CameraFile;
use formats::keypoints::Input;

/// The format tag of lifted files.
pub(crate) const LIFTED_FORMAT: &str = "g2opose-lifted-v1";

/// A lifted sequence, as written to `.json` and read by `render`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Lifted {
    /// Always [`LIFTED_FORMAT`].
    pub(crate) format: String,
    /// Where the 2D came from.
    pub(crate) input: InputInfo,
    /// `"m"`.
    pub(crate) units: String,
    /// The axes of `joints_m`.
    pub(crate) coordinate_frame: String,
    /// How the metric scale was set.
    pub(crate) scale: Scale,
    /// The camera the 2D was lifted through (pixels refer to it).
    pub(crate) camera: CameraFile,
    /// Joint names, the order of every per-joint list.
    pub(crate) joints: Vec<String>,
    /// Each joint's parent index (`null` for the Waist, the root).
    pub(crate) parents: Vec<Option<usize>>,
    /// Where each joint was taken from in the input layout.
    pub(crate) joint_sources: Vec<String>,
    /// Bone `k` runs from `parents[k + 1]` to joint `k + 1`; metres, after scaling.
    pub(crate) bone_lengths_m: Vec<f64>,
    /// Frames per second, if the input said.
    pub(crate) fps: Option<f64>,
    /// Lifting speed on this run, frames per second (one thread, no I/O).
    pub(crate) lifting_fps: f64,
    /// The floor under the person, with `--camera-pitch` (absent otherwise, or
    /// where the clip cannot place it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) floor: Option<FloorInfo>,
    /// The frames.
    pub(crate) frames: Vec<LiftedFrame>,
}

/// The floor under the person (`--camera-pitch`), in the camera frame of
/// `joints_m`: the points `X` with `up . X = -camera_height_m`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct FloorInfo {
    /// The floor's unit normal, pointing up, from the given pitch and roll.
    pub(crate) up: [f64; 3],
    /// The camera centre's height above the floor, metres, at the output's
    /// scale: the one given (`--camera-height`, which then set the scale), or
    /// the one the lifted ankles imply.
    pub(crate) camera_height_m: f64,
    /// Where `camera_height_m` came from.
    #[serde(default)]
    pub(crate) camera_height_source: HeightSource,
    /// Degrees the optical axis points below level, as given.
    pub(crate) pitch_deg: f64,
    /// Degrees from the image's up to the floor's up, towards the image's right.
    pub(crate) roll_deg: f64,
}

/// Where a floor's camera height came from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(crate) enum HeightSource {
    /// `--camera-height`: the floor set the scale.
    #[default]
    Given,
    /// The floor under the lifted ankles, at a scale set otherwise (`--height`
    /// or the supposed depth).
    Implied,
}

impl FloorInfo {
    /// The floor `camera_height_m` under a camera pitched and rolled as
    /// `mounting` says (its normal from `pipeline::scene::mounting_up`).
    pub(crate) fn new(mounting: Mounting, camera_height_m: f64, source: HeightSource) -> FloorInfo {
        let up = pipeline::scene::mounting_up(mounting.pitch_deg, mounting.roll_deg);
        FloorInfo {
            up: [up.x, up.y, up.z],
            camera_height_m,
            camera_height_source: source,
            pitch_deg: mounting.pitch_deg,
            roll_deg: mounting.roll_deg,
        }
    }
}

/// How the camera is mounted above the floor (`--camera-pitch`,
/// `--camera-roll`, and `--camera-height` when it is known).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Mounting {
    /// Metres above the floor, if given: it then sets the scale.
    pub(crate) height_m: Option<f64>,
    /// Degrees below level.
    pub(crate) pitch_deg: f64,
    /// Degrees, positive when the floor's up leans towards the image's right.
    pub(crate) roll_deg: f64,
}

/// Where the 2D came from.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct InputInfo {
    /// The path given.
    pub(crate) path: String,
    /// The format read.
    pub(crate) format: String,
    /// The keypoint layout.
    pub(crate) layout: String,
}

/// How the metric scale was set: 2D alone fixes a pose only up to scale.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct Scale {
    /// `"supposed_depth"` (the Waist is placed about `value` metres from the
    /// camera, the paper's `d_s`) or `"height"` (bone lengths of a person
    /// `value` metres tall).
    pub(crate) kind: String,
    /// Metres.
    pub(crate) value: f64,
}

/// One lifted frame.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct LiftedFrame {
    /// Frame number in the input, from 0.
    pub(crate) index: usize,
    /// The input's name for the frame (file name, image id), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) name: Option<String>,
    /// Too few joints: no pose.
    pub(crate) gap: bool,
    /// The 15 joints, metres in the camera frame; `null` for a gap.
    pub(crate) joints_m: Option<Vec<[f64; 3]>>,
    /// The input keypoints, pixels and confidence; `null` where not detected.
    pub(crate) keypoints_px: Vec<Option<[f64; 3]>>,
    /// With several calibrated views: the joints in the world frame, metres,
    /// at the scale the views' triangulated Waist gives (docs/cli.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) joints_world_m: Option<Vec<[f64; 3]>>,
    /// What the lifter did.
    pub(crate) diagnostics: FrameDiagnostics,
}

/// The lifter's diagnostics of a frame (pipeline::Diagnostics, flattened).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct FrameDiagnostics {
    /// Solved (false for gaps and frames skipped by `interval`).
    pub(crate) solved: bool,
    /// Initialized afresh rather than warm-started.
    pub(crate) reinitialized: bool,
    /// Depth change since the first frame under the threshold `T`.
    pub(crate) in_regime: bool,
    /// Estimated depth change since the first frame, metres.
    pub(crate) depth_change_m: f64,
    /// Orientation score of Eq. 11 (positive: facing the camera).
    pub(crate) orientation: f64,
    /// Corrections made: any of `left_leg right_leg neck left_arm right_arm`
    /// (the paper's), `head left_ankle right_ankle left_wrist right_wrist`
    /// (docs/pipeline.md).
    pub(crate) corrections: Vec<String>,
    /// Final costs of the leg and upper-body solves.
    pub(crate) cost: [f64; 2],
    /// LM iterations of the two solves.
    pub(crate) iterations: [usize; 2],
    /// Whether the legs and the upper body came from the backward pass of a
    /// whole clip (`both_directions`); absent in files written before it.
    #[serde(default)]
    pub(crate) backward: [bool; 2],
    /// Whether the pose is the mean of the clip's two passes, whose solves fit
    /// the frame about equally well (`blend_cost_ratio`); absent in files
    /// written before it.
    #[serde(default)]
    pub(crate) blended: bool,
}

impl LiftedFrame {
    /// The output frame of a lifted one: its input keypoints (`raw`, as read,
    /// before undistortion) and its joints scaled by `scale` about the camera.
    pub(crate) fn new(
        index: usize,
        name: Option<String>,
        lifted: &pipeline::Frame,
        raw: &Pose2,
        scale: f64,
    ) -> Self {
        Self {
            index,
            name,
            gap: lifted.diagnostics.gap,
            joints_m: lifted
                .pose
                .map(|p| p.positions_m.iter().map(|q| (q.coords * scale).into()).collect()),
            keypoints_px: raw
                .joints
                .iter()
                .map(|k| k.map(|k| [k.pixel().x, k.pixel().y, k.confidence()]))
                .collect(),
            joints_world_m: None,
            diagnostics: FrameDiagnostics::of(&lifted.diagnostics),
        }
    }
}

impl FrameDiagnostics {
    fn of(d: &Diagnostics) -> Self {
        let c = &d.corrections;
        let corrections = [
            ("left_leg", c.left_leg),
            ("right_leg", c.right_leg),
            ("neck", c.neck),
            ("left_arm", c.left_arm),
            ("right_arm", c.right_arm),
        ]
        .iter()
        .filter(|(_, c)| c.changed())
        .map(|(n, _)| (*n).to_string())
        .chain(c.head.changed().then(|| "head".to_string()))
        .chain(
            [
                (["left_ankle", "right_ankle"], c.ankles),
                (["left_wrist", "right_wrist"], c.wrists),
                (["left_wrist_torso", "right_wrist_torso"], c.wrists_in_torso),
                (["left_ankle_floor", "right_ankle_floor"], c.floor_ankles),
            ]
            .into_iter()
            .flat_map(|(names, moved)| names.into_iter().zip(moved))
            .filter(|(_, moved)| *moved)
            .map(|(n, _)| n.to_string()),
        )
        .collect();
        Self {
            solved: d.solved,
            reinitialized: d.reinitialized,
            in_regime: d.in_regime,
            depth_change_m: d.depth_change_m,
            orientation: d.orientation,
            corrections,
            cost: [d.legs.cost, d.upper.cost],
            iterations: [d.legs.iterations, d.upper.iterations],
            backward: d.backward,
            blended: d.blended,
        }
    }
}

impl LiftedFrame {
    /// The lifted pose, if any.
    pub(crate) fn pose(&self) -> Option<Pose3> {
        let j = self.joints_m.as_ref().filter(|j| j.len() == NUM_JOINTS)?;
        Some(Pose3 { positions_m: std::array::from_fn(|i| j[i].into()) })
    }

    /// The input keypoints as a 2D pose.
    pub(crate) fn pose2(&self) -> Pose2 {
        let mut p = Pose2::default();
        for (slot, k) in p.joints.iter_mut().zip(&self.keypoints_px) {
            *slot = k.and_then(|[u, v, c]| Keypoint::new(Point2::new(u, v), c));
        }
        p
    }
}

/// The frame rate whole-clip smoothing assumes when the input gives none.
pub(crate) const ASSUMED_FPS: f64 = 30.0;

/// Below this many frames with a person, Step 1 is not run and the default
/// proportions are used: the max-over-frames estimate of Eq. 1 needs the limbs
/// seen in several orientations, and a second of video is the least that has
/// them (docs/results.md: even a whole clip's estimate is off by 33 mm).
pub(crate) const MIN_STEP1_FRAMES: usize = 20;

/// How to lift.
#[derive(Clone, Debug)]
pub(crate) struct Options {
    /// Algorithm parameters.
    pub(crate) params: Params,
    /// The person's height, metres, to set the scale.
    pub(crate) height_m: Option<f64>,
    /// The camera's mounting, to set the scale from the floor instead.
    pub(crate) mounting: Option<Mounting>,
    /// Show a progress bar (when stderr is a terminal).
    pub(crate) progress: bool,
    /// Bone proportions from elsewhere (several views' Step 1) instead of this
    /// input's own.
    pub(crate) proportions: Option<[f64; NUM_BONES]>,
    /// Each bone's gain from the legs' reach measured elsewhere (over several
    /// views, [`reach_gains`]) instead of this clip's own `pipeline::reach_legs`.
    pub(crate) reach_gains: Option<[f64; NUM_BONES]>,
}

/// `frame` with its keypoints undistorted through `camera`, and how many were
/// dropped for lying outside the lens model's invertible region.
pub(crate) fn undistorted(camera: &Camera, frame: &Pose2) -> (Pose2, usize) {
    let mut out = *frame;
    let mut dropped = 0;
    if *camera.distortion() != camera::Distortion::None {
        for k in out.joints.iter_mut() {
            if let Some(kp) = k {
                *k = camera
                    .undistort_pixel(&kp.pixel())
                    .ok()
                    .and_then(|p| Keypoint::new(p, kp.confidence()));
                dropped += usize::from(k.is_none());
            }
        }
    }
    (out, dropped)
}

/// One person's frames as the lifter takes them, and the clip's frame rate:
/// undistorted (a keypoint outside the lens model's invertible region is
/// dropped, with a note) and, for a clip whose 2D jitters more than
/// `params.keypoint_jitter_px`, smoothed (`pipeline::scene::prepare_keypoints`,
/// with a note). Without a frame rate in the input the smoothings assume
/// [`ASSUMED_FPS`], noted. The third value is the clip's keypoint noise
/// before any smoothing (`pipeline::scene::keypoint_noise_px`; `None` for
/// stills), for the refit (`Params::refit_anchor`).
pub(crate) fn prepare(
    input: &Input,
    person: &[Pose2],
    camera: &Camera,
    params: &Params,
    notes: &mut Vec<String>,
) -> (Vec<Pose2>, f64, Option<f64>) {
    let mut dropped = 0usize;
    let mut frames: Vec<Pose2> = person
        .iter()
        .map(|f| {
            let (out, n) = undistorted(camera, f);
            dropped += n;
            out
        })
        .collect();
    if dropped > 0 {
        notes.push(format!(
            "{dropped} keypoint(s) lie outside the lens model's invertible region: dropped"
        ));
    }
    if input.stills {
        return (frames, ASSUMED_FPS, None);
    }
    let fps = input.fps.unwrap_or_else(|| {
        if params.clip_smoothing_s > 0.0 || params.keypoint_smoothing_s > 0.0 {
            notes.push(format!(
                "the input gives no frame rate: smoothing over {} s assumes {ASSUMED_FPS} frames per second",
                params.clip_smoothing_s.max(params.keypoint_smoothing_s)
            ));
        }
        ASSUMED_FPS
    });
    let noise = pipeline::scene::keypoint_noise_px(&frames);
    let k = pipeline::scene::prepare_keypoints(&mut frames, fps, params);
    if let (Some(sigma), Some(jitter)) = (k.sigma_s, k.jitter_px) {
        notes.push(format!(
            "the 2D jitters by {jitter:.1} px from frame to frame: keypoints smoothed over {sigma} s before lifting (keypoint_smoothing_s)"
        ));
    }
    (frames, fps, noise)
}

/// Step 1 over `frames` (undistorted): the proportions and the spine length at
/// the supposed depth. `given` proportions (several views' Step 1) are taken as
/// they are; else still images, and fewer than [`MIN_STEP1_FRAMES`] frames with
/// a person, get [`pipeline::default_proportions`] (noted for the latter).
pub(crate) fn step1(
    path: &Path,
    frames: &[Pose2],
    pinhole: &Camera,
    params: &Params,
    stills: bool,
    given: Option<[f64; NUM_BONES]>,
    note: &mut dyn FnMut(String),
) -> Result<([f64; NUM_BONES], f64), Error> {
    let usable = frames.iter().filter(|f| f.detected() >= params.min_joints).count();
    if usable == 0 {
        return Err(Error::input(
            path,
            format!("no frame has the {} joints needed to lift", params.min_joints),
        ));
    }
    let bad = |e: pipeline::Error| Error::input(path, e.to_string());
    // Step 1 needs a clip: one image, or a few frames, cannot give proportions.
    let proportions = if let Some(p) = given {
        p
    } else if stills || usable < MIN_STEP1_FRAMES {
        if !stills {
            note(format!(
                "only {usable} frame(s) with a person, under the {MIN_STEP1_FRAMES} Step 1 needs: default human proportions (Winter's table; docs/cli.md)"
            ));
        }
        pipeline::default_proportions(HeadPoint::Face)
    } else {
        recover_proportions(&[[frames]], params).map_err(bad)?
    };
    let spine =
        spine_length_at_depth(frames, pinhole, params.supposed_depth_m, params.spine_quantile)
            .map_err(bad)?;
    Ok((proportions, spine))
}

/// Each bone's gain, reached over unreached, from `pipeline::reach_legs` on
/// one `clip` of `input`, prepared as [`lift`] prepares it (1 for every bone
/// of stills, which are not reached). Several views of one person take each
/// bone's largest gain over the views, so that its bones reach every view's
/// rays and every view keeps the same proportions.
pub(crate) fn reach_gains(
    input: &Input,
    camera: &Camera,
    options: &Options,
    clip: &Prepared,
) -> Result<[f64; NUM_BONES], Error> {
    if input.stills {
        return Ok([1.0; NUM_BONES]);
    }
    let pinhole = camera.without_distortion();
    let reached =
        pipeline::reach_legs(&pinhole, &clip.lengths, &options.params, &clip.frames, clip.fps)
            .map_err(|e| Error::input(&input.path, format!("lifting: {e}")))?;
    Ok(std::array::from_fn(|b| reached[b] / clip.lengths[b]))
}

/// One person's 2D as [`lift`] lifts it, and Step 1 on it.
pub(crate) struct Prepared {
    /// Undistorted, and smoothed where they jitter ([`prepare`]).
    frames: Vec<Pose2>,
    fps: f64,
    /// The keypoint noise measured before any smoothing.
    noise_px: Option<f64>,
    proportions: [f64; NUM_BONES],
    /// Step 1's spine at the supposed depth.
    spine: f64,
    /// Step 1's lengths at the supposed depth.
    lengths: [f64; NUM_BONES],
}

impl Prepared {
    /// [`prepare`] and Step 1 on `person`.
    pub(crate) fn new(
        input: &Input,
        person: &[Pose2],
        camera: &Camera,
        options: &Options,
        notes: &mut Vec<String>,
    ) -> Result<Self, Error> {
        let prepared = prepare(input, person, camera, &options.params, notes);
        Self::with_step1(input, prepared, camera, options, notes)
    }

    /// Step 1 on what [`prepare`] gave.
    pub(crate) fn with_step1(
        input: &Input,
        (frames, fps, noise_px): (Vec<Pose2>, f64, Option<f64>),
        camera: &Camera,
        options: &Options,
        notes: &mut Vec<String>,
    ) -> Result<Self, Error> {
        let (proportions, spine) = step1(
            &input.path,
            &frames,
            &camera.without_distortion(),
            &options.params,
            input.stills,
            options.proportions,
            &mut |n| notes.push(n),
        )?;
        let lengths = bone_lengths(&proportions, spine);
        Ok(Self { frames, fps, noise_px, proportions, spine, lengths })
    }
}

/// Lifts one person of `input` through `camera`: `person`, one pose per input
/// frame (`input.frames`, or one track of `input.people`).
///
/// Distorted pixels are undistorted first and lifted through the pinhole; a
/// keypoint outside the lens model's invertible region is dropped (counted in
/// `notes`).
pub(crate) fn lift(
    input: &Input,
    person: &[Pose2],
    camera: &Camera,
    options: &Options,
    notes: &mut Vec<String>,
) -> Result<Lifted, Error> {
    let prepared = Prepared::new(input, person, camera, options, notes)?;
    lift_prepared(input, person, camera, options, prepared, notes)
}

/// [`lift`] from its [`Prepared`] 2D and Step 1, so that several views of a
/// person prepare each view once for their shared reach and its lift.
pub(crate) fn lift_prepared(
    input: &Input,
    person: &[Pose2],
    camera: &Camera,
    options: &Options,
    prepared: Prepared,
    notes: &mut Vec<String>,
) -> Result<Lifted, Error> {
    let pinhole = camera.without_distortion();
    let params = &options.params;
    let Prepared { frames, fps, noise_px, proportions, spine, mut lengths } = prepared;
    let new_lifter = |lengths| {
        Lifter::new(pinhole, lengths, params.clone())
            .map_err(|e| Error::input(&input.path, format!("lifting: {e}")))
    };
    // A clip is lifted forward and, with `both_directions`, backward too.
    let passes = if !input.stills && params.lifts_backward() { 2 } else { 1 };
    let bar =
        (options.progress && std::io::stderr().is_terminal() && frames.len() >= 2000).then(|| {
            let bar = indicatif::ProgressBar::new((passes * frames.len()) as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "lifting {bar:40} {pos}/{len} frames {per_sec} {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar
        });
    let start = Instant::now();
    let mut out = Vec::with_capacity(frames.len());
    // Each still's spine at the supposed depth, for its own scale.
    let mut spines = Vec::with_capacity(if input.stills { frames.len() } else { 0 });
    if input.stills {
        for (i, f) in frames.iter().enumerate() {
            // Each image from scratch: its own scale (the spine at the supposed
            // depth from this image), no warm start, no continuity guards.
            let own = spine_length_at_depth(
                std::slice::from_ref(f),
                &pinhole,
                params.supposed_depth_m,
                None,
            )
            .unwrap_or(spine);
            spines.push(own);
            let mut lifter = new_lifter(bone_lengths(&proportions, own))?;
            out.push(
                lifter.lift(f).map_err(|e| Error::input(&input.path, format!("frame {i}: {e}")))?,
            );
        }
    } else {
        let done = std::sync::atomic::AtomicU64::new(0);
        let tick = || {
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if let Some(bar) = &bar
                && n.is_multiple_of(512)
            {
                bar.set_position(n);
            }
        };
        // The pelvis, thighs and shins long enough for this clip
        // (Params::pelvis_reach_quantile, Params::thigh_reach_quantile,
        // Params::shin_reach_quantile), or for every view of the person.
        lengths = match options.reach_gains {
            Some(gains) => std::array::from_fn(|b| lengths[b] * gains[b]),
            None => pipeline::reach_legs(&pinhole, &lengths, params, &frames, fps)
                .map_err(|e| Error::input(&input.path, format!("lifting: {e}")))?,
        };
        out = pipeline::lift_clip(&pinhole, &lengths, params, &frames, fps, &tick)
            .map_err(|e| Error::input(&input.path, format!("lifting: {e}")))?;
    }
    let seconds = start.elapsed().as_secs_f64();
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    // A file is a whole clip: its ankles above its floor
    // (Params::floor_ankles_pitch_deg), then smooth it (Params::clip_smoothing_s);
    // stills are not.
    if !input.stills {
        if let Some(up) = floor_ankles_up(params, options.mounting) {
            match pipeline::scene::floor_ankles(&mut out, &frames, up, lengths[0]) {
                Some(f) if f.moved > 0 => notes.push(format!(
                    "{} ankle(s) lay under the floor the clip's ankles place: moved to their other depth side (floor_ankles_pitch_deg)",
                    f.moved
                )),
                Some(_) => {}
                None => notes.push(format!(
                    "fewer than {} frames show an ankle the floor can be placed under: the ankles keep their depth sides",
                    pipeline::scene::MIN_FLOOR_FRAMES
                )),
            }
        }
        pipeline::scene::smooth_clip(
            &mut out,
            fps,
            params.clip_smoothing_s,
            params.clip_smoothing_outliers,
            &lengths,
        );
        // Each smoothed joint back towards its ray (Params::refit_anchor).
        pipeline::refit::refit_clip(&mut out, &frames, &pinhole, &lengths, params, noise_px);
    }

    // Scale about the camera centre: the projection is unchanged.
    let (scale, k, floor) = choose_scale(
        &out,
        &frames,
        &lengths,
        params,
        (options.height_m, options.mounting),
        input.stills,
        "",
        &mut |n| notes.push(n),
    );
    // A still with a height is scaled to it from its own spine.
    let k_of = |index: usize| match (spines.get(index), options.height_m) {
        (Some(own), Some(_)) => k * spine / own,
        _ => k,
    };
    let lifted_frames = out
        .iter()
        .zip(person)
        .enumerate()
        .map(|(index, (f, raw))| {
            LiftedFrame::new(index, input.frame_names.get(index).cloned(), f, raw, k_of(index))
        })
        .collect();
    Ok(Lifted {
        format: LIFTED_FORMAT.into(),
        input: InputInfo {
            path: input.path.display().to_string(),
            format: input.format.name().into(),
            layout: input.layout.name().into(),
        },
        units: "m".into(),
        coordinate_frame: "camera: x right, y down, z forward (depth), origin at the camera centre"
            .into(),
        scale,
        camera: CameraFile::of(camera),
        joints: Joint::ALL.iter().map(|j| j.name().to_string()).collect(),
        parents: Joint::ALL.iter().map(|j| j.parent().map(Joint::index)).collect(),
        joint_sources: Joint::ALL
            .iter()
            .map(|&j| input.layout.describe(j, HeadPoint::Face))
            .collect(),
        bone_lengths_m: lengths.iter().map(|l| l * k).collect::<Vec<_>>(),
        fps: input.fps,
        lifting_fps: frames.len() as f64 / seconds.max(1e-9),
        floor,
        frames: lifted_frames,
    })
}

/// The floor normal of the ankles above the floor
/// (`Params::floor_ankles_pitch_deg`): the camera's `mounting` when given,
/// else the supposed pitch without roll; `None` when the rule is off.
pub(crate) fn floor_ankles_up(
    params: &Params,
    mounting: Option<Mounting>,
) -> Option<nalgebra::Unit<nalgebra::Vector3<f64>>> {
    let pitch = params.floor_ankles_pitch_deg?;
    Some(match mounting {
        Some(m) => pipeline::scene::mounting_up(m.pitch_deg, m.roll_deg),
        None => pipeline::scene::mounting_up(pitch, 0.0),
    })
}

/// How a lifted clip (`out`, lifted from `frames` with `lengths`) is scaled,
/// by what factor, and the floor under it: the scale from `--height`
/// (`height_m`), else from the camera's `mounting` height through the floor
/// under the clip, else the supposed depth. A mounting without a height (or
/// beside `--height`) places the floor at the scale chosen and reports the
/// camera height it implies. Where the floor cannot be placed, a warning goes
/// through `note`, `within` naming the frames looked at.
#[expect(clippy::too_many_arguments, reason = "the two callers' own state, passed as it is")]
pub(crate) fn choose_scale(
    out: &[pipeline::Frame],
    frames: &[Pose2],
    lengths: &[f64; NUM_BONES],
    params: &Params,
    (height_m, mounting): (Option<f64>, Option<Mounting>),
    stills: bool,
    within: &str,
    note: &mut dyn FnMut(String),
) -> (Scale, f64, Option<FloorInfo>) {
    let (scale, k) = match height_m {
        Some(h) => {
            // From the lengths the poses have, the legs' reach included, so
            // that those lengths are a person `h` tall.
            let target = lengths_for_height(lengths, h);
            (Scale { kind: "height".into(), value: h }, target[0] / lengths[0])
        }
        None => (Scale { kind: "supposed_depth".into(), value: params.supposed_depth_m }, 1.0),
    };
    let Some(m) = mounting else { return (scale, k, None) };
    match (lifted_camera_height(out, frames, lengths, m, stills), m.height_m) {
        (Ok(lifted), Some(given)) if height_m.is_none() => (
            Scale { kind: "camera_height".into(), value: given },
            given / lifted,
            Some(FloorInfo::new(m, given, HeightSource::Given)),
        ),
        (Ok(lifted), _) => (scale, k, Some(FloorInfo::new(m, lifted * k, HeightSource::Implied))),
        (Err(why), Some(_)) => {
            note(format!(
                "warning: --camera-height not applied: {why}{within}; the scale is the supposed depth's"
            ));
            (scale, k, None)
        }
        (Err(why), None) => {
            note(format!("warning: no floor placed from --camera-pitch: {why}{within}"));
            (scale, k, None)
        }
    }
}

/// The camera centre's height above the floor under a lifted clip's ankles
/// (`pipeline::scene::floor_under`, with the normal the mounting's pitch and
/// roll give), at the lift's scale; why not, where the clip cannot give one.
fn lifted_camera_height(
    out: &[pipeline::Frame],
    frames: &[Pose2],
    lengths: &[f64; NUM_BONES],
    mounting: Mounting,
    stills: bool,
) -> Result<f64, String> {
    use pipeline::scene::{MIN_FLOOR_FRAMES, floor_under_clip, mounting_up};
    if stills {
        return Err("stills are scaled one by one, and one floor needs a clip".into());
    }
    let up = mounting_up(mounting.pitch_deg, mounting.roll_deg);
    let floor = floor_under_clip(out, frames, up, lengths[0])
        .ok_or_else(|| format!("fewer than {MIN_FLOOR_FRAMES} frames show an ankle"))?;
    let height = floor.camera_height();
    if !(height.is_finite() && height > 1e-3) {
        return Err(format!(
            "the ankles lie level with or above the camera at a pitch of {}°: check --camera-pitch",
            mounting.pitch_deg
        ));
    }
    Ok(height)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--height` scales the lengths the poses have: with thighs and shins
    /// lengthened by the legs' reach (a few per cent, each side its own), the
    /// scaled person is `h` tall by `lengths_for_height`'s measure, not
    /// taller by the legs' gain, for any gains and heights.
    #[test]
    fn the_height_is_that_of_the_reached_lengths() {
        let proportions = pipeline::default_proportions(HeadPoint::Face);
        let legs = [Joint::LeftKnee, Joint::RightKnee, Joint::LeftAnkle, Joint::RightAnkle];
        for (k, gain) in [1.0, 1.013, 1.051, 1.12].into_iter().enumerate() {
            let mut lengths = bone_lengths(&proportions, 0.5);
            for (i, j) in legs.iter().enumerate() {
                lengths[j.index() - 1] *= gain + 0.01 * i as f64;
            }
            let h = 1.5 + 0.1 * k as f64;
            let (scale, s, floor) = choose_scale(
                &[],
                &[],
                &lengths,
                &Params::default(),
                (Some(h), None),
                false,
                "",
                &mut |n| panic!("no note expected: {n}"),
            );
            assert_eq!((scale.kind.as_str(), scale.value, floor.is_none()), ("height", h, true));
            let bone = |j: Joint| s * lengths[j.index() - 1];
            let height = 1.1
                * (bone(Joint::LeftAnkle)
                    + bone(Joint::LeftKnee)
                    + s * lengths[0]
                    + bone(Joint::Head));
            assert!((height - h).abs() < 1e-12, "gain {gain}: {height} m for {h}");
        }
    }
}
