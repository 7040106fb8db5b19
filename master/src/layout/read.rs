//! Reading a layout file: serde (quick-xml's deserializer) reads the
//! document into raw structs of optional text attributes, which the readers
//! here turn into the typed specs (numbers, kinds, references, defaults,
//! signal tables), reporting every malformed or missing attribute with its
//! line.

use std::path::Path;

use serde::Deserialize;

use super::{
    Algorithm, At, ConnectionSpec, DEFAULT_DAMPING, DEFAULT_ROT_DAMPING, DEFAULT_ROT_STIFFNESS,
    DEFAULT_STIFFNESS, Diagnostics, ElementSpec, Every, HingeKind, HingeSpec, Layout, LayoutError,
    ParamSpec, RunSpec, Shape, SignalSpec, Table, VarRef, parse_number, scan,
};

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
    #[serde(rename = "@isolate", default)]
    isolate: Option<String>,
    #[serde(rename = "@call_timeout", default)]
    call_timeout: Option<String>,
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

/// The largest layout file read, bytes.
pub const MAX_LAYOUT_BYTES: u64 = 16 << 20;

// ------------------------------------------------------------ typed reading

/// The attributes of one tag at one line, read into typed values; every
/// problem goes to the diagnostics with that line.
struct Tag<'d> {
    diags: &'d mut Diagnostics,
    name: &'static str,
    line: usize,
}

impl<'d> Tag<'d> {
    fn new(diags: &'d mut Diagnostics, name: &'static str, line: usize) -> Tag<'d> {
        Tag { diags, name, line }
    }

    fn error(&mut self, message: impl Into<String>) {
        self.diags.error(At::line(self.line), message);
    }

    /// A required attribute's text.
    fn required<'s>(&mut self, v: &'s Option<String>, attr: &str) -> Option<&'s str> {
        if v.is_none() {
            let tag = self.name;
            self.error(format!("<{tag}> needs a '{attr}' attribute"));
        }
        v.as_deref()
    }

    /// A number attribute: `default` if absent, an error if malformed.
    fn number(&mut self, v: &Option<String>, attr: &str, default: f64) -> f64 {
        match v.as_deref() {
            None => default,
            Some(s) => parse_number(s).unwrap_or_else(|| {
                self.error(format!("{attr}=\"{s}\" is not a finite number"));
                default
            }),
        }
    }

    /// A required `element.variable` attribute.
    fn var_ref(&mut self, v: &Option<String>, attr: &str) -> Option<VarRef> {
        let s = self.required(v, attr)?;
        let r = VarRef::parse(s);
        if r.is_none() {
            self.error(format!("{attr}=\"{s}\" should be 'element.variable'"));
        }
        r
    }

    /// `true` / `false`, `default` if absent.
    fn flag(&mut self, v: &Option<String>, attr: &str, default: bool) -> bool {
        match v.as_deref() {
            None => default,
            Some("true") => true,
            Some("false") => false,
            Some(other) => {
                self.error(format!("{attr}=\"{other}\": expected true or false"));
                default
            }
        }
    }
}

impl Layout {
    /// Read and parse a layout file.
    /// Only regular files of at most [`MAX_LAYOUT_BYTES`] are read.
    pub fn load(path: &Path) -> Result<Layout, LayoutError> {
        let fail = |msg: String| {
            let mut diags = Diagnostics::new(path);
            diags.error(At::default(), format!("cannot read the layout: {msg}"));
            diags.into_error()
        };
        let meta = std::fs::metadata(path).map_err(|e| fail(e.to_string()))?;
        if !meta.is_file() {
            return Err(fail("not a regular file".into()));
        }
        if meta.len() > MAX_LAYOUT_BYTES {
            return Err(fail(format!(
                "{} bytes: a layout may have at most {MAX_LAYOUT_BYTES}",
                meta.len()
            )));
        }
        let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
        Layout::parse(&text, path)
    }

    /// Parse layout text; `path` names the file in errors and anchors the
    /// relative FMU and table paths.
    pub fn parse(text: &str, path: &Path) -> Result<Layout, LayoutError> {
        let lines = scan::scan(text, path)?;
        let mut diags = Diagnostics::new(path);
        let raw: RawLayout = match quick_xml::de::from_str(text) {
            Ok(raw) => raw,
            Err(e) => {
                diags.error(At::line(lines.root), format!("cannot read the layout: {e}"));
                return Err(diags.into_error());
            }
        };
        if raw.items.len() != lines.items.len() {
            // Cannot happen once the scan passed; guard the line mapping.
            diags.error(
                At::line(lines.root),
                format!(
                    "internal: {} items read, {} tags seen",
                    raw.items.len(),
                    lines.items.len()
                ),
            );
            return Err(diags.into_error());
        }
        let base = path.parent().unwrap_or(Path::new(""));
        let mut layout = Layout {
            path: path.to_path_buf(),
            name: raw.name,
            elements: Vec::new(),
            hinges: Vec::new(),
            connections: Vec::new(),
            signals: Vec::new(),
            run: RunSpec::default(),
        };
        let mut params = lines.params.iter();
        let mut run_seen: Option<usize> = None;
        for (item, &(_, line)) in raw.items.into_iter().zip(&lines.items) {
            let diags = &mut diags;
            match item {
                RawItem::Element(e) => {
                    let param_lines = params.next().map_or(&[][..], Vec::as_slice);
                    let tag = Tag::new(diags, "element", line);
                    layout
                        .elements
                        .extend(read_element(e, param_lines, base, tag));
                }
                RawItem::Hinge(a) => layout
                    .hinges
                    .extend(read_hinge(a, Tag::new(diags, "hinge", line))),
                RawItem::Connect(a) => layout
                    .connections
                    .extend(read_connect(a, Tag::new(diags, "connect", line))),
                RawItem::Signal(a) => {
                    layout
                        .signals
                        .extend(read_signal(a, base, Tag::new(diags, "signal", line)))
                }
                RawItem::Run(r) => {
                    if let Some(first) = run_seen {
                        let msg = format!("a second <run> (the first is at line {first})");
                        diags.error(At::line(line), msg);
                    }
                    run_seen = Some(line);
                    layout.run = read_run(r, lines.record, Tag::new(diags, "run", line));
                }
            }
        }
        check_names(&layout, &mut diags);
        if layout.elements.is_empty() {
            diags.error(At::line(lines.root), "the layout has no <element>");
        }
        diags.finish(layout).map(|(layout, _)| layout)
    }
}

/// Names: unique across elements and hinges (both name recorded columns).
fn check_names(layout: &Layout, diags: &mut Diagnostics) {
    let mut seen: Vec<(&str, usize)> = Vec::new();
    let names = layout
        .elements
        .iter()
        .map(|e| (e.name.as_str(), e.line))
        .chain(layout.hinges.iter().map(|h| (h.name.as_str(), h.line)));
    for (name, line) in names {
        match seen.iter().find(|(n, _)| *n == name) {
            Some((_, first)) => diags.error(
                At::line(line).element(name),
                format!("the name '{name}' is already used at line {first}"),
            ),
            None => seen.push((name, line)),
        }
    }
}

fn valid_name(s: &str) -> bool {
    !s.is_empty() && !s.contains('.') && !s.contains('*') && !s.chars().any(char::is_whitespace)
}

fn read_element(
    e: RawElement,
    param_lines: &[usize],
    base: &Path,
    mut tag: Tag<'_>,
) -> Option<ElementSpec> {
    let name = tag.required(&e.name, "name").map(str::to_string);
    let fmu = tag.required(&e.fmu, "fmu");
    let isolate = tag.flag(&e.isolate, "isolate", false);
    let call_timeout = e.call_timeout.as_ref().map(|_| {
        let s = tag.number(&e.call_timeout, "call_timeout", 0.0);
        if s < 0.0 {
            tag.error("call_timeout must not be negative (0: no limit)");
        }
        s
    });
    let (name, fmu) = (name?, fmu?);
    let line = tag.line;
    if !valid_name(&name) {
        tag.diags.error(
            At::line(line).element(&name),
            "element names must be non-empty, without '.', '*' or spaces",
        );
    }
    let mut params: Vec<ParamSpec> = Vec::new();
    for (p, &pline) in e.params.into_iter().zip(param_lines) {
        let mut ptag = Tag::new(tag.diags, "param", pline);
        let (Some(pname), Some(value)) = (
            ptag.required(&p.name, "name").map(str::to_string),
            ptag.required(&p.value, "value").map(str::to_string),
        ) else {
            continue;
        };
        if let Some(prev) = params.iter().find(|q| q.name == pname) {
            tag.diags.error(
                At::line(pline).element(&name).variable(&pname),
                format!("parameter set twice (also at line {})", prev.line),
            );
        }
        params.push(ParamSpec {
            name: pname,
            value,
            line: pline,
        });
    }
    Some(ElementSpec {
        name,
        fmu: base.join(fmu),
        params,
        isolate,
        call_timeout,
        line,
    })
}

fn read_hinge(a: RawAttrs, mut tag: Tag<'_>) -> Option<HingeSpec> {
    let kind = match a.kind.as_deref() {
        None | Some("ball") => Some(HingeKind::Ball),
        Some("rigid") => Some(HingeKind::Rigid),
        Some(other) => {
            tag.error(format!(
                "hinge kind=\"{other}\": expected 'ball' or 'rigid'"
            ));
            None
        }
    };
    let from = tag.var_ref(&a.from, "from");
    let to = tag.var_ref(&a.to, "to");
    let stiffness = tag.number(&a.stiffness, "stiffness", DEFAULT_STIFFNESS);
    let damping = tag.number(&a.damping, "damping", DEFAULT_DAMPING);
    let rot_stiffness = tag.number(&a.rot_stiffness, "rot_stiffness", DEFAULT_ROT_STIFFNESS);
    let rot_damping = tag.number(&a.rot_damping, "rot_damping", DEFAULT_ROT_DAMPING);
    for (v, what) in [
        (stiffness, "stiffness"),
        (damping, "damping"),
        (rot_stiffness, "rot_stiffness"),
        (rot_damping, "rot_damping"),
    ] {
        if v < 0.0 {
            tag.error(format!("hinge {what} must not be negative"));
        }
    }
    if stiffness == 0.0 {
        tag.error("hinge stiffness must be positive");
    }
    if kind == Some(HingeKind::Ball) && (a.rot_stiffness.is_some() || a.rot_damping.is_some()) {
        tag.error("rot_stiffness / rot_damping apply to kind=\"rigid\" only");
    }
    let (kind, from, to) = (kind?, from?, to?);
    if from.element == to.element {
        tag.diags.error(
            At::line(tag.line).element(&from.element),
            "a hinge joins two different elements",
        );
    }
    let name = a
        .name
        .unwrap_or_else(|| format!("{}-{}", from.element, to.element));
    if !valid_name(&name) {
        tag.error(format!(
            "hinge name '{name}' must be without '.', '*' or spaces"
        ));
    }
    Some(HingeSpec {
        name,
        kind,
        from,
        to,
        stiffness,
        damping,
        rot_stiffness,
        rot_damping,
        line: tag.line,
    })
}

fn read_connect(a: RawAttrs, mut tag: Tag<'_>) -> Option<ConnectionSpec> {
    let from = tag.var_ref(&a.from, "from");
    let to = tag.var_ref(&a.to, "to");
    Some(ConnectionSpec {
        from: from?,
        to: to?,
        line: tag.line,
    })
}

/// Each signal kind: the attributes it takes, and which of them it needs.
const SIGNAL_KINDS: [(&str, &[&str], &[&str]); 5] = [
    ("constant", &["value"], &["value"]),
    ("step", &["t0", "v0", "v1"], &["t0", "v1"]),
    ("ramp", &["t0", "t1", "v0", "v1"], &["t0", "t1", "v1"]),
    (
        "sine",
        &["amplitude", "frequency", "phase", "offset", "t0"],
        &["amplitude", "frequency"],
    ),
    ("table", &["file", "column"], &["file"]),
];

fn read_signal(a: RawAttrs, base: &Path, mut tag: Tag<'_>) -> Option<SignalSpec> {
    let to = tag.var_ref(&a.to, "to");
    let kind = a.kind.as_deref().unwrap_or("constant");
    let Some(&(_, takes, needs)) = SIGNAL_KINDS.iter().find(|(k, _, _)| *k == kind) else {
        tag.error(format!(
            "signal kind=\"{kind}\": expected constant, step, ramp, sine or table"
        ));
        return None;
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
            tag.error(format!(
                "a {kind} signal takes no '{attr}' (it takes: {})",
                takes.join(", ")
            ));
        }
    }
    for (attr, v) in [
        ("name", &a.name),
        ("from", &a.from),
        ("stiffness", &a.stiffness),
    ] {
        if v.is_some() {
            tag.error(format!("<signal> takes no '{attr}'"));
        }
    }
    let attr = |name: &str| given.iter().find(|(n, _)| *n == name).map(|(_, v)| *v);
    for name in needs {
        tag.required(attr(name).unwrap_or(&None), name);
    }
    let mut num = |name: &str, default: f64| tag.number(attr(name).unwrap_or(&None), name, default);
    let shape = match kind {
        "constant" => Shape::Constant {
            value: num("value", 0.0),
        },
        "step" => Shape::Step {
            t0: num("t0", 0.0),
            v0: num("v0", 0.0),
            v1: num("v1", 0.0),
        },
        "ramp" => {
            let (t0, t1) = (num("t0", 0.0), num("t1", 1.0));
            let (v0, v1) = (num("v0", 0.0), num("v1", 0.0));
            if t1 <= t0 {
                tag.error(format!("ramp t1 ({t1}) must be after t0 ({t0})"));
            }
            Shape::Ramp { t0, t1, v0, v1 }
        }
        "sine" => Shape::Sine {
            amplitude: num("amplitude", 0.0),
            frequency: num("frequency", 0.0),
            phase: num("phase", 0.0),
            offset: num("offset", 0.0),
            t0: num("t0", 0.0),
        },
        _ => {
            let file = base.join(a.file.as_deref()?);
            match Table::from_csv(&file, a.column.as_deref()) {
                Ok(table) => Shape::Table { file, table },
                Err(e) => {
                    let at = match &to {
                        Some(r) => At::var(tag.line, r),
                        None => At::line(tag.line),
                    };
                    tag.diags.error(at, e.to_string());
                    return None;
                }
            }
        }
    };
    let booleans = given
        .iter()
        .filter(|(_, v)| matches!(v.as_deref().map(str::trim), Some("true" | "false")))
        .map(|(n, v)| format!("{n}=\"{}\"", v.as_deref().unwrap_or_default()))
        .collect();
    Some(SignalSpec {
        to: to?,
        shape,
        unit: a.unit,
        booleans,
        line: tag.line,
    })
}

fn read_run(r: RawRun, record_line: Option<usize>, mut tag: Tag<'_>) -> RunSpec {
    let d = RunSpec::default();
    let line = tag.line;
    let run = RunSpec {
        start: tag.number(&r.start, "start", d.start),
        stop: tag.number(&r.stop, "stop", d.stop),
        step: tag.number(&r.step, "step", d.step),
        max_gap: tag.number(&r.max_gap, "max_gap", d.max_gap),
        algorithm: match r.algorithm.as_deref() {
            None | Some("jacobi") => Algorithm::Jacobi,
            Some("gauss-seidel") | Some("gauss_seidel") | Some("gs") => Algorithm::GaussSeidel,
            Some(other) => {
                tag.error(format!(
                    "algorithm=\"{other}\": expected 'jacobi' or 'gauss-seidel'"
                ));
                Algorithm::Jacobi
            }
        },
        parallel: tag.flag(&r.parallel, "parallel", false),
        record: match r.record {
            Some(rec) => {
                let mut rtag = Tag::new(tag.diags, "record", record_line.unwrap_or(line));
                read_record(rec, &mut rtag)
            }
            None => d.record,
        },
        line: Some(line),
        force: false,
    };
    // the same rule again in check/run.rs, after command-line overrides
    for problem in run.problems() {
        tag.error(problem);
    }
    run
}

fn read_record(rec: RawRecord, tag: &mut Tag<'_>) -> super::RecordSpec {
    let patterns: Option<Vec<String>> = rec.variables.as_deref().map(|v| {
        v.split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .map(str::to_string)
            .collect()
    });
    if patterns.as_ref().is_some_and(Vec::is_empty) {
        tag.error("variables=\"\" names no variable");
    }
    let mut every = RunSpec::default().record.every;
    match (&rec.every, &rec.interval) {
        (Some(_), Some(_)) => tag.error("give 'every' (steps) or 'interval' (s), not both"),
        (Some(n), None) => match n.trim().parse::<u32>() {
            Ok(n) if n > 0 => every = Every::Steps(n),
            _ => tag.error(format!(
                "every=\"{n}\" should be a positive whole number of steps"
            )),
        },
        (None, Some(_)) => {
            let dt = tag.number(&rec.interval, "interval", 0.01);
            if dt <= 0.0 {
                tag.error("interval must be positive");
            } else {
                every = Every::Interval(dt);
            }
        }
        (None, None) => {}
    }
    super::RecordSpec {
        patterns,
        every,
        line: Some(tag.line),
        given: rec.every.is_some() || rec.interval.is_some(),
    }
}
