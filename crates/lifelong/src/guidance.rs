//! Guidance: for one goal, a cost-to-go at every vertex that PIBT's agents
//! descend.
//!
//! PIBT's guarantee needs of an agent's guidance only that the goal is at 0
//! and every other vertex that can reach it has a neighbour u with
//! h(u) = h(v) − c(v, u) for a move cost c ≥ 1 (docs/model.md §5, "Priority
//! coordination"): the agent of highest priority always gets its first
//! choice, which is such a neighbour, so it reaches its goal in at most h
//! steps. The shortest-path distance is the guidance with every cost 1; a
//! preferred route (the DP's, which maximises SE) is followed where the fleet
//! lets it by making its own steps cheap and every other step dear.

use crate::graph::{Graph, Vertex};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use thiserror::Error;

/// The guidance value of a vertex that cannot reach the goal.
pub const UNREACHABLE: u64 = u64::MAX;

/// Why a guidance cannot be built.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum GuidanceError {
    #[error("vertex {0} is not a vertex of the graph")]
    NoSuchVertex(Vertex),
    #[error("the route steps from {from} to {to}, which are not neighbours")]
    NotAdjacent { from: Vertex, to: Vertex },
    #[error("the route is empty")]
    EmptyRoute,
    #[error("a move costs at least 1; the step from {from} to {to} costs 0")]
    FreeMove { from: Vertex, to: Vertex },
}

/// The number of edges on a shortest path from every vertex to `goal`
/// ([`UNREACHABLE`] where there is none): the guidance of unit costs.
pub fn distances_to(graph: &Graph, goal: Vertex) -> Result<Vec<u64>, GuidanceError> {
    check_vertex(graph, goal)?;
    let mut dist = vec![UNREACHABLE; graph.len()];
    dist[goal as usize] = 0;
    let mut frontier = vec![goal];
    let mut next = Vec::new();
    let mut d = 0;
    while !frontier.is_empty() {
        d += 1;
        for &v in &frontier {
            for &u in graph.neighbours(v) {
                if dist[u as usize] == UNREACHABLE {
                    dist[u as usize] = d;
                    next.push(u);
                }
            }
        }
        std::mem::swap(&mut frontier, &mut next);
        next.clear();
    }
    Ok(dist)
}

/// The least total cost of moves from every vertex to `goal`, a move from v
/// to its neighbour u costing `cost(v, u)` ≥ 1 (Dijkstra from the goal along
/// reversed moves, exact in integers).
pub fn guidance_to(
    graph: &Graph,
    goal: Vertex,
    cost: impl Fn(Vertex, Vertex) -> u32,
) -> Result<Vec<u64>, GuidanceError> {
    guidance_by_edge(graph, goal, |v, u, _| cost(v, u))
}

/// [`guidance_to`] with the cost of the move from v to u asked as
/// `cost(v, u, e)`, e the number of the edge from u to v
/// ([`Graph::edges_of`]): a caller that keeps its costs in a table per edge
/// reads them without searching a neighbour list.
pub fn guidance_by_edge(
    graph: &Graph,
    goal: Vertex,
    cost: impl Fn(Vertex, Vertex, usize) -> u32,
) -> Result<Vec<u64>, GuidanceError> {
    check_vertex(graph, goal)?;
    let mut h = vec![UNREACHABLE; graph.len()];
    h[goal as usize] = 0;
    let mut heap = BinaryHeap::from([Reverse((0u64, goal))]);
    while let Some(Reverse((d, u))) = heap.pop() {
        if d > h[u as usize] {
            continue;
        }
        // Every v that can move to u.
        for (e, &v) in graph.edges_of(u).zip(graph.neighbours(u)) {
            let c = cost(v, u, e);
            if c == 0 {
                return Err(GuidanceError::FreeMove { from: v, to: u });
            }
            let through = d + u64::from(c);
            if through < h[v as usize] {
                h[v as usize] = through;
                heap.push(Reverse((through, v)));
            }
        }
    }
    Ok(h)
}

/// The steps of a preferred route: which moves it makes. Waits (a vertex
/// repeated) are no moves; a route that comes back to a vertex makes every
/// move it makes from there.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Route {
    /// (from, to) of every move, sorted.
    moves: Vec<(Vertex, Vertex)>,
    goal: Vertex,
}

impl Route {
    pub fn new(graph: &Graph, vertices: &[Vertex]) -> Result<Self, GuidanceError> {
        let Some(&goal) = vertices.last() else {
            return Err(GuidanceError::EmptyRoute);
        };
        let mut moves = Vec::with_capacity(vertices.len());
        for &v in vertices {
            check_vertex(graph, v)?;
        }
        for w in vertices.windows(2) {
            let (a, b) = (w[0], w[1]);
            if a == b {
                continue;
            }
            if !graph.are_adjacent(a, b) {
                return Err(GuidanceError::NotAdjacent { from: a, to: b });
            }
            moves.push((a, b));
        }
        moves.sort_unstable();
        moves.dedup();
        Ok(Self { moves, goal })
    }

    /// Where the route ends.
    pub fn goal(&self) -> Vertex {
        self.goal
    }

    /// Whether the route moves from `a` to `b`.
    pub fn moves(&self, a: Vertex, b: Vertex) -> bool {
        self.moves.binary_search(&(a, b)).is_ok()
    }

    /// The cost of a move under this route's preference: 1 along the route,
    /// `off_route` (≥ 1) anywhere else. With `off_route` at least the route's
    /// length over the shortest path's, a descent from the route's start
    /// follows the route.
    pub fn cost(&self, off_route: u32) -> impl Fn(Vertex, Vertex) -> u32 + '_ {
        move |a, b| if self.moves(a, b) { 1 } else { off_route }
    }
}

/// Whether `h` is a guidance for `goal` under `cost`: 0 at the goal, and
/// every other vertex either unreachable or with a neighbour u at exactly
/// h(v) − cost(v, u). The property PIBT's bound rests on.
pub fn is_guidance(
    graph: &Graph,
    goal: Vertex,
    h: &[u64],
    cost: impl Fn(Vertex, Vertex) -> u32,
) -> bool {
    h.len() == graph.len()
        && h[goal as usize] == 0
        && (0..graph.len() as Vertex).all(|v| {
            let hv = h[v as usize];
            v == goal
                || hv == UNREACHABLE
                || graph.neighbours(v).iter().any(|&u| {
                    let c = u64::from(cost(v, u));
                    c >= 1 && h[u as usize] != UNREACHABLE && h[u as usize] + c == hv
                })
        })
}

fn check_vertex(graph: &Graph, v: Vertex) -> Result<(), GuidanceError> {
    if (v as usize) < graph.len() {
        Ok(())
    } else {
        Err(GuidanceError::NoSuchVertex(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Dijkstra's guidance is the least cost to the goal, as relaxing
        /// every move until nothing changes (Bellman-Ford) finds it, on
        /// grids with holes and costs of up to 10^9 per move.
        #[test]
        fn guidance_is_the_least_cost_to_go(
            nx in 1u32..7, ny in 1u32..7,
            open in prop::collection::vec(prop::bool::weighted(0.8), 36),
            costs in prop::collection::vec(1u32..1_000_000_000, 36 * 4),
            goal in any::<prop::sample::Index>(),
        ) {
            let (g, _) = Graph::grid4(nx, ny, |i, j| open[(j * nx + i) as usize]);
            prop_assume!(!g.is_empty());
            let goal = goal.index(g.len()) as Vertex;
            let cost = |v: Vertex, u: Vertex, e: usize| costs[(e * 7 + v as usize + u as usize) % costs.len()];
            let h = guidance_by_edge(&g, goal, cost).unwrap();
            let mut want = vec![UNREACHABLE; g.len()];
            want[goal as usize] = 0;
            loop {
                let mut changed = false;
                for u in 0..g.len() as Vertex {
                    if want[u as usize] == UNREACHABLE {
                        continue;
                    }
                    for (e, &v) in g.edges_of(u).zip(g.neighbours(u)) {
                        let through = want[u as usize] + u64::from(cost(v, u, e));
                        if through < want[v as usize] {
                            want[v as usize] = through;
                            changed = true;
                        }
                    }
                }
                if !changed {
                    break;
                }
            }
            prop_assert_eq!(h, want);
        }
    }

    fn open_grid(nx: u32, ny: u32) -> (Graph, Vec<(u32, u32)>) {
        Graph::grid4(nx, ny, |_, _| true)
    }

    #[test]
    fn distances_on_a_grid_are_manhattan() {
        let (g, cells) = open_grid(5, 4);
        let goal = 7;
        let (gi, gj) = cells[goal as usize];
        let d = distances_to(&g, goal).unwrap();
        for (v, &(i, j)) in cells.iter().enumerate() {
            assert_eq!(d[v], u64::from(i.abs_diff(gi) + j.abs_diff(gj)));
        }
        assert!(is_guidance(&g, goal, &d, |_, _| 1));
        assert_eq!(guidance_to(&g, goal, |_, _| 1).unwrap(), d);
    }

    #[test]
    fn a_route_is_descended_where_its_moves_are_cheap() {
        // A 3 x 3 open grid, the route the long way round from (0, 0) to
        // (2, 0): up, across, down.
        let (g, cells) = open_grid(3, 3);
        let v = |i, j| cells.iter().position(|&c| c == (i, j)).unwrap() as Vertex;
        let path = [
            v(0, 0),
            v(0, 1),
            v(0, 2),
            v(1, 2),
            v(2, 2),
            v(2, 1),
            v(2, 0),
        ];
        let route = Route::new(&g, &path).unwrap();
        let h = guidance_to(&g, route.goal(), route.cost(4)).unwrap();
        assert!(is_guidance(&g, route.goal(), &h, route.cost(4)));
        // Along the route one per step; the shortcut (0,0) -> (1,0) -> (2,0)
        // costs 8, more than the route's 6.
        assert_eq!(h[v(0, 0) as usize], 6);
        let mut at = v(0, 0);
        let mut walked = vec![at];
        while at != route.goal() {
            at = *g
                .neighbours(at)
                .iter()
                .min_by_key(|&&u| h[u as usize] + u64::from(route.cost(4)(at, u)))
                .unwrap();
            walked.push(at);
        }
        assert_eq!(walked, path);
        // With off-route moves as cheap as the route's, the shortcut wins.
        let flat = guidance_to(&g, route.goal(), route.cost(1)).unwrap();
        assert_eq!(flat[v(0, 0) as usize], 2);
    }

    #[test]
    fn bad_routes_and_costs_are_refused() {
        let (g, _) = open_grid(3, 1);
        assert_eq!(
            Route::new(&g, &[0, 2]),
            Err(GuidanceError::NotAdjacent { from: 0, to: 2 })
        );
        assert_eq!(Route::new(&g, &[]), Err(GuidanceError::EmptyRoute));
        assert_eq!(Route::new(&g, &[0, 7]), Err(GuidanceError::NoSuchVertex(7)));
        assert_eq!(
            guidance_to(&g, 0, |_, _| 0),
            Err(GuidanceError::FreeMove { from: 1, to: 0 })
        );
    }

    #[test]
    fn a_wrong_guidance_is_caught() {
        let (g, _) = open_grid(4, 1);
        let unit = |_, _| 1;
        assert!(!is_guidance(&g, 0, &[0, 1, 3, 4], unit));
        assert!(!is_guidance(&g, 0, &[0, 1, 2], unit));
        assert!(!is_guidance(&g, 0, &[1, 2, 3, 4], unit));
        assert!(is_guidance(&g, 0, &[0, 1, 2, 3], unit));
    }
}
