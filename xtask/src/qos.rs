//! `cargo xtask qos`: QoS as factories measure it (docs/results.md, "QoS
//! as factories measure it"). On each layout, with a required rate near
//! A*'s median rate at 10 AGVs, every method of the paper and every method
//! aimed at QoS runs on the same trials at each fleet size, so differences
//! are paired; `qos.csv` has one row per layout, size and method with the
//! outage fraction and the 5th-percentile rate, and each one's paired
//! difference against the proposal and against A* with its 95 % interval;
//! the figure ([`figure`]) draws both against fleet size.

mod figure;

use crate::csv::field;
use crate::figures::{Difference, Paired};
use crate::staging::Staging;
use fleet_sim::{RunSummary, TrialOutcome};
use qosnav::experiment::{self, MethodSummary, RunArgs};
use qosnav::{Method, Scenario, World, output, progress};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

type Error = Box<dyn std::error::Error>;

/// One layout of the study: a scenario, the stations it is given (the
/// scenario's own when `None`) and the rate every AGV requires.
#[derive(Debug)]
pub struct QosLayout {
    pub name: &'static str,
    pub file: &'static str,
    /// A `base_stations` list in JSON, replacing the scenario's.
    pub stations: Option<&'static str>,
    /// Near the median rate of A* at 10 AGVs on the layout (equal shares).
    pub required_rate_mbps: f64,
}

/// The four stations of `scenarios/four-bs.json` (two channels, each
/// reused by the diagonal pair), above the paper hall's pillars.
const FOUR_STATIONS: &str = r#"[
  {"name": "south-west", "x_m": 12.5, "y_m": 12.5, "height_m": 15.0, "channel": 0},
  {"name": "south-east", "x_m": 37.5, "y_m": 12.5, "height_m": 15.0, "channel": 1},
  {"name": "north-west", "x_m": 12.5, "y_m": 37.5, "height_m": 15.0, "channel": 1},
  {"name": "north-east", "x_m": 37.5, "y_m": 37.5, "height_m": 15.0, "channel": 0}
]"#;

pub const LAYOUTS: [QosLayout; 4] = [
    QosLayout {
        name: "paper-1bs",
        file: "scenarios/paper-aisles.json",
        stations: None,
        required_rate_mbps: 80.0,
    },
    QosLayout {
        name: "paper-2bs",
        file: "scenarios/paper-aisles-qos.json",
        stations: None,
        required_rate_mbps: 45.0,
    },
    QosLayout {
        name: "paper-4bs",
        file: "scenarios/paper-aisles-qos.json",
        stations: Some(FOUR_STATIONS),
        required_rate_mbps: 100.0,
    },
    QosLayout {
        name: "warehouse",
        file: "scenarios/warehouse.json",
        stations: None,
        required_rate_mbps: 75.0,
    },
];

pub const OUTPUTS: [&str; 3] = ["qos.csv", "qos.svg", "qos.png"];
pub const DEFAULT_TRIALS: u64 = 8;
pub const DEFAULT_DURATION_S: f64 = 1800.0;
const SIZES: [usize; 3] = [3, 10, 30];

#[derive(clap::Args, Debug, Clone)]
pub struct QosArgs {
    /// One scenario file with a `qos` section instead of the layouts: its
    /// own stations and requirement.
    #[arg(long, conflicts_with = "layouts")]
    pub scenario: Option<PathBuf>,
    /// Fleet sizes, comma-separated [default: 3,10,30].
    #[arg(long, value_delimiter = ',')]
    pub sizes: Option<Vec<usize>>,
    /// Layouts, comma-separated [default: all: paper-1bs, paper-2bs,
    /// paper-4bs, warehouse].
    #[arg(long, value_delimiter = ',', value_parser = parse_layout)]
    pub layouts: Option<Vec<&'static QosLayout>>,
    /// Trials per size [default: 8]; the duration defaults to 1800 s.
    #[command(flatten)]
    pub run: RunArgs,
    /// Output directory [default: results/qos of the workspace].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn parse_layout(name: &str) -> Result<&'static QosLayout, String> {
    LAYOUTS.iter().find(|l| l.name == name).ok_or_else(|| {
        let names: Vec<&str> = LAYOUTS.iter().map(|l| l.name).collect();
        format!(
            "unknown layout `{name}`; the layouts are {}",
            names.join(", ")
        )
    })
}

/// The methods of the study: the paper's, then those aimed at QoS.
pub fn methods() -> Vec<Method> {
    Method::ALL.into_iter().chain(Method::QOS).collect()
}

/// One method's result at one size of one layout.
pub struct Row {
    pub layout: String,
    pub agvs: usize,
    pub required_rate_mbps: f64,
    pub summary: MethodSummary,
    /// Against the proposal and against A*, on the same trials: the paired
    /// difference of the outage fraction and of the 5th-percentile rate
    /// (`None` for the method itself).
    pub against: [Option<[Difference; 2]>; 2],
}

impl Row {
    pub fn outage(&self) -> f64 {
        self.qos(|q| q.fleet.outage_fraction)
    }

    pub fn p5(&self) -> f64 {
        self.qos(|q| q.fleet.rate_p5_mbps)
    }

    fn qos(&self, f: impl Fn(&experiment::QosSummary) -> Option<f64>) -> f64 {
        self.summary.qos.as_ref().and_then(f).unwrap_or(f64::NAN)
    }
}

/// What one part of the study runs: a layout of [`LAYOUTS`] or the
/// `--scenario` file, which keeps its own stations and `qos` section.
struct Study {
    name: String,
    path: PathBuf,
    stations: Option<&'static str>,
    /// `None`: the file's own requirement.
    required_rate_mbps: Option<f64>,
}

/// The world of one size of a study: its stations, its requirement and its
/// fleet, checked as a file would be.
fn world(study: &Study, agvs: usize) -> Result<World, Error> {
    let mut scenario = Scenario::load(&study.path)?;
    if let Some(stations) = study.stations {
        scenario = scenario.with_field("base_stations", serde_json::from_str(stations)?)?;
    }
    scenario.agvs.count = agvs;
    match study.required_rate_mbps {
        Some(r) => {
            scenario.qos = Some(scenario::Qos {
                required_rate_mbps: r,
                survival_time_s: 2.0,
                scheduler: scenario::QosScheduler::EqualShare,
                classes: Vec::new(),
            });
        }
        None if scenario.qos.is_none() => {
            return Err("--scenario: the scenario has no qos section, so no rate to aim at".into());
        }
        None => {}
    }
    let flag = format!("{} at {agvs} AGVs", study.name);
    Ok(World::new(scenario).map_err(|e| format!("{flag}: {e}"))?)
}

/// Per trial, the fleet's outage fraction and 5th-percentile rate.
fn per_trial(outcome: &TrialOutcome) -> (f64, f64) {
    let fleet = outcome.qos.as_ref().map(qos::Tally::fleet);
    let outage = fleet.as_ref().map_or(f64::NAN, |f| {
        f.runs.outage_samples as f64 / f.runs.samples.max(1) as f64
    });
    let p5 = fleet.and_then(|f| f.p5_mbps()).unwrap_or(f64::NAN);
    (outage, p5)
}

pub fn run(root: &Path, args: &QosArgs) -> Result<(), Error> {
    let out = args.out.clone().unwrap_or_else(|| root.join("results/qos"));
    let run = RunArgs {
        trials: args.run.trials.or(Some(DEFAULT_TRIALS)),
        duration_s: args.run.duration_s.or(Some(DEFAULT_DURATION_S)),
        ..args.run.clone()
    };
    run.check_alone()?;
    let sizes = args.sizes.as_deref().unwrap_or(&SIZES);
    if sizes.is_empty() {
        return Err("--sizes: give at least one fleet size".into());
    }
    let studies: Vec<Study> = match (&args.scenario, &args.layouts) {
        (Some(path), _) => vec![Study {
            name: path.file_stem().map_or(String::from("scenario"), |s| {
                s.to_string_lossy().into_owned()
            }),
            path: path.clone(),
            stations: None,
            required_rate_mbps: None,
        }],
        (None, chosen) => {
            let chosen: Vec<&QosLayout> =
                chosen.clone().unwrap_or_else(|| LAYOUTS.iter().collect());
            chosen
                .into_iter()
                .map(|l| Study {
                    name: l.name.to_string(),
                    path: root.join(l.file),
                    stations: l.stations,
                    required_rate_mbps: Some(l.required_rate_mbps),
                })
                .collect()
        }
    };
    let methods = methods();
    // Every world is built and checked before anything is staged or run.
    let mut planned = Vec::new();
    for study in &studies {
        for &n in sizes {
            let world = world(study, n)?;
            let options = run.options(&world, methods.len(), false)?;
            planned.push((study, world, options));
        }
    }
    let mut staging = Staging::new(&out, &OUTPUTS)?;
    if let Some(path) = &args.scenario {
        staging = staging.refuse_inputs(&output::Inputs::of_scenario(path))?;
    }
    let bar = progress::trials_bar(
        planned.len() as u64 * methods.len() as u64 * run.trials.unwrap_or(DEFAULT_TRIALS),
        "qos",
    );
    let mut rows = Vec::new();
    for (study, world, options) in &planned {
        let mut outcomes: Vec<Vec<TrialOutcome>> = Vec::with_capacity(methods.len());
        for &method in &methods {
            let result = experiment::run(world, &[method], options, |_, o| o, || bar.inc(1))
                .inspect_err(|_| bar.finish_and_clear())?;
            for warning in result.plan_failures.iter().filter_map(|f| f.warning()) {
                bar.suspend(|| output::stderr_line(format_args!("xtask: warning: {warning}")));
            }
            outcomes.push(result.per_trial.into_iter().flatten().collect());
        }
        let against = |k: usize, base: usize| {
            (k != base).then(|| {
                let (mut outage, mut p5) = (Paired::default(), Paired::default());
                for (m, b) in outcomes[k].iter().zip(&outcomes[base]) {
                    let ((mo, mp), (bo, bp)) = (per_trial(m), per_trial(b));
                    outage.push(mo, bo);
                    p5.push(mp, bp);
                }
                [outage.estimate(), p5.estimate()]
            })
        };
        // The paper's pair: the proposal and the benchmark.
        let (proposed, astar) = Method::pair_in(&methods).unzip();
        for (k, &method) in methods.iter().enumerate() {
            let summary: RunSummary = outcomes[k].iter().collect();
            rows.push(Row {
                layout: study.name.clone(),
                agvs: options.agvs,
                // The default class's: every AGV's when the study sets it.
                required_rate_mbps: world
                    .scenario()
                    .qos
                    .as_ref()
                    .map_or(f64::NAN, |q| q.required_rate_mbps),
                summary: MethodSummary::new(method, options, &summary),
                against: [proposed, astar].map(|b| b.and_then(|b| against(k, b))),
            });
        }
    }
    bar.finish_and_clear();
    staging.write("qos.csv", &csv(&rows))?;
    figure::qos(&staging, "qos", &rows)?;
    staging.commit()?;
    for r in &rows {
        let d = |i: usize| {
            r.against[i].as_ref().map_or(String::from("-"), |[o, _]| {
                format!("{:+.4} ({:+.4}..{:+.4})", o.mean, o.ci95_low, o.ci95_high)
            })
        };
        output::stderr_line(format_args!(
            "{:>10} {:>3} AGVs {:>9}: outage {:.4}, p5 {:.2} Mbit/s (R {}), SE {:.3}; outage vs proposed {}, vs A* {}",
            r.layout,
            r.agvs,
            r.summary.method,
            r.outage(),
            r.p5(),
            r.required_rate_mbps,
            r.summary.mean_se_bps_hz,
            d(0),
            d(1),
        ));
    }
    output::stderr_line(format_args!("files in {}", out.display()));
    Ok(())
}

/// The study's table: one row per layout, size and method.
fn csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "layout,agvs,required_rate_mbps,method,outage_fraction,rate_p5_mbps,rate_mean_mbps,jain_fairness,\
         mean_se_bps_hz,tasks_finished_per_agv_hour",
    );
    for base in ["proposed", "astar"] {
        for q in ["outage", "p5_mbps"] {
            for part in ["mean", "ci95_low", "ci95_high"] {
                let _ = write!(s, ",d_{q}_vs_{base}_{part}");
            }
        }
    }
    s.push('\n');
    let num = |x: Option<f64>| x.map_or(String::new(), |x| x.to_string());
    for r in rows {
        let q = r.summary.qos.as_ref().map(|q| &q.fleet);
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{},{}",
            field(&r.layout),
            r.agvs,
            r.required_rate_mbps,
            r.summary.method,
            num(q.and_then(|q| q.outage_fraction)),
            num(q.and_then(|q| q.rate_p5_mbps)),
            num(q.and_then(|q| q.rate_mean_mbps)),
            num(q.and_then(|q| q.jain_fairness)),
            r.summary.mean_se_bps_hz,
            r.summary.tasks_finished_per_agv_hour,
        );
        for against in &r.against {
            for d in 0..2 {
                let d = against.as_ref().map(|a| &a[d]);
                for x in [
                    d.map(|d| d.mean),
                    d.map(|d| d.ci95_low),
                    d.map(|d| d.ci95_high),
                ] {
                    let _ = write!(s, ",{}", num(x));
                }
            }
        }
        s.push('\n');
    }
    s
}
