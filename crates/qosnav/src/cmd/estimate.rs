//! `qosnav estimate`: the kriging estimate of one trial's radio map from the
//! measurements of the scenario's `radio.estimate` (docs/model.md §1, "Maps
//! learned from measurements"), as CSV, and how far it is from the truth.
//! With `online`, what the proposed method's fleet has learned by the end of
//! the trial ("The online fleet").

use nav_core::{RadioMap, se_from_snr_db};
use qosnav::{Error, output};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scenario file (JSON), with a `radio.estimate` section.
    #[arg(long)]
    pub scenario: PathBuf,
    /// The run seed S: the map is trial K's of a run seeded S.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The trial K.
    #[arg(long, default_value_t = 0)]
    pub trial: u64,
    /// Write the CSV here (and the estimate's errors on stdout) instead of
    /// the CSV on stdout.
    #[arg(long, value_parser = qosnav::cli::file_path)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &Args) -> Result<(), Error> {
    if let Some(out) = &args.out {
        output::Inputs::of_scenario(&args.scenario).check("--out", out)?;
    }
    let mut outputs = output::Outputs::new();
    let csv = args.out.as_deref().map(|p| outputs.stage(p)).transpose()?;
    let world = qosnav::World::new(qosnav::Scenario::load(&args.scenario)?)?;
    let truth = world.radio_map(args.seed, args.trial, true)?;
    let qosnav::experiment::TrialEstimate {
        estimate,
        learned_over_s: learned,
    } = qosnav::experiment::estimate(&world, args.seed, args.trial)?;
    let std = estimate.std_db.as_deref().unwrap_or_default();
    let g = world.geometry();
    let free = world.planning_map().free_mask();
    let fill = |w: &mut dyn std::io::Write| {
        writeln!(w, "x_m,y_m,snr_db,snr_std_db,se_bps_hz,free")?;
        for k in 0..g.len() {
            let c = world.to_map(g.centre(g.cell(k)));
            let snr = estimate.snr_db[k];
            writeln!(
                w,
                "{},{},{},{},{},{}",
                c.x,
                c.y,
                snr,
                std[k],
                se_from_snr_db(snr),
                u8::from(free[k])
            )?;
        }
        Ok(())
    };
    let Some(csv) = csv else {
        return Ok(output::stdout(fill)?);
    };
    csv.write(fill)?;
    outputs.commit()?;
    // How good the estimate is, over the free cells (docs/model.md §1).
    let prior = world.radio_map(args.seed, args.trial, false)?;
    let (truth, prior) = (truth.snr_db_cells(), prior.snr_db_cells());
    let (mut sq, mut sq_prior, mut inside, mut n) = (0.0, 0.0, 0usize, 0usize);
    for k in (0..g.len()).filter(|&k| free[k]) {
        let d = truth[k] - estimate.snr_db[k];
        sq += d * d;
        sq_prior += (truth[k] - prior[k]).powi(2);
        inside += usize::from(d.abs() <= 2.0 * std[k]);
        n += 1;
    }
    let n_f = n.max(1) as f64;
    output::stdout(|w| {
        writeln!(
            w,
            "estimate: {}; over {n} free cells RMSE {:.3} dB (the prior without shadowing: {:.3} dB); truth within ±2σ* in {:.1} % of them",
            match learned {
                Some(end_s) => format!(
                    "learned online by the proposed method's fleet over {end_s} s, its reports in {} cells",
                    estimate.measurements.of_station(0)
                ),
                None => format!("{} measurements", estimate.measurements.points.len()),
            },
            (sq / n_f).sqrt(),
            (sq_prior / n_f).sqrt(),
            100.0 * inside as f64 / n_f
        )
    })?;
    Ok(())
}
