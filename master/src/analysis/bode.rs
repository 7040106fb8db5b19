//! The frequency response's plots: the Bode-style AFR / PFR chart and the
//! AFR = 1 frequency against a swept parameter.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::freqresp::{FreqPoint, FreqReport};
use crate::observe::chart::{DrawError, Drawing, draw_legend, framed_chart, labelled_line};

/// The Bode-style plot: AFR (top) and PFR (bottom) against w, linear axes
/// as in seed 001's figures, with the ideal AFR = 1.
pub struct Bode<'a>(pub &'a FreqReport);

impl Drawing for Bode<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), DrawError>
    where
        DB::ErrorType: 'static,
    {
        let r = self.0;
        root.fill(&WHITE)?;
        let panels = root.split_evenly((2, 1));
        let w_range = {
            let ws = r
                .curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.omega));
            let (lo, hi) = ws.fold((f64::INFINITY, 0.0f64), |(a, b), w| (a.min(w), b.max(w)));
            let span = (hi - lo).max(1e-6);
            (lo - 0.02 * span)..(hi + 0.02 * span)
        };
        let pick = |f: fn(&FreqPoint) -> f64| -> Vec<(String, Vec<(f64, f64)>)> {
            r.curves
                .iter()
                .map(|c| {
                    (
                        c.label(),
                        c.points
                            .iter()
                            .map(|p| (p.omega, f(p)))
                            .filter(|(_, v)| v.is_finite())
                            .collect(),
                    )
                })
                .collect()
        };
        let afr = pick(|p| p.afr);
        let pfr = pick(|p| p.pfr_deg);
        let y_range = |s: &[(String, Vec<(f64, f64)>)], extra: &[f64]| {
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            for v in s
                .iter()
                .flat_map(|(_, p)| p.iter().map(|q| q.1))
                .chain(extra.iter().copied())
            {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            if !lo.is_finite() {
                return 0.0..1.0;
            }
            let span = (hi - lo).max(1e-6);
            (lo - 0.05 * span)..(hi + 0.05 * span)
        };
        let panels_spec = [
            (
                format!("AFR: amplitude of {} / amplitude of {}", r.output, r.input),
                "AFR [-]",
                afr,
                y_range(&pick(|p| p.afr), &[0.0, 1.0]),
                true,
            ),
            (
                format!("PFR: phase of {} against {}", r.output, r.input),
                "PFR [deg]",
                pfr,
                y_range(&pick(|p| p.pfr_deg), &[]),
                false,
            ),
        ];
        for (area, (title, ylabel, series, yr, ideal)) in panels.iter().zip(panels_spec) {
            let mut chart = framed_chart(
                area,
                &title,
                22,
                (w_range.clone(), yr),
                ("w [rad/s]", ylabel),
            )?;
            for (i, (name, pts)) in series.iter().enumerate() {
                let color = labelled_line(&mut chart, i, name, pts)?;
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
            }
            if ideal {
                chart
                    .draw_series(LineSeries::new(
                        [(w_range.start, 1.0), (w_range.end, 1.0)],
                        BLACK.stroke_width(1),
                    ))?
                    .label("ideal (AFR = 1)")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        root.present()?;
        Ok(())
    }
}

/// With one numeric `--set` axis and at least two curves crossing AFR = 1:
/// the crossing frequency against the set value (seed 001's Fig. 4).
pub struct UnityPlot {
    name: String,
    pts: Vec<(f64, f64)>,
}

impl UnityPlot {
    /// The plot of `r`, if it has one axis and two crossings.
    pub fn of(r: &FreqReport) -> Option<UnityPlot> {
        if r.set_names.len() != 1 {
            return None;
        }
        let pts: Vec<(f64, f64)> = r
            .curves
            .iter()
            .filter_map(|c| Some((c.sets.first()?.1.parse::<f64>().ok()?, c.omega_unity?)))
            .collect();
        (pts.len() >= 2).then(|| UnityPlot {
            name: r.set_names[0].clone(),
            pts,
        })
    }
}

impl Drawing for UnityPlot {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), DrawError>
    where
        DB::ErrorType: 'static,
    {
        let (pts, name) = (&self.pts, self.name.as_str());
        root.fill(&WHITE)?;
        let span = |v: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
            let pad = 0.1 * (hi - lo).max(1e-3 * hi.abs().max(1e-6));
            (lo - pad)..(hi + pad)
        };
        let xr = span(&mut pts.iter().map(|p| p.0));
        let yr = span(&mut pts.iter().map(|p| p.1));
        let mut chart = framed_chart(
            &root,
            "Frequency at which AFR = 1 (steering input matched by the heading)",
            22,
            (xr, yr),
            (name, "w0 [rad/s]"),
        )?;
        let color = Palette99::pick(0).to_rgba();
        chart.draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))?;
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
        root.present()?;
        Ok(())
    }
}
