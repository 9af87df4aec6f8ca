//! `railsweep shader`: the GPU kernel generated for a variant's vehicle shape.

use super::{arith, build_params, ParamArgs};
use anyhow::Result;
use std::process::ExitCode;

/// Arguments of `railsweep shader`.
#[derive(clap::Args, Debug)]
pub struct ShaderArgs {
    /// Parameters.
    #[command(flatten)]
    pub params: ParamArgs,
    /// The unfenced (fast) arithmetic instead of the exact one.
    #[arg(long)]
    pub fast: bool,
    /// The kernel baked for the variant's whole configuration (its switches fixed, what
    /// the GPU back end compiles for a configuration that keeps it busy).
    #[arg(long)]
    pub baked: bool,
}

/// `railsweep shader`: prints the kernel's WGSL source.
pub fn shader(args: ShaderArgs) -> Result<ExitCode> {
    let ShaderArgs {
        params,
        fast,
        baked,
    } = args;
    use crate::engine::kernel::{generate_for, Shape, Target};
    let p = build_params(&params)?;
    let cfg = crate::physics::config_of(&p);
    let target = if baked {
        Target::Config(cfg)
    } else {
        Target::Shape(Shape::of(&cfg))
    };
    let k = generate_for(target, arith(fast));
    print!("{}", k.source);
    Ok(ExitCode::SUCCESS)
}
