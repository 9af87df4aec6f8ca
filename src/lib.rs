//! railsweep: lateral dynamics of rail vehicles, swept over design spaces.
#![warn(missing_docs)]

pub mod bench;
pub mod cli;
pub mod cluster;
pub mod consistency;
pub mod control;
pub mod eigen;
pub mod engine;
pub mod error;
pub mod estimate;
pub mod geometry;
pub mod interrupt;
pub mod map;
pub mod params;
pub mod physics;
pub mod plan;
pub mod presets;
pub mod render;
pub mod results;
pub mod safety;
pub mod sampling;
pub mod scenario;
pub mod simulate;
pub mod stability;
pub mod sweep;
pub mod units;
pub mod verdict;
pub mod wear;
