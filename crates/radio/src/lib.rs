//! 3GPP indoor-factory path loss with exactly correlated shadowing: the SNR
//! and spectral-efficiency maps of qosnav.
//!
//! * [`PathLossModel`]: TR 38.901 InF path loss (SH, SL, DL, DH NLOS, LOS) or
//!   custom (a, b, c) coefficients, evaluated at the exact 3-D distance.
//! * [`ShadowingGenerator`]: Gaussian shadowing ξ (dB) with covariance
//!   σ²·exp(-d/d_cor) between any two cell centres, exact in distribution by
//!   circulant embedding on a torus found automatically; one field per trial,
//!   drawn from the trial's seed, two trials per complex FFT.
//! * [`RadioGrid`]: the [`nav_core::RadioMap`] of one trial: SNR (eq. 3) and
//!   SE = log2(1 + SNR) per cell and at any point.
//!
//! # Choices the model leaves open
//!
//! * **Distance.** d is the 3-D distance between the antennas, clamped below
//!   at 1 m ([`MIN_DISTANCE_M`], the lower validity limit of the InF
//!   formulas), so a BS at AGV height gives a finite SNR right under it.
//! * **Torus.** The smallest sizes of the search sequence (2/3/5-smooth, at
//!   least 2(n - 1) per axis, the axis with less padding grown first) whose
//!   spectrum has a negative mass of at most [`NEGATIVE_MASS_TOLERANCE`]; the
//!   rest is clipped, which moves any covariance by at most that times σ².
//!   For the paper's lattice (100 x 100 at 0.5 m, d_cor = 20 m) that is
//!   375 x 375, with no negative eigenvalue at all; 360 x 375 still has some.
//!   A torus beyond [`MAX_TORUS_CELLS`] is refused with an error, not
//!   approximated.
//! * **Trials in pairs.** Trials 2m and 2m + 1 share one complex FFT: the
//!   real part of the noise comes from trial 2m's shadowing seed
//!   (`nav_core::seed::stream_seed(S, 2m, Stream::Shadowing)`), the imaginary
//!   part from trial 2m + 1's, each through its own `Pcg64Mcg`. The field of
//!   a trial is therefore a function of both seeds of its pair, and still a
//!   pure function of (lattice, σ, d_cor, S, trial).
//! * **Reproducibility.** Normal draws use Marsaglia's polar method (no
//!   tables, one `ln` per pair), the FFT rustfft's scalar kernels (the SIMD
//!   ones are picked per CPU and round differently). A seed gives the same
//!   bits on every run of a build; across machines only the platform's libm
//!   (`ln`, `exp`, and the `sin`/`cos` of rustfft's twiddles) can move the
//!   last bits.
//! * **Positions outside the area** get the exact path loss and the border's
//!   shadowing (the bilinear look-up is clamped).
//!
//! ```
//! use nav_core::{GridGeometry, RadioMap};
//! use radio::{RadioConfig, RadioGrid, ShadowingGenerator};
//!
//! let geometry = GridGeometry::new(50.0, 50.0, 0.5)?;
//! let config = RadioConfig::default();
//! let shadowing = ShadowingGenerator::for_config(&config, geometry)?;
//! let map = RadioGrid::new(&config, geometry, &shadowing.field(0, 3))?;
//! assert_eq!(map.se_cells().len(), 10_000);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod config;
mod import;
mod los;
mod map;
mod network;
mod normal;
mod pathloss;
mod shadowing;

use nav_core::{Cell, Num};

pub use config::{
    CARRIER_FACTOR_RANGE, CARRIER_RANGE_GHZ, MAX_COORDINATE_M, MAX_PATH_LOSS_EXPONENT,
    MAX_SHADOWING_STD_DB, NOISE_RANGE_DBM, PATH_LOSS_OFFSET_RANGE_DB, RadioConfig,
    TX_POWER_RANGE_DBM,
};
pub use import::{ImportError, ImportedGrid, Quantity, npy_f32};
pub use los::{
    CLUTTER_DENSITY_RANGE, Clutter, LOS_SHADOWING_STD_DB, LosModel, is_los, los_probability,
    normal_cdf,
};
pub use map::RadioGrid;
pub use network::{Interference, Link, MAX_STATIONS, Network};
pub use pathloss::{MIN_DISTANCE_M, PathLossModel};
pub use shadowing::{
    MAX_TORUS_CELLS, NEGATIVE_MASS_TOLERANCE, ShadowingField, ShadowingGenerator, los_seed,
    station_seed, trial_field,
};

/// What can go wrong building a radio map.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RadioError {
    /// A parameter outside its domain.
    #[error("{name} must be {expected}, got {}", Num(*.value))]
    InvalidParameter {
        /// The parameter, with its unit.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// A parameter outside the range the model is stated for (see
    /// [`RadioConfig::validate`]).
    #[error("{name} must be within {}..={}, got {}", Num(*.min), Num(*.max), Num(*.value))]
    OutOfRange {
        /// The parameter, with its unit.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The smallest value allowed.
        min: f64,
        /// The largest value allowed.
        max: f64,
    },
    /// A field given by value with the wrong number of cells.
    #[error("a shadowing field needs one value per cell: {expected}, got {got}")]
    WrongLength {
        /// Cells of the lattice.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A shadowing field drawn for another lattice than the map's.
    #[error(
        "the shadowing field is for a {}x{} lattice of {} m cells, the map for {}x{} of {} m",
        .field.0, .field.1, Num(.field.2), .map.0, .map.1, Num(.map.2)
    )]
    GeometryMismatch {
        /// (nx, ny, step) of the map.
        map: (u32, u32, f64),
        /// (nx, ny, step) of the field.
        field: (u32, u32, f64),
    },
    /// The covariance cannot be embedded exactly within the size limit.
    #[error(
        "no torus of at most {max_cells} cells embeds the exponential covariance with \
         d_cor = {} m for the {nx}x{ny} lattice without negative eigenvalues; \
         a shorter decorrelation distance or a coarser lattice would fit",
        Num(*.decorrelation_m)
    )]
    TorusSearchFailed {
        /// Cells of the lattice along x.
        nx: u32,
        /// Cells of the lattice along y.
        ny: u32,
        /// d_cor, m.
        decorrelation_m: f64,
        /// The largest torus tried, [`MAX_TORUS_CELLS`].
        max_cells: usize,
    },
    /// A network of no base station, or of more than [`MAX_STATIONS`].
    #[error("a network needs 1 to {max} base stations, got {got}")]
    StationCount {
        /// Stations given.
        got: usize,
        /// [`MAX_STATIONS`].
        max: usize,
    },
    /// A base station's own parameter refused.
    #[error("base station {station}: {source}")]
    Station {
        /// Its index, from 0.
        station: usize,
        /// What is wrong with it.
        source: Box<RadioError>,
    },
    /// A parameter of the receiver (the AGV) that differs between stations.
    #[error("base station {station}: {what} must be the same for every station")]
    ReceiverMismatch {
        /// The first station that differs from station 0.
        station: usize,
        /// The parameter.
        what: &'static str,
    },
    /// Not one shadowing field per base station.
    #[error("a network of {expected} base stations needs as many shadowing fields, got {got}")]
    FieldCount {
        /// Stations.
        expected: usize,
        /// Fields given.
        got: usize,
    },
    /// An imported map with a LOS state: the import is the whole link.
    #[error("an imported map is the whole link: it takes no LOS state")]
    LosWithImport,
    /// A LOS state asked of a model without a LOS law.
    #[error("a LOS state needs an InF NLOS path-loss model (sl, dl, sh or dh)")]
    LosWithoutNlosModel,
    /// A probabilistic LOS state without its Gaussian field.
    #[error("base station {station} has a probabilistic LOS state but no LOS field was given")]
    MissingLosField {
        /// The station, from 0.
        station: usize,
    },
    /// A cell whose SNR or SE is not a finite number: a map must never hand
    /// infinities or NaN to a planner or an output file.
    #[error(
        "cell ({}, {}) gets SNR {} dB and SE {} bit/s/Hz, not finite numbers",
        .cell.i, .cell.j, Num(*.snr_db), Num(*.se)
    )]
    NonFiniteLink {
        /// The first such cell in index order.
        cell: Cell,
        /// Its SNR, dB.
        snr_db: f64,
        /// Its SE, bit/s/Hz.
        se: f64,
    },
}

/// `Ok` if `ok`, else the error naming the parameter.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), RadioError> {
    if ok {
        Ok(())
    } else {
        Err(RadioError::InvalidParameter {
            name,
            value,
            expected,
        })
    }
}

/// `Ok` if `value` lies in `range`, else the error naming the parameter and
/// the range (a NaN lies in no range).
pub(crate) fn check_range(
    name: &'static str,
    value: f64,
    range: &std::ops::RangeInclusive<f64>,
) -> Result<(), RadioError> {
    if range.contains(&value) {
        Ok(())
    } else {
        Err(RadioError::OutOfRange {
            name,
            value,
            min: *range.start(),
            max: *range.end(),
        })
    }
}
