//! Integration tests of graphopt: one test binary, one module per concept.

mod alloc;
mod datasets;
mod g2o_io;
mod init;
mod jacobians;
mod lie;
mod optimize;
mod robustness;
mod strategies;
