//! Drawing `fleet`'s figure: four panels against fleet size, one line per
//! method (its colour) and coordination mode (marker and line).

use super::table::Row;
use crate::draw::{self, FONT, R, chart_with_x_labels, render, t};
use crate::staging::Staging;
use plotters::coord::Shift;
use plotters::prelude::*;
use qosnav::Method;

/// Draws `rows` as the staged `{name}.svg` and `{name}.png`.
pub fn fleet(to: &Staging, name: &str, rows: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    Ok(render(
        to,
        name,
        (1100, 820),
        |r| draw_fleet(r, rows),
        |r| draw_fleet(r, rows),
    )?)
}

/// One panel per quantity, fleet size on the x axis, one line per method and
/// coordination mode (colour: method; marker and line: mode), and one legend
/// for all four in a strip below the panels, where it hides no point.
fn draw_fleet<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, rows: &[Row]) -> R {
    t!(root.fill(&WHITE));
    type Quantity = fn(&Row) -> f64;
    let panels: [(&str, Quantity); 4] = [
        ("mean SE per AGV [bit/s/Hz]", |r| r.summary.mean_se_bps_hz),
        ("tasks finished per AGV-hour", |r| {
            r.summary.tasks_finished_per_agv_hour
        }),
        ("AGV-pair violations (4g) per AGV-hour", |r| {
            r.summary.agv_violations_per_agv_hour
        }),
        // No task ended: drawn at 0, as nothing was abandoned.
        ("abandoned tasks [% of tasks ended]", |r| {
            let share = r.abandoned_share();
            if share.is_nan() { 0.0 } else { 100.0 * share }
        }),
    ];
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
        let colour = Method::by_name(method).map_or(BLACK, |m| draw::colour(&m));
        (colour, Mark::of(coordination))
    };
    let mut names: Vec<&str> = Vec::new();
    for &(method, _) in &lines {
        if !names.contains(&method) {
            names.push(method);
        }
    }
    let columns = names.len().max(1);
    // The legend's strip: 24 px a row of labels, and room above and below,
    // so that every row shows.
    let legend_rows = u32::try_from(lines.len().div_ceil(columns)).unwrap_or(u32::MAX);
    let strip_px = 20u32.saturating_add(legend_rows.saturating_mul(24));
    let (plots, strip) = root.split_vertically(root.dim_in_pixel().1.saturating_sub(strip_px));
    let areas = plots.split_evenly((2, 2));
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
            let (colour, mark) = style(method, coordination);
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.summary.method == method && r.summary.coordination == coordination)
                .map(|r| (r.agvs as f64, value(r)))
                .collect();
            t!(chart.draw_series(LineSeries::new(points.clone(), mark.line(colour))));
            match mark {
                Mark::Circle => t!(chart.draw_series(points.iter().map(|&p| Circle::new(
                    p,
                    4,
                    colour.filled()
                )))),
                Mark::Triangle => t!(chart.draw_series(
                    points
                        .iter()
                        .map(|&p| TriangleMarker::new(p, 6, colour.filled()))
                )),
                Mark::Cross => t!(chart.draw_series(points.iter().map(|&p| Cross::new(
                    p,
                    6,
                    colour.stroke_width(2)
                )))),
            };
        }
    }
    // The legend: a short line, the marker and the label per curve. One
    // column per method (the modes alternate in the rows' order), one row
    // per mode.
    let width = u32::try_from(columns).map_or(0, |c| strip.dim_in_pixel().0 / c);
    let width = i32::try_from(width).unwrap_or(i32::MAX);
    // Two columns start 150 px in; more, narrower ones nearer their left
    // edge, so the longest label still fits.
    let inset = (width - 400).clamp(10, 150);
    for (k, &(method, coordination)) in lines.iter().enumerate() {
        let (colour, mark) = style(method, coordination);
        let column = i32::try_from(k % columns).unwrap_or(0);
        let row = i32::try_from(k / columns).unwrap_or(0);
        let (x, y) = (column * width + inset, 14 + 24 * row);
        t!(strip.draw(&PathElement::new(
            vec![(x, y), (x + 30, y)],
            mark.line(colour)
        )));
        let at = (x + 15, y);
        match mark {
            Mark::Circle => t!(strip.draw(&Circle::new(at, 4, colour.filled()))),
            Mark::Triangle => t!(strip.draw(&TriangleMarker::new(at, 6, colour.filled()))),
            Mark::Cross => t!(strip.draw(&Cross::new(at, 6, colour.stroke_width(2)))),
        }
        let label = format!("{method}, coordination {coordination}");
        t!(strip.draw(&Text::new(label, (x + 38, y - 8), (FONT, 15))));
    }
    Ok(())
}

/// How a coordination mode's curves are drawn: uncoordinated thin with
/// circles, reservations thick with triangles, priority thick with crosses.
#[derive(Clone, Copy)]
enum Mark {
    Circle,
    Triangle,
    Cross,
}

impl Mark {
    fn of(coordination: &str) -> Self {
        match coordination {
            "none" => Self::Circle,
            "reservations" => Self::Triangle,
            _ => Self::Cross,
        }
    }

    fn line(self, colour: RGBColor) -> ShapeStyle {
        match self {
            Self::Circle => colour.stroke_width(1),
            Self::Triangle | Self::Cross => colour.stroke_width(2),
        }
    }
}
