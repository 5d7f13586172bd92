//! Flag parsing that the `qosnav` and `cargo xtask` binaries share.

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

fn negative_values(cmd: Command) -> Command {
    cmd.mut_args(|a| {
        let takes_values = a.get_action().takes_values();
        a.allow_negative_numbers(takes_values)
    })
}
