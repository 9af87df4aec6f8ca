//! `manifest.json`: everything needed to reproduce a run and read its files — the
//! railsweep version and commit, the command line, the sweep file (its text and SHA-256),
//! every resolved parameter of the base variant in SI, the scenario as run, the axes,
//! the back end and adapter, start and end times, how many batches are in the folder
//! and whether the result is complete, the files and their columns with units.
//!
//! What belongs to the process that wrote the result rather than to the result — its
//! PID, command line, back end, start and end times — is kept apart under `"run"`, so
//! that a merged result's manifest equals a single run's once `"run"` is left out.

use super::Progress;
use crate::params::{self, Kind};
use crate::plan::{Length, RunPlan};
use serde_json::{json, Value};
use sha2::{Digest, Sha256};

/// railsweep's version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// The git commit the binary was built from ("unknown" outside a checkout).
pub const COMMIT: &str = env!("RAILSWEEP_GIT_COMMIT");
/// Whether the working tree differed from that commit ("true", "false", "unknown").
pub const DIRTY: &str = env!("RAILSWEEP_GIT_DIRTY");

/// SHA-256 of `bytes` in lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A digest of everything that decides the bytes of a run's files: the railsweep
/// build, the sweep file's text, the steps, the batch size and `--skip-invalid`. A
/// partial result is continued only under the same fingerprint, and `--resume` finds
/// a complete result with it already done.
pub fn fingerprint(plan: &RunPlan) -> String {
    fingerprint_of(plan, plan.request.shard)
}

/// The fingerprint of the whole sweep that `plan` computes a slice of (its own
/// fingerprint when it is not sharded): what `merge` requires every shard to share,
/// and the fingerprint of the merged result.
pub fn sweep_fingerprint(plan: &RunPlan) -> String {
    fingerprint_of(plan, None)
}

fn fingerprint_of(plan: &RunPlan, shard: Option<crate::plan::Shard>) -> String {
    let key = json!({
        "shard": shard,
        "railsweep": VERSION,
        "commit": COMMIT,
        "dirty": DIRTY,
        "sweep_sha256": sha256_hex(plan.sweep.text.as_bytes()),
        "steps": plan.steps,
        "batch": plan.batch,
        "skip_invalid": plan.request.skip_invalid,
        "profile_files": profile_files(),
    });
    sha256_hex(key.to_string().as_bytes())
}

/// The profile files the sweep names (read while it was parsed), with the SHA-256 of
/// their bytes: an edited file changes the fingerprint.
fn profile_files() -> Value {
    use crate::geometry::profile::{registered_file, registered_files};
    (0..registered_files())
        .filter_map(registered_file)
        .map(|f| json!({"path": f.path, "sha256": f.sha256}))
        .collect()
}

/// Now as RFC 3339 UTC, to the second.
pub fn now() -> String {
    humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()
}

fn unit(k: params::P) -> &'static str {
    match k.spec().kind {
        Kind::Real { unit, .. } => unit,
        Kind::Bool => "bool",
        Kind::Choice(_) => "choice",
    }
}

/// The manifest of `plan` in the state `progress`.
pub fn build(plan: &RunPlan, progress: &Progress) -> Value {
    let sweep = &plan.sweep;
    let base = &sweep.base;
    let parameters: serde_json::Map<String, Value> = params::ALL
        .iter()
        .map(|&k| {
            let v = base.get(k);
            let value = match k.spec().kind {
                Kind::Real { .. } => json!(v),
                Kind::Bool => json!(v != 0.0),
                Kind::Choice(_) => json!(params::format_value(k, v)),
            };
            (
                k.key().to_string(),
                json!({"value": value, "unit": unit(k)}),
            )
        })
        .collect();
    let length = match &plan.length {
        Length::Derived {
            index,
            min_duration,
        } => json!({
            "source": "derived",
            "slowest_variant": index,
            "slowest_variant_axes": sweep.describe(*index),
            "min_duration_s": min_duration,
            "rule": format!("{} verdict windows of {} periods of the slowest variant's slowest motion (verdict::reference_period), at least {} s", crate::verdict::WINDOWS, crate::verdict::PERIODS_PER_WINDOW, crate::plan::MIN_DERIVED_DURATION),
        }),
        Length::Scenario => json!({"source": "scenario"}),
        Length::Cli => json!({"source": "--steps"}),
        Length::NotATimeRun => json!({"source": "none: no time run"}),
    };
    let kind = sweep.scenario.kind;
    let status_counts: serde_json::Map<String, Value> = kind
        .statuses()
        .iter()
        .map(|s| {
            (
                s.name().to_string(),
                json!(progress.counts.get(s).copied().unwrap_or(0)),
            )
        })
        .collect();
    let complete = progress.batches_done == plan.batches();
    json!({
        "railsweep": VERSION,
        "commit": COMMIT,
        "commit_dirty": DIRTY,
        "complete": complete && progress.finished.is_some(),
        "batches": plan.batches(),
        "batches_done": progress.batches_done,
        "batch_size": plan.batch,
        "csv_bytes": progress.csv_bytes,
        "wheels_bytes": progress.wheels_bytes,
        "fingerprint": plan.fingerprint(),
        "sweep_fingerprint": sweep_fingerprint(plan),
        "shard": plan.request.shard.map(|sh| {
            let r = sh.range(sweep.len());
            json!({"index": sh.index, "count": sh.count, "variants_from": r.start, "variants_to": r.end})
        }),
        "profile_files": profile_files(),
        "run": {
            "pid": std::process::id(),
            "command_line": plan.request.command_line,
            "sweep_file": plan.request.sweep.display().to_string(),
            "backend": progress.backends.join("; "),
            "started": progress.started,
            "finished": progress.finished,
            "integration_seconds": progress.seconds,
        },
        "name": sweep.name,
        "sweep_file_canonical": plan.sweep_identity.display().to_string(),
        "sweep_sha256": sha256_hex(sweep.text.as_bytes()),
        "sweep_text": sweep.text,
        "preset": sweep.preset,
        "set": sweep.set,
        "parameters": parameters,
        "scenario": scenario(plan, length),
        "axes": sweep.axes.iter().map(|a| if a.continuous {
            json!({
                "key": a.key.key(),
                "unit": unit(a.key),
                "from": params::format_value(a.key, a.values[0]),
                "to": params::format_value(a.key, a.values[1]),
                "scale": a.scale.map(|s| s.name()),
            })
        } else {
            json!({
                "key": a.key.key(),
                "unit": unit(a.key),
                "values": a.values.iter().map(|&v| params::format_value(a.key, v)).collect::<Vec<_>>(),
            })
        }).collect::<Vec<_>>(),
        "sampling": sweep.sampling.map(|s| json!({
            "kind": s.kind.name(),
            "n": s.n,
            "seed": s.seed,
        })),
        "variants": sweep.len(),
        "variants_done": progress.variants_done,
        "status_counts": status_counts,
        "unstable": progress.unstable,
        "skip_invalid": plan.request.skip_invalid,
        "files": files(plan),
        "columns": kind.columns().iter().map(|c| json!({"name": c.name, "unit": c.unit, "meaning": c.meaning})).collect::<Vec<_>>(),
        "wheel_columns": kind.wheel_columns().iter().map(|c| json!({"name": c.name, "unit": c.unit, "meaning": c.meaning, "per": match c.per {
            crate::scenario::Per::Wheel => "wheel",
            crate::scenario::Per::Wheelset => "wheelset",
        }})).collect::<Vec<_>>(),
        "statuses": kind.statuses().iter().map(|s| s.name()).collect::<Vec<_>>(),
    })
}

/// The files of the result (a shard has its rows only: the arrays and the map are the
/// merged grid's).
fn files(plan: &RunPlan) -> Value {
    let kind = plan.sweep.scenario.kind;
    let mut f = serde_json::Map::new();
    f.insert("variants.csv".into(), json!("one row per variant: index, axis values, then the metric columns; an empty cell is a metric that does not exist for the variant (see status)"));
    if !kind.wheel_columns().is_empty() {
        f.insert(super::WHEELS_CSV.into(), json!("one row per variant, as variants.csv: index, axis values, then every wheel's (<column>.ws<k>.left|right) or wheelset's (<column>.ws<k>) value of each per-wheel column, of which variants.csv holds the worst; empty for wheelsets the vehicle does not have"));
        if plan.request.shard.is_none() {
            f.insert("npy/wheels".into(), json!("one array per per-wheel column (npy/wheels/<column>.npy): the grid's dimensions, then wheelset (4) and, per wheel, side (left, right); NaN where empty; npy/axes.json[\"wheels\"] names them"));
        }
    }
    if plan.request.shard.is_none() && !plan.sweep.is_grid() {
        f.insert("npy".into(), json!("one 1-d array per metric column (npy/<column>.npy), element i the variant i; NaN (\"\" for text) where a cell is empty; npy/axis_<dim>.npy the axis values of every point; npy/axes.json names them"));
    } else if plan.request.shard.is_none() {
        f.insert("npy".into(), json!("one array per metric column (npy/<column>.npy) shaped as the grid, axes in file order, the last fastest; NaN (\"\" for text) where a cell is empty; npy/axes.json names the dimensions and gives the axis values"));
        f.insert("map.png".into(), json!(format!("{} across the first two axes (other axes at their first value); hatched cells {}, grey cells have no value", kind.map().title, kind.map().hatched.iter().map(|s| s.name()).collect::<Vec<_>>().join(" or "))));
    }
    Value::Object(f)
}

/// The scenario as run: its kind and its settings as resolved (each scenario's module).
fn scenario(plan: &RunPlan, length: Value) -> Value {
    use crate::scenario::{
        critical_speed, curving, linear_stability, self_centering, stability_at_speed, ScenarioKind,
    };
    match plan.sweep.scenario.kind {
        ScenarioKind::StabilityAtSpeed => stability_at_speed::settings(plan, length),
        ScenarioKind::LinearStability => linear_stability::settings(plan, length),
        ScenarioKind::CriticalSpeed => critical_speed::settings(plan, length),
        ScenarioKind::SelfCentering => self_centering::settings(plan, length),
        ScenarioKind::Curving => curving::settings(plan, length),
    }
}
