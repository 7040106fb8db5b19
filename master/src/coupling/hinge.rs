//! The hinge law: the wrench a hinge applies, from both ports' kinematics.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::layout::HingeKind;

/// A port's kinematics, world frame, as the port outputs give it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PortState {
    pub p: [f64; 3],
    pub v: [f64; 3],
    /// `qw qx qy qz`, body orientation (identity when the port has none).
    pub q: [f64; 4],
    pub w: [f64; 3],
}

impl Default for PortState {
    fn default() -> Self {
        PortState {
            p: [0.0; 3],
            v: [0.0; 3],
            q: [1.0, 0.0, 0.0, 0.0],
            w: [0.0; 3],
        }
    }
}

impl PortState {
    /// From a port's 13 outputs `x y z vx vy vz qw qx qy qz wx wy wz`
    /// (only the first 6 when `rot` is false).
    pub fn from_slice(s: &[f64], rot: bool) -> PortState {
        let mut st = PortState {
            p: [s[0], s[1], s[2]],
            v: [s[3], s[4], s[5]],
            ..PortState::default()
        };
        if rot {
            st.q = [s[6], s[7], s[8], s[9]];
            st.w = [s[10], s[11], s[12]];
        }
        st
    }

    /// The port `dt` later at its current velocities (first order): where
    /// Gauss-Seidel expects a side that has not stepped yet when the other
    /// side already has.
    pub fn predicted(&self, dt: f64) -> PortState {
        let mut st = *self;
        for i in 0..3 {
            st.p[i] += self.v[i] * dt;
        }
        // q' = q + (dt / 2) w (x) q, w in the world frame, renormalised
        let [qw, qx, qy, qz] = self.q;
        let [wx, wy, wz] = self.w.map(|w| 0.5 * dt * w);
        let q = [
            qw - wx * qx - wy * qy - wz * qz,
            qx + wx * qw + wy * qz - wz * qy,
            qy - wx * qz + wy * qw + wz * qx,
            qz + wx * qy - wy * qx + wz * qw,
        ];
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        st.q = q.map(|x| x / n);
        st
    }
}

/// A hinge's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HingeLaw {
    pub kind: HingeKind,
    /// N/m, N s/m
    pub k: f64,
    pub c: f64,
    /// N m/rad, N m s/rad (rigid mounts)
    pub k_rot: f64,
    pub c_rot: f64,
}

/// The wrench on the `from` port (the `to` port gets its negative) and the
/// gap between the ports.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HingeWrench {
    pub f: [f64; 3],
    pub m: [f64; 3],
    /// The gap squared, m^2: a step compares it and takes no square root
    /// (a wait of some 20 cycles on each hinge's path); [`Self::gap`] when
    /// the gap itself is read.
    pub gap_sq: f64,
}

impl HingeWrench {
    /// The gap between the ports, m.
    pub fn gap(&self) -> f64 {
        self.gap_sq.sqrt()
    }
}

/// The rotation vector (axis times angle, shortest way) of `q_to * q_from^-1`.
pub fn relative_rotation(q_from: [f64; 4], q_to: [f64; 4]) -> Vector3<f64> {
    let a = UnitQuaternion::from_quaternion(Quaternion::new(
        q_from[0], q_from[1], q_from[2], q_from[3],
    ));
    let b = UnitQuaternion::from_quaternion(Quaternion::new(q_to[0], q_to[1], q_to[2], q_to[3]));
    (b * a.inverse()).scaled_axis()
}

/// Heading (yaw, Z-Y-X convention) of a `qw qx qy qz` orientation.
pub fn yaw_of(q: [f64; 4]) -> f64 {
    let [w, x, y, z] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

impl HingeLaw {
    /// The port outputs the law reads: `x y z vx vy vz`, and for a rigid
    /// mount `qw qx qy qz wx wy wz` after them.
    pub fn port_len(&self) -> usize {
        if self.kind == HingeKind::Rigid { 13 } else { 6 }
    }

    /// `F = k (p_to - p_from) + c (v_to - v_from)` on the `from` port; a
    /// rigid mount adds `M = k_rot theta + c_rot (w_to - w_from)`, `theta`
    /// the rotation vector of `q_to q_from^-1`. The `to` port gets `-F`, `-M`.
    pub fn wrench(&self, from: &PortState, to: &PortState) -> HingeWrench {
        let dp = Vector3::from(to.p) - Vector3::from(from.p);
        let dv = Vector3::from(to.v) - Vector3::from(from.v);
        let f = dp * self.k + dv * self.c;
        let m = match self.kind {
            HingeKind::Ball => Vector3::zeros(),
            HingeKind::Rigid => {
                let theta = relative_rotation(from.q, to.q);
                let dw = Vector3::from(to.w) - Vector3::from(from.w);
                theta * self.k_rot + dw * self.c_rot
            }
        };
        HingeWrench {
            f: f.into(),
            m: m.into(),
            gap_sq: dp.norm_squared(),
        }
    }
}

impl HingeLaw {
    /// [`HingeLaw::wrench`] of a ball hinge, from the ports' first 6
    /// outputs (`x y z vx vy vz`) as they are: the same arithmetic in the
    /// same order, so the same bits, without building the port states
    /// (every Jacobi step, every ball hinge).
    #[inline]
    pub fn ball_wrench(&self, from: &[f64], to: &[f64]) -> HingeWrench {
        let (from, to) = (&from[..6], &to[..6]);
        let dp = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        let dv = [to[3] - from[3], to[4] - from[4], to[5] - from[5]];
        HingeWrench {
            f: [
                dp[0] * self.k + dv[0] * self.c,
                dp[1] * self.k + dv[1] * self.c,
                dp[2] * self.k + dv[2] * self.c,
            ],
            m: [0.0; 3],
            gap_sq: dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn spring_pulls_the_ports_together() {
        let law = HingeLaw {
            kind: HingeKind::Rigid,
            k: 100.0,
            c: 10.0,
            k_rot: 50.0,
            c_rot: 5.0,
        };
        let from = PortState::default();
        let half = 0.1_f64 / 2.0;
        let to = PortState {
            p: [0.01, 0.0, -0.02],
            v: [0.0, 0.5, 0.0],
            q: [half.cos(), 0.0, 0.0, half.sin()], // 0.1 rad about z
            w: [0.0, 0.0, 1.0],
        };
        let w = law.wrench(&from, &to);
        assert_relative_eq!(w.f[0], 1.0);
        assert_relative_eq!(w.f[1], 5.0);
        assert_relative_eq!(w.f[2], -2.0);
        assert_relative_eq!(w.m[2], 50.0 * 0.1 + 5.0, epsilon = 1e-12);
        assert_relative_eq!(w.gap(), (0.01f64.powi(2) + 0.02f64.powi(2)).sqrt());
        assert_relative_eq!(yaw_of(to.q), 0.1, epsilon = 1e-12);
    }

    /// The fast path of ball hinges gives the bits of the general law
    /// (results must not change with it): compared exactly on ports
    /// spread over 12 orders of magnitude.
    #[test]
    fn ball_wrench_is_the_general_law_bit_for_bit() {
        let law = HingeLaw {
            kind: HingeKind::Ball,
            k: 1e7,
            c: 2e5,
            k_rot: 0.0,
            c_rot: 0.0,
        };
        let mut x = 0.1234567_f64;
        let mut next = || {
            // a fixed sequence of awkward values (logistic map)
            x = 3.99 * x * (1.0 - x);
            (x - 0.5) * 10f64.powi((x * 12.0) as i32 - 6)
        };
        for _ in 0..1000 {
            let a: Vec<f64> = (0..13).map(|_| next()).collect();
            let b: Vec<f64> = (0..13).map(|_| next()).collect();
            let general = law.wrench(
                &PortState::from_slice(&a, false),
                &PortState::from_slice(&b, false),
            );
            let fast = law.ball_wrench(&a, &b);
            assert_eq!(general.f.map(f64::to_bits), fast.f.map(f64::to_bits));
            assert_eq!(general.m.map(f64::to_bits), fast.m.map(f64::to_bits));
            assert_eq!(general.gap_sq.to_bits(), fast.gap_sq.to_bits());
        }
    }

    #[test]
    fn rotation_takes_the_short_way() {
        let half = 0.1_f64 / 2.0;
        let q = [half.cos(), half.sin(), 0.0, 0.0];
        let neg = [-q[0], -q[1], -q[2], -q[3]]; // same rotation
        let r = relative_rotation([1.0, 0.0, 0.0, 0.0], neg);
        assert_relative_eq!(r[0], 0.1, epsilon = 1e-12);
    }
}
