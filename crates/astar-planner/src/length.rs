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

/// A key of A*'s open list: a length in a form that orders quickly, and
/// exactly on the lattices it is used for.
pub(crate) trait OpenKey: Copy + From<PathLength> {
    /// The order of the real lengths.
    fn order(&self, other: &Self) -> Ordering;
}

/// A length with its float value computed once, exact on any lattice: the
/// float decides when the two values are clearly apart, the integers when not.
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

impl OpenKey for Keyed {
    fn order(&self, other: &Keyed) -> Ordering {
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

/// The float value alone: exact for lengths of at most [`FLOAT_EXACT_MOVES`]
/// straight and as many diagonal moves.
///
/// Two such lengths that differ, differ by `|x - y·√2| = |x² - 2y²| / (x +
/// y·√2) >= 1 / (x + y·√2)` with integers x, y of at most that size, while
/// each float is within 2·ε of its value; below the bound the rounding is
/// smaller than the gap, so the float order is the real one, and equal
/// lengths give equal floats (the same operations on the same integers).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FloatKey(f64);

/// The largest move counts for which [`FloatKey`] is exact: at 2²³ the gap is
/// at least 1/(2.42·2²³) ≈ 5·10⁻⁸, the two roundings at most 4ε·2.42·2²³ ≈
/// 1.8·10⁻⁸.
pub(crate) const FLOAT_EXACT_MOVES: u32 = 1 << 23;

impl From<PathLength> for FloatKey {
    fn from(length: PathLength) -> Self {
        FloatKey(length.cells_f64())
    }
}

impl OpenKey for FloatKey {
    fn order(&self, other: &FloatKey) -> Ordering {
        self.0.total_cmp(&other.0)
    }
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
    fn float_keys_are_exact_up_to_their_bound() {
        // Pell convergents up to the bound, the closest pairs there are; each
        // also shifted by large counts, where the floats have least room.
        let mut pell = vec![(1u32, 1u32)];
        while let Some(&(p, q)) = pell.last() {
            let next = (p + 2 * q, p + q);
            if next.0 > FLOAT_EXACT_MOVES / 2 {
                break;
            }
            pell.push(next);
        }
        assert!(pell.len() > 15);
        for &(p, q) in &pell {
            for shift in [0, FLOAT_EXACT_MOVES / 2 - p] {
                let (a, b) = (len(p + shift, shift), len(shift, q + shift));
                let float = FloatKey::from(a).order(&FloatKey::from(b));
                assert_eq!(float, a.exact_cmp(&b), "{p} vs {q}·√2 shifted by {shift}");
                assert_ne!(float, Ordering::Equal);
            }
        }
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
            prop_assert_eq!(FloatKey::from(p).order(&FloatKey::from(q)), p.exact_cmp(&q));
        }
    }
}
