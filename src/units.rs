//! Physical quantities with units.
//!
//! Every model parameter has an SI unit written as a string (`"m"`, `"N/m"`,
//! `"N*m*s/rad"`, `"1"` ...). Users type values with units on the command line
//! and in TOML sweep files (`"80 km/h"`, `"5mm"`, `"60 kNm/rad"`); this module
//! parses them and converts them to SI.
//!
//! # Grammar
//!
//! ```text
//! quantity := number [whitespace] [unit]
//! number   := Rust f64 syntax: [+-] digits [. digits] [(e|E) [+-] digits]
//! unit     := term (op term)*
//! op       := "*" | "·" | "⋅" | "×" | "/"        (whitespace around ops is fine)
//! term     := atom [ "^" [+-] integer ] | atom ("²" | "³")
//! atom     := "1" | [prefix] base | alias | concatenation
//! ```
//!
//! * **The `/` rule:** every term after the *first* `/` is in the denominator,
//!   whatever operator follows. So `N*m*s/rad` is N·m·s per rad, `a/b/c` is
//!   a/(b·c) and `a/b*c` is also a/(b·c). Parentheses are not supported (and not
//!   needed). `.` is *not* a multiplication sign (ambiguous with a decimal point).
//! * Bases: `m`, `g` (so `kg` = k + g), `t` (tonne), `s`, `min`, `h`, `N`, `Pa`,
//!   `J`, `W`, `Hz`, `rad`, `deg` / `°`, `%` (0.01), `1` (dimensionless).
//! * Prefixes: `k M G m u µ μ n` on `m g s N Pa J W Hz rad`, `c` on `m` only,
//!   `k M G` on `t`; none on `min h deg % 1`.
//! * Aliases: `kmh`, `kph`, `kmph` (km/h), `mph`, `rpm`.
//! * Concatenations such as `Nm`, `kNm`, `kNms`, `Ns`, `kWh`: an atom is first
//!   read as a single (prefixed) unit, so `ms` is a millisecond and `mm` a
//!   millimetre; only if that fails is it split into units, where only the
//!   first piece may carry a prefix and no base unit may repeat. Readings that
//!   are still ambiguous (`mNs`: mN·s or m·N·s?) are rejected, as is a power on
//!   a concatenation (`kNm^2`).
//! * Powers bind to the prefixed unit: `km^2` = 1e6 m².
//! * `rad` is dimensionless, as in SI, so `N*m/rad` has the dimension of `N*m`;
//!   error messages still name it a torsional stiffness.
//! * Plain numbers have no unit: they are in whatever SI unit the parameter has.
//! * Values must be finite; digit grouping (`3,575`, `3 575`) is rejected.

use std::fmt;
use std::str::FromStr;

/// Dimension as exponents of the SI base units kg, m, s (rad is dimensionless, as in SI).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Dim {
    /// Exponent of the kilogram.
    pub kg: i8,
    /// Exponent of the metre.
    pub m: i8,
    /// Exponent of the second.
    pub s: i8,
}

impl Dim {
    /// Dimensionless (also angles: rad is dimensionless).
    pub const NONE: Dim = Dim::new(0, 0, 0);
    /// Length (m).
    pub const LENGTH: Dim = Dim::new(0, 1, 0);
    /// Mass (kg).
    pub const MASS: Dim = Dim::new(1, 0, 0);
    /// Time (s).
    pub const TIME: Dim = Dim::new(0, 0, 1);
    /// Speed (m/s).
    pub const SPEED: Dim = Dim::new(0, 1, -1);
    /// Force (N).
    pub const FORCE: Dim = Dim::new(1, 1, -2);
    /// Linear stiffness (N/m).
    pub const STIFFNESS: Dim = Dim::new(1, 0, -2);
    /// Linear damping (N*s/m).
    pub const DAMPING: Dim = Dim::new(1, 0, -1);
    /// Torque (N*m), also torsional stiffness (N*m/rad) and energy (J).
    pub const TORQUE: Dim = Dim::new(1, 2, -2);
    /// Pressure, stress, elastic modulus (Pa).
    pub const PRESSURE: Dim = Dim::new(1, -1, -2);

    /// Builds a dimension from the exponents of kg, m and s.
    pub const fn new(kg: i8, m: i8, s: i8) -> Dim {
        Dim { kg, m, s }
    }

    /// A human name for the dimension ("length", "force", "stiffness", ...)
    /// when known. Since rad is dimensionless, N*m/rad has the dimension of a
    /// torque and is named "torque" here; [`quantity_name`] looks at the unit
    /// text and says "torsional stiffness".
    pub fn name(&self) -> Option<&'static str> {
        Some(match (self.kg, self.m, self.s) {
            (0, 0, 0) => "dimensionless quantity",
            (0, 1, 0) => "length",
            (1, 0, 0) => "mass",
            (0, 0, 1) => "time",
            (0, 0, -1) => "frequency",
            (0, 1, -1) => "speed",
            (0, 1, -2) => "acceleration",
            (1, 1, -2) => "force",
            (1, 0, -2) => "stiffness",
            (1, 0, -1) => "damping",
            (1, 2, -2) => "torque",
            (1, 2, -1) => "angular momentum",
            (1, -1, -2) => "pressure",
            (1, 2, -3) => "power",
            (1, 2, 0) => "moment of inertia",
            (1, 1, -1) => "momentum",
            (0, -1, 0) => "curvature",
            (0, 2, 0) => "area",
            (0, 3, 0) => "volume",
            (1, -3, 0) => "density",
            (1, -1, 0) => "mass per length",
            _ => return None,
        })
    }

    fn checked_mul(self, o: Dim) -> Option<Dim> {
        Some(Dim::new(
            self.kg.checked_add(o.kg)?,
            self.m.checked_add(o.m)?,
            self.s.checked_add(o.s)?,
        ))
    }

    fn checked_pow(self, p: i8) -> Option<Dim> {
        Some(Dim::new(
            self.kg.checked_mul(p)?,
            self.m.checked_mul(p)?,
            self.s.checked_mul(p)?,
        ))
    }
}

fn push_factor(out: &mut Vec<String>, name: &str, exp: i16) {
    match exp.unsigned_abs() {
        0 => {}
        1 => out.push(name.to_string()),
        e => out.push(format!("{name}^{e}")),
    }
}

fn join_fraction(num: &[String], den: &[String]) -> String {
    let mut s = if num.is_empty() {
        "1".to_string()
    } else {
        num.join("*")
    };
    for d in den {
        s.push('/');
        s.push_str(d);
    }
    s
}

impl fmt::Display for Dim {
    /// Canonical SI spelling, parseable by [`parse_unit`]: derived names where
    /// readable ("N", "N/m", "N*s/m", "N*m", "N*m*s", "Pa", "W"), else base
    /// units ("kg*m^2", "m/s^2", "1/m"); "1" when dimensionless. Several
    /// denominator factors are written `a/b/c`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.kg, self.m, self.s) {
            (0, 0, 0) => return f.write_str("1"),
            (1, -1, -2) => return f.write_str("Pa"),
            (1, 2, -3) => return f.write_str("W"),
            _ => {}
        }
        let (mut num, mut den) = (Vec::new(), Vec::new());
        if self.kg == 1 && (self.s == -1 || self.s == -2) {
            // Newton form: kg*m*s^-2 = N, so kg*m^a*s^b = N*m^(a-1)*s^(b+2).
            num.push("N".to_string());
            let m = i16::from(self.m) - 1;
            let s = i16::from(self.s) + 2;
            if m > 0 {
                push_factor(&mut num, "m", m);
            }
            push_factor(&mut num, "s", s);
            if m < 0 {
                push_factor(&mut den, "m", m);
            }
        } else {
            for (name, e) in [("kg", self.kg), ("m", self.m), ("s", self.s)] {
                push_factor(if e > 0 { &mut num } else { &mut den }, name, e.into());
            }
        }
        f.write_str(&join_fraction(&num, &den))
    }
}

/// A parsed unit expression: multiply a number in this unit by `factor` to get SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// Multiply a number in this unit by this to get SI.
    pub factor: f64,
    /// Dimension of the unit.
    pub dim: Dim,
}

impl Unit {
    /// Converts `value` in this unit to SI.
    pub fn to_si(&self, value: f64) -> f64 {
        value * self.factor
    }

    /// Converts an SI `value` to this unit.
    pub fn from_si(&self, value: f64) -> f64 {
        value / self.factor
    }
}

impl FromStr for Unit {
    type Err = UnitError;

    /// Same as [`parse_unit`].
    fn from_str(s: &str) -> Result<Unit, UnitError> {
        parse_unit(s)
    }
}

/// Errors from parsing units and quantities.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UnitError {
    /// Nothing to parse.
    #[error("empty value: expected a number with an optional unit, e.g. \"5 mm\" or \"80 km/h\"")]
    Empty,
    /// The text does not start with a number.
    #[error("\"{text}\" is not a number (expected a number with an optional unit, e.g. \"5 mm\", \"80 km/h\" or \"1.2e7 N/m\")")]
    BadNumber {
        /// The offending text.
        text: String,
    },
    /// A thousands separator or decimal comma, e.g. "3,575 kg".
    #[error("\"{text}\": digit grouping is not allowed in numbers (write 3575, not 3,575 or 3 575; use '.' as the decimal point)")]
    Grouping {
        /// The offending text.
        text: String,
    },
    /// The number (or the number times the unit factor) is infinite or NaN.
    #[error("\"{text}\" is not a finite number")]
    NotFinite {
        /// The offending text.
        text: String,
    },
    /// A unit name that is not known.
    #[error("unknown unit \"{unit}\"{}", suggestion_suffix(.suggestion))]
    UnknownUnit {
        /// The unknown unit name.
        unit: String,
        /// The closest known unit, if any is close.
        suggestion: Option<String>,
    },
    /// A malformed unit expression (syntax, ambiguity, overflow).
    #[error("invalid unit \"{unit}\": {reason}")]
    BadUnit {
        /// The unit expression (or the part of it at fault).
        unit: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The value has a unit of another dimension than the parameter's.
    #[error("{}", mismatch_message(.text, .got, .want, .want_unit))]
    Mismatch {
        /// The value as typed.
        text: String,
        /// The dimension of the value.
        got: Dim,
        /// The dimension the parameter takes.
        want: Dim,
        /// The parameter's unit as written, e.g. "N*m/rad".
        want_unit: String,
    },
}

const KNOWN_UNITS: &str =
    "m, g, t, s, min, h, N, Pa, J, W, Hz, rad, deg, %, km/h, with prefixes k M G m u n (c for cm)";

fn suggestion_suffix(s: &Option<String>) -> String {
    match s {
        Some(s) => format!(" (did you mean \"{s}\"?)"),
        None => format!(" (known units: {KNOWN_UNITS})"),
    }
}

fn article(word: &str) -> &'static str {
    match word.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => "an",
        _ => "a",
    }
}

fn mismatch_message(text: &str, got: &Dim, want: &Dim, want_unit: &str) -> String {
    let (got, want) = (*got, *want);
    let got_angle = split_number(text.trim())
        .and_then(|end| parse_unit_q(&text.trim()[end..]).ok())
        .map_or(0, |q| q.angle);
    let got_canon = canonical(got, got_angle);
    let got_part = match describe(got, got_angle) {
        Some(n) => format!("is {} {n} ({got_canon})", article(n)),
        None => format!("has unit {got_canon}"),
    };
    let want_angle = parse_unit_q(want_unit).map_or(0, |q| q.angle);
    let want_part = match describe(want, want_angle) {
        Some(n) => format!("{} {n} ({want_unit})", article(n)),
        None => format!("a value in {want_unit} ({want})"),
    };
    format!("\"{text}\" {got_part}, but this parameter takes {want_part}")
}

/// Name of a dimension, taking the angle exponent of the unit text into account.
fn describe(dim: Dim, angle: i8) -> Option<&'static str> {
    let special = match (angle, dim.kg, dim.m, dim.s) {
        (-1, 1, 2, -2) => Some("torsional stiffness"),
        (-1, 1, 2, -1) => Some("torsional damping"),
        (1, 0, 0, 0) => Some("angle"),
        (1, 0, 0, -1) => Some("angular velocity"),
        (1, 0, 0, -2) => Some("angular acceleration"),
        _ => None,
    };
    special.or_else(|| dim.name())
}

/// Canonical spelling of a dimension with an angle exponent ("N*m/rad", "rad/s").
fn canonical(dim: Dim, angle: i8) -> String {
    let base = dim.to_string();
    match angle {
        1 if base == "1" => "rad".to_string(),
        1 if base.starts_with("1/") => format!("rad{}", &base[1..]),
        -1 => format!("{base}/rad"),
        _ => base,
    }
}

/// The name of the quantity a unit expression measures, e.g. "torsional
/// stiffness" for "N*m/rad", "length" for "mm", "angle" for "deg"; `None` when
/// the unit does not parse or has no known name.
pub fn quantity_name(unit: &str) -> Option<&'static str> {
    let q = parse_unit_q(unit).ok()?;
    describe(q.dim, q.angle)
}

/// Internal quantity: factor, dimension, and the exponent of rad (for names only).
#[derive(Clone, Copy, Debug)]
struct Q {
    factor: f64,
    dim: Dim,
    angle: i8,
}

impl Q {
    const ONE: Q = Q {
        factor: 1.0,
        dim: Dim::NONE,
        angle: 0,
    };

    fn mul(self, o: Q) -> Option<Q> {
        Some(Q {
            factor: self.factor * o.factor,
            dim: self.dim.checked_mul(o.dim)?,
            angle: self.angle.checked_add(o.angle)?,
        })
    }

    fn pow(self, p: i8) -> Option<Q> {
        Some(Q {
            factor: self.factor.powi(p as i32),
            dim: self.dim.checked_pow(p)?,
            angle: self.angle.checked_mul(p)?,
        })
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Prefixes {
    None,
    /// k M G m u µ μ n
    Si,
    /// Si plus c
    SiCenti,
    /// k M G
    Large,
}

struct Base {
    name: &'static str,
    factor: f64,
    dim: Dim,
    angle: i8,
    prefixes: Prefixes,
    /// May appear in a concatenation like "kNms".
    joinable: bool,
}

const fn base(
    name: &'static str,
    factor: f64,
    dim: Dim,
    angle: i8,
    prefixes: Prefixes,
    joinable: bool,
) -> Base {
    Base {
        name,
        factor,
        dim,
        angle,
        prefixes,
        joinable,
    }
}

const BASES: &[Base] = &[
    base("m", 1.0, Dim::LENGTH, 0, Prefixes::SiCenti, true),
    base("g", 1e-3, Dim::MASS, 0, Prefixes::Si, true),
    base("t", 1e3, Dim::MASS, 0, Prefixes::Large, false),
    base("s", 1.0, Dim::TIME, 0, Prefixes::Si, true),
    base("min", 60.0, Dim::TIME, 0, Prefixes::None, false),
    base("h", 3600.0, Dim::TIME, 0, Prefixes::None, true),
    base("N", 1.0, Dim::FORCE, 0, Prefixes::Si, true),
    base("Pa", 1.0, Dim::PRESSURE, 0, Prefixes::Si, true),
    base("J", 1.0, Dim::TORQUE, 0, Prefixes::Si, true),
    base("W", 1.0, Dim::new(1, 2, -3), 0, Prefixes::Si, true),
    base("Hz", 1.0, Dim::new(0, 0, -1), 0, Prefixes::Si, false),
    base("rad", 1.0, Dim::NONE, 1, Prefixes::Si, true),
    base(
        "deg",
        std::f64::consts::PI / 180.0,
        Dim::NONE,
        1,
        Prefixes::None,
        false,
    ),
    base(
        "°",
        std::f64::consts::PI / 180.0,
        Dim::NONE,
        1,
        Prefixes::None,
        false,
    ),
    base("%", 0.01, Dim::NONE, 0, Prefixes::None, false),
    base("1", 1.0, Dim::NONE, 0, Prefixes::None, false),
    // Whole-atom aliases.
    base("kmh", 1000.0 / 3600.0, Dim::SPEED, 0, Prefixes::None, false),
    base("kph", 1000.0 / 3600.0, Dim::SPEED, 0, Prefixes::None, false),
    base(
        "kmph",
        1000.0 / 3600.0,
        Dim::SPEED,
        0,
        Prefixes::None,
        false,
    ),
    base("mph", 0.44704, Dim::SPEED, 0, Prefixes::None, false),
    base(
        "rpm",
        std::f64::consts::PI / 30.0,
        Dim::new(0, 0, -1),
        1,
        Prefixes::None,
        false,
    ),
];

const PREFIXES: &[(&str, f64)] = &[
    ("k", 1e3),
    ("M", 1e6),
    ("G", 1e9),
    ("m", 1e-3),
    ("c", 1e-2),
    ("u", 1e-6),
    ("µ", 1e-6),
    ("μ", 1e-6),
    ("n", 1e-9),
];

fn prefix_allowed(p: &str, set: Prefixes) -> bool {
    match set {
        Prefixes::None => false,
        Prefixes::Large => matches!(p, "k" | "M" | "G"),
        Prefixes::Si => p != "c",
        Prefixes::SiCenti => true,
    }
}

fn base_q(b: &Base, prefix: f64) -> Q {
    Q {
        factor: prefix * b.factor,
        dim: b.dim,
        angle: b.angle,
    }
}

/// Reads `word` as one unit, optionally prefixed. Returns the unit and the index of its base.
fn single_unit(word: &str) -> Option<(Q, usize)> {
    if let Some(i) = BASES.iter().position(|b| b.name == word) {
        return Some((base_q(&BASES[i], 1.0), i));
    }
    for &(p, pf) in PREFIXES {
        if let Some(rest) = word.strip_prefix(p) {
            if let Some(i) = BASES
                .iter()
                .position(|b| b.name == rest && prefix_allowed(p, b.prefixes))
            {
                return Some((base_q(&BASES[i], pf), i));
            }
        }
    }
    None
}

/// All ways to split `word` into units: first piece maybe prefixed, the rest
/// bare joinable units, no base repeated. `repeated` is set when a split
/// existed but repeated a base.
fn concatenations(word: &str, repeated: &mut bool) -> Vec<(Q, Vec<String>)> {
    fn rest(
        word: &str,
        used: &mut Vec<usize>,
        pieces: &mut Vec<String>,
        q: Q,
        out: &mut Vec<(Q, Vec<String>)>,
        repeated: &mut bool,
    ) {
        if word.is_empty() {
            out.push((q, pieces.clone()));
            return;
        }
        for (i, b) in BASES.iter().enumerate() {
            if !b.joinable || !word.starts_with(b.name) {
                continue;
            }
            if used.contains(&i) {
                *repeated = true;
                continue;
            }
            let Some(q2) = q.mul(base_q(b, 1.0)) else {
                continue;
            };
            used.push(i);
            pieces.push(b.name.to_string());
            rest(&word[b.name.len()..], used, pieces, q2, out, repeated);
            pieces.pop();
            used.pop();
        }
    }
    let mut out = Vec::new();
    // The first piece: every prefix of `word` that reads as a single joinable unit.
    for (end, _) in word.char_indices().skip(1) {
        let head = &word[..end];
        if let Some((q, i)) = single_unit(head) {
            if BASES[i].joinable {
                let mut used = vec![i];
                let mut pieces = vec![head.to_string()];
                rest(&word[end..], &mut used, &mut pieces, q, &mut out, repeated);
            }
        }
    }
    out
}

/// Common misnomers and their proper spelling.
const MISNOMERS: &[(&str, &str)] = &[
    ("sec", "s"),
    ("secs", "s"),
    ("second", "s"),
    ("seconds", "s"),
    ("hr", "h"),
    ("hrs", "h"),
    ("hour", "h"),
    ("hours", "h"),
    ("mins", "min"),
    ("minute", "min"),
    ("minutes", "min"),
    ("ton", "t"),
    ("tons", "t"),
    ("tonne", "t"),
    ("tonnes", "t"),
    ("kgs", "kg"),
    ("degree", "deg"),
    ("degrees", "deg"),
    ("degs", "deg"),
    ("meter", "m"),
    ("metre", "m"),
    ("meters", "m"),
    ("metres", "m"),
    ("radian", "rad"),
    ("radians", "rad"),
    ("newton", "N"),
    ("newtons", "N"),
];

const COMMON_COMPOUNDS: &[&str] = &["Nm", "kNm", "Ns", "kNs", "Nms", "kNms", "kWh"];

fn suggest(word: &str) -> Option<String> {
    if let Some(&(_, s)) = MISNOMERS.iter().find(|(w, _)| w.eq_ignore_ascii_case(word)) {
        return Some(s.to_string());
    }
    let mut cands: Vec<String> = BASES.iter().map(|b| b.name.to_string()).collect();
    cands.extend(COMMON_COMPOUNDS.iter().map(|s| s.to_string()));
    for &(p, _) in PREFIXES {
        if p == "µ" || p == "μ" {
            continue;
        }
        for b in BASES {
            if prefix_allowed(p, b.prefixes) {
                cands.push(format!("{p}{}", b.name));
            }
        }
    }
    let lower = word.to_lowercase();
    if let Some(c) = cands.iter().find(|c| c.to_lowercase() == lower) {
        return Some(c.clone());
    }
    let limit = if word.chars().count() <= 3 { 1 } else { 2 };
    cands
        .into_iter()
        .map(|c| (strsim::osa_distance(word, &c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

fn bad_unit(unit: &str, reason: impl Into<String>) -> UnitError {
    UnitError::BadUnit {
        unit: unit.to_string(),
        reason: reason.into(),
    }
}

/// Resolves one atom (no operators, no `^`). Returns the unit and whether it was a concatenation.
fn resolve_atom(word: &str) -> Result<(Q, bool), UnitError> {
    if let Some((q, _)) = single_unit(word) {
        return Ok((q, false));
    }
    if word.chars().any(|c| c.is_ascii_digit()) {
        return Err(bad_unit(
            word,
            "numbers are not allowed inside a unit (write powers with '^', e.g. \"m^2\")",
        ));
    }
    let mut repeated = false;
    let mut splits = concatenations(word, &mut repeated);
    match splits.len() {
        1 => Ok((splits.remove(0).0, true)),
        0 if repeated => Err(bad_unit(
            word,
            "ambiguous concatenation (a unit repeats); separate the units with '*', e.g. \"N*mm\" or \"N*m^2\"",
        )),
        0 => Err(UnitError::UnknownUnit {
            unit: word.to_string(),
            suggestion: suggest(word),
        }),
        _ => {
            let readings: Vec<String> = splits
                .iter()
                .map(|(_, p)| format!("\"{}\"", p.join("*")))
                .collect();
            Err(bad_unit(
                word,
                format!(
                    "ambiguous: could be {}; separate the units with '*'",
                    readings.join(" or ")
                ),
            ))
        }
    }
}

fn is_mul(c: char) -> bool {
    matches!(c, '*' | '·' | '⋅' | '×')
}

fn ends_atom(c: char) -> bool {
    c.is_whitespace() || is_mul(c) || matches!(c, '/' | '^' | '.' | '(' | ')' | ',')
}

const PAREN_REASON: &str = "parentheses are not supported; everything after the first '/' is in the denominator, so write \"a/b*c\" or \"a/b/c\" for a/(b*c)";

/// Parses a unit expression into the internal form (keeps the angle exponent).
fn parse_unit_q(text: &str) -> Result<Q, UnitError> {
    let expr = text.trim();
    if expr.is_empty() {
        return Err(UnitError::Empty);
    }
    let chars: Vec<(usize, char)> = expr.char_indices().collect();
    let n = chars.len();
    let skip_ws = |mut i: usize| {
        while i < n && chars[i].1.is_whitespace() {
            i += 1;
        }
        i
    };
    let overflow = || bad_unit(expr, "exponent out of range");
    let mut acc = Q::ONE;
    let mut denominator = false;
    let mut i = 0;
    loop {
        // A term.
        i = skip_ws(i);
        if i >= n {
            return Err(bad_unit(expr, "expected a unit after the operator"));
        }
        let c = chars[i].1;
        if c == '(' || c == ')' {
            return Err(bad_unit(expr, PAREN_REASON));
        }
        if ends_atom(c) {
            return Err(bad_unit(expr, format!("expected a unit before '{c}'")));
        }
        let start = chars[i].0;
        while i < n && !ends_atom(chars[i].1) {
            i += 1;
        }
        let end = if i < n { chars[i].0 } else { expr.len() };
        let mut word = &expr[start..end];
        let mut power: Option<i8> = None;
        if let Some(w) = word.strip_suffix('²') {
            word = w;
            power = Some(2);
        } else if let Some(w) = word.strip_suffix('³') {
            word = w;
            power = Some(3);
        }
        let j = skip_ws(i);
        if j < n && chars[j].1 == '^' {
            if power.is_some() {
                return Err(bad_unit(expr, "two powers on one unit"));
            }
            let mut k = skip_ws(j + 1);
            let num_start = if k < n { chars[k].0 } else { expr.len() };
            if k < n && matches!(chars[k].1, '+' | '-') {
                k += 1;
            }
            while k < n && chars[k].1.is_ascii_digit() {
                k += 1;
            }
            let num_end = if k < n { chars[k].0 } else { expr.len() };
            let p: i8 = expr[num_start..num_end].parse().map_err(|_| {
                bad_unit(
                    expr,
                    "expected an integer power after '^' (e.g. \"m^2\", \"s^-1\")",
                )
            })?;
            power = Some(p);
            i = k;
        }
        if word.is_empty() {
            return Err(bad_unit(expr, "expected a unit before the power"));
        }
        let (mut q, joined) = resolve_atom(word)?;
        if let Some(p) = power {
            if joined {
                return Err(bad_unit(
                    word,
                    "a power on a concatenated unit is ambiguous; separate the units with '*', e.g. \"kN*m^2\"",
                ));
            }
            q = q.pow(p).ok_or_else(overflow)?;
        }
        if denominator {
            q = q.pow(-1).ok_or_else(overflow)?;
        }
        acc = acc.mul(q).ok_or_else(overflow)?;

        // An operator, or the end.
        i = skip_ws(i);
        if i >= n {
            break;
        }
        match chars[i].1 {
            c if is_mul(c) => {}
            '/' => denominator = true,
            '.' => {
                return Err(bad_unit(
                    expr,
                    "'.' is not a multiplication sign here (it is ambiguous with a decimal point); use '*', e.g. \"N*m\"",
                ))
            }
            '(' | ')' => return Err(bad_unit(expr, PAREN_REASON)),
            '^' => return Err(bad_unit(expr, "unexpected '^'")),
            ',' => return Err(bad_unit(expr, "unexpected ','")),
            _ => {
                return Err(bad_unit(
                    expr,
                    "units must be joined with '*' or '/', not a space (e.g. \"kN*m\")",
                ))
            }
        }
        i += 1;
    }
    if !acc.factor.is_finite() || acc.factor == 0.0 {
        return Err(bad_unit(expr, "unit factor out of range"));
    }
    Ok(acc)
}

/// Parses a unit expression such as "kN*m/rad", "km/h", "kNms" or "1/m".
/// See the module documentation for the grammar.
pub fn parse_unit(text: &str) -> Result<Unit, UnitError> {
    let q = parse_unit_q(text)?;
    Ok(Unit {
        factor: q.factor,
        dim: q.dim,
    })
}

/// Byte length of the leading number (Rust f64 syntax, no inf/NaN), if any.
fn split_number(s: &str) -> Option<usize> {
    let b = s.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let mut digits = 0;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
        digits += 1;
    }
    if i < b.len() && b[i] == b'.' {
        i += 1;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
            digits += 1;
        }
    }
    if digits == 0 {
        return None;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        if j < b.len() && b[j].is_ascii_digit() {
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
        }
    }
    Some(i)
}

/// "12.5 km/h" -> (12.5 * factor, dim). A bare number is dimensionless-as-given
/// (dim None, meaning "SI of whatever the key wants"). A unit of "1" or "%"
/// gives `Some(Dim::NONE)`.
pub fn parse_quantity(text: &str) -> Result<(f64, Option<Dim>), UnitError> {
    let t = text.trim();
    if t.is_empty() {
        return Err(UnitError::Empty);
    }
    let not_finite = || UnitError::NotFinite {
        text: t.to_string(),
    };
    let Some(end) = split_number(t) else {
        let unsigned = t.trim_start_matches(['+', '-']).to_ascii_lowercase();
        if unsigned.starts_with("inf") || unsigned.starts_with("nan") {
            return Err(not_finite());
        }
        return Err(UnitError::BadNumber {
            text: t.to_string(),
        });
    };
    let number: f64 = t[..end].parse().map_err(|_| UnitError::BadNumber {
        text: t.to_string(),
    })?;
    if !number.is_finite() {
        return Err(not_finite());
    }
    let rest = &t[end..];
    if rest.starts_with([',', '_', '\'']) {
        return Err(UnitError::Grouping {
            text: t.to_string(),
        });
    }
    let unit = rest.trim_start();
    if unit.is_empty() {
        return Ok((number, None));
    }
    // "3 575 kg": a second number (other than the unit "1" as in "1/m").
    if unit.starts_with(|c: char| c.is_ascii_digit()) {
        let is_one = unit.starts_with('1')
            && unit[1..]
                .chars()
                .next()
                .is_none_or(|c| c.is_whitespace() || c == '/' || is_mul(c));
        if !is_one {
            return Err(UnitError::Grouping {
                text: t.to_string(),
            });
        }
    }
    let q = parse_unit_q(unit)?;
    let value = number * q.factor;
    if !value.is_finite() {
        return Err(not_finite());
    }
    Ok((value, Some(q.dim)))
}

/// Parse `text` as a value for a parameter whose SI unit is `si_unit` (e.g.
/// "N*m*s/rad"): a bare number is taken as SI (strictly: as a number in
/// `si_unit`, which is the same thing for an SI unit); a value with a unit must
/// have the same dimension, else an error naming both (e.g. `"5 kN" is a force
/// (N), but this parameter takes a length (m)`), converted to SI.
pub fn parse_value_as(text: &str, si_unit: &str) -> Result<f64, UnitError> {
    let want = parse_unit_q(si_unit)?;
    match parse_quantity(text)? {
        (v, None) => {
            let si = v * want.factor;
            if si.is_finite() {
                Ok(si)
            } else {
                Err(UnitError::NotFinite {
                    text: text.trim().to_string(),
                })
            }
        }
        (v, Some(d)) if d == want.dim => Ok(v),
        (_, Some(got)) => Err(UnitError::Mismatch {
            text: text.trim().to_string(),
            got,
            want: want.dim,
            want_unit: si_unit.trim().to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()) + 1e-300
    }

    #[track_caller]
    fn q(text: &str, value: f64, dim: Dim) {
        let (v, d) = parse_quantity(text).unwrap_or_else(|e| panic!("{text:?}: {e}"));
        assert_eq!(d, Some(dim), "{text:?}");
        assert!(close(v, value), "{text:?}: {v} != {value}");
    }

    #[track_caller]
    fn u(text: &str, factor: f64, dim: Dim) {
        let unit = parse_unit(text).unwrap_or_else(|e| panic!("{text:?}: {e}"));
        assert_eq!(unit.dim, dim, "{text:?}");
        assert!(
            close(unit.factor, factor),
            "{text:?}: {} != {factor}",
            unit.factor
        );
    }

    const KMH: f64 = 1000.0 / 3600.0;
    const ANG_STIFF: Dim = Dim::TORQUE;
    const ANG_DAMP: Dim = Dim::new(1, 2, -1);

    #[test]
    fn brief_examples() {
        q("80kmh", 80.0 * KMH, Dim::SPEED);
        assert!((parse_quantity("80kmh").unwrap().0 - 22.2222).abs() < 1e-4);
        q("80 km/h", 80.0 * KMH, Dim::SPEED);
        q("120 km/h", 120.0 * KMH, Dim::SPEED);
        q("300 km/h", 300.0 * KMH, Dim::SPEED);
        q("5mm", 0.005, Dim::LENGTH);
        q("5 mm", 0.005, Dim::LENGTH);
        q("60 kN*m/rad", 60000.0, ANG_STIFF);
        q("60 kNm/rad", 60000.0, ANG_STIFF);
        q("1 kN*m*s/rad", 1000.0, ANG_DAMP);
        q("2 kN*m", 2000.0, Dim::TORQUE);
        q("4 MN/m", 4e6, Dim::STIFFNESS);
        q("1.2e7 N/m", 1.2e7, Dim::STIFFNESS);
        q("-3 mm", -0.003, Dim::LENGTH);
        q("210 GPa", 210e9, Dim::PRESSURE);
        q("10 t", 10000.0, Dim::MASS);
        q("1500 m", 1500.0, Dim::LENGTH);
        q("150 mm", 0.15, Dim::LENGTH);
        q("2.5 deg", 2.5 * std::f64::consts::PI / 180.0, Dim::NONE);
        q("4 mrad", 0.004, Dim::NONE);
        q("30 m/s", 30.0, Dim::SPEED);
        assert_eq!(parse_quantity("0.05").unwrap(), (0.05, None));
    }

    #[test]
    fn concatenated_forms() {
        u("kmh", KMH, Dim::SPEED);
        u("kph", KMH, Dim::SPEED);
        u("kmph", KMH, Dim::SPEED);
        u("km/h", KMH, Dim::SPEED);
        u("kNm", 1e3, Dim::TORQUE);
        u("kN*m", 1e3, Dim::TORQUE);
        u("Nm", 1.0, Dim::TORQUE);
        u("kNms", 1e3, ANG_DAMP);
        u("Nms", 1.0, ANG_DAMP);
        u("MN/m", 1e6, Dim::STIFFNESS);
        u("kN/m", 1e3, Dim::STIFFNESS);
        u("Ns/m", 1.0, Dim::DAMPING);
        u("kNs/m", 1e3, Dim::DAMPING);
        u("kWh", 3.6e6, Dim::TORQUE);
        u("kgm", 1.0, Dim::new(1, 1, 0));
        // Single units win over splits.
        u("ms", 1e-3, Dim::TIME);
        u("mm", 1e-3, Dim::LENGTH);
        u("mN", 1e-3, Dim::FORCE);
        u("min", 60.0, Dim::TIME);
        u("mrad", 1e-3, Dim::NONE);
    }

    #[test]
    fn units_and_prefixes() {
        u("m", 1.0, Dim::LENGTH);
        u("cm", 0.01, Dim::LENGTH);
        u("km", 1e3, Dim::LENGTH);
        u("um", 1e-6, Dim::LENGTH);
        u("µm", 1e-6, Dim::LENGTH);
        u("μm", 1e-6, Dim::LENGTH);
        u("nm", 1e-9, Dim::LENGTH);
        u("g", 1e-3, Dim::MASS);
        u("kg", 1.0, Dim::MASS);
        u("mg", 1e-6, Dim::MASS);
        u("t", 1e3, Dim::MASS);
        u("kt", 1e6, Dim::MASS);
        u("s", 1.0, Dim::TIME);
        u("h", 3600.0, Dim::TIME);
        u("N", 1.0, Dim::FORCE);
        u("kN", 1e3, Dim::FORCE);
        u("Pa", 1.0, Dim::PRESSURE);
        u("MPa", 1e6, Dim::PRESSURE);
        u("J", 1.0, Dim::TORQUE);
        u("kW", 1e3, Dim::new(1, 2, -3));
        u("Hz", 1.0, Dim::new(0, 0, -1));
        u("kHz", 1e3, Dim::new(0, 0, -1));
        u("rad", 1.0, Dim::NONE);
        u("deg", std::f64::consts::PI / 180.0, Dim::NONE);
        u("°", std::f64::consts::PI / 180.0, Dim::NONE);
        u("%", 0.01, Dim::NONE);
        u("1", 1.0, Dim::NONE);
        u("1/m", 1.0, Dim::new(0, -1, 0));
        u("1/s", 1.0, Dim::new(0, 0, -1));
        u("mph", 0.44704, Dim::SPEED);
        u("rpm", std::f64::consts::PI / 30.0, Dim::new(0, 0, -1));
        u("kg*m^2", 1.0, Dim::new(1, 2, 0));
        u("kg*m²", 1.0, Dim::new(1, 2, 0));
        u("m/s^2", 1.0, Dim::new(0, 1, -2));
        u("m/s²", 1.0, Dim::new(0, 1, -2));
        u("s^-1", 1.0, Dim::new(0, 0, -1));
        u("km^2", 1e6, Dim::new(0, 2, 0));
        u("cm^3", 1e-6, Dim::new(0, 3, 0));
        u("N*m*s/rad", 1.0, ANG_DAMP);
        u("N*m/rad", 1.0, ANG_STIFF);
        u("N·m", 1.0, Dim::TORQUE);
        u(" kN * m / rad ", 1e3, ANG_STIFF);
        u("m ^ 2", 1.0, Dim::new(0, 2, 0));
        assert!("kN".parse::<Unit>().is_ok());
    }

    #[test]
    fn slash_rule() {
        // Everything after the first '/' is in the denominator.
        let abc = parse_unit("kg/m/s").unwrap();
        assert_eq!(abc.dim, Dim::new(1, -1, -1));
        assert_eq!(parse_unit("kg/m*s").unwrap(), abc);
        assert_eq!(parse_unit("m/s/s").unwrap().dim, Dim::new(0, 1, -2));
        u("kN/mm/s", 1e6, Dim::new(1, 0, -3));
        u("N*m*s/rad", 1.0, ANG_DAMP);
    }

    #[test]
    fn quantity_syntax() {
        q("+5mm", 0.005, Dim::LENGTH);
        q(".5 m", 0.5, Dim::LENGTH);
        q("5. m", 5.0, Dim::LENGTH);
        q("5e-3m", 0.005, Dim::LENGTH);
        q("5E3 N", 5000.0, Dim::FORCE);
        q("  7 kN  ", 7000.0, Dim::FORCE);
        q("5 %", 0.05, Dim::NONE);
        q("0.002 1/m", 0.002, Dim::new(0, -1, 0));
        q("3 1", 3.0, Dim::NONE);
        assert_eq!(parse_quantity("-2.5e-3").unwrap(), (-2.5e-3, None));
        assert_eq!(parse_quantity("12").unwrap(), (12.0, None));
    }

    #[test]
    fn rejects() {
        assert_eq!(parse_quantity(""), Err(UnitError::Empty));
        assert_eq!(parse_quantity("   "), Err(UnitError::Empty));
        assert_eq!(parse_unit(""), Err(UnitError::Empty));
        assert!(matches!(
            parse_quantity("abc"),
            Err(UnitError::BadNumber { .. })
        ));
        assert!(matches!(
            parse_quantity("km/h"),
            Err(UnitError::BadNumber { .. })
        ));
        for t in ["1e400", "-1e400", "inf", "-inf", "NaN", "1e300 GPa"] {
            assert!(
                matches!(parse_quantity(t), Err(UnitError::NotFinite { .. })),
                "{t}: {:?}",
                parse_quantity(t)
            );
        }
        let e = parse_quantity("5 mm mm").unwrap_err();
        assert!(matches!(e, UnitError::BadUnit { .. }), "{e:?}");
        assert!(e.to_string().contains("'*'"), "{e}");
        for t in ["3,575 kg", "0,05", "3 575 kg", "1_000 N", "1'000 N"] {
            let e = parse_quantity(t).unwrap_err();
            assert!(matches!(e, UnitError::Grouping { .. }), "{t}: {e:?}");
            assert!(e.to_string().contains("3575"), "{e}");
        }
        for t in [
            "5 m/",
            "5 /m",
            "5 m*",
            "5 N//m",
            "5 m^",
            "5 m^x",
            "5 N.m",
            "5 kN.m",
            "5 N/(m*s)",
            "5 m2",
            "5 kNm^2",
            "5 m^200",
            "5 m^100*m^100",
            "5 m^2^2",
        ] {
            assert!(
                matches!(parse_quantity(t), Err(UnitError::BadUnit { .. })),
                "{t}: {:?}",
                parse_quantity(t)
            );
        }
        assert!(parse_quantity("5 N.m")
            .unwrap_err()
            .to_string()
            .contains("'*'"));
    }

    #[test]
    fn ambiguous_concatenations() {
        for t in ["mNs", "Nmm", "mmm"] {
            let e = parse_unit(t).unwrap_err();
            assert!(matches!(e, UnitError::BadUnit { .. }), "{t}: {e:?}");
            assert!(e.to_string().contains("ambiguous"), "{e}");
        }
        let e = parse_unit("mNs").unwrap_err().to_string();
        assert!(e.contains("\"mN*s\"") && e.contains("\"m*N*s\""), "{e}");
    }

    #[test]
    fn suggestions() {
        let e = parse_unit("kN*m/rd").unwrap_err();
        assert_eq!(
            e,
            UnitError::UnknownUnit {
                unit: "rd".into(),
                suggestion: Some("rad".into())
            }
        );
        assert!(e.to_string().contains("did you mean \"rad\""), "{e}");
        let sug = |t: &str| match parse_unit(t) {
            Err(UnitError::UnknownUnit { suggestion, .. }) => suggestion,
            other => panic!("{t}: {other:?}"),
        };
        assert_eq!(sug("KN").as_deref(), Some("kN"));
        assert_eq!(sug("KG").as_deref(), Some("kg"));
        assert_eq!(sug("sec").as_deref(), Some("s"));
        assert_eq!(sug("hr").as_deref(), Some("h"));
        assert_eq!(sug("kmhr").as_deref(), Some("kmh"));
        assert_eq!(sug("xyzzy"), None);
        assert!(parse_unit("xyzzy")
            .unwrap_err()
            .to_string()
            .contains("known units"));
        let e = parse_quantity("60 KN*m/rad").unwrap_err();
        assert!(e.to_string().contains("\"kN\""), "{e}");
    }

    #[test]
    fn value_as() {
        let v = |t: &str, unit: &str| parse_value_as(t, unit).unwrap_or_else(|e| panic!("{e}"));
        assert!(close(v("60 kNm/rad", "N*m/rad"), 60000.0));
        assert!(close(v("60 kN*m", "N*m/rad"), 60000.0));
        assert!(close(v("1 kN*m*s/rad", "N*m*s/rad"), 1000.0));
        assert!(close(v("80kmh", "m/s"), 80.0 * KMH));
        assert!(close(v("10 t", "kg"), 10000.0));
        assert!(close(v("2.5 deg", "rad"), 2.5f64.to_radians()));
        assert!(close(v("5 %", "1"), 0.05));
        assert!(close(v("0.05", "1"), 0.05));
        assert!(close(v("123.5", "N*m*s/rad"), 123.5));
        assert!(close(v("0.002", "1/m"), 0.002));
        assert!(close(v("0.5 1/km", "1/m"), 0.0005));
        assert!(close(v("2 h", "s"), 7200.0));
        // A bare number is in the parameter's unit.
        assert!(close(v("5", "mm"), 0.005));
        assert!(close(v("5 mm", "mm"), 0.005));
        assert!(parse_value_as("5 mm", "bogus").is_err());
        assert!(parse_value_as("", "m").is_err());
    }

    #[test]
    fn mismatch_messages() {
        let e = parse_value_as("5 kN", "m").unwrap_err();
        assert_eq!(
            e,
            UnitError::Mismatch {
                text: "5 kN".into(),
                got: Dim::FORCE,
                want: Dim::LENGTH,
                want_unit: "m".into()
            }
        );
        assert_eq!(
            e.to_string(),
            "\"5 kN\" is a force (N), but this parameter takes a length (m)"
        );
        let e = parse_value_as("5 kN/m", "N*m/rad").unwrap_err().to_string();
        assert_eq!(
            e,
            "\"5 kN/m\" is a stiffness (N/m), but this parameter takes a torsional stiffness (N*m/rad)"
        );
        let e = parse_value_as("60 kNm/rad", "N*m*s/rad")
            .unwrap_err()
            .to_string();
        assert!(e.contains("torsional stiffness (N*m/rad)"), "{e}");
        assert!(e.contains("torsional damping (N*m*s/rad)"), "{e}");
        let e = parse_value_as("3 deg", "m").unwrap_err().to_string();
        assert!(
            e.contains("an angle (rad)") && e.contains("a length (m)"),
            "{e}"
        );
        let e = parse_value_as("3 m/s", "m/s^2").unwrap_err().to_string();
        assert!(
            e.contains("a speed (m/s)") && e.contains("an acceleration (m/s^2)"),
            "{e}"
        );
        let e = parse_value_as("3 kg^2", "1").unwrap_err().to_string();
        assert!(
            e.contains("has unit kg^2") && e.contains("dimensionless quantity (1)"),
            "{e}"
        );
    }

    #[test]
    fn display() {
        let cases = [
            (Dim::NONE, "1"),
            (Dim::LENGTH, "m"),
            (Dim::MASS, "kg"),
            (Dim::TIME, "s"),
            (Dim::FORCE, "N"),
            (Dim::STIFFNESS, "N/m"),
            (Dim::DAMPING, "N*s/m"),
            (Dim::TORQUE, "N*m"),
            (ANG_DAMP, "N*m*s"),
            (Dim::PRESSURE, "Pa"),
            (Dim::new(1, 2, -3), "W"),
            (Dim::new(1, 1, -1), "N*s"),
            (Dim::new(1, -2, -2), "N/m^3"),
            (Dim::new(1, 2, 0), "kg*m^2"),
            (Dim::SPEED, "m/s"),
            (Dim::new(0, 1, -2), "m/s^2"),
            (Dim::new(0, -1, 0), "1/m"),
            (Dim::new(0, 0, -1), "1/s"),
            (Dim::new(1, -3, 0), "kg/m^3"),
            (Dim::new(-1, 0, 2), "s^2/kg"),
            (Dim::new(0, -1, -1), "1/m/s"),
        ];
        for (d, s) in cases {
            assert_eq!(d.to_string(), s);
        }
    }

    #[test]
    fn display_round_trips() {
        for kg in -3..=3 {
            for m in -4..=4 {
                for s in -4..=4 {
                    let d = Dim::new(kg, m, s);
                    let text = d.to_string();
                    let unit = parse_unit(&text).unwrap_or_else(|e| panic!("{d:?} {text}: {e}"));
                    assert_eq!(unit.dim, d, "{text}");
                    assert!(close(unit.factor, 1.0), "{text}");
                }
            }
        }
    }

    #[test]
    fn value_round_trips() {
        for (text, unit) in [
            ("80 km/h", "km/h"),
            ("5 mm", "mm"),
            ("60 kN*m/rad", "kN*m/rad"),
            ("210 GPa", "GPa"),
            ("2.5 deg", "deg"),
            ("10 t", "t"),
        ] {
            let (si, dim) = parse_quantity(text).unwrap();
            let unit = parse_unit(unit).unwrap();
            assert_eq!(dim, Some(unit.dim));
            let back = unit.from_si(si);
            let num: f64 = text.split(' ').next().unwrap().parse().unwrap();
            assert!(close(back, num), "{text}: {back}");
            assert!(close(unit.to_si(back), si));
            // SI value re-parsed with the canonical SI unit gives itself.
            let again = parse_value_as(&format!("{si:e} {}", unit.dim), &unit.dim.to_string());
            assert!(close(again.unwrap(), si), "{text}");
        }
    }

    #[test]
    fn names() {
        assert_eq!(Dim::LENGTH.name(), Some("length"));
        assert_eq!(Dim::FORCE.name(), Some("force"));
        assert_eq!(Dim::STIFFNESS.name(), Some("stiffness"));
        assert_eq!(Dim::TORQUE.name(), Some("torque"));
        assert_eq!(Dim::new(3, 3, 3).name(), None);
        assert_eq!(quantity_name("N*m/rad"), Some("torsional stiffness"));
        assert_eq!(quantity_name("kNm/rad"), Some("torsional stiffness"));
        assert_eq!(quantity_name("N*m*s/rad"), Some("torsional damping"));
        assert_eq!(quantity_name("N*m"), Some("torque"));
        assert_eq!(quantity_name("deg"), Some("angle"));
        assert_eq!(quantity_name("1"), Some("dimensionless quantity"));
        assert_eq!(quantity_name("1/m"), Some("curvature"));
        assert_eq!(quantity_name("kg*m^2"), Some("moment of inertia"));
        assert_eq!(quantity_name("N*s/m"), Some("damping"));
        assert_eq!(quantity_name("rpm"), Some("angular velocity"));
        assert_eq!(quantity_name("nonsense"), None);
    }
}
