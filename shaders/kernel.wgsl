// The integration kernel's frame, filled in by src/engine/kernel.rs for one vehicle
// shape. Hand-written here is only what is not model: bindings, the fence's helpers,
// the step loop, loads and stores. Every value the model computes in a step is
// generated from the Rust model (engine::trace records Stepper::step_at over a
// recording scalar; engine::kernel writes each recorded operation as one line), at the
// lines marked `@generate`.

// @generate structs

@group(0) @binding(0) var<uniform> U: Uniforms;
@group(0) @binding(1) var<storage, read> vehicles: array<GpuVehicle>;
// A job's buffers hold its groups one after another (a group: the variants of one
// configuration, from variant U.base on); each group's states, modes and accumulators
// are a structure of arrays of its own: state[U.base * N_STATE + k * n + i] for
// variant i of the group (likewise with MAX_WS and N_ACCUM), vehicles[U.base + i].
@group(0) @binding(2) var<storage, read_write> state: array<f32>;
@group(0) @binding(3) var<storage, read_write> modes: array<f32>;
@group(0) @binding(4) var<storage, read_write> accum: array<f32>;
// status[2 * v] = 1 once variant v diverged; status[2 * v + 1] = steps completed then.
@group(0) @binding(5) var<storage, read_write> status: array<u32>;
// The contact tables of the job's variants, one after another (physics::contact_table):
// a variant's start is its `tab_base`; row k, column j at tab_base + k * STRIDE + j.
@group(0) @binding(6) var<storage, read> tables: array<f32>;

// Arithmetic through the rounding fence `q` (fence_exact.wgsl or fence_fast.wgsl).
fn add(a: f32, b: f32) -> f32 { return q(a + b); }
fn sub(a: f32, b: f32) -> f32 { return q(a - b); }
fn mul(a: f32, b: f32) -> f32 { return q(a * b); }
fn div(a: f32, b: f32) -> f32 { return q(a / b); }
fn sqrt_q(a: f32) -> f32 { return q(sqrt(a)); }
// Not NaN and not infinite (WGSL has no isnan/isinf): the exponent field is not all ones.
fn finite(x: f32) -> bool { return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u; }

// Where step n lies among the verdict windows (Run::edge in src/engine/mod.rs): the
// first sample of a window (x) and the last (y).
fn window_edge(n: u32) -> vec2<bool> {
    let s0 = U.verdict_start;
    let len = U.verdict_len;
    if (len == 0u) {
        return vec2<bool>(false, false);
    }
    let first = n == 0u || (n > s0 && (n - s0) % len == 0u);
    let last = n + 1u >= s0 + len && (n + 1u - s0) % len == 0u;
    return vec2<bool>(first, last);
}

@compute @workgroup_size(64)
fn integrate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let tid = gid.x + gid.y * nwg.x * 64u;
    let n = U.n;
    if (tid >= n) { return; }
    // the variant's place in the job's buffers
    let vid = U.base + tid;
    if (status[2u * vid] != 0u) { return; }
    // @generate load
    var diverged_at = 0u;
    for (var step = U.step0; step < U.step0 + U.nsteps; step++) {
        // The step's run-time values: its index as a number (time = n_f * h), and
        // whether it is in the metrics window or at a verdict window's edge.
        let n_f = f32(step);
        let f_in_window = step >= U.window_start;
        let edge = window_edge(step);
        let f_first = edge.x;
        let f_last = edge.y;
        // @generate step
        // @generate bounds
        if (!ok) {
            diverged_at = step + 1u;
            break;
        }
    }
    // @generate store
    if (diverged_at != 0u) {
        status[2u * vid] = 1u;
        status[2u * vid + 1u] = diverged_at;
    }
}
