//! Measures how the window's sample counts trade tracking quality for cost,
//! the measurement behind `DwaConfig::default()`'s counts.
//!
//! The scenes: the pillar of `follow_trajectory`, a zig-zag of 45°, 90° and
//! 135° turns, 40 random polylines of straight and diagonal legs, and 20
//! pairs of AGVs meeting head-on on rows 0 to 1.5 m apart, all in an open
//! hall. Run with `cargo run --release -p dwa-planner --example sample_counts [VxW ...]`.

mod support;

use std::time::Instant;

use dwa_planner::{Dwa, DwaConfig};
use nav_core::seed::mix64;
use nav_core::{DVec2, GridGeometry, PlanningMap, Trajectory};
use qosnav_fixtures::doubles::Counting;
use qosnav_fixtures::paths::trajectory;
use qosnav_fixtures::pillar::{PillarMap, pillar_scene};
use support::{Run, drive};

/// Distance from `p` to the polyline through the trajectory's cell centres.
fn deviation(p: DVec2, path: &Trajectory, g: &GridGeometry) -> f64 {
    let pts: Vec<DVec2> = path.points(g).collect();
    pts.windows(2)
        .map(|s| {
            let (a, ab) = (s[0], s[1] - s[0]);
            let t = if ab == DVec2::ZERO {
                0.0
            } else {
                ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
            };
            p.distance(a + t * ab)
        })
        .fold(p.distance(pts[0]), f64::min)
}

/// A random path of `legs` straight or diagonal legs of 4 to 15 cells in a
/// 60 x 60 cell hall, kept 4 cells from its border.
fn random_path(seed: u64, legs: usize) -> Trajectory {
    let mut z = seed;
    let mut draw = |n: u64| {
        z = mix64(z);
        z % n
    };
    let mut at = (4 + draw(52) as u32, 4 + draw(52) as u32);
    let mut corners = vec![at];
    for _ in 0..legs {
        let (di, dj) = [
            (1, 0),
            (1, 1),
            (0, 1),
            (-1, 1),
            (-1, 0),
            (-1, -1),
            (0, -1),
            (1, -1),
        ][draw(8) as usize];
        let len = 4 + draw(12) as i64;
        let clamp = |x: u32, d: i64| (i64::from(x) + d * len).clamp(4, 55) as u32;
        let next = (clamp(at.0, di), clamp(at.1, dj));
        // Clamping may bend a diagonal leg; keep only legs that stay straight
        // or diagonal, as a global planner's moves are.
        let (ai, aj) = (next.0.abs_diff(at.0), next.1.abs_diff(at.1));
        if next != at && (ai == 0 || aj == 0 || ai == aj) {
            corners.push(next);
            at = next;
        }
    }
    trajectory(&corners, &[])
}

/// The sample counts to compare: the arguments, each `VxW` (e.g. `9x9`), or
/// by default a ladder from 3 x 3 to 31 x 31 and two lopsided grids.
fn counts() -> Result<Vec<(usize, usize)>, String> {
    let given: Vec<String> = std::env::args().skip(1).collect();
    if given.is_empty() {
        let square = [3, 5, 7, 9, 11, 15, 21, 31].map(|n| (n, n));
        return Ok(square.into_iter().chain([(7, 15), (15, 7)]).collect());
    }
    given
        .iter()
        .map(|a| {
            let (v, w) = a.split_once('x').ok_or(format!("expected VxW, got {a}"))?;
            let n = |s: &str| s.parse::<usize>().map_err(|e| format!("{a}: {e}"));
            Ok((n(v)?, n(w)?))
        })
        .collect()
}

/// Sums over every run of one choice of sample counts.
#[derive(Default)]
struct Tally {
    runs: usize,
    lag_sum: f64,
    samples: usize,
    deviation_sum: f64,
    normalised_sum: f64,
    finished: usize,
    clearance: f64,
    close_calls: usize,
    queries: u64,
    decisions: usize,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (pillar_map, pillar_path) = pillar_scene();
    let hall = GridGeometry::new(30.0, 30.0, 0.5).expect("a whole number of cells");
    let open = PillarMap::new(hall, Vec::new());
    let zigzag = trajectory(
        &[(4, 4), (24, 4), (34, 14), (34, 34), (14, 54), (4, 54)],
        &[],
    );
    let mut scenes: Vec<(&dyn PlanningMap, Vec<Trajectory>)> =
        vec![(&pillar_map, vec![pillar_path]), (&open, vec![zigzag])];
    for k in 0..200 {
        scenes.push((&open, vec![random_path(k, 4)]));
    }
    for offset in 0..20u32 {
        let (row, apart) = (10 + 2 * offset, 1 + offset % 3);
        let east = trajectory(&[(4, row), (55, row)], &[]);
        let west = trajectory(&[(55, row + apart), (4, row + apart)], &[]);
        scenes.push((&open, vec![east, west]));
    }

    println!(
        "v x w   | lag m | max dev m | arrival/tau | unfinished | clearance m | <1 m | queries | us/decision"
    );
    for (nv, nw) in counts()? {
        let dwa = Dwa::new(DwaConfig {
            v_samples: nv,
            omega_samples: nw,
            ..DwaConfig::default()
        })?;
        let dt = dwa.config().sampling_time_s;
        let mut t = Tally {
            clearance: f64::INFINITY,
            ..Tally::default()
        };
        let started = Instant::now();
        for (map, paths) in &scenes {
            let limit = 5.0 * paths.iter().map(|p| p.travel_time_s()).fold(0.0, f64::max);
            // The planner's obstacle-distance queries: what a costlier map
            // would add per decision.
            let counted = Counting::new(*map);
            let runs: Vec<Run> = drive(&dwa, &counted, paths, limit);
            t.queries += counted.fast_calls();
            let g = *map.geometry();
            for (run, path) in runs.iter().zip(paths) {
                t.runs += 1;
                t.decisions += run.states.len() - 1;
                let mut worst = 0.0f64;
                for (n, s) in run.states.iter().enumerate() {
                    let p = s.pose.position;
                    t.lag_sum += p.distance(g.centre(path.cell_due(n as f64 * dt)));
                    t.samples += 1;
                    worst = worst.max(deviation(p, path, &g));
                    t.clearance = t.clearance.min(map.exact_obstacle_distance(p));
                }
                t.deviation_sum += worst;
                if let Some(a) = run.arrival_s {
                    t.normalised_sum += a / path.travel_time_s();
                    t.finished += 1;
                }
            }
            for (a, b) in runs.iter().zip(runs.iter().skip(1)) {
                let near = |(x, y): (&nav_core::AgvState, &nav_core::AgvState)| {
                    x.pose.position.distance(y.pose.position) < 1.0
                };
                t.close_calls += a.states.iter().zip(&b.states).filter(|&p| near(p)).count();
            }
        }
        let us = started.elapsed().as_secs_f64() * 1e6 / t.decisions as f64;
        println!(
            "{nv:>2} x {nw:<2} | {:>5.3} | {:>9.3} | {:>11.3} | {:>10} | {:>11.3} | {:>4} | {:>7.1} | {:>11.2}",
            t.lag_sum / t.samples as f64,
            t.deviation_sum / t.runs as f64,
            t.normalised_sum / t.finished.max(1) as f64,
            t.runs - t.finished,
            t.clearance,
            t.close_calls,
            t.queries as f64 / t.decisions as f64,
            us,
        );
    }
    Ok(())
}
