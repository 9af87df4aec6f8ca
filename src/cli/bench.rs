//! `railsweep bench`: throughput of the back ends on a fixed workload.

use super::UsageError;
use crate::engine::gpu::Arithmetic;
use crate::engine::BackendChoice;
use anyhow::Result;
use std::process::ExitCode;

/// Arguments of `railsweep bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Only this back end [default: CPU and every GPU arithmetic available].
    #[arg(long, value_enum)]
    pub backend: Option<BackendChoice>,
    /// Steps per variant [default: 2000].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub steps: Option<u32>,
    /// Print JSON lines instead of a table.
    #[arg(long)]
    pub json: bool,
    /// The workload: `linear-bogie` (every optional term off), `curving-bogie`
    /// (every term on, on a curve), `curving-bogie-lqr` (the same with active yaw
    /// control) or `linear-stability` (the eigenvalue scenario, CPU only, in
    /// variants per second).
    #[arg(long, default_value = "linear-bogie", value_parser = clap::builder::PossibleValuesParser::new(["linear-bogie", "curving-bogie", "curving-bogie-lqr", "linear-stability"]))]
    pub workload: String,
    /// When the GPU back end compiles a kernel of a configuration's own (its
    /// switches baked in) instead of running its shape's kernel.
    #[arg(long, value_enum, default_value = "tiered")]
    pub bake: crate::engine::gpu::Bake,
}

/// `railsweep bench`: the workload's throughput on each back end asked for, as a table
/// or JSON lines.
pub fn bench(args: BenchArgs) -> Result<ExitCode> {
    let BenchArgs {
        backend,
        steps,
        json,
        workload,
        bake,
    } = args;
    if workload == crate::bench::LINEAR_STABILITY.0 {
        if backend.is_some_and(|b| b != BackendChoice::Cpu) || steps.is_some() {
            return Err(UsageError(
                "--workload linear-stability runs on the CPU and has no steps: drop --backend and --steps".into(),
            )
            .into());
        }
        return linear_stability(json);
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

/// The `linear-stability` workload (the eigenvalue scenario on the CPU): variants per
/// second, against `railsweep linear`'s search.
fn linear_stability(json: bool) -> Result<ExitCode> {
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
    Ok(ExitCode::SUCCESS)
}
