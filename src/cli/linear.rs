//! `railsweep linear`: the modes of the linear model at one speed and its critical
//! speed.

use super::{build_params, quantity, ParamArgs, UsageError};
use crate::params::{self, Params, P};
use crate::stability;
use anyhow::Result;
use std::process::ExitCode;

/// Arguments of `railsweep linear`.
#[derive(clap::Args, Debug)]
pub struct LinearArgs {
    /// Parameters.
    #[command(flatten)]
    pub params: ParamArgs,
    /// Speed for the mode table (default: the preset's `speed`), e.g. `80kmh`, `25`.
    #[arg(long, allow_hyphen_values = true)]
    pub speed: Option<String>,
    /// Upper end of the critical-speed search [default 150 m/s].
    #[arg(long, default_value = "150", allow_hyphen_values = true)]
    pub max_speed: String,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// A validated `linear` request: the parameters (with `--speed` applied) and the upper
/// end of the critical-speed search [m/s].
struct LinearRequest {
    p: Params,
    vmax: f64,
}

impl LinearRequest {
    fn new(args: &LinearArgs) -> Result<Self, UsageError> {
        let LinearArgs {
            params,
            speed,
            max_speed,
            ..
        } = args;
        let mut p = build_params(params)?;
        if let Some(s) = speed {
            let v = quantity("--speed", s, "m/s")?;
            p.set(P::Speed, v).map_err(UsageError::from)?;
        }
        let vmax = quantity("--max-speed", max_speed, "m/s")?;
        if vmax > 300.0 || vmax <= 1.0 {
            return Err(UsageError(format!(
                "--max-speed {max_speed}: the search runs from 1 m/s to at most 300 m/s"
            )));
        }
        Ok(LinearRequest { p, vmax })
    }
}

/// `railsweep linear`: the mode table at the speed and the linear critical speed, as a
/// table or one JSON object.
pub fn linear(args: LinearArgs) -> Result<ExitCode> {
    let LinearRequest { p, vmax } = LinearRequest::new(&args)?;
    let LinearArgs { params, json, .. } = args;
    let v = p.get(P::Speed);
    let outside = outside_linear_model(&p);
    let modes = stability::modes(&p, v);
    let crit = stability::critical_speed(&p, 1.0, vmax)?;
    let linearised = "the centred equilibrium on tangent, smooth track, linear Kalker creep; a DCW clutch stuck when clutch.stick_torque > 0";
    if json {
        let (modes, failure) = match &modes {
            Ok(m) => (serde_json::json!(m), serde_json::Value::Null),
            Err(e) => (serde_json::Value::Null, serde_json::json!(e.to_string())),
        };
        let out = serde_json::json!({
            "preset": params.preset,
            "set": params.set,
            "backend": "cpu-f64",
            "linearised_about": linearised,
            "not_in_linear_model": outside,
            "speed_m_s": v,
            "status": crit.status,
            "critical_speed_m_s": crit.critical_speed_m_s,
            "hunting_frequency_hz": crit.hunting_frequency_hz,
            "critical_mode": crit.critical_mode,
            "unstable_at_lowest_speed": crit.unstable_at_lowest_speed,
            "crossings": crit.crossings,
            "bands": crit.bands,
            "search_from_m_s": crit.search_from_m_s,
            "search_to_m_s": crit.search_to_m_s,
            "search_failure": crit.failure,
            "modes": modes,
            "modes_failure": failure,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{} ({}, {}), linear model at {:.2} m/s ({:.1} km/h)",
            params.preset,
            params::format_value(P::Vehicle, p.get(P::Vehicle)),
            params::format_value(P::WheelsetKind, p.get(P::WheelsetKind)),
            v,
            v * 3.6
        );
        println!("linearised about {linearised}");
        if !outside.is_empty() {
            println!(
                "note: not part of the linear model (they matter only away from the centred equilibrium; `simulate` and `run` include them): {}",
                outside.join(", ")
            );
        }
        match &modes {
            Ok(modes) => {
                println!(
                    "{:>12} {:>12} {:>14} {:>14}  mode",
                    "freq [Hz]", "damping [1]", "Re [1/s]", "Im [rad/s]"
                );
                for m in modes {
                    println!(
                        "{:>12.4} {:>12.5} {:>14.5e} {:>14.5e}  {}{}",
                        m.frequency_hz,
                        m.damping_ratio,
                        m.real,
                        m.imag,
                        m.kind.words(),
                        if m.neutral { " (neutral)" } else { "" }
                    );
                }
            }
            Err(e) => println!("no modes at this speed: {e}"),
        }
        use stability::SearchStatus;
        if crit.bands.len() > 1 {
            println!("speed bands of the linear model:");
            for b in &crit.bands {
                let what = if b.stable {
                    "stable".to_string()
                } else {
                    format!(
                        "unstable: {} (growth up to {:.3} 1/s)",
                        b.mode.map_or("?", |m| m.words()),
                        b.max_growth_1_s.unwrap_or(f64::NAN)
                    )
                };
                println!(
                    "  {:>7.2} to {:>7.2} m/s ({:>6.1} to {:>6.1} km/h): {what}",
                    b.from_m_s,
                    b.to_m_s,
                    b.from_m_s * 3.6,
                    b.to_m_s * 3.6
                );
            }
        }
        match crit.status {
            SearchStatus::Found => {
                let vc = crit.critical_speed_m_s.unwrap_or(f64::NAN);
                println!(
                    "linear critical speed: {:.2} m/s ({:.1} km/h), {} at {:.3} Hz",
                    vc,
                    vc * 3.6,
                    crit.critical_mode.map_or("?", |m| m.words()),
                    crit.hunting_frequency_hz.unwrap_or(f64::NAN)
                )
            }
            SearchStatus::UnstableAtLowestSpeed => println!(
                "unstable over the whole range searched, {:.2} to {:.2} m/s",
                crit.search_from_m_s, crit.search_to_m_s
            ),
            SearchStatus::StableToLimit => println!(
                "stable up to the search limit, {:.2} m/s ({:.1} km/h)",
                crit.search_to_m_s,
                crit.search_to_m_s * 3.6
            ),
            SearchStatus::LinearFailed => println!(
                "linear_failed: no critical speed: {}",
                crit.failure
                    .as_deref()
                    .unwrap_or("the eigenvalue problem failed")
            ),
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The settings of `p` that the linear model leaves out (it is linearised about the
/// centred equilibrium on tangent, smooth track with the linear creep law), as
/// `key = value` texts.
pub fn outside_linear_model(p: &Params) -> Vec<String> {
    stability::left_out(p)
        .into_iter()
        .map(|k| format!("{} = {}", k.key(), params::format_value(k, p.get(k))))
        .collect()
}
