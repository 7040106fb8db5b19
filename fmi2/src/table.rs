//! The variable table: the single source of truth of an FMU's interface.
//!
//! A model registers its variables once; the value reference of a variable is
//! its index in the table, so getters and setters are plain array accesses and
//! the modelDescription.xml is generated from the same table.

use crate::error::RangeError;
pub use fmi2_schema::VarType;
use fmi2_schema::{
    BaseUnit, BooleanType, Causality, Initial, IntegerType, RealType, ScalarVariable, Variability,
    VariableKind,
};
use serde::{Deserialize, Serialize};

/// A value reference: the index of a variable in its table and in [`Values`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Vr(pub u32);

/// One scalar variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    /// Start value (Booleans as 0/1); required for parameters and inputs.
    pub start: Option<f64>,
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub description: String,
    /// An output's group (see [`Variable::in_group`]): 0, the default,
    /// for outputs the model writes at every step.
    pub group: u8,
}

impl Variable {
    fn new(name: &str, ty: VarType, causality: Causality, variability: Variability) -> Self {
        Variable {
            name: name.to_string(),
            ty,
            causality,
            variability,
            initial: None,
            start: None,
            unit: None,
            min: None,
            max: None,
            description: String::new(),
            group: 0,
        }
    }

    /// A fixed Real parameter with a start value and unit ("" for none).
    pub fn param(name: &str, start: f64, unit: &'static str, description: &str) -> Self {
        let mut v = Self::new(
            name,
            VarType::Real,
            Causality::Parameter,
            Variability::Fixed,
        );
        v.initial = Some(Initial::Exact);
        v.start = Some(start);
        v.unit = (!unit.is_empty()).then_some(unit);
        v.description = description.to_string();
        v
    }

    /// A fixed Boolean parameter.
    pub fn bool_param(name: &str, start: bool, description: &str) -> Self {
        let mut v = Self::new(
            name,
            VarType::Boolean,
            Causality::Parameter,
            Variability::Fixed,
        );
        v.initial = Some(Initial::Exact);
        v.start = Some(f64::from(u8::from(start)));
        v.description = description.to_string();
        v
    }

    /// A continuous Real input with a start value.
    pub fn input(name: &str, start: f64, unit: &'static str, description: &str) -> Self {
        let mut v = Self::new(
            name,
            VarType::Real,
            Causality::Input,
            Variability::Continuous,
        );
        v.start = Some(start);
        v.unit = (!unit.is_empty()).then_some(unit);
        v.description = description.to_string();
        v
    }

    /// A discrete Boolean input.
    pub fn bool_input(name: &str, start: bool, description: &str) -> Self {
        let mut v = Self::new(
            name,
            VarType::Boolean,
            Causality::Input,
            Variability::Discrete,
        );
        v.start = Some(f64::from(u8::from(start)));
        v.description = description.to_string();
        v
    }

    /// A continuous Real output computed by the model.
    pub fn output(name: &str, unit: &'static str, description: &str) -> Self {
        let mut v = Self::new(
            name,
            VarType::Real,
            Causality::Output,
            Variability::Continuous,
        );
        v.initial = Some(Initial::Calculated);
        v.unit = (!unit.is_empty()).then_some(unit);
        v.description = description.to_string();
        v
    }

    /// Lower bound, checked on every set.
    pub fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    /// Upper bound, checked on every set.
    pub fn max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }

    /// Put an output in group `group` (1 to [`MAX_GROUP`]): the outputs of
    /// a group are written together by [`crate::CoSimModel::write_outputs`]
    /// when a getter first reads one of them after a step, not by every
    /// step (a master that reads the hinge ports every step and the rest
    /// at its record interval pays for the rest at that interval). Group 0
    /// is the default: written by the step itself.
    pub fn in_group(mut self, group: u8) -> Self {
        self.set_group(group);
        self
    }

    /// [`Variable::in_group`] in place; panics on a group above
    /// [`MAX_GROUP`] (a programming error in the model's table).
    fn set_group(&mut self, group: u8) {
        assert!(
            group <= MAX_GROUP,
            "{}: output group {group} is above {MAX_GROUP}",
            self.name
        );
        self.group = group;
    }

    /// Whether fmi2Set* may change this variable in the given phase.
    pub fn settable(&self, phase: SetPhase) -> bool {
        if self.variability == Variability::Constant {
            return false;
        }
        let has_start_value = matches!(self.initial, Some(Initial::Exact | Initial::Approx))
            || self.causality == Causality::Input;
        match phase {
            SetPhase::Instantiated => has_start_value,
            SetPhase::Initialization => {
                self.initial == Some(Initial::Exact) || self.causality == Causality::Input
            }
            SetPhase::Stepping => {
                self.causality == Causality::Input
                    || (self.causality == Causality::Parameter
                        && self.variability == Variability::Tunable)
            }
        }
    }

    /// Check a value against type, finiteness and bounds; the error names
    /// the variable.
    pub fn check(&self, value: f64) -> Result<(), RangeError> {
        let name = || self.name.clone();
        if !value.is_finite() {
            return Err(RangeError::NotFinite {
                name: name(),
                value,
            });
        }
        if let Some(min) = self.min
            && value < min
        {
            return Err(RangeError::Below {
                name: name(),
                value,
                min,
            });
        }
        if let Some(max) = self.max
            && value > max
        {
            return Err(RangeError::Above {
                name: name(),
                value,
                max,
            });
        }
        Ok(())
    }

    fn scalar_variable(&self, vr: u32) -> ScalarVariable {
        let kind = match self.ty {
            VarType::Real => VariableKind::Real(RealType {
                unit: self.unit.map(str::to_string),
                start: self.start,
                min: self.min,
                max: self.max,
                ..RealType::default()
            }),
            VarType::Integer => VariableKind::Integer(IntegerType {
                start: self.start.map(|s| s as i32),
                min: self.min.map(|s| s as i32),
                max: self.max.map(|s| s as i32),
                ..IntegerType::default()
            }),
            VarType::Boolean => VariableKind::Boolean(BooleanType {
                start: self.start.map(|s| s != 0.0),
            }),
        };
        ScalarVariable {
            name: self.name.clone(),
            value_reference: vr,
            description: (!self.description.is_empty()).then(|| self.description.clone()),
            causality: self.causality,
            variability: self.variability,
            initial: self.initial,
            annotations: None,
            kind,
        }
    }
}

/// The phases of the FMI 2.0 state machine that decide what may be set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetPhase {
    Instantiated,
    Initialization,
    Stepping,
}

/// What a getter or setter needs to know of one variable, packed (24
/// bytes instead of the ~150 of a [`Variable`], so the checks of a call
/// read one short array): its type, in which phases it may be set, whether
/// it is a parameter, its bounds.
#[derive(Debug, Clone, Copy)]
pub struct Access {
    pub ty: VarType,
    /// [`Variable::settable`] in each [`SetPhase`], in declaration order.
    pub settable: [bool; 3],
    pub parameter: bool,
    /// The bit of the output's group ([`group_bit`]): 0 for every other
    /// variable and for outputs of group 0.
    pub groups: u32,
    /// The bounds, -f64::MAX / f64::MAX where there is none.
    pub min: f64,
    pub max: f64,
}

impl Access {
    pub fn of(v: &Variable) -> Access {
        Access {
            ty: v.ty,
            settable: [
                v.settable(SetPhase::Instantiated),
                v.settable(SetPhase::Initialization),
                v.settable(SetPhase::Stepping),
            ],
            parameter: v.causality == Causality::Parameter,
            groups: if v.causality == Causality::Output {
                group_bit(v.group)
            } else {
                0
            },
            min: v.min.unwrap_or(f64::NEG_INFINITY).max(-f64::MAX),
            max: v.max.unwrap_or(f64::INFINITY).min(f64::MAX),
        }
    }

    /// The value passes [`Variable::check`] (finite, within the bounds):
    /// the bounds are finite, so two comparisons also refuse the
    /// infinities and NaN.
    #[inline]
    pub fn accepts(&self, value: f64) -> bool {
        value >= self.min && value <= self.max
    }
}

/// The highest output group ([`Variable::in_group`]): a group is a bit of
/// a `u32`.
pub const MAX_GROUP: u8 = 31;

/// The bit of output group `group` in a mask of groups: 0 for group 0,
/// which is never written on demand, and for a number above
/// [`MAX_GROUP`], which [`Variable::in_group`] refuses.
pub const fn group_bit(group: u8) -> u32 {
    if group == 0 || group > MAX_GROUP {
        0
    } else {
        1 << group
    }
}

/// All variables of one model, in value-reference order.
#[derive(Debug, Clone, Default)]
pub struct VariableTable {
    vars: Vec<Variable>,
}

impl VariableTable {
    pub fn new() -> Self {
        Self::default()
    }

    /// Register a variable; its value reference is returned.
    ///
    /// Panics on a duplicate name: that is a programming error in the model's
    /// table, caught by every test that builds the table.
    pub fn add(&mut self, var: Variable) -> Vr {
        assert!(
            self.vars.iter().all(|v| v.name != var.name),
            "duplicate variable name {}",
            var.name
        );
        assert!(
            var.causality == Causality::Output || var.start.is_some(),
            "{} needs a start value",
            var.name
        );
        self.vars.push(var);
        Vr(self.vars.len() as u32 - 1)
    }

    pub fn len(&self) -> usize {
        self.vars.len()
    }

    /// Put the outputs registered from value reference `from` on that are
    /// in no group yet (group 0) in `group` (see [`Variable::in_group`]).
    pub fn group_outputs_from(&mut self, from: usize, group: u8) {
        for v in self.vars.iter_mut().skip(from) {
            if v.causality == Causality::Output && v.group == 0 {
                v.set_group(group);
            }
        }
    }

    /// Put output `vr` in `group` (see [`Variable::in_group`]).
    pub fn put_in_group(&mut self, vr: Vr, group: u8) {
        let v = &mut self.vars[vr.0 as usize];
        assert!(
            v.causality == Causality::Output,
            "{} is not an output",
            v.name
        );
        v.set_group(group);
    }

    pub fn is_empty(&self) -> bool {
        self.vars.is_empty()
    }

    pub fn get(&self, vr: u32) -> Option<&Variable> {
        self.vars.get(vr as usize)
    }

    pub fn iter(&self) -> impl Iterator<Item = (Vr, &Variable)> {
        self.vars.iter().enumerate().map(|(i, v)| (Vr(i as u32), v))
    }

    pub fn find(&self, name: &str) -> Option<Vr> {
        self.vars
            .iter()
            .position(|v| v.name == name)
            .map(|i| Vr(i as u32))
    }

    /// Start values of every variable (outputs start at 0).
    pub fn start_values(&self) -> Values {
        Values(self.vars.iter().map(|v| v.start.unwrap_or(0.0)).collect())
    }

    pub(crate) fn scalar_variables(&self) -> Vec<ScalarVariable> {
        self.iter().map(|(vr, v)| v.scalar_variable(vr.0)).collect()
    }

    /// The units the table uses, in first-use order.
    pub(crate) fn units(&self) -> Vec<&'static str> {
        let mut units: Vec<&'static str> = Vec::new();
        for u in self.vars.iter().filter_map(|v| v.unit) {
            if !units.contains(&u) {
                units.push(u);
            }
        }
        units
    }
}

/// The current value of every variable, indexed by value reference.
/// Booleans are stored as 0.0 / 1.0, Integers as whole numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Values(pub Vec<f64>);

impl Values {
    pub fn bool(&self, vr: Vr) -> bool {
        self.0[vr.0 as usize] != 0.0
    }

    pub fn set_bool(&mut self, vr: Vr, value: bool) {
        self.0[vr.0 as usize] = f64::from(u8::from(value));
    }

    /// Whether every value is finite (see [`all_finite`]).
    pub fn all_finite(&self) -> bool {
        all_finite(&self.0)
    }
}

/// Whether every value is finite. `v - v` is 0 for a finite value and NaN
/// for an infinite or NaN one, and NaN stays in a sum: four independent
/// sums without a branch, which the compiler vectorizes (about 2
/// instructions a value, against 10 for a search through the outputs by
/// index).
// `v - v` is the point (0 or NaN), not a mistake
#[allow(clippy::eq_op)]
pub fn all_finite(values: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let chunks = values.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v - v;
        }
    }
    acc.iter().all(|a| *a == 0.0) && rest.iter().all(|v| v.is_finite())
}

impl std::ops::Index<Vr> for Values {
    type Output = f64;
    fn index(&self, vr: Vr) -> &f64 {
        &self.0[vr.0 as usize]
    }
}

impl std::ops::IndexMut<Vr> for Values {
    fn index_mut(&mut self, vr: Vr) -> &mut f64 {
        &mut self.0[vr.0 as usize]
    }
}

/// SI base-unit exponents of the units our models use.
pub fn base_unit(name: &str) -> Option<BaseUnit> {
    let b = |kg, m, s, rad| BaseUnit {
        kg,
        m,
        s,
        rad,
        ..BaseUnit::default()
    };
    Some(match name {
        "m" => b(0, 1, 0, 0),
        "s" => b(0, 0, 1, 0),
        "kg" => b(1, 0, 0, 0),
        "rad" => b(0, 0, 0, 1),
        "m/s" => b(0, 1, -1, 0),
        "m/s2" => b(0, 1, -2, 0),
        "rad/s" => b(0, 0, -1, 1),
        "N" => b(1, 1, -2, 0),
        "N.m" => b(1, 2, -2, 0),
        "N/m" => b(1, 0, -2, 0),
        "N.s/m" => b(1, 0, -1, 0),
        "N.s2/m2" => b(1, -1, 0, 0),
        "N.m/rad" => BaseUnit {
            rad: -1,
            ..b(1, 2, -2, 0)
        },
        "N.m.s/rad" => BaseUnit {
            rad: -1,
            ..b(1, 2, -1, 0)
        },
        "kg.m2" => b(1, 2, 0, 0),
        "kg/s" => b(1, 0, -1, 0),
        "W" => b(1, 2, -3, 0),
        "Pa" => b(1, -1, -2, 0),
        "1/rad" => BaseUnit {
            rad: -1,
            ..BaseUnit::default()
        },
        "kg/ha" => BaseUnit {
            factor: Some(1e-4),
            ..b(1, -2, 0, 0)
        },
        "kg/m2" => b(1, -2, 0, 0),
        "Hz" => b(0, 0, -1, 0),
        "1/s2" => b(0, 0, -2, 0),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_finite_finds_an_infinite_or_nan_value_anywhere() {
        // every position of a chunk and of the remainder (10 values: two
        // chunks of 4 and 2 left), each kind of non-finite value
        assert!(Values(vec![1.0; 10]).all_finite());
        assert!(Values(vec![]).all_finite());
        assert!(Values(vec![f64::MAX, -f64::MAX, f64::MIN_POSITIVE, 0.0, -0.0]).all_finite());
        for i in 0..10 {
            for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                let mut v = vec![1.0; 10];
                v[i] = bad;
                assert!(!Values(v).all_finite(), "{bad} at {i}");
            }
        }
    }

    #[test]
    fn value_reference_is_the_table_index() {
        let mut t = VariableTable::new();
        let a = t.add(Variable::param("a", 1.0, "m", "first"));
        let b = t.add(Variable::output("b", "m/s", "second"));
        assert_eq!((a, b), (Vr(0), Vr(1)));
        assert_eq!(t.find("b"), Some(b));
        assert_eq!(t.start_values().0, vec![1.0, 0.0]);
    }

    #[test]
    fn set_rules_follow_the_fmi2_state_machine() {
        let p = Variable::param("p", 1.0, "", "");
        let i = Variable::input("i", 0.0, "", "");
        let o = Variable::output("o", "", "");
        assert!(p.settable(SetPhase::Instantiated) && p.settable(SetPhase::Initialization));
        assert!(
            !p.settable(SetPhase::Stepping),
            "fixed parameter after init"
        );
        assert!(i.settable(SetPhase::Stepping));
        assert!(!o.settable(SetPhase::Instantiated) && !o.settable(SetPhase::Stepping));
    }

    /// The packed access the getters and setters check first says what the
    /// full variable says: for every kind of variable, phase and value (the
    /// full checks then only run to name what failed).
    #[test]
    fn packed_access_agrees_with_the_variable() {
        let vars = [
            Variable::param("mass", 1.0, "kg", "").min(1.0).max(10.0),
            Variable::param("f", 0.1, "", ""),
            Variable::input("u", 0.0, "N", "").max(5.0),
            Variable::input("v", 0.0, "N", "").min(-2.0),
            Variable::output("y", "m", ""),
        ];
        let phases = [
            SetPhase::Instantiated,
            SetPhase::Initialization,
            SetPhase::Stepping,
        ];
        let values = [
            -f64::MAX,
            -1e300,
            -3.0,
            -2.0,
            0.0,
            1.0,
            5.0,
            10.0,
            11.0,
            f64::MAX,
            f64::NAN,
        ];
        for v in &vars {
            let a = Access::of(v);
            assert_eq!(a.ty, v.ty);
            assert_eq!(a.parameter, v.causality == Causality::Parameter);
            for p in phases {
                assert_eq!(a.settable[p as usize], v.settable(p), "{} {p:?}", v.name);
            }
            for x in values.iter().chain(&[f64::INFINITY, f64::NEG_INFINITY]) {
                assert_eq!(a.accepts(*x), v.check(*x).is_ok(), "{} = {x}", v.name);
            }
        }
    }

    #[test]
    fn check_names_the_variable_and_the_bound() {
        let v = Variable::param("mass", 1.0, "kg", "").min(1.0);
        assert!(v.check(2.0).is_ok());
        assert_eq!(
            v.check(-5.0).unwrap_err().to_string(),
            "mass = -5 is below its minimum 1"
        );
        assert!(v.check(f64::NAN).unwrap_err().to_string().contains("mass"));
    }

    #[test]
    fn every_unit_we_use_has_base_units() {
        for u in ["m", "N.m", "kg/ha", "N.s/m", "rad/s"] {
            assert!(base_unit(u).is_some(), "{u}");
        }
    }
}
