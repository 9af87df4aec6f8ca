//! Several variants at once: a lane type ([`LaneReal`]) implements the physics' scalar
//! trait lane by lane, so the very same equations run over structure-of-arrays lanes.
//! [`Lanes`] is the portable one (loops the compiler vectorises); the x86 vector types of
//! `engine::simd` (private to the crate) are used under AVX2 and AVX-512. Every lane
//! operation is the IEEE `f32` operation of the scalar path, so lane results are
//! bit-identical with [`super::integrate_variant`].

#[cfg(target_arch = "x86_64")]
use super::simd::{F32x16, F32x8};
use super::{initial_state, Run, Stepper, VariantResult};
use crate::engine::layout::{Flat, GpuVehicle, N_FLAT};
use crate::physics::accumulators::Accum;
use crate::physics::contact_table::TableRef;
use crate::physics::dynamics::State;
use crate::physics::real::Real;
use crate::physics::vehicle::{each_active_slot, ws, Config, Shape, N_STATE, WS_STRIDE};
use crate::physics::Vehicle;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A lane type: `N` variants' `f32` values, each operation the scalar `f32` operation
/// lane by lane.
pub trait LaneReal: Real {
    /// Lanes.
    const N: usize;
    /// Lane `l` is `f(l)`.
    fn from_fn(f: impl FnMut(usize) -> f32) -> Self;
    /// Lane `l`.
    fn lane(self, l: usize) -> f32;
    /// Bit `l` set where |x_l| ≤ bound_l (false for NaN).
    fn in_bounds_mask(x: Self, bound: Self) -> u32;
    /// Bit `l` set where x_l is finite.
    fn finite_mask(x: Self) -> u32;
    /// The tables of the lanes: lane `l` reads `f(l)`.
    fn tables(f: impl FnMut(usize) -> TableRef) -> Self::Table;
}

/// `N` `f32` lanes.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes<const N: usize>(pub [f32; N]);

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for Lanes<N> {
            type Output = Lanes<N>;
            #[inline(always)]
            fn $f(self, o: Lanes<N>) -> Lanes<N> {
                let mut r = [0.0f32; N];
                for i in 0..N {
                    r[i] = self.0[i] $op o.0[i];
                }
                Lanes(r)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const N: usize> Neg for Lanes<N> {
    type Output = Lanes<N>;
    #[inline(always)]
    fn neg(self) -> Lanes<N> {
        Lanes(self.0.map(|x| -x))
    }
}

impl<const N: usize> Real for Lanes<N> {
    #[inline(always)]
    fn c(x: f64) -> Self {
        Lanes([x as f32; N])
    }
    /// Lane 0 (for diagnostics only; the physics never branches on a lane value).
    fn to_f64(self) -> f64 {
        self.0[0] as f64
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes(self.0.map(f32::sqrt))
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        Lanes(std::array::from_fn(|i| {
            if a.0[i] < b.0[i] {
                x.0[i]
            } else {
                y.0[i]
            }
        }))
    }
    /// All lanes finite.
    fn is_finite(self) -> bool {
        self.0.iter().all(|x| x.is_finite())
    }
    #[inline(always)]
    fn floor(self) -> Self {
        Lanes(self.0.map(f32::floor))
    }
    type Table = LaneTables<N>;
    #[inline(always)]
    fn gather(t: LaneTables<N>, row: Self, col: usize) -> Self {
        Lanes(std::array::from_fn(|l| f32::gather(t.0[l], row.0[l], col)))
    }
    fn table_of(t: TableRef) -> LaneTables<N> {
        LaneTables([t; N])
    }
    crate::bool_flags!();
}

/// One table per lane (lanes of one configuration may differ in geometry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneTables<const N: usize>(pub [TableRef; N]);

impl<const N: usize> LaneTables<N> {
    /// Lane l's table is `f(l)`'s.
    pub fn from_fn(f: impl FnMut(usize) -> TableRef) -> Self {
        LaneTables(std::array::from_fn(f))
    }
}

impl<const N: usize> LaneReal for Lanes<N> {
    const N: usize = N;
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f32) -> Self {
        Lanes(std::array::from_fn(f))
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f32 {
        self.0[l]
    }
    #[inline(always)]
    fn in_bounds_mask(x: Self, bound: Self) -> u32 {
        let mut m = 0;
        for l in 0..N {
            m |= ((x.0[l].abs() <= bound.0[l]) as u32) << l;
        }
        m
    }
    #[inline(always)]
    fn finite_mask(x: Self) -> u32 {
        let mut m = 0;
        for l in 0..N {
            m |= (x.0[l].is_finite() as u32) << l;
        }
        m
    }
    fn tables(f: impl FnMut(usize) -> TableRef) -> LaneTables<N> {
        LaneTables::from_fn(f)
    }
}

/// The constants of up to `L::N` variants of one configuration, lane by lane; missing
/// lanes repeat the first variant.
#[inline(always)]
pub fn lane_vehicle<L: LaneReal>(vs: &[&Vehicle<f32>]) -> Vehicle<L> {
    assert!(!vs.is_empty() && vs.len() <= L::N);
    let flats: Vec<GpuVehicle> = vs.iter().map(|v| GpuVehicle::pack(v)).collect();
    let words: Vec<&[f32]> = flats
        .iter()
        .map(|f| bytemuck::cast_slice(std::slice::from_ref(f)))
        .collect();
    let lanes: Vec<L> = (0..N_FLAT)
        .map(|k| L::from_fn(|l| words[l.min(words.len() - 1)][k]))
        .collect();
    let flat = Flat::from_scalars(&lanes);
    let tables = L::tables(|l| vs[l.min(vs.len() - 1)].contact.table);
    flat.unpack(vs[0].config, tables)
}

fn lane<const M: usize, L: LaneReal>(a: &[L; M], l: usize) -> [f32; M] {
    a.map(|x| x.lane(l))
}

/// Lanes per group on this CPU: 16 under AVX-512 (one `zmm` register), else 8.
pub fn lane_width() -> usize {
    match lane_isa() {
        "avx512" => 16,
        _ => 8,
    }
}

/// Integrates up to [`lane_width`] variants of one configuration together (see
/// [`super::integrate_variant`], which this reproduces bit for bit per lane).
///
/// Chosen at run time by CPU feature: AVX-512 (`F32x16`), AVX2 (`F32x8`), or the
/// portable [`Lanes`] at the baseline. Wider vectors change how many lanes one
/// instruction processes, not the IEEE `f32` result of any lane (rustc never contracts
/// to FMA), so all give identical bits. Under AVX-512 and AVX2 the vehicle configuration,
/// wheelset kind and track switch are also compile-time constants
/// ([`Fixed`](crate::physics::vehicle::Fixed)): one
/// instantiation per triple, so that the compiler unrolls the loops over bodies and
/// state slots and keeps the states in use in registers (the other switches stay
/// run-time, uniform branches).
pub fn integrate_lanes(vs: &[&Vehicle<f32>], run: &Run) -> Vec<VariantResult> {
    integrate_lanes_with(lane_isa(), vs, run).expect("the detected ISA is available")
}

/// Which instruction set [`integrate_lanes`] uses on this CPU.
pub fn lane_isa() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            return "avx512";
        }
        if std::is_x86_feature_detected!("avx2") {
            return "avx2";
        }
    }
    "baseline"
}

/// Forces a specific code path (tests compare them): "avx512" (16 lanes), "avx2" (8),
/// or "baseline" (8, configuration read at run time); `None` when this CPU lacks it.
/// At most that path's lane count of variants.
pub fn integrate_lanes_with(
    isa: &str,
    vs: &[&Vehicle<f32>],
    run: &Run,
) -> Option<Vec<VariantResult>> {
    match isa {
        #[cfg(target_arch = "x86_64")]
        "avx512" if std::is_x86_feature_detected!("avx512f") => {
            // SAFETY: feature checked.
            Some(unsafe { integrate_lanes_avx512(vs, run) })
        }
        #[cfg(target_arch = "x86_64")]
        "avx2" if std::is_x86_feature_detected!("avx2") => {
            // SAFETY: feature checked.
            Some(unsafe { integrate_lanes_avx2(vs, run) })
        }
        "baseline" => Some(integrate_lanes_impl::<Lanes<8>, _>(vs, run, vs[0].config)),
        _ => None,
    }
}

// Build cost. Each `Fixed` instantiation below is one function of 30-170 kB of machine
// code (the whole RK4 step inlined, every loop over bodies and slots written out): 60 of
// them, LLVM's largest work in the crate. Two rules keep that affordable:
//
// * Each (vehicle, wheelset kind) pair's instantiations are defined in a module of
//   their own (`shape_modules!`). rustc places a generic function's instantiations in
//   the codegen unit of the module that defines it; with one module for all 60, one
//   codegen unit held 5 MB of code and LLVM compiled it on one thread for 15-20 minutes
//   while the other cores idled. Fifteen modules let it spread them over the cores.
// * The library's own unit-test build (`cfg(test)`) does not instantiate them: there
//   the AVX-512 and AVX2 lanes run the configuration as a run-time value (the path the
//   `baseline` lanes take), the same equations and the same bits (every lane path is
//   bit-identical with the scalar path). The library every other target links (the
//   binary, the integration tests, benches) has them, and the integration tests check
//   each of them against the scalar path on every configuration
//   (`conformance::every_lane_instruction_set_reproduces_the_scalar_path`). Without this
//   rule `cargo test` compiles the 60 functions twice.

/// One module per (vehicle, wheelset kind) pair holding its `Fixed` instantiations for
/// both instruction sets and both track switches; `shaped!` calls them.
#[cfg(all(target_arch = "x86_64", not(test)))]
macro_rules! shape_modules {
    ($($m:ident = ($veh:literal, $ws:literal);)*) => {$(
        mod $m {
            use super::*;
            use crate::physics::vehicle::Fixed;

            /// [`integrate_lanes_impl`] over `F32x16` with the pair and `TRACK` fixed.
            #[target_feature(enable = "avx512f")]
            pub(super) unsafe fn avx512<const TRACK: bool>(
                vs: &[&Vehicle<f32>],
                run: &Run,
            ) -> Vec<VariantResult> {
                integrate_lanes_impl::<F32x16, _>(vs, run, Fixed::<$veh, $ws, TRACK>(vs[0].config))
            }

            /// [`integrate_lanes_impl`] over `F32x8` with the pair and `TRACK` fixed.
            #[target_feature(enable = "avx2")]
            pub(super) unsafe fn avx2<const TRACK: bool>(
                vs: &[&Vehicle<f32>],
                run: &Run,
            ) -> Vec<VariantResult> {
                integrate_lanes_impl::<F32x8, _>(vs, run, Fixed::<$veh, $ws, TRACK>(vs[0].config))
            }
        }
    )*};
}

#[cfg(all(target_arch = "x86_64", not(test)))]
shape_modules! {
    wheelset_solid = (0, 0);
    wheelset_irw = (0, 1);
    wheelset_dcw = (0, 2);
    bogie_solid = (1, 0);
    bogie_irw = (1, 1);
    bogie_dcw = (1, 2);
    half_car_solid = (2, 0);
    half_car_irw = (2, 1);
    half_car_dcw = (2, 2);
    full_car_solid = (3, 0);
    full_car_irw = (3, 1);
    full_car_dcw = (3, 2);
    two_axle_solid = (4, 0);
    two_axle_irw = (4, 1);
    two_axle_dcw = (4, 2);
}

/// Calls `$m::$f::<TRACK>` of the shape module `$m` of the lane group's configuration.
#[cfg(all(target_arch = "x86_64", not(test)))]
macro_rules! shaped {
    ($vs:expr, $run:expr, $f:ident) => {{
        use crate::physics::vehicle::{VehicleKind as V, WheelsetKind as W};
        let c = $vs[0].config;
        macro_rules! by_track {
            ($m:ident) => {
                if c.track {
                    $m::$f::<true>($vs, $run)
                } else {
                    $m::$f::<false>($vs, $run)
                }
            };
        }
        match (c.vehicle, c.wheelset) {
            (V::Wheelset, W::Solid) => by_track!(wheelset_solid),
            (V::Wheelset, W::Irw) => by_track!(wheelset_irw),
            (V::Wheelset, W::Dcw) => by_track!(wheelset_dcw),
            (V::Bogie, W::Solid) => by_track!(bogie_solid),
            (V::Bogie, W::Irw) => by_track!(bogie_irw),
            (V::Bogie, W::Dcw) => by_track!(bogie_dcw),
            (V::HalfCar, W::Solid) => by_track!(half_car_solid),
            (V::HalfCar, W::Irw) => by_track!(half_car_irw),
            (V::HalfCar, W::Dcw) => by_track!(half_car_dcw),
            (V::FullCar, W::Solid) => by_track!(full_car_solid),
            (V::FullCar, W::Irw) => by_track!(full_car_irw),
            (V::FullCar, W::Dcw) => by_track!(full_car_dcw),
            (V::TwoAxle, W::Solid) => by_track!(two_axle_solid),
            (V::TwoAxle, W::Irw) => by_track!(two_axle_irw),
            (V::TwoAxle, W::Dcw) => by_track!(two_axle_dcw),
        }
    }};
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn integrate_lanes_avx512(vs: &[&Vehicle<f32>], run: &Run) -> Vec<VariantResult> {
    #[cfg(not(test))]
    return shaped!(vs, run, avx512);
    #[cfg(test)]
    return integrate_lanes_impl::<F32x16, _>(vs, run, vs[0].config);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn integrate_lanes_avx2(vs: &[&Vehicle<f32>], run: &Run) -> Vec<VariantResult> {
    #[cfg(not(test))]
    return shaped!(vs, run, avx2);
    #[cfg(test)]
    return integrate_lanes_impl::<F32x8, _>(vs, run, vs[0].config);
}

/// Bit `l` set where lane `l` is still within bounds: the test of
/// [`super::within_bounds`] (every state finite, every wheelset's |y| ≤
/// `solver.max_lateral`) over the slots `cfg` integrates (the others are exactly 0).
#[inline(always)]
fn lanes_within_bounds<L: LaneReal, S: Shape>(
    cfg: &Config,
    max_lateral: L,
    x: &[L; N_STATE],
) -> u32 {
    let mut ok = u32::MAX;
    each_active_slot::<S>(cfg, |n| ok &= L::finite_mask(x[n]));
    crate::physics::unrolled!(S, i in [0, 1, 2, 3] < cfg.n_ws() => {
        ok &= L::in_bounds_mask(x[i * WS_STRIDE + ws::Y], max_lateral);
    });
    ok
}

#[inline(always)]
fn integrate_lanes_impl<L: LaneReal, S: Shape>(
    vs: &[&Vehicle<f32>],
    run: &Run,
    shape: S,
) -> Vec<VariantResult> {
    let cfg = shape.config();
    debug_assert!(vs.iter().all(|v| v.config == cfg));
    let veh = lane_vehicle::<L>(vs);
    // Neither the state nor the stepper may be touched through a run-time index or
    // escape into a call that is not inlined, or the optimiser keeps them in memory
    // instead of registers.
    let mut s: State<L> = initial_state(shape, run);
    let mut st = Stepper::<L>::new();
    let threshold = L::c(run.threshold as f64);
    let mut out: Vec<Option<VariantResult>> = vec![None; vs.len()];
    // Lanes are read out by a run-time index only from copies (passed by value).
    let collect = |s: State<L>, acc: Accum<L>, l: usize, diverged_step: u32| VariantResult {
        state: lane(&s.x, l),
        modes: lane(&s.modes, l),
        accum: lane(&acc.to_flat(), l),
        diverged: diverged_step > 0,
        diverged_step,
    };
    let all = if L::N >= 32 {
        u32::MAX
    } else {
        (1u32 << L::N) - 1
    };
    let mut live = vs.len();
    for n in 0..run.steps {
        st.step(&veh, shape, &mut s, n, run, threshold);
        let ok = lanes_within_bounds::<L, S>(&cfg, veh.max_lateral, &s.x);
        if ok & all == all {
            continue;
        }
        for (l, slot) in out.iter_mut().enumerate() {
            if slot.is_none() && ok & (1 << l) == 0 {
                *slot = Some(collect(s, st.acc, l, n + 1));
                live -= 1;
            }
        }
        if live == 0 {
            break;
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(l, r)| r.unwrap_or_else(|| collect(s, st.acc, l, 0)))
        .collect()
}
