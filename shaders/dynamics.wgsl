// Mirrors src/physics/dynamics.rs (rhs, rk4_step, clutch_modes_update) and the
// per-variant loop of src/engine/mod.rs (integrate_variant).

var<private> X: array<f32, 40>;
var<private> XS: array<f32, 40>;
var<private> K: array<f32, 40>;
var<private> SUM: array<f32, 40>;
var<private> MODES: array<f32, 4>;

fn planar(x: ptr<private, array<f32, 40>>, base: u32) -> Planar {
    return Planar((*x)[base], (*x)[base + 1u], (*x)[base + 2u], (*x)[base + 3u]);
}

fn ws_parent(i: u32) -> u32 {
    switch i {
        case 0u: { return U.ws_parent0; }
        case 1u: { return U.ws_parent1; }
        case 2u: { return U.ws_parent2; }
        default: { return U.ws_parent3; }
    }
}

fn fr_parent(j: u32) -> u32 {
    if (j == 0u) { return U.fr_parent0; }
    return U.fr_parent1;
}

// Curve inertia terms of one body: m (g cant - V^2 kappa) and I V^2 dkappa/ds.
fn curve_force(m: f32, tp: TrackPoint) -> f32 {
    return mul(m, sub(mul(V.g, tp.cant), mul(V.v2, tp.kappa)));
}
fn curve_moment(i: f32, tp: TrackPoint) -> f32 {
    return mul(i, mul(V.v2, tp.dkappa));
}

fn rhs(t: f32, x: ptr<private, array<f32, 40>>, dx: ptr<private, array<f32, 40>>, probe_on: bool) {
    let track = U.has_track != 0u;
    let s0 = mul(V.v, t);
    let ground = Planar(0.0, 0.0, 0.0, 0.0);
    let primary = Stage(V.p_ky, V.p_cy, V.p_kpsi, V.p_cpsi);
    let secondary = Stage(V.s_ky, V.s_cy, V.s_kpsi, V.s_cpsi);
    var f_fr = array<f32, 2>(0.0, 0.0);
    var m_fr = array<f32, 2>(0.0, 0.0);
    var f_cb = 0.0;
    var m_cb = 0.0;
    let cb_state = planar(x, CB_BASE);
    let cb_track = track_or_zero(s0);
    var cb_upper = Upper(cb_state, cb_track.kappa, 0.0);
    if (track) {
        cb_upper.kappa_rate = mul(V.v, cb_track.dkappa);
    }

    let none = Upper(ground, 0.0, 0.0);
    var fr_upper = array<Upper, 2>(none, none);
    for (var j = 0u; j < U.n_fr; j++) {
        let base = FR_BASE + j * 4u;
        let st = planar(x, base);
        let tp = track_or_zero(add(s0, V.x_fr[j]));
        fr_upper[j] = Upper(st, tp.kappa, 0.0);
        if (track) {
            fr_upper[j].kappa_rate = mul(V.v, tp.dkappa);
        }
        let on_carbody = fr_parent(j) == 3u;
        let c = connection(secondary, V.a_fr[j], V.ha2_fr[j], st, !on_carbody, cb_upper);
        f_fr[j] = add(f_fr[j], c.x);
        m_fr[j] = add(m_fr[j], c.y);
        if (track) {
            f_fr[j] = add(f_fr[j], curve_force(V.fr_m, tp));
            m_fr[j] = sub(m_fr[j], curve_moment(V.fr_i, tp));
        }
        if (on_carbody) {
            f_cb = add(f_cb, c.z);
            m_cb = add(m_cb, c.w);
        }
    }

    for (var i = 0u; i < U.n_ws; i++) {
        let base = i * WS_STRIDE;
        let st = planar(x, base);
        let tp = track_or_zero(add(s0, V.x_ws[i]));
        var w_l = 0.0;
        var w_r = 0.0;
        if (U.wheelset != 0u) {
            w_l = (*x)[base + 4u];
            w_r = (*x)[base + 5u];
        }
        var kin = Kinematics(st.y, st.psi, st.psi, st.vy, st.vy, st.vpsi, w_l, w_r, 0.0);
        if (track) {
            kin = Kinematics(
                sub(st.y, tp.y_irr),
                sub(st.psi, tp.dy_irr),
                st.psi,
                st.vy,
                sub(st.vy, mul(V.v, tp.dy_irr)),
                st.vpsi,
                w_l,
                w_r,
                tp.kappa,
            );
        }
        let c = wheelset_contact(kin);
        if (probe_on) {
            if (U.flange != 0u) {
                PROBE.q_l[i] = add(c.left.fy, sel_lt(0.0, kin.y_r, c.flange, 0.0));
                PROBE.q_r[i] = add(c.right.fy, sel_lt(kin.y_r, 0.0, c.flange, 0.0));
            } else {
                PROBE.q_l[i] = c.left.fy;
                PROBE.q_r[i] = c.right.fy;
            }
            PROBE.p_l[i] = frictional_power(c.left, c.creep.xi_x_l, c.creep);
            PROBE.p_r[i] = frictional_power(c.right, c.creep.xi_x_r, c.creep);
        }
        let parent = ws_parent(i);
        var upper = none;
        if (parent == 1u || parent == 2u) {
            upper = fr_upper[parent - 1u];
        } else if (parent == 3u) {
            upper = cb_upper;
        }
        let sp = connection(primary, V.a_ws[i], V.ha2_ws[i], st, parent == 0u, upper);
        // Batch runs have no active yaw torque: no input terms (Rust: u = None).
        if (parent == 1u || parent == 2u) {
            let j = parent - 1u;
            f_fr[j] = add(f_fr[j], sp.z);
            m_fr[j] = add(m_fr[j], sp.w);
        } else if (parent == 3u) {
            f_cb = add(f_cb, sp.z);
            m_cb = add(m_cb, sp.w);
        }
        var fy = add(c.fy, sp.x);
        var mz = add(c.mz, sp.y);
        if (track) {
            fy = add(fy, curve_force(V.ws_m, tp));
            mz = sub(mz, curve_moment(V.ws_i, tp));
        }
        (*dx)[base] = st.vy;
        (*dx)[base + 1u] = st.vpsi;
        (*dx)[base + 2u] = mul(fy, V.ws_inv_m);
        (*dx)[base + 3u] = mul(mz, V.ws_inv_i);
        if (U.wheelset == 0u) {
            (*dx)[base + 4u] = 0.0;
            (*dx)[base + 5u] = 0.0;
            (*dx)[base + 6u] = 0.0;
        } else if (U.wheelset == 1u) {
            (*dx)[base + 4u] = mul(c.torque_l, V.inv_i_wheel);
            (*dx)[base + 5u] = mul(c.torque_r, V.inv_i_wheel);
            (*dx)[base + 6u] = 0.0;
        } else {
            let cl = clutch_torque(MODES[i], (*x)[base + 6u], sub(w_l, w_r));
            (*dx)[base + 4u] = mul(sub(c.torque_l, cl.x), V.inv_i_wheel);
            (*dx)[base + 5u] = mul(add(c.torque_r, cl.x), V.inv_i_wheel);
            (*dx)[base + 6u] = cl.y;
        }
    }
    // Zero derivatives of unused slots. RK4 never reads them, but dropping these stores
    // (with the frame loop below bounded by U.n_fr) miscompared on lavapipe
    // (docs/consistency.md, "A miscompare the suite caught"): keep this form.
    for (var i = U.n_ws; i < MAX_WS; i++) {
        for (var k = 0u; k < WS_STRIDE; k++) {
            (*dx)[i * WS_STRIDE + k] = 0.0;
        }
    }
    for (var j = 0u; j < 2u; j++) {
        let base = FR_BASE + j * 4u;
        if (j < U.n_fr) {
            let st = fr_upper[j].body;
            (*dx)[base] = st.vy;
            (*dx)[base + 1u] = st.vpsi;
            (*dx)[base + 2u] = mul(f_fr[j], V.fr_inv_m);
            (*dx)[base + 3u] = mul(m_fr[j], V.fr_inv_i);
        } else {
            for (var k = 0u; k < 4u; k++) {
                (*dx)[base + k] = 0.0;
            }
        }
    }
    if (U.has_cb != 0u) {
        if (track) {
            f_cb = add(f_cb, curve_force(V.cb_m, cb_track));
            m_cb = sub(m_cb, curve_moment(V.cb_i, cb_track));
        }
        (*dx)[CB_BASE] = cb_state.vy;
        (*dx)[CB_BASE + 1u] = cb_state.vpsi;
        (*dx)[CB_BASE + 2u] = mul(f_cb, V.cb_inv_m);
        (*dx)[CB_BASE + 3u] = mul(m_cb, V.cb_inv_i);
    } else {
        for (var k = 0u; k < 4u; k++) {
            (*dx)[CB_BASE + k] = 0.0;
        }
    }
}

// Whether state slot n is one the configuration integrates: bit n of the host's
// Config::active_mask (y, yaw and their rates of each wheelset, its wheel spins unless
// solid, its clutch deflection if DCW; frame slots; car body). Other slots stay 0.
fn slot_used(n: u32) -> bool {
    if (n < 32u) {
        return ((U.active_lo >> n) & 1u) != 0u;
    }
    return ((U.active_hi >> (n - 32u)) & 1u) != 0u;
}

// Where step n lies among the verdict windows (Run::edge in src/engine/mod.rs): the
// first sample of a window (x) and the last (y).
fn window_edge(n: u32) -> vec2<bool> {
    let s0 = U.verdict_start;
    let len = U.verdict_len;
    if (len == 0u) {
        return vec2<bool>(false, false);
    }
    let first = n == 0u || (n > s0 && (n - s0) % len == 0u);
    let last = n + 1u >= s0 + len && (n + 1u - s0) % len == 0u;
    return vec2<bool>(first, last);
}

// One classical RK4 step n from time t (clutch modes held); the probe comes from the
// first stage, and the accumulators run right after it while X is still the state at
// the step's start. Running sum ((k1 + 2 k2) + 2 k3) + k4 as in the Rust.
fn rk4_step(n: u32, t: f32, in_window: bool) {
    rhs(t, &X, &K, true);
    let edge = window_edge(n);
    accumulate(&X, t, in_window, edge.x, edge.y);
    for (var n = 0u; n < N_STATE; n++) {
        if (slot_used(n)) {
            SUM[n] = K[n];
            XS[n] = add(X[n], mul(V.half_dt, K[n]));
        }
    }
    rhs(add(t, V.half_dt), &XS, &K, false);
    for (var n = 0u; n < N_STATE; n++) {
        if (slot_used(n)) {
            SUM[n] = add(SUM[n], mul(2.0, K[n]));
            XS[n] = add(X[n], mul(V.half_dt, K[n]));
        }
    }
    rhs(add(t, V.half_dt), &XS, &K, false);
    for (var n = 0u; n < N_STATE; n++) {
        if (slot_used(n)) {
            SUM[n] = add(SUM[n], mul(2.0, K[n]));
            XS[n] = add(X[n], mul(V.dt, K[n]));
        }
    }
    rhs(add(t, V.dt), &XS, &K, false);
    for (var n = 0u; n < N_STATE; n++) {
        if (slot_used(n)) {
            X[n] = add(X[n], mul(V.dt6, add(SUM[n], K[n])));
        }
    }
}

fn clutch_modes_update() {
    if (U.wheelset != 2u) { return; }
    for (var i = 0u; i < U.n_ws; i++) {
        let base = i * WS_STRIDE;
        let r = clutch_update(MODES[i], X[base + 6u], sub(X[base + 4u], X[base + 5u]));
        MODES[i] = r.x;
        X[base + 6u] = r.y;
    }
}

fn within_bounds() -> bool {
    var ok = true;
    for (var n = 0u; n < N_STATE; n++) {
        ok = ok && finite(X[n]);
    }
    for (var i = 0u; i < U.n_ws; i++) {
        ok = ok && (rabs(X[i * WS_STRIDE]) <= V.max_lateral);
    }
    return ok;
}

@compute @workgroup_size(64)
fn integrate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let tid = gid.x + gid.y * nwg.x * 64u;
    let n = U.n;
    if (tid >= n) { return; }
    if (status[2u * tid] != 0u) { return; }
    V = vehicles[tid];
    for (var k = 0u; k < N_STATE; k++) { X[k] = state[k * n + tid]; }
    for (var k = 0u; k < MAX_WS; k++) { MODES[k] = modes[k * n + tid]; }
    for (var k = 0u; k < N_ACCUM; k++) { ACC[k] = accum[k * n + tid]; }
    var diverged_at = 0u;
    for (var step = U.step0; step < U.step0 + U.nsteps; step++) {
        let t = mul(f32(step), V.dt);
        rk4_step(step, t, step >= U.window_start);
        clutch_modes_update();
        if (!within_bounds()) {
            diverged_at = step + 1u;
            break;
        }
    }
    for (var k = 0u; k < N_STATE; k++) { state[k * n + tid] = X[k]; }
    for (var k = 0u; k < MAX_WS; k++) { modes[k * n + tid] = MODES[k]; }
    for (var k = 0u; k < N_ACCUM; k++) { accum[k * n + tid] = ACC[k]; }
    if (diverged_at != 0u) {
        status[2u * tid] = 1u;
        status[2u * tid + 1u] = diverged_at;
    }
}
