//! Every person of a clip: tracking, choosing who to lift, and the lifted file
//! of everyone (`g2opose-lifted-v2`), which `render` reads with v1 files.

use std::path::Path;

use camera::Camera;
use formats::camera_file::CameraFile;
use formats::keypoints::Input;
use formats::track::{Track, TrackParams, track};
use serde::{Deserialize, Serialize};
use skeleton::{NUM_BONES, NUM_JOINTS};

use crate::error::Error;
use crate::lift::{FloorInfo, InputInfo, LIFTED_FORMAT, Lifted, LiftedFrame, Scale};

/// The format tag of lifted files of every person.
pub(crate) const LIFTED_FORMAT_V2: &str = "g2opose-lifted-v2";

/// The fewest frames a track needs to be lifted by default (`--person all`):
/// Step 1's own minimum, so that every person lifted gets proportions of its own.
pub(crate) const MIN_TRACK_FRAMES: usize = crate::lift::MIN_STEP1_FRAMES;

/// Who `--person` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Who {
    /// Every track of at least [`MIN_TRACK_FRAMES`] frames.
    All,
    /// The track largest in the image: the greatest mean torso size among the
    /// tracks of at least [`MIN_TRACK_FRAMES`] frames (the longest if none is).
    Largest,
    /// The track with this id.
    Id(i64),
}

/// Parses `--person all|largest|ID`.
pub(crate) fn parse_who(text: &str) -> Result<Who, String> {
    match text {
        "all" => Ok(Who::All),
        "largest" => Ok(Who::Largest),
        _ => text
            .parse()
            .map(Who::Id)
            .map_err(|_| format!("{text:?}: expected all, largest or a track id")),
    }
}

/// The people of `input` to lift, as `(id, frames)`, and a note on whom.
///
/// An input with one person per frame is one person, id 0. Otherwise the
/// detections are tracked ([`formats::track`]) and `who` picks among the tracks.
pub(crate) fn choose(input: &Input, who: Who) -> Result<(Vec<Track>, Option<String>), Error> {
    let several = input.people.iter().any(|p| p.len() > 1);
    let tracks = if several && !input.stills {
        track(&input.people, &TrackParams::default())
    } else {
        let seen = input.frames.iter().filter(|f| f.detected() > 0).count();
        vec![Track { id: 0, frames: input.frames.clone(), seen, mean_size_px: 0.0 }]
    };
    let long = |t: &&Track| t.seen >= MIN_TRACK_FRAMES;
    let longest = || tracks.iter().max_by_key(|t| t.seen).cloned();
    let chosen: Vec<Track> = match who {
        Who::Id(id) => vec![tracks.iter().find(|t| t.id == id).cloned().ok_or_else(|| {
            let ids: Vec<String> = tracks.iter().map(|t| t.id.to_string()).collect();
            Error::input(
                &input.path,
                format!("--person {id}: no such track; the tracks are {}", ids.join(", ")),
            )
        })?],
        Who::Largest => tracks
            .iter()
            .filter(long)
            .max_by(|a, b| a.mean_size_px.total_cmp(&b.mean_size_px))
            .cloned()
            .or_else(longest)
            .into_iter()
            .collect(),
        Who::All => {
            let all: Vec<Track> = tracks.iter().filter(long).cloned().collect();
            if all.is_empty() { longest().into_iter().collect() } else { all }
        }
    };
    if chosen.is_empty() {
        return Err(Error::input(&input.path, "no person in any frame"));
    }
    let note = several.then(|| {
        let short = tracks.iter().filter(|t| t.seen < MIN_TRACK_FRAMES).count();
        format!(
            "{} track(s) of people; lifting {} ({}){}",
            tracks.len(),
            chosen.len(),
            chosen.iter().map(|t| format!("{} in {} frames", t.id, t.seen)).collect::<Vec<_>>().join(", "),
            if who == Who::All && short > 0 {
                format!("; {short} track(s) under {MIN_TRACK_FRAMES} frames left out (--person ID lifts one)")
            } else {
                String::new()
            }
        )
    });
    Ok((chosen, note))
}

/// A lifted clip of every person lifted, as `.json` writes it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct LiftedClip {
    /// Always [`LIFTED_FORMAT_V2`].
    pub(crate) format: String,
    /// Where the 2D came from.
    pub(crate) input: InputInfo,
    /// `"m"`.
    pub(crate) units: String,
    /// The axes of `joints_m`.
    pub(crate) coordinate_frame: String,
    /// The camera the 2D was lifted through (pixels refer to it).
    pub(crate) camera: CameraFile,
    /// Joint names, the order of every per-joint list.
    pub(crate) joints: Vec<String>,
    /// Each joint's parent index (`null` for the Waist, the root).
    pub(crate) parents: Vec<Option<usize>>,
    /// Where each joint was taken from in the input layout.
    pub(crate) joint_sources: Vec<String>,
    /// Frames per second, if the input said.
    pub(crate) fps: Option<f64>,
    /// Lifting speed on this run, frames per second (one thread, no I/O).
    pub(crate) lifting_fps: f64,
    /// Everyone lifted, each with a frame per input frame.
    pub(crate) people: Vec<LiftedPerson>,
}

/// One person of a [`LiftedClip`].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct LiftedPerson {
    /// The track id (`--person ID`).
    pub(crate) id: i64,
    /// How the metric scale was set.
    pub(crate) scale: Scale,
    /// Bone `k` runs from `parents[k + 1]` to joint `k + 1`; metres, after scaling.
    pub(crate) bone_lengths_m: Vec<f64>,
    /// The floor under this person, with `--camera-height` (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(crate) floor: Option<FloorInfo>,
    /// The frames, a gap where this person is unseen.
    pub(crate) frames: Vec<LiftedFrame>,
}

impl LiftedClip {
    /// The clip of `people`, each lifted on its own (`(id, lifted)`, at least one).
    pub(crate) fn of(people: Vec<(i64, Lifted)>) -> Self {
        // One thread lifted everyone in turn: frames over the summed time.
        let frames: usize = people.iter().map(|(_, l)| l.frames.len()).sum();
        let seconds: f64 =
            people.iter().map(|(_, l)| l.frames.len() as f64 / l.lifting_fps.max(1e-9)).sum();
        let first = &people[0].1;
        Self {
            format: LIFTED_FORMAT_V2.into(),
            input: first.input.clone(),
            units: first.units.clone(),
            coordinate_frame: first.coordinate_frame.clone(),
            camera: first.camera.clone(),
            joints: first.joints.clone(),
            parents: first.parents.clone(),
            joint_sources: first.joint_sources.clone(),
            fps: first.fps,
            lifting_fps: frames as f64 / seconds.max(1e-9),
            people: people
                .into_iter()
                .map(|(id, l)| LiftedPerson {
                    id,
                    scale: l.scale,
                    bone_lengths_m: l.bone_lengths_m,
                    floor: l.floor,
                    frames: l.frames,
                })
                .collect(),
        }
    }

    /// Person `k` as a one-person lifted sequence (`g2opose-lifted-v1`).
    pub(crate) fn person(&self, k: usize) -> Lifted {
        let p = &self.people[k];
        Lifted {
            format: LIFTED_FORMAT.into(),
            input: self.input.clone(),
            units: self.units.clone(),
            coordinate_frame: self.coordinate_frame.clone(),
            scale: p.scale.clone(),
            camera: self.camera.clone(),
            joints: self.joints.clone(),
            parents: self.parents.clone(),
            joint_sources: self.joint_sources.clone(),
            bone_lengths_m: p.bone_lengths_m.clone(),
            fps: self.fps,
            lifting_fps: self.lifting_fps,
            floor: p.floor.clone(),
            frames: p.frames.clone(),
        }
    }

    /// Frames per person (the input's frame count).
    pub(crate) fn frames(&self) -> usize {
        self.people.first().map_or(0, |p| p.frames.len())
    }

    /// Reads and checks a lifted file: v2, or v1 as a clip of one person (id 0).
    pub(crate) fn read(path: &Path) -> Result<(LiftedClip, Camera), Error> {
        let text = formats::keypoints::read_capped(path, formats::keypoints::MAX_INPUT_BYTES)?;
        let value: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::input(path, format!("not a lifted file: {e}")))?;
        let format =
            value.get("format").and_then(serde_json::Value::as_str).unwrap_or("").to_string();
        let bad =
            |e: serde_json::Error| Error::input(path, format!("not a lifted file ({format}): {e}"));
        let clip = match format.as_str() {
            LIFTED_FORMAT_V2 => serde_json::from_value::<LiftedClip>(value).map_err(bad)?,
            LIFTED_FORMAT => LiftedClip::of(vec![(0, serde_json::from_value(value).map_err(bad)?)]),
            other => {
                return Err(Error::input(
                    path,
                    format!(
                        "not a lifted file: format is {other:?}, expected {LIFTED_FORMAT_V2:?} or {LIFTED_FORMAT:?}"
                    ),
                ));
            }
        };
        if clip.people.is_empty() {
            return Err(Error::input(path, "no person in the file"));
        }
        let frames = clip.frames();
        for p in &clip.people {
            if p.frames.len() != frames {
                return Err(Error::input(
                    path,
                    format!(
                        "person {}: {} frames, unlike the {frames} of the first",
                        p.id,
                        p.frames.len()
                    ),
                ));
            }
            if p.bone_lengths_m.len() != NUM_BONES {
                return Err(Error::input(
                    path,
                    format!("person {}: expected {NUM_BONES} bone lengths", p.id),
                ));
            }
            for f in &p.frames {
                let finite = f.joints_m.iter().flatten().flatten().all(|v| v.is_finite());
                if !finite
                    || f.joints_m.as_ref().is_some_and(|j| j.len() != NUM_JOINTS)
                    || f.keypoints_px.len() != NUM_JOINTS
                {
                    return Err(Error::input(
                        path,
                        format!(
                            "person {}, frame {}: expected {NUM_JOINTS} finite joints",
                            p.id, f.index
                        ),
                    ));
                }
            }
        }
        let camera = clip.camera.to_camera(path)?;
        Ok((clip, camera))
    }
}
