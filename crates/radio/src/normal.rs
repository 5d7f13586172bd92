//! Standard normal draws, bit-reproducible given the generator's stream.
//!
//! Marsaglia's polar method: exact in distribution, and its only
//! transcendental call is one `ln` per pair, so the draws depend on nothing
//! but the 64-bit words of the generator and that one libm function (no
//! tables, no optional-feature switch between math back-ends).

use rand_core::Rng;

/// A uniform draw on [-1, 1) with 2^-52 resolution: the top 53 bits of a word,
/// which an f64 holds exactly.
#[inline]
fn symmetric_unit(word: u64) -> f64 {
    const SCALE: f64 = 1.0 / (1u64 << 52) as f64;
    (word >> 11) as f64 * SCALE - 1.0
}

/// Two independent standard normal draws.
#[inline]
pub fn normal_pair<R: Rng + ?Sized>(rng: &mut R) -> (f64, f64) {
    loop {
        let u = symmetric_unit(rng.next_u64());
        let v = symmetric_unit(rng.next_u64());
        let s = u * u + v * v;
        // Accept the point if it is inside the unit disc (probability π/4);
        // s = 0 would divide by zero.
        if s < 1.0 && s > 0.0 {
            let scale = (-2.0 * s.ln() / s).sqrt();
            return (u * scale, v * scale);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn unit_draws_span_the_interval() {
        assert_eq!(symmetric_unit(0), -1.0);
        assert_eq!(symmetric_unit(1 << 63), 0.0);
        let top = symmetric_unit(u64::MAX);
        assert!(top < 1.0 && 1.0 - top <= 2.0 * f64::EPSILON);
    }

    /// Moments and two tail probabilities over 2^20 draws. Each bound is at
    /// least 5 standard errors of its estimator: mean (SE 1/√n = 0.001),
    /// variance (SE √(2/n) = 0.0014), fourth moment (SE √(96/n) = 0.0096),
    /// P(X < 1) = 0.841345 (SE 0.00036), P(X < -2) = 0.022750 (SE 0.00015).
    #[test]
    fn polar_draws_are_standard_normal() {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let n = 1usize << 20;
        let (mut m1, mut m2, mut m4, mut below1, mut below_m2) = (0.0, 0.0, 0.0, 0usize, 0usize);
        for _ in 0..n / 2 {
            let (a, b) = normal_pair(&mut rng);
            for x in [a, b] {
                m1 += x;
                m2 += x * x;
                m4 += x * x * x * x;
                below1 += usize::from(x < 1.0);
                below_m2 += usize::from(x < -2.0);
            }
        }
        let nf = n as f64;
        assert!((m1 / nf).abs() < 0.005, "mean {}", m1 / nf);
        assert!((m2 / nf - 1.0).abs() < 0.007, "variance {}", m2 / nf);
        assert!((m4 / nf - 3.0).abs() < 0.05, "fourth moment {}", m4 / nf);
        assert!((below1 as f64 / nf - 0.841_345).abs() < 0.002);
        assert!((below_m2 as f64 / nf - 0.022_750).abs() < 0.000_8);
    }

    #[test]
    fn the_two_draws_of_a_pair_are_uncorrelated() {
        // SE of the correlation of n independent pairs is 1/√n = 0.0014.
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        let n = 1 << 19;
        let sum: f64 = (0..n)
            .map(|_| {
                let (a, b) = normal_pair(&mut rng);
                a * b
            })
            .sum();
        assert!((sum / f64::from(n)).abs() < 0.007);
    }
}
