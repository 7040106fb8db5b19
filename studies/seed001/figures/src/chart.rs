//! Multi-panel line and marker charts (SVG), in the master's plot frame.

use std::ops::Range;
use std::path::Path;

use master::observe::chart::{XyChart, ensure_font, framed_chart};
use plotters::coord::Shift;
use plotters::prelude::*;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    Line,
    Dashed,
    /// Markers joined by a thin line.
    Joined(Mark),
    /// Markers alone.
    Marks(Mark),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mark {
    Dot,
    Triangle,
    Square,
    Cross,
    Ring,
}

#[derive(Debug, Clone)]
pub struct Series {
    pub points: Vec<(f64, f64)>,
    pub color: RGBAColor,
    pub style: Style,
    pub label: Option<String>,
}

impl Series {
    pub fn new(points: Vec<(f64, f64)>, color: RGBAColor, style: Style) -> Self {
        Series {
            points,
            color,
            style,
            label: None,
        }
    }

    pub fn labelled(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }

    /// A legend entry only: no points, in black.
    pub fn key(style: Style, label: &str) -> Self {
        Series::new(Vec::new(), BLACK.to_rgba(), style).labelled(label)
    }
}

#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x: Range<f64>,
    pub y: Range<f64>,
    pub series: Vec<Series>,
    /// Draw the ideal AFR = 1.
    pub unity: bool,
    /// Break a line where it jumps by more than this (a phase flipping
    /// between 0 and -180 deg is not a transition to draw).
    pub max_jump: f64,
}

/// Colour of the i-th parameter value.
pub fn color(i: usize) -> RGBAColor {
    const COLORS: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
    ];
    COLORS[i % COLORS.len()].to_rgba()
}

/// Draw `panels` in a grid of `cols` columns into the SVG `path`, with one
/// legend for the whole figure below them (every labelled series, once).
pub fn draw(
    path: &Path,
    cols: usize,
    panel_size: (u32, u32),
    panels: &[Panel],
) -> Result<(), String> {
    ensure_font().map_err(|e| e.to_string())?;
    let mut keys: Vec<(&str, Style, RGBAColor)> = Vec::new();
    if panels.iter().any(|p| p.unity) {
        keys.push(("ideal, AFR = 1", Style::Line, BLACK.mix(0.6)));
    }
    for s in panels.iter().flat_map(|p| &p.series) {
        if let Some(label) = &s.label
            && !keys.iter().any(|k| k.0 == label)
        {
            keys.push((label, s.style, s.color));
        }
    }
    let rows = panels.len().div_ceil(cols);
    let width = panel_size.0 * cols as u32;
    let key_cols = (width / 380).max(1) as usize;
    let legend_height = (keys.len().div_ceil(key_cols) as u32) * KEY_ROW as u32 + 20;
    let size = (width, panel_size.1 * rows as u32 + legend_height);
    let root = SVGBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (charts, legend) = root.split_vertically(panel_size.1 * rows as u32);
    let areas = charts.split_evenly((rows, cols));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    draw_keys(&legend, &keys, key_cols).map_err(|e| format!("{}: {e}", path.display()))?;
    root.present()
        .map_err(|e| format!("{}: {e}", path.display()))
}

const KEY_ROW: i32 = 18;

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let mut chart = framed_chart(
        area,
        &p.title,
        20,
        (p.x.clone(), p.y.clone()),
        (&p.x_label, &p.y_label),
    )
    .map_err(|e| e.to_string())?;
    if p.unity {
        chart
            .draw_series(LineSeries::new(
                [(p.x.start, 1.0), (p.x.end, 1.0)],
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
    }
    for s in &p.series {
        draw_series(&mut chart, s, (&p.x, &p.y), p.max_jump)?;
    }
    Ok(())
}

/// The legend, drawn by hand (plotters' legend takes one element type per
/// entry) in `columns` columns: each entry's line, mark and label.
fn draw_keys<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    keys: &[(&str, Style, RGBAColor)],
    columns: usize,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (w, _) = area.dim_in_pixel();
    let col_width = (w as i32 - 80) / columns as i32;
    let per_col = keys.len().div_ceil(columns);
    for (i, (label, style, color)) in keys.iter().enumerate() {
        let x = 70 + col_width * (i / per_col) as i32;
        let y = 10 + KEY_ROW * (i % per_col) as i32 + KEY_ROW / 2;
        let line = |a: i32, b: i32, w: u32| {
            PathElement::new(vec![(x + a, y), (x + b, y)], color.stroke_width(w))
        };
        match style {
            Style::Line => area.draw(&line(0, 24, 2)).map_err(e)?,
            Style::Dashed => {
                area.draw(&line(0, 9, 2)).map_err(e)?;
                area.draw(&line(15, 24, 2)).map_err(e)?;
            }
            Style::Joined(_) => area.draw(&line(0, 24, 1)).map_err(e)?,
            Style::Marks(_) => {}
        }
        if let Style::Joined(m) | Style::Marks(m) = style {
            let c = (x + 12, y);
            match m {
                Mark::Dot => area.draw(&Circle::new(c, 3, color.filled())),
                Mark::Ring => area.draw(&Circle::new(c, 6, color.stroke_width(2))),
                Mark::Triangle => area.draw(&TriangleMarker::new(c, 5, color.filled())),
                Mark::Square => area.draw(&Rectangle::new(
                    [(c.0 - 4, c.1 - 4), (c.0 + 4, c.1 + 4)],
                    color.stroke_width(2),
                )),
                Mark::Cross => area.draw(&Cross::new(c, 6, color.stroke_width(3))),
            }
            .map_err(e)?;
        }
        area.draw_text(
            label,
            &("sans-serif", 14).into_font().color(&BLACK),
            (x + 32, y - 8),
        )
        .map_err(e)?;
    }
    Ok(())
}

/// The runs of consecutive points inside the chart (a line leaves the
/// chart at a resonance instead of being drawn over the frame).
fn inside(
    points: &[(f64, f64)],
    x: &Range<f64>,
    y: &Range<f64>,
    max_jump: f64,
) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for &(a, b) in points {
        if a.is_finite() && b.is_finite() && x.contains(&a) && y.contains(&b) {
            let last = runs.last().unwrap().last().copied();
            if last.is_some_and(|(_, prev): (f64, f64)| (b - prev).abs() > max_jump) {
                runs.push(Vec::new());
            }
            runs.last_mut().unwrap().push((a, b));
        } else if !runs.last().unwrap().is_empty() {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

fn mark<DB: DrawingBackend>(
    chart: &mut XyChart<'_, DB>,
    m: Mark,
    pts: &[(f64, f64)],
    color: RGBAColor,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let pts = pts.iter().copied();
    match m {
        Mark::Dot => chart
            .draw_series(pts.map(|p| Circle::new(p, 3, color.filled())))
            .map(|_| ()),
        Mark::Ring => chart
            .draw_series(pts.map(|p| Circle::new(p, 7, color.stroke_width(2))))
            .map(|_| ()),
        Mark::Triangle => chart
            .draw_series(pts.map(|p| TriangleMarker::new(p, 5, color.filled())))
            .map(|_| ()),
        Mark::Square => chart
            .draw_series(pts.map(|p| {
                EmptyElement::at(p) + Rectangle::new([(-4, -4), (4, 4)], color.stroke_width(2))
            }))
            .map(|_| ()),
        Mark::Cross => chart
            .draw_series(pts.map(|p| Cross::new(p, 7, color.stroke_width(3))))
            .map(|_| ()),
    }
    .map_err(e)
}

fn draw_series<DB: DrawingBackend>(
    chart: &mut XyChart<'_, DB>,
    s: &Series,
    (x, y): (&Range<f64>, &Range<f64>),
    max_jump: f64,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let color = s.color;
    let runs = inside(&s.points, x, y, max_jump);
    let flat: Vec<(f64, f64)> = runs.iter().flatten().copied().collect();
    // the line parts, then the marks
    let (line, width, dashed, marks) = match s.style {
        Style::Line => (true, 2, false, None),
        Style::Dashed => (true, 2, true, None),
        Style::Joined(m) => (true, 1, false, Some(m)),
        Style::Marks(m) => (false, 0, false, Some(m)),
    };
    if line {
        for run in &runs {
            if dashed {
                chart
                    .draw_series(DashedLineSeries::new(
                        run.iter().copied(),
                        8,
                        5,
                        color.stroke_width(width),
                    ))
                    .map_err(e)?;
            } else {
                chart
                    .draw_series(LineSeries::new(
                        run.iter().copied(),
                        color.stroke_width(width),
                    ))
                    .map_err(e)?;
            }
        }
    }
    if let Some(m) = marks {
        mark(chart, m, &flat, color)?;
    }
    Ok(())
}
