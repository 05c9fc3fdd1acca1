//! Charts (plotters, PNG and SVG): a small chart model — series of points with a colour, a
//! marker and optional line and error bars, linear or log axes, optional categorical x — and
//! the charts of each report kind.
//!
//! The plot area (axes, series) is drawn by `plot.rs`, the legend in its own panel by
//! `legend.rs`.

mod legend;
mod plot;

pub use legend::{legend_width, LegendEntry};
pub use plot::log_key_points;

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
            include_bytes!("../../../assets/DejaVuSans.ttf"),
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
    fn has_points(&self) -> bool {
        self.series
            .iter()
            .any(|s| s.points.iter().any(|p| p.0.is_finite() && p.1.is_finite()))
    }
}

/// A chart written to disk.
#[derive(Clone, Debug)]
pub struct ChartFile {
    /// File stem.
    pub stem: String,
    /// Title.
    pub title: String,
}

fn draw_on<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, c: &Chart) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)
        .map_err(|x| anyhow::anyhow!("chart {}: {x:?}", c.stem))?;
    let entries = c.legend_entries();
    if entries.is_empty() {
        return plot::draw_plot(root, c);
    }
    let (w, _) = root.dim_in_pixel();
    let (plot, legend) = root.split_horizontally(w.saturating_sub(legend_width(&entries)));
    plot::draw_plot(&plot, c)?;
    legend::draw_legend(&legend, &entries, &c.stem)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The data (a grid of points over the whole plot, corners included, where a legend used to
    /// sit) and the legend entries are drawn in two colours found nowhere else; every pixel of
    /// the data's colour lies left of the legend panel and every pixel of the legend's right of
    /// it.
    #[test]
    fn the_legend_never_covers_the_data() {
        register_font();
        let (data, key) = (RGBColor(255, 0, 0), RGBColor(0, 0, 255));
        let mut c = Chart::new("t", "title", "x", "y");
        let grid: Vec<(f64, f64)> = (0..=20)
            .flat_map(|i| (0..=20).map(move |j| (i as f64, j as f64)))
            .collect();
        c.series
            .push(Series::points("", data, Marker::Square, grid));
        c.legend_only = (0..6)
            .map(|i| (format!("legend entry {i}"), Marker::Square, key))
            .collect();
        let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
            draw_on(&root, &c).unwrap();
            root.present().unwrap();
        }
        let split = SIZE.0 - legend_width(&c.legend_entries());
        let (mut n_data, mut n_key) = (0, 0);
        for (i, p) in rgb.chunks(3).enumerate() {
            let x = i as u32 % SIZE.0;
            if p == [255, 0, 0] {
                n_data += 1;
                assert!(
                    x < split,
                    "a data pixel at x {x} in the legend panel (from {split})"
                );
            } else if p == [0, 0, 255] {
                n_key += 1;
                assert!(
                    x >= split,
                    "a legend pixel at x {x} over the plot (up to {split})"
                );
            }
        }
        // 441 squares of 11×11 px (some overlap at this spacing) and six legend squares.
        assert!(
            n_data > 441 * 50 && n_key >= 6 * 100,
            "{n_data} data, {n_key} legend pixels"
        );
    }
}
