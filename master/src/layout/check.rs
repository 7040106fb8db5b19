//! Checking a layout against the FMUs' interfaces, before anything runs, and
//! resolving every name to a value reference.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2_schema::{Causality, ModelDescription, ScalarVariable, Variability, VariableKind};

use super::{Diagnostic, HingeKind, HingeSpec, Layout, LayoutError, Shape, VarRef};
use crate::coupling::stability::{self, Verdict};

/// The types the master moves between elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

impl VarType {
    pub fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        }
    }
}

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

/// The value references of one hinge port `P`: outputs `P.x .y .z`,
/// `P.vx .vy .vz`, `P.qw .qx .qy .qz`, `P.wx .wy .wz`; inputs `P.Fx .Fy .Fz`,
/// `P.Mx .My .Mz`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PortVrs {
    pub pos: [u32; 3],
    pub vel: [u32; 3],
    /// Orientation and angular velocity: required for rigid mounts, used
    /// (when present) to align headings at placement.
    pub quat: Option<[u32; 4]>,
    pub omega: Option<[u32; 3]>,
    pub force: [u32; 3],
    /// Required for rigid mounts.
    pub moment: Option<[u32; 3]>,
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
    pub placement: Option<PlacementVrs>,
}

#[derive(Debug, Clone)]
pub struct ResolvedHinge {
    pub spec: HingeSpec,
    pub from: (usize, PortVrs),
    pub to: (usize, PortVrs),
    /// The Real parameters `PORT.pz` (port height in the body frame) of the
    /// `from` and `to` ports, when the FMU has them and the layout does not
    /// set them: placement may raise or lower a follower's port to meet its
    /// leader's.
    pub from_pz: Option<u32>,
    pub to_pz: Option<u32>,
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
    /// Index into a hinge's state `[Fx Fy Fz Mx My Mz gap]`.
    pub fn index(self) -> usize {
        self as usize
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
    /// Per hinge, the stability assessment of its explicit coupling.
    pub stability: Vec<stability::Assessment>,
}

impl Resolved {
    /// Find a variable of an element by name.
    pub fn variable(&self, element: &str, name: &str) -> Option<(usize, &ScalarVariable)> {
        let i = self.elements.iter().position(|e| e.name == element)?;
        self.elements[i].md.variable(name).map(|v| (i, v))
    }
}

fn var_type(v: &ScalarVariable) -> Option<VarType> {
    match v.kind {
        VariableKind::Real(_) => Some(VarType::Real),
        VariableKind::Integer(_) | VariableKind::Enumeration(_) => Some(VarType::Integer),
        VariableKind::Boolean(_) => Some(VarType::Boolean),
        VariableKind::String(_) => None,
    }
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

/// Glob with `*` matching any run of characters.
pub fn glob_match(pattern: &str, text: &str) -> bool {
    let p = pattern.as_bytes();
    let t = text.as_bytes();
    let (mut pi, mut ti) = (0, 0);
    let (mut star, mut mark) = (None, 0);
    while ti < t.len() {
        if pi < p.len() && p[pi] == b'*' {
            star = Some(pi);
            mark = ti;
            pi += 1;
        } else if pi < p.len() && p[pi] == t[ti] {
            pi += 1;
            ti += 1;
        } else if let Some(s) = star {
            pi = s + 1;
            mark += 1;
            ti = mark;
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == b'*' {
        pi += 1;
    }
    pi == p.len()
}

/// What drives an input, for "driven twice" errors.
struct Driver {
    line: usize,
    what: String,
}

struct Checker<'a> {
    file: &'a Path,
    errors: Vec<Diagnostic>,
    warnings: Vec<Diagnostic>,
}

impl Checker<'_> {
    fn err(&mut self, line: usize, element: Option<&str>, variable: Option<&str>, msg: String) {
        self.errors.push(self.diag(line, element, variable, msg));
    }
    fn warn(&mut self, line: usize, element: Option<&str>, variable: Option<&str>, msg: String) {
        let d = self.diag(line, element, variable, msg);
        self.warnings.push(d);
    }
    fn diag(
        &self,
        line: usize,
        element: Option<&str>,
        variable: Option<&str>,
        msg: String,
    ) -> Diagnostic {
        Diagnostic {
            file: self.file.to_path_buf(),
            line: Some(line),
            element: element.map(str::to_string),
            variable: variable.map(str::to_string),
            message: msg,
        }
    }
}

/// Check `layout` against its FMUs' interfaces, which `describe` provides
/// for an FMU path (the CLI opens the FMU; tests hand in mock descriptions).
/// A missing FMU file is reported before `describe` is asked.
pub fn resolve(
    layout: &Layout,
    describe: &mut dyn FnMut(&Path) -> Result<Arc<ModelDescription>, String>,
) -> Result<Resolved, LayoutError> {
    let mut ck = Checker {
        file: &layout.path,
        errors: Vec::new(),
        warnings: Vec::new(),
    };
    // ---- elements and their FMUs
    let mut cache: HashMap<PathBuf, Result<Arc<ModelDescription>, String>> = HashMap::new();
    let mut mds: Vec<Option<Arc<ModelDescription>>> = Vec::new();
    for e in &layout.elements {
        let md = if !e.fmu.exists() {
            ck.err(
                e.line,
                Some(&e.name),
                None,
                format!("FMU file not found: {}", e.fmu.display()),
            );
            None
        } else {
            let r = cache
                .entry(e.fmu.clone())
                .or_insert_with(|| describe(&e.fmu))
                .clone();
            match r {
                Ok(md) => {
                    if md.co_simulation.is_none() {
                        ck.err(
                            e.line,
                            Some(&e.name),
                            None,
                            format!("{} does not support co-simulation", e.fmu.display()),
                        );
                    }
                    Some(md)
                }
                Err(msg) => {
                    ck.err(e.line, Some(&e.name), None, msg);
                    None
                }
            }
        };
        mds.push(md);
    }
    let elem_index = |name: &str| layout.elements.iter().position(|e| e.name == name);

    // Look up `r` (element.variable); report unknown element / variable at `line`.
    let lookup =
        |ck: &mut Checker<'_>, r: &VarRef, line: usize| -> Option<(usize, ScalarVariable)> {
            let Some(i) = elem_index(&r.element) else {
                let known: Vec<&str> = layout.elements.iter().map(|e| e.name.as_str()).collect();
                ck.err(
                    line,
                    Some(&r.element),
                    Some(&r.variable),
                    format!("unknown element (the layout has: {})", known.join(", ")),
                );
                return None;
            };
            let md = mds[i].as_ref()?; // FMU error already reported
            match md.variable(&r.variable) {
                Some(v) => Some((i, v.clone())),
                None => {
                    ck.err(
                        line,
                        Some(&r.element),
                        Some(&r.variable),
                        format!("unknown variable of {}", layout.elements[i].fmu.display()),
                    );
                    None
                }
            }
        };

    // ---- parameters
    let mut elements = Vec::new();
    for (i, e) in layout.elements.iter().enumerate() {
        let mut params = Vec::new();
        if let Some(md) = &mds[i] {
            for p in &e.params {
                let Some(v) = md.variable(&p.name) else {
                    ck.err(
                        p.line,
                        Some(&e.name),
                        Some(&p.name),
                        format!("unknown variable of {}", e.fmu.display()),
                    );
                    continue;
                };
                let settable = match v.causality {
                    Causality::Parameter => v.variability != Variability::Constant,
                    // FMI 2.0 lets a master set the start value of an input too
                    Causality::Input => true,
                    _ => false,
                };
                if !settable {
                    ck.err(
                        p.line,
                        Some(&e.name),
                        Some(&p.name),
                        format!(
                            "cannot be set: it is {} ({}), not a parameter",
                            v.causality, v.variability
                        ),
                    );
                    continue;
                }
                let Some(ty) = var_type(v) else {
                    ck.err(
                        p.line,
                        Some(&e.name),
                        Some(&p.name),
                        "String variables are not supported".into(),
                    );
                    continue;
                };
                match parse_value(&p.value, ty) {
                    Some(val) => params.push((v.value_reference, val, p.name.clone())),
                    None => ck.err(
                        p.line,
                        Some(&e.name),
                        Some(&p.name),
                        format!("value \"{}\" is not a valid {}", p.value, ty.as_str()),
                    ),
                }
            }
        }
        let real_value = |n: &str| -> Option<f64> {
            let v = mds[i].as_ref()?.variable(n)?;
            if var_type(v) != Some(VarType::Real) {
                return None;
            }
            match params.iter().find(|(vr, _, _)| *vr == v.value_reference) {
                Some((_, Value::Real(x), _)) => Some(*x),
                _ => v.start_value(),
            }
        };
        let mass = ["mass", "total_mass", "m"]
            .iter()
            .find_map(|n| real_value(n));
        let inertia = [["Jxx", "Jyy", "Jzz"], ["Ixx", "Iyy", "Izz"]]
            .iter()
            .find_map(|names| {
                let j: Vec<f64> = names.iter().filter_map(|n| real_value(n)).collect();
                (j.len() == 3).then(|| j.iter().copied().fold(f64::INFINITY, f64::min))
            });
        let placement = mds[i].as_ref().and_then(|md| {
            let real_param = |n: &str| {
                md.variable(n)
                    .filter(|v| {
                        v.causality == Causality::Parameter && var_type(v) == Some(VarType::Real)
                    })
                    .map(|v| v.value_reference)
            };
            Some(PlacementVrs {
                x0: real_param("x0")?,
                y0: real_param("y0")?,
                yaw0: real_param("yaw0"),
                yaw0_given: e.params.iter().any(|p| p.name == "yaw0"),
            })
        });
        elements.push(ResolvedElement {
            name: e.name.clone(),
            fmu: e.fmu.clone(),
            md: mds[i].clone().unwrap_or_else(|| Arc::new(empty_md())),
            params,
            mass,
            inertia,
            placement,
        });
    }

    let mut drivers: HashMap<VarId, Driver> = HashMap::new();
    let mut drive = |ck: &mut Checker<'_>, id: VarId, r: &VarRef, line: usize, what: String| {
        if let Some(prev) = drivers.get(&id) {
            ck.err(
                line,
                Some(&r.element),
                Some(&r.variable),
                format!(
                    "input driven twice: by {what} and by {} at line {}",
                    prev.what, prev.line
                ),
            );
        } else {
            drivers.insert(id, Driver { line, what });
        }
    };

    // ---- hinges
    let mut hinges = Vec::new();
    for h in &layout.hinges {
        let mut ports = Vec::new();
        for r in [&h.from, &h.to] {
            let Some(i) = elem_index(&r.element) else {
                let known: Vec<&str> = layout.elements.iter().map(|e| e.name.as_str()).collect();
                ck.err(
                    h.line,
                    Some(&r.element),
                    Some(&r.variable),
                    format!("unknown element (the layout has: {})", known.join(", ")),
                );
                continue;
            };
            let Some(md) = &mds[i] else { continue };
            match port_vrs(md, &r.variable, h.kind) {
                Ok(p) => ports.push((i, p, r)),
                Err(missing) => ck.err(
                    h.line,
                    Some(&r.element),
                    Some(&r.variable),
                    format!(
                        "the element has no {} port '{}': missing Real {}",
                        if h.kind == HingeKind::Rigid {
                            "rigid-mount"
                        } else {
                            "hinge"
                        },
                        r.variable,
                        missing.join(", ")
                    ),
                ),
            }
        }
        if ports.len() != 2 {
            continue;
        }
        for (i, p, r) in &ports {
            let mut inputs: Vec<u32> = p.force.to_vec();
            if h.kind == HingeKind::Rigid {
                inputs.extend(p.moment.unwrap_or_default());
            }
            for vr in inputs {
                let id = VarId {
                    element: *i,
                    vr,
                    ty: VarType::Real,
                };
                let name = mds[*i]
                    .as_ref()
                    .and_then(|md| {
                        md.model_variables
                            .variables
                            .iter()
                            .find(|v| v.value_reference == vr && var_type(v) == Some(VarType::Real))
                    })
                    .map(|v| v.name.clone())
                    .unwrap_or_default();
                let vref = VarRef {
                    element: r.element.clone(),
                    variable: name,
                };
                drive(&mut ck, id, &vref, h.line, format!("hinge '{}'", h.name));
            }
        }
        let pz = |i: usize, port: &str| -> Option<u32> {
            let name = format!("{port}.pz");
            if layout.elements[i].params.iter().any(|p| p.name == name) {
                return None;
            }
            let v = mds[i].as_ref()?.variable(&name)?;
            (v.causality == Causality::Parameter && var_type(v) == Some(VarType::Real))
                .then_some(v.value_reference)
        };
        hinges.push(ResolvedHinge {
            spec: h.clone(),
            from: (ports[0].0, ports[0].1),
            to: (ports[1].0, ports[1].1),
            from_pz: pz(ports[0].0, &h.from.variable),
            to_pz: pz(ports[1].0, &h.to.variable),
        });
    }

    // ---- connections
    let mut connections = Vec::new();
    for c in &layout.connections {
        let from = lookup(&mut ck, &c.from, c.line);
        let to = lookup(&mut ck, &c.to, c.line);
        let (Some((fi, fv)), Some((ti, tv))) = (from, to) else {
            continue;
        };
        let fc = fv.causality;
        let tc = tv.causality;
        let mut ok = true;
        if tc == Causality::Output && fc == Causality::Output {
            ck.err(
                c.line,
                Some(&c.to.element),
                Some(&c.to.variable),
                format!(
                    "output-to-output connection: {} and {} are both outputs",
                    c.from, c.to
                ),
            );
            ok = false;
        } else if fc == Causality::Input && tc == Causality::Input {
            ck.err(
                c.line,
                Some(&c.from.element),
                Some(&c.from.variable),
                format!(
                    "input-to-input connection: {} and {} are both inputs",
                    c.from, c.to
                ),
            );
            ok = false;
        } else {
            if fc != Causality::Output {
                ck.err(
                    c.line,
                    Some(&c.from.element),
                    Some(&c.from.variable),
                    format!("'from' must be an output, {} is {fc}", c.from),
                );
                ok = false;
            }
            if tc != Causality::Input {
                ck.err(
                    c.line,
                    Some(&c.to.element),
                    Some(&c.to.variable),
                    format!("'to' must be an input, {} is {tc}", c.to),
                );
                ok = false;
            }
        }
        let (fty, tty) = (var_type(&fv), var_type(&tv));
        if fty.is_none() || tty.is_none() {
            ck.err(
                c.line,
                Some(&c.to.element),
                Some(&c.to.variable),
                "String connections are not supported".into(),
            );
            continue;
        }
        let (fty, tty) = (fty.unwrap_or(VarType::Real), tty.unwrap_or(VarType::Real));
        if fty != tty {
            ck.err(
                c.line,
                Some(&c.to.element),
                Some(&c.to.variable),
                format!(
                    "type mismatch: {} is {}, {} is {}",
                    c.from,
                    fty.as_str(),
                    c.to,
                    tty.as_str()
                ),
            );
            ok = false;
        }
        if let Err(msg) = units_agree(mds[fi].as_deref(), &fv, mds[ti].as_deref(), &tv) {
            ck.err(
                c.line,
                Some(&c.to.element),
                Some(&c.to.variable),
                format!("unit mismatch: {} vs {}: {msg}", c.from, c.to),
            );
            ok = false;
        }
        if !ok {
            continue;
        }
        let to_id = VarId {
            element: ti,
            vr: tv.value_reference,
            ty: tty,
        };
        drive(
            &mut ck,
            to_id,
            &c.to,
            c.line,
            format!("the connection from {}", c.from),
        );
        connections.push(ResolvedConnection {
            from: VarId {
                element: fi,
                vr: fv.value_reference,
                ty: fty,
            },
            to: to_id,
            line: c.line,
        });
    }

    // ---- signals
    let mut signals = Vec::new();
    for s in &layout.signals {
        let Some((ti, tv)) = lookup(&mut ck, &s.to, s.line) else {
            continue;
        };
        if tv.causality != Causality::Input {
            ck.err(
                s.line,
                Some(&s.to.element),
                Some(&s.to.variable),
                format!("a signal drives an input; {} is {}", s.to, tv.causality),
            );
            continue;
        }
        let Some(ty) = var_type(&tv) else {
            ck.err(
                s.line,
                Some(&s.to.element),
                Some(&s.to.variable),
                "String inputs are not supported".into(),
            );
            continue;
        };
        if let Some(unit) = &s.unit
            && tv.unit() != Some(unit.as_str())
        {
            ck.err(
                s.line,
                Some(&s.to.element),
                Some(&s.to.variable),
                format!(
                    "unit mismatch: the signal is in '{unit}', the input in '{}'",
                    tv.unit().unwrap_or("(none)")
                ),
            );
            continue;
        }
        let id = VarId {
            element: ti,
            vr: tv.value_reference,
            ty,
        };
        drive(&mut ck, id, &s.to, s.line, "a signal".to_string());
        signals.push(ResolvedSignal {
            to: id,
            shape: s.shape.clone(),
            line: s.line,
        });
    }

    // ---- placement needs x0/y0 on every element that may follow another
    for h in &hinges {
        for i in [h.from.0, h.to.0] {
            if elements[i].placement.is_none() && mds[i].is_some() {
                ck.warn(
                    h.spec.line,
                    Some(&elements[i].name),
                    None,
                    "no Real parameters x0, y0: the master cannot move it to close this hinge"
                        .into(),
                );
            }
        }
    }

    // ---- recorded columns
    let columns = record_columns(layout, &elements, &hinges, &mds, &mut ck);

    // ---- stability of the explicit coupling
    let mut assessments = Vec::new();
    for h in &hinges {
        let (e1, e2) = (&elements[h.from.0], &elements[h.to.0]);
        let a = stability::assess(
            &h.spec,
            layout.run.step,
            (e1.mass, e2.mass),
            (e1.inertia, e2.inertia),
        );
        match &a.verdict {
            Verdict::Stable => {}
            Verdict::Marginal(msg) => ck.warn(
                h.spec.line,
                None,
                None,
                format!("hinge '{}': {msg}", h.spec.name),
            ),
            Verdict::Unstable(msg) => ck.err(
                h.spec.line,
                None,
                None,
                format!("hinge '{}': {msg}", h.spec.name),
            ),
        }
        assessments.push(a);
    }

    if !ck.errors.is_empty() {
        return Err(LayoutError(ck.errors));
    }
    Ok(Resolved {
        layout: layout.clone(),
        elements,
        hinges,
        connections,
        signals,
        columns,
        warnings: ck.warnings,
        stability: assessments,
    })
}

fn empty_md() -> ModelDescription {
    ModelDescription {
        fmi_version: "2.0".into(),
        model_name: String::new(),
        guid: String::new(),
        description: None,
        author: None,
        version: None,
        license: None,
        generation_tool: None,
        variable_naming_convention: None,
        number_of_event_indicators: None,
        model_exchange: None,
        co_simulation: None,
        unit_definitions: None,
        log_categories: None,
        default_experiment: None,
        model_variables: Default::default(),
        model_structure: Default::default(),
    }
}

/// The port's value references, or the names of the missing variables.
pub fn port_vrs(
    md: &ModelDescription,
    port: &str,
    kind: HingeKind,
) -> Result<PortVrs, Vec<String>> {
    let mut missing = Vec::new();
    let mut get = |suffix: &str, causality: Causality, required: bool| -> u32 {
        let name = format!("{port}.{suffix}");
        match md.variable(&name) {
            Some(v) if v.causality == causality && var_type(v) == Some(VarType::Real) => {
                v.value_reference
            }
            _ => {
                if required {
                    missing.push(format!("{causality} {name}"));
                }
                u32::MAX
            }
        }
    };
    use Causality::{Input, Output};
    let rigid = kind == HingeKind::Rigid;
    let pos = [
        get("x", Output, true),
        get("y", Output, true),
        get("z", Output, true),
    ];
    let vel = [
        get("vx", Output, true),
        get("vy", Output, true),
        get("vz", Output, true),
    ];
    let quat = [
        get("qw", Output, rigid),
        get("qx", Output, rigid),
        get("qy", Output, rigid),
        get("qz", Output, rigid),
    ];
    let omega = [
        get("wx", Output, rigid),
        get("wy", Output, rigid),
        get("wz", Output, rigid),
    ];
    let force = [
        get("Fx", Input, true),
        get("Fy", Input, true),
        get("Fz", Input, true),
    ];
    let moment = [
        get("Mx", Input, rigid),
        get("My", Input, rigid),
        get("Mz", Input, rigid),
    ];
    if !missing.is_empty() {
        return Err(missing);
    }
    let all = |a: &[u32]| a.iter().all(|&v| v != u32::MAX);
    Ok(PortVrs {
        pos,
        vel,
        quat: all(&quat).then_some(quat),
        omega: all(&omega).then_some(omega),
        force,
        moment: all(&moment).then_some(moment),
    })
}

/// Compare the declared units of two connected Real variables: equal names,
/// or unit definitions with the same base units, factor and offset.
fn units_agree(
    fmd: Option<&ModelDescription>,
    fv: &ScalarVariable,
    tmd: Option<&ModelDescription>,
    tv: &ScalarVariable,
) -> Result<(), String> {
    let (Some(fu), Some(tu)) = (fv.unit(), tv.unit()) else {
        return Ok(()); // undeclared on one side: nothing to compare
    };
    if fu == tu {
        return Ok(());
    }
    let fb = fmd
        .and_then(|m| m.unit(fu))
        .and_then(|u| u.base_unit.clone());
    let tb = tmd
        .and_then(|m| m.unit(tu))
        .and_then(|u| u.base_unit.clone());
    match (fb, tb) {
        (Some(a), Some(b))
            if a.kg == b.kg
                && a.m == b.m
                && a.s == b.s
                && a.a == b.a
                && a.k == b.k
                && a.mol == b.mol
                && a.cd == b.cd
                && a.rad == b.rad
                && a.factor.unwrap_or(1.0) == b.factor.unwrap_or(1.0)
                && a.offset.unwrap_or(0.0) == b.offset.unwrap_or(0.0) =>
        {
            Ok(())
        }
        _ => Err(format!("'{fu}' is not '{tu}'")),
    }
}

fn record_columns(
    layout: &Layout,
    elements: &[ResolvedElement],
    hinges: &[ResolvedHinge],
    mds: &[Option<Arc<ModelDescription>>],
    ck: &mut Checker<'_>,
) -> Vec<Column> {
    // candidates for patterns: outputs and inputs of every element, then the
    // hinge quantities
    let mut candidates: Vec<Column> = Vec::new();
    for (i, e) in elements.iter().enumerate() {
        let Some(md) = &mds[i] else { continue };
        for v in &md.model_variables.variables {
            if !matches!(v.causality, Causality::Output | Causality::Input) {
                continue;
            }
            if let Some(ty) = var_type(v) {
                candidates.push(Column::Var {
                    id: VarId {
                        element: i,
                        vr: v.value_reference,
                        ty,
                    },
                    name: format!("{}.{}", e.name, v.name),
                });
            }
        }
    }
    for (k, h) in hinges.iter().enumerate() {
        for q in HingeQuantity::ALL {
            let rot = matches!(q, HingeQuantity::Mx | HingeQuantity::My | HingeQuantity::Mz);
            if rot && h.spec.kind == HingeKind::Ball {
                continue;
            }
            candidates.push(Column::Hinge {
                hinge: k,
                quantity: q,
                name: format!("{}.{}", h.spec.name, q.as_str()),
            });
        }
    }
    let line = layout.run.record.line.or(layout.run.line).unwrap_or(1);
    let Some(patterns) = &layout.run.record.patterns else {
        return candidates
            .into_iter()
            .filter(|c| match c {
                Column::Var { id, .. } => mds[id.element]
                    .as_ref()
                    .and_then(|md| {
                        md.model_variables
                            .variables
                            .iter()
                            .find(|v| v.value_reference == id.vr && var_type(v) == Some(id.ty))
                    })
                    .is_some_and(|v| v.causality == Causality::Output),
                Column::Hinge { .. } => true,
            })
            .collect();
    };
    let mut out: Vec<Column> = Vec::new();
    for p in patterns {
        let before = out.len();
        if p.contains('*') {
            for c in &candidates {
                if glob_match(p, c.name()) && !out.iter().any(|o| o.name() == c.name()) {
                    out.push(c.clone());
                }
            }
        } else if let Some(c) = candidates.iter().find(|c| c.name() == p) {
            if !out.iter().any(|o| o.name() == p) {
                out.push(c.clone());
            }
            continue;
        } else {
            // any variable by its exact name (parameters, locals too)
            match VarRef::parse(p) {
                None => ck.err(
                    line,
                    None,
                    Some(p),
                    "recorded names are 'element.variable' or patterns with '*'".into(),
                ),
                Some(r) => match elements.iter().position(|e| e.name == r.element) {
                    None => ck.err(
                        line,
                        Some(&r.element),
                        Some(&r.variable),
                        "unknown element in <record>".into(),
                    ),
                    Some(i) => match mds[i].as_ref().map(|md| md.variable(&r.variable)) {
                        None => {}
                        Some(None) => ck.err(
                            line,
                            Some(&r.element),
                            Some(&r.variable),
                            "unknown variable in <record>".into(),
                        ),
                        Some(Some(v)) => match var_type(v) {
                            None => ck.err(
                                line,
                                Some(&r.element),
                                Some(&r.variable),
                                "String variables cannot be recorded".into(),
                            ),
                            Some(ty) => {
                                if !out.iter().any(|o| o.name() == p) {
                                    out.push(Column::Var {
                                        id: VarId {
                                            element: i,
                                            vr: v.value_reference,
                                            ty,
                                        },
                                        name: p.clone(),
                                    });
                                }
                            }
                        },
                    },
                },
            }
            continue;
        }
        // (an element whose FMU could not be read may be what it would match)
        let all_known = mds.iter().all(Option::is_some);
        if all_known && out.len() == before && !candidates.iter().any(|c| glob_match(p, c.name())) {
            ck.err(
                line,
                None,
                Some(p),
                "the pattern matches no input, output or hinge quantity".into(),
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globbing() {
        assert!(glob_match("tractor.*", "tractor.x"));
        assert!(glob_match("*.speed", "hopper.speed"));
        assert!(!glob_match("*.speed", "hopper.speed_ref"));
        assert!(glob_match("*wheel[*].omega", "tractor.wheel[2].omega"));
        assert!(glob_match("*", "a.b"));
        assert!(!glob_match("a.*.c", "a.b"));
        assert!(glob_match("a*b*c", "aXXbYYc"));
    }
}
