//! The model's frequency response: seed 001's transfer function (18)-(21)
//! of the tractor's heading beta1 to the steering angle alpha, its AFR, PFR
//! and the frequency w0 where AFR = 1, written in the columns of the
//! master's `freqresp.csv` so the analytic and the simulated curves overlay.
//!
//! With p = j w every term of the model is a second derivative or none
//! (no velocity terms: the paper neglects dissipation), so the system
//! matrix `K - w^2 M` is real and so is W(j w): its phase is 0 or -180 deg.

use std::f64::consts::PI;
use std::io::Write;
use std::path::Path;

use crate::linear::{BETA1, LinearModel};
use crate::params::PaperParams;
use nalgebra::Matrix5;

/// W(j w) = beta1 / alpha at angular frequency `omega` (rad/s): the
/// solution of (K - w^2 M) Q = b. `None` at a natural frequency (the
/// undamped system's response is unbounded there).
pub fn transfer(model: &LinearModel, omega: f64) -> Option<f64> {
    let a = model.stiffness - model.mass * (omega * omega);
    let q = a.lu().solve(&model.steer)?;
    q[BETA1].is_finite().then_some(q[BETA1])
}

/// The same W(j w) as the paper writes it, eq. (18)-(20): the ratio of
/// the determinant D_alpha (the column of beta1 replaced by the steering
/// column) to the principal determinant D (Cramer's rule).
pub fn transfer_by_determinants(model: &LinearModel, omega: f64) -> Option<f64> {
    let d: Matrix5<f64> = model.stiffness - model.mass * (omega * omega);
    let mut d_alpha = d;
    d_alpha.set_column(BETA1, &model.steer);
    let den = d.determinant();
    (den != 0.0).then(|| d_alpha.determinant() / den)
}

/// Amplitude-frequency response |W(j w)|.
pub fn afr(model: &LinearModel, omega: f64) -> Option<f64> {
    transfer(model, omega).map(f64::abs)
}

/// Phase-frequency response, deg: -180 where W is negative (the response
/// opposes the input, the paper's lag of -180 deg), 0 where it is positive.
pub fn pfr_deg(w: f64) -> f64 {
    if w < 0.0 { -180.0 } else { 0.0 }
}

/// The lowest frequency in `[lo, hi]` where AFR = 1, found by scanning in
/// `steps` intervals and bisecting the first crossing to 1e-12 rad/s.
pub fn omega_unity(model: &LinearModel, lo: f64, hi: f64, steps: usize) -> Option<f64> {
    let g = |w: f64| afr(model, w).map(|a| a - 1.0);
    let dw = (hi - lo) / steps as f64;
    let mut w0 = lo;
    let mut g0 = g(w0)?;
    for i in 1..=steps {
        let w1 = lo + dw * i as f64;
        let g1 = g(w1)?;
        if g0 == 0.0 {
            return Some(w0);
        }
        if g0 * g1 < 0.0 {
            let (mut a, mut b, mut ga) = (w0, w1, g0);
            while b - a > 1e-12 {
                let mid = 0.5 * (a + b);
                let gm = g(mid)?;
                if gm * ga > 0.0 {
                    a = mid;
                    ga = gm;
                } else {
                    b = mid;
                }
            }
            return Some(0.5 * (a + b));
        }
        (w0, g0) = (w1, g1);
    }
    None
}

/// One analytic curve: a parameter set (name, value as written) and its model.
#[derive(Debug, Clone)]
pub struct Curve {
    pub sets: Vec<(String, String)>,
    pub params: PaperParams,
}

/// Headers of the master's `freqresp.csv` after the set columns.
pub const FREQRESP_COLUMNS: [&str; 12] = [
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
];

/// Write `freqresp.csv` and `afr_unity.csv` into `dir` for the curves, in
/// the master's format: the analytic response of a unit input amplitude
/// (output amplitude = AFR, no offset, drift or fit residual, no simulated
/// time), status `analytic`, or `natural frequency` where W is unbounded.
/// w0 is the first crossing of AFR = 1 between the lowest and the highest
/// frequency, solved exactly rather than interpolated.
pub fn write_csv(dir: &Path, curves: &[Curve], omegas: &[f64]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let set_names: Vec<String> = curves
        .first()
        .map(|c| c.sets.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    let mut points = csv_writer(&dir.join("freqresp.csv"))?;
    let header: Vec<&str> = set_names
        .iter()
        .map(String::as_str)
        .chain(FREQRESP_COLUMNS)
        .collect();
    writeln!(points, "{}", header.join(","))?;
    let mut unity = csv_writer(&dir.join("afr_unity.csv"))?;
    let unity_header: Vec<&str> = set_names
        .iter()
        .map(String::as_str)
        .chain(["omega_afr1_rad_s"])
        .collect();
    writeln!(unity, "{}", unity_header.join(","))?;
    let (lo, hi) = omegas
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &w| (a.min(w), b.max(w)));
    for c in curves {
        let model = LinearModel::new(&c.params);
        let sets: Vec<&str> = c.sets.iter().map(|(_, v)| v.as_str()).collect();
        for &w in omegas {
            let mut row: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            row.push(w.to_string());
            row.push((w / (2.0 * PI)).to_string());
            match transfer(&model, w) {
                Some(t) => {
                    let a = t.abs();
                    row.extend(
                        [a, pfr_deg(t), 1.0, a, 0.0, 0.0, 0.0, 0.0, 0.0].map(|v| v.to_string()),
                    );
                    row.push("analytic".into());
                }
                None => {
                    row.extend(["NaN"; 9].map(String::from));
                    row.push("natural frequency".into());
                }
            }
            writeln!(points, "{}", row.join(","))?;
        }
        let mut row: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        row.push(
            omega_unity(&model, lo, hi, 2000).map_or_else(|| "none".into(), |w| w.to_string()),
        );
        writeln!(unity, "{}", row.join(","))?;
    }
    points.flush()?;
    unity.flush()
}

fn csv_writer(path: &Path) -> std::io::Result<std::io::BufWriter<std::fs::File>> {
    std::fs::File::create(path)
        .map(std::io::BufWriter::new)
        .map_err(|e| std::io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}
