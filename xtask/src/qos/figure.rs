//! Drawing `qos`'s figure: per layout (a column), the outage fraction and
//! the 5th-percentile rate over the required rate against fleet size, one
//! line per method in its colour; the same rows as `qos.csv`.

use super::Row;
use crate::draw::{self, R, chart_with_x_labels, legend, method_line, render};
use crate::staging::Staging;
use plotters::coord::Shift;
use plotters::prelude::*;
use qosnav::Method;

pub fn qos(to: &Staging, name: &str, rows: &[Row]) -> Result<(), Box<dyn std::error::Error>> {
    let mut layouts: Vec<&str> = Vec::new();
    for r in rows {
        if !layouts.contains(&r.layout.as_str()) {
            layouts.push(&r.layout);
        }
    }
    let width = 360 * u32::try_from(layouts.len().max(1)).unwrap_or(1);
    Ok(render(
        to,
        name,
        (width.max(720), 760),
        |r| draw_qos(r, rows, &layouts),
        |r| draw_qos(r, rows, &layouts),
    )?)
}

fn draw_qos<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    rows: &[Row],
    layouts: &[&str],
) -> R {
    draw::t!(root.fill(&WHITE));
    type Quantity = fn(&Row) -> f64;
    let panels: [(&str, &str, Quantity); 2] = [
        ("outage", "outage fraction", Row::outage),
        ("p5 rate / R", "5th-percentile rate / required", |r| {
            r.p5() / r.required_rate_mbps
        }),
    ];
    let areas = root.split_evenly((2, layouts.len().max(1)));
    for (p, (title, y_desc, value)) in panels.iter().enumerate() {
        for (l, layout) in layouts.iter().enumerate() {
            let Some(area) = areas.get(p * layouts.len() + l) else {
                continue;
            };
            let mine: Vec<&Row> = rows.iter().filter(|r| r.layout == *layout).collect();
            let xs = mine.iter().map(|r| r.agvs as f64);
            let x_hi = xs.clone().fold(1.0, f64::max);
            let y_hi = mine
                .iter()
                .map(|r| value(r))
                .filter(|y| y.is_finite())
                .fold(0.0, f64::max);
            let mut chart = chart_with_x_labels(
                area,
                &format!("{layout}: {title}"),
                0.0..x_hi * 1.05,
                0.0..(y_hi * 1.1).max(0.05),
                ("AGVs", y_desc),
                Some(&|x| format!("{x:.0}")),
            )?;
            let mut names: Vec<&str> = Vec::new();
            for r in &mine {
                if !names.contains(&r.summary.method) {
                    names.push(r.summary.method);
                }
            }
            for method in names {
                let Some(m) = Method::by_name(method) else {
                    continue;
                };
                let points: Vec<(f64, f64)> = mine
                    .iter()
                    .filter(|r| r.summary.method == method)
                    .map(|r| (r.agvs as f64, value(r)))
                    .filter(|(_, y)| y.is_finite())
                    .collect();
                method_line(&mut chart, m.label, draw::colour(&m), points)?;
            }
            if p == 0 && l == 0 {
                legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
            }
        }
    }
    Ok(())
}
