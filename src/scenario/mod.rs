//! Scenarios: what a sweep computes for every variant, as a table. Each kind
//! ([`ScenarioKind`], `[scenario] kind = ...` in a sweep file) has its module here with
//! its metric columns and the function that fills them; the result files
//! (`variants.csv`, `manifest.json`, the `.npy` arrays, the map) read the table, so
//! adding a scenario is one module with its [`ScenarioSpec`], its entry in
//! [`ScenarioKind`] (the sweep file's parser: its name and `[scenario]` keys) and
//! [`ScenarioKind::spec`], and its test.
//!
//! Every kind's first two columns are `status` and `reason`: the status names come from
//! [`crate::verdict::Status`] (the kind's own subset, [`ScenarioKind::statuses`]) and an
//! empty cell is a metric that does not exist for the variant, never a number.
//! docs/scenarios.md describes each scenario, its settings and each column.

pub mod critical_speed;
pub mod curving;
pub mod linear_stability;
pub mod self_centering;
pub mod stability_at_speed;

use crate::engine::{Backend, Run, VariantResult};
use crate::params::Params;
use crate::physics::vehicle::{Config, MAX_WS};
use crate::plan::RunPlan;
use crate::results::{Cell, Column, Over, VariantCells};
pub use crate::sweep::ScenarioKind;
use crate::sweep::{RampSettings, Scenario};
use crate::verdict::Status;

/// A metric a scenario's maps show by default (`maps/`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapMetric {
    /// The column shown; the map names it by the column's [`Column::label`] and shows
    /// it in the column's unit as a map shows it ([`crate::map::display_unit`]).
    pub column: &'static str,
    /// The statuses whose cells the map hatches, their value not shown (a run that
    /// left its bounds or a linearisation that failed: no value, and not for want of
    /// one; on the growth rate's map a limit cycle too, whose growth rate is the
    /// beating of a bounded amplitude between two windows, not a rate of growth). At
    /// most two: the first hatched in rising stripes, the second in falling ones
    /// (`crate::map::hatch_flag`; the growth rate's map: diverged, then limit cycle).
    pub hatched: &'static [Status],
    /// What the title gives besides the metric.
    pub title_speed: TitleSpeed,
    /// The map's stability boundary, drawn by default (when the map asks for no
    /// contour levels of its own).
    pub boundary: Option<Boundary>,
    /// The colormap the map draws the metric in unless the map names one: viridis for
    /// a magnitude; for a signed metric a diverging map, centred on zero, chosen so
    /// that red means "unstable" wherever the sign carries a verdict:
    /// [`Colormap::Diverging`] (`rdbu_r`, red above zero) for a growth rate (and for
    /// the hysteresis, whose sign carries none), [`Colormap::DivergingRedLow`]
    /// (`rdbu`, red below zero) for a damping ratio.
    ///
    /// [`Colormap::Diverging`]: crate::render::Colormap::Diverging
    /// [`Colormap::DivergingRedLow`]: crate::render::Colormap::DivergingRedLow
    pub colormap: crate::render::Colormap,
    /// Where the metric lies beyond the range searched (a critical speed above the
    /// search's top speed or below its lowest): cells drawn in the over or under
    /// colour, shown in a triangle past the colour bar's end (matplotlib's `set_over`
    /// and `extend`), and named in the legend; `None`: such cells are empty (grey).
    pub beyond: Option<Beyond>,
    /// The columns drawn on one colour scale with this one (`critical_speed`'s V_B
    /// and V_A: one colour is one speed on both maps): the map's colour range spans
    /// their values over its cells too, and its caption says so; empty for its own
    /// range (matplotlib's default).
    pub shares: &'static [&'static str],
    /// Why a variant that was judged has no value of the metric, where its status does
    /// not say it (`hysteresis`: V_A or V_B not found in the range searched, whatever
    /// V_B's status); `None`: the status says it (a limit cycle's amplitude of a
    /// `decaying` variant, a centring time `not_centred`). What a map's grey cells
    /// name ([`crate::map::NoValue`]).
    pub empty: Option<&'static str>,
    /// A caveat some variants' values carry, from a 0/1 column of the table: cells
    /// where it holds are dotted, and the legend and caption name it
    /// (`critical_speed`'s V_B by the ramp: `rate_sensitive`, V_B moving more than 2 %
    /// at half the ramp rate); `None` for none.
    pub caveat: Option<Caveat>,
}

/// A caveat a map's values carry where a 0/1 column is 1 ([`MapMetric::caveat`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Caveat {
    /// The column (`rate_sensitive`).
    pub column: &'static str,
    /// What the legend calls the dotted cells, short.
    pub legend: &'static str,
    /// What the caption says of them, after the legend's words: the rule.
    pub meaning: &'static str,
}

/// How a map tells that a variant's metric lies beyond the searched range
/// ([`MapMetric::beyond`]): by the outcome column of its search. The metric column
/// stays empty there (no number is made up); only the picture shows the bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beyond {
    /// The outcome column (`search`).
    pub column: &'static str,
    /// Its value where the metric is above the range (`stable_to_limit`: stable up
    /// to the top speed searched).
    pub above: &'static str,
    /// Its value where the metric is below the range (`unstable_at_lowest_speed`).
    pub below: &'static str,
}

/// The critical-speed searches' outcomes ([`Beyond`]): stable to the top speed, or
/// unstable already at the lowest (`linear_stability`'s `search` column;
/// `critical_speed` gives them in its `status`).
pub const SEARCH_BEYOND: Beyond = Beyond {
    column: "search",
    above: "stable_to_limit",
    below: "unstable_at_lowest_speed",
};

/// Where a map's stability boundary runs ([`MapMetric::boundary`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Boundary {
    /// Where the metric crosses `value`, in the column's unit: a labelled contour
    /// (the damping ratio of the least damped eigenvalue: 0, where the linear verdict
    /// changes), ticked on its `unstable` side (the damping ratio's: below).
    Level {
        /// The level, in the column's unit.
        value: f64,
        /// The side of it where the variants are unstable, which its ticks mark.
        unstable: crate::render::contour::Side,
    },
    /// The edge between the cells whose boolean column `column` is false and those
    /// where it is true, ticked on the true side (the column says "unstable"), named
    /// `legend` in the legend (`stability_at_speed`'s
    /// `unstable`: the verdict's boundary, not the growth rate's zero, which a field of
    /// limit cycles, growth rate 0 give or take the noise, crosses everywhere; and
    /// which runs along diverged cells too, where the growth rate has no value).
    Flag {
        /// The boolean column.
        column: &'static str,
        /// What the legend calls the line.
        legend: &'static str,
    },
}

/// Column of every time-domain scenario but `critical_speed`: the largest control torque.
pub const MAX_CONTROL_TORQUE: Column = Column {
    name: "max_control_torque",
    label: "largest control torque",
    unit: "N*m",
    meaning: "largest |active yaw control torque| u = -K x on any wheelset over the run (control.kind = lqr, seed 001); empty without control or when diverged",
    over: Over::WholeRun,
};

/// Column of every time-domain scenario but `critical_speed`: the RMS control torque.
pub const RMS_CONTROL_TORQUE: Column = Column {
    name: "rms_control_torque",
    label: "RMS control torque",
    unit: "N*m",
    meaning: "largest RMS active yaw control torque over the wheelsets, over every step of the run (control.kind = lqr); empty without control or when diverged",
    over: Over::WholeRun,
};

/// Sets [`MAX_CONTROL_TORQUE`] and [`RMS_CONTROL_TORQUE`] of a variant of configuration
/// `cfg` that ran `steps` steps (left empty without control or when it diverged).
pub fn set_control(row: &mut Row, r: &crate::engine::VariantResult, cfg: Config, steps: u32) {
    use crate::physics::accumulators::flat;
    if !cfg.terms.control || r.diverged || steps == 0 {
        return;
    }
    let (mut max, mut rms) = (0.0f64, 0.0f64);
    for i in 0..cfg.n_ws() {
        max = max.max(r.accum[flat::MAX_CONTROL + i] as f64);
        rms = rms.max((r.accum[flat::SUMSQ_CONTROL + i] as f64 / steps as f64).sqrt());
    }
    row.set(MAX_CONTROL_TORQUE.name, Cell::Num(max))
        .set(RMS_CONTROL_TORQUE.name, Cell::Num(rms));
}

/// What the values of a per-wheel column ([`WheelColumn`]) belong to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Per {
    /// One value per wheel: [`MAX_WS`] × 2 slots, wheelset 1 left, wheelset 1 right,
    /// wheelset 2 left, … (the left wheel at +b, on the inside of a left-hand curve).
    Wheel,
    /// One value per wheelset: [`MAX_WS`] slots.
    Wheelset,
}

impl Per {
    /// The number of slots.
    pub fn slots(self) -> usize {
        match self {
            Per::Wheel => 2 * MAX_WS,
            Per::Wheelset => MAX_WS,
        }
    }

    /// The name of slot `k` in `wheels.csv`'s header: `ws1.left`, `ws1.right`, … or
    /// `ws1`, `ws2`, …
    pub fn slot_name(self, k: usize) -> String {
        match self {
            Per::Wheel => format!("ws{}.{}", k / 2 + 1, ["left", "right"][k % 2]),
            Per::Wheelset => format!("ws{}", k + 1),
        }
    }

    /// The trailing dimensions of the column's `.npy` array after the grid's, with
    /// their sizes.
    pub fn dims(self) -> &'static [(&'static str, usize)] {
        match self {
            Per::Wheel => &[("wheelset", MAX_WS), ("side", 2)],
            Per::Wheelset => &[("wheelset", MAX_WS)],
        }
    }
}

/// A column of `wheels.csv` (and of `npy/wheels/`): one quantity for every wheel or
/// wheelset slot of the variant, of which `variants.csv` carries the worst.
#[derive(Clone, Copy, Debug)]
pub struct WheelColumn {
    /// Name (the `.npy` file's; the header's before the slot).
    pub name: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// What it is, and when it is empty.
    pub meaning: &'static str,
    /// Per wheel or per wheelset.
    pub per: Per,
}

/// One variant's per-wheel cells, filled by column name and slot (every cell starts
/// empty: slots the vehicle does not have stay empty), in [`WheelColumn`] order, each
/// column's slots in order.
pub struct WheelRow {
    columns: &'static [WheelColumn],
    cells: Vec<Cell>,
}

impl WheelRow {
    /// An all-empty row of `columns`.
    pub fn new(columns: &'static [WheelColumn]) -> WheelRow {
        let n = columns.iter().map(|c| c.per.slots()).sum();
        WheelRow {
            columns,
            cells: vec![Cell::Empty; n],
        }
    }

    /// Sets slot `slot` of column `name`.
    ///
    /// # Panics
    /// If there is no such column or slot (a programming error the tests reach).
    pub fn set(&mut self, name: &str, slot: usize, cell: Cell) -> &mut WheelRow {
        let mut at = 0;
        for c in self.columns {
            if c.name == name {
                assert!(slot < c.per.slots(), "`{name}` has no slot {slot}");
                self.cells[at + slot] = cell;
                return self;
            }
            at += c.per.slots();
        }
        panic!("no per-wheel column `{name}`")
    }

    /// The cells.
    pub fn cells(self) -> Vec<Cell> {
        self.cells
    }
}

/// The settings every fixed-speed run reports in `manifest.json` (`stability_at_speed`,
/// `self_centering`, `curving`): the kind, the speed, the run's steps, step and length
/// (`length`: how it was set); each kind adds its own.
pub fn fixed_speed_settings(
    plan: &crate::plan::RunPlan,
    length: serde_json::Value,
) -> serde_json::Map<String, serde_json::Value> {
    let sc = &plan.sweep.scenario;
    let dt = plan.sweep.base.get(crate::params::P::TimeStep);
    let v = serde_json::json!({
        "kind": sc.kind.name(),
        "speed_m_s": sc.speed,
        "steps": plan.steps,
        "time_step_s": dt,
        "duration_s": plan.steps as f64 * dt,
        "length": length,
    });
    v.as_object().expect("an object").clone()
}

/// Position of `status` in every scenario's columns.
pub const STATUS_COL: usize = 0;
/// Position of `reason` in every scenario's columns.
pub const REASON_COL: usize = 1;

/// How a scenario computes the cells of its variants ([`ScenarioSpec::compute`]).
#[derive(Clone, Copy)]
pub enum Compute {
    /// From the parameters alone, on the CPU (rayon, `f64`): the metric cells of one
    /// variant from its parameters and the scenario.
    Parameters(fn(&Params, &Scenario) -> Vec<Cell>),
    /// One run on the engine per variant ([`crate::engine::Backend`], both back ends):
    /// the metric cells and the per-wheel cells of a variant from its result.
    OneRun(OneRunCells),
    /// Several engine runs per variant (a search over speed), batch by batch.
    Search {
        /// The metric rows of the variants `range` of the plan, run on the back end.
        rows: SearchRows,
        /// An upper bound of the engine runs per variant, each at most the plan's steps
        /// long (for the estimate of `run --dry-run`).
        runs_per_variant: fn(&Scenario) -> f64,
    },
}

/// [`Compute::OneRun`]: the cells of a variant (its parameters) from its result of the
/// run (its vehicle's configuration); the per-wheel cells are empty for a scenario
/// without [`ScenarioSpec::wheel_columns`].
pub type OneRunCells = fn(&Scenario, &Run, &VariantResult, Config, &Params) -> VariantCells;

/// [`Compute::Search`]: the metric rows of the variants `range` of a plan.
pub type SearchRows = fn(
    &RunPlan,
    &std::ops::Range<u64>,
    &mut dyn Backend,
    &mut dyn FnMut(crate::engine::Progress),
) -> anyhow::Result<Vec<Vec<Cell>>>;

/// How a scenario's run length is set and checked ([`ScenarioSpec::length`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LengthRule {
    /// Judged by the stability verdict's windows: derived from the variants' slowest
    /// motion ([`crate::verdict::min_duration`]); a length given in the file or by
    /// `--steps` that is too short for a variant is refused.
    Windows,
    /// Derived like [`LengthRule::Windows`] when not given; a given length is taken as
    /// it is (`self_centering`: the time to re-centre is measured within it).
    Reference,
    /// At least the time for the last wheelset to leave the curve
    /// ([`curving::passage_time`]); a given length that is shorter is refused.
    CurvePassage,
    /// The speed ramp's own length (its hold and its fall at half the rate); `--steps`
    /// is refused and the derived-length bound does not apply.
    Ramp,
    /// No time run.
    None,
}

impl LengthRule {
    /// The shortest run variant `p` of scenario `sc` needs [s] (`None`: no bound).
    pub fn min_duration(self, p: &Params, sc: &Scenario) -> Option<f64> {
        match self {
            LengthRule::Windows | LengthRule::Reference => crate::verdict::min_duration(p),
            LengthRule::CurvePassage => curving::passage_time(p),
            LengthRule::Ramp => Some(sc.ramp.duration(0.5 * sc.ramp.rate)),
            LengthRule::None => None,
        }
    }
}

/// What a default map's title gives besides the metric (`maps/`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TitleSpeed {
    /// The scenario's speed and the run's steps: a fixed-speed run.
    AtSpeed,
    /// The speed range searched.
    SearchRange,
}

/// One scenario kind as a table row: everything the plan, the engine loop, the result
/// files (`variants.csv`, `wheels.csv`, `manifest.json`, `npy/`) and the map read about
/// it. Each kind's module defines its `SPEC`; [`ScenarioKind::spec`] finds it.
pub struct ScenarioSpec {
    /// The metric columns of `variants.csv`, after `index` and the axis columns
    /// (`status` and `reason` first).
    pub columns: &'static [Column],
    /// The per-wheel columns of `wheels.csv` and `npy/wheels/` (none for most kinds).
    pub wheel_columns: &'static [WheelColumn],
    /// The statuses a variant can have, in the order results list them.
    pub statuses: &'static [Status],
    /// The default maps (`maps/`), the first the main one.
    pub maps: &'static [MapMetric],
    /// The columns evaluated at the scenario's one speed where its main map is a
    /// search's (`linear_stability`'s damping ratio and frequency at `speed`, beside its
    /// critical speed searched over a range): a map of one names that speed, not the
    /// range ([`TitleSpeed`]).
    pub at_speed: &'static [&'static str],
    /// How the cells are computed.
    pub compute: Compute,
    /// How the run length is set and checked, for the resolved scenario (it may depend
    /// on the scenario's settings: `critical_speed`'s method).
    pub length: fn(&Scenario) -> LengthRule,
    /// The `scenario` object of `manifest.json`: the kind and its settings as resolved
    /// (`length`: how the run length was set).
    pub settings: fn(&RunPlan, serde_json::Value) -> serde_json::Value,
    /// What `run` says it computes, after "NAME: N variants" (e.g. " x 4000 steps
    /// (4.00 s)").
    pub describe: fn(&RunPlan) -> String,
}

/// [`ScenarioSpec::describe`] of a fixed-speed run: its steps and their time.
pub fn describe_fixed_speed(plan: &RunPlan) -> String {
    format!(
        " x {} steps ({:.2} s)",
        plan.steps,
        plan.steps as f64 * plan.sweep.base.get(crate::params::P::TimeStep)
    )
}

impl ScenarioKind {
    /// This kind's table row (the one `match` over the kinds outside the sweep file's
    /// parser).
    pub fn spec(self) -> &'static ScenarioSpec {
        match self {
            ScenarioKind::StabilityAtSpeed => &stability_at_speed::SPEC,
            ScenarioKind::LinearStability => &linear_stability::SPEC,
            ScenarioKind::CriticalSpeed => &critical_speed::SPEC,
            ScenarioKind::SelfCentering => &self_centering::SPEC,
            ScenarioKind::Curving => &curving::SPEC,
        }
    }

    /// The metric columns of `variants.csv`, after `index` and the axis columns.
    pub fn columns(self) -> &'static [Column] {
        self.spec().columns
    }

    /// The per-wheel columns of `wheels.csv` and `npy/wheels/` (none for most kinds).
    pub fn wheel_columns(self) -> &'static [WheelColumn] {
        self.spec().wheel_columns
    }

    /// The number of cells of a `wheels.csv` row after `index` and the axes.
    pub fn wheel_cells(self) -> usize {
        self.wheel_columns().iter().map(|c| c.per.slots()).sum()
    }

    /// The statuses a variant of this kind can have, in the order results list them.
    pub fn statuses(self) -> &'static [Status] {
        self.spec().statuses
    }

    /// The main map drawn by `run` (the first of [`ScenarioSpec::maps`]).
    pub fn map(self) -> MapMetric {
        self.spec().maps[0]
    }

    /// Every default map drawn by `run` into `maps/`.
    pub fn maps(self) -> &'static [MapMetric] {
        self.spec().maps
    }

    /// The columns a map can show: those with a unit (not the status and its
    /// explanations, whose unit is `-`).
    pub fn metrics(self) -> impl Iterator<Item = &'static Column> {
        self.columns().iter().filter(|c| c.unit != "-")
    }

    /// The names of [`ScenarioKind::metrics`], comma-separated (for error messages).
    pub fn metric_names(self) -> String {
        self.metrics()
            .map(|c| c.name)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Position of the column `name` among [`ScenarioKind::columns`].
    pub fn column(self, name: &str) -> Option<usize> {
        self.columns().iter().position(|c| c.name == name)
    }
}

impl Scenario {
    /// How this scenario's run length is set and checked.
    pub fn length(&self) -> LengthRule {
        (self.kind.spec().length)(self)
    }

    /// The speed ramp, when the scenario runs one (`critical_speed` with
    /// `method = "ramp"`).
    pub fn ramp_run(&self) -> Option<&RampSettings> {
        (self.length() == LengthRule::Ramp).then_some(&self.ramp)
    }
}

/// One variant's metric cells, filled by column name (every cell starts empty), so a
/// cell cannot land in another column's place when columns are added or reordered.
pub struct Row {
    columns: &'static [Column],
    cells: Vec<Cell>,
}

impl Row {
    /// An all-empty row of `columns`.
    pub fn new(columns: &'static [Column]) -> Row {
        Row {
            columns,
            cells: vec![Cell::Empty; columns.len()],
        }
    }

    /// Sets the cell of column `name`.
    ///
    /// # Panics
    /// If there is no such column (a programming error every scenario's tests reach).
    pub fn set(&mut self, name: &str, cell: Cell) -> &mut Row {
        let k = self
            .columns
            .iter()
            .position(|c| c.name == name)
            .unwrap_or_else(|| panic!("no metric column `{name}`"));
        self.cells[k] = cell;
        self
    }

    /// The cells, in column order.
    pub fn cells(self) -> Vec<Cell> {
        self.cells
    }
}

/// The cells of an invalid variant of `kind`: its status and reason, nothing else.
pub fn invalid_cells(kind: ScenarioKind, reason: &'static str) -> Vec<Cell> {
    let mut cells = vec![Cell::Empty; kind.columns().len()];
    cells[STATUS_COL] = Cell::Text(Status::Invalid.name());
    cells[REASON_COL] = Cell::Text(reason);
    cells
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A per-wheel row puts slot k of a column after every slot of the columns before
    /// it, wheel slots as wheelset k / 2 and left for even k (the order of the `.npy`
    /// array's trailing `wheelset, side` dimensions in C order).
    #[test]
    fn wheel_row_slots_are_in_array_order() {
        const COLS: &[WheelColumn] = &[
            WheelColumn {
                name: "a",
                unit: "1",
                meaning: "x",
                per: Per::Wheel,
            },
            WheelColumn {
                name: "b",
                unit: "1",
                meaning: "y",
                per: Per::Wheelset,
            },
        ];
        let mut r = WheelRow::new(COLS);
        r.set("a", 3, Cell::Num(1.0)).set("b", 2, Cell::Num(2.0));
        let c = r.cells();
        assert_eq!(c.len(), 2 * MAX_WS + MAX_WS);
        assert_eq!(c[3], Cell::Num(1.0));
        assert_eq!(c[2 * MAX_WS + 2], Cell::Num(2.0));
        assert_eq!(c.iter().filter(|c| **c != Cell::Empty).count(), 2);
        assert_eq!(Per::Wheel.slot_name(3), "ws2.right");
        assert_eq!(Per::Wheel.slot_name(4), "ws3.left");
        assert_eq!(Per::Wheelset.slot_name(2), "ws3");
        let n: usize = Per::Wheel.dims().iter().map(|d| d.1).product();
        assert_eq!(n, Per::Wheel.slots());
    }

    /// Every kind's table is well formed: `status` and `reason` first, unique column
    /// names, its map column among its columns, `invalid` among its statuses.
    #[test]
    fn every_scenario_table_is_well_formed() {
        for &k in ScenarioKind::ALL {
            let cols = k.columns();
            assert_eq!(cols[STATUS_COL].name, "status", "{}", k.name());
            assert_eq!(cols[REASON_COL].name, "reason", "{}", k.name());
            for (i, c) in cols.iter().enumerate() {
                assert_eq!(k.column(c.name), Some(i), "{}: {} twice", k.name(), c.name);
                assert!(!c.meaning.is_empty() && !c.unit.is_empty());
            }
            assert!(k.column(k.map().column).is_some(), "{}", k.name());
            for m in k.spec().maps {
                assert!(
                    m.hatched.iter().all(|s| k.statuses().contains(s)),
                    "{}: hatches a status it does not have",
                    k.name()
                );
                // A map has two hatchings (crate::map::hatch_flag).
                assert!(m.hatched.len() <= 2, "{}: {:?}", k.name(), m.hatched);
            }
            assert!(k.statuses().contains(&Status::Invalid));
            let inv = invalid_cells(k, "x");
            assert_eq!(inv.len(), cols.len());
            assert_eq!(inv.iter().filter(|c| **c != Cell::Empty).count(), 2);
            for (i, w) in k.wheel_columns().iter().enumerate() {
                assert!(
                    k.wheel_columns()[..i].iter().all(|o| o.name != w.name),
                    "{}: per-wheel {} twice",
                    k.name(),
                    w.name
                );
                assert!(!w.meaning.is_empty() && !w.unit.is_empty() && w.unit != "-");
            }
        }
        // Every critical-speed map reads where its search ended, from a column the
        // scenario has (else a speed beyond the range would be drawn as no value).
        for &k in ScenarioKind::ALL {
            for m in k.maps() {
                if m.column.ends_with("critical_speed") {
                    let b = m
                        .beyond
                        .unwrap_or_else(|| panic!("{}: {}", k.name(), m.column));
                    assert!(k.column(b.column).is_some(), "{}: {}", k.name(), b.column);
                } else {
                    assert_eq!(m.beyond, None, "{}: {}", k.name(), m.column);
                }
            }
        }
        // Every status belongs to some kind.
        for s in Status::ALL {
            assert!(ScenarioKind::ALL.iter().any(|k| k.statuses().contains(&s)));
        }
    }

    /// Every metric column has a label a figure can show: not its key (the bug: a map
    /// of `max_q` titled and colour-barred `max_q [N]`), trimmed, at most
    /// [`MAX_COLUMN_LABEL`] characters, distinct among its scenario's columns (two
    /// maps of one sweep never read alike), and drawn in the embedded font.
    #[test]
    fn every_metric_column_has_a_figure_label() {
        use crate::results::MAX_COLUMN_LABEL;
        for &k in ScenarioKind::ALL {
            let cols = k.columns();
            for (i, c) in cols.iter().enumerate() {
                // As drawn, its subscripts' marks (`V_{A}`) left out of the count.
                let (l, at) = (c.label, format!("{}.{}", k.name(), c.name));
                let text = crate::render::font::plain(l);
                assert!(
                    !l.is_empty() && text.chars().count() <= MAX_COLUMN_LABEL,
                    "{at}: `{l}`"
                );
                assert_eq!(l, l.trim(), "{at}");
                // A key: a column's name, or lower-case words joined by `_` or `.`
                // (`max_q`, `wheel.conicity`); a symbol's subscript (`V_B`) is not.
                let words =
                    text.split(|ch: char| !(ch.is_alphanumeric() || ch == '_' || ch == '.'));
                let keylike =
                    |w: &str| w.contains(['_', '.']) && w.chars().all(|ch| !ch.is_uppercase());
                assert!(
                    !words.clone().any(keylike) && cols.iter().all(|o| o.name != l),
                    "{at}: `{l}` reads as a key"
                );
                assert!(
                    cols[..i].iter().all(|o| o.label != l),
                    "{at}: `{l}` labels two columns"
                );
                assert!(
                    crate::render::font::covers(l),
                    "{at}: `{l}` has a glyph the font lacks"
                );
            }
        }
    }
}
