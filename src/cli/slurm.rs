//! `railsweep slurm`: a Slurm job array that runs a sweep in shards, and the merge
//! job after it.

use super::UsageError;
use crate::engine::gpu::Arithmetic;
use crate::engine::BackendChoice;
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `railsweep slurm`.
#[derive(clap::Args, Debug)]
pub struct SlurmArgs {
    /// The sweep file (TOML).
    pub sweep: PathBuf,
    /// Tasks of the job array, or `auto`: about 10 minutes of computation each, from
    /// the estimate measured here (as `run --dry-run`).
    #[arg(long, default_value = "auto", value_name = "N|auto")]
    pub shards: String,
    /// The cluster folder [default: results/NAME.cluster]: slurm/ (scripts, logs),
    /// shards/K/ (each task's result), result/ (the merged result).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Slurm partition (#SBATCH --partition).
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each task and of the merge (#SBATCH --time), e.g. `30`, `01:00:00`.
    #[arg(long)]
    pub time: Option<String>,
    /// GPUs per task (#SBATCH --gpus-per-task); the tasks then run `--backend gpu`.
    #[arg(long, default_value_t = 0)]
    pub gpus_per_task: u32,
    /// CPUs per task (#SBATCH --cpus-per-task), also the tasks' rayon threads.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub cpus_per_task: Option<u32>,
    /// The tasks' back end [default: gpu with --gpus-per-task, else cpu].
    #[arg(long, value_enum)]
    pub backend: Option<BackendChoice>,
    /// Variants per batch in each task [default: 65,536; 4,096 for linear_stability].
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=(1 << 24)))]
    pub batch: Option<usize>,
    /// Record invalid variants with status `invalid` instead of refusing the sweep.
    #[arg(long)]
    pub skip_invalid: bool,
    /// Submit both scripts with sbatch (the merge with --dependency=afterok on the
    /// array) and print the job ids.
    #[arg(long)]
    pub submit: bool,
}

/// `railsweep slurm`: the validated request, then its scripts written (and submitted
/// with `--submit`).
pub fn slurm(args: SlurmArgs) -> Result<ExitCode> {
    let submit = args.submit;
    let req = request(args)?;
    scripts(&req, submit)
}

/// The cluster request of the command line (`--shards` parsed).
fn request(args: SlurmArgs) -> Result<crate::cluster::SlurmRequest, UsageError> {
    let SlurmArgs {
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
        ..
    } = args;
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
    Ok(req)
}

/// `railsweep slurm`: the scripts written (and submitted with `submit`).
fn scripts(req: &crate::cluster::SlurmRequest, submit: bool) -> Result<ExitCode> {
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
