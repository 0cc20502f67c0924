//! Integration tests of constraints: Jacobians, the losses, the classifier, the
//! corrections and a small graph.

mod corrections;
mod graph;
mod jacobians;
mod orientation;
mod poses;
mod softplus;
