// Rounding fence, exact variant (docs/consistency.md): every arithmetic result passes
// through an XOR with a uniform that is always 0. The compiler cannot see through it,
// so it cannot fuse a*b+c into an FMA or reassociate sums: each operation is rounded
// exactly as Rust rounds it.
fn q(x: f32) -> f32 {
    return bitcast<f32>(bitcast<u32>(x) ^ U.zero);
}
