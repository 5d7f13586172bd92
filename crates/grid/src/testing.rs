//! Random layouts and f64 reference distances for the property tests.

use crate::Shape;
use nav_core::DVec2;
use proptest::prelude::*;

/// A shape of any kind with its centre in `[-2, side + 2]²`, so that some
/// stick out of the area.
pub(crate) fn shape(side: f64) -> impl Strategy<Value = Shape> {
    let centre = (-2.0..side + 2.0, -2.0..side + 2.0).prop_map(|(x, y)| DVec2::new(x, y));
    prop_oneof![
        (centre.clone(), 0.05..6.0, 0.05..6.0).prop_map(|(c, w, h)| {
            let half = DVec2::new(w, h) * 0.5;
            Shape::Rectangle {
                min: c - half,
                max: c + half,
            }
        }),
        (centre.clone(), 0.01..3.0)
            .prop_map(|(centre, radius_m)| Shape::Circle { centre, radius_m }),
        (
            centre,
            0.1..4.0,
            0.3..1.0,
            0.0..std::f64::consts::TAU,
            prop::collection::vec(-0.4..0.4f64, 3..9)
        )
            .prop_map(|(c, radius, squash, turn, jitter)| {
                // Points of an ellipse at increasing angles are in convex
                // position; the jitter keeps neighbours apart.
                let n = jitter.len() as f64;
                let (s, co) = turn.sin_cos();
                let vertices = jitter
                    .iter()
                    .enumerate()
                    .map(|(k, j)| {
                        let a = (k as f64 + j) * std::f64::consts::TAU / n;
                        let (x, y) = (radius * a.cos(), radius * squash * a.sin());
                        c + DVec2::new(co * x - s * y, s * x + co * y)
                    })
                    .collect();
                Shape::ConvexPolygon { vertices }
            }),
    ]
}

pub(crate) fn shapes(side: f64, max: usize) -> impl Strategy<Value = Vec<Shape>> {
    prop::collection::vec(shape(side), 1..=max)
}

/// Query points: uniform over and around the area, on its border, and near,
/// on and inside the shapes.
pub(crate) fn points(
    shapes: &[Shape],
    side: f64,
    n: usize,
) -> impl Strategy<Value = Vec<DVec2>> + use<> {
    let anchors: Vec<(DVec2, f64)> = shapes.iter().map(|s| (centre(s), reach(s))).collect();
    let uniform = (-1.0..side + 1.0, -1.0..side + 1.0).prop_map(|(x, y)| DVec2::new(x, y));
    let border = (0..4u8, 0.0..=side).prop_map(move |(edge, t)| match edge {
        0 => DVec2::new(t, 0.0),
        1 => DVec2::new(t, side),
        2 => DVec2::new(0.0, t),
        _ => DVec2::new(side, t),
    });
    let near = (
        prop::sample::select(anchors),
        0.0..std::f64::consts::TAU,
        0.0..1.5,
    )
        .prop_map(|((c, r), a, u)| c + DVec2::new(a.cos(), a.sin()) * (r * u));
    prop::collection::vec(prop_oneof![uniform, border, near], n)
}

fn centre(s: &Shape) -> DVec2 {
    match s {
        Shape::Rectangle { min, max } => (*min + *max) * 0.5,
        Shape::Circle { centre, .. } => *centre,
        Shape::ConvexPolygon { vertices } => {
            vertices.iter().copied().sum::<DVec2>() / vertices.len() as f64
        }
    }
}

fn reach(s: &Shape) -> f64 {
    let c = centre(s);
    match s {
        Shape::Rectangle { min, max } => ((*max - *min) * 0.5).length(),
        Shape::Circle { radius_m, .. } => *radius_m,
        Shape::ConvexPolygon { vertices } => {
            vertices.iter().map(|v| v.distance(c)).fold(0.0, f64::max)
        }
    }
}

/// The distance from `p` to `s` in f64, written independently of parry2d.
pub(crate) fn reference_distance(s: &Shape, p: DVec2) -> f64 {
    match s {
        Shape::Rectangle { min, max } => (p.clamp(*min, *max) - p).length(),
        Shape::Circle { centre, radius_m } => (p.distance(*centre) - radius_m).max(0.0),
        Shape::ConvexPolygon { vertices } => {
            let n = vertices.len();
            let edges = (0..n).map(|k| (vertices[k], vertices[(k + 1) % n]));
            let area2: f64 = edges.clone().map(|(a, b)| a.perp_dot(b)).sum();
            if edges
                .clone()
                .all(|(a, b)| (b - a).perp_dot(p - a) * area2.signum() >= 0.0)
            {
                return 0.0;
            }
            edges
                .map(|(a, b)| {
                    let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                    p.distance(a + (b - a) * t)
                })
                .fold(f64::INFINITY, f64::min)
        }
    }
}
