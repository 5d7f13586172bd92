//! The layouts of the multi-layout fleet study (docs/results.md, "Fleets:
//! several layouts"): each a scenario file of the workspace and the fleet
//! sizes it is run at by default.

/// One layout of the study.
#[derive(Debug, PartialEq, Eq)]
pub struct StudyLayout {
    /// Its name on the command line and its folder of outputs.
    pub name: &'static str,
    /// The scenario file, relative to the workspace root.
    pub file: &'static str,
    /// The fleet sizes it runs at unless `--sizes` says otherwise. Priority
    /// coordination needs more transport points than AGVs (docs/model.md §5,
    /// "Priority coordination"), so each list stops below the file's points.
    pub sizes: &'static [usize],
    /// The trials per size unless `--trials` says otherwise: 4 on the
    /// warehouse, whose big fleets under reservations take most of the
    /// study's time; 16 on the small halls, whose trials cost a tenth to a
    /// hundredth as much and whose few AGVs finish few tasks, so that their
    /// paired intervals of the SE gain are about half as wide (√(16/4)).
    pub trials: u64,
}

/// The trials per size of the small halls (see [`StudyLayout::trials`]).
const SMALL_HALL_TRIALS: u64 = 16;

/// Every layout, in the order of the study and of its summary.
pub const LAYOUTS: [StudyLayout; 6] = [
    // 126 transport points: 125 AGVs is the most priority coordination holds.
    StudyLayout {
        name: "warehouse",
        file: "scenarios/warehouse.json",
        sizes: &[3, 10, 30, 60, 100, 125],
        trials: super::DEFAULT_TRIALS,
    },
    StudyLayout {
        name: "paper-aisles",
        file: "scenarios/paper-aisles.json",
        sizes: &[3, 10, 30],
        trials: SMALL_HALL_TRIALS,
    },
    StudyLayout {
        name: "ros-hall",
        file: "scenarios/ros-hall-fleet.json",
        sizes: &[3, 5, 10],
        trials: SMALL_HALL_TRIALS,
    },
    StudyLayout {
        name: "single-lane-loop",
        file: "scenarios/single-lane-loop.json",
        sizes: &[3, 5, 8],
        trials: SMALL_HALL_TRIALS,
    },
    // Nav2's own maps as nav2_bringup ships them (scenarios/maps/README.md).
    StudyLayout {
        name: "nav2-warehouse",
        file: "scenarios/nav2-warehouse.json",
        sizes: &[3, 8, 15],
        trials: SMALL_HALL_TRIALS,
    },
    StudyLayout {
        name: "nav2-depot",
        file: "scenarios/nav2-depot.json",
        sizes: &[3, 5, 8],
        trials: SMALL_HALL_TRIALS,
    },
];

/// `--layouts`' parser: a name of [`LAYOUTS`]; any other is clap's one-line
/// error, naming the flag and the names there are.
pub fn parse(name: &str) -> Result<&'static StudyLayout, String> {
    LAYOUTS.iter().find(|l| l.name == name).ok_or_else(|| {
        let names: Vec<&str> = LAYOUTS.iter().map(|l| l.name).collect();
        format!("no layout `{name}` (one of {})", names.join(", "))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// Every layout's file is a scenario of the workspace whose transport
    /// points outnumber its largest default fleet, as priority coordination
    /// needs.
    #[test]
    fn every_layout_holds_its_sizes() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let mut names: Vec<&str> = LAYOUTS.iter().map(|l| l.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), LAYOUTS.len(), "names are distinct");
        for layout in &LAYOUTS {
            let scenario = qosnav::Scenario::load(&root.join(layout.file))
                .unwrap_or_else(|e| panic!("{}: {e}", layout.name));
            let largest = layout.sizes.iter().max().copied().unwrap_or(0);
            assert!(
                scenario.transport_points.len() > largest,
                "{}: {} points for {largest} AGVs",
                layout.name,
                scenario.transport_points.len()
            );
            assert!(
                layout.sizes.windows(2).all(|w| w[0] < w[1]),
                "{}",
                layout.name
            );
        }
    }
}
