//! Wheel–rail contact of one wheelset: creepages, Kalker creep forces (linear or
//! saturated), gravitational stiffness, the gyroscopic yaw moment, and flange contact.
//!
//! The GPU kernel is generated from this code (`engine::kernel`). Conventions (docs/model.md):
//! x forward, y to the left, z up; the left wheel is at +b. The rolling radius of the
//! left wheel is r0 + λ·y_r, of the right wheel r0 − λ·y_r, where y_r = y − y_t is the
//! lateral displacement relative to the rails. Creep forces act on the wheels and are
//! per wheel (force = coefficient × creepage), following Garg & Dukkipati (1984) as
//! used by Cho & Kwak (2012, seeds/000 eqs 9–14, 33–38).
//!
//! Creepages (linearised, wheel left L / right R; ω_L, ω_R are spin-speed perturbations
//! from V/r0, zero for a solid axle):
//! - longitudinal: ξx_L = −b(ψ̇/V + κ) − λ y_r / r0 − r0 ω_L / V, ξx_R = +b(ψ̇/V + κ) + λ y_r / r0 − r0 ω_R / V
//! - lateral: ξy = ẏ/V − ψ + ε_roll ẏ_r/V with ε_roll = r0 λ / b (wheelset roll rate)
//! - spin: ξsp = ψ̇/V + κ
//!
//! Forces on each wheel: Fx = −f11 ξx, Fy = −f22 ξy − f23 ξsp, Mz = f23 ξy − f33 ξsp,
//! all scaled in the saturated model by ε(u) = 1 − u/3 + u²/27 (u < 3) or 1/u, where
//! u = √(Fx² + Fy²) / (μ N) (Shen, Hedrick & Elkins 1983; Cho & Kwak eq 33).

use super::real::Real;
use super::vehicle::Config;

/// Per-variant contact constants of one wheelset (all wheelsets of a vehicle share them).
#[derive(Clone, Copy, Debug)]
pub struct ContactConsts<R: Real> {
    /// Contact half gauge b [m].
    pub b: R,
    /// Nominal rolling radius r0 [m].
    pub r0: R,
    /// λ / r0 [1/m].
    pub lam_r0: R,
    /// r0 / V [s].
    pub r0_v: R,
    /// 1 / V [s/m].
    pub inv_v: R,
    /// V [m/s] (for frictional power).
    pub v: R,
    /// Longitudinal creep coefficient f11 per wheel [N].
    pub f11: R,
    /// Lateral creep coefficient f22 per wheel [N].
    pub f22: R,
    /// Lateral/spin creep coefficient f23 per wheel [N·m].
    pub f23: R,
    /// Spin creep coefficient f33 per wheel [N·m²].
    pub f33: R,
    /// Roll-rate lateral creepage factor r0 λ / b (0 when switched off) [1].
    pub eps_roll: R,
    /// 1 / (μ N), N = W/2 the static wheel load [1/N].
    pub inv_mu_n: R,
    /// Lateral gravitational stiffness W λ / b (0 when off) [N/m].
    pub k_grav_y: R,
    /// Yaw gravitational stiffness magnitude W λ b (0 when off); it destabilises [N·m/rad].
    pub k_grav_psi: R,
    /// Gyroscopic coefficient 2 I_wheel (V/r0)(λ/b) (0 when off) [N·s].
    pub gyro: R,
    /// Lateral rail stiffness beyond the flange clearance (0 when off) [N/m].
    pub flange_k: R,
    /// Flange clearance δ [m].
    pub flange_delta: R,
    /// The static wheel load P = W/2 when the gravitational stiffness is on, else 0 [N]
    /// (profile contact: the normal forces' lateral components).
    pub wheel_load: R,
    /// r0 when the roll-rate creepage is on, else 0 [m] (profile contact: the lateral
    /// slip r0 (dφ/dy) ẏ_r of the contact from the wheelset's roll).
    pub roll_r0: R,
    /// I_wy V / r0, the wheelset's spin angular momentum (0 when the gyroscopic term is
    /// off) [N·m·s]: profile contact multiplies it by the roll rate (dφ/dy) ẏ_r.
    pub gyro_spin: R,
    /// Quasi-static load transfer per unit curvature, k V² with k = h_G (1 + s) / (b g)
    /// (`vehicle.cg_height` h_G, `vehicle.roll_flexibility` s; 0 without) [m]: the
    /// outer-minus-inner wheel load ΔQ/P = k (V² κ − g φ) ([`load_ratios`]).
    pub lt_v2: R,
    /// k g, the same per unit cant angle [1].
    pub lt_g: R,
    /// The variant's contact table ([`super::contact_table`]; unused by the cone).
    pub table: R::Table,
    /// First grid point of the table y0 [m].
    pub tab_y0: R,
    /// 1 / grid step [1/m].
    pub tab_inv_dy: R,
    /// Last row index of the table (rows − 1), a whole number.
    pub tab_last: R,
}

/// Kinematic inputs of one wheelset, relative to the track frame at its station.
#[derive(Clone, Copy, Debug)]
pub struct WheelsetKinematics<R> {
    /// Lateral displacement relative to the rails y − y_t [m].
    pub y_r: R,
    /// Yaw relative to the rails ψ − dy_t/ds [rad].
    pub psi_r: R,
    /// Yaw angle relative to the track tangent ψ [rad].
    pub psi: R,
    /// Lateral velocity ẏ [m/s].
    pub vy: R,
    /// Lateral velocity relative to the rails ẏ − V dy_t/ds [m/s].
    pub vy_r: R,
    /// Yaw rate ψ̇ [rad/s].
    pub vpsi: R,
    /// Spin perturbation of the left wheel [rad/s].
    pub w_l: R,
    /// Spin perturbation of the right wheel [rad/s].
    pub w_r: R,
    /// Track curvature at the wheelset [1/m].
    pub kappa: R,
    /// Cant angle at the wheelset [rad] (positive raises the right rail).
    pub cant: R,
}

/// Creepages of one wheel.
#[derive(Clone, Copy, Debug)]
pub struct WheelCreep<R> {
    /// Longitudinal [1].
    pub xi_x: R,
    /// Lateral [1].
    pub xi_y: R,
    /// Spin [1/m].
    pub xi_sp: R,
}

/// Creepages of one wheelset (linear kinematics).
#[derive(Clone, Copy, Debug)]
pub struct Creepages<R> {
    /// Longitudinal creepage, left wheel.
    pub xi_x_l: R,
    /// Longitudinal creepage, right wheel.
    pub xi_x_r: R,
    /// Lateral creepage (both wheels).
    pub xi_y: R,
    /// Spin creepage (both wheels) [1/m].
    pub xi_sp: R,
}

/// Creep forces on one wheel (by the rail on the wheel).
#[derive(Clone, Copy, Debug)]
pub struct WheelForces<R> {
    /// Longitudinal force [N].
    pub fx: R,
    /// Lateral force [N].
    pub fy: R,
    /// Spin moment about the contact normal [N·m].
    pub mz: R,
}

/// Resultant of the contact of one wheelset.
#[derive(Clone, Copy, Debug)]
pub struct WheelsetContact<R> {
    /// Lateral force on the wheelset from creep, gravity and flange [N].
    pub fy: R,
    /// Yaw moment on the wheelset [N·m].
    pub mz: R,
    /// Torque about the axle on the left wheel [N·m].
    pub torque_l: R,
    /// Torque about the axle on the right wheel [N·m].
    pub torque_r: R,
    /// Creep forces on the left wheel.
    pub left: WheelForces<R>,
    /// Creep forces on the right wheel.
    pub right: WheelForces<R>,
    /// Lateral force of the left rail on the left wheel in the track frame [N]: creep
    /// and flange (cone), or creep and the normal force's lateral component (profiles).
    pub y_l: R,
    /// The same on the right wheel [N].
    pub y_r: R,
    /// Creepages of the left wheel.
    pub creep_l: WheelCreep<R>,
    /// Creepages of the right wheel.
    pub creep_r: WheelCreep<R>,
    /// Vertical load of the left wheel over the static wheel load, Q_L / P (1 without
    /// load transfer; not floored: a value ≤ 0 is a wheel that has lifted).
    pub load_l: R,
    /// The same for the right wheel, Q_R / P.
    pub load_r: R,
    /// Contact point on the left wheel's profile from its taping line, positive toward
    /// the field side [m]: −y_r on the cone (the tread point; a flange contact of the
    /// cone model is a spring, not a point), the table's s_L with profiles. For the
    /// results only (`curving`'s contact position).
    pub pos_l: R,
    /// The same on the right wheel: +y_r on the cone, the table's s_R [m].
    pub pos_r: R,
}

impl<R: Real> crate::physics::real::Blend<R> for WheelsetContact<R> {
    #[inline(always)]
    fn blend(f: R::Flag, a: Self, b: Self) -> Self {
        use crate::physics::real::Blend;
        WheelsetContact {
            fy: R::select_flag(f, a.fy, b.fy),
            mz: R::select_flag(f, a.mz, b.mz),
            torque_l: R::select_flag(f, a.torque_l, b.torque_l),
            torque_r: R::select_flag(f, a.torque_r, b.torque_r),
            left: Blend::blend(f, a.left, b.left),
            right: Blend::blend(f, a.right, b.right),
            y_l: R::select_flag(f, a.y_l, b.y_l),
            y_r: R::select_flag(f, a.y_r, b.y_r),
            creep_l: Blend::blend(f, a.creep_l, b.creep_l),
            creep_r: Blend::blend(f, a.creep_r, b.creep_r),
            load_l: R::select_flag(f, a.load_l, b.load_l),
            load_r: R::select_flag(f, a.load_r, b.load_r),
            pos_l: R::select_flag(f, a.pos_l, b.pos_l),
            pos_r: R::select_flag(f, a.pos_r, b.pos_r),
        }
    }
}

/// Creepages from the kinematics. Terms absent from `cfg` (curvature without track
/// input, wheel spin of a solid axle, roll creepage) are not evaluated.
#[inline(always)]
pub fn creepages<R: Real>(
    c: &ContactConsts<R>,
    k: &WheelsetKinematics<R>,
    cfg: &Config,
) -> Creepages<R> {
    let _scope = R::scope("contact::creepages");
    let sw = cfg.switches::<R>();
    let yaw = k.vpsi * c.inv_v; // ψ̇/V + κ
    let yaw = crate::choose!(R, sw.track, yaw + k.kappa, yaw);
    let by = c.b * yaw;
    let rr = c.lam_r0 * k.y_r; // λ y_r / r0
    let mut xi_x_l = -by - rr;
    let mut xi_x_r = by + rr;
    if cfg.has_spin() {
        xi_x_l = xi_x_l - c.r0_v * k.w_l;
        xi_x_r = xi_x_r - c.r0_v * k.w_r;
    }
    let xi_y = k.vy * c.inv_v - k.psi;
    let xi_y = crate::choose!(R, sw.roll, xi_y + c.eps_roll * (k.vy_r * c.inv_v), xi_y);
    Creepages {
        xi_x_l,
        xi_x_r,
        xi_y,
        xi_sp: yaw,
    }
}

/// Saturation factor ε(u) of the Shen–Hedrick–Elkins cubic law, u = |F_linear| / (μN).
#[inline(always)]
pub fn saturation<R: Real>(u: R) -> R {
    let _scope = R::scope("contact::saturation");
    let one = R::c(1.0);
    let poly = one - u * (R::c(1.0 / 3.0) - u * R::c(1.0 / 27.0));
    R::select_lt(u, R::c(3.0), poly, one / u)
}

/// Smallest wheel load the contact forces are computed with, as a fraction of the
/// static load: below it (in curves far beyond the overturning limit) the load is
/// floored here so that the saturation limit μQ stays positive. The result columns
/// report the unfloored load ([`WheelsetContact::load_l`]).
pub const LOAD_FLOOR: f64 = 0.05;

/// Vertical wheel loads over the static wheel load P = W/2, (Q_L/P, Q_R/P) =
/// (1 − d, 1 + d) with d = k (V² κ − g φ), k = h_G (1 + s) / (b g) (docs/model.md
/// §13.6): the moment of the quasi-static lateral load m (V² κ − g φ) of the mass the
/// wheelset carries, at its centre of gravity h_G above the rails, about the low
/// wheel's contact point, the body's roll in the suspension (flexibility coefficient
/// s: the body rolls by s times the track-plane lateral acceleration over g, EN
/// 15273-1; seed 002 eq 2) moving the centre of gravity outward by s h_G (a_q/g).
/// (1, 1) without load transfer. In a left curve (κ > 0) with cant deficiency the
/// right (outer) wheel is the heavier.
#[inline(always)]
pub fn load_ratios<R: Real>(
    c: &ContactConsts<R>,
    k: &WheelsetKinematics<R>,
    cfg: &Config,
) -> (R, R) {
    let sw = cfg.switches::<R>();
    let one = R::c(1.0);
    let d = crate::choose!(
        R,
        sw.load_transfer,
        c.lt_v2 * k.kappa - c.lt_g * k.cant,
        R::c(0.0)
    );
    (
        crate::choose!(R, sw.load_transfer, one - d, one),
        crate::choose!(R, sw.load_transfer, one + d, one),
    )
}

/// q^(1/3) for q > 0 by five Newton steps on z³ = q from the tangent at q = 1,
/// z ← (2z + q/z²)/3, with only the operations both back ends round alike (+, ×, ÷):
/// to 4 ulp of f64 over q = 0.3–2 and to 1e-9 down to [`LOAD_FLOOR`] (unit test; an f32
/// step converges in four).
#[inline(always)]
pub fn cube_root<R: Real>(q: R) -> R {
    let third = R::c(1.0 / 3.0);
    let mut z = (R::c(2.0) + q) * third;
    for _ in 0..5 {
        z = (z + z + q / (z * z)) * third;
    }
    z
}

/// One wheel's vertical load and the powers of it the contact needs, computed once
/// per wheelset and step for both contact models ([`wheel_loads`]).
#[derive(Clone, Copy, Debug)]
pub struct WheelLoad<R> {
    /// Q / P as the load transfer gives it (not floored: ≤ 0 is a lifted wheel).
    pub load: R,
    /// Q / P floored at [`LOAD_FLOOR`], the load the contact forces use.
    pub q: R,
    /// q^(2/3).
    pub m2: R,
    /// q^(4/3).
    pub qm: R,
    /// 1 / q.
    pub inv_q: R,
}

/// The two wheels' loads ([`load_ratios`]) and their powers; all ones (not computed)
/// without load transfer.
#[inline(always)]
pub fn wheel_loads<R: Real>(
    c: &ContactConsts<R>,
    k: &WheelsetKinematics<R>,
    cfg: &Config,
) -> (WheelLoad<R>, WheelLoad<R>) {
    let _scope = R::scope("contact::wheel_loads");
    let sw = cfg.switches::<R>();
    let (l, r) = load_ratios(c, k, cfg);
    (
        wheel_load(l, sw.load_transfer),
        wheel_load(r, sw.load_transfer),
    )
}

/// One wheel's [`WheelLoad`] from its load ratio `load` = Q/P (all ones when `on` is
/// false). A function, not a closure: a closure is not inlined into the CPU lanes'
/// `#[target_feature]` functions and then runs its vector operations as calls, eight
/// times slower for the whole step (measured on the curving bench, docs/performance.md).
#[inline(always)]
fn wheel_load<R: Real>(load: R, on: R::Flag) -> WheelLoad<R> {
    let one = R::c(1.0);
    crate::choose_with!(
        R,
        on,
        {
            let q = load.max(R::c(LOAD_FLOOR));
            let m = cube_root(q);
            WheelLoad {
                load,
                q,
                m2: m * m,
                qm: q * m,
                inv_q: one / q,
            }
        },
        WheelLoad {
            load: one,
            q: one,
            m2: one,
            qm: one,
            inv_q: one,
        }
    )
}

/// One wheel's creep coefficients and saturation limit at its load.
#[derive(Clone, Copy, Debug)]
pub struct Loading<R> {
    /// f11 at the wheel's load [N].
    pub f11: R,
    /// f22 [N].
    pub f22: R,
    /// f23 [N·m].
    pub f23: R,
    /// f33 [N·m²].
    pub f33: R,
    /// 1 / (μ Q) [1/N].
    pub inv_mu_n: R,
}

/// The coefficients `f` (at the static load P) and `inv_mu_n` = 1/(μP) at the wheel
/// load Q = q P: Hertz's contact ellipse has ab ∝ Q^(2/3), Kalker's coefficients are
/// G ab C11, G ab C22, G (ab)^(3/2) C23 and G (ab)² C33 (Kalker 1967), so f11 and f22
/// scale with q^(2/3), f23 with q and f33 with q^(4/3); the saturation limit is μ Q.
/// Unchanged without load transfer.
#[inline(always)]
pub fn loading<R: Real>(f: [R; 4], inv_mu_n: R, w: &WheelLoad<R>, cfg: &Config) -> Loading<R> {
    let sw = cfg.switches::<R>();
    crate::choose_with!(
        R,
        sw.load_transfer,
        Loading {
            f11: f[0] * w.m2,
            f22: f[1] * w.m2,
            f23: f[2] * w.q,
            f33: f[3] * w.qm,
            inv_mu_n: inv_mu_n * w.inv_q,
        },
        Loading {
            f11: f[0],
            f22: f[1],
            f23: f[2],
            f33: f[3],
            inv_mu_n,
        },
    )
}

impl<R: Copy> Loading<R> {
    /// (f11, f22, f23, f33).
    #[inline(always)]
    pub fn coefficients(&self) -> [R; 4] {
        [self.f11, self.f22, self.f23, self.f33]
    }
}

/// Linear Kalker forces on one wheel with the coefficients (f11, f22, f23, f33) and
/// 1/(μN) given, saturated when `cfg.saturated`; without spin creep (f23 = f33 = 0)
/// the spin terms and the spin moment are not evaluated (Mz = 0).
#[inline(always)]
pub fn wheel_forces_with<R: Real>(
    f: [R; 4],
    inv_mu_n: R,
    xi_x: R,
    xi_y: R,
    xi_sp: R,
    cfg: &Config,
) -> WheelForces<R> {
    let sw = cfg.switches::<R>();
    let spin = sw.spin_creep;
    let [f11, f22, f23, f33] = f;
    let fx = -(f11 * xi_x);
    let fy = -(f22 * xi_y);
    let fy = crate::choose!(R, spin, fy - f23 * xi_sp, fy);
    let mz = crate::choose!(R, spin, f23 * xi_y - f33 * xi_sp, R::c(0.0));
    let linear = WheelForces { fx, fy, mz };
    crate::choose_with!(
        R,
        sw.saturated,
        {
            let u = (fx * fx + fy * fy).sqrt() * inv_mu_n;
            let eps = saturation(u);
            WheelForces {
                fx: fx * eps,
                fy: fy * eps,
                mz: crate::choose!(R, spin, mz * eps, mz),
            }
        },
        linear,
    )
}

/// Flange force: a dead-band spring, −K_r (y_r − δ) beyond +δ, −K_r (y_r + δ) beyond −δ
/// (Cho & Kwak 2012 eq 34).
#[inline(always)]
pub fn flange_force<R: Real>(c: &ContactConsts<R>, y_r: R) -> R {
    let _scope = R::scope("contact::flange_force");
    let zero = R::c(0.0);
    let over = (y_r - c.flange_delta).max(zero) + (y_r + c.flange_delta).min(zero);
    -(c.flange_k * over)
}

/// All contact forces and moments on one wheelset: the cone model
/// ([`cone_contact`]) or the profiles' ([`profile_contact`]), as the variant's
/// `contact.geometry` says.
#[inline(always)]
pub fn wheelset_contact<R: Real>(
    c: &ContactConsts<R>,
    k: &WheelsetKinematics<R>,
    cfg: &Config,
) -> WheelsetContact<R> {
    let sw = cfg.switches::<R>();
    let loads = wheel_loads(c, k, cfg);
    match R::known(sw.profiles) {
        Some(true) => profile_contact_at(c, k, loads, cfg),
        Some(false) => cone_contact_at(c, k, loads, cfg),
        None => {
            let cone = cone_contact_at(c, k, loads, cfg);
            crate::choose_with!(R, sw.profiles, profile_contact_at(c, k, loads, cfg), cone)
        }
    }
}

/// The cone model's contact forces and moments on one wheelset (Cho & Kwak 2012 eqs
/// 9–12, 33–34). Terms absent from `cfg` are not evaluated; the ones present are
/// summed in one fixed order.
#[inline(always)]
pub fn cone_contact<R: Real>(
    c: &ContactConsts<R>,
    k: &WheelsetKinematics<R>,
    cfg: &Config,
) -> WheelsetContact<R> {
    cone_contact_at(c, k, wheel_loads(c, k, cfg), cfg)
}

/// [`cone_contact`] at the wheel loads `loads` ([`wheel_loads`]).
#[inline(always)]
pub fn cone_contact_at<R: Real>(
    c: &ContactConsts<R>,
    k: &WheelsetKinematics<R>,
    (wl, wr): (WheelLoad<R>, WheelLoad<R>),
    cfg: &Config,
) -> WheelsetContact<R> {
    let _scope = R::scope("contact::cone_contact");
    let sw = cfg.switches::<R>();
    let zero = R::c(0.0);
    let cr = creepages(c, k, cfg);
    let f = [c.f11, c.f22, c.f23, c.f33];
    let fl = loading(f, c.inv_mu_n, &wl, cfg);
    let fr = loading(f, c.inv_mu_n, &wr, cfg);
    let left = wheel_forces_with(
        fl.coefficients(),
        fl.inv_mu_n,
        cr.xi_x_l,
        cr.xi_y,
        cr.xi_sp,
        cfg,
    );
    let right = wheel_forces_with(
        fr.coefficients(),
        fr.inv_mu_n,
        cr.xi_x_r,
        cr.xi_y,
        cr.xi_sp,
        cfg,
    );
    let f_flange = crate::choose!(R, sw.flange, flange_force(c, k.y_r), zero);
    let half = R::c(0.5);
    // Lateral: creep + gravitational restoring + flange. With unequal wheel loads the
    // cone's normal forces (contact angles tan γ = λ (1 ± y_r/b), the angles behind
    // W λ / b and W λ b) give −P q_L tan γ_L + P q_R tan γ_R
    // = −(W λ / 2b) (y_r (q_L + q_R) − b (q_R − q_L)).
    let fy = left.fy + right.fy;
    let fy = crate::choose!(
        R,
        sw.gravity,
        crate::choose!(
            R,
            sw.load_transfer,
            fy - half * (c.k_grav_y * (k.y_r * (wl.q + wr.q) - c.b * (wr.q - wl.q))),
            fy - c.k_grav_y * k.y_r
        ),
        fy
    );
    let fy = crate::choose!(R, sw.flange, fy + f_flange, fy);
    // Yaw: longitudinal creep couple, spin moments, gravitational (destabilising) and
    // gyroscopic terms (Cho & Kwak eqs 10, 12); with unequal loads the normal forces'
    // moment b ψ_r P (q_L tan γ_L + q_R tan γ_R).
    let mz = c.b * (right.fx - left.fx);
    let mz = crate::choose!(R, sw.spin_creep, mz + left.mz + right.mz, mz);
    let mz = crate::choose!(
        R,
        sw.gravity,
        crate::choose!(
            R,
            sw.load_transfer,
            mz + half
                * (k.psi_r
                    * (c.k_grav_psi * (wl.q + wr.q)
                        + c.k_grav_y * (c.b * (k.y_r * (wl.q - wr.q))))),
            mz + c.k_grav_psi * k.psi_r
        ),
        mz
    );
    let mz = crate::choose!(R, sw.gyro, mz - c.gyro * k.vy_r, mz);
    let (torque_l, torque_r) = if cfg.has_spin() {
        (-(c.r0 * left.fx), -(c.r0 * right.fx))
    } else {
        (zero, zero)
    };
    // The flange force acts on the wheel whose flange touches: the left one when the
    // wheelset is displaced to the left (y_r > 0).
    let y_l = crate::choose!(
        R,
        sw.flange,
        left.fy + R::select_lt(zero, k.y_r, f_flange, zero),
        left.fy
    );
    let y_r = crate::choose!(
        R,
        sw.flange,
        right.fy + R::select_lt(k.y_r, zero, f_flange, zero),
        right.fy
    );
    WheelsetContact {
        fy,
        mz,
        torque_l,
        torque_r,
        left,
        right,
        y_l,
        y_r,
        creep_l: WheelCreep {
            xi_x: cr.xi_x_l,
            xi_y: cr.xi_y,
            xi_sp: cr.xi_sp,
        },
        creep_r: WheelCreep {
            xi_x: cr.xi_x_r,
            xi_y: cr.xi_y,
            xi_sp: cr.xi_sp,
        },
        load_l: wl.load,
        load_r: wr.load,
        pos_l: -k.y_r,
        pos_r: k.y_r,
    }
}

/// Contact forces and moments on one wheelset from the profiles' contact table
/// ([`super::contact_table`], docs/model.md §13.5). With the table's functions at y_r
/// (ρ = (r − r0)/r0, tan γ, dφ/dy, sin γ / r and the creep-coefficient ratios q per
/// wheel, L at +b, R at −b, angles positive toward the track centre, and cos γ) and
/// P the static wheel load:
///
/// - creepages (ρ = (r − r_c)/r_c, r_c the centred rolling radius): ξx_L = −b(ψ̇/V + κ) − ρ_L − r0 ω_L/V, ξx_R = +b(ψ̇/V + κ) − ρ_R − r0 ω_R/V;
///   ξy_i = (ẏ/V − ψ + r0 (dφ/dy) ẏ_r/V) / cos γ_i (the lateral slip in the contact
///   plane); ξsp_L = (ψ̇/V + κ) cos γ_L − sin γ_L/r_L, ξsp_R = (ψ̇/V + κ) cos γ_R +
///   sin γ_R/r_R (the wheel's spin about the contact normal, whose lateral component
///   is −sin γ on the left wheel, +sin γ on the right);
/// - creep forces in each contact plane with the coefficients q_i f_ij, saturated at
///   μ N_i, N_i = P / cos γ_i (vertical equilibrium of each wheel);
/// - lateral force on the wheelset: F_y,L cos γ_L + F_y,R cos γ_R − P (tan γ_L − tan γ_R),
///   the last term the normal forces' lateral components (the gravitational stiffness,
///   including the flange's: no dead-band spring);
/// - yaw moment: b (F_x,R − F_x,L) + M_z,L + M_z,R + b ψ_r P (tan γ_L + tan γ_R) (the
///   normal forces' lateral components at the yawed contact points) − I_wy (V/r0)
///   (dφ/dy) ẏ_r (gyroscopic).
///
/// With the cone's table ([`super::contact_table::cone_coefficients`]: small angles, no
/// spin from the contact angle) this is the cone model to rounding (tests/it/profiles.rs).
#[inline(always)]
pub fn profile_contact<R: Real>(
    c: &ContactConsts<R>,
    k: &WheelsetKinematics<R>,
    cfg: &Config,
) -> WheelsetContact<R> {
    profile_contact_at(c, k, wheel_loads(c, k, cfg), cfg)
}

/// [`profile_contact`] at the wheel loads `loads` ([`wheel_loads`]).
#[inline(always)]
pub fn profile_contact_at<R: Real>(
    c: &ContactConsts<R>,
    k: &WheelsetKinematics<R>,
    (wl, wr): (WheelLoad<R>, WheelLoad<R>),
    cfg: &Config,
) -> WheelsetContact<R> {
    use super::contact_table::{col, lookup};
    let g = lookup::<R>(c.table, c.tab_y0, c.tab_inv_dy, c.tab_last, k.y_r).f;
    let _scope = R::scope("contact::profile_contact");
    let sw = cfg.switches::<R>();
    let zero = R::c(0.0);
    let (tan_l, tan_r) = (g[col::TAN_L], g[col::TAN_R]);
    let (cos_l, cos_r) = (g[col::COS_L], g[col::COS_R]);
    let yaw = k.vpsi * c.inv_v;
    let yaw = crate::choose!(R, sw.track, yaw + k.kappa, yaw);
    let by = c.b * yaw;
    let mut xi_x_l = -by - g[col::RHO_L];
    let mut xi_x_r = by - g[col::RHO_R];
    if cfg.has_spin() {
        xi_x_l = xi_x_l - c.r0_v * k.w_l;
        xi_x_r = xi_x_r - c.r0_v * k.w_r;
    }
    let xi_y = k.vy * c.inv_v - k.psi;
    let xi_y = crate::choose!(
        R,
        sw.roll,
        xi_y + c.roll_r0 * g[col::ROLL_Y] * (k.vy_r * c.inv_v),
        xi_y
    );
    let creep_l = WheelCreep {
        xi_x: xi_x_l,
        xi_y: xi_y / cos_l,
        xi_sp: yaw * cos_l - g[col::SPIN_L],
    };
    let creep_r = WheelCreep {
        xi_x: xi_x_r,
        xi_y: xi_y / cos_r,
        xi_sp: yaw * cos_r + g[col::SPIN_R],
    };
    let coef = |q: usize| {
        [
            c.f11 * g[q],
            c.f22 * g[q + 1],
            c.f23 * g[q + 2],
            c.f33 * g[q + 3],
        ]
    };
    let fl = loading(coef(col::CREEP_L), c.inv_mu_n, &wl, cfg);
    let fr = loading(coef(col::CREEP_R), c.inv_mu_n, &wr, cfg);
    let left = wheel_forces_with(
        fl.coefficients(),
        fl.inv_mu_n * cos_l,
        creep_l.xi_x,
        creep_l.xi_y,
        creep_l.xi_sp,
        cfg,
    );
    let right = wheel_forces_with(
        fr.coefficients(),
        fr.inv_mu_n * cos_r,
        creep_r.xi_x,
        creep_r.xi_y,
        creep_r.xi_sp,
        cfg,
    );
    // The wheel loads Q_i = P q_i (P without load transfer).
    let q_l = crate::choose!(R, sw.load_transfer, c.wheel_load * wl.q, c.wheel_load);
    let q_r = crate::choose!(R, sw.load_transfer, c.wheel_load * wr.q, c.wheel_load);
    // Per wheel, in the track frame: creep plus the normal force's lateral component.
    let y_l = left.fy * cos_l;
    let y_r = right.fy * cos_r;
    let y_l = crate::choose!(R, sw.gravity, y_l - q_l * tan_l, y_l);
    let y_r = crate::choose!(R, sw.gravity, y_r + q_r * tan_r, y_r);
    let fy = y_l + y_r;
    let mz = c.b * (right.fx - left.fx);
    let mz = crate::choose!(R, sw.spin_creep, mz + left.mz + right.mz, mz);
    // One expression with and without the load transfer (q_l = q_r = P without it), so
    // that the switch on at zero transfer rounds as the switch off
    // (`skipped_zero_terms_change_no_number`).
    let mz = crate::choose!(
        R,
        sw.gravity,
        mz + c.b * k.psi_r * (q_l * tan_l + q_r * tan_r),
        mz
    );
    let mz = crate::choose!(R, sw.gyro, mz - c.gyro_spin * (g[col::ROLL_Y] * k.vy_r), mz);
    let (torque_l, torque_r) = if cfg.has_spin() {
        (-(c.r0 * left.fx), -(c.r0 * right.fx))
    } else {
        (zero, zero)
    };
    WheelsetContact {
        fy,
        mz,
        torque_l,
        torque_r,
        left,
        right,
        y_l,
        y_r,
        creep_l,
        creep_r,
        load_l: wl.load,
        load_r: wr.load,
        pos_l: g[col::POS_L],
        pos_r: g[col::POS_R],
    }
}

/// Frictional power dissipated in one wheel's contact [W]: −V (Fx ξx + Fy ξy + Mz ξsp)
/// (the spin term only with spin creep: Mz = 0 without it).
#[inline(always)]
pub fn frictional_power<R: Real>(
    c: &ContactConsts<R>,
    f: &WheelForces<R>,
    cr: &WheelCreep<R>,
    cfg: &Config,
) -> R {
    let _scope = R::scope("contact::frictional_power");
    let w = f.fx * cr.xi_x + f.fy * cr.xi_y;
    let w = crate::choose!(R, cfg.switches::<R>().spin_creep, w + f.mz * cr.xi_sp, w);
    -(c.v * w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_law_is_continuous_and_limits_force() {
        let e = |u: f64| saturation(u) * u; // |F| / (mu N)
        assert!((saturation(0.0) - 1.0).abs() < 1e-15);
        assert!((e(3.0 - 1e-12) - 1.0).abs() < 1e-9);
        assert!((e(3.0) - 1.0).abs() < 1e-15);
        assert!((e(10.0) - 1.0).abs() < 1e-15);
        // monotone below the limit
        let mut last = 0.0;
        for i in 1..300 {
            let v = e(i as f64 * 0.01);
            assert!(v > last);
            last = v;
        }
    }

    #[test]
    fn cube_root_is_exact_to_rounding_over_the_loads() {
        let (mut worst, mut worst_low) = (0.0f64, 0.0f64);
        for i in 0..=1950 {
            let q = LOAD_FLOOR + i as f64 * 1e-3;
            let e = (cube_root(q) - q.cbrt()).abs() / q.cbrt();
            if q >= 0.3 {
                worst = worst.max(e);
            } else {
                worst_low = worst_low.max(e);
            }
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst relative error {worst:e}");
        assert!(
            worst_low < 1e-9,
            "worst relative error below 0.3: {worst_low:e}"
        );
        let z = cube_root(0.3f32);
        assert!((z - 0.3f32.cbrt()).abs() <= 2.0 * f32::EPSILON * z, "{z}");
    }

    #[test]
    fn flange_dead_band() {
        let mut c = consts();
        c.flange_k = 1e7;
        c.flange_delta = 0.009;
        assert_eq!(flange_force(&c, 0.005), 0.0);
        assert_eq!(flange_force(&c, -0.009), 0.0);
        assert!((flange_force(&c, 0.010) + 1e7 * 0.001).abs() < 1e-6);
        assert!((flange_force(&c, -0.011) - 1e7 * 0.002).abs() < 1e-6);
    }

    fn test_config() -> Config {
        use crate::physics::vehicle::{Terms, VehicleKind, WheelsetKind};
        Config {
            vehicle: VehicleKind::Wheelset,
            wheelset: WheelsetKind::Solid,
            saturated: false,
            flange: false,
            track: false,
            profiles: false,
            terms: Terms::ALL,
        }
    }

    pub(crate) fn consts() -> ContactConsts<f64> {
        ContactConsts {
            b: 0.75,
            r0: 0.45,
            lam_r0: 0.2 / 0.45,
            r0_v: 0.45 / 30.0,
            inv_v: 1.0 / 30.0,
            v: 30.0,
            f11: 1e7,
            f22: 9e6,
            f23: 1e3,
            f33: 10.0,
            eps_roll: 0.0,
            inv_mu_n: 1.0 / (0.4 * 5e4),
            k_grav_y: 0.0,
            k_grav_psi: 0.0,
            gyro: 0.0,
            flange_k: 0.0,
            flange_delta: 0.0,
            wheel_load: 2.5e4,
            roll_r0: 0.0,
            gyro_spin: 0.0,
            lt_v2: 0.0,
            lt_g: 0.0,
            table: Default::default(),
            tab_y0: -1.0,
            tab_inv_dy: 1.0,
            tab_last: 1.0,
        }
    }

    #[test]
    fn kinematic_restoring_yaw_moment() {
        // A wheelset displaced to the left (larger left radius) gets a clockwise
        // (negative) yaw moment from longitudinal creep: 2 f11 b λ y / r0.
        let c = consts();
        let k = WheelsetKinematics {
            y_r: 0.001,
            psi_r: 0.0,
            psi: 0.0,
            vy: 0.0,
            vy_r: 0.0,
            vpsi: 0.0,
            w_l: 0.0,
            w_r: 0.0,
            kappa: 0.0,
            cant: 0.0,
        };
        let r = wheelset_contact(&c, &k, &test_config());
        let expect = -2.0 * c.f11 * c.b * 0.2 * 0.001 / 0.45;
        assert!((r.mz - expect).abs() < 1e-9 * expect.abs());
        assert!(r.fy.abs() < 1e-12);
        // Power is dissipated, never generated.
        let p = frictional_power(&c, &r.left, &r.creep_l, &test_config());
        assert!(p > 0.0);
    }
}

crate::blend_fields!(WheelForces { fx, fy, mz });
crate::blend_fields!(WheelCreep { xi_x, xi_y, xi_sp });
crate::blend_fields!(Loading {
    f11,
    f22,
    f23,
    f33,
    inv_mu_n
});
crate::blend_fields!(WheelLoad {
    load,
    q,
    m2,
    qm,
    inv_q
});
crate::blend_fields!(WheelsetKinematics {
    y_r,
    psi_r,
    psi,
    vy,
    vy_r,
    vpsi,
    w_l,
    w_r,
    kappa,
    cant
});
