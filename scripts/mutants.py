#!/usr/bin/env python3
"""A scripted mutation run: each mutant flips a sign, drops a term or breaks a rule in
the source, the tests that should notice it run, and the mutant is reported caught or
surviving. A survivor of the targeted tests is run against the whole suite before it is
reported as a survivor. The tree is restored after every mutant (git checkout).

    python3 scripts/mutants.py [--list NAME] [--only ID ...]

Lists live in this file (issue7: verdict, accumulators, eigenvalues, result folders;
issue8: the kernel generator). Results are printed as a table; docs/reliability.md records the last run.
"""
import argparse
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# (id, file, old, new, test filters)
ISSUE7 = [
    ("verdict-growing-any", "src/verdict.rs", "j.status = if rates.iter().all(|&g| g > tol) {", "j.status = if rates.iter().any(|&g| g > tol) {", ["verdict::", "linear_verdict"]),
    ("verdict-decay-sign", "src/verdict.rs", "} else if rates.iter().all(|&g| g < -tol) {", "} else if rates.iter().all(|&g| g < tol) {", ["verdict::", "linear_verdict"]),
    ("verdict-ratio-flipped", "src/verdict.rs", "(b / a).ln() / tw", "(a / b).ln() / tw", ["verdict::", "linear_verdict"]),
    ("verdict-short-window-dropped", "src/verdict.rs", "short(turns(NEWEST - 1)) || short(turns(NEWEST))", "short(turns(NEWEST - 1))", ["verdict::"]),
    ("verdict-bogie-wavelength-dropped", "src/verdict.rs", "(1.0 + a * a / (b * b)).sqrt()\n", "1.0\n", ["verdict::"]),
    ("verdict-floor-dropped", "src/verdict.rs", "a1 < AMPLITUDE_FLOOR && a2 < AMPLITUDE_FLOOR", "a1 < 0.0 && a2 < 0.0", ["verdict::", "linear_verdict"]),
    ("accum-min-is-max", "src/physics/accumulators.rs", "a.osc_min[i] = a.osc_min[i].min(y);", "a.osc_min[i] = a.osc_min[i].max(y);", ["verdict_windows_match", "conformance::cpu::"]),
    ("accum-half-dropped", "src/physics/accumulators.rs", "amp * R::c(0.5)", "amp * R::c(1.0)", ["verdict_windows_match", "conformance::gpu::every_accumulator"]),
    ("accum-turn-not-counted", "src/physics/accumulators.rs", "a.turn_count = count + turned;", "a.turn_count = count;", ["verdict_windows_match"]),
    ("accum-count-not-reset", "src/physics/accumulators.rs", "let count = if edge.first { zero } else { a.turn_count };", "let count = a.turn_count;", ["verdict_windows_match"]),
    ("accum-span-from-zero", "src/physics/accumulators.rs", "a.turn_span = a.t_last_turn - a.t_first_turn;", "a.turn_span = a.t_last_turn;", ["verdict_windows_match"]),
    ("edge-first-off-by-one", "src/engine/mod.rs", "(n > s0 && (n - s0).is_multiple_of(len))", "(n > s0 && (n + 1 - s0).is_multiple_of(len))", ["verdict::tests::windows_partition", "verdict_windows_match"]),
    ("hqr-no-exceptional-shift", "src/eigen.rs", "if its == 10 || its == 20 {", "if its == 1000 {", ["eigen::"]),
    ("hqr-shift-sign", "src/eigen.rs", "w = -0.4375 * s * s;", "w = 0.4375 * s * s;", ["eigen::"]),
    ("hqr-row-update-sign", "src/eigen.rs", "a[(k + 1, j)] -= pp * y;", "a[(k + 1, j)] += pp * y;", ["eigen::"]),
    ("balance-wrong-way", "src/eigen.rs", "a[(i, j)] /= f;", "a[(i, j)] *= f;", ["eigen::"]),
    ("isolate-rows-only", "src/eigen.rs", "zero_off(j, true) || zero_off(j, false)", "zero_off(j, true)", ["eigen::"]),
    ("schur-uncapped-fallback-off", "src/eigen.rs", "    let h = nalgebra::Hessenberg::new(rest).unpack_h();\n    match hqr(h) {", "    let h = nalgebra::Hessenberg::new(rest).unpack_h();\n    match None::<Vec<(f64, f64)>>.or(if false { hqr(h) } else { None }) {", ["eigen::", "every_preset_vehicle"]),
    ("cells-peak-column", "src/results/mod.rs", "Cell::Num(over(flat::PEAK_Y)),", "Cell::Num(over(flat::SUMSQ_Y)),", ["results::tests"]),
    ("cells-diverged-keeps-metrics", "src/results/mod.rs", "    if r.diverged {\n        let mut c", "    if false {\n        let mut c", ["results::tests", "quickstart_rows"]),
    ("folder-force-ignored", "src/results/folder.rs", "if !r.same_sweep && !force {", "if !r.same_sweep {", ["result_of_another_sweep"]),
    ("folder-foreign-check-inverted", "src/results/folder.rs", ".filter(|e| e.as_str() != \"manifest.json\" && !files.contains_key(e.as_str()))", ".filter(|e| e.as_str() != \"manifest.json\" && files.contains_key(e.as_str()))", ["reliability::"]),
    ("folder-cwd-allowed", "src/results/folder.rs", "if cwd.starts_with(&path) {", "if cwd == path.join(\"never\") {", ["dot_dotdot"]),
    ("resume-not-truncated", "src/results/mod.rs", "f.set_len(p.csv_bytes)?;", "let _ = p.csv_bytes;", ["kill_9", "ctrl_c"]),
    ("plan-short-run-accepted", "src/plan.rs", "if scan.short > 0 {", "if scan.short > u64::MAX - 1 {", ["too_short"]),
    ("plan-time-step-unchecked", "src/plan.rs", "match crate::simulate::check_time_step(&p) {", "match Ok::<(), crate::params::ParamError>(()) {", ["time_step_above"]),
]

# Issue 8's generator: the kernel is written from the Rust step, so a mutant of the
# emitter, the recording or the frame must make the ["engine::kernel::", "conformance::gpu::", "gpu_and_cpu_agree"] disagree with the CPU.
ISSUE8 = [
    ("kernel-select-arms-swapped", "src/engine/kernel.rs", 'format!("select({}, {}, {} < {})", n(y), n(x), n(a), n(b))', 'format!("select({}, {}, {} < {})", n(x), n(y), n(a), n(b))', ["engine::kernel::", "conformance::gpu::", "gpu_and_cpu_agree"]),
    ("kernel-choose-arms-swapped", "src/engine/kernel.rs", 'format!("select({}, {}, {})", n(y), n(x), g.flags', 'format!("select({}, {}, {})", n(x), n(y), g.flags', ["engine::kernel::", "conformance::gpu::", "gpu_and_cpu_agree"]),
    ("kernel-bounds-abs-dropped", "src/engine/kernel.rs", 'format!("(select({y}, -{y}, {y} < 0.0f) <= {bound})")', 'format!("({y} <= {bound})")', ["engine::kernel::", "conformance::gpu::", "gpu_and_cpu_agree"]),
    ("trace-fold-sub-as-add", "src/engine/trace.rs", "binary!(Sub, sub, Sub, -);", "binary!(Sub, sub, Sub, +);", ["engine::trace::", "engine::kernel::", "conformance::gpu::", "gpu_and_cpu_agree"]),
    ("choose-runtime-takes-then", "src/physics/real.rs", "None => $crate::physics::real::Blend::<$R>::blend(f, taken, $otherwise),", "None => taken,", ["engine::kernel::", "conformance::gpu::", "gpu_and_cpu_agree"]),
    ("frame-edge-last-off-by-one", "shaders/kernel.wgsl", "(n + 1u - s0) % len == 0u", "(n - s0) % len == 0u", ["engine::kernel::", "conformance::gpu::", "gpu_and_cpu_agree"]),
]

# The second part of issue 8: baked kernels, jobs of groups in two buffer sets, the track
# switch as a compile-time constant of the CPU lanes.
ISSUE8B = [
    ("bake-switch-inverted", "src/engine/trace.rs", "            Flag::Known(on)\n", "            Flag::Known(!on)\n", ["engine::kernel::", "conformance::gpu_kernels_baked", "conformance::gpu_tiers"]),
    ("group-base-ignored", "src/engine/kernel.rs", "let sb = U.base * {N_STATE}u;", "let sb = 0u;", ["conformance::gpu_batches_in_flight", "gpu_and_cpu_agree", "gpu_chunking"]),
    ("readback-group-offset-dropped", "src/engine/gpu.rs", "r.accum[k] = f(o_acc + base * N_ACCUM + k * len + j);", "r.accum[k] = f(o_acc + k * len + j);", ["conformance::gpu_batches_in_flight", "gpu_and_cpu_agree", "gpu_chunking"]),
    ("tier-never-bakes", "src/engine/gpu.rs", "Bake::Tiered => spent >= compile,", "Bake::Tiered => false,", ["conformance::gpu_tiers"]),
    ("fixed-track-ignored", "src/physics/vehicle.rs", "            track: TRACK,\n", "            track: false,\n", ["cpu_lanes_reproduce", "every_lane_instruction_set", "conformance::cpu::"]),
]

# Issue 9: contact geometry, equivalent conicity, the critical-speed search and mode
# names, the clutch topology, the bogie's curve load.
G = ["geometry", "conicity"]
ISSUE9 = [
    ("search-roll-rotation-sign", "src/geometry/search.rs", "(y + yw * cf - zw * sf, yw * sf + zw * cf, w)", "(y + yw * cf + zw * sf, yw * sf + zw * cf, w)", G),
    ("search-vertical-roll-dropped", "src/geometry/search.rs", "return (y + yw, zw + yw * sf, w);", "return (y + yw, zw, w);", G),
    ("search-angle-roll-sign", "src/geometry/search.rs", "angle: (-w.d1).atan() + roll,", "angle: (-w.d1).atan() - roll,", G),
    ("s1002-coefficient", "src/geometry/profile.rs", "    5.844240864e-08,", "    5.844240864e-07,", G),
    ("r60e1-tangent-point", "src/geometry/profile.rs", "const R60E1_U2: f64 = 0.052053 / 2.0;", "const R60E1_U2: f64 = 0.050053 / 2.0;", G),
    ("conicity-klingel-square-dropped", "src/geometry/conicity.rs", "Ok(e * r0 * k * k)", "Ok(e * r0 * k)", G),
    ("conicity-turning-point-shifted", "src/geometry/conicity.rs", "let y_min = y_max - 2.0 * amplitude;", "let y_min = y_max - 1.9 * amplitude;", G),
    ("critical-crossing-direction", "src/stability.rs", "becomes_unstable: !unstable,", "becomes_unstable: unstable,", ["dcw_slow_clutch", "linear_json", "modes_are_named", "critical_speed"]),
    ("critical-first-band-only", "src/stability.rs", "        let Some(&(v_next, _, next_unstable)) = scan.get(k + 1) else {", "        let Some(&(v_next, _, next_unstable)) = scan.get(k + 1).filter(|_| result.crossings.is_empty() && !scan[0].2) else {", ["dcw_slow_clutch", "linear_json", "critical_speed"]),
    ("classify-bogie-rule-dropped", "src/stability.rs", "        (0 | 1, true) if cfg.n_fr() > 0 => ModeKind::BogieHunting,\n", "", ["stability::", "dcw_slow_clutch", "modes_are_named", "linear_json"]),
    ("clutch-parallel-damper-dropped", "src/physics/clutch.rs", "(m + c.d_parallel * dw, e_dot)", "(m, e_dot)", ["clutch::", "parallel_coupling"]),
    ("clutch-topology-swapped", "src/physics/vehicle.rs", "if p.choice(P::ClutchTopology) == 1 {", "if p.choice(P::ClutchTopology) == 0 {", ["clutch::", "parallel_coupling"]),
    ("curve-load-not-halved", "src/physics/vehicle.rs", "0.5 * p.get(P::CarbodyMass)", "p.get(P::CarbodyMass)", ["bogie_frame_carries", "load_only_secondary"]),
    ("curve-load-frame-mass-used", "src/physics/dynamics.rs", "curve_force(veh.fr_load_m, &tp)", "curve_force(veh.fr.m, &tp)", ["bogie_frame_carries", "conformance::gpu::", "gpu_and_cpu_agree"]),
    ("secondary-load-only-ignored", "src/physics/vehicle.rs", "let free = bogie && p.choice(P::BogieSecondaryGround) == 1;", "let free = false;", ["bogie_frame_carries", "load_only_secondary"]),
]

# The survivors issue 9 names (each flipped or dropped term survived the whole suite when
# it was filed): to be run again as the per-term tests land. (Its sixth, the clutch's
# stick test `<=` made `<`, has no textual form here: `select_lt` is the only
# comparison, a strict one.)
ALL = []
# The targeted tests of the named survivors (a survivor of them runs the whole suite).
NAMED = ["profiles::", "physics::"]
ISSUE9_NAMED = [
    ("spin-creep-sign-in-lateral-force", "src/physics/contact.rs", "let fy = crate::choose!(R, spin, fy - f23 * xi_sp, fy);", "let fy = crate::choose!(R, spin, fy + f23 * xi_sp, fy);", NAMED),
    ("lateral-gravitational-stiffness-dropped", "src/physics/contact.rs", "            fy - c.k_grav_y * k.y_r\n", "            fy\n", NAMED),
    ("yaw-gravitational-stiffness-dropped", "src/physics/contact.rs", "            mz + c.k_grav_psi * k.psi_r\n", "            mz\n", NAMED),
    ("gyroscopic-moment-sign", "src/physics/contact.rs", "let mz = crate::choose!(R, sw.gyro, mz - c.gyro * k.vy_r, mz);", "let mz = crate::choose!(R, sw.gyro, mz + c.gyro * k.vy_r, mz);", NAMED),
    ("half-car-body-not-halved", "src/physics/vehicle.rs", "                half * p.get(P::CarbodyMass),", "                p.get(P::CarbodyMass),", NAMED),
    ("cant-sign-on-right-hand-curves", "src/physics/vehicle.rs", "radius.signum() * p.get(P::TrackCant) / (2.0 * b)", "p.get(P::TrackCant) / (2.0 * b)", NAMED),
]

# Profile contact in the step (physics::contact_table, contact::profile_contact): each
# profile-only term and the lookup, against tests/it/profiles.rs.
PROFILES = ["profiles::", "contact_table::", "engine::kernel::"]
ISSUE9_PROFILES = [
    ("profile-spin-angle-sign", "src/physics/contact.rs", "xi_sp: yaw * cos_l - g[col::SPIN_L],", "xi_sp: yaw * cos_l + g[col::SPIN_L],", PROFILES),
    ("profile-normal-lateral-sign", "src/physics/contact.rs", "let y_r = crate::choose!(R, sw.gravity, y_r + q_r * tan_r, y_r);", "let y_r = crate::choose!(R, sw.gravity, y_r - q_r * tan_r, y_r);", PROFILES),
    ("profile-normal-yaw-dropped", "src/physics/contact.rs", "        mz + c.b * k.psi_r * (q_l * tan_l + q_r * tan_r),\n", "        mz,\n", PROFILES),
    ("profile-gyro-sign", "src/physics/contact.rs", "mz - c.gyro_spin * (g[col::ROLL_Y] * k.vy_r)", "mz + c.gyro_spin * (g[col::ROLL_Y] * k.vy_r)", PROFILES),
    ("profile-creep-plane-cos-dropped", "src/physics/contact.rs", "xi_y: xi_y / cos_r,", "xi_y: xi_y,", PROFILES),
    ("profile-saturation-normal-load", "src/physics/contact.rs", "fl.inv_mu_n * cos_l,", "fl.inv_mu_n,", PROFILES),
    ("profile-ratio-column-shifted", "src/physics/contact.rs", "c.f22 * g[q + 1],", "c.f22 * g[q],", PROFILES),
    ("lookup-slope-dropped", "src/physics/contact_table.rs", "R::gather(table, row, 1 + 2 * j) + R::gather(table, row, 2 + 2 * j) * d", "R::gather(table, row, 1 + 2 * j)", PROFILES),
    ("lookup-no-upper-clamp", "src/physics/contact_table.rs", "let row = u.max(R::c(0.0)).min(last).floor();", "let row = u.max(R::c(0.0)).floor();", PROFILES),
    ("table-right-from-right", "src/physics/contact_table.rs", "                out[r] = mirror[l];", "                out[r] = row[r];", PROFILES),
]

# The quasi-static wheel loads (contact::load_ratios, wheel_loads, loading; the cone's
# and the profiles' per-wheel terms; the accumulators' Y/Q and unloading).
LOADS = ["profiles::", "contact::", "accumulators::"]
ISSUE9_LOADS = [
    ("load-transfer-sign", "src/physics/contact.rs", "crate::choose!(R, sw.load_transfer, one - d, one),", "crate::choose!(R, sw.load_transfer, one + d, one),", LOADS),
    ("load-cant-term-dropped", "src/physics/contact.rs", "c.lt_v2 * k.kappa - c.lt_g * k.cant", "c.lt_v2 * k.kappa", LOADS),
    ("load-f33-power", "src/physics/contact.rs", "            f33: f[3] * w.qm,", "            f33: f[3] * w.m2,", LOADS),
    ("load-saturation-static", "src/physics/contact.rs", "            inv_mu_n: inv_mu_n * w.inv_q,", "            inv_mu_n,", LOADS),
    ("load-cone-lateral-dropped", "src/physics/contact.rs", "fy - half * (c.k_grav_y * (k.y_r * (wl.q + wr.q) - c.b * (wr.q - wl.q))),", "fy - c.k_grav_y * k.y_r,", LOADS),
    ("load-profile-normal-static", "src/physics/contact.rs", "let q_r = crate::choose!(R, sw.load_transfer, c.wheel_load * wr.q, c.wheel_load);", "let q_r = c.wheel_load;", LOADS),
    ("yq-at-static-load", "src/physics/accumulators.rs", "(p.q_l[i].abs() / p.load_l[i].max(floor))", "(p.q_l[i].abs())", LOADS),
    ("clutch-stick-test-strict", "src/physics/clutch.rs", "let cand = R::select_lt(c.stick_torque, m_trial.abs(), direction, zero);", "let cand = R::select_lt(m_trial.abs(), c.stick_torque, zero, direction);", ["clutch::"]),
    ("half-car-inertia-not-halved", "src/physics/vehicle.rs", "                half * p.get(P::CarbodyYawInertia),", "                p.get(P::CarbodyYawInertia),", ["physics::half_car"]),
    ("roll-flexibility-dropped", "src/physics/vehicle.rs", "p.get(P::CgHeight) * (1.0 + p.get(P::RollFlexibility)) / (b * GRAVITY)", "p.get(P::CgHeight) / (b * GRAVITY)", LOADS),
]

# Issue 10's scenarios: the critical-speed bisection and the self-centring metrics.
ISSUE10 = [
    ("cs-loss-sign", "src/scenario/critical_speed.rs", "if va - vb > margin {\n            \"subcritical\"", "if vb - va > margin {\n            \"subcritical\"", ["critical_speed_flags_a_subcritical"]),
    ("cs-bisect-swap", "src/scenario/critical_speed.rs", "Seen::Stable => s.lo = mid,", "Seen::Stable => s.hi = mid,", ["critical_speed_bisection"]),
    ("sc-above-inverted", "src/scenario/self_centering.rs", "let centred = r.accum[flat::ABOVE] == 0.0;", "let centred = r.accum[flat::ABOVE] != 0.0;", ["self_centering"]),
    ("sc-residual-is-yaw", "src/scenario/self_centering.rs", "        Cell::Num(largest(ws::Y)),", "        Cell::Num(largest(ws::PSI)),", ["self_centering_matches"]),
]

# Issue 10's per-column tests: each stability_at_speed column against the f64 history.
COLUMNS = ["metrics::"]
ISSUE10_COLUMNS = [
    ("csv-max-q-reads-qp", "src/scenario/stability_at_speed.rs", "        Cell::Num(over(flat::MAX_Q)),\n", "        Cell::Num(over(flat::MAX_QP)),\n", COLUMNS),
    ("peak-outside-window", "src/physics/accumulators.rs", "a.peak_y[i] = crate::choose!(R, in_window, a.peak_y[i].max(ay), a.peak_y[i]);", "a.peak_y[i] = a.peak_y[i].max(ay);", COLUMNS),
    ("power-per-step", "src/scenario/stability_at_speed.rs", "Cell::opt((seconds > 0.0).then(|| energy / seconds)),", "Cell::opt((seconds > 0.0).then(|| energy / run.steps as f64)),", COLUMNS),
    ("unload-heavier-wheel", "src/physics/accumulators.rs", "a.max_unload[i].max(one - p.load_l[i].min(p.load_r[i])),", "a.max_unload[i].max(one - p.load_l[i].max(p.load_r[i])),", COLUMNS),
    ("dw-left-wheel-only", "src/physics/accumulators.rs", "let dw = (x[base + ws::WL] - x[base + ws::WR]).abs();", "let dw = x[base + ws::WL].abs();", COLUMNS),
    ("tcross-first-crossing", "src/physics/accumulators.rs", "a.t_cross = R::select_lt(change * change, R::c(0.5), a.t_cross, t);", "a.t_cross = R::select_lt(change * change, R::c(0.5), a.t_cross, R::select_lt(a.t_cross, R::c(0.0), t, a.t_cross));", COLUMNS),
]

# Issue 10's sampled designs and the self_centering / critical_speed columns.
ISSUE10_SAMPLING = [
    ("sobol-no-gray-code", "src/sampling.rs", "let g = i ^ (i >> 1);", "let g = i;", ["sampling"]),
    ("sampled-log-as-lin", "src/sweep.rs", "Some(Scale::Log) => from * (to / from).powf(u),", "Some(Scale::Log) => from + (to - from) * u,", ["sampling"]),
    ("sc-residual-is-yaw", "src/scenario/self_centering.rs", "        Cell::Num(largest(ws::Y)),", "        Cell::Num(largest(ws::PSI)),", ["self_centering"]),
]

# Issue 10's curving scenario: the steady-curve window, the new accumulators, the wear
# and safety functions and the status rule.
CURVING_TESTS = ["metrics::curving", "scenario::curving", "scenarios::curving", "safety::", "wear::"]
ISSUE10_CURVING = [
    ("curve-arc-from-entry", "src/physics/accumulators.rs", "veh.track.s_arc,\n            zero,", "veh.track.s_entry,\n            zero,", CURVING_TESTS),
    ("curve-track-shift-difference", "src/physics/accumulators.rs", "let h = p.q_l[i] + p.q_r[i];", "let h = p.q_l[i] - p.q_r[i];", CURVING_TESTS),
    ("curve-psi-at-last-step", "src/physics/accumulators.rs", "a.psi_at_qp[i] = R::select_lt(a.max_qp[i], qp, apsi, a.psi_at_qp[i]);", "a.psi_at_qp[i] = apsi;", CURVING_TESTS),
    ("curve-slip-not-counted", "src/physics/accumulators.rs", "a.slip_n[i] = a.slip_n[i] + p.slip[i];", "a.slip_n[i] = a.slip_n[i] + p.slip[i] * R::c(0.0);", CURVING_TESTS),
    ("curve-area-cube-root", "src/scenario/curving.rs", "let area = static_area * load.powf(2.0 / 3.0);", "let area = static_area * load.powf(1.0 / 3.0);", CURVING_TESTS),
    ("ks-friction-sign", "src/safety.rs", "(d - mu * normal * delta.cos() * chi.sin()) * beta.tan()", "(d + mu * normal * delta.cos() * chi.sin()) * beta.tan()", CURVING_TESTS),
    ("curving-prudhomme-ignored", "src/scenario/curving.rs", "} else if max_track_shift > prud {", "} else if false && max_track_shift > prud {", CURVING_TESTS),
]

RAMP_TESTS = ["ramp", "ramp_constants"]
ISSUE10_RAMP = [
    ("ramp-hold-ignored", "src/physics/vehicle.rs", "(self.v - r.rate * (t - r.hold).max(R::c(0.0))).max(r.v_end)", "(self.v - r.rate * t.max(R::c(0.0))).max(r.v_end)", RAMP_TESTS),
    ("ramp-gyro-fixed", "src/physics/vehicle.rs", "o.gyro = crate::choose!(R, ramp, r.gyro_per_v * v, c.gyro);", "o.gyro = c.gyro;", RAMP_TESTS),
    ("ramp-inv-v-fixed", "src/physics/vehicle.rs", "o.inv_v = crate::choose!(R, ramp, inv_v, c.inv_v);", "o.inv_v = c.inv_v;", RAMP_TESTS),
    ("ramp-every-wheelset-disturbed", "src/engine/mod.rs", "if i == 0 || !run.leading_only {", "if i == 0 || run.leading_only || true {", RAMP_TESTS),
    ("ramp-rates-swapped", "src/scenario/critical_speed.rs", "let rates = [ramp.rate, 0.5 * ramp.rate];", "let rates = [0.5 * ramp.rate, ramp.rate];", RAMP_TESTS),
    ("ramp-speed-from-start", "src/scenario/critical_speed.rs", "RampEnd::Found(ramp.from_speed - rate * (t_cross - ramp.hold))", "RampEnd::Found(ramp.from_speed - rate * t_cross)", RAMP_TESTS),
]

CONTROL_TESTS = ["control::", "stability_at_speed::tests::cells_from_known_accumulators"]
ISSUE10_CONTROL = [
    ("control-torque-sign", "src/physics/dynamics.rs", "mz = crate::choose!(R, control, mz - kx, mz);", "mz = crate::choose!(R, control, mz + kx, mz);", CONTROL_TESTS),
    ("control-no-reaction", "src/physics/dynamics.rs", "*m = crate::choose!(R, control, *m + kx, *m);", "*m = *m;", CONTROL_TESTS),
    ("control-yaw-weight-on-vy", "src/control.rs", "ws::PSI => p.get(P::ControlQYaw),", "ws::VY => p.get(P::ControlQYaw),", CONTROL_TESTS),
    ("control-max-reads-rms", "src/scenario/mod.rs", "max = max.max(r.accum[flat::MAX_CONTROL + i] as f64);", "max = max.max(r.accum[flat::SUMSQ_CONTROL + i] as f64);", CONTROL_TESTS),
    ("control-rms-over-window", "src/scenario/mod.rs", "rms = rms.max((r.accum[flat::SUMSQ_CONTROL + i] as f64 / steps as f64).sqrt());", "rms = rms.max((r.accum[flat::SUMSQ_CONTROL + i] as f64 / (steps / 4) as f64).sqrt());", CONTROL_TESTS),
    ("control-probe-first-stage-dropped", "src/physics/accumulators.rs", "let u = p.control[i];", "let u = p.control[i] * R::c(0.5);", CONTROL_TESTS),
]

# Every wheel's values (curving's wheels.csv, npy/wheels/) and the contact position.
WHEEL_TESTS = ["curving::", "scenario::tests", "metrics::curving", "profiles::", "shards::shards_merged", "kill_9_mid_curving", "wheels_folder"]
ISSUE10_WHEELS = [
    ("wheels-sides-swapped", "src/scenario/curving.rs", "            let k = 2 * i + side;\n", "            let k = 2 * i + 1 - side;\n", WHEEL_TESTS),
    ("wheels-contact-worst-is-largest", "src/scenario/curving.rs", "worst_pos = smaller(worst_pos, pos);", "worst_pos = larger(worst_pos, pos);", WHEEL_TESTS),
    ("wheels-arc-pos-reads-right", "src/physics/accumulators.rs", "a.arc_pos_l[i] = a.arc_pos_l[i] + on_arc * p.pos_l[i];", "a.arc_pos_l[i] = a.arc_pos_l[i] + on_arc * p.pos_r[i];", WHEEL_TESTS),
    ("wheels-cone-position-sign", "src/physics/contact.rs", "        pos_l: -k.y_r,\n        pos_r: k.y_r,\n", "        pos_l: k.y_r,\n        pos_r: -k.y_r,\n", WHEEL_TESTS),
    ("wheels-table-not-mirrored", "src/physics/contact_table.rs", "                (col::POS_L, col::POS_R),\n", "", WHEEL_TESTS),
    ("wheels-resume-not-truncated", "src/results/mod.rs", "                    cut_back(&wheels_path, p.wheels_bytes)?;", "                    let _ = p.wheels_bytes;", WHEEL_TESTS),
    ("wheels-merge-drops-shard", "src/results/merge.rs", "            wheels.extend_from_slice(body.as_bytes());", "            wheels.extend_from_slice(&body.as_bytes()[..0]);", WHEEL_TESTS),
]

# The scenario table (scenario::ScenarioSpec): a row that says the wrong thing.
TABLE_TESTS = ["too_short_a_run_is_refused", "curving_settings_are_checked", "scenario::", "estimates_its_own_columns"]
ISSUE10_TABLE = [
    ("spec-stability-length-not-checked", "src/scenario/stability_at_speed.rs", "    length: |_| super::LengthRule::Windows,", "    length: |_| super::LengthRule::Reference,", TABLE_TESTS),
    ("spec-curving-length-not-checked", "src/scenario/curving.rs", "    length: |_| super::LengthRule::CurvePassage,", "    length: |_| super::LengthRule::Reference,", TABLE_TESTS),
    ("spec-search-rows-of-one-run", "src/estimate.rs", "                Compute::Search { rows: search, .. } => {", "                Compute::Search { rows: search, .. } if false => {", TABLE_TESTS),
]

# Issue 11: the maps. Each with the tests that should notice it.
MAP_LIB = ["map::", "render::heatmap::"]
MAP_GPU = ["maps::"]
ISSUE11_MAPS = [
    ("map-cell-transposed", "src/map/mod.rs", "let cell = iy * nx + ix;", "let cell = ix * ny + iy;", MAP_LIB),
    ("map-mean-not-divided", "src/map/mod.rs", "let mean = values[p][cell] / n[cell] as f64;", "let mean = values[p][cell];", MAP_LIB),
    ("map-empty-contributor-ignored", "src/map/mod.rs", "if *f & CELL_EMPTY != 0 || *f & CELL_SEEN == 0 {", "if *f & CELL_SEEN == 0 {", MAP_LIB),
    ("map-at-ignored", "src/map/mod.rs", "let index = match spec.at.iter().find(|(p, _)| *p == ax.key) {", "let index = match spec.at.iter().find(|(p, _)| *p == ax.key && false) {", MAP_LIB),
    ("contour-y-not-flipped", "src/render/heatmap.rs", "let py = plot.y as f64 + plot.h as f64 - (gy + 0.5) * plot.h as f64 / ny as f64;", "let py = plot.y as f64 + (gy + 0.5) * plot.h as f64 / ny as f64;", MAP_LIB),
    ("diverging-not-centred", "src/render/heatmap.rs", "if self.colormap.is_diverging() {", "if false {", MAP_LIB),
    ("shown-rows-not-flipped", "src/render/heatmap.rs", "            let iy = ny - 1 - q;", "            let iy = q;", MAP_LIB),
    ("gpu-shown-index-transposed", "shaders/map_cells.wgsl", "let code = codes[rows[py] * p.nc + cols[px]];", "let code = codes[cols[px] * p.nc + rows[py]];", MAP_GPU),
    ("gpu-hatch-phase", "shaders/map_cells.wgsl", "c = select(table[257], table[258], r < 2);", "c = select(table[257], table[258], r < 3);", MAP_GPU),
    ("folder-maps-unchecked", "src/results/folder.rs", "if files.contains_key(crate::map::FOLDER) && maps.is_dir() {", "if false && maps.is_dir() {", ["reliability::user_file_inside_the_maps_folder"]),
    ("compare-allowance-strict", "src/render/compare.rs", "self.worst_channel <= MAX_CHANNEL_DIFFERENCE", "self.worst_channel < MAX_CHANNEL_DIFFERENCE", ["render::compare::"]),
    ("plot-log-x-linear", "src/render/plot.rs", "let u = if x > 0.0 { x.log10() } else { f64::NAN };", "let u = if x > 0.0 { x } else { f64::NAN };", ["render::plot::"]),
    ("plot-log-ticks-no-125", "src/render/plot.rs", "values = inside(&[1.0, 2.0, 5.0]);", "values = inside(&[1.0]);", ["render::plot::"]),
    ("polyline-mask-too-small", "src/render/raster.rs", "let reach = hw + 3.0;", "let reach = hw - 0.5;", ["render::"]),
    ("map-flags-not-masked", "src/map/mod.rs", "            *f &= FLAG_DIVERGED;", "            *f &= FLAG_DIVERGED | CELL_SEEN;", MAP_LIB),
    ("contour-empty-label-boxed", "src/render/heatmap.rs", "if !c.label.is_empty() && super::clabel::carries(&pts, line.closed, tw) {", "if super::clabel::carries(&pts, line.closed, tw) {", ["render::heatmap::"]),
    ("parse-map-shape-unchecked", "src/sweep/map.rs", "if let Err(why) = crate::map::shape(&keys, &lens, sampled, &spec) {", "if let Err(why) = Ok::<(), String>(()) {", ["maps::map_tables_are_checked"]),
]

# Issue 11: the painters read only the cells their pixels show (ShownCells).
ISSUE11_SHOWN = [
    ("shown-columns-rounded", "src/render/heatmap.rs", "let c = (p as u64 * n as u64 / len as u64) as usize;", "let c = ((p as u64 * n as u64 + len as u64 / 2) / len as u64).min(n as u64 - 1) as usize;", MAP_LIB),
    ("shown-slot-off-by-one", "src/render/heatmap.rs", "        slot.push(cells.len() as u32 - 1);", "        slot.push((cells.len() as u32 - 1).saturating_sub(1));", MAP_LIB),
    ("shown-hatch-before-value-dropped", "src/render/heatmap.rs", "                if self.is_hatched(i) {\n                    CODE_HATCHED\n                } else if v.is_nan() {", "                if v.is_nan() {", MAP_LIB),
    ("gpu-shown-tile-offset-dropped", "shaders/map_cells.wgsl", "    let px = p.tx + g.x;\n", "    let px = g.x;\n", MAP_GPU),
    ("gpu-shown-nc-wrong", "src/render/gpu.rs", "                    shown.nc as u32,\n", "                    shown.nc as u32 + 1,\n", MAP_GPU),
]

# Issue 11: captions that say what the map shows, the fixed values with [set], who
# drew what, the build that drew the image, line-plot log ticks.
ISSUE11_CAPTIONS = [
    ("caption-names-absent-marks", "src/map/mod.rs", "    if shows.above {\n        marks.push", "    if true {\n        marks.push", MAP_LIB),
    ("caption-levels-undrawn-as-drawn", "src/map/mod.rs", "let v = lines.levels.iter().filter(|(_, d)| *d == drawn);", "let v = lines.levels.iter().filter(|(_, d)| *d || drawn);", MAP_LIB),
    ("auto-levels-not-filtered", "src/map/mod.rs", "if matches!((&spec.contour, m.boundary), (Levels::Default, None)) {", "if false {", MAP_LIB),
    ("colourbar-marks-undrawn-levels", "src/render/heatmap.rs", "for c in drawn.filter(|(_, &d)| d).map(|(c, _)| c) {", "for c in drawn.map(|(c, _)| c) {", ["render::heatmap::"]),
    ("level-crossing-into-hatched", "src/render/heatmap.rs", "                            if p.is_hatched(i) {\n                                f64::NAN", "                            if false {\n                                f64::NAN", ["render::heatmap::"]),
    ("set-values-not-shown", "src/map/mod.rs", "    for (key, _) in &sweep.set {", "    for (key, _) in sweep.set.iter().take(0) {", MAP_LIB),
    ("software-is-the-computing-build", "src/map/mod.rs", "                build_name(\n                    crate::results::manifest::VERSION,", "                build_name(\n                    if true { \"0.0.1\" } else { crate::results::manifest::VERSION },", MAP_LIB),
    ("who-drew-ignores-line-plots", "src/map/mod.rs", "(cells, others) = (cells || grid, others || !grid);", "(cells, others) = (cells || grid, others);", MAP_LIB),
    ("diverging-centres-magnitudes", "src/map/mod.rs", "        heat.signed = m.colormap.is_diverging();", "        heat.signed = true;", MAP_LIB),
    ("log-ticks-125-only-without-decades", "src/render/plot.rs", "if values.len() < 2 || hi < 100.0 * lo {", "if values.len() < 2 {", ["render::plot::"]),
]

# Issue 11: no stub beside a label at a line's end.
ISSUE11_STUB = [
    ("label-near-end-not-last", "src/render/clabel.rs", "        let reach = 0.5 * width + SPACING + width;", "        let reach = 0.5 * width + SPACING;", ["render::clabel::"]),
    ("label-cut-in-its-unit", "src/render/plot.rs", "if let Some(k) = text.rfind(\" [\").filter(|_| text.ends_with(']')) {", "if let Some(k) = text.rfind(\" [\").filter(|_| false) {", ["render::plot::"]),
    ("no-value-light-over-rdbu", "src/render/heatmap.rs", "    if colormap.is_diverging() {\n        NO_VALUE_MID", "    if false {\n        NO_VALUE_MID", ["render::heatmap::", "maps::gpu_and_cpu_draw_the_same_pixels"]),
    ("choices-default-heat-map", "src/map/mod.rs", "        [a, b] if sweep.is_grid() && choices(0) != choices(1) => {", "        [a, b] if false && choices(0) != choices(1) => {", MAP_LIB),
    ("stub-kept", "src/render/clabel.rs", "            let short = |len: f64, other: bool| len < height && other;", "            let short = |len: f64, other: bool| len < height && other && false;", ["render::clabel::"]),
]

# Colour scales from the review: red means unstable on the damping ratio's map, over/under
# colours and extend triangles for values beyond the range searched, V_B and V_A on one scale.
SCALES_LIB = ["map::", "render::heatmap::", "render::colormap::", "render::contour::"]
SCALES_GPU = SCALES_LIB + ["maps::gpu_and_cpu_draw_the_same_pixels"]
ISSUE11_LIMIT = [
    ("limit-cycle-growth-painted", "src/scenario/stability_at_speed.rs", "            hatched: &[Status::Diverged, Status::LimitCycle],", "            hatched: &[Status::Diverged],", ["map::"]),
    ("hatched-cell-value-shown", "src/map/mod.rs", "        match shown.filter(|_| !hatched) {", "        match shown {", ["map::"]),
    ("hatched-point-value-shown", "src/map/mod.rs", "            .filter(|_| !hatched)\n", "", ["map::"]),
]
HATCH2_LIB = ["map::", "render::heatmap::", "render::plot::"]
ISSUE11_HATCH2 = [
    ("back-hatch-rises", "src/render/heatmap.rs", "    hatch(x, -y - 1, colormap)", "    hatch(x, y, colormap)", HATCH2_LIB),
    ("second-status-hatched-first", "src/map/mod.rs", "        Some(_) => FLAG_HATCH_BACK,", "        Some(_) => FLAG_DIVERGED,", HATCH2_LIB),
    ("last-hatch-wins", "src/map/mod.rs", "(hatch << 1).min(held);", "(hatch << 1);", HATCH2_LIB),
    ("hatch-decoded-as-first", "src/map/mod.rs", "            *f = if *f & FLAG_DIVERGED != 0 {\n                (*f & CELL_REASON) >> 1\n", "            *f = if *f & FLAG_DIVERGED != 0 {\n                FLAG_DIVERGED\n", HATCH2_LIB),
    ("back-code-is-first", "src/render/heatmap.rs", "                } else if hatch == FLAG_HATCH_BACK {\n                    CODE_HATCHED_BACK", "                } else if hatch == FLAG_HATCH_BACK {\n                    CODE_HATCHED", HATCH2_LIB),
    ("back-point-dark", "src/render/heatmap.rs", "                FLAG_HATCH_BACK => hatch_colors(self.colormap).1,", "                FLAG_HATCH_BACK => hatch_colors(self.colormap).0,", HATCH2_LIB),
    ("back-legend-entry-dropped", "src/render/heatmap.rs", "                    has_back,\n", "                    false,\n", HATCH2_LIB),
    ("ring-drawn-as-cross", "src/render/plot.rs", "        } else if s.flagged_back.get(i) == Some(&true) {\n            Mark::FlaggedBack", "        } else if s.flagged_back.get(i) == Some(&true) {\n            Mark::Flagged", HATCH2_LIB),
    ("line-rings-unset", "src/map/mod.rs", "        line.flagged_back = flags.iter().map(|&f| f == FLAG_HATCH_BACK).collect();", "        line.flagged_back = Vec::new();", HATCH2_LIB),
    ("caption-back-unsaid", "src/map/mod.rs", "        marks.push(format!(\"{back}: {}\", w.hatched.back));", "        let _ = back;", HATCH2_LIB),
]
ISSUE11_HATCH2_GPU = [
    ("kernel-back-hatch-rises", "shaders/map_cells.wgsl", "        let s = select(x + y, x - y - 1, code == 260u) % 6;", "        let s = (x + y) % 6;", ["maps::gpu_and_cpu_draw_the_same_pixels", "maps::a_4096"]),
]
WINDOWS_IT = ["metrics::stability_at_speed_columns"]
ISSUE11_WINDOWS_TABLE = [
    ("peak-over-the-whole-run", "src/scenario/stability_at_speed.rs", "        meaning: \"largest peak |y| over the metrics window (the last quarter), over the wheelsets; empty when diverged\",\n        over: Over::MetricsWindow,", "        meaning: \"largest peak |y| over the metrics window (the last quarter), over the wheelsets; empty when diverged\",\n        over: Over::WholeRun,", WINDOWS_IT),
    ("growth-over-one-window", "src/scenario/stability_at_speed.rs", "        over: Over::LastTwoVerdictWindows,", "        over: Over::LastVerdictWindow,", WINDOWS_IT),
    ("max-q-over-the-metrics-window", "src/scenario/stability_at_speed.rs", "        meaning: \"largest lateral rail force on any wheel (creep + flange); empty when diverged\",\n        over: Over::WholeRun,", "        meaning: \"largest lateral rail force on any wheel (creep + flange); empty when diverged\",\n        over: Over::MetricsWindow,", WINDOWS_IT),
    ("amplitude-over-two-windows", "src/scenario/stability_at_speed.rs", "(a limit cycle's amplitude); empty when diverged\",\n        over: Over::LastVerdictWindow,", "(a limit cycle's amplitude); empty when diverged\",\n        over: Over::LastTwoVerdictWindows,", WINDOWS_IT),
    ("map-times-of-the-metrics-window-unread", "src/map/mod.rs", "            metrics_start: int(\"metrics_window_start_step\"),", "            metrics_start: None,", WINDOWS_IT),
]
WINDOWS_LIB = ["map::"]
ISSUE11_WINDOWS = [
    ("last-two-is-last-one", "src/map/mod.rs", "                span(last(2)),", "                span(last(1)),", WINDOWS_LIB),
    ("last-windows-off-by-one", "src/map/mod.rs", "        let last = |k: u64| windows.map(|v| v.first + (v.count - k) * v.len);", "        let last = |k: u64| windows.map(|v| (v.count - k) * v.len);", WINDOWS_LIB),
    ("whole-run-from-the-window", "src/map/mod.rs", "            Over::WholeRun => (\"over\", \"the whole run\".to_string(), span(Some(0))),", "            Over::WholeRun => (\"over\", \"the whole run\".to_string(), span(times.and_then(|r| r.metrics_start))),", WINDOWS_LIB),
    ("end-one-step-early", "src/map/mod.rs", "                times.and_then(|r| at(r.steps)).map(|t| (t, None)),", "                times.and_then(|r| at(r.steps - 1)).map(|t| (t, None)),", WINDOWS_LIB),
    ("subtitle-unsaid", "src/map/mod.rs", "        write!(subtitle, \"; {}\", m.subtitle()).ok();", "        let _ = m;", WINDOWS_LIB),
    ("caption-unsaid", "src/map/mod.rs", "        \"{shown}{}; {fixed_keys}.{over}{}{shared}\",", "        \"{shown}{}; {fixed_keys}.{}{shared}\",", WINDOWS_LIB),
    ("verdict-count-unchecked", "src/map/mod.rs", "            (Some(first), Some(len), Some(count)) if count >= 2 => {", "            (Some(first), Some(len), Some(count)) if count >= 9 => {", WINDOWS_LIB),
    ("times-from-steps-per-run", "src/map/mod.rs", "        let steps = int(\"steps\")?;", "        let steps = int(\"steps\").or(int(\"max_steps_per_run\"))?;", WINDOWS_LIB),
]
MARKERS_LIB = ["map::", "render::heatmap::"]
ISSUE11_MARKERS = [
    ("marker-by-row-order", "src/map/mod.rs", "            shape.push(axis.position(sweep.point(index)[k]).map_or(0, |m| m as u8));", "            shape.push(axis.position(sweep.point(shape.len() as u64)[k]).map_or(0, |m| m as u8));", MARKERS_LIB),
    ("marker-axis-may-be-shown", "src/map/mod.rs", "        !shown.contains(&Some(k))", "        true", MARKERS_LIB),
    ("square-of-the-disc-s-radius", "src/render/heatmap.rs", "            Marker::Square => dx.abs().max(dy.abs()) - r * pi.sqrt() / 2.0,", "            Marker::Square => dx.abs().max(dy.abs()) - r,", MARKERS_LIB),
    ("diamond-distance-unscaled", "src/render/heatmap.rs", "            Marker::Diamond => (dx.abs() + dy.abs() - r * (pi / 2.0).sqrt()) / 2f64.sqrt(),", "            Marker::Diamond => dx.abs() + dy.abs() - r * (pi / 2.0).sqrt(),", MARKERS_LIB),
    ("triangles-swapped", "src/render/heatmap.rs", "                let dy = if self == Marker::TriangleUp { dy } else { -dy };", "                let dy = if self == Marker::TriangleUp { -dy } else { dy };", MARKERS_LIB),
    ("points-drawn-as-discs", "src/render/heatmap.rs", "            let marker = self.point_markers.get(i).map_or(Marker::Disc, |&m| {", "            let marker = self.point_markers.get(usize::MAX).map_or(Marker::Disc, |&m| {", MARKERS_LIB),
    ("shapes-without-words-shown", "src/render/heatmap.rs", "        if shown.len() == taken.iter().filter(|&&t| t).count() {", "        if true {", MARKERS_LIB),
    ("caption-shapes-unsaid", "src/map/mod.rs", "        said.push(format!(\"marker shape by {axis} ({})\", each.join(\"; \")));", "        let _ = each;", MARKERS_LIB),
]
ISSUE11_YRANGE = [
    ("line-plot-span-unused", "src/map/mod.rs", "        fig.panels[0].y_span = span;", "        fig.panels[0].y_span = None;", ["map::", "render::plot::"]),
    ("y-span-ignored", "src/render/plot.rs", "    if let Some((lo, hi)) = panel.y_span.filter(|_| xs.is_some()) {", "    if let Some((lo, hi)) = panel.y_span.filter(|_| false) {", ["map::", "render::plot::"]),
    ("span-without-finite-drops-the-bottom", "src/map/mod.rs", "            grow(s.from * lay.shown.scale);", "            grow(f64::NAN);", ["map::", "render::plot::"]),
    ("line-caption-says-colour", "src/map/mod.rs", "            \" Drawn over one y range with the plot of {}.\",", "            \" Coloured on one scale with the map of {}.\",", ["map::", "render::plot::"]),
]
TICKS_LIB = ["map::", "render::heatmap::", "render::contour::"]
ISSUE11_TICKS = [
    ("ticks-side-flipped", "src/render/heatmap.rs", "        Side::Above => 1.0,", "        Side::Above => -1.0,", TICKS_LIB),
    ("ticks-along-the-line", "src/render/heatmap.rs", "                sign * ey / len * TICK_LENGTH,\n                -sign * ex / len * TICK_LENGTH,", "                sign * ex / len * TICK_LENGTH,\n                sign * ey / len * TICK_LENGTH,", TICKS_LIB),
    ("ticks-phase-reset-per-piece", "src/render/heatmap.rs", "        *phase -= len;", "        *phase = TICK_SPACING / 2.0;", TICKS_LIB),
    ("ticks-phase-per-run", "src/render/heatmap.rs", "                    let ticks = ticks_of(&pts, line.closed, side, &mut phase, clear.as_mut(), id);", "                    let ticks = ticks_of(&pts, line.closed, side, &mut (TICK_SPACING / 2.0), clear.as_mut(), id);", TICKS_LIB),
    ("ticks-closing-piece-dropped", "src/render/heatmap.rs", "            if closed && pts.len() > 2 {", "            if false && closed && pts.len() > 2 {", TICKS_LIB),
    ("ticks-under-label-kept", "src/render/heatmap.rs", "                        .filter(|t| !under(t[0]) && !under(t[1]))", "                        .filter(|_| true)", TICKS_LIB),
    ("swatch-ticks-down", "src/render/heatmap.rs", "                                Side::Above => (cy - TICK_LENGTH as i32, cy - 1),", "                                Side::Above => (cy + 2, cy + 1 + TICK_LENGTH as i32),", TICKS_LIB),
    ("verdict-ticked-below", "src/map/mod.rs", "                    legend: legend.to_string(),\n                    ticks: Some(Side::Above),", "                    legend: legend.to_string(),\n                    ticks: Some(Side::Below),", TICKS_LIB),
    ("level-boundary-unticked", "src/map/mod.rs", "                    ticks: Some(unstable),", "                    ticks: None,", TICKS_LIB),
    ("fallback-growth-ticked-below", "src/map/mod.rs", "            \"growth_rate\" => Some(Side::Above),", "            \"growth_rate\" => Some(Side::Below),", TICKS_LIB),
    ("damping-ticked-above", "src/scenario/linear_stability.rs", "                unstable: crate::render::contour::Side::Below,", "                unstable: crate::render::contour::Side::Above,", TICKS_LIB + ["scenarios::linear_stability_sweep"]),
    ("caption-boundary-ticks-unsaid", "src/map/mod.rs", "                .map(|b| (b.legend.clone(), b.ticks.is_some())),", "                .map(|b| (b.legend.clone(), false)),", TICKS_LIB),
]
ISSUE11_SCALES = [
    ("damping-ratio-red-above", "src/scenario/linear_stability.rs", "            colormap: crate::render::Colormap::DivergingRedLow,", "            colormap: crate::render::Colormap::Diverging,", SCALES_LIB),
    ("rdbu-forward-reversed", "src/render/colormap.rs", "RDBU_11[if reversed { 10 - k } else { k }]", "RDBU_11[10 - k]", SCALES_LIB),
    ("rdbu-names-swapped", "src/render/colormap.rs", "            Colormap::Diverging => \"rdbu_r\",\n            Colormap::DivergingRedLow => \"rdbu\",", "            Colormap::Diverging => \"rdbu\",\n            Colormap::DivergingRedLow => \"rdbu_r\",", SCALES_LIB),
    ("fallback-growth-sequential", "src/map/mod.rs", "            \"growth_rate\" | \"rate_difference\" => Colormap::Diverging,", "            \"rate_difference\" => Colormap::Diverging,", SCALES_LIB),
    ("over-code-is-top-entry", "src/render/heatmap.rs", "                } else if v == f64::INFINITY {\n                    CODE_OVER", "                } else if v == f64::INFINITY {\n                    255", SCALES_LIB),
    ("layer-over-under-swapped", "src/render/heatmap.rs", "            CODE_OVER => over,\n            CODE_UNDER => under,", "            CODE_OVER => under,\n            CODE_UNDER => over,", SCALES_LIB),
    ("cell-over-is-top-entry", "src/render/heatmap.rs", "        } else if v == f64::INFINITY {\n            over\n", "        } else if v == f64::INFINITY {\n            [253, 231, 37, 255]\n", SCALES_LIB),
    ("over-colour-is-viridis-top", "src/render/heatmap.rs", "pub const OVER_COLOR: [u8; 4] = [255, 255, 255, 255];", "pub const OVER_COLOR: [u8; 4] = [253, 231, 37, 255];", SCALES_LIB),
    ("kernel-over-from-no-value", "shaders/map_cells.wgsl", "        c = table[code + 1u];", "        c = table[256u];", SCALES_GPU),
    ("kernel-table-over-under-swapped", "src/render/gpu.rs", "dark, light, over, under].map(pack)", "dark, light, under, over].map(pack)", SCALES_GPU),
    ("no-top-triangle", "src/render/heatmap.rs", "        let ext_top = if has_above { ext } else { 0 };", "        let ext_top = 0;", SCALES_LIB),
    ("triangles-not-drawn", "src/render/heatmap.rs", "                canvas.fill_polygon(&fill, color, clip);", "", SCALES_LIB),
    ("bar-ticks-over-box-height", "src/render/heatmap.rs", "range.map(|(lo, hi)| colorbar_ticks(lo, hi, bar_h))", "range.map(|(lo, hi)| colorbar_ticks(lo, hi, plot_h))", SCALES_LIB),
    ("range-not-shared", "src/map/mod.rs", "    if !shared.is_empty() {\n        heat.range = range;\n    }", "", SCALES_LIB),
    ("companion-without-beyond", "src/map/mod.rs", "            span_of(data.values.into_iter().flatten(), sweep, &lc)", "            span_of(data.values.into_iter().flatten().filter(|v| v.is_finite()), sweep, &lc)", SCALES_LIB),
    ("points-companion-ignored", "src/map/mod.rs", "            span_of(points.into_iter().map(|p| p.2), sweep, &lc)", "            None", SCALES_LIB),
    ("v-b-shares-nothing", "src/scenario/critical_speed.rs", "            shares: &[\"linear_critical_speed\"],", "            shares: &[],", SCALES_LIB),
    ("shared-caption-dropped", "src/map/mod.rs", "{fixed_keys}.{}{shared}\",", "{fixed_keys}.{}\",", SCALES_LIB),
    # The stability boundary along the cells' edges.
    ("edges-orientation-reversed", "src/render/contour.rs", "let (a, b) = if (o > 0) == vertical {", "let (a, b) = if (o > 0) != vertical {", SCALES_LIB),
    ("edges-tie-below", "src/render/contour.rs", "        } else if b >= level {\n            1", "        } else if b > level {\n            1", SCALES_LIB),
    ("edges-no-horizontal", "src/render/contour.rs", "    edge_runs(&mut runs, ny.saturating_sub(1), nx, false,", "    edge_runs(&mut runs, 0, nx, false,", SCALES_LIB),
    ("edges-run-not-split-on-flip", "src/render/contour.rs", "                Some((_, o)) if o == s => continue,", "                Some((_, o)) if o == s || s != 0 => continue,", SCALES_LIB),
    ("boundary-by-marching-squares", "src/render/heatmap.rs", "            for line in super::contour::cell_edges(field, nx, ny, level) {", "            for line in contour_lines(field, nx, ny, level) {", SCALES_LIB),
    ("has-edge-across-only", "src/render/contour.rs", "            || (j + 1 < ny && apart(values[k], values[k + nx]))", "", SCALES_LIB),
]

# The golden images of map::draw's shapes, the grey cells' reasons, reductions over missing rows.
GREY_LIB = ["map::", "render::golden::"]
ISSUE11_GREY = [
    ("points-legend-says-diverged", "src/map/mod.rs", "    heat.hatched_label = hatched_label.to_string();", "    heat.hatched_label = String::new();", GREY_LIB),
    ("points-without-margin", "src/map/mod.rs", "            let m = crate::render::plot::MARGIN * (hi - lo);", "            let m = 0.0 * (hi - lo);", GREY_LIB),
    ("points-legend-boxes", "src/render/heatmap.rs", "                    Swatch::Hatched if scatter => Swatch::Point(hatch_colors(self.colormap).0),", "                    Swatch::Hatched if false => Swatch::Point(hatch_colors(self.colormap).0),", GREY_LIB),
    ("golden-neighbourhood-too-wide", "src/render/golden.rs", "            let near = (-1..=1).any(|dy: i64| {", "            let near = (-2..=2).any(|dy: i64| {", GREY_LIB),
    ("golden-neighbourhood-too-wide-across", "src/render/golden.rs", "                (-1..=1).any(|dx: i64| {", "                (-2..=2).any(|dx: i64| {", GREY_LIB),
    ("reduced-missing-row-ignored", "src/map/mod.rs", "is_some_and(|n| u64::from(n[cell]) < per_cell);", "is_some_and(|n| u64::from(n[cell]) < 1);", GREY_LIB),
    ("hatched-cell-reason-named", "src/map/mod.rs", "            let grey = *f & FLAG_DIVERGED == 0;", "            let grey = true;", GREY_LIB),
    ("own-reason-ignored", "src/map/mod.rs", "        if judged && self.own.is_some() {", "        if judged && self.own.is_some() && false {", GREY_LIB),
    ("invalid-hidden-by-own-reason", "src/map/mod.rs", "        let judged = s.is_some_and(|s| !matches!(s, Status::Invalid | Status::Undetermined));", "        let judged = s.is_some();", GREY_LIB),
    ("grey-label-not-drawn", "src/map/mod.rs", "        heat.no_value_label = no_value.label();\n        (heat.above_label", "        (heat.above_label", GREY_LIB),
    ("mean-of-bound-unnamed", "src/map/mod.rs", "                no_value.mean_of_bound |= !mean.is_finite();", "", GREY_LIB),
]

# The review of the shipped sweeps' maps (2026-12-24): subtitles, captions, units, signs.
REVIEW_LIB = ["map::", "render::plot::"]
ISSUE11_REVIEW = [
    ("subtitle-one-line", "src/render/plot.rs", "pub(crate) const SUBTITLE_LINES: usize = 3;", "pub(crate) const SUBTITLE_LINES: usize = 1;", REVIEW_LIB),
    ("subtitle-comma-dropped", "src/render/plot.rs", "            lines.push(format!(\"{line},\"));", "            lines.push(line.clone());", REVIEW_LIB),
    ("heat-subtitle-not-wrapped", "src/render/heatmap.rs", "            super::plot::SUBTITLE_LINES,\n        );", "            1,\n        );", ["render::heatmap::", "map::"]),
    ("caption-without-speed", "src/map/mod.rs", "    let quantity = format!(\"{quantity}{}\", speed_of(sweep, &m));", "    let quantity = quantity.to_string();", REVIEW_LIB),
    ("dash-unit-written", "src/map/mod.rs", "        \"\" | \"-\" => String::new(),", "        \"\" => String::new(),", REVIEW_LIB),
    ("tangent-as-radius-0", "src/map/mod.rs", "    if key == P::TrackRadius && v == 0.0 {", "    if false {", REVIEW_LIB),
    ("sampled-others-unnamed", "src/map/mod.rs", "            .filter(|k| !shown.contains(&Some(*k)))", "            .filter(|_| false)", REVIEW_LIB),
    ("hysteresis-sequential", "src/scenario/critical_speed.rs", "            // (no hysteresis) must show; on viridis it was one teal among others.\n            colormap: crate::render::Colormap::Diverging,", "            colormap: crate::render::Colormap::Viridis,", REVIEW_LIB),
    ("at-speed-ignored", "src/map/mod.rs", "    let title_speed = if kind.spec().at_speed.contains(&column.name) {", "    let title_speed = if false {", REVIEW_LIB),
    ("plot-without-margin", "src/render/plot.rs", "pub(crate) const MARGIN: f64 = 0.05;", "pub(crate) const MARGIN: f64 = 0.0;", REVIEW_LIB),
    ("legend-fixed-upper-right", "src/render/plot.rs", "        .min_by_key(|&r| covered(r))", "        .min_by_key(|_| 0)", REVIEW_LIB),
    ("legend-ignores-lines", "src/render/plot.rs", "                drawn.extend((1..5).map(|k| {", "                drawn.extend((1..1).map(|k| {", REVIEW_LIB),
    ("empty-series-unnamed-in-legend", "src/render/plot.rs", "            let l = if panel.draws_nothing(s) {", "            let l = if false {", REVIEW_LIB),
    ("empty-series-is-a-break", "src/render/plot.rs", "                !self.draws_nothing(s)\n", "                true\n", REVIEW_LIB),
    ("empty-line-not-in-caption", "src/map/mod.rs", "    if !lines.empty.is_empty() {", "    if false {", REVIEW_LIB),
    ("fine-ticks-scientific", "src/render/plot.rs", "(e >= -4 || (e >= -7 && maxabs >= 100.0 * step))", "(e >= -4)", REVIEW_LIB),
    ("track-lengths-in-mm", "src/map/mod.rs", "        Kind::Real { .. } if LENGTHS_IN_METRES.contains(&key) => Some((\"m\", 1.0)),", "        Kind::Real { .. } if false => Some((\"m\", 1.0)),", REVIEW_LIB),
]

LINES_LIB = ["render::lines::", "render::heatmap::"]
LINES_GPU = ["maps::gpu_and_cpu_draw_the_same_pixels", "maps::a_4096"]
ISSUE11_LINES = [
    ("lines-blend-truncated", "src/render/lines.rs", "color[k] as u32 * c + 128) >> 8", "color[k] as u32 * c) >> 8", LINES_LIB),
    ("lines-perpendicular-scale", "src/render/lines.rs", "((cx * ey - cy * ex).unsigned_abs() * 16) / s.len16", "((cx * ey - cy * ex).unsigned_abs() * 15) / s.len16", LINES_LIB),
    ("lines-last-not-max", "src/render/lines.rs", "cov[i] = cov[i].max(c);", "cov[i] = c;", LINES_LIB),
    ("lines-not-cut", "src/render/lines.rs", "let k = (len / MAX_PIECE).ceil().clamp(1.0, 1e6) as usize;", "let k = 1usize;", LINES_LIB),
    ("lines-not-blended", "src/render/heatmap.rs", "c = super::lines::shade(c, lines, cov[py * w + px]);", "c = super::lines::shade(c, lines, 0 * cov[py * w + px]);", LINES_LIB),
    ("gpu-lines-tile-offset", "shaders/map_cells.wgsl", "atomicMax(&cov[(py - p.ty) * p.tw + (px - p.tx)], c);", "atomicMax(&cov[(py - p.ty) * p.tw + px], c);", LINES_GPU),
    ("gpu-lines-reach", "shaders/map_cells.wgsl", "    let r = p.reach + p.halo;", "    let r = p.reach + p.halo - 64;", LINES_GPU),
]

# The column labels a map names its metric by, the lines' halo, the peak |y| map's boundary.
HALO_LIB = ["render::lines::", "render::heatmap::", "map::", "scenario::"]
ISSUE11_HALO = [
    ("metric-named-by-key", "src/map/mod.rs", "label: format!(\"{} [{}]\", column.label, typeset_unit(unit)),", "label: format!(\"{} [{}]\", column.name, typeset_unit(unit)),", HALO_LIB),
    ("title-names-key", "src/map/mod.rs", "        quantity: column.label,", "        quantity: column.name,", HALO_LIB),
    ("metric-not-scaled", "src/map/mod.rs", "        label: format!(\"{} [{}]\", column.label, typeset_unit(unit)),\n        scale,", "        label: format!(\"{} [{}]\", column.label, typeset_unit(unit)),\n        scale: 1.0,", HALO_LIB),
    ("halo-skipped", "src/render/lines.rs", "    let under = if halo > 0 {", "    let under = if halo > 1 << 20 {", HALO_LIB),
    ("halo-closeness-clamped-to-a-pixel", "src/render/lines.rs", "(r - distance(s, px, py)).clamp(0, r.max(0)) as u32", "(r - distance(s, px, py)).clamp(0, SUBPIXEL) as u32", HALO_LIB),
    ("halo-line-not-inset", "src/render/lines.rs", "m.saturating_sub(halo).min(SUBPIXEL as u32)", "m.min(SUBPIXEL as u32)", HALO_LIB),
    ("halo-width-zero", "src/render/heatmap.rs", "const CONTOUR_HALO: f64 = 0.75;", "const CONTOUR_HALO: f64 = 0.0;", HALO_LIB),
    ("peak-map-without-boundary", "src/scenario/stability_at_speed.rs", "            boundary: Some(VERDICT_BOUNDARY),\n            colormap: crate::render::Colormap::Viridis,", "            boundary: None,\n            colormap: crate::render::Colormap::Viridis,", HALO_LIB),
    ("label-halo-not-drawn", "src/render/heatmap.rs", "        for (dx, dy) in LABEL_HALO {", "        for (dx, dy) in LABEL_HALO.into_iter().take(0) {", HALO_LIB),
    ("subscript-not-lowered", "src/render/font.rs", "        ascent + (SUB_DROP * line_height(scale) as f32).round()", "        ascent", HALO_LIB + ["render::font::"]),
    ("subscript-full-size", "src/render/font.rs", "        PxScale::from(s.y * SUB_SIZE)", "        s", HALO_LIB + ["render::font::"]),
    ("title-chunk-with-marks", "src/map/mod.rs", "(\"Title\".to_string(), crate::render::font::plain(&title)),", "(\"Title\".to_string(), title.clone()),", HALO_LIB),
    ("plain-drops-the-underscore", "src/render/font.rs", "        if s && !sub {\n            out.push('_');", "        if s && !sub && false {\n            out.push('_');", HALO_LIB + ["render::font::"]),
    ("levels-marked-without-lines", "src/render/heatmap.rs", "if let Some((lo, hi)) = range.filter(|_| self.draws_lines()) {", "if let Some((lo, hi)) = range {", HALO_LIB),
    ("beyond-not-read", "src/map/mod.rs", "        match parsed.or_else(|| beyond_value(cols, read.beyond)) {", "        match parsed {", HALO_LIB),
    ("beyond-above-below-swapped", "src/map/mod.rs", "        Some(t) if *t == b.above => Some(f64::INFINITY),", "        Some(t) if *t == b.above => Some(f64::NEG_INFINITY),", HALO_LIB),
    ("beyond-mean-kept", "src/map/mod.rs", "values[p][cell] = if mean.is_finite() { mean } else { f64::NAN };", "values[p][cell] = mean;", HALO_LIB),
    ("beyond-points-not-read", "src/map/mod.rs", "            .or_else(|| beyond_value(cols, beyond))\n", "\n", HALO_LIB),
    ("beyond-legend-always", "src/render/heatmap.rs", "            !label.is_empty()\n                && if scatter {", "            !label.is_empty()\n                || if scatter {", HALO_LIB),
    ("normalize-inf-flat-range-middle", "src/render/heatmap.rs", "    if v.is_infinite() {\n        return v;\n    }", "", HALO_LIB),
    ("linear-map-without-beyond", "src/scenario/linear_stability.rs", "beyond: Some(super::SEARCH_BEYOND),", "beyond: None,", HALO_LIB),
    ("beyond-range-not-reached", "src/map/mod.rs", "        hi = hi.max(s.to * lay.shown.scale);", "        hi = hi.max(s.to);", HALO_LIB),
    ("critical-va-map-without-beyond", "src/scenario/critical_speed.rs", "            beyond: Some(super::Beyond {\n                column: \"linear_search\",\n                ..super::SEARCH_BEYOND\n            }),", "            beyond: None,", HALO_LIB),
    ("linear-search-not-written", "src/scenario/critical_speed.rs", "            linear.search.map_or(Cell::Empty, Cell::Text),\n        )", "            Cell::Empty,\n        )", ["scenarios::critical_speed_bisection"]),
    ("gpu-halo-not-drawn", "shaders/map_cells.wgsl", "    if (halo > 0u) {", "    if (halo > 100000u) {", LINES_GPU),
    ("gpu-halo-line-not-inset", "shaders/map_cells.wgsl", "select(0u, m - halo, m > halo)", "m", LINES_GPU),
]

MARKS_LIB = ["render::plot::", "render::raster::", "map::"]
ISSUE11_MARKS = [
    ("above-mark-points-down", "src/render/plot.rs", "let d = if m == Mark::Above { -1.0 } else { 1.0 };", "let d = if m == Mark::Above { 1.0 } else { -1.0 };", MARKS_LIB),
    ("bound-not-in-y-range", "src/render/plot.rs", "                Mark::Above => bound(&panel.above),", "                Mark::Above => None,", MARKS_LIB),
    ("below-never-marked", "src/render/plot.rs", "} else if y == f64::NEG_INFINITY && panel.below.is_some() {", "} else if false {", MARKS_LIB),
    ("flagged-never-marked", "src/render/plot.rs", "let mark = if s.flagged.get(i) == Some(&true) {", "let mark = if false {", MARKS_LIB),
    ("cross-at-the-top", "src/render/plot.rs", "                Mark::Flagged => Some(bottom),", "                Mark::Flagged => Some(plot.y as f64 + MARK_SIZE),", MARKS_LIB),
    ("marks-not-in-legend", "src/render/plot.rs", "        .filter(|&m| {\n            panel", "        .filter(|&m| false && {\n            panel", MARKS_LIB),
    ("lone-point-a-speck", "src/render/plot.rs", "if (k == 0 || !finite(k - 1)) && !finite(k + 1) {", "if false {", MARKS_LIB),
    ("polygon-coverage-all-or-nothing", "src/render/raster.rs", "hits as f32 / (N * N) as f32", "u32::from(hits > 0) as f32", MARKS_LIB),
    ("map-flags-not-passed", "src/map/mod.rs", "line.flagged = flags.iter().map(|f| f & FLAG_DIVERGED != 0).collect();", "line.flagged = Vec::new();", MARKS_LIB),
    ("map-bound-not-scaled", "src/map/mod.rs", "            value: v * lay.shown.scale,", "            value: v,", MARKS_LIB),
    ("map-bounds-swapped", "src/map/mod.rs", "            above: reach(above, s.to),", "            above: reach(above, s.from),", MARKS_LIB),
    ("markers-never", "src/render/plot.rs", "n > 0 && n * MARKER_SPACING as i64 <= plot_w as i64", "false", MARKS_LIB),
    ("markers-always", "src/render/plot.rs", "n > 0 && n * MARKER_SPACING as i64 <= plot_w as i64", "n > 0", MARKS_LIB),
    ("legend-without-marker", "src/render/plot.rs", "if is_marked(&panel.series[i], plot.w) {", "if false {", MARKS_LIB),
    ("square-as-circle", "src/render/plot.rs", "                let h = 0.86 * r;", "                let h = 0.62 * r;", MARKS_LIB),
    ("line-caption-of-cells", "src/map/mod.rs", "let line_plot = sweep.is_grid() && lay.y.is_none();", "let line_plot = false;", MARKS_LIB),
]

ISSUE11_HATCH = [
    ("diverging-hatched-in-red", "src/render/heatmap.rs", "    if colormap.is_diverging() {\n        (HATCH_DARK, HATCH_LIGHT)", "    if false {\n        (HATCH_DARK, HATCH_LIGHT)", ["render::heatmap::"]),
    ("points-hatch-red-always", "src/render/heatmap.rs", "            let color = if hatched {\n                hatch_colors(self.colormap).0", "            let color = if hatched {\n                DIVERGED_COLOR", ["render::heatmap::", "map::"]),
    ("gpu-table-hatch-of-viridis", "src/render/gpu.rs", "let (dark, light) = hatch_colors(*cm);", "let (dark, light) = hatch_colors(Colormap::Viridis);", ["render::", "maps::gpu_and_cpu_draw_the_same_pixels"]),
]

LABELS_LIB = ["render::clabel::", "render::font::", "render::heatmap::"]
ISSUE11_LABELS = [
    ("label-turned-the-other-way", "src/render/font.rs", "(centre.0 + cos * u - sin * v, centre.1 + sin * u + cos * v)", "(centre.0 + cos * u + sin * v, centre.1 - sin * u + cos * v)", LABELS_LIB),
    ("label-not-upright", "src/render/clabel.rs", "let mut a = ((-dy).atan2(dx) + FRAC_PI_2).rem_euclid(PI) - FRAC_PI_2;", "let mut a = (-dy).atan2(dx);", LABELS_LIB),
    ("label-gap-without-spacing", "src/render/clabel.rs", "let (u, v) = (mid - 0.5 * width - SPACING, mid + 0.5 * width + SPACING);", "let (u, v) = (mid - 0.5 * width, mid + 0.5 * width);", LABELS_LIB),
    ("label-bend-ignored", "src/render/clabel.rs", "(off_end(mid), arc.bend(u, width), from_middle, mid)", "(off_end(mid), 0.0, from_middle, mid)", LABELS_LIB),
    ("label-too-close-ignored", "src/render/clabel.rs", ".find(|c| !near(c.1))", ".find(|c| near(c.1) || true)", LABELS_LIB),
    ("label-fits-ignored", "src/render/clabel.rs", ".filter(|&(_, at, angle)| fits(at, angle))", ".filter(|&(_, at, angle)| fits(at, angle) || true)", LABELS_LIB),
    ("label-between-repeats-first", "src/render/clabel.rs", "let lo = if t > 0 { lo.max(1) } else { lo };", "let lo = if t > 0 { lo } else { lo };", LABELS_LIB),
    ("label-end-not-avoided", "src/render/clabel.rs", "            (off_end(mid), arc.bend(u, width), from_middle, mid)", "            (false, arc.bend(u, width), from_middle, mid)", LABELS_LIB),
    ("label-line-not-broken", "src/render/heatmap.rs", "lab.pieces.iter().map(|p| p.as_slice()),", "[pts.as_slice()],", LABELS_LIB),
]

ISSUE11_CLEAR = [
    ("clear-ignored", "src/render/heatmap.rs", "&& cl.clear(id, at, angle, tw + CONTOUR_WIDTH, th)", "&& (cl.clear(id, at, angle, tw + CONTOUR_WIDTH, th) || true)", LABELS_LIB),
    ("clear-no-margin", "src/render/clabel.rs", "if off <= m && !visit(", "if off <= 0.0 && !visit(", LABELS_LIB),
    ("clear-margin-per-axis", "src/render/clabel.rs", "if off <= m && !visit(", "if (u.abs() - 0.5 * w).max(v.abs() - 0.5 * h) <= m && !visit(", LABELS_LIB),
    ("label-own-line-ignored", "src/render/clabel.rs", ".any(|s| meets_box(s[0], s[1], at, angle, width, height))", ".any(|s| false && meets_box(s[0], s[1], at, angle, width, height))", LABELS_LIB),
    ("clear-sparse-samples", "src/render/clabel.rs", "(len / (0.5 * self.side))", "(len / (4.0 * self.side))", LABELS_LIB),
    ("clear-label-not-taken", "src/render/clabel.rs", "            self.cells[i] = TAKEN;", "            let _ = i;", LABELS_LIB),
    ("clear-last-line-wins", "src/render/clabel.rs", "                        _ => TAKEN,", "                        _ => mark,", LABELS_LIB),
]

AXES_LIB = ["render::heatmap::", "map::"]
ISSUE11_AXES = [
    ("ticks-uneven-as-even", "src/render/heatmap.rs", "            let names = if evenly_spaced(&u) {", "            let names = if true || evenly_spaced(&u) {", AXES_LIB),
    ("ticks-even-as-uneven", "src/render/heatmap.rs", "            let names = if evenly_spaced(&u) {", "            let names = if false && evenly_spaced(&u) {", AXES_LIB),
    ("ticks-even-tolerance-too-tight", "src/render/heatmap.rs", "<= 1e-6 * span.abs())", "<= 0.0 * span.abs())", AXES_LIB),
    ("unit-not-typeset", "src/map/mod.rs", "    u.replace('*', \"·\")", "    u.to_string()", AXES_LIB),
    ("grid-point-exact-only", "src/map/mod.rs", "        let first = hits.next()?;", "        let first = hits.next().filter(|_| false)?;", AXES_LIB),
    ("grid-point-ambiguous-taken", "src/map/mod.rs", "        hits.next().is_none().then_some(first)", "        Some(first)", AXES_LIB),
    ("tick-labels-not-distinct", "src/render/heatmap.rs", "    if short.windows(2).all(|w| w[0] != w[1]) {", "    if true {", AXES_LIB),
    ("unit-damping-factor-wrong", "src/map/mod.rs", "\"N*m*s/rad\" => (\"kN*m*s/rad\", 1e-3),", "\"N*m*s/rad\" => (\"kN*m*s/rad\", 1e-2),", AXES_LIB),
]

# Issue 11, quantities named on the figure and the verdict's stability boundary.
NAMES_LIB = ["map::", "params::", "render::plot::", "render::heatmap::"]
ISSUE11_NAMES = [
    ("axis-label-is-key", "src/map/mod.rs", "        spec.label.to_string()\n", "        a.key.key().to_string()\n", NAMES_LIB),
    ("axis-label-with-unit-is-key", "src/map/mod.rs", "format!(\"{} [{}]\", spec.label, typeset_unit(&unit))", "format!(\"{} [{}]\", a.key.key(), typeset_unit(&unit))", NAMES_LIB),
    ("choice-not-shown", "src/map/mod.rs", "_ => params::shown_choice(&params::format_value(key, v)).to_string(),", "_ => params::format_value(key, v),", NAMES_LIB),
    ("shown-choice-not-read", "src/params.rs", "*n == t || shown_choice(n) == t", "*n == t", NAMES_LIB),
    ("bool-shown-as-true-false", "src/map/mod.rs", "(if v != 0.0 { \"on\" } else { \"off\" }).to_string()", "(if v != 0.0 { \"true\" } else { \"false\" }).to_string()", NAMES_LIB),
    ("chunk-names-labels", "src/map/mod.rs", "        Naming::Keys => sweep.axes[k].key.key(),", "        Naming::Keys => sweep.axes[k].key.spec().label,", NAMES_LIB),
    ("caption-without-key", "src/map/mod.rs", "let named = |a: &ShownAxis| format!(\"{} ({})\", a.key.spec().label, a.key.key());", "let named = |a: &ShownAxis| a.key.spec().label.to_string();", NAMES_LIB),
    ("plot-subtitle-not-drawn", "src/render/plot.rs", "        if !self.subtitle.is_empty() {\n            let t = fit_text(&self.subtitle, bounds.w - 2 * PAD);\n            draw_centered(&mut canvas, bounds.w / 2, top, &t, NOTE);", "        if false && !self.subtitle.is_empty() {\n            let t = fit_text(&self.subtitle, bounds.w - 2 * PAD);\n            draw_centered(&mut canvas, bounds.w / 2, top, &t, NOTE);", NAMES_LIB),
    ("boundary-lines-dropped", "src/render/heatmap.rs", "for line in contour_lines(field, nx, ny, level) {", "for line in contour_lines(field, nx, ny, level).into_iter().take(0) {", NAMES_LIB),
    ("boundary-not-kept-clear", "src/render/heatmap.rs", "                    cl.add_line(id, &pts, line.closed);\n                }\n                whole(&mut lines, pts, line.closed);", "                    let _ = cl;\n                }\n                whole(&mut lines, pts, line.closed);", NAMES_LIB),
    ("boundary-legend-one-side", "src/render/heatmap.rs", "                            && c.iter().any(|&v| v < level)", "                            || c.iter().any(|&v| v < level)", NAMES_LIB),
    ("verdict-read-inverted", "src/map/mod.rs", "        \"true\" => Some(1.0),\n        \"false\" => Some(0.0),", "        \"true\" => Some(0.0),\n        \"false\" => Some(1.0),", NAMES_LIB),
    ("boundary-over-asked-levels", "src/map/mod.rs", "        (Levels::Default, Some(Boundary::Flag { column, legend })) => Some((column, legend)),", "        (_, Some(Boundary::Flag { column, legend })) => Some((column, legend)),", NAMES_LIB),
    ("boundary-not-set-on-the-map", "src/map/mod.rs", "                heat.boundary = Some(BoundaryLine {", "                let _ = Some(BoundaryLine {", NAMES_LIB),
    ("boundary-field-not-passed", "src/map/mod.rs", "                boundary: fields.next().unwrap_or_default(),", "                boundary: fields.next().map(|_| Vec::new()).unwrap_or_default(),", NAMES_LIB),
    ("legend-tie-rule-differs", "src/render/heatmap.rs", "                            && c.iter().any(|&v| v >= level)", "                            && c.iter().any(|&v| v > level)", NAMES_LIB),
    ("legend-ignores-categories", "src/render/heatmap.rs", "        self.draws_lines()\n            && panels.iter()", "        true\n            && panels.iter()", NAMES_LIB),
    ("legend-ignores-holes", "src/render/heatmap.rs", "                        c.iter().all(|v| v.is_finite())\n", "                        c.iter().any(|v| v.is_finite())\n", NAMES_LIB),
    ("growth-zero-drawn-too", "src/map/mod.rs", "            (Some(Boundary::Flag { .. }), _) => Vec::new(),", "            (Some(Boundary::Flag { .. }), _) => vec![0.0],", NAMES_LIB),
]

SUBNORMAL_LIB = ["verdict::"]
SUBNORMAL_IT = ["metrics::regression_a_rate_below_f32_s_normal_range_is_left_empty_and_named"]
ISSUE11_SUBNORMAL = [
    ("rate-from-any-nonzero", "src/verdict.rs", "    let resolved = |a: f64| a >= RESOLVED_AMPLITUDE;", "    let resolved = |a: f64| a > 0.0;", SUBNORMAL_LIB),
    ("smallest-normal-excluded", "src/verdict.rs", "    let resolved = |a: f64| a >= RESOLVED_AMPLITUDE;", "    let resolved = |a: f64| a > RESOLVED_AMPLITUDE;", SUBNORMAL_LIB),
    ("f64-normal-range", "src/verdict.rs", "pub const RESOLVED_AMPLITUDE: f64 = f32::MIN_POSITIVE as f64;", "pub const RESOLVED_AMPLITUDE: f64 = f64::MIN_POSITIVE;", SUBNORMAL_LIB),
    ("rate-checks-one-window", "src/verdict.rs", "(resolved(a) && resolved(b)).then(", "resolved(b).then(", SUBNORMAL_LIB),
    ("frequency-unguarded", "src/verdict.rs", "        frequency: (turns(2) >= 2.0 && span > 0.0 && resolved(a2))", "        frequency: (turns(2) >= 2.0 && span > 0.0)", SUBNORMAL_LIB),
]
ISSUE11_SUBNORMAL_IT = [
    ("map-grey-unexplained", "src/scenario/stability_at_speed.rs", "            empty: Some(\"decayed below f32's normal range\"),", "            empty: None,", SUBNORMAL_IT),
    ("rate-from-any-nonzero-it", "src/verdict.rs", "    let resolved = |a: f64| a >= RESOLVED_AMPLITUDE;", "    let resolved = |a: f64| a > 0.0;", SUBNORMAL_IT),
]
REVIEW2_LIB = ["verdict::", "map::"]
ISSUE11_REVIEW2 = [
    ("undetermined-rate-kept", "src/verdict.rs", "        j.growth_rate = None;\n        return j;", "        return j;", REVIEW2_LIB),
    ("slice-place-unsaid", "src/map/mod.rs", "                n => format!(\"{at} (slice {} of {n})\", i + 1),", "                _ => at,", REVIEW2_LIB),
    ("slice-place-from-zero", "src/map/mod.rs", "                n => format!(\"{at} (slice {} of {n})\", i + 1),", "                n => format!(\"{at} (slice {} of {n})\", i),", REVIEW2_LIB),
    ("caption-radius-0-unexplained", "src/map/mod.rs", "        return format!(\"{said} (tangent track)\");", "        return said;", REVIEW2_LIB),
    ("search-range-unsaid", "src/map/mod.rs", "            \" (searched from {} to {} km/h)\",", "            \" ({} to {} km/h)\",", REVIEW2_LIB),
]
ISSUE11_REVIEW2_IT = [
    ("index-page-unmodified", "src/map/mod.rs", "            build_name(&m.railsweep, &m.commit, &m.commit_dirty),\n        ),\n    ]", "            format!(\"{} ({})\", m.railsweep, m.commit),\n        ),\n    ]", ["maps::regression_the_index_page_names_a_modified_build_as_its_maps_do"]),
]
MODEL_LIB = ["map::", "render::plot::"]
ISSUE11_MODEL = [
    ("profiles-unnamed", "src/map/mod.rs", "    if geometry == 0.0 {\n        &CONE", "    if true {\n        &CONE", MODEL_LIB),
    ("swept-switch-named-twice", "src/map/mod.rs", "            .filter(|p| !set.contains(p) && !sweep.axes.iter().any(|a| a.key == **p))", "            .filter(|p| !set.contains(p))", MODEL_LIB),
    ("set-switch-named-twice", "src/map/mod.rs", "            .filter(|p| !set.contains(p) && !sweep.axes.iter().any(|a| a.key == **p))", "            .filter(|p| !sweep.axes.iter().any(|a| a.key == **p))", MODEL_LIB),
    ("model-unnamed", "src/map/mod.rs", "            .map(|&p| setting(p, sweep.base.get(p))),\n    );", "            .map(|&p| setting(p, sweep.base.get(p)))\n            .take(0),\n    );", MODEL_LIB),
    ("semicolon-no-break", "src/render/plot.rs", "[\", \", \"; \"].iter()", "[\", \"].iter()", MODEL_LIB),
]
LINEAR_LIB = ["map::"]
ISSUE11_LINEAR = [
    ("linear-note-dropped", "src/map/mod.rs", "    if column.over == Over::LinearModel {", "    if false {", LINEAR_LIB),
    ("linear-saturated-kept", "src/stability.rs", "            P::ContactModel => p.choice(k) == 1,", "            P::ContactModel => false,", LINEAR_LIB),
    ("linear-swept-unsaid", "src/map/mod.rs", "            Some(_) => Some(format!(\"{} (swept)\", name(p))),", "            Some(_) => None,", LINEAR_LIB),
    ("linear-clutch-mixed-as-stuck", "src/map/mod.rs", "            n if n == torques.len() =>", "            n if n > 0 =>", LINEAR_LIB),
    ("linear-clutch-unsaid", "src/map/mod.rs", "    if dcw {\n        let torques", "    if false {\n        let torques", LINEAR_LIB),
    ("linear-va-unmarked", "src/scenario/critical_speed.rs", "        meaning: \"linear critical speed V_A from the eigenvalues of the linear model (as linear_stability's critical_speed) over the same range; empty unless its search found one\",\n        over: Over::LinearModel,", "        meaning: \"linear critical speed V_A from the eigenvalues of the linear model (as linear_stability's critical_speed) over the same range; empty unless its search found one\",\n        over: Over::Nothing,", LINEAR_LIB),
]
SLOPES_LIB = ["render::heatmap::", "map::"]
ISSUE11_SLOPES = [
    ("slopes-symmetric", "src/render/heatmap.rs", "                    (true, true) => (-neg, pos),", "                    (true, true) => (-neg.max(pos), neg.max(pos)),", SLOPES_LIB),
    ("slopes-no-mirror", "src/render/heatmap.rs", "                    _ => (-neg.max(pos), neg.max(pos)),", "                    _ => (-neg, pos),", SLOPES_LIB),
    ("slopes-upper-by-lower", "src/render/heatmap.rs", "            0.5 * (1.0 + v / self.hi)\n", "            0.5 * (1.0 - v / self.lo)\n", SLOPES_LIB),
    ("slopes-unsigned-centred", "src/render/heatmap.rs", "            if self.centred() && lo < 0.0 && hi > 0.0 {", "            if self.colormap.is_diverging() && lo < 0.0 && hi > 0.0 {", SLOPES_LIB),
    ("slopes-ticks-one-scale", "src/render/heatmap.rs", "    if !centred || lo == -hi {\n        return linear_ticks", "    if true {\n        return linear_ticks", SLOPES_LIB),
    ("slopes-zero-twice", "src/render/heatmap.rs", ".filter(|t| t.frac > 0.5)", ".filter(|t| t.frac >= 0.5)", SLOPES_LIB),
    ("slopes-whole-bar-density", "src/render/heatmap.rs", "    let most = (tick_target(len) / 2).max(2);", "    let most = tick_target(len);", SLOPES_LIB),
    ("slopes-caption-unsaid", "src/map/mod.rs", "    if let Some((lo, hi)) = shows.two_slopes {", "    if let Some((lo, hi)) = None::<(f64, f64)> {", SLOPES_LIB),
]
MARKS_LIB = ["render::heatmap::", "map::"]
ISSUE11_MARKS2 = [
    ("marks-not-drawn", "src/render/heatmap.rs", "                if dotted {\n                    draw_marks", "                if false {\n                    draw_marks", MARKS_LIB),
    ("marks-rows-not-flipped", "src/render/heatmap.rs", "                    plot.y as f64 + mid(ny - 1 - iy, ny, h),", "                    plot.y as f64 + mid(iy, ny, h),", MARKS_LIB),
    ("marks-hide-hatching", "src/render/heatmap.rs", "    match flag & !FLAG_MARKED {", "    match flag {", MARKS_LIB),
    ("marks-on-empty-cells", "src/map/mod.rs", "            if v > 0.0 && shown {", "            if v > 0.0 {", MARKS_LIB),
    ("marks-always-max", "src/map/mod.rs", "        Reduce::Slice => Reduce::Slice,\n        _ => Reduce::Max,", "        _ => Reduce::Max,", MARKS_LIB),
    ("marks-dotted-when-small", "src/render/heatmap.rs", "            && plot.h as usize / ny >= MARK_MIN_CELL as usize", "            || plot.h as usize / ny >= MARK_MIN_CELL as usize", MARKS_LIB),
    ("marks-caption-unsaid", "src/map/mod.rs", "        Some(k) if k.dotted => marks.push(format!(\"{dots}: {}\", k.legend)),", "        Some(k) if k.dotted => {}", MARKS_LIB),
    ("marks-no-caveat-on-vb", "src/scenario/critical_speed.rs", "            column: \"critical_speed\",\n            caveat: Some(RATE_CAVEAT),", "            column: \"critical_speed\",\n            caveat: None,", MARKS_LIB),
]
POINT_MARKS_LIB = ["a_marked_point_takes_a_white_dot", "a_marked_scattered_point", "regression_rate_sensitive_points"]
# The verdict over four pairs of windows (irregular DCW hunting) and the quiet track.
VERDICT_BURSTS = [
    ("bursts-last-two-pairs-only", "src/verdict.rs", ".take_while(|&k| k + 2 >= NEWEST || start(k) >= quiet)", ".take(2)", ["verdict::", "regression_a_dcw_hunting"]),
    ("bursts-old-decay-rule", "src/verdict.rs", "} else if rates.iter().all(|&g| g < -tol) {", "} else if rates[0] < -tol && rates[1] < tol {", ["verdict::", "regression_a_dcw_hunting"]),
    ("bursts-growing-last-pair", "src/verdict.rs", "j.status = if rates.iter().all(|&g| g > tol) {", "j.status = if rates[0] > tol {", ["verdict::"]),
    ("quiet-ignored", "src/verdict.rs", "k + 2 >= NEWEST || start(k) >= quiet", "k + 2 >= NEWEST || start(k) >= 0.0", ["verdict::", "stability_at_speed_columns_match"]),
    ("quiet-last-two-not-kept", "src/verdict.rs", "k + 2 >= NEWEST || start(k) >= quiet", "start(k) >= quiet", ["verdict::"]),
    ("quiet-rear-wheelset-ahead", "src/verdict.rs", "((end - rear) / veh.v).max(0.0)", "((end + rear) / veh.v).max(0.0)", ["verdict::"]),
    ("quiet-bump-dropped", "src/verdict.rs", "end = end.max(t.irr_start + 1.0 / t.irr_inv_len);", "end = end.max(0.0);", ["verdict::"]),
    ("quiet-curve-dropped", "src/verdict.rs", "end = end.max(t.s_end);", "end = end.max(0.0);", ["verdict::", "stability_at_speed_columns_match"]),
    ("kept-amp-not-shifted", "src/physics/accumulators.rs", "a.amp[k] = crate::choose!(R, last, a.amp[k + 1], a.amp[k]);", "a.amp[k] = crate::choose!(R, last, a.amp[k], a.amp[k]);", ["verdict_windows_match"]),
    ("kept-turns-not-shifted", "src/physics/accumulators.rs", "a.turns[k] = crate::choose!(R, last, a.turns[k + 1], a.turns[k]);", "a.turns[k] = crate::choose!(R, last, a.turns[k], a.turns[k]);", ["verdict_windows_match"]),
]

ISSUE11_POINT_MARKS = [
    ("pmarks-line-dot-not-drawn", "src/render/plot.rs", "            super::heatmap::draw_point_dot(canvas, at, mark_clip);\n", "", POINT_MARKS_LIB),
    ("pmarks-line-marker-not-enlarged", "src/render/plot.rs", "                    let r = super::heatmap::MARKED_POINT_RADIUS;\n                    canvas.fill_polygon", "                    let r = MARKER_RADIUS;\n                    canvas.fill_polygon", POINT_MARKS_LIB),
    ("pmarks-line-empty-dotted", "src/render/plot.rs", "            f64::NEG_INFINITY => Some((x, panel.below.as_ref()?.value, Some(Mark::Below))),\n            _ => None,", "            f64::NEG_INFINITY => Some((x, panel.below.as_ref()?.value, Some(Mark::Below))),\n            _ => Some((x, 0.0, None)),", POINT_MARKS_LIB),
    ("pmarks-line-no-triangle", "src/render/plot.rs", "            f64::INFINITY => Some((x, panel.above.as_ref()?.value, Some(Mark::Above))),", "            f64::INFINITY => None,", POINT_MARKS_LIB),
    ("pmarks-line-no-legend-row", "src/render/plot.rs", "        .chain(caveat.then_some(Mark::Caveat))\n", "", POINT_MARKS_LIB),
    ("pmarks-line-unnamed-dotted", "src/render/plot.rs", "    let named = !panel.marked_label.is_empty();", "    let named = true;", POINT_MARKS_LIB),
    ("pmarks-points-not-dotted", "src/render/heatmap.rs", "            if self.point_is_marked(i) {", "            if false {", POINT_MARKS_LIB),
    ("pmarks-points-empty-dotted", "src/render/heatmap.rs", "            .is_some_and(|p| p.3 & FLAG_MARKED != 0 && !p.2.is_nan() && hatching(p.3) == 0)", "            .is_some_and(|p| p.3 & FLAG_MARKED != 0 && hatching(p.3) == 0)", POINT_MARKS_LIB),
    ("pmarks-points-by-cell-size", "src/render/heatmap.rs", "        let dotted = shows.marked && (scatter || self.dots_fit(boxes[0]));", "        let dotted = shows.marked && self.dots_fit(boxes[0]);", POINT_MARKS_LIB),
    ("pmarks-map-line-unread", "src/map/mod.rs", "            line.marked = field.iter().map(|&f| f > 0.0).collect();", "            line.marked = Vec::new();", POINT_MARKS_LIB),
    ("pmarks-map-points-unflagged", "src/map/mod.rs", "        let flag = hatch | if marked { FLAG_MARKED } else { 0 };", "        let flag = hatch;", POINT_MARKS_LIB),
    ("pmarks-map-points-empty-flagged", "src/map/mod.rs", "            .is_some_and(|f| f > 0.0)\n            && !v.is_nan();", "            .is_some_and(|f| f > 0.0);", POINT_MARKS_LIB),
    ("pmarks-map-line-caption-unsaid", "src/map/mod.rs", "            marks: caveat_marks(&m, p.caveated_points(), true),", "            marks: None,", POINT_MARKS_LIB),
]
# rate_spread (2026-12-25): the spread of the judged pairs' growth rates.
SPREAD_LIB = ["verdict::", "stability_at_speed::", "map::tests::a_map_states_the_stretch"]
RATE_SPREAD = [
    ("spread-max-only", "src/verdict.rs", "j.rate_spread = Some(hi - lo);", "j.rate_spread = Some(hi);", SPREAD_LIB),
    ("spread-hi-is-min", "src/verdict.rs", "(lo.min(g), hi.max(g))", "(lo.min(g), hi.min(g))", SPREAD_LIB),
    ("spread-of-one-pair", "src/verdict.rs", "if rates.len() >= 2 && j.growth_rate.is_some() {", "if !rates.is_empty() && j.growth_rate.is_some() {", SPREAD_LIB),
    ("spread-kept-when-short", "src/verdict.rs", "        j.growth_rate = None;\n        j.rate_spread = None;\n", "        j.growth_rate = None;\n", SPREAD_LIB),
    ("spread-column-reads-growth", "src/scenario/stability_at_speed.rs", ".set(\"rate_spread\", Cell::opt(j.rate_spread))", ".set(\"rate_spread\", Cell::opt(j.growth_rate))", SPREAD_LIB),
    ("spread-stretch-two-windows", "src/map/mod.rs", "span(last(k as u64)),", "span(last(2)),", SPREAD_LIB),
    ("columns-by-place", "src/map/mod.rs", "        .iter()\n        .map(|c| {\n            let name = header_name(c);\n            cells.iter().position(|h| *h == name)\n        })\n", "        .iter()\n        .enumerate()\n        .map(|(k, c)| {\n            let _ = header_name(c);\n            (k < cells.len()).then_some(k)\n        })\n", ["regression_an_older_result"]),
    ("columns-unchecked", "src/cli/render.rs", "    map::check_columns(&dir, &sweep, &specs, only, &computed_by).map_err(UsageError)?;\n", "", ["regression_an_older_result"]),
    ("spread-without-quiet", "src/verdict.rs", "        .take_while(|&k| k + 2 >= NEWEST || start(k) >= quiet)\n        .map_while(rate)\n        .collect();\n    if rates.len() >= 2 && j.growth_rate.is_some() {\n        let (lo, hi) = rates\n", "        .take_while(|&k| k + 2 >= NEWEST || start(k) >= quiet)\n        .map_while(rate)\n        .collect();\n    if rates.len() >= 2 && j.growth_rate.is_some() {\n        let all: Vec<f64> = (0..NEWEST).filter_map(rate).collect();\n        let (lo, hi) = all\n", SPREAD_LIB),
]

LISTS = {"rate-spread": RATE_SPREAD, "verdict-bursts": VERDICT_BURSTS, "issue11-point-marks": ISSUE11_POINT_MARKS, "issue11-marks2": ISSUE11_MARKS2, "issue11-linear": ISSUE11_LINEAR, "issue11-slopes": ISSUE11_SLOPES, "issue11-model": ISSUE11_MODEL, "issue11-review2": ISSUE11_REVIEW2, "issue11-review2-it": ISSUE11_REVIEW2_IT, "issue11-subnormal": ISSUE11_SUBNORMAL, "issue11-subnormal-it": ISSUE11_SUBNORMAL_IT, "issue11-hatch2": ISSUE11_HATCH2, "issue11-hatch2-gpu": ISSUE11_HATCH2_GPU, "issue11-windows": ISSUE11_WINDOWS, "issue11-windows-table": ISSUE11_WINDOWS_TABLE, "issue11-limit": ISSUE11_LIMIT, "issue11-markers": ISSUE11_MARKERS, "issue11-yrange": ISSUE11_YRANGE, "issue11-ticks": ISSUE11_TICKS, "issue11-scales": ISSUE11_SCALES, "issue11-review": ISSUE11_REVIEW, "issue11-grey": ISSUE11_GREY, "issue11-stub": ISSUE11_STUB, "issue11-captions": ISSUE11_CAPTIONS, "issue11-shown": ISSUE11_SHOWN, "issue11-hatch": ISSUE11_HATCH, "issue11-marks": ISSUE11_MARKS, "issue11-halo": ISSUE11_HALO, "issue11-names": ISSUE11_NAMES, "issue11-axes": ISSUE11_AXES, "issue11-clear": ISSUE11_CLEAR, "issue11-labels": ISSUE11_LABELS, "issue11-maps": ISSUE11_MAPS, "issue11-lines": ISSUE11_LINES, "issue10-table": ISSUE10_TABLE, "issue10-wheels": ISSUE10_WHEELS, "issue10": ISSUE10, "issue10-ramp": ISSUE10_RAMP, "issue10-control": ISSUE10_CONTROL, "issue10-curving": ISSUE10_CURVING, "issue10-columns": ISSUE10_COLUMNS, "issue10-sampling": ISSUE10_SAMPLING, "issue9-loads": ISSUE9_LOADS, "issue7": ISSUE7, "issue8": ISSUE8, "issue8b": ISSUE8B, "issue9": ISSUE9, "issue9-named": ISSUE9_NAMED, "issue9-profiles": ISSUE9_PROFILES}


def run(cmd, timeout):
    try:
        r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
        return r.returncode, r.stdout + r.stderr
    except subprocess.TimeoutExpired:
        return 124, "timeout"


def tests(filters, timeout, targets=()):
    cmd = ["cargo", "test", "--release", *targets, "--"] + filters
    return run(cmd, timeout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--list", default="issue7")
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--timeout", type=int, default=1500)
    ap.add_argument("--lib", action="store_true",
                    help="run the targeted tests of the library's unit-test build only (cargo test --lib: "
                         "no build of the CPU lanes' specialised instantiations); a survivor still meets the full suite")
    args = ap.parse_args()
    env_ok = os.environ.get("RAILSWEEP_REQUIRE_GPU")
    if not env_ok:
        print("note: RAILSWEEP_REQUIRE_GPU is not set; GPU mutants may survive by skipping", file=sys.stderr)
    results = []
    for mid, path, old, new, filters in LISTS[args.list]:
        if args.only and mid not in args.only:
            continue
        full = os.path.join(ROOT, path)
        text = open(full).read()
        if text.count(old) != 1:
            results.append((mid, "NOT APPLIED", f"pattern found {text.count(old)} times"))
            print(f"{mid}: NOT APPLIED", flush=True)
            continue
        open(full, "w").write(text.replace(old, new))
        t0 = time.time()
        try:
            rc, out = tests(filters, args.timeout, ["--lib"] if args.lib else [])
            how = "targeted"
            if rc == 0:
                rc, out = tests([], args.timeout)
                how = "full suite"
        finally:
            subprocess.run(["git", "checkout", "--", path], cwd=ROOT)
        if rc == 124 and out == "timeout":
            # Not caught: the tests did not finish (a machine shared with a build or CI
            # can take longer than --timeout); run it again with a longer one.
            verdict = "TIMED OUT"
        elif "error[E" in out and "could not compile" in out:
            verdict = "DOES NOT COMPILE"
        elif rc == 0:
            verdict = "SURVIVED"
        else:
            verdict = "caught"
        failed = [l.split()[1] for l in out.splitlines() if l.startswith("test ") and l.endswith("FAILED")]
        results.append((mid, verdict, f"{how}, {time.time() - t0:.0f} s; failing: {', '.join(failed[:3])}"))
        print(f"{mid}: {verdict} ({results[-1][2]})", flush=True)
    print()
    print("| mutant | result | how |")
    print("|---|---|---|")
    for mid, v, how in results:
        print(f"| `{mid}` | {v} | {how} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
