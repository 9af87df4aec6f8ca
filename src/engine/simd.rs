//! Explicit x86 vector lane types for the CPU back end: [`F32x8`] (one AVX `ymm`
//! register) and [`F32x16`] (one AVX-512 `zmm` register).
//!
//! They implement the physics' scalar trait with one vector instruction per operation,
//! each the IEEE `f32` operation of the scalar path lane by lane (`vaddps`, `vsubps`,
//! `vmulps`, `vdivps`, `vsqrtps` are correctly rounded; negation flips the sign bit as
//! Rust's `-x` does; selects compare with `<`, ordered and quiet, as Rust's `<`), so their
//! results are bit-identical with [`super::integrate_variant`]. Unlike
//! [`super::lanes::Lanes`], whose operations are loops the compiler must re-vectorise,
//! these are vector values from the start, so the optimiser keeps a whole lane group's
//! state in registers (docs/performance.md).
//!
//! Their operations call `core::arch` intrinsics and must only run inside functions
//! compiled with the matching target feature (`avx` for `F32x8`, `avx512f` for `F32x16`),
//! after checking the CPU has it: [`super::lanes`] does both. That is why the module is
//! private to the crate: its safe `Real` impls would be unsound in the hands of a caller
//! on a CPU without the feature.

#![cfg(target_arch = "x86_64")]

use super::lanes::{LaneReal, LaneTables};
use crate::physics::contact_table::TableRef;
use crate::physics::real::Real;
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Eight `f32` lanes in one AVX register.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct F32x8(pub __m256);

/// Sixteen `f32` lanes in one AVX-512 register.
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub struct F32x16(pub __m512);

// SAFETY (every `unsafe` block below): the intrinsics need `avx` (F32x8) or `avx512f`
// (F32x16). These types are only constructed and operated on inside functions compiled
// with that feature, entered only after run-time detection (lanes.rs); the operations
// are `#[inline(always)]` so they are compiled into those functions.

macro_rules! vec_op {
    ($t:ident, $tr:ident, $f:ident, $intr:ident) => {
        impl $tr for $t {
            type Output = $t;
            #[inline(always)]
            fn $f(self, o: $t) -> $t {
                // SAFETY: see above.
                $t(unsafe { $intr(self.0, o.0) })
            }
        }
    };
}
vec_op!(F32x8, Add, add, _mm256_add_ps);
vec_op!(F32x8, Sub, sub, _mm256_sub_ps);
vec_op!(F32x8, Mul, mul, _mm256_mul_ps);
vec_op!(F32x8, Div, div, _mm256_div_ps);
vec_op!(F32x16, Add, add, _mm512_add_ps);
vec_op!(F32x16, Sub, sub, _mm512_sub_ps);
vec_op!(F32x16, Mul, mul, _mm512_mul_ps);
vec_op!(F32x16, Div, div, _mm512_div_ps);

impl Neg for F32x8 {
    type Output = F32x8;
    #[inline(always)]
    fn neg(self) -> F32x8 {
        // SAFETY: see above. Flips the sign bit only, as f32 negation.
        F32x8(unsafe { _mm256_xor_ps(self.0, _mm256_set1_ps(-0.0)) })
    }
}

impl Neg for F32x16 {
    type Output = F32x16;
    #[inline(always)]
    fn neg(self) -> F32x16 {
        // SAFETY: see above. Flips the sign bit only (integer xor: avx512f has no
        // floating-point xor without avx512dq).
        F32x16(unsafe {
            _mm512_castsi512_ps(_mm512_xor_si512(
                _mm512_castps_si512(self.0),
                _mm512_set1_epi32(i32::MIN),
            ))
        })
    }
}

impl F32x8 {
    #[inline(always)]
    fn to_array(self) -> [f32; 8] {
        // SAFETY: __m256 and [f32; 8] have the same size and every bit pattern is valid.
        unsafe { std::mem::transmute::<__m256, [f32; 8]>(self.0) }
    }
}

impl F32x16 {
    #[inline(always)]
    fn to_array(self) -> [f32; 16] {
        // SAFETY: __m512 and [f32; 16] have the same size and every bit pattern is valid.
        unsafe { std::mem::transmute::<__m512, [f32; 16]>(self.0) }
    }
}

impl Real for F32x8 {
    #[inline(always)]
    fn c(x: f64) -> Self {
        // SAFETY: see above.
        F32x8(unsafe { _mm256_set1_ps(x as f32) })
    }
    /// Lane 0 (for diagnostics only; the physics never branches on a lane value).
    fn to_f64(self) -> f64 {
        self.to_array()[0] as f64
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: see above.
        F32x8(unsafe { _mm256_sqrt_ps(self.0) })
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        // SAFETY: see above. `<` ordered, quiet: false when either is NaN, as Rust's `<`.
        F32x8(unsafe { _mm256_blendv_ps(y.0, x.0, _mm256_cmp_ps::<_CMP_LT_OQ>(a.0, b.0)) })
    }
    /// All lanes finite.
    fn is_finite(self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
    #[inline(always)]
    fn floor(self) -> Self {
        // SAFETY: see above. Rounds toward −∞, exact, as f32::floor.
        F32x8(unsafe { _mm256_floor_ps(self.0) })
    }
    type Table = LaneTables<8>;
    #[inline(always)]
    fn gather(t: LaneTables<8>, row: Self, col: usize) -> Self {
        let r = row.to_array();
        Self::from_fn(|l| f32::gather(t.0[l], r[l], col))
    }
    fn table_of(t: TableRef) -> LaneTables<8> {
        LaneTables([t; 8])
    }
    crate::bool_flags!();
}

impl Real for F32x16 {
    #[inline(always)]
    fn c(x: f64) -> Self {
        // SAFETY: see above.
        F32x16(unsafe { _mm512_set1_ps(x as f32) })
    }
    /// Lane 0 (for diagnostics only).
    fn to_f64(self) -> f64 {
        self.to_array()[0] as f64
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: see above.
        F32x16(unsafe { _mm512_sqrt_ps(self.0) })
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        // SAFETY: see above. `<` ordered, quiet, as Rust's `<`.
        F32x16(unsafe {
            _mm512_mask_blend_ps(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(a.0, b.0), y.0, x.0)
        })
    }
    /// All lanes finite.
    fn is_finite(self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
    #[inline(always)]
    fn floor(self) -> Self {
        // SAFETY: see above. Rounds toward −∞, exact, as f32::floor.
        F32x16(unsafe {
            _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0)
        })
    }
    type Table = LaneTables<16>;
    #[inline(always)]
    fn gather(t: LaneTables<16>, row: Self, col: usize) -> Self {
        let r = row.to_array();
        Self::from_fn(|l| f32::gather(t.0[l], r[l], col))
    }
    fn table_of(t: TableRef) -> LaneTables<16> {
        LaneTables([t; 16])
    }
    crate::bool_flags!();
}

impl LaneReal for F32x8 {
    const N: usize = 8;
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f32) -> Self {
        let a: [f32; 8] = std::array::from_fn(&mut f);
        // SAFETY: same size, every bit pattern valid.
        F32x8(unsafe { std::mem::transmute::<[f32; 8], __m256>(a) })
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f32 {
        self.to_array()[l]
    }
    #[inline(always)]
    fn in_bounds_mask(x: Self, bound: Self) -> u32 {
        // SAFETY: see above. |x| (sign cleared, as f32::abs) ≤ bound, ordered: NaN fails.
        unsafe {
            let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), x.0);
            _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(abs, bound.0)) as u32
        }
    }
    #[inline(always)]
    fn finite_mask(x: Self) -> u32 {
        Self::in_bounds_mask(x, Self::c(f64::from(f32::MAX)))
    }
    fn tables(f: impl FnMut(usize) -> TableRef) -> LaneTables<8> {
        LaneTables::from_fn(f)
    }
}

impl LaneReal for F32x16 {
    const N: usize = 16;
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f32) -> Self {
        let a: [f32; 16] = std::array::from_fn(&mut f);
        // SAFETY: same size, every bit pattern valid.
        F32x16(unsafe { std::mem::transmute::<[f32; 16], __m512>(a) })
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f32 {
        self.to_array()[l]
    }
    #[inline(always)]
    fn in_bounds_mask(x: Self, bound: Self) -> u32 {
        // SAFETY: see above. |x| ≤ bound, ordered: NaN fails.
        unsafe {
            let abs = _mm512_castsi512_ps(_mm512_and_si512(
                _mm512_castps_si512(x.0),
                _mm512_set1_epi32(i32::MAX),
            ));
            _mm512_cmp_ps_mask::<_CMP_LE_OQ>(abs, bound.0) as u32
        }
    }
    #[inline(always)]
    fn finite_mask(x: Self) -> u32 {
        Self::in_bounds_mask(x, Self::c(f64::from(f32::MAX)))
    }
    fn tables(f: impl FnMut(usize) -> TableRef) -> LaneTables<16> {
        LaneTables::from_fn(f)
    }
}
