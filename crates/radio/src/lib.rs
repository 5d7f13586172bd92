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

// Modules in layers, each using only those above it, so that no two import
// each other: errors (error), the ranges of the model (limits), normal draws
// (normal), path loss (pathloss), the LOS state (los), the link budget
// (config), shadowing fields (shadowing), networks (network), imported maps
// (import), and the map built on all of them (map).
mod config;
mod error;
mod import;
mod limits;
mod los;
mod map;
mod network;
mod normal;
mod pathloss;
mod shadowing;

pub use config::RadioConfig;
pub use error::RadioError;
pub use import::{ImportError, ImportedGrid, Quantity, Resampled, npy_f32};
pub use limits::{
    CARRIER_FACTOR_RANGE, CARRIER_RANGE_GHZ, CLUTTER_DENSITY_RANGE, MAX_COORDINATE_M,
    MAX_PATH_LOSS_EXPONENT, MAX_SHADOWING_STD_DB, NOISE_RANGE_DBM, PATH_LOSS_OFFSET_RANGE_DB,
    TX_POWER_RANGE_DBM,
};
pub use los::{Clutter, LOS_SHADOWING_STD_DB, LosModel, is_los, los_probability, normal_cdf};
pub use map::RadioGrid;
pub use network::{Interference, Link, MAX_STATIONS, Network};
pub use normal::normal_pair;
pub use pathloss::{MIN_DISTANCE_M, PathLossModel};
pub use shadowing::{
    MAX_TORUS_CELLS, NEGATIVE_MASS_TOLERANCE, ShadowingField, ShadowingGenerator, los_seed,
    station_seed, trial_field,
};
