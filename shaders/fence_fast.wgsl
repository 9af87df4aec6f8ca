// Rounding fence, fast variant: the identity. The driver may fuse and reassociate
// (WGSL §15.7.5), so results are close to, not identical with, the CPU's.
fn q(x: f32) -> f32 {
    return x;
}
