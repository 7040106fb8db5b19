//! Charts of a run with reference values marked (a paper's reported
//! number, a band it gives): the figures of docs/seed000.md, written by
//! `cargo run --release -p master --example seed000_figures`.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    DrawError, Drawing, PlotError, PlotFormat, draw_legend, framed_chart, labelled_line, render,
};

/// A reference drawn on a chart, with its label in the legend.
#[derive(Debug, Clone, PartialEq)]
pub enum Mark {
    /// A horizontal dashed line at `y`.
    Level { y: f64, label: String },
    /// A shaded band between `y0` and `y1`.
    Band { y0: f64, y1: f64, label: String },
    /// A vertical dashed line at `x`.
    At { x: f64, label: String },
}

/// A line chart of `series` (name, points) with `marks` and the legend at
/// `legend`, as PNG (or SVG, by the path's extension) at `path`.
pub fn chart(
    path: &Path,
    title: &str,
    labels: (&str, &str),
    series: &[(String, Vec<(f64, f64)>)],
    marks: &[Mark],
    legend: SeriesLabelPosition,
) -> Result<(), PlotError> {
    let format = if path.extension().is_some_and(|e| e == "svg") {
        PlotFormat::Svg
    } else {
        PlotFormat::Png
    };
    let chart = Marked {
        title,
        labels,
        series,
        marks,
        legend,
    };
    render(&chart, path, format, (1000, 600))
}

/// A chart with reference marks, ready to draw.
struct Marked<'a> {
    title: &'a str,
    labels: (&'a str, &'a str),
    series: &'a [(String, Vec<(f64, f64)>)],
    marks: &'a [Mark],
    legend: SeriesLabelPosition,
}

impl Drawing for Marked<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), DrawError>
    where
        DB::ErrorType: 'static,
    {
        let (title, labels, series, marks) = (self.title, self.labels, self.series, self.marks);
        root.fill(&WHITE)?;
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for (_, pts) in series {
            for &(x, y) in pts.iter().filter(|(x, y)| x.is_finite() && y.is_finite()) {
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
        }
        for m in marks {
            match m {
                Mark::Level { y, .. } => (y0, y1) = (y0.min(*y), y1.max(*y)),
                Mark::Band { y0: a, y1: b, .. } => (y0, y1) = (y0.min(*a), y1.max(*b)),
                Mark::At { .. } => {}
            }
        }
        // no series (or a single instant): an axis of 2 around it
        if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
            let x = if x0.is_finite() { x0 } else { 0.0 };
            (x0, x1) = (x - 1.0, x + 1.0);
        }
        if !y0.is_finite() || !y1.is_finite() {
            (y0, y1) = (0.0, 1.0);
        }
        let pad = ((y1 - y0) * 0.06).max(1e-9);
        let (y0, y1) = (y0 - pad, y1 + pad);
        let mut chart = framed_chart(&root, title, 24, (x0..x1, y0..y1), labels)?;
        let grey = RGBColor(90, 90, 90);
        for m in marks {
            match m {
                Mark::Band {
                    y0: a,
                    y1: b,
                    label,
                } => {
                    let fill = RGBColor(255, 170, 60).mix(0.22);
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(x0, *a), (x1, *b)],
                            fill.filled(),
                        )))?
                        .label(label.as_str())
                        .legend(move |(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 20, y + 5)], fill.filled())
                        });
                }
                Mark::Level { y, label } => {
                    chart
                        .draw_series(DashedLineSeries::new(
                            vec![(x0, *y), (x1, *y)],
                            8,
                            5,
                            grey.stroke_width(2),
                        ))?
                        .label(label.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(2))
                        });
                }
                Mark::At { x, label } => {
                    chart
                        .draw_series(DashedLineSeries::new(
                            vec![(*x, y0), (*x, y1)],
                            6,
                            6,
                            grey.stroke_width(1),
                        ))?
                        .label(label.as_str())
                        .legend(move |(x, y)| {
                            PathElement::new(
                                vec![(x + 10, y - 6), (x + 10, y + 6)],
                                grey.stroke_width(1),
                            )
                        });
                }
            }
        }
        for (i, (name, pts)) in series.iter().enumerate() {
            labelled_line(&mut chart, i, name, pts)?;
        }
        draw_legend(&mut chart, self.legend.clone())?;
        root.present()?;
        Ok(())
    }
}
