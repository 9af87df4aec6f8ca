//! Maps of a result: what each map shows ([`MapSpec`], from the sweep file's `[[map]]`
//! tables or the scenario's default maps), its data (one pass over `variants.csv`,
//! holding one value and one flag per cell), and its picture (a [`Heatmap`] over two
//! axes, a line plot over one, scattered points for a sampled sweep), written with PNG
//! text chunks that name the run into `results/NAME/maps/`, with `index.html`.
//!
//! The data flows one way: `variants.csv` -> [`MapData`] (cells, reduced over the
//! axes the map does not show) -> [`Heatmap`] / [`Figure`] -> PNG. The same function
//! draws the maps of `run` and of `railsweep render`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use crate::params::{self, Kind, P};
use crate::physics::vehicle::WheelsetKind;
use crate::render::contour::{round_levels, Side};
use crate::render::heatmap::{
    beyond_names, BoundaryLine, Contents, Marker, Painter, FLAG_DIVERGED, FLAG_HATCH_BACK,
    FLAG_MARKED,
};
use crate::render::{
    Bound, Canvas, Colormap, ContourLevel, Figure, HeatAxis, HeatPanel, Heatmap, Panel, Series,
};
use crate::results::{axis_header, column_header as header_name, Column, Over};
use crate::scenario::{Boundary, MapMetric, TitleSpeed};
use crate::sweep::Sweep;
use crate::verdict::Status;

/// The folder of the maps in a result.
pub const FOLDER: &str = "maps";

/// The page that shows every map of a result.
pub const INDEX: &str = "index.html";

/// How a map reduces the axes it does not show (`others` in `[[map]]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Reduce {
    /// One value of each other axis (`at`, else its first value).
    #[default]
    Slice,
    /// The smallest value over the other axes.
    Min,
    /// The largest value over the other axes.
    Max,
    /// The mean over the other axes.
    Mean,
}

impl Reduce {
    /// Every reduction, in the order the sweep file lists them.
    pub const ALL: [Reduce; 4] = [Reduce::Slice, Reduce::Min, Reduce::Max, Reduce::Mean];

    /// The name in the sweep file.
    pub fn name(self) -> &'static str {
        match self {
            Reduce::Slice => "slice",
            Reduce::Min => "min",
            Reduce::Max => "max",
            Reduce::Mean => "mean",
        }
    }

    /// The reduction named `s`.
    pub fn from_name(s: &str) -> Option<Reduce> {
        Reduce::ALL.into_iter().find(|r| r.name() == s)
    }
}

/// The contour levels of a map.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Levels {
    /// The metric's stability boundary where it has one ([`Boundary`]: the damping
    /// ratio's 0, `stability_at_speed`'s verdict edge on its growth-rate map), else up
    /// to [`AUTO_LEVELS`] round values inside the range.
    #[default]
    Default,
    /// These levels, in the column's SI unit (`contour = []`: none).
    Values(Vec<f64>),
}

/// The most contour levels drawn by default.
pub const AUTO_LEVELS: usize = 5;

/// What one map shows: a `[[map]]` table of the sweep file as validated, or a default
/// map of the scenario.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct MapSpec {
    /// The metric: a column of `variants.csv`.
    pub metric: String,
    /// The horizontal axis (`None`: the sweep's first axis).
    pub x: Option<P>,
    /// The vertical axis (`None` with `x` given: a line plot over `x`; with neither
    /// given: the sweep's second axis when it has one).
    pub y: Option<P>,
    /// One panel (a line plot: one line) per value of this axis, on one colour scale.
    pub panels: Option<P>,
    /// How the other axes are reduced.
    pub others: Reduce,
    /// The values of other axes a slice takes (SI); an axis not named takes its first.
    pub at: Vec<(P, f64)>,
    /// The contour levels.
    pub contour: Levels,
    /// The colormap (`None`: the metric's own, [`crate::scenario::MapMetric::colormap`]).
    pub colormap: Option<Colormap>,
}

impl MapSpec {
    /// A map of `metric` with every other choice the default.
    pub fn of(metric: &str) -> MapSpec {
        MapSpec {
            metric: metric.to_string(),
            ..MapSpec::default()
        }
    }
}

/// The size of the maps `run` draws [px]: width, height.
pub const DEFAULT_SIZE: (u32, u32) = (1000, 720);

/// The maps `run` draws for `sweep`: its `[[map]]` tables, else each default map of
/// its scenario (none for a sweep without axes, or a sampled one over one axis). A
/// grid of one numeric axis and one of choices (conicity × wheelset kind) draws them
/// as line plots over the numeric axis, one line per choice, as Cho & Kwak's Figs
/// 13–16, not as a heat map two or three cells high.
pub fn maps_of(sweep: &Sweep) -> Vec<MapSpec> {
    if !sweep.maps.is_empty() {
        return sweep.maps.clone();
    }
    if sweep.axes.is_empty() || (!sweep.is_grid() && sweep.axes.len() < 2) {
        return Vec::new();
    }
    let choices = |k: usize| !matches!(sweep.axes[k].key.spec().kind, Kind::Real { .. });
    let lines = match sweep.axes.as_slice() {
        [a, b] if sweep.is_grid() && choices(0) != choices(1) => {
            let (x, per) = if choices(0) { (b, a) } else { (a, b) };
            Some((x.key, per.key))
        }
        _ => None,
    };
    sweep
        .scenario
        .kind
        .maps()
        .iter()
        .map(|m| match lines {
            Some((x, per)) => MapSpec {
                x: Some(x),
                panels: Some(per),
                ..MapSpec::of(m.column)
            },
            None => MapSpec::of(m.column),
        })
        .collect()
}

/// How a quantity in SI unit `unit` is shown: the unit on the axis and the factor
/// from SI (speeds in km/h, lengths in mm, angles in mrad, stiffnesses in MN/m, ...).
pub fn display_unit(unit: &str) -> (&str, f64) {
    match unit {
        "m/s" => ("km/h", 3.6),
        "m" => ("mm", 1e3),
        "rad" => ("mrad", 1e3),
        "N/m" => ("MN/m", 1e-6),
        "N*m/rad" => ("kN*m/rad", 1e-3),
        "N*s/m" => ("kN*s/m", 1e-3),
        "N*m*s/rad" => ("kN*m*s/rad", 1e-3),
        "kg" => ("t", 1e-3),
        "1" => ("-", 1.0),
        u => (u, 1.0),
    }
}

/// The lengths along (or across) the track a figure writes in metres, as a railway
/// engineer does (a curve radius of 300 m, a lead-in of 20 m), where the vehicle's
/// lengths and displacements are in millimetres (a flange clearance of 9 mm, a track
/// gauge of 1435 mm): the alignment's lengths and the lateral bump's position and
/// length.
pub const LENGTHS_IN_METRES: [P; 7] = [
    P::TrackRadius,
    P::TrackLeadIn,
    P::TrackEntryTransition,
    P::TrackCurveLength,
    P::TrackExitTransition,
    P::IrregularityStart,
    P::IrregularityLength,
];

/// The unit a figure writes parameter `key` in and the factor from its SI unit
/// ([`display_unit`], or metres for [`LENGTHS_IN_METRES`]); `None` for a choice or a
/// boolean.
pub fn shown_unit(key: P) -> Option<(&'static str, f64)> {
    match key.spec().kind {
        Kind::Real { .. } if LENGTHS_IN_METRES.contains(&key) => Some(("m", 1.0)),
        Kind::Real { unit, .. } => Some(display_unit(unit)),
        _ => None,
    }
}

/// Unit `u` as a picture writes it: products with a middle dot, as the SI brochure
/// writes them (`kN·m/rad`, not `kN*m/rad`); the unit parser reads it back
/// ([`crate::units::parse_unit`]), so a unit copied from a map's text is valid input.
pub fn typeset_unit(u: &str) -> String {
    u.replace('*', "·")
}

/// The metric of a map as shown: the scenario's [`MapMetric`] when it is one of its
/// default maps, else one drawn the way its scenario's first map is (hatching, title);
/// named by its column's figure label ([`Column::label`]) in the unit a map shows it in
/// ([`display_unit`]), for the colour bar, the title and the caption alike.
fn metric_of(sweep: &Sweep, column: &Column) -> (MapMetric, Shown) {
    let kind = sweep.scenario.kind;
    let (unit, scale) = display_unit(column.unit);
    let shown = Shown {
        quantity: column.label,
        label: format!("{} [{}]", column.label, typeset_unit(unit)),
        unit: typeset_unit(unit),
        scale,
    };
    if let Some(m) = kind.maps().iter().find(|m| m.column == column.name) {
        return (*m, shown);
    }
    let main = kind.map();
    let title_speed = if kind.spec().at_speed.contains(&column.name) {
        TitleSpeed::AtSpeed
    } else {
        main.title_speed
    };
    let metric = MapMetric {
        column: column.name,
        caveat: None,
        empty: None,
        shares: &[],
        hatched: main.hatched,
        title_speed,
        // Zero is the linear verdict's change: unstable above it for a growth rate,
        // below it for a damping ratio.
        boundary: match column.name {
            "growth_rate" => Some(Side::Above),
            "damping_ratio" => Some(Side::Below),
            _ => None,
        }
        .map(|unstable| crate::scenario::Boundary::Level {
            value: 0.0,
            unstable,
        }),
        // Signed, unstable above zero (`linear_stability`'s growth rate at its speed)
        // or without a verdict (the two rates' difference): red above zero. The damping
        // ratio, red below zero, has a map of its own.
        colormap: match column.name {
            "growth_rate" | "rate_difference" => Colormap::Diverging,
            _ => Colormap::Viridis,
        },
        beyond: None,
    };
    (metric, shown)
}

/// How a map names and scales its metric ([`metric_of`]).
#[derive(Clone, Debug)]
struct Shown {
    /// The quantity, for the title and the caption: the column's figure label.
    quantity: &'static str,
    /// The colour bar's (or the line plot's y axis's) label: the quantity and its unit.
    label: String,
    /// The unit shown, as a picture writes it (`km/h`).
    unit: String,
    /// The factor from the column's SI unit to the values shown.
    scale: f64,
}

/// An axis of the sweep as a map shows it.
#[derive(Clone, Debug)]
struct ShownAxis {
    /// Position among the sweep's axes.
    k: usize,
    key: P,
    /// Values shown (display units; choices and booleans as their index).
    values: Vec<f64>,
    /// The names of a choice or boolean axis.
    names: Vec<String>,
    label: String,
    log: bool,
    /// The factor from SI to the values shown.
    scale: f64,
}

fn shown_axis(sweep: &Sweep, k: usize) -> ShownAxis {
    let a = &sweep.axes[k];
    let spec = a.key.spec();
    let (unit, scale, names) = match shown_unit(a.key) {
        Some((u, s)) => (u.to_string(), s, false),
        None => (String::new(), 1.0, true),
    };
    let names: Vec<String> = if names {
        a.values.iter().map(|&v| shown_name(a.key, v)).collect()
    } else {
        Vec::new()
    };
    let label = if unit.is_empty() || unit == "-" {
        spec.label.to_string()
    } else {
        format!("{} [{}]", spec.label, typeset_unit(&unit))
    };
    ShownAxis {
        k,
        key: a.key,
        values: a.values.iter().map(|v| v * scale).collect(),
        names,
        label,
        log: matches!(a.scale, Some(crate::sweep::Scale::Log)),
        scale,
    }
}

impl ShownAxis {
    fn heat_axis(&self) -> HeatAxis {
        if self.names.is_empty() {
            HeatAxis {
                label: self.label.clone(),
                values: self.values.clone(),
                log: self.log,
                categories: Vec::new(),
            }
        } else {
            HeatAxis::categorical(self.label.clone(), self.names.clone())
        }
    }
}

/// What identifies the run a map comes from, written into every PNG's text chunks.
#[derive(Clone, Debug, Default)]
pub struct Provenance {
    /// The version and commit of the railsweep that computed the values (`0.1.0
    /// (abc123…)`, `, modified` after the commit where its working tree differed);
    /// the image names the build that drew it as well (`Software`), which differs
    /// after `railsweep render` on another build.
    pub software: String,
    /// The back end that computed the values (`cpu`, `gpu: NAME`).
    pub backend: String,
    /// The sweep file's SHA-256.
    pub sweep_sha256: String,
    /// The run's fingerprint.
    pub fingerprint: String,
    /// The time windows of the result's runs, where every variant ran the same steps
    /// (`stability_at_speed`, `self_centering`, `curving`); `None` where the runs
    /// differ (a critical-speed search) or the manifest does not say: a map then names
    /// the window of its metric without its times.
    pub times: Option<RunTimes>,
}

/// The time windows of a result's runs, from its manifest's `scenario` object
/// (`time_step_s`, `steps`, `metrics_window_start_step`, `verdict_start_step`,
/// `verdict_window_steps`, `verdict_windows`): what a map needs to state the times its
/// metric was measured over ([`Column::over`], [`Measured`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunTimes {
    /// Time step [s].
    pub dt: f64,
    /// Steps of every run.
    pub steps: u64,
    /// The first step of the metrics window; `None` where the scenario has none.
    pub metrics_start: Option<u64>,
    /// The verdict windows; `None` where the scenario judges none.
    pub verdict: Option<VerdictWindows>,
}

/// The verdict windows of a run ([`RunTimes::verdict`], [`crate::engine::Run`]):
/// `count` windows ending at steps `first + k len`, k = 1 ..= count (the run's end),
/// the first one from step 0, longer by the `first` remainder steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerdictWindows {
    /// The remainder steps the first window takes ([`crate::engine::Run::verdict_start`]).
    pub first: u64,
    /// Steps of each window.
    pub len: u64,
    /// Windows ([`crate::verdict::WINDOWS`]).
    pub count: u64,
}

impl RunTimes {
    /// The times of a manifest's `scenario` object; `None` unless it gives the time
    /// step and one step count for every run.
    pub fn of(scenario: &serde_json::Value) -> Option<RunTimes> {
        let int = |k: &str| scenario.get(k).and_then(serde_json::Value::as_u64);
        let dt = scenario.get("time_step_s")?.as_f64()?;
        let steps = int("steps")?;
        let verdict = match (
            int("verdict_start_step"),
            int("verdict_window_steps"),
            int("verdict_windows"),
        ) {
            (Some(first), Some(len), Some(count)) if count >= 2 => {
                Some(VerdictWindows { first, len, count })
            }
            _ => None,
        };
        (dt > 0.0 && steps > 0).then_some(RunTimes {
            dt,
            steps,
            metrics_start: int("metrics_window_start_step"),
            verdict,
        })
    }
}

/// The stretch of the run a map's metric was measured over ([`Column::over`]), as the
/// map states it ([`Measured::subtitle`], [`Measured::sentence`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// How the quantity relates to it: `over`, `from` (a growth rate read from two
    /// windows), `at` (the end of the run).
    pub prep: &'static str,
    /// The stretch in words: `the last quarter of the run`.
    pub what: String,
    /// Its times [s]: from and to, or one instant (the end); `None` where the result's
    /// runs do not all have the same steps, or the stretch is each wheelset's own.
    pub times: Option<(f64, Option<f64>)>,
}

impl Measured {
    /// The stretch of the run `over` is, for runs of `times` (`None`: in words only);
    /// `None` for a quantity not measured over part of a run.
    pub fn of(over: Over, times: Option<&RunTimes>) -> Option<Measured> {
        let at = |step: u64| times.map(|r| step as f64 * r.dt);
        let span = |a: Option<u64>| {
            times
                .zip(a)
                .map(|(r, a)| (a as f64 * r.dt, Some(r.steps as f64 * r.dt)))
        };
        let windows = times.and_then(|r| r.verdict);
        // The first step of the last `k` verdict windows.
        let last = |k: u64| windows.map(|v| v.first + (v.count - k) * v.len);
        let of = windows.map_or("the run's".to_string(), |v| format!("the {}", v.count));
        let (prep, what, times) = match over {
            // The linear model's columns say so apart ([`linear_model`]).
            Over::Nothing | Over::LinearModel => return None,
            Over::WholeRun => ("over", "the whole run".to_string(), span(Some(0))),
            Over::MetricsWindow => (
                "over",
                "the last quarter of the run".to_string(),
                span(times.and_then(|r| r.metrics_start)),
            ),
            Over::LastVerdictWindow => (
                "over",
                format!("the last of {of} verdict windows"),
                span(last(1)),
            ),
            Over::LastTwoVerdictWindows => (
                "from",
                format!("the last two of {of} verdict windows"),
                span(last(2)),
            ),
            Over::KeptVerdictWindows => {
                let k = crate::physics::accumulators::KEPT_WINDOWS;
                (
                    "from",
                    format!("the last {} of {of} verdict windows", count_word(k)),
                    span(last(k as u64)),
                )
            }
            Over::SteadyCurve => (
                "over",
                "each wheelset's time on the circular arc".to_string(),
                None,
            ),
            Over::End => (
                "at",
                "the end of the run".to_string(),
                times.and_then(|r| at(r.steps)).map(|t| (t, None)),
            ),
        };
        Some(Measured { prep, what, times })
    }

    /// The times as a figure writes them: `t = 14.75 to 19.67 s`, `t = 30 s`.
    fn times_shown(&self) -> Option<String> {
        self.times.map(|(a, b)| match b {
            Some(b) => format!("t = {} to {} s", fmt_num(a), fmt_num(b)),
            None => format!("t = {} s", fmt_num(a)),
        })
    }

    /// As the subtitle's last item: `t = 14.75 to 19.67 s (the last quarter of the
    /// run)`, or without times `over the last quarter of the run`.
    pub fn subtitle(&self) -> String {
        match self.times_shown() {
            Some(t) => format!("{t} ({})", self.what),
            None => format!("{} {}", self.prep, self.what),
        }
    }

    /// As the caption says it of the quantity `label`: `Peak lateral displacement |y|
    /// over t = 14.75 to 19.67 s, the last quarter of the run.` (after a space).
    pub fn sentence(&self, label: &str) -> String {
        let t = self
            .times_shown()
            .map(|t| format!("{t}, "))
            .unwrap_or_default();
        sentence(&[format!("{label} {} {t}{}", self.prep, self.what)])
    }
}

/// A small count in words, as a sentence writes it ("five"); digits above twelve.
fn count_word(n: usize) -> String {
    const WORDS: [&str; 13] = [
        "zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
        "eleven", "twelve",
    ];
    WORDS
        .get(n)
        .map_or_else(|| n.to_string(), |w| w.to_string())
}

impl Provenance {
    /// The provenance of the result whose manifest is `m`.
    pub fn of(m: &crate::results::manifest::Manifest) -> Provenance {
        Provenance {
            software: build_name(&m.railsweep, &m.commit, &m.commit_dirty),
            backend: m.run.backend.clone(),
            sweep_sha256: m.sweep_sha256.clone(),
            fingerprint: m.fingerprint.clone(),
            times: RunTimes::of(&m.scenario),
        }
    }
}

/// A build of railsweep as the maps name it: `0.1.0 (abc123…)`, `, modified` added
/// where its working tree differed from the commit.
fn build_name(version: &str, commit: &str, dirty: &str) -> String {
    let modified = if dirty == "true" { ", modified" } else { "" };
    format!("{version} ({commit}{modified})")
}

/// The manifest summary shown on `index.html`: (what, value) rows.
pub fn summary_of(m: &crate::results::manifest::Manifest) -> Vec<(String, String)> {
    let counts = m
        .status_counts
        .iter()
        .filter(|(_, &n)| n > 0)
        .map(|(k, n)| format!("{k} {n}"))
        .collect::<Vec<_>>()
        .join(", ");
    let kind = m
        .scenario
        .get("kind")
        .and_then(|k| k.as_str())
        .unwrap_or("?")
        .to_string();
    vec![
        (
            "sweep".into(),
            format!("{} ({})", m.name, m.sweep_file_canonical),
        ),
        ("sweep SHA-256".into(), m.sweep_sha256.clone()),
        ("preset".into(), m.preset.clone()),
        ("scenario".into(), kind),
        (
            "axes".into(),
            m.axes
                .iter()
                .map(|a| a.key().to_string())
                .collect::<Vec<_>>()
                .join(" x "),
        ),
        ("variants".into(), format!("{} ({counts})", m.variants_done)),
        ("back end".into(), m.run.backend.clone()),
        // The build that computed the values, as the maps' `railsweep.computed_by`
        // names it (the page had left out `, modified`).
        (
            "railsweep".into(),
            build_name(&m.railsweep, &m.commit, &m.commit_dirty),
        ),
    ]
}

/// A map ready to be written: the picture, what it shows, and its text chunks.
pub struct Drawn {
    /// The picture.
    pub canvas: Canvas,
    /// The file name in `maps/`.
    pub file: String,
    /// One sentence: what the map shows.
    pub caption: String,
    /// The PNG text chunks.
    pub text: Vec<(String, String)>,
}

/// A map's axes resolved against the sweep.
struct Layout {
    metric_col: usize,
    metric: MapMetric,
    /// Its name, label and scale as shown.
    shown: Shown,
    x: ShownAxis,
    y: Option<ShownAxis>,
    panels: Option<ShownAxis>,
    /// The other axes and, for a slice, the index each takes.
    others: Vec<(ShownAxis, usize)>,
}

/// The most panels a map draws side by side.
pub const MAX_PANELS: usize = 12;

/// The axes a map shows, as positions among the sweep's `keys` (its axes' keys in
/// order): x, y (none: a line plot), panels; with the defaults filled in (x the first
/// axis, y the second unless x alone is given). `Err`: what is wrong with the map's
/// shape, checked the same way by the sweep file's parser (before the run) and by
/// `render`.
pub fn shape(
    keys: &[P],
    lens: &[usize],
    sampled: bool,
    spec: &MapSpec,
) -> std::result::Result<(usize, Option<usize>, Option<usize>), String> {
    let pos = |p: P, what: &str| {
        keys.iter().position(|k| *k == p).ok_or_else(|| {
            format!(
                "{what} `{}` is not swept; swept keys: {}",
                p.key(),
                keys.iter().map(|k| k.key()).collect::<Vec<_>>().join(", ")
            )
        })
    };
    if keys.is_empty() {
        return Err("the sweep has no axes: nothing to map".into());
    }
    let panels = match spec.panels {
        Some(p) => Some(pos(p, "panels")?),
        None => None,
    };
    // x: the first axis the panels do not take.
    let x = match spec.x {
        Some(p) => pos(p, "x")?,
        None => (0..keys.len())
            .find(|&k| Some(k) != panels)
            .ok_or("the panels take the only axis: give x")?,
    };
    let y = match (spec.x, spec.y) {
        (_, Some(p)) => Some(pos(p, "y")?),
        (Some(_), None) => None,
        // The first axis that neither x nor the panels take.
        (None, None) => (0..keys.len()).find(|&k| k != x && Some(k) != panels),
    };
    let shown = [Some(x), y, panels];
    for (i, a) in shown.iter().enumerate() {
        if let Some(a) = a {
            if shown[i + 1..].contains(&Some(*a)) {
                return Err(format!(
                    "`{}` is shown twice (x, y and panels take different axes)",
                    keys[*a].key()
                ));
            }
        }
    }
    for (p, _) in &spec.at {
        if shown.contains(&keys.iter().position(|k| k == p)) {
            return Err(format!(
                "`at` fixes `{}`, which the map shows; `at` is for the axes it does not show",
                p.key()
            ));
        }
    }
    if sampled {
        if y.is_none() {
            return Err("a sampled sweep's map shows its points over two axes: give y (or a second [[axis]])".into());
        }
        if panels.is_some() || !spec.at.is_empty() || spec.others != Reduce::Slice {
            return Err(
                "a sampled sweep's map shows every point: panels, at and others are for grids"
                    .into(),
            );
        }
    }
    if let Some(p) = panels {
        if lens[p] > MAX_PANELS {
            return Err(format!(
                "`{}` has {} values; a map draws at most {MAX_PANELS} panels",
                keys[p].key(),
                lens[p]
            ));
        }
    }
    Ok((x, y, panels))
}

fn resolve(sweep: &Sweep, spec: &MapSpec) -> Result<Layout> {
    let kind = sweep.scenario.kind;
    let metric_col = kind.column(&spec.metric).with_context(|| {
        format!(
            "no metric `{}` in a {} result; metrics: {}",
            spec.metric,
            kind.name(),
            kind.metric_names()
        )
    })?;
    let column = &kind.columns()[metric_col];
    let keys: Vec<P> = sweep.axes.iter().map(|a| a.key).collect();
    let lens: Vec<usize> = sweep.axes.iter().map(|a| a.values.len()).collect();
    let (xk, yk, pk) =
        shape(&keys, &lens, !sweep.is_grid(), spec).map_err(|e| anyhow::anyhow!(e))?;
    let shown = [Some(xk), yk, pk];
    let mut others = Vec::new();
    for k in 0..sweep.axes.len() {
        if shown.contains(&Some(k)) {
            continue;
        }
        let ax = shown_axis(sweep, k);
        let index = match spec.at.iter().find(|(p, _)| *p == ax.key) {
            Some((_, v)) => sweep.axes[k].position(*v).with_context(|| {
                format!(
                    "at: {} = {} is not one of the axis's values",
                    ax.key.key(),
                    params::format_value(ax.key, *v)
                )
            })?,
            None => 0,
        };
        others.push((ax, index));
    }
    let (metric, shown) = metric_of(sweep, column);
    Ok(Layout {
        metric_col,
        metric,
        shown,
        x: shown_axis(sweep, xk),
        y: yk.map(|k| shown_axis(sweep, k)),
        panels: pk.map(|k| shown_axis(sweep, k)),
        others,
    })
}

/// The cells of a map: for each panel and cell, the metric (display units) reduced
/// over the other axes, and whether it is hatched. One `f64` and one flag per cell,
/// whatever the number of variants.
pub struct MapData {
    /// Cells per panel row: `nx * ny`.
    pub nx: usize,
    /// Rows.
    pub ny: usize,
    /// Per panel, row-major values (`NaN`: empty).
    pub values: Vec<Vec<f64>>,
    /// Per panel, [`FLAG_DIVERGED`] where the first hatched status left the cell empty,
    /// [`FLAG_HATCH_BACK`] where only the second did ([`hatch_flag`]).
    pub flags: Vec<Vec<u8>>,
    /// Why the cells that are neither hatched nor valued have no value.
    pub no_value: NoValue,
}

/// Why a map's cells (points) of the no-value grey have no value: the statuses of the
/// variants whose metric is empty (one per cell: its first such variant), and the
/// cells that have no row at all or are a mean over a bound. What the legend and the
/// caption say after "no value" ([`NoValue::words`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NoValue {
    /// The metric's own reason ([`MapMetric::empty`]), said instead of the status of a
    /// variant that was judged (any but `invalid` and `undetermined`).
    own: Option<&'static str>,
    /// A judged variant had no value, for the metric's own reason.
    own_seen: bool,
    /// [`Status::ALL`]'s statuses found, by their position there (bit `i`).
    statuses: u32,
    /// A variant with a status railsweep does not know (a hand-edited file).
    unknown: bool,
    /// A cell without a row in `variants.csv` (a run stopped before it).
    no_row: bool,
    /// A mean over variants of which some lie beyond the range searched.
    mean_of_bound: bool,
}

impl NoValue {
    /// No reason yet, for a metric whose own reason is `own` ([`MapMetric::empty`]).
    fn of(own: Option<&'static str>) -> NoValue {
        NoValue {
            own,
            ..NoValue::default()
        }
    }

    /// Notes status `s` (`None`: unknown) of an empty variant.
    fn add(&mut self, s: Option<Status>) {
        let judged = s.is_some_and(|s| !matches!(s, Status::Invalid | Status::Undetermined));
        if judged && self.own.is_some() {
            self.own_seen = true;
            return;
        }
        match s.and_then(|s| Status::ALL.iter().position(|&a| a == s)) {
            Some(i) => self.statuses |= 1 << i,
            None => self.unknown = true,
        }
    }

    /// The reasons as words: the statuses in [`Status::ALL`]'s order, the metric's own,
    /// then the others (`undetermined, invalid`; `not in the results`); empty when
    /// none is known.
    pub fn words(&self) -> String {
        let mut w: Vec<String> = Status::ALL
            .iter()
            .enumerate()
            .filter(|(i, _)| self.statuses & (1 << i) != 0)
            .map(|(_, s)| s.name().replace('_', " "))
            .collect();
        w.extend(self.own.filter(|_| self.own_seen).map(str::to_string));
        let others = [
            (self.unknown, "of an unknown status"),
            (self.no_row, "not in the results"),
            (self.mean_of_bound, "a mean over a bound"),
        ];
        w.extend(others.iter().filter(|o| o.0).map(|o| o.1.to_string()));
        w.join(", ")
    }

    /// The legend's and caption's words for the grey: `no value (undetermined)`.
    pub fn label(&self) -> String {
        match self.words() {
            w if w.is_empty() => "no value".to_string(),
            w => format!("no value ({w})"),
        }
    }
}

/// [`read_grid`]'s working bits in a cell's flag byte (beside [`FLAG_DIVERGED`], set
/// for a hatched contributor; when it returns a cell's flag is only its hatching,
/// [`FLAG_DIVERGED`], [`FLAG_HATCH_BACK`] or 0): a contributor had no value; some
/// contributor had one; in the reason bits, for a cell not hatched the status of the
/// first contributor without a value ([`Status::ALL`]'s position plus one,
/// [`REASON_UNKNOWN`] for an unknown status, 0: none), for a hatched cell its hatching.
const CELL_EMPTY: u8 = 0x40;
const CELL_SEEN: u8 = 0x80;
const CELL_REASON: u8 = 0x3e;
const REASON_UNKNOWN: u8 = 31;

/// A cell of `variants.csv` as a finite number; `None` for anything else (empty).
fn number(t: &str) -> Option<f64> {
    t.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// Reads the cells of `lay` from `variants.csv` (a grid sweep) in one pass.
fn read_grid(sweep: &Sweep, csv: &Path, lay: &Layout, reduce: Reduce) -> Result<MapData> {
    let read = Read {
        col: lay.metric_col,
        scale: lay.shown.scale,
        hatched: lay.metric.hatched,
        beyond: beyond_of(sweep, &lay.metric),
        empty: lay.metric.empty,
    };
    read_cells(sweep, csv, lay, reduce, &read, number)
}

/// Reads the boolean column `col` (among the scenario's columns) over the cells of
/// `lay` as 1 (true) and 0 (false), reduced as the metric is (a slice's value; the
/// minimum: true for every variant of the cell; the maximum: for some; the mean: the
/// share); `NaN` where a variant has none. One pass over `variants.csv`.
fn read_flags(
    sweep: &Sweep,
    csv: &Path,
    lay: &Layout,
    reduce: Reduce,
    col: usize,
) -> Result<Vec<Vec<f64>>> {
    let flag = |t: &str| match t {
        "true" => Some(1.0),
        "false" => Some(0.0),
        _ => None,
    };
    let read = Read {
        col,
        scale: 1.0,
        hatched: &[],
        beyond: None,
        empty: None,
    };
    Ok(read_cells(sweep, csv, lay, reduce, &read, flag)?.values)
}

/// Dots the cells of `heat`'s panels (the map's grid over `lay`) that show a value (a
/// number, or beyond the range searched) where the 0/1 column of `caveat` is 1 for
/// some variant of the cell (a slice's one, or any of those a minimum, maximum or mean
/// reduces over: a caveat of one is a caveat of the cell), and names them; returns how
/// many cells are dotted. A cell without a value has none to qualify. One pass over
/// `variants.csv`.
fn mark_caveat(
    heat: &mut Heatmap,
    sweep: &Sweep,
    csv: &Path,
    lay: &Layout,
    reduce: Reduce,
    caveat: crate::scenario::Caveat,
) -> Result<usize> {
    let fields = caveat_fields(sweep, csv, lay, reduce, caveat)?;
    let mut count = 0;
    for (panel, field) in heat.panels.iter_mut().zip(fields) {
        panel.flags.resize(field.len().max(panel.flags.len()), 0);
        let shown = panel.values.iter().map(|v| !v.is_nan());
        for ((flag, v), shown) in panel.flags.iter_mut().zip(field).zip(shown) {
            if v > 0.0 && shown {
                *flag |= FLAG_MARKED;
                count += 1;
            }
        }
    }
    heat.marked_label = caveat.legend.to_string();
    Ok(count)
}

/// The column of `caveat` among the scenario's.
fn caveat_column(sweep: &Sweep, caveat: crate::scenario::Caveat) -> Result<usize> {
    sweep
        .scenario
        .kind
        .column(caveat.column)
        .with_context(|| format!("no column `{}` for the map's caveat", caveat.column))
}

/// The 0/1 column of `caveat` over the cells of `lay` (per panel, `NaN` where empty):
/// a slice's variant's, or the largest of those the map's `reduce` takes a cell over
/// (a caveat of one variant is a caveat of the cell). One pass over `variants.csv`.
fn caveat_fields(
    sweep: &Sweep,
    csv: &Path,
    lay: &Layout,
    reduce: Reduce,
    caveat: crate::scenario::Caveat,
) -> Result<Vec<Vec<f64>>> {
    let read = Read {
        col: caveat_column(sweep, caveat)?,
        scale: 1.0,
        hatched: &[],
        beyond: None,
        empty: None,
    };
    // Some variant of the cell: the slice's, or the maximum over the others.
    let some = match reduce {
        Reduce::Slice => Reduce::Slice,
        _ => Reduce::Max,
    };
    Ok(read_cells(sweep, csv, lay, some, &read, number)?.values)
}

/// What [`read_cells`] reads.
struct Read {
    /// The column, among the scenario's.
    col: usize,
    /// The factor to the values shown.
    scale: f64,
    /// The statuses whose cells are hatched, their values not shown.
    hatched: &'static [Status],
    /// Where an empty metric lies beyond the range searched ([`beyond_of`]).
    beyond: Option<(usize, crate::scenario::Beyond)>,
    /// The metric's own reason for an empty value ([`MapMetric::empty`]).
    empty: Option<&'static str>,
}

/// The outcome column (its position among the scenario's) and values that say where
/// `m`'s metric lies beyond the range searched ([`crate::scenario::MapMetric::beyond`]).
fn beyond_of(sweep: &Sweep, m: &MapMetric) -> Option<(usize, crate::scenario::Beyond)> {
    let b = m.beyond?;
    Some((sweep.scenario.kind.column(b.column)?, b))
}

/// The value a map shows for an empty metric beyond the range searched: `+inf` above
/// (the over colour, [`crate::render::heatmap::beyond_colors`]), `-inf` below; `None` for any other empty metric.
fn beyond_value(cols: &[&str], beyond: Option<(usize, crate::scenario::Beyond)>) -> Option<f64> {
    let (col, b) = beyond?;
    match cols.get(col) {
        Some(t) if *t == b.above => Some(f64::INFINITY),
        Some(t) if *t == b.below => Some(f64::NEG_INFINITY),
        _ => None,
    }
}

/// Reads column `read.col` over the cells of `lay`, each text through `parse`
/// (`None`: no value), reduced by `reduce`.
fn read_cells(
    sweep: &Sweep,
    csv: &Path,
    lay: &Layout,
    reduce: Reduce,
    read: &Read,
    parse: impl Fn(&str) -> Option<f64>,
) -> Result<MapData> {
    let nx = lay.x.values.len();
    let ny = lay.y.as_ref().map_or(1, |a| a.values.len());
    let np = lay.panels.as_ref().map_or(1, |a| a.values.len());
    let cells = nx * ny;
    // The map's memory: one f64 and one flag byte per cell, reduced in place (and, for
    // a minimum, maximum or mean, a count of the variants read per cell), moved into
    // the panels without a copy.
    let mut values = vec![vec![f64::NAN; cells]; np];
    let mut flags = vec![vec![0u8; cells]; np];
    let mut counts = if reduce == Reduce::Slice {
        Vec::new()
    } else {
        vec![vec![0u32; cells]; np]
    };
    // The variants a reduced cell reduces over: every combination of the other axes.
    let per_cell: u64 = lay
        .others
        .iter()
        .map(|(a, _)| a.values.len() as u64)
        .product();
    let scale = read.scale;
    for_each_row(csv, sweep, |index, cols| {
        let status = Status::from_name(cols[0]);
        let c = sweep.coords(index);
        for (ax, at) in &lay.others {
            if reduce == Reduce::Slice && c[ax.k] != *at {
                return Ok(());
            }
        }
        let ix = c[lay.x.k];
        let iy = lay.y.as_ref().map_or(0, |a| c[a.k]);
        let ip = lay.panels.as_ref().map_or(0, |a| c[a.k]);
        let cell = iy * nx + ix;
        let (v, f) = (&mut values[ip][cell], &mut flags[ip][cell]);
        if let Some(n) = counts.get_mut(ip) {
            n[cell] += 1;
        }
        // A hatched status's cell is hatched, value or not (a limit cycle's growth rate
        // is the beating of a bounded amplitude, not a rate of growth).
        let hatch = hatch_flag(read.hatched, status);
        let hatched = hatch != 0;
        let parsed = cols.get(read.col).and_then(|t| parse(t));
        let shown = parsed.or_else(|| beyond_value(cols, read.beyond));
        match shown.filter(|_| !hatched) {
            Some(x) => {
                let x = x * scale;
                *v = if *f & CELL_SEEN == 0 {
                    x
                } else {
                    match reduce {
                        Reduce::Slice => x,
                        Reduce::Min => v.min(x),
                        Reduce::Max => v.max(x),
                        Reduce::Mean => *v + x,
                    }
                };
                *f |= CELL_SEEN;
            }
            _ => {
                *f |= CELL_EMPTY;
                if hatched {
                    // The hatching in the reason bits (a hatched cell has no grey to
                    // name): the first status's wins over the second's (a minimum,
                    // maximum or mean over a diverged run and a limit cycle is
                    // hatched as diverged).
                    let held = if *f & FLAG_DIVERGED != 0 {
                        *f & CELL_REASON
                    } else {
                        CELL_REASON
                    };
                    *f = (*f & !CELL_REASON) | FLAG_DIVERGED | (hatch << 1).min(held);
                } else if *f & CELL_REASON == 0 {
                    let code = status.and_then(|s| Status::ALL.iter().position(|&a| a == s));
                    *f |= code.map_or(REASON_UNKNOWN, |i| i as u8 + 1) << 1;
                }
            }
        }
        Ok(())
    })?;
    let mut no_value = NoValue::of(read.empty);
    for p in 0..np {
        for cell in 0..cells {
            let f = &mut flags[p][cell];
            let grey = *f & FLAG_DIVERGED == 0;
            // Some of the variants a reduced cell reduces over have no row (a run
            // stopped before them).
            let rows_missing = counts.get(p).is_some_and(|n| u64::from(n[cell]) < per_cell);
            // A cell with any empty contributor, or any without a row, is empty: a
            // minimum, maximum or mean over part of the variants is not the map's value.
            if *f & CELL_EMPTY != 0 || *f & CELL_SEEN == 0 || rows_missing {
                values[p][cell] = f64::NAN;
                if grey {
                    match (*f & CELL_REASON) >> 1 {
                        0 => no_value.no_row = true,
                        REASON_UNKNOWN => no_value.add(None),
                        code => no_value.add(Status::ALL.get(code as usize - 1).copied()),
                    }
                }
            } else if reduce == Reduce::Mean {
                let n = &counts[p];
                // A mean over a variant known only to lie beyond the range searched
                // (±inf) is not known to lie there too: empty.
                let mean = values[p][cell] / n[cell] as f64;
                values[p][cell] = if mean.is_finite() { mean } else { f64::NAN };
                no_value.mean_of_bound |= !mean.is_finite();
            }
            *f = if *f & FLAG_DIVERGED != 0 {
                (*f & CELL_REASON) >> 1
            } else {
                0
            };
        }
    }
    Ok(MapData {
        nx,
        ny,
        values,
        flags,
        no_value,
    })
}

/// Calls `f` with the index and the metric cells (as text, from `status` on) of every
/// row of `variants.csv`, in the order of the scenario's table
/// ([`crate::scenario::ScenarioKind::columns`]) whatever the order of the file's: its
/// header finds each column by name and unit ([`csv_columns`]), so a result written by
/// another build of railsweep, with other columns, is read by name (the columns a map
/// needs are checked before it is drawn, [`check_columns`]; one the file does not have
/// is read as empty). Until 2026-12-25 the cells were read by their place in today's
/// table: a column added to it would have shifted every later one of an older result.
fn for_each_row(
    csv: &Path,
    sweep: &Sweep,
    mut f: impl FnMut(u64, &[&str]) -> Result<()>,
) -> Result<u64> {
    let (n_axes, n_variants) = (sweep.axes.len(), sweep.len());
    let file = std::fs::File::open(csv).with_context(|| format!("reading {}", csv.display()))?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(std::io::BufReader::new(file));
    let positions = csv_columns(sweep, csv, reader.headers()?)?;
    let in_place = positions.iter().enumerate().all(|(k, p)| *p == Some(k));
    let mut rec = csv::StringRecord::new();
    let mut rows = 0u64;
    // Bounded by the file: one record per iteration.
    while reader
        .read_record(&mut rec)
        .with_context(|| format!("{}: malformed row", csv.display()))?
    {
        let cols: Vec<&str> = rec.iter().collect();
        let line = rec.position().map_or(0, |p| p.line());
        let index: u64 = cols
            .first()
            .and_then(|c| c.parse().ok())
            .with_context(|| format!("{}:{line}: no index", csv.display()))?;
        if index >= n_variants {
            bail!(
                "{}:{line}: variant {index}, but the sweep has {n_variants}",
                csv.display()
            );
        }
        if cols.len() < 1 + n_axes + 1 {
            bail!("{}:{line}: a row without its cells", csv.display());
        }
        let cells = &cols[1 + n_axes..];
        if in_place {
            f(index, cells)?;
        } else {
            let ordered: Vec<&str> = positions
                .iter()
                .map(|p| p.and_then(|p| cells.get(p).copied()).unwrap_or(""))
                .collect();
            f(index, &ordered)?;
        }
        rows += 1;
    }
    Ok(rows)
}

/// Where each of the scenario's columns is among the metric cells of `csv`'s rows
/// (after `index` and the axes), by its header (`None`: the file has no such column,
/// name and unit); an error when the header does not start with `index` and the
/// sweep's axes.
fn csv_columns(
    sweep: &Sweep,
    csv: &Path,
    header: &csv::StringRecord,
) -> Result<Vec<Option<usize>>> {
    let n_axes = sweep.axes.len();
    let axes: Vec<String> = sweep.axes.iter().map(|a| axis_header(a.key)).collect();
    let start: Vec<&str> = header.iter().take(1 + n_axes).collect();
    if start.first() != Some(&"index")
        || start[1..] != axes.iter().map(String::as_str).collect::<Vec<_>>()[..]
    {
        bail!(
            "{}: its header starts `{}`, not `index` and the sweep's axes (`{}`): not this sweep's results",
            csv.display(),
            start.join(","),
            axes.join(",")
        );
    }
    let cells: Vec<&str> = header.iter().skip(1 + n_axes).collect();
    Ok(sweep
        .scenario
        .kind
        .columns()
        .iter()
        .map(|c| {
            let name = header_name(c);
            cells.iter().position(|h| *h == name)
        })
        .collect())
}

/// The columns map `spec` reads from `variants.csv`: `status`, its metric, and those of
/// its stability boundary, caveat, range beyond the search and shared colour scale.
fn columns_read(sweep: &Sweep, spec: &MapSpec) -> Result<Vec<&'static Column>> {
    let kind = sweep.scenario.kind;
    let lay = resolve(sweep, spec)?;
    let m = &lay.metric;
    let mut names = vec!["status", m.column];
    names.extend(flag_boundary(spec, m).map(|(c, _)| c));
    names.extend(m.caveat.map(|c| c.column));
    names.extend(m.beyond.map(|b| b.column));
    names.extend(m.shares.iter().copied());
    Ok(names
        .into_iter()
        .filter_map(|n| kind.columns().iter().find(|c| c.name == n))
        .collect())
}

/// Checks, before anything is drawn, that `dir/variants.csv` has every column the maps
/// of `set` read (by name and unit): a result computed by an older build of railsweep
/// lacks the columns added since, and its map of one would be all "no value". The
/// error names the file, the column, the map and the build that computed the result,
/// and what to do.
pub fn check_columns(
    dir: &Path,
    sweep: &Sweep,
    specs: &[MapSpec],
    only: Option<usize>,
    computed_by: &str,
) -> Result<(), String> {
    let csv = dir.join("variants.csv");
    let header = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_path(&csv)
        .and_then(|mut r| r.headers().cloned())
        .map_err(|e| format!("{}: {e}", csv.display()))?;
    let present = csv_columns(sweep, &csv, &header).map_err(|e| format!("{e:#}"))?;
    let columns = sweep.scenario.kind.columns();
    for (i, spec) in specs.iter().enumerate() {
        if only.is_some_and(|k| k != i + 1) || spec.metric.is_empty() {
            continue;
        }
        let read = columns_read(sweep, spec)
            .map_err(|e| format!("map {} ({}): {e:#}", i + 1, spec.metric))?;
        for c in read {
            let k = columns.iter().position(|x| x.name == c.name);
            if k.is_some_and(|k| present[k].is_none()) {
                let has: Vec<&str> = columns
                    .iter()
                    .zip(&present)
                    .filter(|(c, p)| p.is_some() && c.name != "status" && c.name != "reason")
                    .map(|(c, _)| c.name)
                    .collect();
                return Err(format!(
                    "{}: no column `{}` for map {} ({}): the result was computed by {computed_by}, whose {} rows do not have it; rerun the sweep with this railsweep to map it (`railsweep run {} --out {} --force`), or map one of the columns it has: {}",
                    csv.display(),
                    header_name(c),
                    i + 1,
                    spec.metric,
                    sweep.scenario.kind.name(),
                    sweep.path.display(),
                    dir.display(),
                    has.join(", ")
                ));
            }
        }
    }
    Ok(())
}

/// The title: the sweep's name, the metric, and the speed where the scenario has one
/// speed (not when speed is swept: then its value is among the fixed ones).
fn title(sweep: &Sweep, lay: &Layout) -> String {
    format!(
        "{}: {}{}",
        sweep.name,
        lay.shown.quantity,
        speed_of(sweep, &lay.metric)
    )
}

/// The speed a map's title (and caption) gives after the metric: ` at 120 km/h` (the
/// scenario's one speed), ` (searched from 3.6 to 540 km/h)` (a search's range), or
/// nothing (speed
/// swept, or a metric without).
fn speed_of(sweep: &Sweep, m: &MapMetric) -> String {
    let speed_swept = sweep.axes.iter().any(|a| a.key == P::Speed);
    match m.title_speed {
        TitleSpeed::AtSpeed if !speed_swept => {
            format!(" at {} km/h", fmt_num(sweep.scenario.speed * 3.6))
        }
        // "searched": a review read the bare range after the hysteresis as the range
        // of its values.
        TitleSpeed::SearchRange => format!(
            " (searched from {} to {} km/h)",
            fmt_num(sweep.scenario.search.from * 3.6),
            fmt_num(sweep.scenario.search.to * 3.6)
        ),
        _ => String::new(),
    }
}

/// What the legend calls the cells beyond the range searched (above, below), in the
/// title's speeds; empty for a metric without ([`crate::scenario::MapMetric::beyond`]).
fn beyond_labels(sweep: &Sweep, m: &MapMetric) -> (String, String) {
    if m.beyond.is_none() {
        return (String::new(), String::new());
    }
    let s = &sweep.scenario.search;
    (
        format!("stable to {} km/h (above the range)", fmt_num(s.to * 3.6)),
        format!(
            "unstable at {} km/h (below the range)",
            fmt_num(s.from * 3.6)
        ),
    )
}

/// Where some cell (or point) lies beyond the range searched, the colour bar reaches
/// the search's end on that side (display units), so that its end is that bound and
/// its triangle past it the cells beyond (a V_B found at 329 km/h had been drawn as
/// the cells stable to 360 km/h were).
fn reach_the_range_searched(heat: &mut Heatmap, sweep: &Sweep, lay: &Layout) {
    if lay.metric.beyond.is_none() {
        return;
    }
    let values = heat
        .panels
        .iter()
        .flat_map(|p| p.values.iter())
        .chain(heat.points.iter().map(|p| &p.2));
    heat.range = span_of(values.copied(), sweep, lay);
}

/// The span of `values`' finite members, reaching the search's end on a side where
/// some value lies beyond it (`±inf`) and `lay`'s metric has a search
/// ([`MapMetric::beyond`]; display units), that end alone where no value is finite
/// (a line plot marks such values at the end); `None` with neither: the colour range
/// of a map of them.
fn span_of(values: impl Iterator<Item = f64>, sweep: &Sweep, lay: &Layout) -> Option<(f64, f64)> {
    let mut span: Option<(f64, f64)> = None;
    let mut grow = |v: f64| span = Some(span.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))));
    let (mut above, mut below) = (false, false);
    for v in values {
        if v.is_finite() {
            grow(v);
        }
        above |= v == f64::INFINITY;
        below |= v == f64::NEG_INFINITY;
    }
    if lay.metric.beyond.is_some() {
        let s = &sweep.scenario.search;
        if above {
            grow(s.to * lay.shown.scale);
        }
        if below {
            grow(s.from * lay.shown.scale);
        }
    }
    span
}

/// Widens the colour range of `heat`, the map `spec` of `lay`'s metric, to span its
/// companions' values too ([`MapMetric::shares`]: V_B's map and V_A's on one scale,
/// so that one colour is one speed on both), each read over the same cells (or
/// points) as `lay`'s and reaching the search's ends as its own would
/// ([`span_of`]). Returns the companions it spanned (their quantities, for the
/// caption); none where the scenario has no such column. The companions are speeds,
/// unsigned: a shared range is not centred on zero as a signed metric's own is.
fn share_the_range(
    heat: &mut Heatmap,
    sweep: &Sweep,
    csv: &Path,
    spec: &MapSpec,
    lay: &Layout,
) -> Result<Vec<&'static str>> {
    let (range, shared) = companions_span(heat.value_range(), sweep, csv, spec, lay)?;
    if !shared.is_empty() {
        heat.range = range;
    }
    Ok(shared)
}

/// A range of values, `(lo, hi)` in display units.
type Span = (f64, f64);

/// `own` (a map's own range) widened by the span of the companions of `lay`'s metric
/// ([`MapMetric::shares`]), each read over the same cells, points or line points as
/// map `spec` ([`span_of`]), and the companions read (their quantities, for the
/// caption): the range [`share_the_range`] colours a map over, and a line plot's y
/// axis spans ([`crate::render::Panel::y_span`]).
fn companions_span(
    own: Option<(f64, f64)>,
    sweep: &Sweep,
    csv: &Path,
    spec: &MapSpec,
    lay: &Layout,
) -> Result<(Option<Span>, Vec<&'static str>)> {
    let mut range = own;
    let mut shared = Vec::new();
    for &column in lay.metric.shares {
        if sweep.scenario.kind.column(column).is_none() {
            continue;
        }
        let other = MapSpec {
            metric: column.to_string(),
            ..spec.clone()
        };
        let lc = resolve(sweep, &other)?;
        let span = if sweep.is_grid() {
            let data = read_grid(sweep, csv, &lc, spec.others)?;
            span_of(data.values.into_iter().flatten(), sweep, &lc)
        } else {
            let (points, _) = read_points(sweep, csv, &lc)?;
            span_of(points.into_iter().map(|p| p.2), sweep, &lc)
        };
        if let Some((lo, hi)) = span {
            range = Some(range.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
        }
        shared.push(lc.shown.quantity);
    }
    Ok((range, shared))
}

/// A number as a label: up to 4 significant digits, no trailing zeros.
fn fmt_num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let d = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.d$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Value `v` (SI) of `key` as a figure writes it: in the unit shown (`1 MN/m`,
/// `120 km/h`, `1 kN·m·s/rad`: [`typeset_unit`]), choices and booleans by name
/// ([`shown_name`]).
fn value_shown(key: P, v: f64) -> String {
    match key.spec().kind {
        Kind::Real { .. } => input_value(key, v),
        _ => shown_name(key, v),
    }
}

/// A choice or boolean value as a figure writes it: the choice's shown name
/// ([`params::shown_choice`]: `IRW`), `on` or `off`. Both read back as input.
fn shown_name(key: P, v: f64) -> String {
    match key.spec().kind {
        Kind::Bool => (if v != 0.0 { "on" } else { "off" }).to_string(),
        _ => params::shown_choice(&params::format_value(key, v)).to_string(),
    }
}

/// `quantity = value` for axis `k` at `v`, as a figure writes it (panel titles,
/// legends, fixed values): the quantity by its label ([`params::Spec::label`]).
fn shown_setting(sweep: &Sweep, k: usize, v: f64) -> String {
    setting_shown(sweep.axes[k].key, v)
}

/// Parameter `key` at value `v` (SI) as a figure's fixed values and panel titles name
/// it: `label = value` (`wheelset kind = IRW`), and a curve radius of 0 as what it
/// means, `tangent track` ("curve radius R = 0 m" read as a curve of no radius).
fn setting_shown(key: P, v: f64) -> String {
    if key == P::TrackRadius && v == 0.0 {
        return "tangent track".to_string();
    }
    format!("{} = {}", key.spec().label, value_shown(key, v))
}

/// Value `v` (SI) of parameter `key` in the unit a map shows it in ([`display_unit`]):
/// `1 MN/m`, `120 km/h`; choices and booleans by name.
pub fn format_axis_value(key: P, v: f64) -> String {
    match shown_unit(key) {
        Some((u, scale)) => {
            if u == "-" {
                fmt_num(v * scale)
            } else {
                format!("{} {u}", fmt_num(v * scale))
            }
        }
        _ => params::format_value(key, v),
    }
}

/// The grid point of axis `ax` that value `v` (SI) names: the value itself (within
/// [`crate::sweep::Axis::position`]'s 1e-9), else the one grid point a map shows as it
/// shows `v` (to four significant figures: `1.778 MN/m` names 1,778,279 N/m, a log
/// range's point, as the map's subtitle and the error lists write it); `None` when no
/// grid point, or more than one, is shown so.
pub fn grid_point(ax: &crate::sweep::Axis, v: f64) -> Option<usize> {
    ax.position(v).or_else(|| {
        let shown = format_axis_value(ax.key, v);
        let mut hits =
            (0..ax.values.len()).filter(|&i| format_axis_value(ax.key, ax.values[i]) == shown);
        let first = hits.next()?;
        hits.next().is_none().then_some(first)
    })
}

/// How [`fixed_values`] names the parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Naming {
    /// By quantity, as the figure shows them: `wheelset kind = IRW`.
    Labels,
    /// By key, values as input reads them: `wheelset.kind = irw` (the PNG text chunk
    /// and the caption, which name the run's parameters for a reader with the sweep
    /// file).
    Keys,
}

impl Naming {
    /// Parameter `p`'s name: its label or its key.
    fn name(self, p: P) -> &'static str {
        match self {
            Naming::Labels => p.spec().label,
            Naming::Keys => p.key(),
        }
    }

    /// `key = value` for `p` at `v` (SI): [`setting_shown`] or [`setting_keyed`].
    fn setting(self, p: P, v: f64) -> String {
        match self {
            Naming::Labels => setting_shown(p, v),
            Naming::Keys => setting_keyed(p, v),
        }
    }
}

/// The subtitle (or, by key, the text chunk `railsweep.fixed`): the preset, the
/// values `[set]` gives it (in file order; the parser refuses a key both set and
/// swept), and the
/// values the other axes take, each with its place among the axis's values
/// (`clutch damping = 1 kN·m·s/rad (slice 1 of 8)`), or how they are reduced.
fn fixed_values(sweep: &Sweep, lay: &Layout, reduce: Reduce, naming: Naming) -> String {
    let name = |k: usize| naming.name(sweep.axes[k].key);
    let mut parts = vec![format!("preset {}", sweep.preset)];
    // `key = value`, as the naming names it.
    let setting = |p: P, v: f64| naming.setting(p, v);
    let set: Vec<P> = sweep
        .set
        .iter()
        .filter_map(|(k, _)| P::from_key(k))
        .collect();
    parts.extend(set.iter().map(|&p| setting(p, sweep.base.get(p))));
    // The contact model, where neither `[set]` nor an axis names it.
    let geometry = sweep.base.get(P::ContactGeometry);
    parts.extend(
        model_switches(geometry)
            .iter()
            .filter(|p| !set.contains(p) && !sweep.axes.iter().any(|a| a.key == **p))
            .map(|&p| setting(p, sweep.base.get(p))),
    );
    if !sweep.is_grid() {
        // The sampled axes the map does not show vary from point to point too: a
        // point's colour is not the shown axes' alone.
        let shown = [Some(lay.x.k), lay.y.as_ref().map(|a| a.k)];
        let others: Vec<&str> = (0..sweep.axes.len())
            .filter(|k| !shown.contains(&Some(*k)))
            .map(name)
            .collect();
        parts.push(match others.as_slice() {
            [] => format!("all {} points", sweep.len()),
            [a] => format!("all {} points, {a} sampled too", sweep.len()),
            [init @ .., last] => format!(
                "all {} points, {} and {last} sampled too",
                sweep.len(),
                init.join(", ")
            ),
        });
    } else if reduce == Reduce::Slice {
        for (ax, i) in &lay.others {
            let values = &sweep.axes[ax.k].values;
            let at = setting(ax.key, values[*i]);
            // A swept axis the map slices is not a fixed setting of the run: say which
            // of its values this is (a review read `clutch.damping = 1 kN·m·s/rad`, the
            // first of 8, as the sweep's damping).
            parts.push(match values.len() {
                1 => at,
                n => format!("{at} (slice {} of {n})", i + 1),
            });
        }
    } else if !lay.others.is_empty() {
        parts.push(format!(
            "{} over {}",
            reduce.name(),
            lay.others
                .iter()
                .map(|(a, _)| name(a.k))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    parts.join(", ")
}

/// The model a map of a linear-model column ([`Over::LinearModel`]) shows, with what it
/// leaves out of the sweep's own: `linear model (without creep law = saturated and
/// flange contact = on; clutch stuck)`. A swept key the model leaves out is named as
/// swept (`without creep law (swept)`), and where the sweep has a DCW the clutch's
/// linearisation is said: stuck, open, or stuck where the stick torque is above 0.
/// The review of 2026-12-25 read a V_A map captioned "creep law = saturated, flange
/// contact = on" (the sweep's, for its V_B) as the saturated model's, and its bands
/// along the stick torque, which the stuck linearisation does not see, as a finding.
fn linear_model(sweep: &Sweep, naming: Naming) -> String {
    let name = |p: P| naming.name(p);
    let axis = |p: P| sweep.axes.iter().find(|a| a.key == p);
    let left = crate::stability::left_out(&sweep.base);
    let without: Vec<String> = crate::stability::LEFT_OUT
        .into_iter()
        .filter_map(|p| match axis(p) {
            Some(_) => Some(format!("{} (swept)", name(p))),
            None => left
                .contains(&p)
                .then(|| naming.setting(p, sweep.base.get(p))),
        })
        .collect();
    let values = |p: P| match axis(p) {
        Some(a) => a.values.clone(),
        None => vec![sweep.base.get(p)],
    };
    let dcw = values(P::WheelsetKind)
        .iter()
        .any(|&k| WheelsetKind::ALL.get(k as usize) == Some(&WheelsetKind::Dcw));
    let mut inside = Vec::new();
    match without.as_slice() {
        [] => {}
        [one] => inside.push(format!("without {one}")),
        [init @ .., last] => inside.push(format!("without {} and {last}", init.join(", "))),
    }
    if dcw {
        let torques = values(P::ClutchStickTorque);
        let stuck = torques.iter().filter(|&&m| m > 0.0).count();
        inside.push(match stuck {
            0 => "clutch linearised open".to_string(),
            n if n == torques.len() => "clutch linearised stuck".to_string(),
            _ => format!(
                "clutch linearised stuck where {} > 0",
                name(P::ClutchStickTorque)
            ),
        });
    }
    match inside.is_empty() {
        true => "linear model".to_string(),
        false => format!("linear model ({})", inside.join("; ")),
    }
}

/// The parameters of the contact model that every map's fixed values name, from the
/// preset where the sweep does not set or sweep them: the contact geometry, the creep
/// law, the flange contact, and with `contact.geometry = profiles` (value `geometry`)
/// the two profiles. None of them shows in the picture, and each changes every number
/// on it: the review of 2026-12-25 read the quickstart's 26 mm peak |y| against its
/// 9 mm flange clearance without being told that flange contact was off.
fn model_switches(geometry: f64) -> &'static [P] {
    const CONE: [P; 3] = [P::ContactGeometry, P::ContactModel, P::FlangeEnabled];
    const PROFILES: [P; 5] = [
        P::ContactGeometry,
        P::WheelProfile,
        P::RailProfile,
        P::ContactModel,
        P::FlangeEnabled,
    ];
    if geometry == 0.0 {
        &CONE
    } else {
        &PROFILES
    }
}

/// Parameter `key` at value `v` (SI) as the caption and the text chunk name it, by key
/// and as input reads it back (`track.radius = 0 m`), a curve radius of 0 followed by
/// what it means (`track.radius = 0 m (tangent track)`: a review read the bare
/// `0 m` as a curve of no radius).
fn setting_keyed(key: P, v: f64) -> String {
    let said = format!("{} = {}", key.key(), input_value(key, v));
    if key == P::TrackRadius && v == 0.0 {
        return format!("{said} (tangent track)");
    }
    said
}

/// Value `v` (SI) of `key` as input reads it back, in the unit a map shows
/// (`1 MN/m`, `1 kN·m·s/rad`), choices by their names (`irw`).
fn input_value(key: P, v: f64) -> String {
    typeset_unit(&format_axis_value(key, v))
}

/// The boolean column whose edge a map draws as its stability boundary, and what the
/// legend calls it: the metric's [`Boundary::Flag`] when the map asks for no levels of
/// its own.
fn flag_boundary(spec: &MapSpec, m: &MapMetric) -> Option<(&'static str, &'static str)> {
    match (&spec.contour, m.boundary) {
        (Levels::Default, Some(Boundary::Flag { column, legend })) => Some((column, legend)),
        _ => None,
    }
}

/// The contour levels of a map (display units) for cells in `range`.
fn levels(spec: &MapSpec, lay: &Layout, range: Option<(f64, f64)>) -> Vec<ContourLevel> {
    let (m, scale) = (&lay.metric, lay.shown.scale);
    let vals: Vec<f64> = match &spec.contour {
        Levels::Values(v) => v.iter().map(|x| x * scale).collect(),
        Levels::Default => match (m.boundary, range) {
            (Some(Boundary::Level { value, unstable }), _) => {
                return vec![ContourLevel {
                    value: value * scale,
                    label: fmt_num(value * scale),
                    ticks: Some(unstable),
                }];
            }
            // Drawn from its own column ([`read_flags`]), not as a level of the metric.
            (Some(Boundary::Flag { .. }), _) => Vec::new(),
            (None, Some((lo, hi))) => round_levels(lo, hi, AUTO_LEVELS),
            (None, None) => Vec::new(),
        },
    };
    vals.into_iter()
        .map(|v| ContourLevel {
            value: v,
            label: fmt_num(v),
            ticks: None,
        })
        .collect()
}

/// Draws map `spec` (the `number`-th of the result, from 1) of the finished result
/// whose `variants.csv` is `csv`, at `size` pixels.
pub fn draw(
    sweep: &Sweep,
    csv: &Path,
    spec: &MapSpec,
    number: usize,
    size: (u32, u32),
    prov: &Provenance,
    painter: &Painter<'_>,
) -> Result<Drawn> {
    let lay = resolve(sweep, spec)?;
    let m = lay.metric;
    let colormap = spec.colormap.unwrap_or(m.colormap);
    let title = title(sweep, &lay);
    let quantity = lay.shown.quantity;
    let fixed_keys = fixed_values(sweep, &lay, spec.others, Naming::Keys);
    // The subtitle: the fixed values, then the stretch of the run the metric was
    // measured over (also a sentence of the caption).
    let column = &sweep.scenario.kind.columns()[lay.metric_col];
    let measured = Measured::of(column.over, prov.times.as_ref());
    let mut subtitle = fixed_values(sweep, &lay, spec.others, Naming::Labels);
    if let Some(m) = &measured {
        write!(subtitle, "; {}", m.subtitle()).ok();
    }
    let mut over = measured
        .map(|m| m.sentence(column.label))
        .unwrap_or_default();
    // A linear-model column says which model, and what of the sweep it leaves out.
    if column.over == Over::LinearModel {
        write!(subtitle, "; {}", linear_model(sweep, Naming::Labels)).ok();
        over.push_str(&sentence(&[format!(
            "{} is from the {}",
            column.label,
            linear_model(sweep, Naming::Keys)
        )]));
    }
    // The caption names each axis by quantity and by key.
    let named = |a: &ShownAxis| format!("{} ({})", a.key.spec().label, a.key.key());
    // The metric as the title names it, with its speed (the caption stands alone on
    // `index.html`).
    let quantity = format!("{quantity}{}", speed_of(sweep, &m));
    let shown = match (&lay.y, sweep.is_grid()) {
        (_, false) => format!("{quantity} at the sampled points"),
        (Some(y), true) => format!("{quantity} over {} and {}", named(&lay.x), named(y)),
        (None, true) => format!("{quantity} against {}", named(&lay.x)),
    };
    let hatched_label = Hatches::of(&m);
    let kind = match (sweep.is_grid(), &lay.y) {
        (false, _) => Drawing::Points(colormap),
        (true, None) => Drawing::Line,
        (true, Some(_)) => Drawing::Cells(colormap),
    };
    // What the picture shows besides its colours (its legend's entries, its lines),
    // known once it is drawn: the caption says that and no more.
    let (canvas, shows, lines, no_value, shared) = if !sweep.is_grid() {
        let words = (title.as_str(), subtitle.as_str(), &hatched_label);
        let (canvas, shows, no_value, shared, shapes, marked) =
            draw_points(sweep, csv, spec, &lay, colormap, words, size)?;
        let lines = MapLines {
            shapes,
            marks: caveat_marks(&m, marked, true),
            ..MapLines::default()
        };
        (canvas, shows, lines, no_value, shared)
    } else if lay.y.is_none() {
        let words = (title.as_str(), subtitle.as_str(), &hatched_label);
        let (fig, no_value, shared) = line_plot(sweep, csv, spec, &lay, words, size)?;
        let p = &fig.panels[0];
        let shows = p.contents();
        // A series that draws nothing is no line at all: the caption names it.
        let empty = p.series.iter().filter(|s| p.draws_nothing(s));
        let lines = MapLines {
            empty: empty.map(|s| s.label.clone()).collect(),
            marks: caveat_marks(&m, p.caveated_points(), true),
            ..MapLines::default()
        };
        (fig.render(), shows, lines, no_value, shared)
    } else {
        let data = read_grid(sweep, csv, &lay, spec.others)?;
        let no_value = data.no_value.clone();
        let y = lay.y.as_ref().expect("a 2-d map has y");
        let mut heat = Heatmap::new(lay.x.heat_axis(), y.heat_axis(), Vec::new());
        // The stability boundary from its own column, where the map asks for no
        // levels of its own: a second pass over the file, one f64 a cell.
        let mut fields = match flag_boundary(spec, &m) {
            Some((column, legend)) => {
                let col =
                    sweep.scenario.kind.column(column).with_context(|| {
                        format!("no column `{column}` for the stability boundary")
                    })?;
                heat.boundary = Some(BoundaryLine {
                    level: 0.5,
                    legend: legend.to_string(),
                    ticks: Some(Side::Above),
                });
                read_flags(sweep, csv, &lay, spec.others, col)?
            }
            None => Vec::new(),
        }
        .into_iter();
        heat.panels = data
            .values
            .into_iter()
            .zip(data.flags)
            .enumerate()
            .map(|(p, (values, flags))| HeatPanel {
                title: lay
                    .panels
                    .as_ref()
                    .map(|a| shown_setting(sweep, a.k, sweep.axes[a.k].values[p]))
                    .unwrap_or_default(),
                values,
                flags,
                boundary: fields.next().unwrap_or_default(),
            })
            .collect();
        heat.title = title.clone();
        heat.subtitle = subtitle.clone();
        heat.colorbar_label = lay.shown.label.clone();
        heat.colormap = colormap;
        heat.signed = m.colormap.is_diverging();
        heat.hatched_label = hatched_label.first.clone();
        heat.hatched_back_label = hatched_label.back.clone();
        heat.no_value_label = no_value.label();
        (heat.above_label, heat.below_label) = beyond_labels(sweep, &lay.metric);
        reach_the_range_searched(&mut heat, sweep, &lay);
        let shared = share_the_range(&mut heat, sweep, csv, spec, &lay)?;
        heat.width = size.0;
        heat.height = size.1;
        heat.contours = levels(spec, &lay, heat.value_range());
        let marked = match m.caveat {
            Some(c) => mark_caveat(&mut heat, sweep, csv, &lay, spec.others, c)?,
            None => 0,
        };
        let mut shows = heat.contents();
        // Levels chosen for the map (round values over its range) that no line shows
        // are left out, of the colour bar too; a level asked for is named as not
        // reached.
        if matches!((&spec.contour, m.boundary), (Levels::Default, None)) {
            let mut drawn = shows.levels.iter();
            heat.contours.retain(|_| *drawn.next().unwrap_or(&false));
            shows.levels.retain(|&d| d);
        }
        let lines = MapLines {
            boundary: heat
                .boundary
                .as_ref()
                .map(|b| (b.legend.clone(), b.ticks.is_some())),
            levels: heat
                .contours
                .iter()
                .zip(&shows.levels)
                .map(|(c, &d)| (c.value, d, c.ticks))
                .collect(),
            ..MapLines::default()
        };
        let (canvas, plot) = heat.render_layout(painter)?;
        let lines = MapLines {
            marks: caveat_marks(&m, marked, plot.is_some_and(|p| heat.dots_fit(p))),
            ..lines
        };
        (canvas, shows, lines, no_value, shared)
    };
    let (above, below) = beyond_labels(sweep, &m);
    let no_value = no_value.label();
    let words = Words {
        hatched: &hatched_label,
        no_value: &no_value,
        above: &above,
        below: &below,
        unit: &lay.shown.unit,
    };
    // Companion maps on one colour scale say so: a colour is the same speed on both;
    // a line plot's on one y range, a height is.
    let shared = match (shared.as_slice(), kind) {
        ([], _) => String::new(),
        (names, Drawing::Line) => format!(
            " Drawn over one y range with the plot of {}.",
            names.join(" and ")
        ),
        (names, _) => format!(
            " Coloured on one scale with the map of {}.",
            names.join(" and ")
        ),
    };
    let caption = crate::render::font::plain(&format!(
        "{shown}{}; {fixed_keys}.{over}{}{shared}",
        lay.panels
            .as_ref()
            .map(|p| {
                let what = if lay.y.is_some() { "panel" } else { "line" };
                format!(", one {what} per {}", named(p))
            })
            .unwrap_or_default(),
        what_it_shows(kind, &shows, &lines, &words)
    ));
    let mut file = format!("{number:02}-{}", m.column);
    if let Some(y) = &lay.y {
        write!(file, "-{}-{}", lay.x.key.key(), y.key.key()).ok();
    } else {
        write!(file, "-{}", lay.x.key.key()).ok();
    }
    file.push_str(".png");
    let text = vec![
        ("Title".to_string(), crate::render::font::plain(&title)),
        ("Description".to_string(), caption.clone()),
        (
            "Software".to_string(),
            format!(
                "railsweep {}",
                build_name(
                    crate::results::manifest::VERSION,
                    crate::results::manifest::COMMIT,
                    crate::results::manifest::DIRTY
                )
            ),
        ),
        (
            "railsweep.computed_by".to_string(),
            format!("railsweep {}", prov.software),
        ),
        (
            "Source".to_string(),
            format!("railsweep back end {}", prov.backend),
        ),
        ("railsweep.sweep".to_string(), sweep.name.clone()),
        (
            "railsweep.sweep_sha256".to_string(),
            prov.sweep_sha256.clone(),
        ),
        (
            "railsweep.fingerprint".to_string(),
            prov.fingerprint.clone(),
        ),
        (
            "railsweep.metric".to_string(),
            format!(
                "{} [{}]",
                m.column,
                sweep.scenario.kind.columns()[lay.metric_col].unit
            ),
        ),
        ("railsweep.fixed".to_string(), fixed_keys),
    ];
    Ok(Drawn {
        canvas,
        file,
        caption,
        text,
    })
}

/// How a map draws its values, for its caption: cells, a line plot, or scattered
/// points (in a colormap, for the hatch's colour name).
#[derive(Clone, Copy, Debug)]
enum Drawing {
    Cells(Colormap),
    Line,
    Points(Colormap),
}

/// A map's lines, for its caption: the boundary's legend, if it has one, each
/// contour level (display units) with whether a line of it is drawn, and a line
/// plot's series that draw nothing (their legend labels).
#[derive(Default)]
struct MapLines {
    /// The boundary's legend, and whether its ticks mark its unstable side.
    boundary: Option<(String, bool)>,
    /// Each level, whether a line shows it, and the side its ticks mark as unstable.
    levels: Vec<(f64, bool, Option<Side>)>,
    empty: Vec<String>,
    /// A sampled map's marker shapes: the axis they tell apart, each shape's value.
    shapes: Option<(String, Vec<(Marker, String)>)>,
    /// The cells a caveat marks ([`MapMetric::caveat`]), where some are.
    marks: Option<Marks>,
}

/// The caption's words for the `n` cells or points of a map of `m` that carry its
/// caveat, `dotted` or too small for dots; `None` where there are none.
fn caveat_marks(m: &MapMetric, n: usize, dotted: bool) -> Option<Marks> {
    let c = m.caveat.filter(|_| n > 0)?;
    Some(Marks {
        legend: format!("{} ({})", c.legend, c.meaning),
        cells: n,
        dotted,
    })
}

/// The cells (points) of a map that carry its caveat ([`mark_caveat`]), for its
/// caption.
#[derive(Clone, Debug)]
struct Marks {
    /// What the legend calls them, with what that means.
    legend: String,
    /// How many cells (of all panels).
    cells: usize,
    /// Whether they are dotted ([`Heatmap::dots_fit`]).
    dotted: bool,
}

/// What a map calls its hatched cells ([`MapMetric::hatched`]): the first hatched
/// status as words (`diverged`, `linear failed`: not column values), and the second,
/// hatched the other way ([`FLAG_HATCH_BACK`]: `limit cycle` on the growth rate's map;
/// empty for none).
#[derive(Clone, Debug, Default, PartialEq)]
struct Hatches {
    first: String,
    back: String,
}

impl Hatches {
    /// One hatched status's words.
    #[cfg(test)]
    fn one(words: &str) -> Hatches {
        Hatches {
            first: words.into(),
            back: String::new(),
        }
    }

    fn of(m: &MapMetric) -> Hatches {
        let words = |k: usize| {
            m.hatched
                .get(k)
                .map_or(String::new(), |s| s.name().replace('_', " "))
        };
        let first = words(0);
        Hatches {
            first: if first.is_empty() {
                "diverged".into()
            } else {
                first
            },
            back: words(1),
        }
    }
}

/// The hatching of a row of status `status` on a map hatching `hatched`: the first
/// status's [`FLAG_DIVERGED`], the second's [`FLAG_HATCH_BACK`] (a table hatches at
/// most two: `scenario::tests::every_scenario_table_is_well_formed`), 0 for none.
fn hatch_flag(hatched: &[Status], status: Option<Status>) -> u8 {
    match status.and_then(|s| hatched.iter().position(|&h| h == s)) {
        Some(0) => FLAG_DIVERGED,
        Some(_) => FLAG_HATCH_BACK,
        None => 0,
    }
}

/// The words a caption uses for a map's marks: the hatched statuses, why the grey
/// has no value, the values beyond the range searched, the metric's unit.
struct Words<'a> {
    hatched: &'a Hatches,
    /// What the grey says: `no value (undetermined)` ([`NoValue::label`]).
    no_value: &'a str,
    above: &'a str,
    below: &'a str,
    unit: &'a str,
}

/// The sentences of a map's caption after its first (what, over what, fixed at
/// what): each mark the picture shows (`shows`: no more), in the words of its kind,
/// then its lines. Empty when it shows nothing more.
fn what_it_shows(
    kind: Drawing,
    shows: &crate::render::heatmap::Contents,
    lines: &MapLines,
    w: &Words<'_>,
) -> String {
    // Where the picture shows both hatchings, each one's marks are told apart.
    let two = shows.hatched && shows.hatched_back;
    let (hatched, back, no_value, top, bottom) = match kind {
        Drawing::Cells(cm) => (
            if two {
                "hatched cells (rising stripes)".to_string()
            } else {
                "hatched cells".to_string()
            },
            "hatched cells (falling stripes)".to_string(),
            "grey cells",
            format!("{} cells", beyond_names(cm).0),
            format!("{} cells", beyond_names(cm).1),
        ),
        Drawing::Line => (
            "crosses on the bottom edge".to_string(),
            "rings on the bottom edge".to_string(),
            "breaks in a line",
            "triangles pointing up at the top of the range".to_string(),
            "triangles pointing down at the bottom of the range".to_string(),
        ),
        Drawing::Points(cm) => (
            format!("points in {}", crate::render::heatmap::hatch_name(cm)),
            format!("points in {}", crate::render::heatmap::hatch_light_name(cm)),
            "grey points",
            format!("{} points", beyond_names(cm).0),
            format!("{} points", beyond_names(cm).1),
        ),
    };
    let mut marks = Vec::new();
    if shows.hatched {
        marks.push(format!("{hatched}: {}", w.hatched.first));
    }
    if shows.hatched_back {
        marks.push(format!("{back}: {}", w.hatched.back));
    }
    if shows.no_value {
        marks.push(format!("{no_value}: {}", w.no_value));
    }
    if !lines.empty.is_empty() {
        marks.push(format!(
            "no line for {}: {}",
            lines.empty.join(" or "),
            w.no_value
        ));
    }
    if shows.above {
        marks.push(format!("{top}: {}", w.above));
    }
    if shows.below {
        marks.push(format!("{bottom}: {}", w.below));
    }
    // The caveat's cells, dotted or, too small for dots, counted; points (lines' and
    // sampled maps') larger round their dots, not to be read as white points (a
    // sampled map's over colour).
    let dots = match kind {
        Drawing::Cells(_) => "white dots",
        Drawing::Line | Drawing::Points(_) => "larger points with a white dot",
    };
    match &lines.marks {
        Some(k) if k.dotted => marks.push(format!("{dots}: {}", k.legend)),
        Some(k) => marks.push(format!(
            "{} in {} cells, not dotted (cells under {} px)",
            k.legend,
            k.cells,
            crate::render::heatmap::MARK_MIN_CELL
        )),
        None => {}
    }
    let list = |v: &[f64]| {
        let v: Vec<String> = v.iter().map(|&x| fmt_num(x)).collect();
        match v.as_slice() {
            [] => String::new(),
            [a] => a.clone(),
            [init @ .., last] => format!("{} and {last}", init.join(", ")),
        }
    };
    let mut said = Vec::new();
    if let Some((legend, ticked)) = lines.boundary.as_ref().filter(|_| shows.boundary) {
        let ticks = if *ticked {
            ", ticked on its unstable side"
        } else {
            ""
        };
        said.push(format!("black line: {legend}{ticks}"));
    }
    // The plain levels (a ticked one is named below, as the boundary it is).
    let level = |drawn: bool| -> Vec<f64> {
        let v = lines
            .levels
            .iter()
            .filter(|l| l.1 == drawn && l.2.is_none());
        v.map(|l| l.0).collect()
    };
    let (drawn, not) = (level(true), level(false));
    // Levels with their unit; a pure number's "-" is no unit to write.
    let unit = match w.unit {
        "" | "-" => String::new(),
        u => format!(" {u}"),
    };
    if !drawn.is_empty() {
        let s = if drawn.len() == 1 { "" } else { "s" };
        said.push(format!("contour{s} at {}{unit}", list(&drawn)));
    }
    // A stability boundary's level, ticked where the variants are unstable.
    for &(v, drawn, side) in &lines.levels {
        let side = match side {
            Some(Side::Above) => "above",
            Some(Side::Below) => "below",
            None => continue,
        };
        let v = fmt_num(v);
        said.push(if drawn {
            format!("contour at {v}{unit}: stability boundary, ticked on its unstable side ({side} {v}{unit})")
        } else {
            format!("no value reaches {v}{unit}, the stability boundary (no line)")
        });
    }
    if !not.is_empty() {
        said.push(format!("no value reaches {}{unit} (no line)", list(&not)));
    }
    // A colour bar of two slopes: a reader of its ticks alone might miss it.
    if let Some((lo, hi)) = shows.two_slopes {
        said.push(format!(
            "the colour bar has two slopes: its lower half spans {} to 0{unit}, its upper half 0 to {}{unit}",
            fmt_num(lo),
            fmt_num(hi)
        ));
    }
    // The points' shapes, as the legend gives them.
    if let Some((axis, shapes)) = &lines.shapes {
        let each: Vec<String> = shapes
            .iter()
            .map(|(m, v)| format!("{}: {v}", m.name()))
            .collect();
        said.push(format!("marker shape by {axis} ({})", each.join("; ")));
    }
    sentence(&marks) + &sentence(&said)
}

/// `parts` as one sentence after a space (`" Hatched cells: diverged; grey cells: no
/// value."`), or nothing when there are none.
fn sentence(parts: &[String]) -> String {
    let s = parts.join("; ");
    let mut c = s.chars();
    match c.next() {
        Some(first) => format!(" {}{}.", first.to_uppercase(), c.as_str()),
        None => String::new(),
    }
}

/// A 1-D map's line plot ([`line_figure`]), why its points without a value have
/// none, and the companion plots whose values its y axis spans too
/// ([`companions_span`]: V_B's and V_A's plots over one speed range, as their maps
/// share one colour scale).
fn line_plot(
    sweep: &Sweep,
    csv: &Path,
    spec: &MapSpec,
    lay: &Layout,
    (title, fixed, hatched_label): (&str, &str, &Hatches),
    size: (u32, u32),
) -> Result<(Figure, NoValue, Vec<&'static str>)> {
    let data = read_grid(sweep, csv, lay, spec.others)?;
    let no_value = data.no_value.clone();
    let mut fig = line_figure(sweep, lay, data, (title, fixed), hatched_label, size);
    // The points whose value carries the metric's caveat, one line per panel value.
    if let Some(c) = lay.metric.caveat {
        let fields = caveat_fields(sweep, csv, lay, spec.others, c)?;
        let panel = &mut fig.panels[0];
        for (line, field) in panel.series.iter_mut().zip(fields) {
            line.marked = field.iter().map(|&f| f > 0.0).collect();
        }
        panel.marked_label = c.legend.to_string();
    }
    let (span, shared) = companions_span(None, sweep, csv, spec, lay)?;
    if !shared.is_empty() {
        fig.panels[0].y_span = span;
    }
    Ok((fig, no_value, shared))
}

/// A 1-D map's line plot: one line per panel value, points beyond the range searched
/// (`±inf` in `data`) marked at its ends, empty ones of a hatched status (`data`'s
/// [`FLAG_DIVERGED`], a cross; [`FLAG_HATCH_BACK`], a ring) marked as `hatched_label`
/// says, under the title and the fixed values' line (`text`).
fn line_figure(
    sweep: &Sweep,
    lay: &Layout,
    data: MapData,
    (title, fixed): (&str, &str),
    hatched_label: &Hatches,
    size: (u32, u32),
) -> Figure {
    let mut series = Vec::new();
    for (p, (vals, flags)) in data.values.into_iter().zip(&data.flags).enumerate() {
        let label = match &lay.panels {
            Some(a) => shown_setting(sweep, a.k, sweep.axes[a.k].values[p]),
            None => lay.shown.quantity.to_string(),
        };
        let mut line = Series::new(label, lay.x.values.clone(), vals);
        line.flagged = flags.iter().map(|&f| f == FLAG_DIVERGED).collect();
        line.flagged_back = flags.iter().map(|&f| f == FLAG_HATCH_BACK).collect();
        series.push(line);
    }
    // Values beyond the range searched are marks at its ends (`±inf` in the data).
    let (above, below) = beyond_labels(sweep, &lay.metric);
    let reach = |label: String, v: f64| {
        (!label.is_empty()).then_some(Bound {
            value: v * lay.shown.scale,
            label,
        })
    };
    let s = &sweep.scenario.search;
    Figure {
        width: size.0,
        height: size.1,
        title: title.to_string(),
        subtitle: fixed.to_string(),
        panels: vec![Panel {
            title: String::new(),
            x_label: lay.x.label.clone(),
            y_label: lay.shown.label.clone(),
            series,
            x_log: lay.x.log,
            above: reach(above, s.to),
            below: reach(below, s.from),
            flagged_label: hatched_label.first.clone(),
            flagged_back_label: hatched_label.back.clone(),
            marked_label: String::new(),
            y_span: None,
        }],
    }
}

/// A scattered point as [`Heatmap::points`] holds it: `(x, y, value, flag)`, the flag
/// the hatch ([`FLAG_DIVERGED`], [`FLAG_HATCH_BACK`] or 0, [`hatch_flag`]) with the
/// [`FLAG_MARKED`] bit where the point has a value and carries the metric's caveat.
type Point = (f64, f64, f64, u8);

/// A sampled sweep's points as `lay`'s map shows them, in axis and display units
/// (the value `±inf` beyond the range searched, `NaN` without one), and why those
/// without a value have none.
/// The axis whose value picks each point's marker shape on a sampled sweep's map of
/// `lay` ([`crate::render::heatmap::Marker`]): the first axis the map does not show
/// that takes a list of values, choices or a boolean (the Sobol sweep's wheelset
/// kind), of at most as many values as there are shapes; `None` for a grid, or
/// without one (every point a disc).
fn marker_axis(sweep: &Sweep, lay: &Layout) -> Option<usize> {
    if sweep.is_grid() {
        return None;
    }
    let shown = [Some(lay.x.k), lay.y.as_ref().map(|a| a.k)];
    (0..sweep.axes.len()).find(|&k| {
        let a = &sweep.axes[k];
        !shown.contains(&Some(k))
            && !a.continuous
            && matches!(a.key.spec().kind, Kind::Choice(_) | Kind::Bool)
            && (2..=Marker::ALL.len()).contains(&a.values.len())
    })
}

fn read_points(sweep: &Sweep, csv: &Path, lay: &Layout) -> Result<(Vec<Point>, NoValue)> {
    read_points_of(sweep, csv, lay, |_| ())
}

/// [`read_points`], and `also(index)` of each point's variant, in the points' order.
fn read_points_of(
    sweep: &Sweep,
    csv: &Path,
    lay: &Layout,
    mut also: impl FnMut(u64),
) -> Result<(Vec<Point>, NoValue)> {
    let y = lay
        .y
        .as_ref()
        .context("a map of sampled points needs two axes (x and y)")?;
    let mut pts: Vec<Point> = Vec::new();
    let mut no_value = NoValue::of(lay.metric.empty);
    let beyond = beyond_of(sweep, &lay.metric);
    let caveat = lay
        .metric
        .caveat
        .map(|c| caveat_column(sweep, c))
        .transpose()?;
    for_each_row(csv, sweep, |index, cols| {
        let p = sweep.point(index);
        let status = Status::from_name(cols[0]);
        // A hatched status's point is hatched, value or not (as [`read_cells`]).
        let hatch = hatch_flag(lay.metric.hatched, status);
        let hatched = hatch != 0;
        let v = cols
            .get(lay.metric_col)
            .and_then(|t| t.parse::<f64>().ok())
            .or_else(|| beyond_value(cols, beyond))
            .filter(|_| !hatched)
            .map_or(f64::NAN, |v| v * lay.shown.scale);
        if v.is_nan() && !hatched {
            no_value.add(status);
        }
        // A point with a value whose variant carries the metric's caveat is marked.
        let marked = caveat
            .and_then(|c| cols.get(c))
            .and_then(|t| number(t))
            .is_some_and(|f| f > 0.0)
            && !v.is_nan();
        let flag = hatch | if marked { FLAG_MARKED } else { 0 };
        pts.push((p[lay.x.k] * lay.x.scale, p[y.k] * y.scale, v, flag));
        also(index);
        Ok(())
    })?;
    Ok((pts, no_value))
}

/// A sampled map's marker shapes: each point's (an index into [`Marker::ALL`]), the
/// words for each shape (the values of the axis they tell apart), and that axis's
/// name ([`marker_axis`]).
type Shapes = (Vec<u8>, Vec<String>, &'static str);

/// [`read_points`], with each point's marker shape by its value of the choice axis
/// the map does not show ([`marker_axis`]), in the points' order (a file's rows
/// need not be in the variants' order); `None` without such an axis.
fn read_marked_points(
    sweep: &Sweep,
    csv: &Path,
    lay: &Layout,
) -> Result<(Vec<Point>, NoValue, Option<Shapes>)> {
    let by = marker_axis(sweep, lay);
    let mut shape: Vec<u8> = Vec::new();
    let (pts, no_value) = read_points_of(sweep, csv, lay, |index| {
        if let Some(k) = by {
            let axis = &sweep.axes[k];
            shape.push(axis.position(sweep.point(index)[k]).map_or(0, |m| m as u8));
        }
    })?;
    let markers = by.map(|k| {
        let (key, values) = (sweep.axes[k].key, &sweep.axes[k].values);
        let labels = values.iter().map(|&v| value_shown(key, v));
        (shape, labels.collect::<Vec<String>>(), key.spec().label)
    });
    Ok((pts, no_value, markers))
}

/// What [`draw_points`] returns: the picture, what it shows, why points have no value,
/// the companion maps it shares its colour range with, the marker shapes' axis with
/// each shape's value ([`MapLines::shapes`]), and how many points carry the metric's
/// caveat ([`MapLines::marks`]).
type PointsDrawn = (
    Canvas,
    Contents,
    NoValue,
    Vec<&'static str>,
    Option<(String, Vec<(Marker, String)>)>,
    usize,
);

/// A sampled sweep's map: each point at its axis values, coloured by the metric, its
/// hatched points named by `hatched_label`, those whose value carries the metric's
/// caveat dotted ([`FLAG_MARKED`]). Returns [`PointsDrawn`] (the companion maps:
/// [`share_the_range`]).
fn draw_points(
    sweep: &Sweep,
    csv: &Path,
    spec: &MapSpec,
    lay: &Layout,
    colormap: Colormap,
    (title, fixed, hatched_label): (&str, &str, &Hatches),
    size: (u32, u32),
) -> Result<PointsDrawn> {
    let y = lay
        .y
        .as_ref()
        .context("a map of sampled points needs two axes (x and y)")?;
    let (pts, no_value, markers) = read_marked_points(sweep, csv, lay)?;
    let axis = |a: &ShownAxis| -> HeatAxis {
        let lo = a.values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = a.values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // A single value: a range around it, so that the points sit in the middle.
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else if a.log && lo > 0.0 {
            (lo / 2.0, lo * 2.0)
        } else {
            (lo - 0.5 * lo.abs().max(1.0), lo + 0.5 * lo.abs().max(1.0))
        };
        // Margins of 5 % of the range on either side, in the axis's scale (matplotlib's
        // `axes.xmargin`), so that no point's disc is cut by the frame: a Sobol
        // sequence's first point lies on the corner of the ranges.
        let (lo, hi) = if a.log {
            let m = (hi / lo).powf(crate::render::plot::MARGIN);
            (lo / m, hi * m)
        } else {
            let m = crate::render::plot::MARGIN * (hi - lo);
            (lo - m, hi + m)
        };
        // A fine virtual grid over the range: the points land where their value is.
        let n = 200;
        let vals: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / (n - 1) as f64;
                if a.log {
                    lo * (hi / lo).powf(t)
                } else {
                    lo + (hi - lo) * t
                }
            })
            .collect();
        HeatAxis {
            label: a.label.clone(),
            values: vals,
            log: a.log,
            categories: Vec::new(),
        }
    };
    let mut heat = Heatmap::new(axis(&lay.x), axis(y), Vec::new());
    let marked = pts.iter().filter(|p| p.3 & FLAG_MARKED != 0).count();
    heat.points = pts;
    if let Some(c) = lay.metric.caveat {
        heat.marked_label = c.legend.to_string();
    }
    if let Some((shape, labels, title)) = markers {
        (heat.point_markers, heat.marker_labels) = (shape, labels);
        heat.marker_title = title.to_string();
    }
    heat.title = title.to_string();
    heat.subtitle = fixed.to_string();
    heat.colorbar_label = lay.shown.label.clone();
    heat.colormap = colormap;
    heat.signed = lay.metric.colormap.is_diverging();
    heat.hatched_label = hatched_label.first.clone();
    heat.hatched_back_label = hatched_label.back.clone();
    (heat.above_label, heat.below_label) = beyond_labels(sweep, &lay.metric);
    reach_the_range_searched(&mut heat, sweep, lay);
    let shared = share_the_range(&mut heat, sweep, csv, spec, lay)?;
    heat.width = size.0;
    heat.height = size.1;
    heat.contours = Vec::new();
    heat.no_value_label = no_value.label();
    // The shapes for the caption, as the legend names them.
    let shapes = (!heat.marker_title.is_empty())
        .then(|| {
            let named = heat.shapes_shown().into_iter();
            let named: Vec<(Marker, String)> = named.map(|(m, l)| (m, l.to_string())).collect();
            (!named.is_empty()).then(|| (heat.marker_title.clone(), named))
        })
        .flatten();
    Ok((
        heat.render(),
        heat.contents(),
        no_value,
        shared,
        shapes,
        marked,
    ))
}

/// The maps of one finished result to draw: [`write_all`] and [`write_all_on`].
#[derive(Clone, Copy)]
pub struct MapSet<'a> {
    /// The result folder (`variants.csv` there; the maps go to `dir/maps/`, the page
    /// to `dir/index.html`).
    pub dir: &'a Path,
    /// The sweep that made it.
    pub sweep: &'a Sweep,
    /// The maps (e.g. [`maps_of`]).
    pub specs: &'a [MapSpec],
    /// Draw only the `only`-th of them (from 1, numbered as in the list).
    pub only: Option<usize>,
    /// The picture's size [px].
    pub size: (u32, u32),
    /// What the PNG text chunks name.
    pub prov: &'a Provenance,
    /// The manifest summary shown on the page.
    pub summary: &'a [(String, String)],
}

/// Draws the maps of `set` into `dir/maps/` and writes `dir/index.html`, the data
/// layer by `painter`; returns the files written.
pub fn write_all(set: &MapSet<'_>, painter: &Painter<'_>) -> Result<Vec<PathBuf>> {
    let MapSet {
        dir,
        sweep,
        specs,
        only,
        size,
        prov,
        summary,
    } = *set;
    if specs.is_empty() {
        return Ok(Vec::new());
    }
    let csv = dir.join("variants.csv");
    check_columns(
        dir,
        sweep,
        specs,
        only,
        &format!("railsweep {}", prov.software),
    )
    .map_err(anyhow::Error::msg)?;
    let maps = dir.join(FOLDER);
    std::fs::create_dir_all(&maps).with_context(|| format!("creating {}", maps.display()))?;
    let mut written = Vec::new();
    for (i, spec) in specs.iter().enumerate() {
        if only.is_some_and(|k| k != i + 1) {
            continue;
        }
        let d = draw(sweep, &csv, spec, i + 1, size, prov, painter)
            .with_context(|| format!("map {} ({})", i + 1, spec.metric))?;
        let path = maps.join(&d.file);
        d.canvas
            .write_png_with_text(&path, &d.text)
            .with_context(|| format!("writing {}", path.display()))?;
        written.push(path);
    }
    let index = dir.join(INDEX);
    write_index(&index, &sweep.name, &maps_with_captions(dir), summary)?;
    written.push(index);
    Ok(written)
}

/// [`write_all`] with the data layer drawn on `device` when one is given (by a
/// [`crate::render::gpu::MapRenderer`] built on it), else on the CPU; returns the files
/// written and a line saying who drew what ([`who_drew`]). With `fall_back`,
/// when the GPU fails to draw a map's data layer
/// ([`crate::render::gpu::GpuDrawError`]) the error is reported on stderr and every
/// map is drawn again on the CPU (each file is replaced whole: PNGs are written
/// atomically, `index.html` last); other errors (the result's files) are returned, as
/// they are without `fall_back`. Both painters draw the same pixels (docs/maps.md, "On
/// the GPU"), so who drew them changes no byte.
pub fn write_all_on(
    set: &MapSet<'_>,
    device: Option<&crate::engine::gpu::GpuContext>,
    fall_back: bool,
) -> Result<(Vec<PathBuf>, String)> {
    let cpu = || who_drew(set, "the CPU");
    let Some(ctx) = device else {
        return Ok((write_all(set, &Painter::Cpu)?, cpu()));
    };
    let renderer = crate::render::gpu::MapRenderer::new(ctx);
    match write_all(
        set,
        &Painter::Gpu {
            renderer: &renderer,
            ctx,
        },
    ) {
        Ok(w) => Ok((w, who_drew(set, &format!("the GPU ({})", ctx.info.name)))),
        Err(e)
            if fall_back
                && e.chain()
                    .any(|c| c.is::<crate::render::gpu::GpuDrawError>()) =>
        {
            eprintln!(
                "railsweep: the GPU could not draw the maps ({e:#}); drawing them on the CPU"
            );
            Ok((write_all(set, &Painter::Cpu)?, cpu()))
        }
        Err(e) => Err(e),
    }
}

/// Who drew the maps of `set` whose cells `painter` drew (`the GPU (NAME)`): `cells of
/// the maps drawn by PAINTER`, and line plots and scattered points, which only the CPU
/// draws, named as such where there are any.
fn who_drew(set: &MapSet<'_>, painter: &str) -> String {
    let (mut cells, mut others) = (false, false);
    for (i, spec) in set.specs.iter().enumerate() {
        if set.only.is_some_and(|k| k != i + 1) {
            continue;
        }
        let grid = set.sweep.is_grid() && resolve(set.sweep, spec).is_ok_and(|l| l.y.is_some());
        (cells, others) = (cells || grid, others || !grid);
    }
    match (cells, others) {
        (true, false) => format!("cells of the maps drawn by {painter}"),
        (true, true) => format!(
            "cells of the maps drawn by {painter}; line plots and scattered points by the CPU"
        ),
        _ => "line plots and scattered points drawn by the CPU".to_string(),
    }
}

/// Escapes text for HTML.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Whether the result in `dir` should have maps: its manifest lists `maps`.
pub fn maps_of_result(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("manifest.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|m| m["files"].get(FOLDER).is_some())
}

/// Whether `name` is the name of a map railsweep draws: `NN-*.png`.
pub fn is_map_name(name: &str) -> bool {
    let b = name.as_bytes();
    name.ends_with(".png") && b.len() > 7 && b[..2].iter().all(u8::is_ascii_digit) && b[2] == b'-'
}

/// The maps in `dir/maps/` railsweep drew: `NN-*.png`, in order.
pub fn map_files(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir.join(FOLDER))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(is_map_name)
        })
        .collect();
    out.sort();
    out
}

/// The PNG text chunks of the image at `path` (keyword, text).
pub fn png_text(path: &Path) -> Result<Vec<(String, String)>> {
    let file = std::fs::File::open(path).with_context(|| format!("reading {}", path.display()))?;
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_ignore_text_chunk(false);
    let reader = decoder
        .read_info()
        .with_context(|| format!("{}: not a PNG image", path.display()))?;
    let info = reader.info();
    let mut out: Vec<(String, String)> = info
        .uncompressed_latin1_text
        .iter()
        .map(|t| (t.keyword.clone(), t.text.clone()))
        .collect();
    for t in &info.utf8_text {
        out.push((t.keyword.clone(), t.get_text().unwrap_or_default()));
    }
    Ok(out)
}

/// Every map of `dir/maps/` ([`map_files`]) with its caption (its `Description` chunk).
fn maps_with_captions(dir: &Path) -> Vec<(String, String)> {
    map_files(dir)
        .iter()
        .map(|p| {
            let caption = png_text(p)
                .ok()
                .and_then(|t| t.into_iter().find(|(k, _)| k == "Description"))
                .map(|(_, v)| v)
                .unwrap_or_default();
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            (name, caption)
        })
        .collect()
}

/// `index.html`: every map with its caption and the manifest summary; static, relative
/// links (opens from the file system).
fn write_index(
    path: &Path,
    sweep_name: &str,
    maps: &[(String, String)],
    summary: &[(String, String)],
) -> Result<()> {
    let mut h = String::new();
    let name = esc(sweep_name);
    writeln!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">"
    )
    .ok();
    writeln!(h, "<title>railsweep: {name}</title>").ok();
    h.push_str(
        "<style>body{font-family:'DejaVu Sans',sans-serif;max-width:1000px;margin:2em auto;color:#191919}\
         figure{margin:2em 0}img{max-width:100%;border:1px solid #ccc}\
         table{border-collapse:collapse}td{padding:2px 10px;border-bottom:1px solid #eee;vertical-align:top}\
         figcaption{color:#444}</style>\n</head>\n<body>\n",
    );
    writeln!(h, "<h1>{name}</h1>").ok();
    h.push_str("<table>\n");
    for (k, v) in summary {
        writeln!(h, "<tr><td>{}</td><td>{}</td></tr>", esc(k), esc(v)).ok();
    }
    h.push_str("</table>\n<p>Files: <a href=\"manifest.json\">manifest.json</a>, <a href=\"variants.csv\">variants.csv</a>, <a href=\"npy/axes.json\">npy/</a>.</p>\n");
    for (file, caption) in maps {
        // The map's number is its file's (`render --map N`).
        let n = file
            .get(..2)
            .and_then(|n| n.parse::<u32>().ok())
            .unwrap_or(0);
        writeln!(
            h,
            "<figure><img src=\"{FOLDER}/{f}\" alt=\"{c}\"><figcaption>Map {n}: {c}</figcaption></figure>",
            f = esc(file),
            c = esc(caption),
        )
        .ok();
    }
    h.push_str("</body>\n</html>\n");
    crate::simulate::write_atomic(path, h.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::heatmap::{OVER_COLOR, UNDER_COLOR};

    /// A linear_stability sweep over 3 conicities x 4 stiffnesses x 2 wheelset kinds.
    const SWEEP: &str = r#"name = "maptest"
[scenario]
kind = "linear_stability"
speed = "100 km/h"
[[axis]]
key = "wheel.conicity"
values = [0.1, 0.2, 0.3]
[[axis]]
key = "primary.kx"
values = ["1 MN/m", "2 MN/m", "4 MN/m", "8 MN/m"]
[[axis]]
key = "wheelset.kind"
values = ["solid", "irw"]
"#;

    fn sweep() -> Sweep {
        Sweep::parse(SWEEP, Path::new("maptest.toml")).unwrap()
    }

    /// [`SWEEP`] as a `critical_speed` sweep, `scenario` (`method = "ramp"`, or empty:
    /// the bisection) added to its `[scenario]` table.
    fn critical_speed_sweep(scenario: &str) -> Sweep {
        let text = SWEEP.replace(
            "kind = \"linear_stability\"\nspeed = \"100 km/h\"",
            &format!("kind = \"critical_speed\"\n{scenario}"),
        );
        Sweep::parse(&text, Path::new("maptest.toml")).unwrap()
    }

    /// A `stability_at_speed` sweep: 4 conicities x 3 stiffnesses x solid and IRW.
    fn at_speed_sweep() -> Sweep {
        Sweep::parse(
            r#"name = "b"
[scenario]
kind = "stability_at_speed"
speed = "120 km/h"
[[axis]]
key = "wheel.conicity"
values = [0.1, 0.2, 0.3, 0.4]
[[axis]]
key = "primary.kx"
values = ["1 MN/m", "2 MN/m", "4 MN/m"]
[[axis]]
key = "wheelset.kind"
values = ["solid", "irw"]
"#,
            Path::new("b.toml"),
        )
        .unwrap()
    }

    /// The header line of a test's `variants.csv` of `sweep`: `index`, its axes' keys
    /// and its scenario's columns, with their units (as `run` writes it: the reader
    /// finds the columns by it).
    fn csv_header(sweep: &Sweep) -> String {
        let mut text = String::from("index");
        for a in &sweep.axes {
            text.push_str(&format!(",{}", axis_header(a.key)));
        }
        for c in sweep.scenario.kind.columns() {
            text.push_str(&format!(",{}", header_name(c)));
        }
        text.push('\n');
        text
    }

    /// The text of a `variants.csv` of `sweep`: its header, then a row per variant
    /// whose cells (the scenario's columns, `status` first, empty to begin with)
    /// `fill(index, cells)` sets.
    fn csv_text(sweep: &Sweep, fill: impl Fn(u64, &mut [String])) -> String {
        let n_cols = sweep.scenario.kind.columns().len();
        let mut text = csv_header(sweep);
        for i in 0..sweep.len() {
            let mut cells = vec![String::new(); n_cols];
            fill(i, &mut cells);
            let axes: Vec<String> = sweep.point(i).iter().map(|v| format!("{v}")).collect();
            text.push_str(&format!("{i},{},{}\n", axes.join(","), cells.join(",")));
        }
        text
    }

    /// Writes a `variants.csv` of `sweep` whose `critical_speed` of the variant at
    /// coordinates `c` is `f(c)` (m/s; `None`: empty, status `linear_failed`).
    fn write_csv(sweep: &Sweep, f: impl Fn(&[usize]) -> Option<f64>) -> tempdir::Dir {
        let col = sweep.scenario.kind.column("critical_speed").unwrap();
        let text = csv_text(sweep, |i, cells| match f(&sweep.coords(i)) {
            Some(v) => {
                cells[0] = "decaying".into();
                cells[col] = format!("{v}");
            }
            None => cells[0] = "linear_failed".into(),
        });
        let dir = tempdir::Dir::new();
        std::fs::write(dir.path().join("variants.csv"), text).unwrap();
        dir
    }

    /// The positions among `s`'s scenario columns of `critical_speed` and `search`
    /// (`linear_stability`'s).
    fn search_columns(s: &Sweep) -> (usize, usize) {
        let kind = s.scenario.kind;
        (
            kind.column("critical_speed").unwrap(),
            kind.column("search").unwrap(),
        )
    }

    /// A Sobol sweep of 8 points over conicity and primary.kx whose `[scenario]` table
    /// holds `scenario`.
    fn sampled_sweep(scenario: &str) -> Sweep {
        let text = format!(
            "name = \"pts\"\n[scenario]\n{scenario}\n[sampling]\nkind = \"sobol\"\nn = 8\n\
             [[axis]]\nkey = \"wheel.conicity\"\nfrom = 0.05\nto = 0.4\n\
             [[axis]]\nkey = \"primary.kx\"\nfrom = \"1 MN/m\"\nto = \"8 MN/m\"\n"
        );
        Sweep::parse(&text, Path::new("pts.toml")).unwrap()
    }

    /// The line plot of 1-D map `spec` over `csv` (slices; `("t", "f")` as its title
    /// and fixed values), its flagged points named by `hatches`.
    fn line_of(s: &Sweep, csv: &Path, spec: &MapSpec, hatches: &Hatches) -> Figure {
        let lay = resolve(s, spec).unwrap();
        let data = read_grid(s, csv, &lay, Reduce::Slice).unwrap();
        line_figure(s, &lay, data, ("t", "f"), hatches, (640, 480))
    }

    /// Map `spec` (the first) of `sweep`'s result `csv` at `size`, drawn on the CPU.
    fn drawn(sweep: &Sweep, csv: &Path, spec: &MapSpec, size: (u32, u32)) -> Drawn {
        draw(
            sweep,
            csv,
            spec,
            1,
            size,
            &Provenance::default(),
            &Painter::Cpu,
        )
        .unwrap()
    }

    /// How many pixels of a drawn map are of colour `rgb` (any alpha).
    fn pixels_of(d: &Drawn, rgb: [u8; 3]) -> usize {
        d.canvas
            .rgba
            .chunks_exact(4)
            .filter(|p| p[..3] == rgb)
            .count()
    }

    /// A temporary folder holding `text` as its `variants.csv`, and that file's path.
    fn written(text: impl AsRef<[u8]>) -> (tempdir::Dir, std::path::PathBuf) {
        let dir = tempdir::Dir::new();
        let csv = dir.path().join("variants.csv");
        std::fs::write(&csv, text).unwrap();
        (dir, csv)
    }

    mod tempdir {
        /// A temporary folder, removed on drop.
        pub struct Dir(std::path::PathBuf);
        impl Dir {
            pub fn new() -> Dir {
                static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
                let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let p =
                    std::env::temp_dir().join(format!("railsweep-map-{}-{n}", std::process::id()));
                std::fs::create_dir_all(&p).unwrap();
                Dir(p)
            }
            pub fn path(&self) -> &std::path::Path {
                &self.0
            }
        }
        impl Drop for Dir {
            fn drop(&mut self) {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    fn spec(reduce: Reduce) -> MapSpec {
        MapSpec {
            metric: "critical_speed".into(),
            x: Some(P::Conicity),
            y: Some(P::PrimaryKx),
            others: reduce,
            ..MapSpec::default()
        }
    }

    /// Regression (a line plot left a failed variant out as a silent gap, and its
    /// caption spoke of hatched and grey cells): the point of a variant whose status
    /// is hatched is flagged (a cross on the bottom edge, named in the legend by the
    /// status), an empty point of another status is not.
    #[test]
    fn regression_a_line_plot_marks_a_failed_variant_and_its_caption_says_so() {
        let s = sweep();
        let dir = write_csv(&s, |c| (c[0] != 1).then_some(30.0));
        let csv = dir.path().join("variants.csv");
        let line = MapSpec {
            y: None,
            panels: Some(P::WheelsetKind),
            ..spec(Reduce::Slice)
        };
        let fig = line_of(&s, &csv, &line, &Hatches::one("linear failed"));
        let p = &fig.panels[0];
        assert_eq!(p.flagged_label, "linear failed");
        for line in &p.series {
            assert_eq!(line.flagged, [false, true, false]);
            assert!(line.y[1].is_nan() && line.y[0] == 108.0);
        }
        let prov = Provenance::default();
        let d = draw(&s, &csv, &line, 1, (640, 480), &prov, &Painter::Cpu).unwrap();
        assert!(
            d.caption
                .ends_with(". Crosses on the bottom edge: linear failed.")
                && !d.caption.contains("cells")
                && !d.caption.contains("breaks"),
            "{}",
            d.caption
        );
    }

    /// Regression (self-centering-wu's IRW, never centred, had a legend row and no
    /// line, and the caption spoke only of breaks): a line plot's series that draws
    /// nothing is named by the caption as no line, with why, and not as a break; its
    /// legend row says "(no value)".
    #[test]
    fn regression_a_line_plot_names_a_series_that_draws_nothing() {
        let s = sweep();
        let (cs, search) = search_columns(&s);
        let text = csv_text(&s, |i, cells| {
            let irw = s.coords(i)[2] == 1;
            cells[0] = if irw { "invalid" } else { "stable" }.into();
            if !irw {
                (cells[cs], cells[search]) = ("30".into(), "found".into());
            }
        });
        let (_dir, csv) = written(text);
        let line = MapSpec {
            y: None,
            panels: Some(P::WheelsetKind),
            ..spec(Reduce::Slice)
        };
        let fig = line_of(&s, &csv, &line, &Hatches::one("linear failed"));
        let p = &fig.panels[0];
        assert_eq!(
            p.series
                .iter()
                .map(|l| p.draws_nothing(l))
                .collect::<Vec<_>>(),
            [false, true]
        );
        assert!(!p.contents().no_value, "an empty series is no break");
        let prov = Provenance::default();
        let d = draw(&s, &csv, &line, 1, (640, 480), &prov, &Painter::Cpu).unwrap();
        assert!(
            d.caption
                .ends_with(". No line for wheelset kind = IRW: no value (invalid).")
                && !d.caption.contains("reaks"),
            "{}",
            d.caption
        );
    }

    /// Regression (linear-solid-vs-irw's V_A map, every speed found, said "The
    /// colormap's top colour past the colour bar: stable to 540 km/h", and no caption
    /// named its contours): a caption names each mark its map shows and no other, and
    /// the contour levels drawn; a level asked for that no value reaches is named as
    /// such, and round levels chosen for the map that no line shows are left out.
    #[test]
    fn regression_a_caption_says_only_what_its_map_shows() {
        let s = sweep();
        let prov = Provenance::default();
        let caption = |dir: &tempdir::Dir, sp: &MapSpec| {
            let csv = dir.path().join("variants.csv");
            draw(&s, &csv, sp, 1, (640, 480), &prov, &Painter::Cpu)
                .unwrap()
                .caption
        };
        // Every value found: 108, 111.6 and 115.2 km/h along the conicity.
        let found = write_csv(&s, |c| Some(30.0 + c[0] as f64));
        let asked = MapSpec {
            contour: Levels::Values(vec![110.0 / 3.6, 200.0 / 3.6]),
            ..spec(Reduce::Slice)
        };
        let c = caption(&found, &asked);
        for absent in ["colour:", "grey", "Hatched", "range)"] {
            assert!(!c.contains(absent), "{absent:?} in {c}");
        }
        assert!(
            c.ends_with(". Contour at 110 km/h; no value reaches 200 km/h (no line)."),
            "{c}"
        );
        // A failed variant: hatched cells, named by their status; no grey cells.
        let failed = write_csv(&s, |c| (c[0] != 1).then_some(30.0));
        let c = caption(&failed, &spec(Reduce::Slice));
        assert!(
            c.contains(". Hatched cells: linear failed.") && !c.contains("grey"),
            "{c}"
        );
        // Round levels over a colour range reaching the search's top (540 km/h, as a
        // variant stable to it widens it) that no found value crosses: none drawn.
        let (cs, search) = search_columns(&s);
        let beyond = tempdir::Dir::new();
        let text = csv_text(&s, |i, cells| {
            let c = s.coords(i);
            cells[0] = "stable".into();
            if c[0] == 0 && c[1] == 0 {
                cells[search] = "stable_to_limit".into();
            } else {
                cells[search] = "found".into();
                cells[cs] = "30".into();
            }
        });
        std::fs::write(beyond.path().join("variants.csv"), text).unwrap();
        let c = caption(&beyond, &spec(Reduce::Slice));
        assert!(
            c.ends_with(". White cells: stable to 540 km/h (above the range)."),
            "{c}"
        );
    }

    /// Regression (the Sobol sweep's V_A map showed 555 of its 1024 points, stable up
    /// to the top speed searched, as grey "no value"): a critical speed beyond the
    /// range searched is read as `+inf` above (`search = stable_to_limit`) and `-inf`
    /// below (`unstable_at_lowest_speed`), drawn in the colormap's end colour and named
    /// in the legend and the caption; a mean over such a variant is empty; the CSV's
    /// cell stays empty; a metric without a search (the damping ratio) reads none.
    #[test]
    fn a_critical_speed_beyond_the_range_searched_is_shown_past_the_colour_bar() {
        let s = sweep();
        let (cs, search) = search_columns(&s);
        // Conicity 0.1 (ix 0): stable to the limit; ix 2, kx 8 MN/m: unstable at the
        // lowest speed; the rest found at 30 + ix m/s.
        let text = csv_text(&s, |i, cells| {
            let c = s.coords(i);
            cells[0] = "stable".into();
            cells[search] = match (c[0], c[1]) {
                (0, _) => "stable_to_limit".into(),
                (2, 3) => "unstable_at_lowest_speed".into(),
                _ => {
                    cells[cs] = format!("{}", 30 + c[0]);
                    "found".into()
                }
            };
        });
        let (_dir, csv) = written(&text);
        let sp = spec(Reduce::Slice);
        let lay = resolve(&s, &sp).unwrap();
        let d = read_grid(&s, &csv, &lay, Reduce::Slice).unwrap();
        for iy in 0..4 {
            assert_eq!(d.values[0][iy * 3], f64::INFINITY, "row {iy}");
            let want = if iy == 3 {
                f64::NEG_INFINITY
            } else {
                32.0 * 3.6
            };
            assert_eq!(d.values[0][iy * 3 + 2], want, "row {iy}");
            assert_eq!(d.values[0][iy * 3 + 1], 31.0 * 3.6);
        }
        // The colour bar reaches the search's ends where cells lie beyond them, so the
        // found values (108 to 115 km/h) keep their colours off its ends.
        let mut heat = Heatmap::new(
            HeatAxis::new("x", vec![0.0, 1.0]),
            HeatAxis::new("y", vec![0.0]),
            Vec::new(),
        );
        let panel = |values: Vec<f64>| HeatPanel {
            title: String::new(),
            flags: vec![0; values.len()],
            values,
            boundary: Vec::new(),
        };
        heat.panels = vec![panel(vec![108.0, f64::INFINITY])];
        reach_the_range_searched(&mut heat, &s, &lay);
        assert_eq!(heat.range, Some((108.0, 540.0)));
        heat.panels = vec![
            panel(vec![108.0, f64::NEG_INFINITY]),
            panel(vec![115.0, 110.0]),
        ];
        heat.range = None;
        reach_the_range_searched(&mut heat, &s, &lay);
        assert_eq!(heat.range, Some((3.6, 115.0)));
        heat.panels = vec![panel(vec![108.0, 115.0])];
        heat.range = None;
        reach_the_range_searched(&mut heat, &s, &lay);
        assert_eq!(
            heat.range,
            Some((108.0, 115.0)),
            "none beyond: the values' own range"
        );
        // Over the wheelset kinds: a maximum of values beyond is beyond, a mean empty.
        let max = read_grid(&s, &csv, &lay, Reduce::Max).unwrap();
        assert_eq!(max.values[0][0], f64::INFINITY);
        let mean = read_grid(&s, &csv, &lay, Reduce::Mean).unwrap();
        assert!(mean.values[0][0].is_nan() && mean.values[0][1] == 31.0 * 3.6);
        // Drawn: the legend names both, the caption too; the cells take the over and
        // under colours, not the colormap's ends.
        let prov = Provenance::default();
        let d = draw(&s, &csv, &sp, 1, (640, 480), &prov, &Painter::Cpu).unwrap();
        assert!(
            d.caption.contains("stable to 540 km/h (above the range)"),
            "{}",
            d.caption
        );
        assert!(d.caption.contains("unstable at 3.6 km/h (below the range)"));
        let rgb = |c: [u8; 4]| [c[0], c[1], c[2]];
        let (top, bottom) = (rgb(OVER_COLOR), rgb(UNDER_COLOR));
        let count = |c: [u8; 3]| pixels_of(&d, c);
        // The column of ix 0 fills a third of the box's width: many top pixels.
        assert!(
            count(top) > 10_000 && count(bottom) > 1_000,
            "{} {}",
            count(top),
            count(bottom)
        );
        // Over a diverging map, whose over and under colours are nowhere else in the
        // picture (white is its background too): each where its cells are, a column
        // of four cells above the range and one cell below.
        let div = MapSpec {
            colormap: Some(Colormap::Diverging),
            ..sp.clone()
        };
        let d = draw(&s, &csv, &div, 1, (640, 480), &prov, &Painter::Cpu).unwrap();
        let (over, under) = crate::render::heatmap::beyond_colors(Colormap::Diverging);
        let count = |c: [u8; 4]| pixels_of(&d, [c[0], c[1], c[2]]);
        assert!(
            count(over) > 3 * count(under) && count(under) > 1_000,
            "{} {}",
            count(over),
            count(under)
        );
        // The file is as written: no number was made up.
        assert_eq!(std::fs::read_to_string(&csv).unwrap(), text);
        // A line plot over conicity at kx = 8 MN/m, one line per wheelset kind: the
        // point stable to the limit at +inf under a bound at 540 km/h, the one unstable
        // at the lowest speed at -inf over 3.6 km/h, none of them left out; its caption
        // says how they are drawn (marks, not colours).
        let line = MapSpec {
            y: None,
            panels: Some(P::WheelsetKind),
            at: vec![(P::PrimaryKx, 8e6)],
            ..spec(Reduce::Slice)
        };
        let fig = line_of(&s, &csv, &line, &Hatches::one("linear failed"));
        let p = &fig.panels[0];
        assert_eq!(p.series.len(), 2);
        assert_eq!(
            p.series[0].y,
            [f64::INFINITY, 31.0 * 3.6, f64::NEG_INFINITY]
        );
        let bound = |b: &Option<Bound>| b.as_ref().map(|b| (b.value, b.label.clone()));
        assert_eq!(
            bound(&p.above),
            Some((540.0, "stable to 540 km/h (above the range)".into()))
        );
        assert_eq!(
            bound(&p.below),
            Some((3.6, "unstable at 3.6 km/h (below the range)".into()))
        );
        let d = draw(&s, &csv, &line, 2, (640, 480), &prov, &Painter::Cpu).unwrap();
        assert!(
            d.caption
                .contains("Triangles pointing up at the top of the range: stable to 540 km/h")
                && !d.caption.contains("colour"),
            "{}",
            d.caption
        );
        // A sampled sweep's points likewise: every other point stable to the limit.
        let sampled = sampled_sweep("kind = \"linear_stability\"\nspeed = 30");
        let pts = csv_text(&sampled, |i, cells| {
            cells[0] = "stable".into();
            cells[search] = if i % 2 == 0 {
                "stable_to_limit".into()
            } else {
                cells[cs] = "40".into();
                "found".into()
            };
        });
        std::fs::write(&csv, &pts).unwrap();
        let d = draw(
            &sampled,
            &csv,
            &MapSpec::of("critical_speed"),
            1,
            (640, 480),
            &prov,
            &Painter::Cpu,
        )
        .unwrap();
        let named = pixels_of;
        // The same points all found: white only off the points.
        let found = csv_text(&sampled, |_, cells| {
            cells[0] = "stable".into();
            cells[search] = "found".into();
            cells[cs] = "40".into();
        });
        std::fs::write(&csv, &found).unwrap();
        let spec = MapSpec::of("critical_speed");
        let all_found = draw(&sampled, &csv, &spec, 1, (640, 480), &prov, &Painter::Cpu).unwrap();
        // Four discs in the over colour, each with at least 12 pixels wholly of it (the
        // pixels whose centres lie within 2 px of its centre), and the legend's.
        let more = named(&d, top) - named(&all_found, top);
        assert!(more >= 4 * 12, "{more} more white pixels");
        assert!(
            d.caption.contains("White points: stable to"),
            "{}",
            d.caption
        );
        std::fs::write(&csv, &text).unwrap();
        // The damping ratio has no search: its empty cells stay empty.
        let damping = resolve(&s, &MapSpec::of("damping_ratio")).unwrap();
        assert!(
            read_grid(&s, &csv, &damping, Reduce::Slice).unwrap().values[0]
                .iter()
                .all(|v| v.is_nan())
        );
    }

    #[test]
    fn cells_are_read_where_their_variant_is() {
        // The value encodes the coordinates: a transposed or shifted index changes it.
        let s = sweep();
        let dir = write_csv(&s, |c| Some((100 * c[0] + 10 * c[1] + c[2]) as f64));
        let mut sp = spec(Reduce::Slice);
        sp.panels = Some(P::WheelsetKind);
        let lay = resolve(&s, &sp).unwrap();
        let d = read_grid(&s, &dir.path().join("variants.csv"), &lay, sp.others).unwrap();
        assert_eq!((d.nx, d.ny, d.values.len()), (3, 4, 2));
        for p in 0..2 {
            for iy in 0..4 {
                for ix in 0..3 {
                    let want = (100 * ix + 10 * iy + p) as f64 * 3.6;
                    assert_eq!(
                        d.values[p][iy * 3 + ix],
                        want,
                        "panel {p} cell ({ix}, {iy})"
                    );
                }
            }
        }
        // x and y swapped: the map is the transpose.
        let mut sw = spec(Reduce::Slice);
        (sw.x, sw.y) = (Some(P::PrimaryKx), Some(P::Conicity));
        let lay = resolve(&s, &sw).unwrap();
        let d = read_grid(&s, &dir.path().join("variants.csv"), &lay, sw.others).unwrap();
        assert_eq!((d.nx, d.ny), (4, 3));
        assert_eq!(d.values[0][2 * 4 + 1], (100 * 2 + 10) as f64 * 3.6);
    }

    #[test]
    fn other_axes_are_sliced_or_reduced() {
        let s = sweep();
        let dir = write_csv(&s, |c| Some((10 * c[0] + c[1]) as f64 + 0.5 * c[2] as f64));
        let csv = dir.path().join("variants.csv");
        let cell = |sp: &MapSpec| {
            let lay = resolve(&s, sp).unwrap();
            read_grid(&s, &csv, &lay, sp.others).unwrap().values[0][3 + 2]
        };
        // Cell (ix 2, iy 1): 21 m/s for solid, 21.5 for irw, shown in km/h.
        let kmh = |v: f64| v * 3.6;
        assert_eq!(cell(&spec(Reduce::Slice)), kmh(21.0));
        let mut at = spec(Reduce::Slice);
        at.at = vec![(P::WheelsetKind, 1.0)];
        assert_eq!(cell(&at), kmh(21.5));
        assert_eq!(cell(&spec(Reduce::Min)), kmh(21.0));
        assert_eq!(cell(&spec(Reduce::Max)), kmh(21.5));
        assert_eq!(cell(&spec(Reduce::Mean)), (kmh(21.0) + kmh(21.5)) / 2.0);
        // The subtitle names the values used, not the first of a swept key.
        // The figure names quantities (the registry's labels, the choice as shown);
        // the text chunk names keys and values as input reads them.
        let lay = resolve(&s, &at).unwrap();
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Slice, Naming::Labels),
            "preset cho-kwak-2012, contact geometry = cone, creep law = linear, flange contact = off, \
             wheelset kind = IRW (slice 2 of 2)"
        );
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Slice, Naming::Keys),
            "preset cho-kwak-2012, contact.geometry = cone, contact.model = linear, flange.enabled = false, \
             wheelset.kind = irw (slice 2 of 2)"
        );
        let lay = resolve(&s, &spec(Reduce::Mean)).unwrap();
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Mean, Naming::Labels),
            "preset cho-kwak-2012, contact geometry = cone, creep law = linear, flange contact = off, \
             mean over wheelset kind"
        );
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Mean, Naming::Keys),
            "preset cho-kwak-2012, contact.geometry = cone, contact.model = linear, flange.enabled = false, \
             mean over wheelset.kind"
        );
    }

    /// Regression (every grey cell said only "no value": a variant refused before the
    /// run, one whose metric a hand-edited file left with an unknown status, one the
    /// run never reached and a mean over a bound looked alike, on the map and in its
    /// caption): the grey names why, each reason once, and only for grey cells (a
    /// hatched cell's other empty variant is not named). Regression too: a minimum,
    /// maximum or mean over the other axes was taken over the rows present, so a cell
    /// of a stopped run showed the IRW's value as the maximum over both kinds.
    #[test]
    fn regression_grey_cells_name_why_they_have_no_value() {
        let s = sweep();
        let (cs, search) = search_columns(&s);
        // Coordinates (conicity, kx, kind).
        let text = csv_text(&s, |i, cells| {
            cells[0] = "stable".into();
            cells[search] = "found".into();
            cells[cs] = "40".into();
            match s.coords(i)[..] {
                [0, 0, 0] => cells[0] = "invalid".into(),
                // Both kinds empty at (1, 0): linear failed (hatched) for solid, invalid
                // for IRW; the mean over kinds is hatched, its invalid variant unnamed.
                [1, 0, 0] => cells[0] = "linear_failed".into(),
                [1, 0, 1] => cells[0] = "invalid".into(),
                [2, 1, 1] => cells[0] = "edited".into(),
                [0, 3, 1] => cells[search] = "stable_to_limit".into(),
                _ => return,
            }
            cells[cs].clear();
        });
        // The run stopped before the variant at (2, 3, solid): no row.
        let missing = (0..s.len()).find(|&i| s.coords(i) == [2, 3, 0]).unwrap();
        let text: String = text
            .lines()
            .filter(|l| !l.starts_with(&format!("{missing},")))
            .map(|l| format!("{l}\n"))
            .collect();
        let (_dir, csv) = written(text);
        let grey = |sp: &MapSpec| {
            let lay = resolve(&s, sp).unwrap();
            read_grid(&s, &csv, &lay, sp.others).unwrap().no_value
        };
        let solid = grey(&spec(Reduce::Slice));
        assert_eq!(solid.words(), "invalid, not in the results");
        assert_eq!(solid.label(), "no value (invalid, not in the results)");
        let mut irw = spec(Reduce::Slice);
        irw.at = vec![(P::WheelsetKind, 1.0)];
        assert_eq!(grey(&irw).words(), "invalid, of an unknown status");
        // Over both kinds: (1, 0) is hatched; (0, 3)'s mean of 40 m/s and a bound.
        assert_eq!(
            grey(&spec(Reduce::Mean)).words(),
            "invalid, of an unknown status, not in the results, a mean over a bound"
        );
        assert_eq!(
            grey(&spec(Reduce::Max)).words(),
            "invalid, of an unknown status, not in the results"
        );
        let lay = resolve(&s, &spec(Reduce::Max)).unwrap();
        let max = read_grid(&s, &csv, &lay, Reduce::Max).unwrap();
        // Cell (2, 3): IRW's 40 m/s read, solid's row missing.
        assert!(max.values[0][3 * 3 + 2].is_nan(), "{}", max.values[0][11]);
        assert_eq!(max.values[0][3 * 3 + 1], 40.0 * 3.6);
        // A metric whose emptiness its status does not explain says its own reason for
        // a judged variant: the hysteresis of a variant whose V_B was found, or stable
        // to the limit, is empty for want of V_A or V_B; an invalid one's is invalid.
        let hysteresis = crate::scenario::ScenarioKind::CriticalSpeed
            .maps()
            .iter()
            .find(|m| m.column == "hysteresis")
            .unwrap();
        let mut h = NoValue::of(hysteresis.empty);
        for st in [Status::Found, Status::StableToLimit, Status::Invalid] {
            h.add(Some(st));
        }
        assert_eq!(
            h.label(),
            "no value (invalid, V_{A} or V_{B} not found in the range searched)"
        );
        // A map without grey cells names none.
        let full = write_csv(&s, |_| Some(30.0));
        let lay = resolve(&s, &spec(Reduce::Slice)).unwrap();
        let d = read_grid(&s, &full.path().join("variants.csv"), &lay, Reduce::Slice).unwrap();
        assert_eq!(
            (d.no_value.words(), d.no_value.label()),
            (String::new(), "no value".into())
        );
        // The caption says it as the legend does.
        let prov = Provenance::default();
        let d = draw(
            &s,
            &csv,
            &spec(Reduce::Slice),
            1,
            (640, 480),
            &prov,
            &Painter::Cpu,
        )
        .unwrap();
        assert!(
            d.caption
                .contains("grey cells: no value (invalid, not in the results)"),
            "{}",
            d.caption
        );
    }

    #[test]
    fn a_cell_with_an_empty_variant_is_empty_and_hatched_by_its_status() {
        let s = sweep();
        // Variant (ix 1, iy 2, irw) failed: no value.
        let dir = write_csv(&s, |c| (c != [1, 2, 1]).then_some(50.0));
        let csv = dir.path().join("variants.csv");
        for (reduce, empty) in [
            (Reduce::Slice, false),
            (Reduce::Min, true),
            (Reduce::Mean, true),
        ] {
            let lay = resolve(&s, &spec(reduce)).unwrap();
            let d = read_grid(&s, &csv, &lay, reduce).unwrap();
            let k = 2 * 3 + 1;
            assert_eq!(d.values[0][k].is_nan(), empty, "{reduce:?}");
            assert_eq!(d.flags[0][k] == FLAG_DIVERGED, empty, "{reduce:?}");
            assert_eq!(
                d.values[0].iter().filter(|v| v.is_nan()).count(),
                empty as usize
            );
        }
    }

    /// Regression (`dcw-conicity-vs-clutch`'s growth-rate map: a field of limit cycles,
    /// growth rate 0 give or take the noise, drew its zero level as dozens of loops over
    /// the whole map): a `stability_at_speed` map's default boundary is the edge of its
    /// `unstable` verdicts, read per cell as 0/1 and reduced as the metric, not a level
    /// of the growth rate; asked-for levels replace it.
    #[test]
    fn the_stability_boundary_is_the_verdicts_edge_not_the_growth_rates_zero() {
        let s = at_speed_sweep();
        let kind = s.scenario.kind;
        let (status, unstable, growth) = (
            0,
            kind.column("unstable").unwrap(),
            kind.column("growth_rate").unwrap(),
        );
        // Unstable (growing) from conicity index 2 for solid, 3 for irw; the growth
        // rate is noise of either sign; (conicity 0.4, 4 MN/m, irw) is undetermined.
        let text = csv_text(&s, |i, cells| {
            let c = s.coords(i);
            if c == [3, 2, 1] {
                cells[status] = "undetermined".into();
            } else {
                let u = c[0] >= 2 + c[2];
                cells[status] = (if u { "growing" } else { "decaying" }).into();
                cells[unstable] = format!("{u}");
                cells[growth] = format!("{}", if i % 2 == 0 { 1e-3 } else { -1e-3 });
            }
        });
        let (dir, csv) = written(text);
        let mut sp = MapSpec::of("growth_rate");
        sp.x = Some(P::Conicity);
        sp.y = Some(P::PrimaryKx);
        let lay = resolve(&s, &sp).unwrap();
        assert_eq!(
            lay.metric.boundary,
            Some(Boundary::Flag {
                column: "unstable",
                legend: "stability boundary (verdict)"
            })
        );
        // No level of the growth rate by default: the verdict's edge.
        assert!(levels(&sp, &lay, Some((-1e-3, 1e-3))).is_empty());
        assert_eq!(
            flag_boundary(&sp, &lay.metric),
            Some(("unstable", "stability boundary (verdict)"))
        );
        let cells = |reduce: Reduce| {
            let mut sp = sp.clone();
            sp.others = reduce;
            let lay = resolve(&s, &sp).unwrap();
            let f = read_flags(&s, &csv, &lay, reduce, unstable).unwrap();
            assert_eq!(f.len(), 1);
            f[0].iter()
                .map(|v| if v.is_nan() { 9.0 } else { *v })
                .collect::<Vec<_>>()
        };
        let rows = |r: [f64; 4]| [r, r, r].concat();
        // The solid slice; irw's slice with its undetermined variant (9: no value).
        assert_eq!(cells(Reduce::Slice), rows([0.0, 0.0, 1.0, 1.0]));
        let mut irw = sp.clone();
        irw.at = vec![(P::WheelsetKind, 1.0)];
        let lay = resolve(&s, &irw).unwrap();
        let f = &read_flags(&s, &csv, &lay, Reduce::Slice, unstable).unwrap()[0];
        assert_eq!(
            f[..11],
            [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
        );
        assert!(f[11].is_nan());
        // Over both kinds: unstable for some (max), for all (min), the share (mean).
        let mut max = rows([0.0, 0.0, 1.0, 1.0]);
        max[11] = 9.0;
        assert_eq!(cells(Reduce::Max), max);
        let mut min = rows([0.0, 0.0, 0.0, 1.0]);
        min[11] = 9.0;
        assert_eq!(cells(Reduce::Min), min);
        let mut mean = rows([0.0, 0.0, 0.5, 1.0]);
        mean[11] = 9.0;
        assert_eq!(cells(Reduce::Mean), mean);
        // Levels asked for replace the boundary; the peak |y| map draws the verdict's
        // too, and a metric of no default map none.
        sp.contour = Levels::Values(vec![0.0]);
        assert_eq!(levels(&sp, &lay, Some((-1e-3, 1e-3))).len(), 1);
        assert_eq!(flag_boundary(&sp, &lay.metric), None);
        let peak = resolve(&s, &MapSpec::of("peak_y")).unwrap();
        assert_eq!(
            flag_boundary(&MapSpec::of("peak_y"), &peak.metric),
            Some(("unstable", "stability boundary (verdict)"))
        );
        let rms = resolve(&s, &MapSpec::of("rms_y")).unwrap();
        assert_eq!(flag_boundary(&MapSpec::of("rms_y"), &rms.metric), None);
        // Drawn: the line and its legend entry are in the picture (dark pixels), and
        // not when the verdicts are gone (the same file, `unstable` emptied).
        let mut growth_map = MapSpec::of("growth_rate");
        (growth_map.x, growth_map.y) = (Some(P::Conicity), Some(P::PrimaryKx));
        let dark = |csv: &Path| {
            let d = drawn(&s, csv, &growth_map, (500, 400));
            d.canvas
                .rgba
                .chunks_exact(4)
                .filter(|p| p[..3].iter().all(|&c| c < 60))
                .count()
        };
        let with = dark(&csv);
        let text = std::fs::read_to_string(&csv).unwrap();
        let without = dir.path().join("without.csv");
        let emptied: Vec<String> = text
            .lines()
            .enumerate()
            .map(|(k, l)| {
                let mut c: Vec<&str> = l.split(',').collect();
                if k > 0 {
                    c[4 + unstable] = "";
                }
                c.join(",")
            })
            .collect();
        std::fs::write(&without, emptied.join("\n") + "\n").unwrap();
        let bare = dark(&without);
        eprintln!("dark pixels: {with} with the verdicts, {bare} without");
        // The legend's line and its 28 characters, and the line over the cells: 539
        // more dark pixels when measured (2,562 against 2,023); 100 is a margin well
        // below that.
        assert!(
            with > bare + 100,
            "with the verdicts {with} dark pixels, without {bare}"
        );
        // Its ticks point into the unstable cells: the solid slice's peak |y| map (no
        // values, grey cells), the boundary between conicity columns 1 and 2 in the
        // middle, the line's dark pixels beside it to the right (higher conicity,
        // unstable) and none to the left (grey cells, the white halo).
        let d = drawn(&s, &csv, &MapSpec::of("peak_y"), (600, 400));
        let (w, h) = (d.canvas.width, d.canvas.height);
        let line = |x: u32| {
            // Inside the plot box, below the three lines of the subtitle.
            (h * 27 / 100..h * 80 / 100)
                .filter(|&y| d.canvas.pixel(x, y)[..3].iter().all(|&c| c < 110))
                .count()
        };
        let xb = (w / 5..w * 4 / 5).max_by_key(|&x| line(x)).unwrap();
        let (left, right): (usize, usize) = (
            (xb - 4..=xb - 2).map(line).sum(),
            (xb + 2..=xb + 4).map(line).sum(),
        );
        assert!(
            line(xb) > 100,
            "the boundary at x {xb}: {} pixels",
            line(xb)
        );
        assert!(
            right > 30 && left == 0,
            "ticks: {left} px left, {right} px right"
        );
        assert!(
            d.caption
                .contains("Black line: stability boundary (verdict), ticked on its unstable side."),
            "{}",
            d.caption
        );
    }

    /// Regression (`render --metric peak_y --colormap rdbu` drew a colour bar from
    /// -26 to 26 mm, negative magnitudes): a diverging colormap chosen for a metric
    /// that is not signed spans its values; a signed metric's (the growth rate's)
    /// stays centred on zero.
    #[test]
    fn regression_a_diverging_colormap_centres_only_a_signed_metric() {
        let s = sweep();
        let dir = write_csv(&s, |c| Some(30.0 + c[0] as f64));
        let csv = dir.path().join("variants.csv");
        let sp = MapSpec {
            colormap: Some(Colormap::Diverging),
            contour: Levels::Values(Vec::new()),
            ..spec(Reduce::Slice)
        };
        let prov = Provenance::default();
        let d = draw(&s, &csv, &sp, 1, (640, 480), &prov, &Painter::Cpu).unwrap();
        // The slowest cells take the map's bottom colour: a whole column of cells, not
        // only the colour bar's last rows (centred, they would lie in its red half).
        let bottom = Colormap::Diverging.lookup(0.0).unwrap();
        let n = pixels_of(&d, bottom);
        assert!(n > 10_000, "{n} pixels of the bottom colour");
        // The growth rate is signed: its maps stay centred (`Heatmap::signed`).
        let kind = s.scenario.kind;
        let growth = &kind.columns()[kind.column("growth_rate").unwrap()];
        assert!(metric_of(&s, growth).0.colormap.is_diverging());
        // So is the hysteresis V_A - V_B (negative where V_B lies above V_A): its zero
        // must show, not be one teal of viridis among others. V_B is not.
        let cs = crate::scenario::ScenarioKind::CriticalSpeed;
        let diverging = |c: &str| {
            let m = cs.maps().iter().find(|m| m.column == c).unwrap();
            m.colormap.is_diverging()
        };
        assert!(diverging("hysteresis") && !diverging("critical_speed"));
    }

    /// Regression (the damping ratio's map, in `rdbu_r`, was dark red where the mode
    /// is best damped, and the growth rate's where it grows fastest): red means
    /// "unstable" on both. A damping ratio below zero is drawn red, a growth rate above
    /// zero red, and the most stable ends blue.
    #[test]
    fn regression_red_means_unstable_on_the_damping_ratio_map_as_on_the_growth_rate_map() {
        let s = sweep();
        let kind = s.scenario.kind;
        let col = kind.column("damping_ratio").unwrap();
        // Unstable (-0.1) in the first conicity column, well damped (+0.05) elsewhere.
        let text = csv_text(&s, |i, cells| {
            cells[0] = "decaying".into();
            let z = if s.coords(i)[0] == 0 { -0.1 } else { 0.05 };
            cells[col] = format!("{z}");
        });
        let (_dir, csv) = written(text);
        let sp = MapSpec {
            metric: "damping_ratio".into(),
            contour: Levels::Values(Vec::new()),
            ..spec(Reduce::Slice)
        };
        let d = drawn(&s, &csv, &sp, (640, 480));
        let count = |c: [u8; 3]| pixels_of(&d, c);
        // The unstable column of cells is the scale's end (-0.1 of a range centred on 0,
        // +-0.1): the dark red, over a whole column of cells, not the colour bar's rows.
        let dark_red = [0x67, 0x00, 0x1f];
        assert!(
            count(dark_red) > 10_000,
            "{} dark red pixels",
            count(dark_red)
        );
        let is_red = |[r, g, b]: [u8; 3]| r > g && r > b;
        let is_blue = |[r, g, b]: [u8; 3]| b > r && b > g;
        let damping = metric_of(&s, &kind.columns()[col]).0.colormap;
        assert!(is_red(damping.lookup(0.0).unwrap()) && is_blue(damping.lookup(1.0).unwrap()));
        // The growth rate's map the other way: red above zero.
        let sas = crate::scenario::ScenarioKind::StabilityAtSpeed;
        let growth = sas
            .maps()
            .iter()
            .find(|m| m.column == "growth_rate")
            .unwrap();
        let g = growth.colormap;
        assert!(is_red(g.lookup(1.0).unwrap()) && is_blue(g.lookup(0.0).unwrap()));
        // A column without a map of its own in its scenario (`linear_stability`'s
        // growth rate at the title's speed) follows the same rule.
        let own = &kind.columns()[kind.column("growth_rate").unwrap()];
        assert_eq!(metric_of(&s, own).0.colormap, Colormap::Diverging);
    }

    /// Runs of 8003 steps of 1 ms: the metrics window from step 6002 (not where the
    /// last two verdict windows start, so that the two are told apart), 8 verdict
    /// windows of 1000 steps after 3 remainder steps.
    fn test_times() -> RunTimes {
        RunTimes {
            dt: 0.001,
            steps: 8003,
            metrics_start: Some(6002),
            verdict: Some(VerdictWindows {
                first: 3,
                len: 1000,
                count: 8,
            }),
        }
    }

    /// A map states the stretch of the run its metric was measured over
    /// ([`Column::over`]), with the times of the result's runs from its manifest: as the
    /// subtitle's last item and as a sentence of the caption; in words alone where the
    /// runs' times are not known (a critical-speed search, whose runs differ); nothing
    /// for a quantity not measured over part of a run.
    #[test]
    fn a_map_states_the_stretch_of_the_run_its_metric_was_measured_over() {
        let manifest = serde_json::json!({
            "kind": "stability_at_speed", "time_step_s": 0.001, "steps": 8003,
            "metrics_window_start_step": 6002, "verdict_start_step": 3,
            "verdict_window_steps": 1000, "verdict_windows": 8,
        });
        let times = test_times();
        assert_eq!(RunTimes::of(&manifest), Some(times));
        // A bisection's runs differ in length: no times.
        let search = serde_json::json!({"time_step_s": 0.001, "max_steps_per_run": 8003});
        assert_eq!(RunTimes::of(&search), None);
        let curve = serde_json::json!({"time_step_s": 0.001, "steps": 500});
        let curve = RunTimes::of(&curve).unwrap();
        assert_eq!((curve.metrics_start, curve.verdict), (None, None));
        let subtitle = |o: Over, t: Option<&RunTimes>| Measured::of(o, t).map(|m| m.subtitle());
        let t = Some(&times);
        for (over, with, without) in [
            (
                Over::WholeRun,
                "t = 0 to 8.003 s (the whole run)",
                "over the whole run",
            ),
            (
                Over::MetricsWindow,
                "t = 6.002 to 8.003 s (the last quarter of the run)",
                "over the last quarter of the run",
            ),
            (
                Over::LastVerdictWindow,
                "t = 7.003 to 8.003 s (the last of the 8 verdict windows)",
                "over the last of the run's verdict windows",
            ),
            (
                Over::LastTwoVerdictWindows,
                "t = 6.003 to 8.003 s (the last two of the 8 verdict windows)",
                "from the last two of the run's verdict windows",
            ),
            (
                Over::KeptVerdictWindows,
                "t = 3.003 to 8.003 s (the last five of the 8 verdict windows)",
                "from the last five of the run's verdict windows",
            ),
            (
                Over::End,
                "t = 8.003 s (the end of the run)",
                "at the end of the run",
            ),
        ] {
            assert_eq!(subtitle(over, t).as_deref(), Some(with), "{over:?}");
            assert_eq!(subtitle(over, None).as_deref(), Some(without), "{over:?}");
        }
        // Each wheelset's own time on the arc has no one time span.
        let arc = "over each wheelset's time on the circular arc";
        assert_eq!(subtitle(Over::SteadyCurve, t).as_deref(), Some(arc));
        assert_eq!(subtitle(Over::Nothing, t), None);
        // Runs without verdict windows or metrics window: words alone.
        assert_eq!(
            subtitle(Over::MetricsWindow, Some(&curve)).as_deref(),
            Some("over the last quarter of the run")
        );
        assert_eq!(
            Measured::of(Over::LastTwoVerdictWindows, t)
                .unwrap()
                .sentence("growth rate of the oscillation"),
            " Growth rate of the oscillation from t = 6.003 to 8.003 s, the last two of the 8 verdict windows."
        );
        // On a map: the caption's sentence, from the provenance's times; the subtitle's
        // item changes the picture.
        let s = at_speed_sweep();
        let growth = s.scenario.kind.column("growth_rate").unwrap();
        let text = csv_text(&s, |i, cells| {
            cells[0] = "decaying".into();
            cells[growth] = format!("{}", -0.1 * (i % 7) as f64);
        });
        let (_dir, csv) = written(text);
        let draw_with = |metric: &str, times: Option<RunTimes>| {
            let prov = Provenance {
                times,
                ..Provenance::default()
            };
            draw(
                &s,
                &csv,
                &MapSpec::of(metric),
                1,
                (640, 480),
                &prov,
                &Painter::Cpu,
            )
            .unwrap()
        };
        let (known, unknown) = (
            draw_with("growth_rate", Some(times)),
            draw_with("growth_rate", None),
        );
        let said = " Growth rate of the oscillation from t = 6.003 to 8.003 s, the last two of the 8 verdict windows.";
        assert!(known.caption.contains(said), "{}", known.caption);
        assert!(
            unknown.caption.contains(
                " Growth rate of the oscillation from the last two of the run's verdict windows."
            ),
            "{}",
            unknown.caption
        );
        assert_ne!(
            known.canvas.rgba, unknown.canvas.rgba,
            "the subtitle states the times"
        );
        // A property of the parameters: no stretch stated.
        let conicity = draw_with("equivalent_conicity", Some(times));
        assert!(!conicity.caption.contains(" t = "), "{}", conicity.caption);
        assert!(
            !conicity.caption.contains("of the run"),
            "{}",
            conicity.caption
        );
    }

    /// Regression (`dcw-conicity-vs-clutch`'s growth-rate map painted its 929 limit
    /// cycles' growth rates, -1.4 to +1.3 1/s, as strong decay and growth: the
    /// beating of a bounded amplitude between its last two windows): a limit cycle's
    /// growth rate is hatched, not painted, and spans no colour range, on cells and on
    /// sampled points; its peak |y| is painted. It is hatched the other way from the
    /// diverged runs ([`FLAG_HATCH_BACK`]), and named apart from them; a cell reducing
    /// over both is hatched as diverged.
    #[test]
    fn regression_a_limit_cycle_s_growth_rate_is_hatched_not_painted() {
        // (Its maps slice the first wheelset kind, solid.)
        let s = at_speed_sweep();
        let kind = s.scenario.kind;
        let (growth, peak) = (
            kind.column("growth_rate").unwrap(),
            kind.column("peak_y").unwrap(),
        );
        // Limit cycles at conicity 0.3 and 0.4 (growth rates of +-1.4), decaying at
        // -0.5 elsewhere; the solid axle diverged at conicity 0.4 and 1 MN/m.
        let diverged = |c: &[usize]| c[0] == 3 && c[1] == 0 && c[2] == 0;
        let text = csv_text(&s, |i, cells| {
            let c = s.coords(i);
            let lc = c[0] >= 2;
            cells[0] = (if diverged(&c) {
                "diverged"
            } else if lc {
                "limit_cycle"
            } else {
                "decaying"
            })
            .into();
            cells[growth] = format!(
                "{}",
                if diverged(&c) {
                    f64::NAN
                } else if !lc {
                    -0.5
                } else if i % 2 == 0 {
                    1.4
                } else {
                    -1.4
                }
            )
            .replace("NaN", "");
            cells[peak] = "0.004".into();
        });
        let (_dir, csv) = written(text);
        let sp = MapSpec::of("growth_rate");
        let lay = resolve(&s, &sp).unwrap();
        for reduce in [Reduce::Slice, Reduce::Mean, Reduce::Max] {
            let data = read_grid(&s, &csv, &lay, reduce).unwrap();
            for (cell, (&v, &f)) in data.values[0].iter().zip(&data.flags[0]).enumerate() {
                let lc = cell % 4 >= 2;
                assert_eq!(v.is_nan(), lc, "cell {cell}: {v}");
                // Cell 3 reduces over the diverged solid axle (and, but for the
                // slice, the IRW's limit cycle): hatched as diverged.
                let want = match (cell, lc) {
                    (3, _) => FLAG_DIVERGED,
                    (_, true) => FLAG_HATCH_BACK,
                    _ => 0,
                };
                assert_eq!(f, want, "{reduce:?}: cell {cell}");
                if !lc {
                    assert_eq!(v, -0.5);
                }
            }
        }
        let d = drawn(&s, &csv, &sp, (640, 480));
        assert!(
            d.caption.contains(
                "Hatched cells (rising stripes): diverged; hatched cells (falling stripes): limit cycle."
            ),
            "{}",
            d.caption
        );
        // The peak |y| map paints them.
        let lay = resolve(&s, &MapSpec::of("peak_y")).unwrap();
        let data = read_grid(&s, &csv, &lay, Reduce::Slice).unwrap();
        let painted = data.values[0].iter().enumerate().filter(|&(c, _)| c != 3);
        assert!(
            painted.clone().all(|(_, &v)| (v - 4.0).abs() < 1e-9),
            "{:?}",
            data.values
        );
        assert_eq!(painted.count(), 11);
        // A line plot against conicity, one line per wheelset kind (at 1 MN/m): the
        // diverged solid axle a cross, the limit cycles rings.
        let line = MapSpec {
            x: Some(P::Conicity),
            y: None,
            panels: Some(P::WheelsetKind),
            ..MapSpec::of("growth_rate")
        };
        let fig = line_of(
            &s,
            &csv,
            &line,
            &Hatches::of(&resolve(&s, &line).unwrap().metric),
        );
        let p = &fig.panels[0];
        assert_eq!(
            (p.flagged_label.as_str(), p.flagged_back_label.as_str()),
            ("diverged", "limit cycle")
        );
        let marks = |k: usize| {
            (
                p.series[k].flagged.clone(),
                p.series[k].flagged_back.clone(),
            )
        };
        assert_eq!(
            marks(0),
            (
                vec![false, false, false, true],
                vec![false, false, true, false]
            )
        );
        assert_eq!(marks(1), (vec![false; 4], vec![false, false, true, true]));
        let d = drawn(&s, &csv, &line, (640, 480));
        assert!(
            d.caption.contains(
                "Crosses on the bottom edge: diverged; rings on the bottom edge: limit cycle."
            ),
            "{}",
            d.caption
        );
        // Sampled points: the same; a diverged one in the hatch's dark colour, the
        // limit cycles in its light colour.
        let sampled = sampled_sweep("kind = \"stability_at_speed\"\nspeed = \"120 km/h\"");
        let pts = csv_text(&sampled, |i, cells| {
            let (lc, div) = (i % 2 == 0, i == 1);
            cells[0] = (if div {
                "diverged"
            } else if lc {
                "limit_cycle"
            } else {
                "decaying"
            })
            .into();
            cells[growth] = (if div {
                ""
            } else if lc {
                "1.4"
            } else {
                "-0.5"
            })
            .into();
        });
        std::fs::write(&csv, pts).unwrap();
        let lay = resolve(&sampled, &sp).unwrap();
        let (points, _) = read_points(&sampled, &csv, &lay).unwrap();
        assert_eq!(points.len(), 8);
        for (i, p) in points.iter().enumerate() {
            let want = match i {
                1 => FLAG_DIVERGED,
                i if i % 2 == 0 => FLAG_HATCH_BACK,
                _ => 0,
            };
            assert_eq!(p.3, want, "point {i}: {p:?}");
            assert_eq!(p.2.is_nan(), want != 0, "point {i}: {p:?}");
        }
        let d = drawn(&sampled, &csv, &sp, (640, 480));
        assert!(
            d.caption
                .contains("Points in black: diverged; points in yellow: limit cycle."),
            "{}",
            d.caption
        );
        // With no limit cycle in the picture the diverged cells are just hatched.
        let only = csv_text(&s, |i, cells| {
            let div = diverged(&s.coords(i));
            cells[0] = (if div { "diverged" } else { "decaying" }).into();
            cells[growth] = (if div { "" } else { "-0.5" }).into();
        });
        std::fs::write(&csv, only).unwrap();
        let d1 = drawn(&s, &csv, &sp, (640, 480));
        assert!(
            d1.caption.contains(" Hatched cells: diverged.") && !d1.caption.contains("stripes"),
            "{}",
            d1.caption
        );
        // Four yellow points (measured: 13 px of the exact colour inside each outline
        // of r = 3.5 px), and one in the legend (its last 30 rows).
        let c = &d.canvas;
        let yellow = |rows: std::ops::Range<u32>| {
            rows.flat_map(|y| (0..c.width).map(move |x| (x, y)))
                .filter(|&(x, y)| c.pixel(x, y)[..3] == [255, 214, 0])
                .count()
        };
        let (legend, all) = (yellow(c.height - 30..c.height), yellow(0..c.height));
        assert!(
            legend > 0 && all - legend >= 4 * 10,
            "{legend} in the legend, {all} in all"
        );
    }

    /// A level boundary is ticked on the side its map paints red, the unstable side
    /// (a damping ratio below 0, a growth rate above), in every scenario's table and
    /// in the rule for columns without a map of their own (a verdict's boundary,
    /// ticked into its `unstable` cells: `the_stability_boundary_is_the_verdicts_edge…`).
    #[test]
    fn every_stability_boundary_is_ticked_on_its_red_side() {
        let is_red = |[r, g, b]: [u8; 3]| r > g + 40 && r > b + 40;
        let check = |m: &MapMetric| match m.boundary {
            Some(Boundary::Level { unstable, .. }) => {
                let end = if unstable == Side::Above { 1.0 } else { 0.0 };
                assert!(
                    is_red(m.colormap.lookup(end).unwrap()),
                    "{}: ticked {unstable:?}, painted {:?} there",
                    m.column,
                    m.colormap.lookup(end)
                );
                1
            }
            _ => 0,
        };
        let mut levels = 0;
        for kind in crate::scenario::ScenarioKind::ALL {
            for m in kind.maps() {
                levels += check(m);
            }
        }
        assert!(levels >= 1, "no level boundary in any table");
        let s = sweep();
        let kind = s.scenario.kind;
        for name in ["growth_rate", "damping_ratio"] {
            let (m, _) = metric_of(&s, &kind.columns()[kind.column(name).unwrap()]);
            assert_eq!(check(&m), 1, "{name}");
        }
        // The caption of a damping ratio's map names the side.
        let col = kind.column("damping_ratio").unwrap();
        let text = csv_text(&s, |i, cells| {
            cells[0] = "decaying".into();
            let z = if s.coords(i)[0] == 0 { -0.1 } else { 0.05 };
            cells[col] = format!("{z}");
        });
        let (_dir, csv) = written(text);
        let d = drawn(&s, &csv, &MapSpec::of("damping_ratio"), (640, 480));
        assert!(
            d.caption.contains(
                " Contour at 0: stability boundary, ticked on its unstable side (below 0)"
            ),
            "{}",
            d.caption
        );
        // Its colour bar's two slopes are said too (−0.1 below zero, 0.05 above).
        assert!(
            d.caption.ends_with(
                "; the colour bar has two slopes: its lower half spans -0.1 to 0, its \
                 upper half 0 to 0.05."
            ),
            "{}",
            d.caption
        );
    }

    /// A sampled sweep's points over a choice axis the map does not show (the
    /// wheelset kind) take a marker shape per choice, by each row's own variant (the
    /// rows here in reverse order), and the legend and caption name the shapes; a
    /// map that shows the axis, or a sweep without one, draws discs.
    #[test]
    fn a_sampled_choice_axis_the_map_does_not_show_picks_the_points_marker_shapes() {
        let text = "name = \"pts\"\n[scenario]\nkind = \"linear_stability\"\nspeed = 30\n\
                    [sampling]\nkind = \"sobol\"\nn = 12\n\
                    [[axis]]\nkey = \"wheel.conicity\"\nfrom = 0.05\nto = 0.4\n\
                    [[axis]]\nkey = \"primary.kx\"\nfrom = \"1 MN/m\"\nto = \"8 MN/m\"\n\
                    [[axis]]\nkey = \"wheelset.kind\"\nvalues = [\"solid\", \"irw\", \"dcw\"]\n";
        let s = Sweep::parse(text, Path::new("pts.toml")).unwrap();
        let kind = s.scenario.kind;
        let cs = kind.column("critical_speed").unwrap();
        let search = kind.column("search").unwrap();
        let csv_rows = csv_text(&s, |_, cells| {
            cells[0] = "stable".into();
            cells[cs] = "40".into();
            cells[search] = "found".into();
        });
        // The header, then the rows last first.
        let mut lines: Vec<&str> = csv_rows.lines().collect();
        lines[1..].reverse();
        let (_dir, csv) = written(lines.join("\n") + "\n");
        let lay = resolve(&s, &MapSpec::of("critical_speed")).unwrap();
        assert_eq!(marker_axis(&s, &lay), Some(2));
        let (pts, _, shapes) = read_marked_points(&s, &csv, &lay).unwrap();
        let (shape, labels, title) = shapes.unwrap();
        assert_eq!(
            (labels, title),
            (
                vec!["solid".to_string(), "IRW".into(), "DCW".into()],
                "wheelset kind"
            )
        );
        assert_eq!(shape.len(), pts.len());
        let mut taken = [false; 3];
        for (p, &m) in pts.iter().zip(&shape) {
            let i = (0..s.len())
                .find(|&i| s.point(i)[0] == p.0 && s.point(i)[1] * 1e-6 == p.1)
                .unwrap();
            assert_eq!(f64::from(m), s.point(i)[2], "variant {i}");
            taken[usize::from(m)] = true;
        }
        assert_eq!(taken, [true; 3]);
        let d = drawn(&s, &csv, &MapSpec::of("critical_speed"), (640, 480));
        assert!(
            d.caption.ends_with(
                " Marker shape by wheelset kind (discs: solid; squares: IRW; \
                 triangles pointing up: DCW)."
            ),
            "{}",
            d.caption
        );
        // Shown on an axis, or absent: discs.
        let mut on_x = MapSpec::of("critical_speed");
        (on_x.x, on_x.y) = (Some(P::WheelsetKind), Some(P::Conicity));
        assert_eq!(marker_axis(&s, &resolve(&s, &on_x).unwrap()), None);
        let two = sampled_sweep("kind = \"linear_stability\"\nspeed = 30");
        assert_eq!(
            marker_axis(
                &two,
                &resolve(&two, &MapSpec::of("critical_speed")).unwrap()
            ),
            None
        );
    }

    /// Regression (7 of `critical-speed-ramp-dcw`'s 10 values of V_B were flagged
    /// `rate_sensitive`, and its maps did not show it): V_B's and the hysteresis's
    /// cells whose variant is flagged are dotted, only those with a value, and the
    /// caption names them; cells too small for dots are counted instead.
    #[test]
    fn regression_a_rate_sensitive_critical_speed_is_dotted_and_named() {
        let s = critical_speed_sweep("method = \"ramp\"");
        let kind = s.scenario.kind;
        let col = |c: &str| kind.column(c).unwrap();
        let (vb, sens) = (col("critical_speed"), col("rate_sensitive"));
        // Conicity 0.1 to 0.3 x 4 stiffnesses (x 2 kinds, the map's slice: solid).
        // Flagged: (0.2, 1 MN/m) and (0.3, 8 MN/m), whose V_B is empty (no dot), and
        // the IRW slice's every variant (not shown).
        let flagged = |c: &[usize]| c[2] == 1 || (c[0], c[1]) == (1, 0) || (c[0], c[1]) == (2, 3);
        let text = csv_text(&s, |i, cells| {
            let c = s.coords(i);
            cells[0] = "found".into();
            if (c[0], c[1]) != (2, 3) {
                cells[vb] = format!("{}", 30.0 + c[0] as f64);
            }
            cells[sens] = if flagged(&c) { "1" } else { "0" }.into();
        });
        let (_dir, csv) = written(text);
        let mut sp = MapSpec::of("critical_speed");
        (sp.x, sp.y) = (Some(P::Conicity), Some(P::PrimaryKx));
        let d = drawn(&s, &csv, &sp, (640, 480));
        assert!(
            d.caption.contains(
                "; white dots: V_B sensitive to the ramp rate (rate_sensitive: V_B at half \
                 the ramp rate differs by more than 2 %, or only one of the two runs found it)"
            ),
            "{}",
            d.caption
        );
        // The cells dotted.
        let lay = resolve(&s, &sp).unwrap();
        let data = read_grid(&s, &csv, &lay, Reduce::Slice).unwrap();
        let mut heat = Heatmap::new(
            lay.x.heat_axis(),
            lay.y.as_ref().unwrap().heat_axis(),
            Vec::new(),
        );
        heat.panels = vec![HeatPanel {
            values: data.values[0].clone(),
            flags: data.flags[0].clone(),
            ..HeatPanel::default()
        }];
        assert_eq!(
            mark_caveat(&mut heat, &s, &csv, &lay, Reduce::Slice, RATE).unwrap(),
            1
        );
        let marked: Vec<usize> = (0..12)
            .filter(|&i| heat.panels[0].flags[i] & FLAG_MARKED != 0)
            .collect();
        assert_eq!(
            marked,
            [1],
            "cell (0.2, 1 MN/m) only: (0.3, 8 MN/m) has no value"
        );
        // Over the kinds, the maximum: every cell with a value has a flagged IRW.
        let mut max = heat.clone();
        assert_eq!(
            mark_caveat(&mut max, &s, &csv, &lay, Reduce::Max, RATE).unwrap(),
            11
        );
        // Too small for dots: the legend and the caption count them.
        let mut many = MapSpec::of("critical_speed");
        (many.x, many.y) = (Some(P::Conicity), Some(P::PrimaryKx));
        let small = drawn(&s, &csv, &many, (120, 90));
        assert!(
            small.caption.contains(
                "V_B sensitive to the ramp rate (rate_sensitive: V_B at half the ramp rate \
                 differs by more than 2 %, or only one of the two runs found it) in 1 \
                 cells, not dotted (cells under 10 px)"
            ),
            "{}",
            small.caption
        );
        // No caveat on V_A's map.
        let mut va = MapSpec::of("linear_critical_speed");
        (va.x, va.y) = (Some(P::Conicity), Some(P::PrimaryKx));
        assert!(!drawn(&s, &csv, &va, (640, 480)).caption.contains("dots"));
    }

    /// Regression (a ramp sweep's V_B against one axis, Cho & Kwak's figures, and a
    /// sampled sweep's points did not show which values are `rate_sensitive`; only
    /// grid maps dotted them): a line plot's flagged points and a sampled map's
    /// flagged points with a value take the caveat's dot, a reduced line's where some
    /// variant is flagged, and the captions name them.
    #[test]
    fn regression_rate_sensitive_points_of_line_plots_and_scattered_maps_are_dotted() {
        const NAMED: &str = "; larger points with a white dot: V_B sensitive to the ramp \
                             rate (rate_sensitive: \
                             V_B at half the ramp rate differs by more than 2 %, or only one \
                             of the two runs found it)";
        let s = critical_speed_sweep("method = \"ramp\"");
        let kind = s.scenario.kind;
        let col = |c: &str| kind.column(c).unwrap();
        let (vb, sens) = (col("critical_speed"), col("rate_sensitive"));
        // Along the conicity (0.1 to 0.3) at the slice 1 MN/m, solid: 0.2 flagged; 0.3
        // flagged without a value; at 8 MN/m (not the slice) 0.1 flagged.
        let text = csv_text(&s, |i, cells| {
            let c = s.coords(i);
            cells[0] = "found".into();
            if (c[0], c[1]) != (2, 0) {
                cells[vb] = format!("{}", 30.0 + c[0] as f64);
            }
            let flagged = c[2] == 0 && matches!((c[0], c[1]), (1, 0) | (2, 0) | (0, 3));
            cells[sens] = if flagged { "1" } else { "0" }.into();
        });
        let (_dir, csv) = written(text);
        let line = |others: Reduce| {
            let sp = MapSpec {
                metric: "critical_speed".into(),
                x: Some(P::Conicity),
                y: None,
                ..spec(others)
            };
            let lay = resolve(&s, &sp).unwrap();
            let hatches = Hatches::one("h");
            let (fig, _, _) =
                line_plot(&s, &csv, &sp, &lay, ("t", "f", &hatches), (640, 480)).unwrap();
            (fig, sp)
        };
        let (fig, sp) = line(Reduce::Slice);
        let p = &fig.panels[0];
        assert_eq!(p.series[0].marked, [false, true, true]);
        assert_eq!(p.caveated_points(), 1, "0.3 has no value to mark");
        assert!(p.contents().marked);
        let d = drawn(&s, &csv, &sp, (640, 480));
        assert!(d.caption.contains(NAMED), "{}", d.caption);
        // The largest over the others: 0.1's variant at 8 MN/m counts; 0.3's maximum
        // is empty (one of its variants has no value), so it takes no dot.
        let (max, _) = line(Reduce::Max);
        assert_eq!(max.panels[0].series[0].marked, [true, true, true]);
        assert_eq!(max.panels[0].caveated_points(), 2);
        // V_A's plot has no caveat.
        let va = MapSpec {
            metric: "linear_critical_speed".into(),
            ..sp.clone()
        };
        assert!(!drawn(&s, &csv, &va, (640, 480)).caption.contains("dots"));

        // A sampled sweep's points: 0 and 3 flagged with a value, 5 without one.
        let sampled = sampled_sweep("kind = \"critical_speed\"\nmethod = \"ramp\"");
        let text = csv_text(&sampled, |i, cells| {
            cells[0] = "found".into();
            if i != 5 {
                cells[vb] = "30".into();
            }
            cells[sens] = if [0, 3, 5].contains(&i) { "1" } else { "0" }.into();
        });
        let (_pdir, pcsv) = written(text);
        let mut sp = MapSpec::of("critical_speed");
        (sp.x, sp.y) = (Some(P::Conicity), Some(P::PrimaryKx));
        let lay = resolve(&sampled, &sp).unwrap();
        let (points, _) = read_points(&sampled, &pcsv, &lay).unwrap();
        let marked: Vec<usize> = (0..points.len())
            .filter(|&i| points[i].3 & FLAG_MARKED != 0)
            .collect();
        assert_eq!(marked, [0, 3]);
        let d = drawn(&sampled, &pcsv, &sp, (640, 480));
        assert!(d.caption.contains(NAMED), "{}", d.caption);
    }

    /// `critical_speed`'s caveat of V_B.
    const RATE: crate::scenario::Caveat = crate::scenario::Caveat {
        column: "rate_sensitive",
        legend: "V_{B} sensitive to the ramp rate",
        meaning: "rate_sensitive",
    };

    /// Regression (a critical-speed sweep's line plots of V_B and V_A each spanned
    /// their own values, V_B's 100 to 200 km/h, V_A's only the marks of "unstable at
    /// the lowest speed"): the two plots span one y range, both metrics' values and
    /// marks, and their captions say so; the hysteresis's plot keeps its own.
    #[test]
    fn regression_the_v_b_and_v_a_line_plots_share_one_y_range() {
        let s = critical_speed_sweep("");
        let kind = s.scenario.kind;
        let col = |c: &str| kind.column(c).unwrap();
        let (vb, search) = (col("critical_speed"), col("linear_search"));
        // V_B 100 to 200 km/h along the conicity; V_A unstable at the lowest speed.
        let text = csv_text(&s, |i, cells| {
            let ix = s.coords(i)[0] as f64;
            cells[0] = "found".into();
            cells[vb] = format!("{}", (100.0 + 50.0 * ix) / 3.6);
            cells[search] = "unstable_at_lowest_speed".into();
        });
        let (_dir, csv) = written(text);
        let plot = |metric: &str| {
            let sp = MapSpec {
                metric: metric.into(),
                x: Some(P::Conicity),
                y: None,
                ..spec(Reduce::Slice)
            };
            let lay = resolve(&s, &sp).unwrap();
            assert!(lay.y.is_none());
            let (fig, _, shared) = line_plot(
                &s,
                &csv,
                &sp,
                &lay,
                ("t", "f", &Hatches::one("h")),
                (640, 480),
            )
            .unwrap();
            (fig.panels[0].y_bounds(), shared)
        };
        let from = s.scenario.search.from * 3.6;
        let (b, shared_b) = plot("critical_speed");
        let (a, shared_a) = plot("linear_critical_speed");
        let (lo, hi) = b.unwrap();
        assert_eq!(b, a, "V_B's plot spans {b:?}, V_A's {a:?}");
        assert!(
            (lo - from).abs() < 1e-9 && (hi - 200.0).abs() < 1e-9,
            "{b:?}"
        );
        assert_eq!(shared_b, ["linear critical speed V_{A}"]);
        assert_eq!(shared_a, ["nonlinear critical speed V_{B}"]);
        let (h, shared_h) = plot("hysteresis");
        assert!(
            shared_h.is_empty() && h.is_none_or(|(lo, _)| lo > from),
            "{h:?}"
        );
        // Drawn: the caption says so.
        let sp = MapSpec {
            metric: "critical_speed".into(),
            x: Some(P::Conicity),
            y: None,
            ..spec(Reduce::Slice)
        };
        let d = drawn(&s, &csv, &sp, (640, 480));
        assert!(
            d.caption
                .ends_with(" Drawn over one y range with the plot of linear critical speed V_A."),
            "{}",
            d.caption
        );
        // Every variant stable to the top of both searches: both maps (no finite
        // value) span the search's top alone, and draw their cells past the bar.
        let text = csv_text(&s, |_, cells| {
            cells[0] = "stable_to_limit".into();
            cells[search] = "stable_to_limit".into();
        });
        std::fs::write(&csv, text).unwrap();
        for metric in ["critical_speed", "linear_critical_speed"] {
            let (b, _) = plot(metric);
            let to = s.scenario.search.to * 3.6;
            assert!(
                b.is_some_and(|(lo, hi)| lo == hi && (hi - to).abs() < 1e-9),
                "{metric}: {b:?}"
            );
            let sp = MapSpec {
                metric: metric.into(),
                ..spec(Reduce::Slice)
            };
            let d = drawn(&s, &csv, &sp, (640, 480));
            assert!(
                d.caption.contains("White cells: stable to"),
                "{}",
                d.caption
            );
        }
    }

    /// Regression (a critical-speed sweep's V_B and V_A maps each spanned their own
    /// values, so one colour was two speeds): the two are drawn on one colour scale,
    /// the span of both (with the search's top where some variant is stable to it),
    /// and their captions say so; a map without companions keeps its own range.
    #[test]
    fn regression_the_v_b_and_v_a_maps_share_one_colour_scale() {
        let s = critical_speed_sweep("");
        let kind = s.scenario.kind;
        let col = |c: &str| kind.column(c).unwrap();
        let (vb, va, search) = (
            col("critical_speed"),
            col("linear_critical_speed"),
            col("linear_search"),
        );
        // V_B 100 to 200 km/h along the conicity, V_A 150 to 300 km/h.
        let text = csv_text(&s, |i, cells| {
            let ix = s.coords(i)[0] as f64;
            cells[0] = "found".into();
            cells[vb] = format!("{}", (100.0 + 50.0 * ix) / 3.6);
            cells[va] = format!("{}", (150.0 + 75.0 * ix) / 3.6);
            cells[search] = "found".into();
        });
        let (_dir, csv) = written(text);
        let prov = Provenance::default();
        let map = |metric: &str| {
            let sp = MapSpec {
                metric: metric.into(),
                contour: Levels::Values(Vec::new()),
                ..spec(Reduce::Slice)
            };
            let d = draw(&s, &csv, &sp, 1, (640, 480), &prov, &Painter::Cpu).unwrap();
            let count = |k: usize| pixels_of(&d, Colormap::Viridis.table()[k]);
            // Pixels of the top entry and of the bottom one; the colour bar has a few.
            (count(255), count(0), d.caption)
        };
        // On the scale of 100 to 300 km/h: V_B's 200 km/h is the middle (entry 128),
        // no cell the top; V_A's 150 km/h the first quarter, no cell the bottom.
        let (top, bottom, caption) = map("critical_speed");
        assert!(
            top < 500 && bottom > 10_000,
            "V_B: {top} top, {bottom} bottom pixels"
        );
        assert!(
            caption.contains("Coloured on one scale with the map of linear critical speed V_A."),
            "{caption}"
        );
        let (top, bottom, caption) = map("linear_critical_speed");
        assert!(
            top > 10_000 && bottom < 500,
            "V_A: {top} top, {bottom} bottom pixels"
        );
        assert!(
            caption.contains("one scale with the map of nonlinear critical speed"),
            "{caption}"
        );
        // The hysteresis has no companion: its own range, no such sentence.
        let (_, _, caption) = map("hysteresis");
        assert!(!caption.contains("one scale"), "{caption}");
        // A variant stable to the top of V_A's search widens V_B's scale to the top.
        let text = csv_text(&s, |i, cells| {
            cells[0] = "found".into();
            cells[vb] = "30".into();
            if i == 0 {
                cells[search] = "stable_to_limit".into();
            } else {
                cells[va] = "40".into();
                cells[search] = "found".into();
            }
        });
        std::fs::write(&csv, text).unwrap();
        let lay = resolve(&s, &MapSpec::of("critical_speed")).unwrap();
        let data = read_grid(&s, &csv, &lay, Reduce::Slice).unwrap();
        let mut heat = Heatmap::new(
            lay.x.heat_axis(),
            lay.y.as_ref().unwrap().heat_axis(),
            Vec::new(),
        );
        heat.values = data.values[0].clone();
        let shared = share_the_range(&mut heat, &s, &csv, &MapSpec::of("critical_speed"), &lay);
        assert_eq!(shared.unwrap().len(), 1);
        let top = s.scenario.search.to * 3.6;
        assert_eq!(heat.range, Some((108.0, top)));
        // A sampled sweep's points likewise, its companion read at its points.
        let sampled = sampled_sweep("kind = \"critical_speed\"");
        let text = csv_text(&sampled, |i, cells| {
            cells[0] = "found".into();
            cells[vb] = "30".into();
            cells[va] = if i == 3 { "60" } else { "35" }.into();
            cells[search] = "found".into();
        });
        std::fs::write(&csv, text).unwrap();
        let sp = MapSpec::of("critical_speed");
        let lay = resolve(&sampled, &sp).unwrap();
        let mut heat = Heatmap::new(
            lay.x.heat_axis(),
            lay.y.as_ref().unwrap().heat_axis(),
            Vec::new(),
        );
        heat.points = read_points(&sampled, &csv, &lay).unwrap().0;
        share_the_range(&mut heat, &sampled, &csv, &sp, &lay).unwrap();
        assert_eq!(heat.range, Some((108.0, 216.0)));
    }

    /// Who drew what, as `run` and `render` print it: a line plot is drawn on the CPU
    /// whoever paints the cells of the other maps.
    #[test]
    fn the_painter_is_named_for_the_maps_it_drew() {
        let s = sweep();
        let line = MapSpec {
            y: None,
            ..spec(Reduce::Slice)
        };
        let summary = Vec::new();
        let prov = Provenance::default();
        let said = |specs: &[MapSpec], only| {
            let set = MapSet {
                dir: Path::new("."),
                sweep: &s,
                specs,
                only,
                size: DEFAULT_SIZE,
                prov: &prov,
                summary: &summary,
            };
            who_drew(&set, "the GPU (X)")
        };
        let both = [spec(Reduce::Slice), line.clone()];
        assert_eq!(
            said(&both[..1], None),
            "cells of the maps drawn by the GPU (X)"
        );
        assert_eq!(
            said(&both, None),
            "cells of the maps drawn by the GPU (X); line plots and scattered points by the CPU"
        );
        assert_eq!(
            said(&both, Some(2)),
            "line plots and scattered points drawn by the CPU"
        );
    }

    /// Without `[[map]]`, a grid of conicity × wheelset kind draws Cho & Kwak's line
    /// plots (critical speed against conicity, one line per kind), not a heat map two
    /// cells high; two numeric axes (or a third) still draw heat maps.
    #[test]
    fn a_numeric_axis_by_choices_draws_one_line_per_choice() {
        let cone = "[[axis]]\nkey = \"wheel.conicity\"\nvalues = [0.1, 0.2, 0.3]\n";
        let kinds = "[[axis]]\nkey = \"wheelset.kind\"\nvalues = [\"solid\", \"irw\"]\n";
        let head =
            "name = \"lines\"\n[scenario]\nkind = \"linear_stability\"\nspeed = \"100 km/h\"\n";
        for (first, second) in [(cone, kinds), (kinds, cone)] {
            let text = format!("{head}{first}{second}");
            let s = Sweep::parse(&text, Path::new("lines.toml")).unwrap();
            let specs = maps_of(&s);
            assert!(!specs.is_empty());
            for sp in &specs {
                assert_eq!(
                    (sp.x, sp.y, sp.panels),
                    (Some(P::Conicity), None, Some(P::WheelsetKind)),
                    "{text}"
                );
                let lay = resolve(&s, sp).unwrap();
                assert!(lay.y.is_none() && lay.panels.is_some());
            }
        }
        // Three axes (two numeric): heat maps as before.
        for sp in maps_of(&sweep()) {
            assert_eq!((sp.x, sp.y, sp.panels), (None, None, None));
        }
    }

    /// Regression (the ramp DCW sweep's maps named only its preset, not the DCW, the
    /// creep law or the flange contact its `[set]` chose): the fixed values are the
    /// preset, then `[set]` in file order, then
    /// the axes the map does not show; by label in the subtitle, by key in the chunk.
    /// Regression (the review of 2026-12-25 read the quickstart's 26 mm peak |y|
    /// against its 9 mm flange clearance, not told that flange contact was off): every
    /// map names its contact model where the sweep does not, after `[set]`; with
    /// profiles, the two profiles too; a part of it that `[set]` or an axis names is
    /// not named twice.
    #[test]
    fn regression_every_map_names_its_contact_model() {
        let text = SWEEP
            .replace("\"linear_stability\"", "\"stability_at_speed\"")
            .replace(
                "[scenario]",
                "[set]\n\"contact.geometry\" = \"profiles\"\n[scenario]",
            )
            + "[[axis]]\nkey = \"contact.model\"\nvalues = [\"linear\", \"saturated\"]\n";
        let s = Sweep::parse(&text, Path::new("maptest.toml")).unwrap();
        let mut sp = MapSpec::of("peak_y");
        (sp.x, sp.y) = (Some(P::Conicity), Some(P::PrimaryKx));
        let lay = resolve(&s, &sp).unwrap();
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Slice, Naming::Labels),
            "preset cho-kwak-2012, contact geometry = profiles, wheel profile = S1002, \
             rail profile = 60E1, flange contact = off, wheelset kind = solid (slice 1 of 2), \
             creep law = linear (slice 1 of 2)"
        );
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Slice, Naming::Keys),
            "preset cho-kwak-2012, contact.geometry = profiles, contact.wheel_profile = S1002, \
             contact.rail_profile = 60E1, flange.enabled = false, \
             wheelset.kind = solid (slice 1 of 2), contact.model = linear (slice 1 of 2)"
        );
        // On the cone, from the preset alone: geometry, creep law, flange contact.
        let s = sweep();
        let lay = resolve(&s, &spec(Reduce::Mean)).unwrap();
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Mean, Naming::Labels),
            "preset cho-kwak-2012, contact geometry = cone, creep law = linear, \
             flange contact = off, mean over wheelset kind"
        );
    }

    /// A map of the linear model's column names that model and what of the sweep it
    /// leaves out (regression: a V_A map captioned "creep law = saturated, flange
    /// contact = on", the sweep's settings for its V_B, read as the saturated model's).
    #[test]
    fn regression_a_linear_map_names_its_model_and_what_it_leaves_out() {
        // The linear model's own settings: nothing left out, no DCW.
        assert_eq!(linear_model(&sweep(), Naming::Labels), "linear model");
        // Saturated creep and flange contact set; a DCW whose stick torque is swept.
        let text = SWEEP
            .replace(
                "[scenario]",
                "[set]\n\"contact.model\" = \"saturated\"\n\"flange.enabled\" = true\n\"clutch.slip_torque\" = 0\n[scenario]",
            )
            .replace("[\"solid\", \"irw\"]", "[\"solid\", \"dcw\"]")
            + "[[axis]]\nkey = \"clutch.stick_torque\"\nvalues = [0, \"100 N*m\"]\n";
        let s = Sweep::parse(&text, Path::new("maptest.toml")).unwrap();
        assert_eq!(
            linear_model(&s, Naming::Labels),
            "linear model (without creep law = saturated and flange contact = on; \
             clutch linearised stuck where clutch stick torque > 0)"
        );
        assert_eq!(
            linear_model(&s, Naming::Keys),
            "linear model (without contact.model = saturated and flange.enabled = true; \
             clutch linearised stuck where clutch.stick_torque > 0)"
        );
        // Every stick torque above 0: stuck; all 0: open. A swept key the model leaves
        // out is named as swept; an irregularity of the [set] is left out too.
        let stuck = text.replace(
            "values = [0, \"100 N*m\"]",
            "values = [\"50 N*m\", \"100 N*m\"]",
        );
        let s = Sweep::parse(&stuck, Path::new("maptest.toml")).unwrap();
        assert!(linear_model(&s, Naming::Labels).ends_with("; clutch linearised stuck)"));
        let open = text
            .replace(
                "values = [0, \"100 N*m\"]",
                "values = [\"linear\", \"saturated\"]",
            )
            .replace("key = \"clutch.stick_torque\"", "key = \"contact.model\"")
            .replace(
                "\"contact.model\" = \"saturated\"\n",
                "\"clutch.stick_torque\" = 0\n\"irregularity.amplitude\" = \"1 mm\"\n",
            );
        let s = Sweep::parse(&open, Path::new("maptest.toml")).unwrap();
        assert_eq!(
            linear_model(&s, Naming::Labels),
            "linear model (without creep law (swept), flange contact = on and lateral \
             bump amplitude = 1 mm; clutch linearised open)"
        );
        // Drawn: the V_A map's subtitle and caption say it; a map of a column measured
        // on the runs does not.
        let dir = write_csv(
            &Sweep::parse(&stuck, Path::new("maptest.toml")).unwrap(),
            |c| Some(30.0 + c[0] as f64),
        );
        let csv = dir.path().join("variants.csv");
        let s = Sweep::parse(&stuck, Path::new("maptest.toml")).unwrap();
        let mut sp = MapSpec::of("critical_speed");
        (sp.x, sp.y) = (Some(P::Conicity), Some(P::PrimaryKx));
        let d = drawn(&s, &csv, &sp, (900, 640));
        assert!(
            d.caption.contains(
                "Linear critical speed V_A is from the linear model (without \
                 contact.model = saturated and flange.enabled = true; clutch linearised stuck)."
            ),
            "{}",
            d.caption
        );
        let sub = d.text.iter().find(|(k, _)| k == "railsweep.fixed").unwrap();
        assert!(
            !sub.1.contains("linear model"),
            "the fixed values are the sweep's"
        );
        let s = at_speed_sweep();
        let lay = resolve(&s, &MapSpec::of("growth_rate")).unwrap();
        let col = &s.scenario.kind.columns()[lay.metric_col];
        assert_ne!(col.over, Over::LinearModel, "measured on the runs");
        // `critical_speed`'s V_A is the linear model's; its V_B is measured on the runs.
        let kind = crate::scenario::ScenarioKind::CriticalSpeed;
        let over = |name: &str| kind.columns()[kind.column(name).unwrap()].over;
        assert_eq!(over("linear_critical_speed"), Over::LinearModel);
        assert_ne!(over("critical_speed"), Over::LinearModel);
    }

    #[test]
    fn the_fixed_values_name_the_set_table_and_the_other_axes() {
        let text = SWEEP.replace(
            "[scenario]",
            "[set]\n\"flange.enabled\" = true\n\"contact.model\" = \"saturated\"\n\"secondary.cy\" = \"20 kN*s/m\"\n[scenario]",
        );
        let s = Sweep::parse(&text, Path::new("maptest.toml")).unwrap();
        let lay = resolve(&s, &spec(Reduce::Slice)).unwrap();
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Slice, Naming::Labels),
            "preset cho-kwak-2012, flange contact = on, creep law = saturated, \
             secondary lateral damping = 20 kN·s/m, contact geometry = cone, \
             wheelset kind = solid (slice 1 of 2)"
        );
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Slice, Naming::Keys),
            "preset cho-kwak-2012, flange.enabled = true, contact.model = saturated, \
             secondary.cy = 20 kN·s/m, contact.geometry = cone, \
             wheelset.kind = solid (slice 1 of 2)"
        );
    }

    /// The figure names each quantity as the registry labels it, with the unit it
    /// shows, and each choice as shown (regression: the maps were labelled
    /// `wheel.conicity` and `primary.kx [MN/m]`, railsweep's keys).
    #[test]
    fn axes_panels_and_legends_name_quantities_not_keys() {
        let s = sweep();
        let mut sp = spec(Reduce::Slice);
        sp.panels = Some(P::WheelsetKind);
        let lay = resolve(&s, &sp).unwrap();
        assert_eq!(lay.x.label, "equivalent conicity λ");
        assert_eq!(
            lay.y.as_ref().unwrap().label,
            "primary longitudinal stiffness [MN/m]"
        );
        let p = lay.panels.as_ref().unwrap();
        assert_eq!(p.names, ["solid", "IRW"]);
        assert_eq!(shown_setting(&s, p.k, 1.0), "wheelset kind = IRW");
        // A boolean shows on and off; both, and every shown choice, read back.
        assert_eq!(shown_name(P::FlangeEnabled, 1.0), "on");
        assert_eq!(shown_name(P::FlangeEnabled, 0.0), "off");
        for &key in params::ALL {
            let n = match key.spec().kind {
                Kind::Bool => 2,
                Kind::Choice(names) => names.len(),
                Kind::Real { .. } => continue,
            };
            for i in 0..n {
                let shown = shown_name(key, i as f64);
                assert_eq!(
                    params::parse_value(key, &shown),
                    Ok(i as f64),
                    "{}: `{shown}`",
                    key.key()
                );
            }
        }
    }

    /// Regression: a `[[map]]` of a metric that is not one of its scenario's default
    /// maps (the quickstart's `max_q`) was titled and colour-barred by the CSV key
    /// (`max_q [N]`); it is named by its column's figure label, in the unit shown, in
    /// the title, the colour bar and the caption, and only the text chunk keeps the key.
    #[test]
    fn regression_a_non_default_metric_is_named_by_its_label_not_its_key() {
        let s = sweep();
        let dir = write_csv(&s, |c| Some(20.0 + c[0] as f64));
        let csv = dir.path().join("variants.csv");
        let prov = Provenance {
            software: "0.1.0 (abc)".into(),
            backend: "cpu".into(),
            sweep_sha256: "00ff".into(),
            fingerprint: "ee".into(),
            times: None,
        };
        let mut sp = spec(Reduce::Slice);
        sp.metric = "damping_frequency".into();
        let lay = resolve(&s, &sp).unwrap();
        assert_eq!(lay.shown.label, "frequency of the least damped mode [Hz]");
        let d = draw(&s, &csv, &sp, 1, (640, 480), &prov, &Painter::Cpu).unwrap();
        let text: std::collections::HashMap<_, _> = d.text.iter().cloned().collect();
        // Regression too: it was titled by the range the critical speed is searched
        // over, though it is evaluated at the scenario's speed.
        assert_eq!(
            text["Title"],
            "maptest: frequency of the least damped mode at 100 km/h"
        );
        assert!(
            d.caption
                .starts_with("frequency of the least damped mode at 100 km/h over "),
            "{}",
            d.caption
        );
        assert_eq!(text["railsweep.metric"], "damping_frequency [Hz]");
        // The quickstart scenario's `max_q`, the map the bug was found on.
        let at_speed = Sweep::parse(
            &SWEEP.replace("linear_stability", "stability_at_speed"),
            Path::new("q.toml"),
        )
        .unwrap();
        let lay = resolve(&at_speed, &MapSpec::of("max_q")).unwrap();
        assert_eq!(lay.shown.label, "largest lateral rail force Y [N]");
        assert_eq!(
            title(&at_speed, &lay),
            "maptest: largest lateral rail force Y at 100 km/h"
        );
    }

    /// Regression (the Y/Q map's caption ended "Contours at 0.5, 0.55 and 0.6 -.", the
    /// pure number's unit written as a dash): a level of a pure number has no unit.
    #[test]
    fn regression_a_pure_number_s_levels_have_no_unit_in_the_caption() {
        let shows = crate::render::heatmap::Contents {
            levels: vec![true, true, false],
            ..Default::default()
        };
        let lines = MapLines {
            boundary: None,
            levels: vec![(0.5, true, None), (0.55, true, None), (0.9, false, None)],
            ..MapLines::default()
        };
        let diverged = Hatches::one("diverged");
        let words = |unit| Words {
            hatched: &diverged,
            no_value: "no value",
            above: "",
            below: "",
            unit,
        };
        assert_eq!(
            what_it_shows(
                Drawing::Cells(Colormap::Viridis),
                &shows,
                &lines,
                &words("-")
            ),
            " Contours at 0.5 and 0.55; no value reaches 0.9 (no line)."
        );
        assert_eq!(
            what_it_shows(
                Drawing::Cells(Colormap::Viridis),
                &shows,
                &lines,
                &words("kN")
            ),
            " Contours at 0.5 and 0.55 kN; no value reaches 0.9 kN (no line)."
        );
    }

    /// Regression (the Sobol sweep's scattered points, solid and IRW mixed, said only
    /// "all 1024 points"): a sampled map's fixed values name the sampled axes it does
    /// not show, whose values vary from point to point too; and every column a scenario
    /// evaluates at its speed is one of its columns.
    #[test]
    fn regression_a_sampled_map_names_the_axes_it_does_not_show() {
        let s = Sweep::parse(
            "name = \"pts\"\n[scenario]\nkind = \"linear_stability\"\nspeed = 30\n\
             [sampling]\nkind = \"sobol\"\nn = 8\n[[axis]]\nkey = \"wheel.conicity\"\n\
             from = 0.05\nto = 0.4\n[[axis]]\nkey = \"primary.kx\"\nfrom = \"1 MN/m\"\n\
             to = \"8 MN/m\"\n[[axis]]\nkey = \"wheelset.kind\"\nvalues = [\"solid\", \"irw\"]\n\
             [[axis]]\nkey = \"primary.ky\"\nfrom = \"1 MN/m\"\nto = \"8 MN/m\"\n",
            Path::new("pts.toml"),
        )
        .unwrap();
        let lay = resolve(&s, &MapSpec::of("critical_speed")).unwrap();
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Slice, Naming::Labels),
            "preset cho-kwak-2012, contact geometry = cone, creep law = linear, flange contact = off, \
             all 8 points, wheelset kind and primary lateral \
             stiffness sampled too"
        );
        assert_eq!(
            fixed_values(&s, &lay, Reduce::Slice, Naming::Keys),
            "preset cho-kwak-2012, contact.geometry = cone, contact.model = linear, flange.enabled = false, \
             all 8 points, wheelset.kind and primary.ky sampled too"
        );
        for kind in crate::sweep::ScenarioKind::ALL {
            for c in kind.spec().at_speed {
                assert!(kind.column(c).is_some(), "{}: {c}", kind.name());
            }
        }
    }

    /// The sweep of the golden maps: a grid over conicity (a range), primary
    /// longitudinal stiffness (a log range) and wheelset kind, its maps asked for in
    /// the file: the heat map's panels by kind with two contours, and a line plot; a
    /// `[set]` long enough that the subtitle takes two lines.
    const GOLDEN_SWEEP: &str = r#"name = "golden"
preset = "cho-kwak-2012"
[set]
"carbody.mass" = "14 t"
"primary.ky" = "5 MN/m"
"flange.clearance" = "8 mm"
"wheel.radius" = "0.45 m"
"track.radius" = "0 m"
[scenario]
kind = "linear_stability"
speed = "100 km/h"
[[axis]]
key = "wheel.conicity"
from = 0.05
to = 0.4
steps = 8
[[axis]]
key = "primary.kx"
from = "1 MN/m"
to = "16 MN/m"
steps = 5
scale = "log"
[[axis]]
key = "wheelset.kind"
values = ["solid", "irw"]
[[map]]
metric = "critical_speed"
x = "wheel.conicity"
y = "primary.kx"
panels = "wheelset.kind"
contour = ["150 km/h", "250 km/h"]
[[map]]
metric = "critical_speed"
x = "wheel.conicity"
panels = "wheelset.kind"
others = "slice"
at = { "primary.kx" = "4 MN/m" }
"#;

    /// The critical speed of the golden sweeps' variant at conicity `lambda` and
    /// stiffness `kx` [N/m], solid wheelset [m/s]: falling with conicity, rising with
    /// stiffness (72 to 400 km/h over the grid).
    fn golden_speed(lambda: f64, kx: f64) -> f64 {
        20.0 + 55.0 * (0.45 - lambda) / 0.4 * (1.0 + 0.35 * (kx / 1e6).log2())
    }

    /// The golden images of what `map::draw` draws from a sweep file and its
    /// `variants.csv`, layout and text included (`tests/golden/map-*.png`, up to the
    /// layout tolerance of [`crate::render::golden`]): a heat map in two panels with
    /// contours, hatched (linear failed), grey (invalid) and past-the-colour-bar
    /// (stable to the limit) cells; a line plot with a cross, a break and triangles;
    /// scattered points of a Sobol sweep. `RAILSWEEP_UPDATE_GOLDEN=1` rewrites them.
    /// Regressions: the scattered points' legend called a `linear_failed` point
    /// "diverged" (its caption said "linear failed"), a cell's box was its swatch, and
    /// the Sobol sequence's first point, on the corner of the ranges, was cut by the
    /// frame.
    #[test]
    fn golden_images_of_a_heat_map_a_line_plot_and_scattered_points() {
        let s = Sweep::parse(GOLDEN_SWEEP, Path::new("golden.toml")).unwrap();
        let (cs, search) = search_columns(&s);
        let text = csv_text(&s, |i, cells| {
            let (c, p) = (s.coords(i), s.point(i));
            match (c[2], c[0], c[1]) {
                // Solid: linear failed at one corner, one variant refused.
                (0, 7, 0) | (0, 6, 0) => cells[0] = "linear_failed".into(),
                (0, 3, 2) => cells[0] = "invalid".into(),
                // IRW: no hunting up to the top speed below conicity 0.2.
                (1, ix, _) if ix < 3 => {
                    cells[0] = "stable".into();
                    cells[search] = "stable_to_limit".into();
                }
                (k, _, _) => {
                    cells[0] = "stable".into();
                    cells[search] = "found".into();
                    let v = golden_speed(p[0], p[1]) * if k == 1 { 1.4 } else { 1.0 };
                    cells[cs] = format!("{v}");
                }
            }
        });
        let (_dir, csv) = written(text);
        let prov = Provenance::default();
        let specs = maps_of(&s);
        assert_eq!(specs.len(), 2);
        let heat = draw(&s, &csv, &specs[0], 1, (720, 400), &prov, &Painter::Cpu).unwrap();
        crate::render::golden::check(&heat.canvas, "map-heat.png");
        let line = draw(&s, &csv, &specs[1], 2, (640, 400), &prov, &Painter::Cpu).unwrap();
        crate::render::golden::check(&line.canvas, "map-lines.png");
        // Scattered points: a Sobol sweep over the same two numeric axes, its default
        // map (V_A).
        let sampled = Sweep::parse(
            "name = \"golden-sobol\"\npreset = \"cho-kwak-2012\"\n[scenario]\n\
             kind = \"linear_stability\"\nspeed = \"100 km/h\"\n[sampling]\n\
             kind = \"sobol\"\nn = 64\n[[axis]]\nkey = \"wheel.conicity\"\nfrom = 0.05\n\
             to = 0.4\n[[axis]]\nkey = \"primary.kx\"\nfrom = \"1 MN/m\"\n\
             to = \"16 MN/m\"\nscale = \"log\"\n",
            Path::new("golden-sobol.toml"),
        )
        .unwrap();
        let text = csv_text(&sampled, |i, cells| {
            let p = sampled.point(i);
            cells[0] = "stable".into();
            if i == 5 {
                cells[0] = "linear_failed".into();
            } else if p[0] < 0.1 {
                cells[search] = "stable_to_limit".into();
            } else {
                cells[search] = "found".into();
                cells[cs] = format!("{}", golden_speed(p[0], p[1]));
            }
        });
        std::fs::write(&csv, text).unwrap();
        let spec = &maps_of(&sampled)[0];
        let points = draw(&sampled, &csv, spec, 1, (640, 400), &prov, &Painter::Cpu).unwrap();
        crate::render::golden::check(&points.canvas, "map-points.png");
    }

    #[test]
    fn a_map_of_each_shape_is_drawn_with_its_text() {
        let s = sweep();
        let dir = write_csv(&s, |c| Some(20.0 + c[0] as f64 + 2.0 * c[1] as f64));
        let csv = dir.path().join("variants.csv");
        let prov = Provenance {
            software: build_name("0.1.0", "abc", "true"),
            backend: "cpu".into(),
            sweep_sha256: "00ff".into(),
            fingerprint: "ee".into(),
            times: None,
        };
        let d = draw(
            &s,
            &csv,
            &spec(Reduce::Slice),
            1,
            (640, 480),
            &prov,
            &Painter::Cpu,
        )
        .unwrap();
        assert_eq!((d.canvas.width, d.canvas.height), (640, 480));
        assert_eq!(d.file, "01-critical_speed-wheel.conicity-primary.kx.png");
        let text: std::collections::HashMap<_, _> = d.text.iter().cloned().collect();
        assert_eq!(text["railsweep.metric"], "critical_speed [m/s]");
        assert_eq!(
            text["railsweep.fixed"],
            "preset cho-kwak-2012, contact.geometry = cone, contact.model = linear, flange.enabled = false, \
             wheelset.kind = solid (slice 1 of 2)"
        );
        assert_eq!(text["railsweep.sweep_sha256"], "00ff");
        // Regression (a map redrawn by `railsweep render` on a newer build named the
        // build that had computed it as its `Software`): `Software` is the build that
        // drew the image, `railsweep.computed_by` the one that computed the values.
        assert_eq!(
            text["railsweep.computed_by"],
            "railsweep 0.1.0 (abc, modified)"
        );
        let (version, commit) = (
            crate::results::manifest::VERSION,
            crate::results::manifest::COMMIT,
        );
        assert!(
            text["Software"].starts_with(&format!("railsweep {version} ({commit}")),
            "{}",
            text["Software"]
        );
        assert_eq!(
            text["Title"],
            "maptest: linear critical speed V_A (searched from 3.6 to 540 km/h)"
        );
        // A line plot over x, one line per wheelset kind.
        let mut line = MapSpec::of("critical_speed");
        line.x = Some(P::Conicity);
        line.panels = Some(P::WheelsetKind);
        let d = draw(&s, &csv, &line, 2, (640, 480), &prov, &Painter::Cpu).unwrap();
        assert_eq!(d.file, "02-critical_speed-wheel.conicity.png");
        assert!(
            d.caption.contains(
                "against equivalent conicity λ (wheel.conicity), \
                 one line per wheelset kind (wheelset.kind); \
                 preset cho-kwak-2012, contact.geometry = cone, contact.model = linear, \
                 flange.enabled = false, primary.kx = 1 MN/m (slice 1 of 4)."
            ),
            "{}",
            d.caption
        );
        // The default maps of the scenario, then a written set with its index page.
        let specs = maps_of(&s);
        assert_eq!(specs.len(), s.scenario.kind.maps().len());
        let set = MapSet {
            dir: dir.path(),
            sweep: &s,
            specs: &specs,
            only: None,
            size: (400, 300),
            prov: &prov,
            summary: &[],
        };
        let written = write_all(&set, &Painter::Cpu).unwrap();
        assert_eq!(written.len(), specs.len() + 1);
        let index = std::fs::read_to_string(dir.path().join(INDEX)).unwrap();
        for f in map_files(dir.path()) {
            let name = f.file_name().unwrap().to_str().unwrap().to_string();
            assert!(index.contains(&name), "{name} not on the page");
            let t = png_text(&f).unwrap();
            assert!(
                t.iter()
                    .any(|(k, v)| k == "railsweep.sweep" && v == "maptest"),
                "{t:?}"
            );
        }
    }

    #[test]
    fn display_units_are_the_engineers() {
        assert_eq!(display_unit("m/s"), ("km/h", 3.6));
        assert_eq!(display_unit("m"), ("mm", 1e3));
        assert_eq!(display_unit("N/m"), ("MN/m", 1e-6));
        assert_eq!(display_unit("W"), ("W", 1.0));
        assert_eq!(fmt_num(120.0), "120");
        assert_eq!(fmt_num(0.125), "0.125");
        assert_eq!(fmt_num(33.333333), "33.33");
    }

    /// A value as a map (or an error's list of the axis's values) writes it names its
    /// grid point: every point of a 16-step log range of stiffness, written to four
    /// figures (`1.585 MN/m`) and read back, is found; a value between points, or one
    /// that two points are both shown as, names none.
    #[test]
    fn a_value_as_a_map_shows_it_names_its_grid_point() {
        let values: Vec<f64> = (0..16)
            .map(|i| 1e5 * (1e8f64 / 1e5).powf(i as f64 / 15.0))
            .collect();
        let ax = crate::sweep::Axis {
            key: P::PrimaryKx,
            values: values.clone(),
            scale: Some(crate::sweep::Scale::Log),
            continuous: false,
        };
        let mut rounded = 0;
        for (i, &w) in values.iter().enumerate() {
            let text = format_axis_value(ax.key, w);
            let v = params::parse_value_in(ax.key, &text, None).unwrap();
            rounded += usize::from(ax.position(v).is_none());
            assert_eq!(grid_point(&ax, v), Some(i), "{text}");
        }
        assert!(rounded > 8, "the shown values are rounded: {rounded}");
        assert_eq!(grid_point(&ax, 0.5 * (values[3] + values[4])), None);
        let twin = crate::sweep::Axis {
            values: vec![1.0e6, 1.00001e6],
            ..ax
        };
        assert_eq!(grid_point(&twin, 1.000004e6), None, "both shown as 1 MN/m");
        assert_eq!(grid_point(&twin, 1.00001e6), Some(1), "exact");
    }

    /// Every parameter's unit as a map shows it, typeset (`kN·m·s/rad`), reads back
    /// through the unit parser as the quantity it stands for: one shown unit is
    /// `1 / scale` SI units, of the parameter's own dimension (a wrong display factor or
    /// a typeset unit the parser refuses fails here). Every metric column's too.
    #[test]
    fn every_shown_unit_reads_back_as_its_quantity() {
        let mut units: Vec<(&str, (&str, f64))> = params::ALL
            .iter()
            .filter_map(|&p| match p.spec().kind {
                Kind::Real { unit, .. } => Some((unit, shown_unit(p).unwrap())),
                _ => None,
            })
            .collect();
        for kind in crate::sweep::ScenarioKind::ALL {
            units.extend(
                kind.columns()
                    .iter()
                    .map(|c| (c.unit, display_unit(c.unit))),
            );
        }
        let mut seen = 0;
        for (si, (shown, scale)) in units {
            // Pure numbers, and flags (`unstable`: a boolean column).
            if shown == "-" || ["", "-", "1", "bool"].contains(&si) {
                continue;
            }
            let text = format!("1 {}", typeset_unit(shown));
            assert!(!text.contains('*'), "{text}");
            let v = crate::units::parse_value_as(&text, si)
                .unwrap_or_else(|e| panic!("{si}: {text:?} does not read back: {e}"));
            // In SI: a column may keep its own unit (`ug/m`), which is not SI itself.
            let one = crate::units::parse_value_as(&format!("1 {si}"), si).unwrap();
            assert!(
                (v * scale / one - 1.0).abs() < 1e-12,
                "{si}: {text:?} reads as {} {si}, the map scales by {scale}",
                v / one
            );
            seen += 1;
        }
        assert!(seen > 40, "{seen}");
        assert_eq!(typeset_unit("N*m*s/rad"), "N·m·s/rad");
    }

    /// Regression (the curving map's subtitle said "lead-in length = 20000 mm", and
    /// "curve radius R = 0 m" for tangent track): the track's lengths are written in
    /// metres, the vehicle's in millimetres, a radius of 0 as tangent track.
    #[test]
    fn regression_track_lengths_are_written_in_metres() {
        // A curve radius of 0 is tangent track, not a curve of no radius.
        assert_eq!(setting_shown(P::TrackRadius, 0.0), "tangent track");
        assert_eq!(
            setting_keyed(P::TrackRadius, 0.0),
            "track.radius = 0 m (tangent track)"
        );
        assert_eq!(setting_keyed(P::TrackRadius, 400.0), "track.radius = 400 m");
        assert_eq!(
            setting_shown(P::TrackRadius, 300.0),
            "curve radius R = 300 m"
        );
        assert_eq!(format_axis_value(P::TrackLeadIn, 20.0), "20 m");
        assert_eq!(format_axis_value(P::TrackRadius, 300.0), "300 m");
        assert_eq!(format_axis_value(P::FlangeClearance, 0.009), "9 mm");
        assert_eq!(format_axis_value(P::TrackGauge, 1.435), "1435 mm");
        let s = Sweep::parse(
            "name = \"r\"\n[set]\n\"track.curve_length\" = \"100 m\"\n[scenario]\n\
             kind = \"curving\"\nspeed = \"20 km/h\"\n[[axis]]\nkey = \"track.radius\"\nvalues = [\"150 m\", \"300 m\"]\n",
            Path::new("r.toml"),
        )
        .unwrap();
        let a = shown_axis(&s, 0);
        assert_eq!(
            (a.label.as_str(), &a.values[..]),
            ("curve radius R [m]", &[150.0, 300.0][..])
        );
    }

    /// Every text a figure takes from a table (each scenario's column labels, each
    /// shown unit) has its glyphs in the embedded font; the registry's labels and
    /// choices are checked beside the registry.
    #[test]
    fn every_figure_text_from_a_table_is_in_the_font() {
        for kind in crate::sweep::ScenarioKind::ALL {
            for c in kind.columns() {
                let t = c.label;
                assert!(crate::render::font::covers(t), "{}: `{t}`", kind.name());
                let u = typeset_unit(display_unit(c.unit).0);
                assert!(crate::render::font::covers(&u), "{}: `{u}`", c.name);
            }
        }
    }

    /// Every shipped sweep (`sweeps/*.toml`) draws its maps (its `[[map]]` tables or
    /// its scenario's defaults) from a `variants.csv` of its own columns, filled with
    /// a synthetic field and some empty, hatched variants: every scenario's default
    /// maps, a sampled sweep's points, panels and line plots.
    #[test]
    fn every_shipped_sweep_draws_its_maps() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&root)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        files.sort();
        let mut kinds = std::collections::HashSet::new();
        for f in &files {
            let text = std::fs::read_to_string(f).unwrap();
            let s = Sweep::parse(&text, f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            let kind = s.scenario.kind;
            kinds.insert(kind.name());
            let statuses = kind.statuses();
            let mut csv = csv_header(&s);
            for i in 0..s.len() {
                let status = statuses[(i as usize) % statuses.len()];
                let empty = i % 11 == 3;
                let mut row = vec![i.to_string()];
                row.extend(s.point(i).iter().map(|v| v.to_string()));
                for (j, c) in kind.columns().iter().enumerate() {
                    row.push(if j == 0 {
                        status.name().to_string()
                    } else if c.unit == "-" || empty {
                        String::new()
                    } else if c.unit == "bool" {
                        // A verdict field with both sides: a stability boundary to draw.
                        (((i as usize) * 7 + j * 13) % 17 < 8).to_string()
                    } else {
                        (((i as usize) * 7 + j * 13) % 17 + 1).to_string()
                    });
                }
                csv.push_str(&row.join(","));
                csv.push('\n');
            }
            let dir = tempdir::Dir::new();
            std::fs::write(dir.path().join("variants.csv"), csv).unwrap();
            let specs = maps_of(&s);
            let set = MapSet {
                dir: dir.path(),
                sweep: &s,
                specs: &specs,
                only: None,
                size: (360, 240),
                prov: &Provenance::default(),
                summary: &[],
            };
            let written =
                write_all(&set, &Painter::Cpu).unwrap_or_else(|e| panic!("{}: {e:#}", f.display()));
            let maps = map_files(dir.path());
            assert_eq!(maps.len(), specs.len(), "{}", f.display());
            assert_eq!(written.len(), specs.len() + 1);
            if s.maps.is_empty() && !s.axes.is_empty() && (s.is_grid() || s.axes.len() > 1) {
                assert_eq!(specs.len(), kind.maps().len(), "{}", f.display());
            }
            for m in &maps {
                let t = png_text(m).unwrap();
                assert!(
                    t.iter()
                        .any(|(k, v)| k == "railsweep.sweep" && *v == s.name),
                    "{}",
                    m.display()
                );
            }
        }
        let mut kinds: Vec<_> = kinds.into_iter().collect();
        kinds.sort();
        assert_eq!(
            kinds,
            [
                "critical_speed",
                "curving",
                "linear_stability",
                "self_centering",
                "stability_at_speed"
            ],
            "the shipped sweeps cover every scenario"
        );
    }
}
