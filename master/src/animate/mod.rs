//! 3D playback of a run: one self-contained HTML page (three.js inlined, no
//! network) that draws each element as a box of its `body.length .width
//! .height` at its centre of mass, its wheels as tires of their radius and
//! width at the hubs (spinning with `omega`, flattened by their deflection,
//! steered), the hitches as links between the ports, and the hinge forces
//! as arrows.
//!
//! - [`Scene`]: what the page draws, read from a checked layout and its
//!   FMUs' variables and parameters, and the columns (channels) it needs;
//! - [`AnimateObserver`]: samples those columns during a run
//!   (`master run --animate PAGE.html`) at [`FRAMES_PER_SECOND`] and writes
//!   the page when the run ends, whatever the CSV's interval;
//! - [`page_from_csv`]: the same page from a run's CSV (`master animate`);
//! - [`page`]: the page itself (HTML template, encoding of the frames).

pub mod page;

use std::path::{Path, PathBuf};

use fmi2_schema::{Causality, VariableKind};

use crate::layout::{Every, HingeKind};
use crate::observe::Observer;
use crate::observe::decimate::LastRow;
use crate::resolved::{Column, HingeQuantity, Resolved, Value, VarId, VarType};

pub use page::PageStats;

/// Poses per simulated second on the page: smooth to the eye (the page
/// interpolates between them at the display's rate), small for long runs.
pub const FRAMES_PER_SECOND: f64 = 25.0;

/// Body box (length, width, height, m) of an element whose FMU has no
/// `body.length .width .height` parameters; the page says it is a fallback.
pub const FALLBACK_SIZE: [f64; 3] = [4.0, 2.0, 1.5];

/// Tire radius and width (m) for a wheel whose FMU has no `tire_f/tire_r
/// .radius .width` parameters.
pub const FALLBACK_TIRE: [f64; 2] = [0.5, 0.3];

/// Body outputs every drawn element needs.
const BODY: [&str; 7] = ["x", "y", "z", "roll", "pitch", "yaw", "speed"];
/// Outputs of a drawn wheel `wheel[i]`.
const WHEEL: [&str; 6] = ["x", "y", "z", "hub_height", "omega", "steer"];
const MAX_WHEELS: usize = 4;

/// Why no page could be made.
#[derive(Debug, thiserror::Error)]
pub enum AnimateError {
    /// Elements of the layout the page cannot place: element, missing outputs.
    #[error("{}", missing_outputs(.0))]
    MissingOutputs(Vec<(String, Vec<String>)>),
    /// The CSV lacks columns the page needs (named), or does not match the
    /// layout.
    #[error("{}", missing_columns(.csv, .columns))]
    MissingColumns { csv: PathBuf, columns: Vec<String> },
    /// The CSV is not a results CSV of the master.
    #[error("{}: the first column is not 'time' (not a results CSV of the master)", .csv.display())]
    NotResults { csv: PathBuf },
    #[error("{}: row {row} column '{column}': '{text}' is not a number", .csv.display())]
    NotANumber {
        csv: PathBuf,
        row: usize,
        column: String,
        text: String,
    },
    /// Reading the CSV.
    #[error("{}: {source}", .csv.display())]
    Csv {
        csv: PathBuf,
        #[source]
        source: ::csv::Error,
    },
    /// The CSV's rows do not make frames (the observer's reason).
    #[error("{}: {source}", .csv.display())]
    Frames {
        csv: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Writing the page.
    #[error("{0}")]
    Page(#[source] std::io::Error),
}

fn missing_outputs(list: &[(String, Vec<String>)]) -> String {
    let elements: Vec<String> = list
        .iter()
        .map(|(element, outputs)| {
            format!(
                "element '{element}': its FMU has no output {}",
                outputs.join(", ")
            )
        })
        .collect();
    format!(
        "the 3D playback cannot place {} (the page needs each element's x y z roll pitch yaw speed)",
        elements.join("; ")
    )
}

fn missing_columns(csv: &Path, columns: &[String]) -> String {
    let shown: Vec<&str> = columns.iter().take(12).map(String::as_str).collect();
    format!(
        "{}: the 3D playback needs {} column{} this CSV does not have: {}{}; record them \
         (the layout's <record variables=\"...\">) or run with --animate, which records them",
        csv.display(),
        columns.len(),
        if columns.len() == 1 { "" } else { "s" },
        shown.join(" "),
        if columns.len() > shown.len() {
            " ..."
        } else {
            ""
        }
    )
}

/// A wheel the page draws.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelDraw {
    /// 1-based, as in `wheel[i]`.
    pub index: usize,
    pub radius: f64,
    pub width: f64,
}

/// An element the page draws.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementDraw {
    pub name: String,
    /// Body box: length, width, height, m.
    pub size: [f64; 3],
    /// Set when the size (or a tire's) is a fallback: what was missing.
    pub note: Option<String>,
    pub wheels: Vec<WheelDraw>,
}

/// A hinge the page draws: its ends as (element index, port).
#[derive(Debug, Clone, PartialEq)]
pub struct HingeDraw {
    pub name: String,
    pub from: (usize, String),
    pub to: (usize, String),
}

/// One recorded quantity on the page: its CSV name, the column that
/// samples it in a run, and the step it is quantised to.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    pub name: String,
    pub column: Column,
    pub scale: f64,
}

/// What the page draws and the channels it needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub title: String,
    /// The element the camera follows: the one no ball hitch pulls at its
    /// D_hf (the tractor), as the master's placement takes it.
    pub root: usize,
    pub elements: Vec<ElementDraw>,
    pub hinges: Vec<HingeDraw>,
    /// After `time`.
    pub channels: Vec<Channel>,
    /// Fallbacks taken (also on the page).
    pub warnings: Vec<String>,
}

/// Quantisation step of a channel, by what it measures: 0.1 mm for
/// positions, 0.01 mm for hub heights (the deflection is what the tire's
/// shape shows), 1 urad for angles, 1e-4 for rates and speeds, 0.1 N.
fn scale_of(variable: &str) -> f64 {
    let last = variable.rsplit('.').next().unwrap_or(variable);
    match last {
        "hub_height" => 1e-5,
        "x" | "y" | "z" => 1e-4,
        "roll" | "pitch" | "yaw" | "steer" => 1e-6,
        "omega" | "speed" => 1e-4,
        "Fx" | "Fy" | "Fz" => 0.1,
        _ => 1e-6,
    }
}

/// A parameter's value: set by the layout, else the FMU's start value.
fn param(resolved: &Resolved, element: usize, name: &str) -> Option<f64> {
    let e = &resolved.elements[element];
    let set = e
        .params
        .iter()
        .find(|(_, _, n)| n == name)
        .map(|(_, v, _)| match *v {
            Value::Real(x) => x,
            Value::Integer(i) => f64::from(i),
            Value::Boolean(b) => f64::from(u8::from(b)),
        });
    set.or_else(|| e.md.variable(name).and_then(|v| v.start_value()))
}

/// A Real output of an element, as a column.
fn output(resolved: &Resolved, element: usize, name: &str) -> Option<Column> {
    let e = &resolved.elements[element];
    let v = e.md.variable(name)?;
    (v.causality == Causality::Output && matches!(v.kind, VariableKind::Real(_))).then(|| {
        Column::Var {
            id: VarId {
                element,
                vr: v.value_reference,
                ty: VarType::Real,
            },
            name: format!("{}.{name}", e.name),
        }
    })
}

impl Scene {
    /// The scene of a checked layout. Elements without the body outputs are
    /// an error naming them; missing sizes take the fallbacks (warnings).
    pub fn new(resolved: &Resolved) -> Result<Scene, AnimateError> {
        let mut channels = Vec::new();
        let mut missing = Vec::new();
        let mut warnings = Vec::new();
        let mut elements = Vec::new();
        let push = |channels: &mut Vec<Channel>, column: Column| {
            if !channels.iter().any(|c: &Channel| c.name == column.name()) {
                channels.push(Channel {
                    name: column.name().to_string(),
                    scale: scale_of(column.name()),
                    column,
                });
            }
        };
        for (k, e) in resolved.elements.iter().enumerate() {
            let absent: Vec<String> = BODY
                .iter()
                .filter(|n| output(resolved, k, n).is_none())
                .map(|n| n.to_string())
                .collect();
            if !absent.is_empty() {
                missing.push((e.name.clone(), absent));
                continue;
            }
            for n in BODY {
                push(&mut channels, output(resolved, k, n).expect("checked"));
            }
            let mut notes = Vec::new();
            let dims = ["body.length", "body.width", "body.height"];
            let size = match dims.map(|n| param(resolved, k, n)) {
                [Some(l), Some(w), Some(h)] => [l, w, h],
                _ => {
                    notes.push(format!(
                        "no {} parameters: drawn as a {} x {} x {} m box",
                        dims.join(" / "),
                        FALLBACK_SIZE[0],
                        FALLBACK_SIZE[1],
                        FALLBACK_SIZE[2]
                    ));
                    FALLBACK_SIZE
                }
            };
            let mut wheels = Vec::new();
            for index in 1..=MAX_WHEELS {
                let columns: Option<Vec<Column>> = WHEEL
                    .iter()
                    .map(|n| output(resolved, k, &format!("wheel[{index}].{n}")))
                    .collect();
                let Some(columns) = columns else { continue };
                let (axle, tire) = if index <= 2 {
                    ("axle_f", "tire_f")
                } else {
                    ("axle_r", "tire_r")
                };
                if param(resolved, k, &format!("{axle}.present")) == Some(0.0) {
                    continue;
                }
                let radius = param(resolved, k, &format!("{tire}.radius"));
                let width = param(resolved, k, &format!("{tire}.width"));
                let (radius, width) = match (radius, width) {
                    (Some(r), Some(w)) => (r, w),
                    _ => {
                        notes.push(format!(
                            "wheel[{index}]: no {tire}.radius / {tire}.width: drawn {} m in radius, {} m wide",
                            FALLBACK_TIRE[0], FALLBACK_TIRE[1]
                        ));
                        (FALLBACK_TIRE[0], FALLBACK_TIRE[1])
                    }
                };
                for c in columns {
                    push(&mut channels, c);
                }
                wheels.push(WheelDraw {
                    index,
                    radius,
                    width,
                });
            }
            let note = (!notes.is_empty()).then(|| notes.join("; "));
            if let Some(n) = &note {
                warnings.push(format!("3D playback, element '{}': {n}", e.name));
            }
            elements.push((
                k,
                ElementDraw {
                    name: e.name.clone(),
                    size,
                    note,
                    wheels,
                },
            ));
        }
        if !missing.is_empty() {
            return Err(AnimateError::MissingOutputs(missing));
        }
        let drawn = |k: usize| elements.iter().position(|(i, _)| *i == k);
        let mut hinges = Vec::new();
        for (h_index, h) in resolved.hinges.iter().enumerate() {
            let ends = [(h.from.element, &h.spec.from), (h.to.element, &h.spec.to)];
            for (k, end) in ends {
                for axis in ["x", "y", "z"] {
                    let name = format!("{}.{axis}", end.variable);
                    if let Some(c) = output(resolved, k, &name) {
                        push(&mut channels, c);
                    }
                }
            }
            for q in [HingeQuantity::Fx, HingeQuantity::Fy, HingeQuantity::Fz] {
                push(
                    &mut channels,
                    Column::Hinge {
                        hinge: h_index,
                        quantity: q,
                        name: format!("{}.{}", h.spec.name, q.as_str()),
                    },
                );
            }
            let (Some(a), Some(b)) = (drawn(h.from.element), drawn(h.to.element)) else {
                continue;
            };
            hinges.push(HingeDraw {
                name: h.spec.name.clone(),
                from: (a, h.spec.from.variable.clone()),
                to: (b, h.spec.to.variable.clone()),
            });
        }
        let root = (0..resolved.elements.len())
            .find(|&k| {
                !resolved.hinges.iter().any(|h| {
                    h.spec.kind == HingeKind::Ball
                        && h.to.element == k
                        && h.spec.to.variable == "D_hf"
                })
            })
            .and_then(drawn)
            .unwrap_or(0);
        let layout = &resolved.layout;
        let title = layout.name.clone().unwrap_or_else(|| {
            layout
                .path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "run".into())
        });
        Ok(Scene {
            title,
            root,
            elements: elements.into_iter().map(|(_, e)| e).collect(),
            hinges,
            channels,
            warnings,
        })
    }

    /// The columns a run must sample for the page.
    pub fn columns(&self) -> Vec<Column> {
        self.channels.iter().map(|c| c.column.clone()).collect()
    }

    /// Record the page's columns in the run (after the layout's own), so
    /// its CSV can make the page again (`master animate`).
    pub fn record_in(&self, resolved: &mut Resolved) {
        for c in &self.channels {
            if !resolved.columns.iter().any(|k| k.name() == c.name) {
                resolved.columns.push(c.column.clone());
            }
        }
    }
}

/// How a run records when it also makes the page: the frames need a row
/// every `frame_steps` macro steps, the CSV (and plots) every `csv_steps`.
/// The run then samples every gcd of the two, and the CSV keeps every
/// `csv_keep`-th of those rows (and the last), so it holds exactly the rows
/// it would have had.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordPlan {
    pub frame_steps: u64,
    pub csv_steps: u64,
    pub sample_steps: u64,
    pub csv_keep: u64,
}

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

impl RecordPlan {
    /// Plan a run of `resolved` and set its sampling interval.
    pub fn apply(resolved: &mut Resolved) -> RecordPlan {
        let run = &mut resolved.layout.run;
        let h = run.step;
        let frame_steps = ((1.0 / (FRAMES_PER_SECOND * h)).round() as u64).max(1);
        let csv_steps = run.record.every.decimation(h);
        let sample_steps = gcd(frame_steps, csv_steps);
        run.record.every = Every::Steps(sample_steps.min(u64::from(u32::MAX)) as u32);
        RecordPlan {
            frame_steps,
            csv_steps,
            sample_steps,
            csv_keep: csv_steps / sample_steps,
        }
    }
}

/// Samples the scene's channels during a run, one frame every
/// `frame_interval` of simulated time (and the last row), and writes the
/// page when the run ends, with the frames computed so far.
pub struct AnimateObserver {
    scene: Scene,
    path: PathBuf,
    frame_interval: f64,
    /// Position of each channel in the observed rows.
    index: Vec<usize>,
    times: Vec<f64>,
    /// Channel-major values.
    values: Vec<Vec<f64>>,
    next: f64,
    /// The last row seen, when it was not kept as a frame.
    pending: LastRow,
    stopped: Option<String>,
    /// Set by `finish`.
    pub written: Option<PageStats>,
}

impl AnimateObserver {
    /// `frame_interval`: simulated seconds between frames (a whole number of
    /// macro steps, see [`RecordPlan`]).
    pub fn new(scene: Scene, path: &Path, frame_interval: f64) -> Self {
        let n = scene.channels.len();
        AnimateObserver {
            scene,
            path: path.to_path_buf(),
            frame_interval,
            index: Vec::new(),
            times: Vec::new(),
            values: vec![Vec::new(); n],
            next: f64::NEG_INFINITY,
            pending: LastRow::default(),
            stopped: None,
            written: None,
        }
    }

    fn keep(&mut self, t: f64, row: &[f64]) {
        if self.stopped.is_some() {
            return;
        }
        if let Some(k) = self.index.iter().position(|&i| !row[i].is_finite()) {
            self.stopped = Some(format!(
                "{} is not finite at t = {t} s: the page ends at the frame before",
                self.scene.channels[k].name
            ));
            return;
        }
        self.times.push(t);
        for (v, &i) in self.values.iter_mut().zip(&self.index) {
            v.push(row[i]);
        }
    }
}

impl Observer for AnimateObserver {
    fn start(&mut self, names: &[String]) -> std::io::Result<()> {
        let mut missing = Vec::new();
        self.index = self
            .scene
            .channels
            .iter()
            .map(|c| {
                names.iter().position(|n| *n == c.name).unwrap_or_else(|| {
                    missing.push(c.name.clone());
                    0
                })
            })
            .collect();
        if missing.is_empty() {
            Ok(())
        } else {
            Err(std::io::Error::other(format!(
                "3D playback: the run does not sample {}",
                missing.join(" ")
            )))
        }
    }

    fn sample(&mut self, t: f64, row: &[f64]) -> std::io::Result<()> {
        // frames at t0 + k * interval (to a millionth of the interval)
        if t >= self.next - 1e-6 * self.frame_interval {
            self.keep(t, row);
            self.next = if self.next.is_finite() {
                self.next + self.frame_interval
            } else {
                t + self.frame_interval
            };
            self.pending.clear();
        } else {
            self.pending.hold(t, row);
        }
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        if let Some((t, row)) = self.pending.take() {
            self.keep(t, &row);
        }
        if self.times.is_empty() {
            return Err(std::io::Error::other(format!(
                "{}: no frame was recorded, no page written",
                self.path.display()
            )));
        }
        let mut notes = self.scene.warnings.clone();
        notes.extend(self.stopped.clone());
        let stats = page::write(&self.path, &self.scene, &self.times, &self.values, &notes)?;
        self.written = Some(stats);
        Ok(())
    }
}

/// The page of a run's CSV (`master animate`): `resolved` is the layout
/// the run was made from. Frames are the CSV's rows at [`FRAMES_PER_SECOND`]
/// (all rows when the CSV is sparser; the page interpolates between them).
pub fn page_from_csv(
    csv: &Path,
    resolved: &Resolved,
    out: &Path,
) -> Result<PageStats, AnimateError> {
    let scene = Scene::new(resolved)?;
    let path = || csv.to_path_buf();
    let csv_error = |source| AnimateError::Csv {
        csv: path(),
        source,
    };
    let frames = |source| AnimateError::Frames {
        csv: path(),
        source,
    };
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(csv)
        .map_err(csv_error)?;
    let header: Vec<String> = reader
        .headers()
        .map_err(csv_error)?
        .iter()
        .map(|s| s.trim().to_string())
        .collect();
    if header.first().map(String::as_str) != Some("time") {
        return Err(AnimateError::NotResults { csv: path() });
    }
    let missing: Vec<String> = scene
        .channels
        .iter()
        .filter(|c| !header.contains(&c.name))
        .map(|c| c.name.clone())
        .collect();
    if !missing.is_empty() {
        return Err(AnimateError::MissingColumns {
            csv: path(),
            columns: missing,
        });
    }
    let names: Vec<String> = header[1..].to_vec();
    let mut obs = AnimateObserver::new(scene, out, 1.0 / FRAMES_PER_SECOND);
    obs.start(&names).map_err(frames)?;
    let mut row = vec![0.0; names.len()];
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(csv_error)?;
        let parse = |k: usize| -> Result<f64, AnimateError> {
            let text = record.get(k).unwrap_or("");
            text.trim()
                .parse::<f64>()
                .map_err(|_| AnimateError::NotANumber {
                    csv: path(),
                    row: line + 2,
                    column: header.get(k).map_or("?", String::as_str).to_string(),
                    text: text.to_string(),
                })
        };
        let t = parse(0)?;
        for &k in &obs.index {
            row[k] = parse(k + 1)?;
        }
        obs.sample(t, &row).map_err(frames)?;
    }
    obs.finish().map_err(AnimateError::Page)?;
    Ok(obs.written.expect("written by finish"))
}
