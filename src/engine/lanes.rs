//! Eight or sixteen variants at once: [`Lanes`] implements the physics' scalar trait lane by lane,
//! so the very same equations run over structure-of-arrays lanes that the compiler
//! vectorises. Every lane operation is the IEEE `f32` operation of the scalar path, so
//! lane results are bit-identical with [`super::integrate_variant`].

use super::{initial_state, within_bounds, Run, Stepper, VariantResult};
use crate::engine::layout::{Flat, GpuVehicle, N_FLAT};
use crate::physics::accumulators::Accum;
use crate::physics::dynamics::State;
use crate::physics::real::Real;
use crate::physics::Vehicle;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Most lanes per group a caller may ask for.
pub const LANES: usize = 16;

/// `N` `f32` lanes.
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes<const N: usize>(pub [f32; N]);
/// Eight lanes (one AVX2 register).
pub type F32x8 = Lanes<8>;
/// Sixteen lanes (one AVX-512 register).
pub type F32x16 = Lanes<16>;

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
}

/// The constants of up to `N` variants of one configuration, lane by lane; missing
/// lanes repeat the first variant.
#[inline(always)]
pub fn lane_vehicle<const N: usize>(vs: &[&Vehicle<f32>]) -> Vehicle<Lanes<N>> {
    assert!(!vs.is_empty() && vs.len() <= N);
    let flats: Vec<GpuVehicle> = vs.iter().map(|v| GpuVehicle::pack(v)).collect();
    let mut lanes = [Lanes([0.0; N]); N_FLAT];
    for l in 0..N {
        let f = &flats[l.min(flats.len() - 1)];
        let words: &[f32] = bytemuck::cast_slice(std::slice::from_ref(f));
        for (k, w) in words.iter().enumerate() {
            lanes[k].0[l] = *w;
        }
    }
    assert_eq!(
        std::mem::size_of::<Flat<Lanes<N>>>(),
        N_FLAT * std::mem::size_of::<Lanes<N>>()
    );
    // SAFETY: Flat<Lanes<N>> is repr(C) and made only of Lanes<N> fields and arrays of
    // them (repr(transparent) over [f32; N], alignment 4): its layout is N_FLAT
    // consecutive Lanes<N> in declaration order, exactly the vector's contents (size
    // asserted above).
    let flat: Flat<Lanes<N>> = unsafe { std::ptr::read(lanes.as_ptr() as *const Flat<Lanes<N>>) };
    flat.unpack(vs[0].config)
}

fn lane<const M: usize, const N: usize>(a: &[Lanes<N>; M], l: usize) -> [f32; M] {
    a.map(|x| x.0[l])
}

/// Lanes per group: 8. Sixteen lanes under AVX-512 measured slower (0.8–1.1e7 vs
/// 1.5–1.8e7 variant-steps/s on the bench workload, docs/performance.md).
pub fn lane_width() -> usize {
    8
}

/// Integrates up to [`lane_width`] variants of one configuration together (see
/// [`super::integrate_variant`], which this reproduces bit for bit per lane).
///
/// The same code is compiled three times and chosen at run time by CPU feature:
/// AVX-512, AVX2, or the baseline (SSE2). Wider vectors change how many lanes one
/// instruction processes, not the IEEE `f32` result of any lane (rustc never contracts
/// to FMA), so all three give identical bits.
pub fn integrate_lanes(vs: &[&Vehicle<f32>], run: &Run) -> Vec<VariantResult> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F (checked above).
            return unsafe { integrate_lanes_avx512(vs, run) };
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked above).
            return unsafe { integrate_lanes_avx2(vs, run) };
        }
    }
    integrate_lanes_impl::<8>(vs, run)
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

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn integrate_lanes_avx512(vs: &[&Vehicle<f32>], run: &Run) -> Vec<VariantResult> {
    integrate_lanes_impl::<8>(vs, run)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn integrate_lanes_avx2(vs: &[&Vehicle<f32>], run: &Run) -> Vec<VariantResult> {
    integrate_lanes_impl::<8>(vs, run)
}

/// Forces a specific code path (tests compare them): "avx512", "avx2" or "baseline".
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
        "baseline" => Some(integrate_lanes_impl::<8>(vs, run)),
        _ => None,
    }
}

#[inline(always)]
fn integrate_lanes_impl<const N: usize>(vs: &[&Vehicle<f32>], run: &Run) -> Vec<VariantResult> {
    let veh = lane_vehicle::<N>(vs);
    let s0 = initial_state(&vs[0].config, run.disturbance);
    let mut s = State::<Lanes<N>> {
        x: s0.x.map(|x| Lanes([x; N])),
        modes: s0.modes.map(|x| Lanes([x; N])),
    };
    let mut st = Stepper::<Lanes<N>>::new();
    let threshold = Lanes([run.threshold; N]);
    let mut out: Vec<Option<VariantResult>> = vec![None; vs.len()];
    let collect =
        |s: &State<Lanes<N>>, acc: &Accum<Lanes<N>>, l: usize, diverged_step: u32| VariantResult {
            state: lane(&s.x, l),
            modes: lane(&s.modes, l),
            accum: lane(&acc.to_flat(), l),
            diverged: diverged_step > 0,
            diverged_step,
        };
    let mut live = vs.len();
    for n in 0..run.steps {
        st.step(&veh, &mut s, n, run.window_start, threshold);
        for (l, slot) in out.iter_mut().enumerate() {
            if slot.is_none() && !within_bounds(vs[l], &lane(&s.x, l)) {
                *slot = Some(collect(&s, &st.acc, l, n + 1));
                live -= 1;
            }
        }
        if live == 0 {
            break;
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(l, r)| r.unwrap_or_else(|| collect(&s, &st.acc, l, 0)))
        .collect()
}
