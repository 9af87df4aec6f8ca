//! Per-variant running accumulators, updated once per step inside the integration loop
//! so that a sweep never downloads time histories. Mirrors `shaders/accumulators.wgsl`.
//!
//! Every quantity is taken at the start of each step (the state and the contact forces
//! of RK4's first stage, see [`super::dynamics::Probe`]); windowed quantities only over
//! steps `n ≥ window_start`.

use super::dynamics::Probe;
use super::real::Real;
use super::vehicle::{ws, Shape, Vehicle, MAX_WS, N_STATE, WS_STRIDE};

/// Running accumulators of one variant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accum<R> {
    /// Peak |y| of each wheelset over the window [m].
    pub peak_y: [R; MAX_WS],
    /// Σ y² of each wheelset over the window [m²] (RMS = sqrt(Σ / n_window)).
    pub sumsq_y: [R; MAX_WS],
    /// Largest |ω_L − ω_R| of each wheelset [rad/s].
    pub max_dw: [R; MAX_WS],
    /// Largest lateral rail force on either wheel of each wheelset, |Q| [N].
    pub max_q: [R; MAX_WS],
    /// Largest |Q| / P with P = W/2 the static wheel load [1].
    pub max_qp: [R; MAX_WS],
    /// Frictional energy dissipated in each left wheel's contact, Σ P h [J].
    pub energy_l: [R; MAX_WS],
    /// The same for each right wheel [J].
    pub energy_r: [R; MAX_WS],
    /// Time of the last crossing of the threshold by max |y| over the wheelsets [s] (−1: never).
    pub t_cross: R,
    /// 1 while max |y| is above the threshold, else 0.
    pub above: R,
    /// Number of steps in the window.
    pub n_window: R,
}

impl<R: Real> Accum<R> {
    /// Initial values: t_cross = −1, all else 0 (`above` = 0: a first step above the
    /// threshold counts as a crossing at t = 0).
    pub fn new() -> Self {
        let z = [R::c(0.0); MAX_WS];
        Accum {
            peak_y: z,
            sumsq_y: z,
            max_dw: z,
            max_q: z,
            max_qp: z,
            energy_l: z,
            energy_r: z,
            t_cross: R::c(-1.0),
            above: R::c(0.0),
            n_window: R::c(0.0),
        }
    }
}

impl<R: Real> Default for Accum<R> {
    fn default() -> Self {
        Self::new()
    }
}

/// Number of accumulator scalars in the flat layout of [`Accum::to_flat`].
pub const N_ACCUM: usize = 7 * MAX_WS + 3;

impl<R: Real> Accum<R> {
    /// Flat layout: peak_y, sumsq_y, max_dw, max_q, max_qp, energy_l, energy_r (4 each),
    /// then t_cross, above, n_window. The GPU buffers use the same order.
    pub fn to_flat(&self) -> [R; N_ACCUM] {
        let mut out = [R::c(0.0); N_ACCUM];
        let groups = [
            &self.peak_y,
            &self.sumsq_y,
            &self.max_dw,
            &self.max_q,
            &self.max_qp,
            &self.energy_l,
            &self.energy_r,
        ];
        for (g, arr) in groups.iter().enumerate() {
            out[g * MAX_WS..(g + 1) * MAX_WS].copy_from_slice(&arr[..]);
        }
        out[7 * MAX_WS] = self.t_cross;
        out[7 * MAX_WS + 1] = self.above;
        out[7 * MAX_WS + 2] = self.n_window;
        out
    }
}

/// Names and units of the flat accumulator entries.
pub fn accum_names() -> Vec<(String, &'static str)> {
    let mut out = Vec::new();
    for (name, unit) in [
        ("peak_y", "m"),
        ("sumsq_y", "m^2"),
        ("max_dw", "rad/s"),
        ("max_q", "N"),
        ("max_qp", "1"),
        ("energy_l", "J"),
        ("energy_r", "J"),
    ] {
        for i in 0..MAX_WS {
            out.push((format!("ws{}.{name}", i + 1), unit));
        }
    }
    out.push(("t_cross".into(), "s"));
    out.push(("above".into(), "1"));
    out.push(("n_window".into(), "1"));
    out
}

/// Updates the accumulators with the state at time `t` (start of a step of length `dt`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn accumulate<R: Real, S: Shape>(
    a: &mut Accum<R>,
    veh: &Vehicle<R>,
    shape: S,
    x: &[R; N_STATE],
    p: &Probe<R>,
    t: R,
    in_window: bool,
    threshold: R,
) {
    let zero = R::c(0.0);
    let one = R::c(1.0);
    let dt = veh.step.dt;
    let cfg = shape.config();
    let mut worst = zero;
    unrolled!(S, i in [0, 1, 2, 3] < cfg.n_ws() => {
        let base = i * WS_STRIDE;
        let y = x[base + ws::Y];
        let ay = y.abs();
        worst = worst.max(ay);
        if in_window {
            a.peak_y[i] = a.peak_y[i].max(ay);
            a.sumsq_y[i] = a.sumsq_y[i] + y * y;
        }
        if cfg.has_spin() {
            // A solid axle has no spin states: its max_dw stays 0.
            let dw = (x[base + ws::WL] - x[base + ws::WR]).abs();
            a.max_dw[i] = a.max_dw[i].max(dw);
        }
        let q = p.q_l[i].abs().max(p.q_r[i].abs());
        a.max_q[i] = a.max_q[i].max(q);
        a.max_qp[i] = a.max_qp[i].max(q * veh.inv_wheel_load);
        a.energy_l[i] = a.energy_l[i] + p.p_l[i] * dt;
        a.energy_r[i] = a.energy_r[i] + p.p_r[i] * dt;
    });
    let now_above = R::select_lt(threshold, worst, one, zero);
    let change = now_above - a.above;
    a.t_cross = R::select_lt(change * change, R::c(0.5), a.t_cross, t);
    a.above = now_above;
    if in_window {
        a.n_window = a.n_window + one;
    }
}
