//! Project tasks, run as `cargo xtask <task>` (matklad's xtask convention: a
//! plain binary of the workspace behind a cargo alias).
//!
//! `cargo xtask reproduce` regenerates the paper's Fig. 3 and Fig. 4: it runs
//! every method on the same trials and writes the data, the figures, a layout
//! picture and a summary into one directory. The files are staged before
//! the run and moved into place only when all of them are complete, so a
//! failed or interrupted run leaves no half-written output (docs/model.md §7,
//! Outputs).

// `println!` and `eprintln!` panic when the write fails; every write goes
// through `qosnav::output` instead.
#![deny(clippy::print_stdout, clippy::print_stderr)]

use clap::{Parser, Subcommand};
use qosnav::output;
use std::path::PathBuf;
use std::process::ExitCode;

// The modules import one another without a circle: a task's module draws
// its own figures with `draw`, the toolkit that names no task; `merge`
// reaches the tasks it merges, and no task reaches it or this root.
mod bench_figure;
mod csv;
mod draw;
mod example_map;
mod figures;
mod fleet;
mod knowledge;
mod merge;
mod qos;
mod reproduce;
mod sample_map;
mod staging;
mod sweep;

#[derive(Parser, Debug)]
#[command(name = "cargo xtask", about = "qosnav project tasks")]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Subcommand, Debug)]
enum Task {
    /// Run the paper's experiment and write Fig. 3, Fig. 4, a layout picture and a summary.
    Reproduce(reproduce::ReproduceArgs),
    /// Beyond the paper: the DP's slot slack against SE gain and tasks per hour.
    Sweep(sweep::SweepArgs),
    /// Beyond the paper: every method and coordination mode against fleet size.
    Fleet(fleet::FleetArgs),
    /// Beyond the paper: outage and the 5th-percentile rate of every method,
    /// the QoS-aimed DPs among them, against fleet size and stations.
    Qos(qos::QosArgs),
    /// Beyond the paper: the DP's gain against what it knows of the radio
    /// map (the exact map, the prior, kriging from N measurements).
    Knowledge(knowledge::KnowledgeArgs),
    /// Write the sample Nav2 map of scenarios/ros-hall.json (scenarios/maps/).
    SampleMap(sample_map::SampleMapArgs),
    /// Merge the shards of a `reproduce`, `sweep` or `qosnav simulate` into
    /// the files the one-machine command writes.
    Merge(merge::MergeArgs),
    /// Write the example imported radio map (scenarios/maps/paper-blockage.npy).
    ExampleMap(example_map::ExampleMapArgs),
    /// Draw the big-hall benchmarks' medians (docs/figures/big_halls.*) from criterion's estimates.
    BenchFigure(bench_figure::BenchFigureArgs),
}

fn main() -> ExitCode {
    if let Err(e) = output::clean_up_on_signal() {
        output::stderr_line(format_args!(
            "xtask: error: cannot handle SIGINT/SIGTERM: {e}"
        ));
        return ExitCode::from(2);
    }
    let cli = match qosnav::cli::parse::<Cli>() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            return match output::stdout(|w| write!(w, "{}", e.render())) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    output::stderr_line(format_args!("xtask: error: {e}"));
                    ExitCode::from(2)
                }
            };
        }
        Err(e) => {
            let line = qosnav::cli::error_line(&e);
            output::stderr_line(format_args!("xtask: {line}"));
            return ExitCode::from(2);
        }
    };
    // `cargo xtask` runs from anywhere in the workspace: given paths are taken
    // as usual (from the current directory), the defaults from the root.
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let root = manifest.parent().map_or(manifest.clone(), PathBuf::from);
    let result = match cli.task {
        Task::Reproduce(args) => reproduce::run(&root, &args),
        Task::Sweep(args) => sweep::run(&root, &args),
        Task::Fleet(args) => fleet::run(&root, &args),
        Task::Qos(args) => qos::run(&root, &args),
        Task::Knowledge(args) => knowledge::run(&root, &args),
        Task::SampleMap(args) => sample_map::run(&root, &args),
        Task::Merge(args) => merge::run(&root, &args),
        Task::ExampleMap(args) => example_map::run(&root, &args),
        Task::BenchFigure(args) => bench_figure::run(&root, &args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            output::stderr_line(format_args!("xtask: error: {e}"));
            ExitCode::from(2)
        }
    }
}
