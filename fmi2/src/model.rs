//! What a model implements, and the description the layer derives from it.
//! A model never sees FMI types: it reads and writes [`Values`] by [`Vr`].

use crate::error::ModelError;
use crate::table::{Values, VariableTable, base_unit};
use fmi2_schema::{
    Category, CoSimulation, DefaultExperiment, LogCategories, ModelDescription, ModelStructure,
    ModelVariables, Unit, UnitDefinitions, Unknown, Unknowns,
};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Identity and defaults of a model.
#[derive(Debug, Clone)]
pub struct ModelInfo {
    /// modelIdentifier: the binary is `binaries/<platform>/<identifier>.so`.
    pub identifier: &'static str,
    pub name: &'static str,
    pub description: &'static str,
    /// DefaultExperiment: start, stop, communication step.
    pub default_start: f64,
    pub default_stop: f64,
    pub default_step: f64,
}

/// What `fmi2SetupExperiment` said.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Experiment {
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
}

/// Log categories every FMU of this layer declares.
pub const LOG_CATEGORIES: [(&str, &str); 4] = [
    (
        "logEvents",
        "Events of the model (e.g. a hopper running empty)",
    ),
    ("logStatusWarning", "Calls that returned fmi2Warning"),
    ("logStatusError", "Calls that returned fmi2Error"),
    ("logAll", "Everything, including each call"),
];

/// Messages a model emits during a call; the layer forwards them to the logger.
#[derive(Debug, Default)]
pub struct Log {
    pub(crate) events: Vec<String>,
    pub(crate) warnings: Vec<String>,
}

impl Log {
    /// Something happened that a user should know (category logEvents).
    pub fn event(&mut self, message: impl Into<String>) {
        self.events.push(message.into());
    }

    /// Something is doubtful but the step went on (fmi2Warning).
    pub fn warning(&mut self, message: impl Into<String>) {
        self.warnings.push(message.into());
    }

    /// The events logged so far in this call.
    pub fn events(&self) -> &[String] {
        &self.events
    }
}

/// A co-simulation model behind the FMI 2.0 layer.
///
/// The instance keeps a [`Values`] array of every variable. Parameters and
/// inputs arrive there through fmi2Set*; the model writes its outputs there.
pub trait CoSimModel: Clone + Send + Serialize + DeserializeOwned + 'static {
    /// Value references of the variables the model uses, made by [`CoSimModel::declare`].
    type Vars: Send + Sync + 'static;

    /// The layout of the model's serialised state: a model changes it when
    /// its state's fields change, so a state serialised by another build
    /// (same interface, so the same GUID) is refused instead of read as
    /// something else (the format is not self-describing).
    const STATE_FORMAT: u32 = 0;

    fn info() -> ModelInfo;

    /// Register every variable in the table.
    fn declare(table: &mut VariableTable) -> Self::Vars;

    /// Build the initial state from parameters and inputs; reject inconsistent
    /// parameters with a message naming them. Called when initialization mode
    /// starts, and again whenever a parameter changes during it.
    fn initialize(
        vars: &Self::Vars,
        values: &Values,
        experiment: &Experiment,
    ) -> Result<Self, ModelError>;

    /// Write the outputs for the current state.
    fn outputs(&self, vars: &Self::Vars, values: &mut Values);

    /// Write the outputs of the groups in `groups` (bits of
    /// [`crate::group_bit`], of the groups of [`crate::Variable::in_group`])
    /// for the current state; writing more than those is allowed. The
    /// instance calls it when a getter reads an output of a group not
    /// written since the last step, and checks the group's values then.
    /// Those outputs must follow from the model's state alone: inputs set
    /// after a step must not change them. The default writes them all.
    fn write_outputs(&self, vars: &Self::Vars, values: &mut Values, groups: u32) {
        let _ = groups;
        self.outputs(vars, values);
    }

    /// Advance the state from `time` by `step` with the inputs in `values`, then
    /// write the outputs of group 0 (those of other groups are written when
    /// read, by [`CoSimModel::write_outputs`]). An error (e.g. a state that
    /// diverged) fails the step; the outputs then read are those of the
    /// model's state as the step left it.
    fn do_step(
        &mut self,
        vars: &Self::Vars,
        values: &mut Values,
        time: f64,
        step: f64,
        log: &mut Log,
    ) -> Result<(), ModelError>;
}

/// Everything derived once from a model type: its table, value references,
/// modelDescription and GUID.
pub struct Definition<M: CoSimModel> {
    pub info: ModelInfo,
    pub table: VariableTable,
    pub vars: M::Vars,
    pub guid: String,
    pub description: ModelDescription,
    /// Value references of the outputs, checked for finiteness after each
    /// step (group 0) or when their group is written (the others).
    pub outputs: Vec<crate::Vr>,
    /// The outputs of group 0 as runs of consecutive value references (the
    /// check after each step scans these slices of the values).
    pub output_runs: Vec<std::ops::Range<usize>>,
    /// The outputs of the other groups as runs of consecutive value
    /// references of one group, with the group's bit (the check when a
    /// getter has a group written scans the runs of that group).
    pub group_runs: Vec<(u32, std::ops::Range<usize>)>,
    /// Each variable's [`Access`], by value reference.
    pub access: Vec<crate::table::Access>,
}

impl<M: CoSimModel> Definition<M> {
    pub fn new() -> Self {
        let info = M::info();
        let mut table = VariableTable::new();
        let vars = M::declare(&mut table);
        let mut description = model_description(&info, &table);
        // The GUID is a name-based UUID of the interface itself, so it changes
        // exactly when the interface does, and never from one build to the next.
        let interface = description.to_xml().expect("model description serializes");
        let guid = uuid::Uuid::new_v5(&uuid::Uuid::NAMESPACE_OID, interface.as_bytes());
        description.guid = format!("{{{guid}}}");
        let outputs: Vec<crate::Vr> = table
            .iter()
            .filter(|(_, v)| v.causality == fmi2_schema::Causality::Output)
            .map(|(vr, _)| vr)
            .collect();
        let group_of = |vr: &crate::Vr| table.get(vr.0).map_or(0, |v| v.group);
        let (each_step, grouped): (Vec<crate::Vr>, Vec<crate::Vr>) =
            outputs.iter().partition(|vr| group_of(vr) == 0);
        let output_runs = runs(&each_step);
        let group_runs = keyed_runs(&grouped, |vr| crate::group_bit(group_of(vr)));
        let access = table
            .iter()
            .map(|(_, v)| crate::table::Access::of(v))
            .collect();
        Definition {
            access,
            output_runs,
            group_runs,
            outputs,
            guid: description.guid.clone(),
            info,
            table,
            vars,
            description,
        }
    }

    /// The modelDescription.xml text.
    pub fn xml(&self) -> String {
        self.description
            .to_xml()
            .expect("model description serializes")
    }
}

impl<M: CoSimModel> Default for Definition<M> {
    fn default() -> Self {
        Self::new()
    }
}

fn model_description(info: &ModelInfo, table: &VariableTable) -> ModelDescription {
    let units = table
        .units()
        .into_iter()
        .map(|name| Unit {
            name: name.to_string(),
            base_unit: Some(
                base_unit(name).unwrap_or_else(|| panic!("unit {name} has no base-unit entry")),
            ),
        })
        .collect();
    let outputs: Vec<Unknown> = table
        .iter()
        .filter(|(_, v)| v.causality == fmi2_schema::Causality::Output)
        .map(|(vr, _)| Unknown {
            index: vr.0 + 1,
            dependencies: None,
        })
        .collect();
    ModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.name.into(),
        guid: String::new(),
        description: Some(info.description.into()),
        author: Some("sowing-unit-fmi contributors".into()),
        version: Some(env!("CARGO_PKG_VERSION").into()),
        license: Some("MIT OR Apache-2.0".into()),
        generation_tool: Some("fmi2 export layer (Rust)".into()),
        variable_naming_convention: Some("structured".into()),
        number_of_event_indicators: Some(0),
        model_exchange: None,
        co_simulation: Some(CoSimulation {
            model_identifier: info.identifier.into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        }),
        unit_definitions: Some(UnitDefinitions { units }),
        log_categories: Some(LogCategories {
            categories: LOG_CATEGORIES
                .iter()
                .map(|(name, description)| Category {
                    name: (*name).into(),
                    description: Some((*description).into()),
                })
                .collect(),
        }),
        default_experiment: Some(DefaultExperiment {
            start_time: Some(info.default_start),
            stop_time: Some(info.default_stop),
            tolerance: None,
            step_size: Some(info.default_step),
        }),
        model_variables: ModelVariables {
            variables: table.scalar_variables(),
        },
        model_structure: ModelStructure {
            initial_unknowns: Some(Unknowns {
                unknowns: outputs.clone(),
            }),
            outputs: Some(Unknowns { unknowns: outputs }),
            derivatives: None,
        },
    }
}

/// Runs of consecutive value references, in order.
fn runs(vrs: &[crate::Vr]) -> Vec<std::ops::Range<usize>> {
    keyed_runs(vrs, |_| ())
        .into_iter()
        .map(|(_, run)| run)
        .collect()
}

/// As [`runs`], a run also ending where `key` changes, each with its key.
fn keyed_runs<K: PartialEq>(
    vrs: &[crate::Vr],
    key: impl Fn(&crate::Vr) -> K,
) -> Vec<(K, std::ops::Range<usize>)> {
    let mut runs: Vec<(K, std::ops::Range<usize>)> = Vec::new();
    for vr in vrs {
        let (k, i) = (key(vr), vr.0 as usize);
        match runs.last_mut() {
            Some((last, run)) if *last == k && run.end == i => run.end += 1,
            _ => runs.push((k, i..i + 1)),
        }
    }
    runs
}

#[cfg(test)]
mod run_tests {
    use super::*;
    use crate::Vr;

    #[test]
    fn runs_join_consecutive_references_only() {
        let vrs = [3, 4, 5, 9, 11, 12, 2].map(Vr);
        assert_eq!(runs(&vrs), vec![3..6, 9..10, 11..13, 2..3]);
        assert!(runs(&[]).is_empty());
        // consecutive, but two keys: two runs
        let keyed = keyed_runs(&vrs[..3], |vr| vr.0 < 5);
        assert_eq!(keyed, vec![(true, 3..5), (false, 5..6)]);
    }
}
