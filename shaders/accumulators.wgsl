// Mirrors src/physics/accumulators.rs. Flat layout: peak_y, sumsq_y, max_dw, max_q,
// max_qp, energy_l, energy_r (4 each), then t_cross, above, n_window.
struct Probe { q_l: array<f32, 4>, q_r: array<f32, 4>, p_l: array<f32, 4>, p_r: array<f32, 4> }

var<private> ACC: array<f32, 31>;
var<private> PROBE: Probe;

fn accumulate(x: ptr<private, array<f32, 40>>, t: f32, in_window: bool) {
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
}
