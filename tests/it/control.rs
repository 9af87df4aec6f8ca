//! Active yaw control (`control.kind = lqr`, seed 001) in sweeps: the control-torque
//! columns against the f64 history of each variant, the GPU against the CPU, and a
//! regulator the fixed step cannot integrate refused with its fix. The gain itself and
//! the controlled equations are checked against closed forms and the matrix exponential
//! of the closed loop in `src/control.rs`.

use crate::cli::{ok_in, Dir};
use crate::metrics::{compare_columns, run_on_cpu, History};
use std::collections::HashMap;

/// Seed 001's two-axle vehicle (no primary yaw stiffness: the passive vehicle hunts) on
/// its 1500 m curve at 60 m/s, solid axles and IRW, with and without the regulator.
const LQR_CURVE: &str = r#"name = "lqr-curve"
preset = "active-two-axle"

[scenario]
kind = "curving"
speed = "60 m/s"

[[axis]]
key = "wheelset.kind"
values = ["solid", "irw"]

[[axis]]
key = "control.kind"
values = ["none", "lqr"]
"#;

/// The control columns of every variant from its f64 history (`simulate --from`): the
/// largest |u| over the wheelsets and the steps (each step's start, rows 0 .. steps),
/// and the largest RMS over the wheelsets; empty for the passive variants (which hunt
/// off the track without the torque: diverged). The GPU gives the CPU's bytes.
#[test]
fn control_torque_columns_match_an_f64_history_of_each_variant() {
    let dir = Dir::new();
    let (_, rows, manifest) = run_on_cpu(&dir, LQR_CURVE, &[2, 2]);
    let steps = manifest["scenario"]["steps"].as_u64().unwrap() as usize;
    // Maxima to 1e-4 of their size, RMS over the whole run to 1e-3 (f32 engine against
    // the f64 history, as the other history tests).
    let tolerances = [
        ("max_control_torque", 1e-4, 1e-6),
        ("rms_control_torque", 1e-3, 1e-6),
    ];
    let mut worst = HashMap::new();
    let mut failures = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let var = format!(
            "variant {i} ({}, {})",
            r["wheelset.kind"], r["control.kind"]
        );
        if r["control.kind"] == "none" {
            assert_eq!(r["status"], "diverged", "{var}: the passive vehicle hunts");
            assert_eq!(r["max_control_torque"], "", "{var}");
            assert_eq!(r["rms_control_torque"], "", "{var}");
            continue;
        }
        assert_eq!(r["status"], "within_limits", "{var}");
        let h = History::of_variant(&dir, "res", i, &[]);
        assert_eq!(h.rows, steps + 1);
        let (mut max, mut rms) = (0.0f64, 0.0f64);
        for k in 1..=2 {
            let u = &h.col(&format!("ws{k}.control_torque"))[..steps];
            max = u.iter().fold(max, |m, v| m.max(v.abs()));
            rms = rms.max((u.iter().map(|v| v * v).sum::<f64>() / steps as f64).sqrt());
        }
        assert!(max > 10.0, "{var}: the regulator works: {max} N*m");
        let want = HashMap::from([
            ("max_control_torque", Some(max)),
            ("rms_control_torque", Some(rms)),
        ]);
        println!(
            "{var}: max |u| {max:.2} N*m, RMS {rms:.3} N*m (CSV {} / {})",
            r["max_control_torque"], r["rms_control_torque"]
        );
        compare_columns(r, &want, &tolerances, &var, &mut failures, &mut worst);
    }
    println!("worst relative differences CSV vs history: {worst:?}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    crate::shards::assert_gpu_gives_the_cpu_result(
        "control_torque_gpu_gives_the_cpu_bytes",
        &dir,
        "sweep.toml",
        "res",
        "gpu",
        &[],
    );
}

/// A regulator faster than `solver.time_step` can integrate: refused before any work
/// (exit 2, the variant, the step it needs and what to change), or with
/// `--skip-invalid` an `invalid` row with the code `time_step_above_rk4_limit` while the other variants
/// run. The one step check every variant passes sees the closed loop (regression: the
/// control design had a second, stricter step check of its own).
#[test]
fn a_controller_too_fast_for_the_step_is_refused_with_its_fix() {
    let dir = Dir::new();
    dir.write(
        "sweep.toml",
        r#"name = "lqr-stiff"
preset = "active-two-axle"

[set]
"control.kind" = "lqr"
"track.radius" = "0"
"track.cant" = "0"

[scenario]
kind = "stability_at_speed"
speed = "60 m/s"
duration = "2 s"

[[axis]]
key = "solver.time_step"
values = ["0.5 ms", "20 ms"]
"#,
    );
    dir.assert_usage_error(
        &["run", "sweep.toml", "--backend", "cpu", "--out", "res"],
        "res",
        &[
            "variant 1",
            "controlled vehicle",
            "above the RK4 stability limit",
            "solver.time_step=",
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
            "res",
            "--skip-invalid",
            "-q",
        ],
    );
    let rows = crate::scenarios::csv_by_name(&dir.join("res/variants.csv"));
    assert_eq!(rows[1]["status"], "invalid");
    assert_eq!(rows[1]["reason"], "time_step_above_rk4_limit");
    assert_eq!(rows[0]["status"], "decaying", "{:?}", rows[0]);
    assert_ne!(rows[0]["max_control_torque"], "");
}
