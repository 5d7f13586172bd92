//! Flag parsing that the `qosnav` and `cargo xtask` binaries share, and the
//! parse of a shard manifest's stored flags that their merges share.

use clap::{Command, Parser};

/// Parses the process's arguments into `P`, letting every flag that takes a
/// value take a negative number (`--seed -1`): the flag's own parser then
/// names it in the error (docs/model.md §7), where clap would take `-1` for
/// an unknown flag.
pub fn parse<P: Parser>() -> Result<P, clap::Error> {
    P::command()
        .mut_subcommands(negative_values)
        .try_get_matches()
        .and_then(|m| P::from_arg_matches(&m))
}

/// The one line a binary prints of a clap error (docs/model.md §7): clap's
/// first line, which names the flag and the value, with the line after it
/// when that one completes it: the names a flag of the data's names takes
/// (`[possible values: ...]`) or the arguments "were not provided:" names.
pub fn error_line(e: &clap::Error) -> String {
    let rendered = e.render().to_string();
    let mut lines = rendered.lines().map(str::trim).filter(|l| !l.is_empty());
    let first = lines.next().unwrap_or("invalid arguments");
    let mut line = first.trim_start_matches("error: ").to_string();
    if let Some(next) = lines.next()
        && (line.ends_with(':') || next.starts_with("[possible values:"))
    {
        line = format!("{line} {next}");
    }
    line
}

/// The value parser of a flag that names an output file: a path spelt as a
/// folder (`results/`) is refused with the flag's name, where it would
/// otherwise write a file named `results` (docs/model.md §7, Outputs).
pub fn file_path(s: &str) -> Result<std::path::PathBuf, String> {
    let path = std::path::PathBuf::from(s);
    if crate::output::names_folder(&path) {
        Err(format!("`{s}` {}", crate::output::FOLDER_NOT_FILE))
    } else {
        Ok(path)
    }
}

fn negative_values(cmd: Command) -> Command {
    cmd.mut_args(|a| {
        let takes_values = a.get_action().takes_values();
        a.allow_negative_numbers(takes_values)
    })
}

/// A task's flags parsed again from a shard's manifest (docs/model.md §6,
/// "Shards"), as clap parsed them the first time: a merge runs the very
/// code of the one-machine command on them.
pub fn parse_again<T: clap::Args>(
    task: &str,
    args: &[String],
) -> Result<T, crate::shard::ShardError> {
    #[derive(Parser)]
    struct Again<T: clap::Args> {
        #[command(flatten)]
        args: T,
    }
    let argv = std::iter::once(task.to_string()).chain(args.iter().cloned());
    Again::<T>::try_parse_from(argv)
        .map(|a| a.args)
        .map_err(|e| {
            let text = e.render().to_string();
            let line = text.lines().next().unwrap_or("bad flags").to_string();
            crate::shard::ShardError::Merge(format!("the manifest's flags do not parse: {line}"))
        })
}
