//! The random draws of a trial: start points and destination sequences.

use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// A uniform integer in `0..n` (n > 0) without modulo bias: Lemire's
/// multiply-and-reject method, which rejects at most (2^64 mod n) of the 2^64
/// raw values and so is exact for every n.
pub(crate) fn uniform_below(rng: &mut impl Rng, n: u64) -> u64 {
    debug_assert!(n > 0);
    let mut m = u128::from(rng.next_u64()) * u128::from(n);
    if (m as u64) < n {
        let threshold = n.wrapping_neg() % n;
        while (m as u64) < threshold {
            m = u128::from(rng.next_u64()) * u128::from(n);
        }
    }
    (m >> 64) as u64
}

/// `count` distinct indices in `0..points`, each ordered selection equally
/// likely: the first `count` steps of a Fisher-Yates shuffle.
pub(crate) fn distinct_starts(seed: u64, count: usize, points: usize) -> Vec<usize> {
    debug_assert!(count <= points);
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut order: Vec<usize> = (0..points).collect();
    for k in 0..count {
        let pick = k + uniform_below(&mut rng, (points - k) as u64) as usize;
        order.swap(k, pick);
    }
    order.truncate(count);
    order
}

/// One AGV's destination sequence, from its own stream so that it depends on
/// neither the method nor the other AGVs' timing.
#[derive(Debug, Clone)]
pub(crate) struct Destinations {
    rng: Pcg64Mcg,
    points: usize,
}

impl Destinations {
    pub(crate) fn new(seed: u64, points: usize) -> Self {
        debug_assert!(points >= 2);
        Self {
            rng: Pcg64Mcg::seed_from_u64(seed),
            points,
        }
    }

    /// A transport point drawn uniformly from all but `previous`.
    pub(crate) fn next(&mut self, previous: usize) -> usize {
        let r = uniform_below(&mut self.rng, (self.points - 1) as u64) as usize;
        // Skipping over `previous` maps 0..n-1 one-to-one onto the others.
        if r >= previous { r + 1 } else { r }
    }

    /// A transport point drawn uniformly from those other than `previous`
    /// that `free` accepts, with one draw from the stream; [`Self::next`]
    /// when it accepts none of them.
    pub(crate) fn next_free(&mut self, previous: usize, free: impl Fn(usize) -> bool) -> usize {
        let accepted = |&d: &usize| d != previous && free(d);
        let count = (0..self.points).filter(accepted).count();
        if count == 0 {
            return self.next(previous);
        }
        let r = uniform_below(&mut self.rng, count as u64) as usize;
        // `count` > r points are accepted, so the r-th exists.
        (0..self.points).filter(accepted).nth(r).unwrap_or(previous)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Pearson's statistic of observed counts against equal expectations.
    fn chi_square(counts: &[u64]) -> f64 {
        let total: u64 = counts.iter().sum();
        let expected = total as f64 / counts.len() as f64;
        counts
            .iter()
            .map(|&c| (c as f64 - expected).powi(2) / expected)
            .sum()
    }

    #[test]
    fn destinations_are_uniform_over_the_others() {
        // 7 other points, 6 degrees of freedom: P(chi2 > 35) is about 4e-6.
        let mut d = Destinations::new(42, 8);
        let mut counts = [0u64; 8];
        for _ in 0..140_000 {
            counts[d.next(3)] += 1;
        }
        assert_eq!(counts[3], 0);
        let others: Vec<u64> = counts
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != 3)
            .map(|(_, &c)| c)
            .collect();
        let chi2 = chi_square(&others);
        assert!(chi2 < 35.0, "chi2 = {chi2}, counts {counts:?}");
    }

    #[test]
    fn free_destinations_are_uniform_over_the_free_others() {
        // Points 1, 4 and 6 are taken and 3 is the previous one: the draw is
        // uniform over the 4 others (3 degrees of freedom: P(chi2 > 28) is
        // about 4e-6) and never a taken point. A draw that skipped a taken
        // point to its neighbour (as `next` skips `previous`) would give
        // points 2, 5 and 7 twice the weight of 0 and fail at once.
        let taken = [1, 4, 6];
        let mut d = Destinations::new(42, 8);
        let mut counts = [0u64; 8];
        for _ in 0..80_000 {
            counts[d.next_free(3, |p| !taken.contains(&p))] += 1;
        }
        for p in taken.into_iter().chain([3]) {
            assert_eq!(counts[p], 0, "{counts:?}");
        }
        let free: Vec<u64> = [0, 2, 5, 7].iter().map(|&p| counts[p]).collect();
        let chi2 = chi_square(&free);
        assert!(chi2 < 28.0, "chi2 = {chi2}, counts {counts:?}");
        // With every other point taken the draw is the plain one.
        let (mut a, mut b) = (Destinations::new(5, 8), Destinations::new(5, 8));
        for _ in 0..100 {
            assert_eq!(a.next_free(2, |_| false), b.next(2));
        }
    }

    #[test]
    fn uniform_below_is_unbiased_for_a_large_modulus() {
        // n = 3·2^62 would give the low third of the range twice the weight of
        // the rest under a plain modulo: that bias is 1/3 of the mass, so three
        // equal bins of 30 000 draws show it at once.
        let n = 3u64 << 62;
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let mut bins = [0u64; 3];
        for _ in 0..30_000 {
            bins[(uniform_below(&mut rng, n) / (1u64 << 62)) as usize] += 1;
        }
        // 2 degrees of freedom: P(chi2 > 25) is about 4e-6.
        let chi2 = chi_square(&bins);
        assert!(chi2 < 25.0, "chi2 = {chi2}, bins {bins:?}");
    }

    #[test]
    fn starts_are_uniform_ordered_selections() {
        // 4 points, 2 AGVs: 12 ordered pairs, 11 degrees of freedom;
        // P(chi2 > 45) is about 5e-6.
        let mut counts = [0u64; 16];
        for seed in 0..60_000u64 {
            let s = distinct_starts(nav_core::seed::mix64(seed), 2, 4);
            assert_ne!(s[0], s[1]);
            counts[s[0] * 4 + s[1]] += 1;
        }
        let pairs: Vec<u64> = (0..16)
            .filter(|k| k / 4 != k % 4)
            .map(|k| counts[k])
            .collect();
        let chi2 = chi_square(&pairs);
        assert!(chi2 < 45.0, "chi2 = {chi2}, counts {pairs:?}");
    }

    proptest! {
        #[test]
        fn draws_stay_in_range(seed in any::<u64>(), n in 1u64..1000, points in 2usize..20, prev in 0usize..20) {
            let mut rng = Pcg64Mcg::seed_from_u64(seed);
            prop_assert!(uniform_below(&mut rng, n) < n);
            let prev = prev % points;
            let mut d = Destinations::new(seed, points);
            for _ in 0..10 {
                let next = d.next(prev);
                prop_assert!(next < points && next != prev);
            }
            let starts = distinct_starts(seed, points.min(5), points);
            let mut sorted = starts.clone();
            sorted.sort_unstable();
            sorted.dedup();
            prop_assert_eq!(sorted.len(), starts.len());
        }
    }
}
