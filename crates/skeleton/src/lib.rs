//! The human pose model of G2O-Pose: 15 joints, 14 bones, 2D and 3D poses, and
//! adapters from the keypoint layouts that real detectors and datasets use.
//!
//! The model is the paper's (Sun et al., Sensors 2022, Figure 1): [`Joint`]
//! numbers its joints 0 Waist to 14 RightAnkle, and bone `k` ([`Bone`]) joins
//! joint `k + 1` to its parent, so bone 0 is the spine. Left and right are the
//! person's own. A [`Pose2`] holds pixels with a confidence per joint, `None`
//! for a joint the detector missed; a [`Pose3`] holds camera-frame metres.
//! [`Layout`] converts COCO-17, OpenPose BODY_25 and COCO-18, MediaPipe 33,
//! Halpe-26, Human3.6M 17 and Stacked Hourglass 16 frames into the model
//! (docs/keypoints.md gives each mapping and why).
//!
//! This crate knows nothing of cameras, optimization or file formats: it maps
//! joint layouts and measures bones.
//!
//! # Examples
//!
//! ```
//! use skeleton::{HeadPoint, Joint, Layout, RawKeypoint};
//!
//! // A COCO-17 frame: 17 (x, y, confidence) triples; the left ear was not found.
//! let mut frame = vec![RawKeypoint { x: 100.0, y: 100.0, confidence: 0.9 }; 17];
//! frame[3].confidence = 0.0;
//! frame[11] = RawKeypoint { x: 90.0, y: 300.0, confidence: 0.8 }; // left hip
//! frame[12] = RawKeypoint { x: 130.0, y: 300.0, confidence: 0.6 }; // right hip
//! let pose = Layout::Coco17.to_pose2(&frame, HeadPoint::Face)?;
//! let waist = pose.get(Joint::Waist).ok_or("no waist")?;
//! assert_eq!(waist.pixel().x, 110.0);
//! assert_eq!(waist.confidence(), 0.6); // a derived joint keeps the weaker confidence
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(clippy::print_stdout, clippy::print_stderr, clippy::unwrap_used)]

pub use crate::error::Error;
pub use crate::joint::{Bone, Joint, NUM_BONES, NUM_JOINTS};
pub use crate::layout::{HeadPoint, Layout, RawKeypoint, Source};
pub use crate::pose::{Keypoint, Pose2, Pose3, bone_lengths, proportions};

mod error;
mod joint;
mod layout;
mod pose;
