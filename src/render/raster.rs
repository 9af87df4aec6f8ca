//! Low-level software rasteriser: an RGBA8 [`Canvas`], alpha blending,
//! rectangles, anti-aliased thick polylines, 8x8 bitmap text and PNG output.
//!
//! Everything here is deterministic: the same drawing calls always produce
//! the same bytes, and [`Canvas::encode_png`] uses fixed encoder settings.

use std::fmt;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Errors raised while producing or writing an image.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// An I/O operation on `path` failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file (or temporary file) being written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
    /// The PNG encoder rejected the image.
    #[error("PNG encoding failed: {0}")]
    Encode(#[from] png::EncodingError),
    /// The canvas has a zero width or height, which PNG cannot represent.
    #[error("invalid image size {width}x{height}: PNG needs a non-zero width and height")]
    EmptyImage {
        /// Canvas width in pixels.
        width: u32,
        /// Canvas height in pixels.
        height: u32,
    },
    /// The pixel buffer length does not match `width * height * 4`.
    #[error(
        "pixel buffer holds {actual} bytes, but a {width}x{height} RGBA8 image needs {expected}"
    )]
    BufferSize {
        /// Canvas width in pixels.
        width: u32,
        /// Canvas height in pixels.
        height: u32,
        /// Expected buffer length in bytes.
        expected: usize,
        /// Actual buffer length in bytes.
        actual: usize,
    },
}

impl RenderError {
    fn io(path: &Path, source: io::Error) -> Self {
        RenderError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// An axis-aligned rectangle in pixel coordinates (`x`, `y` = top-left).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Rect {
    /// Left edge (inclusive).
    pub x: i32,
    /// Top edge (inclusive).
    pub y: i32,
    /// Width in pixels (may be zero or negative for an empty rectangle).
    pub w: i32,
    /// Height in pixels (may be zero or negative for an empty rectangle).
    pub h: i32,
}

impl Rect {
    /// Creates a rectangle from its top-left corner and size.
    pub fn new(x: i32, y: i32, w: i32, h: i32) -> Self {
        Rect { x, y, w, h }
    }

    /// True when the rectangle covers no pixels.
    pub fn is_empty(&self) -> bool {
        self.w <= 0 || self.h <= 0
    }

    /// The rectangle grown by `d` pixels on every side (shrunk if `d < 0`).
    pub fn inflate(&self, d: i32) -> Rect {
        Rect::new(self.x - d, self.y - d, self.w + 2 * d, self.h + 2 * d)
    }

    fn right(&self) -> i64 {
        self.x as i64 + self.w as i64
    }

    fn bottom(&self) -> i64 {
        self.y as i64 + self.h as i64
    }
}

/// Height of a line of body text [px] ([`super::font::BODY_LINE`]).
pub const GLYPH_SIZE: i32 = super::font::BODY_LINE;

/// An RGBA8 image buffer, row-major with no padding between rows.
#[derive(Clone, PartialEq, Eq)]
pub struct Canvas {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixel data: `width * height` pixels, 4 bytes (R, G, B, A) each.
    pub rgba: Vec<u8>,
}

impl fmt::Debug for Canvas {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Canvas")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("rgba_len", &self.rgba.len())
            .finish()
    }
}

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

impl Canvas {
    /// Creates a canvas filled with `background`.
    pub fn new(width: u32, height: u32, background: [u8; 4]) -> Self {
        let n = width as usize * height as usize;
        let mut rgba = Vec::with_capacity(n * 4);
        for _ in 0..n {
            rgba.extend_from_slice(&background);
        }
        Canvas {
            width,
            height,
            rgba,
        }
    }

    /// Returns the pixel at (`x`, `y`).
    ///
    /// # Panics
    ///
    /// Panics if the coordinates lie outside the canvas.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside {}x{} canvas",
            self.width,
            self.height
        );
        let i = (y as usize * self.width as usize + x as usize) * 4;
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// The whole canvas as a [`Rect`].
    pub fn bounds(&self) -> Rect {
        Rect::new(
            0,
            0,
            self.width.min(i32::MAX as u32) as i32,
            self.height.min(i32::MAX as u32) as i32,
        )
    }

    /// Overwrites the pixel at (`x`, `y`); coordinates outside the canvas are ignored.
    pub fn set_pixel(&mut self, x: i64, y: i64, color: [u8; 4]) {
        if let Some(i) = self.index(x, y) {
            self.rgba[i..i + 4].copy_from_slice(&color);
        }
    }

    /// Composites `color` over the pixel at (`x`, `y`) with extra opacity
    /// `coverage` in `[0, 1]` ("source over"). Out-of-canvas coordinates and
    /// non-finite or non-positive coverage are ignored.
    pub fn blend_pixel(&mut self, x: i64, y: i64, color: [u8; 4], coverage: f32) {
        if coverage.is_nan() || coverage <= 0.0 {
            return;
        }
        let Some(i) = self.index(x, y) else { return };
        let a = (coverage.min(1.0) * color[3] as f32 / 255.0).clamp(0.0, 1.0);
        if a >= 1.0 {
            self.rgba[i..i + 4].copy_from_slice(&color);
            return;
        }
        let dst = &mut self.rgba[i..i + 4];
        let da = dst[3] as f32 / 255.0;
        let out_a = a + da * (1.0 - a);
        if out_a <= 0.0 {
            return;
        }
        for c in 0..3 {
            let v = (color[c] as f32 * a + dst[c] as f32 * da * (1.0 - a)) / out_a;
            dst[c] = v.round().clamp(0.0, 255.0) as u8;
        }
        dst[3] = (out_a * 255.0).round().clamp(0.0, 255.0) as u8;
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return None;
        }
        Some((y as usize * self.width as usize + x as usize) * 4)
    }

    /// Blends `color` over every pixel of `rect` (clipped to the canvas).
    pub fn fill_rect(&mut self, rect: Rect, color: [u8; 4]) {
        let x0 = (rect.x as i64).max(0);
        let y0 = (rect.y as i64).max(0);
        let x1 = rect.right().min(self.width as i64);
        let y1 = rect.bottom().min(self.height as i64);
        for y in y0..y1 {
            for x in x0..x1 {
                self.blend_pixel(x, y, color, 1.0);
            }
        }
    }

    /// Draws the one-pixel outline of `rect` (clipped to the canvas).
    pub fn stroke_rect(&mut self, rect: Rect, color: [u8; 4]) {
        if rect.is_empty() {
            return;
        }
        let (x0, y0) = (rect.x as i64, rect.y as i64);
        let (x1, y1) = (rect.right() - 1, rect.bottom() - 1);
        self.hline(x0, x1, y0, color);
        self.hline(x0, x1, y1, color);
        self.vline(x0, y0, y1, color);
        self.vline(x1, y0, y1, color);
    }

    /// Draws a horizontal one-pixel line from `x0` to `x1` (inclusive) at row `y`.
    pub fn hline(&mut self, x0: i64, x1: i64, y: i64, color: [u8; 4]) {
        if y < 0 || y >= self.height as i64 {
            return;
        }
        let (a, b) = (x0.min(x1).max(0), x0.max(x1).min(self.width as i64 - 1));
        for x in a..=b {
            self.blend_pixel(x, y, color, 1.0);
        }
    }

    /// Draws a vertical one-pixel line from `y0` to `y1` (inclusive) at column `x`.
    pub fn vline(&mut self, x: i64, y0: i64, y1: i64, color: [u8; 4]) {
        if x < 0 || x >= self.width as i64 {
            return;
        }
        let (a, b) = (y0.min(y1).max(0), y0.max(y1).min(self.height as i64 - 1));
        for y in a..=b {
            self.blend_pixel(x, y, color, 1.0);
        }
    }

    /// Width in pixels of `text` drawn with [`Canvas::draw_text`] at size step
    /// `scale` (1 = body text, 2 or more = title; [`super::font`]).
    pub fn text_width(text: &str, scale: u32) -> i32 {
        super::font::text_width(text, scale)
    }

    /// Draws `text` in DejaVu Sans ([`super::font`]), the top-left corner of its line
    /// box (height [`super::font::line_height`]) at (`x`, `y`), size step `scale` (1 =
    /// body text, 2 or more = title). Pixels outside the canvas are clipped.
    pub fn draw_text(&mut self, x: i32, y: i32, text: &str, scale: u32, color: [u8; 4]) {
        super::font::draw_text(self, x, y, text, scale, color);
    }

    /// Draws body text turned by `angle` [rad] (y down: positive turns clockwise as
    /// seen) about the centre of its line box, placed at `centre`
    /// ([`super::font::draw_text_rotated`]).
    pub fn draw_text_rotated(
        &mut self,
        centre: (f64, f64),
        angle: f64,
        text: &str,
        color: [u8; 4],
    ) {
        super::font::draw_text_rotated(self, centre, angle, text, 1, color);
    }

    /// Draws body text rotated 90 degrees counter-clockwise (reading bottom to top),
    /// starting at row `y` and running upwards; its line box occupies columns
    /// `x .. x + GLYPH_SIZE`.
    pub fn draw_text_vertical(&mut self, x: i32, y: i32, text: &str, color: [u8; 4]) {
        super::font::draw_text_vertical(self, x, y, text, 1, color);
    }

    /// Draws an anti-aliased polyline of the given stroke `width` (pixels)
    /// through `points` (pixel coordinates, `(x, y)` with y pointing down),
    /// clipped to `clip`. A non-finite coordinate breaks the line; an isolated
    /// finite point is drawn as a dot. Overlapping parts of the stroke are not
    /// blended twice, so joints look uniform.
    pub fn draw_polyline(&mut self, points: &[(f64, f64)], width: f64, color: [u8; 4], clip: Rect) {
        let clip = intersect(clip, self.bounds());
        if clip.is_empty() || points.is_empty() {
            return;
        }
        let hw = if width.is_finite() && width > 0.0 {
            (width / 2.0).min(64.0)
        } else {
            1.0
        };
        // The coverage mask spans the line's bounding box (its stroke reaches at most
        // hw + 0.5 px beyond its points), not the whole clip: a map's contour can be
        // thousands of small loops, and a canvas-sized mask each cost a minute at
        // 4096 x 4096 cells.
        let Some((x0, y0, x1, y1)) = finite_bounds(points) else {
            return;
        };
        let reach = hw + 3.0;
        let lo = |v: f64| (v - reach).floor().clamp(-1e9, 1e9) as i32;
        let hi = |v: f64| (v + reach).ceil().clamp(-1e9, 1e9) as i32;
        let bbox = Rect::new(lo(x0), lo(y0), hi(x1) - lo(x0), hi(y1) - lo(y0));
        let clip = intersect(clip, bbox);
        if clip.is_empty() {
            return;
        }
        self.stroke_in(points, hw, color, clip);
    }

    /// [`Canvas::draw_polyline`]'s stroke of half-width `hw` with its coverage mask
    /// over `mask` (inside the canvas): any box holding the whole stroke draws the same
    /// pixels.
    fn stroke_in(&mut self, points: &[(f64, f64)], hw: f64, color: [u8; 4], mask: Rect) {
        let mut mask = Mask::new(mask);
        let mut prev: Option<(f64, f64)> = None;
        let mut run_len = 0usize;
        for &(px, py) in points {
            if !(px.is_finite() && py.is_finite()) {
                if run_len == 1 {
                    if let Some(p) = prev {
                        mask.segment(p, p, hw);
                    }
                }
                prev = None;
                run_len = 0;
                continue;
            }
            let p = (px, py);
            if let Some(q) = prev {
                mask.segment(q, p, hw);
            }
            prev = Some(p);
            run_len += 1;
        }
        if run_len == 1 {
            if let Some(p) = prev {
                mask.segment(p, p, hw);
            }
        }
        mask.composite(self, color);
    }

    /// Encodes the canvas as an 8-bit RGBA PNG in memory.
    ///
    /// The encoder settings are fixed, so identical canvases give identical bytes.
    pub fn encode_png(&self) -> Result<Vec<u8>, RenderError> {
        self.encode_png_with_text(&[])
    }

    /// [`Canvas::encode_png`] with text chunks: each `(keyword, text)` as an
    /// international text chunk (`iTXt`, UTF-8, uncompressed) before the image data,
    /// so that an image found later names what made it (`png` crate; read back with
    /// any PNG reader, e.g. `identify -verbose` or Pillow's `Image.text`).
    pub fn encode_png_with_text(&self, text: &[(String, String)]) -> Result<Vec<u8>, RenderError> {
        if self.width == 0 || self.height == 0 {
            return Err(RenderError::EmptyImage {
                width: self.width,
                height: self.height,
            });
        }
        let expected = self.width as usize * self.height as usize * 4;
        if self.rgba.len() != expected {
            return Err(RenderError::BufferSize {
                width: self.width,
                height: self.height,
                expected,
                actual: self.rgba.len(),
            });
        }
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width, self.height);
            enc.set_color(png::ColorType::Rgba);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_compression(png::Compression::Balanced);
            for (k, v) in text {
                enc.add_itxt_chunk(k.clone(), v.clone())?;
            }
            let mut writer = enc.write_header()?;
            writer.write_image_data(&self.rgba)?;
            writer.finish()?;
        }
        Ok(out)
    }

    /// Encodes the canvas as PNG and writes it to `path` atomically: the data
    /// goes to a temporary file in the same directory, which is then renamed
    /// over `path`. On failure the temporary file is removed, so `path` is
    /// either left untouched or holds the complete image. I/O errors name the
    /// path involved.
    pub fn write_png(&self, path: &Path) -> Result<(), RenderError> {
        let bytes = self.encode_png()?;
        write_atomic(path, &bytes)
    }

    /// [`Canvas::write_png`] with text chunks ([`Canvas::encode_png_with_text`]).
    pub fn write_png_with_text(
        &self,
        path: &Path,
        text: &[(String, String)],
    ) -> Result<(), RenderError> {
        let bytes = self.encode_png_with_text(text)?;
        write_atomic(path, &bytes)
    }

    /// Fills the polygon through `points` (pixel coordinates, y down; closed from the
    /// last point back to the first; a marker such as a triangle), clipped to `clip`.
    /// Each pixel is covered by the share of its 4 x 4 sample points inside the polygon
    /// (the even-odd rule), so edges are anti-aliased and the pixels depend on nothing
    /// but the points. A polygon with a non-finite point, or of fewer than 3, is not
    /// drawn.
    pub fn fill_polygon(&mut self, points: &[(f64, f64)], color: [u8; 4], clip: Rect) {
        if points.len() < 3 || points.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
            return;
        }
        let Some((x0, y0, x1, y1)) = finite_bounds(points) else {
            return;
        };
        let at = |v: f64| v.clamp(-1e9, 1e9) as i32;
        let bbox = Rect::new(
            at(x0.floor()),
            at(y0.floor()),
            at(x1.ceil()) - at(x0.floor()) + 1,
            at(y1.ceil()) - at(y0.floor()) + 1,
        );
        let area = intersect(intersect(clip, self.bounds()), bbox);
        const N: u32 = 4;
        for y in area.y as i64..area.bottom() {
            for x in area.x as i64..area.right() {
                let mut hits = 0u32;
                for j in 0..N {
                    for i in 0..N {
                        let sx = x as f64 + (i as f64 + 0.5) / N as f64;
                        let sy = y as f64 + (j as f64 + 0.5) / N as f64;
                        hits += u32::from(inside_polygon(points, (sx, sy)));
                    }
                }
                self.blend_pixel(x, y, color, hits as f32 / (N * N) as f32);
            }
        }
    }

    /// Copies an RGBA8 image `w` x `h` (`rgba`, rows top to bottom) onto the canvas
    /// with its top-left pixel at (`x`, `y`), replacing the pixels (no blending),
    /// clipped to the canvas.
    pub fn blit(&mut self, x: i32, y: i32, w: u32, h: u32, rgba: &[u8]) {
        let (w, h) = (w as i64, h as i64);
        if rgba.len() < (w * h * 4) as usize {
            return;
        }
        for sy in 0..h {
            let cy = y as i64 + sy;
            if cy < 0 || cy >= self.height as i64 {
                continue;
            }
            let sx0 = (-(x as i64)).clamp(0, w);
            let sx1 = (self.width as i64 - x as i64).clamp(0, w);
            if sx1 <= sx0 {
                continue;
            }
            let src = &rgba[((sy * w + sx0) * 4) as usize..((sy * w + sx1) * 4) as usize];
            let d0 = ((cy * self.width as i64 + x as i64 + sx0) * 4) as usize;
            self.rgba[d0..d0 + src.len()].copy_from_slice(src);
        }
    }
}

/// Writes `bytes` to `path` through a temporary sibling file and a rename.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RenderError> {
    let Some(file_name) = path.file_name() else {
        return Err(RenderError::io(
            path,
            io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"),
        ));
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = TMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.{}.tmp", std::process::id(), n));
    let tmp = dir.join(tmp_name);

    let result = (|| -> Result<(), RenderError> {
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| RenderError::io(path, e))?;
        f.write_all(bytes).map_err(|e| RenderError::io(path, e))?;
        f.sync_all().map_err(|e| RenderError::io(path, e))?;
        drop(f);
        fs::rename(&tmp, path).map_err(|e| RenderError::io(path, e))
    })();
    if result.is_err() {
        // Best effort: the temporary file may never have been created.
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// The box `(x0, y0, x1, y1)` of the finite points among `points`; `None` when none is.
fn finite_bounds(points: &[(f64, f64)]) -> Option<(f64, f64, f64, f64)> {
    points
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .fold(None, |b, &(x, y)| {
            Some(b.map_or((x, y, x, y), |(x0, y0, x1, y1)| {
                (
                    f64::min(x0, x),
                    f64::min(y0, y),
                    f64::max(x1, x),
                    f64::max(y1, y),
                )
            }))
        })
}

/// Whether `(sx, sy)` lies inside the polygon through `points` (closed from the last
/// point to the first) by the even-odd rule: a ray to the right crosses its edges an
/// odd number of times ([`Canvas::fill_polygon`]'s samples).
pub(crate) fn inside_polygon(points: &[(f64, f64)], (sx, sy): (f64, f64)) -> bool {
    let mut odd = false;
    let mut j = points.len().wrapping_sub(1);
    for (i, &(xi, yi)) in points.iter().enumerate() {
        let (xj, yj) = points[j];
        if (yi > sy) != (yj > sy) && sx < xi + (sy - yi) / (yj - yi) * (xj - xi) {
            odd = !odd;
        }
        j = i;
    }
    odd
}

fn intersect(a: Rect, b: Rect) -> Rect {
    let x0 = (a.x as i64).max(b.x as i64);
    let y0 = (a.y as i64).max(b.y as i64);
    let x1 = a.right().min(b.right());
    let y1 = a.bottom().min(b.bottom());
    Rect::new(
        x0 as i32,
        y0 as i32,
        (x1 - x0).max(0) as i32,
        (y1 - y0).max(0) as i32,
    )
}

/// Per-pixel coverage for one stroke, combined with `max` so that
/// overlapping segments do not darken joints.
struct Mask {
    rect: Rect,
    cov: Vec<f32>,
}

impl Mask {
    fn new(rect: Rect) -> Self {
        Mask {
            rect,
            cov: vec![0.0; rect.w as usize * rect.h as usize],
        }
    }

    fn put(&mut self, x: i64, y: i64, c: f32) {
        let lx = x - self.rect.x as i64;
        let ly = y - self.rect.y as i64;
        if lx < 0 || ly < 0 || lx >= self.rect.w as i64 || ly >= self.rect.h as i64 {
            return;
        }
        let i = ly as usize * self.rect.w as usize + lx as usize;
        if c > self.cov[i] {
            self.cov[i] = c;
        }
    }

    /// Adds a segment of half-width `hw` from `a` to `b` (a dot when equal).
    fn segment(&mut self, a: (f64, f64), b: (f64, f64), hw: f64) {
        // Reach of the anti-aliased edge from the centre line.
        let r = hw + 0.5;
        let margin = r + 2.0;
        let lo = (self.rect.x as f64 - margin, self.rect.y as f64 - margin);
        let hi = (
            self.rect.right() as f64 + margin,
            self.rect.bottom() as f64 + margin,
        );
        let Some((a, b)) = clip_segment(a, b, lo, hi) else {
            return;
        };
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let x_major = dx.abs() >= dy.abs();
        // Work in (u, v) where u is the major axis.
        let (a_u, a_v, b_u, b_v) = if x_major {
            (a.0, a.1, b.0, b.1)
        } else {
            (a.1, a.0, b.1, b.0)
        };
        let (u0, u1) = if a_u <= b_u { (a_u, b_u) } else { (b_u, a_u) };
        let du = b_u - a_u;
        let slope = if du != 0.0 { (b_v - a_v) / du } else { 0.0 };
        let ext = r * (1.0 + slope * slope).sqrt() + 1.0;
        let len2 = dx * dx + dy * dy;
        let ui0 = (u0 - r - 1.0).floor() as i64;
        let ui1 = (u1 + r + 1.0).ceil() as i64;
        for ui in ui0..=ui1 {
            let uc = ui as f64 + 0.5;
            let v_line = a_v + (uc.clamp(u0, u1) - a_u) * slope;
            let vi0 = (v_line - ext).floor() as i64;
            let vi1 = (v_line + ext).ceil() as i64;
            for vi in vi0..=vi1 {
                let vc = vi as f64 + 0.5;
                let (px, py) = if x_major { (uc, vc) } else { (vc, uc) };
                let t = if len2 > 0.0 {
                    (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let qx = a.0 + t * dx - px;
                let qy = a.1 + t * dy - py;
                let d = (qx * qx + qy * qy).sqrt();
                let c = (r - d).clamp(0.0, 1.0) as f32;
                if c > 0.0 {
                    let (x, y) = if x_major { (ui, vi) } else { (vi, ui) };
                    self.put(x, y, c);
                }
            }
        }
    }

    fn composite(&self, canvas: &mut Canvas, color: [u8; 4]) {
        let w = self.rect.w as usize;
        for (i, &c) in self.cov.iter().enumerate() {
            if c > 0.0 {
                let x = self.rect.x as i64 + (i % w) as i64;
                let y = self.rect.y as i64 + (i / w) as i64;
                canvas.blend_pixel(x, y, color, c);
            }
        }
    }
}

/// Cohen-Sutherland clipping of segment `a`-`b` to the box `lo`..`hi`.
///
/// Each clipped endpoint is computed from the slope, so a segment with a
/// far-away endpoint (even around 1e300) still clips accurately when the
/// slope itself is well defined.
fn clip_segment(
    mut a: (f64, f64),
    mut b: (f64, f64),
    lo: (f64, f64),
    hi: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let code = |p: (f64, f64)| -> u8 {
        u8::from(p.0 < lo.0)
            | u8::from(p.0 > hi.0) << 1
            | u8::from(p.1 < lo.1) << 2
            | u8::from(p.1 > hi.1) << 3
    };
    let finite = |p: (f64, f64)| p.0.is_finite() && p.1.is_finite();
    for _ in 0..8 {
        if !(finite(a) && finite(b)) {
            return None;
        }
        let (ca, cb) = (code(a), code(b));
        if ca | cb == 0 {
            return Some((a, b));
        }
        if ca & cb != 0 {
            return None;
        }
        let (out, other, c) = if ca != 0 { (a, b, ca) } else { (b, a, cb) };
        let moved = if c & 0b0011 != 0 {
            let x = if c & 1 != 0 { lo.0 } else { hi.0 };
            let slope = (other.1 - out.1) / (other.0 - out.0);
            (x, out.1 + slope * (x - out.0))
        } else {
            let y = if c & 4 != 0 { lo.1 } else { hi.1 };
            let slope = (other.0 - out.0) / (other.1 - out.1);
            (out.0 + slope * (y - out.1), y)
        };
        if ca != 0 {
            a = moved;
        } else {
            b = moved;
        }
    }
    // Rounding kept an endpoint marginally outside; pin both into the box.
    let pin = |p: (f64, f64)| (p.0.clamp(lo.0, hi.0), p.1.clamp(lo.1, hi.1));
    (finite(a) && finite(b)).then(|| (pin(a), pin(b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: [u8; 4] = [255, 255, 255, 255];
    const RED: [u8; 4] = [200, 0, 0, 255];

    fn tmp_dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("railsweep-render-{}-{}", name, std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    /// Regression (the 68 s map): the stroke's mask spans the line's bounding box, not
    /// the canvas. Lines of every width, dots, breaks, lines leaving the canvas and a
    /// clip box draw exactly the pixels of a canvas-sized mask; fresh random lines,
    /// seed printed.
    #[test]
    fn a_line_s_bounding_box_mask_draws_the_pixels_of_a_canvas_sized_one() {
        let seed = crate::consistency::fresh_seed();
        println!("seed {seed}");
        let mut rng = crate::consistency::SplitMix64(seed);
        for case in 0..200 {
            let width = [0.5, 1.0, 1.5, 2.1, 5.0, 17.0][case % 6];
            let n = 1 + (rng.next_u64() % 6) as usize;
            let points: Vec<(f64, f64)> = (0..n)
                .map(|_| {
                    if rng.unit() < 0.1 {
                        (f64::NAN, 0.0)
                    } else {
                        (rng.uniform(-20.0, 140.0), rng.uniform(-20.0, 110.0))
                    }
                })
                .collect();
            let clip = if case % 3 == 0 {
                Rect::new(10, 5, 90, 70)
            } else {
                Rect::new(0, 0, 120, 90)
            };
            let mut a = Canvas::new(120, 90, WHITE);
            a.draw_polyline(&points, width, RED, clip);
            let mut b = Canvas::new(120, 90, WHITE);
            let hw = (width / 2.0).min(64.0);
            b.stroke_in(&points, hw, RED, intersect(clip, b.bounds()));
            assert!(
                a.rgba == b.rgba,
                "seed {seed}, case {case}: width {width}, points {points:?}"
            );
        }
    }

    /// A filled polygon covers each pixel by its area inside: a triangle's pixels sum
    /// to its area (within the rounding of their coverage to 8 bits), a square on
    /// pixel edges fills whole pixels and nothing around them, and the apex pointing up
    /// is at the top (a flipped `y` would put the wide base there).
    #[test]
    fn a_filled_polygon_covers_each_pixel_by_its_area_inside() {
        let mut c = Canvas::new(40, 40, [0, 0, 0, 0]);
        let full = Rect::new(0, 0, 40, 40);
        c.fill_polygon(
            &[(10.0, 10.0), (20.0, 10.0), (20.0, 20.0), (10.0, 20.0)],
            RED,
            full,
        );
        for y in 0..40 {
            for x in 0..40 {
                let inside = (10..20).contains(&x) && (10..20).contains(&y);
                assert_eq!(c.pixel(x, y)[3], if inside { 255 } else { 0 }, "({x}, {y})");
            }
        }
        // An upward triangle, apex (20, 4), base y = 24 from x = 10 to 30: area 200.
        let mut c = Canvas::new(40, 40, [0, 0, 0, 0]);
        c.fill_polygon(&[(20.0, 4.0), (30.0, 24.0), (10.0, 24.0)], RED, full);
        let area: f64 = c.rgba.chunks(4).map(|p| p[3] as f64 / 255.0).sum();
        // Measured: 200 exactly (the samples are symmetric about the edges); the bound
        // is the u8 rounding of the ~250 edge pixels' coverage (1/510 each).
        assert!((area - 200.0).abs() < 0.5, "covered {area} px, area 200");
        let row = |y: u32| (0..40).filter(|&x| c.pixel(x, y)[3] > 128).count();
        assert!(
            row(6) < 4 && row(22) > 16,
            "rows 6: {}, 22: {}",
            row(6),
            row(22)
        );
        assert_eq!(
            row(2) + row(26),
            0,
            "nothing above the apex or below the base"
        );
        // Clipped, and a non-finite point draws nothing.
        let mut d = Canvas::new(40, 40, [0, 0, 0, 0]);
        d.fill_polygon(
            &[(20.0, 4.0), (30.0, 24.0), (10.0, 24.0)],
            RED,
            Rect::new(0, 0, 20, 40),
        );
        assert!((20..40).all(|x| (0..40).all(|y| d.pixel(x, y)[3] == 0)));
        assert!((0..20).all(|x| (0..40).all(|y| d.pixel(x, y) == c.pixel(x, y))));
        let mut e = Canvas::new(40, 40, [0, 0, 0, 0]);
        e.fill_polygon(&[(20.0, f64::NAN), (30.0, 24.0), (10.0, 24.0)], RED, full);
        assert!(e.rgba.iter().all(|&b| b == 0));
    }

    #[test]
    fn png_round_trip_size_and_pixels() {
        let mut c = Canvas::new(37, 21, WHITE);
        c.set_pixel(5, 7, RED);
        let bytes = c.encode_png().unwrap();
        let dec = png::Decoder::new(io::Cursor::new(&bytes));
        let mut reader = dec.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (37, 21));
        assert_eq!(info.color_type, png::ColorType::Rgba);
        assert_eq!(&buf[..info.buffer_size()], &c.rgba[..]);
    }

    #[test]
    fn write_png_to_file_and_no_leftovers() {
        let d = tmp_dir("write");
        let p = d.join("out.png");
        Canvas::new(4, 3, WHITE).write_png(&p).unwrap();
        let bytes = fs::read(&p).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        let names: Vec<_> = fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out.png")]);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn unwritable_path_error_names_path() {
        let p = std::env::temp_dir()
            .join("railsweep-definitely-missing-dir-8c1f")
            .join("sub")
            .join("plot.png");
        let err = Canvas::new(2, 2, WHITE).write_png(&p).unwrap_err();
        assert!(matches!(err, RenderError::Io { .. }));
        let msg = err.to_string();
        assert!(msg.contains(&p.display().to_string()), "message: {msg}");
    }

    #[test]
    fn failed_rename_leaves_no_temp_file() {
        // The target is an existing non-empty directory, so the final rename fails.
        let d = tmp_dir("rename");
        let target = d.join("busy.png");
        fs::create_dir_all(target.join("x")).unwrap();
        let err = Canvas::new(2, 2, WHITE).write_png(&target).unwrap_err();
        assert!(err.to_string().contains("busy.png"));
        let mut names: Vec<_> = fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        assert_eq!(names, vec![std::ffi::OsString::from("busy.png")]);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn empty_canvas_is_an_error_not_a_panic() {
        assert!(matches!(
            Canvas::new(0, 5, WHITE).encode_png(),
            Err(RenderError::EmptyImage { .. })
        ));
        let mut c = Canvas::new(3, 3, WHITE);
        c.rgba.pop();
        assert!(matches!(
            c.encode_png(),
            Err(RenderError::BufferSize { .. })
        ));
    }

    #[test]
    fn polyline_is_two_pixels_wide_and_breaks_on_nan() {
        let mut c = Canvas::new(60, 20, WHITE);
        let pts = [
            (2.0, 10.0),
            (20.0, 10.0),
            (f64::NAN, 10.0),
            (40.0, 10.0),
            (58.0, 10.0),
        ];
        c.draw_polyline(&pts, 2.0, RED, c.bounds());
        // Centre line y = 10 lies on the boundary between rows 9 and 10.
        assert_eq!(c.pixel(10, 9), RED);
        assert_eq!(c.pixel(10, 10), RED);
        assert_eq!(c.pixel(10, 7), WHITE);
        assert_eq!(c.pixel(10, 12), WHITE);
        // Gap between x = 20 and x = 40.
        assert_eq!(c.pixel(30, 9), WHITE);
        assert_eq!(c.pixel(30, 10), WHITE);
        assert_eq!(c.pixel(50, 10), RED);
    }

    #[test]
    fn polyline_clipping_and_extreme_coordinates() {
        let mut c = Canvas::new(20, 20, WHITE);
        let clip = Rect::new(5, 5, 10, 10);
        c.draw_polyline(
            &[(-1e300, 10.0), (1e300, 10.0), (f64::INFINITY, 0.0)],
            2.0,
            RED,
            clip,
        );
        assert_eq!(c.pixel(2, 10), WHITE);
        assert_eq!(c.pixel(10, 10), RED);
        assert_eq!(c.pixel(17, 10), WHITE);
    }

    #[test]
    fn text_draws_inside_its_box() {
        let mut c = Canvas::new(60, 24, WHITE);
        c.draw_text(2, 2, "Ab", 1, RED);
        let w = Canvas::text_width("Ab", 1);
        let mut inked = 0;
        for y in 0..24 {
            for x in 0..60 {
                if c.pixel(x, y) != WHITE {
                    assert!(
                        (2..2 + w as u32 + 1).contains(&x)
                            && (2..2 + GLYPH_SIZE as u32).contains(&y),
                        "ink at ({x}, {y}) outside the {w} x {GLYPH_SIZE} box"
                    );
                    inked += 1;
                }
            }
        }
        assert!(inked > 10);
        assert!(Canvas::text_width("Ab", 2) > w);
        // Off-canvas and non-ASCII text must not panic.
        c.draw_text(-100, -100, "zz\u{e9}\u{1F600}", 3, RED);
        c.draw_text_vertical(35, 5, "vertical text", RED);
    }
}
