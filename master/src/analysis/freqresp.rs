//! Frequency response: amplitude (AFR) and phase (PFR) of an output against
//! a harmonically driven input, one run per frequency, in parallel.
//!
//! For each angular frequency w (rad/s) the input gets
//! `offset + A sin(w (t - t_start))` (the offset is the value of the
//! constant signal the layout had on that input, else 0), the run lasts
//! `settle + periods * 2 pi / w` with `settle = max(settle_s,
//! settle_periods * 2 pi / w)`, and over the last `periods` whole periods
//! both recorded input and output are fitted by least squares with
//!
//! ```text
//! y(t) = a sin(w t) + b cos(w t) + c + d (t - t_mid)
//! ```
//!
//! The drift term `d` takes the heading's linear trend (a heading that
//! integrates yaw rate has a free integrator: a small mean yaw rate left by
//! the start transient makes the heading drift; seed 001 notes the two zero
//! roots). `AFR = |Y| / |U|`, `PFR = arg Y - arg U` (degrees), with
//! `|Y| = hypot(a, b)`, `arg Y = atan2(b, a)` (so `y = |Y| sin(w t + arg Y)`).
//! Fitting the recorded input as well (instead of trusting the formula)
//! keeps the zero-order hold of the input at the macro step in the
//! measurement. Phases are unwrapped along each curve, starting from the
//! lowest frequency in (-180, 180].

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use super::bode::{Bode, UnityPlot};
use super::cases::{Case, Combine, SetAxis, ValuesError, cases, format_value, parse_values};
use super::fit::{HarmonicFit, fit_harmonic, unity_crossing, unwrap_radians, wrap_degrees};
use super::runs::{CaseHost, RunPlan, resolve_cases, run_plans};
use super::{AnalysisError, create_dir, write_csv};
use crate::import::FmuSet;
use crate::layout::{Every, Layout, Shape, SignalSpec, VarRef, glob_match};
use crate::observe::PlotFormat;
use crate::observe::chart::render;

/// A `--freq` list that cannot be used.
#[derive(Debug, Clone, thiserror::Error)]
pub enum FreqError {
    #[error("--freq {text}: {source}")]
    Values {
        text: String,
        #[source]
        source: ValuesError,
    },
    #[error("--freq {text}: '{value}' is not a number")]
    NotANumber { text: String, value: String },
    #[error("--freq {text}: frequencies must be positive")]
    NotPositive { text: String },
}

/// Frequencies: `START:STOP:STEP` (inclusive) or `W1,W2,...`, in rad/s
/// (s^-1, as seed 001 writes them); a suffix `Hz` on the whole list means
/// cycles per second (converted: w = 2 pi f), `rad/s` is accepted.
pub fn parse_frequencies(text: &str) -> Result<Vec<f64>, FreqError> {
    let t = text.trim();
    let (body, factor) = if let Some(b) = t.strip_suffix("Hz").or_else(|| t.strip_suffix("hz")) {
        (b.trim(), 2.0 * PI)
    } else if let Some(b) = t.strip_suffix("rad/s") {
        (b.trim(), 1.0)
    } else {
        (t, 1.0)
    };
    let text = text.to_string();
    let values = parse_values(body).map_err(|source| FreqError::Values {
        text: text.clone(),
        source,
    })?;
    let mut out = Vec::with_capacity(values.len());
    for value in values {
        let Ok(w) = value.parse::<f64>() else {
            return Err(FreqError::NotANumber { text, value });
        };
        if !w.is_finite() || w <= 0.0 {
            return Err(FreqError::NotPositive { text });
        }
        out.push(w * factor);
    }
    Ok(out)
}

/// Options of [`frequency_response`].
#[derive(Debug, Clone)]
pub struct FreqOptions {
    /// The driven input, `element.variable`.
    pub input: VarRef,
    /// The measured output (any recordable variable).
    pub output: VarRef,
    /// Angular frequencies, rad/s.
    pub omegas: Vec<f64>,
    /// Amplitude of the input, in the input's unit.
    pub amplitude: f64,
    /// Shortest settling time before the fitted window, s.
    pub settle: f64,
    /// Settle at least this many periods.
    pub settle_periods: f64,
    /// Whole periods fitted.
    pub periods: u32,
    /// Parameter sets (one curve per case).
    pub axes: Vec<SetAxis>,
    pub combine: Combine,
    /// Threads (`None`: one per core).
    pub jobs: Option<usize>,
    /// Folder for `freqresp.csv`, `afr_unity.csv`, the Bode plot and
    /// (with `runs_csv`) `runs/`; `None`: write nothing.
    pub out: Option<PathBuf>,
    pub runs_csv: bool,
    /// Image format of the Bode plot; `None`: no plot.
    pub plot: Option<PlotFormat>,
    pub progress: bool,
    /// Where the runs run (this process, or each in a child process).
    pub host: CaseHost,
}

impl FreqOptions {
    pub fn new(input: VarRef, output: VarRef, omegas: Vec<f64>, amplitude: f64) -> Self {
        FreqOptions {
            input,
            output,
            omegas,
            amplitude,
            settle: 30.0,
            settle_periods: 1.0,
            periods: 2,
            axes: Vec::new(),
            combine: Combine::Product,
            jobs: None,
            out: None,
            runs_csv: false,
            plot: Some(PlotFormat::Svg),
            progress: false,
            host: CaseHost::default(),
        }
    }

    /// Settling time at `omega`, s.
    pub fn settle_time(&self, omega: f64) -> f64 {
        self.settle.max(self.settle_periods * 2.0 * PI / omega)
    }
}

/// One frequency of one curve.
#[derive(Debug, Clone, PartialEq)]
pub struct FreqPoint {
    /// rad/s
    pub omega: f64,
    pub afr: f64,
    /// degrees, unwrapped along the curve
    pub pfr_deg: f64,
    pub input: Option<HarmonicFit>,
    pub output: Option<HarmonicFit>,
    /// Simulated time of the run, s.
    pub duration: f64,
    /// Wall time of the run, s.
    pub wall: f64,
    /// Why there is no result (run failed, fit impossible).
    pub error: Option<String>,
}

/// The response for one parameter set.
#[derive(Debug, Clone)]
pub struct FreqCurve {
    /// (target, value) per axis.
    pub sets: Vec<(String, String)>,
    pub points: Vec<FreqPoint>,
    /// Lowest frequency where AFR crosses 1 (linear interpolation), rad/s.
    pub omega_unity: Option<f64>,
}

impl FreqCurve {
    /// `a.b=1 c.d=2` (or `response` without sets).
    pub fn label(&self) -> String {
        if self.sets.is_empty() {
            return "response".into();
        }
        self.sets
            .iter()
            .map(|(t, v)| format!("{t}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The result of [`frequency_response`].
#[derive(Debug, Clone)]
pub struct FreqReport {
    pub input: String,
    pub output: String,
    pub set_names: Vec<String>,
    pub curves: Vec<FreqCurve>,
    /// Files written.
    pub written: Vec<PathBuf>,
}

/// Replace whatever signal drives `input` by the harmonic one.
fn drive(layout: &mut Layout, input: &VarRef, amplitude: f64, omega: f64) {
    let mut offset = 0.0;
    let mut line = layout.run.line.unwrap_or(0);
    layout.signals.retain(|s| {
        if &s.to == input {
            if let Shape::Constant { value } = s.shape {
                offset = value;
            }
            line = s.line;
            false
        } else {
            true
        }
    });
    layout.signals.push(SignalSpec {
        to: input.clone(),
        shape: Shape::Sine {
            amplitude,
            frequency: omega / (2.0 * PI),
            phase: 0.0,
            offset,
            t0: layout.run.start,
        },
        unit: None,
        booleans: Vec::new(),
        line,
    });
}

/// Run the frequency response of `layout` for every case of `opts.axes`.
pub fn frequency_response(
    layout: &Layout,
    opts: &FreqOptions,
    fmus: &mut FmuSet,
) -> Result<FreqReport, AnalysisError> {
    if opts.omegas.is_empty() {
        return Err(AnalysisError::NoFrequencies);
    }
    if opts.amplitude.is_nan() || opts.amplitude <= 0.0 || opts.periods == 0 {
        return Err(AnalysisError::Excitation);
    }
    let param_cases = cases(&opts.axes, opts.combine)?;
    // one run per (case, frequency), case-major
    let mut runs: Vec<(usize, f64)> = Vec::new();
    for (k, _) in param_cases.iter().enumerate() {
        for &w in &opts.omegas {
            runs.push((k, w));
        }
    }
    let run_cases: Vec<Case> = runs
        .iter()
        .enumerate()
        .map(|(i, (k, _))| Case {
            index: i,
            sets: param_cases[*k].sets.clone(),
        })
        .collect();
    let input_name = opts.input.to_string();
    let output_name = opts.output.to_string();
    let keep = vec![input_name.clone(), output_name.clone()];
    let runs_csv = opts.runs_csv;
    // the runs' CSVs also keep the poses, where the FMUs have them (a
    // pattern that matches nothing would be an error of the layout)
    let names: Vec<String> = layout
        .elements
        .iter()
        .filter_map(|e| Some((e.name.clone(), fmus.open(&e.fmu).ok()?)))
        .flat_map(|(element, fmu)| {
            fmu.model_description()
                .model_variables
                .variables
                .iter()
                .map(|v| format!("{element}.{}", v.name))
                .collect::<Vec<_>>()
        })
        .collect();
    let poses: Vec<String> = ["*.x", "*.y", "*.yaw", "*.speed"]
        .into_iter()
        .filter(|p| names.iter().any(|n| glob_match(p, n)))
        .map(String::from)
        .collect();
    let adjust = |l: &mut Layout, c: &Case| {
        let w = runs[c.index].1;
        let period = 2.0 * PI / w;
        drive(l, &opts.input, opts.amplitude, w);
        // on the macro-step grid (an FMU refuses a step past its stop time)
        let h = l.run.step;
        let n = ((opts.settle_time(w) + f64::from(opts.periods) * period) / h - 1e-9).ceil();
        l.run.stop = l.run.start + n * h;
        // at least 200 samples a period
        let dt = (l.run.record.every.decimation(h) as f64 * h).min(period / 200.0);
        l.run.record.every = Every::Interval(((dt / h).floor().max(1.0)) * h);
        let mut patterns = keep.clone();
        if runs_csv {
            patterns.extend(poses.iter().cloned());
            if let Some(p) = &l.run.record.patterns {
                patterns.extend(p.iter().cloned());
            }
            patterns.dedup();
        }
        l.run.record.patterns = Some(patterns);
    };
    let resolved = resolve_cases(fmus, layout, &run_cases, &adjust)?;
    // an angle output (rad) is unwrapped before fitting
    let output_is_angle = resolved.first().is_some_and(|r| {
        r.variable(&opts.output.element, &opts.output.variable)
            .is_some_and(|(_, v)| v.unit() == Some("rad"))
    });
    let runs_dir = opts.out.as_ref().map(|d| d.join("runs"));
    if let Some(d) = &opts.out {
        create_dir(d)?;
    }
    if runs_csv && let Some(d) = &runs_dir {
        create_dir(d)?;
    }
    let plans: Vec<RunPlan> = resolved
        .into_iter()
        .enumerate()
        .map(|(i, r)| RunPlan {
            resolved: r,
            csv: runs_dir.as_ref().filter(|_| runs_csv).map(|d| {
                d.join(format!(
                    "case{:02}_w{}.csv",
                    runs[i].0,
                    format_value(runs[i].1)
                ))
            }),
            keep: keep.clone(),
        })
        .collect();
    let outcomes = run_plans(&plans, fmus, opts.jobs, opts.progress, &opts.host)?;

    let mut curves: Vec<FreqCurve> = param_cases
        .iter()
        .map(|c| FreqCurve {
            sets: c
                .sets
                .iter()
                .map(|(t, v)| (t.to_string(), v.clone()))
                .collect(),
            points: Vec::new(),
            omega_unity: None,
        })
        .collect();
    for ((k, w), o) in runs.iter().zip(&outcomes) {
        let period = 2.0 * PI / w;
        let duration = o.summary.as_ref().map_or(0.0, |s| s.simulated());
        let mut point = FreqPoint {
            omega: *w,
            afr: f64::NAN,
            pfr_deg: f64::NAN,
            input: None,
            output: None,
            duration,
            wall: o.wall,
            error: o.error.clone(),
        };
        if point.error.is_none() && o.series.len() == 2 {
            let t_end = o.times.last().copied().unwrap_or(0.0);
            let from = t_end - f64::from(opts.periods) * period - 1e-9;
            let first = o.times.partition_point(|&t| t < from);
            let t = &o.times[first..];
            let u = &o.series[0][first..];
            let mut y = o.series[1][first..].to_vec();
            if output_is_angle {
                unwrap_radians(&mut y);
            }
            match (fit_harmonic(t, u, *w), fit_harmonic(t, &y, *w)) {
                (Some(fu), Some(fy)) if fu.amplitude() > 0.0 => {
                    point.afr = fy.amplitude() / fu.amplitude();
                    point.pfr_deg = wrap_degrees((fy.phase() - fu.phase()).to_degrees());
                    point.input = Some(fu);
                    point.output = Some(fy);
                }
                _ => point.error = Some("the fit failed (too few samples?)".into()),
            }
        }
        curves[*k].points.push(point);
    }
    for c in &mut curves {
        // unwrap the phase along increasing frequency
        c.points.sort_by(|a, b| a.omega.total_cmp(&b.omega));
        let mut prev: Option<f64> = None;
        for p in &mut c.points {
            if !p.pfr_deg.is_finite() {
                continue;
            }
            if let Some(q) = prev {
                p.pfr_deg += 360.0 * ((q - p.pfr_deg) / 360.0).round();
            }
            prev = Some(p.pfr_deg);
        }
        let pts: Vec<(f64, f64)> = c.points.iter().map(|p| (p.omega, p.afr)).collect();
        c.omega_unity = unity_crossing(&pts);
    }
    let mut report = FreqReport {
        input: input_name,
        output: output_name,
        set_names: opts.axes.iter().map(SetAxis::name).collect(),
        curves,
        written: Vec::new(),
    };
    if let Some(dir) = &opts.out {
        let path = dir.join("freqresp.csv");
        write_points(&report, &path)?;
        report.written.push(path);
        let path = dir.join("afr_unity.csv");
        write_unity(&report, &path)?;
        report.written.push(path);
        if let Some(format) = opts.plot {
            let ext = format.extension();
            let path = dir.join(format!("bode.{ext}"));
            render(&Bode(&report), &path, format, (1000, 900))?;
            report.written.push(path);
            if let Some(plot) = UnityPlot::of(&report) {
                let path = dir.join(format!("afr_unity.{ext}"));
                render(&plot, &path, format, (1000, 640))?;
                report.written.push(path);
            }
        }
    }
    Ok(report)
}

fn write_points(r: &FreqReport, path: &Path) -> Result<(), AnalysisError> {
    let mut header: Vec<String> = r.set_names.clone();
    header.extend(
        [
            "omega_rad_s",
            "freq_hz",
            "AFR",
            "PFR_deg",
            "input_amplitude",
            "output_amplitude",
            "output_offset",
            "output_drift_per_s",
            "output_fit_rms",
            "simulated_s",
            "wall_s",
            "status",
        ]
        .map(String::from),
    );
    let mut records = vec![header];
    for c in &r.curves {
        for p in &c.points {
            let mut f: Vec<String> = c.sets.iter().map(|(_, v)| v.clone()).collect();
            let opt = |x: Option<f64>| x.map_or_else(|| "NaN".to_string(), format_value);
            f.push(format_value(p.omega));
            f.push(format_value(p.omega / (2.0 * PI)));
            f.push(format_value(p.afr));
            f.push(format_value(p.pfr_deg));
            f.push(opt(p.input.map(|x| x.amplitude())));
            f.push(opt(p.output.map(|x| x.amplitude())));
            f.push(opt(p.output.map(|x| x.offset)));
            f.push(opt(p.output.map(|x| x.drift)));
            f.push(opt(p.output.map(|x| x.rms_residual)));
            f.push(format_value(p.duration));
            f.push(format!("{:.3}", p.wall));
            f.push(p.error.clone().unwrap_or_else(|| "ok".into()));
            records.push(f);
        }
    }
    write_csv(path, records)
}

fn write_unity(r: &FreqReport, path: &Path) -> Result<(), AnalysisError> {
    let mut header: Vec<String> = r.set_names.clone();
    header.push("omega_afr1_rad_s".into());
    let rows = r.curves.iter().map(|c| {
        let mut f: Vec<String> = c.sets.iter().map(|(_, v)| v.clone()).collect();
        f.push(c.omega_unity.map_or_else(|| "none".into(), format_value));
        f
    });
    write_csv(path, std::iter::once(header).chain(rows))
}
