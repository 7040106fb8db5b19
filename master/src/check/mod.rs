//! Checking a layout against its FMUs' interfaces before anything runs, and
//! resolving every name to a value reference: the [`Resolved`] system.
//!
//! Each rule is a small validator of its own, all reporting into one
//! [`Diagnostics`] (file, line, element, variable):
//! - [`elements`]: the FMUs, the parameters, body mass and inertia, the
//!   pose parameters placement needs;
//! - [`hinges`]: each hinge's ports;
//! - [`connections`]: causality, type and unit of each connection;
//! - [`signals`]: the inputs signals drive;
//! - [`records`]: the recorded columns;
//! - [`stability`]: the macro step against each hinge's stability limit;
//! - [`run`]: the run settings (after command-line overrides) and an
//!   estimate of steps, wall time and CSV size, refused beyond a limit
//!   unless forced.
//!
//! Hinges, connections and signals all drive inputs; an input driven twice
//! is found across them ([`Checker::drive`]).

mod connections;
mod elements;
mod hinges;
mod records;
pub mod run;
mod signals;
mod stability;

use std::collections::HashMap;
use std::fmt::Display;
use std::path::Path;
use std::sync::Arc;

use fmi2_schema::{Causality, ModelDescription, ScalarVariable, VarType};

pub use hinges::port_vrs;

use crate::layout::{At, Diagnostics, Layout, LayoutError, VarRef};
use crate::resolved::{Resolved, VarId};

/// Check `layout` against its FMUs' interfaces, which `describe` provides
/// for an FMU path (the importer opens the FMU; tests hand in mock
/// descriptions). A missing FMU file is reported before `describe` is
/// asked; what `describe` fails with becomes the element's diagnostic.
///
/// # Errors
/// Every problem found, each naming the file, line, element and variable.
pub fn resolve<E: Display>(
    layout: &Layout,
    describe: &mut dyn FnMut(&Path) -> Result<Arc<ModelDescription>, E>,
) -> Result<Resolved, LayoutError> {
    let mut diags = Diagnostics::new(&layout.path);
    let models = elements::describe(layout, describe, &mut diags);
    let mut ck = Checker {
        layout,
        models,
        diags,
        drivers: HashMap::new(),
    };
    let elements = elements::resolve(&mut ck);
    let hinges = hinges::resolve(&mut ck);
    let connections = connections::resolve(&mut ck);
    connections::warn_algebraic_loops(&mut ck, &connections);
    let signals = signals::resolve(&mut ck);
    hinges::warn_unplaceable(&mut ck, &elements, &hinges);
    hinges::refuse_loops(&mut ck, &elements, &hinges);
    let columns = records::columns(&mut ck, &elements, &hinges);
    let stability = stability::assess(&mut ck, &elements, &hinges);
    let estimate = run::check(&mut ck, elements.len(), columns.len());
    let (mut resolved, warnings) = ck.diags.finish(Resolved {
        layout: layout.clone(),
        elements,
        hinges,
        connections,
        signals,
        columns,
        warnings: Vec::new(),
        stability,
        estimate,
    })?;
    resolved.warnings = warnings;
    Ok(resolved)
}

/// What drives an input, for "driven twice" errors.
struct Driver {
    line: usize,
    what: String,
}

/// The state the validators share: the layout, each element's FMU
/// interface, the diagnostics and the inputs driven so far.
struct Checker<'a> {
    layout: &'a Layout,
    /// Per element, its FMU's interface; `None` when the FMU could not be
    /// read (already reported: what depends on it is not checked).
    models: Vec<Option<Arc<ModelDescription>>>,
    diags: Diagnostics,
    drivers: HashMap<VarId, Driver>,
}

impl Checker<'_> {
    /// The element `r` names; an unknown one is reported at `line`.
    fn element(&mut self, r: &VarRef, line: usize) -> Option<usize> {
        let i = self.layout.element_index(&r.element);
        if i.is_none() {
            let known: Vec<&str> = self
                .layout
                .elements
                .iter()
                .map(|e| e.name.as_str())
                .collect();
            let msg = format!("unknown element (the layout has: {})", known.join(", "));
            self.diags.error(At::var(line, r), msg);
        }
        i
    }

    /// The variable `r` names; an unknown element or variable is reported
    /// at `line`.
    fn lookup(&mut self, r: &VarRef, line: usize) -> Option<(usize, ScalarVariable)> {
        let i = self.element(r, line)?;
        let md = self.models[i].as_ref()?;
        match md.variable(&r.variable) {
            Some(v) => Some((i, v.clone())),
            None => {
                let fmu = self.layout.elements[i].fmu.display();
                let msg = format!("unknown variable of {fmu}");
                self.diags.error(At::var(line, r), msg);
                None
            }
        }
    }

    /// Record that `what` (at `line`) drives input `id` (named `r`); a
    /// second driver is an error.
    fn drive(&mut self, id: VarId, r: &VarRef, line: usize, what: String) {
        match self.drivers.get(&id) {
            Some(prev) => {
                let msg = format!(
                    "input driven twice: by {what} and by {} at line {}",
                    prev.what, prev.line
                );
                self.diags.error(At::var(line, r), msg);
            }
            None => {
                self.drivers.insert(id, Driver { line, what });
            }
        }
    }
}

/// The declared `min` and `max` of a Real, Integer or Enumeration
/// variable.
fn bounds(v: &ScalarVariable) -> (Option<f64>, Option<f64>) {
    use fmi2_schema::VariableKind;
    match &v.kind {
        VariableKind::Real(r) => (r.min, r.max),
        VariableKind::Integer(i) | VariableKind::Enumeration(i) => {
            (i.min.map(f64::from), i.max.map(f64::from))
        }
        _ => (None, None),
    }
}

/// "X, outside the declared range [min, max]" when `lo..=hi` leaves it.
fn out_of_bounds(v: &ScalarVariable, lo: f64, hi: f64) -> Option<String> {
    let (min, max) = bounds(v);
    let below = min.is_some_and(|m| lo < m);
    let above = max.is_some_and(|m| hi > m);
    if !below && !above {
        return None;
    }
    let fmt = |b: Option<f64>| b.map_or("..".to_string(), |x| x.to_string());
    let value = if below { lo } else { hi };
    Some(format!(
        "{value}, outside the declared range [{}, {}]",
        fmt(min),
        fmt(max)
    ))
}

/// The value reference of a Real parameter `name`, if the FMU has one.
fn real_parameter(md: &ModelDescription, name: &str) -> Option<u32> {
    md.variable(name)
        .filter(|v| v.causality == Causality::Parameter && v.var_type() == Some(VarType::Real))
        .map(|v| v.value_reference)
}
