//! Active yaw control by linear–quadratic regulation (seed `001_6dff68fa91ac16c5.txt`,
//! *Active control of high-speed railway vehicles*: a yaw torque per wheelset from the
//! state of the linear model, the gain from the continuous-time algebraic Riccati
//! equation with the weights as design parameters).
//!
//! For ẋ = A x + B u and the cost ∫ (xᵀQx + uᵀRu) dt, the optimal feedback is
//! u = −K x with K = R⁻¹ Bᵀ P, where P = Pᵀ ≥ 0 solves
//! Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0 and makes A − B K stable. P is found here from
//! the matrix sign function of the Hamiltonian H = [[A, −B R⁻¹ Bᵀ], [−Q, −Aᵀ]]
//! (Roberts 1971; Byers 1987 for the determinant scaling): with W = sign(H), the
//! stable invariant subspace of H is the null space of W + I, so
//! [W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁], solved by least squares. The solution is
//! checked by its residual and by the closed loop's eigenvalues.
//!
//! The gain is computed and tested here; applying it in the engine (a torque per
//! wheelset in the generated kernel) is not built yet (issue 10).

use nalgebra::DMatrix;

/// Most sign-function iterations (they converge quadratically: ~10 for well-posed
/// problems; more means eigenvalues of H near the imaginary axis).
pub const MAX_ITERATIONS: usize = 100;

/// Why the Riccati equation has no usable solution.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ControlError {
    /// The matrices do not fit together.
    #[error("matrix dimensions do not fit: {0}")]
    Dimensions(String),
    /// R is not positive definite (no Cholesky factor).
    #[error("the input weight R is not positive definite")]
    InputWeight,
    /// A matrix to invert was singular: H has an eigenvalue on the imaginary axis
    /// ((A, B) not stabilisable or (A, Q) not detectable).
    #[error("the Hamiltonian has an eigenvalue on the imaginary axis: (A, B) is not stabilisable or (A, Q) not detectable")]
    Singular,
    /// The sign iteration did not settle.
    #[error("the matrix sign iteration did not converge in {0} iterations")]
    NotConverged(usize),
    /// The solution does not satisfy the equation to working accuracy.
    #[error("the Riccati residual {0:.3e} (relative) is too large")]
    Residual(f64),
    /// The closed loop is not stable.
    #[error("the closed loop A - B K has an eigenvalue with real part {0:.3e} >= 0")]
    Unstable(f64),
}

/// A regulator: the Riccati solution and the gain.
#[derive(Clone, Debug)]
pub struct Lqr {
    /// P, the stabilising solution of the Riccati equation.
    pub p: DMatrix<f64>,
    /// K = R⁻¹ Bᵀ P (inputs × states): u = −K x.
    pub k: DMatrix<f64>,
    /// The largest real part of the closed loop's eigenvalues [1/s] (< 0).
    pub closed_loop_max_re: f64,
    /// Sign-function iterations used.
    pub iterations: usize,
}

/// The LQR gain for ẋ = A x + B u with state weight `q` (n × n, symmetric ≥ 0) and
/// input weight `r` (m × m, symmetric > 0).
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Lqr, ControlError> {
    let n = a.nrows();
    let m = b.ncols();
    if a.ncols() != n || b.nrows() != n || q.shape() != (n, n) || r.shape() != (m, m) {
        return Err(ControlError::Dimensions(format!(
            "A {:?}, B {:?}, Q {:?}, R {:?}",
            a.shape(),
            b.shape(),
            q.shape(),
            r.shape()
        )));
    }
    let chol = r.clone().cholesky().ok_or(ControlError::InputWeight)?;
    let r_inv_bt = chol.solve(&b.transpose()); // m × n
    let g = b * &r_inv_bt; // B R⁻¹ Bᵀ
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));

    let (w, iterations) = sign(h)?;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(w.view((0, 0), (n, n)) + &eye));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&w.view((n, 0), (n, n)));
    let svd = lhs.svd(true, true);
    let p = svd
        .solve(&(-rhs), 1e-13)
        .map_err(|_| ControlError::Singular)?;
    let p = (&p + p.transpose()) * 0.5;

    // Residual, relative to the size of the terms.
    let at_p = a.transpose() * &p;
    let pgp = &p * &g * &p;
    let res = &at_p + at_p.transpose() - &pgp + q;
    let scale = at_p.norm() * 2.0 + pgp.norm() + q.norm();
    let rel = res.norm() / scale.max(f64::MIN_POSITIVE);
    if !rel.is_finite() || rel > 1e-8 {
        return Err(ControlError::Residual(rel));
    }
    let k = &r_inv_bt * &p;
    let closed = a - b * &k;
    let max_re = closed
        .complex_eigenvalues()
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if max_re >= 0.0 {
        return Err(ControlError::Unstable(max_re));
    }
    Ok(Lqr {
        p,
        k,
        closed_loop_max_re: max_re,
        iterations,
    })
}

/// sign(H) by Newton's iteration Z ← (c Z + (c Z)⁻¹) / 2 with the determinant scaling
/// c = |det Z|^(−1/N) (Byers 1987), until successive iterates agree to 1e-13 relative.
fn sign(mut z: DMatrix<f64>) -> Result<(DMatrix<f64>, usize), ControlError> {
    let size = z.nrows() as f64;
    for it in 1..=MAX_ITERATIONS {
        let lu = z.clone().lu();
        let log_det: f64 = lu.u().diagonal().iter().map(|d| d.abs().ln()).sum();
        if !log_det.is_finite() {
            return Err(ControlError::Singular);
        }
        let inv = lu.try_inverse().ok_or(ControlError::Singular)?;
        // The scaling speeds up the first iterations and tends to 1 at the solution
        // (|det sign(H)| = 1).
        let c = (-log_det / size).exp();
        let next = (&z * c + inv / c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if !change.is_finite() {
            return Err(ControlError::Singular);
        }
        if change < 1e-13 {
            return Ok((z, it));
        }
    }
    Err(ControlError::NotConverged(MAX_ITERATIONS))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, v)
    }

    /// Scalar: a p + p a − p² b²/r + q = 0 → p = r (a + √(a² + b² q / r)) / b²,
    /// k = b p / r; here a = 1 (unstable), b = 2, q = 3, r = 0.5.
    #[test]
    fn scalar_riccati_closed_form() {
        let (a, b, q, r) = (1.0f64, 2.0, 3.0, 0.5);
        let l = lqr(
            &m(1, 1, &[a]),
            &m(1, 1, &[b]),
            &m(1, 1, &[q]),
            &m(1, 1, &[r]),
        )
        .unwrap();
        let p = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        assert!(
            (l.p[(0, 0)] - p).abs() < 1e-12 * p,
            "{} vs {p}",
            l.p[(0, 0)]
        );
        assert!((l.k[(0, 0)] - b * p / r).abs() < 1e-12 * p);
        // The closed loop's pole: a − b k = −√(a² + b² q / r).
        let pole = -(a * a + b * b * q / r).sqrt();
        assert!((l.closed_loop_max_re - pole).abs() < 1e-10);
    }

    /// The double integrator with Q = I, R = 1: P = [[√3, 1], [1, √3]], K = [1, √3]
    /// (solved by hand from the three scalar equations of the Riccati equation).
    #[test]
    fn double_integrator_closed_form() {
        let a = m(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = m(2, 1, &[0.0, 1.0]);
        let l = lqr(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[1.0])).unwrap();
        let s3 = 3f64.sqrt();
        let want = m(2, 2, &[s3, 1.0, 1.0, s3]);
        assert!((&l.p - &want).norm() < 1e-12, "{}", l.p);
        assert!((l.k[(0, 0)] - 1.0).abs() < 1e-12 && (l.k[(0, 1)] - s3).abs() < 1e-12);
        // Closed-loop poles: s² + √3 s + 1 = 0 → Re = −√3/2.
        assert!((l.closed_loop_max_re + s3 / 2.0).abs() < 1e-10);
    }

    /// An uncontrollable unstable mode is refused (no stabilising solution), as are
    /// mismatched dimensions and an indefinite R.
    #[test]
    fn refuses_what_has_no_solution() {
        let a = m(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let b = m(2, 1, &[0.0, 1.0]); // the unstable state is not reachable
                                      // The Hamiltonian has no imaginary-axis eigenvalue here, so the sign iteration
                                      // converges; the P it yields does not solve the equation for the unreachable
                                      // mode (measured relative residual 0.414) or would leave it unstable.
        let e = lqr(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[1.0])).unwrap_err();
        assert!(
            matches!(e, ControlError::Residual(_) | ControlError::Unstable(_)),
            "{e:?}"
        );
        let e = lqr(
            &a,
            &m(3, 1, &[0.0, 1.0, 0.0]),
            &DMatrix::identity(2, 2),
            &m(1, 1, &[1.0]),
        );
        assert!(matches!(e, Err(ControlError::Dimensions(_))));
        let e = lqr(&a, &b, &DMatrix::identity(2, 2), &m(1, 1, &[-1.0]));
        assert_eq!(e.unwrap_err(), ControlError::InputWeight);
    }

    /// A hunting bogie above its linear critical speed, yaw torque on each wheelset
    /// (the input matrix of the linear model, [`crate::stability::input_matrix`]):
    /// the regulator stabilises it, and its Riccati residual is at rounding level.
    #[test]
    fn regulator_stabilises_a_hunting_bogie() {
        use crate::params::P;
        let mut p = crate::presets::params("cho-kwak-2012").unwrap();
        p.set_text("vehicle", "bogie").unwrap();
        p.set(P::SecondaryCx, 0.0).unwrap();
        p.set(P::SecondaryCy, 0.0).unwrap();
        let speed = 60.0; // above Table 1's undamped bogie's ~146 km/h
        let lin = crate::stability::linearise(&p, speed).unwrap();
        let open = lin
            .jacobian
            .complex_eigenvalues()
            .iter()
            .map(|e| e.re)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(open > 0.0, "the open loop hunts at {speed} m/s: {open}");
        let b = crate::stability::input_matrix(&p, speed, &lin).unwrap();
        let n = lin.states.len();
        assert_eq!(b.shape(), (n, 2));
        // A torque on wheelset i: +1/I_ws in its yaw acceleration, −1/I_frame in the
        // frame's (the reaction), nothing elsewhere.
        use crate::physics::vehicle::{ws, FR_BASE, WS_STRIDE};
        let row = |k: usize| lin.states.iter().position(|&s| s == k).unwrap();
        for i in 0..2 {
            let want_ws = 1.0 / p.get(P::WheelsetYawInertia);
            let want_fr = -1.0 / p.get(P::FrameYawInertia);
            assert!((b[(row(i * WS_STRIDE + ws::VPSI), i)] - want_ws).abs() < 1e-12 * want_ws);
            assert!((b[(row(FR_BASE + 3), i)] - want_fr).abs() < 1e-12 * want_fr.abs());
            let others = (0..n)
                .filter(|&r| r != row(i * WS_STRIDE + ws::VPSI) && r != row(FR_BASE + 3))
                .map(|r| b[(r, i)].abs())
                .fold(0.0, f64::max);
            assert_eq!(others, 0.0, "column {i}");
        }
        let q = DMatrix::identity(n, n);
        let r = DMatrix::identity(2, 2) * 1e-6;
        let l = lqr(&lin.jacobian, &b, &q, &r).unwrap();
        assert!(l.closed_loop_max_re < 0.0);
        println!(
            "open loop max Re {open:.3} 1/s, closed loop {:.3} 1/s, {} iterations",
            l.closed_loop_max_re, l.iterations
        );
    }
}
