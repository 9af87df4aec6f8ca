//! The vehicle model: the one source of the equations of motion, generic over the scalar
//! type. The CPU back end runs it; the GPU kernel is generated from it (`engine::trace`
//! records the step, `engine::kernel` writes it as WGSL, each block commented with the
//! function below that it came from).
//!
//! | module | contents |
//! |---|---|
//! | [`contact`] | creepages, creep forces, gravitational stiffness, flange |
//! | [`contact_table`] | contact geometry from wheel and rail profiles, as tables the step reads |
//! | [`clutch`] | DCW stick–slip torque element |
//! | [`suspension`] | spring–damper connections between bodies |
//! | [`track`] | curvature, cant, irregularity |
//! | [`dynamics`] | right-hand side, RK4 step, divergence |
//! | [`accumulators`] | per-variant running metrics |
//!
//! Conicity enters the equations in [`contact::creepages`] (rolling-radius difference
//! λ y_r / r0, via `ContactConsts::lam_r0`) and in the gravitational, roll-creepage and
//! gyroscopic constants built in [`vehicle::Vehicle::from_params`].

/// `for $i in 0..$n { $body }`. When the shape type `$S` is [`vehicle::Shape::FIXED`]
/// (the CPU lanes: configuration known at compile time) the loop is written out over the
/// listed indices, so that every copy of the body sees a constant index and the compiler
/// keeps the arrays it indexes in registers; otherwise it is the plain loop (a run-time
/// configuration gains nothing from the copies and would only compile slower).
macro_rules! unrolled {
    ($S:ty, $i:ident in [$($k:literal),*] < $n:expr => $body:block) => {{
        let n: usize = $n;
        if <$S as $crate::physics::vehicle::Shape>::FIXED {
            $(
                if $k < n {
                    let $i: usize = $k;
                    $body
                }
            )*
        } else {
            for $i in 0..n $body
        }
    }};
}
pub(crate) use unrolled;

pub mod accumulators;
pub mod clutch;
pub mod contact;
pub mod contact_table;
pub mod dynamics;
pub mod hertz;
pub mod real;
pub mod suspension;
pub mod track;
pub mod vehicle;

pub use dynamics::{integrate, rhs, rk4_step, Divergence, State, StepConsts};
pub use real::Real;
pub use vehicle::{config_of, Config, Vehicle, VehicleKind, WheelsetKind};
