//! The variables every element has (docs/conventions.md), and their mapping to the chassis.

use crate::ElementError;
use fmi2::{Values, Variable, VariableTable, Vr};
use mechanics::chassis::WHEELS;
use mechanics::math::{Mat3, Vec3};
use mechanics::{Chassis, ChassisParams, Ground, Kinematics, SpinMap, Tire, WheelSpec, Wrench};

/// One axle: position, track and tire.
#[derive(Debug, Clone)]
pub struct AxleDefaults {
    /// Axle position along body x from the centre of mass, m.
    pub x: f64,
    /// Track width (centre to centre of the wheels), m.
    pub track: f64,
    pub tire: Tire,
}

/// Default parameters of an element (its machine's data).
#[derive(Debug, Clone)]
pub struct Defaults {
    pub mass: f64,
    /// Jxx, Jyy, Jzz, Jxz about the centre of mass, kg m^2.
    pub inertia: [f64; 4],
    /// Height of the centre of mass over the ground with unloaded tires, m.
    pub h_cg: f64,
    /// Front and rear axle.
    pub axles: [AxleDefaults; 2],
    /// D_hf and D_hr in the body frame, m.
    pub ports: [Vec3; 2],
    pub ground: Ground,
    /// Length, width and height of the body drawn as a box centred at the
    /// centre of mass (3D playback; the dynamics do not use them), m.
    pub size: [f64; 3],
}

/// Body size parameters: name, description.
const BODY_SIZE: [(&str, &str); 3] = [
    ("body.length", "length (body x)"),
    ("body.width", "width (body y)"),
    ("body.height", "height (body z)"),
];

const PORTS: [&str; 2] = ["D_hf", "D_hr"];
/// The farthest an axle or a hinge point may sit from the centre of mass,
/// m (the longest machines of a sowing unit are some 15 m).
const MAX_REACH: f64 = 30.0;
const AXLES: [(&str, &str); 2] = [("axle_f", "tire_f"), ("axle_r", "tire_r")];

/// Tire parameters as variables: suffix, unit, description, read, write,
/// and the declared range (min, max): values beyond make no physical sense
/// for a tire of an agricultural machine and are refused (fmi2Error).
type TireField = (
    &'static str,
    &'static str,
    &'static str,
    fn(&Tire) -> f64,
    fn(&mut Tire, f64),
    (f64, f64),
);
const TIRE_FIELDS: [TireField; 11] = [
    (
        "radius",
        "m",
        "free radius R0",
        |t| t.radius,
        |t, v| t.radius = v,
        (0.05, 3.0),
    ),
    (
        "width",
        "m",
        "section width b",
        |t| t.width,
        |t, v| t.width = v,
        (0.01, 2.0),
    ),
    (
        "section_height",
        "m",
        "section height h",
        |t| t.section_height,
        |t, v| t.section_height = v,
        (0.01, 1.5),
    ),
    (
        "stiffness",
        "N/m",
        "radial stiffness k (rolling)",
        |t| t.stiffness,
        |t, v| t.stiffness = v,
        (1.0, 1e8),
    ),
    (
        "damping",
        "N.s/m",
        "radial damping c",
        |t| t.damping,
        |t, v| t.damping = v,
        (0.0, 1e6),
    ),
    (
        "spin_inertia",
        "kg.m2",
        "spin inertia of wheel and tire",
        |t| t.spin_inertia,
        |t, v| t.spin_inertia = v,
        (1e-3, 1e4),
    ),
    (
        "cornering",
        "1/rad",
        "cornering stiffness per unit load C_alpha/Fz (0 = caster)",
        |t| t.cornering_coefficient,
        |t, v| t.cornering_coefficient = v,
        (0.0, 50.0),
    ),
    (
        "lateral_friction",
        "",
        "peak lateral friction coefficient",
        |t| t.lateral_friction,
        |t, v| t.lateral_friction = v,
        (0.01, 3.0),
    ),
    (
        "relaxation_long",
        "m",
        "longitudinal relaxation length",
        |t| t.relaxation_long,
        |t, v| t.relaxation_long = v,
        (0.01, 10.0),
    ),
    (
        "relaxation_lat",
        "m",
        "lateral relaxation length",
        |t| t.relaxation_lat,
        |t, v| t.relaxation_lat = v,
        (0.01, 10.0),
    ),
    (
        "transient_damping",
        "",
        "damping ratio of the tread transients",
        |t| t.transient_damping,
        |t, v| t.transient_damping = v,
        (0.0, 10.0),
    ),
];

/// Port outputs: suffix, unit, description.
const PORT_OUTPUTS: [(&str, &str, &str); 13] = [
    ("x", "m", "position X (world)"),
    ("y", "m", "position Y (world)"),
    ("z", "m", "position Z (world)"),
    ("vx", "m/s", "velocity X (world)"),
    ("vy", "m/s", "velocity Y (world)"),
    ("vz", "m/s", "velocity Z (world)"),
    ("qw", "", "body orientation quaternion, scalar part"),
    ("qx", "", "body orientation quaternion, x"),
    ("qy", "", "body orientation quaternion, y"),
    ("qz", "", "body orientation quaternion, z"),
    ("wx", "rad/s", "body angular velocity X (world)"),
    ("wy", "rad/s", "body angular velocity Y (world)"),
    ("wz", "rad/s", "body angular velocity Z (world)"),
];
const PORT_INPUTS: [(&str, &str); 6] = [
    ("Fx", "N"),
    ("Fy", "N"),
    ("Fz", "N"),
    ("Mx", "N.m"),
    ("My", "N.m"),
    ("Mz", "N.m"),
];

/// Body outputs: name, unit, description.
const BODY_OUTPUTS: [(&str, &str, &str); 12] = [
    ("x", "m", "centre of mass X (world)"),
    ("y", "m", "centre of mass Y (world)"),
    ("z", "m", "centre of mass Z (world)"),
    ("vx", "m/s", "velocity of the centre of mass X (world)"),
    ("vy", "m/s", "velocity of the centre of mass Y (world)"),
    ("vz", "m/s", "velocity of the centre of mass Z (world)"),
    ("roll", "rad", "roll angle alpha (Z-Y-X)"),
    ("pitch", "rad", "pitch angle beta (Z-Y-X)"),
    (
        "yaw",
        "rad",
        "yaw angle gamma (Z-Y-X), continuous across +-pi",
    ),
    ("yaw_rate", "rad/s", "angular velocity about world Z"),
    ("speed", "m/s", "forward speed along the heading"),
    (
        "lateral_speed",
        "m/s",
        "speed across the heading (positive to the left)",
    ),
];

/// Wheel outputs: suffix, unit, description.
const WHEEL_OUTPUTS: [(&str, &str, &str); 12] = [
    ("omega", "rad/s", "spin rate"),
    ("deflection", "m", "radial tire deflection delta"),
    (
        "r_dyn",
        "m",
        "rolling radius R0 - delta/3: ground speed over spin rate at zero slip; also the lever of the traction about the axle",
    ),
    (
        "hub_height",
        "m",
        "hub centre above the ground, R0 - delta while in contact (seed 000's dynamic radius); the side and normal forces act there",
    ),
    (
        "Fx",
        "N",
        "longitudinal ground force (traction + rolling resistance)",
    ),
    ("Fy", "N", "lateral ground force"),
    ("Fz", "N", "normal ground force"),
    ("slip", "", "traction slip 1 - v/(omega r_dyn)"),
    ("steer", "rad", "steer angle about the body z axis"),
    ("x", "m", "hub centre X (world)"),
    ("y", "m", "hub centre Y (world)"),
    ("z", "m", "hub centre Z (world)"),
];

const WHEEL_NAMES: [&str; WHEELS] = ["front left", "front right", "rear left", "rear right"];

/// Value references of the common variables.
pub struct ChassisVars {
    x0: Vr,
    y0: Vr,
    yaw0: Vr,
    v0: Vr,
    mass: Vr,
    inertia: [Vr; 4],
    h_cg: Vr,
    axle_x: [Vr; 2],
    track: [Vr; 2],
    axle_present: [Vr; 2],
    tires: [[Vr; TIRE_FIELDS.len()]; 2],
    port_position: [[Vr; 3]; 2],
    ground: [Vr; 4],
    max_step: Vr,
    port_inputs: [Group<6>; 2],
    body: Group<{ BODY_OUTPUTS.len() }>,
    port_outputs: [Group<{ PORT_OUTPUTS.len() }>; 2],
    wheel_outputs: [Group<{ WHEEL_OUTPUTS.len() }>; WHEELS],
}

/// A group of variables read (port inputs) or written (outputs) together
/// at every step, and where it starts in the values if its value
/// references are consecutive (as declared): then one copy of the group,
/// not an access per variable with its own bounds check.
#[derive(Debug, Clone, Copy)]
struct Group<const N: usize> {
    vrs: [Vr; N],
    start: Option<usize>,
}

impl<const N: usize> Group<N> {
    fn new(vrs: [Vr; N]) -> Self {
        let first = vrs[0].0 as usize;
        let consecutive = vrs
            .iter()
            .enumerate()
            .all(|(i, vr)| vr.0 as usize == first + i);
        Group {
            vrs,
            start: consecutive.then_some(first),
        }
    }

    // (inlined: a call per group and step was 17 instructions)
    #[inline(always)]
    fn read(&self, v: &Values) -> [f64; N] {
        match self.start {
            Some(start) => v.0[start..start + N].try_into().expect("N values"),
            None => self.vrs.map(|vr| v[vr]),
        }
    }

    #[inline(always)]
    fn write(&self, v: &mut Values, values: [f64; N]) {
        match self.start {
            Some(start) => v.0[start..start + N].copy_from_slice(&values),
            None => {
                for (vr, value) in self.vrs.iter().zip(values) {
                    v[*vr] = value;
                }
            }
        }
    }
}

fn vrs<const N: usize>(f: impl FnMut(usize) -> Vr) -> [Vr; N] {
    std::array::from_fn(f)
}

/// The groups an element's outputs are written in when read
/// (`fmi2::Variable::in_group`): a master that reads the hinge ports every
/// step and the rest at its record interval has the body's, the wheels'
/// and the element's own outputs worked out only at that interval. The
/// hinge ports' outputs, which a coupling reads every step, are the
/// step's own (group 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum OutputGroup {
    /// Position, velocity, attitude and speeds of the body.
    Body = 1,
    Wheels = 2,
    /// The element's own outputs ([`crate::Physics::outputs`]) that it
    /// put in no group of its own.
    Own = 3,
}

impl OutputGroup {
    /// Every group.
    pub const ALL: u32 = u32::MAX;
    /// The first group an element may give some of its own outputs (those
    /// that cost more than the rest to work out: the seeder's soil forces).
    pub const FIRST_OWN: u8 = 4;
    /// The groups of the common outputs.
    pub const COMMON: u32 =
        fmi2::group_bit(OutputGroup::Body as u8) | fmi2::group_bit(OutputGroup::Wheels as u8);

    #[inline]
    pub fn is_in(self, groups: u32) -> bool {
        groups & fmi2::group_bit(self as u8) != 0
    }
}

/// Adds variables to a table, letting the element reword the description of
/// a common variable whose meaning it refines (the hopper's `mass` is its
/// empty mass).
struct Declarer<'a> {
    table: &'a mut VariableTable,
    describe: fn(&str) -> Option<&'static str>,
}

impl Declarer<'_> {
    fn add(&mut self, mut var: Variable) -> Vr {
        if let Some(text) = (self.describe)(&var.name) {
            var.description = text.to_string();
        }
        self.table.add(var)
    }
}

impl ChassisVars {
    /// Declare the common variables with the element's defaults; `describe`
    /// may replace the description of a common variable, by name.
    pub fn declare(
        table: &mut VariableTable,
        d: &Defaults,
        describe: fn(&str) -> Option<&'static str>,
    ) -> Self {
        let t = &mut Declarer { table, describe };
        let x0 = t.add(Variable::param(
            "x0",
            0.0,
            "m",
            "initial X of the centre of mass (world)",
        ));
        let y0 = t.add(Variable::param(
            "y0",
            0.0,
            "m",
            "initial Y of the centre of mass (world)",
        ));
        let yaw0 = t.add(Variable::param("yaw0", 0.0, "rad", "initial heading"));
        let v0 = t.add(
            Variable::param("v0", 0.0, "m/s", "initial forward speed (0 = at rest)")
                .min(-20.0)
                .max(20.0),
        );
        let mass = t.add(
            Variable::param("mass", d.mass, "kg", "total mass")
                .min(1.0)
                .max(1e6),
        );
        let names = ["Jxx", "Jyy", "Jzz", "Jxz"];
        let inertia = vrs(|i| {
            let v = Variable::param(
                names[i],
                d.inertia[i],
                "kg.m2",
                "inertia tensor about the centre of mass, body axes",
            );
            t.add(if i < 3 {
                v.min(1e-3).max(1e8)
            } else {
                v.min(-1e8).max(1e8)
            })
        });
        let h_cg = t.add(
            Variable::param("h_cg", d.h_cg, "m", "height of the centre of mass over the ground with unloaded tires (or, with no ground contact, its height)")
                .min(0.0)
                .max(10.0),
        );
        let axle_x = vrs(|a| {
            t.add(
                Variable::param(
                    &format!("{}.x", AXLES[a].0),
                    d.axles[a].x,
                    "m",
                    "axle position along body x from the centre of mass",
                )
                .min(-MAX_REACH)
                .max(MAX_REACH),
            )
        });
        let track = vrs(|a| {
            t.add(
                Variable::param(
                    &format!("{}.track", AXLES[a].0),
                    d.axles[a].track,
                    "m",
                    "track width",
                )
                .min(0.1)
                .max(10.0),
            )
        });
        let axle_present = vrs(|a| {
            let which = ["front", "rear"][a];
            t.add(Variable::bool_param(
                &format!("{}.present", AXLES[a].0),
                true,
                &format!("the machine has its {which} axle (false: a single-axle machine whose hitch carries the other end; that axle's wheels report zeros)"),
            ))
        });
        let tires = std::array::from_fn(|a| {
            vrs(|f| {
                let (suffix, unit, desc, read, _, (min, max)) = TIRE_FIELDS[f];
                let axle = if a == 0 { "front" } else { "rear" };
                t.add(
                    Variable::param(
                        &format!("{}.{suffix}", AXLES[a].1),
                        read(&d.axles[a].tire),
                        unit,
                        &format!("{axle} tires: {desc}"),
                    )
                    .min(min)
                    .max(max),
                )
            })
        });
        let port_position = std::array::from_fn(|p| {
            vrs(|k| {
                let axis = ["px", "py", "pz"][k];
                t.add(
                    Variable::param(
                        &format!("{}.{axis}", PORTS[p]),
                        d.ports[p][k],
                        "m",
                        "hinge point in the body frame",
                    )
                    .min(-MAX_REACH)
                    .max(MAX_REACH),
                )
            })
        });
        // read by tools that draw the element (the master's 3D playback)
        for ((name, what), size) in BODY_SIZE.into_iter().zip(d.size) {
            t.add(
                Variable::param(
                    name,
                    size,
                    "m",
                    &format!("body {what}: a box centred at the centre of mass, drawn by the 3D playback (not used by the dynamics)"),
                )
                .min(0.0)
                .max(2.0 * MAX_REACH),
            );
        }
        let ground = [
            t.add(
                Variable::param(
                    "ground.f",
                    d.ground.rolling_resistance,
                    "",
                    "rolling resistance coefficient f (0.10 firm ... 0.16 loose soil)",
                )
                .min(0.0)
                .max(1.0),
            ),
            t.add(
                Variable::param(
                    "ground.cone_index",
                    d.ground.cone_index,
                    "Pa",
                    "soil cone index CI (Brixius mobility number)",
                )
                .min(1e3),
            ),
            t.add(
                Variable::param(
                    "ground.amplitude",
                    d.ground.profile_amplitude,
                    "m",
                    "amplitude of the field micro-profile (0 = flat)",
                )
                .min(0.0)
                .max(0.5),
            ),
            t.add(
                Variable::param(
                    "ground.wavelength",
                    d.ground.profile_wavelength,
                    "m",
                    "wavelength of the field micro-profile",
                )
                .min(0.1),
            ),
        ];
        let max_step = t.add(
            Variable::param("max_step", 1e-3, "s", "largest internal RK4 step")
                .min(1e-6)
                .max(0.01),
        );
        let port_inputs = std::array::from_fn(|p| {
            Group::new(vrs(|k| {
                let (suffix, unit) = PORT_INPUTS[k];
                let what = if k < 3 { "force" } else { "moment" };
                t.add(Variable::input(
                    &format!("{}.{suffix}", PORTS[p]),
                    0.0,
                    unit,
                    &format!("{what} applied to this body at the hinge (world)"),
                ))
            }))
        });
        let body = Group::new(vrs(|k| {
            let (name, unit, desc) = BODY_OUTPUTS[k];
            t.add(Variable::output(name, unit, desc).in_group(OutputGroup::Body as u8))
        }));
        let port_outputs = std::array::from_fn(|p| {
            Group::new(vrs(|k| {
                let (suffix, unit, desc) = PORT_OUTPUTS[k];
                t.add(Variable::output(
                    &format!("{}.{suffix}", PORTS[p]),
                    unit,
                    &format!("hinge point {desc}"),
                ))
            }))
        });
        let wheel_outputs = std::array::from_fn(|w| {
            Group::new(vrs(|k| {
                let (suffix, unit, desc) = WHEEL_OUTPUTS[k];
                t.add(
                    Variable::output(
                        &format!("wheel[{}].{suffix}", w + 1),
                        unit,
                        &format!("{} wheel: {desc}", WHEEL_NAMES[w]),
                    )
                    .in_group(OutputGroup::Wheels as u8),
                )
            }))
        });
        ChassisVars {
            x0,
            y0,
            yaw0,
            v0,
            mass,
            inertia,
            h_cg,
            axle_x,
            track,
            axle_present,
            tires,
            port_position,
            ground,
            max_step,
            port_inputs,
            body,
            port_outputs,
            wheel_outputs,
        }
    }

    /// The chassis the parameters describe (free-rolling wheels, on the ground).
    pub fn chassis_params(&self, v: &Values) -> Result<ChassisParams, ElementError> {
        let [jxx, jyy, jzz, jxz] = self.inertia.map(|vr| v[vr]);
        let inertia = Mat3::new(jxx, 0.0, -jxz, 0.0, jyy, 0.0, -jxz, 0.0, jzz);
        if jxx * jzz <= jxz * jxz {
            return Err(ElementError::Inertia { jxx, jzz, jxz });
        }
        let h_cg = v[self.h_cg];
        let tire = |a: usize| {
            let mut tire = Tire::default();
            for (f, field) in TIRE_FIELDS.iter().enumerate() {
                (field.4)(&mut tire, v[self.tires[a][f]]);
            }
            tire
        };
        let tires = [tire(0), tire(1)];
        let wheels = std::array::from_fn(|w| {
            let axle = w / 2;
            let side = if w % 2 == 0 { 0.5 } else { -0.5 };
            let tire = tires[axle].clone();
            WheelSpec {
                position: Vec3::new(
                    v[self.axle_x[axle]],
                    side * v[self.track[axle]],
                    tire.radius - h_cg,
                ),
                tire,
                present: v.bool(self.axle_present[axle]),
            }
        });
        if !v.bool(self.axle_present[0]) && !v.bool(self.axle_present[1]) {
            return Err(ElementError::NoAxle);
        }
        Ok(ChassisParams {
            mass: v[self.mass],
            inertia,
            com: Vec3::zeros(),
            wheels,
            spin: SpinMap::independent(),
            ground: Ground {
                rolling_resistance: v[self.ground[0]],
                cone_index: v[self.ground[1]],
                profile_amplitude: v[self.ground[2]],
                profile_wavelength: v[self.ground[3]],
            },
            ground_contact: true,
            ports: self
                .port_position
                .map(|p| Vec3::new(v[p[0]], v[p[1]], v[p[2]])),
            max_step: v[self.max_step],
        })
    }

    /// Put the chassis at its initial pose.
    pub fn place(&self, chassis: &mut Chassis, v: &Values) {
        chassis.place(
            v[self.x0],
            v[self.y0],
            v[self.yaw0],
            v[self.v0],
            v[self.h_cg],
        );
    }

    #[inline]
    pub fn port_wrenches(&self, v: &Values) -> [Wrench; 2] {
        let wrench = |group: &Group<6>| {
            let p = group.read(v);
            Wrench {
                force: Vec3::new(p[0], p[1], p[2]),
                moment: Vec3::new(p[3], p[4], p[5]),
            }
        };
        // (written out: `map` over the array is a call, not inlined)
        [wrench(&self.port_inputs[0]), wrench(&self.port_inputs[1])]
    }

    /// Whether the element has its front (0) or rear (1) axle.
    pub fn axle_present(&self, v: &Values, axle: usize) -> bool {
        v.bool(self.axle_present[axle])
    }

    /// Write the common outputs of `groups` (bits of [`OutputGroup`]);
    /// `steer` is each wheel's steer angle. The ports' are written by
    /// [`Self::write_ports`], after every step.
    pub fn write_outputs(
        &self,
        chassis: &Chassis,
        steer: &[f64; WHEELS],
        v: &mut Values,
        groups: u32,
    ) {
        if OutputGroup::Body.is_in(groups) {
            self.write_body(chassis, &chassis.kinematics(), v);
        }
        if OutputGroup::Wheels.is_in(groups) {
            self.write_wheels(chassis, steer, v);
        }
    }

    /// Write the hinge ports' outputs (group 0: every step).
    pub fn write_ports(&self, chassis: &Chassis, v: &mut Values) {
        let kin = chassis.kinematics();
        let q = kin.rotation;
        for (p, outputs) in self.port_outputs.iter().enumerate() {
            let r = &chassis.params().ports[p];
            let (pos, vel) = kin.point_state(r);
            let w = kin.angular_velocity;
            let values = [
                pos.x, pos.y, pos.z, vel.x, vel.y, vel.z, q.w, q.i, q.j, q.k, w.x, w.y, w.z,
            ];
            outputs.write(v, values);
        }
    }

    fn write_body(&self, chassis: &Chassis, kin: &Kinematics, v: &mut Values) {
        let (roll, pitch, yaw) = chassis.euler();
        let (sin, cos) = yaw.sin_cos();
        let heading = Vec3::new(cos, sin, 0.0);
        let left = Vec3::new(-sin, cos, 0.0);
        let body = [
            kin.position.x,
            kin.position.y,
            kin.position.z,
            kin.velocity.x,
            kin.velocity.y,
            kin.velocity.z,
            roll,
            pitch,
            yaw,
            kin.angular_velocity.z,
            kin.velocity.dot(&heading),
            kin.velocity.dot(&left),
        ];
        self.body.write(v, body);
    }

    fn write_wheels(&self, chassis: &Chassis, steer: &[f64; WHEELS], v: &mut Values) {
        for ((wheel, outputs), steer) in chassis.wheels().iter().zip(&self.wheel_outputs).zip(steer)
        {
            let values = [
                wheel.omega,
                wheel.deflection,
                wheel.r_dyn,
                wheel.hub_height,
                wheel.fx,
                wheel.fy,
                wheel.fz,
                wheel.slip,
                *steer,
                wheel.hub.x,
                wheel.hub.y,
                wheel.hub.z,
            ];
            outputs.write(v, values);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_group_reads_and_writes_each_value_at_its_reference() {
        // consecutive references: one copy; others: one store each; both
        // put value i at vrs[i] and touch nothing else
        for vrs in [[2, 3, 4], [5, 1, 3]] {
            let group = Group::new(vrs.map(Vr));
            assert_eq!(group.start.is_some(), vrs == [2, 3, 4]);
            let mut v = Values(vec![-1.0; 7]);
            group.write(&mut v, [10.0, 11.0, 12.0]);
            let mut want = vec![-1.0; 7];
            for (i, vr) in vrs.iter().enumerate() {
                want[*vr as usize] = 10.0 + i as f64;
            }
            assert_eq!(v.0, want);
            assert_eq!(group.read(&v), [10.0, 11.0, 12.0]);
        }
    }
}
