//! The stability verdict of a fixed-speed run, from the growth of the oscillation.
//!
//! A threshold on |y| at the end of a short run does not tell hunting from a slowly
//! decaying motion (railsweep issue 7: 38 of 217 "unstable" quickstart variants were
//! stable by their eigenvalues). What decides stability is whether the oscillation
//! grows, so the verdict compares the oscillation amplitude of successive windows:
//!
//! * the run is cut into [`WINDOWS`] equal verdict windows (the first one also takes
//!   the remainder steps); in each, the amplitude A is half the peak-to-peak lateral
//!   displacement, largest over the wheelsets (a steady curving offset is not an
//!   oscillation), and the number of sign changes of wheelset 1's lateral velocity is
//!   counted (two per period);
//! * with A₃ … A₇ the last [`KEPT_WINDOWS`] windows' amplitudes and T_w the window
//!   length, the growth rate over a pair of windows is g = ln(Aₖ₊₁/Aₖ)/T_w, and
//!   g₄ … g₇ are the last four. For a linear model dominated by its least-damped mode,
//!   A ∝ e^{σt} and g ≈ σ = max Re λ: the time-domain counterpart of the eigenvalue
//!   verdict (measured: g₇ within 0.003 1/s of σ on the quickstart grid);
//! * **decaying** when every one of g₄ … g₇ is below −tol, or when the amplitude of the
//!   last two windows is below [`AMPLITUDE_FLOOR`] (settled: what is left is rounding);
//!   **growing** when every one is above tol; otherwise **limit_cycle**: a sustained
//!   oscillation, steady or irregular, that neither grew nor decayed by more than `tol`
//!   over each of the last four pairs (hunting with bounded amplitude, reported as
//!   `amplitude`); **diverged** when the run left `solver.max_lateral` or became
//!   non-finite; **undetermined** when a judged window holds fewer than [`MIN_TURNS`]
//!   sign changes but some (less than 1.5 periods of its motion: its peak-to-peak
//!   depends on the phase, so no growth can be read off).
//! * Why four pairs: a DCW whose clutch sticks and slips hunts in bursts, its amplitude
//!   rising and collapsing over several windows. Judged on the last two pairs (g₆ and
//!   g₇, the rule until 2026-12-25), 72 of the 146 runs of `dcw-conicity-vs-clutch`'s
//!   slice at 1 kN·m·s/rad called decaying at the default 10.4 s (0.1 to 8 mm then)
//!   were still hunting when run 16 times as long. None of them decays in each of its
//!   last four pairs; all 74 that do settle do (docs/reliability.md, "Irregular
//!   oscillations").
//!
//! Unstable means growing, limit_cycle or diverged. The run must be long enough for
//! the slowest motion it judges: [`reference_period`] estimates the slowest period of a
//! variant (kinematic hunting, Klingel; the bodies on their suspensions), and a run
//! needs [`PERIODS_PER_WINDOW`] of them per window ([`min_duration`]). `run` derives its
//! default duration from it and refuses shorter runs (docs/reliability.md).

use crate::engine::{Run, VariantResult};
use crate::params::{Params, P};
use crate::physics::accumulators::{flat, KEPT_WINDOWS};
use crate::physics::vehicle::{config_of, Vehicle, VehicleKind, WheelsetKind};

/// Verdict windows per run.
pub const WINDOWS: u32 = 8;
/// Periods of the slowest motion ([`reference_period`]) each window must span.
pub const PERIODS_PER_WINDOW: f64 = 2.0;
/// Fewest sign changes of wheelset 1's lateral velocity a judged window needs when it
/// has any (1.5 periods).
pub const MIN_TURNS: f32 = 3.0;
/// Oscillation amplitude below which a variant counts as settled [m] (0.1 µm; the
/// rounding noise of a steady curving offset of millimetres in `f32` is ~1e-10 m).
pub const AMPLITUDE_FLOOR: f64 = 1e-7;
/// Smallest oscillation amplitude a growth rate or a frequency is read from [m]:
/// `f32`'s smallest normal number, 2⁻¹²⁶ ≈ 1.18e-38. Below it the state carries fewer
/// than 24 significant bits, and what is read off it drifts from the motion the model
/// has. Measured against the `f64` integration of the same variant (`simulate --from`,
/// one `dcw-conicity-vs-clutch` variant run 10.4 to 11.0 s; docs/reliability.md): the
/// growth rate 0.002 1/s off at 14 bits and 0.11 1/s off at 7 bits, the growth
/// tolerance being 0.01 1/s; the frequency 5 % off at 14 bits, and 2.2 times the
/// `f64` one at 17 bits in another variant. A Vulkan device may also flush subnormal
/// numbers to zero (docs/consistency.md), which leaves these rates empty there too:
/// the rule gives the same empty cell on both back ends.
pub const RESOLVED_AMPLITUDE: f64 = f32::MIN_POSITIVE as f64;
/// Default growth-rate tolerance [1/s]: an amplitude changing by less than about 1 %
/// per second is neither growing nor decaying (`scenario.growth_tolerance`).
pub const DEFAULT_GROWTH_TOLERANCE: f64 = 0.01;

/// What a variant's run says about its stability (the `status` column).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The oscillation decays (stable).
    Decaying,
    /// A sustained oscillation of bounded amplitude (hunting).
    LimitCycle,
    /// The oscillation grows.
    Growing,
    /// Left `solver.max_lateral` or became non-finite.
    Diverged,
    /// The run is too short for this variant's motion to be judged.
    Undetermined,
    /// Refused before the run (`--skip-invalid`); not integrated.
    Invalid,
    /// `linear_stability`: every mode of the linear model decays (or is neutral) at the
    /// speed.
    Stable,
    /// `linear_stability`: some mode of the linear model grows at the speed.
    Unstable,
    /// `linear_stability`: the eigenvalue problem at the speed had no answer.
    LinearFailed,
    /// `critical_speed`: the critical speed was bracketed to the tolerance.
    Found,
    /// `critical_speed`: no hunting up to the highest speed searched.
    StableToLimit,
    /// `critical_speed`: hunting already at the lowest speed searched.
    UnstableAtLowestSpeed,
    /// `self_centering`: back inside the centre band at the end of the run.
    Centred,
    /// `self_centering`: outside the centre band at the end of the run.
    NotCentred,
    /// `curving`: every safety criterion met (Y/Q below Nadal's limit, ΣY below
    /// Prud'homme's, K_s ≥ 1).
    WithinLimits,
    /// `curving`: some safety criterion exceeded (`reason` names the first).
    LimitExceeded,
}

impl Status {
    /// Every status.
    pub const ALL: [Status; 16] = [
        Status::Decaying,
        Status::LimitCycle,
        Status::Growing,
        Status::Diverged,
        Status::Undetermined,
        Status::Invalid,
        Status::Stable,
        Status::Unstable,
        Status::LinearFailed,
        Status::Found,
        Status::StableToLimit,
        Status::UnstableAtLowestSpeed,
        Status::Centred,
        Status::NotCentred,
        Status::WithinLimits,
        Status::LimitExceeded,
    ];

    /// The name in results (`decaying`, `limit_cycle`, …).
    pub fn name(self) -> &'static str {
        match self {
            Status::Decaying => "decaying",
            Status::LimitCycle => "limit_cycle",
            Status::Growing => "growing",
            Status::Diverged => "diverged",
            Status::Undetermined => "undetermined",
            Status::Invalid => "invalid",
            Status::Stable => "stable",
            Status::Unstable => "unstable",
            Status::LinearFailed => "linear_failed",
            Status::Found => "found",
            Status::StableToLimit => "stable_to_limit",
            Status::UnstableAtLowestSpeed => "unstable_at_lowest_speed",
            Status::Centred => "centred",
            Status::NotCentred => "not_centred",
            Status::WithinLimits => "within_limits",
            Status::LimitExceeded => "limit_exceeded",
        }
    }

    /// Looks a status up by its name.
    pub fn from_name(name: &str) -> Option<Status> {
        Status::ALL.iter().copied().find(|s| s.name() == name)
    }

    /// The stable/unstable verdict; `None` where there is none (undetermined, invalid).
    pub fn unstable(self) -> Option<bool> {
        match self {
            Status::Decaying | Status::Stable => Some(false),
            Status::LimitCycle | Status::Growing | Status::Diverged | Status::Unstable => {
                Some(true)
            }
            Status::Undetermined
            | Status::Invalid
            | Status::LinearFailed
            | Status::Found
            | Status::StableToLimit
            | Status::UnstableAtLowestSpeed
            | Status::Centred
            | Status::NotCentred
            | Status::WithinLimits
            | Status::LimitExceeded => None,
        }
    }
}

/// The verdict of one variant and the numbers it rests on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Judgement {
    /// The verdict.
    pub status: Status,
    /// g₇, the growth rate of the oscillation amplitude over the last two windows [1/s];
    /// `None` when diverged, when an amplitude is below [`RESOLVED_AMPLITUDE`] (0
    /// included), or when a judged window is shorter than the motion
    /// (`window_shorter_than_motion`: its peak-to-peak depends on the phase).
    pub growth_rate: Option<f64>,
    /// A₇, the oscillation amplitude in the last window [m]; `None` when diverged.
    pub amplitude: Option<f64>,
    /// Frequency of wheelset 1's lateral motion in the last window, from its velocity's
    /// sign changes: n of them from t₁ to t_n span n − 1 half periods, so
    /// f = (n − 1) / (2 (t_n − t₁)) [Hz]; `None` when diverged, with fewer than two, or
    /// when the amplitude is below [`RESOLVED_AMPLITUDE`].
    pub frequency: Option<f64>,
    /// The spread of the judged pairs' growth rates, max − min of g₄ … g₇ (fewer where
    /// the track was not yet quiet, [`quiet_from`]) [1/s]: about 0 for an exponential
    /// decay or growth and for a steady limit cycle, large for an irregular hunt (a DCW
    /// clutch sticking and slipping). `None` where `growth_rate` is, and with fewer than
    /// two judged pairs.
    pub rate_spread: Option<f64>,
    /// Why the status is `undetermined` (a code for the `reason` column).
    pub reason: Option<&'static str>,
}

impl Judgement {
    /// No numbers, only a status.
    pub fn bare(status: Status) -> Self {
        Judgement {
            status,
            growth_rate: None,
            amplitude: None,
            frequency: None,
            rate_spread: None,
            reason: None,
        }
    }
}

/// Judges one variant's result of `run` with its parameters `p` (its time step, and
/// [`quiet_from`] its track), growth tolerance `tol` [1/s].
pub fn judge_variant(r: &VariantResult, run: &Run, p: &Params, tol: f64) -> Judgement {
    judge(r, run, p.get(P::TimeStep), tol, quiet_from(p))
}

/// The time from which every wheelset of a variant runs on tangent, smooth track [s]:
/// the rear wheelset past the end of the curve's exit transition and past the
/// irregularity's bump; 0 without track input. Before it the motion is forced: a rise
/// of the amplitude there is the track's doing (a curve's exit re-exciting a bogie that
/// had settled on the arc, `metrics::stability_at_speed_columns_match_…`'s variants),
/// not the vehicle's.
pub fn quiet_from(p: &Params) -> f64 {
    // Tangent, smooth track (most sweeps): no vehicle to build.
    if !config_of(p).track {
        return 0.0;
    }
    let Ok(veh) = Vehicle::<f64>::from_params(p) else {
        return 0.0;
    };
    if veh.v <= 0.0 {
        return 0.0;
    }
    let t = &veh.track;
    let mut end = f64::NEG_INFINITY;
    if t.kappa0 != 0.0 || t.cant0 != 0.0 {
        end = end.max(t.s_end);
    }
    if t.irr_amp16 != 0.0 && t.irr_inv_len > 0.0 {
        end = end.max(t.irr_start + 1.0 / t.irr_inv_len);
    }
    let rear = (0..veh.config.n_ws())
        .map(|i| veh.x_ws[i])
        .fold(f64::INFINITY, f64::min);
    ((end - rear) / veh.v).max(0.0)
}

/// Judges one variant's result of `run` (time step `dt`, growth tolerance `tol` [1/s]);
/// the pairs of windows before `quiet` [s] ([`quiet_from`]) are left out of the trend,
/// but for the last two.
pub fn judge(r: &VariantResult, run: &Run, dt: f64, tol: f64, quiet: f64) -> Judgement {
    if r.diverged {
        return Judgement::bare(Status::Diverged);
    }
    if run.verdict_len == 0 {
        return Judgement {
            reason: Some("run_shorter_than_windows"),
            ..Judgement::bare(Status::Undetermined)
        };
    }
    let tw = run.verdict_len as f64 * dt;
    // Windows 0 … NEWEST of the kept ones, oldest first.
    const NEWEST: usize = KEPT_WINDOWS - 1;
    let amp = |k: usize| r.accum[flat::AMP + k] as f64;
    let turns = |k: usize| r.accum[flat::TURNS + k];
    let span = r.accum[flat::TURN_SPAN] as f64;
    let resolved = |a: f64| a >= RESOLVED_AMPLITUDE;
    // The growth rate from window k to window k + 1.
    let rate = |k: usize| {
        let (a, b) = (amp(k), amp(k + 1));
        (resolved(a) && resolved(b)).then(|| (b / a).ln() / tw)
    };
    let (a1, a2) = (amp(NEWEST - 1), amp(NEWEST));
    let mut j = Judgement {
        status: Status::Undetermined,
        growth_rate: rate(NEWEST - 1),
        amplitude: Some(a2),
        // n sign changes span n − 1 half periods.
        frequency: (turns(NEWEST) >= 2.0 && span > 0.0 && resolved(a2))
            .then(|| (turns(NEWEST) as f64 - 1.0) / (2.0 * span)),
        rate_spread: None,
        reason: None,
    };
    // The judged pairs: the last ones whose amplitudes are resolved, newest first (all
    // of them unless the motion started within the kept windows), and that start once
    // the track is tangent and smooth (the last two whenever). Only the last two
    // windows must hold 1.5 periods: the last pair gives the reported rate, and the
    // earlier pairs only veto a trend (checking theirs too left 7 of the quickstart's
    // decaying runs at conicity 0.02, whose windows hold 2 or 3 sign changes each,
    // undetermined).
    let first_kept = WINDOWS as usize - KEPT_WINDOWS;
    let start = |k: usize| {
        (run.verdict_start as f64 + ((first_kept + k) as f64) * run.verdict_len as f64) * dt
    };
    let rates: Vec<f64> = (0..NEWEST)
        .rev()
        .take_while(|&k| k + 2 >= NEWEST || start(k) >= quiet)
        .map_while(rate)
        .collect();
    if rates.len() >= 2 && j.growth_rate.is_some() {
        let (lo, hi) = rates
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &g| {
                (lo.min(g), hi.max(g))
            });
        j.rate_spread = Some(hi - lo);
    }
    if a1 < AMPLITUDE_FLOOR && a2 < AMPLITUDE_FLOOR {
        j.status = Status::Decaying;
        return j;
    }
    let short = |t: f32| t > 0.0 && t < MIN_TURNS;
    if short(turns(NEWEST - 1)) || short(turns(NEWEST)) {
        // Less than 1.5 periods in a window: its peak-to-peak, and so the ratio of two
        // windows', depends on the phase. No rate is read (it had been written, and
        // painted on the growth rate's map beside the judged runs).
        j.reason = Some("window_shorter_than_motion");
        j.growth_rate = None;
        j.rate_spread = None;
        return j;
    }
    if rates.len() < 2 {
        // The motion started from nothing (0, or below f32's normal range) within the
        // last windows (a track input late in the run): no growth rate to read.
        j.reason = Some("motion_started_late");
        return j;
    }
    // A trend only where every judged pair shows it: an oscillation that rises and
    // falls between windows is sustained, whatever its last pair does.
    j.status = if rates.iter().all(|&g| g > tol) {
        Status::Growing
    } else if rates.iter().all(|&g| g < -tol) {
        Status::Decaying
    } else {
        Status::LimitCycle
    };
    j
}

/// Estimate of the slowest period of motion of a variant at its speed [s], the longest
/// of: the kinematic (Klingel) hunting period 2π/(V·√(λ/(b r0))) of a solid or coupled
/// wheelset, lengthened by √(1 + a²/b²) for two wheelsets in one frame (a the semi
/// wheelbase; the rigid-bogie wavelength, longer than any flexible bogie's); and the
/// lateral and yaw periods of the wheelsets, frames and car body on their springs.
/// `None` when a period is unbounded (zero conicity with a solid axle, a zero
/// stiffness).
pub fn reference_period(p: &Params) -> Option<f64> {
    let cfg = config_of(p);
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut periods = Vec::new();
    if cfg.wheelset != WheelsetKind::Irw {
        // IRWs have no kinematic oscillation: their rolling-radius difference does not steer.
        let (v, lam) = (
            p.get(P::Speed),
            crate::physics::vehicle::reference_conicity(p),
        );
        let (b, r0) = (p.get(P::HalfGauge), p.get(P::WheelRadius));
        let geometric = match cfg.vehicle {
            VehicleKind::Wheelset => 1.0,
            _ => {
                let a = p.get(P::SemiWheelbase);
                (1.0 + a * a / (b * b)).sqrt()
            }
        };
        periods.push(two_pi / (v * (lam / (b * r0)).sqrt()) * geometric);
    }
    let period = |k: f64, m: f64| two_pi * (m / k).sqrt();
    // Wheelsets on their primary springs (lateral, yaw; two sides).
    let (kxp, kyp) = (p.get(P::PrimaryKx), p.get(P::PrimaryKy));
    let b1 = p.get(P::PrimaryHalfSpan);
    periods.push(period(2.0 * kyp, p.get(P::WheelsetMass)));
    periods.push(period(2.0 * kxp * b1 * b1, p.get(P::WheelsetYawInertia)));
    let (kxs, kys) = (p.get(P::SecondaryKx), p.get(P::SecondaryKy));
    let b2 = p.get(P::SecondaryHalfSpan);
    let (mc, ic) = (p.get(P::CarbodyMass), p.get(P::CarbodyYawInertia));
    let (mf, iff) = (p.get(P::FrameMass), p.get(P::FrameYawInertia));
    // Frames on the secondary (two sides; per frame).
    if cfg.n_fr() > 0 {
        periods.push(period(2.0 * kys, mf));
        periods.push(period(2.0 * kxs * b2 * b2, iff));
    }
    match cfg.vehicle {
        VehicleKind::HalfCar => {
            periods.push(period(2.0 * kys, mc / 2.0));
            periods.push(period(2.0 * kxs * b2 * b2, ic / 2.0));
        }
        VehicleKind::FullCar => {
            let lc = p.get(P::SemiBogieSpacing);
            periods.push(period(4.0 * kys, mc));
            periods.push(period(4.0 * kxs * b2 * b2 + 4.0 * kys * lc * lc, ic));
        }
        VehicleKind::TwoAxle => {
            let a = p.get(P::SemiWheelbase);
            periods.push(period(4.0 * kyp, mc));
            periods.push(period(4.0 * kxp * b1 * b1 + 4.0 * kyp * a * a, ic));
        }
        VehicleKind::Wheelset | VehicleKind::Bogie => {}
    }
    let t = periods.into_iter().fold(0.0, f64::max);
    t.is_finite().then_some(t)
}

/// The shortest run that can judge a variant: [`WINDOWS`] × [`PERIODS_PER_WINDOW`]
/// reference periods [s]; `None` when unbounded.
pub fn min_duration(p: &Params) -> Option<f64> {
    reference_period(p).map(|t| WINDOWS as f64 * PERIODS_PER_WINDOW * t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::accumulators::N_ACCUM;

    /// A run's kept windows: amplitudes and sign-change counts, oldest first.
    fn result(amp: [f32; KEPT_WINDOWS], turns: [f32; KEPT_WINDOWS]) -> VariantResult {
        let mut accum = [0.0; N_ACCUM];
        accum[flat::AMP..flat::AMP + KEPT_WINDOWS].copy_from_slice(&amp);
        accum[flat::TURNS..flat::TURNS + KEPT_WINDOWS].copy_from_slice(&turns);
        // the last window's sign changes 0.125 s apart: 4 Hz
        accum[flat::TURN_SPAN] = (turns[KEPT_WINDOWS - 1] - 1.0) * 0.125;
        VariantResult {
            state: [0.0; crate::physics::vehicle::N_STATE],
            modes: [0.0; 4],
            accum,
            diverged: false,
            diverged_step: 0,
        }
    }

    /// 8 windows of 1000 steps of 1 ms: T_w = 1 s.
    fn run() -> Run {
        Run::new(8000, 0.003, 0.005)
    }

    #[test]
    fn growth_rate_is_the_log_ratio_per_window_length() {
        let r = result([1e-3, 1e-3, 1e-3, 1e-3 * 0.5f32.exp(), 1e-3], [8.0; 5]);
        let j = judge(&r, &run(), 1e-3, 0.01, 0.0);
        let g = j.growth_rate.unwrap();
        assert!((g + 0.5).abs() < 1e-6, "{g}");
        assert_eq!(j.status, Status::LimitCycle, "grew then decayed");
        assert_eq!(j.frequency, Some(4.0));
    }

    /// Regression (a growth rate read from amplitudes below `f32`'s normal range was
    /// painted like any other: 1 of the quickstart's runs, 24 of
    /// `dcw-conicity-vs-clutch`'s): no rate and no frequency from an amplitude below
    /// [`RESOLVED_AMPLITUDE`], the verdict unchanged.
    #[test]
    fn regression_no_rate_or_frequency_is_read_from_subnormal_amplitudes() {
        let dt = 1e-3;
        let normal = f32::MIN_POSITIVE;
        let sub = f32::MIN_POSITIVE / 2.0;
        // the last three kept windows; the two before them far below the floor
        let judged = |[a, b, c]: [f32; 3]| {
            judge(
                &result([1e-30, 1e-30, a, b, c], [8.0; 5]),
                &run(),
                dt,
                0.01,
                0.0,
            )
        };
        // Both judged amplitudes normal, the smallest exactly 2^-126: read.
        let j = judged([1e-30, 4.0 * normal, normal]);
        let g = j.growth_rate.unwrap();
        assert!(
            (g - 0.25f64.ln()).abs() < 1e-12,
            "ln(1/4) per window of 1 s: {g}"
        );
        assert_eq!(j.frequency, Some(4.0));
        assert_eq!(j.status, Status::Decaying);
        // Either judged amplitude subnormal: neither read; still decaying, the
        // amplitude as measured.
        for a in [[1e-30, 4.0 * normal, sub], [1e-30, sub, normal]] {
            let j = judged(a);
            assert_eq!(j.growth_rate, None, "{a:?}");
            assert_eq!(j.status, Status::Decaying, "{a:?}");
            assert_eq!(j.amplitude, Some(a[2] as f64), "{a:?}");
        }
        assert_eq!(judged([1e-30, 4.0 * normal, sub]).frequency, None);
        assert_eq!(judged([1e-30, sub, normal]).frequency, Some(4.0));
        // Motion growing out of a subnormal residue in the judged windows: no rate to
        // read, as out of exactly nothing.
        let j = judged([sub, 1e-3, 2e-3]);
        assert_eq!(
            (j.status, j.reason),
            (Status::Undetermined, Some("motion_started_late"))
        );
        let g = j.growth_rate.unwrap();
        assert!(
            (g - 2f64.ln()).abs() < 1e-6,
            "g2 from two normal amplitudes: {g}"
        );
    }

    #[test]
    fn statuses() {
        let dt = 1e-3;
        let s = |a: [f32; 5], t: [f32; 5]| judge(&result(a, t), &run(), dt, 0.01, 0.0).status;
        let halving = [16e-3, 8e-3, 4e-3, 2e-3, 1e-3];
        assert_eq!(s(halving, [6.0; 5]), Status::Decaying);
        assert_eq!(
            s([1e-3, 2e-3, 4e-3, 8e-3, 16e-3], [6.0; 5]),
            Status::Growing
        );
        assert_eq!(s([3e-3; 5], [6.0; 5]), Status::LimitCycle);
        // within the tolerance: 0.5 % per window of 1 s
        let slow = std::array::from_fn(|k| 3e-3 * 1.005f32.powi(k as i32));
        assert_eq!(s(slow, [6.0; 5]), Status::LimitCycle);
        assert_eq!(
            s([1e-3, 1e-5, 1e-7, 1e-9, 1e-10], [6.0; 5]),
            Status::Decaying
        );
        assert_eq!(s([0.0; 5], [0.0; 5]), Status::Decaying, "at rest");
        // A trend in every judged pair, not only in the last ones: a rise anywhere in
        // the kept windows makes a decay a sustained oscillation, a fall a growth.
        for k in 0..4 {
            let mut bump = halving;
            bump[k] = bump[k + 1] / 2.0;
            assert_eq!(
                s(bump, [6.0; 5]),
                Status::LimitCycle,
                "decays but {k}→{}",
                k + 1
            );
            let mut dip = [1e-3, 2e-3, 4e-3, 8e-3, 16e-3];
            dip[k] = dip[k + 1] * 2.0;
            assert_eq!(
                s(dip, [6.0; 5]),
                Status::LimitCycle,
                "grows but {k}→{}",
                k + 1
            );
        }
        // 2 sign changes in one of the last two windows: less than 1.5 periods; no rate
        // read
        assert_eq!(s(halving, [6.0, 6.0, 6.0, 6.0, 2.0]), Status::Undetermined);
        for k in 3..5 {
            let mut t = [6.0; 5];
            t[k] = if k % 2 == 0 { 2.0 } else { 1.0 };
            let j = judge(&result(halving, t), &run(), dt, 0.01, 0.0);
            assert_eq!(j.reason, Some("window_shorter_than_motion"), "{t:?}");
            assert_eq!(j.growth_rate, None, "{t:?}: a phase-dependent ratio");
            assert_eq!(j.amplitude, Some(1e-3f32 as f64), "{t:?}: as measured");
        }
        // … in an earlier window: judged (those pairs only veto a trend)
        for k in 0..3 {
            let mut t = [6.0; 5];
            t[k] = 2.0;
            assert_eq!(s(halving, t), Status::Decaying, "{t:?}");
        }
        // monotone (no sign change at all) is judged by the ratio
        assert_eq!(s(halving, [0.0; 5]), Status::Decaying);
        assert_eq!(
            s([0.0, 0.0, 0.0, 0.0, 1e-3], [0.0, 0.0, 0.0, 0.0, 6.0]),
            Status::Undetermined
        );
        // Motion from nothing two windows before the end: judged on the pairs it has.
        assert_eq!(s([0.0, 0.0, 4e-3, 2e-3, 1e-3], [6.0; 5]), Status::Decaying);
        assert_eq!(s([0.0, 0.0, 1e-3, 2e-3, 4e-3], [6.0; 5]), Status::Growing);
        let mut d = result([0.0; 5], [0.0; 5]);
        d.diverged = true;
        assert_eq!(
            judge(&d, &run(), dt, 0.01, 0.0),
            Judgement::bare(Status::Diverged)
        );
        assert_eq!(
            judge(
                &result([1e-3; 5], [6.0; 5]),
                &Run::new(7, 0.003, 0.005),
                dt,
                0.01,
                0.0
            )
            .status,
            Status::Undetermined
        );
    }

    /// Regression (a DCW hunting in bursts was called decaying when its last window fell
    /// in a lull: 72 of the 146 runs of `dcw-conicity-vs-clutch`'s slice at clutch
    /// damping 1 kN·m·s/rad called decaying at the default 10.4 s, at 0.1 to 8 mm then,
    /// were still hunting when run 16 times as long). The kept windows of two of them, from their
    /// `f64` histories (`simulate --from`, docs/reliability.md, "Irregular
    /// oscillations"): both decay over the last two pairs, both are sustained.
    #[test]
    fn regression_a_burst_of_hunting_that_ends_in_a_lull_is_not_decaying() {
        let tw = 1.30021;
        let run = Run::new(104_017, 0.003, 0.005);
        let dt = tw / run.verdict_len as f64;
        for (variant, amp) in [
            // conicity 0.05, stick torque 1.48 kN·m: -0.27, +0.66, -0.34, -0.24 1/s
            (23, [7.728e-3, 5.461e-3, 1.281e-2, 8.187e-3, 5.969e-3]),
            // conicity 0.332, stick torque 1.94 kN·m: +0.42, 0.00, 0.00, -1.60 1/s
            (830, [2.873e-3, 4.938e-3, 4.936e-3, 4.956e-3, 6.197e-4]),
        ] {
            let j = judge(&result(amp, [8.0; 5]), &run, dt, 0.01, 0.0);
            assert_eq!(j.status, Status::LimitCycle, "variant {variant}");
            assert!(
                j.growth_rate.unwrap() < -0.2,
                "variant {variant}: the last pair decays"
            );
        }
        // The two that settle decay in every pair, however slowly (conicity 0.061 at
        // stick torque 0 and 0.163 at 65 N·m, 1.35e-8 and 1.76e-6 m at 10.4 s).
        for (variant, amp) in [
            (32, [1.348e-5, 2.289e-6, 4.498e-7, 4.683e-8, 1.352e-8]),
            (321, [3.06e-6, 2.664e-6, 2.319e-6, 2.02e-6, 1.759e-6]),
        ] {
            let j = judge(&result(amp, [8.0; 5]), &run, dt, 0.01, 0.0);
            assert_eq!(j.status, Status::Decaying, "variant {variant}");
        }
    }

    /// `rate_spread`: max − min of the judged pairs' rates, ln(Aₖ₊₁/Aₖ)/T_w in closed
    /// form; only the pairs the trend is judged on, and none where no rate is read.
    #[test]
    fn the_rate_spread_is_that_of_the_judged_pairs() {
        // run(): windows of 1 s (T_w = 1 s); the kept ones start at 3, 4, 5, 6 and 7 s.
        let judged = |amp, turns, quiet| judge(&result(amp, turns), &run(), 1e-3, 0.01, quiet);
        // The rate of a pair of f32 amplitudes, in f64, over T_w = 1 s.
        let g = |a: f32, b: f32| (b as f64 / a as f64).ln();
        let close = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-12);
        // Exponential decay at 0.7 1/s: the same rate in every pair, to f32's rounding.
        let e = |k: i32| (1e-3 * (-0.7 * k as f64).exp()) as f32;
        let j = judged([e(0), e(1), e(2), e(3), e(4)], [6.0; 5], 0.0);
        assert_eq!(j.status, Status::Decaying);
        assert!(j.rate_spread.unwrap() < 1e-6, "{j:?}");
        // Bursts: rates ln 4, ln 1/2, ln 1/2, ln 3 (1/s).
        let burst = [1e-3f32, 4e-3, 2e-3, 1e-3, 3e-3];
        let j = judged(burst, [6.0; 5], 0.0);
        assert_eq!(j.status, Status::LimitCycle);
        let half = g(4e-3, 2e-3).min(g(2e-3, 1e-3));
        assert!(close(j.rate_spread, g(1e-3, 4e-3) - half), "{j:?}");
        assert!((j.rate_spread.unwrap() - (4f64.ln() - 0.5f64.ln())).abs() < 1e-6);
        // The first pair (from 3 s) starts before the track is quiet: ln 3 - ln 1/2.
        let j = judged(burst, [6.0; 5], 3.5);
        assert!(close(j.rate_spread, g(1e-3, 3e-3) - half), "{j:?}");
        assert!(close(j.growth_rate, g(1e-3, 3e-3)));
        // Settled below the floor: still the judged pairs' spread, 0.7 - ln 2 1/s.
        let f = [
            1e-7f32,
            5e-8,
            2.5e-8,
            1.25e-8,
            (1.25e-8 * (-0.7f64).exp()) as f32,
        ];
        let j = judged(f, [6.0; 5], 0.0);
        assert_eq!(j.status, Status::Decaying);
        assert!(
            (j.rate_spread.unwrap() - (0.7 - 2f64.ln())).abs() < 1e-6,
            "{j:?}"
        );
        // A window shorter than the motion: no rate, no spread.
        let j = judged(burst, [6.0, 6.0, 6.0, 2.0, 6.0], 0.0);
        assert_eq!((j.growth_rate, j.rate_spread), (None, None));
        // One judged pair only (the motion started in the last two windows): none.
        let j = judged([0.0, 0.0, 0.0, 1e-3, 2e-3], [0.0, 0.0, 0.0, 6.0, 6.0], 0.0);
        assert_eq!(j.reason, Some("motion_started_late"));
        assert_eq!(j.rate_spread, None);
        // Diverged: nothing.
        let mut d = result(burst, [6.0; 5]);
        d.diverged = true;
        assert_eq!(judge(&d, &run(), 1e-3, 0.01, 0.0).rate_spread, None);
    }

    /// A curve's exit re-excites a bogie that had settled on the arc (the
    /// `metrics::stability_at_speed_columns_match_…` sweep: its solid bogie at conicity
    /// 0.4 rose from 0.43 to 5.4 mm in the window of the exit, then decayed at −1.2 and
    /// −2.2 1/s): the pairs that start before the track is quiet are not judged, the
    /// last two always are.
    #[test]
    fn pairs_before_the_track_is_quiet_are_left_out_of_the_trend() {
        // run(): windows of 1 s from t = 0; the kept ones start at 3, 4, 5, 6 and 7 s.
        let status = |amp, quiet| judge(&result(amp, [6.0; 5]), &run(), 1e-3, 0.01, quiet).status;
        let exit = [1e-3, 4e-3, 2e-3, 1e-3, 0.5e-3];
        assert_eq!(status(exit, 0.0), Status::LimitCycle);
        assert_eq!(
            status(exit, 3.0),
            Status::LimitCycle,
            "from the window at 3 s"
        );
        assert_eq!(status(exit, 3.5), Status::Decaying);
        assert_eq!(status(exit, 1e9), Status::Decaying, "the last two pairs");
        let late = [4e-3, 2e-3, 1e-3, 2e-3, 4e-3];
        assert_eq!(status(late, 1e9), Status::Growing, "the last two pairs");
        assert_eq!(
            status(late, 4.0),
            Status::LimitCycle,
            "from the window at 4 s"
        );
    }

    /// `quiet_from`: the rear wheelset past the curve's end and past the bump, at the
    /// speed; 0 on tangent, smooth track.
    #[test]
    fn the_track_is_quiet_once_the_rear_wheelset_has_passed_its_last_input() {
        let mut p = crate::presets::params("cho-kwak-2012").unwrap();
        p.set_text("vehicle", "bogie").unwrap();
        p.set(P::Speed, 20.0).unwrap();
        assert_eq!(quiet_from(&p), 0.0, "tangent, smooth track");
        for (k, v) in [
            ("track.radius", "400 m"),
            ("track.lead_in", "5 m"),
            ("track.entry_transition", "20 m"),
            ("track.curve_length", "200 m"),
            ("track.exit_transition", "15 m"),
        ] {
            p.set_text(k, v).unwrap();
        }
        // The bogie's rear wheelset runs a semi wheelbase behind its centre.
        let a = p.get(P::SemiWheelbase);
        let want = (5.0 + 20.0 + 200.0 + 15.0 + a) / 20.0;
        assert!(
            (quiet_from(&p) - want).abs() < 1e-12,
            "{} vs {want}",
            quiet_from(&p)
        );
        // A bump after the curve ends later.
        p.set_text("irregularity.amplitude", "2 mm").unwrap();
        p.set_text("irregularity.start", "300 m").unwrap();
        p.set_text("irregularity.length", "12 m").unwrap();
        let want = (312.0 + a) / 20.0;
        assert!(
            (quiet_from(&p) - want).abs() < 1e-12,
            "{} vs {want}",
            quiet_from(&p)
        );
        p.set_text("track.radius", "0").unwrap();
        assert!((quiet_from(&p) - want).abs() < 1e-12, "the bump alone");
    }

    #[test]
    fn unstable_only_where_there_is_a_verdict() {
        let unstable: Vec<_> = Status::ALL.iter().map(|s| s.unstable()).collect();
        assert_eq!(
            unstable,
            [
                Some(false),
                Some(true),
                Some(true),
                Some(true),
                None,
                None,
                Some(false),
                Some(true),
                None,
                // critical_speed's outcomes of a search over speed: no verdict at a speed.
                None,
                None,
                None,
                // self_centering's: a return to the centre, not a stability verdict.
                None,
                None,
                // curving's: limits met or exceeded, not a stability verdict.
                None,
                None
            ]
        );
        for s in Status::ALL {
            assert_eq!(Status::from_name(s.name()), Some(s));
        }
    }

    #[test]
    fn reference_period_is_klingel_for_a_free_wheelset() {
        let mut p = crate::presets::params("cho-kwak-2012").unwrap();
        p.set(P::Vehicle, 0.0).unwrap();
        p.set(P::Speed, 30.0).unwrap();
        p.set(P::Conicity, 0.1).unwrap();
        // the wheelset's primary springs go to the track-fixed frame: no body periods,
        // and its own periods on them are far shorter than the kinematic one
        let (b, r0) = (p.get(P::HalfGauge), p.get(P::WheelRadius));
        let klingel = 2.0 * std::f64::consts::PI * (b * r0 / 0.1).sqrt() / 30.0;
        assert!((reference_period(&p).unwrap() - klingel).abs() < 1e-12);
        p.set(P::WheelsetKind, 1.0).unwrap();
        let lateral = 2.0
            * std::f64::consts::PI
            * (p.get(P::WheelsetMass) / (2.0 * p.get(P::PrimaryKy))).sqrt();
        let yaw = 2.0
            * std::f64::consts::PI
            * (p.get(P::WheelsetYawInertia)
                / (2.0 * p.get(P::PrimaryKx) * p.get(P::PrimaryHalfSpan).powi(2)))
            .sqrt();
        assert_eq!(
            reference_period(&p),
            Some(lateral.max(yaw)),
            "IRW: no kinematic period"
        );
        p.set(P::WheelsetKind, 0.0).unwrap();
        // A bogie at low conicity: the rigid-bogie wavelength 2π √(b r0/λ (1 + a²/b²))
        // is the longest period (its frame periods on the secondary are shorter).
        p.set(P::Vehicle, 1.0).unwrap();
        p.set(P::Conicity, 0.02).unwrap();
        let a = p.get(P::SemiWheelbase);
        let bogie =
            2.0 * std::f64::consts::PI * (b * r0 / 0.02 * (1.0 + a * a / (b * b))).sqrt() / 30.0;
        assert!((reference_period(&p).unwrap() - bogie).abs() < 1e-12);
        let frame = 2.0
            * std::f64::consts::PI
            * (p.get(P::FrameMass) / (2.0 * p.get(P::SecondaryKy))).sqrt();
        assert!(frame < bogie);
        assert!((min_duration(&p).unwrap() - 16.0 * bogie).abs() < 1e-9);
        p.set(P::Vehicle, 0.0).unwrap();
        p.set(P::Conicity, 0.0).unwrap();
        assert_eq!(reference_period(&p), None);
    }

    #[test]
    fn windows_partition_the_run() {
        for steps in [8u32, 9, 15, 16, 1000, 8001, 12345] {
            let run = Run::new(steps, 0.003, 0.005);
            let (mut firsts, mut lasts) = (Vec::new(), Vec::new());
            for n in 0..steps {
                let e = run.edge(n);
                if e.first {
                    firsts.push(n);
                }
                if e.last {
                    lasts.push(n);
                }
            }
            assert_eq!(firsts.len(), WINDOWS as usize, "steps {steps}");
            assert_eq!(lasts.len(), WINDOWS as usize, "steps {steps}");
            assert_eq!(*lasts.last().unwrap(), steps - 1);
            assert_eq!(firsts[0], 0);
            for k in 1..WINDOWS as usize {
                assert_eq!(firsts[k], lasts[k - 1] + 1);
                assert_eq!(lasts[k] - lasts[k - 1], run.verdict_len);
            }
        }
    }
}
