//! The recorded columns: `<record variables="...">` patterns over the
//! elements' inputs and outputs and the hinge quantities, or exact names of
//! any variable; by default every output and every hinge quantity.

use fmi2_schema::Causality;

use super::Checker;
use crate::layout::{At, HingeKind, VarRef, glob_match};
use crate::resolved::{Column, HingeQuantity, ResolvedElement, ResolvedHinge};

/// The recorded columns, in pattern order, each once.
pub(super) fn columns(
    ck: &mut Checker<'_>,
    elements: &[ResolvedElement],
    hinges: &[ResolvedHinge],
) -> Vec<Column> {
    let candidates = candidates(ck, elements, hinges);
    let record = &ck.layout.run.record;
    let Some(patterns) = &record.patterns else {
        return candidates
            .into_iter()
            .filter(|(_, output)| *output)
            .map(|(c, _)| c)
            .collect();
    };
    let line = record.line.or(ck.layout.run.line).unwrap_or(1);
    // (an element whose FMU could not be read may be what a pattern would match)
    let all_known = ck.models.iter().all(Option::is_some);
    let mut out: Vec<Column> = Vec::new();
    for p in patterns {
        if p.contains('*') {
            let matched: Vec<&Column> = candidates
                .iter()
                .map(|(c, _)| c)
                .filter(|c| glob_match(p, c.name()))
                .collect();
            if matched.is_empty() && all_known {
                let msg = "the pattern matches no input, output or hinge quantity";
                ck.diags.error(At::line(line).variable(p), msg);
            }
            for c in matched {
                add(&mut out, c.clone());
            }
        } else if let Some((c, _)) = candidates.iter().find(|(c, _)| c.name() == p) {
            add(&mut out, c.clone());
        } else if let Some(c) = any_variable(ck, elements, p, line) {
            add(&mut out, c);
        }
    }
    out
}

/// Add `c` unless a column of that name is there.
fn add(out: &mut Vec<Column>, c: Column) {
    if !out.iter().any(|o| o.name() == c.name()) {
        out.push(c);
    }
}

/// What patterns match: each element's inputs and outputs (flagged true
/// for outputs), then each hinge's quantities (moments of rigid mounts
/// only).
fn candidates(
    ck: &Checker<'_>,
    elements: &[ResolvedElement],
    hinges: &[ResolvedHinge],
) -> Vec<(Column, bool)> {
    let mut out = Vec::new();
    for (i, e) in elements.iter().enumerate() {
        let Some(md) = &ck.models[i] else { continue };
        for v in &md.model_variables.variables {
            if matches!(v.causality, Causality::Output | Causality::Input)
                && let Some(c) = Column::of_variable(i, &e.name, v)
            {
                out.push((c, v.causality == Causality::Output));
            }
        }
    }
    for (k, h) in hinges.iter().enumerate() {
        for q in HingeQuantity::ALL {
            if q.is_moment() && h.spec.kind == HingeKind::Ball {
                continue;
            }
            out.push((Column::of_hinge(k, &h.spec, q), true));
        }
    }
    out
}

/// Any variable of an element by its exact name `element.variable`
/// (parameters and locals too), or the reason it cannot be recorded.
fn any_variable(
    ck: &mut Checker<'_>,
    elements: &[ResolvedElement],
    name: &str,
    line: usize,
) -> Option<Column> {
    let Some(r) = VarRef::parse(name) else {
        let msg = "recorded names are 'element.variable' or patterns with '*'";
        ck.diags.error(At::line(line).variable(name), msg);
        return None;
    };
    let at = At::var(line, &r);
    let Some(i) = elements.iter().position(|e| e.name == r.element) else {
        ck.diags.error(at, "unknown element in <record>");
        return None;
    };
    // an FMU that could not be read is reported already
    let md = ck.models[i].clone()?;
    let Some(v) = md.variable(&r.variable) else {
        ck.diags.error(at, "unknown variable in <record>");
        return None;
    };
    if v.var_type().is_none() {
        ck.diags.error(at, "String variables cannot be recorded");
        return None;
    }
    Column::of_variable(i, &r.element, v)
}
