//! Integration tests, one binary (`cargo test --release`).

mod backends;
mod cli;
mod cluster;
mod conformance;
mod control;
mod geometry;
mod maps;
mod metrics;
mod physics;
mod profiles;
mod ramp;
mod reliability;
mod sampling;
mod scenarios;
mod shaders;
mod shards;
