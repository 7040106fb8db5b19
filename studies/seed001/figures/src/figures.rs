//! Seed 001's Fig. 3-7, ours beside the paper's quoted values.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use plotters::prelude::{BLACK, Color};

use crate::chart::{self, Mark, Panel, Series, Style, color};
use crate::paper::{self, Quote};
use crate::runs::{self, Curve1};
use crate::studies::{Source, Study};

/// Every study's results, by study name and source.
pub struct Data {
    pub studies: Vec<Study>,
    curves: HashMap<(&'static str, Source), Vec<Curve1>>,
}

impl Data {
    pub fn read(results: &Path, studies: &[Study]) -> Result<Self, String> {
        let mut curves = HashMap::new();
        for s in studies {
            for source in Source::ALL {
                if s.freq(source).is_some() {
                    curves.insert((s.name, source), runs::read(results, s, source)?);
                }
            }
        }
        Ok(Data {
            studies: studies.to_vec(),
            curves,
        })
    }

    pub fn study(&self, name: &str) -> &Study {
        self.studies
            .iter()
            .find(|s| s.name == name)
            .unwrap_or_else(|| panic!("no study {name}"))
    }

    /// The curves of `study` from `source` (empty if it did not run).
    pub fn curves(&self, study: &str, source: Source) -> &[Curve1] {
        self.curves
            .iter()
            .find(|((s, src), _)| *s == study && *src == source)
            .map_or(&[], |(_, c)| c.as_slice())
    }

    /// Copy each `freqresp.csv` to `dir/<study>-<source>.csv` (the per-point
    /// fit residuals the docs refer to); returns how many.
    pub fn copy_tables(&self, results: &Path, dir: &Path) -> Result<usize, String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut n = 0;
        for s in &self.studies {
            for source in Source::ALL {
                if s.freq(source).is_none() || matches!(source, Source::Model | Source::ModelAxle) {
                    continue;
                }
                let from = runs::dir(results, s, source).join("freqresp.csv");
                let to = dir.join(format!("{}-{}.csv", s.name, source.dir()));
                std::fs::copy(&from, &to).map_err(|e| format!("{}: {e}", from.display()))?;
                n += 1;
            }
        }
        Ok(n)
    }
}

/// How each source looks in every figure.
fn style(source: Source) -> Style {
    match source {
        Source::Model => Style::Line,
        Source::ModelAxle => Style::Dashed,
        Source::Fmu => Style::Marks(Mark::Dot),
        Source::CosimPaper => Style::Joined(Mark::Triangle),
        Source::CosimFull => Style::Joined(Mark::Square),
    }
}

/// Legend keys of the sources (in black) and of the paper's marks.
fn keys(sources: &[Source], paper: &[(Mark, &str)]) -> Vec<Series> {
    let mut k: Vec<Series> = sources
        .iter()
        .map(|&s| Series::key(style(s), s.label()))
        .collect();
    k.extend(
        paper
            .iter()
            .map(|(m, label)| Series::key(Style::Marks(*m), label)),
    );
    k
}

/// AFR (or PFR) against w of every value of `study`, every source.
fn bode_series(data: &Data, study: &str, pfr: bool) -> Vec<Series> {
    let s = data.study(study);
    let mut out = Vec::new();
    for (i, v) in s.values.iter().enumerate() {
        let c = color(i);
        for source in Source::ALL {
            if let Some(curve) = data.curves(study, source).get(i) {
                let pts = curve
                    .points
                    .iter()
                    .filter(|p| p.ok)
                    .map(|p| (p.omega, if pfr { p.pfr } else { p.afr }))
                    .collect();
                let mut series = Series::new(pts, c, style(source));
                if source == Source::Model {
                    series = series.labelled(format!("{} = {v}{}", s.axis.symbol(), s.axis.unit()));
                }
                out.push(series);
            }
        }
    }
    out
}

/// The paper's quoted AFR values of figure `fig` as marks in the colour
/// of their parameter value.
fn quoted_afr(quotes: &[Quote], fig: u32, study: &Study, reading: &str, mark: Mark) -> Vec<Series> {
    quotes
        .iter()
        .filter(|q| q.figure == fig && q.quantity == "AFR" && q.reading == reading)
        .filter_map(|q| {
            let i = study
                .values
                .iter()
                .position(|v| Some(*v) == q.value.map(|x| (x * 1e6).round() / 1e6))?;
            Some(Series::new(
                vec![(q.omega?, q.paper)],
                color(i),
                Style::Marks(mark),
            ))
        })
        .collect()
}

/// The paper's w0 range of a figure as two crosses on AFR = 1.
fn quoted_range(quotes: &[Quote], fig: u32) -> Option<Series> {
    let lo = paper::find(quotes, fig, None, None, "w0_min", "")?;
    let hi = paper::find(quotes, fig, None, None, "w0_max", "")?;
    Some(Series::new(
        vec![(lo.paper, 1.0), (hi.paper, 1.0)],
        BLACK.to_rgba(),
        Style::Marks(Mark::Cross),
    ))
}

/// The whole range: every natural frequency of the paper model below 1.2
/// rad/s and the full-tire unit's w0 near 1 rad/s.
const BODE_X: std::ops::Range<f64> = 0.0..1.22;
/// Where the paper reports (0.2 ... 0.5 s^-1).
const PAPER_X: std::ops::Range<f64> = 0.05..0.75;

fn afr_panel(
    title: String,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    series: Vec<Series>,
) -> Panel {
    Panel {
        title,
        x_label: "w [rad/s] (the paper's s^-1)".into(),
        y_label: "AFR [-]".into(),
        x,
        y,
        series,
        unity: true,
        max_jump: f64::INFINITY,
    }
}

const ALL_SOURCES: [Source; 5] = Source::ALL;

/// Draw Fig. 3-7 into `dir`; returns the files.
pub fn draw_all(data: &Data, quotes: &[Quote], dir: &Path) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut written = Vec::new();
    let mut out = |name: &str, cols: usize, size: (u32, u32), panels: Vec<Panel>| {
        let path = dir.join(name);
        chart::draw(&path, cols, size, &panels)?;
        written.push(path);
        Ok::<(), String>(())
    };

    // Fig. 3 (and Fig. 2, the phase): f = 0.10 ... 0.16
    let f = data.study("f");
    let mut afr = bode_series(data, "f", false);
    afr.extend(quoted_afr(quotes, 3, f, "", Mark::Cross));
    afr.extend(keys(
        &ALL_SOURCES,
        &[(Mark::Cross, "paper (text of Fig. 3)")],
    ));
    let mut pfr = bode_series(data, "f", true);
    pfr.extend(keys(&ALL_SOURCES, &[]));
    if let Some(q) = paper::find(quotes, 2, None, None, "PFR_deg", "") {
        pfr.push(Series::new(
            vec![(0.05, q.paper), (0.6, q.paper)],
            BLACK.to_rgba(),
            Style::Marks(Mark::Cross),
        ));
        pfr.push(Series::key(
            Style::Marks(Mark::Cross),
            "paper: -180 deg at every w (Fig. 2)",
        ));
    }
    out(
        "fig3.svg",
        1,
        (1100, 620),
        vec![
            afr_panel(
                "Fig. 3: AFR of the tractor's heading to its steering, rolling resistance f".into(),
                BODE_X,
                0.0..6.0,
                afr,
            ),
            Panel {
                title: "Fig. 2 / 3: PFR".into(),
                x_label: "w [rad/s]".into(),
                y_label: "PFR [deg]".into(),
                x: BODE_X,
                y: -200.0..30.0,
                series: pfr,
                unity: false,
                max_jump: 90.0,
            },
        ],
    )?;

    // Fig. 4: w0 against f (paper, model, co-simulation; full tires apart)
    let w0 = data.study("w0");
    let w0_series = |source: Source| {
        let pts: Vec<(f64, f64)> = w0
            .values
            .iter()
            .zip(data.curves("w0", source))
            .filter_map(|(v, c)| Some((*v, c.w0?)))
            .collect();
        Series::new(pts, BLACK.to_rgba(), style(source)).labelled(source.label())
    };
    let mut left: Vec<Series> = [Source::Model, Source::ModelAxle, Source::CosimPaper]
        .into_iter()
        .map(w0_series)
        .collect();
    let quoted: Vec<(f64, f64)> = quotes
        .iter()
        .filter(|q| q.figure == 4 && q.quantity == "w0")
        .filter_map(|q| Some((q.value?, q.paper)))
        .collect();
    left.push(
        Series::new(quoted, color(3), Style::Marks(Mark::Cross))
            .labelled("paper: 0.210 ... 0.295 s^-1"),
    );
    let w0_panel = |title: &str, y: std::ops::Range<f64>, series: Vec<Series>| Panel {
        title: title.into(),
        x_label: "rolling resistance f".into(),
        y_label: "w0 (AFR = 1) [rad/s]".into(),
        x: 0.095..0.165,
        y,
        series,
        unity: false,
        max_jump: f64::INFINITY,
    };
    out(
        "fig4.svg",
        2,
        (700, 560),
        vec![
            w0_panel("Fig. 4: w0 against f", 0.15..0.40, left),
            w0_panel(
                "w0 with full tires (kinematic steering)",
                0.85..1.15,
                vec![w0_series(Source::CosimFull)],
            ),
        ],
    )?;

    // Fig. 5: alpha2, both readings of "the length of the hitch frame"
    let a2 = data.study("alpha2");
    let fig5 = |study: &str, title: &str| {
        let mut s = bode_series(data, study, false);
        s.extend(quoted_afr(quotes, 5, a2, "graphs", Mark::Cross));
        s.extend(quoted_afr(quotes, 5, a2, "", Mark::Cross));
        s.extend(quoted_afr(quotes, 5, a2, "text", Mark::Ring));
        s.extend(quoted_range(quotes, 5));
        s.extend(keys(
            &ALL_SOURCES,
            &[
                (Mark::Cross, "paper, as its graphs are numbered"),
                (Mark::Ring, "paper, as its text names alpha2"),
            ],
        ));
        afr_panel(title.into(), PAPER_X, 0.0..4.0, s)
    };
    out(
        "fig5.svg",
        1,
        (1100, 620),
        vec![
            fig5(
                "alpha2-frame",
                "Fig. 5: alpha2 as the hitch frame's length (the rear joint moves with it: l2 = alpha2 + 1 m), f = 0.14",
            ),
            fig5(
                "alpha2",
                "Fig. 5, alpha2 alone (l2 = 3.15 m kept), f = 0.14",
            ),
        ],
    )?;

    // Fig. 6: l2
    let mut s6 = bode_series(data, "l2", false);
    s6.extend(quoted_range(quotes, 6));
    s6.extend(keys(
        &ALL_SOURCES,
        &[(Mark::Cross, "paper: AFR = 1 between 0.23 and 0.26 s^-1")],
    ));
    out(
        "fig6.svg",
        1,
        (1100, 620),
        vec![afr_panel(
            "Fig. 6: l2, the distributor's hitch point to its rear joint (alpha2 = 2.15 m), f = 0.14".into(),
            PAPER_X,
            0.0..4.0,
            s6,
        )],
    )?;

    // Fig. 7: AFR at 0.2 rad/s against alpha2 (both readings) and l2
    let at02 = |study: &str, source: Source, reading: &str| {
        let st = data.study(study);
        let pts: Vec<(f64, f64)> = st
            .values
            .iter()
            .zip(data.curves(study, source))
            .filter_map(|(v, c)| Some((*v, c.afr_at(0.2)?)))
            .collect();
        Series::new(
            pts,
            color(if reading == "frame" { 0 } else { 1 }),
            style(source),
        )
    };
    let sources7 = [
        Source::Model,
        Source::ModelAxle,
        Source::CosimPaper,
        Source::CosimFull,
    ];
    let mut a = Vec::new();
    for source in sources7 {
        a.push(at02("fig7-alpha2-frame", source, "frame"));
        a.push(at02("fig7-alpha2", source, "alone"));
    }
    a.push(
        Series::new(vec![], color(0), Style::Line)
            .labelled("alpha2 as the hitch frame (l2 = alpha2 + 1 m)"),
    );
    a.push(Series::new(vec![], color(1), Style::Line).labelled("alpha2 alone (l2 = 3.15 m)"));
    let graphs: Vec<(f64, f64)> = quotes
        .iter()
        .filter(|q| q.figure == 5 && q.reading == "graphs" && q.omega == Some(0.2))
        .filter_map(|q| Some((q.value?, q.paper)))
        .collect();
    let text: Vec<(f64, f64)> = quotes
        .iter()
        .filter(|q| q.figure == 5 && q.reading == "text" && q.omega == Some(0.2))
        .filter_map(|q| Some((q.value?, q.paper)))
        .collect();
    a.push(
        Series::new(graphs, BLACK.to_rgba(), Style::Marks(Mark::Cross))
            .labelled("paper, as its graphs are numbered"),
    );
    a.push(
        Series::new(text, BLACK.to_rgba(), Style::Marks(Mark::Ring))
            .labelled("paper, as its text names alpha2"),
    );
    a.extend(keys(&sources7, &[]));
    let mut b = Vec::new();
    for source in sources7 {
        b.push(at02("fig7-l2", source, "frame"));
    }
    b.extend(keys(&sources7, &[]));
    let panel7 = |title: &str, x: std::ops::Range<f64>, xl: &str, series| Panel {
        title: title.into(),
        x_label: xl.into(),
        y_label: "AFR at w = 0.2 rad/s".into(),
        x,
        y: 0.0..6.0,
        series,
        unity: true,
        max_jump: f64::INFINITY,
    };
    out(
        "fig7.svg",
        2,
        (760, 620),
        vec![
            panel7(
                "Fig. 7 graph 1: alpha2, f = 0.14",
                1.0..3.3,
                "alpha2 [m]",
                a,
            ),
            panel7("Fig. 7 graph 2: l2, f = 0.14", 2.0..4.3, "l2 [m]", b),
        ],
    )?;
    Ok(written)
}
