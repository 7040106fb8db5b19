//! The seeder: seed 000's John Deere 1895 air drill, 43 ft class.
//!
//! What makes it a seeder: the soil forces of its openers while the input
//! `lowered` is true, and the seed it asks for.
//!
//! - Gauge and press wheels are lumped into the common four wheels, as seed
//!   001's plane-parallel model lumps the drill's running gear.
//! - The hitch frame: `D_hf.px` is the hitch length, the distance from the
//!   centre of mass forward to the hinge at the end of the hitch frame (seed
//!   001's a4); there is no separate `hitch_length` variable, so the two can
//!   never disagree.
//! - Draft, in the form of ASAE D497 (ASABE Standards, D497.4/.7, *Agricultural
//!   Machinery Management Data*, Table 1):
//!   D = F_i (A + B v + C v^2) rows, with v the speed of the opener point (SI:
//!   D497's B and C per km/h convert as B_SI = 3.6 B, C_SI = 12.96 C). It acts
//!   at the opener point (`opener.x`, `opener.y` in the body frame,
//!   `opener.depth` below the ground under the unloaded tires, i.e. at body z =
//!   -h_cg - depth), opposite that point's horizontal velocity, and fades as
//!   tanh(v / 0.1 m/s) so it is continuous through standstill.
//!   With `draft.along_axis` it acts along the opener line instead (the
//!   body's heading on the ground), as seed 001's model has its working
//!   resistances.
//! - Lateral soil resistance of the opener line: with beta = atan2(v_y, |v_x|)
//!   the slip angle of the opener point's velocity against the opener line
//!   (body x on the ground), F_y = -r D tanh(c beta / r) across the line: linear
//!   (c D per rad) for small slip, saturating at r D. Openers cut the soil
//!   along their line and resist across it in proportion to how hard they
//!   engage it, which D measures [E: law and c, r are estimates].
//! - Lifted (`lowered` false): no soil forces, it only rolls.
//! - `seed_demand` = seeding_rate x working_width x forward speed (>= 0),
//!   only while lowered; wire it to the hopper's `seed_outflow`.
//!
//! Defaults [E] unless noted: mass, inertia, geometry and tires of the 1895
//! are not sourced (docs/machines.md: 30-43 ft, ~10-17 t). 52 rows at
//! 10 in (0.254 m) make the 13.2 m working width. draft.A = 300 N/row is
//! D497's grain drill with press wheels wider than 3.7 m (docs/machines.md: ~200-400
//! N/row, recalled, check D497.4); B = 0 as in D497; C = 8 N s^2/m^2 per row is
//! an estimate giving the drill a mild speed dependence (+17 % at 2.5 m/s).
//!
//! Seed 001's grain drill and its fertiliser distributor (whose coulters are
//! openers with a draft) are parameter sets of this FMU in
//! studies/seed001/*.xml and layouts/seed001-distributor-drill.xml: the
//! machines of seed 001's own model (fmu-seed001's defaults), listed with
//! their sources in docs/seed001.md; a test checks that they agree.

#![forbid(unsafe_code)]

use element::{
    AxleDefaults, Defaults, Element, OutputGroup, Param, Physics, declare_outputs, declare_params,
};
use fmi2::{Log, ModelError, ModelInfo, Values, Variable, VariableTable, Vr};
use mechanics::math::Vec3;
use mechanics::tire::tanh;
use mechanics::{Chassis, ChassisParams, Ground, Inputs, Kinematics, Tire, Wrench};
use serde::{Deserialize, Serialize};

const NAME: &str = "Seeder (John Deere 1895 air drill, 43 ft)";
const DESCRIPTION: &str = "Seeder (drill) of a combined sowing unit: 6-DOF body on four lumped gauge/press wheels, ASAE D497 opener draft and lateral soil resistance while lowered, seed_demand, hinge ports D_hf / D_hr";

/// Speed below which the soil forces fade to zero, m/s.
pub const SOIL_FADE_SPEED: f64 = 0.1;

/// Value references of the seeder's own variables.
pub struct SeederVars {
    lowered: Vr,
    rows: Vr,
    along_axis: Vr,
    draft: [Vr; 4],
    lateral: [Vr; 2],
    opener: [Vr; 3],
    seeding_rate: Vr,
    working_width: Vr,
    /// seed_demand, draft, soil_lateral
    outputs: [Vr; 3],
}

const DRAFT: [Param; 4] = [
    (
        "draft.A",
        300.0,
        "N",
        "ASAE D497 draft per row, constant term A",
        0.0,
    ),
    (
        "draft.B",
        0.0,
        "N.s/m",
        "ASAE D497 draft per row, speed term B (SI: 3.6 x D497's per km/h)",
        f64::NEG_INFINITY,
    ),
    (
        "draft.C",
        8.0,
        "N.s2/m2",
        "ASAE D497 draft per row, speed-squared term C (SI: 12.96 x D497's per (km/h)^2)",
        f64::NEG_INFINITY,
    ),
    (
        "draft.F",
        1.0,
        "",
        "ASAE D497 soil texture factor F_i (1 fine ... coarser soils lower)",
        0.0,
    ),
];

const LATERAL: [Param; 2] = [
    (
        "soil.lateral_coefficient",
        10.0,
        "1/rad",
        "lateral soil resistance of the opener line per unit draft per rad of slip angle",
        0.0,
    ),
    (
        "soil.lateral_ratio",
        1.0,
        "",
        "largest lateral soil resistance per unit draft",
        1e-3,
    ),
];

const OPENER: [Param; 3] = [
    (
        "opener.x",
        -0.5,
        "m",
        "opener point (where the soil forces act) along body x from the centre of mass",
        f64::NEG_INFINITY,
    ),
    (
        "opener.y",
        0.0,
        "m",
        "opener point along body y from the centre of mass",
        f64::NEG_INFINITY,
    ),
    (
        "opener.depth",
        0.05,
        "m",
        "working depth of the openers below the ground under the unloaded tires",
        0.0,
    ),
];

/// The soil model of the openers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Openers {
    pub rows: f64,
    /// D497 A (N), B (N s/m), C (N s^2/m^2) per row, and the texture factor F_i.
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub texture: f64,
    /// Lateral resistance per unit draft per rad, and its saturation ratio.
    pub lateral_coefficient: f64,
    pub lateral_ratio: f64,
    /// Opener point in the body frame, from the centre of mass, m.
    pub point: Vec3,
    /// Draft along the opener line (the body's heading on the ground)
    /// instead of against the opener point's velocity.
    pub along_axis: bool,
}

/// Soil forces at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SoilForces {
    /// Draft magnitude, N.
    pub draft: f64,
    /// Lateral resistance across the opener line (positive to the left), N.
    pub lateral: f64,
    /// Both, at the centre of mass (world).
    pub wrench: Wrench,
}

impl Openers {
    /// D497 draft at speed `v`, before the standstill fade, N.
    pub fn d497(&self, v: f64) -> f64 {
        self.texture * (self.a + self.b * v + self.c * v * v) * self.rows
    }

    #[inline]
    pub fn forces(&self, kin: &Kinematics) -> SoilForces {
        let vel = kin.point_velocity(&self.point);
        let horizontal = Vec3::new(vel.x, vel.y, 0.0);
        let speed = horizontal.norm();
        if speed < 1e-12 {
            return SoilForces::default();
        }
        let draft = self.d497(speed) * tanh(speed / SOIL_FADE_SPEED);
        // the body x axis, world: the rotation matrix's first column
        let x = kin.matrix().column(0);
        let ex = Vec3::new(x.x, x.y, 0.0).normalize();
        let ey = Vec3::new(-ex.y, ex.x, 0.0);
        let beta = horizontal.dot(&ey).atan2(horizontal.dot(&ex).abs());
        let r = self.lateral_ratio;
        let lateral = -r * draft * tanh(self.lateral_coefficient * beta / r);
        // the draft opposes the opener's motion, or (as seed 001's model has
        // its working resistances) the opener line's forward direction
        let against = if self.along_axis {
            ex * horizontal.dot(&ex).signum()
        } else {
            horizontal / speed
        };
        let force = -against * draft + ey * lateral;
        let arm = kin.point(&self.point) - kin.position;
        SoilForces {
            draft,
            lateral,
            wrench: Wrench {
                force,
                moment: arm.cross(&force),
            },
        }
    }
}

/// The seeder's own state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Seeder {
    pub openers: Openers,
    /// Seed per area, kg/m^2.
    seed_per_area: f64,
    working_width: f64,
    lowered: bool,
}

impl Seeder {
    /// Soil forces for the kinematics `kin` (zero while lifted).
    pub fn soil(&self, kin: &Kinematics) -> SoilForces {
        if self.lowered {
            self.openers.forces(kin)
        } else {
            SoilForces::default()
        }
    }

    /// Seed the openers place per second at the body's forward `speed`, kg/s.
    pub fn seed_demand(&self, speed: f64) -> f64 {
        if self.lowered {
            self.seed_per_area * self.working_width * speed.max(0.0)
        } else {
            0.0
        }
    }
}

impl Physics for Seeder {
    type Vars = SeederVars;

    fn info() -> ModelInfo {
        element::model_info("seeder", NAME, DESCRIPTION)
    }

    fn defaults() -> Defaults {
        // Lumped gauge (front pair) and press wheels (rear pair), ~33 kN each,
        // delta ~ 0.037 m [E].
        let wheel = Tire::sized(0.45, 0.40, 0.22).radial(900e3, 3.0e3).spin(8.0);
        let axle = |x: f64| AxleDefaults {
            x,
            track: 6.0,
            tire: wheel.clone(),
        };
        Defaults {
            mass: 13_500.0,
            // a 13 m x 8 m x 1.5 m frame, mass spread across the width [E]
            inertia: [150_000.0, 60_000.0, 200_000.0, 0.0],
            h_cg: 0.9,
            axles: [axle(1.0), axle(-1.5)],
            // hitch frame 6 m ahead of the centre of mass; rear hitch for a cart
            // behind [E]; both 0.43 m above the ground at static ride height,
            // as the tractor's drawbar
            ports: [Vec3::new(6.0, 0.0, -0.405), Vec3::new(-3.0, 0.0, -0.45)],
            ground: Ground::default(),
            // 40 ft (12.2 m) frame over the gauge and press wheels [E]
            size: [2.5, 12.2, 0.6],
        }
    }

    fn describe(name: &str) -> Option<&'static str> {
        Some(match name {
            "D_hf.px" => {
                "hitch length: the front hinge at the end of the hitch frame, ahead of the centre of mass (seed 001's a4)"
            }
            _ => return None,
        })
    }

    fn declare(t: &mut VariableTable) -> SeederVars {
        let vars = SeederVars {
            lowered: t.add(Variable::bool_input(
                "lowered",
                false,
                "openers in the soil: draft, lateral soil resistance and seed_demand (false: lifted, it only rolls)",
            )),
            rows: t.add(Variable::param("rows", 52.0, "", "number of opener rows").min(1.0)),
            along_axis: t.add(Variable::bool_param(
                "draft.along_axis",
                false,
                "draft along the opener line (the body's heading), as seed 001's working resistances; false: against the opener point's velocity",
            )),
            draft: declare_params(t, DRAFT),
            lateral: declare_params(t, LATERAL),
            opener: declare_params(t, OPENER),
            seeding_rate: t.add(
                Variable::param("seeding_rate", 100.0, "kg/ha", "seed per area sown").min(0.0),
            ),
            working_width: t.add(
                Variable::param("working_width", 13.2, "m", "working width of the openers")
                    .min(0.01),
            ),
            outputs: declare_outputs(
                t,
                [
                    (
                        "seed_demand",
                        "kg/s",
                        "seed the openers place: seeding_rate x working_width x forward speed (0 while lifted)",
                    ),
                    (
                        "draft",
                        "N",
                        "soil draft of the openers (against the opener point's velocity)",
                    ),
                    (
                        "soil_lateral",
                        "N",
                        "lateral soil resistance across the opener line (positive to the left)",
                    ),
                ],
            ),
        };
        // draft and soil_lateral, a group of their own (see `outputs`)
        let [_, draft, lateral] = vars.outputs;
        t.put_in_group(draft, SOIL_GROUP);
        t.put_in_group(lateral, SOIL_GROUP);
        vars
    }

    fn configure(
        v: &SeederVars,
        values: &Values,
        chassis: &mut ChassisParams,
    ) -> Result<Self, ModelError> {
        let [a, b, c, texture] = v.draft.map(|vr| values[vr]);
        let [lateral_coefficient, lateral_ratio] = v.lateral.map(|vr| values[vr]);
        let [x, y, depth] = v.opener.map(|vr| values[vr]);
        // body z of the ground under the unloaded tires is -h_cg = hub z - R0
        let wheel = &chassis.wheels[0];
        let ground_z = wheel.position.z - wheel.tire.radius;
        Ok(Seeder {
            openers: Openers {
                rows: values[v.rows],
                a,
                b,
                c,
                texture,
                lateral_coefficient,
                lateral_ratio,
                point: Vec3::new(x, y, ground_z - depth),
                along_axis: values.bool(v.along_axis),
            },
            // kg/ha -> kg/m^2
            seed_per_area: values[v.seeding_rate] * 1e-4,
            working_width: values[v.working_width],
            lowered: values.bool(v.lowered),
        })
    }

    fn prepare(
        &mut self,
        v: &SeederVars,
        values: &Values,
        _chassis: &mut Chassis,
        _inputs: &mut Inputs,
        _step: f64,
        _log: &mut Log,
    ) -> Result<(), ModelError> {
        self.lowered = values.bool(v.lowered);
        Ok(())
    }

    fn body_wrench(&self, kin: &Kinematics) -> Wrench {
        self.soil(kin).wrench
    }

    fn outputs(&self, v: &SeederVars, chassis: &Chassis, values: &mut Values, groups: u32) {
        let kin = chassis.kinematics();
        let [demand, draft, lateral] = v.outputs;
        if OutputGroup::Own.is_in(groups) {
            values[demand] = self.seed_demand(kin.forward_speed());
        }
        // the soil forces at the state (the opener's kinematics, two tanh)
        // only when read: a layout that connects the seed demand reads that
        // every step
        if groups & fmi2::group_bit(SOIL_GROUP) != 0 {
            let soil = self.soil(&kin);
            values[draft] = soil.draft;
            values[lateral] = soil.lateral;
        }
    }
}

/// The output group of the soil forces (`draft`, `soil_lateral`).
const SOIL_GROUP: u8 = OutputGroup::FIRST_OWN;

pub type SeederModel = Element<Seeder>;

fmi2::export_fmu!(SeederModel);
