//! `run --shard K/N` and `merge`: disjoint slices of a grid, put together into the
//! bytes of one run.

use crate::cli::{ok_in, stderr, Dir};
use serde_json::Value;
use std::collections::BTreeSet;
use std::process::Command;

/// A 5 x 3 = 15-variant stability sweep (15 does not divide by 4: uneven shards).
pub(crate) const SWEEP: &str = r#"name = "sharded"
preset = "cho-kwak-2012"

[set]
"vehicle" = "bogie"

[scenario]
kind = "stability_at_speed"
speed = "120 km/h"

[[axis]]
key = "wheel.conicity"
from = 0.05
to = 0.4
steps = 5

[[axis]]
key = "primary.kx"
values = ["1 MN/m", "5 MN/m", "20 MN/m"]
"#;

/// Every file of a result folder (relative paths), for comparing two results.
fn files(dir: &std::path::Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(p.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    out
}

/// The result in `a` and the one in `b` are the same bytes, file for file, except the
/// manifest's `"run"` object (the writing process: PID, command line, times).
pub(crate) fn assert_same_result(dir: &Dir, a: &str, b: &str) {
    let (fa, fb) = (files(&dir.join(a)), files(&dir.join(b)));
    assert_eq!(fa, fb, "the two results hold different files");
    for f in &fa {
        let (x, y) = (dir.join(&format!("{a}/{f}")), dir.join(&format!("{b}/{f}")));
        if f == "manifest.json" {
            let mut mx = dir.json(&format!("{a}/{f}"));
            let mut my = dir.json(&format!("{b}/{f}"));
            assert!(mx["run"].is_object() && my["run"].is_object());
            mx.as_object_mut().unwrap().remove("run");
            my.as_object_mut().unwrap().remove("run");
            assert_eq!(mx, my, "the manifests differ outside \"run\"");
        } else if f.starts_with("maps/") || f == "index.html" {
            // They name the back end (the PNG's `Source` chunk, the page's "back end"
            // row), as the manifest's "run" does; everything else is the same.
            let (px, tx) = map_without_back_end(&x);
            let (py, ty) = map_without_back_end(&y);
            assert!(px == py, "{f}: the pictures differ between {a} and {b}");
            assert_eq!(
                tx, ty,
                "{f}: the text differs between {a} and {b} (outside the back end)"
            );
        } else {
            assert!(
                std::fs::read(&x).unwrap() == std::fs::read(&y).unwrap(),
                "{f} differs between {a} and {b}"
            );
        }
    }
}

/// A map's pixels and its text chunks but `Source` (the back end), or `index.html`'s
/// text without its "back end" row.
fn map_without_back_end(path: &std::path::Path) -> (Vec<u8>, Vec<(String, String)>) {
    if path.extension().is_some_and(|e| e == "html") {
        let text: String = std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .filter(|l| !l.contains("<td>back end</td>"))
            .collect::<Vec<_>>()
            .join("\n");
        return (Vec::new(), vec![(String::new(), text)]);
    }
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let text = railsweep::map::png_text(path)
        .unwrap()
        .into_iter()
        .filter(|(k, _)| k != "Source")
        .collect();
    (buf, text)
}

/// Runs `sweep` (a file in `dir`) on the GPU into `gpu_out`, with `extra` arguments,
/// and requires the CPU's result in `cpu_out` byte for byte ([`assert_same_result`]:
/// every file, the manifest outside `"run"`, where the back end is named), its maps
/// drawn by the GPU (a CPU run draws on the CPU, so the pictures compare the two
/// painters as well). Skips (or fails with `RAILSWEEP_REQUIRE_GPU`) without an adapter.
pub(crate) fn assert_gpu_gives_the_cpu_result(
    test: &str,
    dir: &Dir,
    sweep: &str,
    cpu_out: &str,
    gpu_out: &str,
    extra: &[&str],
) {
    crate::backends::with_gpu(test, |_| {
        let mut args = vec!["run", sweep, "--backend", "gpu", "--out", gpu_out, "-q"];
        args.extend_from_slice(extra);
        let text = ok_in(dir, &args);
        // Cells drawn on the GPU; line plots (a numeric axis by choices) on the CPU.
        if dir.join(&format!("{gpu_out}/maps")).exists() {
            assert!(
                text.contains("cells of the maps drawn by the GPU (")
                    || text.contains("line plots and scattered points drawn by the CPU"),
                "{text}"
            );
        }
        assert_same_result(dir, cpu_out, gpu_out);
    });
}

/// Four uneven shards, run in a scrambled order and merged, give the single run's
/// bytes: `variants.csv`, every array, the map and the manifest (outside `"run"`); so
/// do three shards of a `linear_stability` sweep.
#[test]
fn shards_merged_give_the_bytes_of_a_single_run() {
    let dir = Dir::new();
    dir.write("sweep.toml", SWEEP);
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "single"],
    );
    let mut sizes = Vec::new();
    for k in [2, 0, 3, 1] {
        let out = format!("shards/{k}");
        let shard = format!("{k}/4");
        let text = ok_in(
            &dir,
            &[
                "run",
                "sweep.toml",
                "--backend",
                "cpu",
                "--shard",
                &shard,
                "--out",
                &out,
            ],
        );
        assert!(text.contains(&format!("shard {k} of 4")), "{text}");
        let m = dir.json(&format!("{out}/manifest.json"));
        assert_eq!(m["shard"]["index"], k);
        assert_eq!(m["complete"], true);
        let (from, to) = (
            m["shard"]["variants_from"].as_u64().unwrap(),
            m["shard"]["variants_to"].as_u64().unwrap(),
        );
        assert_eq!((from, to), (k * 15 / 4, (k + 1) * 15 / 4));
        let rows = dir.read(&format!("{out}/variants.csv")).lines().count() - 1;
        assert_eq!(rows as u64, to - from);
        assert!(
            !dir.join(&format!("{out}/maps")).exists(),
            "a shard has no maps"
        );
        sizes.push(rows);
    }
    assert_eq!(sizes.iter().sum::<usize>(), 15);
    let text = ok_in(
        &dir,
        &[
            "merge", "shards/3", "shards/1", "shards/0", "shards/2", "--out", "merged",
        ],
    );
    assert!(text.contains("merged 4 shards: 15 variants"), "{text}");
    assert_same_result(&dir, "single", "merged");

    let linear = SWEEP
        .replace("stability_at_speed", "linear_stability")
        .replace("name = \"sharded\"", "name = \"sharded-linear\"");
    dir.write("linear.toml", &linear);
    ok_in(&dir, &["run", "linear.toml", "--out", "lsingle"]);
    for k in 0..3 {
        let (shard, out) = (format!("{k}/3"), format!("lshards/{k}"));
        ok_in(
            &dir,
            &["run", "linear.toml", "--shard", &shard, "--out", &out],
        );
    }
    ok_in(
        &dir,
        &[
            "merge",
            "lshards/0",
            "lshards/1",
            "lshards/2",
            "--out",
            "lmerged",
        ],
    );
    assert_same_result(&dir, "lsingle", "lmerged");

    // A curving sweep: each shard writes its rows of wheels.csv too; the merge joins
    // them and writes the per-wheel arrays.
    let curving = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/curving-dcw-clutch.toml"),
    )
    .unwrap();
    dir.write("curving.toml", &curving);
    ok_in(&dir, &["run", "curving.toml", "--out", "csingle", "-q"]);
    for k in 0..3 {
        let (shard, out) = (format!("{k}/3"), format!("cshards/{k}"));
        ok_in(
            &dir,
            &[
                "run",
                "curving.toml",
                "--shard",
                &shard,
                "--out",
                &out,
                "-q",
            ],
        );
        let rows = dir.read(&format!("{out}/wheels.csv")).lines().count() - 1;
        assert_eq!(
            rows,
            dir.read(&format!("{out}/variants.csv")).lines().count() - 1
        );
        assert!(
            !dir.join(&format!("{out}/npy")).exists(),
            "a shard has no arrays"
        );
    }
    ok_in(
        &dir,
        &[
            "merge",
            "cshards/2",
            "cshards/0",
            "cshards/1",
            "--out",
            "cmerged",
        ],
    );
    assert!(dir
        .join("cmerged/npy/wheels/contact_position.npy")
        .is_file());
    assert_same_result(&dir, "csingle", "cmerged");
}

fn exit_2_naming(dir: &Dir, args: &[&str], needles: &[&str]) {
    let o = dir.railsweep(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "railsweep {args:?}:\n{err}");
    for n in needles {
        assert!(err.contains(n), "railsweep {args:?}: no {n:?} in:\n{err}");
    }
}

/// `merge` refuses a set of shards that is not one complete sweep, naming what is
/// wrong, and writes nothing.
#[test]
fn merge_refuses_missing_duplicate_mixed_and_incomplete_shards() {
    let dir = Dir::new();
    dir.write("sweep.toml", SWEEP);
    dir.write(
        "other.toml",
        &SWEEP.replace("speed = \"120 km/h\"", "speed = \"100 km/h\""),
    );
    for k in 0..4 {
        let (shard, out) = (format!("{k}/4"), format!("s{k}"));
        ok_in(
            &dir,
            &[
                "run",
                "sweep.toml",
                "--backend",
                "cpu",
                "--shard",
                &shard,
                "--out",
                &out,
            ],
        );
    }
    ok_in(
        &dir,
        &[
            "run",
            "other.toml",
            "--backend",
            "cpu",
            "--shard",
            "1/4",
            "--out",
            "o1",
        ],
    );
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "whole"],
    );
    exit_2_naming(
        &dir,
        &["merge", "s0", "s2", "s3", "--out", "m"],
        &["missing", "index 1"],
    );
    exit_2_naming(
        &dir,
        &["merge", "s0", "s1", "s1", "s2", "s3", "--out", "m"],
        &["both shard 1 of 4"],
    );
    exit_2_naming(
        &dir,
        &["merge", "s0", "o1", "s2", "s3", "--out", "m"],
        &["o1", "different runs", "sweep_fingerprint"],
    );
    exit_2_naming(
        &dir,
        &["merge", "whole", "s1", "--out", "m"],
        &["whole", "not a shard"],
    );
    exit_2_naming(
        &dir,
        &["merge", "nowhere", "--out", "m"],
        &["nowhere", "not a railsweep result"],
    );
    // A shard whose run did not finish (its manifest says so).
    let mut m: Value = dir.json("s2/manifest.json");
    m["complete"] = Value::Bool(false);
    dir.write(
        "s2/manifest.json",
        &serde_json::to_string_pretty(&m).unwrap(),
    );
    exit_2_naming(
        &dir,
        &["merge", "s0", "s1", "s2", "s3", "--out", "m"],
        &[
            "s2",
            "shard 2 of 4 is not complete",
            "--shard 2/4",
            "--resume",
        ],
    );
    assert!(!dir.join("m").exists(), "nothing written");
    assert!(!dir.join(".m.partial").exists(), "no work folder left");
}

/// `--shard` takes K/N with 0 <= K < N <= the variant count, or `auto` from the Slurm
/// job array's environment.
#[test]
fn shard_arguments_are_checked_and_auto_reads_slurm() {
    let dir = Dir::new();
    dir.write("sweep.toml", SWEEP);
    for (bad, needle) in [
        ("4/4", "0 <= K < N"),
        ("1", "expected K/N"),
        ("a/b", "is not a slice"),
        ("0/16", "16 shards for 15 variants"),
    ] {
        dir.assert_usage_error(
            &[
                "run",
                "sweep.toml",
                "--backend",
                "cpu",
                "--shard",
                bad,
                "--out",
                "x",
            ],
            "x",
            &[needle],
        );
    }
    let run_auto = |env: &[(&str, &str)]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_railsweep"));
        c.args([
            "run",
            "sweep.toml",
            "--backend",
            "cpu",
            "--shard",
            "auto",
            "--out",
            "auto",
        ])
        .current_dir(&dir.path)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT");
        for (k, v) in env {
            c.env(k, v);
        }
        c.output().unwrap()
    };
    let o = run_auto(&[("SLURM_ARRAY_TASK_ID", "2")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("SLURM_ARRAY_TASK_COUNT is not set"),
        "{}",
        stderr(&o)
    );
    let o = run_auto(&[
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m = dir.json("auto/manifest.json");
    assert_eq!(
        (m["shard"]["index"].as_u64(), m["shard"]["count"].as_u64()),
        (Some(2), Some(3))
    );
    assert_eq!(m["shard"]["variants_from"], 10);
}

/// Progress goes to stderr as lines when stderr is not a terminal (here every batch,
/// with `RAILSWEEP_PROGRESS_SECONDS=0`), never into the result; `--quiet` silences it.
#[test]
fn progress_lines_on_stderr_and_quiet_silences_them() {
    let dir = Dir::new();
    dir.write("sweep.toml", SWEEP);
    let run = |extra: &[&str], out: &str| {
        Command::new(env!("CARGO_BIN_EXE_railsweep"))
            .args([
                "run",
                "sweep.toml",
                "--backend",
                "cpu",
                "--batch",
                "4",
                "--out",
                out,
            ])
            .args(extra)
            .current_dir(&dir.path)
            .env("RAILSWEEP_PROGRESS_SECONDS", "0")
            .output()
            .unwrap()
    };
    let o = run(&[], "loud");
    assert!(o.status.success());
    let err = stderr(&o);
    assert!(err.contains("progress: 100.0 % of"), "{err}");
    assert!(
        err.lines().filter(|l| l.starts_with("progress:")).count() >= 3,
        "{err}"
    );
    let o = run(&["--quiet"], "quiet");
    assert!(o.status.success());
    assert!(!stderr(&o).contains("progress"), "{}", stderr(&o));
    assert_eq!(
        dir.read("loud/variants.csv"),
        dir.read("quiet/variants.csv")
    );
}
