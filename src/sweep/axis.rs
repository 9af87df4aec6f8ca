//! The `[[axis]]` array and `[sampling]`: each axis read into an [`AxisSpec`] (its key,
//! and its values or range), checked against the others and against `[set]`.

use super::ctx::{article, listing, Ctx, Val};
use super::{Axis, Scale, SweepError, MAX_VARIANTS};
use crate::params::{self, Kind, P};
use std::ops::Range;
use toml::de::{DeTable, DeValue};

/// The `[sampling]` keys.
const SAMPLING_KEYS: &[&str] = &["kind", "n", "seed"];
/// The `[[axis]]` keys.
const AXIS_KEYS: &[&str] = &["key", "from", "to", "steps", "scale", "values"];

/// `[[axis]]` as read, before its values are generated.
pub(super) struct AxisSpec {
    /// The swept parameter.
    pub(super) key: P,
    /// Where `key`'s value is.
    pub(super) key_span: Range<usize>,
    /// Where the `[[axis]]` table is.
    pub(super) header: Range<usize>,
    /// Its values, or its range.
    pub(super) shape: Shape,
}

/// What an axis gives: a list, a grid range, or a sampled range.
pub(super) enum Shape {
    /// `values = [...]`, in SI.
    Values(Vec<f64>),
    /// `from`/`to`/`steps` with `scale`: a grid axis.
    Range {
        from: f64,
        to: f64,
        steps: u64,
        scale: Scale,
    },
    /// A sampled sweep's `from`/`to` axis: no steps.
    Span { from: f64, to: f64, scale: Scale },
}

impl AxisSpec {
    /// The number of values (1 for a sampled range).
    pub(super) fn len(&self) -> u64 {
        match &self.shape {
            Shape::Values(v) => v.len() as u64,
            Shape::Range { steps, .. } => *steps,
            Shape::Span { .. } => 1,
        }
    }

    /// The axis, with the values of a grid range generated.
    pub(super) fn build(self) -> Axis {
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

/// The `[[axis]]` array (`av`: the value of `axis`, if given), in file order. An axis
/// may not sweep a key another axis sweeps, nor one `[set]` fixes (`set_keys`).
pub(super) fn parse_axes(
    cx: &Ctx<'_>,
    av: Option<&Val<'_>>,
    set_keys: &[(P, Range<usize>)],
    sampled: bool,
) -> Result<Vec<AxisSpec>, SweepError> {
    let mut specs: Vec<AxisSpec> = Vec::new();
    if let Some(av) = av {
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
            let spec = parse_axis(cx, t, item.span(), &prefix, sampled)?;
            if let Some((j, first)) = specs.iter().enumerate().find(|(_, s)| s.key == spec.key) {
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
    Ok(specs)
}

/// `[sampling]`: kind (`sobol` | `random`), n (1 .. [`MAX_VARIANTS`]), seed (default 0).
pub(super) fn parse_sampling(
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

/// Reads one `[[axis]]` table (`header`: its span; `prefix`: its key path, `axis[i]`);
/// `sampled`: the sweep has `[sampling]` (from/to axes take no `steps`).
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
