// The data layer of a map (railsweep::render::gpu): every pixel of a panel's plot box
// shows its nearest cell through the colormap, grey without a value, striped where
// hatched. Integer arithmetic only, step for step the CPU's
// (render::heatmap::HeatPanel::data_layer): the host has turned each cell into a code
// (its colormap entry 0..255, 256 no value, 257 hatched; HeatPanel::cell_codes), so no
// floating point runs on the device.

struct Params {
    nx: u32,
    ny: u32,
    // The box [px].
    w: u32,
    h: u32,
    // Canvas position of the box's top-left pixel (the hatching is in canvas coordinates).
    ox: i32,
    oy: i32,
    // This dispatch's tile: its first pixel in the box, and its size.
    tx: u32,
    ty: u32,
    tw: u32,
    th: u32,
    pad0: u32,
    pad1: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
// Per cell, row-major (iy * nx + ix): its code.
@group(0) @binding(1) var<storage, read> codes: array<u32>;
// The colormap, 256 entries, then no value, hatch dark, hatch light; RGBA packed
// little-endian (r in the low byte).
@group(0) @binding(2) var<storage, read> table: array<u32, 259>;
@group(0) @binding(3) var out: texture_storage_2d<rgba8uint, write>;

fn unpack(c: u32) -> vec4<u32> {
    return vec4<u32>(c & 255u, (c >> 8u) & 255u, (c >> 16u) & 255u, c >> 24u);
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) g: vec3<u32>) {
    if (g.x >= p.tw || g.y >= p.th) {
        return;
    }
    // The pixel in the box, and its cell (nearest: column px * nx / w, row 0 at the
    // bottom).
    let px = p.tx + g.x;
    let py = p.ty + g.y;
    let ix = (px * p.nx) / p.w;
    let iy = p.ny - 1u - (py * p.ny) / p.h;
    let code = codes[iy * p.nx + ix];
    var c: u32;
    if (code == 257u) {
        let s = (p.ox + i32(px) + p.oy + i32(py)) % 6;
        let r = select(s, s + 6, s < 0);
        c = select(table[257], table[258], r < 2);
    } else {
        c = table[min(code, 256u)];
    }
    textureStore(out, vec2<i32>(i32(g.x), i32(g.y)), unpack(c));
}
