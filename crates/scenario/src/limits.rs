//! The limits and ranges of a scenario and of a run, each stated once with
//! its reason (docs/model.md §8).
//!
//! [`Scenario::validate`](crate::Scenario::validate) checks a file against
//! all of them, naming the field; a front end that overrides the run (the
//! number of trials, the duration) checks its flags with [`check_run`], the
//! same code, naming the flag. Every limit is checked before anything of its
//! size is allocated, and in floating point where a value comes as one, so
//! that no huge number is ever cast (and saturated) into a small integer.
//!
//! Several limits restate an engine's own (the grid's distance field, the
//! DWA's sample buffers, the fleet's samples per trial): the engines do not
//! depend on this crate, nor this crate on them, and the tests check that
//! each value here equals the engine's and that a scenario at the limit
//! builds in the engine.

use nav_core::{GridGeometry, Num};
use std::ops::RangeInclusive;

// Sizes.

/// The most cells of the planning lattice. 2^25 is 52 times the 640 000
/// cells of a 400 m x 400 m hall at 0.5 m, and no fewer than the grid's
/// distance field could cover at any cell size (its raster has more nodes
/// than the lattice has cells, and at most [`MAX_FIELD_NODES`]): for large
/// halls it is the field, checked next, that decides.
pub const MAX_GRID_CELLS: u64 = 1 << 25;

/// The most nodes of the grid's obstacle-distance raster (the grid crate's
/// `MAX_FIELD_NODES`: 128 MiB of f32). At the default 0.1 m raster step this
/// admits halls up to about 579 m x 579 m.
pub const MAX_FIELD_NODES: u64 = 1 << 25;

/// The distance field's raster step is the grid step divided by the fewest
/// whole parts that bring it to this or below (the grid crate's
/// `TARGET_FIELD_STEP_M`).
pub const FIELD_STEP_TARGET_M: f64 = 0.1;

/// The smallest cell of the planning lattice, m: a millimetre. Below it no
/// AGV lattice makes sense, and coordinates that small would drown in the
/// f32 rounding of the grid's distance queries.
pub const MIN_GRID_STEP_M: f64 = 1e-3;

/// The largest |coordinate| and the longest length, m: the grid crate's
/// `MAX_COORDINATE_M` (parry2d works in f32, which resolves about 1 m at
/// 1e7 m) and the radio crate's. Lengths within it keep every sum and square
/// of lengths finite.
pub const MAX_COORDINATE_M: f64 = 1e7;

/// The most pixels of a Nav2 map's image (4096 x 4096). Reading one keeps
/// about 10 bytes per pixel (the image, its classes, the grid's two nearest
/// blocked columns per pixel), 170 MB at the limit; a 2000 x 2000 map of a
/// 100 m hall at 5 cm loads in a fraction of a second.
pub const MAX_MAP_PIXELS: u64 = 1 << 24;

/// The most AGVs. Each decision of the DWA looks at every other AGV over its
/// horizon, so a sampling time costs O(AGVs²); 1024 is two orders of
/// magnitude beyond the fleets of a hall.
pub const MAX_AGVS: u64 = 1024;

/// The most obstacles: building the grid costs about 20 µs of a core per
/// obstacle (10^5 tiny ones took 2 s on the paper hall and 4 s on the
/// warehouse), so 10^4 keep it well under a second; a hall's walls, racks and
/// pillars are hundreds.
pub const MAX_OBSTACLES: u64 = 10_000;

/// The most transport points: the scenario and every trial check all pairs
/// of points against the arrival radius, 8 million pairs at this limit.
pub const MAX_TRANSPORT_POINTS: u64 = 4096;

/// The most base stations (the radio crate's `MAX_STATIONS`): each costs a
/// shadowing field per trial (about 1.7 ms on the paper's lattice when two
/// trials share an FFT) and a path loss per cell and per query; a hall of the
/// size these limits allow needs far fewer access points.
pub const MAX_BASE_STATIONS: u64 = 64;

/// The clutter densities r of a probabilistic LOS state (the radio crate's
/// `CLUTTER_DENSITY_RANGE`): strictly between no clutter (always LOS) and a
/// floor covered by it (never LOS), each said better by `los` itself.
pub const CLUTTER_DENSITY: RangeInclusive<f64> = 1e-6..=0.999_999;

/// The largest imported radio-map file, bytes: 1 GiB holds 2^24 cells of
/// f64 for 8 transmitters; it is checked before the file is read.
pub const MAX_IMPORT_BYTES: u64 = 1 << 30;

/// The most measurements `radio.estimate` takes (samples, or rows of its
/// file). Exact kriging takes up to `kriging::MAX_EXACT` (4096), local
/// kriging the rest; each tile of local kriging scans them all once.
pub const MAX_MEASUREMENTS: u64 = 1 << 20;
/// The largest measurement noise of `radio.estimate`, dB: above the
/// shadowing itself, measurements say nothing.
pub const MAX_NOISE_STD_DB: f64 = 30.0;
/// The largest `radio.estimate.confidence_k`.
pub const MAX_CONFIDENCE_K: f64 = 5.0;
/// The largest file of measurements, bytes.
pub const MAX_MEASUREMENT_BYTES: u64 = 16 << 20;

/// The largest scenario file, bytes: 64 MiB, far above a scenario at every
/// count limit written compactly (10^4 obstacles and 4096 transport points
/// of the warehouse's sizes take about 1.1 MB; the shipped warehouse is
/// 14 KB). Checked from the file's size before it is read (docs/model.md §8,
/// "Input files").
pub const MAX_SCENARIO_BYTES: u64 = 64 << 20;

/// The most trials of a run: a thousand times the paper's 1000.
pub const MAX_TRIALS: u64 = 1_000_000;

/// The most sampling times K of a trial (t_k for k = 0..=K): K + 1 samples of
/// one AGV must fit [`MAX_TRIAL_SAMPLES`]. At Δt = 1 s that is 8.5 years.
pub const MAX_STEPS: u64 = MAX_TRIAL_SAMPLES - 1;

/// The most SE samples of one trial, (K + 1) x AGVs (the fleet simulator's
/// `MAX_SAMPLES`, 2 GiB of SE alone).
pub const MAX_TRIAL_SAMPLES: u64 = 1 << 28;

/// The memory the kept outcomes of a run may take: 8 GiB, a third of the
/// 24 GiB machine the project is measured on. See [`kept_outcome_bytes`].
pub const KEPT_OUTCOME_BUDGET_BYTES: u64 = 8 << 30;

/// Methods of the experiment a scenario describes, run on the same trials:
/// the length of qosnav's `Method::ALL`, which this crate cannot name; qosnav
/// fails to build when the two differ, so adding a method updates this too.
pub const EXPERIMENT_METHODS: u64 = 2;

/// The largest slot slack: the DP's work and policy grow linearly with
/// N = ceil(slack · P), and a slack of 10 already lets a trajectory take ten
/// times the shortest path's slots (the paper's is 1.3; the sweep's largest
/// 2.2).
pub const MAX_SLOT_SLACK: f64 = 10.0;

/// The most samples of v or ω across the DWA's window (the DWA's
/// `MAX_SAMPLES`: its predictions live in stack buffers of this size).
pub const MAX_DWA_SAMPLES: u32 = 64;

/// The longest dyob horizon K of the DWA, in sampling times (the DWA's
/// `MAX_HORIZON_STEPS`).
pub const MAX_DWA_HORIZON_STEPS: u32 = 32;

// Ranges of physical quantities.

/// Carrier frequencies, GHz: TR 38.901's range of validity (the radio
/// crate's `CARRIER_RANGE_GHZ`).
pub const CARRIER_GHZ: RangeInclusive<f64> = 0.5..=100.0;

/// Transmit power, dBm (1 nW to 1 kW; the radio crate's
/// `TX_POWER_RANGE_DBM`). The scenario gives it in mW.
pub const TX_POWER_DBM: RangeInclusive<f64> = -60.0..=60.0;

/// Noise power, dBm: from below thermal noise at 1 K in 1 Hz to the strongest
/// transmitter (the radio crate's `NOISE_RANGE_DBM`).
pub const NOISE_DBM: RangeInclusive<f64> = -200.0..=60.0;

/// The largest shadowing standard deviation, dB (the radio crate's
/// `MAX_SHADOWING_STD_DB`, more than twice TR 38.901's largest σ_SF).
pub const MAX_SHADOWING_STD_DB: f64 = 20.0;

/// The longest shadowing decorrelation distance, as a fraction of the hall's
/// longer side. Beyond it the field is nearly constant over the hall, and the
/// exact circulant embedding (docs/model.md §1) needs a torus many times the
/// lattice: its search took 2.5 s at 1.0 (50 m on the 50 m paper hall) and
/// failed after 11 s at 2.0, against 0.45 s at 0.5. TR 38.901's InF
/// decorrelation is 10 m, the paper's 20 m.
pub const MAX_DECORRELATION_PER_SIDE: f64 = 0.5;

/// The longest shadowing decorrelation distance in cells of the lattice: the
/// torus the embedding needs grows with it. On the paper hall the search took
/// 1.7 s at 100 cells (0.2 m cells), 5.7 s at 160 (0.125 m) and failed after
/// 9.3 s at 200 (0.1 m); the paper's is 40.
pub const MAX_DECORRELATION_CELLS: f64 = 100.0;

/// The largest exponent a of a custom path-loss law (TR 38.901's steepest is
/// 3.57); a must be positive, so that loss grows with distance.
pub const MAX_PATH_LOSS_EXPONENT: f64 = 10.0;

/// The offsets b of a custom path-loss law, dB.
pub const PATH_LOSS_OFFSET_DB: RangeInclusive<f64> = -200.0..=200.0;

/// The carrier factors c of a custom path-loss law.
pub const CARRIER_FACTOR: RangeInclusive<f64> = -10.0..=10.0;

/// The fastest AGV, m/s, and its largest acceleration, m/s²: beyond any
/// vehicle of a hall; together with [`MAX_TIME_STEP_S`] and [`MAX_STEPS`]
/// they keep every position finite.
pub const MAX_SPEED_MPS: f64 = 100.0;

/// See [`MAX_SPEED_MPS`].
pub const MAX_ACCEL_MPS2: f64 = 100.0;

/// The largest yaw rate, deg/s (ten turns a second), and yaw acceleration,
/// deg/s².
pub const MAX_YAW_RATE_DEGPS: f64 = 3600.0;

/// See [`MAX_YAW_RATE_DEGPS`].
pub const MAX_YAW_ACCEL_DEGPS2: f64 = 3600.0;

/// The longest sampling time Δt and DP slot Δdp, s: a control held, or a
/// slot lasting, more than an hour describes no AGV.
pub const MAX_TIME_STEP_S: f64 = 3600.0;

/// The largest DWA weight α, β or ε. Only their ratios matter; within 1e6
/// the objective G stays finite and none of its terms drowns in rounding.
pub const MAX_WEIGHT: f64 = 1e6;

/// A run too large for a limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitError {
    #[error("must be at least {min}, got {value}")]
    TooFew { value: u64, min: u64 },
    #[error("must be at most {max}, got {value}")]
    TooMany { value: u64, max: u64 },
    #[error("must be a positive number of seconds, got {}", Num(*.0))]
    BadDuration(f64),
    #[error(
        "{} s is {} sampling times of {} s, more than the limit of {MAX_STEPS}",
        Num(*.duration_s), Num(*.steps), Num(*.sampling_time_s)
    )]
    TooLong {
        duration_s: f64,
        sampling_time_s: f64,
        /// D / Δt, rounded.
        steps: f64,
    },
    #[error(
        "{} s is not a whole number of sampling times of {} s",
        Num(*.duration_s), Num(*.sampling_time_s)
    )]
    NotWhole {
        duration_s: f64,
        sampling_time_s: f64,
    },
    #[error(
        "{agvs} AGVs over {} sampling times are {samples} SE samples per trial, more than the limit of {MAX_TRIAL_SAMPLES}",
        .steps + 1
    )]
    TooManySamples { agvs: u64, steps: u64, samples: u64 },
    #[error(
        "{trials} trials x {methods} methods x {agvs} AGVs x {} sampling times of SE kept take {:.1} GiB, more than the budget of {} GiB",
        .steps + 1,
        gib(*.bytes),
        gib(KEPT_OUTCOME_BUDGET_BYTES)
    )]
    OutcomeMemory {
        trials: u64,
        methods: u64,
        agvs: u64,
        steps: u64,
        bytes: u64,
    },
}

fn gib(bytes: u64) -> f64 {
    bytes as f64 / f64::from(1u32 << 30)
}

/// Which parameter of a run a [`RunLimitError`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunParameter {
    /// The simulated time per trial (`simulation.duration_s`, `--duration-s`).
    Duration,
    /// The number of trials (`simulation.trials`, `--trials`).
    Trials,
}

/// A run beyond a limit, and the parameter to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{error}")]
pub struct RunLimitError {
    pub parameter: RunParameter,
    pub error: LimitError,
}

/// The size of a run of trials, as [`check_run`] checks it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSize {
    pub agvs: u64,
    /// D, s.
    pub duration_s: f64,
    /// Δt, s: positive and finite (the scenario's `dwa.sampling_time_s`).
    pub sampling_time_s: f64,
    pub trials: u64,
    /// How many methods run on every trial (each keeps its outcomes).
    pub methods: u64,
}

/// Checks a run against every limit and returns K, its last sampling time
/// (D = K·Δt). In order: D a positive whole number of Δt with K within
/// [`MAX_STEPS`]; trials within 1..=[`MAX_TRIALS`]; (K + 1)·AGVs within
/// [`MAX_TRIAL_SAMPLES`]; the kept outcomes within
/// [`KEPT_OUTCOME_BUDGET_BYTES`] (named as a matter of trials, the usual
/// knob, though a shorter duration helps as much).
///
/// `K = round(D / Δt)` with a relative slack of 1e-9, the rule of the fleet
/// simulator's `FleetConfig::last_step`, so both agree on every D and Δt.
pub fn check_run(run: &RunSize) -> Result<u64, RunLimitError> {
    let duration = |error| RunLimitError {
        parameter: RunParameter::Duration,
        error,
    };
    let trials = |error| RunLimitError {
        parameter: RunParameter::Trials,
        error,
    };
    let (d, dt) = (run.duration_s, run.sampling_time_s);
    if !(d.is_finite() && d > 0.0) {
        return Err(duration(LimitError::BadDuration(d)));
    }
    let k = (d / dt).round();
    // Compared as f64 before any cast, so an infinite or huge quotient is
    // "too long" and never saturates into an integer. Δt is positive and
    // finite (the caller's contract), so K is never NaN; a NaN Δt would be.
    if k.is_nan() || k > MAX_STEPS as f64 {
        return Err(duration(LimitError::TooLong {
            duration_s: d,
            sampling_time_s: dt,
            steps: k,
        }));
    }
    if (k * dt - d).abs() > 1e-9 * d.max(1.0) || k < 1.0 {
        return Err(duration(LimitError::NotWhole {
            duration_s: d,
            sampling_time_s: dt,
        }));
    }
    let steps = k as u64;
    at_least(run.trials, 1).map_err(trials)?;
    at_most(run.trials, MAX_TRIALS).map_err(trials)?;
    let samples = (steps + 1).saturating_mul(run.agvs);
    if samples > MAX_TRIAL_SAMPLES {
        return Err(duration(LimitError::TooManySamples {
            agvs: run.agvs,
            steps,
            samples,
        }));
    }
    let bytes = kept_outcome_bytes(run.agvs, steps, run.trials, run.methods);
    if bytes > KEPT_OUTCOME_BUDGET_BYTES {
        return Err(trials(LimitError::OutcomeMemory {
            trials: run.trials,
            methods: run.methods,
            agvs: run.agvs,
            steps,
            bytes,
        }));
    }
    Ok(steps)
}

/// The bytes the outcomes of a run keep: every trial keeps each AGV's SE at
/// every sampling time, as an f64, for each method:
/// trials x methods x AGVs x (K + 1) x 8. Saturates at `u64::MAX`.
pub fn kept_outcome_bytes(agvs: u64, steps: u64, trials: u64, methods: u64) -> u64 {
    [agvs, steps.saturating_add(1), trials, methods]
        .iter()
        .try_fold(8u64, |bytes, &n| bytes.checked_mul(n))
        .unwrap_or(u64::MAX)
}

/// `value >= min`, as a [`LimitError`].
pub fn at_least(value: u64, min: u64) -> Result<(), LimitError> {
    if value >= min {
        Ok(())
    } else {
        Err(LimitError::TooFew { value, min })
    }
}

/// `value <= max`, as a [`LimitError`].
pub fn at_most(value: u64, max: u64) -> Result<(), LimitError> {
    if value <= max {
        Ok(())
    } else {
        Err(LimitError::TooMany { value, max })
    }
}

/// The nodes of the obstacle-distance raster the grid crate lays over
/// `geometry`: (intervals + 1) per axis, each interval at most
/// [`FIELD_STEP_TARGET_M`] and the cell corners on nodes.
pub fn field_nodes(geometry: &GridGeometry) -> u64 {
    let step = field_step(geometry);
    // The tolerance keeps 50 / 0.1 (500.00000000000006 in binary) at 500.
    let intervals = |len: f64| ((len / step) * (1.0 - 1e-12)).ceil().max(1.0);
    let nodes = (intervals(geometry.width_m()) + 1.0) * (intervals(geometry.height_m()) + 1.0);
    // Whole numbers below 2^53 are exact; anything larger is refused anyway.
    nodes.min(u64::MAX as f64) as u64
}

/// The raster step of the distance field over `geometry`, m: the grid step
/// divided by the fewest whole parts that bring it to
/// [`FIELD_STEP_TARGET_M`] or below (the grid crate's `default_field_step`).
pub fn field_step(geometry: &GridGeometry) -> f64 {
    let step = geometry.step_m();
    step / (step / FIELD_STEP_TARGET_M * (1.0 - 1e-12)).ceil().max(1.0)
}

/// The largest required rate, Mbit/s: 1 Tbit/s, beyond any cell.
pub const MAX_RATE_MBPS: f64 = 1e6;

/// The longest survival time, s: a day.
pub const MAX_SURVIVAL_S: f64 = 86_400.0;

/// The most QoS classes.
pub const MAX_QOS_CLASSES: u64 = 64;

#[cfg(test)]
mod tests {
    use super::*;

    fn paper(trials: u64, duration_s: f64) -> RunSize {
        RunSize {
            agvs: 3,
            duration_s,
            sampling_time_s: 1.0,
            trials,
            methods: EXPERIMENT_METHODS,
        }
    }

    #[test]
    fn kept_outcomes_by_hand() {
        // The paper's run: 1000 x 2 x 3 x 3601 x 8 bytes.
        assert_eq!(kept_outcome_bytes(3, 3600, 1000, 2), 172_848_000);
        assert_eq!(kept_outcome_bytes(0, 3600, 1000, 2), 0);
        assert_eq!(kept_outcome_bytes(3, u64::MAX, 1, 1), u64::MAX);
        assert_eq!(kept_outcome_bytes(u64::MAX, 1, u64::MAX, 2), u64::MAX);
        assert_eq!(check_run(&paper(1000, 3600.0)), Ok(3600));
    }

    #[test]
    fn each_limit_names_its_parameter() {
        let duration = |e: RunLimitError| (e.parameter == RunParameter::Duration, e.to_string());
        let trials = |e: RunLimitError| (e.parameter == RunParameter::Trials, e.to_string());
        let cases = [
            (
                paper(1, 1e39),
                duration as fn(_) -> _,
                "1e39 s is 1e39 sampling times of 1 s, more than the limit of 268435455",
            ),
            (
                paper(1, f64::INFINITY),
                duration,
                "must be a positive number of seconds, got inf",
            ),
            (
                paper(1, 10.5),
                duration,
                "10.5 s is not a whole number of sampling times of 1 s",
            ),
            (
                paper(1, 0.4),
                duration,
                "0.4 s is not a whole number of sampling times of 1 s",
            ),
            (paper(0, 60.0), trials, "must be at least 1, got 0"),
            (
                paper(u64::MAX, 60.0),
                trials,
                "must be at most 1000000, got 18446744073709551615",
            ),
            (
                paper(1, 1e8),
                duration,
                "3 AGVs over 100000001 sampling times are 300000003 SE samples per trial, more than the limit of 268435456",
            ),
            (
                paper(1_000_000, 3600.0),
                trials,
                "1000000 trials x 2 methods x 3 AGVs x 3601 sampling times of SE kept take 161.0 GiB, more than the budget of 8 GiB",
            ),
        ];
        for (run, which, message) in cases {
            let (right, text) = which(check_run(&run).unwrap_err());
            assert!(right, "{run:?}");
            assert_eq!(text, message);
        }
        // 2e38 and 3.5e38 once gave a wrapped sample count; an infinite
        // quotient is too long as well.
        for d in [2e38, 3.5e38, 1e308] {
            assert!(matches!(
                check_run(&paper(1, d)).unwrap_err().error,
                LimitError::TooLong { .. }
            ));
        }
        let tiny_step = RunSize {
            sampling_time_s: 1e-300,
            ..paper(1, 1e10)
        };
        assert!(matches!(
            check_run(&tiny_step).unwrap_err().error,
            LimitError::TooLong { .. }
        ));
    }

    #[test]
    fn the_memory_budget_is_exact() {
        // 8 GiB / (8 bytes x 2 methods x 3 AGVs x 3601 samples) = 49 696.5 trials.
        assert_eq!(check_run(&paper(49_696, 3600.0)), Ok(3600));
        assert!(check_run(&paper(49_697, 3600.0)).is_err());
    }

    #[test]
    fn field_steps_put_cell_corners_on_nodes() {
        let g = |w, step| GridGeometry::new(w, w, step).unwrap();
        assert_eq!(field_step(&g(50.0, 0.5)), 0.1);
        assert_eq!(field_nodes(&g(50.0, 0.5)), 501 * 501);
        assert_eq!(field_nodes(&g(600.0, 0.5)), 6001 * 6001);
        assert_eq!(field_step(&g(3.0, 0.05)), 0.05);
        assert_eq!(field_nodes(&g(3.0, 0.05)), 61 * 61);
        assert_eq!(field_step(&g(30.0, 0.3)), 0.3 / 3.0);
        assert_eq!(field_nodes(&g(30.0, 0.3)), 301 * 301);
    }
}
