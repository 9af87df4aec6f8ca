//! What `run` guarantees about the user's files and its own results (docs/reliability.md
//! lists each guarantee with the test that checks it): output folders are never
//! destroyed, two runs never share a folder, an interrupted run loses nothing and
//! resumes to the same bytes, bad variants are refused before work starts, and no
//! metric is invented.

use crate::cli::{ok_in, stderr, stdout, Dir};
use serde_json::Value;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A sweep of `nx` conicities x `ny` primary stiffnesses of the Cho & Kwak bogie at
/// `speed` (stable at low speed: every variant runs its whole length).
fn grid(name: &str, nx: usize, ny: usize, speed: &str) -> String {
    format!(
        r#"name = "{name}"
preset = "cho-kwak-2012"
[set]
"vehicle" = "bogie"
[scenario]
kind = "stability_at_speed"
speed = "{speed}"
[[axis]]
key = "wheel.conicity"
from = 0.02
to = 0.4
steps = {nx}
[[axis]]
key = "primary.kx"
from = 1e5
to = 1e8
steps = {ny}
scale = "log"
"#
    )
}

/// The long sweep of the interruption tests: 1,024 variants at 60 km/h, about 80,000
/// steps each, in 32 batches of 32 (about 5 s on the CPU back end of a 2-core machine).
const LONG: (usize, usize, &str) = (16, 64, "60 km/h");
const LONG_BATCH: &str = "32";

fn spawn(dir: &Dir, args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_railsweep"))
        .args(args)
        .current_dir(&dir.path)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting railsweep")
}

/// Waits (at most `limit`) until `cond` holds.
fn wait_until(limit: Duration, what: &str, mut cond: impl FnMut() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(start.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Batches in the partial result of `out` (0 while there is none).
fn batches_done(dir: &Dir, out: &str) -> u64 {
    std::fs::read_to_string(dir.join(&format!(".{out}.partial/result/manifest.json")))
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
        .and_then(|m| m["batches_done"].as_u64())
        .unwrap_or(0)
}

fn run_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["run", "sweep.toml", "--backend", "cpu", "--out", out];
    v.extend_from_slice(extra);
    v
}

/// The uninterrupted reference result of the long sweep, in `REF`.
fn reference(dir: &Dir) {
    ok_in(dir, &run_args("REF", &["--batch", LONG_BATCH]));
}

fn same_bytes(dir: &Dir, a: &str, b: &str) {
    let maps: Vec<String> = railsweep::map::map_files(&dir.join(a))
        .iter()
        .map(|p| format!("maps/{}", p.file_name().unwrap().to_str().unwrap()))
        .collect();
    assert!(!maps.is_empty(), "{a} has no maps");
    let files = ["variants.csv", "index.html"]
        .into_iter()
        .map(String::from)
        .chain(maps);
    for f in files {
        let x = std::fs::read(dir.join(&format!("{a}/{f}"))).unwrap();
        let y = std::fs::read(dir.join(&format!("{b}/{f}"))).unwrap();
        assert!(x == y, "{a}/{f} and {b}/{f} differ");
    }
}

fn kill(child: &Child, signal: i32) {
    // SAFETY: sending a signal to our own child process.
    unsafe {
        libc::kill(child.id() as i32, signal);
    }
}

// ------------------------------------------------------------ folders never destroyed

#[test]
fn folder_with_a_foreign_file_is_refused_and_the_file_survives() {
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("g", 3, 2, "120 km/h"));
    std::fs::create_dir(dir.join("mydata")).unwrap();
    dir.write("mydata/thesis.tex", "\\documentclass{article}");
    let o = dir.railsweep(&run_args("mydata", &[]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("thesis.tex"), "{}", stderr(&o));
    assert_eq!(dir.read("mydata/thesis.tex"), "\\documentclass{article}");
    // --force replaces railsweep results only, never a folder of other files
    let o = dir.railsweep(&run_args("mydata", &["--force"]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(dir.read("mydata/thesis.tex"), "\\documentclass{article}");
    assert_eq!(dir.entries("mydata").len(), 1);
    assert!(!dir.join(".mydata.partial").exists(), "no work folder left");
}

/// A file the user put into a result's `npy/` folder (a notebook beside the arrays)
/// is not railsweep's: a rerun, even with `--force`, refuses to replace the result.
#[test]
fn user_file_inside_the_npy_folder_is_never_replaced() {
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("g", 3, 2, "120 km/h"));
    ok_in(&dir, &run_args("OUT", &[]));
    assert!(dir.join("OUT/npy/status.npy").is_file());
    dir.write("OUT/npy/analysis.ipynb", "{}");
    for extra in [&[][..], &["--force"][..]] {
        let o = dir.railsweep(&run_args("OUT", extra));
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("npy/analysis.ipynb"), "{}", stderr(&o));
        assert_eq!(dir.read("OUT/npy/analysis.ipynb"), "{}");
    }
    std::fs::remove_file(dir.join("OUT/npy/analysis.ipynb")).unwrap();
    ok_in(&dir, &run_args("OUT", &["--force"]));
}

/// The same inside `npy/wheels/` (a `curving` result's per-wheel arrays): railsweep's
/// own folder, so `--force` replaces the result, until a file of the user's is in it.
#[test]
fn user_file_inside_the_wheels_folder_is_never_replaced() {
    let dir = Dir::new();
    dir.write(
        "sweep.toml",
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/curving-dcw-clutch.toml"),
        )
        .unwrap(),
    );
    ok_in(&dir, &run_args("OUT", &["-q"]));
    assert!(dir.join("OUT/wheels.csv").is_file());
    ok_in(&dir, &run_args("OUT", &["--force", "-q"]));
    dir.write("OUT/npy/wheels/mine.npy", "x");
    for extra in [&[][..], &["--force"][..]] {
        let o = dir.railsweep(&run_args("OUT", extra));
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("npy/wheels/mine.npy"), "{}", stderr(&o));
        assert_eq!(dir.read("OUT/npy/wheels/mine.npy"), "x");
    }
}

/// A user's file in `maps/` (say a hand-edited copy of a map) blocks a rerun, `--force`
/// included; railsweep's own maps, `render`'s new ones among them, do not.
#[test]
fn user_file_inside_the_maps_folder_is_never_replaced() {
    let dir = Dir::new();
    dir.write("sweep.toml", crate::cli::TINY_SWEEP);
    ok_in(&dir, &run_args("OUT", &["-q"]));
    ok_in(
        &dir,
        &["render", "OUT", "--metric", "rms_y", "--backend", "cpu"],
    );
    ok_in(&dir, &run_args("OUT", &["--force", "-q"]));
    for mine in ["maps/mine.png", "maps/01-peak_y-edited.pdf"] {
        dir.write(&format!("OUT/{mine}"), "x");
        for extra in [&[][..], &["--force"][..]] {
            let o = dir.railsweep(&run_args("OUT", extra));
            assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
            assert!(stderr(&o).contains(mine), "{}", stderr(&o));
            assert_eq!(dir.read(&format!("OUT/{mine}")), "x");
        }
        std::fs::remove_file(dir.join(&format!("OUT/{mine}"))).unwrap();
    }
}

#[test]
fn dot_dotdot_root_home_and_results_are_refused() {
    // Each by its own rule (an empty working folder, so that "not empty" cannot be why).
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("g", 3, 2, "120 km/h"));
    for sub in ["work", "home", "work/results"] {
        std::fs::create_dir(dir.join(sub)).unwrap();
    }
    let work = dir.join("work");
    let home = dir.join("home");
    let sweep = dir.join("sweep.toml");
    let cases = [
        (".", "the working folder or one of its parents"),
        ("./", "the working folder or one of its parents"),
        ("..", "the working folder or one of its parents"),
        ("/", "the file system root"),
        ("results", "the results folder itself"),
        ("results/..", "the working folder or one of its parents"),
        (home.to_str().unwrap(), "your home folder"),
        (
            dir.path.to_str().unwrap(),
            "the working folder or one of its parents",
        ),
    ];
    let before = dir.entries("work");
    for (out, why) in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_railsweep"))
            .args([
                "run",
                sweep.to_str().unwrap(),
                "--backend",
                "cpu",
                "--force",
                "--out",
                out,
            ])
            .current_dir(&work)
            .env("HOME", &home)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "--out {out}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(why),
            "--out {out}: expected {why:?}: {}",
            stderr(&o)
        );
    }
    // A folder holding the sweep file (not a parent of the working folder).
    std::fs::create_dir(dir.join("sweeps")).unwrap();
    dir.write("sweeps/s.toml", &grid("g", 3, 2, "120 km/h"));
    let held = dir.join("sweeps");
    let o = Command::new(env!("CARGO_BIN_EXE_railsweep"))
        .args([
            "run",
            held.join("s.toml").to_str().unwrap(),
            "--backend",
            "cpu",
            "--force",
            "--out",
            held.to_str().unwrap(),
        ])
        .current_dir(&work)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("holds the sweep file"),
        "{}",
        stderr(&o)
    );
    assert_eq!(dir.entries("sweeps").len(), 1);
    assert_eq!(dir.entries("work"), before, "nothing written or removed");
    assert!(dir.entries("home").is_empty() && dir.entries("work/results").is_empty());
}

#[test]
fn result_of_another_sweep_is_refused_unless_forced() {
    // Two sweep files with the same name collide in results/NAME: the second is refused
    // (the first result survives), and replaces it only with --force.
    let dir = Dir::new();
    dir.write("a.toml", &grid("same", 3, 2, "120 km/h"));
    dir.write("b.toml", &grid("same", 2, 2, "120 km/h"));
    ok_in(&dir, &["run", "a.toml", "--backend", "cpu"]);
    let o = dir.railsweep(&["run", "b.toml", "--backend", "cpu"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another sweep"), "{}", stderr(&o));
    assert_eq!(dir.json("results/same/manifest.json")["variants"], 6);
    ok_in(&dir, &["run", "b.toml", "--backend", "cpu", "--force"]);
    assert_eq!(dir.json("results/same/manifest.json")["variants"], 4);
}

#[test]
fn result_folder_with_an_added_file_is_refused_even_with_force() {
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("g", 3, 2, "120 km/h"));
    ok_in(&dir, &run_args("OUT", &[]));
    dir.write("OUT/notes.txt", "mine");
    for extra in [&[][..], &["--force"][..]] {
        let o = dir.railsweep(&run_args("OUT", extra));
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("notes.txt"), "{}", stderr(&o));
    }
    assert_eq!(dir.read("OUT/notes.txt"), "mine");
    assert!(
        dir.join("OUT/variants.csv").is_file(),
        "the result is intact"
    );
}

// ------------------------------------------------------------ interruption and resume

#[test]
fn kill_9_mid_run_then_resume_gives_byte_identical_files() {
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("long", LONG.0, LONG.1, LONG.2));
    reference(&dir);
    let mut child = spawn(&dir, &run_args("OUT", &["--batch", LONG_BATCH]));
    wait_until(Duration::from_secs(120), "3 finished batches", || {
        batches_done(&dir, "OUT") >= 3
    });
    kill(&child, libc::SIGKILL);
    let _ = child.wait();
    let done = batches_done(&dir, "OUT");
    assert!(
        !dir.join("OUT").exists(),
        "nothing published by the killed run"
    );
    let m = dir.json(".OUT.partial/result/manifest.json");
    assert_eq!(m["complete"], false, "{m}");
    assert!((3..32).contains(&done), "{done} batches");
    // Without --resume the stale partial result is reported, not overwritten.
    let o = dir.railsweep(&run_args("OUT", &["--batch", LONG_BATCH]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--resume") && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        batches_done(&dir, "OUT"),
        done,
        "the partial result is untouched"
    );
    // A kill can land while a batch's rows are being written: simulate the torn row
    // (resume truncates the file to the checkpoint's length).
    {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(dir.join(".OUT.partial/result/variants.csv"))
            .unwrap();
        f.write_all(b"999999,0.123,4567,decay").unwrap();
    }
    // A resume with other settings is refused.
    let o = dir.railsweep(&run_args("OUT", &["--batch", "64", "--resume"]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let out = ok_in(&dir, &run_args("OUT", &["--batch", LONG_BATCH, "--resume"]));
    assert!(
        out.contains(&format!("resuming at batch {}", done + 1)),
        "{out}"
    );
    same_bytes(&dir, "REF", "OUT");
    assert_eq!(dir.json("OUT/manifest.json")["complete"], true);
    assert!(!dir.join(".OUT.partial").exists(), "work folder removed");
    // Resuming a complete result does nothing.
    let out = ok_in(&dir, &run_args("OUT", &["--batch", LONG_BATCH, "--resume"]));
    assert!(out.contains("complete already"), "{out}");
}

#[test]
fn ctrl_c_stops_at_a_batch_boundary_and_says_how_to_resume() {
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("long", LONG.0, LONG.1, LONG.2));
    reference(&dir);
    let child = spawn(&dir, &run_args("OUT", &["--batch", LONG_BATCH]));
    wait_until(Duration::from_secs(120), "2 finished batches", || {
        batches_done(&dir, "OUT") >= 2
    });
    kill(&child, libc::SIGINT);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("Ctrl-C") && err.contains("--resume"), "{err}");
    let m = dir.json(".OUT.partial/result/manifest.json");
    assert_eq!(m["complete"], false);
    let done = m["batches_done"].as_u64().unwrap();
    assert!(
        err.contains(&format!("after {done} of 32 batches")),
        "{err}"
    );
    ok_in(&dir, &run_args("OUT", &["--batch", LONG_BATCH, "--resume"]));
    same_bytes(&dir, "REF", "OUT");
}

#[test]
fn force_discards_a_partial_result_and_starts_afresh() {
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("long", LONG.0, LONG.1, LONG.2));
    let mut child = spawn(&dir, &run_args("OUT", &["--batch", LONG_BATCH]));
    wait_until(Duration::from_secs(120), "a finished batch", || {
        batches_done(&dir, "OUT") >= 1
    });
    kill(&child, libc::SIGKILL);
    let _ = child.wait();
    let o = dir.railsweep(&run_args("OUT", &["--batch", LONG_BATCH, "--force"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("discarded"), "{}", stderr(&o));
    assert_eq!(dir.json("OUT/manifest.json")["batches_done"], 32);
}

/// Regression: a partial result whose manifest cannot be read was refused with "remove
/// it yourself or pass --force", and --force was refused the same way. It is refused
/// without --force (exit 2, its files untouched) and discarded with it.
#[test]
fn force_discards_a_partial_result_whose_manifest_cannot_be_read() {
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("g", 3, 2, "120 km/h"));
    std::fs::create_dir_all(dir.join(".OUT.partial/result")).unwrap();
    dir.write(".OUT.partial/result/manifest.json", "{}");
    dir.write(".OUT.partial/result/variants.csv", "index\n");
    let o = dir.railsweep(&run_args("OUT", &[]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("unreadable manifest"), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(dir.read(".OUT.partial/result/manifest.json"), "{}");
    let o = dir.railsweep(&run_args("OUT", &["--force"]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("--force: removed"), "{}", stderr(&o));
    assert_eq!(dir.json("OUT/manifest.json")["complete"], true);
}

#[test]
fn concurrent_runs_into_one_folder_one_refused_the_other_complete() {
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("long", LONG.0, LONG.1, LONG.2));
    let first = spawn(&dir, &run_args("OUT", &["--batch", LONG_BATCH]));
    let pid = first.id();
    wait_until(Duration::from_secs(60), "the first run's lock", || {
        std::fs::read_to_string(dir.join(".OUT.partial/lock"))
            .is_ok_and(|t| t.trim() == pid.to_string())
    });
    let o = dir.railsweep(&run_args("OUT", &["--batch", LONG_BATCH]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("PID {pid}")), "{}", stderr(&o));
    let o = first.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let m = dir.json("OUT/manifest.json");
    assert_eq!(
        (m["complete"].as_bool(), m["variants"].as_u64()),
        (Some(true), Some(1024))
    );
    assert_eq!(dir.read("OUT/variants.csv").lines().count(), 1025);
}

// ------------------------------------------------------------ validated before work

#[test]
fn too_short_a_run_is_refused() {
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("g", 3, 2, "120 km/h"));
    dir.assert_usage_error(
        &run_args("OUT", &["--steps", "200"]),
        "OUT",
        &["--steps 200", "too short to judge stability", "--steps"],
    );
    let short = grid("g", 3, 2, "120 km/h").replace(
        "speed = \"120 km/h\"\n",
        "speed = \"120 km/h\"\nduration = \"1 s\"\n",
    );
    dir.write("sweep.toml", &short);
    dir.assert_usage_error(
        &run_args("OUT", &[]),
        "OUT",
        &["scenario.duration = 1 s", "too short", "remove `duration`"],
    );
}

#[test]
fn time_step_above_the_rk4_limit_is_refused_or_recorded_invalid() {
    let dir = Dir::new();
    // The issue's example: a 50 ms step, far above the RK4 limit, next to 0.5 ms.
    let sweep = grid("g", 3, 2, "120 km/h")
        + "[[axis]]\nkey = \"solver.time_step\"\nvalues = [\"0.5 ms\", \"50 ms\"]\n";
    dir.write("sweep.toml", &sweep);
    dir.assert_usage_error(
        &run_args("OUT", &[]),
        "OUT",
        &[
            "6 of 12 variants are not valid runs",
            "solver.time_step = ",
            "RK4 stability limit",
            "--skip-invalid",
        ],
    );
    ok_in(&dir, &run_args("OUT", &["--skip-invalid"]));
    let csv = dir.read("OUT/variants.csv");
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let status = header.iter().position(|h| h.starts_with("status")).unwrap();
    let mut invalid = 0;
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f[3] == "0.05" {
            invalid += 1;
            assert_eq!(f[status], "invalid", "{line}");
            assert_eq!(f[status + 1], "time_step_above_rk4_limit", "{line}");
            assert!(
                f[status + 2..].iter().all(|c| c.is_empty()),
                "empty metrics: {line}"
            );
        } else {
            assert_ne!(f[status], "invalid", "{line}");
        }
    }
    assert_eq!(invalid, 6);
    assert_eq!(dir.json("OUT/manifest.json")["status_counts"]["invalid"], 6);
}

#[test]
fn disturbance_beyond_the_divergence_bound_is_refused() {
    let dir = Dir::new();
    let sweep = grid("g", 3, 2, "120 km/h").replace(
        "speed = \"120 km/h\"\n",
        "speed = \"120 km/h\"\ndisturbance = \"60 mm\"\n",
    );
    dir.write("sweep.toml", &sweep);
    dir.assert_usage_error(
        &run_args("OUT", &[]),
        "OUT",
        &["scenario.disturbance", "solver.max_lateral"],
    );
}

#[test]
fn fast_on_the_cpu_is_refused() {
    let dir = Dir::new();
    dir.write("sweep.toml", &grid("g", 3, 2, "120 km/h"));
    dir.assert_usage_error(&run_args("OUT", &["--fast"]), "OUT", &["--fast", "cpu"]);
}

// ------------------------------------------------------------ no invented numbers

/// `variants.csv` as (header, rows of cells).
fn csv(dir: &Dir, out: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let text = dir.read(&format!("{out}/variants.csv"));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// `sweeps/quickstart.toml` run on the CPU back end into `OUT` of a fresh folder.
pub(crate) fn quickstart_on_cpu() -> (Dir, std::path::PathBuf) {
    let sweep = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/quickstart.toml");
    let dir = Dir::new();
    let s = sweep.to_str().unwrap();
    ok_in(&dir, &["run", s, "--backend", "cpu", "--out", "OUT"]);
    (dir, sweep)
}

#[test]
fn quickstart_rows_are_what_the_library_computes_and_diverged_ones_are_empty() {
    // Every row of variants.csv against an independent in-process computation of the
    // same variant (scalar reference path, verdict, cells), and no diverged variant
    // with a metric.
    use railsweep::engine::{integrate_variant, Run};
    use railsweep::physics::Vehicle;
    use railsweep::verdict;
    let (dir, sweep_path) = quickstart_on_cpu();
    let (header, rows) = csv(&dir, "OUT");
    let sweep = railsweep::sweep::Sweep::load(&sweep_path).unwrap();
    let m = dir.json("OUT/manifest.json");
    let steps = m["scenario"]["steps"].as_u64().unwrap() as u32;
    let run = Run::new(steps, sweep.scenario.threshold, sweep.scenario.disturbance);
    let status = header.iter().position(|h| h.starts_with("status")).unwrap();
    let mut diverged = 0;
    for (i, row) in rows.iter().enumerate() {
        let p = sweep.variant(i as u64);
        let v = Vehicle::<f32>::from_params(&p).unwrap();
        let r = integrate_variant(&v, &run);
        let j = verdict::judge_variant(&r, &run, &p, sweep.scenario.growth_tolerance);
        let cells: Vec<String> = railsweep::scenario::stability_at_speed::cells(
            &r,
            &j,
            &run,
            v.config,
            p.get(railsweep::params::P::TimeStep),
            &p,
        )
        .iter()
        .map(|c| c.csv())
        .collect();
        assert_eq!(&row[status..], &cells[..], "row {i}");
        if row[status] == "diverged" {
            diverged += 1;
            // The measured metrics: every column after status, reason and unstable but
            // the parameters' own (equivalent_conicity).
            let lam = header
                .iter()
                .position(|h| h.starts_with("equivalent_conicity"))
                .unwrap();
            let metrics: Vec<&String> = row
                .iter()
                .enumerate()
                .filter(|&(k, _)| k >= status + 3 && k != lam)
                .map(|(_, c)| c)
                .collect();
            let at = header
                .iter()
                .position(|h| h.starts_with("diverged_at"))
                .unwrap();
            assert!(row[at].parse::<f64>().unwrap() > 0.0, "row {i}");
            assert_eq!(
                metrics.iter().filter(|c| !c.is_empty()).count(),
                1,
                "row {i}: a diverged variant has only diverged_at: {row:?}"
            );
            assert_eq!(
                row[lam].parse::<f64>().unwrap(),
                p.get(railsweep::params::P::Conicity),
                "row {i}: the cone's conicity"
            );
        }
    }
    assert!(diverged > 0, "the quickstart has diverged variants");
    assert_eq!(m["status_counts"]["diverged"], diverged);
}

#[test]
fn maps_draw_the_csv_values() {
    use railsweep::render::heatmap::DIVERGED_COLOR;
    use railsweep::render::{HeatAxis, Heatmap};
    let (dir, _) = quickstart_on_cpu();
    let maps = crate::cli::assert_maps(&dir.join("OUT"));
    let first = maps
        .iter()
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_str()
                .unwrap()
                .starts_with("01-peak_y")
        })
        .expect("the first map is peak_y");
    let (header, rows) = csv(&dir, "OUT");
    let peak = header.iter().position(|h| h.starts_with("peak_y")).unwrap();
    let status = header.iter().position(|h| h.starts_with("status")).unwrap();
    // Row-major index = ix * 16 + iy (last axis fastest); the map is values[iy * nx + ix].
    let mut values = vec![f64::NAN; 256];
    let mut flags = vec![0u8; 256];
    for (i, r) in rows.iter().enumerate() {
        let (ix, iy) = (i / 16, i % 16);
        values[iy * 16 + ix] = r[peak].parse::<f64>().map_or(f64::NAN, |v| v * 1e3);
        flags[iy * 16 + ix] = (r[status] == "diverged") as u8;
    }
    let mut expect = Heatmap::new(
        HeatAxis::new("", vec![0.0; 16]),
        HeatAxis::new("", vec![0.0; 16]),
        values,
    );
    expect.flags = flags;
    let cells = expect.cells_rgba();
    // Decode the PNG and collect its colours.
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(first).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), railsweep::map::DEFAULT_SIZE);
    let px = info.color_type.samples();
    let colours: std::collections::HashSet<[u8; 3]> = buf[..info.buffer_size()]
        .chunks(px)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    for (k, c) in cells.chunks(4).enumerate() {
        assert!(
            colours.contains(&[c[0], c[1], c[2]]),
            "cell {k}'s colour {c:?} is not in {}",
            first.display()
        );
    }
    let d = DIVERGED_COLOR;
    assert!(
        colours.contains(&[d[0], d[1], d[2]]),
        "diverged cells drawn"
    );
    // The text chunks name the run.
    let text = railsweep::map::png_text(first).unwrap();
    let get = |k: &str| {
        text.iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| panic!("no {k} chunk in {text:?}"))
    };
    let m = dir.json("OUT/manifest.json");
    assert_eq!(get("railsweep.sweep"), "quickstart");
    assert_eq!(
        get("railsweep.sweep_sha256"),
        m["sweep_sha256"].as_str().unwrap()
    );
    assert_eq!(
        get("railsweep.fingerprint"),
        m["fingerprint"].as_str().unwrap()
    );
    assert_eq!(get("railsweep.metric"), "peak_y [m]");
    // Drawn and computed by this build (`render` on another names both).
    for k in ["Software", "railsweep.computed_by"] {
        assert!(
            get(k).contains(m["commit"].as_str().unwrap()),
            "{k}: {text:?}"
        );
        let modified = m["commit_dirty"].as_str() == Some("true");
        assert_eq!(get(k).contains(", modified"), modified, "{k}: {text:?}");
    }
    assert!(
        get("Source").starts_with("railsweep back end cpu"),
        "{text:?}"
    );
    assert!(get("railsweep.fixed").starts_with("preset "), "{text:?}");
}

// ------------------------------------------------------------ the manifest

#[test]
fn manifest_reproduces_the_run() {
    let dir = Dir::new();
    let text = grid("g", 3, 2, "120 km/h");
    dir.write("sweep.toml", &text);
    ok_in(&dir, &run_args("OUT", &["--batch", "4"]));
    let m = dir.json("OUT/manifest.json");
    assert_eq!(m["railsweep"], env!("CARGO_PKG_VERSION"));
    assert!(
        m["commit"]
            .as_str()
            .is_some_and(|c| c.len() == 40 || c == "unknown"),
        "{m}"
    );
    assert_eq!(m["sweep_text"], text);
    use sha2::Digest;
    let sha: String = sha2::Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(m["sweep_sha256"], sha);
    let cl: Vec<&str> = m["run"]["command_line"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(&cl[1..], &run_args("OUT", &["--batch", "4"])[..]);
    assert_eq!(m["parameters"]["vehicle"]["value"], "bogie");
    assert_eq!(m["parameters"]["wheel.radius"]["unit"], "m");
    assert!(m["parameters"]["wheel.radius"]["value"].is_f64());
    assert_eq!(
        (m["batches"].as_u64(), m["batches_done"].as_u64()),
        (Some(2), Some(2))
    );
    assert_eq!(m["complete"], true);
    for k in ["started", "finished", "backend", "sweep_file"] {
        assert!(
            m["run"][k].as_str().is_some_and(|s| !s.is_empty()),
            "{k}: {m}"
        );
    }
    assert!(m["run"]["pid"].is_u64() && m["run"]["integration_seconds"].is_f64());
    assert!(stdout(&dir.railsweep(&["presets"])).contains("cho-kwak-2012"));
}

/// The sweep file in `dir` run on the CPU with `--batch batch` into `REF`, then again
/// into `OUT` killed with SIGKILL after at least 3 checkpoints (of `total`), nothing
/// published; a torn row appended to each of the partial result's files `torn` (a kill
/// can land while a batch's rows are written: resume truncates each to the checkpoint's
/// length); resumed from the next batch, it gives `REF`'s files byte for byte (the
/// manifest outside `"run"`).
fn kill_9_then_resume_gives_the_same_bytes(dir: &Dir, batch: &str, total: u64, torn: &[&str]) {
    ok_in(dir, &run_args("REF", &["--batch", batch, "-q"]));
    let mut child = spawn(dir, &run_args("OUT", &["--batch", batch, "-q"]));
    wait_until(Duration::from_secs(120), "3 finished batches", || {
        batches_done(dir, "OUT") >= 3
    });
    kill(&child, libc::SIGKILL);
    let _ = child.wait();
    let done = batches_done(dir, "OUT");
    assert!(
        (3..total).contains(&done),
        "{done} batches: kill it earlier"
    );
    assert!(
        !dir.join("OUT").exists(),
        "nothing published by the killed run"
    );
    for f in torn {
        use std::io::Write;
        let mut w = std::fs::OpenOptions::new()
            .append(true)
            .open(dir.join(&format!(".OUT.partial/result/{f}")))
            .unwrap();
        w.write_all(b"999999,0.123,4567,torn").unwrap();
    }
    let out = ok_in(dir, &run_args("OUT", &["--batch", batch, "--resume"]));
    assert!(
        out.contains(&format!("resuming at batch {}", done + 1)),
        "{out}"
    );
    crate::shards::assert_same_result(dir, "REF", "OUT");
}

/// The text of the shipped sweep `name` (in `sweeps/`).
fn shipped(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("sweeps")
            .join(name),
    )
    .unwrap()
}

/// A `linear_stability` run (the CPU eigenvalue path, not the engine) over a sampled
/// design of 64 checkpoints, killed and resumed, gives the uninterrupted run's files
/// (the arrays and the axis values per point included).
#[test]
fn kill_9_mid_sampled_linear_stability_run_then_resume_gives_the_same_bytes() {
    let dir = Dir::new();
    let sweep = shipped("sobol-bogie-design.toml").replace("n = 1024 ", "n = 16384 ");
    assert!(sweep.contains("n = 16384"));
    dir.write("sweep.toml", &sweep);
    kill_9_then_resume_gives_the_same_bytes(&dir, "256", 64, &["variants.csv"]);
}

/// A `critical_speed` ramp run (two runs per variant in one engine batch) of 16
/// checkpoints, killed and resumed.
#[test]
fn kill_9_mid_critical_speed_ramp_run_then_resume_gives_the_same_bytes() {
    let dir = Dir::new();
    dir.write("sweep.toml", &shipped("critical-speed-ramp-dcw.toml"));
    kill_9_then_resume_gives_the_same_bytes(&dir, "1", 16, &["variants.csv"]);
}

/// A `critical_speed` bisection run (each batch its rounds of fixed-speed runs, the
/// growth verdict at each speed) of 15 checkpoints, killed and resumed.
#[test]
fn kill_9_mid_critical_speed_bisection_run_then_resume_gives_the_same_bytes() {
    let dir = Dir::new();
    dir.write("sweep.toml", &shipped("critical-speed-bogie.toml"));
    kill_9_then_resume_gives_the_same_bytes(&dir, "1", 15, &["variants.csv"]);
}

/// A `curving` run of 25 checkpoints, killed and resumed: `wheels.csv`, written beside
/// `variants.csv` batch by batch, is continued from its own checkpointed length (a
/// torn row in each file dropped) and its arrays are the uninterrupted run's. 40 s a
/// variant (the 110 m of curve and transitions at 20 km/h take 20 s; 150 s made this
/// the suite's longest test, 81 s): the killer, polling the checkpoint, still has 22
/// batches of margin.
#[test]
fn kill_9_mid_curving_run_then_resume_gives_the_same_bytes_of_both_csv_files() {
    let dir = Dir::new();
    let sweep = shipped("curving-dcw-clutch.toml").replace(
        "speed = \"20 km/h\"\n",
        "speed = \"20 km/h\"\nduration = \"40 s\"\n",
    );
    assert!(sweep.contains("duration = \"40 s\""));
    dir.write("sweep.toml", &sweep);
    kill_9_then_resume_gives_the_same_bytes(&dir, "1", 25, &["variants.csv", "wheels.csv"]);
    assert!(dir.join("OUT/npy/wheels/tgamma.npy").is_file());
}

/// Regression (a DCW hunting in bursts was called decaying when its last window fell in
/// a lull): variants of `dcw-conicity-vs-clutch`'s slice at clutch damping
/// 1 kN·m·s/rad (Wu's DCW bogie, no slip torque, 120 km/h), each judged at the slice's
/// default length (10.4 s) and in a run 16 times as long, the independent answer: a
/// variant called decaying at the default length must have settled below 0.1 µm by
/// then, and one still hunting then must not have been called decaying. Judged on the
/// last two pairs of windows (the rule until 2026-12-25), all 18 were called decaying at
/// the default length, and 13 of them hunt at 2 to 15 mm in the long run
/// (docs/reliability.md, "Irregular oscillations").
#[test]
fn regression_a_dcw_hunting_in_bursts_is_not_called_decaying() {
    use railsweep::engine::{cpu::CpuBackend, Backend, Run};
    use railsweep::params::P;
    use railsweep::physics::Vehicle;
    use railsweep::verdict::{self, Status};
    // The slice's grid: conicity 0.05 to 0.4 by stick torque 0 to 2 kN·m, 32 × 32.
    let variants = [
        23, 36, 52, 53, 54, 124, 190, 213, 424, 443, 479, 682, 830, 32, 321, 353, 417, 576,
    ];
    let ps: Vec<_> = variants
        .iter()
        .map(|&i| {
            let mut p = railsweep::presets::params("wu-dcw-2014").unwrap();
            for (k, v) in [
                ("wheelset.kind", "dcw"),
                ("clutch.stiffness", "60 kN*m/rad"),
                ("track.radius", "0"),
                ("clutch.slip_torque", "0"),
                ("clutch.damping", "1 kN*m*s/rad"),
                ("speed", "120 km/h"),
            ] {
                p.set_text(k, v).unwrap();
            }
            p.set(P::Conicity, 0.05 + (i / 32) as f64 * 0.35 / 31.0)
                .unwrap();
            p.set(P::ClutchStickTorque, (i % 32) as f64 * 2000.0 / 31.0)
                .unwrap();
            p
        })
        .collect();
    let vehicles: Vec<_> = ps
        .iter()
        .map(|p| Vehicle::<f32>::from_params(p).unwrap())
        .collect();
    let dt = ps[0].get(P::TimeStep);
    let judged = |steps: u32| {
        let run = Run::new(steps, 0.003, 0.005);
        let res = CpuBackend::default()
            .run(&vehicles, &run, &mut |_| {})
            .unwrap();
        res.iter()
            .map(|r| verdict::judge(r, &run, dt, 0.01, 0.0))
            .collect::<Vec<_>>()
    };
    // The length `run` derives for the whole slice (its manifest's `steps`: the longest
    // `verdict::min_duration` over the 1,024 variants, 10.4 s at 0.1 ms).
    let default_steps = 104_017;
    let (short, long) = (judged(default_steps), judged(16 * default_steps));
    let (mut settled, mut hunting) = (0, 0);
    for ((i, s), l) in variants.iter().zip(&short).zip(&long) {
        println!(
            "variant {i}: {} at 10.4 s (amplitude {:.3e} m), {} at 166.4 s (amplitude {:.3e} m)",
            s.status.name(),
            s.amplitude.unwrap_or(f64::NAN),
            l.status.name(),
            l.amplitude.unwrap_or(f64::NAN)
        );
        let settles = l.amplitude.is_some_and(|a| a < verdict::AMPLITUDE_FLOOR);
        if s.status == Status::Decaying {
            assert!(settles, "variant {i}: decaying at 10.4 s, {l:?} at 166.4 s");
        }
        if settles {
            settled += 1;
        } else if l.status == Status::LimitCycle {
            hunting += 1;
            assert_ne!(s.status, Status::Decaying, "variant {i}");
        }
    }
    assert!(
        settled >= 4 && hunting >= 12,
        "{settled} settle, {hunting} hunt"
    );
}
