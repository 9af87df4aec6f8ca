//! Physics checks against closed-form answers and independent methods.

use railsweep::params::{Params, P};
use railsweep::physics::dynamics::{integrate, State, StepConsts};
use railsweep::physics::vehicle::{ws, WS_STRIDE};
use railsweep::physics::Vehicle;
use railsweep::stability;

fn set(p: &mut Params, kv: &[(&str, &str)]) {
    for (k, v) in kv {
        p.set_text(k, v).unwrap_or_else(|e| panic!("{e}"));
    }
}

/// The classical Wickens wheelset: no gravitational stiffness, gyroscopic, spin or
/// roll-rate terms, no damping.
fn wickens_wheelset() -> Params {
    let mut p = Params::default();
    set(
        &mut p,
        &[
            ("vehicle", "wheelset"),
            ("wheelset.kind", "solid"),
            ("contact.gravitational_stiffness", "false"),
            ("contact.roll_creepage", "false"),
            ("wheelset.gyroscopic", "false"),
            ("creep.lateral_spin", "0"),
            ("creep.spin", "0"),
            ("primary.cx", "0"),
            ("primary.cy", "0"),
        ],
    );
    p
}

/// Cho & Kwak's tram bogie with Table 1 as printed: the preset without its calibrated
/// secondary damping (docs/presets.md), so that the bogie has its linear critical
/// speed of 146.5 km/h in range.
fn cho_kwak_table_1() -> Params {
    let mut p = railsweep::presets::params("cho-kwak-2012").unwrap();
    set(&mut p, &[("secondary.cx", "0"), ("secondary.cy", "0")]);
    p
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn klingel_wavelength_from_eigenvalues_and_time_history() {
    let mut p = wickens_wheelset();
    set(
        &mut p,
        &[
            ("primary.kx", "0"),
            ("primary.ky", "0"),
            ("wheel.conicity", "0.2"),
            ("wheel.radius", "0.45"),
            ("wheel.contact_half_gauge", "0.75"),
            ("speed", "1"),
            ("solver.time_step", "1e-4"),
        ],
    );
    let (r0, b, lam) = (0.45_f64, 0.75_f64, 0.2_f64);
    let klingel = 2.0 * std::f64::consts::PI * (r0 * b / lam).sqrt();
    // Eigenvalues: the oscillatory mode's wavelength V / f.
    let modes = stability::modes(&p, 1.0).unwrap();
    let osc = modes
        .iter()
        .find(|m| m.frequency_hz > 0.0)
        .expect("an oscillatory mode");
    let from_eig = 1.0 / osc.frequency_hz;
    println!("Klingel {klingel:.5} m, eigenvalues {from_eig:.5} m");
    assert!(
        rel(from_eig, klingel) < 0.005,
        "eigen wavelength {from_eig}"
    );
    // Time history: distance between successive upward zero crossings of y.
    let veh = Vehicle::<f64>::from_params(&p).unwrap();
    let h = StepConsts::new(1e-4);
    let mut s = State::zero();
    s.x[ws::Y] = 1e-3;
    let mut last = s.x[ws::Y];
    let mut crossings = Vec::new();
    integrate(&veh, &h, &mut s, 0, 300_000, |n, st| {
        let y = st.x[ws::Y];
        if last < 0.0 && y >= 0.0 {
            // linear interpolation of the crossing time
            let t = (n as f64 - 1.0 + (-last) / (y - last)) * 1e-4;
            crossings.push(t);
        }
        last = y;
    })
    .unwrap();
    assert!(crossings.len() >= 3, "{crossings:?}");
    let periods: Vec<f64> = crossings.windows(2).map(|w| w[1] - w[0]).collect();
    let mean = periods.iter().sum::<f64>() / periods.len() as f64;
    let from_sim = mean * 1.0;
    println!(
        "time history {from_sim:.5} m over {} periods",
        periods.len()
    );
    assert!(
        rel(from_sim, klingel) < 0.005,
        "simulated wavelength {from_sim}"
    );
}

/// V² = 4 b r0 (f22 I + f11 b² m)(f11 b² ky + f22 kψ) / [4λ(f22 I + f11 b² m)² − b r0 (m kψ − I ky)²]
pub(crate) fn closed_form_critical_speed(p: &Params) -> Option<f64> {
    let b = p.get(P::HalfGauge);
    let r0 = p.get(P::WheelRadius);
    let lam = p.get(P::Conicity);
    let m = p.get(P::WheelsetMass);
    let i = p.get(P::WheelsetYawInertia);
    let f11 = p.get(P::CreepLongitudinal);
    let f22 = p.get(P::CreepLateral);
    let ky = 2.0 * p.get(P::PrimaryKy);
    let kpsi = 2.0 * p.get(P::PrimaryKx) * p.get(P::PrimaryHalfSpan).powi(2);
    let q = f22 * i + f11 * b * b * m;
    let num = 4.0 * b * r0 * q * (f11 * b * b * ky + f22 * kpsi);
    let den = 4.0 * lam * q * q - b * r0 * (m * kpsi - i * ky).powi(2);
    (den > 0.0).then(|| (num / den).sqrt())
}

#[test]
fn suspended_wheelset_critical_speed_matches_closed_form() {
    // Three parameter sets: Cho & Kwak's wheelset on soft primary springs, a soft-yaw
    // main-line wheelset, and a high-conicity one. (Cho & Kwak's own stiff primary
    // suspension has no critical speed in this model: the denominator is negative.)
    let cases: [&[(&str, &str)]; 3] = [
        &[("primary.kx", "1.2e5"), ("primary.ky", "4.182e5")],
        &[
            ("wheel.conicity", "0.15"),
            ("wheel.radius", "0.45"),
            ("wheel.contact_half_gauge", "0.75"),
            ("wheelset.mass", "1250"),
            ("wheelset.yaw_inertia", "700"),
            ("creep.longitudinal", "1e7"),
            ("creep.lateral", "9e6"),
            ("primary.kx", "2e5"),
            ("primary.ky", "4e5"),
            ("primary.half_span", "1.0"),
        ],
        &[
            ("wheel.conicity", "0.4"),
            ("primary.kx", "3e6"),
            ("primary.ky", "1e6"),
        ],
    ];
    for (n, kv) in cases.iter().enumerate() {
        let mut p = wickens_wheelset();
        set(&mut p, kv);
        let expect = closed_form_critical_speed(&p).expect("case has a critical speed");
        assert!(expect < 300.0);
        let got = stability::critical_speed(&p, 1.0, 300.0).unwrap();
        let v = got.critical_speed_m_s.expect("found a critical speed");
        println!("case {n}: closed form {expect:.3} m/s, eigenvalues {v:.3} m/s");
        assert!(rel(v, expect) < 0.005, "case {n}: {v} vs {expect}");
    }
    // And where the closed form has no real root, the search finds none either.
    let p = wickens_wheelset();
    assert!(closed_form_critical_speed(&p).is_none());
    let got = stability::critical_speed(&p, 1.0, 300.0).unwrap();
    assert_eq!(got.critical_speed_m_s, None, "{got:?}");
    assert!(!got.unstable_at_lowest_speed);
}

/// A DCW whose clutch transmits nothing: no spring, no damper, no torque (the IRW limit).
const FREE_DCW: &[(&str, &str)] = &[
    ("wheelset.kind", "dcw"),
    ("clutch.stick_torque", "0"),
    ("clutch.slip_torque", "0"),
    ("clutch.stiffness", "0"),
    ("clutch.damping", "0"),
];

fn dcw_bogie() -> Params {
    let mut p = Params::default();
    set(
        &mut p,
        &[
            ("vehicle", "bogie"),
            ("wheelset.kind", "dcw"),
            ("wheel.conicity", "0.2"),
        ],
    );
    p
}

#[test]
fn locked_dcw_is_a_solid_axle_in_critical_speed() {
    let mut solid = dcw_bogie();
    set(&mut solid, &[("wheelset.kind", "solid")]);
    let mut locked = dcw_bogie();
    set(
        &mut locked,
        &[
            ("clutch.stick_torque", "1e9"),
            ("clutch.slip_torque", "1e9"),
            ("clutch.stiffness", "1e10"),
            ("clutch.damping", "0"),
        ],
    );
    let a = stability::critical_speed(&solid, 1.0, 150.0).unwrap();
    let b = stability::critical_speed(&locked, 1.0, 150.0).unwrap();
    let (va, vb) = (a.critical_speed_m_s.unwrap(), b.critical_speed_m_s.unwrap());
    println!("solid {va:.3} m/s, locked DCW {vb:.3} m/s");
    assert!(rel(vb, va) < 0.005);
}

#[test]
fn free_dcw_is_irw_in_critical_speed() {
    let mut irw = dcw_bogie();
    set(
        &mut irw,
        &[
            ("wheelset.kind", "irw"),
            ("primary.kx", "2e5"),
            ("wheel.conicity", "0.4"),
        ],
    );
    let mut free = irw.clone();
    set(&mut free, FREE_DCW);
    let a = stability::critical_speed(&irw, 1.0, 150.0).unwrap();
    let b = stability::critical_speed(&free, 1.0, 150.0).unwrap();
    println!("IRW {a:?}\nfree DCW {b:?}");
    assert_eq!(
        a.critical_speed_m_s.is_some(),
        b.critical_speed_m_s.is_some()
    );
    if let (Some(va), Some(vb)) = (a.critical_speed_m_s, b.critical_speed_m_s) {
        assert!(rel(vb, va) < 0.005);
    }
}

/// Runs a time history and returns the lateral displacement of wheelset 1 at each step.
fn history(p: &Params, steps: u32, y0: f64) -> Vec<f64> {
    let veh = Vehicle::<f64>::from_params(p).unwrap();
    let h = StepConsts::new(p.get(P::TimeStep));
    let mut s = State::zero();
    for i in 0..veh.config.n_ws() {
        s.x[i * WS_STRIDE + ws::Y] = y0;
    }
    let mut out = Vec::new();
    integrate(&veh, &h, &mut s, 0, steps, |_, st| out.push(st.x[ws::Y])).unwrap();
    out
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn dcw_limits_in_time_history() {
    // Below the critical speed, from a 5 mm offset: locked DCW vs solid, free DCW vs IRW.
    let mut solid = dcw_bogie();
    set(
        &mut solid,
        &[
            ("wheelset.kind", "solid"),
            ("speed", "25"),
            ("solver.time_step", "2e-5"),
        ],
    );
    let mut locked = solid.clone();
    set(
        &mut locked,
        &[
            ("wheelset.kind", "dcw"),
            ("clutch.stick_torque", "1e9"),
            ("clutch.slip_torque", "1e9"),
            ("clutch.stiffness", "1e8"),
            ("clutch.damping", "0"),
        ],
    );
    let steps = 100_000; // 2 s
    let a = history(&solid, steps, 0.005);
    let b = history(&locked, steps, 0.005);
    let peak = a.iter().fold(0.0_f64, |m, y| m.max(y.abs()));
    let d = max_abs_diff(&a, &b);
    println!("locked DCW vs solid: max |dy| = {d:.3e} m of peak {peak:.3e} m");
    assert!(d < 0.005 * peak);

    let mut irw = solid.clone();
    set(
        &mut irw,
        &[("wheelset.kind", "irw"), ("solver.time_step", "5e-4")],
    );
    let mut free = irw.clone();
    set(&mut free, FREE_DCW);
    let a = history(&irw, 4000, 0.005);
    let b = history(&free, 4000, 0.005);
    let peak = a.iter().fold(0.0_f64, |m, y| m.max(y.abs()));
    let d = max_abs_diff(&a, &b);
    println!("free DCW vs IRW: max |dy| = {d:.3e} m of peak {peak:.3e} m");
    assert!(d <= 0.005 * peak);
}

#[test]
fn dcw_clutch_slips_under_large_wheel_speed_difference_and_sticks_under_small() {
    // A DCW bogie at speed from a 5 mm offset: with M_stick = 500 N m the clutch must
    // slip at some point (the stuck torque of a 5 mm hunting cycle is kN m), with 1e9 never.
    // The series element: its stick test sees K e + d Δω. (In the parallel element the
    // damper carries d Δω outside the clutch, whose stick test sees K e only: the
    // clutch unit tests check that.)
    let count_slips = |stick: &str| {
        let mut p = dcw_bogie();
        set(&mut p, &[("clutch.topology", "series")]);
        // 0.1 ms: the stuck clutch's damping 2d/I_wheel ≈ 5700 1/s needs it (RK4 limit 2.8/5700 s).
        set(
            &mut p,
            &[
                ("speed", "20"),
                ("clutch.stick_torque", stick),
                ("clutch.slip_torque", "400"),
                ("solver.time_step", "1e-4"),
            ],
        );
        let veh = Vehicle::<f64>::from_params(&p).unwrap();
        let h = StepConsts::new(p.get(P::TimeStep));
        let mut s = State::zero();
        s.x[ws::Y] = 0.005;
        s.x[WS_STRIDE + ws::Y] = 0.005;
        let mut slips = 0;
        integrate(&veh, &h, &mut s, 0, 20_000, |_, st| {
            if st.modes[0] != 0.0 {
                slips += 1
            }
        })
        .unwrap();
        slips
    };
    let a = count_slips("500");
    let b = count_slips("1e9");
    println!("steps slipping: M_stick 500 N m -> {a}, 1e9 N m -> {b}");
    assert!(a > 0);
    assert_eq!(b, 0);
}

fn mirrored(p: &Params, sign: f64) -> Vec<[f64; 40]> {
    let veh = Vehicle::<f64>::from_params(p).unwrap();
    let h = StepConsts::new(p.get(P::TimeStep));
    let mut s = State::zero();
    for i in 0..veh.config.n_ws() {
        s.x[i * WS_STRIDE + ws::Y] = sign * 0.004;
        s.x[i * WS_STRIDE + ws::PSI] = sign * 0.001;
    }
    let mut out = Vec::new();
    integrate(&veh, &h, &mut s, 0, 2000, |_, st| out.push(st.x)).unwrap();
    out
}

#[test]
fn mirror_symmetry_every_configuration_and_kind() {
    // Mirroring the initial state (y, ψ → −y, −ψ) mirrors the whole trajectory, for every
    // vehicle, wheelset kind and contact model, with flange contact.
    for vehicle in ["wheelset", "bogie", "half_car", "full_car", "two_axle"] {
        for kind in ["solid", "irw", "dcw"] {
            for model in ["linear", "saturated"] {
                let mut p = Params::default();
                set(
                    &mut p,
                    &[
                        ("vehicle", vehicle),
                        ("wheelset.kind", kind),
                        ("contact.model", model),
                        ("flange.enabled", "true"),
                        ("wheel.conicity", "0.2"),
                        ("speed", "25"),
                    ],
                );
                let a = mirrored(&p, 1.0);
                let b = mirrored(&p, -1.0);
                let mut worst = 0.0_f64;
                let mut scale = 0.0_f64;
                for (xa, xb) in a.iter().zip(&b) {
                    for (u, v) in xa.iter().zip(xb) {
                        worst = worst.max((u + v).abs());
                        scale = scale.max(u.abs());
                    }
                }
                assert!(
                    worst <= 1e-12 * scale,
                    "{vehicle}/{kind}/{model}: asymmetry {worst:e} of {scale:e}"
                );
            }
        }
    }
}

#[test]
fn rk4_is_fourth_order() {
    // Error against a fine-step reference at t = 0.5 s; halving the step divides it by ~16.
    let mut p = Params::default();
    set(
        &mut p,
        &[
            ("vehicle", "bogie"),
            ("wheel.conicity", "0.2"),
            ("speed", "25"),
        ],
    );
    let end = |dt: f64| {
        let mut q = p.clone();
        q.set(P::TimeStep, dt).unwrap();
        let steps = (0.5 / dt).round() as u32;
        *history(&q, steps, 0.005).last().unwrap()
    };
    let reference = end(1.25e-5);
    let e1 = (end(4e-4) - reference).abs();
    let e2 = (end(2e-4) - reference).abs();
    let e3 = (end(1e-4) - reference).abs();
    println!(
        "errors {e1:.3e} {e2:.3e} {e3:.3e}; ratios {:.2} {:.2}",
        e1 / e2,
        e2 / e3
    );
    for r in [e1 / e2, e2 / e3] {
        assert!((12.0..20.0).contains(&r), "ratio {r}");
    }
}

#[test]
fn f32_follows_f64_on_a_stable_case() {
    // Same parameters in f32 and f64 (the f32 path is what the GPU mirrors): on a stable
    // case the trajectories stay within 1e-4 of the initial offset.
    let mut p = Params::default();
    set(
        &mut p,
        &[
            ("vehicle", "bogie"),
            ("wheelset.kind", "irw"),
            ("speed", "20"),
            ("contact.model", "saturated"),
        ],
    );
    assert!(
        !stability::is_unstable(&p, 20.0).unwrap(),
        "case must be linearly stable"
    );
    let v64 = Vehicle::<f64>::from_params(&p).unwrap();
    let v32 = Vehicle::<f32>::from_params(&p).unwrap();
    let (h64, h32) = (StepConsts::<f64>::new(5e-4), StepConsts::<f32>::new(5e-4));
    let mut s64 = State::<f64>::zero();
    let mut s32 = State::<f32>::zero();
    s64.x[ws::Y] = 0.005;
    s32.x[ws::Y] = 0.005;
    let mut a = Vec::new();
    let mut b = Vec::new();
    integrate(&v64, &h64, &mut s64, 0, 4000, |_, s| a.push(s.x[ws::Y])).unwrap();
    integrate(&v32, &h32, &mut s32, 0, 4000, |_, s| {
        b.push(s.x[ws::Y] as f64)
    })
    .unwrap();
    let d = max_abs_diff(&a, &b);
    println!("f32 vs f64: max |dy| = {d:.3e} m");
    assert!(d < 1e-4 * 0.005);
}

#[test]
fn suspended_wheelset_in_curve_settles_at_closed_form_offset() {
    // A wheelset on springs to a frame that follows the track, in a circular curve.
    // Steady state (ẏ = ψ̇ = 0, linear creep, no gravity/spin terms):
    //   lateral: 2 f22 ψ − ky y + m a = 0,  a = g φ − V² κ (cant deficiency)
    //   yaw:    −2 f11 b (b κ + λ y / r0) − kψ ψ = 0
    // so y = (−2 f11 b² κ + kψ m a / (2 f22)) / (2 f11 b λ / r0 + kψ ky / (2 f22)).
    for (cant, label) in [(None, "balanced cant"), (Some(0.0), "no cant")] {
        let mut p = wickens_wheelset();
        let (r, v) = (300.0_f64, 10.0_f64);
        let b = p.get(P::HalfGauge);
        let balanced = 2.0 * b * v * v / (r * 9.80665);
        let cant = cant.unwrap_or(balanced);
        set(
            &mut p,
            &[
                ("wheel.conicity", "0.2"),
                ("speed", "10"),
                ("track.radius", "300"),
                ("track.cant", &cant.to_string()),
                ("track.lead_in", "0"),
                ("track.curve_length", "10000"),
                ("solver.time_step", "2e-4"),
            ],
        );
        let y = history(&p, 25_000, 0.0);
        let (f11, f22) = (p.get(P::CreepLongitudinal), p.get(P::CreepLateral));
        let (r0, lam, m) = (p.get(P::WheelRadius), 0.2, p.get(P::WheelsetMass));
        let ky = 2.0 * p.get(P::PrimaryKy);
        let kpsi = 2.0 * p.get(P::PrimaryKx) * p.get(P::PrimaryHalfSpan).powi(2);
        let kappa = 1.0 / r;
        let a = 9.80665 * cant / (2.0 * b) - v * v * kappa;
        let expect = (-2.0 * f11 * b * b * kappa + kpsi * m * a / (2.0 * f22))
            / (2.0 * f11 * b * lam / r0 + kpsi * ky / (2.0 * f22));
        let got = *y.last().unwrap();
        println!("{label}: steady offset {got:.6e} m, closed form {expect:.6e} m");
        assert!(rel(got, expect) < 1e-3, "{label}");
    }
}

#[test]
fn yaw_torque_input_drives_yaw_acceleration() {
    use railsweep::physics::dynamics::rhs;
    let p = wickens_wheelset();
    let veh = Vehicle::<f64>::from_params(&p).unwrap();
    let mut dx = [0.0; 40];
    let x = [0.0; 40];
    rhs(&veh, 0.0, &x, &[0.0; 4], &[1000.0, 0.0, 0.0, 0.0], &mut dx);
    let expect = 1000.0 / p.get(P::WheelsetYawInertia);
    assert!(rel(dx[ws::VPSI], expect) < 1e-12);
    assert_eq!(dx[ws::VY], 0.0);
}

#[test]
fn unstable_variant_is_flagged_diverged_not_a_panic() {
    // Far above its critical speed, without flange contact, the bogie's hunting grows
    // until a wheelset leaves the bound: integrate stops with an error, no panic, no NaN.
    let mut p = Params::default();
    set(
        &mut p,
        &[
            ("vehicle", "bogie"),
            ("wheel.conicity", "0.4"),
            ("primary.kx", "2e5"),
            ("speed", "150"),
        ],
    );
    let veh = Vehicle::<f32>::from_params(&p).unwrap();
    let h = StepConsts::<f32>::new(5e-4);
    let mut s = State::<f32>::zero();
    s.x[ws::Y] = 0.001;
    let r = integrate(&veh, &h, &mut s, 0, 200_000, |_, _| {});
    println!("{r:?}");
    assert!(r.is_err());
}

#[test]
fn eigenvalue_growth_rate_matches_time_domain_around_critical_speed() {
    // Independent methods: the least-damped eigenvalue's real part (Jacobian by central
    // differences + Schur) against the growth rate of a small-amplitude time history
    // (RK4, linear contact, no flange), just below and just above the linear critical
    // speed of Cho & Kwak's solid-axle bogie.
    let p = cho_kwak_table_1();
    let crit = stability::critical_speed(&p, 1.0, 150.0).unwrap();
    let vc = crit
        .critical_speed_m_s
        .expect("the bogie has a critical speed");
    for factor in [0.9, 1.1] {
        let v = vc * factor;
        let mut q = p.clone();
        q.set(P::Speed, v).unwrap();
        q.set(P::TimeStep, 2e-4).unwrap();
        let re = stability::modes(&q, v).unwrap()[0].real;
        // Envelope of |y1| from successive local maxima of |y| over 6 s after a
        // 4 s transient, started from a 10 micrometre offset.
        let y = history(&q, 50_000, 1e-5);
        let h = 2e-4;
        let mut peaks = Vec::new();
        for n in 20_000..y.len() - 1 {
            let (a, b, c) = (y[n - 1].abs(), y[n].abs(), y[n + 1].abs());
            if b > a && b >= c {
                peaks.push(((n + 1) as f64 * h, b.ln()));
            }
        }
        // least-squares slope of ln(peak) over time
        let m = peaks.len() as f64;
        let (st, sl) = peaks
            .iter()
            .fold((0.0, 0.0), |(a, b), (t, l)| (a + t, b + l));
        let (tm, lm) = (st / m, sl / m);
        let (num, den) = peaks.iter().fold((0.0, 0.0), |(n, d), (t, l)| {
            (n + (t - tm) * (l - lm), d + (t - tm) * (t - tm))
        });
        let rate = num / den;
        println!("V = {v:.2} m/s ({factor} V_crit): eigenvalue Re = {re:.4} 1/s, time-domain envelope rate = {rate:.4} 1/s");
        assert_eq!(re > 0.0, rate > 0.0, "growth and decay agree");
        assert!(
            (rate - re).abs() < 0.05 * re.abs() + 0.01,
            "rates agree within 5 %"
        );
    }
}

/// Skipping a term whose coefficient is zero (`Config::terms`, `Config::track`,
/// `Config::flange`) is exact: the same variants integrated in f32 with every optional
/// term evaluated (its zero coefficient multiplied in) give equal numbers. `==` on f32,
/// so only the sign of a zero may differ.
#[test]
fn skipped_zero_terms_change_no_number() {
    use railsweep::consistency::{fresh_seed, random_batch};
    use railsweep::engine::{integrate_variant, Run};
    use railsweep::physics::vehicle::Terms;
    let seed = fresh_seed();
    println!("seed {seed}");
    let run = Run::new(600, 0.003, 0.005);
    let mut skipped = 0;
    for (i, p) in random_batch(seed, 90).iter().enumerate() {
        let lean = Vehicle::<f32>::from_params(p).unwrap();
        let mut full = lean;
        full.config.terms = Terms::ALL;
        full.config.track = true;
        full.config.flange = true;
        if full.config != lean.config {
            skipped += 1;
        }
        let (a, b) = (
            integrate_variant(&lean, &run),
            integrate_variant(&full, &run),
        );
        let ctx = format!("seed {seed} variant {i}: {:?}", lean.config);
        assert_eq!(a.diverged_step, b.diverged_step, "{ctx}");
        if !a.diverged {
            assert_eq!(a.state, b.state, "{ctx}");
            assert_eq!(a.accum, b.accum, "{ctx}");
            assert_eq!(a.modes, b.modes, "{ctx}");
        }
    }
    assert!(
        skipped > 60,
        "only {skipped} of 90 variants had a term to skip"
    );
}

#[test]
fn every_preset_vehicle_and_kind_linearises_and_ends() {
    // Regression (issue 7): nalgebra's unbounded Schur iteration hung `linear` for
    // full_car x irw/dcw and for bogies at low conicity. Every preset x vehicle x
    // wheelset kind must give modes (or a stated failure) and a critical-speed answer.
    // A watchdog turns a hang into a failure; the times are printed (docs/reliability.md
    // records them; speed is not asserted here).
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut rows = Vec::new();
        for preset in railsweep::presets::names() {
            for vehicle in railsweep::params::VEHICLES {
                for kind in railsweep::params::WHEELSET_KINDS {
                    let mut p = railsweep::presets::params(preset).unwrap();
                    set(&mut p, &[("vehicle", vehicle), ("wheelset.kind", kind)]);
                    let t = std::time::Instant::now();
                    let modes = stability::modes(&p, p.get(P::Speed));
                    let crit = stability::critical_speed(&p, 1.0, 150.0).unwrap();
                    rows.push((
                        format!("{preset} {vehicle} {kind}"),
                        t.elapsed().as_secs_f64(),
                        modes.is_ok(),
                        crit,
                    ));
                }
            }
        }
        tx.send(rows).unwrap();
    });
    let rows = rx
        .recv_timeout(std::time::Duration::from_secs(300))
        .expect("a linearisation did not end within 300 s (the unbounded-iteration hang)");
    let slowest = rows.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    println!(
        "{} combinations linearised; slowest {} in {:.3} s",
        rows.len(),
        slowest.0,
        slowest.1
    );
    assert_eq!(rows.len(), 5 * 5 * 3);
    for (what, _, modes_ok, crit) in &rows {
        use railsweep::stability::SearchStatus;
        assert!(modes_ok, "{what}: no modes");
        assert_ne!(
            crit.status,
            SearchStatus::LinearFailed,
            "{what}: {:?}",
            crit.failure
        );
        assert_eq!(
            crit.critical_speed_m_s.is_some(),
            crit.status == SearchStatus::Found,
            "{what}"
        );
    }
}

#[test]
fn verdict_windows_match_the_time_history() {
    // The verdict accumulators (per-window amplitude, velocity sign changes and their
    // span) against the same quantities computed afresh from a recorded f64 time
    // history (`simulate::run`, every step): an independent implementation of the
    // window bookkeeping, on the same trajectory, so they must agree to rounding.
    use railsweep::engine::Run;
    use railsweep::physics::accumulators::{flat, KEPT_WINDOWS};
    let cases: [&[(&str, &str)]; 3] = [
        &[("vehicle", "bogie"), ("speed", "25")],
        &[
            ("vehicle", "bogie"),
            ("speed", "60"),
            ("flange.enabled", "true"),
            ("contact.model", "saturated"),
        ],
        &[
            ("vehicle", "full_car"),
            ("wheelset.kind", "dcw"),
            ("speed", "30"),
            ("solver.time_step", "2e-4"),
        ],
    ];
    for kv in cases {
        let mut p = Params::default();
        set(&mut p, kv);
        let steps = 24_003; // 12 s, not a multiple of the 8 windows
        let run = Run::new(steps, 0.003, 0.005);
        let dt = p.get(P::TimeStep);
        // Accumulators in f64 (the conformance suite's oracle loop).
        let a = crate::conformance::oracle_accum(&p, &run);
        let veh = Vehicle::<f64>::from_params(&p).unwrap();
        // The same from the history: window k >= 1 is steps s0 + (k-1) len .. s0 + k len.
        let h = railsweep::simulate::run(&p, steps as f64 * dt, run.disturbance as f64, dt, None)
            .unwrap();
        assert!(h.diverged.is_none());
        let n_ws = veh.config.n_ws();
        let col = |i: usize, off: usize| {
            h.states
                .iter()
                .position(|&c| c == i * WS_STRIDE + off)
                .unwrap()
        };
        let (s0, len) = (run.verdict_start as usize, run.verdict_len as usize);
        let window = |w: usize| -> std::ops::Range<usize> {
            if w == 0 {
                0..s0 + len
            } else {
                s0 + w * len..s0 + (w + 1) * len
            }
        };
        // The kept windows are the last KEPT_WINDOWS of the 8, oldest first.
        let newest = KEPT_WINDOWS - 1;
        for slot in 0..KEPT_WINDOWS {
            let w = 8 - KEPT_WINDOWS + slot;
            let rows = &h.rows[window(w)];
            let amp = (0..n_ws)
                .map(|i| {
                    let c = col(i, ws::Y);
                    let hi = rows.iter().map(|r| r[c]).fold(f64::MIN, f64::max);
                    let lo = rows.iter().map(|r| r[c]).fold(f64::MAX, f64::min);
                    (hi - lo) / 2.0
                })
                .fold(0.0, f64::max);
            let got = a[flat::AMP + slot];
            assert!(
                (got - amp).abs() <= 1e-9 * amp.abs() + 1e-15,
                "{kv:?} window {w}: amplitude {got} vs history {amp}"
            );
            // Sign changes of ws1's lateral velocity between consecutive samples, the
            // first sample of the window compared with the one before it.
            let c = col(0, ws::VY);
            let r = window(w);
            let neg = |n: usize| h.rows[n][c] < 0.0;
            let changes: Vec<usize> = r
                .clone()
                .filter(|&n| n > 0 && neg(n) != neg(n - 1))
                .collect();
            assert_eq!(
                a[flat::TURNS + slot],
                changes.len() as f64,
                "{kv:?} window {w}: sign changes"
            );
            if slot == newest && changes.len() >= 2 {
                let span = (changes[changes.len() - 1] - changes[0]) as f64 * dt;
                assert!(
                    (a[flat::TURN_SPAN] - span).abs() < 1e-9,
                    "{kv:?}: span {} vs {span}",
                    a[flat::TURN_SPAN]
                );
            }
        }
        let kept = |base: usize| -> Vec<String> {
            (0..KEPT_WINDOWS)
                .map(|k| format!("{:.4e}", a[base + k]))
                .collect()
        };
        println!(
            "{kv:?}: amplitudes {} m, sign changes {}",
            kept(flat::AMP).join(" "),
            kept(flat::TURNS).join(" ")
        );
    }
}

#[test]
fn dcw_slow_clutch_growth_at_walking_pace_does_not_hide_the_critical_speed() {
    // Issue 9: Wu's DCW bogie with d = 10 kN·m·s/rad has a clutch oscillation that grows
    // slowly at walking pace; the search used to stop there and report no critical
    // speed, though the bogie is stable from about 14 to 187 km/h.
    let mut p = railsweep::presets::params("wu-dcw-2014").unwrap();
    set(&mut p, &[("clutch.damping", "10 kN*m*s/rad")]);
    let c = stability::critical_speed(&p, 1.0, 150.0).unwrap();
    assert_eq!(c.status, stability::SearchStatus::Found, "{c:?}");
    assert!(c.unstable_at_lowest_speed);
    let stable: Vec<_> = c.bands.iter().map(|b| b.stable).collect();
    assert_eq!(stable, [false, true, false], "{c:?}");
    let vc = c.critical_speed_m_s.unwrap();
    assert_eq!(c.bands[1].to_m_s, vc);
    // Independently of the search: stable just below, unstable just above each
    // crossing, unstable at the lowest speed.
    let low = c.crossings[0].speed_m_s;
    for (v, unstable) in [
        (1.0, true),
        (low - 0.01, true),
        (low + 0.01, false),
        (vc - 0.01, false),
        (vc + 0.01, true),
    ] {
        assert_eq!(
            stability::is_unstable(&p, v).unwrap(),
            unstable,
            "at {v} m/s"
        );
    }
    assert!(low > 2.0 && low < 6.0, "{low}");
    assert!(vc * 3.6 > 170.0 && vc * 3.6 < 200.0, "{vc}");
    assert_eq!(
        c.bands[0].mode,
        Some(stability::ModeKind::ClutchOscillation)
    );
    assert_eq!(c.critical_mode, Some(stability::ModeKind::BogieHunting));
}

#[test]
fn modes_are_named_after_what_they_move() {
    // The Klingel wheelset's kinematic mode is wheelset hunting; the Cho & Kwak bogie's
    // hunting mode is bogie hunting; an IRW's free lateral drift is neutral.
    let mut p = wickens_wheelset();
    set(&mut p, &[("primary.kx", "1e6"), ("primary.ky", "1e6")]);
    let m = stability::modes(&p, 20.0).unwrap();
    let osc = m.iter().find(|m| m.imag > 0.0).unwrap();
    assert_eq!(osc.kind, stability::ModeKind::WheelsetHunting);
    let bogie = cho_kwak_table_1();
    let c = stability::critical_speed(&bogie, 1.0, 150.0).unwrap();
    assert_eq!(c.critical_mode, Some(stability::ModeKind::BogieHunting));
    // A free IRW wheelset without gravitational stiffness: any constant lateral offset,
    // with the wheel spins that cancel its longitudinal creep, is an equilibrium.
    let mut irw = wickens_wheelset();
    set(
        &mut irw,
        &[
            ("wheelset.kind", "irw"),
            ("primary.kx", "0"),
            ("primary.ky", "0"),
        ],
    );
    let m = stability::modes(&irw, 20.0).unwrap();
    let neutral: Vec<_> = m.iter().filter(|m| m.neutral).collect();
    assert!(!neutral.is_empty(), "{m:?}");
    assert!(neutral.iter().all(|m| m.real.abs() < 1e-6), "{neutral:?}");
}

#[test]
fn parallel_coupling_damping_cuts_the_wheels_relative_speed_in_wu_s_curve() {
    // Wu et al. Fig 21: on the R = 30 m curve (Table 3) the coupling damping
    // "dramatically reduces the relative speed of the two wheels". With the damper across
    // the clutch it does (d 1 -> 100 kN m s/rad: max |Δω| down by over 80 %); in series
    // with the slipping clutch it cannot (within 10 %).
    let max_dw = |topology: &str, d: &str| -> f64 {
        let mut p = railsweep::presets::params("wu-dcw-2014").unwrap();
        set(
            &mut p,
            &[
                ("clutch.topology", topology),
                ("clutch.damping", d),
                ("track.lead_in", "5 m"),
                ("flange.enabled", "true"),
                ("contact.model", "saturated"),
            ],
        );
        let h = railsweep::simulate::run(&p, 16.0, 0.0, 1e-2, None).unwrap();
        assert!(h.diverged.is_none());
        let col = |slot: usize| h.states.iter().position(|&s| s == slot).unwrap();
        let (il, ir) = (col(ws::WL), col(ws::WR));
        h.rows
            .iter()
            .map(|x| (x[il] - x[ir]).abs())
            .fold(0.0, f64::max)
    };
    let (s1, s100) = (
        max_dw("series", "1 kN*m*s/rad"),
        max_dw("series", "100 kN*m*s/rad"),
    );
    let (p1, p100) = (
        max_dw("parallel", "1 kN*m*s/rad"),
        max_dw("parallel", "100 kN*m*s/rad"),
    );
    eprintln!("max |Δω|: series {s1:.4} -> {s100:.4}, parallel {p1:.4} -> {p100:.4} rad/s");
    assert!(s1 > 0.1, "the clutch slips on the curve: {s1}");
    assert!((s100 / s1 - 1.0).abs() < 0.1, "series: {s1} -> {s100}");
    assert!(p100 < 0.2 * p1, "parallel: {p1} -> {p100}");
}

/// Frame lateral acceleration of a bogie vehicle at rest relative to the track (x = 0)
/// at t = 0, on the curve given by `kv`.
fn frame_accel(kv: &[(&str, &str)], x: &[f64; railsweep::physics::vehicle::N_STATE]) -> f64 {
    use railsweep::physics::vehicle::{FR_BASE, MAX_WS, N_STATE};
    let mut p = railsweep::presets::params("cho-kwak-2012").unwrap();
    set(&mut p, &[("vehicle", "bogie")]);
    set(&mut p, kv);
    let veh = Vehicle::<f64>::from_params(&p).unwrap();
    let mut f = [0.0; N_STATE];
    railsweep::physics::dynamics::rhs(&veh, 0.0, x, &[0.0; MAX_WS], &[0.0; MAX_WS], &mut f);
    f[FR_BASE + 2]
}

#[test]
fn bogie_frame_carries_half_the_car_body_curve_load() {
    // Cho & Kwak eq 15: the bogie frame's curve load is (m_t + m_c/2)(V²/(gR) − φ) g.
    // With the vehicle in the circular curve from s = 0 and every body on the design
    // track, switching carbody.curve_load on adds (m_c/2)(g φ − V²/R) / m_f to the
    // frame's lateral acceleration, mirrored on the mirrored curve.
    let p = railsweep::presets::params("cho-kwak-2012").unwrap();
    let (mc, mf, b) = (
        p.get(P::CarbodyMass),
        p.get(P::FrameMass),
        p.get(P::HalfGauge),
    );
    let x = [0.0; railsweep::physics::vehicle::N_STATE];
    // track.cant is the outer rail's superelevation: the same 0.05 m on both hands.
    for (radius, cant, sign) in [("300 m", "0.05 m", 1.0), ("-300 m", "0.05 m", -1.0)] {
        let curve = [
            ("speed", "20 m/s"),
            ("track.radius", radius),
            ("track.cant", cant),
            ("track.lead_in", "0 m"),
            ("track.entry_transition", "0 m"),
            ("track.curve_length", "500 m"),
        ];
        let mut on = curve.to_vec();
        on.push(("carbody.curve_load", "true"));
        let mut off = curve.to_vec();
        off.push(("carbody.curve_load", "false"));
        let got = frame_accel(&on, &x) - frame_accel(&off, &x);
        let phi = 0.05 / (2.0 * b);
        let expect = sign * 0.5 * mc * (9.80665 * phi - 400.0 / 300.0) / mf;
        assert!(
            (got - expect).abs() < 1e-9 * expect.abs(),
            "R = {radius}: {got} vs {expect}"
        );
    }
}

#[test]
fn load_only_secondary_does_not_centre_the_frame() {
    // With no conicity and no gravitational stiffness the contact forces do not depend
    // on the lateral position; translating the whole bogie sideways by δ then changes the
    // frame's acceleration by the secondary's centring −k_y δ / m_f (k_y for both sides)
    // with the track-fixed secondary, and not at all with `load_only`.
    use railsweep::physics::vehicle::{FR_BASE, N_STATE};
    let p = railsweep::presets::params("cho-kwak-2012").unwrap();
    let (ky, mf) = (p.get(P::SecondaryKy), p.get(P::FrameMass));
    let delta = 0.003;
    let mut x = [0.0; N_STATE];
    for slot in [ws::Y, WS_STRIDE + ws::Y, FR_BASE] {
        x[slot] = delta;
    }
    let zero = [0.0; N_STATE];
    let base = [
        ("wheel.conicity", "0"),
        ("contact.gravitational_stiffness", "false"),
    ];
    for (ground, expect) in [("track_fixed", -2.0 * ky * delta / mf), ("load_only", 0.0)] {
        let mut kv = base.to_vec();
        kv.push(("bogie.secondary_ground", ground));
        let got = frame_accel(&kv, &x) - frame_accel(&kv, &zero);
        assert!(
            (got - expect).abs() <= 1e-9 * expect.abs().max(1e-6),
            "{ground}: {got} vs {expect}"
        );
    }
}

/// A right-hand curve is the mirror image of the left-hand one (issue 9's named
/// survivor: the cant's sign on right-hand curves): the full car with solid axles
/// (secondary damping 3e4 N·s/m, flange on, 10 m/s) on R = ±600 m with 100 mm cant, with the cone and with S1002/60E1 profiles,
/// with equal wheel loads and with the quasi-static load transfer (h_G = 1.5 m, s = 0.2: the outer wheel
/// is the heavier on either hand), ends with
/// every state negated (solid axles: every state is lateral or yaw) to 1e-9 of the
/// largest; the left-hand run must actually lean on its cant (its states differ from
/// the run without cant by more than 1e-4 of the largest).
#[test]
fn right_hand_curves_mirror_left_hand_curves() {
    use railsweep::physics::vehicle::N_STATE;
    let end = |geometry: &str, cg: &str, radius: f64, cant: f64| -> [f64; N_STATE] {
        let mut p = railsweep::presets::params("cho-kwak-2012").unwrap();
        set(
            &mut p,
            &[
                ("vehicle.cg_height", cg),
                ("vehicle.roll_flexibility", "0.2"),
                ("vehicle", "full_car"),
                ("wheelset.kind", "solid"),
                ("contact.geometry", geometry),
                ("contact.model", "saturated"),
                ("flange.enabled", "true"),
                ("secondary.cx", "3e4"),
                ("secondary.cy", "3e4"),
                ("speed", "10"),
                ("track.lead_in", "5"),
                ("track.entry_transition", "20"),
                ("track.curve_length", "100"),
                ("solver.time_step", "2e-4"),
            ],
        );
        p.set(P::TrackRadius, radius).unwrap();
        p.set(P::TrackCant, cant).unwrap();
        let veh = Vehicle::<f64>::from_params(&p).unwrap();
        let h = StepConsts::new(p.get(P::TimeStep));
        let mut s = State::zero();
        integrate(&veh, &h, &mut s, 0, 10_000, |_, _| {}).unwrap();
        s.x
    };
    for (geometry, cg) in [
        ("cone", "0"),
        ("profiles", "0"),
        ("cone", "1.5"),
        ("profiles", "1.5"),
    ] {
        let left = end(geometry, cg, 600.0, 0.1);
        let right = end(geometry, cg, -600.0, 0.1);
        let flat = end(geometry, cg, 600.0, 0.0);
        let scale = left.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mirror = (0..N_STATE)
            .map(|k| (left[k] + right[k]).abs())
            .fold(0.0, f64::max);
        let cant = (0..N_STATE)
            .map(|k| (left[k] - flat[k]).abs())
            .fold(0.0, f64::max);
        println!(
            "{geometry}, h_G {cg} m: |left + right| {:.1e}, cant effect {:.1e} of {scale:.3e}",
            mirror / scale,
            cant / scale
        );
        assert!(
            mirror < 1e-9 * scale,
            "{geometry}, h_G {cg} m: right-hand curve not mirrored: {left:?} vs {right:?}"
        );
        assert!(
            cant > 1e-4 * scale,
            "{geometry}, h_G {cg} m: the cant changes nothing"
        );
    }
}

/// The half car carries half the car body's yaw inertia too (issue 9's named survivor
/// "the half car's body inertia not halved"; docs/model.md §2): with only the body yawed
/// by ψ_c (frame and wheelsets at rest, no damping in play at zero velocity, tangent
/// track) the one moment on it is the secondary yaw stiffness −2 k_sx b2² ψ_c (the half
/// body hangs from the frame at its own station: no lateral arm), so its yaw
/// acceleration is −2 k_sx b2² ψ_c / (I_cz / 2), to 1e-12; the full car's body gets
/// −2 (2 k_sx b2² + 2 k_sy L_c²) ψ_c / I_cz (two bogies at ±L_c whose lateral springs
/// the yaw deflects by ±L_c ψ_c, the full inertia).
#[test]
fn half_car_body_yaws_with_half_the_body_inertia() {
    use railsweep::physics::dynamics::rhs;
    use railsweep::physics::vehicle::CB_BASE;
    for (vehicle, bogies, inertia) in [("half_car", 1.0, 0.5), ("full_car", 2.0, 1.0)] {
        let mut p = railsweep::presets::params("cho-kwak-2012").unwrap();
        set(&mut p, &[("vehicle", vehicle), ("wheelset.kind", "solid")]);
        let veh = Vehicle::<f64>::from_params(&p).unwrap();
        let mut x = [0.0; 40];
        let psi = 1e-3;
        x[CB_BASE + 1] = psi;
        let mut dx = [0.0; 40];
        rhs(&veh, 0.0, &x, &[1.0; 4], &[0.0; 4], &mut dx);
        let (kx, b2) = (p.get(P::SecondaryKx), p.get(P::SecondaryHalfSpan));
        let (ky, lc) = (p.get(P::SecondaryKy), p.get(P::SemiBogieSpacing));
        let arm = if bogies > 1.0 {
            2.0 * ky * lc * lc
        } else {
            0.0
        };
        let want =
            -bogies * (2.0 * kx * b2 * b2 + arm) * psi / (inertia * p.get(P::CarbodyYawInertia));
        println!(
            "{vehicle}: body yaw acceleration {:.6e}, closed form {want:.6e}",
            dx[CB_BASE + 3]
        );
        assert!(
            rel(dx[CB_BASE + 3], want) < 1e-12,
            "{vehicle}: {} vs {want}",
            dx[CB_BASE + 3]
        );
    }
}

/// The half car carries half the car body (Cho & Kwak eq 18; issue 9's named survivor
/// "the half car's body mass not halved"): on a steady curve without cant the
/// secondary's lateral deflection is the half body's curve load over the secondary's
/// lateral stiffness, y_c − y_f = (m_c/2)(g φ − V² κ) / (2 k_sy) (the body hangs from
/// the frame at its own station: no yaw arm). Cho & Kwak's half car, 5 m/s on R = 150 m
/// (flange on: the wheelsets run against it) with secondary damping 3e4 N·s/m, after
/// 30 s (20 s in the circular curve): within 1 % of the closed form (about −4 mm).
#[test]
fn half_car_secondary_deflection_is_half_the_body_curve_load() {
    use railsweep::physics::vehicle::{CB_BASE, FR_BASE};
    let mut p = railsweep::presets::params("cho-kwak-2012").unwrap();
    set(
        &mut p,
        &[
            ("vehicle", "half_car"),
            ("wheelset.kind", "solid"),
            ("speed", "5"),
            ("flange.enabled", "true"),
            ("track.radius", "150"),
            ("track.cant", "0"),
            ("track.lead_in", "0"),
            ("track.entry_transition", "50"),
            ("track.curve_length", "10000"),
            ("secondary.cx", "3e4"),
            ("secondary.cy", "3e4"),
            ("solver.time_step", "5e-4"),
        ],
    );
    let veh = Vehicle::<f64>::from_params(&p).unwrap();
    let h = StepConsts::new(p.get(P::TimeStep));
    let mut s = State::zero();
    integrate(&veh, &h, &mut s, 0, 60_000, |_, _| {}).unwrap();
    let (v, r) = (p.get(P::Speed), p.get(P::TrackRadius));
    let want = 0.5 * p.get(P::CarbodyMass) * (-v * v / r) / (2.0 * p.get(P::SecondaryKy));
    let got = s.x[CB_BASE] - s.x[FR_BASE];
    println!("half car secondary deflection {got:.6e} m, closed form {want:.6e} m");
    assert!((got - want).abs() < 0.01 * want.abs(), "{got} vs {want}");
}

/// The steady state of seed 001's passive two-axle vehicle (solid axles, no yaw
/// stiffness) in its R = 1500 m curve, solved from the equations of motion (the
/// vehicle is unstable at 60 m/s, so no time history settles; the linear model is
/// affine in the state, so one Newton step on central differences is exact), against
/// the closed forms:
/// - yaw balance without yaw springs: no longitudinal creep, so every wheelset sits at
///   the pure-rolling offset |y| = b r0 / (λ R), at any cant;
/// - lateral balance: each wheelset's creep force 2 f22 ψ carries its own mass and half
///   the body's, |ψ| = (m_w + m_v/2) |a| / (2 f22), and its springs the half body,
///   Δy = (m_v/2) a / K_w, with a = V²/R − g φ the unbalanced acceleration; Δy is
///   y_w − y_b + l²/(2R): at the wheelsets' stations ±l the track lies l²/(2R) inward
///   of the tangent at the body's centre (the body is a chord of the curve).
///
/// Seed 001 reports 1.1 mm and 0.04 mrad for the solid axles (its Fig 8, under its
/// controller, which adds no lateral force): the offset is the pure-rolling 1.05 mm
/// of both readings, the yaw tells them apart (0.48 mrad at the text's 7°, 0.0014 at
/// the appendix's 14°, the balanced cant), docs/presets.md.
#[test]
fn seed_001_two_axle_steady_curving_matches_closed_form_at_both_cant_readings() {
    use railsweep::physics::dynamics::rhs;
    use railsweep::physics::vehicle::{CB_BASE, N_STATE};
    for (cant, label) in [(0.171, "7 deg"), (0.342, "14 deg")] {
        let mut p = railsweep::presets::params("active-two-axle").unwrap();
        set(&mut p, &[("track.cant", &cant.to_string())]);
        let veh = Vehicle::<f64>::from_params(&p).unwrap();
        let v = p.get(P::Speed);
        let s_mid = p.get(P::TrackLeadIn)
            + p.get(P::TrackEntryTransition)
            + 0.5 * p.get(P::TrackCurveLength);
        let t = s_mid / v;
        let states = veh.config.active_states(false);
        let (modes, u) = (
            [0.0; railsweep::physics::vehicle::MAX_WS],
            [0.0; railsweep::physics::vehicle::MAX_WS],
        );
        let f = |x: &[f64; N_STATE]| {
            let mut dx = [0.0; N_STATE];
            rhs(&veh, t, x, &modes, &u, &mut dx);
            dx
        };
        let n = states.len();
        let f0 = f(&[0.0; N_STATE]);
        let mut jac = nalgebra::DMatrix::<f64>::zeros(n, n);
        let h = 1e-6;
        for (c, &j) in states.iter().enumerate() {
            let (mut xp, mut xm) = ([0.0; N_STATE], [0.0; N_STATE]);
            xp[j] = h;
            xm[j] = -h;
            let (fp, fm) = (f(&xp), f(&xm));
            for (r, &i) in states.iter().enumerate() {
                jac[(r, c)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        let rhs0 = nalgebra::DVector::from_iterator(n, states.iter().map(|&i| -f0[i]));
        let sol = jac
            .lu()
            .solve(&rhs0)
            .expect("the steady curving state exists");
        let mut x = [0.0; N_STATE];
        for (k, &i) in states.iter().enumerate() {
            x[i] = sol[k];
        }
        let residual = f(&x).iter().fold(0.0_f64, |m, d| m.max(d.abs()));
        assert!(residual < 1e-9, "{label}: residual {residual:e}");

        let (b, r0, lam, r) = (
            p.get(P::HalfGauge),
            p.get(P::WheelRadius),
            p.get(P::Conicity),
            p.get(P::TrackRadius),
        );
        let (mw, mv, f22, kw) = (
            p.get(P::WheelsetMass),
            p.get(P::CarbodyMass),
            p.get(P::CreepLateral),
            2.0 * p.get(P::PrimaryKy),
        );
        let a = v * v / r - 9.80665 * cant / (2.0 * b);
        let y_pure = b * r0 / (lam * r);
        let psi = (mw + 0.5 * mv) * a.abs() / (2.0 * f22);
        let defl = 0.5 * mv * a / kw;
        let versine = p.get(P::SemiWheelbase).powi(2) / (2.0 * r);
        let body_y = x[CB_BASE];
        for i in 0..2 {
            let y = x[i * WS_STRIDE + ws::Y];
            let yaw = x[i * WS_STRIDE + ws::PSI];
            // The springs' deflection at this wheelset (body yaw zero by symmetry).
            let d = y - body_y + versine;
            println!(
                "{label}: ws{} y {:.4} mm (pure rolling {:.4}), yaw {:.5} mrad (closed form {:.5}), \
                 spring deflection {:.3} mm (closed form {:.3}), a = {a:.4} m/s^2",
                i + 1,
                y * 1e3,
                y_pure * 1e3,
                yaw * 1e3,
                psi * 1e3,
                d * 1e3,
                defl * 1e3
            );
            // Outward (y < 0 in a left-hand curve), where the outer wheel rolls on the
            // larger radius.
            assert!(rel(y, -y_pure) < 1e-6, "{label}: ws{} offset {y}", i + 1);
            assert!(rel(yaw.abs(), psi) < 1e-6, "{label}: ws{} yaw {yaw}", i + 1);
            assert!(rel(d, defl) < 1e-6, "{label}: ws{} deflection {d}", i + 1);
        }
        assert!(
            x[CB_BASE + 1].abs() < 1e-12,
            "{label}: body yaw {}",
            x[CB_BASE + 1]
        );
    }
}

/// Regression (found by `skipped_zero_terms_change_no_number` with seed
/// 8416600982386247017, variant 26: a DCW bogie on S1002/60E1 with saturated creep and no
/// suspension damping): with profiles the load-transfer switch on at zero transfer
/// (h_G = 0) rounded the normal forces' yaw moment as b ψ (P tan γ_L + P tan γ_R) where
/// the switch off rounds b ψ P (tan γ_L + tan γ_R), so the two differed in the last
/// bits. Now one expression serves both: a switch that is on for nothing changes no bit.
#[test]
fn load_transfer_switch_at_zero_transfer_changes_no_bit_with_profiles() {
    use railsweep::engine::{integrate_variant, Run};
    let p = railsweep::consistency::random_batch(8416600982386247017, 27)[26].clone();
    assert_eq!(p.choice(P::ContactGeometry), 1, "the case runs on profiles");
    let lean = Vehicle::<f32>::from_params(&p).unwrap();
    assert!(!lean.config.terms.load_transfer);
    let mut on = lean;
    on.config.terms.load_transfer = true;
    let run = Run::new(600, 0.003, 0.005);
    let (a, b) = (integrate_variant(&lean, &run), integrate_variant(&on, &run));
    assert!(!a.diverged);
    assert_eq!(a.state, b.state);
    assert_eq!(a.accum, b.accum);
}
