//! railsweep: lateral dynamics of rail vehicles, swept over design spaces.
#![warn(missing_docs)]

pub mod params;
pub mod physics;
pub mod render;
pub mod units;
pub mod stability;
