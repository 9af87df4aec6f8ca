//! The result as NumPy arrays: `npy/<column>.npy` for every metric column of the
//! scenario, shaped as the grid (one dimension per axis, in the sweep file's order, the
//! last varying fastest: C order, as `variants.csv` numbers the variants), and
//! `npy/axes.json` with the dimension names, the axis values and the metrics.
//!
//! Numbers and booleans are `float64` with NaN where the cell is empty (a metric that
//! does not exist for the variant: see `status`); booleans are 0/1. Text columns
//! (`status`, `reason`, mode names) are fixed-width Unicode (`<Uk`, k the longest value)
//! with `""` where empty. A sweep without axes gives 0-d arrays. A scenario with
//! per-wheel columns ([`crate::scenario::WheelColumn`], `curving`) also gets
//! `npy/wheels/<column>.npy` from `wheels.csv`: the grid's dimensions then `wheelset`
//! (4) and, for a per-wheel quantity, `side` (left, right), NaN for the wheelsets the
//! vehicle does not have. The arrays are written
//! from `variants.csv` at the end of a run (fresh or resumed alike), through
//! [`npyz`](https://docs.rs/npyz) (the NPY format, NEP 1).
//!
//! Loading in Python (the README shows it):
//! ```text
//! ax = json.load(open("results/NAME/npy/axes.json"))
//! ds = xr.Dataset({m: (ax["dims"], np.load(f"results/NAME/npy/{m}.npy")) for m in ax["metrics"]},
//!                 coords={a["dim"]: a["values"] for a in ax["axes"]})
//! ```

use super::{for_each_row, for_each_row_of};
use crate::params::{format_value, Kind};
use crate::plan::RunPlan;
use anyhow::{Context, Result};
use npyz::WriterBuilder;
use serde_json::json;
use std::io::BufWriter;
use std::path::Path;

/// The folder inside a result that holds the arrays.
pub const FOLDER: &str = "npy";

/// The folder inside [`FOLDER`] that holds the per-wheel arrays.
pub const WHEELS: &str = "wheels";

/// A dimension name for Python: the parameter key with `.` as `_`
/// (`wheel.conicity` → `wheel_conicity`), so that `ds.wheel_conicity` works.
pub fn dim_name(key: &str) -> String {
    key.replace('.', "_")
}

/// The file of a sampled sweep's axis values, one per point: `axis_<dim>.npy`.
pub fn axis_file(key: &str) -> String {
    format!("axis_{}.npy", dim_name(key))
}

/// The dimension of a sampled sweep's arrays: one element per point (variant).
pub const SAMPLE_DIM: &str = "sample";

/// Writes a sampled sweep's axis values of every point, `dir/axis_<dim>.npy` (float64,
/// booleans 0/1; text for choices), and returns their entries for `axes.json`.
fn write_points(sweep: &crate::sweep::Sweep, dir: &Path) -> Result<Vec<serde_json::Value>> {
    let n = sweep.len();
    let mut out = Vec::new();
    for (k, a) in sweep.axes.iter().enumerate() {
        let file = axis_file(a.key.key());
        let path = dir.join(&file);
        let w = BufWriter::new(
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?,
        );
        let unit = match a.key.spec().kind {
            Kind::Real { unit, .. } => unit,
            Kind::Bool => "bool",
            Kind::Choice(_) => "choice",
        };
        if let Kind::Choice(_) = a.key.spec().kind {
            let width = a
                .values
                .iter()
                .map(|&v| format_value(a.key, v).chars().count())
                .max()
                .unwrap_or(1);
            let dtype = npyz::DType::Plain(
                format!("<U{}", width.max(1))
                    .parse::<npyz::TypeStr>()
                    .expect("a valid type string"),
            );
            let mut arr = npyz::WriteOptions::new()
                .dtype(dtype)
                .shape(&[n])
                .writer(w)
                .begin_nd()?;
            for i in 0..n {
                arr.push(&format_value(a.key, sweep.value(i, k))[..])?;
            }
            arr.finish()?;
        } else {
            let mut arr = npyz::WriteOptions::new()
                .default_dtype()
                .shape(&[n])
                .writer(w)
                .begin_nd()?;
            for i in 0..n {
                arr.push(&sweep.value(i, k))?;
            }
            arr.finish()?;
        }
        let mut entry =
            json!({"dim": dim_name(a.key.key()), "key": a.key.key(), "unit": unit, "file": file});
        if a.continuous {
            entry["from"] = json!(a.values[0]);
            entry["to"] = json!(a.values[1]);
            entry["scale"] = json!(a.scale.map(|s| s.name()));
        } else {
            entry["choices"] = json!(a
                .values
                .iter()
                .map(|&v| format_value(a.key, v))
                .collect::<Vec<_>>());
        }
        out.push(entry);
    }
    Ok(out)
}

/// One open array.
enum Array {
    Num(npyz::NpyWriter<f64, BufWriter<std::fs::File>>),
    Text(npyz::NpyWriter<str, BufWriter<std::fs::File>>),
}

/// Writes `dir/<column>.npy` for every metric column and `dir/axes.json`, from the
/// finished `variants.csv` at `csv` (text column k at most `widths[k]` characters).
pub fn write(plan: &RunPlan, csv: &Path, widths: &[usize], dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let sweep = &plan.sweep;
    let columns = sweep.scenario.kind.columns();
    let shape: Vec<u64> = if sweep.is_grid() {
        sweep.axes.iter().map(|a| a.values.len() as u64).collect()
    } else {
        vec![sweep.len()]
    };
    let mut arrays = Vec::with_capacity(columns.len());
    for (c, &w) in columns.iter().zip(widths) {
        let path = dir.join(format!("{}.npy", c.name));
        let file = BufWriter::new(
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?,
        );
        let a = if c.unit == "-" {
            let dtype = npyz::DType::Plain(
                format!("<U{}", w.max(1))
                    .parse::<npyz::TypeStr>()
                    .expect("a valid type string"),
            );
            Array::Text(
                npyz::WriteOptions::new()
                    .dtype(dtype)
                    .shape(&shape)
                    .writer(file)
                    .begin_nd()?,
            )
        } else {
            Array::Num(
                npyz::WriteOptions::new()
                    .default_dtype()
                    .shape(&shape)
                    .writer(file)
                    .begin_nd()?,
            )
        };
        arrays.push(a);
    }
    for_each_row(plan, csv, |_, cells| {
        for (a, cell) in arrays.iter_mut().zip(cells) {
            let r = match a {
                Array::Text(w) => w.push(*cell),
                Array::Num(w) => w.push(&match *cell {
                    "" => f64::NAN,
                    "true" => 1.0,
                    "false" => 0.0,
                    x => x.parse::<f64>().map_err(|_| "a number column holds text")?,
                }),
            };
            r.map_err(|_| "writing an .npy array failed")?;
        }
        Ok(())
    })?;
    for a in arrays {
        match a {
            Array::Text(w) => w.finish()?,
            Array::Num(w) => w.finish()?,
        }
    }
    let mut doc = json!({
        "metrics": columns.iter().map(|c| c.name).collect::<Vec<_>>(),
        "units": columns
            .iter()
            .map(|c| (c.name.to_string(), json!(c.unit)))
            .collect::<serde_json::Map<_, _>>(),
        "empty": "NaN in float64 arrays, \"\" in string arrays: the metric does not exist for the variant (see status)",
        "shape": shape,
    });
    if let Some(s) = &sweep.sampling {
        doc["dims"] = json!([SAMPLE_DIM]);
        doc["order"] = json!("element i is variants.csv's row i (variant i); npy/axis_<dim>.npy holds each axis's value at every point");
        doc["sampling"] = json!({"kind": s.kind.name(), "n": s.n, "seed": s.seed});
        doc["axes"] = json!(write_points(sweep, dir)?);
    } else {
        let axes: Vec<_> = sweep
            .axes
            .iter()
            .map(|a| {
                let (unit, values) = match a.key.spec().kind {
                    Kind::Real { unit, .. } => (unit, json!(a.values)),
                    Kind::Bool => (
                        "bool",
                        json!(a.values.iter().map(|&v| v != 0.0).collect::<Vec<_>>()),
                    ),
                    Kind::Choice(_) => (
                        "choice",
                        json!(a
                            .values
                            .iter()
                            .map(|&v| format_value(a.key, v))
                            .collect::<Vec<_>>()),
                    ),
                };
                json!({"dim": dim_name(a.key.key()), "key": a.key.key(), "unit": unit, "values": values})
            })
            .collect();
        doc["dims"] = json!(sweep
            .axes
            .iter()
            .map(|a| dim_name(a.key.key()))
            .collect::<Vec<_>>());
        doc["order"] = json!("C: the last dimension varies fastest; element [i0, i1, ...] is variants.csv's row with those axis indices");
        doc["axes"] = json!(axes);
    }
    if let Some(parent) = csv.parent() {
        let wheels = parent.join(super::WHEELS_CSV);
        if super::wheels_header(plan).is_some() {
            doc["wheels"] = write_wheels(plan, &wheels, &dir.join(WHEELS), &shape, &doc["dims"])?;
        }
    }
    let text = serde_json::to_string_pretty(&doc)? + "\n";
    super::write_atomic(&dir.join("axes.json"), text.as_bytes())?;
    Ok(())
}

/// Writes `dir/<column>.npy` for every per-wheel column of the scenario from the
/// finished `wheels.csv` at `csv` (the grid's `shape` and `dims`, then the column's
/// own dimensions), and returns their entry of `axes.json`.
fn write_wheels(
    plan: &RunPlan,
    csv: &Path,
    dir: &Path,
    shape: &[u64],
    dims: &serde_json::Value,
) -> Result<serde_json::Value> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let kind = plan.sweep.scenario.kind;
    let columns = kind.wheel_columns();
    let mut arrays = Vec::with_capacity(columns.len());
    let mut all_dims = serde_json::Map::new();
    for c in columns {
        let mut full = shape.to_vec();
        let mut d: Vec<serde_json::Value> = dims.as_array().cloned().unwrap_or_default();
        for &(name, n) in c.per.dims() {
            full.push(n as u64);
            d.push(json!(name));
        }
        all_dims.insert(c.name.to_string(), json!(d));
        let path = dir.join(format!("{}.npy", c.name));
        let file = BufWriter::new(
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?,
        );
        let w: npyz::NpyWriter<f64, _> = npyz::WriteOptions::new()
            .default_dtype()
            .shape(&full)
            .writer(file)
            .begin_nd()?;
        arrays.push((c.per.slots(), w));
    }
    for_each_row_of(plan, csv, kind.wheel_cells(), |_, cells| {
        let mut at = 0;
        for (slots, w) in arrays.iter_mut() {
            for cell in &cells[at..at + *slots] {
                let x = match *cell {
                    "" => f64::NAN,
                    x => x.parse::<f64>().map_err(|_| "a number column holds text")?,
                };
                w.push(&x).map_err(|_| "writing an .npy array failed")?;
            }
            at += *slots;
        }
        Ok(())
    })?;
    for (_, w) in arrays {
        w.finish()?;
    }
    Ok(json!({
        "folder": format!("{FOLDER}/{WHEELS}"),
        "csv": super::WHEELS_CSV,
        "metrics": columns.iter().map(|c| c.name).collect::<Vec<_>>(),
        "units": columns
            .iter()
            .map(|c| (c.name.to_string(), json!(c.unit)))
            .collect::<serde_json::Map<_, _>>(),
        "dims": all_dims,
        "wheelset": (1..=crate::physics::vehicle::MAX_WS).collect::<Vec<_>>(),
        "side": ["left", "right"],
        "order": "wheelset 1 is the leading one; left is the wheel at +b (the inside of a left-hand curve); variants.csv holds the worst over the wheels (the sum for energy_per_metre)",
        "empty": "NaN: the value does not exist for the variant (see status in variants.csv), or the vehicle has no such wheelset",
    }))
}
