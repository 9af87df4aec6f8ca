//! Contour lines as part of a map's data layer, in integer arithmetic, so that the CPU
//! ([`draw`]) and the GPU kernel (`shaders/map_cells.wgsl`, entry point `lines`) draw
//! the same pixels by construction.
//!
//! The host turns each polyline (pixel coordinates of the box, `f64`, from
//! [`super::contour`]) into [`Segment`]s once: pieces of at most [`MAX_PIECE`] pixels
//! with their ends rounded to 1/[`SUBPIXEL`] px (`i32`), so that every later product
//! fits 32 bits. A pixel's coverage by a segment is `r − d`, clamped to one pixel,
//! where `d` is the distance from the pixel's centre to the segment (a capsule: round
//! ends) and `r` the stroke's half-width plus half a pixel ([`reach`]), the rule of
//! [`super::raster::Canvas::draw_polyline`]; all in units of 1/256 px with exact integer
//! square roots ([`isqrt`]) and divisions. A pixel takes the largest coverage of any
//! segment (order-independent: the GPU's `atomicMax`, so overlapping pieces and joints
//! are not blended twice), then [`blend`] mixes the line colour over the cell's colour
//! with that weight.
//!
//! A line has a halo ([`Lines::halo`]): a light edge either side, under the line, so
//! that a dark line reads on the dark end of a colormap (viridis's purple), as
//! matplotlib's `patheffects.withStroke` draws one. Both come from one number per
//! pixel: [`draw`] keeps the largest *closeness* `R − d` (clamped to `0..=R`) with the
//! outer reach `R = r + halo`; the halo's coverage is its clamp to one pixel and the
//! line's is the same less the halo's width ([`shade`]). Both equal the coverage rule
//! at their own reach, exactly (`d ≥ 0`, so `R − d` is clamped only where it is below
//! zero, where both coverages are zero).

/// Units per pixel of a [`Segment`]'s coordinates.
pub const SUBPIXEL: i32 = 256;

/// Longest piece [px] a polyline is cut into. With the reach below 4 px every product
/// in [`coverage`] stays below 2^31 (see its bounds).
pub const MAX_PIECE: f64 = 7.5;

/// The contour lines of one panel's data layer: their pieces, reach, halo and colours.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lines {
    /// The pieces ([`segments`]).
    pub segments: Vec<Segment>,
    /// The stroke's reach [1/256 px] ([`reach`]).
    pub reach: i32,
    /// The line colour (opaque).
    pub color: [u8; 4],
    /// The halo's width beyond the stroke's reach, either side [1/256 px] ([`halo`];
    /// 0: none).
    pub halo: i32,
    /// The halo's colour (opaque).
    pub halo_color: [u8; 4],
}

impl Lines {
    /// The outer reach [1/256 px]: the stroke's and the halo's.
    pub fn outer(&self) -> i32 {
        self.reach + self.halo
    }
}

/// One straight piece of a contour line in the box's coordinates [1/256 px] (x to the
/// right, y down, from the box's top-left corner), as the kernel reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Segment {
    /// First end.
    pub ax: i32,
    /// First end.
    pub ay: i32,
    /// Second end.
    pub bx: i32,
    /// Second end.
    pub by: i32,
    /// `isqrt(256 |b − a|²)`: the length in 1/16 of a unit (0 for a dot).
    pub len16: u32,
}

/// The reach of a stroke of half-width `hw` [px] from its centre line [1/256 px]:
/// `hw + 0.5` px, rounded (`hw` is clamped to 0.25..3 px).
pub fn reach(hw: f64) -> i32 {
    ((hw.clamp(0.25, 3.0) + 0.5) * SUBPIXEL as f64).round() as i32
}

/// A halo `px` wide beyond a stroke's reach [1/256 px] (`px` clamped to 0..1 px).
pub fn halo(px: f64) -> i32 {
    (px.clamp(0.0, 1.0) * SUBPIXEL as f64).round() as i32
}

/// `floor(sqrt(n))`, exactly, by the digit-by-digit method (16 rounds, as the kernel).
pub fn isqrt(n: u32) -> u32 {
    let mut rem = n;
    let mut root = 0u32;
    let mut bit = 1u32 << 30;
    while bit > rem {
        bit >>= 2;
    }
    while bit != 0 {
        if rem >= root + bit {
            rem -= root + bit;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    root
}

/// Points of a polyline closer than this [px] to the last point kept are dropped (but
/// a line's last point): a contour over many more cells than pixels is mostly pieces
/// far below a pixel, which a 1.5 px stroke does not show, and their count would
/// exceed the cells' own memory.
pub const MIN_STEP: f64 = 0.5;

/// The segments of `polylines` (points in pixels of the box, y down): points closer
/// than [`MIN_STEP`] to the last kept dropped, each step cut into pieces of at most
/// [`MAX_PIECE`] px, ends rounded to 1/256 px. A non-finite point breaks its line.
/// Shared ends round alike, so the pieces join exactly.
pub fn segments<'a>(polylines: impl IntoIterator<Item = &'a [(f64, f64)]>) -> Vec<Segment> {
    let q = |v: f64| (v * SUBPIXEL as f64).round().clamp(-1e9, 1e9) as i32;
    let finite = |p: (f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut out = Vec::new();
    for line in polylines {
        let mut last: Option<(f64, f64)> = None;
        for (j, &b) in line.iter().enumerate() {
            if !finite(b) {
                last = None;
                continue;
            }
            let Some(a) = last else {
                last = Some(b);
                continue;
            };
            let len = (b.0 - a.0).hypot(b.1 - a.1);
            let end = line.get(j + 1).is_none_or(|&n| !finite(n));
            if len < MIN_STEP && !end {
                continue;
            }
            let k = (len / MAX_PIECE).ceil().clamp(1.0, 1e6) as usize;
            let at = |i: usize| {
                let t = i as f64 / k as f64;
                (q(a.0 + (b.0 - a.0) * t), q(a.1 + (b.1 - a.1) * t))
            };
            let mut p = at(0);
            for i in 1..=k {
                let n = if i == k { (q(b.0), q(b.1)) } else { at(i) };
                out.push(segment(p, n));
                p = n;
            }
            last = Some(b);
        }
    }
    out
}

/// The segment from `a` to `b` [1/256 px] with its length (a piece of [`segments`]:
/// its bounds keep `256 |b − a|²` within `u32`).
fn segment(a: (i32, i32), b: (i32, i32)) -> Segment {
    let (ex, ey) = (b.0 - a.0, b.1 - a.1);
    let len2 = (ex * ex + ey * ey) as u32;
    Segment {
        ax: a.0,
        ay: a.1,
        bx: b.0,
        by: b.1,
        len16: isqrt(len2 * 256),
    }
}

/// The coverage of pixel `(px, py)` of the box by `s` in 1/256 (0..=256) for a stroke
/// of reach `r` ([`reach`]).
///
/// Bounds (pieces ≤ 7.5 px with rounded ends: |e| ≤ 1922; the pixels [`pixel_box`]
/// tests are within r + 1/2 px of the piece's box, r ≤ 1152 (a reach of 3.5 px and a
/// halo of 1 px), so each component of `c` is ≤ 1922 + 1152 + 128 = 3202): |c|² ≤
/// 2.1e7, |dot| and |cross| ≤ 8.8e6 (16 |cross| ≤ 1.4e8), 256 |e|² ≤ 9.5e8: all below
/// 2^31.
pub fn coverage(s: &Segment, px: i32, py: i32, r: i32) -> u32 {
    (r - distance(s, px, py)).clamp(0, SUBPIXEL) as u32
}

/// The closeness of pixel `(px, py)` to `s` at outer reach `r`: `r − d`, clamped to
/// `0..=r` ([`coverage`] before its clamp to one pixel; the module's halo rule).
pub fn closeness(s: &Segment, px: i32, py: i32, r: i32) -> u32 {
    (r - distance(s, px, py)).clamp(0, r.max(0)) as u32
}

/// The distance [1/256 px] from the centre of pixel `(px, py)` to `s` (a capsule),
/// floored as [`coverage`]'s bounds allow.
fn distance(s: &Segment, px: i32, py: i32) -> i32 {
    let cx = px * SUBPIXEL + SUBPIXEL / 2 - s.ax;
    let cy = py * SUBPIXEL + SUBPIXEL / 2 - s.ay;
    let (ex, ey) = (s.bx - s.ax, s.by - s.ay);
    let dot = cx * ex + cy * ey;
    let len2 = ex * ex + ey * ey;
    (if s.len16 == 0 || dot <= 0 {
        isqrt((cx * cx + cy * cy) as u32)
    } else if dot >= len2 {
        let (fx, fy) = (cx - ex, cy - ey);
        isqrt((fx * fx + fy * fy) as u32)
    } else {
        ((cx * ey - cy * ex).unsigned_abs() * 16) / s.len16
    }) as i32
}

/// The pixels a segment can cover: its box grown by `r`, as pixel ranges
/// `x0..=x1, y0..=y1` clipped to `0..w, 0..h` (`None`: outside). Coordinates below 0
/// are clamped before the division (the kernel's integer division truncates).
pub fn pixel_box(s: &Segment, r: i32, w: u32, h: u32) -> Option<(u32, u32, u32, u32)> {
    let lo = |a: i32, b: i32| (a.min(b) - r).max(0) / SUBPIXEL;
    let hi = |a: i32, b: i32| (a.max(b) + r).max(0) / SUBPIXEL;
    let (x0, y0) = (lo(s.ax, s.bx) as u32, lo(s.ay, s.by) as u32);
    let (x1, y1) = (
        (hi(s.ax, s.bx) as u32).min(w.saturating_sub(1)),
        (hi(s.ay, s.by) as u32).min(h.saturating_sub(1)),
    );
    (w > 0 && h > 0 && x0 <= x1 && y0 <= y1).then_some((x0, x1, y0, y1))
}

/// The closeness ([`closeness`]) of every pixel of the tile `tile = (tx, ty, tw, th)`
/// of a `w × h` box to `segs` at outer reach `r` (the largest of any segment),
/// row-major over the tile; [`shade`] turns it into the pixel.
pub fn draw(segs: &[Segment], r: i32, (w, h): (u32, u32), tile: (u32, u32, u32, u32)) -> Vec<u32> {
    let (tx, ty, tw, th) = tile;
    let mut cov = vec![0u32; tw as usize * th as usize];
    for s in segs {
        let Some((x0, x1, y0, y1)) = pixel_box(s, r, w, h) else {
            continue;
        };
        for py in y0.max(ty)..=y1.min((ty + th).saturating_sub(1)) {
            for px in x0.max(tx)..=x1.min((tx + tw).saturating_sub(1)) {
                let c = closeness(s, px as i32, py as i32, r);
                let i = (py - ty) as usize * tw as usize + (px - tx) as usize;
                cov[i] = cov[i].max(c);
            }
        }
    }
    cov
}

/// Pixel `cell` under `lines` at closeness `m` ([`draw`] at [`Lines::outer`]): the
/// halo's colour blended over it by `min(m, 256)` (none without a halo), then the
/// line's by `clamp(m − halo, 0, 256)`.
pub fn shade(cell: [u8; 4], lines: &Lines, m: u32) -> [u8; 4] {
    let halo = lines.halo.max(0) as u32;
    let under = if halo > 0 {
        blend(cell, lines.halo_color, m.min(SUBPIXEL as u32))
    } else {
        cell
    };
    blend(
        under,
        lines.color,
        m.saturating_sub(halo).min(SUBPIXEL as u32),
    )
}

/// `color` over `dst` with weight `c / 256`, per channel `(dst (256 − c) + color c +
/// 128) / 256` (the alpha channel too: over an opaque layer it stays 255).
pub fn blend(dst: [u8; 4], color: [u8; 4], c: u32) -> [u8; 4] {
    let c = c.min(256);
    std::array::from_fn(|k| ((dst[k] as u32 * (256 - c) + color[k] as u32 * c + 128) >> 8) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64* (never 0).
    fn next(s: &mut u64) -> u64 {
        *s ^= *s >> 12;
        *s ^= *s << 25;
        *s ^= *s >> 27;
        s.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    #[test]
    fn isqrt_is_the_floor_of_the_square_root() {
        for n in (0..70_000u32).chain([u32::MAX, u32::MAX - 1, 1 << 30, (1 << 30) - 1]) {
            let r = isqrt(n) as u64;
            assert!(
                r * r <= n as u64 && (r + 1) * (r + 1) > n as u64,
                "isqrt({n}) = {r}"
            );
        }
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..100_000 {
            let n = next(&mut s) as u32;
            let r = isqrt(n) as u64;
            assert!(
                r * r <= n as u64 && (r + 1) * (r + 1) > n as u64,
                "isqrt({n}) = {r}"
            );
        }
    }

    /// The integer coverage against the same rule in `f64` (distance from the pixel's
    /// centre to the capsule): within 2/256 of a pixel (the rounding of the ends to
    /// 1/256 px, at most 0.71/256 on the distance, and the floors; measured: 1.58 to
    /// 1.64/256 over three seeds), plus `r / len16` for the length's floor to 1/16 unit
    /// (`16 |e| / len16 < 1 + 1/len16`, times a distance below the reach `r` where a
    /// pixel is covered at all). That term is below 0.16/256 for a piece of at least
    /// [`MIN_STEP`] (len16 ≥ 2047), and such pieces are held to 2/256; it shows on a
    /// line's last piece, the one piece that may be shorter: regression, seed
    /// 1798094061841990055 drew a 0.0098 px piece (len16 = 50) 2.07/256 off, against
    /// the 2/256 first stated for every piece.
    #[test]
    fn coverage_is_the_capsule_distance_rule() {
        let seed = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(1)
            | 1;
        eprintln!("seed {seed}");
        let mut s = seed;
        let mut u = || (next(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
        let r = reach(0.75);
        let mut worst = 0.0f64;
        // The regression's piece first, then fresh ones.
        let regression = (
            (17.78755574360039, 21.64450348089933),
            (17.77808591637048, 21.641868029333086),
        );
        for k in 0..2001 {
            let (a, b) = if k == 0 {
                regression
            } else {
                let a = (5.0 + 20.0 * u(), 5.0 + 20.0 * u());
                let (ang, len) = (u() * std::f64::consts::TAU, u() * MAX_PIECE);
                (a, (a.0 + len * ang.cos(), a.1 + len * ang.sin()))
            };
            let len = (b.0 - a.0).hypot(b.1 - a.1);
            let segs = segments([&[a, b][..]]);
            assert_eq!(segs.len(), 1);
            for py in 0..35 {
                for px in 0..35 {
                    let c = (px as f64 + 0.5, py as f64 + 0.5);
                    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                    let l2 = dx * dx + dy * dy;
                    let t = if l2 > 0.0 {
                        (((c.0 - a.0) * dx + (c.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let d = (a.0 + t * dx - c.0).hypot(a.1 + t * dy - c.1);
                    let want = ((r as f64 / 256.0 - d).clamp(0.0, 1.0)) * 256.0;
                    let got = coverage(&segs[0], px, py, r) as f64;
                    // A dot's distance has no length to divide by; a piece of MIN_STEP
                    // or more keeps 2/256.
                    let tol = match segs[0].len16 {
                        l if l == 0 || len >= MIN_STEP => 2.0,
                        l => 2.0 + r as f64 / l as f64,
                    };
                    if len >= MIN_STEP {
                        worst = worst.max((got - want).abs());
                    }
                    assert!(
                        (got - want).abs() <= tol,
                        "seed {seed}: {a:?}-{b:?} at ({px}, {py}): {got} vs {want:.2}"
                    );
                    if got > 0.0 {
                        let (x0, x1, y0, y1) = pixel_box(&segs[0], r, 1000, 1000).unwrap();
                        assert!(
                            (x0..=x1).contains(&(px as u32)) && (y0..=y1).contains(&(py as u32))
                        );
                    }
                }
            }
        }
        eprintln!("worst coverage difference {worst:.2}/256 (pieces of MIN_STEP or more)");
    }

    #[test]
    fn long_lines_are_cut_into_joined_pieces() {
        let line = [(0.5, 0.5), (100.25, 40.0), (100.25, 40.0), (3.0, 70.0)];
        let segs = segments([&line[..]]);
        for w in segs.windows(2) {
            assert_eq!((w[0].bx, w[0].by), (w[1].ax, w[1].ay));
        }
        assert_eq!((segs[0].ax, segs[0].ay), (128, 128));
        let last = segs.last().unwrap();
        assert_eq!((last.bx, last.by), (768, 70 * 256));
        for s in &segs {
            let l = ((s.bx - s.ax) as f64).hypot((s.by - s.ay) as f64) / 256.0;
            assert!(l <= MAX_PIECE + 0.01, "{s:?}: {l} px");
        }
        // 107.3 px and 101.8 px: 15 and 14 pieces; the repeated point is dropped.
        assert_eq!(segs.len(), 15 + 14);
        assert!(segments([&[(0.0, 0.0), (f64::NAN, 1.0), (2.0, 2.0)][..]]).is_empty());
        // Steps below MIN_STEP are dropped but the last: 0.2 px steps become pieces of
        // 0.6 px, and the line still ends where it ends.
        let fine: Vec<(f64, f64)> = (0..=10).map(|i| (10.0 + 0.2 * i as f64, 5.0)).collect();
        let segs = segments([fine.as_slice()]);
        let xs: Vec<i32> = segs.iter().map(|s| s.bx).collect();
        assert_eq!(xs, [2560 + 154, 2560 + 307, 2560 + 461, 3072]);
        assert_eq!(segments([&[(1.0, 1.0), (1.1, 1.0)][..]]).len(), 1);
    }

    /// A pixel keeps its largest closeness, from which the halo and the line take the
    /// coverage each has at its own reach (the module's rule), exactly.
    #[test]
    fn a_pixel_takes_the_largest_coverage_and_the_tiles_join() {
        let line = [(2.0, 3.0), (30.0, 17.0), (5.0, 28.0)];
        let segs = segments([&line[..]]);
        let r = reach(0.75);
        let lines = Lines {
            segments: segs.clone(),
            reach: r,
            color: [0, 0, 0, 255],
            halo: halo(0.75),
            halo_color: [255, 255, 255, 255],
        };
        let cell = [100, 150, 200, 255];
        let whole = draw(&segs, lines.outer(), (32, 32), (0, 0, 32, 32));
        let (mut in_halo, mut in_line) = (0, 0);
        for py in 0..32 {
            for px in 0..32 {
                let cov = |r| segs.iter().map(|s| coverage(s, px, py, r)).max().unwrap();
                let (line_k, halo_k) = (cov(r), cov(lines.outer()));
                let want = blend(blend(cell, lines.halo_color, halo_k), lines.color, line_k);
                let m = whole[(py * 32 + px) as usize];
                assert_eq!(shade(cell, &lines, m), want, "({px}, {py}): {m}");
                in_halo += usize::from(halo_k > 0 && line_k == 0);
                in_line += usize::from(line_k == 256);
                // Without a halo the line alone, by its own coverage.
                let bare = Lines {
                    halo: 0,
                    ..lines.clone()
                };
                let m0 = segs.iter().map(|s| closeness(s, px, py, r)).max().unwrap();
                assert_eq!(shade(cell, &bare, m0), blend(cell, bare.color, line_k));
            }
        }
        assert!(
            in_line > 40 && in_halo > 40,
            "{in_line} line, {in_halo} halo pixels"
        );
        // Four tiles of 16 x 16 give the same coverage.
        for (tx, ty) in [(0, 0), (16, 0), (0, 16), (16, 16)] {
            let t = draw(&segs, lines.outer(), (32, 32), (tx, ty, 16, 16));
            for y in 0..16 {
                for x in 0..16 {
                    assert_eq!(
                        t[y * 16 + x],
                        whole[(ty as usize + y) * 32 + tx as usize + x]
                    );
                }
            }
        }
    }

    #[test]
    fn blend_weights_the_line_colour_by_its_coverage() {
        let cell = [200, 100, 0, 255];
        let line = [20, 20, 20, 255];
        assert_eq!(blend(cell, line, 0), cell);
        assert_eq!(blend(cell, line, 256), line);
        assert_eq!(blend(cell, line, 128), [110, 60, 10, 255]);
        // Rounded, not truncated: 200 - 180 * 100/256 = 129.7.
        assert_eq!(blend(cell, line, 100), [130, 69, 8, 255]);
    }
}
