//! The integrator inside doStep: classical fixed-step RK4.
//!
//! Why RK4: the stiffest modes left in an element are the tire modes (radial
//! bounce ~12 rad/s, tread transients ~100 rad/s) once the slip is modelled
//! with relaxation lengths; RK4's stability limit h*|lambda| < 2.78 leaves a
//! margin of ~25 at h = 1 ms, and its 4th-order error keeps a 1 ms step far
//! below the differences we test for. The allocation-free stages suit a
//! doStep that runs 10^5 times per study.

use nalgebra::SVector;

/// One RK4 step of dy/dt = f(y) (the systems here are autonomous over a step:
/// inputs are held, as co-simulation does).
pub fn rk4_step<const N: usize>(
    y: &SVector<f64, N>,
    h: f64,
    mut f: impl FnMut(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    // Each combination in one pass over the entries, the arithmetic and
    // its order those of the vector expressions `y + k1 * (0.5 * h)` and
    // `y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)` (which make a
    // pass and a temporary per operation)
    let point = |k: &SVector<f64, N>, a: f64| SVector::from_fn(|i, _| y[i] + k[i] * a);
    let k1 = f(y);
    let k2 = f(&point(&k1, 0.5 * h));
    let k3 = f(&point(&k2, 0.5 * h));
    let k4 = f(&point(&k3, h));
    let w = h / 6.0;
    SVector::from_fn(|i, _| y[i] + (k1[i] + k2[i] * 2.0 + k3[i] * 2.0 + k4[i]) * w)
}

/// Number of equal substeps of at most `max_step` that make up `h`.
pub fn substeps(h: f64, max_step: f64) -> usize {
    // (what the rounding below gives for these, without `ceil`: the
    // usual step is max_step itself)
    if h <= max_step {
        return 1;
    }
    ((h / max_step) - 1e-9).ceil().max(1.0) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn harmonic_oscillator_converges_at_fourth_order() {
        // x'' = -x from (1, 0): exact x(t) = cos t. Halving h must cut the error ~16x.
        let err = |h: f64| {
            let n = (2.0 / h).round() as usize;
            let mut y = Vector2::new(1.0, 0.0);
            for _ in 0..n {
                y = rk4_step(&y, h, |y| Vector2::new(y[1], -y[0]));
            }
            (y[0] - 2.0f64.cos()).abs()
        };
        let ratio = err(0.1) / err(0.05);
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn substeps_cover_the_step() {
        assert_eq!(substeps(1e-3, 1e-3), 1);
        assert_eq!(substeps(0.01, 1e-3), 10);
        assert_eq!(substeps(0.0105, 1e-3), 11);
    }
}
