//! The `railsweep` binary from the outside: every test runs the release binary in a
//! fresh temporary folder and looks at its exit status, its output and the files it
//! wrote (or, for bad input, did not write).

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh, empty working folder under the system temporary folder, removed on drop.
pub(crate) struct Dir {
    pub(crate) path: PathBuf,
}

impl Dir {
    pub(crate) fn new() -> Dir {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::SeqCst);
        let path =
            std::env::temp_dir().join(format!("railsweep-cli-test-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).expect("creating the test folder");
        Dir { path }
    }

    /// Runs the binary with this folder as the working directory.
    pub(crate) fn railsweep(&self, args: &[&str]) -> Output {
        Command::new(env!("CARGO_BIN_EXE_railsweep"))
            .args(args)
            .current_dir(&self.path)
            .env_remove("RUST_BACKTRACE")
            .output()
            .expect("starting railsweep")
    }

    pub(crate) fn join(&self, rel: &str) -> PathBuf {
        self.path.join(rel)
    }

    pub(crate) fn write(&self, rel: &str, text: &str) {
        std::fs::write(self.join(rel), text).expect("writing a test file");
    }

    pub(crate) fn read(&self, rel: &str) -> String {
        std::fs::read_to_string(self.join(rel)).unwrap_or_else(|e| panic!("reading {rel}: {e}"))
    }

    pub(crate) fn json(&self, rel: &str) -> Value {
        serde_json::from_str(&self.read(rel)).unwrap_or_else(|e| panic!("{rel} is not JSON: {e}"))
    }

    /// Names of the entries of a folder (relative to this one), sorted.
    pub(crate) fn entries(&self, rel: &str) -> BTreeSet<String> {
        std::fs::read_dir(self.join(rel))
            .unwrap_or_else(|e| panic!("listing {rel}: {e}"))
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    }

    /// Runs `args`, expecting a usage error: exit status 2, every one of `needles` in
    /// stderr, nothing on stdout, `out` not created and nothing else written.
    pub(crate) fn assert_usage_error(&self, args: &[&str], out: &str, needles: &[&str]) {
        let before = self.entries(".");
        let o = self.railsweep(args);
        let err = stderr(&o);
        assert_eq!(
            o.status.code(),
            Some(2),
            "railsweep {args:?}: expected exit 2\nstdout:\n{}\nstderr:\n{err}",
            stdout(&o)
        );
        for n in needles {
            assert!(
                err.contains(n),
                "railsweep {args:?}: stderr does not mention {n:?}:\n{err}"
            );
        }
        assert!(
            !err.contains("panicked"),
            "railsweep {args:?} panicked:\n{err}"
        );
        assert_eq!(
            stdout(&o),
            "",
            "railsweep {args:?}: printed to stdout on a usage error"
        );
        assert!(
            !self.join(out).exists(),
            "railsweep {args:?}: created {out} despite the error"
        );
        assert_eq!(
            self.entries("."),
            before,
            "railsweep {args:?}: wrote something despite the error"
        );
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// Runs the binary in a fresh temporary folder (for commands that write nothing).
fn railsweep(args: &[&str]) -> Output {
    Dir::new().railsweep(args)
}

/// In a fresh folder, `args` must be a usage error that writes nothing (see
/// [`Dir::assert_usage_error`]).
fn assert_usage_error(args: &[&str], out: &str, needles: &[&str]) {
    Dir::new().assert_usage_error(args, out, needles)
}

pub(crate) fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub(crate) fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts exit status 0 and returns stdout.
pub(crate) fn success(args: &[&str], o: &Output) -> String {
    assert!(
        o.status.success(),
        "railsweep {args:?} failed with {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        stdout(o),
        stderr(o)
    );
    stdout(o)
}

/// Runs `args` in `dir`, asserting success; returns stdout.
pub(crate) fn ok_in(dir: &Dir, args: &[&str]) -> String {
    success(args, &dir.railsweep(args))
}

/// Runs `args` in a fresh folder, asserting success; returns stdout.
fn ok(args: &[&str]) -> String {
    success(args, &railsweep(args))
}

/// The maps of the result in `dir` (`maps/NN-*.png`), each a PNG, and its
/// `index.html` showing every one of them; returns their paths.
pub(crate) fn assert_maps(dir: &Path) -> Vec<std::path::PathBuf> {
    let maps = railsweep::map::map_files(dir);
    assert!(!maps.is_empty(), "no maps in {}/maps", dir.display());
    let index = std::fs::read_to_string(dir.join("index.html"))
        .unwrap_or_else(|e| panic!("reading {}/index.html: {e}", dir.display()));
    for m in &maps {
        assert_png(m);
        let name = m.file_name().unwrap().to_str().unwrap();
        assert!(
            index.contains(&format!("src=\"maps/{name}\"")),
            "index.html does not show {name}"
        );
    }
    maps
}

pub(crate) fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is not a PNG",
        path.display()
    );
    assert!(
        bytes.len() > 100,
        "{} is suspiciously small",
        path.display()
    );
}

/// `simulate` arguments that would succeed, followed by `extra`.
fn simulate_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "simulate",
        "--speed",
        "300kmh",
        "--duration",
        "0.1",
        "--out",
        "X",
    ];
    v.extend_from_slice(extra);
    v
}

/// A 3 x 2 sweep of the Cho & Kwak bogie, its run length derived. Line 6 is blank (see
/// [`tiny_sweep_with_line_6`]).
pub(crate) const TINY_SWEEP: &str = r#"name = "tiny"
preset = "cho-kwak-2012"

[set]
"vehicle" = "bogie"

[scenario]
kind = "stability_at_speed"
speed = "120 km/h"

[[axis]]
key = "wheel.conicity"
from = 0.05
to = 0.3
steps = 3

[[axis]]
key = "primary.kx"
values = ["1 MN/m", "10 MN/m"]
"#;

/// [`TINY_SWEEP`] with its blank line 6 replaced by `line`.
fn tiny_sweep_with_line_6(line: &str) -> String {
    let mut lines: Vec<&str> = TINY_SWEEP.lines().collect();
    assert_eq!(lines[5], "");
    lines[5] = line;
    lines.join("\n") + "\n"
}

fn run_tiny_sweep(dir: &Dir, out: &str) -> String {
    dir.write("sweep.toml", TINY_SWEEP);
    ok_in(
        dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", out],
    )
}

// ---------------------------------------------------------------- presets, params

#[test]
fn presets_lists_all_five() {
    let out = ok(&["presets"]);
    let names: Vec<&str> = out
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    for p in [
        "cho-kwak-2012",
        "wu-dcw-2014",
        "active-two-axle",
        "active-bogie-vehicle",
        "metro-inner-axlebox",
    ] {
        assert!(names.contains(&p), "`presets` does not list {p}:\n{out}");
    }
}

/// Parses the `params` table into key -> (value, unit).
fn params_table(out: &str) -> BTreeMap<String, (String, String)> {
    let mut lines = out.lines();
    let header = lines.next().expect("a header line");
    for col in ["key", "value", "unit", "meaning"] {
        assert!(header.contains(col), "header lacks {col}: {header}");
    }
    lines
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            assert!(f.len() >= 4, "short `params` line: {l}");
            (f[0].to_string(), (f[1].to_string(), f[2].to_string()))
        })
        .collect()
}

#[test]
fn params_lists_every_required_key_with_its_unit() {
    let out = ok(&["params"]);
    let table = params_table(&out);
    let required: &[(&str, &str)] = &[
        ("vehicle", "choice"),
        ("wheelset.kind", "choice"),
        ("speed", "m/s"),
        ("wheel.conicity", "1"),
        ("wheel.radius", "m"),
        ("wheel.contact_half_gauge", "m"),
        ("wheel.spin_inertia", "kg*m^2"),
        ("wheelset.spin_inertia", "kg*m^2"),
        ("wheelset.mass", "kg"),
        ("wheelset.yaw_inertia", "kg*m^2"),
        ("axle_load", "N"),
        ("creep.longitudinal", "N"),
        ("creep.lateral", "N"),
        ("creep.lateral_spin", "N*m"),
        ("creep.spin", "N*m^2"),
        ("creep.from_hertz", "bool"),
        ("rail.head_radius", "m"),
        ("material.young_modulus", "Pa"),
        ("contact.model", "choice"),
        ("contact.friction", "1"),
        ("contact.gravitational_stiffness", "bool"),
        ("contact.roll_creepage", "bool"),
        ("wheelset.gyroscopic", "bool"),
        ("flange.enabled", "bool"),
        ("flange.clearance", "m"),
        ("flange.rail_stiffness", "N/m"),
        ("primary.kx", "N/m"),
        ("primary.ky", "N/m"),
        ("primary.cx", "N*s/m"),
        ("primary.cy", "N*s/m"),
        ("primary.half_span", "m"),
        ("bogie.semi_wheelbase", "m"),
        ("frame.mass", "kg"),
        ("frame.yaw_inertia", "kg*m^2"),
        ("secondary.kx", "N/m"),
        ("secondary.ky", "N/m"),
        ("secondary.cx", "N*s/m"),
        ("secondary.cy", "N*s/m"),
        ("secondary.half_span", "m"),
        ("carbody.mass", "kg"),
        ("carbody.yaw_inertia", "kg*m^2"),
        ("carbody.semi_bogie_spacing", "m"),
        ("clutch.stiffness", "N*m/rad"),
        ("clutch.damping", "N*m*s/rad"),
        ("clutch.stick_torque", "N*m"),
        ("clutch.slip_torque", "N*m"),
        ("track.radius", "m"),
        ("track.cant", "m"),
        ("track.lead_in", "m"),
        ("track.entry_transition", "m"),
        ("track.curve_length", "m"),
        ("track.exit_transition", "m"),
        ("irregularity.amplitude", "m"),
        ("irregularity.start", "m"),
        ("irregularity.length", "m"),
        ("solver.time_step", "s"),
        ("solver.max_lateral", "m"),
    ];
    for &(key, unit) in required {
        let (_, u) = table
            .get(key)
            .unwrap_or_else(|| panic!("`params` does not list {key}:\n{out}"));
        assert_eq!(u, unit, "unit of {key}");
    }
}

#[test]
fn params_preset_shows_the_presets_values() {
    let table = params_table(&ok(&["params", "--preset", "wu-dcw-2014"]));
    assert_eq!(table["wheel.radius"], ("0.325".into(), "m".into()));
    let defaults = params_table(&ok(&["params"]));
    assert_ne!(defaults["wheel.radius"].0, "0.325");
}

#[test]
fn params_unknown_preset_exits_2_and_suggests() {
    assert_usage_error(
        &["params", "--preset", "wu"],
        "X",
        &["unknown preset `wu`", "wu-dcw-2014"],
    );
}

// ---------------------------------------------------------------- linear

fn linear_json(args: &[&str]) -> Value {
    let mut all = vec!["linear", "--json"];
    all.extend_from_slice(args);
    let out = ok(&all);
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("`linear --json` is not JSON: {e}\n{out}"))
}

#[test]
fn linear_json_has_critical_speed_and_modes() {
    // Table 1 as printed: the preset's calibrated secondary damping removed.
    let undamped = ["--set", "secondary.cx=0", "--set", "secondary.cy=0"];
    let mut args = vec!["--preset", "cho-kwak-2012"];
    args.extend_from_slice(&undamped);
    let j = linear_json(&args);
    let vc = j["critical_speed_m_s"]
        .as_f64()
        .unwrap_or_else(|| panic!("critical_speed_m_s is not a number: {j}"));
    // The Cho & Kwak bogie's linear critical speed (docs/model.md, 146.5 km/h), and it
    // is a crossing: stable 1 cm/s below, unstable 1 cm/s above (the library's
    // eigenvalues, not the CLI's search).
    assert!((vc - 40.69).abs() <= 0.01, "critical speed {vc} m/s");
    let mut p = railsweep::presets::params("cho-kwak-2012").unwrap();
    p.set_text("secondary.cx", "0").unwrap();
    p.set_text("secondary.cy", "0").unwrap();
    assert!(!railsweep::stability::is_unstable(&p, vc - 0.01).unwrap());
    assert!(railsweep::stability::is_unstable(&p, vc + 0.01).unwrap());
    assert_eq!(j["status"], "found", "{j}");
    let f = j["hunting_frequency_hz"]
        .as_f64()
        .unwrap_or_else(|| panic!("hunting_frequency_hz is not a number: {j}"));
    assert!(f > 0.0, "hunting frequency {f} Hz");
    let modes = j["modes"].as_array().expect("modes is an array");
    assert!(!modes.is_empty(), "no modes");
    for m in modes {
        assert!(
            m["frequency_hz"].is_number(),
            "mode without frequency_hz: {m}"
        );
        assert!(
            m["damping_ratio"].is_number(),
            "mode without damping_ratio: {m}"
        );
        assert!(m["kind"].is_string() && m["neutral"].is_boolean(), "{m}");
    }
    assert_eq!(j["critical_mode"], "bogie_hunting", "{j}");
    let bands = j["bands"].as_array().expect("bands");
    assert_eq!(bands.len(), 2, "{j}");
    assert_eq!(bands[0]["stable"], true);
    assert_eq!(bands[1]["from_m_s"].as_f64(), Some(vc));
    let crossings = j["crossings"].as_array().expect("crossings");
    assert_eq!(crossings.len(), 1);
    assert_eq!(crossings[0]["becomes_unstable"], true);
}

#[test]
fn linear_json_irw_stable_up_to_search_limit_has_null_critical_speed() {
    // The IRW bogie of Cho & Kwak's Table 1 (I_wy = 42, I_w1 = 100 kg m^2) hunts at
    // 96.8 m/s (348 km/h): stable up to a search limit of 80 m/s.
    let j = linear_json(&[
        "--preset",
        "cho-kwak-2012",
        "--set",
        "wheelset.kind=irw",
        "--max-speed",
        "80",
    ]);
    assert!(j["critical_speed_m_s"].is_null(), "{j}");
    assert!(j["hunting_frequency_hz"].is_null(), "{j}");
    assert_eq!(j["unstable_at_lowest_speed"], Value::Bool(false), "{j}");
    assert_eq!(j["search_to_m_s"].as_f64(), Some(80.0), "{j}");
    assert!(!j["modes"].as_array().unwrap().is_empty());
}

#[test]
fn linear_states_what_it_leaves_out() {
    let j = linear_json(&[
        "--set",
        "contact.model=saturated",
        "--set",
        "flange.enabled=true",
        "--set",
        "track.radius=300",
        "--set",
        "track.curve_length=100",
    ]);
    let left: Vec<&str> = j["not_in_linear_model"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(
        left,
        [
            "contact.model = saturated",
            "flange.enabled = true",
            "track.radius = 300 m"
        ],
        "{j}"
    );
    assert!(
        j["linearised_about"].as_str().unwrap().contains("tangent"),
        "{j}"
    );
    // The same linear model as without those settings.
    let plain = linear_json(&[]);
    assert_eq!(j["critical_speed_m_s"], plain["critical_speed_m_s"]);
    let out = ok(&["linear", "--set", "flange.enabled=true"]);
    assert!(
        out.contains("not part of the linear model") && out.contains("flange.enabled = true"),
        "{out}"
    );
    assert!(!ok(&["linear"]).contains("not part of the linear model"));
}

#[test]
fn duplicated_set_is_refused() {
    assert_usage_error(
        &simulate_args(&["--set", "wheel.conicity=0.1", "--set", "wheel.conicity=0.2"]),
        "X",
        &["wheel.conicity", "already set", "wheel.conicity=0.1"],
    );
}

#[test]
fn linear_table_reports_critical_speed() {
    // The full car (the bogie is stable to the search limit with the preset's damping).
    let out = ok(&[
        "linear",
        "--preset",
        "cho-kwak-2012",
        "--set",
        "vehicle=full_car",
    ]);
    assert!(out.contains("freq [Hz]"), "{out}");
    assert!(out.contains("linear critical speed:"), "{out}");
    // And says so when there is none.
    let out = ok(&["linear", "--preset", "cho-kwak-2012"]);
    assert!(out.contains("stable up to the search limit"), "{out}");
}

#[test]
fn linear_max_speed_beyond_300_exits_2() {
    assert_usage_error(
        &["linear", "--max-speed", "400"],
        "X",
        &["--max-speed 400", "300 m/s"],
    );
}

// ---------------------------------------------------------------- bad --set / preset / flags

#[test]
fn unknown_set_key_exits_2_and_suggests() {
    assert_usage_error(
        &simulate_args(&["--set", "wheel.conicty=0.2"]),
        "X",
        &["wheel.conicty", "unknown parameter key", "wheel.conicity"],
    );
}

#[test]
fn set_with_wrong_unit_exits_2_and_names_the_expected_unit() {
    assert_usage_error(
        &simulate_args(&["--set", "speed=5kN"]),
        "X",
        &["speed", "5kN", "force", "m/s"],
    );
}

#[test]
fn set_out_of_range_exits_2_and_gives_the_range() {
    assert_usage_error(
        &simulate_args(&["--set", "wheel.conicity=-1"]),
        "X",
        &["wheel.conicity", "outside the physical range", "[0, 1]"],
    );
}

#[test]
fn malformed_set_exits_2_and_shows_the_form() {
    assert_usage_error(
        &simulate_args(&["--set", "conicity"]),
        "X",
        &["conicity", "KEY=VALUE", "wheel.conicity=0.2"],
    );
}

#[test]
fn unknown_preset_exits_2_and_suggests() {
    assert_usage_error(
        &simulate_args(&["--preset", "cho-kwak"]),
        "X",
        &["unknown preset `cho-kwak`", "cho-kwak-2012"],
    );
}

#[test]
fn unknown_flag_exits_2() {
    assert_usage_error(
        &simulate_args(&["--bogus"]),
        "X",
        &["unexpected argument '--bogus'", "Usage"],
    );
    assert_usage_error(&["linear", "--bogus"], "X", &["'--bogus'"]);
}

// ---------------------------------------------------------------- simulate

#[test]
fn negative_duration_exits_2_and_writes_nothing() {
    assert_usage_error(
        &[
            "simulate",
            "--speed",
            "300kmh",
            "--duration",
            "-1",
            "--out",
            "X",
        ],
        "X",
        &["-1"],
    );
}

#[test]
fn negative_duration_with_equals_exits_2_and_names_the_flag() {
    assert_usage_error(
        &[
            "simulate",
            "--speed",
            "300kmh",
            "--duration=-1",
            "--out",
            "X",
        ],
        "X",
        &["--duration -1", "must be positive"],
    );
}

#[test]
fn negative_duration_reports_must_be_positive() {
    assert_usage_error(
        &[
            "simulate",
            "--speed",
            "300kmh",
            "--duration",
            "-1",
            "--out",
            "X",
        ],
        "X",
        &["--duration -1", "must be positive"],
    );
}

#[test]
fn zero_speed_exits_2() {
    assert_usage_error(
        &["simulate", "--speed", "0", "--duration", "1", "--out", "X"],
        "X",
        &["--speed 0", "must be positive"],
    );
}

#[test]
fn disturbance_beyond_divergence_bound_exits_2() {
    assert_usage_error(
        &simulate_args(&["--disturbance", "80mm"]),
        "X",
        &["--disturbance 80mm", "solver.max_lateral"],
    );
}

#[test]
fn disturbance_with_wrong_unit_exits_2() {
    assert_usage_error(
        &simulate_args(&["--disturbance", "5kg"]),
        "X",
        &["--disturbance 5kg", "length (m)"],
    );
}

#[test]
fn dcw_time_step_above_rk4_limit_exits_2_and_suggests_a_step() {
    assert_usage_error(
        &[
            "simulate",
            "-p",
            "wu-dcw-2014",
            "--set",
            "solver.time_step=0.5ms",
            "--speed",
            "60kmh",
            "--duration",
            "1",
            "--out",
            "X",
        ],
        "X",
        &[
            "solver.time_step",
            "RK4 stability limit",
            "--set solver.time_step=",
        ],
    );
}

#[test]
fn simulate_writes_history_csv_png_and_run_json() {
    let dir = Dir::new();
    let out = ok_in(
        &dir,
        &[
            "simulate",
            "-p",
            "cho-kwak-2012",
            "--speed",
            "300kmh",
            "--duration",
            "0.5",
            "--out",
            "OUT",
        ],
    );
    assert!(out.contains("wrote"), "{out}");
    let files: BTreeSet<String> = ["history.csv", "history.png", "run.json"]
        .into_iter()
        .map(String::from)
        .collect();
    assert_eq!(dir.entries("OUT"), files, "no temporary files left behind");

    // CSV: header with units, one row per millisecond from 0 to 0.5 s inclusive.
    let csv = dir.read("OUT/history.csv");
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t [s],ws1.y [m]"), "{header}");
    let columns = header.split(',').count();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            let r: Vec<f64> = l
                .split(',')
                .map(|x| {
                    x.parse()
                        .unwrap_or_else(|_| panic!("bad number {x:?} in {l}"))
                })
                .collect();
            assert_eq!(r.len(), columns, "row width: {l}");
            r
        })
        .collect();
    assert_eq!(rows.len(), 501, "data rows at the 1 ms record interval");
    for (i, r) in rows.iter().enumerate() {
        assert!(
            (r[0] - i as f64 * 1e-3).abs() < 1e-9,
            "row {i}: t = {}",
            r[0]
        );
        assert!(r.iter().all(|x| x.is_finite()), "row {i} not finite");
    }
    assert_eq!(
        rows[0][1], 0.005,
        "initial disturbance of ws1.y (default 5 mm)"
    );

    assert_png(&dir.join("OUT/history.png"));

    let run = dir.json("OUT/run.json");
    assert_eq!(run["command"], "simulate");
    assert_eq!(run["preset"], "cho-kwak-2012");
    assert_eq!(run["duration_s"].as_f64(), Some(0.5));
    assert!(run["diverged"].is_null(), "{run}");
    let v = run["speed_m_s"].as_f64().unwrap();
    assert!((v - 300.0 / 3.6).abs() < 1e-9, "speed {v}");
    assert!(run["parameters"]["wheel.conicity"].is_string(), "{run}");
}

// ---------------------------------------------------------------- run

#[test]
fn run_tiny_sweep_writes_manifest_csv_and_map() {
    let dir = Dir::new();
    let out = run_tiny_sweep(&dir, "OUT");
    assert!(out.contains("6 variants"), "{out}");

    let m = dir.json("OUT/manifest.json");
    assert_eq!(m["variants"].as_u64(), Some(6), "{m}");
    assert_eq!(m["name"], "tiny");
    assert_eq!(m["scenario"]["length"]["source"], "derived", "{m}");
    assert_eq!(m["complete"], true, "{m}");
    let backend = m["run"]["backend"].as_str().expect("backend is a string");
    assert!(backend.starts_with("cpu"), "backend {backend}");

    let csv = dir.read("OUT/variants.csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 7, "header + 6 rows:\n{csv}");
    assert!(
        lines[0].starts_with("index,wheel.conicity [1],primary.kx [N/m],"),
        "{}",
        lines[0]
    );
    let width = lines[0].split(',').count();
    let mut points = BTreeSet::new();
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), width, "row width: {l}");
        points.insert((f[1].to_string(), f[2].to_string()));
    }
    assert_eq!(points.len(), 6, "every grid point once:\n{csv}");

    assert_maps(&dir.join("OUT"));
    assert_eq!(
        dir.entries("."),
        ["OUT", "sweep.toml"]
            .into_iter()
            .map(String::from)
            .collect(),
        "nothing but the result folder written"
    );
}

#[test]
fn sweep_unknown_set_key_exits_2_with_file_line_and_key() {
    let dir = Dir::new();
    dir.write(
        "sweep.toml",
        &tiny_sweep_with_line_6("\"wheel.conicty\" = 0.2"),
    );
    dir.assert_usage_error(
        &["run", "sweep.toml", "--backend", "cpu", "--out", "OUT"],
        "OUT",
        &["sweep.toml:6", "wheel.conicty", "wheel.conicity"],
    );
}

#[test]
fn sweep_file_missing_exits_2() {
    assert_usage_error(
        &["run", "nope.toml", "--backend", "cpu", "--out", "OUT"],
        "OUT",
        &["nope.toml", "cannot read"],
    );
}

#[test]
fn rerun_into_existing_out_replaces_it() {
    let dir = Dir::new();
    run_tiny_sweep(&dir, "OUT");
    let first = dir.json("OUT/manifest.json")["run"]["started"].clone();
    std::thread::sleep(std::time::Duration::from_millis(1100));
    run_tiny_sweep(&dir, "OUT");
    let m = dir.json("OUT/manifest.json");
    assert_ne!(m["run"]["started"], first, "OUT was not replaced");
    assert_eq!(m["variants"].as_u64(), Some(6));
    assert_eq!(
        dir.entries("."),
        ["OUT", "sweep.toml"]
            .into_iter()
            .map(String::from)
            .collect(),
        "no work folder or lock left behind"
    );
}

#[test]
fn run_nested_out_creates_parents() {
    let dir = Dir::new();
    run_tiny_sweep(&dir, "results/a/OUT");
    assert!(dir.join("results/a/OUT/manifest.json").is_file());
    assert_eq!(
        dir.entries("results/a"),
        ["OUT".to_string()].into_iter().collect()
    );
}

#[test]
fn run_with_zero_steps_exits_2() {
    let dir = Dir::new();
    dir.write("sweep.toml", TINY_SWEEP);
    dir.assert_usage_error(
        &[
            "run",
            "sweep.toml",
            "--backend",
            "cpu",
            "--steps",
            "0",
            "--out",
            "OUT",
        ],
        "OUT",
        &["--steps"],
    );
}

#[test]
fn run_quickstart_on_cpu() {
    let (dir, _) = crate::reliability::quickstart_on_cpu();
    let m = dir.json("OUT/manifest.json");
    assert_eq!(m["variants"].as_u64(), Some(256), "{m}");
    assert_eq!(dir.read("OUT/variants.csv").lines().count(), 257);
    assert_maps(&dir.join("OUT"));
}

#[test]
fn quickstart_results_are_byte_identical_on_cpu_and_gpu() {
    // The product promise: a map made on a GPU reproduces exactly on a CPU. The result
    // files of the two back ends must be the same bytes (only the manifest names the
    // back end).
    crate::backends::with_gpu(
        "quickstart_results_are_byte_identical_on_cpu_and_gpu",
        |_| {
            let sweep = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/quickstart.toml");
            let dir = Dir::new();
            for (backend, out) in [("cpu", "CPU"), ("gpu", "GPU")] {
                ok_in(
                    &dir,
                    &[
                        "run",
                        sweep.to_str().unwrap(),
                        "--backend",
                        backend,
                        "--out",
                        out,
                    ],
                );
            }
            crate::shards::assert_same_result(&dir, "CPU", "GPU");
            let (c, g) = (dir.json("CPU/manifest.json"), dir.json("GPU/manifest.json"));
            assert!(c["run"]["backend"].as_str().unwrap().starts_with("cpu"));
            assert!(g["run"]["backend"].as_str().unwrap().starts_with("gpu"));
        },
    );
}

// ---------------------------------------------------------------- smaller items of issue 7

#[test]
fn non_utf8_sweep_file_names_the_byte() {
    let dir = Dir::new();
    std::fs::write(dir.join("bad.toml"), b"name = \"t\"\n# caf\xe9\n").unwrap();
    dir.assert_usage_error(
        &["run", "bad.toml", "--backend", "cpu", "--out", "OUT"],
        "OUT",
        &[
            "bad.toml:2:6",
            "not UTF-8",
            "byte 16",
            "0xe9",
            "save the sweep file as UTF-8",
        ],
    );
}

#[test]
fn gpu_probe_prints_no_xdg_runtime_dir_lines() {
    crate::backends::with_gpu("gpu_probe_prints_no_xdg_runtime_dir_lines", |_| {
        // The probe is what is tested, not a kernel: `render --backend gpu` opens the
        // device as `check` and `run` do (engine::gpu::acquire) and compiles only the
        // small map kernel (`check --random 1` compiled an engine kernel: 24 s).
        let (dir, _) = crate::reliability::quickstart_on_cpu();
        let o = Command::new(env!("CARGO_BIN_EXE_railsweep"))
            .args(["render", "OUT", "--backend", "gpu"])
            .current_dir(&dir.path)
            .env_remove("XDG_RUNTIME_DIR")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        let err = stderr(&o);
        assert!(o.status.success(), "{err}");
        assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    });
}

#[test]
fn check_exit_codes_and_the_consistency_sweep() {
    // 0: the consistency requirement met on every configuration of the consistency
    // sweep (bit identity on lavapipe is what `check` reports; the library test
    // `consistency::tests::one_ulp_fails_bit_identity` covers the exit-1 path's test);
    // 2: bad input, before any work.
    assert_usage_error(&["check"], "X", &["give a sweep file or --random N"]);
    assert_usage_error(&["check", "--random", "0"], "X", &["--random 0"]);
    crate::backends::with_gpu("check_exit_codes_and_the_consistency_sweep", |_| {
        let sweep = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/consistency.toml");
        let out = ok(&["check", sweep.to_str().unwrap()]);
        assert!(out.contains("360 variants x 2000 steps"), "{out}");
        assert!(out.contains("states bit-identical in"), "{out}");
        // The maps' data layer, drawn by both: identical (integer-only kernel).
        assert!(
            out.contains("maps (seed ") && out.contains(": identical"),
            "{out}"
        );
    });
}

#[test]
fn bench_json_reports_a_measurement() {
    let out = ok(&["bench", "--backend", "cpu", "--steps", "20", "--json"]);
    let m: Value = serde_json::from_str(out.lines().next().unwrap()).unwrap();
    assert!(m["backend"].as_str().unwrap().starts_with("cpu"), "{m}");
    assert!(m["variant_steps_per_s"].as_f64().unwrap() > 0.0, "{m}");
    assert_eq!(m["steps"].as_u64(), Some(20), "{m}");
    assert_eq!(m["workload"].as_str(), Some("linear-bogie"), "{m}");
    // The workload with every term on, on a curve: more counted work per step.
    let text = ok(&[
        "bench",
        "--backend",
        "cpu",
        "--steps",
        "5",
        "--workload",
        "curving-bogie",
    ]);
    let flops = |t: &str| -> u64 {
        let line = t.lines().find(|l| l.starts_with("workload")).unwrap();
        let before = line.split(" flop per variant-step").next().unwrap();
        before.rsplit(' ').next().unwrap().parse().unwrap()
    };
    let linear = ok(&["bench", "--backend", "cpu", "--steps", "5"]);
    assert!(flops(&text) > 2 * flops(&linear), "{text}\n{linear}");
    // With active yaw control: the same workload plus u = -K x in every stage.
    let lqr = ok(&[
        "bench",
        "--backend",
        "cpu",
        "--steps",
        "5",
        "--workload",
        "curving-bogie-lqr",
    ]);
    assert!(flops(&lqr) > flops(&text), "{lqr}\n{text}");
    assert_usage_error(
        &["bench", "--workload", "nonesuch"],
        "X",
        &["nonesuch", "linear-bogie", "curving-bogie"],
    );
}

#[test]
fn backend_auto_takes_no_cpu_rasteriser() {
    // auto takes a hardware GPU when there is one, else the CPU back end, never lavapipe.
    let dir = Dir::new();
    dir.write("sweep.toml", TINY_SWEEP);
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "auto", "--out", "OUT"],
    );
    let b = dir.json("OUT/manifest.json")["run"]["backend"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(
        b.starts_with("cpu") || (b.starts_with("gpu") && !b.contains("llvmpipe")),
        "{b}"
    );
}

#[test]
fn a_sweep_of_more_than_one_batch() {
    // 70,000 variants, more than the default batch of 65,536: two batches, every row
    // once and in order.
    let dir = Dir::new();
    dir.write(
        "sweep.toml",
        r#"name = "big"
[set]
"vehicle" = "wheelset"
"wheelset.kind" = "irw"
[scenario]
kind = "stability_at_speed"
speed = "20 m/s"
[[axis]]
key = "wheel.conicity"
from = 0.05
to = 0.4
steps = 350
[[axis]]
key = "primary.ky"
from = 1e6
to = 1e7
steps = 200
"#,
    );
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "OUT"],
    );
    let m = dir.json("OUT/manifest.json");
    assert_eq!(
        (m["batches"].as_u64(), m["batches_done"].as_u64()),
        (Some(2), Some(2)),
        "{m}"
    );
    let csv = dir.read("OUT/variants.csv");
    let mut n = 0u64;
    for (i, line) in csv.lines().skip(1).enumerate() {
        assert!(line.starts_with(&format!("{i},")), "row {i}: {line}");
        n += 1;
    }
    assert_eq!(n, 70_000);
}

#[test]
fn shader_prints_the_shape_kernel_or_the_one_baked_for_the_configuration() {
    let shape = ok(&[
        "shader",
        "--preset",
        "cho-kwak-2012",
        "--set",
        "vehicle=bogie",
    ]);
    assert!(
        shape.starts_with("// Generated by railsweep"),
        "{}",
        &shape[..200]
    );
    assert!(
        shape.contains("U.switches"),
        "the shape's kernel reads the switches"
    );
    assert!(shape.contains("fn integrate("));
    let baked = ok(&[
        "shader",
        "--preset",
        "cho-kwak-2012",
        "--set",
        "vehicle=bogie",
        "--baked",
    ]);
    let first = baked.lines().next().unwrap();
    assert!(first.contains("switches baked in (on: "), "{first}");
    assert!(
        !baked.contains("U.switches"),
        "a baked kernel tests no switch"
    );
    assert!(baked.lines().count() < shape.lines().count());
}

#[test]
fn conicity_json_has_the_documented_keys_and_a_cone_gives_its_conicity() {
    // A cone on knife edges with the vertical roll convention: Δr = 2λy exactly (the
    // profiles are only lifted and lowered), so λ_eq = λ at every amplitude.
    let args = [
        "conicity",
        "--wheel",
        "cone:0.15",
        "--rail",
        "knife-edge",
        "--amplitudes",
        "1,3,5mm",
        "--json",
    ];
    let v: Value = serde_json::from_str(&ok(&args)).unwrap();
    let eq = v["equivalent_conicity"].as_array().unwrap();
    assert_eq!(eq.len(), 3);
    for (row, a) in eq.iter().zip([0.001, 0.003, 0.005]) {
        assert!((row["amplitude_m"].as_f64().unwrap() - a).abs() < 1e-15);
        let c = row["conicity"].as_f64().unwrap();
        assert!((c - 0.15).abs() < 1e-9, "{c}");
    }
    let dr = v["delta_r"].as_array().unwrap();
    assert!(dr.len() > 100);
    for row in dr {
        let (y, d) = (
            row["y_m"].as_f64().unwrap(),
            row["delta_r_m"].as_f64().unwrap(),
        );
        assert!((d - 0.3 * y).abs() < 1e-12, "y {y}: Δr {d}");
    }
    assert_eq!(v["roll"], "vertical");
}

#[test]
fn conicity_table_names_the_pair_and_prints_amplitudes() {
    let out = ok(&["conicity", "--inclination", "1:20", "--amplitudes", "3mm"]);
    assert!(out.contains("S1002 on 60E1 at 1:20"), "{out}");
    assert!(out.contains("3.00"), "{out}");
    assert!(out.contains("Δr [mm]"), "{out}");
}

#[test]
fn conicity_bad_input_exits_2_naming_the_flag() {
    assert_usage_error(
        &["conicity", "--amplitudes", "3"],
        "results",
        &["--amplitudes", "20 mm", "1,2,3mm"],
    );
    assert_usage_error(
        &["conicity", "--inclination", "40:1"],
        "results",
        &["--inclination"],
    );
    assert_usage_error(
        &["conicity", "--wheel", "no-such-profile.csv"],
        "results",
        &["--wheel", "S1002"],
    );
    assert_usage_error(&["conicity", "--gauge", "1000mm"], "results", &["--gauge"]);
}

#[test]
fn conicity_reads_a_profile_file_and_reports_its_bad_line() {
    let dir = Dir::new();
    std::fs::write(
        dir.path.join("wheel.csv"),
        "lateral_mm,height_mm\n-40,4\n0,0\n40,-4\n",
    )
    .unwrap();
    let out = ok_in(
        &dir,
        &[
            "conicity",
            "--wheel",
            "wheel.csv",
            "--rail",
            "knife-edge",
            "--amplitudes",
            "2mm",
        ],
    );
    // The file is the cone of conicity 0.1 (a straight line through its points).
    assert!(out.contains("0.1000"), "{out}");
    std::fs::write(dir.path.join("bad.csv"), "-40,4\n0;zero\n40,-4\n").unwrap();
    dir.assert_usage_error(
        &["conicity", "--wheel", "bad.csv"],
        "results",
        &["bad.csv:2"],
    );
}

/// The `equivalent_conicity` column: on the cone the conicity the variant runs with,
/// with profiles the pair's EN 15302 value at 3 mm, the same number `railsweep
/// conicity` prints for that geometry (its own argument path: profiles, inclination,
/// gauge, flange back and radius given on the command line), within 1e-9.
#[test]
fn equivalent_conicity_column_matches_the_conicity_command() {
    let dir = Dir::new();
    dir.write(
        "sweep.toml",
        r#"name = "conicity-column"
preset = "cho-kwak-2012"

[set]
"vehicle" = "wheelset"
"wheel.conicity" = 0.12
"track.rail_inclination" = 0.05

[scenario]
kind = "stability_at_speed"
speed = "60 km/h"

[[axis]]
key = "contact.geometry"
values = ["cone", "profiles"]
"#,
    );
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "OUT"],
    );
    let csv = dir.read("OUT/variants.csv");
    let lines: Vec<&str> = csv.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = header
        .iter()
        .position(|h| h.starts_with("equivalent_conicity"))
        .unwrap_or_else(|| panic!("no equivalent_conicity column: {}", lines[0]));
    let value = |row: usize| -> f64 {
        let f: Vec<&str> = lines[row].split(',').collect();
        f[col]
            .parse()
            .unwrap_or_else(|_| panic!("row {row}: {}", lines[row]))
    };
    assert_eq!(value(1), 0.12, "the cone's conicity");
    let out = ok(&[
        "conicity",
        "--wheel",
        "S1002",
        "--rail",
        "60E1",
        "--inclination",
        "1:20",
        "--radius",
        "330mm",
        "--amplitudes",
        "3mm",
        "--range",
        "12mm",
        "--json",
    ]);
    let j: Value = serde_json::from_str(&out).unwrap();
    let want = j["equivalent_conicity"][0]["conicity"].as_f64().unwrap();
    let got = value(2);
    println!("profiles: column {got}, railsweep conicity {want}");
    assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
}

/// Points `lateral_mm, height_mm` of a profile curve every 0.1 mm over its domain.
fn profile_points(domain: (f64, f64), height: impl Fn(f64) -> f64) -> String {
    let mut out = String::from("lateral_mm, height_mm\n");
    let n = ((domain.1 - domain.0) / 1e-4).floor() as usize;
    for k in 0..=n {
        let x = domain.0 + k as f64 * 1e-4;
        out.push_str(&format!("{:.6}, {:.6}\n", x * 1e3, height(x) * 1e3));
    }
    out
}

/// User profiles as sweep parameters (issue 9): S1002 and 60E1 sampled every 0.1 mm
/// into CSV files, named by paths relative to the sweep file's folder, give the
/// built-in pair's equivalent conicity (EN 15302 at 3 mm, 1:40) to 1e-3: the files go
/// through the same contact search and tables. The CSV shows each file's path, the
/// manifest lists the files with their SHA-256, an edited file changes the run's
/// fingerprint, and a missing file is a usage error naming it.
#[test]
fn profile_files_in_a_sweep_run_like_the_built_in_profiles() {
    use railsweep::geometry::profile::{RailProfile, WheelProfile};
    use sha2::Digest;
    let dir = Dir::new();
    std::fs::create_dir_all(dir.join("sweeps/profiles")).unwrap();
    let wheel = profile_points(WheelProfile::S1002.domain(), |s| {
        WheelProfile::S1002.at(s).h
    });
    let rail = profile_points(RailProfile::R60E1.domain(), |u| RailProfile::R60E1.at(u).h);
    dir.write("sweeps/profiles/s1002.csv", &wheel);
    dir.write("sweeps/profiles/60e1.csv", &rail);
    let sweep = r#"name = "profile-files"
preset = "cho-kwak-2012"

[set]
"vehicle" = "wheelset"
"contact.geometry" = "profiles"
"wheel.radius" = "0.46 m"

[scenario]
kind = "stability_at_speed"
speed = "60 km/h"

[[axis]]
key = "contact.wheel_profile"
values = ["S1002", "profiles/s1002.csv"]

[[axis]]
key = "contact.rail_profile"
values = ["60E1", "profiles/60e1.csv"]
"#;
    dir.write("sweeps/files.toml", sweep);
    let run = |out: &str| {
        ok_in(
            &dir,
            &["run", "sweeps/files.toml", "--backend", "cpu", "--out", out],
        );
        dir.read(&format!("{out}/variants.csv"))
    };
    let csv = run("OUT");
    let lines: Vec<&str> = csv.lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.starts_with(name))
            .unwrap_or_else(|| panic!("no {name} column: {}", lines[0]))
    };
    let (lam, wheel_col, rail_col) = (
        col("equivalent_conicity"),
        col("contact.wheel_profile"),
        col("contact.rail_profile"),
    );
    assert_eq!(lines.len(), 5, "{csv}");
    let field = |row: usize, c: usize| lines[row].split(',').nth(c).unwrap().to_string();
    let built_in: f64 = field(1, lam).parse().unwrap();
    assert!(
        (0.1..0.3).contains(&built_in),
        "S1002/60E1 at 3 mm: {built_in}"
    );
    for row in 2..5 {
        let got: f64 = field(row, lam).parse().unwrap();
        println!(
            "{} on {}: lambda_eq {got} (built-in pair {built_in})",
            field(row, wheel_col),
            field(row, rail_col)
        );
        assert!(
            (got - built_in).abs() < 1e-3 * built_in,
            "row {row}: {got} vs {built_in}"
        );
    }
    assert_eq!(field(4, wheel_col), "sweeps/profiles/s1002.csv");
    assert_eq!(field(4, rail_col), "sweeps/profiles/60e1.csv");
    let manifest = dir.json("OUT/manifest.json");
    let files = manifest["profile_files"].as_array().expect("profile_files");
    let sha = |text: &str| -> String {
        sha2::Sha256::digest(text.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    };
    assert_eq!(files.len(), 2, "{files:?}");
    assert_eq!(files[0]["path"], "sweeps/profiles/s1002.csv");
    assert_eq!(files[0]["sha256"], sha(&wheel).as_str());
    assert_eq!(files[1]["sha256"], sha(&rail).as_str());

    // The same sweep text with an edited profile file is a different run.
    let edited = rail.replacen(
        "lateral_mm, height_mm\n",
        "lateral_mm, height_mm\n# edited\n",
        1,
    );
    dir.write("sweeps/profiles/60e1.csv", &edited);
    run("OUT2");
    let again = dir.json("OUT2/manifest.json");
    assert_ne!(again["fingerprint"], manifest["fingerprint"]);

    dir.assert_usage_error(
        &[
            "linear",
            "--set",
            "contact.geometry=profiles",
            "--set",
            "contact.rail_profile=cn60.csv",
        ],
        "OUT3",
        &["contact.rail_profile", "cn60.csv", "60E1"],
    );
}

/// Every sweep file shipped in `sweeps/` loads and validates (the README and the docs
/// point users at them).
#[test]
fn every_shipped_sweep_loads() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "toml") {
            let s = railsweep::sweep::Sweep::load(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(!s.is_empty(), "{}", path.display());
            n += 1;
        }
    }
    assert!(n >= 10, "only {n} sweep files in {}", dir.display());
}
