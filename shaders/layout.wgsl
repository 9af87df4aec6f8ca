// Buffer layouts, pinned against src/engine/layout.rs by a naga layout test.

// Per-variant constants: a flat copy of the Rust `Vehicle<f32>` (see GpuVehicle::pack).
struct GpuVehicle {
    v: f32, v2: f32, g: f32,
    b: f32, r0: f32, lam_r0: f32, r0_v: f32, inv_v: f32,
    f11: f32, f22: f32, f23: f32, f33: f32,
    eps_roll: f32, inv_mu_n: f32, k_grav_y: f32, k_grav_psi: f32, gyro: f32,
    flange_k: f32, flange_delta: f32,
    c_k: f32, c_d: f32, c_inv_d: f32, c_inv_k: f32, c_d_is_zero: f32, c_stick: f32, c_slip: f32,
    s_entry: f32, s_arc: f32, s_exit: f32, s_end: f32, kappa0: f32, cant0: f32,
    inv_l_entry: f32, inv_l_exit: f32, irr_start: f32, irr_inv_len: f32, irr_amp16: f32, irr_slope32: f32,
    ws_m: f32, ws_i: f32, ws_inv_m: f32, ws_inv_i: f32, inv_i_wheel: f32,
    fr_m: f32, fr_i: f32, fr_inv_m: f32, fr_inv_i: f32,
    cb_m: f32, cb_i: f32, cb_inv_m: f32, cb_inv_i: f32,
    p_ky: f32, p_cy: f32, p_kpsi: f32, p_cpsi: f32,
    s_ky: f32, s_cy: f32, s_kpsi: f32, s_cpsi: f32,
    x_ws: array<f32, 4>, a_ws: array<f32, 4>, ha2_ws: array<f32, 4>,
    x_fr: array<f32, 2>, a_fr: array<f32, 2>, ha2_fr: array<f32, 2>,
    max_lateral: f32, inv_wheel_load: f32,
    dt: f32, half_dt: f32, dt6: f32,
}

struct Uniforms {
    n: u32, step0: u32, nsteps: u32, window_start: u32,
    threshold: f32, zero: u32,
    n_ws: u32, n_fr: u32, has_cb: u32, wheelset: u32, saturated: u32, flange: u32,
    ws_parent0: u32, ws_parent1: u32, ws_parent2: u32, ws_parent3: u32,
    fr_parent0: u32, fr_parent1: u32,
    has_track: u32, terms: u32,
    active_lo: u32, active_hi: u32, verdict_start: u32, verdict_len: u32,
}

// Bits of Uniforms.terms (vehicle.rs::Terms): which optional terms are evaluated.
const TERM_GRAVITY: u32 = 1u;
const TERM_SPIN_CREEP: u32 = 2u;
const TERM_ROLL: u32 = 4u;
const TERM_GYRO: u32 = 8u;
const TERM_DAMPING: u32 = 16u;
fn has_term(bit: u32) -> bool { return (U.terms & bit) != 0u; }

// State layout (src/physics/vehicle.rs): 7 per wheelset slot, 4 per frame slot, 4 car body.
const N_STATE: u32 = 40u;
const WS_STRIDE: u32 = 7u;
const FR_BASE: u32 = 28u;
const CB_BASE: u32 = 36u;
const MAX_WS: u32 = 4u;
const N_ACCUM: u32 = 50u;

@group(0) @binding(0) var<uniform> U: Uniforms;
@group(0) @binding(1) var<storage, read> vehicles: array<GpuVehicle>;
// Structure of arrays: state[k * n + variant].
@group(0) @binding(2) var<storage, read_write> state: array<f32>;
@group(0) @binding(3) var<storage, read_write> modes: array<f32>;
@group(0) @binding(4) var<storage, read_write> accum: array<f32>;
// status[2 * variant] = 1 once diverged; status[2 * variant + 1] = steps completed then.
@group(0) @binding(5) var<storage, read_write> status: array<u32>;

// The current invocation's constants.
var<private> V: GpuVehicle;
