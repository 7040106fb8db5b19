//! Signals: each drives an input of a numeric type, in the unit the layout
//! says (if it says one).

use fmi2_schema::{Causality, VarType};

use super::{Checker, out_of_bounds};
use crate::layout::{At, Shape};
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
        if let Some(msg) = type_problem(&s.shape, &s.booleans, ty) {
            ck.diags
                .error(at, format!("{msg}; the input is {}", tv.type_name()));
            continue;
        }
        let run = &layout.run;
        let (lo, hi) = range(&s.shape, run.start, run.stop);
        if let Some(msg) = out_of_bounds(&tv, lo, hi) {
            ck.diags
                .error(at, format!("the signal reaches {msg} of the input"));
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

/// Why the signal's values are not of the input's type `ty`: a Boolean
/// literal (`true`) for a Real or Integer, a value other than 0 / 1 (or
/// true / false) or a ramp or sine for a Boolean, a fractional value for
/// an Integer (ramps and sines into an Integer are rounded at each step).
fn type_problem(shape: &Shape, booleans: &[String], ty: VarType) -> Option<String> {
    if ty != VarType::Boolean
        && let Some(b) = booleans.first()
    {
        return Some(format!("{b} is a Boolean value"));
    }
    let values: Vec<f64> = match shape {
        Shape::Constant { value } => vec![*value],
        Shape::Step { v0, v1, .. } => vec![*v0, *v1],
        Shape::Table { table, .. } => table.values.clone(),
        Shape::Ramp { .. } | Shape::Sine { .. } if ty == VarType::Boolean => {
            let kind = if matches!(shape, Shape::Ramp { .. }) {
                "ramp"
            } else {
                "sine"
            };
            return Some(format!(
                "a {kind} signal cannot drive a Boolean (use constant, step or a table of 0 / 1)"
            ));
        }
        _ => Vec::new(),
    };
    match ty {
        VarType::Real => None,
        VarType::Boolean => values
            .iter()
            .find(|v| **v != 0.0 && **v != 1.0)
            .map(|v| format!("the value {v} is not a Boolean (true / false, or 1 / 0)")),
        VarType::Integer => values
            .iter()
            .find(|v| v.fract() != 0.0 || v.abs() > f64::from(i32::MAX))
            .map(|v| format!("the value {v} is not an Integer")),
    }
}

/// The smallest and largest value `shape` takes on `[start, stop]`.
fn range(shape: &Shape, start: f64, stop: f64) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut see = |v: f64| {
        lo = lo.min(v);
        hi = hi.max(v);
    };
    // steps and ramps are monotone: their ends are their extremes
    see(shape.at(start));
    see(shape.at(stop));
    match shape {
        Shape::Table { table, .. } => table
            .times
            .iter()
            .zip(&table.values)
            .filter(|(t, _)| (start..=stop).contains(*t))
            .for_each(|(_, &v)| see(v)),
        Shape::Sine {
            amplitude,
            frequency,
            offset,
            ..
        } if (stop - start) * frequency.abs() >= 1.0 => {
            see(offset - amplitude.abs());
            see(offset + amplitude.abs());
        }
        Shape::Sine { .. } => {
            for k in 0..=1000 {
                see(shape.at(start + (stop - start) * f64::from(k) / 1000.0));
            }
        }
        _ => {}
    }
    (lo, hi)
}
