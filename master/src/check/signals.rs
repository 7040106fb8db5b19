//! Signals: each drives an input of a numeric type, in the unit the layout
//! says (if it says one).

use fmi2_schema::Causality;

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
