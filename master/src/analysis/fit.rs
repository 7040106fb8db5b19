//! Least-squares fits for the frequency response: the harmonic fit of a
//! signal over whole periods, phase wrapping and unwrapping, and the
//! frequency where the amplitude ratio crosses 1.

use nalgebra::{Matrix4, Vector4};
use std::f64::consts::PI;

/// A least-squares fit `y = sin * sin(w t) + cos * cos(w t) + offset +
/// drift * (t - t_mid)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicFit {
    pub omega: f64,
    pub sin: f64,
    pub cos: f64,
    pub offset: f64,
    /// Slope of the linear trend, units per s.
    pub drift: f64,
    /// Centre of the fitted window, s.
    pub t_mid: f64,
    /// RMS of the residual.
    pub rms_residual: f64,
}

impl HarmonicFit {
    /// Amplitude of the harmonic part.
    pub fn amplitude(&self) -> f64 {
        self.sin.hypot(self.cos)
    }

    /// Phase (rad) in `y = amplitude sin(w t + phase)`.
    pub fn phase(&self) -> f64 {
        self.cos.atan2(self.sin)
    }
}

/// Fit `y(t)` at angular frequency `omega` (rad/s). `None` with fewer than
/// 5 samples or a singular system (a window far shorter than a period).
pub fn fit_harmonic(t: &[f64], y: &[f64], omega: f64) -> Option<HarmonicFit> {
    let n = t.len().min(y.len());
    if n < 5 || omega.is_nan() || omega <= 0.0 {
        return None;
    }
    let t_mid = 0.5 * (t[0] + t[n - 1]);
    let basis = |ti: f64| {
        let (s, c) = (omega * ti).sin_cos();
        Vector4::new(s, c, 1.0, ti - t_mid)
    };
    let mut m = Matrix4::<f64>::zeros();
    let mut r = Vector4::<f64>::zeros();
    for (&ti, &yi) in t.iter().zip(y).take(n) {
        let b = basis(ti);
        m += b * b.transpose();
        r += b * yi;
    }
    let x = m.cholesky()?.solve(&r);
    if x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let ss: f64 = t
        .iter()
        .zip(y)
        .take(n)
        .map(|(&ti, &yi)| (yi - basis(ti).dot(&x)).powi(2))
        .sum();
    Some(HarmonicFit {
        omega,
        sin: x[0],
        cos: x[1],
        offset: x[2],
        drift: x[3],
        t_mid,
        rms_residual: (ss / n as f64).sqrt(),
    })
}

/// Wrap an angle in degrees into (-180, 180].
pub fn wrap_degrees(a: f64) -> f64 {
    let w = a - 360.0 * ((a + 180.0) / 360.0).floor();
    if w <= -180.0 { w + 360.0 } else { w }
}

/// Unwrap an angle series (rad) that jumps by more than pi between samples.
pub fn unwrap_radians(y: &mut [f64]) {
    let mut shift = 0.0;
    for i in 1..y.len() {
        let raw = y[i];
        let prev = y[i - 1];
        let mut v = raw + shift;
        while v - prev > PI {
            shift -= 2.0 * PI;
            v -= 2.0 * PI;
        }
        while v - prev < -PI {
            shift += 2.0 * PI;
            v += 2.0 * PI;
        }
        y[i] = v;
    }
}

/// First crossing of AFR = 1 along increasing frequency, interpolated
/// linearly between the two points around it.
pub fn unity_crossing(points: &[(f64, f64)]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(w, a)| w.is_finite() && a.is_finite())
        .collect();
    for p in pts.windows(2) {
        let ((w0, a0), (w1, a1)) = (p[0], p[1]);
        if a0 == 1.0 {
            return Some(w0);
        }
        if (a0 - 1.0) * (a1 - 1.0) < 0.0 {
            return Some(w0 + (1.0 - a0) * (w1 - w0) / (a1 - a0));
        }
    }
    match pts.last() {
        Some(&(w, 1.0)) => Some(w),
        _ => None,
    }
}
