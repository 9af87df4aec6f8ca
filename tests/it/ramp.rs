//! `critical_speed` with `method = "ramp"` (seed 002's ramp method): the settings, the
//! columns against an f64 history of each variant's two runs, the GPU against the CPU.

use crate::cli::{ok_in, Dir};
use crate::scenarios::csv_by_name;
use std::collections::HashMap;

/// Cho & Kwak's bogie with saturated creep and flange contact (the nonlinear model the
/// ramp is for), a short fast ramp: 300 -> 120 km/h at 10 km/h per s after 2 s, and a
/// second run at 5 km/h per s (38 s, 76,000 steps). Conicity 0.2 / 0.4 x primary
/// longitudinal stiffness 1 / 20 MN/m: some variants stop hunting on the ramp, one is
/// not hunting at 300 km/h.
const RAMP_BOGIE: &str = r#"name = "ramp-bogie"
preset = "cho-kwak-2012"

[set]
"vehicle" = "bogie"
"contact.model" = "saturated"
"flange.enabled" = true

[scenario]
kind = "critical_speed"
method = "ramp"
from_speed = "300 km/h"
to_speed = "120 km/h"
ramp_rate = "10 km/h/s"
disturbance = "6 mm"

[[axis]]
key = "wheel.conicity"
values = [0.2, 0.4]

[[axis]]
key = "primary.kx"
values = ["1 MN/m", "20 MN/m"]
"#;

fn num(r: &HashMap<String, String>, k: &str) -> Option<f64> {
    let c = &r[k];
    (!c.is_empty()).then(|| c.parse().unwrap_or_else(|_| panic!("{k} = {c}")))
}

/// How a ramp run ended, recomputed from its history with the documented definition:
/// the last time t_c at which max |y| over the wheelsets crossed the threshold (the
/// first recorded row on the other side), and whether it was above at the end.
fn ramp_end_of_history(path: &std::path::Path, threshold: f64) -> (f64, bool) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let ys: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("ws") && h.ends_with(".y [m]"))
        .map(|(i, _)| i)
        .collect();
    assert!(ys.len() == 2, "two wheelsets: {header:?}");
    let (mut above, mut t_cross) = (false, -1.0);
    for l in lines {
        let c: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let worst = ys.iter().map(|&i| c[i].abs()).fold(0.0, f64::max);
        let now = worst > threshold;
        if now != above {
            t_cross = c[0];
        }
        above = now;
    }
    (t_cross, above)
}

/// Every ramp column of every variant against the f64 history of its two runs
/// (`simulate --from RESULT --variant I [--half-rate]`, which replays the ramp with
/// exactly the variant's parameters): V_B = V0 − a (t_c − t_hold) from the history's
/// last threshold crossing, the status from where that crossing lies, the rate
/// difference and its flag, the run count; V_A, the hysteresis and the loss from the
/// columns' definitions. The bisection's columns are empty. The GPU gives the CPU's bytes.
#[test]
fn critical_speed_ramp_columns_match_an_f64_history_of_each_variant() {
    let dir = Dir::new();
    dir.write("sweep.toml", RAMP_BOGIE);
    let out = ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "cpu"],
    );
    assert!(
        out.contains(
            "critical_speed by the ramp from 300.0 to 120.0 km/h at 10.00 and 5.00 km/h per s"
        ),
        "{out}"
    );
    let m = dir.json("cpu/manifest.json");
    let sc = &m["scenario"];
    let (v0, v_end, a, hold, thr) = (
        sc["from_speed_m_s"].as_f64().unwrap(),
        sc["to_speed_m_s"].as_f64().unwrap(),
        sc["ramp_rate_m_s2"].as_f64().unwrap(),
        sc["hold_s"].as_f64().unwrap(),
        sc["threshold_m"].as_f64().unwrap(),
    );
    assert!((v0 - 300.0 / 3.6).abs() < 1e-12 && (a - 10.0 / 3.6).abs() < 1e-12);
    assert!((hold - 2.0).abs() < 1e-15 && (thr - 0.002).abs() < 1e-15);
    assert_eq!(sc["disturbed"], "the leading wheelset only");
    let dt = sc["time_step_s"].as_f64().unwrap();
    let rows = csv_by_name(&dir.join("cpu/variants.csv"));
    assert_eq!(rows.len(), 4);
    let mut statuses = Vec::new();
    let mut worst: f64 = 0.0;
    for (i, r) in rows.iter().enumerate() {
        let mut end = Vec::new();
        for (half, rate) in [(false, a), (true, 0.5 * a)] {
            let hist = format!("h{i}{}", if half { "-half" } else { "" });
            let v = i.to_string();
            let mut args = vec![
                "simulate",
                "--from",
                "cpu",
                "--variant",
                &v,
                "--out",
                &hist,
                "--record-every",
                "step",
            ];
            if half {
                args.push("--half-rate");
            }
            ok_in(&dir, &args);
            let run = dir.json(&format!("{hist}/run.json"));
            assert!((run["ramp"]["rate_m_s2"].as_f64().unwrap() - rate).abs() < 1e-12);
            assert!((run["speed_m_s"].as_f64().unwrap() - v0).abs() < 1e-12);
            let want_t = hold + (v0 - v_end) / rate;
            assert!((run["duration_s"].as_f64().unwrap() - want_t).abs() < 1e-9);
            assert!(run["diverged"].is_null(), "variant {i}: {run}");
            let (t_c, above) = ramp_end_of_history(&dir.join(&format!("{hist}/history.csv")), thr);
            let (status, vb) = if above || t_c > want_t {
                ("unstable_at_lowest_speed", None)
            } else if t_c <= hold {
                ("stable_to_limit", None)
            } else {
                ("found", Some(v0 - rate * (t_c - hold)))
            };
            end.push((status, vb));
        }
        let (status, vb) = end[0];
        let (status2, vb2) = end[1];
        println!(
            "variant {i} (conicity {}, kx {}): {} V_B {:?} / {:?} km/h (CSV {} / {}), history {status} / {status2}",
            r["wheel.conicity"],
            r["primary.kx"],
            r["status"],
            vb.map(|v| v * 3.6),
            vb2.map(|v| v * 3.6),
            r["critical_speed"],
            r["critical_speed_half_rate"],
        );
        assert_eq!(r["status"], status, "variant {i}: {r:?}");
        let reason = if status == status2 {
            String::new()
        } else {
            format!("half_rate_{status2}")
        };
        assert_eq!(r["reason"], reason, "variant {i}");
        // The crossing in f32 and in f64 within one step, a·h, of each other (measured:
        // the same step; the difference is the f32 rounding of the crossing time).
        let close = |csv: Option<f64>, hist: Option<f64>, rate: f64, what: &str| match (csv, hist) {
            (Some(c), Some(h)) => {
                let d = (c - h).abs();
                assert!(d <= rate * dt, "variant {i}: {what} {c} vs history {h} m/s");
                d
            }
            (None, None) => 0.0,
            _ => panic!("variant {i}: {what} {csv:?} vs history {hist:?}"),
        };
        worst = worst.max(close(num(r, "critical_speed"), vb, a, "critical_speed"));
        worst = worst.max(close(
            num(r, "critical_speed_half_rate"),
            vb2,
            0.5 * a,
            "critical_speed_half_rate",
        ));
        let (c1, c2) = (num(r, "critical_speed"), num(r, "critical_speed_half_rate"));
        match (c1, c2) {
            (Some(x), Some(y)) => {
                let d = num(r, "rate_difference").unwrap();
                assert!((d - (x - y) / y).abs() < 1e-12, "variant {i}");
                let flag = if d.abs() > 0.02 { 1.0 } else { 0.0 };
                assert_eq!(num(r, "rate_sensitive"), Some(flag), "variant {i}");
            }
            (Some(_), None) | (None, Some(_)) => {
                assert_eq!(r["rate_difference"], "");
                assert_eq!(num(r, "rate_sensitive"), Some(1.0), "variant {i}");
            }
            (None, None) => {
                assert_eq!(r["rate_difference"], "");
                assert_eq!(r["rate_sensitive"], "");
            }
        }
        let va = num(r, "linear_critical_speed");
        match (c1, va) {
            (Some(vb), Some(va)) => {
                assert!((num(r, "hysteresis").unwrap() - (va - vb)).abs() < 1e-9);
                let margin = (0.02 * va).max(c2.map_or(0.0, |y| (vb - y).abs()));
                let loss = if va - vb > margin {
                    "subcritical"
                } else if vb - va > margin {
                    "above_linear"
                } else {
                    "supercritical"
                };
                assert_eq!(r["loss"], loss, "variant {i}");
            }
            _ => assert_eq!(r["hysteresis"], ""),
        }
        for k in [
            "speed_stable",
            "speed_hunting",
            "hunting_amplitude",
            "hunting_frequency",
        ] {
            assert_eq!(r[k], "", "variant {i}: {k} is the bisection's");
        }
        assert_eq!(num(r, "runs"), Some(2.0));
        // Both runs as long as the one at half the rate needs.
        let steps = sc["steps_per_run"].as_f64().unwrap();
        let need = hold + (v0 - v_end) / (0.5 * a);
        assert!(
            steps * dt >= need - 1e-9 && steps * dt < need + 2.0 * dt,
            "{steps} steps"
        );
        assert_eq!(num(r, "variant_steps"), Some(2.0 * steps), "variant {i}");
        statuses.push(r["status"].clone());
    }
    println!("worst |V_B(CSV) - V_B(history)| = {worst:.2e} m/s");
    assert!(
        statuses.iter().filter(|s| *s == "found").count() >= 2,
        "{statuses:?}"
    );
    assert!(
        statuses.iter().any(|s| s == "stable_to_limit"),
        "{statuses:?}"
    );
    crate::shards::assert_gpu_gives_the_cpu_result(
        "critical_speed_ramp_gpu_gives_the_cpu_bytes",
        &dir,
        "sweep.toml",
        "cpu",
        "gpu",
        &[],
    );
}

/// The ramp's settings: each bad one (and a ramp too slow for 2^24 steps) refused with the key, the reason and a fix (exit
/// 2, nothing written); the defaults are seed 002's.
#[test]
fn critical_speed_ramp_settings_are_checked() {
    let dir = Dir::new();
    let base = "name = \"r\"\npreset = \"cho-kwak-2012\"\n\n[set]\n\"vehicle\" = \"wheelset\"\n\n[scenario]\nkind = \"critical_speed\"\nmethod = \"ramp\"\n";
    dir.write(
        "ok.toml",
        &format!("{base}to_speed = \"200 km/h\"\nramp_rate = \"50 km/h/s\"\n"),
    );
    ok_in(
        &dir,
        &["run", "ok.toml", "--out", "ok", "-q", "--backend", "cpu"],
    );
    let m = dir.json("ok/manifest.json");
    let sc = &m["scenario"];
    assert!((sc["from_speed_m_s"].as_f64().unwrap() - 250.0 / 3.6).abs() < 1e-12);
    assert!((sc["disturbance_m"].as_f64().unwrap() - 0.0045).abs() < 1e-15);
    assert!((sc["threshold_m"].as_f64().unwrap() - 0.002).abs() < 1e-15);
    assert!((sc["hold_s"].as_f64().unwrap() - 2.0).abs() < 1e-15);
    assert!((sc["ramp_rate_m_s2"].as_f64().unwrap() - 50.0 / 3.6).abs() < 1e-12);
    for (name, text, args, needles) in [
        (
            "method",
            base.replace("\"ramp\"", "\"slow\""),
            vec![],
            vec![
                "scenario.method",
                "unknown critical-speed method \"slow\"",
                "bisection",
            ],
        ),
        (
            "search-to",
            format!("{base}search_to = \"300 km/h\"\n"),
            vec![],
            vec![
                "scenario.search_to",
                "not a setting of method = \"ramp\"",
                "from_speed",
            ],
        ),
        (
            "duration",
            format!("{base}duration = \"10 s\"\n"),
            vec![],
            vec!["scenario.duration", "not a setting of method = \"ramp\""],
        ),
        (
            "from-speed-bisection",
            base.replace("method = \"ramp\"\n", "") + "from_speed = \"300 km/h\"\n",
            vec![],
            vec![
                "scenario.from_speed",
                "a setting of method = \"ramp\" only",
                "set method = \"ramp\"",
            ],
        ),
        (
            "rising",
            format!("{base}to_speed = \"300 km/h\"\n"),
            vec![],
            vec![
                "scenario.to_speed",
                "does not fall",
                "give to_speed below from_speed",
            ],
        ),
        (
            "rate",
            format!("{base}ramp_rate = \"5 km/h\"\n"),
            vec![],
            vec!["scenario.ramp_rate"],
        ),
        (
            "curve",
            base.replace(
                "[scenario]",
                "\"track.radius\" = \"400 m\"\n\"track.curve_length\" = \"100 m\"\n\n[scenario]",
            ),
            vec![],
            vec![
                "set.\"track.radius\"",
                "runs on tangent, smooth track",
                "method = \"bisection\"",
            ],
        ),
        (
            "too-slow",
            format!("{base}ramp_rate = \"0.01 km/h/s\"\n"),
            vec![],
            vec!["steps per variant exceed", "raise `scenario.ramp_rate`"],
        ),
        (
            "steps",
            base.to_string(),
            vec!["--steps", "1000"],
            vec!["--steps 1000", "ramp", "drop --steps"],
        ),
    ] {
        let file = format!("{name}.toml");
        dir.write(&file, &text);
        let mut a = vec!["run", file.as_str(), "--out", name];
        a.extend(args);
        dir.assert_usage_error(&a, name, &needles);
    }
}

/// On a linear model (the Wickens wheelset: linear creep, no flange) the ramp has no
/// limit cycle to follow: the amplitude grows while V > V_A and decays below it, at the
/// rate σ(V) of the least-damped eigenvalue (an independent computation, the linear
/// model's eigenvalues). For a slow ramp the envelope follows σ adiabatically:
/// ln A(t) − ln A(t_hold) = (1/a) ∫_{V(t)}^{V0} σ(u) du. Both runs leave the hold with
/// the same amplitude and end at the threshold, so with I(V) = ∫_V^{V0} σ(u) du,
/// I(V_B(a)) = 2 I(V_B(a/2)): from V_B at the rate and the eigenvalues, V_B at half the
/// rate is predicted, and compared with the engine's. Each variant starts 3 m/s above
/// its closed-form V_A (a linear model started far above V_A grows without bound).
/// Tolerance: the last threshold crossing lies up to half a period after the envelope's
/// (the peaks are discrete), i.e. |σ(V_B)| T/2 in ln A.
#[test]
fn on_a_linear_model_the_ramp_follows_the_growth_rate_of_the_eigenvalues() {
    use railsweep::params::P;
    let base = crate::scenarios::wickens_ramp_base();
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    for (lam, kx) in [(0.2, 1.0e6), (0.3, 1.0e6), (0.4, 1.0e6), (0.4, 2.0e6)] {
        let dir = Dir::new();
        let with_set = base.replace(
            "[scenario]",
            &format!("\"wheel.conicity\" = {lam}\n\"primary.kx\" = {kx}\n\n[scenario]"),
        );
        let p = railsweep::sweep::Sweep::parse(&with_set, std::path::Path::new("base.toml"))
            .unwrap()
            .base;
        assert_eq!((p.get(P::Conicity), p.get(P::PrimaryKx)), (lam, kx));
        let va = crate::physics::closed_form_critical_speed(&p).expect("a critical speed");
        let (v0, v_end) = (va + 2.0, va - 25.0);
        let text = with_set.replace(
            "[scenario]",
            &format!("[scenario]\nfrom_speed = {v0}\nto_speed = {v_end}\nhold = \"1 s\"\nramp_rate = \"5 km/h/s\"\ndisturbance = \"0.2 mm\"\nthreshold = \"0.05 mm\""),
        );
        dir.write("sweep.toml", &text);
        ok_in(
            &dir,
            &["run", "sweep.toml", "--backend", "cpu", "--out", "r", "-q"],
        );
        let rows = csv_by_name(&dir.join("r/variants.csv"));
        let r = &rows[0];
        assert_eq!(r["status"], "found", "conicity {lam}, kx {kx}: {r:?}");
        let (vb1, vb2) = (
            num(r, "critical_speed").unwrap(),
            num(r, "critical_speed_half_rate").unwrap(),
        );
        // σ(u) and I(V) = ∫_V^{V0} σ(u) du by Simpson's rule on 64 intervals.
        let sigma = |u: f64| railsweep::stability::at_speed(&p, u).unwrap().growth_rate;
        let integral = |v: f64| {
            let n = 64;
            let h = (v0 - v) / n as f64;
            let s: f64 = (0..=n)
                .map(|k| {
                    let w = if k == 0 || k == n {
                        1.0
                    } else if k % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * sigma(v + k as f64 * h)
                })
                .sum();
            s * h / 3.0
        };
        let target = 0.5 * integral(vb1);
        // Below V_A, σ < 0 and I rises with V (it peaks at V_A): V_B(a/2) is the root of
        // I(V) = target in [v_end, V_A], by bisection.
        let (mut lo, mut hi) = (v_end, va);
        assert!(integral(lo) < target && integral(hi) > target);
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if integral(mid) > target {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let predicted = 0.5 * (lo + hi);
        let freq = railsweep::stability::at_speed(&p, vb2)
            .unwrap()
            .least_damped
            .map(|m| m.frequency_hz)
            .unwrap();
        // Half a period of lag in the crossing, in speed at each rate: up to a T/2.
        let a = 5.0 / 3.6;
        let allowed = 0.5 / freq * a;
        println!(
            "conicity {lam}, kx {kx:.0e}: V_A {va:.3} m/s, V_B {vb1:.3} / {vb2:.3} m/s at a / a/2, predicted from the eigenvalues {predicted:.3} m/s (error {:+.3} m/s, allowed {allowed:.3})",
            vb2 - predicted
        );
        worst = worst.max((vb2 - predicted).abs() / allowed);
        assert!(
            (vb2 - predicted).abs() <= allowed,
            "conicity {lam}, kx {kx}: V_B(a/2) {vb2} m/s, predicted {predicted} m/s"
        );
        assert!(vb1 < vb2 && vb2 < va, "the faster ramp stops hunting later");
        checked += 1;
    }
    println!(
        "{checked} variants; worst error {:.2} of the allowed half period",
        worst
    );
}
