//! What the DP of Algorithm 1 may maximise besides Σ SE: a value per slot
//! and cell, ordered and added (docs/model.md §3, "Objectives for QoS").
//! A leaf module, so that the engine ([`crate::reward`]) and its callers
//! share the values without using each other.

use std::cmp::Ordering;

/// A value one slot contributes to a trajectory's objective, and the sum of
/// such values: what [`crate::best_cells_by`] maximises.
///
/// The DP is exact for any type whose [`SlotValue::then`] is monotone in
/// `rest` under [`SlotValue::compare`] (a ≤ b implies r.then(a) ≤ r.then(b)):
/// the value to go of a slot-cell is then its slot's value followed by the
/// best value to go of the next slot, and no trajectory does better
/// (docs/model.md §3, "Objectives for QoS"). `f64` and [`Shortfall`] are.
pub trait SlotValue: Copy {
    /// This slot's value followed by the value of the slots after it: the
    /// objective of a trajectory is `v1.then(v2.then(… .then(vN)))`.
    fn then(self, rest: Self) -> Self;

    /// A total order; [`Ordering::Greater`] is better.
    fn compare(&self, other: &Self) -> Ordering;

    /// The float that makes this value unusable (NaN or infinite), if any:
    /// the planner refuses such a value rather than order it.
    fn non_finite(&self) -> Option<f64>;
}

/// Σ of a reward: larger is better. NaN and ±∞ are refused, so the order
/// is total (−0 and +0 compare equal, as in the Σ SE planner).
impl SlotValue for f64 {
    #[inline]
    fn then(self, rest: Self) -> Self {
        self + rest
    }

    #[inline]
    fn compare(&self, other: &Self) -> Ordering {
        // Never NaN: every value read was finite, and a sum of finite values
        // overflows at worst to one infinity, never to NaN.
        self.partial_cmp(other).unwrap_or(Ordering::Equal)
    }

    #[inline]
    fn non_finite(&self) -> Option<f64> {
        (!self.is_finite()).then_some(*self)
    }
}

/// `dp-outage`'s value: how many slots are short (the predicted rate below
/// the requirement) and the Σ SE, ordered lexicographically: fewer short
/// slots first, then the larger Σ SE (docs/model.md §3, "Objectives for
/// QoS"). A pair, not a weighted sum, so no SE gain ever buys a short slot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shortfall {
    /// Slots whose predicted rate is below the requirement.
    pub short: usize,
    /// Σ SE over the slots, summed from the last slot to the first.
    pub se: f64,
}

impl Shortfall {
    /// One slot's value: short or not, and its SE.
    pub fn slot(short: bool, se: f64) -> Self {
        Self {
            short: usize::from(short),
            se,
        }
    }
}

impl SlotValue for Shortfall {
    #[inline]
    fn then(self, rest: Self) -> Self {
        Self {
            // At most N, which the slot-cell limit keeps far below usize::MAX.
            short: self.short.saturating_add(rest.short),
            se: self.se + rest.se,
        }
    }

    #[inline]
    fn compare(&self, other: &Self) -> Ordering {
        other
            .short
            .cmp(&self.short)
            .then_with(|| self.se.compare(&other.se))
    }

    #[inline]
    fn non_finite(&self) -> Option<f64> {
        self.se.non_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fewer_short_slots_beat_any_se() {
        let one_short = Shortfall {
            short: 1,
            se: 1e300,
        };
        let none_short = Shortfall {
            short: 0,
            se: -1e300,
        };
        assert_eq!(none_short.compare(&one_short), Ordering::Greater);
        assert_eq!(one_short.compare(&none_short), Ordering::Less);
        let more_se = Shortfall { short: 1, se: 2.0 };
        assert_eq!(
            more_se.compare(&Shortfall { short: 1, se: 1.0 }),
            Ordering::Greater
        );
        assert_eq!(more_se.compare(&more_se), Ordering::Equal);
    }

    #[test]
    fn then_adds_both_parts() {
        let v = Shortfall::slot(true, 1.5).then(Shortfall::slot(false, 2.0));
        assert_eq!(v, Shortfall { short: 1, se: 3.5 });
    }

    #[test]
    fn non_finite_values_are_named() {
        assert_eq!(1.0f64.non_finite(), None);
        assert!(f64::NAN.non_finite().is_some_and(f64::is_nan));
        assert_eq!(f64::NEG_INFINITY.non_finite(), Some(f64::NEG_INFINITY));
        assert_eq!(
            Shortfall::slot(false, f64::INFINITY).non_finite(),
            Some(f64::INFINITY)
        );
        assert_eq!(Shortfall::slot(true, 0.0).non_finite(), None);
    }
}
