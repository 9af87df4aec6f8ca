//! Line plots: a [`Figure`] of vertically stacked [`Panel`]s, each holding
//! any number of [`Series`], rendered to a [`Canvas`] or straight to PNG.
//!
//! Each panel gets a frame, light grid lines at "nice" (1-2-5) tick values,
//! numeric tick labels, axis labels, a title and a legend. Non-finite data
//! points break the line instead of failing; a panel without any finite
//! point shows an empty box with the note "no finite data".
//!
//! Each series' points carry a marker of its own shape ([`SHAPES`]: circle, square,
//! diamond, plus, as matplotlib's `plot(x, y, "o-")`), so that the lines are told apart
//! by shape as well as colour (printed in grey too) and the computed points show;
//! series whose points lie closer than [`MARKER_SPACING`] on average (a trace of
//! thousands of samples) are a line alone.
//!
//! Points that have no value for a known reason are marked rather than left out
//! (matplotlib's `^`, `v` and `x` markers): a value beyond the range searched
//! (`y = ±inf` with [`Panel::above`] / [`Panel::below`] set: a critical speed stable to
//! the top speed searched) is a triangle at that bound pointing past it, a flagged
//! point ([`Series::flagged`]: a diverged variant) a cross on the bottom edge; the
//! legend names each kind of mark present.
//!
//! A point whose value carries a caveat ([`Series::marked`]: a V_B sensitive to the
//! ramp rate) keeps its mark and takes a white dot in a dark outline, its marker
//! enlarged round it, as a map's marked cells and scattered points do.

use std::path::Path;

use super::raster::{Canvas, Rect, RenderError, GLYPH_SIZE};

/// The series colours, used in order and then cycled (Tableau 10).
pub const PALETTE: [[u8; 4]; 10] = [
    [31, 119, 180, 255],
    [255, 127, 14, 255],
    [44, 160, 44, 255],
    [214, 39, 40, 255],
    [148, 103, 189, 255],
    [140, 86, 75, 255],
    [227, 119, 194, 255],
    [127, 127, 127, 255],
    [188, 189, 34, 255],
    [23, 190, 207, 255],
];

/// Colour of series number `index` (0-based) in a panel.
pub fn series_color(index: usize) -> [u8; 4] {
    PALETTE[index % PALETTE.len()]
}

/// Stroke width of the data lines, in pixels.
pub const LINE_WIDTH: f64 = 2.0;

const BACKGROUND: [u8; 4] = [255, 255, 255, 255];
const TEXT: [u8; 4] = [25, 25, 25, 255];
const NOTE: [u8; 4] = [120, 120, 120, 255];
const FRAME: [u8; 4] = [60, 60, 60, 255];
const GRID: [u8; 4] = [226, 226, 226, 255];
const LEGEND_BG: [u8; 4] = [255, 255, 255, 225];
const LEGEND_BORDER: [u8; 4] = [170, 170, 170, 255];
const PAD: i32 = 6;
const TICK_LEN: i32 = 4;
const TICK_GAP: i32 = 3;

/// One named line: `y[i]` plotted against `x[i]`.
///
/// Points where either coordinate is not finite break the line. If the two
/// vectors differ in length, the extra values of the longer one are ignored.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Points with no value for the panel's [`Panel::flagged_label`] (a diverged
    /// variant), by index: a cross on the plot's bottom edge at their `x` in the
    /// series' colour, their `y` not drawn. Shorter than `x` (empty by default): the
    /// points past its end are not flagged.
    pub flagged: Vec<bool>,
    /// Points of the panel's second flagged status ([`Panel::flagged_back_label`]: a
    /// limit cycle's growth rate, beside the diverged runs), by index as
    /// [`Series::flagged`]: a ring on the bottom edge (matplotlib's hollow `o`).
    pub flagged_back: Vec<bool>,
    /// Points whose value carries the panel's caveat ([`Panel::marked_label`]: a V_B
    /// sensitive to the ramp rate), by index as [`Series::flagged`]: a point on the
    /// line takes a larger marker of its series with a white dot at its centre
    /// ([`super::heatmap::MARKED_POINT_RADIUS`], as a map's marked cells and points),
    /// a point beyond a bound the dot inside its triangle. A point without a value
    /// (a break, a cross, a ring) has none to qualify.
    pub marked: Vec<bool>,
}

impl Series {
    /// Creates a series from a label and its coordinates, no point flagged.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            flagged: Vec::new(),
            flagged_back: Vec::new(),
            marked: Vec::new(),
        }
    }
}

/// What a point at `y = +inf` (or `-inf`) of a [`Panel`] stands for: a value beyond
/// `value`, the end of the range searched (a critical speed stable to 540 km/h).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Bound {
    /// The bound, in the panel's y units: the triangle's centre, and the y axis reaches
    /// it wherever such a point is drawn.
    pub value: f64,
    /// The legend's words for it ("stable to 540 km/h (above the range)").
    pub label: String,
}

/// One set of axes with its series.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Panel {
    /// Title drawn above the axes.
    pub title: String,
    /// Label of the horizontal axis.
    pub x_label: String,
    /// Label of the vertical axis (drawn rotated, reading upwards).
    pub y_label: String,
    /// The lines to draw, coloured from [`PALETTE`] in order.
    pub series: Vec<Series>,
    /// A logarithmic horizontal axis (a swept key with `scale = "log"`): ticks at
    /// decades, or at 1-2-5 within less than two decades ([`log_ticks`]); points at
    /// x ≤ 0 are breaks in the line. Linear when no finite x is positive.
    pub x_log: bool,
    /// Points at `y = +inf` lie above this bound: drawn as a triangle pointing up at it
    /// in the series' colour. `None`: `+inf` is a break in the line, as `NaN`.
    pub above: Option<Bound>,
    /// Points at `y = -inf` lie below this bound: a triangle pointing down at it.
    pub below: Option<Bound>,
    /// The legend's words for the points of [`Series::flagged`] ("diverged" when empty).
    pub flagged_label: String,
    /// The legend's words for the points of [`Series::flagged_back`] ("limit cycle"
    /// when empty).
    pub flagged_back_label: String,
    /// The legend's words for the points of [`Series::marked`] (their caveat); empty:
    /// no point is marked.
    pub marked_label: String,
    /// Values the vertical axis spans besides its own points' (matplotlib's `sharey`
    /// across figures: a companion plot's span, so that one height is one value on
    /// both); `None`: its own points' only. Not finite: ignored.
    pub y_span: Option<(f64, f64)>,
}

/// A whole image: an optional title and panels stacked vertically, each
/// using the full width and an equal share of the height.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Figure {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Title drawn (at double size) across the top; empty for none.
    pub title: String,
    /// A grey line under the title (a map's preset and fixed values, as a heat map's
    /// subtitle); empty for none.
    pub subtitle: String,
    /// Panels from top to bottom.
    pub panels: Vec<Panel>,
}

impl Figure {
    /// Rasterises the figure. Never panics on odd data or tiny sizes; parts
    /// that do not fit are left out.
    pub fn render(&self) -> Canvas {
        let mut canvas = Canvas::new(self.width, self.height, BACKGROUND);
        let bounds = canvas.bounds();
        let mut top = 0;
        if !self.title.is_empty() {
            let scale = if Canvas::text_width(&self.title, 2) <= bounds.w - 2 * PAD {
                2
            } else {
                1
            };
            let title = fit_text_at(&self.title, bounds.w - 2 * PAD, scale);
            let tw = Canvas::text_width(&title, scale);
            let x = ((bounds.w - tw) / 2).max(PAD);
            canvas.draw_text(x, PAD + 2, &title, scale, TEXT);
            top = PAD + 2 + super::font::line_height(scale) + 2;
        }
        for t in wrap_text(&self.subtitle, bounds.w - 2 * PAD, SUBTITLE_LINES) {
            draw_centered(&mut canvas, bounds.w / 2, top, &t, NOTE);
            top += super::font::line_height(1) + 2;
        }
        let n = self.panels.len() as i64;
        if n == 0 {
            return canvas;
        }
        let avail = (bounds.h - top).max(0) as i64;
        for (i, panel) in self.panels.iter().enumerate() {
            let y0 = top as i64 + avail * i as i64 / n;
            let y1 = top as i64 + avail * (i as i64 + 1) / n;
            let rect = Rect::new(0, y0 as i32, bounds.w, (y1 - y0) as i32);
            draw_panel(&mut canvas, panel, rect);
        }
        canvas
    }

    /// Renders the figure and writes it as PNG to `path` (atomically, see
    /// [`Canvas::write_png`]).
    pub fn save_png(&self, path: &Path) -> Result<(), RenderError> {
        self.render().write_png(path)
    }
}

/// How tick values are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TickFormat {
    /// Fixed point with this many decimals.
    Fixed(usize),
    /// Scientific (`1.5e-6`) with this many mantissa decimals.
    Sci(usize),
    /// Each value to `digits` significant digits, scientific (`1e-7`) or fixed point
    /// (`0.01`, `0.1`, `1`, `10`): a log axis's ticks.
    Significant {
        /// Significant digits.
        digits: usize,
        /// Scientific notation (for the whole axis).
        sci: bool,
    },
}

/// Tick positions for one axis, as produced by [`nice_ticks`].
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Lower end of the axis (equal to the first tick).
    pub lo: f64,
    /// Upper end of the axis (equal to the last tick).
    pub hi: f64,
    /// Distance between ticks: 1, 2 or 5 times a power of ten; `NaN` on a log axis
    /// ([`log_ticks`]), whose ticks are not evenly spaced.
    pub step: f64,
    /// Tick values in increasing order, `lo` and `hi` included.
    pub values: Vec<f64>,
    format: TickFormat,
}

impl Ticks {
    /// The tick values as compact strings, with a common number of decimals
    /// (fixed point such as `0.25`, or scientific such as `2.5e-6` for very
    /// small or very large values).
    pub fn labels(&self) -> Vec<String> {
        self.values.iter().map(|&v| self.format_value(v)).collect()
    }

    fn format_value(&self, v: f64) -> String {
        match self.format {
            TickFormat::Fixed(d) => format!("{v:.d$}"),
            TickFormat::Sci(_) if v == 0.0 => "0".to_string(),
            TickFormat::Sci(d) => format!("{v:.d$e}"),
            TickFormat::Significant { digits, sci } => {
                if sci {
                    let d = digits.saturating_sub(1);
                    format!("{v:.d$e}")
                } else {
                    let e = v.abs().log10().floor() as i32;
                    let d = (digits as i32 - 1 - e).max(0) as usize;
                    format!("{v:.d$}")
                }
            }
        }
    }
}

/// `10^e`, as exact as f64 allows for moderate exponents.
fn pow10(e: i32) -> f64 {
    if e >= 0 {
        10f64.powi(e)
    } else if e >= -22 {
        1.0 / 10f64.powi(-e)
    } else {
        10f64.powi(e)
    }
}

/// `k * mult * 10^e`, rounded once.
fn tick_value(k: f64, mult: f64, e: i32) -> f64 {
    if (-22..0).contains(&e) {
        k * mult / 10f64.powi(-e)
    } else {
        k * mult * pow10(e)
    }
}

/// Turns an arbitrary data range into a finite, non-degenerate one.
///
/// A constant (or numerically constant) range is widened by 10% of its
/// magnitude, so tiny values such as 1e-6 keep their own scale; an all-zero
/// range becomes `[-1, 1]`.
pub fn sanitize_range(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let (lo, hi) = (lo.max(-1e300), hi.min(1e300));
    let mag = lo.abs().max(hi.abs());
    if hi - lo <= mag * 1e-9 {
        let c = lo / 2.0 + hi / 2.0;
        if c.abs() < 1e-290 {
            return (-1.0, 1.0);
        }
        let d = c.abs() * 0.1;
        return (c - d, c + d);
    }
    (lo, hi)
}

/// Chooses about `target` ticks with a 1-2-5 step that cover `lo..=hi`.
///
/// The range is first passed through [`sanitize_range`]; the returned axis
/// ends (`Ticks::lo`, `Ticks::hi`) are multiples of the step with
/// `lo_out <= lo` and `hi_out >= hi`.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let (lo, hi) = sanitize_range(lo, hi);
    let target = target.clamp(1, 50);
    let raw = (hi - lo) / target as f64;
    let mut e = raw.log10().floor() as i32;
    let norm = raw / pow10(e);
    // Pick the 1-2-5 step nearest (geometrically) to the raw step.
    let mult = if norm < 1.5 {
        1.0
    } else if norm < 3.0 {
        2.0
    } else if norm < 7.0 {
        5.0
    } else {
        e += 1;
        1.0
    };
    let step = mult * pow10(e);
    let kmin = (lo / step + 1e-9).floor();
    let mut kmax = (hi / step - 1e-9).ceil();
    if kmax <= kmin {
        kmax = kmin + 1.0;
    }
    let count = kmax - kmin;
    if !(step.is_finite() && step > 0.0 && count.is_finite() && count <= 200.0) {
        // Numerically hopeless range: just label both ends.
        return Ticks {
            lo,
            hi,
            step: hi - lo,
            values: vec![lo, hi],
            format: TickFormat::Sci(3),
        };
    }
    let values: Vec<f64> = (0..=count as i64)
        .map(|i| tick_value(kmin + i as f64, mult, e))
        .collect();
    let first = values[0];
    let last = values[values.len() - 1];
    let maxabs = first.abs().max(last.abs());
    // Fixed point for steps of 1e-4 to 1e5, and for finer steps down to 1e-7 where the
    // values are at least a hundred steps from zero (a Y/Q of 0.01540 by steps of
    // 5e-5 read "1.540e-2"; matplotlib writes `0.01540`); else scientific.
    let fixed = maxabs < 1e6 && e <= 5 && (e >= -4 || (e >= -7 && maxabs >= 100.0 * step));
    let format = if fixed {
        TickFormat::Fixed((-e).max(0) as usize)
    } else {
        let lead = if maxabs > 0.0 {
            maxabs.log10().floor() as i32
        } else {
            e
        };
        TickFormat::Sci((lead - e).clamp(0, 10) as usize)
    };
    Ticks {
        lo: first,
        hi: last,
        step,
        values,
        format,
    }
}

/// Ticks of a logarithmic axis over `lo..=hi` (both > 0): the axis ends are the data's
/// (not rounded out), the ticks the decades inside, or 1, 2 and 5 times the decades
/// where fewer than two decades fall inside, or both ends (to three digits) where even
/// those are fewer than two.
pub fn log_ticks(lo: f64, hi: f64) -> Ticks {
    let (lo, hi) = if lo < hi { (lo, hi) } else { (hi, lo) };
    let inside = |mults: &[f64]| -> Vec<f64> {
        let (e0, e1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        let mut v = Vec::new();
        for e in e0..=e1.min(e0 + 400) {
            for &m in mults {
                let t = tick_value(1.0, m, e);
                // 1e-9 relative: an end that is a tick value up to rounding counts.
                if t >= lo * (1.0 - 1e-9) && t <= hi * (1.0 + 1e-9) {
                    v.push(t);
                }
            }
        }
        v
    };
    // Decades; 1-2-5 within less than two decades (a 1 to 20 MN/m axis: 1, 2, 5, 10,
    // 20, not 1 and 10 alone), or where fewer than two decades lie inside.
    let mut values = inside(&[1.0]);
    if values.len() < 2 || hi < 100.0 * lo {
        values = inside(&[1.0, 2.0, 5.0]);
    }
    // Ticks are one significant digit (m * 10^e); the ends of a narrow range three.
    let digits = if values.len() < 2 {
        values = vec![lo, hi];
        3
    } else {
        1
    };
    Ticks {
        lo,
        hi,
        step: f64::NAN,
        // Fixed point when every tick is between 1e-4 and 1e6, as the linear ticks.
        format: TickFormat::Significant {
            digits,
            sci: values.iter().any(|v| !(1e-4..1e6).contains(v)),
        },
        values,
    }
}

/// The margin of a plot's axes beyond its data on either side, as a fraction of the
/// data's range in the axis's scale: matplotlib's `axes.xmargin` and `axes.ymargin`
/// (0.05), so that no marker at the data's end is cut by the frame (the solid axle's
/// residual offset of 0 lay on self-centering-wu's bottom frame line).
pub(crate) const MARGIN: f64 = 0.05;

/// The axis range over data `lo..=hi`: [`MARGIN`] of the range wider on either side,
/// in log10 on a log axis (`lo > 0`), after [`sanitize_range`] on a linear one.
fn with_margins(lo: f64, hi: f64, log: bool) -> (f64, f64) {
    if log && lo > 0.0 && hi > lo {
        let r = (hi / lo).powf(MARGIN);
        return (lo / r, hi * r);
    }
    let (lo, hi) = sanitize_range(lo, hi);
    let m = MARGIN * (hi - lo);
    (lo - m, hi + m)
}

/// `t`'s ticks over the axis `lo..=hi` (not rounded out to them, as matplotlib's
/// `autolimit_mode = "data"`): those inside it, to rounding.
fn ticks_inside(mut t: Ticks, lo: f64, hi: f64) -> Ticks {
    let slack = 1e-9 * (hi - lo);
    t.values.retain(|&v| v >= lo - slack && v <= hi + slack);
    t.lo = lo;
    t.hi = hi;
    t
}

/// Finite `(x, y)` pairs of a series, with `None` marking breaks.
fn series_points(s: &Series) -> impl Iterator<Item = Option<(f64, f64)>> + '_ {
    s.x.iter().zip(s.y.iter()).map(|(&x, &y)| {
        if x.is_finite() && y.is_finite() {
            Some((x, y))
        } else {
            None
        }
    })
}

/// How a point of a series is marked instead of joined into its line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mark {
    /// Beyond [`Panel::above`]: a triangle pointing up at that bound.
    Above,
    /// Beyond [`Panel::below`]: a triangle pointing down at that bound.
    Below,
    /// [`Series::flagged`]: a cross on the bottom edge.
    Flagged,
    /// [`Series::flagged_back`]: a ring on the bottom edge.
    FlaggedBack,
    /// [`Series::marked`]: a white dot on the point's marker (a legend row only: it
    /// marks a point drawn as one of the others, [`caveated`]).
    Caveat,
}

/// The marked points of series `s` in `panel`: `(x, mark)`, `x` finite.
fn marks<'a>(panel: &'a Panel, s: &'a Series) -> impl Iterator<Item = (f64, Mark)> + 'a {
    s.x.iter().enumerate().filter_map(move |(i, &x)| {
        let y = s.y.get(i).copied().unwrap_or(f64::NAN);
        let mark = if s.flagged.get(i) == Some(&true) {
            Mark::Flagged
        } else if s.flagged_back.get(i) == Some(&true) {
            Mark::FlaggedBack
        } else if y == f64::INFINITY && panel.above.is_some() {
            Mark::Above
        } else if y == f64::NEG_INFINITY && panel.below.is_some() {
            Mark::Below
        } else {
            return None;
        };
        x.is_finite().then_some((x, mark))
    })
}

/// The points of series `s` in `panel` that take the caveat's dot ([`Series::marked`]):
/// `(x, y, mark)`, `x` finite, `y` the point's own on its line (`mark` `None`) or the
/// bound its triangle marks (`Some(Mark::Above)`, `Some(Mark::Below)`). None where the
/// panel names no caveat.
fn caveated<'a>(
    panel: &'a Panel,
    s: &'a Series,
) -> impl Iterator<Item = (f64, f64, Option<Mark>)> + 'a {
    let named = !panel.marked_label.is_empty();
    s.marked.iter().enumerate().filter_map(move |(i, &m)| {
        if !(m && named) || s.flagged.get(i) == Some(&true) || s.flagged_back.get(i) == Some(&true)
        {
            return None;
        }
        let x = s.x.get(i).copied().filter(|x| x.is_finite())?;
        match s.y.get(i).copied()? {
            y if y.is_finite() => Some((x, y, None)),
            f64::INFINITY => Some((x, panel.above.as_ref()?.value, Some(Mark::Above))),
            f64::NEG_INFINITY => Some((x, panel.below.as_ref()?.value, Some(Mark::Below))),
            _ => None,
        }
    })
}

impl Panel {
    /// How many points of the panel take the caveat's dot ([`Series::marked`]).
    pub fn caveated_points(&self) -> usize {
        self.series.iter().map(|s| caveated(self, s).count()).sum()
    }

    /// Whether series `s` of this panel draws nothing: no finite point and no mark
    /// (every value empty for a reason that is not marked).
    pub fn draws_nothing(&self, s: &Series) -> bool {
        series_points(s).flatten().next().is_none() && marks(self, s).next().is_none()
    }

    /// The data range its vertical axis spans before margins and ticks (its points,
    /// its marks' bounds, [`Panel::y_span`]); `None` when it has nothing to draw.
    pub fn y_bounds(&self) -> Option<(f64, f64)> {
        data_bounds(self).map(|(_, y)| y)
    }

    /// What the panel shows besides its lines ([`super::heatmap::Contents`], as a map
    /// has it): a point without a value (a break in its line), a flagged point (a
    /// cross), a point above or below the bounds (a triangle). No contours.
    pub fn contents(&self) -> super::heatmap::Contents {
        let present = marks_present(self);
        super::heatmap::Contents {
            // Breaks in a line: empty points of a series that draws something (one
            // that draws nothing is no line, not a break).
            no_value: self.series.iter().any(|s| {
                !self.draws_nothing(s)
                    && s.x.iter().enumerate().any(|(i, x)| {
                        let y = s.y.get(i).copied().unwrap_or(f64::NAN);
                        let flagged =
                            s.flagged.get(i) == Some(&true) || s.flagged_back.get(i) == Some(&true);
                        x.is_finite() && !flagged && !y.is_finite() && {
                            // An infinity beyond a bound is a triangle, not a break.
                            !(y == f64::INFINITY && self.above.is_some()
                                || y == f64::NEG_INFINITY && self.below.is_some())
                        }
                    })
            }),
            hatched: present.contains(&Mark::Flagged),
            hatched_back: present.contains(&Mark::FlaggedBack),
            above: present.contains(&Mark::Above),
            below: present.contains(&Mark::Below),
            boundary: false,
            levels: Vec::new(),
            two_slopes: None,
            marked: present.contains(&Mark::Caveat),
        }
    }
}

/// The marks present in `panel`, in the legend's order.
fn marks_present(panel: &Panel) -> Vec<Mark> {
    let caveat = panel
        .series
        .iter()
        .any(|s| caveated(panel, s).next().is_some());
    [Mark::Above, Mark::Below, Mark::Flagged, Mark::FlaggedBack]
        .into_iter()
        .filter(|&m| {
            panel
                .series
                .iter()
                .any(|s| marks(panel, s).any(|(_, k)| k == m))
        })
        .chain(caveat.then_some(Mark::Caveat))
        .collect()
}

/// Data bounds of all finite points in a panel, and of the marked ones (their `x`;
/// the bound of those beyond it as their `y`), if there are any.
fn data_bounds(panel: &Panel) -> Option<((f64, f64), (f64, f64))> {
    let bound = |b: &Option<Bound>| b.as_ref().map(|b| b.value).filter(|v| v.is_finite());
    let mut xs: Option<(f64, f64)> = None;
    let mut ys: Option<(f64, f64)> = None;
    let grow = |r: &mut Option<(f64, f64)>, v: f64| {
        *r = Some(r.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))));
    };
    for s in &panel.series {
        for (x, y) in series_points(s).flatten() {
            grow(&mut xs, x);
            grow(&mut ys, y);
        }
        for (x, m) in marks(panel, s) {
            grow(&mut xs, x);
            let y = match m {
                Mark::Above => bound(&panel.above),
                Mark::Below => bound(&panel.below),
                Mark::Flagged | Mark::FlaggedBack | Mark::Caveat => None,
            };
            if let Some(y) = y {
                grow(&mut ys, y);
            }
        }
    }
    // A span shared with another plot, where it has points to span.
    if let Some((lo, hi)) = panel.y_span.filter(|_| xs.is_some()) {
        for v in [lo, hi].into_iter().filter(|v| v.is_finite()) {
            grow(&mut ys, v);
        }
    }
    // Only flagged points: a unit range at 0 for the crosses on the bottom edge.
    Some((xs?, ys.unwrap_or((0.0, 1.0))))
}

/// Shortens `text` with a trailing ".." so it is at most `max_px` wide.
pub(crate) fn fit_text(text: &str, max_px: i32) -> String {
    fit_text_at(text, max_px, 1)
}

/// The most lines a figure's subtitle (its fixed values) takes.
pub(crate) const SUBTITLE_LINES: usize = 3;

/// `text`, a list of items separated by `", "` or `"; "` (a map's fixed values, then
/// the stretch of the run), in lines of at most `max_px` pixels: broken after a comma
/// or semicolon, never inside an item (an item wider than a line alone on it, cut
/// with an ellipsis), at most `max_lines` lines (the last cut with an ellipsis where
/// the rest does not fit). A cut subtitle hid the value that fixes the slice a map
/// shows ("…, coupling d…").
pub(crate) fn wrap_text(text: &str, max_px: i32, max_lines: usize) -> Vec<String> {
    // (item, the punctuation after it: ',' or ';', or none for the last)
    let mut items: Vec<(&str, Option<char>)> = Vec::new();
    let mut rest = text;
    while let Some(k) = [", ", "; "].iter().filter_map(|sep| rest.find(sep)).min() {
        items.push((&rest[..k], rest[k..].chars().next()));
        rest = &rest[k + 2..];
    }
    items.push((rest, None));
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    let mut after: Option<char> = None;
    for &(item, punct) in &items {
        // Only the first item has nothing before it.
        let joined = match after {
            Some(c) => format!("{line}{c} {item}"),
            None => item.to_string(),
        };
        // The punctuation stays at the end of a line that another follows.
        let end: String = punct.into_iter().collect();
        if line.is_empty() || Canvas::text_width(&format!("{joined}{end}"), 1) <= max_px {
            line = joined;
        } else {
            lines.push(format!(
                "{line}{}",
                after.map_or(String::new(), String::from)
            ));
            line = item.to_string();
        }
        after = punct;
    }
    if !line.is_empty() {
        lines.push(line);
    }
    if lines.len() > max_lines {
        let rest = lines.split_off(max_lines - 1).join(" ");
        lines.push(rest);
    }
    lines
        .iter()
        .map(|l| fit_text(l, max_px))
        .filter(|l| !l.is_empty())
        .collect()
}

/// An axis or colour-bar label (`quantity [unit]`) as it fits in `max_px` pixels: cut,
/// where it must be, in its words and never in its unit (`primary longitudinal
/// stiff… [MN/m]`, not `primary longitudinal stiffness [M…`); as [`fit_text`] where
/// it has no unit or not even the unit fits beside an ellipsis.
pub(crate) fn fit_label(text: &str, max_px: i32) -> String {
    if Canvas::text_width(text, 1) <= max_px {
        return text.to_string();
    }
    if let Some(k) = text.rfind(" [").filter(|_| text.ends_with(']')) {
        let (words, unit) = text.split_at(k);
        let head = fit_text(words, max_px - Canvas::text_width(unit, 1));
        if !head.is_empty() {
            return head + unit;
        }
    }
    fit_text(text, max_px)
}

/// `text` as it fits in `max_px` pixels at size step `scale` (body text 1, titles 2):
/// whole, or cut with an ellipsis ("…"), or empty when not even that fits.
pub(crate) fn fit_text_at(text: &str, max_px: i32, scale: u32) -> String {
    if Canvas::text_width(text, scale) <= max_px {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    // The longest prefix that fits with the ellipsis (bounded by the text's length).
    let mut n = chars.len();
    while n > 0 {
        n -= 1;
        let s: String = chars[..n].iter().collect::<String>().trim_end().to_string() + "\u{2026}";
        if Canvas::text_width(&s, scale) <= max_px {
            return s;
        }
    }
    String::new()
}

/// Draws `text` centred on column `cx`, kept inside the canvas.
pub(crate) fn draw_centered(canvas: &mut Canvas, cx: i32, y: i32, text: &str, color: [u8; 4]) {
    let tw = Canvas::text_width(text, 1);
    let max_x = canvas.bounds().w - tw;
    let x = (cx - tw / 2).min(max_x).max(0);
    canvas.draw_text(x, y, text, 1, color);
}

/// Maps a data value to a continuous pixel coordinate: `lo` lands on the
/// centre of the first pixel, `hi` on the centre of the last.
fn map(v: f64, lo: f64, hi: f64, start: i32, len: i32) -> f64 {
    start as f64 + 0.5 + (v - lo) / (hi - lo) * (len - 1).max(0) as f64
}

fn draw_panel(canvas: &mut Canvas, panel: &Panel, area: Rect) {
    if area.is_empty() {
        return;
    }
    let right_edge = area.x + area.w;
    let bottom_edge = area.y + area.h;

    // Vertical layout.
    let mut top = area.y + PAD;
    if !panel.title.is_empty() {
        let t = fit_text(&panel.title, area.w - 2 * PAD);
        draw_centered(canvas, area.x + area.w / 2, top, &t, TEXT);
        top += GLYPH_SIZE + PAD;
    }
    let mut bottom_reserved = TICK_LEN + TICK_GAP + GLYPH_SIZE + PAD;
    if !panel.x_label.is_empty() {
        bottom_reserved += GLYPH_SIZE + 5;
    }
    let plot_y = top;
    let plot_h = bottom_edge - bottom_reserved - plot_y;

    let mut bounds = data_bounds(panel);
    // A log x axis over the positive x (linear when there are none).
    let x_log = panel.x_log && {
        let pos = panel
            .series
            .iter()
            .flat_map(|s| {
                series_points(s)
                    .flatten()
                    .chain(marks(panel, s).map(|(x, _)| (x, 0.0)))
            })
            .filter(|&(x, _)| x > 0.0)
            .fold(None, |b: Option<(f64, f64)>, (x, _)| {
                Some(b.map_or((x, x), |(lo, hi)| (lo.min(x), hi.max(x))))
            });
        match (pos, &mut bounds) {
            (Some(p), Some((bx, _))) => {
                *bx = p;
                true
            }
            _ => false,
        }
    };
    let y_ticks = bounds.map(|(_, (y0, y1))| {
        let target = (plot_h / 40).clamp(2, 10) as usize;
        let (a0, a1) = with_margins(y0, y1, false);
        ticks_inside(nice_ticks(a0, a1, target), a0, a1)
    });
    let y_labels = y_ticks.as_ref().map(Ticks::labels).unwrap_or_default();
    let y_label_w = y_labels
        .iter()
        .map(|l| Canvas::text_width(l, 1))
        .max()
        .unwrap_or(0);

    // Horizontal layout.
    let mut left = area.x + PAD;
    if !panel.y_label.is_empty() {
        left += GLYPH_SIZE + 5;
    }
    left += y_label_w + TICK_GAP + TICK_LEN;
    let plot_x = left;
    let plot_w = right_edge - 3 * PAD - 2 - plot_x;
    if plot_w < 8 || plot_h < 8 {
        // Too small for axes; leave the panel blank.
        return;
    }
    let plot = Rect::new(plot_x, plot_y, plot_w, plot_h);

    // Axis labels.
    if !panel.x_label.is_empty() {
        let t = fit_label(&panel.x_label, area.w - 2 * PAD);
        let y = plot.y + plot.h + TICK_LEN + TICK_GAP + GLYPH_SIZE + 5;
        draw_centered(canvas, plot.x + plot.w / 2, y, &t, TEXT);
    }
    if !panel.y_label.is_empty() {
        let t = fit_label(&panel.y_label, plot.h);
        let tw = Canvas::text_width(&t, 1);
        let yb = plot.y + plot.h / 2 + tw / 2;
        canvas.draw_text_vertical(area.x + PAD, yb, &t, TEXT);
    }

    canvas.fill_rect(plot, BACKGROUND);

    let (Some(((x0, x1), _)), Some(y_ticks)) = (bounds, y_ticks) else {
        canvas.stroke_rect(plot, FRAME);
        let note = "no finite data";
        draw_centered(
            canvas,
            plot.x + plot.w / 2,
            plot.y + plot.h / 2 - GLYPH_SIZE / 2,
            &fit_text(note, plot.w - 4),
            NOTE,
        );
        return;
    };
    // One positive x on a log axis: a factor of 2 either side.
    let (x0, x1) = if x_log && x1 <= x0 {
        (x0 / 2.0, x1 * 2.0)
    } else {
        (x0, x1)
    };
    let (x0, x1) = with_margins(x0, x1, x_log);

    // X ticks: as many as fit without the labels colliding.
    let mut target = (plot.w / 90).clamp(2, 10) as usize;
    let (x_ticks, x_labels) = loop {
        let t = if x_log {
            let mut t = log_ticks(x0, x1);
            // Thin crowded decades to every k-th.
            let k = t.values.len().div_ceil(target.max(1)).max(1);
            if k > 1 {
                t.values = t.values.into_iter().step_by(k).collect();
            }
            t
        } else {
            ticks_inside(nice_ticks(x0, x1, target), x0, x1)
        };
        let labels = t.labels();
        let widest = labels
            .iter()
            .map(|l| Canvas::text_width(l, 1))
            .max()
            .unwrap_or(0);
        let gaps = labels.len().saturating_sub(1).max(1) as i32;
        if target <= 1 || (widest + 2 * GLYPH_SIZE) * gaps <= plot.w {
            break (t, labels);
        }
        target -= 1;
    };

    let px = |x: f64| {
        if x_log {
            // x <= 0 has no place on a log axis: NaN, a break in the line.
            let u = if x > 0.0 { x.log10() } else { f64::NAN };
            map(u, x_ticks.lo.log10(), x_ticks.hi.log10(), plot.x, plot.w)
        } else {
            map(x, x_ticks.lo, x_ticks.hi, plot.x, plot.w)
        }
    };
    let py = |y: f64| {
        // y grows upwards: flip around the plot's vertical centre.
        let up = map(y, y_ticks.lo, y_ticks.hi, 0, plot.h);
        plot.y as f64 + plot.h as f64 - up
    };

    // Grid lines, then frame, tick marks and tick labels.
    let inner_x = (plot.x as i64 + 1, plot.x as i64 + plot.w as i64 - 2);
    let inner_y = (plot.y as i64 + 1, plot.y as i64 + plot.h as i64 - 2);
    for &v in &x_ticks.values {
        let c = px(v).floor() as i64;
        if c > inner_x.0 && c < inner_x.1 {
            canvas.vline(c, inner_y.0, inner_y.1, GRID);
        }
    }
    for &v in &y_ticks.values {
        let r = py(v).floor() as i64;
        if r > inner_y.0 && r < inner_y.1 {
            canvas.hline(inner_x.0, inner_x.1, r, GRID);
        }
    }
    canvas.stroke_rect(plot, FRAME);
    let frame_bottom = plot.y as i64 + plot.h as i64 - 1;
    for (&v, label) in x_ticks.values.iter().zip(&x_labels) {
        let c = px(v).floor() as i64;
        canvas.vline(c, frame_bottom + 1, frame_bottom + TICK_LEN as i64, FRAME);
        let y = plot.y + plot.h + TICK_LEN + TICK_GAP;
        draw_centered(canvas, c as i32 + 1, y, label, TEXT);
    }
    for (&v, label) in y_ticks.values.iter().zip(&y_labels) {
        let r = py(v).floor() as i64;
        canvas.hline(plot.x as i64 - TICK_LEN as i64, plot.x as i64 - 1, r, FRAME);
        let tw = Canvas::text_width(label, 1);
        let x = plot.x - TICK_LEN - TICK_GAP - tw;
        let y = (r as i32 - GLYPH_SIZE / 2 + 1).clamp(area.y, bottom_edge - GLYPH_SIZE);
        canvas.draw_text(x, y, label, 1, TEXT);
    }

    // Data. The stroke may overlap the frame so that extreme values stay visible.
    let clip = plot.inflate(1);
    let mut pts = Vec::new();
    for (i, s) in panel.series.iter().enumerate() {
        pts.clear();
        pts.extend(series_points(s).map(|p| match p {
            Some((x, y)) => (px(x), py(y)),
            None => (f64::NAN, f64::NAN),
        }));
        canvas.draw_polyline(&pts, LINE_WIDTH, series_color(i), clip);
        let finite = |k: usize| {
            pts.get(k)
                .is_some_and(|p: &(f64, f64)| p.0.is_finite() && p.1.is_finite())
        };
        let marked = is_marked(s, plot.w);
        for k in (0..pts.len()).filter(|&k| finite(k)) {
            if marked {
                let shape = SHAPES[i % SHAPES.len()];
                canvas.fill_polygon(&shape.polygon(pts[k], MARKER_RADIUS), series_color(i), clip);
            } else if (k == 0 || !finite(k - 1)) && !finite(k + 1) {
                // A point with no neighbour to join (between breaks or marks) is a dot
                // the size of a mark, not a speck of the line's width.
                let disc = Shape::Circle.polygon(pts[k], DOT_RADIUS);
                canvas.fill_polygon(&disc, series_color(i), clip);
            }
        }
    }
    // The marks over the lines, each at its x; those beyond a bound at the bound, the
    // crosses on the bottom edge. Their clip leaves room for a triangle at the frame.
    let mark_clip = plot.inflate(MARK_SIZE as i32 + 1);
    let bottom = (plot.y + plot.h) as f64 - 1.0 - MARK_SIZE;
    let mut drawn = Vec::new();
    for (i, s) in panel.series.iter().enumerate() {
        for (x, m) in marks(panel, s) {
            let y = match m {
                Mark::Above => panel.above.as_ref().map(|b| py(b.value)),
                Mark::Below => panel.below.as_ref().map(|b| py(b.value)),
                Mark::Flagged | Mark::FlaggedBack => Some(bottom),
                Mark::Caveat => None,
            };
            if let Some(y) = y {
                draw_mark(canvas, m, (px(x), y), series_color(i), mark_clip);
                drawn.push((px(x), y));
            }
        }
    }
    // The caveat's dots over everything: on a point of the line, its series' marker
    // enlarged round the dot; on a triangle, the dot at its centroid (a fifth of its
    // half-width past its centre, away from the apex).
    for (i, s) in panel.series.iter().enumerate() {
        for (x, y, on) in caveated(panel, s) {
            let (cx, cy) = (px(x), py(y));
            let at = match on {
                None => {
                    let shape = SHAPES[i % SHAPES.len()];
                    let r = super::heatmap::MARKED_POINT_RADIUS;
                    canvas.fill_polygon(&shape.polygon((cx, cy), r), series_color(i), mark_clip);
                    (cx, cy)
                }
                Some(Mark::Below) => (cx, cy - 0.2 * MARK_SIZE),
                Some(_) => (cx, cy + 0.2 * MARK_SIZE),
            };
            super::heatmap::draw_point_dot(canvas, at, mark_clip);
        }
    }
    // Where the data lie, for the legend to keep off: each point, and four points
    // along each stretch of line between two.
    for s in &panel.series {
        let mut last: Option<(f64, f64)> = None;
        for p in series_points(s) {
            let p = p.map(|(x, y)| (px(x), py(y)));
            if let (Some(a), Some(b)) = (last, p) {
                drawn.extend((1..5).map(|k| {
                    let t = k as f64 / 5.0;
                    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
                }));
            }
            drawn.extend(p);
            last = p;
        }
    }

    draw_legend(canvas, panel, plot, &drawn);
}

/// Half the size of a mark [px]: a triangle's half-width, a cross's arm.
const MARK_SIZE: f64 = 5.0;

/// Radius of a lone point's dot [px] (a point with no finite neighbour, in a series
/// without markers).
const DOT_RADIUS: f64 = 3.0;

/// A point marker's shape.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A disc (matplotlib's `o`).
    Circle,
    /// A square (`s`).
    Square,
    /// A square on its corner (`D`).
    Diamond,
    /// A plus sign, filled (`P`).
    Plus,
}

/// The series' marker shapes, by index (cycled; with the 10 colours of [`PALETTE`], 20
/// series differ in colour and shape). Triangles and crosses are the marks of points
/// beyond the range or flagged ([`Panel::above`], [`Series::flagged`]), not series'.
pub const SHAPES: [Shape; 4] = [Shape::Circle, Shape::Square, Shape::Diamond, Shape::Plus];

/// Radius of a series' point marker [px]: a disc's radius (matplotlib's default 6 pt
/// marker at 100 dpi is 8 px across); the other shapes are sized to about its area.
pub const MARKER_RADIUS: f64 = 3.5;

/// A series is marked only where its points lie at least this far apart on average
/// [px]: the plot's width over the number of its finite points.
pub const MARKER_SPACING: i32 = 10;

/// Whether series `s` is drawn with point markers in a plot `plot_w` pixels wide.
fn is_marked(s: &Series, plot_w: i32) -> bool {
    let n = series_points(s).flatten().count() as i64;
    n > 0 && n * MARKER_SPACING as i64 <= plot_w as i64
}

impl Shape {
    /// The polygon of the shape centred at `c` (pixel coordinates) for radius `r`.
    pub fn polygon(self, (cx, cy): (f64, f64), r: f64) -> Vec<(f64, f64)> {
        let at = |pts: &[(f64, f64)]| pts.iter().map(|&(x, y)| (cx + x, cy + y)).collect();
        match self {
            Shape::Circle => (0..24)
                .map(|j| {
                    let a = j as f64 * std::f64::consts::TAU / 24.0;
                    (cx + r * a.cos(), cy + r * a.sin())
                })
                .collect(),
            Shape::Square => {
                let h = 0.86 * r;
                at(&[(-h, -h), (h, -h), (h, h), (-h, h)])
            }
            Shape::Diamond => {
                let h = 1.2 * r;
                at(&[(0.0, -h), (h, 0.0), (0.0, h), (-h, 0.0)])
            }
            Shape::Plus => {
                let (a, t) = (1.15 * r, 0.4 * r);
                at(&[
                    (-t, -a),
                    (t, -a),
                    (t, -t),
                    (a, -t),
                    (a, t),
                    (t, t),
                    (t, a),
                    (-t, a),
                    (-t, t),
                    (-a, t),
                    (-a, -t),
                    (-t, -t),
                ])
            }
        }
    }
}

/// Draws mark `m` centred at `c` (pixel coordinates) in `color`.
fn draw_mark(canvas: &mut Canvas, m: Mark, (cx, cy): (f64, f64), color: [u8; 4], clip: Rect) {
    let r = MARK_SIZE;
    match m {
        // Apex away from the range: up for values above it, down for those below.
        Mark::Above | Mark::Below => {
            let d = if m == Mark::Above { -1.0 } else { 1.0 };
            let tri = [
                (cx, cy + d * r),
                (cx + r, cy - d * 0.8 * r),
                (cx - r, cy - d * 0.8 * r),
            ];
            canvas.fill_polygon(&tri, color, clip);
        }
        Mark::Flagged => {
            let a = 0.75 * r;
            let w = 1.5;
            canvas.draw_polyline(&[(cx - a, cy - a), (cx + a, cy + a)], w, color, clip);
            canvas.draw_polyline(&[(cx - a, cy + a), (cx + a, cy - a)], w, color, clip);
        }
        // A closed polyline round a circle of the cross's half-width, 1.5 px wide.
        Mark::FlaggedBack => {
            let a = 0.75 * r;
            let ring: Vec<(f64, f64)> = (0..=24)
                .map(|k| {
                    let t = k as f64 * std::f64::consts::TAU / 24.0;
                    (cx + a * t.cos(), cy + a * t.sin())
                })
                .collect();
            canvas.draw_polyline(&ring, 1.5, color, clip);
        }
        // The legend's row of a marked point: a disc of the marked size with the dot.
        Mark::Caveat => {
            let r = super::heatmap::MARKED_POINT_RADIUS;
            canvas.fill_polygon(&Shape::Circle.polygon((cx, cy), r), color, clip);
            super::heatmap::draw_point_dot(canvas, (cx, cy), clip);
        }
    }
}

/// Draws the legend of `panel` in the corner of `plot` that covers the fewest of the
/// data's pixel positions `drawn` (matplotlib's `loc = "best"`, its corners in its
/// order: upper right, upper left, lower left, lower right; a tie goes to the first).
/// Fixed at the upper right, it hid the last point of a line rising to that corner.
fn draw_legend(canvas: &mut Canvas, panel: &Panel, plot: Rect, drawn: &[(f64, f64)]) {
    let n = panel.series.len();
    if n == 0 {
        return;
    }
    // The marks present, each a row after the series' (kept when series are cut).
    let mark_rows: Vec<(Mark, String)> = marks_present(panel)
        .into_iter()
        .map(|m| {
            let label = match m {
                Mark::Above => panel.above.as_ref().map_or("", |b| b.label.as_str()),
                Mark::Below => panel.below.as_ref().map_or("", |b| b.label.as_str()),
                Mark::Flagged if panel.flagged_label.is_empty() => "diverged",
                Mark::Flagged => panel.flagged_label.as_str(),
                Mark::FlaggedBack if panel.flagged_back_label.is_empty() => "limit cycle",
                Mark::FlaggedBack => panel.flagged_back_label.as_str(),
                Mark::Caveat => panel.marked_label.as_str(),
            };
            (m, label.to_string())
        })
        .collect();
    const ROW: i32 = GLYPH_SIZE + 2;
    const SWATCH: i32 = 18;
    let max_label_px = plot.w - 8 - (PAD + SWATCH + PAD + PAD);
    if max_label_px < 3 * GLYPH_SIZE {
        return;
    }
    let rows_fit = (((plot.h - 8 - 6) / ROW).max(0) as usize).saturating_sub(mark_rows.len());
    if rows_fit == 0 {
        return;
    }
    let (shown, more) = if n <= rows_fit {
        (n, 0)
    } else {
        (rows_fit - 1, n - (rows_fit - 1))
    };
    let labels: Vec<String> = panel.series[..shown]
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let l = if s.label.is_empty() {
                format!("series {}", i + 1)
            } else {
                s.label.clone()
            };
            // A series with nothing drawn says so (self-centering-wu's IRW, never
            // centred, had a legend row and no line).
            let l = if panel.draws_nothing(s) {
                format!("{l} (no value)")
            } else {
                l
            };
            fit_text(&l, max_label_px)
        })
        .collect();
    let more_text = (more > 0).then(|| fit_text(&format!("+{more} more"), max_label_px));
    let mark_labels: Vec<String> = mark_rows
        .iter()
        .map(|(_, l)| fit_text(l, max_label_px))
        .collect();
    let text_w = labels
        .iter()
        .chain(more_text.iter())
        .chain(mark_labels.iter())
        .map(|l| Canvas::text_width(l, 1))
        .max()
        .unwrap_or(0);
    let series_rows = shown + usize::from(more > 0);
    let rows = (series_rows + mark_rows.len()) as i32;
    let box_w = PAD + SWATCH + PAD + text_w + PAD;
    let box_h = rows * ROW + 6;
    let (right, left) = (plot.x + plot.w - 4 - box_w, plot.x + 4);
    let (top, low) = (plot.y + 4, plot.y + plot.h - 4 - box_h);
    let covered = |r: Rect| {
        let r = r.inflate(MARKER_RADIUS.ceil() as i32);
        drawn
            .iter()
            .filter(|&&(x, y)| {
                x >= r.x as f64
                    && x < (r.x + r.w) as f64
                    && y >= r.y as f64
                    && y < (r.y + r.h) as f64
            })
            .count()
    };
    let rect = [(right, top), (left, top), (left, low), (right, low)]
        .into_iter()
        .map(|(x, y)| Rect::new(x, y, box_w, box_h))
        .min_by_key(|&r| covered(r))
        .expect("four corners");
    let (bx, by) = (rect.x, rect.y);
    canvas.fill_rect(rect, LEGEND_BG);
    canvas.stroke_rect(rect, LEGEND_BORDER);
    for (i, label) in labels.iter().enumerate() {
        let row_y = by + 3 + i as i32 * ROW;
        let mid = row_y as f64 + ROW as f64 / 2.0;
        let sx = (bx + PAD) as f64;
        canvas.draw_polyline(
            &[(sx, mid), (sx + SWATCH as f64, mid)],
            LINE_WIDTH,
            series_color(i),
            rect.inflate(-1),
        );
        if is_marked(&panel.series[i], plot.w) {
            let shape = SHAPES[i % SHAPES.len()];
            let c = (sx + SWATCH as f64 / 2.0, mid);
            canvas.fill_polygon(
                &shape.polygon(c, MARKER_RADIUS),
                series_color(i),
                rect.inflate(-1),
            );
        }
        canvas.draw_text(bx + PAD + SWATCH + PAD, row_y + 1, label, 1, TEXT);
    }
    if let Some(t) = more_text {
        let row_y = by + 3 + shown as i32 * ROW;
        canvas.draw_text(bx + PAD + SWATCH + PAD, row_y + 1, &t, 1, NOTE);
    }
    // Each mark in the text's colour, centred on the swatch.
    for (k, ((m, _), label)) in mark_rows.iter().zip(&mark_labels).enumerate() {
        let row_y = by + 3 + (series_rows + k) as i32 * ROW;
        let c = (
            (bx + PAD) as f64 + SWATCH as f64 / 2.0,
            row_y as f64 + ROW as f64 / 2.0,
        );
        draw_mark(canvas, *m, c, TEXT, rect.inflate(-1));
        canvas.draw_text(bx + PAD + SWATCH + PAD, row_y + 1, label, 1, TEXT);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_step_125(step: f64) -> bool {
        let e = step.log10().floor();
        let m = step / 10f64.powf(e);
        [1.0, 2.0, 5.0, 10.0].iter().any(|c| (m - c).abs() < 1e-6)
    }

    fn check_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
        let t = nice_ticks(lo, hi, target);
        assert!(is_step_125(t.step), "step {} for {lo}..{hi}", t.step);
        assert!(t.values.len() >= 2);
        assert!(t.values.len() <= 2 * target.max(1) + 2, "{:?}", t.values);
        let (slo, shi) = sanitize_range(lo, hi);
        let tol = t.step * 1e-6;
        assert!(
            t.lo <= slo + tol && t.hi >= shi - tol,
            "{t:?} vs {slo}..{shi}"
        );
        for w in t.values.windows(2) {
            assert!(((w[1] - w[0]) - t.step).abs() <= tol, "{:?}", t.values);
        }
        assert_eq!(t.lo, t.values[0]);
        assert_eq!(t.hi, *t.values.last().unwrap());
        t
    }

    #[test]
    fn ticks_are_1_2_5_and_cover_range() {
        let t = check_ticks(0.0, 1.0, 5);
        assert_eq!(t.step, 0.2);
        assert_eq!(t.labels(), ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        let t = check_ticks(0.0, 10.3, 5);
        assert_eq!(t.labels(), ["0", "2", "4", "6", "8", "10", "12"]);
        check_ticks(-3.7, 41.2, 4);
        check_ticks(-1.0e-6, 1.0e-6, 5);
        check_ticks(0.013, 0.0171, 6);
        check_ticks(1.0e9, 3.5e9, 5);
        check_ticks(-250.0, -249.99, 3);
        check_ticks(1000.0, 1000.0000001, 5);
        check_ticks(5.0, 5.0, 5);
        check_ticks(0.0, 0.0, 5);
        check_ticks(-1e308, 1e308, 5);
        check_ticks(1e-300, 3e-300, 5);
        for target in 1..12 {
            check_ticks(0.37, 9.91, target);
        }
    }

    #[test]
    fn tick_labels_are_compact() {
        let t = nice_ticks(-2.0e-6, 2.0e-6, 4);
        let labels = t.labels();
        assert!(labels.contains(&"0".to_string()), "{labels:?}");
        assert!(labels.iter().all(|l| l.len() <= 7), "{labels:?}");
        assert!(labels.iter().any(|l| l.contains("e-6")), "{labels:?}");
        let t = nice_ticks(0.0, 0.03, 3);
        assert_eq!(t.labels(), ["0.00", "0.01", "0.02", "0.03"]);
        let t = nice_ticks(0.0, 4.0e7, 4);
        assert!(t.labels().iter().all(|l| l.len() <= 5), "{:?}", t.labels());
        // Regression (lqr-on-off's Y/Q colour bar read "1.490e-2" to "1.540e-2"): fine
        // steps over values far from zero are fixed point, as matplotlib writes them.
        let t = nice_ticks(0.01486, 0.01545, 12);
        assert_eq!(t.labels()[..3], ["0.01485", "0.01490", "0.01495"], "{t:?}");
        // Steps as fine, but values within a hundred steps of zero: scientific.
        let t = nice_ticks(0.0, 6e-5, 12);
        assert!(
            t.labels().iter().all(|l| l == "0" || l.contains('e')),
            "{t:?}"
        );
    }

    #[test]
    fn degenerate_ranges() {
        assert_eq!(sanitize_range(0.0, 0.0), (-1.0, 1.0));
        let (lo, hi) = sanitize_range(1e-6, 1e-6);
        assert!(lo < 1e-6 && hi > 1e-6 && hi - lo < 1e-6, "{lo} {hi}");
        let (lo, hi) = sanitize_range(-3.0, -3.0);
        assert!(lo < -3.0 && hi > -3.0 && hi - lo < 1.0);
        assert_eq!(sanitize_range(f64::NAN, 1.0), (0.0, 1.0));
        assert_eq!(sanitize_range(2.0, 1.0), (1.0, 2.0));
        // Tiny but symmetric data keeps its own scale.
        let t = nice_ticks(-1e-6, 1e-6, 5);
        assert!(t.step < 1e-6 && t.hi < 1e-5 && t.lo > -1e-5, "{t:?}");
    }

    /// Finds the figure's single plot frame: the dark rectangle's corners.
    fn frame(c: &Canvas) -> Rect {
        let w = c.width;
        let h = c.height;
        let mut x0 = w;
        let mut y0 = h;
        let mut x1 = 0;
        let mut y1 = 0;
        // Scan the middle row and column for frame-coloured pixels.
        // Require a run of frame colour across the scan line, which excludes
        // tick marks.
        for x in 0..w {
            if c.pixel(x, h / 2) == FRAME
                && c.pixel(x, h / 2 - 10) == FRAME
                && c.pixel(x, h / 2 + 10) == FRAME
            {
                x0 = x0.min(x);
                x1 = x1.max(x);
            }
        }
        for y in 0..h {
            if c.pixel(w / 2, y) == FRAME
                && c.pixel(w / 2 - 10, y) == FRAME
                && c.pixel(w / 2 + 10, y) == FRAME
            {
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        Rect::new(
            x0 as i32,
            y0 as i32,
            (x1 - x0 + 1) as i32,
            (y1 - y0 + 1) as i32,
        )
    }

    fn diag_figure(y: Vec<f64>) -> Figure {
        let x: Vec<f64> = (0..y.len()).map(|i| i as f64).collect();
        Figure {
            width: 400,
            height: 300,
            title: String::new(),
            subtitle: String::new(),
            panels: vec![Panel {
                title: String::new(),
                x_label: String::new(),
                y_label: String::new(),
                series: vec![Series::new("", x, y)],
                x_log: false,
                ..Panel::default()
            }],
        }
    }

    fn close_to_color(c: &Canvas, x: i32, y: i32, col: [u8; 4], r: i32) -> bool {
        for dy in -r..=r {
            for dx in -r..=r {
                let (px, py) = (x + dx, y + dy);
                if px >= 0
                    && py >= 0
                    && (px as u32) < c.width
                    && (py as u32) < c.height
                    && c.pixel(px as u32, py as u32) == col
                {
                    return true;
                }
            }
        }
        false
    }

    /// The series colour is near 8 points of the frame's rising diagonal (short of the
    /// top-right corner, where the legend sits).
    fn assert_on_diagonal(c: &Canvas, f: Rect, col: [u8; 4]) {
        for i in 1..9 {
            let t = i as f64 / 10.0;
            let x = f.x as f64 + 0.5 + t * (f.w - 1) as f64;
            let y = f.y as f64 + f.h as f64 - 0.5 - t * (f.h - 1) as f64;
            assert!(
                close_to_color(c, x as i32, y as i32, col, 1),
                "no series colour near ({x}, {y}), frame {f:?}"
            );
        }
    }

    #[test]
    fn diagonal_line_hits_expected_pixels() {
        // y = x on 0..=10: axes become exactly 0..10 on both sides.
        let fig = diag_figure((0..=10).map(|i| i as f64).collect());
        let c = fig.render();
        let f = frame(&c);
        let col = series_color(0);
        // Frame is 1 px; interior spans the data range centre-to-centre.
        // Stop short of the top-right corner, where the legend sits.
        assert_on_diagonal(&c, f, col);
        // And nowhere near the opposite diagonal (away from the legend, top-right).
        let x = f.x + f.w / 4;
        let y = f.y + f.h / 4;
        assert!(!close_to_color(&c, x, y, col, 3));
    }

    #[test]
    fn a_log_x_axis_puts_decades_at_equal_distances() {
        // y = 10 log10(x) + 10 on x = 0.1 .. 100: on a log x axis a diagonal, as
        // `diagonal_line_hits_expected_pixels`; on a linear one the line would hug the
        // left edge.
        let x: Vec<f64> = (0..=30)
            .map(|i| 10f64.powf(i as f64 / 10.0 - 1.0))
            .collect();
        let y: Vec<f64> = (0..=30).map(|i| i as f64).collect();
        let mut fig = diag_figure(y);
        fig.panels[0].series[0].x = x;
        fig.panels[0].x_log = true;
        let c = fig.render();
        let f = frame(&c);
        let col = series_color(0);
        assert_on_diagonal(&c, f, col);
        // The same series on a linear axis is not there.
        fig.panels[0].x_log = false;
        let c = fig.render();
        let f = frame(&c);
        let (x, y) = (f.x + 3 * f.w / 10, f.y + f.h - 3 * f.h / 10);
        assert!(!close_to_color(&c, x, y, col, 3));
    }

    #[test]
    fn a_label_is_cut_in_its_words_not_its_unit() {
        let label = "primary longitudinal stiffness [MN/m]";
        assert_eq!(fit_label(label, 1000), label);
        let w = Canvas::text_width(label, 1);
        let cut = fit_label(label, w * 2 / 3);
        assert!(
            cut.ends_with("\u{2026} [MN/m]") && cut.starts_with("primary"),
            "{cut}"
        );
        assert!(Canvas::text_width(&cut, 1) <= w * 2 / 3, "{cut}");
        // No unit, or no room for it: cut as any text.
        assert_eq!(
            fit_label("equivalent conicity λ", 60),
            fit_text("equivalent conicity λ", 60)
        );
        let unit = Canvas::text_width(" [MN/m]", 1);
        assert_eq!(fit_label(label, unit), fit_text(label, unit));
    }

    #[test]
    fn log_ticks_at_decades_then_1_2_5_then_the_ends() {
        let t = log_ticks(0.01, 10.0);
        assert_eq!(t.values, [0.01, 0.1, 1.0, 10.0]);
        assert_eq!(t.labels(), ["0.01", "0.1", "1", "10"]);
        assert_eq!((t.lo, t.hi), (0.01, 10.0));
        let t = log_ticks(1.0, 20.0);
        assert_eq!(t.labels(), ["1", "2", "5", "10", "20"]);
        let t = log_ticks(1.0, 100.0);
        assert_eq!(t.labels(), ["1", "10", "100"]);
        let t = log_ticks(0.03, 0.45);
        assert_eq!(t.labels(), ["0.05", "0.1", "0.2"]);
        let t = log_ticks(1.1, 1.3);
        assert_eq!(t.labels(), ["1.10", "1.30"]);
        let t = log_ticks(3e-8, 2e-4);
        assert_eq!(t.labels(), ["1e-7", "1e-6", "1e-5", "1e-4"]);
        // Ends that are decades up to rounding are ticks.
        assert_eq!(log_ticks(0.1 + 1e-17, 1e3).values.len(), 5);
    }

    #[test]
    fn nan_breaks_the_line_without_panicking() {
        let mut y: Vec<f64> = (0..=10).map(|i| i as f64).collect();
        y[5] = f64::NAN;
        let c = diag_figure(y).render();
        let f = frame(&c);
        let col = series_color(0);
        let at = |t: f64| {
            (
                (f.x as f64 + 0.5 + t * (f.w - 1) as f64) as i32,
                (f.y as f64 + f.h as f64 - 0.5 - t * (f.h - 1) as f64) as i32,
            )
        };
        let (x, y) = at(0.5);
        assert!(
            !close_to_color(&c, x, y, col, 3),
            "gap expected at ({x}, {y})"
        );
        let (x, y) = at(0.2);
        assert!(close_to_color(&c, x, y, col, 1));
        let (x, y) = at(0.8);
        assert!(close_to_color(&c, x, y, col, 1));
        // Infinities and mismatched lengths are harmless too.
        let mut fig = diag_figure(vec![1.0, f64::INFINITY, f64::NEG_INFINITY, 2.0, 3.0]);
        fig.panels[0].series[0].x.truncate(3);
        fig.render();
    }

    /// A point of the panel's second flagged status ([`Series::flagged_back`]: a limit
    /// cycle's growth rate) is a ring on the bottom edge at its x in its series' colour,
    /// hollow, apart from the first status's cross, with its own legend row and
    /// [`super::super::heatmap::Contents::hatched_back`].
    #[test]
    fn a_second_flagged_status_is_a_ring_on_the_bottom_edge() {
        let x: Vec<f64> = (0..=10).map(|i| i as f64).collect();
        let y: Vec<f64> = (0..=10).map(|i| i as f64 * 0.5).collect();
        let mut line = Series::new("g", x, y);
        line.flagged = vec![false, false, false, true];
        line.flagged_back = vec![false; 6];
        line.flagged_back.push(true);
        let fig = |back: bool| {
            let mut l = line.clone();
            if !back {
                l.flagged_back.clear();
            }
            Figure {
                width: 700,
                height: 400,
                panels: vec![Panel {
                    series: vec![l],
                    flagged_label: "diverged".into(),
                    flagged_back_label: "limit cycle".into(),
                    ..Panel::default()
                }],
                ..Figure::default()
            }
        };
        let shows = fig(true).panels[0].contents();
        assert!(shows.hatched && shows.hatched_back, "{shows:?}");
        assert!(!fig(false).panels[0].contents().hatched_back);
        let c = fig(true).render();
        if let Some(dir) = std::env::var_os("RAILSWEEP_KEEP_PLOT") {
            c.write_png(&Path::new(&dir).join("ring.png")).unwrap();
        }
        let f = frame(&c);
        let col = series_color(0);
        let px = |x: f64| (f.x as f64 + 0.5 + (x + 0.5) / 11.0 * (f.w - 1) as f64) as i32;
        // The ring at x = 6, centred as the cross (6 px above the frame's last row),
        // of the cross's half-width (3.75 px): its four sides inked, its middle not.
        let (cx, cy) = (px(6.0), f.y + f.h - 1 - 5);
        for (dx, dy) in [(-4, 0), (4, 0), (0, -4), (0, 4)] {
            assert!(
                close_to_color(&c, cx + dx, cy + dy, col, 1),
                "ring at ({cx}, {cy}) + ({dx}, {dy})"
            );
        }
        assert!(!close_to_color(&c, cx, cy, col, 1), "the ring is hollow");
        // The cross at x = 3 has ink (anti-aliased, of the series' hue) at its middle.
        let p = c.pixel(px(3.0) as u32, cy as u32);
        assert!(p[2] > 150 && p[0] < 150, "cross at x = 3: {p:?}");
        // Its own legend row.
        const ROW: i32 = GLYPH_SIZE + 2;
        assert_eq!(legend_box(&c).h, legend_box(&fig(false).render()).h + ROW);
    }

    /// A point of [`Series::marked`] takes its series' marker enlarged round a white
    /// dot, a marked point beyond a bound the dot inside its triangle, and the legend
    /// a row for the caveat; a marked point without a value has no dot, and no pixel
    /// away from the dots and the legend changes. Without the panel's words for the
    /// caveat nothing is marked.
    #[test]
    fn a_marked_point_takes_a_white_dot_and_a_legend_row() {
        let x: Vec<f64> = (0..=10).map(|i| i as f64).collect();
        let mut y: Vec<f64> = (0..=10).map(|i| i as f64 * 0.5).collect();
        y[5] = f64::INFINITY;
        y[3] = f64::NAN;
        let mut line = Series::new("V", x, y);
        // Marked: 2 and 8 on the line, 3 without a value, 5 beyond the bound.
        line.marked = (0..=10).map(|i| [2, 3, 5, 8].contains(&i)).collect();
        let fig = |label: &str, marked: bool| Figure {
            width: 700,
            height: 400,
            panels: vec![Panel {
                series: vec![Series {
                    marked: if marked {
                        line.marked.clone()
                    } else {
                        Vec::new()
                    },
                    ..line.clone()
                }],
                above: Some(Bound {
                    value: 10.0,
                    label: "stable to 10".into(),
                }),
                marked_label: label.into(),
                ..Panel::default()
            }],
            ..Figure::default()
        };
        let c = fig("sensitive", true).render();
        let plain = fig("sensitive", false).render();
        if let Some(dir) = std::env::var_os("RAILSWEEP_KEEP_PLOT") {
            c.write_png(&Path::new(&dir).join("caveat.png")).unwrap();
        }
        assert_eq!(fig("sensitive", true).panels[0].caveated_points(), 3);
        assert!(fig("sensitive", true).panels[0].contents().marked);
        assert!(!fig("", true).panels[0].contents().marked);
        assert!(fig("", true).render() == plain, "no words: no dots");
        let f = frame(&c);
        assert_eq!(frame(&plain), f);
        // The axes: x 0 to 10 and y 0 to 10 (the bound), each 5 % wider either side.
        let px = |x: f64| f.x as f64 + 0.5 + (x + 0.5) / 11.0 * (f.w - 1) as f64;
        let py = |y: f64| f.y as f64 + f.h as f64 - 0.5 - (y + 0.5) / 11.0 * (f.h - 1) as f64;
        let white = |c: &Canvas, (x, y): (f64, f64)| {
            (-1..=1).any(|d| {
                (-1..=1)
                    .any(|e| c.pixel((x as i32 + d) as u32, (y as i32 + e) as u32) == BACKGROUND)
            })
        };
        let col = series_color(0);
        // The series' colour `r` px above and below a point's centre: the marker's.
        let rim = |c: &Canvas, (x, y): (f64, f64), r: i32| {
            [-r, r]
                .iter()
                .all(|&d| c.pixel(x as u32, (y as i32 + d) as u32) == col)
        };
        let dots = [(px(2.0), py(1.0)), (px(8.0), py(4.0))];
        for at in dots {
            assert!(white(&c, at) && !white(&plain, at), "a dot at {at:?}");
            // The enlarged marker's ring: 4 px off the centre in the series' colour,
            // beyond the plain marker (3.5 px) and the line (2 px, near level here).
            assert!(rim(&c, at, 4) && !rim(&plain, at, 4), "a ring at {at:?}");
        }
        // The triangle at x = 5 and the bound: the dot at its centroid.
        let tri = (px(5.0), py(10.0) + 0.2 * MARK_SIZE);
        assert!(
            white(&c, tri) && !white(&plain, tri),
            "a dot in the triangle"
        );
        // No dot at the point without a value (x = 3, a break in the line).
        let legend = [legend_box(&c), legend_box(&plain)];
        let mut changed_elsewhere = 0;
        for yy in 0..c.height {
            for xx in 0..c.width {
                let near = dots
                    .iter()
                    .chain([&tri])
                    .any(|&(a, b)| (xx as f64 - a).hypot(yy as f64 - b) <= 7.5);
                let in_legend = legend.iter().any(|r| {
                    let r = r.inflate(1);
                    (r.x..r.x + r.w).contains(&(xx as i32))
                        && (r.y..r.y + r.h).contains(&(yy as i32))
                });
                if c.pixel(xx, yy) != plain.pixel(xx, yy) && !near && !in_legend {
                    changed_elsewhere += 1;
                }
            }
        }
        assert_eq!(changed_elsewhere, 0);
        // One more legend row, the caveat's.
        const ROW: i32 = GLYPH_SIZE + 2;
        assert_eq!(legend[0].h, legend[1].h + ROW);
    }

    /// Regression (a critical speed stable to the top speed searched, or a diverged
    /// variant, was a silent gap in a line plot): a point beyond [`Panel::above`] is a
    /// triangle pointing up at that bound (the y axis reaching it), one beyond
    /// [`Panel::below`] one pointing down, a flagged point a cross on the bottom edge;
    /// each in its series' colour at its x, each kind named by a legend row. Without a
    /// bound, `+inf` stays a break.
    #[test]
    fn points_beyond_the_range_or_flagged_are_marked_where_they_lie() {
        let x: Vec<f64> = (0..=10).map(|i| i as f64).collect();
        let mut y: Vec<f64> = (0..=10).map(|i| i as f64 * 0.5).collect();
        y[5] = f64::INFINITY;
        y[7] = f64::NEG_INFINITY;
        y[3] = f64::NAN;
        let mut line = Series::new("V", x, y);
        line.flagged = vec![false, false, false, true];
        let fig = |above: bool, below: bool| Figure {
            width: 700,
            height: 400,
            panels: vec![Panel {
                series: vec![line.clone()],
                // Values 0..5 and the bounds 10 and -4: the ticks run -4 to 10.
                above: above.then(|| Bound {
                    value: 10.0,
                    label: "stable to 10 (above the range)".into(),
                }),
                below: below.then(|| Bound {
                    value: -4.0,
                    label: "below".into(),
                }),
                flagged_label: "diverged".into(),
                ..Panel::default()
            }],
            ..Figure::default()
        };
        let c = fig(true, true).render();
        if let Some(dir) = std::env::var_os("RAILSWEEP_KEEP_PLOT") {
            c.write_png(&Path::new(&dir).join("marks.png")).unwrap();
        }
        let f = frame(&c);
        let col = series_color(0);
        // The axes: x 0 to 10 and y -4 to 10, each 5 % wider on either side (`MARGIN`).
        let px = |x: f64| (f.x as f64 + 0.5 + (x + 0.5) / 11.0 * (f.w - 1) as f64) as i32;
        let py =
            |y: f64| (f.y as f64 + f.h as f64 - 0.5 - (y + 4.7) / 15.4 * (f.h - 1) as f64) as i32;
        // A bound lies its margin inside the frame: 0.7 of 15.4 of the height.
        let margin = (0.7 / 15.4 * (f.h - 1) as f64) as i32;
        // Pixels of the series' colour in row `r` within 6 px of column `cx`.
        let width = |c: &Canvas, cx: i32, r: i32| {
            (cx - 6..=cx + 6)
                .filter(|&x| c.pixel(x as u32, r as u32) == col)
                .count()
        };
        // Up at the top bound: wide 3 px under the bound, narrow 3 px over it.
        let (cx, cy) = (px(5.0), py(10.0));
        assert!(
            (cy - f.y - margin).abs() <= 1,
            "the axis reaches past the bound 10 by its margin"
        );
        assert!(
            width(&c, cx, cy + 3) > 5 && width(&c, cx, cy - 3) < 4,
            "no upward triangle at ({cx}, {cy}): rows {} / {}",
            width(&c, cx, cy + 3),
            width(&c, cx, cy - 3)
        );
        // A lone point (x = 4, between a break and a mark) is a dot, not a 2 px speck.
        assert!(width(&c, px(4.0), py(2.0)) >= 5, "no dot at x = 4");
        // Down at the bottom bound.
        let (cx, cy) = (px(7.0), py(-4.0));
        assert!(
            (f.y + f.h - 1 - cy - margin).abs() <= 1,
            "the axis reaches past the bound -4 by its margin"
        );
        assert!(
            width(&c, cx, cy - 3) > 5 && width(&c, cx, cy + 3) < 4,
            "no downward triangle at ({cx}, {cy})"
        );
        // The cross on the bottom edge at x = 3 (its centre 6 px above the frame's
        // last row), its arms through the four corners of a 7 px box.
        let (cx, cy) = (px(3.0), f.y + f.h - 1 - 5);
        for (dx, dy) in [(-3, -3), (3, 3), (-3, 3), (3, -3), (0, 0)] {
            assert!(
                close_to_color(&c, cx + dx, cy + dy, col, 1),
                "cross at ({cx}, {cy}) + ({dx}, {dy})"
            );
        }
        assert!(!close_to_color(&c, cx, cy - 5, col, 1) && !close_to_color(&c, cx - 5, cy, col, 0));
        // Legend rows: the line, then one per kind of mark (above, below, flagged).
        let plain = fig(false, false).render();
        let ff = frame(&plain);
        if let Some(dir) = std::env::var_os("RAILSWEEP_KEEP_PLOT") {
            plain
                .write_png(&Path::new(&dir).join("marks-plain.png"))
                .unwrap();
        }
        assert_eq!(ff.y, f.y);
        const ROW: u32 = GLYPH_SIZE as u32 + 2;
        // Without bounds the flagged cross is still a row.
        assert_eq!(legend_box(&c).h, legend_box(&plain).h + 2 * ROW as i32);
        // The line rises to the upper right: the legend keeps off it, in the upper left
        // (matplotlib's "best"); with the bounds' triangles at the top it is clear of
        // the data at the upper right.
        assert!(
            legend_box(&plain).x < ff.x + ff.w / 2,
            "{:?}",
            legend_box(&plain)
        );
        assert!(legend_box(&c).x > f.x + f.w / 2, "{:?}", legend_box(&c));
        // Without bounds, +inf and -inf are breaks: nothing at their x, and the axis
        // is the values' own (0 to 5, and its margins).
        let pxp = |x: f64| (ff.x as f64 + 0.5 + (x + 0.5) / 11.0 * (ff.w - 1) as f64) as i32;
        let top =
            |x: f64| (ff.y..ff.y + ff.h).find(|&r| plain.pixel(pxp(x) as u32, r as u32) == col);
        assert_eq!(top(5.0), None, "a break at x = 5");
        assert_eq!(top(7.0), None, "a break at x = 7");
        // The top value, 5, lies the margin (0.25 of 5.5) below the top.
        let below_top = (0.25 / 5.5 * (ff.h - 1) as f64) as i32;
        assert!(
            top(10.0).is_some_and(|r| (r - ff.y - below_top).abs() <= 2),
            "the values reach the top, but for its margin: {:?}",
            top(10.0)
        );
    }

    /// The four shapes are told apart: probes at offsets (2.6, 2.6), (0, 3.8) and
    /// (1.9, 1.9) from the centre, radius 3.5, fall inside a different set of them.
    #[test]
    fn the_marker_shapes_differ() {
        let inside = super::super::raster::inside_polygon;
        let probes = [(2.6, 2.6), (0.0, 3.8), (1.9, 1.9)];
        let signature = |s: Shape| {
            let poly = s.polygon((0.0, 0.0), MARKER_RADIUS);
            probes.map(|p| inside(&poly, p))
        };
        assert_eq!(signature(Shape::Circle), [false, false, true]);
        assert_eq!(signature(Shape::Square), [true, false, true]);
        assert_eq!(signature(Shape::Diamond), [false, true, true]);
        assert_eq!(signature(Shape::Plus), [false, true, false]);
        assert_eq!(
            SHAPES,
            [Shape::Circle, Shape::Square, Shape::Diamond, Shape::Plus]
        );
    }

    /// A sweep's few computed points carry markers (ink 3 px off a horizontal line at
    /// each point, none between them); a trace of hundreds of samples is a line alone;
    /// the legend's swatch carries its series' marker too.
    #[test]
    fn a_few_points_carry_markers_and_a_dense_trace_none() {
        let fig = |n: usize| {
            let x: Vec<f64> = (0..n).map(|i| i as f64 * 10.0 / (n - 1) as f64).collect();
            let mut y = vec![1.0; n];
            // The axis 0..2 from two lone points at the ends, the line at 1 between
            // them, clear of the frame (which `frame` finds by its edges' pixels).
            (y[0], y[1], y[n - 2], y[n - 1]) = (0.0, f64::NAN, f64::NAN, 2.0);
            if n > 300 {
                // Point 200 alone between breaks.
                for k in [197, 198, 199, 201, 202, 203] {
                    y[k] = f64::NAN;
                }
            }
            Figure {
                width: 700,
                height: 400,
                panels: vec![Panel {
                    series: vec![Series::new("a", x, y)],
                    ..Panel::default()
                }],
                ..Figure::default()
            }
        };
        let inked = |c: &Canvas, x: i32, y: i32| {
            let p = c.pixel(x as u32, y as u32);
            (0..3).map(|k| 255 - p[k] as i32).sum::<i32>() > 60 && p != GRID
        };
        for (n, marked) in [(11, true), (400, false)] {
            let c = fig(n).render();
            let f = frame(&c);
            assert!(f.w > 600 && f.h > 300, "{n} points: frame {f:?}");
            let px = |x: f64| (f.x as f64 + 0.5 + (x + 0.5) / 11.0 * (f.w - 1) as f64) as i32;
            // The line's top row, midway between the points at x = 5 and 6.
            let col = px(5.5);
            let top = (f.y..f.y + f.h)
                .find(|&r| c.pixel(col as u32, r as u32) == series_color(0))
                .expect("the line at y = 1");
            // (x = 5 is next to the lone point 200 of the dense trace.)
            for k in [2, 3, 4, 6, 7] {
                let x = px(k as f64);
                let above = (top - 3..top - 1).any(|r| inked(&c, x, r));
                assert_eq!(above, marked, "{n} points: marker at x = {k}");
            }
            assert!(
                !(top - 3..top - 1).any(|r| inked(&c, col, r)),
                "ink between points"
            );
            if !marked {
                // Unmarked, a lone point is a dot 3 px in radius, not a 2 px speck.
                let x = px(200.0 * 10.0 / (n - 1) as f64);
                let wide = (top - 1..=top + 1)
                    .map(|r| (x - 4..=x + 4).filter(|&xx| inked(&c, xx, r)).count())
                    .max()
                    .unwrap();
                assert!(wide >= 5, "a speck at point 200: {wide} px");
            }
            // The legend swatch (its line at the first row's middle): ink 3 px over
            // it only when marked.
            let lb = legend_box(&c);
            let ly = lb.y + 3 + (GLYPH_SIZE + 2) / 2;
            let lx = (lb.x..lb.x + lb.w)
                .find(|&x| (ly - 1..=ly).any(|r| c.pixel(x as u32, r as u32) == series_color(0)))
                .expect("the legend's swatch line");
            let swatch_mid = lx + 9;
            assert_eq!(
                (ly - 4..ly - 1).any(|r| inked(&c, swatch_mid, r)),
                marked,
                "{n} points: the swatch's marker"
            );
        }
    }

    /// A series that draws nothing (every value empty, none marked) says so in its
    /// legend row, "(no value)": the row widens the legend by that text's width.
    #[test]
    fn a_series_that_draws_nothing_says_so_in_the_legend() {
        let x: Vec<f64> = (0..5).map(f64::from).collect();
        let fig = |y: Vec<f64>| Figure {
            width: 600,
            height: 400,
            panels: vec![Panel {
                series: vec![
                    Series::new("a", x.clone(), x.clone()),
                    Series::new("b", x.clone(), y),
                ],
                ..Panel::default()
            }],
            ..Figure::default()
        };
        let drawn = legend_box(&fig(vec![1.0; 5]).render());
        let empty = legend_box(&fig(vec![f64::NAN; 5]).render());
        assert_eq!(
            empty.w - drawn.w,
            Canvas::text_width("b (no value)", 1) - Canvas::text_width("b", 1)
        );
    }

    /// The legend keeps off lines as well as points: a line along the top to the upper
    /// right corner, with one point there, outweighs two lone points in the upper left
    /// (matplotlib's "best" counts the line's stretches in a box too).
    #[test]
    fn the_legend_keeps_off_lines_not_only_points() {
        let nan = f64::NAN;
        let series = |label: &str, x: Vec<f64>, y: Vec<f64>| Series::new(label, x, y);
        let fig = Figure {
            width: 600,
            height: 400,
            panels: vec![Panel {
                series: vec![
                    // Two lone points in the upper left, two in each lower corner.
                    series(
                        "points at the upper left",
                        vec![0.0, 0.1, 0.2],
                        vec![10.0, nan, 10.0],
                    ),
                    series(
                        "points in the lower corners",
                        vec![0.0, 0.1, 0.2, 9.8, 9.9, 10.0],
                        vec![0.0, nan, 0.0, 0.0, nan, 0.0],
                    ),
                    // A line along the top from the middle to the upper right corner.
                    series(
                        "a line to the upper right",
                        vec![5.0, 10.0],
                        vec![10.0, 10.0],
                    ),
                ],
                ..Panel::default()
            }],
            ..Figure::default()
        };
        let c = fig.render();
        let (f, b) = (frame(&c), legend_box(&c));
        assert!(
            b.x < f.x + f.w / 2 && b.y < f.y + f.h / 2,
            "legend at {b:?} in {f:?}"
        );
    }

    /// The legend's box, in whichever corner it went: the bounding box of the runs of
    /// its border's colour at least 20 px long (its top and bottom edges; text's
    /// anti-aliasing has pixels of that grey too, never such a run).
    fn legend_box(c: &Canvas) -> Rect {
        let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
        for y in 0..c.height {
            let mut run = 0;
            for x in 0..c.width {
                run = if c.pixel(x, y) == LEGEND_BORDER {
                    run + 1
                } else {
                    0
                };
                if run >= 20 {
                    (x0, y0, x1, y1) = (x0.min(x + 1 - run), y0.min(y), x1.max(x), y1.max(y));
                }
            }
        }
        assert!(x0 <= x1, "no legend");
        Rect::new(
            x0 as i32,
            y0 as i32,
            (x1 - x0 + 1) as i32,
            (y1 - y0 + 1) as i32,
        )
    }

    #[test]
    fn empty_and_degenerate_panels() {
        let fig = Figure {
            width: 500,
            height: 600,
            title: "Degenerate cases".into(),
            subtitle: String::new(),
            panels: vec![
                Panel {
                    title: "empty".into(),
                    x_label: "t [s]".into(),
                    y_label: "y [m]".into(),
                    series: vec![Series::new("nothing", vec![], vec![])],
                    x_log: false,
                    ..Panel::default()
                },
                Panel {
                    title: "all NaN".into(),
                    series: vec![Series::new("nan", vec![0.0, 1.0], vec![f64::NAN; 2])],
                    ..Panel::default()
                },
                Panel {
                    title: "constant".into(),
                    series: vec![Series::new("c", vec![0.0, 1.0, 2.0], vec![3.0; 3])],
                    ..Panel::default()
                },
                Panel {
                    title: "tiny".into(),
                    series: vec![Series::new(
                        "um",
                        (0..100).map(|i| i as f64 * 0.01).collect(),
                        (0..100).map(|i| 1e-6 * (i as f64 * 0.3).sin()).collect(),
                    )],
                    ..Panel::default()
                },
                Panel::default(),
            ],
        };
        let c = fig.render();
        assert_eq!((c.width, c.height), (500, 600));
        if let Some(dir) = std::env::var_os("RAILSWEEP_KEEP_PLOT") {
            c.write_png(&Path::new(&dir).join("degenerate.png"))
                .unwrap();
        }
        // The first panel must show the frame and the note in grey.
        let top = &c.rgba[..(c.width * 120 * 4) as usize];
        assert!(top.chunks(4).any(|p| p == NOTE));
        assert!(top.chunks(4).any(|p| p == FRAME));
        // Tiny sizes must not panic.
        for (w, h) in [(0, 0), (1, 1), (10, 300), (300, 10), (40, 40)] {
            let mut f = fig.clone();
            f.width = w;
            f.height = h;
            let c = f.render();
            assert_eq!(c.rgba.len(), (w * h * 4) as usize);
        }
    }

    /// Regression (dcw-conicity-vs-clutch's subtitle ended "…clutch slip torque = 0
    /// N·m, coupling d…", hiding the damping that fixes its slice): a subtitle too
    /// long for a line is broken after its commas, every item whole, each line within
    /// the width; past [`SUBTITLE_LINES`] lines the last is cut.
    #[test]
    fn regression_a_long_subtitle_is_wrapped_after_its_commas_not_cut() {
        let text = "preset wu-dcw-2014, wheelset kind = DCW, creep law = saturated, \
                    flange contact = on, clutch slip torque = 0 N·m, \
                    coupling damping d = 1 kN·m·s/rad";
        let w = Canvas::text_width(text, 1);
        for (max, n) in [(w, 1), (w * 3 / 4, 2), (w * 9 / 20, 3)] {
            let lines = wrap_text(text, max, SUBTITLE_LINES);
            assert_eq!(lines.join(" "), text, "{max}: {lines:?}");
            assert_eq!(lines.len(), n, "{max}: {lines:?}");
            for (i, l) in lines.iter().enumerate() {
                assert!(Canvas::text_width(l, 1) <= max, "{l}");
                assert_eq!(l.ends_with(','), i + 1 < lines.len(), "{l}");
            }
        }
        // Too narrow for three lines: the third is cut with an ellipsis.
        let lines = wrap_text(text, w / 5, SUBTITLE_LINES);
        assert_eq!(lines.len(), 3);
        assert!(lines[2].ends_with('\u{2026}'), "{lines:?}");
        assert_eq!(lines[0], "preset wu-dcw-2014,");
        assert!(wrap_text("", 100, 3).is_empty());
        // The stretch of the run follows the fixed values after a semicolon, which
        // breaks a line as a comma does, and stays at its end.
        let text = "preset cho-kwak-2012, flange contact = off, wheelset kind = solid; \
                    t = 14.75 to 19.67 s (the last quarter of the run)";
        let head = "preset cho-kwak-2012, flange contact = off, wheelset kind = solid;";
        let lines = wrap_text(text, Canvas::text_width(head, 1), SUBTITLE_LINES);
        assert_eq!(
            lines,
            [head, "t = 14.75 to 19.67 s (the last quarter of the run)"],
            "{lines:?}"
        );
        let w = Canvas::text_width(text, 1);
        assert_eq!(wrap_text(text, w, SUBTITLE_LINES), [text]);
    }

    /// A subtitle is a grey line between the title and the panels, which move down by
    /// its line (a line plot of a map names its fixed values there, as a heat map).
    #[test]
    fn a_subtitle_is_a_grey_line_under_the_title() {
        let mut fig = sample_figure();
        let plain = fig.render();
        fig.subtitle = "preset cho-kwak-2012, speed V = 120 km/h".into();
        let sub = fig.render();
        let top = PAD + 2 + super::super::font::line_height(2) + 2;
        let band = top..top + super::super::font::line_height(1);
        let row = |c: &Canvas, y: i32| -> Vec<[u8; 4]> {
            (0..c.width).map(|x| c.pixel(x, y as u32)).collect()
        };
        let inked: Vec<[u8; 4]> = band.clone().flat_map(|y| row(&sub, y)).collect();
        assert!(inked.iter().any(|p| p[0] < 200), "no subtitle drawn");
        // Grey text over white: nothing darker than its colour, unlike the title's.
        assert!(
            inked.iter().all(|p| p[0] >= NOTE[0]),
            "the subtitle is not grey"
        );
        // The panels below start one line lower: the subtitle's rows pushed them.
        let first_ink = |c: &Canvas, from: i32| {
            (from..c.height as i32)
                .find(|&y| row(c, y).iter().any(|p| *p != BACKGROUND))
                .unwrap()
        };
        assert_eq!(
            first_ink(&sub, band.end) - first_ink(&plain, top),
            super::super::font::line_height(1) + 2
        );
    }

    fn sample_figure() -> Figure {
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.02).collect();
        let series = (0..12)
            .map(|k| {
                Series::new(
                    format!("wheelset {k}"),
                    t.clone(),
                    t.iter()
                        .map(|&t| 1e-3 * (t * (1.0 + k as f64 * 0.3)).sin() * (-0.1 * t).exp())
                        .collect(),
                )
            })
            .collect();
        Figure {
            width: 800,
            height: 600,
            title: "Lateral displacement".into(),
            subtitle: String::new(),
            panels: vec![
                Panel {
                    title: "Front wheelset".into(),
                    x_label: "time [s]".into(),
                    y_label: "y [m]".into(),
                    series,
                    x_log: false,
                    ..Panel::default()
                },
                Panel {
                    title: "Yaw".into(),
                    x_label: "time [s]".into(),
                    y_label: "psi [rad]".into(),
                    series: vec![Series::new(
                        "psi",
                        t.clone(),
                        t.iter().map(|&t| 2e-6 * (t * 3.0).cos()).collect(),
                    )],
                    x_log: false,
                    ..Panel::default()
                },
            ],
        }
    }

    #[test]
    fn deterministic_png_bytes() {
        let fig = sample_figure();
        let a = fig.render().encode_png().unwrap();
        let b = fig.clone().render().encode_png().unwrap();
        assert_eq!(a, b);
        // Different data gives a different image.
        let mut other = fig.clone();
        other.panels[1].series[0].y[10] = 1.0;
        assert_ne!(a, other.render().encode_png().unwrap());
    }

    #[test]
    fn save_png_round_trip() {
        let dir = std::env::temp_dir().join(format!("railsweep-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("sample.png");
        let fig = sample_figure();
        fig.save_png(&path).unwrap();
        let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
        let mut reader = png::Decoder::new(file).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (800, 600));
        assert_eq!(&buf[..info.buffer_size()], &fig.render().rgba[..]);
        if let Some(keep) = std::env::var_os("RAILSWEEP_KEEP_PLOT") {
            std::fs::copy(&path, Path::new(&keep).join("sample.png")).unwrap();
        }
        let _ = std::fs::remove_dir_all(&dir);
        let err = fig
            .save_png(Path::new("/nonexistent-railsweep-dir/x/plot.png"))
            .unwrap_err();
        assert!(err
            .to_string()
            .contains("/nonexistent-railsweep-dir/x/plot.png"));
    }

    #[test]
    fn palette_is_distinct() {
        for (i, a) in PALETTE.iter().enumerate() {
            for b in &PALETTE[..i] {
                assert_ne!(a, b);
            }
        }
        assert!(PALETTE.len() >= 8);
    }
}
