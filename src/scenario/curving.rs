//! `curving`: the vehicle runs through a curve with transitions (the track's
//! `track.*` parameters: lead-in, entry transition, arc of `track.radius` with
//! `track.cant`, exit transition) at `speed`, and each variant gets the wear and safety
//! numbers a curving study reports (Wu et al. 2014 Figs 10–21; seed 002 Fig. 9 and
//! Table 3; seed 003's flange-climb coefficient):
//!
//! - over the **steady curve** (each wheelset while its own station is on the circular
//!   arc, the accumulators' `arc_*` sums): frictional power, Tγ = P / V, the USFD wear
//!   rate and the WLRM RCF damage of each wheel ([`crate::wear`]), the attack angle,
//!   the wheelset lateral force H, seed 002's wear index H × attack angle and the
//!   contact point's lateral position on each wheel's profile;
//! - **maxima over the run**: lateral wheel force Y, track-shifting force ΣY against
//!   Prud'homme's limit, Y/Q against Nadal's limit, the flange-climb coefficient K_s at
//!   the instant of each wheelset's largest Y/Q ([`crate::safety`]), wheel-load
//!   reduction, wheel rotation-speed difference (IRW, DCW) and the time a DCW's clutch
//!   slips.
//!
//! The CSV gives the worst wheel (or wheelset) of each quantity; `wheels.csv` and
//! `npy/wheels/` give every wheel's and wheelset's ([`WHEEL_COLUMNS`]), from the same
//! numbers, so the CSV's value is the reduction of them. One run per variant on
//! the engine (either back end, bit-identical), centred at t = 0 unless
//! `scenario.disturbance` is given; the default length takes the last wheelset 10 m past
//! the end of the exit transition at the variant's speed. docs/scenarios.md §curving.

use super::{Per, Row, WheelColumn, WheelRow};
use crate::engine::VariantResult;
use crate::params::{Params, P};
use crate::physics::accumulators::flat;
use crate::physics::vehicle::{Config, WheelsetKind};
use crate::results::{Cell, Column, Over};
use crate::safety::{self, FlangeWheel};
use crate::verdict::Status;
use crate::wear::{self, RcfThresholds};

/// Distance the last wheelset runs past the end of the exit transition in the default
/// run length [m] (the exit's maxima are in the run).
pub const RUN_OUT: f64 = 10.0;

/// The time for the last wheelset of a variant to run [`RUN_OUT`] past the end of the
/// exit transition from the start [s] (the default run length); `None` at zero speed.
pub fn passage_time(p: &Params) -> Option<f64> {
    let v = p.get(P::Speed);
    let veh = crate::physics::vehicle::Vehicle::<f64>::from_params(p).ok()?;
    let last = (0..veh.config.n_ws())
        .map(|i| veh.x_ws[i])
        .fold(f64::INFINITY, f64::min);
    (v > 0.0).then(|| (veh.track.s_end - last + RUN_OUT) / v)
}

/// The metric columns of `curving`.
pub const COLUMNS: &[Column] = &[
    Column {
        name: "status",
        label: "curving verdict",
        unit: "-",
        meaning: "within_limits (max Y/Q below Nadal's limit, max track-shifting force below Prud'homme's, K_s >= 1) | limit_exceeded | diverged | invalid",
        over: Over::Nothing,
    },
    Column {
        name: "reason",
        label: "reason code",
        unit: "-",
        meaning: "limit_exceeded: the first criterion exceeded (nadal, prudhomme, flange_climb); invalid: why (a code); empty otherwise",
        over: Over::Nothing,
    },
    Column {
        name: "diverged_at",
        label: "time of divergence",
        unit: "s",
        meaning: "time the variant left solver.max_lateral or became non-finite; empty unless diverged",
        over: Over::Nothing,
    },
    Column {
        name: "arc_time",
        label: "time on the arc",
        unit: "s",
        meaning: "time the leading wheelset spent on the circular arc (the steady-curve window); the steady-curve columns are empty when 0",
        over: Over::Nothing,
    },
    Column {
        name: "frictional_power",
        label: "frictional power of the worst wheel",
        unit: "W",
        meaning: "steady-curve mean frictional power of the worst wheel (creep force x creep velocity)",
        over: Over::SteadyCurve,
    },
    Column {
        name: "tgamma",
        label: "steady-curve Tγ of the worst wheel",
        unit: "N",
        meaning: "steady-curve T-gamma of the worst wheel: its mean frictional power / V (the energy dissipated per metre rolled)",
        over: Over::SteadyCurve,
    },
    Column {
        name: "wear_rate",
        label: "wear rate of the worst wheel",
        unit: "ug/m",
        meaning: "steady-curve wheel wear of the worst wheel: USFD wear coefficient K(Tgamma/A) x A, A the Hertz contact area at its mean load (Braghin et al. 2006)",
        over: Over::SteadyCurve,
    },
    Column {
        name: "rcf_damage",
        label: "RCF damage of the worst wheel",
        unit: "1",
        meaning: "steady-curve Whole Life Rail Model RCF damage per wheel passage of the worst wheel, from its T-gamma (wear.rcf_onset, wear.rcf_peak, wear.rcf_wear_out; Burstow 2003)",
        over: Over::SteadyCurve,
    },
    Column {
        name: "attack_angle",
        label: "steady-curve attack angle",
        unit: "rad",
        meaning: "steady-curve mean yaw angle of the wheelset to the track (the attack angle), largest |value| over the wheelsets, with its sign (the yaw's: positive turns the wheelset's front to the left, toward the inside of a left-hand curve)",
        over: Over::SteadyCurve,
    },
    Column {
        name: "lateral_force",
        label: "wheelset lateral force H",
        unit: "N",
        meaning: "steady-curve mean wheelset lateral force on the rails H = Y_L + Y_R, largest |value| over the wheelsets, with its sign",
        over: Over::SteadyCurve,
    },
    Column {
        name: "wear_index",
        label: "wear index |H|·|α|",
        unit: "N*rad",
        meaning: "seed 002's wear index: |H| x |attack angle| of the steady-curve means, largest over the wheelsets",
        over: Over::SteadyCurve,
    },
    Column {
        name: "contact_position",
        label: "contact position on the wheel",
        unit: "m",
        meaning: "steady-curve mean position of the contact point on the wheel profile, from the taping line, positive toward the field side, of the wheel whose contact lies furthest toward its flange (the smallest; cone model: the tread point, -y on the left wheel, +y on the right)",
        over: Over::SteadyCurve,
    },
    Column {
        name: "energy_per_metre",
        label: "frictional energy per metre",
        unit: "J/m",
        meaning: "frictional energy of all wheels over the whole run per metre run",
        over: Over::WholeRun,
    },
    Column {
        name: "max_y",
        label: "largest lateral wheel force Y",
        unit: "N",
        meaning: "largest lateral force |Y| of any wheel on its rail over the run (creep + flange)",
        over: Over::WholeRun,
    },
    Column {
        name: "max_track_shift",
        label: "largest track-shifting force ΣY",
        unit: "N",
        meaning: "largest track-shifting force |Y_L + Y_R| of any wheelset over the run",
        over: Over::WholeRun,
    },
    Column {
        name: "prudhomme_limit",
        label: "Prud'homme's limit",
        unit: "N",
        meaning: "Prud'homme's limit of the track-shifting force, 10 kN + axle_load/3 (EN 14363)",
        over: Over::Nothing,
    },
    Column {
        name: "prudhomme_ratio",
        label: "ΣY over Prud'homme's limit",
        unit: "1",
        meaning: "max_track_shift / prudhomme_limit (below 1: within the limit)",
        over: Over::WholeRun,
    },
    Column {
        name: "max_y_q",
        label: "largest derailment quotient Y/Q",
        unit: "1",
        meaning: "largest derailment quotient Y/Q of any wheel over the run (at its own load)",
        over: Over::WholeRun,
    },
    Column {
        name: "nadal_limit",
        label: "Nadal's limit of Y/Q",
        unit: "1",
        meaning: "Nadal's Y/Q limit (tan beta - mu) / (1 + mu tan beta) for flange.angle beta and contact.friction mu",
        over: Over::Nothing,
    },
    Column {
        name: "nadal_ratio",
        label: "Y/Q over Nadal's limit",
        unit: "1",
        meaning: "max_y_q / nadal_limit (below 1: within the limit)",
        over: Over::WholeRun,
    },
    Column {
        name: "flange_climb_ks",
        label: "flange-climb coefficient K_{s}",
        unit: "1",
        meaning: "Mikhailov et al.'s flange-climb coefficient K_s (seed 003 eq 16) of the wheel design here (tread and flange one body), at each wheelset's largest Y/Q with its attack angle there, smallest over the wheelsets (below 1: climbs); empty without lateral force",
        over: Over::WholeRun,
    },
    Column {
        name: "flange_climb_ks_rotating",
        label: "K_{s} with a rotating flange",
        unit: "1",
        meaning: "the same for a wheel whose flange rotates on its own (PWD, K_w = flange.rotation_ratio; seed 003 eq 12), for comparison",
        over: Over::WholeRun,
    },
    Column {
        name: "max_unloading",
        label: "largest wheel unloading ΔQ/Q₀",
        unit: "1",
        meaning: "largest quasi-static wheel-load reduction 1 - Q/(W/2) of any wheel (vehicle.cg_height; 0 without load transfer)",
        over: Over::WholeRun,
    },
    Column {
        name: "max_attack_angle",
        label: "largest attack angle",
        unit: "rad",
        meaning: "largest |attack angle| of any wheelset over the run",
        over: Over::WholeRun,
    },
    Column {
        name: "max_dw",
        label: "largest |ω_{L} − ω_{R}|",
        unit: "rad/s",
        meaning: "largest |omega_L - omega_R| of any wheelset over the run (0 for solid axles)",
        over: Over::WholeRun,
    },
    Column {
        name: "clutch_slip_time",
        label: "clutch slip time",
        unit: "s",
        meaning: "DCW: the total time a wheelset's clutch slipped during the run, largest over the wheelsets; empty for other wheelset kinds",
        over: Over::WholeRun,
    },
    super::MAX_CONTROL_TORQUE,
    super::RMS_CONTROL_TORQUE,
];

/// The scenario's table row.
pub const SPEC: super::ScenarioSpec = super::ScenarioSpec {
    columns: COLUMNS,
    wheel_columns: WHEEL_COLUMNS,
    statuses: &[
        Status::WithinLimits,
        Status::LimitExceeded,
        Status::Diverged,
        Status::Invalid,
    ],
    maps: &[
        super::MapMetric {
            column: "tgamma",
            caveat: None,
            shares: &[],
            empty: None,
            hatched: &[Status::Diverged],
            title_speed: super::TitleSpeed::AtSpeed,
            boundary: None,
            colormap: crate::render::Colormap::Viridis,
            beyond: None,
        },
        super::MapMetric {
            column: "max_y_q",
            caveat: None,
            shares: &[],
            empty: None,
            hatched: &[Status::Diverged],
            title_speed: super::TitleSpeed::AtSpeed,
            boundary: None,
            colormap: crate::render::Colormap::Viridis,
            beyond: None,
        },
        super::MapMetric {
            column: "frictional_power",
            caveat: None,
            shares: &[],
            empty: None,
            hatched: &[Status::Diverged],
            title_speed: super::TitleSpeed::AtSpeed,
            boundary: None,
            colormap: crate::render::Colormap::Viridis,
            beyond: None,
        },
    ],
    at_speed: &[],
    compute: super::Compute::OneRun(|_, run, r, cfg, p| {
        evaluate(r, cfg, p.get(P::TimeStep), run.steps, p)
    }),
    length: |_| super::LengthRule::CurvePassage,
    settings,
    describe: super::describe_fixed_speed,
};

/// The per-wheel columns of `curving` (`wheels.csv`, `npy/wheels/`): each wheel's or
/// wheelset's value of the quantities of which [`COLUMNS`] holds the worst (the sum for
/// the energy). Empty for the slots the vehicle does not have, and as the CSV's column
/// where that is empty (diverged, not on the arc, no lateral force).
pub const WHEEL_COLUMNS: &[WheelColumn] = &[
    WheelColumn {
        name: "frictional_power",
        unit: "W",
        meaning: "steady-curve mean frictional power of the wheel",
        per: Per::Wheel,
    },
    WheelColumn {
        name: "tgamma",
        unit: "N",
        meaning: "steady-curve T-gamma of the wheel (its mean frictional power / V)",
        per: Per::Wheel,
    },
    WheelColumn {
        name: "wear_rate",
        unit: "ug/m",
        meaning: "steady-curve USFD wear rate of the wheel at its mean load",
        per: Per::Wheel,
    },
    WheelColumn {
        name: "rcf_damage",
        unit: "1",
        meaning: "steady-curve WLRM RCF damage per passage of the wheel",
        per: Per::Wheel,
    },
    WheelColumn {
        name: "contact_position",
        unit: "m",
        meaning: "steady-curve mean contact point on the wheel's profile from its taping line, positive toward the field side",
        per: Per::Wheel,
    },
    WheelColumn {
        name: "energy_per_metre",
        unit: "J/m",
        meaning: "frictional energy of the wheel over the whole run per metre run (variants.csv: the sum over the wheels)",
        per: Per::Wheel,
    },
    WheelColumn {
        name: "arc_time",
        unit: "s",
        meaning: "time the wheelset spent on the circular arc (its steady-curve window; variants.csv: the leading wheelset's)",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "attack_angle",
        unit: "rad",
        meaning: "steady-curve mean attack angle of the wheelset",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "lateral_force",
        unit: "N",
        meaning: "steady-curve mean wheelset lateral force H = Y_L + Y_R",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "wear_index",
        unit: "N*rad",
        meaning: "seed 002's wear index |H| x |attack angle| of the wheelset's steady-curve means",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "max_y",
        unit: "N",
        meaning: "largest |Y| of either wheel of the wheelset over the run",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "max_track_shift",
        unit: "N",
        meaning: "largest track-shifting force |Y_L + Y_R| of the wheelset over the run",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "max_y_q",
        unit: "1",
        meaning: "largest Y/Q of either wheel of the wheelset (the flanging one) over the run",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "flange_climb_ks",
        unit: "1",
        meaning: "K_s (seed 003 eq 16) at the wheelset's largest Y/Q; empty without lateral force",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "flange_climb_ks_rotating",
        unit: "1",
        meaning: "K_s of a rotating-flange wheel (seed 003 eq 12) at the same instant",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "max_unloading",
        unit: "1",
        meaning: "largest wheel-load reduction of either wheel of the wheelset",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "max_attack_angle",
        unit: "rad",
        meaning: "largest |attack angle| of the wheelset over the run",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "max_dw",
        unit: "rad/s",
        meaning: "largest |omega_L - omega_R| of the wheelset (0 for solid axles)",
        per: Per::Wheelset,
    },
    WheelColumn {
        name: "clutch_slip_time",
        unit: "s",
        meaning: "DCW: the time the wheelset's clutch slipped; empty for other kinds",
        per: Per::Wheelset,
    },
];

/// The metric cells of one variant from its result (vehicle configuration `cfg`, time
/// step `dt`, `steps` steps) and parameters, in [`COLUMNS`] order. Empty where diverged
/// or where the steady curve was not reached.
pub fn cells(r: &VariantResult, cfg: Config, dt: f64, steps: u32, p: &Params) -> Vec<Cell> {
    evaluate(r, cfg, dt, steps, p).0
}

/// [`cells`] and the per-wheel cells ([`WHEEL_COLUMNS`], through [`WheelRow`]) of one
/// variant: every wheel's values first, the CSV's worst (or sum) reduced from them.
pub fn evaluate(
    r: &VariantResult,
    cfg: Config,
    dt: f64,
    steps: u32,
    p: &Params,
) -> (Vec<Cell>, Vec<Cell>) {
    let mut row = Row::new(COLUMNS);
    let mut wheels = WheelRow::new(WHEEL_COLUMNS);
    let n_ws = cfg.n_ws();
    let axle_load = p.get(P::AxleLoad);
    let prud = safety::prudhomme_limit(axle_load);
    let (beta, mu) = (p.get(P::FlangeAngle), p.get(P::Friction));
    let nadal = safety::nadal_limit(beta, mu);
    row.set("prudhomme_limit", Cell::Num(prud))
        .set("nadal_limit", Cell::Num(nadal));
    if r.diverged {
        row.set("status", Cell::Text(Status::Diverged.name()))
            .set("diverged_at", Cell::Num(r.diverged_step as f64 * dt));
        return (row.cells(), wheels.cells());
    }
    let a = |k: usize| r.accum[k] as f64;
    let over = |base: usize| (0..n_ws).map(|i| a(base + i)).fold(0.0, f64::max);
    let v = p.get(P::Speed);

    // Steady curve, per wheel: mean power, Tγ, wear, RCF.
    let static_area = {
        let e = crate::physics::hertz::ellipse(
            axle_load / 2.0,
            p.get(P::WheelRadius),
            p.get(P::RailHeadRadius),
            p.get(P::YoungModulus),
        );
        std::f64::consts::PI * e.ax * e.ay * 1e6 // mm²
    };
    let rcf = RcfThresholds {
        onset: p.get(P::RcfOnset),
        peak: p.get(P::RcfPeak),
        wear_out: p.get(P::RcfWearOut),
    };
    let mut worst_power = None::<f64>;
    let mut worst_wear = None::<f64>;
    let mut worst_rcf = None::<f64>;
    let mut worst_pos = None::<f64>;
    let mut worst_psi = None::<f64>;
    let mut worst_h = None::<f64>;
    let mut worst_index = None::<f64>;
    let larger = |m: Option<f64>, x: f64| Some(m.map_or(x, |m| m.max(x)));
    let smaller = |m: Option<f64>, x: f64| Some(m.map_or(x, |m| m.min(x)));
    let larger_abs = |m: Option<f64>, x: f64| match m {
        Some(m) if m.abs() >= x.abs() => Some(m),
        _ => Some(x),
    };
    let distance = v * steps as f64 * dt;
    for i in 0..n_ws {
        let n = a(flat::ARC_N + i);
        wheels.set("arc_time", i, Cell::Num(n * dt));
        for (side, energy) in [(0, flat::ENERGY_L), (1, flat::ENERGY_R)] {
            wheels.set(
                "energy_per_metre",
                2 * i + side,
                Cell::opt((distance > 0.0).then(|| a(energy + i) / distance)),
            );
        }
        if n == 0.0 {
            continue;
        }
        for (side, power, load, pos) in [
            (0, flat::ARC_POWER_L, flat::ARC_LOAD_L, flat::ARC_POS_L),
            (1, flat::ARC_POWER_R, flat::ARC_LOAD_R, flat::ARC_POS_R),
        ] {
            let power = a(power + i) / n;
            let load = (a(load + i) / n).max(0.0);
            let pos = a(pos + i) / n;
            let tgamma = power / v;
            // Hertz: the area grows as the load to the 2/3.
            let area = static_area * load.powf(2.0 / 3.0);
            let wear = wear::usfd_wear_rate(tgamma, area);
            let damage = wear::wlrm_rcf_damage(tgamma, &rcf);
            let k = 2 * i + side;
            wheels
                .set("frictional_power", k, Cell::Num(power))
                .set("tgamma", k, Cell::Num(tgamma))
                .set("wear_rate", k, Cell::Num(wear))
                .set("rcf_damage", k, Cell::Num(damage))
                .set("contact_position", k, Cell::Num(pos));
            worst_power = larger(worst_power, power);
            worst_wear = larger(worst_wear, wear);
            worst_rcf = larger(worst_rcf, damage);
            worst_pos = smaller(worst_pos, pos);
        }
        let psi = a(flat::ARC_PSI + i) / n;
        let h = a(flat::ARC_H + i) / n;
        let index = h.abs() * psi.abs();
        wheels
            .set("attack_angle", i, Cell::Num(psi))
            .set("lateral_force", i, Cell::Num(h))
            .set("wear_index", i, Cell::Num(index));
        worst_psi = larger_abs(worst_psi, psi);
        worst_h = larger_abs(worst_h, h);
        worst_index = larger(worst_index, index);
    }
    row.set("arc_time", Cell::Num(a(flat::ARC_N) * dt))
        .set("frictional_power", Cell::opt(worst_power))
        .set("tgamma", Cell::opt(worst_power.map(|pw| pw / v)))
        .set("wear_rate", Cell::opt(worst_wear))
        .set("rcf_damage", Cell::opt(worst_rcf))
        .set("attack_angle", Cell::opt(worst_psi))
        .set("lateral_force", Cell::opt(worst_h))
        .set("wear_index", Cell::opt(worst_index))
        .set("contact_position", Cell::opt(worst_pos));

    // Over the run.
    let energy: f64 = (0..n_ws)
        .map(|i| a(flat::ENERGY_L + i) + a(flat::ENERGY_R + i))
        .sum();
    let max_track_shift = over(flat::MAX_SUM_Y);
    let max_y_q = over(flat::MAX_QP);
    let (r_w, h_f) = (p.get(P::WheelRadius), p.get(P::FlangeHeight));
    let ks_of = |i: usize, wheel: FlangeWheel| {
        (a(flat::MAX_QP + i) > 0.0).then(|| {
            let d = 1.0 / a(flat::MAX_QP + i);
            safety::flange_climb_ks(d, a(flat::PSI_AT_QP + i), beta, mu, r_w, h_f, wheel)
        })
    };
    let rotating = FlangeWheel::Rotating {
        k_w: p.get(P::FlangeRotationRatio),
    };
    let ks = |wheel: FlangeWheel| (0..n_ws).filter_map(|i| ks_of(i, wheel)).reduce(f64::min);
    let ks_here = ks(FlangeWheel::Traditional);
    let ks_rotating = ks(rotating);
    let dcw = cfg.wheelset == WheelsetKind::Dcw;
    for i in 0..n_ws {
        wheels
            .set("max_y", i, Cell::Num(a(flat::MAX_Q + i)))
            .set("max_track_shift", i, Cell::Num(a(flat::MAX_SUM_Y + i)))
            .set("max_y_q", i, Cell::Num(a(flat::MAX_QP + i)))
            .set(
                "flange_climb_ks",
                i,
                Cell::opt(ks_of(i, FlangeWheel::Traditional)),
            )
            .set("flange_climb_ks_rotating", i, Cell::opt(ks_of(i, rotating)))
            .set("max_unloading", i, Cell::Num(a(flat::MAX_UNLOAD + i)))
            .set("max_attack_angle", i, Cell::Num(a(flat::MAX_PSI + i)))
            .set("max_dw", i, Cell::Num(a(flat::MAX_DW + i)))
            .set(
                "clutch_slip_time",
                i,
                Cell::opt(dcw.then(|| a(flat::SLIP_N + i) * dt)),
            );
    }
    row.set(
        "energy_per_metre",
        Cell::opt((distance > 0.0).then(|| energy / distance)),
    )
    .set("max_y", Cell::Num(over(flat::MAX_Q)))
    .set("max_track_shift", Cell::Num(max_track_shift))
    .set("prudhomme_ratio", Cell::Num(max_track_shift / prud))
    .set("max_y_q", Cell::Num(max_y_q))
    .set("nadal_ratio", Cell::Num(max_y_q / nadal))
    .set("flange_climb_ks", Cell::opt(ks_here))
    .set("flange_climb_ks_rotating", Cell::opt(ks_rotating))
    .set("max_unloading", Cell::Num(over(flat::MAX_UNLOAD)))
    .set("max_attack_angle", Cell::Num(over(flat::MAX_PSI)))
    .set("max_dw", Cell::Num(over(flat::MAX_DW)))
    .set(
        "clutch_slip_time",
        Cell::opt(dcw.then(|| over(flat::SLIP_N) * dt)),
    );
    let exceeded = if max_y_q > nadal {
        Some("nadal")
    } else if max_track_shift > prud {
        Some("prudhomme")
    } else if ks_here.is_some_and(|k| k < 1.0) {
        Some("flange_climb")
    } else {
        None
    };
    match exceeded {
        Some(why) => row
            .set("status", Cell::Text(Status::LimitExceeded.name()))
            .set("reason", Cell::Text(why)),
        None => row.set("status", Cell::Text(Status::WithinLimits.name())),
    };
    super::set_control(&mut row, r, cfg, steps);
    (row.cells(), wheels.cells())
}

/// The `scenario` object of `manifest.json`: the kind and its settings as resolved (`length`: how the run length was set).
pub fn settings(plan: &crate::plan::RunPlan, length: serde_json::Value) -> serde_json::Value {
    let sc = &plan.sweep.scenario;
    let mut m = super::fixed_speed_settings(plan, length);
    m.extend(
        serde_json::json!({
            "run_length": match plan.length {
                crate::plan::Length::Cli => "run --steps".to_string(),
                crate::plan::Length::Scenario => "the file's".to_string(),
                _ => format!("derived: the last wheelset {} m past the end of the exit transition at the slowest variant's speed", crate::scenario::curving::RUN_OUT),
            },
            "disturbance_m": sc.disturbance,
            "steady_curve": "each wheelset while its own station is on the circular arc: from track.lead_in + track.entry_transition for track.curve_length",
            "wear_function": "USFD (Braghin et al. 2006) at the steady-curve mean T-gamma and the Hertz area at the mean load",
            "rcf_function": "Whole Life Rail Model (Burstow 2003), wear.rcf_onset / rcf_peak / rcf_wear_out",
            "limits": "Nadal (flange.angle, contact.friction), Prud'homme 10 kN + P/3, flange-climb K_s >= 1 (Mikhailov et al. 2022)",
        })
        .as_object()
        .expect("an object")
        .clone(),
    );
    serde_json::Value::Object(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::accumulators::N_ACCUM;

    fn result(accum: [f32; N_ACCUM]) -> VariantResult {
        VariantResult {
            state: [0.0; crate::physics::vehicle::N_STATE],
            modes: [0.0; 4],
            accum,
            diverged: false,
            diverged_step: 0,
        }
    }

    /// A two-wheelset DCW result with known accumulators: every cell by hand.
    #[test]
    fn cells_from_known_accumulators() {
        let mut p = Params::default();
        p.set_text("wheelset.kind", "dcw").unwrap();
        p.set(P::Speed, 10.0).unwrap();
        let (dt, steps) = (1e-3, 10_000u32);
        let mut acc = [0.0f32; N_ACCUM];
        // Wheelset 1 on the arc for 2000 steps, wheelset 2 for 1000.
        acc[flat::ARC_N] = 2000.0;
        acc[flat::ARC_N + 1] = 1000.0;
        acc[flat::ARC_POWER_L] = 2000.0 * 300.0; // 300 W: Tγ = 30 N
        acc[flat::ARC_POWER_R] = 2000.0 * 500.0; // 500 W: Tγ = 50 N
        acc[flat::ARC_LOAD_L] = 2000.0 * 0.8;
        acc[flat::ARC_LOAD_R] = 2000.0 * 1.25;
        acc[flat::ARC_POWER_L + 1] = 1000.0 * 100.0;
        acc[flat::ARC_POWER_R + 1] = 1000.0 * 200.0;
        acc[flat::ARC_LOAD_L + 1] = 1000.0;
        acc[flat::ARC_LOAD_R + 1] = 1000.0;
        acc[flat::ARC_PSI] = 2000.0 * 0.004;
        acc[flat::ARC_PSI + 1] = 1000.0 * -0.005;
        acc[flat::ARC_H] = 2000.0 * 10_000.0;
        acc[flat::ARC_H + 1] = 1000.0 * 2_000.0;
        acc[flat::ENERGY_L] = 1000.0;
        acc[flat::ENERGY_R + 1] = 2000.0;
        acc[flat::MAX_Q] = 30_000.0;
        acc[flat::MAX_Q + 1] = 20_000.0;
        acc[flat::MAX_SUM_Y + 1] = 25_000.0;
        acc[flat::MAX_QP] = 0.5;
        acc[flat::MAX_QP + 1] = 0.25;
        acc[flat::PSI_AT_QP] = 0.01;
        acc[flat::PSI_AT_QP + 1] = 0.002;
        acc[flat::MAX_UNLOAD + 1] = 0.3;
        acc[flat::MAX_PSI] = 0.006;
        acc[flat::MAX_DW + 1] = 0.7;
        acc[flat::SLIP_N] = 100.0;
        acc[flat::SLIP_N + 1] = 300.0;
        acc[flat::SLIP_N + 2] = 9000.0; // a slot the vehicle does not have
        acc[flat::ARC_POS_L] = 2000.0 * 0.003; // the inner wheel toward its field side
        acc[flat::ARC_POS_R] = 2000.0 * -0.004; // the outer one toward its flange
        acc[flat::ARC_POS_L + 1] = 1000.0 * 0.001;
        acc[flat::ARC_POS_R + 1] = 1000.0 * -0.002;
        acc[flat::ARC_POS_L + 2] = -9000.0; // a slot the vehicle does not have
        let cfg = |p: &Params| {
            crate::physics::vehicle::Vehicle::<f64>::from_params(p)
                .unwrap()
                .config
        };
        let (c, w) = evaluate(&result(acc), cfg(&p), dt, steps, &p);
        assert_eq!(c, cells(&result(acc), cfg(&p), dt, steps, &p));
        let col = |n: &str| c[COLUMNS.iter().position(|k| k.name == n).unwrap()];
        let num = |n: &str| match col(n) {
            Cell::Num(x) => x,
            other => panic!("{n}: {other:?}"),
        };
        let close = |n: &str, want: f64| {
            let got = num(n);
            assert!(
                (got - want).abs() <= 1e-6 * want.abs(),
                "{n}: {got} vs {want}"
            );
        };
        assert_eq!(col("status"), Cell::Text("within_limits"));
        assert_eq!(col("reason"), Cell::Empty);
        assert_eq!(col("diverged_at"), Cell::Empty);
        close("arc_time", 2.0);
        close("frictional_power", 500.0);
        close("tgamma", 50.0);
        // The right wheel of wheelset 1 at 1.25 times the static load: Hertz area.
        let e = crate::physics::hertz::ellipse(
            p.get(P::AxleLoad) / 2.0,
            p.get(P::WheelRadius),
            p.get(P::RailHeadRadius),
            p.get(P::YoungModulus),
        );
        let area = std::f64::consts::PI * e.ax * e.ay * 1e6 * 1.25f64.powf(2.0 / 3.0);
        let k = crate::wear::usfd_wear_coefficient(50.0 / area);
        let wear_r1 = k * area;
        // The other wheels dissipate less; with a lower Tγ/A their wear is lower too.
        close("wear_rate", wear_r1);
        close("rcf_damage", 1e-5 * (50.0 - 15.0));
        close("attack_angle", -0.005);
        close("lateral_force", 10_000.0);
        close("wear_index", 40.0);
        close("energy_per_metre", 3000.0 / (10.0 * 10.0));
        close("max_y", 30_000.0);
        close("max_track_shift", 25_000.0);
        let prud = 10e3 + p.get(P::AxleLoad) / 3.0;
        close("prudhomme_limit", prud);
        close("prudhomme_ratio", 25_000.0 / prud);
        close("max_y_q", 0.5);
        let nadal = crate::safety::nadal_limit(p.get(P::FlangeAngle), p.get(P::Friction));
        close("nadal_limit", nadal);
        close("nadal_ratio", 0.5 / nadal);
        let ks = |d: f64, psi: f64, w| {
            crate::safety::flange_climb_ks(
                d,
                psi,
                p.get(P::FlangeAngle),
                p.get(P::Friction),
                p.get(P::WheelRadius),
                p.get(P::FlangeHeight),
                w,
            )
        };
        let t = FlangeWheel::Traditional;
        close("flange_climb_ks", ks(2.0, 0.01, t).min(ks(4.0, 0.002, t)));
        let rot = FlangeWheel::Rotating { k_w: 1.021 };
        close(
            "flange_climb_ks_rotating",
            ks(2.0, 0.01, rot).min(ks(4.0, 0.002, rot)),
        );
        close("max_unloading", 0.3);
        close("max_attack_angle", 0.006);
        close("max_dw", 0.7);
        close("clutch_slip_time", 0.3);
        close("contact_position", -0.004);

        // Every wheel's and wheelset's values, by hand: slot k of a per-wheel column is
        // wheelset k / 2, left for even k; the slots of wheelsets 3 and 4 are empty.
        let wheel = |n: &str| -> Vec<Cell> {
            let mut at = 0;
            for c in WHEEL_COLUMNS {
                if c.name == n {
                    return w[at..at + c.per.slots()].to_vec();
                }
                at += c.per.slots();
            }
            panic!("no per-wheel column {n}")
        };
        let nums = |n: &str| -> Vec<Option<f64>> {
            wheel(n)
                .iter()
                .map(|c| match c {
                    Cell::Num(x) => Some(*x),
                    Cell::Empty => None,
                    other => panic!("{n}: {other:?}"),
                })
                .collect()
        };
        let same = |n: &str, want: &[Option<f64>]| {
            let got = nums(n);
            assert_eq!(got.len(), want.len(), "{n}");
            for (k, (g, e)) in got.iter().zip(want).enumerate() {
                match (g, e) {
                    (Some(g), Some(e)) => {
                        assert!((g - e).abs() <= 1e-6 * e.abs(), "{n}[{k}]: {g} vs {e}")
                    }
                    (None, None) => {}
                    _ => panic!("{n}[{k}]: {g:?} vs {e:?}"),
                }
            }
        };
        let four = |a: f64, b: f64, c: f64, d: f64| {
            [Some(a), Some(b), Some(c), Some(d), None, None, None, None]
        };
        same("frictional_power", &four(300.0, 500.0, 100.0, 200.0));
        same("tgamma", &four(30.0, 50.0, 10.0, 20.0));
        same("contact_position", &four(0.003, -0.004, 0.001, -0.002));
        same("energy_per_metre", &four(10.0, 0.0, 0.0, 20.0));
        let area_at = |load: f64| std::f64::consts::PI * e.ax * e.ay * 1e6 * load.powf(2.0 / 3.0);
        let wear = |tg: f64, load: f64| crate::wear::usfd_wear_rate(tg, area_at(load));
        same(
            "wear_rate",
            &four(
                wear(30.0, 0.8),
                wear(50.0, 1.25),
                wear(10.0, 1.0),
                wear(20.0, 1.0),
            ),
        );
        let rcf = |tg: f64| {
            crate::wear::wlrm_rcf_damage(
                tg,
                &crate::wear::RcfThresholds {
                    onset: p.get(P::RcfOnset),
                    peak: p.get(P::RcfPeak),
                    wear_out: p.get(P::RcfWearOut),
                },
            )
        };
        same(
            "rcf_damage",
            &four(rcf(30.0), rcf(50.0), rcf(10.0), rcf(20.0)),
        );
        let two = |a: f64, b: f64| [Some(a), Some(b), None, None];
        same("arc_time", &two(2.0, 1.0));
        same("attack_angle", &two(0.004, -0.005));
        same("lateral_force", &two(10_000.0, 2_000.0));
        same("wear_index", &two(40.0, 10.0));
        same("max_y", &two(30_000.0, 20_000.0));
        same("max_track_shift", &two(0.0, 25_000.0));
        same("max_y_q", &two(0.5, 0.25));
        same("flange_climb_ks", &two(ks(2.0, 0.01, t), ks(4.0, 0.002, t)));
        same(
            "flange_climb_ks_rotating",
            &two(ks(2.0, 0.01, rot), ks(4.0, 0.002, rot)),
        );
        same("max_unloading", &two(0.0, 0.3));
        same("max_attack_angle", &two(0.006, 0.0));
        same("max_dw", &two(0.0, 0.7));
        same("clutch_slip_time", &two(0.1, 0.3));
        // One cell per slot of every column.
        assert_eq!(
            w.len(),
            WHEEL_COLUMNS.iter().map(|c| c.per.slots()).sum::<usize>()
        );

        // A solid axle has no clutch; a variant that never reached the arc has no
        // steady-curve values; Y/Q above Nadal's limit is a limit exceeded.
        p.set_text("wheelset.kind", "solid").unwrap();
        let mut b = acc;
        b[flat::ARC_N] = 0.0;
        b[flat::ARC_N + 1] = 0.0;
        b[flat::MAX_QP] = 1.5;
        let (c, w) = evaluate(&result(b), cfg(&p), dt, steps, &p);
        let col = |n: &str| c[COLUMNS.iter().position(|k| k.name == n).unwrap()];
        assert_eq!(col("clutch_slip_time"), Cell::Empty);
        // Per wheel: nothing of the steady curve, no clutch, the rest as before.
        let mut at = 0;
        for wc in WHEEL_COLUMNS {
            let slots = &w[at..at + wc.per.slots()];
            at += wc.per.slots();
            let steady = [
                "frictional_power",
                "tgamma",
                "wear_rate",
                "rcf_damage",
                "contact_position",
                "attack_angle",
                "lateral_force",
                "wear_index",
                "clutch_slip_time",
            ];
            let filled = slots.iter().filter(|c| **c != Cell::Empty).count();
            let want = if steady.contains(&wc.name) {
                0
            } else {
                wc.per.slots() / 2
            };
            assert_eq!(filled, want, "{}: {slots:?}", wc.name);
        }
        for n in [
            "frictional_power",
            "tgamma",
            "wear_rate",
            "rcf_damage",
            "attack_angle",
            "lateral_force",
            "wear_index",
        ] {
            assert_eq!(col(n), Cell::Empty, "{n}");
        }
        assert_eq!(col("arc_time"), Cell::Num(0.0));
        assert_eq!(col("status"), Cell::Text("limit_exceeded"));
        assert_eq!(col("reason"), Cell::Text("nadal"));
        // Track shift over Prud'homme's limit.
        let mut b = acc;
        b[flat::MAX_SUM_Y] = 2.0 * prud as f32;
        let c = cells(&result(b), cfg(&p), dt, steps, &p);
        assert_eq!(c[1], Cell::Text("prudhomme"));
    }

    #[test]
    fn diverged_variant_has_only_its_time_and_the_limits() {
        let mut r = result([0.0; N_ACCUM]);
        r.diverged = true;
        r.diverged_step = 500;
        let p = Params::default();
        let cfg = crate::physics::vehicle::Vehicle::<f64>::from_params(&p)
            .unwrap()
            .config;
        let c = cells(&r, cfg, 1e-3, 1000, &p);
        let filled: Vec<&str> = COLUMNS
            .iter()
            .zip(&c)
            .filter(|(_, c)| **c != Cell::Empty)
            .map(|(k, _)| k.name)
            .collect();
        assert_eq!(
            filled,
            ["status", "diverged_at", "prudhomme_limit", "nadal_limit"]
        );
        assert_eq!(c[0], Cell::Text("diverged"));
        assert_eq!(c[2], Cell::Num(0.5));
        let (_, w) = evaluate(&r, cfg, 1e-3, 1000, &p);
        assert!(w.iter().all(|c| *c == Cell::Empty), "{w:?}");
    }
}
