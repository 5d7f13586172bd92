use std::cmp::Ordering;

/// The exact length of an 8-connected path, in cells: `straight + diagonal·√2`.
///
/// Path lengths are kept as this pair rather than as a float because √2 is
/// irrational: two lengths are equal exactly when both counts are equal, and
/// [`Ord`] compares the real numbers they stand for without rounding. Integer
/// weights such as 10/14 would rank some paths wrongly (14/10 is not √2), and
/// float sums would depend on the order of the additions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct PathLength {
    /// Moves along an axis, each one cell step Δ long.
    pub straight: u32,
    /// Diagonal moves, each √2·Δ long.
    pub diagonal: u32,
}

impl PathLength {
    /// The length of no move at all.
    pub const ZERO: PathLength = PathLength {
        straight: 0,
        diagonal: 0,
    };
    /// One move along an axis.
    pub const STRAIGHT: PathLength = PathLength {
        straight: 1,
        diagonal: 0,
    };
    /// One diagonal move.
    pub const DIAGONAL: PathLength = PathLength {
        straight: 0,
        diagonal: 1,
    };

    /// The octile distance between two cells: the exact length of the
    /// shortest 8-connected path when nothing is in the way, `|dx - dy|`
    /// straight moves and `min(dx, dy)` diagonal ones.
    pub fn octile(di: u32, dj: u32) -> PathLength {
        PathLength {
            straight: di.abs_diff(dj),
            diagonal: di.min(dj),
        }
    }

    /// The number of moves: a path of this length visits `moves() + 1` cells.
    pub fn moves(self) -> u32 {
        self.straight + self.diagonal
    }

    /// The length in cells as a float (for output only; compare with [`Ord`]).
    pub fn cells_f64(self) -> f64 {
        f64::from(self.straight) + f64::from(self.diagonal) * std::f64::consts::SQRT_2
    }

    /// The length in metres on a lattice of step `step_m`.
    pub fn metres(self, step_m: f64) -> f64 {
        self.cells_f64() * step_m
    }
}

impl std::ops::Add for PathLength {
    type Output = PathLength;
    fn add(self, rhs: PathLength) -> PathLength {
        PathLength {
            straight: self.straight + rhs.straight,
            diagonal: self.diagonal + rhs.diagonal,
        }
    }
}

impl PathLength {
    /// The exact comparison of `a1 + b1·√2` with `a2 + b2·√2`: `x = a1 - a2`
    /// against `y·√2` where `y = b2 - b1`, by signs and then by squares (`x²`
    /// against `2·y²`), all in integers.
    fn exact_cmp(&self, other: &Self) -> Ordering {
        let x = i128::from(self.straight) - i128::from(other.straight);
        let y = i128::from(other.diagonal) - i128::from(self.diagonal);
        match (x.signum(), y.signum()) {
            (0, 0) => Ordering::Equal,
            // x and y·√2 on opposite sides of zero (or one of them zero).
            (sx, sy) if sx <= 0 && sy >= 0 => Ordering::Less,
            (sx, sy) if sx >= 0 && sy <= 0 => Ordering::Greater,
            // Same sign: the larger magnitude wins; never equal since √2 is irrational.
            (1, 1) => (x * x).cmp(&(2 * y * y)),
            _ => (2 * y * y).cmp(&(x * x)),
        }
    }
}

/// A length with its float value computed once, exact on any lattice: the
/// float decides when the two values are clearly apart, the integers when not.
/// The open list of A* on lattices too large for [`fixed_key`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Keyed {
    value: f64,
    length: PathLength,
}

impl From<PathLength> for Keyed {
    fn from(length: PathLength) -> Self {
        Keyed {
            value: length.cells_f64(),
            length,
        }
    }
}

impl Keyed {
    /// The order of the real lengths.
    pub(crate) fn order(&self, other: &Keyed) -> Ordering {
        // Equal lengths are the common case in A*'s open list (many cells
        // share one f on a lattice): settle them first.
        if self.length == other.length {
            return Ordering::Equal;
        }
        let (a, b) = (self.value, other.value);
        // Each value is within 1.5 ulp of the real number it stands for, so
        // 4·ε of the larger is a safe margin.
        let margin = 4.0 * f64::EPSILON * a.max(b);
        if a < b - margin {
            Ordering::Less
        } else if a > b + margin {
            Ordering::Greater
        } else {
            self.length.exact_cmp(&other.length)
        }
    }
}

/// The largest move counts (straight, and diagonal) for which [`fixed_key`]
/// orders lengths exactly and stays below 2⁴⁸.
pub(crate) const FIXED_EXACT_MOVES: u32 = 1 << 22;

/// Bits of a [`fixed_key`].
pub(crate) const FIXED_KEY_BITS: u32 = 48;

/// The length in units of 2⁻²⁴ cells, truncated: a 48-bit integer whose order
/// is that of the real lengths, for lengths of at most [`FIXED_EXACT_MOVES`]
/// straight and as many diagonal moves. A* packs two of these and a cell
/// index into one `u128`, which orders as fast as an integer can.
///
/// Two such lengths that differ, differ by `|x - y·√2| = |x² - 2y²| / (|x| +
/// |y|·√2) >= 1 / (2.42·2²²) ≈ 2⁻²³·³` with integers |x|, |y| <= 2²², while
/// each float is within 1.5 ulp (< 2⁻²⁸) of its value: the scaled floats lie
/// more than 1.5 units apart, so their truncations differ and keep the order.
/// Equal lengths give equal floats (the same operations on the same
/// integers). The largest value, 2²²·(1 + √2)·2²⁴ < 2⁴⁸, fits the bits.
pub(crate) fn fixed_key(length: PathLength) -> u64 {
    // The scaling by a power of two is exact; the cast truncates.
    (length.cells_f64() * (1u64 << 24) as f64) as u64
}

/// Whether the floats of two lengths of at most [`FIXED_EXACT_MOVES`] moves
/// each order them exactly (`new < old`); the same argument as for
/// [`fixed_key`], with the unscaled floats more than 2⁻²⁴ apart.
pub(crate) fn float_shorter(new: PathLength, old: PathLength) -> bool {
    new.cells_f64() < old.cells_f64()
}

impl Ord for PathLength {
    /// The order of the real numbers `straight + diagonal·√2`, exactly.
    ///
    /// The float values decide when they are apart by more than their
    /// rounding error; only near-ties take the integer route, which is
    /// several times slower.
    fn cmp(&self, other: &Self) -> Ordering {
        Keyed::from(*self).order(&Keyed::from(*other))
    }
}

impl PartialOrd for PathLength {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn len(straight: u32, diagonal: u32) -> PathLength {
        PathLength { straight, diagonal }
    }

    #[test]
    fn compares_close_pairs_exactly() {
        // 7 vs 5·√2 = 7.07...: in 10/14 weights these are 70 vs 70, a tie.
        assert!(len(7, 0) < len(0, 5));
        assert!(len(3, 2) == len(3, 2));
        assert!(len(2, 3) > len(3, 2));
        // The convergents p/q of √2 (Pell numbers) are the hardest cases: p and
        // q·√2 differ by less than 1/(2q), and they alternate in sign.
        let convergents = [
            (3, 2),
            (7, 5),
            (17, 12),
            (41, 29),
            (99, 70),
            (239, 169),
            (577, 408),
            (1393, 985),
            (3363, 2378),
            (8119, 5741),
            (19601, 13860),
        ];
        for (k, &(p, q)) in convergents.iter().enumerate() {
            let straight_is_shorter = k % 2 == 1;
            assert_eq!(len(p, 0) < len(0, q), straight_is_shorter, "{p} vs {q}·√2");
            assert_eq!(len(p + 5, 3) < len(5, q + 3), straight_is_shorter);
            assert_eq!(len(p, 0).exact_cmp(&len(0, q)), len(p, 0).cmp(&len(0, q)));
        }
    }

    #[test]
    fn fixed_keys_are_exact_up_to_their_bound() {
        // Pell convergents up to the bound, the closest pairs there are; each
        // also shifted by large counts, where the floats have least room.
        let mut pell = vec![(1u32, 1u32)];
        while let Some(&(p, q)) = pell.last() {
            let next = (p + 2 * q, p + q);
            if next.0 > FIXED_EXACT_MOVES {
                break;
            }
            pell.push(next);
        }
        assert!(pell.len() > 15);
        for &(p, q) in &pell {
            for shift in [0, FIXED_EXACT_MOVES - p] {
                let (a, b) = (len(p + shift, shift), len(shift, q + shift));
                let fixed = fixed_key(a).cmp(&fixed_key(b));
                assert_eq!(fixed, a.exact_cmp(&b), "{p} vs {q}·√2 shifted by {shift}");
                assert_ne!(fixed, Ordering::Equal);
                assert_eq!(float_shorter(a, b), fixed == Ordering::Less);
            }
        }
        let longest = len(FIXED_EXACT_MOVES, FIXED_EXACT_MOVES);
        assert!(fixed_key(longest) < 1 << FIXED_KEY_BITS);
    }

    proptest! {
        #[test]
        fn order_agrees_with_the_real_numbers(a1 in 0u32..10_000, b1 in 0u32..10_000,
                                             a2 in 0u32..10_000, b2 in 0u32..10_000) {
            let (p, q) = (len(a1, b1), len(a2, b2));
            // Distinct lengths below 2·10⁴ differ by more than 1e-5 (|x - y·√2| >
            // 1/(3y) for integers), far above the rounding of cells_f64, so the
            // float order is the true one.
            let gap = p.cells_f64() - q.cells_f64();
            if (a1, b1) == (a2, b2) {
                prop_assert_eq!(p.cmp(&q), Ordering::Equal);
            } else {
                prop_assert!(gap.abs() > 1e-6);
                prop_assert_eq!(p.cmp(&q), gap.partial_cmp(&0.0).unwrap());
            }
            prop_assert_eq!(p.cmp(&q), q.cmp(&p).reverse());
            prop_assert_eq!(p.cmp(&q), p.exact_cmp(&q));
            prop_assert_eq!(fixed_key(p).cmp(&fixed_key(q)), p.exact_cmp(&q));
        }
    }
}
