use nav_core::RadioMap;
use qosnav::{Error, output};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub map: super::MapArgs,
    /// Write the CSV here instead of stdout.
    #[arg(long, value_parser = qosnav::cli::file_path)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &Args) -> Result<(), Error> {
    // Staged before the map is made, so a bad --out fails at once.
    if let Some(out) = &args.out {
        output::Inputs::of_scenario(&args.map.scenario).check("--out", out)?;
    }
    let mut outputs = output::Outputs::new();
    let csv = args.out.as_deref().map(|p| outputs.stage(p)).transpose()?;
    let (world, map) = args.map.load()?;
    let g = world.geometry();
    let free = world.planning_map().free_mask();
    let (snr, se) = (map.snr_db_cells(), map.se_cells());
    // With one base station every cell is served by it: the column would say
    // nothing, and the paper's map keeps its five columns (docs/model.md §7).
    let serving = (map.network().links().len() > 1).then(|| map.serving_cells());
    let fill = |w: &mut dyn std::io::Write| {
        let extra = if serving.is_some() { ",serving_bs" } else { "" };
        writeln!(w, "x_m,y_m,snr_db,se_bps_hz,free{extra}")?;
        // Index order is j outer, i inner: the row order of docs/model.md §7.
        for k in 0..g.len() {
            let c = world.to_map(g.centre(g.cell(k)));
            // `{}` prints the shortest text that reads back to the same f64,
            // so sums over the CSV equal sums over the map.
            write!(
                w,
                "{},{},{},{},{}",
                c.x,
                c.y,
                snr[k],
                se[k],
                u8::from(free[k])
            )?;
            match serving {
                Some(s) => writeln!(w, ",{}", s[k])?,
                None => writeln!(w)?,
            }
        }
        Ok(())
    };
    match csv {
        Some(csv) => {
            csv.write(fill)?;
            outputs.commit()?;
        }
        None => output::stdout(fill)?,
    }
    Ok(())
}
