//! Track geometry as seen by one body: curvature, its rate along the track, cant,
//! and a track-fixed lateral alignment irregularity, all as functions of distance.
//!
//! The GPU kernel is generated from this code (`engine::kernel`).
//!
//! A curve is tangent (`track.lead_in`), then an entry transition over which
//! curvature and cant rise linearly (a clothoid with linear cant ramp), the circular
//! arc of radius `track.radius`, an exit transition, and tangent again (seed 001's
//! R = 1500 m curve with transitions; Wu et al. 2014 Table 3). Curvature enters the
//! equations through the cant-deficiency force m (g·φ − V²κ), the yaw inertia term
//! −I V² dκ/ds, the curvature of the wheel paths (longitudinal creepage ±bκ, spin
//! creepage κ) and the suspension geometry between bodies at different stations
//! (Cho & Kwak 2012 eqs 15–18; seed 001 eq 1). See `docs/model.md` §Track.

use super::real::Real;

/// Standard gravity [m/s²].
pub const GRAVITY: f64 = 9.80665;

/// Per-variant track constants (precomputed on the host, uploaded as-is to the GPU).
#[derive(Clone, Copy, Debug)]
pub struct TrackConsts<R> {
    /// Start of the entry transition [m].
    pub s_entry: R,
    /// Start of the circular arc [m].
    pub s_arc: R,
    /// Start of the exit transition [m].
    pub s_exit: R,
    /// End of the exit transition [m].
    pub s_end: R,
    /// Curvature of the arc, 1/R [1/m] (positive: curve to the left).
    pub kappa0: R,
    /// Cant angle in the arc [rad] (positive raises the right rail, for left curves).
    pub cant0: R,
    /// 1 / entry transition length [1/m] (0 when the length is 0).
    pub inv_l_entry: R,
    /// 1 / exit transition length [1/m] (0 when the length is 0).
    pub inv_l_exit: R,
    /// Start of the lateral bump [m].
    pub irr_start: R,
    /// 1 / bump length [1/m].
    pub irr_inv_len: R,
    /// 16 × bump amplitude [m].
    pub irr_amp16: R,
    /// 32 × bump amplitude / bump length [1].
    pub irr_slope32: R,
}

/// Track quantities at one station.
#[derive(Clone, Copy, Debug)]
pub struct TrackPoint<R> {
    /// Curvature κ [1/m].
    pub kappa: R,
    /// dκ/ds [1/m²].
    pub dkappa: R,
    /// Cant angle φ [rad].
    pub cant: R,
    /// Lateral alignment of the rails y_t [m].
    pub y_irr: R,
    /// Its slope dy_t/ds [1].
    pub dy_irr: R,
}

impl<R: Real> TrackPoint<R> {
    /// Tangent, perfectly aligned track.
    pub fn zero() -> Self {
        let z = R::c(0.0);
        TrackPoint {
            kappa: z,
            dkappa: z,
            cant: z,
            y_irr: z,
            dy_irr: z,
        }
    }
}

/// Curve ramp r(s) ∈ [0, 1] and its slope dr/ds: 0 on tangents, linear in the
/// transitions, 1 on the arc. Written as a chain of selects (no branches).
#[inline(always)]
pub fn curve_ramp<R: Real>(t: &TrackConsts<R>, s: R) -> (R, R) {
    let _scope = R::scope("track::curve_ramp");
    let zero = R::c(0.0);
    let one = R::c(1.0);
    // s >= s_entry  <=>  !(s < s_entry)
    let r = R::select_lt(s, t.s_entry, zero, (s - t.s_entry) * t.inv_l_entry);
    let dr = R::select_lt(s, t.s_entry, zero, t.inv_l_entry);
    let r = R::select_lt(s, t.s_arc, r, one);
    let dr = R::select_lt(s, t.s_arc, dr, zero);
    let r = R::select_lt(s, t.s_exit, r, (t.s_end - s) * t.inv_l_exit);
    let dr = R::select_lt(s, t.s_exit, dr, -t.inv_l_exit);
    let r = R::select_lt(s, t.s_end, r, zero);
    let dr = R::select_lt(s, t.s_end, dr, zero);
    (r, dr)
}

/// Lateral alignment bump y_t(s) = 16 A u²(1−u)², u = (s − s0)/L on [0, 1), and its slope.
/// A polynomial, so both back ends evaluate it identically.
#[inline(always)]
pub fn irregularity<R: Real>(t: &TrackConsts<R>, s: R) -> (R, R) {
    let _scope = R::scope("track::irregularity");
    let zero = R::c(0.0);
    let one = R::c(1.0);
    let u = (s - t.irr_start) * t.irr_inv_len;
    let w = u * (one - u);
    let y = t.irr_amp16 * w * w;
    let dy = t.irr_slope32 * w * (one - (u + u));
    let inside_lo = R::select_lt(u, zero, zero, one);
    let inside = R::select_lt(u, one, inside_lo, zero);
    (y * inside, dy * inside)
}

/// [`track_at`] where there is track input (`track`, [`Config::track`]), else the zero
/// point (nothing evaluated).
///
/// [`Config::track`]: crate::physics::vehicle::Config::track
#[inline(always)]
pub fn track_point<R: Real>(t: &TrackConsts<R>, track: R::Flag, s: R) -> TrackPoint<R> {
    crate::choose_with!(R, track, track_at(t, s), TrackPoint::zero())
}

/// Everything a body at station `s` needs from the track.
#[inline(always)]
pub fn track_at<R: Real>(t: &TrackConsts<R>, s: R) -> TrackPoint<R> {
    let _scope = R::scope("track::track_at");
    let (r, dr) = curve_ramp(t, s);
    let (y_irr, dy_irr) = irregularity(t, s);
    TrackPoint {
        kappa: t.kappa0 * r,
        dkappa: t.kappa0 * dr,
        cant: t.cant0 * r,
        y_irr,
        dy_irr,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn consts(l1: f64, lc: f64, l2: f64) -> TrackConsts<f64> {
        let s0 = 10.0;
        let inv = |l: f64| if l > 0.0 { 1.0 / l } else { 0.0 };
        TrackConsts {
            s_entry: s0,
            s_arc: s0 + l1,
            s_exit: s0 + l1 + lc,
            s_end: s0 + l1 + lc + l2,
            kappa0: 1.0 / 100.0,
            cant0: 0.05,
            inv_l_entry: inv(l1),
            inv_l_exit: inv(l2),
            irr_start: 5.0,
            irr_inv_len: 0.5,
            irr_amp16: 16.0 * 0.002,
            irr_slope32: 32.0 * 0.002 * 0.5,
        }
    }

    #[test]
    fn ramp_is_piecewise_linear_and_continuous() {
        let t = consts(20.0, 50.0, 20.0);
        let k = |s: f64| track_at(&t, s).kappa;
        assert_eq!(k(0.0), 0.0);
        assert!((k(20.0) - 0.005).abs() < 1e-15);
        assert!((k(40.0) - 0.01).abs() < 1e-15);
        assert!((k(80.0) - 0.01).abs() < 1e-15);
        assert!((k(90.0) - 0.005).abs() < 1e-15);
        assert_eq!(k(101.0), 0.0);
        // slope matches finite differences inside the transitions
        for s in [15.0, 25.0, 85.0, 95.0, 60.0] {
            let fd = (k(s + 1e-4) - k(s - 1e-4)) / 2e-4;
            assert!((track_at(&t, s).dkappa - fd).abs() < 1e-9, "s = {s}");
        }
    }

    #[test]
    fn zero_length_transitions_step() {
        let t = consts(0.0, 50.0, 0.0);
        assert_eq!(track_at(&t, 9.99).kappa, 0.0);
        assert_eq!(track_at(&t, 10.0).kappa, 0.01);
        assert_eq!(track_at(&t, 60.0).kappa, 0.0);
        assert_eq!(track_at(&t, 30.0).dkappa, 0.0);
    }

    #[test]
    fn bump_peak_and_slope() {
        let t = consts(0.0, 0.0, 0.0);
        let p = track_at(&t, 6.0); // u = 0.5
        assert!((p.y_irr - 0.002).abs() < 1e-15);
        assert!(p.dy_irr.abs() < 1e-15);
        for s in [5.3, 5.9, 6.7] {
            let fd = (track_at(&t, s + 1e-6).y_irr - track_at(&t, s - 1e-6).y_irr) / 2e-6;
            assert!((track_at(&t, s).dy_irr - fd).abs() < 1e-8);
        }
        assert_eq!(track_at(&t, 4.0).y_irr, 0.0);
        assert_eq!(track_at(&t, 7.5).y_irr, 0.0);
    }
}

crate::blend_fields!(TrackPoint {
    kappa,
    dkappa,
    cant,
    y_irr,
    dy_irr
});
