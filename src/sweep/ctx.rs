//! The error context of the sweep-file reader: positions, the `SweepError` builder, and
//! the readers of single values (parameters, quantities with units, counts, strings,
//! tables) with their messages and fixes.

use super::SweepError;
use crate::params::{self, Kind, ParamError, P};
use crate::units;
use std::ops::Range;
use std::path::Path;
use toml::de::{DeString, DeTable, DeValue};
use toml::Spanned;

/// A TOML value with its span in the file.
pub(super) type Val<'i> = Spanned<DeValue<'i>>;
/// A TOML key with its span in the file.
type Key<'i> = Spanned<DeString<'i>>;

/// Source text and file name, for locating errors.
pub(super) struct Ctx<'a> {
    /// The file's text.
    pub(super) text: &'a str,
    /// The file, as named in errors.
    pub(super) path: &'a Path,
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

    /// An error at `span` (none: the file as a whole) on key path `key` (empty: none),
    /// with `fix` (empty: none).
    pub(super) fn err(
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

    /// 1-based line of the start of `span`.
    pub(super) fn line_of(&self, span: &Range<usize>) -> usize {
        self.line_col(span.start).0
    }

    /// Rejects keys of `table` not in `known`, suggesting the closest one.
    pub(super) fn check_keys(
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
    pub(super) fn param_value(&self, p: P, v: &Val<'_>, path: &str) -> Result<f64, SweepError> {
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
    pub(super) fn quantity(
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
    pub(super) fn count(&self, v: &Val<'_>, path: &str, max: u64) -> Result<u64, SweepError> {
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

    /// A string value; otherwise an error with `fix`.
    pub(super) fn string<'v>(
        &self,
        v: &'v Val<'_>,
        path: &str,
        fix: &str,
    ) -> Result<&'v str, SweepError> {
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

    /// A table value; otherwise an error with `fix`.
    pub(super) fn table<'v, 'i>(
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
pub(super) fn number(v: &DeValue<'_>) -> Option<f64> {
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

/// `type_str` with its indefinite article (`a string`, `an integer`).
pub(super) fn article(type_str: &str) -> String {
    let a = if type_str.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{a} {type_str}")
}

/// A key as it would appear in a TOML key path.
pub(super) fn quote_key(k: &str) -> String {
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
pub(super) fn closest<'k>(name: &str, known: &[&'k str]) -> Option<&'k str> {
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
pub(super) fn listing(p: P) -> String {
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

/// The fix for a rejected value of parameter `p`.
fn param_fix(p: P, e: &ParamError) -> String {
    match e {
        ParamError::OutOfRange { range, .. } => {
            format!("use a value in {}", range.trim_end_matches(" 1"))
        }
        _ => format!("write {}", example(p)),
    }
}
