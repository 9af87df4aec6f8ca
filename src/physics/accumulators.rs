//! Per-variant running accumulators, updated once per step inside the integration loop
//! so that a sweep never downloads time histories. The GPU kernel is generated from this code
//! (`engine::kernel`).
//!
//! Every quantity is taken at the start of each step (the state and the contact forces
//! of RK4's first stage, see [`super::dynamics::Probe`]); windowed quantities only over
//! steps `n ≥ window_start`.
//!
//! The stability verdict ([`crate::verdict`]) needs the growth of the oscillation, not
//! its size: the run is cut into [`crate::verdict::WINDOWS`] equal verdict windows, and
//! for each the accumulators keep every wheelset's largest and smallest y (the
//! oscillation amplitude is half the peak-to-peak, so a steady curving offset does not
//! count) and the number of sign changes of wheelset 1's lateral velocity (two per
//! period of the motion). The last [`KEPT_WINDOWS`] windows' values are kept, oldest
//! first.

use super::dynamics::Probe;
use super::real::Real;
use super::vehicle::{ws, Shape, Vehicle, MAX_WS, N_STATE, WS_STRIDE};

/// Completed verdict windows whose amplitude and sign-change count are kept: the
/// verdict reads a trend only where it holds over each of the last `KEPT_WINDOWS − 1`
/// window pairs ([`crate::verdict`]; why four pairs and not one or two: docs/reliability.md,
/// "Irregular oscillations").
pub const KEPT_WINDOWS: usize = 5;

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
    /// Largest derailment quotient Y/Q of either wheel of each wheelset: its lateral
    /// rail force over its vertical load, Q = P q with P = W/2 the static wheel load
    /// and q the load transfer of curves (1 without) [1].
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
    /// Largest y of each wheelset in the current verdict window [m].
    pub osc_max: [R; MAX_WS],
    /// Smallest y of each wheelset in the current verdict window [m].
    pub osc_min: [R; MAX_WS],
    /// Oscillation amplitude of the last [`KEPT_WINDOWS`] completed verdict windows,
    /// oldest first: half the peak-to-peak y, largest over the wheelsets [m].
    pub amp: [R; KEPT_WINDOWS],
    /// Sign changes of wheelset 1's lateral velocity in the last [`KEPT_WINDOWS`]
    /// completed verdict windows, oldest first.
    pub turns: [R; KEPT_WINDOWS],
    /// Sign changes of wheelset 1's lateral velocity so far in the current window.
    pub turn_count: R,
    /// 1 while wheelset 1's lateral velocity is negative, else 0.
    pub vy_sign: R,
    /// Time of the first sign change in the current verdict window [s].
    pub t_first_turn: R,
    /// Time of the latest sign change in the current verdict window [s].
    pub t_last_turn: R,
    /// Time from the first to the last sign change in the last completed window [s]
    /// (with the last entry of `turns`, the frequency: (turns − 1) / (2 span)).
    pub turn_span: R,
    /// Largest wheel-load reduction ΔQ/P = 1 − Q/P of either wheel of each wheelset [1]
    /// (0 without load transfer).
    pub max_unload: [R; MAX_WS],
    /// Steps with each wheelset on the circular arc of the curve (its own station
    /// between `s_arc` and `s_exit`): the steady-curve window of `curving` [1].
    pub arc_n: [R; MAX_WS],
    /// Σ frictional power of each left wheel over its arc steps [W].
    pub arc_power_l: [R; MAX_WS],
    /// The same for each right wheel [W].
    pub arc_power_r: [R; MAX_WS],
    /// Σ load ratio Q/P of each left wheel over its arc steps [1].
    pub arc_load_l: [R; MAX_WS],
    /// The same for each right wheel [1].
    pub arc_load_r: [R; MAX_WS],
    /// Σ wheelset lateral force on the rails H = Y_L + Y_R over its arc steps [N].
    pub arc_h: [R; MAX_WS],
    /// Σ wheelset yaw angle relative to the track (the attack angle) over its arc
    /// steps [rad].
    pub arc_psi: [R; MAX_WS],
    /// Largest track-shifting force |ΣY| = |Y_L + Y_R| of each wheelset [N].
    pub max_sum_y: [R; MAX_WS],
    /// Largest |attack angle| of each wheelset [rad].
    pub max_psi: [R; MAX_WS],
    /// |Attack angle| of each wheelset at the step of its largest Y/Q (`max_qp`), for
    /// the flange-climb coefficient K_s evaluated there [rad].
    pub psi_at_qp: [R; MAX_WS],
    /// Steps with each wheelset's clutch slipping (DCW; 0 otherwise) [1].
    pub slip_n: [R; MAX_WS],
    /// Largest |active yaw control torque| on each wheelset (0 without control) [N·m].
    pub max_control: [R; MAX_WS],
    /// Σ control torque² of each wheelset over every step [N²·m²] (RMS = sqrt(Σ / steps)).
    pub sumsq_control: [R; MAX_WS],
    /// Σ contact point position on each left wheel over its arc steps (from the taping
    /// line, positive toward the field side, [`super::contact::WheelsetContact::pos_l`]) [m].
    pub arc_pos_l: [R; MAX_WS],
    /// The same for each right wheel [m].
    pub arc_pos_r: [R; MAX_WS],
}

/// The per-wheelset groups after `max_unload` (curving, then control), in flat order
/// (name, unit).
const CURVE_GROUPS: [(&str, &str); 15] = [
    ("arc_n", "1"),
    ("arc_power_l", "W"),
    ("arc_power_r", "W"),
    ("arc_load_l", "1"),
    ("arc_load_r", "1"),
    ("arc_h", "N"),
    ("arc_psi", "rad"),
    ("max_sum_y", "N"),
    ("max_psi", "rad"),
    ("psi_at_qp", "rad"),
    ("slip_n", "1"),
    ("max_control", "N*m"),
    ("sumsq_control", "N^2*m^2"),
    ("arc_pos_l", "m"),
    ("arc_pos_r", "m"),
];

/// Where a step lies among the verdict windows (the same for every variant of a run).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct WindowEdge {
    /// The step's sample is the first of a verdict window: the window's extremes start
    /// from it and its sign-change count from zero.
    pub first: bool,
    /// The step's sample is the last of a verdict window: the window is closed after it.
    pub last: bool,
}

/// Where a step lies, as flags of the scalar type (the same for every variant at a
/// step: `bool` for numbers and lanes, named conditions for the shader generator).
#[derive(Clone, Copy, Debug)]
pub struct StepFlags<F> {
    /// The step is in the metrics window (peak, RMS).
    pub in_window: F,
    /// [`WindowEdge::first`].
    pub first: F,
    /// [`WindowEdge::last`].
    pub last: F,
}

impl StepFlags<bool> {
    /// The flags of step `n` (in the metrics window from `window_start`, at `edge`).
    pub fn new(in_window: bool, edge: WindowEdge) -> Self {
        StepFlags {
            in_window,
            first: edge.first,
            last: edge.last,
        }
    }

    /// The same flags as another flag type (e.g. [`Real::flag`]).
    #[inline(always)]
    pub fn map<F>(self, f: impl Fn(bool) -> F) -> StepFlags<F> {
        StepFlags {
            in_window: f(self.in_window),
            first: f(self.first),
            last: f(self.last),
        }
    }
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
            osc_max: z,
            osc_min: z,
            amp: [R::c(0.0); KEPT_WINDOWS],
            turns: [R::c(0.0); KEPT_WINDOWS],
            turn_count: R::c(0.0),
            vy_sign: R::c(0.0),
            t_first_turn: R::c(0.0),
            t_last_turn: R::c(0.0),
            turn_span: R::c(0.0),
            max_unload: z,
            arc_n: z,
            arc_power_l: z,
            arc_power_r: z,
            arc_load_l: z,
            arc_load_r: z,
            arc_h: z,
            arc_psi: z,
            max_sum_y: z,
            max_psi: z,
            psi_at_qp: z,
            slip_n: z,
            max_control: z,
            sumsq_control: z,
            arc_pos_l: z,
            arc_pos_r: z,
        }
    }

    /// The per-wheelset groups after `max_unload`, in flat order ([`CURVE_GROUPS`]).
    fn curve_groups(&self) -> [&[R; MAX_WS]; 15] {
        [
            &self.arc_n,
            &self.arc_power_l,
            &self.arc_power_r,
            &self.arc_load_l,
            &self.arc_load_r,
            &self.arc_h,
            &self.arc_psi,
            &self.max_sum_y,
            &self.max_psi,
            &self.psi_at_qp,
            &self.slip_n,
            &self.max_control,
            &self.sumsq_control,
            &self.arc_pos_l,
            &self.arc_pos_r,
        ]
    }
}

impl<R: Real> Default for Accum<R> {
    fn default() -> Self {
        Self::new()
    }
}

/// Number of accumulator scalars in the flat layout of [`Accum::to_flat`].
pub const N_ACCUM: usize = 25 * MAX_WS + 3 + 2 * KEPT_WINDOWS + 5;

/// Offsets of the groups in the flat layout of [`Accum::to_flat`] (one per wheelset
/// where the group has [`MAX_WS`] entries).
pub mod flat {
    use super::{KEPT_WINDOWS, MAX_WS};
    /// Peak |y| over the metrics window.
    pub const PEAK_Y: usize = 0;
    /// Σ y² over the metrics window.
    pub const SUMSQ_Y: usize = MAX_WS;
    /// Largest |ω_L − ω_R|.
    pub const MAX_DW: usize = 2 * MAX_WS;
    /// Largest |Q|.
    pub const MAX_Q: usize = 3 * MAX_WS;
    /// Largest |Q| / P.
    pub const MAX_QP: usize = 4 * MAX_WS;
    /// Frictional energy, left wheels.
    pub const ENERGY_L: usize = 5 * MAX_WS;
    /// Frictional energy, right wheels.
    pub const ENERGY_R: usize = 6 * MAX_WS;
    /// Last threshold crossing time.
    pub const T_CROSS: usize = 7 * MAX_WS;
    /// Above-threshold flag.
    pub const ABOVE: usize = 7 * MAX_WS + 1;
    /// Steps in the metrics window.
    pub const N_WINDOW: usize = 7 * MAX_WS + 2;
    /// Largest y in the current verdict window.
    pub const OSC_MAX: usize = 7 * MAX_WS + 3;
    /// Smallest y in the current verdict window.
    pub const OSC_MIN: usize = 8 * MAX_WS + 3;
    /// Amplitudes of the last [`KEPT_WINDOWS`] verdict windows, oldest first.
    pub const AMP: usize = 9 * MAX_WS + 3;
    /// Sign changes of wheelset 1's lateral velocity in the last [`KEPT_WINDOWS`]
    /// windows, oldest first.
    pub const TURNS: usize = AMP + KEPT_WINDOWS;
    /// Sign changes in the current window.
    pub const TURN_COUNT: usize = TURNS + KEPT_WINDOWS;
    /// Sign of wheelset 1's lateral velocity at the last sample.
    pub const VY_SIGN: usize = TURN_COUNT + 1;
    /// Time of the first sign change in the current window.
    pub const T_FIRST_TURN: usize = TURN_COUNT + 2;
    /// Time of the latest sign change in the current window.
    pub const T_LAST_TURN: usize = TURN_COUNT + 3;
    /// First-to-last sign change span of the last completed window.
    pub const TURN_SPAN: usize = TURN_COUNT + 4;
    /// Largest wheel-load reduction ΔQ/P.
    pub const MAX_UNLOAD: usize = TURN_COUNT + 5;
    /// Steps on the arc.
    pub const ARC_N: usize = MAX_UNLOAD + MAX_WS;
    /// Σ frictional power on the arc, left wheels.
    pub const ARC_POWER_L: usize = MAX_UNLOAD + 2 * MAX_WS;
    /// Σ frictional power on the arc, right wheels.
    pub const ARC_POWER_R: usize = MAX_UNLOAD + 3 * MAX_WS;
    /// Σ load ratio on the arc, left wheels.
    pub const ARC_LOAD_L: usize = MAX_UNLOAD + 4 * MAX_WS;
    /// Σ load ratio on the arc, right wheels.
    pub const ARC_LOAD_R: usize = MAX_UNLOAD + 5 * MAX_WS;
    /// Σ wheelset lateral force on the arc.
    pub const ARC_H: usize = MAX_UNLOAD + 6 * MAX_WS;
    /// Σ attack angle on the arc.
    pub const ARC_PSI: usize = MAX_UNLOAD + 7 * MAX_WS;
    /// Largest track-shifting force.
    pub const MAX_SUM_Y: usize = MAX_UNLOAD + 8 * MAX_WS;
    /// Largest |attack angle|.
    pub const MAX_PSI: usize = MAX_UNLOAD + 9 * MAX_WS;
    /// |Attack angle| at the largest Y/Q.
    pub const PSI_AT_QP: usize = MAX_UNLOAD + 10 * MAX_WS;
    /// Steps with the clutch slipping.
    pub const SLIP_N: usize = MAX_UNLOAD + 11 * MAX_WS;
    /// Largest |control torque|.
    pub const MAX_CONTROL: usize = MAX_UNLOAD + 12 * MAX_WS;
    /// Σ control torque².
    pub const SUMSQ_CONTROL: usize = MAX_UNLOAD + 13 * MAX_WS;
    /// Σ contact point position on the arc, left wheels.
    pub const ARC_POS_L: usize = MAX_UNLOAD + 14 * MAX_WS;
    /// Σ contact point position on the arc, right wheels.
    pub const ARC_POS_R: usize = MAX_UNLOAD + 15 * MAX_WS;
}

impl<R: Real> Accum<R> {
    /// Flat layout: peak_y, sumsq_y, max_dw, max_q, max_qp, energy_l, energy_r (4 each),
    /// then t_cross, above, n_window, then osc_max, osc_min (4 each), amp, turns
    /// ([`KEPT_WINDOWS`] each),
    /// turn_count, vy_sign, t_first_turn, t_last_turn, turn_span, then max_unload and
    /// the curving groups arc_n … slip_n (4 each, [`CURVE_GROUPS`]) (offsets in [`flat`]).
    /// The GPU buffers use the same order.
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
        out[flat::T_CROSS] = self.t_cross;
        out[flat::ABOVE] = self.above;
        out[flat::N_WINDOW] = self.n_window;
        out[flat::OSC_MAX..flat::OSC_MAX + MAX_WS].copy_from_slice(&self.osc_max);
        out[flat::OSC_MIN..flat::OSC_MIN + MAX_WS].copy_from_slice(&self.osc_min);
        out[flat::AMP..flat::AMP + KEPT_WINDOWS].copy_from_slice(&self.amp);
        out[flat::TURNS..flat::TURNS + KEPT_WINDOWS].copy_from_slice(&self.turns);
        out[flat::TURN_COUNT] = self.turn_count;
        out[flat::VY_SIGN] = self.vy_sign;
        out[flat::T_FIRST_TURN] = self.t_first_turn;
        out[flat::T_LAST_TURN] = self.t_last_turn;
        out[flat::TURN_SPAN] = self.turn_span;
        out[flat::MAX_UNLOAD..flat::MAX_UNLOAD + MAX_WS].copy_from_slice(&self.max_unload);
        for (g, arr) in self.curve_groups().iter().enumerate() {
            let at = flat::ARC_N + g * MAX_WS;
            out[at..at + MAX_WS].copy_from_slice(&arr[..]);
        }
        out
    }
}

impl<R: Real> Accum<R> {
    /// The inverse of [`Accum::to_flat`].
    pub fn from_flat(f: &[R; N_ACCUM]) -> Self {
        fn take<R: Copy, const N: usize>(f: &[R], base: usize) -> [R; N] {
            std::array::from_fn(|i| f[base + i])
        }
        let g = |base| take::<R, MAX_WS>(f, base);
        let kept = |base| take::<R, KEPT_WINDOWS>(f, base);
        Accum {
            peak_y: g(flat::PEAK_Y),
            sumsq_y: g(flat::SUMSQ_Y),
            max_dw: g(flat::MAX_DW),
            max_q: g(flat::MAX_Q),
            max_qp: g(flat::MAX_QP),
            energy_l: g(flat::ENERGY_L),
            energy_r: g(flat::ENERGY_R),
            t_cross: f[flat::T_CROSS],
            above: f[flat::ABOVE],
            n_window: f[flat::N_WINDOW],
            osc_max: g(flat::OSC_MAX),
            osc_min: g(flat::OSC_MIN),
            amp: kept(flat::AMP),
            turns: kept(flat::TURNS),
            turn_count: f[flat::TURN_COUNT],
            vy_sign: f[flat::VY_SIGN],
            t_first_turn: f[flat::T_FIRST_TURN],
            t_last_turn: f[flat::T_LAST_TURN],
            turn_span: f[flat::TURN_SPAN],
            max_unload: g(flat::MAX_UNLOAD),
            arc_n: g(flat::ARC_N),
            arc_power_l: g(flat::ARC_POWER_L),
            arc_power_r: g(flat::ARC_POWER_R),
            arc_load_l: g(flat::ARC_LOAD_L),
            arc_load_r: g(flat::ARC_LOAD_R),
            arc_h: g(flat::ARC_H),
            arc_psi: g(flat::ARC_PSI),
            max_sum_y: g(flat::MAX_SUM_Y),
            max_psi: g(flat::MAX_PSI),
            psi_at_qp: g(flat::PSI_AT_QP),
            slip_n: g(flat::SLIP_N),
            max_control: g(flat::MAX_CONTROL),
            sumsq_control: g(flat::SUMSQ_CONTROL),
            arc_pos_l: g(flat::ARC_POS_L),
            arc_pos_r: g(flat::ARC_POS_R),
        }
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
    for (name, unit) in [("osc_max", "m"), ("osc_min", "m")] {
        for i in 0..MAX_WS {
            out.push((format!("ws{}.{name}", i + 1), unit));
        }
    }
    for k in 0..KEPT_WINDOWS {
        out.push((format!("amp[{k}]"), "m"));
    }
    for k in 0..KEPT_WINDOWS {
        out.push((format!("turns[{k}]"), "1"));
    }
    out.push(("turn_count".into(), "1"));
    out.push(("vy_sign".into(), "1"));
    out.push(("t_first_turn".into(), "s"));
    out.push(("t_last_turn".into(), "s"));
    out.push(("turn_span".into(), "s"));
    for i in 0..MAX_WS {
        out.push((format!("ws{}.max_unload", i + 1), "1"));
    }
    for (name, unit) in CURVE_GROUPS {
        for i in 0..MAX_WS {
            out.push((format!("ws{}.{name}", i + 1), unit));
        }
    }
    debug_assert_eq!(out.len(), N_ACCUM);
    out
}

/// Updates the accumulators with the state at time `t` (start of a step of length `dt`);
/// `flags` say whether the step is in the metrics window and where it lies among the
/// verdict windows.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn accumulate<R: Real, S: Shape>(
    a: &mut Accum<R>,
    veh: &Vehicle<R>,
    shape: S,
    x: &[R; N_STATE],
    p: &Probe<R>,
    t: R,
    flags: StepFlags<R::Flag>,
    threshold: R,
) {
    let _scope = R::scope("accumulators::accumulate");
    let zero = R::c(0.0);
    let one = R::c(1.0);
    let dt = veh.step.dt;
    let cfg = shape.config();
    let sw = cfg.switches::<R>();
    let (lt, control) = (sw.load_transfer, sw.control);
    let StepFlags {
        in_window,
        first,
        last,
    } = flags;
    let mut worst = zero;
    unrolled!(S, i in [0, 1, 2, 3] < cfg.n_ws() => {
        let base = i * WS_STRIDE;
        let y = x[base + ws::Y];
        let ay = y.abs();
        worst = worst.max(ay);
        a.peak_y[i] = crate::choose!(R, in_window, a.peak_y[i].max(ay), a.peak_y[i]);
        a.sumsq_y[i] = crate::choose!(R, in_window, a.sumsq_y[i] + y * y, a.sumsq_y[i]);
        a.osc_max[i] = crate::choose!(R, first, y, a.osc_max[i].max(y));
        a.osc_min[i] = crate::choose!(R, first, y, a.osc_min[i].min(y));
        if cfg.has_spin() {
            // A solid axle has no spin states: its max_dw stays 0.
            let dw = (x[base + ws::WL] - x[base + ws::WR]).abs();
            a.max_dw[i] = a.max_dw[i].max(dw);
        }
        let q = p.q_l[i].abs().max(p.q_r[i].abs());
        a.max_q[i] = a.max_q[i].max(q);
        // Attack angle: the yaw relative to the track (the curvilinear frame's tangent).
        let psi = x[base + ws::PSI];
        let apsi = psi.abs();
        let h = p.q_l[i] + p.q_r[i];
        a.max_sum_y[i] = a.max_sum_y[i].max(h.abs());
        a.max_psi[i] = a.max_psi[i].max(apsi);
        // On the arc: the wheelset's own station between s_arc and s_exit.
        let s_ws = veh.v * t + veh.x_ws[i];
        let on_arc = R::select_lt(
            s_ws,
            veh.track.s_arc,
            zero,
            R::select_lt(s_ws, veh.track.s_exit, one, zero),
        );
        a.arc_n[i] = a.arc_n[i] + on_arc;
        a.arc_power_l[i] = a.arc_power_l[i] + on_arc * p.p_l[i];
        a.arc_power_r[i] = a.arc_power_r[i] + on_arc * p.p_r[i];
        a.arc_load_l[i] = a.arc_load_l[i] + on_arc * p.load_l[i];
        a.arc_load_r[i] = a.arc_load_r[i] + on_arc * p.load_r[i];
        a.arc_h[i] = a.arc_h[i] + on_arc * h;
        a.arc_psi[i] = a.arc_psi[i] + on_arc * psi;
        a.arc_pos_l[i] = a.arc_pos_l[i] + on_arc * p.pos_l[i];
        a.arc_pos_r[i] = a.arc_pos_r[i] + on_arc * p.pos_r[i];
        a.slip_n[i] = a.slip_n[i] + p.slip[i];
        if R::known(control) != Some(false) {
            let u = p.control[i];
            a.max_control[i] =
                crate::choose!(R, control, a.max_control[i].max(u.abs()), a.max_control[i]);
            a.sumsq_control[i] =
                crate::choose!(R, control, a.sumsq_control[i] + u * u, a.sumsq_control[i]);
        }
        // Y/Q per wheel at its own load (floored as in the contact forces).
        let qp = crate::choose_with!(
            R,
            lt,
            {
                let floor = R::c(crate::physics::contact::LOAD_FLOOR);
                (p.q_l[i].abs() / p.load_l[i].max(floor))
                    .max(p.q_r[i].abs() / p.load_r[i].max(floor))
            },
            q
        );
        let qp = qp * veh.inv_wheel_load;
        a.psi_at_qp[i] = R::select_lt(a.max_qp[i], qp, apsi, a.psi_at_qp[i]);
        a.max_qp[i] = a.max_qp[i].max(qp);
        a.max_unload[i] = crate::choose!(
            R,
            lt,
            a.max_unload[i].max(one - p.load_l[i].min(p.load_r[i])),
            a.max_unload[i]
        );
        a.energy_l[i] = a.energy_l[i] + p.p_l[i] * dt;
        a.energy_r[i] = a.energy_r[i] + p.p_r[i] * dt;
    });
    let now_above = R::select_lt(threshold, worst, one, zero);
    let change = now_above - a.above;
    a.t_cross = R::select_lt(change * change, R::c(0.5), a.t_cross, t);
    a.above = now_above;
    a.n_window = crate::choose!(R, in_window, a.n_window + one, a.n_window);
    // Sign changes of wheelset 1's lateral velocity ((s − s_prev)² is 0 or 1 exactly).
    let sign = R::select_lt(x[ws::VY], zero, one, zero);
    let d = sign - a.vy_sign;
    let count = crate::choose!(R, first, zero, a.turn_count);
    let turned = d * d;
    let half = R::c(0.5);
    // The window's first sign change: none counted before this sample, one at it.
    let opens = R::select_lt(count, half, turned, zero);
    a.t_first_turn = R::select_lt(half, opens, t, a.t_first_turn);
    a.t_last_turn = R::select_lt(half, turned, t, a.t_last_turn);
    a.turn_count = count + turned;
    a.vy_sign = sign;
    // Closing a window shifts the kept windows' values (oldest out, this one in last).
    let newest = KEPT_WINDOWS - 1;
    for k in 0..newest {
        a.amp[k] = crate::choose!(R, last, a.amp[k + 1], a.amp[k]);
        a.turns[k] = crate::choose!(R, last, a.turns[k + 1], a.turns[k]);
    }
    a.amp[newest] = crate::choose!(
        R,
        last,
        {
            let mut amp = zero;
            unrolled!(S, i in [0, 1, 2, 3] < cfg.n_ws() => {
                amp = amp.max(a.osc_max[i] - a.osc_min[i]);
            });
            amp * R::c(0.5)
        },
        a.amp[newest]
    );
    a.turns[newest] = crate::choose!(R, last, a.turn_count, a.turns[newest]);
    a.turn_span = crate::choose!(R, last, a.t_last_turn - a.t_first_turn, a.turn_span);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Params, P};

    /// Y/Q is taken per wheel at its own load (not the largest Y over the static load),
    /// and the wheel-load reduction is 1 − the lighter wheel's Q/P: a heavily loaded
    /// outer wheel with the larger Y can have the smaller quotient.
    #[test]
    fn derailment_quotient_is_per_wheel_at_its_load() {
        let mut p = Params::default();
        p.set_text("vehicle", "wheelset").unwrap();
        p.set(P::TrackRadius, 300.0).unwrap();
        p.set(P::TrackCurveLength, 100.0).unwrap();
        p.set(P::CgHeight, 1.5).unwrap();
        let veh = Vehicle::<f64>::from_params(&p).unwrap();
        assert!(veh.config.terms.load_transfer);
        let w_half = p.get(P::AxleLoad) / 2.0;
        let mut probe = crate::physics::dynamics::Probe::zero();
        probe.q_l[0] = 1.0e4; // inner, light wheel
        probe.q_r[0] = -2.0e4; // outer, heavy wheel
        probe.load_l[0] = 0.6;
        probe.load_r[0] = 1.4;
        let x = [0.0; N_STATE];
        let flags = StepFlags::new(true, WindowEdge::default());
        let mut a = Accum::<f64>::new();
        accumulate(&mut a, &veh, veh.config, &x, &probe, 0.0, flags, 1e-3);
        let want = (1.0e4 / (0.6 * w_half)).max(2.0e4 / (1.4 * w_half));
        assert!(
            (a.max_qp[0] - want).abs() < 1e-12 * want,
            "{} vs {want}",
            a.max_qp[0]
        );
        assert!(
            (want - 1.0e4 / (0.6 * w_half)).abs() < 1e-15,
            "the inner wheel governs"
        );
        assert!((a.max_unload[0] - 0.4).abs() < 1e-12, "{}", a.max_unload[0]);
        assert_eq!(a.max_q[0], 2.0e4);
        // Without load transfer: the largest Y over the static load, no reduction.
        let mut cfg = veh.config;
        cfg.terms.load_transfer = false;
        let mut b = Accum::<f64>::new();
        accumulate(&mut b, &veh, cfg, &x, &probe, 0.0, flags, 1e-3);
        assert_eq!(b.max_qp[0], 2.0e4 / w_half);
        assert_eq!(b.max_unload[0], 0.0);
    }
}
