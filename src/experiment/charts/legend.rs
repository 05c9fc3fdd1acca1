//! A chart's legend, drawn in its own panel right of the plot so that it never covers the data.

use super::{Chart, Marker};
use plotters::coord::Shift;
use plotters::prelude::*;

impl Chart {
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
pub(super) fn draw_legend<DB: DrawingBackend>(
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
    // Entries past the panel's height are summed up in a last line ("… and K more").
    let shown = if entries.len() > rows {
        rows - 1
    } else {
        entries.len()
    };
    let lines = shown + usize::from(entries.len() > shown);
    area.draw(&Rectangle::new(
        [(2, top - 16), (w as i32 - 10, top + row * lines as i32 - 6)],
        RGBColor(120, 120, 120).stroke_width(1),
    ))
    .map_err(|x| e(&x))?;
    let font = ("sans-serif", 15).into_font();
    let left = |f: &FontDesc<'static>| {
        f.clone()
            .color(&BLACK)
            .pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            ))
    };
    if lines > shown {
        let more = format!("… and {} more", entries.len() - shown);
        area.draw(&Text::new(
            more,
            (10, top + shown as i32 * row),
            left(&font),
        ))
        .map_err(|x| e(&x))?;
    }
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
        area.draw(&Text::new(en.name.clone(), (42, y), left(&font)))
            .map_err(|x| e(&x))?;
    }
    Ok(())
}
