use nav_core::DVec2;
use qosnav::{Error, GlobalKind, output, planning};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub map: super::MapArgs,
    /// The global planner.
    #[arg(long, value_enum)]
    pub planner: GlobalKind,
    /// Start position, metres.
    // A point may start with a minus (`-5,5`), which clap would otherwise
    // take for a flag; the point's parser and the area check judge it.
    #[arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true)]
    pub from: DVec2,
    /// Goal position, metres.
    #[arg(long, value_name = "X,Y", value_parser = parse_point, allow_hyphen_values = true)]
    pub to: DVec2,
    /// DP slots N = ceil(slack · P); the scenario's by default.
    #[arg(long)]
    pub slack: Option<f64>,
}

fn parse_point(s: &str) -> Result<DVec2, String> {
    let (x, y) = s
        .split_once(',')
        .ok_or_else(|| format!("`{s}` is not X,Y (two numbers in metres, comma-separated)"))?;
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{t}` in `{s}` is not a finite number"))
    };
    Ok(DVec2::new(num(x)?, num(y)?))
}

pub fn run(args: &Args) -> Result<(), Error> {
    let (world, radio) = args.map.load()?;
    // With `radio.estimate` the planners know only the estimate
    // (docs/model.md §1, "Maps learned from measurements").
    let radio = match world.estimate_given(args.map.seed, args.map.trial, &radio, false)? {
        Some(e) => e.map,
        None => radio,
    };
    let world = match args.slack {
        Some(slack) => world.variant("--slack", |s| s.planning.slot_slack = slack)?,
        None => world,
    };
    let json = planning::plan(
        &world,
        &radio,
        args.planner,
        (args.from, args.to),
        planning::Names::CLI,
    )?;
    let text = serde_json::to_string(&json).map_err(|e| Error::Usage(e.to_string()))?;
    output::stdout(|w| writeln!(w, "{text}"))?;
    Ok(())
}
