//! Integration tests of camera: the geometric laws, the formulas, and bad input.

mod geometry;
mod parameters;
