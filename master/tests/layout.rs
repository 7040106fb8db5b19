//! Layout files: parsing, and every kind of bad input reported with its
//! file, line, element and variable. The FMUs are mock descriptions
//! (tests/common), the FMU files empty placeholders.

mod common;

use common::Fixture;
use master::layout::{Algorithm, Every, HingeKind, Layout, LayoutError, Shape};
use master::resolved::Column;

/// Line numbers matter below: keep this text's layout.
const GOOD: &str = r#"<?xml version="1.0"?>
<layout name="two-masses">
  <element name="a" fmu="mass.fmu">
    <param name="mass" value="1000"/>
  </element>
  <element name="b" fmu="mass.fmu">
    <param name="mass" value="500"/>
  </element>
  <hinge name="link" kind="ball" from="a.D_hr" to="b.D_hf" stiffness="1e5" damping="2e3"/>
  <connect from="a.echo_u" to="b.u"/>
  <signal to="a.u" kind="sine" amplitude="1" frequency="0.5"/>
  <run start="0" stop="1" step="0.001" algorithm="jacobi">
    <record variables="a.* *.speed link.*" every="10"/>
  </run>
</layout>
"#;

/// GOOD with line `line` (1-based) replaced.
fn with_line(line: usize, text: &str) -> String {
    let mut lines: Vec<&str> = GOOD.lines().collect();
    lines[line - 1] = text;
    lines.join("\n") + "\n"
}

fn errors_of(text: &str) -> LayoutError {
    let fx = Fixture::new(text, &["mass.fmu", "plain.fmu"]);
    match common::resolve(&fx.layout) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

/// Exactly one diagnostic, at `line`, whose text contains every `part`.
fn expect_one(text: &str, line: usize, parts: &[&str]) -> String {
    let e = errors_of(text);
    assert_eq!(e.0.len(), 1, "expected one problem, got:\n{e}");
    let d = &e.0[0];
    assert_eq!(d.line, Some(line), "wrong line in: {d}");
    let msg = d.to_string();
    assert!(msg.contains("layout.xml:"), "no file in: {msg}");
    assert!(msg.contains(&format!(":{line}:")), "no line in: {msg}");
    for p in parts {
        assert!(msg.contains(p), "'{p}' missing from: {msg}");
    }
    msg
}

#[test]
fn parses_the_good_layout() {
    let fx = Fixture::new(GOOD, &["mass.fmu"]);
    let layout = Layout::load(&fx.layout).unwrap();
    assert_eq!(layout.name.as_deref(), Some("two-masses"));
    assert_eq!(layout.elements.len(), 2);
    assert_eq!(layout.elements[1].line, 6);
    assert_eq!(layout.elements[1].params[0].line, 7);
    assert_eq!(layout.elements[0].fmu, fx.dir.path().join("mass.fmu"));
    let h = &layout.hinges[0];
    assert_eq!(
        (h.kind, h.stiffness, h.damping, h.line),
        (HingeKind::Ball, 1e5, 2e3, 9)
    );
    assert_eq!(h.from.to_string(), "a.D_hr");
    assert_eq!(layout.connections[0].line, 10);
    assert!(
        matches!(layout.signals[0].shape, Shape::Sine { amplitude, frequency, .. } if amplitude == 1.0 && frequency == 0.5)
    );
    assert_eq!(layout.run.algorithm, Algorithm::Jacobi);
    assert_eq!(layout.run.record.every, Every::Steps(10));
    assert_eq!(layout.run.record.line, Some(13));

    let r = common::resolve(&fx.layout).unwrap();
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert_eq!(r.elements[0].mass, Some(1000.0));
    assert_eq!(r.elements[1].mass, Some(500.0));
    let names: Vec<&str> = r.columns.iter().map(Column::name).collect();
    // a.* (inputs and outputs of a, in declaration order), then b.speed, then link.*
    assert_eq!(names[0], "a.x");
    assert!(names.contains(&"a.D_hr.Fx"));
    assert!(names.contains(&"b.speed"));
    assert!(
        !names.contains(&"a.mass"),
        "patterns match inputs and outputs only"
    );
    assert_eq!(
        &names[names.len() - 4..],
        &["link.Fx", "link.Fy", "link.Fz", "link.gap"]
    );
    let s = &r.stability[0];
    assert!((s.reduced_mass.unwrap() - 1000.0 * 500.0 / 1500.0).abs() < 1e-9);
    assert!((s.h_max - 2.0 * 2e3 / 1e5).abs() < 1e-12);
}

#[test]
fn defaults_and_other_forms() {
    let text = r#"<layout>
  <element name="tractor" fmu="mass.fmu"/>
  <element name="hopper" fmu="mass.fmu"><param name="yaw0" value="0.1"/></element>
  <hinge from="tractor.D_hr" to="hopper.D_hf" kind="rigid"/>
  <signal to="tractor.u" value="2.8"/>
  <signal to="hopper.u" kind="ramp" t0="1" t1="3" v1="2"/>
  <signal to="tractor.flag" kind="step" t0="2" v1="true"/>
  <connect from="tractor.count_out" to="hopper.count"/>
</layout>"#;
    let fx = Fixture::new(text, &["mass.fmu"]);
    let r = common::resolve(&fx.layout).unwrap();
    let h = &r.layout.hinges[0];
    assert_eq!(h.name, "tractor-hopper");
    assert_eq!(h.kind, HingeKind::Rigid);
    assert_eq!(h.stiffness, master::layout::DEFAULT_STIFFNESS);
    assert_eq!(h.rot_damping, master::layout::DEFAULT_ROT_DAMPING);
    assert_eq!(r.layout.run.step, 1e-3);
    assert_eq!(r.layout.run.record.every, Every::Interval(0.01));
    assert!(r.hinges[0].from.port.rigid.is_some());
    assert!(r.elements[1].placement.unwrap().yaw0_given);
    assert!(!r.elements[0].placement.unwrap().yaw0_given);
    // default recording: every output, then the hinge quantities
    let names: Vec<&str> = r.columns.iter().map(Column::name).collect();
    assert!(names.contains(&"tractor.speed") && !names.contains(&"tractor.u"));
    assert!(names.contains(&"tractor-hopper.Mz"));
}

#[test]
fn table_signal_from_csv() {
    let text = GOOD.replace(
        r#"<signal to="a.u" kind="sine" amplitude="1" frequency="0.5"/>"#,
        r#"<signal to="a.u" kind="table" file="steer.csv" column="steer"/>"#,
    );
    let fx = Fixture::new(&text, &["mass.fmu"]);
    fx.file(
        "steer.csv",
        "time,speed,steer\n0,1,0\n2,1,0.2\n# comment\n4,1,0\n",
    );
    let layout = Layout::load(&fx.layout).unwrap();
    let Shape::Table { table, .. } = &layout.signals[0].shape else {
        panic!()
    };
    assert_eq!(table.times, vec![0.0, 2.0, 4.0]);
    assert!((layout.signals[0].shape.at(1.0) - 0.1).abs() < 1e-12);
    assert!((layout.signals[0].shape.at(3.0) - 0.1).abs() < 1e-12);

    fx.file("steer.csv", "time,steer\n0,0\n1,x\n");
    let e = Layout::load(&fx.layout).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains(":11:")
            && msg.contains("steer.csv:3")
            && msg.contains("field 2 is not a finite number"),
        "{msg}"
    );
    assert!(msg.contains("element 'a', variable 'u'"), "{msg}");
}

#[test]
fn tables_are_regular_files_and_their_contents_are_not_echoed() {
    let table = |file: &str| {
        GOOD.replace(
            r#"<signal to="a.u" kind="sine" amplitude="1" frequency="0.5"/>"#,
            &format!(r#"<signal to="a.u" kind="table" file="{file}" column="steer"/>"#),
        )
    };
    // an endless file is refused, not read into memory
    expect_one(&table("/dev/zero"), 11, &["/dev/zero: not a regular file"]);
    // any file's first line stays out of the message
    let fx = Fixture::new(&table("secret.txt"), &["mass.fmu"]);
    fx.file("secret.txt", "root:x:0:0:hunter2\n1,2\n");
    let msg = Layout::load(&fx.layout).unwrap_err().to_string();
    assert!(
        msg.contains("no column 'steer' (the header has 1 fields)"),
        "{msg}"
    );
    assert!(!msg.contains("hunter2"), "{msg}");
    // too big
    let fx = Fixture::new(&table("big.csv"), &["mass.fmu"]);
    let big = fx.file("big.csv", "");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(master::layout::signal::MAX_TABLE_BYTES + 1)
        .unwrap();
    let msg = Layout::load(&fx.layout).unwrap_err().to_string();
    assert!(msg.contains("a table may have at most"), "{msg}");
    // a layout that is no layout is not quoted either
    let fx = Fixture::new("root:x:0:0:hunter2\n", &[]);
    let msg = Layout::load(&fx.layout).unwrap_err().to_string();
    assert!(!msg.contains("hunter2"), "{msg}");
    assert!(Layout::load(std::path::Path::new("/dev/zero")).is_err());
}

#[test]
fn values_outside_the_declared_ranges_are_refused() {
    // mass has min 1, u has [-5, 5] (tests/common)
    expect_one(
        &with_line(4, r#"    <param name="mass" value="-3"/>"#),
        4,
        &[
            "element 'a', variable 'mass'",
            "-3, outside the declared range [1, ..]",
        ],
    );
    for (signal, reaches) in [
        (r#"<signal to="a.u" value="6"/>"#, "reaches 6,"),
        (
            r#"<signal to="a.u" kind="sine" amplitude="6" frequency="0.5"/>"#,
            "reaches 6,",
        ),
        (
            r#"<signal to="a.u" kind="ramp" t0="0" t1="0.5" v1="-7"/>"#,
            "reaches -7,",
        ),
    ] {
        expect_one(
            &with_line(11, &format!("  {signal}")),
            11,
            &[
                "variable 'u'",
                reaches,
                "outside the declared range [-5, 5] of the input",
            ],
        );
    }
    // a step that comes after the stop time never reaches its value
    let late = with_line(11, r#"  <signal to="a.u" kind="step" t0="5" v1="9"/>"#);
    let fx = Fixture::new(&late, &["mass.fmu"]);
    common::resolve(&fx.layout).unwrap();
}

#[test]
fn loops_of_hinges_are_refused() {
    let text = GOOD.replace(
        r#"  <connect from="a.echo_u" to="b.u"/>"#,
        r#"  <element name="c" fmu="mass.fmu"/>
  <hinge name="h2" from="b.D_hr" to="c.D_hf"/>
  <hinge name="h3" from="c.D_hr" to="a.D_hf"/>"#,
    );
    let msg = expect_one(&text, 12, &["hinge 'h3' closes a loop of hinges"]);
    assert!(msg.contains("c - b - a - c"), "{msg}");
    // two hinges between the same two elements are a loop too
    let text = GOOD.replace(
        r#"  <connect from="a.echo_u" to="b.u"/>"#,
        r#"  <hinge name="again" from="b.D_hr" to="a.D_hf"/>"#,
    );
    expect_one(
        &text,
        10,
        &["hinge 'again' closes a loop", "already joined by 'link'"],
    );
}

#[test]
fn run_settings_from_the_command_line_are_checked_like_the_file() {
    let fx = Fixture::new(GOOD, &["mass.fmu"]);
    let mut layout = Layout::load(&fx.layout).unwrap();
    for (step, stop, what) in [
        (f64::NAN, 1.0, "step (NaN) must be a finite number"),
        (-1e-3, 1.0, "step (-0.001) must be positive"),
        (1e-3, f64::NAN, "stop (NaN) must be a finite number"),
    ] {
        layout.run.step = step;
        layout.run.stop = stop;
        let e = master::check::resolve(&layout, &mut common::describe).unwrap_err();
        assert!(e.to_string().contains(what), "{e}");
    }
    // an estimate beyond the limits is refused unless forced
    layout.run.step = 1e-6;
    layout.run.stop = 1e9;
    let e = master::check::resolve(&layout, &mut common::describe).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("1.000e15 macro steps") && msg.contains("--force"),
        "{msg}"
    );
    layout.run.force = true;
    let r = master::check::resolve(&layout, &mut common::describe).unwrap();
    assert_eq!(r.estimate.unwrap().steps, 1e15);
}

#[test]
fn malformed_xml_reports_its_line() {
    let text = with_line(7, r#"    <param name="mass" value="500">"#);
    let msg = expect_one(&text, 8, &["malformed XML"]);
    assert!(msg.contains("element"), "{msg}");
    let text = with_line(9, r#"  <hinge name="link" from="a.D_hr to="b.D_hf"/>"#);
    expect_one(&text, 9, &["malformed"]);
}

#[test]
fn unknown_tag_and_attribute() {
    expect_one(
        &with_line(10, r#"  <hitch from="a.x" to="b.u"/>"#),
        10,
        &["unknown tag <hitch>", "connect"],
    );
    expect_one(
        &with_line(
            9,
            r#"  <hinge name="link" from="a.D_hr" to="b.D_hf" stifness="1e5"/>"#,
        ),
        9,
        &["unknown attribute 'stifness'", "stiffness"],
    );
    expect_one(
        &with_line(
            9,
            r#"  <hinge name="link" from="a.D_hr" to="b.D_hf" stiffness="stiff" damping="2e3"/>"#,
        ),
        9,
        &["stiffness=\"stiff\""],
    );
    expect_one(
        &with_line(
            9,
            r#"  <hinge name="link" kind="hitch" from="a.D_hr" to="b.D_hf"/>"#,
        ),
        9,
        &["'ball' or 'rigid'"],
    );
}

#[test]
fn unknown_element_and_variable() {
    expect_one(
        &with_line(10, r#"  <connect from="c.echo_u" to="b.u"/>"#),
        10,
        &["element 'c'", "variable 'echo_u'", "unknown element"],
    );
    expect_one(
        &with_line(10, r#"  <connect from="a.echo_u" to="b.uu"/>"#),
        10,
        &["element 'b', variable 'uu'", "unknown variable"],
    );
    expect_one(
        &with_line(4, r#"    <param name="masss" value="1000"/>"#),
        4,
        &["element 'a', variable 'masss'", "unknown variable"],
    );
    expect_one(
        &with_line(4, r#"    <param name="mass" value="heavy"/>"#),
        4,
        &["element 'a', variable 'mass'", "not a valid Real"],
    );
    expect_one(
        &with_line(4, r#"    <param name="x" value="1"/>"#),
        4,
        &["variable 'x'", "cannot be set"],
    );
    expect_one(
        &with_line(11, r#"  <signal to="a.speed" value="1"/>"#),
        11,
        &["variable 'speed'", "drives an input"],
    );
}

#[test]
fn wrong_directions() {
    expect_one(
        &with_line(10, r#"  <connect from="a.echo_u" to="b.echo_u"/>"#),
        10,
        &["output-to-output", "element 'b', variable 'echo_u'"],
    );
    expect_one(
        &with_line(10, r#"  <connect from="a.u" to="b.u"/>"#),
        10,
        &["input-to-input", "element 'a', variable 'u'"],
    );
}

#[test]
fn type_and_unit_mismatch() {
    expect_one(
        &with_line(10, r#"  <connect from="a.count_out" to="b.u"/>"#),
        10,
        &["type mismatch", "Integer", "Real", "variable 'u'"],
    );
    expect_one(
        &with_line(10, r#"  <connect from="a.echo_u" to="b.force_in"/>"#),
        10,
        &["unit mismatch", "'m/s' is not 'N'", "variable 'force_in'"],
    );
    expect_one(
        &with_line(11, r#"  <signal to="a.u" value="1" unit="km/h"/>"#),
        11,
        &["unit mismatch", "km/h"],
    );
}

#[test]
fn input_driven_twice() {
    // a connection and a signal
    expect_one(
        &with_line(11, r#"  <signal to="b.u" value="1"/>"#),
        11,
        &["driven twice", "element 'b', variable 'u'", "line 10"],
    );
    // two connections
    let text = with_line(11, r#"  <connect from="b.echo_u" to="b.u"/>"#);
    expect_one(&text, 11, &["driven twice", "line 10"]);
    // a hinge and a connection
    let text = with_line(10, r#"  <connect from="a.force_out" to="b.D_hf.Fx"/>"#);
    expect_one(
        &text,
        10,
        &[
            "driven twice",
            "variable 'D_hf.Fx'",
            "hinge 'link' at line 9",
        ],
    );
}

#[test]
fn hinge_without_ports_and_missing_fmu() {
    let text = with_line(6, r#"  <element name="b" fmu="plain.fmu">"#);
    let e = errors_of(&text);
    // the hinge, and the parameter 'mass' the plain FMU does not have
    let hinge = e.0.iter().find(|d| d.line == Some(9)).expect("hinge error");
    let msg = hinge.to_string();
    assert!(
        msg.contains("element 'b', variable 'D_hf'") && msg.contains("missing Real output D_hf.x"),
        "{msg}"
    );
    expect_one(
        &with_line(3, r#"  <element name="a" fmu="nothere.fmu">"#),
        3,
        &["element 'a'", "FMU file not found", "nothere.fmu"],
    );
}

#[test]
fn run_settings_and_records() {
    expect_one(
        &with_line(13, r#"    <record variables="a.* *.sped" every="10"/>"#),
        13,
        &["variable '*.sped'", "matches no"],
    );
    expect_one(
        &with_line(
            12,
            r#"  <run start="0" stop="1" step="0.001" algorithm="newton">"#,
        ),
        12,
        &["algorithm=\"newton\""],
    );
    expect_one(
        &with_line(12, r#"  <run start="2" stop="1" step="0.001">"#),
        12,
        &["stop (1) must be after start (2)"],
    );
    expect_one(
        &with_line(13, r#"    <record every="0"/>"#),
        13,
        &["every=\"0\""],
    );
}

#[test]
fn duplicate_names() {
    expect_one(
        &with_line(6, r#"  <element name="a" fmu="mass.fmu">"#),
        6,
        &["the name 'a' is already used at line 3"],
    );
}

#[test]
fn every_problem_is_reported_at_once() {
    let text = with_line(10, r#"  <connect from="c.echo_u" to="b.uu"/>"#);
    let text = text.replace(
        r#"<param name="mass" value="1000"/>"#,
        r#"<param name="masss" value="1000"/>"#,
    );
    let e = errors_of(&text);
    let lines: Vec<Option<usize>> = e.0.iter().map(|d| d.line).collect();
    assert!(lines.contains(&Some(4)) && lines.contains(&Some(10)), "{e}");
}

#[test]
fn stability_limit_is_enforced() {
    // k = 1e5 N/m, c = 2e3 N s/m, mu = 333 kg: h_max = min(2c/k, 2mu/c) = min(0.04, 0.333) = 0.04 s
    // (stop 0.99: 33 whole steps; the mock FMU cannot shorten a last one)
    let warn = with_line(12, r#"  <run start="0" stop="0.99" step="0.03">"#);
    let fx = Fixture::new(&warn, &["mass.fmu"]);
    let r = common::resolve(&fx.layout).unwrap();
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    let w = r.warnings[0].to_string();
    assert!(
        w.contains(":9:") && w.contains("hinge 'link'") && w.contains("within a factor 2"),
        "{w}"
    );

    let refuse = with_line(12, r#"  <run start="0" stop="1" step="0.05">"#);
    expect_one(
        &refuse,
        9,
        &[
            "hinge 'link'",
            "beyond the explicit-coupling stability limit",
            "4.000e-2",
        ],
    );

    // an undamped hinge is unstable at any step
    let undamped = with_line(
        9,
        r#"  <hinge name="link" from="a.D_hr" to="b.D_hf" stiffness="1e5" damping="0"/>"#,
    );
    expect_one(&undamped, 9, &["stability limit"]);

    // too much damping for the step: 2 mu / c = 2 * 333 / 1e5 = 6.7 ms
    let overdamped = with_line(
        9,
        r#"  <hinge name="link" from="a.D_hr" to="b.D_hf" stiffness="1e5" damping="1e5"/>"#,
    );
    let overdamped = overdamped.replace(r#"step="0.001""#, r#"step="0.01""#);
    expect_one(&overdamped, 9, &["min(2c/k, 2mu/c)"]);
}
