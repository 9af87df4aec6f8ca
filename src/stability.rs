//! Linear stability: the Jacobian of the very same right-hand side the integrators use,
//! taken by central differences in `f64` about the centred equilibrium on tangent
//! track, its eigenvalues (by the bounded path of [`crate::eigen`]: an answer or a
//! stated failure, never a hang), and the linear critical speed.
//!
//! At the centred equilibrium the saturation of the creep law and the flange dead band
//! have no first-order effect, so the linear model is the linear Kalker model whatever
//! `contact.model` says. A DCW clutch is linearised stuck when `clutch.stick_torque` > 0
//! (infinitesimal motions never break it loose) and open otherwise; the open clutch's
//! spring deflection then drops out of the state. Curves and irregularities are
//! ignored here (they are inputs, not part of the homogeneous linear system).

use crate::eigen::{self, EigenError};
use crate::params::{ParamError, Params, P};
use crate::physics::dynamics::rhs;
use crate::physics::vehicle::{Config, WheelsetKind, MAX_WS, N_STATE};
use crate::physics::Vehicle;
use nalgebra::{Complex, DMatrix};

type Complex64 = Complex<f64>;

/// What a mode moves most, from its eigenvector ([`classify`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    /// Oscillation led by the wheelsets' lateral and yaw motion.
    WheelsetHunting,
    /// Oscillation led by a bogie frame's lateral and yaw motion.
    BogieHunting,
    /// Oscillation led by the car body's lateral and yaw motion.
    CarBodyHunting,
    /// Oscillation of a DCW led by the wheels' relative rotation and the clutch
    /// deflection.
    ClutchOscillation,
    /// Oscillation of IRWs led by the wheels' rotations.
    SpinOscillation,
    /// A real (non-oscillating) mode led by the wheelsets or bodies.
    Divergence,
    /// A real mode led by the wheel spins or the clutch deflection (a spin drift).
    SpinMode,
}

impl ModeKind {
    /// The name in result files: `bogie_hunting`, `clutch_oscillation`, ...
    pub fn name(self) -> &'static str {
        match self {
            ModeKind::WheelsetHunting => "wheelset_hunting",
            ModeKind::BogieHunting => "bogie_hunting",
            ModeKind::CarBodyHunting => "car_body_hunting",
            ModeKind::ClutchOscillation => "clutch_oscillation",
            ModeKind::SpinOscillation => "spin_oscillation",
            ModeKind::Divergence => "divergence",
            ModeKind::SpinMode => "spin_mode",
        }
    }

    /// Words for tables: `bogie hunting`, `clutch oscillation`, ...
    pub fn words(self) -> &'static str {
        match self {
            ModeKind::WheelsetHunting => "wheelset hunting",
            ModeKind::BogieHunting => "bogie hunting",
            ModeKind::CarBodyHunting => "car-body hunting",
            ModeKind::ClutchOscillation => "clutch oscillation",
            ModeKind::SpinOscillation => "spin oscillation",
            ModeKind::Divergence => "divergence",
            ModeKind::SpinMode => "spin mode",
        }
    }
}

/// One eigenvalue of the linearised system, reported once per complex pair.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Mode {
    /// Real part [1/s].
    pub real: f64,
    /// Imaginary part, ≥ 0 [rad/s].
    pub imag: f64,
    /// Damped frequency |Im| / 2π [Hz].
    pub frequency_hz: f64,
    /// Damping ratio −Re / |λ| (negative when the mode grows) [1].
    pub damping_ratio: f64,
    /// What the mode moves most.
    pub kind: ModeKind,
    /// |Re| within the neutral tolerance ([`neutral_tolerance`]): a rigid-body or spin
    /// mode with no stiffness (an IRW's lateral drift, a free wheel spin), neither
    /// growing nor decaying; never counted as an instability.
    pub neutral: bool,
}

/// The linear model at one speed: Jacobian over the active states.
#[derive(Clone, Debug)]
pub struct Linearisation {
    /// Indices of the states kept (into the full state layout).
    pub states: Vec<usize>,
    /// ∂f/∂x restricted to `states`.
    pub jacobian: DMatrix<f64>,
}

/// Parameters with the track made tangent and smooth, at the given speed.
fn linear_params(p: &Params, speed: f64) -> Result<Params, ParamError> {
    let mut q = p.clone();
    q.set(P::Speed, speed)?;
    q.set(P::TrackRadius, 0.0)?;
    q.set(P::IrregularityAmplitude, 0.0)?;
    // Saturation has no first-order effect at the centred equilibrium; the linear law
    // makes the central differences exact.
    q.set(P::ContactModel, 0.0)?;
    Ok(q)
}

/// Whether a DCW clutch is linearised stuck: when `clutch.stick_torque` > 0
/// (infinitesimal motions never break it loose); open otherwise.
pub fn clutch_stuck(p: &Params) -> bool {
    p.get(P::ClutchStickTorque) > 0.0
}

/// The parameters whose effect the linear model leaves out: the creep law's
/// saturation and the flange dead band (no first-order effect at the centred
/// equilibrium), the curve and the irregularities (inputs, not part of the
/// homogeneous linear system). [`left_out`] names those of a variant that differ from
/// the linear model's own.
pub const LEFT_OUT: [P; 4] = [
    P::ContactModel,
    P::FlangeEnabled,
    P::TrackRadius,
    P::IrregularityAmplitude,
];

/// The parameters of `p` ([`LEFT_OUT`]) whose values the linear model does not use:
/// a saturated creep law, flange contact on, a curve, irregularities. Empty for a
/// variant the linear model describes as it is.
pub fn left_out(p: &Params) -> Vec<P> {
    LEFT_OUT
        .into_iter()
        .filter(|&k| match k {
            P::ContactModel => p.choice(k) == 1,
            P::FlangeEnabled => p.flag(k),
            _ => p.get(k) != 0.0,
        })
        .collect()
}

/// Linearises the equations of motion at `speed` [m/s].
pub fn linearise(p: &Params, speed: f64) -> Result<Linearisation, ParamError> {
    let q = linear_params(p, speed)?;
    let veh = Vehicle::<f64>::from_params(&q)?;
    let cfg: Config = veh.config;
    let stuck = clutch_stuck(&q);
    let states = cfg.active_states(cfg.wheelset == WheelsetKind::Dcw && stuck);
    let modes = [if stuck { 0.0 } else { 1.0 }; MAX_WS];
    let u = [0.0; MAX_WS];
    let n = states.len();
    let mut jac = DMatrix::<f64>::zeros(n, n);
    let h = 1e-7;
    let mut fp = [0.0; N_STATE];
    let mut fm = [0.0; N_STATE];
    for (col, &j) in states.iter().enumerate() {
        let mut x = [0.0; N_STATE];
        x[j] = h;
        rhs(&veh, 0.0, &x, &modes, &u, &mut fp);
        x[j] = -h;
        rhs(&veh, 0.0, &x, &modes, &u, &mut fm);
        for (row, &i) in states.iter().enumerate() {
            jac[(row, col)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    Ok(Linearisation {
        states,
        jacobian: jac,
    })
}

/// The input matrix B of the linear model for a yaw torque on each wheelset (N·m,
/// acting between the wheelset and its parent, as the engine's `Inputs`): column i is
/// ∂f/∂u_i at the centred equilibrium, restricted to `lin.states` (the right-hand side
/// is linear in u, so one difference is exact). n × (wheelsets).
pub fn input_matrix(
    p: &Params,
    speed: f64,
    lin: &Linearisation,
) -> Result<DMatrix<f64>, ParamError> {
    let q = linear_params(p, speed)?;
    let veh = Vehicle::<f64>::from_params(&q)?;
    let n_ws = veh.config.n_ws();
    let stuck = clutch_stuck(&q);
    let modes = [if stuck { 0.0 } else { 1.0 }; MAX_WS];
    let x = [0.0; N_STATE];
    let mut f0 = [0.0; N_STATE];
    rhs(&veh, 0.0, &x, &modes, &[0.0; MAX_WS], &mut f0);
    let mut b = DMatrix::<f64>::zeros(lin.states.len(), n_ws);
    for i in 0..n_ws {
        let mut u = [0.0; MAX_WS];
        u[i] = 1.0;
        let mut f = [0.0; N_STATE];
        rhs(&veh, 0.0, &x, &modes, &u, &mut f);
        for (row, &k) in lin.states.iter().enumerate() {
            b[(row, i)] = f[k] - f0[k];
        }
    }
    Ok(b)
}

/// Why the linear analysis of a variant gave no answer.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LinearError {
    /// The parameters (with the speed asked for) are not a valid variant.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The eigenvalue problem at this speed has no answer (status `linear_failed`).
    #[error("linear analysis at {speed_m_s:.3} m/s: {source}")]
    Eigen {
        /// The speed linearised at [m/s].
        speed_m_s: f64,
        /// What the eigenvalue solver said.
        source: EigenError,
    },
}

/// Eigenvalues of the linear model at `speed`, as (re, im) pairs, all of them.
pub fn eigenvalues(p: &Params, speed: f64) -> Result<Vec<(f64, f64)>, LinearError> {
    let lin = linearise(p, speed)?;
    eigen::eigenvalues(&lin.jacobian)
        .map(|s| s.values)
        .map_err(|source| LinearError::Eigen {
            speed_m_s: speed,
            source,
        })
}

/// The neutral tolerance for eigenvalues `ev`: 1e-9 × max(1, spectral radius) [1/s].
/// Real parts within ± this are structurally zero (computed as ±1e-12 where the exact
/// value is 0).
pub fn neutral_tolerance(ev: &[(f64, f64)]) -> f64 {
    1e-9 * ev
        .iter()
        .map(|&(r, i)| (r * r + i * i).sqrt())
        .fold(1.0, f64::max)
}

/// Modes (one per real eigenvalue or complex pair), least damped first, each named
/// from its eigenvector.
pub fn modes(p: &Params, speed: f64) -> Result<Vec<Mode>, LinearError> {
    let lin = linearise(p, speed)?;
    let ev = eigen::eigenvalues(&lin.jacobian)
        .map_err(|source| LinearError::Eigen {
            speed_m_s: speed,
            source,
        })?
        .values;
    let tol = neutral_tolerance(&ev);
    let cfg = crate::physics::config_of(p);
    let mut out: Vec<Mode> = ev
        .into_iter()
        .filter(|&(_, im)| im >= 0.0)
        .map(|(re, im)| {
            let mag = (re * re + im * im).sqrt();
            Mode {
                real: re,
                imag: im,
                frequency_hz: im / (2.0 * std::f64::consts::PI),
                damping_ratio: if mag > 0.0 { -re / mag } else { 0.0 },
                kind: classify(&cfg, &lin, (re, im), tol),
                neutral: re.abs() <= tol,
            }
        })
        .collect();
    out.sort_by(|a, b| b.real.total_cmp(&a.real));
    Ok(out)
}

/// The linear model at one speed, reduced to what a sweep reports ([`at_speed`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtSpeed {
    /// The largest real part of any eigenvalue [1/s] (the growth rate of the
    /// least stable motion; structurally neutral modes give about ±1e-12).
    pub growth_rate: f64,
    /// Whether some mode grows (a real part above [`neutral_tolerance`]).
    pub unstable: bool,
    /// The mode with the least damping ratio −Re λ / |λ| (a real eigenvalue: ±1),
    /// named from its eigenvector, among the eigenvalues with |λ| above the neutral
    /// tolerance (a zero eigenvalue, an IRW's free lateral drift, has no damping
    /// ratio); `None` when there is none.
    pub least_damped: Option<Mode>,
}

/// The growth rate, the stability and the least damped mode of the linear model at
/// `speed` [m/s]: one eigenvalue problem and one eigenvector.
pub fn at_speed(p: &Params, speed: f64) -> Result<AtSpeed, LinearError> {
    let lin = linearise(p, speed)?;
    let ev = eigen::eigenvalues(&lin.jacobian)
        .map_err(|source| LinearError::Eigen {
            speed_m_s: speed,
            source,
        })?
        .values;
    let tol = neutral_tolerance(&ev);
    let growth_rate = ev.iter().map(|e| e.0).fold(f64::NEG_INFINITY, f64::max);
    let zeta = |&(re, im): &(f64, f64)| -re / (re * re + im * im).sqrt();
    let least = ev
        .iter()
        .filter(|&&(re, im)| im >= 0.0 && (re * re + im * im).sqrt() > tol)
        .min_by(|a, b| zeta(a).total_cmp(&zeta(b)));
    let cfg = crate::physics::config_of(p);
    let least_damped = least.map(|&(re, im)| Mode {
        real: re,
        imag: im,
        frequency_hz: im / (2.0 * std::f64::consts::PI),
        damping_ratio: zeta(&(re, im)),
        kind: classify(&cfg, &lin, (re, im), tol),
        neutral: false,
    });
    Ok(AtSpeed {
        growth_rate,
        unstable: growth_rate > tol,
        least_damped,
    })
}

/// An eigenvector of `lin` for the eigenvalue `lambda`, by inverse iteration on
/// J − (λ + δ) I (δ a relative 1e-9 shift off the exact eigenvalue), at most 12
/// iterations; `None` when the shifted matrix is singular to working precision.
pub fn eigenvector(lin: &Linearisation, lambda: (f64, f64)) -> Option<Vec<Complex64>> {
    let n = lin.states.len();
    let mag = (lambda.0 * lambda.0 + lambda.1 * lambda.1).sqrt();
    let shift = Complex64::new(lambda.0 + 1e-9 * mag.max(1e-3), lambda.1);
    let a = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
        let v = Complex64::new(lin.jacobian[(i, j)], 0.0);
        if i == j {
            v - shift
        } else {
            v
        }
    });
    let lu = a.lu();
    let mut v = nalgebra::DVector::<Complex64>::from_fn(n, |i, _| {
        Complex64::new(1.0 + 0.1 * i as f64, 0.05 * i as f64)
    });
    for _ in 0..12 {
        let w = lu.solve(&v)?;
        let norm = w.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        v = w / Complex64::new(norm, 0.0);
    }
    Some(v.iter().copied().collect())
}

/// Names a mode from its eigenvector: the displacement amplitude of each group of
/// states — wheelsets (lateral y, yaw ψ times the contact half gauge), bogie frames (y,
/// ψ times the semi-wheelbase), car body (y, ψ times the semi bogie spacing), and the
/// wheels' rotations and clutch deflections (spin rate / |λ| and deflection, times the
/// wheel radius) — and the largest group names it; an oscillating mode is hunting of
/// its group (of the bogie when wheelsets or frame lead in a vehicle with bogies), or a
/// clutch (DCW) or spin (IRW) oscillation; a real one a divergence (or a spin mode).
pub fn classify(cfg: &Config, lin: &Linearisation, lambda: (f64, f64), tol: f64) -> ModeKind {
    use crate::physics::vehicle::{ws, BODY_STRIDE, CB_BASE, FR_BASE, WS_STRIDE};
    let Some(v) = eigenvector(lin, lambda) else {
        return if lambda.1.abs() > tol {
            ModeKind::WheelsetHunting
        } else {
            ModeKind::Divergence
        };
    };
    let mag = (lambda.0 * lambda.0 + lambda.1 * lambda.1).sqrt().max(1e-6);
    // Lever arms [m] that turn yaw angles into lateral displacements: typical vehicle
    // dimensions, for ranking only.
    let (b, a, lc, r0) = (0.75, 1.0, 5.0, 0.4);
    let mut groups = [0.0f64; 4]; // wheelsets, frames, car body, spin/clutch
    for (k, &idx) in lin.states.iter().enumerate() {
        let c = v[k].norm();
        let (g, w) = if idx < FR_BASE {
            match idx % WS_STRIDE {
                ws::Y => (0, 1.0),
                ws::PSI => (0, b),
                ws::WL | ws::WR => (3, r0 / mag),
                ws::E => (3, r0),
                _ => continue,
            }
        } else if idx < CB_BASE {
            match (idx - FR_BASE) % BODY_STRIDE {
                0 => (1, 1.0),
                1 => (1, a),
                _ => continue,
            }
        } else {
            match (idx - CB_BASE) % BODY_STRIDE {
                0 => (2, 1.0),
                1 => (2, lc),
                _ => continue,
            }
        };
        groups[g] += (c * w).powi(2);
    }
    let lead = (0..4)
        .max_by(|&i, &j| groups[i].total_cmp(&groups[j]))
        .unwrap_or(0);
    let oscillating = lambda.1.abs() > tol;
    match (lead, oscillating) {
        // In a bogie the wheelsets and frame hunt together: bogie hunting.
        (0 | 1, true) if cfg.n_fr() > 0 => ModeKind::BogieHunting,
        (0, true) => ModeKind::WheelsetHunting,
        (1, true) => ModeKind::BogieHunting,
        (2, true) => ModeKind::CarBodyHunting,
        (3, true) if cfg.wheelset == WheelsetKind::Dcw => ModeKind::ClutchOscillation,
        (3, true) => ModeKind::SpinOscillation,
        (3, false) => ModeKind::SpinMode,
        _ => ModeKind::Divergence,
    }
}

/// Largest real part and the eigenvalue that has it, with the threshold above which
/// it counts as growing: 1e-9 × max(1, spectral radius), so that structurally neutral
/// modes (an IRW's free lateral drift) computed as ±1e-12 are not called unstable.
fn leading(p: &Params, speed: f64) -> Result<((f64, f64), f64), LinearError> {
    let ev = eigenvalues(p, speed)?;
    let tol = neutral_tolerance(&ev);
    let lead = ev
        .into_iter()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::NEG_INFINITY, 0.0));
    Ok((lead, tol))
}

/// The leading (largest real part) eigenvalue at `speed`, named.
fn leading_mode(p: &Params, speed: f64) -> Result<((f64, f64), ModeKind), LinearError> {
    let ((re, im), tol) = leading(p, speed)?;
    let lin = linearise(p, speed)?;
    let cfg = crate::physics::config_of(p);
    Ok(((re, im), classify(&cfg, &lin, (re, im.abs()), tol)))
}

/// Whether the linear model is unstable (some mode grows) at `speed`.
pub fn is_unstable(p: &Params, speed: f64) -> Result<bool, LinearError> {
    let ((re, _), tol) = leading(p, speed)?;
    Ok(re > tol)
}

/// How a linear critical-speed search ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SearchStatus {
    /// A critical speed was found in the range: a stable band ends in an instability.
    Found,
    /// Stable from some speed (possibly the lowest) to the end of the range, and no
    /// stable band of the range ends in an instability.
    StableToLimit,
    /// Unstable over the whole range searched (no stable band at all).
    UnstableAtLowestSpeed,
    /// The eigenvalue problem failed at some speed of the search (`linear_failed`);
    /// no critical speed is reported.
    LinearFailed,
}

/// A speed where the linear model changes between stable and unstable.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Crossing {
    /// The speed, bisected to [`SPEED_TOLERANCE`] and reported to 1 mm/s [m/s].
    pub speed_m_s: f64,
    /// True where the model turns unstable with rising speed, false where it turns
    /// stable.
    pub becomes_unstable: bool,
    /// The mode that crosses (the leading mode on the unstable side).
    pub mode: ModeKind,
    /// Its frequency on the unstable side [Hz] (0 for a divergence).
    pub frequency_hz: f64,
}

/// A speed range over which the linear model is stable, or unstable.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Band {
    /// Lower end [m/s].
    pub from_m_s: f64,
    /// Upper end [m/s].
    pub to_m_s: f64,
    /// Whether every mode decays (or is neutral) in the band.
    pub stable: bool,
    /// For an unstable band: the leading mode at the speed where it grows fastest
    /// among the scanned speeds.
    pub mode: Option<ModeKind>,
    /// For an unstable band: its largest growth rate among the scanned speeds [1/s].
    pub max_growth_1_s: Option<f64>,
}

/// Result of a linear critical-speed search: an answer or a stated failure.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CriticalSpeed {
    /// How the search ended.
    pub status: SearchStatus,
    /// The lowest speed at which a stable band ends in an instability [m/s]; `None`
    /// unless `status` is [`SearchStatus::Found`].
    pub critical_speed_m_s: Option<f64>,
    /// Frequency of the mode that goes unstable there [Hz] (0 for a divergence).
    pub hunting_frequency_hz: Option<f64>,
    /// The mode that goes unstable there.
    pub critical_mode: Option<ModeKind>,
    /// Lowest speed searched [m/s].
    pub search_from_m_s: f64,
    /// Highest speed searched [m/s].
    pub search_to_m_s: f64,
    /// True when the model is unstable already at `search_from_m_s`.
    pub unstable_at_lowest_speed: bool,
    /// Every change between stable and unstable in the range, by speed.
    pub crossings: Vec<Crossing>,
    /// The stable and unstable bands between the crossings, covering the range.
    pub bands: Vec<Band>,
    /// For [`SearchStatus::LinearFailed`]: what failed, and at which speed.
    pub failure: Option<String>,
}

impl SearchStatus {
    /// The name in result files (`found`, `stable_to_limit`, ...).
    pub fn name(self) -> &'static str {
        match self {
            SearchStatus::Found => "found",
            SearchStatus::StableToLimit => "stable_to_limit",
            SearchStatus::UnstableAtLowestSpeed => "unstable_at_lowest_speed",
            SearchStatus::LinearFailed => "linear_failed",
        }
    }
}

/// Where the linear model of a variant first loses its stability with rising speed
/// ([`critical_speed_scan`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Onset {
    /// How the search ended ([`SearchStatus`]).
    pub status: SearchStatus,
    /// The linear critical speed V_A, refined to [`SPEED_TOLERANCE`] and rounded to
    /// 1 mm/s [m/s]; `None` unless found.
    pub speed_m_s: Option<f64>,
    /// Frequency of the mode that goes unstable there [Hz] (0 for a divergence).
    pub frequency_hz: Option<f64>,
    /// The mode that goes unstable there.
    pub mode: Option<ModeKind>,
    /// Eigenvalue problems solved.
    pub evaluations: u32,
}

/// At most this many refinement steps per crossing (each one eigenvalue problem):
/// bisection alone needs log2(scan step / [`SPEED_TOLERANCE`]) + 1 ≈ 14 for a 5 m/s
/// scan step; the safeguarded regula falsi needs fewer, never more than 64.
const MAX_REFINE: u32 = 64;

/// The linear critical speed of `p` by a coarse scan (`search.step`, from
/// `search.from` to `search.to`) and a safeguarded regula falsi on the leading real
/// part, for sweeps: about 15–40 eigenvalue problems per variant where
/// [`critical_speed`] (every 0.5 m/s, each band named) solves some 300.
///
/// It answers the same question as [`critical_speed`] — the lowest speed where a
/// stable band ends in an instability — and stops there. Between scan points that are
/// all stable, a parabola through three neighbouring growth rates that peaks above
/// zero inside their span gets one more evaluation at its vertex, so that an unstable
/// band narrower than the scan step but with a smooth growth-rate hump is still found;
/// a band narrower than the step and invisible to that test can be missed (use a
/// smaller `scan_step`, or `railsweep linear`). The refinement keeps a bracket
/// [stable, unstable] and takes the Illinois regula falsi step (bisection whenever two
/// steps have not halved the bracket), to a width of [`SPEED_TOLERANCE`].
///
/// `Err` for parameters that are not a valid variant (at some speed of the range);
/// an eigenvalue problem with no answer gives [`SearchStatus::LinearFailed`].
pub fn critical_speed_scan(
    p: &Params,
    search: crate::sweep::LinearSearch,
) -> Result<Onset, ParamError> {
    let mut evaluations = 0u32;
    let mut onset = Onset {
        status: SearchStatus::StableToLimit,
        speed_m_s: None,
        frequency_hz: None,
        mode: None,
        evaluations: 0,
    };
    let failed = |mut o: Onset, e: LinearError, n: u32| match e {
        LinearError::Param(e) => Err(e),
        LinearError::Eigen { .. } => {
            o.status = SearchStatus::LinearFailed;
            o.evaluations = n;
            Ok(o)
        }
    };
    // g(V): the leading real part above the neutral tolerance (> 0: unstable).
    let mut g = |v: f64| -> Result<f64, LinearError> {
        evaluations += 1;
        let ((re, _), tol) = leading(p, v)?;
        Ok(re - tol)
    };
    let n = ((search.to - search.from) / search.step).ceil().max(1.0) as usize;
    let speed_at = |k: usize| (search.from + k as f64 * search.step).min(search.to);
    // The scan, up to the first stable-to-unstable change.
    let mut seen_stable = false;
    let mut prev: Vec<(f64, f64)> = Vec::with_capacity(3); // last scan points (v, g)
    let mut bracket = None;
    for k in 0..=n {
        let v = speed_at(k);
        let gv = match g(v) {
            Ok(x) => x,
            Err(e) => return failed(onset, e, evaluations),
        };
        if gv > 0.0 {
            if let Some(&(lo, glo)) = prev.last().filter(|_| seen_stable) {
                bracket = Some(((lo, glo), (v, gv)));
                break;
            }
            prev.clear();
        } else {
            seen_stable = true;
            prev.push((v, gv));
            if prev.len() > 3 {
                prev.remove(0);
            }
            if let [a, b, c] = prev[..] {
                if let Some(vx) = hump_above_zero(a, b, c) {
                    let gx = match g(vx) {
                        Ok(x) => x,
                        Err(e) => return failed(onset, e, evaluations),
                    };
                    if gx > 0.0 {
                        let lo = if vx > b.0 { b } else { a };
                        bracket = Some((lo, (vx, gx)));
                        break;
                    }
                }
            }
        }
        if k == n {
            break;
        }
    }
    let Some(((mut a, mut fa), (mut b, mut fb))) = bracket else {
        onset.status = if seen_stable {
            SearchStatus::StableToLimit
        } else {
            SearchStatus::UnstableAtLowestSpeed
        };
        onset.evaluations = evaluations;
        return Ok(onset);
    };
    // Refinement: fa <= 0 < fb throughout.
    let mut widths = [b - a; 2];
    let mut last_side = 0i8;
    for it in 0..MAX_REFINE {
        let w = b - a;
        if w <= SPEED_TOLERANCE {
            break;
        }
        let stalled = it >= 2 && w > 0.5 * widths[0];
        let mut c = a - fa * (b - a) / (fb - fa);
        if stalled || c.is_nan() || c <= a || c >= b {
            c = 0.5 * (a + b);
        }
        widths = [widths[1], w];
        let fc = match g(c) {
            Ok(x) => x,
            Err(e) => return failed(onset, e, evaluations),
        };
        if fc > 0.0 {
            (b, fb) = (c, fc);
            if last_side == 1 {
                fa *= 0.5; // Illinois: the end that stayed counts half
            }
            last_side = 1;
        } else {
            (a, fa) = (c, fc);
            if last_side == -1 {
                fb *= 0.5;
            }
            last_side = -1;
        }
    }
    let at = (0.5 * (a + b) * 1e3).round() / 1e3;
    let ((_, im), kind) = match leading_mode(p, b) {
        Ok(m) => m,
        Err(e) => return failed(onset, e, evaluations),
    };
    evaluations += 1;
    onset.status = SearchStatus::Found;
    onset.speed_m_s = Some(at);
    onset.frequency_hz = Some(im.abs() / (2.0 * std::f64::consts::PI));
    onset.mode = Some(kind);
    onset.evaluations = evaluations;
    Ok(onset)
}

/// The vertex of the parabola through three scan points `(v, g)` when it is a maximum
/// above zero strictly inside their span: where an unstable band narrower than the
/// scan step may hide.
fn hump_above_zero(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> Option<f64> {
    // Newton's divided differences.
    let d1 = (b.1 - a.1) / (b.0 - a.0);
    let d2 = (c.1 - b.1) / (c.0 - b.0);
    let curv = (d2 - d1) / (c.0 - a.0);
    // Only a maximum (negative curvature; NaN from coincident speeds is none).
    if curv.is_nan() || curv >= 0.0 {
        return None;
    }
    // g(v) = a.1 + d1 (v − a.0) + curv (v − a.0)(v − b.0)
    let vx = 0.5 * (a.0 + b.0) - d1 / (2.0 * curv);
    let gx = a.1 + d1 * (vx - a.0) + curv * (vx - a.0) * (vx - b.0);
    (vx > a.0 && vx < c.0 && gx > 0.0).then_some(vx)
}

/// Scan step of the critical-speed search [m/s]: bands narrower than this can be
/// missed.
pub const SCAN_STEP: f64 = 0.5;
/// Bisection tolerance of the critical-speed search [m/s]; results are rounded to 1 mm/s.
pub const SPEED_TOLERANCE: f64 = 1e-3;

/// Scans [`from`, `to`] in steps of [`SCAN_STEP`] for the stability of the linear model
/// (some real part above the neutral tolerance: unstable), bisects every change to
/// [`SPEED_TOLERANCE`], and reports the stable and unstable bands, every crossing with
/// the mode that crosses, and the critical speed: the lowest speed where a stable band
/// ends. A model unstable at the lowest speed (e.g. a slowly growing mode at walking
/// pace) is thus searched on, not given up on. Every eigenvalue problem is bounded, so
/// the search always ends; [`SearchStatus::LinearFailed`] names the speed where the
/// eigenvalue iteration gave up. `Err` only for parameters that are not a valid
/// variant at some speed of the range.
pub fn critical_speed(p: &Params, from: f64, to: f64) -> Result<CriticalSpeed, ParamError> {
    let mut result = CriticalSpeed {
        status: SearchStatus::StableToLimit,
        critical_speed_m_s: None,
        hunting_frequency_hz: None,
        critical_mode: None,
        search_from_m_s: from,
        search_to_m_s: to,
        unstable_at_lowest_speed: false,
        crossings: Vec::new(),
        bands: Vec::new(),
        failure: None,
    };
    let failed = |mut r: CriticalSpeed, e: LinearError| match e {
        LinearError::Param(e) => Err(e),
        e @ LinearError::Eigen { .. } => {
            r.status = SearchStatus::LinearFailed;
            r.failure = Some(e.to_string());
            r.crossings.clear();
            r.bands.clear();
            Ok(r)
        }
    };
    // The scan: growth rate and stability at every step.
    let n = ((to - from) / SCAN_STEP).ceil().max(1.0) as usize;
    let mut scan: Vec<(f64, f64, bool)> = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let v = (from + k as f64 * SCAN_STEP).min(to);
        match leading(p, v) {
            Ok(((re, _), tol)) => scan.push((v, re, re > tol)),
            Err(e) => return failed(result, e),
        }
    }
    result.unstable_at_lowest_speed = scan[0].2;
    // Bisect every change of state between neighbouring scan speeds.
    let mut band_start = from;
    let mut worst: Option<(f64, f64)> = None; // (growth, speed) of the current band
    for k in 0..scan.len() {
        let (v, re, unstable) = scan[k];
        if unstable && worst.is_none_or(|(g, _)| re > g) {
            worst = Some((re, v));
        }
        let Some(&(v_next, _, next_unstable)) = scan.get(k + 1) else {
            break;
        };
        if next_unstable == unstable {
            continue;
        }
        let (mut lo, mut hi) = (v, v_next);
        // At most log2(SCAN_STEP / SPEED_TOLERANCE) + 1 = 10 halvings.
        while hi - lo > SPEED_TOLERANCE {
            let mid = 0.5 * (lo + hi);
            match is_unstable(p, mid) {
                Ok(u) if u == unstable => lo = mid,
                Ok(_) => hi = mid,
                Err(e) => return failed(result, e),
            }
        }
        let at = (0.5 * (lo + hi) * 1e3).round() / 1e3;
        let unstable_side = if unstable { lo } else { hi };
        let ((_, im), kind) = match leading_mode(p, unstable_side) {
            Ok(m) => m,
            Err(e) => return failed(result, e),
        };
        result.crossings.push(Crossing {
            speed_m_s: at,
            becomes_unstable: !unstable,
            mode: kind,
            frequency_hz: im.abs() / (2.0 * std::f64::consts::PI),
        });
        result.bands.push(band(p, band_start, at, unstable, worst)?);
        band_start = at;
        worst = None;
    }
    let last_unstable = scan.last().is_some_and(|s| s.2);
    result
        .bands
        .push(band(p, band_start, to, last_unstable, worst)?);
    if let Some(c) = result.crossings.iter().find(|c| c.becomes_unstable) {
        result.status = SearchStatus::Found;
        result.critical_speed_m_s = Some(c.speed_m_s);
        result.hunting_frequency_hz = Some(c.frequency_hz);
        result.critical_mode = Some(c.mode);
    } else if result.bands.iter().all(|b| !b.stable) {
        result.status = SearchStatus::UnstableAtLowestSpeed;
    }
    Ok(result)
}

fn band(
    p: &Params,
    from: f64,
    to: f64,
    unstable: bool,
    worst: Option<(f64, f64)>,
) -> Result<Band, ParamError> {
    let mode = match (unstable, worst) {
        (true, Some((_, v))) => match leading_mode(p, v) {
            Ok((_, kind)) => Some(kind),
            Err(LinearError::Param(e)) => return Err(e),
            Err(_) => None,
        },
        _ => None,
    };
    Ok(Band {
        from_m_s: from,
        to_m_s: to,
        stable: !unstable,
        mode,
        max_growth_1_s: if unstable { worst.map(|w| w.0) } else { None },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::vehicle::{ws, CB_BASE, FR_BASE};

    /// An IRW wheelset with no lateral spring and no gravitational stiffness drifts
    /// freely sideways: a zero eigenvalue, which has no damping ratio. The least damped
    /// mode of `at_speed` is the least damped of the other eigenvalues (from the full
    /// mode table), never the zero one (whose ζ = ∓1 would otherwise win or tie).
    #[test]
    fn least_damped_mode_skips_the_zero_eigenvalue_of_a_free_drift() {
        let mut p = Params::default();
        p.set_text("vehicle", "wheelset").unwrap();
        p.set_text("wheelset.kind", "irw").unwrap();
        p.set(P::PrimaryKy, 0.0).unwrap();
        p.set_text("contact.gravitational_stiffness", "false")
            .unwrap();
        let speed = 20.0;
        let modes = modes(&p, speed).unwrap();
        let ev: Vec<(f64, f64)> = modes.iter().map(|m| (m.real, m.imag)).collect();
        let tol = neutral_tolerance(&ev);
        let size = |m: &Mode| m.real.hypot(m.imag);
        assert!(
            modes.iter().any(|m| size(m) <= tol),
            "the free drift gives a zero eigenvalue: {ev:?}"
        );
        let want = modes
            .iter()
            .filter(|m| m.imag >= 0.0 && size(m) > tol)
            .map(|m| m.damping_ratio)
            .fold(f64::INFINITY, f64::min);
        let at = at_speed(&p, speed).unwrap();
        let least = at.least_damped.expect("non-zero modes exist");
        assert!(size(&least) > tol, "{least:?}");
        assert_eq!(least.damping_ratio, want);
        assert!(least.damping_ratio.abs() < 1.0, "an oscillation: {least:?}");
    }

    /// The hump test finds the vertex of a parabola that peaks above zero between
    /// three stable scan points, and nothing for one that stays below zero or bends up.
    #[test]
    fn hump_above_zero_finds_a_band_between_stable_scan_points() {
        let g = |v: f64| 0.5 - (v - 10.0) * (v - 10.0) / 10.0;
        let at = |v: f64| (v, g(v));
        let vx = hump_above_zero(at(7.5), at(12.5), at(17.5)).expect("a hump");
        assert!((vx - 10.0).abs() < 1e-12, "{vx}");
        let low = |v: f64| (v, g(v) - 1.0);
        assert_eq!(hump_above_zero(low(7.5), low(12.5), low(17.5)), None);
        let up = |v: f64| (v, -g(v) - 1.0);
        assert_eq!(hump_above_zero(up(7.5), up(12.5), up(17.5)), None);
        // A peak outside the three points' span is not theirs.
        assert_eq!(hump_above_zero(at(12.5), at(17.5), at(22.5)), None);
    }

    /// Two uncoupled oscillators, one on the car body's lateral motion (1 Hz) and one on
    /// a wheelset's (5 Hz), with a frame at rest: each eigenvalue's mode is named after
    /// its own body.
    #[test]
    fn classify_names_the_body_that_moves() {
        let states = vec![ws::Y, ws::VY, FR_BASE, FR_BASE + 2, CB_BASE, CB_BASE + 2];
        let w = |f: f64| 2.0 * std::f64::consts::PI * f;
        let mut j = DMatrix::<f64>::zeros(6, 6);
        // wheelset: y'' = −w² y − 0.1 y'
        j[(0, 1)] = 1.0;
        j[(1, 0)] = -w(5.0).powi(2);
        j[(1, 1)] = -0.1;
        // frame: heavily damped, real
        j[(2, 3)] = 1.0;
        j[(3, 2)] = -1.0;
        j[(3, 3)] = -50.0;
        // car body
        j[(4, 5)] = 1.0;
        j[(5, 4)] = -w(1.0).powi(2);
        j[(5, 5)] = -0.1;
        let lin = Linearisation {
            states,
            jacobian: j,
        };
        let cfg = crate::physics::config_of(&{
            let mut p = Params::default();
            p.set_text("vehicle", "half_car").unwrap();
            p
        });
        let ev = eigen::eigenvalues(&lin.jacobian).unwrap().values;
        let tol = neutral_tolerance(&ev);
        for &(re, im) in ev.iter().filter(|e| e.1 > 0.0) {
            let kind = classify(&cfg, &lin, (re, im), tol);
            if (im - w(5.0)).abs() < 1.0 {
                assert_eq!(kind, ModeKind::BogieHunting);
            } else {
                assert_eq!(kind, ModeKind::CarBodyHunting, "{im}");
            }
        }
        let real = ev.iter().find(|e| e.1 == 0.0).unwrap();
        assert_eq!(classify(&cfg, &lin, *real, tol), ModeKind::Divergence);
    }
}
