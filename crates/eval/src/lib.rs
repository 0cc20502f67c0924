//! Evaluation of 3D pose estimates: dataset loading (Human3.6M) and, as the
//! evaluation grows, the paper's metrics.
//!
//! [`h36m::Dataset`] reads the Human3.6M format of ../shared/data/h36m (its
//! README): `index.json`, `cameras.json` (into `camera` types), per-sequence 3D
//! joints in world millimetres and Stacked Hourglass 2D detections. Nothing
//! assumes which subjects or sequences exist. [`metrics`] holds MPJPE as the
//! paper's Eq. 37 and PA-MPJPE.
//!
//! This crate never depends on the optimizer or the pipeline, so that a metric
//! cannot be bent by the thing it measures.
#![warn(clippy::print_stdout, clippy::print_stderr, clippy::unwrap_used)]

pub use crate::error::Error;

pub mod h36m;
pub mod metrics;

mod error;
