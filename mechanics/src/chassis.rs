//! A rigid body on four wheels: the mechanics every element shares.
//!
//! State: centre-of-mass position and velocity (world), orientation
//! (quaternion), angular velocity (body), per wheel a longitudinal and a
//! lateral slip state, and up to four wheel-spin coordinates `q`. Wheel spin
//! rates are `omega = G q`: a free wheel has its own coordinate (G = I); a
//! tractor maps a drivetrain coordinate and differential coordinates onto its
//! wheels, which is how front and rear of a mechanical front-wheel drive stay
//! geared together.
//!
//! Newton-Euler with the full inertia tensor: m dv/dt = F,
//! I dw/dt + w x (I w) = tau (body frame), dq/dt = q (0, w) / 2.
//!
//! One file: the state vector's layout, the right-hand side, the contact
//! and the outputs share the private offsets and caches of one state.

use crate::GRAVITY;
use crate::ground::Ground;
use crate::integrator::{rk4_step, substeps};
use crate::math::{Mat3, Matrix4, Quat, SVector, Vec3, Vector4};
use crate::tire::{ContactLanes, ExpMemo, Lanes, Tire, TireLanes, TireModel, kinematic_slip, neg};
use nalgebra::{Quaternion, Rotation3};
use serde::{Deserialize, Serialize};
use wide::CmpGt;

pub const WHEELS: usize = 4;
const STATE: usize = 25;
type State = SVector<f64, STATE>;

/// Most internal steps one call may take (100 s at 1 ms): a larger step is
/// refused rather than left to run for hours.
const MAX_SUBSTEPS: usize = 100_000;

// Offsets into the state vector.
const POS: usize = 0;
const QUAT: usize = 3; // w, x, y, z
const VEL: usize = 7;
const OMEGA: usize = 10;
const SLIP: usize = 13;
const LAT: usize = 17;
const SPIN: usize = 21;

/// sin and cos of each wheel's steer angle.
type SteerTrig = ([f64; WHEELS], [f64; WHEELS]);

/// The wheels' hubs from the centre of mass, body frame: x, y and z, each
/// wheel by wheel, m.
type Arms = [[f64; WHEELS]; 3];

/// One wheel: where its hub sits and what tire it carries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WheelSpec {
    /// Hub position in the body frame, relative to the reference point, m.
    pub position: Vec3,
    pub tire: Tire,
    /// False for a wheel the machine does not have (the front pair of a
    /// single-axle cart): it never touches the ground, takes no torque and
    /// reports zeros.
    pub present: bool,
}

impl WheelSpec {
    /// A wheel the machine has.
    pub fn new(position: Vec3, tire: Tire) -> Self {
        WheelSpec {
            position,
            tire,
            present: true,
        }
    }
}

/// How the spin coordinates drive the wheels: `omega_wheels = g * q`, with
/// extra (drivetrain) inertia on each coordinate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpinMap {
    pub g: Matrix4<f64>,
    /// Inertia added on each coordinate (engine and gearbox), kg m^2.
    pub inertia: Vector4<f64>,
}

impl SpinMap {
    /// Every wheel rolls freely on its own bearing.
    pub fn independent() -> Self {
        SpinMap {
            g: Matrix4::identity(),
            inertia: Vector4::zeros(),
        }
    }
}

/// Everything fixed about a chassis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChassisParams {
    /// Total mass, kg.
    pub mass: f64,
    /// Inertia tensor about the centre of mass, body axes, kg m^2.
    pub inertia: Mat3,
    /// Centre of mass relative to the reference point (body frame), m.
    /// Zero for bodies whose mass does not move; the hopper's moves with its product.
    pub com: Vec3,
    pub wheels: [WheelSpec; WHEELS],
    pub spin: SpinMap,
    pub ground: Ground,
    /// False when the body rides on another one (a carried hopper): no tire contact.
    pub ground_contact: bool,
    /// Hinge points D_hf, D_hr relative to the reference point (body frame), m.
    pub ports: [Vec3; 2],
    /// Largest internal integration step, s.
    pub max_step: f64,
}

/// A force and a moment, world frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Wrench {
    pub force: Vec3,
    pub moment: Vec3,
}

/// Inputs held constant over a step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// Steer angle of each wheel about the body z axis, rad.
    pub steer: [f64; WHEELS],
    /// Generalized torque on each spin coordinate (e.g. the drive), N m.
    pub spin_torque: Vector4<f64>,
    /// Wrench applied at D_hf and D_hr.
    pub ports: [Wrench; 2],
}

/// Pose and velocity of the body, for force laws that depend on them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kinematics {
    /// Centre of mass, world, m.
    pub position: Vec3,
    pub rotation: Quat,
    /// Velocity of the centre of mass, world, m/s.
    pub velocity: Vec3,
    /// Angular velocity, world, rad/s.
    pub angular_velocity: Vec3,
    /// Centre of mass relative to the reference point, body frame.
    com: Vec3,
    /// `rotation` as a matrix (rotates a vector in 15 flops instead of 30).
    matrix: Mat3,
}

impl Kinematics {
    /// Body to world rotation matrix.
    #[inline]
    pub fn matrix(&self) -> &Mat3 {
        &self.matrix
    }

    /// World position of a body point given relative to the reference point.
    #[inline]
    pub fn point(&self, r: &Vec3) -> Vec3 {
        self.position + self.matrix * (r - self.com)
    }

    /// World velocity of a body point given relative to the reference point.
    #[inline]
    pub fn point_velocity(&self, r: &Vec3) -> Vec3 {
        self.velocity + self.angular_velocity.cross(&(self.matrix * (r - self.com)))
    }

    /// World position and velocity of a body point given relative to the
    /// reference point (`point` and `point_velocity`, the arm rotated once).
    #[inline]
    pub fn point_state(&self, r: &Vec3) -> (Vec3, Vec3) {
        let arm = self.matrix * (r - self.com);
        (
            self.position + arm,
            self.velocity + self.angular_velocity.cross(&arm),
        )
    }

    /// Speed along the body's heading (x axis projected on the ground), m/s.
    #[inline]
    pub fn forward_speed(&self) -> f64 {
        let x = self.matrix.column(0);
        let heading = Vec3::new(x.x, x.y, 0.0);
        let n = heading.norm();
        if n > 1e-9 {
            self.velocity.dot(&heading) / n
        } else {
            0.0
        }
    }
}

/// What the wheels report, one lane each, as the ground contact leaves
/// them; a [`WheelOutput`] is made of them when read.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
struct WheelLanes {
    omega: [f64; WHEELS],
    deflection: [f64; WHEELS],
    r_dyn: [f64; WHEELS],
    hub_height: [f64; WHEELS],
    hub: [[f64; WHEELS]; 3],
    along: [f64; WHEELS],
    lateral: [f64; WHEELS],
    normal: [f64; WHEELS],
    slip: [f64; WHEELS],
}

/// What a wheel reports after a step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WheelOutput {
    pub omega: f64,
    pub deflection: f64,
    /// Rolling radius R0 - delta/3: ground speed over spin at zero slip,
    /// and the lever of the traction about the axle, m.
    pub r_dyn: f64,
    /// Height of the hub over the ground below it (R0 - delta in contact:
    /// seed 000's "dynamic radius"), m.
    pub hub_height: f64,
    /// Hub centre, world, m.
    pub hub: Vec3,
    /// Longitudinal ground force (traction + rolling resistance), N.
    pub fx: f64,
    pub fy: f64,
    pub fz: f64,
    pub slip: f64,
}

/// A chassis and its state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Chassis {
    params: ChassisParams,
    y: State,
    inertia_inv: Mat3,
    spin_mass_inv: Matrix4<f64>,
    /// `spin_mass_inv * G^T`: spin accelerations per rim torque.
    spin_gain: Matrix4<f64>,
    /// G is the identity and `spin_gain` diagonal (every wheel on its own
    /// bearing, no drivetrain): the spin products are taken wheel by wheel.
    free_wheels: bool,
    /// Hubs and hinge points from the centre of mass (body frame), m.
    wheel_arms: Arms,
    port_arms: [Vec3; 2],
    /// Each wheel's tire on this ground, constants worked out, side by side.
    tires: TireLanes,
    /// The whole turns of the heading, which unwrap the yaw of any state.
    turns: YawTurns,
    /// Roll, pitch and yaw as placed, until the first step.
    placed: Option<(f64, f64, f64)>,
    /// What the wheels report at the current state, lane by lane.
    wheels: WheelLanes,
    /// Ground contact at the current state (the first RK4 stage of the
    /// next step while the steer holds), kept in place: it is worked out
    /// into this field and read from it, never moved.
    #[serde(skip)]
    contact: Contact,
    /// The steer angles `contact` was taken with; None when it is not the
    /// current state's.
    #[serde(skip)]
    contact_steer: Option<[f64; WHEELS]>,
    /// sin and cos of the steer angles of the last step, and those angles.
    #[serde(skip)]
    steer_trig: Option<(SteerTrig, [f64; WHEELS])>,
    /// The points the tire laws' exponentials are expanded about (kept
    /// with the state, so that a restored state steps as the original).
    tire_memo: ExpMemo,
}

/// The whole turns of a body's heading, counted step by step, so that the
/// yaw of any state is its wrapped yaw, in [-pi, pi], plus 2 pi turns. A
/// step compares the sign of one entry of the rotation matrix; only when
/// the heading crosses the x axis does it take two arctangents. Unwrapping
/// the yaw itself would take the Euler angles of every step.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
struct YawTurns {
    turns: f64,
    /// The heading's x and y at the last step (the rotation matrix's m00 and
    /// m10: cos and sin of the yaw, times the cosine of the pitch).
    heading: [f64; 2],
}

impl YawTurns {
    /// The turns of a body at `yaw` whose rotation matrix is `m`.
    fn new(yaw: f64, m: &Mat3) -> Self {
        let heading = [m[(0, 0)], m[(1, 0)]];
        let wrapped = heading[1].atan2(heading[0]);
        let turns = ((yaw - wrapped) / std::f64::consts::TAU).round();
        YawTurns { turns, heading }
    }

    /// Count the turn the heading made, if any, since the last step: its
    /// wrapped yaw jumps by more than pi (a step turns it by less).
    #[inline]
    fn advance(&mut self, m: &Mat3) {
        let heading = [m[(0, 0)], m[(1, 0)]];
        if heading[1].is_sign_negative() != self.heading[1].is_sign_negative() {
            self.cross(heading);
        }
        self.heading = heading;
    }

    #[cold]
    #[inline(never)]
    fn cross(&mut self, heading: [f64; 2]) {
        let jump = heading[1].atan2(heading[0]) - self.heading[1].atan2(self.heading[0]);
        if jump > std::f64::consts::PI {
            self.turns -= 1.0;
        } else if jump < -std::f64::consts::PI {
            self.turns += 1.0;
        }
    }

    fn unwrap(&self, wrapped: f64) -> f64 {
        wrapped + std::f64::consts::TAU * self.turns
    }
}

/// Parameters a chassis cannot be built from, or a step it cannot take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChassisError {
    #[error("mass = {0} must be positive")]
    Mass(f64),
    #[error("the inertia tensor must be symmetric positive definite")]
    Inertia,
    #[error("the inertia tensor became singular")]
    SingularInertia,
    #[error("the wheel-spin mass matrix is singular (a spin coordinate has no inertia)")]
    SpinMass,
    /// Wheel `0` (numbered from 1) has a tire parameter that is not positive.
    #[error("wheel[{0}]: tire parameters must be positive")]
    Tire(usize),
    #[error("the internal step must be positive")]
    MaxStep,
    #[error(
        "a step of {h} s takes {n} internal steps of max_step = {max_step} s; the limit is {limit} per step"
    )]
    TooManySubsteps {
        h: f64,
        n: usize,
        max_step: f64,
        limit: usize,
    },
    #[error("the body state is no longer finite (diverged)")]
    Diverged,
    /// A state no machine of this model reaches (see `Chassis::step`).
    #[error("absurd state after the step: {0}; check the inputs and parameters")]
    Absurd(String),
}

/// Speeds beyond these are no state of a machine of this model: the centre
/// of mass, m/s (360 km/h), and the body's rotation, rad/s.
const MAX_SPEED: f64 = 100.0;
const MAX_ANGULAR_RATE: f64 = 50.0;

impl Chassis {
    pub fn new(params: ChassisParams) -> Result<Self, ChassisError> {
        if !is_positive(params.mass) {
            return Err(ChassisError::Mass(params.mass));
        }
        let inertia_inv = params
            .inertia
            .try_inverse()
            .filter(|_| {
                params
                    .inertia
                    .symmetric_eigenvalues()
                    .iter()
                    .all(|&e| e > 0.0)
            })
            .ok_or(ChassisError::Inertia)?;
        let m = Matrix4::from_diagonal(&params.spin.inertia)
            + params.spin.g.transpose()
                * Matrix4::from_diagonal(&Vector4::from_fn(|i, _| {
                    params.wheels[i].tire.spin_inertia
                }))
                * params.spin.g;
        let spin_mass_inv = m.try_inverse().ok_or(ChassisError::SpinMass)?;
        let spin_gain = spin_mass_inv * params.spin.g.transpose();
        let free_wheels = params.spin.g == Matrix4::identity()
            && (0..WHEELS).all(|i| (0..WHEELS).all(|j| i == j || spin_gain[(i, j)] == 0.0));
        for (i, w) in params.wheels.iter().enumerate() {
            let t = &w.tire;
            let positive = [
                t.radius,
                t.width,
                t.section_height,
                t.stiffness,
                t.spin_inertia,
                t.relaxation_long,
                t.relaxation_lat,
            ];
            if !positive.iter().all(|v| is_positive(*v)) || t.damping < 0.0 {
                return Err(ChassisError::Tire(i + 1));
            }
        }
        if !is_positive(params.max_step) {
            return Err(ChassisError::MaxStep);
        }
        let mut y = State::zeros();
        y[QUAT] = 1.0;
        let models: [TireModel; WHEELS] =
            std::array::from_fn(|i| TireModel::new(&params.wheels[i].tire, &params.ground));
        let tires = TireLanes::new(models.each_ref());
        let (wheel_arms, port_arms) = arms(&params);
        Ok(Chassis {
            tires,
            params,
            y,
            inertia_inv,
            spin_mass_inv,
            spin_gain,
            free_wheels,
            wheel_arms,
            port_arms,
            turns: YawTurns::new(0.0, &Mat3::identity()),
            placed: Some((0.0, 0.0, 0.0)),
            wheels: WheelLanes::default(),
            contact: Contact::default(),
            contact_steer: None,
            steer_trig: None,
            tire_memo: ExpMemo::default(),
        })
    }

    #[inline]
    pub fn params(&self) -> &ChassisParams {
        &self.params
    }

    /// Put the body at rest (or rolling straight at `speed`) on the ground at
    /// (x, y) with heading `yaw`, at its static ride height: heave, pitch and
    /// roll solve the linear equilibrium of the four radial springs.
    /// Without ground contact the centre of mass is put at height `z`.
    pub fn place(&mut self, x: f64, y: f64, yaw: f64, speed: f64, z: f64) {
        let (height, pitch, roll) = if self.params.ground_contact {
            self.static_ride()
        } else {
            (z, 0.0, 0.0)
        };
        let q = Quat::from_euler_angles(roll, pitch, yaw);
        let mut s = State::zeros();
        s.fixed_rows_mut::<3>(POS)
            .copy_from(&Vec3::new(x, y, height));
        s[QUAT] = q.w;
        s[QUAT + 1] = q.i;
        s[QUAT + 2] = q.j;
        s[QUAT + 3] = q.k;
        s.fixed_rows_mut::<3>(VEL)
            .copy_from(&(Vec3::new(yaw.cos(), yaw.sin(), 0.0) * speed));
        self.y = s;
        self.turns = YawTurns::new(yaw, &q.to_rotation_matrix().into_inner());
        self.placed = Some((roll, pitch, yaw));
        if speed != 0.0 {
            // wheels rolling without slip: solve G q = v / r_dyn in the least-squares sense
            let omega = Vector4::from_fn(|i, _| {
                let w = &self.params.wheels[i];
                let delta = self.static_deflection(i, height, pitch, roll);
                if w.present {
                    speed / (w.tire.radius - delta / 3.0)
                } else {
                    0.0
                }
            });
            let g = self.params.spin.g;
            let q = (g.transpose() * g)
                .try_inverse()
                .map(|m| m * g.transpose() * omega)
                .unwrap_or_else(Vector4::zeros);
            self.y.fixed_rows_mut::<4>(SPIN).copy_from(&q);
        }
        self.steer_trig = None;
        let steer = self.steer_trig(&Inputs::default());
        self.refresh_outputs(&steer, [0.0; WHEELS]);
    }

    fn static_deflection(&self, i: usize, z: f64, pitch: f64, roll: f64) -> f64 {
        let r = self.params.wheels[i].position - self.params.com;
        self.params.wheels[i].tire.radius - z - r.z + pitch * r.x - roll * r.y
    }

    /// Static ride height, pitch and roll on flat ground.
    fn static_ride(&self) -> (f64, f64, f64) {
        // Loads F_i = k_i delta_i must carry m g with no pitch or roll moment.
        // With small angles, delta_i = c_i - z + pitch x_i - roll y_i is linear
        // in (z, pitch, roll): that system's matrix is the Jacobian for a few
        // Newton steps on the exact geometry. Wheels on one axle only (a
        // single-axle cart) cannot hold the pitch: it stays 0 and the hitch
        // takes the rest once the run starts.
        let com = self.params.com;
        let wheels: Vec<&WheelSpec> = self.params.wheels.iter().filter(|w| w.present).collect();
        let Some(first) = wheels.first() else {
            return (self.params.wheels[0].tire.radius, 0.0, 0.0);
        };
        let one_axle = wheels
            .iter()
            .all(|w| (w.position.x - first.position.x).abs() < 1e-9);
        let unknowns: &[usize] = if one_axle { &[0, 2] } else { &[0, 1, 2] };
        let mut jac = Mat3::identity();
        for (a, &eq) in unknowns.iter().enumerate() {
            for (b, &j) in unknowns.iter().enumerate() {
                jac[(a, b)] = wheels
                    .iter()
                    .map(|w| {
                        let r = w.position - com;
                        let row = Vec3::new(-1.0, r.x, -r.y) * w.tire.stiffness;
                        [1.0, r.x, r.y][eq] * row[j]
                    })
                    .sum();
            }
        }
        let Some(jac_inv) = jac.try_inverse() else {
            return (first.tire.radius, 0.0, 0.0);
        };
        let residual = |sol: &Vec3| {
            let rot = Quat::from_euler_angles(sol[2], sol[1], 0.0);
            let mut res = Vec3::new(-self.params.mass * GRAVITY, 0.0, 0.0);
            for w in &wheels {
                let r = rot * (w.position - com);
                let load = w.tire.stiffness * (w.tire.radius - sol[0] - r.z).max(0.0);
                res += Vec3::new(load, load * r.x, load * r.y);
            }
            // in the unknowns' order, zeros after
            let mut out = Vec3::zeros();
            for (a, &eq) in unknowns.iter().enumerate() {
                out[a] = res[eq];
            }
            out
        };
        let mut sol = Vec3::new(first.tire.radius, 0.0, 0.0);
        for _ in 0..20 {
            let step = jac_inv * residual(&sol);
            for (a, &j) in unknowns.iter().enumerate() {
                sol[j] -= step[a];
            }
            if step.norm() < 1e-13 {
                break;
            }
        }
        (sol[0], sol[1], sol[2])
    }

    /// Change mass, inertia and centre of mass (the hopper's product); the
    /// body stays where it is, so the centre of mass moves within it.
    pub fn set_mass_properties(
        &mut self,
        mass: f64,
        inertia: Mat3,
        com: Vec3,
    ) -> Result<(), ChassisError> {
        let inertia_inv = inertia.try_inverse().ok_or(ChassisError::SingularInertia)?;
        let kin = self.kinematics();
        let shift = kin.matrix * (com - self.params.com);
        let new_pos = kin.position + shift;
        let new_vel = kin.velocity + kin.angular_velocity.cross(&shift);
        self.y.fixed_rows_mut::<3>(POS).copy_from(&new_pos);
        self.y.fixed_rows_mut::<3>(VEL).copy_from(&new_vel);
        self.params.mass = mass;
        self.params.inertia = inertia;
        self.params.com = com;
        (self.wheel_arms, self.port_arms) = arms(&self.params);
        self.inertia_inv = inertia_inv;
        self.contact_steer = None; // taken with the old mass and centre of mass
        Ok(())
    }

    #[inline]
    pub fn kinematics(&self) -> Kinematics {
        // the ground contact of the current state has them (between steps)
        match self.contact_steer {
            Some(_) => self.contact.kin,
            None => kinematics(&self.y, self.params.com),
        }
    }

    /// Roll, pitch (Z-Y-X) and continuous yaw, rad: worked out when asked
    /// (an arcsine, a cosine and two arctangents), not by every step.
    pub fn euler(&self) -> (f64, f64, f64) {
        if let Some(placed) = self.placed {
            return placed;
        }
        let (roll, pitch, wrapped) =
            Rotation3::from_matrix_unchecked(self.kinematics().matrix).euler_angles();
        (roll, pitch, self.turns.unwrap(wrapped))
    }

    /// What each wheel reports at the current state.
    pub fn wheels(&self) -> [WheelOutput; WHEELS] {
        std::array::from_fn(|i| self.wheel(i))
    }

    /// What wheel `i` reports at the current state: assembled when read
    /// from the lanes the step's last ground contact left.
    pub fn wheel(&self, i: usize) -> WheelOutput {
        let (l, spec) = (&self.wheels, &self.params.wheels[i]);
        let hub = Vec3::new(l.hub[0][i], l.hub[1][i], l.hub[2][i]);
        if !spec.present {
            WheelOutput::default()
        } else if !self.params.ground_contact {
            WheelOutput {
                omega: l.omega[i],
                r_dyn: spec.tire.radius,
                hub_height: l.hub_height[i],
                hub,
                ..WheelOutput::default()
            }
        } else {
            WheelOutput {
                omega: l.omega[i],
                deflection: l.deflection[i].max(0.0),
                r_dyn: l.r_dyn[i],
                hub_height: l.hub_height[i],
                hub,
                fx: l.along[i],
                fy: l.lateral[i],
                fz: l.normal[i],
                slip: l.slip[i],
            }
        }
    }

    /// Spin coordinates q.
    #[inline]
    pub fn spin(&self) -> Vector4<f64> {
        self.y.fixed_rows::<4>(SPIN).into_owned()
    }

    /// World position, velocity of hinge point `i` (0 = D_hf, 1 = D_hr).
    #[inline]
    pub fn port(&self, i: usize) -> (Vec3, Vec3) {
        let kin = self.kinematics();
        let r = self.params.ports[i];
        kin.point_state(&r)
    }

    /// Advance by `h` with inputs held; `extra` gives any further wrench at
    /// the centre of mass (soil forces of a seeder), evaluated at every stage.
    pub fn step(
        &mut self,
        h: f64,
        inputs: &Inputs,
        extra: impl Fn(&Kinematics) -> Wrench,
    ) -> Result<(), ChassisError> {
        let n = substeps(h, self.params.max_step);
        if n > MAX_SUBSTEPS {
            return Err(ChassisError::TooManySubsteps {
                h,
                n,
                max_step: self.params.max_step,
                limit: MAX_SUBSTEPS,
            });
        }
        let dt = h / n as f64;
        let steer = self.steer_trig(inputs);
        // The ground contact at the end of the last step is this step's first
        // RK4 stage when the steer is unchanged (the held inputs do not enter it).
        let mut reuse = self.contact_steer.take() == Some(inputs.steer);
        let mut stage = Contact::default();
        // the held drive torques' share of the spin accelerations
        let drive = self.spin_mass_inv * inputs.spin_torque;
        // the points the tire exponentials expand about
        let mut memo = self.tire_memo;
        for _ in 0..n {
            let mut next = rk4_step(&self.y, dt, |y| {
                let contact = if reuse {
                    &self.contact
                } else {
                    ground_contact::<false>(
                        &self.params,
                        &self.tires,
                        &self.wheel_arms,
                        y,
                        &steer,
                        &mut stage,
                        &mut WheelLanes::default(),
                        &mut memo,
                    );
                    &stage
                };
                let dy = self.assemble(y, contact, inputs, &drive, &extra);
                reuse = false;
                dy
            });
            Self::normalize(&mut next);
            // v - v is 0 for a finite v and NaN otherwise, and a NaN stays
            // in the sum: a pass of vector subtractions, not a test per
            // entry. A state that is not finite is not kept: the chassis
            // stays where the last finite one left it (its outputs, read
            // after the failed step, are those)
            #[allow(clippy::eq_op)]
            let nonfinite = (next - next).sum() != 0.0;
            if nonfinite {
                return Err(ChassisError::Diverged);
            }
            self.y = next;
            self.placed = None;
        }
        self.tire_memo = memo;
        self.refresh_outputs(&steer, inputs.steer);
        self.turns.advance(&self.contact.kin.matrix);
        if let Some(why) = self.absurd() {
            return Err(ChassisError::Absurd(why));
        }
        Ok(())
    }

    /// What makes the current state absurd, if anything: a body faster
    /// than [`MAX_SPEED`] or turning faster than [`MAX_ANGULAR_RATE`], or
    /// (with ground contact) every wheel it has clear of the ground by
    /// more than its tire's diameter: nothing in this model lifts a
    /// machine that high (a tire spring that explodes does).
    #[inline]
    fn absurd(&self) -> Option<String> {
        let kin = self.kinematics();
        let v = kin.velocity.norm();
        if v > MAX_SPEED {
            return Some(format!("the body moves at {v:.1} m/s"));
        }
        let w = kin.angular_velocity.norm();
        if w > MAX_ANGULAR_RATE {
            return Some(format!("the body turns at {w:.1} rad/s"));
        }
        if !self.params.ground_contact {
            return None;
        }
        // (no allocation: this runs after every step)
        let mut lowest = f64::INFINITY;
        let mut wheels = 0;
        for (spec, hub_height) in self.params.wheels.iter().zip(self.wheels.hub_height) {
            if !spec.present {
                continue;
            }
            let clearance = hub_height - spec.tire.radius;
            if clearance <= 2.0 * spec.tire.radius {
                return None;
            }
            lowest = lowest.min(clearance);
            wheels += 1;
        }
        (wheels > 0).then(|| {
            format!(
                "the body left the ground: every wheel is {lowest:.2} m or more above it, more \
                 than its tire's diameter"
            )
        })
    }

    /// sin and cos of each wheel's steer angle, worked out again only when
    /// the angles change.
    #[inline]
    fn steer_trig(&mut self, inputs: &Inputs) -> SteerTrig {
        match self.steer_trig {
            Some((trig, angles)) if angles == inputs.steer => trig,
            _ => {
                let trig = (inputs.steer.map(f64::sin), inputs.steer.map(f64::cos));
                self.steer_trig = Some((trig, inputs.steer));
                trig
            }
        }
    }

    /// The attitude quaternion of `y` back to unit length.
    #[inline]
    fn normalize(y: &mut State) {
        let n = y.fixed_rows::<4>(QUAT).norm();
        y.fixed_rows_mut::<4>(QUAT).unscale_mut(n);
    }

    /// Evaluate the ground contact at the current state: wheel outputs, and
    /// the first stage of the next step.
    fn refresh_outputs(&mut self, steer: &SteerTrig, angles: [f64; WHEELS]) {
        ground_contact::<true>(
            &self.params,
            &self.tires,
            &self.wheel_arms,
            &self.y,
            steer,
            &mut self.contact,
            &mut self.wheels,
            &mut self.tire_memo,
        );
        self.contact_steer = Some(angles);
    }

    /// The state derivative from the ground contact and the held inputs;
    /// `drive` is the spin accelerations of the held spin torques.
    fn assemble(
        &self,
        y: &State,
        c: &Contact,
        inputs: &Inputs,
        drive: &Vector4<f64>,
        extra: &impl Fn(&Kinematics) -> Wrench,
    ) -> State {
        let p = &self.params;
        let kin = &c.kin;
        let rot = &kin.matrix;
        let mut force = c.force;
        let mut moment = c.moment; // world, about the centre of mass
        for (wrench, arm) in inputs.ports.iter().zip(&self.port_arms) {
            force += wrench.force;
            moment += (rot * arm).cross(&wrench.force) + wrench.moment;
        }
        let e = extra(kin);
        force += e.force;
        moment += e.moment;

        // Wheel spin: M q'' = Q. The body carries the reaction of the drive
        // torque tau it puts on each wheel, while the traction at the contact
        // already pushes the body with the moment r Fx about the axle; of the
        // two, what is left on the body is -I_w w' about the axle
        // (tau = I_w w' + r Fx). Counting both tau and the contact moment
        // would transfer the drive torque's pitch moment twice.
        // Free wheels: the products without their terms in zeros (which
        // change no more than the sign of a zero sum).
        let q_dot = if self.free_wheels {
            Vector4::from_fn(|i, _| drive[i] + self.spin_gain[(i, i)] * c.rim_torque[i])
        } else {
            drive + self.spin_gain * c.rim_torque
        };
        if p.ground_contact {
            let omega_dot = if self.free_wheels {
                q_dot
            } else {
                p.spin.g * q_dot
            };
            for i in 0..WHEELS {
                moment -= c.axle[i] * (p.wheels[i].tire.spin_inertia * omega_dot[i]);
            }
        }

        let w = Vec3::new(y[OMEGA], y[OMEGA + 1], y[OMEGA + 2]);
        let torque_body = rot.tr_mul(&moment);
        let w_dot = self.inertia_inv * (torque_body - w.cross(&(p.inertia * w)));
        // dq/dt = q (0, w) / 2
        let (qw, qx, qy, qz) = (y[QUAT], y[QUAT + 1], y[QUAT + 2], y[QUAT + 3]);

        let mut dy = State::zeros();
        dy.fixed_rows_mut::<3>(POS).copy_from(&kin.velocity);
        dy[QUAT] = 0.5 * (-qx * w.x - qy * w.y - qz * w.z);
        dy[QUAT + 1] = 0.5 * (qw * w.x + qy * w.z - qz * w.y);
        dy[QUAT + 2] = 0.5 * (qw * w.y + qz * w.x - qx * w.z);
        dy[QUAT + 3] = 0.5 * (qw * w.z + qx * w.y - qy * w.x);
        dy.fixed_rows_mut::<3>(VEL)
            .copy_from(&(force * (1.0 / p.mass)));
        dy.fixed_rows_mut::<3>(OMEGA).copy_from(&w_dot);
        dy.fixed_rows_mut::<4>(SLIP).copy_from(&c.slip_rate);
        dy.fixed_rows_mut::<4>(LAT).copy_from(&c.lateral_rate);
        dy.fixed_rows_mut::<4>(SPIN).copy_from(&q_dot);
        dy
    }
}

/// Gravity and ground forces on a body at one state (see `Chassis::ground_contact`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Contact {
    /// The state's pose and velocities.
    kin: Kinematics,
    /// Gravity plus tire forces, world, N.
    force: Vec3,
    /// Their moment about the centre of mass, world, N m.
    moment: Vec3,
    /// Moment of the ground on each wheel about its axle, N m.
    rim_torque: Vector4<f64>,
    /// Each wheel's axle direction, world.
    axle: [Vec3; WHEELS],
    slip_rate: Vector4<f64>,
    lateral_rate: Vector4<f64>,
}

/// `x > 0`, false for NaN.
fn is_positive(x: f64) -> bool {
    x > 0.0
}

/// Gravity and tire forces, and the slip-state rates: everything that
/// depends on the state and the steer angles only, into `c`. With
/// `OUTPUTS` also what each wheel reports, into `wheels` (once per
/// step, not at every stage). `memo`: the points the tire laws'
/// exponentials are expanded about, moved where they are evaluated.
/// The four wheels side by side in lanes (see [`TireLanes`]): a wheel
/// the machine does not have, or one without ground under it, is a lane
/// without contact (its forces are zero).
#[allow(clippy::too_many_arguments)]
fn ground_contact<const OUTPUTS: bool>(
    p: &ChassisParams,
    tires: &TireLanes,
    wheel_arms: &Arms,
    y: &State,
    steer: &SteerTrig,
    c: &mut Contact,
    wheels: &mut WheelLanes,
    memo: &mut ExpMemo,
) {
    c.kin = kinematics(y, p.com);
    let kin = &c.kin;
    let m = &kin.matrix;
    let omega_wheels = p.spin.g * y.fixed_rows::<4>(SPIN);
    let on_ground: [bool; WHEELS] =
        std::array::from_fn(|i| p.wheels[i].present && p.ground_contact);
    let on_ground_mask =
        Lanes::new(on_ground.map(|g| if g { 1.0 } else { 0.0 })).cmp_gt(Lanes::ZERO);
    // (written out: `map` over arrays of lanes is a call, not inlined)
    let (ax, ay, az) = (
        Lanes::new(wheel_arms[0]),
        Lanes::new(wheel_arms[1]),
        Lanes::new(wheel_arms[2]),
    );
    let s = Lanes::splat;
    // r: centre of mass to hub (world), the matrix times the arm
    let arm = |row: usize| s(m[(row, 0)]) * ax + s(m[(row, 1)]) * ay + s(m[(row, 2)]) * az;
    let r = [arm(0), arm(1), arm(2)];
    let hub = [
        s(kin.position.x) + r[0],
        s(kin.position.y) + r[1],
        s(kin.position.z) + r[2],
    ];
    let (ground_z, slope_x, slope_y) = p.ground.heights(&hub[0].to_array(), &hub[1].to_array());
    let hub_height = hub[2] - Lanes::new(ground_z);
    // v + w x r
    let (v, w) = (&kin.velocity, &kin.angular_velocity);
    let hub_vel = [
        s(v.x) + (s(w.y) * r[2] - s(w.z) * r[1]),
        s(v.y) + (s(w.z) * r[0] - s(w.x) * r[2]),
        s(v.z) + (s(w.x) * r[1] - s(w.y) * r[0]),
    ];
    // No ground under a lane: no deflection, so no contact.
    let deflection = on_ground_mask.blend(tires.radius() - hub_height, s(-1.0));
    let deflection_rate =
        neg(hub_vel[2] - Lanes::new(slope_x) * hub_vel[0] - Lanes::new(slope_y) * hub_vel[1]);
    // wheel heading (body (cos, sin, 0)) and axle (body (-sin, cos, 0)),
    // world, and the heading's direction on the ground ex (ey = z x ex)
    let (sin_s, cos_s) = (Lanes::new(steer.0), Lanes::new(steer.1));
    let along_x = s(m[(0, 0)]) * cos_s + s(m[(0, 1)]) * sin_s;
    let along_y = s(m[(1, 0)]) * cos_s + s(m[(1, 1)]) * sin_s;
    let scale = Lanes::ONE / (along_x * along_x + along_y * along_y).sqrt();
    let (ex_x, ex_y) = (along_x * scale, along_y * scale);
    // slip from the wheel centre's velocity (Pacejka's V_c); the force acts at the contact
    let ck = ContactLanes {
        deflection,
        deflection_rate,
        vx: hub_vel[0] * ex_x + hub_vel[1] * ex_y,
        vy: hub_vel[1] * ex_x - hub_vel[0] * ex_y,
        omega: Lanes::new(omega_wheels.into()),
        slip_state: Lanes::new(std::array::from_fn(|i| y[SLIP + i])),
        lateral_state: Lanes::new(std::array::from_fn(|i| y[LAT + i])),
    };
    let tf = tires.stage_forces(&ck, memo);
    // The horizontal forces: traction and rolling resistance along
    // ex, the side force along ey (zero without contact).
    let along = tf.traction + tf.rolling;
    let hx = ex_x * along - ex_y * tf.lateral;
    let hy = ex_y * along + ex_x * tf.lateral;
    // Where each ground force reaches the body (the bearing carries
    // the moments, except the one about the axle, which spins the
    // wheel: see `assemble`), all on the vertical through the hub:
    // - side and normal forces at the contact, hub_height below the hub;
    // - traction on the line r_dyn below the hub, the lever it has on
    //   the wheel (rim_torque): the slip is measured against r_dyn, so
    //   with this lever the drive power omega tau splits exactly into
    //   traction power Fx v and the slip loss Fx (omega r_dyn - v) >= 0.
    //   Physically it is the force at the contact plus the forward
    //   shift of the normal force a driven tire carries,
    //   Fx (r_dyn - hub_height) / Fz (the same moment);
    // - rolling resistance, the normal force's offset inside the tire
    //   of a free-rolling wheel, as a force at the hub.
    // A horizontal force (f_x, f_y) at height z over the centre of mass
    // has the moment (-z f_y, z f_x, r_x f_y - r_y f_x), a vertical one
    // f_z (r_y f_z, -r_x f_z, 0).
    let contact_z = r[2] - hub_height;
    let traction_z =
        contact_z + hub_height * (Lanes::ONE - tf.r_dyn / hub_height.fast_max(s(1e-6)));
    let (lx, ly) = (neg(ex_y) * tf.lateral, ex_x * tf.lateral);
    let (tx, ty) = (ex_x * tf.traction, ex_y * tf.traction);
    let (rx, ry) = (ex_x * tf.rolling, ex_y * tf.rolling);
    let moment_x = r[1] * tf.normal - contact_z * ly - traction_z * ty - r[2] * ry;
    let moment_y = contact_z * lx + traction_z * tx + r[2] * rx - r[0] * tf.normal;
    let moment_z = r[0] * hy - r[1] * hx;
    // summed wheel by wheel (a lane without contact adds zeros)
    let (hx, hy, normal) = (hx.to_array(), hy.to_array(), tf.normal.to_array());
    let (moment_x, moment_y, moment_z) = (
        moment_x.to_array(),
        moment_y.to_array(),
        moment_z.to_array(),
    );
    let (mut fx, mut fy, mut fz) = (0.0, 0.0, -p.mass * GRAVITY);
    let mut moment = Vec3::zeros();
    for i in 0..WHEELS {
        fx += hx[i];
        fy += hy[i];
        fz += normal[i];
        moment += Vec3::new(moment_x[i], moment_y[i], moment_z[i]);
    }
    c.force = Vec3::new(fx, fy, fz);
    c.moment = moment;
    let axle = |row: usize| (s(m[(row, 1)]) * cos_s - s(m[(row, 0)]) * sin_s).to_array();
    let axle = [axle(0), axle(1), axle(2)];
    let (rim_torque, slip_rate, lateral_rate) = (
        neg(tf.traction) * tf.r_dyn,
        tf.slip_state_rate.to_array(),
        tf.lateral_state_rate.to_array(),
    );
    let rim_torque = rim_torque.to_array();
    for i in 0..WHEELS {
        if on_ground[i] {
            c.rim_torque[i] = rim_torque[i];
            c.axle[i] = Vec3::new(axle[0][i], axle[1][i], axle[2][i]);
            c.slip_rate[i] = slip_rate[i];
            c.lateral_rate[i] = lateral_rate[i];
        } else {
            // no wheel, or no ground under it: its states stay at rest
            // (nothing drives them)
            c.rim_torque[i] = 0.0;
            c.axle[i] = Vec3::zeros();
            c.slip_rate[i] = -y[SLIP + i] / 0.1;
            c.lateral_rate[i] = -y[LAT + i] / 0.1;
        }
    }
    if OUTPUTS {
        *wheels = WheelLanes {
            omega: omega_wheels.into(),
            deflection: deflection.to_array(),
            r_dyn: tf.r_dyn.to_array(),
            hub_height: hub_height.to_array(),
            hub: hub.map(|h| h.to_array()),
            along: along.to_array(),
            lateral: tf.lateral.to_array(),
            normal,
            slip: kinematic_slip(tires.radius(), &ck).to_array(),
        };
    }
}

#[inline]
fn kinematics(y: &State, com: Vec3) -> Kinematics {
    // RK4's intermediate stages leave the quaternion slightly off unit
    // length. The matrix of a quaternion of any length (its rotation) takes
    // one division by its squared length, which runs beside the products;
    // the unit quaternion's square root and division are off that path.
    let (w, x, yy, z) = (y[QUAT], y[QUAT + 1], y[QUAT + 2], y[QUAT + 3]);
    let raw = Quaternion::new(w, x, yy, z);
    let q = Quat::new_unchecked(raw * (1.0 / raw.norm()));
    let s = 2.0 / (w * w + x * x + yy * yy + z * z);
    let (xx, y2, zz) = (x * x, yy * yy, z * z);
    let (xy, xz, yz, wx, wy, wz) = (x * yy, x * z, yy * z, w * x, w * yy, w * z);
    let matrix = Mat3::new(
        1.0 - s * (y2 + zz),
        s * (xy - wz),
        s * (xz + wy),
        s * (xy + wz),
        1.0 - s * (xx + zz),
        s * (yz - wx),
        s * (xz - wy),
        s * (yz + wx),
        1.0 - s * (xx + y2),
    );
    let w_body = Vec3::new(y[OMEGA], y[OMEGA + 1], y[OMEGA + 2]);
    Kinematics {
        position: Vec3::new(y[POS], y[POS + 1], y[POS + 2]),
        rotation: q,
        velocity: Vec3::new(y[VEL], y[VEL + 1], y[VEL + 2]),
        angular_velocity: matrix * w_body,
        com,
        matrix,
    }
}

/// Hubs (x, y and z, wheel by wheel) and hinge points from the centre of
/// mass, body frame.
fn arms(p: &ChassisParams) -> (Arms, [Vec3; 2]) {
    (
        std::array::from_fn(|k| p.wheels.each_ref().map(|w| w.position[k] - p.com[k])),
        p.ports.map(|r| r - p.com),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heading(x: f64, y: f64) -> Mat3 {
        Mat3::new(x, 0.0, 0.0, y, 0.0, 0.0, 0.0, 0.0, 1.0)
    }

    #[test]
    fn the_matrix_of_a_quaternion_off_unit_length_is_its_rotation() {
        // RK4's stages hand kinematics() quaternions a little off unit
        // length (1 +- 1e-9 at 1 ms; here up to 1e-2). Their matrix, from
        // one division by the squared length, must be the rotation matrix
        // of the normalised quaternion (nalgebra's, by another formula) to
        // rounding: each entry within 1e-15 of it (4.5 ulps of 1; the two
        // formulas round differently, by up to 3.5 ulps in 10 000 draws).
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut draw = || {
            // splitmix64, in [-1, 1)
            seed = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = seed;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let mut worst: f64 = 0.0;
        for _ in 0..10_000 {
            let raw = Quaternion::new(draw(), draw(), draw(), draw());
            let stretch = 1.0 + 1e-2 * draw();
            let q = raw * (stretch / raw.norm());
            let mut y = State::zeros();
            for (i, c) in [q.w, q.i, q.j, q.k].into_iter().enumerate() {
                y[QUAT + i] = c;
            }
            let got = kinematics(&y, Vec3::zeros()).matrix;
            let want = *Quat::new_normalize(q).to_rotation_matrix().matrix();
            worst = worst.max((got - want).abs().max());
        }
        assert!(worst < 1e-15, "largest difference {worst}");
    }

    #[test]
    fn a_heading_on_the_cut_counts_its_turn_as_an_unwrapped_yaw_does() {
        // On the negative x axis the wrapped yaw is pi or -pi by the sign of
        // a zero: the heading (-1, +0) going to (-1, -0) has not turned, so
        // the yaw stays pi, as the old step-by-step unwrap (the increment
        // taken in (-pi, pi]) kept it; and back again.
        let pi = std::f64::consts::PI;
        let mut t = YawTurns::new(pi, &heading(-1.0, 0.0));
        assert_eq!(t.unwrap(pi), pi);
        t.advance(&heading(-1.0, -0.0));
        assert_eq!(t.unwrap((-0.0f64).atan2(-1.0)), pi);
        t.advance(&heading(-1.0, 0.0));
        assert_eq!(t.unwrap(pi), pi);
        // through zero: no turn either way
        let mut t = YawTurns::new(0.0, &heading(1.0, 0.0));
        t.advance(&heading(1.0, -1e-3));
        t.advance(&heading(1.0, 1e-3));
        assert_eq!(t.turns, 0.0);
    }
}
