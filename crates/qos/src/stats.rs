//! The statistics a QoS summary reports (docs/model.md §5, "QoS").

/// The nearest-rank `q`-quantile of `values`: the value at rank ceil(q·n)
/// (at least 1) of the values sorted by `f64::total_cmp`; `None` for none.
/// The 5th percentile of ITU-R M.2410's user rates is `q = 0.05`.
///
/// Sorts `values` in place.
pub fn nearest_rank(values: &mut [f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_unstable_by(f64::total_cmp);
    Some(values[rank(values.len() as u64, q) as usize - 1])
}

/// The nearest rank ceil(q·n) of `n` ≥ 1 values, in 1..=n: the rank
/// [`nearest_rank`] takes.
pub fn rank(n: u64, q: f64) -> u64 {
    // ceil(q·n) in exact integer arithmetic for q = k/100 would need q as a
    // fraction; q·n is exact enough below 2^52 samples, and a product within
    // 1e-9 of an integer counts as that integer.
    let x = q * n as f64;
    let rank = if (x - x.round()).abs() <= 1e-9 * x.max(1.0) {
        x.round()
    } else {
        x.ceil()
    };
    (rank as u64).clamp(1, n.max(1))
}

/// Jain's fairness index of `x`, (Σx)² / (n·Σx²): 1 when all are equal,
/// 1/n when one has everything; `None` for no values or all zero.
pub fn jain(x: &[f64]) -> Option<f64> {
    let (sum, squares) = x.iter().fold((0.0, 0.0), |(s, q), v| (s + v, q + v * v));
    (squares > 0.0).then(|| sum * sum / (x.len() as f64 * squares))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_takes_the_value_at_rank_ceil_q_n() {
        let mut v: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        assert_eq!(nearest_rank(&mut v, 0.05), Some(5.0));
        let mut v: Vec<f64> = (1..=101).map(f64::from).collect();
        // ceil(5.05) = 6.
        assert_eq!(nearest_rank(&mut v, 0.05), Some(6.0));
        let mut v = vec![3.0, 1.0];
        assert_eq!(nearest_rank(&mut v, 0.05), Some(1.0));
        assert_eq!(nearest_rank(&mut [], 0.05), None);
        // 0.07 · 100 is 7.000000000000001 in f64: rank 7, not 8.
        let mut v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(nearest_rank(&mut v, 0.07), Some(7.0));
    }

    #[test]
    fn jain_s_index_runs_from_one_over_n_to_one() {
        assert_eq!(jain(&[2.0, 2.0, 2.0]), Some(1.0));
        assert_eq!(jain(&[0.0, 0.0, 6.0, 0.0]), Some(0.25));
        assert_eq!(jain(&[1.0, 3.0]), Some(16.0 / 20.0));
        assert_eq!(jain(&[]), None);
        assert_eq!(jain(&[0.0]), None);
    }
}
