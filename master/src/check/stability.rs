//! The macro step against each hinge's stability limit (derived in
//! [`crate::coupling::stability`]): beyond it the layout is refused, within
//! a factor 2 of it the run gets a warning.

use super::Checker;
use crate::coupling::stability::{self, Verdict};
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
        let (a, b) = (&elements[h.from.element], &elements[h.to.element]);
        let (limit, verdict) =
            stability::assess(&h.spec, step, (a.mass, b.mass), (a.inertia, b.inertia));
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
