use nav_core::Num;
use qosnav::guarantee::RoadmapReport;
use qosnav::{Error, Scenario, World, output};
use scenario::Obstacle;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scenario file (JSON).
    #[arg(long)]
    pub scenario: PathBuf,
}

pub fn run(args: &Args) -> Result<(), Error> {
    let world = World::new(Scenario::load(&args.scenario)?)?;
    let s = world.scenario();
    let g = world.geometry();
    let count = |f: fn(&Obstacle) -> bool| s.obstacles.iter().filter(|o| f(o)).count();
    let free = world
        .planning_map()
        .free_mask()
        .iter()
        .filter(|f| **f)
        .count();
    // Every scenario, whatever its coordination: the roadmap is what
    // `--coordination priority` would move on (docs/model.md §5, §7).
    let roadmap = RoadmapReport::of(&world)?;
    let keepout = s
        .layout
        .as_ref()
        .and_then(|l| l.keepout.as_ref())
        .map(|k| keepout_line(&world, k))
        .transpose()?;
    output::stdout(|w| {
        writeln!(
            w,
            "scenario: {}",
            if s.name.is_empty() {
                "(unnamed)"
            } else {
                &s.name
            }
        )?;
        writeln!(
            w,
            "area: {} m x {} m, {} x {} cells of {} m",
            g.width_m(),
            g.height_m(),
            g.nx(),
            g.ny(),
            g.step_m()
        )?;
        if let Some(layout) = &s.layout {
            let o = world.origin();
            let pixels = world.planning_map_grid().pixels();
            writeln!(
                w,
                "map: {} ({} x {} pixels of {} m, {} obstacle pixels, unknown pixels {}), origin ({}, {}) m",
                layout.ros_map,
                pixels.map_or(0, |p| p.size().0),
                pixels.map_or(0, |p| p.size().1),
                pixels.map_or(0.0, |p| p.pixel_m()),
                pixels.map_or(0, |p| p.blocked_count()),
                match layout.unknown {
                    scenario::UnknownPixels::Obstacle => "obstacles",
                    scenario::UnknownPixels::Free => "free",
                },
                o.x,
                o.y
            )?;
            if let Some(p) = pixels {
                let image = p.extent_m();
                let beyond = (g.width_m() - image.x, g.height_m() - image.y);
                if beyond.0 > 0.0 || beyond.1 > 0.0 {
                    writeln!(
                        w,
                        "grid over the map: {:.3} m beyond the image in x and {:.3} m in y, to whole cells, count as unknown pixels ({})",
                        beyond.0.max(0.0),
                        beyond.1.max(0.0),
                        match layout.unknown {
                            scenario::UnknownPixels::Obstacle => "obstacles",
                            scenario::UnknownPixels::Free => "free",
                        }
                    )?;
                }
            }
            if let Some(line) = &keepout {
                writeln!(w, "{line}")?;
            }
            if let Some(speed) = &layout.speed {
                let f = &layout.speed_filter;
                let kind = match f.kind {
                    scenario::SpeedLimitKind::Percent => "percent",
                    scenario::SpeedLimitKind::Absolute => "absolute",
                };
                let zones = world.planning_map_grid().speed_zones();
                writeln!(
                    w,
                    "speed zones: {speed} (type {kind}, base {}, multiplier {}): {}",
                    Num(f.base),
                    Num(f.multiplier),
                    match zones {
                        Some(z) => format!(
                            "{} pixels limited, the slowest to {} % of the AGVs' speed and yaw-rate limits",
                            z.limited_pixels(),
                            Num(100.0 * z.smallest())
                        ),
                        None => "no pixel limits the speed".into(),
                    }
                )?;
            }
        }
        writeln!(
            w,
            "obstacles: {} ({} rectangles, {} circles, {} polygons)",
            s.obstacles.len(),
            count(|o| matches!(o, Obstacle::Rectangle { .. })),
            count(|o| matches!(o, Obstacle::Circle { .. })),
            count(|o| matches!(o, Obstacle::Polygon { .. })),
        )?;
        writeln!(
            w,
            "free cells: {free} of {} (clearance {} m)",
            g.len(),
            s.planning.hit_distance_m + s.planning.safety_margin_m
        )?;
        writeln!(
            w,
            "transport points: {} (all free and reachable from one another)",
            s.transport_points.len()
        )?;
        writeln!(w, "{}", roadmap.line())?;
        let stations = s.stations();
        if let Some(im) = &s.radio.import {
            writeln!(
                w,
                "radio map: imported from {}; {} of its cells without coverage, floored at {} dB path gain",
                im.path.as_slice().join(", "),
                world.floored_import_cells(),
                Num(im.floor_db)
            )?;
        }
        if let Some(e) = &s.radio.estimate {
            // What the planners know (docs/model.md §1, "Maps learned from
            // measurements"); a file's measurements were read and checked.
            let source = match (&e.measurements, e.samples) {
                _ if e.online.is_some() => format!(
                    "every AGV's reports at each sampling time, updated every {} s (the prior until the first update)",
                    Num(e.online.map_or(0.0, |o| o.every_s))
                ),
                (Some(path), _) => format!(
                    "the {} measurements of {path}",
                    world.measurements_in_file()
                ),
                (None, Some(0)) => "the prior alone (no measurement)".to_string(),
                (None, n) => format!(
                    "{} measurements at random free cells per trial",
                    n.unwrap_or(0)
                ),
            };
            writeln!(
                w,
                "radio estimate: the planners plan on the kriging estimate from {source}, noise {} dB, confidence k {}",
                Num(e.noise_std_db),
                Num(e.confidence_k)
            )?;
        }
        if let [bs] = stations.as_slice() {
            writeln!(
                w,
                "base station: ({}, {}) m, {} m high; {} AGVs",
                bs.x_m, bs.y_m, bs.height_m, s.agvs.count
            )
        } else {
            let list: Vec<String> = (stations.iter())
                .map(|bs| format!("({}, {}) m", bs.x_m, bs.y_m))
                .collect();
            writeln!(
                w,
                "base stations: {} at {}; {} AGVs",
                stations.len(),
                list.join(", "),
                s.agvs.count
            )
        }
    })?;
    if let Some(warning) = roadmap.disconnected_warning() {
        output::stderr_line(format_args!("qosnav: warning: {warning}"));
    }
    Ok(())
}

/// What a keepout mask adds to the map: its occupied pixels, read again
/// here (the world keeps only their union with the map's).
fn keepout_line(world: &World, keepout: &str) -> Result<String, Error> {
    let folder = world.scenario().base_dir.clone().unwrap_or_default();
    let mask = ros_map::load(&folder.join(keepout), scenario::limits::MAX_MAP_PIXELS)
        .map_err(|e| Error::Usage(format!("layout.keepout: {e}")))?;
    let kept_out = mask
        .values
        .iter()
        .filter(|&&v| v == ros_map::OCCUPIED)
        .count();
    Ok(format!(
        "keepout: {keepout} ({kept_out} occupied pixels, obstacles for planning and the DWA)"
    ))
}
