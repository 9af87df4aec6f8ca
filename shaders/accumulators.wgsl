// Mirrors src/physics/accumulators.rs. Flat layout: peak_y, sumsq_y, max_dw, max_q,
// max_qp, energy_l, energy_r (4 each), then t_cross (28), above (29), n_window (30),
// then the verdict windows: osc_max (31..34), osc_min (35..38), amp (39..41, oldest
// first), turns (42..44), turn_count (45), vy_sign (46), t_first_turn (47),
// t_last_turn (48), turn_span (49).
struct Probe { q_l: array<f32, 4>, q_r: array<f32, 4>, p_l: array<f32, 4>, p_r: array<f32, 4> }

var<private> ACC: array<f32, 50>;
var<private> PROBE: Probe;

fn accumulate(x: ptr<private, array<f32, 40>>, t: f32, in_window: bool, first: bool, last: bool) {
    let dt = V.dt;
    var worst = 0.0;
    for (var i = 0u; i < U.n_ws; i++) {
        let base = i * WS_STRIDE;
        let y = (*x)[base];
        let ay = rabs(y);
        worst = rmax(worst, ay);
        if (in_window) {
            ACC[i] = rmax(ACC[i], ay);
            ACC[4u + i] = add(ACC[4u + i], mul(y, y));
        }
        if (first) {
            ACC[31u + i] = y;
            ACC[35u + i] = y;
        } else {
            ACC[31u + i] = rmax(ACC[31u + i], y);
            ACC[35u + i] = rmin(ACC[35u + i], y);
        }
        if (U.wheelset != 0u) {
            let dw = rabs(sub((*x)[base + 4u], (*x)[base + 5u]));
            ACC[8u + i] = rmax(ACC[8u + i], dw);
        }
        let qv = rmax(rabs(PROBE.q_l[i]), rabs(PROBE.q_r[i]));
        ACC[12u + i] = rmax(ACC[12u + i], qv);
        ACC[16u + i] = rmax(ACC[16u + i], mul(qv, V.inv_wheel_load));
        ACC[20u + i] = add(ACC[20u + i], mul(PROBE.p_l[i], dt));
        ACC[24u + i] = add(ACC[24u + i], mul(PROBE.p_r[i], dt));
    }
    let now_above = sel_lt(U.threshold, worst, 1.0, 0.0);
    let change = sub(now_above, ACC[29]);
    ACC[28] = sel_lt(mul(change, change), 0.5, ACC[28], t);
    ACC[29] = now_above;
    if (in_window) {
        ACC[30] = add(ACC[30], 1.0);
    }
    // Sign changes of wheelset 1's lateral velocity.
    let sgn = sel_lt((*x)[2], 0.0, 1.0, 0.0);
    let d = sub(sgn, ACC[46]);
    var count = ACC[45];
    if (first) {
        count = 0.0;
    }
    let turned = mul(d, d);
    let opens = sel_lt(count, 0.5, turned, 0.0);
    ACC[47] = sel_lt(0.5, opens, t, ACC[47]);
    ACC[48] = sel_lt(0.5, turned, t, ACC[48]);
    ACC[45] = add(count, turned);
    ACC[46] = sgn;
    if (last) {
        var amp = 0.0;
        for (var i = 0u; i < U.n_ws; i++) {
            amp = rmax(amp, sub(ACC[31u + i], ACC[35u + i]));
        }
        ACC[39] = ACC[40];
        ACC[40] = ACC[41];
        ACC[41] = mul(amp, 0.5);
        ACC[42] = ACC[43];
        ACC[43] = ACC[44];
        ACC[44] = ACC[45];
        ACC[49] = sub(ACC[48], ACC[47]);
    }
}
