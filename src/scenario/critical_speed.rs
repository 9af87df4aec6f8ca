//! `critical_speed`: the nonlinear critical speed V_B of every variant, by bisection over
//! speed with fixed-speed runs on the engine (either back end, bit-identical), as
//! SIMPACK users find it, or with `method = "ramp"` by seed 002's ramp ([`ramp_end`]:
//! the speed falls within one run, at the rate and at half of it); beside it the linear critical speed V_A from the eigenvalues,
//! the hysteresis width V_A − V_B and whether the loss of stability is hard or soft.
//!
//! A run at speed V starts from the scenario's lateral disturbance of every wheelset and
//! is judged by the growth of the oscillation over eight windows ([`crate::verdict`]):
//! `decaying` counts as stable at V, `limit_cycle`, `growing` and `diverged` as hunting.
//! V_B is the lowest speed at which the disturbed vehicle keeps hunting (seed 002,
//! Polach's "nonlinear critical speed"): where hunting from a large disturbance persists
//! below V_A, the bifurcation is subcritical (a hard loss of stability); where V_B
//! is V_A, it is supercritical (soft). The search:
//!
//! 1. one batch of every variant at `search_from` and one at `search_to` (both in one
//!    engine run): hunting at `search_from` ends the search (`unstable_at_lowest_speed`),
//!    stable at `search_to` too (`stable_to_limit`);
//! 2. bisection rounds, each one engine run of all variants still searching at their own
//!    midpoints, until the bracket is `speed_tolerance` wide (default 0.5 km/h);
//!    [`rounds`] of them (log2 of the range over the tolerance), the same for every
//!    variant, so that the search is deterministic and its cost known in advance.
//!
//! Each round's run length is the file's `duration`/`steps` when given, otherwise
//! derived as `stability_at_speed` derives it (eight windows of two periods of the
//! slowest motion, [`crate::verdict::min_duration`]) for the round's slowest variant at
//! its own speed: low speeds need longer runs. A run judged `undetermined` ends that
//! variant's search (status `undetermined`, its reason).
//!
//! V_A comes from [`crate::stability::critical_speed_scan`] over the same speed range
//! (scan step `scan_step`), as in `linear_stability`.

use crate::engine::{Backend, Run, VariantResult};
use crate::params::{Params, P};
use crate::physics::accumulators::flat;
use crate::physics::Vehicle;
use crate::plan::RunPlan;
use crate::results::{Cell, Column, Over};
use crate::stability::SearchStatus;
use crate::sweep::{Method, RampSettings};
use crate::verdict::{self, Judgement, Status};
use anyhow::Result;

/// The metric columns of `critical_speed`.
pub const COLUMNS: &[Column] = &[
    Column {
        name: "status",
        label: "outcome of the V_{B} search",
        unit: "-",
        meaning: "found | stable_to_limit (no hunting up to scenario.search_to; ramp: not hunting at from_speed, the amplitude below the threshold by the end of the hold) | unstable_at_lowest_speed (hunting at scenario.search_from; ramp: still hunting at to_speed) | undetermined (a run too short to judge; see reason) | diverged (ramp: a wheelset left solver.max_lateral, the hunting too violent to follow) | invalid",
        over: Over::Nothing,
    },
    Column {
        name: "reason",
        label: "reason code",
        unit: "-",
        meaning: "why a variant is undetermined or invalid (a code); ramp: half_rate_<status> when the run at half the rate ended otherwise than the run at the rate; empty otherwise",
        over: Over::Nothing,
    },
    Column {
        name: "critical_speed",
        label: "nonlinear critical speed V_{B}",
        unit: "m/s",
        meaning: "nonlinear critical speed V_B: the middle of the final bracket [speed_stable, speed_hunting], the lowest speed at which the disturbed vehicle keeps hunting; ramp: the speed at which the amplitude fell below the threshold for good (the last crossing), at scenario.ramp_rate; empty unless found",
        over: Over::Nothing,
    },
    Column {
        name: "critical_speed_half_rate",
        label: "V_{B} at half the ramp rate",
        unit: "m/s",
        meaning: "ramp: V_B of the run at half of scenario.ramp_rate (the ramp's bias: hunting stops later on a faster ramp); empty unless that run found one, and for the bisection",
        over: Over::Nothing,
    },
    Column {
        name: "rate_difference",
        label: "ramp-rate bias of V_{B}",
        unit: "1",
        meaning: "ramp: (critical_speed - critical_speed_half_rate) / critical_speed_half_rate; empty unless both are found",
        over: Over::Nothing,
    },
    Column {
        name: "rate_sensitive",
        label: "sensitive to the ramp rate",
        unit: "1",
        meaning: "ramp: 1 when |rate_difference| > 2 % or only one of the two runs found V_B (a slower ramp would move V_B: rerun with a lower scenario.ramp_rate), else 0; empty unless one of them is found, and for the bisection",
        over: Over::Nothing,
    },
    Column {
        name: "speed_stable",
        label: "highest decaying speed",
        unit: "m/s",
        meaning: "the highest speed of the bisection whose run decayed (the bracket's lower end); empty unless found, and for the ramp",
        over: Over::Nothing,
    },
    Column {
        name: "speed_hunting",
        label: "lowest hunting speed",
        unit: "m/s",
        meaning: "the lowest speed of the bisection whose run kept hunting (limit cycle, growing or diverged; the bracket's upper end); empty unless found, and for the ramp",
        over: Over::Nothing,
    },
    Column {
        name: "linear_critical_speed",
        label: "linear critical speed V_{A}",
        unit: "m/s",
        meaning: "linear critical speed V_A from the eigenvalues of the linear model (as linear_stability's critical_speed) over the same range; empty unless its search found one",
        over: Over::LinearModel,
    },
    Column {
        name: "linear_search",
        label: "outcome of the V_{A} search",
        unit: "-",
        meaning: "how the V_A search ended, as linear_stability's search: found | stable_to_limit | unstable_at_lowest_speed | linear_failed; empty when invalid",
        over: Over::LinearModel,
    },
    Column {
        name: "hysteresis",
        label: "hysteresis V_{A} − V_{B}",
        unit: "m/s",
        meaning: "V_A - V_B: how far below the linear critical speed hunting from the disturbance persists; empty unless both exist",
        over: Over::Nothing,
    },
    Column {
        name: "loss",
        label: "kind of stability loss",
        unit: "-",
        meaning: "subcritical (hard: hunting below V_A, V_B under V_A by more than 2 % and the bracket width, for the ramp the difference between its two rates) | supercritical (soft: V_B at V_A within them) | above_linear (V_B above V_A by more than them: runs from the disturbance decayed where the centred motion is unstable, whose slow growth the runs were too short to see; a longer scenario.duration settles it); empty unless both exist",
        over: Over::Nothing,
    },
    Column {
        name: "hunting_amplitude",
        label: "hunting amplitude",
        unit: "m",
        meaning: "oscillation amplitude in the last verdict window of the run at speed_hunting: half the peak-to-peak lateral displacement, largest over the wheelsets (as stability_at_speed's amplitude); empty unless found or when that run diverged, and for the ramp",
        over: Over::LastVerdictWindow,
    },
    Column {
        name: "hunting_frequency",
        label: "hunting frequency",
        unit: "Hz",
        meaning: "frequency of that oscillation; empty with hunting_amplitude",
        over: Over::LastVerdictWindow,
    },
    Column {
        name: "runs",
        label: "fixed-speed runs",
        unit: "1",
        meaning: "fixed-speed runs integrated for the variant (the solver statistic of the search); empty when invalid",
        over: Over::Nothing,
    },
    Column {
        name: "variant_steps",
        label: "solver steps",
        unit: "1",
        meaning: "solver steps integrated for the variant over all its runs; empty when invalid",
        over: Over::Nothing,
    },
    Column {
        name: "equivalent_conicity",
        label: "equivalent conicity as run",
        unit: "1",
        meaning: "the variant's equivalent conicity, as in stability_at_speed: a property of the parameters",
        over: Over::Nothing,
    },
];

/// The scenario's table row.
pub const SPEC: super::ScenarioSpec = super::ScenarioSpec {
    columns: COLUMNS,
    wheel_columns: &[],
    statuses: &[
        Status::Found,
        Status::StableToLimit,
        Status::UnstableAtLowestSpeed,
        Status::Undetermined,
        Status::Diverged,
        Status::Invalid,
    ],
    maps: &[
        super::MapMetric {
            column: "critical_speed",
            caveat: Some(RATE_CAVEAT),
            shares: &["linear_critical_speed"],
            empty: None,
            hatched: &[Status::Diverged],
            title_speed: super::TitleSpeed::SearchRange,
            boundary: None,
            colormap: crate::render::Colormap::Viridis,
            beyond: Some(super::Beyond {
                column: "status",
                ..super::SEARCH_BEYOND
            }),
        },
        super::MapMetric {
            column: "linear_critical_speed",
            caveat: None,
            shares: &["critical_speed"],
            empty: None,
            hatched: &[Status::Diverged],
            title_speed: super::TitleSpeed::SearchRange,
            boundary: None,
            colormap: crate::render::Colormap::Viridis,
            beyond: Some(super::Beyond {
                column: "linear_search",
                ..super::SEARCH_BEYOND
            }),
        },
        super::MapMetric {
            column: "hysteresis",
            caveat: Some(RATE_CAVEAT),
            shares: &[],
            empty: Some("V_{A} or V_{B} not found in the range searched"),
            hatched: &[Status::Diverged],
            title_speed: super::TitleSpeed::SearchRange,
            boundary: None,
            // Signed: V_B above V_A (`loss = above_linear`) is negative, and its zero
            // (no hysteresis) must show; on viridis it was one teal among others.
            colormap: crate::render::Colormap::Diverging,
            beyond: None,
        },
    ],
    at_speed: &[],
    compute: super::Compute::Search {
        rows,
        runs_per_variant,
    },
    length: |sc| match sc.method {
        Method::Ramp => super::LengthRule::Ramp,
        Method::Bisection => super::LengthRule::Windows,
    },
    settings,
    describe,
};

/// [`super::ScenarioSpec::describe`]: the method and its range.
fn describe(plan: &RunPlan) -> String {
    let sc = &plan.sweep.scenario;
    match sc.method {
        Method::Ramp => {
            let r = &sc.ramp;
            format!(
                ", critical_speed by the ramp from {:.1} to {:.1} km/h at {:.2} and {:.2} km/h per s after {:.1} s ({} steps per run, two runs per variant)",
                r.from_speed * 3.6,
                r.to_speed * 3.6,
                r.rate * 3.6,
                0.5 * r.rate * 3.6,
                r.hold,
                plan.steps,
            )
        }
        Method::Bisection => format!(
            ", critical_speed by bisection from {:.1} to {:.1} km/h to {:.2} km/h ({} rounds after the two end runs; runs of up to {} steps)",
            sc.search.from * 3.6,
            sc.search.to * 3.6,
            sc.speed_tolerance * 3.6,
            rounds(sc.search.from, sc.search.to, sc.speed_tolerance),
            plan.steps,
        ),
    }
}

/// An upper bound of the engine runs per variant: the ramp's two (at the rate and at
/// half of it); the bisection's two ends and its [`rounds`].
fn runs_per_variant(sc: &crate::sweep::Scenario) -> f64 {
    match sc.method {
        Method::Ramp => 2.0,
        Method::Bisection => 2.0 + rounds(sc.search.from, sc.search.to, sc.speed_tolerance) as f64,
    }
}

/// Default lowest speed searched [m/s] (18 km/h): a run is judged over 16 periods of
/// the kinematic motion, whose period grows as 1/V.
pub const DEFAULT_SEARCH_FROM: f64 = 5.0;

/// Default initial lateral displacement of the leading wheelset for the ramp method [m]
/// (seed 002: 4.5 mm).
pub const RAMP_DISTURBANCE: f64 = 0.0045;

/// Default amplitude below which the ramp's hunting has stopped [m] (seed 002: 2 mm).
pub const RAMP_THRESHOLD: f64 = 0.002;

/// V_B at the rate and at half the rate differing by more than this fraction flags
/// the variant (`rate_sensitive`): the ramp is too fast for it.
pub const RATE_MARGIN: f64 = 0.02;

/// The caveat of V_B by the ramp, and of the hysteresis from it: the variants
/// flagged `rate_sensitive` (the review of 2026-12-25 found 7 of
/// `critical-speed-ramp-dcw`'s 10 values of V_B flagged, up to 9.5 %, and nothing on
/// its maps said so).
const RATE_CAVEAT: super::Caveat = super::Caveat {
    column: "rate_sensitive",
    legend: "V_{B} sensitive to the ramp rate",
    meaning: "rate_sensitive: V_{B} at half the ramp rate differs by more than 2 %, or only one of the two runs found it",
};

/// Default bracket width at which the bisection stops [m/s]: 0.5 km/h.
pub const DEFAULT_SPEED_TOLERANCE: f64 = 0.5 / 3.6;

/// V_B below V_A by more than this fraction (and the bracket width) is a subcritical,
/// hard loss of stability.
pub const SUBCRITICAL_MARGIN: f64 = 0.02;

/// Bisection rounds after the two end runs: the least k with (to − from)/2^k ≤ tol.
pub fn rounds(from: f64, to: f64, tol: f64) -> u32 {
    let mut k = 0;
    let mut w = to - from;
    while w > tol && k < 64 {
        w *= 0.5;
        k += 1;
    }
    k
}

/// How a run at one speed was judged.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Seen {
    Stable,
    Hunting(Judgement),
    Undetermined(&'static str),
}

fn seen(j: Judgement) -> Seen {
    match j.status {
        Status::Decaying => Seen::Stable,
        Status::LimitCycle | Status::Growing | Status::Diverged => Seen::Hunting(j),
        _ => Seen::Undetermined(j.reason.unwrap_or("undetermined")),
    }
}

/// One variant's search.
#[derive(Clone, Debug)]
struct Search {
    params: Params,
    lo: f64,
    hi: f64,
    /// The judgement of the run at `hi` (hunting).
    at_hi: Option<Judgement>,
    /// `Some(status, reason)` once the search has ended otherwise than by the bracket.
    ended: Option<(Status, Option<&'static str>)>,
    runs: u64,
    steps: u64,
}

/// Steps of a run of the variants `ps` (each at its own speed): `--steps` or the file's,
/// or derived as `stability_at_speed` derives them, for the slowest of them.
fn round_steps(plan: &RunPlan, ps: &[Params]) -> u32 {
    // `--steps` or the file's `duration`/`steps`: the plan holds them (regression: the
    // rounds read the file only and ignored `run --steps`).
    if matches!(
        plan.length,
        crate::plan::Length::Cli | crate::plan::Length::Scenario
    ) {
        return plan.steps;
    }
    ps.iter()
        .filter_map(|p| {
            verdict::min_duration(p).map(|d| {
                let d = d.max(crate::plan::MIN_DERIVED_DURATION);
                (d / p.get(P::TimeStep))
                    .ceil()
                    .min(crate::engine::MAX_STEPS as f64) as u32
            })
        })
        .max()
        .unwrap_or(plan.steps)
        .clamp(1, plan.steps.max(1))
}

/// `p` at speed `v` [m/s].
pub fn at_speed(p: &Params, v: f64) -> Params {
    let mut q = p.clone();
    q.set(P::Speed, v).expect("a speed inside the search range");
    q
}

/// Runs the variants `ps` on `backend`, each at its own speed, with a run of `steps`;
/// their judgements.
fn judge_all(
    plan: &RunPlan,
    backend: &mut dyn Backend,
    ps: &[Params],
    steps: u32,
) -> Result<Vec<Judgement>> {
    let vehicles = ps
        .iter()
        .map(Vehicle::<f32>::from_params)
        .collect::<Result<Vec<_>, _>>()?;
    let sc = &plan.sweep.scenario;
    let run = Run::new(steps, sc.threshold, sc.disturbance);
    let res: Vec<VariantResult> = backend.run(&vehicles, &run, &mut |_| {})?;
    Ok(res
        .iter()
        .zip(ps)
        .map(|(r, p)| verdict::judge_variant(r, &run, p, sc.growth_tolerance))
        .collect())
}

/// The rows of the variants `range` of `plan`: every search run on `backend`, batch by
/// batch of the searches still going, reporting the share of the rounds done (in
/// variants of the batch).
pub fn rows(
    plan: &RunPlan,
    range: &std::ops::Range<u64>,
    backend: &mut dyn Backend,
    progress: &mut dyn FnMut(crate::engine::Progress),
) -> Result<Vec<Vec<Cell>>> {
    let sc = &plan.sweep.scenario;
    if sc.method == Method::Ramp {
        return ramp_rows(plan, range, backend, progress);
    }
    let (from, to, tol) = (sc.search.from, sc.search.to, sc.speed_tolerance);
    let n_rounds = rounds(from, to, tol);
    let mut searches: Vec<Option<Search>> = range
        .clone()
        .map(|i| {
            (!plan.invalid.contains_key(&i)).then(|| Search {
                params: plan.variant(i),
                lo: from,
                hi: to,
                at_hi: None,
                ended: None,
                runs: 0,
                steps: 0,
            })
        })
        .collect();
    let n = searches.len() as u64;
    // Progress in variants of this batch: the share of the rounds done.
    let mut report = |round: u64| {
        progress(crate::engine::Progress {
            done: round * n / (n_rounds as u64 + 1),
            total: n,
        })
    };
    // 1. Both ends in one run.
    let live: Vec<usize> = (0..searches.len())
        .filter(|&k| searches[k].is_some())
        .collect();
    let mut ps = Vec::with_capacity(2 * live.len());
    for &k in &live {
        let s = searches[k].as_ref().expect("live");
        ps.push(at_speed(&s.params, from));
        ps.push(at_speed(&s.params, to));
    }
    if !ps.is_empty() {
        let steps = round_steps(plan, &ps);
        let js = judge_all(plan, backend, &ps, steps)?;
        for (m, &k) in live.iter().enumerate() {
            let s = searches[k].as_mut().expect("live");
            s.runs += 2;
            s.steps += 2 * steps as u64;
            s.ended = match (seen(js[2 * m]), seen(js[2 * m + 1])) {
                (Seen::Undetermined(why), _) | (_, Seen::Undetermined(why)) => {
                    Some((Status::Undetermined, Some(why)))
                }
                (Seen::Hunting(_), _) => Some((Status::UnstableAtLowestSpeed, None)),
                (Seen::Stable, Seen::Stable) => Some((Status::StableToLimit, None)),
                (Seen::Stable, Seen::Hunting(j)) => {
                    s.at_hi = Some(j);
                    None
                }
            };
        }
    }
    report(1);
    // 2. Bisection.
    for round in 0..n_rounds {
        let live: Vec<usize> = (0..searches.len())
            .filter(|&k| searches[k].as_ref().is_some_and(|s| s.ended.is_none()))
            .collect();
        if live.is_empty() {
            break;
        }
        let ps: Vec<Params> = live
            .iter()
            .map(|&k| {
                let s = searches[k].as_ref().expect("live");
                at_speed(&s.params, 0.5 * (s.lo + s.hi))
            })
            .collect();
        let steps = round_steps(plan, &ps);
        let js = judge_all(plan, backend, &ps, steps)?;
        for (&k, j) in live.iter().zip(js) {
            let s = searches[k].as_mut().expect("live");
            let mid = 0.5 * (s.lo + s.hi);
            s.runs += 1;
            s.steps += steps as u64;
            match seen(j) {
                Seen::Stable => s.lo = mid,
                Seen::Hunting(j) => {
                    s.hi = mid;
                    s.at_hi = Some(j);
                }
                Seen::Undetermined(why) => s.ended = Some((Status::Undetermined, Some(why))),
            }
        }
        report(round as u64 + 2);
    }
    Ok(range
        .clone()
        .zip(searches)
        .map(|(i, s)| match (plan.invalid.get(&i), s) {
            (Some(why), _) => super::invalid_cells(plan.sweep.scenario.kind, why.code()),
            (None, Some(s)) => cells(&s, plan),
            (None, None) => unreachable!("a valid variant has a search"),
        })
        .collect())
}

/// How one ramp run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RampEnd {
    /// The amplitude fell below the threshold for good at this speed [m/s]: V_B.
    Found(f64),
    /// Below the threshold already by the end of the hold: not hunting at `from_speed`.
    NotHuntingAtStart,
    /// Above the threshold at the end of the ramp: hunting down to `to_speed`.
    HuntingAtEnd,
    /// A wheelset left `solver.max_lateral`.
    Diverged,
}

impl RampEnd {
    /// The status of a variant whose run at the rate ended so.
    pub fn status(self) -> Status {
        match self {
            RampEnd::Found(_) => Status::Found,
            RampEnd::NotHuntingAtStart => Status::StableToLimit,
            RampEnd::HuntingAtEnd => Status::UnstableAtLowestSpeed,
            RampEnd::Diverged => Status::Diverged,
        }
    }

    fn speed(self) -> Option<f64> {
        match self {
            RampEnd::Found(v) => Some(v),
            _ => None,
        }
    }
}

/// How the ramp run `r` at deceleration `rate` ended, from its accumulators: the time
/// t_c of the last crossing of the threshold by max |y| over the wheelsets and whether
/// max |y| was above it at the last step. Hunting stopped at V(t_c) = V0 − a (t_c −
/// t_hold) when it stopped during the fall; before the end of the hold it never
/// started; after the end of the fall (a run with a larger time step than the batch's
/// longest goes on at `to_speed`) or still above at the end, it did not stop.
pub fn ramp_end(r: &VariantResult, ramp: &RampSettings, rate: f64) -> RampEnd {
    if r.diverged {
        return RampEnd::Diverged;
    }
    let t_cross = r.accum[flat::T_CROSS] as f64;
    let fall_end = ramp.duration(rate);
    if r.accum[flat::ABOVE] != 0.0 || t_cross > fall_end {
        RampEnd::HuntingAtEnd
    } else if t_cross <= ramp.hold {
        RampEnd::NotHuntingAtStart
    } else {
        RampEnd::Found(ramp.from_speed - rate * (t_cross - ramp.hold))
    }
}

/// The reason code of a half-rate run that ended otherwise than the run at the rate.
fn half_rate_reason(end: RampEnd) -> &'static str {
    match end {
        RampEnd::Found(_) => "half_rate_found",
        RampEnd::NotHuntingAtStart => "half_rate_stable_to_limit",
        RampEnd::HuntingAtEnd => "half_rate_unstable_at_lowest_speed",
        RampEnd::Diverged => "half_rate_diverged",
    }
}

/// The rows of the variants `range` with `method = "ramp"`: every valid variant twice
/// in one engine run, at `ramp_rate` and at half of it (the run as long as the slower
/// one needs; the faster one stays at `to_speed` after its fall), from the leading
/// wheelset displaced by the disturbance.
fn ramp_rows(
    plan: &RunPlan,
    range: &std::ops::Range<u64>,
    backend: &mut dyn Backend,
    progress: &mut dyn FnMut(crate::engine::Progress),
) -> Result<Vec<Vec<Cell>>> {
    let sc = &plan.sweep.scenario;
    let ramp = sc.ramp;
    let rates = [ramp.rate, 0.5 * ramp.rate];
    let live: Vec<u64> = range
        .clone()
        .filter(|i| !plan.invalid.contains_key(i))
        .collect();
    let mut vehicles = Vec::with_capacity(2 * live.len());
    for &i in &live {
        let p = at_speed(&plan.variant(i), ramp.from_speed);
        let v = Vehicle::<f32>::from_params(&p)?;
        for rate in rates {
            vehicles.push(v.with_ramp(rate, ramp.hold, ramp.to_speed));
        }
    }
    let mut run = Run::new(plan.steps, sc.threshold, sc.disturbance);
    run.leading_only = true;
    let n = range.end - range.start;
    let res = if vehicles.is_empty() {
        Vec::new()
    } else {
        let total = (vehicles.len() as u64 * plan.steps as u64).max(1);
        backend.run(&vehicles, &run, &mut |p| {
            progress(crate::engine::Progress {
                done: p.done * n / total,
                total: n,
            })
        })?
    };
    // The valid variants' runs, in range order (as `live`).
    let mut ends = res.chunks(2).map(|r| {
        (
            ramp_end(&r[0], &ramp, rates[0]),
            ramp_end(&r[1], &ramp, rates[1]),
        )
    });
    Ok(range
        .clone()
        .map(|i| match plan.invalid.get(&i) {
            Some(why) => super::invalid_cells(plan.sweep.scenario.kind, why.code()),
            None => {
                let (at_rate, at_half) = ends.next().expect("a valid variant has its runs");
                ramp_cells(&plan.sweep.variant(i), plan, at_rate, at_half)
            }
        })
        .collect())
}

/// The row of a variant from its two ramp runs.
pub fn ramp_cells(p: &Params, plan: &RunPlan, at_rate: RampEnd, at_half: RampEnd) -> Vec<Cell> {
    let sc = &plan.sweep.scenario;
    let va = linear_critical_speed(p, sc.search);
    let (vb, vb2) = (at_rate.speed(), at_half.speed());
    let diff = vb.zip(vb2).map(|(a, b)| (a - b) / b);
    let sensitive = match (vb, vb2) {
        (Some(_), Some(_)) => Some(diff.is_some_and(|d| d.abs() > RATE_MARGIN)),
        (Some(_), None) | (None, Some(_)) => Some(true),
        (None, None) => None,
    };
    let bias = vb.zip(vb2).map_or(0.0, |(a, b)| (a - b).abs());
    let same_end = std::mem::discriminant(&at_rate) == std::mem::discriminant(&at_half);
    let steps = plan.steps as f64;
    let mut row = super::Row::new(COLUMNS);
    row.set("status", Cell::Text(at_rate.status().name()))
        .set(
            "reason",
            if same_end {
                Cell::Empty
            } else {
                Cell::Text(half_rate_reason(at_half))
            },
        )
        .set("critical_speed", Cell::opt(vb))
        .set("critical_speed_half_rate", Cell::opt(vb2))
        .set("rate_difference", Cell::opt(diff))
        .set(
            "rate_sensitive",
            Cell::opt(sensitive.map(|s| if s { 1.0 } else { 0.0 })),
        )
        .set("runs", Cell::Num(2.0))
        .set("variant_steps", Cell::Num(2.0 * steps))
        .set(
            "equivalent_conicity",
            Cell::opt(crate::physics::vehicle::equivalent_conicity(p)),
        );
    set_linear(&mut row, vb, va, bias);
    row.cells()
}

/// V_A of `p` over the range `search` (when its search found one) and how the search
/// ended (none where the parameters have no linear model: as `linear_stability`'s
/// invalid rows).
fn linear_critical_speed(p: &Params, search: crate::sweep::LinearSearch) -> LinearOutcome {
    match crate::stability::critical_speed_scan(p, search) {
        Ok(o) => LinearOutcome {
            speed: o.speed_m_s.filter(|_| o.status == SearchStatus::Found),
            search: Some(o.status.name()),
        },
        Err(_) => LinearOutcome {
            speed: None,
            search: None,
        },
    }
}

/// V_A and its search's outcome ([`linear_critical_speed`]).
#[derive(Clone, Copy, Debug)]
struct LinearOutcome {
    /// V_A [m/s], when found.
    speed: Option<f64>,
    /// How the search ended (`linear_stability`'s `search` values).
    search: Option<&'static str>,
}

/// The columns comparing V_B with V_A: `linear_critical_speed`, `linear_search`,
/// `hysteresis` and `loss` (the margin of "at V_A": 2 % of V_A or `width`, the
/// uncertainty of V_B).
fn set_linear(row: &mut super::Row, vb: Option<f64>, linear: LinearOutcome, width: f64) {
    let va = linear.speed;
    let both = vb.zip(va);
    let loss = both.map(|(vb, va)| {
        let margin = (SUBCRITICAL_MARGIN * va).max(width);
        if va - vb > margin {
            "subcritical"
        } else if vb - va > margin {
            "above_linear"
        } else {
            "supercritical"
        }
    });
    row.set("linear_critical_speed", Cell::opt(va))
        .set(
            "linear_search",
            linear.search.map_or(Cell::Empty, Cell::Text),
        )
        .set("hysteresis", Cell::opt(both.map(|(vb, va)| va - vb)))
        .set("loss", loss.map_or(Cell::Empty, Cell::Text));
}

/// The row of a finished search.
fn cells(s: &Search, plan: &RunPlan) -> Vec<Cell> {
    let search = plan.sweep.scenario.search;
    let (status, reason) = s.ended.unwrap_or((Status::Found, None));
    let found = status == Status::Found;
    let vb = found.then_some(0.5 * (s.lo + s.hi));
    let va = linear_critical_speed(&s.params, search);
    let at_hi = s.at_hi.filter(|_| found);
    let mut row = super::Row::new(COLUMNS);
    row.set("status", Cell::Text(status.name()))
        .set("reason", reason.map_or(Cell::Empty, Cell::Text))
        .set("critical_speed", Cell::opt(vb))
        .set("speed_stable", Cell::opt(found.then_some(s.lo)))
        .set("speed_hunting", Cell::opt(found.then_some(s.hi)))
        .set(
            "hunting_amplitude",
            Cell::opt(at_hi.and_then(|j| j.amplitude)),
        )
        .set(
            "hunting_frequency",
            Cell::opt(at_hi.and_then(|j| j.amplitude.and(j.frequency))),
        )
        .set("runs", Cell::Num(s.runs as f64))
        .set("variant_steps", Cell::Num(s.steps as f64))
        .set(
            "equivalent_conicity",
            Cell::opt(crate::physics::vehicle::equivalent_conicity(&s.params)),
        );
    set_linear(&mut row, vb, va, s.hi - s.lo);
    row.cells()
}

/// The `scenario` object of `manifest.json`: the kind and its settings as resolved (`length`: how the run length was set).
pub fn settings(plan: &crate::plan::RunPlan, length: serde_json::Value) -> serde_json::Value {
    match plan.sweep.scenario.method {
        crate::sweep::Method::Ramp => ramp_settings(plan, length),
        crate::sweep::Method::Bisection => bisection_settings(plan, length),
    }
}

/// [`settings`] of the ramp method.
fn ramp_settings(plan: &crate::plan::RunPlan, length: serde_json::Value) -> serde_json::Value {
    let sc = &plan.sweep.scenario;
    let dt = plan.sweep.base.get(crate::params::P::TimeStep);
    serde_json::json!({
        "kind": sc.kind.name(),
        "method": "ramp: one run per variant with the speed held at from_speed for the hold, then falling at ramp_rate to to_speed, and one at half the rate; V_B where max |y| over the wheelsets last crossed the threshold (seed 002; docs/scenarios.md)",
        "from_speed_m_s": sc.ramp.from_speed,
        "to_speed_m_s": sc.ramp.to_speed,
        "ramp_rate_m_s2": sc.ramp.rate,
        "half_rate_m_s2": 0.5 * sc.ramp.rate,
        "hold_s": sc.ramp.hold,
        "steps_per_run": plan.steps,
        "time_step_s": dt,
        "length": length,
        "speed_in_a_step": "the speed at the middle of the step; the speed-dependent constants formed from it every step (physics::vehicle::Ramp)",
        "disturbance_m": sc.disturbance,
        "disturbed": "the leading wheelset only",
        "threshold_m": sc.threshold,
        "rate_margin": crate::scenario::critical_speed::RATE_MARGIN,
        "linear_scan": {"from_m_s": sc.search.from, "to_m_s": sc.search.to, "scan_step_m_s": sc.search.step},
        "subcritical_margin": crate::scenario::critical_speed::SUBCRITICAL_MARGIN,
    })
}

/// [`settings`] of the bisection.
fn bisection_settings(plan: &crate::plan::RunPlan, length: serde_json::Value) -> serde_json::Value {
    let sc = &plan.sweep.scenario;
    let dt = plan.sweep.base.get(crate::params::P::TimeStep);
    serde_json::json!({
        "kind": sc.kind.name(),
        "method": "bisection over speed with fixed-speed runs judged by the growth verdict (docs/scenarios.md)",
        "search_from_m_s": sc.search.from,
        "search_to_m_s": sc.search.to,
        "speed_tolerance_m_s": sc.speed_tolerance,
        "bisection_rounds": crate::scenario::critical_speed::rounds(sc.search.from, sc.search.to, sc.speed_tolerance),
        "scan_step_m_s": sc.search.step,
        "max_steps_per_run": plan.steps,
        "time_step_s": dt,
        "length": length,
        "run_length": match plan.length {
            crate::plan::Length::Cli => "run --steps, every run",
            crate::plan::Length::Scenario => "the file's, every run",
            _ => "derived per round for its slowest variant at its own speed",
        },
        "disturbance_m": sc.disturbance,
        "threshold_m": sc.threshold,
        "growth_tolerance_per_s": sc.growth_tolerance,
        "subcritical_margin": crate::scenario::critical_speed::SUBCRITICAL_MARGIN,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_halve_the_range_down_to_the_tolerance() {
        assert_eq!(rounds(1.0, 150.0, DEFAULT_SPEED_TOLERANCE), 11); // 149/2^11 = 0.073
        assert_eq!(rounds(0.0, 1.0, 1.0), 0);
        assert_eq!(rounds(0.0, 1.0, 0.5), 1);
        assert_eq!(rounds(0.0, 1.0, 0.49), 2);
    }

    #[test]
    fn a_run_counts_as_hunting_unless_it_decays() {
        let j = |s| Judgement::bare(s);
        assert_eq!(seen(j(Status::Decaying)), Seen::Stable);
        for s in [Status::LimitCycle, Status::Growing, Status::Diverged] {
            assert!(matches!(seen(j(s)), Seen::Hunting(_)), "{s:?}");
        }
        assert!(matches!(
            seen(j(Status::Undetermined)),
            Seen::Undetermined(_)
        ));
    }
}
