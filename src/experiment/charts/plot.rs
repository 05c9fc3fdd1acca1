//! The plot area of a chart: axis ranges and ticks (linear, log, categorical), the series'
//! lines, error bars and markers.

use super::{Chart, Marker};
use plotters::coord::Shift;
use plotters::prelude::*;

fn range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let v: Vec<f64> = vals
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .collect();
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return if log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let (lo, hi) = if hi / lo < 1.5 {
            (lo / 1.5, hi * 1.5)
        } else {
            (lo, hi)
        };
        (lo / 1.25, hi * 1.25)
    } else {
        let pad = if hi > lo {
            0.08 * (hi - lo)
        } else {
            lo.abs().max(1.0) * 0.1
        };
        (lo - pad, hi + pad)
    }
}

/// Tick positions on a log axis: the densest of {1}, {1, 2, 5}, {1, …, 9} × 10^k inside
/// [lo, hi] with at most 12 ticks (at least 3 where possible).
pub fn log_key_points(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo) {
        return vec![];
    }
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let sets: [&[f64]; 3] = [
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
        &[1.0, 2.0, 5.0],
        &[1.0],
    ];
    let mut best = Vec::new();
    for m in sets {
        let v: Vec<f64> = (k0..=k1)
            .flat_map(|k| m.iter().map(move |x| x * 10f64.powi(k)))
            .filter(|x| *x >= lo && *x <= hi)
            .collect();
        if v.len() <= 12 {
            return if v.len() >= 3 || best.is_empty() {
                v
            } else {
                best
            };
        }
        best = v;
    }
    best
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.0e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

macro_rules! draw_body {
    ($root:expr, $c:expr, $xr:expr, $yr:expr) => {{
        let c = $c;
        let e = |e: &dyn std::fmt::Debug| anyhow::anyhow!("chart {}: {:?}", c.stem, e);
        let mut chart = ChartBuilder::on($root)
            .caption(&c.title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(84)
            .build_cartesian_2d($xr, $yr)
            .map_err(|x| e(&x))?;
        let cats = c.x_categories.clone();
        let cat_fmt = move |v: &f64| -> String {
            match &cats {
                Some(names) => {
                    let i = v.round();
                    if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                        names[i as usize].clone()
                    } else {
                        String::new()
                    }
                }
                None => fmt_tick(*v),
            }
        };
        let y_fmt = |v: &f64| fmt_tick(*v);
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(c.x_label.as_str())
            .y_desc(c.y_label.as_str())
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 18))
            .x_label_formatter(&cat_fmt)
            .y_label_formatter(&y_fmt)
            .light_line_style(RGBColor(235, 235, 235));
        if let Some(n) = c.x_categories.as_ref().map(|v| v.len()) {
            mesh.x_labels(n + 1);
        }
        mesh.draw().map_err(|x| e(&x))?;
        let keep = |p: &(f64, f64)| {
            p.0.is_finite() && p.1.is_finite() && (!c.log_x || p.0 > 0.0) && (!c.log_y || p.1 > 0.0)
        };
        for s in &c.series {
            let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(keep).collect();
            let col = s.colour;
            let width = if s.thin { 1 } else { 2 };
            for (p, &(lo, hi)) in s.points.iter().zip(&s.errors) {
                if keep(p) && lo.is_finite() && hi.is_finite() && (!c.log_y || lo > 0.0) {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(p.0, lo), (p.0, hi)],
                            col.stroke_width(1),
                        )))
                        .map_err(|x| e(&x))?;
                    let cap = |y: f64| {
                        EmptyElement::at((p.0, y))
                            + PathElement::new(vec![(-6, 0), (6, 0)], col.stroke_width(1))
                    };
                    chart.draw_series([cap(lo), cap(hi)]).map_err(|x| e(&x))?;
                }
            }
            if s.line && pts.len() > 1 {
                chart
                    .draw_series(LineSeries::new(pts.clone(), col.stroke_width(width)))
                    .map_err(|x| e(&x))?;
            }
            let drawn = match s.marker {
                Marker::Circle => chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 5, col.filled())))
                    .map(|_| ()),
                Marker::OpenCircle => chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 5, col.stroke_width(2))))
                    .map(|_| ()),
                Marker::Triangle => chart
                    .draw_series(pts.iter().map(|&p| TriangleMarker::new(p, 7, col.filled())))
                    .map(|_| ()),
                Marker::Plus => chart
                    .draw_series(pts.iter().map(|&p| {
                        EmptyElement::at(p)
                            + PathElement::new(vec![(-6, 0), (6, 0)], col.stroke_width(2))
                            + PathElement::new(vec![(0, -6), (0, 6)], col.stroke_width(2))
                    }))
                    .map(|_| ()),
                Marker::Cross => chart
                    .draw_series(pts.iter().map(|&p| Cross::new(p, 6, col.stroke_width(2))))
                    .map(|_| ()),
                Marker::Square => chart
                    .draw_series(pts.iter().map(|&p| {
                        EmptyElement::at(p) + Rectangle::new([(-5, -5), (5, 5)], col.filled())
                    }))
                    .map(|_| ()),
                Marker::OpenSquare => chart
                    .draw_series(pts.iter().map(|&p| {
                        EmptyElement::at(p)
                            + Rectangle::new([(-5, -5), (5, 5)], col.stroke_width(2))
                    }))
                    .map(|_| ()),
                Marker::None => Ok(()),
            };
            drawn.map_err(|x| e(&x))?;
        }
        Ok::<(), anyhow::Error>(())
    }};
}
pub(super) fn draw_plot<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    c: &Chart,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let xs = c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let (x0, x1) = match &c.x_categories {
        Some(n) => (-0.5, n.len() as f64 - 0.5),
        None => range(xs, c.log_x),
    };
    let ys = c.series.iter().flat_map(|s| {
        s.points
            .iter()
            .map(|p| p.1)
            .chain(s.errors.iter().flat_map(|e| [e.0, e.1]))
    });
    let (y0, mut y1) = range(ys, c.log_y);
    if c.headroom > 1.0 {
        y1 = if c.log_y {
            y0 * (y1 / y0).powf(c.headroom)
        } else {
            y0 + (y1 - y0) * c.headroom
        };
    }
    let (kx, ky) = (log_key_points(x0, x1), log_key_points(y0, y1));
    match (c.log_x && c.x_categories.is_none(), c.log_y) {
        (false, false) => draw_body!(root, c, x0..x1, y0..y1),
        (true, false) => draw_body!(root, c, (x0..x1).log_scale().with_key_points(kx), y0..y1),
        (false, true) => draw_body!(root, c, x0..x1, (y0..y1).log_scale().with_key_points(ky)),
        (true, true) => draw_body!(
            root,
            c,
            (x0..x1).log_scale().with_key_points(kx),
            (y0..y1).log_scale().with_key_points(ky)
        ),
    }
}
