//! `qosnav merge`: the shards of a `qosnav simulate --shard` study into the
//! JSON summary the one-machine run writes (docs/model.md §6, "Shards"). The
//! shards of `cargo xtask reproduce` and `sweep` are `cargo xtask merge`'s,
//! which draws their figures.

use qosnav::study::Study;
use qosnav::{Error, simulate};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folders that hold the shards' records and manifests (`shard-I-of-N.*`).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the JSON summary goes: the file `qosnav simulate --out` writes.
    #[arg(long, value_parser = qosnav::cli::file_path)]
    pub out: PathBuf,
}

pub fn run(args: &Args) -> Result<(), Error> {
    let failures = simulate::merge(Study::open(&args.dirs)?, &args.out)?;
    super::warn(&failures);
    Ok(())
}
