//! Connections: from an output to an input, of one value type, in units
//! that agree; each drives its input.

use fmi2_schema::{Causality, ModelDescription, ScalarVariable};

use super::Checker;
use crate::layout::{At, ConnectionSpec};
use crate::resolved::{ResolvedConnection, VarId};

/// Every connection that passes the checks.
pub(super) fn resolve(ck: &mut Checker<'_>) -> Vec<ResolvedConnection> {
    let layout = ck.layout;
    let mut connections = Vec::new();
    for c in &layout.connections {
        let from = ck.lookup(&c.from, c.line);
        let to = ck.lookup(&c.to, c.line);
        let (Some((fi, fv)), Some((ti, tv))) = (from, to) else {
            continue;
        };
        let directed = causalities(ck, c, &fv, &tv);
        let (Some(fty), Some(tty)) = (fv.var_type(), tv.var_type()) else {
            let msg = "String connections are not supported";
            ck.diags.error(At::var(c.line, &c.to), msg);
            continue;
        };
        let mut ok = directed;
        if fty != tty {
            let msg = format!("type mismatch: {} is {fty}, {} is {tty}", c.from, c.to);
            ck.diags.error(At::var(c.line, &c.to), msg);
            ok = false;
        }
        let (fmd, tmd) = (ck.models[fi].clone(), ck.models[ti].clone());
        if let Some(why) = unit_mismatch(fmd.as_deref(), &fv, tmd.as_deref(), &tv) {
            let msg = format!("unit mismatch: {} vs {}: {why}", c.from, c.to);
            ck.diags.error(At::var(c.line, &c.to), msg);
            ok = false;
        }
        if !ok {
            continue;
        }
        let to = VarId {
            element: ti,
            vr: tv.value_reference,
            ty: tty,
        };
        ck.drive(to, &c.to, c.line, format!("the connection from {}", c.from));
        connections.push(ResolvedConnection {
            from: VarId {
                element: fi,
                vr: fv.value_reference,
                ty: fty,
            },
            to,
            line: c.line,
        });
    }
    connections
}

/// From an output to an input; otherwise reported, and false.
fn causalities(
    ck: &mut Checker<'_>,
    c: &ConnectionSpec,
    fv: &ScalarVariable,
    tv: &ScalarVariable,
) -> bool {
    let (fc, tc) = (fv.causality, tv.causality);
    let (at_from, at_to) = (At::var(c.line, &c.from), At::var(c.line, &c.to));
    // both outputs (reported on `to`) or both inputs (on `from`)
    for (both, plural, at) in [
        (Causality::Output, "outputs", at_to),
        (Causality::Input, "inputs", at_from),
    ] {
        if fc == both && tc == both {
            let msg = format!(
                "{both}-to-{both} connection: {} and {} are both {plural}",
                c.from, c.to
            );
            ck.diags.error(at, msg);
            return false;
        }
    }
    let mut ok = true;
    if fc != Causality::Output {
        let msg = format!("'from' must be an output, {} is {fc}", c.from);
        ck.diags.error(at_from, msg);
        ok = false;
    }
    if tc != Causality::Input {
        let msg = format!("'to' must be an input, {} is {tc}", c.to);
        ck.diags.error(at_to, msg);
        ok = false;
    }
    ok
}

/// Why the declared units of two connected Real variables disagree, if
/// they do: they agree when equal by name, or when their unit definitions
/// have the same base units, factor and offset (a side without a unit
/// agrees with anything).
fn unit_mismatch(
    fmd: Option<&ModelDescription>,
    fv: &ScalarVariable,
    tmd: Option<&ModelDescription>,
    tv: &ScalarVariable,
) -> Option<String> {
    let (fu, tu) = (fv.unit()?, tv.unit()?);
    if fu == tu {
        return None;
    }
    let base = |md: Option<&ModelDescription>, u: &str| md?.unit(u)?.base_unit.clone();
    match (base(fmd, fu), base(tmd, tu)) {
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
            None
        }
        _ => Some(format!("'{fu}' is not '{tu}'")),
    }
}

/// Whether output `output` of `md` depends directly on input `input`
/// (both value references of one type), by the FMU's
/// `<ModelStructure><Outputs>`: an output without a `dependencies`
/// attribute, or not listed, depends on every input (FMI 2.0, 2.2.8).
fn feeds_through(md: &ModelDescription, input: &VarId, output: &VarId) -> bool {
    let vars = &md.model_variables.variables;
    let index = |id: &VarId| {
        vars.iter()
            .position(|v| v.value_reference == id.vr && v.var_type() == Some(id.ty))
            .map(|i| i + 1)
    };
    let (Some(u), Some(y)) = (index(input), index(output)) else {
        return true;
    };
    let listed = md
        .model_structure
        .outputs
        .as_ref()
        .and_then(|o| o.unknowns.iter().find(|k| k.index as usize == y));
    match listed.and_then(|k| k.dependencies.as_deref()) {
        None => true,
        Some(deps) => deps
            .split_whitespace()
            .any(|d| d.parse::<usize>().ok() == Some(u)),
    }
}

/// Warn about loops of connections through outputs that depend directly
/// on their inputs (algebraic loops): initialization iterates them to a
/// fixed point (and stops with an error naming the loop when they do not
/// settle); a macro step breaks them with one step of delay.
pub(super) fn warn_algebraic_loops(ck: &mut Checker<'_>, conns: &[ResolvedConnection]) {
    // next[i]: the connections that leave the element connection i enters,
    // from an output that depends on i's input
    let next: Vec<Vec<usize>> = conns
        .iter()
        .map(|c| {
            let md = ck.models[c.to.element].as_deref();
            conns
                .iter()
                .enumerate()
                .filter(|(_, d)| d.from.element == c.to.element)
                .filter(|(_, d)| md.is_none_or(|md| feeds_through(md, &c.to, &d.from)))
                .map(|(j, _)| j)
                .collect()
        })
        .collect();
    // depth-first search for a cycle; each connection is reported once
    let mut reported = vec![false; conns.len()];
    for start in 0..conns.len() {
        if reported[start] {
            continue;
        }
        let mut path = vec![start];
        let mut seen = vec![false; conns.len()];
        if let Some(cycle) = find_cycle(&next, start, &mut path, &mut seen) {
            let names: Vec<String> = cycle
                .iter()
                .map(|&i| {
                    let line = conns[i].line;
                    match ck.layout.connections.iter().find(|c| c.line == line) {
                        Some(c) => format!("{} -> {} (line {line})", c.from, c.to),
                        None => format!("line {line}"),
                    }
                })
                .collect();
            cycle.iter().for_each(|&i| reported[i] = true);
            let at = At::line(conns[start].line);
            ck.diags.warn(
                at,
                format!(
                    "algebraic loop: the connections {} lead back to their start through \
                     outputs that depend directly on the inputs before them (the FMUs' \
                     ModelStructure); initialization iterates the loop until its values \
                     settle (an error if they do not), each macro step breaks it with one \
                     step of delay",
                    names.join(", ")
                ),
            );
        }
    }
}

/// A path of connections from `path[0]` back to it, if there is one.
fn find_cycle(
    next: &[Vec<usize>],
    at: usize,
    path: &mut Vec<usize>,
    seen: &mut [bool],
) -> Option<Vec<usize>> {
    for &j in &next[at] {
        if j == path[0] {
            return Some(path.clone());
        }
        if !std::mem::replace(&mut seen[j], true) {
            path.push(j);
            if let Some(c) = find_cycle(next, j, path, seen) {
                return Some(c);
            }
            path.pop();
        }
    }
    None
}
