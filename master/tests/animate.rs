//! The 3D playback page's data, through the `master` binary built from these
//! sources (`master run --animate`, `master animate`) and the library: the
//! frame rate whatever the CSV's interval, the CSV's rows left as the layout
//! asks, the page made again from the CSV, and bad input (missing columns,
//! a layout that does not match the CSV, FMUs without pose outputs or size
//! parameters). What the page draws is checked in a browser
//! (tests/browser/playback.test.mjs).

mod common;
mod fmus;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use master::animate::{AnimateError, FALLBACK_SIZE, FRAMES_PER_SECOND, RecordPlan, Scene};

fn master() -> Command {
    Command::new(env!("CARGO_BIN_EXE_master"))
}

/// The default layout with its run cut to `stop` s, recording every
/// `interval` s, written into `dir` (FMU paths made absolute).
fn layout_copy(dir: &Path, name: &str, stop: f64, interval: f64) -> PathBuf {
    let root = fmus::root();
    let text = std::fs::read_to_string(root.join("layouts/tractor-hopper-seeder.xml")).unwrap();
    let text = text
        .replace(
            "fmu=\"../target/fmu/",
            &format!("fmu=\"{}/target/fmu/", root.display()),
        )
        .replace("stop=\"60\"", &format!("stop=\"{stop}\""))
        .replace("interval=\"0.01\"", &format!("interval=\"{interval}\""));
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The scene JSON and the frame data of a page.
fn page_parts(page: &Path) -> (serde_json::Value, String) {
    let html = std::fs::read_to_string(page).unwrap();
    let between = |open: &str| {
        let start = html.find(open).unwrap_or_else(|| panic!("no {open}")) + open.len();
        let end = start + html[start..].find("</script>").unwrap();
        html[start..end].to_string()
    };
    let scene = between("<script id=\"scene\" type=\"application/json\">");
    let frames = between("<script id=\"frames\" type=\"text/plain\">");
    (serde_json::from_str(&scene).unwrap(), frames)
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{cmd:?}: {stderr}");
    stderr
}

fn csv_rows(path: &Path) -> (Vec<String>, usize) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (header, lines.count())
}

#[test]
fn a_run_s_page_has_25_frames_per_second_whatever_the_csv_interval() {
    fmus::require_fmus();
    let dir = tempfile::tempdir().unwrap();
    // a sparse CSV (every 0.1 s) and a dense one (every 0.01 s), 4 s each
    for (interval, rows) in [(0.1, 41), (0.01, 401)] {
        let layout = layout_copy(dir.path(), &format!("l{interval}.xml"), 4.0, interval);
        let csv = dir.path().join(format!("r{interval}.csv"));
        let page = dir.path().join(format!("p{interval}.html"));
        let stderr = run_ok(
            master()
                .arg("run")
                .arg(&layout)
                .arg("--out")
                .arg(&csv)
                .arg("--animate")
                .arg(&page),
        );
        assert!(
            stderr.contains("101 frames over 4 s = 25.0 per simulated second"),
            "{stderr}"
        );
        // the CSV keeps the layout's interval (t = 0, 0.1, ... 4.0) ...
        let (header, n) = csv_rows(&csv);
        assert_eq!(n, rows, "rows of {}", csv.display());
        // ... and also records the page's columns
        for c in [
            "tractor.roll",
            "hopper.wheel[3].hub_height",
            "seeder.wheel[1].steer",
            "drawbar.Fx",
        ] {
            assert!(header.iter().any(|h| h == c), "no {c} in the CSV");
        }
        let (scene, _) = page_parts(&page);
        assert_eq!(scene["frames"], 101);
        assert_eq!(scene["elements"].as_array().unwrap().len(), 3);
        let wheels: usize = scene["elements"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["wheels"].as_array().unwrap().len())
            .sum();
        assert_eq!(wheels, 12);
        assert_eq!(scene["hinges"].as_array().unwrap().len(), 2);
    }
}

#[test]
fn master_animate_makes_the_same_page_from_the_run_s_csv() {
    fmus::require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let layout = layout_copy(dir.path(), "l.xml", 3.0, 0.01);
    let (csv, page) = (dir.path().join("r.csv"), dir.path().join("run.html"));
    run_ok(
        master()
            .arg("run")
            .arg(&layout)
            .arg("--out")
            .arg(&csv)
            .arg("--animate")
            .arg(&page)
            .arg("-q"),
    );
    let again = dir.path().join("again.html");
    let stderr = run_ok(
        master()
            .arg("animate")
            .arg(&csv)
            .arg(&layout)
            .arg("-o")
            .arg(&again),
    );
    assert!(stderr.contains("76 frames over 3 s"), "{stderr}");
    // the CSV holds the sampled values exactly (shortest round-trip text),
    // so the frames are the same to the bit
    let (a, fa) = page_parts(&page);
    let (b, fb) = page_parts(&again);
    assert_eq!(a, b);
    assert_eq!(fa, fb);
    // default output: the CSV's path with .html
    run_ok(master().arg("animate").arg(&csv).arg(&layout));
    assert!(csv.with_extension("html").exists());
}

#[test]
fn a_csv_without_the_pose_columns_is_an_error_naming_them() {
    fmus::require_fmus();
    let dir = tempfile::tempdir().unwrap();
    let layout = layout_copy(dir.path(), "l.xml", 1.0, 0.1);
    let csv = dir.path().join("plain.csv");
    // a run without --animate records only the layout's columns
    run_ok(
        master()
            .arg("run")
            .arg(&layout)
            .arg("--out")
            .arg(&csv)
            .arg("-q"),
    );
    let page = dir.path().join("p.html");
    let out = master()
        .arg("animate")
        .arg(&csv)
        .arg(&layout)
        .arg("-o")
        .arg(&page)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    for part in [
        "plain.csv",
        "tractor.roll",
        "tractor.wheel[1].hub_height",
        "record them",
        "--animate",
    ] {
        assert!(stderr.contains(part), "no '{part}' in: {stderr}");
    }
    assert!(!page.exists(), "no page, not a blank one");

    // a layout that does not match the CSV: seed 001's elements are not in it
    let seed001 = fmus::root().join("layouts/seed001-distributor-drill.xml");
    let out = master()
        .arg("animate")
        .arg(&csv)
        .arg(&seed001)
        .arg("-o")
        .arg(&page)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("distributor.x") || stderr.contains("drill.x"),
        "{stderr}"
    );
    assert!(!page.exists());

    // not a results CSV at all
    let junk = dir.path().join("junk.csv");
    std::fs::write(&junk, "a,b\n1,2\n").unwrap();
    let out = master()
        .arg("animate")
        .arg(&junk)
        .arg(&layout)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("junk.csv") && stderr.contains("time"),
        "{stderr}"
    );
}

#[test]
fn an_element_without_pose_outputs_is_named_and_a_missing_size_falls_back() {
    // the mock point mass has x y z speed but no roll pitch yaw
    let text = r#"<layout name="m">
      <element name="a" fmu="mass.fmu"/>
      <element name="b" fmu="mass.fmu"/>
      <hinge name="h" from="a.D_hr" to="b.D_hf"/>
      <run stop="1" step="0.001"/>
    </layout>"#;
    let fx = common::Fixture::new(text, &["mass.fmu"]);
    let resolved = common::resolve(&fx.layout).unwrap();
    let e = Scene::new(&resolved).unwrap_err();
    let message = e.to_string();
    assert!(matches!(e, AnimateError::MissingOutputs(ref v) if v.len() == 2));
    for part in ["element 'a'", "element 'b'", "roll, pitch, yaw"] {
        assert!(message.contains(part), "no '{part}' in: {message}");
    }

    // our hopper without its body size parameters: drawn at the fallback
    // size, and the page and the run say so
    fmus::require_fmus();
    let layout = fmus::load_layout("layouts/tractor-hopper-seeder.xml");
    let (mut resolved, _) = fmus::instantiate(&layout).unwrap();
    let hopper = resolved
        .elements
        .iter_mut()
        .find(|e| e.name == "hopper")
        .unwrap();
    Arc::make_mut(&mut hopper.md)
        .model_variables
        .variables
        .retain(|v| !v.name.starts_with("body."));
    let scene = Scene::new(&resolved).unwrap();
    let drawn = scene.elements.iter().find(|e| e.name == "hopper").unwrap();
    assert_eq!(drawn.size, FALLBACK_SIZE);
    assert!(
        scene
            .warnings
            .iter()
            .any(|w| w.contains("hopper") && w.contains("body.length"))
    );
    let tractor = scene.elements.iter().find(|e| e.name == "tractor").unwrap();
    assert_eq!(tractor.size, [4.8, 1.4, 1.6]);
    assert_eq!(scene.root, 0);
}

#[test]
fn the_record_plan_samples_the_frames_and_keeps_the_csv_interval() {
    fmus::require_fmus();
    let layout = fmus::load_layout("layouts/tractor-hopper-seeder.xml");
    let (resolved, _) = fmus::instantiate(&layout).unwrap();
    // 1 ms steps: frames every 40 steps (25 per second)
    let cases = [
        (0.01, 10, 10, 1),
        (0.1, 100, 20, 5),
        (0.04, 40, 40, 1),
        (1.0, 1000, 40, 25),
        (0.003, 3, 1, 3),
    ];
    for (interval, csv, sample, keep) in cases {
        let mut r = resolved.clone();
        r.layout.run.record.every = master::layout::Every::Interval(interval);
        let plan = RecordPlan::apply(&mut r);
        assert_eq!(plan.frame_steps, (1.0 / (FRAMES_PER_SECOND * 1e-3)) as u64);
        assert_eq!(
            (plan.csv_steps, plan.sample_steps, plan.csv_keep),
            (csv, sample, keep),
            "interval {interval}"
        );
        assert_eq!(r.layout.run.record.every.decimation(1e-3), sample);
    }
}
