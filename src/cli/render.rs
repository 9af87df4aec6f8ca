//! `railsweep render`: redraws the maps of a finished result without recomputing it.

use crate::error::UsageError;
use crate::map::{self, Levels, MapSpec, Reduce};
use crate::params::P;
use crate::render::Colormap;
use crate::results::manifest::Manifest;
use crate::sweep::Sweep;
use anyhow::Result;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `railsweep render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The result folder (results/NAME) of a finished run.
    pub dir: PathBuf,
    /// Redraw only the I-th of the result's maps (from 1, as numbered in maps/).
    #[arg(long, value_name = "I")]
    pub map: Option<usize>,
    /// Draw a map of this metric (a column of variants.csv) instead of the result's maps.
    #[arg(long, value_name = "M")]
    pub metric: Option<String>,
    /// The horizontal axis of --metric's map (a swept key) [default: the first axis].
    #[arg(long, value_name = "KEY")]
    pub x: Option<String>,
    /// Its vertical axis [default: the second axis; none with --x alone: a line plot].
    #[arg(long, value_name = "KEY")]
    pub y: Option<String>,
    /// One panel (a line plot: one line) per value of this swept key.
    #[arg(long, value_name = "KEY")]
    pub panels: Option<String>,
    /// How the other axes are reduced: slice, min, max or mean [default: slice].
    #[arg(long)]
    pub others: Option<String>,
    /// The value a sliced axis takes (KEY=VALUE, units allowed) [default: its first].
    #[arg(long, value_name = "KEY=VALUE")]
    pub at: Vec<String>,
    /// A contour level with units (repeat for more), e.g. --contour "120 km/h".
    #[arg(long, value_name = "LEVEL")]
    pub contour: Vec<String>,
    /// No contour lines.
    #[arg(long, conflicts_with = "contour")]
    pub no_contour: bool,
    /// Image size in pixels, WxH.
    #[arg(long, value_name = "WxH", default_value = "1000x720")]
    pub size: String,
    /// The colormap: viridis, cividis, rdbu_r (diverging: red above zero) or rdbu
    /// (red below) [default: per metric].
    #[arg(long, value_name = "C")]
    pub colormap: Option<String>,
    /// Who draws the cells: gpu (any Vulkan, Metal or DX12 adapter, lavapipe
    /// included), cpu, or auto (a hardware GPU when there is one, else the CPU).
    #[arg(long, value_enum, default_value = "auto")]
    pub backend: RenderBackend,
}

/// `render --backend`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RenderBackend {
    /// A hardware GPU when there is one, else the CPU.
    Auto,
    /// A GPU adapter (a CPU implementation such as lavapipe counts).
    Gpu,
    /// The CPU.
    Cpu,
}

/// The largest image side `render` draws [px].
const MAX_SIDE: u32 = 16384;

/// `railsweep render`: the validated request, then the maps.
pub fn render(args: RenderArgs) -> Result<ExitCode> {
    let (dir, sweep, manifest, specs, size) = prepare(&args)?;
    let only = match (&args.metric, args.map) {
        (Some(_), _) => Some(specs.len()),
        (None, i) => i,
    };
    use crate::engine::gpu::{acquire, AdapterChoice};
    let ctx = match args.backend {
        RenderBackend::Cpu => None,
        RenderBackend::Auto => acquire(AdapterChoice::Hardware)?,
        RenderBackend::Gpu => Some(acquire(AdapterChoice::Any)?.ok_or_else(|| {
            UsageError(
                "--backend gpu: no GPU adapter found (install mesa-vulkan-drivers for lavapipe, or use --backend cpu)"
                    .into(),
            )
        })?),
    };
    let set = map::MapSet {
        dir: &dir,
        sweep: &sweep,
        specs: &specs,
        only,
        size,
        prov: &map::Provenance::of(&manifest),
        summary: &map::summary_of(&manifest),
    };
    let (written, painter_name) =
        map::write_all_on(&set, ctx.as_ref(), args.backend == RenderBackend::Auto)?;
    for p in &written {
        println!("wrote {}", p.display());
    }
    println!("{painter_name}");
    Ok(ExitCode::SUCCESS)
}

type Prepared = (PathBuf, Sweep, Manifest, Vec<MapSpec>, (u32, u32));

fn prepare(args: &RenderArgs) -> Result<Prepared, UsageError> {
    let dir = args.dir.clone();
    let m = Manifest::read(&dir).map_err(|e| {
        UsageError(format!(
            "{}: not a finished railsweep result ({e}); give a folder `railsweep run` wrote, e.g. results/quickstart",
            dir.display()
        ))
    })?;
    if !m.complete || m.shard.is_some() {
        return Err(UsageError(format!(
            "{}: {}; render draws the maps of a finished whole sweep",
            dir.display(),
            if m.shard.is_some() {
                "a shard (merge the shards first: railsweep merge)"
            } else {
                "an unfinished result (finish it first: railsweep run --resume)"
            }
        )));
    }
    let sweep = Sweep::parse(&m.sweep_text, Path::new(&m.sweep_file_canonical)).map_err(|e| {
        UsageError(format!(
            "{}: the sweep recorded in its manifest no longer reads: {e}",
            dir.display()
        ))
    })?;
    let size = parse_size(&args.size)?;
    let colormap = match &args.colormap {
        None => None,
        Some(c) => Some(Colormap::from_name(c).ok_or_else(|| {
            UsageError(format!(
                "--colormap {c}: unknown colormap; colormaps: {}",
                Colormap::names()
            ))
        })?),
    };
    let mut specs = if let Some(metric) = &args.metric {
        // Numbered after every map in the folder (the result's own and earlier
        // `render --metric` ones), so that it replaces none of them.
        let mut s: Vec<MapSpec> = map::maps_of(&sweep);
        let highest = map::map_files(&dir)
            .iter()
            .filter_map(|p| p.file_name()?.to_str()?.get(..2)?.parse::<usize>().ok())
            .max()
            .unwrap_or(0);
        while s.len() < highest {
            s.push(MapSpec::default());
        }
        if s.len() >= 99 {
            return Err(UsageError(format!(
                "{}: {} maps already (at most 99); remove some from maps/ first",
                dir.display(),
                s.len()
            )));
        }
        s.push(adhoc(args, &sweep, metric)?);
        s
    } else {
        for (flag, given) in [
            ("--x", args.x.is_some()),
            ("--y", args.y.is_some()),
            ("--panels", args.panels.is_some()),
            ("--at", !args.at.is_empty()),
            ("--others", args.others.is_some()),
            ("--contour", !args.contour.is_empty()),
        ] {
            if given {
                return Err(UsageError(format!(
                    "{flag} shapes a map of --metric; add --metric M (one of the result's columns)"
                )));
            }
        }
        map::maps_of(&sweep)
    };
    if let Some(i) = args.map {
        if args.metric.is_some() {
            return Err(UsageError(
                "--map picks one of the result's maps, --metric draws a new one; give one of them"
                    .into(),
            ));
        }
        if specs.is_empty() {
            return Err(UsageError(format!(
                "--map {i}: this result has no maps (its sweep has no axes to draw them over)"
            )));
        }
        if i == 0 || i > specs.len() {
            return Err(UsageError(format!(
                "--map {i}: the result has {} maps (1 to {})",
                specs.len(),
                specs.len()
            )));
        }
    }
    if args.no_contour {
        for s in &mut specs {
            s.contour = Levels::Values(Vec::new());
        }
    }
    if let Some(c) = colormap {
        for s in &mut specs {
            s.colormap = Some(c);
        }
    }
    // Every column the maps read is in the result (an older build's lacks the columns
    // added since): refused before anything is drawn.
    let only = match (&args.metric, args.map) {
        (Some(_), _) => Some(specs.len()),
        (None, i) => i,
    };
    let computed_by = format!("railsweep {}", map::Provenance::of(&m).software);
    map::check_columns(&dir, &sweep, &specs, only, &computed_by).map_err(UsageError)?;
    Ok((dir, sweep, m, specs, size))
}

fn parse_size(text: &str) -> Result<(u32, u32), UsageError> {
    let bad = || {
        UsageError(format!(
            "--size {text}: expected WIDTHxHEIGHT in pixels, each 64 to {MAX_SIDE}, e.g. --size 1600x1200"
        ))
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(64..=MAX_SIDE).contains(&w) || !(64..=MAX_SIDE).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// The map `--metric` asks for, checked against the result's sweep.
fn adhoc(args: &RenderArgs, sweep: &Sweep, metric: &str) -> Result<MapSpec, UsageError> {
    let kind = sweep.scenario.kind;
    let Some(column) = kind.metrics().find(|c| c.name == metric) else {
        return Err(UsageError(format!(
            "--metric {metric}: not a metric of this {} result; metrics: {}",
            kind.name(),
            kind.metric_names()
        )));
    };
    let swept: Vec<&str> = sweep.axes.iter().map(|a| a.key.key()).collect();
    let key = |flag: &str, k: &Option<String>| -> Result<Option<P>, UsageError> {
        match k {
            None => Ok(None),
            Some(k) => sweep
                .axes
                .iter()
                .find(|a| a.key.key() == k)
                .map(|a| Some(a.key))
                .ok_or_else(|| {
                    UsageError(format!(
                        "{flag} {k}: not swept by this result; swept keys: {}",
                        swept.join(", ")
                    ))
                }),
        }
    };
    let x = key("--x", &args.x)?;
    let y = key("--y", &args.y)?;
    let panels = key("--panels", &args.panels)?;
    if y.is_some() && x.is_none() {
        return Err(UsageError("--y needs --x (the horizontal axis)".into()));
    }
    let others_name = args.others.as_deref().unwrap_or("slice");
    let others = Reduce::from_name(others_name).ok_or_else(|| {
        UsageError(format!(
            "--others {others_name}: one of slice, min, max, mean"
        ))
    })?;
    let mut at = Vec::new();
    for a in &args.at {
        let (k, v) = a.split_once('=').ok_or_else(|| {
            UsageError(format!(
                "--at {a}: expected KEY=VALUE, e.g. --at wheel.conicity=0.2"
            ))
        })?;
        let (k, v) = (k.trim(), v.trim());
        let Some(axis) = sweep.axes.iter().find(|ax| ax.key.key() == k) else {
            return Err(UsageError(format!(
                "--at {a}: `{k}` is not swept by this result; swept keys: {}",
                swept.join(", ")
            )));
        };
        let value = crate::params::parse_value_in(axis.key, v, None)
            .map_err(|e| UsageError(format!("--at {a}: {e}")))?;
        let Some(i) = map::grid_point(axis, value) else {
            return Err(UsageError(format!(
                "--at {a}: not one of the axis's values ({})",
                axis.values
                    .iter()
                    .map(|&w| map::format_axis_value(axis.key, w))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        };
        at.push((axis.key, axis.values[i]));
    }
    if others != Reduce::Slice && !at.is_empty() {
        return Err(UsageError(format!(
            "--at picks the slice, but --others {}; drop --at or use --others slice",
            others.name()
        )));
    }
    let contour = if args.contour.is_empty() {
        Levels::Default
    } else {
        let mut v = Vec::new();
        for c in &args.contour {
            v.push(crate::units::parse_value_as(c, column.unit).map_err(|e| {
                UsageError(format!(
                    "--contour {c}: {e}; give a level with units, e.g. --contour \"{}\"",
                    if column.unit == "m/s" {
                        "120 km/h"
                    } else {
                        "0.5"
                    }
                ))
            })?);
        }
        Levels::Values(v)
    };
    let spec = MapSpec {
        metric: metric.to_string(),
        x,
        y,
        panels,
        others,
        at,
        contour,
        colormap: None,
    };
    let keys: Vec<P> = sweep.axes.iter().map(|a| a.key).collect();
    let lens: Vec<usize> = sweep.axes.iter().map(|a| a.values.len()).collect();
    map::shape(&keys, &lens, !sweep.is_grid(), &spec)
        .map_err(|why| UsageError(format!("--metric {metric}: {why}")))?;
    Ok(spec)
}
