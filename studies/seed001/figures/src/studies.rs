//! The studies behind seed 001's figures: which parameter varies, over
//! which values and frequencies, and how each source (the paper model, the
//! paper-model FMU, the co-simulated unit) sets it.

use fmu_seed001::params::PaperParams;

/// Rolling resistance of the studies that vary geometry (alpha2, l2): the
/// paper does not say which f its Fig. 5-7 use; we keep one value for all
/// of them, the loose sown soil of the earlier study (not fitted to them).
pub const GEOMETRY_F: f64 = 0.14;

/// The distributor's rear joint behind its centre of mass in the
/// co-simulated unit at the baseline (a2 = 2.15 m, l2 = 3.15 m), m.
const REAR_JOINT_BEHIND_COM: f64 = 1.0;

/// Where a result comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Source {
    /// The analytic transfer function of the paper's model, as the paper.
    Model,
    /// The same, with the steering force at the front axle (not in the paper).
    ModelAxle,
    /// The paper-model FMU run by `master freqresp` (studies/seed001/paper-model.xml).
    Fmu,
    /// The co-simulated unit under the paper's assumptions (paper-assumptions.xml).
    CosimPaper,
    /// The co-simulated unit with full tires (distributor-drill.xml).
    CosimFull,
}

impl Source {
    pub const ALL: [Source; 5] = [
        Source::Model,
        Source::ModelAxle,
        Source::Fmu,
        Source::CosimPaper,
        Source::CosimFull,
    ];

    /// Folder name under the study's results.
    pub fn dir(self) -> &'static str {
        match self {
            Source::Model => "model",
            Source::ModelAxle => "model-axle",
            Source::Fmu => "fmu",
            Source::CosimPaper => "cosim-paper",
            Source::CosimFull => "cosim-full",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Source::Model => "paper model",
            Source::ModelAxle => "paper model, steering at the axle",
            Source::Fmu => "paper-model FMU (master freqresp)",
            Source::CosimPaper => "co-simulation, paper's assumptions",
            Source::CosimFull => "co-simulation, full tires",
        }
    }

    /// The layout a co-simulation source runs, relative to the workspace.
    pub fn layout(self) -> Option<&'static str> {
        match self {
            Source::Fmu => Some("studies/seed001/paper-model.xml"),
            Source::CosimPaper => Some("studies/seed001/paper-assumptions.xml"),
            Source::CosimFull => Some("studies/seed001/distributor-drill.xml"),
            Source::Model | Source::ModelAxle => None,
        }
    }

    /// (input, output, amplitude) of `master freqresp` for the layout.
    pub fn channels(self) -> (&'static str, &'static str, f64) {
        match self {
            Source::Fmu => ("paper.steer", "paper.yaw", 0.01),
            // small: the heading of the undamped unit under the paper's
            // assumptions grows as 1/w^2 (0.06 rad at 0.1 rad/s)
            _ => ("tractor.steer", "tractor.yaw", 0.002),
        }
    }
}

/// The varied parameter, in the paper's terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Rolling resistance f.
    F,
    /// a2 alone, l2 = 3.15 m kept: the parameter as the paper defines it.
    Alpha2,
    /// a2 as "the length of the hitch frame": the distributor and its rear
    /// joint move back together (l2 - a2 = 1 m kept).
    Alpha2Frame,
    /// l2, a2 = 2.15 m kept.
    L2,
}

impl Axis {
    pub fn symbol(self) -> &'static str {
        match self {
            Axis::F => "f",
            Axis::Alpha2 | Axis::Alpha2Frame => "alpha2",
            Axis::L2 => "l2",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Axis::F => "",
            _ => " m",
        }
    }

    /// The paper model's parameters at value `v`.
    pub fn model_params(self, v: f64, steer_at_axle: bool) -> PaperParams {
        let mut p = PaperParams {
            steer_at_axle,
            ..PaperParams::default()
        };
        match self {
            Axis::F => p.f = v,
            Axis::Alpha2 => (p.f, p.a2) = (GEOMETRY_F, v),
            Axis::Alpha2Frame => (p.f, p.a2, p.l2) = (GEOMETRY_F, v, v + REAR_JOINT_BEHIND_COM),
            Axis::L2 => (p.f, p.l2) = (GEOMETRY_F, v),
        }
        p
    }

    /// `--set` axes (all zipped, one entry per value) that give a layout of
    /// `source` the parameter values `values`.
    pub fn sets(self, source: Source, values: &[f64]) -> Vec<(String, Vec<String>)> {
        let list = |f: &dyn Fn(f64) -> f64| values.iter().map(|&v| fmt(f(v))).collect::<Vec<_>>();
        let fixed_f = list(&|_| GEOMETRY_F);
        let base = PaperParams::default();
        match (source, self) {
            (Source::Fmu, Axis::F) => vec![("paper.f".into(), list(&|v| v))],
            (Source::Fmu, Axis::Alpha2) => vec![
                ("paper.f".into(), fixed_f),
                ("paper.a2".into(), list(&|v| v)),
            ],
            (Source::Fmu, Axis::Alpha2Frame) => vec![
                ("paper.f".into(), fixed_f),
                ("paper.a2".into(), list(&|v| v)),
                ("paper.l2".into(), list(&|v| v + REAR_JOINT_BEHIND_COM)),
            ],
            (Source::Fmu, Axis::L2) => vec![
                ("paper.f".into(), fixed_f),
                ("paper.l2".into(), list(&|v| v)),
            ],
            (_, Axis::F) => vec![("*.ground.f".into(), list(&|v| v))],
            // the distributor's hitch D_hf.px = a2; its rear joint D_hr.px = a2 - l2
            (_, Axis::Alpha2) => vec![
                ("*.ground.f".into(), fixed_f),
                ("distributor.D_hf.px".into(), list(&|v| v)),
                ("distributor.D_hr.px".into(), list(&|v| v - base.l2)),
            ],
            (_, Axis::Alpha2Frame) => vec![
                ("*.ground.f".into(), fixed_f),
                ("distributor.D_hf.px".into(), list(&|v| v)),
            ],
            (_, Axis::L2) => vec![
                ("*.ground.f".into(), fixed_f),
                ("distributor.D_hr.px".into(), list(&|v| base.a2 - v)),
            ],
        }
    }
}

/// A number as a layout value: shortest text, rounding noise removed.
pub fn fmt(v: f64) -> String {
    let r = (v * 1e9).round() / 1e9;
    format!("{r}")
}

/// One study: an axis over values, at frequencies per source.
#[derive(Debug, Clone)]
pub struct Study {
    /// Folder name under results/seed001.
    pub name: &'static str,
    pub axis: Axis,
    pub values: Vec<f64>,
    /// `--freq` list per source; a source without one does not run.
    pub freqs: Vec<(Source, &'static str)>,
}

impl Study {
    pub fn freq(&self, source: Source) -> Option<&'static str> {
        self.freqs
            .iter()
            .find(|(s, _)| *s == source)
            .map(|(_, f)| *f)
    }
}

fn range(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step + 1e-9).floor() as usize;
    (0..=n).map(|i| lo + step * i as f64).collect()
}

/// Frequencies of the Bode-type studies: dense for the analytic curves,
/// below the paper model's natural frequencies (1.1 and 2.2 rad/s) for the
/// co-simulation under its assumptions, up to 1.2 rad/s with full tires
/// (whose AFR = 1 sits near v / L = 1 rad/s).
const BODE: [(Source, &str); 5] = [
    (Source::Model, "0.02:1.2:0.005"),
    (Source::ModelAxle, "0.02:1.2:0.005"),
    (Source::Fmu, "0.1:0.6:0.1"),
    (Source::CosimPaper, "0.1:0.6:0.05"),
    (Source::CosimFull, "0.1:1.2:0.1"),
];

/// Frequencies at 0.2 rad/s only (Fig. 7).
const AT_02: [(Source, &str); 4] = [
    (Source::Model, "0.2"),
    (Source::ModelAxle, "0.2"),
    (Source::CosimPaper, "0.2"),
    (Source::CosimFull, "0.2"),
];

/// Every study, in the order they run.
pub fn all() -> Vec<Study> {
    vec![
        Study {
            name: "f",
            axis: Axis::F,
            values: vec![0.10, 0.12, 0.14, 0.16],
            freqs: BODE.to_vec(),
        },
        Study {
            name: "w0",
            axis: Axis::F,
            values: range(0.10, 0.16, 0.01),
            freqs: vec![
                // w0 of the analytic model is solved exactly between these
                (Source::Model, "0.05:0.6:0.05"),
                (Source::ModelAxle, "0.05:0.6:0.05"),
                (Source::CosimPaper, "0.22:0.40:0.01"),
                (Source::CosimFull, "0.86:1.16:0.02"),
            ],
        },
        Study {
            name: "alpha2",
            axis: Axis::Alpha2,
            values: vec![1.15, 2.15, 3.15],
            freqs: BODE.to_vec(),
        },
        Study {
            name: "alpha2-frame",
            axis: Axis::Alpha2Frame,
            values: vec![1.15, 2.15, 3.15],
            freqs: BODE.to_vec(),
        },
        Study {
            name: "l2",
            axis: Axis::L2,
            values: vec![2.15, 3.15, 4.15],
            freqs: BODE.to_vec(),
        },
        Study {
            name: "fig7-alpha2",
            axis: Axis::Alpha2,
            values: range(1.15, 3.15, 0.25),
            freqs: AT_02.to_vec(),
        },
        Study {
            name: "fig7-alpha2-frame",
            axis: Axis::Alpha2Frame,
            values: range(1.15, 3.15, 0.25),
            freqs: AT_02.to_vec(),
        },
        Study {
            name: "fig7-l2",
            axis: Axis::L2,
            values: range(2.15, 4.15, 0.25),
            freqs: AT_02.to_vec(),
        },
    ]
}
