//! CPU/GPU consistency: random batches covering every configuration, the element-wise
//! comparison of two back ends' results in ULPs and relative terms, and the report the
//! `check` command and the conformance tests print.

use crate::engine::{Run, VariantResult};
use crate::params::{Params, P};
use crate::physics::accumulators::{accum_names, N_ACCUM};
use crate::physics::vehicle::{Config, N_STATE};
use std::fmt;

/// SplitMix64: a small, well-mixed generator, so a seed reproduces a batch exactly.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    /// Log-uniform in [a, b).
    pub fn log_uniform(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.unit()).exp()
    }
}

/// A fresh seed from the clock (printed by every caller so a run can be repeated), or
/// the environment variable `RAILSWEEP_SEED` when set, to repeat one.
pub fn fresh_seed() -> u64 {
    if let Some(seed) = std::env::var("RAILSWEEP_SEED")
        .ok()
        .and_then(|s| s.trim().parse().ok())
    {
        return seed;
    }
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0);
    SplitMix64(t ^ 0x5EED).next_u64()
}

/// `n` random variants cycling through every vehicle × wheelset kind × contact model,
/// with flange contact on half of them, random conicity, speed, suspension and clutch
/// (stick–slip happens: stick torques down to 0), the optional terms (gravitational
/// stiffness, roll creepage, gyroscopic, spin creep, damping) each on and off, stable and
/// unstable ones.
pub fn random_batch(seed: u64, n: usize) -> Vec<Params> {
    let mut rng = SplitMix64(seed);
    let vehicles = ["wheelset", "bogie", "half_car", "full_car", "two_axle"];
    let kinds = ["solid", "irw", "dcw"];
    let models = ["linear", "saturated"];
    (0..n)
        .map(|i| {
            let mut p = crate::presets::params("cho-kwak-2012").expect("preset");
            let set = |p: &mut Params, k: &str, v: &str| p.set_text(k, v).expect("valid");
            set(&mut p, "vehicle", vehicles[i % 5]);
            let kind = kinds[(i / 5) % 3];
            set(&mut p, "wheelset.kind", kind);
            set(&mut p, "contact.model", models[(i / 15) % 2]);
            set(
                &mut p,
                "flange.enabled",
                if rng.unit() < 0.5 { "true" } else { "false" },
            );
            let r = |p: &mut Params, key: P, v: f64| p.set(key, v).expect("in range");
            r(&mut p, P::Conicity, rng.uniform(0.02, 0.4));
            r(&mut p, P::Speed, rng.uniform(5.0, 80.0));
            r(&mut p, P::PrimaryKx, rng.log_uniform(1e5, 2e7));
            r(&mut p, P::PrimaryKy, rng.log_uniform(1e5, 1e7));
            r(&mut p, P::SecondaryKy, rng.log_uniform(5e4, 5e5));
            let stick = rng.uniform(0.0, 1500.0);
            r(&mut p, P::ClutchStickTorque, stick);
            r(&mut p, P::ClutchSlipTorque, stick * rng.unit());
            r(&mut p, P::ClutchStiffness, rng.log_uniform(1e3, 1e6));
            r(&mut p, P::ClutchDamping, rng.uniform(0.0, 2e3));
            r(&mut p, P::SpinInertia, rng.uniform(15.0, 60.0));
            r(&mut p, P::WheelsetSpinInertia, rng.uniform(30.0, 120.0));
            r(&mut p, P::TimeStep, if kind == "dcw" { 2e-4 } else { 4e-4 });
            r(&mut p, P::SecondaryCy, rng.uniform(0.0, 2e4));
            r(&mut p, P::CreepLateralSpin, rng.uniform(0.0, 5e3));
            if rng.unit() < 0.15 {
                r(&mut p, P::Friction, rng.uniform(0.05, 0.12)); // deep saturation (u >= 3)
            }
            // Optional terms on and off (Config::terms), so both forms of every term run.
            for key in [
                "contact.gravitational_stiffness",
                "contact.roll_creepage",
                "wheelset.gyroscopic",
            ] {
                set(&mut p, key, if rng.unit() < 0.5 { "true" } else { "false" });
            }
            if rng.unit() < 0.3 {
                r(&mut p, P::CreepLateralSpin, 0.0);
                r(&mut p, P::CreepSpin, 0.0);
            }
            if rng.unit() < 0.3 {
                for key in [P::PrimaryCx, P::PrimaryCy, P::SecondaryCx, P::SecondaryCy] {
                    r(&mut p, key, 0.0);
                }
            }
            // Clutch edge cases: no damping, no spring, breakaway at zero torque.
            match rng.next_u64() % 8 {
                0 => r(&mut p, P::ClutchDamping, 0.0),
                1 => r(&mut p, P::ClutchStiffness, 0.0),
                2 => {
                    r(&mut p, P::ClutchSlipTorque, 0.0);
                    r(&mut p, P::ClutchStickTorque, 0.0);
                }
                _ => {}
            }
            // Track input on about a third: curves of both hands (transitions of zero or
            // positive length, with cant) and lateral bumps.
            match rng.next_u64() % 6 {
                0 | 1 => {
                    let hand = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
                    r(
                        &mut p,
                        P::TrackRadius,
                        hand * rng.log_uniform(150.0, 3000.0),
                    );
                    r(&mut p, P::TrackCant, rng.uniform(0.0, 0.15));
                    r(&mut p, P::TrackLeadIn, rng.uniform(0.0, 20.0));
                    let l1 = if rng.unit() < 0.3 {
                        0.0
                    } else {
                        rng.uniform(5.0, 40.0)
                    };
                    r(&mut p, P::TrackEntryTransition, l1);
                    r(&mut p, P::TrackCurveLength, rng.uniform(10.0, 60.0));
                    let l2 = if rng.unit() < 0.3 {
                        0.0
                    } else {
                        rng.uniform(5.0, 40.0)
                    };
                    r(&mut p, P::TrackExitTransition, l2);
                    // The quasi-static wheel-load transfer on most curves.
                    if rng.unit() < 0.7 {
                        r(&mut p, P::CgHeight, rng.uniform(0.5, 2.0));
                        r(&mut p, P::RollFlexibility, rng.uniform(0.0, 0.3));
                    }
                }
                2 => {
                    r(&mut p, P::IrregularityAmplitude, rng.uniform(-0.01, 0.01));
                    r(&mut p, P::IrregularityStart, rng.uniform(0.0, 20.0));
                    r(&mut p, P::IrregularityLength, rng.uniform(2.0, 30.0));
                }
                _ => {}
            }
            // Profile contact on about a third, over two rail inclinations and two
            // gauges: a job's variants read several tables.
            if rng.unit() < 0.3 {
                set(&mut p, "contact.geometry", "profiles");
                let incl = if rng.unit() < 0.5 { 0.025 } else { 0.05 };
                r(&mut p, P::RailInclination, incl);
                let gauge = if rng.unit() < 0.5 { 1.435 } else { 1.432 };
                r(&mut p, P::TrackGauge, gauge);
            }
            p
        })
        .collect()
}

/// Distance between two `f32` in units in the last place (NaN = NaN is 0; NaN vs a
/// number is `u64::MAX`; +0 and −0 are 0 apart).
pub fn ulps(a: f32, b: f32) -> u64 {
    if a.is_nan() || b.is_nan() {
        return if a.is_nan() && b.is_nan() {
            0
        } else {
            u64::MAX
        };
    }
    let ord = |x: f32| {
        let i = x.to_bits() as i32 as i64;
        if i < 0 {
            -(i & 0x7fff_ffff)
        } else {
            i
        }
    };
    (ord(a) - ord(b)).unsigned_abs()
}

/// |a − b| / max(|a|, |b|), 0 when both are 0, ∞ when exactly one is non-finite.
pub fn rel_diff(a: f32, b: f32) -> f64 {
    let (a, b) = (a as f64, b as f64);
    if a == b || (a.is_nan() && b.is_nan()) {
        return 0.0;
    }
    if !a.is_finite() || !b.is_finite() {
        return f64::INFINITY;
    }
    (a - b).abs() / a.abs().max(b.abs())
}

/// The worst element of one compared quantity.
#[derive(Clone, Debug, Default)]
pub struct Worst {
    /// Quantity name, e.g. `ws1.y` or `ws2.energy_l`.
    pub name: String,
    /// Largest ULP distance.
    pub ulps: u64,
    /// Largest relative difference.
    pub rel: f64,
    /// Variant index of the largest ULP distance.
    pub variant: usize,
    /// The two values there (a, b).
    pub values: (f32, f32),
    /// Elements compared.
    pub compared: u64,
    /// Elements bit-identical.
    pub identical: u64,
}

impl Worst {
    fn add(&mut self, variant: usize, a: f32, b: f32) {
        let u = ulps(a, b);
        let r = rel_diff(a, b);
        self.compared += 1;
        if a.to_bits() == b.to_bits() {
            self.identical += 1;
        }
        if self.compared == 1 || u > self.ulps {
            self.ulps = u;
            self.variant = variant;
            self.values = (a, b);
        }
        if r > self.rel {
            self.rel = r;
        }
    }
}

/// Requirements of the consistency check.
#[derive(Clone, Copy, Debug)]
pub struct Tolerances {
    /// States of non-diverged variants [ULP].
    pub state_ulps: u64,
    /// Accumulated metrics, relative.
    pub accum_rel: f64,
    /// Require every state, metric, clutch mode and divergence step bit-identical
    /// (what the fenced shader gives on lavapipe; the test suite holds it to that).
    pub bit_identical: bool,
}

impl Default for Tolerances {
    /// Issue 3's requirement: 4 ULP on states, 1e-5 relative on metrics.
    fn default() -> Self {
        Tolerances {
            state_ulps: 4,
            accum_rel: 1e-5,
            bit_identical: false,
        }
    }
}

impl Tolerances {
    /// Bit identity of everything.
    pub fn bit_identical() -> Self {
        Tolerances {
            state_ulps: 0,
            accum_rel: 0.0,
            bit_identical: true,
        }
    }
}

/// Comparison of two back ends on one batch.
#[derive(Clone, Debug)]
pub struct Report {
    /// Name of back end a.
    pub a: String,
    /// Name of back end b.
    pub b: String,
    /// Variants compared.
    pub variants: usize,
    /// Variants diverged on a (and b).
    pub diverged: (usize, usize),
    /// Variants whose verdict (status: decaying, growing, …) differs.
    pub verdict_mismatch: Vec<usize>,
    /// Variants whose diverged flag or divergence step differs.
    pub diverged_mismatch: Vec<usize>,
    /// Non-diverged variants whose clutch modes or metrics are not bit-identical.
    pub other_mismatch: Vec<usize>,
    /// Variants whose whole state vector is bit-identical (among non-diverged).
    pub states_identical: usize,
    /// Worst element per state entry (non-diverged variants).
    pub states: Vec<Worst>,
    /// Worst element per accumulator.
    pub accum: Vec<Worst>,
    /// Tolerances applied.
    pub tol: Tolerances,
    /// Parameter text of the variants named in the report (index → description).
    pub described: Vec<(usize, String)>,
}

/// One line describing a variant's parameters for reports.
pub fn describe(p: &Params) -> String {
    use crate::params::format_value;
    let keys = [
        P::Vehicle,
        P::WheelsetKind,
        P::ContactModel,
        P::ContactGeometry,
        P::RailInclination,
        P::TrackGauge,
        P::FlangeEnabled,
        P::Conicity,
        P::Speed,
        P::PrimaryKx,
        P::PrimaryKy,
        P::ClutchStickTorque,
        P::ClutchSlipTorque,
        P::ClutchStiffness,
        P::ClutchDamping,
        P::TrackRadius,
        P::TrackCant,
        P::CgHeight,
        P::TimeStep,
    ];
    keys.iter()
        .map(|&k| format!("{}={}", k.key(), format_value(k, p.get(k))))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Compares results `ra` (back end `a`) and `rb` element by element.
#[allow(clippy::too_many_arguments)] // the two sides plus the batch's description
pub fn compare(
    a: &str,
    b: &str,
    params: &[Params],
    configs: &[Config],
    ra: &[VariantResult],
    rb: &[VariantResult],
    run: &Run,
    tol: Tolerances,
) -> Report {
    let mut states: Vec<Worst> = (0..N_STATE)
        .map(|i| Worst {
            name: Config::state_name(i).0,
            ..Default::default()
        })
        .collect();
    let names = accum_names();
    let mut accum: Vec<Worst> = (0..N_ACCUM)
        .map(|i| Worst {
            name: names[i].0.clone(),
            ..Default::default()
        })
        .collect();
    let mut verdict_mismatch = Vec::new();
    let mut diverged_mismatch = Vec::new();
    let mut other_mismatch = Vec::new();
    let mut states_identical = 0;
    let mut diverged = (0, 0);
    for (v, (x, y)) in ra.iter().zip(rb).enumerate() {
        diverged.0 += x.diverged as usize;
        diverged.1 += y.diverged as usize;
        let tol = crate::verdict::DEFAULT_GROWTH_TOLERANCE;
        let judge = |r| crate::verdict::judge_variant(r, run, &params[v], tol).status;
        if judge(x) != judge(y) {
            verdict_mismatch.push(v);
        }
        if x.diverged != y.diverged || x.diverged_step != y.diverged_step {
            diverged_mismatch.push(v);
        }
        if x.diverged || y.diverged {
            continue;
        }
        let active = configs[v].active_states(true);
        let mut same = true;
        for &k in &active {
            states[k].add(v, x.state[k], y.state[k]);
            same &= x.state[k].to_bits() == y.state[k].to_bits();
        }
        states_identical += same as usize;
        for (k, w) in accum.iter_mut().enumerate() {
            w.add(v, x.accum[k], y.accum[k]);
        }
        if x.modes.map(f32::to_bits) != y.modes.map(f32::to_bits)
            || x.accum.map(f32::to_bits) != y.accum.map(f32::to_bits)
        {
            other_mismatch.push(v);
        }
    }
    states.retain(|w| w.compared > 0);
    accum.retain(|w| w.compared > 0);
    let mut report = Report {
        a: a.into(),
        b: b.into(),
        variants: ra.len(),
        diverged,
        verdict_mismatch,
        diverged_mismatch,
        other_mismatch,
        states_identical,
        states,
        accum,
        tol,
        described: Vec::new(),
    };
    let mut named: Vec<usize> = report
        .states
        .iter()
        .chain(&report.accum)
        .filter(|w| w.ulps > 0)
        .map(|w| w.variant)
        .chain(report.verdict_mismatch.iter().copied())
        .collect();
    named.sort();
    named.dedup();
    named.truncate(12);
    report.described = named
        .into_iter()
        .map(|i| (i, describe(&params[i])))
        .collect();
    report
}

impl Report {
    /// Worst ULP over all states.
    pub fn worst_state_ulps(&self) -> u64 {
        self.states.iter().map(|w| w.ulps).max().unwrap_or(0)
    }
    /// Worst relative difference over all accumulators.
    pub fn worst_accum_rel(&self) -> f64 {
        self.accum.iter().map(|w| w.rel).fold(0.0, f64::max)
    }
    /// Whether every requirement holds.
    pub fn passed(&self) -> bool {
        let loose = self.worst_state_ulps() <= self.tol.state_ulps
            && self.worst_accum_rel() <= self.tol.accum_rel
            && self.verdict_mismatch.is_empty()
            && self.diverged_mismatch.is_empty();
        let exact = !self.tol.bit_identical
            || (self.other_mismatch.is_empty()
                && self.states_identical == self.variants - self.diverged.0);
        loose && exact
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "consistency: {} vs {}", self.a, self.b)?;
        let ok = self.variants - self.diverged.0.max(self.diverged.1);
        writeln!(
            f,
            "variants {}: diverged {} / {}; states bit-identical in {} of {} non-diverged",
            self.variants, self.diverged.0, self.diverged.1, self.states_identical, ok
        )?;
        writeln!(
            f,
            "{:<18} {:>10} {:>12} {:>9} {:>14} {:>14}",
            "quantity", "max ULP", "max rel", "variant", "a", "b"
        )?;
        for w in self.states.iter().chain(&self.accum) {
            let ulp = if w.ulps == u64::MAX {
                "NaN".to_string()
            } else {
                w.ulps.to_string()
            };
            writeln!(
                f,
                "{:<18} {:>10} {:>12.3e} {:>9} {:>14.6e} {:>14.6e}  ({} of {} identical)",
                w.name, ulp, w.rel, w.variant, w.values.0, w.values.1, w.identical, w.compared
            )?;
        }
        writeln!(
            f,
            "worst state: {} ULP (limit {}); worst accumulator: {:.3e} relative (limit {:.0e})",
            self.worst_state_ulps(),
            self.tol.state_ulps,
            self.worst_accum_rel(),
            self.tol.accum_rel
        )?;
        writeln!(
            f,
            "verdicts (status) differing: {}; divergence (flag or step) differing: {}; clutch modes or metrics not bit-identical: {}{}",
            self.verdict_mismatch.len(),
            self.diverged_mismatch.len(),
            self.other_mismatch.len(),
            if self.tol.bit_identical { " (bit identity required)" } else { "" }
        )?;
        for (i, d) in &self.described {
            writeln!(f, "  variant {i}: {d}")?;
        }
        write!(f, "{}", if self.passed() { "PASS" } else { "FAIL" })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{integrate_variant, Run};
    use crate::physics::Vehicle;

    /// `check` exits 1 when the report fails: one ULP in one state fails bit identity
    /// (and passes issue 3's 4-ULP bound); a changed verdict fails both.
    #[test]
    fn one_ulp_fails_bit_identity() {
        let ps = random_batch(11, 6);
        let vs: Vec<_> = ps
            .iter()
            .map(|p| Vehicle::<f32>::from_params(p).unwrap())
            .collect();
        let configs: Vec<_> = vs.iter().map(|v| v.config).collect();
        let run = Run::new(400, 0.003, 0.005);
        let a: Vec<_> = vs.iter().map(|v| integrate_variant(v, &run)).collect();
        let k = a
            .iter()
            .position(|r| !r.diverged)
            .expect("a variant that does not diverge");
        let mut b = a.clone();
        b[k].state[0] = f32::from_bits(b[k].state[0].to_bits() + 1);
        let cmp = |b: &[VariantResult], tol| compare("a", "b", &ps, &configs, &a, b, &run, tol);
        assert!(cmp(&a, Tolerances::bit_identical()).passed());
        assert!(!cmp(&b, Tolerances::bit_identical()).passed());
        assert!(cmp(&b, Tolerances::default()).passed());
        let mut c = a.clone();
        c[k].diverged = true;
        c[k].diverged_step = 7;
        let r = cmp(&c, Tolerances::default());
        assert!(!r.passed());
        assert_eq!(r.verdict_mismatch, vec![k]);
    }
}
