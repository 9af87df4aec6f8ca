//! Sampled designs (`[sampling]` in a sweep file): instead of the full grid of the
//! axes, `n` points spread over their ranges, for design spaces of more than three
//! parameters where a grid is out of reach (8 axes of 10 values are 10⁸ variants).
//!
//! - **`sobol`**: the Sobol low-discrepancy sequence with Joe & Kuo's direction numbers
//!   (S. Joe, F. Y. Kuo, "Constructing Sobol sequences with better two-dimensional
//!   projections", SIAM J. Sci. Comput. 30 (2008) 2635–2654; the table
//!   `new-joe-kuo-6.21201`, its first [`SOBOL_MAX_DIMS`] dimensions), 32-bit, point `i`
//!   computed directly from the Gray code of `i` (Antonov & Saleev), so any shard draws
//!   its own points without the others. `seed = 0` is the plain sequence (the same
//!   points as SciPy's `qmc.Sobol(d, scramble=False)`); another seed applies a random
//!   digital shift (an XOR of each coordinate with a per-dimension 32-bit word drawn
//!   from the seed), which keeps the sequence's net structure. With `n` a power of two
//!   the points of each dimension fall one in each of the `n` equal intervals.
//! - **`random`**: independent uniform points, each coordinate from a SplitMix64 hash of
//!   (seed, point, dimension): reproducible, in any order.
//!
//! The unit coordinate `u ∈ [0, 1)` of dimension `k` is mapped onto axis `k` by
//! [`crate::sweep::Sweep::value`]: `from + (to − from) u` (lin), `from (to/from)^u`
//! (log), or the value `⌊u · m⌋` of an axis listing `m` values.

/// How the points of a sampled sweep are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplingKind {
    /// The Sobol sequence (digitally shifted unless the seed is 0).
    Sobol,
    /// Independent uniform points.
    Random,
}

impl SamplingKind {
    /// Every kind, in the order the file format lists them.
    pub const ALL: &'static [SamplingKind] = &[SamplingKind::Sobol, SamplingKind::Random];

    /// The name in sweep files.
    pub fn name(self) -> &'static str {
        match self {
            SamplingKind::Sobol => "sobol",
            SamplingKind::Random => "random",
        }
    }

    /// Looks a kind up by its file name.
    pub fn from_name(name: &str) -> Option<SamplingKind> {
        Self::ALL.iter().copied().find(|k| k.name() == name)
    }
}

/// A sweep's `[sampling]` table as resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampling {
    /// How the points are drawn.
    pub kind: SamplingKind,
    /// Number of points (variants).
    pub n: u64,
    /// Seed (0: the plain Sobol sequence).
    pub seed: u64,
}

impl Sampling {
    /// The unit coordinate of point `index` in dimension `dim`, in [0, 1).
    ///
    /// # Panics
    /// For a Sobol dimension ≥ [`SOBOL_MAX_DIMS`] or an index ≥ 2³² (the sweep parser
    /// refuses both).
    pub fn unit(&self, index: u64, dim: usize) -> f64 {
        match self.kind {
            SamplingKind::Sobol => {
                let shift = if self.seed == 0 {
                    0
                } else {
                    (mix(self.seed, u64::MAX, dim as u64) >> 32) as u32
                };
                let i = u32::try_from(index).expect("a Sobol index below 2^32");
                (sobol_bits(i, dim) ^ shift) as f64 / 4_294_967_296.0
            }
            SamplingKind::Random => {
                (mix(self.seed, index, dim as u64) >> 11) as f64 / (1u64 << 53) as f64
            }
        }
    }
}

/// Dimensions [`sobol_bits`] has direction numbers for.
pub const SOBOL_MAX_DIMS: usize = 1 + JOE_KUO.len();

/// Joe & Kuo's `new-joe-kuo-6.21201`, dimensions 2 to 32: (s, a, m_1 .. m_s) with s the
/// degree of the primitive polynomial, a its inner coefficients as bits, m the initial
/// direction integers. Dimension 1 is the van der Corput sequence and needs none.
const JOE_KUO: [(u32, u32, &[u32]); 31] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
    (6, 19, &[1, 1, 1, 15, 7, 5]),
    (6, 22, &[1, 3, 1, 15, 13, 25]),
    (6, 25, &[1, 1, 5, 5, 19, 61]),
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]),
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]),
    (7, 7, &[1, 1, 3, 13, 7, 35, 63]),
    (7, 8, &[1, 3, 5, 9, 1, 25, 53]),
    (7, 14, &[1, 3, 1, 13, 9, 35, 107]),
    (7, 19, &[1, 3, 1, 5, 27, 61, 31]),
    (7, 21, &[1, 1, 5, 11, 19, 41, 61]),
    (7, 28, &[1, 3, 5, 3, 3, 13, 69]),
    (7, 31, &[1, 1, 7, 13, 1, 19, 1]),
    (7, 32, &[1, 3, 7, 5, 13, 19, 59]),
    (7, 37, &[1, 1, 3, 9, 25, 29, 41]),
    (7, 41, &[1, 3, 5, 13, 23, 1, 55]),
    (7, 42, &[1, 3, 7, 3, 13, 59, 17]),
];

/// The 32 direction numbers V_1 .. V_32 of dimension `dim` (0-based), as Joe & Kuo's
/// reference implementation builds them: V_k = m_k 2^(32−k) for k ≤ s, then the
/// recurrence V_k = V_{k−s} ⊕ (V_{k−s} ≫ s) ⊕ ⊕_{j<s, a_j = 1} V_{k−j}.
fn directions(dim: usize) -> [u32; 32] {
    let mut v = [0u32; 32];
    if dim == 0 {
        for (k, vk) in v.iter_mut().enumerate() {
            *vk = 1 << (31 - k);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[dim - 1];
    let s = s as usize;
    for k in 0..32 {
        v[k] = if k < s {
            m[k] << (31 - k)
        } else {
            let mut x = v[k - s] ^ (v[k - s] >> s);
            for j in 1..s {
                if (a >> (s - 1 - j)) & 1 == 1 {
                    x ^= v[k - j];
                }
            }
            x
        };
    }
    v
}

/// Point `i` of the Sobol sequence in dimension `dim` as a 32-bit fraction: the XOR of
/// the direction numbers at the set bits of the Gray code i ⊕ (i ≫ 1).
fn sobol_bits(i: u32, dim: usize) -> u32 {
    let v = directions(dim);
    let g = i ^ (i >> 1);
    (0..32)
        .filter(|&k| (g >> k) & 1 == 1)
        .fold(0, |x, k| x ^ v[k])
}

/// A SplitMix64 finaliser of (seed, index, dimension): 64 well-mixed bits.
fn mix(seed: u64, index: u64, dim: u64) -> u64 {
    let mut z = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(index.wrapping_mul(0xD1B5_4A32_D192_ED03))
        .wrapping_add(dim.wrapping_mul(0xAEF1_7502_108E_F2D9))
        .wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sobol(seed: u64) -> Sampling {
        Sampling {
            kind: SamplingKind::Sobol,
            n: 0,
            seed,
        }
    }

    /// The first eight points of the 2-d sequence, as SciPy's
    /// `qmc.Sobol(2, scramble=False).random(8)` prints them (and Joe & Kuo's generator).
    #[test]
    fn first_points_are_the_published_sequence() {
        let s = sobol(0);
        let want = [
            [0.0, 0.0],
            [0.5, 0.5],
            [0.75, 0.25],
            [0.25, 0.75],
            [0.375, 0.375],
            [0.875, 0.875],
            [0.625, 0.125],
            [0.125, 0.625],
        ];
        for (i, w) in want.iter().enumerate() {
            assert_eq!([s.unit(i as u64, 0), s.unit(i as u64, 1)], *w, "point {i}");
        }
        // Dimension 3 (s = 2, a = 1, m = 1, 3): 0, 1/2, 1/4, 3/4, 5/8, 1/8, 7/8, 3/8.
        let d3: Vec<f64> = (0..8).map(|i| s.unit(i, 2)).collect();
        assert_eq!(d3, [0.0, 0.5, 0.25, 0.75, 0.625, 0.125, 0.875, 0.375]);
    }

    /// The net property that makes Sobol points useful, exactly: for n = 2^m, each
    /// dimension alone puts one point in each interval of length 2^-m (every
    /// dimension's projection is a (0, 1)-sequence), and dimensions 1 and 2 together
    /// form a (0, m, 2)-net: one point in each box 2^-a × 2^-(m−a). With and without a
    /// digital shift, which preserves both.
    #[test]
    fn points_are_stratified_in_every_dimension() {
        let m = 10;
        let n = 1u64 << m;
        for seed in [0, 7] {
            let s = sobol(seed);
            for dim in 0..SOBOL_MAX_DIMS {
                let mut hit = vec![0u32; n as usize];
                for i in 0..n {
                    let u = s.unit(i, dim);
                    assert!((0.0..1.0).contains(&u));
                    hit[(u * n as f64) as usize] += 1;
                }
                assert!(
                    hit.iter().all(|&h| h == 1),
                    "seed {seed}, dimension {dim}: not one point per interval"
                );
            }
            // Dimensions 1 and 2 form a (0, m, 2)-net: each box 2^-a × 2^-(m-a) holds one point.
            for a in 0..=m {
                let mut hit = vec![0u32; n as usize];
                for i in 0..n {
                    let x = (s.unit(i, 0) * (1u64 << a) as f64) as u64;
                    let y = (s.unit(i, 1) * (1u64 << (m - a)) as f64) as u64;
                    hit[(x * (1 << (m - a)) + y) as usize] += 1;
                }
                assert!(hit.iter().all(|&h| h == 1), "seed {seed}, a = {a}");
            }
        }
    }

    /// Random points: reproducible from the seed, different for another seed, uniform
    /// (the mean and the variance of 20,000 coordinates within 4 standard errors).
    #[test]
    fn random_points_are_reproducible_and_uniform() {
        let r = |seed| Sampling {
            kind: SamplingKind::Random,
            n: 0,
            seed,
        };
        assert_eq!(r(3).unit(17, 2), r(3).unit(17, 2));
        assert_ne!(r(3).unit(17, 2), r(4).unit(17, 2));
        assert_ne!(r(3).unit(17, 2), r(3).unit(17, 3));
        let n = 20_000;
        let u: Vec<f64> = (0..n).map(|i| r(1).unit(i, 0)).collect();
        let mean = u.iter().sum::<f64>() / n as f64;
        let var = u.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let se = (1.0 / 12.0 / n as f64).sqrt();
        assert!((mean - 0.5).abs() < 4.0 * se, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.01, "variance {var}");
    }
}
