//! The checked system: a layout whose every name is resolved against its
//! FMUs' interfaces. This is what the rest of the master consumes: the
//! coupling lays its buffers out from it, placement moves its elements,
//! observers name its columns, analyses vary it. It is made by
//! [`crate::check::resolve`] and depends only on the layout's specs and the
//! FMI schema.

use std::path::PathBuf;
use std::sync::Arc;

pub use fmi2_schema::VarType;
use fmi2_schema::{ModelDescription, ScalarVariable};

use crate::layout::{Diagnostic, HingeSpec, Layout, Shape};

/// One variable of one element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct VarId {
    pub element: usize,
    pub vr: u32,
    pub ty: VarType,
}

/// A typed value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// Parse a parameter's text as the declared type.
pub fn parse_value(text: &str, ty: VarType) -> Option<Value> {
    let t = text.trim();
    match ty {
        VarType::Real => t
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .map(Value::Real),
        VarType::Integer => t.parse::<i32>().ok().map(Value::Integer),
        VarType::Boolean => match t {
            "true" | "1" => Some(Value::Boolean(true)),
            "false" | "0" => Some(Value::Boolean(false)),
            _ => None,
        },
    }
}

/// The value references of one hinge port `P`: outputs `P.x .y .z`,
/// `P.vx .vy .vz`, optionally `P.qw .qx .qy .qz`; inputs `P.Fx .Fy .Fz`;
/// and for a rigid mount the rotational variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PortVrs {
    pub pos: [u32; 3],
    pub vel: [u32; 3],
    pub force: [u32; 3],
    /// The orientation, when the port has it: used to align headings at
    /// placement (required for rigid mounts, where it is also in `rigid`).
    pub quat: Option<[u32; 4]>,
    /// Present exactly for the ports of rigid mounts.
    pub rigid: Option<RigidVrs>,
}

/// What a rigid mount needs of a port beyond a ball hitch: outputs
/// `P.qw .qx .qy .qz`, `P.wx .wy .wz`, inputs `P.Mx .My .Mz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidVrs {
    pub quat: [u32; 4],
    pub omega: [u32; 3],
    pub moment: [u32; 3],
}

impl PortVrs {
    /// The outputs a step reads, in the order `PortState::from_slice` takes:
    /// `x y z vx vy vz` (and `qw qx qy qz wx wy wz` for a rigid mount).
    pub fn kinematics(&self) -> Vec<u32> {
        let mut vrs = [self.pos, self.vel].concat();
        if let Some(r) = &self.rigid {
            vrs.extend(r.quat);
            vrs.extend(r.omega);
        }
        vrs
    }

    /// The inputs the hinge sets: `Fx Fy Fz` (and `Mx My Mz`).
    pub fn wrench(&self) -> Vec<u32> {
        let mut vrs = self.force.to_vec();
        if let Some(r) = &self.rigid {
            vrs.extend(r.moment);
        }
        vrs
    }
}

/// The parameters the master sets to place an element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacementVrs {
    pub x0: u32,
    pub y0: u32,
    pub yaw0: Option<u32>,
    /// The layout sets yaw0 itself: placement keeps it.
    pub yaw0_given: bool,
}

#[derive(Debug, Clone)]
pub struct ResolvedElement {
    pub name: String,
    pub fmu: PathBuf,
    pub md: Arc<ModelDescription>,
    /// (value reference, value, variable name), in layout order.
    pub params: Vec<(u32, Value, String)>,
    /// The body mass (kg) as far as the layout or the FMU's start values
    /// tell it: a Real `mass`, `m` or `total_mass`.
    pub mass: Option<f64>,
    /// The smallest principal moment of inertia (kg m^2) as far as the
    /// layout or the start values tell it: Real `Jxx Jyy Jzz` (or `Ixx ...`).
    pub inertia: Option<f64>,
    /// The principal moments `Jxx Jyy Jzz` (kg m^2), likewise.
    pub inertia_axes: Option<[f64; 3]>,
    pub placement: Option<PlacementVrs>,
}

/// One end of a hinge: the element and its port.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HingeEnd {
    pub element: usize,
    pub port: PortVrs,
    /// The port's place in the body frame, `PORT.px .py .pz` (m), when
    /// the layout or the FMU's start values tell it: the lever arm the
    /// stability estimate needs.
    pub offset: Option<[f64; 3]>,
    /// The Real parameter `PORT.pz` (port height in the body frame), when
    /// the FMU has it and the layout does not set it: placement may raise
    /// or lower a follower's port to meet its leader's.
    pub pz: Option<u32>,
}

#[derive(Debug, Clone)]
pub struct ResolvedHinge {
    pub spec: HingeSpec,
    pub from: HingeEnd,
    pub to: HingeEnd,
}

impl ResolvedHinge {
    /// The port name (`D_hf`, ...) at the end on `element`.
    pub fn port_name(&self, element: usize) -> &str {
        if self.from.element == element {
            &self.spec.from.variable
        } else {
            &self.spec.to.variable
        }
    }
}

#[derive(Debug, Clone)]
pub struct ResolvedConnection {
    pub from: VarId,
    pub to: VarId,
    pub line: usize,
}

#[derive(Debug, Clone)]
pub struct ResolvedSignal {
    pub to: VarId,
    pub shape: Shape,
    pub line: usize,
}

/// What a hinge column records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HingeQuantity {
    /// Force on the `from` port, world frame, N.
    Fx,
    Fy,
    Fz,
    /// Moment on the `from` port (rigid mounts), N m.
    Mx,
    My,
    Mz,
    /// Distance between the two ports, m.
    Gap,
}

impl HingeQuantity {
    pub const ALL: [HingeQuantity; 7] = [
        HingeQuantity::Fx,
        HingeQuantity::Fy,
        HingeQuantity::Fz,
        HingeQuantity::Mx,
        HingeQuantity::My,
        HingeQuantity::Mz,
        HingeQuantity::Gap,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            HingeQuantity::Fx => "Fx",
            HingeQuantity::Fy => "Fy",
            HingeQuantity::Fz => "Fz",
            HingeQuantity::Mx => "Mx",
            HingeQuantity::My => "My",
            HingeQuantity::Mz => "Mz",
            HingeQuantity::Gap => "gap",
        }
    }

    /// A moment: recorded for rigid mounts only.
    pub fn is_moment(self) -> bool {
        matches!(
            self,
            HingeQuantity::Mx | HingeQuantity::My | HingeQuantity::Mz
        )
    }
}

/// One recorded column.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    Var {
        id: VarId,
        name: String,
    },
    Hinge {
        hinge: usize,
        quantity: HingeQuantity,
        name: String,
    },
}

impl Column {
    pub fn name(&self) -> &str {
        match self {
            Column::Var { name, .. } | Column::Hinge { name, .. } => name,
        }
    }

    /// Variable `v` of element `element` (named `ELEMENT.v`), if it has a
    /// value type the master can read.
    pub fn of_variable(element: usize, element_name: &str, v: &ScalarVariable) -> Option<Column> {
        Some(Column::Var {
            id: VarId {
                element,
                vr: v.value_reference,
                ty: v.var_type()?,
            },
            name: format!("{element_name}.{}", v.name),
        })
    }

    /// Quantity `q` of hinge `hinge` (named `HINGE.q`).
    pub fn of_hinge(hinge: usize, spec: &HingeSpec, quantity: HingeQuantity) -> Column {
        Column::Hinge {
            hinge,
            quantity,
            name: format!("{}.{}", spec.name, quantity.as_str()),
        }
    }
}

/// The stability limit of one hinge's explicit coupling at the layout's
/// macro step (see [`crate::coupling::stability`]).
#[derive(Debug, Clone, PartialEq)]
pub struct StepLimit {
    pub hinge: String,
    pub step: f64,
    /// Reduced mass, kg, when both masses are known: the effective one at
    /// the two ports, in the direction where it is smallest (lever arms
    /// and inertias counted, see [`crate::coupling::stability`]).
    pub reduced_mass: Option<f64>,
    /// Largest stable macro step of the translational spring-damper, s.
    pub h_max: f64,
    /// Same for a rigid mount's rotational spring-damper, with the reduced
    /// smallest principal moment of inertia `J` when known.
    pub h_max_rot: Option<f64>,
}

/// What a run will cost, as [`crate::check`] estimates it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Macro steps.
    pub steps: f64,
    /// Wall time, s, at the per-element step cost `master bench` measures
    /// for the shipped FMUs.
    pub wall: f64,
    /// Recorded rows.
    pub rows: f64,
    /// Size of the results CSV, bytes.
    pub csv_bytes: f64,
}

/// A layout checked against its FMUs, every name resolved.
#[derive(Debug, Clone)]
pub struct Resolved {
    pub layout: Layout,
    pub elements: Vec<ResolvedElement>,
    pub hinges: Vec<ResolvedHinge>,
    pub connections: Vec<ResolvedConnection>,
    pub signals: Vec<ResolvedSignal>,
    /// The recorded columns (after `time`).
    pub columns: Vec<Column>,
    /// Things worth telling that do not stop the run.
    pub warnings: Vec<Diagnostic>,
    /// Per hinge, the stability limit of its explicit coupling.
    pub stability: Vec<StepLimit>,
    /// What the run will cost (steps, wall time, CSV size).
    pub estimate: Option<Estimate>,
}

impl Resolved {
    /// Find a variable of an element by name.
    pub fn variable(&self, element: &str, name: &str) -> Option<(usize, &ScalarVariable)> {
        let i = self.elements.iter().position(|e| e.name == element)?;
        self.elements[i].md.variable(name).map(|v| (i, v))
    }
}
