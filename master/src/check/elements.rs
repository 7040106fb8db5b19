//! Elements: their FMUs, their parameters (settable, typed against the
//! FMU's declarations), the body mass and inertia the stability check
//! uses, and the pose parameters placement sets.

use std::collections::HashMap;
use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2_schema::{Causality, Initial, ModelDescription, VarType, Variability};

use super::{Checker, out_of_bounds, real_parameter};
use crate::layout::{At, Diagnostics, ElementSpec, Layout, ParamSpec};
use crate::resolved::{PlacementVrs, ResolvedElement, Value, parse_value};

/// The FMU interface of every element, each file described once. A
/// missing file, a failing description or an FMU without co-simulation is
/// reported on the element.
pub(super) fn describe<E: Display>(
    layout: &Layout,
    describe: &mut dyn FnMut(&Path) -> Result<Arc<ModelDescription>, E>,
    diags: &mut Diagnostics,
) -> Vec<Option<Arc<ModelDescription>>> {
    let mut cache: HashMap<PathBuf, Result<Arc<ModelDescription>, String>> = HashMap::new();
    let mut models = Vec::with_capacity(layout.elements.len());
    for e in &layout.elements {
        let at = At::line(e.line).element(&e.name);
        if !e.fmu.exists() {
            diags.error(at, format!("FMU file not found: {}", e.fmu.display()));
            models.push(None);
            continue;
        }
        let described = cache
            .entry(e.fmu.clone())
            .or_insert_with(|| describe(&e.fmu).map_err(|err| err.to_string()));
        match described {
            Ok(md) => {
                if md.co_simulation.is_none() {
                    let msg = format!("{} does not support co-simulation", e.fmu.display());
                    diags.error(at, msg);
                }
                models.push(Some(Arc::clone(md)));
            }
            Err(msg) => {
                diags.error(at, msg.clone());
                models.push(None);
            }
        }
    }
    models
}

/// Every element, resolved.
pub(super) fn resolve(ck: &mut Checker<'_>) -> Vec<ResolvedElement> {
    let layout = ck.layout;
    layout
        .elements
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let md = ck.models[i].clone();
            let params = match &md {
                Some(md) => parameters(ck, e, md),
                None => Vec::new(),
            };
            let (mass, inertia_axes) = md.as_deref().map_or((None, None), |md| body(md, &params));
            let inertia = inertia_axes.map(|j| j.iter().copied().fold(f64::INFINITY, f64::min));
            ResolvedElement {
                name: e.name.clone(),
                fmu: e.fmu.clone(),
                placement: md.as_deref().and_then(|md| placement(md, e)),
                md: md.unwrap_or_else(|| Arc::new(empty_md())),
                params,
                mass,
                inertia,
                inertia_axes,
            }
        })
        .collect()
}

/// The element's parameters, typed; each bad one is reported.
fn parameters(
    ck: &mut Checker<'_>,
    e: &ElementSpec,
    md: &ModelDescription,
) -> Vec<(u32, Value, String)> {
    e.params
        .iter()
        .filter_map(|p| {
            let (vr, value) = parameter(md, e, p, &mut ck.diags)?;
            Some((vr, value, p.name.clone()))
        })
        .collect()
}

/// One parameter: a settable variable of a numeric type, and its value
/// parsed as that type.
fn parameter(
    md: &ModelDescription,
    e: &ElementSpec,
    p: &ParamSpec,
    diags: &mut Diagnostics,
) -> Option<(u32, Value)> {
    let at = At::line(p.line).element(&e.name).variable(&p.name);
    let Some(v) = md.variable(&p.name) else {
        diags.error(at, format!("unknown variable of {}", e.fmu.display()));
        return None;
    };
    // FMI 2.0 (2.2.7, the fmi2SetXXX of state "instantiated"): a master
    // sets, before initialization, inputs and any non-constant variable
    // with initial="exact" or "approx" (a parameter's default is exact,
    // every other causality's calculated)
    let initial = v.initial.unwrap_or(match v.causality {
        Causality::Parameter => Initial::Exact,
        _ => Initial::Calculated,
    });
    let settable = v.variability != Variability::Constant
        && match v.causality {
            Causality::Input => true,
            Causality::Independent => false,
            _ => matches!(initial, Initial::Exact | Initial::Approx),
        };
    if !settable {
        let msg = format!(
            "cannot be set: it is {} ({}, initial=\"{initial}\"); FMI 2.0 lets a master set \
             inputs and non-constant variables with initial=\"exact\" or \"approx\"",
            v.causality, v.variability
        );
        diags.error(at, msg);
        return None;
    }
    let Some(ty) = v.var_type() else {
        diags.error(at, "String variables are not supported");
        return None;
    };
    let Some(value) = parse_value(&p.value, ty) else {
        diags.error(at, format!("value \"{}\" is not a valid {ty}", p.value));
        return None;
    };
    let x = match value {
        Value::Real(x) => x,
        Value::Integer(i) => f64::from(i),
        Value::Boolean(_) => 0.0,
    };
    if let Some(msg) = out_of_bounds(v, x, x) {
        diags.error(at, format!("the value is {msg} in {}", e.fmu.display()));
        return None;
    }
    Some((v.value_reference, value))
}

/// A Real variable's value as far as the layout (`params`) or the FMU's
/// start value tells it.
pub(super) fn real_value(
    md: &ModelDescription,
    params: &[(u32, Value, String)],
    name: &str,
) -> Option<f64> {
    let v = md.variable(name)?;
    if v.var_type() != Some(VarType::Real) {
        return None;
    }
    match params.iter().find(|(vr, _, _)| *vr == v.value_reference) {
        Some((_, Value::Real(x), _)) => Some(*x),
        _ => v.start_value(),
    }
}

/// The body mass and the principal moments of inertia, as far as the
/// layout's values or the FMU's start values tell them.
fn body(md: &ModelDescription, params: &[(u32, Value, String)]) -> (Option<f64>, Option<[f64; 3]>) {
    let real_value = |n: &str| real_value(md, params, n);
    let mass = ["mass", "total_mass", "m"]
        .iter()
        .find_map(|n| real_value(n));
    let inertia = [["Jxx", "Jyy", "Jzz"], ["Ixx", "Iyy", "Izz"]]
        .iter()
        .find_map(|names| {
            let j: Vec<f64> = names.iter().filter_map(|n| real_value(n)).collect();
            (j.len() == 3).then(|| [j[0], j[1], j[2]])
        });
    (mass, inertia)
}

/// The pose parameters `x0 y0 [yaw0]`, if the FMU has Real ones.
fn placement(md: &ModelDescription, e: &ElementSpec) -> Option<PlacementVrs> {
    Some(PlacementVrs {
        x0: real_parameter(md, "x0")?,
        y0: real_parameter(md, "y0")?,
        yaw0: real_parameter(md, "yaw0"),
        yaw0_given: e.params.iter().any(|p| p.name == "yaw0"),
    })
}

/// The interface of an element whose FMU could not be read (its error is
/// reported; the run never starts).
fn empty_md() -> ModelDescription {
    ModelDescription {
        fmi_version: "2.0".into(),
        model_name: String::new(),
        guid: String::new(),
        description: None,
        author: None,
        version: None,
        license: None,
        generation_tool: None,
        variable_naming_convention: None,
        number_of_event_indicators: None,
        model_exchange: None,
        co_simulation: None,
        unit_definitions: None,
        log_categories: None,
        default_experiment: None,
        model_variables: Default::default(),
        model_structure: Default::default(),
    }
}
