//! The macro step against each hinge's stability limit (derived in
//! [`crate::coupling::stability`]): beyond it the layout is refused, within
//! a factor 2 of it the run gets a warning.

use super::Checker;
use crate::coupling::stability::{self, PortBody, Verdict};
use crate::layout::At;
use crate::resolved::{ResolvedElement, ResolvedHinge, StepLimit};

/// Each hinge's limit; unstable ones are errors, marginal ones warnings.
pub(super) fn assess(
    ck: &mut Checker<'_>,
    elements: &[ResolvedElement],
    hinges: &[ResolvedHinge],
) -> Vec<StepLimit> {
    let step = ck.layout.run.step;
    let mut limits = Vec::with_capacity(hinges.len());
    for h in hinges {
        let body = |end: &crate::resolved::HingeEnd| {
            let e = &elements[end.element];
            PortBody {
                mass: e.mass,
                inertia: e.inertia_axes,
                offset: end.offset,
            }
        };
        let (a, b) = (body(&h.from), body(&h.to));
        let (limit, verdict) = stability::assess(&h.spec, step, (&a, &b));
        let at = At::line(h.spec.line);
        match verdict {
            Verdict::Stable => {}
            Verdict::Marginal(msg) => ck.diags.warn(at, format!("hinge '{}': {msg}", h.spec.name)),
            Verdict::Unstable(msg) => ck
                .diags
                .error(at, format!("hinge '{}': {msg}", h.spec.name)),
        }
        limits.push(limit);
    }
    limits
}
