//! A method is data: a name, the global planner, the local planner and how the
//! fleet is coordinated. Adding a planner means one variant of [`GlobalKind`]
//! (or [`LocalKind`]) and its line in [`crate::World`]; adding a method means
//! one entry in [`Method::ALL`]. Nothing else names them.

use scenario::Scenario;

/// The global planners a method can name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GlobalKind {
    /// The SE-maximising DP (the paper's Algorithm 1).
    Dp,
    /// The shortest-path A* (the paper's benchmark).
    Astar,
}

impl GlobalKind {
    pub const ALL: [GlobalKind; 2] = [GlobalKind::Dp, GlobalKind::Astar];

    /// The name `qosnav plan --planner` takes.
    pub fn name(self) -> &'static str {
        match self {
            GlobalKind::Dp => "dp",
            GlobalKind::Astar => "astar",
        }
    }

    pub fn by_name(name: &str) -> Option<GlobalKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// The local planners a method can name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LocalKind {
    /// The Dynamic Window Approach of eqs. (9)-(12).
    Dwa,
}

/// How the AGVs of a fleet take each other into account.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Coordination {
    /// The paper's: every AGV plans alone, the local planner's dyob term
    /// keeps them apart.
    #[default]
    None,
    /// Space-time reservations: every plan is made against the plans made
    /// before it, and the DWA's safety filter is on unless the scenario says
    /// otherwise (docs/model.md §5, "Coordinated fleets").
    Reservations,
}

impl Coordination {
    /// Every mode, the paper's first.
    pub const ALL: [Coordination; 2] = [Coordination::None, Coordination::Reservations];

    pub fn name(self) -> &'static str {
        match self {
            Coordination::None => "none",
            Coordination::Reservations => "reservations",
        }
    }

    pub fn by_name(name: &str) -> Option<Coordination> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The names `by_name` knows, for messages.
    pub fn names() -> String {
        Self::ALL.map(|c| c.name()).join(", ")
    }

    /// `--coordination`'s parser, for every binary that takes the flag.
    pub fn parse_flag(s: &str) -> Result<Coordination, String> {
        Self::by_name(s).ok_or_else(|| {
            format!(
                "unknown coordination `{s}`, expected one of: {}",
                Self::names()
            )
        })
    }
}

impl From<scenario::Coordination> for Coordination {
    fn from(c: scenario::Coordination) -> Self {
        match c {
            scenario::Coordination::None => Coordination::None,
            scenario::Coordination::Reservations => Coordination::Reservations,
        }
    }
}

/// What drives the fleet of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Method {
    /// The name outputs use (`--method`, summaries).
    pub name: &'static str,
    /// How figures name it.
    pub label: &'static str,
    pub global: GlobalKind,
    pub local: LocalKind,
    pub coordination: Coordination,
}

impl Method {
    /// DP global planner + DWA (the paper's proposal).
    pub const PROPOSED: Method = Method {
        name: "proposed",
        label: "Proposed (DP + DWA)",
        global: GlobalKind::Dp,
        local: LocalKind::Dwa,
        coordination: Coordination::None,
    };

    /// A* global planner + DWA (the paper's benchmark).
    pub const ASTAR: Method = Method {
        name: "astar",
        label: "A* + DWA",
        global: GlobalKind::Astar,
        local: LocalKind::Dwa,
        coordination: Coordination::None,
    };

    /// Every method, in the order outputs list them: the proposal first, then
    /// the benchmark it is compared with.
    pub const ALL: [Method; 2] = [Method::PROPOSED, Method::ASTAR];

    pub fn by_name(name: &str) -> Option<Method> {
        Self::ALL.into_iter().find(|m| m.name == name)
    }

    /// The same planners under another coordination mode.
    pub fn with_coordination(self, coordination: Coordination) -> Method {
        Method {
            coordination,
            ..self
        }
    }

    /// Scenario fields that only the DP planner reads: A* + DWA runs the same
    /// trials whatever their values (docs/model.md §6, "Sweeps"). Every other
    /// field may change an A* trial (`planning.dp_slot_s` times A*'s plans
    /// too, so it is not here).
    pub const DP_ONLY_FIELDS: [&'static str; 1] = ["planning.slot_slack"];

    /// Whether this method runs bit-identical trials in `a` and `b` (for the
    /// same run options): the scenarios are equal but for their name and,
    /// for a method that does not plan with the DP, [`Method::DP_ONLY_FIELDS`].
    pub fn same_trials(self, a: &Scenario, b: &Scenario) -> bool {
        let mut b = b.clone();
        b.name.clone_from(&a.name);
        if self.global != GlobalKind::Dp {
            b.planning.slot_slack = a.planning.slot_slack;
        }
        *a == b
    }

    /// The names `by_name` knows, for messages.
    pub fn names() -> String {
        Self::ALL.map(|m| m.name).join(", ")
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        for m in Method::ALL {
            assert_eq!(Method::by_name(m.name), Some(m));
        }
        for k in GlobalKind::ALL {
            assert_eq!(GlobalKind::by_name(k.name()), Some(k));
        }
        assert_eq!(Method::by_name("dp"), None);
        assert_eq!(Method::names(), "proposed, astar");
    }

    #[test]
    fn astar_ignores_exactly_the_dp_only_fields() {
        let text = include_str!("../../../scenarios/paper.json");
        let a = Scenario::from_json(text).unwrap();
        let slack = a.with_field(Method::DP_ONLY_FIELDS[0], 2.0.into()).unwrap();
        assert!(Method::ASTAR.same_trials(&a, &slack));
        assert!(!Method::PROPOSED.same_trials(&a, &slack));
        // A* times its plans by the DP's slot too.
        let slot = a.with_field("planning.dp_slot_s", 0.5.into()).unwrap();
        assert!(!Method::ASTAR.same_trials(&a, &slot));
        let fleet = a.with_field("agvs.count", 4.into()).unwrap();
        assert!(!Method::ASTAR.same_trials(&a, &fleet));
        let named = a.with_field("name", "other".into()).unwrap();
        assert!(Method::ASTAR.same_trials(&a, &named) && Method::PROPOSED.same_trials(&a, &named));
    }
}
