//! Buffer layouts shared with the WGSL shaders, pinned on both sides: [`GpuVehicle`]
//! mirrors `struct GpuVehicle` in `shaders/layout.wgsl` field for field (all `f32`,
//! so no padding rules apply), and [`Uniforms`] mirrors `struct Uniforms`. A test
//! compares every member offset and the struct sizes with naga's layouter.
//!
//! Per-variant states, clutch modes and accumulators are structure-of-arrays `f32`
//! buffers, `buf[k * n + variant]`, so consecutive invocations read consecutive words.

use crate::physics::vehicle::{Config, Parent, Vehicle, WheelsetKind};
use bytemuck::{Pod, Zeroable};

/// Per-variant constants as the shader reads them (a flat copy of [`Vehicle<f32>`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
#[allow(missing_docs)] // each field is the same-named field of `Vehicle` / its parts
pub struct GpuVehicle {
    pub v: f32,
    pub v2: f32,
    pub g: f32,
    pub b: f32,
    pub r0: f32,
    pub lam_r0: f32,
    pub r0_v: f32,
    pub inv_v: f32,
    pub f11: f32,
    pub f22: f32,
    pub f23: f32,
    pub f33: f32,
    pub eps_roll: f32,
    pub inv_mu_n: f32,
    pub k_grav_y: f32,
    pub k_grav_psi: f32,
    pub gyro: f32,
    pub flange_k: f32,
    pub flange_delta: f32,
    pub c_k: f32,
    pub c_d: f32,
    pub c_inv_d: f32,
    pub c_inv_k: f32,
    pub c_d_is_zero: f32,
    pub c_stick: f32,
    pub c_slip: f32,
    pub s_entry: f32,
    pub s_arc: f32,
    pub s_exit: f32,
    pub s_end: f32,
    pub kappa0: f32,
    pub cant0: f32,
    pub inv_l_entry: f32,
    pub inv_l_exit: f32,
    pub irr_start: f32,
    pub irr_inv_len: f32,
    pub irr_amp16: f32,
    pub irr_slope32: f32,
    pub ws_m: f32,
    pub ws_i: f32,
    pub ws_inv_m: f32,
    pub ws_inv_i: f32,
    pub inv_i_wheel: f32,
    pub fr_m: f32,
    pub fr_i: f32,
    pub fr_inv_m: f32,
    pub fr_inv_i: f32,
    pub cb_m: f32,
    pub cb_i: f32,
    pub cb_inv_m: f32,
    pub cb_inv_i: f32,
    pub p_ky: f32,
    pub p_cy: f32,
    pub p_kpsi: f32,
    pub p_cpsi: f32,
    pub s_ky: f32,
    pub s_cy: f32,
    pub s_kpsi: f32,
    pub s_cpsi: f32,
    pub x_ws: [f32; 4],
    pub a_ws: [f32; 4],
    pub ha2_ws: [f32; 4],
    pub x_fr: [f32; 2],
    pub a_fr: [f32; 2],
    pub ha2_fr: [f32; 2],
    pub max_lateral: f32,
    pub inv_wheel_load: f32,
    pub dt: f32,
    pub half_dt: f32,
    pub dt6: f32,
}

impl GpuVehicle {
    /// Copies the constants of one variant.
    pub fn pack(v: &Vehicle<f32>) -> Self {
        let c = &v.contact;
        let k = &v.clutch;
        let t = &v.track;
        GpuVehicle {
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
    /// Padding to a multiple of 16 bytes.
    pub pad: [u32; 2],
}

fn parent_code(p: Parent) -> u32 {
    match p {
        Parent::Ground => 0,
        Parent::Frame(j) => 1 + j as u32,
        Parent::Carbody => 3,
    }
}

impl Uniforms {
    /// Uniforms for a chunk of `n` variants of configuration `cfg`.
    pub fn new(
        cfg: &Config,
        n: u32,
        step0: u32,
        nsteps: u32,
        window_start: u32,
        threshold: f32,
    ) -> Self {
        Uniforms {
            n,
            step0,
            nsteps,
            window_start,
            threshold,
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
            pad: [0; 2],
        }
    }
}
