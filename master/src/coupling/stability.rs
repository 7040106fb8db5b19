//! Stability limit of the explicit (zero-order-hold) hinge coupling.
//!
//! # Derivation
//!
//! Take two free bodies of masses `m1`, `m2` joined by a hinge of stiffness
//! `k` and damping `c`. The master computes the hinge force from both ports'
//! states at the communication point `t_n` and holds it over the macro step
//! `[t_n, t_n + h]`; each body integrates its own motion (here: exactly)
//! under that constant force. Equal and opposite forces act on the two
//! bodies, so the relative coordinate `x = p2 - p1`, `v = x'` obeys, with the
//! reduced mass `mu = m1 m2 / (m1 + m2)`,
//!
//! ```text
//! mu x'' = -(k x_n + c v_n)        on [t_n, t_n + h]
//! ```
//!
//! With `w^2 = k / mu` and `2 z w = c / mu`, one macro step maps
//! `(x_n, v_n)` to
//!
//! ```text
//! x_{n+1} = (1 - w^2 h^2 / 2) x_n + (h - z w h^2) v_n
//! v_{n+1} = -w^2 h x_n            + (1 - 2 z w h) v_n
//! ```
//!
//! whose characteristic polynomial is `L^2 - T L + D` with
//! `T = 2 - w^2 h^2 / 2 - 2 z w h` and `D = 1 - 2 z w h + w^2 h^2 / 2`.
//! Both roots lie inside the unit circle (Jury's conditions) iff
//!
//! - `1 - T + D = w^2 h^2 > 0`: always;
//! - `1 + T + D = 4 (1 - z w h) > 0`, i.e. **`h < 2 mu / c`** (too much
//!   damping for the step: the held damper force overshoots);
//! - `D < 1`, i.e. `w^2 h / 2 < 2 z w`, i.e. **`h < 2 c / k`** (too little
//!   damping: the held spring force pumps energy in each step).
//!
//! So the macro step must satisfy `h < h_max = min(2 c / k, 2 mu / c)`, and
//! a window of damping `k h / 2 < c < 2 mu / h` exists only while
//! `h < 2 sqrt(mu / k) = 2 / w`. An undamped hinge (`c = 0`) is unstable at
//! every step size (`D = 1 + w^2 h^2 / 2 > 1`). A rigid mount's rotational
//! spring obeys the same law with `k_rot`, `c_rot` and the reduced moment of
//! inertia (the master takes the smallest principal moment of each body,
//! `Jxx Jyy Jzz`). The limit does not depend on whether the bodies are integrated
//! in one macro step or in many internal sub-steps, as long as the force is
//! held.
//!
//! # How it is used
//!
//! The port of a real body sits away from its centre of mass: a force `F`
//! at the port (body-frame offset `r`) accelerates the port by
//! `W F = (I/m + [r]x^T J^-1 [r]x) F` (translation plus the rotation the
//! moment `r x F` causes, `J = diag(Jxx, Jyy, Jzz)`), so the mass the
//! hinge sees depends on the direction and is far below the body mass
//! across a long drawbar: a light cart's tongue 4.6 m ahead of its centre
//! weighs some 700 kg sideways, not its 4.9 t. The relative motion of the
//! two ports obeys the derivation above with `W_a + W_b` in place of
//! `1 / mu`; its stiffest mode, the largest eigenvalue `lambda`, gives the
//! **effective reduced mass `mu = 1 / lambda`** that [`assess`] uses
//! (the body mass alone when an element's inertia or port position is not
//! known).
//!
//! [`assess`] refuses `h >= h_max` and warns for `h > h_max / 2` (the
//! bodies' own integrators and tyres are not the exact free flight assumed
//! above). Checked on every shipped layout (tests/layouts.rs): each runs
//! its whole stop time at the largest step without a warning, and twice
//! that step is refused. When an element's mass is unknown (no Real
//! `mass` / `total_mass` / `m` variable), only `h < 2 c / k` is checked.

use nalgebra::{Matrix3, Vector3};

use crate::layout::{HingeKind, HingeSpec};
use crate::resolved::StepLimit;

/// The outcome for one hinge.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    Stable,
    /// Within a factor 2 of the limit: run, with a warning.
    Marginal(String),
    /// Beyond the limit: refuse.
    Unstable(String),
}

/// `h_max = min(2 c / k, 2 mu / c)` (`mu` unknown: `2 c / k`). Zero when
/// `c = 0`: no step is stable.
pub fn step_limit(k: f64, c: f64, mu: Option<f64>) -> f64 {
    if c <= 0.0 {
        return 0.0;
    }
    let spring = if k > 0.0 { 2.0 * c / k } else { f64::INFINITY };
    let damper = mu.map_or(f64::INFINITY, |mu| 2.0 * mu / c);
    spring.min(damper)
}

/// The amplification factor (spectral radius) of one macro step of the
/// explicitly coupled pair, from the derivation above: below 1 is stable.
pub fn spectral_radius(k: f64, c: f64, mu: f64, h: f64) -> f64 {
    let w2 = k / mu;
    let zw2 = c / mu; // 2 z w
    let t = 2.0 - w2 * h * h / 2.0 - zw2 * h;
    let d = 1.0 - zw2 * h + w2 * h * h / 2.0;
    let disc = t * t - 4.0 * d;
    if disc < 0.0 {
        d.abs().sqrt()
    } else {
        let s = disc.sqrt();
        ((t + s) / 2.0).abs().max(((t - s) / 2.0).abs())
    }
}

fn reduced((a, b): (Option<f64>, Option<f64>)) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if a > 0.0 && b > 0.0 => Some(a * b / (a + b)),
        _ => None,
    }
}

/// One end of a hinge as the estimate sees it: the body's mass, its
/// principal moments of inertia and the port's offset from its centre of
/// mass (body frame), as far as known.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PortBody {
    pub mass: Option<f64>,
    /// `Jxx Jyy Jzz`, kg m^2.
    pub inertia: Option<[f64; 3]>,
    /// m
    pub offset: Option<[f64; 3]>,
}

impl PortBody {
    /// `W`: the port's acceleration per unit force (kg^-1), or `None`
    /// without a mass.
    fn mobility(&self) -> Option<Matrix3<f64>> {
        let m = self.mass.filter(|m| *m > 0.0)?;
        let mut w = Matrix3::identity() / m;
        if let (Some(j), Some(r)) = (self.inertia, self.offset)
            && j.iter().all(|j| *j > 0.0)
        {
            let rx = Vector3::from(r).cross_matrix();
            let j_inv = Matrix3::from_diagonal(&Vector3::new(1.0 / j[0], 1.0 / j[1], 1.0 / j[2]));
            w += rx.transpose() * j_inv * rx;
        }
        Some(w)
    }
}

/// The effective reduced mass of the relative motion of two ports, in its
/// stiffest direction: `1 / lambda_max(W_a + W_b)` (see the module
/// documentation); `None` when a mass is unknown.
pub fn effective_reduced_mass(a: &PortBody, b: &PortBody) -> Option<f64> {
    let w = a.mobility()? + b.mobility()?;
    let lambda = w.symmetric_eigenvalues().max();
    (lambda > 0.0).then(|| 1.0 / lambda)
}

/// Assess a hinge for macro step `h`, its two ends `bodies`.
pub fn assess(spec: &HingeSpec, h: f64, bodies: (&PortBody, &PortBody)) -> (StepLimit, Verdict) {
    let mu = effective_reduced_mass(bodies.0, bodies.1);
    let smallest = |b: &PortBody| {
        b.inertia
            .map(|j| j.iter().copied().fold(f64::INFINITY, f64::min))
    };
    let j_red = reduced((smallest(bodies.0), smallest(bodies.1)));
    let h_max = step_limit(spec.stiffness, spec.damping, mu);
    let h_max_rot = (spec.kind == HingeKind::Rigid)
        .then(|| step_limit(spec.rot_stiffness, spec.rot_damping, j_red));
    let mut verdict = Verdict::Stable;
    let mut judge = |limit: f64, what: &str, law: &str| {
        if h >= limit {
            verdict = Verdict::Unstable(format!(
                "macro step {h} s is beyond the explicit-coupling stability limit of the {what} \
                 ({law} = {limit:.3e} s); lower the step or change stiffness/damping so that \
                 k h / 2 < c < 2 mu / h"
            ));
        } else if h > 0.5 * limit && !matches!(verdict, Verdict::Unstable(_)) {
            verdict = Verdict::Marginal(format!(
                "macro step {h} s is within a factor 2 of the explicit-coupling stability limit \
                 of the {what} ({law} = {limit:.3e} s)"
            ));
        }
    };
    let law = if mu.is_some() {
        "min(2c/k, 2mu/c), mu the effective reduced mass at the ports"
    } else {
        "2c/k, masses unknown"
    };
    judge(h_max, "hinge spring-damper", law);
    if let Some(r) = h_max_rot {
        let law = if j_red.is_some() {
            "min(2c_rot/k_rot, 2J/c_rot)"
        } else {
            "2c_rot/k_rot, inertias unknown"
        };
        judge(r, "rotational spring-damper", law);
    }
    let limit = StepLimit {
        hinge: spec.name.clone(),
        step: h,
        reduced_mass: mu,
        h_max,
        h_max_rot,
    };
    (limit, verdict)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limit_matches_the_spectral_radius() {
        let (k, mu) = (1.0e7, 6000.0);
        for c in [2.0e3, 2.0e4, 2.0e5, 2.0e6] {
            let h_max = step_limit(k, c, Some(mu));
            assert!(spectral_radius(k, c, mu, 0.98 * h_max) < 1.0, "c={c}");
            assert!(spectral_radius(k, c, mu, 1.02 * h_max) > 1.0, "c={c}");
        }
        assert_eq!(step_limit(k, 0.0, Some(mu)), 0.0);
        assert!(spectral_radius(k, 0.0, mu, 1e-4) > 1.0);
    }

    #[test]
    fn the_effective_mass_counts_lever_arms() {
        // a port at the centre of mass: the body mass, in every direction
        let centred = PortBody {
            mass: Some(1000.0),
            inertia: Some([500.0, 800.0, 900.0]),
            offset: Some([0.0, 0.0, 0.0]),
        };
        let mu = effective_reduced_mass(&centred, &centred).unwrap();
        assert!((mu - 500.0).abs() < 1e-9, "{mu}");
        // a thin rod's end, pushed sideways: 1/m + r^2/J with J = m L^2/12
        // and r = L/2 gives 1/m + 3/m = 4/m, a quarter of the mass
        let rod = PortBody {
            mass: Some(12.0),
            inertia: Some([1e9, 1e9, 12.0 * 4.0 / 12.0]),
            offset: Some([1.0, 0.0, 0.0]),
        };
        let ground = PortBody {
            mass: Some(1e30),
            ..PortBody::default()
        };
        let m = effective_reduced_mass(&rod, &ground).unwrap();
        assert!((m - 3.0).abs() < 1e-9, "{m}");
        // without inertia or offset: the body mass
        let plain = PortBody {
            mass: Some(12.0),
            ..PortBody::default()
        };
        assert!((effective_reduced_mass(&plain, &ground).unwrap() - 12.0).abs() < 1e-9);
        assert_eq!(effective_reduced_mass(&PortBody::default(), &ground), None);
    }
}
