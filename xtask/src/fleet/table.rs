//! What the fleet study finds, one row per fleet size and method, and its
//! CSVs: each layout's `fleet.csv`, which its figure draws, and the
//! multi-layout `summary.csv`.

use crate::figures::GainEstimate;
use qosnav::experiment::MethodSummary;
use std::fmt::Write;

/// One method at one fleet size.
pub struct Row {
    pub agvs: usize,
    pub summary: MethodSummary,
    /// SE gain over the benchmark under the same coordination, on the same
    /// trials; `None` for the benchmark itself.
    pub gain: Option<GainEstimate>,
    /// The method's trials at this size took this long on the wall, over
    /// their number (trials run on the pool's threads, a pair per thread).
    pub wall_s_per_trial: f64,
    /// What the layout's roadmap offers priority coordination at this size
    /// (docs/model.md §5, "Priority coordination").
    pub roadmap: Roadmap,
}

/// The roadmap of a layout as the guarantee of priority coordination sees it.
#[derive(Clone, Copy, Debug)]
pub struct Roadmap {
    pub vertices: usize,
    /// `Conditions::hold_for` this many AGVs: one connected, biconnected
    /// roadmap with more vertices than AGVs.
    pub guarantee: bool,
}

impl Row {
    /// Abandoned tasks as a share of the tasks that ended (finished or
    /// abandoned); NaN when none ended.
    pub fn abandoned_share(&self) -> f64 {
        let m = &self.summary;
        let ended = m.tasks_finished + m.tasks_abandoned;
        if ended == 0 {
            f64::NAN
        } else {
            m.tasks_abandoned as f64 / ended as f64
        }
    }

    /// The gain and its interval, NaN for the benchmark.
    fn gain_columns(&self) -> [f64; 3] {
        self.gain
            .as_ref()
            .map_or([f64::NAN; 3], |g| [g.estimate, g.ci95_low, g.ci95_high])
    }
}

/// One column of a table: its header and its value in a row of a layout.
type Column = (&'static str, fn(&str, &Row) -> String);

// Each column once; the two tables list the ones they hold.
const LAYOUT: Column = ("layout", |layout, _| layout.to_string());
const AGVS: Column = ("agvs", |_, r| r.agvs.to_string());
const METHOD: Column = ("method", |_, r| r.summary.method.to_string());
const COORDINATION: Column = ("coordination", |_, r| r.summary.coordination.to_string());
const TRIALS: Column = ("trials", |_, r| r.summary.trials.to_string());
const DURATION: Column = ("duration_s", |_, r| r.summary.duration_s.to_string());
const SE: Column = ("mean_se_bps_hz", |_, r| {
    r.summary.mean_se_bps_hz.to_string()
});
const GAIN: Column = ("se_gain_percent", |_, r| r.gain_columns()[0].to_string());
const GAIN_LOW: Column = ("se_gain_ci95_low", |_, r| r.gain_columns()[1].to_string());
const GAIN_HIGH: Column = ("se_gain_ci95_high", |_, r| r.gain_columns()[2].to_string());
const THROUGHPUT: Column = ("tasks_finished_per_agv_hour", |_, r| {
    r.summary.tasks_finished_per_agv_hour.to_string()
});
const FINISHED: Column = ("tasks_finished", |_, r| {
    r.summary.tasks_finished.to_string()
});
const ABANDONED: Column = ("tasks_abandoned", |_, r| {
    r.summary.tasks_abandoned.to_string()
});
const ABANDONED_SHARE: Column = ("abandoned_fraction", |_, r| r.abandoned_share().to_string());
/// The share of AGV-time spent held back by admission (docs/model.md §5,
/// "Admission").
const HELD_SHARE: Column = ("held_fraction", |_, r| {
    (r.summary.held_s_per_agv_hour / 3600.0).to_string()
});
const PLAN_FAILURES: Column = ("plan_failures", |_, r| r.summary.plan_failures.to_string());
const OBSTACLE_RATE: Column = ("obstacle_violations_per_agv_hour", |_, r| {
    r.summary.obstacle_violations_per_agv_hour.to_string()
});
const AGV_RATE: Column = ("agv_violations_per_agv_hour", |_, r| {
    r.summary.agv_violations_per_agv_hour.to_string()
});
const OBSTACLE: Column = ("obstacle_violations", |_, r| {
    r.summary.obstacle_violations.to_string()
});
const AGV: Column = ("agv_violations", |_, r| {
    r.summary.agv_violations.to_string()
});
const OBSTACLE_SUBSTEP: Column = ("obstacle_violations_substep", |_, r| {
    r.summary.obstacle_violations_substep.to_string()
});
const AGV_SUBSTEP: Column = ("agv_violations_substep", |_, r| {
    r.summary.agv_violations_substep.to_string()
});
const MIN_AGV: Column = ("min_agv_distance_m", |_, r| {
    r.summary.min_agv_distance_m.to_string()
});
const MIN_OBSTACLE: Column = ("min_obstacle_distance_m", |_, r| {
    r.summary.min_obstacle_distance_m.to_string()
});
const WALL: Column = ("wall_s_per_trial", |_, r| {
    format!("{:.3}", r.wall_s_per_trial)
});
const VERTICES: Column = ("roadmap_vertices", |_, r| r.roadmap.vertices.to_string());
const GUARANTEE: Column = ("priority_guarantee", |_, r| r.roadmap.guarantee.to_string());

/// A QoS figure of the whole fleet, empty without a `qos` section.
fn qos_cell(r: &Row, f: impl Fn(&qosnav::experiment::QosFigures) -> String) -> String {
    r.summary
        .qos
        .as_ref()
        .map_or_else(String::new, |q| f(&q.fleet))
}

/// An optional figure as its number, `NaN` for none.
fn number(v: Option<f64>) -> String {
    v.unwrap_or(f64::NAN).to_string()
}

/// The fleet's QoS figures (docs/model.md §5, "QoS"), in both tables when a
/// row has them.
const QOS: [Column; 5] = [
    ("qos_outage_fraction", |_, r| {
        qos_cell(r, |q| number(q.outage_fraction))
    }),
    ("qos_outages_beyond_survival", |_, r| {
        qos_cell(r, |q| q.outages_beyond_survival.to_string())
    }),
    ("qos_rate_p5_mbps", |_, r| {
        qos_cell(r, |q| number(q.rate_p5_mbps))
    }),
    ("qos_rate_mean_mbps", |_, r| {
        qos_cell(r, |q| number(q.rate_mean_mbps))
    }),
    ("qos_jain_fairness", |_, r| {
        qos_cell(r, |q| number(q.jain_fairness))
    }),
];

/// `columns`, then the QoS columns if any of `rows` has QoS.
fn with_qos<'a>(columns: &[Column], mut rows: impl Iterator<Item = &'a Row>) -> Vec<Column> {
    let mut all = columns.to_vec();
    if rows.any(|r| r.summary.qos.is_some()) {
        all.extend(QOS);
    }
    all
}

/// A layout's `fleet.csv`.
const FLEET: [Column; 21] = [
    AGVS,
    METHOD,
    COORDINATION,
    TRIALS,
    DURATION,
    SE,
    GAIN,
    GAIN_LOW,
    GAIN_HIGH,
    THROUGHPUT,
    FINISHED,
    ABANDONED,
    ABANDONED_SHARE,
    HELD_SHARE,
    PLAN_FAILURES,
    OBSTACLE_RATE,
    AGV_RATE,
    OBSTACLE_SUBSTEP,
    AGV_SUBSTEP,
    MIN_AGV,
    MIN_OBSTACLE,
];

/// The multi-layout `summary.csv`.
const SUMMARY: [Column; 20] = [
    LAYOUT,
    AGVS,
    METHOD,
    COORDINATION,
    TRIALS,
    DURATION,
    THROUGHPUT,
    ABANDONED_SHARE,
    HELD_SHARE,
    AGV,
    OBSTACLE,
    AGV_SUBSTEP,
    OBSTACLE_SUBSTEP,
    SE,
    GAIN,
    GAIN_LOW,
    GAIN_HIGH,
    WALL,
    VERTICES,
    GUARANTEE,
];

/// `columns` of each (layout, row), in order, under a header line.
fn table<'a>(columns: &[Column], lines: impl IntoIterator<Item = (&'a str, &'a Row)>) -> String {
    let header: Vec<&str> = columns.iter().map(|(name, _)| *name).collect();
    let mut s = header.join(",");
    s.push('\n');
    for (layout, r) in lines {
        let cells: Vec<String> = columns
            .iter()
            .map(|(_, cell)| crate::csv::field(&cell(layout, r)).into_owned())
            .collect();
        let _ = writeln!(s, "{}", cells.join(","));
    }
    s
}

/// A layout's table: one row per fleet size and method.
pub fn csv(rows: &[Row]) -> String {
    table(&with_qos(&FLEET, rows.iter()), rows.iter().map(|r| ("", r)))
}

/// The study over several layouts: one row per layout, fleet size and
/// method, layouts in the order given.
pub fn summary_csv(layouts: &[(String, Vec<Row>)]) -> String {
    let lines = layouts
        .iter()
        .flat_map(|(layout, rows)| rows.iter().map(move |r| (layout.as_str(), r)));
    let columns = with_qos(&SUMMARY, layouts.iter().flat_map(|(_, rows)| rows));
    table(&columns, lines)
}
