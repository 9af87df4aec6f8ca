//! Sampled sweeps (`[sampling]`): the points against the published Sobol sequence and
//! its stratification, the result files (CSV, 1-d arrays, the axis values per point),
//! shards and merge, reproducibility of `random`, and the refusals.

use crate::cli::{ok_in, Dir};
use crate::scenarios::{assert_npy_matches_csv, csv_by_name};
use crate::shards::assert_same_result;
use railsweep::params::P;
use railsweep::sweep::Sweep;

/// 16 Sobol points (seed 0: the plain sequence) over a lin conicity axis, a log
/// primary.kx axis and a listed wheelset kind, `linear_stability` of the bogie.
const SOBOL: &str = r#"name = "sobol"
preset = "cho-kwak-2012"

[set]
"vehicle" = "bogie"

[scenario]
kind = "linear_stability"
speed = "120 km/h"
search_from = "5 m/s"
search_to = "150 m/s"

[sampling]
kind = "sobol"
n = 16

[[axis]]
key = "wheel.conicity"
from = 0.1
to = 0.3

[[axis]]
key = "primary.kx"
from = "1 MN/m"
to = "100 MN/m"
scale = "log"

[[axis]]
key = "wheelset.kind"
values = ["solid", "irw"]
"#;

fn num(r: &std::collections::HashMap<String, String>, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = {:?}", r[k]))
}

/// Variant i is the i-th Sobol point: the first eight of the first three dimensions as
/// published (SciPy's `qmc.Sobol(3, scramble=False)`, Joe & Kuo 2008) mapped onto the
/// axes by hand (lin, log, the ⌊2u⌋-th listed kind); the 16 conicities fall one in each
/// sixteenth of the range; the arrays are 1-d with each point's axis values; no map.
#[test]
fn sobol_sweep_places_variant_i_at_the_ith_point_of_the_sequence() {
    let dir = Dir::new();
    dir.write("sweep.toml", SOBOL);
    let out = ok_in(&dir, &["run", "sweep.toml", "--out", "res"]);
    assert!(out.contains("16 variants"), "{out}");
    assert!(out.contains("maps/ (2 maps), index.html"), "{out}");
    let rows = csv_by_name(&dir.join("res/variants.csv"));
    assert_eq!(rows.len(), 16);
    let d0 = [0.0, 0.5, 0.75, 0.25, 0.375, 0.875, 0.625, 0.125];
    let d1 = [0.0, 0.5, 0.25, 0.75, 0.375, 0.875, 0.125, 0.625];
    let d2 = [0.0, 0.5, 0.25, 0.75, 0.625, 0.125, 0.875, 0.375];
    for i in 0..8 {
        let r = &rows[i];
        assert_eq!(num(r, "index"), i as f64);
        let lam = 0.1 + 0.2 * d0[i];
        assert!(
            (num(r, "wheel.conicity") - lam).abs() < 1e-15,
            "row {i}: {r:?}"
        );
        let kx = 1e6 * 100f64.powf(d1[i]);
        assert!(
            (num(r, "primary.kx") / kx - 1.0).abs() < 1e-14,
            "row {i}: {r:?}"
        );
        let kind = if d2[i] < 0.5 { "solid" } else { "irw" };
        assert_eq!(r["wheelset.kind"], kind, "row {i}");
    }
    let mut bins = [0; 16];
    for r in &rows {
        let u = (num(r, "wheel.conicity") - 0.1) / 0.2;
        bins[((u * 16.0 + 1e-9) as usize).min(15)] += 1;
    }
    assert_eq!(bins, [1; 16], "one conicity in each sixteenth of the range");
    // The variants carry the points' parameters (`run` and `simulate --from` use them).
    let sweep = Sweep::load(&dir.join("sweep.toml")).unwrap();
    for (i, r) in rows.iter().enumerate() {
        let p = sweep.variant(i as u64);
        assert_eq!(p.get(P::Conicity), num(r, "wheel.conicity"), "row {i}");
        assert_eq!(r["equivalent_conicity"], r["wheel.conicity"], "row {i}");
    }
    ok_in(
        &dir,
        &[
            "simulate",
            "--from",
            "res",
            "--variant",
            "5",
            "--duration",
            "0.1 s",
            "--out",
            "sim",
        ],
    );
    let run = dir.json("sim/run.json");
    assert_eq!(
        run["parameters"]["wheel.conicity"],
        railsweep::params::format_value(P::Conicity, num(&rows[5], "wheel.conicity"))
    );
    // Files: 1-d arrays, each point's axis values, the sampling in the manifest.
    // Scattered points coloured by the metric, over the first two axes.
    let maps = crate::cli::assert_maps(&dir.join("res"));
    assert!(
        maps[0].ends_with("01-critical_speed-wheel.conicity-primary.kx.png"),
        "{maps:?}"
    );
    assert_npy_matches_csv(&dir.join("res"), &rows, &[16]);
    let axes = dir.json("res/npy/axes.json");
    assert_eq!(axes["dims"], serde_json::json!(["sample"]));
    assert_eq!(axes["sampling"]["kind"], "sobol");
    for (a, col) in [
        ("axis_wheel_conicity.npy", "wheel.conicity"),
        ("axis_primary_kx.npy", "primary.kx"),
    ] {
        let bytes = std::fs::read(dir.join(&format!("res/npy/{a}"))).unwrap();
        let v: Vec<f64> = npyz::NpyFile::new(&bytes[..]).unwrap().into_vec().unwrap();
        for (k, r) in rows.iter().enumerate() {
            assert_eq!(v[k].to_bits(), num(r, col).to_bits(), "{a}[{k}]");
        }
    }
    let bytes = std::fs::read(dir.join("res/npy/axis_wheelset_kind.npy")).unwrap();
    let v: Vec<String> = npyz::NpyFile::new(&bytes[..]).unwrap().into_vec().unwrap();
    assert!(v.iter().zip(&rows).all(|(a, r)| *a == r["wheelset.kind"]));
    let m = dir.json("res/manifest.json");
    assert_eq!(
        m["sampling"],
        serde_json::json!({"kind": "sobol", "n": 16, "seed": 0})
    );
    assert_eq!(m["axes"][1]["scale"], "log");
    assert!(m["files"].get("maps").is_some());
    // A rerun over the result is allowed: the axis arrays are railsweep's own.
    ok_in(&dir, &["run", "sweep.toml", "--out", "res", "--force"]);
}

/// Three shards of a random sweep merge into the single run's bytes; the same seed
/// gives the same points, another seed others.
#[test]
fn sampled_shards_merge_to_the_single_run_and_random_points_follow_the_seed() {
    let dir = Dir::new();
    let random = SOBOL
        .replace(
            "kind = \"sobol\"\nn = 16",
            "kind = \"random\"\nn = 10\nseed = 7",
        )
        .replace("name = \"sobol\"", "name = \"random\"");
    dir.write("sweep.toml", &random);
    ok_in(&dir, &["run", "sweep.toml", "--out", "single"]);
    for k in [2, 0, 1] {
        ok_in(
            &dir,
            &[
                "run",
                "sweep.toml",
                "--shard",
                &format!("{k}/3"),
                "--out",
                &format!("s{k}"),
            ],
        );
    }
    ok_in(&dir, &["merge", "s0", "s1", "s2", "--out", "merged"]);
    assert_same_result(&dir, "single", "merged");
    ok_in(&dir, &["run", "sweep.toml", "--out", "again"]);
    assert_eq!(
        dir.read("single/variants.csv"),
        dir.read("again/variants.csv")
    );
    dir.write("other.toml", &random.replace("seed = 7", "seed = 8"));
    ok_in(&dir, &["run", "other.toml", "--out", "other"]);
    let (a, b) = (
        csv_by_name(&dir.join("single/variants.csv")),
        csv_by_name(&dir.join("other/variants.csv")),
    );
    assert!(a
        .iter()
        .zip(&b)
        .all(|(x, y)| x["wheel.conicity"] != y["wheel.conicity"]));
    for r in a.iter().chain(&b) {
        let lam = num(r, "wheel.conicity");
        assert!((0.1..0.3).contains(&lam), "{lam}");
        let kx = num(r, "primary.kx");
        assert!((1e6..1e8).contains(&kx), "{kx}");
    }
}

/// Bad `[sampling]` tables and axes exit 2 naming the file, line and key, with nothing
/// written; `simulate --at` on a sampled result is refused.
#[test]
fn sampling_settings_are_checked() {
    let dir = Dir::new();
    for (from, to, needles) in [
        (
            "to = 0.3\n",
            "to = 0.3\nsteps = 4\n",
            vec!["bad.toml:21:9", "axis[0].steps", "an axis has no steps"],
        ),
        ("n = 16\n", "", vec!["sampling.n", "has no `n`"]),
        ("n = 16\n", "n = 0\n", vec!["sampling.n", "from 1 to"]),
        (
            "kind = \"sobol\"\n",
            "kind = \"halton\"\n",
            vec![
                "sampling.kind",
                "unknown sampling kind \"halton\"",
                "sobol, random",
            ],
        ),
        (
            "n = 16\n",
            "n = 16\nseed = -1\n",
            vec!["sampling.seed", "not a whole number"],
        ),
        (
            "n = 16\n",
            "n = 16\nsize = 3\n",
            vec!["unknown key `size` in [sampling]"],
        ),
        (
            "from = 0.1\nto = 0.3\n",
            "from = 0.3\nto = 0.3\n",
            vec!["axis[0].to", "no range to draw from"],
        ),
    ] {
        assert!(SOBOL.contains(from), "{from}");
        dir.write("bad.toml", &SOBOL.replacen(from, to, 1));
        dir.assert_usage_error(&["run", "bad.toml", "--out", "x"], "x", &needles);
        std::fs::remove_file(dir.join("bad.toml")).unwrap();
    }
    let no_axes = &SOBOL[..SOBOL.find("[[axis]]").unwrap()];
    dir.write("bad.toml", no_axes);
    dir.assert_usage_error(
        &["run", "bad.toml", "--out", "x"],
        "x",
        &["sampling", "has no [[axis]]"],
    );
    std::fs::remove_file(dir.join("bad.toml")).unwrap();
    dir.write("sweep.toml", SOBOL);
    ok_in(&dir, &["run", "sweep.toml", "--out", "res"]);
    dir.assert_usage_error(
        &[
            "simulate",
            "--from",
            "res",
            "--at",
            "wheel.conicity=0.1,primary.kx=1e6,wheelset.kind=solid",
        ],
        "results/sobol.variant-0",
        &["a sampled sweep", "--variant I"],
    );
}
