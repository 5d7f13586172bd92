//! `nav_core::Conflicts` against the real reservation table: the slot runs
//! it finds from safe intervals are what one `is_blocked` query per slot
//! window says.

use proptest::prelude::*;
use qosnav_fixtures::scene::scenes;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// The runs cover the slots in order, alternate in kind, and say of
    /// every slot what one query over its window says (for a plan ending at
    /// the last slot asked about, or going on); the first final slot is the
    /// first slot from which nobody holds the cell for ever.
    #[test]
    fn slot_runs_are_the_windows_one_by_one(
        scene in scenes(5),
        lo in 1usize..6,
        len in 0usize..30,
        open in any::<bool>(),
    ) {
        let conflicts = scene.conflicts();
        let hi = lo + len;
        let slots = if open { usize::MAX } else { hi };
        let g = scene.geometry();
        for c in (0..g.len()).map(|k| g.cell(k)) {
            let mut runs = Vec::new();
            conflicts.slot_runs(c, lo, hi, slots, &mut |a, b, free| runs.push((a, b, free)));
            let mut next = lo;
            for (k, &(a, b, free)) in runs.iter().enumerate() {
                prop_assert_eq!(a, next);
                prop_assert!(a <= b);
                if k > 0 {
                    prop_assert_ne!(runs[k - 1].2, free, "{:?}", runs);
                }
                for n in a..=b {
                    prop_assert_eq!(scene.is_free(c, n, slots), free, "{:?} slot {}", c, n);
                }
                next = b + 1;
            }
            prop_assert_eq!(next, hi + 1);
            let first = (lo..=hi).find(|&n| scene.is_free(c, n, n));
            prop_assert_eq!(conflicts.first_final_slot(c, lo, hi), first);
        }
    }
}
