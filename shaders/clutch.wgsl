// Mirrors src/physics/clutch.rs: the DCW stick-slip torque element.

// Returns (transmitted torque M, deflection rate e_dot) for the current mode.
fn clutch_torque(mode: f32, e: f32, dw: f32) -> vec2<f32> {
    let m_stick = add(mul(V.c_k, e), mul(V.c_d, dw));
    let m_slip = mul(mode, V.c_slip);
    let e_dot_slip = mul(sub(m_slip, mul(V.c_k, e)), V.c_inv_d);
    let stuck = mul(mode, mode);
    let m = sel_lt(stuck, 0.5, m_stick, m_slip);
    let e_dot = sel_lt(stuck, 0.5, dw, e_dot_slip);
    return vec2<f32>(m, e_dot);
}

// Mode switch between steps: returns (new mode, new e).
fn clutch_update(mode: f32, e: f32, dw: f32) -> vec2<f32> {
    let m_trial = add(mul(V.c_k, e), mul(V.c_d, dw));
    let direction = sel_lt(m_trial, 0.0, -1.0, 1.0);
    let cand = sel_lt(V.c_stick, rabs(m_trial), direction, 0.0);
    let e_dot_slip = mul(sub(mul(mode, V.c_slip), mul(V.c_k, e)), V.c_inv_d);
    let slip_rate = sub(dw, e_dot_slip);
    let still_slipping = sel_lt(0.0, mul(mode, slip_rate), mode, cand);
    let new_mode = sel_lt(mul(mode, mode), 0.5, cand, still_slipping);
    let relaxed = mul(mul(new_mode, V.c_slip), V.c_inv_k);
    let new_e = sel_lt(mul(mul(V.c_d_is_zero, new_mode), new_mode), 0.5, e, relaxed);
    return vec2<f32>(new_mode, new_e);
}
