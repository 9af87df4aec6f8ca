//! Scenarios other than `stability_at_speed`, run through the CLI, and the `.npy`
//! arrays of a result, each column checked against an independent computation.

use crate::cli::{ok_in, Dir};
use crate::physics::closed_form_critical_speed;
use railsweep::consistency::{fresh_seed, SplitMix64};
use railsweep::params::P;
use railsweep::render::contour::Side;
use railsweep::scenario::{Boundary, ScenarioKind};
use railsweep::stability;
use railsweep::sweep::{LinearSearch, Sweep};
use std::collections::HashMap;
use std::path::Path;

/// `variants.csv` as rows of cells by column name (units stripped from the header).
pub(crate) fn csv_by_name(path: &Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|h| h.split(" [").next().unwrap().to_string())
        .collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "row width: {l}");
            header
                .iter()
                .cloned()
                .zip(cells.iter().map(|c| c.to_string()))
                .collect()
        })
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The Wickens wheelset (no gravitational stiffness, gyroscopic, spin or roll-rate
/// terms, no damping) over conicity x primary.kx: 6 x 4 = 24 variants.
const WICKENS_LINEAR: &str = r#"name = "wickens-linear"
preset = "cho-kwak-2012"

[set]
"vehicle" = "wheelset"
"wheelset.kind" = "solid"
"contact.gravitational_stiffness" = false
"contact.roll_creepage" = false
"wheelset.gyroscopic" = false
"creep.lateral_spin" = 0
"creep.spin" = 0
"primary.cx" = 0
"primary.cy" = 0
"primary.ky" = "1 MN/m"

[scenario]
kind = "linear_stability"
speed = "100 km/h"
search_from = "1 m/s"
search_to = "300 m/s"

[[axis]]
key = "wheel.conicity"
from = 0.15
to = 0.4
steps = 6

[[axis]]
key = "primary.kx"
values = ["1 MN/m", "2 MN/m", "3 MN/m", "5 MN/m"]
"#;

/// Every `linear_stability` column of every variant against an independent value: the
/// critical speed against the closed form (0.5 %) and against the fine scan of
/// `railsweep linear` (2 mm/s), the hunting frequency against the fine scan's, the
/// growth rate and the least damping ratio against the full mode table at the speed,
/// and the side of the damping ratio's zero that its map ticks as unstable against the
/// verdict; and every `.npy` array against the CSV.
#[test]
fn linear_stability_sweep_gives_the_closed_form_critical_speed_per_variant() {
    let dir = Dir::new();
    // At 300 km/h (83 m/s), between the variants' critical speeds (47 to 245 m/s):
    // variants stable and unstable at the speed.
    let text = WICKENS_LINEAR.replace("speed = \"100 km/h\"", "speed = \"300 km/h\"");
    assert_ne!(text, WICKENS_LINEAR);
    dir.write("sweep.toml", &text);
    let out = ok_in(&dir, &["run", "sweep.toml", "--out", "res"]);
    assert!(out.contains("24 variants"), "{out}");
    let sweep = Sweep::load(&dir.join("sweep.toml")).unwrap();
    let rows = csv_by_name(&dir.join("res/variants.csv"));
    assert_eq!(rows.len(), 24);
    let num = |r: &HashMap<String, String>, k: &str| -> Option<f64> {
        let c = &r[k];
        (!c.is_empty()).then(|| c.parse().unwrap_or_else(|_| panic!("{k} = {c}")))
    };
    // The side of its zero that the damping ratio's map ticks as unstable.
    let damping = ScenarioKind::LinearStability
        .maps()
        .iter()
        .find(|m| m.column == "damping_ratio")
        .unwrap();
    let Some(Boundary::Level { value, unstable }) = damping.boundary else {
        panic!("the damping ratio's map has no level boundary")
    };
    let mut found = 0;
    // Variants on the stable and on the unstable side of it.
    let mut sides = [0; 2];
    for (i, r) in rows.iter().enumerate() {
        let p = sweep.variant(i as u64);
        assert_eq!(num(r, "index"), Some(i as f64));
        assert_eq!(num(r, "wheel.conicity"), Some(p.get(P::Conicity)));
        // V_A: the closed form, and the fine scan.
        let fine = stability::critical_speed(&p, 1.0, 300.0).unwrap();
        match closed_form_critical_speed(&p).filter(|&v| v < 300.0) {
            Some(expect) => {
                let v = num(r, "critical_speed").unwrap_or_else(|| panic!("row {i}: {r:?}"));
                println!(
                    "variant {i} (lambda {:.3}, kx {:.0e}): closed form {expect:.3} m/s, sweep {v:.3} m/s",
                    p.get(P::Conicity),
                    p.get(P::PrimaryKx)
                );
                assert!(rel(v, expect) < 0.005, "row {i}: {v} vs {expect}");
                let vf = fine.critical_speed_m_s.unwrap();
                assert!((v - vf).abs() <= 2e-3, "row {i}: {v} vs fine {vf}");
                let ff = fine.hunting_frequency_hz.unwrap();
                let f = num(r, "hunting_frequency").unwrap();
                assert!(rel(f, ff) < 1e-3, "row {i}: {f} Hz vs fine {ff} Hz");
                assert_eq!(r["critical_mode"], fine.critical_mode.unwrap().name());
                assert_eq!(r["search"], "found");
                found += 1;
            }
            None => {
                assert_eq!(r["critical_speed"], "", "row {i}");
                assert_eq!(r["hunting_frequency"], "", "row {i}");
                assert_eq!(fine.critical_speed_m_s, None);
                assert_eq!(r["search"], "stable_to_limit");
            }
        }
        // At the speed: the full mode table.
        let speed = p.get(P::Speed);
        let modes = stability::modes(&p, speed).unwrap();
        let growth = modes.iter().map(|m| m.real).fold(f64::MIN, f64::max);
        assert_eq!(num(r, "growth_rate"), Some(growth), "row {i}");
        let least = modes
            .iter()
            .filter(|m| m.real.hypot(m.imag) > 1e-6)
            .min_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio))
            .unwrap();
        assert_eq!(
            num(r, "damping_ratio"),
            Some(least.damping_ratio),
            "row {i}"
        );
        assert_eq!(
            num(r, "damping_frequency"),
            Some(least.frequency_hz),
            "row {i}"
        );
        assert_eq!(r["damping_mode"], least.kind.name());
        let tol = 1e-9
            * modes
                .iter()
                .map(|m| m.real.hypot(m.imag))
                .fold(1.0, f64::max);
        // The map's ticked side is the verdict's: a mode growing, the least damping
        // ratio below zero (away from the verdict's tolerance).
        let dr = least.damping_ratio;
        let ticked = match unstable {
            Side::Above => dr >= value,
            Side::Below => dr < value,
        };
        if growth.abs() > tol {
            assert_eq!(
                ticked,
                growth > tol,
                "row {i}: damping ratio {dr}, growth {growth}"
            );
            sides[usize::from(ticked)] += 1;
        }
        let unstable = growth > tol;
        assert_eq!(r["unstable"], unstable.to_string());
        assert_eq!(r["status"], if unstable { "unstable" } else { "stable" });
        assert_eq!(r["reason"], "");
        assert!(num(r, "eigen_solves").unwrap() >= 2.0);
    }
    assert!(
        found >= 12,
        "only {found} of 24 variants have a V_A in range"
    );
    println!(
        "{} stable and {} unstable variants at the speed",
        sides[0], sides[1]
    );
    assert!(sides[0] > 0 && sides[1] > 0, "{sides:?}");
    // The arrays hold the CSV's values, shaped as the grid.
    let axes = dir.json("res/npy/axes.json");
    assert_eq!(
        axes["dims"],
        serde_json::json!(["wheel_conicity", "primary_kx"])
    );
    assert_eq!(axes["shape"], serde_json::json!([6, 4]));
    assert_eq!(
        axes["axes"][1]["values"],
        serde_json::json!([1e6, 2e6, 3e6, 5e6])
    );
    let manifest = dir.json("res/manifest.json");
    assert_eq!(manifest["scenario"]["kind"], "linear_stability");
    assert_eq!(manifest["scenario"]["search_to_m_s"], 300.0);
    assert!(manifest["run"]["backend"]
        .as_str()
        .unwrap()
        .contains("f64 eigenvalues"));
    assert_npy_matches_csv(&dir.join("res"), &rows, &[6, 4]);
}

/// Every `npy/<column>.npy` of the result in `res` against the CSV `rows`: the shape,
/// numbers bit for bit (NaN where empty, booleans 0/1), text as written.
pub(crate) fn assert_npy_matches_csv(res: &Path, rows: &[HashMap<String, String>], shape: &[u64]) {
    let axes: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(res.join("npy/axes.json")).unwrap()).unwrap();
    let metrics = axes["metrics"].as_array().unwrap();
    // Every CSV column but the index and the axis columns is an array.
    let n_axes = axes["axes"].as_array().unwrap().len();
    assert_eq!(metrics.len(), rows[0].len() - 1 - n_axes);
    for m in metrics {
        let m = m.as_str().unwrap();
        let bytes = std::fs::read(res.join(format!("npy/{m}.npy"))).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        assert_eq!(npy.shape(), shape, "{m}");
        assert_eq!(npy.order(), npyz::Order::C, "{m}");
        let unit = axes["units"][m].as_str().unwrap();
        if unit == "-" {
            let v: Vec<String> = npy.into_vec().unwrap();
            for (k, r) in rows.iter().enumerate() {
                assert_eq!(v[k], r[m], "{m}[{k}]");
            }
        } else {
            let v: Vec<f64> = npy.into_vec().unwrap();
            for (k, r) in rows.iter().enumerate() {
                let want = match r[m].as_str() {
                    "" => f64::NAN,
                    "true" => 1.0,
                    "false" => 0.0,
                    x => x.parse().unwrap(),
                };
                assert!(
                    v[k].to_bits() == want.to_bits() || (v[k].is_nan() && want.is_nan()),
                    "{m}[{k}]: npy {} vs csv {:?}",
                    v[k],
                    r[m]
                );
            }
        }
    }
}

/// The sweep's V_A search against the fine scan of `railsweep linear` on random
/// variants of every vehicle and wheelset kind: the same critical speed within 2 mm/s
/// (both are refined to 1 mm/s), or a documented miss — the fine scan's first unstable
/// band narrower than the coarse scan step.
#[test]
fn critical_speed_scan_agrees_with_the_fine_scan_on_random_variants() {
    let seed = fresh_seed();
    println!("seed {seed} (RAILSWEEP_SEED={seed} repeats this draw)");
    let mut rng = SplitMix64(seed);
    let search = LinearSearch {
        from: 1.0,
        to: 120.0,
        step: 5.0,
    };
    let base = railsweep::presets::params("cho-kwak-2012").unwrap();
    let (mut agree, mut narrow, mut solves_scan) = (0, 0, 0u32);
    let n = 24;
    for k in 0..n {
        let mut p = base.clone();
        let vehicle = ["wheelset", "two_axle", "bogie", "half_car"][k % 4];
        let kind = ["solid", "irw", "dcw"][(k / 4) % 3];
        p.set_text("vehicle", vehicle).unwrap();
        p.set_text("wheelset.kind", kind).unwrap();
        p.set(P::Conicity, rng.uniform(0.03, 0.4)).unwrap();
        p.set(P::PrimaryKx, rng.log_uniform(1e5, 2e7)).unwrap();
        p.set(P::SecondaryCx, rng.uniform(0.0, 2e5)).unwrap();
        p.set(P::SecondaryCy, rng.uniform(0.0, 2e5)).unwrap();
        if kind == "dcw" {
            p.set(P::ClutchStickTorque, rng.uniform(400.0, 2000.0))
                .unwrap();
        }
        let fast = stability::critical_speed_scan(&p, search).unwrap();
        let fine = stability::critical_speed(&p, search.from, search.to).unwrap();
        solves_scan += fast.evaluations;
        println!(
            "{k}: {vehicle} {kind}: scan {:?} {:?} ({} solves), fine {:?} {:?}",
            fast.status, fast.speed_m_s, fast.evaluations, fine.status, fine.critical_speed_m_s
        );
        match (fast.speed_m_s, fine.critical_speed_m_s) {
            (Some(a), Some(b)) if (a - b).abs() <= 2e-3 => {
                assert_eq!(fast.mode, fine.critical_mode, "variant {k}");
                agree += 1
            }
            (None, None) => {
                assert_eq!(fast.status, fine.status, "variant {k}");
                agree += 1
            }
            _ => {
                // The only allowed difference: the scan stepped over a band narrower
                // than its step: the unstable band after the fine scan's first
                // stable-to-unstable crossing (a return to stability within one step),
                // or the stable band before it (unstable on both sides of a band the
                // scan's points miss: regression `4.27-5.29 m/s stable band of a car`,
                // seen 2026-12-18); the scan then reports a later crossing or none.
                let c = fine
                    .crossings
                    .iter()
                    .position(|c| c.becomes_unstable)
                    .expect("the fine scan found a crossing the coarse one did not");
                let back = fine.crossings.get(c + 1).map(|b| b.speed_m_s);
                let width = back.unwrap_or(f64::INFINITY) - fine.crossings[c].speed_m_s;
                let stable_from = match c {
                    0 => search.from,
                    _ => fine.crossings[c - 1].speed_m_s,
                };
                let stable_width = fine.crossings[c].speed_m_s - stable_from;
                assert!(
                    width < search.step || stable_width < search.step,
                    "variant {k}: scan {fast:?} vs fine {fine:?}: unstable band {width} m/s, stable band before it {stable_width} m/s wide"
                );
                assert!(fast
                    .speed_m_s
                    .is_none_or(|a| a > fine.crossings[c].speed_m_s));
                narrow += 1;
            }
        }
    }
    println!(
        "{agree} of {n} agree, {narrow} narrow bands stepped over; {:.1} eigenvalue problems per variant (the fine scan: about {})",
        solves_scan as f64 / n as f64,
        ((search.to - search.from) / stability::SCAN_STEP) as u32
    );
    assert!(agree >= n - 3, "{agree} of {n}");
}

/// A sweep over the linear model's settings that does not fit its kind is refused
/// before anything is written, naming the key and the fix.
#[test]
fn linear_stability_settings_are_checked() {
    let dir = Dir::new();
    let with = |extra: &str| WICKENS_LINEAR.replace("search_to = \"300 m/s\"\n", extra);
    for (text, needles) in [
        (
            with("search_to = \"300 m/s\"\nduration = \"2 s\"\n"),
            vec![
                "scenario.duration",
                "not a setting of scenario kind \"linear_stability\"",
                "remove it",
            ],
        ),
        (
            with("search_to = \"0.5 m/s\"\n"),
            vec!["scenario.search_to", "search range is empty"],
        ),
        (
            with("search_to = \"400 m/s\"\n"),
            vec!["scenario.search_to"],
        ),
        (
            with("search_to = \"300 m/s\"\nscan_step = \"500 m/s\"\n"),
            vec!["scenario.scan_step"],
        ),
        (
            WICKENS_LINEAR
                .replace(
                    "kind = \"linear_stability\"",
                    "kind = \"stability_at_speed\"",
                )
                .replace("search_from = \"1 m/s\"\n", ""),
            vec!["scenario.search_to", "belongs to linear_stability"],
        ),
    ] {
        dir.write("bad.toml", &text);
        dir.assert_usage_error(&["run", "bad.toml", "--out", "res"], "res", &needles);
        let _ = std::fs::remove_file(dir.join("bad.toml"));
    }
    dir.write("good.toml", WICKENS_LINEAR);
    for (args, needle) in [
        (
            vec!["run", "good.toml", "--out", "res", "--backend", "gpu"],
            "drop --backend gpu",
        ),
        (
            vec!["run", "good.toml", "--out", "res", "--steps", "100"],
            "drop --steps",
        ),
        (vec!["check", "good.toml"], "runs on the CPU only"),
    ] {
        dir.assert_usage_error(&args, "res", &["good.toml", needle]);
    }
}

/// The arrays of a `stability_at_speed` result hold its CSV's values, shaped as the
/// grid (3 conicities x 2 stiffnesses), with text columns as text.
#[test]
fn stability_at_speed_arrays_match_the_csv() {
    let dir = Dir::new();
    dir.write("sweep.toml", crate::cli::TINY_SWEEP);
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "res"],
    );
    let rows = csv_by_name(&dir.join("res/variants.csv"));
    assert_eq!(rows.len(), 6);
    let axes = dir.json("res/npy/axes.json");
    assert_eq!(axes["metrics"].as_array().unwrap().len(), 19);
    assert_eq!(
        axes["axes"][0]["values"],
        serde_json::json!([0.05, 0.175, 0.3])
    );
    assert_npy_matches_csv(&dir.join("res"), &rows, &[3, 2]);
    // Row-major: element [i, j] is the row with conicity i and stiffness j.
    let bytes = std::fs::read(dir.join("res/npy/equivalent_conicity.npy")).unwrap();
    let v: Vec<f64> = npyz::NpyFile::new(&bytes[..]).unwrap().into_vec().unwrap();
    assert_eq!(v, [0.05, 0.05, 0.175, 0.175, 0.3, 0.3]);
}

/// `simulate --from RESULT --variant I` (or `--at`) re-runs one variant of a finished
/// sweep with exactly its parameters, speed, run length and disturbance; a variant that
/// is not in the sweep, or parameters given beside --from, are refused.
#[test]
fn simulate_from_a_result_reruns_the_variant_with_its_parameters() {
    let dir = Dir::new();
    let sweep_text = r#"name = "again"
preset = "cho-kwak-2012"

[set]
"vehicle" = "bogie"
"primary.ky" = "3 MN/m"

[scenario]
kind = "stability_at_speed"
speed = "120 km/h"
disturbance = "4 mm"
duration = "20 s"

[[axis]]
key = "wheel.conicity"
from = 0.05
to = 0.3
steps = 3

[[axis]]
key = "primary.kx"
values = ["1 MN/m", "10 MN/m"]
"#;
    dir.write("sweep.toml", sweep_text);
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "res"],
    );
    let sweep = Sweep::load(&dir.join("sweep.toml")).unwrap();
    let manifest = dir.json("res/manifest.json");
    for (args, index) in [
        (vec!["simulate", "--from", "res", "--variant", "4"], 4u64),
        (
            vec![
                "simulate",
                "--from",
                "res",
                "--at",
                "primary.kx=10MN/m, wheel.conicity=0.175",
            ],
            3,
        ),
    ] {
        let out = ok_in(&dir, &args);
        assert!(out.contains(&format!("again.variant-{index}")), "{out}");
        let run = dir.json(&format!("results/again.variant-{index}/run.json"));
        assert_eq!(run["from"]["variant"], index);
        let p = sweep.variant(index);
        for &k in railsweep::params::ALL {
            assert_eq!(
                run["parameters"][k.key()],
                railsweep::params::format_value(k, p.get(k)),
                "variant {index}: {}",
                k.key()
            );
        }
        assert_eq!(run["speed_m_s"], p.get(P::Speed));
        assert_eq!(run["duration_s"], manifest["scenario"]["duration_s"]);
        assert_eq!(run["disturbance_m"], 0.004);
        assert!(dir
            .join(&format!("results/again.variant-{index}/history.csv"))
            .is_file());
    }
    for (args, needle) in [
        (
            vec!["simulate", "--from", "res", "--variant", "6"],
            "the sweep has 6 variants",
        ),
        (
            vec!["simulate", "--from", "res", "--at", "wheel.conicity=0.3"],
            "`primary.kx` is missing",
        ),
        (
            vec![
                "simulate",
                "--from",
                "res",
                "--at",
                "wheel.conicity=0.2,primary.kx=1e6",
            ],
            "takes the values",
        ),
        (
            vec![
                "simulate",
                "--from",
                "res",
                "--at",
                "speed=1,primary.kx=1e6",
            ],
            "not an axis",
        ),
        (
            vec![
                "simulate",
                "--from",
                "res",
                "--variant",
                "1",
                "--set",
                "wheel.conicity=0.1",
            ],
            "drop --preset and --set",
        ),
        (vec!["simulate", "--from", "res"], "--variant I"),
        (
            vec![
                "simulate",
                "--from",
                "res",
                "--variant",
                "1",
                "--record-every",
                "0 s",
            ],
            "--record-every 0 s: must be positive",
        ),
        (
            vec![
                "simulate",
                "--from",
                "res",
                "--variant",
                "1",
                "--duration",
                "9000 s",
                "--record-every",
                "step",
            ],
            "record less often",
        ),
        (
            vec!["simulate", "--from", "nowhere", "--variant", "1"],
            "no readable manifest.json",
        ),
    ] {
        dir.assert_usage_error(&args, "results/x", &[needle]);
    }
    // The sweep file edited after the run: its variants are no longer the result's.
    dir.write("sweep.toml", &sweep_text.replace("3 MN/m", "4 MN/m"));
    dir.assert_usage_error(
        &["simulate", "--from", "res", "--variant", "1"],
        "results/x",
        &["has changed since the run"],
    );
}

/// The Wickens wheelset of [`WICKENS_LINEAR`] (linear creep, no flange: a linear model)
/// as a `critical_speed` sweep.
/// The Wickens wheelset of [`WICKENS_LINEAR`] as a `critical_speed` ramp without axes.
pub(crate) fn wickens_ramp_base() -> String {
    let text = WICKENS_LINEAR
        .replace("name = \"wickens-linear\"", "name = \"wickens-ramp\"")
        .replace(
            "kind = \"linear_stability\"",
            "kind = \"critical_speed\"\nmethod = \"ramp\"",
        )
        .replace("speed = \"100 km/h\"\n", "")
        .replace("search_from = \"1 m/s\"\n", "")
        .replace("search_to = \"300 m/s\"\n", "");
    text.split("[[axis]]").next().unwrap().to_string()
}

pub(crate) fn wickens_critical() -> String {
    WICKENS_LINEAR
        .replace("name = \"wickens-linear\"", "name = \"wickens-critical\"")
        .replace("kind = \"linear_stability\"", "kind = \"critical_speed\"")
        .replace("speed = \"100 km/h\"\n", "")
        .replace("search_from = \"1 m/s\"", "search_from = \"5 m/s\"")
}

/// On a linear model the nonlinear critical speed V_B of the bisection over fixed-speed
/// runs is the linear critical speed V_A of the closed form, within 2 %, for each of
/// the 24 variants whose V_A is in the range; V_A from the eigenvalues within 0.5 %; the
/// loss of stability soft (supercritical), the bracket as narrow as the tolerance; the
/// variants without V_A in range stable to the limit. Both back ends give the same bytes.
#[test]
fn critical_speed_bisection_finds_the_linear_critical_speed_on_a_linear_model() {
    let dir = Dir::new();
    dir.write("sweep.toml", &wickens_critical());
    let out = ok_in(
        &dir,
        &[
            "run",
            "sweep.toml",
            "--backend",
            "cpu",
            "--out",
            "cpu",
            "-q",
        ],
    );
    assert!(
        out.contains("24 variants, critical_speed by bisection"),
        "{out}"
    );
    let sweep = Sweep::load(&dir.join("sweep.toml")).unwrap();
    let tol = sweep.scenario.speed_tolerance;
    assert!((tol - 0.5 / 3.6).abs() < 1e-12, "default tolerance {tol}");
    let rows = csv_by_name(&dir.join("cpu/variants.csv"));
    assert_eq!(rows.len(), 24);
    let num = |r: &HashMap<String, String>, k: &str| -> Option<f64> {
        let c = &r[k];
        (!c.is_empty()).then(|| c.parse().unwrap_or_else(|_| panic!("{k} = {c}")))
    };
    let mut found = 0;
    let mut worst: f64 = 0.0;
    for (i, r) in rows.iter().enumerate() {
        let p = sweep.variant(i as u64);
        match closed_form_critical_speed(&p).filter(|&v| v < 300.0 && v > 5.0) {
            Some(va) => {
                assert_eq!(r["status"], "found", "row {i}: {r:?}");
                let vb = num(r, "critical_speed").unwrap();
                let (lo, hi) = (
                    num(r, "speed_stable").unwrap(),
                    num(r, "speed_hunting").unwrap(),
                );
                assert!(
                    lo < hi && hi - lo <= tol + 1e-12,
                    "row {i}: bracket {lo}..{hi}"
                );
                assert!((vb - 0.5 * (lo + hi)).abs() < 1e-9, "row {i}");
                println!(
                    "variant {i} (lambda {:.3}, kx {:.0e}): V_A closed form {va:.3} m/s, V_B {vb:.3} m/s ({:+.2} %)",
                    p.get(P::Conicity),
                    p.get(P::PrimaryKx),
                    100.0 * (vb - va) / va
                );
                worst = worst.max(rel(vb, va));
                assert!(rel(vb, va) < 0.02, "row {i}: V_B {vb} vs V_A {va}");
                let va_lin = num(r, "linear_critical_speed").unwrap();
                assert!(rel(va_lin, va) < 0.005, "row {i}: {va_lin} vs {va}");
                assert_eq!(r["linear_search"], "found", "row {i}");
                assert!((num(r, "hysteresis").unwrap() - (va_lin - vb)).abs() < 1e-9);
                assert_eq!(r["loss"], "supercritical", "row {i}");
                assert!(
                    num(r, "hunting_frequency").is_some_and(|f| f > 0.0),
                    "row {i}"
                );
                found += 1;
            }
            None => {
                assert_eq!(r["status"], "stable_to_limit", "row {i}: {r:?}");
                // The closed form's V_A is above the range too: the V_A search says so,
                // and the V_A map draws the cell past its colour bar.
                assert_eq!(r["linear_search"], "stable_to_limit", "row {i}: {r:?}");
                for k in [
                    "critical_speed",
                    "linear_critical_speed",
                    "speed_stable",
                    "speed_hunting",
                    "hysteresis",
                    "loss",
                ] {
                    assert_eq!(r[k], "", "row {i}: {k}");
                }
            }
        }
        let rounds = railsweep::scenario::critical_speed::rounds(5.0, 300.0, tol) as f64;
        let runs = num(r, "runs").unwrap();
        assert!(runs == 2.0 || runs == 2.0 + rounds, "row {i}: {runs} runs");
    }
    println!(
        "{found} of 24 variants with V_A in range; worst |V_B - V_A| / V_A = {:.3} %",
        100.0 * worst
    );
    assert!(
        found >= 12,
        "only {found} of 24 variants have a V_A in range"
    );
    crate::shards::assert_gpu_gives_the_cpu_result(
        "critical_speed_bisection_gpu_gives_the_cpu_bytes",
        &dir,
        "sweep.toml",
        "cpu",
        "gpu",
        &[],
    );
}

/// `critical_speed` refuses a fixed speed, a speed axis, a tolerance as wide as the
/// range; `speed_tolerance` belongs to no other kind.
#[test]
fn critical_speed_settings_are_checked() {
    let dir = Dir::new();
    let base = wickens_critical();
    for (name, text, needles) in [
        (
            "speed",
            base.replace("[scenario]\n", "[scenario]\nspeed = \"100 km/h\"\n"),
            vec!["scenario.speed", "searches the speed"],
        ),
        (
            "axis",
            format!("{base}\n[[axis]]\nkey = \"speed\"\nvalues = [10, 20]\n"),
            vec!["`speed` cannot be an axis"],
        ),
        (
            "tolerance",
            base.replace(
                "[scenario]\n",
                "[scenario]\nspeed_tolerance = \"296 m/s\"\n",
            ),
            vec!["scenario.speed_tolerance", "as wide as the search range"],
        ),
        (
            "other-kind",
            WICKENS_LINEAR.replace("[scenario]\n", "[scenario]\nspeed_tolerance = \"1 km/h\"\n"),
            vec!["scenario.speed_tolerance", "critical_speed"],
        ),
    ] {
        let file = format!("{name}.toml");
        dir.write(&file, &text);
        dir.assert_usage_error(&["run", &file, "--out", "res"], "res", &needles);
    }
}

/// A hard (subcritical) loss of stability, checked independently of the bisection: on
/// the cho-kwak bogie with saturated creep and flange contact at conicity 0.3 and
/// k_x = 20 MN/m, `critical_speed` reports V_B more than 2 % below V_A. Halfway between
/// them the linear model is stable (`linear_stability`: negative growth rate), a run from
/// a 0.5 mm disturbance decays, and a run from the 6 mm disturbance keeps hunting
/// (`stability_at_speed`): two motions at one speed, which is what subcritical means.
#[test]
fn critical_speed_flags_a_subcritical_loss_where_hunting_persists_below_v_a() {
    let dir = Dir::new();
    let body = |kind: &str, extra: &str| {
        format!(
            r#"name = "subcritical-{kind}"
preset = "cho-kwak-2012"

[set]
"vehicle" = "bogie"
"contact.model" = "saturated"
"flange.enabled" = true
"wheel.conicity" = 0.3
"primary.kx" = "20 MN/m"

[scenario]
kind = "{kind}"
{extra}
"#
        )
    };
    dir.write(
        "critical.toml",
        &body(
            "critical_speed",
            "disturbance = \"6 mm\"\nsearch_from = \"18 km/h\"\nsearch_to = \"360 km/h\"\n",
        ),
    );
    ok_in(&dir, &["run", "critical.toml", "--out", "c", "-q"]);
    let r = &csv_by_name(&dir.join("c/variants.csv"))[0];
    assert_eq!(r["status"], "found", "{r:?}");
    assert_eq!(r["loss"], "subcritical", "{r:?}");
    let vb: f64 = r["critical_speed"].parse().unwrap();
    let va: f64 = r["linear_critical_speed"].parse().unwrap();
    assert!(va - vb > 0.02 * va, "V_B {vb} V_A {va}");
    let mid = format!("speed = \"{} m/s\"", 0.5 * (va + vb));
    dir.write("linear.toml", &body("linear_stability", &mid));
    ok_in(&dir, &["run", "linear.toml", "--out", "l", "-q"]);
    let l = &csv_by_name(&dir.join("l/variants.csv"))[0];
    assert_eq!(l["status"], "stable", "{l:?}");
    assert!(l["growth_rate"].parse::<f64>().unwrap() < 0.0);
    for (disturbance, expect) in [("0.5 mm", "decaying"), ("6 mm", "limit_cycle")] {
        let extra = format!("{mid}\ndisturbance = \"{disturbance}\"\nduration = \"120 s\"");
        dir.write("at.toml", &body("stability_at_speed", &extra));
        let out = format!("at-{}", disturbance.replace(' ', ""));
        ok_in(&dir, &["run", "at.toml", "--out", &out, "-q"]);
        let a = &csv_by_name(&dir.join(&format!("{out}/variants.csv")))[0];
        println!(
            "{disturbance} at {:.2} m/s: {} (amplitude {} m)",
            0.5 * (va + vb),
            a["status"],
            a["amplitude"]
        );
        assert_eq!(a["status"], expect, "from {disturbance}: {a:?}");
    }
}

/// `self_centering` against independent answers. A solid wheelset (linear creep, no
/// flange: a linear model) re-centres, and its centring time and residual offset are
/// those of the free response of the linear model (its Jacobian from
/// `stability::linearise`, propagated exactly in f64 by the matrix exponential, started
/// from the same displacement) after 1 s: the time within 2 steps and 0.5 %, the offset
/// within 1 % and 10 nm. The defaults (20 km/h, 5 mm, band 0.5 mm, 30 s) are checked. An IRW wheelset without gravitational stiffness or lateral spring has no force
/// that pulls it back: it stays off-centre (Wu et al. Fig. 6). Both back ends agree.
#[test]
fn self_centering_matches_the_free_response_of_the_linear_model() {
    let dir = Dir::new();
    let sweep = r#"name = "centring"
preset = "cho-kwak-2012"

[set]
"vehicle" = "wheelset"
"primary.ky" = "1 MN/m"

[scenario]
kind = "self_centering"
duration = "1 s"

[[axis]]
key = "wheel.conicity"
values = [0.1, 0.2, 0.4]

[[axis]]
key = "primary.kx"
values = ["1 MN/m", "5 MN/m"]
"#;
    dir.write("sweep.toml", sweep);
    let out = ok_in(
        &dir,
        &[
            "run",
            "sweep.toml",
            "--backend",
            "cpu",
            "--out",
            "cpu",
            "-q",
        ],
    );
    assert!(out.contains("6 variants: 6 centred"), "{out}");
    let sw = Sweep::load(&dir.join("sweep.toml")).unwrap();
    assert!(
        (sw.scenario.speed - 20.0 / 3.6).abs() < 1e-12,
        "default 20 km/h"
    );
    let (y0, band) = (sw.scenario.disturbance, sw.scenario.threshold);
    assert_eq!((y0, band), (0.005, 0.0005), "defaults 5 mm, 0.5 mm");
    let no_duration = sweep.replace("duration = \"1 s\"\n", "");
    let default = Sweep::parse(&no_duration, &dir.join("sweep.toml")).unwrap();
    assert_eq!(default.scenario.duration, Some(30.0), "default 30 s");
    let rows = csv_by_name(&dir.join("cpu/variants.csv"));
    for (i, r) in rows.iter().enumerate() {
        let p = sw.variant(i as u64);
        let dt = p.get(P::TimeStep);
        let steps = (1.0 / dt).round() as usize;
        let lin = stability::linearise(&p, sw.scenario.speed).unwrap();
        let y_at = lin
            .states
            .iter()
            .position(|&s| s == railsweep::physics::vehicle::ws::Y)
            .expect("y is a state");
        let phi = (&lin.jacobian * dt).exp();
        let mut x = nalgebra::DVector::<f64>::zeros(lin.states.len());
        x[y_at] = y0;
        let (mut above, mut t_last) = (false, -1.0);
        for n in 0..steps {
            x = &phi * &x;
            let now = x[y_at].abs() > band;
            if now != above {
                t_last = (n + 1) as f64 * dt;
                above = now;
            }
        }
        assert!(
            !above,
            "row {i}: the linear model does not re-centre in 1 s"
        );
        let t: f64 = r["centring_time"].parse().unwrap();
        let res: f64 = r["residual_offset"].parse().unwrap();
        println!(
            "variant {i} (lambda {}, kx {:.0e}): centring time {t:.4} s, linear model {t_last:.4} s; residual {res:.3e} m vs {:.3e} m",
            p.get(P::Conicity),
            p.get(P::PrimaryKx),
            x[y_at].abs()
        );
        assert_eq!(r["status"], "centred", "row {i}");
        assert!(
            (t - t_last).abs() <= 2.0 * dt + 0.005 * t_last,
            "row {i}: {t} vs {t_last}"
        );
        assert!(
            (res - x[y_at].abs()).abs() <= 1e-8 + 0.01 * x[y_at].abs(),
            "row {i}: {res} vs {}",
            x[y_at]
        );
    }
    crate::shards::assert_gpu_gives_the_cpu_result(
        "self_centering_gpu_gives_the_cpu_bytes",
        &dir,
        "sweep.toml",
        "cpu",
        "gpu",
        &[],
    );

    let irw = sweep
        .replace("name = \"centring\"", "name = \"centring-irw\"")
        .replace("duration = \"1 s\"\n", "")
        .replace(
            "\"primary.ky\" = \"1 MN/m\"",
            "\"primary.ky\" = 0\n\"wheelset.kind\" = \"irw\"\n\"contact.gravitational_stiffness\" = false",
        );
    dir.write("irw.toml", &irw);
    ok_in(&dir, &["run", "irw.toml", "--out", "irw", "-q"]);
    for (i, r) in csv_by_name(&dir.join("irw/variants.csv"))
        .iter()
        .enumerate()
    {
        let res: f64 = r["residual_offset"].parse().unwrap();
        println!("irw variant {i}: {} residual {res:.4e} m", r["status"]);
        assert_eq!(r["status"], "not_centred", "irw row {i}: {r:?}");
        assert_eq!(r["centring_time"], "", "irw row {i}");
        assert!(res > 0.5 * y0, "irw row {i}: residual {res}");
    }
}

/// `self_centering` runs on tangent track: a curve or irregularity asked for in the
/// file is refused (a preset's is switched off); a disturbance inside the centre band
/// is refused; `growth_tolerance` and the search settings belong to other kinds.
#[test]
fn self_centering_settings_are_checked() {
    let dir = Dir::new();
    let base = "name = \"c\"\npreset = \"wu-dcw-2014\"\n\n[scenario]\nkind = \"self_centering\"\n";
    dir.write("ok.toml", base);
    let s = Sweep::load(&dir.join("ok.toml")).unwrap();
    assert_eq!(
        s.base.get(P::TrackRadius),
        0.0,
        "the preset's 30 m curve is switched off"
    );
    for (name, text, needles) in [
        (
            "radius",
            base.replace(
                "[scenario]",
                "[set]\n\"track.radius\" = \"300 m\"\n\n[scenario]",
            ),
            vec!["set.\"track.radius\"", "tangent"],
        ),
        (
            "radius-axis",
            format!("{base}\n[[axis]]\nkey = \"track.radius\"\nvalues = [0, 300]\n"),
            vec!["track.radius", "tangent"],
        ),
        (
            "band",
            format!("{base}disturbance = \"0.4 mm\"\n"),
            vec!["scenario.disturbance", "inside the centre band"],
        ),
        (
            "growth",
            format!("{base}growth_tolerance = 0.1\n"),
            vec![
                "scenario.growth_tolerance",
                "not a setting of scenario kind \"self_centering\"",
            ],
        ),
        (
            "search",
            format!("{base}search_to = \"100 km/h\"\n"),
            vec!["scenario.search_to"],
        ),
    ] {
        let file = format!("{name}.toml");
        dir.write(&file, &text);
        dir.assert_usage_error(&["run", &file, "--out", "res"], "res", &needles);
    }
}

/// `run --steps N` sets the length of every bisection round of `critical_speed`
/// (regression: the rounds read only the file's `duration`/`steps`, so `--steps` was
/// silently ignored), and the manifest says so.
#[test]
fn critical_speed_rounds_honour_run_steps() {
    let dir = Dir::new();
    let text = wickens_critical()
        .replace("steps = 6", "steps = 2")
        .replace(
            "values = [\"1 MN/m\", \"2 MN/m\", \"3 MN/m\", \"5 MN/m\"]",
            "values = [\"2 MN/m\"]",
        );
    dir.write("sweep.toml", &text);
    ok_in(
        &dir,
        &[
            "run",
            "sweep.toml",
            "--backend",
            "cpu",
            "--out",
            "derived",
            "-q",
        ],
    );
    ok_in(
        &dir,
        &[
            "run",
            "sweep.toml",
            "--backend",
            "cpu",
            "--out",
            "fixed",
            "--steps",
            "60000",
            "-q",
        ],
    );
    let m = dir.json("fixed/manifest.json");
    assert_eq!(m["scenario"]["max_steps_per_run"], 60000);
    assert_eq!(m["scenario"]["run_length"], "run --steps, every run");
    let (derived, fixed) = (
        csv_by_name(&dir.join("derived/variants.csv")),
        csv_by_name(&dir.join("fixed/variants.csv")),
    );
    for (i, (d, f)) in derived.iter().zip(&fixed).enumerate() {
        assert_eq!(f["status"], "found", "variant {i}: {f:?}");
        let runs: u64 = f["runs"].parse().unwrap();
        assert_eq!(
            f["variant_steps"],
            (runs * 60000).to_string(),
            "variant {i}"
        );
        assert_ne!(
            f["variant_steps"], d["variant_steps"],
            "variant {i}: --steps had no effect"
        );
        // Both lengths judge the same bracket to the speed tolerance (0.5 km/h).
        let (vd, vf): (f64, f64) = (
            d["critical_speed"].parse().unwrap(),
            f["critical_speed"].parse().unwrap(),
        );
        assert!(
            (vd - vf).abs() <= 0.5 / 3.6 + 1e-9,
            "variant {i}: {vd} vs {vf}"
        );
    }
}

/// `curving` needs a curve and a run that takes the vehicle out of it: a tangent track,
/// a `duration` or `--steps` that ends before the last wheelset has left the exit
/// transition, and the other kinds' settings are refused with the fix (exit 2, nothing
/// written); the derived length is the passage time of the slowest variant.
#[test]
fn curving_settings_are_checked() {
    let dir = Dir::new();
    let base = "name = \"c\"\npreset = \"wu-dcw-2014\"\n\n[scenario]\nkind = \"curving\"\nspeed = \"20 km/h\"\n";
    dir.write("ok.toml", base);
    ok_in(&dir, &["run", "ok.toml", "--out", "ok", "-q"]);
    // The preset's curve: lead-in 150 m, transitions 20 m, arc 50 m; the last wheelset
    // 0.9 m behind the centre, 10 m of run-out: (240 + 0.9 + 10) m at 20 km/h.
    let m = dir.json("ok/manifest.json");
    let want = (150.0 + 20.0 + 50.0 + 20.0 + 0.9 + 10.0) / (20.0 / 3.6);
    let have = m["scenario"]["duration_s"].as_f64().unwrap();
    assert!(
        (have - want).abs() < 2e-4,
        "derived length {have} s, want {want} s"
    );
    for (name, text, args, needles) in [
        (
            "tangent",
            base.replace("[scenario]", "[set]\n\"track.radius\" = 0\n\n[scenario]"),
            vec![],
            vec!["set.\"track.radius\"", "tangent", "fix"],
        ),
        (
            "short",
            format!("{base}duration = \"10 s\"\n"),
            vec![],
            vec![
                "scenario.duration = 10 s",
                "before the vehicle has left the curve",
                "45.2 s",
            ],
        ),
        (
            "short-cli",
            base.to_string(),
            vec!["--steps", "1000"],
            vec!["--steps 1000", "before the vehicle has left the curve"],
        ),
        (
            "threshold",
            format!("{base}threshold = \"1 mm\"\n"),
            vec![],
            vec![
                "scenario.threshold",
                "not a setting of scenario kind \"curving\"",
            ],
        ),
        (
            "no-speed",
            base.replace("speed = \"20 km/h\"\n", ""),
            vec![],
            vec!["scenario.speed", "needs a speed"],
        ),
    ] {
        let file = format!("{name}.toml");
        dir.write(&file, &text);
        let mut a = vec!["run", file.as_str(), "--out", "res"];
        a.extend(args);
        dir.assert_usage_error(&a, "res", &needles);
    }
}

/// Both back ends give the same bytes for `curving` (every accumulator it reads goes
/// through the generated kernel), and a variant through a sharp curve at speed exceeds
/// a limit and says which.
#[test]
fn curving_gpu_gives_the_cpu_bytes_and_names_the_exceeded_limit() {
    let dir = Dir::new();
    dir.write(
        "sweep.toml",
        r#"name = "curving-backends"
preset = "wu-dcw-2014"

[scenario]
kind = "curving"

[set]
"contact.model" = "saturated"
"flange.enabled" = true
"track.lead_in" = "2 m"
"track.entry_transition" = "5 m"
"track.curve_length" = "10 m"
"track.exit_transition" = "5 m"

[[axis]]
key = "wheelset.kind"
values = ["solid", "dcw"]

[[axis]]
key = "speed"
values = ["20 km/h", "45 km/h"]
"#,
    );
    ok_in(
        &dir,
        &[
            "run",
            "sweep.toml",
            "--backend",
            "cpu",
            "--out",
            "cpu",
            "-q",
        ],
    );
    let rows = csv_by_name(&dir.join("cpu/variants.csv"));
    for r in &rows {
        println!(
            "{} at {} m/s: {} {} Y/Q {} K_s {}",
            r["wheelset.kind"],
            r["speed"],
            r["status"],
            r["reason"],
            r["max_y_q"],
            r["flange_climb_ks"]
        );
    }
    assert!(rows.iter().any(|r| r["status"] == "within_limits"));
    let over: Vec<_> = rows
        .iter()
        .filter(|r| r["status"] == "limit_exceeded")
        .collect();
    assert!(
        !over.is_empty(),
        "45 km/h through 30 m with no cant exceeds a limit"
    );
    for r in over {
        assert!(["nadal", "prudhomme", "flange_climb"].contains(&r["reason"].as_str()));
        let speed: f64 = r["speed"].parse().unwrap();
        assert!(speed > 10.0, "only the faster runs: {r:?}");
    }
    crate::shards::assert_gpu_gives_the_cpu_result(
        "curving_gpu_gives_the_cpu_bytes",
        &dir,
        "sweep.toml",
        "cpu",
        "gpu",
        &[],
    );
}
