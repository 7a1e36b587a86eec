//! Reproducible uniform (Haar) random rotations, specified to the bit in `docs/api.md`
//! ("random, exactly") so that any implementation, in any language, draws the same ones.

use crate::quaternion::Quaternion;
use crate::rotation::Rotation;

/// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators", 2014):
/// chosen because it is tiny, has a 64-bit state that is the seed itself, and is simple to
/// reimplement exactly; statistical quality is ample for drawing rotations.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    /// The whole generator: the seed, advanced by the golden-ratio increment per draw.
    state: u64,
}

impl SplitMix64 {
    /// The generator whose state is `seed`: the same seed draws the same numbers, everywhere.
    #[must_use]
    pub const fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The next 64 bits: the state advanced by the golden-ratio increment, then mixed by
    /// SplitMix64's finaliser (two xor-shift-multiplies and a final xor-shift).
    #[must_use]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform double in [0, 1): the top 53 bits, so every value is a multiple of 2⁻⁵³ and
    /// the conversion is exact.
    #[must_use]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

impl Rotation {
    /// `count` uniform rotations from `seed`, canonical sign.
    ///
    /// Shoemake, "Uniform random rotations", Graphics Gems III (1992): with u1, u2, u3 uniform
    /// on [0, 1), (√(1−u1) sin 2πu2, √(1−u1) cos 2πu2, √u1 sin 2πu3, √u1 cos 2πu3) is uniform
    /// on S³, and the uniform measure on S³ is the Haar measure on rotations (the double cover
    /// q ↦ −q maps it to itself). The canonical sign is applied after drawing, so the output
    /// does not depend on which of q, −q was drawn.
    ///
    /// Bit-reproducible given the same `sin`, `cos` (sqrt and the arithmetic are IEEE-exact;
    /// sin and cos come from the platform's libm, which are correctly rounded on the common
    /// targets in practice but not guaranteed to be). The caller bounds `count`.
    #[must_use]
    pub fn random(seed: u64, count: usize) -> Vec<Rotation> {
        let mut rng = SplitMix64::new(seed);
        (0..count)
            .map(|_| {
                let u1 = rng.next_f64();
                let u2 = rng.next_f64();
                let u3 = rng.next_f64();
                let (r1, r2) = ((1.0 - u1).sqrt(), u1.sqrt());
                let (t1, t2) = (std::f64::consts::TAU * u2, std::f64::consts::TAU * u3);
                let q = Quaternion::from_wxyz(
                    r2 * t2.cos(),
                    r1 * t1.sin(),
                    r1 * t1.cos(),
                    r2 * t2.sin(),
                );
                Rotation::from_unit_unchecked(q.canonical())
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // The first outputs for seed 0 of the reference implementation (Vigna's splitmix64.c).
        let mut g = SplitMix64::new(0);
        assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(g.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(g.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn next_f64_is_top_53_bits() {
        let mut a = SplitMix64::new(42);
        let mut b = SplitMix64::new(42);
        let u = a.next_f64();
        assert_eq!(u, (b.next_u64() >> 11) as f64 / 9_007_199_254_740_992.0);
        assert!((0.0..1.0).contains(&u));
    }

    #[test]
    fn random_is_reproducible_unit_and_canonical() {
        let a = Rotation::random(7, 100);
        assert_eq!(a, Rotation::random(7, 100));
        assert_ne!(a, Rotation::random(8, 100));
        assert_eq!(Rotation::random(7, 3), a[..3]);
        assert!(Rotation::random(7, 0).is_empty());
        for r in a {
            let q = r.quaternion();
            let n = (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
            assert!((n - 1.0).abs() < 4.0 * f64::EPSILON);
            assert_eq!(q, q.canonical());
        }
    }

    #[test]
    fn random_first_draw_by_hand() {
        let mut g = SplitMix64::new(123);
        let (u1, u2, u3) = (g.next_f64(), g.next_f64(), g.next_f64());
        let tau = std::f64::consts::TAU;
        let w = u1.sqrt() * (tau * u3).cos();
        let x = (1.0 - u1).sqrt() * (tau * u2).sin();
        let y = (1.0 - u1).sqrt() * (tau * u2).cos();
        let z = u1.sqrt() * (tau * u3).sin();
        let want = Quaternion::from_wxyz(w, x, y, z).canonical();
        assert_eq!(Rotation::random(123, 1)[0].quaternion(), want);
    }
}
