//! `cargo xtask fleet`: beyond the paper, the fleet-size study. Every method
//! under every coordination mode runs on the same trials at each fleet size,
//! so differences at one size are paired; a layout's CSV has one row per size
//! and method, and its figure draws SE, throughput, violations and abandoned
//! tasks against fleet size (docs/results.md, "Fleets"), drawn in [`figure`].
//!
//! By default the study runs over several layouts ([`layouts::LAYOUTS`]),
//! each into a folder of its own, with one `summary.csv` over all of them;
//! `--scenario` runs one file into the output folder itself.

mod figure;
mod layouts;
mod table;

use crate::figures::GainEstimate;
use crate::staging::Staging;
use fleet_sim::{RunSummary, TrialOutcome};
use layouts::{LAYOUTS, StudyLayout};
use qosnav::experiment::{self, MethodSummary, RunArgs, RunOptions};
use qosnav::{Coordination, Method, Scenario, World, output, progress};
use std::path::{Path, PathBuf};
use std::time::Instant;
use table::{Roadmap, Row, csv, summary_csv};

type Error = Box<dyn std::error::Error>;

/// What one layout writes, in its own folder (or, with `--scenario`, in the
/// output folder itself).
pub const OUTPUTS: [&str; 3] = ["fleet.csv", "fleet.svg", "fleet.png"];
/// What the multi-layout study writes beside the layouts' folders.
pub const SUMMARY: &str = "summary.csv";

/// The study's defaults: a handful of half-hour trials per size keeps the
/// whole study over every layout within a quarter of an hour on two cores
/// (docs/results.md, "Fleets: several layouts"); the paired design keeps the
/// gain's interval usable. The trials of a `--scenario` study and of the
/// warehouse; the small halls run more ([`StudyLayout::trials`]).
pub const DEFAULT_TRIALS: u64 = 4;
pub const DEFAULT_DURATION_S: f64 = 1800.0;
/// The fleet sizes of a `--scenario` study.
const SCENARIO_SIZES: [usize; 5] = [3, 10, 30, 60, 100];

#[derive(clap::Args, Debug, Clone)]
pub struct FleetArgs {
    /// One scenario file instead of the layouts; its files go straight into
    /// the output directory.
    #[arg(long, conflicts_with = "layouts")]
    pub scenario: Option<PathBuf>,
    /// Layouts, comma-separated [default: all: warehouse, paper-aisles,
    /// ros-hall, single-lane-loop, nav2-warehouse, nav2-depot].
    #[arg(long, value_delimiter = ',', value_parser = layouts::parse)]
    pub layouts: Option<Vec<&'static StudyLayout>>,
    /// Fleet sizes, comma-separated [default: each layout's own; 3,10,30,60,100
    /// with --scenario].
    #[arg(long, value_delimiter = ',')]
    pub sizes: Option<Vec<usize>>,
    /// Trials per size [default: 4 with --scenario and on the warehouse, 16
    /// on the other layouts]; the duration defaults to 1800 s.
    #[command(flatten)]
    pub run: RunArgs,
    /// Output directory [default: results/fleet of the workspace].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The methods of the study: each method of the paper under each mode.
pub fn methods() -> Vec<Method> {
    Coordination::ALL
        .iter()
        .flat_map(|&c| Method::ALL.map(|m| m.with_coordination(c)))
        .collect()
}

/// One fleet size of a layout, checked before any trial runs.
struct Size {
    world: World,
    options: RunOptions,
    roadmap: Roadmap,
}

/// A layout's sizes, all checked: a size the layout cannot hold fails at
/// once, before anything is staged; the variants share the base world's maps.
fn plan(path: &Path, sizes: &[usize], run: &RunArgs, methods: usize) -> Result<Vec<Size>, Error> {
    if sizes.is_empty() {
        return Err("--sizes: give at least one fleet size".into());
    }
    let base = World::new(Scenario::load(path)?)?;
    let points = base.transport_points().len();
    let mut planned = Vec::with_capacity(sizes.len());
    for &n in sizes {
        let flag = format!("--sizes {n}");
        let world = base.variant(&flag, |s| s.agvs.count = n)?;
        // Every AGV needs a goal of its own and one point to spare
        // (docs/model.md §5, "Priority coordination"); the trial would
        // refuse it only after the sizes before it ran.
        if n >= points {
            return Err(format!(
                "{flag}: priority coordination needs more transport points than AGVs, \
                 the scenario has {points}"
            )
            .into());
        }
        let conditions = world.roadmap()?.conditions();
        let roadmap = Roadmap {
            vertices: conditions.vertices,
            guarantee: conditions.hold_for(n),
        };
        let options = run.options(&world, methods, false)?;
        planned.push(Size {
            world,
            options,
            roadmap,
        });
    }
    Ok(planned)
}

/// Runs every method at every size of a layout, `what` naming it in the
/// progress bar and in warnings. Each method runs its trials alone, on the
/// same trials as the others (a trial's radio map and draws depend only on
/// the seed and the trial), so its wall time is its own.
fn study(what: &str, sizes: &[Size], methods: &[Method]) -> Result<Vec<Row>, Error> {
    let mut rows = Vec::with_capacity(sizes.len() * methods.len());
    for size in sizes {
        let options = &size.options;
        let what = format!("{what}{} AGVs", options.agvs);
        // Reservations cannot plan around speed zones (docs/model.md §3,
        // "Speed zones"): on such a layout the study leaves them out and
        // says so, rather than refusing the whole study.
        let zones = size.world.planning_map().has_speed_zones();
        let methods: Vec<Method> = methods
            .iter()
            .copied()
            .filter(|m| !(zones && m.coordination == Coordination::Reservations))
            .collect();
        if zones && std::ptr::eq(size, &sizes[0]) {
            // Said once per layout: its sizes share its map.
            output::stderr_line(format_args!(
                "xtask: note: {what}: speed zones, so reservations coordination is left out"
            ));
        }
        let methods = &methods[..];
        let bar = progress::trials_bar(options.trials * methods.len() as u64, &what);
        let mut outcomes: Vec<Vec<TrialOutcome>> = Vec::with_capacity(methods.len());
        let mut walls = Vec::with_capacity(methods.len());
        for &method in methods {
            let start = Instant::now();
            let result = experiment::run(&size.world, &[method], options, |_, o| o, || bar.inc(1));
            walls.push(start.elapsed().as_secs_f64());
            let result = result.inspect_err(|_| bar.finish_and_clear())?;
            for warning in result.plan_failures.iter().filter_map(|f| f.warning()) {
                bar.suspend(|| {
                    output::stderr_line(format_args!("xtask: warning: {what}: {warning}"));
                });
            }
            outcomes.push(result.per_trial.into_iter().flatten().collect());
        }
        bar.finish_and_clear();
        for (k, &method) in methods.iter().enumerate() {
            let summary: RunSummary = outcomes[k].iter().collect();
            // The benchmark under the same coordination: the paper's pairing.
            let benchmark = methods
                .iter()
                .position(|m| m.is_benchmark() && m.coordination == method.coordination);
            let gain = benchmark.filter(|&b| b != k).map(|b| {
                let pairs = outcomes[k].iter().zip(&outcomes[b]);
                GainEstimate::paired(pairs.map(|(p, a)| (p.mean_se(), a.mean_se())))
            });
            rows.push(Row {
                agvs: options.agvs,
                summary: MethodSummary::new(method, options, &summary),
                gain,
                wall_s_per_trial: walls[k] / options.trials as f64,
                roadmap: size.roadmap,
            });
        }
    }
    Ok(rows)
}

pub fn run(root: &Path, args: &FleetArgs) -> Result<(), Error> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("results/fleet"));
    let run = RunArgs {
        trials: args.run.trials.or(Some(DEFAULT_TRIALS)),
        duration_s: args.run.duration_s.or(Some(DEFAULT_DURATION_S)),
        ..args.run.clone()
    };
    // A flag wrong for every layout is the flag's, not the first layout's.
    run.check_alone()?;
    let methods = methods();
    // Every layout and size is checked before anything is staged, and
    // everything is staged before any trial runs: one commit at the end, so
    // a failed or interrupted study leaves no file of it (docs/model.md §7,
    // "Outputs").
    let (staging, done) = if let Some(path) = &args.scenario {
        let sizes = args.sizes.as_deref().unwrap_or(&SCENARIO_SIZES);
        let planned = plan(path, sizes, &run, methods.len())?;
        let staging =
            Staging::new(&out, &OUTPUTS)?.refuse_inputs(&output::Inputs::of_scenario(path))?;
        let rows = study("", &planned, &methods)?;
        staging.write("fleet.csv", &csv(&rows))?;
        figure::fleet(&staging, "fleet", &rows)?;
        (staging, vec![(path.display().to_string(), rows)])
    } else {
        let chosen: Vec<&StudyLayout> = match &args.layouts {
            Some(chosen) => chosen.clone(),
            None => LAYOUTS.iter().collect(),
        };
        let mut planned = Vec::with_capacity(chosen.len());
        for layout in &chosen {
            let sizes = args.sizes.as_deref().unwrap_or(layout.sizes);
            let run = RunArgs {
                trials: args.run.trials.or(Some(layout.trials)),
                ..run.clone()
            };
            let sizes = plan(&root.join(layout.file), sizes, &run, methods.len())
                .map_err(|e| format!("{}: {e}", layout.name))?;
            planned.push(sizes);
        }
        let mut names: Vec<String> = chosen
            .iter()
            .flat_map(|l| OUTPUTS.map(|f| format!("{}/{f}", l.name)))
            .collect();
        names.push(SUMMARY.to_string());
        let staging = Staging::new(&out, &names)?;
        let mut done = Vec::with_capacity(chosen.len());
        for (layout, sizes) in chosen.iter().zip(&planned) {
            let rows = study(&format!("{}, ", layout.name), sizes, &methods)?;
            staging.write(&format!("{}/fleet.csv", layout.name), &csv(&rows))?;
            figure::fleet(&staging, &format!("{}/fleet", layout.name), &rows)?;
            done.push((layout.name.to_string(), rows));
        }
        staging.write(SUMMARY, &summary_csv(&done))?;
        (staging, done)
    };
    staging.commit()?;
    report(&done, &methods, &run, &out);
    Ok(())
}

/// What the study found, on stderr: one line per layout, size and method.
fn report(done: &[(String, Vec<Row>)], methods: &[Method], run: &RunArgs, out: &Path) {
    // Distinct fleet sizes per layout: a layout with speed zones has fewer
    // rows per size (no reservations).
    let sizes: usize = done
        .iter()
        .map(|(_, rows)| {
            let mut agvs: Vec<usize> = rows.iter().map(|r| r.agvs).collect();
            agvs.dedup();
            agvs.len()
        })
        .sum();
    let names: Vec<&str> = done.iter().map(|(name, _)| name.as_str()).collect();
    // The layouts' own trials may differ ([`StudyLayout::trials`]).
    let counts = (done.iter().flat_map(|(_, rows)| rows))
        .map(|r| r.summary.trials)
        .fold(None, |range: Option<(u64, u64)>, n| {
            Some(range.map_or((n, n), |(lo, hi)| (lo.min(n), hi.max(n))))
        });
    let trials = match counts {
        Some((lo, hi)) if lo < hi => format!("{lo}-{hi}"),
        Some((n, _)) => n.to_string(),
        None => run.trials.unwrap_or(DEFAULT_TRIALS).to_string(),
    };
    output::stderr_line(format_args!(
        "{}: {sizes} sizes x {} methods x {} trials x {} s; files in {}",
        names.join(", "),
        methods.len(),
        trials,
        run.duration_s.unwrap_or(DEFAULT_DURATION_S),
        out.display()
    ));
    for (layout, rows) in done {
        for r in rows {
            let s = &r.summary;
            output::stderr_line(format_args!(
                "{layout:>16} {:>4} AGVs {:>8}/{:<12} SE {:.4}, {:.1} tasks/AGV-h, (4g) {:.2}/AGV-h, \
                 abandoned {}, {:.1} s/trial",
                r.agvs,
                s.method,
                s.coordination,
                s.mean_se_bps_hz,
                s.tasks_finished_per_agv_hour,
                s.agv_violations_per_agv_hour,
                s.tasks_abandoned,
                r.wall_s_per_trial
            ));
        }
    }
}
