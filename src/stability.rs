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
use nalgebra::DMatrix;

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

/// Whether the clutch is linearised stuck.
fn clutch_stuck(p: &Params) -> bool {
    p.get(P::ClutchStickTorque) > 0.0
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

/// Modes (one per real eigenvalue or complex pair), least damped first.
pub fn modes(p: &Params, speed: f64) -> Result<Vec<Mode>, LinearError> {
    let mut out: Vec<Mode> = eigenvalues(p, speed)?
        .into_iter()
        .filter(|&(_, im)| im >= 0.0)
        .map(|(re, im)| {
            let mag = (re * re + im * im).sqrt();
            Mode {
                real: re,
                imag: im,
                frequency_hz: im / (2.0 * std::f64::consts::PI),
                damping_ratio: if mag > 0.0 { -re / mag } else { 0.0 },
            }
        })
        .collect();
    out.sort_by(|a, b| b.real.total_cmp(&a.real));
    Ok(out)
}

/// Largest real part and the eigenvalue that has it, with the threshold above which
/// it counts as growing: 1e-9 × max(1, spectral radius), so that structurally neutral
/// modes (an IRW's free lateral drift) computed as ±1e-12 are not called unstable.
fn leading(p: &Params, speed: f64) -> Result<((f64, f64), f64), LinearError> {
    let ev = eigenvalues(p, speed)?;
    let radius = ev
        .iter()
        .map(|&(r, i)| (r * r + i * i).sqrt())
        .fold(1.0, f64::max);
    let lead = ev
        .into_iter()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::NEG_INFINITY, 0.0));
    Ok((lead, 1e-9 * radius))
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
    /// A critical speed was found in the range.
    Found,
    /// Stable over the whole range.
    StableToLimit,
    /// Already unstable at the lowest speed searched.
    UnstableAtLowestSpeed,
    /// The eigenvalue problem failed at some speed of the search (`linear_failed`);
    /// no critical speed is reported.
    LinearFailed,
}

/// Result of a linear critical-speed search: an answer or a stated failure.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CriticalSpeed {
    /// How the search ended.
    pub status: SearchStatus,
    /// Lowest speed at which a mode starts to grow [m/s]; `None` unless `status` is
    /// [`SearchStatus::Found`].
    pub critical_speed_m_s: Option<f64>,
    /// Frequency of the mode that goes unstable, at the critical speed [Hz]
    /// (0 for a non-oscillatory divergence).
    pub hunting_frequency_hz: Option<f64>,
    /// Lowest speed searched [m/s].
    pub search_from_m_s: f64,
    /// Highest speed searched [m/s].
    pub search_to_m_s: f64,
    /// True when the model is unstable already at `search_from_m_s`.
    pub unstable_at_lowest_speed: bool,
    /// For [`SearchStatus::LinearFailed`]: what failed, and at which speed.
    pub failure: Option<String>,
}

/// Scan step of the critical-speed search [m/s].
pub const SCAN_STEP: f64 = 0.5;
/// Bisection tolerance of the critical-speed search [m/s]; results are rounded to 1 mm/s.
pub const SPEED_TOLERANCE: f64 = 1e-3;

/// Finds the lowest speed in [`from`, `to`] where the largest real part crosses zero:
/// a scan in steps of [`SCAN_STEP`], then bisection to [`SPEED_TOLERANCE`]. Every
/// eigenvalue problem is bounded, so the search always ends: with a speed, "stable to
/// the limit", "unstable at the lowest speed", or [`SearchStatus::LinearFailed`] naming
/// the speed where the eigenvalue iteration gave up. `Err` only for parameters that
/// are not a valid variant at some speed of the range.
pub fn critical_speed(p: &Params, from: f64, to: f64) -> Result<CriticalSpeed, ParamError> {
    let mut result = CriticalSpeed {
        status: SearchStatus::StableToLimit,
        critical_speed_m_s: None,
        hunting_frequency_hz: None,
        search_from_m_s: from,
        search_to_m_s: to,
        unstable_at_lowest_speed: false,
        failure: None,
    };
    let failed = |mut r: CriticalSpeed, e: LinearError| match e {
        LinearError::Param(e) => Err(e),
        e @ LinearError::Eigen { .. } => {
            r.status = SearchStatus::LinearFailed;
            r.failure = Some(e.to_string());
            Ok(r)
        }
    };
    match is_unstable(p, from) {
        Ok(true) => {
            result.status = SearchStatus::UnstableAtLowestSpeed;
            result.unstable_at_lowest_speed = true;
            return Ok(result);
        }
        Ok(false) => {}
        Err(e) => return failed(result, e),
    }
    let mut lo = from;
    let mut hi = None;
    let n = ((to - from) / SCAN_STEP).ceil() as usize;
    for k in 1..=n {
        let v = (from + k as f64 * SCAN_STEP).min(to);
        match is_unstable(p, v) {
            Ok(true) => {
                hi = Some(v);
                break;
            }
            Ok(false) => lo = v,
            Err(e) => return failed(result, e),
        }
    }
    let Some(mut hi) = hi else {
        return Ok(result);
    };
    // At most log2(SCAN_STEP / SPEED_TOLERANCE) + 1 = 10 halvings.
    while hi - lo > SPEED_TOLERANCE {
        let mid = 0.5 * (lo + hi);
        match is_unstable(p, mid) {
            Ok(true) => hi = mid,
            Ok(false) => lo = mid,
            Err(e) => return failed(result, e),
        }
    }
    let im = match leading(p, hi) {
        Ok(((_, im), _)) => im,
        Err(e) => return failed(result, e),
    };
    result.status = SearchStatus::Found;
    // reported to 1 mm/s (the bisection bracket is at most that wide)
    result.critical_speed_m_s = Some((0.5 * (lo + hi) * 1e3).round() / 1e3);
    result.hunting_frequency_hz = Some(im.abs() / (2.0 * std::f64::consts::PI));
    Ok(result)
}
