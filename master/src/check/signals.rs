//! Signals: each drives an input of a numeric type, in the unit the layout
//! says (if it says one).

use fmi2_schema::Causality;

use super::Checker;
use crate::layout::At;
use crate::resolved::{ResolvedSignal, VarId};

/// Every signal that passes the checks.
pub(super) fn resolve(ck: &mut Checker<'_>) -> Vec<ResolvedSignal> {
    let layout = ck.layout;
    let mut signals = Vec::new();
    for s in &layout.signals {
        let Some((ti, tv)) = ck.lookup(&s.to, s.line) else {
            continue;
        };
        let at = At::var(s.line, &s.to);
        if tv.causality != Causality::Input {
            let msg = format!("a signal drives an input; {} is {}", s.to, tv.causality);
            ck.diags.error(at, msg);
            continue;
        }
        let Some(ty) = tv.var_type() else {
            ck.diags.error(at, "String inputs are not supported");
            continue;
        };
        if let Some(unit) = &s.unit
            && tv.unit() != Some(unit.as_str())
        {
            let msg = format!(
                "unit mismatch: the signal is in '{unit}', the input in '{}'",
                tv.unit().unwrap_or("(none)")
            );
            ck.diags.error(at, msg);
            continue;
        }
        let id = VarId {
            element: ti,
            vr: tv.value_reference,
            ty,
        };
        ck.drive(id, &s.to, s.line, "a signal".to_string());
        signals.push(ResolvedSignal {
            to: id,
            shape: s.shape.clone(),
            line: s.line,
        });
    }
    signals
}
