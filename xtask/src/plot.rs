//! The figures, drawn with plotters into SVG and PNG alike. The font is
//! DejaVu Sans, embedded in the binary, so the PNGs render on a machine
//! without any font installed.

use crate::figures::{Fig3, Fig4};
use crate::staging::Staging;
use fleet_sim::TrialOutcome;
use nav_core::{DVec2, RadioMap};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use qosnav::{Method, World};
use scenario::Obstacle;

type R = Result<(), String>;

/// plotters' errors carry the backend's error type; a message is all we need.
macro_rules! t {
    ($e:expr) => {
        $e.map_err(|e| e.to_string())?
    };
}

const FONT: &str = "sans-serif";
const PROPOSED: RGBColor = RGBColor(214, 39, 40);
const ASTAR: RGBColor = RGBColor(31, 119, 180);

fn register_font() -> R {
    static ONCE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| "the embedded font does not load".to_string())
    })
    .clone()
}

/// Draws one figure into the staged outputs `name.svg` and `name.png`.
fn render(
    to: &Staging,
    name: &str,
    size: (u32, u32),
    svg: impl Fn(&DrawingArea<SVGBackend<'_>, Shift>) -> R,
    png: impl Fn(&DrawingArea<BitMapBackend<'_>, Shift>) -> R,
) -> R {
    register_font()?;
    let svg_path = to.path(&format!("{name}.svg"))?;
    let root = SVGBackend::new(svg_path, size).into_drawing_area();
    svg(&root)?;
    t!(root.present());
    let png_path = to.path(&format!("{name}.png"))?;
    let root = BitMapBackend::new(png_path, size).into_drawing_area();
    png(&root)?;
    t!(root.present());
    Ok(())
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A white chart with a caption, labelled axes and a light mesh: the frame
/// both figures share.
fn line_chart<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    descs: (&str, &str),
) -> Result<Chart<'a, DB>, String> {
    chart_with_x_labels(root, caption, x, y, descs, None)
}

/// [`line_chart`] with the x axis labelled by `x_label` rather than by
/// plotters' default for f64.
fn chart_with_x_labels<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    caption: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    (x_desc, y_desc): (&str, &str),
    x_label: Option<&dyn Fn(&f64) -> String>,
) -> Result<Chart<'a, DB>, String> {
    t!(root.fill(&WHITE));
    let mut chart = t!(ChartBuilder::on(root)
        .caption(caption, (FONT, 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x, y));
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16));
    if let Some(x_label) = x_label {
        mesh.x_label_formatter(x_label);
    }
    t!(mesh.draw());
    Ok(chart)
}

/// One method's curve, with its legend entry.
fn method_line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    label: &str,
    colour: RGBColor,
    points: Vec<(f64, f64)>,
) -> R {
    t!(chart.draw_series(LineSeries::new(points, colour.stroke_width(2))))
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2)));
    Ok(())
}

fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> R {
    t!(chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw());
    Ok(())
}

pub fn fig3(to: &Staging, f: &Fig3) -> Result<(), Box<dyn std::error::Error>> {
    Ok(render(
        to,
        "fig3",
        (800, 520),
        |r| draw_fig3(r, f),
        |r| draw_fig3(r, f),
    )?)
}

fn draw_fig3<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &Fig3) -> R {
    let x_max = f.x.last().copied().unwrap_or(3.0);
    let mut chart = line_chart(
        root,
        "Fig. 3: normalised time of each task",
        0.0..x_max,
        0.0..1.0,
        (
            "(arrival time - t0) / planned travel time",
            "CDF over finished tasks",
        ),
    )?;
    for (label, colour, cdf) in [
        (Method::PROPOSED.label, PROPOSED, &f.proposed),
        (Method::ASTAR.label, ASTAR, &f.astar),
    ] {
        let points =
            f.x.iter()
                .copied()
                .zip(cdf.iter().copied())
                .filter(|(_, y)| y.is_finite());
        method_line(&mut chart, label, colour, points.collect())?;
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight)
}

pub fn fig4(to: &Staging, f: &Fig4, duration_s: f64) -> Result<(), Box<dyn std::error::Error>> {
    Ok(render(
        to,
        "fig4",
        (800, 520),
        |r| draw_fig4(r, f, duration_s),
        |r| draw_fig4(r, f, duration_s),
    )?)
}

fn draw_fig4<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &Fig4, duration_s: f64) -> R {
    let finite = |(m, h): &&(f64, f64)| m.is_finite() && h.is_finite();
    let (lo, hi) = f
        .proposed
        .iter()
        .chain(&f.astar)
        .filter(finite)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (m, h)| {
            (lo.min(m - h), hi.max(m + h))
        });
    let (lo, hi) = if lo.is_finite() {
        (lo - 0.1, hi + 0.1)
    } else {
        (0.0, 1.0)
    };
    let mut chart = line_chart(
        root,
        "Fig. 4: average SE per AGV (bands: 95 % CI of the mean over trials)",
        0.0..duration_s,
        lo..hi,
        ("total sampling time t [s]", "running average SE [bit/s/Hz]"),
    )?;
    for (label, colour, series) in [
        (Method::PROPOSED.label, PROPOSED, &f.proposed),
        (Method::ASTAR.label, ASTAR, &f.astar),
    ] {
        // The 95 % band across trials: upper edge forward, lower edge back.
        let points = || f.t_s.iter().zip(series).filter(|(_, mh)| finite(mh));
        let band: Vec<(f64, f64)> = points()
            .map(|(&t, &(m, h))| (t, m + h))
            .chain(points().rev().map(|(&t, &(m, h))| (t, m - h)))
            .collect();
        if !band.is_empty() {
            t!(chart.draw_series(std::iter::once(Polygon::new(
                band,
                colour.mix(0.2).filled()
            ))));
        }
        method_line(
            &mut chart,
            label,
            colour,
            points().map(|(&t, &(m, _))| (t, m)).collect(),
        )?;
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight)
}

pub fn layout(
    to: &Staging,
    world: &World,
    radio: &dyn RadioMap,
    traces: &[TrialOutcome],
) -> Result<(), Box<dyn std::error::Error>> {
    Ok(render(
        to,
        "layout",
        (760, 700),
        |r| draw_layout(r, world, radio, traces),
        |r| draw_layout(r, world, radio, traces),
    )?)
}

fn draw_layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    world: &World,
    radio: &dyn RadioMap,
    traces: &[TrialOutcome],
) -> R {
    t!(root.fill(&WHITE));
    let g = world.geometry();
    let (w, h) = (g.width_m(), g.height_m());
    let se = radio.se_cells();
    let (se_lo, se_hi) = se
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let caption = format!(
        "Trial 0: SE map ({se_lo:.1} to {se_hi:.1} bit/s/Hz, dark to light) and the first tasks"
    );
    // Everything is drawn in the scenario's frame (a Nav2 map's, whose
    // corner need not be at the origin: docs/model.md §2); the maps and the
    // trace are in the engines' frame and are moved into it.
    let corner = world.to_map(DVec2::ZERO);
    let mut chart = t!(ChartBuilder::on(root)
        .caption(caption, (FONT, 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(45)
        .build_cartesian_2d(corner.x..corner.x + w, corner.y..corner.y + h));
    t!(chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .draw());
    let step = g.step_m();
    let free = world.planning_map().free_mask();
    t!(chart.draw_series((0..g.len()).map(|k| {
        let c = g.cell(k);
        let at = world.to_map(DVec2::new(f64::from(c.i) * step, f64::from(c.j) * step));
        let (x0, y0) = (at.x, at.y);
        let v = ((se[k] - se_lo) / (se_hi - se_lo).max(1e-12)) as f32;
        let RGBColor(r, gg, b) = ViridisRGB::get_color_normalized(v, 0.0, 1.0);
        // Cells the global planner may not use are paled.
        let colour = if free[k] {
            RGBColor(r, gg, b)
        } else {
            let pale = |x: u8| ((u16::from(x) + 255) / 2) as u8;
            RGBColor(pale(r), pale(gg), pale(b))
        };
        Rectangle::new([(x0, y0), (x0 + step, y0 + step)], colour.filled())
    })));
    let px_per_m = f64::from(chart.plotting_area().dim_in_pixel().0) / w;
    let pixels = qosnav::scene::pixel_runs(world);
    for o in world.scenario().obstacles.iter().chain(&pixels) {
        match o {
            Obstacle::Rectangle {
                min_x_m,
                min_y_m,
                max_x_m,
                max_y_m,
                ..
            } => {
                t!(chart.draw_series(std::iter::once(Rectangle::new(
                    [(*min_x_m, *min_y_m), (*max_x_m, *max_y_m)],
                    RGBColor(40, 40, 40).filled()
                ))));
            }
            Obstacle::Circle {
                centre_x_m,
                centre_y_m,
                radius_m,
                ..
            } => {
                let r = (radius_m * px_per_m).round().max(1.0) as i32;
                t!(chart.draw_series(std::iter::once(Circle::new(
                    (*centre_x_m, *centre_y_m),
                    r,
                    RGBColor(40, 40, 40).filled()
                ))));
            }
            Obstacle::Polygon { vertices_m, .. } => {
                let v: Vec<(f64, f64)> = vertices_m.iter().map(|p| (p[0], p[1])).collect();
                t!(chart.draw_series(std::iter::once(Polygon::new(
                    v,
                    RGBColor(40, 40, 40).filled()
                ))));
            }
        }
    }
    for (o, (m, colour)) in traces.iter().zip(Method::ALL.iter().zip([PROPOSED, BLACK])) {
        let label = format!("{}, first task of each AGV", m.label);
        let agvs = o.distance_m.len();
        for agv in 0..agvs {
            let path: Vec<(f64, f64)> = o
                .trace
                .iter()
                .filter(|r| r.agv == agv && r.task == 0)
                .map(|r| world.to_map(r.pose.position))
                .map(|p| (p.x, p.y))
                .collect();
            let series = t!(chart.draw_series(LineSeries::new(path, colour.stroke_width(3))));
            if agv == 0 {
                series.label(label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
                });
            }
        }
    }
    for (k, t) in world.scenario().transport_points.iter().enumerate() {
        let p = (t.x_m, t.y_m);
        t!(chart.draw_series(std::iter::once(Circle::new(p, 6, BLACK.stroke_width(2)))));
        t!(chart.draw_series(std::iter::once(Text::new(
            format!("{k}"),
            (t.x_m + 0.8, t.y_m + 0.8),
            (FONT, 14).into_font().color(&BLACK)
        ))));
    }
    const BS: RGBColor = RGBColor(255, 0, 255);
    let stations = world.scenario().stations();
    t!(
        chart.draw_series(stations.iter().map(|bs| TriangleMarker::new(
            (bs.x_m, bs.y_m),
            9,
            BS.filled()
        )))
    )
    .label("base station")
    .legend(|(x, y)| TriangleMarker::new((x + 12, y), 6, BS.filled()));
    t!(chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw());
    Ok(())
}

pub fn sweep(to: &Staging, s: &crate::sweep::Sweep) -> Result<(), Box<dyn std::error::Error>> {
    Ok(render(
        to,
        "sweep",
        (800, 540),
        |r| draw_sweep(r, s),
        |r| draw_sweep(r, s),
    )?)
}

/// SE against tasks per AGV-hour: each point of the grid a point of the
/// proposed method (joined in grid order when one field is swept), each
/// distinct A* run a point of its own.
fn draw_sweep<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &crate::sweep::Sweep) -> R {
    let at = |r: &crate::sweep::Row| {
        (
            r.summary.tasks_finished_per_agv_hour,
            r.summary.mean_se_bps_hz,
        )
    };
    let proposed: Vec<&crate::sweep::Row> = s.rows.iter().filter(|r| r.gain.is_some()).collect();
    let astar: Vec<&crate::sweep::Row> = s
        .rows
        .iter()
        .filter(|r| r.gain.is_none() && r.astar_from == r.point)
        .collect();
    let span = |v: Vec<f64>| {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let pad = ((hi - lo) * 0.1).max(0.1);
        (lo - pad)..(hi + pad)
    };
    let all: Vec<(f64, f64)> = proposed.iter().chain(&astar).map(|r| at(r)).collect();
    let mut chart = line_chart(
        root,
        &format!(
            "Sweep of {}: SE against task throughput",
            s.paths.join(" x ")
        ),
        span(all.iter().map(|p| p.0).collect()),
        span(all.iter().map(|p| p.1).collect()),
        ("tasks finished per AGV-hour", "mean SE per AGV [bit/s/Hz]"),
    )?;
    let curve: Vec<(f64, f64)> = proposed.iter().map(|r| at(r)).collect();
    let label = format!("{}, one point per grid point", Method::PROPOSED.label);
    if s.paths.len() == 1 {
        method_line(&mut chart, &label, PROPOSED, curve.clone())?;
        t!(chart.draw_series(curve.iter().map(|&p| Circle::new(p, 4, PROPOSED.filled()))));
    } else {
        t!(chart.draw_series(curve.iter().map(|&p| Circle::new(p, 4, PROPOSED.filled()))))
            .label(label)
            .legend(|(x, y)| Circle::new((x + 12, y), 4, PROPOSED.filled()));
    }
    let text = |r: &crate::sweep::Row| {
        Text::new(
            r.values.join(", "),
            at(r),
            (FONT, 14).into_font().color(&BLACK),
        )
    };
    t!(chart.draw_series(proposed.iter().map(|r| text(r))));
    t!(chart.draw_series(astar.iter().map(|r| Circle::new(at(r), 6, ASTAR.filled()))))
        .label(Method::ASTAR.label)
        .legend(|(x, y)| Circle::new((x + 12, y), 5, ASTAR.filled()));
    if astar.len() > 1 {
        t!(chart.draw_series(astar.iter().map(|r| text(r))));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)
}

pub fn fleet(to: &Staging, rows: &[crate::fleet::Row]) -> Result<(), Box<dyn std::error::Error>> {
    Ok(render(
        to,
        "fleet",
        (1100, 820),
        |r| draw_fleet(r, rows),
        |r| draw_fleet(r, rows),
    )?)
}

/// One panel per quantity, fleet size on the x axis, one line per method and
/// coordination mode (colour: method; marker and line: mode), and one legend
/// for all four in a strip below the panels, where it hides no point.
fn draw_fleet<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, rows: &[crate::fleet::Row]) -> R {
    t!(root.fill(&WHITE));
    type Quantity = fn(&crate::fleet::Row) -> f64;
    let panels: [(&str, Quantity); 4] = [
        ("mean SE per AGV [bit/s/Hz]", |r| r.summary.mean_se_bps_hz),
        ("tasks finished per AGV-hour", |r| {
            r.summary.tasks_finished_per_agv_hour
        }),
        ("AGV-pair violations (4g) per AGV-hour", |r| {
            r.summary.agv_violations_per_agv_hour
        }),
        ("abandoned tasks [% of tasks ended]", |r| {
            let s = &r.summary;
            let ended = s.tasks_finished + s.tasks_abandoned;
            if ended == 0 {
                0.0
            } else {
                100.0 * s.tasks_abandoned as f64 / ended as f64
            }
        }),
    ];
    let (plots, strip) = root.split_vertically(root.dim_in_pixel().1.saturating_sub(60));
    let areas = plots.split_evenly((2, 2));
    let sizes: Vec<f64> = rows.iter().map(|r| r.agvs as f64).collect();
    let (x_lo, x_hi) = sizes
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let x_pad = ((x_hi - x_lo) * 0.05).max(1.0);
    let mut lines: Vec<(&'static str, &'static str)> = Vec::new();
    for r in rows {
        let key = (r.summary.method, r.summary.coordination);
        if !lines.contains(&key) {
            lines.push(key);
        }
    }
    let style = |method: &str, coordination: &str| {
        let colour = if method == Method::PROPOSED.name {
            PROPOSED
        } else {
            ASTAR
        };
        (colour, coordination == "none")
    };
    for (area, (title, value)) in areas.iter().zip(panels) {
        let ys: Vec<f64> = rows.iter().map(value).collect();
        let (y_lo, y_hi) = ys
            .iter()
            .filter(|y| y.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
                (a.min(y), b.max(y))
            });
        let (y_lo, y_hi) = if y_lo.is_finite() {
            (y_lo, y_hi)
        } else {
            (0.0, 1.0)
        };
        let y_pad = ((y_hi - y_lo) * 0.1).max(0.05);
        let mut chart = chart_with_x_labels(
            area,
            title,
            (x_lo - x_pad)..(x_hi + x_pad),
            // Counts and rates start at zero; nothing is drawn below it.
            if y_lo >= 0.0 {
                (y_lo - y_pad).max(0.0)
            } else {
                y_lo - y_pad
            }..(y_hi + y_pad),
            ("AGVs", ""),
            // Fleet sizes are whole numbers.
            Some(&|x| format!("{x:.0}")),
        )?;
        for &(method, coordination) in &lines {
            let (colour, alone) = style(method, coordination);
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.summary.method == method && r.summary.coordination == coordination)
                .map(|r| (r.agvs as f64, value(r)))
                .collect();
            let line = if alone {
                colour.stroke_width(1)
            } else {
                colour.stroke_width(2)
            };
            t!(chart.draw_series(LineSeries::new(points.clone(), line)));
            if alone {
                t!(chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, colour.filled()))));
            } else {
                t!(
                    chart.draw_series(points.iter().map(|&p| TriangleMarker::new(
                        p,
                        6,
                        colour.filled()
                    )))
                );
            }
        }
    }
    // The legend: a short line, the marker and the label per curve.
    // Two columns (the methods, as the modes alternate) of two rows.
    let half = i32::try_from(strip.dim_in_pixel().0 / 2).unwrap_or(i32::MAX);
    for (k, &(method, coordination)) in lines.iter().enumerate() {
        let (colour, alone) = style(method, coordination);
        let (column, row) = (i32::from(k % 2 == 1), i32::try_from(k / 2).unwrap_or(0));
        let (x, y) = (column * half + 150, 14 + 24 * row);
        let line = if alone {
            colour.stroke_width(1)
        } else {
            colour.stroke_width(2)
        };
        t!(strip.draw(&PathElement::new(vec![(x, y), (x + 30, y)], line)));
        if alone {
            t!(strip.draw(&Circle::new((x + 15, y), 4, colour.filled())));
        } else {
            t!(strip.draw(&TriangleMarker::new((x + 15, y), 6, colour.filled())));
        }
        let label = format!("{method}, coordination {coordination}");
        t!(strip.draw(&Text::new(label, (x + 38, y - 8), (FONT, 15))));
    }
    Ok(())
}

pub fn big_halls(
    to: &Staging,
    points: &[crate::bench_figure::Point],
) -> Result<(), Box<dyn std::error::Error>> {
    Ok(render(
        to,
        "big_halls",
        (760, 520),
        |r| draw_big_halls(r, points),
        |r| draw_big_halls(r, points),
    )?)
}

/// Plan time against hall side, both axes logarithmic, one line per planner
/// with its benches as dots.
fn draw_big_halls<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    points: &[crate::bench_figure::Point],
) -> R {
    t!(root.fill(&WHITE));
    let (lo, hi) = points.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.median_ms), b.max(p.median_ms))
    });
    let (lo, hi) = if lo.is_finite() && hi > 0.0 {
        (lo / 2.0, hi * 2.0)
    } else {
        (0.01, 1000.0)
    };
    let mut chart = t!(ChartBuilder::on(root)
        .caption("Corner-to-corner plan on generated halls", (FONT, 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((40.0f64..500.0).log_scale(), (lo..hi).log_scale()));
    t!(chart
        .configure_mesh()
        .x_desc("hall side [m]")
        .y_desc("plan time [ms] (criterion median)")
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y}"))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .draw());
    for ((planner, _), colour) in crate::bench_figure::PLANNERS.iter().zip([PROPOSED, ASTAR]) {
        let line: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.planner == *planner)
            .map(|p| (f64::from(p.side_m), p.median_ms))
            .collect();
        t!(chart.draw_series(line.iter().map(|&at| Circle::new(at, 4, colour.filled()))));
        t!(chart.draw_series(LineSeries::new(line, colour.stroke_width(2))))
            .label(*planner)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
            });
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)
}
