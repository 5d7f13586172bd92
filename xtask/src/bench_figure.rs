//! `cargo xtask bench-figure`: the big-hall benchmarks' medians, DP and A*
//! against the hall's side, as a CSV and a log-log figure for
//! docs/performance.md, all three from criterion's own estimates of the
//! last `cargo bench -p dp-planner --bench big_halls` and
//! `cargo bench -p astar-planner --bench big_halls`.

mod figure;

use crate::staging::Staging;
use figure::Point;
use qosnav::GlobalKind;
use serde::Deserialize;
use std::path::{Path, PathBuf};

type Error = Box<dyn std::error::Error>;

#[derive(clap::Args, Debug)]
pub struct BenchFigureArgs {
    /// criterion's output folder [default: target/criterion of the workspace].
    #[arg(long)]
    pub criterion: Option<PathBuf>,
    /// Where big_halls.csv, .svg and .png go [default: docs/figures of the workspace].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The hall sides of the benches, metres.
const SIDES_M: [u32; 4] = [50, 100, 200, 400];

/// The planners: their kind (which gives the colour), label and criterion's
/// folder of the group.
pub const PLANNERS: [(GlobalKind, &str, &str); 2] = [
    (GlobalKind::Dp, "DP", "dp_big_hall"),
    (GlobalKind::Astar, "A*", "astar_big_hall"),
];

#[derive(Deserialize)]
struct Estimates {
    median: Estimate,
}

#[derive(Deserialize)]
struct Estimate {
    point_estimate: f64,
    confidence_interval: Interval,
}

#[derive(Deserialize)]
struct Interval {
    lower_bound: f64,
    upper_bound: f64,
}

fn read(dir: &Path, group: &str, side: u32) -> Result<Estimate, Error> {
    let path = dir.join(group).join(format!("{side}m/new/estimates.json"));
    // criterion's estimates are about 1 KB; a regular file of at most 1 MiB
    // (docs/model.md §8, "Input files").
    let text = infile::read_text_bounded(&path, 1 << 20).map_err(|e| {
        format!(
            "{e} (run `cargo bench -p dp-planner --bench big_halls` and `cargo bench -p astar-planner --bench big_halls` first)"
        )
    })?;
    let estimates: Estimates = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not criterion's estimates: {e}", path.display()))?;
    Ok(estimates.median)
}

pub fn run(root: &Path, args: &BenchFigureArgs) -> Result<(), Error> {
    let dir = args
        .criterion
        .clone()
        .unwrap_or_else(|| root.join("target/criterion"));
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("docs/figures"));
    let mut points = Vec::new();
    for (_, planner, group) in PLANNERS {
        for side in SIDES_M {
            let e = read(&dir, group, side)?;
            points.push(Point {
                side_m: side,
                planner,
                median_ms: e.point_estimate / 1e6,
                lower_ms: e.confidence_interval.lower_bound / 1e6,
                upper_ms: e.confidence_interval.upper_bound / 1e6,
            });
        }
    }
    let staging = Staging::new(&out, &["big_halls.csv", "big_halls.svg", "big_halls.png"])?;
    let mut csv = String::from("side_m,planner,median_ms,ci95_lower_ms,ci95_upper_ms\n");
    for p in &points {
        csv.push_str(&format!(
            "{},{},{},{},{}\n",
            p.side_m, p.planner, p.median_ms, p.lower_ms, p.upper_ms
        ));
    }
    staging.write("big_halls.csv", &csv)?;
    figure::big_halls(
        &staging,
        &PLANNERS.map(|(kind, label, _)| (kind, label)),
        &points,
    )?;
    staging.commit()?;
    Ok(())
}
