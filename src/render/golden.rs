//! Golden-image checks (tests only): a rendering against a PNG in `tests/golden/`, up
//! to a layout tolerance.
//!
//! A pixel passes where some pixel of the golden image within 1 px of it (its 3 × 3
//! neighbourhood) has each channel within [`CHANNEL_TOLERANCE`] of it; the image passes
//! when at most 1 pixel in [`BAD_PIXELS_PER`] fails. That lets anti-aliasing and a text
//! baseline move by a pixel (a rasteriser's rounding), and fails on anything a reader
//! would see: a colour that changed, a line, a label or a tick that moved or vanished.
//! `RAILSWEEP_UPDATE_GOLDEN=1` rewrites the file instead (look at it before
//! committing).

use super::Canvas;
use std::path::{Path, PathBuf};

/// The most a channel may differ from the golden pixel it is matched with [levels].
pub const CHANNEL_TOLERANCE: u8 = 24;
/// At most one pixel in this many may match no pixel of its neighbourhood (0.05 %:
/// 128 pixels of a 640 × 400 image, less than one word of a legend, whose change
/// from `diverged` to `linear failed` moves 870).
pub const BAD_PIXELS_PER: usize = 2000;

/// The path of golden image `name` (`tests/golden/<name>`).
pub fn path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

/// How a rendering compares with its golden image.
#[derive(Debug)]
pub struct Comparison {
    /// Pixels no pixel of whose neighbourhood in the golden image is close.
    pub bad: usize,
    /// The most [`Comparison::bad`] may be.
    pub limit: usize,
    /// The largest difference of a channel from the golden pixel at the same place.
    pub worst: u8,
    /// The first bad pixel: (x, y, rendered, golden).
    pub first_bad: Option<(i64, i64, [u8; 4], [u8; 4])>,
}

/// Compares `got` with the RGBA pixels `want` of an image of the same size.
pub fn compare(got: &Canvas, want: &[u8]) -> Comparison {
    assert_eq!(got.rgba.len(), want.len(), "the images differ in size");
    let (w, h) = (got.width as i64, got.height as i64);
    let at = |img: &[u8], x: i64, y: i64| -> [u8; 4] {
        let i = ((y * w + x) * 4) as usize;
        [img[i], img[i + 1], img[i + 2], img[i + 3]]
    };
    let close = |a: [u8; 4], b: [u8; 4]| {
        a.iter()
            .zip(&b)
            .all(|(p, q)| p.abs_diff(*q) <= CHANNEL_TOLERANCE)
    };
    let mut bad = 0usize;
    let mut first_bad = None;
    for y in 0..h {
        for x in 0..w {
            let g = at(&got.rgba, x, y);
            let near = (-1..=1).any(|dy: i64| {
                (-1..=1).any(|dx: i64| {
                    let (xx, yy) = (x + dx, y + dy);
                    (0..w).contains(&xx) && (0..h).contains(&yy) && close(g, at(want, xx, yy))
                })
            });
            if !near {
                bad += 1;
                first_bad.get_or_insert((x, y, g, at(want, x, y)));
            }
        }
    }
    let worst = got
        .rgba
        .iter()
        .zip(want)
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap_or(0);
    Comparison {
        bad,
        limit: (w * h) as usize / BAD_PIXELS_PER,
        worst,
        first_bad,
    }
}

/// Reads the RGBA pixels and size of the PNG at `path`.
pub fn read(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (RAILSWEEP_UPDATE_GOLDEN=1 writes it)",
            path.display()
        )
    }));
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(
        info.color_type,
        png::ColorType::Rgba,
        "{}: not RGBA",
        path.display()
    );
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Panics unless `got` matches golden image `name` up to the layout tolerance; prints
/// the measured margin (`--nocapture`). With `RAILSWEEP_UPDATE_GOLDEN` set, writes
/// `got` as the golden image first.
pub fn check(got: &Canvas, name: &str) {
    let path = path(name);
    if std::env::var_os("RAILSWEEP_UPDATE_GOLDEN").is_some() {
        got.write_png(&path).unwrap();
    }
    let (w, h, want) = read(&path);
    assert_eq!(
        (w, h),
        (got.width, got.height),
        "{}: size differs",
        path.display()
    );
    let c = compare(got, &want);
    eprintln!(
        "golden {name}: {} pixels beyond the layout tolerance (limit {}); largest channel difference {}",
        c.bad, c.limit, c.worst
    );
    assert!(
        c.bad <= c.limit,
        "{} pixels (limit {}) differ from {} beyond the layout tolerance; first: {:?}",
        c.bad,
        c.limit,
        path.display(),
        c.first_bad
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tolerance lets a pixel's match lie one pixel away, and no further, across
    /// and down: a shift of one pixel passes, a shift of two fails, and a changed
    /// colour fails.
    #[test]
    fn a_one_pixel_shift_passes_and_a_moved_or_recoloured_line_fails() {
        // A line 3 px wide, upright at x0 (`across`) or level at y = x0.
        let picture = |x0: u32, color: [u8; 4], across: bool| {
            let mut c = Canvas::new(60, 60, [255, 255, 255, 255]);
            for a in 0..60 {
                for b in x0..x0 + 3 {
                    let (x, y) = if across { (b, a) } else { (a, b) };
                    let i = ((y * 60 + x) * 4) as usize;
                    c.rgba[i..i + 4].copy_from_slice(&color);
                }
            }
            c
        };
        let black = [0, 0, 0, 255];
        for across in [true, false] {
            let want = picture(20, black, across).rgba;
            assert_eq!(compare(&picture(20, black, across), &want).bad, 0);
            assert_eq!(compare(&picture(21, black, across), &want).bad, 0);
            // Two pixels over: the new line's far side (black beside no black) and the
            // old line's middle (white amid black) find no match, 60 px each, beyond
            // the limit of 1 for 3,600 pixels.
            let moved = compare(&picture(22, black, across), &want);
            assert_eq!((moved.bad, moved.limit), (120, 1), "across: {across}");
            let recoloured = compare(&picture(20, [0, 0, 60, 255], across), &want);
            assert_eq!(recoloured.bad, 180);
            assert_eq!(recoloured.worst, 60);
        }
    }
}
