//! `railsweep check`: a sweep (or a random batch) on the CPU and the GPU back ends,
//! every state and metric compared; then the maps' data layer drawn by both
//! ([`crate::render::compare`]), every pixel compared.

use super::{arith, check_steps, UsageError};
use crate::consistency;
use crate::engine::gpu::{acquire, AdapterChoice, Arithmetic};
use crate::engine::{BackendChoice, Run};
use crate::params::{Params, P};
use crate::physics::Vehicle;
use crate::render::compare;
use crate::render::gpu::MapRenderer;
use crate::sweep::Sweep;
use anyhow::{Context, Result};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `railsweep check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// The sweep file; omit with --random.
    pub sweep: Option<PathBuf>,
    /// Steps per variant [default: the scenario's; 2000 with --random].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub steps: Option<u32>,
    /// Instead of a sweep: this many random variants covering every configuration.
    #[arg(long)]
    pub random: Option<usize>,
    /// Seed for --random and for the random fields of the maps compared [default:
    /// fresh, printed].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Compare the unfenced (fast) shader instead of the exact one.
    #[arg(long)]
    pub fast: bool,
}

/// Most variants `check` compares in one go.
const CHECK_MAX_VARIANTS: u64 = 200_000;

/// A validated `check` request: the variants, their vehicles and the run to compare.
struct CheckPlan {
    /// The variants' parameters.
    params: Vec<Params>,
    /// Steps, threshold and disturbance of every variant's run.
    run: Run,
    /// What is checked, for the first line: `sweep PATH` or `random batch, seed S`.
    what: String,
    /// The variants' vehicles.
    vehicles: Vec<Vehicle<f32>>,
}

impl CheckPlan {
    fn new(args: &CheckArgs) -> Result<Self> {
        let CheckArgs {
            sweep,
            steps,
            random,
            seed,
            ..
        } = args;
        let (steps, random, seed) = (*steps, *random, *seed);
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
                return Err(
                    UsageError("check: give a sweep file or --random N (not both)".into()).into(),
                )
            }
        };
        let vehicles = params
            .iter()
            .map(Vehicle::<f32>::from_params)
            .collect::<Result<Vec<_>, _>>()
            .map_err(UsageError::from)?;
        Ok(CheckPlan {
            params,
            run,
            what,
            vehicles,
        })
    }
}

/// `railsweep check`: runs the validated request on both back ends and prints the
/// comparison; exits 1 when a consistency requirement is not met.
pub fn check(args: CheckArgs) -> Result<ExitCode> {
    let CheckPlan {
        params,
        run,
        what,
        vehicles,
    } = CheckPlan::new(&args)?;
    let fast = args.fast;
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
    let maps = compare_maps(args.seed)?;
    println!("{maps}");
    Ok(if report.passed() && maps.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The maps' data layer drawn on the CPU and on the GPU ([`compare::compare_painters`])
/// on the adapter the GPU back end uses; fresh fields unless `--seed` is given.
fn compare_maps(seed: Option<u64>) -> Result<compare::MapComparison> {
    let ctx = acquire(AdapterChoice::Any)?
        .context("no GPU adapter for the maps' comparison (the GPU back end found one)")?;
    let mut renderer = MapRenderer::new(&ctx);
    compare::compare_painters(
        &ctx,
        &mut renderer,
        seed.unwrap_or_else(consistency::fresh_seed),
    )
}
