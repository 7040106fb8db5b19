//! The FMI 2.0 `modelDescription.xml` schema as serde types.
//!
//! One definition serves both sides: the FMU export layer builds a
//! [`ModelDescription`] from its variable table and writes it with
//! [`ModelDescription::to_xml`]; the master reads any FMU's file with
//! [`ModelDescription::from_xml`]. Only the co-simulation part of the standard
//! is typed in full; model-exchange elements are tolerated on reading.
//!
//! One file: the schema in the standard's order, to read beside the FMI 2.0
//! specification.

#![forbid(unsafe_code)]

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A modelDescription.xml that cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum SchemaError {
    #[error("malformed modelDescription.xml: {0}")]
    Read(#[from] quick_xml::DeError),
    #[error("cannot write modelDescription.xml: {0}")]
    Write(#[from] quick_xml::SeError),
    #[error("modelDescription.xml: fmiVersion is '{0}', this reader handles FMI 2.0")]
    Version(String),
    /// Two variables with one name, a variable whose `declaredType` names
    /// no type definition, or two variables of one value reference and
    /// type (FMI 2.0 aliases) that both give a start value.
    #[error("modelDescription.xml: {0}")]
    Invalid(String),
}

/// `<fmiModelDescription>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    #[serde(rename = "@modelName")]
    pub model_name: String,
    #[serde(rename = "@guid")]
    pub guid: String,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    #[serde(rename = "@author", default, skip_serializing_if = "Option::is_none")]
    pub author: Option<String>,
    #[serde(rename = "@version", default, skip_serializing_if = "Option::is_none")]
    pub version: Option<String>,
    #[serde(rename = "@license", default, skip_serializing_if = "Option::is_none")]
    pub license: Option<String>,
    #[serde(
        rename = "@generationTool",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub generation_tool: Option<String>,
    #[serde(
        rename = "@variableNamingConvention",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variable_naming_convention: Option<String>,
    #[serde(
        rename = "@numberOfEventIndicators",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub number_of_event_indicators: Option<u32>,
    #[serde(rename = "ModelExchange", default, skip_serializing)]
    pub model_exchange: Option<ModelExchange>,
    #[serde(
        rename = "CoSimulation",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub co_simulation: Option<CoSimulation>,
    #[serde(
        rename = "UnitDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    #[serde(
        rename = "LogCategories",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub log_categories: Option<LogCategories>,
    #[serde(
        rename = "DefaultExperiment",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub default_experiment: Option<DefaultExperiment>,
    #[serde(rename = "ModelVariables")]
    pub model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    pub model_structure: ModelStructure,
}

/// `<ModelExchange>`: only its identifier is read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelExchange {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
}

/// `<CoSimulation>` and its capability flags.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously", default)]
    pub can_run_asynchronuously: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct UnitDefinitions {
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

/// `<Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "BaseUnit", default, skip_serializing_if = "Option::is_none")]
    pub base_unit: Option<BaseUnit>,
}

/// Exponents of the SI base units, and factor/offset to them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct BaseUnit {
    #[serde(rename = "@kg", default, skip_serializing_if = "is_zero")]
    pub kg: i32,
    #[serde(rename = "@m", default, skip_serializing_if = "is_zero")]
    pub m: i32,
    #[serde(rename = "@s", default, skip_serializing_if = "is_zero")]
    pub s: i32,
    #[serde(rename = "@A", default, skip_serializing_if = "is_zero")]
    pub a: i32,
    #[serde(rename = "@K", default, skip_serializing_if = "is_zero")]
    pub k: i32,
    #[serde(rename = "@mol", default, skip_serializing_if = "is_zero")]
    pub mol: i32,
    #[serde(rename = "@cd", default, skip_serializing_if = "is_zero")]
    pub cd: i32,
    #[serde(rename = "@rad", default, skip_serializing_if = "is_zero")]
    pub rad: i32,
    #[serde(rename = "@factor", default, skip_serializing_if = "Option::is_none")]
    pub factor: Option<f64>,
    #[serde(rename = "@offset", default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
}

fn is_zero(v: &i32) -> bool {
    *v == 0
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LogCategories {
    #[serde(rename = "Category", default)]
    pub categories: Vec<Category>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Category {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DefaultExperiment {
    #[serde(
        rename = "@startTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub start_time: Option<f64>,
    #[serde(rename = "@stopTime", default, skip_serializing_if = "Option::is_none")]
    pub stop_time: Option<f64>,
    #[serde(
        rename = "@tolerance",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub tolerance: Option<f64>,
    #[serde(rename = "@stepSize", default, skip_serializing_if = "Option::is_none")]
    pub step_size: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelVariables {
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

/// `<ScalarVariable>` with exactly one type element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalarVariable {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    #[serde(rename = "@causality", default)]
    pub causality: Causality,
    #[serde(rename = "@variability", default)]
    pub variability: Variability,
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Initial>,
    /// Tool-specific `<Annotations>`: read past, never written.
    #[serde(rename = "Annotations", default, skip_serializing)]
    pub annotations: Option<Annotations>,
    #[serde(rename = "$value")]
    pub kind: VariableKind,
}

/// `<Annotations>` of a variable; its content belongs to other tools.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Annotations {}

impl ScalarVariable {
    /// The type element's name: `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub fn type_name(&self) -> &'static str {
        match self.kind {
            VariableKind::Real(_) => "Real",
            VariableKind::Integer(_) => "Integer",
            VariableKind::Boolean(_) => "Boolean",
            VariableKind::String(_) => "String",
            VariableKind::Enumeration(_) => "Enumeration",
        }
    }

    /// The value type a master exchanges for this variable (Enumeration
    /// values are Integers); `None` for String variables.
    pub fn var_type(&self) -> Option<VarType> {
        match self.kind {
            VariableKind::Real(_) => Some(VarType::Real),
            VariableKind::Integer(_) | VariableKind::Enumeration(_) => Some(VarType::Integer),
            VariableKind::Boolean(_) => Some(VarType::Boolean),
            VariableKind::String(_) => None,
        }
    }

    /// The declared unit, for Real variables that declare one.
    pub fn unit(&self) -> Option<&str> {
        match &self.kind {
            VariableKind::Real(r) => r.unit.as_deref(),
            _ => None,
        }
    }

    /// Whether the variable gives a start value (of any type).
    pub fn has_start(&self) -> bool {
        match &self.kind {
            VariableKind::String(s) => s.start.is_some(),
            _ => self.start_value().is_some(),
        }
    }

    /// The start value as a number (Real, Integer, Boolean as 0/1), if any.
    pub fn start_value(&self) -> Option<f64> {
        match &self.kind {
            VariableKind::Real(r) => r.start,
            VariableKind::Integer(i) => i.start.map(f64::from),
            VariableKind::Boolean(b) => b.start.map(|b| if b { 1.0 } else { 0.0 }),
            VariableKind::Enumeration(e) => e.start.map(f64::from),
            VariableKind::String(_) => None,
        }
    }
}

/// A value that is not one of an attribute's enumerated values.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown {attribute} '{value}'")]
pub struct UnknownValue {
    /// `Causality`, `Variability`, `Initial`.
    pub attribute: &'static str,
    pub value: String,
}

/// The numeric value types of FMI 2.0 (fmi2Real, fmi2Integer, fmi2Boolean):
/// what the export layer declares and what the master moves between
/// elements. Strings are not exchanged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
}

impl VarType {
    /// The type element's name: `Real`, `Integer` or `Boolean`.
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        }
    }
}

impl fmt::Display for VarType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum VariableKind {
    Real(RealType),
    Integer(IntegerType),
    Boolean(BooleanType),
    String(StringType),
    Enumeration(IntegerType),
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RealType {
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    #[serde(rename = "@nominal", default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<f64>,
    #[serde(
        rename = "@derivative",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivative: Option<u32>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct IntegerType {
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<i32>,
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct BooleanType {
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<bool>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct StringType {
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelStructure {
    #[serde(rename = "Outputs", default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Unknowns>,
    #[serde(
        rename = "Derivatives",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivatives: Option<Unknowns>,
    #[serde(
        rename = "InitialUnknowns",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub initial_unknowns: Option<Unknowns>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Unknowns {
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

/// `<Unknown index="..."/>`: a 1-based index into ModelVariables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unknown {
    #[serde(rename = "@index")]
    pub index: u32,
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies: Option<String>,
}

/// `<TypeDefinitions>`: read (and applied to the variables that name a
/// type, see [`ModelDescription::from_xml`]), never written.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
struct TypeDefinitions {
    #[serde(rename = "SimpleType", default)]
    types: Vec<SimpleType>,
}

/// `<SimpleType name="..."><Real unit="m" .../></SimpleType>`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
struct SimpleType {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "$value")]
    kind: SimpleKind,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
enum SimpleKind {
    Real(RealType),
    Integer(IntegerType),
    Boolean(BooleanType),
    String(StringType),
    Enumeration(EnumerationType),
}

/// An enumeration type's attributes (its items are not needed).
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
struct EnumerationType {
    #[serde(rename = "@min", default)]
    min: Option<i32>,
    #[serde(rename = "@max", default)]
    max: Option<i32>,
}

/// The part of a modelDescription.xml that [`ModelDescription`] does not
/// keep: read in a second pass over the same text.
#[derive(Debug, Default, Deserialize)]
struct TypeDefinitionsOnly {
    #[serde(rename = "TypeDefinitions", default)]
    type_definitions: Option<TypeDefinitions>,
}

macro_rules! string_enum {
    ($(#[$doc:meta])* $name:ident { $($variant:ident = $text:literal),+ $(,)? } default $default:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum $name {
            $(#[serde(rename = $text)] $variant,)+
        }
        impl $name {
            pub fn as_str(self) -> &'static str {
                match self { $($name::$variant => $text,)+ }
            }
        }
        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
        impl FromStr for $name {
            type Err = UnknownValue;
            fn from_str(s: &str) -> Result<Self, UnknownValue> {
                match s {
                    $($text => Ok($name::$variant),)+
                    other => Err(UnknownValue {
                        attribute: stringify!($name),
                        value: other.to_string(),
                    }),
                }
            }
        }
        impl Default for $name {
            fn default() -> Self {
                $name::$default
            }
        }
    };
}

string_enum!(
    /// FMI 2.0 causality; `local` is the standard's default.
    Causality {
        Parameter = "parameter",
        CalculatedParameter = "calculatedParameter",
        Input = "input",
        Output = "output",
        Local = "local",
        Independent = "independent",
    } default Local
);

string_enum!(
    /// FMI 2.0 variability; `continuous` is the standard's default.
    Variability {
        Constant = "constant",
        Fixed = "fixed",
        Tunable = "tunable",
        Discrete = "discrete",
        Continuous = "continuous",
    } default Continuous
);

string_enum!(
    /// FMI 2.0 `initial` attribute.
    Initial {
        Exact = "exact",
        Approx = "approx",
        Calculated = "calculated",
    } default Calculated
);

impl ModelDescription {
    /// Parse a modelDescription.xml document.
    ///
    /// A variable that names a `<TypeDefinitions>` type (`declaredType`)
    /// takes the type's `unit`, `min`, `max` and `nominal` where it does
    /// not give its own (FMI 2.0, 2.2.3: the variable's attributes win);
    /// the Reference FMUs declare their units this way.
    ///
    /// # Errors
    /// Malformed XML, another FMI version, two variables of one name, a
    /// `declaredType` that is not defined, a type definition of another
    /// base type than the variable, or two aliases (one value reference
    /// and base type) that both give a start value (FMI 2.0, 2.2.7).
    pub fn from_xml(text: &str) -> Result<Self, SchemaError> {
        let mut md: ModelDescription = quick_xml::de::from_str(text)?;
        if !md.fmi_version.starts_with("2.") {
            return Err(SchemaError::Version(md.fmi_version));
        }
        let types: TypeDefinitionsOnly = quick_xml::de::from_str(text)?;
        md.apply_type_definitions(&types.type_definitions.unwrap_or_default().types)?;
        md.refuse_duplicates()?;
        Ok(md)
    }

    /// Give each variable with a `declaredType` the type's attributes it
    /// does not set itself.
    fn apply_type_definitions(&mut self, types: &[SimpleType]) -> Result<(), SchemaError> {
        for v in &mut self.model_variables.variables {
            let declared = match &v.kind {
                VariableKind::Real(r) => r.declared_type.clone(),
                VariableKind::Integer(i) | VariableKind::Enumeration(i) => i.declared_type.clone(),
                _ => None,
            };
            let Some(name) = declared else { continue };
            let Some(t) = types.iter().find(|t| t.name == name) else {
                return Err(SchemaError::Invalid(format!(
                    "variable '{}': declaredType '{name}' is not defined in <TypeDefinitions>",
                    v.name
                )));
            };
            match (&mut v.kind, &t.kind) {
                (VariableKind::Real(r), SimpleKind::Real(d)) => {
                    r.unit = r.unit.take().or_else(|| d.unit.clone());
                    r.min = r.min.or(d.min);
                    r.max = r.max.or(d.max);
                    r.nominal = r.nominal.or(d.nominal);
                }
                (VariableKind::Integer(i), SimpleKind::Integer(d)) => {
                    i.min = i.min.or(d.min);
                    i.max = i.max.or(d.max);
                }
                (VariableKind::Enumeration(i), SimpleKind::Enumeration(d)) => {
                    i.min = i.min.or(d.min);
                    i.max = i.max.or(d.max);
                }
                _ => {
                    return Err(SchemaError::Invalid(format!(
                        "variable '{}' is a {} but its declaredType '{name}' is not",
                        v.name,
                        v.type_name()
                    )));
                }
            }
        }
        Ok(())
    }

    /// Refuse two variables of one name, and aliases (one value reference
    /// and base type) that both give a start value.
    fn refuse_duplicates(&self) -> Result<(), SchemaError> {
        let vars = &self.model_variables.variables;
        let mut names = std::collections::HashMap::new();
        let mut refs: std::collections::HashMap<(u32, &str), usize> =
            std::collections::HashMap::new();
        for (i, v) in vars.iter().enumerate() {
            if let Some(j) = names.insert(v.name.as_str(), i) {
                return Err(SchemaError::Invalid(format!(
                    "two variables are named '{}' (variables {} and {} of ModelVariables)",
                    v.name,
                    j + 1,
                    i + 1
                )));
            }
            let base = match v.var_type() {
                Some(t) => t.name(),
                None => "String",
            };
            let key = (v.value_reference, base);
            if let Some(&j) = refs.get(&key) {
                let w = &vars[j];
                if w.has_start() && v.has_start() {
                    return Err(SchemaError::Invalid(format!(
                        "variables '{}' and '{}' have the same {base} valueReference {} \
                         (aliases) and both give a start value: at most one variable \
                         of an alias set may (FMI 2.0, 2.2.7)",
                        w.name, v.name, v.value_reference
                    )));
                }
            } else {
                refs.insert(key, i);
            }
        }
        Ok(())
    }

    /// Write the document, indented, with an XML declaration.
    pub fn to_xml(&self) -> Result<String, SchemaError> {
        let mut body = String::new();
        let mut ser = quick_xml::se::Serializer::new(&mut body);
        ser.indent(' ', 2);
        self.serialize(ser)?;
        Ok(format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"
        ))
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.model_variables
            .variables
            .iter()
            .find(|v| v.name == name)
    }

    /// The unit definition with this name.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.unit_definitions
            .as_ref()
            .and_then(|u| u.units.iter().find(|u| u.name == name))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="BouncingBall" guid="{1AE5E10D}" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="BouncingBall"/>
  <CoSimulation modelIdentifier="BouncingBall" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <LogCategories><Category name="logEvents" description="Log events"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="h" valueReference="1" causality="output" initial="exact"><Real start="1" unit="m"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="2" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="3" causality="input" variability="discrete"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="s" valueReference="4" causality="parameter" variability="fixed"><String start="x"/><Annotations><Tool name="x"><a b="1"/></Tool></Annotations></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/></Outputs>
    <InitialUnknowns><Unknown index="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn reads_a_reference_style_description() {
        let md = ModelDescription::from_xml(SAMPLE).unwrap();
        assert_eq!(md.model_name, "BouncingBall");
        assert_eq!(
            md.co_simulation.as_ref().unwrap().model_identifier,
            "BouncingBall"
        );
        assert!(md.co_simulation.as_ref().unwrap().can_get_and_set_fmu_state);
        let vars = &md.model_variables.variables;
        assert_eq!(vars.len(), 5);
        assert_eq!(vars[0].causality, Causality::Independent);
        assert_eq!(vars[1].initial, Some(Initial::Exact));
        assert_eq!(vars[1].variability, Variability::Continuous);
        assert_eq!(vars[1].unit(), Some("m"));
        assert_eq!(vars[2].type_name(), "Integer");
        assert_eq!(vars[2].start_value(), Some(3.0));
        assert_eq!(vars[3].start_value(), Some(1.0));
        assert_eq!(md.unit("m/s2").unwrap().base_unit.as_ref().unwrap().s, -2);
        assert_eq!(
            md.model_structure.outputs.as_ref().unwrap().unknowns[0].index,
            2
        );
    }

    #[test]
    fn round_trips_through_xml() {
        let mut md = ModelDescription::from_xml(SAMPLE).unwrap();
        md.model_exchange = None; // not written by this crate
        md.model_variables.variables[4].annotations = None;
        let text = md.to_xml().unwrap();
        let back = ModelDescription::from_xml(&text).unwrap();
        assert_eq!(md, back);
    }

    #[test]
    fn rejects_other_versions_and_garbage() {
        let v3 = SAMPLE.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"");
        assert!(
            ModelDescription::from_xml(&v3)
                .unwrap_err()
                .to_string()
                .contains("3.0")
        );
        assert!(ModelDescription::from_xml("<fmiModelDescription").is_err());
    }

    const TYPED: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="BouncingBall" guid="g">
  <CoSimulation modelIdentifier="BouncingBall"/>
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/></Unit><Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Position"><Real quantity="Position" unit="m" min="0"/></SimpleType>
    <SimpleType name="Velocity"><Real quantity="Velocity" unit="m/s"/></SimpleType>
    <SimpleType name="Mode"><Enumeration><Item name="a" value="1"/><Item name="b" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="h" valueReference="1" causality="output" initial="exact"><Real declaredType="Position" start="1"/></ScalarVariable>
    <ScalarVariable name="v" valueReference="2" causality="output" initial="exact"><Real declaredType="Velocity" unit="km/h" start="0"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="3" causality="parameter" variability="fixed"><Enumeration declaredType="Mode" start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;

    #[test]
    fn units_come_from_type_definitions_unless_the_variable_gives_one() {
        let md = ModelDescription::from_xml(TYPED).unwrap();
        let h = md.variable("h").unwrap();
        assert_eq!(h.unit(), Some("m"), "from the SimpleType Position");
        let VariableKind::Real(r) = &h.kind else {
            panic!("h is a Real")
        };
        assert_eq!(r.min, Some(0.0), "min also comes from the type");
        // the variable's own unit wins over its type's (FMI 2.0, 2.2.3)
        assert_eq!(md.variable("v").unwrap().unit(), Some("km/h"));
        assert_eq!(md.variable("mode").unwrap().start_value(), Some(1.0));
    }

    #[test]
    fn an_undefined_or_mistyped_declared_type_is_an_error() {
        let undefined = TYPED.replace("declaredType=\"Position\"", "declaredType=\"Length\"");
        let e = ModelDescription::from_xml(&undefined)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("'h'") && e.contains("'Length' is not defined"),
            "{e}"
        );
        let mistyped = TYPED.replace(
            "<Enumeration declaredType=\"Mode\"",
            "<Enumeration declaredType=\"Position\"",
        );
        let e = ModelDescription::from_xml(&mistyped)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("'mode' is a Enumeration") || e.contains("'mode'"),
            "{e}"
        );
    }

    #[test]
    fn duplicate_names_and_aliases_with_two_start_values_are_errors() {
        let twice = TYPED.replace("name=\"v\"", "name=\"h\"");
        let e = ModelDescription::from_xml(&twice).unwrap_err().to_string();
        assert!(e.contains("two variables are named 'h'"), "{e}");
        assert!(e.contains("variables 1 and 2"), "{e}");
        // same value reference and base type: aliases (FMI 2.0 allows
        // them), but only one of them may give a start value
        let alias = TYPED.replace("valueReference=\"2\"", "valueReference=\"1\"");
        let e = ModelDescription::from_xml(&alias).unwrap_err().to_string();
        assert!(
            e.contains("'h' and 'v' have the same Real valueReference 1"),
            "{e}"
        );
        let alias_ok = alias.replace("unit=\"km/h\" start=\"0\"", "unit=\"km/h\"");
        ModelDescription::from_xml(&alias_ok).expect("an alias without its own start value");
        // the same value reference on another base type is no alias
        let other_type = TYPED.replace("valueReference=\"3\"", "valueReference=\"1\"");
        ModelDescription::from_xml(&other_type).expect("Real 1 and Enumeration 1 differ");
    }
}
