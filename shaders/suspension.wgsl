// Mirrors src/physics/suspension.rs.
struct Planar { y: f32, psi: f32, vy: f32, vpsi: f32 }
struct Stage { ky: f32, cy: f32, kpsi: f32, cpsi: f32 }

// Returns (force on lower, moment on lower, force on upper, moment on upper).
fn connection(s: Stage, a: f32, half_a2: f32, lower: Planar, upper: Planar, kappa_u: f32, kappa_rate_u: f32) -> vec4<f32> {
    let dy = add(sub(sub(lower.y, upper.y), mul(a, upper.psi)), mul(half_a2, kappa_u));
    let dvy = add(sub(sub(lower.vy, upper.vy), mul(a, upper.vpsi)), mul(half_a2, kappa_rate_u));
    let dpsi = add(sub(lower.psi, upper.psi), mul(a, kappa_u));
    let dvpsi = add(sub(lower.vpsi, upper.vpsi), mul(a, kappa_rate_u));
    let f = -add(mul(s.ky, dy), mul(s.cy, dvy));
    let mz = -add(mul(s.kpsi, dpsi), mul(s.cpsi, dvpsi));
    return vec4<f32>(f, mz, -f, sub(-mz, mul(a, f)));
}
