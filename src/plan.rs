//! `railsweep run`: the request turned into a validated plan before any work starts.
//!
//! [`plan`] loads the sweep file, validates every variant as `simulate` validates one
//! (time step against the RK4 limit, disturbance and threshold inside
//! `solver.max_lateral`), fixes the run length (derived from the variants' slowest
//! motion, or the file's, checked against it), and resolves the output folder (which
//! folders may be written, [`crate::results::folder`]). Nothing is written until
//! [`RunPlan::take_folder`] locks the folder and decides between a fresh start, a
//! resumed partial result, and "already complete".

use crate::engine::{Run, MAX_STEPS};
use crate::error::UsageError;
use crate::params::{Params, P};
use crate::results::folder::{Lock, Occupant, OutDir, Partial};
use crate::scenario::LengthRule;
use crate::sweep::Sweep;
use crate::verdict;
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Default variants per batch (the checkpoint granularity of `run`).
pub const DEFAULT_BATCH: usize = 1 << 16;
/// Variants per batch (between checkpoints) of a scenario computed on the CPU from the
/// parameters alone: about 1 s of `linear_stability` on 2 cores.
pub const CPU_SCENARIO_BATCH: usize = 4096;
/// Shortest derived run [s]: enough for the transient of a fast-decaying variant.
pub const MIN_DERIVED_DURATION: f64 = 1.0;
/// Longest derived run [s]; beyond it the sweep must say `scenario.duration` itself.
pub const MAX_DERIVED_DURATION: f64 = 600.0;

/// What the user asked `run` to do.
#[derive(Clone, Debug)]
pub struct RunRequest {
    /// The sweep file.
    pub sweep: PathBuf,
    /// `--out` (default `results/NAME`).
    pub out: Option<PathBuf>,
    /// `--steps`.
    pub steps: Option<u32>,
    /// `--batch` (variants per batch and checkpoint); `None`: the back end's
    /// [`crate::engine::Backend::preferred_batch`], set with [`RunPlan::set_batch`].
    pub batch: Option<usize>,
    /// `--resume`: continue an interrupted run of the same sweep and settings.
    pub resume: bool,
    /// `--force`: replace another sweep's result, or discard a partial one.
    pub force: bool,
    /// `--skip-invalid`: record invalid variants with a status instead of refusing.
    pub skip_invalid: bool,
    /// The command line, for the manifest.
    pub command_line: Vec<String>,
    /// `--shard K/N`: run only the K-th of N slices of the grid.
    pub shard: Option<Shard>,
}

/// One of N disjoint, deterministic slices of a sweep's grid (`--shard K/N`, K from 0):
/// the variants `K·n/N .. (K+1)·n/N` (integer division) of the n in grid order, so
/// that the slices in order are the whole grid, rows in the same order as one run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Shard {
    /// K, from 0.
    pub index: u64,
    /// N.
    pub count: u64,
}

impl Shard {
    /// Parses `K/N` or `auto` (`SLURM_ARRAY_TASK_ID` and `SLURM_ARRAY_TASK_COUNT`, as a
    /// Slurm job array `--array=0-(N-1)` sets them).
    pub fn parse(text: &str) -> Result<Shard, UsageError> {
        let (k, n, what) = if text == "auto" {
            let var = |name: &str| {
                std::env::var(name).map_err(|_| {
                    UsageError(format!(
                        "--shard auto: {name} is not set; auto reads the Slurm job array's task id and count (run it as a task of sbatch --array=0-(N-1)), or give --shard K/N"
                    ))
                })
            };
            (
                var("SLURM_ARRAY_TASK_ID")?,
                var("SLURM_ARRAY_TASK_COUNT")?,
                "SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT",
            )
        } else {
            let (k, n) = text.split_once('/').ok_or_else(|| {
                UsageError(format!(
                    "--shard {text}: expected K/N (the K-th of N slices, K from 0), e.g. --shard 0/4, or auto"
                ))
            })?;
            (k.to_string(), n.to_string(), "--shard K/N")
        };
        let num = |x: &str| x.trim().parse::<u64>().ok();
        match (num(&k), num(&n)) {
            (Some(index), Some(count)) if count >= 1 && index < count => {
                Ok(Shard { index, count })
            }
            _ => Err(UsageError(format!(
                "--shard {text}: {what} = {k}/{n} is not a slice: give K/N with N >= 1 and 0 <= K < N (K counts from 0), e.g. --shard 0/4"
            ))),
        }
    }

    /// The variant indices of this slice of `n` variants.
    pub fn range(&self, n: u64) -> std::ops::Range<u64> {
        let at = |k: u64| ((k as u128 * n as u128) / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }
}

/// Where the run length came from.
#[derive(Clone, Debug, PartialEq)]
pub enum Length {
    /// Derived: [`verdict::min_duration`] of the slowest variant, `index`.
    Derived {
        /// That variant.
        index: u64,
        /// Its minimum duration [s].
        min_duration: f64,
    },
    /// `scenario.duration` or `scenario.steps`.
    Scenario,
    /// `--steps`.
    Cli,
    /// No time run: the scenario is computed from the parameters alone
    /// (`linear_stability`); `steps` is 0.
    NotATimeRun,
}

/// Why a variant is not run (the `reason` column of an `invalid` variant).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Invalid {
    /// `solver.time_step` above the variant's RK4 stability limit.
    TimeStep,
    /// The initial disturbance at or beyond `solver.max_lateral`.
    Disturbance,
    /// The threshold at or beyond `solver.max_lateral`.
    Threshold,
    /// `control.kind = lqr` and the regulator cannot be designed or integrated
    /// ([`crate::control::design`]).
    Control,
}

impl Invalid {
    /// The code in results.
    pub fn code(self) -> &'static str {
        match self {
            Invalid::TimeStep => "time_step_above_rk4_limit",
            Invalid::Disturbance => "disturbance_beyond_max_lateral",
            Invalid::Threshold => "threshold_beyond_max_lateral",
            Invalid::Control => "control_design_failed",
        }
    }
}

/// How the run starts.
#[derive(Clone, Debug)]
pub enum Start {
    /// From the first batch.
    Fresh,
    /// From the partial result of an interrupted run.
    Resume(Partial),
    /// The output folder already holds this very result (`--resume`): nothing to do.
    AlreadyComplete,
}

/// A validated `run`.
#[derive(Debug)]
pub struct RunPlan {
    /// The request.
    pub request: RunRequest,
    /// The sweep.
    pub sweep: Sweep,
    /// The sweep file's canonical path (how results of the same sweep are recognised).
    pub sweep_identity: PathBuf,
    /// The output folder.
    pub out: OutDir,
    /// What the output folder holds now.
    pub occupant: Occupant,
    /// Steps per variant.
    pub steps: u32,
    /// Where `steps` came from.
    pub length: Length,
    /// The run every variant gets.
    pub run: Run,
    /// Variants per batch.
    pub batch: usize,
    /// Variants refused (with `--skip-invalid`), by index.
    pub invalid: HashMap<u64, Invalid>,
    /// The lock, once taken ([`RunPlan::take_folder`]).
    pub lock: Option<Lock>,
    /// How the run starts (set by [`RunPlan::take_folder`]).
    pub start: Start,
    /// Notes for the user (a discarded empty partial, nothing to resume, …).
    pub notes: Vec<String>,
}

/// What one variant's checks found.
struct VariantCheck {
    invalid: Option<(Invalid, String)>,
    min_duration: Option<f64>,
    dt: f64,
}

fn check_variant(sweep: &Sweep, index: u64) -> VariantCheck {
    let p = sweep.variant(index);
    let dt = p.get(P::TimeStep);
    let bound = p.get(P::MaxLateral);
    let sc = &sweep.scenario;
    let length = sc.length();
    let ramp = length == LengthRule::Ramp;
    let invalid = if sc.disturbance.abs() >= bound {
        Some((
            Invalid::Disturbance,
            format!(
                "the disturbance {} m is at or beyond `solver.max_lateral` = {bound} m",
                sc.disturbance
            ),
        ))
    } else if sc.threshold >= bound {
        Some((
            Invalid::Threshold,
            format!(
                "the threshold {} m is at or beyond `solver.max_lateral` = {bound} m",
                sc.threshold
            ),
        ))
    } else {
        // A ramp's stiffest creep damping (∝ 1/V) is at its lowest speed.
        let q = if ramp {
            crate::scenario::critical_speed::at_speed(&p, sc.ramp.to_speed)
        } else {
            p.clone()
        };
        // The regulator first (designed at the speed the run starts at: a ramp keeps
        // the gain of its first speed): the step check linearises the controlled
        // vehicle, which needs it.
        let control = if p.choice(P::ControlKind) == 1 {
            let at = if ramp {
                crate::scenario::critical_speed::at_speed(&p, sc.ramp.from_speed)
            } else {
                p.clone()
            };
            crate::control::design(&at).err()
        } else {
            None
        };
        match control {
            Some(e) => Some((Invalid::Control, e.fix_text())),
            None => crate::simulate::check_time_step(&q)
                .err()
                .map(|e| (Invalid::TimeStep, e.to_string())),
        }
    };
    VariantCheck {
        invalid,
        min_duration: length.min_duration(&p, sc),
        dt,
    }
}

/// The checks of every variant, reduced (in parallel, without keeping a record per
/// variant: a sweep may have 1e7 of them). Where a "first" is kept, it is the lowest index.
#[derive(Default)]
struct Scan {
    /// Invalid variants.
    invalid: Vec<(u64, Invalid)>,
    /// The first invalid one and why.
    first_invalid: Option<(u64, String)>,
    /// The first valid variant without a bounded reference period.
    unbounded: Option<u64>,
    /// The valid variant that needs the most steps: (index, min duration, dt, steps).
    need: Option<(u64, f64, f64, u32)>,
    /// With an explicit length: valid variants it is too short for.
    short: u64,
}

impl Scan {
    fn add(mut self, i: u64, c: VariantCheck, explicit: Option<u32>) -> Scan {
        if let Some((why, msg)) = c.invalid {
            self.invalid.push((i, why));
            if self.first_invalid.as_ref().is_none_or(|(k, _)| i < *k) {
                self.first_invalid = Some((i, msg));
            }
            return self;
        }
        let Some(d) = c.min_duration else {
            self.unbounded = Some(self.unbounded.map_or(i, |k| k.min(i)));
            return self;
        };
        let steps = (d.max(MIN_DERIVED_DURATION) / c.dt)
            .ceil()
            .min(u32::MAX as f64) as u32;
        let better = |(k, _, _, s): (u64, f64, f64, u32)| steps > s || (steps == s && i < k);
        if self.need.is_none_or(better) {
            self.need = Some((i, d, c.dt, steps));
        }
        if let Some(s) = explicit {
            self.short += ((s as f64) * c.dt < d) as u64;
        }
        self
    }

    fn merge(mut self, o: Scan) -> Scan {
        self.invalid.extend(o.invalid);
        if let Some((i, m)) = o.first_invalid {
            if self.first_invalid.as_ref().is_none_or(|(k, _)| i < *k) {
                self.first_invalid = Some((i, m));
            }
        }
        self.unbounded = match (self.unbounded, o.unbounded) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        if let Some(n) = o.need {
            let better = |(k, _, _, s): (u64, f64, f64, u32)| n.3 > s || (n.3 == s && n.0 < k);
            if self.need.is_none_or(better) {
                self.need = Some(n);
            }
        }
        self.short += o.short;
        self
    }
}

/// Validates a `run` request (nothing is written).
pub fn plan(request: RunRequest) -> Result<RunPlan, UsageError> {
    let sweep = Sweep::load(&request.sweep).map_err(|e| UsageError(e.to_string()))?;
    let file = request.sweep.display().to_string();
    if let Some(sh) = request.shard {
        if sh.count > sweep.len() {
            return Err(UsageError(format!(
                "{file}: --shard {}/{}: {} shards for {} variants would leave some empty; use at most {} shards",
                sh.index,
                sh.count,
                sh.count,
                sweep.len(),
                sweep.len()
            )));
        }
    }
    if request.batch == Some(0) {
        return Err(UsageError(
            "--batch 0: give at least 1 variant per batch".into(),
        ));
    }
    if !sweep.scenario.kind.time_domain() {
        return plan_without_time_run(request, sweep);
    }
    let dt_base = sweep.base.get(P::TimeStep);
    let ramp = &sweep.scenario.ramp;
    if let (LengthRule::Ramp, Some(s)) = (sweep.scenario.length(), request.steps) {
        return Err(UsageError(format!(
            "--steps {s}: {} runs critical_speed's ramp, whose length is its hold and its fall from {:.1} to {:.1} km/h at half the rate ({:.1} s); drop --steps (to shorten the runs, raise scenario.ramp_rate or scenario.to_speed)",
            request.sweep.display(),
            ramp.from_speed * 3.6,
            ramp.to_speed * 3.6,
            ramp.duration(0.5 * ramp.rate)
        )));
    }
    let explicit = match request.steps {
        Some(s) => Some((s, Length::Cli)),
        None => sweep
            .scenario
            .explicit_steps(dt_base)
            .map(|s| (s, Length::Scenario)),
    };
    let n = sweep.len();
    if n > 100_000 {
        eprintln!("checking {n} variants (time step against the RK4 limit, run length) ...");
    }
    let scan = scan(&sweep, explicit.as_ref().map(|e| e.0));
    if let Some((i, msg)) = &scan.first_invalid {
        if !request.skip_invalid {
            return Err(UsageError(format!(
                "{file}: {} of {n} variants are not valid runs; the first is variant {i} ({}): {msg}; fix: change [set] or narrow the axes so every variant is valid, or pass --skip-invalid to record such variants with status `invalid` and empty metrics",
                scan.invalid.len(),
                sweep.describe(*i)
            )));
        }
    }
    let invalid: HashMap<u64, Invalid> = scan.invalid.iter().copied().collect();
    // Run length.
    let (steps, length) = match explicit {
        Some((s, how)) => {
            if let Some((i, d, dt, _)) = scan.need {
                let have = s as f64 * dt;
                if scan.short > 0 && sweep.scenario.length() == LengthRule::Windows {
                    let dmin = (d * 10.0).ceil() / 10.0;
                    let steps_min = (d / dt).ceil();
                    let (given, fix) = match how {
                        Length::Cli => (
                            format!("--steps {s}"),
                            format!("drop --steps (railsweep then derives the length) or give --steps {steps_min} or more"),
                        ),
                        _ => (
                            match sweep.scenario.duration {
                                Some(dur) => format!("scenario.duration = {dur} s"),
                                None => format!("scenario.steps = {s}"),
                            },
                            format!("remove `duration`/`steps` from [scenario] (railsweep then derives the length) or give at least {dmin:.1} s"),
                        ),
                    };
                    return Err(UsageError(format!(
                        "{file}: {given} ({have:.3} s) is too short to judge stability for {} of {n} variants: the verdict compares {w} windows of {p} periods of a variant's slowest motion, and variant {i} ({}) needs {d:.2} s; fix: {fix}",
                        scan.short,
                        sweep.describe(i),
                        w = verdict::WINDOWS,
                        p = verdict::PERIODS_PER_WINDOW,
                    )));
                }
            }
            let curving = sweep.scenario.length() == LengthRule::CurvePassage;
            if let Some((i, d, dt, _)) = scan.need.filter(|_| curving && scan.short > 0) {
                let given = match how {
                    Length::Cli => format!("--steps {s}"),
                    _ => match sweep.scenario.duration {
                        Some(dur) => format!("scenario.duration = {dur} s"),
                        None => format!("scenario.steps = {s}"),
                    },
                };
                return Err(UsageError(format!(
                    "{file}: {given} ({:.3} s) ends before the vehicle has left the curve for {} of {n} variants: variant {i} ({}) needs {d:.2} s for its last wheelset to run {} m past the exit transition; fix: remove `duration`/`steps` (railsweep then derives the length) or give at least {:.1} s",
                    s as f64 * dt,
                    scan.short,
                    sweep.describe(i),
                    crate::scenario::curving::RUN_OUT,
                    (d * 10.0).ceil() / 10.0,
                )));
            }
            (s, how)
        }
        None => derive(&sweep, &scan)?,
    };
    if steps > MAX_STEPS {
        let shorten = if sweep.scenario.method == crate::sweep::Method::Ramp {
            "raise `scenario.ramp_rate` or `scenario.to_speed` (the ramp's runs last its hold and its fall at half the rate)"
        } else {
            "shorten `scenario.duration`"
        };
        return Err(UsageError(format!(
            "{file}: {steps} steps per variant exceed {MAX_STEPS} (time is f32(step) x h, exact only below 2^24 steps); {shorten}, raise `solver.time_step`, or split the run"
        )));
    }
    let run = Run::new(steps, sweep.scenario.threshold, sweep.scenario.disturbance);
    finish_plan(request, sweep, steps, length, run, invalid)
}

/// The plan of a scenario computed from the parameters alone (`linear_stability`):
/// no run length, no time-step check; every variant's parameters were checked when the
/// sweep was loaded.
fn plan_without_time_run(request: RunRequest, sweep: Sweep) -> Result<RunPlan, UsageError> {
    let kind = sweep.scenario.kind;
    if let Some(s) = request.steps {
        return Err(UsageError(format!(
            "--steps {s}: scenario kind \"{}\" in {} has no time run (it solves the eigenvalues of the linear model); drop --steps",
            kind.name(),
            request.sweep.display()
        )));
    }
    let run = Run::new(0, sweep.scenario.threshold, sweep.scenario.disturbance);
    finish_plan(request, sweep, 0, Length::NotATimeRun, run, HashMap::new())
}

/// The output folder, its occupant and the batch size: the part of a plan every
/// scenario shares.
fn finish_plan(
    request: RunRequest,
    sweep: Sweep,
    steps: u32,
    length: Length,
    run: Run,
    invalid: HashMap<u64, Invalid>,
) -> Result<RunPlan, UsageError> {
    let sweep_identity = crate::results::folder::sweep_identity(&request.sweep);
    let out_path = request.out.clone().unwrap_or_else(|| match request.shard {
        Some(sh) => {
            Path::new("results").join(format!("{}.shard-{}-of-{}", sweep.name, sh.index, sh.count))
        }
        None => Path::new("results").join(&sweep.name),
    });
    let out = OutDir::resolve(&out_path, &request.sweep)?;
    let occupant = out.occupant(&sweep_identity, request.force)?;
    let batch = request.batch.unwrap_or(DEFAULT_BATCH);
    // Railsweep before issue 7 left `.NAME.partial-PID/` folders on interruption:
    // report them (they cannot be resumed; they are the user's to remove).
    let old_prefix = format!(".{}.partial-", out.name);
    let mut notes = Vec::new();
    if let Ok(entries) = std::fs::read_dir(&out.parent) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(pid) = name.strip_prefix(&old_prefix) {
                if !pid.is_empty() && pid.chars().all(|c| c.is_ascii_digit()) {
                    notes.push(format!(
                        "{} was left by an interrupted run of an earlier railsweep version; it cannot be resumed: remove it when you no longer need it",
                        out.parent.join(&name).display()
                    ));
                }
            }
        }
    }
    Ok(RunPlan {
        request,
        sweep,
        sweep_identity,
        out,
        occupant,
        steps,
        length,
        run,
        batch,
        invalid,
        lock: None,
        start: Start::Fresh,
        notes,
    })
}

/// Every variant of `sweep` checked, in parallel (with `explicit` steps: counting the
/// variants that is too short for).
fn scan(sweep: &Sweep, explicit: Option<u32>) -> Scan {
    (0..sweep.len())
        .into_par_iter()
        .fold(Scan::default, |acc, i| {
            acc.add(i, check_variant(sweep, i), explicit)
        })
        .reduce(Scan::default, Scan::merge)
}

/// The derived run length (`run` without `duration`/`steps`): the steps the slowest
/// valid variant needs, or why there is none.
fn derive(sweep: &Sweep, scan: &Scan) -> Result<(u32, Length), UsageError> {
    let file = sweep.path.display();
    if let Some(i) = scan.unbounded {
        return Err(UsageError(format!(
            "{file}: cannot derive a run length: variant {i} ({}) has no bounded slowest period (zero conicity with a solid axle, or a zero stiffness); give `scenario.duration` in the sweep file",
            sweep.describe(i)
        )));
    }
    let Some((i, d, dt, s)) = scan.need else {
        return Err(UsageError(format!(
            "{file}: every variant is invalid; nothing to run"
        )));
    };
    let t = s as f64 * dt;
    // A ramp's length is what its settings ask for (the step count is checked later).
    let ramp = sweep.scenario.length() == LengthRule::Ramp;
    if t > MAX_DERIVED_DURATION && !ramp {
        return Err(UsageError(format!(
            "{file}: the derived run length is {t:.0} s (variant {i}, {}, moves that slowly), more than {MAX_DERIVED_DURATION:.0} s; give `scenario.duration` explicitly if you mean it, or narrow the axes",
            sweep.describe(i)
        )));
    }
    Ok((
        s,
        Length::Derived {
            index: i,
            min_duration: d,
        },
    ))
}

/// The run length `check` uses when the sweep gives none: the one `run` derives.
pub fn derived_steps(sweep: &Sweep) -> Result<u32, UsageError> {
    derive(sweep, &scan(sweep, None)).map(|(s, _)| s)
}

impl RunPlan {
    /// The parameters of variant `index` as the engine runs them: the sweep's, except
    /// that a variant refused for its control design ([`Invalid::Control`]) runs
    /// uncontrolled as the placeholder of its batch slot (its row is `invalid`).
    pub fn variant(&self, index: u64) -> Params {
        let mut p = self.sweep.variant(index);
        if self.invalid.get(&index) == Some(&Invalid::Control) {
            p.set(P::ControlKind, 0.0)
                .expect("control.kind = none is always valid");
        }
        p
    }

    /// The batch size when `--batch` was not given: the back end's preferred one. Call
    /// before [`RunPlan::take_folder`] (the batch size is part of what a resume must
    /// match).
    pub fn set_batch(&mut self, preferred: usize) {
        if self.request.batch.is_none() {
            self.batch = preferred.max(1);
        }
    }

    /// The variants this run computes: the whole grid, or its shard's slice.
    pub fn range(&self) -> std::ops::Range<u64> {
        match self.request.shard {
            Some(sh) => sh.range(self.sweep.len()),
            None => 0..self.sweep.len(),
        }
    }

    /// The batches of [`RunPlan::range`], in order: `batch` variants each, counted from
    /// the start of the range.
    pub fn batch_ranges(&self) -> impl Iterator<Item = std::ops::Range<u64>> + '_ {
        let r = self.range();
        let b = self.batch.max(1) as u64;
        (0..self.batches()).map(move |i| r.start + i * b..(r.start + (i + 1) * b).min(r.end))
    }

    /// Number of batches (of the shard's slice when sharded).
    pub fn batches(&self) -> u64 {
        let r = self.range();
        (r.end - r.start).div_ceil(self.batch as u64)
    }

    /// The fingerprint of what this run computes (same fingerprint: same bytes).
    pub fn fingerprint(&self) -> String {
        crate::results::manifest::fingerprint(self)
    }

    /// Locks the output folder and decides how the run starts; refuses (exit 2) when
    /// another run holds the folder, or when an earlier run's partial result is there
    /// and neither `--resume` nor `--force` says what to do with it.
    pub fn take_folder(&mut self) -> Result<(), UsageError> {
        let lock = self.out.lock()?;
        match self.decide() {
            Ok(start) => {
                self.start = start;
                self.lock = Some(lock);
                Ok(())
            }
            Err(e) => {
                lock.release_and_remove();
                Err(e)
            }
        }
    }

    fn decide(&mut self) -> Result<Start, UsageError> {
        let fp = self.fingerprint();
        let (resume, force) = (self.request.resume, self.request.force);
        let work = self.out.work.display().to_string();
        let cmd = format!("railsweep run {}", self.request.sweep.display());
        let discard = |plan: &mut RunPlan, note: String| -> Result<(), UsageError> {
            plan.out.discard_partial().map_err(|e| {
                UsageError(format!("cannot remove the partial result in {work}: {e}"))
            })?;
            plan.notes.push(note);
            Ok(())
        };
        // A partial result whose manifest cannot be read is refused, or with --force
        // discarded (the work folder is railsweep's own).
        let partial = match self.out.partial() {
            Err(e) if force => {
                discard(
                    self,
                    format!("--force: removed the partial result in {work}: {e}"),
                )?;
                None
            }
            other => other?,
        };
        match partial {
            None => {
                if self.out.staging().exists() {
                    discard(
                        self,
                        format!("removed an empty partial result (no batch finished) in {work}"),
                    )?;
                }
                if resume {
                    if let Occupant::Result(r) = &self.occupant {
                        if r.complete && r.fingerprint.as_deref() == Some(fp.as_str()) {
                            return Ok(Start::AlreadyComplete);
                        }
                    }
                    self.notes.push(
                        "--resume: no partial result to continue; starting from the first batch"
                            .into(),
                    );
                }
                Ok(Start::Fresh)
            }
            Some(p) if p.batches_done == 0 && !p.complete => {
                // Killed before its first batch finished: nothing worth keeping.
                discard(
                    self,
                    format!(
                        "removed the partial result of an earlier run (PID {}) that finished no batch, in {work}",
                        p.pid
                    ),
                )?;
                Ok(Start::Fresh)
            }
            Some(p) => {
                let what = format!(
                    "an earlier run (PID {}, started {}) left a partial result with {} of {} batches in {work}",
                    p.pid, p.started, p.batches_done, p.batches
                );
                if resume && p.fingerprint == fp {
                    return Ok(Start::Resume(p));
                }
                if resume && !force {
                    return Err(UsageError(format!(
                        "{what}, made with other settings (the sweep file, --steps, --batch, --skip-invalid or the railsweep build differ), so it cannot be continued; run with the settings it was made with, or discard it with --force"
                    )));
                }
                if force {
                    discard(self, format!("--force: discarded {what}"))?;
                    return Ok(Start::Fresh);
                }
                Err(UsageError(format!(
                    "{what}; continue it with `{cmd} --resume` (same settings), or discard it with `--force`"
                )))
            }
        }
    }
}
