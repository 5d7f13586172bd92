use serde::{Deserialize, Serialize};

/// A whole scenario. Field names carry their units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub area: Area,
    /// The one base station of the paper; `base_stations` gives several.
    /// Neither given: the paper's station. Read them through
    /// [`Scenario::stations`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_station: Option<BaseStation>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_stations: Option<Vec<BaseStation>>,
    #[serde(default)]
    pub agvs: Agvs,
    #[serde(default)]
    pub radio: Radio,
    #[serde(default)]
    pub planning: Planning,
    #[serde(default)]
    pub dwa: Dwa,
    #[serde(default)]
    pub simulation: Simulation,
    #[serde(default)]
    pub fleet: Fleet,
    /// The floor from a Nav2 map (docs/model.md §2, "Maps from Nav2"); the
    /// obstacles below come on top of it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<Layout>,
    /// What the factory requires of each AGV's link (docs/model.md §5,
    /// "QoS"); without it no output reports QoS.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qos: Option<Qos>,
    /// Walls, shelves, pillars: walls are obstacles like any other. None by
    /// default: beside a Nav2 map the map is the layout.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    pub transport_points: Vec<Point>,
    /// The folder that relative paths of the file (`layout.ros_map`,
    /// `radio.import.path`) are relative to: the scenario file's own. Not a
    /// field of the file.
    #[serde(skip)]
    pub base_dir: Option<std::path::PathBuf>,
}

/// A layout read from a Nav2 / ROS map_server map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    /// The map's YAML file, relative to the scenario file.
    pub ros_map: String,
    /// What the map's unknown pixels are.
    #[serde(default)]
    pub unknown: UnknownPixels,
    /// A Nav2 keepout mask (its YAML, relative to the scenario file): its
    /// occupied pixels are obstacles for planning and the DWA, not for the
    /// radio (docs/model.md §2, "Keepout and speed zones").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keepout: Option<String>,
    /// A Nav2 speed mask (its YAML, relative to the scenario file), read
    /// with `speed_filter` as Nav2's speed filter reads it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<String>,
    /// What a speed mask's values mean: the parameters of Nav2's
    /// costmap_filter_info_server for it.
    #[serde(default, skip_serializing_if = "SpeedFilter::is_default")]
    pub speed_filter: SpeedFilter,
}

/// How a speed mask's values become limits, as Nav2's speed filter reads
/// them: a value v in 1..=100 gives `base + multiplier · v`, in percent of
/// the AGVs' limits or in m/s (docs/model.md §2, "Keepout and speed zones").
/// The defaults are those of nav2_bringup's `nav2_params.yaml`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedFilter {
    /// `percent` (Nav2's filter type 1) or `absolute` (type 2, m/s).
    #[serde(rename = "type")]
    pub kind: SpeedLimitKind,
    pub base: f64,
    pub multiplier: f64,
}

impl SpeedFilter {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

impl Default for SpeedFilter {
    fn default() -> Self {
        Self {
            kind: SpeedLimitKind::Percent,
            base: 100.0,
            multiplier: -1.0,
        }
    }
}

/// The unit of a speed mask's limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpeedLimitKind {
    /// Percent of the AGVs' speed and yaw-rate limits.
    Percent,
    /// m/s; the yaw-rate limit shrinks in the same proportion.
    Absolute,
}

/// What the unknown pixels of a map are for planning.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UnknownPixels {
    /// Obstacles: no AGV is sent where nobody has looked.
    #[default]
    Obstacle,
    Free,
}

/// The hall `[0, width] x [0, height]` and the planning lattice over it;
/// with a Nav2 map, the map's extent `[x0, x0 + width] x [y0, y0 + height]`
/// in the map frame, (x0, y0) its origin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Area {
    pub width_m: f64,
    pub height_m: f64,
    /// Δarea.
    pub grid_step_m: f64,
    /// The map frame position of the area's corner: (0, 0) without a map,
    /// the map's origin with one, and `None` until the map is read. Not a
    /// field of the file.
    #[serde(skip)]
    pub origin_m: Option<[f64; 2]>,
}

impl Default for Area {
    fn default() -> Self {
        Self {
            width_m: 50.0,
            height_m: 50.0,
            grid_step_m: 0.5,
            origin_m: None,
        }
    }
}

/// A base station (an access point) of the hall. Its position has no
/// default (docs/model.md §1, "Several base stations"): a station left
/// without `x_m` would stand silently at the paper's (25, 25) m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseStation {
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    pub x_m: f64,
    pub y_m: f64,
    #[serde(default = "default_station_height_m")]
    pub height_m: f64,
    /// `null`: `radio.tx_power_mw`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tx_power_mw: Option<f64>,
    /// Stations on one channel interfere under `radio.interference:
    /// "co-channel"`.
    #[serde(default)]
    pub channel: u32,
}

fn default_station_height_m() -> f64 {
    BaseStation::default().height_m
}

impl Default for BaseStation {
    fn default() -> Self {
        Self {
            name: String::new(),
            x_m: 25.0,
            y_m: 25.0,
            height_m: 15.0,
            tx_power_mw: None,
            channel: 0,
        }
    }
}

impl Scenario {
    /// The base stations, in the order that numbers them: `base_stations`,
    /// or `base_station` as a list of one, or the paper's station.
    pub fn stations(&self) -> Vec<BaseStation> {
        match (&self.base_stations, &self.base_station) {
            (Some(list), _) => list.clone(),
            (None, Some(one)) => vec![one.clone()],
            (None, None) => vec![BaseStation::default()],
        }
    }

    /// The field path of station `k` as the file spells it.
    pub fn station_path(&self, k: usize) -> String {
        if self.base_stations.is_some() {
            format!("base_stations[{k}]")
        } else {
            "base_station".to_string()
        }
    }
}

/// How the stations' signals combine (docs/model.md §1, "Several base
/// stations").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interference {
    /// SNR of the serving station.
    #[default]
    None,
    /// SINR: the other stations on the serving station's channel interfere.
    CoChannel,
}

/// The fleet: how many AGVs and their motion limits (eqs. 2a-2d).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Agvs {
    pub count: usize,
    pub antenna_height_m: f64,
    /// V.
    pub max_speed_mps: f64,
    /// Ω.
    pub max_yaw_rate_degps: f64,
    /// A^v.
    pub max_accel_mps2: f64,
    /// A^ω.
    pub max_yaw_accel_degps2: f64,
    /// A task is finished when the AGV is this near its destination.
    pub arrival_radius_m: f64,
}

impl Default for Agvs {
    fn default() -> Self {
        Self {
            count: 3,
            antenna_height_m: 1.0,
            max_speed_mps: 1.0,
            max_yaw_rate_degps: 40.0,
            max_accel_mps2: 0.2,
            max_yaw_accel_degps2: 40.0,
            arrival_radius_m: 0.5,
        }
    }
}

/// The uplink of eq. (3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Radio {
    pub tx_power_mw: f64,
    pub carrier_ghz: f64,
    /// Spectral efficiency does not depend on it; it is kept so a rate can be
    /// derived (rate = B·SE).
    pub bandwidth_mhz: f64,
    pub noise_dbm: f64,
    pub path_loss: PathLoss,
    pub shadowing: Shadowing,
    pub interference: Interference,
    #[serde(skip_serializing_if = "Clutter::is_unset")]
    pub clutter: Clutter,
    /// A map made elsewhere in place of path loss (docs/model.md §1,
    /// "Imported maps").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub import: Option<Import>,
    /// What the planners know of the map: an estimate from measurements
    /// (docs/model.md §1, "Maps learned from measurements"); without it they
    /// plan on the trial's true map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate: Option<Estimate>,
}

/// `radio.estimate`: the planners plan on the kriging estimate of the map
/// from measurements, and the simulation scores the true map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Estimate {
    /// A CSV `x_m,y_m,snr_db` of measurements (map frame), relative to the
    /// scenario file: the same for every trial (the hall measured once).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measurements: Option<String>,
    /// Or N measurements at distinct random free cells of each trial's true
    /// map, from a seed stream of their own; 0 plans on the prior alone
    /// (the map without shadowing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<u64>,
    /// Or the fleet learns as it drives: every AGV measures at each
    /// sampling time, and the planners' map is updated from all of it
    /// every `every_s` (docs/model.md §1, "The online fleet").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub online: Option<Online>,
    /// The measurement noise's standard deviation, dB.
    #[serde(default = "default_noise_std_db")]
    pub noise_std_db: f64,
    /// Plan on mean − k·std of the posterior SNR (0: the mean).
    #[serde(default)]
    pub confidence_k: f64,
}

/// `radio.estimate.online`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Online {
    /// Seconds between updates of the planners' map.
    pub every_s: f64,
}

fn default_noise_std_db() -> f64 {
    1.0
}

/// How an imported map is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ImportFormat {
    /// A .npy array in Sionna RT's radio-map convention.
    Npy,
    /// The CSV of `qosnav radio-map`.
    Csv,
}

/// What the imported values are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImportQuantity {
    /// Linear power gain.
    PathGain,
    /// Received power, dBm.
    RssDbm,
    /// SNR, dB.
    SnrDb,
}

/// `radio.import`: a radio map read from a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Import {
    pub format: ImportFormat,
    /// Relative to the scenario file's folder: one file, or one per base
    /// station (station k's link is file k).
    pub path: OneOrEach<String>,
    /// `null`: `path_gain` for npy, `snr_db` for csv.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<ImportQuantity>,
    /// The transmitter of a [num_tx, cells_y, cells_x] array, or one per
    /// base station; `null` with several stations and one file: station k's
    /// link is transmitter k.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tx: Option<OneOrEach<u64>>,
    /// npy: the map's centre, size and cell size (Sionna's `center`,
    /// `size`, `cell_size`), x and y.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_m: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size_m: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size_m: Option<[f64; 2]>,
    /// Sionna's `orientation`: only the horizontal plane, [0, 0, 0].
    #[serde(default)]
    pub orientation_deg: [f64; 3],
    /// Shadowing (`radio.shadowing`) on top of the imported map; off, since
    /// a ray-traced or measured map has its own.
    #[serde(default)]
    pub shadowing: bool,
    /// The path gain, dB, that a cell without coverage (or with less) gets
    /// before the interpolation (docs/model.md §1, "Imported maps").
    #[serde(default = "default_floor_db")]
    pub floor_db: f64,
}

/// One value for all, or a list of one per base station.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum OneOrEach<T> {
    One(T),
    Each(Vec<T>),
}

/// A scalar as `One`, an array as `Each`. Asked for as a newtype struct of
/// a name of its own, so that the scenario's objects-only adapter
/// (`objects.rs`) lets its array through; a plain JSON deserializer hands
/// the value over as it is.
impl<'de, T: Deserialize<'de>> Deserialize<'de> for OneOrEach<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{IntoDeserializer, SeqAccess, Visitor, value};
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = OneOrEach<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("one value or a list of one per base station")
            }
            fn visit_newtype_struct<D: serde::Deserializer<'de>>(
                self,
                d: D,
            ) -> Result<Self::Value, D::Error> {
                d.deserialize_any(self)
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Self::Value, E> {
                T::deserialize(v.into_deserializer()).map(OneOrEach::One)
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                T::deserialize(v.into_deserializer()).map(OneOrEach::One)
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                T::deserialize(v.into_deserializer()).map(OneOrEach::One)
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
                T::deserialize(v.into_deserializer()).map(OneOrEach::One)
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<Self::Value, E> {
                T::deserialize(v.into_deserializer()).map(OneOrEach::One)
            }
            fn visit_unit<E: serde::de::Error>(self) -> Result<Self::Value, E> {
                T::deserialize(value::UnitDeserializer::new()).map(OneOrEach::One)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut each = Vec::new();
                while let Some(v) = seq.next_element()? {
                    each.push(v);
                }
                Ok(OneOrEach::Each(each))
            }
        }
        d.deserialize_newtype_struct(crate::objects::ONE_OR_EACH, V(std::marker::PhantomData))
    }
}

impl<T> OneOrEach<T> {
    /// The values as a slice: one, or one per station.
    pub fn as_slice(&self) -> &[T] {
        match self {
            OneOrEach::One(v) => std::slice::from_ref(v),
            OneOrEach::Each(v) => v,
        }
    }
}

/// −250 dB: an SNR far below 0 dB for the paper's link budget, so SE ≈ 0.
fn default_floor_db() -> f64 {
    -250.0
}

impl Import {
    /// The quantity, with its default for the format.
    pub fn quantity(&self) -> ImportQuantity {
        self.quantity.unwrap_or(match self.format {
            ImportFormat::Npy => ImportQuantity::PathGain,
            ImportFormat::Csv => ImportQuantity::SnrDb,
        })
    }
}

impl Clutter {
    pub fn is_unset(&self) -> bool {
        *self == Clutter::default()
    }
}

/// [`Clutter`] with every default filled in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ResolvedClutter {
    pub density: f64,
    pub height_m: f64,
    pub size_m: f64,
    pub correlation_m: f64,
}

impl Radio {
    /// The clutter with TR 38.901's example for the path-loss model's
    /// sub-scenario where the file leaves a value `null` (Table 7.8-7 for
    /// r, h_c and d_clutter, Table 7.6.3.1-2's d_clutter / 2 for the
    /// correlation); dense for DL and DH, sparse otherwise.
    pub fn resolved_clutter(&self) -> ResolvedClutter {
        let dense = matches!(
            self.path_loss,
            PathLoss::InfDlNlos { .. } | PathLoss::InfDhNlos { .. }
        );
        let (density, size_m, height_m) = if dense {
            (0.6, 2.0, 6.0)
        } else {
            (0.2, 10.0, 2.0)
        };
        let c = &self.clutter;
        let size_m = c.size_m.unwrap_or(size_m);
        ResolvedClutter {
            density: c.density.unwrap_or(density),
            height_m: c.height_m.unwrap_or(height_m),
            size_m,
            correlation_m: c.los_correlation_m.unwrap_or(size_m / 2.0),
        }
    }
}

impl Default for Radio {
    fn default() -> Self {
        Self {
            tx_power_mw: 20.0,
            carrier_ghz: 6.0,
            bandwidth_mhz: 100.0,
            noise_dbm: -94.0,
            path_loss: PathLoss::PAPER,
            shadowing: Shadowing::default(),
            interference: Interference::None,
            clutter: Clutter::default(),
            import: None,
            estimate: None,
        }
    }
}

impl Radio {
    /// P in dBm, as the link budget uses it (docs/model.md §1): 20 mW is
    /// 13.0103 dBm.
    pub fn tx_power_dbm(&self) -> f64 {
        10.0 * self.tx_power_mw.log10()
    }

    /// P of a station in dBm: its own power, or the radio's.
    pub fn station_power_dbm(&self, station: &BaseStation) -> f64 {
        10.0 * station.tx_power_mw.unwrap_or(self.tx_power_mw).log10()
    }
}

/// 3GPP TR 38.901 indoor-factory path-loss models, or the paper's formula
/// with custom coefficients: PL_dB = 10a·log10(d) + b + 10c·log10(f_GHz).
///
/// The four InF NLOS models take a LOS state (`los`, docs/model.md §1, "LOS
/// probability"); `never`, the paper's, is left out when written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", from = "PathLossFields")]
pub enum PathLoss {
    InfShNlos {
        #[serde(skip_serializing_if = "Los::is_never")]
        los: Los,
    },
    InfSlNlos {
        #[serde(skip_serializing_if = "Los::is_never")]
        los: Los,
    },
    InfDlNlos {
        #[serde(skip_serializing_if = "Los::is_never")]
        los: Los,
    },
    InfDhNlos {
        #[serde(skip_serializing_if = "Los::is_never")]
        los: Los,
    },
    InfLos,
    Custom {
        /// Distance coefficient (dimensionless; 10a dB per decade).
        a: f64,
        b_db: f64,
        /// Frequency coefficient (dimensionless; 10c dB per decade of GHz).
        c: f64,
    },
}

/// [`PathLoss`] as a file spells it. serde reads a unit variant of an
/// internally tagged enum from the tag alone and skips any other field, even
/// under `deny_unknown_fields`; as empty struct variants the models without
/// coefficients refuse them, so `"a": 2.3` beside `"model": "inf-los"` is an
/// error rather than a silently ignored coefficient.
#[derive(Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
enum PathLossFields {
    InfShNlos {
        #[serde(default)]
        los: Los,
    },
    InfSlNlos {
        #[serde(default)]
        los: Los,
    },
    InfDlNlos {
        #[serde(default)]
        los: Los,
    },
    InfDhNlos {
        #[serde(default)]
        los: Los,
    },
    InfLos {},
    Custom {
        a: f64,
        b_db: f64,
        c: f64,
    },
}

impl From<PathLossFields> for PathLoss {
    fn from(fields: PathLossFields) -> Self {
        match fields {
            PathLossFields::InfShNlos { los } => PathLoss::InfShNlos { los },
            PathLossFields::InfSlNlos { los } => PathLoss::InfSlNlos { los },
            PathLossFields::InfDlNlos { los } => PathLoss::InfDlNlos { los },
            PathLossFields::InfDhNlos { los } => PathLoss::InfDhNlos { los },
            PathLossFields::InfLos {} => PathLoss::InfLos,
            PathLossFields::Custom { a, b_db, c } => PathLoss::Custom { a, b_db, c },
        }
    }
}

impl PathLoss {
    /// The paper's model: InF-SH, always NLOS.
    pub const PAPER: PathLoss = PathLoss::InfShNlos { los: Los::Never };

    /// The LOS state of the link (`never` for InF-LOS and custom, which have
    /// one law only).
    pub fn los(&self) -> Los {
        match self {
            PathLoss::InfShNlos { los }
            | PathLoss::InfSlNlos { los }
            | PathLoss::InfDlNlos { los }
            | PathLoss::InfDhNlos { los } => *los,
            PathLoss::InfLos | PathLoss::Custom { .. } => Los::Never,
        }
    }
}

/// Whether a link has a line of sight (docs/model.md §1, "LOS probability").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Los {
    /// Always NLOS: the model's own law (the paper).
    #[default]
    Never,
    /// Always LOS: PL_LOS and σ_SF = 4.3 dB.
    Always,
    /// LOS with TR 38.901's probability for the model's sub-scenario,
    /// spatially consistent (`radio.clutter`).
    Probabilistic,
}

impl Los {
    pub fn is_never(&self) -> bool {
        *self == Los::Never
    }
}

/// The clutter of the hall behind a probabilistic LOS state; `null` takes
/// TR 38.901's example for the path-loss model's sub-scenario (Table 7.8-7:
/// sparse 0.2, 2 m, 10 m; dense 0.6, 6 m, 2 m) and the state's correlation
/// distance d_clutter / 2 (Table 7.6.3.1-2).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Clutter {
    /// r, the fraction of the floor the clutter covers.
    pub density: Option<f64>,
    /// h_c, the effective clutter height.
    pub height_m: Option<f64>,
    /// d_clutter, the typical clutter size.
    pub size_m: Option<f64>,
    /// The correlation distance of the LOS state.
    pub los_correlation_m: Option<f64>,
}

/// Spatially correlated log-normal shadowing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Shadowing {
    pub enabled: bool,
    /// Standard deviation; `null` takes the path-loss model's own.
    pub std_db: Option<f64>,
    /// Correlation exp(-Δd / decorrelation).
    pub decorrelation_m: f64,
}

impl Default for Shadowing {
    fn default() -> Self {
        Self {
            enabled: true,
            std_db: None,
            decorrelation_m: 20.0,
        }
    }
}

/// The global planners' parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Planning {
    /// D_hit: nearer than this to an obstacle or another AGV is a violation.
    pub hit_distance_m: f64,
    /// D_safe: the extra margin of eq. (5f), and the scale of stob and dyob.
    pub safety_margin_m: f64,
    /// Δdp.
    pub dp_slot_s: f64,
    /// N = ceil(slack · P).
    pub slot_slack: f64,
}

impl Default for Planning {
    fn default() -> Self {
        Self {
            hit_distance_m: 1.0,
            safety_margin_m: 2.0,
            dp_slot_s: std::f64::consts::FRAC_1_SQRT_2,
            slot_slack: 1.3,
        }
    }
}

/// The local planner's parameters (eqs. 10-12).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Dwa {
    /// Δt.
    pub sampling_time_s: f64,
    pub alpha: f64,
    pub beta: f64,
    pub epsilon: f64,
    /// K, in sampling times.
    pub horizon_steps: u32,
    /// Samples of v across the window, both ends included.
    pub v_samples: u32,
    /// Samples of ω across the window, both ends included.
    pub omega_samples: u32,
    /// Admit only controls after which the AGV can still brake clear of every
    /// other AGV and obstacle (docs/model.md §4, "Safety filter"); `null`
    /// leaves it to the method's coordination (off without coordination).
    pub safety_filter: Option<bool>,
}

impl Default for Dwa {
    fn default() -> Self {
        Self {
            sampling_time_s: 1.0,
            alpha: 0.2,
            beta: 1.0,
            epsilon: 0.25,
            horizon_steps: 3,
            // The DWA's own defaults, chosen by measurement (see docs/model.md).
            v_samples: 9,
            omega_samples: 9,
            safety_filter: None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Simulation {
    pub duration_s: f64,
    pub trials: u64,
    /// A task not finished within this many τ_t0 is abandoned.
    pub abandon_after_planned_times: f64,
}

impl Default for Simulation {
    fn default() -> Self {
        Self {
            duration_s: 3600.0,
            trials: 1000,
            abandon_after_planned_times: 5.0,
        }
    }
}

/// How the AGVs of a fleet take each other into account (docs/model.md §5,
/// "Coordinated fleets").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Coordination {
    /// The paper's: every AGV plans alone.
    #[default]
    None,
    /// Space-time reservations: every plan avoids the others' holds.
    Reservations,
    /// Causal-PIBT on a roadmap of the free cells: priority inheritance
    /// with backtracking decides who moves (docs/model.md §5, "Priority
    /// coordination").
    Priority,
}

/// The fleet's coordination and the rule by which plans are held.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fleet {
    pub coordination: Coordination,
    /// A planned cell holds every cell whose centre is within D_hit plus
    /// this margin of its own, so that an AGV off its cell centre (the DWA
    /// follows its plan with a lag) is still covered.
    pub tracking_margin_m: f64,
    /// A slot's cell is held from this long before it is due ...
    pub hold_before_s: f64,
    /// ... until this long after the next slot is due.
    pub hold_after_s: f64,
    /// A task that finds no conflict-free plan for this long is abandoned.
    pub plan_wait_limit_s: f64,
    /// An AGV further than this from where its plan has it plans again.
    pub replan_deviation_m: f64,
    /// The least distance between two vertices of the roadmap of priority
    /// coordination (transport points aside); unset, the coarsest of a
    /// ladder from 2 m whose roadmap serves every transport point
    /// (docs/model.md §5, "Priority coordination").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roadmap_pitch_m: Option<f64>,
    /// How far ahead (m, along its way) an AGV under priority coordination
    /// may ask for its next vertex, its robot still driving to the last one.
    pub lookahead_m: f64,
    /// How much dearer an AGV under priority coordination finds a move
    /// against its soft one-way lane (≥ 1; 1 makes every lane two-way).
    pub against_lane_factor: f64,
    /// How much dearer an AGV under priority coordination finds a move off
    /// its preferred route, its global plan (≥ 1; 1 ignores the plan).
    pub off_route_factor: f64,
    /// Whether AGVs under priority coordination may drive arcs through the
    /// corners of their ways where the roadmap allows, instead of stopping
    /// and turning on the spot.
    pub round_corners: bool,
    /// How much dearer an AGV under priority coordination finds a move for
    /// each other AGV whose route takes that edge the other way (0: off).
    pub contraflow_factor: f64,
    /// At most this many AGVs under priority coordination are on tasks at
    /// once, the others held back (docs/model.md §5, "Admission"); unset,
    /// no limit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_active_agvs: Option<usize>,
    /// Under priority coordination, AGVs whose tasks end are held back
    /// while the smoothed share of AGVs on tasks that have stood still for
    /// 15 s or more exceeds this (in (0, 1]; 1: never).
    pub admission_stuck_share: f64,
}

impl Default for Fleet {
    fn default() -> Self {
        Self {
            coordination: Coordination::None,
            tracking_margin_m: 0.5,
            hold_before_s: 1.0,
            hold_after_s: 2.0,
            plan_wait_limit_s: 120.0,
            replan_deviation_m: 6.0,
            roadmap_pitch_m: None,
            lookahead_m: 3.0,
            against_lane_factor: 3.0,
            off_route_factor: 1.25,
            round_corners: true,
            contraflow_factor: 4.0,
            max_active_agvs: None,
            admission_stuck_share: 0.05,
        }
    }
}

/// An obstacle shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Obstacle {
    Rectangle {
        #[serde(default, skip_serializing_if = "String::is_empty")]
        name: String,
        min_x_m: f64,
        min_y_m: f64,
        max_x_m: f64,
        max_y_m: f64,
    },
    Circle {
        #[serde(default, skip_serializing_if = "String::is_empty")]
        name: String,
        centre_x_m: f64,
        centre_y_m: f64,
        radius_m: f64,
    },
    /// A convex polygon, vertices in order (either orientation).
    Polygon {
        #[serde(default, skip_serializing_if = "String::is_empty")]
        name: String,
        vertices_m: Vec<[f64; 2]>,
    },
}

/// A point of the floor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Point {
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    pub x_m: f64,
    pub y_m: f64,
}

/// `qos`: a required rate per AGV on its station's shared cell, a survival
/// time, and the stations' scheduler (docs/model.md §5, "QoS").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Qos {
    /// R of every AGV not in a class, Mbit/s.
    pub required_rate_mbps: f64,
    /// TS 22.104's survival time of every AGV not in a class, s.
    #[serde(default)]
    pub survival_time_s: f64,
    #[serde(default)]
    pub scheduler: QosScheduler,
    /// Classes of AGVs with requirements of their own, taking the AGVs in
    /// index order; the AGVs after them form the class `default`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub classes: Vec<QosClass>,
}

/// How a station shares its bandwidth among the AGVs it serves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QosScheduler {
    /// Round robin, full buffers.
    #[default]
    EqualShare,
    /// Guaranteed bit rates admitted first.
    Guaranteed,
}

/// `qos.classes[k]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QosClass {
    pub name: String,
    /// How many AGVs, the next ones in index order.
    pub agvs: u64,
    /// The class's R, Mbit/s; the section's by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub required_rate_mbps: Option<f64>,
    /// The class's survival time, s; the section's by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub survival_time_s: Option<f64>,
}

/// One class as it applies: its name, its AGVs and its requirement.
#[derive(Clone, Debug, PartialEq)]
pub struct QosClassOf {
    pub name: String,
    pub agvs: std::ops::Range<usize>,
    pub required_rate_mbps: f64,
    pub survival_time_s: f64,
}

impl Qos {
    /// The classes over `agvs` AGVs: the listed ones in order, then
    /// `default` for the AGVs after them (if any).
    pub fn classes_of(&self, agvs: usize) -> Vec<QosClassOf> {
        let mut out = Vec::with_capacity(self.classes.len() + 1);
        let mut next = 0usize;
        for c in &self.classes {
            let end = (next + c.agvs as usize).min(agvs);
            out.push(QosClassOf {
                name: c.name.clone(),
                agvs: next..end,
                required_rate_mbps: c.required_rate_mbps.unwrap_or(self.required_rate_mbps),
                survival_time_s: c.survival_time_s.unwrap_or(self.survival_time_s),
            });
            next = end;
        }
        if next < agvs || self.classes.is_empty() {
            out.push(QosClassOf {
                name: "default".into(),
                agvs: next..agvs,
                required_rate_mbps: self.required_rate_mbps,
                survival_time_s: self.survival_time_s,
            });
        }
        out
    }
}
