//! `railsweep slurm` without a Slurm: the scripts it writes are bash, so running each
//! array task's script by hand (with the `SLURM_ARRAY_TASK_ID` Slurm would set) and then
//! the merge script must give the single run's bytes. `scripts/test-slurm.sh` runs the
//! same scripts under a real Slurm (docs/cluster.md); `run --dry-run` is here too.

use crate::cli::{ok_in, stdout, Dir};
use crate::shards::{assert_same_result, SWEEP};
use std::process::Command;

/// Runs the job script `script` (relative to `dir`) with bash and `env`, asserting
/// success; returns stdout and stderr.
fn bash(dir: &Dir, script: &str, env: &[(&str, &str)]) -> String {
    let o = Command::new("bash")
        .arg(dir.join(script))
        .envs(env.iter().copied())
        .env_remove("SLURM_CPUS_PER_TASK")
        .current_dir(&dir.path)
        .output()
        .expect("starting bash");
    let text = format!("{}{}", stdout(&o), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "bash {script} failed:\n{text}");
    text
}

/// The array's scripts, run task by task in a scrambled order and then merged, give
/// the bytes of one `railsweep run`; a task run again (as Slurm's requeue does) finds
/// its shard complete and changes nothing.
#[test]
fn slurm_scripts_run_by_hand_give_the_bytes_of_a_single_run() {
    let dir = Dir::new();
    dir.write("sweep.toml", SWEEP);
    ok_in(
        &dir,
        &[
            "run",
            "sweep.toml",
            "--backend",
            "cpu",
            "--out",
            "single",
            "-q",
        ],
    );
    let text = ok_in(
        &dir,
        &[
            "slurm",
            "sweep.toml",
            "--shards",
            "3",
            "--out",
            "cl",
            "--partition",
            "short",
            "--time",
            "00:30:00",
            "--cpus-per-task",
            "2",
        ],
    );
    assert!(text.contains("15 variants in 3 tasks"), "{text}");
    assert!(
        text.contains("sbatch --dependency=afterok:$array"),
        "{text}"
    );
    let sweep = dir.read("cl/slurm/sweep.sbatch");
    for needle in [
        "#SBATCH --array=0-2\n",
        "#SBATCH --requeue\n",
        "#SBATCH --partition=short\n",
        "#SBATCH --time=00:30:00\n",
        "#SBATCH --cpus-per-task=2\n",
        "--shard \"$k/3\"",
        "--resume --backend cpu --batch 65536",
    ] {
        assert!(
            sweep.contains(needle),
            "sweep.sbatch lacks {needle:?}:\n{sweep}"
        );
    }
    assert!(!sweep.contains("--gpus-per-task"), "{sweep}");
    let merge = dir.read("cl/slurm/merge.sbatch");
    assert!(
        merge.contains("#SBATCH --kill-on-invalid-dep=yes\n"),
        "{merge}"
    );
    for k in ["2", "0", "1"] {
        let log = bash(&dir, "cl/slurm/sweep.sbatch", &[("SLURM_ARRAY_TASK_ID", k)]);
        assert!(log.contains(&format!("shard {k} of 3")), "{log}");
    }
    let again = bash(
        &dir,
        "cl/slurm/sweep.sbatch",
        &[("SLURM_ARRAY_TASK_ID", "1")],
    );
    assert!(again.contains("complete already"), "{again}");
    let log = bash(&dir, "cl/slurm/merge.sbatch", &[]);
    assert!(log.contains("merged 3 shards: 15 variants"), "{log}");
    assert_same_result(&dir, "single", "cl/result");
    // Written again (same sweep, same folder): the scripts are railsweep's, replaced.
    ok_in(
        &dir,
        &["slurm", "sweep.toml", "--shards", "5", "--out", "cl"],
    );
    assert!(dir
        .read("cl/slurm/sweep.sbatch")
        .contains("#SBATCH --array=0-4\n"));
}

/// `--submit` calls sbatch for the array and then for the merge with
/// `--dependency=afterok:<the array's id>`, and prints both ids (an `sbatch` on PATH that
/// records its arguments stands in for Slurm's).
#[test]
fn slurm_submit_chains_the_merge_after_the_array() {
    let dir = Dir::new();
    dir.write("sweep.toml", SWEEP);
    std::fs::create_dir_all(dir.join("bin")).unwrap();
    dir.write(
        "bin/sbatch",
        "#!/bin/bash\necho \"$*\" >> \"$(dirname \"$0\")/calls\"\nn=$(wc -l < \"$(dirname \"$0\")/calls\")\necho \"$((4000 + n));cluster\"\n",
    );
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(
        dir.join("bin/sbatch"),
        std::fs::Permissions::from_mode(0o755),
    )
    .unwrap();
    let path = format!(
        "{}:{}",
        dir.join("bin").display(),
        std::env::var("PATH").unwrap()
    );
    let args = [
        "slurm",
        "sweep.toml",
        "--shards",
        "2",
        "--out",
        "cl",
        "--submit",
    ];
    let o = Command::new(env!("CARGO_BIN_EXE_railsweep"))
        .args(args)
        .current_dir(&dir.path)
        .env("PATH", path)
        .output()
        .unwrap();
    let text = crate::cli::success(&args, &o);
    assert!(
        text.contains("submitted the array job 4001 (2 tasks) and the merge job 4002 (after 4001)"),
        "{text}"
    );
    let calls = dir.read("bin/calls");
    let calls: Vec<&str> = calls.lines().collect();
    assert_eq!(calls.len(), 2, "{calls:?}");
    assert!(
        calls[0].starts_with("--parsable ") && calls[0].ends_with("cl/slurm/sweep.sbatch"),
        "{calls:?}"
    );
    assert!(
        calls[1].starts_with("--parsable --dependency=afterok:4001 ")
            && calls[1].ends_with("cl/slurm/merge.sbatch"),
        "{calls:?}"
    );
}

/// Bad `slurm` requests are refused with exit 2 before anything is written, and a
/// folder or script that railsweep did not write is left alone.
#[test]
fn slurm_arguments_are_checked() {
    let dir = Dir::new();
    dir.write("sweep.toml", SWEEP);
    let linear = SWEEP.replace("stability_at_speed", "linear_stability");
    dir.write("linear.toml", &linear);
    for (args, needles) in [
        (vec!["--shards", "0"], vec!["--shards 0"]),
        (vec!["--shards", "16"], vec!["--shards 16", "15 variants"]),
        (vec!["--shards", "many"], vec!["--shards many", "auto"]),
        (vec!["--time", "1h"], vec!["--time", "HH:MM:SS"]),
        (vec!["--partition", "a b"], vec!["--partition"]),
    ] {
        let mut a = vec!["slurm", "sweep.toml", "--out", "cl"];
        a.extend(args);
        dir.assert_usage_error(&a, "cl", &needles);
    }
    dir.assert_usage_error(
        &[
            "slurm",
            "linear.toml",
            "--gpus-per-task",
            "1",
            "--out",
            "cl",
        ],
        "cl",
        &["linear_stability", "--gpus-per-task"],
    );
    std::fs::create_dir_all(dir.join("mine")).unwrap();
    dir.write("mine/notes.txt", "mine");
    let o = dir.railsweep(&["slurm", "sweep.toml", "--shards", "2", "--out", "mine"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("notes.txt"));
    assert_eq!(dir.entries("mine").len(), 1, "wrote into a user's folder");
    std::fs::create_dir_all(dir.join("theirs/slurm")).unwrap();
    dir.write("theirs/slurm/sweep.sbatch", "#!/bin/bash\n# my own job\n");
    let o = dir.railsweep(&["slurm", "sweep.toml", "--shards", "2", "--out", "theirs"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        dir.read("theirs/slurm/sweep.sbatch"),
        "#!/bin/bash\n# my own job\n"
    );
}

/// `run --dry-run` writes nothing, states the variants and run length, and its disk
/// estimate of `variants.csv` is within 10 % of the file the run then writes.
#[test]
fn dry_run_writes_nothing_and_estimates_the_result_size() {
    let dir = Dir::new();
    dir.write("sweep.toml", SWEEP);
    let before = dir.entries(".");
    let text = ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--dry-run"],
    );
    assert_eq!(dir.entries("."), before, "--dry-run wrote something");
    assert!(
        text.contains("variants:  15, 15 computed, 0 invalid"),
        "{text}"
    );
    assert!(text.contains("variant-steps/s measured"), "{text}");
    let kb = |line: &str, what: &str| -> f64 {
        let at = line
            .find(what)
            .unwrap_or_else(|| panic!("no {what} in {line}"))
            + what.len();
        let t: Vec<&str> = line[at..].split_whitespace().take(2).collect();
        let scale = match t[1].trim_end_matches([',', ')']) {
            "B" => 1e-3,
            "kB" => 1.0,
            "MB" => 1e3,
            u => panic!("unit {u}"),
        };
        t[0].parse::<f64>().unwrap() * scale
    };
    let disk = text.lines().find(|l| l.contains("disk:")).unwrap();
    let csv_kb = kb(disk, "variants.csv ");
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "r", "-q"],
    );
    let real = std::fs::metadata(dir.join("r/variants.csv")).unwrap().len() as f64 / 1e3;
    assert!(
        (csv_kb - real).abs() <= 0.1 * real,
        "estimated {csv_kb} kB, wrote {real} kB"
    );
    let text = ok_in(&dir, &["run", "sweep.toml", "--shard", "1/3", "--dry-run"]);
    assert!(
        text.contains("variants:  5 (shard 1 of 3 of the sweep's 15)"),
        "{text}"
    );
}

/// Regression: `run --dry-run` of a `critical_speed` sweep estimated `variants.csv` from
/// rows of `stability_at_speed`'s columns (the sample's single runs), twice as many as a
/// search's. The estimate now takes the rows of the first variants' searches run to the
/// end: it is within 25 % of the file the run writes (2 variants of the Wickens
/// wheelset, found).
#[test]
fn dry_run_of_a_critical_speed_sweep_estimates_its_own_columns() {
    let dir = Dir::new();
    let text = crate::scenarios::wickens_critical()
        .replace("steps = 6", "steps = 2")
        .replace(
            "values = [\"1 MN/m\", \"2 MN/m\", \"3 MN/m\", \"5 MN/m\"]",
            "values = [\"2 MN/m\"]",
        );
    dir.write("sweep.toml", &text);
    let est = ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--dry-run"],
    );
    assert!(est.contains("variants:  2, 2 computed"), "{est}");
    let disk = est.lines().find(|l| l.contains("disk:")).unwrap();
    let at = disk.find("variants.csv ").unwrap() + "variants.csv ".len();
    let t: Vec<&str> = disk[at..].split_whitespace().take(2).collect();
    let bytes = t[0].parse::<f64>().unwrap()
        * match t[1].trim_end_matches([',', ')']) {
            "B" => 1.0,
            "kB" => 1e3,
            u => panic!("unit {u} in {disk}"),
        };
    ok_in(
        &dir,
        &["run", "sweep.toml", "--backend", "cpu", "--out", "r", "-q"],
    );
    let real = std::fs::metadata(dir.join("r/variants.csv")).unwrap().len() as f64;
    println!("estimated {bytes} B, wrote {real} B");
    assert!(
        (bytes - real).abs() <= 0.25 * real,
        "estimated {bytes} B, wrote {real} B"
    );
}
