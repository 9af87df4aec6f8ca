//! `linear_stability`: the eigenvalues of the linear model of every variant, on the
//! CPU in `f64` (rayon over the variants): its growth rate and least damped mode at the
//! sweep's speed, and its linear critical speed V_A with the hunting frequency there.
//!
//! The linear model is [`crate::stability`]'s: the Jacobian of the very right-hand side
//! the engine integrates, about the centred equilibrium on tangent, smooth track with
//! the linear Kalker law (Cho & Kwak 2012 §3, Wu et al. 2014 §3 compute their critical
//! speeds the same way, from the eigenvalues); V_A comes from
//! [`crate::stability::critical_speed_scan`] (a coarse scan refined to 1 mm/s), which
//! answers what `railsweep linear`'s finer scan answers (the tests hold them to 2 mm/s
//! of each other).

use super::Row;
use crate::params::{Params, P};
use crate::results::{Cell, Column, Over};
use crate::stability::{self, LinearError, SearchStatus};
use crate::sweep::LinearSearch;
use crate::verdict::Status;

/// The metric columns of `linear_stability`.
pub const COLUMNS: &[Column] = &[
    Column {
        name: "status",
        label: "linear verdict",
        unit: "-",
        meaning: "stable | unstable | linear_failed | invalid: whether some eigenvalue of the linear model at the variant's speed has a real part above the neutral tolerance 1e-9 x max(1, spectral radius) (unstable), none has (stable), or the eigenvalue problem had no answer",
        over: Over::LinearModel,
    },
    Column {
        name: "reason",
        label: "reason code",
        unit: "-",
        meaning: "why a variant is invalid or linear_failed (a code); empty otherwise",
        over: Over::Nothing,
    },
    Column {
        name: "unstable",
        label: "linearly unstable",
        unit: "bool",
        meaning: "status is unstable; empty when linear_failed or invalid",
        over: Over::LinearModel,
    },
    Column {
        name: "growth_rate",
        label: "largest Re λ",
        unit: "1/s",
        meaning: "largest real part of the linear model's eigenvalues at the speed (the growth rate of its least stable motion; about +-1e-12 for a structurally neutral mode); empty when linear_failed",
        over: Over::LinearModel,
    },
    Column {
        name: "damping_ratio",
        label: "damping ratio of the least damped mode",
        unit: "1",
        meaning: "least damping ratio -Re(lambda)/|lambda| at the speed over the eigenvalues with |lambda| above the neutral tolerance (a real eigenvalue counts -1 or +1; negative: growing); empty when linear_failed or when every eigenvalue is neutral",
        over: Over::LinearModel,
    },
    Column {
        name: "damping_frequency",
        label: "frequency of the least damped mode",
        unit: "Hz",
        meaning: "damped frequency |Im(lambda)|/(2 pi) of the least damped mode at the speed (0 for a real eigenvalue); empty with damping_ratio",
        over: Over::LinearModel,
    },
    Column {
        name: "damping_mode",
        label: "least damped mode",
        unit: "-",
        meaning: "what the least damped mode moves most, from its eigenvector (bogie_hunting, wheelset_hunting, car_body_hunting, clutch_oscillation, spin_oscillation, divergence, spin_mode); empty with damping_ratio",
        over: Over::LinearModel,
    },
    Column {
        name: "critical_speed",
        label: "linear critical speed V_{A}",
        unit: "m/s",
        meaning: "linear critical speed V_A: the lowest speed of scenario.search_from..search_to where a stable band of the linear model ends in an instability, to 1 mm/s (coarse scan every scenario.scan_step refined by regula falsi); empty unless search is found",
        over: Over::LinearModel,
    },
    Column {
        name: "hunting_frequency",
        label: "hunting frequency at V_{A}",
        unit: "Hz",
        meaning: "frequency |Im(lambda)|/(2 pi) of the mode that turns unstable at V_A, just above it (0 for a divergence); empty with critical_speed",
        over: Over::LinearModel,
    },
    Column {
        name: "critical_mode",
        label: "mode unstable above V_{A}",
        unit: "-",
        meaning: "what the mode that turns unstable at V_A moves most (as damping_mode); empty with critical_speed",
        over: Over::LinearModel,
    },
    Column {
        name: "search",
        label: "outcome of the V_{A} search",
        unit: "-",
        meaning: "how the V_A search ended: found | stable_to_limit (stable from some speed to search_to) | unstable_at_lowest_speed (unstable at every speed scanned) | linear_failed (an eigenvalue problem of the search had no answer); empty when invalid",
        over: Over::LinearModel,
    },
    Column {
        name: "eigen_solves",
        label: "eigenvalue problems solved",
        unit: "1",
        meaning: "eigenvalue problems solved for the variant (at the speed and in the V_A search): the solver statistic of the scan; empty when invalid",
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
        Status::Stable,
        Status::Unstable,
        Status::LinearFailed,
        Status::Invalid,
    ],
    maps: &[
        super::MapMetric {
            column: "critical_speed",
            caveat: None,
            shares: &[],
            empty: None,
            hatched: &[Status::LinearFailed],
            title_speed: super::TitleSpeed::SearchRange,
            boundary: None,
            colormap: crate::render::Colormap::Viridis,
            beyond: Some(super::SEARCH_BEYOND),
        },
        super::MapMetric {
            column: "damping_ratio",
            caveat: None,
            shares: &[],
            empty: None,
            hatched: &[Status::LinearFailed],
            title_speed: super::TitleSpeed::AtSpeed,
            boundary: Some(super::Boundary::Level {
                value: 0.0,
                unstable: crate::render::contour::Side::Below,
            }),
            colormap: crate::render::Colormap::DivergingRedLow,
            beyond: None,
        },
    ],
    at_speed: &[
        "unstable",
        "growth_rate",
        "damping_ratio",
        "damping_frequency",
        "damping_mode",
    ],
    compute: super::Compute::Parameters(|p, sc| cells(p, sc.search)),
    length: |_| super::LengthRule::None,
    settings,
    describe: |_| ", linear_stability".into(),
};

/// The reason code of an eigenvalue problem without an answer.
fn failure_code(e: &crate::eigen::EigenError) -> &'static str {
    match e {
        crate::eigen::EigenError::NonFinite { .. } => "jacobian_not_finite",
        crate::eigen::EigenError::NoConvergence { .. } => "eigenvalues_did_not_converge",
    }
}

/// The metric cells of the variant `p` (its speed `speed`), in [`COLUMNS`] order, with
/// the V_A search `search`. Parameters that are not a valid variant give an invalid row
/// with `reason` `parameters` (the sweep's checks refuse such variants before a run).
pub fn cells(p: &Params, search: LinearSearch) -> Vec<Cell> {
    let mut c = Row::new(COLUMNS);
    c.set(
        "equivalent_conicity",
        Cell::opt(crate::physics::vehicle::equivalent_conicity(p)),
    );
    let speed = p.get(P::Speed);
    let onset = match stability::critical_speed_scan(p, search) {
        Ok(o) => o,
        Err(_) => return super::invalid_cells(super::ScenarioKind::LinearStability, "parameters"),
    };
    let mut solves = onset.evaluations;
    match stability::at_speed(p, speed) {
        Ok(at) => {
            solves += 1;
            let status = if at.unstable {
                Status::Unstable
            } else {
                Status::Stable
            };
            c.set("status", Cell::Text(status.name()))
                .set("unstable", Cell::Bool(at.unstable))
                .set("growth_rate", Cell::Num(at.growth_rate));
            if let Some(m) = at.least_damped {
                c.set("damping_ratio", Cell::Num(m.damping_ratio))
                    .set("damping_frequency", Cell::Num(m.frequency_hz))
                    .set("damping_mode", Cell::Text(m.kind.name()));
            }
        }
        Err(LinearError::Param(_)) => {
            return super::invalid_cells(super::ScenarioKind::LinearStability, "parameters")
        }
        Err(LinearError::Eigen { source, .. }) => {
            solves += 1;
            c.set("status", Cell::Text(Status::LinearFailed.name()))
                .set("reason", Cell::Text(failure_code(&source)));
        }
    }
    if onset.status == SearchStatus::Found {
        c.set("critical_speed", Cell::opt(onset.speed_m_s))
            .set("hunting_frequency", Cell::opt(onset.frequency_hz))
            .set(
                "critical_mode",
                onset.mode.map_or(Cell::Empty, |m| Cell::Text(m.name())),
            );
    }
    c.set("search", Cell::Text(onset.status.name()))
        .set("eigen_solves", Cell::Num(solves as f64));
    c.cells()
}

/// The `scenario` object of `manifest.json`: the kind and its settings as resolved (`length`: how the run length was set).
pub fn settings(plan: &crate::plan::RunPlan, _length: serde_json::Value) -> serde_json::Value {
    let sc = &plan.sweep.scenario;
    serde_json::json!({
        "kind": sc.kind.name(),
        "speed_m_s": sc.speed,
        "search_from_m_s": sc.search.from,
        "search_to_m_s": sc.search.to,
        "scan_step_m_s": sc.search.step,
        "speed_tolerance_m_s": crate::stability::SPEED_TOLERANCE,
        "linear_model": "the Jacobian of the equations of motion by central differences (f64) about the centred equilibrium on tangent, smooth track, linear Kalker creep, a DCW clutch stuck when clutch.stick_torque > 0; eigenvalues by nalgebra's Schur QR with an EISPACK-style fallback (docs/scenarios.md)",
        "neutral_tolerance": "1e-9 x max(1, spectral radius) [1/s]",
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The positions `cells` writes are the columns they claim to be.
    #[test]
    fn cell_positions_match_the_column_names() {
        let k = super::super::ScenarioKind::LinearStability;
        for (i, name) in [
            (2, "unstable"),
            (3, "growth_rate"),
            (4, "damping_ratio"),
            (5, "damping_frequency"),
            (6, "damping_mode"),
            (7, "critical_speed"),
            (8, "hunting_frequency"),
            (9, "critical_mode"),
            (10, "search"),
            (11, "eigen_solves"),
            (12, "equivalent_conicity"),
        ] {
            assert_eq!(k.column(name), Some(i));
        }
        assert_eq!(COLUMNS.len(), 13);
    }
}
