//! `cargo xtask knowledge`: the DP's gain over A* against what it knows of
//! the radio map (docs/results.md, "Maps learned from measurements"): the
//! exact map, the path-loss prior alone, and kriging estimates from N
//! measurements per trial (docs/model.md §1, "Maps learned from
//! measurements"), and the online fleet that learns its hall as it drives
//! ("The online fleet"). Every level runs the proposed method on the same trials
//! as A*, whose plans never read the map, so A* runs once and every
//! difference is paired. `knowledge.csv` has one row per level; the figure
//! draws the gain and the estimate's RMSE/σ against N.

use crate::csv::field;
use crate::draw::{self, FONT, R, chart_with_x_labels, render, t};
use crate::figures::{Difference, GainEstimate, Paired};
use crate::staging::Staging;
use plotters::coord::Shift;
use plotters::prelude::*;
use qosnav::experiment::{self, RunArgs};
use qosnav::{Method, Scenario, World, output, progress};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

type Error = Box<dyn std::error::Error>;

pub const OUTPUTS: [&str; 3] = ["knowledge.csv", "knowledge.svg", "knowledge.png"];
pub const DEFAULT_TRIALS: u64 = 40;
pub const DEFAULT_DURATION_S: f64 = 3600.0;
const SAMPLES: [u64; 6] = [10, 30, 100, 300, 1000, 3000];
/// The trials whose estimates are compared with their truth (RMSE and the
/// ±2σ* coverage over the free cells): the posterior std at 10⁴ cells from
/// 3000 measurements is most of a minute per trial.
const METRIC_TRIALS: u64 = 4;
/// Seconds between the online fleet's updates.
pub const DEFAULT_EVERY_S: f64 = 60.0;

#[derive(clap::Args, Debug, Clone)]
pub struct KnowledgeArgs {
    /// The scenario [default: scenarios/paper.json]; its radio.estimate's
    /// noise is used when it has one (1 dB otherwise).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Measurements per trial, comma-separated [default: 10,30,100,300,1000,3000].
    #[arg(long, value_delimiter = ',')]
    pub samples: Option<Vec<u64>>,
    /// Seconds between the online fleet's updates of its map [default: 60].
    #[arg(long)]
    pub every_s: Option<f64>,
    /// Trials [default: 40]; the duration defaults to 3600 s.
    #[command(flatten)]
    pub run: RunArgs,
    /// Output directory [default: results/knowledge of the workspace].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// One level of knowledge: what the planners see, and what it gave.
pub struct Row {
    pub level: String,
    /// Measurements per trial (`None` for the exact map and the online
    /// fleet).
    pub samples: Option<u64>,
    /// For the online fleet, the cells it measured by the end of a metric
    /// trial, on average: its N.
    pub online_cells: Option<f64>,
    /// N d_c² / free area.
    pub density: f64,
    /// Over the free cells of the metric trials: RMSE of the estimate, dB;
    /// the share of cells whose truth lies within ±2σ*.
    pub rmse_db: f64,
    pub coverage: f64,
    pub mean_se: f64,
    pub gain: GainEstimate,
    /// The proposed method's mean SE less the one that knows the map, per
    /// trial (`None` for the exact map itself).
    pub lost: Option<Difference>,
}

pub fn run(root: &Path, args: &KnowledgeArgs) -> Result<(), Error> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("results/knowledge"));
    let run = RunArgs {
        trials: args.run.trials.or(Some(DEFAULT_TRIALS)),
        duration_s: args.run.duration_s.or(Some(DEFAULT_DURATION_S)),
        ..args.run.clone()
    };
    run.check_alone()?;
    let path = args
        .scenario
        .clone()
        .unwrap_or_else(|| root.join("scenarios/paper.json"));
    let mut base = Scenario::load(&path)?;
    let noise = base.radio.estimate.as_ref().map_or(1.0, |e| e.noise_std_db);
    base.radio.estimate = None;
    let exact = World::new(base)?;
    let samples = args.samples.as_deref().unwrap_or(&SAMPLES);
    // The levels, each checked as a file before anything runs.
    let mut levels: Vec<(String, Option<u64>, World)> = Vec::new();
    for n in std::iter::once(0).chain(samples.iter().copied()) {
        let flag = format!("--samples {n}");
        let world = exact.variant(&flag, |s| {
            s.radio.estimate = Some(scenario::Estimate {
                measurements: None,
                samples: Some(n),
                online: None,
                noise_std_db: noise,
                confidence_k: 0.0,
            });
        })?;
        let name = if n == 0 {
            "prior".to_string()
        } else {
            format!("N={n}")
        };
        levels.push((name, Some(n), world));
    }
    let every_s = args.every_s.unwrap_or(DEFAULT_EVERY_S);
    let online = exact.variant(&format!("--every-s {every_s}"), |s| {
        s.radio.estimate = Some(scenario::Estimate {
            measurements: None,
            samples: None,
            online: Some(scenario::Online { every_s }),
            noise_std_db: noise,
            confidence_k: 0.0,
        });
    })?;
    let options = run.options(&exact, 3 + levels.len(), false)?;
    let mut staging = Staging::new(&out, &OUTPUTS)?;
    if let Some(p) = &args.scenario {
        staging = staging.refuse_inputs(&output::Inputs::of_scenario(p))?;
    }
    let bar = progress::trials_bar(options.trials * (3 + levels.len() as u64), "knowledge");
    let mean_se = |world: &World, method: Method| -> Result<Vec<f64>, Error> {
        let r = experiment::run(
            world,
            &[method],
            &options,
            |_, o| o.mean_se(),
            || bar.inc(1),
        )
        .inspect_err(|_| bar.finish_and_clear())?;
        Ok(r.per_trial.into_iter().flatten().collect())
    };
    let astar = mean_se(&exact, Method::ASTAR)?;
    let known = mean_se(&exact, Method::PROPOSED)?;
    let g = exact.geometry();
    let free = exact.planning_map().free_mask();
    let free_area = free.iter().filter(|&&f| f).count() as f64 * g.step_m() * g.step_m();
    let dc = exact.radio_config().decorrelation_m;
    let gain = |se: &[f64]| GainEstimate::paired(se.iter().copied().zip(astar.iter().copied()));
    let mut rows = vec![Row {
        level: "exact".into(),
        samples: None,
        density: f64::INFINITY,
        online_cells: None,
        rmse_db: 0.0,
        coverage: 1.0,
        mean_se: mean(&known),
        gain: gain(&known),
        lost: None,
    }];
    // The estimate against the truth over the free cells of the metric
    // trials: (sum of squared errors, cells within ±2σ*, cells).
    let score = |truth: &radio::RadioGrid, e: &qosnav::Estimated, tally: &mut (f64, u64, u64)| {
        let std = e.std_db.as_deref().unwrap_or_default();
        let truth = nav_core::RadioMap::snr_db_cells(truth);
        for k in (0..g.len()).filter(|&k| free[k]) {
            let d = truth[k] - e.snr_db[k];
            tally.0 += d * d;
            tally.1 += u64::from(d.abs() <= 2.0 * std[k]);
            tally.2 += 1;
        }
    };
    let lost_against_known = |se: &[f64]| {
        let mut lost = Paired::default();
        for (a, b) in se.iter().zip(&known) {
            lost.push(*a, *b);
        }
        lost.estimate()
    };
    for (level, n, world) in &levels {
        let se = mean_se(world, Method::PROPOSED)?;
        let mut tally = (0.0, 0u64, 0u64);
        for trial in 0..METRIC_TRIALS.min(options.trials) {
            let truth = world.radio_map(options.seed, trial, true)?;
            let e = world
                .estimate_given(options.seed, trial, &truth, true)?
                .ok_or("a level without an estimate")?;
            score(&truth, &e, &mut tally);
        }
        let n = n.unwrap_or(0);
        let cells = tally.2.max(1) as f64;
        rows.push(Row {
            level: level.clone(),
            samples: Some(n),
            online_cells: None,
            density: n as f64 * dc * dc / free_area,
            rmse_db: (tally.0 / cells).sqrt(),
            coverage: tally.1 as f64 / cells,
            mean_se: mean(&se),
            gain: gain(&se),
            lost: Some(lost_against_known(&se)),
        });
    }
    // The online fleet: what it learned by the end of each metric trial
    // (the proposed method's fleet, as `qosnav estimate` shows it).
    let se = mean_se(&online, Method::PROPOSED)?;
    let (mut tally, mut measured) = ((0.0, 0u64, 0u64), 0usize);
    let metric_trials = METRIC_TRIALS.min(options.trials);
    for trial in 0..metric_trials {
        let truth = online.radio_map(options.seed, trial, true)?;
        let (_, e) = experiment::learn_one(&online, Method::PROPOSED, &options, trial)?;
        score(&truth, &e, &mut tally);
        // Every report measures every station: station 0's bins are the cells.
        measured += e.measurements.of_station(0);
    }
    let cells = tally.2.max(1) as f64;
    let n = measured as f64 / metric_trials.max(1) as f64;
    rows.push(Row {
        level: format!("online every {every_s} s"),
        samples: None,
        online_cells: Some(n),
        density: n * dc * dc / free_area,
        rmse_db: (tally.0 / cells).sqrt(),
        coverage: tally.1 as f64 / cells,
        mean_se: mean(&se),
        gain: gain(&se),
        lost: Some(lost_against_known(&se)),
    });
    bar.finish_and_clear();
    let sigma = exact.radio_config().shadowing_std_db;
    staging.write("knowledge.csv", &csv(&rows, sigma))?;
    figure(&staging, &rows, sigma)?;
    staging.commit()?;
    for r in &rows {
        let lost = r.lost.as_ref().map_or(String::from("-"), |d| {
            format!("{:+.4} ({:+.4}..{:+.4})", d.mean, d.ci95_low, d.ci95_high)
        });
        output::stderr_line(format_args!(
            "{:>7}: gain {:+.2} % ({:+.2}..{:+.2}), SE lost {lost}, RMSE {:.2} dB ({:.2} σ), within ±2σ* {:.1} %",
            r.level,
            r.gain.estimate,
            r.gain.ci95_low,
            r.gain.ci95_high,
            r.rmse_db,
            r.rmse_db / sigma,
            100.0 * r.coverage
        ));
    }
    output::stderr_line(format_args!("files in {}", out.display()));
    Ok(())
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

fn csv(rows: &[Row], sigma: f64) -> String {
    let mut s = String::from(
        "level,samples,density,rmse_db,rmse_over_sigma,coverage_2sigma,mean_se_bps_hz,\
         gain_percent,gain_ci95_low,gain_ci95_high,se_lost_mean,se_lost_ci95_low,se_lost_ci95_high,gain_kept,measured_cells\n",
    );
    let exact = rows.first().map_or(f64::NAN, |r| r.gain.estimate);
    for r in rows {
        let lost =
            |f: fn(&Difference) -> f64| r.lost.as_ref().map_or(String::new(), |d| f(d).to_string());
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            field(&r.level),
            r.samples.map_or(String::new(), |n| n.to_string()),
            r.density,
            r.rmse_db,
            r.rmse_db / sigma,
            r.coverage,
            r.mean_se,
            r.gain.estimate,
            r.gain.ci95_low,
            r.gain.ci95_high,
            lost(|d| d.mean),
            lost(|d| d.ci95_low),
            lost(|d| d.ci95_high),
            r.gain.estimate / exact,
            r.online_cells
                .or(r.samples.map(|n| n as f64))
                .map_or(String::new(), |n| n.to_string()),
        );
    }
    s
}

fn figure(to: &Staging, rows: &[Row], sigma: f64) -> Result<(), Error> {
    Ok(render(
        to,
        "knowledge",
        (1000, 440),
        |r| draw(r, rows, sigma),
        |r| draw(r, rows, sigma),
    )?)
}

/// Left: the gain with its interval against log10 N, the exact map's and
/// the prior's as horizontal lines. Right: RMSE/σ against the density.
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, rows: &[Row], sigma: f64) -> R {
    t!(root.fill(&WHITE));
    let (left, right) = root.split_horizontally(500);
    let measured: Vec<&Row> = rows
        .iter()
        .filter(|r| r.samples.is_some_and(|n| n > 0))
        .collect();
    let xs: Vec<f64> = measured
        .iter()
        .filter_map(|r| r.samples.map(|n| (n as f64).log10()))
        .collect();
    let (x_lo, x_hi) = xs.iter().fold((0.5f64, 3.5f64), |(a, b), &x| {
        (a.min(x - 0.2), b.max(x + 0.2))
    });
    let gains: Vec<f64> = rows
        .iter()
        .flat_map(|r| [r.gain.ci95_low, r.gain.ci95_high])
        .collect();
    let (g_lo, g_hi) = gains
        .iter()
        .fold((0.0f64, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    let pow10 = |x: &f64| format!("{:.0}", 10f64.powf(*x));
    let mut chart = chart_with_x_labels(
        &left,
        "DP's SE gain over A* against measurements",
        x_lo..x_hi,
        (g_lo - 1.0)..(g_hi + 1.0),
        ("measurements per trial, N", "gain [%]"),
        Some(&pow10),
    )?;
    let colour = draw::colour(&Method::PROPOSED);
    let points: Vec<(f64, f64)> = measured
        .iter()
        .filter_map(|r| r.samples.map(|n| ((n as f64).log10(), r.gain.estimate)))
        .collect();
    t!(chart.draw_series(LineSeries::new(points.clone(), colour.stroke_width(2))));
    t!(chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, colour.filled()))));
    for r in &measured {
        if let Some(n) = r.samples {
            let x = (n as f64).log10();
            t!(chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, r.gain.ci95_low), (x, r.gain.ci95_high)],
                colour.stroke_width(1),
            ))));
        }
    }
    for (r, style) in rows
        .iter()
        .filter(|r| r.samples.is_none_or(|n| n == 0))
        .zip([BLACK, RGBColor(150, 150, 150), RGBColor(0, 140, 70)])
    {
        t!(chart.draw_series(std::iter::once(PathElement::new(
            vec![(x_lo, r.gain.estimate), (x_hi, r.gain.estimate)],
            style.stroke_width(1),
        ))));
        t!(chart.draw_series(std::iter::once(Text::new(
            format!("{} {:+.1} %", r.level, r.gain.estimate),
            // The online fleet's label below its line, clear of the
            // exact map's, which lies close above it.
            if r.online_cells.is_some() {
                (x_lo + 0.05, r.gain.estimate - 0.1)
            } else {
                (x_lo + 0.05, r.gain.estimate + 0.3)
            },
            (FONT, 14),
        ))));
    }
    let dens: Vec<(f64, f64)> = measured
        .iter()
        .map(|r| (r.density.log10(), r.rmse_db / sigma))
        .collect();
    let online: Vec<(&Row, (f64, f64))> = (rows.iter())
        .filter(|r| r.online_cells.is_some_and(|n| n > 0.0))
        .map(|r| (r, (r.density.log10(), r.rmse_db / sigma)))
        .collect();
    let (d_lo, d_hi) = (dens.iter().chain(online.iter().map(|(_, p)| p)))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (d_lo, d_hi) = if d_lo.is_finite() {
        (d_lo - 0.2, d_hi + 0.2)
    } else {
        (-1.0, 1.0)
    };
    let pow = |x: &f64| format!("{:.2}", 10f64.powf(*x));
    let mut chart = chart_with_x_labels(
        &right,
        "Estimate's RMSE over σ against density",
        d_lo..d_hi,
        0.0..1.1,
        ("N d_c² / free area", "RMSE / σ"),
        Some(&pow),
    )?;
    t!(chart.draw_series(LineSeries::new(dens.clone(), colour.stroke_width(2))));
    t!(chart.draw_series(dens.iter().map(|&p| Circle::new(p, 4, colour.filled()))));
    // The online fleet at the density of the cells it measured.
    let green = RGBColor(0, 140, 70);
    for &(r, p) in &online {
        t!(chart.draw_series(std::iter::once(TriangleMarker::new(p, 7, green.filled()))));
        t!(chart.draw_series(std::iter::once(Text::new(
            r.level.clone(),
            (p.0 - 0.55, p.1 + 0.1),
            (FONT, 14),
        ))));
    }
    Ok(())
}
