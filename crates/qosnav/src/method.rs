//! A method is data: a name, a label and a colour for the outputs, the
//! global planner, the local planner and how the fleet is coordinated.
//! Adding a planner means one variant of [`GlobalKind`] (or [`LocalKind`]),
//! the fields only it reads ([`GlobalKind::own_fields`]) and its line in
//! [`crate::World`]; adding a method means one entry in [`Method::ALL`]. Every
//! output (the experiment, sweeps, fleets, figures, flags) lists the methods
//! from there; nothing else names them.

use clap::ValueEnum;
use clap::builder::PossibleValue;
use scenario::Scenario;

/// The global planners a method can name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GlobalKind {
    /// The SE-maximising DP (the paper's Algorithm 1).
    Dp,
    /// The shortest-path A* (the paper's benchmark).
    Astar,
    /// The DP aimed at the fewest slots below the required rate, then Σ SE
    /// (docs/model.md §3, "Objectives for QoS").
    DpOutage,
    /// The DP aimed at the largest Σ log of the predicted rate.
    DpLoad,
}

impl GlobalKind {
    pub const ALL: [GlobalKind; 4] = [
        GlobalKind::Dp,
        GlobalKind::Astar,
        GlobalKind::DpOutage,
        GlobalKind::DpLoad,
    ];

    /// The name `qosnav plan --planner` takes.
    pub fn name(self) -> &'static str {
        match self {
            GlobalKind::Dp => "dp",
            GlobalKind::Astar => "astar",
            GlobalKind::DpOutage => "dp-outage",
            GlobalKind::DpLoad => "dp-load",
        }
    }

    /// Whether its plans aim at the scenario's `qos` requirement, which it
    /// then needs (docs/model.md §3, "Objectives for QoS").
    pub fn aims_at_qos(self) -> bool {
        matches!(self, GlobalKind::DpOutage | GlobalKind::DpLoad)
    }

    pub fn by_name(name: &str) -> Option<GlobalKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The scenario fields this planner reads and some other planner does
    /// not: a method planning with another kind runs the same trials
    /// whatever their values (docs/model.md §6, "Sweeps"). A field every
    /// planner reads is in no list (`planning.dp_slot_s` times A*'s plans
    /// too).
    pub fn own_fields(self) -> &'static [PlannerField] {
        match self {
            GlobalKind::Dp | GlobalKind::DpOutage | GlobalKind::DpLoad => {
                &[PlannerField::SLOT_SLACK]
            }
            GlobalKind::Astar => &[],
        }
    }

    /// Whether this planner reads `field`, one of some planner's
    /// [`GlobalKind::own_fields`].
    pub fn reads(self, field: &PlannerField) -> bool {
        self.own_fields().iter().any(|f| f.path == field.path)
    }
}

/// A scenario field that only some planners read: its dotted path (as
/// `Scenario::with_field` and `cargo xtask sweep --set` name it) and how its
/// value is carried from one scenario into another.
#[derive(Clone, Copy, Debug)]
pub struct PlannerField {
    pub path: &'static str,
    copy: fn(from: &Scenario, to: &mut Scenario),
}

impl PlannerField {
    /// N = ceil(slack · P): the DP's slots (docs/model.md §3).
    pub const SLOT_SLACK: PlannerField = PlannerField {
        path: "planning.slot_slack",
        copy: |from, to| to.planning.slot_slack = from.planning.slot_slack,
    };
}

// Flags that take a planner, a method or a mode list exactly the names of
// the data (docs/model.md §7): clap's own enum parser, built from `ALL`.
impl ValueEnum for GlobalKind {
    fn value_variants<'a>() -> &'a [Self] {
        &Self::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()))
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
    /// Causal-PIBT on the roadmap of the free cells, each plan the AGV's
    /// preferred route, the safety filter on unless the scenario says
    /// otherwise (docs/model.md §5, "Priority coordination").
    Priority,
}

impl Coordination {
    /// Every mode, the paper's first.
    pub const ALL: [Coordination; 3] = [
        Coordination::None,
        Coordination::Reservations,
        Coordination::Priority,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Coordination::None => "none",
            Coordination::Reservations => "reservations",
            Coordination::Priority => "priority",
        }
    }

    pub fn by_name(name: &str) -> Option<Coordination> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
}

impl ValueEnum for Coordination {
    fn value_variants<'a>() -> &'a [Self] {
        &Self::ALL
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name()))
    }
}

impl From<scenario::Coordination> for Coordination {
    fn from(c: scenario::Coordination) -> Self {
        match c {
            scenario::Coordination::None => Coordination::None,
            scenario::Coordination::Reservations => Coordination::Reservations,
            scenario::Coordination::Priority => Coordination::Priority,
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
    /// Its colour in every figure, sRGB.
    pub colour: [u8; 3],
    pub global: GlobalKind,
    pub local: LocalKind,
    pub coordination: Coordination,
}

impl Method {
    /// DP global planner + DWA (the paper's proposal).
    pub const PROPOSED: Method = Method {
        name: "proposed",
        label: "Proposed (DP + DWA)",
        colour: [214, 39, 40],
        global: GlobalKind::Dp,
        local: LocalKind::Dwa,
        coordination: Coordination::None,
    };

    /// A* global planner + DWA (the paper's benchmark).
    pub const ASTAR: Method = Method {
        name: "astar",
        label: "A* + DWA",
        colour: [31, 119, 180],
        global: GlobalKind::Astar,
        local: LocalKind::Dwa,
        coordination: Coordination::None,
    };

    /// The DP aimed at the fewest short slots, with the DWA
    /// (docs/model.md §5, "QoS").
    pub const DP_OUTAGE: Method = Method {
        name: "dp-outage",
        label: "DP-outage + DWA",
        colour: [44, 160, 44],
        global: GlobalKind::DpOutage,
        local: LocalKind::Dwa,
        coordination: Coordination::None,
    };

    /// The DP aimed at Σ log of the predicted rate, with the DWA.
    pub const DP_LOAD: Method = Method {
        name: "dp-load",
        label: "DP-load + DWA",
        colour: [148, 103, 189],
        global: GlobalKind::DpLoad,
        local: LocalKind::Dwa,
        coordination: Coordination::None,
    };

    /// The paper's methods, in the order its experiment, sweeps and fleet
    /// studies list them: the proposal first (the one a paired comparison
    /// puts against [`Method::BENCHMARK`]), then the others, the benchmark
    /// among them.
    pub const ALL: [Method; 2] = [Method::PROPOSED, Method::ASTAR];

    /// The methods that aim at the scenario's `qos` requirement: `cargo
    /// xtask qos` runs them beside [`Method::ALL`].
    pub const QOS: [Method; 2] = [Method::DP_OUTAGE, Method::DP_LOAD];

    /// Every method `--method` takes: [`Method::ALL`], then [`Method::QOS`].
    pub const SELECTABLE: [Method; 4] = [
        Method::PROPOSED,
        Method::ASTAR,
        Method::DP_OUTAGE,
        Method::DP_LOAD,
    ];

    /// The method every SE gain is measured against, on the same trials
    /// (docs/model.md §6): the paper's A* + DWA.
    pub const BENCHMARK: Method = Method::ASTAR;

    pub fn by_name(name: &str) -> Option<Method> {
        Self::SELECTABLE.into_iter().find(|m| m.name == name)
    }

    /// Whether this is [`Method::BENCHMARK`], under any coordination.
    pub fn is_benchmark(&self) -> bool {
        self.name == Method::BENCHMARK.name
    }

    /// The comparison a study of `methods` reports: the index of the first
    /// method that is not the benchmark and the benchmark's, when both are
    /// among them.
    pub fn pair_in(methods: &[Method]) -> Option<(usize, usize)> {
        let first = methods.iter().position(|m| !m.is_benchmark())?;
        let benchmark = methods.iter().position(Method::is_benchmark)?;
        Some((first, benchmark))
    }

    /// The same planners under another coordination mode.
    pub fn with_coordination(self, coordination: Coordination) -> Method {
        Method {
            coordination,
            ..self
        }
    }

    /// Whether this method runs bit-identical trials in `a` and `b` (for the
    /// same run options): the scenarios are equal but for their name and the
    /// fields only other planners read ([`GlobalKind::own_fields`]).
    pub fn same_trials(self, a: &Scenario, b: &Scenario) -> bool {
        let mut b = b.clone();
        b.name.clone_from(&a.name);
        for field in GlobalKind::ALL.iter().flat_map(|k| k.own_fields()) {
            if !self.global.reads(field) {
                (field.copy)(a, &mut b);
            }
        }
        *a == b
    }

    /// The names `by_name` knows, for messages.
    pub fn names() -> String {
        Self::SELECTABLE.map(|m| m.name).join(", ")
    }
}

impl ValueEnum for Method {
    fn value_variants<'a>() -> &'a [Self] {
        &Self::SELECTABLE
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.name))
    }
}

// The scenario check sizes a run of the experiment by its method count
// (docs/model.md §8); scenario cannot name the methods, so the count is kept
// equal here, at build time.
const _: () = assert!(Method::ALL.len() as u64 == scenario::limits::EXPERIMENT_METHODS);

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        for m in Method::SELECTABLE {
            assert_eq!(Method::by_name(m.name), Some(m));
        }
        // ALL and QOS partition the selectable methods.
        let listed: Vec<Method> = Method::ALL.into_iter().chain(Method::QOS).collect();
        assert_eq!(listed, Method::SELECTABLE);
        assert!(Method::QOS.iter().all(|m| m.global.aims_at_qos()));
        assert!(!Method::ALL.iter().any(|m| m.global.aims_at_qos()));
        for k in GlobalKind::ALL {
            assert_eq!(GlobalKind::by_name(k.name()), Some(k));
        }
        assert_eq!(Method::by_name("dp"), None);
        assert_eq!(Method::names(), "proposed, astar, dp-outage, dp-load");
    }

    #[test]
    fn the_benchmark_is_a_method_and_the_pair_is_found() {
        assert_eq!(Method::ALL.iter().filter(|m| m.is_benchmark()).count(), 1);
        assert_eq!(Method::pair_in(&Method::ALL), Some((0, 1)));
        assert_eq!(Method::pair_in(&[Method::ASTAR]), None);
    }

    #[test]
    fn only_a_kind_that_reads_a_field_owns_it() {
        for k in GlobalKind::ALL {
            for f in k.own_fields() {
                assert!(k.reads(f));
                // Some other planner does not read it, or it would be shared.
                assert!(GlobalKind::ALL.iter().any(|o| !o.reads(f)), "{}", f.path);
            }
        }
    }

    #[test]
    fn astar_ignores_exactly_the_dp_only_fields() {
        let text = include_str!("../../../scenarios/paper.json");
        let a = Scenario::from_json(text).unwrap();
        let [only_dp] = GlobalKind::Dp.own_fields() else {
            panic!("the DP owns exactly the slot slack");
        };
        let slack = a.with_field(only_dp.path, 2.0.into()).unwrap();
        assert!(Method::ASTAR.same_trials(&a, &slack));
        assert!(!Method::PROPOSED.same_trials(&a, &slack));
        // A* times its plans by the DP's slot too.
        let slot = a.with_field("planning.dp_slot_s", 0.5.into()).unwrap();
        assert!(!Method::ASTAR.same_trials(&a, &slot));
        let fleet = a.with_field("agvs.count", 4.into()).unwrap();
        assert!(!Method::ASTAR.same_trials(&a, &fleet));
        let named = a.with_field("name", "other".into()).unwrap();
        assert!(Method::ASTAR.same_trials(&a, &named) && Method::PROPOSED.same_trials(&a, &named));
        assert!(Method::DP_OUTAGE.same_trials(&a, &named));
        assert!(!Method::DP_LOAD.same_trials(&a, &slack));
    }
}
