//! [`Sweep::parse`]: the sweep file read and checked step by step.
//!
//! Each step is a function with the checks of one part of the file; [`Sweep::parse`]
//! runs them in a fixed order, and that order is the order in which errors are found
//! (a file with two mistakes reports the one of the earlier step, and within a step the
//! earlier check). The order is: the TOML syntax, the top-level keys, `name`, `preset`,
//! `[set]`, `[scenario]` (its keys, `kind` and the keys of other kinds, `method` and the
//! keys of the other method, the ramp, the search range, `speed_tolerance`, `speed`,
//! the run length, `disturbance` and `threshold`, `growth_tolerance`), `[sampling]`,
//! `[[axis]]`, then the checks across parts: the speed (scenario or axis), the size, the
//! tangent track of `self_centering` and of the ramp, the curve of `curving`, the base
//! parameters, the divergence bound, `[[map]]` (against the axes and the scenario's
//! columns), and every grid point.

use super::axis::{parse_axes, parse_sampling, AxisSpec, Shape};
use super::ctx::{closest, quote_key, Ctx, Val};
use super::{
    put, Axis, LinearSearch, Method, RampSettings, Scenario, ScenarioKind, Sweep, SweepError,
    DEFAULT_DISTURBANCE, DEFAULT_PRESET, DEFAULT_THRESHOLD, MAX_NAME_LEN, MAX_VARIANTS, RAMP_KEYS,
};
use crate::params::{self, Kind, Params, P};
use crate::presets;
use std::ops::Range;
use std::path::Path;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// The top-level keys.
const TOP_KEYS: &[&str] = &[
    "name", "preset", "set", "scenario", "sampling", "axis", "map",
];
/// The `[scenario]` keys of every kind, in the order the foreign-key check tries them.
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

/// Registry keys as the file names them, each with the span of its key.
type KeySpans = Vec<(P, Range<usize>)>;
/// `scenario.speed` as given [m/s], with the span of its value.
type GivenSpeed = Option<(f64, Range<usize>)>;

impl Sweep {
    /// Parses and validates sweep-file text; `path` is only used in errors and kept in
    /// [`Sweep::path`].
    pub fn parse(text: &str, path: &Path) -> Result<Sweep, SweepError> {
        let cx = Ctx { text, path };
        let doc = cx.parse_toml()?;
        let doc = doc.get_ref();
        cx.check_keys(doc, TOP_KEYS, "", "at the top level")?;
        let name = cx.parse_name(doc)?;
        let (preset, mut base) = cx.parse_preset(doc)?;
        let (set, set_keys) = cx.parse_set(doc, &mut base)?;

        let st = ScenarioTable::find(&cx, doc)?;
        let (mut scenario, given_speed) = st.parse_scenario()?;
        let sampling = match doc.get("sampling") {
            None => None,
            Some(v) => Some(parse_sampling(&cx, v, doc.get("axis").is_some())?),
        };
        let specs = parse_axes(&cx, doc.get("axis"), &set_keys, sampling.is_some())?;
        scenario.speed = st.resolve_speed(&scenario, given_speed, &specs, &mut base)?;
        cx.check_size(&specs, sampling.as_ref())?;
        let spans: Vec<(Range<usize>, Range<usize>)> = specs
            .iter()
            .map(|s| (s.header.clone(), s.key_span.clone()))
            .collect();
        let axes: Vec<Axis> = specs.into_iter().map(AxisSpec::build).collect();

        cx.check_tangent_track(&scenario, &set_keys, &spans, &axes, &mut base)?;
        st.check_curve(scenario.kind, &base, &axes)?;
        cx.check_base(doc, &preset, &base, &set_keys, &axes)?;
        st.check_divergence_bound(&scenario, &base, &axes)?;
        let maps = super::map::parse_maps(
            &cx,
            doc.get("map"),
            scenario.kind,
            &axes,
            sampling.is_some(),
        )?;

        let sweep = Sweep {
            path: path.to_path_buf(),
            text: text.to_string(),
            name,
            preset,
            base,
            set,
            scenario,
            axes,
            sampling,
            maps,
        };
        cx.check_grid(&sweep, &spans)?;
        Ok(sweep)
    }
}

impl<'a> Ctx<'a> {
    /// The TOML document; a syntax error names its position.
    fn parse_toml(&self) -> Result<Spanned<DeTable<'a>>, SweepError> {
        DeTable::parse(self.text).map_err(|e| {
            self.err(
                e.span(),
                "",
                format!("TOML syntax error: {}", e.message()),
                "correct the TOML at this position (values with units are quoted strings, e.g. speed = \"120 km/h\")",
            )
        })
    }

    /// `name`: required, non-empty, letters, digits, `-` and `_` only, at most
    /// [`MAX_NAME_LEN`] long. The fixes suggest the file's stem (sanitized) or the name
    /// sanitized or cut.
    fn parse_name(&self, doc: &DeTable<'_>) -> Result<String, SweepError> {
        let stem = self
            .path
            .file_stem()
            .map(|s| sanitize(&s.to_string_lossy()))
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| "my-sweep".into());
        match doc.get("name") {
            None => Err(self.err(
                None,
                "name",
                "the sweep has no name",
                format!("add `name = \"{stem}\"` at the top of the file"),
            )),
            Some(v) => {
                let fix = format!("write e.g. name = \"{stem}\"");
                let s = self.string(v, "name", &fix)?;
                if s.is_empty() || sanitize(s) != s {
                    let good = Some(sanitize(s)).filter(|g| !g.is_empty()).unwrap_or(stem);
                    let good: String = good.chars().take(MAX_NAME_LEN).collect();
                    return Err(self.err(
                        Some(v.span()),
                        "name",
                        format!("name \"{s}\" must be non-empty and use only letters, digits, '-' and '_'"),
                        format!("write name = \"{good}\""),
                    ));
                }
                if s.len() > MAX_NAME_LEN {
                    let good: String = s.chars().take(MAX_NAME_LEN).collect();
                    return Err(self.err(
                        Some(v.span()),
                        "name",
                        format!(
                            "the name has {} characters, more than {MAX_NAME_LEN} (it names the result folder results/NAME)",
                            s.len()
                        ),
                        format!("write a shorter name, e.g. name = \"{good}\""),
                    ));
                }
                Ok(s.to_string())
            }
        }
    }

    /// `preset` (default [`DEFAULT_PRESET`]; an unknown name gets the closest one) and
    /// its parameters.
    fn parse_preset(&self, doc: &DeTable<'_>) -> Result<(String, Params), SweepError> {
        let preset = match doc.get("preset") {
            None => DEFAULT_PRESET.to_string(),
            Some(v) => {
                let list = presets::names().join(", ");
                let s = self.string(v, "preset", &format!("write one of: {list}"))?;
                if presets::find(s).is_none() {
                    let fix = match closest(s, &presets::names()) {
                        Some(n) => format!("did you mean preset = \"{n}\"? presets: {list}"),
                        None => format!("use one of: {list} (`railsweep presets` describes them)"),
                    };
                    return Err(self.err(
                        Some(v.span()),
                        "preset",
                        format!("unknown preset \"{s}\""),
                        fix,
                    ));
                }
                s.to_string()
            }
        };
        let base = presets::params(&preset).map_err(|e| {
            self.err(
                doc.get("preset").map(|v| v.span()),
                "preset",
                e.to_string(),
                "",
            )
        })?;
        Ok((preset, base))
    }

    /// `[set]`: each override, in file order, applied to `base`. Returns the entries as
    /// written (key, value text) and the keys with their spans. Refuses an unknown key
    /// (with the closest one), the speed (the scenario's), a key set twice, and a bad
    /// value ([`Ctx::param_value`]).
    fn parse_set(
        &self,
        doc: &DeTable<'_>,
        base: &mut Params,
    ) -> Result<(Vec<(String, String)>, KeySpans), SweepError> {
        let mut set = Vec::new();
        let mut set_keys: KeySpans = Vec::new();
        if let Some(v) = doc.get("set") {
            let t = self.table(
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
                    self.err(
                        Some(key_span.clone()),
                        &path,
                        format!("unknown parameter key `{key}`"),
                        fix,
                    )
                })?;
                if p == P::Speed {
                    return Err(self.err(
                        Some(key_span),
                        &path,
                        "the speed belongs to the scenario",
                        "move it to [scenario]: speed = \"120 km/h\" (or sweep it with an axis)",
                    ));
                }
                if let Some((_, first)) = set_keys.iter().find(|(q, _)| *q == p) {
                    return Err(self.err(
                        Some(key_span),
                        &path,
                        format!(
                            "`{key}` is set twice (first on line {})",
                            self.line_of(first)
                        ),
                        "keep one of them",
                    ));
                }
                let x = self.param_value(p, value, &path)?;
                put(base, p, x);
                let written = match value.get_ref() {
                    DeValue::String(s) => s.to_string(),
                    _ => self.text[value.span()].trim().to_string(),
                };
                set.push((key, written));
                set_keys.push((p, key_span));
            }
        }
        Ok((set, set_keys))
    }

    /// The size: with `[sampling]` of kind Sobol, at most
    /// [`crate::sampling::SOBOL_MAX_DIMS`] axes; on a grid, at most [`MAX_VARIANTS`]
    /// variants.
    fn check_size(
        &self,
        specs: &[AxisSpec],
        sampling: Option<&crate::sampling::Sampling>,
    ) -> Result<(), SweepError> {
        let total = specs
            .iter()
            .fold(1u128, |acc, s| acc.saturating_mul(s.len() as u128));
        if let Some(sm) = sampling {
            if specs.len() > crate::sampling::SOBOL_MAX_DIMS
                && sm.kind == crate::sampling::SamplingKind::Sobol
            {
                return Err(self.err(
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
            return Err(self.err(
                specs.first().map(|s| s.header.clone()),
                "axis",
                format!("the axes give {dims} = {total} variants, more than the limit of {MAX_VARIANTS}"),
                "split the sweep into several files (e.g. one per value of the first axis) or use fewer steps",
            ));
        }
        Ok(())
    }

    /// The tangent-track rule. `self_centering` is a return to the centre on tangent,
    /// smooth track (Wu et al. 2014 Fig. 6): a preset's curve or irregularity is
    /// switched off in `base`, and asking for one in the file (`[set]` with a non-zero
    /// value, or an axis; `spans` are the axes' header and key spans) is refused. So
    /// does `critical_speed`'s ramp (its speed falls, and the distance run is not
    /// integrated: physics::vehicle::Ramp).
    fn check_tangent_track(
        &self,
        scenario: &Scenario,
        set_keys: &[(P, Range<usize>)],
        spans: &[(Range<usize>, Range<usize>)],
        axes: &[Axis],
        base: &mut Params,
    ) -> Result<(), SweepError> {
        let kind = scenario.kind;
        let ramp_run = kind == ScenarioKind::CriticalSpeed && scenario.method == Method::Ramp;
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
                            .zip(axes)
                            .find(|(_, a)| a.key == key)
                            .map(|((_, k), _)| (k.clone(), "axis.key".to_string()))
                    });
                if let Some((span, at)) = given {
                    return Err(self.err(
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
                put(base, key, 0.0);
            }
        }
        Ok(())
    }

    /// The base consistency: the preset with `[set]` (and the scenario speed) must pass
    /// [`Params::validate`]; the error names the `[set]` key it mentions, else `[set]`.
    /// A failure that names a swept key is left to the grid scan ([`Ctx::check_grid`]):
    /// every variant overrides the base's value of that key.
    fn check_base(
        &self,
        doc: &DeTable<'_>,
        preset: &str,
        base: &Params,
        set_keys: &[(P, Range<usize>)],
        axes: &[Axis],
    ) -> Result<(), SweepError> {
        if let Err(e) = base.validate() {
            let msg = e.to_string();
            let names = |p: P| msg.contains(&format!("`{}`", p.key()));
            if !axes.iter().any(|a| names(a.key)) {
                let culprit = set_keys.iter().find(|(p, _)| names(*p));
                let (span, key) = match culprit {
                    Some((p, s)) => (Some(s.clone()), format!("set.{}", quote_key(p.key()))),
                    None => (doc.get("set").map(|v| v.span()), "set".to_string()),
                };
                return Err(self.err(
                    span,
                    &key,
                    format!(
                        "the base parameters (preset \"{preset}\" with [set]) are inconsistent: {msg}"
                    ),
                    "change the [set] values named above",
                ));
            }
        }
        Ok(())
    }

    /// The grid-point scan: the first variant (grid point, or sampled point) whose
    /// parameters are inconsistent is refused at the header of the axis its message
    /// names (else the first axis); `spans` are the axes' header and key spans.
    fn check_grid(
        &self,
        sweep: &Sweep,
        spans: &[(Range<usize>, Range<usize>)],
    ) -> Result<(), SweepError> {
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
            return Err(self.err(
                Some(spans[k].0.clone()),
                &format!("axis[{k}]"),
                format!("{which} ({at}) is inconsistent: {msg}"),
                format!(
                    "narrow axis[{k}] (`{}`) or change [set] {fix}",
                    sweep.axes[k].key.key()
                ),
            ));
        }
        Ok(())
    }
}

/// The `[scenario]` table being read, with the error context. An error about a key the
/// file leaves out points at the table (`span`).
struct ScenarioTable<'a> {
    cx: &'a Ctx<'a>,
    t: &'a DeTable<'a>,
    span: Range<usize>,
}

impl<'a> ScenarioTable<'a> {
    /// Finds `[scenario]` (required, a table) and checks its keys against every kind's.
    fn find(cx: &'a Ctx<'a>, doc: &'a DeTable<'a>) -> Result<ScenarioTable<'a>, SweepError> {
        let scenario_fix = "add\n[scenario]\nkind = \"stability_at_speed\"\nspeed = \"120 km/h\"";
        let sv = doc.get("scenario").ok_or_else(|| {
            cx.err(
                None,
                "scenario",
                "the sweep has no [scenario] (what to simulate)",
                scenario_fix,
            )
        })?;
        let t = cx.table(sv, "scenario", scenario_fix)?;
        cx.check_keys(t, SCENARIO_KEYS, "scenario.", "in [scenario]")?;
        Ok(ScenarioTable {
            cx,
            t,
            span: sv.span(),
        })
    }

    /// The value of `key`, if given.
    fn get(&self, key: &str) -> Option<&'a Val<'a>> {
        self.t.get(key)
    }

    /// Where an error about `key` points: its value, or the table when it is not given.
    fn at(&self, key: &str) -> Option<Range<usize>> {
        self.get(key).map(|v| v.span()).or(Some(self.span.clone()))
    }

    /// A quantity `scenario.KEY`, if given ([`Ctx::quantity`]).
    #[allow(clippy::too_many_arguments)]
    fn quantity(
        &self,
        key: &str,
        unit: &str,
        min: f64,
        max: f64,
        min_exclusive: bool,
        example: &str,
    ) -> Result<Option<f64>, SweepError> {
        match self.get(key) {
            Some(v) => Ok(Some(self.cx.quantity(
                v,
                &format!("scenario.{key}"),
                unit,
                min,
                max,
                min_exclusive,
                example,
            )?)),
            None => Ok(None),
        }
    }

    /// Reads the whole table, step by step. The returned scenario's `speed` is not yet
    /// known (NaN; [`ScenarioTable::resolve_speed`] gives it, once the axes are read);
    /// `scenario.speed` as given, with its span, comes beside it.
    fn parse_scenario(&self) -> Result<(Scenario, GivenSpeed), SweepError> {
        let kind = self.parse_kind()?;
        self.check_foreign_keys(kind)?;
        let method = self.parse_method()?;
        self.check_method_keys(kind, method)?;
        let ramp = self.parse_ramp()?;
        let search = self.parse_search(kind, method, &ramp)?;
        let speed_tolerance = self.parse_speed_tolerance(kind, method, &search)?;
        let speed = match self.get("speed") {
            Some(v) => Some((
                self.cx.param_value(P::Speed, v, "scenario.speed")?,
                v.span(),
            )),
            None => None,
        };
        let (duration, steps) = self.parse_run_length(kind)?;
        let (disturbance, threshold) = self.parse_disturbance_threshold(kind, method)?;
        let growth_tolerance = self
            .quantity("growth_tolerance", "1/s", 0.0, 10.0, false, "0.01 1/s")?
            .unwrap_or(crate::verdict::DEFAULT_GROWTH_TOLERANCE);
        let scenario = Scenario {
            kind,
            speed: f64::NAN,
            steps,
            duration,
            disturbance,
            threshold,
            growth_tolerance,
            search,
            speed_tolerance,
            method,
            ramp,
        };
        Ok((scenario, speed))
    }

    /// `kind`: required, one of [`ScenarioKind::ALL`] (an unknown name gets the
    /// closest one).
    fn parse_kind(&self) -> Result<ScenarioKind, SweepError> {
        let cx = self.cx;
        let kinds = ScenarioKind::ALL
            .iter()
            .map(|k| format!("\"{}\"", k.name()))
            .collect::<Vec<_>>()
            .join(", ");
        match self.get("kind") {
            None => Err(cx.err(
                Some(self.span.clone()),
                "scenario.kind",
                "[scenario] has no `kind`",
                format!("add kind = one of {kinds}"),
            )),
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
                })
            }
        }
    }

    /// The foreign-key check: a key of another scenario kind (in the order of
    /// `SCENARIO_KEYS`) is refused, naming the kinds it belongs to.
    fn check_foreign_keys(&self, kind: ScenarioKind) -> Result<(), SweepError> {
        let theirs = kind.keys();
        for key in SCENARIO_KEYS
            .iter()
            .filter(|k| **k != "kind" && !theirs.contains(k))
        {
            if let Some(v) = self.get(key) {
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
                return Err(self.cx.err(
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
        Ok(())
    }

    /// `method` (critical-speed only): `bisection` (the default) or `ramp`.
    fn parse_method(&self) -> Result<Method, SweepError> {
        let cx = self.cx;
        Ok(match self.get("method") {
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
        })
    }

    /// For `critical_speed`, the keys of the other method are refused: the ramp's with
    /// the bisection, the bisection's and the run length with the ramp.
    fn check_method_keys(&self, kind: ScenarioKind, method: Method) -> Result<(), SweepError> {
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
            if let Some((key, v)) = foreign.iter().find_map(|k| self.get(k).map(|v| (k, v))) {
                return Err(self.cx.err(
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
        Ok(())
    }

    /// The ramp settings `from_speed`, `to_speed`, `ramp_rate`, `hold` (defaults:
    /// [`RampSettings::default`]); the ramp must fall (`to_speed` < `from_speed`).
    fn parse_ramp(&self) -> Result<RampSettings, SweepError> {
        let speed_max = speed_max();
        let mut ramp = RampSettings::default();
        for (key, slot, unit, example) in [
            ("from_speed", &mut ramp.from_speed, "m/s", "250 km/h"),
            ("to_speed", &mut ramp.to_speed, "m/s", "18 km/h"),
            ("ramp_rate", &mut ramp.rate, "m/s^2", "5 km/h/s"),
        ] {
            if let Some(x) = self.quantity(key, unit, 0.0, speed_max, true, example)? {
                *slot = x;
            }
        }
        if let Some(x) = self.quantity("hold", "s", 0.0, 1.0e4, false, "2 s")? {
            ramp.hold = x;
        }
        if ramp.to_speed >= ramp.from_speed {
            let v = self
                .get("to_speed")
                .or(self.get("from_speed"))
                .map(|v| v.span());
            return Err(self.cx.err(
                v.or(Some(self.span.clone())),
                "scenario.to_speed",
                format!(
                    "the ramp does not fall: to_speed = {} m/s is not below from_speed = {} m/s",
                    ramp.to_speed, ramp.from_speed
                ),
                "give to_speed below from_speed, e.g. from_speed = \"250 km/h\", to_speed = \"18 km/h\"",
            ));
        }
        Ok(ramp)
    }

    /// The linear search range `search_from`, `search_to`, `scan_step` (defaults:
    /// [`LinearSearch::default`], from
    /// [`crate::scenario::critical_speed::DEFAULT_SEARCH_FROM`] for `critical_speed`;
    /// the ramp's range with the ramp method). The range must not be empty and the step
    /// not wider than it.
    fn parse_search(
        &self,
        kind: ScenarioKind,
        method: Method,
        ramp: &RampSettings,
    ) -> Result<LinearSearch, SweepError> {
        let speed_max = speed_max();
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
            if let Some(x) = self.quantity(key, "m/s", 0.0, speed_max, true, example)? {
                *slot = x;
            }
        }
        if method == Method::Ramp {
            // V_A is searched over the ramp's range.
            search.from = ramp.to_speed;
            search.to = ramp.from_speed;
        }
        if search.to <= search.from {
            let v = self
                .get("search_to")
                .or(self.get("search_from"))
                .map(|v| v.span());
            return Err(self.cx.err(
                v.or(Some(self.span.clone())),
                "scenario.search_to",
                format!(
                    "the search range is empty: search_to = {} m/s is not above search_from = {} m/s",
                    search.to, search.from
                ),
                "give search_to above search_from, e.g. search_from = \"10 km/h\", search_to = \"540 km/h\"",
            ));
        }
        if search.step > search.to - search.from {
            return Err(self.cx.err(
                self.at("scan_step"),
                "scenario.scan_step",
                format!(
                    "scan_step = {} m/s is wider than the search range {} to {} m/s",
                    search.step, search.from, search.to
                ),
                "use a scan step a fraction of the range, e.g. scan_step = \"18 km/h\"",
            ));
        }
        Ok(search)
    }

    /// `speed_tolerance` (default
    /// [`crate::scenario::critical_speed::DEFAULT_SPEED_TOLERANCE`]); the bisection's
    /// must be narrower than the search range.
    fn parse_speed_tolerance(
        &self,
        kind: ScenarioKind,
        method: Method,
        search: &LinearSearch,
    ) -> Result<f64, SweepError> {
        let speed_tolerance = self
            .quantity("speed_tolerance", "m/s", 0.0, speed_max(), true, "0.5 km/h")?
            .unwrap_or(crate::scenario::critical_speed::DEFAULT_SPEED_TOLERANCE);
        if kind == ScenarioKind::CriticalSpeed
            && method == Method::Bisection
            && speed_tolerance >= search.to - search.from
        {
            return Err(self.cx.err(
                self.at("speed_tolerance"),
                "scenario.speed_tolerance",
                format!(
                    "speed_tolerance = {speed_tolerance} m/s is as wide as the search range {} to {} m/s: the bisection would not run",
                    search.from, search.to
                ),
                "use a tolerance a small fraction of the range, e.g. speed_tolerance = \"0.5 km/h\"",
            ));
        }
        Ok(speed_tolerance)
    }

    /// The run length: `duration` or `steps`, not both (neither: derived later;
    /// `self_centering` defaults to
    /// [`crate::scenario::self_centering::DEFAULT_DURATION`]).
    fn parse_run_length(
        &self,
        kind: ScenarioKind,
    ) -> Result<(Option<f64>, Option<u32>), SweepError> {
        let cx = self.cx;
        let duration = match self.quantity("duration", "s", 0.0, 1.0e6, true, "1 s")? {
            Some(d) => Some(d),
            None if kind == ScenarioKind::SelfCentering && self.get("steps").is_none() => {
                Some(crate::scenario::self_centering::DEFAULT_DURATION)
            }
            None => None,
        };
        let steps = match self.get("steps") {
            Some(v) => Some(cx.count(v, "scenario.steps", u32::MAX as u64)? as u32),
            None => None,
        };
        if let (Some(_), Some(v)) = (duration, self.get("steps")) {
            return Err(cx.err(
                Some(v.span()),
                "scenario.steps",
                "[scenario] gives both `duration` and `steps`",
                "keep one: duration (simulated time) or steps (solver steps)",
            ));
        }
        Ok((duration, steps))
    }

    /// `disturbance` and `threshold`, with the defaults of the kind and method; a
    /// `self_centering` run must start outside its centre band.
    fn parse_disturbance_threshold(
        &self,
        kind: ScenarioKind,
        method: Method,
    ) -> Result<(f64, f64), SweepError> {
        let disturbance = match self.quantity("disturbance", "m", 0.0, 0.1, false, "5 mm")? {
            Some(x) => x,
            // A curving run starts centred: the curve is the excitation.
            None if kind == ScenarioKind::Curving => 0.0,
            // Seed 002's ramp: 4.5 mm of the leading wheelset.
            None if method == Method::Ramp => crate::scenario::critical_speed::RAMP_DISTURBANCE,
            None => DEFAULT_DISTURBANCE,
        };
        let threshold = match self.quantity("threshold", "m", 0.0, 1.0, true, "3 mm")? {
            Some(x) => x,
            None if kind == ScenarioKind::SelfCentering => {
                crate::scenario::self_centering::DEFAULT_THRESHOLD
            }
            // Seed 002: hunting has stopped once the amplitude stays below 2 mm.
            None if method == Method::Ramp => crate::scenario::critical_speed::RAMP_THRESHOLD,
            None => DEFAULT_THRESHOLD,
        };
        if kind == ScenarioKind::SelfCentering && disturbance.abs() <= threshold {
            return Err(self.cx.err(
                self.get("disturbance").or(self.get("threshold")).map(|v| v.span()).or(Some(self.span.clone())),
                "scenario.disturbance",
                format!(
                    "the disturbance {disturbance} m is inside the centre band +-threshold = {threshold} m: the vehicle would start centred"
                ),
                "give a disturbance above the threshold, e.g. disturbance = \"5 mm\" with threshold = \"0.5 mm\"",
            ));
        }
        Ok((disturbance, threshold))
    }

    /// The speed, from `scenario.speed` (`given`) or from a `speed` axis, not both
    /// (`critical_speed` takes neither; the kinds that need a speed refuse none). A
    /// speed that is not an axis is put in `base`: the scenario's, `self_centering`'s
    /// default, or the lowest speed `critical_speed` searches.
    fn resolve_speed(
        &self,
        scenario: &Scenario,
        given: GivenSpeed,
        specs: &[AxisSpec],
        base: &mut Params,
    ) -> Result<f64, SweepError> {
        let cx = self.cx;
        let kind = scenario.kind;
        let speed_axis = specs.iter().find(|s| s.key == P::Speed);
        Ok(match (given, speed_axis) {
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
                put(base, P::Speed, v);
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
                    Some(self.span.clone()),
                    "scenario.speed",
                    format!("scenario kind \"{}\" needs a speed", kind.name()),
                    "add speed = \"120 km/h\" to [scenario] (numbers are m/s), or sweep `speed` with an axis",
                ))
            }
            (None, None) if kind == ScenarioKind::SelfCentering => {
                let v = crate::scenario::self_centering::DEFAULT_SPEED;
                put(base, P::Speed, v);
                v
            }
            (None, None) if kind == ScenarioKind::CriticalSpeed => {
                // Every check of a variant (time step, run length) is made at the lowest
                // speed searched, the most demanding one.
                put(base, P::Speed, scenario.search.from);
                scenario.search.from
            }
            (None, None) => base.get(P::Speed),
        })
    }

    /// Curving needs a curve: a radius in `[set]` (or the preset) or on an axis.
    fn check_curve(
        &self,
        kind: ScenarioKind,
        base: &Params,
        axes: &[Axis],
    ) -> Result<(), SweepError> {
        if kind == ScenarioKind::Curving
            && base.get(P::TrackRadius) == 0.0
            && !axes.iter().any(|a| a.key == P::TrackRadius)
        {
            return Err(self.cx.err(
                Some(self.span.clone()),
                "set.\"track.radius\"",
                "scenario kind \"curving\" runs through a curve, but the track is tangent (track.radius = 0)",
                "add to [set]: \"track.radius\" = \"300 m\", \"track.curve_length\" = \"100 m\", \"track.entry_transition\" = \"50 m\", \"track.exit_transition\" = \"50 m\" (and \"track.cant\"), or sweep track.radius",
            ));
        }
        Ok(())
    }

    /// The divergence bound: a time-domain scenario's disturbance and threshold must be
    /// inside `solver.max_lateral` (each variant is checked again before a run, where
    /// `solver.max_lateral` is swept).
    fn check_divergence_bound(
        &self,
        scenario: &Scenario,
        base: &Params,
        axes: &[Axis],
    ) -> Result<(), SweepError> {
        if scenario.kind.time_domain() && !axes.iter().any(|a| a.key == P::MaxLateral) {
            let bound = base.get(P::MaxLateral);
            for (key, x) in [
                ("disturbance", scenario.disturbance),
                ("threshold", scenario.threshold),
            ] {
                if x.abs() >= bound {
                    return Err(self.cx.err(
                        self.at(key),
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
        Ok(())
    }
}

/// The largest speed a registry `speed` takes [m/s]: the bound of every speed setting.
fn speed_max() -> f64 {
    match P::Speed.spec().kind {
        Kind::Real { max, .. } => max,
        _ => unreachable!("speed is a real parameter"),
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
