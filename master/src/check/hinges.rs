//! Hinges: both ends must be ports with the variables the hinge law reads
//! and sets; the wrench inputs the hinge drives; whether placement can move
//! the elements to close it.

use fmi2_schema::{Causality, ModelDescription, VarType};

use super::elements::real_value;
use super::{Checker, real_parameter};
use crate::layout::{At, HingeKind, HingeSpec, VarRef};
use crate::resolved::{
    HingeEnd, PortVrs, ResolvedElement, ResolvedHinge, RigidVrs, VarId, parse_value,
};

/// Every hinge whose two ends resolve.
pub(super) fn resolve(ck: &mut Checker<'_>) -> Vec<ResolvedHinge> {
    let layout = ck.layout;
    let mut hinges = Vec::new();
    for h in &layout.hinges {
        let from = end(ck, h, &h.from);
        let to = end(ck, h, &h.to);
        let (Some(from), Some(to)) = (from, to) else {
            continue;
        };
        for (e, r) in [(&from, &h.from), (&to, &h.to)] {
            drive_wrench(ck, h, e, r);
        }
        hinges.push(ResolvedHinge {
            spec: h.clone(),
            from,
            to,
        });
    }
    hinges
}

/// One end of hinge `h`: port `r` of its element.
fn end(ck: &mut Checker<'_>, h: &HingeSpec, r: &VarRef) -> Option<HingeEnd> {
    let element = ck.element(r, h.line)?;
    let md = ck.models[element].clone()?;
    let port = match port_vrs(&md, &r.variable, h.kind) {
        Ok(p) => p,
        Err(missing) => {
            let kind = match h.kind {
                HingeKind::Rigid => "rigid-mount",
                HingeKind::Ball => "hinge",
            };
            let msg = format!(
                "the element has no {kind} port '{}': missing Real {}",
                r.variable,
                missing.join(", ")
            );
            ck.diags.error(At::var(h.line, r), msg);
            return None;
        }
    };
    // the layout's own port height stays as the layout sets it
    let pz = format!("{}.pz", r.variable);
    let set_by_layout = ck.layout.elements[element]
        .params
        .iter()
        .any(|p| p.name == pz);
    let offset = {
        let e = &ck.layout.elements[element];
        let params: Vec<(u32, crate::resolved::Value, String)> = e
            .params
            .iter()
            .filter_map(|p| {
                let v = md.variable(&p.name)?;
                let ty = v.var_type()?;
                Some((
                    v.value_reference,
                    parse_value(&p.value, ty)?,
                    p.name.clone(),
                ))
            })
            .collect();
        let c = |axis: &str| real_value(&md, &params, &format!("{}.{axis}", r.variable));
        match (c("px"), c("py"), c("pz")) {
            (Some(x), Some(y), Some(z)) => Some([x, y, z]),
            _ => None,
        }
    };
    Some(HingeEnd {
        element,
        port,
        offset,
        pz: if set_by_layout {
            None
        } else {
            real_parameter(&md, &pz)
        },
    })
}

/// The hinge drives the wrench inputs of its ports.
fn drive_wrench(ck: &mut Checker<'_>, h: &HingeSpec, end: &HingeEnd, r: &VarRef) {
    for vr in end.port.wrench() {
        let id = VarId {
            element: end.element,
            vr,
            ty: VarType::Real,
        };
        let name = ck.models[end.element]
            .as_ref()
            .and_then(|md| {
                md.model_variables
                    .variables
                    .iter()
                    .find(|v| v.value_reference == vr && v.var_type() == Some(VarType::Real))
            })
            .map(|v| v.name.clone())
            .unwrap_or_default();
        let input = VarRef {
            element: r.element.clone(),
            variable: name,
        };
        ck.drive(id, &input, h.line, format!("hinge '{}'", h.name));
    }
}

/// The port's value references, or the names of the missing variables.
pub fn port_vrs(
    md: &ModelDescription,
    port: &str,
    kind: HingeKind,
) -> Result<PortVrs, Vec<String>> {
    use Causality::{Input, Output};
    let rigid = kind == HingeKind::Rigid;
    let mut find = PortLookup {
        md,
        port,
        missing: Vec::new(),
    };
    let pos = find.vars(["x", "y", "z"], Output, true);
    let vel = find.vars(["vx", "vy", "vz"], Output, true);
    let quat = find.vars(["qw", "qx", "qy", "qz"], Output, rigid);
    let omega = find.vars(["wx", "wy", "wz"], Output, rigid);
    let force = find.vars(["Fx", "Fy", "Fz"], Input, true);
    let moment = find.vars(["Mx", "My", "Mz"], Input, rigid);
    let (Some(pos), Some(vel), Some(force), true) = (pos, vel, force, find.missing.is_empty())
    else {
        return Err(find.missing);
    };
    let rigid = match (quat, omega, moment) {
        (Some(quat), Some(omega), Some(moment)) if rigid => Some(RigidVrs {
            quat,
            omega,
            moment,
        }),
        _ => None,
    };
    Ok(PortVrs {
        pos,
        vel,
        force,
        quat,
        rigid,
    })
}

/// Finds the variables `PORT.suffix` of a port, noting the missing ones.
struct PortLookup<'a> {
    md: &'a ModelDescription,
    port: &'a str,
    missing: Vec<String>,
}

impl PortLookup<'_> {
    /// The value references of Real variables `PORT.suffix` of this
    /// causality, if all are there; when `required`, the missing ones are
    /// noted.
    fn vars<const N: usize>(
        &mut self,
        suffixes: [&str; N],
        causality: Causality,
        required: bool,
    ) -> Option<[u32; N]> {
        let mut out = [0; N];
        let mut all = true;
        for (vr, suffix) in out.iter_mut().zip(suffixes) {
            let name = format!("{}.{suffix}", self.port);
            let found = self
                .md
                .variable(&name)
                .filter(|v| v.causality == causality && v.var_type() == Some(VarType::Real));
            match found {
                Some(v) => *vr = v.value_reference,
                None => {
                    all = false;
                    if required {
                        self.missing.push(format!("{causality} {name}"));
                    }
                }
            }
        }
        all.then_some(out)
    }
}

/// Placement moves an element only through its Real parameters `x0`, `y0`.
pub(super) fn warn_unplaceable(
    ck: &mut Checker<'_>,
    elements: &[ResolvedElement],
    hinges: &[ResolvedHinge],
) {
    for h in hinges {
        for i in [h.from.element, h.to.element] {
            if elements[i].placement.is_none() && ck.models[i].is_some() {
                ck.diags.warn(
                    At::line(h.spec.line).element(&elements[i].name),
                    "no Real parameters x0, y0: the master cannot move it to close this hinge",
                );
            }
        }
    }
}

/// Hinges must join the elements as a tree: a hinge between two elements
/// already joined (by a chain of earlier hinges, or directly) closes a
/// loop, which placement cannot close and the explicit coupling of stiff
/// loops does not survive (the run would end in "coupling diverged").
pub(super) fn refuse_loops(
    ck: &mut Checker<'_>,
    elements: &[ResolvedElement],
    hinges: &[ResolvedHinge],
) {
    let n = elements.len();
    // the hinges accepted so far, as adjacency lists
    let mut joined: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (k, h) in hinges.iter().enumerate() {
        let (a, b) = (h.from.element, h.to.element);
        if let Some(path) = chain(&joined, a, b) {
            let mut names = vec![elements[a].name.clone()];
            let mut via = Vec::new();
            for (e, hinge) in path {
                names.push(elements[e].name.clone());
                via.push(format!("'{}'", hinges[hinge].spec.name));
            }
            names.push(elements[a].name.clone());
            ck.diags.error(
                At::line(h.spec.line),
                format!(
                    "hinge '{}' closes a loop of hinges ({}; already joined by {}): the \
                     elements must form a chain or tree; remove one of the hinges",
                    h.spec.name,
                    names.join(" - "),
                    via.join(", ")
                ),
            );
            continue;
        }
        joined[a].push((b, k));
        joined[b].push((a, k));
    }
}

/// The elements and hinges from `a` to `b` (breadth first), if joined.
fn chain(joined: &[Vec<(usize, usize)>], a: usize, b: usize) -> Option<Vec<(usize, usize)>> {
    let mut prev: Vec<Option<(usize, usize)>> = vec![None; joined.len()];
    let mut seen = vec![false; joined.len()];
    let mut queue = std::collections::VecDeque::from([a]);
    seen[a] = true;
    while let Some(e) = queue.pop_front() {
        if e == b {
            let mut path = Vec::new();
            let mut at = b;
            while let Some((from, hinge)) = prev[at] {
                path.push((at, hinge));
                at = from;
            }
            path.reverse();
            return Some(path);
        }
        for &(next, hinge) in &joined[e] {
            if !seen[next] {
                seen[next] = true;
                prev[next] = Some((e, hinge));
                queue.push_back(next);
            }
        }
    }
    None
}
