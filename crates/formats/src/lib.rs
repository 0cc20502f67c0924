//! Readers of 2D human keypoint files and camera files, for g2opose and for any
//! Rust program that wants detector output as [`skeleton::Pose2`] frames without
//! the command line.
//!
//! [`keypoints::read`] reads a file or an OpenPose directory in any supported
//! format (OpenPose BODY_25, BODY_25B and COCO-18; COCO keypoint results,
//! COCO-17 or Halpe-26; MediaPipe Pose as JSON or in the three CSV layouts;
//! Human3.6M Stacked Hourglass detections; JSON Lines; the project's own
//! `g2opose-keypoints-v1`), guessing the format from the content when it is not
//! given, and converts every frame to the model's 15 joints. [`camera_file`]
//! reads and checks RON or JSON camera files. docs/cli.md documents every
//! format and every decision.
//!
//! This crate knows nothing of lifting: it depends on `skeleton` and `camera`
//! (and on `eval` for the Human3.6M dataset's cameras), never on `pipeline`.
//!
//! # Examples
//!
//! ```
//! use formats::keypoints::{ReadOptions, read};
//! # let dir = std::env::temp_dir().join(format!("formats-doc-{}", std::process::id()));
//! # std::fs::create_dir_all(&dir)?;
//! let path = dir.join("frames.csv");
//! // A long-layout MediaPipe CSV, in pixels: frame, landmark, x, y.
//! let mut text = String::from("frame,landmark,x,y\n");
//! for j in 0..33 {
//!     text += &format!("0,{j},{},{}\n", 400 + 3 * j, 300 + 5 * j);
//! }
//! std::fs::write(&path, text)?;
//! let input = read(&path, &ReadOptions::default())?;
//! assert_eq!(input.frames.len(), 1);
//! assert_eq!(input.frames[0].detected(), 15);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use crate::error::Error;

pub mod camera_file;
pub mod keypoints;
pub mod track;

mod error;
