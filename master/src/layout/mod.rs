//! The layout (connection) file: which elements, how they are joined, what
//! drives them and how the run goes.
//!
//! Reading happens in two passes, each reporting every problem it finds
//! with the file and line ([`Diagnostics`]):
//! 1. [`scan`]: quick-xml's event reader checks the vocabulary (tags and
//!    attributes) and records the line of each tag;
//! 2. serde (quick-xml's deserializer) reads the document into raw structs,
//!    which [`Layout::parse`] turns into typed ones (numbers, kinds,
//!    references, defaults, signal tables).
//!
//! What a layout means for its FMUs is checked afterwards, by
//! [`crate::check`], into the [`crate::resolved`] system.
//!
//! ```xml
//! <layout name="tractor-hopper-seeder">
//!   <element name="tractor" fmu="../target/fmu/tractor.fmu">
//!     <param name="x0" value="0"/>
//!   </element>
//!   <element name="hopper" fmu="../target/fmu/hopper.fmu"/>
//!   <hinge name="drawbar" kind="ball" from="tractor.D_hr" to="hopper.D_hf"
//!          stiffness="1e7" damping="2e5"/>
//!   <connect from="seeder.seed_demand" to="hopper.seed_outflow"/>
//!   <signal to="tractor.speed_ref" kind="ramp" t0="0" t1="5" v0="0" v1="2.8"/>
//!   <run start="0" stop="60" step="0.001" algorithm="jacobi">
//!     <record variables="*.x *.y *.speed drawbar.*" interval="0.01"/>
//!   </run>
//! </layout>
//! ```

mod diagnostics;
mod read;
pub mod scan;
pub mod signal;

use std::fmt;
use std::path::PathBuf;

pub use diagnostics::{At, Diagnostic, Diagnostics, LayoutError};
pub use signal::{Shape, Table, TableError};

/// Default hinge translational stiffness, N/m: a 10 kN drawbar pull opens
/// the hinge by 1 mm.
pub const DEFAULT_STIFFNESS: f64 = 1.0e7;
/// Default hinge translational damping, N s/m (damping ratio about 0.4 for a
/// 6 t reduced mass; inside the explicit-coupling stability window
/// k h / 2 < c < 2 mu / h for 1 ms <= h <= 10 ms, see [`crate::coupling::stability`]).
pub const DEFAULT_DAMPING: f64 = 2.0e5;
/// Default rigid-mount rotational stiffness, N m/rad.
pub const DEFAULT_ROT_STIFFNESS: f64 = 1.0e7;
/// Default rigid-mount rotational damping, N m s/rad.
pub const DEFAULT_ROT_DAMPING: f64 = 2.0e5;

/// `element.variable`, split at the first dot (variable names may contain
/// dots and brackets: `tractor.wheel[1].omega`).
#[derive(Debug, Clone, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct VarRef {
    pub element: String,
    pub variable: String,
}

impl VarRef {
    pub fn parse(text: &str) -> Option<VarRef> {
        let (e, v) = text.split_once('.')?;
        if e.is_empty() || v.is_empty() {
            return None;
        }
        Some(VarRef {
            element: e.to_string(),
            variable: v.to_string(),
        })
    }
}

impl fmt::Display for VarRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.element, self.variable)
    }
}

/// One component instance of the layout.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ElementSpec {
    pub name: String,
    /// The FMU, resolved against the layout file's folder.
    pub fmu: PathBuf,
    pub params: Vec<ParamSpec>,
    /// Host the FMU in a child process (`isolate="true"`): the run
    /// survives any fault of it.
    pub isolate: bool,
    /// The longest one call into this element's FMU may take, s (0: no
    /// limit); `None`: the run's (`--call-timeout`).
    pub call_timeout: Option<f64>,
    pub line: usize,
}

/// `<param name=".." value=".."/>`: the value's text, typed when checked
/// against the FMU's declaration.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ParamSpec {
    pub name: String,
    pub value: String,
    pub line: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum HingeKind {
    /// Ball hitch: force only.
    Ball,
    /// Rigid mount: force and moment.
    Rigid,
}

/// A hinge between two ports, `element.PORT` (PORT = D_hf, D_hr, ...).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct HingeSpec {
    pub name: String,
    pub kind: HingeKind,
    pub from: VarRef,
    pub to: VarRef,
    /// N/m
    pub stiffness: f64,
    /// N s/m
    pub damping: f64,
    /// N m/rad (rigid mounts)
    pub rot_stiffness: f64,
    /// N m s/rad (rigid mounts)
    pub rot_damping: f64,
    pub line: usize,
}

/// `<connect from="a.out" to="b.in"/>`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ConnectionSpec {
    pub from: VarRef,
    pub to: VarRef,
    pub line: usize,
}

/// `<signal to="a.in" kind=".." .../>`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SignalSpec {
    pub to: VarRef,
    pub shape: Shape,
    /// If given, must equal the input's declared unit.
    pub unit: Option<String>,
    /// The value attributes written `true` / `false` (read as 1 / 0): a
    /// Boolean literal on a Real or Integer input is an error.
    #[serde(default)]
    pub booleans: Vec<String>,
    pub line: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Algorithm {
    /// All elements step from the same communication point's outputs.
    Jacobi,
    /// Elements step one after the other in layout order, each seeing the
    /// outputs the earlier ones have just produced.
    GaussSeidel,
}

impl Algorithm {
    pub fn as_str(self) -> &'static str {
        match self {
            Algorithm::Jacobi => "jacobi",
            Algorithm::GaussSeidel => "gauss-seidel",
        }
    }
}

/// How often to record: every n macro steps, or every interval seconds.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Every {
    Steps(u32),
    Interval(f64),
}

impl Every {
    /// Record every this many macro steps of size `h`.
    pub fn decimation(self, h: f64) -> u64 {
        match self {
            Every::Steps(n) => u64::from(n.max(1)),
            Every::Interval(dt) => ((dt / h).round() as u64).max(1),
        }
    }
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RecordSpec {
    /// Patterns (`tractor.*`, `*.speed`, `hopper.product_mass`); `None`:
    /// every output of every element and every hinge quantity.
    pub patterns: Option<Vec<String>>,
    pub every: Every,
    pub line: Option<usize>,
    /// Whether the file gave `every` or `interval` (a default interval
    /// that is no whole number of macro steps is rounded with a warning;
    /// a given one is refused).
    #[serde(default)]
    pub given: bool,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RunSpec {
    pub start: f64,
    pub stop: f64,
    /// Macro (communication) step, s.
    pub step: f64,
    pub algorithm: Algorithm,
    /// Step the elements of a Jacobi step on as many threads as the
    /// process has CPUs, when measured faster than one (see
    /// `coupling/governor.rs`).
    pub parallel: bool,
    /// A hinge gap beyond this (m) means the run diverged.
    pub max_gap: f64,
    pub record: RecordSpec,
    pub line: Option<usize>,
    /// Run even when the estimate of steps is beyond
    /// [`crate::check`]'s limit (`--force`; never set by the file).
    #[serde(default)]
    pub force: bool,
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            start: 0.0,
            stop: 10.0,
            step: 1e-3,
            algorithm: Algorithm::Jacobi,
            parallel: false,
            max_gap: 1.0,
            record: RecordSpec {
                patterns: None,
                every: Every::Interval(0.01),
                line: None,
                given: false,
            },
            line: None,
            force: false,
        }
    }
}

/// Relative tolerance on "a whole number of steps": the decimal times of a
/// layout (0.1 s at 1 ms) are not exact in binary.
pub const WHOLE_STEPS_TOLERANCE: f64 = 1e-9;

/// `x` as a whole number, if it is one within [`WHOLE_STEPS_TOLERANCE`].
pub fn whole(x: f64) -> Option<f64> {
    let n = x.round();
    ((x - n).abs() <= WHOLE_STEPS_TOLERANCE * n.abs().max(1.0)).then_some(n)
}

impl RunSpec {
    /// The macro steps from start to stop: `n` steps of `step`, then,
    /// when stop - start is no whole number of steps, one shorter last
    /// step (its size) that ends at the stop time exactly.
    pub fn step_plan(&self) -> (u64, Option<f64>) {
        let q = (self.stop - self.start) / self.step;
        if let Some(n) = whole(q) {
            return (n.max(1.0) as u64, None);
        }
        let n = q.floor().max(0.0);
        let rest = self.stop - (self.start + n * self.step);
        (n as u64, Some(rest))
    }

    /// How many macro steps the run takes (the shorter last one included).
    pub fn n_steps(&self) -> u64 {
        let (n, last) = self.step_plan();
        n + u64::from(last.is_some())
    }

    /// What is wrong with the times: not finite, a stop not after the
    /// start, a step or max_gap not positive.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (what, v) in [
            ("start", self.start),
            ("stop", self.stop),
            ("step", self.step),
        ] {
            if !v.is_finite() {
                out.push(format!("{what} ({v}) must be a finite number"));
            }
        }
        if self.stop <= self.start {
            out.push(format!(
                "stop ({}) must be after start ({})",
                self.stop, self.start
            ));
        }
        if self.step <= 0.0 {
            out.push(format!("step ({}) must be positive", self.step));
        }
        if self.max_gap.is_nan() || self.max_gap <= 0.0 {
            out.push("max_gap must be positive".into());
        }
        out
    }
}

/// A parsed layout file (not yet checked against the FMUs).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Layout {
    /// The file it was read from.
    pub path: PathBuf,
    pub name: Option<String>,
    pub elements: Vec<ElementSpec>,
    pub hinges: Vec<HingeSpec>,
    pub connections: Vec<ConnectionSpec>,
    pub signals: Vec<SignalSpec>,
    pub run: RunSpec,
}

/// A finite number; `true`/`false` read as 1/0.
pub fn parse_number(s: &str) -> Option<f64> {
    match s.trim() {
        "true" => Some(1.0),
        "false" => Some(0.0),
        t => t.parse::<f64>().ok().filter(|x| x.is_finite()),
    }
}

impl Layout {
    /// The element with this name.
    pub fn element_index(&self, name: &str) -> Option<usize> {
        self.elements.iter().position(|e| e.name == name)
    }
}

/// Glob with `*` matching any run of characters (record patterns, `--final`).
pub fn glob_match(pattern: &str, text: &str) -> bool {
    let p = pattern.as_bytes();
    let t = text.as_bytes();
    let (mut pi, mut ti) = (0, 0);
    let (mut star, mut mark) = (None, 0);
    while ti < t.len() {
        if pi < p.len() && p[pi] == b'*' {
            star = Some(pi);
            mark = ti;
            pi += 1;
        } else if pi < p.len() && p[pi] == t[ti] {
            pi += 1;
            ti += 1;
        } else if let Some(s) = star {
            pi = s + 1;
            mark += 1;
            ti = mark;
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == b'*' {
        pi += 1;
    }
    pi == p.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globbing() {
        assert!(glob_match("tractor.*", "tractor.x"));
        assert!(glob_match("*.speed", "hopper.speed"));
        assert!(!glob_match("*.speed", "hopper.speed_ref"));
        assert!(glob_match("*wheel[*].omega", "tractor.wheel[2].omega"));
        assert!(glob_match("*", "a.b"));
        assert!(!glob_match("a.*.c", "a.b"));
        assert!(glob_match("a*b*c", "aXXbYYc"));
    }
}
