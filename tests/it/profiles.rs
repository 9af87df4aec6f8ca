//! Profile contact in the equations of motion (`contact.geometry = profiles`,
//! physics::contact_table, physics::contact::profile_contact): the cone limit, each
//! profile-only term against a hand-computed value, the tables' symmetry.

use railsweep::params::{Params, P};
use railsweep::physics::contact::{profile_contact, ContactConsts, WheelsetKinematics};
use railsweep::physics::contact_table::{self, col, TableData, TableRef, N_FN};
use railsweep::physics::dynamics::{rhs, rhs_probe, Probe};
use railsweep::physics::vehicle::{Config, Terms, VehicleKind, WheelsetKind, MAX_WS, N_STATE};
use railsweep::physics::Vehicle;

fn leak(t: TableData) -> TableRef {
    TableRef(Box::leak(Box::new(t)))
}

/// The variant `p` (cone geometry) with its contact read from the linear table of its
/// own cone through the profile path.
fn through_cone_table(v: &Vehicle<f64>, lam: f64) -> Vehicle<f64> {
    let c = &v.contact;
    let (a, s) = contact_table::cone_coefficients(lam, c.r0, c.b);
    let (y0, dy, rows) = (-0.012, 5e-5, 481);
    let mut w = *v;
    w.config.profiles = true;
    w.contact.table = leak(TableData::linear("cone".into(), y0, dy, rows, a, s));
    w.contact.tab_y0 = y0;
    w.contact.tab_inv_dy = 1.0 / dy;
    w.contact.tab_last = (rows - 1) as f64;
    w
}

/// The cone limit: Cho & Kwak's linearised cone as a table, through the profile path
/// (lookup, per-wheel creepages and coefficients, normal forces' lateral components,
/// gyroscopic term from dφ/dy), gives the cone model's right-hand side to rounding
/// (1e-12 of the largest term), for every vehicle and wheelset kind, linear and
/// saturated, with every optional term on, at random states. A sign or a dropped term
/// in the profile path that the cone model shares fails here.
#[test]
fn cone_table_through_the_profile_path_is_the_cone_model() {
    let seed = railsweep::consistency::fresh_seed();
    println!("seed {seed}");
    let mut rng = railsweep::consistency::SplitMix64(seed);
    let mut worst = 0.0f64;
    for (vehicle, curved) in [
        ("wheelset", false),
        ("bogie", false),
        ("half_car", false),
        ("full_car", false),
        ("two_axle", false),
        ("wheelset", true),
        ("bogie", true),
        ("full_car", true),
    ] {
        for kind in ["solid", "irw", "dcw"] {
            for model in ["linear", "saturated"] {
                let mut p = railsweep::presets::params("cho-kwak-2012").unwrap();
                // In the circular part of a cant-deficient curve with the quasi-static
                // load transfer (unequal wheel loads, load-scaled creep coefficients).
                let t = if curved {
                    p.set(P::TrackLeadIn, 5.0).unwrap();
                    p.set(P::TrackEntryTransition, 5.0).unwrap();
                    p.set(P::TrackCurveLength, 400.0).unwrap();
                    p.set(P::TrackRadius, rng.uniform(150.0, 600.0)).unwrap();
                    p.set(P::TrackCant, rng.uniform(0.0, 0.1)).unwrap();
                    p.set(P::CgHeight, rng.uniform(0.8, 1.8)).unwrap();
                    p.set(P::RollFlexibility, rng.uniform(0.0, 0.3)).unwrap();
                    p.set(P::Speed, 25.0).unwrap();
                    200.0 / 25.0
                } else {
                    0.0
                };
                p.set_text("vehicle", vehicle).unwrap();
                p.set_text("wheelset.kind", kind).unwrap();
                p.set_text("contact.model", model).unwrap();
                p.set_text("flange.enabled", "false").unwrap();
                p.set(P::SecondaryCy, 1e4).unwrap();
                p.set(P::Friction, 0.15).unwrap();
                let lam = rng.uniform(0.05, 0.4);
                p.set(P::Conicity, lam).unwrap();
                let cone = Vehicle::<f64>::from_params(&p).unwrap();
                let all = Terms {
                    load_transfer: curved,
                    ..Terms::ALL
                };
                assert!(cone.config.terms == all, "{vehicle} {kind}: every term on");
                let prof = through_cone_table(&cone, lam);
                for _ in 0..20 {
                    let mut x = [0.0; N_STATE];
                    for (k, xk) in x.iter_mut().enumerate() {
                        if cone.config.slot_active(k) {
                            *xk = rng.uniform(-0.008, 0.008);
                        }
                    }
                    let modes = [1.0; MAX_WS];
                    let u = [0.0; MAX_WS];
                    let (mut fa, mut fb) = ([0.0; N_STATE], [0.0; N_STATE]);
                    // With the probe: the contact point's position too (results only).
                    let (mut pa, mut pb) = (Probe::zero(), Probe::zero());
                    rhs_probe::<f64, Config, true>(
                        &cone,
                        cone.config,
                        t,
                        &x,
                        &modes,
                        Some(&u),
                        &mut fa,
                        &mut pa,
                    );
                    rhs_probe::<f64, Config, true>(
                        &prof,
                        prof.config,
                        t,
                        &x,
                        &modes,
                        Some(&u),
                        &mut fb,
                        &mut pb,
                    );
                    let mut fc = [0.0; N_STATE];
                    rhs(&cone, t, &x, &modes, &u, &mut fc);
                    assert_eq!(fa, fc, "the probe changes no derivative");
                    for i in 0..cone.config.n_ws() {
                        let y = x[i * railsweep::physics::vehicle::WS_STRIDE];
                        assert!(pa.pos_l[i] == -y && pa.pos_r[i] == y, "cone: ∓y");
                        assert!(
                            pb.pos_l[i] == pa.pos_l[i] && pb.pos_r[i] == pa.pos_r[i],
                            "{vehicle} {kind} {model} curved {curved}: ws{}: the table's contact position",
                            i + 1
                        );
                    }
                    let scale = fa.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    for k in 0..N_STATE {
                        let d = (fa[k] - fb[k]).abs() / scale;
                        worst = worst.max(d);
                        assert!(
                            d < 1e-12,
                            "{vehicle} {kind} {model} curved {curved} λ = {lam}: slot {k}: cone {} vs table {} (x = {x:?})",
                            fa[k],
                            fb[k]
                        );
                    }
                }
            }
        }
    }
    println!("worst |cone − table| / max|f| = {worst:.2e}");
}

fn consts() -> ContactConsts<f64> {
    let mut p = Params::default();
    p.set_text("vehicle", "wheelset").unwrap();
    let mut c = Vehicle::<f64>::from_params(&p).unwrap().contact;
    c.f11 = 1.0e7;
    c.f22 = 0.9e7;
    c.f23 = 2.0e3;
    c.f33 = 30.0;
    c.wheel_load = 5.0e4;
    c.tab_y0 = -0.01;
    c.tab_inv_dy = 1.0 / 0.01;
    c.tab_last = 2.0;
    c
}

fn config(saturated: bool) -> Config {
    Config {
        vehicle: VehicleKind::Wheelset,
        wheelset: WheelsetKind::Solid,
        saturated,
        flange: false,
        track: false,
        profiles: true,
        terms: Terms::ALL,
    }
}

/// A constant table (every row the same values, zero slopes).
fn constant_table(v: [f64; N_FN]) -> TableRef {
    leak(TableData::linear(
        "const".into(),
        -0.01,
        0.01,
        3,
        v,
        [0.0; N_FN],
    ))
}

fn at_rest() -> WheelsetKinematics<f64> {
    WheelsetKinematics {
        y_r: 0.0,
        psi_r: 0.0,
        psi: 0.0,
        vy: 0.0,
        vy_r: 0.0,
        vpsi: 0.0,
        w_l: 0.0,
        w_r: 0.0,
        kappa: 0.0,
        cant: 0.0,
    }
}

/// The terms the cone has not got, each against its value computed by hand from the
/// physics (module doc of physics::contact::profile_contact):
/// - the spin of the contact angle: the wheel turns at Ω = V/r about the axle, whose
///   component about the left contact normal (0, −sin γ, cos γ) is −Ω sin γ, about
///   the right one +Ω sin γ; with F_y = −f23 ξsp each wheel is pushed toward the side
///   its normal leans from: F = f23 (sin γ_L/r_L) cos γ_L − f23 (sin γ_R/r_R) cos γ_R,
///   and the spin moments M_z = −f33 ξsp sum to f33 (s_L − s_R);
/// - the normal forces' lateral components −P tan γ_L + P tan γ_R, and their yaw
///   moment b ψ P (tan γ_L + tan γ_R);
/// - the gyroscopic moment −I_wy (V/r0) (dφ/dy) ẏ_r;
/// - the lateral creepage in the contact plane ξy / cos γ, its force projected back by
///   cos γ; the creep coefficients scaled per wheel; saturation at μ P / cos γ.
#[test]
fn profile_only_terms_have_their_hand_computed_values() {
    let mut c = consts();
    // Spin of the contact angle: distinct left and right values.
    let mut v = [0.0; N_FN];
    let (s_l, s_r, cos_l, cos_r) = (0.4, 0.1, 0.8, 0.95);
    v[col::SPIN_L] = s_l;
    v[col::SPIN_R] = s_r;
    v[col::COS_L] = cos_l;
    v[col::COS_R] = cos_r;
    for j in 0..4 {
        v[col::CREEP_L + j] = 1.0;
        v[col::CREEP_R + j] = 1.0;
    }
    c.table = constant_table(v);
    let r = profile_contact(&c, &at_rest(), &config(false));
    let want_fy = c.f23 * s_l * cos_l - c.f23 * s_r * cos_r;
    assert!(
        (r.fy - want_fy).abs() < 1e-9 * want_fy.abs(),
        "spin: {} vs {want_fy}",
        r.fy
    );
    let want_mz = c.f33 * (s_l - s_r);
    assert!(
        (r.mz - want_mz).abs() < 1e-9 * want_mz.abs(),
        "spin moment: {} vs {want_mz}",
        r.mz
    );

    // Normal forces: tan γ_L = 0.3, tan γ_R = 0.1, yawed by ψ.
    let mut v = [0.0; N_FN];
    v[col::TAN_L] = 0.3;
    v[col::TAN_R] = 0.1;
    v[col::COS_L] = 1.0;
    v[col::COS_R] = 1.0;
    c.table = constant_table(v);
    let mut k = at_rest();
    k.psi_r = 0.002;
    k.psi = 0.0; // no lateral creepage from the yaw in this check
    let r = profile_contact(&c, &k, &config(false));
    let want_fy = -c.wheel_load * 0.3 + c.wheel_load * 0.1;
    assert!(
        (r.fy - want_fy).abs() < 1e-9 * want_fy.abs(),
        "normal: {} vs {want_fy}",
        r.fy
    );
    let want_mz = c.b * 0.002 * c.wheel_load * 0.4;
    assert!(
        (r.mz - want_mz).abs() < 1e-9 * want_mz.abs(),
        "normal yaw: {} vs {want_mz}",
        r.mz
    );
    assert!((r.y_l + c.wheel_load * 0.3).abs() < 1e-9 && (r.y_r - c.wheel_load * 0.1).abs() < 1e-9);

    // Gyroscopic: the wheelset spinning at V/r0 rolls at φ̇ = (dφ/dy) ẏ_r; the yaw
    // moment is −I_wy (V/r0) φ̇ (Cho & Kwak eq 10's −I_wy (V/r0)(λ/b) ẏ with the cone's
    // dφ/dy = λ/b).
    let mut v = [0.0; N_FN];
    v[col::ROLL_Y] = 0.27;
    v[col::COS_L] = 1.0;
    v[col::COS_R] = 1.0;
    c.table = constant_table(v);
    c.gyro_spin = 42.0 * 30.0 / 0.45;
    let mut k = at_rest();
    k.vy = 0.01;
    k.vy_r = 0.01;
    let mut cfg = config(false);
    cfg.terms.roll = false;
    cfg.terms.spin_creep = false;
    let r = profile_contact(&c, &k, &cfg);
    let want = -c.gyro_spin * 0.27 * 0.01;
    // The lateral creepage ẏ/V gives no yaw moment (equal on both wheels).
    assert!(
        (r.mz - want).abs() < 1e-9 * want.abs(),
        "gyro: {} vs {want}",
        r.mz
    );

    // Lateral creepage in the contact plane with per-wheel coefficient ratios.
    let mut v = [0.0; N_FN];
    let (q_l, q_r) = (1.7, 0.6);
    v[col::COS_L] = cos_l;
    v[col::COS_R] = cos_r;
    for j in 0..4 {
        v[col::CREEP_L + j] = q_l;
        v[col::CREEP_R + j] = q_r;
    }
    c.table = constant_table(v);
    c.f23 = 0.0;
    c.f33 = 0.0;
    let mut cfg = config(false);
    cfg.terms.spin_creep = false;
    let mut k = at_rest();
    k.psi = 0.001; // ξy = −ψ
    let r = profile_contact(&c, &k, &cfg);
    let want_l = -(q_l * c.f22) * (-0.001 / cos_l) * cos_l;
    let want_r = -(q_r * c.f22) * (-0.001 / cos_r) * cos_r;
    assert!(
        (r.left.fy - want_l / cos_l).abs() < 1e-6 && (r.right.fy - want_r / cos_r).abs() < 1e-6
    );
    assert!(
        (r.fy - (want_l + want_r)).abs() < 1e-6 * want_l.abs(),
        "{} vs {}",
        r.fy,
        want_l + want_r
    );
    // Longitudinal creep from the rolling radii, with the ratios: a radius difference
    // turns the wheelset (yaw moment b (F_x,R − F_x,L)).
    let mut v2 = v;
    v2[col::RHO_L] = 0.002;
    v2[col::RHO_R] = -0.001;
    c.table = constant_table(v2);
    let r = profile_contact(&c, &at_rest(), &cfg);
    let (fx_l, fx_r) = (q_l * c.f11 * 0.002, q_r * c.f11 * -0.001);
    let want = c.b * (fx_r - fx_l);
    assert!(
        (r.mz - want).abs() < 1e-9 * want.abs(),
        "{} vs {want}",
        r.mz
    );
    // Saturation at μ N with N = P / cos γ: a large creepage gives |F| = μ P / cos γ.
    let mut k = at_rest();
    k.psi = 0.5;
    let r = profile_contact(&c, &k, &config(true));
    let mu = 1.0 / (c.inv_mu_n * c.wheel_load);
    let want_l = mu * c.wheel_load / cos_l;
    let f_l = (r.left.fx * r.left.fx + r.left.fy * r.left.fy).sqrt();
    assert!(
        (f_l - want_l).abs() < 1e-9 * want_l,
        "{} vs {want_l}",
        r.left.fy
    );
}

/// S1002 on 60E1 (1:40 and 1:20): the raw search is mirror symmetric (the right wheel at
/// y is the left wheel at −y: radius to 1e-4 of r0, angle to 2e-3 rad, worst printed;
/// measured 6e-9 and 2e-7 at 1:40, 5.9e-5 and 1.2e-3 at 1:20, where the residual sits in
/// conformal flange-root contact with a gap flat along the profile), the vehicle's table is symmetric exactly (it is built mirrored), the
/// centred wheelset rolls on its reference radius (ρ = 0) and the flange (contact angle
/// above 60°) is reached on both sides inside the table.
#[test]
fn profile_tables_are_mirror_symmetric_and_reach_the_flange() {
    use railsweep::geometry::profile::{RailProfile, WheelProfile};
    use railsweep::geometry::search::{Layout, Pair};
    let preset = railsweep::presets::params("wu-dcw-2014").unwrap();
    for incl in [0.025f64, 0.05] {
        let pair = Pair {
            wheel: WheelProfile::S1002,
            rail: RailProfile::R60E1,
            layout: Layout {
                inclination: incl.atan(),
                radius: preset.get(P::WheelRadius),
                ..Layout::default()
            },
        };
        let raw = pair.table(0.012, 480).unwrap();
        let n = raw.rows.len();
        let (mut worst_r, mut worst_a) = (0.0f64, 0.0f64);
        for k in 0..n {
            let (a, b) = (&raw.rows[k].left, &raw.rows[n - 1 - k].right);
            worst_r = worst_r.max((a.radius - b.radius).abs() / pair.layout.radius);
            worst_a = worst_a.max((a.angle - b.angle).abs());
        }
        println!("1:{:.0}: raw search, worst mirror difference: radius {worst_r:.1e} r0, angle {worst_a:.1e} rad", 1.0 / incl);
        assert!(
            worst_r < 1e-4 && worst_a < 2e-3,
            "1:{}: {worst_r} {worst_a}",
            1.0 / incl
        );

        let mut p = preset.clone();
        p.set_text("contact.geometry", "profiles").unwrap();
        p.set(P::RailInclination, incl).unwrap();
        let t = railsweep::physics::vehicle::profile_table(&p)
            .unwrap()
            .data();
        assert_eq!(t.rows, n);
        let pairs = [
            (col::RHO_L, col::RHO_R),
            (col::TAN_L, col::TAN_R),
            (col::SPIN_L, col::SPIN_R),
            (col::COS_L, col::COS_R),
            (col::CREEP_L, col::CREEP_R),
            (col::CREEP_L + 1, col::CREEP_R + 1),
            (col::CREEP_L + 2, col::CREEP_R + 2),
            (col::CREEP_L + 3, col::CREEP_R + 3),
            (col::ROLL_Y, col::ROLL_Y),
            (col::POS_L, col::POS_R),
        ];
        for k in 0..n {
            let (a, b) = (t.node(k), t.node(n - 1 - k));
            for &(l, r) in &pairs {
                assert_eq!(a[l], b[r], "1:{}: row {k} fn {l}/{r}", 1.0 / incl);
            }
            // The table's left wheel is the search's.
            let s = &raw.rows[k];
            let r_c = raw.centre().left.radius;
            assert!((a[col::RHO_L] - (s.left.radius - r_c) / r_c).abs() < 1e-12);
            assert!((a[col::TAN_L] - s.left.angle.tan()).abs() < 1e-12);
            assert!((a[col::POS_L] - s.left.s).abs() < 1e-15);
        }
        // The contact point runs toward the left wheel's flange as the wheelset moves
        // left (the cone's −y has the search's sign), onto the flange at the end.
        let (left_end, right_end) = (t.node(n - 1)[col::POS_L], t.node(0)[col::POS_L]);
        println!(
            "1:{:.0}: left contact point at y = +12 mm: {:.1} mm, at -12 mm: {:.1} mm",
            1.0 / incl,
            left_end * 1e3,
            right_end * 1e3
        );
        assert!(
            left_end < -0.01 && right_end > 0.005,
            "{left_end} {right_end}"
        );
        let c = t.node(n / 2);
        assert!(c[col::RHO_L] == 0.0 && c[col::RHO_R] == 0.0);
        let flange = 60f64.to_radians().tan();
        let steepest = (0..n).map(|k| t.node(k)[col::TAN_L]).fold(0.0, f64::max);
        assert!(
            steepest > flange,
            "1:{}: steepest left contact {:.1}°",
            1.0 / incl,
            steepest.atan().to_degrees()
        );
    }
}

/// The peak |y| of any wheelset over the last quarter of `seconds` of running at
/// `speed` from every wheelset displaced by `y0` [m] (the CPU back end, f32).
fn settled_amplitude(p: &Params, speed: f64, y0: f64, seconds: f64) -> Option<f64> {
    let mut q = p.clone();
    q.set(P::Speed, speed).unwrap();
    let v = Vehicle::<f32>::from_params(&q).unwrap();
    let steps = (seconds / q.get(P::TimeStep)).round() as u32;
    let r =
        railsweep::engine::integrate_variant(&v, &railsweep::engine::Run::new(steps, 0.002, y0));
    (!r.diverged).then(|| r.peak_y() as f64)
}

/// Issue 9: the nonlinearity of the profiles' contact gives the DCW bogie a subcritical
/// branch, a hunting limit cycle below its linear critical speed V_A (so V_B < V_A),
/// where the cone has none. Wu et al.'s DCW bogie (saturated creep, tangent track):
/// on S1002/60E1 at 0.86 V_A a small disturbance (0.5 mm) and a large one (6 mm) end on
/// different attractors, the large one a flange-contact limit cycle above the 2 mm
/// threshold; on the cone of `wheel.conicity` at 0.86 of its own V_A both decay.
/// (Measured when written: profiles V_A = 174.3 km/h; at 150 km/h 4.0 mm and 6.7 mm;
/// cone V_A = 156.6 km/h, at 135 km/h both below 0.01 mm.)
#[test]
fn dcw_bogie_on_s1002_hunts_below_its_linear_critical_speed_where_the_cone_does_not() {
    let mut p = railsweep::presets::params("wu-dcw-2014").unwrap();
    p.set_text("contact.model", "saturated").unwrap();
    p.set_text("track.radius", "0").unwrap();
    let mut prof = p.clone();
    prof.set_text("contact.geometry", "profiles").unwrap();
    for (name, q) in [("profiles", &prof), ("cone", &p)] {
        let va = railsweep::stability::critical_speed(q, 1.0, 150.0)
            .unwrap()
            .critical_speed_m_s
            .expect("a linear critical speed");
        let v = 0.86 * va;
        let small = settled_amplitude(q, v, 0.0005, 8.0).expect("no divergence");
        let large = settled_amplitude(q, v, 0.006, 8.0).expect("no divergence");
        println!(
            "{name}: V_A = {:.1} km/h; at {:.1} km/h from 0.5 mm: {:.3} mm, from 6 mm: {:.3} mm",
            va * 3.6,
            v * 3.6,
            small * 1e3,
            large * 1e3
        );
        if name == "profiles" {
            assert!(large > 0.002, "no hunting below V_A: {large}");
            assert!(
                large > small + 0.001,
                "one attractor only: {small} vs {large}"
            );
        } else {
            assert!(
                small < 1e-4 && large < 1e-4,
                "the cone hunts below V_A: {small}, {large}"
            );
        }
    }
}

/// `wheel.conicity_amplitude`: the cone runs with the profile pair's equivalent conicity
/// at that amplitude (EN 15302's convention), whatever `wheel.conicity` says. S1002 on
/// 60E1 at 1:40, 1435/1360 mm, r0 460 mm: 0.175 at 3 mm and 0.219 at 2 mm (docs/model.md
/// §13.4, within 0.004 of an independent implementation); 1:20 gives another value.
#[test]
fn conicity_from_profiles_at_an_amplitude() {
    let lam_of = |kv: &[(&str, &str)]| {
        let mut p = railsweep::presets::params("wu-dcw-2014").unwrap();
        p.set_text("wheel.radius", "0.46").unwrap();
        for (k, v) in kv {
            p.set_text(k, v).unwrap();
        }
        let v = Vehicle::<f64>::from_params(&p).unwrap();
        v.contact.lam_r0 * v.contact.r0
    };
    let at3 = lam_of(&[("wheel.conicity_amplitude", "3mm")]);
    assert!((at3 - 0.175).abs() < 0.001, "{at3}");
    let at2 = lam_of(&[
        ("wheel.conicity_amplitude", "2mm"),
        ("wheel.conicity", "0.9"),
    ]);
    assert!((at2 - 0.219).abs() < 0.001, "{at2}");
    let steep = lam_of(&[
        ("wheel.conicity_amplitude", "3mm"),
        ("track.rail_inclination", "0.05"),
    ]);
    assert!((steep - at3).abs() > 0.01, "1:20 {steep} vs 1:40 {at3}");
    assert!((lam_of(&[("wheel.conicity", "0.123")]) - 0.123).abs() < 1e-15);
    println!("λ_eq: 1:40 2 mm {at2:.4}, 3 mm {at3:.4}; 1:20 3 mm {steep:.4}");
}

/// The quasi-static wheel loads (docs/model.md §13.6) against the moment balance worked
/// by hand, and their effects in the profile path against hand values. A wheelset with
/// W = 100 kN, h_G = 1.5 m, s = 0.2, b = 0.75 m at 20 m/s on a left-hand R = 300 m curve
/// with 100 mm cant over 2b: the track-plane lateral acceleration a_q = V²/R − g φ acts
/// on W/g at h_G (1 + s) (the body's roll moves the centre of gravity outward by
/// s h_G a_q/g), so (Q_R − Q_L) b = W h_G (1 + s) a_q / g, Q_L + Q_R = W. At the
/// balancing speed V² = g φ R the loads are equal; on a right-hand curve the left wheel
/// is the heavier. Then, per wheel at Q_i: the normal forces' lateral components
/// −Q_L tan γ_L + Q_R tan γ_R and their yaw moment; the creep coefficients at Q_i
/// (f11, f22 ∝ Q^(2/3), f23 ∝ Q, f33 ∝ Q^(4/3): Hertz's ab ∝ Q^(2/3) in Kalker's
/// coefficients, computed here with powf); saturation at μ Q_i / cos γ_i.
#[test]
fn wheel_loads_follow_the_moment_balance_and_scale_the_contact() {
    use railsweep::physics::contact::load_ratios;
    let g = 9.80665;
    let (w, h, s, b, v, radius, cant) = (1.0e5, 1.5, 0.2, 0.75, 20.0, 300.0, 0.1);
    let mut p = Params::default();
    p.set_text("vehicle", "wheelset").unwrap();
    for (key, x) in [
        (P::AxleLoad, w),
        (P::CgHeight, h),
        (P::RollFlexibility, s),
        (P::HalfGauge, b),
        (P::Speed, v),
        (P::TrackRadius, radius),
        (P::TrackCurveLength, 100.0),
        (P::TrackCant, cant),
    ] {
        p.set(key, x).unwrap();
    }
    let veh = Vehicle::<f64>::from_params(&p).unwrap();
    assert!(veh.config.terms.load_transfer && veh.config.track);
    let phi = cant / (2.0 * b);
    let mut k = at_rest();
    k.kappa = 1.0 / radius;
    k.cant = phi;
    let a_q = v * v / radius - g * phi;
    let dq = w * h * (1.0 + s) * a_q / g / (2.0 * b); // per wheel
    let pw = w / 2.0;
    let (ql, qr) = load_ratios(&veh.contact, &k, &veh.config);
    println!(
        "Q_L {:.1} N, Q_R {:.1} N (hand: {:.1}, {:.1})",
        ql * pw,
        qr * pw,
        pw - dq,
        pw + dq
    );
    assert!(
        (ql * pw - (pw - dq)).abs() < 1e-9 * pw,
        "Q_L {} vs {}",
        ql * pw,
        pw - dq
    );
    assert!(
        (qr * pw - (pw + dq)).abs() < 1e-9 * pw,
        "Q_R {} vs {}",
        qr * pw,
        pw + dq
    );
    assert!(dq > 0.1 * pw, "the case has a real load transfer");
    // Right-hand curve: the mirror image.
    let mut pr = p.clone();
    pr.set(P::TrackRadius, -radius).unwrap();
    let vr = Vehicle::<f64>::from_params(&pr).unwrap();
    let mut kr = k;
    kr.kappa = -k.kappa;
    kr.cant = -phi;
    let (ql_r, qr_r) = load_ratios(&vr.contact, &kr, &vr.config);
    assert!((ql_r - qr).abs() < 1e-12 && (qr_r - ql).abs() < 1e-12);
    // The balancing speed: equal loads.
    let mut pb = p.clone();
    pb.set(P::Speed, (g * phi * radius).sqrt()).unwrap();
    let vb = Vehicle::<f64>::from_params(&pb).unwrap();
    let (qlb, qrb) = load_ratios(&vb.contact, &k, &vb.config);
    assert!(
        (qlb - 1.0).abs() < 1e-12 && (qrb - 1.0).abs() < 1e-12,
        "{qlb} {qrb}"
    );

    // The effects in the profile path, at these loads.
    let mut c = consts();
    c.lt_v2 = veh.contact.lt_v2;
    c.lt_g = veh.contact.lt_g;
    c.b = b;
    c.wheel_load = pw;
    let (q_l, q_r) = (pw - dq, pw + dq);
    let mut cfg = config(false);
    cfg.track = true;
    cfg.terms.load_transfer = true;
    let close = |got: f64, want: f64, what: &str| {
        assert!(
            (got - want).abs() < 1e-9 * want.abs(),
            "{what}: {got} vs {want}"
        );
    };
    // Normal forces: tan γ_L = 0.3, tan γ_R = 0.1, no creep (zero coefficient ratios).
    let mut t = [0.0; N_FN];
    t[col::TAN_L] = 0.3;
    t[col::TAN_R] = 0.1;
    t[col::COS_L] = 1.0;
    t[col::COS_R] = 1.0;
    c.table = constant_table(t);
    let mut kp = k;
    kp.psi_r = 0.002;
    let r = profile_contact(&c, &kp, &cfg);
    close(r.fy, -q_l * 0.3 + q_r * 0.1, "normal forces");
    close(
        r.mz,
        b * 0.002 * (q_l * 0.3 + q_r * 0.1),
        "their yaw moment",
    );
    close(r.load_l, q_l / pw, "load_l");
    close(r.load_r, q_r / pw, "load_r");
    // Creep coefficients at the wheel loads: ξx_L = −b κ, ξx_R = +b κ, ξsp = κ, ξy = −ψ.
    let mut t = [0.0; N_FN];
    t[col::COS_L] = 1.0;
    t[col::COS_R] = 1.0;
    for j in 0..4 {
        t[col::CREEP_L + j] = 1.0;
        t[col::CREEP_R + j] = 1.0;
    }
    c.table = constant_table(t);
    let mut kc = k;
    kc.psi = 0.001;
    let r = profile_contact(&c, &kc, &cfg);
    let (ml, mr) = ((q_l / pw).powf(2.0 / 3.0), (q_r / pw).powf(2.0 / 3.0));
    let kappa = k.kappa;
    close(r.left.fx, c.f11 * ml * b * kappa, "F_x,L");
    close(r.right.fx, -c.f11 * mr * b * kappa, "F_x,R");
    let fy = |m: f64, q: f64| c.f22 * m * 0.001 - c.f23 * (q / pw) * kappa;
    close(r.left.fy, fy(ml, q_l), "F_y,L");
    close(r.right.fy, fy(mr, q_r), "F_y,R");
    let mz = |q: f64| c.f23 * (q / pw) * -0.001 - c.f33 * (q / pw).powf(4.0 / 3.0) * kappa;
    close(r.left.mz, mz(q_l), "M_z,L");
    close(r.right.mz, mz(q_r), "M_z,R");
    // Saturation at μ Q_i / cos γ_i.
    let mut t2 = t;
    t2[col::COS_L] = 0.8;
    t2[col::COS_R] = 0.9;
    c.table = constant_table(t2);
    let mut ks = k;
    ks.psi = 0.5;
    let r = profile_contact(&c, &ks, &config_sat(cfg));
    let mu = 1.0 / (c.inv_mu_n * pw);
    let norm =
        |f: &railsweep::physics::contact::WheelForces<f64>| (f.fx * f.fx + f.fy * f.fy).sqrt();
    close(norm(&r.left), mu * q_l / 0.8, "saturated |F_L|");
    close(norm(&r.right), mu * q_r / 0.9, "saturated |F_R|");
}

fn config_sat(mut c: Config) -> Config {
    c.saturated = true;
    c
}
