//! Integration tests of skeleton: the model's tables and every layout adapter.

mod layouts;
mod model;
