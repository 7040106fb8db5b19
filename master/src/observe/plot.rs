//! Plots of a run (`master run --plot DIR`): trajectories (x-y) of all
//! elements, their centres' world coordinates X, Y, Z against time, speeds,
//! wheel speeds, tyre deflections, wheel radii (rolling radius and hub height) and hinge forces, as
//! SVG (or PNG) files in DIR.
//!
//! Labels need a TrueType font: the first of `$MASTER_PLOT_FONT` and a few
//! common system fonts (DejaVu Sans, Liberation Sans, ...) is used.

use std::io;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    DrawError, Drawing, PlotError, PlotFormat, draw_legend, framed_chart, labelled_line, render,
};
use super::{FileError, Observer};
use crate::resolved::{Column, HingeQuantity, Resolved};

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
    use fmi2_schema::{Causality, VarType};
    let mut out = Vec::new();
    for (i, e) in resolved.elements.iter().enumerate() {
        for v in &e.md.model_variables.variables {
            if v.causality != Causality::Output || v.var_type() != Some(VarType::Real) {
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
                out.extend(Column::of_variable(i, &e.name, v));
            }
        }
    }
    for (k, h) in resolved.hinges.iter().enumerate() {
        for q in [HingeQuantity::Fx, HingeQuantity::Fy, HingeQuantity::Fz] {
            out.push(Column::of_hinge(k, &h.spec, q));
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

    /// A column against time, its values converted by `unit`.
    fn scaled(&self, col: usize, unit: fn(f64) -> f64) -> Vec<(f64, f64)> {
        let mut s = self.series(col);
        for p in &mut s {
            p.1 = unit(p.1);
        }
        s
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

    fn draw_all(&mut self) -> Result<(), PlotError> {
        if self.times.is_empty() {
            return Ok(());
        }
        FileError::at(&self.dir, std::fs::create_dir_all(&self.dir))?;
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
        charts.push(Chart {
            x_label: "x [m]",
            equal_axes: true,
            ..Chart::time(
                "trajectories",
                "Trajectories (centres of mass)",
                "y [m]",
                series,
            )
        });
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
            charts.push(Chart {
                min_y_span: 1.0,
                ..Chart::time(file, title, y_label, time_series(cols))
            });
        }
        let speeds: Vec<(String, usize)> = self
            .elements
            .iter()
            .filter_map(|e| self.column(&format!("{e}.speed")).map(|c| (e.clone(), c)))
            .collect();
        charts.push(Chart::time(
            "speeds",
            "Forward speed",
            "speed [m/s]",
            time_series(speeds),
        ));
        let same: fn(f64) -> f64 = |v| v;
        let charts_per_wheel: [WheelChart; 3] = [
            (
                "wheel_speeds",
                "Wheel speeds",
                "omega [rad/s]",
                &["].omega"],
                same,
            ),
            (
                "tire_deflections",
                "Tyre deflections",
                "deflection [mm]",
                &["].deflection"],
                |v| v * 1e3,
            ),
            (
                "wheel_radii",
                "Wheel radii: rolling radius r_dyn, hub height (seed 000's dynamic radius)",
                "radius [m]",
                &["].r_dyn", "].hub_height"],
                same,
            ),
        ];
        for (file, title, y_label, suffixes, unit) in charts_per_wheel {
            let series = suffixes
                .iter()
                .flat_map(|suffix| self.wheel_columns(suffix))
                .map(|(n, c)| (n, self.scaled(c, unit)))
                .collect();
            charts.push(Chart::time(file, title, y_label, series));
        }
        let mut forces = Vec::new();
        for h in &self.hinges {
            for q in ["Fx", "Fy", "Fz"] {
                if let Some(c) = self.column(&format!("{h}.{q}")) {
                    forces.push((format!("{h}.{q}"), self.scaled(c, |v| v / 1e3)));
                }
            }
        }
        charts.push(Chart::time(
            "hinge_forces",
            "Hinge forces on the 'from' port (world frame)",
            "force [kN]",
            forces,
        ));
        for chart in charts {
            if chart.series.is_empty() {
                continue;
            }
            let path = self
                .dir
                .join(format!("{}.{}", chart.file, self.format.extension()));
            render(&chart, &path, self.format, (1000, 640))?;
            self.written.push(path);
        }
        Ok(())
    }
}

/// A chart of every wheel: file, title, y label, the column suffixes it
/// draws, the unit conversion of their values.
type WheelChart = (
    &'static str,
    &'static str,
    &'static str,
    &'static [&'static str],
    fn(f64) -> f64,
);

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
    /// Series against time, into `file`.svg (or .png).
    fn time(
        file: &'static str,
        title: &'static str,
        y_label: &'static str,
        series: Vec<(String, Vec<(f64, f64)>)>,
    ) -> Self {
        Chart {
            file,
            title,
            x_label: "t [s]",
            y_label,
            series,
            equal_axes: false,
            min_y_span: 0.0,
        }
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
}

impl Drawing for Chart {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), DrawError>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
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
        root.present()?;
        Ok(())
    }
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
