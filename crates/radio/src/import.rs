//! Radio maps made elsewhere — a ray-tracing run, a measurement walk, an
//! export of `qosnav radio-map` — resampled onto the planning lattice
//! (docs/model.md §1, "Imported maps").
//!
//! Everything here works on bytes and text already read: the crate does no
//! I/O.

use glam::DVec2;
use nav_core::{GridGeometry, Num};

/// What the values of an imported map are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Linear power gain of the channel (Sionna RT's `path_gain`): SNR =
    /// P + 10·log10(g) - σ².
    PathGain,
    /// Received power, dBm: SNR = RSS - σ².
    RssDbm,
    /// SNR, dB, as it is.
    SnrDb,
}

/// What is wrong with an imported map.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportError {
    /// Not a .npy file npyz can read, or not of floats.
    #[error("not a valid .npy file of floats: {0}")]
    Npy(String),
    /// An array of the wrong rank or size.
    #[error("{0}")]
    Shape(String),
    /// A row of a CSV map that does not read.
    #[error("line {line}: {reason}")]
    Csv {
        /// 1-based.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// The planning area reaches outside the imported map.
    #[error(
        "the planning area [{}, {}] x [{}, {}] m reaches outside the imported map's extent [{}, {}] x [{}, {}] m",
        Num(.area[0]), Num(.area[1]), Num(.area[2]), Num(.area[3]),
        Num(.map[0]), Num(.map[1]), Num(.map[2]), Num(.map[3])
    )]
    Extent {
        /// x min, x max, y min, y max of the planning area.
        area: [f64; 4],
        /// The same of the imported map.
        map: [f64; 4],
    },
    /// A value that gives no finite SNR.
    #[error("cell ({i}, {j}) of the imported map holds {}, which {reason}", Num(*.value))]
    Value {
        /// Column (along x), from 0.
        i: usize,
        /// Row (along y), from 0.
        j: usize,
        /// The value.
        value: f64,
        /// Why it cannot be used.
        reason: &'static str,
    },
    /// A geometry the map cannot have.
    #[error("{0}")]
    Geometry(String),
}

/// An imported map on the planning lattice.
#[derive(Clone, Debug, PartialEq)]
pub struct Resampled {
    /// SNR in dB per cell of the lattice, index order.
    pub snr_db: Vec<f64>,
    /// How many of the imported map's own cells had no coverage and were
    /// floored ([`ImportedGrid::snr_db_on`]).
    pub floored: usize,
}

/// A map on a regular lattice of its own: `values[j·nx + i]` at the centre
/// `origin + (i·cell.x, j·cell.y)`, rows growing with +y.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedGrid {
    origin: DVec2,
    cell: DVec2,
    nx: usize,
    ny: usize,
    values: Vec<f64>,
}

/// Sionna's cell count along one axis: size / cell_size, which must be a
/// whole number (within 1e-9 of one).
fn cells_along(size: f64, cell: f64, axis: &str) -> Result<usize, ImportError> {
    let n = size / cell;
    let whole = n.round();
    if !(size > 0.0 && cell > 0.0 && size.is_finite() && cell.is_finite())
        || (n - whole).abs() > 1e-9 * whole.max(1.0)
        || !(1.0..=f64::from(1u32 << 24)).contains(&whole)
    {
        return Err(ImportError::Geometry(format!(
            "size_m {} along {axis} is not a whole number (1 to 2^24) of {} m cells",
            Num(size),
            Num(cell)
        )));
    }
    Ok(whole as usize)
}

impl ImportedGrid {
    /// A map in Sionna RT's radio-map convention: `values` of shape
    /// [cells_y, cells_x] (row-major, rows growing with +y), cell (i, j)
    /// centred at (i + 0.5)·cell_size - size/2 + center.
    pub fn sionna(
        values: Vec<f64>,
        center: DVec2,
        size: DVec2,
        cell_size: DVec2,
    ) -> Result<Self, ImportError> {
        let nx = cells_along(size.x, cell_size.x, "x")?;
        let ny = cells_along(size.y, cell_size.y, "y")?;
        if values.len() != nx * ny {
            return Err(ImportError::Shape(format!(
                "{} values for a map of {ny} x {nx} cells",
                values.len()
            )));
        }
        Ok(Self {
            origin: center - size / 2.0 + cell_size / 2.0,
            cell: cell_size,
            nx,
            ny,
            values,
        })
    }

    /// A .npy file (its bytes) of f32 or f64 in Sionna's convention: shape
    /// [cells_y, cells_x], or [num_tx, cells_y, cells_x] with transmitter
    /// `tx` taken; C order or Fortran order.
    pub fn from_npy(
        bytes: &[u8],
        tx: Option<u64>,
        center: DVec2,
        size: DVec2,
        cell_size: DVec2,
    ) -> Result<Self, ImportError> {
        let npy = npyz::NpyFile::new(bytes).map_err(|e| ImportError::Npy(one_line(&e)))?;
        let shape = npy.shape().to_vec();
        let fortran = npy.order() == npyz::Order::Fortran;
        let values: Vec<f64> = match npy.dtype() {
            npyz::DType::Plain(t) if t.type_char() == npyz::TypeChar::Float => {
                match t.size_field() {
                    4 => npy
                        .into_vec::<f32>()
                        .map(|v| v.into_iter().map(f64::from).collect()),
                    8 => npy.into_vec::<f64>(),
                    other => {
                        return Err(ImportError::Npy(format!("floats of {other} bytes")));
                    }
                }
            }
            other => return Err(ImportError::Npy(format!("dtype {}", other.descr()))),
        }
        .map_err(|e| ImportError::Npy(one_line(&e)))?;
        let nx = cells_along(size.x, cell_size.x, "x")?;
        let ny = cells_along(size.y, cell_size.y, "y")?;
        let expected = format!("[cells_y, cells_x] = [{ny}, {nx}] or [num_tx, {ny}, {nx}]");
        let (count, layer) = match (shape.as_slice(), tx) {
            (&[y, x], None | Some(0)) if (y, x) == (ny as u64, nx as u64) => (1, 0),
            (&[y, x], Some(tx)) if (y, x) == (ny as u64, nx as u64) => {
                return Err(ImportError::Shape(format!(
                    "tx {tx} is not among the transmitters of the array: of shape {shape:?}, it holds one (tx 0)"
                )));
            }
            (&[t, y, x], tx) if (y, x) == (ny as u64, nx as u64) => match tx {
                Some(tx) if tx < t => (t as usize, tx as usize),
                None if t == 1 => (1, 0),
                Some(tx) => {
                    return Err(ImportError::Shape(format!(
                        "tx {tx} is not among the {t} transmitters of the array"
                    )));
                }
                None => {
                    return Err(ImportError::Shape(format!(
                        "the array holds {t} transmitters: say which with tx"
                    )));
                }
            },
            _ => {
                return Err(ImportError::Shape(format!(
                    "the array has shape {shape:?}, expected {expected} for size_m / cell_size_m"
                )));
            }
        };
        let cells = nx * ny;
        let at = |t: usize, j: usize, i: usize| {
            if fortran {
                // The first index varies fastest.
                values[t + count * (j + ny * i)]
            } else {
                values[(t * ny + j) * nx + i]
            }
        };
        let mut layer_values = Vec::with_capacity(cells);
        for j in 0..ny {
            for i in 0..nx {
                layer_values.push(at(layer, j, i));
            }
        }
        Self::sionna(layer_values, center, size, cell_size)
    }

    /// The CSV that `qosnav radio-map` writes (`x_m,y_m,snr_db,...`, one row
    /// per cell, x fastest): its `snr_db` column on its own lattice.
    pub fn from_csv(text: &str) -> Result<Self, ImportError> {
        let mut lines = text.lines().enumerate();
        let header = lines.next().map(|(_, h)| h).unwrap_or_default();
        let names: Vec<&str> = header.split(',').collect();
        if names.len() < 3 || names[..3] != ["x_m", "y_m", "snr_db"] {
            return Err(ImportError::Csv {
                line: 1,
                reason: format!("expected a header starting x_m,y_m,snr_db, got {header:?}"),
            });
        }
        let mut points = Vec::new();
        for (n, line) in lines {
            if line.is_empty() {
                continue;
            }
            let mut fields = line.split(',');
            // A value's column may say no coverage with -inf (docs/model.md
            // §1, "Imported maps"); positions must be finite.
            let mut number = |what: &str, no_coverage: bool| -> Result<f64, ImportError> {
                let text = fields.next().unwrap_or_default();
                text.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() || (no_coverage && *v == f64::NEG_INFINITY))
                    .ok_or_else(|| ImportError::Csv {
                        line: n + 1,
                        reason: if no_coverage {
                            format!("{what} {text:?} is neither a finite number nor -inf")
                        } else {
                            format!("{what} {text:?} is not a finite number")
                        },
                    })
            };
            let point = (
                number("x_m", false)?,
                number("y_m", false)?,
                number("snr_db", true)?,
            );
            if point.0.abs().max(point.1.abs()) > crate::limits::MAX_COORDINATE_M {
                return Err(ImportError::Csv {
                    line: n + 1,
                    reason: format!(
                        "({}, {}) m is beyond the coordinate limit of {} m",
                        Num(point.0),
                        Num(point.1),
                        Num(crate::limits::MAX_COORDINATE_M)
                    ),
                });
            }
            points.push(point);
        }
        let Some(&(x0, y0, _)) = points.first() else {
            return Err(ImportError::Csv {
                line: 2,
                reason: "no rows".into(),
            });
        };
        let nx = points.iter().take_while(|p| p.1 == y0).count();
        let ny = points.len() / nx;
        // The cells of `qosnav radio-map` are square: a single row or column
        // takes its spacing from the other axis (docs/model.md §1, "Imported
        // maps"). A single cell carries no spacing at all.
        let (dx, dy) = match (nx > 1, ny > 1) {
            (true, true) => (points[1].0 - x0, points[nx].1 - y0),
            (true, false) => (points[1].0 - x0, points[1].0 - x0),
            (false, true) => (points[1].1 - y0, points[1].1 - y0),
            (false, false) => {
                return Err(ImportError::Csv {
                    line: 2,
                    reason: "a single row of one cell has no lattice spacing: a map needs two cells or more".into(),
                });
            }
        };
        if nx * ny != points.len() || !(dx > 0.0 && dy > 0.0) {
            return Err(ImportError::Csv {
                line: 2,
                reason: format!(
                    "{} rows do not form a lattice with x fastest ({nx} per row)",
                    points.len()
                ),
            });
        }
        // Every centre where the lattice puts it, to the rounding of the
        // printed numbers.
        for (k, &(x, y, _)) in points.iter().enumerate() {
            let (i, j) = (k % nx, k / nx);
            let (ex, ey) = (x0 + i as f64 * dx, y0 + j as f64 * dy);
            if (x - ex).abs() > 1e-6 * dx || (y - ey).abs() > 1e-6 * dy {
                return Err(ImportError::Csv {
                    line: k + 2,
                    reason: format!(
                        "({}, {}) m is off the lattice of the first rows",
                        Num(x),
                        Num(y)
                    ),
                });
            }
        }
        Ok(Self {
            origin: DVec2::new(x0, y0),
            cell: DVec2::new(dx, dy),
            nx,
            ny,
            values: points.iter().map(|p| p.2).collect(),
        })
    }

    /// [x min, x max, y min, y max]: the cells' outer edges.
    /// The same map in a frame whose origin lies at `by` of the map's own
    /// (positions minus `by`); by zero it is the map itself, bit for bit.
    pub fn shifted(mut self, by: DVec2) -> Self {
        self.origin -= by;
        self
    }

    /// The map's extent in its frame: [x_lo, y_lo, x_hi, y_hi].
    pub fn extent(&self) -> [f64; 4] {
        let lo = self.origin - self.cell / 2.0;
        let hi = lo + self.cell * DVec2::new(self.nx as f64, self.ny as f64);
        [lo.x, hi.x, lo.y, hi.y]
    }

    /// SNR in dB at every cell of `geometry` (index order), from the values
    /// as `quantity` with the link budget P = `tx_power_dbm`, σ² =
    /// `noise_dbm`, and how many of the map's cells had no coverage. A
    /// lattice that is the map's own is copied cell for cell (so an export
    /// imports back bit for bit); any other is resampled bilinearly in dB
    /// between the map's centres, clamped to the border cells within half a
    /// cell of the map's edge.
    ///
    /// *No coverage* (docs/model.md §1, "Imported maps"): a cell whose path
    /// gain in dB (10·log10 of a path gain; RSS − P; SNR + σ² − P) lies below
    /// `floor_db` (−∞ included: a path gain of 0, or −inf written in a dB
    /// map) gets the floor's SNR, P + `floor_db` − σ², before the
    /// interpolation. A negative, NaN or infinite path gain, and a NaN or
    /// +∞ in a dB map, stay errors.
    pub fn snr_db_on(
        &self,
        geometry: &GridGeometry,
        quantity: Quantity,
        tx_power_dbm: f64,
        noise_dbm: f64,
        floor_db: f64,
    ) -> Result<Resampled, ImportError> {
        let map = self.extent();
        let area = [0.0, geometry.width_m(), 0.0, geometry.height_m()];
        let tolerance = 1e-9 * self.cell.max_element();
        if area[0] < map[0] - tolerance
            || area[1] > map[1] + tolerance
            || area[2] < map[2] - tolerance
            || area[3] > map[3] + tolerance
        {
            return Err(ImportError::Extent { area, map });
        }
        let floor_snr = tx_power_dbm + floor_db - noise_dbm;
        let mut floored = 0;
        let mut snr = Vec::with_capacity(self.values.len());
        for (k, &v) in self.values.iter().enumerate() {
            let (i, j) = (k % self.nx, k / self.nx);
            let refuse = |reason| ImportError::Value {
                i,
                j,
                value: v,
                reason,
            };
            let (s, gain_db) = match quantity {
                Quantity::SnrDb => (v, v + noise_dbm - tx_power_dbm),
                Quantity::RssDbm => (v - noise_dbm, v - tx_power_dbm),
                Quantity::PathGain => {
                    if !(v >= 0.0 && v.is_finite()) {
                        return Err(refuse("is no path gain (negative, NaN or infinite)"));
                    }
                    let g = 10.0 * v.log10();
                    (tx_power_dbm + g - noise_dbm, g)
                }
            };
            if gain_db < floor_db {
                floored += 1;
                snr.push(floor_snr);
                continue;
            }
            if !s.is_finite() {
                return Err(refuse("gives no finite SNR"));
            }
            snr.push(s);
        }
        let snr_db = if self.is_lattice_of(geometry) {
            snr
        } else {
            (0..geometry.len())
                .map(|k| self.bilinear(&snr, geometry.centre(geometry.cell(k))))
                .collect()
        };
        Ok(Resampled { snr_db, floored })
    }

    /// Whether the map's centres are `geometry`'s (to a millionth of a cell).
    fn is_lattice_of(&self, geometry: &GridGeometry) -> bool {
        let h = geometry.step_m();
        let first = geometry.centre(nav_core::Cell::new(0, 0));
        (self.nx, self.ny) == (geometry.nx() as usize, geometry.ny() as usize)
            && (self.cell - DVec2::splat(h)).abs().max_element() <= 1e-6 * h
            && (self.origin - first).abs().max_element() <= 1e-6 * h
    }

    /// Bilinear in the four nearest centres, clamped at the border.
    fn bilinear(&self, values: &[f64], p: DVec2) -> f64 {
        let f = (p - self.origin) / self.cell;
        let fx = f.x.clamp(0.0, (self.nx - 1) as f64);
        let fy = f.y.clamp(0.0, (self.ny - 1) as f64);
        let i0 = (fx.floor() as usize).min(self.nx.saturating_sub(2));
        let j0 = (fy.floor() as usize).min(self.ny.saturating_sub(2));
        let (i1, j1) = ((i0 + 1).min(self.nx - 1), (j0 + 1).min(self.ny - 1));
        let (tx, ty) = (fx - i0 as f64, fy - j0 as f64);
        let at = |i: usize, j: usize| values[j * self.nx + i];
        let bottom = at(i0, j0) * (1.0 - tx) + at(i1, j0) * tx;
        let top = at(i0, j1) * (1.0 - tx) + at(i1, j1) * tx;
        bottom * (1.0 - ty) + top * ty
    }
}

/// npyz's message in one line: its header parse errors come as a
/// multi-line excerpt of the header with a caret under the fault.
fn one_line(e: &dyn std::fmt::Display) -> String {
    let text = e.to_string();
    let mut parts = Vec::new();
    for line in text.lines().map(str::trim) {
        // The excerpt's gutter lines (`|`, `1 | {'descr'...`) repeat the header.
        let gutter = line.starts_with('|')
            || line
                .split_once(" |")
                .is_some_and(|(n, _)| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
        if line.is_empty() || gutter {
            continue;
        }
        let line = line.strip_prefix("= ").unwrap_or(line);
        parts.push(line.replace("-->", "at"));
    }
    parts
        .join(" ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// A .npy file of f32 in C order: what a ray tracer writes, for tests and
/// for the project's own example map.
pub fn npy_f32(shape: &[u64], values: &[f32]) -> Vec<u8> {
    use npyz::WriterBuilder;
    let mut bytes = Vec::new();
    // Writing into a Vec cannot fail, and the shape is the caller's.
    let written = npyz::WriteOptions::new()
        .default_dtype()
        .shape(shape)
        .writer(&mut bytes)
        .begin_nd()
        .and_then(|mut w| {
            w.extend(values.iter().copied())?;
            w.finish()
        });
    debug_assert!(written.is_ok(), "{written:?}");
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gain whose dB value is linear in x and y (-60 dB at the origin,
    /// -0.2 dB/m along x, -0.1 dB/m along y): bilinear resampling is exact
    /// for it, and its two slopes tell the axes apart.
    fn gain_db(p: DVec2) -> f64 {
        -60.0 - 0.2 * p.x - 0.1 * p.y
    }

    /// The map of `gain_db` in Sionna's convention: [cells_y, cells_x].
    fn sionna_npy(center: DVec2, size: DVec2, cell: DVec2, layers: usize) -> Vec<u8> {
        let (nx, ny) = ((size.x / cell.x) as usize, (size.y / cell.y) as usize);
        let mut values = Vec::new();
        for t in 0..layers {
            for j in 0..ny {
                for i in 0..nx {
                    let c = DVec2::new(i as f64 + 0.5, j as f64 + 0.5) * cell - size / 2.0 + center;
                    values.push(10f64.powf((gain_db(c) - 10.0 * t as f64) / 10.0) as f32);
                }
            }
        }
        let mut shape = vec![ny as u64, nx as u64];
        if layers > 1 {
            shape.insert(0, layers as u64);
        }
        npy_f32(&shape, &values)
    }

    fn paper() -> GridGeometry {
        GridGeometry::new(50.0, 50.0, 0.5).unwrap()
    }

    #[test]
    fn a_sionna_npy_is_read_at_its_cell_centres() {
        // 52 m x 51 m at 2 m x 1.5 m cells, centred on the hall: the planning
        // centres fall between the map's, so this is the bilinear path.
        let (center, size, cell) = (
            DVec2::new(25.0, 25.0),
            DVec2::new(52.0, 51.0),
            DVec2::new(2.0, 1.5),
        );
        let bytes = sionna_npy(center, size, cell, 1);
        let map = ImportedGrid::from_npy(&bytes, None, center, size, cell).unwrap();
        assert_eq!(map.extent(), [-1.0, 51.0, -0.5, 50.5]);
        let g = paper();
        let snr = map
            .snr_db_on(&g, Quantity::PathGain, 13.0, -94.0, -250.0)
            .unwrap()
            .snr_db;
        for k in (0..g.len()).step_by(37) {
            let p = g.centre(g.cell(k));
            // f32 storage rounds the gain to about 6e-8 relative, 3e-7 dB.
            let expect = 13.0 + gain_db(p) + 94.0;
            assert!(
                (snr[k] - expect).abs() < 1e-5,
                "{p}: {} vs {expect}",
                snr[k]
            );
        }
        // Transmitter 2 of a stack of 3 is 20 dB below transmitter 0.
        let stack = sionna_npy(center, size, cell, 3);
        let two = ImportedGrid::from_npy(&stack, Some(2), center, size, cell).unwrap();
        let s2 = two
            .snr_db_on(&g, Quantity::PathGain, 13.0, -94.0, -250.0)
            .unwrap()
            .snr_db;
        assert!((s2[0] - (snr[0] - 20.0)).abs() < 1e-5);
        // RSS and SNR need only the noise, or nothing.
        let rss = ImportedGrid::sionna(
            vec![-50.0; 4],
            center,
            DVec2::splat(60.0),
            DVec2::splat(30.0),
        )
        .unwrap();
        assert_eq!(
            rss.snr_db_on(&g, Quantity::RssDbm, 0.0, -94.0, -250.0)
                .unwrap()
                .snr_db[5],
            44.0
        );
        assert_eq!(
            rss.snr_db_on(&g, Quantity::SnrDb, 0.0, -94.0, -250.0)
                .unwrap()
                .snr_db[5],
            -50.0
        );
    }

    #[test]
    fn fortran_order_and_f64_read_the_same() {
        let (center, size, cell) = (DVec2::new(1.5, 1.0), DVec2::new(3.0, 2.0), DVec2::ONE);
        // Row-major [2, 3] of f64 ...
        let c: Vec<f64> = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let mut bytes = Vec::new();
        {
            use npyz::WriterBuilder;
            let mut w = npyz::WriteOptions::new()
                .default_dtype()
                .shape(&[2, 3])
                .order(npyz::Order::Fortran)
                .writer(&mut bytes)
                .begin_nd()
                .unwrap();
            // ... written column-major: the first index fastest.
            w.extend([1.0, 4.0, 2.0, 5.0, 3.0, 6.0]).unwrap();
            w.finish().unwrap();
        }
        let f = ImportedGrid::from_npy(&bytes, None, center, size, cell).unwrap();
        assert_eq!(f.values, c);
    }

    #[test]
    fn malformed_and_mis_shaped_files_are_refused() {
        let (center, size, cell) = (DVec2::splat(25.0), DVec2::splat(50.0), DVec2::splat(1.0));
        let e = ImportedGrid::from_npy(b"not an npy file", None, center, size, cell).unwrap_err();
        assert!(matches!(e, ImportError::Npy(_)), "{e}");
        assert!(!e.to_string().contains('\n'));
        let wrong = npy_f32(&[10, 50], &[1.0; 500]);
        let e = ImportedGrid::from_npy(&wrong, None, center, size, cell).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the array has shape [10, 50], expected [cells_y, cells_x] = [50, 50] or \
             [num_tx, 50, 50] for size_m / cell_size_m"
        );
        let stack = npy_f32(&[2, 50, 50], &[1.0; 5000]);
        let e = ImportedGrid::from_npy(&stack, None, center, size, cell).unwrap_err();
        assert_eq!(
            e.to_string(),
            "the array holds 2 transmitters: say which with tx"
        );
        let e = ImportedGrid::from_npy(&stack, Some(2), center, size, cell).unwrap_err();
        assert_eq!(
            e.to_string(),
            "tx 2 is not among the 2 transmitters of the array"
        );
        let e = ImportedGrid::from_npy(&stack, None, center, size, DVec2::splat(0.3)).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("size_m 50 along x is not a whole number"),
            "{e}"
        );
        // Truncated data.
        let mut cut = npy_f32(&[50, 50], &[1.0; 2500]);
        cut.truncate(cut.len() - 8);
        assert!(ImportedGrid::from_npy(&cut, None, center, size, cell).is_err());
        // A negative gain, a NaN and an infinite one are refused by cell.
        for (bad, shown) in [(-1.0f32, "-1"), (f32::NAN, "NaN"), (f32::INFINITY, "inf")] {
            let mut values = vec![1.0f32; 2500];
            values[51] = bad;
            let z = ImportedGrid::from_npy(&npy_f32(&[50, 50], &values), None, center, size, cell)
                .unwrap();
            let e = z
                .snr_db_on(&paper(), Quantity::PathGain, 13.0, -94.0, -250.0)
                .unwrap_err();
            assert_eq!(
                e.to_string(),
                format!(
                    "cell (1, 1) of the imported map holds {shown}, which is no path gain \
                     (negative, NaN or infinite)"
                )
            );
        }
    }

    #[test]
    fn cells_without_coverage_get_the_floor_before_the_interpolation() {
        // Path gains of 1e-9 (-90 dB) with three cells that no ray reached
        // (0) and one below the floor (1e-30, -300 dB).
        let (center, size, cell) = (DVec2::splat(25.0), DVec2::splat(50.0), DVec2::ONE);
        let mut values = vec![1e-9f32; 2500];
        for k in [0, 51, 2499] {
            values[k] = 0.0;
        }
        values[7] = 1e-30;
        let map =
            ImportedGrid::from_npy(&npy_f32(&[50, 50], &values), None, center, size, cell).unwrap();
        let own = GridGeometry::new(50.0, 50.0, 1.0).unwrap();
        let r = map
            .snr_db_on(&own, Quantity::PathGain, 13.0, -94.0, -250.0)
            .unwrap();
        assert_eq!(r.floored, 4);
        let floor = 13.0 - 250.0 + 94.0;
        for k in [0, 7, 51, 2499] {
            assert_eq!(r.snr_db[k], floor, "cell {k}");
        }
        let covered = 13.0 + 10.0 * f64::from(1e-9f32).log10() + 94.0;
        assert_eq!(r.snr_db[1], covered);
        // Resampled onto 0.5 m cells, floored first, then interpolated in
        // dB: the half-cell centred at (1.25, 1.25) m lies a quarter of the
        // way from the map's centre (1.5, 1.5), floored, to (0.5, 0.5),
        // covered, along each axis.
        let half = GridGeometry::new(50.0, 50.0, 0.5).unwrap();
        let r = map
            .snr_db_on(&half, Quantity::PathGain, 13.0, -94.0, -250.0)
            .unwrap();
        assert_eq!(r.floored, 4);
        let at = r.snr_db[half.index(nav_core::Cell::new(2, 2))];
        // Weights: (1.5, 1.5) floored 0.75², (0.5, 1.5) and (1.5, 0.5)
        // covered 0.75·0.25 each, (0.5, 0.5) floored (cell 0) 0.25².
        let expected = floor * (0.5625 + 0.0625) + covered * 0.375;
        assert!((at - expected).abs() < 1e-9, "{at} against {expected}");
        // A higher floor takes every cell below it: here all of them.
        let r = map
            .snr_db_on(&own, Quantity::PathGain, 13.0, -94.0, -80.0)
            .unwrap();
        assert_eq!((r.floored, r.snr_db[1]), (2500, 13.0 - 80.0 + 94.0));
        // In a dB map, -inf is no coverage; written in a CSV too.
        let csv = "x_m,y_m,snr_db\n0.5,0.5,20\n1.5,0.5,-inf\n0.5,1.5,20\n1.5,1.5,20\n";
        let two = GridGeometry::new(2.0, 2.0, 1.0).unwrap();
        let r = ImportedGrid::from_csv(csv)
            .unwrap()
            .snr_db_on(&two, Quantity::SnrDb, 13.0, -94.0, -250.0)
            .unwrap();
        assert_eq!((r.floored, r.snr_db[1]), (1, floor));
        assert_eq!(r.snr_db[0], 20.0);
        // +inf and NaN are still no SNR.
        let e = ImportedGrid::from_csv(&csv.replace("-inf", "inf")).unwrap_err();
        assert!(
            e.to_string().contains("neither a finite number nor -inf"),
            "{e}"
        );
    }

    #[test]
    fn an_area_beyond_the_map_names_both_extents() {
        let map = ImportedGrid::sionna(
            vec![0.0; 48 * 50],
            DVec2::new(24.0, 25.0),
            DVec2::new(48.0, 50.0),
            DVec2::ONE,
        )
        .unwrap();
        let e = map
            .snr_db_on(&paper(), Quantity::SnrDb, 0.0, 0.0, -250.0)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "the planning area [0, 50] x [0, 50] m reaches outside the imported map's extent \
             [0, 48] x [0, 50] m"
        );
    }

    /// A `radio-map` CSV of the rows (x, y) given, SNR 20 dB each.
    fn csv_of(points: impl IntoIterator<Item = (f64, f64)>) -> String {
        let mut text = String::from("x_m,y_m,snr_db\n");
        for (x, y) in points {
            text += &format!("{x},{y},20\n");
        }
        text
    }

    #[test]
    fn a_single_row_or_column_has_square_cells_and_covers_only_itself() {
        // One row 1 km north of the paper hall: its cells are 0.5 m tall, not
        // 2 x 1000.25 m, so the hall is not covered.
        let row = csv_of((0..100).map(|i| (0.25 + 0.5 * f64::from(i), 1000.25)));
        let map = ImportedGrid::from_csv(&row).unwrap();
        assert_eq!(map.extent(), [0.0, 50.0, 1000.0, 1000.5]);
        let e = map
            .snr_db_on(&paper(), Quantity::SnrDb, 0.0, 0.0, -250.0)
            .unwrap_err();
        assert!(matches!(e, ImportError::Extent { .. }), "{e}");
        // One column, the same way round.
        let column = csv_of((0..100).map(|j| (-999.75, 0.25 + 0.5 * f64::from(j))));
        let map = ImportedGrid::from_csv(&column).unwrap();
        assert_eq!(map.extent(), [-1000.0, -999.5, 0.0, 50.0]);
        // A hall one cell tall is still covered by its own one-row export.
        let strip = GridGeometry::new(50.0, 0.5, 0.5).unwrap();
        let row = csv_of((0..100).map(|i| (0.25 + 0.5 * f64::from(i), 0.25)));
        let snr = ImportedGrid::from_csv(&row)
            .unwrap()
            .snr_db_on(&strip, Quantity::SnrDb, 0.0, 0.0, -250.0)
            .unwrap()
            .snr_db;
        assert_eq!(snr, vec![20.0; 100]);
        // One cell has no spacing to read.
        let e = ImportedGrid::from_csv(&csv_of([(0.25, 0.25)])).unwrap_err();
        assert!(e.to_string().contains("no lattice spacing"), "{e}");
    }

    #[test]
    fn csv_centres_beyond_the_coordinate_limit_are_refused() {
        let e = ImportedGrid::from_csv(&csv_of([(0.25, 0.25), (1e300, 0.25)])).unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 3: (1e300, 0.25) m is beyond the coordinate limit of 10000000 m"
        );
    }

    #[test]
    fn npy_messages_are_one_line_and_say_what_is_wrong() {
        let (center, size, cell) = (DVec2::splat(25.0), DVec2::splat(50.0), DVec2::splat(1.0));
        // A header that is no Python literal: npyz shows an excerpt with a caret.
        let good = npy_f32(&[50, 50], &[1.0; 2500]);
        let header_len = usize::from(u16::from_le_bytes([good[8], good[9]]));
        let mut bad = good.clone();
        let text = b"hello";
        bad[10..10 + header_len].fill(b' ');
        bad[10..10 + text.len()].copy_from_slice(text);
        bad[9 + header_len] = b'\n';
        let e = ImportedGrid::from_npy(&bad, None, center, size, cell).unwrap_err();
        let m = e.to_string();
        assert!(!m.contains('\n'), "{m}");
        assert!(m.starts_with("not a valid .npy file of floats: "), "{m}");
        assert!(m.contains("at 1:1") && m.contains("expected value"), "{m}");
        // A 2-D array holds one transmitter: a tx beyond it says so, not that
        // the shape is wrong.
        let e = ImportedGrid::from_npy(&good, Some(1), center, size, cell).unwrap_err();
        assert_eq!(
            e.to_string(),
            "tx 1 is not among the transmitters of the array: of shape [50, 50], it holds one (tx 0)"
        );
        assert!(ImportedGrid::from_npy(&good, Some(0), center, size, cell).is_ok());
    }
}
