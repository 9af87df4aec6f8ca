//! `railsweep slurm`: a sweep as a Slurm job array plus a merge job (docs/cluster.md).
//!
//! railsweep brings no distribution layer of its own: a cluster run is N independent
//! `railsweep run SWEEP --shard K/N` processes (the K-th of N deterministic slices of
//! the grid, [`crate::plan::Shard`]), one per task of a Slurm job array, and one
//! `railsweep merge` that Slurm starts once every task has ended well
//! (`--dependency=afterok:<array job>`). The merged result is byte for byte the result
//! of a single `railsweep run` of the sweep (outside the manifest's `"run"` object).
//!
//! The folder `DIR` (default `results/NAME.cluster`) holds:
//! * `slurm/sweep.sbatch`, `slurm/merge.sbatch`: the job scripts (plain bash; the
//!   `#SBATCH` lines are comments to bash, so they also run by hand);
//! * `slurm/logs/`: each task's and the merge's output;
//! * `shards/K/`: shard K's result (CSV and manifest);
//! * `result/`: the merged result (manifest, CSV, `npy/`, map).
//!
//! Each task runs with `--resume`: a task that Slurm requeues (`--requeue`, after a
//! pre-emption or a node failure) or that is resubmitted by hand with its index
//! (`sbatch --array=K DIR/slurm/sweep.sbatch`) continues from its last finished batch,
//! and a finished one does nothing. The shard is named by `$SLURM_ARRAY_TASK_ID/N`
//! with N written into the script, not by `--shard auto`: a task resubmitted alone
//! sees `SLURM_ARRAY_TASK_COUNT = 1`. The batch size is written into the script too, so
//! that tasks landing on different kinds of node still form one result.
//!
//! Shard count: Slurm charges seconds of scheduling and start-up per task, so a task
//! should compute for minutes ([`TARGET_TASK_SECONDS`], 10 minutes, with `--shards
//! auto`); with fewer than [`SHORT_TASK_SECONDS`] a task, `slurm` says so.

use crate::engine::BackendChoice;
use crate::error::UsageError;
use crate::estimate::{human_seconds, Estimate};
use crate::plan::{RunPlan, RunRequest};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// Computation per task that `--shards auto` aims at [s].
pub const TARGET_TASK_SECONDS: f64 = 600.0;

/// Below this computation per task [s], `slurm` notes that the tasks are too short.
pub const SHORT_TASK_SECONDS: f64 = 120.0;

/// First line of every script `railsweep slurm` writes (how it recognises its own).
pub const MARKER: &str = "# Written by `railsweep slurm`";

/// What the user asked `railsweep slurm` for.
#[derive(Clone, Debug)]
pub struct SlurmRequest {
    /// The sweep file.
    pub sweep: PathBuf,
    /// `--shards N`; `None`: auto ([`TARGET_TASK_SECONDS`] a task).
    pub shards: Option<u64>,
    /// `--out DIR` (default `results/NAME.cluster`).
    pub out: Option<PathBuf>,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--time` (a Slurm time limit, checked).
    pub time: Option<String>,
    /// `--gpus-per-task`.
    pub gpus_per_task: u32,
    /// `--cpus-per-task` (also the tasks' rayon threads).
    pub cpus_per_task: Option<u32>,
    /// `--backend` of the tasks; `None`: `gpu` with GPUs per task, else `cpu`.
    pub backend: Option<BackendChoice>,
    /// `--batch` of the tasks.
    pub batch: Option<usize>,
    /// `--skip-invalid` for the tasks.
    pub skip_invalid: bool,
    /// The command line (for the scripts' header).
    pub command_line: Vec<String>,
}

/// The scripts written.
#[derive(Clone, Debug)]
pub struct Scripts {
    /// The cluster folder (absolute).
    pub dir: PathBuf,
    /// `DIR/slurm/sweep.sbatch`.
    pub sweep: PathBuf,
    /// `DIR/slurm/merge.sbatch`.
    pub merge: PathBuf,
    /// Where the merged result goes: `DIR/result`.
    pub result: PathBuf,
    /// The number of tasks.
    pub shards: u64,
    /// Variants in the sweep.
    pub variants: u64,
}

/// The tasks' back end for `req`.
pub fn task_backend(req: &SlurmRequest) -> BackendChoice {
    req.backend.unwrap_or(if req.gpus_per_task > 0 {
        BackendChoice::Gpu
    } else {
        BackendChoice::Cpu
    })
}

/// Validates `req` and plans the whole sweep (nothing written): the plan of a single
/// run of it, its batch fixed to what the tasks will use.
pub fn plan(req: &SlurmRequest) -> Result<RunPlan, UsageError> {
    if let Some(t) = &req.time {
        check_time(t)?;
    }
    if let Some(p) = &req.partition {
        if p.is_empty() || p.chars().any(|c| c.is_whitespace() || c == '#') {
            return Err(UsageError(format!(
                "--partition {p:?}: a partition name has no spaces (see `sinfo -s`)"
            )));
        }
    }
    if req.shards == Some(0) {
        return Err(UsageError(
            "--shards 0: give 1 or more tasks, or `auto`".into(),
        ));
    }
    let mut plan = crate::plan::plan(RunRequest {
        sweep: req.sweep.clone(),
        out: None,
        steps: None,
        batch: req.batch,
        resume: false,
        force: false,
        skip_invalid: req.skip_invalid,
        command_line: req.command_line.clone(),
        shard: None,
    })?;
    let kind = plan.sweep.scenario.kind;
    if !kind.time_domain() && (req.gpus_per_task > 0 || task_backend(req) == BackendChoice::Gpu) {
        return Err(UsageError(format!(
            "{}: scenario kind \"{}\" runs on the CPU (f64 eigenvalues); drop --gpus-per-task and --backend gpu",
            req.sweep.display(),
            kind.name()
        )));
    }
    plan.set_batch(if kind.time_domain() {
        crate::plan::DEFAULT_BATCH
    } else {
        crate::plan::CPU_SCENARIO_BATCH
    });
    if let Some(n) = req.shards {
        if n > plan.sweep.len() {
            return Err(UsageError(format!(
                "--shards {n}: the sweep {} has {} variants; give at most that many tasks",
                req.sweep.display(),
                plan.sweep.len()
            )));
        }
    }
    Ok(plan)
}

/// The number of tasks: `req.shards`, or from the estimate so that a task computes for
/// about [`TARGET_TASK_SECONDS`].
pub fn shard_count(req: &SlurmRequest, plan: &RunPlan, est: &Estimate) -> u64 {
    req.shards.unwrap_or_else(|| {
        ((est.seconds / TARGET_TASK_SECONDS).ceil() as u64).clamp(1, plan.sweep.len().max(1))
    })
}

/// Checks a Slurm time limit: `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`, `D-H:M:S`.
pub fn check_time(t: &str) -> Result<(), UsageError> {
    let bad = || {
        UsageError(format!(
            "--time {t:?}: not a Slurm time limit; write minutes (`90`), `HH:MM:SS` (`01:30:00`) or `D-HH:MM:SS` (`2-00:00:00`)"
        ))
    };
    let digits = |s: &str| !s.is_empty() && s.len() <= 4 && s.bytes().all(|b| b.is_ascii_digit());
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    if days.is_some_and(|d| !digits(d)) {
        return Err(bad());
    }
    let parts: Vec<&str> = rest.split(':').collect();
    if !(1..=3).contains(&parts.len()) || !parts.iter().all(|p| digits(p)) {
        return Err(bad());
    }
    if parts.iter().all(|p| p.bytes().all(|b| b == b'0'))
        && days.is_none_or(|d| d.bytes().all(|b| b == b'0'))
    {
        return Err(UsageError(format!(
            "--time {t:?}: a limit of zero; give the time a task may run"
        )));
    }
    Ok(())
}

/// `s` as one word for bash (single-quoted where it needs to be).
pub fn sh_quote(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,@".contains(&b))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// The cluster folder for `req`: `--out` or `results/NAME.cluster`, created, absolute.
/// Refused when it holds anything `railsweep slurm` and the runs it starts do not write,
/// or scripts it did not write.
fn cluster_dir(req: &SlurmRequest, name: &str) -> Result<PathBuf> {
    let dir = req
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{name}.cluster")));
    let shown = dir.display().to_string();
    if shown
        .chars()
        .any(|c| c.is_whitespace() || c == '%' || c == '"' || c == '\'')
    {
        return Err(UsageError(format!(
            "--out {shown:?}: Slurm's #SBATCH lines take no spaces, quotes or `%` in the log path; choose a folder without them"
        ))
        .into());
    }
    if dir.exists() {
        if !dir.is_dir() {
            return Err(UsageError(format!(
                "--out {shown}: exists and is not a folder; choose another --out"
            ))
            .into());
        }
        for e in std::fs::read_dir(&dir).with_context(|| format!("reading {shown}"))? {
            let e = e?;
            let n = e.file_name().to_string_lossy().into_owned();
            let ours = ["slurm", "shards", "result"].contains(&n.as_str())
                || n.starts_with(".result.")
                || n.starts_with(".railsweep");
            if !ours {
                return Err(UsageError(format!(
                    "--out {shown}: holds {n}, which `railsweep slurm` did not write; choose another --out (the folder gets slurm/, shards/ and result/)"
                ))
                .into());
            }
        }
    }
    for script in ["sweep.sbatch", "merge.sbatch"] {
        let p = dir.join("slurm").join(script);
        if p.exists() {
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            if !text.lines().nth(1).is_some_and(|l| l.starts_with(MARKER)) {
                return Err(UsageError(format!(
                    "{}: exists and was not written by `railsweep slurm`; it is left alone: choose another --out",
                    p.display()
                ))
                .into());
            }
        }
    }
    std::fs::create_dir_all(dir.join("slurm").join("logs"))
        .with_context(|| format!("creating {shown}/slurm/logs"))?;
    std::fs::create_dir_all(dir.join("shards"))
        .with_context(|| format!("creating {shown}/shards"))?;
    Ok(dir.canonicalize()?)
}

/// Writes the job scripts of `plan` in `n` tasks (see the module documentation).
pub fn write_scripts(req: &SlurmRequest, plan: &RunPlan, n: u64) -> Result<Scripts> {
    let name = &plan.sweep.name;
    let dir = cluster_dir(req, name)?;
    let exe = std::env::current_exe()
        .and_then(|e| e.canonicalize())
        .context("finding the railsweep binary's path")?;
    let sweep = plan.sweep_identity.clone();
    let q = |p: &Path| sh_quote(&p.display().to_string());
    let d = dir.display();
    let job = format!(
        "railsweep-{}",
        name.chars()
            .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            })
            .collect::<String>()
    );
    let header = |what: &str| {
        format!(
            "#!/bin/bash\n{MARKER} {} (commit {}) for the sweep {}: {what}.\n# Regenerate (in {}) with: {}\n",
            crate::results::manifest::VERSION,
            crate::results::manifest::COMMIT,
            sweep.display(),
            std::env::current_dir().map(|d| d.display().to_string()).unwrap_or_default(),
            req.command_line.iter().map(|a| sh_quote(a)).collect::<Vec<_>>().join(" ")
        )
    };
    let mut resources = String::new();
    if let Some(p) = &req.partition {
        resources += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &req.time {
        resources += &format!("#SBATCH --time={t}\n");
    }
    let backend = match task_backend(req) {
        BackendChoice::Auto => "auto",
        BackendChoice::Gpu => "gpu",
        BackendChoice::Cpu => "cpu",
    };
    let mut task_resources = resources.clone();
    task_resources += "#SBATCH --ntasks=1\n";
    if let Some(c) = req.cpus_per_task {
        task_resources += &format!("#SBATCH --cpus-per-task={c}\n");
    }
    if req.gpus_per_task > 0 {
        task_resources += &format!("#SBATCH --gpus-per-task={}\n", req.gpus_per_task);
    }
    let threads = "# rayon takes every CPU of the node unless told: give it the task's.\nif [ -n \"${SLURM_CPUS_PER_TASK:-}\" ]; then export RAYON_NUM_THREADS=\"$SLURM_CPUS_PER_TASK\"; fi\n";
    let sweep_script = format!(
        "{}# Task K of the job array runs shard K of {n} (variants K*{v}/{n} to (K+1)*{v}/{n}) into {d}/shards/K.\n\
         # A requeued task, or one resubmitted by hand (sbatch --array=K {d}/slurm/sweep.sbatch),\n\
         # resumes from its last finished batch; a finished one does nothing.\n\
         #SBATCH --job-name={job}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --output={d}/slurm/logs/sweep-%A_%a.out\n\
         #SBATCH --open-mode=append\n\
         #SBATCH --requeue\n\
         {task_resources}\
         set -euo pipefail\n\
         {threads}\
         k=\"$SLURM_ARRAY_TASK_ID\"\n\
         exec {exe} run {sweep_q} --shard \"$k/{n}\" --out {dq}/shards/\"$k\" --resume --backend {backend} --batch {batch}{skip}\n",
        header(&format!("the job array of {n} tasks")),
        v = plan.sweep.len(),
        last = n - 1,
        exe = q(&exe),
        sweep_q = q(&sweep),
        dq = q(&dir),
        batch = plan.batch,
        skip = if req.skip_invalid { " --skip-invalid" } else { "" },
    );
    let merge_script = format!(
        "{}# Submit after the array: sbatch --dependency=afterok:<array job id> {d}/slurm/merge.sbatch\n\
         #SBATCH --job-name={job}-merge\n\
         #SBATCH --output={d}/slurm/logs/merge-%j.out\n\
         #SBATCH --open-mode=append\n\
         #SBATCH --kill-on-invalid-dep=yes\n\
         #SBATCH --ntasks=1\n\
         {resources}\
         set -euo pipefail\n\
         shards=()\n\
         for ((k = 0; k < {n}; k++)); do shards+=({dq}/shards/\"$k\"); done\n\
         exec {exe} merge \"${{shards[@]}}\" --out {dq}/result\n",
        header("the merge of its shards"),
        exe = q(&exe),
        dq = q(&dir),
    );
    let (sp, mp) = (
        dir.join("slurm").join("sweep.sbatch"),
        dir.join("slurm").join("merge.sbatch"),
    );
    for (path, text) in [(&sp, &sweep_script), (&mp, &merge_script)] {
        crate::results::write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        set_executable(path)?;
    }
    Ok(Scripts {
        result: dir.join("result"),
        dir,
        sweep: sp,
        merge: mp,
        shards: n,
        variants: plan.sweep.len(),
    })
}

fn set_executable(path: &Path) -> Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
            .with_context(|| format!("making {} executable", path.display()))?;
    }
    Ok(())
}

/// Job ids of a submission.
#[derive(Clone, Debug)]
pub struct Submitted {
    /// The array job.
    pub array: String,
    /// The merge job (after the array).
    pub merge: String,
}

/// Submits the scripts with `sbatch` (the array, then the merge after it).
pub fn submit(s: &Scripts) -> Result<Submitted> {
    let array = sbatch(&[], &s.sweep)?;
    let merge = sbatch(&[format!("--dependency=afterok:{array}")], &s.merge).with_context(|| {
        format!("the array job {array} is submitted; submit the merge by hand: sbatch --dependency=afterok:{array} {}", s.merge.display())
    })?;
    Ok(Submitted { array, merge })
}

fn sbatch(args: &[String], script: &Path) -> Result<String> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .arg(script)
        .output()
        .map_err(|e| {
            anyhow::anyhow!(
                "running sbatch: {e}; submit from a machine with Slurm's commands (a login node), or submit the scripts yourself"
            )
        })?;
    if !out.status.success() {
        anyhow::bail!(
            "sbatch {} failed ({}): {}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text
        .trim()
        .split(';')
        .next()
        .unwrap_or_default()
        .to_string();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        anyhow::bail!(
            "sbatch {} printed {:?}, not a job id",
            script.display(),
            text.trim()
        );
    }
    Ok(id)
}

/// One line per task estimate: `N tasks of about T each`.
pub fn describe(est: &Estimate, n: u64) -> String {
    format!(
        "{} tasks of about {} each ({} on {}, measured on {} sample variants here)",
        n,
        human_seconds(est.seconds / n as f64),
        human_seconds(est.seconds),
        est.backend,
        est.sample
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_time_limits_are_checked() {
        for ok in ["90", "01:30:00", "2-00:00:00", "2-12", "10:00", "1-1:30"] {
            check_time(ok).unwrap_or_else(|e| panic!("{ok}: {e}"));
        }
        for bad in [
            "", "1h", "1:2:3:4", "-5", "0", "00:00:00", "1.5", "2-", "a-1",
        ] {
            assert!(check_time(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn shell_words_survive_bash() {
        assert_eq!(sh_quote("/a/b.toml"), "/a/b.toml");
        assert_eq!(sh_quote("it's here"), r"'it'\''s here'");
        assert_eq!(sh_quote(""), "''");
        assert_eq!(sh_quote("$HOME"), "'$HOME'");
    }
}
