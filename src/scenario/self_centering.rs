//! `self_centering`: does a displaced vehicle return to the track centre on tangent
//! track at low speed, how long does it take, and what offset remains (Wu et al. 2014,
//! §3.2 and Fig. 6: at 20 km/h the solid wheelset and the DCW with its limited-slip
//! clutch return to the centre, the IRW and the DCW without the clutch do not).
//!
//! One run per variant on the engine (either back end, bit-identical), every wheelset
//! displaced laterally by `disturbance` at t = 0 (default 5 mm), at `speed` (default
//! 20 km/h), for `duration` (default 30 s). The vehicle has re-centred when, at the end
//! of the run, the largest |y| of its wheelsets is inside the band ±`threshold`
//! (default 0.5 mm); the centring time is the last time it entered that band (the
//! accumulators' `t_cross`, the last change of "above the threshold").

use super::Row;
use crate::engine::VariantResult;
use crate::params::Params;
use crate::physics::accumulators::flat;
use crate::physics::vehicle::{ws, Config, WS_STRIDE};
use crate::results::{Cell, Column, Over};
use crate::verdict::Status;

/// Default speed of the run [m/s]: 20 km/h, as Wu et al. Fig. 6.
pub const DEFAULT_SPEED: f64 = 20.0 / 3.6;
/// Default run length [s].
pub const DEFAULT_DURATION: f64 = 30.0;
/// Default half width of the centre band [m].
pub const DEFAULT_THRESHOLD: f64 = 0.0005;

/// The metric columns of `self_centering`.
pub const COLUMNS: &[Column] = &[
    Column {
        name: "status",
        label: "centring verdict",
        unit: "-",
        meaning: "centred (max |y| of the wheelsets inside +-scenario.threshold at the end of the run) | not_centred | diverged | invalid",
        over: Over::End,
    },
    Column {
        name: "reason",
        label: "reason code",
        unit: "-",
        meaning: "why a variant is invalid (a code); empty otherwise",
        over: Over::Nothing,
    },
    Column {
        name: "centred",
        label: "returned to the centre",
        unit: "bool",
        meaning: "status is centred; empty when diverged or invalid",
        over: Over::End,
    },
    Column {
        name: "centring_time",
        label: "centring time",
        unit: "s",
        meaning: "the last time max |y| entered the band +-threshold (the time to re-centre); empty unless centred",
        over: Over::WholeRun,
    },
    Column {
        name: "residual_offset",
        label: "residual offset |y|",
        unit: "m",
        meaning: "largest |y| of the wheelsets at the end of the run (the offset that remains); empty when diverged",
        over: Over::End,
    },
    Column {
        name: "residual_yaw",
        label: "residual yaw |ψ|",
        unit: "rad",
        meaning: "largest |psi| of the wheelsets at the end of the run; empty when diverged",
        over: Over::End,
    },
    Column {
        name: "max_dw",
        label: "largest |ω_{L} − ω_{R}|",
        unit: "rad/s",
        meaning: "largest |omega_L - omega_R| of any wheelset over the run (0 for solid axles); empty when diverged",
        over: Over::WholeRun,
    },
    Column {
        name: "diverged_at",
        label: "time of divergence",
        unit: "s",
        meaning: "time the variant left solver.max_lateral or became non-finite; empty unless diverged",
        over: Over::Nothing,
    },
    Column {
        name: "equivalent_conicity",
        label: "equivalent conicity as run",
        unit: "1",
        meaning: "the variant's equivalent conicity, as in stability_at_speed: a property of the parameters",
        over: Over::Nothing,
    },
    super::MAX_CONTROL_TORQUE,
    super::RMS_CONTROL_TORQUE,
];

/// The scenario's table row.
pub const SPEC: super::ScenarioSpec = super::ScenarioSpec {
    columns: COLUMNS,
    wheel_columns: &[],
    statuses: &[
        Status::Centred,
        Status::NotCentred,
        Status::Diverged,
        Status::Invalid,
    ],
    maps: &[
        super::MapMetric {
            column: "residual_offset",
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
            column: "centring_time",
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
        (
            cells(r, cfg, p.get(crate::params::P::TimeStep), run.steps, p),
            Vec::new(),
        )
    }),
    length: |_| super::LengthRule::Reference,
    settings,
    describe: super::describe_fixed_speed,
};

/// The metric cells of one variant of configuration `cfg` from its result (time step
/// `dt`, `steps` steps), in [`COLUMNS`] order.
pub fn cells(r: &VariantResult, cfg: Config, dt: f64, steps: u32, p: &Params) -> Vec<Cell> {
    let mut row = Row::new(COLUMNS);
    let n_ws = cfg.n_ws();
    row.set(
        "equivalent_conicity",
        Cell::opt(crate::physics::vehicle::equivalent_conicity(p)),
    );
    if r.diverged {
        row.set("status", Cell::Text(Status::Diverged.name()))
            .set("diverged_at", Cell::Num(r.diverged_step as f64 * dt));
        return row.cells();
    }
    let largest = |k: usize| {
        (0..n_ws)
            .map(|i| (r.state[i * WS_STRIDE + k] as f64).abs())
            .fold(0.0, f64::max)
    };
    let centred = r.accum[flat::ABOVE] == 0.0;
    let t_cross = r.accum[flat::T_CROSS] as f64;
    let status = if centred {
        Status::Centred
    } else {
        Status::NotCentred
    };
    let max_dw = (0..n_ws)
        .map(|i| r.accum[flat::MAX_DW + i] as f64)
        .fold(0.0, f64::max);
    row.set("status", Cell::Text(status.name()))
        .set("centred", Cell::Bool(centred))
        // Started inside the band and never left it: centred from the start.
        .set(
            "centring_time",
            Cell::opt(centred.then_some(t_cross.max(0.0))),
        )
        .set("residual_offset", Cell::Num(largest(ws::Y)))
        .set("residual_yaw", Cell::Num(largest(ws::PSI)))
        .set("max_dw", Cell::Num(max_dw));
    super::set_control(&mut row, r, cfg, steps);
    row.cells()
}

/// The `scenario` object of `manifest.json`: the kind and its settings as resolved (`length`: how the run length was set).
pub fn settings(plan: &crate::plan::RunPlan, length: serde_json::Value) -> serde_json::Value {
    let sc = &plan.sweep.scenario;
    let mut m = super::fixed_speed_settings(plan, length);
    m.extend(
        serde_json::json!({
            "disturbance_m": sc.disturbance,
            "centre_band_m": sc.threshold,
            "metrics_window_start_step": plan.run.window_start,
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
    use crate::scenario::STATUS_COL;

    fn result(y: [f32; 2], above: f32, t_cross: f32) -> VariantResult {
        let mut state = [0.0; crate::physics::vehicle::N_STATE];
        state[ws::Y] = y[0];
        state[WS_STRIDE + ws::Y] = y[1];
        state[WS_STRIDE + ws::PSI] = -2e-4;
        let mut accum = [0.0; N_ACCUM];
        accum[flat::ABOVE] = above;
        accum[flat::T_CROSS] = t_cross;
        accum[flat::MAX_DW + 1] = 0.25;
        VariantResult {
            state,
            modes: [0.0; 4],
            accum,
            diverged: false,
            diverged_step: 0,
        }
    }

    /// A configuration with `n` wheelsets (a bogie's two, or a single wheelset).
    fn cfg(n: usize) -> Config {
        let mut p = crate::params::Params::default();
        p.set_text("vehicle", if n == 1 { "wheelset" } else { "bogie" })
            .unwrap();
        crate::physics::vehicle::config_of(&p)
    }

    /// Every cell by hand from known accumulators and state.
    #[test]
    fn cells_from_a_known_end_state() {
        let p = crate::presets::params("cho-kwak-2012").unwrap();
        let c = cells(&result([1e-4, -3e-4], 0.0, 7.5), cfg(2), 1e-3, 1000, &p);
        assert_eq!(c[STATUS_COL], Cell::Text("centred"));
        assert_eq!(c[2], Cell::Bool(true));
        assert_eq!(c[3], Cell::Num(7.5));
        assert_eq!(c[4], Cell::Num((3e-4f32) as f64));
        assert_eq!(c[5], Cell::Num((2e-4f32) as f64));
        assert_eq!(c[6], Cell::Num(0.25));
        assert_eq!(c[7], Cell::Empty);
        let c = cells(&result([4e-3, 1e-3], 1.0, 0.001), cfg(2), 1e-3, 1000, &p);
        assert_eq!(c[STATUS_COL], Cell::Text("not_centred"));
        assert_eq!((c[2], c[3]), (Cell::Bool(false), Cell::Empty));
        assert_eq!(c[4], Cell::Num((4e-3f32) as f64));
        // Never above the band: centred at 0.
        let c = cells(&result([1e-5, 0.0], 0.0, -1.0), cfg(1), 1e-3, 1000, &p);
        assert_eq!(c[3], Cell::Num(0.0));
        assert_eq!(c.len(), COLUMNS.len());
    }
}
