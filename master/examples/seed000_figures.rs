//! The figures of docs/seed000.md: seed 000's studies (studies/seed000/)
//! run on the packaged FMUs, drawn with the paper's reported values marked.
//!
//!     cargo xtask package
//!     cargo run --release -p master --example seed000_figures [OUT_DIR]
//!
//! OUT_DIR defaults to docs/seed000.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use master::execution::{Execution, RunOptions};
use master::import::FmuSet;
use master::observe::Observer;
use master::observe::reference::{Mark, chart};
use plotters::chart::SeriesLabelPosition as Legend;

/// Every recorded row of a run.
#[derive(Default)]
struct Rows {
    names: Vec<String>,
    times: Vec<f64>,
    rows: Vec<Vec<f64>>,
}

impl Observer for Rows {
    fn start(&mut self, names: &[String]) -> std::io::Result<()> {
        self.names = names.to_vec();
        Ok(())
    }
    fn sample(&mut self, t: f64, row: &[f64]) -> std::io::Result<()> {
        self.times.push(t);
        self.rows.push(row.to_vec());
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Rows {
    fn series(&self, name: &str, scale: f64) -> (String, Vec<(f64, f64)>) {
        let k = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name}"));
        let pts = self
            .times
            .iter()
            .zip(&self.rows)
            .map(|(t, r)| (*t, r[k] * scale))
            .collect();
        (name.to_string(), pts)
    }
}

fn run(root: &Path, study: &str) -> Rows {
    let path = root.join(format!("studies/seed000/{study}.xml"));
    let mut fmus = FmuSet::default();
    let resolved = fmus
        .load(&path, |_| {})
        .unwrap_or_else(|e| panic!("{e}\n(build the FMUs: cargo xtask package)"));
    let slaves = fmus
        .instantiate(&resolved, false)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut rows = Rows::default();
    let mut exec = Execution::new(resolved, slaves, &[]);
    exec.run(&mut [&mut rows], &RunOptions::default())
        .unwrap_or_else(|f| panic!("{study}: {f}"));
    rows
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("docs/seed000"));
    std::fs::create_dir_all(&out)?;
    let wheels = |r: &Rows, what: &str, scale: f64| -> Vec<(String, Vec<(f64, f64)>)> {
        (1..=4)
            .map(|i| r.series(&format!("tractor.wheel[{i}].{what}"), scale))
            .collect()
    };
    let paper_speed = || Mark::Level {
        y: 2.8,
        label: "paper: 2.8 m/s = 10 km/h".into(),
    };
    let written = |name: &str| {
        let p = out.join(name);
        eprintln!("wrote {}", p.display());
        p
    };

    let straight = run(&root, "straight-run");
    chart(
        &written("fig4-com_x.png"),
        "Fig. 4: X of the centres of mass, straight run",
        ("t [s]", "X [m]"),
        &["tractor.x", "hopper.x", "seeder.x"].map(|c| straight.series(c, 1.0)),
        &[],
        Legend::UpperLeft,
    )?;
    chart(
        &written("fig8-wheel_speeds.png"),
        "Fig. 8: tractor wheel speeds, straight run (1, 2 front; 3, 4 rear)",
        ("t [s]", "omega [rad/s]"),
        &wheels(&straight, "omega", 1.0),
        &[Mark::At {
            x: 5.0,
            label: "openers in (paper: front and rear differ, left = right)".into(),
        }],
        Legend::LowerRight,
    )?;
    chart(
        &written("fig9-tire_deflections.png"),
        "Fig. 9: tractor tire deflections, straight run",
        ("t [s]", "deflection [m]"),
        &wheels(&straight, "deflection", 1.0),
        &[Mark::Band {
            y0: 0.06,
            y1: 0.09,
            label: "paper: 0.06-0.09 m".into(),
        }],
        Legend::UpperRight,
    )?;
    // the paper's dynamic radius is the hub height R0 - deflection: its band
    // for each axle's free radius (1.03 m rear, 0.80 m front)
    let mut radii = wheels(&straight, "hub_height", 1.0);
    radii.push(straight.series("tractor.wheel[1].r_dyn", 1.0));
    radii.push(straight.series("tractor.wheel[3].r_dyn", 1.0));
    chart(
        &written("fig9-dynamic_radius.png"),
        "Fig. 9: dynamic radius = hub height (and rolling radius r_dyn), straight run",
        ("t [s]", "radius [m]"),
        &radii,
        &[
            Mark::Band {
                y0: 1.03 - 0.09,
                y1: 1.03 - 0.06,
                label: "paper: R0 - (0.06..0.09 m), rear (R0 1.03 m)".into(),
            },
            Mark::Band {
                y0: 0.80 - 0.09,
                y1: 0.80 - 0.06,
                label: "paper: R0 - (0.06..0.09 m), front (R0 0.80 m)".into(),
            },
        ],
        Legend::MiddleRight,
    )?;

    let accel = run(&root, "acceleration");
    chart(
        &written("fig7-speeds.png"),
        "Fig. 7: acceleration of the unit to 2.8 m/s",
        ("t [s]", "speed [m/s]"),
        &["tractor.speed", "tractor.speed_ref"].map(|c| accel.series(c, 1.0)),
        &[paper_speed()],
        Legend::LowerRight,
    )?;

    let hand = run(&root, "hand-speed-control");
    chart(
        &written("fig5-wheel_speeds.png"),
        "Fig. 5: tractor wheel speeds under hand speed control",
        ("t [s]", "omega [rad/s]"),
        &wheels(&hand, "omega", 1.0),
        &[Mark::At {
            x: 40.0,
            label: "harmonic command from 40 s (paper: harmonic oscillations)".into(),
        }],
        Legend::LowerRight,
    )?;
    chart(
        &written("fig6-speeds.png"),
        "Fig. 6: velocities of the elements under hand speed control",
        ("t [s]", "speed [m/s]"),
        &[
            "tractor.speed",
            "hopper.speed",
            "seeder.speed",
            "tractor.speed_ref",
        ]
        .map(|c| hand.series(c, 1.0)),
        &[paper_speed()],
        Legend::LowerRight,
    )?;
    Ok(())
}
