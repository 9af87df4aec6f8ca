//! Linear spring–damper connections between a lower body (wheelset or frame) and the
//! upper body it hangs from (frame, car body, or the track-fixed ground).
//!
//! The GPU kernel is generated from this code (`engine::kernel`). Each body's y and ψ are measured from the track
//! centre line and tangent at that body's own station. The lower body sits a distance
//! `a` ahead of the upper one; on a curve of curvature κ (taken at the upper body) the
//! centre line at the lower body lies κa²/2 to the inside of the upper body's tangent
//! and is turned by κa, so the deflections are
//! Δy = y_l − y_u − a ψ_u + κ a²/2 and Δψ = ψ_l − ψ_u + κ a, with rates from d/dt κ = V dκ/ds.
//! Lateral springs act at the lower body's centre; the yaw stiffness of a stage is
//! 2 k_x d² (seed 002 eq 1: anti-yaw stiffness K_ψ = 2 K_x b², b the half span).

use super::real::Real;

/// One suspension stage of one connection, both sides together.
#[derive(Clone, Copy, Debug)]
pub struct Stage<R> {
    /// Lateral stiffness 2 k_y [N/m].
    pub ky: R,
    /// Lateral damping 2 c_y [N·s/m].
    pub cy: R,
    /// Yaw stiffness 2 k_x d² [N·m/rad].
    pub kpsi: R,
    /// Yaw damping 2 c_x d² [N·m·s/rad].
    pub cpsi: R,
}

/// Planar (lateral + yaw) state of one body.
#[derive(Clone, Copy, Debug)]
pub struct Planar<R> {
    /// Lateral displacement [m].
    pub y: R,
    /// Yaw angle [rad].
    pub psi: R,
    /// Lateral velocity [m/s].
    pub vy: R,
    /// Yaw rate [rad/s].
    pub vpsi: R,
}

/// Geometry of one connection.
#[derive(Clone, Copy, Debug)]
pub struct Mount<R> {
    /// Longitudinal offset a of the lower body ahead of the upper body [m].
    pub a: R,
    /// a²/2 [m²].
    pub half_a2: R,
}

/// The body a connection hangs from, with the track curvature at its station.
#[derive(Clone, Copy, Debug)]
pub struct Upper<R> {
    /// Its planar state.
    pub body: Planar<R>,
    /// Curvature at its station κ_u [1/m].
    pub kappa: R,
    /// Rate of that curvature V dκ/ds [1/(m·s)].
    pub kappa_rate: R,
}

/// Forces of one connection: (lateral force on lower, yaw moment on lower,
/// lateral force on upper, yaw moment on upper).
///
/// `upper` is `None` for the track-fixed ground (its state and curvature are zero, and
/// the reactions on it are not needed). Damping terms are evaluated only with
/// `damping`, curvature terms only with `track` (switches of the configuration):
/// skipping them is exact when their coefficients or inputs are zero.
#[inline(always)]
pub fn connection<R: Real>(
    s: &Stage<R>,
    m: &Mount<R>,
    lower: &Planar<R>,
    upper: Option<&Upper<R>>,
    damping: R::Flag,
    track: R::Flag,
) -> (R, R, R, R) {
    let _scope = R::scope("suspension::connection");
    let (dy, dvy, dpsi, dvpsi) = match upper {
        None => (lower.y, lower.vy, lower.psi, lower.vpsi),
        Some(u) => {
            let b = &u.body;
            let dy = lower.y - b.y - m.a * b.psi;
            let dpsi = lower.psi - b.psi;
            let dy = crate::choose!(R, track, dy + m.half_a2 * u.kappa, dy);
            let dpsi = crate::choose!(R, track, dpsi + m.a * u.kappa, dpsi);
            let (dvy, dvpsi) = crate::choose_with!(
                R,
                damping,
                {
                    let dvy = lower.vy - b.vy - m.a * b.vpsi;
                    let dvpsi = lower.vpsi - b.vpsi;
                    (
                        crate::choose!(R, track, dvy + m.half_a2 * u.kappa_rate, dvy),
                        crate::choose!(R, track, dvpsi + m.a * u.kappa_rate, dvpsi),
                    )
                },
                (lower.vy, lower.vpsi),
            );
            (dy, dvy, dpsi, dvpsi)
        }
    };
    let (f, mz) = crate::choose_with!(
        R,
        damping,
        (-(s.ky * dy + s.cy * dvy), -(s.kpsi * dpsi + s.cpsi * dvpsi)),
        (-(s.ky * dy), -(s.kpsi * dpsi)),
    );
    match upper {
        None => (f, mz, R::c(0.0), R::c(0.0)),
        Some(_) => (f, mz, -f, -mz - m.a * f),
    }
}
