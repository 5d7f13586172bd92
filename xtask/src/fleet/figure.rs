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
        let colour = Method::by_name(method).map_or(BLACK, |m| draw::colour(&m));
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
    // The legend: a short line, the marker and the label per curve. One
    // column per method (the modes alternate in the rows' order), one row
    // per mode.
    let mut names: Vec<&str> = Vec::new();
    for &(method, _) in &lines {
        if !names.contains(&method) {
            names.push(method);
        }
    }
    let columns = names.len().max(1);
    let width = u32::try_from(columns).map_or(0, |c| strip.dim_in_pixel().0 / c);
    let width = i32::try_from(width).unwrap_or(i32::MAX);
    // Two columns start 150 px in; more, narrower ones nearer their left
    // edge, so the longest label still fits.
    let inset = (width - 400).clamp(10, 150);
    for (k, &(method, coordination)) in lines.iter().enumerate() {
        let (colour, alone) = style(method, coordination);
        let column = i32::try_from(k % columns).unwrap_or(0);
        let row = i32::try_from(k / columns).unwrap_or(0);
        let (x, y) = (column * width + inset, 14 + 24 * row);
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
