//! `railsweep params` and `railsweep presets`: the parameter registry and the presets.

use super::UsageError;
use crate::params::{self, Kind, Params, REGISTRY};
use crate::presets;
use anyhow::Result;
use std::process::ExitCode;

/// Arguments of `railsweep params`.
#[derive(clap::Args, Debug)]
pub struct ParamsArgs {
    /// Show this preset's values instead of the registry defaults.
    #[arg(long, short = 'p')]
    pub preset: Option<String>,
}

/// `railsweep params`: every parameter key with unit, value, meaning and source.
pub fn params(args: ParamsArgs) -> Result<ExitCode> {
    let ParamsArgs { preset } = args;
    let (p, pre) = match &preset {
        Some(name) => (
            presets::params(name).map_err(UsageError::from)?,
            presets::find(name),
        ),
        None => (Params::default(), None),
    };
    println!(
        "{:<34} {:<22} {:<10} meaning [source]",
        "key", "value", "unit"
    );
    for (i, spec) in REGISTRY.iter().enumerate() {
        let k = params::ALL[i];
        let unit = match spec.kind {
            Kind::Real { unit, .. } => unit,
            Kind::Bool => "bool",
            Kind::Choice(_) => "choice",
        };
        let value = match spec.kind {
            Kind::Real { .. } => format!("{}", p.get(k)),
            _ => params::format_value(k, p.get(k)),
        };
        println!(
            "{:<34} {:<22} {:<10} {} [{}]",
            spec.key,
            value,
            unit,
            spec.meaning,
            presets::source(pre, spec.key)
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `railsweep presets`: the presets' names and descriptions.
pub fn presets() -> Result<ExitCode> {
    for p in presets::PRESETS {
        println!("{:<22} {}", p.name, p.description);
    }
    Ok(ExitCode::SUCCESS)
}
