//! Contact geometry from wheel and rail profiles in the equations of motion: the
//! tables the rigid contact search of [`crate::geometry::search`] makes, as the step
//! reads them on both back ends (docs/model.md §13.5).
//!
//! A table holds [`N_FN`] functions of the lateral displacement relative to the rails
//! y_r, each piecewise linear on a uniform grid y_k = y0 + k·dy (k = 0 … rows − 1).
//! Row k stores y_k and, per function, its value at y_k and its slope to the next row,
//! so that a lookup is
//!
//! ```text
//! k = floor(min(max((y_r − y0)/dy, 0), rows − 1)),   f(y_r) = a_k + s_k · (y_r − y_k)
//! ```
//!
//! — a clamp, a floor, gathers and one multiply–add per function, operations both back
//! ends perform identically ([`Real::floor`], [`Real::gather`]); beyond the grid the
//! first and last segments extend linearly (a wheelset that far out is flagged by the
//! divergence bound, which the vehicle sets to the table's range).
//!
//! The functions (left wheel L at +b, right R; angles in the track frame, positive when
//! the contact normal leans toward the track centre, [`crate::geometry::search::ContactPoint`]):
//!
//! | # | function | cone model equivalent |
//! |---|---|---|
//! | 0 | ρ_L = (r_L − r_c)/r_c, r_c the centred wheelset's rolling radius | λ y / r0 |
//! | 1 | ρ_R = (r_R − r_c)/r_c | −λ y / r0 |
//! | 2 | tan γ_L | λ + λ y / b |
//! | 3 | tan γ_R | λ − λ y / b |
//! | 4 | dφ/dy (roll per lateral displacement) | λ / b |
//! | 5 | sin γ_L / r_L (spin creepage of the contact angle) | (none: dropped by Cho & Kwak) |
//! | 6 | sin γ_R / r_R | (none) |
//! | 7–10 | f11, f22, f23, f33 of the left wheel relative to the centred wheelset's | 1 |
//! | 11–14 | the same for the right wheel | 1 |
//! | 15, 16 | cos γ_L, cos γ_R | 1 (small angles) |
//! | 17, 18 | s_L, s_R: the contact point on each wheel's profile from its taping line, positive toward the field side [m] (for the results, not the forces) | −y, +y |
//!
//! The cone column is Cho & Kwak's linearised cone: small contact angles (cos γ = 1,
//! tan γ = λ ± λy/b, their gravitational stiffnesses W λ/b and W λ b), no spin from
//! the contact angle. Through [`super::contact::profile_contact`] it reproduces the cone
//! model to rounding (tests/it/profiles.rs).
//!
//! The creep-coefficient ratios come from Hertz (the contact's normal load P/cos γ, the
//! wheel's rolling and lateral curvatures and the rail's) and Kalker's table
//! ([`super::hertz`]); they are independent of the wheel load P and of Young's modulus,
//! so one table serves every load: the variant's own `creep.*` coefficients are those
//! of the centred wheelset and the table scales them.
//!
//! Tables live for the process: [`intern`] builds each distinct geometry once and keeps
//! it (a sweep over rail inclination makes one per value), and a variant carries a
//! [`TableRef`] to it. The GPU back end packs the tables a job uses into one buffer.

use super::real::Real;
use crate::geometry::search::{ContactPoint, ContactState, Pair, SearchError};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

/// Functions per table row.
pub const N_FN: usize = 19;
/// Scalars per row: y_k, then (value, slope) per function.
pub const STRIDE: usize = 1 + 2 * N_FN;
/// Function indices (columns of [`Geometry`]).
pub mod col {
    /// (r_L − r0)/r0.
    pub const RHO_L: usize = 0;
    /// (r_R − r0)/r0.
    pub const RHO_R: usize = 1;
    /// tan γ_L.
    pub const TAN_L: usize = 2;
    /// tan γ_R.
    pub const TAN_R: usize = 3;
    /// dφ/dy.
    pub const ROLL_Y: usize = 4;
    /// sin γ_L / r_L [1/m].
    pub const SPIN_L: usize = 5;
    /// sin γ_R / r_R [1/m].
    pub const SPIN_R: usize = 6;
    /// First of the left wheel's four creep-coefficient ratios.
    pub const CREEP_L: usize = 7;
    /// First of the right wheel's four.
    pub const CREEP_R: usize = 11;
    /// cos γ_L.
    pub const COS_L: usize = 15;
    /// cos γ_R.
    pub const COS_R: usize = 16;
    /// s_L: the left contact point on the wheel profile from the taping line, positive
    /// toward the field side [m] ([`crate::geometry::search::ContactPoint::s`]).
    pub const POS_L: usize = 17;
    /// s_R, the same on the right wheel [m].
    pub const POS_R: usize = 18;
}

/// Most distinct tables one process keeps (each 481 rows × 39 × (8 + 4) B ≈ 225 KB, so
/// at most about 230 MB): a sweep over more geometries than this (e.g. 10 gauges × 10
/// inclinations × 10 flange-back distances is 1,000) is refused with a message, not
/// allowed to grow without bound.
pub const MAX_TABLES: usize = 1024;

/// One contact table, in `f64` (for the `f64` oracle: eigenvalues, references) and the
/// same numbers rounded to `f32` (what both back ends' `f32` steps read).
#[derive(Debug)]
pub struct TableData {
    /// What it was built from (for messages and the GPU's de-duplication).
    pub key: String,
    /// Number of rows.
    pub rows: usize,
    /// First grid point y0 [m].
    pub y0: f64,
    /// Grid step dy [m].
    pub dy: f64,
    /// Rows × [`STRIDE`], row-major.
    pub f64s: Vec<f64>,
    /// The same, rounded to `f32`.
    pub f32s: Vec<f32>,
}

impl TableData {
    /// A table from its rows of (y_k, function values at y_k); slopes are taken to the
    /// next row (the last row repeats the previous slope).
    pub fn from_nodes(key: String, y0: f64, dy: f64, values: &[[f64; N_FN]]) -> TableData {
        let rows = values.len();
        assert!(rows >= 2, "a table needs two rows");
        let mut f64s = Vec::with_capacity(rows * STRIDE);
        for k in 0..rows {
            let (lo, hi) = if k + 1 < rows { (k, k + 1) } else { (k - 1, k) };
            f64s.push(y0 + k as f64 * dy);
            for (j, &v) in values[k].iter().enumerate() {
                f64s.push(v);
                f64s.push((values[hi][j] - values[lo][j]) / dy);
            }
        }
        TableData::from_rows(key, rows, y0, dy, f64s)
    }

    /// The exactly linear table of the cone model, f_j(y) = a_j + s_j y, every row
    /// referred to y = 0 (a_k = a_j, s_k = s_j, y_k = 0), so that a lookup computes
    /// a_j + s_j (y − 0): the cone model's own expression ([`cone_coefficients`]).
    pub fn linear(
        key: String,
        y0: f64,
        dy: f64,
        rows: usize,
        a: [f64; N_FN],
        s: [f64; N_FN],
    ) -> TableData {
        let mut row = Vec::with_capacity(STRIDE);
        row.push(0.0);
        for (a, s) in a.iter().zip(&s) {
            row.push(*a);
            row.push(*s);
        }
        TableData::from_rows(key, rows, y0, dy, row.repeat(rows))
    }

    /// The table of `rows` rows × [`STRIDE`] values `f64s`, with their `f32` copy.
    fn from_rows(key: String, rows: usize, y0: f64, dy: f64, f64s: Vec<f64>) -> TableData {
        let f32s = f64s.iter().map(|&x| x as f32).collect();
        TableData {
            key,
            rows,
            y0,
            dy,
            f64s,
            f32s,
        }
    }

    /// The function values at grid row k (the nodes).
    pub fn node(&self, k: usize) -> [f64; N_FN] {
        std::array::from_fn(|j| self.f64s[k * STRIDE + 1 + 2 * j])
    }

    /// The largest |y| the grid covers [m].
    pub fn y_max(&self) -> f64 {
        (-self.y0).min(self.y0 + (self.rows - 1) as f64 * self.dy)
    }
}

/// A variant's handle on its table (`Copy`, compared by address). The default is a
/// two-row table of zeros, carried by variants that run the cone model.
#[derive(Clone, Copy)]
pub struct TableRef(pub &'static TableData);

impl TableRef {
    /// The table.
    pub fn data(self) -> &'static TableData {
        self.0
    }
}

impl Default for TableRef {
    fn default() -> Self {
        static EMPTY: OnceLock<TableData> = OnceLock::new();
        TableRef(EMPTY.get_or_init(|| {
            TableData::linear("none".into(), -1.0, 1.0, 2, [0.0; N_FN], [0.0; N_FN])
        }))
    }
}

impl PartialEq for TableRef {
    fn eq(&self, o: &Self) -> bool {
        std::ptr::eq(self.0, o.0)
    }
}

impl std::fmt::Debug for TableRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "TableRef({})", self.0.key)
    }
}

/// Why a table could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// The contact search failed inside the table's range.
    #[error("contact table for {key}: {source}")]
    Search {
        /// The geometry.
        key: String,
        /// Why.
        source: SearchError,
    },
    /// Too many distinct geometries.
    #[error("more than {MAX_TABLES} distinct wheel-rail geometries in one run: sweep fewer profile parameters")]
    TooMany,
}

/// Returns the table of `key`, building it with `build` the first time.
pub fn intern(
    key: String,
    build: impl FnOnce() -> Result<TableData, TableError>,
) -> Result<TableRef, TableError> {
    static TABLES: OnceLock<Mutex<HashMap<String, &'static TableData>>> = OnceLock::new();
    let map = TABLES.get_or_init(Default::default);
    if let Some(t) = map.lock().unwrap().get(&key) {
        return Ok(TableRef(t));
    }
    // Built outside the lock (a search takes ~0.1 s); a race builds twice, keeps one.
    let t = build()?;
    let mut m = map.lock().unwrap();
    if let Some(t) = m.get(&key) {
        return Ok(TableRef(t));
    }
    if m.len() >= MAX_TABLES {
        return Err(TableError::TooMany);
    }
    let t: &'static TableData = Box::leak(Box::new(t));
    m.insert(key, t);
    Ok(TableRef(t))
}

/// Lateral range of a profile table [m] and its grid step: ±12 mm covers flange
/// contact (S1002 on 60E1 touches the flange at 5–8 mm) and the first millimetres of
/// climbing; 0.05 mm resolves the tread's contact jumps.
pub const PROFILE_Y_MAX: f64 = 0.012;
/// Grid step of a profile table [m].
pub const PROFILE_DY: f64 = 5e-5;

/// The contact table of a profile pair: the search of [`Pair::table`] over ±`y_max` in
/// steps `dy`, turned into the [`N_FN`] functions (see the module doc).
pub fn from_pair(key: String, pair: &Pair, y_max: f64, dy: f64) -> Result<TableData, TableError> {
    let n = 2 * (y_max / dy).round() as usize;
    let t = pair.table(y_max, n).map_err(|source| TableError::Search {
        key: key.clone(),
        source,
    })?;
    let rows = &t.rows;
    let centre = t.centre();
    // Radii are referred to the centred wheelset's rolling radius (the contact need not
    // lie on the taping line), so that the centred wheelset rolls without creep.
    let r0 = centre.left.radius;
    let c0 = [creep_of(&centre.left), creep_of(&centre.right)];
    let values: Vec<[f64; N_FN]> = (0..rows.len())
        .map(|k| {
            let s: &ContactState = &rows[k];
            // dφ/dy by central differences (one-sided at the ends).
            let (lo, hi) = (k.saturating_sub(1), (k + 1).min(rows.len() - 1));
            let roll_y = (rows[hi].roll - rows[lo].roll) / (rows[hi].y - rows[lo].y);
            let cl = creep_of(&s.left);
            let cr = creep_of(&s.right);
            let mut v = [0.0; N_FN];
            v[col::RHO_L] = (s.left.radius - r0) / r0;
            v[col::RHO_R] = (s.right.radius - r0) / r0;
            v[col::TAN_L] = s.left.angle.tan();
            v[col::TAN_R] = s.right.angle.tan();
            v[col::ROLL_Y] = roll_y;
            v[col::SPIN_L] = s.left.angle.sin() / s.left.radius;
            v[col::SPIN_R] = s.right.angle.sin() / s.right.radius;
            v[col::COS_L] = s.left.angle.cos();
            v[col::COS_R] = s.right.angle.cos();
            v[col::POS_L] = s.left.s;
            v[col::POS_R] = s.right.s;
            for j in 0..4 {
                v[col::CREEP_L + j] = cl[j] / c0[0][j];
                v[col::CREEP_R + j] = cr[j] / c0[1][j];
            }
            v
        })
        .collect();
    Ok(TableData::from_nodes(
        key,
        -y_max,
        2.0 * y_max / n as f64,
        &mirrored(&values),
    ))
}

/// The rows with each right-wheel function taken from the left wheel's at −y, and dφ/dy
/// averaged over ±y: a pair of one wheel and one rail profile is mirror symmetric, and
/// so is the table. (The search's left and right answers agree to 6e-9 r0 in radius
/// and 2e-7 rad in angle at 1:40; at 1:20, in conformal flange-root contact where the
/// gap is nearly flat along the profile, to 5.9e-5 r0 and 1.2e-3 rad:
/// tests/it/profiles.rs.)
fn mirrored(v: &[[f64; N_FN]]) -> Vec<[f64; N_FN]> {
    let n = v.len();
    (0..n)
        .map(|k| {
            let (row, mirror) = (v[k], v[n - 1 - k]);
            let mut out = row;
            for (l, r) in [
                (col::RHO_L, col::RHO_R),
                (col::TAN_L, col::TAN_R),
                (col::SPIN_L, col::SPIN_R),
                (col::COS_L, col::COS_R),
                (col::POS_L, col::POS_R),
            ] {
                out[r] = mirror[l];
            }
            out[col::CREEP_R..col::CREEP_R + 4]
                .copy_from_slice(&mirror[col::CREEP_L..col::CREEP_L + 4]);
            out[col::ROLL_Y] = 0.5 * (row[col::ROLL_Y] + mirror[col::ROLL_Y]);
            out
        })
        .collect()
}

/// Kalker coefficients (f11, f22, f23, f33) of one contact point under the normal
/// load 1/cos γ (any load: only ratios are used), from its rolling radius and the two
/// profiles' lateral curvatures. A concave wheel (flange root) against a convex rail
/// gives a lateral relative curvature that is kept at least 1/(1 m), where Hertz's
/// theory of non-conformal contact ends.
fn creep_of(p: &ContactPoint) -> [f64; 4] {
    let a = 1.0 / (2.0 * p.radius) * p.angle.cos();
    let b = (0.5 * (p.wheel_curvature + p.rail_curvature)).max(0.5);
    let c = super::hertz::kalker_coefficients_ab(1.0 / p.angle.cos(), a, b, 2.1e11);
    [c.f11, c.f22, c.f23, c.f33]
}

/// The cone model's functions as (value at 0, slope) pairs, for a conicity λ, rolling
/// radius r0 and contact half gauge b (the middle column of the module doc's table).
pub fn cone_coefficients(lam: f64, r0: f64, b: f64) -> ([f64; N_FN], [f64; N_FN]) {
    let mut a = [0.0; N_FN];
    let mut s = [0.0; N_FN];
    s[col::RHO_L] = lam / r0;
    s[col::RHO_R] = -lam / r0;
    a[col::TAN_L] = lam;
    s[col::TAN_L] = lam / b;
    a[col::TAN_R] = lam;
    s[col::TAN_R] = -lam / b;
    a[col::ROLL_Y] = lam / b;
    for j in 0..4 {
        a[col::CREEP_L + j] = 1.0;
        a[col::CREEP_R + j] = 1.0;
    }
    a[col::COS_L] = 1.0;
    a[col::COS_R] = 1.0;
    // The wheelset moved by y moves each contact point by y over its wheel: toward the
    // flange (negative) on the left wheel, toward the field side on the right.
    s[col::POS_L] = -1.0;
    s[col::POS_R] = 1.0;
    (a, s)
}

/// The contact functions at one lateral displacement, as the step uses them.
#[derive(Clone, Copy, Debug)]
pub struct Geometry<R> {
    /// The [`N_FN`] function values, in [`col`] order.
    pub f: [R; N_FN],
}

/// Looks the functions up at `y_r` in the variant's table (see the module doc for the
/// operations). `y0`, `inv_dy` and `last` (rows − 1) are the variant's table constants.
#[inline(always)]
pub fn lookup<R: Real>(table: R::Table, y0: R, inv_dy: R, last: R, y_r: R) -> Geometry<R> {
    let _scope = R::scope("contact_table::lookup");
    let u = (y_r - y0) * inv_dy;
    let row = u.max(R::c(0.0)).min(last).floor();
    let yk = R::gather(table, row, 0);
    let d = y_r - yk;
    // A loop, not `std::array::from_fn`: its closure is not inlined into the CPU lanes'
    // `#[target_feature]` functions and would run the vector arithmetic as calls.
    let mut f = [d; N_FN];
    for (j, fj) in f.iter_mut().enumerate() {
        *fj = R::gather(table, row, 1 + 2 * j) + R::gather(table, row, 2 + 2 * j) * d;
    }
    Geometry { f }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tref(t: TableData) -> TableRef {
        TableRef(Box::leak(Box::new(t)))
    }

    /// A lookup reads the row the displacement falls in and interpolates it: an
    /// independent evaluation of the nodes' piecewise-linear interpolant at random
    /// points, inside, on the nodes and beyond both ends, in f64 and f32.
    #[test]
    fn lookup_interpolates_the_nodes_and_extends_the_end_segments() {
        let rows = 41;
        let (y0, dy) = (-0.01, 0.0005);
        let f = |j: usize, y: f64| ((j + 1) as f64 * 300.0 * y).sin() * (j as f64 + 0.5);
        let nodes: Vec<[f64; N_FN]> = (0..rows)
            .map(|k| std::array::from_fn(|j| f(j, y0 + k as f64 * dy)))
            .collect();
        let t = tref(TableData::from_nodes("test".into(), y0, dy, &nodes));
        let interp = |j: usize, y: f64| {
            let k = (((y - y0) / dy).floor() as i64).clamp(0, rows as i64 - 2) as usize;
            let (ya, yb) = (y0 + k as f64 * dy, y0 + (k + 1) as f64 * dy);
            nodes[k][j] + (nodes[k + 1][j] - nodes[k][j]) * (y - ya) / (yb - ya)
        };
        let seed = crate::consistency::fresh_seed();
        println!("seed {seed}");
        let mut rng = crate::consistency::SplitMix64(seed);
        let mut ys: Vec<f64> = (0..200).map(|_| rng.uniform(-0.013, 0.013)).collect();
        ys.extend((0..rows).map(|k| y0 + k as f64 * dy));
        for y in ys {
            let g = lookup::<f64>(t, y0, 1.0 / dy, (rows - 1) as f64, y);
            let g32 = lookup::<f32>(t, y0 as f32, (1.0 / dy) as f32, (rows - 1) as f32, y as f32);
            for j in 0..N_FN {
                let want = interp(j, y);
                assert!(
                    (g.f[j] - want).abs() < 1e-9,
                    "f64 fn {j} at y = {y}: {} vs {want}",
                    g.f[j]
                );
                assert!(
                    (g32.f[j] as f64 - want).abs() < 2e-4 * (1.0 + want.abs()),
                    "f32 fn {j} at y = {y}"
                );
            }
        }
        // NaN in, NaN out (never a number from a clamped row).
        let g = lookup::<f64>(t, y0, 1.0 / dy, (rows - 1) as f64, f64::NAN);
        assert!(g.f.iter().all(|v| v.is_nan()));
    }

    /// The linear (cone) table gives the cone model's expression a + s·y to the bit.
    #[test]
    fn linear_table_is_the_cone_expression_to_the_bit() {
        let (a, s) = cone_coefficients(0.2, 0.45, 0.75);
        let t = tref(TableData::linear("cone".into(), -0.012, 5e-5, 481, a, s));
        for &y in &[-0.0123, -0.004, 0.0, 1e-7, 0.0033, 0.0119, 0.02] {
            let g = lookup::<f64>(t, -0.012, 1.0 / 5e-5, 480.0, y);
            for j in 0..N_FN {
                assert_eq!(g.f[j], a[j] + s[j] * y, "fn {j} at {y}");
            }
        }
    }
}
