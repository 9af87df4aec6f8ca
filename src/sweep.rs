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

// `SweepError` (file, position, key, message, fix) is the prescribed error type of the
// public API; errors are cold, so its size does not matter.
#![allow(clippy::result_large_err)]

use crate::params::{self, Kind, ParamError, Params, P};
use crate::{presets, units};
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::de::{DeString, DeTable, DeValue};
use toml::Spanned;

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

const TOP_KEYS: &[&str] = &["name", "preset", "set", "scenario", "sampling", "axis"];
const SAMPLING_KEYS: &[&str] = &["kind", "n", "seed"];
const SCENARIO_KEYS: &[&str] = &[
    "kind",
    "speed",
    "duration",
    "steps",
    "disturbance",
    "threshold",
    "growth_tolerance",
    "search_from",
    "search_to",
    "scan_step",
    "speed_tolerance",
    "method",
    "from_speed",
    "to_speed",
    "ramp_rate",
    "hold",
];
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
/// The keys `critical_speed`'s ramp method does not take (its range is
/// `from_speed` .. `to_speed`).
const BISECTION_ONLY_KEYS: &[&str] = &["search_from", "search_to", "speed_tolerance"];
/// The keys `critical_speed`'s ramp method refuses: the bisection's, and the run
/// length (the ramp's is its hold and its fall).
const RAMP_FOREIGN_KEYS: &[&str] = &[
    "search_from",
    "search_to",
    "speed_tolerance",
    "duration",
    "steps",
];
const AXIS_KEYS: &[&str] = &["key", "from", "to", "steps", "scale", "values"];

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
    /// run); otherwise it is computed on the CPU from the parameters alone.
    pub fn time_domain(self) -> bool {
        match self {
            ScenarioKind::StabilityAtSpeed
            | ScenarioKind::CriticalSpeed
            | ScenarioKind::SelfCentering
            | ScenarioKind::Curving => true,
            ScenarioKind::LinearStability => false,
        }
    }

    /// Whether the kind's runs are judged by the stability verdict's windows
    /// (`stability_at_speed`, `critical_speed`): their length is derived from, or
    /// checked against, the variants' slowest motion.
    pub fn judged_by_windows(self) -> bool {
        matches!(
            self,
            ScenarioKind::StabilityAtSpeed | ScenarioKind::CriticalSpeed
        )
    }

    /// Whether each variant is one run on the engine (progress in variant-steps).
    pub fn one_run(self) -> bool {
        matches!(
            self,
            ScenarioKind::StabilityAtSpeed | ScenarioKind::SelfCentering | ScenarioKind::Curving
        )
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

type Val<'i> = Spanned<DeValue<'i>>;
type Key<'i> = Spanned<DeString<'i>>;

/// Source text and file name, for locating errors.
struct Ctx<'a> {
    text: &'a str,
    path: &'a Path,
}

impl Ctx<'_> {
    /// 1-based line and column (characters) of byte offset `at`.
    fn line_col(&self, at: usize) -> (usize, usize) {
        let at = at.min(self.text.len());
        let before = &self.text[..at];
        let line = before.matches('\n').count() + 1;
        let start = before.rfind('\n').map_or(0, |i| i + 1);
        (line, before[start..].chars().count() + 1)
    }

    fn err(
        &self,
        span: Option<Range<usize>>,
        key: &str,
        message: impl Into<String>,
        fix: impl Into<String>,
    ) -> SweepError {
        let (line, column) = match span.map(|s| self.line_col(s.start)) {
            Some((l, c)) => (Some(l), Some(c)),
            None => (None, None),
        };
        let fix = fix.into();
        SweepError {
            file: self.path.to_path_buf(),
            line,
            column,
            key: (!key.is_empty()).then(|| key.to_string()),
            message: message.into(),
            fix: (!fix.is_empty()).then_some(fix),
        }
    }

    fn line_of(&self, span: &Range<usize>) -> usize {
        self.line_col(span.start).0
    }

    /// Rejects keys of `table` not in `known`, suggesting the closest one.
    fn check_keys(
        &self,
        table: &DeTable<'_>,
        known: &[&str],
        prefix: &str,
        section: &str,
    ) -> Result<(), SweepError> {
        for (k, _) in sorted(table) {
            let name: &str = k.get_ref();
            if known.contains(&name) {
                continue;
            }
            let path = format!("{prefix}{}", quote_key(name));
            let message = format!(
                "unknown key `{name}` {section}; known keys: {}",
                known.join(", ")
            );
            let is_param = P::from_key(name).is_some()
                || params::REGISTRY
                    .iter()
                    .any(|s| s.key.starts_with(&format!("{name}.")));
            let fix = if let Some(near) = closest(name, known) {
                format!("did you mean `{near}`?")
            } else if prefix.is_empty() && is_param {
                format!(
                    "parameter overrides go under [set] with the full key quoted, e.g. [set] \"{}\" = ...",
                    P::from_key(name).map_or_else(
                        || {
                            params::REGISTRY
                                .iter()
                                .find(|s| s.key.starts_with(&format!("{name}.")))
                                .map_or(name, |s| s.key)
                        },
                        |p| p.key()
                    )
                )
            } else {
                format!("remove `{name}`")
            };
            return Err(self.err(Some(k.span()), &path, message, fix));
        }
        Ok(())
    }

    /// A value for registry parameter `p`: a number (SI), a string (units allowed,
    /// choices by name, booleans as text) or a TOML boolean for boolean keys.
    fn param_value(&self, p: P, v: &Val<'_>, path: &str) -> Result<f64, SweepError> {
        let spec = p.spec();
        let result = match (v.get_ref(), spec.kind) {
            (DeValue::String(s), _) => params::parse_value_in(p, s, self.path.parent()),
            (DeValue::Boolean(b), Kind::Bool) => Ok(if *b { 1.0 } else { 0.0 }),
            (DeValue::Integer(_) | DeValue::Float(_), Kind::Real { .. }) => {
                let x = number(v.get_ref()).unwrap_or(f64::NAN);
                params::check_range(p, x).map(|_| x)
            }
            (other, _) => {
                return Err(self.err(
                    Some(v.span()),
                    path,
                    format!(
                        "`{}` takes {}, not {}",
                        spec.key,
                        expects(p),
                        article(other.type_str())
                    ),
                    format!("write {}", example(p)),
                ))
            }
        };
        result.map_err(|e| self.err(Some(v.span()), path, e.to_string(), param_fix(p, &e)))
    }

    /// A physical quantity that is not a registry parameter, in SI unit `unit`:
    /// a number (SI) or a string with units; within `[min, max]` (`(min, max]` when
    /// `min_exclusive`).
    #[allow(clippy::too_many_arguments)]
    fn quantity(
        &self,
        v: &Val<'_>,
        path: &str,
        unit: &str,
        min: f64,
        max: f64,
        min_exclusive: bool,
        example: &str,
    ) -> Result<f64, SweepError> {
        let x = match v.get_ref() {
            DeValue::String(s) => units::parse_value_as(s, unit).map_err(|e| {
                self.err(
                    Some(v.span()),
                    path,
                    e.to_string(),
                    format!("write a number in {unit} or a value with units, e.g. \"{example}\""),
                )
            })?,
            other => match number(other) {
                Some(x) => x,
                None => {
                    return Err(self.err(
                        Some(v.span()),
                        path,
                        format!(
                            "expected a number in {unit} or a quoted value with units, not {}",
                            article(other.type_str())
                        ),
                        format!("write e.g. \"{example}\""),
                    ))
                }
            },
        };
        let below = if min_exclusive { x <= min } else { x < min };
        if !x.is_finite() || below || x > max {
            let open = if min_exclusive { "(" } else { "[" };
            return Err(self.err(
                Some(v.span()),
                path,
                format!("{x} {unit} is outside the range {open}{min}, {max}] {unit}"),
                format!("use a value in {open}{min}, {max}] {unit}, e.g. \"{example}\""),
            ));
        }
        Ok(x)
    }

    /// A positive integer (at most `max`).
    fn count(&self, v: &Val<'_>, path: &str, max: u64) -> Result<u64, SweepError> {
        let bad = |what: String| {
            self.err(
                Some(v.span()),
                path,
                what,
                format!(
                    "write a whole number from 1 to {max}, e.g. {path_example}",
                    path_example = 16.min(max)
                ),
            )
        };
        match v.get_ref() {
            DeValue::Integer(i) => match u64::from_str_radix(i.as_str(), i.radix()) {
                Ok(n) if (1..=max).contains(&n) => Ok(n),
                _ => Err(bad(format!("{i} is not a whole number from 1 to {max}"))),
            },
            other => Err(bad(format!(
                "expected a whole number, not {}",
                article(other.type_str())
            ))),
        }
    }

    fn string<'v>(&self, v: &'v Val<'_>, path: &str, fix: &str) -> Result<&'v str, SweepError> {
        match v.get_ref() {
            DeValue::String(s) => Ok(s),
            other => Err(self.err(
                Some(v.span()),
                path,
                format!("expected a string, not {}", article(other.type_str())),
                fix,
            )),
        }
    }

    fn table<'v, 'i>(
        &self,
        v: &'v Val<'i>,
        path: &str,
        fix: &str,
    ) -> Result<&'v DeTable<'i>, SweepError> {
        match v.get_ref() {
            DeValue::Table(t) => Ok(t),
            other => Err(self.err(
                Some(v.span()),
                path,
                format!("expected a table, not {}", article(other.type_str())),
                fix,
            )),
        }
    }
}

/// Table entries in file order.
fn sorted<'t, 'i>(t: &'t DeTable<'i>) -> Vec<(&'t Key<'i>, &'t Val<'i>)> {
    let mut v: Vec<_> = t.iter().collect();
    v.sort_by_key(|(k, _)| k.span().start);
    v
}

/// A TOML integer or float as `f64`.
fn number(v: &DeValue<'_>) -> Option<f64> {
    match v {
        DeValue::Integer(i) => i64::from_str_radix(i.as_str(), i.radix())
            .map(|x| x as f64)
            .ok()
            .or_else(|| {
                u64::from_str_radix(i.as_str(), i.radix())
                    .ok()
                    .map(|x| x as f64)
            }),
        DeValue::Float(f) => f.as_str().parse().ok(),
        _ => None,
    }
}

fn article(type_str: &str) -> String {
    let a = if type_str.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{a} {type_str}")
}

/// A key as it would appear in a TOML key path.
fn quote_key(k: &str) -> String {
    if !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        k.to_string()
    } else {
        format!("\"{k}\"")
    }
}

/// The closest name in `known`, if reasonably close.
fn closest<'k>(name: &str, known: &[&'k str]) -> Option<&'k str> {
    known
        .iter()
        .map(|k| (strsim::jaro_winkler(name, k), *k))
        .filter(|(s, _)| *s > 0.75)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, k)| k)
}

/// What a parameter's value looks like, in words.
fn expects(p: P) -> String {
    match p.spec().kind {
        Kind::Real { unit, .. } => {
            format!("a number in {unit} (SI) or a quoted value with units")
        }
        Kind::Bool => "true or false".into(),
        Kind::Choice(names) => format!("one of the names {}", names.join(" | ")),
    }
}

/// An example value for a parameter, as TOML.
fn example(p: P) -> String {
    let spec = p.spec();
    match spec.kind {
        Kind::Real { unit, .. } if unit != "1" => format!(
            "{} or \"{}\"",
            spec.default,
            params::format_value(p, spec.default)
        ),
        Kind::Real { .. } => format!("{}", spec.default),
        Kind::Bool => "true or false".into(),
        Kind::Choice(_) => format!("one of {}", listing(p)),
    }
}

/// Example values for an axis's `values` list, as TOML.
fn listing(p: P) -> String {
    let spec = p.spec();
    match spec.kind {
        Kind::Choice(names) => names
            .iter()
            .map(|n| format!("\"{n}\""))
            .collect::<Vec<_>>()
            .join(", "),
        Kind::Bool => "true, false".into(),
        Kind::Real { .. } => format!("{}, ...", spec.default),
    }
}

fn param_fix(p: P, e: &ParamError) -> String {
    match e {
        ParamError::OutOfRange { range, .. } => {
            format!("use a value in {}", range.trim_end_matches(" 1"))
        }
        _ => format!("write {}", example(p)),
    }
}

/// `[[axis]]` as read, before its values are generated.
struct AxisSpec {
    key: P,
    key_span: Range<usize>,
    header: Range<usize>,
    shape: Shape,
}

enum Shape {
    Values(Vec<f64>),
    Range {
        from: f64,
        to: f64,
        steps: u64,
        scale: Scale,
    },
    /// A sampled sweep's `from`/`to` axis: no steps.
    Span {
        from: f64,
        to: f64,
        scale: Scale,
    },
}

impl AxisSpec {
    fn len(&self) -> u64 {
        match &self.shape {
            Shape::Values(v) => v.len() as u64,
            Shape::Range { steps, .. } => *steps,
            Shape::Span { .. } => 1,
        }
    }

    fn build(self) -> Axis {
        match self.shape {
            Shape::Values(values) => Axis {
                key: self.key,
                values,
                scale: None,
                continuous: false,
            },
            Shape::Span { from, to, scale } => Axis {
                key: self.key,
                values: vec![from, to],
                scale: Some(scale),
                continuous: true,
            },
            Shape::Range {
                from,
                to,
                steps,
                scale,
            } => {
                let n = steps as usize;
                let values = (0..n)
                    .map(|i| {
                        if i == 0 {
                            from
                        } else if i == n - 1 {
                            to
                        } else {
                            let t = i as f64 / (n - 1) as f64;
                            match scale {
                                Scale::Lin => from + (to - from) * t,
                                Scale::Log => from * (to / from).powf(t),
                            }
                        }
                    })
                    .collect();
                Axis {
                    key: self.key,
                    values,
                    scale: Some(scale),
                    continuous: false,
                }
            }
        }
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

    /// Parses and validates sweep-file text; `path` is only used in errors and kept in
    /// [`Sweep::path`].
    pub fn parse(text: &str, path: &Path) -> Result<Sweep, SweepError> {
        let cx = Ctx { text, path };
        let doc = DeTable::parse(text).map_err(|e| {
            cx.err(
                e.span(),
                "",
                format!("TOML syntax error: {}", e.message()),
                "correct the TOML at this position (values with units are quoted strings, e.g. speed = \"120 km/h\")",
            )
        })?;
        let doc = doc.get_ref();
        cx.check_keys(doc, TOP_KEYS, "", "at the top level")?;

        // name
        let stem = path
            .file_stem()
            .map(|s| sanitize(&s.to_string_lossy()))
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "my-sweep".into());
        let name = match doc.get("name") {
            None => {
                return Err(cx.err(
                    None,
                    "name",
                    "the sweep has no name",
                    format!("add `name = \"{stem}\"` at the top of the file"),
                ))
            }
            Some(v) => {
                let fix = format!("write e.g. name = \"{stem}\"");
                let s = cx.string(v, "name", &fix)?;
                if s.is_empty() || sanitize(s) != s {
                    let good = Some(sanitize(s)).filter(|g| !g.is_empty()).unwrap_or(stem);
                    let good: String = good.chars().take(MAX_NAME_LEN).collect();
                    return Err(cx.err(
                        Some(v.span()),
                        "name",
                        format!("name \"{s}\" must be non-empty and use only letters, digits, '-' and '_'"),
                        format!("write name = \"{good}\""),
                    ));
                }
                if s.len() > MAX_NAME_LEN {
                    let good: String = s.chars().take(MAX_NAME_LEN).collect();
                    return Err(cx.err(
                        Some(v.span()),
                        "name",
                        format!(
                            "the name has {} characters, more than {MAX_NAME_LEN} (it names the result folder results/NAME)",
                            s.len()
                        ),
                        format!("write a shorter name, e.g. name = \"{good}\""),
                    ));
                }
                s.to_string()
            }
        };

        // preset
        let preset = match doc.get("preset") {
            None => DEFAULT_PRESET.to_string(),
            Some(v) => {
                let list = presets::names().join(", ");
                let s = cx.string(v, "preset", &format!("write one of: {list}"))?;
                if presets::find(s).is_none() {
                    let fix = match closest(s, &presets::names()) {
                        Some(n) => format!("did you mean preset = \"{n}\"? presets: {list}"),
                        None => format!("use one of: {list} (`railsweep presets` describes them)"),
                    };
                    return Err(cx.err(
                        Some(v.span()),
                        "preset",
                        format!("unknown preset \"{s}\""),
                        fix,
                    ));
                }
                s.to_string()
            }
        };
        let mut base = presets::params(&preset).map_err(|e| {
            cx.err(
                doc.get("preset").map(|v| v.span()),
                "preset",
                e.to_string(),
                "",
            )
        })?;

        // [set]
        let mut set = Vec::new();
        let mut set_keys: Vec<(P, Range<usize>)> = Vec::new();
        if let Some(v) = doc.get("set") {
            let t = cx.table(
                v,
                "set",
                "write the overrides as a table: [set] then \"wheel.conicity\" = 0.2",
            )?;
            let mut flat = Vec::new();
            flatten(t, "", &mut flat);
            flat.sort_by_key(|(_, k, _)| k.start);
            for (key, key_span, value) in flat {
                let path = format!("set.{}", quote_key(&key));
                let p = P::from_key(&key).ok_or_else(|| {
                    let fix = match params::closest_key(&key) {
                        Some(k) => {
                            format!("did you mean \"{k}\"? (`railsweep params` lists every key)")
                        }
                        None => "`railsweep params` lists every key".into(),
                    };
                    cx.err(
                        Some(key_span.clone()),
                        &path,
                        format!("unknown parameter key `{key}`"),
                        fix,
                    )
                })?;
                if p == P::Speed {
                    return Err(cx.err(
                        Some(key_span),
                        &path,
                        "the speed belongs to the scenario",
                        "move it to [scenario]: speed = \"120 km/h\" (or sweep it with an axis)",
                    ));
                }
                if let Some((_, first)) = set_keys.iter().find(|(q, _)| *q == p) {
                    return Err(cx.err(
                        Some(key_span),
                        &path,
                        format!("`{key}` is set twice (first on line {})", cx.line_of(first)),
                        "keep one of them",
                    ));
                }
                let x = cx.param_value(p, value, &path)?;
                put(&mut base, p, x);
                let written = match value.get_ref() {
                    DeValue::String(s) => s.to_string(),
                    _ => text[value.span()].trim().to_string(),
                };
                set.push((key, written));
                set_keys.push((p, key_span));
            }
        }

        // [scenario]
        let scenario_fix = "add\n[scenario]\nkind = \"stability_at_speed\"\nspeed = \"120 km/h\"";
        let sv = doc.get("scenario").ok_or_else(|| {
            cx.err(
                None,
                "scenario",
                "the sweep has no [scenario] (what to simulate)",
                scenario_fix,
            )
        })?;
        let st = cx.table(sv, "scenario", scenario_fix)?;
        cx.check_keys(st, SCENARIO_KEYS, "scenario.", "in [scenario]")?;
        let kinds = ScenarioKind::ALL
            .iter()
            .map(|k| format!("\"{}\"", k.name()))
            .collect::<Vec<_>>()
            .join(", ");
        let kind = match st.get("kind") {
            None => {
                return Err(cx.err(
                    Some(sv.span()),
                    "scenario.kind",
                    "[scenario] has no `kind`",
                    format!("add kind = one of {kinds}"),
                ))
            }
            Some(v) => {
                let s = cx.string(v, "scenario.kind", &format!("write kind = one of {kinds}"))?;
                ScenarioKind::from_name(s).ok_or_else(|| {
                    let names: Vec<_> = ScenarioKind::ALL.iter().map(|k| k.name()).collect();
                    let near = closest(s, &names)
                        .map(|n| format!("did you mean \"{n}\"? "))
                        .unwrap_or_default();
                    cx.err(
                        Some(v.span()),
                        "scenario.kind",
                        format!("unknown scenario kind \"{s}\"; known kinds: {kinds}"),
                        format!("{near}write kind = one of {kinds}"),
                    )
                })?
            }
        };
        let theirs = kind.keys();
        for key in SCENARIO_KEYS
            .iter()
            .filter(|k| **k != "kind" && !theirs.contains(k))
        {
            if let Some(v) = st.get(*key) {
                let owners: Vec<&str> = ScenarioKind::ALL
                    .iter()
                    .filter(|o| o.keys().contains(key))
                    .map(|o| o.name())
                    .collect();
                let why = if *key == "speed" {
                    format!(
                        " ({} searches the speed: its range is search_from .. search_to)",
                        kind.name()
                    )
                } else {
                    format!(" (it belongs to {})", owners.join(", "))
                };
                return Err(cx.err(
                    Some(v.span()),
                    &format!("scenario.{key}"),
                    format!(
                        "`{key}` is not a setting of scenario kind \"{}\"{why}",
                        kind.name()
                    ),
                    format!(
                        "remove it; the settings of {} are {}",
                        kind.name(),
                        theirs.join(", ")
                    ),
                ));
            }
        }
        let speed_max = match P::Speed.spec().kind {
            Kind::Real { max, .. } => max,
            _ => unreachable!("speed is a real parameter"),
        };
        let method = match st.get("method") {
            None => Method::Bisection,
            Some(v) => match cx.string(v, "scenario.method", "write method = \"bisection\" or \"ramp\"")? {
                "bisection" => Method::Bisection,
                "ramp" => Method::Ramp,
                other => {
                    return Err(cx.err(
                        Some(v.span()),
                        "scenario.method",
                        format!("unknown critical-speed method \"{other}\"; known methods: bisection, ramp"),
                        "write method = \"bisection\" (fixed-speed runs) or \"ramp\" (the speed falls within one run)",
                    ))
                }
            },
        };
        let (own, foreign, why) = match method {
            Method::Bisection => (
                BISECTION_ONLY_KEYS,
                RAMP_KEYS,
                "a setting of method = \"ramp\" only",
            ),
            Method::Ramp => (
                RAMP_KEYS,
                RAMP_FOREIGN_KEYS,
                "not a setting of method = \"ramp\": the ramp runs from from_speed down to to_speed, for its hold and its fall at half of ramp_rate",
            ),
        };
        if kind == ScenarioKind::CriticalSpeed {
            if let Some((key, v)) = foreign.iter().find_map(|k| st.get(*k).map(|v| (k, v))) {
                return Err(cx.err(
                    Some(v.span()),
                    &format!("scenario.{key}"),
                    format!("`{key}` is {why}"),
                    format!(
                        "remove it, or set method = \"{}\"; with method = \"{}\" the settings are {}",
                        if method == Method::Ramp { "bisection" } else { "ramp" },
                        method.name(),
                        own.join(", ")
                    ),
                ));
            }
        }
        let mut ramp = RampSettings::default();
        for (key, slot, unit, example) in [
            ("from_speed", &mut ramp.from_speed, "m/s", "250 km/h"),
            ("to_speed", &mut ramp.to_speed, "m/s", "18 km/h"),
            ("ramp_rate", &mut ramp.rate, "m/s^2", "5 km/h/s"),
        ] {
            if let Some(v) = st.get(key) {
                *slot = cx.quantity(
                    v,
                    &format!("scenario.{key}"),
                    unit,
                    0.0,
                    speed_max,
                    true,
                    example,
                )?;
            }
        }
        if let Some(v) = st.get("hold") {
            ramp.hold = cx.quantity(v, "scenario.hold", "s", 0.0, 1.0e4, false, "2 s")?;
        }
        if ramp.to_speed >= ramp.from_speed {
            let v = st
                .get("to_speed")
                .or(st.get("from_speed"))
                .map(|v| v.span());
            return Err(cx.err(
                v.or(Some(sv.span())),
                "scenario.to_speed",
                format!(
                    "the ramp does not fall: to_speed = {} m/s is not below from_speed = {} m/s",
                    ramp.to_speed, ramp.from_speed
                ),
                "give to_speed below from_speed, e.g. from_speed = \"250 km/h\", to_speed = \"18 km/h\"",
            ));
        }
        let mut search = LinearSearch::default();
        if kind == ScenarioKind::CriticalSpeed {
            // A fixed-speed run is judged over 16 periods of the kinematic motion, whose
            // period grows as 1/V: 1 m/s would take minutes of simulated time per run.
            search.from = crate::scenario::critical_speed::DEFAULT_SEARCH_FROM;
        }
        for (key, slot, example) in [
            ("search_from", &mut search.from, "10 km/h"),
            ("search_to", &mut search.to, "540 km/h"),
            ("scan_step", &mut search.step, "18 km/h"),
        ] {
            if let Some(v) = st.get(key) {
                *slot = cx.quantity(
                    v,
                    &format!("scenario.{key}"),
                    "m/s",
                    0.0,
                    speed_max,
                    true,
                    example,
                )?;
            }
        }
        if method == Method::Ramp {
            // V_A is searched over the ramp's range.
            search.from = ramp.to_speed;
            search.to = ramp.from_speed;
        }
        if search.to <= search.from {
            let v = st
                .get("search_to")
                .or(st.get("search_from"))
                .map(|v| v.span());
            return Err(cx.err(
                v.or(Some(sv.span())),
                "scenario.search_to",
                format!(
                    "the search range is empty: search_to = {} m/s is not above search_from = {} m/s",
                    search.to, search.from
                ),
                "give search_to above search_from, e.g. search_from = \"10 km/h\", search_to = \"540 km/h\"",
            ));
        }
        if search.step > search.to - search.from {
            return Err(cx.err(
                st.get("scan_step").map(|v| v.span()).or(Some(sv.span())),
                "scenario.scan_step",
                format!(
                    "scan_step = {} m/s is wider than the search range {} to {} m/s",
                    search.step, search.from, search.to
                ),
                "use a scan step a fraction of the range, e.g. scan_step = \"18 km/h\"",
            ));
        }
        let speed_tolerance = match st.get("speed_tolerance") {
            Some(v) => cx.quantity(
                v,
                "scenario.speed_tolerance",
                "m/s",
                0.0,
                speed_max,
                true,
                "0.5 km/h",
            )?,
            None => crate::scenario::critical_speed::DEFAULT_SPEED_TOLERANCE,
        };
        if kind == ScenarioKind::CriticalSpeed
            && method == Method::Bisection
            && speed_tolerance >= search.to - search.from
        {
            return Err(cx.err(
                st.get("speed_tolerance").map(|v| v.span()).or(Some(sv.span())),
                "scenario.speed_tolerance",
                format!(
                    "speed_tolerance = {speed_tolerance} m/s is as wide as the search range {} to {} m/s: the bisection would not run",
                    search.from, search.to
                ),
                "use a tolerance a small fraction of the range, e.g. speed_tolerance = \"0.5 km/h\"",
            ));
        }
        let speed = match st.get("speed") {
            Some(v) => Some((cx.param_value(P::Speed, v, "scenario.speed")?, v.span())),
            None => None,
        };
        let duration = match st.get("duration") {
            Some(v) => Some(cx.quantity(v, "scenario.duration", "s", 0.0, 1.0e6, true, "1 s")?),
            None if kind == ScenarioKind::SelfCentering && st.get("steps").is_none() => {
                Some(crate::scenario::self_centering::DEFAULT_DURATION)
            }
            None => None,
        };
        let steps = match st.get("steps") {
            Some(v) => Some(cx.count(v, "scenario.steps", u32::MAX as u64)? as u32),
            None => None,
        };
        if let (Some(_), Some(v)) = (duration, st.get("steps")) {
            return Err(cx.err(
                Some(v.span()),
                "scenario.steps",
                "[scenario] gives both `duration` and `steps`",
                "keep one: duration (simulated time) or steps (solver steps)",
            ));
        }
        let disturbance = match st.get("disturbance") {
            Some(v) => cx.quantity(v, "scenario.disturbance", "m", 0.0, 0.1, false, "5 mm")?,
            // A curving run starts centred: the curve is the excitation.
            None if kind == ScenarioKind::Curving => 0.0,
            // Seed 002's ramp: 4.5 mm of the leading wheelset.
            None if method == Method::Ramp => crate::scenario::critical_speed::RAMP_DISTURBANCE,
            None => DEFAULT_DISTURBANCE,
        };
        let threshold = match st.get("threshold") {
            Some(v) => cx.quantity(v, "scenario.threshold", "m", 0.0, 1.0, true, "3 mm")?,
            None if kind == ScenarioKind::SelfCentering => {
                crate::scenario::self_centering::DEFAULT_THRESHOLD
            }
            // Seed 002: hunting has stopped once the amplitude stays below 2 mm.
            None if method == Method::Ramp => crate::scenario::critical_speed::RAMP_THRESHOLD,
            None => DEFAULT_THRESHOLD,
        };
        if kind == ScenarioKind::SelfCentering && disturbance.abs() <= threshold {
            return Err(cx.err(
                st.get("disturbance").or(st.get("threshold")).map(|v| v.span()).or(Some(sv.span())),
                "scenario.disturbance",
                format!(
                    "the disturbance {disturbance} m is inside the centre band +-threshold = {threshold} m: the vehicle would start centred"
                ),
                "give a disturbance above the threshold, e.g. disturbance = \"5 mm\" with threshold = \"0.5 mm\"",
            ));
        }
        let growth_tolerance = match st.get("growth_tolerance") {
            Some(v) => cx.quantity(
                v,
                "scenario.growth_tolerance",
                "1/s",
                0.0,
                10.0,
                false,
                "0.01 1/s",
            )?,
            None => crate::verdict::DEFAULT_GROWTH_TOLERANCE,
        };

        // [sampling]
        let sampling = match doc.get("sampling") {
            None => None,
            Some(v) => Some(parse_sampling(&cx, v, doc.get("axis").is_some())?),
        };

        // [[axis]]
        let mut specs: Vec<AxisSpec> = Vec::new();
        if let Some(av) = doc.get("axis") {
            let axis_fix =
                "write each axis as its own [[axis]] table with key and from/to/steps or values";
            let items = match av.get_ref() {
                DeValue::Array(a) => a,
                other => {
                    return Err(cx.err(
                        Some(av.span()),
                        "axis",
                        format!(
                            "expected an array of tables ([[axis]]), not {}",
                            article(other.type_str())
                        ),
                        axis_fix,
                    ))
                }
            };
            for (i, item) in items.iter().enumerate() {
                let prefix = format!("axis[{i}]");
                let t = cx.table(item, &prefix, axis_fix)?;
                let spec = parse_axis(&cx, t, item.span(), &prefix, sampling.is_some())?;
                if let Some((j, first)) = specs.iter().enumerate().find(|(_, s)| s.key == spec.key)
                {
                    return Err(cx.err(
                        Some(spec.key_span),
                        &format!("{prefix}.key"),
                        format!(
                            "`{}` is swept twice (axis[{j}] on line {} already sweeps it)",
                            spec.key.key(),
                            cx.line_of(&first.key_span)
                        ),
                        "merge the two axes into one (values = [...] lists any values)",
                    ));
                }
                if let Some((_, s)) = set_keys.iter().find(|(p, _)| *p == spec.key) {
                    return Err(cx.err(
                        Some(spec.key_span),
                        &format!("{prefix}.key"),
                        format!(
                            "`{}` is both fixed in [set] (line {}) and swept by this axis",
                            spec.key.key(),
                            cx.line_of(s)
                        ),
                        "remove it from [set] or drop the axis",
                    ));
                }
                specs.push(spec);
            }
        }

        // speed: from the scenario, or from an axis
        let speed_axis = specs.iter().find(|s| s.key == P::Speed);
        let speed = match (speed, speed_axis) {
            (Some((_, span)), Some(a)) => {
                return Err(cx.err(
                    Some(span),
                    "scenario.speed",
                    format!(
                        "the speed is both given here and swept by the axis on line {}",
                        cx.line_of(&a.header)
                    ),
                    "remove scenario.speed (the axis gives every speed) or drop the speed axis",
                ))
            }
            (Some((v, _)), None) => {
                put(&mut base, P::Speed, v);
                v
            }
            (None, Some(a)) if kind == ScenarioKind::CriticalSpeed => {
                return Err(cx.err(
                    Some(a.key_span.clone()),
                    "axis.key",
                    "scenario kind \"critical_speed\" searches the speed: `speed` cannot be an axis",
                    "drop the speed axis; scenario.search_from and search_to give the range searched",
                ))
            }
            (None, Some(a)) => match &a.shape {
                Shape::Values(v) => v[0],
                Shape::Range { from, .. } | Shape::Span { from, .. } => *from,
            },
            (None, None) if kind.required_speed() => {
                return Err(cx.err(
                    Some(sv.span()),
                    "scenario.speed",
                    format!("scenario kind \"{}\" needs a speed", kind.name()),
                    "add speed = \"120 km/h\" to [scenario] (numbers are m/s), or sweep `speed` with an axis",
                ))
            }
            (None, None) if kind == ScenarioKind::SelfCentering => {
                let v = crate::scenario::self_centering::DEFAULT_SPEED;
                put(&mut base, P::Speed, v);
                v
            }
            (None, None) if kind == ScenarioKind::CriticalSpeed => {
                // Every check of a variant (time step, run length) is made at the lowest
                // speed searched, the most demanding one.
                put(&mut base, P::Speed, search.from);
                search.from
            }
            (None, None) => base.get(P::Speed),
        };

        // size
        let total = specs
            .iter()
            .fold(1u128, |acc, s| acc.saturating_mul(s.len() as u128));
        if let Some(sm) = &sampling {
            if specs.len() > crate::sampling::SOBOL_MAX_DIMS
                && sm.kind == crate::sampling::SamplingKind::Sobol
            {
                return Err(cx.err(
                    specs.get(crate::sampling::SOBOL_MAX_DIMS).map(|s| s.header.clone()),
                    "axis",
                    format!(
                        "{} axes, more than the {} dimensions railsweep has Sobol direction numbers for",
                        specs.len(),
                        crate::sampling::SOBOL_MAX_DIMS
                    ),
                    "sweep fewer keys, or use [sampling] kind = \"random\"",
                ));
            }
        } else if total > MAX_VARIANTS as u128 {
            let dims = specs
                .iter()
                .map(|s| s.len().to_string())
                .collect::<Vec<_>>()
                .join(" x ");
            return Err(cx.err(
                specs.first().map(|s| s.header.clone()),
                "axis",
                format!("the axes give {dims} = {total} variants, more than the limit of {MAX_VARIANTS}"),
                "split the sweep into several files (e.g. one per value of the first axis) or use fewer steps",
            ));
        }
        let spans: Vec<(Range<usize>, Range<usize>)> = specs
            .iter()
            .map(|s| (s.header.clone(), s.key_span.clone()))
            .collect();
        let axes: Vec<Axis> = specs.into_iter().map(AxisSpec::build).collect();

        // self_centering is a return to the centre on tangent, smooth track (Wu et al.
        // 2014 Fig. 6): a preset's curve or irregularity is switched off, and asking for
        // one in the file is refused.
        // So does critical_speed's ramp (its speed falls, and the distance run is not
        // integrated: physics::vehicle::Ramp).
        let ramp_run = kind == ScenarioKind::CriticalSpeed && method == Method::Ramp;
        if kind == ScenarioKind::SelfCentering || ramp_run {
            let what = if ramp_run {
                "critical_speed's ramp (method = \"ramp\")"
            } else {
                "scenario kind \"self_centering\""
            };
            for key in [P::TrackRadius, P::IrregularityAmplitude] {
                let given = set_keys
                    .iter()
                    .find(|(p, _)| *p == key)
                    .map(|(_, s)| (s.clone(), format!("set.{}", quote_key(key.key()))))
                    .filter(|_| base.get(key) != 0.0)
                    .or_else(|| {
                        spans
                            .iter()
                            .zip(&axes)
                            .find(|(_, a)| a.key == key)
                            .map(|((_, k), _)| (k.clone(), "axis.key".to_string()))
                    });
                if let Some((span, at)) = given {
                    return Err(cx.err(
                        Some(span),
                        &at,
                        format!(
                            "{what} runs on tangent, smooth track: `{}` cannot be set or swept",
                            key.key()
                        ),
                        format!(
                            "remove `{}` ({what} sets it to 0{})",
                            key.key(),
                            if ramp_run {
                                "; the bisection, method = \"bisection\", runs on any track"
                            } else {
                                ""
                            }
                        ),
                    ));
                }
                put(&mut base, key, 0.0);
            }
        }

        // curving needs a curve: a radius in [set] (or the preset) or on an axis.
        if kind == ScenarioKind::Curving
            && base.get(P::TrackRadius) == 0.0
            && !axes.iter().any(|a| a.key == P::TrackRadius)
        {
            return Err(cx.err(
                Some(sv.span()),
                "set.\"track.radius\"",
                "scenario kind \"curving\" runs through a curve, but the track is tangent (track.radius = 0)",
                "add to [set]: \"track.radius\" = \"300 m\", \"track.curve_length\" = \"100 m\", \"track.entry_transition\" = \"50 m\", \"track.exit_transition\" = \"50 m\" (and \"track.cant\"), or sweep track.radius",
            ));
        }

        // base consistency. A failure that names a swept key is left to the grid scan
        // below: every variant overrides the base's value of that key.
        if let Err(e) = base.validate() {
            let msg = e.to_string();
            let names = |p: P| msg.contains(&format!("`{}`", p.key()));
            if !axes.iter().any(|a| names(a.key)) {
                let culprit = set_keys.iter().find(|(p, _)| names(*p));
                let (span, key) = match culprit {
                    Some((p, s)) => (Some(s.clone()), format!("set.{}", quote_key(p.key()))),
                    None => (doc.get("set").map(|v| v.span()), "set".to_string()),
                };
                return Err(cx.err(
                    span,
                    &key,
                    format!(
                        "the base parameters (preset \"{preset}\" with [set]) are inconsistent: {msg}"
                    ),
                    "change the [set] values named above",
                ));
            }
        }

        // The disturbance and the threshold must be inside the divergence bound (each
        // variant is checked again before a run, where `solver.max_lateral` is swept).
        if kind.time_domain() && !axes.iter().any(|a| a.key == P::MaxLateral) {
            let bound = base.get(P::MaxLateral);
            for (key, x) in [("disturbance", disturbance), ("threshold", threshold)] {
                if x.abs() >= bound {
                    return Err(cx.err(
                        st.get(key).map(|v| v.span()).or(Some(sv.span())),
                        &format!("scenario.{key}"),
                        format!(
                            "{key} {} is at or beyond the divergence bound `solver.max_lateral` = {}: every variant would be flagged diverged",
                            params::format_value(P::MaxLateral, x),
                            params::format_value(P::MaxLateral, bound)
                        ),
                        format!(
                            "use a {key} below {}, or raise \"solver.max_lateral\" in [set]",
                            params::format_value(P::MaxLateral, bound)
                        ),
                    ));
                }
            }
        }

        let sweep = Sweep {
            path: path.to_path_buf(),
            text: text.to_string(),
            name,
            preset,
            base,
            set,
            scenario: Scenario {
                kind,
                speed,
                steps,
                duration,
                disturbance,
                threshold,
                growth_tolerance,
                search,
                speed_tolerance,
                method,
                ramp,
            },
            axes,
            sampling,
        };

        // every grid point
        if let Some((index, coords, e)) = sweep.first_inconsistent() {
            let msg = e.to_string();
            let k = sweep
                .axes
                .iter()
                .position(|a| msg.contains(&format!("`{}`", a.key.key())))
                .unwrap_or(0);
            let at = sweep.describe(index);
            let (which, fix) = match sweep.sampling {
                None => (
                    format!("variant {index} at coordinates {coords:?}"),
                    "so that every grid point is consistent (the grid is the full product of the axes)",
                ),
                Some(_) => (
                    format!("sampled variant {index}"),
                    "so that every point of the ranges is consistent (points are drawn over all of them)",
                ),
            };
            return Err(cx.err(
                Some(spans[k].0.clone()),
                &format!("axis[{k}]"),
                format!("{which} ({at}) is inconsistent: {msg}"),
                format!(
                    "narrow axis[{k}] (`{}`) or change [set] {fix}",
                    sweep.axes[k].key.key()
                ),
            ));
        }
        Ok(sweep)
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

/// Flattens nested tables in `[set]` (from unquoted dotted keys such as
/// `wheel.conicity = 0.2`) into dotted keys, with the span of the innermost key.
fn flatten<'t, 'i>(
    t: &'t DeTable<'i>,
    prefix: &str,
    out: &mut Vec<(String, Range<usize>, &'t Val<'i>)>,
) {
    for (k, v) in t.iter() {
        let key = format!("{prefix}{}", k.get_ref());
        match v.get_ref() {
            DeValue::Table(inner) => flatten(inner, &format!("{key}."), out),
            _ => out.push((key, k.span(), v)),
        }
    }
}

/// `s` with every character other than letters, digits, '-' and '_' replaced by '-'.
fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// Reads one `[[axis]]` table.
/// `[sampling]`: kind (`sobol` | `random`), n (1 .. [`MAX_VARIANTS`]), seed (default 0).
fn parse_sampling(
    cx: &Ctx<'_>,
    v: &Val<'_>,
    has_axes: bool,
) -> Result<crate::sampling::Sampling, SweepError> {
    use crate::sampling::{Sampling, SamplingKind};
    let fix = "write [sampling] with kind = \"sobol\" and n = 1024";
    let t = cx.table(v, "sampling", fix)?;
    cx.check_keys(t, SAMPLING_KEYS, "sampling.", "in [sampling]")?;
    let names = SamplingKind::ALL
        .iter()
        .map(|k| k.name())
        .collect::<Vec<_>>()
        .join(", ");
    let kind = match t.get("kind") {
        None => {
            return Err(cx.err(
                Some(v.span()),
                "sampling.kind",
                format!("[sampling] has no `kind` (one of {names})"),
                "add kind = \"sobol\" (a low-discrepancy sequence) or kind = \"random\"",
            ))
        }
        Some(kv) => {
            let name = cx.string(kv, "sampling.kind", "write kind = \"sobol\"")?;
            SamplingKind::from_name(name).ok_or_else(|| {
                cx.err(
                    Some(kv.span()),
                    "sampling.kind",
                    format!("unknown sampling kind \"{name}\"; kinds: {names}"),
                    "write kind = \"sobol\" or kind = \"random\"",
                )
            })?
        }
    };
    let n = match t.get("n") {
        None => {
            return Err(cx.err(
                Some(v.span()),
                "sampling.n",
                "[sampling] has no `n`, the number of points (variants)",
                "add n = 1024 (Sobol points are best balanced at a power of two)",
            ))
        }
        Some(nv) => cx.count(nv, "sampling.n", MAX_VARIANTS)?,
    };
    let seed = match t.get("seed") {
        None => 0,
        Some(sv) => match sv.get_ref() {
            DeValue::Integer(i) => u64::from_str_radix(i.as_str(), i.radix())
                .ok()
                .filter(|&s| s <= u32::MAX as u64)
                .ok_or_else(|| {
                    cx.err(
                        Some(sv.span()),
                        "sampling.seed",
                        format!("{i} is not a whole number from 0 to {}", u32::MAX),
                        "write seed = 1 (0, the default, is the plain Sobol sequence)",
                    )
                })?,
            other => {
                return Err(cx.err(
                    Some(sv.span()),
                    "sampling.seed",
                    format!("expected a whole number, not {}", article(other.type_str())),
                    "write seed = 1",
                ))
            }
        },
    };
    if !has_axes {
        return Err(cx.err(
            Some(v.span()),
            "sampling",
            "[sampling] draws points over the axes, but the sweep has no [[axis]]",
            "add [[axis]] tables with key, from and to, or remove [sampling]",
        ));
    }
    Ok(Sampling { kind, n, seed })
}

fn parse_axis(
    cx: &Ctx<'_>,
    t: &DeTable<'_>,
    header: Range<usize>,
    prefix: &str,
    sampled: bool,
) -> Result<AxisSpec, SweepError> {
    cx.check_keys(t, AXIS_KEYS, &format!("{prefix}."), "in [[axis]]")?;
    let path = |k: &str| format!("{prefix}.{k}");
    let kv = t.get("key").ok_or_else(|| {
        cx.err(
            Some(header.clone()),
            &path("key"),
            "the axis has no `key`",
            "add key = \"wheel.conicity\" (any key of `railsweep params`)",
        )
    })?;
    let name = cx.string(kv, &path("key"), "write key = \"wheel.conicity\"")?;
    let key = P::from_key(name).ok_or_else(|| {
        let fix = match params::closest_key(name) {
            Some(k) => format!("did you mean key = \"{k}\"? (`railsweep params` lists every key)"),
            None => "`railsweep params` lists every key".into(),
        };
        cx.err(
            Some(kv.span()),
            &path("key"),
            format!("unknown parameter key `{name}`"),
            fix,
        )
    })?;
    let categorical = !matches!(key.spec().kind, Kind::Real { .. });
    let (from, to, steps, scale) = (t.get("from"), t.get("to"), t.get("steps"), t.get("scale"));
    if let Some(vv) = t.get("values") {
        if let Some((k, v)) = [
            ("from", from),
            ("to", to),
            ("steps", steps),
            ("scale", scale),
        ]
        .into_iter()
        .find_map(|(k, v)| v.map(|v| (k, v)))
        {
            return Err(cx.err(
                Some(v.span()),
                &path(k),
                "an axis takes either `values` or `from`/`to`/`steps` (with `scale`), not both",
                format!("remove `{k}` or `values`"),
            ));
        }
        let arr = match vv.get_ref() {
            DeValue::Array(a) if !a.is_empty() => a,
            _ => {
                return Err(cx.err(
                    Some(vv.span()),
                    &path("values"),
                    "`values` must be a non-empty array",
                    format!("write values = [{}]", listing(key)),
                ))
            }
        };
        let mut values: Vec<f64> = Vec::with_capacity(arr.len());
        // Value (as bits, with -0 as 0) -> its first index: duplicates in linear time.
        let mut seen: std::collections::HashMap<u64, usize> =
            std::collections::HashMap::with_capacity(arr.len());
        for (j, e) in arr.iter().enumerate() {
            let vp = format!("{prefix}.values[{j}]");
            let x = cx.param_value(key, e, &vp)?;
            let bits = if x == 0.0 { 0 } else { x.to_bits() };
            if let Some(&first) = seen.get(&bits) {
                return Err(cx.err(
                    Some(e.span()),
                    &vp,
                    format!(
                        "{} is listed twice (also values[{first}])",
                        params::format_value(key, x)
                    ),
                    "list each value once",
                ));
            }
            seen.insert(bits, j);
            values.push(x);
        }
        return Ok(AxisSpec {
            key,
            key_span: kv.span(),
            header,
            shape: Shape::Values(values),
        });
    }
    if categorical {
        let listing = listing(key);
        let at = from
            .or(to)
            .or(steps)
            .map(|v| v.span())
            .unwrap_or(header.clone());
        return Err(cx.err(
            Some(at),
            &path("values"),
            format!(
                "`{}` is {}: sweep it with an explicit list",
                name,
                if matches!(key.spec().kind, Kind::Bool) {
                    "boolean"
                } else {
                    "categorical"
                }
            ),
            format!("write values = [{listing}] instead of from/to/steps"),
        ));
    }
    if let (true, Some(sv)) = (sampled, steps) {
        return Err(cx.err(
            Some(sv.span()),
            &path("steps"),
            "a sampled sweep ([sampling]) draws its points over from..to: an axis has no steps",
            "remove `steps` (sampling.n sets the number of variants), or remove [sampling] for a grid",
        ));
    }
    let needed: &[&str] = if sampled {
        &["from", "to"]
    } else {
        &["from", "to", "steps"]
    };
    let missing: Vec<&str> = [("from", from), ("to", to), ("steps", steps)]
        .iter()
        .filter(|(k, _)| needed.contains(k))
        .filter(|(_, v)| v.is_none())
        .map(|(k, _)| *k)
        .collect();
    if !missing.is_empty() {
        return Err(cx.err(
            Some(header.clone()),
            &path(missing[0]),
            format!("the axis lacks `{}`", missing.join("`, `")),
            "give from, to and steps (e.g. from = 0.05, to = 0.4, steps = 16), or values = [...]",
        ));
    }
    let (fv, tv) = (from.unwrap(), to.unwrap());
    let from = cx.param_value(key, fv, &path("from"))?;
    let to = cx.param_value(key, tv, &path("to"))?;
    let steps = match steps {
        Some(sv) => cx.count(sv, &path("steps"), MAX_VARIANTS)?,
        None => 0,
    };
    let scale = match scale {
        None => Scale::Lin,
        Some(v) => {
            let s = cx.string(v, &path("scale"), "write scale = \"lin\" or \"log\"")?;
            Scale::from_name(s).ok_or_else(|| {
                cx.err(
                    Some(v.span()),
                    &path("scale"),
                    format!("unknown scale \"{s}\"; scales: lin, log"),
                    "write scale = \"lin\" (even spacing) or \"log\" (geometric spacing)",
                )
            })?
        }
    };
    if scale == Scale::Log {
        for (k, x, v, other) in [("from", from, fv, to), ("to", to, tv, from)] {
            if x <= 0.0 {
                let hint = if other > 0.0 {
                    format!("{k} = {}", other / 1000.0)
                } else {
                    format!("{k} > 0")
                };
                return Err(cx.err(
                    Some(v.span()),
                    &path(k),
                    format!(
                        "a log axis needs from and to > 0, but {k} = {}",
                        params::format_value(key, x)
                    ),
                    format!("use a positive value (e.g. {hint}) or scale = \"lin\""),
                ));
            }
        }
    }
    if steps > 1 && from == to {
        return Err(cx.err(
            Some(tv.span()),
            &path("to"),
            format!(
                "from and to are equal ({}), so all {steps} values are the same",
                params::format_value(key, from)
            ),
            "use steps = 1, or different from and to",
        ));
    }
    if sampled {
        if from == to {
            return Err(cx.err(
                Some(tv.span()),
                &path("to"),
                format!(
                    "from and to are equal ({}): there is no range to draw from",
                    params::format_value(key, from)
                ),
                "give different from and to, or fix the key in [set] instead",
            ));
        }
        return Ok(AxisSpec {
            key,
            key_span: kv.span(),
            header,
            shape: Shape::Span { from, to, scale },
        });
    }
    Ok(AxisSpec {
        key,
        key_span: kv.span(),
        header,
        shape: Shape::Range {
            from,
            to,
            steps,
            scale,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
