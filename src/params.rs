//! The parameter registry: every model parameter's dotted key, SI unit, default,
//! physical range, meaning and source, in one table.
//!
//! The CLI (`--set`, `railsweep params`), presets, sweep files and the per-variant
//! buffer layout all read this table; nothing else defines a parameter. A parameter
//! set is a flat vector of `f64` indexed by [`P`]; booleans are stored as 0/1 and
//! categorical values as the index of the choice.

use crate::units;
use std::fmt;

/// What values a parameter takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A real number in SI units `unit` (as accepted by [`units::parse_value_as`]),
    /// within `[min, max]`, or `(min, max]` when `min_exclusive`.
    Real {
        /// SI unit of the stored value.
        unit: &'static str,
        /// Smallest physical value.
        min: f64,
        /// Largest physical value.
        max: f64,
        /// Whether `min` itself is excluded (strictly positive quantities).
        min_exclusive: bool,
    },
    /// `true` / `false` (also `on`/`off`, `yes`/`no`, `1`/`0`).
    Bool,
    /// One of a fixed list of names; stored as the index into the list.
    Choice(&'static [&'static str]),
}

/// One row of the registry.
#[derive(Clone, Copy, Debug)]
pub struct Spec {
    /// Dotted key, e.g. `wheel.conicity`.
    pub key: &'static str,
    /// The quantity as a figure names it (axis labels, panel titles, legends, a map's
    /// fixed values), without its unit: lower case, with the papers' symbol after it
    /// where they give one (`equivalent conicity λ`). A map put in a report unchanged
    /// names quantities, not railsweep's keys; the keys stay in its caption and text
    /// chunks (docs/maps.md).
    pub label: &'static str,
    /// Value kind, unit and range.
    pub kind: Kind,
    /// Default value (SI; bool 0/1; choice index).
    pub default: f64,
    /// One-line meaning.
    pub meaning: &'static str,
    /// Where the default comes from.
    pub source: &'static str,
}

const fn real(unit: &'static str, min: f64, max: f64) -> Kind {
    Kind::Real {
        unit,
        min,
        max,
        min_exclusive: false,
    }
}

const fn pos(unit: &'static str, max: f64) -> Kind {
    Kind::Real {
        unit,
        min: 0.0,
        max,
        min_exclusive: true,
    }
}

const BOOL: Kind = Kind::Bool;
const CK: &str = "Cho & Kwak 2012 (seeds/000) Table 1";

/// The most characters of a parameter's figure label ([`Spec::label`]): an axis
/// title, a panel title or a title's fixed value.
pub const MAX_LABEL: usize = 36;

/// Vehicle configurations (`vehicle`).
pub const VEHICLES: &[&str] = &["wheelset", "bogie", "half_car", "full_car", "two_axle"];
/// Wheelset kinds (`wheelset.kind`).
pub const WHEELSET_KINDS: &[&str] = &["solid", "irw", "dcw"];
/// What the bogie vehicle's secondary is tied to (`bogie.secondary_ground`).
pub const SECONDARY_GROUNDS: &[&str] = &["track_fixed", "load_only"];
/// Where the DCW's coupling damping acts (`clutch.topology`).
pub const CLUTCH_TOPOLOGIES: &[&str] = &["series", "parallel"];
/// Contact geometries (`contact.geometry`).
pub const CONTACT_GEOMETRIES: &[&str] = &["cone", "profiles"];
/// Built-in wheel profiles (`contact.wheel_profile`).
pub const WHEEL_PROFILES: &[&str] = &["S1002"];
/// Built-in rail profiles (`contact.rail_profile`).
pub const RAIL_PROFILES: &[&str] = &["60E1"];
/// Contact models (`contact.model`).
pub const CONTACT_MODELS: &[&str] = &["linear", "saturated"];
/// Active yaw control (`control.kind`).
pub const CONTROL_KINDS: &[&str] = &["none", "lqr"];

/// Choice names a figure writes otherwise (acronyms in capitals, words apart), as
/// (name, shown); every other name is shown as it is. [`parse_value`] reads the shown
/// name too, so that a name copied from a map is valid input.
const SHOWN_CHOICES: &[(&str, &str)] = &[
    ("irw", "IRW"),
    ("dcw", "DCW"),
    ("lqr", "LQR"),
    ("half_car", "half car"),
    ("full_car", "full car"),
    ("two_axle", "two-axle"),
    ("track_fixed", "track-fixed"),
    ("load_only", "load only"),
];

/// How a figure writes choice `name` (`irw`: `IRW`; [`SHOWN_CHOICES`]).
pub fn shown_choice(name: &str) -> &str {
    SHOWN_CHOICES
        .iter()
        .find(|(n, _)| *n == name)
        .map_or(name, |(_, s)| s)
}

macro_rules! registry {
    ($( $id:ident = $key:literal, $label:literal, $kind:expr, $default:expr, $meaning:literal, $source:expr; )*) => {
        /// Index of a parameter in the registry (and in every parameter vector).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(usize)]
        pub enum P {
            $( #[doc = concat!("`", $key, "`: ", $meaning)] $id, )*
        }
        /// The registry, in [`P`] order.
        pub const REGISTRY: &[Spec] = &[
            $( Spec { key: $key, label: $label, kind: $kind, default: $default, meaning: $meaning, source: $source }, )*
        ];
        /// All parameters in registry order.
        pub const ALL: &[P] = &[ $( P::$id, )* ];
    };
}

registry! {
    Vehicle = "vehicle", "vehicle configuration", Kind::Choice(VEHICLES), 1.0,
        "vehicle configuration: wheelset | bogie | half_car | full_car | two_axle", "issue 2";
    WheelsetKind = "wheelset.kind", "wheelset kind", Kind::Choice(WHEELSET_KINDS), 0.0,
        "wheelset kind: solid axle | independently rotating wheels | differential-coupled", "issue 2";
    Speed = "speed", "speed V", pos("m/s", 300.0), 30.0,
        "forward speed", "issue 3 bench workload (30 m/s)";
    Conicity = "wheel.conicity", "equivalent conicity λ", real("1", 0.0, 1.0), 0.05,
        "equivalent conicity lambda of the wheel tread", CK;
    ConicityAmplitude = "wheel.conicity_amplitude", "wheelset amplitude for EN 15302", real("m", 0.0, 0.006), 0.0,
        "when > 0: wheel.conicity is the equivalent conicity (EN 15302) of contact.wheel_profile on contact.rail_profile (track.gauge, wheelset.flange_back, track.rail_inclination, wheel.radius) at this amplitude; 0 = wheel.conicity as given", "EN 15302 Annex B; issue 9";
    WheelRadius = "wheel.radius", "rolling radius r₀", pos("m", 2.0), 0.33,
        "nominal rolling radius r0", CK;
    HalfGauge = "wheel.contact_half_gauge", "contact half-gauge b", pos("m", 1.5), 0.7175,
        "half the lateral distance b between the two contact points", CK;
    SpinInertia = "wheel.spin_inertia", "wheel spin inertia", real("kg*m^2", 0.0, 1.0e4), 100.0,
        "spin moment of inertia of one independently rotating wheel, in the wheel-spin equations of IRW and DCW wheelsets", "Cho & Kwak 2012 Table 1: Iw1 = 100 kg m^2";
    WheelsetSpinInertia = "wheelset.spin_inertia", "wheelset spin inertia", real("kg*m^2", 0.0, 1.0e4), 42.0,
        "spin (pitch) moment of inertia of the whole wheelset about its axle, in the gyroscopic yaw moment", "Cho & Kwak 2012 Table 1: Iwy = 42 kg m^2";
    WheelsetMass = "wheelset.mass", "wheelset mass", pos("kg", 1.0e5), 800.0,
        "wheelset mass", CK;
    WheelsetYawInertia = "wheelset.yaw_inertia", "wheelset yaw inertia", pos("kg*m^2", 1.0e5), 400.0,
        "wheelset yaw moment of inertia", CK;
    AxleLoad = "axle_load", "axle load W", pos("N", 1.0e7), 5.6e4,
        "vertical load W carried by one wheelset (both wheels)", CK;
    CgHeight = "vehicle.cg_height", "centre-of-gravity height h", real("m", 0.0, 5.0), 0.0,
        "height above the rails of the centre of gravity of what a wheelset carries (its axle load W), for the quasi-static wheel-load transfer in curves: outer minus inner wheel load 2 dQ = W h (1 + s) (V^2/R - g phi) / (g b); 0 = equal wheel loads W/2", "Cho & Kwak 2012: equal wheel loads (0); docs/model.md 13.6";
    RollFlexibility = "vehicle.roll_flexibility", "roll flexibility coefficient s", real("1", 0.0, 1.0), 0.0,
        "flexibility coefficient s of the body in roll (EN 15273-1: body roll / cant): the centre of gravity moves outward by s h a_q/g in curves, the load transfer grows by (1 + s)", "rigid (0); seed 002 Table 1 for its metro";
    CreepLongitudinal = "creep.longitudinal", "longitudinal creep coefficient", real("N", 0.0, 1.0e9), 2.536e6,
        "Kalker longitudinal creep coefficient f11 per wheel", "Cho & Kwak 2012 Table 1 (their f33)";
    CreepLateral = "creep.lateral", "lateral creep coefficient", real("N", 0.0, 1.0e9), 2.212e6,
        "Kalker lateral creep coefficient f22 per wheel", "Cho & Kwak 2012 Table 1 (their f11)";
    CreepLateralSpin = "creep.lateral_spin", "lateral/spin creep coefficient", real("N*m", 0.0, 1.0e8), 3120.0,
        "Kalker lateral/spin creep coefficient f23 per wheel", "Cho & Kwak 2012 Table 1 (their f12)";
    CreepSpin = "creep.spin", "spin creep coefficient", real("N*m^2", 0.0, 1.0e7), 16.0,
        "Kalker spin creep coefficient f33 per wheel", "Cho & Kwak 2012 Table 1 (their f22)";
    CreepFromHertz = "creep.from_hertz", "creep coefficients from Hertz", BOOL, 0.0,
        "compute the four creep coefficients from Hertz contact and Kalker's table instead", "Kalker 1967; docs/model.md";
    RailHeadRadius = "rail.head_radius", "rail head radius", pos("m", 10.0), 0.3,
        "transverse radius of the rail head (Hertz contact)", "UIC60 / 60E1 head radius 300 mm";
    YoungModulus = "material.young_modulus", "Young's modulus E", pos("Pa", 1.0e13), 2.1e11,
        "Young's modulus of wheel and rail steel (Poisson's ratio fixed at 0.25)", "steel";
    ContactGeometry = "contact.geometry", "contact geometry", Kind::Choice(CONTACT_GEOMETRIES), 0.0,
        "wheel-rail contact geometry: cone (conicity, knife-edge rails, dead-band flange spring) | profiles (wheel and rail profiles through the contact search, tables in the step)", "issue 9; docs/model.md 13.5";
    WheelProfile = "contact.wheel_profile", "wheel profile", Kind::Choice(WHEEL_PROFILES), 0.0,
        "wheel profile with contact.geometry = profiles: S1002, or a CSV file of points `lateral_mm, height_mm` (docs/model.md 13.1; relative to the sweep file's folder)", "EN 13715 S1002";
    RailProfile = "contact.rail_profile", "rail profile", Kind::Choice(RAIL_PROFILES), 0.0,
        "rail profile with contact.geometry = profiles: 60E1, or a CSV file of points `lateral_mm, height_mm` (docs/model.md 13.1; relative to the sweep file's folder)", "EN 13674-1 60E1 (UIC 60)";
    RailInclination = "track.rail_inclination", "rail inclination", real("1", 0.0, 0.1), 0.025,
        "rail inclination toward the track centre as a slope (1:40 = 0.025, 1:20 = 0.05), with contact.geometry = profiles", "1:40, European standard gauge";
    TrackGauge = "track.gauge", "track gauge", real("m", 0.5, 2.0), 1.435,
        "track gauge, 14 mm below the crowns, with contact.geometry = profiles", "standard gauge; EN 13848-1";
    FlangeBack = "wheelset.flange_back", "flange-back distance", real("m", 0.5, 2.0), 1.360,
        "flange-back (back-to-back) distance of the wheels, with contact.geometry = profiles", "EN 13260 nominal";
    ContactModel = "contact.model", "creep law", Kind::Choice(CONTACT_MODELS), 0.0,
        "creep law: linear Kalker | saturated (Shen-Hedrick-Elkins cubic)", "issue 2; Cho & Kwak eq 33";
    Friction = "contact.friction", "friction coefficient μ", pos("1", 2.0), 0.4,
        "wheel-rail friction coefficient mu (saturation limit mu * wheel load)", CK;
    GravitationalStiffness = "contact.gravitational_stiffness", "gravitational stiffness", BOOL, 1.0,
        "lateral (W lambda / b) and yaw (-W lambda b) gravitational stiffness", "Cho & Kwak 2012 eqs 9-12; Garg & Dukkipati 1984";
    RollCreepage = "contact.roll_creepage", "roll-rate creepage", BOOL, 1.0,
        "lateral creepage from the wheelset roll rate (1 + r0 lambda / b) ydot / V", "Cho & Kwak 2012 eq 11; Garg & Dukkipati 1984";
    Gyroscopic = "wheelset.gyroscopic", "gyroscopic yaw moment", BOOL, 1.0,
        "gyroscopic yaw moment -I_spin (V/r0)(lambda/b) ydot of the spinning wheels", "Cho & Kwak 2012 eq 10";
    FlangeEnabled = "flange.enabled", "flange contact", BOOL, 0.0,
        "flange contact as a dead-band lateral spring", "Cho & Kwak 2012 eq 34";
    FlangeClearance = "flange.clearance", "flange clearance δ", real("m", 0.0, 0.1), 0.009,
        "lateral flange clearance delta", CK;
    FlangeRailStiffness = "flange.rail_stiffness", "lateral rail stiffness", real("N/m", 0.0, 1.0e10), 1.617e7,
        "lateral rail stiffness K_r acting beyond the clearance", CK;
    FlangeAngle = "flange.angle", "flange angle β", real("rad", 0.2, 1.5), 1.221_730_476_396_030_7,
        "flange angle beta to the horizontal, for Nadal's limit and the flange-climb coefficient K_s (curving); write e.g. \"70 deg\"", "70 deg: EN 13715 S1002, EN 14363's Y/Q limit";
    FlangeHeight = "flange.height", "flange height", pos("m", 0.1), 0.028,
        "flange height h_f above the tape circle, for the flange-climb coefficient K_s (curving)", "28 mm: EN 13715 S1002 nominal";
    FlangeRotationRatio = "flange.rotation_ratio", "tread-to-flange speed ratio", real("1", 0.0, 10.0), 1.021,
        "K_w: angular speed of the tread over that of a separately rotating flange, for the rotating-flange (PWD) K_s column of curving", "Mikhailov et al. 2022 (seed 003) Fig. 2";
    RcfOnset = "wear.rcf_onset", "RCF onset Tγ", real("N", 0.0, 1.0e4), 15.0,
        "Tgamma below which the Whole Life Rail Model RCF damage is 0", "Burstow 2003 (RSSB WLRM); 20 N in some later work";
    RcfPeak = "wear.rcf_peak", "RCF peak Tγ", real("N", 0.0, 1.0e4), 65.0,
        "Tgamma at which the WLRM RCF damage peaks (1e-5 per N above the onset)", "Burstow 2003 (RSSB WLRM)";
    RcfWearOut = "wear.rcf_wear_out", "RCF wear-out Tγ", real("N", 0.0, 1.0e4), 175.0,
        "Tgamma above which wear removes cracks: the WLRM RCF damage falls linearly from the peak to 0 here", "Burstow 2003 (RSSB WLRM)";
    PrimaryKx = "primary.kx", "primary longitudinal stiffness", real("N/m", 0.0, 1.0e10), 1.2e7,
        "primary longitudinal stiffness per axle box (each side)", CK;
    PrimaryKy = "primary.ky", "primary lateral stiffness", real("N/m", 0.0, 1.0e10), 4.182e6,
        "primary lateral stiffness per axle box (each side)", CK;
    PrimaryCx = "primary.cx", "primary longitudinal damping", real("N*s/m", 0.0, 1.0e8), 2.77e4,
        "primary longitudinal damping per axle box (each side)", CK;
    PrimaryCy = "primary.cy", "primary lateral damping", real("N*s/m", 0.0, 1.0e8), 1.16e4,
        "primary lateral damping per axle box (each side)", CK;
    PrimaryHalfSpan = "primary.half_span", "primary spring half-span", pos("m", 2.0), 1.01,
        "lateral arm of the primary longitudinal springs (anti-yaw stiffness 2 kx d^2)", "Cho & Kwak 2012 Table 1 (b1)";
    SemiWheelbase = "bogie.semi_wheelbase", "semi-wheelbase", pos("m", 10.0), 1.155,
        "half the wheelbase of the axles under one frame (bogie, or car body of a two-axle vehicle)", "Cho & Kwak 2012 Table 1 (L1)";
    FrameMass = "frame.mass", "bogie frame mass", pos("kg", 1.0e5), 3575.0,
        "bogie frame mass", CK;
    FrameYawInertia = "frame.yaw_inertia", "bogie frame yaw inertia", pos("kg*m^2", 1.0e6), 3100.0,
        "bogie frame yaw moment of inertia", CK;
    SecondaryKx = "secondary.kx", "secondary longitudinal stiffness", real("N/m", 0.0, 1.0e10), 1.24e5,
        "secondary longitudinal stiffness per side", CK;
    SecondaryKy = "secondary.ky", "secondary lateral stiffness", real("N/m", 0.0, 1.0e10), 1.24e5,
        "secondary lateral stiffness per side", CK;
    SecondaryCx = "secondary.cx", "secondary longitudinal damping", real("N*s/m", 0.0, 1.0e8), 0.0,
        "secondary longitudinal damping per side", "not in Cho & Kwak Table 1: 0";
    SecondaryCy = "secondary.cy", "secondary lateral damping", real("N*s/m", 0.0, 1.0e8), 0.0,
        "secondary lateral damping per side", "not in Cho & Kwak Table 1: 0";
    SecondaryHalfSpan = "secondary.half_span", "secondary spring half-span", pos("m", 3.0), 1.11,
        "lateral arm of the secondary longitudinal springs", "Cho & Kwak 2012 Table 1 (b2)";
    CarbodyMass = "carbody.mass", "car body mass", pos("kg", 1.0e6), 11970.0,
        "car body mass (the half car carries half of it)", CK;
    CarbodyYawInertia = "carbody.yaw_inertia", "car body yaw inertia", pos("kg*m^2", 1.0e8), 1.64e5,
        "car body yaw moment of inertia (the half car carries half of it)", CK;
    SemiBogieSpacing = "carbody.semi_bogie_spacing", "semi-bogie spacing", pos("m", 30.0), 5.0,
        "half the distance between bogie centres (full car)", "not in Cho & Kwak Table 1 (LC missing): 5 m, a short tram car";
    CarbodyCurveLoad = "carbody.curve_load", "car body curve load on the frame", BOOL, 1.0,
        "bogie vehicle: the frame carries the car body's share m_c/2 of the quasi-static curve load, (m_f + m_c/2)(g phi - V^2 kappa)", "Cho & Kwak 2012 eq 15";
    BogieSecondaryGround = "bogie.secondary_ground", "secondary suspension ground", Kind::Choice(SECONDARY_GROUNDS), 0.0,
        "bogie vehicle: the secondary's upper end is fixed to the design track (centres the frame, Cho & Kwak's model) or carries only the body's curve load (load_only: no lateral or yaw centring)", "Cho & Kwak 2012 eq 15 (track_fixed); issue 9 (load_only)";
    ClutchStiffness = "clutch.stiffness", "coupling stiffness K", real("N*m/rad", 0.0, 1.0e12), 6.0e4,
        "DCW coupling spring stiffness K", "Wu et al. 2014 (seeds/004) Table 1";
    ClutchDamping = "clutch.damping", "coupling damping d", real("N*m*s/rad", 0.0, 1.0e12), 6.0e4,
        "DCW coupling damping d (where it acts: clutch.topology)", "Wu et al. 2014 Table 1";
    ClutchTopology = "clutch.topology", "coupling topology", Kind::Choice(CLUTCH_TOPOLOGIES), 1.0,
        "DCW element: series (K and d in parallel, both in series with the clutch) or parallel (K in series with the clutch, d across both, acting on the relative rotation in every mode)", "docs/model.md 4.2: parallel reproduces Wu et al. 2014 Figs 9 and 21";
    ClutchStickTorque = "clutch.stick_torque", "clutch stick torque", real("N*m", 0.0, 1.0e9), 500.0,
        "DCW largest torque the stuck clutch transmits, M_stick(max)", "Wu et al. 2014 Table 1";
    ClutchSlipTorque = "clutch.slip_torque", "clutch slip torque", real("N*m", 0.0, 1.0e9), 400.0,
        "DCW friction torque while the clutch slips, M_slip (<= stick torque)", "not in Wu et al. 2014: 0.8 x stick torque, a kinetic/static ratio typical of wet clutches";
    TrackRadius = "track.radius", "curve radius R", real("m", -1.0e7, 1.0e7), 0.0,
        "radius of the circular curve, positive turning left; 0 = tangent track", "issue 2";
    TrackCant = "track.cant", "cant", real("m", -0.4, 0.4), 0.0,
        "cant (superelevation of the outer rail) in the circular curve; angle = cant / (2 b) (standard-gauge lines allow about 0.18 m; up to 0.4 m for model studies such as seed 001's 14 deg)", "issue 2";
    TrackLeadIn = "track.lead_in", "lead-in length", real("m", 0.0, 1.0e6), 50.0,
        "tangent distance from the start to the entry transition", "issue 2";
    TrackEntryTransition = "track.entry_transition", "entry transition length", real("m", 0.0, 1.0e5), 0.0,
        "length of the entry transition (curvature and cant ramp linearly)", "issue 2";
    TrackCurveLength = "track.curve_length", "circular curve length", real("m", 0.0, 1.0e7), 0.0,
        "length of the circular curve", "issue 2";
    TrackExitTransition = "track.exit_transition", "exit transition length", real("m", 0.0, 1.0e5), 0.0,
        "length of the exit transition", "issue 2";
    IrregularityAmplitude = "irregularity.amplitude", "lateral bump amplitude", real("m", -0.1, 0.1), 0.0,
        "peak lateral alignment of a track-fixed bump 16 A u^2 (1-u)^2", "docs/model.md";
    IrregularityStart = "irregularity.start", "lateral bump position", real("m", 0.0, 1.0e7), 10.0,
        "track position where the lateral bump starts", "docs/model.md";
    IrregularityLength = "irregularity.length", "lateral bump length", pos("m", 1.0e4), 10.0,
        "length of the lateral bump", "docs/model.md";
    TimeStep = "solver.time_step", "time step", pos("s", 0.1), 5.0e-4,
        "fixed RK4 step", "issue 3 bench workload (0.5 ms)";
    MaxLateral = "solver.max_lateral", "divergence limit on |y|", pos("m", 10.0), 0.05,
        "a variant whose wheelset leaves the track centre by more than this is stopped and flagged diverged", "docs/model.md";
    ControlKind = "control.kind", "active yaw control", Kind::Choice(CONTROL_KINDS), 0.0,
        "active yaw control: none | lqr (a yaw torque on each wheelset against the body it hangs from, u = -K x with K the LQR gain of the linear model at the variant's speed: src/control.rs, docs/model.md 8)", "seed 001 section 3";
    ControlQLateral = "control.q_lateral", "LQR weight on y", real("1/m^2", 0.0, 1.0e12), 0.5,
        "LQR state weight on each wheelset's lateral displacement y (cost term q y^2)", "seed 001 Table 4, bogie vehicle (two-axle: 0.1; IRW: 100)";
    ControlQYaw = "control.q_yaw", "LQR weight on ψ", real("1", 0.0, 1.0e12), 0.01,
        "LQR state weight on each wheelset's yaw angle, per rad^2 (cost term q psi^2)", "seed 001 Table 4, bogie and two-axle vehicles (IRW: 10)";
    ControlR = "control.r", "LQR weight on the torque", pos("1", 1.0e6), 1.0e-12,
        "LQR input weight on each wheelset's yaw torque, per (N*m)^2 (cost term r u^2); smaller = stronger control", "seed 001 Table 4 (all vehicles)";
}

impl P {
    /// The registry row of this parameter.
    pub fn spec(self) -> &'static Spec {
        &REGISTRY[self as usize]
    }
    /// The dotted key.
    pub fn key(self) -> &'static str {
        self.spec().key
    }
    /// Looks a key up.
    pub fn from_key(key: &str) -> Option<P> {
        REGISTRY.iter().position(|s| s.key == key).map(|i| ALL[i])
    }
}

/// A bad parameter key or value. Displayed messages name the key and say how to fix it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// The key is not in the registry.
    #[error("unknown parameter key `{key}`{}; `railsweep params` lists every key", suggestion_text(.suggestion))]
    UnknownKey {
        /// The key as given.
        key: String,
        /// The closest registered key, if any is close.
        suggestion: Option<&'static str>,
    },
    /// The value could not be read.
    #[error("`{key}` = `{value}`: {reason}")]
    BadValue {
        /// Key.
        key: &'static str,
        /// Value as given.
        value: String,
        /// What is wrong and what to write instead.
        reason: String,
    },
    /// The value is outside the physical range.
    #[error("`{key}` = {value} {unit} is outside the physical range {range}")]
    OutOfRange {
        /// Key.
        key: &'static str,
        /// Value in SI.
        value: f64,
        /// SI unit.
        unit: &'static str,
        /// The range, as text.
        range: String,
    },
    /// Two or more parameters contradict each other.
    #[error("{0}")]
    Inconsistent(String),
    /// The wheel and rail profiles with the track and wheelset dimensions give no
    /// contact geometry (the contact search failed).
    #[error(
        "{0}; check track.gauge, wheelset.flange_back, track.rail_inclination and wheel.radius"
    )]
    Geometry(String),
    /// A `--set` argument without `=`.
    #[error("`{0}` is not KEY=VALUE (for example `wheel.conicity=0.2` or `speed=\"120 km/h\"`)")]
    NotAssignment(String),
}

fn suggestion_text(s: &Option<&'static str>) -> String {
    match s {
        Some(k) => format!(" (did you mean `{k}`?)"),
        None => String::new(),
    }
}

/// The registered key closest to `key`, if it is reasonably close.
pub fn closest_key(key: &str) -> Option<&'static str> {
    REGISTRY
        .iter()
        .map(|s| (strsim::jaro_winkler(key, s.key), s.key))
        .filter(|(score, _)| *score > 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, k)| k)
}

/// Whether choice parameter `p` also takes a profile file: its values past the
/// built-in names are the files this process has read
/// ([`crate::geometry::profile::register_file`]), in the order read.
pub fn takes_profile_file(p: P) -> bool {
    matches!(p, P::WheelProfile | P::RailProfile)
}

/// The number of values choice parameter `p` has now: its names, and for
/// [`takes_profile_file`] parameters the profile files read so far.
fn choice_count(p: P, names: &[&str]) -> usize {
    names.len()
        + if takes_profile_file(p) {
            crate::geometry::profile::registered_files()
        } else {
            0
        }
}

/// Parses a value for parameter `p` from text (units allowed for reals) and checks its range.
/// A profile file is looked up from the current folder ([`parse_value_in`]).
pub fn parse_value(p: P, text: &str) -> Result<f64, ParamError> {
    parse_value_in(p, text, None)
}

/// [`parse_value`], with a relative profile file path taken from folder `base` (a sweep
/// file's folder) when given.
pub fn parse_value_in(p: P, text: &str, base: Option<&std::path::Path>) -> Result<f64, ParamError> {
    let spec = p.spec();
    let t = text.trim();
    let bad = |reason: String| ParamError::BadValue {
        key: spec.key,
        value: text.to_string(),
        reason,
    };
    let v = match spec.kind {
        Kind::Bool => match t.to_ascii_lowercase().as_str() {
            "true" | "on" | "yes" | "1" => 1.0,
            "false" | "off" | "no" | "0" => 0.0,
            _ => return Err(bad("expected true or false".into())),
        },
        Kind::Choice(names) => match names.iter().position(|n| *n == t || shown_choice(n) == t) {
            Some(i) => i as f64,
            None if takes_profile_file(p) && !t.is_empty() => {
                let given = std::path::Path::new(t);
                let path = match base {
                    Some(dir) if given.is_relative() => dir.join(given),
                    _ => given.to_path_buf(),
                };
                if !path.is_file() {
                    return Err(bad(format!(
                        "expected {} or a profile file of points `lateral_mm, height_mm`; there is no file {}",
                        names.join(" | "),
                        path.display()
                    )));
                }
                let i = crate::geometry::profile::register_file(&path)
                    .map_err(|e| bad(e.to_string()))?;
                (names.len() + i) as f64
            }
            None => {
                let near = names
                    .iter()
                    .map(|n| (strsim::jaro_winkler(t, n), *n))
                    .max_by(|a, b| a.0.total_cmp(&b.0))
                    .filter(|(s, _)| *s > 0.7)
                    .map(|(_, n)| format!(" (did you mean `{n}`?)"))
                    .unwrap_or_default();
                return Err(bad(format!("expected one of {}{near}", names.join(" | "))));
            }
        },
        Kind::Real { unit, .. } => {
            units::parse_value_as(t, unit).map_err(|e| bad(format!("{e} (SI unit: {unit})")))?
        }
    };
    check_range(p, v)?;
    Ok(v)
}

/// Checks that an SI value is inside the parameter's physical range.
pub fn check_range(p: P, v: f64) -> Result<(), ParamError> {
    let spec = p.spec();
    match spec.kind {
        Kind::Real {
            unit,
            min,
            max,
            min_exclusive,
        } => {
            let below = if min_exclusive { v <= min } else { v < min };
            if !v.is_finite() || below || v > max {
                let open = if min_exclusive { "(" } else { "[" };
                return Err(ParamError::OutOfRange {
                    key: spec.key,
                    value: v,
                    unit,
                    range: format!("{open}{min}, {max}] {unit}"),
                });
            }
        }
        Kind::Bool => {
            if v != 0.0 && v != 1.0 {
                return Err(ParamError::BadValue {
                    key: spec.key,
                    value: v.to_string(),
                    reason: "expected true or false".into(),
                });
            }
        }
        Kind::Choice(names) => {
            if v.fract() != 0.0 || v < 0.0 || v as usize >= choice_count(p, names) {
                return Err(ParamError::BadValue {
                    key: spec.key,
                    value: v.to_string(),
                    reason: format!("expected one of {}", names.join(" | ")),
                });
            }
        }
    }
    Ok(())
}

/// Formats a stored value for display (choice names, booleans, SI numbers with unit).
pub fn format_value(p: P, v: f64) -> String {
    match p.spec().kind {
        Kind::Bool => (if v != 0.0 { "true" } else { "false" }).to_string(),
        Kind::Choice(names) => match names.get(v as usize) {
            Some(n) => n.to_string(),
            None => crate::geometry::profile::registered_file(v as usize - names.len())
                .map(|f| f.path.clone())
                .unwrap_or_else(|| format!("choice {v}")),
        },
        Kind::Real { unit, .. } => {
            if unit == "1" {
                format!("{v}")
            } else {
                format!("{v} {unit}")
            }
        }
    }
}

/// A complete parameter set: one value per registry row, in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    values: Vec<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            values: REGISTRY.iter().map(|s| s.default).collect(),
        }
    }
}

impl Params {
    /// Value of a real (or any) parameter in SI.
    pub fn get(&self, p: P) -> f64 {
        self.values[p as usize]
    }
    /// Value of a boolean parameter.
    pub fn flag(&self, p: P) -> bool {
        self.values[p as usize] != 0.0
    }
    /// Index of a choice parameter.
    pub fn choice(&self, p: P) -> usize {
        self.values[p as usize] as usize
    }
    /// Sets an SI value after checking its range.
    pub fn set(&mut self, p: P, v: f64) -> Result<(), ParamError> {
        check_range(p, v)?;
        self.values[p as usize] = v;
        Ok(())
    }
    /// Sets a value from text, e.g. `("speed", "120 km/h")`.
    pub fn set_text(&mut self, key: &str, text: &str) -> Result<(), ParamError> {
        let p = P::from_key(key).ok_or_else(|| ParamError::UnknownKey {
            key: key.to_string(),
            suggestion: closest_key(key),
        })?;
        let v = parse_value(p, text)?;
        self.values[p as usize] = v;
        Ok(())
    }
    /// Applies a `KEY=VALUE` assignment (the `--set` syntax).
    pub fn apply_assignment(&mut self, assignment: &str) -> Result<(), ParamError> {
        let (k, v) = assignment
            .split_once('=')
            .ok_or_else(|| ParamError::NotAssignment(assignment.to_string()))?;
        let v = v.trim().trim_matches('"');
        self.set_text(k.trim(), v)
    }
    /// The raw value vector (registry order).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Checks relations between parameters that a single range cannot express.
    pub fn validate(&self) -> Result<(), ParamError> {
        for &p in ALL {
            check_range(p, self.get(p))?;
        }
        if !(self.get(P::RcfOnset) < self.get(P::RcfPeak)
            && self.get(P::RcfPeak) < self.get(P::RcfWearOut))
        {
            return Err(ParamError::Inconsistent(format!(
                "the RCF thresholds must rise: `wear.rcf_onset` = {} N < `wear.rcf_peak` = {} N < `wear.rcf_wear_out` = {} N",
                self.get(P::RcfOnset),
                self.get(P::RcfPeak),
                self.get(P::RcfWearOut)
            )));
        }
        if self.get(P::ClutchSlipTorque) > self.get(P::ClutchStickTorque) {
            return Err(ParamError::Inconsistent(format!(
                "`clutch.slip_torque` = {} N*m exceeds `clutch.stick_torque` = {} N*m; a clutch slips at no more than the torque it holds when stuck: lower the slip torque or raise the stick torque",
                self.get(P::ClutchSlipTorque),
                self.get(P::ClutchStickTorque)
            )));
        }
        let kind = self.choice(P::WheelsetKind);
        if kind != 0 && self.get(P::SpinInertia) <= 0.0 {
            return Err(ParamError::Inconsistent(format!(
                "`wheelset.kind` = {} needs `wheel.spin_inertia` > 0 (each wheel spins on its own); set it, e.g. `wheel.spin_inertia=100`",
                WHEELSET_KINDS[kind]
            )));
        }
        let has_curve = self.get(P::TrackRadius) != 0.0;
        let curve_len = self.get(P::TrackEntryTransition)
            + self.get(P::TrackCurveLength)
            + self.get(P::TrackExitTransition);
        if has_curve && curve_len <= 0.0 {
            return Err(ParamError::Inconsistent(
                "`track.radius` is set but the curve has no length: set `track.curve_length` (and transitions)".into(),
            ));
        }
        if self.get(P::TrackRadius) != 0.0 && self.get(P::TrackRadius).abs() < 5.0 {
            return Err(ParamError::Inconsistent(format!(
                "`track.radius` = {} m is below 5 m; no railway curve is that tight",
                self.get(P::TrackRadius)
            )));
        }
        Ok(())
    }
}

impl fmt::Display for Params {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for &p in ALL {
            writeln!(f, "{} = {}", p.key(), format_value(p, self.get(p)))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every quantity has a label a figure can show: not a key, short enough for an
    /// axis or a panel title, distinct (two axes never read alike), drawn in the
    /// embedded font; and every shown choice name differs from the others of its list.
    #[test]
    fn every_parameter_has_a_distinct_figure_label() {
        let mut seen = std::collections::HashSet::new();
        for s in REGISTRY {
            let l = s.label;
            assert!(
                !l.is_empty() && l.chars().count() <= MAX_LABEL,
                "{}: `{l}`",
                s.key
            );
            assert!(
                !l.contains('.') && !l.contains('_'),
                "{}: `{l}` reads as a key",
                s.key
            );
            assert_eq!(l, l.trim(), "{}", s.key);
            assert!(seen.insert(l), "{}: `{l}` labels two parameters", s.key);
            assert!(
                crate::render::font::covers(l),
                "{}: `{l}` has a glyph the font lacks",
                s.key
            );
            if let Kind::Choice(names) = s.kind {
                let shown: std::collections::HashSet<_> =
                    names.iter().map(|n| shown_choice(n)).collect();
                assert_eq!(shown.len(), names.len(), "{}", s.key);
                assert!(shown.iter().all(|n| crate::render::font::covers(n)));
                // Input reads a shown name as its own choice only: never another's
                // name (the parser takes the first match).
                for (i, a) in names.iter().enumerate() {
                    for (j, b) in names.iter().enumerate() {
                        assert!(
                            i == j || shown_choice(a) != *b,
                            "{}: {a} is shown as {b}",
                            s.key
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn keys_are_unique_and_enum_matches_table() {
        for (i, p) in ALL.iter().enumerate() {
            assert_eq!(*p as usize, i);
            assert_eq!(P::from_key(p.key()), Some(*p));
        }
        let mut keys: Vec<_> = REGISTRY.iter().map(|s| s.key).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), REGISTRY.len());
    }

    #[test]
    fn defaults_are_in_range() {
        Params::default().validate().unwrap();
    }

    #[test]
    fn issue_keys_exist() {
        for k in [
            "vehicle",
            "wheelset.kind",
            "speed",
            "wheel.conicity",
            "wheel.radius",
            "wheel.contact_half_gauge",
            "wheel.spin_inertia",
            "wheelset.spin_inertia",
            "wheelset.mass",
            "wheelset.yaw_inertia",
            "axle_load",
            "creep.longitudinal",
            "creep.lateral",
            "creep.lateral_spin",
            "creep.spin",
            "contact.model",
            "contact.friction",
            "contact.gravitational_stiffness",
            "wheelset.gyroscopic",
            "flange.enabled",
            "flange.clearance",
            "flange.rail_stiffness",
            "primary.kx",
            "primary.ky",
            "primary.cx",
            "primary.cy",
            "primary.half_span",
            "bogie.semi_wheelbase",
            "frame.mass",
            "frame.yaw_inertia",
            "secondary.kx",
            "secondary.ky",
            "secondary.cx",
            "secondary.cy",
            "secondary.half_span",
            "carbody.mass",
            "carbody.yaw_inertia",
            "clutch.stiffness",
            "clutch.damping",
            "clutch.stick_torque",
            "clutch.slip_torque",
        ] {
            assert!(P::from_key(k).is_some(), "missing key {k}");
        }
    }

    #[test]
    fn unknown_key_suggests_close_match() {
        let mut p = Params::default();
        let e = p.set_text("wheel.conicty", "0.2").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("wheel.conicity"), "{msg}");
    }

    #[test]
    fn values_with_units_and_ranges() {
        let mut p = Params::default();
        p.apply_assignment("speed=120 km/h").unwrap();
        assert!((p.get(P::Speed) - 120.0 / 3.6).abs() < 1e-9);
        p.apply_assignment("flange.clearance=9mm").unwrap();
        assert!((p.get(P::FlangeClearance) - 0.009).abs() < 1e-12);
        let e = p.apply_assignment("wheel.conicity=-0.1").unwrap_err();
        assert!(e.to_string().contains("wheel.conicity"));
        let e = p.apply_assignment("wheel.radius=5 kN").unwrap_err();
        assert!(e.to_string().contains("wheel.radius"), "{e}");
        let e = p.apply_assignment("wheelset.kind=irv").unwrap_err();
        assert!(e.to_string().contains("irw"), "{e}");
        assert!(p.apply_assignment("conicity").is_err());
    }

    #[test]
    fn slip_above_stick_is_rejected() {
        let mut p = Params::default();
        p.set(P::ClutchSlipTorque, 900.0).unwrap();
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("clutch.slip_torque"), "{e}");
    }
}
