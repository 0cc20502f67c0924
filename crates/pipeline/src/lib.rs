//! The G2O-Pose algorithm (Sun et al., Sensors 2022, Algorithm 1): a sequence of
//! 2D poses and a camera in, a sequence of 3D poses out, in real time on a CPU.
//!
//! Step 1 recovers bone proportions from 2D sequences ([`recover_proportions`])
//! and lengths at a supposed depth ([`spine_length_at_depth`], [`bone_lengths`]);
//! a [`Lifter`] is then built once per person and camera and takes one 2D frame
//! at a time ([`Lifter::lift`]), returning the 3D pose and [`Diagnostics`].
//! [`lift_clip`] lifts a whole clip (after [`reach_legs`]), [`lift_sequences`]
//! many independent clips in parallel, each with its own reach. Every parameter is
//! in [`Params`], with the paper's defaults, loadable from RON.
//! [`synthetic`] animates a skeleton for tests, benchmarks and the demo.
//!
//! # Examples
//!
//! ```
//! use camera::{Camera, Intrinsics};
//! use pipeline::{Lifter, Params, observe, synthetic};
//!
//! let camera = Camera::pinhole(Intrinsics::new(1145.0, 1145.0, 500.0, 500.0, 1000, 1000)?);
//! let mut lifter = Lifter::new(camera, synthetic::LENGTHS_M, Params::default())?;
//! for truth in synthetic::motion(10, 5.0) {
//!     let lifted = lifter.lift(&observe(&camera, &truth.positions_m))?;
//!     assert!(lifted.pose.is_some());
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![warn(clippy::print_stdout, clippy::print_stderr, clippy::unwrap_used)]

pub use crate::batch::{
    AGREE_M, HIP_TOLERANCE_M, LiftedClip, MIN_REACH_FRAMES, lift_clip, lift_clip_at,
    lift_sequences, reach_legs,
};
pub use crate::error::Error;
pub use crate::lifter::{Corrections, Diagnostics, Frame, Lifter, MovedJoints, StageReport};
pub use crate::observe::observe;
pub use crate::params::{Corrections as CorrectionSwitches, Params, Terms};
pub use crate::proportions::{
    bone_lengths, default_proportions, lengths_for_height, recover_proportions,
    spine_length_at_depth,
};

pub mod refit;
pub mod scene;
pub mod synthetic;

mod batch;
mod error;
mod lifter;
mod observe;
mod params;
mod proportions;
mod robust;
