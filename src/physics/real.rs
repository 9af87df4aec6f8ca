//! The scalar type the physics is written over.
//!
//! Every equation in [`crate::physics`] is generic over [`Real`], so the same source
//! runs in `f64` (the oracle), in `f32` (the arithmetic the GPU shaders mirror), and,
//! later, in lane types that hold several variants at once. The trait is deliberately
//! small: the four arithmetic operations, `sqrt`, and *selects* instead of branches,
//! because a branch on a value cannot be taken per lane and because the WGSL mirror
//! uses `select` with the same operands. No transcendental functions appear here: GPU
//! and CPU do not evaluate them identically (see `docs/consistency.md`).

use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A floating-point scalar (or a lane of them) the equations of motion are written over.
pub trait Real:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Send
    + Sync
    + 'static
{
    /// Rounds an `f64` to this type (round-to-nearest, as `as f32` does).
    fn c(x: f64) -> Self;
    /// Widens to `f64` (exact for `f32` and `f64`).
    fn to_f64(self) -> f64;
    /// Correctly rounded square root.
    fn sqrt(self) -> Self;
    /// `if a < b { x } else { y }`, evaluated without a branch on lanes.
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self;
    /// `if a > b { a } else { b }` (NaN-propagation unspecified, as WGSL `max`).
    fn max(self, b: Self) -> Self {
        Self::select_lt(self, b, b, self)
    }
    /// `if a < b { a } else { b }`.
    fn min(self, b: Self) -> Self {
        Self::select_lt(self, b, self, b)
    }
    /// Absolute value.
    fn abs(self) -> Self {
        Self::select_lt(self, Self::c(0.0), -self, self)
    }
    /// Whether the value is finite (neither NaN nor infinite).
    fn is_finite(self) -> bool;
}

impl Real for f64 {
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        if a < b {
            x
        } else {
            y
        }
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

impl Real for f32 {
    #[inline(always)]
    fn c(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, x: Self, y: Self) -> Self {
        if a < b {
            x
        } else {
            y
        }
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}
