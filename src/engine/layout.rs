//! Buffer layouts shared with the generated WGSL, each described once: [`flat_layout`]
//! defines [`Flat`] (the per-variant constants, all `f32`, so no padding rules apply)
//! with its field list [`FLAT_FIELDS`], and [`uniforms_layout`] defines [`Uniforms`]
//! with [`UNIFORM_FIELDS`]; `engine::kernel` writes the WGSL structs from those lists,
//! and a test compares every member offset and the struct sizes with naga's layouter.
//!
//! Per-variant states, clutch modes and accumulators are structure-of-arrays `f32`
//! buffers, `buf[k * n + variant]`, so consecutive invocations read consecutive words.

use crate::physics::clutch::ClutchConsts;
use crate::physics::contact::ContactConsts;
use crate::physics::dynamics::StepConsts;
use crate::physics::real::Real;
use crate::physics::suspension::{Mount, Stage};
use crate::physics::track::TrackConsts;
use crate::physics::vehicle::{Config, Inertia, Ramp, Vehicle, MAX_WS, N_STATE};
use bytemuck::{Pod, Zeroable};

/// Defines [`Flat`] and [`FLAT_FIELDS`] from one list of (name: length) pairs: the
/// single description of the per-variant constants' layout that the Rust packing,
/// the lanes and the generated WGSL struct (`engine::kernel`) all follow.
macro_rules! flat_layout {
    ($( $name:ident : $ty:ty ),* $(,)?) => {
        /// Per-variant constants as the shader reads them (a flat copy of
        /// [`Vehicle<f32>`], every field `f32` or an array of them: no padding).
        #[repr(C)]
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[allow(missing_docs)] // each field is the same-named field of `Vehicle` / its parts
        pub struct Flat<T> {
            $( pub $name: $ty, )*
        }

        /// Every field of [`Flat`] in declaration order: (name, number of scalars,
        /// byte offset in `Flat<f32>`).
        pub const FLAT_FIELDS: &[(&str, usize, usize)] = &[
            $( (
                stringify!($name),
                {
                    // the field's type with T = f32 (type names are not hygienic)
                    #[allow(dead_code)]
                    type T = f32;
                    std::mem::size_of::<$ty>() / 4
                },
                std::mem::offset_of!(Flat<f32>, $name),
            ), )*
        ];
    };
}

flat_layout! {
    v: T,
    v2: T,
    g: T,
    b: T,
    r0: T,
    lam_r0: T,
    r0_v: T,
    inv_v: T,
    f11: T,
    f22: T,
    f23: T,
    f33: T,
    eps_roll: T,
    inv_mu_n: T,
    k_grav_y: T,
    k_grav_psi: T,
    gyro: T,
    flange_k: T,
    flange_delta: T,
    wheel_load: T,
    roll_r0: T,
    gyro_spin: T,
    lt_v2: T,
    lt_g: T,
    tab_base: T,
    tab_y0: T,
    tab_inv_dy: T,
    tab_last: T,
    c_k: T,
    c_d: T,
    c_d_par: T,
    c_inv_d: T,
    c_inv_k: T,
    c_d_is_zero: T,
    c_stick: T,
    c_slip: T,
    s_entry: T,
    s_arc: T,
    s_exit: T,
    s_end: T,
    kappa0: T,
    cant0: T,
    inv_l_entry: T,
    inv_l_exit: T,
    irr_start: T,
    irr_inv_len: T,
    irr_amp16: T,
    irr_slope32: T,
    ws_m: T,
    ws_i: T,
    ws_inv_m: T,
    ws_inv_i: T,
    inv_i_wheel: T,
    fr_m: T,
    fr_i: T,
    fr_inv_m: T,
    fr_inv_i: T,
    fr_load_m: T,
    cb_m: T,
    cb_i: T,
    cb_inv_m: T,
    cb_inv_i: T,
    p_ky: T,
    p_cy: T,
    p_kpsi: T,
    p_cpsi: T,
    s_ky: T,
    s_cy: T,
    s_kpsi: T,
    s_cpsi: T,
    x_ws: [T; 4],
    a_ws: [T; 4],
    ha2_ws: [T; 4],
    x_fr: [T; 2],
    a_fr: [T; 2],
    ha2_fr: [T; 2],
    max_lateral: T,
    inv_wheel_load: T,
    dt: T,
    half_dt: T,
    dt6: T,
    ramp_rate: T,
    ramp_hold: T,
    ramp_v_end: T,
    gyro_per_v: T,
    gyro_spin_per_v: T,
    lt_per_v2: T,
    gain: [T; GAIN_LEN],
}

/// Scalars of the control gain in [`Flat`]: [`Vehicle::gain`] row by row (wheelset
/// slot i, then state slot n).
pub const GAIN_LEN: usize = MAX_WS * N_STATE;

/// The shader's view: [`Flat`] over `f32`.
pub type GpuVehicle = Flat<f32>;

// SAFETY: `Flat<f32>` is `repr(C)` and consists only of `f32` and arrays of `f32`,
// so it has no padding and every bit pattern is valid.
unsafe impl Zeroable for Flat<f32> {}
unsafe impl Pod for Flat<f32> {}

/// Number of scalars in a [`Flat`].
pub const N_FLAT: usize = std::mem::size_of::<GpuVehicle>() / 4;

impl<T: Copy> Flat<T> {
    /// The flat constants from their [`N_FLAT`] scalars in declaration order (the
    /// order of [`FLAT_FIELDS`], arrays element by element).
    pub fn from_scalars(v: &[T]) -> Flat<T> {
        assert_eq!(v.len(), N_FLAT, "one scalar per flat field element");
        assert_eq!(
            std::mem::size_of::<Flat<T>>(),
            N_FLAT * std::mem::size_of::<T>()
        );
        assert_eq!(std::mem::align_of::<Flat<T>>(), std::mem::align_of::<T>());
        // SAFETY: Flat<T> is repr(C) and made only of T fields and arrays of them, all
        // of one size and alignment: its layout is N_FLAT consecutive T in declaration
        // order (size and alignment asserted above), exactly the slice's contents, and
        // T is Copy, so reading it duplicates nothing that owns resources.
        unsafe { std::ptr::read_unaligned(v.as_ptr() as *const Flat<T>) }
    }
}

impl<R: Real> Flat<R> {
    /// Copies the constants of one variant.
    pub fn pack(v: &Vehicle<R>) -> Self {
        let c = &v.contact;
        let k = &v.clutch;
        let t = &v.track;
        Flat {
            v: v.v,
            v2: v.v2,
            g: v.g,
            b: c.b,
            r0: c.r0,
            lam_r0: c.lam_r0,
            r0_v: c.r0_v,
            inv_v: c.inv_v,
            f11: c.f11,
            f22: c.f22,
            f23: c.f23,
            f33: c.f33,
            eps_roll: c.eps_roll,
            inv_mu_n: c.inv_mu_n,
            k_grav_y: c.k_grav_y,
            k_grav_psi: c.k_grav_psi,
            gyro: c.gyro,
            flange_k: c.flange_k,
            flange_delta: c.flange_delta,
            wheel_load: c.wheel_load,
            roll_r0: c.roll_r0,
            gyro_spin: c.gyro_spin,
            lt_v2: c.lt_v2,
            lt_g: c.lt_g,
            // The GPU back end sets the variant's offset in the job's table buffer; the
            // CPU reads the variant's table through `contact.table`.
            tab_base: R::c(0.0),
            tab_y0: c.tab_y0,
            tab_inv_dy: c.tab_inv_dy,
            tab_last: c.tab_last,
            c_k: k.k,
            c_d: k.d,
            c_d_par: k.d_parallel,
            c_inv_d: k.inv_d,
            c_inv_k: k.inv_k,
            c_d_is_zero: k.d_is_zero,
            c_stick: k.stick_torque,
            c_slip: k.slip_torque,
            s_entry: t.s_entry,
            s_arc: t.s_arc,
            s_exit: t.s_exit,
            s_end: t.s_end,
            kappa0: t.kappa0,
            cant0: t.cant0,
            inv_l_entry: t.inv_l_entry,
            inv_l_exit: t.inv_l_exit,
            irr_start: t.irr_start,
            irr_inv_len: t.irr_inv_len,
            irr_amp16: t.irr_amp16,
            irr_slope32: t.irr_slope32,
            ws_m: v.ws.m,
            ws_i: v.ws.i,
            ws_inv_m: v.ws.inv_m,
            ws_inv_i: v.ws.inv_i,
            inv_i_wheel: v.inv_i_wheel,
            fr_m: v.fr.m,
            fr_i: v.fr.i,
            fr_inv_m: v.fr.inv_m,
            fr_inv_i: v.fr.inv_i,
            fr_load_m: v.fr_load_m,
            cb_m: v.cb.m,
            cb_i: v.cb.i,
            cb_inv_m: v.cb.inv_m,
            cb_inv_i: v.cb.inv_i,
            p_ky: v.primary.ky,
            p_cy: v.primary.cy,
            p_kpsi: v.primary.kpsi,
            p_cpsi: v.primary.cpsi,
            s_ky: v.secondary.ky,
            s_cy: v.secondary.cy,
            s_kpsi: v.secondary.kpsi,
            s_cpsi: v.secondary.cpsi,
            x_ws: v.x_ws,
            a_ws: v.mount_ws.map(|m| m.a),
            ha2_ws: v.mount_ws.map(|m| m.half_a2),
            x_fr: v.x_fr,
            a_fr: v.mount_fr.map(|m| m.a),
            ha2_fr: v.mount_fr.map(|m| m.half_a2),
            max_lateral: v.max_lateral,
            inv_wheel_load: v.inv_wheel_load,
            dt: v.step.dt,
            half_dt: v.step.half_dt,
            dt6: v.step.dt6,
            ramp_rate: v.ramp.rate,
            ramp_hold: v.ramp.hold,
            ramp_v_end: v.ramp.v_end,
            gyro_per_v: v.ramp.gyro_per_v,
            gyro_spin_per_v: v.ramp.gyro_spin_per_v,
            lt_per_v2: v.ramp.lt_per_v2,
            gain: std::array::from_fn(|k| v.gain[k / N_STATE][k % N_STATE]),
        }
    }

    /// The inverse of [`Flat::pack`] (the configuration and the handle of the contact
    /// table are not part of the flat data).
    pub fn unpack(&self, config: Config, table: R::Table) -> Vehicle<R> {
        let f = self;
        let inertia = |m: R, i: R, inv_m: R, inv_i: R| Inertia { m, i, inv_m, inv_i };
        let stage = |ky: R, cy: R, kpsi: R, cpsi: R| Stage { ky, cy, kpsi, cpsi };
        let mounts4 = [0, 1, 2, 3].map(|k| Mount {
            a: f.a_ws[k],
            half_a2: f.ha2_ws[k],
        });
        let mounts2 = [0, 1].map(|k| Mount {
            a: f.a_fr[k],
            half_a2: f.ha2_fr[k],
        });
        Vehicle {
            config,
            v: f.v,
            v2: f.v2,
            g: f.g,
            contact: ContactConsts {
                b: f.b,
                r0: f.r0,
                lam_r0: f.lam_r0,
                r0_v: f.r0_v,
                inv_v: f.inv_v,
                v: f.v,
                f11: f.f11,
                f22: f.f22,
                f23: f.f23,
                f33: f.f33,
                eps_roll: f.eps_roll,
                inv_mu_n: f.inv_mu_n,
                k_grav_y: f.k_grav_y,
                k_grav_psi: f.k_grav_psi,
                gyro: f.gyro,
                flange_k: f.flange_k,
                flange_delta: f.flange_delta,
                wheel_load: f.wheel_load,
                roll_r0: f.roll_r0,
                gyro_spin: f.gyro_spin,
                lt_v2: f.lt_v2,
                lt_g: f.lt_g,
                table,
                tab_y0: f.tab_y0,
                tab_inv_dy: f.tab_inv_dy,
                tab_last: f.tab_last,
            },
            clutch: ClutchConsts {
                k: f.c_k,
                d: f.c_d,
                d_parallel: f.c_d_par,
                inv_d: f.c_inv_d,
                inv_k: f.c_inv_k,
                d_is_zero: f.c_d_is_zero,
                stick_torque: f.c_stick,
                slip_torque: f.c_slip,
            },
            track: TrackConsts {
                s_entry: f.s_entry,
                s_arc: f.s_arc,
                s_exit: f.s_exit,
                s_end: f.s_end,
                kappa0: f.kappa0,
                cant0: f.cant0,
                inv_l_entry: f.inv_l_entry,
                inv_l_exit: f.inv_l_exit,
                irr_start: f.irr_start,
                irr_inv_len: f.irr_inv_len,
                irr_amp16: f.irr_amp16,
                irr_slope32: f.irr_slope32,
            },
            ws: inertia(f.ws_m, f.ws_i, f.ws_inv_m, f.ws_inv_i),
            inv_i_wheel: f.inv_i_wheel,
            fr: inertia(f.fr_m, f.fr_i, f.fr_inv_m, f.fr_inv_i),
            fr_load_m: f.fr_load_m,
            cb: inertia(f.cb_m, f.cb_i, f.cb_inv_m, f.cb_inv_i),
            primary: stage(f.p_ky, f.p_cy, f.p_kpsi, f.p_cpsi),
            secondary: stage(f.s_ky, f.s_cy, f.s_kpsi, f.s_cpsi),
            x_ws: f.x_ws,
            mount_ws: mounts4,
            x_fr: f.x_fr,
            mount_fr: mounts2,
            max_lateral: f.max_lateral,
            inv_wheel_load: f.inv_wheel_load,
            step: StepConsts {
                dt: f.dt,
                half_dt: f.half_dt,
                dt6: f.dt6,
            },
            ramp: Ramp {
                rate: f.ramp_rate,
                hold: f.ramp_hold,
                v_end: f.ramp_v_end,
                gyro_per_v: f.gyro_per_v,
                gyro_spin_per_v: f.gyro_spin_per_v,
                lt_per_v2: f.lt_per_v2,
            },
            gain: std::array::from_fn(|i| std::array::from_fn(|n| f.gain[i * N_STATE + n])),
        }
    }
}

/// Defines [`Uniforms`] and [`UNIFORM_FIELDS`] from one list (as [`flat_layout`]).
macro_rules! uniforms_layout {
    ($( $( #[doc = $doc:literal] )* $name:ident : $ty:ident ),* $(,)?) => {
        /// Per-dispatch uniforms of the kernel (its WGSL `struct Uniforms` is generated
        /// from [`UNIFORM_FIELDS`]). Everything that defines a vehicle shape is baked
        /// into that shape's generated kernel; the run, the dispatch and the
        /// configuration's switches remain.
        #[repr(C)]
        #[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
        pub struct Uniforms {
            $( $( #[doc = $doc] )* pub $name: $ty, )*
        }

        /// Every field of [`Uniforms`]: (name, WGSL type, byte offset).
        pub const UNIFORM_FIELDS: &[(&str, &str, usize)] = &[
            $( (stringify!($name), stringify!($ty), std::mem::offset_of!(Uniforms, $name)), )*
        ];
    };
}

uniforms_layout! {
    /// Variants in this chunk.
    n: u32,
    /// First step of this dispatch.
    step0: u32,
    /// Steps in this dispatch.
    nsteps: u32,
    /// First step of the metrics window.
    window_start: u32,
    /// Threshold for the crossing time [m].
    threshold: f32,
    /// Always 0: the rounding fence XORs results with it (docs/consistency.md).
    zero: u32,
    /// [`crate::engine::Run::verdict_start`].
    verdict_start: u32,
    /// [`crate::engine::Run::verdict_len`].
    verdict_len: u32,
    /// The configuration's switches, a bit each in the order of
    /// [`crate::physics::vehicle::SWITCHES`] ([`Config::switch_bits`]).
    switches: u32,
    /// The first variant of this dispatch's group in the job's buffers: the groups of a
    /// job lie one after another, `vehicles[base ..]`, `status[2 base ..]`, and each
    /// group's states, modes and accumulators are a structure of arrays of its own
    /// (`state[base·N_STATE + k·n + i]`, likewise with `MAX_WS` and `N_ACCUM`).
    base: u32,
    /// Padding to a multiple of 16 bytes.
    /// Padding.
    pad1: u32,
    /// Padding.
    pad2: u32,
}

const _: () = assert!(std::mem::size_of::<Uniforms>().is_multiple_of(16));

impl Uniforms {
    /// Uniforms for a dispatch of steps `step0 .. step0 + nsteps` of `run` over a group
    /// of `n` variants of configuration `cfg` that starts at variant `base` of the
    /// job's buffers.
    pub fn new(
        cfg: &Config,
        base: u32,
        n: u32,
        step0: u32,
        nsteps: u32,
        run: &crate::engine::Run,
    ) -> Self {
        Uniforms {
            n,
            step0,
            nsteps,
            window_start: run.window_start,
            threshold: run.threshold,
            zero: 0,
            verdict_start: run.verdict_start,
            verdict_len: run.verdict_len,
            switches: cfg.switch_bits(),
            base,
            pad1: 0,
            pad2: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack_unpack_round_trip_every_preset() {
        for p in crate::presets::PRESETS {
            let params = crate::presets::params(p.name).unwrap();
            let v = Vehicle::<f32>::from_params(&params).unwrap();
            let flat = GpuVehicle::pack(&v);
            let back = flat.unpack(v.config, v.contact.table);
            assert_eq!(format!("{v:?}"), format!("{back:?}"), "{}", p.name);
        }
    }
}
