//! Equations of motion of a whole vehicle and the fixed-step classical RK4 integrator.
//!
//! The GPU kernel is generated from this code (`engine::kernel`): [`rhs`] assembles contact
//! ([`super::contact`]), clutch ([`super::clutch`]), suspension ([`super::suspension`])
//! and track ([`super::track`]) terms into accelerations; [`rk4_step`] advances one step
//! with no allocation and no hidden state; [`clutch_modes_update`] performs the
//! between-step clutch switching; [`check_bounds`] flags a diverged variant.
//! Equations are written out in `docs/model.md`.

use super::clutch::{clutch_torque, clutch_update};
use super::contact::{frictional_power, wheelset_contact, WheelsetKinematics};
use super::real::Real;
use super::suspension::{connection, Planar, Upper};
use super::track::{track_point, TrackPoint};
use super::vehicle::{
    each_active_slot, ws, Config, Parent, Shape, Vehicle, WheelsetKind, BODY_STRIDE, CB_BASE,
    FR_BASE, MAX_FR, MAX_WS, N_STATE, WS_STRIDE,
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
    /// Vertical load of the left wheel over the static wheel load, Q_L / P [1].
    pub load_l: [R; MAX_WS],
    /// The same for the right wheel [1].
    pub load_r: [R; MAX_WS],
    /// 1 while the wheelset's clutch slips (DCW), else 0 [1].
    pub slip: [R; MAX_WS],
    /// Active yaw control torque on the wheelset, u = −K x (0 without control) [N·m].
    pub control: [R; MAX_WS],
    /// Contact point on the left wheel's profile, from the taping line, positive toward
    /// the field side [m] ([`super::contact::WheelsetContact::pos_l`]).
    pub pos_l: [R; MAX_WS],
    /// The same on the right wheel [m].
    pub pos_r: [R; MAX_WS],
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
            load_l: z,
            load_r: z,
            slip: z,
            control: z,
            pos_l: z,
            pos_r: z,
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
    rhs_probe::<R, Config, false>(
        veh,
        veh.config,
        t,
        x,
        modes,
        Some(u),
        dx,
        &mut Probe::zero(),
    );
}

/// [`rhs`] for the structure `shape.config()` (the variant's own [`Vehicle::config`],
/// passed separately so that a caller can make it a compile-time constant, [`Shape`]),
/// with the active yaw torques `u` (`None`: no actuator), also filling `probe` when
/// `PROBE` is true.
///
/// Terms that the configuration says are absent are not evaluated; slots the
/// configuration does not use get a zero derivative (left untouched when `S` is
/// [`Shape::FIXED`]: only [`rk4_step_probe`] uses such shapes, and it reads only the
/// active slots).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn rhs_probe<R: Real, S: Shape, const PROBE: bool>(
    veh: &Vehicle<R>,
    shape: S,
    t: R,
    x: &[R; N_STATE],
    modes: &[R; MAX_WS],
    u: Option<&Inputs<R>>,
    dx: &mut [R; N_STATE],
    probe: &mut Probe<R>,
) {
    let _scope = R::scope("dynamics::rhs_probe");
    let zero = R::c(0.0);
    let cfg = shape.config();
    let sw = cfg.switches::<R>();
    let (damping, track, control) = (sw.damping, sw.track, sw.control);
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
    // A function, not a closure: a closure that the optimiser does not inline is
    // compiled without the lanes' target features, and its SIMD intrinsics become
    // calls (it made the AVX2 lanes 10x slower with track input, docs/performance.md).
    let cb_track = track_point(&veh.track, track, s0);
    let cb_upper = Upper {
        body: cb_state,
        kappa: cb_track.kappa,
        kappa_rate: crate::choose!(R, track, veh.v * cb_track.dkappa, zero),
    };
    // Curve inertia terms of one body: m (g φ − V² κ) and −I V² dκ/ds.
    let curve_force = |m: R, tp: &TrackPoint<R>| m * (veh.g * tp.cant - veh.v2 * tp.kappa);
    let curve_moment = |i: R, tp: &TrackPoint<R>| i * (veh.v2 * tp.dkappa);

    // Frames: secondary suspension, curve inertia terms.
    let n_fr = cfg.n_fr();
    let mut fr_upper = [Upper {
        body: ground,
        kappa: zero,
        kappa_rate: zero,
    }; MAX_FR];
    unrolled!(S, j in [0, 1] < n_fr => {
        let base = FR_BASE + j * BODY_STRIDE;
        let st = planar(x, base);
        let tp = track_point(&veh.track, track, s0 + veh.x_fr[j]);
        fr_upper[j] = Upper {
            body: st,
            kappa: tp.kappa,
            kappa_rate: crate::choose!(R, track, veh.v * tp.dkappa, zero),
        };
        let on_carbody = cfg.fr_parent(j) == Parent::Carbody;
        let upper = if on_carbody { Some(&cb_upper) } else { None };
        let (fl, ml, fu, mu) =
            connection(&veh.secondary, &veh.mount_fr[j], &st, upper, damping, track);
        f_fr[j] = f_fr[j] + fl;
        m_fr[j] = m_fr[j] + ml;
        f_fr[j] = crate::choose!(R, track, f_fr[j] + curve_force(veh.fr_load_m, &tp), f_fr[j]);
        m_fr[j] = crate::choose!(R, track, m_fr[j] - curve_moment(veh.fr.i, &tp), m_fr[j]);
        if on_carbody {
            f_cb = f_cb + fu;
            m_cb = m_cb + mu;
        }
    });

    // Active yaw control (seed 001, crate::control): u_i = −(K x)_i on wheelset i, its
    // reaction +(K x)_i on the parent.
    let with_control = R::known(control) != Some(false);

    // Wheelsets: contact, clutch, primary suspension, control, curve inertia terms.
    unrolled!(S, i in [0, 1, 2, 3] < cfg.n_ws() => {
        let base = i * WS_STRIDE;
        let st = planar(x, base);
        let tp = track_point(&veh.track, track, s0 + veh.x_ws[i]);
        let (w_l, w_r) = if cfg.has_spin() {
            (x[base + ws::WL], x[base + ws::WR])
        } else {
            (zero, zero)
        };
        let kin = crate::choose_with!(R, track, WheelsetKinematics {
                y_r: st.y - tp.y_irr,
                psi_r: st.psi - tp.dy_irr,
                psi: st.psi,
                vy: st.vy,
                vy_r: st.vy - veh.v * tp.dy_irr,
                vpsi: st.vpsi,
                w_l,
                w_r,
                kappa: tp.kappa,
                cant: tp.cant,
            },
            WheelsetKinematics {
                y_r: st.y,
                psi_r: st.psi,
                psi: st.psi,
                vy: st.vy,
                vy_r: st.vy,
                vpsi: st.vpsi,
                w_l,
                w_r,
                kappa: zero,
                cant: zero,
            },
        );
        let c = wheelset_contact(&veh.contact, &kin, &cfg);
        if PROBE {
            probe.q_l[i] = c.y_l;
            probe.q_r[i] = c.y_r;
            probe.p_l[i] = frictional_power(&veh.contact, &c.left, &c.creep_l, &cfg);
            probe.p_r[i] = frictional_power(&veh.contact, &c.right, &c.creep_r, &cfg);
            probe.load_l[i] = c.load_l;
            probe.load_r[i] = c.load_r;
            probe.pos_l[i] = c.pos_l;
            probe.pos_r[i] = c.pos_r;
        }
        // (K x)_i over the integrated slots, in slot order.
        let kx = if with_control {
            let _scope = R::scope("dynamics::rhs_probe (active yaw control: K x)");
            let gain = &veh.gain[i];
            let mut sum = zero;
            each_active_slot::<S>(&cfg, |n| {
                sum = sum + gain[n] * x[n];
            });
            sum
        } else {
            zero
        };
        let parent = cfg.ws_parent(i);
        let upper = match parent {
            Parent::Ground => None,
            Parent::Frame(j) => Some(&fr_upper[j]),
            Parent::Carbody => Some(&cb_upper),
        };
        let (fl, ml, fu, mu) =
            connection(&veh.primary, &veh.mount_ws[i], &st, upper, damping, track);
        // Reactions on the parent (the actuator's torque too: it acts between the two).
        let react = |f: &mut R, m: &mut R| {
            *f = *f + fu;
            *m = *m + mu;
            if let Some(u) = u {
                *m = *m - u[i];
            }
            if with_control {
                *m = crate::choose!(R, control, *m + kx, *m);
            }
        };
        match parent {
            Parent::Ground => {}
            Parent::Frame(j) => react(&mut f_fr[j], &mut m_fr[j]),
            Parent::Carbody => react(&mut f_cb, &mut m_cb),
        }
        let mut fy = c.fy + fl;
        let mut mz = c.mz + ml;
        if let Some(u) = u {
            mz = mz + u[i];
        }
        if with_control {
            mz = crate::choose!(R, control, mz - kx, mz);
            if PROBE {
                probe.control[i] = crate::choose!(R, control, -kx, zero);
            }
        }
        fy = crate::choose!(R, track, fy + curve_force(veh.ws.m, &tp), fy);
        mz = crate::choose!(R, track, mz - curve_moment(veh.ws.i, &tp), mz);
        dx[base + ws::Y] = st.vy;
        dx[base + ws::PSI] = st.vpsi;
        dx[base + ws::VY] = fy * veh.ws.inv_m;
        dx[base + ws::VPSI] = mz * veh.ws.inv_i;
        match cfg.wheelset {
            WheelsetKind::Solid => {}
            WheelsetKind::Irw => {
                dx[base + ws::WL] = c.torque_l * veh.inv_i_wheel;
                dx[base + ws::WR] = c.torque_r * veh.inv_i_wheel;
            }
            WheelsetKind::Dcw => {
                if PROBE {
                    probe.slip[i] = modes[i] * modes[i];
                }
                let (m, e_dot) = clutch_torque(&veh.clutch, modes[i], x[base + ws::E], w_l - w_r);
                dx[base + ws::WL] = (c.torque_l - m) * veh.inv_i_wheel;
                dx[base + ws::WR] = (c.torque_r + m) * veh.inv_i_wheel;
                dx[base + ws::E] = e_dot;
            }
        }
    });
    unrolled!(S, j in [0, 1] < n_fr => {
        let base = FR_BASE + j * BODY_STRIDE;
        let st = fr_upper[j].body;
        dx[base] = st.vy;
        dx[base + 1] = st.vpsi;
        dx[base + 2] = f_fr[j] * veh.fr.inv_m;
        dx[base + 3] = m_fr[j] * veh.fr.inv_i;
    });
    // Unused slots get a zero derivative. With a compile-time shape (the CPU lanes) the
    // caller, rk4_step_probe, reads only the active slots, so they are left as they are.
    if !S::FIXED {
        let mut unused = !cfg.active_mask() & ((1u64 << N_STATE) - 1);
        while unused != 0 {
            dx[unused.trailing_zeros() as usize] = zero;
            unused &= unused - 1;
        }
    }
    if cfg.has_carbody() {
        f_cb = crate::choose!(R, track, f_cb + curve_force(veh.cb.m, &cb_track), f_cb);
        m_cb = crate::choose!(R, track, m_cb - curve_moment(veh.cb.i, &cb_track), m_cb);
        dx[CB_BASE] = cb_state.vy;
        dx[CB_BASE + 1] = cb_state.vpsi;
        dx[CB_BASE + 2] = f_cb * veh.cb.inv_m;
        dx[CB_BASE + 3] = m_cb * veh.cb.inv_i;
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
    rk4_step_probe::<R, Config, false>(
        veh,
        veh.config,
        h,
        t,
        s,
        Some(u),
        k,
        &mut Probe::zero(),
        |_, _| {},
    );
}

/// [`rk4_step`] for the structure `shape` (see [`rhs_probe`]), filling `probe` from the
/// first stage when `PROBE` is true and calling `first_stage(x, probe)` right after it,
/// while `x` is still the state at the step's start (the accumulators run there, so no
/// copy of the state is needed).
///
/// Only the slots the configuration integrates ([`Config::slot_active`]) are updated;
/// the others stay exactly zero. The combination is kept as a running sum,
/// `((k1 + 2 k2) + 2 k3) + k4`, in exactly the order of the textbook formula, so it
/// needs one derivative buffer, not four.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn rk4_step_probe<R: Real, S: Shape, const PROBE: bool>(
    veh: &Vehicle<R>,
    shape: S,
    h: &StepConsts<R>,
    t: R,
    s: &mut State<R>,
    u: Option<&Inputs<R>>,
    k: &mut [[R; N_STATE]; 3],
    probe: &mut Probe<R>,
    mut first_stage: impl FnMut(&[R; N_STATE], &Probe<R>),
) {
    let two = R::c(2.0);
    let cfg = shape.config();
    // Under a speed ramp the step runs with the constants at the speed of its middle
    // (Vehicle::at_time); without one (known at compile time on the CPU) nothing changes.
    let ramp = cfg.switches::<R>().ramp;
    let ramped;
    let veh = if R::known(ramp) == Some(false) {
        veh
    } else {
        ramped = veh.at_time(ramp, t + h.half_dt);
        &ramped
    };
    let [kk, sum, xs] = k;
    rhs_probe::<R, S, PROBE>(veh, shape, t, &s.x, &s.modes, u, kk, probe);
    first_stage(&s.x, probe);
    {
        let _scope = R::scope("dynamics::rk4_step_probe (RK4: sum = k1, x + h/2 k1)");
        each_active_slot::<S>(&cfg, |n| {
            sum[n] = kk[n];
            xs[n] = s.x[n] + h.half_dt * kk[n];
        });
    }
    // Stages 2 to 4 are one loop (the time offset and the combination chosen by the
    // stage number, a plain integer), so that the derivative is compiled once for them,
    // not three times: each CPU lane instantiation inlines the whole step, and three
    // copies of the derivative made it the crate's largest build cost. The operations,
    // their order and so every bit are those of the textbook sequence; the shader
    // generator traces the loop as that sequence.
    for stage in 2..=4 {
        let c = if stage == 4 { h.dt } else { h.half_dt };
        rhs_probe::<R, S, false>(veh, shape, t + c, xs, &s.modes, u, kk, probe);
        if stage < 4 {
            let (label, a) = if stage == 2 {
                (
                    "dynamics::rk4_step_probe (RK4: sum + 2 k2, x + h/2 k2)",
                    h.half_dt,
                )
            } else {
                ("dynamics::rk4_step_probe (RK4: sum + 2 k3, x + h k3)", h.dt)
            };
            let _scope = R::scope(label);
            each_active_slot::<S>(&cfg, |n| {
                sum[n] = sum[n] + two * kk[n];
                xs[n] = s.x[n] + a * kk[n];
            });
        } else {
            let _scope = R::scope("dynamics::rk4_step_probe (RK4: x + h/6 (sum + k4))");
            each_active_slot::<S>(&cfg, |n| {
                s.x[n] = s.x[n] + h.dt6 * (sum[n] + kk[n]);
            });
        }
    }
}

/// Between-step clutch switching of every DCW (no-op for other wheelset kinds).
#[inline(always)]
pub fn clutch_modes_update<R: Real, S: Shape>(veh: &Vehicle<R>, shape: S, s: &mut State<R>) {
    let _scope = R::scope("dynamics::clutch_modes_update");
    let cfg = shape.config();
    if cfg.wheelset != WheelsetKind::Dcw {
        return;
    }
    unrolled!(S, i in [0, 1, 2, 3] < cfg.n_ws() => {
        let base = i * WS_STRIDE;
        let dw = s.x[base + ws::WL] - s.x[base + ws::WR];
        let (mode, e) = clutch_update(&veh.clutch, s.modes[i], s.x[base + ws::E], dw);
        s.modes[i] = mode;
        s.x[base + ws::E] = e;
    });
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
        clutch_modes_update(veh, veh.config, s);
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
