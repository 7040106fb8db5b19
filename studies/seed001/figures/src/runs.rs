//! Producing and reading the results of a study: the analytic model writes
//! its `freqresp.csv` in-process; the layouts run through the `master
//! freqresp` command, exactly as a user runs them.

use std::path::{Path, PathBuf};
use std::process::Command;

use fmu_seed001::response::{Curve, write_csv};
use master::analysis::parse_frequencies;

use crate::studies::{Source, Study, fmt};

/// One frequency of a result curve.
#[derive(Debug, Clone, Copy)]
pub struct Point {
    pub omega: f64,
    pub afr: f64,
    pub pfr: f64,
    /// RMS of the fit residual over the output amplitude (0 for the model).
    pub fit: f64,
    pub ok: bool,
}

/// The curve of one parameter value of a study, from one source.
#[derive(Debug, Clone, Default)]
pub struct Curve1 {
    pub points: Vec<Point>,
    /// The frequency where AFR = 1, rad/s.
    pub w0: Option<f64>,
}

impl Curve1 {
    /// AFR at `omega` (a point within 1e-9 rad/s of it).
    pub fn afr_at(&self, omega: f64) -> Option<f64> {
        self.at(omega).map(|p| p.afr)
    }

    pub fn at(&self, omega: f64) -> Option<&Point> {
        self.points
            .iter()
            .find(|p| (p.omega - omega).abs() < 1e-9 && p.ok)
    }

    /// The largest relative fit residual.
    pub fn worst_fit(&self) -> f64 {
        self.points.iter().map(|p| p.fit).fold(0.0, f64::max)
    }
}

/// Results folder of a study and source.
pub fn dir(results: &Path, study: &Study, source: Source) -> PathBuf {
    results.join(study.name).join(source.dir())
}

/// Produce the results of `study` from `source` into its folder.
pub fn run(
    root: &Path,
    master: &Path,
    results: &Path,
    study: &Study,
    source: Source,
) -> Result<(), String> {
    let Some(freq) = study.freq(source) else {
        return Ok(());
    };
    let out = dir(results, study, source);
    match source {
        Source::Model | Source::ModelAxle => {
            let omegas = parse_frequencies(freq).map_err(|e| e.to_string())?;
            let curves: Vec<Curve> = study
                .values
                .iter()
                .map(|&v| Curve {
                    sets: vec![(study.axis.symbol().to_string(), fmt(v))],
                    params: study.axis.model_params(v, source == Source::ModelAxle),
                })
                .collect();
            write_csv(&out, &curves, &omegas).map_err(|e| format!("{}: {e}", out.display()))
        }
        _ => {
            let layout = source.layout().expect("a layout source");
            let (input, output, amplitude) = source.channels();
            let mut cmd = Command::new(master);
            cmd.current_dir(root)
                .args(["freqresp", layout, "--quiet", "--zip"])
                .args(["--input", input, "--output", output])
                .args(["--freq", freq, "--amplitude", &amplitude.to_string()])
                .arg("--out")
                .arg(&out);
            for (name, values) in study.axis.sets(source, &study.values) {
                cmd.arg("--set").arg(format!("{name}={}", values.join(",")));
            }
            eprintln!("+ {cmd:?}");
            let status = cmd
                .status()
                .map_err(|e| format!("{}: {e}", master.display()))?;
            if status.success() {
                Ok(())
            } else {
                Err(format!("{cmd:?} failed ({status})"))
            }
        }
    }
}

/// Read a study's results from `source`: one curve per value, in the
/// study's order (the master writes the cases of `--zip` in that order).
pub fn read(results: &Path, study: &Study, source: Source) -> Result<Vec<Curve1>, String> {
    let d = dir(results, study, source);
    let points = d.join("freqresp.csv");
    let mut rdr =
        csv::Reader::from_path(&points).map_err(|e| format!("{}: {e}", points.display()))?;
    let header = rdr.headers().map_err(|e| e.to_string())?.clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("{}: no column {name}", points.display()))
    };
    let (c_omega, c_afr, c_pfr) = (col("omega_rad_s")?, col("AFR")?, col("PFR_deg")?);
    let (c_amp, c_rms, c_status) = (
        col("output_amplitude")?,
        col("output_fit_rms")?,
        col("status")?,
    );
    let n_sets = c_omega;
    let mut keys: Vec<Vec<String>> = Vec::new();
    let mut curves: Vec<Curve1> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| format!("{}: {e}", points.display()))?;
        let key: Vec<String> = (0..n_sets).map(|i| rec[i].to_string()).collect();
        let k = match keys.iter().position(|k| *k == key) {
            Some(k) => k,
            None => {
                keys.push(key);
                curves.push(Curve1::default());
                curves.len() - 1
            }
        };
        let num = |i: usize| rec[i].parse::<f64>().unwrap_or(f64::NAN);
        let amp = num(c_amp);
        curves[k].points.push(Point {
            omega: num(c_omega),
            afr: num(c_afr),
            pfr: num(c_pfr),
            fit: if amp > 0.0 { num(c_rms) / amp } else { 0.0 },
            ok: matches!(&rec[c_status], "ok" | "analytic"),
        });
    }
    let unity = d.join("afr_unity.csv");
    let mut rdr =
        csv::Reader::from_path(&unity).map_err(|e| format!("{}: {e}", unity.display()))?;
    for (curve, rec) in curves.iter_mut().zip(rdr.records()) {
        let rec = rec.map_err(|e| format!("{}: {e}", unity.display()))?;
        curve.w0 = rec.iter().next_back().and_then(|v| v.parse().ok());
    }
    if curves.len() != study.values.len() {
        return Err(format!(
            "{}: {} curves for {} values",
            points.display(),
            curves.len(),
            study.values.len()
        ));
    }
    Ok(curves)
}
