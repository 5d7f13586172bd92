use nav_core::{AgentId, DVec2, NoReservations, Num, PlanRequest};
use qosnav::{Error, GlobalKind, output};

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
    let world = match args.slack {
        Some(slack) => world.variant("--slack", |s| s.planning.slot_slack = slack)?,
        None => world,
    };
    // A planner aimed at QoS plans as AGV 0 alone in the hall, against the
    // scenario's requirement (docs/model.md §3, "The QoS planners").
    if args.planner.aims_at_qos() && world.scenario().qos.is_none() {
        return Err(Error::Usage(format!(
            "--planner: {} aims at a required rate, and the scenario has no qos section",
            args.planner.name()
        )));
    }
    let planner = world.global_planner(args.planner);
    let map = world.planning_map();
    // --from and --to are in the map frame, the engines' frame has the
    // area's corner at (0, 0) (docs/model.md §2).
    let (from, to) = (world.from_map(args.from), world.from_map(args.to));
    let request = PlanRequest {
        start: from,
        goal: to,
        t0_s: 0.0,
        agent: AgentId(0),
    };
    // g(u) moves a point that is merely too near an obstacle to the nearest
    // free cell (docs/model.md §2); a point inside an obstacle is a mistake,
    // and so is one outside the area, said in the map frame the user wrote.
    let g = world.geometry();
    for (flag, p, given) in [("--from", from, args.from), ("--to", to, args.to)] {
        if !g.contains(p) {
            let (lo, hi) = (
                world.to_map(DVec2::ZERO),
                world.to_map(DVec2::new(g.width_m(), g.height_m())),
            );
            return Err(Error::Usage(format!(
                "{flag} ({}, {}) m is outside the area [{}, {}] x [{}, {}] m",
                Num(given.x),
                Num(given.y),
                Num(lo.x),
                Num(hi.x),
                Num(lo.y),
                Num(hi.y)
            )));
        }
        if map.exact_obstacle_distance(p) <= 0.0 {
            return Err(Error::Usage(format!(
                "{flag} ({}, {}) m is inside an obstacle",
                given.x, given.y
            )));
        }
    }
    let plan = planner.plan(&request, map, &radio, &NoReservations)?;
    let json = PlanJson {
        planner: planner.name(),
        slots: plan.slots(),
        slot_s: plan.slot_s,
        objective: plan.objective,
        cells: plan
            .points(&world.geometry())
            .map(|p| world.to_map(p))
            .map(|p| [p.x, p.y])
            .collect(),
    };
    let text = serde_json::to_string(&json).map_err(|e| Error::Usage(e.to_string()))?;
    output::stdout(|w| writeln!(w, "{text}"))?;
    Ok(())
}

/// The plan output of docs/model.md §7, fields in its order.
#[derive(serde::Serialize)]
struct PlanJson<'a> {
    planner: &'a str,
    slots: usize,
    slot_s: f64,
    objective: f64,
    cells: Vec<[f64; 2]>,
}
