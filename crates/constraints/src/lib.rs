//! The constraints of G2O-Pose (Sun et al., Sensors 2022, Section 3) as
//! ordinary graphopt edges, with the orientation classifier and the
//! reverse-joint corrections as plain functions.
//!
//! Edges ([`edges`]) act on joint positions, `nalgebra::Vector3<f64>` vertices
//! in the camera frame (metres): [`Reprojection`] (Eq. 22), [`BoneLength`]
//! (Eq. 23), [`DepthOrder`] (the orientation terms `E_O1`, `E_O2` of Eqs. 25-26
//! and the arm suppression `E_arm` of Eq. 20), [`ShoulderHipParallel`] (`E_A`,
//! Eq. 27) and [`LegSuppression`] (`E_Rleg`, Eqs. 17-18), with the softplus losses
//! of Eqs. 19-20 in [`Softplus`]. Each is a residual whose square is twice the
//! paper's cost (docs/constraints.md), with analytic Jacobians.
//! [`orientation_score`] is Eq. 11 on a 2D pose; [`correct_leg`],
//! [`correct_arm`] and [`correct_neck`] are Section 3.3's searches, and each says
//! what it changed; [`correct_head`] puts a face point on the more forward of
//! its two solutions about the Neck, [`correct_wrist`] and
//! [`correct_wrist_in_torso`] a hand out of the chest.
//!
//! This crate does not build the per-frame graph or run the solver; that is the
//! pipeline's job.
#![warn(clippy::print_stdout, clippy::print_stderr, clippy::unwrap_used)]

pub use crate::correction::{
    ArmRules, Candidate, Correction, LegRules, NeckRules, Side, TorsoBox, correct_arm,
    correct_head, correct_leg, correct_neck, correct_wrist, correct_wrist_in_torso, front,
    is_arm_reversed, is_leg_reversed, leg_joints, neck_confidence,
};
pub use crate::edges::{
    AxisOrder, BoneLength, DepthOrder, JointVertex, LegSuppression, MIN_DEPTH, Reprojection,
    ShoulderHipParallel, SquareToAxis,
};
pub use crate::orientation::{OrientationWeights, orientation_score};
pub use crate::softplus::Softplus;

pub mod edges;

mod correction;
mod orientation;
mod softplus;
