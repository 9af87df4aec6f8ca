//! `[[map]]`: the maps a sweep asks for, checked against its axes and its scenario's
//! columns before any work starts ([`crate::map::MapSpec`]).
//!
//! ```toml
//! [[map]]
//! metric = "critical_speed"     # a column of variants.csv
//! x = "wheel.conicity"          # swept keys; without y: a line plot over x
//! y = "primary.kx"
//! panels = "wheelset.kind"      # one panel per value, one colour scale
//! others = "slice"              # slice (at = { key = value }) | min | max | mean
//! at = { "vehicle.mass" = "30 t" }
//! contour = ["120 km/h"]        # levels with units; [] for none
//! colormap = "viridis"          # viridis | cividis | rdbu_r (diverging) | rdbu
//! ```

use super::ctx::{closest, quote_key, Ctx, Val};
use super::{Axis, ScenarioKind, SweepError};
use crate::map::{Levels, MapSpec, Reduce};
use crate::params::P;
use crate::render::Colormap;
use crate::units;
use toml::de::DeValue;

/// The keys of a `[[map]]` table.
const MAP_KEYS: &[&str] = &[
    "metric", "x", "y", "panels", "others", "at", "contour", "colormap",
];

/// The most maps a sweep file may ask for.
pub(super) const MAX_MAPS: usize = 64;

/// The `[[map]]` array (`mv`: the value of `map`), in file order.
pub(super) fn parse_maps(
    cx: &Ctx<'_>,
    mv: Option<&Val<'_>>,
    kind: ScenarioKind,
    axes: &[Axis],
    sampled: bool,
) -> Result<Vec<MapSpec>, SweepError> {
    let Some(mv) = mv else {
        return Ok(Vec::new());
    };
    let fix = "write each map as its own [[map]] table with metric = \"...\"";
    let items = match mv.get_ref() {
        DeValue::Array(a) => a,
        other => {
            return Err(cx.err(
                Some(mv.span()),
                "map",
                format!(
                    "expected an array of tables ([[map]]), not {}",
                    super::ctx::article(other.type_str())
                ),
                fix,
            ))
        }
    };
    if items.len() > MAX_MAPS {
        return Err(cx.err(
            Some(mv.span()),
            "map",
            format!("{} maps; at most {MAX_MAPS}", items.len()),
            "draw fewer maps, or redraw others later with `railsweep render --metric ...`",
        ));
    }
    let mut out = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let prefix = format!("map[{i}]");
        let t = cx.table(item, &prefix, fix)?;
        cx.check_keys(t, MAP_KEYS, &format!("{prefix}."), "in [[map]]")?;
        let metrics: Vec<&str> = kind.metrics().map(|c| c.name).collect();
        let metric = match t.get("metric") {
            None => {
                return Err(cx.err(
                    Some(item.span()),
                    &format!("{prefix}.metric"),
                    "[[map]] has no `metric`",
                    format!("add metric = \"{}\"", kind.map().column),
                ))
            }
            Some(v) => {
                let path = format!("{prefix}.metric");
                let name = cx.string(
                    v,
                    &path,
                    "write metric = \"...\" (a column of variants.csv)",
                )?;
                if !metrics.contains(&name) {
                    let fix = match closest(name, &metrics) {
                        Some(near) => format!("did you mean `{near}`?"),
                        None => format!("use one of: {}", metrics.join(", ")),
                    };
                    return Err(cx.err(
                        Some(v.span()),
                        &path,
                        format!("`{name}` is not a metric of a {} sweep", kind.name()),
                        fix,
                    ));
                }
                name.to_string()
            }
        };
        let axis_key = |key: &str| -> Result<Option<P>, SweepError> {
            let Some(v) = t.get(key) else {
                return Ok(None);
            };
            let path = format!("{prefix}.{key}");
            let swept: Vec<&str> = axes.iter().map(|a| a.key.key()).collect();
            let name = cx.string(
                v,
                &path,
                &format!(
                    "write {key} = \"{}\"",
                    swept.first().unwrap_or(&"wheel.conicity")
                ),
            )?;
            match axes.iter().find(|a| a.key.key() == name) {
                Some(a) => Ok(Some(a.key)),
                None => {
                    let fix = match closest(name, &swept) {
                        Some(near) => format!("did you mean `{near}`?"),
                        None if swept.is_empty() => "add an [[axis]] sweeping it".to_string(),
                        None => format!("use a swept key: {}", swept.join(", ")),
                    };
                    Err(cx.err(
                        Some(v.span()),
                        &path,
                        format!("`{name}` is not swept by any [[axis]]"),
                        fix,
                    ))
                }
            }
        };
        let x = axis_key("x")?;
        let y = axis_key("y")?;
        let panels = axis_key("panels")?;
        if y.is_some() && x.is_none() {
            return Err(cx.err(
                t.get("y").map(|v| v.span()),
                &format!("{prefix}.y"),
                "[[map]] has y but no x",
                "add x = \"...\" (the horizontal axis)",
            ));
        }
        for (a, an, b, bn) in [
            (x, "x", y, "y"),
            (x, "x", panels, "panels"),
            (y, "y", panels, "panels"),
        ] {
            if a.is_some() && a == b {
                return Err(cx.err(
                    t.get(bn).map(|v| v.span()),
                    &format!("{prefix}.{bn}"),
                    format!("`{}` is both {an} and {bn}", a.map_or("", |p| p.key())),
                    "show each axis once",
                ));
            }
        }
        if axes.is_empty() {
            return Err(cx.err(
                Some(item.span()),
                &prefix,
                "[[map]] needs a swept parameter, but the sweep has no [[axis]]",
                "add an [[axis]] or remove the [[map]]",
            ));
        }
        let others = match t.get("others") {
            None => Reduce::Slice,
            Some(v) => {
                let path = format!("{prefix}.others");
                let names: Vec<&str> = Reduce::ALL.iter().map(|r| r.name()).collect();
                let s = cx.string(v, &path, "write others = \"slice\"")?;
                Reduce::from_name(s).ok_or_else(|| {
                    cx.err(
                        Some(v.span()),
                        &path,
                        format!("unknown reduction \"{s}\"; one of {}", names.join(", ")),
                        "write others = \"slice\" (with at = { key = value }), \"min\", \"max\" or \"mean\"",
                    )
                })?
            }
        };
        let mut at = Vec::new();
        if let Some(v) = t.get("at") {
            let path = format!("{prefix}.at");
            if others != Reduce::Slice {
                return Err(cx.err(
                    Some(v.span()),
                    &path,
                    format!("`at` picks the slice, but others = \"{}\"", others.name()),
                    "remove `at`, or write others = \"slice\"",
                ));
            }
            let at_t = cx.table(v, &path, "write at = { \"wheel.conicity\" = 0.2 }")?;
            for (k, val) in at_t.iter() {
                let name: &str = k.get_ref();
                let kpath = format!("{path}.{}", quote_key(name));
                let Some(ax) = axes.iter().find(|a| a.key.key() == name) else {
                    let swept: Vec<&str> = axes.iter().map(|a| a.key.key()).collect();
                    return Err(cx.err(
                        Some(k.span()),
                        &kpath,
                        format!("`{name}` is not swept by any [[axis]]"),
                        match closest(name, &swept) {
                            Some(near) => format!("did you mean `{near}`?"),
                            None => format!("use a swept key: {}", swept.join(", ")),
                        },
                    ));
                };
                if [x, y, panels].contains(&Some(ax.key)) {
                    return Err(cx.err(
                        Some(k.span()),
                        &kpath,
                        format!(
                            "`{name}` is shown on the map; `at` fixes the axes it does not show"
                        ),
                        format!("remove `{name}` from `at`"),
                    ));
                }
                let value = cx.param_value(ax.key, val, &kpath)?;
                let listed: Vec<String> = ax
                    .values
                    .iter()
                    .map(|&w| crate::map::format_axis_value(ax.key, w))
                    .collect();
                let Some(i) = crate::map::grid_point(ax, value) else {
                    return Err(cx.err(
                        Some(val.span()),
                        &kpath,
                        format!(
                            "{} is not one of the axis's values ({})",
                            crate::map::format_axis_value(ax.key, value),
                            listed.join(", ")
                        ),
                        "use one of the listed values",
                    ));
                };
                at.push((ax.key, ax.values[i]));
            }
        }
        let unit = kind
            .columns()
            .iter()
            .find(|c| c.name == metric)
            .map_or("1", |c| c.unit);
        let contour = match t.get("contour") {
            None => Levels::Default,
            Some(v) => {
                let path = format!("{prefix}.contour");
                let example = crate::map::display_unit(unit).0;
                let fix = format!(
                    "write contour = [\"... {example}\"] (levels with units), or [] for none"
                );
                let DeValue::Array(levels) = v.get_ref() else {
                    return Err(cx.err(Some(v.span()), &path, "expected an array of levels", fix));
                };
                let mut vals = Vec::new();
                for (j, lv) in levels.iter().enumerate() {
                    let lpath = format!("{path}[{j}]");
                    let x = match lv.get_ref() {
                        DeValue::String(s) => {
                            let si = if unit == "1" { "1" } else { unit };
                            units::parse_value_as(s, si)
                                .map_err(|e| cx.err(Some(lv.span()), &lpath, e.to_string(), fix.clone()))?
                        }
                        DeValue::Integer(_) | DeValue::Float(_) => {
                            super::ctx::number(lv.get_ref()).unwrap_or(f64::NAN)
                        }
                        other => {
                            return Err(cx.err(
                                Some(lv.span()),
                                &lpath,
                                format!(
                                    "expected a level (a number in {unit} or a quoted value with units), not {}",
                                    super::ctx::article(other.type_str())
                                ),
                                fix,
                            ))
                        }
                    };
                    if !x.is_finite() {
                        return Err(cx.err(
                            Some(lv.span()),
                            &lpath,
                            "the level is not finite",
                            fix,
                        ));
                    }
                    vals.push(x);
                }
                Levels::Values(vals)
            }
        };
        let colormap = match t.get("colormap") {
            None => None,
            Some(v) => {
                let path = format!("{prefix}.colormap");
                let s = cx.string(v, &path, "write colormap = \"viridis\"")?;
                Some(Colormap::from_name(s).ok_or_else(|| {
                    cx.err(
                        Some(v.span()),
                        &path,
                        format!("unknown colormap \"{s}\"; colormaps: {}", Colormap::names()),
                        "write colormap = \"viridis\", \"cividis\", or for a signed metric \"rdbu_r\" (red above zero) or \"rdbu\" (red below)",
                    )
                })?)
            }
        };
        let spec = MapSpec {
            metric,
            x,
            y,
            panels,
            others,
            at,
            contour,
            colormap,
        };
        // The shape with its defaults filled in, as the map will be drawn.
        let keys: Vec<_> = axes.iter().map(|a| a.key).collect();
        let lens: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
        if let Err(why) = crate::map::shape(&keys, &lens, sampled, &spec) {
            return Err(cx.err(
                Some(item.span()),
                &prefix,
                why,
                "name the axes with x, y and panels, one axis each (without y: a line plot over x)",
            ));
        }
        out.push(spec);
    }
    Ok(out)
}
