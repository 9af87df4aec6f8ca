//! `manifest.json`: everything needed to reproduce a run and read its files — the
//! railsweep version and commit, the command line, the sweep file (its text and SHA-256),
//! every resolved parameter of the base variant in SI, the scenario as run, the axes,
//! the back end and adapter, start and end times, how many batches are in the folder
//! and whether the result is complete, the files and their columns with units.
//!
//! What belongs to the process that wrote the result rather than to the result — its
//! PID, command line, back end, start and end times — is kept apart under `"run"`, so
//! that a merged result's manifest equals a single run's once `"run"` is left out.
//!
//! The manifest is the typed [`Manifest`]; [`build`] makes it, [`Manifest::read`] reads
//! it back. Its keys are written in this order: what built the result and which sweep it
//! is (`railsweep`, `commit`, `commit_dirty`, `fingerprint`, `sweep_fingerprint`,
//! `name`, `sweep_file_canonical`, `sweep_sha256`, `sweep_text`, `profile_files`,
//! `shard`), then the progress (`complete`, `batches`, `batches_done`, `batch_size`,
//! `csv_bytes`, `wheels_bytes`, `variants`, `variants_done`, `status_counts`,
//! `unstable`), then what was computed (`preset`, `set`, `skip_invalid`, `parameters`,
//! `scenario`, `axes`, `sampling`), then how to read the files (`files`, `columns`,
//! `wheel_columns`, `statuses`), and `run` last. (Before the typed manifest, railsweep
//! wrote the same keys and values sorted alphabetically; readers look keys up by name.)
//! Fields with no value are written as `null`, never left out.
//!
//! The `scenario` object differs by scenario kind (each scenario module's `settings`)
//! and stays untyped JSON.

use super::Progress;
use crate::params::{self, Kind};
use crate::plan::{Length, RunPlan};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// railsweep's version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// The git commit the binary was built from ("unknown" outside a checkout).
pub const COMMIT: &str = env!("RAILSWEEP_GIT_COMMIT");
/// Whether the working tree differed from that commit ("true", "false", "unknown").
pub const DIRTY: &str = env!("RAILSWEEP_GIT_DIRTY");

/// The file name of the manifest in a result folder.
pub const FILE: &str = "manifest.json";

/// A result's `manifest.json`.
///
/// Deserialising accepts the manifests of every railsweep since the one that wrote
/// `complete` and `fingerprint` (results of yet older versions are recognised by
/// [`super::folder`] from the untyped JSON): the fields added later are
/// `#[serde(default)]` and say so. Keys it does not know are ignored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    // ------------------------------------------------ the build and the sweep
    /// railsweep's version that wrote the result ([`VERSION`]).
    pub railsweep: String,
    /// The git commit it was built from ([`COMMIT`]; "unknown" outside a checkout).
    pub commit: String,
    /// Whether its working tree differed from that commit: "true", "false" or
    /// "unknown" (text, as [`DIRTY`]).
    pub commit_dirty: String,
    /// The run's fingerprint ([`fingerprint`]): SHA-256 (hex) of everything that
    /// decides the bytes of its files; a shard's is its own.
    pub fingerprint: String,
    /// The whole sweep's fingerprint ([`sweep_fingerprint`]; equal to `fingerprint`
    /// unless sharded): what `merge` requires every shard to share. Empty in manifests
    /// from before sharding.
    #[serde(default)]
    pub sweep_fingerprint: String,
    /// The sweep's name (`results/NAME`).
    pub name: String,
    /// The sweep file, canonical path (symbolic links resolved): what identifies the
    /// sweep of a result folder, and where `merge` and `simulate --from` read it back.
    pub sweep_file_canonical: String,
    /// SHA-256 (lower-case hex) of the sweep file's text.
    pub sweep_sha256: String,
    /// The sweep file's text, as read.
    pub sweep_text: String,
    /// The profile files the sweep names, with the SHA-256 of their bytes (empty in
    /// manifests from before profile files).
    #[serde(default)]
    pub profile_files: Vec<ProfileFile>,
    /// The slice of the sweep this result holds (`run --shard K/N`); `null` for the
    /// whole sweep.
    pub shard: Option<ShardInfo>,

    // ------------------------------------------------ progress
    /// Whether every batch is in the folder and the run finished (arrays, map and
    /// final manifest written).
    pub complete: bool,
    /// Batches of the run (of the shard, when sharded).
    pub batches: u64,
    /// Batches in `variants.csv` (the checkpoint after each).
    pub batches_done: u64,
    /// Variants per batch.
    pub batch_size: u64,
    /// Length of `variants.csv` after `batches_done` batches [bytes].
    pub csv_bytes: u64,
    /// Length of `wheels.csv` after them [bytes] (0 without per-wheel columns, and in
    /// manifests from before per-wheel columns).
    #[serde(default)]
    pub wheels_bytes: u64,
    /// Variants of the whole sweep (grid points or sampled points), shard or not.
    pub variants: u64,
    /// Variants in `variants.csv`.
    pub variants_done: u64,
    /// Variants per status among them, by status name (every status of the scenario,
    /// 0 included).
    pub status_counts: BTreeMap<String, u64>,
    /// Unstable variants among them.
    pub unstable: u64,

    // ------------------------------------------------ what was computed
    /// The preset the sweep starts from.
    pub preset: String,
    /// The sweep's `[set]` entries as written, in file order: (key, value text).
    pub set: Vec<(String, String)>,
    /// `--skip-invalid`: invalid variants got a row (status `invalid`) instead of
    /// stopping the run.
    pub skip_invalid: bool,
    /// Every parameter of the base variant (the preset with `[set]` applied), by key,
    /// resolved, in SI units.
    pub parameters: BTreeMap<String, Parameter>,
    /// The scenario as run: `kind` and its settings as resolved (keys differ by kind:
    /// each scenario module's `settings`), with `length`, how the run length was chosen.
    pub scenario: Value,
    /// The swept parameters, in file order (the last one varies fastest).
    pub axes: Vec<Axis>,
    /// `[sampling]`: how the variants were drawn over the axes; `null` for a grid (and
    /// in manifests from before sampled sweeps).
    pub sampling: Option<SamplingInfo>,

    // ------------------------------------------------ the files
    /// The files and folders of the result, by name (relative to the result folder),
    /// with what they hold; `manifest.json` itself is not listed.
    pub files: BTreeMap<String, String>,
    /// The metric columns of `variants.csv` (after the index and the axis values), in
    /// file order.
    pub columns: Vec<ColumnInfo>,
    /// The per-wheel columns of `wheels.csv`, in file order (empty for a scenario
    /// without, and in manifests from before per-wheel columns).
    #[serde(default)]
    pub wheel_columns: Vec<WheelColumnInfo>,
    /// The status names the scenario gives (the `status` column's values).
    pub statuses: Vec<String>,

    // ------------------------------------------------ the writing process
    /// The process that wrote the result (all of it differs between runs of the same
    /// sweep; left out when results are compared). Defaults in manifests from before
    /// it was kept apart (then these keys were top-level).
    #[serde(default)]
    pub run: RunInfo,
}

/// The process that wrote a result (`"run"` in the manifest).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunInfo {
    /// Its process ID.
    pub pid: u32,
    /// Its command line, argument by argument.
    pub command_line: Vec<String>,
    /// The sweep file as named on its command line (not canonical: see
    /// [`Manifest::sweep_file_canonical`]).
    pub sweep_file: String,
    /// The back ends that computed the rows, joined by `"; "` (several when resumed
    /// elsewhere or merged from shards run on different back ends).
    pub backend: String,
    /// When the run (its first part, when resumed; the earliest shard, when merged)
    /// started: RFC 3339 UTC, to the second.
    pub started: String,
    /// When it finished, RFC 3339 UTC; `null` while the result is not complete.
    pub finished: Option<String>,
    /// Integration wall time over all parts (and shards) [s].
    pub integration_seconds: f64,
}

/// One profile file the sweep names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileFile {
    /// The path as resolved (as the sweep file names it, relative to its folder).
    pub path: String,
    /// SHA-256 (lower-case hex) of its bytes when the run read it.
    pub sha256: String,
}

/// The slice of the sweep a shard holds (`"shard"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardInfo {
    /// K of `--shard K/N`, from 0.
    pub index: u64,
    /// N of `--shard K/N`.
    pub count: u64,
    /// First variant index of the shard.
    pub variants_from: u64,
    /// One past its last variant index.
    pub variants_to: u64,
}

/// One resolved parameter of the base variant (`"parameters"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// Its value: a number in `unit`, a boolean, or a choice's name.
    pub value: ParamValue,
    /// Its SI unit (`1` dimensionless), or `bool` / `choice` for those kinds.
    pub unit: String,
}

/// A parameter's value, as JSON writes it (untagged: a number, `true`/`false`, or text).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// A real parameter, in its unit (written as `null` if not finite).
    Number(f64),
    /// A boolean parameter.
    Bool(bool),
    /// A choice parameter: the chosen name.
    Text(String),
    /// `null`: how a real parameter that is not finite is written (none is, today).
    Null,
}

/// A swept parameter (`"axes"`), untagged: a continuous range or listed values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Axis {
    /// A range the variants are drawn from (`[sampling]`).
    Continuous(ContinuousAxis),
    /// Values, one per grid step.
    Listed(ListedAxis),
}

impl Axis {
    /// The parameter's key.
    pub fn key(&self) -> &str {
        match self {
            Axis::Continuous(a) => &a.key,
            Axis::Listed(a) => &a.key,
        }
    }

    /// Its unit (as [`Parameter::unit`]).
    pub fn unit(&self) -> &str {
        match self {
            Axis::Continuous(a) => &a.unit,
            Axis::Listed(a) => &a.unit,
        }
    }
}

/// A range a sampled sweep draws the parameter from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContinuousAxis {
    /// The parameter's key.
    pub key: String,
    /// Its unit (as [`Parameter::unit`]).
    pub unit: String,
    /// The range's lower end, as text in `unit`.
    pub from: String,
    /// Its upper end, as text in `unit`.
    pub to: String,
    /// How points are spread over it (`linear`, `log`); `null` where the sweep file
    /// gives no scale.
    pub scale: Option<String>,
}

/// The grid values of a swept parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ListedAxis {
    /// The parameter's key.
    pub key: String,
    /// Its unit (as [`Parameter::unit`]).
    pub unit: String,
    /// The values, in grid order, as text in `unit` (choices and booleans by name).
    pub values: Vec<String>,
}

/// How a sampled sweep drew its variants (`"sampling"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SamplingInfo {
    /// The sampling kind's name (`sobol`, `random`).
    pub kind: String,
    /// Number of points (variants).
    pub n: u64,
    /// Seed (0: the plain Sobol sequence).
    pub seed: u64,
}

/// One metric column of `variants.csv` (`"columns"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ColumnInfo {
    /// Header name (the `.npy` file's).
    pub name: String,
    /// Unit (`1` dimensionless, `-` text).
    pub unit: String,
    /// What it is, and when it is empty.
    pub meaning: String,
}

/// One per-wheel column of `wheels.csv` (`"wheel_columns"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WheelColumnInfo {
    /// Name (the `.npy` file's; the header's before the slot).
    pub name: String,
    /// Unit.
    pub unit: String,
    /// What it is, and when it is empty.
    pub meaning: String,
    /// Whether it has a value per wheel or per wheelset.
    pub per: Per,
}

/// Per wheel or per wheelset (`"wheel"`, `"wheelset"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Per {
    /// One value per wheel: `<column>.ws<k>.left|right`.
    Wheel,
    /// One value per wheelset: `<column>.ws<k>`.
    Wheelset,
}

/// Why a result folder's manifest could not be read ([`Manifest::read`]).
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be read (missing, not a file, no permission).
    #[error("{}: {error}", path.display())]
    Io {
        /// The manifest's path.
        path: PathBuf,
        /// What the OS said.
        #[source]
        error: std::io::Error,
    },
    /// It is not JSON, or not a manifest railsweep writes (a key missing or of another
    /// type).
    #[error("{}: unreadable manifest: {error}", path.display())]
    Parse {
        /// The manifest's path.
        path: PathBuf,
        /// What serde_json said (with line and column).
        #[source]
        error: serde_json::Error,
    },
}

impl Manifest {
    /// Reads `dir/manifest.json`.
    pub fn read(dir: &Path) -> Result<Manifest, ReadError> {
        let path = dir.join(FILE);
        let text = std::fs::read_to_string(&path).map_err(|error| ReadError::Io {
            path: path.clone(),
            error,
        })?;
        Manifest::parse(&text).map_err(|error| ReadError::Parse { path, error })
    }

    /// Parses a manifest's text.
    pub fn parse(text: &str) -> Result<Manifest, serde_json::Error> {
        serde_json::from_str(text)
    }

    /// The manifest from already parsed JSON.
    pub fn from_value(value: Value) -> Result<Manifest, serde_json::Error> {
        serde_json::from_value(value)
    }
}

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
    // Hashed as compact JSON with the keys sorted (serde_json's map): do not change the
    // keys or their values, or every fingerprint changes.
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
fn profile_files() -> Vec<ProfileFile> {
    use crate::geometry::profile::{registered_file, registered_files};
    (0..registered_files())
        .filter_map(registered_file)
        .map(|f| ProfileFile {
            path: f.path.clone(),
            sha256: f.sha256.clone(),
        })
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
pub fn build(plan: &RunPlan, progress: &Progress) -> Manifest {
    let sweep = &plan.sweep;
    let base = &sweep.base;
    let parameters = params::ALL
        .iter()
        .map(|&k| {
            let v = base.get(k);
            let value = match k.spec().kind {
                Kind::Real { .. } => ParamValue::Number(v),
                Kind::Bool => ParamValue::Bool(v != 0.0),
                Kind::Choice(_) => ParamValue::Text(params::format_value(k, v)),
            };
            let unit = unit(k).to_string();
            (k.key().to_string(), Parameter { value, unit })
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
    let status_counts = kind
        .statuses()
        .iter()
        .map(|s| {
            let n = progress.counts.get(s).copied().unwrap_or(0);
            (s.name().to_string(), n)
        })
        .collect();
    let complete = progress.batches_done == plan.batches();
    let axes = sweep
        .axes
        .iter()
        .map(|a| {
            let (key, unit) = (a.key.key().to_string(), unit(a.key).to_string());
            if a.continuous {
                Axis::Continuous(ContinuousAxis {
                    key,
                    unit,
                    from: params::format_value(a.key, a.values[0]),
                    to: params::format_value(a.key, a.values[1]),
                    scale: a.scale.map(|s| s.name().to_string()),
                })
            } else {
                Axis::Listed(ListedAxis {
                    key,
                    unit,
                    values: a
                        .values
                        .iter()
                        .map(|&v| params::format_value(a.key, v))
                        .collect(),
                })
            }
        })
        .collect();
    Manifest {
        railsweep: VERSION.into(),
        commit: COMMIT.into(),
        commit_dirty: DIRTY.into(),
        fingerprint: plan.fingerprint(),
        sweep_fingerprint: sweep_fingerprint(plan),
        name: sweep.name.clone(),
        sweep_file_canonical: plan.sweep_identity.display().to_string(),
        sweep_sha256: sha256_hex(sweep.text.as_bytes()),
        sweep_text: sweep.text.clone(),
        profile_files: profile_files(),
        shard: plan.request.shard.map(|sh| {
            let r = sh.range(sweep.len());
            ShardInfo {
                index: sh.index,
                count: sh.count,
                variants_from: r.start,
                variants_to: r.end,
            }
        }),
        complete: complete && progress.finished.is_some(),
        batches: plan.batches(),
        batches_done: progress.batches_done,
        batch_size: plan.batch as u64,
        csv_bytes: progress.csv_bytes,
        wheels_bytes: progress.wheels_bytes,
        variants: sweep.len(),
        variants_done: progress.variants_done,
        status_counts,
        unstable: progress.unstable,
        preset: sweep.preset.clone(),
        set: sweep.set.clone(),
        skip_invalid: plan.request.skip_invalid,
        parameters,
        scenario: scenario(plan, length),
        axes,
        sampling: sweep.sampling.map(|s| SamplingInfo {
            kind: s.kind.name().into(),
            n: s.n,
            seed: s.seed,
        }),
        files: files(plan),
        columns: kind
            .columns()
            .iter()
            .map(|c| ColumnInfo {
                name: c.name.into(),
                unit: c.unit.into(),
                meaning: c.meaning.into(),
            })
            .collect(),
        wheel_columns: kind
            .wheel_columns()
            .iter()
            .map(|c| WheelColumnInfo {
                name: c.name.into(),
                unit: c.unit.into(),
                meaning: c.meaning.into(),
                per: match c.per {
                    crate::scenario::Per::Wheel => Per::Wheel,
                    crate::scenario::Per::Wheelset => Per::Wheelset,
                },
            })
            .collect(),
        statuses: kind.statuses().iter().map(|s| s.name().into()).collect(),
        run: RunInfo {
            pid: std::process::id(),
            command_line: plan.request.command_line.clone(),
            sweep_file: plan.request.sweep.display().to_string(),
            backend: progress.backends.join("; "),
            started: progress.started.clone(),
            finished: progress.finished.clone(),
            integration_seconds: progress.seconds,
        },
    }
}

/// The files of the result (a shard has its rows only: the arrays and the map are the
/// merged grid's).
fn files(plan: &RunPlan) -> BTreeMap<String, String> {
    let kind = plan.sweep.scenario.kind;
    let mut f = BTreeMap::new();
    f.insert("variants.csv".into(), "one row per variant: index, axis values, then the metric columns; an empty cell is a metric that does not exist for the variant (see status)".into());
    if !kind.wheel_columns().is_empty() {
        f.insert(super::WHEELS_CSV.into(), "one row per variant, as variants.csv: index, axis values, then every wheel's (<column>.ws<k>.left|right) or wheelset's (<column>.ws<k>) value of each per-wheel column, of which variants.csv holds the worst; empty for wheelsets the vehicle does not have".into());
        if plan.request.shard.is_none() {
            f.insert("npy/wheels".into(), "one array per per-wheel column (npy/wheels/<column>.npy): the grid's dimensions, then wheelset (4) and, per wheel, side (left, right); NaN where empty; npy/axes.json[\"wheels\"] names them".into());
        }
    }
    if plan.request.shard.is_none() && !crate::map::maps_of(&plan.sweep).is_empty() {
        f.insert("maps".into(), "the maps (maps/NN-<metric>-<x>[-<y>].png): the sweep's [[map]] tables, else the scenario's default maps; over two axes cells (hatched where a status left them empty, grey without a value) with contours, over one axis a line plot, for a sampled sweep scattered points; each PNG's text chunks name the sweep, its SHA-256, the run's fingerprint, railsweep's version and commit, the back end, the metric and the fixed values; `railsweep render` redraws them".into());
        f.insert(
            "index.html".into(),
            "every map with its caption and a summary of this manifest (a static page)".into(),
        );
    }
    if plan.request.shard.is_none() && !plan.sweep.is_grid() {
        f.insert("npy".into(), "one 1-d array per metric column (npy/<column>.npy), element i the variant i; NaN (\"\" for text) where a cell is empty; npy/axis_<dim>.npy the axis values of every point; npy/axes.json names them".into());
    } else if plan.request.shard.is_none() {
        f.insert("npy".into(), "one array per metric column (npy/<column>.npy) shaped as the grid, axes in file order, the last fastest; NaN (\"\" for text) where a cell is empty; npy/axes.json names the dimensions and gives the axis values".into());
    }
    f
}

/// The scenario as run: its kind and its settings as resolved (each scenario's module).
fn scenario(plan: &RunPlan, length: Value) -> Value {
    (plan.sweep.scenario.kind.spec().settings)(plan, length)
}
