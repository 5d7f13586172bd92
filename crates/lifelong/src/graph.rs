//! The undirected graph agents move on, and the conditions of PIBT's
//! guarantee that can be read off it.

use thiserror::Error;

/// A vertex of a [`Graph`], numbered from 0.
pub type Vertex = u32;

/// An undirected simple graph in compressed rows: the neighbours of each
/// vertex in the order they were given, which is the order candidates are
/// listed in before they are ranked (so ties between equal ranks are broken
/// by it, deterministically).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Graph {
    offsets: Vec<u32>,
    targets: Vec<Vertex>,
}

/// Why a list of neighbours is not an undirected simple graph.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum GraphError {
    #[error("the graph has {0} vertices; at most u32::MAX - 1 are allowed")]
    TooLarge(usize),
    #[error("vertex {from} names neighbour {to}, which is not a vertex")]
    NoSuchVertex { from: Vertex, to: Vertex },
    #[error("vertex {0} is its own neighbour")]
    SelfLoop(Vertex),
    #[error("vertex {from} names neighbour {to} twice")]
    Duplicate { from: Vertex, to: Vertex },
    #[error("vertex {from} names neighbour {to}, but {to} does not name {from}")]
    NotSymmetric { from: Vertex, to: Vertex },
}

impl Graph {
    /// The graph whose vertex v has the neighbours `adjacency[v]`; every
    /// edge must be listed from both ends.
    pub fn from_adjacency(adjacency: &[Vec<Vertex>]) -> Result<Self, GraphError> {
        let n = adjacency.len();
        if n >= u32::MAX as usize {
            return Err(GraphError::TooLarge(n));
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut targets = Vec::new();
        offsets.push(0);
        for (v, list) in adjacency.iter().enumerate() {
            let v = v as Vertex;
            for (k, &u) in list.iter().enumerate() {
                if u as usize >= n {
                    return Err(GraphError::NoSuchVertex { from: v, to: u });
                }
                if u == v {
                    return Err(GraphError::SelfLoop(v));
                }
                if list[..k].contains(&u) {
                    return Err(GraphError::Duplicate { from: v, to: u });
                }
                if !adjacency[u as usize].contains(&v) {
                    return Err(GraphError::NotSymmetric { from: v, to: u });
                }
                targets.push(u);
            }
            offsets.push(targets.len() as u32);
        }
        Ok(Self { offsets, targets })
    }

    /// The 4-connected grid graph of the cells `open(i, j)` of a `nx` x `ny`
    /// lattice, vertex numbers in row order (j outer, i inner) over the open
    /// cells only; also returns each vertex's cell. Neighbours are listed
    /// +x, +y, -x, -y.
    pub fn grid4(nx: u32, ny: u32, open: impl Fn(u32, u32) -> bool) -> (Self, Vec<(u32, u32)>) {
        let mut index = vec![Vertex::MAX; nx as usize * ny as usize];
        let mut cells = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                if open(i, j) {
                    index[(j * nx + i) as usize] = cells.len() as Vertex;
                    cells.push((i, j));
                }
            }
        }
        let at = |i: i64, j: i64| -> Option<Vertex> {
            if i < 0 || j < 0 || i >= i64::from(nx) || j >= i64::from(ny) {
                return None;
            }
            let v = index[(j * i64::from(nx) + i) as usize];
            (v != Vertex::MAX).then_some(v)
        };
        let mut offsets = Vec::with_capacity(cells.len() + 1);
        let mut targets = Vec::new();
        offsets.push(0);
        for &(i, j) in &cells {
            let (i, j) = (i64::from(i), i64::from(j));
            for (di, dj) in [(1, 0), (0, 1), (-1, 0), (0, -1)] {
                if let Some(u) = at(i + di, j + dj) {
                    targets.push(u);
                }
            }
            offsets.push(targets.len() as u32);
        }
        (Self { offsets, targets }, cells)
    }

    /// The number of vertices.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of `v`, in the graph's order.
    pub fn neighbours(&self, v: Vertex) -> &[Vertex] {
        let (a, b) = (self.offsets[v as usize], self.offsets[v as usize + 1]);
        &self.targets[a as usize..b as usize]
    }

    /// The edges from `v`, numbered as in [`Graph::edge_count`]: the k-th
    /// neighbour of `v` is reached by edge `edges_of(v).start + k`. A caller
    /// keeps a value per directed edge in a flat table by these numbers.
    pub fn edges_of(&self, v: Vertex) -> std::ops::Range<usize> {
        self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize
    }

    /// The number of directed edges (each undirected edge counts twice).
    pub fn edge_count(&self) -> usize {
        self.targets.len()
    }

    pub fn are_adjacent(&self, a: Vertex, b: Vertex) -> bool {
        self.neighbours(a).contains(&b)
    }

    /// The connected component of every vertex, numbered from 0 in the order
    /// of their smallest vertex.
    pub fn components(&self) -> Vec<u32> {
        let mut component = vec![u32::MAX; self.len()];
        let mut next = 0;
        let mut stack = Vec::new();
        for root in 0..self.len() {
            if component[root] != u32::MAX {
                continue;
            }
            component[root] = next;
            stack.push(root as Vertex);
            while let Some(v) = stack.pop() {
                for &u in self.neighbours(v) {
                    if component[u as usize] == u32::MAX {
                        component[u as usize] = next;
                        stack.push(u);
                    }
                }
            }
            next += 1;
        }
        component
    }

    /// The betweenness of every vertex over the shortest paths (in edges)
    /// between the pairs of `terminals`: for each ordered pair (s, t) of
    /// distinct terminals, the share of the shortest s-t paths through v,
    /// summed, s and t themselves not counted (Brandes's accumulation,
    /// restricted to terminal targets). A vertex on no such path has 0: no
    /// agent driving shortest between terminals needs to pass it.
    pub fn betweenness(&self, terminals: &[Vertex]) -> Vec<f64> {
        let n = self.len();
        let mut target = vec![false; n];
        for &t in terminals {
            target[t as usize] = true;
        }
        let mut b = vec![0.0; n];
        let (mut dist, mut sigma, mut delta) = (vec![u32::MAX; n], vec![0.0; n], vec![0.0; n]);
        let mut order: Vec<Vertex> = Vec::with_capacity(n);
        for &s in terminals {
            order.clear();
            dist.fill(u32::MAX);
            sigma.fill(0.0);
            delta.fill(0.0);
            dist[s as usize] = 0;
            sigma[s as usize] = 1.0;
            order.push(s);
            let mut head = 0;
            while head < order.len() {
                let v = order[head];
                head += 1;
                for &u in self.neighbours(v) {
                    if dist[u as usize] == u32::MAX {
                        dist[u as usize] = dist[v as usize] + 1;
                        order.push(u);
                    }
                    if dist[u as usize] == dist[v as usize] + 1 {
                        sigma[u as usize] += sigma[v as usize];
                    }
                }
            }
            // Farthest first: delta(v) = Σ over successors w of
            // σ(v)/σ(w)·(1[w is a target] + delta(w)).
            for &w in order.iter().rev() {
                let wi = w as usize;
                let pass = f64::from(u8::from(target[wi] && w != s)) + delta[wi];
                for &v in self.neighbours(w) {
                    if dist[v as usize] != u32::MAX && dist[v as usize] + 1 == dist[wi] {
                        delta[v as usize] += sigma[v as usize] / sigma[wi] * pass;
                    }
                }
                if w != s {
                    b[wi] += delta[wi];
                }
            }
        }
        b
    }

    /// Every bridge (an edge on no cycle), as (smaller, larger) vertex, in
    /// increasing order. PIBT's guarantee asks for none (docs/model.md §5,
    /// "Priority coordination"): an agent in a dead end can be pushed in
    /// with no way to make room.
    pub fn bridges(&self) -> Vec<(Vertex, Vertex)> {
        self.low_links().0
    }

    /// Every cut vertex (one whose removal splits its component), in
    /// increasing order. Causal-PIBT's guarantee asks for none
    /// (biconnected, docs/model.md §5): two rings sharing one vertex are
    /// without bridges, yet agents are found there that never arrive.
    pub fn cut_vertices(&self) -> Vec<Vertex> {
        self.low_links().1
    }

    /// Bridges and cut vertices from one depth-first search (Tarjan's
    /// low-links), by an explicit stack, so that a long corridor cannot
    /// overflow the call stack.
    fn low_links(&self) -> (Vec<(Vertex, Vertex)>, Vec<Vertex>) {
        let n = self.len();
        let mut order = vec![u32::MAX; n];
        let mut low = vec![0u32; n];
        let mut bridges = Vec::new();
        let mut cut = vec![false; n];
        let mut time = 0u32;
        // (vertex, its parent in the search tree, next edge slot to look at).
        // The graph is simple, so the edge back to the parent is the one
        // neighbour equal to it.
        let mut stack: Vec<(Vertex, Vertex, usize)> = Vec::new();
        for root in 0..n {
            if order[root] != u32::MAX {
                continue;
            }
            order[root] = time;
            low[root] = time;
            time += 1;
            let mut root_children = 0;
            stack.push((root as Vertex, Vertex::MAX, self.offsets[root] as usize));
            while let Some(&mut (v, parent, ref mut next)) = stack.last_mut() {
                let end = self.offsets[v as usize + 1] as usize;
                if *next < end {
                    let e = *next;
                    *next += 1;
                    let u = self.targets[e];
                    if u == parent {
                        continue;
                    }
                    if order[u as usize] == u32::MAX {
                        order[u as usize] = time;
                        low[u as usize] = time;
                        time += 1;
                        if v as usize == root {
                            root_children += 1;
                        }
                        stack.push((u, v, self.offsets[u as usize] as usize));
                    } else {
                        low[v as usize] = low[v as usize].min(order[u as usize]);
                    }
                } else {
                    stack.pop();
                    if let Some(&(parent, _, _)) = stack.last() {
                        let (p, c) = (parent as usize, v as usize);
                        low[p] = low[p].min(low[c]);
                        if low[c] > order[p] {
                            bridges.push((parent.min(v), parent.max(v)));
                        }
                        // A child that cannot reach above its parent makes
                        // the parent a cut vertex, unless the parent is the
                        // root, which needs two children for that.
                        if p != root && low[c] >= order[p] {
                            cut[p] = true;
                        }
                    }
                }
            }
            cut[root] = root_children >= 2;
        }
        bridges.sort_unstable();
        let cut_vertices = (0..n as Vertex).filter(|&v| cut[v as usize]).collect();
        (bridges, cut_vertices)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(n: u32) -> Vec<Vec<Vertex>> {
        (0..n)
            .map(|v| {
                let mut l = Vec::new();
                if v > 0 {
                    l.push(v - 1);
                }
                if v + 1 < n {
                    l.push(v + 1);
                }
                l
            })
            .collect()
    }

    /// Betweenness against a count of every shortest path, by brute force:
    /// a ring of 6 (two shortest paths between opposite vertices) with a
    /// chord, and a path whose inner vertices carry every pair.
    #[test]
    fn betweenness_counts_shares_of_shortest_paths() {
        // 0-1-2-3-4-5-0 and the chord 1-4.
        let ring = Graph::from_adjacency(&[
            vec![1, 5],
            vec![0, 2, 4],
            vec![1, 3],
            vec![2, 4],
            vec![3, 5, 1],
            vec![4, 0],
        ])
        .unwrap();
        let terminals = [0, 2, 3, 5];
        let b = ring.betweenness(&terminals);
        // Brute force: all shortest paths by depth-first enumeration.
        let n = ring.len();
        let mut brute = vec![0.0; n];
        for &s in &terminals {
            for &t in &terminals {
                if s == t {
                    continue;
                }
                let mut paths: Vec<Vec<Vertex>> = Vec::new();
                let mut stack = vec![vec![s]];
                while let Some(p) = stack.pop() {
                    let last = *p.last().unwrap();
                    if last == t {
                        paths.push(p);
                        continue;
                    }
                    if p.len() > n {
                        continue;
                    }
                    for &u in ring.neighbours(last) {
                        if !p.contains(&u) {
                            let mut q = p.clone();
                            q.push(u);
                            stack.push(q);
                        }
                    }
                }
                let shortest = paths.iter().map(Vec::len).min().unwrap();
                let best: Vec<_> = paths.iter().filter(|p| p.len() == shortest).collect();
                for p in &best {
                    for &v in &p[1..p.len() - 1] {
                        brute[v as usize] += 1.0 / best.len() as f64;
                    }
                }
            }
        }
        for v in 0..n {
            assert!(
                (b[v] - brute[v]).abs() < 1e-12,
                "{v}: {} against {}",
                b[v],
                brute[v]
            );
        }
        assert!(b[1] > 0.0 && b[4] > 0.0);
        // On a path 0-1-2-3 between its ends, the inner vertices carry both
        // directions, the ends nothing.
        let p = Graph::from_adjacency(&path(4)).unwrap();
        assert_eq!(p.betweenness(&[0, 3]), vec![0.0, 2.0, 2.0, 0.0]);
    }

    #[test]
    fn bad_adjacency_is_refused() {
        assert_eq!(
            Graph::from_adjacency(&[vec![1], vec![]]),
            Err(GraphError::NotSymmetric { from: 0, to: 1 })
        );
        assert_eq!(
            Graph::from_adjacency(&[vec![0]]),
            Err(GraphError::SelfLoop(0))
        );
        assert_eq!(
            Graph::from_adjacency(&[vec![2]]),
            Err(GraphError::NoSuchVertex { from: 0, to: 2 })
        );
        assert_eq!(
            Graph::from_adjacency(&[vec![1, 1], vec![0]]),
            Err(GraphError::Duplicate { from: 0, to: 1 })
        );
    }

    #[test]
    fn a_path_is_all_bridges_and_a_ring_has_none() {
        let g = Graph::from_adjacency(&path(5)).unwrap();
        assert_eq!(g.bridges(), vec![(0, 1), (1, 2), (2, 3), (3, 4)]);
        let mut ring = path(5);
        ring[0].push(4);
        ring[4].push(0);
        let g = Graph::from_adjacency(&ring).unwrap();
        assert!(g.bridges().is_empty());
    }

    #[test]
    fn a_ring_with_a_spur_has_the_spur_as_its_bridges() {
        // 2x2 block of cells with a tail of two to the right of (1, 0).
        let open = |i: u32, j: u32| i < 2 && j < 2 || j == 0 && i < 4;
        let (g, cells) = Graph::grid4(4, 2, open);
        let v = |c: (u32, u32)| cells.iter().position(|&x| x == c).unwrap() as Vertex;
        let mut want = vec![
            (v((1, 0)).min(v((2, 0))), v((1, 0)).max(v((2, 0)))),
            (v((2, 0)).min(v((3, 0))), v((2, 0)).max(v((3, 0)))),
        ];
        want.sort_unstable();
        assert_eq!(g.bridges(), want);
        assert_eq!(g.components(), vec![0; 6]);
    }

    #[test]
    fn two_rings_sharing_a_vertex_have_no_bridge_but_a_cut_vertex() {
        // Two rings of 8 cells (3 x 3 blocks without their centres) on a
        // 5 x 5 lattice, touching at the corner cell (2, 2) only.
        let ring = |i: u32, j: u32, ci: u32, cj: u32| {
            i.abs_diff(ci) <= 1 && j.abs_diff(cj) <= 1 && (i, j) != (ci, cj)
        };
        let open = |i: u32, j: u32| ring(i, j, 1, 1) || ring(i, j, 3, 3);
        let (g, cells) = Graph::grid4(5, 5, open);
        assert!(g.bridges().is_empty());
        let v = |c: (u32, u32)| cells.iter().position(|&x| x == c).unwrap() as Vertex;
        assert_eq!(g.cut_vertices(), vec![v((2, 2))]);
        // A path: every inner vertex cuts; a ring: none does.
        let p = Graph::from_adjacency(&path(4)).unwrap();
        assert_eq!(p.cut_vertices(), vec![1, 2]);
        let (ring, _) = Graph::grid4(3, 3, |i, j| !(i == 1 && j == 1));
        assert!(ring.cut_vertices().is_empty());
    }

    #[test]
    fn a_long_corridor_does_not_overflow_the_stack() {
        let (g, _) = Graph::grid4(200_000, 1, |_, _| true);
        assert_eq!(g.bridges().len(), 199_999);
        assert_eq!(g.cut_vertices().len(), 199_998);
    }
}
