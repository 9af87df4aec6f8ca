//! The clutch-type limited-slip differential of a differential-coupled wheelset (DCW),
//! after Wu, Chi, Zeng, Zhang & Zhu (2014, seeds/004, Fig 3): a torsional spring K and
//! damper d in parallel, in series with a friction clutch that sticks while the torque
//! it must transmit stays at or below M_stick(max) and slips at M_slip otherwise.
//!
//! The GPU kernel is generated from this code (`engine::kernel`).
//!
//! States per DCW: the spring–damper deflection `e` [rad] (continuous, integrated by
//! RK4) and the clutch mode σ ∈ {−1, 0, +1} (0 stuck, ±1 slipping in that direction),
//! a discrete state held constant within a step and updated only between steps from
//! the values at the step's end (a deterministic Karnopp-type switch; no random or
//! tanh regularisation). With Δω = ω_L − ω_R the relative spin of the two wheels:
//!
//! - stuck:   ė = Δω,                       M = K e + d Δω
//! - slipping: M = σ M_slip, K e + d ė = M, so ė = (σ M_slip − K e)/d (d > 0), ė = 0 and
//!   e = σ M_slip / K at the switch (d = 0).
//!
//! `clutch.topology = parallel` moves the damper out of the series branch: the spring K
//! in series with the clutch, and d across both, acting on Δω in every mode (so the
//! series branch has d = 0 and the element adds d Δω); `series` is the form above.
//! Both are the same constants in one code path ([`ClutchConsts::d`],
//! [`ClutchConsts::d_parallel`]).
//!
//! M acts as −M on the left wheel and +M on the right. Switching rules at the end of
//! each step: a stuck clutch slips when |K e + d Δω| > M_stick, in the direction of
//! that torque; a slipping clutch re-examines stick when its slip rate Δω − ė no
//! longer has the sign of σ. Limits: M_stick → ∞ with K → ∞ gives a solid axle;
//! K = d = M_stick = M_slip = 0 gives two independently rotating wheels exactly.

use super::real::Real;

/// Per-variant clutch constants.
#[derive(Clone, Copy, Debug)]
pub struct ClutchConsts<R> {
    /// Coupling stiffness K [N·m/rad].
    pub k: R,
    /// Damping of the spring–damper branch in series with the friction clutch [N·m·s/rad]:
    /// d for `clutch.topology = series`, 0 for `parallel`.
    pub d: R,
    /// Damping acting on the relative rotation Δω in parallel with the friction branch
    /// [N·m·s/rad]: d for `clutch.topology = parallel`, 0 for `series`.
    pub d_parallel: R,
    /// 1/d, or 0 when d = 0 [rad/(N·m·s)].
    pub inv_d: R,
    /// 1/K, or 0 when K = 0 [rad/(N·m)].
    pub inv_k: R,
    /// 1 when d = 0 (the spring relaxes at once while slipping), else 0.
    pub d_is_zero: R,
    /// M_stick(max) [N·m].
    pub stick_torque: R,
    /// M_slip [N·m].
    pub slip_torque: R,
}

/// Transmitted torque M and deflection rate ė for the current mode.
#[inline(always)]
pub fn clutch_torque<R: Real>(c: &ClutchConsts<R>, mode: R, e: R, dw: R) -> (R, R) {
    let _scope = R::scope("clutch::clutch_torque");
    let m_stick = c.k * e + c.d * dw;
    let m_slip = mode * c.slip_torque;
    let e_dot_slip = (m_slip - c.k * e) * c.inv_d;
    let stuck = mode * mode; // 0 stuck, 1 slipping
    let m = R::select_lt(stuck, R::c(0.5), m_stick, m_slip);
    let e_dot = R::select_lt(stuck, R::c(0.5), dw, e_dot_slip);
    // The damper parallel to the friction branch acts whatever the clutch does.
    (m + c.d_parallel * dw, e_dot)
}

/// Mode switch between steps: returns the new (mode, e).
#[inline(always)]
pub fn clutch_update<R: Real>(c: &ClutchConsts<R>, mode: R, e: R, dw: R) -> (R, R) {
    let _scope = R::scope("clutch::clutch_update");
    let zero = R::c(0.0);
    let one = R::c(1.0);
    let half = R::c(0.5);
    let m_trial = c.k * e + c.d * dw;
    let direction = R::select_lt(m_trial, zero, -one, one);
    // candidate after a stick test: slip in the torque's direction if it exceeds M_stick
    let cand = R::select_lt(c.stick_torque, m_trial.abs(), direction, zero);
    let e_dot_slip = (mode * c.slip_torque - c.k * e) * c.inv_d;
    let slip_rate = dw - e_dot_slip;
    let still_slipping = R::select_lt(zero, mode * slip_rate, mode, cand);
    let new_mode = R::select_lt(mode * mode, half, cand, still_slipping);
    // with d = 0 the spring holds exactly the slip torque while slipping
    let relaxed = new_mode * c.slip_torque * c.inv_k;
    let new_e = R::select_lt(c.d_is_zero * new_mode * new_mode, half, e, relaxed);
    (new_mode, new_e)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn consts(k: f64, d: f64, stick: f64, slip: f64) -> ClutchConsts<f64> {
        ClutchConsts {
            k,
            d,
            d_parallel: 0.0,
            inv_d: if d > 0.0 { 1.0 / d } else { 0.0 },
            inv_k: if k > 0.0 { 1.0 / k } else { 0.0 },
            d_is_zero: if d > 0.0 { 0.0 } else { 1.0 },
            stick_torque: stick,
            slip_torque: slip,
        }
    }

    #[test]
    fn stuck_clutch_is_spring_damper() {
        let c = consts(6e4, 6e4, 500.0, 400.0);
        let (m, e_dot) = clutch_torque(&c, 0.0, 1e-3, 2e-3);
        assert!((m - (60.0 + 120.0)).abs() < 1e-9);
        assert_eq!(e_dot, 2e-3);
        assert_eq!(clutch_update(&c, 0.0, 1e-3, 2e-3), (0.0, 1e-3));
    }

    #[test]
    fn breaks_loose_above_stick_torque_and_slips_at_slip_torque() {
        let c = consts(6e4, 6e4, 500.0, 400.0);
        let (mode, _) = clutch_update(&c, 0.0, 1e-2, 0.0); // 600 N m > 500
        assert_eq!(mode, 1.0);
        let (m, _) = clutch_torque(&c, mode, 1e-2, 0.0);
        assert_eq!(m, 400.0);
        let (mode, _) = clutch_update(&c, 0.0, -1e-2, 0.0);
        assert_eq!(mode, -1.0);
    }

    /// Issue 9's named survivor "the stick test `<=` made `<`": the clutch holds while
    /// the torque it must transmit is *at or below* M_stick(max) (Wu et al. 2014 §2), so
    /// at exactly M_stick it stays stuck, in both directions, and one ulp above it slips.
    /// K e = 1000 × 0.5 = 500 N·m is exact in f64 and f32.
    #[test]
    fn holds_at_exactly_the_stick_torque_and_slips_just_above() {
        let c = consts(1000.0, 0.0, 500.0, 400.0);
        assert_eq!(clutch_update(&c, 0.0, 0.5, 0.0).0, 0.0, "+M_stick: stuck");
        assert_eq!(clutch_update(&c, 0.0, -0.5, 0.0).0, 0.0, "-M_stick: stuck");
        let above = f64::from_bits(0.5f64.to_bits() + 1);
        assert_eq!(clutch_update(&c, 0.0, above, 0.0).0, 1.0, "above: slips");
        assert_eq!(
            clutch_update(&c, 0.0, -above, 0.0).0,
            -1.0,
            "below -M_stick: slips"
        );
        let c32 = ClutchConsts::<f32> {
            k: 1000.0,
            d: 0.0,
            d_parallel: 0.0,
            inv_d: 0.0,
            inv_k: 1e-3,
            d_is_zero: 1.0,
            stick_torque: 500.0,
            slip_torque: 400.0,
        };
        assert_eq!(
            clutch_update(&c32, 0.0, 0.5, 0.0).0,
            0.0,
            "f32: stuck at M_stick"
        );
    }

    #[test]
    fn re_sticks_when_slip_rate_reverses() {
        let c = consts(6e4, 6e4, 500.0, 400.0);
        // slipping positive; spring at 400/K: e_dot_slip = 0, slip rate = dw
        let e = 400.0 / 6e4;
        assert_eq!(clutch_update(&c, 1.0, e, 1e-3).0, 1.0); // keeps slipping
        assert_eq!(clutch_update(&c, 1.0, e, -1e-3).0, 0.0); // reversed, 400 - 60 < 500 -> stick
    }

    #[test]
    fn zero_damping_relaxes_spring_to_slip_torque() {
        let c = consts(6e4, 0.0, 500.0, 400.0);
        let (mode, e) = clutch_update(&c, 0.0, 1e-2, 0.0);
        assert_eq!(mode, 1.0);
        assert!((c.k * e - 400.0).abs() < 1e-9);
        let (m, e_dot) = clutch_torque(&c, mode, e, 5.0);
        assert_eq!((m, e_dot), (400.0, 0.0));
    }

    #[test]
    fn parallel_damper_acts_while_slipping() {
        // Parallel form: branch d = 0, the damper across the clutch adds d Δω in every
        // mode (M = σ M_slip + d Δω slipping, K e + d Δω stuck).
        let mut c = consts(6e4, 0.0, 500.0, 400.0);
        c.d_parallel = 6e4;
        let (m, e_dot) = clutch_torque(&c, 1.0, 400.0 / 6e4, 0.5);
        assert_eq!(m, 400.0 + 6e4 * 0.5);
        assert_eq!(e_dot, 0.0);
        let (m, e_dot) = clutch_torque(&c, 0.0, 1e-3, 2e-3);
        assert_eq!(m, 60.0 + 120.0);
        assert_eq!(e_dot, 2e-3);
        // The stick test sees the friction branch only: K e = 600 > 500 slips, whatever
        // Δω makes the damper carry.
        assert_eq!(clutch_update(&c, 0.0, 1e-2, -1.0).0, 1.0);
        assert_eq!(clutch_update(&c, 0.0, 8e-3, 10.0).0, 0.0);
    }

    #[test]
    fn free_clutch_transmits_nothing() {
        let c = consts(0.0, 0.0, 0.0, 0.0);
        for (mode, e, dw) in [(0.0, 0.0, 3.0), (1.0, 0.0, -2.0), (-1.0, 1.0, 1.0)] {
            let (m, _) = clutch_torque(&c, mode, e, dw);
            assert_eq!(m, 0.0);
            let (mode2, _) = clutch_update(&c, mode, e, dw);
            assert_eq!(clutch_torque(&c, mode2, e, dw).0, 0.0);
        }
    }
}
