//! Equations of motion of a whole vehicle and the fixed-step classical RK4 integrator.
//!
//! Mirrors `shaders/dynamics.wgsl` function for function: [`rhs`] assembles contact
//! ([`super::contact`]), clutch ([`super::clutch`]), suspension ([`super::suspension`])
//! and track ([`super::track`]) terms into accelerations; [`rk4_step`] advances one step
//! with no allocation and no hidden state; [`clutch_modes_update`] performs the
//! between-step clutch switching; [`check_bounds`] flags a diverged variant.
//! Equations are written out in `docs/model.md`.

use super::clutch::{clutch_torque, clutch_update};
use super::contact::{frictional_power, wheelset_contact, WheelsetKinematics};
use super::real::Real;
use super::suspension::{connection, Planar};
use super::track::{track_at, TrackPoint};
use super::vehicle::{
    ws, Parent, Vehicle, WheelsetKind, BODY_STRIDE, CB_BASE, FR_BASE, MAX_FR, MAX_WS, N_STATE,
    WS_STRIDE,
};

/// The complete integrable state of one variant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<R> {
    /// Continuous states in the fixed layout of [`super::vehicle`].
    pub x: [R; N_STATE],
    /// Clutch mode per wheelset slot: 0 stuck, ±1 slipping (DCW only; else 0).
    pub modes: [R; MAX_WS],
}

impl<R: Real> State<R> {
    /// All zero: the centred equilibrium on tangent track, clutches stuck.
    pub fn zero() -> Self {
        State {
            x: [R::c(0.0); N_STATE],
            modes: [R::c(0.0); MAX_WS],
        }
    }
}

/// External inputs: the active yaw torque on each wheelset [N·m] (seed 001's rotary
/// actuator between wheelset and the body it hangs from; zero unless a controller drives it).
pub type Inputs<R> = [R; MAX_WS];

#[inline(always)]
fn planar<R: Real>(x: &[R; N_STATE], base: usize) -> Planar<R> {
    Planar {
        y: x[base],
        psi: x[base + 1],
        vy: x[base + 2],
        vpsi: x[base + 3],
    }
}

/// Contact quantities the accumulators need, captured from one right-hand-side
/// evaluation (the first RK4 stage, i.e. at the start of each step).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe<R> {
    /// Lateral rail force on the left wheel, creep plus flange when the left flange is in contact [N].
    pub q_l: [R; MAX_WS],
    /// The same for the right wheel [N].
    pub q_r: [R; MAX_WS],
    /// Frictional power in the left wheel's contact [W].
    pub p_l: [R; MAX_WS],
    /// Frictional power in the right wheel's contact [W].
    pub p_r: [R; MAX_WS],
}

impl<R: Real> Probe<R> {
    /// All zero.
    pub fn zero() -> Self {
        let z = [R::c(0.0); MAX_WS];
        Probe {
            q_l: z,
            q_r: z,
            p_l: z,
            p_r: z,
        }
    }
}

/// Time derivative of the state at time `t` [s] (the vehicle centre is at distance V t).
#[inline(always)]
pub fn rhs<R: Real>(
    veh: &Vehicle<R>,
    t: R,
    x: &[R; N_STATE],
    modes: &[R; MAX_WS],
    u: &Inputs<R>,
    dx: &mut [R; N_STATE],
) {
    rhs_probe::<R, false>(veh, t, x, modes, u, dx, &mut Probe::zero());
}

/// [`rhs`], also filling `probe` when `PROBE` is true.
#[inline(always)]
pub fn rhs_probe<R: Real, const PROBE: bool>(
    veh: &Vehicle<R>,
    t: R,
    x: &[R; N_STATE],
    modes: &[R; MAX_WS],
    u: &Inputs<R>,
    dx: &mut [R; N_STATE],
    probe: &mut Probe<R>,
) {
    let zero = R::c(0.0);
    let cfg = veh.config;
    let s0 = veh.v * t;
    let ground = Planar {
        y: zero,
        psi: zero,
        vy: zero,
        vpsi: zero,
    };
    // Force and moment accumulators on frames and car body.
    let mut f_fr = [zero; MAX_FR];
    let mut m_fr = [zero; MAX_FR];
    let mut f_cb = zero;
    let mut m_cb = zero;
    let cb_state = planar(x, CB_BASE);
    // Without track input (Config::track) every track term is zero: skip evaluating it.
    let track = |s: R| {
        if cfg.track {
            track_at(&veh.track, s)
        } else {
            TrackPoint::zero()
        }
    };
    let cb_track = track(s0);

    // Frames: secondary suspension, curve inertia terms.
    let n_fr = cfg.n_fr();
    let mut fr_state = [ground; MAX_FR];
    let mut fr_kappa = [zero; MAX_FR];
    let mut fr_kappa_rate = [zero; MAX_FR];
    for j in 0..n_fr {
        let base = FR_BASE + j * BODY_STRIDE;
        let st = planar(x, base);
        fr_state[j] = st;
        let tp = track(s0 + veh.x_fr[j]);
        fr_kappa[j] = tp.kappa;
        fr_kappa_rate[j] = veh.v * tp.dkappa;
        let (upper, k_u, kr_u) = match cfg.fr_parent(j) {
            Parent::Carbody => (cb_state, cb_track.kappa, veh.v * cb_track.dkappa),
            _ => (ground, zero, zero),
        };
        let (fl, ml, fu, mu) = connection(&veh.secondary, &veh.mount_fr[j], &st, &upper, k_u, kr_u);
        f_fr[j] = f_fr[j] + fl + veh.fr.m * (veh.g * tp.cant - veh.v2 * tp.kappa);
        m_fr[j] = m_fr[j] + ml - veh.fr.i * (veh.v2 * tp.dkappa);
        if cfg.fr_parent(j) == Parent::Carbody {
            f_cb = f_cb + fu;
            m_cb = m_cb + mu;
        }
    }

    // Wheelsets: contact, clutch, primary suspension, curve inertia terms.
    for i in 0..cfg.n_ws() {
        let base = i * WS_STRIDE;
        let st = planar(x, base);
        let tp = track(s0 + veh.x_ws[i]);
        let w_l = x[base + ws::WL];
        let w_r = x[base + ws::WR];
        let kin = WheelsetKinematics {
            y_r: st.y - tp.y_irr,
            psi_r: st.psi - tp.dy_irr,
            psi: st.psi,
            vy: st.vy,
            vy_r: st.vy - veh.v * tp.dy_irr,
            vpsi: st.vpsi,
            w_l,
            w_r,
            kappa: tp.kappa,
        };
        let c = wheelset_contact(&veh.contact, &kin, cfg.saturated, cfg.flange);
        if PROBE {
            // The flange force acts on the wheel whose flange touches: the left one when
            // the wheelset is displaced to the left (y_r > 0).
            probe.q_l[i] = c.left.fy + R::select_lt(zero, kin.y_r, c.flange, zero);
            probe.q_r[i] = c.right.fy + R::select_lt(kin.y_r, zero, c.flange, zero);
            probe.p_l[i] = frictional_power(&veh.contact, &c.left, c.creep.xi_x_l, &c.creep);
            probe.p_r[i] = frictional_power(&veh.contact, &c.right, c.creep.xi_x_r, &c.creep);
        }
        let parent = cfg.ws_parent(i);
        let (upper, k_u, kr_u) = match parent {
            Parent::Ground => (ground, zero, zero),
            Parent::Frame(j) => (fr_state[j], fr_kappa[j], fr_kappa_rate[j]),
            Parent::Carbody => (cb_state, cb_track.kappa, veh.v * cb_track.dkappa),
        };
        let (fl, ml, fu, mu) = connection(&veh.primary, &veh.mount_ws[i], &st, &upper, k_u, kr_u);
        match parent {
            Parent::Ground => {}
            Parent::Frame(j) => {
                f_fr[j] = f_fr[j] + fu;
                m_fr[j] = m_fr[j] + mu - u[i];
            }
            Parent::Carbody => {
                f_cb = f_cb + fu;
                m_cb = m_cb + mu - u[i];
            }
        }
        let fy = c.fy + fl + veh.ws.m * (veh.g * tp.cant - veh.v2 * tp.kappa);
        let mz = c.mz + ml + u[i] - veh.ws.i * (veh.v2 * tp.dkappa);
        dx[base + ws::Y] = st.vy;
        dx[base + ws::PSI] = st.vpsi;
        dx[base + ws::VY] = fy * veh.ws.inv_m;
        dx[base + ws::VPSI] = mz * veh.ws.inv_i;
        match cfg.wheelset {
            WheelsetKind::Solid => {
                dx[base + ws::WL] = zero;
                dx[base + ws::WR] = zero;
                dx[base + ws::E] = zero;
            }
            WheelsetKind::Irw => {
                dx[base + ws::WL] = c.torque_l * veh.inv_i_wheel;
                dx[base + ws::WR] = c.torque_r * veh.inv_i_wheel;
                dx[base + ws::E] = zero;
            }
            WheelsetKind::Dcw => {
                let (m, e_dot) = clutch_torque(&veh.clutch, modes[i], x[base + ws::E], w_l - w_r);
                dx[base + ws::WL] = (c.torque_l - m) * veh.inv_i_wheel;
                dx[base + ws::WR] = (c.torque_r + m) * veh.inv_i_wheel;
                dx[base + ws::E] = e_dot;
            }
        }
    }
    for i in cfg.n_ws()..MAX_WS {
        for k in 0..WS_STRIDE {
            dx[i * WS_STRIDE + k] = zero;
        }
    }
    for j in 0..MAX_FR {
        let base = FR_BASE + j * BODY_STRIDE;
        if j < n_fr {
            let st = fr_state[j];
            dx[base] = st.vy;
            dx[base + 1] = st.vpsi;
            dx[base + 2] = f_fr[j] * veh.fr.inv_m;
            dx[base + 3] = m_fr[j] * veh.fr.inv_i;
        } else {
            for k in 0..BODY_STRIDE {
                dx[base + k] = zero;
            }
        }
    }
    if cfg.has_carbody() {
        f_cb = f_cb + veh.cb.m * (veh.g * cb_track.cant - veh.v2 * cb_track.kappa);
        m_cb = m_cb - veh.cb.i * (veh.v2 * cb_track.dkappa);
        dx[CB_BASE] = cb_state.vy;
        dx[CB_BASE + 1] = cb_state.vpsi;
        dx[CB_BASE + 2] = f_cb * veh.cb.inv_m;
        dx[CB_BASE + 3] = m_cb * veh.cb.inv_i;
    } else {
        for k in 0..BODY_STRIDE {
            dx[CB_BASE + k] = zero;
        }
    }
}

/// Step constants, precomputed once (on the host, in the working precision).
#[derive(Clone, Copy, Debug)]
pub struct StepConsts<R> {
    /// Step h [s].
    pub dt: R,
    /// h/2 [s].
    pub half_dt: R,
    /// h/6 [s].
    pub dt6: R,
}

impl<R: Real> StepConsts<R> {
    /// From a step in seconds (the divisions are done in `f64`, then rounded).
    pub fn new(dt: f64) -> Self {
        StepConsts {
            dt: R::c(dt),
            half_dt: R::c(dt / 2.0),
            dt6: R::c(dt / 6.0),
        }
    }
}

/// One classical RK4 step from time `t`; clutch modes are held over the step.
/// `k` is caller-provided scratch: the current stage derivative, the running RK4 sum and
/// the stage state.
pub fn rk4_step<R: Real>(
    veh: &Vehicle<R>,
    h: &StepConsts<R>,
    t: R,
    s: &mut State<R>,
    u: &Inputs<R>,
    k: &mut [[R; N_STATE]; 3],
) {
    rk4_step_probe::<R, false>(veh, h, t, s, u, k, &mut Probe::zero(), |_, _| {});
}

/// [`rk4_step`], filling `probe` from the first stage when `PROBE` is true and calling
/// `first_stage(x, probe)` right after it, while `x` is still the state at the step's
/// start (the accumulators run there, so no copy of the state is needed).
///
/// The combination is kept as a running sum, `((k1 + 2 k2) + 2 k3) + k4`, in exactly
/// the order of the textbook formula, so it needs one derivative buffer, not four.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn rk4_step_probe<R: Real, const PROBE: bool>(
    veh: &Vehicle<R>,
    h: &StepConsts<R>,
    t: R,
    s: &mut State<R>,
    u: &Inputs<R>,
    k: &mut [[R; N_STATE]; 3],
    probe: &mut Probe<R>,
    mut first_stage: impl FnMut(&[R; N_STATE], &Probe<R>),
) {
    let two = R::c(2.0);
    let [kk, sum, xs] = k;
    rhs_probe::<R, PROBE>(veh, t, &s.x, &s.modes, u, kk, probe);
    first_stage(&s.x, probe);
    // Only the slots this configuration uses (the shader loops over the same ranges);
    // the others stay exactly 0.
    let ranges = active_ranges(&veh.config);
    for &(a, b) in &ranges {
        for n in a..b {
            sum[n] = kk[n];
            xs[n] = s.x[n] + h.half_dt * kk[n];
        }
    }
    rhs(veh, t + h.half_dt, xs, &s.modes, u, kk);
    for &(a, b) in &ranges {
        for n in a..b {
            sum[n] = sum[n] + two * kk[n];
            xs[n] = s.x[n] + h.half_dt * kk[n];
        }
    }
    rhs(veh, t + h.half_dt, xs, &s.modes, u, kk);
    for &(a, b) in &ranges {
        for n in a..b {
            sum[n] = sum[n] + two * kk[n];
            xs[n] = s.x[n] + h.dt * kk[n];
        }
    }
    rhs(veh, t + h.dt, xs, &s.modes, u, kk);
    for &(a, b) in &ranges {
        for n in a..b {
            s.x[n] = s.x[n] + h.dt6 * (sum[n] + kk[n]);
        }
    }
}

/// The state-index ranges a configuration uses: wheelset slots, frame slots, car body.
#[inline(always)]
pub fn active_ranges(cfg: &super::vehicle::Config) -> [(usize, usize); 3] {
    [
        (0, cfg.n_ws() * WS_STRIDE),
        (FR_BASE, FR_BASE + cfg.n_fr() * BODY_STRIDE),
        if cfg.has_carbody() {
            (CB_BASE, CB_BASE + BODY_STRIDE)
        } else {
            (CB_BASE, CB_BASE)
        },
    ]
}

/// Between-step clutch switching of every DCW (no-op for other wheelset kinds).
#[inline(always)]
pub fn clutch_modes_update<R: Real>(veh: &Vehicle<R>, s: &mut State<R>) {
    if veh.config.wheelset != WheelsetKind::Dcw {
        return;
    }
    for i in 0..veh.config.n_ws() {
        let base = i * WS_STRIDE;
        let dw = s.x[base + ws::WL] - s.x[base + ws::WR];
        let (mode, e) = clutch_update(&veh.clutch, s.modes[i], s.x[base + ws::E], dw);
        s.modes[i] = mode;
        s.x[base + ws::E] = e;
    }
}

/// Whether the state is still physical: every entry finite and every wheelset within
/// `solver.max_lateral` of the track centre line.
pub fn check_bounds<R: Real>(veh: &Vehicle<R>, s: &State<R>) -> bool {
    if !s.x.iter().all(|v| v.is_finite()) {
        return false;
    }
    (0..veh.config.n_ws()).all(|i| {
        let y = s.x[i * WS_STRIDE + ws::Y];
        y.abs().to_f64() <= veh.max_lateral.to_f64()
    })
}

/// Why an integration stopped early.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Divergence {
    /// A state became NaN or infinite.
    #[error("state became non-finite at t = {time} s")]
    NonFinite {
        /// Time of the step that produced it [s].
        time: f64,
    },
    /// A wheelset left the physical bound.
    #[error("a wheelset left the track centre by more than {bound} m at t = {time} s")]
    OutOfBounds {
        /// Time [s].
        time: f64,
        /// The bound [m].
        bound: f64,
    },
}

/// Integrates `steps` RK4 steps from step index `start`, calling `observe(step, state)`
/// after each. Stops at the first step that leaves the physical bounds.
pub fn integrate<R: Real>(
    veh: &Vehicle<R>,
    h: &StepConsts<R>,
    s: &mut State<R>,
    start: u32,
    steps: u32,
    mut observe: impl FnMut(u32, &State<R>),
) -> Result<(), Divergence> {
    let u = [R::c(0.0); MAX_WS];
    let mut k = [[R::c(0.0); N_STATE]; 3];
    for n in start..start + steps {
        // t = n h, formed from the step index so no rounding accumulates.
        let t = R::c(n as f64) * h.dt;
        rk4_step(veh, h, t, s, &u, &mut k);
        clutch_modes_update(veh, s);
        let time = (n + 1) as f64 * h.dt.to_f64();
        if !s.x.iter().all(|v| v.is_finite()) {
            return Err(Divergence::NonFinite { time });
        }
        if !check_bounds(veh, s) {
            return Err(Divergence::OutOfBounds {
                time,
                bound: veh.max_lateral.to_f64(),
            });
        }
        observe(n + 1, s);
    }
    Ok(())
}
