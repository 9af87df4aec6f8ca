//! Running-safety criteria of a wheel in flange contact, as functions of the forces a
//! run measured: Nadal's derailment limit, its modified form and Mikhailov et al.'s
//! flange-climb coefficient K_s for a traditional wheel (tread and flange turn
//! together, "TWD") and for a wheel whose flange rotates on its own ("PWD"), and
//! Prud'homme's track-shifting limit. Usable from any scenario (`curving` reports them
//! at the instant of each wheelset's largest Y/Q); docs/scenarios.md §curving derives
//! them.
//!
//! Notation (seed `003_d755ed72229e3dcc.txt`, Mikhailov et al. 2022): β the flange
//! angle to the horizontal, μ the flange–rail friction coefficient, ψ the wheel's
//! attack angle, r_w its rolling radius, h_f the flange height, K_w = φ̇_w / φ̇_F the
//! ratio of the tread's and the flange's angular speeds (PWD), P_z the wheel's vertical
//! load and Y_G its guiding (lateral) force, D = P_z / Y_G.

/// Which wheel design the flange-climb coefficient is for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlangeWheel {
    /// Tread and flange one body (TWD): a solid wheelset's, an IRW's, a DCW's wheels.
    Traditional,
    /// A flange that rotates on its own (PWD) with K_w = φ̇_w / φ̇_F.
    Rotating {
        /// K_w, the tread's over the flange's angular speed (seed 003 Fig. 2: 1.021).
        k_w: f64,
    },
}

/// Nadal's limit of the derailment quotient Y/Q for flange climb, (tan β − μ) /
/// (1 + μ tan β) (seed 003 eq 18; EN 14363 uses it with β = 70°, μ = 0.36 → 1.2).
pub fn nadal_limit(beta: f64, mu: f64) -> f64 {
    let t = beta.tan();
    (t - mu) / (1.0 + mu * t)
}

/// Prud'homme's limit of the track-shifting force ΣY = |Y_L + Y_R| of one wheelset on
/// ballasted track, 10 kN + P/3 with P the axle load [N] (EN 14363 §7.6 with α = 1).
pub fn prudhomme_limit(axle_load: f64) -> f64 {
    10.0e3 + axle_load / 3.0
}

/// The angles χ and δ of the friction force in the flange contact (seed 003 eqs 11–12):
/// χ its inclination out of the wheel's plane, δ its lateral inclination.
///
/// - traditional: χ = atan[(r_w + h_f) tan ψ tan β / h_f];
/// - rotating flange: χ* = asin[(r_w + h_f) tan ψ tan β / √(((K_w − 1) r_w − h_f)² +
///   ((r_w + h_f) tan ψ tan β)²)];
/// - both: δ = atan(sin χ / tan β).
pub fn friction_angles(psi: f64, beta: f64, r_w: f64, h_f: f64, wheel: FlangeWheel) -> (f64, f64) {
    let lead = (r_w + h_f) * psi.abs().tan() * beta.tan();
    let chi = match wheel {
        FlangeWheel::Traditional => (lead / h_f).atan(),
        FlangeWheel::Rotating { k_w } => {
            let lag = (k_w - 1.0) * r_w - h_f;
            (lead / (lag * lag + lead * lead).sqrt()).asin()
        }
    };
    let delta = (chi.sin() / beta.tan()).atan();
    (chi, delta)
}

/// Mikhailov et al.'s flange-climb coefficient (seed 003 eq 16): the wheel starts to
/// climb the rail when K_s < 1.
///
/// Climbing starts when the vertical reaction of the flange, Y_G / tan β, exceeds the
/// load less the friction force's vertical component, P_z − F_z (eqs 6–7), with F_z =
/// μ N cos δ sin χ and N = √(P_z² + Y_G²) sin(β + atan D) the flange's normal force
/// (eqs 13–14); so K_s = (P_z − F_z) tan β / Y_G
/// = (D − μ √(D² + 1) sin(β + atan D) cos δ sin χ) tan β.
///
/// `d` = P_z / Y_G > 0; `psi` the attack angle [rad]; see [`friction_angles`].
pub fn flange_climb_ks(
    d: f64,
    psi: f64,
    beta: f64,
    mu: f64,
    r_w: f64,
    h_f: f64,
    wheel: FlangeWheel,
) -> f64 {
    let (chi, delta) = friction_angles(psi, beta, r_w, h_f, wheel);
    let normal = (d * d + 1.0).sqrt() * (beta + d.atan()).sin();
    (d - mu * normal * delta.cos() * chi.sin()) * beta.tan()
}

/// The modified Nadal limit of seed 003 eqs 20–22: Nadal's quotient with the friction
/// coefficient the flange friction has in the wheel's cross-section plane,
/// μ_YZ = μ √(sin²δ + cos²δ sin²χ) (the rest of the friction acts along the rail).
pub fn modified_nadal_limit(
    psi: f64,
    beta: f64,
    mu: f64,
    r_w: f64,
    h_f: f64,
    wheel: FlangeWheel,
) -> f64 {
    let (chi, delta) = friction_angles(psi, beta, r_w, h_f, wheel);
    let (sd, cd, sc) = (delta.sin(), delta.cos(), chi.sin());
    nadal_limit(beta, mu * (sd * sd + cd * cd * sc * sc).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    const BETA: f64 = 70.0 * std::f64::consts::PI / 180.0;

    /// The textbook values: β = 70°, μ = 0.3 → 1.342; μ = 0.36 → 1.200 (EN 14363's Y/Q
    /// limit 1.2 for a 70° flange); frictionless → tan β.
    #[test]
    fn nadal_limit_known_values() {
        assert!(
            (nadal_limit(BETA, 0.3) - 1.3416).abs() < 1e-4,
            "{}",
            nadal_limit(BETA, 0.3)
        );
        assert!(
            (nadal_limit(BETA, 0.36) - 1.2003).abs() < 1e-4,
            "{}",
            nadal_limit(BETA, 0.36)
        );
        assert!((nadal_limit(BETA, 0.0) - BETA.tan()).abs() < 1e-15);
        // Decreasing in μ.
        assert!(nadal_limit(BETA, 0.5) < nadal_limit(BETA, 0.3));
    }

    #[test]
    fn prudhomme_limit_of_a_112_kn_axle() {
        assert!((prudhomme_limit(112.0e3) - 47_333.333).abs() < 1e-3);
    }

    /// Zero attack angle: no vertical friction (χ = 0), so K_s = D tan β for both
    /// designs, and the modified Nadal limit is the frictionless tan β.
    #[test]
    fn ks_without_attack_angle_is_d_tan_beta() {
        for wheel in [
            FlangeWheel::Traditional,
            FlangeWheel::Rotating { k_w: 1.021 },
        ] {
            for d in [0.5, 1.0, 3.0] {
                let ks = flange_climb_ks(d, 0.0, BETA, 0.3, 0.46, 0.028, wheel);
                assert!((ks - d * BETA.tan()).abs() < 1e-12, "{wheel:?} {d}: {ks}");
            }
            let kn = modified_nadal_limit(0.0, BETA, 0.3, 0.46, 0.028, wheel);
            assert!((kn - BETA.tan()).abs() < 1e-12);
        }
    }

    /// A large attack angle turns the friction fully vertical (χ → 90°, δ → 90° − β):
    /// then sin(β + atan D) √(D²+1) = sin β + D cos β and K_s = 1 at
    /// Y/Q = (tan β − μ sin²β) / (1 + μ sin²β tan β), solved by hand from eq 16; the
    /// modified Nadal limit becomes Nadal's.
    #[test]
    fn ks_at_a_large_attack_angle_has_the_hand_solved_climb_point() {
        let mu = 0.3;
        let (s2, t) = (BETA.sin().powi(2), BETA.tan());
        let y_q = (t - mu * s2) / (1.0 + mu * s2 * t);
        let psi = FRAC_PI_2 - 1e-9; // tan ψ → ∞: χ → 90°
        let ks = flange_climb_ks(
            1.0 / y_q,
            psi,
            BETA,
            mu,
            0.46,
            0.028,
            FlangeWheel::Traditional,
        );
        assert!((ks - 1.0).abs() < 1e-6, "{ks}");
        let kn = modified_nadal_limit(psi, BETA, mu, 0.46, 0.028, FlangeWheel::Traditional);
        assert!((kn - nadal_limit(BETA, mu)).abs() < 1e-6, "{kn}");
    }

    /// One point by hand (ψ = 0.015 rad, P_z = 125 kN, Y_G = 50 kN as in seed 003
    /// Fig. 2's range; r_w = 0.46 m, h_f = 28 mm, μ = 0.3), each step of eqs 11 and 16
    /// evaluated separately; the rotating flange's χ* from eq 12 with K_w = 1.021.
    #[test]
    fn ks_one_point_by_hand() {
        let (psi, mu, r, h) = (0.015f64, 0.3, 0.46, 0.028);
        let lead = (r + h) * psi.tan() * BETA.tan(); // 0.020117...
        let chi = (lead / h).atan();
        let delta = (chi.sin() / BETA.tan()).atan();
        let d = 125.0 / 50.0;
        let n = (d * d + 1.0f64).sqrt() * (BETA + d.atan()).sin();
        let want = (d - mu * n * delta.cos() * chi.sin()) * BETA.tan();
        let got = flange_climb_ks(d, psi, BETA, mu, r, h, FlangeWheel::Traditional);
        assert!((got - want).abs() < 1e-12);
        // Magnitudes: χ ≈ 35.7°, K_s ≈ 6.02: far from climbing at Y/Q = 0.4.
        assert!(
            (chi.to_degrees() - 35.7).abs() < 0.1,
            "{}",
            chi.to_degrees()
        );
        assert!((got - 6.024).abs() < 0.001, "{got}");
        let lag: f64 = 0.021 * r - h;
        let chi_star = (lead / (lag * lag + lead * lead).sqrt()).asin();
        let (c2, _) = friction_angles(psi, BETA, r, h, FlangeWheel::Rotating { k_w: 1.021 });
        assert!((c2 - chi_star).abs() < 1e-12);
        // The rotating flange's friction is the more vertical (χ* > χ): lower K_s.
        let rot = flange_climb_ks(d, psi, BETA, mu, r, h, FlangeWheel::Rotating { k_w: 1.021 });
        assert!(chi_star > chi && rot < got, "{rot} vs {got}");
    }
}
