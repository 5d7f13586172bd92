//! Drawing `reproduce`'s figures: Fig. 3, Fig. 4 (one curve per method of
//! the experiment, in its order and colour) and the layout picture of
//! trial 0.

use crate::draw::{self, FONT, R, legend, line_chart, method_line, render, t};
use crate::figures::{Fig3, Fig4};
use crate::staging::Staging;
use fleet_sim::TrialOutcome;
use nav_core::Shape;
use nav_core::{DVec2, RadioMap};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use qosnav::{Method, World};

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
    for (m, cdf) in &f.curves {
        let points =
            f.x.iter()
                .copied()
                .zip(cdf.iter().copied())
                .filter(|(_, y)| y.is_finite());
        method_line(&mut chart, m.label, draw::colour(m), points.collect())?;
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
        .bands
        .iter()
        .flat_map(|(_, series)| series)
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
    for (m, series) in &f.bands {
        let colour = draw::colour(m);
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
            m.label,
            colour,
            points().map(|(&t, &(m, _))| (t, m)).collect(),
        )?;
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight)
}

/// The layout picture: trial 0's SE map, the obstacles, the base stations,
/// the transport points and the first task of every AGV per method;
/// `traces[k]` is the traced trial of `methods[k]`.
pub fn layout(
    to: &Staging,
    world: &World,
    radio: &dyn RadioMap,
    methods: &[Method],
    traces: &[TrialOutcome],
) -> Result<(), Box<dyn std::error::Error>> {
    Ok(render(
        to,
        "layout",
        (760, 700),
        |r| draw_layout(r, world, radio, methods, traces),
        |r| draw_layout(r, world, radio, methods, traces),
    )?)
}

fn draw_layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    world: &World,
    radio: &dyn RadioMap,
    methods: &[Method],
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
    // Speed zones (docs/model.md §2, "Keepout and speed zones"): the free
    // cells the planners slow down in, outlined.
    const ZONE: RGBColor = RGBColor(255, 140, 0);
    let map = world.planning_map();
    if map.has_speed_zones() {
        let zoned: Vec<_> = (0..g.len())
            .filter(|&k| free[k])
            .map(|k| g.cell(k))
            .filter(|&c| map.cell_speed_factor(c) < 1.0)
            .map(|c| {
                let at = world.to_map(DVec2::new(f64::from(c.i) * step, f64::from(c.j) * step));
                let inset = 0.15 * step;
                Rectangle::new(
                    [
                        (at.x + inset, at.y + inset),
                        (at.x + step - inset, at.y + step - inset),
                    ],
                    ZONE.stroke_width(1),
                )
            })
            .collect();
        t!(chart.draw_series(zoned))
            .label("speed zone")
            .legend(|(x, y)| {
                Rectangle::new([(x + 6, y - 5), (x + 16, y + 5)], ZONE.stroke_width(1))
            });
    }
    let px_per_m = f64::from(chart.plotting_area().dim_in_pixel().0) / w;
    let pixels = qosnav::scene::pixel_runs(world);
    for o in world.scenario().obstacles.iter().chain(&pixels) {
        let dark = RGBColor(40, 40, 40).filled();
        match o.shape() {
            Shape::Rectangle { min, max } => {
                t!(chart.draw_series(std::iter::once(Rectangle::new(
                    [(min.x, min.y), (max.x, max.y)],
                    dark
                ))));
            }
            Shape::Circle { centre, radius_m } => {
                let r = (radius_m * px_per_m).round().max(1.0) as i32;
                t!(chart.draw_series(std::iter::once(Circle::new((centre.x, centre.y), r, dark))));
            }
            Shape::ConvexPolygon { vertices } => {
                let v: Vec<(f64, f64)> = vertices.iter().map(|p| (p.x, p.y)).collect();
                t!(chart.draw_series(std::iter::once(Polygon::new(v, dark))));
            }
        }
    }
    for (o, m) in traces.iter().zip(methods) {
        // The benchmark's paths are black: its blue would not stand out
        // from the dark end of the viridis map.
        let colour = if m.is_benchmark() {
            BLACK
        } else {
            draw::colour(m)
        };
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
