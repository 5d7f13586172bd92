//! `cargo xtask merge`: the shards of a study, from any number of folders,
//! into exactly the files the one-machine command writes (docs/model.md §6,
//! "Shards").

use crate::reproduce::{self, ReproduceArgs, Totals};
use crate::staging::Staging;
use qosnav::Scenario;
use qosnav::cli::parse_again;
use qosnav::experiment::refuse_all_failed;
use qosnav::shard::ShardError;
use qosnav::study::Study;
use std::path::{Path, PathBuf};

type Error = Box<dyn std::error::Error>;

#[derive(clap::Args, Debug, Clone)]
pub struct MergeArgs {
    /// Folders that hold the shards' records and manifests (`shard-I-of-N.*`).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the merged outputs go: the files the one-machine command with
    /// this `--out` writes (a folder for `reproduce` and `sweep`, the JSON
    /// file for `qosnav simulate`).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(root: &Path, args: &MergeArgs) -> Result<(), Error> {
    let study = Study::open(&args.dirs)?;
    let m = study.manifest.clone();
    if m.task == qosnav::simulate::TASK {
        // The library's merge, which `qosnav merge` runs too.
        let failures = qosnav::simulate::merge(study, &args.out)?;
        reproduce::warn(&failures);
        return Ok(());
    }
    // The scenario is the text the shards ran; the files it names (a Nav2
    // map, an imported radio map) are relative to where its file was, which
    // the shards' `--scenario` says (the workspace's paper.json without it).
    let scenario_path = m
        .scenario_path()
        .unwrap_or_else(|| root.join("scenarios/paper.json"));
    let scenario = Scenario::from_json_at(&m.scenario_text, &scenario_path)?;
    match m.task.as_str() {
        "reproduce" => {
            let mut run: ReproduceArgs = parse_again("reproduce", &m.args)?;
            run.out = Some(args.out.clone());
            let one = reproduce::Study::new(&run, scenario)?;
            if (one.options.trials, one.options.seed) != (m.trials, m.seed) {
                return Err(ShardError::Merge(
                    "the manifest's trials or seed disagree with its flags".into(),
                )
                .into());
            }
            let staging =
                Staging::new(&args.out, &reproduce::OUTPUTS)?.refuse_inputs(&study.inputs())?;
            let mut totals = Totals::new(&one);
            study.replay(|r| {
                totals.add(&r.digests, &r.failures);
                Ok::<_, ShardError>(())
            })?;
            refuse_all_failed(&totals.plan_failures)?;
            reproduce::warn(&totals.plan_failures);
            reproduce::finish(
                root,
                &one,
                totals,
                staging,
                &m.code_version,
                std::time::Duration::ZERO,
            )
        }
        "sweep" => crate::sweep::merge(&args.out, study, scenario),
        other => Err(ShardError::Merge(format!("cannot merge shards of `{other}`")).into()),
    }
}
