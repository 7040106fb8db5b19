//! The layout (connection) file: which elements, how they are joined, what
//! drives them and how the run goes.
//!
//! Reading happens in three passes, each reporting every problem it finds
//! with the file and line:
//! 1. [`scan`]: quick-xml's event reader checks the vocabulary (tags and
//!    attributes) and records the line of each tag;
//! 2. serde (quick-xml's deserializer) reads the document into raw structs,
//!    which [`Layout::parse`] turns into typed ones (numbers, kinds,
//!    references, defaults, signal tables);
//! 3. [`check::resolve`] checks the layout against the FMUs' interfaces
//!    (variables, causalities, types, units, inputs driven twice, hinge ports)
//!    before anything runs, and resolves every name to a value reference.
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

pub mod check;
pub mod scan;
pub mod signal;

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;

pub use check::{Resolved, resolve};
pub use signal::{Shape, Table};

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

/// One problem in a layout: where it is and what it is about.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub file: PathBuf,
    pub line: Option<usize>,
    pub element: Option<String>,
    pub variable: Option<String>,
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ":")?;
        match (&self.element, &self.variable) {
            (Some(e), Some(v)) => write!(f, " element '{e}', variable '{v}':")?,
            (Some(e), None) => write!(f, " element '{e}':")?,
            (None, Some(v)) => write!(f, " variable '{v}':")?,
            (None, None) => {}
        }
        write!(f, " {}", self.message)
    }
}

/// All problems found in a layout (never empty).
#[derive(Debug, Clone)]
pub struct LayoutError(pub Vec<Diagnostic>);

impl fmt::Display for LayoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for LayoutError {}

/// `element.variable`, split at the first dot (variable names may contain
/// dots and brackets: `tractor.wheel[1].omega`).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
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
#[derive(Debug, Clone)]
pub struct ElementSpec {
    pub name: String,
    /// The FMU, resolved against the layout file's folder.
    pub fmu: PathBuf,
    pub params: Vec<ParamSpec>,
    pub line: usize,
}

/// `<param name=".." value=".."/>`: the value's text, typed when checked
/// against the FMU's declaration.
#[derive(Debug, Clone)]
pub struct ParamSpec {
    pub name: String,
    pub value: String,
    pub line: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HingeKind {
    /// Ball hitch: force only.
    Ball,
    /// Rigid mount: force and moment.
    Rigid,
}

/// A hinge between two ports, `element.PORT` (PORT = D_hf, D_hr, ...).
#[derive(Debug, Clone)]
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
#[derive(Debug, Clone)]
pub struct ConnectionSpec {
    pub from: VarRef,
    pub to: VarRef,
    pub line: usize,
}

/// `<signal to="a.in" kind=".." .../>`.
#[derive(Debug, Clone)]
pub struct SignalSpec {
    pub to: VarRef,
    pub shape: Shape,
    /// If given, must equal the input's declared unit.
    pub unit: Option<String>,
    pub line: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
#[derive(Debug, Clone, Copy, PartialEq)]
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

#[derive(Debug, Clone)]
pub struct RecordSpec {
    /// Patterns (`tractor.*`, `*.speed`, `hopper.product_mass`); `None`:
    /// every output of every element and every hinge quantity.
    pub patterns: Option<Vec<String>>,
    pub every: Every,
    pub line: Option<usize>,
}

#[derive(Debug, Clone)]
pub struct RunSpec {
    pub start: f64,
    pub stop: f64,
    /// Macro (communication) step, s.
    pub step: f64,
    pub algorithm: Algorithm,
    /// Step the elements of a Jacobi step on rayon's threads.
    pub parallel: bool,
    /// A hinge gap beyond this (m) means the run diverged.
    pub max_gap: f64,
    pub record: RecordSpec,
    pub line: Option<usize>,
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
            },
            line: None,
        }
    }
}

/// A parsed layout file (not yet checked against the FMUs).
#[derive(Debug, Clone)]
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

// ---------------------------------------------------------------- raw serde

#[derive(Debug, Deserialize)]
#[serde(rename = "layout")]
struct RawLayout {
    #[serde(rename = "@name", default)]
    name: Option<String>,
    #[serde(rename = "$value", default)]
    items: Vec<RawItem>,
}

#[derive(Debug, Deserialize)]
enum RawItem {
    #[serde(rename = "element")]
    Element(RawElement),
    #[serde(rename = "hinge")]
    Hinge(RawAttrs),
    #[serde(rename = "connect")]
    Connect(RawAttrs),
    #[serde(rename = "signal")]
    Signal(RawAttrs),
    #[serde(rename = "run")]
    Run(RawRun),
}

#[derive(Debug, Deserialize)]
struct RawElement {
    #[serde(rename = "@name", default)]
    name: Option<String>,
    #[serde(rename = "@fmu", default)]
    fmu: Option<String>,
    #[serde(rename = "param", default)]
    params: Vec<RawParam>,
}

#[derive(Debug, Deserialize)]
struct RawParam {
    #[serde(rename = "@name", default)]
    name: Option<String>,
    #[serde(rename = "@value", default)]
    value: Option<String>,
}

/// The attributes of hinge, connect and signal, all optional text here:
/// the typed pass reports what is missing or malformed with its line.
#[derive(Debug, Deserialize, Default)]
struct RawAttrs {
    #[serde(rename = "@name", default)]
    name: Option<String>,
    #[serde(rename = "@kind", default)]
    kind: Option<String>,
    #[serde(rename = "@from", default)]
    from: Option<String>,
    #[serde(rename = "@to", default)]
    to: Option<String>,
    #[serde(rename = "@stiffness", default)]
    stiffness: Option<String>,
    #[serde(rename = "@damping", default)]
    damping: Option<String>,
    #[serde(rename = "@rot_stiffness", default)]
    rot_stiffness: Option<String>,
    #[serde(rename = "@rot_damping", default)]
    rot_damping: Option<String>,
    #[serde(rename = "@unit", default)]
    unit: Option<String>,
    #[serde(rename = "@value", default)]
    value: Option<String>,
    #[serde(rename = "@t0", default)]
    t0: Option<String>,
    #[serde(rename = "@t1", default)]
    t1: Option<String>,
    #[serde(rename = "@v0", default)]
    v0: Option<String>,
    #[serde(rename = "@v1", default)]
    v1: Option<String>,
    #[serde(rename = "@amplitude", default)]
    amplitude: Option<String>,
    #[serde(rename = "@frequency", default)]
    frequency: Option<String>,
    #[serde(rename = "@phase", default)]
    phase: Option<String>,
    #[serde(rename = "@offset", default)]
    offset: Option<String>,
    #[serde(rename = "@file", default)]
    file: Option<String>,
    #[serde(rename = "@column", default)]
    column: Option<String>,
}

#[derive(Debug, Deserialize)]
struct RawRun {
    #[serde(rename = "@start", default)]
    start: Option<String>,
    #[serde(rename = "@stop", default)]
    stop: Option<String>,
    #[serde(rename = "@step", default)]
    step: Option<String>,
    #[serde(rename = "@algorithm", default)]
    algorithm: Option<String>,
    #[serde(rename = "@parallel", default)]
    parallel: Option<String>,
    #[serde(rename = "@max_gap", default)]
    max_gap: Option<String>,
    #[serde(rename = "record", default)]
    record: Option<RawRecord>,
}

#[derive(Debug, Deserialize)]
struct RawRecord {
    #[serde(rename = "@variables", default)]
    variables: Option<String>,
    #[serde(rename = "@every", default)]
    every: Option<String>,
    #[serde(rename = "@interval", default)]
    interval: Option<String>,
}

// ------------------------------------------------------------ typed reading

/// Collects diagnostics for one file.
struct Sink<'a> {
    file: &'a Path,
    errors: Vec<Diagnostic>,
}

impl Sink<'_> {
    fn err(&mut self, line: usize, element: Option<&str>, variable: Option<&str>, msg: String) {
        self.errors.push(Diagnostic {
            file: self.file.to_path_buf(),
            line: Some(line),
            element: element.map(str::to_string),
            variable: variable.map(str::to_string),
            message: msg,
        });
    }

    fn required<'s>(
        &mut self,
        v: &'s Option<String>,
        tag: &str,
        attr: &str,
        line: usize,
    ) -> Option<&'s str> {
        match v.as_deref() {
            Some(s) => Some(s),
            None => {
                self.err(
                    line,
                    None,
                    None,
                    format!("<{tag}> needs a '{attr}' attribute"),
                );
                None
            }
        }
    }

    /// A number attribute: `default` if absent, an error if malformed.
    fn number(&mut self, v: &Option<String>, attr: &str, default: f64, line: usize) -> f64 {
        match v.as_deref() {
            None => default,
            Some(s) => match parse_number(s) {
                Some(x) => x,
                None => {
                    self.err(
                        line,
                        None,
                        None,
                        format!("{attr}=\"{s}\" is not a finite number"),
                    );
                    default
                }
            },
        }
    }

    fn var_ref(&mut self, v: Option<&str>, attr: &str, line: usize) -> Option<VarRef> {
        let s = v?;
        let r = VarRef::parse(s);
        if r.is_none() {
            self.err(
                line,
                None,
                None,
                format!("{attr}=\"{s}\" should be 'element.variable'"),
            );
        }
        r
    }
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
    /// Read and parse a layout file.
    pub fn load(path: &Path) -> Result<Layout, LayoutError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            LayoutError(vec![Diagnostic {
                file: path.to_path_buf(),
                line: None,
                element: None,
                variable: None,
                message: format!("cannot read the layout: {e}"),
            }])
        })?;
        Layout::parse(&text, path)
    }

    /// Parse layout text; `path` names the file in errors and anchors the
    /// relative FMU and table paths.
    pub fn parse(text: &str, path: &Path) -> Result<Layout, LayoutError> {
        let lines = scan::scan(text, path).map_err(LayoutError)?;
        let raw: RawLayout = quick_xml::de::from_str(text).map_err(|e| {
            LayoutError(vec![Diagnostic {
                file: path.to_path_buf(),
                line: Some(lines.root),
                element: None,
                variable: None,
                message: format!("cannot read the layout: {e}"),
            }])
        })?;
        let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut sink = Sink {
            file: path,
            errors: Vec::new(),
        };
        let mut layout = Layout {
            path: path.to_path_buf(),
            name: raw.name,
            elements: Vec::new(),
            hinges: Vec::new(),
            connections: Vec::new(),
            signals: Vec::new(),
            run: RunSpec::default(),
        };
        if raw.items.len() != lines.items.len() {
            // Cannot happen once the scan passed; guard the line mapping.
            sink.err(
                lines.root,
                None,
                None,
                format!(
                    "internal: {} items read, {} tags seen",
                    raw.items.len(),
                    lines.items.len()
                ),
            );
            return Err(LayoutError(sink.errors));
        }
        let mut element_index = 0;
        let mut run_seen: Option<usize> = None;
        for (item, (_, line)) in raw.items.into_iter().zip(lines.items.iter()) {
            let line = *line;
            match item {
                RawItem::Element(e) => {
                    let param_lines = &lines.params[element_index];
                    element_index += 1;
                    read_element(e, line, param_lines, &base, &mut sink, &mut layout);
                }
                RawItem::Hinge(a) => read_hinge(a, line, &mut sink, &mut layout),
                RawItem::Connect(a) => {
                    let from = sink.required(&a.from, "connect", "from", line);
                    let to = sink.required(&a.to, "connect", "to", line);
                    let from = sink.var_ref(from, "from", line);
                    let to = sink.var_ref(to, "to", line);
                    if let (Some(from), Some(to)) = (from, to) {
                        layout.connections.push(ConnectionSpec { from, to, line });
                    }
                }
                RawItem::Signal(a) => read_signal(a, line, &base, &mut sink, &mut layout),
                RawItem::Run(r) => {
                    if let Some(first) = run_seen {
                        sink.err(
                            line,
                            None,
                            None,
                            format!("a second <run> (the first is at line {first})"),
                        );
                    }
                    run_seen = Some(line);
                    read_run(r, line, lines.record, &mut sink, &mut layout.run);
                }
            }
        }
        // Names: unique, no dots, hinge names distinct from element names.
        let mut seen: Vec<(&str, usize)> = Vec::new();
        let mut dup = Vec::new();
        for (name, line) in layout
            .elements
            .iter()
            .map(|e| (e.name.as_str(), e.line))
            .chain(layout.hinges.iter().map(|h| (h.name.as_str(), h.line)))
        {
            if let Some((_, first)) = seen.iter().find(|(n, _)| *n == name) {
                dup.push((line, name.to_string(), *first));
            } else {
                seen.push((name, line));
            }
        }
        for (line, name, first) in dup {
            sink.err(
                line,
                Some(&name),
                None,
                format!("the name '{name}' is already used at line {first}"),
            );
        }
        if layout.elements.is_empty() {
            sink.err(lines.root, None, None, "the layout has no <element>".into());
        }
        if sink.errors.is_empty() {
            Ok(layout)
        } else {
            Err(LayoutError(sink.errors))
        }
    }

    /// The element with this name.
    pub fn element_index(&self, name: &str) -> Option<usize> {
        self.elements.iter().position(|e| e.name == name)
    }
}

fn valid_name(s: &str) -> bool {
    !s.is_empty() && !s.contains('.') && !s.contains('*') && !s.chars().any(char::is_whitespace)
}

fn read_element(
    e: RawElement,
    line: usize,
    param_lines: &[usize],
    base: &Path,
    sink: &mut Sink<'_>,
    layout: &mut Layout,
) {
    let name = sink
        .required(&e.name, "element", "name", line)
        .map(str::to_string);
    let fmu = sink
        .required(&e.fmu, "element", "fmu", line)
        .map(str::to_string);
    let (Some(name), Some(fmu)) = (name, fmu) else {
        return;
    };
    if !valid_name(&name) {
        sink.err(
            line,
            Some(&name),
            None,
            "element names must be non-empty, without '.', '*' or spaces".into(),
        );
    }
    let mut params: Vec<ParamSpec> = Vec::new();
    for (p, &pline) in e.params.into_iter().zip(param_lines) {
        let pname = sink
            .required(&p.name, "param", "name", pline)
            .map(str::to_string);
        let value = sink
            .required(&p.value, "param", "value", pline)
            .map(str::to_string);
        if let (Some(pname), Some(value)) = (pname, value) {
            if let Some(prev) = params.iter().find(|q| q.name == pname) {
                sink.err(
                    pline,
                    Some(&name),
                    Some(&pname),
                    format!("parameter set twice (also at line {})", prev.line),
                );
            }
            params.push(ParamSpec {
                name: pname,
                value,
                line: pline,
            });
        }
    }
    layout.elements.push(ElementSpec {
        name,
        fmu: base.join(fmu),
        params,
        line,
    });
}

fn read_hinge(a: RawAttrs, line: usize, sink: &mut Sink<'_>, layout: &mut Layout) {
    let kind = match a.kind.as_deref() {
        None | Some("ball") => Some(HingeKind::Ball),
        Some("rigid") => Some(HingeKind::Rigid),
        Some(other) => {
            sink.err(
                line,
                None,
                None,
                format!("hinge kind=\"{other}\": expected 'ball' or 'rigid'"),
            );
            None
        }
    };
    let from = sink.required(&a.from, "hinge", "from", line);
    let to = sink.required(&a.to, "hinge", "to", line);
    let from = sink.var_ref(from, "from", line);
    let to = sink.var_ref(to, "to", line);
    let stiffness = sink.number(&a.stiffness, "stiffness", DEFAULT_STIFFNESS, line);
    let damping = sink.number(&a.damping, "damping", DEFAULT_DAMPING, line);
    let rot_stiffness = sink.number(
        &a.rot_stiffness,
        "rot_stiffness",
        DEFAULT_ROT_STIFFNESS,
        line,
    );
    let rot_damping = sink.number(&a.rot_damping, "rot_damping", DEFAULT_ROT_DAMPING, line);
    for (v, what) in [
        (stiffness, "stiffness"),
        (damping, "damping"),
        (rot_stiffness, "rot_stiffness"),
        (rot_damping, "rot_damping"),
    ] {
        if v < 0.0 {
            sink.err(
                line,
                None,
                None,
                format!("hinge {what} must not be negative"),
            );
        }
    }
    if stiffness == 0.0 {
        sink.err(line, None, None, "hinge stiffness must be positive".into());
    }
    if kind == Some(HingeKind::Ball) && (a.rot_stiffness.is_some() || a.rot_damping.is_some()) {
        sink.err(
            line,
            None,
            None,
            "rot_stiffness / rot_damping apply to kind=\"rigid\" only".into(),
        );
    }
    let (Some(kind), Some(from), Some(to)) = (kind, from, to) else {
        return;
    };
    if from.element == to.element {
        sink.err(
            line,
            Some(&from.element),
            None,
            "a hinge joins two different elements".into(),
        );
    }
    let name = a
        .name
        .clone()
        .unwrap_or_else(|| format!("{}-{}", from.element, to.element));
    if !valid_name(&name) {
        sink.err(
            line,
            None,
            None,
            format!("hinge name '{name}' must be without '.', '*' or spaces"),
        );
    }
    layout.hinges.push(HingeSpec {
        name,
        kind,
        from,
        to,
        stiffness,
        damping,
        rot_stiffness,
        rot_damping,
        line,
    });
}

fn read_signal(a: RawAttrs, line: usize, base: &Path, sink: &mut Sink<'_>, layout: &mut Layout) {
    let to = sink.required(&a.to, "signal", "to", line);
    let to = sink.var_ref(to, "to", line);
    let kind = a.kind.as_deref().unwrap_or("constant");
    // which attributes each kind takes
    let takes: &[&str] = match kind {
        "constant" => &["value"],
        "step" => &["t0", "v0", "v1"],
        "ramp" => &["t0", "t1", "v0", "v1"],
        "sine" => &["amplitude", "frequency", "phase", "offset", "t0"],
        "table" => &["file", "column"],
        other => {
            sink.err(
                line,
                None,
                None,
                format!("signal kind=\"{other}\": expected constant, step, ramp, sine or table"),
            );
            return;
        }
    };
    let given = [
        ("value", &a.value),
        ("t0", &a.t0),
        ("t1", &a.t1),
        ("v0", &a.v0),
        ("v1", &a.v1),
        ("amplitude", &a.amplitude),
        ("frequency", &a.frequency),
        ("phase", &a.phase),
        ("offset", &a.offset),
        ("file", &a.file),
        ("column", &a.column),
    ];
    for (attr, v) in given {
        if v.is_some() && !takes.contains(&attr) {
            sink.err(
                line,
                None,
                None,
                format!(
                    "a {kind} signal takes no '{attr}' (it takes: {})",
                    takes.join(", ")
                ),
            );
        }
    }
    for (what, v) in [
        ("name", &a.name),
        ("from", &a.from),
        ("stiffness", &a.stiffness),
    ] {
        if v.is_some() {
            sink.err(line, None, None, format!("<signal> takes no '{what}'"));
        }
    }
    let shape = match kind {
        "constant" => {
            sink.required(&a.value, "signal", "value", line);
            Shape::Constant {
                value: sink.number(&a.value, "value", 0.0, line),
            }
        }
        "step" => {
            sink.required(&a.t0, "signal", "t0", line);
            sink.required(&a.v1, "signal", "v1", line);
            Shape::Step {
                t0: sink.number(&a.t0, "t0", 0.0, line),
                v0: sink.number(&a.v0, "v0", 0.0, line),
                v1: sink.number(&a.v1, "v1", 0.0, line),
            }
        }
        "ramp" => {
            for attr in ["t0", "t1", "v1"] {
                let v = given
                    .iter()
                    .find(|(n, _)| *n == attr)
                    .map(|(_, v)| *v)
                    .unwrap_or(&None);
                sink.required(v, "signal", attr, line);
            }
            let t0 = sink.number(&a.t0, "t0", 0.0, line);
            let t1 = sink.number(&a.t1, "t1", 1.0, line);
            if t1 <= t0 {
                sink.err(
                    line,
                    None,
                    None,
                    format!("ramp t1 ({t1}) must be after t0 ({t0})"),
                );
            }
            Shape::Ramp {
                t0,
                t1,
                v0: sink.number(&a.v0, "v0", 0.0, line),
                v1: sink.number(&a.v1, "v1", 0.0, line),
            }
        }
        "sine" => {
            sink.required(&a.amplitude, "signal", "amplitude", line);
            sink.required(&a.frequency, "signal", "frequency", line);
            Shape::Sine {
                amplitude: sink.number(&a.amplitude, "amplitude", 0.0, line),
                frequency: sink.number(&a.frequency, "frequency", 0.0, line),
                phase: sink.number(&a.phase, "phase", 0.0, line),
                offset: sink.number(&a.offset, "offset", 0.0, line),
                t0: sink.number(&a.t0, "t0", 0.0, line),
            }
        }
        _ => {
            let Some(file) = sink.required(&a.file, "signal", "file", line) else {
                return;
            };
            let file = base.join(file);
            match Table::from_csv(&file, a.column.as_deref()) {
                Ok(table) => Shape::Table { file, table },
                Err(msg) => {
                    let (e, v) = to
                        .as_ref()
                        .map(|t| (Some(t.element.as_str()), Some(t.variable.as_str())))
                        .unwrap_or((None, None));
                    sink.err(line, e, v, msg);
                    return;
                }
            }
        }
    };
    if let Some(to) = to {
        layout.signals.push(SignalSpec {
            to,
            shape,
            unit: a.unit,
            line,
        });
    }
}

fn read_run(
    r: RawRun,
    line: usize,
    record_line: Option<usize>,
    sink: &mut Sink<'_>,
    run: &mut RunSpec,
) {
    let d = RunSpec::default();
    run.line = Some(line);
    run.start = sink.number(&r.start, "start", d.start, line);
    run.stop = sink.number(&r.stop, "stop", d.stop, line);
    run.step = sink.number(&r.step, "step", d.step, line);
    run.max_gap = sink.number(&r.max_gap, "max_gap", d.max_gap, line);
    if run.stop <= run.start {
        sink.err(
            line,
            None,
            None,
            format!("stop ({}) must be after start ({})", run.stop, run.start),
        );
    }
    if run.step <= 0.0 {
        sink.err(
            line,
            None,
            None,
            format!("step ({}) must be positive", run.step),
        );
    }
    if run.max_gap <= 0.0 {
        sink.err(line, None, None, "max_gap must be positive".into());
    }
    run.algorithm = match r.algorithm.as_deref() {
        None | Some("jacobi") => Algorithm::Jacobi,
        Some("gauss-seidel") | Some("gauss_seidel") | Some("gs") => Algorithm::GaussSeidel,
        Some(other) => {
            sink.err(
                line,
                None,
                None,
                format!("algorithm=\"{other}\": expected 'jacobi' or 'gauss-seidel'"),
            );
            Algorithm::Jacobi
        }
    };
    run.parallel = match r.parallel.as_deref() {
        None | Some("false") => false,
        Some("true") => true,
        Some(other) => {
            sink.err(
                line,
                None,
                None,
                format!("parallel=\"{other}\": expected true or false"),
            );
            false
        }
    };
    if let Some(rec) = r.record {
        let rline = record_line.unwrap_or(line);
        run.record.line = Some(rline);
        run.record.patterns = rec.variables.as_deref().map(|v| {
            v.split(|c: char| c == ',' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .collect()
        });
        if let Some(p) = &run.record.patterns
            && p.is_empty()
        {
            sink.err(rline, None, None, "variables=\"\" names no variable".into());
        }
        match (&rec.every, &rec.interval) {
            (Some(_), Some(_)) => sink.err(
                rline,
                None,
                None,
                "give 'every' (steps) or 'interval' (s), not both".into(),
            ),
            (Some(n), None) => match n.trim().parse::<u32>() {
                Ok(n) if n > 0 => run.record.every = Every::Steps(n),
                _ => sink.err(
                    rline,
                    None,
                    None,
                    format!("every=\"{n}\" should be a positive whole number of steps"),
                ),
            },
            (None, Some(_)) => {
                let dt = sink.number(&rec.interval, "interval", 0.01, rline);
                if dt <= 0.0 {
                    sink.err(rline, None, None, "interval must be positive".into());
                } else {
                    run.record.every = Every::Interval(dt);
                }
            }
            (None, None) => {}
        }
    }
}
