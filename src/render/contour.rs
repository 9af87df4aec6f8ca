//! Iso-lines (contour lines) of a grid of cell-centre values, by marching
//! squares, plus helpers to choose "round" levels (labels: [`super::clabel`]).
//!
//! # Grid and coordinates
//!
//! `values` is row-major with `nx` columns and `ny` rows: the value of cell
//! `(i, j)` is `values[j * nx + i]`, `i` along x (columns) and `j` along y
//! (rows, `j = 0` at the bottom of the map, i.e. the smallest y value).
//! Each value sits at the cell's centre, which has the integer *grid
//! coordinates* `(i, j)`. All lengths and positions in this module are in
//! grid units (one unit = the distance between neighbouring cell centres);
//! a renderer maps `(x, y)` to pixels with the same affine map it uses for
//! the cell centres.
//!
//! # Algorithm
//!
//! A *square* is the quadrilateral between four neighbouring cell centres
//! `(i, j)`, `(i + 1, j)`, `(i + 1, j + 1)`, `(i, j + 1)`; there are
//! `(nx - 1) * (ny - 1)` of them, so lines span `[0, nx - 1] x [0, ny - 1]`.
//!
//! 1. **Classification.** A corner is *above* when `value >= level`, else
//!    *below*. The tie rule (a corner equal to the level counts as above) is
//!    the one matplotlib-style tracers use for filled contours' lower bound;
//!    it makes every corner exactly one of the two, so the cases below are
//!    exhaustive. A consequence: a line may pass exactly through a corner
//!    whose value equals the level.
//! 2. **Holes.** A square with a non-finite corner (`NaN` = empty cell,
//!    `±inf` = diverged cell) produces no segment at all, so lines stop at
//!    the border of the hole instead of being interpolated into it.
//! 3. **Crossings.** An edge whose two ends are classified differently is
//!    crossed once, at `t = (level - a) / (b - a)` from its lower-index end
//!    `a` towards `b` (linear interpolation; `t` is in `[0, 1]`, and exactly
//!    1 when `b == level`). Each crossing is computed **once per edge** and
//!    stored under the edge's key, so the two squares sharing an edge use the
//!    bit-identical point and joining is by key, not by comparing floats.
//! 4. **Segments.** Segments are oriented so that the *higher values lie on
//!    the left* of the direction of travel (the region `>= level` is on the
//!    left). With that orientation every crossed edge is the start of at most
//!    one segment (in one of its two squares) and the end of at most one (in
//!    the other), so joining is an unambiguous walk.
//! 5. **Saddles** (cases 5 and 10: diagonally opposite corners above) are
//!    resolved by the mean of the four corners, i.e. the value of the
//!    bilinear interpolant at the square's centre: if the mean is `>= level`
//!    the centre counts as above, the two above corners are connected through
//!    it and the segments cut off the two *below* corners; otherwise the
//!    segments cut off the two *above* corners. This is what matplotlib's
//!    legacy tracer (`mpl2005`, from GIST's `gcntr.c`: `zcentre` = mean of
//!    the four corners) does, so maps look like the matplotlib maps users
//!    know; the only difference is that the legacy code tests
//!    `zcentre > level`, while here a centre equal to the level counts as
//!    above, like a corner. Unlike a fixed choice, the mean is invariant
//!    under rotating and mirroring the grid and it agrees with the topology
//!    of the bilinear surface at the centre of the square.
//! 6. **Joining** into maximal polylines: first every chain starting at a
//!    crossing with no incoming segment (an open line, ending at the map
//!    border or at a hole), then every remaining segment, which necessarily
//!    belongs to a closed loop. Each step consumes one unused segment, so the
//!    total number of steps is at most the number of segments, which is at
//!    most `2 * (nx - 1) * (ny - 1)`; the loops are written as bounded `for`
//!    loops over that count, so they end on any input.
//! 7. **Clean-up.** Consecutive identical points (possible only through the
//!    tie rule, when a line touches a corner equal to the level) are merged.
//!    A closed loop does not repeat its first point at the end; a loop left
//!    with two distinct points becomes an open two-point line and anything
//!    with fewer than two points (e.g. the zero-size "loop" around an
//!    isolated corner exactly at the level) is dropped.
//!
//! Everything is `std`-only and total: no input makes these functions panic.
#![warn(missing_docs)]

use std::collections::HashMap;

/// The side of a level a line's ticks point to (matplotlib's `TickedStroke`): the
/// side a map's stability boundary marks as unstable. [`contour_lines`] and
/// [`cell_edges`] orient their lines with [`Side::Above`] on the left.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The values `>= level` (a verdict's `unstable = 1`, a growth rate above 0).
    Above,
    /// The values `< level` (a damping ratio below 0).
    Below,
}

/// One iso-line: a maximal chain of marching-squares segments.
///
/// `points` are in grid coordinates (`x = i + fraction`, `y = j +
/// fraction`, in grid units, see the [module docs](self)); consecutive
/// points are at most one square apart. The line is oriented with the
/// values `>= level` on its left. A closed loop (`closed == true`) has at
/// least three points and does *not* repeat the first point at the end; the
/// closing segment from the last point back to the first is implied. An open
/// line has at least two points and ends on the map border or at a hole.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// Vertices in grid coordinates `(x, y)`, grid units.
    pub points: Vec<(f64, f64)>,
    /// Whether the line is a closed loop (last point joins the first).
    pub closed: bool,
}

/// Iso-lines of `values` at `level`, by marching squares.
///
/// `values` is row-major `nx * ny` (`values[j * nx + i]`, `j = 0` at the
/// bottom); see the [module docs](self) for the coordinates, the tie rule
/// (a value equal to `level` counts as above), holes (any square touching a
/// non-finite value produces nothing), the saddle rule (mean of the four
/// corners, as matplotlib's legacy `mpl2005` tracer) and the orientation
/// (higher values on the left).
///
/// Returns an empty vector when there is nothing to trace: `nx < 2` or
/// `ny < 2` (no square), `values.len() != nx * ny` (including an `nx * ny`
/// that overflows), or a non-finite `level` (`NaN`; and `±inf`, for which
/// every finite value lies on the same side).
///
/// Output order is deterministic: open lines first, in the scan order
/// (rows bottom to top, columns left to right) of their first segment, then
/// closed loops in the same order.
pub fn contour_lines(values: &[f64], nx: usize, ny: usize, level: f64) -> Vec<Polyline> {
    if nx < 2 || ny < 2 || !level.is_finite() {
        return Vec::new();
    }
    match nx.checked_mul(ny) {
        Some(n) if n == values.len() => {}
        _ => return Vec::new(),
    }
    let mut net = Network {
        values,
        nx,
        level,
        nodes: HashMap::new(),
        points: Vec::new(),
        segments: Vec::new(),
    };
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            net.square(i, j);
        }
    }
    net.join()
}

/// Segments of one level, before joining: crossed edges become *nodes*
/// (each with its crossing point, computed once) and segments join nodes.
struct Network<'a> {
    values: &'a [f64],
    nx: usize,
    level: f64,
    /// Edge key -> node index. Keys: horizontal edge from `(i, j)` to
    /// `(i + 1, j)` is `j * (nx - 1) + i`; vertical edge from `(i, j)` to
    /// `(i, j + 1)` is `(nx - 1) * ny + j * nx + i`.
    nodes: HashMap<usize, usize>,
    /// Crossing point of each node, grid coordinates.
    points: Vec<(f64, f64)>,
    /// Oriented segments `(from node, to node)`, higher values on the left.
    segments: Vec<(usize, usize)>,
}

impl Network<'_> {
    fn value(&self, i: usize, j: usize) -> f64 {
        self.values[j * self.nx + i]
    }

    fn rows(&self) -> usize {
        self.values.len() / self.nx
    }

    fn horizontal_key(&self, i: usize, j: usize) -> usize {
        j * (self.nx - 1) + i
    }

    fn vertical_key(&self, i: usize, j: usize) -> usize {
        (self.nx - 1) * self.rows() + j * self.nx + i
    }

    /// The crossing point on the edge with `key`, from the edge's two end
    /// values (always interpolated from the lower-index end, so it does not
    /// depend on which square asks first).
    fn crossing(&self, key: usize) -> (f64, f64) {
        let nh = (self.nx - 1) * self.rows();
        if key < nh {
            let (i, j) = (key % (self.nx - 1), key / (self.nx - 1));
            let t = fraction(self.value(i, j), self.value(i + 1, j), self.level);
            (i as f64 + t, j as f64)
        } else {
            let k = key - nh;
            let (i, j) = (k % self.nx, k / self.nx);
            let t = fraction(self.value(i, j), self.value(i, j + 1), self.level);
            (i as f64, j as f64 + t)
        }
    }

    fn node(&mut self, key: usize) -> usize {
        if let Some(&n) = self.nodes.get(&key) {
            return n;
        }
        let n = self.points.len();
        let p = self.crossing(key);
        self.points.push(p);
        self.nodes.insert(key, n);
        n
    }

    /// Adds the segments of the square with lower-left corner `(i, j)`.
    fn square(&mut self, i: usize, j: usize) {
        // Corners and edges counter-clockwise from the bottom-left; edge `k`
        // runs from corner `k` to corner `k + 1`.
        let c = [
            self.value(i, j),
            self.value(i + 1, j),
            self.value(i + 1, j + 1),
            self.value(i, j + 1),
        ];
        if c.iter().any(|v| !v.is_finite()) {
            return;
        }
        let above = c.map(|v| v >= self.level);
        let edges = [
            self.horizontal_key(i, j),
            self.vertical_key(i + 1, j),
            self.horizontal_key(i, j + 1),
            self.vertical_key(i, j),
        ];
        // Crossings in counter-clockwise order; `true` marks an "out"
        // crossing, where the boundary walk leaves the above region. With
        // the above side on the left, a segment runs from an out crossing to
        // an in crossing.
        let mut xs = [(0usize, false); 4];
        let mut n = 0;
        for k in 0..4 {
            if above[k] != above[(k + 1) % 4] {
                xs[n] = (edges[k], above[k]);
                n += 1;
            }
        }
        match n {
            2 => {
                let (out, inn) = if xs[0].1 {
                    (xs[0].0, xs[1].0)
                } else {
                    (xs[1].0, xs[0].0)
                };
                self.segment(out, inn);
            }
            4 => {
                // Saddle. Summing quarters cannot overflow for finite values.
                let mean = c.iter().map(|v| v * 0.25).sum::<f64>();
                let centre_above = mean >= self.level;
                for p in 0..4 {
                    if xs[p].1 {
                        // Centre above: cut off the below corner that follows
                        // this out crossing (join to the next in crossing).
                        // Centre below: cut off the above corner that precedes
                        // it (join to the previous in crossing).
                        let q = if centre_above {
                            (p + 1) % 4
                        } else {
                            (p + 3) % 4
                        };
                        self.segment(xs[p].0, xs[q].0);
                    }
                }
            }
            // 0: no crossing. An odd count is impossible around a cycle.
            _ => {}
        }
    }

    fn segment(&mut self, from_edge: usize, to_edge: usize) {
        let a = self.node(from_edge);
        let b = self.node(to_edge);
        self.segments.push((a, b));
    }

    /// Joins the segments into maximal polylines (see step 6 of the module
    /// docs for the bound on the number of steps).
    fn join(self) -> Vec<Polyline> {
        const NONE: usize = usize::MAX;
        let nseg = self.segments.len();
        let mut out_seg = vec![NONE; self.points.len()];
        let mut has_in = vec![false; self.points.len()];
        for (s, &(a, b)) in self.segments.iter().enumerate() {
            // By the orientation argument each node starts at most one
            // segment; were that ever violated, the overwritten segment would
            // still be emitted (as the start of another chain).
            out_seg[a] = s;
            has_in[b] = true;
        }
        let mut used = vec![false; nseg];
        let mut lines = Vec::new();
        // Pass 0: open chains (start node without incoming segment).
        // Pass 1: whatever is left, which are closed loops.
        for pass in 0..2 {
            for start in 0..nseg {
                if used[start] || (pass == 0 && has_in[self.segments[start].0]) {
                    continue;
                }
                let mut pts = vec![self.points[self.segments[start].0]];
                let mut closed = false;
                let mut s = start;
                // Each iteration marks one unused segment as used: at most
                // `nseg` iterations over all chains together.
                for _ in 0..nseg {
                    used[s] = true;
                    let to = self.segments[s].1;
                    let next = out_seg[to];
                    if next == start {
                        closed = true;
                        break;
                    }
                    pts.push(self.points[to]);
                    if next == NONE || used[next] {
                        break;
                    }
                    s = next;
                }
                if let Some(line) = finish(pts, closed) {
                    lines.push(line);
                }
            }
        }
        lines
    }
}

/// Interpolation fraction `t = (level - a) / (b - a)` along an edge whose
/// ends lie on different sides of `level` (so `a != b`), clamped to
/// `[0, 1]`. If the differences overflow (values near `±f64::MAX`) the
/// fraction is recomputed from halved values; `0.5` is the last resort.
fn fraction(a: f64, b: f64, level: f64) -> f64 {
    let mut t = (level - a) / (b - a);
    if !t.is_finite() {
        t = (level * 0.5 - a * 0.5) / (b * 0.5 - a * 0.5);
    }
    if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.5
    }
}

/// Step 7 of the module docs: merges repeated points and enforces the point
/// counts documented on [`Polyline`].
fn finish(mut points: Vec<(f64, f64)>, mut closed: bool) -> Option<Polyline> {
    points.dedup();
    if closed {
        while points.len() > 1 && points.first() == points.last() {
            points.pop();
        }
        if points.len() < 3 {
            closed = false;
        }
    }
    if points.len() < 2 {
        return None;
    }
    Some(Polyline { points, closed })
}

/// The most levels [`round_levels`] returns, whatever its `max`: a cap that
/// keeps the work and memory bounded (a map with more iso-lines than this
/// is unreadable anyway).
pub const MAX_ROUND_LEVELS: usize = 1000;

/// The edges between neighbouring cells on either side of `level`: a true/false
/// field's boundary (a stability verdict's, 0 stable and 1 unstable, at 0.5), drawn
/// along the cells it separates, as the cells are drawn, not cut across their corners
/// as [`contour_lines`]' interpolation at 0.5 would (a single unstable cell's
/// boundary is its square, not a diamond inside it).
///
/// Cells `(i, j)` and `(i + 1, j)` are separated by the vertical edge `x = i + 0.5`,
/// `y` from `j - 0.5` to `j + 0.5` (grid units, see the [module docs](self)); `(i, j)`
/// and `(i, j + 1)` by the horizontal edge `y = j + 0.5`. An edge is drawn where its
/// two cells are finite and on opposite sides of `level` (the tie rule: a value equal
/// to `level` is above). Neighbouring edges on one line with the above side on the
/// same hand are joined, so the result is the boundary's straight runs, each an open
/// two-point [`Polyline`] oriented with the values `>= level` on its left, as
/// [`contour_lines`] orients its lines. The runs reach the outer cells' far edges
/// (`-0.5` and `n - 0.5`): the boundary ends at the map's frame.
///
/// Vertical runs first, column by column (left to right, bottom to top), then
/// horizontal ones row by row. Empty for a non-finite `level` or a `values` that is
/// not `nx * ny` long. At most `(nx - 1) ny + nx (ny - 1)` runs, one pass over the
/// cells.
pub fn cell_edges(values: &[f64], nx: usize, ny: usize, level: f64) -> Vec<Polyline> {
    let mut runs = Vec::new();
    if !level.is_finite() || nx.checked_mul(ny) != Some(values.len()) {
        return runs;
    }
    // The side of the edge between cells a and b holding the above one: +1 where b
    // (right, upper) is above, -1 where a is, 0 where the edge is not drawn.
    let side = |a: f64, b: f64| -> i8 {
        if !(a.is_finite() && b.is_finite()) || (a >= level) == (b >= level) {
            0
        } else if b >= level {
            1
        } else {
            -1
        }
    };
    let at = |i: usize, j: usize| values[j * nx + i];
    // Vertical edges: line i between columns i and i + 1, along y.
    edge_runs(&mut runs, nx.saturating_sub(1), ny, true, |i, j| {
        side(at(i, j), at(i + 1, j))
    });
    // Horizontal edges: line j between rows j and j + 1, along x.
    edge_runs(&mut runs, ny.saturating_sub(1), nx, false, |j, i| {
        side(at(i, j), at(i, j + 1))
    });
    runs
}

/// [`cell_edges`]' runs over `lines` lines of `len` edges each (line `l` at `l +
/// 0.5`, edge `t` of it from `t - 0.5` to `t + 0.5`, along y where `vertical`), edge
/// `t` of line `l` drawn on side `side(l, t)` (0: not drawn): each maximal stretch of
/// drawn edges on one side, oriented with the above side on its left, pushed to
/// `runs`.
fn edge_runs(
    runs: &mut Vec<Polyline>,
    lines: usize,
    len: usize,
    vertical: bool,
    side: impl Fn(usize, usize) -> i8,
) {
    for l in 0..lines {
        let fixed = l as f64 + 0.5;
        let mut open: Option<(usize, i8)> = None;
        for t in 0..=len {
            let s = if t < len { side(l, t) } else { 0 };
            match open {
                Some((_, o)) if o == s => continue,
                Some((from, o)) => {
                    let (lo, hi) = (from as f64 - 0.5, t as f64 - 0.5);
                    // Above on the left: travelling up (+y) a vertical edge has -x on
                    // its left, travelling right (+x) a horizontal edge has +y.
                    let (a, b) = if (o > 0) == vertical {
                        (hi, lo)
                    } else {
                        (lo, hi)
                    };
                    let points = if vertical {
                        vec![(fixed, a), (fixed, b)]
                    } else {
                        vec![(a, fixed), (b, fixed)]
                    };
                    runs.push(Polyline {
                        points,
                        closed: false,
                    });
                }
                None => {}
            }
            open = (s != 0).then_some((t, s));
        }
    }
}

/// Whether [`cell_edges`] draws any edge: some two neighbouring finite cells lie on
/// opposite sides of `level`. Stops at the first.
pub fn has_cell_edge(values: &[f64], nx: usize, ny: usize, level: f64) -> bool {
    if !level.is_finite() || nx.checked_mul(ny) != Some(values.len()) {
        return false;
    }
    let apart = |a: f64, b: f64| a.is_finite() && b.is_finite() && (a >= level) != (b >= level);
    (0..values.len()).any(|k| {
        let (i, j) = (k % nx, k / nx);
        (i + 1 < nx && apart(values[k], values[k + 1]))
            || (j + 1 < ny && apart(values[k], values[k + nx]))
    })
}

/// Default contour levels for a value range: "round" levels, the multiples
/// `k * step` of a 1-2-5 step (`step = m * 10^e`, `m` in {1, 2, 5}) that lie
/// **strictly** inside `(lo, hi)`, in increasing order, at most `max` of
/// them (and at most [`MAX_ROUND_LEVELS`]).
///
/// The step is the finest 1-2-5 step giving no more than `max` levels, so
/// the map gets as many lines as allowed: `round_levels(0.0, 1.0, 10)` is
/// `0.1, 0.2, ..., 0.9` and `round_levels(0.0, 1.0, 5)` is `0.2, 0.4, 0.6,
/// 0.8`. Levels are computed as `k * m / 10^-e` for negative `e`, so they
/// are the nearest doubles to the decimal values (`0.3`, not
/// `0.30000000000000004`). Levels strictly inside the range are what a
/// contour map wants: a level equal to the minimum or maximum of the data
/// draws at most degenerate lines.
///
/// `lo > hi` is treated as `(hi, lo)`. Returns an empty vector for
/// `lo == hi`, a non-finite bound, `max == 0`, or a range too narrow to
/// resolve (a subnormal width). Never panics.
pub fn round_levels(lo: f64, hi: f64, max: usize) -> Vec<f64> {
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let max = max.min(MAX_ROUND_LEVELS);
    if !(lo.is_finite() && hi.is_finite()) || lo >= hi || max == 0 {
        return Vec::new();
    }
    // Step giving about `max + 1` intervals; dividing first cannot overflow.
    let m1 = max as f64 + 1.0;
    let raw = hi / m1 - lo / m1;
    if !(raw.is_finite() && raw > 0.0) {
        return Vec::new();
    }
    // Try 1-2-5 steps upwards from a decade below `raw`: the first step
    // `>= raw` (at most the 7th candidate) always fits, the rest is slack
    // for rounding. Bounded: 12 candidates.
    let e0 = (raw.log10().floor() as i32).clamp(-330, 310) - 1;
    for n in 0..12 {
        let e = e0 + n / 3;
        let mult = [1.0, 2.0, 5.0][(n % 3) as usize];
        if let Some(levels) = levels_with_step(lo, hi, mult, e, max) {
            return levels;
        }
    }
    Vec::new()
}

/// The multiples of `mult * 10^e` strictly inside `(lo, hi)`, or `None` if
/// there are more than `max` (or the step is not representable).
fn levels_with_step(lo: f64, hi: f64, mult: f64, e: i32, max: usize) -> Option<Vec<f64>> {
    let step = scaled(1.0, mult, e);
    if !(step.is_finite() && step > 0.0) {
        return None;
    }
    let kmin = (lo / step).floor() + 1.0;
    let kmax = (hi / step).ceil() - 1.0;
    let count = kmax - kmin + 1.0;
    // `max + 2`: the estimate may include an end point that the strict
    // filter below removes.
    if !(count.is_finite() && count <= (max + 2) as f64) {
        return None;
    }
    let mut levels: Vec<f64> = Vec::new();
    for n in 0..count.max(0.0) as usize {
        let v = scaled(kmin + n as f64, mult, e);
        if v > lo && v < hi && levels.last().is_none_or(|&l| v > l) {
            levels.push(v);
        }
    }
    (levels.len() <= max).then_some(levels)
}

/// `k * mult * 10^e`, rounded once for moderate negative exponents (10^-e
/// is exact up to 10^22).
fn scaled(k: f64, mult: f64, e: i32) -> f64 {
    if (-22..0).contains(&e) {
        k * mult / 10f64.powi(-e)
    } else {
        k * mult * 10f64.powi(e)
    }
}

#[cfg(test)]
mod tests {
    /// A single unstable cell's boundary is its square, along its four edges (not the
    /// diamond marching squares cut across its corners), with the unstable cell on
    /// each run's left; an L of three cells gives straight runs joined along a line;
    /// empty and non-finite cells draw no edge.
    #[test]
    fn cell_edges_run_along_the_cells_with_the_above_side_on_their_left() {
        let mut v = vec![0.0; 9];
        v[4] = 1.0;
        let runs = cell_edges(&v, 3, 3, 0.5);
        let pts: Vec<_> = runs.iter().map(|r| (r.points[0], r.points[1])).collect();
        assert_eq!(
            pts,
            [
                // x = 0.5: the cell on the right above, so travelling down.
                ((0.5, 1.5), (0.5, 0.5)),
                // x = 1.5: the cell on the left above, so travelling up.
                ((1.5, 0.5), (1.5, 1.5)),
                // y = 0.5: the cell above it above, travelling right.
                ((0.5, 0.5), (1.5, 0.5)),
                // y = 1.5: the cell below above, travelling left.
                ((1.5, 1.5), (0.5, 1.5)),
            ]
        );
        assert!(runs.iter().all(|r| !r.closed));
        assert!(has_cell_edge(&v, 3, 3, 0.5));
        // The left of each run (its direction turned a quarter anticlockwise) holds
        // the above cell: half a unit that way from the run's middle is its centre.
        for r in &runs {
            let ((ax, ay), (bx, by)) = (r.points[0], r.points[1]);
            let (mx, my) = ((ax + bx) / 2.0, (ay + by) / 2.0);
            let (dx, dy) = (bx - ax, by - ay);
            let (lx, ly) = (mx - dy * 0.5, my + dx * 0.5);
            assert_eq!((lx, ly), (1.0, 1.0), "{r:?}");
        }
        // A column of three above cells on the left of a 2 x 3 grid: one vertical run
        // the map's height, from frame to frame.
        let col = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0];
        let runs = cell_edges(&col, 2, 3, 0.5);
        assert_eq!(runs.len(), 1);
        assert_eq!(runs[0].points, [(0.5, -0.5), (0.5, 2.5)]);
        // The side flips half way: two runs on one line.
        let flip = [1.0, 0.0, 0.0, 1.0];
        let runs = cell_edges(&flip, 2, 2, 0.5);
        let vertical: Vec<_> = runs
            .iter()
            .filter(|r| r.points.iter().all(|p| p.0 == 0.5))
            .collect();
        assert_eq!(vertical.len(), 2, "{runs:?}");
        // Ties count as above; an empty or infinite cell has no edge; nor has a
        // uniform field or a bad level or length.
        assert_eq!(cell_edges(&[0.5, 0.0], 2, 1, 0.5).len(), 1);
        for hole in [f64::NAN, f64::INFINITY] {
            assert!(cell_edges(&[hole, 0.0], 2, 1, 0.5).is_empty());
            assert!(!has_cell_edge(&[hole, 0.0], 2, 1, 0.5));
        }
        assert!(cell_edges(&[1.0; 6], 3, 2, 0.5).is_empty());
        assert!(!has_cell_edge(&[1.0; 6], 3, 2, 0.5));
        assert!(cell_edges(&v, 3, 3, f64::NAN).is_empty());
        assert!(cell_edges(&v, 2, 3, 0.5).is_empty());
        // Above a row below: has_cell_edge sees vertical neighbours too.
        assert!(has_cell_edge(&[0.0, 1.0], 1, 2, 0.5));
        assert!(!has_cell_edge(&[0.0, 1.0], 2, 1, f64::INFINITY));
    }

    use super::*;
    use std::f64::consts::PI;

    fn grid(nx: usize, ny: usize, f: impl Fn(usize, usize) -> f64) -> Vec<f64> {
        let mut v = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                v.push(f(i, j));
            }
        }
        v
    }

    fn span(pts: &[(f64, f64)], coord: impl Fn(&(f64, f64)) -> f64) -> (f64, f64) {
        let lo = pts.iter().map(&coord).fold(f64::INFINITY, f64::min);
        let hi = pts.iter().map(&coord).fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    }

    /// Shoelace area, positive for counter-clockwise loops.
    fn signed_area(pts: &[(f64, f64)]) -> f64 {
        let n = pts.len();
        (0..n)
            .map(|k| {
                let (a, b) = (pts[k], pts[(k + 1) % n]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum::<f64>()
            * 0.5
    }

    fn centroid(pts: &[(f64, f64)]) -> (f64, f64) {
        let n = pts.len() as f64;
        let sx: f64 = pts.iter().map(|p| p.0).sum();
        let sy: f64 = pts.iter().map(|p| p.1).sum();
        (sx / n, sy / n)
    }

    #[test]
    fn ramp_along_x_gives_one_vertical_line() {
        let v = grid(6, 4, |i, _| i as f64);
        let lines = contour_lines(&v, 6, 4, 2.5);
        assert_eq!(lines.len(), 1, "{lines:?}");
        let l = &lines[0];
        assert!(!l.closed);
        assert_eq!(l.points.len(), 4, "one crossing per row");
        for p in &l.points {
            assert!((p.0 - 2.5).abs() < 1e-12, "{p:?}");
        }
        assert_eq!(span(&l.points, |p| p.1), (0.0, 3.0));
        // Higher values (x > 2.5) on the left: the line runs downwards.
        assert_eq!(l.points[0], (2.5, 3.0));
        assert_eq!(l.points[3], (2.5, 0.0));
    }

    #[test]
    fn ramp_along_y_on_non_square_grid_catches_transposition() {
        let (nx, ny) = (7, 5);
        let v = grid(nx, ny, |_, j| j as f64);
        let lines = contour_lines(&v, nx, ny, 1.25);
        assert_eq!(lines.len(), 1, "{lines:?}");
        let l = &lines[0];
        assert!(!l.closed);
        assert_eq!(l.points.len(), nx);
        for p in &l.points {
            assert!((p.1 - 1.25).abs() < 1e-12, "{p:?}");
        }
        assert_eq!(span(&l.points, |p| p.0), (0.0, 6.0));
        // Higher values (y > 1.25) on the left: the line runs towards +x.
        assert_eq!(l.points[0].0, 0.0);
    }

    #[test]
    fn circle_is_one_closed_loop_at_the_radius() {
        let (n, c, r) = (41, 20.0, 12.0);
        let v = grid(n, n, |i, j| (i as f64 - c).hypot(j as f64 - c));
        let lines = contour_lines(&v, n, n, r);
        assert_eq!(lines.len(), 1);
        let l = &lines[0];
        assert!(l.closed);
        // About one crossing per grid line cut: 4 quadrants x 2 x 12 = 96.
        assert!(l.points.len() > 50, "{}", l.points.len());
        // Along an edge at distance d from the centre, the cone's value is
        // sqrt(x^2 + d^2), convex with second derivative d^2 / rho^3 <=
        // 1 / rho; linear interpolation over a unit edge therefore
        // overestimates it by at most 1 / (8 rho) < 1 / 88 ~ 0.0114 (rho >=
        // 11 here), and is exact on the axes (d = 0). So every point lies on
        // or just inside the circle: radius in [12 - 0.0114, 12].
        for p in &l.points {
            let rho = (p.0 - c).hypot(p.1 - c);
            assert!((rho - r).abs() < 0.05, "{p:?} at radius {rho}");
            assert!(
                rho <= r + 1e-9 && rho >= r - 0.0115,
                "{p:?} at radius {rho}"
            );
        }
        // Higher values outside, on the left: clockwise, negative area.
        let a = signed_area(&l.points);
        assert!(
            a < 0.0 && (a.abs() / (PI * r * r) - 1.0).abs() < 0.01,
            "{a}"
        );
        // Consecutive points (including the closing pair) within a square.
        for k in 0..l.points.len() {
            let (a, b) = (l.points[k], l.points[(k + 1) % l.points.len()]);
            assert!((a.0 - b.0).abs() <= 1.0 && (a.1 - b.1).abs() <= 1.0);
        }
    }

    #[test]
    fn two_bumps_give_two_closed_loops() {
        let (nx, ny) = (41, 21);
        let bump = |i: usize, j: usize, cx: f64, cy: f64| {
            (-((i as f64 - cx).powi(2) + (j as f64 - cy).powi(2)) / 20.0).exp()
        };
        let v = grid(nx, ny, |i, j| {
            bump(i, j, 10.0, 10.0) + bump(i, j, 30.0, 10.0)
        });
        let lines = contour_lines(&v, nx, ny, 0.5);
        assert_eq!(lines.len(), 2, "{lines:?}");
        let mut centres: Vec<(f64, f64)> = lines
            .iter()
            .map(|l| {
                assert!(l.closed);
                // Higher values inside, on the left: counter-clockwise.
                assert!(signed_area(&l.points) > 0.0);
                centroid(&l.points)
            })
            .collect();
        centres.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (got, want) in centres.iter().zip([(10.0, 10.0), (30.0, 10.0)]) {
            assert!(
                (got.0 - want.0).abs() < 0.1 && (got.1 - want.1).abs() < 0.1,
                "{got:?}"
            );
        }
    }

    #[test]
    fn nan_cell_breaks_the_line_and_nothing_enters_its_squares() {
        let (nx, ny) = (6, 7);
        let mut v = grid(nx, ny, |i, _| i as f64);
        v[3 * nx + 2] = f64::NAN; // cell (2, 3), next to the line x = 2.5
        let lines = contour_lines(&v, nx, ny, 2.5);
        assert_eq!(lines.len(), 2, "{lines:?}");
        for l in &lines {
            assert!(!l.closed);
            assert_eq!(l.points.len(), 3);
            for p in &l.points {
                assert!((p.0 - 2.5).abs() < 1e-12);
                // The four squares around (2, 3) cover [1, 3] x [2, 4]:
                // points may touch its border, never its interior.
                let inside = p.0 > 1.0 && p.0 < 3.0 && p.1 > 2.0 && p.1 < 4.0;
                assert!(!inside, "{p:?}");
            }
        }
        let mut spans: Vec<(f64, f64)> = lines.iter().map(|l| span(&l.points, |p| p.1)).collect();
        spans.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(spans, [(0.0, 2.0), (4.0, 6.0)]);
        // A diverged (infinite) cell is a hole too.
        v[3 * nx + 2] = f64::INFINITY;
        assert_eq!(contour_lines(&v, nx, ny, 2.5).len(), 2);
    }

    fn as_sets(lines: &[Polyline]) -> Vec<Vec<(f64, f64)>> {
        let mut s: Vec<Vec<(f64, f64)>> = lines
            .iter()
            .map(|l| {
                let mut p = l.points.clone();
                p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
                p
            })
            .collect();
        s.sort_by(|a, b| a[0].0.total_cmp(&b[0].0).then(a[0].1.total_cmp(&b[0].1)));
        s
    }

    #[test]
    fn saddle_is_resolved_by_the_mean_of_the_corners() {
        // v(0,0) = 1, v(1,0) = 0, v(0,1) = 0, v(1,1) = 1.
        let v = [1.0, 0.0, 0.0, 1.0];
        // Mean 0.5 >= level 0.5: centre above, the two above corners (0,0)
        // and (1,1) are connected; the segments cut off the below corners
        // (1,0) and (0,1).
        let lines = contour_lines(&v, 2, 2, 0.5);
        assert_eq!(lines.len(), 2);
        assert!(lines.iter().all(|l| !l.closed && l.points.len() == 2));
        assert_eq!(
            as_sets(&lines),
            [vec![(0.0, 0.5), (0.5, 1.0)], vec![(0.5, 0.0), (1.0, 0.5)]]
        );
        // Orientation: around the cut-off below corner (1, 0), higher values
        // on the left (the below corner on the right) means running from
        // the bottom edge to the right edge.
        let l = lines
            .iter()
            .find(|l| l.points.contains(&(1.0, 0.5)))
            .unwrap();
        assert_eq!(l.points, [(0.5, 0.0), (1.0, 0.5)]);
        // Mean 0.5 < level 0.6: centre below, the above corners (0,0) and
        // (1,1) are cut off.
        let lines = contour_lines(&v, 2, 2, 0.6);
        assert_eq!(lines.len(), 2);
        let sets = as_sets(&lines);
        let near = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() + (a.1 - b.1).abs() < 1e-12;
        assert!(
            near(sets[0][0], (0.0, 0.4)) && near(sets[0][1], (0.4, 0.0)),
            "{sets:?}"
        );
        assert!(
            near(sets[1][0], (0.6, 1.0)) && near(sets[1][1], (1.0, 0.6)),
            "{sets:?}"
        );
        // The other saddle (case 10) mirrors it.
        let lines = contour_lines(&[0.0, 1.0, 1.0, 0.0], 2, 2, 0.5);
        assert_eq!(
            as_sets(&lines),
            [vec![(0.0, 0.5), (0.5, 0.0)], vec![(0.5, 1.0), (1.0, 0.5)]]
        );
    }

    #[test]
    fn a_value_equal_to_the_level_counts_as_above() {
        // v(0,0) = 0, v(1,0) = 1, v(0,1) = 0, v(1,1) = 1 at level 1: the
        // right column is "above", so the line runs along x = 1 (t = 1).
        let lines = contour_lines(&[0.0, 1.0, 0.0, 1.0], 2, 2, 1.0);
        assert_eq!(lines.len(), 1);
        assert_eq!(lines[0].points, [(1.0, 1.0), (1.0, 0.0)]);
        // An isolated corner exactly at the level: zero-size loop, dropped.
        let v = grid(3, 3, |i, j| if (i, j) == (1, 1) { 1.0 } else { 0.0 });
        assert!(contour_lines(&v, 3, 3, 1.0).is_empty());
        // All values equal to the level: all above, no line.
        assert!(contour_lines(&[2.0; 9], 3, 3, 2.0).is_empty());
    }

    #[test]
    fn degenerate_inputs_give_no_lines_and_no_panic() {
        let v = grid(4, 3, |i, j| (i + j) as f64);
        assert!(contour_lines(&v, 4, 3, f64::NAN).is_empty());
        assert!(contour_lines(&v, 4, 3, f64::INFINITY).is_empty());
        assert!(contour_lines(&v, 4, 3, f64::NEG_INFINITY).is_empty());
        assert!(contour_lines(&v, 3, 3, 1.5).is_empty(), "length mismatch");
        assert!(contour_lines(&v, 12, 1, 1.5).is_empty(), "one row");
        assert!(contour_lines(&v, 1, 12, 1.5).is_empty(), "one column");
        assert!(contour_lines(&[], 0, 0, 1.5).is_empty());
        assert!(contour_lines(&[], 0, 5, 1.5).is_empty());
        assert!(contour_lines(&v, usize::MAX, 2, 1.5).is_empty(), "overflow");
        assert!(contour_lines(&[f64::NAN; 12], 4, 3, 1.5).is_empty());
        // Extreme magnitudes: differences overflow, points stay in range.
        let big = [f64::MAX, -f64::MAX, -f64::MAX, f64::MAX];
        for l in contour_lines(&big, 2, 2, 0.0) {
            for p in l.points {
                assert!((0.0..=1.0).contains(&p.0) && (0.0..=1.0).contains(&p.1));
            }
        }
    }

    #[test]
    fn round_levels_use_1_2_5_steps_strictly_inside() {
        let tenths: Vec<f64> = (1..10).map(|k| k as f64 / 10.0).collect();
        assert_eq!(round_levels(0.0, 1.0, 10), tenths);
        assert_eq!(round_levels(0.0, 1.0, 9), tenths);
        assert_eq!(round_levels(0.0, 1.0, 5), [0.2, 0.4, 0.6, 0.8]);
        assert_eq!(round_levels(0.0, 1.0, 1), [0.5]);
        assert_eq!(round_levels(1.0, 0.0, 5), [0.2, 0.4, 0.6, 0.8], "swapped");
        assert_eq!(round_levels(-3.7, -1.2, 10), [-3.5, -3.0, -2.5, -2.0, -1.5]);
        assert_eq!(round_levels(-1.0, 1.0, 3), [-0.5, 0.0, 0.5]);
        assert_eq!(
            round_levels(120.0, 180.0, 5),
            [130.0, 140.0, 150.0, 160.0, 170.0]
        );
        assert!(round_levels(2.0, 2.0, 10).is_empty());
        assert!(round_levels(f64::NAN, 1.0, 10).is_empty());
        assert!(round_levels(0.0, f64::NAN, 10).is_empty());
        assert!(round_levels(0.0, f64::INFINITY, 10).is_empty());
        assert!(round_levels(0.0, 1.0, 0).is_empty());
        // Wide, tiny and huge-count ranges: bounded, sorted, inside.
        for (lo, hi, max) in [
            (-f64::MAX, f64::MAX, 7),
            (1.0, 1.0 + 1e-15, 4),
            (0.0, 5e-324, 3),
            (0.0, 1.0, usize::MAX),
            (1e-300, 3e-300, 6),
        ] {
            let l = round_levels(lo, hi, max);
            assert!(l.len() <= max.min(MAX_ROUND_LEVELS));
            assert!(l.iter().all(|&v| v > lo && v < hi), "{lo} {hi} {l:?}");
            assert!(l.windows(2).all(|w| w[0] < w[1]));
        }
        assert_eq!(round_levels(0.0, 1.0, usize::MAX).len(), 999);
    }

    #[test]
    fn random_fields_give_well_formed_lines() {
        let (nx, ny) = (30, 20);
        let mut state: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = || {
            // Knuth's MMIX LCG; the top 53 bits give a uniform [0, 1).
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut v: Vec<f64> = (0..nx * ny).map(|_| next()).collect();
        // The second field also has holes.
        let mut holed = v.clone();
        for k in (7..nx * ny).step_by(41) {
            holed[k] = if k % 2 == 0 {
                f64::NAN
            } else {
                f64::NEG_INFINITY
            };
        }
        // A few corners exactly at a level, to exercise the tie rule.
        v[5] = 0.5;
        v[nx * 3 + 4] = 0.5;
        for field in [&v, &holed] {
            let mut total = 0;
            for level in [0.1, 0.3, 0.5, 0.7, 0.9] {
                let lines = contour_lines(field, nx, ny, level);
                total += lines.len();
                for l in &lines {
                    assert!(l.points.len() >= 2);
                    if l.closed {
                        assert!(l.points.len() >= 3);
                        assert_ne!(l.points.first(), l.points.last());
                    }
                    for p in &l.points {
                        assert!(p.0 >= 0.0 && p.0 <= (nx - 1) as f64, "{p:?}");
                        assert!(p.1 >= 0.0 && p.1 <= (ny - 1) as f64, "{p:?}");
                        // Every point lies on a grid line (an edge).
                        assert!(p.0.fract() == 0.0 || p.1.fract() == 0.0, "{p:?}");
                    }
                    let n = l.points.len();
                    let pairs = if l.closed { n } else { n - 1 };
                    for k in 0..pairs {
                        let (a, b) = (l.points[k], l.points[(k + 1) % n]);
                        assert!(
                            (a.0 - b.0).abs() <= 1.0 && (a.1 - b.1).abs() <= 1.0,
                            "{a:?} {b:?}"
                        );
                    }
                    // Open lines end on the border or next to a hole.
                    if !l.closed && std::ptr::eq(field, &v) {
                        for p in [l.points[0], l.points[n - 1]] {
                            let border = p.0 == 0.0
                                || p.1 == 0.0
                                || p.0 == (nx - 1) as f64
                                || p.1 == (ny - 1) as f64;
                            assert!(border, "open line ends inside the map at {p:?}");
                        }
                    }
                }
            }
            assert!(total > 20, "a noise field has many lines: {total}");
        }
    }
}
