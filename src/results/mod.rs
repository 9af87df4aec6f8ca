//! What a sweep produces: the result folder — `manifest.json` (what was run and how to
//! reproduce it, [`manifest`]), `variants.csv` (one row per variant: axis values, then
//! the scenario's metric columns, [`crate::scenario`]), one `.npy` array per column
//! shaped as the grid with `axes.json` ([`npy`]) and the maps (`maps/`, `index.html`; [`crate::map`]).
//!
//! A metric that does not exist for a variant is an empty cell, never a number: all
//! metrics of a diverged variant (its run left the physical bounds, what it recorded
//! on the way is not a result), every metric of an invalid one, the verdict of an
//! undetermined one. `status` and `reason` say why.
//!
//! The folder is written through a work folder next to it, batch by batch with a
//! checkpoint after each, and published atomically at the end ([`folder`]); an
//! interrupted run is continued with `--resume` and gives the same bytes.

pub mod folder;
pub mod manifest;
pub mod merge;
pub mod npy;

use crate::engine::{Backend, Started, VariantResult};
use crate::interrupt::Interrupted;
use crate::params::{format_value, Kind, Params};
use crate::physics::Vehicle;
use crate::plan::{RunPlan, Start};
use crate::scenario::{invalid_cells, STATUS_COL};
use crate::verdict::Status;
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The most characters of a column's figure label ([`Column::label`]): it runs along
/// a colour bar and stands in the title beside the sweep's name; four more than a
/// parameter's ([`crate::params::MAX_LABEL`]), which shares an axis with tick labels.
pub const MAX_COLUMN_LABEL: usize = 40;

/// One metric column of `variants.csv`.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// Header name.
    pub name: &'static str,
    /// The quantity as a figure names it (a map's title and colour bar, a line plot's
    /// y axis): lower case, with the papers' symbol where they give one, at most
    /// [`MAX_COLUMN_LABEL`] characters (`nonlinear critical speed V_B`,
    /// `largest derailment quotient Y/Q`).
    pub label: &'static str,
    /// Unit (`1` dimensionless, `-` text).
    pub unit: &'static str,
    /// What it is, and when it is empty.
    pub meaning: &'static str,
    /// The stretch of the run it is measured over: a map states it with its times
    /// (`over t = 14.75 to 19.67 s, the last quarter of the run`), and the independent
    /// `f64` history checks (`tests/it/metrics.rs`) recompute the column over it.
    pub over: Over,
}

/// The stretch of a run a [`Column`] is measured over ([`Column::over`]). The time
/// windows are the engine's (docs/scenarios.md): the metrics window is the last quarter
/// of the run ([`crate::engine::Run::window_start`]), the verdict windows are
/// [`crate::verdict::WINDOWS`] equal windows ending at the run's end, the first taking
/// the remainder steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Over {
    /// Not a quantity measured over part of a run: a parameter, a verdict, a limit, the
    /// result of a search over speed or of an eigenvalue problem, the time of an event.
    Nothing,
    /// Every step of the run (a largest value, a mean, a total).
    WholeRun,
    /// The metrics window: the last quarter of the run (peak, RMS).
    MetricsWindow,
    /// The last verdict window (an amplitude, a frequency).
    LastVerdictWindow,
    /// The last two verdict windows (the growth rate: the log ratio of their
    /// amplitudes over the window length).
    LastTwoVerdictWindows,
    /// The verdict windows whose amplitudes are kept, the last
    /// [`crate::physics::accumulators::KEPT_WINDOWS`] (the spread of the growth rates
    /// of their pairs).
    KeptVerdictWindows,
    /// Each wheelset's own steps on the circular arc of the curve (its steady-curve
    /// window; a time that differs between wheelsets and variants).
    SteadyCurve,
    /// The run's final state.
    End,
    /// Not measured on a run: from the eigenvalues of the linear model (docs/model.md
    /// §9), linearised about the centred equilibrium on tangent, smooth track, which
    /// leaves out the creep law's saturation, the flange, curves and irregularities
    /// ([`crate::stability::left_out`]) and holds a DCW clutch stuck where its stick
    /// torque is above 0. A map of such a column says so, with what of the sweep's
    /// settings the model leaves out.
    LinearModel,
}

/// One cell of a row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// No value: the metric does not exist for the variant.
    Empty,
    /// A number in the column's unit.
    Num(f64),
    /// A boolean.
    Bool(bool),
    /// A code.
    Text(&'static str),
}

impl Cell {
    /// A number, or empty.
    pub fn opt(x: Option<f64>) -> Cell {
        x.map_or(Cell::Empty, Cell::Num)
    }

    /// The CSV text (empty for [`Cell::Empty`]).
    pub fn csv(&self) -> String {
        match self {
            Cell::Empty => String::new(),
            Cell::Num(x) => format!("{x}"),
            Cell::Bool(b) => b.to_string(),
            Cell::Text(t) => t.to_string(),
        }
    }

    /// The value as a number (booleans 0/1; NaN when empty or text).
    pub fn number(&self) -> f64 {
        match self {
            Cell::Num(x) => *x,
            Cell::Bool(b) => *b as u8 as f64,
            Cell::Empty | Cell::Text(_) => f64::NAN,
        }
    }
}

/// Where a run stands (what the checkpoint manifest records).
#[derive(Clone, Debug, Default)]
pub struct Progress {
    /// Batches in `variants.csv`.
    pub batches_done: u64,
    /// Length of `variants.csv` after them [bytes].
    pub csv_bytes: u64,
    /// Length of `wheels.csv` after them [bytes] (0 for a scenario without per-wheel
    /// columns, which writes no such file).
    pub wheels_bytes: u64,
    /// Variants in it.
    pub variants_done: u64,
    /// Variants per status among them.
    pub counts: HashMap<Status, u64>,
    /// Unstable ones among them.
    pub unstable: u64,
    /// Back ends that computed them (one unless resumed elsewhere).
    pub backends: Vec<String>,
    /// When the run (its first part, when resumed) started, RFC 3339.
    pub started: String,
    /// When it finished; `None` while not complete.
    pub finished: Option<String>,
    /// Integration wall time over all parts [s].
    pub seconds: f64,
}

/// What a finished `run` produced.
#[derive(Clone, Debug)]
pub struct Summary {
    /// The result folder.
    pub dir: PathBuf,
    /// Variants in it.
    pub variants: u64,
    /// Variants per status.
    pub counts: HashMap<Status, u64>,
    /// Unstable ones.
    pub unstable: u64,
    /// Variants integrated by this process (fewer than `variants` when resumed).
    pub integrated: u64,
    /// Wall time of this process's integration [s].
    pub seconds: f64,
    /// The batch this process started from (0 unless resumed).
    pub first_batch: u64,
    /// Who drew the maps' cells (`the GPU (NAME)`, `the CPU`); `None` when no map was
    /// drawn.
    pub maps_drawn_by: Option<String>,
}

impl Summary {
    /// Variants with `status`.
    pub fn count(&self, status: Status) -> u64 {
        self.counts.get(&status).copied().unwrap_or(0)
    }
}

/// A run stopped by Ctrl-C or SIGTERM: the finished batches are in the work folder.
#[derive(Debug, thiserror::Error)]
#[error("{signal}: stopped after {batches_done} of {batches} batches; the finished batches are kept in {}", work.display())]
pub struct SweepInterrupted {
    /// The signal.
    pub signal: Interrupted,
    /// Batches kept.
    pub batches_done: u64,
    /// Batches in the sweep.
    pub batches: u64,
    /// The work folder holding them.
    pub work: PathBuf,
}

/// The file of the per-wheel columns ([`crate::scenario::WheelColumn`]), beside
/// `variants.csv`, row for row.
pub const WHEELS_CSV: &str = "wheels.csv";

/// An axis's name in the headers of the CSV files: `primary.kx [N/m]`.
pub(crate) fn axis_header(key: crate::params::P) -> String {
    let unit = match key.spec().kind {
        Kind::Real { unit, .. } => unit,
        Kind::Bool => "bool",
        Kind::Choice(_) => "choice",
    };
    format!("{} [{unit}]", key.key())
}

/// A column's name in the header of `variants.csv`: `growth_rate [1/s]`.
pub(crate) fn column_header(c: &Column) -> String {
    format!("{} [{}]", c.name, c.unit)
}

/// `index` and the axis columns of both CSV files' headers.
fn header_start(plan: &RunPlan) -> Vec<String> {
    let mut h = vec!["index".to_string()];
    h.extend(plan.sweep.axes.iter().map(|ax| axis_header(ax.key)));
    h
}

/// The header of `wheels.csv`: `index`, the axes, then each per-wheel column's slots,
/// `tgamma.ws1.left [N]`, … (`None` for a scenario without per-wheel columns).
pub(crate) fn wheels_header(plan: &RunPlan) -> Option<String> {
    let cols = plan.sweep.scenario.kind.wheel_columns();
    if cols.is_empty() {
        return None;
    }
    let mut h = header_start(plan);
    for c in cols {
        for k in 0..c.per.slots() {
            h.push(format!("{}.{} [{}]", c.name, c.per.slot_name(k), c.unit));
        }
    }
    Some(csv_text([h]))
}

fn header(plan: &RunPlan) -> String {
    let mut h = header_start(plan);
    h.extend(plan.sweep.scenario.kind.columns().iter().map(column_header));
    csv_text([h])
}

/// `records` as CSV text, one line each, as the `csv` crate writes them: a field with
/// a comma, a quote or a line break is quoted, any other (every number, code and
/// header railsweep writes today) is written as it is.
fn csv_text<R, F>(records: impl IntoIterator<Item = R>) -> String
where
    R: IntoIterator<Item = F>,
    F: AsRef<[u8]>,
{
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    for r in records {
        w.write_record(r).expect("writing to memory");
    }
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("UTF-8 fields")
}

/// Writes `bytes` to `path` through a temporary file in the same folder (see
/// [`crate::simulate::write_atomic`]).
pub use crate::simulate::write_atomic;

fn checkpoint(plan: &RunPlan, staging: &Path, prog: &Progress) -> Result<()> {
    let m = manifest::build(plan, prog);
    write_atomic(
        &staging.join("manifest.json"),
        serde_json::to_string_pretty(&m)?.as_bytes(),
    )
    .with_context(|| format!("writing the checkpoint {}", staging.display()))?;
    folder::sync_dir(staging);
    Ok(())
}

/// Progress recorded in a partial result's manifest.
fn progress_of(p: &folder::Partial) -> Progress {
    let m = &p.manifest;
    let counts = m
        .status_counts
        .iter()
        .filter_map(|(k, &n)| Some((Status::from_name(k)?, n)))
        .collect();
    let backends = m
        .run
        .backend
        .split("; ")
        .filter(|b| !b.is_empty())
        .map(String::from)
        .collect();
    Progress {
        batches_done: p.batches_done,
        csv_bytes: p.csv_bytes,
        wheels_bytes: p.wheels_bytes,
        variants_done: m.variants_done,
        unstable: m.unstable,
        counts,
        backends,
        started: p.started.clone(),
        finished: None,
        seconds: m.run.integration_seconds,
    }
}

/// A batch started and not yet written: its number, its variants and what computes
/// their rows.
struct Open {
    k: usize,
    range: std::ops::Range<u64>,
    job: Job,
}

/// One variant's cells: its `variants.csv` row and its `wheels.csv` row (empty for a
/// scenario without per-wheel columns).
pub type VariantCells = (Vec<Cell>, Vec<Cell>);

/// The computation of a batch's rows.
enum Job {
    /// On the engine: the variants' parameters and vehicles, and the started batch.
    Engine {
        params: Vec<Params>,
        vehicles: Vec<Vehicle<f32>>,
        started: Started,
    },
    /// Computed already (scenarios that run on the CPU from the parameters alone, and
    /// `critical_speed`'s searches; none has per-wheel columns).
    Ready(Vec<Vec<Cell>>),
}

/// The back end's name in results for a scenario computed on the CPU from the
/// parameters alone.
pub fn cpu_scenario_backend() -> String {
    format!(
        "cpu (rayon, {} threads, f64 eigenvalues)",
        rayon::current_num_threads()
    )
}

/// Variants of a CPU scenario computed between two interruption checks.
const CPU_CHUNK: usize = 256;

/// The rows of the variants `range` of a scenario computed on the CPU from the
/// parameters alone (rayon over the variants; an interruption is noticed within
/// [`CPU_CHUNK`] variants), reporting the variants done.
fn cpu_rows(
    plan: &RunPlan,
    range: &std::ops::Range<u64>,
    progress: &mut dyn FnMut(crate::engine::Progress),
) -> Result<Vec<Vec<Cell>>> {
    let sc = &plan.sweep.scenario;
    let kind = sc.kind;
    let crate::scenario::Compute::Parameters(cells) = kind.spec().compute else {
        anyhow::bail!("{} is not computed from the parameters alone", kind.name());
    };
    let mut out = Vec::with_capacity((range.end - range.start) as usize);
    let mut at = range.start;
    while at < range.end {
        crate::interrupt::check()?;
        let end = (at + CPU_CHUNK as u64).min(range.end);
        let chunk: Vec<Vec<Cell>> = (at..end)
            .into_par_iter()
            .map(|i| match plan.invalid.get(&i) {
                Some(why) => invalid_cells(kind, why.code()),
                None => cells(&plan.sweep.variant(i), sc),
            })
            .collect();
        out.extend(chunk);
        at = end;
        progress(crate::engine::Progress {
            done: at - plan.range().start,
            total: plan.range().end - plan.range().start,
        });
    }
    Ok(out)
}

/// The rows of an engine batch: the verdict and the accumulators' metrics of each
/// variant ([`engine_cells`]).
fn engine_rows(
    plan: &RunPlan,
    range: &std::ops::Range<u64>,
    res: &[VariantResult],
    vehicles: &[Vehicle<f32>],
    params: &[Params],
) -> Vec<VariantCells> {
    range
        .clone()
        .zip(res)
        .zip(vehicles.iter().zip(params))
        .map(|((i, r), (v, p))| engine_cells(plan, &plan.run, i, r, v, p))
        .collect()
}

/// The cells of variant `i` of `plan` (vehicle `v`, parameters `p`) from its result `r`
/// of `run`: the scenario's cells of one run ([`crate::scenario::Compute::OneRun`]), or
/// an invalid row; and its per-wheel cells (all empty when invalid).
pub(crate) fn engine_cells(
    plan: &RunPlan,
    run: &crate::engine::Run,
    i: u64,
    r: &VariantResult,
    v: &Vehicle<f32>,
    p: &Params,
) -> VariantCells {
    let sc = &plan.sweep.scenario;
    match (plan.invalid.get(&i), sc.kind.spec().compute) {
        (Some(why), _) => (
            invalid_cells(sc.kind, why.code()),
            vec![Cell::Empty; sc.kind.wheel_cells()],
        ),
        (None, crate::scenario::Compute::OneRun(cells)) => cells(sc, run, r, v.config, p),
        (None, _) => unreachable!("{} is not one engine run per variant", sc.kind.name()),
    }
}

/// The CSV text of one finished batch (the variants `range`, their `cells`) for
/// `variants.csv` and for `wheels.csv` (empty without per-wheel columns), counting each
/// row's status into `prog`.
fn rows(
    plan: &RunPlan,
    range: &std::ops::Range<u64>,
    cells: &[VariantCells],
    prog: &mut Progress,
) -> (String, String) {
    let with_wheels = !plan.sweep.scenario.kind.wheel_columns().is_empty();
    let mut records = Vec::with_capacity(cells.len());
    let mut wheel_records = Vec::new();
    for (i, (row, wheel_row)) in range.clone().zip(cells) {
        records.push(record(plan, i, row));
        if with_wheels {
            wheel_records.push(record(plan, i, wheel_row));
        }
        if let Cell::Text(s) = row[STATUS_COL] {
            let s = Status::from_name(s).expect("a status name");
            *prog.counts.entry(s).or_insert(0) += 1;
            prog.unstable += s.unstable().unwrap_or(false) as u64;
        }
    }
    let wheels = if with_wheels {
        csv_text(wheel_records)
    } else {
        String::new()
    };
    (csv_text(records), wheels)
}

/// Appends variant `i`'s line of `variants.csv` (index, axis values, `row`) to `text`.
pub(crate) fn push_row(text: &mut String, plan: &RunPlan, i: u64, row: &[Cell]) {
    text.push_str(&csv_text([record(plan, i, row)]));
}

/// Variant `i`'s record of a result CSV file: its index, its axis values, `row`.
fn record(plan: &RunPlan, i: u64, row: &[Cell]) -> Vec<String> {
    let mut r = Vec::with_capacity(1 + plan.sweep.axes.len() + row.len());
    r.push(i.to_string());
    for (ax, v) in plan.sweep.axes.iter().zip(plan.sweep.point(i)) {
        r.push(match ax.key.spec().kind {
            Kind::Real { .. } => format!("{v}"),
            _ => format_value(ax.key, v),
        });
    }
    r.extend(row.iter().map(Cell::csv));
    r
}

/// The header line of `variants.csv` for `plan`.
pub(crate) fn header_line(plan: &RunPlan) -> String {
    header(plan)
}

/// Runs `plan` (its folder taken, [`RunPlan::take_folder`]) on `backend`: every batch
/// not yet in the work folder, a checkpoint after each, then the map, the final
/// manifest and the publication. On an error or an interruption the finished batches
/// stay in the work folder for `--resume`.
pub fn run_sweep(
    plan: &mut RunPlan,
    backend: &mut dyn Backend,
    progress: &mut dyn FnMut(crate::engine::Progress),
) -> Result<Summary> {
    let lock = plan
        .lock
        .take()
        .context("run_sweep needs the output folder locked (RunPlan::take_folder)")?;
    let time_domain = plan.sweep.scenario.kind.time_domain();
    let name = if time_domain {
        backend.name()
    } else {
        cpu_scenario_backend()
    };
    let (mut files, mut prog, first_batch) = BatchFiles::open(plan, name)?;
    let work = plan.out.work.clone();
    let batches_total = plan.batches();
    let kept = |e: anyhow::Error, done: u64| -> anyhow::Error {
        match e.downcast::<Interrupted>() {
            Ok(signal) => SweepInterrupted {
                signal,
                batches_done: done,
                batches: batches_total,
                work: work.clone(),
            }
            .into(),
            Err(e) => e.context(format!(
                "{done} of {batches_total} batches are kept in {}; `--resume` continues from there",
                work.display()
            )),
        }
    };
    let integrated_before = prog.variants_done;
    let seconds_before = prog.seconds;
    let start = std::time::Instant::now();
    let batch_ranges: Vec<_> = plan.batch_ranges().collect();
    // Batch k + 1 is started (uploaded and queued on a GPU) before batch k's rows are
    // written, so that the device computes while the host writes; a batch's rows reach
    // the files and the checkpoint only once it is finished, in order.
    let mut pending: Option<Open> = None;
    let mut todo = batch_ranges.iter().enumerate().skip(first_batch as usize);
    loop {
        let started = match todo.next() {
            Some((k, range)) => {
                let job = crate::interrupt::check()
                    .map_err(anyhow::Error::from)
                    .and_then(|()| start_batch(plan, range, backend, progress))
                    .map_err(|e| kept(e, prog.batches_done))?;
                Some(Open {
                    k,
                    range: range.clone(),
                    job,
                })
            }
            None => None,
        };
        if let Some(open) = std::mem::replace(&mut pending, started) {
            let range = open.range.clone();
            let cells = finish_batch(plan, open.job, &range, backend, progress)
                .map_err(|e| kept(e, prog.batches_done))?;
            files.append(plan, &range, &cells, &mut prog)?;
            prog.batches_done = open.k as u64 + 1;
            prog.variants_done += range.end - range.start;
            prog.seconds = seconds_before + start.elapsed().as_secs_f64();
            checkpoint(plan, &files.staging, &prog)?;
        }
        if pending.is_none() {
            break;
        }
    }
    drop(files);
    let seconds = start.elapsed().as_secs_f64();
    // The maps are drawn where the values were computed: on the back end's GPU for a
    // time-domain scenario (the others compute on the CPU whatever the back end).
    let maps_drawn_by = finish(
        plan,
        &mut prog,
        lock,
        backend.device().filter(|_| time_domain),
    )?;
    Ok(Summary {
        maps_drawn_by,
        dir: plan.out.given.clone(),
        variants: plan.range().end - plan.range().start,
        counts: prog.counts.clone(),
        unstable: prog.unstable,
        integrated: prog.variants_done - integrated_before,
        seconds,
        first_batch,
    })
}

/// The result's CSV files in the work folder, open for appending finished batches.
struct BatchFiles {
    staging: PathBuf,
    csv: std::io::BufWriter<std::fs::File>,
    /// `wheels.csv`, for a scenario with per-wheel columns.
    wheels: Option<std::io::BufWriter<std::fs::File>>,
}

impl BatchFiles {
    /// Creates the files with their headers (a fresh run) or cuts them back to the
    /// last checkpoint's lengths (a resumed one: whatever part of the interrupted batch
    /// reached them is dropped); the progress so far and the first batch to run. `name`
    /// is the back end computing this part.
    fn open(plan: &RunPlan, name: String) -> Result<(BatchFiles, Progress, u64)> {
        let staging = plan.out.staging();
        let csv_path = staging.join("variants.csv");
        let wheels_path = staging.join(WHEELS_CSV);
        let wheels_header = wheels_header(plan);
        let (prog, first_batch) = match &plan.start {
            Start::AlreadyComplete => anyhow::bail!("nothing to run: the result is complete"),
            Start::Fresh => {
                std::fs::create_dir_all(&staging)
                    .with_context(|| format!("creating {}", staging.display()))?;
                let h = header(plan);
                std::fs::write(&csv_path, &h)
                    .with_context(|| format!("creating {}", csv_path.display()))?;
                let wh = wheels_header.clone().unwrap_or_default();
                if !wh.is_empty() {
                    std::fs::write(&wheels_path, &wh)
                        .with_context(|| format!("creating {}", wheels_path.display()))?;
                }
                let prog = Progress {
                    csv_bytes: h.len() as u64,
                    wheels_bytes: wh.len() as u64,
                    backends: vec![name],
                    started: manifest::now(),
                    ..Default::default()
                };
                checkpoint(plan, &staging, &prog)?;
                (prog, 0)
            }
            Start::Resume(p) => {
                let mut prog = progress_of(p);
                if !prog.backends.contains(&name) {
                    prog.backends.push(name);
                }
                cut_back(&csv_path, p.csv_bytes)?;
                if wheels_header.is_some() {
                    cut_back(&wheels_path, p.wheels_bytes)?;
                }
                (prog, p.batches_done)
            }
        };
        let append = |path: &Path| -> Result<_> {
            Ok(std::io::BufWriter::new(
                std::fs::OpenOptions::new()
                    .append(true)
                    .open(path)
                    .with_context(|| format!("opening {}", path.display()))?,
            ))
        };
        let files = BatchFiles {
            csv: append(&csv_path)?,
            wheels: match wheels_header {
                Some(_) => Some(append(&wheels_path)?),
                None => None,
            },
            staging,
        };
        Ok((files, prog, first_batch))
    }

    /// Appends a finished batch's rows (the variants `range`, their `cells`), both files
    /// on the disk before the checkpoint that counts them; counts the rows into `prog`.
    fn append(
        &mut self,
        plan: &RunPlan,
        range: &std::ops::Range<u64>,
        cells: &[VariantCells],
        prog: &mut Progress,
    ) -> Result<()> {
        let (text, wheels_text) = rows(plan, range, cells, prog);
        if let Some(w) = self.wheels.as_mut() {
            w.write_all(wheels_text.as_bytes())?;
            w.flush()?;
            w.get_ref().sync_data()?;
            prog.wheels_bytes += wheels_text.len() as u64;
        }
        self.csv.write_all(text.as_bytes())?;
        self.csv.flush()?;
        self.csv.get_ref().sync_data()?;
        prog.csv_bytes += text.len() as u64;
        Ok(())
    }
}

/// Cuts the file at `path` back to `len` bytes, on the disk.
fn cut_back(path: &Path, len: u64) -> Result<()> {
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))?;
    f.set_len(len)?;
    f.sync_all()?;
    Ok(())
}

/// Starts the batch of the variants `range` the way the scenario computes
/// ([`crate::scenario::Compute`]): queued on the engine (one run per variant), or
/// computed to its rows here (a search over speed on the engine, or the parameters
/// alone on the CPU), reporting progress over this run's part of the grid.
fn start_batch(
    plan: &RunPlan,
    range: &std::ops::Range<u64>,
    backend: &mut dyn Backend,
    progress: &mut dyn FnMut(crate::engine::Progress),
) -> Result<Job> {
    use crate::scenario::Compute;
    let first = plan.range().start;
    Ok(match plan.sweep.scenario.kind.spec().compute {
        Compute::Search { rows, .. } => {
            let done_before = range.start - first;
            let total = plan.range().end - first;
            Job::Ready(rows(plan, range, backend, &mut |p| {
                progress(crate::engine::Progress {
                    done: done_before + p.done.min(range.end - range.start),
                    total,
                })
            })?)
        }
        Compute::OneRun(_) => {
            let params: Vec<_> = range.clone().map(|i| plan.variant(i)).collect();
            let vehicles = params
                .iter()
                .map(Vehicle::<f32>::from_params)
                .collect::<Result<Vec<_>, _>>()?;
            let started = backend.start(
                &vehicles,
                &plan.run,
                &mut engine_progress(plan, range, progress),
            )?;
            Job::Engine {
                params,
                vehicles,
                started,
            }
        }
        Compute::Parameters(_) => Job::Ready(cpu_rows(plan, range, progress)?),
    })
}

/// The cells of a started batch (the variants `range`), waiting for the engine where it
/// computes them.
fn finish_batch(
    plan: &RunPlan,
    job: Job,
    range: &std::ops::Range<u64>,
    backend: &mut dyn Backend,
    progress: &mut dyn FnMut(crate::engine::Progress),
) -> Result<Vec<VariantCells>> {
    Ok(match job {
        Job::Engine {
            params,
            vehicles,
            started,
        } => {
            let res = backend.finish(started, &mut engine_progress(plan, range, progress))?;
            engine_rows(plan, range, &res, &vehicles, &params)
        }
        Job::Ready(cells) => cells.into_iter().map(|c| (c, Vec::new())).collect(),
    })
}

/// The engine's progress within the batch `range` (its variant-steps) as progress over
/// this run's part of the grid.
fn engine_progress<'a>(
    plan: &RunPlan,
    range: &std::ops::Range<u64>,
    progress: &'a mut dyn FnMut(crate::engine::Progress),
) -> impl FnMut(crate::engine::Progress) + 'a {
    let first = plan.range().start;
    let done_before = (range.start - first) * plan.steps as u64;
    let total = (plan.range().end - first) * plan.steps as u64;
    move |p| {
        progress(crate::engine::Progress {
            done: done_before + p.done,
            total,
        })
    }
}

/// Completes the result in the work folder whose `variants.csv` holds every row: the
/// counts from the file itself (fresh, resumed and merged runs alike), the arrays and
/// the map (not for a shard: they are the whole grid's), the final manifest, and the
/// atomic publication.
///
/// The maps' cells are drawn on `device` when one is given (the GPU the values were
/// computed on; the CPU when it fails), else on the CPU; returns who drew them, `None`
/// when the maps were not all drawn (a shard has none; an error is reported, not
/// returned).
pub(crate) fn finish(
    plan: &RunPlan,
    prog: &mut Progress,
    lock: folder::Lock,
    device: Option<&crate::engine::gpu::GpuContext>,
) -> Result<Option<String>> {
    let staging = plan.out.staging();
    let csv_path = staging.join("variants.csv");
    let scan = scan_csv(plan, &csv_path)?;
    prog.counts = scan.counts;
    prog.unstable = scan.unstable;
    let wheels = staging.join(WHEELS_CSV);
    let kind = plan.sweep.scenario.kind;
    let mut painter = None;
    if wheels_header(plan).is_some() {
        let rows = for_each_row_of(plan, &wheels, kind.wheel_cells(), |_, _| Ok(()))?;
        let want = plan.range().end - plan.range().start;
        anyhow::ensure!(
            rows == want,
            "{}: {rows} rows for {want} variants",
            wheels.display(),
        );
    }
    if plan.request.shard.is_none() {
        npy::write(plan, &csv_path, &scan.widths, &staging.join(npy::FOLDER))?;
        // The maps (`maps/`, `index.html`). A map that cannot be drawn is reported,
        // not fatal: the results are complete, and `railsweep render` redraws them.
        let m = manifest::build(plan, prog);
        let specs = crate::map::maps_of(&plan.sweep);
        let set = crate::map::MapSet {
            dir: &staging,
            sweep: &plan.sweep,
            specs: &specs,
            only: None,
            size: crate::map::DEFAULT_SIZE,
            prov: &crate::map::Provenance::of(&m),
            summary: &crate::map::summary_of(&m),
        };
        match crate::map::write_all_on(&set, device, true) {
            Ok((written, by)) => painter = (!written.is_empty()).then_some(by),
            Err(e) => eprintln!("railsweep: the maps were not all drawn: {e:#} (the results are complete; redraw with `railsweep render {}`)", plan.out.path.display()),
        }
    }
    prog.finished = Some(manifest::now());
    checkpoint(plan, &staging, prog)?;
    plan.out.publish(lock, &plan.sweep_identity)?;
    Ok(painter)
}

/// Publishes a finished partial result that missed its publication (`--resume` after a
/// kill between the last checkpoint and the swap).
pub fn publish_finished(plan: &mut RunPlan) -> Result<()> {
    let lock = plan
        .lock
        .take()
        .context("publish_finished needs the output folder locked")?;
    plan.out.publish(lock, &plan.sweep_identity)
}

struct Scan {
    counts: HashMap<Status, u64>,
    unstable: u64,
    /// Longest text of each metric column (for the `.npy` string arrays).
    widths: Vec<usize>,
}

/// Reads `variants.csv` back: the status counts and the width of each text column; checks that row k is variant k, for every variant.
fn scan_csv(plan: &RunPlan, path: &Path) -> Result<Scan> {
    let kind = plan.sweep.scenario.kind;
    let n_cols = kind.columns().len();
    let mut scan = Scan {
        counts: HashMap::new(),
        unstable: 0,
        widths: vec![0; n_cols],
    };
    let rows = for_each_row(plan, path, |_, cells| {
        let status = Status::from_name(cells[STATUS_COL]).ok_or("an unknown status")?;
        *scan.counts.entry(status).or_insert(0) += 1;
        scan.unstable += status.unstable().unwrap_or(false) as u64;
        for (w, c) in scan.widths.iter_mut().zip(cells) {
            *w = (*w).max(c.chars().count());
        }
        Ok(())
    })?;
    let want = plan.range().end - plan.range().start;
    anyhow::ensure!(
        rows == want,
        "{}: {rows} rows for {want} variants",
        path.display(),
    );
    Ok(scan)
}

/// Calls `f` with the index and the metric cells (as text) of every row of
/// `variants.csv` in file order, checking that row k is variant k and that each row
/// has every column; returns the number of rows.
fn for_each_row(
    plan: &RunPlan,
    path: &Path,
    f: impl FnMut(u64, &[&str]) -> Result<(), &'static str>,
) -> Result<u64> {
    for_each_row_of(plan, path, plan.sweep.scenario.kind.columns().len(), f)
}

/// [`for_each_row`] over a CSV file of the result with `n_cols` cells after the index
/// and the axes (`wheels.csv`: [`crate::scenario::ScenarioKind::wheel_cells`]).
fn for_each_row_of(
    plan: &RunPlan,
    path: &Path,
    n_cols: usize,
    mut f: impl FnMut(u64, &[&str]) -> Result<(), &'static str>,
) -> Result<u64> {
    let n_axes = plan.sweep.axes.len();
    let file = std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(std::io::BufReader::new(file));
    let first = plan.range().start;
    let mut rows = 0u64;
    let mut rec = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut rec) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => anyhow::bail!("{}: malformed row: {e}", path.display()),
        }
        let line = rec.position().map_or(0, |p| p.line());
        let bad = |why: &str| anyhow::anyhow!("{}:{line}: malformed row: {why}", path.display());
        let cols: Vec<&str> = rec.iter().collect();
        let index: u64 = cols
            .first()
            .and_then(|c| c.parse().ok())
            .ok_or_else(|| bad("no index"))?;
        if index != first + rows {
            return Err(bad(&format!(
                "row {rows} holds variant {index}, not {}",
                first + rows
            )));
        }
        if cols.len() != 1 + n_axes + n_cols {
            return Err(bad(&format!(
                "{} cells where the header has {}",
                cols.len(),
                1 + n_axes + n_cols
            )));
        }
        f(index, &cols[1 + n_axes..]).map_err(bad)?;
        rows += 1;
    }
    Ok(rows)
}
