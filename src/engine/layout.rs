//! Buffer layouts shared with the WGSL shaders, pinned on both sides: [`GpuVehicle`]
//! mirrors `struct GpuVehicle` in `shaders/layout.wgsl` field for field (all `f32`,
//! so no padding rules apply), and [`Uniforms`] mirrors `struct Uniforms`. A test
//! compares every member offset and the struct sizes with naga's layouter.
//!
//! Per-variant states, clutch modes and accumulators are structure-of-arrays `f32`
//! buffers, `buf[k * n + variant]`, so consecutive invocations read consecutive words.

use crate::physics::clutch::ClutchConsts;
use crate::physics::contact::ContactConsts;
use crate::physics::dynamics::StepConsts;
use crate::physics::real::Real;
use crate::physics::suspension::{Mount, Stage};
use crate::physics::track::TrackConsts;
use crate::physics::vehicle::{Config, Inertia, Parent, Terms, Vehicle, WheelsetKind};
use bytemuck::{Pod, Zeroable};

/// Per-variant constants as the shader reads them (a flat copy of [`Vehicle<f32>`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(missing_docs)] // each field is the same-named field of `Vehicle` / its parts
pub struct Flat<T> {
    pub v: T,
    pub v2: T,
    pub g: T,
    pub b: T,
    pub r0: T,
    pub lam_r0: T,
    pub r0_v: T,
    pub inv_v: T,
    pub f11: T,
    pub f22: T,
    pub f23: T,
    pub f33: T,
    pub eps_roll: T,
    pub inv_mu_n: T,
    pub k_grav_y: T,
    pub k_grav_psi: T,
    pub gyro: T,
    pub flange_k: T,
    pub flange_delta: T,
    pub c_k: T,
    pub c_d: T,
    pub c_inv_d: T,
    pub c_inv_k: T,
    pub c_d_is_zero: T,
    pub c_stick: T,
    pub c_slip: T,
    pub s_entry: T,
    pub s_arc: T,
    pub s_exit: T,
    pub s_end: T,
    pub kappa0: T,
    pub cant0: T,
    pub inv_l_entry: T,
    pub inv_l_exit: T,
    pub irr_start: T,
    pub irr_inv_len: T,
    pub irr_amp16: T,
    pub irr_slope32: T,
    pub ws_m: T,
    pub ws_i: T,
    pub ws_inv_m: T,
    pub ws_inv_i: T,
    pub inv_i_wheel: T,
    pub fr_m: T,
    pub fr_i: T,
    pub fr_inv_m: T,
    pub fr_inv_i: T,
    pub cb_m: T,
    pub cb_i: T,
    pub cb_inv_m: T,
    pub cb_inv_i: T,
    pub p_ky: T,
    pub p_cy: T,
    pub p_kpsi: T,
    pub p_cpsi: T,
    pub s_ky: T,
    pub s_cy: T,
    pub s_kpsi: T,
    pub s_cpsi: T,
    pub x_ws: [T; 4],
    pub a_ws: [T; 4],
    pub ha2_ws: [T; 4],
    pub x_fr: [T; 2],
    pub a_fr: [T; 2],
    pub ha2_fr: [T; 2],
    pub max_lateral: T,
    pub inv_wheel_load: T,
    pub dt: T,
    pub half_dt: T,
    pub dt6: T,
}

/// The shader's view: [`Flat`] over `f32`.
pub type GpuVehicle = Flat<f32>;

// SAFETY: `Flat<f32>` is `repr(C)` and consists only of `f32` and arrays of `f32`,
// so it has no padding and every bit pattern is valid.
unsafe impl Zeroable for Flat<f32> {}
unsafe impl Pod for Flat<f32> {}

/// Number of scalars in a [`Flat`].
pub const N_FLAT: usize = std::mem::size_of::<GpuVehicle>() / 4;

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
            c_k: k.k,
            c_d: k.d,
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
        }
    }

    /// The inverse of [`Flat::pack`] (the configuration is not part of the flat data).
    pub fn unpack(&self, config: Config) -> Vehicle<R> {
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
            },
            clutch: ClutchConsts {
                k: f.c_k,
                d: f.c_d,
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
            let back = flat.unpack(v.config);
            assert_eq!(format!("{v:?}"), format!("{back:?}"), "{}", p.name);
        }
    }
}

/// Per-dispatch uniforms (`struct Uniforms` in `shaders/layout.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct Uniforms {
    /// Variants in this chunk.
    pub n: u32,
    /// First step of this dispatch.
    pub step0: u32,
    /// Steps in this dispatch.
    pub nsteps: u32,
    /// First step of the metrics window.
    pub window_start: u32,
    /// Threshold [m].
    pub threshold: f32,
    /// Always 0: the rounding fence XORs results with it (docs/consistency.md).
    pub zero: u32,
    /// Wheelsets.
    pub n_ws: u32,
    /// Frames.
    pub n_fr: u32,
    /// 1 when a car body is modelled.
    pub has_cb: u32,
    /// 0 solid, 1 IRW, 2 DCW.
    pub wheelset: u32,
    /// 1 for the saturated creep law.
    pub saturated: u32,
    /// 1 with flange contact.
    pub flange: u32,
    /// Parent of each wheelset slot: 0 ground, 1 frame 1, 2 frame 2, 3 car body.
    pub ws_parent: [u32; 4],
    /// Parent of each frame slot (same code).
    pub fr_parent: [u32; 2],
    /// 1 with track input (curve or irregularity), else every track term is zero.
    pub has_track: u32,
    /// Optional terms present, a bit each ([`Uniforms::TERM_GRAVITY`] …; `Terms` in
    /// `vehicle.rs`, `TERM_*` in `layout.wgsl`).
    pub terms: u32,
    /// [`Config::active_mask`] (the state slots integrated), low and high 32 bits.
    pub active: [u32; 2],
    /// [`crate::engine::Run::verdict_start`].
    pub verdict_start: u32,
    /// [`crate::engine::Run::verdict_len`].
    pub verdict_len: u32,
}

fn parent_code(p: Parent) -> u32 {
    match p {
        Parent::Ground => 0,
        Parent::Frame(j) => 1 + j as u32,
        Parent::Carbody => 3,
    }
}

impl Uniforms {
    /// Bit of gravitational stiffness in [`Uniforms::terms`].
    pub const TERM_GRAVITY: u32 = 1;
    /// Bit of spin creep.
    pub const TERM_SPIN_CREEP: u32 = 2;
    /// Bit of roll creepage.
    pub const TERM_ROLL: u32 = 4;
    /// Bit of the gyroscopic term.
    pub const TERM_GYRO: u32 = 8;
    /// Bit of suspension damping.
    pub const TERM_DAMPING: u32 = 16;

    /// The bits of `t`.
    pub fn term_bits(t: &Terms) -> u32 {
        [
            (t.gravity, Self::TERM_GRAVITY),
            (t.spin_creep, Self::TERM_SPIN_CREEP),
            (t.roll, Self::TERM_ROLL),
            (t.gyro, Self::TERM_GYRO),
            (t.damping, Self::TERM_DAMPING),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .fold(0, |bits, (_, bit)| bits | bit)
    }

    /// Uniforms for a dispatch of steps `step0 .. step0 + nsteps` of `run` over a chunk
    /// of `n` variants of configuration `cfg`.
    pub fn new(cfg: &Config, n: u32, step0: u32, nsteps: u32, run: &crate::engine::Run) -> Self {
        Uniforms {
            n,
            step0,
            nsteps,
            window_start: run.window_start,
            threshold: run.threshold,
            zero: 0,
            n_ws: cfg.n_ws() as u32,
            n_fr: cfg.n_fr() as u32,
            has_cb: cfg.has_carbody() as u32,
            wheelset: match cfg.wheelset {
                WheelsetKind::Solid => 0,
                WheelsetKind::Irw => 1,
                WheelsetKind::Dcw => 2,
            },
            saturated: cfg.saturated as u32,
            flange: cfg.flange as u32,
            ws_parent: [0, 1, 2, 3].map(|i| parent_code(cfg.ws_parent(i))),
            fr_parent: [0, 1].map(|j| parent_code(cfg.fr_parent(j))),
            has_track: cfg.track as u32,
            terms: Self::term_bits(&cfg.terms),
            active: [cfg.active_mask() as u32, (cfg.active_mask() >> 32) as u32],
            verdict_start: run.verdict_start,
            verdict_len: run.verdict_len,
        }
    }
}
