//! 2-D heatmaps: a grid of values drawn as coloured cells, with axes, a
//! colour bar and a legend for missing and diverged cells.
//!
//! The colour mapping is a pure function shared with any other renderer
//! (a GPU one in particular), so that both produce identical cell colours:
//!
//! 1. The colour range `(lo, hi)` is [`Heatmap::range`] when given (and
//!    finite), otherwise the minimum and maximum of the finite values; see
//!    [`Heatmap::value_range`].
//! 2. A value `v` becomes `t = (v - lo) / (hi - lo)`, computed in `f64`, with
//!    `t = 0.5` when `hi == lo` ([`normalize`]); on a diverging map of a signed
//!    quantity, centred on zero with two slopes, `lo..0` onto `0..0.5` and `0..hi`
//!    onto `0.5..1` ([`Heatmap::scale`], [`Scale::t`]).
//! 3. `t` is looked up in a 256-entry table at index `floor(256 t)`, clamped to
//!    0..=255 (matplotlib's lookup for N = 256; [`cell_index`]).
//!
//! Cells flagged as diverged are drawn in the colormap's hatch colour
//! ([`hatch_colors`]: [`DIVERGED_COLOR`], or [`HATCH_DARK`] over the diverging map;
//! hatched in the full picture) and cells without a value (`NaN`) in
//! [`NO_VALUE_COLOR`].
//!
//! ```no_run
//! use railsweep::render::{HeatAxis, Heatmap};
//! let x = HeatAxis::new_log("conicity [-]", vec![0.01, 0.1, 1.0]);
//! let y = HeatAxis::new("mass [t]", vec![10.0, 20.0]);
//! let mut map = Heatmap::new(x, y, vec![100.0, 150.0, 180.0, 90.0, f64::NAN, 200.0]);
//! map.title = "Critical speed".into();
//! map.colorbar_label = "linear critical speed [km/h]".into();
//! map.save_png(std::path::Path::new("heatmap.png")).unwrap();
//! ```

use std::path::Path;

pub use super::colormap::Colormap;
use super::contour::{contour_lines, Side};
use super::lines::Lines;
use super::plot::{draw_centered, fit_text, nice_ticks};
use super::raster::{Canvas, Rect, RenderError, GLYPH_SIZE};

/// Colour of cells without a value (`NaN`) over viridis and cividis: a light grey,
/// far from every entry of those maps ([`no_value_color`]).
pub const NO_VALUE_COLOR: [u8; 4] = [205, 205, 205, 255];

/// Colour of cells without a value over the diverging map: a mid grey. The light
/// grey lies 36 RGB steps from its light blue (entry 94, `#bddbea`), close enough to
/// be read as a small negative value.
pub const NO_VALUE_MID: [u8; 4] = [128, 128, 128, 255];

/// The colour of cells (and points) without a value over `colormap`: at least 60 RGB
/// steps from every entry of its map and from its hatch's stripes
/// (`tests::hatching_is_far_from_every_colour_of_its_map`).
pub fn no_value_color(colormap: Colormap) -> [u8; 4] {
    if colormap.is_diverging() {
        NO_VALUE_MID
    } else {
        NO_VALUE_COLOR
    }
}

/// Colour of diverged cells in [`Heatmap::cells_rgba`] and the dark stripes
/// of their hatching in [`Heatmap::render`].
pub const DIVERGED_COLOR: [u8; 4] = [150, 0, 24, 255];

/// The light stripes of the diverged-cell hatching.
pub const DIVERGED_LIGHT: [u8; 4] = [240, 170, 170, 255];

/// The dark stripes of the hatching over the diverging map (near-black).
pub const HATCH_DARK: [u8; 4] = [40, 40, 40, 255];

/// The light stripes of the hatching over the diverging map (yellow).
pub const HATCH_LIGHT: [u8; 4] = [255, 214, 0, 255];

/// The stripes (dark, light) of the hatching of diverged cells over `colormap`: dark
/// red and pink over viridis and cividis, which hold no red; black and yellow over
/// the diverging map, whose top end is a dark red (`#67001f`): hatched in red there,
/// a diverged cell of the quickstart's growth-rate map read as a fast-growing one.
/// Each stripe is far from every entry of its map
/// (`tests::hatching_is_far_from_every_colour_of_its_map`).
pub fn hatch_colors(colormap: Colormap) -> ([u8; 4], [u8; 4]) {
    if colormap.is_diverging() {
        (HATCH_DARK, HATCH_LIGHT)
    } else {
        (DIVERGED_COLOR, DIVERGED_LIGHT)
    }
}

/// The hatch's dark stripe as the caption names it ([`hatch_colors`]).
pub fn hatch_name(colormap: Colormap) -> &'static str {
    if colormap.is_diverging() {
        "black"
    } else {
        "dark red"
    }
}

/// The hatch's light stripe as the caption names it ([`hatch_colors`]): the colour of
/// a point of the second hatched status ([`FLAG_HATCH_BACK`]).
pub fn hatch_light_name(colormap: Colormap) -> &'static str {
    if colormap.is_diverging() {
        "yellow"
    } else {
        "pink"
    }
}

/// The colour of cells (and points) of value `+inf`, beyond the colour bar's top end
/// (a critical speed above the range searched), over a sequential map: white, the
/// lightness ramp continued past viridis's and cividis's light yellow. matplotlib's
/// `Colormap.set_over`; the colour bar shows it in a triangle above its top
/// (`extend = "max"`).
pub const OVER_COLOR: [u8; 4] = [255, 255, 255, 255];

/// The colour of cells of value `-inf`, beyond the colour bar's bottom end, over a
/// sequential map: black, past the maps' dark blue and violet (`set_under`).
pub const UNDER_COLOR: [u8; 4] = [0, 0, 0, 255];

/// The colour beyond the top end of a diverging map, both of whose ends are dark:
/// ColorBrewer PRGn's dark green (`#1b7837`), a hue RdBu does not hold.
pub const OVER_DIVERGING: [u8; 4] = [0x1b, 0x78, 0x37, 255];

/// The colour beyond the bottom end of a diverging map: PRGn's dark purple (`#762a83`).
pub const UNDER_DIVERGING: [u8; 4] = [0x76, 0x2a, 0x83, 255];

/// The colours (over, under) of the values beyond the colour bar's ends over
/// `colormap` (`+inf` and `-inf`: beyond the range searched). Each is at least 60
/// RGB steps from every entry of its map, from its no-value grey and from its hatch's
/// stripes (`tests::beyond_colours_are_far_from_every_other_colour_of_their_map`), so
/// that a speed found just below the top of the search does not read as "stable to
/// the top" (matplotlib's default over colour is the top entry, which it did).
pub fn beyond_colors(colormap: Colormap) -> ([u8; 4], [u8; 4]) {
    if colormap.is_diverging() {
        (OVER_DIVERGING, UNDER_DIVERGING)
    } else {
        (OVER_COLOR, UNDER_COLOR)
    }
}

/// The over and under colours as a caption names them ([`beyond_colors`]).
pub fn beyond_names(colormap: Colormap) -> (&'static str, &'static str) {
    if colormap.is_diverging() {
        ("dark green", "purple")
    } else {
        ("white", "black")
    }
}

/// Value of [`Heatmap::flags`] marking a diverged cell: hatched in stripes rising to
/// the right (matplotlib's hatch `/`), the first of a map's hatched statuses.
pub const FLAG_DIVERGED: u8 = 1;
/// Value of [`Heatmap::flags`] marking a cell of a map's second hatched status (the
/// growth rate's limit cycles, beside its diverged runs): hatched in stripes falling
/// to the right (matplotlib's `\\`), named by [`Heatmap::hatched_back_label`]; a point
/// of it is drawn in the hatch's light colour.
pub const FLAG_HATCH_BACK: u8 = 2;
/// Bit of [`Heatmap::flags`] marking a cell whose value carries a caveat (named by
/// [`Heatmap::marked_label`]): a white dot at its centre over whatever the cell shows,
/// where the cells are at least [`MARK_MIN_CELL`] px; it combines with the others
/// (`FLAG_DIVERGED | FLAG_MARKED`). Cells only: the data layer does not see it.
pub const FLAG_MARKED: u8 = 4;

/// The smallest cell [px], in both directions, that takes a [`FLAG_MARKED`] dot.
pub const MARK_MIN_CELL: i32 = 10;

/// The radius [px] of a [`FLAG_MARKED`] dot.
const MARK_RADIUS: f64 = 3.5;

/// The radius [px] of a marked point's marker (a scattered point's, or a line plot's
/// point, [`FLAG_MARKED`]): larger than an unmarked one ([`POINT_RADIUS`]) by the
/// ring of its colour left round the caveat's dot ([`POINT_DOT_RADIUS`]: the colour at
/// full coverage 3 to 4 px from the centre, between the two outlines), so that the
/// dot hides neither its colour (the value, or the line) nor its shape.
pub(crate) const MARKED_POINT_RADIUS: f64 = 5.5;

/// The radius [px] of the white dot on a marked point ([`MARKED_POINT_RADIUS`]).
pub(crate) const POINT_DOT_RADIUS: f64 = 2.5;

/// The hatching a cell's (or point's) flag asks for: [`FLAG_DIVERGED`],
/// [`FLAG_HATCH_BACK`], or 0 for none (any other flag is a normal cell), whatever its
/// [`FLAG_MARKED`] bit.
fn hatching(flag: u8) -> u8 {
    match flag & !FLAG_MARKED {
        f @ (FLAG_DIVERGED | FLAG_HATCH_BACK) => f,
        _ => 0,
    }
}

const BACKGROUND: [u8; 4] = [255, 255, 255, 255];
const TEXT: [u8; 4] = [25, 25, 25, 255];
const NOTE: [u8; 4] = [120, 120, 120, 255];
const FRAME: [u8; 4] = [60, 60, 60, 255];
const PAD: i32 = 6;
const TICK_LEN: i32 = 4;
const TICK_GAP: i32 = 3;
const BAR_GAP: i32 = 14;
const BAR_WIDTH: i32 = 16;
const LEGEND_ROW: i32 = GLYPH_SIZE + 2;
const SWATCH_W: i32 = 16;
/// Length of the colour bar's extension triangles, a share of the plot box's height
/// (matplotlib's `extendfrac` default, 0.05).
const EXTEND_FRAC: f64 = 0.05;
/// Horizontal gap between panels [px].
const PANEL_GAP: i32 = 14;
/// Colour of contour lines and their labels.
const CONTOUR: [u8; 4] = [20, 20, 20, 255];
/// Width of contour lines [px] (matplotlib's default 1.5 pt at 100 dpi is 2.1 px).
const CONTOUR_WIDTH: f64 = 1.5;
/// Width of a contour line's light halo either side [px] ([`super::lines::Lines::halo`]):
/// a dark line reads on a colormap's dark end (viridis's purple) as on its light one.
const CONTOUR_HALO: f64 = 0.75;
/// Colour of a contour line's halo.
const CONTOUR_HALO_COLOR: [u8; 4] = [255, 255, 255, 255];
/// Distance between the ticks along a ticked line [px], measured along the line
/// ([`side_ticks`]; matplotlib's `TickedStroke` spaces its ticks 10 pt, 14 px at
/// 100 dpi, apart).
const TICK_SPACING: f64 = 8.0;
/// Length of a tick from the line's centre [px], square to the line.
const TICK_LENGTH: f64 = 5.0;
/// Background of a scatter plot's box.
const SCATTER_BG: [u8; 4] = [248, 248, 248, 255];
/// Radius of a scattered point [px].
const POINT_RADIUS: f64 = 3.5;

/// Maps a value to the unit interval of the colour range `lo..hi`:
/// `t = (v - lo) / (hi - lo)` in `f64`, or `0.5` when `hi == lo`.
///
/// The result is not clamped ([`Colormap::lookup`] clamps); `NaN` stays
/// `NaN`, and infinities map beyond the ends (with `hi == lo` too: a cell past the
/// colour bar is past it whatever its width).
pub fn normalize(v: f64, lo: f64, hi: f64) -> f64 {
    if v.is_infinite() {
        return v;
    }
    if hi == lo {
        return 0.5;
    }
    (v - lo) / (hi - lo)
}

/// A map's colour scale: the range `lo..hi` its colours span, and how a value maps onto
/// the colormap's unit interval ([`Scale::t`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    /// The value at the colour bar's bottom.
    pub lo: f64,
    /// The value at its top.
    pub hi: f64,
    /// Centred on zero, with two slopes (matplotlib's `TwoSlopeNorm(vcenter = 0)`):
    /// `lo..0` onto the colormap's lower half, `0..hi` onto its upper half, so that a
    /// diverging map's white is the sign change and each sign has its half of the
    /// colours whatever the other's span (`lo < 0 < hi`, [`Scale::centred`]).
    /// `false`: linear over `lo..hi` ([`normalize`]).
    pub centred: bool,
}

impl Scale {
    /// Linear over `lo..hi` ([`normalize`]).
    pub fn linear(lo: f64, hi: f64) -> Scale {
        Scale {
            lo,
            hi,
            centred: false,
        }
    }

    /// Centred on zero over `lo..hi`, `lo < 0 < hi` ([`Scale::centred`]).
    pub fn centred(lo: f64, hi: f64) -> Scale {
        debug_assert!(lo < 0.0 && hi > 0.0, "{lo} {hi}");
        Scale {
            lo,
            hi,
            centred: true,
        }
    }

    /// `v` on the colormap's unit interval, not clamped: [`normalize`] when linear;
    /// centred (`lo < 0 < hi`), `0.5 (1 - v / lo)` below zero and `0.5 (1 + v / hi)`
    /// above it (`0.5` at zero). Infinities map beyond the ends, `NaN` stays `NaN`.
    pub fn t(&self, v: f64) -> f64 {
        if !self.centred {
            return normalize(v, self.lo, self.hi);
        }
        if v.is_infinite() {
            return v;
        }
        if v < 0.0 {
            0.5 * (1.0 - v / self.lo)
        } else if v > 0.0 {
            0.5 * (1.0 + v / self.hi)
        } else {
            // Zero, or `NaN`.
            v + 0.5
        }
    }
}

// ---------------------------------------------------------------------------
// Data model
// ---------------------------------------------------------------------------

/// One axis of a [`Heatmap`]: the coordinates of the grid points (cell
/// centres), used for tick labels.
///
/// The coordinates should be finite and strictly monotone (increasing or
/// decreasing), and positive on a logarithmic axis. Otherwise the axis is
/// labelled with cell indices `0 .. n-1` instead.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HeatAxis {
    /// Axis label, e.g. `"conicity [-]"`.
    pub label: String,
    /// Coordinate of each grid point, one per column (x) or row (y).
    pub values: Vec<f64>,
    /// Logarithmic axis: cells are spaced evenly in `log10(value)` between
    /// neighbouring grid points, and ticks sit at decades or 1-2-5 values.
    pub log: bool,
    /// Names of the grid points of a categorical axis (e.g. `solid`, `irw`, `dcw`),
    /// one per value: ticks at the cells, labelled by name. Empty for a numeric axis.
    pub categories: Vec<String>,
}

impl HeatAxis {
    /// A linear axis.
    pub fn new(label: impl Into<String>, values: Vec<f64>) -> Self {
        HeatAxis {
            label: label.into(),
            values,
            log: false,
            categories: Vec::new(),
        }
    }

    /// A logarithmic axis.
    pub fn new_log(label: impl Into<String>, values: Vec<f64>) -> Self {
        HeatAxis {
            log: true,
            ..HeatAxis::new(label, values)
        }
    }

    /// A categorical axis: one grid point per name.
    pub fn categorical(label: impl Into<String>, names: Vec<String>) -> Self {
        HeatAxis {
            values: (0..names.len()).map(|i| i as f64).collect(),
            categories: names,
            ..HeatAxis::new(label, Vec::new())
        }
    }

    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// True when the axis has no grid points.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

/// A 2-D grid of values drawn as colour-mapped cells.
///
/// The grid has `nx = x.values.len()` columns and `ny = y.values.len()`
/// rows. Missing entries of `values` (when it is shorter than `nx * ny`)
/// count as `NaN`; extra entries are ignored. See the [module
/// documentation](self) for the colour mapping.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Title drawn (at title size when it fits) across the top; empty for none.
    pub title: String,
    /// A line under the title (the fixed parameter values); empty for none.
    pub subtitle: String,
    /// The horizontal axis: one grid point per column, left to right.
    pub x: HeatAxis,
    /// The vertical axis: one grid point per row, row 0 at the bottom.
    pub y: HeatAxis,
    /// Cell values, row-major: `values[iy * nx + ix]`. `NaN` means no value
    /// (drawn in [`NO_VALUE_COLOR`]); `+inf` / `-inf` take the top / bottom
    /// colour.
    pub values: Vec<f64>,
    /// Per-cell flags, empty or `nx * ny` long (same order as `values`):
    /// [`FLAG_DIVERGED`] (1) marks a diverged cell, [`FLAG_HATCH_BACK`] (2) a cell of
    /// the second hatched status, anything else is normal.
    /// Flags override values. A missing entry counts as normal.
    pub flags: Vec<u8>,
    /// Panels drawn side by side on one colour scale, each with its own cells (same
    /// grid); when empty, one panel of `values` and `flags`.
    pub panels: Vec<HeatPanel>,
    /// Iso-lines drawn over the cells, each labelled.
    pub contours: Vec<ContourLevel>,
    /// A line drawn over the cells from each panel's [`HeatPanel::boundary`] field, at
    /// its level, unlabelled and named in the legend (a map's stability boundary);
    /// `None` for none.
    pub boundary: Option<BoundaryLine>,
    /// What the legend calls hatched cells (default, when empty: "diverged").
    pub hatched_label: String,
    /// What the legend calls the cells hatched the other way ([`FLAG_HATCH_BACK`];
    /// default, when empty: "limit cycle").
    pub hatched_back_label: String,
    /// What the legend calls grey cells (or points) without a value (default, when
    /// empty: "no value"; a map names the reasons: `no value (undetermined)`).
    pub no_value_label: String,
    /// What the legend calls cells (or points) of value `+inf`, drawn in the over
    /// colour ([`beyond_colors`]), beyond the colour bar, which shows it in a triangle
    /// past its top (a critical speed above the range searched: matplotlib's
    /// `set_over` and `extend = "max"`); empty: no entry.
    pub above_label: String,
    /// What the legend calls cells of value `-inf`, in the under colour; empty: none.
    pub below_label: String,
    /// What the legend calls the dotted cells ([`FLAG_MARKED`]); empty: no dots.
    pub marked_label: String,
    /// Scattered points instead of cells (a sampled sweep): `(x, y, value, flag)` in
    /// axis units, the flag as [`Heatmap::flags`]'; the axes' values then only span the
    /// range. Drawn as discs coloured by value, grey without a value, in the
    /// hatching's dark colour where flagged [`FLAG_DIVERGED`], its light colour where
    /// [`FLAG_HATCH_BACK`]; one with a value and the [`FLAG_MARKED`] bit larger, with
    /// the caveat's white dot ([`MARKED_POINT_RADIUS`]), where
    /// [`Heatmap::marked_label`] names it.
    pub points: Vec<(f64, f64, f64, u8)>,
    /// The shape of each of [`Heatmap::points`], an index into [`Marker::ALL`] (a
    /// sampled choice axis the map does not show: the point's value's position in
    /// its list); empty (or short): discs.
    pub point_markers: Vec<u8>,
    /// The legend's words for each shape of [`Marker::ALL`] the points take, in order
    /// ("IRW"); empty: no marker entries.
    pub marker_labels: Vec<String>,
    /// What the shapes tell apart, the legend's words before them ("wheelset kind").
    pub marker_title: String,
    /// Label of the colour bar, e.g. `"linear critical speed [km/h]"`.
    pub colorbar_label: String,
    /// Colour range `(lo, hi)`; `None` (or a non-finite pair) uses the
    /// minimum and maximum of the finite values. A reversed pair is swapped.
    pub range: Option<(f64, f64)>,
    /// The colour map.
    pub colormap: Colormap,
    /// The values are a signed quantity whose sign matters (a growth rate): a
    /// diverging colormap is then centred on zero, its white the sign change
    /// (default). `false` (a magnitude drawn in a diverging map because the user chose
    /// one): the map spans the values, as matplotlib's `imshow` without a norm.
    pub signed: bool,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Heatmap {
    /// A heatmap of `values` on the grid spanned by `x` and `y`, 800x600
    /// pixels, viridis, automatic range, no flags, title or colour bar label.
    pub fn new(x: HeatAxis, y: HeatAxis, values: Vec<f64>) -> Self {
        Heatmap {
            title: String::new(),
            subtitle: String::new(),
            x,
            y,
            values,
            flags: Vec::new(),
            panels: Vec::new(),
            contours: Vec::new(),
            boundary: None,
            hatched_label: String::new(),
            hatched_back_label: String::new(),
            no_value_label: String::new(),
            above_label: String::new(),
            marked_label: String::new(),
            below_label: String::new(),
            points: Vec::new(),
            point_markers: Vec::new(),
            marker_labels: Vec::new(),
            marker_title: String::new(),
            colorbar_label: String::new(),
            range: None,
            colormap: Colormap::Viridis,
            signed: true,
            width: 800,
            height: 600,
        }
    }

    /// Grid size `(nx, ny)`.
    pub fn dims(&self) -> (usize, usize) {
        (self.x.len(), self.y.len())
    }

    /// Number of cells, `nx * ny` (0 on overflow).
    fn cell_count(&self) -> usize {
        let (nx, ny) = self.dims();
        nx.checked_mul(ny).unwrap_or(0)
    }

    /// Value of cell `i` (row-major), `NaN` when missing.
    fn value(&self, i: usize) -> f64 {
        self.values.get(i).copied().unwrap_or(f64::NAN)
    }

    /// True when cell `i` (row-major) is hatched (either way).
    pub fn is_diverged(&self, i: usize) -> bool {
        self.flags.get(i).is_some_and(|&f| hatching(f) != 0)
    }

    /// The colour range used for the cells: [`Heatmap::range`] when both
    /// ends are finite (sorted), else the min and max of the finite cell
    /// values (diverged cells included), else `None`.
    pub fn value_range(&self) -> Option<(f64, f64)> {
        if let Some((a, b)) = self.range {
            if a.is_finite() && b.is_finite() {
                return Some((a.min(b), a.max(b)));
            }
        }
        let n = self.cell_count();
        let mut r: Option<(f64, f64)> = None;
        let all = self
            .values
            .iter()
            .take(n)
            .chain(self.panels.iter().flat_map(|p| p.values.iter().take(n)))
            .chain(self.points.iter().map(|p| &p.2));
        for &v in all {
            if v.is_finite() {
                r = Some(match r {
                    None => (v, v),
                    Some((lo, hi)) => (lo.min(v), hi.max(v)),
                });
            }
        }
        // A diverging map of a signed quantity is centred on zero ([`Heatmap::scale`]):
        // each sign spans its own values; a sign no value has mirrors the other's, so
        // that a map of one sign shows the other half of its colours unused.
        if self.centred() {
            r = r.map(|(lo, hi)| {
                let (neg, pos) = ((-lo).max(0.0), hi.max(0.0));
                match (neg > 0.0, pos > 0.0) {
                    (true, true) => (-neg, pos),
                    _ => (-neg.max(pos), neg.max(pos)),
                }
            });
        }
        r
    }

    /// Whether the colours are centred on zero: a diverging map of a signed quantity.
    fn centred(&self) -> bool {
        self.colormap.is_diverging() && self.signed
    }

    /// The colour scale of the cells: [`Heatmap::value_range`], centred on zero with
    /// two slopes for a diverging map of a signed quantity ([`Scale::centred`]: the
    /// quantity's sign change is the map's white, and each sign has half the colours:
    /// on one symmetric about zero the quickstart's three growing cells, +0.03 to +0.13
    /// 1/s beside decay rates down to −4.8 1/s, were drawn near-white), linear
    /// otherwise (and over a range given that does not span zero); `None` without a
    /// range.
    pub fn scale(&self) -> Option<Scale> {
        self.value_range().map(|(lo, hi)| {
            // A range given that does not span zero stays linear.
            if self.centred() && lo < 0.0 && hi > 0.0 {
                Scale::centred(lo, hi)
            } else {
                Scale::linear(lo, hi)
            }
        })
    }

    /// The RGBA colour of cell `i` (row-major) with colour range `(lo, hi)`.
    fn cell_color(&self, i: usize, scale: Scale) -> [u8; 4] {
        if self.is_diverged(i) {
            return hatch_colors(self.colormap).0;
        }
        self.value_color(self.value(i), scale)
    }

    /// The RGBA colour of value `v` with colour range `(lo, hi)`: its colormap entry,
    /// the no-value grey for `NaN`, and the over or under colour for `±inf`
    /// ([`beyond_colors`]).
    fn value_color(&self, v: f64, scale: Scale) -> [u8; 4] {
        let (over, under) = beyond_colors(self.colormap);
        if v.is_nan() {
            no_value_color(self.colormap)
        } else if v == f64::INFINITY {
            over
        } else if v == f64::NEG_INFINITY {
            under
        } else {
            let [r, g, b] = self.colormap.table()[cell_index(v, scale) as usize];
            [r, g, b, 255]
        }
    }

    /// The colour-mapped cell grid alone: an `nx` x `ny` RGBA8 image, one
    /// pixel per cell, rows stored top to bottom as in any image, so that
    /// grid row 0 is the *last* image row (row 0 at the bottom). Pixel
    /// `(ix, ny - 1 - iy)` holds cell `values[iy * nx + ix]`.
    ///
    /// This is the shared, testable core that any other renderer must
    /// reproduce exactly: diverged cells the dark of [`hatch_colors`], `NaN` cells
    /// [`no_value_color`], `±inf` cells the over and under colours
    /// ([`beyond_colors`]), all others
    /// `colormap.lookup(normalize(v, lo, hi))` with `(lo, hi)` from
    /// [`Heatmap::value_range`] (`(0, 1)` when that is `None`).
    pub fn cells_rgba(&self) -> Vec<u8> {
        let (nx, ny) = self.dims();
        let n = self.cell_count();
        let scale = self.scale().unwrap_or(Scale::linear(0.0, 1.0));
        let mut out = Vec::with_capacity(n * 4);
        for row in 0..ny {
            let iy = ny - 1 - row;
            for ix in 0..nx {
                out.extend_from_slice(&self.cell_color(iy * nx + ix, scale));
            }
        }
        out
    }

    /// Renders the full picture: title, cells scaled to the plot box
    /// (nearest neighbour; diverged cells hatched), axes with ticks at nice
    /// positions in axis units, axis labels, a colour bar with ticks and its
    /// label, and legend entries for "no value" and "diverged" cells when
    /// there are any. Never panics on odd data or tiny sizes; parts that do
    /// not fit are left out.
    pub fn render(&self) -> Canvas {
        self.render_layout(&Painter::Cpu)
            .expect("the CPU painter cannot fail")
            .0
    }

    /// [`Heatmap::render`] with the data layer (the cells) drawn by `painter`: the CPU,
    /// or the GPU kernel ([`super::gpu::MapRenderer`]); the frame is the same.
    pub fn render_on(&self, painter: &Painter<'_>) -> anyhow::Result<Canvas> {
        Ok(self.render_layout(painter)?.0)
    }

    /// Whether the [`FLAG_MARKED`] cells of panels `plot` big are dotted: every cell at
    /// least [`MARK_MIN_CELL`] px wide and tall (a box of `w` px shows `nx` cells of
    /// `floor(w / nx)` px or one more, [`ShownCells`]). Smaller cells are not dotted:
    /// a dot would cover them and their neighbours; the legend says so.
    pub fn dots_fit(&self, plot: Rect) -> bool {
        let (nx, ny) = self.dims();
        nx > 0
            && ny > 0
            && plot.w as usize / nx >= MARK_MIN_CELL as usize
            && plot.h as usize / ny >= MARK_MIN_CELL as usize
    }

    /// Renders the heatmap and writes it as PNG to `path` (atomically, see
    /// [`Canvas::write_png`]).
    pub fn save_png(&self, path: &Path) -> Result<(), RenderError> {
        self.render().write_png(path)
    }

    /// The panels drawn: [`Heatmap::panels`], or one untitled panel of
    /// [`Heatmap::values`] and [`Heatmap::flags`].
    /// [`Heatmap::panels`] is borrowed, not copied (a 4096 x 4096 map's cells are
    /// 134 MB); the single-panel form copies its cells into the one panel.
    fn panel_list(&self) -> std::borrow::Cow<'_, [HeatPanel]> {
        if self.panels.is_empty() {
            std::borrow::Cow::Owned(vec![HeatPanel {
                title: String::new(),
                values: self.values.clone(),
                flags: self.flags.clone(),
                boundary: Vec::new(),
            }])
        } else {
            std::borrow::Cow::Borrowed(&self.panels)
        }
    }

    /// Renders and also returns the first panel's plot box (where the cells are), if
    /// drawn.
    pub(crate) fn render_layout(
        &self,
        painter: &Painter<'_>,
    ) -> anyhow::Result<(Canvas, Option<Rect>)> {
        let mut canvas = Canvas::new(self.width, self.height, BACKGROUND);
        let bounds = canvas.bounds();
        let (nx, ny) = self.dims();
        let n = self.cell_count();
        let panels = self.panel_list();
        let titled = panels.iter().any(|p| !p.title.is_empty());

        // Title and subtitle (the fixed values).
        let mut top = PAD + GLYPH_SIZE / 2;
        if !self.title.is_empty() {
            let scale = if Canvas::text_width(&self.title, 2) <= bounds.w - 2 * PAD {
                2
            } else {
                1
            };
            let t = super::plot::fit_text_at(&self.title, bounds.w - 2 * PAD, scale);
            let tw = Canvas::text_width(&t, scale);
            let x = ((bounds.w - tw) / 2).max(PAD);
            canvas.draw_text(x, PAD, &t, scale, TEXT);
            top = PAD + super::font::line_height(scale) + PAD;
        }
        let subtitle = super::plot::wrap_text(
            &self.subtitle,
            bounds.w - 2 * PAD,
            super::plot::SUBTITLE_LINES,
        );
        for (i, t) in subtitle.iter().enumerate() {
            draw_centered(&mut canvas, bounds.w / 2, top - 2, t, NOTE);
            top += if i + 1 == subtitle.len() {
                GLYPH_SIZE + PAD
            } else {
                GLYPH_SIZE + 2
            };
        }
        if titled {
            top += GLYPH_SIZE + 4;
        }

        // Legend entries.
        let scatter = !self.points.is_empty();
        let shows = self.contents_of(&panels);
        let Contents {
            no_value: has_nan,
            hatched: has_div,
            hatched_back: has_back,
            above: has_above,
            below: has_below,
            boundary: has_boundary,
            ..
        } = shows;
        // The shapes the points take, each with its words.
        let shapes: Vec<(Marker, &str)> = self.shapes_shown();
        let has_legend = has_nan
            || has_div
            || has_back
            || has_boundary
            || has_above
            || has_below
            || shows.marked
            || !shapes.is_empty();

        // Vertical layout.
        let mut bottom = TICK_LEN + TICK_GAP + GLYPH_SIZE + PAD;
        if !self.x.label.is_empty() {
            bottom += GLYPH_SIZE + 5;
        }
        if has_legend {
            bottom += LEGEND_ROW + 2;
        }
        let plot_y = top;
        let plot_h = bounds.h - bottom - plot_y;
        if plot_h < 4 {
            return Ok((canvas, None));
        }

        let scale = self.scale();
        let x_map = AxisMap::new(&self.x);
        let y_map = AxisMap::new(&self.y);
        let fits_y = |ticks: &[Tick]| spacing_ok(ticks, plot_h, |_, _| GLYPH_SIZE + 4);
        let y_ticks = y_map.ticks(fits_y);
        // The colour bar's extensions: a triangle in the over (under) colour past its
        // top (bottom) where some cell lies beyond it, as matplotlib's `extend`, each
        // [`EXTEND_FRAC`] of the box's height; the bar between them.
        let ext = ((plot_h as f64 * EXTEND_FRAC).round() as i32).max(6);
        let ext_top = if has_above { ext } else { 0 };
        let ext_bottom = if has_below { ext } else { 0 };
        let bar_h = plot_h - ext_top - ext_bottom;
        if bar_h < 4 {
            return Ok((canvas, None));
        }
        let bar_ticks = scale.map(|s| colorbar_ticks(s, bar_h));
        let label_w = |ticks: &[Tick]| {
            ticks
                .iter()
                .map(|t| Canvas::text_width(&t.label, 1))
                .max()
                .unwrap_or(0)
        };

        // Horizontal layout: the y axis, the panels side by side, the colour bar.
        let mut left = PAD;
        if !self.y.label.is_empty() {
            left += GLYPH_SIZE + 5;
        }
        left += label_w(&y_ticks) + TICK_GAP + TICK_LEN + 1;
        let mut right = PAD + BAR_GAP + BAR_WIDTH + TICK_LEN + TICK_GAP;
        right += bar_ticks.as_deref().map(label_w).unwrap_or(0);
        if !self.colorbar_label.is_empty() {
            right += 6 + GLYPH_SIZE;
        }
        let np = panels.len() as i32;
        let gaps = PANEL_GAP * (np - 1);
        let plot_w = (bounds.w - right - left - gaps) / np;
        if plot_w < 4 {
            return Ok((canvas, None));
        }
        let boxes: Vec<Rect> = (0..np)
            .map(|k| Rect::new(left + k * (plot_w + PANEL_GAP), plot_y, plot_w, plot_h))
            .collect();
        // Scattered points take their dots whatever their spacing (a point is its own
        // marker, not a cell its neighbours share).
        let dotted = shows.marked && (scatter || self.dots_fit(boxes[0]));

        let cells = scale.unwrap_or(Scale::linear(0.0, 1.0));
        let fits_x = |ticks: &[Tick]| {
            spacing_ok(ticks, plot_w, |a, b| {
                (Canvas::text_width(&a.label, 1) + Canvas::text_width(&b.label, 1)) / 2 + 8
            })
        };
        let x_ticks = x_map.ticks(fits_x);
        for (panel, plot) in panels.iter().zip(&boxes) {
            let plot = *plot;
            if scatter {
                canvas.fill_rect(plot, SCATTER_BG);
                self.draw_points(&mut canvas, plot, &x_map, &y_map, cells);
            } else if n > 0 {
                let size = (plot.w as u32, plot.h as u32);
                let origin = (plot.x as i64, plot.y as i64);
                let (lines, labels) = self.contours_of(panel, plot);
                let layer = match painter {
                    Painter::Cpu => {
                        panel.data_layer((nx, ny), cells, self.colormap, size, origin, &lines)
                    }
                    Painter::Gpu { renderer, ctx } => renderer
                        .data_layer(
                            ctx,
                            panel,
                            (nx, ny),
                            cells,
                            self.colormap,
                            size,
                            origin,
                            &lines,
                        )
                        .map_err(|e| super::gpu::GpuDrawError(format!("{e:#}")))?,
                };
                canvas.blit(plot.x, plot.y, plot.w as u32, plot.h as u32, &layer);
                if dotted {
                    draw_marks(&mut canvas, panel, (nx, ny), plot);
                }
                for l in &labels {
                    l.draw(&mut canvas);
                }
            } else {
                let note = fit_text("no data", plot.w - 4);
                draw_centered(
                    &mut canvas,
                    plot.x + plot.w / 2,
                    plot.y + plot.h / 2 - GLYPH_SIZE / 2,
                    &note,
                    NOTE,
                );
            }
            let frame = plot.inflate(1);
            canvas.stroke_rect(frame, FRAME);
            if !panel.title.is_empty() {
                let t = fit_text(&panel.title, plot.w);
                draw_centered(
                    &mut canvas,
                    plot.x + plot.w / 2,
                    plot.y - GLYPH_SIZE - 3,
                    &t,
                    TEXT,
                );
            }
            // X axis: ticks and their labels under every panel.
            let frame_bottom = (frame.y + frame.h - 1) as i64;
            for t in &x_ticks {
                let c = pixel_at(t.frac, plot.x, plot.w) as i64;
                canvas.vline(c, frame_bottom + 1, frame_bottom + TICK_LEN as i64, FRAME);
                let y = frame.y + frame.h + TICK_LEN + TICK_GAP - 1;
                draw_centered(&mut canvas, c as i32 + 1, y, &t.label, TEXT);
            }
        }
        let first = boxes[0];
        let last = boxes[boxes.len() - 1];
        let frame = first.inflate(1);
        let span_x = first.x;
        let span_w = last.x + last.w - first.x;
        let mut y_below = frame.y + frame.h + TICK_LEN + TICK_GAP + GLYPH_SIZE + 4;
        if !self.x.label.is_empty() {
            let t = super::plot::fit_label(&self.x.label, bounds.w - 2 * PAD);
            draw_centered(&mut canvas, span_x + span_w / 2, y_below, &t, TEXT);
            y_below += GLYPH_SIZE + 5;
        }

        // Y axis, left of the first panel.
        for t in &y_ticks {
            // frac runs bottom to top.
            let r = pixel_at(1.0 - t.frac, first.y, first.h) as i64;
            canvas.hline(
                frame.x as i64 - TICK_LEN as i64,
                frame.x as i64 - 1,
                r,
                FRAME,
            );
            let tw = Canvas::text_width(&t.label, 1);
            let x = frame.x - TICK_LEN - TICK_GAP - tw;
            let y = (r as i32 - GLYPH_SIZE / 2).clamp(0, (bounds.h - GLYPH_SIZE).max(0));
            canvas.draw_text(x, y, &t.label, 1, TEXT);
        }
        if !self.y.label.is_empty() {
            let t = super::plot::fit_label(&self.y.label, first.h);
            let tw = Canvas::text_width(&t, 1);
            canvas.draw_text_vertical(PAD, first.y + first.h / 2 + tw / 2, &t, TEXT);
        }

        // Colour bar: top = hi, bottom = lo.
        let last_frame = last.inflate(1);
        let bar = Rect::new(
            last_frame.x + last_frame.w + BAR_GAP,
            plot_y + ext_top,
            BAR_WIDTH,
            bar_h,
        );
        for py in 0..bar.h {
            let t = 1.0 - (py as f64 + 0.5) / bar.h as f64;
            let [r, g, b] = self.colormap.lookup(t).unwrap_or([0, 0, 0]);
            canvas.hline(
                bar.x as i64,
                (bar.x + bar.w - 1) as i64,
                (bar.y + py) as i64,
                [r, g, b, 255],
            );
        }
        let bar_frame = bar.inflate(1);
        canvas.stroke_rect(bar_frame, FRAME);
        let (over, under) = beyond_colors(self.colormap);
        // Each triangle's base is the frame's end row, its apex `ext` px past it on the
        // bar's axis: the frame's colour over the whole triangle, then the colour 1 px
        // inside it (over the frame's row, which it continues).
        let cx = bar_frame.x as f64 + bar_frame.w as f64 / 2.0;
        let (left, right) = (bar_frame.x as f64, (bar_frame.x + bar_frame.w) as f64);
        let (top, bottom) = (bar_frame.y as f64, (bar_frame.y + bar_frame.h) as f64);
        // (present, the end row's outer edge, its inner edge, outwards, colour)
        for (present, outer, inner, dir, color) in [
            (has_above, top, top + 1.0, -1.0, over),
            (has_below, bottom, bottom - 1.0, 1.0, under),
        ] {
            if present {
                let apex = inner + dir * (ext + 1) as f64;
                let clip = canvas.bounds();
                let edge = [(left, inner), (right, inner), (cx, apex)];
                canvas.fill_polygon(&edge, FRAME, clip);
                let fill = [
                    (left + 1.0, outer),
                    (right - 1.0, outer),
                    (cx, apex - dir * 2.2),
                ];
                canvas.fill_polygon(&fill, color, clip);
            }
        }
        let bar_right = (bar_frame.x + bar_frame.w) as i64;
        let mut label_right = bar_frame.x + bar_frame.w;
        for t in bar_ticks.iter().flatten() {
            let r = pixel_at(1.0 - t.frac, bar.y, bar.h) as i64;
            canvas.hline(bar_right, bar_right + TICK_LEN as i64 - 1, r, FRAME);
            let x = bar_frame.x + bar_frame.w + TICK_LEN + TICK_GAP;
            let y = (r as i32 - GLYPH_SIZE / 2).clamp(0, (bounds.h - GLYPH_SIZE).max(0));
            canvas.draw_text(x, y, &t.label, 1, TEXT);
            label_right = label_right.max(x + Canvas::text_width(&t.label, 1));
        }
        // Contour levels marked on the colour bar, as matplotlib's colorbar.add_lines;
        // only those some panel draws a line of (none on a categorical axis, none of a
        // level the field does not cross).
        if let Some(s) = scale {
            let drawn = self.contours.iter().zip(&shows.levels);
            for c in drawn.filter(|(_, &d)| d).map(|(c, _)| c) {
                let f = s.t(c.value);
                if (0.0..=1.0).contains(&f) && s.hi > s.lo {
                    let r = pixel_at(1.0 - f, bar.y, bar.h) as i64;
                    canvas.hline(bar.x as i64, (bar.x + bar.w - 1) as i64, r, CONTOUR);
                }
            }
        }
        if !self.colorbar_label.is_empty() {
            let t = super::plot::fit_label(&self.colorbar_label, plot_h);
            let tw = Canvas::text_width(&t, 1);
            let x = (label_right + 6).min(bounds.w - GLYPH_SIZE - 1);
            canvas.draw_text_vertical(x, plot_y + plot_h / 2 + tw / 2, &t, TEXT);
        }

        // Legend row.
        if has_legend {
            let y = y_below.min(bounds.h - LEGEND_ROW);
            let mut x = first.x;
            let hatched_label = if self.hatched_label.is_empty() {
                "diverged"
            } else {
                self.hatched_label.as_str()
            };
            let hatched_back_label = if self.hatched_back_label.is_empty() {
                "limit cycle"
            } else {
                self.hatched_back_label.as_str()
            };
            let no_value_label = if self.no_value_label.is_empty() {
                "no value"
            } else {
                self.no_value_label.as_str()
            };
            let boundary_label = self.boundary.as_ref().map_or("", |b| b.legend.as_str());
            let (over, under) = beyond_colors(self.colormap);
            let mut entries = vec![
                (has_nan, no_value_label, Swatch::NoValue),
                (has_div, hatched_label, Swatch::Hatched(false)),
                (has_back, hatched_back_label, Swatch::Hatched(true)),
                (has_above, self.above_label.as_str(), Swatch::Fill(over)),
                (has_below, self.below_label.as_str(), Swatch::Fill(under)),
                (
                    has_boundary,
                    boundary_label,
                    Swatch::Line(self.boundary.as_ref().and_then(|b| b.ticks)),
                ),
            ];
            // Marked cells too small for their dots: the words alone, saying so.
            let undotted = format!(
                "{}: not dotted (cells under {MARK_MIN_CELL} px)",
                self.marked_label
            );
            entries.push(match dotted {
                true => (true, self.marked_label.as_str(), Swatch::Mark),
                false => (shows.marked, undotted.as_str(), Swatch::Title),
            });
            // The shapes under their axis's name, as matplotlib's legend title.
            let shapes_title = format!("{}:", self.marker_title);
            if !shapes.is_empty() && !self.marker_title.is_empty() {
                entries.push((true, shapes_title.as_str(), Swatch::Title));
            }
            entries.extend(shapes.iter().map(|&(m, l)| (true, l, Swatch::Shape(m))));
            for &(present, label, swatch) in &entries {
                if !present {
                    continue;
                }
                // An entry that does not fit the width is cut with an ellipsis, or left
                // out when not even that fits.
                let label = &fit_text(label, bounds.w - PAD - (x + SWATCH_W + 6));
                if label.is_empty() {
                    break;
                }
                if swatch == Swatch::Title {
                    canvas.draw_text(x, y, label, 1, TEXT);
                    x += Canvas::text_width(label, 1) + 6;
                    continue;
                }
                let sw = Rect::new(x, y + 2, SWATCH_W, GLYPH_SIZE - 4);
                // A scattered-points map's entries show the point as drawn (as
                // matplotlib's legend of a `scatter` shows its marker), not a cell.
                let swatch = match swatch {
                    Swatch::NoValue if scatter => Swatch::Point(no_value_color(self.colormap)),
                    Swatch::Hatched(false) if scatter => {
                        Swatch::Point(hatch_colors(self.colormap).0)
                    }
                    Swatch::Hatched(true) if scatter => {
                        Swatch::Point(hatch_colors(self.colormap).1)
                    }
                    Swatch::Fill(c) if scatter => Swatch::Point(c),
                    Swatch::Mark if scatter => Swatch::MarkedPoint,
                    other => other,
                };
                let centre = (
                    sw.x as f64 + sw.w as f64 / 2.0,
                    sw.y as f64 + sw.h as f64 / 2.0,
                );
                match swatch {
                    Swatch::Point(c) => {
                        draw_marker(&mut canvas, centre, c, sw.inflate(2), Marker::Disc);
                    }
                    // A shape alone: white inside its outline (its colour is the value's).
                    Swatch::Shape(m) => {
                        draw_marker(&mut canvas, centre, BACKGROUND, sw.inflate(3), m);
                    }
                    Swatch::Mark => draw_dot(&mut canvas, centre, sw.inflate(3)),
                    // A grey point with the dot, as a marked point is drawn.
                    Swatch::MarkedPoint => {
                        let grey = no_value_color(self.colormap);
                        draw_marked_point(&mut canvas, centre, grey, sw.inflate(4), Marker::Disc);
                    }
                    Swatch::Line(ticks) => {
                        // The line as the data layer strokes it: 1.5 px, centred.
                        let cy = sw.y + sw.h / 2;
                        for sx in sw.x..sw.x + sw.w {
                            canvas.blend_pixel(sx as i64, cy as i64, CONTOUR, 1.0);
                            canvas.blend_pixel(sx as i64, cy as i64 + 1, CONTOUR, 0.5);
                        }
                        // Its ticks as [`side_ticks`] spaces them along a line drawn
                        // left to right, whose above side is its left: up.
                        if let Some(side) = ticks {
                            let (from, to) = match side {
                                Side::Above => (cy - TICK_LENGTH as i32, cy - 1),
                                Side::Below => (cy + 2, cy + 1 + TICK_LENGTH as i32),
                            };
                            let mut at = TICK_SPACING / 2.0;
                            while at < sw.w as f64 {
                                let sx = sw.x as i64 + at as i64;
                                for sy in from..=to {
                                    canvas.blend_pixel(sx, sy as i64, CONTOUR, 1.0);
                                    canvas.blend_pixel(sx + 1, sy as i64, CONTOUR, 0.5);
                                }
                                at += TICK_SPACING;
                            }
                        }
                    }
                    Swatch::Hatched(back) => {
                        let stripes = if back { hatch_back } else { hatch };
                        for sy in sw.y..sw.y + sw.h {
                            for sx in sw.x..sw.x + sw.w {
                                canvas.set_pixel(
                                    sx as i64,
                                    sy as i64,
                                    stripes(sx as i64, sy as i64, self.colormap),
                                );
                            }
                        }
                        canvas.stroke_rect(sw.inflate(1), FRAME);
                    }
                    Swatch::NoValue => {
                        canvas.fill_rect(sw, no_value_color(self.colormap));
                        canvas.stroke_rect(sw.inflate(1), FRAME);
                    }
                    Swatch::Fill(c) => {
                        canvas.fill_rect(sw, c);
                        canvas.stroke_rect(sw.inflate(1), FRAME);
                    }
                    // (Drawn as words above.)
                    Swatch::Title => {}
                }
                canvas.draw_text(x + SWATCH_W + 6, y, label, 1, TEXT);
                x += SWATCH_W + 6 + Canvas::text_width(label, 1) + 18;
            }
        }

        Ok((canvas, Some(first)))
    }

    /// The shapes of [`Marker::ALL`] some point takes ([`Heatmap::point_markers`]),
    /// in order, each with its words of [`Heatmap::marker_labels`]: the legend's
    /// entries for them. None without words for every shape taken.
    pub fn shapes_shown(&self) -> Vec<(Marker, &str)> {
        let n = Marker::ALL.len();
        let mut taken = vec![false; n];
        for (k, &m) in self
            .point_markers
            .iter()
            .enumerate()
            .take(self.points.len())
        {
            if self.points[k].0.is_finite() && self.points[k].1.is_finite() {
                taken[usize::from(m) % n] = true;
            }
        }
        let shown: Vec<(Marker, &str)> = (0..n)
            .filter(|&m| taken[m])
            .filter_map(|m| Some((Marker::ALL[m], self.marker_labels.get(m)?.as_str())))
            .collect();
        if shown.len() == taken.iter().filter(|&&t| t).count() {
            shown
        } else {
            Vec::new()
        }
    }

    /// Draws [`Heatmap::points`] in plot box `plot`: discs of radius
    /// [`POINT_RADIUS`] coloured over `(lo, hi)`, anti-aliased by their edge coverage.
    fn draw_points(
        &self,
        canvas: &mut Canvas,
        plot: Rect,
        xm: &AxisMap,
        ym: &AxisMap,
        scale: Scale,
    ) {
        let tr = |m: &AxisMap, v: f64| if m.log { v.log10() } else { v };
        for (i, &(x, y, v, flag)) in self.points.iter().enumerate() {
            if !x.is_finite() || !y.is_finite() {
                continue;
            }
            let px = plot.x as f64 + xm.frac(tr(xm, x)) * plot.w as f64;
            let py = plot.y as f64 + (1.0 - ym.frac(tr(ym, y))) * plot.h as f64;
            let color = match hatching(flag) {
                FLAG_DIVERGED => hatch_colors(self.colormap).0,
                FLAG_HATCH_BACK => hatch_colors(self.colormap).1,
                _ => self.value_color(v, scale),
            };
            let marker = self.point_markers.get(i).map_or(Marker::Disc, |&m| {
                Marker::ALL[usize::from(m) % Marker::ALL.len()]
            });
            if self.point_is_marked(i) {
                draw_marked_point(canvas, (px, py), color, plot, marker);
            } else {
                draw_marker(canvas, (px, py), color, plot, marker);
            }
        }
    }

    /// Whether scattered point `i` ([`Heatmap::points`]) takes the caveat's dot: it is
    /// [`FLAG_MARKED`], shows a value (a number, or beyond the range searched), and
    /// [`Heatmap::marked_label`] names the mark.
    fn point_is_marked(&self, i: usize) -> bool {
        self.points
            .get(i)
            .is_some_and(|p| p.3 & FLAG_MARKED != 0 && !p.2.is_nan() && hatching(p.3) == 0)
            && !self.marked_label.is_empty()
    }

    /// The boundary field of `panel` and its level, when the map draws a boundary and
    /// the panel has a field of the grid's size.
    fn boundary_of<'p>(&self, panel: &'p HeatPanel) -> Option<(&'p [f64], f64)> {
        let b = self.boundary.as_ref()?;
        (panel.boundary.len() == self.cell_count()).then_some((&panel.boundary[..], b.level))
    }

    /// Whether iso-lines are drawn at all: not between categories (solid and irw have
    /// nothing between them), and only on a grid of at least 2 x 2 cells.
    fn draws_lines(&self) -> bool {
        let (nx, ny) = self.dims();
        let categorical = !self.x.categories.is_empty() || !self.y.categories.is_empty();
        nx >= 2 && ny >= 2 && !categorical
    }

    /// What the map shows besides its colours ([`Contents`]): what its legend names
    /// and what a caption must say, and no more.
    pub fn contents(&self) -> Contents {
        self.contents_of(&self.panel_list())
    }

    fn contents_of(&self, panels: &[HeatPanel]) -> Contents {
        let n = self.cell_count();
        let (nx, ny) = self.dims();
        let scatter = !self.points.is_empty();
        let cells =
            |f: &dyn Fn(&HeatPanel, usize) -> bool| panels.iter().any(|p| (0..n).any(|i| f(p, i)));
        let hatch = |flag: u8| hatching(flag) != 0;
        let (no_value, hatched, hatched_back) = if scatter {
            (
                self.points.iter().any(|p| p.2.is_nan() && !hatch(p.3)),
                self.points.iter().any(|p| hatching(p.3) == FLAG_DIVERGED),
                self.points.iter().any(|p| hatching(p.3) == FLAG_HATCH_BACK),
            )
        } else {
            (
                cells(&|p, i| !p.is_hatched(i) && p.value(i).is_nan()),
                cells(&|p, i| p.hatch_of(i) == FLAG_DIVERGED),
                cells(&|p, i| p.hatch_of(i) == FLAG_HATCH_BACK),
            )
        };
        // Cells past the colour bar's ends, where the legend names them.
        let beyond = |sign: f64, label: &str| {
            !label.is_empty()
                && if scatter {
                    self.points
                        .iter()
                        .any(|p| p.2 == sign * f64::INFINITY && !hatch(p.3))
                } else {
                    cells(&|p, i| !p.is_hatched(i) && p.value(i) == sign * f64::INFINITY)
                }
        };
        let lines = !scatter && n > 0 && self.draws_lines();
        let boundary = lines
            && panels.iter().any(|p| {
                self.boundary_of(p)
                    .is_some_and(|(f, level)| super::contour::has_cell_edge(f, nx, ny, level))
            });
        // Hatched cells are holes of the contours (as [`Heatmap::contours_of`]).
        let levels = self
            .contours
            .iter()
            .map(|c| {
                lines
                    && panels.iter().any(|p| {
                        crosses(n, nx, c.value, |i| {
                            if p.is_hatched(i) {
                                f64::NAN
                            } else {
                                p.value(i)
                            }
                        })
                    })
            })
            .collect();
        let two_slopes = self
            .scale()
            .filter(|s| s.centred && s.lo != -s.hi)
            .map(|s| (s.lo, s.hi));
        let marked = if scatter {
            (0..self.points.len()).any(|i| self.point_is_marked(i))
        } else {
            !self.marked_label.is_empty()
                && cells(&|p, i| p.flags.get(i).is_some_and(|f| f & FLAG_MARKED != 0))
        };
        Contents {
            marked,
            two_slopes,
            no_value,
            hatched,
            hatched_back,
            above: beyond(1.0, &self.above_label),
            below: beyond(-1.0, &self.below_label),
            boundary,
            levels,
        }
    }

    /// Pixel position of grid coordinate `(gx, gy)` (cell centres at whole numbers, row
    /// 0 at the bottom) in plot box `plot`, for an `nx` x `ny` grid drawn with
    /// [`HeatPanel::data_layer`]'s nearest-cell rule.
    fn grid_to_pixel(&self, plot: Rect, gx: f64, gy: f64) -> (f64, f64) {
        let (nx, ny) = self.dims();
        let px = plot.x as f64 + (gx + 0.5) * plot.w as f64 / nx as f64;
        let py = plot.y as f64 + plot.h as f64 - (gy + 0.5) * plot.h as f64 / ny as f64;
        (px, py)
    }

    /// The iso-lines of [`Heatmap::contours`] over a panel (marching squares on its
    /// cell grid, [`super::contour`]) as the pieces the data layer draws anti-aliased
    /// ([`super::lines`], in the plot box's coordinates), and their labels on the
    /// canvas: each line that carries one gets its level along it where it is
    /// straightest, the line broken under the text ([`super::clabel`], matplotlib's
    /// inline labels), the label box inside the plot.
    fn contours_of<'s>(&'s self, panel: &HeatPanel, plot: Rect) -> (Lines, Vec<Label<'s>>) {
        let (nx, ny) = self.dims();
        let n = self.cell_count();
        let mut lines = Lines {
            segments: Vec::new(),
            reach: super::lines::reach(CONTOUR_WIDTH / 2.0),
            color: CONTOUR,
            halo: super::lines::halo(CONTOUR_HALO),
            halo_color: CONTOUR_HALO_COLOR,
        };
        let mut labels = Vec::new();
        if (self.contours.is_empty() && self.boundary_of(panel).is_none()) || !self.draws_lines() {
            return (lines, labels);
        }
        // Hatched cells are holes: the line stops at their edge. Their values are
        // usually empty already (a map's are), and then the cells are read in place,
        // not copied (a 4096 x 4096 map's values are 134 MB).
        let in_place = panel.values.len() == n
            && (0..n).all(|i| !panel.is_hatched(i) || panel.values[i].is_nan());
        let vals: std::borrow::Cow<[f64]> = if in_place {
            std::borrow::Cow::Borrowed(&panel.values)
        } else {
            (0..n)
                .map(|i| {
                    if panel.is_hatched(i) {
                        f64::NAN
                    } else {
                        panel.value(i)
                    }
                })
                .collect()
        };
        let (x0, y0) = (plot.x as f64, plot.y as f64);
        let (w, h) = (plot.w as f64, plot.h as f64);
        // A label keeps clear of every line (of every level): the lines that may carry
        // one wait until all are marked; the rest become pieces at once, so that only
        // lines long enough to carry a label are held (a noisy field's many small
        // loops are not), and nothing is held when no level is labelled.
        /// A line of level `k` that may carry its label, in the plot box's pixels, and
        /// its ticks.
        struct Waiting {
            k: usize,
            id: u32,
            closed: bool,
            pts: Vec<(f64, f64)>,
            ticks: Vec<[(f64, f64); 2]>,
        }
        fn whole(lines: &mut Lines, mut pts: Vec<(f64, f64)>, closed: bool) {
            if closed {
                if let Some(&p0) = pts.first() {
                    pts.push(p0);
                }
            }
            lines
                .segments
                .extend(super::lines::segments([pts.as_slice()]));
        }
        /// The ticks of a line of `pts` (`closed`: the last point joins the first) on
        /// `side`, each given to the clearance as a line of `id` (no label sits on
        /// them, its own line's neither).
        fn ticks_of(
            pts: &[(f64, f64)],
            closed: bool,
            side: Side,
            phase: &mut f64,
            clear: Option<&mut super::clabel::Clearance>,
            id: u32,
        ) -> Vec<[(f64, f64); 2]> {
            let mut ticks = Vec::new();
            side_ticks(pts, side, phase, &mut ticks);
            if closed && pts.len() > 2 {
                side_ticks(&[pts[pts.len() - 1], pts[0]], side, phase, &mut ticks);
            }
            if let Some(cl) = clear {
                for t in &ticks {
                    cl.add_line(id, t, false);
                }
            }
            ticks
        }
        fn add_ticks(lines: &mut Lines, ticks: &[[(f64, f64); 2]]) {
            lines
                .segments
                .extend(super::lines::segments(ticks.iter().map(|t| t.as_slice())));
        }
        let labelled = self.contours.iter().any(|c| !c.label.is_empty());
        let mut clear = labelled.then(|| super::clabel::Clearance::new(w, h));
        let mut waiting: Vec<Waiting> = Vec::new();
        // Line ids for the clearance (the last ids would alias only past 4e9 lines).
        let mut id: u32 = 0;
        // A line's grid points in the plot box's pixels.
        let in_box = |points: &[(f64, f64)]| -> Vec<(f64, f64)> {
            points
                .iter()
                .map(|&(gx, gy)| {
                    let (px, py) = self.grid_to_pixel(plot, gx, gy);
                    (px - x0, py - y0)
                })
                .collect()
        };
        for (k, c) in self.contours.iter().enumerate() {
            let tw = Canvas::text_width(&c.label, 1) as f64;
            for line in contour_lines(&vals, nx, ny, c.value) {
                let pts = in_box(&line.points);
                if let Some(cl) = clear.as_mut() {
                    cl.add_line(id, &pts, line.closed);
                }
                let ticks = match c.ticks {
                    Some(side) => {
                        let mut phase = TICK_SPACING / 2.0;
                        ticks_of(&pts, line.closed, side, &mut phase, clear.as_mut(), id)
                    }
                    None => Vec::new(),
                };
                // An unlabelled level keeps its lines whole.
                if !c.label.is_empty() && super::clabel::carries(&pts, line.closed, tw) {
                    waiting.push(Waiting {
                        k,
                        id,
                        closed: line.closed,
                        pts,
                        ticks,
                    });
                } else {
                    whole(&mut lines, pts, line.closed);
                    add_ticks(&mut lines, &ticks);
                }
                id = id.saturating_add(1).min(u32::MAX - 2);
            }
        }
        // The boundary: whole lines, which labels keep clear of as of any line.
        // Its runs are one line for the ticks' spacing: a staircase of cells smaller
        // than the spacing is ticked as evenly as a straight edge.
        if let Some((field, level)) = self.boundary_of(panel) {
            let side = self.boundary.as_ref().and_then(|b| b.ticks);
            let mut phase = TICK_SPACING / 2.0;
            for line in super::contour::cell_edges(field, nx, ny, level) {
                let pts = in_box(&line.points);
                if let Some(cl) = clear.as_mut() {
                    cl.add_line(id, &pts, line.closed);
                }
                if let Some(side) = side {
                    let ticks = ticks_of(&pts, line.closed, side, &mut phase, clear.as_mut(), id);
                    add_ticks(&mut lines, &ticks);
                }
                whole(&mut lines, pts, line.closed);
                id = id.saturating_add(1).min(u32::MAX - 2);
            }
        }
        // Label centres placed so far on this panel, in its plot box (matplotlib's
        // `too_close` looks at every label of its axes).
        let mut taken: Vec<(f64, f64)> = Vec::new();
        // The box kept clear: the text's line box, grown by the lines' stroke.
        let th = GLYPH_SIZE as f64 + CONTOUR_WIDTH;
        // (Lines wait only when a level is labelled, and then there is a clearance.)
        let Some(cl) = clear.as_mut() else {
            return (lines, labels);
        };
        for Waiting {
            k,
            id,
            closed,
            pts,
            ticks,
        } in waiting
        {
            let c = &self.contours[k];
            let tw = Canvas::text_width(&c.label, 1) as f64;
            let fits = |at: (f64, f64), angle: f64| {
                let (hx, hy) = super::clabel::half_extents(tw, GLYPH_SIZE as f64, angle);
                at.0 - hx >= 0.0
                    && at.1 - hy >= 0.0
                    && at.0 + hx <= w
                    && at.1 + hy <= h
                    && cl.clear(id, at, angle, tw + CONTOUR_WIDTH, th)
            };
            match super::clabel::place(&pts, closed, tw, th, fits, &taken) {
                Some(lab) => {
                    cl.add_label(lab.at, lab.angle, tw + CONTOUR_WIDTH, th);
                    lines.segments.extend(super::lines::segments(
                        lab.pieces.iter().map(|p| p.as_slice()),
                    ));
                    // The ticks of the line's break under the label go with it.
                    let (hw, hh) = (0.5 * (tw + CONTOUR_WIDTH) + 1.0, 0.5 * th + 1.0);
                    let (s, co) = lab.angle.sin_cos();
                    let under = |p: (f64, f64)| {
                        let (dx, dy) = (p.0 - lab.at.0, p.1 - lab.at.1);
                        (co * dx + s * dy).abs() <= hw && (-s * dx + co * dy).abs() <= hh
                    };
                    let kept: Vec<_> = ticks
                        .into_iter()
                        .filter(|t| !under(t[0]) && !under(t[1]))
                        .collect();
                    add_ticks(&mut lines, &kept);
                    taken.push(lab.at);
                    labels.push(Label {
                        at: (lab.at.0 + x0, lab.at.1 + y0),
                        angle: lab.angle,
                        text: c.label.as_str(),
                    });
                }
                None => {
                    whole(&mut lines, pts, closed);
                    add_ticks(&mut lines, &ticks);
                }
            }
        }
        (lines, labels)
    }
}

/// Ticks along the line over `pts` (in the plot box's pixels, y down; non-finite
/// points are breaks) on `side` of the level it is a line of, pushed to `out` as
/// two-point pieces: matplotlib's `patheffects.TickedStroke` at angle 90°, a map's
/// stability boundary ticked on its unstable side. The lines of [`super::contour`] run
/// with [`Side::Above`] on their left in the map's own coordinates (y up), which is
/// their right on the canvas (y down): a piece of direction `(ex, ey)` has the above
/// side towards `(ey, -ex)`. One tick every [`TICK_SPACING`] px of line, the first
/// `*phase` px from its start, each [`TICK_LENGTH`] px long square to the piece it
/// stands on; on return `*phase` is the distance from the line's end to its next
/// tick, so that the pieces of one line (a boundary's runs) keep its spacing. At most
/// one tick per [`TICK_SPACING`] px of line and one per piece.
fn side_ticks(pts: &[(f64, f64)], side: Side, phase: &mut f64, out: &mut Vec<[(f64, f64); 2]>) {
    let sign = match side {
        Side::Above => 1.0,
        Side::Below => -1.0,
    };
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        let len = ex.hypot(ey);
        if !(len.is_finite() && len > 0.0 && phase.is_finite()) {
            continue;
        }
        if *phase <= len {
            let count = ((len - *phase) / TICK_SPACING).floor() as usize + 1;
            let (nx, ny) = (
                sign * ey / len * TICK_LENGTH,
                -sign * ex / len * TICK_LENGTH,
            );
            for k in 0..count {
                let t = (*phase + k as f64 * TICK_SPACING) / len;
                let p = (a.0 + t * ex, a.1 + t * ey);
                out.push([p, (p.0 + nx, p.1 + ny)]);
            }
            *phase += count as f64 * TICK_SPACING;
        }
        *phase -= len;
    }
}

/// A scattered point's shape ([`Heatmap::point_markers`]): matplotlib's filled
/// markers `o`, `s`, `^`, `D`, `v`, each of the disc's area, so that no value of a
/// choice axis draws its points larger than another's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// `o`: a disc of radius [`POINT_RADIUS`].
    Disc,
    /// `s`: a square.
    Square,
    /// `^`: a triangle pointing up.
    TriangleUp,
    /// `D`: a square standing on a corner.
    Diamond,
    /// `v`: a triangle pointing down.
    TriangleDown,
}

impl Marker {
    /// The shapes in the order a choice axis's values take them.
    pub const ALL: [Marker; 5] = [
        Marker::Disc,
        Marker::Square,
        Marker::TriangleUp,
        Marker::Diamond,
        Marker::TriangleDown,
    ];

    /// The shape's name, as a caption gives it.
    pub fn name(self) -> &'static str {
        match self {
            Marker::Disc => "discs",
            Marker::Square => "squares",
            Marker::TriangleUp => "triangles pointing up",
            Marker::Diamond => "diamonds",
            Marker::TriangleDown => "triangles pointing down",
        }
    }

    /// The signed distance [px] from the shape's edge of a pixel centre `(dx, dy)`
    /// from its centre (y down; negative inside) for a disc of radius `r`: exact
    /// for the disc, the largest of the edges' distances for a polygon (exact along
    /// its edges, where the coverage is taken). Equal areas: a square of half side
    /// `r √π / 2`, a diamond of half diagonal `r √(π / 2)`, an equilateral triangle
    /// of inradius `r √(π / (3 √3))` about its centroid.
    fn edge_distance(self, (dx, dy): (f64, f64), r: f64) -> f64 {
        let pi = std::f64::consts::PI;
        let (s3, half) = (3f64.sqrt(), 0.5);
        match self {
            Marker::Disc => dx.hypot(dy) - r,
            Marker::Square => dx.abs().max(dy.abs()) - r * pi.sqrt() / 2.0,
            Marker::Diamond => (dx.abs() + dy.abs() - r * (pi / 2.0).sqrt()) / 2f64.sqrt(),
            Marker::TriangleUp | Marker::TriangleDown => {
                let dy = if self == Marker::TriangleUp { dy } else { -dy };
                let a = r * (pi / (3.0 * s3)).sqrt();
                // The base below (normal down), the two sides up-left and up-right.
                let sides = (s3 / 2.0 * dx.abs()) - half * dy;
                dy.max(sides) - a
            }
        }
    }
}

/// Draws a point of a scattered-points map: `marker` of the area of a disc of radius
/// [`POINT_RADIUS`] centred at `(px, py)` [px], filled with `color` inside a dark
/// outline, each by its coverage of the pixel, clipped to `clip`.
fn draw_marker(canvas: &mut Canvas, at: (f64, f64), color: [u8; 4], clip: Rect, marker: Marker) {
    draw_marker_sized(canvas, at, color, clip, marker, POINT_RADIUS);
}

/// The dot of a [`FLAG_MARKED`] cell at `at`: a white disc of [`MARK_RADIUS`] in a dark
/// outline, which reads over every colour of every map (the over and under colours,
/// white and black, included).
fn draw_dot(canvas: &mut Canvas, at: (f64, f64), clip: Rect) {
    draw_marker_sized(canvas, at, BACKGROUND, clip, Marker::Disc, MARK_RADIUS);
}

/// A marked point ([`FLAG_MARKED`]) of a scattered-points map: `marker` of radius
/// [`MARKED_POINT_RADIUS`] in `color`, with the caveat's white dot at its centre
/// ([`draw_point_dot`]).
fn draw_marked_point(
    canvas: &mut Canvas,
    at: (f64, f64),
    color: [u8; 4],
    clip: Rect,
    marker: Marker,
) {
    draw_marker_sized(canvas, at, color, clip, marker, MARKED_POINT_RADIUS);
    draw_point_dot(canvas, at, clip);
}

/// The caveat's dot on a marked point at `at` (a scattered point, or a line plot's,
/// [`super::plot`]): a white disc of [`POINT_DOT_RADIUS`] in a dark outline, as a
/// marked cell's ([`draw_dot`]) but smaller, inside the point's marker.
pub(crate) fn draw_point_dot(canvas: &mut Canvas, at: (f64, f64), clip: Rect) {
    draw_marker_sized(canvas, at, BACKGROUND, clip, Marker::Disc, POINT_DOT_RADIUS);
}

/// The dots of `panel`'s [`FLAG_MARKED`] cells of a `(nx, ny)` grid drawn in `plot`,
/// each at the centre of the pixels that show its cell ([`ShownCells`]' nearest rule:
/// cell column `ix` is pixel columns `ceil(ix w / nx)` to `ceil((ix + 1) w / nx) - 1`;
/// rows from the bottom).
fn draw_marks(canvas: &mut Canvas, panel: &HeatPanel, (nx, ny): (usize, usize), plot: Rect) {
    let (w, h) = (plot.w as usize, plot.h as usize);
    // The middle of the pixels showing cell `i` of `n` along `len` px.
    let mid = |i: usize, n: usize, len: usize| {
        let first = (i * len).div_ceil(n);
        let end = ((i + 1) * len).div_ceil(n);
        (first + end) as f64 / 2.0
    };
    for iy in 0..ny {
        for ix in 0..nx {
            let marked = panel
                .flags
                .get(iy * nx + ix)
                .is_some_and(|f| f & FLAG_MARKED != 0);
            if marked {
                // Cell row `iy` is shown by the pixel rows counted from the top as
                // cell row `ny - 1 - iy`.
                let at = (
                    plot.x as f64 + mid(ix, nx, w),
                    plot.y as f64 + mid(ny - 1 - iy, ny, h),
                );
                draw_dot(canvas, at, plot);
            }
        }
    }
}

/// [`draw_marker`] of radius `r` [px].
fn draw_marker_sized(
    canvas: &mut Canvas,
    (px, py): (f64, f64),
    color: [u8; 4],
    clip: Rect,
    marker: Marker,
    r: f64,
) {
    // The triangle's corners reach twice its inradius from its centre.
    let reach = 1.6 * r + 1.0;
    let (x0, x1) = ((px - reach).floor() as i64, (px + reach).ceil() as i64);
    let (y0, y1) = ((py - reach).floor() as i64, (py + reach).ceil() as i64);
    for cy in y0.max(clip.y as i64)..=y1.min((clip.y + clip.h - 1) as i64) {
        for cx in x0.max(clip.x as i64)..=x1.min((clip.x + clip.w - 1) as i64) {
            let (dx, dy) = (cx as f64 + 0.5 - px, cy as f64 + 0.5 - py);
            // Outline (dark), then fill, each by its coverage of the pixel.
            let (outline, fill) = match marker {
                Marker::Disc => {
                    let d = (dx.powi(2) + dy.powi(2)).sqrt();
                    (r + 0.5 - d, r - 0.5 - d)
                }
                m => {
                    let e = m.edge_distance((dx, dy), r);
                    (0.5 - e, -0.5 - e)
                }
            };
            canvas.blend_pixel(cx, cy, FRAME, outline.clamp(0.0, 1.0) as f32);
            canvas.blend_pixel(cx, cy, color, fill.clamp(0.0, 1.0) as f32);
        }
    }
}

/// What a legend entry shows beside its text.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Swatch {
    /// A box of the no-value grey.
    NoValue,
    /// A box of one colour (the over or under colour, for the cells past the bar).
    Fill([u8; 4]),
    /// A box of the hatching; `true`: the other way ([`FLAG_HATCH_BACK`]).
    Hatched(bool),
    /// A stretch of contour line, ticked on this side of its level.
    Line(Option<Side>),
    /// A scattered-points map's point of this colour.
    Point([u8; 4]),
    /// A shape of the points ([`Heatmap::point_markers`]), white.
    Shape(Marker),
    /// No swatch: the words alone (the shapes' axis, before them).
    Title,
    /// The dot of a [`FLAG_MARKED`] cell.
    Mark,
    /// A marked scattered point ([`draw_marked_point`]), grey.
    MarkedPoint,
}

/// A contour label on the canvas ([`super::clabel`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Label<'s> {
    /// The centre of its line box [px].
    at: (f64, f64),
    /// Its rotation [rad] (y down), in (-π/2, π/2].
    angle: f64,
    /// The level's text.
    text: &'s str,
}

impl Label<'_> {
    /// Draws the label: its text in the line's colour over a halo of the line's halo
    /// colour 1 px all round (the text drawn first at the 8 neighbouring offsets), so
    /// that it reads over a colormap's dark end as its line does.
    fn draw(&self, canvas: &mut Canvas) {
        for (dx, dy) in LABEL_HALO {
            let at = (self.at.0 + dx, self.at.1 + dy);
            canvas.draw_text_rotated(at, self.angle, self.text, CONTOUR_HALO_COLOR);
        }
        canvas.draw_text_rotated(self.at, self.angle, self.text, CONTOUR);
    }
}

/// The offsets [px] a contour label's halo is drawn at ([`Label::draw`]).
const LABEL_HALO: [(f64, f64); 8] = [
    (-1.0, -1.0),
    (0.0, -1.0),
    (1.0, -1.0),
    (-1.0, 0.0),
    (1.0, 0.0),
    (-1.0, 1.0),
    (0.0, 1.0),
    (1.0, 1.0),
];

/// What a [`Heatmap`] shows besides its colours ([`Heatmap::contents`]): each entry
/// its legend has, and which of its contour levels have a line. A caption built from
/// it says only what the picture shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Contents {
    /// Some cell (point) has no value and is not hatched: grey.
    pub no_value: bool,
    /// Some cell (point) is hatched ([`Heatmap::hatched_label`]).
    pub hatched: bool,
    /// Some cell (point) is hatched the other way ([`FLAG_HATCH_BACK`],
    /// [`Heatmap::hatched_back_label`]).
    pub hatched_back: bool,
    /// Some cell is `+inf` and [`Heatmap::above_label`] names it.
    pub above: bool,
    /// Some cell is `-inf` and [`Heatmap::below_label`] names it.
    pub below: bool,
    /// Some panel draws the [`Heatmap::boundary`] line.
    pub boundary: bool,
    /// Per [`Heatmap::contours`], in order: some panel draws a line of it.
    pub levels: Vec<bool>,
    /// Some cell is [`FLAG_MARKED`] and [`Heatmap::marked_label`] names it: the legend
    /// has its entry, and the cells are dotted where they are large enough
    /// ([`Heatmap::dots_fit`]).
    pub marked: bool,
    /// The colour scale's `(lo, hi)` where it is centred on zero with two slopes of
    /// different steepness ([`Heatmap::scale`]: the colour bar's halves span `lo..0`
    /// and `0..hi`); `None` for a linear scale or one symmetric about zero.
    pub two_slopes: Option<(f64, f64)>,
}

/// Whether the contour of `level` over an `n`-cell grid `nx` wide (values `f(i)`)
/// has a line: exactly when one of its squares (four neighbouring cells, all finite)
/// has corners on both sides of the level, with [`super::contour`]'s rules (a corner
/// equal to the level counts as above; a square with a non-finite corner is a hole).
fn crosses(n: usize, nx: usize, level: f64, f: impl Fn(usize) -> f64) -> bool {
    if nx < 2 || !level.is_finite() {
        return false;
    }
    // One square per cell not in the last row or column.
    (0..n.saturating_sub(nx))
        .filter(|i| (i + 1) % nx != 0)
        .any(|i| {
            let c = [f(i), f(i + 1), f(i + nx), f(i + nx + 1)];
            c.iter().all(|v| v.is_finite())
                && c.iter().any(|&v| v >= level)
                && c.iter().any(|&v| v < level)
        })
}

/// Who draws the data layer of a [`Heatmap`] ([`Heatmap::render_on`]).
pub enum Painter<'a> {
    /// The CPU ([`HeatPanel::data_layer`]).
    Cpu,
    /// The GPU kernel on a device.
    Gpu {
        /// The pipeline.
        renderer: &'a super::gpu::MapRenderer,
        /// The device it was built on.
        ctx: &'a crate::engine::gpu::GpuContext,
    },
}

/// One panel of a [`Heatmap`]: its title and its cells.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HeatPanel {
    /// Drawn above the panel, e.g. `"wheelset kind = IRW"`; empty for none.
    pub title: String,
    /// Cell values, row-major `values[iy * nx + ix]` (as [`Heatmap::values`]).
    pub values: Vec<f64>,
    /// Per-cell flags (as [`Heatmap::flags`]).
    pub flags: Vec<u8>,
    /// The field [`Heatmap::boundary`] is drawn from, row-major as `values` (`NaN`: a
    /// hole); empty for none.
    pub boundary: Vec<f64>,
}

impl HeatPanel {
    /// Value of cell `i`, `NaN` when missing.
    fn value(&self, i: usize) -> f64 {
        self.values.get(i).copied().unwrap_or(f64::NAN)
    }

    /// True when cell `i` is flagged [`FLAG_DIVERGED`] (hatched).
    fn is_hatched(&self, i: usize) -> bool {
        self.hatch_of(i) != 0
    }

    /// The hatching of cell `i`: [`FLAG_DIVERGED`], [`FLAG_HATCH_BACK`], or 0 for none.
    fn hatch_of(&self, i: usize) -> u8 {
        self.flags.get(i).map_or(0, |&f| hatching(f))
    }

    /// The data layer of the panel: an RGBA8 image `size = (w, h)` pixels of the
    /// `dims = (nx, ny)` cell grid scaled to it, nearest cell (pixel column `px` shows
    /// cell column `px * nx / w`, pixel row `py` cell row `ny - 1 - py * ny / h`: row
    /// 0 at the bottom; [`ShownCells`]), each cell through the colormap over `(lo, hi)`
    /// ([`normalize`], [`Colormap::lookup`]), `NaN` cells [`no_value_color`], `±inf`
    /// cells [`beyond_colors`], hatched
    /// cells striped ([`hatch`], in canvas coordinates: the layer's top-left pixel is
    /// at `origin` on the canvas, so that neighbouring cells and panels join
    /// seamlessly), and `lines` over them ([`super::lines::draw`] and
    /// [`super::lines::shade`]: halo, then line). Integer arithmetic on
    /// [`HeatPanel::shown_cells`] and the lines' pieces: what any other renderer of the
    /// layer (the GPU kernel) must reproduce exactly.
    pub fn data_layer(
        &self,
        dims: (usize, usize),
        scale: Scale,
        colormap: Colormap,
        (w, h): (u32, u32),
        origin: (i64, i64),
        lines: &Lines,
    ) -> Vec<u8> {
        let cov = (!lines.segments.is_empty())
            .then(|| super::lines::draw(&lines.segments, lines.outer(), (w, h), (0, 0, w, h)));
        let shown = self.shown_cells(dims, scale, (w, h));
        let (w, h) = (w as usize, h as usize);
        let mut out = vec![0u8; w * h * 4];
        if shown.codes.is_empty() {
            return out;
        }
        let table = colormap.table();
        let (over, under) = beyond_colors(colormap);
        let color = |code: u32| match code {
            CODE_EMPTY | CODE_HATCHED | CODE_HATCHED_BACK => no_value_color(colormap),
            CODE_OVER => over,
            CODE_UNDER => under,
            k => {
                let [r, g, b] = table[k as usize];
                [r, g, b, 255]
            }
        };
        for (py, &row_of) in shown.rows.iter().enumerate() {
            let codes = &shown.codes[row_of as usize * shown.nc..][..shown.nc];
            let row = &mut out[py * w * 4..(py + 1) * w * 4];
            for (px, &col_of) in shown.cols.iter().enumerate() {
                let code = codes[col_of as usize];
                let (x, y) = (origin.0 + px as i64, origin.1 + py as i64);
                let mut c = match code {
                    CODE_HATCHED => hatch(x, y, colormap),
                    CODE_HATCHED_BACK => hatch_back(x, y, colormap),
                    _ => color(code),
                };
                if let Some(cov) = &cov {
                    c = super::lines::shade(c, lines, cov[py * w + px]);
                }
                row[px * 4..px * 4 + 4].copy_from_slice(&c);
            }
        }
        out
    }
}

/// [`HeatPanel::shown_cells`]' code of a cell without a value.
pub const CODE_EMPTY: u32 = 256;
/// [`HeatPanel::shown_cells`]' code of a hatched cell.
pub const CODE_HATCHED: u32 = 257;
/// [`HeatPanel::shown_cells`]' code of a cell of value `+inf`, beyond the colour
/// bar's top (drawn in the over colour, [`beyond_colors`]).
pub const CODE_OVER: u32 = 258;
/// [`HeatPanel::shown_cells`]' code of a cell of value `-inf` (the under colour).
pub const CODE_UNDER: u32 = 259;
/// [`HeatPanel::shown_cells`]' code of a cell hatched the other way ([`FLAG_HATCH_BACK`]).
pub const CODE_HATCHED_BACK: u32 = 260;

/// The colormap entry of value `v` on colour scale `scale`: matplotlib's lookup for
/// N = 256, `floor(256 t)` of `t` = [`Scale::t`] in `f64` (`(v - lo) / (hi - lo)` on a
/// linear scale, `0.5` for a single-valued range), clamped to 0..=255.
pub fn cell_index(v: f64, scale: Scale) -> u32 {
    Colormap::index(scale.t(v)).unwrap_or(0) as u32
}

/// The cells a box's pixels show, and their codes, as both data-layer painters take
/// them ([`HeatPanel::shown_cells`]). Nearest cell: pixel column `px` of a `w` px box
/// shows cell column `px * nx / w`, pixel row `py` (top first) cell row
/// `ny - 1 - py * ny / h` (row 0 at the bottom), in 64-bit integers. Only the cells
/// some pixel shows are coded: at most `min(nx, w) x min(ny, h)`, so a map of more
/// cells than pixels (4096 x 4096 cells in a 900 x 650 px box) sends the painter what
/// its pixels show (585,000 codes, 2.3 MB), not every cell (67 MB).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ShownCells {
    /// Per pixel column of the box, left first: its column of [`ShownCells::codes`].
    pub cols: Vec<u32>,
    /// Per pixel row of the box, top first: its row of [`ShownCells::codes`].
    pub rows: Vec<u32>,
    /// Columns of [`ShownCells::codes`]: the distinct cell columns shown.
    pub nc: usize,
    /// The code of each cell shown, row-major: pixel `(px, py)` shows
    /// `codes[rows[py] * nc + cols[px]]`, its colormap entry ([`cell_index`], 0..=255),
    /// [`CODE_EMPTY`], [`CODE_HATCHED`], [`CODE_OVER`] or [`CODE_UNDER`]. Empty when the grid or
    /// the box is.
    pub codes: Vec<u32>,
}

/// Nearest-cell sampling of `n` cells by `len` pixels: per pixel, its slot (the
/// distinct cells shown, in pixel order), and per slot, its cell `p * n / len` (of the
/// slot's first pixel `p`; the same for all its pixels, as `p * n / len` does not
/// decrease with `p`).
fn nearest(n: usize, len: usize) -> (Vec<u32>, Vec<usize>) {
    let mut slot = Vec::with_capacity(len);
    let mut cells: Vec<usize> = Vec::with_capacity(n.min(len));
    for p in 0..len {
        let c = (p as u64 * n as u64 / len as u64) as usize;
        if cells.last() != Some(&c) {
            cells.push(c);
        }
        slot.push(cells.len() as u32 - 1);
    }
    (slot, cells)
}

impl HeatPanel {
    /// The cells of a `dims = (nx, ny)` grid that the pixels of a `size` box show,
    /// coded ([`ShownCells`]). The normalisation is done here, once, in `f64`, so that
    /// the CPU and the GPU kernel draw from the same integers (no floating point on the
    /// device).
    pub fn shown_cells(
        &self,
        (nx, ny): (usize, usize),
        scale: Scale,
        (w, h): (u32, u32),
    ) -> ShownCells {
        if nx == 0 || ny == 0 || w == 0 || h == 0 {
            return ShownCells::default();
        }
        let (cols, xs) = nearest(nx, w as usize);
        let (rows, ys) = nearest(ny, h as usize);
        let mut codes = Vec::with_capacity(xs.len() * ys.len());
        for q in ys {
            let iy = ny - 1 - q;
            codes.extend(xs.iter().map(|&ix| {
                let i = iy * nx + ix;
                let v = self.value(i);
                let hatch = self.hatch_of(i);
                if hatch == FLAG_DIVERGED {
                    CODE_HATCHED
                } else if hatch == FLAG_HATCH_BACK {
                    CODE_HATCHED_BACK
                } else if v.is_nan() {
                    CODE_EMPTY
                } else if v == f64::INFINITY {
                    CODE_OVER
                } else if v == f64::NEG_INFINITY {
                    CODE_UNDER
                } else {
                    cell_index(v, scale)
                }
            }));
        }
        ShownCells {
            cols,
            rows,
            nc: xs.len(),
            codes,
        }
    }
}

/// One contour level of a [`Heatmap`]: the value (in the units of the cells) and the
/// label written on its lines (e.g. `"120"`).
#[derive(Debug, Clone, PartialEq)]
pub struct ContourLevel {
    /// The level, in the units of [`Heatmap::values`].
    pub value: f64,
    /// The text written on the line.
    pub label: String,
    /// Ticks along its lines pointing to this side ([`side_ticks`]; a damping
    /// ratio's 0, the linear stability boundary, ticked on its unstable side, below);
    /// `None`: a plain line.
    pub ticks: Option<Side>,
}

/// [`Heatmap::boundary`]: the edges between the cells of each panel's
/// [`HeatPanel::boundary`] field on either side of `level`, along the cells
/// ([`super::contour::cell_edges`]: a staircase, not a line cut across the cells'
/// corners), drawn as a contour line but unlabelled, and named in the legend by
/// `legend` (a map's stability boundary: the edge between the cells a verdict calls
/// stable, 0, and unstable, 1, at level 0.5).
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryLine {
    /// The level, in the units of the boundary field.
    pub level: f64,
    /// What the legend calls the line.
    pub legend: String,
    /// Ticks along the line pointing to this side of `level` ([`side_ticks`]; the
    /// verdict's `unstable` side, above), shown in its legend swatch too; `None`: a
    /// plain line.
    pub ticks: Option<Side>,
}

/// Diverged-cell hatching over `colormap`: its dark colour with light diagonal
/// stripes ([`hatch_colors`]), in canvas coordinates so that neighbouring cells join
/// seamlessly.
fn hatch(x: i64, y: i64, colormap: Colormap) -> [u8; 4] {
    let (dark, light) = hatch_colors(colormap);
    if (x + y).rem_euclid(6) < 2 {
        light
    } else {
        dark
    }
}

/// The colour of canvas pixel `(x, y)` in the hatching of [`FLAG_HATCH_BACK`] cells:
/// [`hatch`] mirrored, its light stripes falling to the right (`x - y` constant).
fn hatch_back(x: i64, y: i64, colormap: Colormap) -> [u8; 4] {
    hatch(x, -y - 1, colormap)
}

// ---------------------------------------------------------------------------
// Axes and ticks
// ---------------------------------------------------------------------------

/// A tick: position along the axis (0 = left / bottom edge of the cells,
/// 1 = right / top edge) and its label.
#[derive(Debug, Clone, PartialEq)]
struct Tick {
    frac: f64,
    label: String,
}

/// Pixel column (or row) of fractional position `frac` in `start..start+len`.
fn pixel_at(frac: f64, start: i32, len: i32) -> i32 {
    let p = (start as f64 + frac * len as f64).floor();
    (p as i32).clamp(start, start + len - 1)
}

/// True when consecutive ticks are at least `gap(a, b)` pixels apart on an
/// axis `len` pixels long (and there is at least one tick).
fn spacing_ok(ticks: &[Tick], len: i32, gap: impl Fn(&Tick, &Tick) -> i32) -> bool {
    !ticks.is_empty()
        && ticks
            .windows(2)
            .all(|w| ((w[1].frac - w[0].frac).abs() * len as f64) >= gap(&w[0], &w[1]) as f64)
}

/// Tick labels naming grid points `values`: four significant figures
/// ([`fmt_compact`]), or, where two neighbours would read alike (`100` and `100.05`),
/// every value in full (the shortest text that reads back as the `f64`).
fn point_labels(values: &[f64]) -> Vec<String> {
    let short: Vec<String> = values.iter().map(|&v| fmt_compact(v)).collect();
    if short.windows(2).all(|w| w[0] != w[1]) {
        short
    } else {
        values.iter().map(|v| format!("{v}")).collect()
    }
}

/// Whether grid coordinates `u` (finite, monotone) step evenly: every step within
/// 1e-6 of the whole span of the mean step (a range's values, computed in `f64`, do;
/// hand-picked values such as `[0.05, 0.1, 0.2, 0.3, 0.4]` do not).
fn evenly_spaced(u: &[f64]) -> bool {
    let n = u.len();
    if n < 3 {
        return true;
    }
    let span = u[n - 1] - u[0];
    let step = span / (n - 1) as f64;
    u.windows(2)
        .all(|w| ((w[1] - w[0]) - step).abs() <= 1e-6 * span.abs())
}

/// Maps axis coordinates to fractional positions across the cells: grid
/// point `i` sits at the centre of cell `i`, `(i + 0.5) / n`, with linear
/// interpolation in `u` (the coordinate, or its `log10` on a log axis)
/// between grid points and extrapolation by half a cell at both ends.
struct AxisMap {
    /// Transformed coordinates of the grid points.
    u: Vec<f64>,
    /// Logarithmic axis (u = log10 of the value).
    log: bool,
    /// The coordinates were unusable: `u` holds cell indices.
    index: bool,
    /// Category names (a categorical axis), or the values of an unevenly spaced
    /// axis's grid points: one tick per cell (every k-th where they crowd).
    names: Vec<String>,
}

impl AxisMap {
    fn new(axis: &HeatAxis) -> Self {
        if !axis.categories.is_empty() {
            return AxisMap {
                u: (0..axis.categories.len()).map(|i| i as f64).collect(),
                log: false,
                index: true,
                names: axis.categories.clone(),
            };
        }
        let u: Vec<f64> = if axis.log {
            axis.values.iter().map(|v| v.log10()).collect()
        } else {
            axis.values.clone()
        };
        let finite = u.iter().all(|v| v.is_finite());
        let inc = u.windows(2).all(|w| w[1] > w[0]);
        let dec = u.windows(2).all(|w| w[1] < w[0]);
        if finite && (inc || dec) {
            // Unevenly spaced grid points (a sweep's `values = [0, 1, 10, 30, 60]`): the
            // cells are evenly spaced, so ticks at round values between them would sit
            // unevenly and read as a linear (or log) scale the picture does not have.
            // Each tick names a grid point at its cell instead, every k-th where they
            // crowd (a careful matplotlib user's `imshow` with
            // `set_xticks(range(n), values)`).
            let names = if evenly_spaced(&u) {
                Vec::new()
            } else {
                point_labels(&axis.values)
            };
            AxisMap {
                u,
                log: axis.log,
                index: false,
                names,
            }
        } else {
            // Not monotone (a sweep's `values` in the order given): its cells in that
            // order, each named by its value where the values are finite, else by index.
            let names = if axis.values.iter().all(|v| v.is_finite()) {
                point_labels(&axis.values)
            } else {
                Vec::new()
            };
            AxisMap {
                u: (0..axis.values.len()).map(|i| i as f64).collect(),
                log: false,
                index: true,
                names,
            }
        }
    }

    fn n(&self) -> usize {
        self.u.len()
    }

    /// Fractional position of transformed coordinate `u`.
    fn frac(&self, u: f64) -> f64 {
        let n = self.n();
        if n < 2 {
            return 0.5;
        }
        let inc = self.u[1] > self.u[0];
        // Segment i such that u lies between u[i] and u[i+1]; the end
        // segments extend outwards.
        let mut i = 0;
        while i + 2 < n
            && (if inc {
                u > self.u[i + 1]
            } else {
                u < self.u[i + 1]
            })
        {
            i += 1;
        }
        let s = (u - self.u[i]) / (self.u[i + 1] - self.u[i]);
        (i as f64 + 0.5 + s) / n as f64
    }

    /// The range of the transformed grid-point coordinates, `(min, max)`.
    /// Ticks stay inside it, so that no label names a coordinate beyond the
    /// outermost grid points.
    fn span(&self) -> (f64, f64) {
        let (a, b) = (self.u[0], self.u[self.n() - 1]);
        (a.min(b), a.max(b))
    }

    /// Ticks for this axis: the densest candidate set that `fits` accepts,
    /// preferring sets of 2 to `n` ticks (no more ticks than grid points).
    fn ticks(&self, fits: impl Fn(&[Tick]) -> bool) -> Vec<Tick> {
        let n = self.n();
        if n == 0 {
            return Vec::new();
        }
        if !self.names.is_empty() {
            // Every category by name at its cell, else every 2nd, 3rd, ... that fits.
            let mut last = Vec::new();
            for stride in 1..=n {
                last = (0..n)
                    .step_by(stride)
                    .map(|i| Tick {
                        frac: (i as f64 + 0.5) / n as f64,
                        label: self.names[i].clone(),
                    })
                    .collect();
                if fits(&last) {
                    break;
                }
            }
            return last;
        }
        if n == 1 {
            let v = if self.log {
                10f64.powf(self.u[0])
            } else {
                self.u[0]
            };
            return vec![Tick {
                frac: 0.5,
                label: fmt_compact(v),
            }];
        }
        let (u0, u1) = self.span();
        let inside = |u: f64| u >= u0 - (u1 - u0) * 1e-9 && u <= u1 + (u1 - u0) * 1e-9;
        let mut candidates: Vec<Vec<Tick>> = Vec::new();
        if self.log {
            let k0 = (u0 - 1e-9).ceil() as i64;
            let k1 = (u1 + 1e-9).floor() as i64;
            let decades = (k1 - k0 + 1).max(0);
            let decade_sets = |out: &mut Vec<Vec<Tick>>| {
                for stride in [1i64, 2, 5, 10, 20, 50, 100] {
                    let first = k0.div_euclid(stride) * stride;
                    let set: Vec<Tick> = (0..)
                        .map(|j| first + j * stride)
                        .take_while(|&k| k <= k1)
                        .filter(|&k| k >= k0)
                        .map(|k| Tick {
                            frac: self.frac(k as f64),
                            label: fmt_decade(k),
                        })
                        .collect();
                    out.push(set);
                    if first + stride > k1 {
                        break;
                    }
                }
            };
            if decades >= 3 {
                decade_sets(&mut candidates);
            }
            // 1-2-5 values per decade.
            if decades < 6 {
                let mut set = Vec::new();
                for k in (u0.floor() as i64)..=(u1.ceil() as i64) {
                    for m in [1.0, 2.0, 5.0] {
                        let v = scaled(m, k);
                        if inside(v.log10()) {
                            set.push(Tick {
                                frac: self.frac(v.log10()),
                                label: fmt_125(m, k),
                            });
                        }
                    }
                }
                if set.len() >= 3 {
                    candidates.push(set);
                }
            }
            if (1..3).contains(&decades) {
                decade_sets(&mut candidates);
            }
            // Linear nice ticks in value space, for narrow ranges.
            let (v0, v1) = (10f64.powf(u0), 10f64.powf(u1));
            for target in (2..=8).rev() {
                let t = nice_ticks(v0, v1, target);
                let set: Vec<Tick> = t
                    .values
                    .iter()
                    .zip(t.labels())
                    .filter(|(&v, _)| v > 0.0 && inside(v.log10()))
                    .map(|(&v, label)| Tick {
                        frac: self.frac(v.log10()),
                        label,
                    })
                    .collect();
                if set.len() >= 2 {
                    candidates.push(set);
                }
            }
        } else {
            for target in (2..=10).rev() {
                let t = nice_ticks(u0, u1, target);
                let set: Vec<Tick> = t
                    .values
                    .iter()
                    .zip(t.labels())
                    .filter(|(&u, _)| inside(u))
                    .filter(|(&u, _)| !self.index || u.fract() == 0.0)
                    .map(|(&u, label)| Tick {
                        frac: self.frac(u),
                        label: if self.index {
                            format!("{}", u as i64)
                        } else {
                            label
                        },
                    })
                    .collect();
                if !set.is_empty() {
                    candidates.push(set);
                }
            }
        }
        candidates
            .iter()
            .find(|s| (2..=n).contains(&s.len()) && fits(s))
            .or_else(|| candidates.iter().find(|s| s.len() >= 2 && fits(s)))
            .or_else(|| candidates.iter().find(|s| fits(s)))
            .or_else(|| candidates.last())
            .map(|s| {
                // Still crowded: keep the first tick only.
                if fits(s) || s.len() <= 1 {
                    s.clone()
                } else {
                    vec![s[0].clone()]
                }
            })
            .unwrap_or_default()
    }
}

/// Colour bar ticks for `scale` on a bar `len` pixels tall. Linear: round values over
/// `lo..hi` ([`linear_ticks`]). Centred with two slopes: each half of the bar gets the
/// round values of its own side, `lo..0` below the middle and `0..hi` above it, asking
/// [`nice_ticks`] for at most half as many as the whole bar, zero once (matplotlib's locator over the
/// whole range would leave a short side without a tick); a centred scale symmetric
/// about zero is the linear one.
fn colorbar_ticks(scale: Scale, len: i32) -> Vec<Tick> {
    let Scale { lo, hi, centred } = scale;
    if !centred || lo == -hi {
        return linear_ticks(lo, hi, len);
    }
    let most = (tick_target(len) / 2).max(2);
    let half = |a: f64, b: f64, offset: f64| {
        ticks_upto(a, b, len / 2, most)
            .into_iter()
            .map(move |t| Tick {
                frac: offset + 0.5 * t.frac,
                label: t.label,
            })
    };
    let mut ticks: Vec<Tick> = half(lo, 0.0, 0.0).collect();
    let upper = half(0.0, hi, 0.5).filter(|t| t.frac > 0.5);
    ticks.extend(upper);
    ticks
}

/// Colour bar ticks for the range `lo..hi` on a bar `len` pixels tall, linear; a
/// constant range gets one tick in the middle.
fn linear_ticks(lo: f64, hi: f64, len: i32) -> Vec<Tick> {
    ticks_upto(lo, hi, len, tick_target(len))
}

/// The most ticks a colour bar `len` pixels tall asks [`nice_ticks`] for: one per 30
/// px, 2 to 10.
fn tick_target(len: i32) -> usize {
    (len / 30).clamp(2, 10) as usize
}

/// [`linear_ticks`] asking [`nice_ticks`] for at most `most`, fewer where their labels
/// would not fit.
fn ticks_upto(lo: f64, hi: f64, len: i32, most: usize) -> Vec<Tick> {
    if hi == lo {
        return vec![Tick {
            frac: 0.5,
            label: fmt_compact(lo),
        }];
    }
    let tol = (hi - lo) * 1e-9;
    let mut best = Vec::new();
    for target in (2..=most).rev() {
        let t = nice_ticks(lo, hi, target);
        let set: Vec<Tick> = t
            .values
            .iter()
            .zip(t.labels())
            .filter(|(&v, _)| v >= lo - tol && v <= hi + tol)
            .map(|(&v, label)| Tick {
                frac: normalize(v, lo, hi).clamp(0.0, 1.0),
                label,
            })
            .collect();
        let ok = spacing_ok(&set, len, |_, _| GLYPH_SIZE + 6);
        best = set;
        if ok {
            break;
        }
    }
    best
}

/// `m * 10^k`, rounded once (so that 2e-3 prints as `0.002`).
fn scaled(m: f64, k: i64) -> f64 {
    let k = k.clamp(-320, 320) as i32;
    if (-22..0).contains(&k) {
        m / 10f64.powi(-k)
    } else {
        m * 10f64.powi(k)
    }
}

/// Label of the decade `10^k`: plain for `1e-3 ..= 1e4`, else `1e{k}`.
fn fmt_decade(k: i64) -> String {
    fmt_125(1.0, k)
}

/// Label of `m * 10^k` (`m` in 1, 2, 5).
fn fmt_125(m: f64, k: i64) -> String {
    if (-3..=4).contains(&k) {
        format!("{}", scaled(m, k))
    } else {
        format!("{}e{k}", m as i64)
    }
}

/// A short label for an arbitrary value: about four significant digits,
/// scientific notation for very small or large magnitudes.
fn fmt_compact(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((mant, exp)) if mant.contains('.') => {
                format!("{}e{exp}", mant.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Contour levels, each labelled with its value.
    fn labelled(levels: &[f64]) -> Vec<ContourLevel> {
        levels
            .iter()
            .map(|&v| ContourLevel {
                value: v,
                label: format!("{v}"),
                ticks: None,
            })
            .collect()
    }

    fn grid(nx: usize, ny: usize, f: impl Fn(usize, usize) -> f64) -> Heatmap {
        let x = HeatAxis::new("x", (0..nx).map(|i| i as f64).collect());
        let y = HeatAxis::new("y", (0..ny).map(|i| i as f64 * 10.0).collect());
        let mut values = Vec::new();
        for iy in 0..ny {
            for ix in 0..nx {
                values.push(f(ix, iy));
            }
        }
        let mut h = Heatmap::new(x, y, values);
        h.width = 400;
        h.height = 300;
        h
    }

    /// A ramp along x over 20 x 12 cells (cell `ix` holds `ix`), 600 x 400 px, its
    /// plot box and its panel.
    fn ramp_in_its_box() -> (Heatmap, Rect, HeatPanel) {
        let mut h = grid(20, 12, |ix, _| ix as f64);
        h.width = 600;
        h.height = 400;
        let (_, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let panel = h.panel_list()[0].clone();
        (h, plot.unwrap(), panel)
    }

    fn px(buf: &[u8], w: usize, x: usize, y: usize) -> [u8; 4] {
        let i = (y * w + x) * 4;
        [buf[i], buf[i + 1], buf[i + 2], buf[i + 3]]
    }

    fn rgba(c: [u8; 3]) -> [u8; 4] {
        [c[0], c[1], c[2], 255]
    }

    #[test]
    fn cells_3x2_exact_colours_row0_at_bottom() {
        // Row 0: 0 1 2, row 1: 3 4 5; range 0..5 -> t = v / 5 ->
        // indices 0, 51, 102, 153, 204, 255.
        let h = grid(3, 2, |ix, iy| (iy * 3 + ix) as f64);
        let cells = h.cells_rgba();
        assert_eq!(cells.len(), 3 * 2 * 4);
        let table = Colormap::Viridis.table();
        let expect = |k: usize| rgba(table[k]);
        // Image row 0 (top) is grid row 1.
        assert_eq!(px(&cells, 3, 0, 0), expect(153));
        assert_eq!(px(&cells, 3, 1, 0), expect(204));
        assert_eq!(px(&cells, 3, 2, 0), expect(255));
        assert_eq!(px(&cells, 3, 0, 1), expect(0));
        assert_eq!(px(&cells, 3, 1, 1), expect(51));
        assert_eq!(px(&cells, 3, 2, 1), expect(102));
        // Known matplotlib viridis ends and middle.
        assert_eq!(table[0], [68, 1, 84]);
        assert_eq!(table[128], [33, 145, 140]);
        assert_eq!(table[255], [253, 231, 37]);

        // Explicit (reversed) range and clamping; cividis.
        let mut h2 = h.clone();
        h2.range = Some((4.0, 2.0));
        h2.colormap = Colormap::Cividis;
        let c = h2.cells_rgba();
        let ct = Colormap::Cividis.table();
        assert_eq!(px(&c, 3, 0, 1), rgba(ct[0])); // 0 -> clamped
        assert_eq!(px(&c, 3, 2, 1), rgba(ct[0])); // 2 -> t = 0
        assert_eq!(px(&c, 3, 0, 0), rgba(ct[128])); // 3 -> t = 0.5 -> 128
        assert_eq!(px(&c, 3, 2, 0), rgba(ct[255])); // 5 -> clamped
    }

    /// The painters read a box's pixels through [`ShownCells`]: every pixel's code is
    /// the code of the cell the documented nearest-cell rule gives it (column
    /// `px * nx / w`, row `ny - 1 - py * ny / h`), and only cells some pixel shows are
    /// coded (at most `min(nx, w) x min(ny, h)`: what a map of more cells than pixels
    /// holds). Fresh random grids and boxes each run, fewer and more cells than pixels,
    /// with empty and hatched cells; the seed is printed.
    #[test]
    fn shown_cells_are_the_nearest_cell_of_every_pixel_and_no_more() {
        let seed = crate::consistency::fresh_seed();
        println!("seed {seed}");
        let mut rng = crate::consistency::SplitMix64(seed);
        let mut pick = |n: usize| (rng.next_u64() % n as u64) as usize;
        for case in 0..40 {
            let (nx, ny) = (
                1 + pick(if case % 2 == 0 { 40 } else { 3000 }),
                1 + pick(900),
            );
            let (w, h) = (1 + pick(700) as u32, 1 + pick(500) as u32);
            let mut panel = HeatPanel::default();
            for i in 0..nx * ny {
                let r = pick(100);
                panel
                    .values
                    .push(if r < 5 { f64::NAN } else { (i % 977) as f64 });
                panel.flags.push(u8::from(r < 2));
            }
            let scale = Scale::linear(0.0, 976.0);
            let shown = panel.shown_cells((nx, ny), scale, (w, h));
            let ctx = format!("seed {seed}, case {case}: {nx} x {ny} cells, {w} x {h} px");
            assert_eq!(
                (shown.cols.len(), shown.rows.len()),
                (w as usize, h as usize),
                "{ctx}"
            );
            assert_eq!(shown.nc, nx.min(w as usize), "{ctx}");
            assert_eq!(shown.codes.len(), shown.nc * ny.min(h as usize), "{ctx}");
            let mut used = vec![false; shown.codes.len()];
            for py in 0..h as usize {
                for px in 0..w as usize {
                    let (ix, iy) = (px * nx / w as usize, ny - 1 - py * ny / h as usize);
                    let i = iy * nx + ix;
                    let want = if panel.flags[i] == FLAG_DIVERGED {
                        CODE_HATCHED
                    } else if panel.values[i].is_nan() {
                        CODE_EMPTY
                    } else {
                        cell_index(panel.values[i], scale)
                    };
                    let k = shown.rows[py] as usize * shown.nc + shown.cols[px] as usize;
                    assert_eq!(
                        shown.codes[k], want,
                        "{ctx}: pixel ({px}, {py}), cell ({ix}, {iy})"
                    );
                    used[k] = true;
                }
            }
            assert!(used.iter().all(|&u| u), "{ctx}: a code no pixel shows");
        }
        let empty = HeatPanel::default().shown_cells((0, 5), Scale::linear(0.0, 1.0), (10, 10));
        assert!(empty.codes.is_empty() && empty.cols.is_empty());
    }

    #[test]
    fn mapping_is_pure_and_documented() {
        assert_eq!(normalize(3.0, 1.0, 5.0), 0.5);
        assert_eq!(normalize(7.0, 2.0, 2.0), 0.5);
        // matplotlib's lookup for N = 256: floor(t * 256), clamped.
        assert_eq!(Colormap::index(0.5), Some(128));
        assert_eq!(Colormap::index(1.01 / 256.0), Some(1));
        assert_eq!(Colormap::index(0.99 / 256.0), Some(0));
        for cm in Colormap::ALL {
            assert_eq!(cm.lookup(0.25), Some(cm.table()[64]));
        }
        // Constant grid: every cell is the middle colour.
        let h = grid(2, 2, |_, _| 7.0);
        let c = h.cells_rgba();
        for k in 0..4 {
            assert_eq!(
                px(&c, 2, k % 2, k / 2),
                rgba(Colormap::Viridis.table()[128])
            );
        }
        // Infinities take the under and over colours, not the ends; they do not widen
        // the automatic range.
        let h = grid(4, 1, |ix, _| {
            [f64::NEG_INFINITY, 1.0, 2.0, f64::INFINITY][ix]
        });
        assert_eq!(h.value_range(), Some((1.0, 2.0)));
        let c = h.cells_rgba();
        assert_eq!(px(&c, 4, 0, 0), UNDER_COLOR);
        assert_eq!(px(&c, 4, 1, 0), rgba(Colormap::Viridis.table()[0]));
        assert_eq!(px(&c, 4, 2, 0), rgba(Colormap::Viridis.table()[255]));
        assert_eq!(px(&c, 4, 3, 0), OVER_COLOR);
    }

    #[test]
    fn nan_cells_grey_and_diverged_marked() {
        let mut h = grid(3, 2, |ix, iy| (iy * 3 + ix) as f64);
        h.values[1] = f64::NAN; // (ix 1, iy 0)
        h.values[5] = f64::NAN; // (ix 2, iy 1), also diverged
        h.flags = vec![0, 0, 0, 1, 0, 1];
        let c = h.cells_rgba();
        assert_eq!(px(&c, 3, 1, 1), NO_VALUE_COLOR);
        assert_eq!(px(&c, 3, 0, 0), DIVERGED_COLOR);
        assert_eq!(px(&c, 3, 2, 0), DIVERGED_COLOR);
        // Range comes from the finite values 0, 2, 3, 4.
        assert_eq!(h.value_range(), Some((0.0, 4.0)));
        assert_eq!(px(&c, 3, 2, 1), rgba(Colormap::Viridis.table()[128]));
        // No table entry is mistaken for the special colours.
        for cm in Colormap::ALL {
            for e in cm.table() {
                assert_ne!(rgba(*e), NO_VALUE_COLOR);
                assert_ne!(rgba(*e), DIVERGED_COLOR);
            }
        }
        // Short values / flags: missing cells are NaN and normal.
        h.values.truncate(2);
        h.flags.truncate(1);
        let c = h.cells_rgba();
        assert_eq!(px(&c, 3, 0, 0), NO_VALUE_COLOR);

        // In the picture: grey, hatched dark red and the legend entries.
        let mut h = grid(2, 1, |ix, _| ix as f64);
        h.values[0] = f64::NAN;
        h.flags = vec![0, 1];
        let (canvas, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let mid_y = (plot.y + plot.h / 2) as u32;
        let left = canvas.pixel((plot.x + plot.w / 4) as u32, mid_y);
        assert_eq!(left, NO_VALUE_COLOR);
        let (dark, light) = right_cell_stripes(&canvas, plot, (DIVERGED_COLOR, DIVERGED_LIGHT));
        assert!(dark > light && light > 0, "{dark} {light}");
        // Legend swatches below the plot.
        let below = &canvas.rgba[((plot.y + plot.h + 20) * canvas.width as i32 * 4) as usize..];
        assert!(below.chunks(4).any(|p| p == NO_VALUE_COLOR));
        assert!(below.chunks(4).any(|p| p == DIVERGED_COLOR));
    }

    /// The second hatched status ([`FLAG_HATCH_BACK`]) is hatched in the same colours
    /// the other way: in a cell of [`FLAG_DIVERGED`] the light stripes rise to the
    /// right (each light pixel's upper-right neighbour light, its lower-right one not),
    /// in a [`FLAG_HATCH_BACK`] cell they fall; the legend shows the falling stripes,
    /// and [`Heatmap::contents`] tells the two apart.
    #[test]
    fn a_second_hatched_status_is_hatched_the_other_way() {
        let mut h = grid(2, 1, |ix, _| ix as f64);
        h.colormap = Colormap::Diverging;
        h.flags = vec![FLAG_DIVERGED, FLAG_HATCH_BACK];
        h.hatched_label = "diverged".into();
        h.hatched_back_label = "limit cycle".into();
        let shows = h.contents();
        assert!(shows.hatched && shows.hatched_back, "{shows:?}");
        let (canvas, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let (dark, light) = (HATCH_DARK, HATCH_LIGHT);
        // Counts, over the inner pixels of one cell, of light pixels whose up-right and
        // down-right neighbours are light.
        let slants = |x0: i32, x1: i32| {
            let (mut rising, mut falling, mut lit) = (0, 0, 0);
            for y in plot.y + 2..plot.y + plot.h - 2 {
                for x in x0 + 2..x1 - 2 {
                    let at = |x: i32, y: i32| canvas.pixel(x as u32, y as u32);
                    let p = at(x, y);
                    assert!(p == dark || p == light, "{p:?} at ({x}, {y})");
                    if p == light {
                        lit += 1;
                        rising += usize::from(at(x + 1, y - 1) == light);
                        falling += usize::from(at(x + 1, y + 1) == light);
                    }
                }
            }
            (rising, falling, lit)
        };
        let mid = plot.x + plot.w / 2;
        let (r, f, lit) = slants(plot.x, mid);
        assert!(
            lit > 100 && r == lit && f < lit / 2,
            "diverged: {r} {f} of {lit}"
        );
        let (r, f, lit) = slants(mid, plot.x + plot.w);
        assert!(
            lit > 100 && f == lit && r < lit / 2,
            "limit cycle: {r} {f} of {lit}"
        );
        // The legend below shows the second's stripes falling; so it does when the
        // second kind has no words of its own (the default's).
        let falling_in_legend = |canvas: &Canvas| {
            let below = (plot.y + plot.h + 8) as u32..canvas.height - 1;
            below
                .flat_map(|y| (0..canvas.width - 1).map(move |x| (x, y)))
                .any(|(x, y)| {
                    canvas.pixel(x, y) == light
                        && canvas.pixel(x + 1, y + 1) == light
                        && canvas.pixel(x + 1, y - 1) != light
                })
        };
        assert!(
            falling_in_legend(&canvas),
            "no falling stripes in the legend"
        );
        h.hatched_back_label.clear();
        let (unnamed, _) = h.render_layout(&Painter::Cpu).unwrap();
        assert!(
            falling_in_legend(&unnamed),
            "an unnamed second kind left the legend"
        );
        // Without the second kind, the contents name the first alone.
        h.flags = vec![FLAG_DIVERGED, 0];
        let shows = h.contents();
        assert!(shows.hatched && !shows.hatched_back, "{shows:?}");
    }

    /// The pixels of `stripes` (dark, light) along the middle row of the right cell of
    /// a 2 x 1 map in plot box `plot`; any other colour there panics.
    fn right_cell_stripes(
        canvas: &Canvas,
        plot: Rect,
        stripes: ([u8; 4], [u8; 4]),
    ) -> (usize, usize) {
        let mid_y = (plot.y + plot.h / 2) as u32;
        let (mut dark, mut light) = (0, 0);
        for x in plot.x + plot.w / 2 + 1..plot.x + plot.w {
            match canvas.pixel(x as u32, mid_y) {
                p if p == stripes.0 => dark += 1,
                p if p == stripes.1 => light += 1,
                p => panic!("unexpected {p:?} in a diverged cell, stripes {stripes:?}"),
            }
        }
        (dark, light)
    }

    /// Regression (the quickstart's growth-rate map hatched its diverged cells in dark
    /// red and pink over `RdBu_r`, whose top end is dark red: they read as fast-growing
    /// cells): each stripe of a map's hatching lies at least 60 RGB steps (Euclidean)
    /// from every entry of that map and from the no-value grey; drawn, a diverging
    /// map's hatched cell holds its stripes and nothing of the red one.
    #[test]
    fn hatching_is_far_from_every_colour_of_its_map() {
        let dist = |a: [u8; 4], b: [u8; 3]| {
            (0..3)
                .map(|c| (a[c] as f64 - b[c] as f64).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        for cm in Colormap::ALL {
            let (dark, light) = hatch_colors(cm);
            for stripe in [dark, light] {
                let nearest = cm
                    .table()
                    .iter()
                    .map(|&e| dist(stripe, e))
                    .fold(f64::INFINITY, f64::min);
                println!("{}: {stripe:?} nearest entry at {nearest:.1}", cm.name());
                assert!(nearest >= 60.0, "{}: {stripe:?} at {nearest:.1}", cm.name());
                let g = no_value_color(cm);
                assert!(
                    dist(stripe, [g[0], g[1], g[2]]) >= 60.0,
                    "{stripe:?} near grey"
                );
            }
            // Regression (over RdBu the light grey of no value lay 36 RGB steps from
            // a light blue, so an empty cell read as a small negative value).
            let grey = no_value_color(cm);
            let nearest = cm
                .table()
                .iter()
                .map(|&e| dist(grey, e))
                .fold(f64::INFINITY, f64::min);
            println!(
                "{}: no value {grey:?} nearest entry at {nearest:.1}",
                cm.name()
            );
            assert!(
                nearest >= 60.0,
                "{}: no value {grey:?} at {nearest:.1}",
                cm.name()
            );
        }
        let mut h = grid(2, 1, |ix, _| [-1.0, 3.0][ix]);
        h.colormap = Colormap::Diverging;
        h.values[1] = f64::NAN;
        h.flags = vec![0, 1];
        let (canvas, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let (dark, light) = right_cell_stripes(&canvas, plot.unwrap(), (HATCH_DARK, HATCH_LIGHT));
        assert!(dark > light && light > 0, "{dark} {light}");
        assert_eq!(h.cells_rgba()[4..8], HATCH_DARK);
        // A sampled map's hatched point takes the same dark colour, not the red one.
        let mut sc = Heatmap::new(
            HeatAxis::new("x", vec![0.0, 1.0]),
            HeatAxis::new("y", vec![0.0, 1.0]),
            Vec::new(),
        );
        sc.colormap = Colormap::Diverging;
        sc.points = vec![(0.5, 0.5, f64::NAN, FLAG_DIVERGED), (0.2, 0.8, 1.0, 0)];
        let c = sc.render();
        let count = |k: [u8; 4]| c.rgba.chunks_exact(4).filter(|p| *p == k).count();
        assert!(
            count(HATCH_DARK) > 10 && count(DIVERGED_COLOR) == 0,
            "{} {}",
            count(HATCH_DARK),
            count(DIVERGED_COLOR)
        );
    }

    /// A sampled map's points take the marker shapes of their choice value, each of
    /// the disc's area (within 2 %, by sampling each shape's inside on a 0.02 px
    /// lattice); probe points inside one shape and outside another tell them apart (a
    /// square's corner beyond the disc, a diamond's tip beyond the square, a
    /// triangle's apex beyond the other triangle's base); each point drawn alone
    /// touches exactly the pixels its shape's edge distance puts within half a pixel,
    /// and, measured apart from that distance's scale (to the nearest of the shape's
    /// inside points on a 0.05 px lattice), every pixel within 0.5 px and none beyond
    /// 1.06 px (a diamond's distance unscaled by 1/√2 left pixels 0.46 px out
    /// untouched). The legend
    /// names the shapes taken, and none without words for each.
    #[test]
    fn scattered_points_take_their_marker_shapes_of_equal_area() {
        use Marker::*;
        let r = POINT_RADIUS;
        let inside = |m: Marker, dx: f64, dy: f64| m.edge_distance((dx, dy), r) < 0.0;
        let step = 0.02;
        let n = (2.0 * r / step) as i64;
        for m in Marker::ALL {
            let count = (-n..=n)
                .flat_map(|i| (-n..=n).map(move |j| (i as f64 * step, j as f64 * step)))
                .filter(|&(dx, dy)| inside(m, dx, dy))
                .count();
            let area = count as f64 * step * step;
            let disc = std::f64::consts::PI * r * r;
            assert!(
                (area / disc - 1.0).abs() < 0.02,
                "{m:?}: {area} px² against {disc}"
            );
        }
        let corner = 0.75 * r;
        assert!(inside(Square, corner, corner) && !inside(Disc, corner, corner));
        assert!(inside(Diamond, 0.0, 1.1 * r) && !inside(Square, 0.0, 1.1 * r));
        assert!(!inside(Disc, 0.0, 1.1 * r));
        // Up is -y on the canvas.
        assert!(inside(TriangleUp, 0.0, -1.25 * r) && !inside(TriangleDown, 0.0, -1.25 * r));
        assert!(inside(TriangleDown, 0.0, 1.25 * r) && !inside(TriangleUp, 0.0, 1.25 * r));
        let mut sc = Heatmap::new(
            HeatAxis::new("x", vec![0.0, 1.0]),
            HeatAxis::new("y", vec![0.0, 1.0]),
            Vec::new(),
        );
        sc.width = 300;
        sc.height = 240;
        sc.range = Some((0.0, 1.0));
        for (k, m) in Marker::ALL.into_iter().enumerate() {
            let mut one = sc.clone();
            one.points = vec![(0.5, 0.5, 0.5, 0)];
            one.point_markers = vec![k as u8];
            let (c, plot) = one.render_layout(&Painter::Cpu).unwrap();
            let plot = plot.unwrap();
            // The point's centre as the map places it (see `draw_points`).
            let (cx, cy) = (
                plot.x as f64 + 0.5 * plot.w as f64,
                plot.y as f64 + 0.5 * plot.h as f64,
            );
            let pixels = (plot.y + 2..plot.y + plot.h - 2)
                .flat_map(|y| (plot.x + 2..plot.x + plot.w - 2).map(move |x| (x, y)));
            // The shape's inside on a 0.05 px lattice, for distances measured apart
            // from `edge_distance`'s scale.
            let h = 0.05;
            let k = (2.0 * r / h) as i64;
            let inner: Vec<(f64, f64)> = (-k..=k)
                .flat_map(|i| (-k..=k).map(move |j| (i as f64 * h, j as f64 * h)))
                .filter(|&(dx, dy)| inside(m, dx, dy))
                .collect();
            let mut near_edge = 0;
            for (x, y) in pixels {
                let touched = c.pixel(x as u32, y as u32) != SCATTER_BG;
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                let e = m.edge_distance((dx, dy), r);
                assert_eq!(touched, e < 0.5, "{m:?} at ({x}, {y}): edge distance {e}");
                // The distance to the inside (a lattice point's, no less than the
                // true one, which bounds the edges' distance): within 0.5 px touched
                // (an outline half a pixel wide); beyond 1.06 px not (a 60° corner's
                // edges reach twice as far along its bisector as a half plane's).
                if dx.abs() > 2.0 * r + 2.0 || dy.abs() > 2.0 * r + 2.0 {
                    continue;
                }
                let d = inner
                    .iter()
                    .map(|p| (p.0 - dx).hypot(p.1 - dy))
                    .fold(f64::INFINITY, f64::min);
                if d < 0.5 {
                    assert!(
                        touched,
                        "{m:?} at ({x}, {y}): {d:.2} px from the shape, untouched"
                    );
                    near_edge += usize::from(d > 0.36);
                }
                assert!(
                    d < 1.06 || !touched,
                    "{m:?} at ({x}, {y}): {d:.2} px away, touched"
                );
            }
            // (The disc of radius 3.5 about a pixel centre has none.)
            eprintln!("{m:?}: {near_edge} pixels 0.36 to 0.5 px outside");
            assert!(
                m == Disc || near_edge > 0,
                "{m:?}: no pixel 0.36 to 0.5 px outside"
            );
        }
        // The legend's entries: the shapes taken, in order, with their words.
        sc.points = vec![(0.2, 0.2, 0.5, 0), (0.8, 0.8, 0.5, 0), (0.5, 0.5, 0.5, 0)];
        sc.point_markers = vec![2, 0, 2];
        sc.marker_labels = vec!["solid".into(), "IRW".into(), "DCW".into()];
        assert_eq!(sc.shapes_shown(), [(Disc, "solid"), (TriangleUp, "DCW")]);
        sc.marker_labels.truncate(2);
        assert!(sc.shapes_shown().is_empty());
    }

    #[test]
    fn render_places_cells_row0_at_bottom() {
        let h = grid(2, 2, |ix, iy| (iy * 2 + ix) as f64);
        let (c, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let cells = h.cells_rgba();
        let at = |fx: f64, fy: f64| {
            c.pixel(
                (plot.x as f64 + fx * plot.w as f64) as u32,
                (plot.y as f64 + fy * plot.h as f64) as u32,
            )
        };
        // Top-left quadrant of the picture = image row 0 = grid row 1.
        assert_eq!(at(0.25, 0.25), px(&cells, 2, 0, 0));
        assert_eq!(at(0.75, 0.25), px(&cells, 2, 1, 0));
        assert_eq!(at(0.25, 0.75), px(&cells, 2, 0, 1));
        assert_eq!(at(0.75, 0.75), px(&cells, 2, 1, 1));
        assert_eq!(at(0.25, 0.75), rgba(Colormap::Viridis.table()[0]));
        assert_eq!(at(0.75, 0.25), rgba(Colormap::Viridis.table()[255]));
        // The cell block fills the plot box exactly, framed outside.
        assert_eq!(at(0.0, 0.0), px(&cells, 2, 0, 0));
        assert_eq!(
            c.pixel((plot.x + plot.w - 1) as u32, (plot.y + plot.h - 1) as u32),
            px(&cells, 2, 1, 1)
        );
        assert_eq!(c.pixel((plot.x - 1) as u32, plot.y as u32), FRAME);
    }

    fn sample() -> Heatmap {
        let n = 64;
        let xs: Vec<f64> = (0..n)
            .map(|i| 10f64.powf(-2.0 + 3.0 * i as f64 / 63.0))
            .collect();
        let ys: Vec<f64> = (0..n).map(|i| 20.0 + i as f64 * 2.5).collect();
        let mut values = Vec::new();
        let mut flags = Vec::new();
        for iy in 0..n {
            for ix in 0..n {
                let (a, b) = (ix as f64 / 10.0, iy as f64 / 12.0);
                let v = 150.0 + 100.0 * a.sin() * b.cos();
                let nan = ix > 50 && iy < 8;
                values.push(if nan { f64::NAN } else { v });
                flags.push(u8::from(ix < 6 && iy > 55));
            }
        }
        let mut h = Heatmap::new(
            HeatAxis::new_log("conicity [-]", xs),
            HeatAxis::new("mass [t]", ys),
            values,
        );
        h.flags = flags;
        h.title = "Critical speed".into();
        h.colorbar_label = "linear critical speed [km/h]".into();
        h
    }

    #[test]
    fn deterministic_png_bytes() {
        let h = sample();
        let a = h.render().encode_png().unwrap();
        let b = h.clone().render().encode_png().unwrap();
        assert_eq!(a, b);
        let mut other = h.clone();
        other.values[100] += 50.0;
        assert_ne!(a, other.render().encode_png().unwrap());
        let mut other = h.clone();
        other.colormap = Colormap::Cividis;
        assert_ne!(a, other.render().encode_png().unwrap());
    }

    #[test]
    fn save_png_round_trip() {
        let dir = std::env::temp_dir().join(format!("railsweep-heatmap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("heatmap.png");
        let h = sample();
        h.save_png(&path).unwrap();
        let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
        let mut reader = png::Decoder::new(file).read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (800, 600));
        assert_eq!(&buf[..info.buffer_size()], &h.render().rgba[..]);
        if let Some(keep) = std::env::var_os("RAILSWEEP_KEEP_PLOT") {
            std::fs::copy(&path, Path::new(&keep).join("heatmap.png")).unwrap();
            let mut c = h.clone();
            c.colormap = Colormap::Cividis;
            c.save_png(&Path::new(&keep).join("heatmap-cividis.png"))
                .unwrap();
        }
        let _ = std::fs::remove_dir_all(&dir);
        let err = h
            .save_png(Path::new("/nonexistent-railsweep-dir/x/heat.png"))
            .unwrap_err();
        assert!(err
            .to_string()
            .contains("/nonexistent-railsweep-dir/x/heat.png"));
    }

    #[test]
    fn degenerate_grids_do_not_panic() {
        let mut cases = vec![
            grid(1, 1, |_, _| 3.0),
            grid(1, 7, |_, iy| iy as f64),
            grid(9, 1, |ix, _| ix as f64),
            grid(4, 3, |_, _| f64::NAN),
            grid(0, 0, |_, _| 0.0),
            grid(0, 5, |_, _| 0.0),
            grid(3, 3, |_, _| f64::INFINITY),
        ];
        // Log axes: wide, narrow, single point, invalid (non-positive).
        let mut h = grid(50, 40, |ix, iy| (ix * iy) as f64);
        h.x = HeatAxis::new_log("f [Hz]", (0..50).map(|i| 1e-3 * 1.5f64.powi(i)).collect());
        h.y = HeatAxis::new_log("v [m/s]", (0..40).map(|i| 50.0 + i as f64).collect());
        cases.push(h.clone());
        h.x = HeatAxis::new_log("one", vec![42.0]);
        h.y = HeatAxis::new_log("bad", (0..40).map(|i| i as f64 - 3.0).collect());
        cases.push(h.clone());
        // Decreasing and non-monotone coordinates, huge and tiny values.
        h.x = HeatAxis::new("dec", (0..50).map(|i| 100.0 - i as f64).collect());
        h.y = HeatAxis::new("zigzag", (0..40).map(|i| (i % 3) as f64).collect());
        h.values = (0..2000).map(|i| 1e-300 * i as f64).collect();
        cases.push(h.clone());
        h.values = (0..2000)
            .map(|i| if i % 2 == 0 { 1e308 } else { -1e308 })
            .collect();
        h.range = Some((f64::NAN, 1.0));
        cases.push(h);
        let keep = std::env::var_os("RAILSWEEP_KEEP_PLOT");
        for (k, base) in cases.iter().enumerate() {
            if let Some(dir) = &keep {
                base.save_png(&Path::new(dir).join(format!("heatmap-degenerate-{k}.png")))
                    .unwrap();
            }
            for (w, hgt) in [(400, 300), (0, 0), (1, 1), (30, 500), (500, 30), (60, 60)] {
                let mut m = base.clone();
                m.width = w;
                m.height = hgt;
                m.title = "A rather long title for such a small picture".into();
                m.colorbar_label = "value".into();
                let c = m.render();
                assert_eq!(c.rgba.len(), (w * hgt * 4) as usize);
                let (nx, ny) = m.dims();
                assert_eq!(m.cells_rgba().len(), nx * ny * 4);
            }
        }
        // The all-NaN grid still draws the cells (grey) and the legend.
        let (c, plot) = grid(4, 3, |_, _| f64::NAN)
            .render_layout(&Painter::Cpu)
            .unwrap();
        let plot = plot.unwrap();
        assert_eq!(
            c.pixel((plot.x + 3) as u32, (plot.y + 3) as u32),
            NO_VALUE_COLOR
        );
    }

    #[test]
    fn axis_ticks() {
        // Linear: 0..10 at cell centres, labels in axis units.
        let m = AxisMap::new(&HeatAxis::new("", (0..11).map(|i| i as f64).collect()));
        let t = m.ticks(|_| true);
        assert!(t.len() >= 5, "{t:?}");
        let zero = t.iter().find(|t| t.label == "0").unwrap();
        assert!((zero.frac - 0.5 / 11.0).abs() < 1e-12);
        assert!(t.iter().all(|t| (0.0..=1.0).contains(&t.frac)));
        // Log, 4 decades: decade ticks at cell centres.
        let v: Vec<f64> = (0..31)
            .map(|i| 10f64.powf(-1.0 + i as f64 / 10.0))
            .collect();
        let m = AxisMap::new(&HeatAxis::new_log("", v));
        let t = m.ticks(|_| true);
        let labels: Vec<&str> = t.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["0.1", "1", "10", "100"]);
        assert!((t[1].frac - 10.5 / 31.0).abs() < 1e-9);
        // Many decades: strided, compact labels.
        let v: Vec<f64> = (0..21).map(|i| 10f64.powi(i - 10)).collect();
        let m = AxisMap::new(&HeatAxis::new_log("", v));
        let t = m.ticks(|s| s.len() <= 6);
        assert!(t.len() >= 2 && t.len() <= 6, "{t:?}");
        assert!(t.iter().any(|t| t.label.contains('e')), "{t:?}");
        // Narrow log range: linear-looking nice values.
        let v: Vec<f64> = (0..20).map(|i| 50.0 + 5.0 * i as f64).collect();
        let m = AxisMap::new(&HeatAxis::new_log("", v));
        let t = m.ticks(|_| true);
        assert!(t.len() >= 3, "{t:?}");
        assert!(t.iter().all(|t| t.label.parse::<f64>().is_ok()), "{t:?}");
        // Coordinates a log axis cannot place: the cells in order, by value; values
        // that are not finite: by cell index.
        let m = AxisMap::new(&HeatAxis::new_log("", vec![1.5, -1.0, 3.0, 4.0]));
        let labels: Vec<String> = m.ticks(|_| true).into_iter().map(|t| t.label).collect();
        assert_eq!(labels, ["1.5", "-1", "3", "4"]);
        let m = AxisMap::new(&HeatAxis::new("", vec![1.5, f64::NAN, 3.0]));
        let labels: Vec<String> = m.ticks(|_| true).into_iter().map(|t| t.label).collect();
        assert_eq!(labels, ["0", "1", "2"]);
        // Unevenly spaced values (a sweep's hand-picked list): each tick names a grid
        // point at its cell, every second where all do not fit; round values between
        // them would read as a scale the cells do not have. Evenly spaced in the log,
        // a log axis keeps its decades.
        let m = AxisMap::new(&HeatAxis::new("", vec![0.0, 1.0, 10.0, 30.0, 60.0]));
        let t = m.ticks(|_| true);
        let labels: Vec<&str> = t.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["0", "1", "10", "30", "60"]);
        for (i, t) in t.iter().enumerate() {
            assert!((t.frac - (i as f64 + 0.5) / 5.0).abs() < 1e-12, "{t:?}");
        }
        let t = m.ticks(|s| s.len() <= 3);
        let labels: Vec<&str> = t.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["0", "10", "60"]);
        let m = AxisMap::new(&HeatAxis::new("", vec![0.05, 0.1, 0.2, 0.3, 0.4]));
        assert_eq!(m.ticks(|_| true)[0].label, "0.05");
        // Neighbours that four figures would not tell apart: in full.
        let m = AxisMap::new(&HeatAxis::new("", vec![100.0, 100.05, 100.1, 120.0]));
        let labels: Vec<String> = m.ticks(|_| true).into_iter().map(|t| t.label).collect();
        assert_eq!(labels, ["100", "100.05", "100.1", "120"]);
        // Not monotone: the cells in the order given, by value.
        let m = AxisMap::new(&HeatAxis::new("", vec![0.3, 0.1, 0.2]));
        let labels: Vec<String> = m.ticks(|_| true).into_iter().map(|t| t.label).collect();
        assert_eq!(labels, ["0.3", "0.1", "0.2"]);
        let m = AxisMap::new(&HeatAxis::new_log("", vec![1.0, 10.0, 100.0, 1000.0]));
        let labels: Vec<String> = m.ticks(|_| true).into_iter().map(|t| t.label).collect();
        assert_eq!(labels, ["1", "10", "100", "1000"]);
        // Evenly spaced (a range's values, rounding included): round values.
        let v: Vec<f64> = (0..7)
            .map(|i| 0.13 + i as f64 * (0.55 - 0.13) / 6.0)
            .collect();
        let t = AxisMap::new(&HeatAxis::new("", v)).ticks(|_| true);
        assert!(t.iter().any(|t| t.label == "0.3"), "{t:?}");
        assert!(t.iter().all(|t| t.label != "0.13"), "{t:?}");
        // Colour bar.
        let t = linear_ticks(0.0, 1.0, 300);
        assert_eq!(t.first().unwrap().frac, 0.0);
        assert_eq!(t.last().unwrap().frac, 1.0);
        assert_eq!(linear_ticks(2.0, 2.0, 300)[0].label, "2");
        assert_eq!(fmt_compact(123.456789), "123.5");
        assert_eq!(fmt_compact(1.5e-7), "1.5e-7");
        assert_eq!(fmt_125(2.0, -3), "0.002");
        assert_eq!(fmt_decade(6), "1e6");
    }

    /// Pixels dark enough to be a contour line (no colormap entry is this dark).
    fn is_line(c: [u8; 4]) -> bool {
        c[0] < 60 && c[1] < 60 && c[2] < 60
    }

    #[test]
    fn a_known_field_has_its_colours_where_they_belong() {
        // Ramp along x (t = ix / 9) on a 10 x 6 grid: each cell's centre pixel is the
        // colormap's entry of its own column, whatever its row.
        let mut h = grid(10, 6, |ix, _| ix as f64);
        h.width = 600;
        h.height = 400;
        let (c, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let centre = |ix: usize, iy: usize, nx: usize, ny: usize| {
            let px = plot.x as f64 + (ix as f64 + 0.5) * plot.w as f64 / nx as f64;
            let py = plot.y as f64 + plot.h as f64 - (iy as f64 + 0.5) * plot.h as f64 / ny as f64;
            c.pixel(px as u32, py as u32)
        };
        let table = Colormap::Viridis.table();
        for iy in 0..6 {
            for ix in 0..10 {
                let k = Colormap::index(ix as f64 / 9.0).unwrap();
                assert_eq!(centre(ix, iy, 10, 6), rgba(table[k]), "cell ({ix}, {iy})");
            }
        }
        // Ramp along y on the same grid: the colour follows the row, bottom to top.
        let h = grid(10, 6, |_, iy| iy as f64);
        let mut h2 = h.clone();
        h2.width = 600;
        h2.height = 400;
        let (c2, plot2) = h2.render_layout(&Painter::Cpu).unwrap();
        let plot2 = plot2.unwrap();
        for iy in 0..6 {
            let k = Colormap::index(iy as f64 / 5.0).unwrap();
            let py = plot2.y as f64 + plot2.h as f64 - (iy as f64 + 0.5) * plot2.h as f64 / 6.0;
            let px = plot2.x + plot2.w / 3;
            assert_eq!(c2.pixel(px as u32, py as u32), rgba(table[k]), "row {iy}");
        }
    }

    #[test]
    fn a_circle_s_contour_is_drawn_where_the_circle_is() {
        // v = distance from (14, 25) on a 41 x 41 grid (off-centre, so that a flipped or
        // transposed line lands elsewhere): the contour at r = 10 cells is a ring of
        // dark pixels at 10 cells from that point, and nowhere else.
        let n = 41;
        let (gx, gy, radius) = (14.0, 25.0, 10.0);
        let mut h = grid(n, n, |ix, iy| {
            ((ix as f64 - gx).powi(2) + (iy as f64 - gy).powi(2)).sqrt()
        });
        h.width = 520;
        h.height = 520;
        h.contours = vec![ContourLevel {
            value: radius,
            label: String::new(),
            ticks: None,
        }];
        let (c, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let (cw, ch) = (plot.w as f64 / n as f64, plot.h as f64 / n as f64);
        let (cx, cy) = (
            plot.x as f64 + (gx + 0.5) * cw,
            plot.y as f64 + plot.h as f64 - (gy + 0.5) * ch,
        );
        let mut angles = [false; 36];
        let mut on_line = 0;
        let mut worst = 0.0f64;
        for y in plot.y..plot.y + plot.h {
            for x in plot.x..plot.x + plot.w {
                if is_line(c.pixel(x as u32, y as u32)) {
                    let (dx, dy) = ((x as f64 + 0.5 - cx) / cw, (y as f64 + 0.5 - cy) / ch);
                    let r = (dx * dx + dy * dy).sqrt();
                    worst = worst.max((r - radius).abs());
                    assert!(
                        (r - radius).abs() < 0.3,
                        "line pixel ({x}, {y}) at {r:.2} cells from the centre"
                    );
                    let a = (dy.atan2(dx).to_degrees() + 180.0) as usize / 10;
                    angles[a.min(35)] = true;
                    on_line += 1;
                }
            }
        }
        // The bounds were chosen, not fitted; the run's own numbers are printed (and
        // recorded in docs/testing.md) so that the margin they leave is stated.
        println!("{on_line} line pixels, the farthest {worst:.3} cells from the circle");
        assert!(on_line > 150, "only {on_line} line pixels");
        assert!(
            angles.iter().all(|&a| a),
            "the ring is not closed: {angles:?}"
        );
    }

    /// The distance [px] from `p` to a piece of a contour line (1/256 px ends).
    fn distance_to(p: (f64, f64), s: &super::super::lines::Segment) -> f64 {
        let k = super::super::lines::SUBPIXEL as f64;
        let (ax, ay, bx, by) = (
            s.ax as f64 / k,
            s.ay as f64 / k,
            s.bx as f64 / k,
            s.by as f64 / k,
        );
        let (dx, dy) = (bx - ax, by - ay);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            (((p.0 - ax) * dx + (p.1 - ay) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p.0 - ax - t * dx).hypot(p.1 - ay - t * dy)
    }

    /// A labelled level's line (a ramp along x: a vertical line) carries its label once,
    /// turned along the line to read top to bottom (+90 degrees on the y-down canvas:
    /// matplotlib's 270 degrees for an inline label on a vertical line), centred on it,
    /// and the data layer's line is broken under it: no piece within the label's half
    /// width plus the spacing of its centre (less the stroke's half width and a pixel
    /// of rounding), pieces on both sides. An unlabelled level's line stays whole.
    #[test]
    fn a_labelled_contour_is_broken_under_its_label_turned_along_it() {
        let mut h = grid(20, 12, |ix, _| ix as f64);
        h.width = 600;
        h.height = 400;
        h.contours = vec![ContourLevel {
            value: 9.5,
            label: "9.5".into(),
            ticks: None,
        }];
        let (_, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let panel = h.panel_list()[0].clone();
        let (lines, labels) = h.contours_of(&panel, plot);
        assert_eq!(labels.len(), 1, "{labels:?}");
        let l = labels[0];
        assert_eq!(l.text, "9.5");
        assert!(
            (l.angle - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
            "{}",
            l.angle
        );
        // The level 9.5 lies halfway between the centres of columns 9 and 10: at 10 of
        // the 20 cell widths.
        let line_x = plot.x as f64 + 10.0 * plot.w as f64 / 20.0;
        assert!(
            (l.at.0 - line_x).abs() < 0.5,
            "label at x {} , line at {line_x}",
            l.at.0
        );
        let inside = (l.at.0 - plot.x as f64, l.at.1 - plot.y as f64);
        let tw = Canvas::text_width("9.5", 1) as f64;
        let clear = tw / 2.0 + super::super::clabel::SPACING - CONTOUR_WIDTH / 2.0 - 1.0;
        let nearest = lines
            .segments
            .iter()
            .map(|s| distance_to(inside, s))
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest >= clear,
            "a piece {nearest:.2} px from the label (clear {clear:.2})"
        );
        let k = super::super::lines::SUBPIXEL as f64;
        let above = lines
            .segments
            .iter()
            .any(|s| (s.ay.min(s.by) as f64 / k) < inside.1 - clear);
        let below = lines
            .segments
            .iter()
            .any(|s| (s.ay.max(s.by) as f64 / k) > inside.1 + clear);
        assert!(above && below, "the line goes on both sides of its label");
        // Unlabelled: the same line, whole (no label, a piece through that point).
        h.contours[0].label.clear();
        let (whole, none) = h.contours_of(&panel, plot);
        assert!(none.is_empty());
        let nearest = whole
            .segments
            .iter()
            .map(|s| distance_to(inside, s))
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 0.5, "{nearest}");
    }

    /// The ticks among a panel's contour pieces (each [`TICK_LENGTH`] long; the lines
    /// of the tests' fields are cells long), as (base, tip) in the plot box's pixels.
    fn ticks_among(lines: &Lines) -> Vec<((f64, f64), (f64, f64))> {
        let k = super::super::lines::SUBPIXEL as f64;
        lines
            .segments
            .iter()
            .map(|s| {
                (
                    (s.ax as f64 / k, s.ay as f64 / k),
                    (s.bx as f64 / k, s.by as f64 / k),
                )
            })
            .filter(|(a, b)| ((b.0 - a.0).hypot(b.1 - a.1) - TICK_LENGTH).abs() < 0.02)
            .collect()
    }

    /// A stability boundary's ticks (matplotlib's `TickedStroke`) stand on its line,
    /// one every [`TICK_SPACING`] px along it from half a spacing after its start, and
    /// point [`TICK_LENGTH`] px square to it into the side asked for: a 0/1 field
    /// that changes between columns 11 and 12 (unstable from 12) is ticked to the
    /// right, mirrored to the left, with `Side::Below` the other way; one that
    /// changes between rows 5 and 6 is ticked up; a staircase's runs keep one spacing
    /// between them, and each of its ticks ends in an unstable cell. Without ticks
    /// asked for, there are none.
    #[test]
    fn a_ticked_boundary_s_ticks_point_to_its_unstable_side() {
        let (nx, ny) = (20usize, 12usize);
        let mut h = grid(nx, ny, |_, _| 0.0);
        h.width = 600;
        h.height = 400;
        let (_, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let (cw, ch) = (plot.w as f64 / nx as f64, plot.h as f64 / ny as f64);
        let field = |f: &dyn Fn(usize, usize) -> bool| -> Vec<f64> {
            (0..ny)
                .flat_map(|iy| (0..nx).map(move |ix| (ix, iy)))
                .map(|(ix, iy)| if f(ix, iy) { 1.0 } else { 0.0 })
                .collect()
        };
        let ticks = |h: &mut Heatmap, side: Option<Side>, f: &dyn Fn(usize, usize) -> bool| {
            h.boundary = Some(BoundaryLine {
                level: 0.5,
                legend: "stability boundary".into(),
                ticks: side,
            });
            let mut panel = h.panel_list()[0].clone();
            panel.boundary = field(f);
            ticks_among(&h.contours_of(&panel, plot).0)
        };
        let near = |a: f64, b: f64| (a - b).abs() < 0.01;
        // Bases one spacing apart along a straight line of length `len`, the first
        // half a spacing from its start.
        let spaced = |mut along: Vec<f64>, len: f64| {
            along.sort_by(f64::total_cmp);
            let n = ((len - TICK_SPACING / 2.0) / TICK_SPACING).floor() as usize + 1;
            assert_eq!(along.len(), n, "{along:?} over {len} px");
            // (The line runs either way.)
            let ends = (along[0], len - along[along.len() - 1]);
            let half = TICK_SPACING / 2.0;
            assert!(near(ends.0, half) || near(ends.1, half), "ends {ends:?}");
            for w in along.windows(2) {
                assert!(near(w[1] - w[0], TICK_SPACING), "{w:?}");
            }
        };
        let xb = 12.0 * cw;
        for (unstable_right, side, dx) in [
            (true, Side::Above, TICK_LENGTH),
            (false, Side::Above, -TICK_LENGTH),
            (true, Side::Below, -TICK_LENGTH),
        ] {
            let t = ticks(&mut h, Some(side), &|ix, _| (ix >= 12) == unstable_right);
            for &(b, tip) in &t {
                assert!(
                    near(b.0, xb) && near(tip.0, xb + dx) && near(tip.1, b.1),
                    "{b:?} {tip:?}"
                );
            }
            spaced(t.iter().map(|t| t.0 .1).collect(), plot.h as f64);
        }
        let yb = plot.h as f64 - 6.0 * ch;
        let t = ticks(&mut h, Some(Side::Above), &|_, iy| iy >= 6);
        for &(b, tip) in &t {
            assert!(
                near(b.1, yb) && near(tip.1, yb - TICK_LENGTH) && near(tip.0, b.0),
                "{b:?} {tip:?}"
            );
        }
        spaced(t.iter().map(|t| t.0 .0).collect(), plot.w as f64);
        // A staircase: unstable where ix + iy >= 16, 12 steps a cell wide and high.
        let stair = |ix: usize, iy: usize| ix + iy >= 16;
        let t = ticks(&mut h, Some(Side::Above), &stair);
        // Its length: every vertical and horizontal edge between cells on either side.
        let v = (0..ny)
            .flat_map(|iy| (0..nx - 1).map(move |ix| (ix, iy)))
            .filter(|&(ix, iy)| stair(ix, iy) != stair(ix + 1, iy))
            .count() as f64;
        let hz = (0..ny - 1)
            .flat_map(|iy| (0..nx).map(move |ix| (ix, iy)))
            .filter(|&(ix, iy)| stair(ix, iy) != stair(ix, iy + 1))
            .count() as f64;
        let len = v * ch + hz * cw;
        let n = ((len - TICK_SPACING / 2.0) / TICK_SPACING).floor() as usize + 1;
        assert_eq!(t.len(), n, "{} ticks over {len} px of staircase", t.len());
        for &(_, tip) in &t {
            let (ix, iy) = (
                (tip.0 / cw) as usize,
                ((plot.h as f64 - tip.1) / ch) as usize,
            );
            assert!(
                stair(ix, iy),
                "a tick ends in stable cell ({ix}, {iy}) at {tip:?}"
            );
        }
        assert!(ticks(&mut h, None, &stair).is_empty());
    }

    /// A level's ticks point to its side asked for, `Side::Below` to the lower values
    /// (a damping ratio's unstable side), and a labelled level drops those under its
    /// label with the line: a ramp along x, level 9.5, ticked towards lower x.
    #[test]
    fn a_ticked_level_s_ticks_point_to_its_side_and_leave_its_label_clear() {
        let (mut h, plot, panel) = ramp_in_its_box();
        let xl = 10.0 * plot.w as f64 / 20.0;
        let near = |a: f64, b: f64| (a - b).abs() < 0.01;
        for side in [Side::Below, Side::Above] {
            h.contours = vec![ContourLevel {
                value: 9.5,
                label: String::new(),
                ticks: Some(side),
            }];
            let dx = if side == Side::Below {
                -TICK_LENGTH
            } else {
                TICK_LENGTH
            };
            let t = ticks_among(&h.contours_of(&panel, plot).0);
            assert!(t.len() > 10, "{t:?}");
            for &(b, tip) in &t {
                assert!(
                    near(b.0, xl) && near(tip.0, xl + dx),
                    "{side:?}: {b:?} {tip:?}"
                );
            }
            h.contours[0].label = "9.5".into();
            let (lines, labels) = h.contours_of(&panel, plot);
            let labelled = ticks_among(&lines);
            assert_eq!(labels.len(), 1);
            let at = (
                labels[0].at.0 - plot.x as f64,
                labels[0].at.1 - plot.y as f64,
            );
            let half = Canvas::text_width("9.5", 1) as f64 / 2.0;
            assert!(labelled.len() < t.len());
            for &(b, _) in &labelled {
                assert!(
                    (b.1 - at.1).abs() > half,
                    "a tick at {b:?} under the label at {at:?}"
                );
            }
            // The others are where they were.
            assert!(labelled.iter().all(|x| t.contains(x)));
        }
        h.contours[0].ticks = None;
        assert!(ticks_among(&h.contours_of(&panel, plot).0).is_empty());
        // A closed loop (a circle of radius 4 cells, the higher values inside) is
        // ticked all round, its closing piece too, inward for `Side::Above`.
        let mut c = grid(20, 12, |ix, iy| {
            -((ix as f64 - 9.5).powi(2) + (iy as f64 - 5.5).powi(2)).sqrt()
        });
        c.width = 600;
        c.height = 400;
        let (_, plot) = c.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let panel = c.panel_list()[0].clone();
        c.contours = vec![ContourLevel {
            value: -4.0,
            label: String::new(),
            ticks: Some(Side::Above),
        }];
        let loops = contour_lines(&panel.values, 20, 12, -4.0);
        assert!(loops.len() == 1 && loops[0].closed);
        let pts: Vec<(f64, f64)> = loops[0]
            .points
            .iter()
            .map(|&(gx, gy)| c.grid_to_pixel(plot, gx, gy))
            .collect();
        let len: f64 = (0..pts.len())
            .map(|i| {
                let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                (b.0 - a.0).hypot(b.1 - a.1)
            })
            .sum();
        let t = ticks_among(&c.contours_of(&panel, plot).0);
        let n = ((len - TICK_SPACING / 2.0) / TICK_SPACING).floor() as usize + 1;
        assert_eq!(t.len(), n, "{} ticks round {len} px", t.len());
        let centre = c.grid_to_pixel(plot, 9.5, 5.5);
        let centre = (centre.0 - plot.x as f64, centre.1 - plot.y as f64);
        let r = |p: (f64, f64)| (p.0 - centre.0).hypot(p.1 - centre.1);
        assert!(t.iter().all(|&(b, tip)| r(tip) < r(b) - 0.8 * TICK_LENGTH));
    }

    /// The legend's swatch of a ticked boundary shows its ticks on the line's left as
    /// drawn left to right, up, for `Side::Above`, and down for `Side::Below`: the
    /// pixels that ticks add outside the plot box lie on one side of the swatch's line.
    #[test]
    fn a_ticked_boundary_s_legend_swatch_shows_its_ticks() {
        let mut h = grid(20, 12, |_, _| 0.0);
        h.width = 600;
        h.height = 400;
        let mut field = vec![0.0; 240];
        for (i, v) in field.iter_mut().enumerate() {
            *v = if i % 20 >= 12 { 1.0 } else { 0.0 };
        }
        let draw = |h: &mut Heatmap, ticks: Option<Side>| {
            h.boundary = Some(BoundaryLine {
                level: 0.5,
                legend: "stability boundary".into(),
                ticks,
            });
            h.panels = h.panel_list().into_owned();
            h.panels[0].boundary = field.clone();
            h.render_layout(&Painter::Cpu).unwrap()
        };
        let (plain, plot) = draw(&mut h, None);
        let plot = plot.unwrap().inflate(2);
        // The swatch's line: the plain picture's full dark rows outside the plot box.
        let outside = |x: u32, y: u32| {
            let (x, y) = (x as i32, y as i32);
            !(x >= plot.x && x < plot.x + plot.w && y >= plot.y && y < plot.y + plot.h)
        };
        let dark = |c: &Canvas, x: u32, y: u32| c.pixel(x, y)[..3] == CONTOUR[..3];
        let mut line_rows: Vec<u32> = (0..h.height)
            .filter(|&y| {
                (0..h.width)
                    .filter(|&x| outside(x, y) && dark(&plain, x, y))
                    .count()
                    >= (SWATCH_W - 2) as usize
            })
            .collect();
        line_rows.dedup();
        assert_eq!(line_rows.len(), 1, "{line_rows:?}");
        let row = line_rows[0];
        for (side, up) in [(Side::Above, true), (Side::Below, false)] {
            let (ticked, _) = draw(&mut h, Some(side));
            let added: Vec<(u32, u32)> = (0..h.height)
                .flat_map(|y| (0..h.width).map(move |x| (x, y)))
                .filter(|&(x, y)| outside(x, y) && ticked.pixel(x, y) != plain.pixel(x, y))
                .collect();
            assert!(added.len() >= 2 * (TICK_LENGTH as usize - 1), "{added:?}");
            assert!(
                added.iter().all(|&(_, y)| (y < row) == up && y != row),
                "{side:?}: {added:?} about row {row}"
            );
        }
    }

    /// A boundary line runs where its own field crosses its level, not the values':
    /// a 0/1 field that changes between columns 11 and 12 gives one vertical line at
    /// grid x 11.5 over values that cross their own levels everywhere; unlabelled, it
    /// keeps other levels' labels off it, and the legend names it only when some panel
    /// has cells on both sides (a field of one side, or of holes, draws nothing).
    #[test]
    fn a_boundary_line_runs_where_its_field_crosses_its_level() {
        // Values: a checkerboard of +-1 (noise about 0); the field: 1 from column 12.
        let mut h = grid(20, 12, |ix, iy| if (ix + iy) % 2 == 0 { 1.0 } else { -1.0 });
        h.width = 600;
        h.height = 400;
        let (_, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let mut panel = h.panel_list()[0].clone();
        let field = |f: &dyn Fn(usize, usize) -> f64| -> Vec<f64> {
            (0..12)
                .flat_map(|iy| (0..20).map(move |ix| (ix, iy)))
                .map(|(ix, iy)| f(ix, iy))
                .collect()
        };
        panel.boundary = field(&|ix, _| if ix >= 12 { 1.0 } else { 0.0 });
        // Without a boundary line asked for, the field draws nothing.
        let (none, _) = h.contours_of(&panel, plot);
        assert!(none.segments.is_empty());
        h.boundary = Some(BoundaryLine {
            level: 0.5,
            legend: "stability boundary".into(),
            ticks: None,
        });
        let (lines, labels) = h.contours_of(&panel, plot);
        assert!(labels.is_empty(), "{labels:?}");
        assert!(!lines.segments.is_empty());
        let k = super::super::lines::SUBPIXEL as f64;
        let x = (11.5 + 0.5) * plot.w as f64 / 20.0;
        for s in &lines.segments {
            for sx in [s.ax as f64 / k, s.bx as f64 / k] {
                assert!(
                    (sx - x).abs() < 0.5,
                    "a piece at x = {sx}, the boundary at {x}"
                );
            }
        }
        // It spans the plot along the cells' edge, from frame to frame (not from the
        // first row's centre to the last's, as an interpolated contour does).
        let ys: Vec<f64> = lines
            .segments
            .iter()
            .flat_map(|s| [s.ay as f64 / k, s.by as f64 / k])
            .collect();
        let span = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - ys.iter().copied().fold(f64::INFINITY, f64::min);
        assert!((span - plot.h as f64).abs() < 1.0, "{span}");
        // A labelled level keeps off it: level 0.5 of a ramp along x on the boundary.
        let mut ramp = grid(20, 12, |ix, _| ix as f64 - 11.0);
        ramp.width = 600;
        ramp.height = 400;
        ramp.boundary = h.boundary.clone();
        let mut on_it = ramp.panel_list()[0].clone();
        on_it.boundary = panel.boundary.clone();
        ramp.contours = labelled(&[0.5]);
        let (_, labels) = ramp.contours_of(&on_it, plot);
        assert!(
            labels.is_empty(),
            "a label on the boundary line: {labels:?}"
        );
        ramp.boundary = None;
        let (_, labels) = ramp.contours_of(&on_it, plot);
        assert_eq!(labels.len(), 1, "the level alone is labelled");
        // The legend: exactly when a line is drawn. Cells on both sides; a share of
        // one half counts as above (the contour's tie rule); sides parted by a hole, or
        // categories, draw none.
        assert!(h.contents_of(std::slice::from_ref(&panel)).boundary);
        let half = HeatPanel {
            boundary: field(&|ix, _| if ix >= 12 { 0.5 } else { 0.0 }),
            ..panel.clone()
        };
        assert!(h.contents_of(std::slice::from_ref(&half)).boundary);
        assert!(!h.contours_of(&half, plot).0.segments.is_empty());
        let mut categories = h.clone();
        categories.x = HeatAxis::categorical("x", (0..20).map(|i| format!("c{i}")).collect());
        assert!(
            !categories
                .contents_of(std::slice::from_ref(&panel))
                .boundary
        );
        assert!(categories.contours_of(&panel, plot).0.segments.is_empty());
        // Column 12 unstable, with empty cells on the odd rows of columns 11 and 12:
        // every marching square is holed, but the edges between finite cells on either
        // side are known, and drawn: both sides of column 12 on the even rows, none
        // beside an empty cell.
        let parted = field(&|ix, iy| match (ix, iy % 2) {
            (11 | 12, 1) => f64::NAN,
            (12, _) => 1.0,
            _ => 0.0,
        });
        let p = HeatPanel {
            boundary: parted.clone(),
            ..panel.clone()
        };
        assert!(h.contents_of(std::slice::from_ref(&p)).boundary);
        let edges = super::super::contour::cell_edges(&parted, 20, 12, 0.5);
        assert_eq!(edges.len(), 2 * 6, "{edges:?}");
        for e in &edges {
            let [(ax, ay), (bx, by)] = [e.points[0], e.points[1]];
            let row = (ay + by) / 2.0;
            assert!(ax == bx && [11.5, 12.5].contains(&ax), "{e:?}");
            assert!((ay - by).abs() == 1.0 && row % 2.0 == 0.0, "{e:?}");
        }
        for one_side in [field(&|_, _| 0.0), field(&|_, _| f64::NAN), Vec::new()] {
            let p = HeatPanel {
                boundary: one_side,
                ..panel.clone()
            };
            assert!(!h.contents_of(std::slice::from_ref(&p)).boundary);
            let (l, _) = h.contours_of(&p, plot);
            assert!(l.segments.is_empty());
        }
    }

    /// Regression (the self-centring map over the wheelset kinds marked its levels
    /// 0.5 and 1 mm on the colour bar and drew no line, a categorical axis having
    /// none): where no lines are drawn the colour bar marks no levels; the picture is
    /// the one without levels. With numeric axes the marks are there.
    #[test]
    fn a_map_without_lines_marks_no_levels_on_its_colour_bar() {
        let mut h = grid(3, 4, |ix, iy| (ix + iy) as f64);
        h.x = HeatAxis::categorical("kind", vec!["a".into(), "b".into(), "c".into()]);
        let bare = h.render();
        h.contours = labelled(&[1.5, 3.5]);
        assert_eq!(h.render().rgba, bare.rgba);
        let mut numeric = grid(3, 4, |ix, iy| (ix + iy) as f64);
        let plain = numeric.render();
        numeric.contours = labelled(&[1.5, 3.5]);
        assert_ne!(numeric.render().rgba, plain.rgba);
        assert_eq!(numeric.contents().levels, [true, true]);
        // Regression (the ramp DCW's V_A map marked 50, 100 and 150 km/h on its colour
        // bar and drew no line): a level the cells do not cross (here one inside the
        // colour range, which ±inf cells or a set range can widen) has no line and no
        // mark; nor has one whose only crossing is into a hatched cell (a hole).
        numeric.range = Some((0.0, 10.0));
        let widened = numeric.render();
        let mut uncrossed = numeric.clone();
        uncrossed.contours = labelled(&[1.5, 3.5, 7.5]);
        assert_eq!(uncrossed.contents().levels, [true, true, false]);
        assert_eq!(uncrossed.render().rgba, widened.rgba);
        let mut holed = grid(2, 2, |ix, iy| if (ix, iy) == (1, 1) { 9.0 } else { 0.0 });
        holed.contours = labelled(&[5.0]);
        assert_eq!(holed.contents().levels, [true]);
        holed.flags = vec![0, 0, 0, FLAG_DIVERGED];
        assert_eq!(holed.contents().levels, [false]);
    }

    /// Cells of value ±inf take the over and under colours, not the colormap's ends
    /// (with a colour range of no width too), and the legend names them where it has
    /// their labels, and only where some cell is one; the colour bar then shows each
    /// colour in a triangle past its end, the bar itself shortened to make room.
    /// Regression: a speed found just below the top of the search took the top colour
    /// as the cells stable to the top did.
    #[test]
    fn cells_past_the_colour_bar_take_the_over_and_under_colours_and_are_named() {
        assert_eq!(normalize(f64::INFINITY, 2.0, 2.0), f64::INFINITY);
        assert_eq!(normalize(f64::NEG_INFINITY, 2.0, 2.0), f64::NEG_INFINITY);
        assert_eq!(normalize(3.0, 2.0, 2.0), 0.5);
        let mut h = grid(4, 3, |ix, _| if ix == 0 { f64::INFINITY } else { 5.0 });
        let cells = h.cells_rgba();
        assert_eq!(&cells[..4], &OVER_COLOR, "cell (0, 2)");
        assert_eq!(&cells[4..8], &rgba(Colormap::Viridis.table()[128]));
        let bare = h.render();
        h.above_label = "stable to 540 km/h (above the range)".into();
        h.below_label = "unstable at 18 km/h (below the range)".into();
        let named = h.render();
        assert_ne!(named.rgba, bare.rgba, "a legend entry for the over colour");
        // No -inf cell: the below entry is not drawn (the picture is the one with the
        // above entry alone).
        let mut above_only = h.clone();
        above_only.below_label.clear();
        assert_eq!(above_only.render().rgba, named.rgba);
        // No infinite cell at all: no entry, whatever the labels.
        let mut finite = grid(4, 3, |ix, _| ix as f64);
        let plain = finite.render();
        finite.above_label = h.above_label.clone();
        assert_eq!(finite.render().rgba, plain.rgba);

        // Both ends over the diverging map, whose over and under colours are not white.
        let mut both = grid(4, 3, |ix, _| match ix {
            0 => f64::INFINITY,
            3 => f64::NEG_INFINITY,
            _ => ix as f64,
        });
        both.colormap = Colormap::Diverging;
        both.width = 500;
        both.height = 400;
        let (over, under) = beyond_colors(Colormap::Diverging);
        let cells = both.cells_rgba();
        assert_eq!((&cells[..4], &cells[12..16]), (&over[..], &under[..]));
        let bar_pixels = |h: &Heatmap| {
            let (canvas, plot) = h.render_layout(&Painter::Cpu).unwrap();
            let plot = plot.unwrap();
            let x0 = plot.x + plot.w + 1 + BAR_GAP;
            let count = |y0: i32, y1: i32, c: [u8; 4]| {
                let mut n = 0;
                for y in y0..y1 {
                    for x in x0..x0 + BAR_WIDTH {
                        n += usize::from(canvas.pixel(x as u32, y as u32) == c);
                    }
                }
                n
            };
            let ext = ((plot.h as f64 * EXTEND_FRAC).round() as i32).max(6);
            let mid = |y: i32| canvas.pixel((x0 + BAR_WIDTH / 2) as u32, y as u32);
            let (top, bottom) = (plot.y, plot.y + plot.h);
            (
                count(top, top + ext, over),
                count(bottom - ext, bottom, under),
                [
                    mid(top),
                    mid(top + ext),
                    mid(bottom - ext - 1),
                    mid(bottom - 1),
                ],
                ext,
            )
        };
        let t = Colormap::Diverging.table();
        // Unnamed: no triangles, the bar the box's height.
        let (o, u, ends, _) = bar_pixels(&both);
        assert_eq!((o, u), (0, 0));
        assert_eq!((ends[0], ends[3]), (rgba(t[255]), rgba(t[0])));
        // Named: a triangle of each colour, the bar between them.
        both.above_label = h.above_label.clone();
        both.below_label = h.below_label.clone();
        let (o, u, ends, ext) = bar_pixels(&both);
        assert!(
            o >= 3 * ext as usize && u >= 3 * ext as usize,
            "{o} {u} (ext {ext})"
        );
        assert_eq!((ends[1], ends[2]), (rgba(t[255]), rgba(t[0])));
        assert!(ends[0] != rgba(t[255]) && ends[3] != rgba(t[0]));
        // The bar's ticks are chosen for its own length, not the box's: at a height
        // where the two choices differ, the bar has the tick marks `colorbar_ticks`
        // gives for its length.
        both.range = Some((0.0, 7.3));
        let (lo, hi) = (0.0, 7.3);
        let mut checked = None;
        for height in (150..600).step_by(5) {
            both.height = height;
            let (canvas, plot) = both.render_layout(&Painter::Cpu).unwrap();
            let plot = plot.unwrap();
            let ext = ((plot.h as f64 * EXTEND_FRAC).round() as i32).max(6);
            let (bar_y, bar_h) = (plot.y + ext, plot.h - 2 * ext);
            let own = linear_ticks(lo, hi, bar_h);
            if own == linear_ticks(lo, hi, plot.h) {
                continue;
            }
            // A column through the tick marks, right of the bar's frame: a mark on the
            // row of each of the bar's own ticks, and none elsewhere.
            let x = plot.x + plot.w + 1 + BAR_GAP + BAR_WIDTH + 2;
            let marks: Vec<i32> = (plot.y..plot.y + plot.h)
                .filter(|&y| canvas.pixel(x as u32, y as u32) == FRAME)
                .collect();
            let want: Vec<i32> = own
                .iter()
                .map(|t| pixel_at(1.0 - t.frac, bar_y, bar_h))
                .rev()
                .collect();
            assert_eq!(marks, want, "height {height}");
            checked = Some(height);
            break;
        }
        assert!(checked.is_some(), "no height where the two choices differ");
    }

    /// The over and under colours stand apart from every other colour of their map:
    /// at least 60 RGB steps from each of its entries, its no-value grey, its hatch's
    /// stripes, and each other.
    #[test]
    fn beyond_colours_are_far_from_every_other_colour_of_their_map() {
        let dist = |a: [u8; 4], b: [u8; 4]| {
            (0..3)
                .map(|c| (a[c] as f64 - b[c] as f64).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        for cm in Colormap::ALL {
            let (over, under) = beyond_colors(cm);
            let (dark, light) = hatch_colors(cm);
            let others =
                cm.table()
                    .iter()
                    .map(|&c| rgba(c))
                    .chain([no_value_color(cm), dark, light]);
            for (name, c) in [("over", over), ("under", under)] {
                let nearest = others
                    .clone()
                    .map(|o| dist(c, o))
                    .fold(f64::INFINITY, f64::min);
                println!(
                    "{}: {name} {c:?} nearest other colour at {nearest:.1}",
                    cm.name()
                );
                assert!(
                    nearest >= 60.0,
                    "{}: {name} {c:?} at {nearest:.1}",
                    cm.name()
                );
            }
            assert!(dist(over, under) >= 60.0, "{}", cm.name());
        }
    }

    /// A contour label over the dark end of viridis reads: its box holds the text's
    /// dark pixels and its halo's light ones (regression: the curving map's `1000`
    /// label, black on viridis's purple, was all but invisible). Pixels near white
    /// cannot come from the cells there (viridis's entries below 0.3 have no channel
    /// above 150) nor from the line, which breaks under the label.
    #[test]
    fn a_contour_label_on_dark_cells_has_a_light_halo() {
        let mut h = grid(20, 12, |_, iy| iy as f64);
        h.width = 600;
        h.height = 400;
        h.contours = labelled(&[2.5]);
        let (canvas, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let panel = h.panel_list()[0].clone();
        let (_, labels) = h.contours_of(&panel, plot);
        assert_eq!(labels.len(), 1, "{labels:?}");
        let l = &labels[0];
        assert!(
            l.angle.abs() < 1e-9,
            "a horizontal line's label: {}",
            l.angle
        );
        let hw = Canvas::text_width(l.text, 1) as f64 / 2.0 + 1.0;
        let hh = GLYPH_SIZE as f64 / 2.0;
        let (mut light, mut dark) = (0, 0);
        for y in (l.at.1 - hh) as i32..=(l.at.1 + hh) as i32 {
            for x in (l.at.0 - hw) as i32..=(l.at.0 + hw) as i32 {
                let i = (y as usize * canvas.width as usize + x as usize) * 4;
                let p = &canvas.rgba[i..i + 3];
                light += usize::from(p.iter().all(|&c| c >= 200));
                dark += usize::from(p.iter().all(|&c| c < 60));
            }
        }
        eprintln!("label `{}`: {light} light, {dark} dark pixels", l.text);
        assert!(
            light >= 20 && dark >= 10,
            "{light} light, {dark} dark pixels"
        );
    }

    /// Regression (the quickstart's peak |y| map, whose five levels crowd round two
    /// cells: each level's digits were struck through by the next levels' lines): a
    /// label goes only where its box meets no other line. Two levels a tenth of a cell
    /// apart (2 px) leave both lines unlabelled, and drawn; a cell apart (about 20 px),
    /// both are labelled, and no piece of any line passes through either label's box.
    #[test]
    fn crowded_levels_leave_their_labels_off_rather_than_strike_them_through() {
        let (mut h, plot, panel) = ramp_in_its_box();
        h.contours = labelled(&[9.5, 9.6]);
        let (lines, labels) = h.contours_of(&panel, plot);
        assert!(labels.is_empty(), "{labels:?}");
        let k = super::super::lines::SUBPIXEL as f64;
        let xs: Vec<f64> = lines.segments.iter().map(|s| s.ax as f64 / k).collect();
        let cell = plot.w as f64 / 20.0;
        for v in [9.5, 9.6] {
            let x = (v + 0.5) * cell;
            assert!(xs.iter().any(|&sx| (sx - x).abs() < 0.5), "line {v} drawn");
        }
        for (a, b) in [(9.5, 10.5), (5.5, 14.5)] {
            h.contours = labelled(&[a, b]);
            let (lines, labels) = h.contours_of(&panel, plot);
            assert_eq!(labels.len(), 2, "levels {a} and {b}: {labels:?}");
            for l in &labels {
                let tw = Canvas::text_width(l.text, 1) as f64;
                let (hw, hh) = (tw / 2.0, GLYPH_SIZE as f64 / 2.0);
                let at = (l.at.0 - plot.x as f64, l.at.1 - plot.y as f64);
                let (sn, cs) = l.angle.sin_cos();
                for s in &lines.segments {
                    let (ax, ay) = (s.ax as f64 / k, s.ay as f64 / k);
                    let (bx, by) = (s.bx as f64 / k, s.by as f64 / k);
                    for i in 0..=200 {
                        let f = i as f64 / 200.0;
                        let (dx, dy) = (ax + f * (bx - ax) - at.0, ay + f * (by - ay) - at.1);
                        let (u, v) = (cs * dx + sn * dy, -sn * dx + cs * dy);
                        assert!(
                            u.abs() > hw || v.abs() > hh,
                            "levels {a}, {b}: a piece through label {:?}",
                            l.text
                        );
                    }
                }
            }
        }
    }

    /// A label moves to where its line is clear: level 10 runs straight down the
    /// middle column boundary, and level 11 runs a cell to its right except in the
    /// middle rows, where the field is ten times steeper and the line comes within a
    /// tenth of a cell (2.5 px). The straightest block nearest the middle of level 10's
    /// line lies there; its label goes elsewhere on the line, and no piece of either
    /// line meets either label's box.
    #[test]
    fn a_label_moves_off_where_another_level_crowds_its_line() {
        let steep = |iy: usize| if (4..8).contains(&iy) { 10.0 } else { 1.0 };
        let mut h = grid(20, 12, |ix, iy| (ix as f64 - 9.5) * steep(iy) + 10.0);
        h.width = 600;
        h.height = 400;
        h.contours = labelled(&[10.0, 11.0]);
        let (_, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let panel = h.panel_list()[0].clone();
        let (lines, labels) = h.contours_of(&panel, plot);
        let ten = labels
            .iter()
            .find(|l| l.text == "10")
            .expect("level 10 labelled");
        // Rows 4..8 span the middle third of the plot's height.
        let y = ten.at.1 - plot.y as f64;
        let row = plot.h as f64 / 12.0;
        assert!(
            y < 4.0 * row || y > 8.0 * row,
            "label 10 at {y:.1} px, in the crowded rows"
        );
        let k = super::super::lines::SUBPIXEL as f64;
        for l in &labels {
            let tw = Canvas::text_width(l.text, 1) as f64;
            let at = (l.at.0 - plot.x as f64, l.at.1 - plot.y as f64);
            for s in &lines.segments {
                let (a, b) = (
                    (s.ax as f64 / k, s.ay as f64 / k),
                    (s.bx as f64 / k, s.by as f64 / k),
                );
                assert!(
                    !super::super::clabel::meets_box(a, b, at, l.angle, tw, GLYPH_SIZE as f64),
                    "a piece {a:?}-{b:?} through label {}",
                    l.text
                );
            }
        }
    }

    /// The issue's large map: 4096 x 4096 cells (16.7 M variants) drawn into 1000 x 720
    /// pixels, a ramp along x with a contour through its middle. Every pixel column
    /// away from the line shows the colour of the cell the documented nearest-cell rule
    /// gives it (column `px` shows cell `px * nx / w`), and the line is where the level
    /// is.
    #[test]
    fn a_4096_by_4096_cell_map_has_its_colours_and_its_contour_where_they_belong() {
        let n = 4096;
        let mut h = grid(n, n, |ix, _| ix as f64);
        // As a map draws it: one panel, cells moved in (the single-panel form copies).
        h.panels = vec![HeatPanel {
            title: String::new(),
            values: std::mem::take(&mut h.values),
            flags: Vec::new(),
            boundary: Vec::new(),
        }];
        h.width = 1000;
        h.height = 720;
        h.contours = vec![ContourLevel {
            value: 2047.5,
            label: String::new(),
            ticks: None,
        }];
        let (c, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        let table = Colormap::Viridis.table();
        // The level lies between cell centres 2047 and 2048: at the middle of the plot.
        let line_x = plot.x as f64 + plot.w as f64 / 2.0;
        for row in [plot.y + 5, plot.y + plot.h / 2 + 3, plot.y + plot.h - 5] {
            let mut near = Vec::new();
            for px in 0..plot.w {
                let x = plot.x + px;
                let got = c.pixel(x as u32, row as u32);
                if (x as f64 + 0.5 - line_x).abs() < 3.0 {
                    near.push(got);
                    continue;
                }
                let ix = px as usize * n / plot.w as usize;
                let k = Colormap::index(ix as f64 / (n - 1) as f64).unwrap();
                assert_eq!(
                    got,
                    rgba(table[k]),
                    "pixel column {px} (cell {ix}), row {row}"
                );
            }
            assert!(
                near.iter().any(|&p| is_line(p)),
                "row {row}: no contour line at the middle, line_x {line_x}: {near:?}"
            );
        }
    }

    #[test]
    fn panels_share_one_colour_scale() {
        let mut h = grid(4, 3, |_, _| 0.0);
        h.width = 700;
        h.height = 300;
        h.panels = vec![
            HeatPanel {
                title: "wheelset.kind = solid".into(),
                values: vec![0.0; 12],
                flags: Vec::new(),
                boundary: Vec::new(),
            },
            HeatPanel {
                title: "wheelset.kind = irw".into(),
                values: vec![10.0; 12],
                flags: vec![FLAG_DIVERGED; 12],
                boundary: Vec::new(),
            },
        ];
        assert_eq!(h.value_range(), Some((0.0, 10.0)));
        let (c, first) = h.render_layout(&Painter::Cpu).unwrap();
        let first = first.unwrap();
        // The first panel is the scale's bottom colour; the second lies right of it,
        // hatched over its whole box.
        let table = Colormap::Viridis.table();
        assert_eq!(
            c.pixel((first.x + 5) as u32, (first.y + 5) as u32),
            rgba(table[0])
        );
        let second_x = first.x + first.w + PANEL_GAP + first.w / 2;
        let p = c.pixel(second_x as u32, (first.y + first.h / 2) as u32);
        assert!(p == DIVERGED_COLOR || p == DIVERGED_LIGHT, "{p:?}");
        // A diverging map is centred on zero, each sign over its own span.
        let mut d = grid(2, 1, |ix, _| [-1.0, 3.0][ix]);
        d.colormap = Colormap::Diverging;
        assert_eq!(d.value_range(), Some((-1.0, 3.0)));
        assert_eq!(d.scale(), Some(Scale::centred(-1.0, 3.0)));
    }

    /// A [`FLAG_MARKED`] cell takes a white dot in a dark outline at the centre of its
    /// pixels, over its colour or hatching, with a legend entry; nothing else changes.
    /// Cells under [`MARK_MIN_CELL`] px are not dotted, and the legend says so.
    #[test]
    fn a_marked_cell_takes_a_dot_at_its_centre_and_a_legend_entry() {
        let mut h = grid(4, 2, |ix, iy| (ix + 4 * iy) as f64);
        (h.width, h.height) = (640, 480);
        // A hatched cell in both pictures, so that both have a legend row.
        h.flags = vec![0; 8];
        h.flags[0] = FLAG_DIVERGED;
        h.marked_label = "sensitive".into();
        let (plain, _) = h.render_layout(&Painter::Cpu).unwrap();
        assert!(!h.contents().marked);
        // Cell (1, 1) marked, and the hatched cell (0, 0) too.
        h.flags[5] = FLAG_MARKED;
        h.flags[0] = FLAG_DIVERGED | FLAG_MARKED;
        assert!(h.contents().marked && h.is_diverged(0));
        let (c, plot) = h.render_layout(&Painter::Cpu).unwrap();
        let plot = plot.unwrap();
        assert!(h.dots_fit(plot));
        let (w, ht) = (plot.w as usize, plot.h as usize);
        let mid = |i: usize, n: usize, len: usize| {
            ((i * len).div_ceil(n) + ((i + 1) * len).div_ceil(n)) as f64 / 2.0
        };
        // Cell row 1 is the top one: pixel rows of cell row 0 counted from the top.
        let centre = |ix: usize, iy: usize| {
            (
                (plot.x as f64 + mid(ix, 4, w)) as u32,
                (plot.y as f64 + mid(1 - iy, 2, ht)) as u32,
            )
        };
        let (x, y) = centre(1, 1);
        assert_eq!(c.pixel(x, y), BACKGROUND, "white at its centre");
        assert_ne!(
            plain.pixel(x, y),
            BACKGROUND,
            "the cell's colour without it"
        );
        let ring = c.pixel(x + 3, y);
        assert!(ring[0] < 128 && ring[1] < 128 && ring[2] < 128, "{ring:?}");
        let (x0, y0) = centre(0, 0);
        assert_eq!(c.pixel(x0, y0), BACKGROUND, "over the hatching too");
        let (x2, y2) = centre(2, 1);
        assert_eq!(
            c.pixel(x2, y2),
            plain.pixel(x2, y2),
            "an unmarked cell unchanged"
        );
        // Inside the plot box only the two dots differ (each within r + 1 of its
        // centre).
        let mut outside = 0;
        for py in plot.y..plot.y + plot.h {
            for px in plot.x..plot.x + plot.w {
                let (px, py) = (px as u32, py as u32);
                let near = [(x, y), (x0, y0)].iter().any(|&(a, b)| {
                    (px as f64 - a as f64).hypot(py as f64 - b as f64) <= MARK_RADIUS + 2.0
                });
                if c.pixel(px, py) != plain.pixel(px, py) && !near {
                    outside += 1;
                }
            }
        }
        assert_eq!(outside, 0);
        // Too small for dots: none, and the legend says why.
        let mut small = grid(200, 2, |ix, _| ix as f64);
        (small.width, small.height) = (640, 480);
        small.flags = vec![FLAG_MARKED; 400];
        small.marked_label = "sensitive".into();
        let (s, plot) = small.render_layout(&Painter::Cpu).unwrap();
        assert!(!small.dots_fit(plot.unwrap()) && small.contents().marked);
        let plot = plot.unwrap();
        let white = (plot.y..plot.y + plot.h)
            .flat_map(|py| (plot.x..plot.x + plot.w).map(move |px| (px, py)))
            .filter(|&(px, py)| s.pixel(px as u32, py as u32) == BACKGROUND)
            .count();
        assert_eq!(white, 0, "no dot drawn");
        // Its legend entry is its words (longer words, more ink on the legend row).
        let legend = |canvas: &Canvas| legend_row_pixels(canvas, |p| p != BACKGROUND);
        small.marked_label = "s".into();
        let (short, _) = small.render_layout(&Painter::Cpu).unwrap();
        assert!(legend(&s) > legend(&short) && legend(&short) > 0);
    }

    /// A [`FLAG_MARKED`] scattered point with a value is drawn larger
    /// ([`MARKED_POINT_RADIUS`]: exactly the pixels that radius's edge distance puts
    /// within half a pixel touched) in its value's colour, with the caveat's white dot
    /// at its centre; the legend has its entry. One without a value, or without the
    /// map's words for the caveat, is an ordinary point.
    #[test]
    fn a_marked_scattered_point_is_larger_with_a_white_dot() {
        // Axes as a sampled map's: a virtual grid of 200 values over the range, whose
        // cells are too small for a grid map's dots.
        let fine: Vec<f64> = (0..200).map(|i| i as f64 / 199.0).collect();
        let mut sc = Heatmap::new(
            HeatAxis::new("x", fine.clone()),
            HeatAxis::new("y", fine),
            Vec::new(),
        );
        (sc.width, sc.height) = (300, 240);
        sc.range = Some((0.0, 1.0));
        sc.marked_label = "sensitive".into();
        let drawn = |h: &Heatmap| {
            let (c, plot) = h.render_layout(&Painter::Cpu).unwrap();
            (c, plot.unwrap())
        };
        let touched = |c: &Canvas, plot: Rect| -> Vec<(i32, i32)> {
            (plot.y + 2..plot.y + plot.h - 2)
                .flat_map(|y| (plot.x + 2..plot.x + plot.w - 2).map(move |x| (x, y)))
                .filter(|&(x, y)| c.pixel(x as u32, y as u32) != SCATTER_BG)
                .collect()
        };
        let within = |plot: Rect, r: f64| -> Vec<(i32, i32)> {
            let (cx, cy) = (
                plot.x as f64 + 0.5 * plot.w as f64,
                plot.y as f64 + 0.5 * plot.h as f64,
            );
            (plot.y + 2..plot.y + plot.h - 2)
                .flat_map(|y| (plot.x + 2..plot.x + plot.w - 2).map(move |x| (x, y)))
                .filter(|&(x, y)| {
                    Marker::Disc.edge_distance((x as f64 + 0.5 - cx, y as f64 + 0.5 - cy), r) < 0.5
                })
                .collect()
        };
        let mut one = sc.clone();
        one.points = vec![(0.5, 0.5, 0.5, FLAG_MARKED)];
        let (c, plot) = drawn(&one);
        assert_eq!(touched(&c, plot), within(plot, MARKED_POINT_RADIUS));
        let centre = (
            (plot.x as f64 + 0.5 * plot.w as f64) as u32,
            (plot.y as f64 + 0.5 * plot.h as f64) as u32,
        );
        assert_eq!(
            c.pixel(centre.0, centre.1),
            BACKGROUND,
            "white at its centre"
        );
        // Its value's colour between the dot's outline (to 3 px, [`draw_marker_sized`])
        // and its own (from 4 px), exactly.
        let value = one.value_color(0.5, one.scale().unwrap());
        let (cx, cy) = (
            plot.x as f64 + 0.5 * plot.w as f64,
            plot.y as f64 + 0.5 * plot.h as f64,
        );
        let ring: Vec<[u8; 4]> = touched(&c, plot)
            .into_iter()
            .filter(|&(x, y)| {
                (3.0..=4.0).contains(&(x as f64 + 0.5 - cx).hypot(y as f64 + 0.5 - cy))
            })
            .map(|(x, y)| c.pixel(x as u32, y as u32))
            .collect();
        assert!(
            ring.len() >= 8 && ring.iter().all(|&p| p == value),
            "{ring:?}"
        );
        assert!(one.contents().marked);
        // Without a value, or without words: an ordinary point.
        for other in [
            Heatmap {
                points: vec![(0.5, 0.5, f64::NAN, FLAG_MARKED)],
                ..sc.clone()
            },
            Heatmap {
                marked_label: String::new(),
                ..one.clone()
            },
        ] {
            let (c, plot) = drawn(&other);
            assert_eq!(touched(&c, plot), within(plot, POINT_RADIUS));
            assert!(!other.contents().marked);
        }
        // The legend's entry: more ink on the legend row than without it.
        let legend = |canvas: &Canvas| legend_row_pixels(canvas, |p| p != BACKGROUND);
        let unmarked = Heatmap {
            marked_label: String::new(),
            ..one.clone()
        };
        assert!(legend(&c) > legend(&drawn(&unmarked).0));
        // Its swatch is a marked grey point (not the words of cells too small for dots,
        // which a scattered map's virtual grid would ask for).
        let grey = no_value_color(one.colormap);
        let swatch = legend_row_pixels(&c, |p| p == grey);
        assert!(swatch >= 8, "{swatch} grey pixels on the legend row");
    }

    /// How many pixels of the bottom legend row of `canvas` (a map's legend) `f` picks.
    fn legend_row_pixels(canvas: &Canvas, f: impl Fn([u8; 4]) -> bool) -> usize {
        (canvas.height - LEGEND_ROW as u32..canvas.height)
            .flat_map(|py| (0..canvas.width).map(move |px| (px, py)))
            .filter(|&(px, py)| f(canvas.pixel(px, py)))
            .count()
    }

    /// A diverging map of a signed quantity gives each sign its half of the colours,
    /// zero at the middle (regression: on a scale symmetric about zero the quickstart's
    /// growing cells, +0.03 to +0.13 1/s beside decay down to −4.8 1/s, took the
    /// near-white entries 128 to 131). Its colour bar ticks each half with its own
    /// round values.
    #[test]
    fn regression_a_diverging_map_gives_each_sign_half_its_colours() {
        let mut d = grid(4, 1, |ix, _| [-4.8, -2.4, 0.03, 0.13][ix]);
        d.colormap = Colormap::Diverging;
        let s = d.scale().unwrap();
        assert_eq!(s, Scale::centred(-4.8, 0.13));
        let codes: Vec<u32> = [-4.8, -2.4, 0.0, 0.03, 0.13]
            .iter()
            .map(|&v| cell_index(v, s))
            .collect();
        // floor(256 t): t = 0, 0.25, 0.5, 0.5 (1 + 0.03 / 0.13) = 0.615, 1 (clamped).
        assert_eq!(codes, [0, 64, 128, 157, 255]);
        let table = Colormap::Diverging.table();
        let rgba = |k: usize| [table[k][0], table[k][1], table[k][2], 255];
        let cells = d.cells_rgba();
        assert_eq!(
            &cells[12..16],
            &rgba(255),
            "the fastest growth is the darkest red"
        );
        assert_eq!(&cells[0..4], &rgba(0));
        assert_eq!(d.contents().two_slopes, Some((-4.8, 0.13)));
        // One sign only: the other half mirrors it, unused.
        let mut neg = grid(2, 1, |ix, _| [-2.0, -1.0][ix]);
        neg.colormap = Colormap::Diverging;
        assert_eq!(neg.scale(), Some(Scale::centred(-2.0, 2.0)));
        assert_eq!(cell_index(-1.0, neg.scale().unwrap()), 64);
        assert_eq!(neg.contents().two_slopes, None, "one slope");
        // Not signed (a magnitude in a diverging map), or a range given that does not
        // span zero: linear.
        neg.signed = false;
        assert_eq!(neg.scale(), Some(Scale::linear(-2.0, -1.0)));
        let mut magnitude = grid(2, 1, |ix, _| [-1.0, 3.0][ix]);
        (magnitude.colormap, magnitude.signed) = (Colormap::Diverging, false);
        assert_eq!(magnitude.scale(), Some(Scale::linear(-1.0, 3.0)));
        let mut given = grid(2, 1, |ix, _| [1.0, 2.0][ix]);
        given.colormap = Colormap::Diverging;
        given.range = Some((0.0, 7.3));
        assert_eq!(given.scale(), Some(Scale::linear(0.0, 7.3)));
        // The ticks: negative ones on the lower half, positive ones on the upper, each
        // where the scale puts its value, zero once at the middle.
        let ticks = colorbar_ticks(s, 500);
        // Each half asks for half a whole bar's ticks (5 of 10 at 500 px): the whole
        // bar's count on each half crowded the labels (13 above zero at 290 px).
        let labels: Vec<&str> = ticks.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(
            labels,
            ["-4", "-3", "-2", "-1", "0", "0.02", "0.04", "0.06", "0.08", "0.10", "0.12"]
        );
        let zero: Vec<&Tick> = ticks.iter().filter(|t| t.frac == 0.5).collect();
        assert_eq!(zero.len(), 1);
        assert_eq!(zero[0].label.parse::<f64>(), Ok(0.0), "{ticks:?}");
        let (below, above): (Vec<&Tick>, Vec<&Tick>) = ticks
            .iter()
            .filter(|t| t.frac != 0.5)
            .partition(|t| t.frac < 0.5);
        assert!(below.len() >= 2 && above.len() >= 2, "{ticks:?}");
        for t in &ticks {
            let v: f64 = t.label.replace('−', "-").parse().unwrap();
            assert!((s.t(v) - t.frac).abs() < 1e-12, "{t:?}");
            assert_eq!(v < 0.0, t.frac < 0.5, "{t:?}");
        }
        // A centred scale symmetric about zero ticks as the linear one.
        let sym = Scale::centred(-3.0, 3.0);
        assert_eq!(colorbar_ticks(sym, 500), linear_ticks(-3.0, 3.0, 500));
        // Zero, infinities and NaN.
        assert_eq!(s.t(-0.0), 0.5);
        assert_eq!(s.t(f64::INFINITY), f64::INFINITY);
        assert!(s.t(f64::NAN).is_nan());
    }

    #[test]
    fn categorical_axes_are_labelled_by_name() {
        let names: Vec<String> = ["solid", "irw", "dcw"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let m = AxisMap::new(&HeatAxis::categorical("wheelset.kind", names));
        let t = m.ticks(|_| true);
        let labels: Vec<&str> = t.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["solid", "irw", "dcw"]);
        assert!((t[1].frac - 0.5).abs() < 1e-12);
        // Crowded: every other name.
        let t = m.ticks(|s| s.len() <= 2);
        assert_eq!(t.len(), 2);
        assert_eq!(t[1].label, "dcw");
    }

    /// The golden image of a small synthetic map (panels, contours with labels, hatched
    /// and empty cells, a log axis), `tests/golden/heatmap-small.png`, up to the
    /// layout tolerance of [`crate::render::golden`] (each pixel within 1 px of a pixel
    /// of the same colour, to 24 levels per channel, for all but 0.05 % of the pixels).
    /// `RAILSWEEP_UPDATE_GOLDEN=1` rewrites it (look at it before committing).
    #[test]
    fn golden_image_of_a_small_map() {
        let nx = 12;
        let xs: Vec<f64> = (0..nx).map(|i| 1e6 * 2f64.powf(i as f64 / 2.0)).collect();
        let ny = 6;
        let mut h = Heatmap::new(
            HeatAxis::new_log("primary.kx [MN/m]", xs.iter().map(|x| x * 1e-6).collect()),
            HeatAxis::new(
                "wheel.conicity",
                (0..ny).map(|i| 0.05 + 0.05 * i as f64).collect(),
            ),
            Vec::new(),
        );
        let field = |k: f64| -> Vec<f64> {
            (0..ny * nx)
                .map(|i| {
                    let (ix, iy) = ((i % nx) as f64, (i / nx) as f64);
                    if i == 7 {
                        f64::NAN
                    } else {
                        100.0 + 12.0 * ix - 20.0 * iy + k
                    }
                })
                .collect()
        };
        let mut flags = vec![0u8; ny * nx];
        flags[5 * nx] = FLAG_DIVERGED;
        flags[5 * nx + 1] = FLAG_DIVERGED;
        h.panels = vec![
            HeatPanel {
                title: "vehicle.mass = 20 t".into(),
                values: field(0.0),
                flags: flags.clone(),
                boundary: Vec::new(),
            },
            HeatPanel {
                title: "vehicle.mass = 30 t".into(),
                values: field(30.0),
                flags,
                boundary: Vec::new(),
            },
        ];
        h.title = "golden: nonlinear critical speed (36 to 540 km/h)".into();
        h.subtitle = "preset cho-kwak-2012, wheel.conicity = 0.2".into();
        h.colorbar_label = "critical speed V_{B} [km/h]".into();
        h.contours = labelled(&[80.0, 160.0]);
        h.width = 720;
        h.height = 360;
        crate::render::golden::check(&h.render(), "heatmap-small.png");
    }
}
