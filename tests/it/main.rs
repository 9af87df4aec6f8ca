//! Integration tests, one binary (`cargo test --release`).

mod backends;
mod conformance;
mod physics;
mod shaders;
