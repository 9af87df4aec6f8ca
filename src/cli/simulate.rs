//! `railsweep simulate`: the time history of one variant (from the command line's
//! parameters, or one variant of a finished sweep result) as CSV, PNG and run.json.

use super::{build_params, quantity, ParamArgs, UsageError};
use crate::params::{self, Params, P};
use crate::simulate;
use crate::sweep::Sweep;
use crate::units;
use anyhow::{Context, Result};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `railsweep simulate`.
#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Parameters.
    #[command(flatten)]
    pub params: ParamArgs,
    /// Forward speed, e.g. `300kmh` (required unless --from gives it).
    #[arg(long, allow_hyphen_values = true)]
    pub speed: Option<String>,
    /// Simulated time, e.g. `3`, `3 s` (required unless --from gives it).
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<String>,
    /// Initial lateral displacement of every wheelset [default: 5mm, or the sweep's].
    #[arg(long, allow_hyphen_values = true)]
    pub disturbance: Option<String>,
    /// Output folder (created if missing) [default: results/simulate, or
    /// results/NAME.variant-I with --from].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Re-run one variant of a finished sweep result with exactly its parameters
    /// (speed, run length and disturbance from its scenario); with --variant or --at.
    #[arg(long, value_name = "RESULT_DIR")]
    pub from: Option<PathBuf>,
    /// With --from: the variant's index (the `index` column of variants.csv).
    #[arg(long, requires = "from", conflicts_with = "at")]
    pub variant: Option<u64>,
    /// With --from: the variant by its axis values, `key=value,key=value` (every axis).
    #[arg(long, requires = "from", value_name = "KEY=VALUE,...")]
    pub at: Option<String>,
    /// Time between recorded rows, e.g. `10 ms`, rounded to whole steps; `step`
    /// records every step (the rows the engine's metrics are taken from).
    #[arg(long, default_value = "1 ms", value_name = "DURATION|step")]
    pub record_every: String,
    /// With --from a `critical_speed` result of `method = "ramp"`: replay the run at
    /// half the ramp rate (the variant's second run) instead of the one at the rate.
    #[arg(long, requires = "from")]
    pub half_rate: bool,
}

/// A validated `simulate` request: what to integrate, for how long, what to record and
/// where to write it.
struct SimulatePlan {
    /// The command line's parameter selection (recorded in run.json).
    params: ParamArgs,
    /// The variant of a finished result (`--from`).
    origin: Option<FromResult>,
    /// The ramp the run replays (a `critical_speed` result of `method = "ramp"`).
    ramp: Option<simulate::RampRun>,
    /// The variant's parameters, its speed set.
    p: Params,
    /// The run's name in the figure's title.
    label: String,
    /// Speed [m/s] (the ramp's start with a ramp).
    v: f64,
    /// Simulated time [s].
    t: f64,
    /// Initial lateral displacement [m].
    y0: f64,
    /// Time between recorded rows [s] (0: every step).
    every: f64,
    /// Output folder.
    out: PathBuf,
}

impl SimulatePlan {
    fn new(args: SimulateArgs) -> Result<Self> {
        let SimulateArgs {
            params,
            speed,
            duration,
            disturbance,
            out,
            from,
            variant,
            at,
            record_every,
            half_rate,
        } = args;
        let origin = match &from {
            Some(dir) => Some(variant_of_result(dir, variant, at.as_deref(), &params)?),
            None => None,
        };
        // A ramp result replays its ramp (at the rate, or at half of it).
        let ramp = match origin.as_ref().and_then(|o| o.ramp) {
            Some(r) => {
                if speed.is_some() {
                    return Err(UsageError(
                        "--speed: the result ran critical_speed's ramp, whose speed falls from its from_speed; drop --speed".into(),
                    )
                    .into());
                }
                let rate = if half_rate { 0.5 * r.rate } else { r.rate };
                Some(simulate::RampRun { settings: r, rate })
            }
            None if half_rate => {
                return Err(UsageError(
                    "--half-rate: the result did not run critical_speed's ramp (method = \"ramp\"); drop --half-rate".into(),
                )
                .into())
            }
            None => None,
        };
        let (mut p, label) = match &origin {
            Some(o) => (o.params.clone(), o.label.clone()),
            None => (build_params(&params)?, params.preset.clone()),
        };
        let need = |x: &Option<String>, flag: &str| {
            x.clone().ok_or_else(|| {
                UsageError(format!(
                    "simulate needs {flag} (or --from RESULT --variant I, which takes it from the sweep)"
                ))
            })
        };
        let v = match (&speed, &origin, &ramp) {
            (Some(s), _, _) => quantity("--speed", s, "m/s")?,
            (None, _, Some(r)) => r.settings.from_speed,
            (None, Some(o), None) => o.params.get(P::Speed),
            (None, None, None) => quantity("--speed", &need(&speed, "--speed")?, "m/s")?,
        };
        p.set(P::Speed, v).map_err(UsageError::from)?;
        let t = match (&duration, &ramp, origin.as_ref().and_then(|o| o.duration)) {
            (Some(d), _, _) => quantity("--duration", d, "s")?,
            (None, Some(r), _) => r.settings.duration(r.rate),
            (None, None, Some(d)) => d,
            (None, None, None) => quantity("--duration", &need(&duration, "--duration")?, "s")?,
        };
        let disturbance = disturbance.unwrap_or_else(|| match &origin {
            Some(o) => format!("{} m", o.disturbance),
            None => "5mm".to_string(),
        });
        let out = out.unwrap_or_else(|| match &origin {
            Some(o) => PathBuf::from("results").join(format!("{}.variant-{}", o.name, o.index)),
            None => PathBuf::from("results/simulate"),
        });
        let y0 = units::parse_value_as(&disturbance, "m")
            .map_err(|e| UsageError(format!("--disturbance {disturbance}: {e}")))?;
        if y0.abs() >= p.get(P::MaxLateral) {
            return Err(UsageError(format!(
                "--disturbance {disturbance}: at or beyond the divergence bound solver.max_lateral = {} m",
                p.get(P::MaxLateral)
            ))
            .into());
        }
        if t / p.get(P::TimeStep) > 2.0e7 {
            return Err(UsageError(format!(
                "--duration {t} s: more than 2e7 steps of {} s; shorten it or raise solver.time_step",
                p.get(P::TimeStep)
            ))
            .into());
        }
        let every = match record_every.trim() {
            "step" => 0.0,
            text => quantity("--record-every", text, "s")?,
        };
        let rows = t / every.max(p.get(P::TimeStep));
        if rows > 5.0e6 {
            return Err(UsageError(format!(
                "--record-every {record_every}: {rows:.0} rows over {t} s; record less often (e.g. `--record-every {:.3} s`)",
                t / 1.0e6
            ))
            .into());
        }
        simulate::check_time_step(&p)?;
        Ok(SimulatePlan {
            params,
            origin,
            ramp,
            p,
            label,
            v,
            t,
            y0,
            every,
            out,
        })
    }
}

/// `railsweep simulate`: integrates the validated request and writes history.csv,
/// history.png and run.json.
pub fn simulate(args: SimulateArgs) -> Result<ExitCode> {
    let SimulatePlan {
        params,
        origin,
        ramp,
        p,
        label,
        v,
        t,
        y0,
        every,
        out,
    } = SimulatePlan::new(args)?;
    let hist = simulate::run(&p, t, y0, every, ramp.as_ref())?;
    std::fs::create_dir_all(&out)
        .with_context(|| format!("creating output folder {}", out.display()))?;
    let csv = out.join("history.csv");
    simulate::write_atomic(&csv, hist.to_csv().as_bytes())
        .with_context(|| format!("writing {}", csv.display()))?;
    let png = out.join("history.png");
    let title = match &ramp {
        Some(r) => format!(
            "{} {} {}, ramp from {:.1} km/h at {:.2} km/h per s, {} mm disturbance of the leading wheelset",
            label,
            params::format_value(P::Vehicle, p.get(P::Vehicle)),
            params::format_value(P::WheelsetKind, p.get(P::WheelsetKind)),
            v * 3.6,
            r.rate * 3.6,
            y0 * 1e3
        ),
        None => format!(
            "{} {} {} at {:.1} km/h, {} mm disturbance",
            label,
            params::format_value(P::Vehicle, p.get(P::Vehicle)),
            params::format_value(P::WheelsetKind, p.get(P::WheelsetKind)),
            v * 3.6,
            y0 * 1e3
        ),
    };
    hist.figure(&title).save_png(&png)?;
    let run = serde_json::json!({
        "command": "simulate",
        "preset": if origin.is_some() { serde_json::Value::Null } else { serde_json::json!(params.preset) },
        "set": params.set,
        "from": origin.as_ref().map(|o| serde_json::json!({
            "result": o.dir.display().to_string(),
            "variant": o.index,
            "axes": o.axes,
        })),
        "backend": "cpu-f64",
        "speed_m_s": v,
        "ramp": ramp.as_ref().map(|r| serde_json::json!({
            "rate_m_s2": r.rate,
            "hold_s": r.settings.hold,
            "to_speed_m_s": r.settings.to_speed,
            "disturbed": "the leading wheelset only",
        })),
        "duration_s": t,
        "disturbance_m": y0,
        "time_step_s": p.get(P::TimeStep),
        "diverged": hist.diverged.map(|d| d.to_string()),
        "parameters": params::ALL.iter().map(|&k| (k.key(), params::format_value(k, p.get(k)))).collect::<std::collections::BTreeMap<_, _>>(),
    });
    let json = out.join("run.json");
    simulate::write_atomic(&json, serde_json::to_string_pretty(&run)?.as_bytes())
        .with_context(|| format!("writing {}", json.display()))?;
    match &hist.diverged {
        Some(d) => println!("diverged: {d}"),
        None => println!(
            "integrated {t} s in {} steps",
            (t / p.get(P::TimeStep)).round()
        ),
    }
    println!(
        "wrote {}, {}, {}",
        csv.display(),
        png.display(),
        json.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// One variant of a finished sweep result (`simulate --from`).
struct FromResult {
    dir: PathBuf,
    name: String,
    index: u64,
    params: Params,
    /// The sweep's run length [s] (time-domain scenarios).
    duration: Option<f64>,
    /// The sweep's disturbance [m].
    disturbance: f64,
    /// The variant's axis values, `key = value` each.
    axes: Vec<String>,
    label: String,
    /// The sweep's speed ramp (`critical_speed` with `method = "ramp"`).
    ramp: Option<crate::sweep::RampSettings>,
}

/// Finds variant `variant` (or the one `at` names by its axis values) of the result in
/// `dir`, with the parameters its sweep gave it: the sweep file is read from where the
/// run read it and must be the text the run recorded.
fn variant_of_result(
    dir: &std::path::Path,
    variant: Option<u64>,
    at: Option<&str>,
    params: &ParamArgs,
) -> Result<FromResult, UsageError> {
    if !params.set.is_empty() || params.preset != "cho-kwak-2012" {
        return Err(UsageError(
            "--from re-runs a variant with exactly its sweep's parameters: drop --preset and --set (or simulate without --from)".into(),
        ));
    }
    let m = crate::results::manifest::Manifest::read(dir).map_err(|e| {
        UsageError(format!(
            "--from {}: no readable manifest.json there ({e}); give a folder `railsweep run` wrote",
            dir.display()
        ))
    })?;
    let sweep_path = PathBuf::from(&m.sweep_file_canonical);
    let sweep = Sweep::load(&sweep_path).map_err(|e| {
        UsageError(format!(
            "--from {}: its sweep file cannot be read back: {e}",
            dir.display()
        ))
    })?;
    if crate::results::manifest::sha256_hex(sweep.text.as_bytes()) != m.sweep_sha256 {
        return Err(UsageError(format!(
            "--from {}: the sweep file {} has changed since the run (its SHA-256 differs from the manifest's); restore it to re-run a variant with its parameters",
            dir.display(),
            sweep_path.display()
        )));
    }
    let index =
        match (variant, at) {
            (Some(i), _) => {
                if i >= sweep.len() {
                    return Err(UsageError(format!(
                        "--variant {i}: the sweep has {} variants (0 to {})",
                        sweep.len(),
                        sweep.len() - 1
                    )));
                }
                i
            }
            (None, Some(at)) => index_at(&sweep, at)?,
            (None, None) => return Err(UsageError(
                "--from needs --variant I (the index column of variants.csv) or --at key=value,..."
                    .into(),
            )),
        };
    let p = sweep.variant(index);
    let sc = &m.scenario;
    Ok(FromResult {
        dir: dir.to_path_buf(),
        name: sweep.name.clone(),
        index,
        duration: sc["duration_s"].as_f64(),
        disturbance: sc["disturbance_m"]
            .as_f64()
            .unwrap_or(sweep.scenario.disturbance),
        axes: sweep
            .axes
            .iter()
            .map(|a| {
                format!(
                    "{} = {}",
                    a.key.key(),
                    params::format_value(a.key, p.get(a.key))
                )
            })
            .collect(),
        label: format!("{} variant {index}", sweep.name),
        params: p,
        ramp: sweep.scenario.ramp_run().copied(),
    })
}

/// The index of the variant whose axis values `at` (`key=value,...`, every axis) gives.
fn index_at(sweep: &Sweep, at: &str) -> Result<u64, UsageError> {
    if !sweep.is_grid() {
        return Err(UsageError(format!(
            "--at {at}: a sampled sweep ([sampling]) has no grid to look values up in; use --variant I (the index column of variants.csv)"
        )));
    }
    let mut coords: Vec<Option<usize>> = vec![None; sweep.axes.len()];
    for part in at.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (key, value) = part
            .split_once('=')
            .ok_or_else(|| UsageError(format!("--at {at}: `{part}` is not key=value")))?;
        let (key, value) = (key.trim(), value.trim());
        let k = sweep
            .axes
            .iter()
            .position(|a| a.key.key() == key)
            .ok_or_else(|| {
                let keys: Vec<_> = sweep.axes.iter().map(|a| a.key.key()).collect();
                UsageError(format!(
                    "--at {at}: `{key}` is not an axis of the sweep; its axes are {}",
                    keys.join(", ")
                ))
            })?;
        let ax = &sweep.axes[k];
        let x = params::parse_value(ax.key, value)
            .map_err(|e| UsageError(format!("--at {part}: {e}")))?;
        let c = ax
            .values
            .iter()
            .position(|&v| v == x || (v - x).abs() <= 1e-9 * v.abs().max(x.abs()))
            .ok_or_else(|| {
                let vals: Vec<_> = ax
                    .values
                    .iter()
                    .map(|&v| params::format_value(ax.key, v))
                    .collect();
                UsageError(format!(
                    "--at {part}: {key} takes the values {}",
                    vals.join(", ")
                ))
            })?;
        coords[k] = Some(c);
    }
    let mut index = 0u64;
    for (a, c) in sweep.axes.iter().zip(&coords) {
        let c = c.ok_or_else(|| {
            UsageError(format!(
                "--at {at}: give every axis; `{}` is missing",
                a.key.key()
            ))
        })?;
        index = index * a.values.len() as u64 + c as u64;
    }
    Ok(index)
}
