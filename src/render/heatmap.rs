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
//!    `t = 0.5` when `hi == lo` ([`normalize`]).
//! 3. `t` is clamped to `[0, 1]` and looked up in a 256-entry table at index
//!    `floor(t * 255 + 0.5)` ([`Colormap::lookup`]).
//!
//! Cells flagged as diverged are drawn in [`DIVERGED_COLOR`] (hatched in the
//! full picture) and cells without a value (`NaN`) in [`NO_VALUE_COLOR`].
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

use super::plot::{draw_centered, fit_text, nice_ticks};
use super::raster::{Canvas, Rect, RenderError, GLYPH_SIZE};

/// Colour of cells without a value (`NaN`), distinct from every entry of
/// the colour maps.
pub const NO_VALUE_COLOR: [u8; 4] = [205, 205, 205, 255];

/// Colour of diverged cells in [`Heatmap::cells_rgba`] and the dark stripes
/// of their hatching in [`Heatmap::render`].
pub const DIVERGED_COLOR: [u8; 4] = [150, 0, 24, 255];

/// The light stripes of the diverged-cell hatching.
const DIVERGED_LIGHT: [u8; 4] = [240, 170, 170, 255];

/// Value of [`Heatmap::flags`] marking a diverged cell.
pub const FLAG_DIVERGED: u8 = 1;

const BACKGROUND: [u8; 4] = [255, 255, 255, 255];
const TEXT: [u8; 4] = [25, 25, 25, 255];
const NOTE: [u8; 4] = [120, 120, 120, 255];
const FRAME: [u8; 4] = [60, 60, 60, 255];
const PAD: i32 = 6;
const TICK_LEN: i32 = 4;
const TICK_GAP: i32 = 3;
const BAR_GAP: i32 = 14;
const BAR_WIDTH: i32 = 16;
const LEGEND_ROW: i32 = 14;
const SWATCH_W: i32 = 16;

// ---------------------------------------------------------------------------
// Colour maps
// ---------------------------------------------------------------------------

/// A perceptually uniform colour map with an embedded 256-entry sRGB table.
///
/// The tables are built at compile time from control points taken from
/// matplotlib's 256-entry float tables (`lib/matplotlib/_cm_listed.py`):
/// every 8th entry (0, 8, ..., 248) and entry 255, plus a few entries where
/// the curves bend sharply (viridis 244; cividis 20, 23, 28, 251, 252).
/// Between control points the channels are interpolated linearly in sRGB and
/// rounded to the nearest 8-bit value; the result matches matplotlib's tables
/// within 2/255 per channel.
///
/// * Viridis: S. van der Walt and N. Smith, 2015 (CC0).
/// * Cividis: J. R. Nuñez, C. R. Anderton and R. S. Renslow, "Optimizing
///   colormaps with consideration for color vision deficiency to enable
///   accurate interpretation of scientific data", PLoS ONE 13(7), 2018.
///
/// Both run from dark (low values) to light (high values) with
/// lightness (CIE L*) increasing monotonically, up to 8-bit rounding (a
/// step may dip by less than 0.1 L*; every 4 steps gain at least 0.5 L*).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Colormap {
    /// Blue-green-yellow (matplotlib's default).
    #[default]
    Viridis,
    /// Blue-grey-yellow, designed for colour-vision deficiencies.
    Cividis,
}

impl Colormap {
    /// All colour maps, in declaration order.
    pub const ALL: [Colormap; 2] = [Colormap::Viridis, Colormap::Cividis];

    /// The 256-entry sRGB table, index 0 for `t = 0` and 255 for `t = 1`.
    pub fn table(&self) -> &'static [[u8; 3]; 256] {
        match self {
            Colormap::Viridis => &VIRIDIS,
            Colormap::Cividis => &CIVIDIS,
        }
    }

    /// Lower-case name (`"viridis"`, `"cividis"`).
    pub fn name(&self) -> &'static str {
        match self {
            Colormap::Viridis => "viridis",
            Colormap::Cividis => "cividis",
        }
    }

    /// Table index for `t`: `t` clamped to `[0, 1]`, then
    /// `floor(t * 255 + 0.5)`. `NaN` gives index 0.
    pub fn index(t: f64) -> usize {
        if t.is_nan() {
            return 0;
        }
        let t = t.clamp(0.0, 1.0);
        ((t * 255.0 + 0.5).floor() as usize).min(255)
    }

    /// The colour for `t` in `[0, 1]` (clamped): `table()[Colormap::index(t)]`.
    pub fn lookup(&self, t: f64) -> [u8; 3] {
        self.table()[Colormap::index(t)]
    }
}

/// Maps a value to the unit interval of the colour range `lo..hi`:
/// `t = (v - lo) / (hi - lo)` in `f64`, or `0.5` when `hi == lo`.
///
/// The result is not clamped ([`Colormap::lookup`] clamps); `NaN` stays
/// `NaN`, and infinities map beyond the ends.
pub fn normalize(v: f64, lo: f64, hi: f64) -> f64 {
    if hi == lo {
        return 0.5;
    }
    (v - lo) / (hi - lo)
}

/// Control points `(table index, [r, g, b])`, indices increasing from 0 to 255.
type ControlPoint = (usize, [f64; 3]);

/// Builds a 256-entry table by linear interpolation (in sRGB) between the
/// control points, rounding each channel to the nearest 8-bit value.
const fn build_table<const N: usize>(p: &[ControlPoint; N]) -> [[u8; 3]; 256] {
    let mut out = [[0u8; 3]; 256];
    let mut seg = 0;
    let mut i = 0;
    while i < 256 {
        while seg + 2 < N && i >= p[seg + 1].0 {
            seg += 1;
        }
        let (i0, a) = p[seg];
        let (i1, b) = p[seg + 1];
        let f = (i as f64 - i0 as f64) / (i1 as f64 - i0 as f64);
        let mut c = 0;
        while c < 3 {
            out[i][c] = unit_to_u8(a[c] + (b[c] - a[c]) * f);
            c += 1;
        }
        i += 1;
    }
    out
}

/// `round(v * 255)` clamped to `0..=255`.
const fn unit_to_u8(v: f64) -> u8 {
    let x = v * 255.0 + 0.5;
    if x <= 0.0 {
        0
    } else if x >= 255.0 {
        255
    } else {
        x as u8
    }
}

const VIRIDIS_POINTS: [ControlPoint; 34] = [
    (0, [0.267004, 0.004874, 0.329415]),
    (8, [0.277018, 0.050344, 0.375715]),
    (16, [0.282327, 0.094955, 0.417331]),
    (24, [0.282884, 0.135920, 0.453427]),
    (32, [0.278826, 0.175490, 0.483397]),
    (40, [0.270595, 0.214069, 0.507052]),
    (48, [0.258965, 0.251537, 0.524736]),
    (56, [0.244972, 0.287675, 0.537260]),
    (64, [0.229739, 0.322361, 0.545706]),
    (72, [0.214298, 0.355619, 0.551184]),
    (80, [0.199430, 0.387607, 0.554642]),
    (88, [0.185556, 0.418570, 0.556753]),
    (96, [0.172719, 0.448791, 0.557885]),
    (104, [0.160665, 0.478540, 0.558115]),
    (112, [0.149039, 0.508051, 0.557250]),
    (120, [0.137770, 0.537492, 0.554906]),
    (128, [0.127568, 0.566949, 0.550556]),
    (136, [0.120565, 0.596422, 0.543611]),
    (144, [0.120638, 0.625828, 0.533488]),
    (152, [0.132268, 0.655014, 0.519661]),
    (160, [0.157851, 0.683765, 0.501686]),
    (168, [0.196571, 0.711827, 0.479221]),
    (176, [0.246070, 0.738910, 0.452024]),
    (184, [0.304148, 0.764704, 0.419943]),
    (192, [0.369214, 0.788888, 0.382914]),
    (200, [0.440137, 0.811138, 0.340967]),
    (208, [0.515992, 0.831158, 0.294279]),
    (216, [0.595839, 0.848717, 0.243329]),
    (224, [0.678489, 0.863742, 0.189503]),
    (232, [0.762373, 0.876424, 0.137064]),
    (240, [0.845561, 0.887322, 0.099702]),
    (244, [0.886271, 0.892374, 0.095374]),
    (248, [0.926106, 0.897330, 0.104071]),
    (255, [0.993248, 0.906157, 0.143936]),
];

const CIVIDIS_POINTS: [ControlPoint; 38] = [
    (0, [0.000000, 0.135112, 0.304751]),
    (8, [0.000000, 0.157932, 0.357521]),
    (16, [0.000000, 0.178802, 0.414764]),
    (20, [0.000000, 0.188769, 0.439563]),
    (23, [0.003602, 0.195911, 0.441564]),
    (24, [0.017852, 0.198528, 0.441248]),
    (28, [0.068968, 0.209372, 0.438863]),
    (32, [0.103401, 0.220406, 0.435790]),
    (40, [0.154261, 0.242475, 0.430120]),
    (48, [0.195057, 0.264372, 0.425924]),
    (56, [0.230871, 0.286134, 0.423498]),
    (64, [0.263738, 0.307831, 0.422789]),
    (72, [0.294669, 0.329531, 0.423716]),
    (80, [0.324250, 0.351289, 0.426250]),
    (88, [0.352892, 0.373153, 0.430226]),
    (96, [0.380830, 0.395164, 0.435653]),
    (104, [0.408226, 0.417357, 0.442570]),
    (112, [0.435168, 0.439763, 0.451134]),
    (120, [0.461616, 0.462405, 0.461969]),
    (128, [0.488697, 0.485318, 0.471008]),
    (136, [0.517920, 0.508454, 0.472707]),
    (144, [0.547840, 0.531895, 0.471704]),
    (152, [0.578236, 0.555673, 0.468724]),
    (160, [0.609105, 0.579816, 0.463638]),
    (168, [0.640352, 0.604354, 0.456791]),
    (176, [0.671991, 0.629316, 0.448018]),
    (184, [0.704037, 0.654731, 0.437147]),
    (192, [0.736488, 0.680629, 0.424028]),
    (200, [0.769353, 0.707035, 0.408516]),
    (208, [0.802667, 0.733978, 0.390153]),
    (216, [0.836429, 0.761483, 0.368747]),
    (224, [0.870717, 0.789572, 0.343333]),
    (232, [0.905589, 0.818257, 0.312889]),
    (240, [0.941147, 0.847530, 0.275815]),
    (248, [0.977780, 0.877281, 0.227954]),
    (251, [0.992218, 0.888385, 0.205468]),
    (252, [0.994847, 0.892954, 0.203445]),
    (255, [0.995737, 0.909344, 0.217772]),
];

static VIRIDIS: [[u8; 3]; 256] = build_table(&VIRIDIS_POINTS);
static CIVIDIS: [[u8; 3]; 256] = build_table(&CIVIDIS_POINTS);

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
}

impl HeatAxis {
    /// A linear axis.
    pub fn new(label: impl Into<String>, values: Vec<f64>) -> Self {
        HeatAxis {
            label: label.into(),
            values,
            log: false,
        }
    }

    /// A logarithmic axis.
    pub fn new_log(label: impl Into<String>, values: Vec<f64>) -> Self {
        HeatAxis {
            log: true,
            ..HeatAxis::new(label, values)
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
    /// Title drawn (at double size when it fits) across the top; empty for none.
    pub title: String,
    /// The horizontal axis: one grid point per column, left to right.
    pub x: HeatAxis,
    /// The vertical axis: one grid point per row, row 0 at the bottom.
    pub y: HeatAxis,
    /// Cell values, row-major: `values[iy * nx + ix]`. `NaN` means no value
    /// (drawn in [`NO_VALUE_COLOR`]); `+inf` / `-inf` take the top / bottom
    /// colour.
    pub values: Vec<f64>,
    /// Per-cell flags, empty or `nx * ny` long (same order as `values`):
    /// [`FLAG_DIVERGED`] (1) marks a diverged cell, anything else is normal.
    /// Flags override values. A missing entry counts as normal.
    pub flags: Vec<u8>,
    /// Label of the colour bar, e.g. `"linear critical speed [km/h]"`.
    pub colorbar_label: String,
    /// Colour range `(lo, hi)`; `None` (or a non-finite pair) uses the
    /// minimum and maximum of the finite values. A reversed pair is swapped.
    pub range: Option<(f64, f64)>,
    /// The colour map.
    pub colormap: Colormap,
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
            x,
            y,
            values,
            flags: Vec::new(),
            colorbar_label: String::new(),
            range: None,
            colormap: Colormap::Viridis,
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

    /// True when cell `i` (row-major) is flagged as diverged.
    pub fn is_diverged(&self, i: usize) -> bool {
        self.flags.get(i) == Some(&FLAG_DIVERGED)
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
        for &v in self.values.iter().take(n) {
            if v.is_finite() {
                r = Some(match r {
                    None => (v, v),
                    Some((lo, hi)) => (lo.min(v), hi.max(v)),
                });
            }
        }
        r
    }

    /// The RGBA colour of cell `i` (row-major) with colour range `(lo, hi)`.
    fn cell_color(&self, i: usize, lo: f64, hi: f64) -> [u8; 4] {
        if self.is_diverged(i) {
            return DIVERGED_COLOR;
        }
        let v = self.value(i);
        if v.is_nan() {
            return NO_VALUE_COLOR;
        }
        let [r, g, b] = self.colormap.lookup(normalize(v, lo, hi));
        [r, g, b, 255]
    }

    /// The colour-mapped cell grid alone: an `nx` x `ny` RGBA8 image, one
    /// pixel per cell, rows stored top to bottom as in any image, so that
    /// grid row 0 is the *last* image row (row 0 at the bottom). Pixel
    /// `(ix, ny - 1 - iy)` holds cell `values[iy * nx + ix]`.
    ///
    /// This is the shared, testable core that any other renderer must
    /// reproduce exactly: diverged cells are [`DIVERGED_COLOR`], `NaN` cells
    /// [`NO_VALUE_COLOR`], all others
    /// `colormap.lookup(normalize(v, lo, hi))` with `(lo, hi)` from
    /// [`Heatmap::value_range`] (`(0, 1)` when that is `None`).
    pub fn cells_rgba(&self) -> Vec<u8> {
        let (nx, ny) = self.dims();
        let n = self.cell_count();
        let (lo, hi) = self.value_range().unwrap_or((0.0, 1.0));
        let mut out = Vec::with_capacity(n * 4);
        for row in 0..ny {
            let iy = ny - 1 - row;
            for ix in 0..nx {
                out.extend_from_slice(&self.cell_color(iy * nx + ix, lo, hi));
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
        self.render_layout().0
    }

    /// Renders the heatmap and writes it as PNG to `path` (atomically, see
    /// [`Canvas::write_png`]).
    pub fn save_png(&self, path: &Path) -> Result<(), RenderError> {
        self.render().write_png(path)
    }

    /// Renders and also returns the plot box (where the cells are), if drawn.
    fn render_layout(&self) -> (Canvas, Option<Rect>) {
        let mut canvas = Canvas::new(self.width, self.height, BACKGROUND);
        let bounds = canvas.bounds();
        let (nx, ny) = self.dims();
        let n = self.cell_count();

        // Title.
        let mut top = PAD + GLYPH_SIZE / 2;
        if !self.title.is_empty() {
            let scale = if Canvas::text_width(&self.title, 2) <= bounds.w - 2 * PAD {
                2
            } else {
                1
            };
            let t = fit_text(&self.title, bounds.w - 2 * PAD);
            let tw = Canvas::text_width(&t, scale);
            let x = ((bounds.w - tw) / 2).max(PAD);
            canvas.draw_text(x, PAD + 2, &t, scale, TEXT);
            top = PAD + 2 + GLYPH_SIZE * scale as i32 + PAD + 2;
        }

        // Legend entries.
        let has_nan = (0..n).any(|i| !self.is_diverged(i) && self.value(i).is_nan());
        let has_div = (0..n).any(|i| self.is_diverged(i));

        // Vertical layout.
        let mut bottom = TICK_LEN + TICK_GAP + GLYPH_SIZE + PAD;
        if !self.x.label.is_empty() {
            bottom += GLYPH_SIZE + 5;
        }
        if has_nan || has_div {
            bottom += LEGEND_ROW + 2;
        }
        let plot_y = top;
        let plot_h = bounds.h - bottom - plot_y;
        if plot_h < 4 {
            return (canvas, None);
        }

        let range = self.value_range();
        let x_map = AxisMap::new(&self.x);
        let y_map = AxisMap::new(&self.y);
        let fits_y = |ticks: &[Tick]| spacing_ok(ticks, plot_h, |_, _| GLYPH_SIZE + 4);
        let y_ticks = y_map.ticks(fits_y);
        let bar_ticks = range.map(|(lo, hi)| colorbar_ticks(lo, hi, plot_h));
        let label_w = |ticks: &[Tick]| {
            ticks
                .iter()
                .map(|t| Canvas::text_width(&t.label, 1))
                .max()
                .unwrap_or(0)
        };

        // Horizontal layout.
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
        let plot_x = left;
        let plot_w = bounds.w - right - plot_x;
        if plot_w < 4 {
            return (canvas, None);
        }
        let plot = Rect::new(plot_x, plot_y, plot_w, plot_h);

        // Cells.
        if n > 0 {
            let cells = self.cells_rgba();
            for py in 0..plot.h as usize {
                let row = py * ny / plot.h as usize;
                let iy = ny - 1 - row;
                for px in 0..plot.w as usize {
                    let ix = px * nx / plot.w as usize;
                    let (cx, cy) = (plot.x as i64 + px as i64, plot.y as i64 + py as i64);
                    let color = if self.is_diverged(iy * nx + ix) {
                        hatch(cx, cy)
                    } else {
                        let k = (row * nx + ix) * 4;
                        [cells[k], cells[k + 1], cells[k + 2], cells[k + 3]]
                    };
                    canvas.set_pixel(cx, cy, color);
                }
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

        // X axis: ticks, labels (as many as fit without colliding), label.
        let fits_x = |ticks: &[Tick]| {
            spacing_ok(ticks, plot.w, |a, b| {
                (Canvas::text_width(&a.label, 1) + Canvas::text_width(&b.label, 1)) / 2 + 8
            })
        };
        let x_ticks = x_map.ticks(fits_x);
        let frame_bottom = (frame.y + frame.h - 1) as i64;
        for t in &x_ticks {
            let c = pixel_at(t.frac, plot.x, plot.w) as i64;
            canvas.vline(c, frame_bottom + 1, frame_bottom + TICK_LEN as i64, FRAME);
            let y = frame.y + frame.h + TICK_LEN + TICK_GAP - 1;
            draw_centered(&mut canvas, c as i32 + 1, y, &t.label, TEXT);
        }
        let mut y_below = frame.y + frame.h + TICK_LEN + TICK_GAP + GLYPH_SIZE + 4;
        if !self.x.label.is_empty() {
            let t = fit_text(&self.x.label, bounds.w - 2 * PAD);
            draw_centered(&mut canvas, plot.x + plot.w / 2, y_below, &t, TEXT);
            y_below += GLYPH_SIZE + 5;
        }

        // Y axis.
        for t in &y_ticks {
            // frac runs bottom to top.
            let r = pixel_at(1.0 - t.frac, plot.y, plot.h) as i64;
            canvas.hline(
                frame.x as i64 - TICK_LEN as i64,
                frame.x as i64 - 1,
                r,
                FRAME,
            );
            let tw = Canvas::text_width(&t.label, 1);
            let x = frame.x - TICK_LEN - TICK_GAP - tw;
            let y = (r as i32 - GLYPH_SIZE / 2 + 1).clamp(0, (bounds.h - GLYPH_SIZE).max(0));
            canvas.draw_text(x, y, &t.label, 1, TEXT);
        }
        if !self.y.label.is_empty() {
            let t = fit_text(&self.y.label, plot.h);
            let tw = Canvas::text_width(&t, 1);
            canvas.draw_text_vertical(PAD, plot.y + plot.h / 2 + tw / 2, &t, TEXT);
        }

        // Colour bar: top = hi, bottom = lo.
        let bar = Rect::new(frame.x + frame.w + BAR_GAP, plot.y, BAR_WIDTH, plot.h);
        for py in 0..bar.h {
            let t = 1.0 - (py as f64 + 0.5) / bar.h as f64;
            let [r, g, b] = self.colormap.lookup(t);
            canvas.hline(
                bar.x as i64,
                (bar.x + bar.w - 1) as i64,
                (bar.y + py) as i64,
                [r, g, b, 255],
            );
        }
        let bar_frame = bar.inflate(1);
        canvas.stroke_rect(bar_frame, FRAME);
        let bar_right = (bar_frame.x + bar_frame.w) as i64;
        let mut label_right = bar_frame.x + bar_frame.w;
        for t in bar_ticks.iter().flatten() {
            let r = pixel_at(1.0 - t.frac, bar.y, bar.h) as i64;
            canvas.hline(bar_right, bar_right + TICK_LEN as i64 - 1, r, FRAME);
            let x = bar_frame.x + bar_frame.w + TICK_LEN + TICK_GAP;
            let y = (r as i32 - GLYPH_SIZE / 2 + 1).clamp(0, (bounds.h - GLYPH_SIZE).max(0));
            canvas.draw_text(x, y, &t.label, 1, TEXT);
            label_right = label_right.max(x + Canvas::text_width(&t.label, 1));
        }
        if !self.colorbar_label.is_empty() {
            let t = fit_text(&self.colorbar_label, plot.h);
            let tw = Canvas::text_width(&t, 1);
            let x = (label_right + 6).min(bounds.w - GLYPH_SIZE - 1);
            canvas.draw_text_vertical(x, plot.y + plot.h / 2 + tw / 2, &t, TEXT);
        }

        // Legend row.
        if has_nan || has_div {
            let y = y_below.min(bounds.h - LEGEND_ROW);
            let mut x = plot.x;
            let entries = [(has_nan, "no value", false), (has_div, "diverged", true)];
            for &(present, label, hatched) in &entries {
                if !present {
                    continue;
                }
                let sw = Rect::new(x, y + 1, SWATCH_W, GLYPH_SIZE + 2);
                if hatched {
                    for sy in sw.y..sw.y + sw.h {
                        for sx in sw.x..sw.x + sw.w {
                            canvas.set_pixel(sx as i64, sy as i64, hatch(sx as i64, sy as i64));
                        }
                    }
                } else {
                    canvas.fill_rect(sw, NO_VALUE_COLOR);
                }
                canvas.stroke_rect(sw.inflate(1), FRAME);
                canvas.draw_text(x + SWATCH_W + 6, y + 2, label, 1, TEXT);
                x += SWATCH_W + 6 + Canvas::text_width(label, 1) + 18;
            }
        }

        (canvas, Some(plot))
    }
}

/// Diverged-cell hatching: dark red with light diagonal stripes, in canvas
/// coordinates so that neighbouring cells join seamlessly.
fn hatch(x: i64, y: i64) -> [u8; 4] {
    if (x + y).rem_euclid(6) < 2 {
        DIVERGED_LIGHT
    } else {
        DIVERGED_COLOR
    }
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
}

impl AxisMap {
    fn new(axis: &HeatAxis) -> Self {
        let u: Vec<f64> = if axis.log {
            axis.values.iter().map(|v| v.log10()).collect()
        } else {
            axis.values.clone()
        };
        let finite = u.iter().all(|v| v.is_finite());
        let inc = u.windows(2).all(|w| w[1] > w[0]);
        let dec = u.windows(2).all(|w| w[1] < w[0]);
        if finite && (inc || dec) {
            AxisMap {
                u,
                log: axis.log,
                index: false,
            }
        } else {
            AxisMap {
                u: (0..axis.values.len()).map(|i| i as f64).collect(),
                log: false,
                index: true,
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

/// Colour bar ticks for the range `lo..hi` on a bar `len` pixels tall; a
/// constant range gets one tick in the middle.
fn colorbar_ticks(lo: f64, hi: f64, len: i32) -> Vec<Tick> {
    if hi == lo {
        return vec![Tick {
            frac: 0.5,
            label: fmt_compact(lo),
        }];
    }
    let tol = (hi - lo) * 1e-9;
    let mut best = Vec::new();
    for target in (2..=(len / 30).clamp(2, 10) as usize).rev() {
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

    #[test]
    fn mapping_is_pure_and_documented() {
        assert_eq!(normalize(3.0, 1.0, 5.0), 0.5);
        assert_eq!(normalize(7.0, 2.0, 2.0), 0.5);
        assert_eq!(Colormap::index(0.0), 0);
        assert_eq!(Colormap::index(1.0), 255);
        assert_eq!(Colormap::index(-3.0), 0);
        assert_eq!(Colormap::index(9.0), 255);
        assert_eq!(Colormap::index(f64::NAN), 0);
        assert_eq!(Colormap::index(0.5), 128); // 127.5 + 0.5
        assert_eq!(Colormap::index(1.49 / 255.0), 1);
        assert_eq!(Colormap::index(1.51 / 255.0), 2);
        for cm in Colormap::ALL {
            assert_eq!(cm.lookup(0.25), cm.table()[64]);
        }
        // Constant grid: every cell is the middle colour.
        let h = grid(2, 2, |_, _| 7.0);
        let c = h.cells_rgba();
        for k in 0..4 {
            assert_eq!(px(&c, 2, k % 2, k / 2), rgba(VIRIDIS[128]));
        }
        // Infinities saturate; they do not widen the automatic range.
        let h = grid(4, 1, |ix, _| {
            [f64::NEG_INFINITY, 1.0, 2.0, f64::INFINITY][ix]
        });
        assert_eq!(h.value_range(), Some((1.0, 2.0)));
        let c = h.cells_rgba();
        assert_eq!(px(&c, 4, 0, 0), rgba(VIRIDIS[0]));
        assert_eq!(px(&c, 4, 3, 0), rgba(VIRIDIS[255]));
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
        assert_eq!(px(&c, 3, 2, 1), rgba(VIRIDIS[128]));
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
        let (canvas, plot) = h.render_layout();
        let plot = plot.unwrap();
        let mid_y = (plot.y + plot.h / 2) as u32;
        let left = canvas.pixel((plot.x + plot.w / 4) as u32, mid_y);
        assert_eq!(left, NO_VALUE_COLOR);
        let mut dark = 0;
        let mut light = 0;
        for x in plot.x + plot.w / 2 + 1..plot.x + plot.w {
            match canvas.pixel(x as u32, mid_y) {
                DIVERGED_COLOR => dark += 1,
                DIVERGED_LIGHT => light += 1,
                p => panic!("unexpected {p:?} in a diverged cell"),
            }
        }
        assert!(dark > light && light > 0, "{dark} {light}");
        // Legend swatches below the plot.
        let below = &canvas.rgba[((plot.y + plot.h + 20) * canvas.width as i32 * 4) as usize..];
        assert!(below.chunks(4).any(|p| p == NO_VALUE_COLOR));
        assert!(below.chunks(4).any(|p| p == DIVERGED_COLOR));
    }

    #[test]
    fn render_places_cells_row0_at_bottom() {
        let h = grid(2, 2, |ix, iy| (iy * 2 + ix) as f64);
        let (c, plot) = h.render_layout();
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
        assert_eq!(at(0.25, 0.75), rgba(VIRIDIS[0]));
        assert_eq!(at(0.75, 0.25), rgba(VIRIDIS[255]));
        // The cell block fills the plot box exactly, framed outside.
        assert_eq!(at(0.0, 0.0), px(&cells, 2, 0, 0));
        assert_eq!(
            c.pixel((plot.x + plot.w - 1) as u32, (plot.y + plot.h - 1) as u32),
            px(&cells, 2, 1, 1)
        );
        assert_eq!(c.pixel((plot.x - 1) as u32, plot.y as u32), FRAME);
    }

    /// CIE L* of an sRGB colour.
    fn lightness(c: [u8; 3]) -> f64 {
        let lin = |v: u8| {
            let v = v as f64 / 255.0;
            if v <= 0.04045 {
                v / 12.92
            } else {
                ((v + 0.055) / 1.055).powf(2.4)
            }
        };
        let y = 0.2126 * lin(c[0]) + 0.7152 * lin(c[1]) + 0.0722 * lin(c[2]);
        if y > 216.0 / 24389.0 {
            116.0 * y.cbrt() - 16.0
        } else {
            y * 24389.0 / 27.0
        }
    }

    #[test]
    fn colormaps_monotone_in_lightness_and_close_to_reference() {
        for cm in Colormap::ALL {
            let l: Vec<f64> = cm.table().iter().map(|&c| lightness(c)).collect();
            // Monotone up to 8-bit rounding noise from step to step, and
            // strictly increasing over every 4 entries.
            for (i, w) in l.windows(2).enumerate() {
                assert!(w[1] > w[0] - 0.1, "{} L* drops at {i}: {w:?}", cm.name());
            }
            for (i, w) in l.windows(5).enumerate() {
                assert!(w[4] > w[0] + 0.5, "{} L* flat at {i}: {w:?}", cm.name());
            }
            assert!(l[255] - l[0] > 60.0, "{}: {l:?}", cm.name());
        }
        // Entries between control points, against matplotlib's tables.
        let check = |cm: Colormap, i: usize, f: [f64; 3]| {
            let got = cm.table()[i];
            for c in 0..3 {
                let want = f[c] * 255.0;
                assert!(
                    (got[c] as f64 - want).abs() <= 2.0,
                    "{} [{i}] = {got:?}, want {f:?}",
                    cm.name()
                );
            }
        };
        check(Colormap::Viridis, 4, [0.272594, 0.025563, 0.353093]);
        check(Colormap::Viridis, 100, [0.166617, 0.463708, 0.558119]);
        check(Colormap::Viridis, 144, [0.120638, 0.625828, 0.533488]);
        check(Colormap::Viridis, 236, [0.804182, 0.882046, 0.114965]);
        check(Colormap::Viridis, 242, [0.866013, 0.889868, 0.095953]);
        check(Colormap::Viridis, 250, [0.945636, 0.899815, 0.112838]);
        check(Colormap::Cividis, 18, [0.000000, 0.184550, 0.428802]);
        check(Colormap::Cividis, 21, [0.000000, 0.190950, 0.441085]);
        check(Colormap::Cividis, 26, [0.046205, 0.203903, 0.440196]);
        check(Colormap::Cividis, 30, [0.087465, 0.214879, 0.437342]);
        check(Colormap::Cividis, 124, [0.474812, 0.473832, 0.467681]);
        check(Colormap::Cividis, 253, [0.995249, 0.898384, 0.207561]);
        check(Colormap::Viridis, 140, [0.119423, 0.611141, 0.538982]);
        check(Colormap::Viridis, 148, [0.124780, 0.640461, 0.527068]);
        check(Colormap::Viridis, 164, [0.175707, 0.697900, 0.491033]);
        check(Colormap::Viridis, 212, [0.555484, 0.840254, 0.269281]);
        check(Colormap::Cividis, 4, [0.000000, 0.146877, 0.330479]);
        check(Colormap::Cividis, 12, [0.000000, 0.168204, 0.385902]);
        check(Colormap::Cividis, 212, [0.819499, 0.747659, 0.379785]);
        assert_eq!(Colormap::Cividis.table()[0], [0, 34, 78]);
        assert_eq!(Colormap::Cividis.table()[255], [254, 232, 56]);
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
        let (c, plot) = grid(4, 3, |_, _| f64::NAN).render_layout();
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
        // Invalid coordinates: cell indices.
        let m = AxisMap::new(&HeatAxis::new_log("", vec![1.0, -1.0, 3.0, 4.0]));
        let t = m.ticks(|_| true);
        assert!(t.iter().all(|t| t.label.parse::<i64>().is_ok()), "{t:?}");
        // Colour bar.
        let t = colorbar_ticks(0.0, 1.0, 300);
        assert_eq!(t.first().unwrap().frac, 0.0);
        assert_eq!(t.last().unwrap().frac, 1.0);
        assert_eq!(colorbar_ticks(2.0, 2.0, 300)[0].label, "2");
        assert_eq!(fmt_compact(123.456789), "123.5");
        assert_eq!(fmt_compact(1.5e-7), "1.5e-7");
        assert_eq!(fmt_125(2.0, -3), "0.002");
        assert_eq!(fmt_decade(6), "1e6");
    }
}
