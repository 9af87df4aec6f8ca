//! The command line: raw arguments are parsed by clap, turned into a validated plan
//! (parameters, speeds, paths), and only then is work started. Bad input of any kind
//! is a [`UsageError`] and exits with status 2 before anything is written.

use crate::consistency;
use crate::engine::gpu::Arithmetic;
use crate::engine::{BackendChoice, Progress, Run};
use crate::params::{self, Kind, Params, P, REGISTRY};
use crate::physics::Vehicle;
use crate::presets;
use crate::simulate;
use crate::stability;
use crate::sweep::{ScenarioKind, Sweep};
use crate::units;
use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

pub use crate::error::UsageError;

/// railsweep: lateral stability, curving and safety of rail vehicles with solid,
/// independently rotating and differential-coupled wheelsets.
#[derive(Parser, Debug)]
#[command(name = "railsweep", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Parameter selection shared by the commands.
#[derive(clap::Args, Debug, Clone)]
pub struct ParamArgs {
    /// Preset to start from (`railsweep presets` lists them).
    #[arg(long, short = 'p', default_value = "cho-kwak-2012")]
    pub preset: String,
    /// Override a parameter: KEY=VALUE, units allowed (`wheel.conicity=0.2`, `speed=120km/h`). Repeatable.
    #[arg(long = "set", short = 's', value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Eigenvalue analysis: the modes at one speed and the linear critical speed.
    Linear {
        /// Parameters.
        #[command(flatten)]
        params: ParamArgs,
        /// Speed for the mode table (default: the preset's `speed`), e.g. `80kmh`, `25`.
        #[arg(long, allow_hyphen_values = true)]
        speed: Option<String>,
        /// Upper end of the critical-speed search [default 150 m/s].
        #[arg(long, default_value = "150", allow_hyphen_values = true)]
        max_speed: String,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Time history of one variant from an initial lateral disturbance: CSV + PNG.
    Simulate {
        /// Parameters.
        #[command(flatten)]
        params: ParamArgs,
        /// Forward speed, e.g. `300kmh` (required unless --from gives it).
        #[arg(long, allow_hyphen_values = true)]
        speed: Option<String>,
        /// Simulated time, e.g. `3`, `3 s` (required unless --from gives it).
        #[arg(long, allow_hyphen_values = true)]
        duration: Option<String>,
        /// Initial lateral displacement of every wheelset [default: 5mm, or the sweep's].
        #[arg(long, allow_hyphen_values = true)]
        disturbance: Option<String>,
        /// Output folder (created if missing) [default: results/simulate, or
        /// results/NAME.variant-I with --from].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Re-run one variant of a finished sweep result with exactly its parameters
        /// (speed, run length and disturbance from its scenario); with --variant or --at.
        #[arg(long, value_name = "RESULT_DIR")]
        from: Option<PathBuf>,
        /// With --from: the variant's index (the `index` column of variants.csv).
        #[arg(long, requires = "from", conflicts_with = "at")]
        variant: Option<u64>,
        /// With --from: the variant by its axis values, `key=value,key=value` (every axis).
        #[arg(long, requires = "from", value_name = "KEY=VALUE,...")]
        at: Option<String>,
        /// Time between recorded rows, e.g. `10 ms`, rounded to whole steps; `step`
        /// records every step (the rows the engine's metrics are taken from).
        #[arg(long, default_value = "1 ms", value_name = "DURATION|step")]
        record_every: String,
        /// With --from a `critical_speed` result of `method = "ramp"`: replay the run at
        /// half the ramp rate (the variant's second run) instead of the one at the rate.
        #[arg(long, requires = "from")]
        half_rate: bool,
    },
    /// List every parameter key with unit, value, meaning and source.
    Params {
        /// Show this preset's values instead of the registry defaults.
        #[arg(long, short = 'p')]
        preset: Option<String>,
    },
    /// List the presets.
    Presets,
    /// Run every variant of a sweep file; results (manifest.json, variants.csv, map.png) to results/NAME/.
    Run {
        /// The sweep file (TOML), e.g. sweeps/quickstart.toml.
        sweep: PathBuf,
        /// Back end: auto takes a hardware GPU when present, else the CPU.
        #[arg(long, value_enum, default_value = "auto")]
        backend: BackendChoice,
        /// Result folder [default: results/NAME]: new, empty, or an earlier result of this sweep.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override the run length in steps (refused when too short to judge stability).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        steps: Option<u32>,
        /// GPU only: unfenced shader arithmetic (faster, not bit-identical with the CPU).
        #[arg(long)]
        fast: bool,
        /// Continue the interrupted run of this sweep (same settings) from its last finished batch.
        #[arg(long)]
        resume: bool,
        /// Replace another sweep's result in --out, or discard an interrupted run's partial result.
        #[arg(long)]
        force: bool,
        /// Record variants that are not valid runs (time step above the RK4 limit, ...) with status `invalid` instead of refusing the sweep.
        #[arg(long)]
        skip_invalid: bool,
        /// Variants per batch: the checkpoint granularity (an interrupted run keeps its finished batches). Default: the back end's (65,536 on the CPU and CPU Vulkan devices; up to 1,048,576 on a hardware GPU, to fill it). A resume must use the same size.
        #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=(1 << 24)))]
        batch: Option<usize>,
        /// Run only the K-th of N disjoint slices of the grid (K from 0; `auto`: the Slurm
        /// job array's SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT), into its own folder
        /// [default: results/NAME.shard-K-of-N]; `railsweep merge` puts the N together.
        #[arg(long, value_name = "K/N|auto")]
        shard: Option<String>,
        /// No progress on stderr (a bar on a terminal, a line every 5 s otherwise).
        #[arg(long, short = 'q')]
        quiet: bool,
        /// Write nothing: print the variants, the time the run will take on the chosen
        /// back end (measured on a sample of its variants) and the disk space of the result.
        #[arg(long)]
        dry_run: bool,
    },
    /// Write (and with --submit, submit) a Slurm job array that runs the sweep in N
    /// shards and a merge job after it (docs/cluster.md).
    Slurm {
        /// The sweep file (TOML).
        sweep: PathBuf,
        /// Tasks of the job array, or `auto`: about 10 minutes of computation each, from
        /// the estimate measured here (as `run --dry-run`).
        #[arg(long, default_value = "auto", value_name = "N|auto")]
        shards: String,
        /// The cluster folder [default: results/NAME.cluster]: slurm/ (scripts, logs),
        /// shards/K/ (each task's result), result/ (the merged result).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Slurm partition (#SBATCH --partition).
        #[arg(long)]
        partition: Option<String>,
        /// Time limit of each task and of the merge (#SBATCH --time), e.g. `30`, `01:00:00`.
        #[arg(long)]
        time: Option<String>,
        /// GPUs per task (#SBATCH --gpus-per-task); the tasks then run `--backend gpu`.
        #[arg(long, default_value_t = 0)]
        gpus_per_task: u32,
        /// CPUs per task (#SBATCH --cpus-per-task), also the tasks' rayon threads.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        cpus_per_task: Option<u32>,
        /// The tasks' back end [default: gpu with --gpus-per-task, else cpu].
        #[arg(long, value_enum)]
        backend: Option<BackendChoice>,
        /// Variants per batch in each task [default: 65,536; 4,096 for linear_stability].
        #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=(1 << 24)))]
        batch: Option<usize>,
        /// Record invalid variants with status `invalid` instead of refusing the sweep.
        #[arg(long)]
        skip_invalid: bool,
        /// Submit both scripts with sbatch (the merge with --dependency=afterok on the
        /// array) and print the job ids.
        #[arg(long)]
        submit: bool,
    },
    /// Merge the results of `run --shard K/N` (all N, complete, of one sweep) into the
    /// result a single run of the sweep gives.
    Merge {
        /// The shard folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Result folder [default: results/NAME]: new, empty, or an earlier result of this sweep.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace another sweep's result (or a partial one) in --out.
        #[arg(long)]
        force: bool,
    },
    /// Run a sweep (or a random batch) on the CPU and the GPU back ends and compare
    /// every state and metric; exits 1 when a consistency requirement is not met.
    Check {
        /// The sweep file; omit with --random.
        sweep: Option<PathBuf>,
        /// Steps per variant [default: the scenario's; 2000 with --random].
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        steps: Option<u32>,
        /// Instead of a sweep: this many random variants covering every configuration.
        #[arg(long)]
        random: Option<usize>,
        /// Seed for --random [default: fresh, printed].
        #[arg(long)]
        seed: Option<u64>,
        /// Compare the unfenced (fast) shader instead of the exact one.
        #[arg(long)]
        fast: bool,
    },
    /// Print the GPU kernel generated from the Rust model for a variant's vehicle shape
    /// (vehicle configuration and wheelset kind; the contact model, flange, track input
    /// and optional terms are run-time switches in it).
    Shader {
        /// Parameters.
        #[command(flatten)]
        params: ParamArgs,
        /// The unfenced (fast) arithmetic instead of the exact one.
        #[arg(long)]
        fast: bool,
        /// The kernel baked for the variant's whole configuration (its switches fixed, what
        /// the GPU back end compiles for a configuration that keeps it busy).
        #[arg(long)]
        baked: bool,
    },
    /// Equivalent conicity of a wheel and rail profile pair (EN 15302) against
    /// amplitude, and the contact table (rolling-radius difference, roll, contact
    /// positions and angles) over the wheelset's lateral displacement.
    Conicity(crate::geometry::command::ConicityArgs),
    /// Throughput benchmark (variant-steps/s, GFLOP/s) on each available back end
    /// (and the CPU's one-variant-at-a-time reference path).
    Bench {
        /// Only this back end [default: CPU and every GPU arithmetic available].
        #[arg(long, value_enum)]
        backend: Option<BackendChoice>,
        /// Steps per variant [default: 2000].
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        steps: Option<u32>,
        /// Print JSON lines instead of a table.
        #[arg(long)]
        json: bool,
        /// The workload: `linear-bogie` (every optional term off), `curving-bogie`
        /// (every term on, on a curve), `curving-bogie-lqr` (the same with active yaw
        /// control) or `linear-stability` (the eigenvalue scenario, CPU only, in
        /// variants per second).
        #[arg(long, default_value = "linear-bogie", value_parser = clap::builder::PossibleValuesParser::new(["linear-bogie", "curving-bogie", "curving-bogie-lqr", "linear-stability"]))]
        workload: String,
        /// When the GPU back end compiles a kernel of a configuration's own (its
        /// switches baked in) instead of running its shape's kernel.
        #[arg(long, value_enum, default_value = "tiered")]
        bake: crate::engine::gpu::Bake,
    },
}

/// Builds the parameter set from a preset and `--set` overrides, validated.
pub fn build_params(args: &ParamArgs) -> Result<Params, UsageError> {
    let mut p = presets::params(&args.preset)?;
    let mut seen: Vec<(String, &str)> = Vec::new();
    for a in &args.set {
        p.apply_assignment(a)
            .map_err(|e| UsageError(format!("--set {a}: {e}")))?;
        let key = a.split_once('=').map_or(a.as_str(), |(k, _)| k).trim();
        if let Some((_, first)) = seen.iter().find(|(k, _)| k == key) {
            return Err(UsageError(format!(
                "--set {a}: `{key}` is already set by --set {first}; give each key once"
            )));
        }
        seen.push((key.to_string(), a));
    }
    p.validate()?;
    Ok(p)
}

/// One variant of a finished sweep result (`simulate --from`).
struct FromResult {
    dir: PathBuf,
    name: String,
    index: u64,
    params: Params,
    /// The sweep's run length [s] (time-domain scenarios).
    duration: Option<f64>,
    /// The sweep's disturbance [m].
    disturbance: f64,
    /// The variant's axis values, `key = value` each.
    axes: Vec<String>,
    label: String,
    /// The sweep's speed ramp (`critical_speed` with `method = "ramp"`).
    ramp: Option<crate::sweep::RampSettings>,
}

/// Finds variant `variant` (or the one `at` names by its axis values) of the result in
/// `dir`, with the parameters its sweep gave it: the sweep file is read from where the
/// run read it and must be the text the run recorded.
fn variant_of_result(
    dir: &std::path::Path,
    variant: Option<u64>,
    at: Option<&str>,
    params: &ParamArgs,
) -> Result<FromResult, UsageError> {
    if !params.set.is_empty() || params.preset != "cho-kwak-2012" {
        return Err(UsageError(
            "--from re-runs a variant with exactly its sweep's parameters: drop --preset and --set (or simulate without --from)".into(),
        ));
    }
    let mpath = dir.join("manifest.json");
    let m: serde_json::Value = std::fs::read_to_string(&mpath)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .ok_or_else(|| {
            UsageError(format!(
                "--from {}: no readable manifest.json there; give a folder `railsweep run` wrote",
                dir.display()
            ))
        })?;
    let sweep_path = PathBuf::from(m["sweep_file_canonical"].as_str().unwrap_or_default());
    let sweep = Sweep::load(&sweep_path).map_err(|e| {
        UsageError(format!(
            "--from {}: its sweep file cannot be read back: {e}",
            dir.display()
        ))
    })?;
    if Some(crate::results::manifest::sha256_hex(sweep.text.as_bytes()).as_str())
        != m["sweep_sha256"].as_str()
    {
        return Err(UsageError(format!(
            "--from {}: the sweep file {} has changed since the run (its SHA-256 differs from the manifest's); restore it to re-run a variant with its parameters",
            dir.display(),
            sweep_path.display()
        )));
    }
    let index =
        match (variant, at) {
            (Some(i), _) => {
                if i >= sweep.len() {
                    return Err(UsageError(format!(
                        "--variant {i}: the sweep has {} variants (0 to {})",
                        sweep.len(),
                        sweep.len() - 1
                    )));
                }
                i
            }
            (None, Some(at)) => index_at(&sweep, at)?,
            (None, None) => return Err(UsageError(
                "--from needs --variant I (the index column of variants.csv) or --at key=value,..."
                    .into(),
            )),
        };
    let p = sweep.variant(index);
    let sc = &m["scenario"];
    Ok(FromResult {
        dir: dir.to_path_buf(),
        name: sweep.name.clone(),
        index,
        duration: sc["duration_s"].as_f64(),
        disturbance: sc["disturbance_m"]
            .as_f64()
            .unwrap_or(sweep.scenario.disturbance),
        axes: sweep
            .axes
            .iter()
            .map(|a| {
                format!(
                    "{} = {}",
                    a.key.key(),
                    params::format_value(a.key, p.get(a.key))
                )
            })
            .collect(),
        label: format!("{} variant {index}", sweep.name),
        params: p,
        ramp: (sweep.scenario.kind == ScenarioKind::CriticalSpeed
            && sweep.scenario.method == crate::sweep::Method::Ramp)
            .then_some(sweep.scenario.ramp),
    })
}

/// What a finished result folder holds, for the closing line of `run` and `merge`:
/// `DIR/manifest.json, variants.csv, npy/, map.png` (no map for a sampled sweep).
fn written(dir: &std::path::Path) -> String {
    let map = if dir.join("map.png").is_file() {
        ", map.png"
    } else {
        " (a sampled sweep: no grid, no map.png)"
    };
    let wheels = if dir.join(crate::results::WHEELS_CSV).is_file() {
        ", wheels.csv"
    } else {
        ""
    };
    format!(
        "{}/manifest.json, variants.csv{wheels}, npy/{map}",
        dir.display()
    )
}

/// The index of the variant whose axis values `at` (`key=value,...`, every axis) gives.
fn index_at(sweep: &Sweep, at: &str) -> Result<u64, UsageError> {
    if !sweep.is_grid() {
        return Err(UsageError(format!(
            "--at {at}: a sampled sweep ([sampling]) has no grid to look values up in; use --variant I (the index column of variants.csv)"
        )));
    }
    let mut coords: Vec<Option<usize>> = vec![None; sweep.axes.len()];
    for part in at.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (key, value) = part
            .split_once('=')
            .ok_or_else(|| UsageError(format!("--at {at}: `{part}` is not key=value")))?;
        let (key, value) = (key.trim(), value.trim());
        let k = sweep
            .axes
            .iter()
            .position(|a| a.key.key() == key)
            .ok_or_else(|| {
                let keys: Vec<_> = sweep.axes.iter().map(|a| a.key.key()).collect();
                UsageError(format!(
                    "--at {at}: `{key}` is not an axis of the sweep; its axes are {}",
                    keys.join(", ")
                ))
            })?;
        let ax = &sweep.axes[k];
        let x = params::parse_value(ax.key, value)
            .map_err(|e| UsageError(format!("--at {part}: {e}")))?;
        let c = ax
            .values
            .iter()
            .position(|&v| v == x || (v - x).abs() <= 1e-9 * v.abs().max(x.abs()))
            .ok_or_else(|| {
                let vals: Vec<_> = ax
                    .values
                    .iter()
                    .map(|&v| params::format_value(ax.key, v))
                    .collect();
                UsageError(format!(
                    "--at {part}: {key} takes the values {}",
                    vals.join(", ")
                ))
            })?;
        coords[k] = Some(c);
    }
    let mut index = 0u64;
    for (a, c) in sweep.axes.iter().zip(&coords) {
        let c = c.ok_or_else(|| {
            UsageError(format!(
                "--at {at}: give every axis; `{}` is missing",
                a.key.key()
            ))
        })?;
        index = index * a.values.len() as u64 + c as u64;
    }
    Ok(index)
}

/// The settings of `p` that the linear model leaves out (it is linearised about the
/// centred equilibrium on tangent, smooth track with the linear creep law), as
/// `key = value` texts.
pub fn outside_linear_model(p: &Params) -> Vec<String> {
    let mut out = Vec::new();
    let mut note = |k: P| {
        out.push(format!(
            "{} = {}",
            k.key(),
            params::format_value(k, p.get(k))
        ))
    };
    if p.choice(P::ContactModel) == 1 {
        note(P::ContactModel);
    }
    if p.flag(P::FlangeEnabled) {
        note(P::FlangeEnabled);
    }
    if p.get(P::TrackRadius) != 0.0 {
        note(P::TrackRadius);
    }
    if p.get(P::IrregularityAmplitude) != 0.0 {
        note(P::IrregularityAmplitude);
    }
    out
}

fn quantity(flag: &str, text: &str, unit: &str) -> Result<f64, UsageError> {
    let v = units::parse_value_as(text, unit)
        .map_err(|e| UsageError(format!("{flag} {text}: {e} (expected {unit})")))?;
    if v.is_nan() || v <= 0.0 {
        return Err(UsageError(format!("{flag} {text}: must be positive")));
    }
    Ok(v)
}

/// Runs the CLI; returns the exit code. Usage errors are reported by `main`.
pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Linear {
            params,
            speed,
            max_speed,
            json,
        } => {
            let mut p = build_params(&params)?;
            if let Some(s) = &speed {
                let v = quantity("--speed", s, "m/s")?;
                p.set(P::Speed, v).map_err(UsageError::from)?;
            }
            let vmax = quantity("--max-speed", &max_speed, "m/s")?;
            if vmax > 300.0 || vmax <= 1.0 {
                return Err(UsageError(format!(
                    "--max-speed {max_speed}: the search runs from 1 m/s to at most 300 m/s"
                ))
                .into());
            }
            let v = p.get(P::Speed);
            let outside = outside_linear_model(&p);
            let modes = stability::modes(&p, v);
            let crit = stability::critical_speed(&p, 1.0, vmax)?;
            let linearised = "the centred equilibrium on tangent, smooth track, linear Kalker creep; a DCW clutch stuck when clutch.stick_torque > 0";
            if json {
                let (modes, failure) = match &modes {
                    Ok(m) => (serde_json::json!(m), serde_json::Value::Null),
                    Err(e) => (serde_json::Value::Null, serde_json::json!(e.to_string())),
                };
                let out = serde_json::json!({
                    "preset": params.preset,
                    "set": params.set,
                    "backend": "cpu-f64",
                    "linearised_about": linearised,
                    "not_in_linear_model": outside,
                    "speed_m_s": v,
                    "status": crit.status,
                    "critical_speed_m_s": crit.critical_speed_m_s,
                    "hunting_frequency_hz": crit.hunting_frequency_hz,
                    "critical_mode": crit.critical_mode,
                    "unstable_at_lowest_speed": crit.unstable_at_lowest_speed,
                    "crossings": crit.crossings,
                    "bands": crit.bands,
                    "search_from_m_s": crit.search_from_m_s,
                    "search_to_m_s": crit.search_to_m_s,
                    "search_failure": crit.failure,
                    "modes": modes,
                    "modes_failure": failure,
                });
                println!("{}", serde_json::to_string_pretty(&out)?);
            } else {
                println!(
                    "{} ({}, {}), linear model at {:.2} m/s ({:.1} km/h)",
                    params.preset,
                    params::format_value(P::Vehicle, p.get(P::Vehicle)),
                    params::format_value(P::WheelsetKind, p.get(P::WheelsetKind)),
                    v,
                    v * 3.6
                );
                println!("linearised about {linearised}");
                if !outside.is_empty() {
                    println!(
                        "note: not part of the linear model (they matter only away from the centred equilibrium; `simulate` and `run` include them): {}",
                        outside.join(", ")
                    );
                }
                match &modes {
                    Ok(modes) => {
                        println!(
                            "{:>12} {:>12} {:>14} {:>14}  mode",
                            "freq [Hz]", "damping [1]", "Re [1/s]", "Im [rad/s]"
                        );
                        for m in modes {
                            println!(
                                "{:>12.4} {:>12.5} {:>14.5e} {:>14.5e}  {}{}",
                                m.frequency_hz,
                                m.damping_ratio,
                                m.real,
                                m.imag,
                                m.kind.words(),
                                if m.neutral { " (neutral)" } else { "" }
                            );
                        }
                    }
                    Err(e) => println!("no modes at this speed: {e}"),
                }
                use stability::SearchStatus;
                if crit.bands.len() > 1 {
                    println!("speed bands of the linear model:");
                    for b in &crit.bands {
                        let what = if b.stable {
                            "stable".to_string()
                        } else {
                            format!(
                                "unstable: {} (growth up to {:.3} 1/s)",
                                b.mode.map_or("?", |m| m.words()),
                                b.max_growth_1_s.unwrap_or(f64::NAN)
                            )
                        };
                        println!(
                            "  {:>7.2} to {:>7.2} m/s ({:>6.1} to {:>6.1} km/h): {what}",
                            b.from_m_s,
                            b.to_m_s,
                            b.from_m_s * 3.6,
                            b.to_m_s * 3.6
                        );
                    }
                }
                match crit.status {
                    SearchStatus::Found => {
                        let vc = crit.critical_speed_m_s.unwrap_or(f64::NAN);
                        println!(
                            "linear critical speed: {:.2} m/s ({:.1} km/h), {} at {:.3} Hz",
                            vc,
                            vc * 3.6,
                            crit.critical_mode.map_or("?", |m| m.words()),
                            crit.hunting_frequency_hz.unwrap_or(f64::NAN)
                        )
                    }
                    SearchStatus::UnstableAtLowestSpeed => println!(
                        "unstable over the whole range searched, {:.2} to {:.2} m/s",
                        crit.search_from_m_s, crit.search_to_m_s
                    ),
                    SearchStatus::StableToLimit => println!(
                        "stable up to the search limit, {:.2} m/s ({:.1} km/h)",
                        crit.search_to_m_s,
                        crit.search_to_m_s * 3.6
                    ),
                    SearchStatus::LinearFailed => println!(
                        "linear_failed: no critical speed: {}",
                        crit.failure
                            .as_deref()
                            .unwrap_or("the eigenvalue problem failed")
                    ),
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Simulate {
            params,
            speed,
            duration,
            disturbance,
            out,
            from,
            variant,
            at,
            record_every,
            half_rate,
        } => {
            let origin = match &from {
                Some(dir) => Some(variant_of_result(dir, variant, at.as_deref(), &params)?),
                None => None,
            };
            // A ramp result replays its ramp (at the rate, or at half of it).
            let ramp = match origin.as_ref().and_then(|o| o.ramp) {
                Some(r) => {
                    if speed.is_some() {
                        return Err(UsageError(
                            "--speed: the result ran critical_speed's ramp, whose speed falls from its from_speed; drop --speed".into(),
                        )
                        .into());
                    }
                    let rate = if half_rate { 0.5 * r.rate } else { r.rate };
                    Some(simulate::RampRun { settings: r, rate })
                }
                None if half_rate => {
                    return Err(UsageError(
                        "--half-rate: the result did not run critical_speed's ramp (method = \"ramp\"); drop --half-rate".into(),
                    )
                    .into())
                }
                None => None,
            };
            let (mut p, label) = match &origin {
                Some(o) => (o.params.clone(), o.label.clone()),
                None => (build_params(&params)?, params.preset.clone()),
            };
            let need = |x: &Option<String>, flag: &str| {
                x.clone().ok_or_else(|| {
                    UsageError(format!(
                        "simulate needs {flag} (or --from RESULT --variant I, which takes it from the sweep)"
                    ))
                })
            };
            let v = match (&speed, &origin, &ramp) {
                (Some(s), _, _) => quantity("--speed", s, "m/s")?,
                (None, _, Some(r)) => r.settings.from_speed,
                (None, Some(o), None) => o.params.get(P::Speed),
                (None, None, None) => quantity("--speed", &need(&speed, "--speed")?, "m/s")?,
            };
            p.set(P::Speed, v).map_err(UsageError::from)?;
            let t = match (&duration, &ramp, origin.as_ref().and_then(|o| o.duration)) {
                (Some(d), _, _) => quantity("--duration", d, "s")?,
                (None, Some(r), _) => r.settings.duration(r.rate),
                (None, None, Some(d)) => d,
                (None, None, None) => quantity("--duration", &need(&duration, "--duration")?, "s")?,
            };
            let disturbance = disturbance.unwrap_or_else(|| match &origin {
                Some(o) => format!("{} m", o.disturbance),
                None => "5mm".to_string(),
            });
            let out = out.unwrap_or_else(|| match &origin {
                Some(o) => PathBuf::from("results").join(format!("{}.variant-{}", o.name, o.index)),
                None => PathBuf::from("results/simulate"),
            });
            let y0 = units::parse_value_as(&disturbance, "m")
                .map_err(|e| UsageError(format!("--disturbance {disturbance}: {e}")))?;
            if y0.abs() >= p.get(P::MaxLateral) {
                return Err(UsageError(format!(
                    "--disturbance {disturbance}: at or beyond the divergence bound solver.max_lateral = {} m",
                    p.get(P::MaxLateral)
                ))
                .into());
            }
            if t / p.get(P::TimeStep) > 2.0e7 {
                return Err(UsageError(format!(
                    "--duration {t} s: more than 2e7 steps of {} s; shorten it or raise solver.time_step",
                    p.get(P::TimeStep)
                ))
                .into());
            }
            let every = match record_every.trim() {
                "step" => 0.0,
                text => quantity("--record-every", text, "s")?,
            };
            let rows = t / every.max(p.get(P::TimeStep));
            if rows > 5.0e6 {
                return Err(UsageError(format!(
                    "--record-every {record_every}: {rows:.0} rows over {t} s; record less often (e.g. `--record-every {:.3} s`)",
                    t / 1.0e6
                ))
                .into());
            }
            simulate::check_time_step(&p)?;
            let hist = simulate::run(&p, t, y0, every, ramp.as_ref())?;
            std::fs::create_dir_all(&out)
                .with_context(|| format!("creating output folder {}", out.display()))?;
            let csv = out.join("history.csv");
            simulate::write_atomic(&csv, hist.to_csv().as_bytes())
                .with_context(|| format!("writing {}", csv.display()))?;
            let png = out.join("history.png");
            let title = match &ramp {
                Some(r) => format!(
                    "{} {} {}, ramp from {:.1} km/h at {:.2} km/h per s, {} mm disturbance of the leading wheelset",
                    label,
                    params::format_value(P::Vehicle, p.get(P::Vehicle)),
                    params::format_value(P::WheelsetKind, p.get(P::WheelsetKind)),
                    v * 3.6,
                    r.rate * 3.6,
                    y0 * 1e3
                ),
                None => format!(
                    "{} {} {} at {:.1} km/h, {} mm disturbance",
                    label,
                    params::format_value(P::Vehicle, p.get(P::Vehicle)),
                    params::format_value(P::WheelsetKind, p.get(P::WheelsetKind)),
                    v * 3.6,
                    y0 * 1e3
                ),
            };
            hist.figure(&title).save_png(&png)?;
            let run = serde_json::json!({
                "command": "simulate",
                "preset": if origin.is_some() { serde_json::Value::Null } else { serde_json::json!(params.preset) },
                "set": params.set,
                "from": origin.as_ref().map(|o| serde_json::json!({
                    "result": o.dir.display().to_string(),
                    "variant": o.index,
                    "axes": o.axes,
                })),
                "backend": "cpu-f64",
                "speed_m_s": v,
                "ramp": ramp.as_ref().map(|r| serde_json::json!({
                    "rate_m_s2": r.rate,
                    "hold_s": r.settings.hold,
                    "to_speed_m_s": r.settings.to_speed,
                    "disturbed": "the leading wheelset only",
                })),
                "duration_s": t,
                "disturbance_m": y0,
                "time_step_s": p.get(P::TimeStep),
                "diverged": hist.diverged.map(|d| d.to_string()),
                "parameters": params::ALL.iter().map(|&k| (k.key(), params::format_value(k, p.get(k)))).collect::<std::collections::BTreeMap<_, _>>(),
            });
            let json = out.join("run.json");
            simulate::write_atomic(&json, serde_json::to_string_pretty(&run)?.as_bytes())
                .with_context(|| format!("writing {}", json.display()))?;
            match &hist.diverged {
                Some(d) => println!("diverged: {d}"),
                None => println!(
                    "integrated {t} s in {} steps",
                    (t / p.get(P::TimeStep)).round()
                ),
            }
            println!(
                "wrote {}, {}, {}",
                csv.display(),
                png.display(),
                json.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Conicity(args) => crate::geometry::command::run(&args),
        Command::Params { preset } => {
            let (p, pre) = match &preset {
                Some(name) => (
                    presets::params(name).map_err(UsageError::from)?,
                    presets::find(name),
                ),
                None => (Params::default(), None),
            };
            println!(
                "{:<34} {:<22} {:<10} meaning [source]",
                "key", "value", "unit"
            );
            for (i, spec) in REGISTRY.iter().enumerate() {
                let k = params::ALL[i];
                let unit = match spec.kind {
                    Kind::Real { unit, .. } => unit,
                    Kind::Bool => "bool",
                    Kind::Choice(_) => "choice",
                };
                let value = match spec.kind {
                    Kind::Real { .. } => format!("{}", p.get(k)),
                    _ => params::format_value(k, p.get(k)),
                };
                println!(
                    "{:<34} {:<22} {:<10} {} [{}]",
                    spec.key,
                    value,
                    unit,
                    spec.meaning,
                    presets::source(pre, spec.key)
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Shader {
            params,
            fast,
            baked,
        } => {
            use crate::engine::kernel::{generate_for, Shape, Target};
            let p = build_params(&params)?;
            let cfg = crate::physics::config_of(&p);
            let target = if baked {
                Target::Config(cfg)
            } else {
                Target::Shape(Shape::of(&cfg))
            };
            let k = generate_for(target, arith(fast));
            print!("{}", k.source);
            Ok(ExitCode::SUCCESS)
        }
        Command::Merge { shards, out, force } => {
            let m = crate::results::merge::merge(crate::results::merge::MergeRequest {
                shards,
                out,
                force,
                command_line: std::env::args().collect(),
            })?;
            println!(
                "merged {} shards: {} variants, {} unstable",
                m.shards, m.variants, m.unstable
            );
            println!("wrote {}", written(&m.dir));
            Ok(ExitCode::SUCCESS)
        }
        Command::Presets => {
            for p in presets::PRESETS {
                println!("{:<22} {}", p.name, p.description);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Run {
            sweep,
            backend,
            out,
            steps,
            fast,
            resume,
            force,
            skip_invalid,
            batch,
            shard,
            quiet,
            dry_run,
        } => {
            let shard = shard
                .as_deref()
                .map(crate::plan::Shard::parse)
                .transpose()?;
            let request = crate::plan::RunRequest {
                sweep,
                out,
                steps,
                batch,
                resume,
                force,
                skip_invalid,
                command_line: std::env::args().collect(),
                shard,
            };
            let mut plan = crate::plan::plan(request)?;
            let kind = plan.sweep.scenario.kind;
            let time_domain = kind.time_domain();
            if !time_domain && (backend == BackendChoice::Gpu || fast) {
                return Err(UsageError(format!(
                    "{}: scenario kind \"{}\" solves the eigenvalues of the linear model on the CPU (f64, rayon); there is no GPU path for it: drop {}",
                    plan.request.sweep.display(),
                    kind.name(),
                    if fast { "--fast" } else { "--backend gpu" }
                ))
                .into());
            }
            let choice = if time_domain {
                backend
            } else {
                BackendChoice::Cpu
            };
            let mut be = crate::engine::select(choice, arith(fast))?;
            if fast && !be.name().starts_with("gpu") {
                return Err(UsageError(format!(
                    "--fast selects the GPU shader's unfenced arithmetic, but this run is on {} (the CPU back end has one arithmetic); drop --fast, or use --backend gpu",
                    be.name()
                ))
                .into());
            }
            plan.set_batch(if time_domain {
                be.preferred_batch()
            } else {
                crate::plan::CPU_SCENARIO_BATCH
            });
            if dry_run {
                return dry_run_report(&plan, be.as_mut());
            }
            plan.take_folder()?;
            for note in &plan.notes {
                eprintln!("note: {note}");
            }
            let out_dir = plan.out.given.display().to_string();
            match &plan.start {
                crate::plan::Start::AlreadyComplete => {
                    println!(
                        "{}: the result in {out_dir} is complete already (same sweep file, settings and railsweep build); nothing to do",
                        plan.sweep.name
                    );
                    if let Some(lock) = plan.lock.take() {
                        lock.release_and_remove();
                    }
                    return Ok(ExitCode::SUCCESS);
                }
                crate::plan::Start::Resume(p) if p.complete => {
                    crate::results::publish_finished(&mut plan)?;
                    println!(
                        "{}: published the finished result of the interrupted run into {out_dir}",
                        plan.sweep.name
                    );
                    return Ok(ExitCode::SUCCESS);
                }
                crate::plan::Start::Resume(p) => println!(
                    "{}: resuming at batch {} of {} ({} variants in all) on {}",
                    plan.sweep.name,
                    p.batches_done + 1,
                    p.batches,
                    plan.sweep.len(),
                    if time_domain {
                        be.name()
                    } else {
                        crate::results::cpu_scenario_backend()
                    }
                ),
                crate::plan::Start::Fresh if !time_domain => println!(
                    "{}: {} variants, {} on {}",
                    plan.sweep.name,
                    plan.sweep.len(),
                    kind.name(),
                    crate::results::cpu_scenario_backend()
                ),
                crate::plan::Start::Fresh
                    if kind == ScenarioKind::CriticalSpeed
                        && plan.sweep.scenario.method == crate::sweep::Method::Ramp =>
                {
                    let r = &plan.sweep.scenario.ramp;
                    println!(
                        "{}: {} variants, critical_speed by the ramp from {:.1} to {:.1} km/h at {:.2} and {:.2} km/h per s after {:.1} s ({} steps per run, two runs per variant) on {}",
                        plan.sweep.name,
                        plan.sweep.len(),
                        r.from_speed * 3.6,
                        r.to_speed * 3.6,
                        r.rate * 3.6,
                        0.5 * r.rate * 3.6,
                        r.hold,
                        plan.steps,
                        be.name()
                    )
                }
                crate::plan::Start::Fresh if kind == ScenarioKind::CriticalSpeed => {
                    let sc = &plan.sweep.scenario;
                    println!(
                        "{}: {} variants, critical_speed by bisection from {:.1} to {:.1} km/h to {:.2} km/h ({} rounds after the two end runs; runs of up to {} steps) on {}",
                        plan.sweep.name,
                        plan.sweep.len(),
                        sc.search.from * 3.6,
                        sc.search.to * 3.6,
                        sc.speed_tolerance * 3.6,
                        crate::scenario::critical_speed::rounds(sc.search.from, sc.search.to, sc.speed_tolerance),
                        plan.steps,
                        be.name()
                    )
                }
                crate::plan::Start::Fresh => println!(
                    "{}: {} variants x {} steps ({:.2} s) on {}",
                    plan.sweep.name,
                    plan.sweep.len(),
                    plan.steps,
                    plan.steps as f64 * plan.sweep.base.get(P::TimeStep),
                    be.name()
                ),
            }
            if let Some(sh) = plan.request.shard {
                let r = plan.range();
                println!(
                    "shard {} of {} (from 0): variants {} to {} ({} of them)",
                    sh.index,
                    sh.count,
                    r.start,
                    r.end - 1,
                    r.end - r.start
                );
            }
            if !plan.invalid.is_empty() {
                println!(
                    "{} variants are invalid (--skip-invalid): recorded with status `invalid`, not run",
                    plan.invalid.len()
                );
            }
            let steps_per_variant = plan.steps;
            let mut bar = ProgressLine::new(
                if kind.one_run() {
                    "variant-steps"
                } else {
                    "variants"
                },
                quiet,
            );
            let result = crate::results::run_sweep(&mut plan, be.as_mut(), &mut |p| bar.show(p));
            bar.done();
            let s = match result {
                Ok(s) => s,
                Err(e) => {
                    if let Some(i) = e.downcast_ref::<crate::results::SweepInterrupted>() {
                        eprintln!("railsweep: {i}");
                        eprintln!(
                            "continue with: railsweep run {} --resume{}",
                            plan.request.sweep.display(),
                            match &plan.request.out {
                                Some(o) => format!(" --out {}", o.display()),
                                None => String::new(),
                            }
                        );
                        return Ok(ExitCode::from(130));
                    }
                    return Err(e);
                }
            };
            use crate::verdict::Status;
            if kind.one_run() {
                println!(
                    "{} variants integrated in {:.3} s ({:.3e} variant-steps/s)",
                    s.integrated,
                    s.seconds,
                    s.integrated as f64 * steps_per_variant as f64 / s.seconds.max(1e-9),
                );
            } else {
                println!(
                    "{} variants computed in {:.3} s ({:.0} variants/s)",
                    s.integrated,
                    s.seconds,
                    s.integrated as f64 / s.seconds.max(1e-9),
                );
            }
            let counts: Vec<String> = kind
                .statuses()
                .iter()
                .map(|&st| format!("{} {}", s.count(st), st.name().replace('_', " ")))
                .collect();
            // "unstable" is a stability verdict: not for kinds whose only unstable status
            // is `diverged` (self_centering, curving).
            if kind
                .statuses()
                .iter()
                .any(|&st| st.unstable().is_some() && st != Status::Diverged)
            {
                println!(
                    "{} variants: {}; {} unstable",
                    s.variants,
                    counts.join(", "),
                    s.unstable
                );
            } else {
                println!("{} variants: {}", s.variants, counts.join(", "));
            }
            if s.count(Status::Undetermined) > 0 {
                println!(
                    "note: undetermined variants moved too slowly for the verdict windows (see the `reason` column); a longer scenario.duration judges them"
                );
            }
            match plan.request.shard {
                Some(sh) => println!(
                    "wrote {}/manifest.json, variants.csv (shard {} of {}; `railsweep merge` writes the arrays and the map of the whole grid)",
                    s.dir.display(),
                    sh.index,
                    sh.count
                ),
                None => println!("wrote {}", written(&s.dir)),
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Slurm {
            sweep,
            shards,
            out,
            partition,
            time,
            gpus_per_task,
            cpus_per_task,
            backend,
            batch,
            skip_invalid,
            submit,
        } => {
            let shards = match shards.trim() {
                "auto" => None,
                t => Some(t.parse::<u64>().map_err(|_| {
                    UsageError(format!(
                        "--shards {t}: give a number of tasks (1 or more) or `auto`"
                    ))
                })?),
            };
            let req = crate::cluster::SlurmRequest {
                sweep,
                shards,
                out,
                partition,
                time,
                gpus_per_task,
                cpus_per_task,
                backend,
                batch,
                skip_invalid,
                command_line: std::env::args().collect(),
            };
            slurm(&req, submit)
        }
        Command::Check {
            sweep,
            steps,
            random,
            seed,
            fast,
        } => {
            let (params, run, what) = match (&sweep, random) {
                (Some(path), None) => {
                    let sw = Sweep::load(path).map_err(|e| UsageError(e.to_string()))?;
                    if !sw.scenario.kind.time_domain() {
                        return Err(UsageError(format!(
                            "{}: scenario kind \"{}\" runs on the CPU only (f64 eigenvalues): `check` compares the engine's back ends on time runs; give it a stability_at_speed sweep",
                            path.display(),
                            sw.scenario.kind.name()
                        ))
                        .into());
                    }
                    let n = match steps.or(sw.scenario.explicit_steps(sw.base.get(P::TimeStep))) {
                        Some(n) => n,
                        None => crate::plan::derived_steps(&sw)?,
                    };
                    check_steps(path, n)?;
                    if sw.len() > CHECK_MAX_VARIANTS {
                        return Err(UsageError(format!(
                            "{}: {} variants; `check` holds both back ends' results in memory and compares at most {CHECK_MAX_VARIANTS}: check a coarser copy of the sweep, or use --random N",
                            path.display(),
                            sw.len()
                        ))
                        .into());
                    }
                    let params: Vec<Params> = (0..sw.len()).map(|i| sw.variant(i)).collect();
                    let run = Run::new(n, sw.scenario.threshold, sw.scenario.disturbance);
                    (params, run, format!("sweep {}", path.display()))
                }
                (None, Some(n)) => {
                    if n == 0 || n as u64 > CHECK_MAX_VARIANTS {
                        return Err(UsageError(format!(
                            "--random {n}: give 1 to {CHECK_MAX_VARIANTS} variants"
                        ))
                        .into());
                    }
                    let seed = seed.unwrap_or_else(consistency::fresh_seed);
                    let run = Run::new(steps.unwrap_or(2000), 0.003, 0.005);
                    (
                        consistency::random_batch(seed, n),
                        run,
                        format!("random batch, seed {seed}"),
                    )
                }
                _ => {
                    return Err(UsageError(
                        "check: give a sweep file or --random N (not both)".into(),
                    )
                    .into())
                }
            };
            let vehicles = params
                .iter()
                .map(Vehicle::<f32>::from_params)
                .collect::<Result<Vec<_>, _>>()
                .map_err(UsageError::from)?;
            let configs: Vec<_> = vehicles.iter().map(|v| v.config).collect();
            let mut cpu = crate::engine::select(BackendChoice::Cpu, Arithmetic::Exact)?;
            let mut gpu = crate::engine::select(BackendChoice::Gpu, arith(fast))?;
            println!("{what}: {} variants x {} steps", params.len(), run.steps);
            let a = cpu.run(&vehicles, &run, &mut |_| {})?;
            let b = gpu.run(&vehicles, &run, &mut |_| {})?;
            let report = consistency::compare(
                &cpu.name(),
                &gpu.name(),
                &params,
                &configs,
                &a,
                &b,
                &run,
                consistency::Tolerances::default(),
            );
            println!("{report}");
            Ok(if report.passed() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        Command::Bench {
            backend,
            steps,
            json,
            workload,
            bake,
        } => {
            if workload == crate::bench::LINEAR_STABILITY.0 {
                if backend.is_some_and(|b| b != BackendChoice::Cpu) || steps.is_some() {
                    return Err(UsageError(
                        "--workload linear-stability runs on the CPU and has no steps: drop --backend and --steps".into(),
                    )
                    .into());
                }
                let m = crate::bench::linear_stability()?;
                if json {
                    println!("{}", serde_json::to_string(&m)?);
                } else {
                    println!(
                        "workload {}: {} variants, {:.1} eigenvalue problems per variant",
                        m.workload, m.variants, m.eigen_solves_per_variant
                    );
                    println!(
                        "{:<62} {:>4} runs, median {:>8.3} s {:>10.1} variants/s (best {:>8.1})",
                        m.backend, m.runs, m.seconds, m.variants_per_s, m.best_variants_per_s
                    );
                    println!(
                        "reference: railsweep linear's search (every {} m/s) on the same variants: {:.1} variants/s",
                        crate::stability::SCAN_STEP,
                        m.reference_variants_per_s
                    );
                }
                return Ok(ExitCode::SUCCESS);
            }
            let (vehicles, run, flops) = crate::bench::workload(&workload, steps)?;
            let mut list: Vec<Box<dyn crate::engine::Backend>> = Vec::new();
            match backend {
                Some(choice) => list.push(crate::engine::select(choice, Arithmetic::Exact)?),
                None => {
                    list.push(crate::engine::select(
                        BackendChoice::Cpu,
                        Arithmetic::Exact,
                    )?);
                    list.push(Box::new(crate::engine::cpu::CpuBackend { scalar: true }));
                    for a in [Arithmetic::Exact, Arithmetic::Fast] {
                        match crate::engine::select(BackendChoice::Gpu, a) {
                            Ok(b) => list.push(b),
                            Err(e) => eprintln!("skipping GPU: {e}"),
                        }
                    }
                }
            }
            if !json {
                println!(
                    "workload {workload}: {} variants x {} steps, {} flop per variant-step (counted)",
                    vehicles.len(),
                    run.steps,
                    flops
                );
            }
            for b in list.iter_mut() {
                b.set_bake(bake);
                let m = crate::bench::measure(b.as_mut(), &workload, &vehicles, &run, flops)?;
                if json {
                    println!("{}", serde_json::to_string(&m)?);
                } else {
                    println!(
                        "{:<62} {:>4} runs, median {:>8.3} s {:>10.3e} variant-steps/s (best {:>9.3e}) {:>7.2} GFLOP/s",
                        m.backend,
                        m.runs,
                        m.seconds,
                        m.variant_steps_per_s,
                        m.best_variant_steps_per_s,
                        m.gflops
                    );
                }
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// `run --dry-run`: the estimate of `plan` on `be`, printed; nothing is written.
fn dry_run_report(
    plan: &crate::plan::RunPlan,
    be: &mut dyn crate::engine::Backend,
) -> Result<ExitCode> {
    use crate::estimate::{human_bytes, human_seconds};
    let e = crate::estimate::estimate(plan, be)?;
    let sweep = &plan.sweep;
    println!("{}: dry run, nothing is written", sweep.name);
    let of = match plan.request.shard {
        Some(sh) => format!(
            " (shard {} of {} of the sweep's {})",
            sh.index,
            sh.count,
            sweep.len()
        ),
        None => String::new(),
    };
    println!(
        "  variants:  {}{of}, {} computed, {} invalid",
        e.variants,
        e.computed,
        e.variants - e.computed
    );
    if e.steps > 0 {
        println!(
            "  run:       {} steps ({:.2} s) per variant, {:.3e} variant-steps",
            e.steps,
            e.steps as f64 * sweep.base.get(P::TimeStep),
            e.computed as f64 * e.steps as f64
        );
        println!(
            "  time:      about {} on {} ({:.3e} variant-steps/s measured: {} sample variants x {} steps in {:.2} s)",
            human_seconds(e.seconds),
            e.backend,
            e.rate,
            e.sample,
            e.sample_steps,
            e.sample_seconds
        );
    } else {
        println!(
            "  time:      about {} on {} ({:.0} variants/s measured on {} sample variants)",
            human_seconds(e.seconds),
            e.backend,
            e.rate,
            e.sample
        );
    }
    println!(
        "  disk:      about {} in {} (variants.csv {}{})",
        human_bytes(e.total_bytes()),
        plan.out.given.display(),
        human_bytes(e.csv_bytes),
        if e.npy_bytes > 0 {
            format!(", npy/ {}", human_bytes(e.npy_bytes))
        } else {
            String::new()
        }
    );
    println!(
        "  batches:   {} of {} variants (the checkpoints)",
        plan.batches(),
        plan.batch
    );
    Ok(ExitCode::SUCCESS)
}

/// `railsweep slurm`: the scripts written (and submitted with `submit`).
fn slurm(req: &crate::cluster::SlurmRequest, submit: bool) -> Result<ExitCode> {
    use crate::cluster::{self, SHORT_TASK_SECONDS};
    let plan = cluster::plan(req)?;
    let here = match cluster::task_backend(req) {
        BackendChoice::Cpu => BackendChoice::Cpu,
        _ if !plan.sweep.scenario.kind.time_domain() => BackendChoice::Cpu,
        _ => BackendChoice::Auto,
    };
    let mut be = crate::engine::select(here, Arithmetic::Exact)?;
    let est = crate::estimate::estimate(&plan, be.as_mut())?;
    let n = cluster::shard_count(req, &plan, &est);
    let s = cluster::write_scripts(req, &plan, n)?;
    println!(
        "{}: {} variants in {}",
        plan.sweep.name,
        s.variants,
        cluster::describe(&est, n)
    );
    if n > 1 && est.seconds / (n as f64) < SHORT_TASK_SECONDS {
        let auto = cluster::shard_count(
            &cluster::SlurmRequest {
                shards: None,
                ..req.clone()
            },
            &plan,
            &est,
        );
        println!(
            "note: tasks this short spend more time being scheduled and started than computing; --shards {auto} gives about {} each",
            crate::estimate::human_seconds(est.seconds / auto as f64)
        );
    }
    println!(
        "wrote {} (job array 0-{}) and {}",
        s.sweep.display(),
        n - 1,
        s.merge.display()
    );
    println!("merged result: {}", s.result.display());
    if submit {
        let j = cluster::submit(&s)?;
        println!(
            "submitted the array job {} ({n} tasks) and the merge job {} (after {})",
            j.array, j.merge, j.array
        );
        println!("follow with: squeue -j {},{}", j.array, j.merge);
    } else {
        println!("submit with:");
        println!("  array=$(sbatch --parsable {})", s.sweep.display());
        println!("  sbatch --dependency=afterok:$array {}", s.merge.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Most variants `check` compares in one go.
const CHECK_MAX_VARIANTS: u64 = 200_000;

fn check_steps(path: &std::path::Path, steps: u32) -> Result<(), UsageError> {
    if steps > crate::engine::MAX_STEPS {
        return Err(UsageError(format!(
            "{}: {steps} steps per variant exceed {} (time is f32(step) x h, exact only below 2^24 steps); shorten `scenario.duration`, raise `solver.time_step`, or split the run",
            path.display(),
            crate::engine::MAX_STEPS
        )));
    }
    Ok(())
}

fn arith(fast: bool) -> Arithmetic {
    if fast {
        Arithmetic::Fast
    } else {
        Arithmetic::Exact
    }
}

/// Progress of a `run` on stderr, never in result files: a bar with the rate and the
/// time left (indicatif) when stderr is a terminal; otherwise (a log file, a Slurm
/// job's output) a line every [`PROGRESS_LINE_SECONDS`]; nothing with `--quiet`.
/// Progress arrives as variant-steps done (time-domain scenarios) or variants done
/// (`unit`), counted over this run's part of the grid.
struct ProgressLine {
    mode: ProgressMode,
    unit: &'static str,
    start: std::time::Instant,
    last: std::time::Instant,
}

enum ProgressMode {
    Quiet,
    Bar(indicatif::ProgressBar),
    Lines,
}

/// Seconds between two progress lines when stderr is not a terminal (the environment
/// variable `RAILSWEEP_PROGRESS_SECONDS` overrides it, e.g. 0 in tests).
const PROGRESS_LINE_SECONDS: f64 = 5.0;

fn progress_line_seconds() -> f64 {
    std::env::var("RAILSWEEP_PROGRESS_SECONDS")
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(PROGRESS_LINE_SECONDS)
}

impl ProgressLine {
    fn new(unit: &'static str, quiet: bool) -> Self {
        use std::io::IsTerminal;
        let mode = if quiet {
            ProgressMode::Quiet
        } else if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(0);
            bar.set_style(
                indicatif::ProgressStyle::with_template(&format!(
                    "{{bar:40}} {{percent:>3}} % of {{human_len}} {unit}, {{per_sec}}, {{eta}} left"
                ))
                .expect("a valid template"),
            );
            ProgressMode::Bar(bar)
        } else {
            ProgressMode::Lines
        };
        let now = std::time::Instant::now();
        ProgressLine {
            mode,
            unit,
            start: now,
            last: now,
        }
    }

    fn show(&mut self, p: Progress) {
        if p.total == 0 {
            return;
        }
        match &mut self.mode {
            ProgressMode::Quiet => {}
            ProgressMode::Bar(bar) => {
                bar.set_length(p.total);
                bar.set_position(p.done);
            }
            ProgressMode::Lines => {
                if self.last.elapsed().as_secs_f64() < progress_line_seconds() {
                    return;
                }
                let secs = self.start.elapsed().as_secs_f64();
                let rate = p.done as f64 / secs.max(1e-9);
                let left = (p.total - p.done.min(p.total)) as f64 / rate.max(1e-300);
                eprintln!(
                    "progress: {:5.1} % of {:.3e} {} ({:.3e}/s, {:.0} s left)",
                    100.0 * p.done as f64 / p.total as f64,
                    p.total as f64,
                    self.unit,
                    rate,
                    left
                );
                self.last = std::time::Instant::now();
            }
        }
    }

    fn done(&self) {
        if let ProgressMode::Bar(bar) = &self.mode {
            bar.finish_and_clear();
        }
    }
}
