//! What a sweep produces: the per-variant columns derived from the accumulators and the
//! verdict, and the result folder — `manifest.json` (what was run and how to reproduce
//! it, [`manifest`]), `variants.csv` (one row per variant: axis values, then the
//! columns of [`COLUMNS`]) and `map.png` (the first two axes).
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

use crate::engine::{Backend, Run, Started, VariantResult};
use crate::interrupt::Interrupted;
use crate::params::{format_value, Kind, Params, P};
use crate::physics::accumulators::flat;
use crate::physics::Vehicle;
use crate::plan::{RunPlan, Start};
use crate::render::{Colormap, HeatAxis, Heatmap};
use crate::verdict::{self, Judgement, Status};
use anyhow::{Context, Result};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One metric column of `variants.csv`.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// Header name.
    pub name: &'static str,
    /// Unit (`1` dimensionless, `-` text).
    pub unit: &'static str,
    /// What it is, and when it is empty.
    pub meaning: &'static str,
}

/// The metric columns, after `index` and the axis columns.
pub const COLUMNS: &[Column] = &[
    Column {
        name: "status",
        unit: "-",
        meaning: "decaying | limit_cycle | growing | diverged | undetermined | invalid: the verdict from the growth of the oscillation amplitude over the verdict windows (docs/reliability.md)",
    },
    Column {
        name: "reason",
        unit: "-",
        meaning: "why a variant is invalid or undetermined (a code); empty otherwise",
    },
    Column {
        name: "unstable",
        unit: "bool",
        meaning: "growing, limit_cycle or diverged; empty when undetermined or invalid",
    },
    Column {
        name: "growth_rate",
        unit: "1/s",
        meaning: "growth rate of the oscillation amplitude over the last two verdict windows, ln(A7/A6)/T_w (the time-domain max Re(lambda)); empty when diverged or an amplitude is 0",
    },
    Column {
        name: "amplitude",
        unit: "m",
        meaning: "oscillation amplitude in the last verdict window: half the peak-to-peak lateral displacement, largest over the wheelsets (a limit cycle's amplitude); empty when diverged",
    },
    Column {
        name: "frequency",
        unit: "Hz",
        meaning: "frequency of wheelset 1's lateral motion in the last verdict window, from the sign changes of its velocity; empty when diverged or without oscillation",
    },
    Column {
        name: "diverged_at",
        unit: "s",
        meaning: "time at which the run left solver.max_lateral or became non-finite; empty when it did not",
    },
    Column {
        name: "peak_y",
        unit: "m",
        meaning: "largest peak |y| over the metrics window (the last quarter), over the wheelsets; empty when diverged",
    },
    Column {
        name: "rms_y",
        unit: "m",
        meaning: "largest RMS y over the metrics window, over the wheelsets; empty when diverged",
    },
    Column {
        name: "max_q",
        unit: "N",
        meaning: "largest lateral rail force on any wheel (creep + flange); empty when diverged",
    },
    Column {
        name: "max_qp",
        unit: "1",
        meaning: "largest derailment quotient Y/Q of any wheel: its lateral rail force over its vertical load, the static W/2 shifted by the quasi-static load transfer of curves (vehicle.cg_height; none when 0); empty when diverged",
    },
    Column {
        name: "frictional_power",
        unit: "W",
        meaning: "mean frictional power of all wheels over the run; empty when diverged",
    },
    Column {
        name: "max_dw",
        unit: "rad/s",
        meaning: "largest |omega_L - omega_R| of any wheelset (0 for solid axles); empty when diverged",
    },
    Column {
        name: "t_cross",
        unit: "s",
        meaning: "time of the last crossing of the threshold by max |y| (-1: never crossed); empty when diverged",
    },
    Column {
        name: "max_unloading",
        unit: "1",
        meaning: "largest quasi-static wheel-load reduction dQ/Q0 = 1 - Q/(W/2) of any wheel in curves (cant deficiency and body roll: vehicle.cg_height, vehicle.roll_flexibility; 0 without load transfer); empty when diverged",
    },
    Column {
        name: "equivalent_conicity",
        unit: "1",
        meaning: "the variant's equivalent conicity: on the cone the conicity it runs with (wheel.conicity, or EN 15302 from the profiles at wheel.conicity_amplitude); with contact.geometry = profiles the profile pair's EN 15302 value at wheel.conicity_amplitude, 3 mm when that is 0; a property of the parameters, given for diverged variants too; empty where the profiles give none",
    },
];

/// Position of the `status` column among [`COLUMNS`].
const STATUS_COL: usize = 0;
/// Position of the `peak_y` column among [`COLUMNS`].
const PEAK_COL: usize = 7;
/// Position of the `equivalent_conicity` column among [`COLUMNS`].
const CONICITY_COL: usize = 15;
const _: () = assert!(COLUMNS.len() == 16);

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
    fn opt(x: Option<f64>) -> Cell {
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

/// The cells of an invalid variant: its status and reason, nothing else.
pub fn invalid_cells(reason: &'static str) -> Vec<Cell> {
    let mut cells = vec![Cell::Empty; COLUMNS.len()];
    cells[STATUS_COL] = Cell::Text(Status::Invalid.name());
    cells[1] = Cell::Text(reason);
    cells
}

/// The metric cells of one variant, in [`COLUMNS`] order, from its result of `run`
/// (`n_ws` wheelsets, time step `dt`), its verdict `j` and its parameters `p` (the
/// columns that are properties of the parameters).
pub fn cells(
    r: &VariantResult,
    j: &Judgement,
    run: &Run,
    n_ws: usize,
    dt: f64,
    p: &Params,
) -> Vec<Cell> {
    let conicity = Cell::opt(crate::physics::vehicle::equivalent_conicity(p));
    let status = Cell::Text(j.status.name());
    let reason = j.reason.map_or(Cell::Empty, Cell::Text);
    let unstable = j.status.unstable().map_or(Cell::Empty, Cell::Bool);
    if r.diverged {
        let mut c = vec![Cell::Empty; COLUMNS.len()];
        c[STATUS_COL] = status;
        c[2] = unstable;
        c[6] = Cell::Num(r.diverged_step as f64 * dt);
        c[CONICITY_COL] = conicity;
        return c;
    }
    let a = |k: usize| r.accum[k] as f64;
    let over = |base: usize| (0..n_ws).map(|i| a(base + i)).fold(0.0, f64::max);
    let n_window = a(flat::N_WINDOW);
    let rms = (n_window > 0.0).then(|| {
        (0..n_ws)
            .map(|i| (a(flat::SUMSQ_Y + i) / n_window).sqrt())
            .fold(0.0, f64::max)
    });
    let energy: f64 = (0..n_ws)
        .map(|i| a(flat::ENERGY_L + i) + a(flat::ENERGY_R + i))
        .sum();
    let seconds = run.steps as f64 * dt;
    vec![
        status,
        reason,
        unstable,
        Cell::opt(j.growth_rate),
        Cell::opt(j.amplitude),
        Cell::opt(j.frequency),
        Cell::Empty,
        Cell::Num(over(flat::PEAK_Y)),
        Cell::opt(rms),
        Cell::Num(over(flat::MAX_Q)),
        Cell::Num(over(flat::MAX_QP)),
        Cell::opt((seconds > 0.0).then(|| energy / seconds)),
        Cell::Num(over(flat::MAX_DW)),
        Cell::Num(a(flat::T_CROSS)),
        Cell::Num(over(flat::MAX_UNLOAD)),
        conicity,
    ]
}

/// Where a run stands (what the checkpoint manifest records).
#[derive(Clone, Debug, Default)]
pub struct Progress {
    /// Batches in `variants.csv`.
    pub batches_done: u64,
    /// Length of `variants.csv` after them [bytes].
    pub csv_bytes: u64,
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

fn header(plan: &RunPlan) -> String {
    let mut h = vec!["index".to_string()];
    for ax in &plan.sweep.axes {
        let unit = match ax.key.spec().kind {
            Kind::Real { unit, .. } => unit,
            Kind::Bool => "bool",
            Kind::Choice(_) => "choice",
        };
        h.push(format!("{} [{unit}]", ax.key.key()));
    }
    for c in COLUMNS {
        h.push(format!("{} [{}]", c.name, c.unit));
    }
    h.join(",") + "\n"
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
    let mut counts = HashMap::new();
    if let Some(c) = m.get("status_counts").and_then(|c| c.as_object()) {
        for (k, v) in c {
            if let (Some(s), Some(n)) = (Status::from_name(k), v.as_u64()) {
                counts.insert(s, n);
            }
        }
    }
    let backends = m
        .get("backend")
        .and_then(|b| b.as_str())
        .map(|b| b.split("; ").map(String::from).collect())
        .unwrap_or_default();
    Progress {
        batches_done: p.batches_done,
        csv_bytes: p.csv_bytes,
        variants_done: m.get("variants_done").and_then(|v| v.as_u64()).unwrap_or(0),
        unstable: m.get("unstable").and_then(|v| v.as_u64()).unwrap_or(0),
        counts,
        backends,
        started: p.started.clone(),
        finished: None,
        seconds: m
            .get("integration_seconds")
            .and_then(|v| v.as_f64())
            .unwrap_or(0.0),
    }
}

/// A batch started on the back end and not yet written: its number, its variants,
/// their parameters and vehicles.
struct Open {
    k: usize,
    range: std::ops::Range<u64>,
    params: Vec<Params>,
    vehicles: Vec<Vehicle<f32>>,
    started: Started,
}

/// The CSV rows of one finished batch (the variants `range`), counting each row's
/// status into `prog`.
fn rows(
    plan: &RunPlan,
    range: &std::ops::Range<u64>,
    res: &[crate::engine::VariantResult],
    vehicles: &[Vehicle<f32>],
    params: &[Params],
    prog: &mut Progress,
) -> String {
    let mut text = String::new();
    for ((i, r), (v, p)) in range.clone().zip(res).zip(vehicles.iter().zip(params)) {
        let dt = p.get(P::TimeStep);
        let row = match plan.invalid.get(&i) {
            Some(why) => invalid_cells(why.code()),
            None => {
                let j = verdict::judge(r, &plan.run, dt, plan.sweep.scenario.growth_tolerance);
                cells(r, &j, &plan.run, v.config.n_ws(), dt, p)
            }
        };
        text.push_str(&i.to_string());
        for (ax, &c) in plan.sweep.axes.iter().zip(&plan.sweep.coords(i)) {
            text.push(',');
            text.push_str(&match ax.key.spec().kind {
                Kind::Real { .. } => format!("{}", ax.values[c]),
                _ => format_value(ax.key, ax.values[c]),
            });
        }
        for c in &row {
            text.push(',');
            text.push_str(&c.csv());
        }
        text.push('\n');
        if let Cell::Text(s) = row[STATUS_COL] {
            let s = Status::from_name(s).expect("a status name");
            *prog.counts.entry(s).or_insert(0) += 1;
            prog.unstable += s.unstable().unwrap_or(false) as u64;
        }
    }
    text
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
    let staging = plan.out.staging();
    let csv_path = staging.join("variants.csv");
    let name = backend.name();
    let (mut prog, first_batch) = match &plan.start {
        Start::AlreadyComplete => anyhow::bail!("nothing to run: the result is complete"),
        Start::Fresh => {
            std::fs::create_dir_all(&staging)
                .with_context(|| format!("creating {}", staging.display()))?;
            let h = header(plan);
            std::fs::write(&csv_path, &h)
                .with_context(|| format!("creating {}", csv_path.display()))?;
            let prog = Progress {
                csv_bytes: h.len() as u64,
                backends: vec![name.clone()],
                started: manifest::now(),
                ..Default::default()
            };
            checkpoint(plan, &staging, &prog)?;
            (prog, 0)
        }
        Start::Resume(p) => {
            let mut prog = progress_of(p);
            if !prog.backends.contains(&name) {
                prog.backends.push(name.clone());
            }
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(&csv_path)
                .with_context(|| format!("opening {}", csv_path.display()))?;
            // Drop whatever part of the interrupted batch reached the file.
            f.set_len(p.csv_bytes)?;
            f.sync_all()?;
            (prog, p.batches_done)
        }
    };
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
    let total_steps = plan.sweep.len() * plan.steps as u64;
    let batch_ranges: Vec<_> = plan.sweep.batches(plan.batch).collect();
    {
        let mut csv = std::io::BufWriter::new(
            std::fs::OpenOptions::new()
                .append(true)
                .open(&csv_path)
                .with_context(|| format!("opening {}", csv_path.display()))?,
        );
        // Batch k + 1 is started (uploaded and queued on a GPU) before batch k's rows
        // are written, so that the device computes while the host writes; a batch's
        // rows reach the file and the checkpoint only once it is finished, in order.
        let mut pending: Option<Open> = None;
        let mut todo = batch_ranges.iter().enumerate().skip(first_batch as usize);
        loop {
            let next = todo.next();
            let started = match next {
                Some((k, range)) => {
                    if let Err(e) = crate::interrupt::check() {
                        return Err(kept(e.into(), prog.batches_done));
                    }
                    let params: Vec<_> = range.clone().map(|i| plan.sweep.variant(i)).collect();
                    let vehicles = params
                        .iter()
                        .map(Vehicle::<f32>::from_params)
                        .collect::<Result<Vec<_>, _>>()?;
                    let done_before = range.start * plan.steps as u64;
                    let started = backend
                        .start(&vehicles, &plan.run, &mut |p| {
                            progress(crate::engine::Progress {
                                done: done_before + p.done,
                                total: total_steps,
                            })
                        })
                        .map_err(|e| kept(e, prog.batches_done))?;
                    Some(Open {
                        k,
                        range: range.clone(),
                        params,
                        vehicles,
                        started,
                    })
                }
                None => None,
            };
            if let Some(Open {
                k,
                range,
                params,
                vehicles,
                started,
            }) = std::mem::replace(&mut pending, started)
            {
                let done_before = range.start * plan.steps as u64;
                let res = backend
                    .finish(started, &mut |p| {
                        progress(crate::engine::Progress {
                            done: done_before + p.done,
                            total: total_steps,
                        })
                    })
                    .map_err(|e| kept(e, prog.batches_done))?;
                let text = rows(plan, &range, &res, &vehicles, &params, &mut prog);
                csv.write_all(text.as_bytes())?;
                csv.flush()?;
                csv.get_ref().sync_data()?;
                prog.csv_bytes += text.len() as u64;
                prog.batches_done = k as u64 + 1;
                prog.variants_done += range.end - range.start;
                prog.seconds = seconds_before + start.elapsed().as_secs_f64();
                checkpoint(plan, &staging, &prog)?;
            }
            if pending.is_none() {
                break;
            }
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    // The map and the counts from the file itself (fresh and resumed runs alike).
    let scan = scan_csv(plan, &csv_path)?;
    prog.counts = scan.counts;
    prog.unstable = scan.unstable;
    render_map(plan, scan.map, scan.flags, &staging.join("map.png"))?;
    prog.finished = Some(manifest::now());
    checkpoint(plan, &staging, &prog)?;
    plan.out.publish(lock, &plan.sweep_identity)?;
    Ok(Summary {
        dir: plan.out.given.clone(),
        variants: plan.sweep.len(),
        counts: prog.counts.clone(),
        unstable: prog.unstable,
        integrated: prog.variants_done - integrated_before,
        seconds,
        first_batch,
    })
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
    map: Vec<f64>,
    flags: Vec<u8>,
}

fn map_dims(plan: &RunPlan) -> (usize, usize) {
    let axes = &plan.sweep.axes;
    match axes.len() {
        0 => (1, 1),
        1 => (axes[0].values.len(), 1),
        _ => (axes[0].values.len(), axes[1].values.len()),
    }
}

/// Reads `variants.csv` back: the status counts and the map slice (first two axes,
/// the others at their first value).
fn scan_csv(plan: &RunPlan, path: &Path) -> Result<Scan> {
    use std::io::BufRead;
    let (nx, ny) = map_dims(plan);
    let mut scan = Scan {
        counts: HashMap::new(),
        unstable: 0,
        map: vec![f64::NAN; nx * ny],
        flags: vec![0; nx * ny],
    };
    let n_axes = plan.sweep.axes.len();
    let file = std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let mut rows = 0u64;
    for (line_no, line) in std::io::BufReader::new(file).lines().enumerate().skip(1) {
        let line = line?;
        let cols: Vec<&str> = line.split(',').collect();
        let bad = || anyhow::anyhow!("{}:{}: malformed row", path.display(), line_no + 1);
        let index: u64 = cols.first().and_then(|c| c.parse().ok()).ok_or_else(bad)?;
        let status = cols
            .get(n_axes + 1 + STATUS_COL)
            .and_then(|s| Status::from_name(s))
            .ok_or_else(bad)?;
        *scan.counts.entry(status).or_insert(0) += 1;
        scan.unstable += status.unstable().unwrap_or(false) as u64;
        rows += 1;
        let coords = plan.sweep.coords(index);
        if coords.iter().skip(2).all(|&c| c == 0) {
            let ix = coords.first().copied().unwrap_or(0);
            let iy = coords.get(1).copied().unwrap_or(0);
            let peak = cols
                .get(n_axes + 1 + PEAK_COL)
                .and_then(|s| s.parse::<f64>().ok())
                .unwrap_or(f64::NAN);
            scan.map[iy * nx + ix] = peak * 1e3;
            scan.flags[iy * nx + ix] = (status == Status::Diverged) as u8;
        }
    }
    anyhow::ensure!(
        rows == plan.sweep.len(),
        "{}: {rows} rows for {} variants",
        path.display(),
        plan.sweep.len()
    );
    Ok(scan)
}

fn render_map(plan: &RunPlan, values: Vec<f64>, flags: Vec<u8>, path: &Path) -> Result<()> {
    let sweep = &plan.sweep;
    let axis = |k: usize| -> HeatAxis {
        match sweep.axes.get(k) {
            Some(ax) => HeatAxis {
                label: ax.key.key().to_string(),
                values: ax.values.clone(),
                log: matches!(ax.scale, Some(crate::sweep::Scale::Log)),
            },
            None => HeatAxis {
                label: String::new(),
                values: vec![0.0],
                log: false,
            },
        }
    };
    let heat = Heatmap {
        title: format!(
            "{}: window peak |y| at {:.1} km/h ({} steps)",
            sweep.name,
            sweep.scenario.speed * 3.6,
            plan.steps
        ),
        x: axis(0),
        y: axis(1),
        values,
        flags,
        colorbar_label: "peak |y| [mm]".into(),
        range: None,
        colormap: Colormap::Viridis,
        width: 900,
        height: 700,
    };
    heat.save_png(path)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::accumulators::N_ACCUM;

    /// A two-wheelset result with known accumulators: every cell by hand.
    #[test]
    fn cells_from_known_accumulators() {
        let mut accum = [0.0f32; N_ACCUM];
        accum[flat::PEAK_Y] = 0.002;
        accum[flat::PEAK_Y + 1] = 0.003;
        accum[flat::PEAK_Y + 2] = 9.0; // a wheelset slot the vehicle does not have
        accum[flat::SUMSQ_Y] = 4e-6 * 100.0;
        accum[flat::SUMSQ_Y + 1] = 1e-6 * 100.0;
        accum[flat::N_WINDOW] = 100.0;
        accum[flat::MAX_Q] = 1000.0;
        accum[flat::MAX_Q + 1] = 3000.0;
        accum[flat::MAX_QP] = 0.25;
        accum[flat::MAX_UNLOAD + 1] = 0.375;
        accum[flat::ENERGY_L] = 10.0;
        accum[flat::ENERGY_R] = 20.0;
        accum[flat::ENERGY_L + 1] = 30.0;
        accum[flat::ENERGY_R + 1] = 40.0;
        accum[flat::MAX_DW + 1] = 0.5;
        accum[flat::T_CROSS] = 1.5;
        let r = VariantResult {
            state: [0.0; crate::physics::vehicle::N_STATE],
            modes: [0.0; 4],
            accum,
            diverged: false,
            diverged_step: 0,
        };
        let run = Run::new(4000, 0.003, 0.005);
        let j = Judgement {
            status: Status::Decaying,
            growth_rate: Some(-0.5),
            amplitude: Some(1e-3),
            frequency: None,
            reason: None,
        };
        let c = cells(&r, &j, &run, 2, 5e-4, &Params::default());
        let f = |x: f32| Cell::Num(x as f64);
        assert_eq!(c[0], Cell::Text("decaying"));
        assert_eq!(c[1], Cell::Empty);
        assert_eq!(c[2], Cell::Bool(false));
        assert_eq!(c[3], Cell::Num(-0.5));
        assert_eq!(c[4], Cell::Num(1e-3));
        assert_eq!(c[5], Cell::Empty);
        assert_eq!(c[6], Cell::Empty, "not diverged");
        assert_eq!(c[7], f(0.003), "peak over the two wheelsets only");
        let rms = ((4e-6f32 * 100.0) as f64 / 100.0).sqrt();
        assert_eq!(c[8], Cell::Num(rms));
        assert_eq!(c[9], f(3000.0));
        assert_eq!(c[10], f(0.25));
        assert_eq!(
            c[11],
            Cell::Num(100.0 / (4000.0 * 5e-4)),
            "energy over the run time"
        );
        assert_eq!(c[12], f(0.5));
        assert_eq!(c[13], f(1.5));
        assert_eq!(c[14], f(0.375), "max_unloading over the wheelsets");
        assert_eq!(
            c[15],
            Cell::Num(Params::default().get(P::Conicity)),
            "the cone's λ"
        );
        let mut d = r;
        d.diverged = true;
        d.diverged_step = 1234;
        let c = cells(
            &d,
            &Judgement::bare(Status::Diverged),
            &run,
            2,
            5e-4,
            &Params::default(),
        );
        assert_eq!(c[6], Cell::Num(1234.0 * 5e-4));
        assert_eq!(c[2], Cell::Bool(true));
        let filled: Vec<usize> = (0..c.len()).filter(|&k| c[k] != Cell::Empty).collect();
        assert_eq!(
            filled,
            [0, 2, 6, CONICITY_COL],
            "a diverged variant: status, unstable, diverged_at (and the parameters' λ)"
        );
        let c = invalid_cells("time_step_above_rk4_limit");
        assert_eq!(c.iter().filter(|x| **x != Cell::Empty).count(), 2);
        assert_eq!(c.len(), COLUMNS.len());
    }
}
