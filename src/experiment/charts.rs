//! Charts (plotters, PNG and SVG): a small chart model — series of points with a colour, a
//! marker and optional line and error bars, linear or log axes, optional categorical x — and
//! the charts of each report kind.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

static FONT: std::sync::Once = std::sync::Once::new();

/// Registers the embedded DejaVu Sans as "sans-serif" (once); its licence is
/// assets/DejaVuSans-LICENSE.txt.
pub fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../../assets/DejaVuSans.ttf"),
        );
    });
}

/// Marker shapes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Marker {
    /// Filled circle.
    Circle,
    /// Filled triangle.
    Triangle,
    /// Filled square.
    Square,
    /// Cross.
    Cross,
    /// Open circle.
    OpenCircle,
    /// Open square.
    OpenSquare,
    /// Plus sign.
    Plus,
    /// No marker (line only).
    None,
}

/// Markers in the order series get them.
pub const MARKERS: [Marker; 7] = [
    Marker::Circle,
    Marker::Triangle,
    Marker::Square,
    Marker::Cross,
    Marker::OpenCircle,
    Marker::OpenSquare,
    Marker::Plus,
];

/// Colours in the order series get them (colour-blind friendly, Okabe–Ito).
pub const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(170, 170, 0),
];

/// One series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text (empty = no legend entry).
    pub name: String,
    /// Colour.
    pub colour: RGBColor,
    /// Marker.
    pub marker: Marker,
    /// Join the points with a line.
    pub line: bool,
    /// Dashed look (thin line) for comparison series.
    pub thin: bool,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Optional (low, high) error bar per point.
    pub errors: Vec<(f64, f64)>,
}

impl Series {
    /// A series with a marker and no line.
    pub fn points(name: &str, colour: RGBColor, marker: Marker, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            colour,
            marker,
            line: false,
            thin: false,
            points,
            errors: Vec::new(),
        }
    }
    /// A series with markers joined by a line.
    pub fn line(name: &str, colour: RGBColor, marker: Marker, points: Vec<(f64, f64)>) -> Self {
        Series {
            line: true,
            ..Series::points(name, colour, marker, points)
        }
    }
}

/// A chart.
#[derive(Clone, Debug)]
pub struct Chart {
    /// File stem (stem.png, stem.svg).
    pub stem: String,
    /// Title.
    pub title: String,
    /// X axis label (with unit).
    pub x_label: String,
    /// Y axis label (with unit).
    pub y_label: String,
    /// Log-scale x.
    pub log_x: bool,
    /// Log-scale y.
    pub log_y: bool,
    /// Categorical x: point x = index into these names.
    pub x_categories: Option<Vec<String>>,
    /// Series.
    pub series: Vec<Series>,
    /// Legend-only entries (shape in black), e.g. "marker = partitioner".
    pub legend_only: Vec<(String, Marker, RGBColor)>,
    /// Extra room above the data (factor on the y span; 1 = none).
    pub headroom: f64,
}

impl Chart {
    /// An empty chart.
    pub fn new(stem: &str, title: &str, x_label: &str, y_label: &str) -> Self {
        Chart {
            stem: stem.into(),
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            log_x: false,
            log_y: false,
            x_categories: None,
            series: Vec::new(),
            legend_only: Vec::new(),
            headroom: 1.0,
        }
    }
    /// The legend's entries: every named series, then the legend-only entries.
    pub fn legend_entries(&self) -> Vec<LegendEntry> {
        let named = self
            .series
            .iter()
            .filter(|s| !s.name.is_empty())
            .map(|s| LegendEntry {
                name: s.name.clone(),
                marker: s.marker,
                colour: s.colour,
                line: s.line || s.marker == Marker::None,
                width: if s.thin { 1 } else { 2 },
            });
        let only = self.legend_only.iter().map(|(name, m, c)| LegendEntry {
            name: name.clone(),
            marker: *m,
            colour: *c,
            line: *m == Marker::None,
            width: 2,
        });
        named.chain(only).collect()
    }
    fn has_points(&self) -> bool {
        self.series
            .iter()
            .any(|s| s.points.iter().any(|p| p.0.is_finite() && p.1.is_finite()))
    }
}

/// One legend line: a glyph (marker, and a line where the series has one) and its text.
#[derive(Clone, Debug)]
pub struct LegendEntry {
    /// Text.
    pub name: String,
    /// Marker.
    pub marker: Marker,
    /// Colour.
    pub colour: RGBColor,
    /// Draw a line through the glyph.
    pub line: bool,
    /// Line width (px).
    pub width: u32,
}

/// A chart written to disk.
#[derive(Clone, Debug)]
pub struct ChartFile {
    /// File stem.
    pub stem: String,
    /// Title.
    pub title: String,
}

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

/// The legend panel's width for these entries (px): room for the longest text.
pub fn legend_width(entries: &[LegendEntry]) -> u32 {
    let chars = entries
        .iter()
        .map(|e| e.name.chars().count())
        .max()
        .unwrap_or(0);
    (48 + 9 * chars as u32).clamp(120, 400)
}

/// Draws one marker centred at `at` (pixels).
fn glyph<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    m: Marker,
    col: RGBColor,
    at: (i32, i32),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (x, y) = at;
    match m {
        Marker::Circle => area.draw(&Circle::new(at, 5, col.filled())),
        Marker::OpenCircle => area.draw(&Circle::new(at, 5, col.stroke_width(2))),
        Marker::Triangle => area.draw(&TriangleMarker::new(at, 7, col.filled())),
        Marker::Plus => {
            area.draw(&PathElement::new(
                vec![(x - 6, y), (x + 6, y)],
                col.stroke_width(2),
            ))?;
            area.draw(&PathElement::new(
                vec![(x, y - 6), (x, y + 6)],
                col.stroke_width(2),
            ))
        }
        Marker::Cross => area.draw(&Cross::new(at, 6, col.stroke_width(2))),
        Marker::Square => area.draw(&Rectangle::new(
            [(x - 5, y - 5), (x + 5, y + 5)],
            col.filled(),
        )),
        Marker::OpenSquare => area.draw(&Rectangle::new(
            [(x - 5, y - 5), (x + 5, y + 5)],
            col.stroke_width(2),
        )),
        Marker::None => Ok(()),
    }
}

/// Draws the legend into its own panel (right of the plot, never over the data).
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    stem: &str,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: &dyn std::fmt::Debug| anyhow::anyhow!("chart {stem}: legend: {x:?}");
    let (w, h) = area.dim_in_pixel();
    let (top, row) = (60i32, 22i32);
    let rows = ((h as i32 - top - 10) / row).max(1) as usize;
    let shown = entries.len().min(rows);
    area.draw(&Rectangle::new(
        [(2, top - 16), (w as i32 - 10, top + row * shown as i32 - 6)],
        RGBColor(120, 120, 120).stroke_width(1),
    ))
    .map_err(|x| e(&x))?;
    let font = ("sans-serif", 15).into_font();
    for (i, en) in entries.iter().take(shown).enumerate() {
        let y = top + i as i32 * row;
        if en.line {
            area.draw(&PathElement::new(
                vec![(10, y), (34, y)],
                en.colour.stroke_width(en.width),
            ))
            .map_err(|x| e(&x))?;
        }
        glyph(area, en.marker, en.colour, (22, y)).map_err(|x| e(&x))?;
        let style = font
            .clone()
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            ));
        area.draw(&Text::new(en.name.clone(), (42, y), style))
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

fn draw_on<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Chart) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)
        .map_err(|x| anyhow::anyhow!("chart {}: {x:?}", c.stem))?;
    let entries = c.legend_entries();
    if entries.is_empty() {
        return draw_plot(root, c);
    }
    let (w, _) = root.dim_in_pixel();
    let (plot, legend) = root.split_horizontally(w.saturating_sub(legend_width(&entries)));
    draw_plot(&plot, c)?;
    draw_legend(&legend, &entries, &c.stem)
}

fn draw_plot<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Chart) -> anyhow::Result<()>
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

/// Pixel size of the charts.
pub const SIZE: (u32, u32) = (1000, 640);

/// Writes DIR/stem.png and DIR/stem.svg; a chart without points is skipped (None).
pub fn draw(dir: &Path, c: &Chart) -> anyhow::Result<Option<ChartFile>> {
    if !c.has_points() {
        return Ok(None);
    }
    register_font();
    let png = dir.join(format!("{}.png", c.stem));
    {
        // Drawn into an RGB buffer and encoded by the `image` crate (plotters' own encoder
        // would pull a second `image` and `png`).
        let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
            draw_on(&root, c)?;
            root.present()
                .map_err(|x| anyhow::anyhow!("{}: {x:?}", png.display()))?;
        }
        image::save_buffer(&png, &rgb, SIZE.0, SIZE.1, image::ExtendedColorType::Rgb8)
            .map_err(|x| anyhow::anyhow!("{}: cannot write PNG: {x}", png.display()))?;
    }
    let svg = dir.join(format!("{}.svg", c.stem));
    {
        let root = SVGBackend::new(&svg, SIZE).into_drawing_area();
        draw_on(&root, c)?;
        root.present()
            .map_err(|x| anyhow::anyhow!("{}: {x:?}", svg.display()))?;
    }
    Ok(Some(ChartFile {
        stem: c.stem.clone(),
        title: c.title.clone(),
    }))
}
