//! The tractor: seed 000's John Deere 8345R.
//!
//! What makes it a tractor: Ackermann steering of the front wheels from the
//! `steer` input; a mechanical front-wheel drive whose front axle is geared to
//! the rear one with a lead (front tires run a few per cent faster), or
//! declutched (`mfwd` false: rear-wheel drive, free-rolling front wheels); and a
//! ground-speed governor that holds `speed_ref` within the engine's power and
//! the tires' traction.
//!
//! Default figures are estimates [E] where no source gives them (docs/machines.md): mass,
//! inertia, wheelbase, track and hitch positions are to be checked against the
//! 8345R spec sheet / Nebraska test.

#![forbid(unsafe_code)]

use element::{AxleDefaults, Defaults, Element, Physics};
use fmi2::{Log, ModelError, ModelInfo, Values, Variable, VariableTable, Vr};
use mechanics::math::{Matrix4, Vec3, Vector4};
use mechanics::{Chassis, ChassisParams, Ground, Inputs, SpinMap, Tire};
use serde::{Deserialize, Serialize};

/// Value references of the tractor's own variables.
pub struct TractorVars {
    steer: Vr,
    speed_ref: Vr,
    engine_power: Vr,
    efficiency: Vr,
    max_drive_force: Vr,
    kp: Vr,
    ki: Vr,
    ground_gain: Vr,
    max_accel: Vr,
    v0: Vr,
    lead: Vr,
    mfwd: Vr,
    drivetrain_inertia: Vr,
    drive_force: Vr,
    drive_power: Vr,
}

/// Tractor parameters it cannot run with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TractorError {
    #[error("axle_f.x - axle_r.x = {0} m: the front axle must be ahead of the rear")]
    Wheelbase(f64),
}

/// The tractor's own state: the governor.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Tractor {
    mass: f64,
    wheelbase: f64,
    track_front: f64,
    engine_power: f64,
    efficiency: f64,
    max_drive_force: f64,
    kp: f64,
    ki: f64,
    /// Bandwidth of the slip-velocity filter, 1/s.
    ground_gain: f64,
    /// Integral of the rim-speed error, m.
    integral: f64,
    /// Filtered slip velocity (rim speed - ground speed) added to the set point, m/s.
    slip_correction: f64,
    /// Largest rate of change of the speed set point, m/s^2.
    max_accel: f64,
    /// Speed set point, following speed_ref at most at max_accel, m/s.
    setpoint: f64,
    /// The drive force was at its force or power limit in the last step.
    limited: bool,
    /// Torque on the drivetrain coordinate (rear-axle equivalent), N m.
    torque: f64,
    /// Commanded drive force, N.
    drive_force: f64,
    drive_power: f64,
    /// The last `steer` input and its front wheel angles (two arc
    /// tangents and a tangent saved on each step the steer holds).
    #[serde(skip)]
    steering: Option<(f64, [f64; 2])>,
}

impl Physics for Tractor {
    type Vars = TractorVars;

    fn info() -> ModelInfo {
        ModelInfo {
            identifier: "tractor",
            name: "Tractor (John Deere 8345R)",
            description: "Tractor of a combined sowing unit: 6-DOF body on four tires, MFWD drivetrain, speed governor, hinge ports D_hf / D_hr",
            default_start: 0.0,
            default_stop: 30.0,
            default_step: 1e-3,
        }
    }

    fn defaults() -> Defaults {
        // 710/70R42 rear (group 48, R0 = 1.03 m) and 600/70R30 front (group 43,
        // R0 = 0.80 m): docs/machines.md. Stiffness from k = W/delta with the
        // ~0.07 m deflection seed 000 reports under these loads [D].
        let rear = Tire {
            radius: 1.03,
            width: 0.71,
            section_height: 0.497,
            stiffness: 620e3,
            damping: 4.0e3,
            spin_inertia: 110.0,
            ..Tire::default()
        };
        let front = Tire {
            radius: 0.80,
            width: 0.60,
            section_height: 0.42,
            stiffness: 500e3,
            damping: 3.5e3,
            spin_inertia: 45.0,
            ..Tire::default()
        };
        Defaults {
            mass: 16_000.0,
            inertia: [14_000.0, 40_000.0, 44_000.0, 0.0],
            h_cg: 1.25,
            // wheelbase 3.05 m, 45 % of the weight on the front axle [E]
            axles: [
                AxleDefaults {
                    x: 1.68,
                    track: 2.3,
                    tire: front,
                },
                AxleDefaults {
                    x: -1.37,
                    track: 2.3,
                    tire: rear,
                },
            ],
            // front hitch ahead of the front axle; drawbar 1.2 m behind the rear axle, 0.5 m high
            ports: [Vec3::new(3.2, 0.0, -0.6), Vec3::new(-2.57, 0.0, -0.75)],
            ground: Ground::default(),
            // hood and cab between the wheels, as one box; the drawbar sticks
            // out behind it [E]
            size: [4.8, 1.4, 1.6],
        }
    }

    fn declare(t: &mut VariableTable) -> TractorVars {
        TractorVars {
            steer: t.add(
                Variable::input(
                    "steer",
                    0.0,
                    "rad",
                    "front wheel angle (bicycle-equivalent; Ackermann per wheel)",
                )
                .min(-0.7)
                .max(0.7),
            ),
            speed_ref: t.add(
                Variable::input("speed_ref", 0.0, "m/s", "ground speed the governor holds")
                    .min(-10.0)
                    .max(15.0),
            ),
            engine_power: t.add(
                Variable::param("engine_power", 257e3, "W", "rated engine power (345 hp)").min(1.0),
            ),
            efficiency: t.add(
                Variable::param(
                    "drivetrain_efficiency",
                    0.85,
                    "",
                    "engine-to-axle efficiency",
                )
                .min(0.05)
                .max(1.0),
            ),
            max_drive_force: t.add(
                Variable::param(
                    "max_drive_force",
                    140e3,
                    "N",
                    "largest drive force the transmission delivers (low-speed torque limit)",
                )
                .min(1.0),
            ),
            kp: t.add(
                Variable::param(
                    "governor.kp",
                    6.0,
                    "Hz",
                    "proportional gain of the engine governor: drive force per rim-speed error, per unit tractor mass",
                )
                .min(0.0),
            ),
            ki: t.add(
                Variable::param(
                    "governor.ki",
                    4.0,
                    "1/s2",
                    "integral gain per unit tractor mass",
                )
                .min(0.0),
            ),
            ground_gain: t.add(
                Variable::param(
                    "governor.ground_gain",
                    0.3,
                    "Hz",
                    "bandwidth of the filter on the measured slip velocity (rim - ground speed) added to the rim-speed set point",
                )
                .min(0.0),
            ),
            max_accel: t.add(
                Variable::param(
                    "governor.max_accel",
                    1.0,
                    "m/s2",
                    "largest rate at which the speed set point follows speed_ref (acceleration setting)",
                )
                .min(0.01),
            ),
            v0: t.find("v0").expect("the common variables declare v0"),
            lead: t.add(
                Variable::param(
                    "mfwd_lead",
                    0.03,
                    "",
                    "front-axle lead of the mechanical front-wheel drive (0 ... 0.05)",
                )
                .min(-0.1)
                .max(0.1),
            ),
            mfwd: t.add(Variable::bool_param(
                "mfwd",
                true,
                "front axle driven (MFWD engaged); false declutches it: the front wheels roll freely on their own bearings, as seed 001's two-wheel-drive model has them",
            )),
            drivetrain_inertia: t.add(
                Variable::param(
                    "drivetrain_inertia",
                    6_000.0,
                    "kg.m2",
                    "engine and gearbox inertia seen at the rear axle",
                )
                .min(1e-3),
            ),
            drive_force: t.add(Variable::output(
                "drive_force",
                "N",
                "drive force the governor commands (rear-axle torque / rear radius)",
            )),
            drive_power: t.add(Variable::output(
                "drive_power",
                "W",
                "power delivered to the axles",
            )),
        }
    }

    fn configure(
        v: &TractorVars,
        values: &Values,
        chassis: &mut ChassisParams,
    ) -> Result<Self, ModelError> {
        let [fl, _, rl, _] = &chassis.wheels;
        let wheelbase = fl.position.x - rl.position.x;
        if wheelbase <= 0.1 {
            return Err(TractorError::Wheelbase(wheelbase).into());
        }
        // Spin coordinates q = (rear carrier, rear differential, front differential, unused):
        // rear wheels spin at q0 +- q1, front wheels at i q0 +- q2 with the MFWD
        // ratio i = (R_rear / R_front)(1 + lead): front and rear geared together.
        // Declutched, the front wheels spin on their own: q = (rear carrier,
        // rear differential, front left, front right).
        let ratio = rl.tire.radius / fl.tire.radius * (1.0 + values[v.lead]);
        let drivetrain = values[v.drivetrain_inertia];
        chassis.spin = if values.bool(v.mfwd) {
            #[rustfmt::skip]
            let g = Matrix4::new(
                ratio, 0.0, 1.0, 0.0,
                ratio, 0.0, -1.0, 0.0,
                1.0, 1.0, 0.0, 0.0,
                1.0, -1.0, 0.0, 0.0,
            );
            SpinMap {
                g,
                inertia: Vector4::new(drivetrain, 0.0, 0.0, 1.0),
            }
        } else {
            #[rustfmt::skip]
            let g = Matrix4::new(
                0.0, 0.0, 1.0, 0.0,
                0.0, 0.0, 0.0, 1.0,
                1.0, 1.0, 0.0, 0.0,
                1.0, -1.0, 0.0, 0.0,
            );
            SpinMap {
                g,
                inertia: Vector4::new(drivetrain, 0.0, 0.0, 0.0),
            }
        };
        Ok(Tractor {
            mass: chassis.mass,
            wheelbase,
            track_front: (fl.position.y - chassis.wheels[1].position.y).abs(),
            engine_power: values[v.engine_power],
            efficiency: values[v.efficiency],
            max_drive_force: values[v.max_drive_force],
            kp: values[v.kp],
            ki: values[v.ki],
            ground_gain: values[v.ground_gain],
            integral: 0.0,
            slip_correction: 0.0,
            max_accel: values[v.max_accel],
            setpoint: values[v.v0],
            limited: false,
            torque: 0.0,
            drive_force: 0.0,
            drive_power: 0.0,
            steering: None,
        })
    }

    fn prepare(
        &mut self,
        v: &TractorVars,
        values: &Values,
        chassis: &mut Chassis,
        inputs: &mut Inputs,
        step: f64,
        _log: &mut Log,
    ) -> Result<(), ModelError> {
        let steer = values[v.steer];
        let [left, right] = match self.steering {
            Some((last, angles)) if last == steer => angles,
            _ => {
                let angles = ackermann(steer, self.wheelbase, self.track_front);
                self.steering = Some((steer, angles));
                angles
            }
        };
        inputs.steer = [left, right, 0.0, 0.0];

        // Governor. The engine governor is a PI on the rim speed of the rear
        // axle (the drivetrain coordinate it drives, so the loop is collocated
        // and cannot excite the tire / drivetrain modes). Its set point is
        // the speed set point plus the tires' slip velocity, measured as rim
        // speed minus ground speed (radar) and low-pass filtered, so the
        // tractor holds `speed_ref` over the ground; being a measurement, not
        // an integral of the speed error, it cannot wind up while the unit
        // lags behind a ramp. The drive force is limited by the transmission
        // and by engine power.
        let speed_ref = values[v.speed_ref];
        let speed = chassis.kinematics().forward_speed();
        let r_rear = 0.5 * (chassis.wheel(2).r_dyn + chassis.wheel(3).r_dyn);
        let omega_axle = chassis.spin()[0];
        let rim_speed = omega_axle * r_rear;
        // the set point follows speed_ref at most at max_accel (the
        // transmission's acceleration setting)
        let dv = self.max_accel * step;
        let gap = speed_ref - self.setpoint;
        self.setpoint = if gap.abs() <= dv {
            speed_ref
        } else {
            self.setpoint + dv.copysign(gap)
        };
        // The filter holds while the set point moves faster than the unit can
        // follow or the drive is at its limit: the large slip of a hard
        // acceleration would otherwise linger and overshoot the speed. How
        // far the set point has arrived is phased in over the last
        // `ARRIVAL_BAND` of a step's climb (full filter up to 99 % of it,
        // none at a full climb), not decided by comparing the gap with the
        // climb exactly: a ramp at max_accel or an arrival after a whole
        // number of steps puts the gap on the climb to rounding, and the
        // last bit of the step size would switch the filter (issue 11).
        let arrival = ((1.0 - gap.abs() / dv) * (1.0 / ARRIVAL_BAND)).clamp(0.0, 1.0);
        if arrival > 0.0 && !self.limited {
            let filter = (self.ground_gain * step).min(1.0) * arrival;
            self.slip_correction += filter * ((rim_speed - speed) - self.slip_correction);
        }
        let error = self.setpoint + self.slip_correction - rim_speed;
        let demand = self.mass * (self.kp * error + self.ki * self.integral);
        let mut force = demand.clamp(-self.max_drive_force, self.max_drive_force);
        let available = self.efficiency * self.engine_power;
        if force * omega_axle * r_rear > available {
            force = available / (omega_axle * r_rear);
        }
        self.limited = force != demand;
        // anti-windup: integrate only while the command is not limited, or the error unwinds it
        if !self.limited || error * self.integral < 0.0 {
            self.integral += error * step;
        }
        self.torque = force * r_rear;
        self.drive_force = force;
        self.drive_power = self.torque * omega_axle;
        inputs.spin_torque = Vector4::new(self.torque, 0.0, 0.0, 0.0);
        Ok(())
    }

    fn outputs(&self, v: &TractorVars, _chassis: &Chassis, values: &mut Values, _groups: u32) {
        values[v.drive_force] = self.drive_force;
        values[v.drive_power] = self.drive_power;
    }
}

/// The share of a step's climb of the speed set point over which the slip
/// filter is phased in as the set point arrives (see `prepare`).
const ARRIVAL_BAND: f64 = 0.01;

/// The angles of the left and right front wheels for the bicycle-equivalent
/// steer angle `steer` (rad): Ackermann steering, each wheel pointing at the
/// turn centre on the rear axle's line, `wheelbase` behind the front axle
/// and `track` the distance between the front wheels. The inner wheel turns
/// more, for either sign of `steer`.
pub fn ackermann(steer: f64, wheelbase: f64, track: f64) -> [f64; 2] {
    let t = steer.tan();
    let (l, half) = (wheelbase, 0.5 * track);
    [(l * t).atan2(l - half * t), (l * t).atan2(l + half * t)]
}

pub type TractorModel = Element<Tractor>;

fmi2::export_fmu!(TractorModel);
