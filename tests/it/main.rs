//! Integration tests, one binary (`cargo test --release`).

mod backends;
mod cli;
mod conformance;
mod physics;
mod reliability;
mod shaders;
