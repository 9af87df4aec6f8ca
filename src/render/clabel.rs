//! Inline contour labels, as matplotlib's `clabel(inline=True)` places them: each
//! labelled iso-line carries its level once, written along the line where the line is
//! straightest, turned to the line's direction (never upside down), with the line
//! broken under the text.
//!
//! The rules are matplotlib's `ContourLabeler` (`lib/matplotlib/contour.py`:
//! `print_label`, `locate_label`, `too_close`, `_split_path_and_get_label_rotation`),
//! measured in arc length along the line in pixels where matplotlib counts the path's
//! points (its points are about a pixel apart; a marching-squares line's are one per
//! cell edge crossed, anything from a fraction of a pixel to hundreds of pixels apart):
//!
//! - a line carries a label when its extent in x or in y exceeds 1.2 label widths or
//!   its length exceeds 10 (`print_label`), and, unlike matplotlib, when it is at
//!   least twice as long as the gap the label leaves in it (below): matplotlib labels
//!   a short line even when the gap then removes all of it, leaving a level with no
//!   line to read it from; here at least half of a labelled line stays drawn;
//! - the line is cut into blocks one label width long; a block's bend is the area
//!   between the line and the chord joining the block's ends (matplotlib sums the
//!   points' distances from the chord, which is that area for points a pixel apart);
//!   the label goes at the middle of the least bent block whose centre is not within
//!   1.2 label widths of a label already placed (`too_close`; when every block is that
//!   close, the least bent one). Unlike matplotlib, a block qualifies only when its
//!   label box lies inside the plot (matplotlib clips a label at the axes' edge), an
//!   open line's blocks whose gap (below) would run past the line's end come last (a
//!   label at the very end of a line reads as a note, not as the line's level), ties
//!   go to the block nearest the middle of an open line (matplotlib's go by the sort),
//!   and a very long line is cut into at most [`MAX_BLOCKS`] blocks, spaced evenly;
//! - the label is turned to the chord between the points half a label width before and
//!   after its centre along the line, the angle folded into [-90°, 90°) counter-
//!   clockwise on a y-up screen, as matplotlib folds it (`rightside_up`): text reads
//!   left to right, and on a vertical line top to bottom (matplotlib's 270°);
//! - the line is removed from half a label width plus [`SPACING`] before the centre to
//!   as much after it (matplotlib's `inline_spacing`, 5 px); a closed line becomes one
//!   open line around the rest of the loop.
//!
//! The text itself is drawn by [`super::font::draw_text_rotated`], over the data layer
//! (the lines' pieces, [`super::lines`], are cut here, before either painter draws
//! them, so both draw the same gap).

/// Line left free on each side of a label, beyond the text's width [px] (matplotlib's
/// `inline_spacing` default).
pub const SPACING: f64 = 5.0;

/// The most blocks a line is cut into when its label's place is sought: a line longer
/// than this many label widths gets blocks spaced `length / MAX_BLOCKS` apart, which
/// bounds the work (each block's bend reads its vertices).
pub const MAX_BLOCKS: usize = 4096;

/// Where a label goes on a line, and what is left of the line.
#[derive(Clone, Debug, PartialEq)]
pub struct Inline {
    /// The label's centre [px].
    pub at: (f64, f64),
    /// Its rotation [rad] on the canvas (y down: positive turns clockwise as seen), in
    /// (-π/2, π/2] ([`upright`]).
    pub angle: f64,
    /// The line without the part under the label: two open pieces or one (a closed
    /// line, or a label at an open line's end), each at least two points.
    pub pieces: Vec<Vec<(f64, f64)>>,
}

/// A polyline with its cumulative arc length; a closed line's last point repeats its
/// first.
struct Arc {
    pts: Vec<(f64, f64)>,
    /// `cum[i]`: the length from `pts[0]` to `pts[i]`.
    cum: Vec<f64>,
    closed: bool,
}

impl Arc {
    fn new(points: &[(f64, f64)], closed: bool) -> Arc {
        let mut pts = points.to_vec();
        if closed && pts.len() >= 2 && pts[0] != pts[pts.len() - 1] {
            pts.push(pts[0]);
        }
        let mut cum = Vec::with_capacity(pts.len());
        let mut s = 0.0;
        for (i, p) in pts.iter().enumerate() {
            if i > 0 {
                let q = pts[i - 1];
                s += (p.0 - q.0).hypot(p.1 - q.1);
            }
            cum.push(s);
        }
        Arc { pts, cum, closed }
    }

    fn len(&self) -> f64 {
        self.cum.last().copied().unwrap_or(0.0)
    }

    /// Arc position `s` on the line: wrapped round a closed line, clamped to an open
    /// one's ends.
    fn wrap(&self, s: f64) -> f64 {
        let l = self.len();
        if self.closed {
            s.rem_euclid(l)
        } else {
            s.clamp(0.0, l)
        }
    }

    /// The index `i` of the segment `pts[i] .. pts[i + 1]` holding arc position `s`
    /// (within the line).
    fn segment(&self, s: f64) -> usize {
        let i = self.cum.partition_point(|&c| c <= s);
        i.clamp(1, self.pts.len() - 1) - 1
    }

    /// The point at arc position `s`.
    fn at(&self, s: f64) -> (f64, f64) {
        let s = self.wrap(s);
        let i = self.segment(s);
        let (a, b) = (self.pts[i], self.pts[i + 1]);
        let d = self.cum[i + 1] - self.cum[i];
        let f = if d > 0.0 {
            ((s - self.cum[i]) / d).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
    }

    /// The line from arc position `u` to `v` (`u <= v`; on a closed line `v` may pass
    /// the end and wrap round, up to one turn), ends interpolated.
    fn between(&self, u: f64, v: f64) -> Vec<(f64, f64)> {
        let l = self.len();
        let mut out = vec![self.at(u)];
        // The vertices strictly inside (u, v), in order; on a closed line the loop's
        // vertices are visited again shifted by one length.
        // Found by bisection (`cum` does not decrease), so that a block's bend costs its
        // own vertices, not the whole line's.
        let turns = if self.closed { 2 } else { 1 };
        for t in 0..turns {
            let off = t as f64 * l;
            let lo = self.cum.partition_point(|&c| c + off <= u);
            let hi = self.cum.partition_point(|&c| c + off < v);
            // The second turn starts after the closing copy of the first point.
            let lo = if t > 0 { lo.max(1) } else { lo };
            if lo < hi {
                out.extend_from_slice(&self.pts[lo..hi]);
            }
        }
        out.push(self.at(v));
        out
    }

    /// The area between the line from `u` to `u + w` and the chord joining its ends: the
    /// distance from the chord integrated along the line (trapezoids over its
    /// vertices).
    fn bend(&self, u: f64, w: f64) -> f64 {
        let p = self.between(u, u + w);
        let (a, b) = (p[0], p[p.len() - 1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let c = dx.hypot(dy);
        let dist = |q: (f64, f64)| {
            if c > 0.0 {
                ((q.0 - a.0) * dy - (q.1 - a.1) * dx).abs() / c
            } else {
                (q.0 - a.0).hypot(q.1 - a.1)
            }
        };
        p.windows(2)
            .map(|s| 0.5 * (dist(s[0]) + dist(s[1])) * (s[1].0 - s[0].0).hypot(s[1].1 - s[0].1))
            .sum()
    }
}

/// Whether a line over `points` (`closed`: the last point joins the first) can carry a
/// label `width` px wide: its extent in x or y exceeds 1.2 widths or its length 10
/// widths (matplotlib's `print_label`), and it is at least twice the label's gap long
/// (`width` + 2 [`SPACING`]), so that half of it stays drawn.
pub fn carries(points: &[(f64, f64)], closed: bool, width: f64) -> bool {
    let ext = |f: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = points
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        hi - lo
    };
    let len = Arc::new(points, closed).len();
    !points.is_empty()
        && (ext(|p| p.0) > 1.2 * width || ext(|p| p.1) > 1.2 * width || len > 10.0 * width)
        && len >= 2.0 * (width + 2.0 * SPACING)
}

/// The canvas angle (y down) of text along the direction `(dx, dy)` on the canvas,
/// never upside down: matplotlib's fold `(angle + 90) % 180 - 90` of the y-up angle
/// into [-90°, 90°), turned back to the canvas, so in (-π/2, π/2] (a vertical line:
/// π/2, reading top to bottom).
pub fn upright(dx: f64, dy: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    let mut a = ((-dy).atan2(dx) + FRAC_PI_2).rem_euclid(PI) - FRAC_PI_2;
    // `rem_euclid` may round up to π itself.
    if a >= FRAC_PI_2 {
        a -= PI;
    }
    -a
}

/// The axis-aligned half extents of a `w` × `h` box turned by `angle`.
pub fn half_extents(w: f64, h: f64, angle: f64) -> (f64, f64) {
    let (s, c) = angle.sin_cos();
    (
        0.5 * (c.abs() * w + s.abs() * h),
        0.5 * (s.abs() * w + c.abs() * h),
    )
}

/// Places a label `width` px wide on the line over `points` (in pixels; `closed`: the
/// last point joins the first), as the module's rules say. `fits(centre, angle)`:
/// whether the label box there lies inside the plot (and, for a caller that keeps
/// them, clear of the other lines: [`Clearance`]); `taken`: the centres of the labels
/// already placed. Unlike matplotlib, a block qualifies only when what is left of the
/// line itself stays out of the label's `width` × `height` box (a hairpin or a thin
/// loop would otherwise strike its own label through). `None` when the line carries
/// no label ([`carries`]), no block qualifies, or the points are not finite.
///
/// The blocks are tried lazily in their order, first those not within `too_close` of
/// a label, then those within it: the work stops at the first that qualifies.
pub fn place(
    points: &[(f64, f64)],
    closed: bool,
    width: f64,
    height: f64,
    fits: impl Fn((f64, f64), f64) -> bool,
    taken: &[(f64, f64)],
) -> Option<Inline> {
    if points.len() < 2
        || !(width.is_finite() && width > 0.0)
        || points.iter().any(|p| !(p.0.is_finite() && p.1.is_finite()))
        || !carries(points, closed, width)
    {
        return None;
    }
    let arc = Arc::new(points, closed);
    let l = arc.len();
    // Finite points may still sum to an infinite length.
    if !l.is_finite() {
        return None;
    }
    // Blocks of one label width, at most MAX_BLOCKS of them: an open line's last block
    // ends at its end.
    let step = width.max(l / MAX_BLOCKS as f64);
    let n = ((l / step).ceil() as usize).clamp(1, MAX_BLOCKS);
    // (`carries` leaves the line at least two gaps long: every block fits on it.)
    let starts: Vec<f64> = (0..n)
        .map(|k| {
            let u = k as f64 * step;
            if closed {
                u
            } else {
                u.min(l - width)
            }
        })
        .collect();
    // An open line's block whose gap would run past an end of the line, or leave less
    // than a label width of line beyond it, comes after those with a label width of
    // line on either side: a label is read as the line's, not as a note at its end
    // (nor beside a dash, below).
    let off_end = |mid: f64| {
        let reach = 0.5 * width + SPACING + width;
        !closed && (mid - reach < 0.0 || mid + reach > l)
    };
    let mut order: Vec<(bool, f64, f64, f64)> = starts
        .iter()
        .map(|&u| {
            let mid = u + 0.5 * width;
            let from_middle = if closed { 0.0 } else { (mid - 0.5 * l).abs() };
            (off_end(mid), arc.bend(u, width), from_middle, mid)
        })
        .collect();
    // Bends in the same 1e-6 px² bin tie (rounding on a straight line).
    let quantised = |b: f64| (b * 1e6).round();
    order.sort_by(|a, b| {
        a.0.cmp(&b.0)
            .then(quantised(a.1).total_cmp(&quantised(b.1)))
            .then(a.2.total_cmp(&b.2))
    });
    let angle_at = |mid: f64| {
        let (a, b) = (arc.at(mid - 0.5 * width), arc.at(mid + 0.5 * width));
        upright(b.0 - a.0, b.1 - a.1)
    };
    let near = |p: (f64, f64)| {
        taken
            .iter()
            .any(|q| (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2) < (1.2 * width).powi(2))
    };
    // The line without its gap: half a label width and the spacing on either side of
    // the centre. An open line's end shorter than the label's height beyond the gap
    // goes too: a stub that short beside the text reads as a minus sign ("-120").
    let kept = |mid: f64| {
        let (u, v) = (mid - 0.5 * width - SPACING, mid + 0.5 * width + SPACING);
        let mut pieces = Vec::new();
        if closed {
            // Never empty: the line is at least twice the gap long ([`carries`]).
            pieces.push(arc.between(v, u + l));
        } else {
            // (Unless it is all that is left of the line.)
            let (first, last) = (u > 0.0, v < l);
            let short = |len: f64, other: bool| len < height && other;
            if first && !short(u, last && l - v >= height) {
                pieces.push(arc.between(0.0, u));
            }
            if last && !short(l - v, first && u >= height) {
                pieces.push(arc.between(v, l));
            }
        }
        pieces
    };
    for close_to_a_label in [false, true] {
        for &(_, _, _, mid) in &order {
            let at = arc.at(mid);
            if near(at) != close_to_a_label {
                continue;
            }
            let angle = angle_at(mid);
            if !fits(at, angle) {
                continue;
            }
            let pieces = kept(mid);
            if pieces.iter().any(|p| {
                p.windows(2)
                    .any(|s| meets_box(s[0], s[1], at, angle, width, height))
            }) {
                continue;
            }
            return Some(Inline { at, angle, pieces });
        }
    }
    None
}

/// Whether segment `a`-`b` meets the `w` × `h` box centred at `at` and turned by
/// `angle` (its edge included): Liang-Barsky clipping in the box's own frame.
pub fn meets_box(a: (f64, f64), b: (f64, f64), at: (f64, f64), angle: f64, w: f64, h: f64) -> bool {
    let (s, c) = angle.sin_cos();
    let to = |p: (f64, f64)| {
        let (dx, dy) = (p.0 - at.0, p.1 - at.1);
        (c * dx + s * dy, -s * dx + c * dy)
    };
    let (a, b) = (to(a), to(b));
    let (hw, hh) = (0.5 * w, 0.5 * h);
    let d = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.0, a.0 + hw),
        (d.0, hw - a.0),
        (-d.1, a.1 + hh),
        (d.1, hh - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    t0 <= t1
}

/// Side of a [`Clearance`] bucket [px] on a plot box of up to [`MAX_BUCKETS`] buckets;
/// a larger box gets larger buckets.
pub const BUCKET: f64 = 2.0;

/// The most buckets a [`Clearance`] holds (16 MiB of `u32`): a 16,384 px square box
/// gets 8 px buckets.
pub const MAX_BUCKETS: usize = 1 << 22;

/// A bucket that holds two lines or more, or a label.
const TAKEN: u32 = u32::MAX;

/// Where the contour lines of a plot box run and where labels were placed, in square
/// buckets: what a label must keep clear of. Unlike matplotlib, whose labels are drawn
/// over any other line they meet (on a map whose levels crowd, a level's digits are
/// struck through by the next levels' lines), a label goes only where its box crosses
/// no other line and no other label; a line with no such place stays unlabelled (its
/// level is still marked on the colour bar).
///
/// Each bucket holds nothing, one line, or [`TAKEN`]. A line marks the bucket of every
/// point along it, sampled at most half a bucket apart; a box meets every bucket whose
/// centre lies within one bucket side of it. So any line that passes through a box is
/// seen: a point of the line inside the box has a sample within a quarter bucket,
/// whose bucket's centre lies within `1/4 + √2/2` (< 1) buckets of it. And a line seen
/// lies at most `1 + √2/2` buckets (3.4 px at 2 px buckets) outside the box: its
/// bucket's centre within one bucket of the box, the line anywhere in that bucket, up
/// to half its diagonal further.
pub struct Clearance {
    /// Bucket side [px].
    side: f64,
    /// Buckets across and down.
    nx: usize,
    ny: usize,
    /// Per bucket: 0 = nothing, `id + 1` = line `id` alone, [`TAKEN`].
    cells: Vec<u32>,
}

impl Clearance {
    /// No line and no label over a box of `width` × `height` px.
    pub fn new(width: f64, height: f64) -> Clearance {
        let (w, h) = (width.max(1.0), height.max(1.0));
        let side = BUCKET.max((w * h / MAX_BUCKETS as f64).sqrt());
        // At most MAX_BUCKETS and a row and a column (each side rounded up).
        let nx = ((w / side).ceil() as usize).max(1);
        let ny = ((h / side).ceil() as usize).max(1);
        Clearance {
            side,
            nx,
            ny,
            cells: vec![0; nx * ny],
        }
    }

    /// The bucket side [px].
    pub fn side(&self) -> f64 {
        self.side
    }

    /// The bucket of point `p`, if it lies in the buckets (their far edges included).
    fn bucket(&self, p: (f64, f64)) -> Option<usize> {
        let (bx, by) = (p.0 / self.side, p.1 / self.side);
        (bx >= 0.0 && by >= 0.0 && bx <= self.nx as f64 && by <= self.ny as f64)
            .then(|| (by as usize).min(self.ny - 1) * self.nx + (bx as usize).min(self.nx - 1))
    }

    /// Marks line `id` (`id < u32::MAX - 1`) over `points` (`closed`: the last point
    /// joins the first) in the buckets it passes through; points outside the box and
    /// points that are not finite mark nothing.
    pub fn add_line(&mut self, id: u32, points: &[(f64, f64)], closed: bool) {
        let mark = id + 1;
        let close = closed.then(|| (points.last(), points.first()));
        let pairs = points
            .windows(2)
            .map(|s| (s[0], s[1]))
            .chain(close.and_then(|(a, b)| Some((*a?, *b?))))
            .chain((points.len() == 1).then(|| (points[0], points[0])));
        // A segment inside the box is at most its diagonal long: this many samples.
        let bound = 2 * (self.nx + self.ny) + 2;
        for (a, b) in pairs {
            let len = (b.0 - a.0).hypot(b.1 - a.1);
            if !len.is_finite() {
                continue;
            }
            let n = ((len / (0.5 * self.side)).ceil() as usize).clamp(1, bound);
            for k in 0..=n {
                let f = k as f64 / n as f64;
                let p = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
                if let Some(i) = self.bucket(p) {
                    let c = &mut self.cells[i];
                    *c = match *c {
                        0 => mark,
                        v if v == mark => v,
                        _ => TAKEN,
                    };
                }
            }
        }
    }

    /// Visits the buckets a `w` × `h` box centred at `at`, turned by `angle`, meets:
    /// those whose centre lies within one bucket side of it (Euclidean, from its edge).
    /// `visit` returns whether to go on; `false` when it stopped the visit.
    fn meets(
        &self,
        at: (f64, f64),
        angle: f64,
        w: f64,
        h: f64,
        mut visit: impl FnMut(usize) -> bool,
    ) -> bool {
        let m = self.side;
        // The buckets to test: the box grown by a bucket along its own axes, whose
        // axis-aligned extent this is (and a bucket's slack below).
        let (hx, hy) = half_extents(w + 2.0 * m, h + 2.0 * m, angle);
        let lo = |c: f64, r: f64| (((c - r - m) / m).floor().max(0.0)) as usize;
        let hi = |c: f64, r: f64, n: usize| ((((c + r + m) / m).ceil()).max(0.0) as usize).min(n);
        let (s, co) = angle.sin_cos();
        for by in lo(at.1, hy)..hi(at.1, hy, self.ny) {
            for bx in lo(at.0, hx)..hi(at.0, hx, self.nx) {
                let (dx, dy) = ((bx as f64 + 0.5) * m - at.0, (by as f64 + 0.5) * m - at.1);
                // In the box's own frame (turned back by `angle`).
                let (u, v) = (co * dx + s * dy, -s * dx + co * dy);
                let off = (u.abs() - 0.5 * w)
                    .max(0.0)
                    .hypot((v.abs() - 0.5 * h).max(0.0));
                if off <= m && !visit(by * self.nx + bx) {
                    return false;
                }
            }
        }
        true
    }

    /// Whether a `w` × `h` box centred at `at`, turned by `angle`, for a label of line
    /// `id` meets no other line and no label.
    pub fn clear(&self, id: u32, at: (f64, f64), angle: f64, w: f64, h: f64) -> bool {
        self.meets(at, angle, w, h, |i| {
            self.cells[i] == 0 || self.cells[i] == id + 1
        })
    }

    /// Marks a label's `w` × `h` box centred at `at`, turned by `angle`: no later
    /// label's box may meet it.
    pub fn add_label(&mut self, at: (f64, f64), angle: f64, w: f64, h: f64) {
        let mut met = Vec::new();
        self.meets(at, angle, w, h, |i| {
            met.push(i);
            true
        });
        for i in met {
            self.cells[i] = TAKEN;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn len(p: &[(f64, f64)]) -> f64 {
        p.windows(2)
            .map(|s| (s[1].0 - s[0].0).hypot(s[1].1 - s[0].1))
            .sum()
    }

    /// The label height of the tests that are not about the label's own line: a thin
    /// box, which no other part of their lines reaches.
    const H: f64 = 1.0;

    fn anywhere(_: (f64, f64), _: f64) -> bool {
        true
    }

    #[test]
    fn upright_folds_every_direction_into_a_half_turn() {
        for k in -36..=36 {
            let a = k as f64 * PI / 18.0 + 0.01;
            let u = upright(a.cos(), a.sin());
            assert!(-FRAC_PI_2 < u && u <= FRAC_PI_2, "{a} -> {u}");
            // The same line: equal or opposite direction.
            let d = (u - a).rem_euclid(PI);
            assert!(d.min(PI - d) < 1e-12, "{a} -> {u}");
        }
        assert_eq!(upright(-1.0, 0.0), 0.0, "right to left reads left to right");
        // Vertical: top to bottom, as matplotlib's 270 degrees.
        assert_eq!(upright(0.0, 1.0), FRAC_PI_2);
        assert_eq!(upright(0.0, -1.0), FRAC_PI_2);
        // Where the fold's remainder rounds up to a half turn.
        let u = upright(-5e-17, -1.0);
        assert!(-FRAC_PI_2 < u && u <= FRAC_PI_2, "{u}");
    }

    /// A straight line: the label at the middle, turned to the line, the line cut
    /// exactly one label width plus twice the spacing around it.
    #[test]
    fn a_straight_line_is_labelled_at_its_middle_with_a_gap() {
        let a = 0.5f64; // about 29 degrees, down to the right on the canvas
        let (dx, dy) = (a.cos(), a.sin());
        let pts: Vec<(f64, f64)> = (0..=20)
            .map(|k| (10.0 + 10.0 * k as f64 * dx, 30.0 + 10.0 * k as f64 * dy))
            .collect();
        let width = 24.0;
        let lab = place(&pts, false, width, H, anywhere, &[]).unwrap();
        assert!((lab.angle - a).abs() < 1e-12, "angle {}", lab.angle);
        let mid = (10.0 + 100.0 * dx, 30.0 + 100.0 * dy);
        let d = (lab.at.0 - mid.0).hypot(lab.at.1 - mid.1);
        // 200 px in blocks of 24 centred at 12, 36, ..., 180 and (the last, ending at
        // the end) 188 px: the one nearest the middle is at 108 px.
        assert!((d - 8.0).abs() < 1e-9, "label {d} px from the middle");
        assert_eq!(lab.pieces.len(), 2);
        let gap = width + 2.0 * SPACING;
        let kept: f64 = lab.pieces.iter().map(|p| len(p)).sum();
        assert!((kept - (200.0 - gap)).abs() < 1e-9, "kept {kept}");
        // The pieces end at the gap's edges, half the gap from the label's centre.
        let end = lab.pieces[0][lab.pieces[0].len() - 1];
        let start = lab.pieces[1][0];
        for q in [end, start] {
            let r = (q.0 - lab.at.0).hypot(q.1 - lab.at.1);
            assert!((r - gap / 2.0).abs() < 1e-9, "{r}");
        }
        // The reversed line gives the same label (upright), not one turned over.
        let rev: Vec<_> = pts.iter().rev().copied().collect();
        let back = place(&rev, false, width, H, anywhere, &[]).unwrap();
        assert!((back.angle - a).abs() < 1e-12, "{}", back.angle);
    }

    /// A line that zigzags, then runs straight: the label goes on the straight part,
    /// and a block whose box does not fit is passed over.
    #[test]
    fn the_label_goes_where_the_line_is_straightest_and_fits() {
        let mut pts: Vec<(f64, f64)> = (0..=40)
            .map(|k| (k as f64 * 3.0, if k % 2 == 0 { 0.0 } else { 3.0 }))
            .collect();
        pts.extend((1..=12).map(|k| (120.0 + k as f64 * 5.0, 0.0)));
        let lab = place(&pts, false, 20.0, H, anywhere, &[]).unwrap();
        assert!(lab.at.0 > 120.0 && lab.angle == 0.0, "{:?}", lab);
        // Nothing beyond x = 150 fits: the straight part is not used past it.
        let lab = place(&pts, false, 20.0, H, |p, _| p.0 + 10.0 < 150.0, &[]).unwrap();
        assert!(lab.at.0 + 10.0 < 150.0, "{:?}", lab.at);
        // Nothing fits: no label, and the caller keeps the line whole.
        assert!(place(&pts, false, 20.0, H, |_, _| false, &[]).is_none());
        // A label already there: the next least bent block at least 1.2 widths away.
        let first = place(&pts, false, 20.0, H, anywhere, &[]).unwrap();
        let second = place(&pts, false, 20.0, H, anywhere, &[first.at]).unwrap();
        let d = (second.at.0 - first.at.0).hypot(second.at.1 - first.at.1);
        assert!(d >= 24.0, "{d}");
    }

    /// An open line straightest at its very end (a quarter circle, then a straight
    /// tail one label long): the label goes inside the line, where its gap has line on
    /// both sides, not on the tail, whose gap would run past the end; with only the
    /// tail fitting, the tail.
    #[test]
    fn a_label_stays_off_an_open_line_s_ends_when_it_can() {
        let mut pts: Vec<(f64, f64)> = (0..=45)
            .map(|k| {
                let t = std::f64::consts::FRAC_PI_2 * k as f64 / 45.0;
                (100.0 * t.sin(), 100.0 - 100.0 * t.cos())
            })
            .collect();
        pts.push((100.0, 120.0));
        let lab = place(&pts, false, 20.0, H, anywhere, &[]).unwrap();
        assert_eq!(lab.pieces.len(), 2, "a gap inside the line: {:?}", lab.at);
        assert!(lab.at.1 < 100.0, "on the arc, not the tail: {:?}", lab.at);
        let tail = place(&pts, false, 20.0, H, |p, _| p.1 > 100.0, &[]).unwrap();
        assert!(tail.at.1 > 100.0 && tail.pieces.len() == 1, "{:?}", tail.at);
    }

    /// Regression (linear-solid-vs-irw's V_A map read "-120": the label sat a few px
    /// from an open line's end, and the stub beyond it read as a minus sign): a label
    /// goes where a label width of line lies on either side of its gap when there is
    /// such a place, and no piece of an open line shorter than the label's height is
    /// left at an end beside it (unless it is all that is left of the line). A quarter
    /// circle with a straight tail a gap and 10 px long: straightest on the tail, whose
    /// gap would leave 10 px beyond it.
    #[test]
    fn regression_no_stub_is_left_beside_a_label_at_a_line_s_end() {
        let (width, height) = (20.0, 14.0);
        let gap = width + 2.0 * SPACING;
        let mut pts: Vec<(f64, f64)> = (0..=45)
            .map(|k| {
                let t = std::f64::consts::FRAC_PI_2 * k as f64 / 45.0;
                (100.0 * t.sin(), 100.0 - 100.0 * t.cos())
            })
            .collect();
        pts.push((100.0, 100.0 + gap + 10.0));
        let lab = place(&pts, false, width, height, anywhere, &[]).unwrap();
        assert!(lab.at.1 < 100.0, "on the arc, not the tail: {:?}", lab.at);
        assert_eq!(lab.pieces.len(), 2);
        // Only the tail fits: the label goes there, and the 10 px beyond it go.
        let tail = place(
            &pts,
            false,
            width,
            height,
            |p, _| p.1 > 100.0 + 0.5 * width,
            &[],
        )
        .unwrap();
        assert_eq!(tail.pieces.len(), 1, "{:?}", tail.at);
        let end = tail.pieces[0][tail.pieces[0].len() - 1];
        assert!(
            end.1 < tail.at.1,
            "the piece left is the arc's: {end:?}, label {:?}",
            tail.at
        );
        // A stub the label's height long stays.
        let lab = place(
            &pts,
            false,
            width,
            10.0,
            |p, _| p.1 > 100.0 + 0.5 * width,
            &[],
        )
        .unwrap();
        assert_eq!(lab.pieces.len(), 2, "{:?}", lab.at);
    }

    /// A closed loop (a circle of radius 40 px): one label, tangent to the circle,
    /// and one open piece around the rest, its ends the gap apart along the circle.
    #[test]
    fn a_closed_line_keeps_one_piece_round_the_rest_of_the_loop() {
        let r = 40.0;
        let n = 90;
        let pts: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / n as f64;
                (100.0 + r * t.cos(), 100.0 + r * t.sin())
            })
            .collect();
        let width = 20.0;
        let lab = place(&pts, true, width, H, anywhere, &[]).unwrap();
        let rad = (lab.at.0 - 100.0).hypot(lab.at.1 - 100.0);
        assert!((rad - r).abs() < 0.1, "centre on the circle: {rad}");
        // The tangent at the centre: perpendicular to the radius.
        let (nx, ny) = ((lab.at.0 - 100.0) / rad, (lab.at.1 - 100.0) / rad);
        let (tx, ty) = (lab.angle.cos(), lab.angle.sin());
        assert!(
            (nx * tx + ny * ty).abs() < 0.02,
            "not tangent: {}",
            lab.angle
        );
        assert_eq!(lab.pieces.len(), 1);
        let piece = &lab.pieces[0];
        let around = len(&pts) + (pts[n - 1].0 - pts[0].0).hypot(pts[n - 1].1 - pts[0].1);
        let kept = len(piece);
        assert!((kept - (around - width - 2.0 * SPACING)).abs() < 1e-9);
        // A loop shorter than twice the gap (15 px round, a 5 px label: 2 x (5 + 2 x
        // 5) = 30 px) carries none, however wide it is (7 px > 1.2 x 5).
        let tiny: Vec<(f64, f64)> = vec![(0.0, 0.0), (7.0, 0.0), (7.0, 0.5), (0.0, 0.5)];
        assert!(place(&tiny, true, 5.0, H, anywhere, &[]).is_none());
        let ring: Vec<(f64, f64)> = vec![(0.0, 0.0), (8.0, 0.0), (8.0, 7.0), (0.0, 7.0)];
        assert!(
            place(&ring, true, 5.0, H, anywhere, &[]).is_some(),
            "30 px round"
        );
    }

    /// A closed line labelled away from its first point: the kept piece runs through
    /// the first point (the wrap), has no repeated point, and is as long as the loop
    /// less the gap; a loop given with its first point repeated at the end is the
    /// same loop.
    #[test]
    fn a_closed_line_s_kept_piece_wraps_through_its_first_point() {
        let n = 72;
        let pts: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / n as f64;
                (100.0 + 40.0 * t.cos(), 100.0 + 40.0 * t.sin())
            })
            .collect();
        // Only the left half fits: the label is far from pts[0] = (140, 100).
        let left = |p: (f64, f64), _: f64| p.0 < 80.0;
        let lab = place(&pts, true, 20.0, H, left, &[]).unwrap();
        assert!(lab.at.0 < 80.0, "{:?}", lab.at);
        assert_eq!(lab.pieces.len(), 1);
        let piece = &lab.pieces[0];
        assert!(
            piece.contains(&pts[0]),
            "the kept piece runs through the first point"
        );
        assert!(
            piece.windows(2).all(|w| w[0] != w[1]),
            "a point repeated in the kept piece"
        );
        let around = len(&pts) + (pts[n - 1].0 - pts[0].0).hypot(pts[n - 1].1 - pts[0].1);
        assert!((len(piece) - (around - 20.0 - 2.0 * SPACING)).abs() < 1e-9);
        let mut repeated = pts.clone();
        repeated.push(pts[0]);
        assert_eq!(place(&repeated, true, 20.0, H, left, &[]), Some(lab));
    }

    /// `Arc::between` by bisection is the plain filter over every vertex (both turns of
    /// a closed line), on fresh random lines and arc ranges (seed printed).
    #[test]
    fn between_is_the_vertices_inside_the_range() {
        let seed = crate::consistency::fresh_seed();
        println!("seed {seed} (RAILSWEEP_SEED={seed} repeats it)");
        let mut rng = crate::consistency::SplitMix64(seed);
        let mut rnd = move || rng.unit();
        for case in 0..300 {
            let n = 2 + (rnd() * 30.0) as usize;
            let mut pts: Vec<(f64, f64)> = (0..n)
                .map(|_| ((rnd() * 50.0).round(), (rnd() * 50.0).round()))
                .collect();
            // Some zero-length steps.
            if n > 3 {
                pts[2] = pts[1];
            }
            let closed = case % 2 == 1;
            let arc = Arc::new(&pts, closed);
            let l = arc.len();
            if l == 0.0 {
                continue;
            }
            let span = if closed { 2.0 * l } else { l };
            let (a, b) = (rnd() * span, rnd() * span);
            let (u, v) = (a.min(b), a.max(b).min(u_max(a.min(b), l, closed)));
            let mut want = vec![arc.at(u)];
            for t in 0..if closed { 2 } else { 1 } {
                for (k, &c) in arc.cum.iter().enumerate() {
                    let s = c + t as f64 * l;
                    if !(t > 0 && k == 0) && s > u && s < v {
                        want.push(arc.pts[k]);
                    }
                }
            }
            want.push(arc.at(v));
            assert_eq!(arc.between(u, v), want, "seed {seed}, case {case}");
        }
    }

    /// The farthest arc position `between` is asked for from `u`: one turn on.
    fn u_max(u: f64, l: f64, closed: bool) -> f64 {
        if closed {
            u + l
        } else {
            l
        }
    }

    #[test]
    fn short_or_degenerate_lines_carry_no_label() {
        // A 20 px label needs an extent over 24 px (or a length over 200 px) and a
        // length of 2 x 30 px.
        assert!(place(&[(0.0, 0.0), (59.9, 0.0)], false, 20.0, H, anywhere, &[]).is_none());
        assert!(place(&[(0.0, 0.0), (60.0, 0.0)], false, 20.0, H, anywhere, &[]).is_some());
        let hook = [(0.0, 0.0), (24.0, 0.0), (24.0, 40.0)];
        assert!(
            place(&hook, false, 20.0, H, anywhere, &[]).is_some(),
            "extent in y"
        );
        let zigzag = |n: usize| -> Vec<(f64, f64)> {
            (0..n).map(|k| ((k % 2) as f64 * 24.0, 0.0)).collect()
        };
        assert!(!carries(&zigzag(5), false, 20.0), "96 px long, 24 px wide");
        assert!(
            carries(&zigzag(10), false, 20.0),
            "216 px long: over 10 widths"
        );
        assert!(place(&[(0.0, 0.0)], false, 1.0, H, anywhere, &[]).is_none());
        let bad = [(0.0, 0.0), (f64::INFINITY, 50.0), (100.0, 0.0)];
        assert!(place(&bad, false, 1.0, H, anywhere, &[]).is_none());
        let line = [(0.0, 0.0), (50.0, 0.0)];
        assert!(place(&line, false, f64::INFINITY, H, anywhere, &[]).is_none());
        // Finite points, an infinite length.
        let far = [(0.0, 0.0), (1e308, 0.0), (-1e308, 0.0)];
        assert!(place(&far, false, 10.0, H, anywhere, &[]).is_none());
        // A line of 1e12 px: at most MAX_BLOCKS blocks, a label in its middle.
        let long = [(0.0, 0.0), (1e12, 0.0)];
        let lab = place(&long, false, 10.0, H, anywhere, &[]).unwrap();
        assert!(
            (lab.at.0 - 5e11).abs() < 1e12 / MAX_BLOCKS as f64,
            "{:?}",
            lab.at
        );
    }

    #[test]
    fn half_extents_of_a_turned_box() {
        let (hx, hy) = half_extents(20.0, 10.0, 0.0);
        assert_eq!((hx, hy), (10.0, 5.0));
        let (hx, hy) = half_extents(20.0, 10.0, -FRAC_PI_2);
        assert!((hx - 5.0).abs() < 1e-12 && (hy - 10.0).abs() < 1e-12);
        let (hx, hy) = half_extents(20.0, 10.0, PI / 4.0);
        let e = 15.0 / 2f64.sqrt();
        assert!((hx - e).abs() < 1e-12 && (hy - e).abs() < 1e-12);
    }
    /// The distance [px] from segment `a`-`b` to a `w` × `h` box centred at `at` and
    /// turned by `angle` (0 when they meet): exact, in the box's frame.
    fn box_distance(
        a: (f64, f64),
        b: (f64, f64),
        at: (f64, f64),
        angle: f64,
        w: f64,
        h: f64,
    ) -> f64 {
        let (s, c) = angle.sin_cos();
        let to = |p: (f64, f64)| {
            let (dx, dy) = (p.0 - at.0, p.1 - at.1);
            (c * dx + s * dy, -s * dx + c * dy)
        };
        let (a, b) = (to(a), to(b));
        let (hw, hh) = (0.5 * w, 0.5 * h);
        let d = (b.0 - a.0, b.1 - a.1);
        let corners = [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)];
        // They meet when an end lies in the box or the segment crosses an edge (by the
        // signs of cross products: a method apart from `meets_box`'s clipping).
        let inside = |p: (f64, f64)| p.0.abs() <= hw && p.1.abs() <= hh;
        let side = |o: (f64, f64), p: (f64, f64), q: (f64, f64)| {
            (p.0 - o.0) * (q.1 - o.1) - (p.1 - o.1) * (q.0 - o.0)
        };
        let crosses = |e0: (f64, f64), e1: (f64, f64)| {
            side(a, b, e0) * side(a, b, e1) <= 0.0 && side(e0, e1, a) * side(e0, e1, b) <= 0.0
        };
        if inside(a) || inside(b) || (0..4).any(|i| crosses(corners[i], corners[(i + 1) % 4])) {
            return 0.0;
        }
        // Apart: the nearest points are an end of the segment or a corner of the box.
        let to_box = |p: (f64, f64)| {
            let (ex, ey) = ((p.0.abs() - hw).max(0.0), (p.1.abs() - hh).max(0.0));
            ex.hypot(ey)
        };
        let to_seg = |p: (f64, f64)| {
            let l2 = d.0 * d.0 + d.1 * d.1;
            let t = if l2 > 0.0 {
                (((p.0 - a.0) * d.0 + (p.1 - a.1) * d.1) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p.0 - a.0 - t * d.0).hypot(p.1 - a.1 - t * d.1)
        };
        corners
            .iter()
            .map(|&p| to_seg(p))
            .chain([to_box(a), to_box(b)])
            .fold(f64::INFINITY, f64::min)
    }

    /// [`Clearance`] sees every line that passes through a label's box, and none
    /// farther from it than its stated reach (1 + √2/2 buckets), on
    /// fresh random segments and boxes (seed printed); a line's own box is clear to
    /// it, and a label placed takes its box from every later one.
    #[test]
    fn clearance_sees_every_line_through_a_box_and_none_beyond_its_reach() {
        let seed = crate::consistency::fresh_seed();
        println!("seed {seed} (RAILSWEEP_SEED={seed} repeats it)");
        let mut rng = crate::consistency::SplitMix64(seed);
        let mut r = move || rng.unit();
        let (bw, bh) = (400.0, 300.0);
        let (mut met, mut far) = (0, 0);
        for case in 0..4000 {
            let mut c = Clearance::new(bw, bh);
            assert_eq!(c.side(), BUCKET);
            let a = (r() * bw, r() * bh);
            // Short and long segments, some of them a single point.
            let len = if case % 10 == 0 { 0.0 } else { r() * 150.0 };
            let dir = r() * 2.0 * PI;
            let b = (
                (a.0 + len * dir.cos()).clamp(0.0, bw),
                (a.1 + len * dir.sin()).clamp(0.0, bh),
            );
            c.add_line(0, &[a, b], false);
            // Near the segment: as often met as missed.
            let f = r();
            let at = (
                (a.0 + f * (b.0 - a.0) + (r() - 0.5) * 80.0).clamp(0.0, bw),
                (a.1 + f * (b.1 - a.1) + (r() - 0.5) * 80.0).clamp(0.0, bh),
            );
            let angle = (r() - 0.5) * PI;
            let (w, h) = (5.0 + r() * 60.0, 16.0);
            let dist = box_distance(a, b, at, angle, w, h);
            assert_eq!(
                meets_box(a, b, at, angle, w, h),
                dist == 0.0,
                "seed {seed}, case {case}: meets_box against the distance {dist}"
            );
            let free = c.clear(1, at, angle, w, h);
            let reach = BUCKET * (1.0 + 0.5 * 2f64.sqrt());
            // The same line drawn first as another line's: a bucket that two lines
            // pass through is neither one's alone.
            let mut twice = Clearance::new(bw, bh);
            twice.add_line(0, &[a, b], false);
            twice.add_line(1, &[a, b], false);
            if dist == 0.0 {
                met += 1;
                assert!(
                    !free,
                    "seed {seed}, case {case}: a line through the box unseen"
                );
                assert!(
                    !twice.clear(1, at, angle, w, h),
                    "seed {seed}, case {case}: the first line unseen under the second"
                );
            } else if dist > reach + 1e-9 {
                far += 1;
                assert!(
                    free,
                    "seed {seed}, case {case}: a line {dist:.3} px off blocks"
                );
            }
            assert!(
                c.clear(0, at, angle, w, h),
                "seed {seed}, case {case}: own line"
            );
            c.add_label(at, angle, w, h);
            assert!(
                !c.clear(0, at, angle, w, h),
                "seed {seed}, case {case}: label"
            );
            // Its whole box: a point near its end (inside the buckets) is taken too.
            let end = (at.0 + 0.4 * w * angle.cos(), at.1 + 0.4 * w * angle.sin());
            if end.0 >= 0.0 && end.1 >= 0.0 && end.0 <= bw && end.1 <= bh {
                assert!(!c.clear(7, end, 0.0, 1.0, 1.0), "seed {seed}, case {case}");
            }
        }
        // Both sides of the rule were exercised.
        assert!(met > 200 && far > 200, "met {met}, far {far}");
        // A large box gets larger buckets, within the bound.
        let big = Clearance::new(16384.0, 16384.0);
        assert!(big.side() > BUCKET && big.cells.len() <= MAX_BUCKETS + 2 * 2049);
    }
    /// A label is not struck through by its own line: on a hairpin whose legs run
    /// 6 px apart, every block's box (16 px high) holds the other leg, so the line
    /// carries no label; 40 px apart, it carries one, and no kept piece meets its box.
    #[test]
    fn a_label_is_not_struck_through_by_its_own_line() {
        let hairpin = |gap: f64| -> Vec<(f64, f64)> {
            let mut p: Vec<(f64, f64)> = (0..=20).map(|k| (k as f64 * 10.0, 0.0)).collect();
            p.extend((0..=20).rev().map(|k| (k as f64 * 10.0, gap)));
            p
        };
        assert!(place(&hairpin(6.0), false, 20.0, 16.0, anywhere, &[]).is_none());
        // A thin box (the other tests' H) is not reached by the other leg.
        assert!(place(&hairpin(6.0), false, 20.0, H, anywhere, &[]).is_some());
        let lab = place(&hairpin(40.0), false, 20.0, 16.0, anywhere, &[]).unwrap();
        for p in &lab.pieces {
            for s in p.windows(2) {
                assert!(
                    !meets_box(s[0], s[1], lab.at, lab.angle, 20.0, 16.0),
                    "{s:?}"
                );
            }
        }
    }

    /// Regression (the first reach was stated per axis: a line 4.24 px off a box's
    /// corner blocked it, and the random test below failed on some seeds): a point
    /// 3 px off both edges at a corner of an upright box is 4.24 px away, beyond the
    /// reach of 1 + √2/2 buckets, and does not block; one inside the box does.
    #[test]
    fn a_line_off_a_box_corner_beyond_the_reach_does_not_block() {
        let mut c = Clearance::new(400.0, 300.0);
        c.add_line(0, &[(101.999, 101.999)], false);
        assert!(c.clear(1, (89.0, 91.0), 0.0, 20.0, 16.0));
        c.add_line(2, &[(98.5, 98.5)], false);
        assert!(!c.clear(1, (89.0, 91.0), 0.0, 20.0, 16.0));
    }
}
