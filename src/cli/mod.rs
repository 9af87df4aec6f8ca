//! The command line: raw arguments are parsed by clap, turned into a validated plan
//! (parameters, speeds, paths), and only then is work started. Bad input of any kind
//! is a [`UsageError`] and exits with status 2 before anything is written.
//!
//! Each subcommand has its arguments (a `clap::Args` struct, whose field docs are its
//! `--help`) and its function in a file of its own; [`run`] only dispatches.

mod bench;
mod check;
mod linear;
mod listing;
mod merge;
mod render;
mod shader;
mod simulate;
mod slurm;
mod sweep_run;

use crate::engine::gpu::Arithmetic;
use crate::params::Params;
use crate::presets;
use crate::units;
use anyhow::Result;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

pub use self::bench::BenchArgs;
pub use self::check::CheckArgs;
pub use self::linear::{outside_linear_model, LinearArgs};
pub use self::listing::ParamsArgs;
pub use self::merge::MergeArgs;
pub use self::render::RenderArgs;
pub use self::shader::ShaderArgs;
pub use self::simulate::SimulateArgs;
pub use self::slurm::SlurmArgs;
pub use self::sweep_run::RunArgs;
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
    Linear(LinearArgs),
    /// Time history of one variant from an initial lateral disturbance: CSV + PNG.
    Simulate(SimulateArgs),
    /// List every parameter key with unit, value, meaning and source.
    Params(ParamsArgs),
    /// List the presets.
    Presets,
    /// Run every variant of a sweep file; results (manifest.json, variants.csv, npy/, maps/, index.html) to results/NAME/.
    Run(RunArgs),
    /// Write (and with --submit, submit) a Slurm job array that runs the sweep in N
    /// shards and a merge job after it (docs/cluster.md).
    Slurm(SlurmArgs),
    /// Merge the results of `run --shard K/N` (all N, complete, of one sweep) into the
    /// result a single run of the sweep gives.
    Merge(MergeArgs),
    /// Redraw the maps of a finished result (maps/, index.html) without recomputing it.
    Render(RenderArgs),
    /// Run a sweep (or a random batch) on the CPU and the GPU back ends and compare
    /// every state and metric; exits 1 when a consistency requirement is not met.
    Check(CheckArgs),
    /// Print the GPU kernel generated from the Rust model for a variant's vehicle shape
    /// (vehicle configuration and wheelset kind; the contact model, flange, track input
    /// and optional terms are run-time switches in it).
    Shader(ShaderArgs),
    /// Equivalent conicity of a wheel and rail profile pair (EN 15302) against
    /// amplitude, and the contact table (rolling-radius difference, roll, contact
    /// positions and angles) over the wheelset's lateral displacement.
    Conicity(crate::geometry::command::ConicityArgs),
    /// Throughput benchmark (variant-steps/s, GFLOP/s) on each available back end
    /// (and the CPU's one-variant-at-a-time reference path).
    Bench(BenchArgs),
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
        Command::Linear(args) => linear::linear(args),
        Command::Simulate(args) => simulate::simulate(args),
        Command::Conicity(args) => crate::geometry::command::run(&args),
        Command::Params(args) => listing::params(args),
        Command::Shader(args) => shader::shader(args),
        Command::Merge(args) => merge::merge(args),
        Command::Render(args) => render::render(args),
        Command::Presets => listing::presets(),
        Command::Run(args) => sweep_run::run(args),
        Command::Slurm(args) => slurm::slurm(args),
        Command::Check(args) => check::check(args),
        Command::Bench(args) => bench::bench(args),
    }
}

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
