//! Per-variant metrics derived from the accumulators, and the result folder a sweep
//! writes: `manifest.json` (what was run, by which back end, with units), `variants.csv`
//! (one row per variant: axis values, then metrics) and `map.png` (the first two axes).
//!
//! Results are written into a temporary sibling folder and renamed into place at the
//! end, so an interrupted or failed run never leaves a half-written result folder.

use crate::engine::{Backend, Progress, Run, VariantResult};
use crate::params::{format_value, Kind};
use crate::physics::accumulators::N_ACCUM;
use crate::physics::vehicle::MAX_WS;
use crate::physics::Vehicle;
use crate::render::{Colormap, HeatAxis, Heatmap};
use crate::sweep::Sweep;
use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Metric columns: (name, unit, meaning).
pub const COLUMNS: &[(&str, &str, &str)] = &[
    (
        "unstable",
        "bool",
        "diverged, or a wheelset's peak |y| over the window above the threshold",
    ),
    (
        "diverged",
        "bool",
        "left the physical bound or became non-finite (then the metrics cover the steps before)",
    ),
    (
        "diverged_step",
        "1",
        "steps completed when it diverged (0: did not)",
    ),
    (
        "peak_y",
        "m",
        "largest windowed peak |y| over the wheelsets",
    ),
    ("rms_y", "m", "largest windowed RMS y over the wheelsets"),
    (
        "max_q",
        "N",
        "largest lateral rail force on any wheel (creep + flange)",
    ),
    ("max_qp", "1", "largest Q/P, P the static wheel load W/2"),
    (
        "frictional_power",
        "W",
        "mean frictional power of all wheels over the run",
    ),
    (
        "max_dw",
        "rad/s",
        "largest |omega_L - omega_R| of any wheelset (IRW, DCW)",
    ),
    (
        "t_cross",
        "s",
        "time of the last crossing of the threshold by max |y| (-1: never)",
    ),
];

/// Index of the accumulator groups in [`crate::physics::accumulators::Accum::to_flat`].
const PEAK: usize = 0;
const SUMSQ: usize = MAX_WS;
const DW: usize = 2 * MAX_WS;
const Q: usize = 3 * MAX_WS;
const QP: usize = 4 * MAX_WS;
const EL: usize = 5 * MAX_WS;
const ER: usize = 6 * MAX_WS;
const T_CROSS: usize = 7 * MAX_WS;
const N_WINDOW: usize = 7 * MAX_WS + 2;
const _: () = assert!(N_WINDOW < N_ACCUM);

/// The metric values of one variant, in [`COLUMNS`] order.
pub fn metrics(r: &VariantResult, run: &Run, n_ws: usize, dt: f64) -> [f64; 10] {
    let a = |k: usize| r.accum[k] as f64;
    let over = |base: usize| (0..n_ws).map(|i| a(base + i)).fold(0.0, f64::max);
    let n_window = a(N_WINDOW);
    let rms = (0..n_ws)
        .map(|i| {
            if n_window > 0.0 {
                (a(SUMSQ + i) / n_window).sqrt()
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max);
    let steps = if r.diverged {
        r.diverged_step
    } else {
        run.steps
    } as f64;
    let energy: f64 = (0..n_ws).map(|i| a(EL + i) + a(ER + i)).sum();
    [
        r.unstable(run) as u8 as f64,
        r.diverged as u8 as f64,
        r.diverged_step as f64,
        over(PEAK),
        rms,
        over(Q),
        over(QP),
        if steps > 0.0 {
            energy / (steps * dt)
        } else {
            0.0
        },
        over(DW),
        a(T_CROSS),
    ]
}

/// Writes `bytes` to `path` through a temporary file (see [`crate::simulate::write_atomic`]).
pub use crate::simulate::write_atomic;

/// What a finished sweep produced.
#[derive(Clone, Debug)]
pub struct Summary {
    /// The result folder.
    pub dir: PathBuf,
    /// Variants integrated.
    pub variants: u64,
    /// Unstable ones.
    pub unstable: u64,
    /// Diverged ones.
    pub diverged: u64,
    /// Wall time of the integration [s].
    pub seconds: f64,
}

/// Runs every variant of `sweep` on `backend` in batches of `batch`, streaming rows to
/// `variants.csv`, and writes the manifest and the map into `out` (replaced atomically).
pub fn run_sweep(
    sweep: &Sweep,
    backend: &mut dyn Backend,
    out: &Path,
    steps_override: Option<u32>,
    batch: usize,
    progress: &mut dyn FnMut(Progress),
) -> Result<Summary> {
    let dt = sweep.base.get(crate::params::P::TimeStep);
    let steps = steps_override.unwrap_or_else(|| sweep.scenario.steps(dt));
    let run = Run::new(steps, sweep.scenario.threshold, sweep.scenario.disturbance);
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "results".into());
    let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let result = (|| -> Result<Summary> {
        let csv_path = tmp.join("variants.csv");
        let mut csv = std::io::BufWriter::new(
            std::fs::File::create(&csv_path)
                .with_context(|| format!("creating {}", csv_path.display()))?,
        );
        // header
        let mut header = vec!["index".to_string()];
        for ax in &sweep.axes {
            let unit = match ax.key.spec().kind {
                Kind::Real { unit, .. } => unit,
                Kind::Bool => "bool",
                Kind::Choice(_) => "choice",
            };
            header.push(format!("{} [{unit}]", ax.key.key()));
        }
        for (n, u, _) in COLUMNS {
            header.push(format!("{n} [{u}]"));
        }
        writeln!(csv, "{}", header.join(","))?;
        // map slice: first two axes, the others at their first value
        let (nx, ny) = match sweep.axes.len() {
            0 => (1, 1),
            1 => (sweep.axes[0].values.len(), 1),
            _ => (sweep.axes[0].values.len(), sweep.axes[1].values.len()),
        };
        let mut map = vec![f64::NAN; nx * ny];
        let mut flags = vec![0u8; nx * ny];
        let mut summary = Summary {
            dir: out.to_path_buf(),
            variants: 0,
            unstable: 0,
            diverged: 0,
            seconds: 0.0,
        };
        let start = std::time::Instant::now();
        let total = sweep.len() * steps as u64;
        let mut done_before = 0u64;
        for range in sweep.batches(batch) {
            let params: Vec<_> = range.clone().map(|i| sweep.variant(i)).collect();
            let vehicles = params
                .iter()
                .map(Vehicle::<f32>::from_params)
                .collect::<Result<Vec<_>, _>>()?;
            let res = backend.run(&vehicles, &run, &mut |p| {
                progress(Progress {
                    done: done_before + p.done,
                    total,
                })
            })?;
            done_before += (range.end - range.start) * steps as u64;
            for ((i, r), v) in range.clone().zip(&res).zip(&vehicles) {
                let m = metrics(r, &run, v.config.n_ws(), dt);
                let coords = sweep.coords(i);
                let mut row = vec![i.to_string()];
                for (ax, &c) in sweep.axes.iter().zip(&coords) {
                    row.push(match ax.key.spec().kind {
                        Kind::Real { .. } => format!("{}", ax.values[c]),
                        _ => format_value(ax.key, ax.values[c]),
                    });
                }
                for x in m {
                    row.push(format!("{x}"));
                }
                writeln!(csv, "{}", row.join(","))?;
                summary.variants += 1;
                summary.unstable += (m[0] != 0.0) as u64;
                summary.diverged += r.diverged as u64;
                if coords.iter().skip(2).all(|&c| c == 0) {
                    let (ix, iy) = (
                        coords.first().copied().unwrap_or(0),
                        coords.get(1).copied().unwrap_or(0),
                    );
                    map[iy * nx + ix] = m[3] * 1e3;
                    flags[iy * nx + ix] = r.diverged as u8;
                }
            }
        }
        summary.seconds = start.elapsed().as_secs_f64();
        csv.flush()?;
        drop(csv);
        // map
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
                steps
            ),
            x: axis(0),
            y: axis(1),
            values: map,
            flags,
            colorbar_label: "peak |y| [mm]".into(),
            range: None,
            colormap: Colormap::Viridis,
            width: 900,
            height: 700,
        };
        heat.save_png(&tmp.join("map.png"))?;
        let manifest = serde_json::json!({
            "railsweep": env!("CARGO_PKG_VERSION"),
            "name": sweep.name,
            "sweep_file": sweep.path.display().to_string(),
            "preset": sweep.preset,
            "set": sweep.set,
            "scenario": {
                "kind": "stability_at_speed",
                "speed_m_s": sweep.scenario.speed,
                "steps": steps,
                "time_step_s": dt,
                "disturbance_m": sweep.scenario.disturbance,
                "threshold_m": sweep.scenario.threshold,
                "window_start_step": run.window_start,
            },
            "axes": sweep.axes.iter().map(|a| serde_json::json!({
                "key": a.key.key(),
                "values": a.values.iter().map(|&v| format_value(a.key, v)).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "variants": summary.variants,
            "unstable": summary.unstable,
            "diverged": summary.diverged,
            "backend": backend.name(),
            "integration_seconds": summary.seconds,
            "files": {
                "variants.csv": "one row per variant: index, axis values, then the metric columns",
                "map.png": "window peak |y| over the first two axes (other axes at their first value); crossed cells diverged",
            },
            "columns": COLUMNS.iter().map(|(n, u, m)| serde_json::json!({"name": n, "unit": u, "meaning": m})).collect::<Vec<_>>(),
        });
        write_atomic(
            &tmp.join("manifest.json"),
            serde_json::to_string_pretty(&manifest)?.as_bytes(),
        )?;
        Ok(summary)
    })();
    match result {
        Ok(s) => {
            if out.exists() {
                std::fs::remove_dir_all(out)
                    .with_context(|| format!("replacing {}", out.display()))?;
            }
            std::fs::rename(&tmp, out)
                .with_context(|| format!("moving results into {}", out.display()))?;
            Ok(s)
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            Err(e)
        }
    }
}
