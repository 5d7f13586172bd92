//! Whether priority coordination's guarantee holds on a scenario's roadmap
//! (docs/model.md §5, "Priority coordination"): what `qosnav validate`
//! reports of the roadmap, and the one warning a priority run gives when
//! the conditions fail (docs/model.md §7).

use crate::{Coordination, Method, World, WorldError, output};
use fleet_sim::Conditions;
use nav_core::{DVec2, Num};
use std::fmt::Write as _;
use std::sync::Mutex;

/// Cut vertices named by position in a report; the rest are counted.
const NAMED_CUT_VERTICES: usize = 3;

/// Transport points named in the warning of a roadmap that does not connect
/// them; the rest are counted.
const NAMED_POINTS: usize = 3;

/// The roadmap of a world's priority coordination, read against the
/// guarantee's conditions for the scenario's AGV count.
#[derive(Clone, Debug, PartialEq)]
pub struct RoadmapReport {
    pub conditions: Conditions,
    pub agvs: usize,
    /// The first cut vertices (in vertex order), in the map frame.
    pub cut_positions: Vec<DVec2>,
    /// The name of transport point 0, and those of the transport points not
    /// in its piece of the roadmap, in point order.
    pub first_point: String,
    pub disconnected_points: Vec<String>,
    pub pitch_m: f64,
    /// How many AGVs may be on tasks at once (docs/model.md §5,
    /// "Admission"); `None`: no limit.
    pub max_active: Option<usize>,
}

impl RoadmapReport {
    /// Builds `world`'s roadmap (if not yet built) and reads its conditions.
    pub fn of(world: &World) -> Result<Self, WorldError> {
        let roadmap = world.roadmap()?;
        let conditions = roadmap.conditions();
        let cut_positions = conditions
            .cut_vertices
            .iter()
            .take(NAMED_CUT_VERTICES)
            .map(|&v| world.to_map(roadmap.position(v)))
            .collect();
        let components = roadmap.graph().components();
        let points = &world.scenario().transport_points;
        let piece = |k: usize| components[roadmap.point_vertex(k) as usize];
        let disconnected_points = (0..points.len())
            .filter(|&k| piece(k) != piece(0))
            .map(|k| name_of(&points[k].name, k))
            .collect();
        Ok(Self {
            conditions,
            agvs: world.scenario().agvs.count,
            cut_positions,
            first_point: name_of(&points[0].name, 0),
            disconnected_points,
            pitch_m: roadmap.pitch_m(),
            max_active: world.priority_config().max_active,
        })
    }

    /// Whether Causal-PIBT's reachability holds for the scenario's fleet.
    pub fn holds(&self) -> bool {
        self.conditions.hold_for(self.agvs)
    }

    /// The line `qosnav validate` prints, e.g. `roadmap (priority
    /// coordination, pitch 2 m): 812 vertices, 1490 edges; biconnected:
    /// yes; 30 AGVs < 812 vertices: the guarantee holds`.
    pub fn line(&self) -> String {
        let c = &self.conditions;
        let mut line = format!(
            "roadmap (priority coordination, pitch {} m): {} vertices, {} edges; ",
            Num(self.pitch_m),
            c.vertices,
            c.edges
        );
        if !c.points_connected {
            line.push_str("transport points not connected; ");
        }
        if c.cut_vertices.is_empty() {
            line.push_str("biconnected: yes; ");
        } else {
            let _ = write!(line, "biconnected: no, {}; ", self.cut_vertices());
        }
        if c.spaced() {
            line.push_str("edges D_hit apart: yes; ");
        } else {
            let _ = write!(line, "edges D_hit apart: no, {}; ", self.spacing());
        }
        let _ = write!(line, "{}: ", self.agvs_against_vertices());
        line.push_str(if self.holds() {
            "the guarantee holds"
        } else {
            "the guarantee does not hold"
        });
        if let Some(limit) = self.max_active.filter(|&m| m < self.agvs) {
            let _ = write!(
                line,
                "; admission: at most {limit} of the {} AGVs on tasks at once",
                self.agvs
            );
        }
        line
    }

    /// Why the guarantee does not hold, `None` when it does: every failed
    /// condition, joined by "; ".
    pub fn failed_conditions(&self) -> Option<String> {
        if self.holds() {
            return None;
        }
        let c = &self.conditions;
        let mut reasons = Vec::new();
        if !c.points_connected {
            reasons.push(format!(
                "the roadmap does not connect {}",
                self.disconnected()
            ));
        }
        if !c.cut_vertices.is_empty() {
            reasons.push(self.cut_vertices());
        }
        if !c.spaced() {
            reasons.push(format!("edges not D_hit apart: {}", self.spacing()));
        }
        if self.agvs >= c.vertices {
            reasons.push(self.agvs_against_vertices());
        }
        Some(reasons.join("; "))
    }

    /// How the roadmap's edges fail the clearance, e.g. `closest 0.62 m < 1
    /// m, 3 edges without a release`.
    fn spacing(&self) -> String {
        let c = &self.conditions;
        let mut parts = Vec::new();
        if c.closest_m < c.clearance_m {
            parts.push(format!(
                "closest {} m < {} m",
                Num((c.closest_m * 100.0).round() / 100.0),
                Num(c.clearance_m)
            ));
        }
        if c.unreleasable > 0 {
            parts.push(format!(
                "{} edge{} without a release",
                c.unreleasable,
                if c.unreleasable == 1 { "" } else { "s" }
            ));
        }
        parts.join(", ")
    }

    /// The warning of a scenario whose transport points are not all on one
    /// piece of the roadmap, `None` when they are.
    pub fn disconnected_warning(&self) -> Option<String> {
        (!self.conditions.points_connected).then(|| {
            format!(
                "the roadmap of priority coordination does not connect {} (fleet.roadmap_pitch_m {}): priority coordination cannot serve them",
                self.disconnected(),
                Num(self.pitch_m)
            )
        })
    }

    fn disconnected(&self) -> String {
        let names = &self.disconnected_points;
        let mut list: Vec<&str> = names
            .iter()
            .take(NAMED_POINTS)
            .map(String::as_str)
            .collect();
        let more = names.len().saturating_sub(NAMED_POINTS);
        let tail = format!("{more} more");
        if more > 0 {
            list.push(&tail);
        }
        format!(
            "transport point{} {} with {}",
            if names.len() == 1 { "" } else { "s" },
            list.join(", "),
            self.first_point
        )
    }

    fn cut_vertices(&self) -> String {
        let count = self.conditions.cut_vertices.len();
        let mut near: Vec<String> = self
            .cut_positions
            .iter()
            .map(|p| format!("({}, {}) m", Num(centimetres(p.x)), Num(centimetres(p.y))))
            .collect();
        if count > near.len() {
            near.push("...".to_string());
        }
        format!(
            "{count} cut vert{} (near {})",
            if count == 1 { "ex" } else { "ices" },
            near.join(", ")
        )
    }

    fn agvs_against_vertices(&self) -> String {
        let (agvs, vertices) = (self.agvs, self.conditions.vertices);
        format!(
            "{agvs} AGV{} {} {vertices} vertices",
            if agvs == 1 { "" } else { "s" },
            if agvs < vertices { "<" } else { ">=" }
        )
    }
}

/// `m` rounded to the centimetre: lattice vertices sit at irrational
/// positions, and "near" needs no more.
fn centimetres(m: f64) -> f64 {
    (m * 100.0).round() / 100.0
}

/// A transport point's name, or its field path when it has none.
fn name_of(name: &str, index: usize) -> String {
    if name.is_empty() {
        format!("transport_points[{index}]")
    } else {
        name.to_string()
    }
}

/// The warnings said so far in this process, so that a study of many runs on
/// one layout (a sweep's points, a trace after its run) says each once.
static SAID: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// When some of `methods` runs under priority coordination and the
/// guarantee's conditions fail on `world`'s roadmap (docs/model.md §5), one
/// warning line on stderr; the run goes on. Every run of trials passes here
/// ([`crate::experiment::run_each`], [`crate::experiment::run_one`]) before
/// its first trial, so the warning comes once per run, and an identical one
/// only once per process. Builds the roadmap, so a run that needs it fails
/// on it before any trial.
pub fn warn_if_not_guaranteed(world: &World, methods: &[Method]) -> Result<(), WorldError> {
    if !methods
        .iter()
        .any(|m| m.coordination == Coordination::Priority)
    {
        return Ok(());
    }
    let Some(failed) = RoadmapReport::of(world)?.failed_conditions() else {
        return Ok(());
    };
    let line = format!(
        "{}: warning: priority coordination's guarantee does not hold on this layout: {failed}; running anyway",
        program()
    );
    let mut said = SAID.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if !said.contains(&line) {
        output::stderr_line(&line);
        said.push(line);
    }
    Ok(())
}

/// The name the running binary was started under (`qosnav`, `xtask`), the
/// prefix of its messages.
fn program() -> String {
    std::env::args_os()
        .next()
        .and_then(|arg| {
            let path = std::path::PathBuf::from(arg);
            path.file_stem().map(|s| s.to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| "qosnav".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(vertices: usize, cut_vertices: usize, connected: bool, agvs: usize) -> RoadmapReport {
        RoadmapReport {
            conditions: Conditions {
                vertices,
                edges: 2 * vertices,
                points_connected: connected,
                cut_vertices: (0..cut_vertices as u32).collect(),
                clearance_m: 1.0,
                closest_m: if agvs == 4 { 0.625 } else { 1.5 },
                unreleasable: if agvs == 4 { 2 } else { 0 },
            },
            agvs,
            cut_positions: (0..cut_vertices.min(NAMED_CUT_VERTICES))
                .map(|k| DVec2::new(k as f64 + 0.25, 1.0 / 3.0))
                .collect(),
            first_point: "dock".to_string(),
            disconnected_points: if connected {
                Vec::new()
            } else {
                ["a", "b", "c", "d", "e"].map(String::from).to_vec()
            },
            pitch_m: 2.0,
            max_active: (agvs == 100).then_some(60),
        }
    }

    #[test]
    fn a_roadmap_that_meets_every_condition_holds() {
        let r = report(812, 0, true, 30);
        assert!(r.holds());
        assert_eq!(
            r.line(),
            "roadmap (priority coordination, pitch 2 m): 812 vertices, 1624 edges; biconnected: yes; edges D_hit apart: yes; 30 AGVs < 812 vertices: the guarantee holds"
        );
        assert_eq!(r.failed_conditions(), None);
        assert_eq!(r.disconnected_warning(), None);
    }

    #[test]
    fn a_fleet_above_its_admission_limit_is_told() {
        let r = report(812, 0, true, 100);
        assert_eq!(r.max_active, Some(60));
        assert!(r.line().ends_with(
            "100 AGVs < 812 vertices: the guarantee holds; admission: at most 60 of the 100 AGVs on tasks at once"
        ));
    }

    #[test]
    fn every_failed_condition_is_named() {
        let one = report(10, 1, true, 1);
        assert_eq!(
            one.line(),
            "roadmap (priority coordination, pitch 2 m): 10 vertices, 20 edges; biconnected: no, 1 cut vertex (near (0.25, 0.33) m); edges D_hit apart: yes; 1 AGV < 10 vertices: the guarantee does not hold"
        );
        let all = report(4, 5, false, 4);
        assert!(!all.holds());
        assert_eq!(
            all.line(),
            "roadmap (priority coordination, pitch 2 m): 4 vertices, 8 edges; transport points not connected; biconnected: no, 5 cut vertices (near (0.25, 0.33) m, (1.25, 0.33) m, (2.25, 0.33) m, ...); edges D_hit apart: no, closest 0.63 m < 1 m, 2 edges without a release; 4 AGVs >= 4 vertices: the guarantee does not hold"
        );
        assert_eq!(
            all.failed_conditions().as_deref(),
            Some(
                "the roadmap does not connect transport points a, b, c, 2 more with dock; 5 cut vertices (near (0.25, 0.33) m, (1.25, 0.33) m, (2.25, 0.33) m, ...); edges not D_hit apart: closest 0.63 m < 1 m, 2 edges without a release; 4 AGVs >= 4 vertices"
            )
        );
        assert_eq!(
            all.disconnected_warning().as_deref(),
            Some(
                "the roadmap of priority coordination does not connect transport points a, b, c, 2 more with dock (fleet.roadmap_pitch_m 2): priority coordination cannot serve them"
            )
        );
        // Too many AGVs alone.
        assert_eq!(
            report(3, 0, true, 3).failed_conditions().as_deref(),
            Some("3 AGVs >= 3 vertices")
        );
    }
}
