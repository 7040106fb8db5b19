//! Plots of a run (`master run --plot DIR`): trajectories (x-y) of all
//! elements, their centres' world coordinates X, Y, Z against time, speeds,
//! wheel speeds, tyre deflections, wheel radii (rolling radius and hub height) and hinge forces, as
//! SVG (or PNG) files in DIR.
//!
//! Labels need a TrueType font: the first of `$MASTER_PLOT_FONT` and a few
//! common system fonts (DejaVu Sans, Liberation Sans, ...) is used.

use std::io;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::Observer;
use crate::layout::check::{Column, HingeQuantity, Resolved};

/// Image format of the plots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotFormat {
    Svg,
    Png,
}

/// Keeps the rows in memory and draws the plots when the run ends.
pub struct PlotObserver {
    dir: PathBuf,
    format: PlotFormat,
    elements: Vec<String>,
    hinges: Vec<String>,
    names: Vec<String>,
    times: Vec<f64>,
    rows: Vec<f64>,
    /// Files written by `finish`.
    pub written: Vec<PathBuf>,
}

/// The columns the plots need: `x`, `y`, `z`, `speed`, `wheel[i].omega`,
/// `wheel[i].deflection`, `wheel[i].r_dyn`, `wheel[i].hub_height` outputs of every element, and
/// every hinge's force.
pub fn plot_columns(resolved: &Resolved) -> Vec<Column> {
    use crate::layout::check::{VarId, VarType};
    use fmi2_schema::{Causality, VariableKind};
    let mut out = Vec::new();
    for (i, e) in resolved.elements.iter().enumerate() {
        for v in &e.md.model_variables.variables {
            if v.causality != Causality::Output || !matches!(v.kind, VariableKind::Real(_)) {
                continue;
            }
            let n = v.name.as_str();
            let wanted = matches!(n, "x" | "y" | "z" | "speed")
                || (n.starts_with("wheel[")
                    && (n.ends_with("].omega")
                        || n.ends_with("].deflection")
                        || n.ends_with("].r_dyn")
                        || n.ends_with("].hub_height")));
            if wanted {
                out.push(Column::Var {
                    id: VarId {
                        element: i,
                        vr: v.value_reference,
                        ty: VarType::Real,
                    },
                    name: format!("{}.{}", e.name, n),
                });
            }
        }
    }
    for (k, h) in resolved.hinges.iter().enumerate() {
        for q in [HingeQuantity::Fx, HingeQuantity::Fy, HingeQuantity::Fz] {
            out.push(Column::Hinge {
                hinge: k,
                quantity: q,
                name: format!("{}.{}", h.spec.name, q.as_str()),
            });
        }
    }
    out
}

impl PlotObserver {
    pub fn new(dir: &Path, format: PlotFormat, resolved: &Resolved) -> Self {
        PlotObserver {
            dir: dir.to_path_buf(),
            format,
            elements: resolved.elements.iter().map(|e| e.name.clone()).collect(),
            hinges: resolved
                .hinges
                .iter()
                .map(|h| h.spec.name.clone())
                .collect(),
            names: Vec::new(),
            times: Vec::new(),
            rows: Vec::new(),
            written: Vec::new(),
        }
    }

    fn column(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    fn series(&self, col: usize) -> Vec<(f64, f64)> {
        let n = self.names.len();
        let stride = (self.times.len() / 4000).max(1);
        self.times
            .iter()
            .enumerate()
            .step_by(stride)
            .map(|(r, &t)| (t, self.rows[r * n + col]))
            .collect()
    }

    fn xy(&self, cx: usize, cy: usize) -> Vec<(f64, f64)> {
        let n = self.names.len();
        let stride = (self.times.len() / 4000).max(1);
        (0..self.times.len())
            .step_by(stride)
            .map(|r| (self.rows[r * n + cx], self.rows[r * n + cy]))
            .collect()
    }

    /// Columns `ELEMENT.wheel[i].SUFFIX`, as (label, column).
    fn wheel_columns(&self, suffix: &str) -> Vec<(String, usize)> {
        let mut out = Vec::new();
        for e in &self.elements {
            let prefix = format!("{e}.wheel[");
            for (i, n) in self.names.iter().enumerate() {
                if n.starts_with(&prefix) && n.ends_with(suffix) {
                    out.push((n.clone(), i));
                }
            }
        }
        out
    }

    fn draw_all(&mut self) -> Result<(), String> {
        if self.times.is_empty() {
            return Ok(());
        }
        ensure_font()?;
        std::fs::create_dir_all(&self.dir).map_err(|e| format!("{}: {e}", self.dir.display()))?;
        let mut charts: Vec<Chart> = Vec::new();
        // trajectories
        let mut series = Vec::new();
        for e in &self.elements {
            if let (Some(cx), Some(cy)) = (
                self.column(&format!("{e}.x")),
                self.column(&format!("{e}.y")),
            ) {
                series.push((e.clone(), self.xy(cx, cy)));
            }
        }
        charts.push(Chart::new(
            "trajectories",
            "Trajectories (centres of mass)",
            "x [m]",
            "y [m]",
            series,
            true,
        ));
        let time_series = |names: Vec<(String, usize)>| -> Vec<(String, Vec<(f64, f64)>)> {
            names
                .into_iter()
                .map(|(n, c)| (n, self.series(c)))
                .collect()
        };
        // world coordinates of the centres against time, one chart per axis
        for (coord, file, title, y_label) in [
            ("x", "com_x", "Centres of mass: X (world)", "X [m]"),
            ("y", "com_y", "Centres of mass: Y (world)", "Y [m]"),
            ("z", "com_z", "Centres of mass: Z (world)", "Z [m]"),
        ] {
            let cols: Vec<(String, usize)> = self
                .elements
                .iter()
                .filter_map(|e| {
                    self.column(&format!("{e}.{coord}"))
                        .map(|c| (format!("{e}.{coord}"), c))
                })
                .collect();
            // at least 1 m: a straight run's flat Y shows as a line at 0
            charts.push(
                Chart::new(file, title, "t [s]", y_label, time_series(cols), false)
                    .with_min_y_span(1.0),
            );
        }
        let speeds: Vec<(String, usize)> = self
            .elements
            .iter()
            .filter_map(|e| self.column(&format!("{e}.speed")).map(|c| (e.clone(), c)))
            .collect();
        charts.push(Chart::new(
            "speeds",
            "Forward speed",
            "t [s]",
            "speed [m/s]",
            time_series(speeds),
            false,
        ));
        charts.push(Chart::new(
            "wheel_speeds",
            "Wheel speeds",
            "t [s]",
            "omega [rad/s]",
            time_series(self.wheel_columns("].omega")),
            false,
        ));
        let defl: Vec<(String, usize)> = self.wheel_columns("].deflection");
        let defl: Vec<(String, Vec<(f64, f64)>)> = defl
            .into_iter()
            .map(|(n, c)| {
                (
                    n,
                    self.series(c)
                        .into_iter()
                        .map(|(t, v)| (t, v * 1e3))
                        .collect(),
                )
            })
            .collect();
        charts.push(Chart::new(
            "tire_deflections",
            "Tyre deflections",
            "t [s]",
            "deflection [mm]",
            defl,
            false,
        ));
        let mut radii = self.wheel_columns("].r_dyn");
        radii.extend(self.wheel_columns("].hub_height"));
        charts.push(Chart::new(
            "wheel_radii",
            "Wheel radii: rolling radius r_dyn, hub height (seed 000's dynamic radius)",
            "t [s]",
            "radius [m]",
            time_series(radii),
            false,
        ));
        let mut forces = Vec::new();
        for h in &self.hinges {
            for q in ["Fx", "Fy", "Fz"] {
                if let Some(c) = self.column(&format!("{h}.{q}")) {
                    let s = self
                        .series(c)
                        .into_iter()
                        .map(|(t, v)| (t, v / 1e3))
                        .collect();
                    forces.push((format!("{h}.{q}"), s));
                }
            }
        }
        charts.push(Chart::new(
            "hinge_forces",
            "Hinge forces on the 'from' port (world frame)",
            "t [s]",
            "force [kN]",
            forces,
            false,
        ));
        for chart in charts {
            if chart.series.is_empty() {
                continue;
            }
            let ext = match self.format {
                PlotFormat::Svg => "svg",
                PlotFormat::Png => "png",
            };
            let path = self.dir.join(format!("{}.{ext}", chart.file));
            let size = (1000, 640);
            let r = match self.format {
                PlotFormat::Svg => chart.draw(SVGBackend::new(&path, size).into_drawing_area()),
                PlotFormat::Png => chart.draw(BitMapBackend::new(&path, size).into_drawing_area()),
            };
            r.map_err(|e| format!("{}: {e}", path.display()))?;
            self.written.push(path);
        }
        Ok(())
    }
}

struct Chart {
    file: &'static str,
    title: &'static str,
    x_label: &'static str,
    y_label: &'static str,
    series: Vec<(String, Vec<(f64, f64)>)>,
    equal_axes: bool,
    /// Smallest span of the y axis (a flat series is drawn inside it
    /// instead of magnifying its rounding noise).
    min_y_span: f64,
}

impl Chart {
    fn new(
        file: &'static str,
        title: &'static str,
        x_label: &'static str,
        y_label: &'static str,
        series: Vec<(String, Vec<(f64, f64)>)>,
        equal_axes: bool,
    ) -> Self {
        Chart {
            file,
            title,
            x_label,
            y_label,
            series,
            equal_axes,
            min_y_span: 0.0,
        }
    }

    fn with_min_y_span(mut self, span: f64) -> Self {
        self.min_y_span = span;
        self
    }

    fn ranges(&self) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
        let mut x = (f64::INFINITY, f64::NEG_INFINITY);
        let mut y = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, pts) in &self.series {
            for &(a, b) in pts {
                if a.is_finite() && b.is_finite() {
                    x = (x.0.min(a), x.1.max(a));
                    y = (y.0.min(b), y.1.max(b));
                }
            }
        }
        if !x.0.is_finite() {
            x = (0.0, 1.0);
            y = (0.0, 1.0);
        }
        if y.1 - y.0 < self.min_y_span {
            let c = (y.0 + y.1) / 2.0;
            y = (c - self.min_y_span / 2.0, c + self.min_y_span / 2.0);
        }
        let pad = |(lo, hi): (f64, f64)| {
            let span = (hi - lo).max(1e-9 * hi.abs().max(1.0)).max(1e-6);
            (lo - 0.05 * span, hi + 0.05 * span)
        };
        let (mut x, mut y) = (pad(x), pad(y));
        if self.equal_axes {
            // same metres per pixel on both axes (plot area about 1.6:1)
            let (w, h) = (x.1 - x.0, y.1 - y.0);
            if w / 1.6 > h {
                let c = (y.0 + y.1) / 2.0;
                y = (c - w / 3.2, c + w / 3.2);
            } else {
                let c = (x.0 + x.1) / 2.0;
                x = (c - h * 0.8, c + h * 0.8);
            }
        }
        (x.0..x.1, y.0..y.1)
    }

    /// The corner of the plot area where the legend hides the fewest points
    /// (upper right when there is a tie).
    fn legend_corner(
        &self,
        xr: &std::ops::Range<f64>,
        yr: &std::ops::Range<f64>,
    ) -> SeriesLabelPosition {
        // the legend box: about 30 % of the width, one line per series of
        // about 3.5 % of the height
        let w = 0.30;
        let h = (0.035 * self.series.len() as f64 + 0.03).min(0.9);
        let corners = [
            (SeriesLabelPosition::UpperRight, 1.0 - w, 1.0 - h),
            (SeriesLabelPosition::UpperLeft, 0.0, 1.0 - h),
            (SeriesLabelPosition::LowerRight, 1.0 - w, 0.0),
            (SeriesLabelPosition::LowerLeft, 0.0, 0.0),
        ];
        let (sx, sy) = (xr.end - xr.start, yr.end - yr.start);
        let mut counts = [0usize; 4];
        for (_, pts) in &self.series {
            for &(a, b) in pts {
                let (u, v) = ((a - xr.start) / sx, (b - yr.start) / sy);
                for (k, &(_, u0, v0)) in corners.iter().enumerate() {
                    if (u0..=u0 + w).contains(&u) && (v0..=v0 + h).contains(&v) {
                        counts[k] += 1;
                    }
                }
            }
        }
        let best = (0..4).min_by_key(|&k| counts[k]).unwrap_or(0);
        corners[best].0.clone()
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (xr, yr) = self.ranges();
        let corner = self.legend_corner(&xr, &yr);
        let mut chart = framed_chart(
            &root,
            self.title,
            24,
            (xr, yr),
            (self.x_label, self.y_label),
        )?;
        for (i, (name, pts)) in self.series.iter().enumerate() {
            labelled_line(&mut chart, i, name, pts)?;
        }
        draw_legend(&mut chart, corner)?;
        root.present().map_err(e)?;
        Ok(())
    }
}

/// The chart type of every plot: f64 against f64.
pub type XyChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart on `area` in the frame every plot shares: a sans-serif caption
/// of `caption_size`, the same margin and label areas, and the mesh with
/// the axis titles `x_desc`, `y_desc` drawn.
pub fn framed_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    caption_size: u32,
    (x, y): (Range<f64>, Range<f64>),
    (x_desc, y_desc): (&str, &str),
) -> Result<XyChart<'a, DB>, String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", caption_size))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()
        .map_err(e)?;
    Ok(chart)
}

/// Series `i` as a line (its finite points) in the palette's i-th colour,
/// with `name` in the legend; returns the colour.
pub fn labelled_line<'a, DB: DrawingBackend + 'a>(
    chart: &mut XyChart<'a, DB>,
    i: usize,
    name: &str,
    pts: &[(f64, f64)],
) -> Result<RGBAColor, String>
where
    DB::ErrorType: 'static,
{
    let color = Palette99::pick(i).to_rgba();
    chart
        .draw_series(LineSeries::new(
            pts.iter()
                .copied()
                .filter(|(a, b)| a.is_finite() && b.is_finite()),
            color.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?
        .label(name)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    Ok(color)
}

/// The legend of the labelled series, boxed, at `position`.
pub fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut XyChart<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(|e| e.to_string())
}

/// Register a TrueType font as plotters' "sans-serif", once per process:
/// `$MASTER_PLOT_FONT`, then common system fonts. Every plot (run plots,
/// the frequency response's Bode plot) calls this before drawing text.
pub fn ensure_font() -> Result<(), String> {
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        let mut candidates: Vec<PathBuf> = Vec::new();
        if let Some(p) = std::env::var_os("MASTER_PLOT_FONT") {
            candidates.push(PathBuf::from(p));
        }
        for p in [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
            "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
            "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
            "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
            "/Library/Fonts/Arial.ttf",
            "C:\\Windows\\Fonts\\arial.ttf",
        ] {
            candidates.push(PathBuf::from(p));
        }
        for p in &candidates {
            if let Ok(bytes) = std::fs::read(p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return Ok(());
                }
            }
        }
        Err(
            "plots need a TrueType font for their labels: set MASTER_PLOT_FONT=/path/to/font.ttf \
             (on Debian: apt-get install fonts-dejavu-core)"
                .to_string(),
        )
    })
    .clone()
}

impl Observer for PlotObserver {
    fn start(&mut self, names: &[String]) -> io::Result<()> {
        self.names = names.to_vec();
        Ok(())
    }

    fn expect_rows(&mut self, rows: u64) {
        let rows = usize::try_from(rows).unwrap_or(0).min(1 << 22);
        self.times.reserve(rows);
        self.rows.reserve(rows * self.names.len());
    }

    fn sample(&mut self, t: f64, row: &[f64]) -> io::Result<()> {
        self.times.push(t);
        self.rows.extend_from_slice(&row[..self.names.len()]);
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        self.draw_all().map_err(io::Error::other)
    }
}
