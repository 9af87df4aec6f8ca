//! Every metric column of `stability_at_speed` against an independent computation: the
//! same variant integrated in `f64` by `simulate --from RESULT --variant I --record-every
//! step`, and the metric recomputed from that history in this file, then compared with
//! the CSV (and the `.npy` arrays with the CSV). The engine runs in `f32`, so the
//! comparison has tolerances, stated per column; the columns differ from one another by
//! far more than them (a column that reads another column's accumulator fails).

use crate::cli::{ok_in, Dir};
use crate::scenarios::{assert_npy_matches_csv, csv_by_name};
use railsweep::params::P;
use railsweep::results::Over;
use railsweep::sweep::Sweep;
use std::collections::HashMap;
use std::path::Path;

/// A bogie entering a 400 m curve with cant and a 1.2 m centre of gravity (so wheel
/// loads shift: Y/Q and the unloading are not the static ones), flange contact and
/// saturated creep, for the three wheelset kinds (max_dw is 0 only for the solid axle)
/// at two conicities; 100 km/h, below every variant's critical speed.
const CURVE_SWEEP: &str = r#"name = "columns"
preset = "cho-kwak-2012"

[set]
"vehicle" = "bogie"
"contact.model" = "saturated"
"flange.enabled" = true
"track.radius" = "400 m"
"track.cant" = "0.06 m"
"track.lead_in" = "5 m"
"track.entry_transition" = "20 m"
"track.curve_length" = "200 m"
"vehicle.cg_height" = "1.2 m"

[scenario]
kind = "stability_at_speed"
speed = "100 km/h"
threshold = "1 mm"

[[axis]]
key = "wheelset.kind"
values = ["solid", "irw", "dcw"]

[[axis]]
key = "wheel.conicity"
values = [0.2, 0.4]
"#;

/// A `simulate` history: column name (unit stripped) -> values, one per row.
pub(crate) struct History {
    pub(crate) columns: HashMap<String, Vec<f64>>,
    pub(crate) rows: usize,
}

impl History {
    fn read(path: &Path) -> History {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let names: Vec<String> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|h| h.split(" [").next().unwrap().to_string())
            .collect();
        let mut cols = vec![Vec::new(); names.len()];
        for l in lines {
            for (k, c) in l.split(',').enumerate() {
                cols[k].push(c.parse::<f64>().unwrap());
            }
        }
        let rows = cols[0].len();
        History {
            columns: names.into_iter().zip(cols).collect(),
            rows,
        }
    }

    /// Variant `i` of the result `res` in `dir`, re-run in f64 by `simulate --from
    /// --record-every step` with the further arguments `extra` (the history file is
    /// read, then removed).
    pub(crate) fn of_variant(dir: &Dir, res: &str, i: usize, extra: &[&str]) -> History {
        let out = format!("h{i}");
        let index = i.to_string();
        let mut args = vec![
            "simulate",
            "--from",
            res,
            "--variant",
            &index,
            "--record-every",
            "step",
            "--out",
            &out,
        ];
        args.extend_from_slice(extra);
        ok_in(dir, &args);
        let h = History::read(&dir.join(&format!("{out}/history.csv")));
        std::fs::remove_dir_all(dir.join(&out)).unwrap();
        h
    }

    pub(crate) fn col(&self, name: &str) -> &[f64] {
        self.columns
            .get(name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    fn n_ws(&self) -> usize {
        (1..=4)
            .take_while(|i| self.columns.contains_key(&format!("ws{i}.y")))
            .count()
    }
}

/// The steps of a run of `steps` steps that `stability_at_speed`'s column `name` is
/// measured over, by the stretch its table declares ([`Column::over`], which its maps
/// state): the metrics window is the last quarter, the verdict windows are eight of
/// `steps / 8` steps ending at `steps` (docs/scenarios.md). Declaring another stretch
/// for a column fails its check against the history.
///
/// [`Column::over`]: railsweep::results::Column::over
fn steps_of(name: &str, steps: usize) -> std::ops::Range<usize> {
    let c = railsweep::scenario::stability_at_speed::COLUMNS
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    let len = steps / 8;
    match c.over {
        Over::WholeRun => 0..steps,
        Over::MetricsWindow => steps - steps / 4..steps,
        Over::LastVerdictWindow => steps - len..steps,
        Over::LastTwoVerdictWindows => steps - 2 * len..steps,
        Over::KeptVerdictWindows => steps - 5 * len..steps,
        o => panic!("{name}: no history check over {o:?}"),
    }
}

/// The metrics of one variant from its history, rows `0 .. steps` (each step's start,
/// where the engine's accumulators look), each over the steps its column declares
/// ([`steps_of`]); `quiet` is the time from which the track is tangent and smooth
/// ([`railsweep::verdict::quiet_from`]), before which a pair of verdict windows is not
/// judged (the last two always are).
fn metrics_from_history(
    h: &History,
    steps: usize,
    dt: f64,
    threshold: f64,
    wheel_load: f64,
    quiet: f64,
) -> HashMap<&'static str, Option<f64>> {
    assert_eq!(h.rows, steps + 1, "one row per step plus the final state");
    let n_ws = h.n_ws();
    let t = h.col("t");
    let ys: Vec<&[f64]> = (1..=n_ws).map(|i| h.col(&format!("ws{i}.y"))).collect();
    let over = |name: &str| steps_of(name, steps);
    let peak_y = ys
        .iter()
        .flat_map(|y| y[over("peak_y")].iter().map(|v| v.abs()))
        .fold(0.0, f64::max);
    let rms = over("rms_y");
    let rms_y = ys
        .iter()
        .map(|y| (y[rms.clone()].iter().map(|v| v * v).sum::<f64>() / rms.len() as f64).sqrt())
        .fold(0.0, f64::max);
    let (mut max_q, mut max_qp, mut max_unload, mut power) = (0.0f64, 0.0f64, 0.0f64, 0.0);
    let mut max_dw = 0.0f64;
    let (q_over, qp_over, unload_over) = (over("max_q"), over("max_qp"), over("max_unloading"));
    let power_over = over("frictional_power");
    for i in 1..=n_ws {
        for side in ["l", "r"] {
            let q = h.col(&format!("ws{i}.q_{side}"));
            let load = h.col(&format!("ws{i}.load_{side}"));
            let p = h.col(&format!("ws{i}.power_{side}"));
            for n in 0..steps {
                assert!(
                    load[n] > 0.1,
                    "a wheel nearly lifts: the load floor would matter"
                );
                if q_over.contains(&n) {
                    max_q = max_q.max(q[n].abs());
                }
                if qp_over.contains(&n) {
                    max_qp = max_qp.max(q[n].abs() / (load[n] * wheel_load));
                }
                if unload_over.contains(&n) {
                    max_unload = max_unload.max(1.0 - load[n]);
                }
                if power_over.contains(&n) {
                    power += p[n];
                }
            }
        }
        if let (Some(l), Some(r)) = (
            h.columns.get(&format!("ws{i}.spin_l")),
            h.columns.get(&format!("ws{i}.spin_r")),
        ) {
            for n in over("max_dw") {
                max_dw = max_dw.max((l[n] - r[n]).abs());
            }
        }
    }
    // The last crossing of the threshold by the largest |y| (from "below" at the
    // stretch's start).
    let mut above = false;
    let mut t_cross = -1.0;
    for n in over("t_cross") {
        let now = ys.iter().map(|y| y[n].abs()).fold(0.0, f64::max) > threshold;
        if now != above {
            t_cross = t[n];
        }
        above = now;
    }
    // The verdict windows: amplitude (half the peak-to-peak y, largest over the
    // wheelsets), the growth rate from the two halves of its stretch, the sign changes
    // of ws1's lateral velocity.
    let amp = |r: std::ops::Range<usize>| {
        ys.iter()
            .map(|y| {
                let w = &y[r.clone()];
                w.iter().copied().fold(f64::MIN, f64::max)
                    - w.iter().copied().fold(f64::MAX, f64::min)
            })
            .fold(0.0, f64::max)
            / 2.0
    };
    let g = over("growth_rate");
    let half = g.len() / 2;
    let (a6, a7) = (amp(g.start..g.start + half), amp(g.start + half..g.end));
    let growth_rate = (a7 / a6).ln() / (half as f64 * dt);
    let vy = h.col("ws1.vy");
    let turns: Vec<f64> = over("frequency")
        .filter(|&n| (vy[n] < 0.0) != (vy[n - 1] < 0.0))
        .map(|n| t[n])
        .collect();
    let frequency = (turns.len() >= 2)
        .then(|| (turns.len() - 1) as f64 / (2.0 * (turns[turns.len() - 1] - turns[0])));
    // The spread of the judged pairs' rates over the kept windows: five windows of
    // `steps / 8` steps ending at `steps`; pairs newest first while they start once the
    // track is quiet (the last two whatever).
    let kept = over("rate_spread");
    let len = kept.len() / 5;
    let window = |w: usize| amp(kept.start + w * len..kept.start + (w + 1) * len);
    let rates: Vec<f64> = (0..4)
        .rev()
        .take_while(|&k| k >= 2 || (kept.start + k * len) as f64 * dt >= quiet)
        .map(|k| (window(k + 1) / window(k)).ln() / (len as f64 * dt))
        .collect();
    let rate_spread = (rates.len() >= 2).then(|| {
        rates.iter().copied().fold(f64::MIN, f64::max)
            - rates.iter().copied().fold(f64::MAX, f64::min)
    });
    HashMap::from([
        ("peak_y", Some(peak_y)),
        ("rms_y", Some(rms_y)),
        ("max_q", Some(max_q)),
        ("max_qp", Some(max_qp)),
        ("max_unloading", Some(max_unload)),
        ("frictional_power", Some(power / power_over.len() as f64)),
        ("max_dw", Some(max_dw)),
        ("t_cross", Some(t_cross)),
        ("amplitude", Some(amp(over("amplitude")))),
        ("growth_rate", Some(growth_rate)),
        ("frequency", frequency),
        ("rate_spread", rate_spread),
    ])
}

/// Runs the sweep `text` on the CPU into `dir/res` and returns the sweep, its CSV rows
/// (after checking that the `.npy` arrays of grid `shape` equal them) and its manifest.
pub(crate) fn run_on_cpu(
    dir: &Dir,
    text: &str,
    shape: &[u64],
) -> (Sweep, Vec<HashMap<String, String>>, serde_json::Value) {
    dir.write("sweep.toml", text);
    ok_in(
        dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "res"],
    );
    let rows = csv_by_name(&dir.join("res/variants.csv"));
    assert_npy_matches_csv(&dir.join("res"), &rows, shape);
    let sweep = Sweep::load(&dir.join("sweep.toml")).unwrap();
    (sweep, rows, dir.json("res/manifest.json"))
}

/// Compares the CSV row `r` with the values `want` recomputed from a history, column by
/// column within (rel, abs) tolerances: a difference is pushed onto `failures`, the
/// worst relative difference of each column kept in `worst`; a cell empty in one of the
/// two and not the other fails at once.
pub(crate) fn compare_columns(
    r: &HashMap<String, String>,
    want: &HashMap<&'static str, Option<f64>>,
    tolerances: &[(&'static str, f64, f64)],
    var: &str,
    failures: &mut Vec<String>,
    worst: &mut HashMap<&'static str, f64>,
) {
    for &(col, rel, abs) in tolerances {
        let cell = &r[col];
        let got = (!cell.is_empty()).then(|| cell.parse::<f64>().unwrap());
        match (got, want[col]) {
            (Some(g), Some(w)) => {
                let err = (g - w).abs();
                if err > rel * w.abs() + abs {
                    failures.push(format!(
                        "{var}: {col} = {g} in the CSV, {w} from the f64 history (error {err:.3e}, allowed {rel} x |value| + {abs})"
                    ));
                }
                let e = worst.entry(col).or_insert(0.0);
                *e = e.max(err / w.abs().max(1e-300));
            }
            (g, w) => assert_eq!(g, w, "{var}: {col} is empty in one of the two"),
        }
    }
}

/// Every metric column of a `stability_at_speed` result against the `f64` history of
/// the same variant, recomputed here (tolerances: relative `rel` plus absolute `abs`,
/// chosen from the f32-vs-f64 differences of a run, see each entry). Regression test
/// for the finding that swapping the max_q and max_qp accumulators, or a column reading
/// another column's accumulator, passed the whole suite.
#[test]
fn stability_at_speed_columns_match_an_f64_history_of_each_variant() {
    let dir = Dir::new();
    let (sweep, rows, manifest) = run_on_cpu(&dir, CURVE_SWEEP, &[3, 2]);
    assert_eq!(rows.len(), 6);
    let steps = manifest["scenario"]["steps"].as_u64().unwrap() as usize;
    let threshold = manifest["scenario"]["threshold_m"].as_f64().unwrap();
    assert_eq!(threshold, 1e-3);
    // (column, rel, abs): lengths to 1e-3 + 0.1 um (f32 rounding of a 5 mm state over
    // ~24,000 steps), forces and powers to 1e-4 of their size, the crossing time and the
    // frequency to a few steps, the growth rate from two amplitudes to 1 %.
    let tolerances: [(&str, f64, f64); 12] = [
        ("peak_y", 1e-3, 1e-7),
        ("rms_y", 1e-3, 1e-7),
        ("amplitude", 1e-3, 1e-7),
        ("growth_rate", 1e-2, 1e-3),
        // A difference of two such rates.
        ("rate_spread", 1e-2, 2e-3),
        ("frequency", 1e-2, 0.0),
        ("max_q", 1e-4, 1e-3),
        ("max_qp", 1e-4, 1e-8),
        ("max_unloading", 1e-4, 1e-8),
        // The engine sums ~24,000 increments P dt into an f32 energy (ulp 1e-3 J at
        // 1e4 J against increments of ~0.6 J): measured 1.6e-4.
        ("frictional_power", 1e-3, 1e-3),
        ("max_dw", 1e-3, 1e-6),
        ("t_cross", 0.0, 3e-3),
    ];
    let mut worst: HashMap<&str, f64> = HashMap::new();
    let mut failures = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let p = sweep.variant(i as u64);
        let dt = p.get(P::TimeStep);
        let var = format!(
            "variant {i} ({} wheelsets, conicity {})",
            r["wheelset.kind"], r["wheel.conicity"]
        );
        let hist = History::of_variant(&dir, "res", i, &[]);
        let quiet = railsweep::verdict::quiet_from(&p);
        let want =
            metrics_from_history(&hist, steps, dt, threshold, p.get(P::AxleLoad) / 2.0, quiet);
        println!(
            "{var}: quiet from {quiet:.3} s, rate_spread {} (CSV), {:?} (history)",
            r["rate_spread"], want["rate_spread"]
        );
        compare_columns(r, &want, &tolerances, &var, &mut failures, &mut worst);
        // The columns that are not accumulators.
        assert_eq!(r["status"], "decaying", "{var}: below the critical speed");
        assert_eq!(r["unstable"], "false", "{var}");
        assert_eq!(r["reason"], "", "{var}");
        assert_eq!(r["diverged_at"], "", "{var}");
        assert_eq!(
            r["equivalent_conicity"], r["wheel.conicity"],
            "{var}: a cone"
        );
        if r["wheelset.kind"] == "solid" {
            assert_eq!(
                r["max_dw"], "0",
                "{var}: a solid axle has no spin difference"
            );
        }
    }
    let mut worst: Vec<_> = worst.into_iter().collect();
    worst.sort_by(|a, b| a.0.cmp(b.0));
    println!("worst relative differences, CSV (f32 engine) vs f64 history: {worst:?}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Each default map states the times its metric was measured over: the stretch the
    // history check above recomputed it over.
    let dt = sweep.variant(0).get(P::TimeStep);
    for column in ["peak_y", "growth_rate"] {
        let stated = stated_times(&dir.join("res/maps"), column);
        let r = steps_of(column, steps);
        let want = (r.start as f64 * dt, r.end as f64 * dt);
        assert!(
            (stated.0 - want.0).abs() <= 1e-3 * want.0
                && (stated.1 - want.1).abs() <= 1e-3 * want.1,
            "{column}'s map states t = {} to {} s; it was measured over {} to {} s",
            stated.0,
            stated.1,
            want.0,
            want.1
        );
    }
}

/// The times `t = A to B s` that the caption (`Description`) of the map of `column` in
/// `maps` states.
fn stated_times(maps: &Path, column: &str) -> (f64, f64) {
    let file = std::fs::read_dir(maps)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .contains(&format!("-{column}-"))
        })
        .unwrap_or_else(|| panic!("no map of {column} in {}", maps.display()));
    let text = railsweep::map::png_text(&file).unwrap();
    let caption = &text.iter().find(|(k, _)| k == "Description").unwrap().1;
    let at = caption
        .find(" t = ")
        .unwrap_or_else(|| panic!("{column}'s caption states no times: {caption}"));
    let words: Vec<&str> = caption[at + 5..].split(' ').take(4).collect();
    assert_eq!(
        (words[1], words[3].trim_end_matches(',')),
        ("to", "s"),
        "{caption}"
    );
    (words[0].parse().unwrap(), words[2].parse().unwrap())
}

/// Wu et al.'s DCW bogie on tangent track at 120 km/h, its clutch damping
/// 4.544 kN·m·s/rad (one of `dcw-conicity-vs-clutch`'s variants), at two conicities:
/// at 0.05 the motion decays slowly; at 0.208 it decays at 9.5 1/s, from 5 mm to
/// 3e-41 m in the 10.4 s run.
const SUBNORMAL_SWEEP: &str = r#"name = "subnormal"
preset = "wu-dcw-2014"

[set]
"wheelset.kind" = "dcw"
"clutch.stiffness" = "60 kN*m/rad"
"track.radius" = 0
"clutch.slip_torque" = 0
"clutch.stick_torque" = 0
"clutch.damping" = "4543.98764239077 N*m*s/rad"

[scenario]
kind = "stability_at_speed"
speed = "120 km/h"
duration = "10.4017 s"

[[axis]]
key = "wheel.conicity"
values = [0.05, 0.20806451612903226]
"#;

/// Regression (a growth rate read from amplitudes below `f32`'s normal range was
/// painted like any other: 1 of the quickstart's runs, 24 of `dcw-conicity-vs-clutch`'s;
/// measured, such rates drift from the `f64` ones by up to 0.11 1/s, frequencies by a
/// factor 2): a run whose oscillation decays below 2^-126 m has no growth rate and no
/// frequency, stays `decaying`, and its map says why it has no value. The `f64`
/// integration of the same variant decays below that too: the words "decayed below
/// f32's normal range" describe the model, not an `f32` artefact.
#[test]
fn regression_a_rate_below_f32_s_normal_range_is_left_empty_and_named() {
    let dir = Dir::new();
    let (_, rows, manifest) = run_on_cpu(&dir, SUBNORMAL_SWEEP, &[2]);
    let steps = manifest["scenario"]["steps"].as_u64().unwrap() as usize;
    let normal = f32::MIN_POSITIVE as f64;
    let amplitude = |i: usize| rows[i]["amplitude"].parse::<f64>().unwrap();
    // The slow one: read as before.
    assert!(amplitude(0) > 1e-15, "{:?}", rows[0]);
    assert!(rows[0]["growth_rate"].parse::<f64>().unwrap() < 0.0);
    assert!(rows[0]["frequency"].parse::<f64>().unwrap() > 0.0);
    // The fast one: below the normal range, but not flushed to 0 (the case this
    // test is about is reached).
    let a = amplitude(1);
    assert!(a > 0.0 && a < normal, "amplitude {a} m");
    assert_eq!(rows[1]["status"], "decaying");
    assert_eq!(rows[1]["unstable"], "false");
    assert_eq!(rows[1]["growth_rate"], "", "{:?}", rows[1]);
    assert_eq!(rows[1]["frequency"], "", "{:?}", rows[1]);
    let h = History::of_variant(&dir, "res", 1, &[]);
    let last = steps_of("amplitude", steps);
    let a64 = (1..=2)
        .map(|k| {
            let y = &h.col(&format!("ws{k}.y"))[last.clone()];
            let (hi, lo) = y
                .iter()
                .fold((f64::MIN, f64::MAX), |(hi, lo), &v| (hi.max(v), lo.min(v)));
            (hi - lo) / 2.0
        })
        .fold(0.0, f64::max);
    println!("amplitude in the last window: {a} m (engine, f32), {a64} m (f64 history)");
    assert!(a64 > 0.0 && a64 < normal, "f64 amplitude {a64} m");
    let png = std::fs::read_dir(dir.join("res/maps"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().contains("-growth_rate-"))
        .expect("a growth-rate map");
    let text = railsweep::map::png_text(&png).unwrap();
    let caption = &text.iter().find(|(k, _)| k == "Description").unwrap().1;
    assert!(
        caption.ends_with("Breaks in a line: no value (decayed below f32's normal range)."),
        "{caption}"
    );
}

/// `diverged_at` is the time at which the `f64` history of the same variant leaves
/// `solver.max_lateral` (within two steps), and a diverged variant's measured metrics
/// are empty: two hunting variants of the quickstart's bogie (conicity 0.4, soft
/// primary.kx) that grow to the bound.
#[test]
fn diverged_at_is_where_an_f64_history_of_the_variant_leaves_the_bound() {
    let dir = Dir::new();
    let quick = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/quickstart.toml"),
    )
    .unwrap();
    let head = &quick[..quick.find("[[axis]]").unwrap()];
    dir.write(
        "sweep.toml",
        &format!(
            "{}[[axis]]\nkey = \"wheel.conicity\"\nvalues = [0.4]\n\n[[axis]]\nkey = \"primary.kx\"\nvalues = [\"0.16 MN/m\", \"0.4 MN/m\"]\n",
            head.replace("name = \"quickstart\"", "name = \"diverging\"")
        ),
    );
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "res"],
    );
    let rows = csv_by_name(&dir.join("res/variants.csv"));
    let sweep = Sweep::load(&dir.join("sweep.toml")).unwrap();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r["status"], "diverged", "variant {i}: {r:?}");
        let out = format!("h{i}");
        ok_in(
            &dir,
            &[
                "simulate",
                "--from",
                "res",
                "--variant",
                &i.to_string(),
                "--out",
                &out,
            ],
        );
        let run = dir.json(&format!("{out}/run.json"));
        let text = run["diverged"]
            .as_str()
            .expect("the f64 history diverges too");
        let t: f64 = text
            .split("at t = ")
            .nth(1)
            .and_then(|x| x.trim_end_matches(" s").parse().ok())
            .unwrap_or_else(|| panic!("no time in {text:?}"));
        let dt = sweep.variant(i as u64).get(P::TimeStep);
        let got: f64 = r["diverged_at"].parse().unwrap();
        println!("variant {i}: diverged at {got} s (engine, f32), {t} s (f64 history)");
        assert!(
            (got - t).abs() <= 2.0 * dt + 1e-9,
            "variant {i}: {got} vs {t}"
        );
        for col in [
            "peak_y",
            "rms_y",
            "max_q",
            "max_qp",
            "frictional_power",
            "max_dw",
            "t_cross",
            "amplitude",
            "growth_rate",
            "frequency",
            "max_unloading",
        ] {
            assert_eq!(r[col], "", "variant {i}: {col} of a diverged run");
        }
    }
}

/// Every `self_centering` column against the `f64` history of the same variant (Wu et
/// al.'s bogie at 20 km/h from 5 mm; a solid axle and a DCW with a 60 kN·m·s/rad
/// clutch that re-centre, an IRW that does not; 8 s): `centred` from the last step's
/// largest |y| against the band, `centring_time` as the last time it changed sides,
/// `residual_offset` and `residual_yaw` from the final state, `max_dw` over the run.
#[test]
fn self_centering_columns_match_an_f64_history_of_each_variant() {
    let dir = Dir::new();
    let (_, rows, m) = run_on_cpu(
        &dir,
        r#"name = "centring-columns"
preset = "wu-dcw-2014"

[set]
"clutch.damping" = "60 kN*m*s/rad"

[scenario]
kind = "self_centering"
duration = "8 s"

[[axis]]
key = "wheelset.kind"
values = ["solid", "irw", "dcw"]
"#,
        &[3],
    );
    let steps = m["scenario"]["steps"].as_u64().unwrap() as usize;
    let band = m["scenario"]["centre_band_m"].as_f64().unwrap();
    let dt = m["scenario"]["time_step_s"].as_f64().unwrap();
    let mut statuses = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let kind = r["wheelset.kind"].clone();
        let h = History::of_variant(&dir, "res", i, &[]);
        assert_eq!(h.rows, steps + 1);
        let n_ws = h.n_ws();
        let t = h.col("t");
        let largest = |name: &str, n: usize| {
            (1..=n_ws)
                .map(|k| h.col(&format!("ws{k}.{name}"))[n].abs())
                .fold(0.0, f64::max)
        };
        // The accumulators see rows 0 .. steps - 1; the final state is row `steps`.
        let mut above = false;
        let mut last_change = -1.0;
        for (n, &tn) in t.iter().enumerate().take(steps) {
            let now = largest("y", n) > band;
            if now != above {
                last_change = tn;
            }
            above = now;
        }
        let mut max_dw = 0.0f64;
        for k in 1..=n_ws {
            if let (Some(l), Some(rr)) = (
                h.columns.get(&format!("ws{k}.spin_l")),
                h.columns.get(&format!("ws{k}.spin_r")),
            ) {
                for n in 0..steps {
                    max_dw = max_dw.max((l[n] - rr[n]).abs());
                }
            }
        }
        let close = |col: &str, want: f64, rel: f64, abs: f64| {
            let got: f64 = r[col]
                .parse()
                .unwrap_or_else(|_| panic!("{kind}: {col} = {:?}", r[col]));
            println!("{kind}: {col} = {got:e} (engine), {want:e} (f64 history)");
            assert!(
                (got - want).abs() <= rel * want.abs() + abs,
                "{kind}: {col} = {got} in the CSV, {want} from the f64 history"
            );
        };
        assert_eq!(r["centred"], (!above).to_string(), "{kind}");
        assert_eq!(
            r["status"],
            if above { "not_centred" } else { "centred" },
            "{kind}"
        );
        if above {
            assert_eq!(r["centring_time"], "", "{kind}");
        } else {
            // A crossing may move by a step or two between f32 and f64.
            close("centring_time", last_change.max(0.0), 0.0, 3.0 * dt);
        }
        // Lengths to 1e-3 and f32's resolution of a 5 mm start (1e-9 m, 1e-9 rad).
        close("residual_offset", largest("y", steps), 1e-3, 1e-9);
        close("residual_yaw", largest("yaw", steps), 1e-3, 1e-9);
        close("max_dw", max_dw, 1e-3, 1e-6);
        assert_eq!(r["diverged_at"], "", "{kind}");
        statuses.push(r["status"].clone());
    }
    assert_eq!(
        statuses,
        ["centred", "not_centred", "centred"],
        "Wu et al. Fig. 6"
    );
}

/// `critical_speed`'s `hunting_amplitude` and `hunting_frequency` against the `f64`
/// history of the variant at its `speed_hunting` (the Wickens wheelset, a linear model,
/// at two conicities; every run 26 s): the amplitude of the last of the eight verdict
/// windows and the frequency of the sign changes of the lateral velocity in it.
#[test]
fn critical_speed_hunting_columns_match_an_f64_history_at_speed_hunting() {
    let dir = Dir::new();
    let text = crate::scenarios::wickens_critical()
        .replace(
            "search_from = \"5 m/s\"",
            "search_from = \"5 m/s\"\nduration = \"26 s\"",
        )
        .replace("steps = 6", "steps = 2")
        .replace(
            "values = [\"1 MN/m\", \"2 MN/m\", \"3 MN/m\", \"5 MN/m\"]",
            "values = [\"2 MN/m\"]",
        );
    dir.write("sweep.toml", &text);
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "res"],
    );
    let rows = csv_by_name(&dir.join("res/variants.csv"));
    assert_eq!(rows.len(), 2);
    let m = dir.json("res/manifest.json");
    let steps = m["scenario"]["max_steps_per_run"].as_u64().unwrap() as usize;
    let dt = m["scenario"]["time_step_s"].as_f64().unwrap();
    assert_eq!(steps, 52_000);
    let sweep = Sweep::load(&dir.join("sweep.toml")).unwrap();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r["status"], "found", "variant {i}: {r:?}");
        let h = History::of_variant(
            &dir,
            "res",
            i,
            &["--speed", &r["speed_hunting"], "--duration", "26 s"],
        );
        let p = sweep.variant(i as u64);
        let quiet = railsweep::verdict::quiet_from(&p);
        let want = metrics_from_history(&h, steps, dt, 1.0, p.get(P::AxleLoad) / 2.0, quiet);
        for (col, metric) in [
            ("hunting_amplitude", "amplitude"),
            ("hunting_frequency", "frequency"),
        ] {
            let got: f64 = r[col].parse().unwrap();
            let w = want[metric].unwrap();
            println!(
                "variant {i}: {col} = {got:e} (engine), {w:e} (f64 history at {} m/s)",
                r["speed_hunting"]
            );
            assert!(
                (got - w).abs() <= 1e-3 * w.abs() + 1e-7,
                "variant {i}: {col} = {got}, f64 history {w}"
            );
        }
    }
}

/// Wu et al.'s DCW bogie through a short 30 m curve with transitions at 20 km/h, flange
/// contact, saturated creep and its 1.2 m centre of gravity (the loads shift), for the
/// three wheelset kinds (the DCW's clutch slips in the curve), and the same through a
/// 150 m curve, where T-gamma is low enough for RCF damage (not wear) to dominate.
const CURVING_SWEEP: &str = r#"name = "curving-columns"
preset = "wu-dcw-2014"

[scenario]
kind = "curving"
speed = "20 km/h"

[set]
"contact.model" = "saturated"
"flange.enabled" = true
"track.lead_in" = "2 m"
"track.entry_transition" = "5 m"
"track.curve_length" = "15 m"
"track.exit_transition" = "5 m"
"solver.time_step" = "0.15 ms"

[[axis]]
key = "wheelset.kind"
values = ["solid", "irw", "dcw"]

[[axis]]
key = "track.radius"
values = ["30 m", "150 m"]
"#;

/// Every metric column of a `curving` result against the `f64` history of the same
/// variant, recomputed here from the definitions in docs/scenarios.md §curving: the
/// steady-curve means over the steps where each wheelset's own station is on the arc,
/// the maxima over the run, the wear, RCF and safety functions applied to them
/// (those functions have unit tests against hand values; this test checks what is fed
/// to them and that each column reads its own quantity).
#[test]
fn curving_columns_match_an_f64_history_of_each_variant() {
    use railsweep::physics::vehicle::Vehicle;
    use railsweep::safety::{self, FlangeWheel};
    let dir = Dir::new();
    let (sweep, rows, manifest) = run_on_cpu(&dir, CURVING_SWEEP, &[3, 2]);
    assert_eq!(rows.len(), 6);
    let steps = manifest["scenario"]["steps"].as_u64().unwrap() as usize;
    // (column, rel, abs). Means over ~15,000 arc steps of quasi-static quantities: the
    // f32 sums round at ~1e-7 per step; a wheelset entering or leaving the arc one step
    // apart in f32 and f64 moves a mean by ~1/15,000 of the entry transient: 1e-3.
    // Maxima: 1e-4 of their size, as stability_at_speed's. K_s from Y/Q and the attack
    // angle at the same step: 1e-3.
    let tolerances: [(&str, f64, f64); 23] = [
        ("arc_time", 0.0, 3e-4),
        ("frictional_power", 1e-3, 1e-3),
        ("tgamma", 1e-3, 1e-4),
        ("wear_rate", 1e-3, 1e-3),
        ("rcf_damage", 1e-3, 1e-9),
        ("attack_angle", 1e-3, 1e-7),
        ("lateral_force", 1e-3, 1e-2),
        ("wear_index", 1e-3, 1e-4),
        // A mean lateral position over the arc (f32 sums of ~1e-2 m): 1 um.
        ("contact_position", 1e-3, 1e-6),
        ("energy_per_metre", 1e-3, 1e-3),
        ("max_y", 1e-4, 1e-2),
        ("max_track_shift", 1e-4, 1e-2),
        ("prudhomme_limit", 0.0, 0.0),
        ("prudhomme_ratio", 1e-4, 1e-8),
        ("max_y_q", 1e-4, 1e-8),
        ("nadal_limit", 0.0, 0.0),
        ("nadal_ratio", 1e-4, 1e-8),
        ("flange_climb_ks", 1e-3, 1e-6),
        ("flange_climb_ks_rotating", 1e-3, 1e-6),
        ("max_unloading", 1e-4, 1e-8),
        ("max_attack_angle", 1e-4, 1e-8),
        ("max_dw", 1e-3, 1e-6),
        ("clutch_slip_time", 1e-3, 3e-4),
    ];
    let mut worst: HashMap<&str, f64> = HashMap::new();
    let mut failures = Vec::new();
    let mut rcf_seen = false;
    // Every wheel's and wheelset's values (wheels.csv, whose npy/wheels/ arrays equal it).
    let wheel_rows = crate::scenarios::csv_by_name(&dir.join("res/wheels.csv"));
    assert_wheel_npy_matches_csv(&dir.join("res"), &wheel_rows, &[3, 2]);
    let mut worst_w: HashMap<String, f64> = HashMap::new();
    for (i, r) in rows.iter().enumerate() {
        let rw = &wheel_rows[i];
        // (header name, value from the history) of every slot.
        let mut want_w: Vec<(String, Option<f64>)> = Vec::new();
        let p = sweep.variant(i as u64);
        let veh = Vehicle::<f64>::from_params(&p).unwrap();
        let n_ws = veh.config.n_ws();
        let (dt, v) = (p.get(P::TimeStep), p.get(P::Speed));
        let var = format!(
            "variant {i} ({} wheelsets, R = {} m)",
            r["wheelset.kind"], r["track.radius"]
        );
        let h = History::of_variant(&dir, "res", i, &[]);
        assert_eq!(h.rows, steps + 1);
        let t = h.col("t");
        let wheel_load = p.get(P::AxleLoad) / 2.0;
        let area0 = {
            let e = railsweep::physics::hertz::ellipse(
                wheel_load,
                p.get(P::WheelRadius),
                p.get(P::RailHeadRadius),
                p.get(P::YoungModulus),
            );
            std::f64::consts::PI * e.ax * e.ay * 1e6
        };
        let rcf = railsweep::wear::RcfThresholds {
            onset: p.get(P::RcfOnset),
            peak: p.get(P::RcfPeak),
            wear_out: p.get(P::RcfWearOut),
        };
        let (beta, mu) = (p.get(P::FlangeAngle), p.get(P::Friction));
        let (r_w, h_f) = (p.get(P::WheelRadius), p.get(P::FlangeHeight));
        let s_arc = p.get(P::TrackLeadIn) + p.get(P::TrackEntryTransition);
        let s_exit = s_arc + p.get(P::TrackCurveLength);
        let mut want: HashMap<&str, Option<f64>> = HashMap::new();
        let (mut power_w, mut wear_w, mut rcf_w) = (0.0f64, 0.0f64, 0.0f64);
        let (mut psi_w, mut h_w, mut index_w) = (0.0f64, 0.0f64, 0.0f64);
        let (mut max_y, mut max_sy, mut max_yq, mut max_unload) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let (mut max_psi, mut max_dw, mut slip_w, mut energy) = (0.0f64, 0.0f64, 0.0f64, 0.0);
        let (mut ks, mut ks_rot) = (f64::INFINITY, f64::INFINITY);
        let mut arc_time_ws1 = 0.0;
        let mut pos_w = f64::INFINITY;
        let distance = v * steps as f64 * dt;
        for k in 1..=4 {
            if k > n_ws {
                // Slots of wheelsets the vehicle does not have are empty.
                for (name, _, _) in &tolerances {
                    for slot in [
                        format!("{name}.ws{k}.left"),
                        format!("{name}.ws{k}.right"),
                        format!("{name}.ws{k}"),
                    ] {
                        if rw.contains_key(&slot) {
                            want_w.push((slot, None));
                        }
                    }
                }
                continue;
            }
            let slot = |name: &str, side: Option<&str>| match side {
                Some(side) => format!("{name}.ws{k}.{side}"),
                None => format!("{name}.ws{k}"),
            };
            let col = |n: &str| h.col(&format!("ws{k}.{n}"));
            let (ql, qr) = (col("q_l"), col("q_r"));
            let (pl, pr) = (col("power_l"), col("power_r"));
            let (ll, lr) = (col("load_l"), col("load_r"));
            let psi = col("yaw");
            let slip = col("clutch_slip");
            let (cl, cr) = (col("contact_pos_l"), col("contact_pos_r"));
            let on_arc: Vec<usize> = (0..steps)
                .filter(|&n| {
                    let s = v * t[n] + veh.x_ws[k - 1];
                    s >= s_arc && s < s_exit
                })
                .collect();
            let m = on_arc.len() as f64;
            if k == 1 {
                arc_time_ws1 = m * dt;
            }
            let mean = |x: &[f64]| on_arc.iter().map(|&n| x[n]).sum::<f64>() / m;
            want_w.push((slot("arc_time", None), Some(m * dt)));
            for (side, pw, ld, cp) in [("left", pl, ll, cl), ("right", pr, lr, cr)] {
                let (pm, lm, cm) = (mean(pw), mean(ld), mean(cp));
                let tg = pm / v;
                let area = area0 * lm.powf(2.0 / 3.0);
                let wear = railsweep::wear::usfd_wear_rate(tg, area);
                let damage = railsweep::wear::wlrm_rcf_damage(tg, &rcf);
                power_w = power_w.max(pm);
                wear_w = wear_w.max(wear);
                rcf_w = rcf_w.max(damage);
                pos_w = pos_w.min(cm);
                let e = (0..steps).map(|n| pw[n] * dt).sum::<f64>() / distance;
                for (name, x) in [
                    ("frictional_power", pm),
                    ("tgamma", tg),
                    ("wear_rate", wear),
                    ("rcf_damage", damage),
                    ("contact_position", cm),
                    ("energy_per_metre", e),
                ] {
                    want_w.push((slot(name, Some(side)), Some(x)));
                }
            }
            let psi_m = mean(psi);
            let hm = on_arc.iter().map(|&n| ql[n] + qr[n]).sum::<f64>() / m;
            if psi_m.abs() > psi_w.abs() {
                psi_w = psi_m;
            }
            if hm.abs() > h_w.abs() {
                h_w = hm;
            }
            index_w = index_w.max(hm.abs() * psi_m.abs());
            want_w.push((slot("attack_angle", None), Some(psi_m)));
            want_w.push((slot("lateral_force", None), Some(hm)));
            want_w.push((slot("wear_index", None), Some(hm.abs() * psi_m.abs())));
            let (mut yq_ws, mut psi_at) = (0.0f64, 0.0f64);
            let mut slip_steps = 0.0;
            let (mut y_ws, mut sy_ws, mut unload_ws, mut psi_ws, mut dw_ws) =
                (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
            for n in 0..steps {
                y_ws = y_ws.max(ql[n].abs()).max(qr[n].abs());
                sy_ws = sy_ws.max((ql[n] + qr[n]).abs());
                max_y = max_y.max(ql[n].abs()).max(qr[n].abs());
                max_sy = max_sy.max((ql[n] + qr[n]).abs());
                let yq =
                    (ql[n].abs() / (ll[n] * wheel_load)).max(qr[n].abs() / (lr[n] * wheel_load));
                if yq > yq_ws {
                    yq_ws = yq;
                    psi_at = psi[n].abs();
                }
                max_unload = max_unload.max(1.0 - ll[n].min(lr[n]));
                unload_ws = unload_ws.max(1.0 - ll[n].min(lr[n]));
                max_psi = max_psi.max(psi[n].abs());
                psi_ws = psi_ws.max(psi[n].abs());
                energy += (pl[n] + pr[n]) * dt;
                slip_steps += slip[n];
                if let (Some(a), Some(b)) = (
                    h.columns.get(&format!("ws{k}.spin_l")),
                    h.columns.get(&format!("ws{k}.spin_r")),
                ) {
                    max_dw = max_dw.max((a[n] - b[n]).abs());
                    dw_ws = dw_ws.max((a[n] - b[n]).abs());
                }
            }
            max_yq = max_yq.max(yq_ws);
            slip_w = slip_w.max(slip_steps * dt);
            let ks_ws = safety::flange_climb_ks(
                1.0 / yq_ws,
                psi_at,
                beta,
                mu,
                r_w,
                h_f,
                FlangeWheel::Traditional,
            );
            let ks_rot_ws = safety::flange_climb_ks(
                1.0 / yq_ws,
                psi_at,
                beta,
                mu,
                r_w,
                h_f,
                FlangeWheel::Rotating {
                    k_w: p.get(P::FlangeRotationRatio),
                },
            );
            ks = ks.min(ks_ws);
            ks_rot = ks_rot.min(ks_rot_ws);
            let dcw = r["wheelset.kind"] == "dcw";
            for (name, x) in [
                ("max_y", Some(y_ws)),
                ("max_track_shift", Some(sy_ws)),
                ("max_y_q", Some(yq_ws)),
                ("flange_climb_ks", Some(ks_ws)),
                ("flange_climb_ks_rotating", Some(ks_rot_ws)),
                ("max_unloading", Some(unload_ws)),
                ("max_attack_angle", Some(psi_ws)),
                ("max_dw", Some(dw_ws)),
                ("clutch_slip_time", dcw.then_some(slip_steps * dt)),
            ] {
                want_w.push((slot(name, None), x));
            }
        }
        want.insert("contact_position", Some(pos_w));
        compare_wheels(rw, &want_w, &tolerances, &var, &mut failures, &mut worst_w);
        let prud = 10e3 + p.get(P::AxleLoad) / 3.0;
        let nadal = (beta.tan() - mu) / (1.0 + mu * beta.tan());
        want.insert("arc_time", Some(arc_time_ws1));
        want.insert("frictional_power", Some(power_w));
        want.insert("tgamma", Some(power_w / v));
        want.insert("wear_rate", Some(wear_w));
        want.insert("rcf_damage", Some(rcf_w));
        want.insert("attack_angle", Some(psi_w));
        want.insert("lateral_force", Some(h_w));
        want.insert("wear_index", Some(index_w));
        want.insert("energy_per_metre", Some(energy / (v * steps as f64 * dt)));
        want.insert("max_y", Some(max_y));
        want.insert("max_track_shift", Some(max_sy));
        want.insert("prudhomme_limit", Some(prud));
        want.insert("prudhomme_ratio", Some(max_sy / prud));
        want.insert("max_y_q", Some(max_yq));
        want.insert("nadal_limit", Some(nadal));
        want.insert("nadal_ratio", Some(max_yq / nadal));
        want.insert("flange_climb_ks", Some(ks));
        want.insert("flange_climb_ks_rotating", Some(ks_rot));
        want.insert("max_unloading", Some(max_unload));
        want.insert("max_attack_angle", Some(max_psi));
        want.insert("max_dw", Some(max_dw));
        want.insert(
            "clutch_slip_time",
            (r["wheelset.kind"] == "dcw").then_some(slip_w),
        );
        compare_columns(r, &want, &tolerances, &var, &mut failures, &mut worst);
        assert_eq!(r["diverged_at"], "", "{var}");
        // Every limit met on this curve at 20 km/h (Wu et al.: the bogie passes R = 30 m).
        assert_eq!(r["status"], "within_limits", "{var}");
        rcf_seen |= r["rcf_damage"].parse::<f64>().unwrap() > 0.0;
        if r["wheelset.kind"] == "dcw" {
            let slip: f64 = r["clutch_slip_time"].parse().unwrap();
            assert!(
                slip > 0.1,
                "{var}: the clutch slips in a 30 m curve ({slip} s)"
            );
        }
    }
    let mut worst: Vec<_> = worst.into_iter().collect();
    worst.sort_by(|a, b| a.0.cmp(b.0));
    println!("worst relative differences, CSV (f32 engine) vs f64 history: {worst:?}");
    let mut worst_w: Vec<_> = worst_w.into_iter().collect();
    worst_w.sort_by(|a, b| a.0.cmp(&b.0));
    println!("worst relative differences, wheels.csv vs f64 history: {worst_w:?}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        rcf_seen,
        "some variant has RCF damage (T-gamma between the thresholds)"
    );
}

/// Compares a `wheels.csv` row `rw` with the values `want` (header name, value) from
/// the history, each within the tolerance of its quantity (the name before the slot)
/// in `tolerances`; every header cell must be among `want`. As [`compare_columns`].
fn compare_wheels(
    rw: &HashMap<String, String>,
    want: &[(String, Option<f64>)],
    tolerances: &[(&str, f64, f64)],
    var: &str,
    failures: &mut Vec<String>,
    worst: &mut HashMap<String, f64>,
) {
    let names: std::collections::HashSet<&str> = want.iter().map(|(n, _)| n.as_str()).collect();
    for k in rw.keys() {
        let axis = k == "index" || k.contains('.') && !k.contains(".ws");
        assert!(axis || names.contains(k.as_str()), "{var}: {k} not checked");
    }
    for (name, w) in want {
        let base = name.split(".ws").next().unwrap();
        let &(_, rel, abs) = tolerances
            .iter()
            .find(|t| t.0 == base)
            .unwrap_or_else(|| panic!("no tolerance for {base}"));
        let cell = rw
            .get(name)
            .unwrap_or_else(|| panic!("{var}: wheels.csv has no {name}"));
        let got = (!cell.is_empty()).then(|| cell.parse::<f64>().unwrap());
        match (got, *w) {
            (Some(g), Some(w)) => {
                let err = (g - w).abs();
                if err > rel * w.abs() + abs {
                    failures.push(format!(
                        "{var}: {name} = {g} in wheels.csv, {w} from the f64 history (error {err:.3e}, allowed {rel} x |value| + {abs})"
                    ));
                }
                let e = worst.entry(base.to_string()).or_insert(0.0);
                *e = e.max(err / w.abs().max(1e-300));
            }
            (g, w) => assert_eq!(g, w, "{var}: {name} is empty in one of the two"),
        }
    }
}

/// The `npy/wheels/` arrays of the result `res` (grid `shape`, then wheelset and side)
/// hold `wheels.csv`'s values (`rows`), NaN where a cell is empty.
fn assert_wheel_npy_matches_csv(res: &Path, rows: &[HashMap<String, String>], shape: &[u64]) {
    let axes: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(res.join("npy/axes.json")).unwrap()).unwrap();
    let w = &axes["wheels"];
    let metrics = w["metrics"].as_array().unwrap();
    assert!(!metrics.is_empty());
    for m in metrics {
        let m = m.as_str().unwrap();
        let bytes = std::fs::read(res.join(format!("npy/wheels/{m}.npy"))).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        let dims: Vec<&str> = w["dims"][m]
            .as_array()
            .unwrap()
            .iter()
            .map(|d| d.as_str().unwrap())
            .collect();
        let per_wheel = dims.last() == Some(&"side");
        let mut want_shape = shape.to_vec();
        want_shape.push(4);
        if per_wheel {
            want_shape.push(2);
        }
        assert_eq!(npy.shape(), &want_shape[..], "{m}");
        assert_eq!(dims.len(), want_shape.len(), "{m}: {dims:?}");
        let v: Vec<f64> = npy.into_vec().unwrap();
        let slots = if per_wheel { 8 } else { 4 };
        for (i, r) in rows.iter().enumerate() {
            for k in 0..slots {
                let name = if per_wheel {
                    format!("{m}.ws{}.{}", k / 2 + 1, ["left", "right"][k % 2])
                } else {
                    format!("{m}.ws{}", k + 1)
                };
                let want = match r[&name].as_str() {
                    "" => f64::NAN,
                    x => x.parse().unwrap(),
                };
                let got = v[i * slots + k];
                assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "{m}[{i}, {k}]: npy {got} vs wheels.csv {:?}",
                    r[&name]
                );
            }
        }
    }
}
