//! `qosnav`: the command line of docs/model.md §7.
//!
//! Bad input of any kind ends with one line on stderr that names the problem
//! and exit code 2; the outputs of a command are all or nothing (docs/model.md
//! §7, Outputs).

// `println!` and `eprintln!` panic when the write fails; every write goes
// through `qosnav::output` instead.
#![deny(clippy::print_stdout, clippy::print_stderr)]

use clap::{Parser, Subcommand};
use qosnav::output;
use std::process::ExitCode;

mod cmd;

#[derive(Parser, Debug)]
#[command(
    name = "qosnav",
    version,
    about = "Communication-aware path planning for AGVs in a smart factory"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Check a scenario file and print a short summary of it.
    Validate(cmd::validate::Args),
    /// Write the SNR and SE of every cell as CSV.
    RadioMap(cmd::radio_map::Args),
    /// Write the kriging estimate of one trial's radio map from the
    /// scenario's `radio.estimate` measurements as CSV.
    Estimate(cmd::estimate::Args),
    /// Plan one task with a global planner and print its trajectory as JSON.
    Plan(cmd::plan::Args),
    /// Run fleet trials of one method and write a summary and a trace.
    Simulate(cmd::simulate::Args),
    /// Write a replay page (one self-contained HTML file) of one trial.
    Replay(cmd::replay::Args),
    /// Merge the shards of a `simulate --shard` study into the JSON summary
    /// the one-machine run writes.
    Merge(cmd::merge::Args),
}

fn main() -> ExitCode {
    if let Err(e) = output::clean_up_on_signal() {
        output::stderr_line(format_args!(
            "qosnav: error: cannot handle SIGINT/SIGTERM: {e}"
        ));
        return ExitCode::from(2);
    }
    let cli = match qosnav::cli::parse::<Cli>() {
        Ok(cli) => cli,
        Err(e) => return usage_error(e),
    };
    let result = match cli.command {
        Command::Validate(args) => cmd::validate::run(&args),
        Command::RadioMap(args) => cmd::radio_map::run(&args),
        Command::Estimate(args) => cmd::estimate::run(&args),
        Command::Plan(args) => cmd::plan::run(&args),
        Command::Simulate(args) => cmd::simulate::run(&args),
        Command::Replay(args) => cmd::replay::run(&args),
        Command::Merge(args) => cmd::merge::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            output::stderr_line(format_args!("qosnav: error: {e}"));
            ExitCode::from(2)
        }
    }
}

/// clap's own errors span several lines (usage, a hint); keep the first, which
/// names the problem. Help and version requests are not errors.
fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            // Help and the version go to stdout, a missing subcommand's help
            // to stderr (clap's choice).
            if e.use_stderr() {
                output::stderr_line(e.render().to_string().trim_end());
                return ExitCode::from(2);
            }
            match output::stdout(|w| write!(w, "{}", e.render())) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    output::stderr_line(format_args!("qosnav: error: {e}"));
                    ExitCode::from(2)
                }
            }
        }
        _ => {
            let line = qosnav::cli::error_line(&e);
            output::stderr_line(format_args!("qosnav: error: {line}"));
            ExitCode::from(2)
        }
    }
}
