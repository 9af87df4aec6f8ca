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
//! [`design`] makes the regulator of a variant (`control.kind = lqr`): A and B of the
//! linear model at the variant's speed ([`crate::stability::linearise`],
//! [`crate::stability::input_matrix`]: tangent track, linear creep, the passive
//! vehicle), the state weight Q = Cᵀ diag(q_y, q_ψ) C on each wheelset's lateral
//! displacement and yaw angle (seed 001's Table 3 outputs, its Table 4 weights as
//! defaults) and R = r I. The engine applies u = −K x as a torque on each wheelset
//! against the body it hangs from, within every RK4 stage, on both back ends
//! ([`crate::physics::dynamics::rhs_probe`]; the kernel is generated from it).

use crate::params::{Params, P};
use crate::physics::vehicle::{ws, MAX_WS, N_STATE, WS_STRIDE};
use nalgebra::{DMatrix, DVector};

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
    /// The linear model of the variant could not be formed.
    #[error("the linear model for the control design: {0}")]
    Linear(String),
}

impl ControlError {
    /// The message with what to change, for a variant refused with `control.kind = lqr`.
    pub fn fix_text(&self) -> String {
        let fix = match self {
            ControlError::InputWeight => "set `control.r` > 0",
            ControlError::Linear(_) => "check the vehicle's parameters",
            _ => "change `control.q_lateral`, `control.q_yaw` or `control.r`, or set `control.kind = none`",
        };
        format!("`control.kind` = lqr: {self}; {fix}")
    }
}

/// A variant's regulator ([`design`]).
#[derive(Clone, Debug)]
pub struct Design {
    /// The gain over the fixed state layout: u_i = −Σ_n gain[i][n] x[n] [N·m per unit
    /// of state n]; zero for the slots the configuration does not integrate.
    pub gain: [[f64; N_STATE]; MAX_WS],
    /// The regulator over the linear model's states.
    pub lqr: Lqr,
    /// The linear model's states (indices into the fixed layout), in the order of
    /// `lqr.k`'s columns.
    pub states: Vec<usize>,
    /// A, the open loop's Jacobian over `states`.
    pub a: DMatrix<f64>,
    /// B, one column per wheelset.
    pub b: DMatrix<f64>,
    /// The closed loop's largest |λ| [1/s] (what the RK4 step must resolve).
    pub fastest: f64,
}

/// The LQR regulator of a variant: the linear model of the passive vehicle at the
/// variant's speed, Q on each wheelset's y (`control.q_lateral`) and ψ
/// (`control.q_yaw`), R = `control.r` I. Whether RK4 integrates the closed loop at
/// `solver.time_step` is not checked here: [`crate::simulate::check_time_step`]
/// linearises the controlled variant (its gain included), as it does every variant.
pub fn design(p: &Params) -> Result<Design, ControlError> {
    let mut open = p.clone();
    let linear = |e: crate::params::ParamError| ControlError::Linear(e.to_string());
    open.set(P::ControlKind, 0.0).map_err(linear)?;
    let speed = p.get(P::Speed);
    let lin = crate::stability::linearise(&open, speed).map_err(linear)?;
    let b = crate::stability::input_matrix(&open, speed, &lin).map_err(linear)?;
    let n = lin.states.len();
    let mut q = DMatrix::<f64>::zeros(n, n);
    for (row, &k) in lin.states.iter().enumerate() {
        if k < MAX_WS * WS_STRIDE {
            q[(row, row)] = match k % WS_STRIDE {
                ws::Y => p.get(P::ControlQLateral),
                ws::PSI => p.get(P::ControlQYaw),
                _ => 0.0,
            };
        }
    }
    let m = b.ncols();
    let r = DMatrix::<f64>::identity(m, m) * p.get(P::ControlR);
    let l = lqr(&lin.jacobian, &b, &q, &r)?;
    let closed = &lin.jacobian - &b * &l.k;
    let fastest = closed
        .complex_eigenvalues()
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    let mut gain = [[0.0; N_STATE]; MAX_WS];
    for (i, row) in gain.iter_mut().enumerate().take(m) {
        for (col, &k) in lin.states.iter().enumerate() {
            row[k] = l.k[(i, col)];
        }
    }
    Ok(Design {
        gain,
        lqr: l,
        states: lin.states,
        a: lin.jacobian,
        b,
        fastest,
    })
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
                           // Balanced: P = s P̂ turns the equation into Aᵀ P̂ + P̂ A − P̂ (s G) P̂ + Q / s = 0;
                           // s = √(‖Q‖ / ‖G‖) gives the Hamiltonian's off-diagonal blocks one size. (Seed
                           // 001's R = 1e-12 makes ‖G‖ / ‖Q‖ about 1e12, and the unbalanced sign iteration
                           // left residuals of 2e-3 on some bogie variants: `lqr_of_a_badly_scaled_bogie`.)
    let s_bal = match (q.norm(), g.norm()) {
        (nq, ng) if nq > 0.0 && ng > 0.0 => (nq / ng).sqrt(),
        _ => 1.0,
    };
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g * s_bal));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q / s_bal));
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
    let mut p = (&p + p.transpose()) * (0.5 * s_bal);

    // Residual, relative to the size of the terms.
    let residual = |p: &DMatrix<f64>| {
        let at_p = a.transpose() * p;
        let pgp = p * &g * p;
        let res = &at_p + at_p.transpose() - &pgp + q;
        let scale = at_p.norm() * 2.0 + pgp.norm() + q.norm();
        res.norm() / scale.max(f64::MIN_POSITIVE)
    };
    let mut rel = residual(&p);
    // Where the sign iteration's answer is not accurate (an ill-conditioned
    // Hamiltonian: seed 001's R with a stiff and a slow mode), Newton–Kleinman steps
    // from it (Kleinman 1968): with K = R⁻¹ Bᵀ P, solve the Lyapunov equation
    // (A − B K)ᵀ P' + P' (A − B K) + Q + Kᵀ R K = 0 for the next P; quadratic from a
    // stabilising start.
    for _ in 0..NEWTON_STEPS {
        if rel.is_finite() && rel <= 1e-10 {
            break;
        }
        let Some(next) = newton_step(a, b, q, r, &r_inv_bt, &p) else {
            break;
        };
        let next_rel = residual(&next);
        let better = next_rel < rel || (!rel.is_finite() && next_rel.is_finite());
        if !better {
            break;
        }
        p = next;
        rel = next_rel;
    }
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

/// Most Newton–Kleinman steps after the sign iteration ([`lqr`]).
pub const NEWTON_STEPS: usize = 8;

/// One Newton–Kleinman step: the solution of (A − B K)ᵀ X + X (A − B K) + Q + Kᵀ R K = 0
/// with K = R⁻¹ Bᵀ P, by the Kronecker form (I ⊗ A_Kᵀ + A_Kᵀ ⊗ I) vec X = −vec C (n² unknowns:
/// for the largest vehicle, 40 states, a 1600 × 1600 LU); `None` when it is singular.
fn newton_step(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    r_inv_bt: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let k = r_inv_bt * p;
    let akt = (a - b * &k).transpose();
    let c = q + k.transpose() * r * &k;
    let mut m = DMatrix::<f64>::zeros(n * n, n * n);
    for j in 0..n {
        for i in 0..n {
            for l in 0..n {
                // vec(A_Kᵀ X)[i + j n] takes A_Kᵀ[i, l] X[l, j]; vec(X A_K) takes
                // A_Kᵀ[j, l] X[i, l] (column-major vec).
                m[(i + j * n, l + j * n)] += akt[(i, l)];
                m[(i + j * n, i + l * n)] += akt[(j, l)];
            }
        }
    }
    let rhs = -DVector::<f64>::from_column_slice(c.as_slice());
    let x = m.lu().solve(&rhs)?;
    let x = DMatrix::<f64>::from_column_slice(n, n, x.as_slice());
    Some((&x + x.transpose()) * 0.5)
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

    /// The engine's control term is u = −K x on each wheelset with its reaction on the
    /// parent: the Jacobian of the controlled equations of motion
    /// ([`crate::stability::linearise`] with `control.kind = lqr` differentiates the
    /// right-hand side with its control term) is A − B K formed from the design's
    /// open-loop A, its B and its K, entry by entry; the closed loop is stable at seed
    /// 001's weights, where the passive vehicles (no primary yaw stiffness) hunt.
    #[test]
    fn the_controlled_equations_linearise_to_a_minus_b_k() {
        use crate::params::P;
        for (preset, kind) in [
            ("active-two-axle", "solid"),
            ("active-two-axle", "irw"),
            ("active-bogie-vehicle", "solid"),
        ] {
            let mut p = crate::presets::params(preset).unwrap();
            p.set_text("wheelset.kind", kind).unwrap();
            p.set_text("control.kind", "lqr").unwrap();
            let speed = p.get(P::Speed);
            let d = design(&p).unwrap();
            let open_max =
                d.a.complex_eigenvalues()
                    .iter()
                    .map(|e| e.re)
                    .fold(f64::NEG_INFINITY, f64::max);
            let closed = crate::stability::linearise(&p, speed).unwrap();
            assert_eq!(closed.states, d.states);
            let want = &d.a - &d.b * &d.lqr.k;
            let scale = want.amax();
            let err = (&closed.jacobian - &want).amax() / scale;
            let max_re = closed
                .jacobian
                .complex_eigenvalues()
                .iter()
                .map(|e| e.re)
                .fold(f64::NEG_INFINITY, f64::max);
            println!(
                "{preset} {kind}: open loop max Re {open_max:.4} 1/s, closed {max_re:.4} 1/s \
                 (design {:.4}), fastest |lambda| {:.1} 1/s, |J - (A - B K)| / max = {err:.2e}, \
                 largest gain {:.3e}",
                d.lqr.closed_loop_max_re,
                d.fastest,
                d.lqr.k.amax()
            );
            assert!(err < 1e-6, "{preset} {kind}: {err:e}");
            assert!(
                max_re < 0.0 && (max_re - d.lqr.closed_loop_max_re).abs() < 1e-3 * max_re.abs()
            );
            // Only wheelset slots carry torque; no gain outside the integrated states.
            for (i, row) in d.gain.iter().enumerate() {
                for (n, g) in row.iter().enumerate() {
                    if i >= d.b.ncols() || !d.states.contains(&n) {
                        assert_eq!(*g, 0.0);
                    }
                }
            }
        }
    }

    /// A regulator faster than the fixed RK4 step can integrate is refused by the one
    /// step check every variant passes ([`crate::simulate::check_time_step`]), which
    /// sees the closed loop: its rate is the closed loop's fastest eigenvalue, not the
    /// open loop's; the step it names is enough.
    #[test]
    fn a_controller_too_fast_for_the_time_step_is_refused() {
        use crate::simulate::{check_time_step, rk4_step_limit, RK4_LIMIT};
        let mut p = crate::presets::params("active-two-axle").unwrap();
        // Without the flange's rail spring, the fastest rate is the linear model's.
        p.set_text("flange.enabled", "off").unwrap();
        let open = rk4_step_limit(&p).unwrap();
        p.set_text("control.kind", "lqr").unwrap();
        // A cheap torque (r = 1e-16): the regulator then moves the fastest mode (at
        // seed 001's r = 1e-12 it stays the open loop's 277.7 1/s, measured).
        p.set_text("control.r", "1e-16").unwrap();
        let d = design(&p).unwrap();
        let closed = rk4_step_limit(&p).unwrap();
        eprintln!(
            "open-loop |lambda|max {:.1} 1/s, closed loop {:.1} 1/s (design {:.1})",
            open.radius, closed.radius, d.fastest
        );
        assert!(
            (closed.radius - d.fastest).abs() < 1e-6 * d.fastest,
            "the step check sees the closed loop"
        );
        assert!((closed.radius - open.radius).abs() > 1e-3 * open.radius);
        // A step far beyond it.
        p.set_text("solver.time_step", "20 ms").unwrap();
        assert!(
            design(&p).is_ok(),
            "the design itself does not check the step"
        );
        let text = check_time_step(&p).unwrap_err().to_string();
        assert!(
            text.contains("solver.time_step") && text.contains("controlled"),
            "{text}"
        );
        p.set(crate::params::P::TimeStep, 0.99 * RK4_LIMIT / closed.radius)
            .unwrap();
        assert!(check_time_step(&p).is_ok(), "the step it names is enough");
    }

    /// A Newton–Kleinman step is the Lyapunov solve it claims: on ẋ = x + u with
    /// q = r = 1 (P = 1 + √2), from P₀ = 3 the steps are 5/2, 29/12, … → 1 + √2
    /// (by hand: P' = (q + K² r) / (2 (K − a)) with K = P), and on a 3-state system
    /// the step's answer satisfies its Lyapunov equation.
    #[test]
    fn newton_steps_solve_their_lyapunov_equation() {
        let one = |x: f64| DMatrix::<f64>::from_element(1, 1, x);
        let mut p = one(3.0);
        let mut seen = Vec::new();
        for _ in 0..6 {
            p = newton_step(&one(1.0), &one(1.0), &one(1.0), &one(1.0), &one(1.0), &p).unwrap();
            seen.push(p[(0, 0)]);
        }
        assert!((seen[0] - 2.5).abs() < 1e-15 && (seen[1] - 29.0 / 12.0).abs() < 1e-15);
        assert!((seen[5] - (1.0 + 2f64.sqrt())).abs() < 1e-14, "{seen:?}");
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -2.0, -0.3, 1.0, 0.5, 0.0, -1.0]);
        let b = DMatrix::from_row_slice(3, 1, &[0.0, 1.0, 0.5]);
        let q = DMatrix::<f64>::identity(3, 3);
        let r = one(0.1);
        let rb = &b.transpose() * 10.0;
        let p0 = DMatrix::<f64>::identity(3, 3) * 5.0;
        let x = newton_step(&a, &b, &q, &r, &rb, &p0).unwrap();
        let k = &rb * &p0;
        let ak = &a - &b * &k;
        let res = ak.transpose() * &x + &x * &ak + &q + k.transpose() * &r * &k;
        assert!(res.norm() < 1e-12 * x.norm(), "{res}");
    }

    /// Regression: the Cho & Kwak bogie at 60 km/h with seed 001's weights (R = 1e-12),
    /// four variants of the bench's conicity × `primary.kx` grid; the unbalanced sign
    /// iteration left a Riccati residual of 6.6e-3 on the first and refused them.
    #[test]
    fn lqr_of_a_badly_scaled_bogie() {
        let mut worst = 0.0f64;
        for (lam, kx) in [
            (0.02, 268269.57952797256),
            (0.237, 1e5),
            (0.2914, 1930697.7288832),
            (0.3457, 1e5),
        ] {
            let mut p = crate::presets::params("cho-kwak-2012").unwrap();
            p.set_text("vehicle", "bogie").unwrap();
            p.set_text("speed", "60 km/h").unwrap();
            p.set(P::Conicity, lam).unwrap();
            p.set(P::PrimaryKx, kx).unwrap();
            p.set_text("control.kind", "lqr").unwrap();
            let d = design(&p).unwrap_or_else(|e| panic!("lambda {lam}, kx {kx}: {e}"));
            worst = worst.max(d.lqr.closed_loop_max_re);
            assert!(d.lqr.closed_loop_max_re < 0.0);
        }
        eprintln!("largest closed-loop Re {worst:.3e}");
    }

    /// The controlled equations in the time domain: RK4 on the full right-hand side
    /// (f64, [`crate::physics::dynamics::integrate`], the code both back ends run) from
    /// a lateral offset of the leading wheelset follows the exact solution of the
    /// linear closed loop, x(t) = exp((A − B K) t) x0 (nalgebra's matrix exponential),
    /// on seed 001's two-axle vehicles (linear creep, no flange: the model is linear),
    /// which without control hunt at 60 m/s; and the cost along that trajectory is the
    /// LQR value x0ᵀ P x0 (which holds only for the weights and the gain of the design).
    #[test]
    fn the_controlled_time_history_is_the_closed_loop_exponential() {
        use crate::physics::dynamics::{integrate, State};
        use crate::physics::vehicle::Vehicle;
        for kind in ["solid", "irw"] {
            let mut p = crate::presets::params("active-two-axle").unwrap();
            p.set_text("wheelset.kind", kind).unwrap();
            p.set_text("control.kind", "lqr").unwrap();
            p.set_text("track.radius", "0").unwrap();
            p.set_text("track.cant", "0").unwrap();
            p.set_text("solver.time_step", "0.1 ms").unwrap();
            let d = design(&p).unwrap();
            let veh = Vehicle::<f64>::from_params(&p).unwrap();
            assert!(veh.config.terms.control);
            let closed = &d.a - &d.b * &d.lqr.k;
            let mut s = State::<f64>::zero();
            s.x[ws::Y] = 1e-3;
            let x0 = DMatrix::from_iterator(d.states.len(), 1, d.states.iter().map(|&k| s.x[k]));
            let dt = p.get(P::TimeStep);
            let checks = [2000u32, 5000, 10000];
            let mut worst: f64 = 0.0;
            let mut n_done = 0;
            for &n in &checks {
                integrate(&veh, &veh.step, &mut s, n_done, n - n_done, |_, _| {}).unwrap();
                n_done = n;
                let want = (&closed * (n as f64 * dt)).exp() * &x0;
                for (row, &k) in d.states.iter().enumerate() {
                    if k % WS_STRIDE == ws::Y && k < MAX_WS * WS_STRIDE {
                        worst = worst.max((s.x[k] - want[(row, 0)]).abs() / 1e-3);
                    }
                }
            }
            println!(
                "{kind}: closed loop max Re {:.4} 1/s; wheelset y after 0.2, 0.5, 1 s vs exp((A - B K) t) x0: worst {worst:.2e} of the 1 mm start",
                d.lqr.closed_loop_max_re
            );
            // RK4 at h = 0.1 ms on modes up to 570 1/s (|λh| ≤ 0.06): measured 3e-12.
            assert!(worst < 1e-9, "{kind}: {worst:e}");
            // The LQR value identity: along the closed loop from x0 the cost
            // ∫ (q_y Σ y_i² + q_ψ Σ ψ_i² + r Σ u_i²) dt equals x0ᵀ P x0; the integral by
            // the trapezoidal rule over the RK4 trajectory to 10 s (decayed by e^-37).
            let (qy, qpsi, r) = (
                p.get(P::ControlQLateral),
                p.get(P::ControlQYaw),
                p.get(P::ControlR),
            );
            let n_ws = veh.config.n_ws();
            let cost_rate = |x: &[f64; N_STATE]| {
                (0..n_ws)
                    .map(|i| {
                        let b = i * WS_STRIDE;
                        let u: f64 = -(0..N_STATE).map(|n| d.gain[i][n] * x[n]).sum::<f64>();
                        qy * x[b + ws::Y].powi(2) + qpsi * x[b + ws::PSI].powi(2) + r * u * u
                    })
                    .sum::<f64>()
            };
            let mut s = State::<f64>::zero();
            s.x[ws::Y] = 1e-3;
            let mut prev = cost_rate(&s.x);
            let mut cost = 0.0;
            integrate(&veh, &veh.step, &mut s, 0, 100_000, |_, st| {
                let now = cost_rate(&st.x);
                cost += 0.5 * (prev + now) * dt;
                prev = now;
            })
            .unwrap();
            let value = (x0.transpose() * &d.lqr.p * &x0)[(0, 0)];
            println!("{kind}: cost along the trajectory {cost:.6e}, x0' P x0 = {value:.6e}");
            assert!(
                (cost - value).abs() < 1e-4 * value,
                "{kind}: {cost:e} vs {value:e}"
            );
            // The passive vehicle hunts: without the torque the same start grows.
            let mut q = p.clone();
            q.set_text("control.kind", "none").unwrap();
            let passive = Vehicle::<f64>::from_params(&q).unwrap();
            let mut s = State::<f64>::zero();
            s.x[ws::Y] = 1e-3;
            let r = integrate(&passive, &passive.step, &mut s, 0, 10000, |_, _| {});
            assert!(
                r.is_err() || s.x[ws::Y].abs() > 1e-3,
                "{kind}: the passive vehicle hunts"
            );
        }
    }
}
