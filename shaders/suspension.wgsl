// Mirrors src/physics/suspension.rs.
struct Planar { y: f32, psi: f32, vy: f32, vpsi: f32 }
struct Stage { ky: f32, cy: f32, kpsi: f32, cpsi: f32 }
// The body a connection hangs from and the curvature at its station (suspension.rs::Upper).
struct Upper { body: Planar, kappa: f32, kappa_rate: f32 }

// Returns (force on lower, moment on lower, force on upper, moment on upper).
// `on_ground`: the upper body is the track-fixed ground (Rust's `upper = None`).
fn connection(s: Stage, a: f32, half_a2: f32, lower: Planar, on_ground: bool, u: Upper) -> vec4<f32> {
    let damping = has_term(TERM_DAMPING);
    let track = U.has_track != 0u;
    var dy = lower.y;
    var dvy = lower.vy;
    var dpsi = lower.psi;
    var dvpsi = lower.vpsi;
    if (!on_ground) {
        dy = sub(sub(lower.y, u.body.y), mul(a, u.body.psi));
        dpsi = sub(lower.psi, u.body.psi);
        if (track) {
            dy = add(dy, mul(half_a2, u.kappa));
            dpsi = add(dpsi, mul(a, u.kappa));
        }
        if (damping) {
            dvy = sub(sub(dvy, u.body.vy), mul(a, u.body.vpsi));
            dvpsi = sub(dvpsi, u.body.vpsi);
            if (track) {
                dvy = add(dvy, mul(half_a2, u.kappa_rate));
                dvpsi = add(dvpsi, mul(a, u.kappa_rate));
            }
        }
    }
    var f: f32;
    var mz: f32;
    if (damping) {
        f = -add(mul(s.ky, dy), mul(s.cy, dvy));
        mz = -add(mul(s.kpsi, dpsi), mul(s.cpsi, dvpsi));
    } else {
        f = -mul(s.ky, dy);
        mz = -mul(s.kpsi, dpsi);
    }
    if (on_ground) {
        return vec4<f32>(f, mz, 0.0, 0.0);
    }
    return vec4<f32>(f, mz, -f, sub(-mz, mul(a, f)));
}
