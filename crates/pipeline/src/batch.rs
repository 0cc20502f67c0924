//! Many independent sequences in parallel, one lifter each.

use camera::Camera;
use rayon::prelude::*;
use skeleton::{NUM_BONES, Pose2};

use crate::error::Error;
use crate::lifter::{Frame, Lifter};
use crate::params::Params;

/// Lifts independent sequences (each a person seen by `camera`, with bone
/// lengths `lengths_m`) in parallel across the cores, one [`Lifter`] each; the
/// output is in input order and the same as lifting them one by one.
///
/// # Errors
///
/// The first error of any sequence.
pub fn lift_sequences(
    camera: &Camera,
    lengths_m: &[f64; NUM_BONES],
    params: &Params,
    sequences: &[Vec<Pose2>],
) -> Result<Vec<Vec<Frame>>, Error> {
    sequences
        .par_iter()
        .map(|frames| {
            let mut lifter = Lifter::new(*camera, *lengths_m, params.clone())?;
            frames.iter().map(|f| lifter.lift(f)).collect()
        })
        .collect()
}
