// Mirrors src/physics/real.rs: arithmetic through the fence `q`, and selects.
fn add(a: f32, b: f32) -> f32 { return q(a + b); }
fn sub(a: f32, b: f32) -> f32 { return q(a - b); }
fn mul(a: f32, b: f32) -> f32 { return q(a * b); }
fn div(a: f32, b: f32) -> f32 { return q(a / b); }
fn sqrt_q(a: f32) -> f32 { return q(sqrt(a)); }
// Real::select_lt(a, b, x, y) = if a < b { x } else { y }
fn sel_lt(a: f32, b: f32, x: f32, y: f32) -> f32 { return select(y, x, a < b); }
// Real::max(a, b) = select_lt(a, b, b, a); Real::min(a, b) = select_lt(a, b, a, b)
fn rmax(a: f32, b: f32) -> f32 { return sel_lt(a, b, b, a); }
fn rmin(a: f32, b: f32) -> f32 { return sel_lt(a, b, a, b); }
// Real::abs(x) = select_lt(x, 0, -x, x)
fn rabs(x: f32) -> f32 { return sel_lt(x, 0.0, -x, x); }
// Not NaN and not infinite (WGSL has no isnan/isinf): the exponent field is not all ones.
fn finite(x: f32) -> bool { return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u; }
