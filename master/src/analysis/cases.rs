//! The cases of an analysis: `--set TARGET=VALUES` axes, combined as a
//! Cartesian product or zipped, each case a set of parameter overrides put
//! into the layout before it is checked.

use crate::layout::{Layout, ParamSpec, VarRef};

/// A `--set` axis, or a combination of them, that cannot be used.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SetError {
    #[error("--set {text}: expected ELEMENT.PARAM=V1,V2,...")]
    NoEquals { text: String },
    #[error("--set {text}: '{name}' is not ELEMENT.PARAM")]
    NotElementParam { text: String, name: String },
    #[error("--set {text}: {source}")]
    Values {
        text: String,
        #[source]
        source: ValuesError,
    },
    #[error("--zip needs axes of equal length: {axis} has {len} values, {first} has {first_len}")]
    ZipLengths {
        axis: String,
        len: usize,
        first: String,
        first_len: usize,
    },
    /// Two axes set one variable (`*` counts as every element): the
    /// later would silently replace the earlier.
    #[error(
        "--set {second} repeats --set {first}: both set {what}; give one axis with all the values"
    )]
    Repeated {
        first: String,
        second: String,
        what: String,
    },
    #[error("--set {target}: unknown element '{}' (the layout has: {known})", .target.element)]
    UnknownElement { target: VarRef, known: String },
}

/// A list of values (`a,b,c` or `start:stop:step`) that cannot be read.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ValuesError {
    #[error("no values")]
    Empty,
    #[error("'{0}' is not START:STOP:STEP")]
    NotRange(String),
    #[error("empty value in '{0}'")]
    EmptyValue(String),
    #[error("range {start}:{stop}:{step}: needs start <= stop and a positive step")]
    BadRange { start: f64, stop: f64, step: f64 },
    #[error("range {start}:{stop}:{step}: {n} values is too many")]
    TooMany {
        start: f64,
        stop: f64,
        step: f64,
        n: usize,
    },
}

/// One `--set TARGET=VALUES` axis. `TARGET` is `element.variable`, or
/// `*.variable` for every element of the layout. `VALUES` is a comma list
/// (`0.10,0.12`) or an inclusive range `start:stop:step` (`0.10:0.16:0.02`);
/// values stay text until the layout's checks parse them as the variable's
/// type.
#[derive(Debug, Clone, PartialEq)]
pub struct SetAxis {
    pub target: VarRef,
    pub values: Vec<String>,
}

impl SetAxis {
    pub fn parse(text: &str) -> Result<SetAxis, SetError> {
        let (name, values) = text.split_once('=').ok_or_else(|| SetError::NoEquals {
            text: text.to_string(),
        })?;
        let target = VarRef::parse(name.trim()).ok_or_else(|| SetError::NotElementParam {
            text: text.to_string(),
            name: name.to_string(),
        })?;
        let values = parse_values(values.trim()).map_err(|source| SetError::Values {
            text: text.to_string(),
            source,
        })?;
        Ok(SetAxis { target, values })
    }

    pub fn name(&self) -> String {
        self.target.to_string()
    }
}

/// `a,b,c` or `start:stop:step` (inclusive; the count is rounded, so
/// `0.1:0.16:0.02` gives 4 values).
pub fn parse_values(text: &str) -> Result<Vec<String>, ValuesError> {
    if text.is_empty() {
        return Err(ValuesError::Empty);
    }
    let parts: Vec<&str> = text.split(':').collect();
    if parts.len() == 3 {
        let n: Vec<f64> = parts
            .iter()
            .map(|p| p.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| ValuesError::NotRange(text.to_string()))?;
        return Ok(range(n[0], n[1], n[2])?
            .into_iter()
            .map(format_value)
            .collect());
    }
    let values: Vec<String> = text.split(',').map(|v| v.trim().to_string()).collect();
    if values.iter().any(String::is_empty) {
        return Err(ValuesError::EmptyValue(text.to_string()));
    }
    Ok(values)
}

/// Inclusive range `start, start + step, ... stop`.
pub fn range(start: f64, stop: f64, step: f64) -> Result<Vec<f64>, ValuesError> {
    if step.is_nan() || step <= 0.0 || !start.is_finite() || !stop.is_finite() || stop < start {
        return Err(ValuesError::BadRange { start, stop, step });
    }
    let n = ((stop - start) / step + 1e-9).floor() as usize + 1;
    if n > 100_000 {
        return Err(ValuesError::TooMany {
            start,
            stop,
            step,
            n,
        });
    }
    // start + i step, rounded to 12 significant digits so 0.1 + 2*0.01
    // reads as 0.12
    Ok((0..n)
        .map(|i| {
            let v = start + i as f64 * step;
            format!("{v:.12e}").parse::<f64>().unwrap_or(v)
        })
        .collect())
}

/// Shortest text that reads back as `v`.
pub fn format_value(v: f64) -> String {
    let mut b = ryu::Buffer::new();
    let s = b.format(v);
    s.strip_suffix(".0").unwrap_or(s).to_string()
}

/// How the axes combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Combine {
    /// Every combination (the Cartesian product), the first axis slowest.
    #[default]
    Product,
    /// Axes of equal length vary together: case i takes value i of each.
    Zip,
}

/// One run's overrides.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub index: usize,
    /// (target, value) per axis, in axis order.
    pub sets: Vec<(VarRef, String)>,
}

impl Case {
    /// `a.b=1 c.d=2`, for messages.
    pub fn label(&self) -> String {
        self.sets
            .iter()
            .map(|(t, v)| format!("{t}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The cases of a sweep. No axes: one case without overrides.
pub fn cases(axes: &[SetAxis], combine: Combine) -> Result<Vec<Case>, SetError> {
    for (j, b) in axes.iter().enumerate() {
        for a in &axes[..j] {
            let (ta, tb) = (&a.target, &b.target);
            let same_element = ta.element == tb.element || ta.element == "*" || tb.element == "*";
            if ta.variable == tb.variable && same_element {
                let element = if ta.element == "*" {
                    &tb.element
                } else {
                    &ta.element
                };
                return Err(SetError::Repeated {
                    first: a.name(),
                    second: b.name(),
                    what: if element == "*" {
                        format!("'{}' of every element", ta.variable)
                    } else {
                        format!("{element}.{}", ta.variable)
                    },
                });
            }
        }
    }
    if axes.is_empty() {
        return Ok(vec![Case {
            index: 0,
            sets: Vec::new(),
        }]);
    }
    let mut out = Vec::new();
    match combine {
        Combine::Zip => {
            let n = axes[0].values.len();
            if let Some(a) = axes.iter().find(|a| a.values.len() != n) {
                return Err(SetError::ZipLengths {
                    axis: a.name(),
                    len: a.values.len(),
                    first: axes[0].name(),
                    first_len: n,
                });
            }
            for i in 0..n {
                out.push(Case {
                    index: i,
                    sets: axes
                        .iter()
                        .map(|a| (a.target.clone(), a.values[i].clone()))
                        .collect(),
                });
            }
        }
        Combine::Product => {
            let total: usize = axes.iter().map(|a| a.values.len()).product();
            for i in 0..total {
                // mixed-radix digits, the last axis fastest
                let mut rest = i;
                let mut sets = vec![(axes[0].target.clone(), String::new()); axes.len()];
                for (k, a) in axes.iter().enumerate().rev() {
                    let n = a.values.len();
                    sets[k] = (a.target.clone(), a.values[rest % n].clone());
                    rest /= n;
                }
                out.push(Case { index: i, sets });
            }
        }
    }
    Ok(out)
}

/// Put a case's overrides into the layout as parameters (replacing a value
/// the layout sets, else adding one); `*` as the element means every
/// element. The layout's checks then treat them as any parameter.
pub fn apply_sets(layout: &mut Layout, sets: &[(VarRef, String)]) -> Result<(), SetError> {
    for (target, value) in sets {
        let indices: Vec<usize> = if target.element == "*" {
            (0..layout.elements.len()).collect()
        } else {
            match layout.element_index(&target.element) {
                Some(i) => vec![i],
                None => {
                    let known: Vec<&str> =
                        layout.elements.iter().map(|e| e.name.as_str()).collect();
                    return Err(SetError::UnknownElement {
                        target: target.clone(),
                        known: known.join(", "),
                    });
                }
            }
        };
        for i in indices {
            let e = &mut layout.elements[i];
            match e.params.iter_mut().find(|p| p.name == target.variable) {
                Some(p) => p.value = value.clone(),
                None => e.params.push(ParamSpec {
                    name: target.variable.clone(),
                    value: value.clone(),
                    line: e.line,
                }),
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(s: &str) -> SetAxis {
        SetAxis::parse(s).unwrap()
    }

    #[test]
    fn a_repeated_axis_is_an_error_not_a_silent_replacement() {
        // the same target twice: the first axis's values would be lost
        let e = cases(&[axis("a.m=1,2"), axis("a.m=3")], Combine::Product).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("--set a.m repeats --set a.m"), "{msg}");
        assert!(msg.contains("both set a.m"), "{msg}");
        // `*` overlaps every element's variable of that name
        let e = cases(&[axis("*.m=1"), axis("b.m=2")], Combine::Zip).unwrap_err();
        assert!(e.to_string().contains("both set b.m"), "{e}");
        // other variables or elements are independent axes: 2 x 2 cases
        let ok = cases(&[axis("a.m=1,2"), axis("b.m=3,4")], Combine::Product).unwrap();
        assert_eq!(ok.len(), 4);
        let ok = cases(&[axis("a.m=1,2"), axis("a.k=3,4")], Combine::Product).unwrap();
        assert_eq!(ok.len(), 4);
    }
}
