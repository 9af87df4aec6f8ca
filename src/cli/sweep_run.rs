//! `railsweep run`: every variant of a sweep file (or one shard of it), with progress,
//! checkpoints and resume; `--dry-run` prints the estimate instead.

use super::{arith, UsageError};
use crate::engine::{Backend, BackendChoice, Progress};
use crate::params::P;
use crate::plan::RunPlan;
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `railsweep run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The sweep file (TOML), e.g. sweeps/quickstart.toml.
    pub sweep: PathBuf,
    /// Back end: auto takes a hardware GPU when present, else the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: BackendChoice,
    /// Result folder [default: results/NAME]: new, empty, or an earlier result of this sweep.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override the run length in steps (refused when too short to judge stability).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub steps: Option<u32>,
    /// GPU only: unfenced shader arithmetic (faster, not bit-identical with the CPU).
    #[arg(long)]
    pub fast: bool,
    /// Continue the interrupted run of this sweep (same settings) from its last finished batch.
    #[arg(long)]
    pub resume: bool,
    /// Replace another sweep's result in --out, or discard an interrupted run's partial result.
    #[arg(long)]
    pub force: bool,
    /// Record variants that are not valid runs (time step above the RK4 limit, ...) with status `invalid` instead of refusing the sweep.
    #[arg(long)]
    pub skip_invalid: bool,
    /// Variants per batch: the checkpoint granularity (an interrupted run keeps its finished batches). Default: the back end's (65,536 on the CPU and CPU Vulkan devices; up to 1,048,576 on a hardware GPU, to fill it). A resume must use the same size.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=(1 << 24)))]
    pub batch: Option<usize>,
    /// Run only the K-th of N disjoint slices of the grid (K from 0; `auto`: the Slurm
    /// job array's SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT), into its own folder
    /// [default: results/NAME.shard-K-of-N]; `railsweep merge` puts the N together.
    #[arg(long, value_name = "K/N|auto")]
    pub shard: Option<String>,
    /// No progress on stderr (a bar on a terminal, a line every 5 s otherwise).
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Write nothing: print the variants, the time the run will take on the chosen
    /// back end (measured on a sample of its variants) and the disk space of the result.
    #[arg(long)]
    pub dry_run: bool,
}

/// The validated run: the plan (sweep, folder, steps, batch size, shard) and the back
/// end it runs on. Nothing is written yet.
fn prepare(args: RunArgs) -> Result<(RunPlan, Box<dyn Backend>)> {
    let RunArgs {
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
        ..
    } = args;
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
    let be = crate::engine::select(choice, arith(fast))?;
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
    Ok((plan, be))
}

/// `railsweep run`: the plan of the sweep, then (unless `--dry-run`) its run into the
/// result folder.
pub fn run(args: RunArgs) -> Result<ExitCode> {
    let (dry_run, quiet) = (args.dry_run, args.quiet);
    let (mut plan, mut be) = prepare(args)?;
    if dry_run {
        return dry_run_report(&plan, be.as_mut());
    }
    let kind = plan.sweep.scenario.kind;
    let time_domain = kind.time_domain();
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
        crate::plan::Start::Fresh => println!(
            "{}: {} variants{} on {}",
            plan.sweep.name,
            plan.sweep.len(),
            (kind.spec().describe)(&plan),
            if time_domain {
                be.name()
            } else {
                crate::results::cpu_scenario_backend()
            }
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
    if let Some(by) = &s.maps_drawn_by {
        println!("{by}");
    }
    Ok(ExitCode::SUCCESS)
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

/// What a finished result folder holds, for the closing line of `run` and `merge`:
/// `DIR/manifest.json, variants.csv, npy/, maps/ (N maps), index.html`.
pub(super) fn written(dir: &std::path::Path) -> String {
    let n = crate::map::map_files(dir).len();
    let maps = match n {
        0 if crate::map::maps_of_result(dir) => String::from(
            " (the maps were not drawn: see the message above; `railsweep render` draws them)",
        ),
        0 => String::from(" (no maps: no axes to draw them over)"),
        1 => String::from(", maps/ (1 map), index.html"),
        n => format!(", maps/ ({n} maps), index.html"),
    };
    let wheels = if dir.join(crate::results::WHEELS_CSV).is_file() {
        ", wheels.csv"
    } else {
        ""
    };
    format!(
        "{}/manifest.json, variants.csv{wheels}, npy/{maps}",
        dir.display()
    )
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
