//! Eigenvalues of the linearised equations of motion by a path that always ends: an
//! answer or a stated failure, never an endless loop.
//!
//! nalgebra's `complex_eigenvalues()` runs its shifted QR iteration without a cap and
//! can cycle for ever on some matrices (nalgebra issues #611, #764, #1528; railsweep
//! issue 7 found it on Cho & Kwak's full car with IRWs and on bogies at low conicity).
//! [`eigenvalues`] therefore:
//!
//! 1. **isolates** eigenvalues that need no iteration: a state whose row or column is
//!    zero off the diagonal (a free wheel-spin state, a clutch deflection nothing feeds
//!    back from) contributes its diagonal entry as an eigenvalue and is removed,
//!    repeatedly (LAPACK `gebal`'s permutation step);
//! 2. **balances** what is left by powers of two (Parlett & Reinsch 1969, LAPACK
//!    `gebal`'s scaling step), which changes no eigenvalue and no bit of rounding in the
//!    scaling itself, but equalises row and column norms so that the QR iteration's
//!    convergence tests are meaningful; at most [`MAX_BALANCE_SWEEPS`] sweeps;
//! 3. runs nalgebra's real Schur decomposition with an iteration cap
//!    (`Schur::try_new(m, eps, 100 n)`);
//! 4. if that gives up, runs a second algorithm: the Francis double-shift QR iteration
//!    on the Hessenberg form with the exceptional shifts of EISPACK's `hqr` (Wilkinson
//!    & Reinsch 1971, as in Press et al., *Numerical Recipes*, §11.6), which break the
//!    cycles of the plain shift strategy; at most [`HQR_ITERATIONS`] iterations per
//!    eigenvalue;
//! 5. and otherwise reports [`EigenError::NoConvergence`].

use nalgebra::DMatrix;

/// Most sweeps of the balancing loop (it converges in a handful).
pub const MAX_BALANCE_SWEEPS: usize = 64;
/// Most QR iterations per eigenvalue in the fallback [`hqr`] (EISPACK's 30).
pub const HQR_ITERATIONS: usize = 30;
/// nalgebra's Schur iteration is capped at this many iterations per row.
pub const SCHUR_ITERATIONS_PER_ROW: usize = 100;

/// Which algorithm produced a spectrum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Every eigenvalue isolated by the permutation step (no iteration needed).
    Isolated,
    /// nalgebra's real Schur decomposition, after isolation and balancing.
    Schur,
    /// The Francis double-shift QR iteration with exceptional shifts ([`hqr`]).
    Hqr,
}

/// The eigenvalues of a real matrix, as (re, im) pairs, and how they were found.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    /// Every eigenvalue (complex ones in conjugate pairs), in no particular order.
    pub values: Vec<(f64, f64)>,
    /// The algorithm that found those not isolated.
    pub method: Method,
    /// How many eigenvalues the isolation step took off.
    pub isolated: usize,
}

/// Why [`eigenvalues`] found no spectrum.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EigenError {
    /// An entry of the matrix is NaN or infinite.
    #[error("the {n}x{n} Jacobian has a non-finite entry")]
    NonFinite {
        /// Order of the matrix.
        n: usize,
    },
    /// Neither algorithm converged within its iteration cap.
    #[error(
        "the eigenvalue iteration did not converge on the {n}x{n} Jacobian (nalgebra's Schur QR within {schur} iterations, EISPACK-style double-shift QR within {hqr} per eigenvalue)"
    )]
    NoConvergence {
        /// Order of the matrix after isolation.
        n: usize,
        /// nalgebra's cap.
        schur: usize,
        /// The fallback's cap per eigenvalue.
        hqr: usize,
    },
}

/// The eigenvalues of `a` (square), by the bounded path described in the module docs.
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Spectrum, EigenError> {
    eigenvalues_with(a, true)
}

/// [`eigenvalues`], optionally without nalgebra's Schur step (tests compare the two
/// algorithms on the same matrices).
pub fn eigenvalues_with(a: &DMatrix<f64>, use_schur: bool) -> Result<Spectrum, EigenError> {
    assert!(a.is_square(), "eigenvalues of a non-square matrix");
    let n = a.nrows();
    if a.iter().any(|x| !x.is_finite()) {
        return Err(EigenError::NonFinite { n });
    }
    let (mut values, mut rest) = isolate(a);
    let isolated = values.len();
    if rest.nrows() == 0 {
        return Ok(Spectrum {
            values,
            method: Method::Isolated,
            isolated,
        });
    }
    balance(&mut rest);
    let m = rest.nrows();
    if use_schur {
        if let Some(s) =
            nalgebra::Schur::try_new(rest.clone(), f64::EPSILON, SCHUR_ITERATIONS_PER_ROW * m)
        {
            let ev = s.complex_eigenvalues();
            if ev.iter().all(|c| c.re.is_finite() && c.im.is_finite()) {
                values.extend(ev.iter().map(|c| (c.re, c.im)));
                return Ok(Spectrum {
                    values,
                    method: Method::Schur,
                    isolated,
                });
            }
        }
    }
    let h = nalgebra::Hessenberg::new(rest).unpack_h();
    match hqr(h) {
        Some(ev) => {
            values.extend(ev);
            Ok(Spectrum {
                values,
                method: Method::Hqr,
                isolated,
            })
        }
        None => Err(EigenError::NoConvergence {
            n: m,
            schur: SCHUR_ITERATIONS_PER_ROW * m,
            hqr: HQR_ITERATIONS,
        }),
    }
}

/// Splits off the eigenvalues that need no iteration: while some row or column `j` is
/// zero off the diagonal, `a[j][j]` is an eigenvalue (a symmetric permutation puts `a`
/// in block-triangular form with a 1×1 block) and row and column `j` are removed.
/// Returns those eigenvalues and the remaining matrix. Terminates: each pass removes
/// one row and column or stops.
pub fn isolate(a: &DMatrix<f64>) -> (Vec<(f64, f64)>, DMatrix<f64>) {
    let mut keep: Vec<usize> = (0..a.nrows()).collect();
    let mut values = Vec::new();
    loop {
        let zero_off = |j: usize, row: bool| {
            keep.iter().all(|&k| {
                k == j
                    || if row {
                        a[(j, k)] == 0.0
                    } else {
                        a[(k, j)] == 0.0
                    }
            })
        };
        let found = keep
            .iter()
            .position(|&j| zero_off(j, true) || zero_off(j, false));
        match found {
            Some(pos) => {
                let j = keep.remove(pos);
                values.push((a[(j, j)], 0.0));
            }
            None => break,
        }
    }
    let m = keep.len();
    let rest = DMatrix::from_fn(m, m, |r, c| a[(keep[r], keep[c])]);
    (values, rest)
}

/// Balances `a` in place by a diagonal similarity of powers of two (EISPACK `balanc`,
/// 1-norms): row and column `i` are scaled by 1/f and f until their off-diagonal norms
/// are within a factor of 2 of each other. Powers of two make every scaling exact, so
/// the eigenvalues are those of `a`. At most [`MAX_BALANCE_SWEEPS`] sweeps.
pub fn balance(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    const RADIX: f64 = 2.0;
    for _ in 0..MAX_BALANCE_SWEEPS {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut g = r / RADIX;
            // Bounded by the exponent range: at most ~1100 doublings either way.
            while c < g && f < 1e300 {
                f *= RADIX;
                c *= RADIX * RADIX;
            }
            g = r * RADIX;
            while c > g && f > 1e-300 {
                f /= RADIX;
                c /= RADIX * RADIX;
            }
            if (c + r) / f < 0.95 * s {
                converged = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
}

/// An upper bound on the spectral radius of `a`: the largest Gershgorin disc reach,
/// max_i (|a_ii| + Σ_{j≠i} |a_ij|), after balancing (which tightens it and leaves the
/// spectrum as it is). Needs no iteration; used where the eigenvalues are not available.
pub fn spectral_radius_bound(a: &DMatrix<f64>) -> f64 {
    let mut b = a.clone();
    balance(&mut b);
    let rows = (0..b.nrows()).map(|i| b.row(i).iter().map(|x| x.abs()).sum::<f64>());
    let cols = (0..b.ncols()).map(|j| b.column(j).iter().map(|x| x.abs()).sum::<f64>());
    let r = rows.fold(0.0, f64::max);
    let c = cols.fold(0.0, f64::max);
    r.min(c)
}

fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 {
        a.abs()
    } else {
        -a.abs()
    }
}

/// Eigenvalues of an upper Hessenberg matrix by the Francis double-shift QR iteration
/// with EISPACK's exceptional shifts after 10 and 20 iterations without a deflation
/// (Wilkinson & Reinsch 1971, procedure `hqr`; the 0-based transcription of Press et
/// al., *Numerical Recipes in C*, 2nd ed., §11.6, with double-precision deflation tests
/// `|h| ≤ ε s`). `None` when an eigenvalue takes more than [`HQR_ITERATIONS`]
/// iterations.
pub fn hqr(mut a: DMatrix<f64>) -> Option<Vec<(f64, f64)>> {
    let n = a.nrows();
    let mut wr = vec![0.0; n];
    let mut wi = vec![0.0; n];
    if n == 0 {
        return Some(Vec::new());
    }
    let eps = f64::EPSILON;
    let mut anorm = 0.0;
    for i in 0..n {
        for j in i.saturating_sub(1)..n {
            anorm += a[(i, j)].abs();
        }
    }
    let mut nn = n as isize - 1;
    let mut t = 0.0;
    let mut its = 0;
    while nn >= 0 {
        let nu = nn as usize;
        // Look for a single small subdiagonal element.
        let mut l = nu;
        while l >= 1 {
            let mut s = a[(l - 1, l - 1)].abs() + a[(l, l)].abs();
            if s == 0.0 {
                s = anorm;
            }
            if a[(l, l - 1)].abs() <= eps * s {
                a[(l, l - 1)] = 0.0;
                break;
            }
            l -= 1;
        }
        let mut x = a[(nu, nu)];
        if l == nu {
            // One root.
            wr[nu] = x + t;
            wi[nu] = 0.0;
            nn -= 1;
            its = 0;
            continue;
        }
        let mut y = a[(nu - 1, nu - 1)];
        let mut w = a[(nu, nu - 1)] * a[(nu - 1, nu)];
        if l == nu - 1 {
            // Two roots.
            let p = 0.5 * (y - x);
            let q = p * p + w;
            let mut z = q.abs().sqrt();
            x += t;
            if q >= 0.0 {
                z = p + sign(z, p);
                wr[nu - 1] = x + z;
                wr[nu] = x + z;
                if z != 0.0 {
                    wr[nu] = x - w / z;
                }
                wi[nu - 1] = 0.0;
                wi[nu] = 0.0;
            } else {
                wr[nu - 1] = x + p;
                wr[nu] = x + p;
                wi[nu - 1] = -z;
                wi[nu] = z;
            }
            nn -= 2;
            its = 0;
            continue;
        }
        if its == HQR_ITERATIONS {
            return None;
        }
        if its == 10 || its == 20 {
            // Exceptional shift.
            t += x;
            for i in 0..=nu {
                a[(i, i)] -= x;
            }
            let s = a[(nu, nu - 1)].abs() + a[(nu - 1, nu - 2)].abs();
            x = 0.75 * s;
            y = x;
            w = -0.4375 * s * s;
        }
        its += 1;
        // Form the shift and look for two consecutive small subdiagonal elements.
        let mut m = nu - 2;
        let (mut p, mut q, mut r);
        loop {
            let z = a[(m, m)];
            let rr = x - z;
            let ss = y - z;
            p = (rr * ss - w) / a[(m + 1, m)] + a[(m, m + 1)];
            q = a[(m + 1, m + 1)] - z - rr - ss;
            r = a[(m + 2, m + 1)];
            let s = p.abs() + q.abs() + r.abs();
            p /= s;
            q /= s;
            r /= s;
            if m == l {
                break;
            }
            let u = a[(m, m - 1)].abs() * (q.abs() + r.abs());
            let v = p.abs() * (a[(m - 1, m - 1)].abs() + z.abs() + a[(m + 1, m + 1)].abs());
            if u <= eps * v {
                break;
            }
            m -= 1;
        }
        for i in m + 2..=nu {
            a[(i, i - 2)] = 0.0;
            if i != m + 2 {
                a[(i, i - 3)] = 0.0;
            }
        }
        // Double QR step on rows l..=nn and columns m..=nn.
        let mut k = m;
        while k < nu {
            if k != m {
                p = a[(k, k - 1)];
                q = a[(k + 1, k - 1)];
                r = 0.0;
                if k != nu - 1 {
                    r = a[(k + 2, k - 1)];
                }
                x = p.abs() + q.abs() + r.abs();
                if x != 0.0 {
                    p /= x;
                    q /= x;
                    r /= x;
                }
            }
            let s = sign((p * p + q * q + r * r).sqrt(), p);
            if s != 0.0 {
                if k == m {
                    if l != m {
                        a[(k, k - 1)] = -a[(k, k - 1)];
                    }
                } else {
                    a[(k, k - 1)] = -s * x;
                }
                p += s;
                x = p / s;
                y = q / s;
                let z = r / s;
                q /= p;
                r /= p;
                for j in k..=nu {
                    let mut pp = a[(k, j)] + q * a[(k + 1, j)];
                    if k != nu - 1 {
                        pp += r * a[(k + 2, j)];
                        a[(k + 2, j)] -= pp * z;
                    }
                    a[(k + 1, j)] -= pp * y;
                    a[(k, j)] -= pp * x;
                }
                let mmin = nu.min(k + 3);
                for i in l..=mmin {
                    let mut pp = x * a[(i, k)] + y * a[(i, k + 1)];
                    if k != nu - 1 {
                        pp += z * a[(i, k + 2)];
                        a[(i, k + 2)] -= pp * r;
                    }
                    a[(i, k + 1)] -= pp * q;
                    a[(i, k)] -= pp;
                }
            }
            k += 1;
        }
    }
    Some(wr.into_iter().zip(wi).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sorted for comparison: by real part, then imaginary part.
    fn sorted(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        v
    }

    fn close(a: &[(f64, f64)], b: &[(f64, f64)], tol: f64) -> bool {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x.0 - y.0).abs() <= tol && (x.1 - y.1).abs() <= tol)
    }

    /// The companion matrix of Π (x − r_k) for real roots and of (x² − 2 a x + a² + b²)
    /// pairs has exactly those roots.
    #[test]
    fn companion_matrix_of_known_roots() {
        // (x - 1)(x + 2)(x - 3)(x^2 + 2x + 5) -> roots 1, -2, 3, -1 ± 2i
        // expanded: x^5 + 0 x^4 - 2 x^3 - 4 x^2 + 29 x - 30? computed below numerically.
        let roots = [
            (1.0, 0.0),
            (-2.0, 0.0),
            (3.0, 0.0),
            (-1.0, 2.0),
            (-1.0, -2.0),
        ];
        // polynomial coefficients by multiplying out, complex arithmetic.
        let mut c: Vec<(f64, f64)> = vec![(1.0, 0.0)];
        for &(rr, ri) in &roots {
            let mut next = vec![(0.0, 0.0); c.len() + 1];
            for (k, &(cr, ci)) in c.iter().enumerate() {
                next[k].0 += cr;
                next[k].1 += ci;
                next[k + 1].0 -= cr * rr - ci * ri;
                next[k + 1].1 -= cr * ri + ci * rr;
            }
            c = next;
        }
        let n = roots.len();
        let m = DMatrix::from_fn(n, n, |i, j| {
            if i == 0 {
                -c[j + 1].0
            } else if i == j + 1 {
                1.0
            } else {
                0.0
            }
        });
        let want = sorted(roots.to_vec());
        for schur in [true, false] {
            let got = sorted(eigenvalues_with(&m, schur).unwrap().values);
            assert!(
                close(&got, &want, 1e-9),
                "schur={schur}: {got:?} vs {want:?}"
            );
        }
    }

    /// Both algorithms agree on random dense matrices (independent methods).
    #[test]
    fn hqr_agrees_with_nalgebra_schur_on_random_matrices() {
        let mut rng = crate::consistency::SplitMix64(0xE16E);
        for n in [3, 5, 8, 13, 21, 30] {
            for _ in 0..20 {
                let m = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
                let a = sorted(eigenvalues_with(&m, true).unwrap().values);
                let b = sorted(eigenvalues_with(&m, false).unwrap().values);
                assert!(close(&a, &b, 1e-8), "n={n}: {a:?} vs {b:?}");
                let trace: f64 = (0..n).map(|i| m[(i, i)]).sum();
                let sum: f64 = b.iter().map(|x| x.0).sum();
                assert!(
                    (trace - sum).abs() < 1e-9 * n as f64,
                    "trace {trace} vs {sum}"
                );
            }
        }
    }

    #[test]
    fn zero_rows_and_columns_are_isolated() {
        // Row 1 zero off the diagonal, column 3 zero off the diagonal.
        let m = DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 2.0, 1.0, 0.0, //
                0.0, -3.0, 0.0, 0.0, //
                -5.0, 1.0, -1.0, 0.0, //
                1.0, 1.0, 1.0, 7.0,
            ],
        );
        let s = eigenvalues(&m).unwrap();
        assert_eq!(s.isolated, 2);
        let want = sorted(vec![
            (-3.0, 0.0),
            (7.0, 0.0),
            (-0.5, 19f64.sqrt() / 2.0),
            (-0.5, -19f64.sqrt() / 2.0),
        ]);
        assert!(close(&sorted(s.values), &want, 1e-12));
    }

    #[test]
    fn balancing_keeps_the_eigenvalues() {
        let mut m = DMatrix::from_row_slice(3, 3, &[1.0, 1e6, 0.0, 1e-6, 2.0, 1e8, 0.0, 1e-8, 3.0]);
        let before = sorted(eigenvalues_with(&m, false).unwrap().values);
        balance(&mut m);
        assert!(m.iter().all(|x| x.abs() < 1e3), "balanced: {m}");
        let after = sorted(hqr(nalgebra::Hessenberg::new(m).unpack_h()).unwrap());
        assert!(close(&before, &after, 1e-9), "{before:?} vs {after:?}");
    }

    /// Regression (issue 7): the Jacobian of Cho & Kwak's bogie at conicity 0.1213,
    /// `primary.kx` 2.51 MN/m and 1 m/s (a point of the quickstart grid's critical-speed
    /// scan) defeats nalgebra's Schur iteration, raw and balanced; before the cap its
    /// `complex_eigenvalues` cycled for ever there. The fallback solves it, and each
    /// eigenvalue it returns is verified independently: J − λI is singular (its
    /// smallest singular value is at rounding level relative to ‖J‖).
    #[test]
    fn the_matrix_that_hung_nalgebra_is_solved_by_the_fallback() {
        use crate::params::P;
        use nalgebra::Complex;
        let mut p = crate::presets::params("cho-kwak-2012").unwrap();
        p.set(P::Vehicle, 1.0).unwrap();
        p.set(P::Conicity, 0.02 + (0.4 - 0.02) * 4.0 / 15.0)
            .unwrap();
        p.set(P::PrimaryKx, 1e5 * 1e3f64.powf(7.0 / 15.0)).unwrap();
        let j = crate::stability::linearise(&p, 1.0).unwrap().jacobian;
        let n = j.nrows();
        assert!(
            nalgebra::Schur::try_new(j.clone(), f64::EPSILON, 100 * n).is_none(),
            "nalgebra now converges here: find another regression matrix"
        );
        let s = eigenvalues(&j).unwrap();
        assert_eq!(s.method, Method::Hqr);
        assert_eq!(s.values.len(), n);
        let norm = j.norm();
        for &(re, im) in &s.values {
            let a = DMatrix::from_fn(n, n, |r, c| {
                Complex::new(
                    j[(r, c)] - if r == c { re } else { 0.0 },
                    if r == c { -im } else { 0.0 },
                )
            });
            let sv = a.singular_values();
            let smallest = sv.iter().cloned().fold(f64::INFINITY, f64::min);
            assert!(
                smallest <= 1e-9 * norm,
                "λ = {re} + {im}i: σ_min {smallest:e}, ‖J‖ {norm:e}"
            );
        }
        let trace: f64 = (0..n).map(|i| j[(i, i)]).sum();
        let sum: f64 = s.values.iter().map(|v| v.0).sum();
        assert!((trace - sum).abs() <= 1e-9 * norm, "trace {trace} vs {sum}");
    }

    #[test]
    fn non_finite_matrix_is_an_error_not_a_hang() {
        let m = DMatrix::from_row_slice(2, 2, &[1.0, f64::NAN, 0.0, 1.0]);
        assert_eq!(eigenvalues(&m), Err(EigenError::NonFinite { n: 2 }));
    }

    #[test]
    fn spectral_radius_bound_is_an_upper_bound() {
        let mut rng = crate::consistency::SplitMix64(7);
        for _ in 0..50 {
            let m = DMatrix::from_fn(6, 6, |_, _| rng.uniform(-10.0, 10.0));
            let radius = eigenvalues(&m)
                .unwrap()
                .values
                .iter()
                .map(|&(r, i)| r.hypot(i))
                .fold(0.0, f64::max);
            assert!(spectral_radius_bound(&m) >= radius * (1.0 - 1e-12));
        }
    }
}
