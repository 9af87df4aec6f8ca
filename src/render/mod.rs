//! Offscreen rendering of plots and maps to PNG.
//!
//! * [`raster`]: the RGBA8 [`Canvas`], anti-aliased polylines, text, and atomic
//!   PNG output with text chunks.
//! * [`font`]: text in DejaVu Sans through the `ab_glyph` rasteriser.
//! * [`colormap`]: matplotlib's viridis and cividis tables and ColorBrewer's RdBu.
//! * [`compare`]: the GPU-drawn maps against the CPU's, pixel for pixel.
//! * `golden` (tests only): renderings against the images in `tests/golden/`.
//! * [`contour`]: iso-lines by marching squares.
//! * [`clabel`]: where contour labels go along their lines (matplotlib's inline rules).
//! * [`heatmap`]: maps over two axes (panels, contours, hatched cells, colour bar).
//! * [`lines`]: contour lines in integer arithmetic, the same on the CPU and the GPU.
//! * [`plot`]: line plots ([`Figure`] of stacked [`Panel`]s of [`Series`])
//!   with nice 1-2-5 ticks, grid, labels and legends.
//!
//! ```no_run
//! use railsweep::render::{Figure, Panel, Series};
//! let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
//! let y = t.iter().map(|t| 1e-3 * t.sin()).collect();
//! let fig = Figure {
//!     width: 800,
//!     height: 400,
//!     title: "Lateral displacement".into(),
//!     subtitle: String::new(),
//!     panels: vec![Panel {
//!         title: "wheelset 1".into(),
//!         x_label: "t [s]".into(),
//!         y_label: "y [m]".into(),
//!         series: vec![Series::new("y1", t, y)],
//!         x_log: false,
//!         ..Panel::default()
//!     }],
//! };
//! fig.save_png(std::path::Path::new("plot.png")).unwrap();
//! ```

pub mod clabel;
pub mod colormap;
pub mod compare;
pub mod contour;
pub mod font;
#[cfg(test)]
pub mod golden;
pub mod gpu;
pub mod heatmap;
pub mod lines;
pub mod plot;
pub mod raster;

pub use colormap::Colormap;
pub use heatmap::{ContourLevel, HeatAxis, HeatPanel, Heatmap};
pub use plot::{nice_ticks, Bound, Figure, Panel, Series, Ticks, PALETTE};
pub use raster::{Canvas, Rect, RenderError};
