//! The vehicle model: one source of the equations of motion, generic over the scalar
//! type, which the WGSL shaders mirror function for function.
//!
//! | Rust | WGSL | contents |
//! |---|---|---|
//! | [`contact`] | `shaders/contact.wgsl` | creepages, creep forces, gravitational stiffness, flange |
//! | [`clutch`] | `shaders/clutch.wgsl` | DCW stick–slip torque element |
//! | [`suspension`] | `shaders/suspension.wgsl` | spring–damper connections between bodies |
//! | [`track`] | `shaders/track.wgsl` | curvature, cant, irregularity |
//! | [`dynamics`] | `shaders/dynamics.wgsl` | right-hand side, RK4 step, divergence |
//! | [`accumulators`] | `shaders/accumulators.wgsl` | per-variant running metrics |
//!
//! Conicity enters the equations in [`contact::creepages`] (rolling-radius difference
//! λ y_r / r0, via `ContactConsts::lam_r0`) and in the gravitational, roll-creepage and
//! gyroscopic constants built in [`vehicle::Vehicle::from_params`].

pub mod accumulators;
pub mod clutch;
pub mod contact;
pub mod dynamics;
pub mod hertz;
pub mod real;
pub mod suspension;
pub mod track;
pub mod vehicle;

pub use dynamics::{integrate, rhs, rk4_step, Divergence, State, StepConsts};
pub use real::Real;
pub use vehicle::{config_of, Config, Vehicle, VehicleKind, WheelsetKind};
