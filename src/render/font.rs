//! Text through a real font rasteriser: DejaVu Sans, embedded, drawn by `ab_glyph`.
//!
//! DejaVu Sans (version 2.37, `assets/fonts/DejaVuSans.ttf`, from Debian's
//! `fonts-dejavu-core`) is the Bitstream Vera derivative matplotlib also ships as its
//! default font; its licence (`assets/fonts/LICENSE-DejaVu.txt`: the Bitstream Vera
//! licence, DejaVu changes public domain) allows embedding and redistribution.
//!
//! Text is laid out in *line boxes*: a line at size step `s` is [`line_height`]`(s)`
//! pixels high, from the font's ascender to its descender, so that layout code can
//! stack lines without knowing the font. Glyphs are placed at whole-pixel pen
//! positions along the baseline (advance widths and kerning rounded per glyph), which
//! keeps text crisp and makes [`text_width`] exact: the pixels drawn never extend past
//! it by more than a glyph's overhang. Coverage from the rasteriser (0 to 1, by
//! exact area) is blended with [`Canvas::blend_pixel`]: the same pixels on every
//! machine (the rasteriser is plain `f32` arithmetic).
//!
//! Subscripts: `_{…}` sets its contents as a subscript (`V_{A}` for V with A below:
//! [`SUB_SIZE`] of the size, the baseline [`SUB_DROP`] of the line lower), as
//! matplotlib's mathtext sets `$V_A$`; everywhere text is measured or drawn, so a
//! label's width is its width as drawn. Only the braces mark one: a bare `_` is a
//! character (sweep names have them, and no braces). [`plain`] gives the text for
//! where no font draws it (PNG text chunks, HTML captions): `V_A`.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};

use super::raster::Canvas;

/// The embedded font file.
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Line-box height of body text (size step 1) [px]: ascender to descender. 16 px is
/// an em of 13.7 px, matplotlib's default 10 pt at 100 dpi.
pub const BODY_LINE: i32 = 16;

/// Line-box height of titles (size step 2 and above) [px]: 1.3 x body text, as
/// matplotlib's `large` title size.
pub const TITLE_LINE: i32 = 21;

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| {
        FontRef::try_from_slice(FONT_BYTES).expect("the embedded DejaVu Sans parses")
    })
}

/// Height of a line box at size step `scale` (1 = body text, 2 or more = title) [px].
pub fn line_height(scale: u32) -> i32 {
    if scale <= 1 {
        BODY_LINE
    } else {
        TITLE_LINE
    }
}

/// A subscript's size, as a fraction of its text's (mathtext's subscripts: 0.7).
pub const SUB_SIZE: f32 = 0.7;

/// How far a subscript's baseline sits below its text's, as a fraction of the line box
/// (1.6 px, rounded to 2, in a 16 px line: within the descender, so a subscript never
/// leaves its line box).
pub const SUB_DROP: f32 = 0.1;

/// The font scale whose ascender-to-descender height is `line` pixels (ab_glyph's
/// `PxScale` is exactly that height).
fn px_scale(scale: u32) -> PxScale {
    PxScale::from(line_height(scale) as f32)
}

/// The scale of a glyph, a subscript's smaller.
fn glyph_scale(scale: u32, sub: bool) -> PxScale {
    let s = px_scale(scale);
    if sub {
        PxScale::from(s.y * SUB_SIZE)
    } else {
        s
    }
}

/// The characters of `text`, each with whether it is set as a subscript (`_{…}`: the
/// marks themselves are not characters of the text; an unclosed `_{` is text).
fn runs(text: &str) -> Vec<(char, bool)> {
    let mut out = Vec::with_capacity(text.len());
    let mut rest = text;
    while !rest.is_empty() {
        if let Some(after) = rest.strip_prefix("_{") {
            if let Some(end) = after.find('}') {
                out.extend(after[..end].chars().map(|c| (c, true)));
                rest = &after[end + 1..];
                continue;
            }
        }
        let c = rest.chars().next().expect("not empty");
        out.push((c, false));
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// `text` for where no font draws it: a subscript as `_` and its contents (`V_{A}` is
/// `V_A`, `|ω_{L} − ω_{R}|` is `|ω_L − ω_R|`).
pub fn plain(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut sub = false;
    for (c, s) in runs(text) {
        if s && !sub {
            out.push('_');
        }
        sub = s;
        out.push(c);
    }
    out
}

/// One glyph as laid out: its pen position (whole pixels from the start of the line)
/// and whether it is a subscript.
#[derive(Clone, Copy)]
struct Placed {
    id: ab_glyph::GlyphId,
    pen: i32,
    sub: bool,
}

/// The glyphs of `text` as placed, and the total advance [px]. Kerning applies
/// between neighbours of one size.
fn layout(text: &str, scale: u32) -> (Vec<Placed>, i32) {
    let (f, fs) = (
        font().as_scaled(glyph_scale(scale, false)),
        font().as_scaled(glyph_scale(scale, true)),
    );
    let mut out = Vec::with_capacity(text.len());
    let mut pen = 0.0f32;
    let mut prev: Option<(ab_glyph::GlyphId, bool)> = None;
    for (ch, sub) in runs(text) {
        let ch = if ch.is_control() { ' ' } else { ch };
        let g = if sub { &fs } else { &f };
        let id = g.glyph_id(ch);
        if let Some((p, psub)) = prev {
            if psub == sub {
                pen += g.kern(p, id);
            }
        }
        out.push(Placed {
            id,
            pen: pen.round() as i32,
            sub,
        });
        pen += g.h_advance(id);
        prev = Some((id, sub));
    }
    (out, pen.round() as i32)
}

/// The baseline of a glyph [px below the top of its line box].
fn baseline(scale: u32, sub: bool) -> f32 {
    let ascent = font().as_scaled(px_scale(scale)).ascent().round();
    if sub {
        ascent + (SUB_DROP * line_height(scale) as f32).round()
    } else {
        ascent
    }
}

/// Whether the embedded font has a glyph for every character of `text` (a missing one
/// would be drawn as the font's empty box); a subscript's marks are not characters.
pub fn covers(text: &str) -> bool {
    runs(text)
        .into_iter()
        .all(|(ch, _)| ch.is_control() || font().glyph_id(ch).0 != 0)
}

/// Width of `text` at size step `scale` [px]: its advance along the baseline.
pub fn text_width(text: &str, scale: u32) -> i32 {
    layout(text, scale).1
}

/// Calls `plot(dx, dy, coverage)` for every covered pixel of `text` drawn with the top
/// of its line box at `dy = 0` and its pen starting at `dx = 0`.
fn rasterise(text: &str, scale: u32, mut plot: impl FnMut(i32, i32, f32)) {
    let (glyphs, _) = layout(text, scale);
    for Placed { id, pen, sub } in glyphs {
        let s = glyph_scale(scale, sub);
        let at = ab_glyph::point(pen as f32, baseline(scale, sub));
        let g = id.with_scale_and_position(s, at);
        if let Some(outline) = font().outline_glyph(g) {
            let b = outline.px_bounds();
            let (x0, y0) = (b.min.x as i32, b.min.y as i32);
            outline.draw(|x, y, c| {
                if c > 0.0 {
                    plot(x0 + x as i32, y0 + y as i32, c.min(1.0));
                }
            });
        }
    }
}

/// Draws `text` horizontally, the top-left corner of its line box at (`x`, `y`).
pub fn draw_text(canvas: &mut Canvas, x: i32, y: i32, text: &str, scale: u32, color: [u8; 4]) {
    rasterise(text, scale, |dx, dy, c| {
        canvas.blend_pixel(x as i64 + dx as i64, y as i64 + dy as i64, color, c)
    });
}

/// Draws `text` rotated 90 degrees counter-clockwise (reading bottom to top): the line
/// box occupies columns `x .. x + line_height(scale)`, and the text starts at row `y`
/// and runs upwards.
pub fn draw_text_vertical(
    canvas: &mut Canvas,
    x: i32,
    y: i32,
    text: &str,
    scale: u32,
    color: [u8; 4],
) {
    // Text right (+dx) is canvas up, text down (+dy) is canvas right.
    rasterise(text, scale, |dx, dy, c| {
        canvas.blend_pixel(x as i64 + dy as i64, y as i64 - dx as i64, color, c)
    });
}

/// Draws `text` turned by `angle` [rad] about the centre of its line box, that centre
/// at `centre` (canvas coordinates, y down: a positive angle turns the text clockwise
/// as seen). The glyph outlines are turned, then rasterised (exact area coverage, as
/// [`draw_text`]), not a turned bitmap of the text: turned text stays as sharp as
/// straight text. At angle 0, with the box's corner on whole pixels, it is
/// [`draw_text`] within a level of rounding (the same curves, shifted by whole pixels).
pub fn draw_text_rotated(
    canvas: &mut Canvas,
    centre: (f64, f64),
    angle: f64,
    text: &str,
    scale: u32,
    color: [u8; 4],
) {
    use ab_glyph::OutlineCurve;
    let (glyphs, width) = layout(text, scale);
    let (cx, cy) = (width as f64 / 2.0, line_height(scale) as f64 / 2.0);
    let (sin, cos) = angle.sin_cos();
    for Placed { id, pen, sub } in glyphs {
        let Some(outline) = font().outline(id) else {
            continue;
        };
        let f = font().as_scaled(glyph_scale(scale, sub));
        let (hs, vs) = (f.h_scale_factor() as f64, f.v_scale_factor() as f64);
        let ascent = baseline(scale, sub) as f64;
        // Font units (y up) -> the line box (y down, origin at its centre) -> canvas.
        let to_canvas = |p: &ab_glyph::Point| {
            let u = pen as f64 + p.x as f64 * hs - cx;
            let v = ascent - p.y as f64 * vs - cy;
            (centre.0 + cos * u - sin * v, centre.1 + sin * u + cos * v)
        };
        let curves: Vec<Vec<(f64, f64)>> = outline
            .curves
            .iter()
            .map(|c| match c {
                OutlineCurve::Line(a, b) => vec![to_canvas(a), to_canvas(b)],
                OutlineCurve::Quad(a, b, c) => vec![to_canvas(a), to_canvas(b), to_canvas(c)],
                OutlineCurve::Cubic(a, b, c, d) => {
                    vec![to_canvas(a), to_canvas(b), to_canvas(c), to_canvas(d)]
                }
            })
            .collect();
        // The control points bound the curves.
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in curves.iter().flatten() {
            (x0, y0, x1, y1) = (x0.min(p.0), y0.min(p.1), x1.max(p.0), y1.max(p.1));
        }
        if !(x0 <= x1 && y0 <= y1) {
            continue;
        }
        let (x0, y0) = (x0.floor(), y0.floor());
        let (w, h) = ((x1 - x0).ceil() as usize + 1, (y1 - y0).ceil() as usize + 1);
        let mut r = ab_glyph_rasterizer::Rasterizer::new(w, h);
        let at = |p: (f64, f64)| ab_glyph::point((p.0 - x0) as f32, (p.1 - y0) as f32);
        for c in &curves {
            match *c.as_slice() {
                [a, b] => r.draw_line(at(a), at(b)),
                [a, b, c] => r.draw_quad(at(a), at(b), at(c)),
                [a, b, c, d] => r.draw_cubic(at(a), at(b), at(c), at(d)),
                _ => unreachable!("curves have 2 to 4 points"),
            }
        }
        r.for_each_pixel_2d(|x, y, c| {
            if c > 0.0 {
                canvas.blend_pixel(
                    x0 as i64 + x as i64,
                    y0 as i64 + y as i64,
                    color,
                    c.min(1.0),
                );
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: [u8; 4] = [255, 255, 255, 255];
    const BLACK: [u8; 4] = [0, 0, 0, 255];

    /// Bounding box (x0, y0, x1, y1), inclusive, of the non-white pixels.
    fn ink(c: &Canvas) -> Option<(u32, u32, u32, u32)> {
        let mut b: Option<(u32, u32, u32, u32)> = None;
        for y in 0..c.height {
            for x in 0..c.width {
                if c.pixel(x, y) != WHITE {
                    b = Some(match b {
                        None => (x, y, x, y),
                        Some((a, b0, c0, d)) => (a.min(x), b0.min(y), c0.max(x), d.max(y)),
                    });
                }
            }
        }
        b
    }

    /// The largest difference of any channel of any pixel of two same-size canvases.
    fn worst_difference(a: &Canvas, b: &Canvas) -> u8 {
        a.rgba
            .iter()
            .zip(&b.rgba)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0)
    }

    #[test]
    fn capital_h_has_the_font_metrics() {
        // DejaVu Sans: cap height 1493 / 2048 em, ascender 1901, descender -483; a
        // 16 px line box is 16 / (1901 + 483) * 2048 = 13.74 px per em, so the cap
        // height is 10.0 px, its top 1901 - 1493 = 408 units (2.7 px) below the top.
        let mut c = Canvas::new(40, 20, WHITE);
        draw_text(&mut c, 5, 0, "H", 1, BLACK);
        let (x0, y0, x1, y1) = ink(&c).unwrap();
        let h = y1 - y0 + 1;
        assert!((10..=11).contains(&h), "cap height {h} px");
        assert!((2..=3).contains(&y0), "cap top at row {y0}");
        // H is 1540 units wide (advance 1540, side bearings 201): stems 9.0 px apart.
        let w = x1 - x0 + 1;
        assert!((7..=9).contains(&w), "H ink width {w} px");
        assert!(x0 >= 5, "ink starts at the pen");
    }

    /// `_{…}` sets a subscript: smaller, its ink lower than the text's baseline and
    /// inside the line box, its width what [`text_width`] says; the marks are neither
    /// drawn nor needed in the font; a bare `_` and an unclosed `_{` are text.
    #[test]
    fn subscripts_are_set_smaller_and_lower() {
        assert_eq!(plain("V_{A}"), "V_A");
        assert_eq!(plain("|ω_{L} − ω_{R}|"), "|ω_L − ω_R|");
        assert_eq!(plain("run_1: V_{AB}x"), "run_1: V_ABx");
        assert_eq!(plain("a_{b"), "a_{b");
        assert_eq!(runs("V_{A}"), [('V', false), ('A', true)]);
        assert!(covers("V_{A}"));
        let (v, sub, base) = (
            text_width("V", 1),
            text_width("V_{A}", 1),
            text_width("VA", 1),
        );
        assert!(sub > v && sub < base, "V {v}, V_A {sub}, VA {base} px");
        assert_eq!(
            text_width("x_{y}", 1),
            text_width("x", 1) + text_width("_{y}", 1)
        );
        // The capital A alone and as a subscript: smaller, and its foot lower.
        let mut a = Canvas::new(40, 20, WHITE);
        draw_text(&mut a, 0, 0, "A", 1, BLACK);
        let mut s = Canvas::new(40, 20, WHITE);
        draw_text(&mut s, 0, 0, "_{A}", 1, BLACK);
        let ((_, ay0, ax1, ay1), (_, sy0, sx1, sy1)) = (ink(&a).unwrap(), ink(&s).unwrap());
        assert!(sy1 - sy0 < ay1 - ay0 && sx1 < ax1, "smaller");
        assert!(
            sy1 > ay1 && sy1 < BODY_LINE as u32,
            "lower, in the line box: {sy1} vs {ay1}"
        );
        // Rotated text sets it the same: at angle 0 within a level of draw_text.
        let mut r = Canvas::new(40, 20, WHITE);
        let w = text_width("V_{A}", 1) as f64;
        let centre = (5.0 + w / 2.0, 2.0 + BODY_LINE as f64 / 2.0);
        draw_text_rotated(&mut r, centre, 0.0, "V_{A}", 1, BLACK);
        let mut t = Canvas::new(40, 20, WHITE);
        draw_text(&mut t, 5, 2, "V_{A}", 1, BLACK);
        let worst = worst_difference(&r, &t);
        eprintln!("V_A turned by 0 against straight: {worst} levels");
        assert!(worst <= 1, "rotated at 0 differs by {worst} levels");
        // The marks are not drawn: `_{A}` has no underscore's ink below the A.
        let mut u = Canvas::new(40, 20, WHITE);
        draw_text(&mut u, 0, 0, "_A", 1, BLACK);
        assert_ne!(ink(&u), ink(&s));
    }

    #[test]
    fn width_is_the_advance_and_grows_with_the_text() {
        // DejaVu Sans advances: 'i' 569, 'W' 2025 units: W is the wider glyph.
        assert!(text_width("W", 1) > 2 * text_width("i", 1));
        assert_eq!(text_width("", 1), 0);
        let ab = text_width("ab", 1);
        assert_eq!(ab, text_width("a", 1) + text_width("b", 1));
        // A title is wider than body text.
        assert!(text_width("Critical speed", 2) > text_width("Critical speed", 1));
        // The ink of a string stays within its advance (plus a pixel of overhang).
        let mut c = Canvas::new(200, 20, WHITE);
        draw_text(&mut c, 0, 0, "critical speed [km/h]", 1, BLACK);
        let (_, _, x1, y1) = ink(&c).unwrap();
        assert!(x1 as i32 <= text_width("critical speed [km/h]", 1));
        assert!((y1 as i32) < BODY_LINE, "descenders inside the line box");
    }

    #[test]
    fn glyphs_are_anti_aliased() {
        let mut c = Canvas::new(40, 20, WHITE);
        draw_text(&mut c, 2, 0, "O", 1, BLACK);
        let grey = (0..20)
            .flat_map(|y| (0..40).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let p = c.pixel(x, y);
                p[0] > 20 && p[0] < 235
            })
            .count();
        assert!(grey > 10, "only {grey} partly covered pixels");
    }

    #[test]
    fn vertical_text_is_the_horizontal_text_turned() {
        let mut h = Canvas::new(60, 20, WHITE);
        draw_text(&mut h, 0, 0, "Ty", 1, BLACK);
        let mut v = Canvas::new(20, 60, WHITE);
        draw_text_vertical(&mut v, 0, 59, "Ty", 1, BLACK);
        for y in 0..20u32 {
            for x in 0..60u32 {
                assert_eq!(h.pixel(x, y), v.pixel(y, 59 - x), "({x}, {y})");
            }
        }
    }

    #[test]
    fn covers_finds_the_glyphs_the_font_has_and_no_others() {
        assert!(covers(
            "T\u{3b3} \u{b5}m kN\u{b7}m \u{2212}1 f\u{2081}\u{2081} \u{3bb}"
        ));
        // Han and Devanagari are not in DejaVu Sans.
        assert!(!covers("\u{6f22}"));
        assert!(!covers("a\u{915}"));
    }

    #[test]
    fn non_ascii_text_is_drawn() {
        // The old bitmap font drew '?' for these; DejaVu has them.
        let mut c = Canvas::new(60, 20, WHITE);
        draw_text(&mut c, 0, 0, "T\u{3b3} \u{b5}m", 1, BLACK);
        assert!(ink(&c).is_some());
        assert!(text_width("\u{3b3}", 1) > 3);
    }
    /// Ink weights' centroid and the direction of their principal axis [rad] (from the
    /// second central moments), of the non-white pixels of `c`.
    fn moments(c: &Canvas) -> ((f64, f64), f64) {
        let (mut m, mut mx, mut my) = (0.0, 0.0, 0.0);
        let px = |x: u32, y: u32| (255 - c.pixel(x, y)[0]) as f64 / 255.0;
        for y in 0..c.height {
            for x in 0..c.width {
                let w = px(x, y);
                // Pixel (x, y) covers [x, x + 1] x [y, y + 1]: its centre is at + 0.5.
                m += w;
                mx += w * (x as f64 + 0.5);
                my += w * (y as f64 + 0.5);
            }
        }
        let (cx, cy) = (mx / m, my / m);
        let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
        for y in 0..c.height {
            for x in 0..c.width {
                let w = px(x, y);
                let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                sxx += w * dx * dx;
                syy += w * dy * dy;
                sxy += w * dx * dy;
            }
        }
        ((cx, cy), 0.5 * (2.0 * sxy).atan2(sxx - syy))
    }

    /// Turned text is the straight text turned: at angle 0 the pixels of
    /// [`draw_text`] (within a level of rounding); at other angles its ink turned by
    /// the angle about the line box's centre (centroid within 0.1 px, principal axis
    /// within 0.25 degrees; measured: at most 0.016 px and 0.057 degrees over the seven
    /// angles), clockwise for a positive angle on the y-down canvas.
    #[test]
    fn turned_text_is_the_straight_text_turned() {
        let text = "1200";
        let tw = text_width(text, 1);
        let mut straight = Canvas::new(120, 120, WHITE);
        // The line box's corner at (40, 52): its centre at (40 + tw / 2, 60).
        draw_text(&mut straight, 40, 52, text, 1, BLACK);
        let centre = (40.0 + tw as f64 / 2.0, 52.0 + BODY_LINE as f64 / 2.0);
        let mut zero = Canvas::new(120, 120, WHITE);
        draw_text_rotated(&mut zero, centre, 0.0, text, 1, BLACK);
        let worst = worst_difference(&straight, &zero);
        assert!(
            worst <= 1,
            "angle 0 differs from draw_text by {worst} levels"
        );
        let ((sx, sy), sa) = moments(&straight);
        for deg in [-89.0f64, -60.0, -30.0, -7.0, 15.0, 45.0, 75.0] {
            let a = deg.to_radians();
            let mut c = Canvas::new(120, 120, WHITE);
            draw_text_rotated(&mut c, centre, a, text, 1, BLACK);
            let ((x, y), pa) = moments(&c);
            let (u, v) = (sx - centre.0, sy - centre.1);
            let want = (
                centre.0 + a.cos() * u - a.sin() * v,
                centre.1 + a.sin() * u + a.cos() * v,
            );
            let d = (x - want.0).hypot(y - want.1);
            eprintln!(
                "{deg} degrees: centroid {d:.3} px off, axis {:.3} degrees off",
                {
                    let t = (pa - sa - a).rem_euclid(std::f64::consts::PI);
                    t.min(std::f64::consts::PI - t).to_degrees()
                }
            );
            assert!(d < 0.1, "{deg} degrees: centroid {d:.3} px off");
            let turn = (pa - sa - a).rem_euclid(std::f64::consts::PI);
            let turn = turn.min(std::f64::consts::PI - turn).to_degrees();
            assert!(turn < 0.25, "{deg} degrees: axis off by {turn:.3} degrees");
        }
    }
}
