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
mod map;
mod normal;
mod pathloss;
mod shadowing;

pub use config::RadioConfig;
pub use map::RadioGrid;
pub use pathloss::{MIN_DISTANCE_M, PathLossModel};
pub use shadowing::{
    MAX_TORUS_CELLS, NEGATIVE_MASS_TOLERANCE, ShadowingField, ShadowingGenerator, trial_field,
};

/// What can go wrong building a radio map.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RadioError {
    #[error("{name} must be {expected}, got {value}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("a shadowing field needs one value per cell: {expected}, got {got}")]
    WrongLength { expected: usize, got: usize },
    #[error(
        "the shadowing field is for a {}x{} lattice of {} m cells, the map for {}x{} of {} m",
        .field.0, .field.1, .field.2, .map.0, .map.1, .map.2
    )]
    GeometryMismatch {
        /// (nx, ny, step) of the map.
        map: (u32, u32, f64),
        /// (nx, ny, step) of the field.
        field: (u32, u32, f64),
    },
    #[error(
        "no torus of at most {max_cells} cells embeds the exponential covariance with \
         d_cor = {decorrelation_m} m for the {nx}x{ny} lattice without negative eigenvalues; \
         a shorter decorrelation distance or a coarser lattice would fit"
    )]
    TorusSearchFailed {
        nx: u32,
        ny: u32,
        decorrelation_m: f64,
        max_cells: usize,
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
