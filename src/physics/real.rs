//! The scalar type the physics is written over.
//!
//! Every equation in [`crate::physics`] is generic over [`Real`], so the same source
//! runs in `f64` (the oracle), in `f32` (the arithmetic the GPU kernel repeats), and,
//! later, in lane types that hold several variants at once. The trait is deliberately
//! small: the four arithmetic operations, `sqrt`, and *selects* instead of branches,
//! because a branch on a value cannot be taken per lane and because the WGSL mirror
//! uses `select` with the same operands. No transcendental functions appear here: GPU
//! and CPU do not evaluate them identically (see `docs/consistency.md`).

use super::contact_table::{TableRef, STRIDE};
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

    /// Largest integer not above the value (exact; WGSL `floor`).
    fn floor(self) -> Self;
    /// The handle of a contact table this type reads
    /// ([`crate::physics::contact_table`]): the table of a variant for numbers, one per
    /// lane for lanes, the variant's table offset for the recording scalar.
    type Table: Copy + Debug + Send + Sync;
    /// Element `col` of row `row` of table `t`, `row` a whole number in
    /// `[0, rows − 1]` (the caller clamps; a row out of range panics on the CPU and
    /// reads within the buffer on the GPU). `f64` reads the table's `f64` numbers,
    /// every `f32` type its `f32` ones.
    fn gather(t: Self::Table, row: Self, col: usize) -> Self;
    /// The handle of table `t` for every variant this value holds.
    fn table_of(t: TableRef) -> Self::Table;

    /// A condition that is the same for every variant at a step (in the metrics window;
    /// the first or last sample of a verdict window), or for every variant of a vehicle
    /// shape (a switch of the configuration: a term present, saturated contact, …):
    /// a plain `bool` for numbers and lanes, a named run-time condition for the
    /// recording scalar of the kernel generator (`engine::trace`), which must record
    /// both outcomes.
    type Flag: Copy + Debug;
    /// The flag of a condition known here.
    fn flag(b: bool) -> Self::Flag;
    /// The flag's value if it is known here (always for `bool` flags).
    fn known(f: Self::Flag) -> Option<bool>;
    /// `if f { x } else { y }` for a flag that is not known here (never called for
    /// `bool` flags); a select, which does not round.
    fn select_flag(f: Self::Flag, x: Self, y: Self) -> Self;
    /// A switch of the configuration, `name` (e.g. `gravity`), that is `on` for this
    /// variant. Numbers and lanes take `on`; the recording scalar makes it a run-time
    /// condition, so that one generated kernel serves every setting of the switches.
    #[inline(always)]
    fn switch(name: &'static str, on: bool) -> Self::Flag {
        let _ = name;
        Self::flag(on)
    }

    /// What [`Real::scope`] returns: `()` for numbers and lanes (no drop glue in the
    /// hot loop, measured: a guard with a `Drop` impl cost the CPU lanes ~15 %), the
    /// recording scalar's guard that leaves the scope when dropped.
    type Scope;
    /// Marks the operations until the returned guard drops as coming from the Rust
    /// function `name` (e.g. `contact::creepages`): the generated WGSL says so in a
    /// comment.
    fn scope(name: &'static str) -> Self::Scope;
}

/// `if flag { then } else { otherwise }` for a value made of scalars ([`Blend`]),
/// written at the call site: `choose_with!(R, flag, then, otherwise)`. For a known flag
/// only the taken side is evaluated; for a run-time flag of the recording scalar both
/// are (the recording records both) and a select picks one (the same bits: a select
/// does not round). `then` is written once and evaluated only when the flag is not
/// known false; `otherwise` should be a variable or a constant.
///
/// A macro, not a function taking a closure for `then`: a closure that the optimiser
/// does not inline is compiled without the lanes' target features (AVX2, AVX-512), so
/// every SIMD intrinsic in it becomes a function call. The closure form in
/// `dynamics::rhs_probe`'s track point made the AVX2 lanes 10x slower with track input
/// (docs/performance.md).
#[macro_export]
macro_rules! choose_with {
    ($R:ty, $f:expr, $then:expr, $otherwise:expr $(,)?) => {{
        let f = $f;
        match <$R as $crate::physics::real::Real>::known(f) {
            Some(false) => $otherwise,
            known => {
                let taken = $then;
                match known {
                    Some(_) => taken,
                    None => $crate::physics::real::Blend::<$R>::blend(f, taken, $otherwise),
                }
            }
        }
    }};
}

/// [`choose_with!`] for one scalar: `if flag { then } else { otherwise }`.
#[macro_export]
macro_rules! choose {
    ($R:ty, $f:expr, $then:expr, $otherwise:expr $(,)?) => {{
        let chosen: $R = $crate::choose_with!($R, $f, $then, $otherwise);
        chosen
    }};
}

/// The `bool` flags of [`Real::Flag`] for a numeric type (in its `impl Real`).
#[macro_export]
macro_rules! bool_flags {
    () => {
        type Scope = ();
        #[inline(always)]
        fn scope(_name: &'static str) {}
        type Flag = bool;
        #[inline(always)]
        fn flag(b: bool) -> bool {
            b
        }
        #[inline(always)]
        fn known(f: bool) -> Option<bool> {
            Some(f)
        }
        #[inline(always)]
        fn select_flag(f: bool, x: Self, y: Self) -> Self {
            if f {
                x
            } else {
                y
            }
        }
    };
}

/// A value made of scalars that [`choose_with!`] can select field by field.
pub trait Blend<R: Real>: Copy {
    /// `if f { a } else { b }`, field by field ([`Real::select_flag`]).
    fn blend(f: R::Flag, a: Self, b: Self) -> Self;
}

impl<R: Real> Blend<R> for R {
    #[inline(always)]
    fn blend(f: R::Flag, a: R, b: R) -> R {
        R::select_flag(f, a, b)
    }
}

impl<R: Real, const N: usize> Blend<R> for [R; N] {
    #[inline(always)]
    fn blend(f: R::Flag, a: Self, b: Self) -> Self {
        std::array::from_fn(|i| R::select_flag(f, a[i], b[i]))
    }
}

impl<R: Real> Blend<R> for (R, R) {
    #[inline(always)]
    fn blend(f: R::Flag, a: Self, b: Self) -> Self {
        (R::select_flag(f, a.0, b.0), R::select_flag(f, a.1, b.1))
    }
}

/// Implements [`Blend`] for a struct of scalar fields: `blend_fields!(TrackPoint { kappa, cant })`.
#[macro_export]
macro_rules! blend_fields {
    ($ty:ident { $($field:ident),* $(,)? }) => {
        impl<R: $crate::physics::real::Real> $crate::physics::real::Blend<R> for $ty<R> {
            #[inline(always)]
            fn blend(f: R::Flag, a: Self, b: Self) -> Self {
                $ty { $( $field: R::select_flag(f, a.$field, b.$field), )* }
            }
        }
    };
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
    #[inline(always)]
    fn floor(self) -> Self {
        f64::floor(self)
    }
    type Table = TableRef;
    #[inline(always)]
    fn gather(t: TableRef, row: Self, col: usize) -> Self {
        t.0.f64s[row as usize * STRIDE + col]
    }
    #[inline(always)]
    fn table_of(t: TableRef) -> TableRef {
        t
    }
    crate::bool_flags!();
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
    #[inline(always)]
    fn floor(self) -> Self {
        f32::floor(self)
    }
    type Table = TableRef;
    #[inline(always)]
    fn gather(t: TableRef, row: Self, col: usize) -> Self {
        t.0.f32s[row as usize * STRIDE + col]
    }
    #[inline(always)]
    fn table_of(t: TableRef) -> TableRef {
        t
    }
    crate::bool_flags!();
}
