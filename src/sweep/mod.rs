//! Sweep files: a TOML description of a design-space sweep.
//!
//! A sweep file names a preset, overrides some of its parameters (`[set]`), says what
//! to simulate (`[scenario]`) and which parameters to sweep (`[[axis]]`, one table per
//! axis). The variants are the full grid (the Cartesian product of the axes), numbered
//! row-major with the **last** axis fastest.
//!
//! ```toml
//! name = "dcw-conicity-vs-clutch"
//! preset = "wu-dcw-2014"            # optional, default "cho-kwak-2012"
//! [set]                             # any registry key; numbers are SI, strings may carry units
//! "clutch.stiffness" = "60 kN*m/rad"
//! [scenario]
//! kind = "stability_at_speed"
//! speed = "120 km/h"
//! duration = "20 s"                 # or steps = 40000 (not both); default: derived
//! disturbance = "5 mm"              # default 5 mm
//! threshold = "3 mm"                # default 3 mm (for t_cross)
//! growth_tolerance = "0.01 1/s"     # default 0.01 1/s (the verdict's neutral band)
//! [[axis]]
//! key = "wheel.conicity"
//! from = 0.05
//! to = 0.4
//! steps = 32
//! scale = "lin"                     # or "log"; or `values = [...]` instead of from/to/steps
//! ```
//!
//! A `[sampling]` table replaces the grid by `n` points drawn over the axes' ranges
//! ([`crate::sampling`]): `from`/`to` axes take no `steps`, `values` axes are drawn
//! from their list, and variant i is the i-th point.
//!
//! ```toml
//! [sampling]
//! kind = "sobol"                    # or "random"
//! n = 1024
//! seed = 1                          # default 0 (the plain Sobol sequence)
//! ```
//!
//! `critical_speed` finds V_B by bisection over fixed-speed runs (`search_from`,
//! `search_to`, `speed_tolerance`) or, with `method = "ramp"`, by seed 002's ramp:
//!
//! ```toml
//! [scenario]
//! kind = "critical_speed"
//! method = "ramp"
//! from_speed = "250 km/h"           # default 250 km/h: held for `hold`, then falling
//! to_speed = "18 km/h"              # default 18 km/h
//! ramp_rate = "5 km/h/s"            # default 5 km/h per s; a second run at half of it
//! hold = "2 s"                      # default 2 s
//! disturbance = "4.5 mm"            # default 4.5 mm, the leading wheelset only
//! threshold = "2 mm"                # default 2 mm: hunting has stopped below it
//! ```
//!
//! Every error ([`SweepError`]) names the file, the line and column, the key path
//! (`set."wheel.conicity"`, `axis[1].steps`, `scenario.speed`; axes count from 0) and a
//! concrete fix.
//!
//! The reader is split by part of the file: `ctx` holds the error context (positions,
//! the [`SweepError`] builder) and the readers of single values (registry parameters,
//! quantities with units, counts, strings, tables); `parse` holds [`Sweep::parse`], a
//! short sequence of named steps (`name`, `preset`, `[set]`, `[scenario]` and its
//! settings, then the checks across parts), run in the order in which errors are
//! reported; `axis` reads `[[axis]]` and `[sampling]`.
//!
//! The file is read by walking toml's span-carrying document ([`toml::de::DeTable`],
//! each key and value a [`toml::Spanned`]) by hand rather than through a serde-derived
//! structure, because the walk adds something in every table: an unknown key gets the
//! closest known one, or for a parameter name at the top level the advice to move it
//! under `[set]` (serde's `deny_unknown_fields` lists the fields and suggests none); a
//! missing key gets a fix with a value to write (serde says ``missing field `kind` ``);
//! values are numbers or strings with units (`"120 km/h"`), converted and range-checked
//! against the registry with that parameter's example; a key of another scenario kind
//! or method names the kinds it belongs to; and the checks run in a fixed order (the
//! keys of a table in file order), so a file with two mistakes always reports the same
//! one. A derived `[sampling]` (`kind`, `n`, `seed`), the plainest table, would still
//! lose its fixes and the closest-key suggestion. So no part of the file is derived
//! with serde: it is used only inside toml, whose `DeTable` and `Spanned` give every
//! key and value its position.

// `SweepError` (file, position, key, message, fix) is the prescribed error type of the
// public API; errors are cold, so its size does not matter.
#![allow(clippy::result_large_err)]

use crate::params::{self, ParamError, Params, P};
use std::ops::Range;
use std::path::{Path, PathBuf};

mod axis;
mod ctx;
mod map;
mod parse;

/// The largest number of variants one sweep file may describe.
pub const MAX_VARIANTS: u64 = 10_000_000;
/// The preset used when a sweep file names none.
pub const DEFAULT_PRESET: &str = "cho-kwak-2012";
/// Default initial lateral offset of every wheelset, in m.
pub const DEFAULT_DISTURBANCE: f64 = 0.005;
/// Default threshold on |y| for the crossing time `t_cross`, in m.
pub const DEFAULT_THRESHOLD: f64 = 0.003;
/// Longest sweep name (it names the result folder `results/NAME`).
pub const MAX_NAME_LEN: usize = 100;

/// The `[scenario]` keys of the time-domain scenarios only.
const TIME_KEYS: &[&str] = &[
    "duration",
    "steps",
    "disturbance",
    "threshold",
    "growth_tolerance",
];
/// The `[scenario]` keys of the speed searches (`linear_stability`, `critical_speed`).
const LINEAR_KEYS: &[&str] = &["search_from", "search_to", "scan_step"];
/// The `[scenario]` keys of `critical_speed` only.
const CRITICAL_SPEED_KEYS: &[&str] = &["speed_tolerance", "method"];
/// The `[scenario]` keys of `critical_speed` with `method = "ramp"` only.
const RAMP_KEYS: &[&str] = &["from_speed", "to_speed", "ramp_rate", "hold"];

/// Spacing of a `from`/`to`/`steps` axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    /// Evenly spaced: `from + (to - from) * i / (steps - 1)`.
    Lin,
    /// Geometrically spaced: `from * (to / from)^(i / (steps - 1))`; needs `from, to > 0`.
    Log,
}

impl Scale {
    /// Every scale, in the order the file format lists them.
    pub const ALL: &'static [Scale] = &[Scale::Lin, Scale::Log];

    /// The name used in sweep files (`lin`, `log`).
    pub fn name(self) -> &'static str {
        match self {
            Scale::Lin => "lin",
            Scale::Log => "log",
        }
    }

    /// Looks a scale up by its file name.
    pub fn from_name(name: &str) -> Option<Scale> {
        Scale::ALL.iter().copied().find(|s| s.name() == name)
    }
}

/// One swept parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The parameter.
    pub key: P,
    /// Its values in SI (booleans as 0/1, choices as the index), in grid order. For a
    /// `from`/`to` axis of a sampled sweep (`continuous`), the range `[from, to]`.
    pub values: Vec<f64>,
    /// The spacing for `from`/`to`/`steps` axes; `None` for explicit `values`.
    pub scale: Option<Scale>,
    /// A `from`/`to` axis of a sampled sweep: its points are drawn over the range
    /// `values[0] .. values[1]` with `scale`, not taken from a list.
    pub continuous: bool,
}

impl Axis {
    /// The position of `value` among the axis's values, equal within a relative 1e-9
    /// (a value typed in display units, e.g. `120 km/h`, is converted to SI and need not
    /// round-trip exactly). Used by a map's `at` (`[[map]]` and `render --at`).
    pub fn position(&self, value: f64) -> Option<usize> {
        self.values
            .iter()
            .position(|&w| (w - value).abs() <= 1e-9 * w.abs().max(value.abs()).max(1e-300))
    }
}

/// What a scenario simulates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioKind {
    /// A fixed speed, every wheelset displaced laterally at the start; the verdict is
    /// the growth of the oscillation ([`crate::verdict`]).
    StabilityAtSpeed,
    /// The linear model's eigenvalues (CPU, `f64`): its damping at the speed and its
    /// linear critical speed V_A ([`crate::scenario::linear_stability`]).
    LinearStability,
    /// The nonlinear critical speed V_B by bisection over speed with fixed-speed runs
    /// on the engine (or by a speed ramp, [`Method::Ramp`]), beside V_A ([`crate::scenario::critical_speed`]).
    CriticalSpeed,
    /// Return to the track centre after a lateral displacement at low speed on tangent
    /// track ([`crate::scenario::self_centering`]).
    SelfCentering,
    /// A run through a curve with transitions: steady-curve wear and the safety maxima
    /// ([`crate::scenario::curving`]).
    Curving,
}

impl ScenarioKind {
    /// Every scenario kind.
    pub const ALL: &'static [ScenarioKind] = &[
        ScenarioKind::StabilityAtSpeed,
        ScenarioKind::LinearStability,
        ScenarioKind::CriticalSpeed,
        ScenarioKind::SelfCentering,
        ScenarioKind::Curving,
    ];

    /// The name used in sweep files.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::StabilityAtSpeed => "stability_at_speed",
            ScenarioKind::LinearStability => "linear_stability",
            ScenarioKind::CriticalSpeed => "critical_speed",
            ScenarioKind::SelfCentering => "self_centering",
            ScenarioKind::Curving => "curving",
        }
    }

    /// Whether the kind integrates the equations of motion on the engine (a time
    /// run); otherwise it is computed on the CPU from the parameters alone (its
    /// [`crate::scenario::Compute`]).
    pub fn time_domain(self) -> bool {
        !matches!(self.spec().compute, crate::scenario::Compute::Parameters(_))
    }

    /// Whether each variant is one run on the engine (progress in variant-steps).
    pub fn one_run(self) -> bool {
        matches!(self.spec().compute, crate::scenario::Compute::OneRun(_))
    }

    /// Looks a kind up by its file name.
    pub fn from_name(name: &str) -> Option<ScenarioKind> {
        ScenarioKind::ALL.iter().copied().find(|k| k.name() == name)
    }

    /// Whether this kind needs `scenario.speed` (or a `speed` axis).
    fn required_speed(self) -> bool {
        match self {
            ScenarioKind::StabilityAtSpeed
            | ScenarioKind::LinearStability
            | ScenarioKind::Curving => true,
            ScenarioKind::CriticalSpeed | ScenarioKind::SelfCentering => false,
        }
    }

    /// The `[scenario]` keys of this kind besides `kind`.
    pub fn keys(self) -> Vec<&'static str> {
        let mut k: Vec<&'static str> = Vec::new();
        match self {
            ScenarioKind::StabilityAtSpeed => {
                k.push("speed");
                k.extend(TIME_KEYS);
            }
            ScenarioKind::LinearStability => {
                k.push("speed");
                k.extend(LINEAR_KEYS);
            }
            ScenarioKind::CriticalSpeed => {
                k.extend(TIME_KEYS);
                k.extend(LINEAR_KEYS);
                k.extend(CRITICAL_SPEED_KEYS);
                k.extend(RAMP_KEYS);
            }
            ScenarioKind::SelfCentering => {
                k.extend(["speed", "duration", "steps", "disturbance", "threshold"]);
            }
            ScenarioKind::Curving => {
                k.extend(["speed", "duration", "steps", "disturbance"]);
            }
        }
        k
    }
}

/// The speed range and scan of a linear critical-speed search (`linear_stability`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearSearch {
    /// Lowest speed searched [m/s] (`scenario.search_from`, default 1 m/s).
    pub from: f64,
    /// Highest speed searched [m/s] (`scenario.search_to`, default 150 m/s = 540 km/h,
    /// as `railsweep linear`).
    pub to: f64,
    /// Scan step [m/s] (`scenario.scan_step`, default 5 m/s): the growth rate is
    /// evaluated every step, and between steps where a parabola through three of them
    /// peaks above zero ([`crate::stability::critical_speed_scan`]); crossings are
    /// refined to 1 mm/s.
    pub step: f64,
}

impl Default for LinearSearch {
    fn default() -> Self {
        LinearSearch {
            from: 1.0,
            to: 150.0,
            step: 5.0,
        }
    }
}

/// How `critical_speed` finds V_B (`scenario.method`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Bisection over speed with fixed-speed runs (the default).
    Bisection,
    /// One run per variant with the speed falling from `from_speed` (seed 002's ramp
    /// method), and one at half the rate.
    Ramp,
}

impl Method {
    /// The name used in sweep files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Bisection => "bisection",
            Method::Ramp => "ramp",
        }
    }
}

/// The settings of `critical_speed`'s ramp method (`method = "ramp"`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RampSettings {
    /// Starting speed [m/s] (`scenario.from_speed`, default 250 km/h, seed 002).
    pub from_speed: f64,
    /// Lowest speed, where the ramp ends [m/s] (`scenario.to_speed`, default 18 km/h).
    pub to_speed: f64,
    /// Deceleration [m/s²] (`scenario.ramp_rate`, default 5 km/h per s); the second
    /// run of each variant falls at half of it.
    pub rate: f64,
    /// Time at `from_speed` before the speed falls [s] (`scenario.hold`, default 2 s):
    /// the hunting settles on its limit cycle, and a vehicle not hunting at
    /// `from_speed` is seen as such.
    pub hold: f64,
}

impl Default for RampSettings {
    fn default() -> Self {
        RampSettings {
            from_speed: 250.0 / 3.6,
            to_speed: 18.0 / 3.6,
            rate: 5.0 / 3.6,
            hold: 2.0,
        }
    }
}

impl RampSettings {
    /// Duration of the ramp at `rate` [s]: the hold, then the fall to `to_speed`.
    pub fn duration(&self, rate: f64) -> f64 {
        self.hold + (self.from_speed - self.to_speed) / rate
    }
}

/// The `[scenario]` table: what to simulate for every variant.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// The scenario kind.
    pub kind: ScenarioKind,
    /// Forward speed in m/s. When `speed` is an axis, this is the axis's first value
    /// (each variant takes its own speed from the axis).
    pub speed: f64,
    /// Number of solver steps, when given as `steps`.
    pub steps: Option<u32>,
    /// Simulated time in s, when given as `duration`.
    pub duration: Option<f64>,
    /// Initial lateral offset of every wheelset, in m.
    pub disturbance: f64,
    /// |y| above this (m) counts as a crossing for `t_cross`.
    pub threshold: f64,
    /// Growth rates within ± this (1/s) are neither growing nor decaying
    /// ([`crate::verdict::judge`]).
    pub growth_tolerance: f64,
    /// The speed range searched (`linear_stability`, `critical_speed`; defaults
    /// otherwise).
    pub search: LinearSearch,
    /// `critical_speed`: the bracket width at which the bisection stops [m/s]
    /// (`scenario.speed_tolerance`, default 0.5 km/h).
    pub speed_tolerance: f64,
    /// `critical_speed`: how V_B is found (`scenario.method`, default bisection).
    pub method: Method,
    /// `critical_speed` with `method = "ramp"`: the ramp (defaults otherwise).
    pub ramp: RampSettings,
}

impl Scenario {
    /// The number of solver steps the file asks for, for a time step `time_step` (s):
    /// `steps` if given, else `round(duration / time_step)` (at least 1); `None` when
    /// it gives neither (the run length is then derived, [`crate::verdict::min_duration`]).
    pub fn explicit_steps(&self, time_step: f64) -> Option<u32> {
        match (self.steps, self.duration) {
            (Some(n), _) => Some(n),
            (None, Some(d)) => Some(steps_for(d, time_step)),
            (None, None) => None,
        }
    }
}

/// `round(duration / time_step)`, at least 1.
pub fn steps_for(duration: f64, time_step: f64) -> u32 {
    let n = (duration / time_step).round();
    if n.is_nan() {
        1
    } else {
        n.clamp(1.0, u32::MAX as f64) as u32
    }
}

/// A loaded, validated sweep file.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The file it came from.
    pub path: PathBuf,
    /// The file's text, as read.
    pub text: String,
    /// The sweep's name (letters, digits, `-`, `_`).
    pub name: String,
    /// The preset it starts from.
    pub preset: String,
    /// The preset with `[set]` applied and, unless `speed` is an axis, the scenario speed.
    /// Its values of swept keys are overridden in every variant (and are not checked
    /// against the other parameters; the variants are).
    pub base: Params,
    /// The `[set]` entries as written, in file order: (key, value text). Each pair
    /// re-applies with [`Params::set_text`]; strings are given without quotes.
    pub set: Vec<(String, String)>,
    /// What to simulate.
    pub scenario: Scenario,
    /// The swept parameters, in file order (the last one varies fastest).
    pub axes: Vec<Axis>,
    /// `[sampling]`: the variants are `n` points drawn over the axes instead of their
    /// grid (`None`: the grid).
    pub sampling: Option<crate::sampling::Sampling>,
    /// `[[map]]`: the maps to draw, in file order (empty: the scenario's default maps,
    /// [`crate::map::maps_of`]).
    pub maps: Vec<crate::map::MapSpec>,
}

/// A problem in a sweep file, with where it is and how to fix it.
///
/// Displays as ``sweeps/x.toml:12:5: `axis[2].to`: <message>; fix: <fix>``, leaving out
/// the parts that are not known.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.render())]
pub struct SweepError {
    /// The sweep file.
    pub file: PathBuf,
    /// 1-based line, where known.
    pub line: Option<usize>,
    /// 1-based column (in characters), where known.
    pub column: Option<usize>,
    /// Key path, e.g. `set."wheel.conicity"`, `axis[1].steps`, `scenario.speed`.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
    /// What to write instead.
    pub fix: Option<String>,
}

impl SweepError {
    fn render(&self) -> String {
        let mut s = self.file.display().to_string();
        if let Some(l) = self.line {
            s.push_str(&format!(":{l}"));
            if let Some(c) = self.column {
                s.push_str(&format!(":{c}"));
            }
        }
        s.push_str(": ");
        if let Some(k) = &self.key {
            s.push_str(&format!("`{k}`: "));
        }
        s.push_str(&self.message);
        if let Some(f) = &self.fix {
            s.push_str("; fix: ");
            s.push_str(f);
        }
        s
    }
}

/// Sets `p` without re-checking its range (values were checked at load).
fn put(params: &mut Params, p: P, v: f64) {
    params
        .set(p, v)
        .unwrap_or_else(|e| panic!("sweep axis value out of range: {e}"));
}

impl Sweep {
    /// Reads and validates a sweep file.
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        let bytes = std::fs::read(path).map_err(|e| SweepError {
            file: path.to_path_buf(),
            line: None,
            column: None,
            key: None,
            message: format!("cannot read the sweep file: {e}"),
            fix: Some(
                "check the path (sweep files live in sweeps/, e.g. sweeps/quickstart.toml)".into(),
            ),
        })?;
        let text = match std::str::from_utf8(&bytes) {
            Ok(t) => t,
            Err(e) => {
                let at = e.valid_up_to();
                let good = std::str::from_utf8(&bytes[..at]).unwrap_or("");
                let line = good.matches('\n').count() + 1;
                let column = good[good.rfind('\n').map_or(0, |i| i + 1)..]
                    .chars()
                    .count()
                    + 1;
                return Err(SweepError {
                    file: path.to_path_buf(),
                    line: Some(line),
                    column: Some(column),
                    key: None,
                    message: format!(
                        "the file is not UTF-8 text: byte {at} (0x{:02x}) does not start a valid UTF-8 character",
                        bytes[at]
                    ),
                    fix: Some(
                        "save the sweep file as UTF-8 (TOML requires it); units can be written in ASCII, e.g. \"kN*m/rad\"".into(),
                    ),
                });
            }
        };
        Sweep::parse(text, path)
    }

    /// The first variant whose parameters fail [`Params::validate`], with its coordinates.
    /// Scans the grid in parallel blocks; the result is the lowest failing index.
    fn first_inconsistent(&self) -> Option<(u64, Vec<usize>, ParamError)> {
        use rayon::prelude::*;
        if self.axes.is_empty() {
            return None;
        }
        const BLOCK: usize = 1 << 16;
        let blocks: Vec<Range<u64>> = self.batches(BLOCK).collect();
        blocks
            .into_par_iter()
            .find_map_first(|r| self.first_inconsistent_in(r))
    }

    /// [`Sweep::first_inconsistent`] within `range`, stepping the coordinates like an
    /// odometer (last axis fastest) and changing only the parameters that move.
    fn first_inconsistent_in(&self, range: Range<u64>) -> Option<(u64, Vec<usize>, ParamError)> {
        if self.sampling.is_some() {
            return range
                .into_iter()
                .find_map(|i| self.variant(i).validate().err().map(|e| (i, Vec::new(), e)));
        }
        let mut coords = self.coords(range.start);
        let mut p = self.variant(range.start);
        for index in range.clone() {
            if index > range.start {
                let mut k = self.axes.len() - 1;
                loop {
                    coords[k] += 1;
                    if coords[k] < self.axes[k].values.len() {
                        put(&mut p, self.axes[k].key, self.axes[k].values[coords[k]]);
                        break;
                    }
                    coords[k] = 0;
                    put(&mut p, self.axes[k].key, self.axes[k].values[0]);
                    if k == 0 {
                        break;
                    }
                    k -= 1;
                }
            }
            if let Err(e) = p.validate() {
                return Some((index, coords, e));
            }
        }
        None
    }

    /// Variant `index` by its axis values, e.g. `wheel.conicity = 0.02, primary.kx = 100 kN/m`
    /// (`the only variant` without axes).
    pub fn describe(&self, index: u64) -> String {
        if self.axes.is_empty() {
            return "the only variant".into();
        }
        self.axes
            .iter()
            .zip(self.point(index))
            .map(|(a, v)| format!("{} = {}", a.key.key(), params::format_value(a.key, v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The number of variants: the product of the axis lengths (1 with no axes), or
    /// `sampling.n`.
    pub fn len(&self) -> u64 {
        match &self.sampling {
            Some(s) => s.n,
            None => self.axes.iter().map(|a| a.values.len() as u64).product(),
        }
    }

    /// Whether the variants are the grid of the axes (not a sampled design).
    pub fn is_grid(&self) -> bool {
        self.sampling.is_none()
    }

    /// The value of axis `k` in variant `index` (SI; booleans 0/1, choices as index):
    /// on a grid the axis value at the variant's coordinate; in a sampled sweep the
    /// point's unit coordinate `u` in dimension `k` mapped onto the axis
    /// ([`crate::sampling`]): `from + (to − from) u`, `from (to/from)^u`, or the
    /// `⌊u m⌋`-th of `m` listed values.
    pub fn value(&self, index: u64, k: usize) -> f64 {
        let a = &self.axes[k];
        let Some(s) = &self.sampling else {
            return a.values[self.coords(index)[k]];
        };
        let u = s.unit(index, k);
        if !a.continuous {
            let m = a.values.len();
            return a.values[((u * m as f64) as usize).min(m - 1)];
        }
        let (from, to) = (a.values[0], a.values[1]);
        match a.scale {
            Some(Scale::Log) => from * (to / from).powf(u),
            _ => from + (to - from) * u,
        }
    }

    /// Every axis's value in variant `index` ([`Sweep::value`]), in axis order.
    pub fn point(&self, index: u64) -> Vec<f64> {
        if self.is_grid() {
            return self
                .axes
                .iter()
                .zip(self.coords(index))
                .map(|(a, c)| a.values[c])
                .collect();
        }
        (0..self.axes.len()).map(|k| self.value(index, k)).collect()
    }

    /// Whether the sweep has no variants (never, for a loaded sweep).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The axis coordinates of variant `index` on the grid: row-major, the last axis
    /// fastest. A sampled sweep has no grid: use [`Sweep::point`].
    pub fn coords(&self, index: u64) -> Vec<usize> {
        debug_assert!(self.is_grid(), "a sampled sweep has no grid coordinates");
        let mut rest = index;
        let mut c = vec![0usize; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            let n = a.values.len() as u64;
            c[k] = (rest % n) as usize;
            rest /= n;
        }
        c
    }

    /// The parameters of variant `index`: the base with each axis's value at the
    /// variant's coordinates (the speed is the scenario's unless `speed` is an axis).
    ///
    /// # Panics
    /// If `index >= len()`, or if axis values were changed after loading to values out
    /// of range.
    pub fn variant(&self, index: u64) -> Params {
        assert!(
            index < self.len(),
            "variant {index} out of range (the sweep has {})",
            self.len()
        );
        let mut p = self.base.clone();
        for (a, v) in self.axes.iter().zip(self.point(index)) {
            put(&mut p, a.key, v);
        }
        p
    }

    /// Contiguous index ranges of at most `batch` variants (0 is taken as 1) that cover
    /// `0..len()` exactly, in order.
    pub fn batches(&self, batch: usize) -> impl Iterator<Item = Range<u64>> + '_ {
        let len = self.len();
        let b = batch.max(1) as u64;
        (0..len.div_ceil(b)).map(move |i| i * b..((i + 1) * b).min(len))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;

    const ISSUE: &str = "sweeps/dcw-conicity-vs-clutch.toml";

    fn parse(text: &str) -> Result<Sweep, SweepError> {
        Sweep::parse(text, Path::new("sweeps/t.toml"))
    }

    fn err(text: &str) -> SweepError {
        match parse(text) {
            Ok(_) => panic!("expected an error for:\n{text}"),
            Err(e) => e,
        }
    }

    const HEAD: &str =
        "name = \"t\"\n[scenario]\nkind = \"stability_at_speed\"\nspeed = \"120 km/h\"\n";

    fn repo(path: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
    }

    #[test]
    fn every_example_loads_and_builds() {
        let mut n = 0;
        for entry in std::fs::read_dir(repo("sweeps")).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let s = Sweep::load(&path).unwrap_or_else(|e| panic!("{e}"));
                assert!(!s.is_empty());
                for i in (0..s.len()).step_by((s.len() / 500).max(1) as usize) {
                    crate::physics::Vehicle::<f64>::from_params(&s.variant(i))
                        .unwrap_or_else(|e| panic!("{}: variant {i}: {e}", path.display()));
                }
                n += 1;
            }
        }
        assert!(n >= 4, "only {n} example sweeps");
        let q = Sweep::load(&repo("sweeps/quickstart.toml")).unwrap();
        assert_eq!(q.len(), 256);
        assert!((q.base.get(P::Speed) - 120.0 / 3.6).abs() < 1e-12);
        assert_eq!(
            q.scenario.explicit_steps(q.base.get(P::TimeStep)),
            None,
            "derived"
        );
        let b = Sweep::load(&repo("sweeps/bench-linear-bogie.toml")).unwrap();
        assert_eq!(b.len(), 4096);
        assert_eq!(b.scenario.explicit_steps(1.0), Some(2000));
        assert_eq!(b.base.get(P::Speed), 30.0);
        assert_eq!(b.base.get(P::TimeStep), 5e-4);
        assert!(!b.base.flag(P::GravitationalStiffness));
        assert_eq!(b.base.get(P::PrimaryCy), 0.0);
        let c = Sweep::load(&repo("sweeps/consistency.toml")).unwrap();
        assert_eq!(c.len(), 360);
        assert_eq!(c.base.get(P::ClutchStickTorque), 300.0);
        assert_eq!(c.axes[3].values, vec![1.0, 0.0]);
        assert_eq!(c.axes[0].values, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        assert_eq!(c.axes[0].scale, None);
    }

    #[test]
    fn issue_example_grid() {
        let s = Sweep::load(&repo(ISSUE)).unwrap();
        assert_eq!(s.name, "dcw-conicity-vs-clutch");
        assert_eq!(s.preset, "wu-dcw-2014");
        assert_eq!(s.len(), 32 * 32 * 8);
        assert_eq!(
            s.set,
            vec![
                ("wheelset.kind".to_string(), "dcw".to_string()),
                ("clutch.stiffness".to_string(), "60 kN*m/rad".to_string()),
                ("track.radius".to_string(), "0".to_string()),
                ("clutch.slip_torque".to_string(), "0".to_string()),
            ]
        );
        let sc = &s.scenario;
        assert_eq!(sc.kind, ScenarioKind::StabilityAtSpeed);
        assert!((sc.speed - 120.0 / 3.6).abs() < 1e-12);
        assert_eq!(sc.duration, None, "the run length is derived");
        assert_eq!(sc.steps, None);
        assert_eq!(sc.explicit_steps(1e-4), None);
        assert_eq!(
            sc.growth_tolerance,
            crate::verdict::DEFAULT_GROWTH_TOLERANCE
        );
        assert!((sc.disturbance - 0.005).abs() < 1e-15);
        assert!((sc.threshold - 0.003).abs() < 1e-15);
        let [a, b, c] = &s.axes[..] else {
            panic!("three axes")
        };
        assert_eq!(a.key, P::Conicity);
        assert_eq!(a.scale, Some(Scale::Lin));
        assert_eq!((a.values[0], a.values[31]), (0.05, 0.4));
        assert!((a.values[1] - (0.05 + 0.35 / 31.0)).abs() < 1e-15);
        assert_eq!(b.key, P::ClutchStickTorque);
        assert_eq!((b.values[0], b.values[31]), (0.0, 2000.0));
        assert_eq!(c.key, P::ClutchDamping);
        assert_eq!(c.scale, Some(Scale::Log));
        assert_eq!((c.values[0], c.values[7]), (1000.0, 200_000.0));
        let ratio = c.values[1] / c.values[0];
        assert!((ratio - 200f64.powf(1.0 / 7.0)).abs() < 1e-12);
        for w in c.values.windows(2) {
            assert!((w[1] / w[0] - ratio).abs() < 1e-12, "geometric spacing");
        }
        // the base carries the preset, [set] and the scenario speed
        assert_eq!(s.base.choice(P::WheelsetKind), 2);
        assert_eq!(s.base.get(P::ClutchStiffness), 60_000.0);
        assert!((s.base.get(P::Speed) - 120.0 / 3.6).abs() < 1e-12);
        assert_eq!(s.base.get(P::TimeStep), 1e-4);
    }

    #[test]
    fn coords_and_variants_round_trip() {
        let s = Sweep::load(&repo(ISSUE)).unwrap();
        assert_eq!(s.coords(0), vec![0, 0, 0]);
        assert_eq!(s.coords(1), vec![0, 0, 1]);
        assert_eq!(s.coords(8), vec![0, 1, 0]);
        assert_eq!(s.coords(8 * 32), vec![1, 0, 0]);
        assert_eq!(s.coords(s.len() - 1), vec![31, 31, 7]);
        for i in (0..s.len()).step_by(37) {
            let c = s.coords(i);
            let back = (c[0] as u64 * 32 + c[1] as u64) * 8 + c[2] as u64;
            assert_eq!(back, i);
            let v = s.variant(i);
            for (a, &k) in s.axes.iter().zip(&c) {
                assert_eq!(v.get(a.key), a.values[k]);
            }
            assert_eq!(v.get(P::Speed), s.base.get(P::Speed));
            assert_eq!(v.get(P::FrameMass), s.base.get(P::FrameMass));
        }
        // no axes: one variant, the base
        let one = parse(HEAD).unwrap();
        assert_eq!(one.len(), 1);
        assert_eq!(one.coords(0), Vec::<usize>::new());
        assert_eq!(one.variant(0), one.base);
        // a speed axis replaces the scenario speed
        let sp = parse(
            "name = \"t\"\n[scenario]\nkind = \"stability_at_speed\"\n[[axis]]\nkey = \"speed\"\nvalues = [\"10 m/s\", \"72 km/h\"]\n",
        )
        .unwrap();
        assert_eq!(sp.scenario.speed, 10.0);
        assert!((sp.variant(1).get(P::Speed) - 20.0).abs() < 1e-12);
    }

    #[test]
    fn batches_cover_exactly() {
        let s = Sweep::load(&repo(ISSUE)).unwrap();
        for batch in [0, 1, 7, 1000, 8192, 10_000] {
            let mut next = 0;
            for r in s.batches(batch) {
                assert_eq!(r.start, next);
                assert!(r.end > r.start && r.end - r.start <= batch.max(1) as u64);
                next = r.end;
            }
            assert_eq!(next, s.len(), "batch {batch}");
        }
        assert_eq!(s.batches(1000).count(), 9);
    }

    #[test]
    fn unknown_parameter_key_names_line_and_suggestion() {
        let text = format!("{HEAD}[set]\n\"wheelset.kind\" = \"irw\"\n\"wheel.conicty\" = 0.2\n");
        let e = err(&text);
        assert_eq!((e.line, e.column), (Some(7), Some(1)), "{e}");
        assert_eq!(e.key.as_deref(), Some("set.\"wheel.conicty\""));
        let msg = e.to_string();
        assert!(
            msg.starts_with("sweeps/t.toml:7:1: `set.\"wheel.conicty\"`: unknown parameter key"),
            "{msg}"
        );
        assert!(msg.contains("wheel.conicity"), "{msg}");
        // also as an axis key, and as an unquoted dotted key
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"primary.kxx\"\nvalues = [1]\n"
        ));
        assert_eq!((e.line, e.column), (Some(6), Some(7)), "{e}");
        assert!(e.to_string().contains("primary.kx"), "{e}");
        let e = err(&format!("{HEAD}[set]\nwheel.conicty = 0.2\n"));
        assert_eq!(e.line, Some(6), "{e}");
        assert!(e.to_string().contains("wheel.conicity"), "{e}");
    }

    #[test]
    fn unknown_structural_keys_suggest() {
        let e = err(&format!("{HEAD}durations = \"1 s\"\n"));
        assert_eq!(e.key.as_deref(), Some("scenario.durations"));
        assert_eq!(e.line, Some(5));
        assert!(e.fix.as_deref().unwrap().contains("`duration`"), "{e}");
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"wheel.conicity\"\nfrom = 0\nto = 1\nstep = 3\n"
        ));
        assert_eq!(e.key.as_deref(), Some("axis[0].step"));
        assert!(e.to_string().contains("`steps`"), "{e}");
        let e = err(&format!("presets = \"x\"\n{HEAD}"));
        assert!(e.to_string().contains("`preset`"), "{e}");
        let e = err(&format!("{HEAD}[axes]\n"));
        assert!(e.to_string().contains("`axis`"), "{e}");
        let e = err(&format!("[wheel]\nconicity = 2\n{HEAD}"));
        assert!(e.to_string().contains("[set]"), "{e}");
        let e = err(&HEAD
            .replace("wu", "")
            .replace("name = \"t\"\n", "preset = \"wu-dcw\"\nname = \"t\"\n"));
        assert!(e.to_string().contains("wu-dcw-2014"), "{e}");
        let e = err(&HEAD.replace("\"t\"", "\"my sweep\""));
        assert!(e.to_string().contains("my-sweep"), "{e}");
        let e = err(&HEAD.replace("name = \"t\"\n", ""));
        assert_eq!(e.key.as_deref(), Some("name"));
    }

    #[test]
    fn bad_unit_and_wrong_types() {
        let e = err(&format!("{HEAD}[set]\n\"primary.kx\" = \"5 kN\"\n"));
        assert_eq!((e.line, e.column), (Some(6), Some(16)), "{e}");
        assert!(e.to_string().contains("primary.kx"), "{e}");
        assert!(e.to_string().contains("N/m"), "{e}");
        let e = err(&format!("{HEAD}[set]\n\"primary.kx\" = \"5 kN/furlong\"\n"));
        assert!(e.to_string().contains("furlong"), "{e}");
        let e = err(&format!("{HEAD}[set]\n\"primary.kx\" = true\n"));
        assert!(e.to_string().contains("not a boolean"), "{e}");
        let e = err(&format!("{HEAD}[set]\n\"wheelset.kind\" = 1\n"));
        assert!(e.to_string().contains("\"solid\""), "{e}");
        let e = err(&format!("{HEAD}[set]\n\"flange.enabled\" = \"perhaps\"\n"));
        assert!(e.to_string().contains("true or false"), "{e}");
        // booleans as TOML booleans and as text
        let s = parse(&format!(
            "{HEAD}[set]\n\"flange.enabled\" = true\n\"wheelset.gyroscopic\" = \"off\"\n"
        ))
        .unwrap();
        assert!(s.base.flag(P::FlangeEnabled));
        assert!(!s.base.flag(P::Gyroscopic));
        assert_eq!(s.set[0], ("flange.enabled".into(), "true".into()));
        let mut again = presets::params(DEFAULT_PRESET).unwrap();
        for (k, v) in &s.set {
            again.set_text(k, v).unwrap();
        }
        again.set(P::Speed, s.scenario.speed).unwrap();
        assert_eq!(again, s.base);
    }

    #[test]
    fn out_of_range_values() {
        let e = err(&format!("{HEAD}[set]\n\"wheel.conicity\" = 1.5\n"));
        assert_eq!((e.line, e.column), (Some(6), Some(20)), "{e}");
        assert!(e.to_string().contains("outside the physical range"), "{e}");
        assert!(e.fix.as_deref().unwrap().contains("[0, 1]"), "{e}");
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"wheel.conicity\"\nfrom = 0\nto = \"2\"\nsteps = 4\n"
        ));
        assert_eq!(e.key.as_deref(), Some("axis[0].to"));
        assert_eq!(e.line, Some(8));
        let e = err(&HEAD.replace("\"120 km/h\"", "\"-3 m/s\""));
        assert_eq!(e.key.as_deref(), Some("scenario.speed"));
        assert_eq!(e.line, Some(4));
        let e = err(&format!("{HEAD}disturbance = \"20 cm\"\n"));
        assert_eq!(e.key.as_deref(), Some("scenario.disturbance"));
    }

    #[test]
    fn log_axis_needs_positive_ends() {
        let e = err(&format!("{HEAD}[[axis]]\nkey = \"primary.kx\"\nfrom = 0\nto = 1e8\nsteps = 8\nscale = \"log\"\n"));
        assert_eq!(e.key.as_deref(), Some("axis[0].from"));
        assert_eq!((e.line, e.column), (Some(7), Some(8)), "{e}");
        assert!(e.message.contains("> 0"), "{e}");
        assert!(e.fix.as_deref().unwrap().contains("100000"), "{e}");
        let e = err(&format!("{HEAD}[[axis]]\nkey = \"primary.kx\"\nfrom = 1\nto = 1e8\nsteps = 8\nscale = \"logarithmic\"\n"));
        assert_eq!(e.key.as_deref(), Some("axis[0].scale"));
    }

    #[test]
    fn axis_shape_rules() {
        let s = parse(&format!(
            "{HEAD}[[axis]]\nkey = \"primary.kx\"\nfrom = 5\nto = 9\nsteps = 1\n"
        ))
        .unwrap();
        assert_eq!(s.axes[0].values, vec![5.0]);
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"primary.kx\"\nfrom = 5\nsteps = 3\n"
        ));
        assert!(e.message.contains("`to`"), "{e}");
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"primary.kx\"\nfrom = 5\nto = 6\nsteps = 0\n"
        ));
        assert_eq!(e.key.as_deref(), Some("axis[0].steps"));
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"primary.kx\"\nvalues = [1, 2]\nsteps = 3\n"
        ));
        assert!(e.message.contains("not both"), "{e}");
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"wheelset.kind\"\nfrom = 0\nto = 2\nsteps = 3\n"
        ));
        assert!(e.fix.as_deref().unwrap().contains("\"irw\""), "{e}");
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"wheelset.kind\"\nvalues = [\"solid\", \"iwr\"]\n"
        ));
        assert_eq!(e.key.as_deref(), Some("axis[0].values[1]"));
        assert!(e.to_string().contains("irw"), "{e}");
    }

    #[test]
    fn missing_speed_and_unknown_kind() {
        let e =
            err("name = \"t\"\n[scenario]\nkind = \"stability_at_speed\"\nduration = \"2 s\"\n");
        assert_eq!(e.key.as_deref(), Some("scenario.speed"));
        assert_eq!(e.line, Some(2), "{e}");
        assert!(e.fix.as_deref().unwrap().contains("speed = "), "{e}");
        let e = err(&HEAD.replace("stability_at_speed", "ride_comfort"));
        assert_eq!(e.key.as_deref(), Some("scenario.kind"));
        assert_eq!((e.line, e.column), (Some(3), Some(8)), "{e}");
        assert!(e.message.contains("\"stability_at_speed\""), "{e}");
        let e = err(&HEAD.replace("stability_at_speed", "stability_at_sped"));
        assert!(e.fix.as_deref().unwrap().contains("did you mean"), "{e}");
        let e = err(&format!("{HEAD}duration = \"1 s\"\nsteps = 100\n"));
        assert_eq!(e.key.as_deref(), Some("scenario.steps"));
        let e = err("name = \"t\"\n");
        assert_eq!(e.key.as_deref(), Some("scenario"));
        let e = err(&format!("{HEAD}[set]\nspeed = 3\n"));
        assert!(e.fix.as_deref().unwrap().contains("[scenario]"), "{e}");
    }

    #[test]
    fn duplicate_and_ambiguous_axes() {
        let text = format!("{HEAD}[[axis]]\nkey = \"primary.kx\"\nvalues = [1, 2]\n[[axis]]\nkey = \"primary.kx\"\nvalues = [3]\n");
        let e = err(&text);
        assert_eq!(e.key.as_deref(), Some("axis[1].key"));
        assert_eq!((e.line, e.column), (Some(9), Some(7)), "{e}");
        assert!(e.message.contains("axis[0] on line 6"), "{e}");
        let e = err(&format!(
            "{HEAD}[set]\n\"primary.kx\" = 1\n[[axis]]\nkey = \"primary.kx\"\nvalues = [3]\n"
        ));
        assert!(e.message.contains("[set] (line 6)"), "{e}");
        let e = err(&format!("{HEAD}[[axis]]\nkey = \"speed\"\nvalues = [3]\n"));
        assert_eq!(e.key.as_deref(), Some("scenario.speed"));
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"primary.kx\"\nvalues = [1, 2, 1]\n"
        ));
        assert_eq!(e.key.as_deref(), Some("axis[0].values[2]"));
        // 300,000 values with the duplicate last: found (in linear time: a hash set)
        let mut list: Vec<String> = (0..300_000)
            .map(|i| format!("{}", 1e5 + i as f64))
            .collect();
        list.push("100003".into());
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"primary.kx\"\nvalues = [{}]\n",
            list.join(", ")
        ));
        assert_eq!(e.key.as_deref(), Some("axis[0].values[300000]"), "{e}");
        assert!(e.message.contains("also values[3]"), "{e}");
        // 0 and -0 are the same value
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"track.radius\"\nvalues = [0, -0.0]\n"
        ));
        assert_eq!(e.key.as_deref(), Some("axis[0].values[1]"), "{e}");
    }

    #[test]
    fn long_name_is_refused() {
        let long = "n".repeat(MAX_NAME_LEN + 1);
        let e = err(&HEAD.replace("name = \"t\"", &format!("name = \"{long}\"")));
        assert_eq!(e.key.as_deref(), Some("name"), "{e}");
        assert!(e.message.contains("more than 100"), "{e}");
        assert!(
            parse(&HEAD.replace("name = \"t\"", &format!("name = \"{}\"", &long[1..]))).is_ok()
        );
    }

    #[test]
    fn too_many_variants() {
        let mut text = HEAD.to_string();
        for key in ["primary.kx", "primary.ky", "primary.cx", "primary.cy"] {
            text.push_str(&format!(
                "[[axis]]\nkey = \"{key}\"\nfrom = 1\nto = 2\nsteps = 100\n"
            ));
        }
        let e = err(&text);
        assert_eq!(e.key.as_deref(), Some("axis"));
        assert!(e.message.contains("100000000"), "{e}");
        assert!(e.message.contains("10000000"), "{e}");
        assert!(e.fix.as_deref().unwrap().contains("split"), "{e}");
        let e = err(&format!(
            "{HEAD}[[axis]]\nkey = \"primary.kx\"\nfrom = 1\nto = 2\nsteps = 20000000\n"
        ));
        assert_eq!(e.key.as_deref(), Some("axis[0].steps"));
    }

    #[test]
    fn toml_syntax_error_has_line() {
        let e = err(&format!("{HEAD}threshold = 3 mm\n"));
        assert_eq!(e.line, Some(5), "{e}");
        assert_eq!(e.column, Some(13), "{e}");
        assert!(e.message.contains("TOML"), "{e}");
        let e = err("name = \"t\"\n[scenario\n");
        assert_eq!(e.line, Some(2), "{e}");
    }

    #[test]
    fn inconsistent_grid_point_names_coordinates() {
        let text = format!(
            "{HEAD}[set]\n\"clutch.stick_torque\" = \"300 N*m\"\n[[axis]]\nkey = \"wheel.conicity\"\nvalues = [0.1, 0.2]\n[[axis]]\nkey = \"clutch.slip_torque\"\nfrom = 0\nto = \"400 N*m\"\nsteps = 5\n"
        );
        let e = err(&text);
        assert_eq!(e.key.as_deref(), Some("axis[1]"));
        assert_eq!(e.line, Some(10), "{e}");
        assert!(e.message.contains("variant 4 at coordinates [0, 4]"), "{e}");
        assert!(e.message.contains("clutch.slip_torque = 400 N*m"), "{e}");
        assert!(e.message.contains("wheel.conicity = 0.1"), "{e}");
        // the base is checked first, pointing at the [set] entry
        let e = err(&format!(
            "{HEAD}[set]\n\"clutch.slip_torque\" = \"900 N*m\"\n"
        ));
        assert_eq!(e.key.as_deref(), Some("set.\"clutch.slip_torque\""));
        assert_eq!(e.line, Some(6), "{e}");
    }

    #[test]
    fn issue_text_verbatim_is_inconsistent_at_zero_stick_torque() {
        // The issue's example without the `clutch.slip_torque` line: the preset's slip
        // torque (400 N*m) exceeds the stick torque at the start of its axis.
        let text = std::fs::read_to_string(repo(ISSUE)).unwrap();
        let verbatim: String = text
            .lines()
            .filter(|l| !l.starts_with("\"clutch.slip_torque\""))
            .map(|l| format!("{l}\n"))
            .collect();
        let e = err(&verbatim);
        assert_eq!(e.key.as_deref(), Some("axis[1]"), "{e}");
        assert_eq!(e.line, Some(19), "{e}");
        assert!(
            e.message.contains("variant 0 at coordinates [0, 0, 0]"),
            "{e}"
        );
        // an axis key whose base value is inconsistent is fine when every grid point is
        let s = parse(&format!(
            "{HEAD}[set]\n\"clutch.stick_torque\" = \"300 N*m\"\n[[axis]]\nkey = \"clutch.slip_torque\"\nvalues = [100, 200]\n"
        ))
        .unwrap();
        assert_eq!(s.len(), 2);
    }

    #[test]
    fn display_format() {
        let e = SweepError {
            file: "sweeps/x.toml".into(),
            line: Some(12),
            column: Some(5),
            key: Some("axis[2].to".into()),
            message: "bad".into(),
            fix: Some("good".into()),
        };
        assert_eq!(
            e.to_string(),
            "sweeps/x.toml:12:5: `axis[2].to`: bad; fix: good"
        );
        let e = SweepError {
            line: None,
            column: None,
            key: None,
            fix: None,
            ..e
        };
        assert_eq!(e.to_string(), "sweeps/x.toml: bad");
        let e = Sweep::load(Path::new("sweeps/nope.toml")).unwrap_err();
        assert!(e.message.contains("cannot read"), "{e}");
    }
}
