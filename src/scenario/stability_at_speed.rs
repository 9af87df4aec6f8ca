//! `stability_at_speed`: a fixed speed, every wheelset displaced laterally at the
//! start, integrated on the engine (GPU or CPU, bit-identical); the verdict is the
//! growth of the oscillation amplitude ([`crate::verdict`], docs/reliability.md), and
//! the columns are the verdict's numbers and the accumulators' maxima.

use super::Row;
use crate::engine::{Run, VariantResult};
use crate::params::{Params, P};
use crate::physics::accumulators::flat;
use crate::physics::vehicle::Config;
use crate::results::{Cell, Column, Over};
use crate::sweep::Scenario;
use crate::verdict::{self, Judgement, Status};

/// The metric columns, after `index` and the axis columns.
pub const COLUMNS: &[Column] = &[
    Column {
        name: "status",
        label: "verdict",
        unit: "-",
        meaning: "decaying | limit_cycle | growing | diverged | undetermined | invalid: the verdict from the growth of the oscillation amplitude over the verdict windows (docs/reliability.md)",
        over: Over::Nothing,
    },
    Column {
        name: "reason",
        label: "reason code",
        unit: "-",
        meaning: "why a variant is invalid or undetermined (a code); empty otherwise",
        over: Over::Nothing,
    },
    Column {
        name: "unstable",
        label: "unstable at speed",
        unit: "bool",
        meaning: "growing, limit_cycle or diverged; empty when undetermined or invalid",
        over: Over::Nothing,
    },
    Column {
        name: "growth_rate",
        label: "growth rate of the oscillation",
        unit: "1/s",
        meaning: "growth rate of the oscillation amplitude over the last two verdict windows, ln(A7/A6)/T_w (the time-domain max Re(lambda)); empty when diverged, undetermined with a window shorter than the motion (the ratio depends on the phase), or an amplitude is below f32's normal range, 1.18e-38 m (0 included: decayed past what f32 resolves, verdict::RESOLVED_AMPLITUDE)",
        over: Over::LastTwoVerdictWindows,
    },
    Column {
        name: "amplitude",
        label: "oscillation amplitude",
        unit: "m",
        meaning: "oscillation amplitude in the last verdict window: half the peak-to-peak lateral displacement, largest over the wheelsets (a limit cycle's amplitude); empty when diverged",
        over: Over::LastVerdictWindow,
    },
    Column {
        name: "frequency",
        label: "oscillation frequency",
        unit: "Hz",
        meaning: "frequency of wheelset 1's lateral motion in the last verdict window, from the sign changes of its velocity; empty when diverged, without oscillation, or when the amplitude is below f32's normal range, 1.18e-38 m",
        over: Over::LastVerdictWindow,
    },
    Column {
        name: "diverged_at",
        label: "time of divergence",
        unit: "s",
        meaning: "time at which the run left solver.max_lateral or became non-finite; empty when it did not",
        over: Over::Nothing,
    },
    Column {
        name: "peak_y",
        label: "peak lateral displacement |y|",
        unit: "m",
        meaning: "largest peak |y| over the metrics window (the last quarter), over the wheelsets; empty when diverged",
        over: Over::MetricsWindow,
    },
    Column {
        name: "rms_y",
        label: "window RMS y",
        unit: "m",
        meaning: "largest RMS y over the metrics window, over the wheelsets; empty when diverged",
        over: Over::MetricsWindow,
    },
    Column {
        name: "max_q",
        label: "largest lateral rail force Y",
        unit: "N",
        meaning: "largest lateral rail force on any wheel (creep + flange); empty when diverged",
        over: Over::WholeRun,
    },
    Column {
        name: "max_qp",
        label: "largest derailment quotient Y/Q",
        unit: "1",
        meaning: "largest derailment quotient Y/Q of any wheel: its lateral rail force over its vertical load, the static W/2 shifted by the quasi-static load transfer of curves (vehicle.cg_height; none when 0); empty when diverged",
        over: Over::WholeRun,
    },
    Column {
        name: "frictional_power",
        label: "mean frictional power",
        unit: "W",
        meaning: "mean frictional power of all wheels over the run; empty when diverged",
        over: Over::WholeRun,
    },
    Column {
        name: "max_dw",
        label: "largest |ω_{L} − ω_{R}|",
        unit: "rad/s",
        meaning: "largest |omega_L - omega_R| of any wheelset (0 for solid axles); empty when diverged",
        over: Over::WholeRun,
    },
    Column {
        name: "t_cross",
        label: "last threshold crossing",
        unit: "s",
        meaning: "time of the last crossing of the threshold by max |y| (-1: never crossed); empty when diverged",
        over: Over::WholeRun,
    },
    Column {
        name: "max_unloading",
        label: "largest wheel unloading ΔQ/Q₀",
        unit: "1",
        meaning: "largest quasi-static wheel-load reduction dQ/Q0 = 1 - Q/(W/2) of any wheel in curves (cant deficiency and body roll: vehicle.cg_height, vehicle.roll_flexibility; 0 without load transfer); empty when diverged",
        over: Over::WholeRun,
    },
    Column {
        name: "equivalent_conicity",
        label: "equivalent conicity as run",
        unit: "1",
        meaning: "the variant's equivalent conicity: on the cone the conicity it runs with (wheel.conicity, or EN 15302 from the profiles at wheel.conicity_amplitude); with contact.geometry = profiles the profile pair's EN 15302 value at wheel.conicity_amplitude, 3 mm when that is 0; a property of the parameters, given for diverged variants too; empty where the profiles give none",
        over: Over::Nothing,
    },
    super::MAX_CONTROL_TORQUE,
    super::RMS_CONTROL_TORQUE,
    Column {
        name: "rate_spread",
        label: "spread of the growth rates",
        unit: "1/s",
        meaning: "max - min of the growth rates of the judged pairs of the last five verdict windows (up to four; a pair that starts before the track is tangent and smooth is left out, the last two never): about 0 for an exponential decay or growth and for a steady limit cycle, large for an irregular hunt (a DCW clutch sticking and slipping); empty where growth_rate is, and with fewer than two judged pairs",
        over: Over::KeptVerdictWindows,
    },
];

/// Where the verdict changes: the edge between the variants whose `unstable` is false
/// and those where it is true, drawn over both default maps.
const VERDICT_BOUNDARY: super::Boundary = super::Boundary::Flag {
    column: "unstable",
    legend: "stability boundary (verdict)",
};

/// The scenario's table row.
pub const SPEC: super::ScenarioSpec = super::ScenarioSpec {
    columns: COLUMNS,
    wheel_columns: &[],
    statuses: &[
        Status::Decaying,
        Status::LimitCycle,
        Status::Growing,
        Status::Diverged,
        Status::Undetermined,
        Status::Invalid,
    ],
    maps: &[
        super::MapMetric {
            column: "peak_y",
            caveat: None,
            shares: &[],
            empty: None,
            hatched: &[Status::Diverged],
            title_speed: super::TitleSpeed::AtSpeed,
            // The verdict's boundary, as on the growth rate's map: round levels of the
            // peak fall where a few limit cycles stand out (the quickstart's five
            // crowded round two cells of 25 mm and said nothing of the rest).
            boundary: Some(VERDICT_BOUNDARY),
            colormap: crate::render::Colormap::Viridis,
            beyond: None,
        },
        super::MapMetric {
            column: "growth_rate",
            caveat: None,
            shares: &[],
            // A judged run without a rate is one that decayed below f32's normal range
            // (`verdict::RESOLVED_AMPLITUDE`); its status, decaying, would not say why.
            empty: Some("decayed below f32's normal range"),
            // A limit cycle's amplitude is bounded: its last two windows' ratio is the
            // beating of a steady or irregular hunt (-1.4 to +1.3 1/s over
            // `dcw-conicity-vs-clutch`'s 929), which painted as a rate read as strong
            // decay or growth.
            hatched: &[Status::Diverged, Status::LimitCycle],
            title_speed: super::TitleSpeed::AtSpeed,
            boundary: Some(VERDICT_BOUNDARY),
            colormap: crate::render::Colormap::Diverging,
            beyond: None,
        },
    ],
    at_speed: &[],
    compute: super::Compute::OneRun(one_run),
    length: |_| super::LengthRule::Windows,
    settings,
    describe: super::describe_fixed_speed,
};

/// [`super::Compute::OneRun`]: the verdict of the run ([`verdict::judge`] with the
/// scenario's growth tolerance) and [`cells`].
fn one_run(
    sc: &Scenario,
    run: &Run,
    r: &VariantResult,
    cfg: Config,
    p: &Params,
) -> crate::results::VariantCells {
    let dt = p.get(P::TimeStep);
    let j = verdict::judge_variant(r, run, p, sc.growth_tolerance);
    (cells(r, &j, run, cfg, dt, p), Vec::new())
}

/// The metric cells of one variant, in [`COLUMNS`] order, from its result of `run`
/// (`n_ws` wheelsets, time step `dt`), its verdict `j` and its parameters `p` (the
/// columns that are properties of the parameters).
pub fn cells(
    r: &VariantResult,
    j: &Judgement,
    run: &Run,
    cfg: Config,
    dt: f64,
    p: &Params,
) -> Vec<Cell> {
    let mut row = Row::new(COLUMNS);
    let n_ws = cfg.n_ws();
    row.set("status", Cell::Text(j.status.name()))
        .set("reason", j.reason.map_or(Cell::Empty, Cell::Text))
        .set(
            "unstable",
            j.status.unstable().map_or(Cell::Empty, Cell::Bool),
        )
        .set(
            "equivalent_conicity",
            Cell::opt(crate::physics::vehicle::equivalent_conicity(p)),
        );
    if r.diverged {
        row.set("diverged_at", Cell::Num(r.diverged_step as f64 * dt));
        return row.cells();
    }
    let a = |k: usize| r.accum[k] as f64;
    let over = |base: usize| (0..n_ws).map(|i| a(base + i)).fold(0.0, f64::max);
    let n_window = a(flat::N_WINDOW);
    let rms = (n_window > 0.0).then(|| {
        (0..n_ws)
            .map(|i| (a(flat::SUMSQ_Y + i) / n_window).sqrt())
            .fold(0.0, f64::max)
    });
    let energy: f64 = (0..n_ws)
        .map(|i| a(flat::ENERGY_L + i) + a(flat::ENERGY_R + i))
        .sum();
    let seconds = run.steps as f64 * dt;
    row.set("growth_rate", Cell::opt(j.growth_rate))
        .set("rate_spread", Cell::opt(j.rate_spread))
        .set("amplitude", Cell::opt(j.amplitude))
        .set("frequency", Cell::opt(j.frequency))
        .set("peak_y", Cell::Num(over(flat::PEAK_Y)))
        .set("rms_y", Cell::opt(rms))
        .set("max_q", Cell::Num(over(flat::MAX_Q)))
        .set("max_qp", Cell::Num(over(flat::MAX_QP)))
        .set(
            "frictional_power",
            Cell::opt((seconds > 0.0).then(|| energy / seconds)),
        )
        .set("max_dw", Cell::Num(over(flat::MAX_DW)))
        .set("t_cross", Cell::Num(a(flat::T_CROSS)))
        .set("max_unloading", Cell::Num(over(flat::MAX_UNLOAD)));
    super::set_control(&mut row, r, cfg, run.steps);
    row.cells()
}

/// The `scenario` object of `manifest.json`: the kind and its settings as resolved (`length`: how the run length was set).
pub fn settings(plan: &crate::plan::RunPlan, length: serde_json::Value) -> serde_json::Value {
    let sc = &plan.sweep.scenario;
    let mut m = super::fixed_speed_settings(plan, length);
    m.extend(
        serde_json::json!({
            "disturbance_m": sc.disturbance,
            "threshold_m": sc.threshold,
            "growth_tolerance_per_s": sc.growth_tolerance,
            "metrics_window_start_step": plan.run.window_start,
            "verdict_windows": crate::verdict::WINDOWS,
            "verdict_window_steps": plan.run.verdict_len,
            "verdict_start_step": plan.run.verdict_start,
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
    use crate::params::P;
    use crate::physics::accumulators::N_ACCUM;
    use crate::verdict::Status;

    /// A two-wheelset result with known accumulators: every cell by hand.
    #[test]
    fn cells_from_known_accumulators() {
        let mut accum = [0.0f32; N_ACCUM];
        accum[flat::PEAK_Y] = 0.002;
        accum[flat::PEAK_Y + 1] = 0.003;
        accum[flat::PEAK_Y + 2] = 9.0; // a wheelset slot the vehicle does not have
        accum[flat::SUMSQ_Y] = 4e-6 * 100.0;
        accum[flat::SUMSQ_Y + 1] = 1e-6 * 100.0;
        accum[flat::N_WINDOW] = 100.0;
        accum[flat::MAX_Q] = 1000.0;
        accum[flat::MAX_Q + 1] = 3000.0;
        accum[flat::MAX_QP] = 0.25;
        accum[flat::MAX_UNLOAD + 1] = 0.375;
        accum[flat::ENERGY_L] = 10.0;
        accum[flat::ENERGY_R] = 20.0;
        accum[flat::ENERGY_L + 1] = 30.0;
        accum[flat::ENERGY_R + 1] = 40.0;
        accum[flat::MAX_DW + 1] = 0.5;
        accum[flat::T_CROSS] = 1.5;
        accum[flat::MAX_CONTROL] = 800.0;
        accum[flat::MAX_CONTROL + 1] = 1200.0;
        accum[flat::MAX_CONTROL + 2] = 9e9; // a slot the vehicle does not have
        accum[flat::SUMSQ_CONTROL] = 4000.0 * 300.0f32.powi(2);
        accum[flat::SUMSQ_CONTROL + 1] = 4000.0 * 500.0f32.powi(2);
        let r = VariantResult {
            state: [0.0; crate::physics::vehicle::N_STATE],
            modes: [0.0; 4],
            accum,
            diverged: false,
            diverged_step: 0,
        };
        let run = Run::new(4000, 0.003, 0.005);
        let j = Judgement {
            status: Status::Decaying,
            growth_rate: Some(-0.5),
            amplitude: Some(1e-3),
            frequency: None,
            rate_spread: Some(0.25),
            reason: None,
        };
        let mut cfg = crate::physics::vehicle::config_of(&Params::default());
        assert_eq!(cfg.n_ws(), 2);
        let c = cells(&r, &j, &run, cfg, 5e-4, &Params::default());
        let f = |x: f32| Cell::Num(x as f64);
        assert_eq!(c[0], Cell::Text("decaying"));
        assert_eq!(c[1], Cell::Empty);
        assert_eq!(c[2], Cell::Bool(false));
        assert_eq!(c[3], Cell::Num(-0.5));
        assert_eq!(c[4], Cell::Num(1e-3));
        assert_eq!(c[5], Cell::Empty);
        assert_eq!(c[6], Cell::Empty, "not diverged");
        assert_eq!(c[7], f(0.003), "peak over the two wheelsets only");
        let rms = ((4e-6f32 * 100.0) as f64 / 100.0).sqrt();
        assert_eq!(c[8], Cell::Num(rms));
        assert_eq!(c[9], f(3000.0));
        assert_eq!(c[10], f(0.25));
        assert_eq!(
            c[11],
            Cell::Num(100.0 / (4000.0 * 5e-4)),
            "energy over the run time"
        );
        assert_eq!(c[12], f(0.5));
        assert_eq!(c[13], f(1.5));
        assert_eq!(c[14], f(0.375), "max_unloading over the wheelsets");
        assert_eq!(
            c[15],
            Cell::Num(Params::default().get(P::Conicity)),
            "the cone's λ"
        );
        assert_eq!((c[16], c[17]), (Cell::Empty, Cell::Empty), "no control");
        // With control: the largest |u| and the largest RMS over the two wheelsets,
        // over the run's 4000 steps.
        cfg.terms.control = true;
        let c = cells(&r, &j, &run, cfg, 5e-4, &Params::default());
        assert_eq!(c[16], f(1200.0));
        let rms = ((4000.0 * 500.0f32.powi(2)) as f64 / 4000.0).sqrt();
        assert_eq!(c[17], Cell::Num(rms));
        assert!((rms - 500.0).abs() < 1e-9);
        assert_eq!(c[18], Cell::Num(0.25), "rate_spread");
        assert_eq!(c.len(), 19);
        let mut d = r;
        d.diverged = true;
        d.diverged_step = 1234;
        let c = cells(
            &d,
            &Judgement::bare(Status::Diverged),
            &run,
            cfg,
            5e-4,
            &Params::default(),
        );
        let col = |n: &str| COLUMNS.iter().position(|c| c.name == n).unwrap();
        assert_eq!(c[col("diverged_at")], Cell::Num(1234.0 * 5e-4));
        assert_eq!(c[col("unstable")], Cell::Bool(true));
        let filled: Vec<usize> = (0..c.len()).filter(|&k| c[k] != Cell::Empty).collect();
        assert_eq!(
            filled,
            [
                col("status"),
                col("unstable"),
                col("diverged_at"),
                col("equivalent_conicity")
            ],
            "a diverged variant: status, unstable, diverged_at (and the parameters' λ)"
        );
    }
}
