// The data layer of a map (railsweep::render::gpu): every pixel of a panel's plot box
// shows its nearest cell through the colormap, grey without a value, striped where
// hatched, with the contour lines over it. Integer arithmetic only, step for step the
// CPU's (render::heatmap::HeatPanel::data_layer, render::lines): the host has found the
// cell each pixel shows and turned each cell shown into a code (its colormap entry
// 0..255, 256 no value, 257 hatched, 258 over (+inf), 259 under (-inf), 260 hatched
// the other way;
// HeatPanel::shown_cells) and each contour line into segments of at most 7.5 px with
// ends in 1/256 px (render::lines::segments), so no floating point runs on the device.
//
// Two entry points over one bind group: `lines` (one invocation per segment) writes
// each pixel's largest closeness to any segment into `cov` (atomicMax: the order of
// the segments does not matter); `main` (one invocation per pixel, dispatched after
// it) writes the cell's colour with the halo's and then the line's colour blended over
// it by the coverages that closeness gives (render::lines::shade).

struct Params {
    // Columns of `codes`.
    nc: u32,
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
    // The contour segments of this dispatch of `lines`, and its invocations per row
    // (the dispatch is two-dimensional past the workgroup count limit).
    n_segments: u32,
    stride: u32,
    // The stroke's reach from its centre line [1/256 px] (render::lines::reach).
    reach: i32,
    // The line colour, RGBA packed as the table.
    line: u32,
    // The halo's width beyond the reach [1/256 px] (0: none), and its colour.
    halo: i32,
    halo_color: u32,
    // Unused: a uniform struct is whole 16-byte rows.
    pad: u32,
}

// A contour line's piece in the box's coordinates [1/256 px] (render::lines::Segment).
struct Segment {
    ax: i32,
    ay: i32,
    bx: i32,
    by: i32,
    // isqrt(256 |b - a|^2), 0 for a dot.
    len16: u32,
}

@group(0) @binding(0) var<uniform> p: Params;
// Per cell shown, row-major (rows[py] * nc + cols[px]): its code.
@group(0) @binding(1) var<storage, read> codes: array<u32>;
// The colormap, 256 entries, then no value, hatch dark, hatch light, over, under
// (render::heatmap::beyond_colors); RGBA packed little-endian (r in the low byte).
@group(0) @binding(2) var<storage, read> table: array<u32, 261>;
@group(0) @binding(3) var out: texture_storage_2d<rgba8uint, write>;
@group(0) @binding(4) var<storage, read> segs: array<Segment>;
// Per pixel of the tile, row-major: the closeness to the lines (render::lines::closeness,
// 0..=reach + halo), zeroed by the host before `lines`.
@group(0) @binding(5) var<storage, read_write> cov: array<atomic<u32>>;
// Per pixel column of the box: its column of `codes`; per pixel row (top first): its
// row of `codes` (nearest cell, row 0 at the bottom: render::heatmap::ShownCells).
@group(0) @binding(6) var<storage, read> cols: array<u32>;
@group(0) @binding(7) var<storage, read> rows: array<u32>;

fn unpack(c: u32) -> vec4<u32> {
    return vec4<u32>(c & 255u, (c >> 8u) & 255u, (c >> 16u) & 255u, c >> 24u);
}

// floor(sqrt(n)), digit by digit (render::lines::isqrt): at most 16 rounds each loop.
fn isqrt(n: u32) -> u32 {
    var rem = n;
    var root = 0u;
    var bit = 1u << 30u;
    while (bit > rem) {
        bit = bit >> 2u;
    }
    while (bit != 0u) {
        if (rem >= root + bit) {
            rem = rem - (root + bit);
            root = (root >> 1u) + bit;
        } else {
            root = root >> 1u;
        }
        bit = bit >> 2u;
    }
    return root;
}

// The closeness of pixel (px, py) to s (render::lines::closeness): the outer reach
// less the distance from the pixel's centre to the segment (round ends), clamped to
// 0..=r.
fn closeness(s: Segment, px: i32, py: i32, r: i32) -> u32 {
    let cx = px * 256 + 128 - s.ax;
    let cy = py * 256 + 128 - s.ay;
    let ex = s.bx - s.ax;
    let ey = s.by - s.ay;
    let dot = cx * ex + cy * ey;
    let len2 = ex * ex + ey * ey;
    var d: i32;
    if (s.len16 == 0u || dot <= 0) {
        d = i32(isqrt(u32(cx * cx + cy * cy)));
    } else if (dot >= len2) {
        let fx = cx - ex;
        let fy = cy - ey;
        d = i32(isqrt(u32(fx * fx + fy * fy)));
    } else {
        d = i32((u32(abs(cx * ey - cy * ex)) * 16u) / s.len16);
    }
    return u32(clamp(r - d, 0, max(r, 0)));
}

@compute @workgroup_size(64, 1, 1)
fn lines(@builtin(global_invocation_id) g: vec3<u32>) {
    let i = g.y * p.stride + g.x;
    if (i >= p.n_segments) {
        return;
    }
    let s = segs[i];
    let r = p.reach + p.halo;
    // The pixels the segment can reach (render::lines::pixel_box), within this tile.
    let x0 = max(u32(max(min(s.ax, s.bx) - r, 0) / 256), p.tx);
    let y0 = max(u32(max(min(s.ay, s.by) - r, 0) / 256), p.ty);
    let x1 = min(min(u32(max(max(s.ax, s.bx) + r, 0) / 256), p.w - 1u), p.tx + p.tw - 1u);
    let y1 = min(min(u32(max(max(s.ay, s.by) + r, 0) / 256), p.h - 1u), p.ty + p.th - 1u);
    for (var py = y0; py <= y1; py = py + 1u) {
        for (var px = x0; px <= x1; px = px + 1u) {
            let c = closeness(s, i32(px), i32(py), r);
            if (c > 0u) {
                atomicMax(&cov[(py - p.ty) * p.tw + (px - p.tx)], c);
            }
        }
    }
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) g: vec3<u32>) {
    if (g.x >= p.tw || g.y >= p.th) {
        return;
    }
    // The pixel in the box, and the code of the cell it shows.
    let px = p.tx + g.x;
    let py = p.ty + g.y;
    let code = codes[rows[py] * p.nc + cols[px]];
    var c: u32;
    if (code == 257u || code == 260u) {
        // Stripes rising to the right (x + y), or for 260 falling (x - y - 1): the
        // hatch's light colour where the sum modulo 6 is under 2
        // (render::heatmap::hatch, hatch_back).
        let x = p.ox + i32(px);
        let y = p.oy + i32(py);
        let s = select(x + y, x - y - 1, code == 260u) % 6;
        let r = select(s, s + 6, s < 0);
        c = select(table[257], table[258], r < 2);
    } else if (code == 258u || code == 259u) {
        // Beyond the colour bar's ends: the over and the under colour.
        c = table[code + 1u];
    } else {
        c = table[min(code, 256u)];
    }
    // The halo, then the line, over the cell: (under (256 - k) + colour k + 128) / 256
    // per channel (render::lines::shade, render::lines::blend).
    let m = atomicLoad(&cov[g.y * p.tw + g.x]);
    let halo = u32(max(p.halo, 0));
    var v = unpack(c);
    if (halo > 0u) {
        let kh = min(m, 256u);
        v = (v * (256u - kh) + unpack(p.halo_color) * kh + vec4<u32>(128u)) >> vec4<u32>(8u);
    }
    let k = min(select(0u, m - halo, m > halo), 256u);
    v = (v * (256u - k) + unpack(p.line) * k + vec4<u32>(128u)) >> vec4<u32>(8u);
    textureStore(out, vec2<i32>(i32(g.x), i32(g.y)), v);
}
