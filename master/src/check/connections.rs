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
