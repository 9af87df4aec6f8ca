//! What a run will take before it starts (`run --dry-run`, `railsweep slurm`): the
//! variants, the time on the chosen back end and the disk space of the result.
//!
//! The time is measured, not modelled: a sample of the run's own variants (up to
//! [`SAMPLE`], spread evenly over its range so that every configuration of a mixed sweep
//! is in it) is integrated on the chosen back end, first briefly to compile and warm it,
//! then for a doubling number of steps until one run takes [`MIN_TIMED`] seconds or has
//! the run's full length (at most [`MAX_ROUNDS`] rounds). The rate of that run times the
//! variant-steps of the whole run is the estimate. A sample under-fills a hardware GPU,
//! so there the estimate errs long. Scenarios computed from the parameters alone
//! (`linear_stability`) time the sample's rows themselves.
//!
//! The disk space is the CSV's header plus the mean length of the sample's rows times
//! the variants (for a time-domain sample the rows come from its shortened runs: the
//! same columns, close in length; a search's rows are those of its first
//! [`SEARCH_SAMPLE`] variants' searches, run to the end), and the `.npy` arrays' exact
//! sizes for the numeric columns (8 bytes a value) and the sample's longest text for
//! the text columns.

use crate::engine::{Backend, Run};
use crate::physics::Vehicle;
use crate::plan::RunPlan;
use crate::results::{Cell, VariantCells};
use crate::scenario::Compute;
use anyhow::Result;
use rayon::prelude::*;

/// Most variants in the timing sample.
pub const SAMPLE: u64 = 1024;

/// Seconds one timed run of the sample should last for its rate to be trusted.
pub const MIN_TIMED: f64 = 0.3;

/// Most timed rounds (the steps double each round, from 32).
pub const MAX_ROUNDS: u32 = 16;

/// Variants whose searches are run to the end for a search's rows
/// ([`crate::scenario::Compute::Search`]): its runs are many, its rows alike in length.
pub const SEARCH_SAMPLE: u64 = 2;

/// Steps of the first timed round.
const FIRST_STEPS: u32 = 32;

/// The estimate of a run.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// Variants the run covers (its shard's, or all).
    pub variants: u64,
    /// Of them, computed (the rest are invalid and only recorded).
    pub computed: u64,
    /// Steps per variant (0 for a scenario without a time run).
    pub steps: u32,
    /// The back end it was measured on.
    pub backend: String,
    /// Estimated seconds of computation for the whole run.
    pub seconds: f64,
    /// Rate measured: variant-steps/s (time-domain) or variants/s.
    pub rate: f64,
    /// Variants in the timing sample.
    pub sample: u64,
    /// Steps of the timed sample run (0 without a time run).
    pub sample_steps: u32,
    /// Seconds the timed sample took.
    pub sample_seconds: f64,
    /// Estimated bytes of `variants.csv`.
    pub csv_bytes: u64,
    /// Estimated bytes of `npy/` (0 for a shard, which writes none).
    pub npy_bytes: u64,
}

impl Estimate {
    /// Estimated bytes of the whole result.
    pub fn total_bytes(&self) -> u64 {
        self.csv_bytes + self.npy_bytes
    }
}

/// The variant indices of the sample: `m` of them spread evenly over `range`.
fn sample_indices(range: &std::ops::Range<u64>) -> Vec<u64> {
    let n = range.end - range.start;
    let m = n.min(SAMPLE);
    (0..m).map(|j| range.start + j * n / m.max(1)).collect()
}

/// Estimates `plan` (validated, its folder not taken) on `backend`; nothing is written.
pub fn estimate(plan: &RunPlan, backend: &mut dyn Backend) -> Result<Estimate> {
    let range = plan.range();
    let variants = range.end - range.start;
    let computed = variants - plan.invalid.keys().filter(|i| range.contains(i)).count() as u64;
    let indices = sample_indices(&range);
    let kind = plan.sweep.scenario.kind;
    let compute = kind.spec().compute;
    // The rows the disk estimate is taken from, and their variants.
    let mut row_indices = indices.clone();
    let (rows, rate, sample_steps, sample_seconds, name) = match compute {
        Compute::OneRun(_) | Compute::Search { .. } => {
            let (rows, steps, secs) = time_sample(plan, backend, &indices)?;
            let rate = indices.len() as f64 * steps as f64 / secs.max(1e-9);
            // A search's row takes all its runs: its rows are those of the searches of
            // the range's first SEARCH_SAMPLE variants, run to the end.
            let rows = match compute {
                Compute::Search { rows: search, .. } => {
                    let first = range.start..range.end.min(range.start + SEARCH_SAMPLE);
                    row_indices = first.clone().collect();
                    search(plan, &first, backend, &mut |_| {})?
                        .into_iter()
                        .map(|r| (r, vec![Cell::Empty; kind.wheel_cells()]))
                        .collect()
                }
                _ => rows,
            };
            (rows, rate, steps, secs, backend.name())
        }
        Compute::Parameters(cells) => {
            let sc = &plan.sweep.scenario;
            let t = std::time::Instant::now();
            let rows: Vec<VariantCells> = indices
                .par_iter()
                .map(|&i| {
                    let row = match plan.invalid.get(&i) {
                        Some(why) => crate::scenario::invalid_cells(kind, why.code()),
                        None => cells(&plan.sweep.variant(i), sc),
                    };
                    (row, Vec::new())
                })
                .collect();
            let secs = t.elapsed().as_secs_f64();
            let rate = indices.len() as f64 / secs.max(1e-9);
            (rows, rate, 0, secs, crate::results::cpu_scenario_backend())
        }
    };
    // A search integrates each variant several times, each run at most `plan.steps`
    // long (the run length at the lowest speed searched): an upper bound.
    let runs = match compute {
        Compute::Search {
            runs_per_variant, ..
        } => runs_per_variant(&plan.sweep.scenario),
        _ => 1.0,
    };
    let work = if kind.time_domain() {
        runs * computed as f64 * plan.steps as f64
    } else {
        computed as f64
    };
    let (csv_bytes, npy_bytes) = disk(plan, &row_indices, &rows, variants);
    Ok(Estimate {
        variants,
        computed,
        steps: if kind.time_domain() { plan.steps } else { 0 },
        backend: name,
        seconds: work / rate,
        rate,
        sample: indices.len() as u64,
        sample_steps,
        sample_seconds,
        csv_bytes,
        npy_bytes,
    })
}

/// Times the sample `indices` on the engine; its rows (none for a search: one run is
/// not its row), the steps and seconds of the timed run.
fn time_sample(
    plan: &RunPlan,
    backend: &mut dyn Backend,
    indices: &[u64],
) -> Result<(Vec<VariantCells>, u32, f64)> {
    let params: Vec<_> = indices.iter().map(|&i| plan.variant(i)).collect();
    let vehicles = params
        .iter()
        .map(Vehicle::<f32>::from_params)
        .collect::<Result<Vec<_>, _>>()?;
    let run_of = |steps: u32| {
        Run::new(
            steps,
            plan.run.threshold as f64,
            plan.run.disturbance as f64,
        )
    };
    // Warm-up: the kernels compile, the buffers are made.
    backend.run(&vehicles, &run_of(plan.steps.min(8)), &mut |_| {})?;
    let mut steps = plan.steps.min(FIRST_STEPS);
    for round in 1..=MAX_ROUNDS {
        let run = run_of(steps);
        let t = std::time::Instant::now();
        let res = backend.run(&vehicles, &run, &mut |_| {})?;
        let secs = t.elapsed().as_secs_f64();
        if secs >= MIN_TIMED || steps == plan.steps || round == MAX_ROUNDS {
            // The rows of a one-run scenario (a search's stand-in is made by the caller).
            let one_run = matches!(plan.sweep.scenario.kind.spec().compute, Compute::OneRun(_));
            let rows = indices
                .iter()
                .zip(&res)
                .zip(vehicles.iter().zip(&params))
                .filter(|_| one_run)
                .map(|((&i, r), (v, p))| crate::results::engine_cells(plan, &run, i, r, v, p))
                .collect();
            return Ok((rows, steps, secs));
        }
        steps = steps.saturating_mul(2).min(plan.steps);
    }
    unreachable!("the last round returns")
}

/// An .npy header is padded to a multiple of 64 bytes; 128 covers these shapes.
const NPY_HEADER: u64 = 128;

/// Estimated bytes of the CSV files (`variants.csv`, `wheels.csv`) and of `npy/` for
/// `variants` variants from the sample's `rows`.
fn disk(plan: &RunPlan, indices: &[u64], rows: &[VariantCells], variants: u64) -> (u64, u64) {
    let mut text = String::new();
    let wheels_header = crate::results::wheels_header(plan);
    let mut wheels = String::new();
    for (&i, (row, wheel_row)) in indices.iter().zip(rows) {
        crate::results::push_row(&mut text, plan, i, row);
        if wheels_header.is_some() {
            crate::results::push_row(&mut wheels, plan, i, wheel_row);
        }
    }
    let per_row = (text.len() + wheels.len()) as f64 / indices.len().max(1) as f64;
    let headers = crate::results::header_line(plan).len() + wheels_header.map_or(0, |h| h.len());
    let csv = headers as u64 + (per_row * variants as f64) as u64;
    if plan.request.shard.is_some() {
        return (csv, 0);
    }
    let wheel_values: u64 = plan
        .sweep
        .scenario
        .kind
        .wheel_columns()
        .iter()
        .map(|c| NPY_HEADER + 8 * c.per.slots() as u64 * variants)
        .sum();
    let npy = plan
        .sweep
        .scenario
        .kind
        .columns()
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let per_value = if c.unit == "-" {
                let w = rows
                    .iter()
                    .map(|(r, _)| match &r[k] {
                        Cell::Text(s) => s.chars().count(),
                        other => other.csv().len(),
                    })
                    .max()
                    .unwrap_or(1)
                    .max(1);
                4 * w as u64
            } else {
                8
            };
            NPY_HEADER + per_value * variants
        })
        .sum::<u64>();
    (csv, npy + wheel_values)
}

/// `bytes` for a person: `812 B`, `4.2 kB`, `1.3 GB` (powers of 1000).
pub fn human_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    match b {
        _ if b < 1e3 => format!("{bytes} B"),
        _ if b < 1e6 => format!("{:.1} kB", b / 1e3),
        _ if b < 1e9 => format!("{:.1} MB", b / 1e6),
        _ if b < 1e12 => format!("{:.1} GB", b / 1e9),
        _ => format!("{:.1} TB", b / 1e12),
    }
}

/// `seconds` for a person: `0.4 s`, `12 s`, `3 min 20 s`, `2 h 05 min`.
pub fn human_seconds(seconds: f64) -> String {
    let s = seconds.max(0.0);
    if s < 10.0 {
        format!("{s:.1} s")
    } else if s < 60.0 {
        format!("{s:.0} s")
    } else if s < 3600.0 {
        let m = (s / 60.0).floor();
        format!("{m:.0} min {:02.0} s", (s - 60.0 * m).floor())
    } else {
        let h = (s / 3600.0).floor();
        format!("{h:.0} h {:02.0} min", ((s - 3600.0 * h) / 60.0).floor())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_spreads_over_the_range_without_repeats() {
        let s = sample_indices(&(10..20));
        assert_eq!(s, (10..20).collect::<Vec<_>>());
        let s = sample_indices(&(5..1_000_005));
        assert_eq!(s.len() as u64, SAMPLE);
        assert_eq!(s[0], 5);
        assert!(s.windows(2).all(|w| w[1] > w[0]));
        assert!(*s.last().unwrap() >= 1_000_005 - 1_000_000 / SAMPLE - 1);
    }

    #[test]
    fn human_units_round_down_to_what_they_print() {
        assert_eq!(human_bytes(812), "812 B");
        assert_eq!(human_bytes(4_200), "4.2 kB");
        assert_eq!(human_bytes(1_300_000_000), "1.3 GB");
        assert_eq!(human_seconds(0.44), "0.4 s");
        assert_eq!(human_seconds(200.0), "3 min 20 s");
        assert_eq!(human_seconds(7_500.0), "2 h 05 min");
    }
}
