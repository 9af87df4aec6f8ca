//! Hertz contact of a conical wheel tread on a rail head, and Kalker's linear creep
//! coefficients from it (used when `creep.from_hertz` is set).
//!
//! Relative curvatures: A = 1/(2 r0) along the rolling direction (the rail is straight
//! lengthwise), B = 1/(2 R_rail) across it (a conical tread is straight in cross
//! section). With k = b/a ≤ 1 (a the longer semi-axis), e² = 1 − k², and the complete
//! elliptic integrals K(e), E(e) (Johnson, *Contact Mechanics*, eqs 3.64–3.69):
//!
//! - B/A (or A/B) = [(1/k²) E − K] / (K − E) fixes e;
//! - a³ = 3 N E(e) / (2π k² E* (A + B)), with 1/E* = 2(1 − ν²)/E (same material).
//!
//! Creep coefficients per wheel (Kalker 1967): f11 = G c² C11, f22 = G c² C22,
//! f23 = G c³ C23, f33 = G c⁴ C33 with c² = a_x a_y (semi-axes along and across the
//! rolling direction) and G = E / (2(1 + ν)). ν = 0.25.
//!
//! Kalker's coefficients for ν = 0.25 are tabulated against g = a_x / a_y (see
//! [`KALKER_NU025`]); between entries they are interpolated linearly in ln g. For
//! g > 1 the C33 column holds its value at g = 1 (the table held here has no spin
//! entries beyond g = 1); spin creep has a small effect on the lateral dynamics.

/// Poisson's ratio the Kalker table is for.
pub const POISSON: f64 = 0.25;

#[allow(clippy::approx_constant)] // 3.14 is Kalker's C22 at g = 0.6, not π
/// Kalker's creepage coefficients for ν = 0.25: (g = a_x/a_y, C11, C22, C23, C33).
/// g ≤ 1 from Kalker's table as reproduced by Garg & Dukkipati (1984); g = 2 and 10
/// from `shared/NOTES.md` (C33 unavailable there, see the module doc).
pub const KALKER_NU025: [(f64, f64, f64, f64, f64); 12] = [
    (0.1, 3.31, 2.52, 0.473, 8.28),
    (0.2, 3.37, 2.63, 0.603, 4.27),
    (0.3, 3.44, 2.75, 0.715, 2.96),
    (0.4, 3.53, 2.88, 0.823, 2.32),
    (0.5, 3.62, 3.01, 0.929, 1.93),
    (0.6, 3.72, 3.14, 1.03, 1.68),
    (0.7, 3.81, 3.28, 1.14, 1.50),
    (0.8, 3.91, 3.41, 1.25, 1.37),
    (0.9, 4.01, 3.54, 1.36, 1.27),
    (1.0, 4.12, 3.67, 1.47, 1.19),
    (2.0, 5.10, 4.90, 2.62, 1.19),
    (10.0, 11.7, 12.8, 14.6, 1.19),
];

/// Complete elliptic integrals K(e), E(e) of modulus e by the arithmetic–geometric mean.
pub fn elliptic_ke(e: f64) -> (f64, f64) {
    let mut a = 1.0;
    let mut g = (1.0 - e * e).sqrt();
    let mut sum = 0.5 * e * e; // Σ 2^(n-1) c_n², c_0 = e
    let mut pow = 0.5;
    for _ in 0..40 {
        let an = 0.5 * (a + g);
        let c = 0.5 * (a - g);
        g = (a * g).sqrt();
        a = an;
        pow *= 2.0;
        sum += pow * c * c;
        if c.abs() < 1e-17 {
            break;
        }
    }
    let k = std::f64::consts::PI / (2.0 * a);
    (k, k * (1.0 - sum))
}

/// Hertz contact ellipse.
#[derive(Clone, Copy, Debug)]
pub struct Ellipse {
    /// Semi-axis along the rolling direction [m].
    pub ax: f64,
    /// Semi-axis across it [m].
    pub ay: f64,
}

/// Contact ellipse of a wheel of rolling radius `r0` on a rail head of transverse
/// radius `r_rail` under normal load `n` [N], both of Young's modulus `young`.
pub fn ellipse(n: f64, r0: f64, r_rail: f64, young: f64) -> Ellipse {
    ellipse_ab(n, 1.0 / (2.0 * r0), 1.0 / (2.0 * r_rail), young)
}

/// Contact ellipse under normal load `n` [N] for the relative curvatures A (in the
/// rolling direction) and B (across it) [1/m], both positive, of bodies of Young's
/// modulus `young`: Hertz's A + B = (1/2)(1/R'x + 1/R'y) form.
pub fn ellipse_ab(n: f64, ca: f64, cb: f64, young: f64) -> Ellipse {
    let ratio = ca.max(cb) / ca.min(cb); // ≥ 1
    let ratio_of = |e: f64| {
        let (k_, e_) = elliptic_ke(e);
        let kk = 1.0 - e * e;
        (e_ / kk - k_) / (k_ - e_)
    };
    // ratio_of is increasing in e; bisection on e ∈ (0, 1).
    let (mut lo, mut hi) = (1e-6, 1.0 - 1e-12);
    if ratio <= 1.0 + 1e-12 {
        lo = 1e-6;
        hi = 1e-6;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ratio_of(mid) < ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let e = 0.5 * (lo + hi);
    let (_, e_int) = elliptic_ke(e);
    let k = (1.0 - e * e).sqrt();
    let e_star = young / (2.0 * (1.0 - POISSON * POISSON));
    let a = (3.0 * n * e_int / (2.0 * std::f64::consts::PI * k * k * e_star * (ca + cb))).cbrt();
    let b = k * a;
    // The longer semi-axis lies along the direction of the smaller curvature.
    if ca <= cb {
        Ellipse { ax: a, ay: b }
    } else {
        Ellipse { ax: b, ay: a }
    }
}

/// Kalker's (C11, C22, C23, C33) at g = a_x/a_y, interpolated in ln g and clamped to the table.
pub fn kalker_c(g: f64) -> [f64; 4] {
    let t = &KALKER_NU025;
    let g = g.clamp(t[0].0, t[t.len() - 1].0);
    let i = t.iter().rposition(|r| r.0 <= g).unwrap().min(t.len() - 2);
    let (a, b) = (t[i], t[i + 1]);
    let w = (g.ln() - a.0.ln()) / (b.0.ln() - a.0.ln());
    let lerp = |x: f64, y: f64| x + w * (y - x);
    [
        lerp(a.1, b.1),
        lerp(a.2, b.2),
        lerp(a.3, b.3),
        lerp(a.4, b.4),
    ]
}

/// Creep coefficients per wheel.
#[derive(Clone, Copy, Debug)]
pub struct Coefficients {
    /// Longitudinal [N].
    pub f11: f64,
    /// Lateral [N].
    pub f22: f64,
    /// Lateral/spin [N·m].
    pub f23: f64,
    /// Spin [N·m²].
    pub f33: f64,
    /// The contact ellipse they come from.
    pub ellipse: Ellipse,
}

/// Kalker creep coefficients of one wheel under normal load `n` [N].
pub fn kalker_coefficients(n: f64, r0: f64, r_rail: f64, young: f64) -> Coefficients {
    kalker_coefficients_ab(n, 1.0 / (2.0 * r0), 1.0 / (2.0 * r_rail), young)
}

/// Kalker creep coefficients of one contact under normal load `n` [N] with the relative
/// curvatures A (rolling direction) and B (lateral) of [`ellipse_ab`].
pub fn kalker_coefficients_ab(n: f64, ca: f64, cb: f64, young: f64) -> Coefficients {
    let el = ellipse_ab(n, ca, cb, young);
    let shear = young / (2.0 * (1.0 + POISSON));
    let c2 = el.ax * el.ay;
    let [c11, c22, c23, c33] = kalker_c(el.ax / el.ay);
    Coefficients {
        f11: shear * c2 * c11,
        f22: shear * c2 * c22,
        f23: shear * c2.powf(1.5) * c23,
        f33: shear * c2 * c2 * c33,
        ellipse: el,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elliptic_integrals_known_values() {
        let (k, e) = elliptic_ke(0.0);
        assert!((k - std::f64::consts::FRAC_PI_2).abs() < 1e-14);
        assert!((e - std::f64::consts::FRAC_PI_2).abs() < 1e-14);
        // K(1/√2) = 1.8540746773013719, E(1/√2) = 1.3506438810476755
        let (k, e) = elliptic_ke(std::f64::consts::FRAC_1_SQRT_2);
        assert!((k - 1.8540746773013719).abs() < 1e-13);
        assert!((e - 1.3506438810476755).abs() < 1e-13);
    }

    #[test]
    fn equal_curvatures_give_circular_hertz_contact() {
        // r0 = r_rail = R: A = B = 1/(2R), as a sphere of radius R on a plane: a³ = 3 N R / (4 E*).
        let (n, r, young) = (5e4, 0.4, 2.1e11);
        let el = ellipse(n, r, r, young);
        let e_star = young / (2.0 * (1.0 - POISSON * POISSON));
        let a = (3.0 * n * r / (4.0 * e_star)).cbrt();
        assert!((el.ax - a).abs() < 1e-6 * a, "{} vs {a}", el.ax);
        assert!((el.ay - a).abs() < 1e-6 * a);
    }

    #[test]
    fn kalker_table_at_notes_points() {
        assert_eq!(kalker_c(1.0)[..3], [4.12, 3.67, 1.47]);
        let c = kalker_c(2.0);
        assert!((c[0] - 5.10).abs() < 1e-12 && (c[1] - 4.90).abs() < 1e-12);
        let c = kalker_c(0.5);
        assert!((c[2] - 0.929).abs() < 1e-12);
    }

    #[test]
    fn typical_wheel_on_uic60_is_longer_along_the_rail() {
        // r0 = 0.45 m on a 0.3 m head: the transverse curvature is larger, a_x > a_y.
        let c = kalker_coefficients(5e4, 0.45, 0.3, 2.1e11);
        assert!(c.ellipse.ax > c.ellipse.ay);
        // contact patch of a few mm and creep coefficients of order 1e7 N
        assert!(
            c.ellipse.ax > 3e-3 && c.ellipse.ax < 1e-2,
            "{:?}",
            c.ellipse
        );
        assert!(c.f11 > 5e6 && c.f11 < 2e7, "{}", c.f11);
        assert!(c.f22 < c.f11);
    }
}
