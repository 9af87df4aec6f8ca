//! One conformance suite, instantiated for every back end (cubecl style): each check
//! compares a back end's batch results with the f64 oracle or a closed form.

use railsweep::consistency::{compare, fresh_seed, random_batch, Tolerances};
use railsweep::engine::{Backend, Run};
use railsweep::params::{Params, P};
use railsweep::physics::dynamics::{integrate, State, StepConsts};
use railsweep::physics::vehicle::{ws, WS_STRIDE};
use railsweep::physics::Vehicle;

fn vehicles(ps: &[Params]) -> Vec<Vehicle<f32>> {
    ps.iter()
        .map(|p| Vehicle::<f32>::from_params(p).unwrap())
        .collect()
}

/// Cho & Kwak's tram with Table 1 as printed (no secondary damping: the preset's
/// calibrated 1e5 N·s/m removed, docs/presets.md), so that the cases below hunt and
/// reach the flange where they are meant to, with `kv` applied.
fn base(kv: &[(&str, &str)]) -> Params {
    let mut p = railsweep::presets::params("cho-kwak-2012").unwrap();
    p.set_text("secondary.cx", "0").unwrap();
    p.set_text("secondary.cy", "0").unwrap();
    for (k, v) in kv {
        p.set_text(k, v).unwrap();
    }
    p
}

/// f64 oracle: the state after `steps` steps from `y0` on every wheelset, and the
/// windowed peak |y| of wheelset 1.
fn oracle(p: &Params, steps: u32, y0: f64) -> ([f64; 40], f64) {
    let veh = Vehicle::<f64>::from_params(p).unwrap();
    let h = StepConsts::new(p.get(P::TimeStep));
    let mut s = State::zero();
    for i in 0..veh.config.n_ws() {
        s.x[i * WS_STRIDE + ws::Y] = y0;
    }
    let mut peak = 0.0_f64;
    let window = steps - steps / 4;
    integrate(&veh, &h, &mut s, 0, steps, |k, st| {
        // accumulators see the state at the start of each step: steps window..steps-1
        if k >= window && k < steps {
            peak = peak.max(st.x[ws::Y].abs());
        }
    })
    .unwrap();
    (s.x, peak)
}

pub fn f32_batch_follows_f64_oracle(b: &mut dyn Backend) {
    // Stable variants of every configuration: every wheelset's y and yaw at the end of
    // the f32 batch follow the f64 oracle to 1e-5 of the largest |y|. After 0.06 s the
    // motion is still of the order of the disturbance (asserted), so an end state of 0
    // or any other fabricated value cannot pass.
    let mut ps = Vec::new();
    for vehicle in ["wheelset", "bogie", "half_car", "full_car", "two_axle"] {
        for kind in ["solid", "irw", "dcw"] {
            ps.push(base(&[
                ("vehicle", vehicle),
                ("wheelset.kind", kind),
                ("speed", "15"),
                ("solver.time_step", "2e-4"),
                ("contact.model", "saturated"),
            ]));
        }
    }
    let steps = 300;
    let run = Run::new(steps, 0.003, 0.005);
    let res = b.run(&vehicles(&ps), &run, &mut |_| {}).unwrap();
    let mut worst = 0.0f64;
    for (p, r) in ps.iter().zip(&res) {
        let what = railsweep::consistency::describe(p);
        assert!(!r.diverged, "{what}");
        let (x, _) = oracle(p, steps, 0.005);
        let n_ws = railsweep::physics::config_of(p).n_ws();
        let scale = (0..n_ws)
            .map(|i| x[i * WS_STRIDE + ws::Y].abs())
            .fold(0.0, f64::max);
        assert!(
            scale > 1e-4,
            "{what}: the oracle's |y| has decayed to {scale}: the check would be weak"
        );
        for i in 0..n_ws {
            for k in [ws::Y, ws::PSI] {
                let n = i * WS_STRIDE + k;
                let rel = (r.state[n] as f64 - x[n]).abs() / scale;
                worst = worst.max(rel);
                assert!(
                    rel < 1e-5,
                    "{what}: state {n}: f32 {} vs f64 {} ({rel:.2e} of {scale:.3e})",
                    r.state[n],
                    x[n]
                );
            }
        }
    }
    println!("f32 batch vs f64 oracle after {steps} steps: worst |difference| {worst:.3e} of the largest |y|");
}

pub fn results_do_not_depend_on_batch_order(b: &mut dyn Backend) {
    let ps = random_batch(7, 60);
    let run = Run::new(300, 0.003, 0.005);
    let v = vehicles(&ps);
    let forward = b.run(&v, &run, &mut |_| {}).unwrap();
    let mut rev = v.clone();
    rev.reverse();
    let mut backward = b.run(&rev, &run, &mut |_| {}).unwrap();
    backward.reverse();
    for (i, (x, y)) in forward.iter().zip(&backward).enumerate() {
        assert_eq!(x.diverged, y.diverged, "variant {i}");
        for k in 0..40 {
            assert_eq!(
                x.state[k].to_bits(),
                y.state[k].to_bits(),
                "variant {i} state {k}"
            );
        }
    }
}

pub fn diverging_variant_is_flagged_and_others_unaffected(b: &mut dyn Backend) {
    let stable = base(&[("vehicle", "bogie"), ("speed", "20")]);
    let wild = base(&[
        ("vehicle", "bogie"),
        ("speed", "150"),
        ("wheel.conicity", "0.4"),
        ("primary.kx", "2e5"),
    ]);
    let run = Run::new(4000, 0.003, 0.005);
    let alone = b
        .run(&vehicles(std::slice::from_ref(&stable)), &run, &mut |_| {})
        .unwrap();
    let mixed = b
        .run(&vehicles(&[wild, stable.clone()]), &run, &mut |_| {})
        .unwrap();
    assert!(mixed[0].diverged && mixed[0].diverged_step > 0 && mixed[0].diverged_step < 4000);
    assert!(!mixed[1].diverged);
    assert_eq!(
        alone[0].state.map(f32::to_bits),
        mixed[1].state.map(f32::to_bits)
    );
    let tol = railsweep::verdict::DEFAULT_GROWTH_TOLERANCE;
    let status = |r| railsweep::verdict::judge_variant(r, &run, &stable, tol).status;
    assert_eq!(status(&mixed[0]), railsweep::verdict::Status::Diverged);
    assert_ne!(status(&mixed[1]), railsweep::verdict::Status::Diverged);
}

pub fn windowed_peak_matches_oracle(b: &mut dyn Backend) {
    // A hunting (unstable, flange-limited) bogie: the windowed peak |y| accumulator against
    // the f64 oracle's history.
    let p = base(&[
        ("vehicle", "bogie"),
        ("speed", "80"),
        ("flange.enabled", "true"),
        ("contact.model", "saturated"),
    ]);
    // 8 s: verdict windows of 1 s hold about three periods of the hunting motion.
    let run = Run::new(16000, 0.003, 0.005);
    let r = b
        .run(&vehicles(std::slice::from_ref(&p)), &run, &mut |_| {})
        .unwrap();
    let (_, peak) = oracle(&p, 16000, 0.005);
    let got = r[0].accum[0] as f64;
    println!("peak |y1| over the window: batch {got:.6e} m, f64 oracle {peak:.6e} m");
    assert!(peak > 0.009, "the case hunts into the flange");
    assert!((got - peak).abs() < 1e-3 * peak);
    let j = railsweep::verdict::judge_variant(&r[0], &run, &p, 0.01);
    assert_eq!(j.status.unstable(), Some(true), "{j:?}");
}

/// f64 oracle of every accumulator: the same loop as the batch back ends, in f64.
pub(crate) fn oracle_accum(
    p: &Params,
    run: &Run,
) -> [f64; railsweep::physics::accumulators::N_ACCUM] {
    use railsweep::physics::accumulators::{accumulate, Accum};
    use railsweep::physics::dynamics::{clutch_modes_update, rk4_step_probe, Probe};
    let veh = Vehicle::<f64>::from_params(p).unwrap();
    let mut s = State::<f64>::zero();
    for i in 0..veh.config.n_ws() {
        s.x[i * WS_STRIDE + ws::Y] = run.disturbance as f64;
    }
    let mut acc = Accum::<f64>::new();
    let mut probe = Probe::zero();
    let mut k = [[0.0; 40]; 3];
    for n in 0..run.steps {
        let t = n as f64 * veh.step.dt;
        // Written independently of the back ends: copy the start state and accumulate
        // after the step instead of in the first-stage callback.
        let x0 = s.x;
        rk4_step_probe::<f64, _, true>(
            &veh,
            veh.config,
            &veh.step,
            t,
            &mut s,
            None,
            &mut k,
            &mut probe,
            |_, _| {},
        );
        accumulate(
            &mut acc,
            &veh,
            veh.config,
            &x0,
            &probe,
            t,
            railsweep::physics::accumulators::StepFlags::new(n >= run.window_start, run.edge(n)),
            run.threshold as f64,
        );
        clutch_modes_update(&veh, veh.config, &mut s);
    }
    acc.to_flat()
}

pub fn every_accumulator_matches_f64_oracle(b: &mut dyn Backend) {
    // Stable and flange-hunting variants of several configurations, on a curve with an
    // irregularity: every accumulator of the f32 batch against the f64 oracle.
    let names = railsweep::physics::accumulators::accum_names();
    let mut ps = Vec::new();
    for (vehicle, kind) in [
        ("bogie", "solid"),
        ("full_car", "irw"),
        ("bogie", "dcw"),
        ("two_axle", "solid"),
    ] {
        for (speed, cg) in [("12", "0"), ("60", "1.5")] {
            ps.push(base(&[
                ("vehicle", vehicle),
                ("wheelset.kind", kind),
                ("speed", speed),
                // the quasi-static wheel loads: Y/Q per wheel, max_unload
                ("vehicle.cg_height", cg),
                ("vehicle.roll_flexibility", "0.1"),
                ("solver.time_step", "2e-4"),
                ("contact.model", "saturated"),
                ("flange.enabled", "true"),
                ("track.radius", "-400"),
                ("track.lead_in", "5"),
                ("track.entry_transition", "10"),
                ("track.curve_length", "50"),
                ("track.cant", "0.05"),
                ("irregularity.amplitude", "2mm"),
                ("irregularity.start", "2"),
            ]));
        }
    }
    let run = Run::new(3000, 0.003, 0.005);
    let res = b.run(&vehicles(&ps), &run, &mut |_| {}).unwrap();
    for (p, r) in ps.iter().zip(&res) {
        assert!(!r.diverged, "{}", railsweep::consistency::describe(p));
        let o = oracle_accum(p, &run);
        for (k, (name, _)) in names.iter().enumerate() {
            let (got, want) = (r.accum[k] as f64, o[k]);
            let dt = p.get(P::TimeStep);
            let ok = if ["t_cross", "t_first_turn", "t_last_turn"].contains(&name.as_str()) {
                // a crossing or a sign change may fall one step earlier or later in f32
                (got - want).abs() <= 2.0 * dt + 1e-9
            } else if name == "turn_span" {
                (got - want).abs() <= 4.0 * dt + 1e-9
            } else if name.starts_with("turns") || name == "turn_count" || name == "vy_sign" {
                // sign changes of a velocity passing through ~0 may differ by one
                (got - want).abs() <= 1.0
            } else {
                (got - want).abs() <= 1e-3 * want.abs() + 1e-9
            };
            assert!(
                ok,
                "{}: {name} f32 {got} vs f64 {want}",
                railsweep::consistency::describe(p)
            );
        }
    }
}

/// The quickstart grid: Cho & Kwak's bogie with linear creep and no flange (a linear
/// model), 16 conicities from 0.02 to 0.4 x 16 primary longitudinal stiffnesses from
/// 1e5 to 1e8 N/m (log), at 120 km/h.
/// The run length `run` derives for the variants `ps` [steps]: the slowest one's
/// `verdict::min_duration`, at least `plan::MIN_DERIVED_DURATION`.
fn derived_steps(ps: &[Params]) -> u32 {
    ps.iter()
        .map(|p| {
            let d = railsweep::verdict::min_duration(p)
                .unwrap()
                .max(railsweep::plan::MIN_DERIVED_DURATION);
            (d / p.get(P::TimeStep)).ceil() as u32
        })
        .max()
        .unwrap()
}

fn linear_grid() -> Vec<Params> {
    let mut ps = Vec::new();
    for i in 0..16 {
        for j in 0..16 {
            let mut p = base(&[("vehicle", "bogie")]);
            p.set(P::Conicity, 0.02 + (0.4 - 0.02) * i as f64 / 15.0)
                .unwrap();
            p.set(P::PrimaryKx, 1e5 * 1e3f64.powf(j as f64 / 15.0))
                .unwrap();
            p.set(P::Speed, 120.0 / 3.6).unwrap();
            assert!(
                railsweep::cli::outside_linear_model(&p).is_empty(),
                "a linear model"
            );
            ps.push(p);
        }
    }
    ps
}

pub fn linear_verdict_agrees_with_eigenvalues(b: &mut dyn Backend) {
    // On a linear model the time-domain verdict must be the eigenvalue verdict for every
    // variant whose speed is more than 2 % away from its linear critical speed; and the
    // measured growth rate of the oscillation amplitude must be the largest real part
    // of the eigenvalues (two independent methods: RK4 in f32 on the back end, and the
    // f64 Jacobian's spectrum).
    use railsweep::stability;
    use railsweep::verdict::{self, Status};
    let ps = linear_grid();
    let steps = derived_steps(&ps);
    let run = Run::new(steps, 0.003, 0.005);
    let res = b.run(&vehicles(&ps), &run, &mut |_| {}).unwrap();
    let speed = 120.0 / 3.6;
    let (mut compared, mut near, mut rates, mut worst_rate) = (0, 0, 0, (0.0f64, 0.0, 0.0));
    let mut counts = std::collections::BTreeMap::new();
    for (p, r) in ps.iter().zip(&res) {
        let what = railsweep::consistency::describe(p);
        let sigma = stability::modes(p, speed).unwrap()[0].real;
        let crit = stability::critical_speed(p, 1.0, 150.0).unwrap();
        let j = verdict::judge_variant(r, &run, p, verdict::DEFAULT_GROWTH_TOLERANCE);
        *counts.entry(j.status.name()).or_insert(0) += 1;
        if crit
            .critical_speed_m_s
            .is_some_and(|vc| (speed - vc).abs() <= 0.02 * vc)
        {
            near += 1;
            continue;
        }
        compared += 1;
        assert_eq!(
            j.status.unstable(),
            Some(sigma > 0.0),
            "{what}: time domain {j:?}, eigenvalues max Re = {sigma:.5} 1/s, V_crit = {:?} m/s",
            crit.critical_speed_m_s
        );
        if j.status != Status::Diverged && j.amplitude.unwrap() > verdict::AMPLITUDE_FLOOR {
            let g = j.growth_rate.unwrap();
            let err = (g - sigma).abs();
            rates += 1;
            if err > worst_rate.0 {
                worst_rate = (err, g, sigma);
            }
            assert!(
                err <= 0.1 * sigma.abs() + 0.01,
                "{what}: growth rate {g:.5} 1/s vs max Re(lambda) {sigma:.5} 1/s"
            );
        }
    }
    println!(
        "{} variants x {steps} steps: {counts:?}; {compared} compared with the eigenvalue verdict, {near} within 2 % of V_crit left out; growth rate vs max Re(lambda) on {rates}: worst |difference| {:.4} 1/s ({:.4} vs {:.4})",
        ps.len(),
        worst_rate.0,
        worst_rate.1,
        worst_rate.2
    );
    assert!(compared >= 200, "only {compared} variants compared");
    assert!(
        counts.get("decaying").copied().unwrap_or(0) > 50,
        "both verdicts occur: {counts:?}"
    );
}

/// The time-domain verdict against the eigenvalue verdict on every vehicle configuration
/// and wheelset kind, not only the bogie of [`linear_verdict_agrees_with_eigenvalues`]:
/// fresh random linear variants (linear creep, no flange, a DCW's clutch stuck), each
/// group run for the length `run` derives for it. Two independent methods: RK4 in `f32`
/// with the windowed amplitudes, and the `f64` Jacobian's spectrum. A variant whose
/// largest real part is within twice the growth tolerance of zero is left out (the
/// verdict may call a motion that slow either way); so are those of a multi-body IRW
/// vehicle, whose least-damped non-neutral mode is that slow. The CPU back end runs it;
/// the GPU's results are the CPU's bits on lavapipe (`gpu_and_cpu_agree_on_a_fresh_random_batch`).
/// Measured when it was written (seed 5, 48 a group): 622 of 720 compared, none
/// disagreeing or undetermined, at the derived length and at four times it.
#[test]
fn the_verdict_agrees_with_the_eigenvalues_on_every_configuration() {
    use railsweep::consistency::SplitMix64;
    use railsweep::stability;
    use railsweep::verdict::{self, DEFAULT_GROWTH_TOLERANCE as TOL};
    let seed = test_seed();
    let mut rng = SplitMix64(seed);
    let mut cpu = railsweep::engine::cpu::CpuBackend::default();
    let (mut compared, mut left_out, mut rates) = (0, 0, 0);
    let mut worst = (0.0f64, String::new());
    for vehicle in ["wheelset", "bogie", "half_car", "full_car", "two_axle"] {
        for kind in ["solid", "irw", "dcw"] {
            let mut ps = Vec::new();
            let mut tries = 0;
            while ps.len() < 24 {
                tries += 1;
                assert!(
                    tries < 10_000,
                    "{vehicle}/{kind}: no valid linear variant drawn"
                );
                let mut p = railsweep::presets::params("cho-kwak-2012").unwrap();
                for (k, v) in [
                    ("vehicle", vehicle),
                    ("wheelset.kind", kind),
                    ("contact.model", "linear"),
                    ("flange.enabled", "false"),
                ] {
                    p.set_text(k, v).unwrap();
                }
                p.set(P::Conicity, rng.uniform(0.02, 0.4)).unwrap();
                p.set(P::Speed, rng.uniform(5.0, 60.0)).unwrap();
                p.set(P::PrimaryKx, rng.log_uniform(1e5, 2e7)).unwrap();
                p.set(P::PrimaryKy, rng.log_uniform(1e5, 1e7)).unwrap();
                if kind == "dcw" {
                    // stuck: the linear model's clutch (stability::clutch_stuck)
                    p.set(P::ClutchStickTorque, 1e9).unwrap();
                    p.set(P::ClutchSlipTorque, 1e9).unwrap();
                    p.set(P::TimeStep, 2e-4).unwrap();
                }
                if stability::left_out(&p).is_empty()
                    && railsweep::simulate::check_time_step(&p).is_ok()
                {
                    ps.push(p);
                }
            }
            let steps = derived_steps(&ps);
            let run = Run::new(steps, 0.003, 0.005);
            let res = cpu.run(&vehicles(&ps), &run, &mut |_| {}).unwrap();
            let mut here = 0;
            for (i, (p, r)) in ps.iter().zip(&res).enumerate() {
                let what = format!(
                    "seed {seed}, {vehicle}/{kind} variant {i}: {}",
                    railsweep::consistency::describe(p)
                );
                let sigma = stability::modes(p, p.get(P::Speed))
                    .unwrap()
                    .iter()
                    .filter(|m| !m.neutral)
                    .map(|m| m.real)
                    .fold(f64::NEG_INFINITY, f64::max);
                if sigma.abs() < 2.0 * TOL {
                    left_out += 1;
                    continue;
                }
                here += 1;
                let j = verdict::judge_variant(r, &run, p, TOL);
                assert_eq!(
                    j.status.unstable(),
                    Some(sigma > 0.0),
                    "{what}: time domain {j:?} over {steps} steps, eigenvalues max Re = {sigma:.5} 1/s"
                );
                if let (Some(g), Some(a)) = (j.growth_rate, j.amplitude) {
                    if a > verdict::AMPLITUDE_FLOOR {
                        rates += 1;
                        let err = (g - sigma).abs();
                        if sigma > 0.0 && err > worst.0 {
                            worst = (err, format!("{what}: {g:.4} vs {sigma:.4} 1/s"));
                        }
                        // Growing: the growing mode dominates once the others have
                        // decayed, and its rate is read. Decaying: the least-damped mode
                        // need not dominate yet (an IRW bogie's slowest mode is barely
                        // excited by the lateral offset; measured up to 0.11 1/s faster
                        // than it), but no run decays more slowly than it.
                        let bound = 0.1 * sigma.abs() + TOL;
                        assert!(
                            if sigma > 0.0 {
                                err <= bound
                            } else {
                                g <= sigma + bound
                            },
                            "{what}: growth rate {g:.5} 1/s vs max Re(lambda) {sigma:.5} 1/s"
                        );
                    }
                }
            }
            println!("{vehicle}/{kind}: {steps} steps, {here} of 24 compared");
            compared += here;
        }
    }
    println!(
        "{compared} compared, {left_out} within {} 1/s of neutral left out; growth rate vs max Re(lambda) on {rates}: worst |difference| of a growing one {:.4} 1/s ({})",
        2.0 * TOL,
        worst.0,
        worst.1
    );
    // The solid and DCW groups (10 of 15) are never all near neutral.
    assert!(compared >= 200, "only {compared} variants compared");
}

macro_rules! conformance {
    ($backend:ident, $with:path) => {
        mod $backend {
            #[test]
            fn f32_batch_follows_f64_oracle() {
                $with(
                    concat!(stringify!($backend), "::f32_batch_follows_f64_oracle"),
                    |b| super::f32_batch_follows_f64_oracle(b),
                );
            }
            #[test]
            fn results_do_not_depend_on_batch_order() {
                $with(
                    concat!(
                        stringify!($backend),
                        "::results_do_not_depend_on_batch_order"
                    ),
                    |b| super::results_do_not_depend_on_batch_order(b),
                );
            }
            #[test]
            fn diverging_variant_is_flagged_and_others_unaffected() {
                $with(
                    concat!(stringify!($backend), "::diverging_variant_is_flagged"),
                    |b| super::diverging_variant_is_flagged_and_others_unaffected(b),
                );
            }
            #[test]
            fn every_accumulator_matches_f64_oracle() {
                $with(
                    concat!(
                        stringify!($backend),
                        "::every_accumulator_matches_f64_oracle"
                    ),
                    |b| super::every_accumulator_matches_f64_oracle(b),
                );
            }
            #[test]
            fn linear_verdict_agrees_with_eigenvalues() {
                $with(
                    concat!(
                        stringify!($backend),
                        "::linear_verdict_agrees_with_eigenvalues"
                    ),
                    |b| super::linear_verdict_agrees_with_eigenvalues(b),
                );
            }
            #[test]
            fn windowed_peak_matches_oracle() {
                $with(
                    concat!(stringify!($backend), "::windowed_peak_matches_oracle"),
                    |b| super::windowed_peak_matches_oracle(b),
                );
            }
        }
    };
}

conformance!(cpu, crate::backends::with_cpu);
conformance!(cpu_scalar, crate::backends::with_cpu_scalar);
conformance!(gpu, crate::backends::with_gpu);

/// `RAILSWEEP_SEED` when set (to rerun a failure), else a fresh seed; printed.
fn test_seed() -> u64 {
    let seed = std::env::var("RAILSWEEP_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(fresh_seed);
    println!("seed {seed} (rerun: RAILSWEEP_SEED={seed})");
    seed
}

/// The GPU back end runs on lavapipe, where the CPU's bits are required.
fn on_lavapipe(gpu: &dyn Backend) -> bool {
    gpu.name().contains("llvmpipe")
}

/// The tolerance of a GPU-vs-CPU comparison on this adapter (docs/consistency.md): bit
/// identity on lavapipe, issue 3's bound on a hardware GPU.
fn gpu_tolerance(gpu: &dyn Backend) -> Tolerances {
    if on_lavapipe(gpu) {
        Tolerances::bit_identical()
    } else {
        Tolerances::default()
    }
}

#[test]
fn gpu_and_cpu_agree_on_a_fresh_random_batch() {
    // What docs/consistency.md claims: on lavapipe every state, accumulator, clutch mode,
    // divergence step and verdict of a fresh random batch is bit-identical with the CPU
    // back end. On a hardware adapter (not yet measured) issue 3's bound applies instead:
    // states within 4 ULP, accumulators within 1e-5 relative, identical verdicts.
    let seed = test_seed();
    let ps = random_batch(seed, 1080);
    let v = vehicles(&ps);
    let configs: Vec<_> = v.iter().map(|x| x.config).collect();
    let run = Run::new(2000, 0.003, 0.005);
    crate::backends::with_both("gpu_and_cpu_agree_on_a_fresh_random_batch", |cpu, gpu| {
        let a = cpu.run(&v, &run, &mut |_| {}).unwrap();
        let b = gpu.run(&v, &run, &mut |_| {}).unwrap();
        let report = compare(
            &cpu.name(),
            &gpu.name(),
            &ps,
            &configs,
            &a,
            &b,
            &run,
            gpu_tolerance(gpu),
        );
        println!(
            "seed {seed}, requirement: {}\n{report}",
            if on_lavapipe(gpu) {
                "bit identity (lavapipe)"
            } else {
                "4 ULP / 1e-5 (hardware GPU)"
            }
        );
        assert!(report.passed(), "seed {seed}");
    });
}

#[test]
fn gpu_kernels_baked_for_one_configuration_give_the_cpu_bits() {
    // The kernels with a configuration's switches baked in (engine::gpu::Bake) against
    // the CPU, on the configurations of a fresh random batch: the eight with the most
    // variants, up to 30 variants each.
    let seed = test_seed();
    let all = random_batch(seed, 3000);
    let mut by_cfg: std::collections::HashMap<_, Vec<Params>> = Default::default();
    for p in all {
        by_cfg
            .entry(railsweep::physics::config_of(&p))
            .or_default()
            .push(p);
    }
    let mut groups: Vec<_> = by_cfg.into_iter().collect();
    groups.sort_by_key(|(c, ps)| (std::cmp::Reverse(ps.len()), format!("{c:?}")));
    let ps: Vec<Params> = groups
        .iter()
        .take(8)
        .flat_map(|(_, ps)| ps.iter().take(30).cloned())
        .collect();
    let v = vehicles(&ps);
    let configs: Vec<_> = v.iter().map(|x| x.config).collect();
    let run = Run::new(1500, 0.003, 0.005);
    crate::backends::with_gpu("gpu_kernels_baked_for_one_configuration", |gpu| {
        use railsweep::engine::gpu::Bake;
        use railsweep::engine::kernel::Target;
        let a = railsweep::engine::cpu::CpuBackend::default()
            .run(&v, &run, &mut |_| {})
            .unwrap();
        gpu.bake = Bake::Always;
        let b = gpu.run(&v, &run, &mut |_| {});
        gpu.bake = Bake::Never;
        let b = b.unwrap();
        let kernels = gpu.kernels();
        for (c, _) in groups.iter().take(8) {
            assert!(
                kernels.contains(&Target::Config(*c)),
                "seed {seed}: no baked kernel for {c:?}"
            );
        }
        let report = compare(
            "cpu",
            &gpu.name(),
            &ps,
            &configs,
            &a,
            &b,
            &run,
            gpu_tolerance(gpu),
        );
        println!(
            "seed {seed}, {} variants of 8 configurations\n{report}",
            ps.len()
        );
        assert!(report.passed(), "seed {seed}");
    });
}

#[test]
fn gpu_tiers_a_busy_configuration_up_to_its_own_kernel() {
    // Under Bake::Tiered a configuration that keeps running gets its own kernel once it
    // has run for as long as its shape's kernel took to compile; the results stay the
    // CPU's before and after. Bounded: 90 s of runs.
    let ps: Vec<Params> = (0..1024)
        .map(|i| {
            base(&[
                ("vehicle", "bogie"),
                (
                    "wheel.conicity",
                    &format!("{}", 0.05 + 0.3 * i as f64 / 1024.0),
                ),
                ("contact.model", "linear"),
            ])
        })
        .collect();
    let v = vehicles(&ps);
    let cfg = v[0].config;
    let run = Run::new(1000, 0.003, 0.005);
    let cpu = railsweep::engine::cpu::CpuBackend::default()
        .run(&v, &run, &mut |_| {})
        .unwrap();
    crate::backends::with_gpu("gpu_tiers_a_busy_configuration", |gpu| {
        use railsweep::engine::gpu::Bake;
        use railsweep::engine::kernel::Target;
        gpu.bake = Bake::Tiered;
        let t0 = std::time::Instant::now();
        let mut runs = 0;
        let outcome = loop {
            let baked_before = gpu.kernels().contains(&Target::Config(cfg));
            let r = gpu.run(&v, &run, &mut |_| {});
            runs += 1;
            let r = match r {
                Ok(r) => r,
                Err(e) => break Err(format!("{e:#}")),
            };
            for (i, (a, b)) in cpu.iter().zip(&r).enumerate() {
                if on_lavapipe(gpu) {
                    assert_same_bits(a, b, &format!("run {runs}, variant {i}"));
                }
            }
            if baked_before {
                break Ok(());
            }
            if t0.elapsed().as_secs() > 90 {
                break Err(format!("no baked kernel after {runs} runs"));
            }
        };
        gpu.bake = Bake::Never;
        println!(
            "baked after {runs} runs, {:.1} s",
            t0.elapsed().as_secs_f64()
        );
        outcome.unwrap();
    });
}

#[test]
fn gpu_batches_in_flight_together_give_the_cpu_bits_finished_in_any_order() {
    // Two batches started before either is finished (each split into jobs of 37, so the
    // two buffer sets are reused while batches are in flight) give what each gives
    // alone, whichever is finished first.
    let seed = test_seed();
    let ps = random_batch(seed, 150);
    let v = vehicles(&ps);
    let (va, vb) = v.split_at(90);
    let run = Run::new(300, 0.003, 0.005);
    let mut cpu = railsweep::engine::cpu::CpuBackend::default();
    let ca = cpu.run(va, &run, &mut |_| {}).unwrap();
    let cb = cpu.run(vb, &run, &mut |_| {}).unwrap();
    crate::backends::with_gpu("gpu_batches_in_flight_together", |g| {
        g.set_max_chunk(Some(37));
        let mut got = Vec::new();
        for later_first in [false, true] {
            let a = g.start(va, &run, &mut |_| {}).unwrap();
            let b = g.start(vb, &run, &mut |_| {}).unwrap();
            let mut seen = Vec::new();
            let (ra, rb) = if later_first {
                let rb = g.finish(b, &mut |p| seen.push(p.done)).unwrap();
                (g.finish(a, &mut |_| {}).unwrap(), rb)
            } else {
                let ra = g.finish(a, &mut |p| seen.push(p.done)).unwrap();
                (ra, g.finish(b, &mut |_| {}).unwrap())
            };
            assert!(
                seen.windows(2).all(|w| w[0] <= w[1]),
                "progress is monotone"
            );
            let n = if later_first { 60 } else { 90 };
            assert_eq!(seen.last().copied(), Some(n * 300));
            got.push((ra, rb));
        }
        g.set_max_chunk(None);
        let lavapipe = on_lavapipe(g);
        let pairs = got.iter().flat_map(|(ra, rb)| [(&ca, ra), (&cb, rb)]);
        for (want, got) in pairs {
            assert_eq!(want.len(), got.len());
            for (i, (x, y)) in want.iter().zip(got).enumerate() {
                if lavapipe {
                    assert_same_bits(x, y, &format!("seed {seed} variant {i}"));
                } else {
                    assert_eq!(x.diverged, y.diverged, "seed {seed} variant {i}");
                }
            }
        }
    });
}

#[test]
fn cpu_lanes_reproduce_the_scalar_path_bit_for_bit() {
    // Lanes of 8 (with a partial last group and every configuration) against one
    // variant at a time.
    let seed = test_seed();
    let ps = random_batch(seed, 203);
    let v = vehicles(&ps);
    let run = Run::new(800, 0.003, 0.005);
    let a = railsweep::engine::cpu::CpuBackend { scalar: true }
        .run(&v, &run, &mut |_| {})
        .unwrap();
    let b = railsweep::engine::cpu::CpuBackend::default()
        .run(&v, &run, &mut |_| {})
        .unwrap();
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_same_bits(x, y, &format!("seed {seed} variant {i}"));
    }
}

/// Two results are the same bits: divergence step, every state, accumulator and mode.
fn assert_same_bits(
    a: &railsweep::engine::VariantResult,
    b: &railsweep::engine::VariantResult,
    ctx: &str,
) {
    assert_eq!(a.diverged_step, b.diverged_step, "{ctx}");
    assert_eq!(
        a.state.map(f32::to_bits),
        b.state.map(f32::to_bits),
        "{ctx}"
    );
    assert_eq!(
        a.accum.map(f32::to_bits),
        b.accum.map(f32::to_bits),
        "{ctx}"
    );
    assert_eq!(
        a.modes.map(f32::to_bits),
        b.modes.map(f32::to_bits),
        "{ctx}"
    );
}

#[test]
fn gpu_chunking_by_limits_gives_the_same_bits() {
    // A batch split into chunks of 37 (as a small device's buffer limits would split it)
    // against one chunk: identical results, in input order.
    let ps = random_batch(11, 150);
    let v = vehicles(&ps);
    let run = Run::new(200, 0.003, 0.005);
    crate::backends::with_gpu("gpu_chunking_by_limits_gives_the_same_bits", |g| {
        let whole = g.run(&v, &run, &mut |_| {}).unwrap();
        g.set_max_chunk(Some(37));
        let mut seen = Vec::new();
        let chunked = g.run(&v, &run, &mut |p| seen.push(p.done)).unwrap();
        g.set_max_chunk(None);
        assert!(
            seen.windows(2).all(|w| w[0] <= w[1]),
            "progress is monotone"
        );
        assert_eq!(*seen.last().unwrap(), 150 * 200);
        for (i, (a, b)) in whole.iter().zip(&chunked).enumerate() {
            assert_eq!(
                a.state.map(f32::to_bits),
                b.state.map(f32::to_bits),
                "variant {i}"
            );
            assert_eq!(
                a.accum.map(f32::to_bits),
                b.accum.map(f32::to_bits),
                "variant {i}"
            );
        }
    });
}

#[test]
fn empty_batch_gives_no_results_on_both_back_ends() {
    let run = Run::new(10, 0.003, 0.005);
    crate::backends::with_both("empty_batch_gives_no_results_on_both_back_ends", |c, g| {
        assert!(c.run(&[], &run, &mut |_| {}).unwrap().is_empty());
        assert!(g.run(&[], &run, &mut |_| {}).unwrap().is_empty());
    });
}

/// Every lane instruction set this CPU has (AVX-512: 16 lanes over compile-time vehicle
/// shapes; AVX2: 8 lanes, the same; baseline: 8 portable lanes, configuration at run
/// time) against the one-variant-at-a-time reference, bit for bit, on a fresh batch.
#[test]
fn every_lane_instruction_set_reproduces_the_scalar_path() {
    use railsweep::engine::lanes::integrate_lanes_with;
    use railsweep::engine::{groups, integrate_variant};
    let seed = test_seed();
    let ps = random_batch(seed, 150);
    let v = vehicles(&ps);
    let run = Run::new(700, 0.003, 0.005);
    let reference: Vec<_> = v.iter().map(|x| integrate_variant(x, &run)).collect();
    for (isa, width) in [("avx512", 16), ("avx2", 8), ("baseline", 8)] {
        let mut compared = 0;
        'groups: for (_, idx) in groups(&v) {
            for chunk in idx.chunks(width) {
                let vs: Vec<&Vehicle<f32>> = chunk.iter().map(|&i| &v[i]).collect();
                let Some(got) = integrate_lanes_with(isa, &vs, &run) else {
                    println!("{isa}: not on this CPU, not compared");
                    break 'groups;
                };
                for (&i, r) in chunk.iter().zip(&got) {
                    let ctx = format!("{isa}, seed {seed}, variant {i}: {:?}", v[i].config);
                    assert_same_bits(r, &reference[i], &ctx);
                    compared += 1;
                }
            }
        }
        println!("{isa}: {compared} variants bit-identical with the scalar path");
    }
}
