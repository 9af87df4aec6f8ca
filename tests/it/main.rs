//! Integration tests, one binary (`cargo test --release`).

mod physics;
