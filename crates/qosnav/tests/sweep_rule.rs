#![allow(clippy::unwrap_used)] // Test code: a panic is a failed test.
//! The rule by which a sweep runs A* once for several points
//! (docs/model.md §6, "Sweeps"), checked against real trials: what
//! `Method::same_trials` calls equal is bit-identical, and a streamed run
//! adds up to what a kept one does.

use fleet_sim::{RunSummary, TrialDigest};
use qosnav::experiment::{self, RunOptions};
use qosnav::{Method, Scenario, World};

fn world() -> World {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.json");
    World::new(Scenario::load(std::path::Path::new(path)).unwrap()).unwrap()
}

fn digests(world: &World, method: Method) -> Vec<TrialDigest> {
    let options = RunOptions {
        trials: 3,
        duration_s: 120.0,
        ..RunOptions::from_world(world)
    };
    experiment::run(
        world,
        &[method],
        &options,
        |_, o| TrialDigest::of(&o),
        || (),
    )
    .unwrap()
    .per_trial
    .into_iter()
    .flatten()
    .collect()
}

#[test]
fn astar_trials_do_not_see_the_dp_only_fields() {
    let base = world();
    let slack = base
        .variant("test", |s| s.planning.slot_slack = 2.0)
        .unwrap();
    assert!(Method::ASTAR.same_trials(base.scenario(), slack.scenario()));
    assert_eq!(
        digests(&base, Method::ASTAR),
        digests(&slack, Method::ASTAR)
    );
    assert_ne!(
        digests(&base, Method::PROPOSED),
        digests(&slack, Method::PROPOSED)
    );
    let slot = base
        .variant("test", |s| s.planning.dp_slot_s = 0.5)
        .unwrap();
    assert!(!Method::ASTAR.same_trials(base.scenario(), slot.scenario()));
    assert_ne!(digests(&base, Method::ASTAR), digests(&slot, Method::ASTAR));
}

#[test]
fn digests_add_up_to_the_outcomes_bit_for_bit() {
    let w = world();
    let options = RunOptions {
        trials: 3,
        duration_s: 120.0,
        ..RunOptions::from_world(&w)
    };
    let outcomes = experiment::run(&w, &[Method::PROPOSED], &options, |_, o| o, || ()).unwrap();
    let kept: RunSummary = outcomes.per_trial.iter().flatten().collect();
    let mut streamed = RunSummary::new();
    for o in outcomes.per_trial.iter().flatten() {
        streamed.add_digest(&TrialDigest::of(o));
    }
    assert_eq!(kept, streamed);
}
