// Mirrors src/physics/track.rs function for function.
struct TrackPoint { kappa: f32, dkappa: f32, cant: f32, y_irr: f32, dy_irr: f32 }

fn curve_ramp(s: f32) -> vec2<f32> {
    var r = sel_lt(s, V.s_entry, 0.0, mul(sub(s, V.s_entry), V.inv_l_entry));
    var dr = sel_lt(s, V.s_entry, 0.0, V.inv_l_entry);
    r = sel_lt(s, V.s_arc, r, 1.0);
    dr = sel_lt(s, V.s_arc, dr, 0.0);
    r = sel_lt(s, V.s_exit, r, mul(sub(V.s_end, s), V.inv_l_exit));
    dr = sel_lt(s, V.s_exit, dr, -V.inv_l_exit);
    r = sel_lt(s, V.s_end, r, 0.0);
    dr = sel_lt(s, V.s_end, dr, 0.0);
    return vec2<f32>(r, dr);
}

fn irregularity(s: f32) -> vec2<f32> {
    let u = mul(sub(s, V.irr_start), V.irr_inv_len);
    let w = mul(u, sub(1.0, u));
    let y = mul(mul(V.irr_amp16, w), w);
    let dy = mul(mul(V.irr_slope32, w), sub(1.0, add(u, u)));
    let inside_lo = sel_lt(u, 0.0, 0.0, 1.0);
    let inside = sel_lt(u, 1.0, inside_lo, 0.0);
    return vec2<f32>(mul(y, inside), mul(dy, inside));
}

// Mirrors the `track` closure of src/physics/dynamics.rs: without track input every
// term is zero and is not evaluated.
fn track_or_zero(s: f32) -> TrackPoint {
    if (U.has_track == 0u) {
        return TrackPoint(0.0, 0.0, 0.0, 0.0, 0.0);
    }
    return track_at(s);
}

fn track_at(s: f32) -> TrackPoint {
    let rr = curve_ramp(s);
    let irr = irregularity(s);
    return TrackPoint(mul(V.kappa0, rr.x), mul(V.kappa0, rr.y), mul(V.cant0, rr.x), irr.x, irr.y);
}
