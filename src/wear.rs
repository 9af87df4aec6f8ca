//! Wear and rolling-contact-fatigue functions of the energy dissipated in a contact,
//! Tγ = creep force × creepage [N] (= frictional power / speed): the University of
//! Sheffield (USFD) wear function and the Whole Life Rail Model's RCF damage function.
//! `curving` evaluates them at each wheel's steady-curve Tγ and contact area;
//! docs/scenarios.md §curving gives the sources and the choices.

/// The USFD wear coefficient K [µg/(m·mm²)] of R8T wheel steel on UIC60 900A rail
/// against Tγ/A [N/mm²] (Braghin, Lewis, Dwyer-Joyce & Bruni 2006, Wear 261):
/// K = 5.3 Tγ/A below 10.4 (mild), 55.0 from 10.4 to 77.2 (severe), 61.9 Tγ/A − 4778.7
/// above (catastrophic). The published catastrophic line starts at −0.02 at 77.2 and
/// reaches the plateau at 78.09: between the two the plateau's 55.0 is kept (a wear rate
/// that falls as the load rises is an artefact of the fit, not a regime).
pub fn usfd_wear_coefficient(tg_over_a: f64) -> f64 {
    let x = tg_over_a.max(0.0);
    if x < 10.4 {
        5.3 * x
    } else if x <= 77.2 {
        55.0
    } else {
        (61.9 * x - 4778.7).max(55.0)
    }
}

/// Wheel material lost per metre rolled [µg/m]: K(Tγ/A) × A, with `tgamma` [N] and the
/// contact area `area_mm2` [mm²]; 0 without contact area.
pub fn usfd_wear_rate(tgamma: f64, area_mm2: f64) -> f64 {
    if area_mm2 > 0.0 {
        usfd_wear_coefficient(tgamma / area_mm2) * area_mm2
    } else {
        0.0
    }
}

/// The thresholds of the Whole Life Rail Model RCF damage function [N] (Burstow 2003,
/// RSSB / AEA Technology report; `wear.rcf_*` parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcfThresholds {
    /// Below it no crack grows (15 N; some later work uses 20 N).
    pub onset: f64,
    /// Where the damage peaks (65 N).
    pub peak: f64,
    /// Where wear removes cracks faster than they grow: no damage above (175 N).
    pub wear_out: f64,
}

/// Damage per unit of Tγ above the onset, per wheel passage (Burstow 2003: 1e-5 / N,
/// so 5e-4 at the 65 N peak; a crack initiates at a cumulative damage of 1).
pub const RCF_SLOPE: f64 = 1.0e-5;

/// The WLRM RCF damage per wheel passage at `tgamma` [N]: 0 below the onset, rising by
/// [`RCF_SLOPE`] per N to the peak, then falling linearly to 0 at `wear_out`.
pub fn wlrm_rcf_damage(tgamma: f64, t: &RcfThresholds) -> f64 {
    let top = RCF_SLOPE * (t.peak - t.onset);
    if tgamma <= t.onset || tgamma >= t.wear_out {
        0.0
    } else if tgamma <= t.peak {
        RCF_SLOPE * (tgamma - t.onset)
    } else {
        top * (t.wear_out - tgamma) / (t.wear_out - t.peak)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn usfd_regimes() {
        assert_eq!(usfd_wear_coefficient(0.0), 0.0);
        assert!((usfd_wear_coefficient(5.0) - 26.5).abs() < 1e-12);
        assert_eq!(usfd_wear_coefficient(10.4), 55.0);
        assert_eq!(usfd_wear_coefficient(50.0), 55.0);
        assert_eq!(
            usfd_wear_coefficient(77.5),
            55.0,
            "the plateau kept up to 78.09"
        );
        assert!((usfd_wear_coefficient(100.0) - 1411.3).abs() < 1e-9);
        // Non-decreasing over the whole range.
        let mut last = 0.0;
        for i in 0..2000 {
            let k = usfd_wear_coefficient(i as f64 * 0.1);
            assert!(k >= last, "at {}", i as f64 * 0.1);
            last = k;
        }
        // 100 N over 100 mm² (1 N/mm², mild): 5.3 µg/(m mm²) x 100 mm².
        assert!((usfd_wear_rate(100.0, 100.0) - 530.0).abs() < 1e-9);
        assert_eq!(usfd_wear_rate(100.0, 0.0), 0.0);
    }

    #[test]
    fn wlrm_shape() {
        let t = RcfThresholds {
            onset: 15.0,
            peak: 65.0,
            wear_out: 175.0,
        };
        assert_eq!(wlrm_rcf_damage(10.0, &t), 0.0);
        assert!((wlrm_rcf_damage(40.0, &t) - 2.5e-4).abs() < 1e-15);
        assert!((wlrm_rcf_damage(65.0, &t) - 5.0e-4).abs() < 1e-15);
        assert!((wlrm_rcf_damage(120.0, &t) - 2.5e-4).abs() < 1e-15);
        assert_eq!(wlrm_rcf_damage(175.0, &t), 0.0);
        assert_eq!(wlrm_rcf_damage(300.0, &t), 0.0);
    }
}
