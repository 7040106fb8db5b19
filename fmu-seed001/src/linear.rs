//! Seed 001's linear plane-parallel model: its equations (15) as matrices.
//!
//! Coordinates `q = (y1, beta1, beta2, beta3, beta4)`: the lateral position
//! of the tractor's centre of mass and the angles of the tractor (1), the
//! fertiliser distributor (2), the trailing arm (3) and the grain drill (4)
//! to the x axis. Equations (15), rows 2 to 6 (the first row, in x1, is
//! static and gives the tractor's thrust, B1 = 0), read
//!
//! ```text
//! sum_j A_ij q''_j  +  sum_k A_i(k+5) beta_k  =  B_i ,   j = 1..5, k = 1..4
//! ```
//!
//! i.e. `M q'' + K q = b alpha + P F_delta`: `M` holds A_i1...A_i5, `K` holds
//! A_i6...A_i9 in the columns of beta1...beta4 (nothing multiplies y1), `b`
//! is the steering input (K = F'rf1 in the y1 row, eq. 16-17) and `P` maps
//! the lateral soil reactions (the constant B_i).
//!
//! The coefficients are those of Lagrange's equations for the paper's
//! geometry (a_i: front joint to centre of mass; l_i: front joint to rear
//! joint; l1 - a1: tractor centre of mass to its hitch) and forces (each
//! member's rolling and working resistance acting along its own axis at its
//! centre of mass). They reproduce every inertia coefficient of the paper
//! and the magnitude of every force coefficient. The extraction of the
//! paper's text lost or garbled some signs; where the readable ones break
//! the invariance of a rigid rotation of the aligned unit (A36, A38, A47,
//! A58: all forces act along the members, so turning the whole unit by one
//! angle must produce no generalised force), the signs follow the
//! derivation. With them the y1 and beta1 rows of `K` are proportional
//! (row beta1 = -(l1 - a1) x row y1) and the drill's row is zero, which is
//! where the paper's two zero roots of (21) and its PFR of -180 deg come
//! from.

use crate::params::PaperParams;
use nalgebra::{Matrix5, Matrix5x4, Vector5};

/// Number of generalised coordinates.
pub const N: usize = 5;

/// Index of each coordinate in `q`.
pub const Y1: usize = 0;
pub const BETA1: usize = 1;
pub const BETA2: usize = 2;
pub const BETA3: usize = 3;
pub const BETA4: usize = 4;

/// Coordinate names, in `q` order.
pub const COORDINATES: [&str; N] = ["y1", "beta1", "beta2", "beta3", "beta4"];

/// The model's matrices for one parameter set.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearModel {
    /// Inertia coefficients A_i1 ... A_i5 (symmetric), kg, kg m, kg m^2.
    pub mass: Matrix5<f64>,
    /// Stiffness coefficients A_i6 ... A_i9 in the columns of beta1 ... beta4, N, N m.
    pub stiffness: Matrix5<f64>,
    /// Generalised force per rad of steering angle alpha.
    pub steer: Vector5<f64>,
    /// Generalised forces per N of the lateral soil reactions
    /// (F'_delta1 front axle, F_delta1 rear axle, F_delta2, F_delta4), each
    /// counted positive along +y.
    pub reactions: Matrix5x4<f64>,
    /// False in the paper's study case (m3 = J3 = l3 = 0): the trailing arm
    /// has no length, mass or inertia, so beta3 does not exist; its row and
    /// column vanish and the angle is held at 0 (a unit placeholder
    /// inertia keeps `mass` invertible without coupling it to anything).
    pub arm_present: bool,
}

impl LinearModel {
    pub fn new(p: &PaperParams) -> Self {
        let (m1, m2, m3, m4) = (p.m1, p.m2, p.m3, p.m4);
        let (a2, a3, a4, l2, l3) = (p.a2, p.a3, p.a4, p.l2, p.l3);
        let d1 = p.hitch_lever(); // l1 - a1
        let [s2, s3, s4] = p.towed_resistances(); // Frf2 + R2, Frf3, Frf4 + R4
        // Fk1 - Frf1 - F'rf1 = the towed resistances, by B1 = 0
        let s = s2 + s3 + s4;

        // Static moments of the members behind each joint (the recurring sums).
        let behind_o2 = m2 + m3 + m4; // every towed member, about the tractor's hitch
        let moment_2 = m2 * a2 + (m3 + m4) * l2; // distributor and what follows, about O2
        let moment_3 = m3 * a3 + m4 * l3; // arm and drill, about O3
        let moment_4 = m4 * a4; // drill, about O4

        let mut m = Matrix5::zeros();
        // eq. (15), row 2 (y1): A21 ... A25
        m[(Y1, Y1)] = m1 + behind_o2; // A21 = m1 + m2 + m3 + m4
        m[(Y1, BETA1)] = -behind_o2 * d1; // A22 = -(m2 + m3 + m4)(l1 - a1)
        m[(Y1, BETA2)] = -moment_2; // A23 = -(m2 a2 + m3 l2 + m4 l2)
        m[(Y1, BETA3)] = -moment_3; // A24 = -(m3 a3 + m4 l3)
        m[(Y1, BETA4)] = -moment_4; // A25 = -m4 a4
        // row 3 (beta1): A31 = A22, A32 ... A35
        m[(BETA1, BETA1)] = p.J1 + behind_o2 * d1 * d1; // A32 = J1 + (m2 + m3 + m4)(l1 - a1)^2
        m[(BETA1, BETA2)] = moment_2 * d1; // A33 = (m2 a2 + m3 l2 + m4 l2)(l1 - a1)
        m[(BETA1, BETA3)] = moment_3 * d1; // A34 = (m3 a3 + m4 l3)(l1 - a1)
        m[(BETA1, BETA4)] = moment_4 * d1; // A35 = m4 a4 (l1 - a1)
        // row 4 (beta2): A41 = A23, A42 = A33, A43 ... A45
        m[(BETA2, BETA2)] = p.J2 + m2 * a2 * a2 + (m3 + m4) * l2 * l2; // A43 = J2 + m2 a2^2 + m3 l2^2 + m4 l2^2
        m[(BETA2, BETA3)] = moment_3 * l2; // A44 = m3 l2 a3 + m4 l2 l3
        m[(BETA2, BETA4)] = moment_4 * l2; // A45 = m4 l2 a4
        // row 5 (beta3): A51 = A24, A52 = A34, A53 = A44, A54, A55
        // A54 = J3 + m4 l3^2 in the paper, J3 there about the arm's joint;
        // with J3 about the centre of mass it gains m3 a3^2
        m[(BETA3, BETA3)] = p.J3 + m3 * a3 * a3 + m4 * l3 * l3;
        m[(BETA3, BETA4)] = moment_4 * l3; // A55 = m4 l3 a4
        // row 6 (beta4): A61 = A25, A62 = A35, A63 = A45, A64 = A55, A65
        m[(BETA4, BETA4)] = p.J4 + m4 * a4 * a4; // A65 = J4 + m4 a4^2
        m.fill_lower_triangle_with_upper_triangle();

        let mut k = Matrix5::zeros();
        // row 2 (y1): A26 = -(Fk1 - Frf1 - F'rf1), A27 = Frf2 + R2, A28 = Frf3, A29 = Frf4 + R4
        k[(Y1, BETA1)] = -s;
        k[(Y1, BETA2)] = s2;
        k[(Y1, BETA3)] = s3;
        k[(Y1, BETA4)] = s4;
        // row 3 (beta1): A36 ... A39 = -(l1 - a1) x row 2: the towed
        // resistances reach the tractor at its hitch, l1 - a1 behind its
        // centre of mass (A36 = (Frf2 + R2 + Frf3 + Frf4 + R4)(l1 - a1),
        // A37 = -(Frf2 + R2)(l1 - a1), A38 = -Frf3 (l1 - a1), A39 = -(Frf4 + R4)(l1 - a1))
        for col in BETA1..=BETA4 {
            k[(BETA1, col)] = -d1 * k[(Y1, col)];
        }
        // row 4 (beta2): A46 = 0, A47 = (Frf3 + Frf4 + R4) l2, A48 = -Frf3 l2, A49 = -(Frf4 + R4) l2
        k[(BETA2, BETA2)] = (s3 + s4) * l2;
        k[(BETA2, BETA3)] = -s3 * l2;
        k[(BETA2, BETA4)] = -s4 * l2;
        // row 5 (beta3): A56 = A57 = 0, A58 = (Frf4 + R4) l3, A59 = -(Frf4 + R4) l3
        k[(BETA3, BETA3)] = s4 * l3;
        k[(BETA3, BETA4)] = -s4 * l3;
        // row 6 (beta4): A66 ... A69 = 0: the drill's forces act along its axis
        // at its centre of mass and have no moment about its hitch.

        // Steering: eq. (16)-(17), K alpha with K = F'rf1, in the y1 row only.
        let front = p.front_rolling_resistance();
        let mut steer = Vector5::zeros();
        if p.steer_at_axle {
            // the steered wheels' rolling resistance has the lateral
            // component -F'rf1 sin(alpha) and acts at the front axle, a1
            // ahead of the centre of mass (not in the paper)
            steer[Y1] = -front;
            steer[BETA1] = -front * p.a1;
        } else {
            steer[Y1] = front;
        }

        // Lateral soil reactions (B2 ... B6 of eq. 15), each a lateral force
        // at its point: F'_delta1 at the front axle (h1 ahead of C1),
        // F_delta1 at the rear axle (h2 behind, M_C1), F_delta2 at h3 behind
        // O2 (M_O2 = F_delta2 h3), F_delta4 at l4 behind O4 (M_O4 = F_delta4 l4).
        // Column = d(lateral position of the point)/dq.
        let mut reactions = Matrix5x4::zeros();
        let points: [[f64; N]; 4] = [
            [1.0, p.h1, 0.0, 0.0, 0.0],
            [1.0, -p.h2, 0.0, 0.0, 0.0],
            [1.0, -d1, -p.h3, 0.0, 0.0],
            [1.0, -d1, -l2, -l3, -p.l4],
        ];
        for (col, point) in points.iter().enumerate() {
            for (row, v) in point.iter().enumerate() {
                reactions[(row, col)] = *v;
            }
        }

        let arm_present = !(m3 == 0.0 && p.J3 == 0.0 && l3 == 0.0);
        if !arm_present {
            debug_assert!(m.row(BETA3).iter().all(|&v| v == 0.0));
            m[(BETA3, BETA3)] = 1.0;
            reactions.row_mut(BETA3).fill(0.0);
        }
        LinearModel {
            mass: m,
            stiffness: k,
            steer,
            reactions,
            arm_present,
        }
    }

    /// Generalised accelerations for the state and inputs: M^-1 (b alpha + P F - K q).
    pub fn accelerations(
        &self,
        mass_inv: &Matrix5<f64>,
        q: &Vector5<f64>,
        alpha: f64,
        reactions: &nalgebra::Vector4<f64>,
    ) -> Vector5<f64> {
        mass_inv * (self.steer * alpha + self.reactions * reactions - self.stiffness * q)
    }

    /// The inverse of the inertia matrix; `None` if it is singular (a
    /// member without mass or inertia about its joint).
    pub fn mass_inverse(&self) -> Option<Matrix5<f64>> {
        self.mass.cholesky().map(|c| c.inverse())
    }

    /// Natural frequencies, rad/s: the square roots of the eigenvalues of
    /// M^-1 K that are not zero (ascending); `None` if any eigenvalue is
    /// complex or negative (then the unit would not oscillate but flutter
    /// or diverge).
    pub fn natural_frequencies(&self) -> Option<Vec<f64>> {
        let a = self.mass_inverse()? * self.stiffness;
        let eig = a.complex_eigenvalues();
        let scale = a.norm().max(1e-300);
        let mut out = Vec::new();
        for e in eig.iter() {
            if e.im.abs() > 1e-9 * scale || e.re < -1e-9 * scale {
                return None;
            }
            if e.re > 1e-9 * scale {
                out.push(e.re.sqrt());
            }
        }
        out.sort_by(f64::total_cmp);
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_rotation_and_translation_produce_no_force() {
        // All forces act along the members: turning the aligned unit by one
        // angle, or moving it sideways, leaves every generalised force zero.
        let p = PaperParams {
            m3: 200.0,
            J3: 50.0,
            a3: 0.5,
            l3: 1.0,
            ..Default::default()
        };
        let lm = LinearModel::new(&p);
        let rotation = Vector5::new(0.0, 1.0, 1.0, 1.0, 1.0);
        let translation = Vector5::new(1.0, 0.0, 0.0, 0.0, 0.0);
        assert!((lm.stiffness * rotation).norm() < 1e-9);
        assert!((lm.stiffness * translation).norm() < 1e-9);
    }

    #[test]
    fn inertia_is_the_kinetic_energy_of_the_chain() {
        // M = sum m_i g_i g_i^T + diag(J), g_i = d(lateral position of C_i)/dq:
        // an independent assembly of the same kinetic energy.
        let p = PaperParams {
            m3: 200.0,
            J3: 50.0,
            a3: 0.5,
            l3: 1.0,
            ..Default::default()
        };
        let d1 = p.l1 - p.a1;
        let g = [
            (p.m1, [1.0, 0.0, 0.0, 0.0, 0.0]),
            (p.m2, [1.0, -d1, -p.a2, 0.0, 0.0]),
            (p.m3, [1.0, -d1, -p.l2, -p.a3, 0.0]),
            (p.m4, [1.0, -d1, -p.l2, -p.l3, -p.a4]),
        ];
        let mut expected = Matrix5::from_diagonal(&Vector5::new(0.0, p.J1, p.J2, p.J3, p.J4));
        for (m, row) in g {
            let v = Vector5::from_row_slice(&row);
            expected += v * v.transpose() * m;
        }
        let lm = LinearModel::new(&p);
        assert!((lm.mass - expected).norm() < 1e-9 * expected.norm());
    }

    #[test]
    fn the_study_case_has_no_arm_coordinate() {
        let lm = LinearModel::new(&PaperParams::default());
        assert!(!lm.arm_present);
        assert_eq!(lm.mass[(BETA3, BETA3)], 1.0);
        for j in 0..N {
            if j != BETA3 {
                assert_eq!(lm.mass[(BETA3, j)], 0.0);
                assert_eq!(lm.mass[(j, BETA3)], 0.0);
            }
            assert_eq!(lm.stiffness[(BETA3, j)], 0.0);
            assert_eq!(lm.stiffness[(j, BETA3)], 0.0);
        }
        assert!(lm.mass_inverse().is_some());
    }
}
