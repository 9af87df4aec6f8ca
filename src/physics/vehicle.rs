//! Vehicle configurations, the state layout, and the per-variant constants the
//! equations of motion read.
//!
//! Every variant's state lives in one fixed-size array of [`N_STATE`] entries (so the
//! GPU can keep states structure-of-arrays with one stride): seven per wheelset slot,
//! four per frame slot, four for the car body. Slots a configuration does not use stay
//! exactly zero. The constants are computed once per variant on the host in `f64` and
//! rounded to the working precision ([`Vehicle::from_params`]); no step recomputes them.

use super::clutch::ClutchConsts;
use super::contact::ContactConsts;
use super::contact_table::{self, TableRef};
use super::dynamics::StepConsts;
use super::hertz;
use super::real::Real;
use super::suspension::{Mount, Stage};
use super::track::{TrackConsts, GRAVITY};
use crate::params::{ParamError, Params, P, RAIL_PROFILES, WHEEL_PROFILES};

/// Most wheelsets in a vehicle.
pub const MAX_WS: usize = 4;
/// Most bogie frames in a vehicle.
pub const MAX_FR: usize = 2;
/// States per wheelset slot: y, ψ, ẏ, ψ̇, ω_L, ω_R, e.
pub const WS_STRIDE: usize = 7;
/// States per frame / car-body slot: y, ψ, ẏ, ψ̇.
pub const BODY_STRIDE: usize = 4;
/// Offset of the first frame slot.
pub const FR_BASE: usize = MAX_WS * WS_STRIDE;
/// Offset of the car-body slot.
pub const CB_BASE: usize = FR_BASE + MAX_FR * BODY_STRIDE;
/// Length of every state vector.
pub const N_STATE: usize = CB_BASE + BODY_STRIDE;

/// Offsets within a wheelset slot.
pub mod ws {
    /// Lateral displacement y [m].
    pub const Y: usize = 0;
    /// Yaw angle ψ [rad].
    pub const PSI: usize = 1;
    /// Lateral velocity [m/s].
    pub const VY: usize = 2;
    /// Yaw rate [rad/s].
    pub const VPSI: usize = 3;
    /// Left wheel spin perturbation [rad/s].
    pub const WL: usize = 4;
    /// Right wheel spin perturbation [rad/s].
    pub const WR: usize = 5;
    /// Clutch spring–damper deflection [rad].
    pub const E: usize = 6;
}

/// Vehicle configuration (`vehicle`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VehicleKind {
    /// One wheelset on primary springs to a frame fixed in the track.
    Wheelset,
    /// Two wheelsets and a bogie frame; the frame tied to the track-fixed body by the secondary suspension.
    Bogie,
    /// A bogie under half a car body (Cho & Kwak 2012).
    HalfCar,
    /// Two bogies under a car body.
    FullCar,
    /// Two wheelsets directly under a car body (seed 001).
    TwoAxle,
}

impl VehicleKind {
    /// Every configuration, in the order of the `vehicle` parameter's choices (and of
    /// [`Fixed`]'s `VEH` codes).
    pub const ALL: [VehicleKind; 5] = [
        VehicleKind::Wheelset,
        VehicleKind::Bogie,
        VehicleKind::HalfCar,
        VehicleKind::FullCar,
        VehicleKind::TwoAxle,
    ];
}

/// Wheelset kind (`wheelset.kind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum WheelsetKind {
    /// Both wheels on one axle.
    Solid,
    /// Independently rotating wheels.
    Irw,
    /// Two IRWs coupled by a limited-slip clutch.
    Dcw,
}

impl WheelsetKind {
    /// Every kind, in the order of the `wheelset.kind` parameter's choices (and of
    /// [`Fixed`]'s `WS` codes).
    pub const ALL: [WheelsetKind; 3] = [WheelsetKind::Solid, WheelsetKind::Irw, WheelsetKind::Dcw];
}

/// Where a lower body hangs from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parent {
    /// The track-fixed body.
    Ground,
    /// Bogie frame slot `j`.
    Frame(usize),
    /// The car body.
    Carbody,
}

/// The discrete, batch-uniform part of a variant: what equations exist.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Config {
    /// Vehicle configuration.
    pub vehicle: VehicleKind,
    /// Wheelset kind (all wheelsets of a vehicle are of one kind).
    pub wheelset: WheelsetKind,
    /// Saturated creep law.
    pub saturated: bool,
    /// Flange contact present.
    pub flange: bool,
    /// Track input present (a curve or an irregularity); without it every track term is
    /// zero and is not evaluated.
    pub track: bool,
    /// Contact geometry from wheel and rail profiles (`contact.geometry = profiles`,
    /// [`super::contact::profile_contact`]) instead of the cone.
    pub profiles: bool,
    /// Which optional terms have non-zero coefficients.
    pub terms: Terms,
}

/// The switches of a configuration as flags of a scalar type ([`Config::switches`]):
/// `bool`s for numbers and lanes; run-time conditions of the generated GPU kernel, which
/// serves every setting of them for one vehicle and wheelset kind.
#[derive(Clone, Copy, Debug)]
pub struct Switches<F> {
    /// Saturated creep law.
    pub saturated: F,
    /// Flange contact.
    pub flange: F,
    /// Track input.
    pub track: F,
    /// Gravitational stiffness.
    pub gravity: F,
    /// Spin creep.
    pub spin_creep: F,
    /// Roll-rate creepage.
    pub roll: F,
    /// Gyroscopic moment.
    pub gyro: F,
    /// Quasi-static wheel-load transfer in curves.
    pub load_transfer: F,
    /// Suspension damping.
    pub damping: F,
    /// Contact geometry from profiles.
    pub profiles: F,
    /// Forward speed decreasing within the run ([`Ramp`]).
    pub ramp: F,
    /// Active yaw control u = −K x ([`Vehicle::gain`]).
    pub control: F,
}

/// The names of the switches, in the order of their bits in the kernel's uniforms
/// (`engine::layout::Uniforms::switches`).
pub const SWITCHES: [&str; 12] = [
    "saturated",
    "flange",
    "track",
    "gravity",
    "spin_creep",
    "roll",
    "gyro",
    "damping",
    "profiles",
    "load_transfer",
    "ramp",
    "control",
];

/// Optional terms of the equations, each present only when its coefficient is non-zero
/// in the variant. A term that is absent is not evaluated, on every back end: skipping
/// `+ 0·x` is exact (up to the sign of a zero result), so this changes no number, only
/// the work per step (docs/performance.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Terms {
    /// Gravitational stiffness W λ / b and W λ b.
    pub gravity: bool,
    /// Spin creep: f23 or f33 non-zero.
    pub spin_creep: bool,
    /// Roll-rate lateral creepage r0 λ / b.
    pub roll: bool,
    /// Gyroscopic yaw moment.
    pub gyro: bool,
    /// Suspension damping: any of the primary or secondary c_y, c_x non-zero.
    pub damping: bool,
    /// Quasi-static wheel-load transfer: a curve and `vehicle.cg_height` > 0.
    pub load_transfer: bool,
    /// The speed falls within the run ([`Vehicle::ramp`], `critical_speed`'s ramp
    /// method): the speed-dependent constants are formed every step from the speed.
    pub ramp: bool,
    /// Active yaw control (`control.kind = lqr`): a yaw torque u = −K x on each
    /// wheelset against its parent ([`Vehicle::gain`], seed 001).
    pub control: bool,
}

impl Terms {
    /// Every optional term present (what a configuration with all coefficients set has),
    /// without the speed ramp (a way of running, not a term).
    pub const ALL: Terms = Terms {
        gravity: true,
        spin_creep: true,
        roll: true,
        gyro: true,
        damping: true,
        load_transfer: true,
        // The ramp is a way of running, not a term with a coefficient: off.
        ramp: false,
        // Control is a design choice whose gain comes from the linear model: off.
        control: false,
    };
}

impl Config {
    /// Number of wheelsets.
    pub fn n_ws(&self) -> usize {
        match self.vehicle {
            VehicleKind::Wheelset => 1,
            VehicleKind::FullCar => 4,
            _ => 2,
        }
    }
    /// Number of bogie frames.
    pub fn n_fr(&self) -> usize {
        match self.vehicle {
            VehicleKind::Wheelset | VehicleKind::TwoAxle => 0,
            VehicleKind::FullCar => 2,
            _ => 1,
        }
    }
    /// Whether a car body is modelled.
    pub fn has_carbody(&self) -> bool {
        matches!(
            self.vehicle,
            VehicleKind::HalfCar | VehicleKind::FullCar | VehicleKind::TwoAxle
        )
    }
    /// Parent of wheelset `i`.
    pub fn ws_parent(&self, i: usize) -> Parent {
        match self.vehicle {
            VehicleKind::Wheelset => Parent::Ground,
            VehicleKind::TwoAxle => Parent::Carbody,
            VehicleKind::FullCar => Parent::Frame(i / 2),
            _ => Parent::Frame(0),
        }
    }
    /// Parent of frame `j`.
    pub fn fr_parent(&self, _j: usize) -> Parent {
        match self.vehicle {
            VehicleKind::Bogie => Parent::Ground,
            _ => Parent::Carbody,
        }
    }
    /// The switches of this configuration as flags of `R` ([`Real::switch`]).
    #[inline(always)]
    pub fn switches<R: Real>(&self) -> Switches<R::Flag> {
        let t = &self.terms;
        Switches {
            saturated: R::switch(SWITCHES[0], self.saturated),
            flange: R::switch(SWITCHES[1], self.flange),
            track: R::switch(SWITCHES[2], self.track),
            gravity: R::switch(SWITCHES[3], t.gravity),
            spin_creep: R::switch(SWITCHES[4], t.spin_creep),
            roll: R::switch(SWITCHES[5], t.roll),
            gyro: R::switch(SWITCHES[6], t.gyro),
            damping: R::switch(SWITCHES[7], t.damping),
            profiles: R::switch(SWITCHES[8], self.profiles),
            load_transfer: R::switch(SWITCHES[9], t.load_transfer),
            ramp: R::switch(SWITCHES[10], t.ramp),
            control: R::switch(SWITCHES[11], t.control),
        }
    }

    /// The switches as bits, in the order of [`SWITCHES`].
    pub fn switch_bits(&self) -> u32 {
        let t = &self.terms;
        [
            self.saturated,
            self.flange,
            self.track,
            t.gravity,
            t.spin_creep,
            t.roll,
            t.gyro,
            t.damping,
            self.profiles,
            t.load_transfer,
            t.ramp,
            t.control,
        ]
        .iter()
        .enumerate()
        .fold(0, |bits, (i, &on)| bits | ((on as u32) << i))
    }

    /// Whether wheelsets carry wheel-spin states.
    pub fn has_spin(&self) -> bool {
        self.wheelset != WheelsetKind::Solid
    }
    /// Bit `n` set for every state slot `n` of the fixed layout this configuration
    /// integrates: y, ψ, ẏ, ψ̇ of each wheelset, its wheel spins unless solid, its clutch
    /// deflection if DCW, the frames' and the car body's four states. Every other slot
    /// stays exactly zero. (The GPU gets the same mask in its uniforms.)
    #[inline(always)]
    pub fn active_mask(&self) -> u64 {
        let mut per_ws: u64 = 0b1111;
        if self.has_spin() {
            per_ws |= 0b11_0000;
        }
        if self.wheelset == WheelsetKind::Dcw {
            per_ws |= 0b100_0000;
        }
        let mut m = 0;
        for i in 0..self.n_ws() {
            m |= per_ws << (i * WS_STRIDE);
        }
        m |= ((1u64 << (BODY_STRIDE * self.n_fr())) - 1) << FR_BASE;
        if self.has_carbody() {
            m |= 0b1111 << CB_BASE;
        }
        m
    }
    /// Whether state slot `n` is one this configuration integrates ([`Config::active_mask`];
    /// the same set as [`Config::active_states`] with the clutch deflections included).
    #[inline(always)]
    pub fn slot_active(&self, n: usize) -> bool {
        n < N_STATE && (self.active_mask() >> n) & 1 != 0
    }
    /// Indices into the state vector that this configuration uses, in layout order;
    /// `clutch_state` says whether DCW deflections are included.
    pub fn active_states(&self, clutch_state: bool) -> Vec<usize> {
        let mut out = Vec::new();
        for i in 0..self.n_ws() {
            let base = i * WS_STRIDE;
            out.extend([base + ws::Y, base + ws::PSI, base + ws::VY, base + ws::VPSI]);
            if self.has_spin() {
                out.extend([base + ws::WL, base + ws::WR]);
            }
            if self.wheelset == WheelsetKind::Dcw && clutch_state {
                out.push(base + ws::E);
            }
        }
        for j in 0..self.n_fr() {
            let base = FR_BASE + j * BODY_STRIDE;
            out.extend(base..base + BODY_STRIDE);
        }
        if self.has_carbody() {
            out.extend(CB_BASE..CB_BASE + BODY_STRIDE);
        }
        out
    }
    /// Name and unit of state `index`, e.g. `("ws1.y", "m")`.
    pub fn state_name(index: usize) -> (String, &'static str) {
        const WS_NAMES: [(&str, &str); WS_STRIDE] = [
            ("y", "m"),
            ("yaw", "rad"),
            ("vy", "m/s"),
            ("yaw_rate", "rad/s"),
            ("spin_l", "rad/s"),
            ("spin_r", "rad/s"),
            ("clutch_e", "rad"),
        ];
        const BODY_NAMES: [(&str, &str); BODY_STRIDE] = [
            ("y", "m"),
            ("yaw", "rad"),
            ("vy", "m/s"),
            ("yaw_rate", "rad/s"),
        ];
        if index < FR_BASE {
            let (n, u) = WS_NAMES[index % WS_STRIDE];
            (format!("ws{}.{n}", index / WS_STRIDE + 1), u)
        } else if index < CB_BASE {
            let (n, u) = BODY_NAMES[(index - FR_BASE) % BODY_STRIDE];
            (
                format!("frame{}.{n}", (index - FR_BASE) / BODY_STRIDE + 1),
                u,
            )
        } else {
            let (n, u) = BODY_NAMES[index - CB_BASE];
            (format!("carbody.{n}"), u)
        }
    }
}

/// Where the structure of the equations comes from when a step is compiled: a
/// [`Config`] read at run time, or [`Fixed`], whose vehicle configuration, wheelset
/// kind and track switch are compile-time constants (one instantiation of the step per
/// triple).
pub trait Shape: Copy {
    /// Whether the vehicle configuration and wheelset kind are compile-time constants.
    const FIXED: bool;
    /// The configuration.
    fn config(&self) -> Config;
}

impl Shape for Config {
    const FIXED: bool = false;
    #[inline(always)]
    fn config(&self) -> Config {
        *self
    }
}

/// A configuration whose vehicle (`VEH`, an index into [`VehicleKind::ALL`]),
/// wheelset kind (`WS`, into [`WheelsetKind::ALL`]) and track input (`TRACK`,
/// [`Config::track`]) are constants; the other switches come from the wrapped
/// run-time [`Config`], which must agree on the three.
///
/// Why the track switch too: it is tested in every body's terms of every stage (the
/// track point, the relative kinematics, the curve loads, the suspension's track
/// terms). As a run-time `bool` they cost the AVX2 lanes 1,792 instructions per lane
/// step on the bench workload (track off) and 0.82 s on a curving sweep; as a constant
/// 1,624 and 0.62 s, against 1,735 and 0.74 s before issue 8 (docs/performance.md).
/// It doubles the instantiations (30 per instruction set).
#[derive(Clone, Copy, Debug)]
pub struct Fixed<const VEH: u8, const WS: u8, const TRACK: bool>(pub Config);

impl<const VEH: u8, const WS: u8, const TRACK: bool> Shape for Fixed<VEH, WS, TRACK> {
    const FIXED: bool = true;
    #[inline(always)]
    fn config(&self) -> Config {
        Config {
            vehicle: VehicleKind::ALL[VEH as usize],
            wheelset: WheelsetKind::ALL[WS as usize],
            track: TRACK,
            ..self.0
        }
    }
}

/// Calls `f(n)` for every slot `n` that [`Config::slot_active`] accepts, in layout order
/// (written out slot by slot when `S` is [`Shape::FIXED`], see `unrolled!`).
#[inline(always)]
pub fn each_active_slot<S: Shape>(cfg: &Config, mut f: impl FnMut(usize)) {
    if S::FIXED {
        macro_rules! slots {
            ($($n:literal)*) => {
                $( if cfg.slot_active($n) { f($n) } )*
            };
        }
        slots!(0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39);
    } else {
        let mut m = cfg.active_mask();
        while m != 0 {
            f(m.trailing_zeros() as usize);
            m &= m - 1;
        }
    }
}

/// Mass and yaw inertia of one body, with reciprocals.
#[derive(Clone, Copy, Debug)]
pub struct Inertia<R> {
    /// Mass [kg].
    pub m: R,
    /// Yaw moment of inertia [kg·m²].
    pub i: R,
    /// 1/m [1/kg].
    pub inv_m: R,
    /// 1/I [1/(kg·m²)].
    pub inv_i: R,
}

/// A speed ramp (`critical_speed` with `method = "ramp"`, seed 002's ramp method):
/// the forward speed held at V0 = [`Vehicle::v`] for `hold` seconds, then falling at
/// `rate` down to `v_end`, where it stays:
///
/// V(t) = max(V0 − a·max(t − t_hold, 0), V_end).
///
/// With [`Terms::ramp`] the constants that depend on the speed (V, V², 1/V, r0/V, the
/// gyroscopic coefficients ∝ V and the load transfer ∝ V²) are formed every step from
/// the speed at the middle of the step ([`Vehicle::at_time`]), in the working
/// precision, on both back ends (the kernel is generated from that code). The nominal
/// wheel spin V(t)/r0 is imposed: the spin states stay perturbations about it (the
/// braking torque that decelerates the wheels is not part of the perturbation
/// equations). The distance run is not integrated, so a ramp runs on tangent track
/// only (no curve, no irregularity; the scenario refuses them).
#[derive(Clone, Copy, Debug)]
pub struct Ramp<R> {
    /// Deceleration a [m/s²]; 0 without a ramp.
    pub rate: R,
    /// Time at the starting speed before the speed falls, t_hold [s].
    pub hold: R,
    /// Lowest speed, where the ramp ends, V_end [m/s].
    pub v_end: R,
    /// Gyroscopic yaw coefficient per unit speed, I_wy (1/r0)(λ/b) [N·s²/rad]
    /// ([`ContactConsts::gyro`] / V).
    pub gyro_per_v: R,
    /// [`ContactConsts::gyro_spin`] / V [kg·m].
    pub gyro_spin_per_v: R,
    /// [`ContactConsts::lt_v2`] / V² [s²/m].
    pub lt_per_v2: R,
}

/// All per-variant constants of the equations of motion, in working precision.
#[derive(Clone, Copy, Debug)]
pub struct Vehicle<R: Real> {
    /// Structure of the equations.
    pub config: Config,
    /// Forward speed V [m/s].
    pub v: R,
    /// V² [m²/s²].
    pub v2: R,
    /// Standard gravity [m/s²].
    pub g: R,
    /// Contact constants (shared by all wheelsets).
    pub contact: ContactConsts<R>,
    /// Clutch constants (DCW).
    pub clutch: ClutchConsts<R>,
    /// Track geometry.
    pub track: TrackConsts<R>,
    /// Wheelset inertia.
    pub ws: Inertia<R>,
    /// 1 / wheel spin inertia [1/(kg·m²)].
    pub inv_i_wheel: R,
    /// Frame inertia.
    pub fr: Inertia<R>,
    /// Mass whose quasi-static curve load m (g φ − V² κ) acts on each frame [kg]: the
    /// frame's own, plus half the car body's on the `bogie` vehicle with
    /// `carbody.curve_load` (Cho & Kwak eq 15: (m_t + m_c/2)); on the other vehicles the
    /// body's share reaches the frames through the secondary.
    pub fr_load_m: R,
    /// Car-body inertia (halved for the half car).
    pub cb: Inertia<R>,
    /// Primary stage (per wheelset).
    pub primary: Stage<R>,
    /// Secondary stage (per frame).
    pub secondary: Stage<R>,
    /// Station of each wheelset slot relative to the vehicle centre [m].
    pub x_ws: [R; MAX_WS],
    /// Mount of each wheelset slot on its parent.
    pub mount_ws: [Mount<R>; MAX_WS],
    /// Station of each frame slot [m].
    pub x_fr: [R; MAX_FR],
    /// Mount of each frame slot on its parent.
    pub mount_fr: [Mount<R>; MAX_FR],
    /// Divergence bound on any wheelset's lateral displacement [m].
    pub max_lateral: R,
    /// 1 / P, P = W/2 the static wheel load [1/N].
    pub inv_wheel_load: R,
    /// RK4 step constants (`solver.time_step`).
    pub step: StepConsts<R>,
    /// The speed ramp (used only with [`Terms::ramp`]).
    pub ramp: Ramp<R>,
    /// Active yaw control gain K [N·m per state unit] (used only with
    /// [`Terms::control`]): the torque on wheelset i is u_i = −Σ_n K[i][n] x[n] over
    /// the state slots the configuration integrates (zero elsewhere), the LQR gain of
    /// the linear model at the variant's speed ([`crate::control::design`], seed 001).
    pub gain: [[R; N_STATE]; MAX_WS],
}

fn inv_or_zero(x: f64) -> f64 {
    if x != 0.0 {
        1.0 / x
    } else {
        0.0
    }
}

/// The configuration a parameter set describes.
pub fn config_of(p: &Params) -> Config {
    let vehicle = VehicleKind::ALL[p.choice(P::Vehicle)];
    let wheelset = WheelsetKind::ALL[p.choice(P::WheelsetKind)];
    let profiles = p.choice(P::ContactGeometry) == 1;
    // With profiles the contact angles, not λ, give the gravitational, roll and
    // gyroscopic terms; a conicity from the profiles is positive.
    let lam = if profiles || p.get(P::ConicityAmplitude) > 0.0 {
        1.0
    } else {
        p.get(P::Conicity)
    };
    let [_, _, f23, f33] = creep_coefficients(p);
    let damping = [P::PrimaryCy, P::PrimaryCx, P::SecondaryCy, P::SecondaryCx]
        .iter()
        .any(|&k| p.get(k) != 0.0);
    Config {
        vehicle,
        wheelset,
        saturated: p.choice(P::ContactModel) == 1,
        flange: p.flag(P::FlangeEnabled),
        track: p.get(P::TrackRadius) != 0.0 || p.get(P::IrregularityAmplitude) != 0.0,
        profiles,
        terms: Terms {
            gravity: p.flag(P::GravitationalStiffness) && lam != 0.0,
            spin_creep: f23 != 0.0 || f33 != 0.0,
            roll: p.flag(P::RollCreepage) && lam != 0.0,
            gyro: p.flag(P::Gyroscopic) && lam != 0.0 && p.get(P::WheelsetSpinInertia) != 0.0,
            damping,
            load_transfer: p.get(P::TrackRadius) != 0.0 && p.get(P::CgHeight) > 0.0,
            ramp: false,
            control: p.choice(P::ControlKind) == 1,
        },
    }
}

/// Creep coefficients (f11, f22, f23, f33) per wheel that a parameter set implies:
/// given directly, or from Hertz and Kalker when `creep.from_hertz` is set.
pub fn creep_coefficients(p: &Params) -> [f64; 4] {
    if p.flag(P::CreepFromHertz) {
        let c = hertz::kalker_coefficients(
            p.get(P::AxleLoad) / 2.0,
            p.get(P::WheelRadius),
            p.get(P::RailHeadRadius),
            p.get(P::YoungModulus),
        );
        [c.f11, c.f22, c.f23, c.f33]
    } else {
        [
            p.get(P::CreepLongitudinal),
            p.get(P::CreepLateral),
            p.get(P::CreepLateralSpin),
            p.get(P::CreepSpin),
        ]
    }
}

/// The conicity λ the cone model of `p` runs with: `wheel.conicity`, or with
/// `wheel.conicity_amplitude` A > 0 the equivalent conicity of the variant's profile
/// pair at A (EN 15302: the reference convention, vertical roll, over ±12 mm in 0.05 mm
/// steps; [`crate::geometry::conicity`]), computed once per geometry and amplitude.
pub fn conicity(p: &Params) -> Result<f64, ParamError> {
    use crate::geometry::conicity::{equivalent_conicity, DeltaR};
    use crate::geometry::search::Roll;
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    let amp = p.get(P::ConicityAmplitude);
    if amp <= 0.0 {
        return Ok(p.get(P::Conicity));
    }
    let (key, mut pair) = profile_pair(p);
    pair.layout.roll = Roll::Vertical;
    let key = format!("{key}, amplitude {amp:?} m");
    static CACHE: OnceLock<Mutex<HashMap<String, f64>>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    if let Some(&l) = cache.lock().unwrap().get(&key) {
        return Ok(l);
    }
    let geometry = |e: String| ParamError::Geometry(format!("wheel.conicity_amplitude: {e}"));
    let t = pair
        .table(contact_table::PROFILE_Y_MAX, 480)
        .map_err(|e| geometry(e.to_string()))?;
    let dr = DeltaR::new(t.y(), t.delta_r());
    let e = t.centre().half_contact_distance();
    let lam = equivalent_conicity(&dr, e, pair.layout.radius, amp)
        .map_err(|e| geometry(e.to_string()))?;
    cache.lock().unwrap().insert(key, lam);
    Ok(lam)
}

/// The conicity that characterises `p`'s kinematic oscillation (for time scales such
/// as the verdict's reference period): [`conicity`], or with `contact.geometry =
/// profiles` the pair's equivalent conicity at 3 mm (EN 15302's reference amplitude);
/// `wheel.conicity` where the profiles give none.
pub fn reference_conicity(p: &Params) -> f64 {
    let mut q = p.clone();
    if p.choice(P::ContactGeometry) == 1 && q.set(P::ConicityAmplitude, 0.003).is_err() {
        return p.get(P::Conicity);
    }
    conicity(&q).unwrap_or(p.get(P::Conicity))
}

/// The equivalent conicity of `p` (the `equivalent_conicity` result column): on the
/// cone the conicity it runs with ([`conicity`]: `wheel.conicity`, or the profiles'
/// at `wheel.conicity_amplitude`); with `contact.geometry = profiles` the pair's
/// EN 15302 equivalent conicity at `wheel.conicity_amplitude`, or at 3 mm (the
/// reference amplitude) when that is 0. `None` where the profiles give none (e.g. the
/// amplitude reaches the flange): never a substitute value.
pub fn equivalent_conicity(p: &Params) -> Option<f64> {
    if p.choice(P::ContactGeometry) == 1 && p.get(P::ConicityAmplitude) <= 0.0 {
        let mut q = p.clone();
        q.set(P::ConicityAmplitude, 0.003).ok()?;
        return conicity(&q).ok();
    }
    conicity(p).ok()
}

/// The profile pair of `p` and the text naming its geometry.
fn profile_pair(p: &Params) -> (String, crate::geometry::search::Pair) {
    use crate::geometry::profile::registered_file;
    use crate::geometry::profile::{RailProfile, WheelProfile};
    use crate::geometry::search::{Layout, Pair};
    // A built-in by name, or a profile file (by its path and the SHA-256 of its bytes,
    // so that an edited file makes a new table).
    let file = |i: usize, builtins: usize| {
        let f = registered_file(i - builtins)
            .expect("a choice past the built-ins is a registered file");
        (format!("{} (sha256 {})", f.path, &f.sha256[..16]), f)
    };
    let (wheel, wheel_profile) = match p.choice(P::WheelProfile) {
        i if i < WHEEL_PROFILES.len() => (WHEEL_PROFILES[i].to_string(), WheelProfile::S1002),
        i => {
            let (name, f) = file(i, WHEEL_PROFILES.len());
            let profile = WheelProfile::Points {
                source: f.path.clone(),
                spline: f.spline.clone(),
            };
            (name, profile)
        }
    };
    let (rail, rail_profile) = match p.choice(P::RailProfile) {
        i if i < RAIL_PROFILES.len() => (RAIL_PROFILES[i].to_string(), RailProfile::R60E1),
        i => {
            let (name, f) = file(i, RAIL_PROFILES.len());
            let profile = RailProfile::Points {
                source: f.path.clone(),
                spline: f.spline.clone(),
            };
            (name, profile)
        }
    };
    let layout = Layout {
        gauge: p.get(P::TrackGauge),
        inclination: p.get(P::RailInclination).atan(),
        flange_back: p.get(P::FlangeBack),
        radius: p.get(P::WheelRadius),
        ..Layout::default()
    };
    let key = format!(
        "{wheel} on {rail}, inclination {:?}, gauge {:?} m, flange back {:?} m, r0 {:?} m",
        p.get(P::RailInclination),
        layout.gauge,
        layout.flange_back,
        layout.radius
    );
    let pair = Pair {
        wheel: wheel_profile,
        rail: rail_profile,
        layout,
    };
    (key, pair)
}

/// The contact table of a variant with `contact.geometry = profiles`: its profiles,
/// rail inclination, gauge, flange-back distance and wheel radius, searched once per
/// process ([`contact_table::intern`]).
pub fn profile_table(p: &Params) -> Result<TableRef, ParamError> {
    let (key, pair) = profile_pair(p);
    contact_table::intern(key.clone(), || {
        contact_table::from_pair(
            key.clone(),
            &pair,
            contact_table::PROFILE_Y_MAX,
            contact_table::PROFILE_DY,
        )
    })
    .map_err(|e| ParamError::Geometry(e.to_string()))
}

impl<R: Real> Vehicle<R> {
    /// Builds the constants of one variant (validating the parameters first).
    pub fn from_params(p: &Params) -> Result<Self, ParamError> {
        p.validate()?;
        let config = config_of(p);
        let c = |x: f64| R::c(x);
        let v = p.get(P::Speed);
        let lam = conicity(p)?;
        let r0 = p.get(P::WheelRadius);
        let b = p.get(P::HalfGauge);
        let w = p.get(P::AxleLoad);
        let [f11, f22, f23, f33] = creep_coefficients(p);
        let gravity = p.flag(P::GravitationalStiffness);
        let on = |flag: bool, x: f64| if flag { x } else { 0.0 };
        let i_wheel = p.get(P::SpinInertia);
        // ΔQ/P per unit track-plane lateral acceleration (contact::load_ratios).
        let k_load = if config.terms.load_transfer {
            p.get(P::CgHeight) * (1.0 + p.get(P::RollFlexibility)) / (b * GRAVITY)
        } else {
            0.0
        };
        let contact = ContactConsts {
            b: c(b),
            r0: c(r0),
            lam_r0: c(lam / r0),
            r0_v: c(r0 / v),
            inv_v: c(1.0 / v),
            v: c(v),
            f11: c(f11),
            f22: c(f22),
            f23: c(f23),
            f33: c(f33),
            eps_roll: c(on(p.flag(P::RollCreepage), r0 * lam / b)),
            inv_mu_n: c(1.0 / (p.get(P::Friction) * w / 2.0)),
            k_grav_y: c(on(gravity, w * lam / b)),
            k_grav_psi: c(on(gravity, w * lam * b)),
            // I_wy (V/r0)(λ/b): the whole wheelset's spin inertia (Cho & Kwak eq 10),
            // not the IRW wheel's (`wheel.spin_inertia`, eqs 13-14).
            gyro: c(on(
                p.flag(P::Gyroscopic),
                p.get(P::WheelsetSpinInertia) * (v / r0) * (lam / b),
            )),
            flange_k: c(on(p.flag(P::FlangeEnabled), p.get(P::FlangeRailStiffness))),
            flange_delta: c(p.get(P::FlangeClearance)),
            wheel_load: c(on(gravity, w / 2.0)),
            roll_r0: c(on(p.flag(P::RollCreepage), r0)),
            gyro_spin: c(on(
                p.flag(P::Gyroscopic),
                p.get(P::WheelsetSpinInertia) * v / r0,
            )),
            lt_v2: c(k_load * v * v),
            lt_g: c(k_load * GRAVITY),
            table: R::table_of(TableRef::default()),
            tab_y0: c(-1.0),
            tab_inv_dy: c(1.0),
            tab_last: c(1.0),
        };
        let mut contact = contact;
        let mut max_lateral = p.get(P::MaxLateral);
        if config.profiles {
            let t = profile_table(p)?;
            let d = t.data();
            contact.table = R::table_of(t);
            contact.tab_y0 = c(d.y0);
            contact.tab_inv_dy = c(1.0 / d.dy);
            contact.tab_last = c((d.rows - 1) as f64);
            // Beyond the table the wheel climbs off the rail: that is divergence.
            max_lateral = max_lateral.min(d.y_max());
        }
        let (kc, d) = (p.get(P::ClutchStiffness), p.get(P::ClutchDamping));
        // series: d in the branch with the clutch; parallel: d across the element.
        let (dc, d_par) = if p.choice(P::ClutchTopology) == 1 {
            (0.0, d)
        } else {
            (d, 0.0)
        };
        let clutch = ClutchConsts {
            k: c(kc),
            d: c(dc),
            d_parallel: c(d_par),
            inv_d: c(inv_or_zero(dc)),
            inv_k: c(inv_or_zero(kc)),
            d_is_zero: c(if dc == 0.0 { 1.0 } else { 0.0 }),
            stick_torque: c(p.get(P::ClutchStickTorque)),
            slip_torque: c(p.get(P::ClutchSlipTorque)),
        };
        let radius = p.get(P::TrackRadius);
        let s_entry = p.get(P::TrackLeadIn);
        let (l1, lc, l2) = (
            p.get(P::TrackEntryTransition),
            p.get(P::TrackCurveLength),
            p.get(P::TrackExitTransition),
        );
        let (irr_a, irr_l) = (
            p.get(P::IrregularityAmplitude),
            p.get(P::IrregularityLength),
        );
        let track = TrackConsts {
            s_entry: c(s_entry),
            s_arc: c(s_entry + l1),
            s_exit: c(s_entry + l1 + lc),
            s_end: c(s_entry + l1 + lc + l2),
            kappa0: c(inv_or_zero(radius)),
            cant0: c(if radius != 0.0 {
                radius.signum() * p.get(P::TrackCant) / (2.0 * b)
            } else {
                0.0
            }),
            inv_l_entry: c(inv_or_zero(l1)),
            inv_l_exit: c(inv_or_zero(l2)),
            irr_start: c(p.get(P::IrregularityStart)),
            irr_inv_len: c(1.0 / irr_l),
            irr_amp16: c(16.0 * irr_a),
            irr_slope32: c(32.0 * irr_a / irr_l),
        };
        let inertia = |m: f64, i: f64| Inertia {
            m: c(m),
            i: c(i),
            inv_m: c(1.0 / m),
            inv_i: c(1.0 / i),
        };
        let half = if config.vehicle == VehicleKind::HalfCar {
            0.5
        } else {
            1.0
        };
        let stage = |ky: f64, cy: f64, kx: f64, cx: f64, d: f64| Stage {
            ky: c(2.0 * ky),
            cy: c(2.0 * cy),
            kpsi: c(2.0 * kx * d * d),
            cpsi: c(2.0 * cx * d * d),
        };
        let primary = stage(
            p.get(P::PrimaryKy),
            p.get(P::PrimaryCy),
            p.get(P::PrimaryKx),
            p.get(P::PrimaryCx),
            p.get(P::PrimaryHalfSpan),
        );
        // The bogie vehicle's secondary runs to the design track; `load_only` frees the
        // frame from it (no lateral or yaw centring), leaving only the body's load.
        let bogie = config.vehicle == VehicleKind::Bogie;
        let free = bogie && p.choice(P::BogieSecondaryGround) == 1;
        let sec = |k: P| if free { 0.0 } else { p.get(k) };
        let secondary = stage(
            sec(P::SecondaryKy),
            sec(P::SecondaryCy),
            sec(P::SecondaryKx),
            sec(P::SecondaryCx),
            p.get(P::SecondaryHalfSpan),
        );
        let fr_load_m = p.get(P::FrameMass)
            + if bogie && p.flag(P::CarbodyCurveLoad) {
                0.5 * p.get(P::CarbodyMass)
            } else {
                0.0
            };
        // Stations (relative to the vehicle centre) and offsets to the parent.
        let a = p.get(P::SemiWheelbase);
        let lcb = p.get(P::SemiBogieSpacing);
        let mut x_ws = [0.0; MAX_WS];
        let mut a_ws = [0.0; MAX_WS];
        let mut x_fr = [0.0; MAX_FR];
        let mut a_fr = [0.0; MAX_FR];
        match config.vehicle {
            VehicleKind::Wheelset => {}
            VehicleKind::Bogie | VehicleKind::HalfCar | VehicleKind::TwoAxle => {
                x_ws[..2].copy_from_slice(&[a, -a]);
                a_ws[..2].copy_from_slice(&[a, -a]);
            }
            VehicleKind::FullCar => {
                x_fr = [lcb, -lcb];
                a_fr = [lcb, -lcb];
                x_ws = [lcb + a, lcb - a, -lcb + a, -lcb - a];
                a_ws = [a, -a, a, -a];
            }
        }
        let mount = |a: f64| Mount {
            a: c(a),
            half_a2: c(0.5 * a * a),
        };
        Ok(Vehicle {
            config,
            v: c(v),
            v2: c(v * v),
            g: c(GRAVITY),
            contact,
            clutch,
            track,
            ws: inertia(p.get(P::WheelsetMass), p.get(P::WheelsetYawInertia)),
            inv_i_wheel: c(inv_or_zero(i_wheel)),
            fr: inertia(p.get(P::FrameMass), p.get(P::FrameYawInertia)),
            fr_load_m: c(fr_load_m),
            cb: inertia(
                half * p.get(P::CarbodyMass),
                half * p.get(P::CarbodyYawInertia),
            ),
            primary,
            secondary,
            x_ws: x_ws.map(c),
            mount_ws: a_ws.map(mount),
            x_fr: x_fr.map(c),
            mount_fr: a_fr.map(mount),
            max_lateral: c(max_lateral),
            inv_wheel_load: c(2.0 / w),
            step: StepConsts::new(p.get(P::TimeStep)),
            ramp: Ramp {
                rate: c(0.0),
                hold: c(0.0),
                v_end: c(v),
                gyro_per_v: c(on(
                    p.flag(P::Gyroscopic),
                    p.get(P::WheelsetSpinInertia) * (lam / b) / r0,
                )),
                gyro_spin_per_v: c(on(
                    p.flag(P::Gyroscopic),
                    p.get(P::WheelsetSpinInertia) / r0,
                )),
                lt_per_v2: c(k_load),
            },
            gain: if config.terms.control {
                crate::control::design(p)
                    .map_err(|e| ParamError::Inconsistent(e.fix_text()))?
                    .gain
                    .map(|row| row.map(c))
            } else {
                [[c(0.0); N_STATE]; MAX_WS]
            },
        })
    }

    /// These constants under a speed ramp from [`Vehicle::v`] ([`Ramp`]): deceleration
    /// `rate` [m/s²] after `hold` seconds, down to `v_end` [m/s]. Switches
    /// [`Terms::ramp`] on (a configuration of its own).
    pub fn with_ramp(mut self, rate: f64, hold: f64, v_end: f64) -> Self {
        self.config.terms.ramp = true;
        self.ramp.rate = R::c(rate);
        self.ramp.hold = R::c(hold);
        self.ramp.v_end = R::c(v_end);
        self
    }

    /// The ramp's speed at time `t` [m/s]: max(V0 − a·max(t − t_hold, 0), V_end).
    #[inline(always)]
    pub fn speed_at(&self, t: R) -> R {
        let r = &self.ramp;
        (self.v - r.rate * (t - r.hold).max(R::c(0.0))).max(r.v_end)
    }

    /// The constants of a step whose middle is at time `t` [s]: with the `ramp` switch
    /// on, every speed-dependent constant formed from the speed [`Vehicle::speed_at`]
    /// `t` (Cho & Kwak eqs 9-14: the creepages' 1/V and r0/V, the gyroscopic moment's
    /// I_wy V/r0; the curve terms' V and V²); otherwise these constants. The caller
    /// skips the call where the switch is known to be off.
    #[inline(always)]
    pub fn at_time(&self, ramp: R::Flag, t: R) -> Vehicle<R> {
        let _scope = R::scope("vehicle::at_time (speed ramp)");
        let v = self.speed_at(t);
        let inv_v = R::c(1.0) / v;
        let v2 = v * v;
        let r = &self.ramp;
        let mut out = *self;
        out.v = crate::choose!(R, ramp, v, self.v);
        out.v2 = crate::choose!(R, ramp, v2, self.v2);
        let (c, o) = (&self.contact, &mut out.contact);
        o.v = crate::choose!(R, ramp, v, c.v);
        o.inv_v = crate::choose!(R, ramp, inv_v, c.inv_v);
        o.r0_v = crate::choose!(R, ramp, c.r0 * inv_v, c.r0_v);
        o.gyro = crate::choose!(R, ramp, r.gyro_per_v * v, c.gyro);
        o.gyro_spin = crate::choose!(R, ramp, r.gyro_spin_per_v * v, c.gyro_spin);
        o.lt_v2 = crate::choose!(R, ramp, r.lt_per_v2 * v2, c.lt_v2);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Under a ramp, every speed-dependent constant at time t is the one of a fixed-speed
    /// variant at V(t) (f64, to 1e-12 relative), every other constant unchanged; before
    /// the hold ends the speed is V0, after the fall V_end; a curve with load transfer
    /// and the gyroscopic terms on, so that each formed constant is non-zero.
    #[test]
    fn ramp_constants_at_a_time_are_the_fixed_speed_constants_at_its_speed() {
        let mut p = crate::presets::params("cho-kwak-2012").unwrap();
        p.set_text("vehicle", "bogie").unwrap();
        p.set_text("track.radius", "400").unwrap();
        p.set_text("track.curve_length", "100").unwrap();
        p.set_text("vehicle.cg_height", "1.2").unwrap();
        p.set_text("wheelset.gyroscopic", "true").unwrap();
        p.set(P::Speed, 60.0).unwrap();
        let veh = Vehicle::<f64>::from_params(&p)
            .unwrap()
            .with_ramp(1.5, 2.0, 10.0);
        assert!(veh.config.terms.ramp && veh.config.terms.gyro && veh.config.terms.load_transfer);
        for (t, v) in [
            (0.0, 60.0),
            (1.9, 60.0),
            (2.0, 60.0),
            (12.0, 45.0),
            (30.0, 18.0),
            (40.0, 10.0),
            (99.0, 10.0),
        ] {
            let at = veh.at_time(true, t);
            let mut q = p.clone();
            q.set(P::Speed, v).unwrap();
            let want = Vehicle::<f64>::from_params(&q).unwrap();
            let close = |a: f64, b: f64, what: &str| {
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
                    "t = {t} s (V = {v} m/s): {what} = {a}, fixed-speed {b}"
                )
            };
            close(veh.speed_at(t), v, "V");
            close(at.v, want.v, "v");
            close(at.v2, want.v2, "v2");
            close(at.contact.v, want.contact.v, "contact.v");
            close(at.contact.inv_v, want.contact.inv_v, "inv_v");
            close(at.contact.r0_v, want.contact.r0_v, "r0_v");
            close(at.contact.gyro, want.contact.gyro, "gyro");
            close(at.contact.gyro_spin, want.contact.gyro_spin, "gyro_spin");
            close(at.contact.lt_v2, want.contact.lt_v2, "lt_v2");
            assert!(want.contact.gyro != 0.0 && want.contact.lt_v2 != 0.0);
            // Everything else as built (the Debug text of the rest equal).
            let strip = |mut x: Vehicle<f64>| {
                x.v = 0.0;
                x.v2 = 0.0;
                x.contact.v = 0.0;
                x.contact.inv_v = 0.0;
                x.contact.r0_v = 0.0;
                x.contact.gyro = 0.0;
                x.contact.gyro_spin = 0.0;
                x.contact.lt_v2 = 0.0;
                x.config.terms.ramp = false;
                x.ramp = veh.ramp;
                format!("{x:?}")
            };
            assert_eq!(strip(at), strip(want), "t = {t} s");
        }
        // The switch off: the constants as they are.
        let off = veh.at_time(false, 30.0);
        assert_eq!(format!("{off:?}"), format!("{veh:?}"));
    }

    /// The two spin inertias have one role each (issue 9): the whole wheelset's,
    /// `wheelset.spin_inertia`, in the gyroscopic coefficient I_wy (V/r0)(λ/b) of Cho &
    /// Kwak's eq 10; one IRW wheel's, `wheel.spin_inertia`, in the wheel-spin equations.
    #[test]
    fn each_spin_inertia_enters_its_own_term() {
        let mut p = crate::presets::params("cho-kwak-2012").unwrap();
        p.set_text("wheelset.kind", "irw").unwrap();
        let (v, lam, r0, b) = (
            p.get(P::Speed),
            p.get(P::Conicity),
            p.get(P::WheelRadius),
            p.get(P::HalfGauge),
        );
        let base = Vehicle::<f64>::from_params(&p).unwrap();
        let want = 42.0 * (v / r0) * (lam / b);
        assert!(
            (base.contact.gyro - want).abs() <= 1e-12 * want,
            "{}",
            base.contact.gyro
        );
        assert_eq!(base.inv_i_wheel, 1.0 / 100.0);
        p.set_text("wheel.spin_inertia", "50 kg*m^2").unwrap();
        let wheel = Vehicle::<f64>::from_params(&p).unwrap();
        assert_eq!(wheel.contact.gyro, base.contact.gyro);
        assert_eq!(wheel.inv_i_wheel, 1.0 / 50.0);
        p.set_text("wheelset.spin_inertia", "84 kg*m^2").unwrap();
        let ws = Vehicle::<f64>::from_params(&p).unwrap();
        assert!((ws.contact.gyro - 2.0 * want).abs() <= 1e-12 * want);
        assert_eq!(ws.inv_i_wheel, wheel.inv_i_wheel);
    }

    #[test]
    fn active_mask_is_the_active_states_with_clutch() {
        for vehicle in VehicleKind::ALL {
            for wheelset in WheelsetKind::ALL {
                let cfg = Config {
                    vehicle,
                    wheelset,
                    saturated: false,
                    flange: false,
                    track: false,
                    profiles: false,
                    terms: Terms::ALL,
                };
                let want = cfg
                    .active_states(true)
                    .iter()
                    .fold(0u64, |m, &n| m | 1 << n);
                assert_eq!(cfg.active_mask(), want, "{vehicle:?} {wheelset:?}");
                let mut seen = Vec::new();
                each_active_slot::<Config>(&cfg, |n| seen.push(n));
                assert_eq!(seen, cfg.active_states(true), "{vehicle:?} {wheelset:?}");
                assert!((0..N_STATE).all(|n| cfg.slot_active(n) == (want >> n & 1 == 1)));
            }
        }
    }
}
