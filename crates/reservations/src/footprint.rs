use nav_core::{Cell, GridGeometry};

/// The cells held with a planned cell (docs/model.md §5, "Reservations"):
/// those whose centre is within the clearance of its centre, as lattice
/// offsets so that the shape is the same everywhere.
#[derive(Clone, Debug)]
pub(crate) struct Footprint {
    /// (di, dj), j outer and i inner, so that holds come out in a fixed order.
    offsets: Vec<(i32, i32)>,
}

impl Footprint {
    pub(crate) fn new(geometry: &GridGeometry, clearance_m: f64) -> Self {
        let r = clearance_m / geometry.step_m();
        // The distance of offset (di, dj) is Δ·√(di² + dj²). The relative
        // slack keeps a clearance of a whole number of steps from losing the
        // cells at exactly that distance to rounding: 0.3 m / 0.1 m is
        // 2.9999999999999996 in binary.
        let r2 = r * r * (1.0 + 1e-9);
        // Up to ceil(r), which the slack may reach; offsets beyond the
        // lattice can never land on it.
        let reach = r.ceil() as i64;
        let reach_i = reach.min(i64::from(geometry.nx()) - 1);
        let reach_j = reach.min(i64::from(geometry.ny()) - 1);
        let mut offsets = Vec::new();
        for dj in -reach_j..=reach_j {
            for di in -reach_i..=reach_i {
                if (di * di + dj * dj) as f64 <= r2 {
                    offsets.push((di as i32, dj as i32));
                }
            }
        }
        Self { offsets }
    }

    /// The footprint of `c` that lies on the lattice.
    pub(crate) fn around<'a>(
        &'a self,
        geometry: &'a GridGeometry,
        c: Cell,
    ) -> impl Iterator<Item = Cell> + 'a {
        self.offsets.iter().filter_map(move |&(di, dj)| {
            let i = c.i.checked_add_signed(di)?;
            let j = c.j.checked_add_signed(dj)?;
            (i < geometry.nx() && j < geometry.ny()).then_some(Cell::new(i, j))
        })
    }
}
