use grid::{OccupancyGrid, Shape};
use nav_core::{DVec2, GridGeometry, PlanningMap};
use scenario::{Obstacle, Scenario};

/// A scenario made concrete: the occupancy grid and everything derived from
/// the file that does not change between trials.
#[derive(Debug)]
pub struct World {
    pub scenario: Scenario,
    pub geometry: GridGeometry,
    pub grid: OccupancyGrid,
}

/// Which pair of planners drives the fleet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// DP global planner + DWA (the paper's proposal).
    Proposed,
    /// A* global planner + DWA (the paper's benchmark).
    Astar,
}

impl Method {
    pub const ALL: [Method; 2] = [Method::Proposed, Method::Astar];

    pub fn name(self) -> &'static str {
        match self {
            Method::Proposed => "proposed",
            Method::Astar => "astar",
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("obstacles[{index}]: {reason}")]
    Obstacle { index: usize, reason: String },
    #[error("{0}")]
    Grid(String),
    #[error(
        "transport_points[{index}]: ({x}, {y}) m is not free: the nearest obstacle is {distance:.3} m away, planning needs {clearance} m"
    )]
    TransportPointNotFree {
        index: usize,
        x: f64,
        y: f64,
        distance: f64,
        clearance: f64,
    },
}

/// Scenario obstacles as the grid crate's shapes.
fn shape_of(o: &Obstacle) -> Shape {
    match o {
        Obstacle::Rectangle {
            min_x_m,
            min_y_m,
            max_x_m,
            max_y_m,
            ..
        } => Shape::Rectangle {
            min: DVec2::new(*min_x_m, *min_y_m),
            max: DVec2::new(*max_x_m, *max_y_m),
        },
        Obstacle::Circle {
            centre_x_m,
            centre_y_m,
            radius_m,
            ..
        } => Shape::Circle {
            centre: DVec2::new(*centre_x_m, *centre_y_m),
            radius_m: *radius_m,
        },
        Obstacle::Polygon { vertices_m, .. } => Shape::ConvexPolygon {
            vertices: vertices_m.iter().map(|v| DVec2::new(v[0], v[1])).collect(),
        },
    }
}

impl World {
    /// Builds the occupancy grid and checks what needs it: every transport
    /// point must be free for global planning (eq. 5f), or no task could end
    /// there.
    pub fn new(scenario: Scenario) -> Result<World, WorldError> {
        let a = &scenario.area;
        let geometry = GridGeometry::new(a.width_m, a.height_m, a.grid_step_m)
            .map_err(|e| WorldError::Grid(format!("area: {e}")))?;
        let shapes: Vec<Shape> = scenario.obstacles.iter().map(shape_of).collect();
        let clearance = scenario.planning.hit_distance_m + scenario.planning.safety_margin_m;
        let grid = OccupancyGrid::new(geometry, &shapes, clearance).map_err(grid_error)?;
        for (index, t) in scenario.transport_points.iter().enumerate() {
            let p = DVec2::new(t.x_m, t.y_m);
            let distance = grid.exact_obstacle_distance(p);
            let free = grid
                .geometry()
                .cell_containing(p)
                .is_some_and(|c| grid.is_free(c));
            if distance < clearance || !free {
                return Err(WorldError::TransportPointNotFree {
                    index,
                    x: t.x_m,
                    y: t.y_m,
                    distance,
                    clearance,
                });
            }
        }
        Ok(World {
            scenario,
            geometry,
            grid,
        })
    }

    /// The transport points as positions.
    pub fn transport_points(&self) -> Vec<DVec2> {
        self.scenario
            .transport_points
            .iter()
            .map(|t| DVec2::new(t.x_m, t.y_m))
            .collect()
    }
}

fn grid_error(e: grid::GridError) -> WorldError {
    match e {
        grid::GridError::Obstacle { index, reason } => WorldError::Obstacle {
            index,
            reason: reason.to_string(),
        },
        other => WorldError::Grid(other.to_string()),
    }
}
