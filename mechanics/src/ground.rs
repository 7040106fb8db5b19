//! The field surface under the wheels.

use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Ground: height z = 0 plus an optional micro-profile, soil strength and
/// rolling resistance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ground {
    /// Rolling resistance coefficient f (0.10 firm ... 0.16 loose soil, seed 001).
    pub rolling_resistance: f64,
    /// Cone index CI of the soil, Pa (ASAE D497: ~1.8 MPa firm, ~0.7 MPa tilled).
    pub cone_index: f64,
    /// Amplitude of the field micro-profile, m (0 = flat).
    pub profile_amplitude: f64,
    /// Wavelength of the micro-profile along X, m.
    pub profile_wavelength: f64,
}

impl Default for Ground {
    fn default() -> Self {
        Ground {
            rolling_resistance: 0.10,
            cone_index: 1.0e6,
            profile_amplitude: 0.0,
            profile_wavelength: 5.0,
        }
    }
}

impl Ground {
    /// Height of the surface and its slope (dz/dx, dz/dy) at (x, y).
    ///
    /// The micro-profile is two crossing sine waves, so the left and right
    /// wheels see different heights and the body rolls as well as pitches.
    pub fn height(&self, x: f64, y: f64) -> (f64, f64, f64) {
        if self.profile_amplitude == 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let k = TAU / self.profile_wavelength;
        let a = 0.5 * self.profile_amplitude;
        let (p1, p2) = (k * x, 0.71 * k * x + 1.3 * k * y);
        let z = a * (p1.sin() + p2.sin());
        let dzdx = a * (k * p1.cos() + 0.71 * k * p2.cos());
        let dzdy = a * 1.3 * k * p2.cos();
        (z, dzdx, dzdy)
    }

    /// [`Ground::height`] at N points (zeros without a profile, with no
    /// call per point).
    #[inline]
    pub fn heights<const N: usize>(
        &self,
        x: &[f64; N],
        y: &[f64; N],
    ) -> ([f64; N], [f64; N], [f64; N]) {
        let mut out = ([0.0; N], [0.0; N], [0.0; N]);
        if self.profile_amplitude != 0.0 {
            for i in 0..N {
                (out.0[i], out.1[i], out.2[i]) = self.height(x[i], y[i]);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_by_default_and_profile_slope_matches_finite_difference() {
        assert_eq!(Ground::default().height(3.0, 1.0), (0.0, 0.0, 0.0));
        let g = Ground {
            profile_amplitude: 0.05,
            ..Ground::default()
        };
        let (x, y, e) = (1.3, -0.4, 1e-6);
        let (_, dx, dy) = g.height(x, y);
        let fd_x = (g.height(x + e, y).0 - g.height(x - e, y).0) / (2.0 * e);
        let fd_y = (g.height(x, y + e).0 - g.height(x, y - e).0) / (2.0 * e);
        assert!((dx - fd_x).abs() < 1e-8 && (dy - fd_y).abs() < 1e-8);
    }
}
