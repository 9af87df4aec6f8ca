//! Linear spring–damper connections between a lower body (wheelset or frame) and the
//! upper body it hangs from (frame, car body, or the track-fixed ground).
//!
//! Mirrors `shaders/suspension.wgsl`. Each body's y and ψ are measured from the track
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

/// Forces of one connection: (lateral force on lower, yaw moment on lower,
/// lateral force on upper, yaw moment on upper).
#[inline(always)]
pub fn connection<R: Real>(
    s: &Stage<R>,
    m: &Mount<R>,
    lower: &Planar<R>,
    upper: &Planar<R>,
    kappa_u: R,
    kappa_rate_u: R,
) -> (R, R, R, R) {
    let dy = lower.y - upper.y - m.a * upper.psi + m.half_a2 * kappa_u;
    let dvy = lower.vy - upper.vy - m.a * upper.vpsi + m.half_a2 * kappa_rate_u;
    let dpsi = lower.psi - upper.psi + m.a * kappa_u;
    let dvpsi = lower.vpsi - upper.vpsi + m.a * kappa_rate_u;
    let f = -(s.ky * dy + s.cy * dvy);
    let mz = -(s.kpsi * dpsi + s.cpsi * dvpsi);
    (f, mz, -f, -mz - m.a * f)
}
