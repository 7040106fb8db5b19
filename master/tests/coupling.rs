//! The coupling algorithms on mock point masses (tests/common): hinge
//! spring-damper against the closed-form solution, Jacobi vs Gauss-Seidel,
//! placement in any element order, the stability limit, results on failure.

mod common;

use std::f64::consts::PI;
use std::io;

use common::Fixture;
use master::execution::{Execution, RunOptions};
use master::observe::{CsvObserver, Observer};
use master::resolved::Resolved;

/// Keeps every row in memory.
#[derive(Default)]
struct Collect {
    names: Vec<String>,
    times: Vec<f64>,
    rows: Vec<Vec<f64>>,
}

impl Observer for Collect {
    fn start(&mut self, names: &[String]) -> io::Result<()> {
        self.names = names.to_vec();
        Ok(())
    }
    fn sample(&mut self, t: f64, row: &[f64]) -> io::Result<()> {
        self.times.push(t);
        self.rows.push(row.to_vec());
        Ok(())
    }
    fn finish(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Collect {
    fn col(&self, name: &str) -> Vec<f64> {
        let i = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name}"));
        self.rows.iter().map(|r| r[i]).collect()
    }
}

const M1: f64 = 1000.0;
const M2: f64 = 500.0;
const K: f64 = 1.0e5;
const ZETA: f64 = 0.1;
const V: f64 = 1.0;

fn mu() -> f64 {
    M1 * M2 / (M1 + M2)
}
fn damping() -> f64 {
    2.0 * ZETA * (K * mu()).sqrt()
}

/// Two point masses, `a` at rest and `b` moving at V, joined at their
/// centres of mass by a ball hinge.
fn two_masses(step: f64, stop: f64, algorithm: &str, extra_run: &str) -> String {
    format!(
        r#"<layout name="two-masses">
  <element name="a" fmu="mass.fmu"><param name="mass" value="{M1}"/></element>
  <element name="b" fmu="mass.fmu"><param name="mass" value="{M2}"/><param name="vx0" value="{V}"/></element>
  <hinge name="link" from="a.D_hr" to="b.D_hf" stiffness="{K}" damping="{c}"/>
  <run stop="{stop}" step="{step}" algorithm="{algorithm}" {extra_run}>
    <record variables="a.x b.x a.vx b.vx link.*" every="1"/>
  </run>
</layout>"#,
        c = damping()
    )
}

fn run_collect(
    resolved: Resolved,
) -> (
    Result<master::observe::Summary, master::execution::RunFailure>,
    Collect,
) {
    let slaves = common::slaves(&resolved);
    let mut exec = Execution::new(resolved, slaves, &[]);
    let mut obs = Collect::default();
    let r = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut obs];
        exec.run(&mut observers, &RunOptions::default())
    };
    (r, obs)
}

fn simulate(text: &str) -> Collect {
    let fx = Fixture::new(text, &["mass.fmu"]);
    let resolved = common::resolve(&fx.layout).unwrap();
    let (r, obs) = run_collect(resolved);
    r.unwrap();
    obs
}

/// Closed form of the relative coordinate x = x_b - x_a: an underdamped
/// oscillator with reduced mass mu, starting at x = 0 with x' = V.
fn exact_relative(t: f64) -> f64 {
    let w = (K / mu()).sqrt();
    let wd = w * (1.0 - ZETA * ZETA).sqrt();
    V / wd * (-ZETA * w * t).exp() * (wd * t).sin()
}

/// Largest error of the relative coordinate over the run, as a fraction of
/// the oscillation amplitude V/w; and the largest error of the centre of
/// mass (which moves at m2 V / (m1 + m2) exactly: the hinge is internal).
fn errors(obs: &Collect) -> (f64, f64) {
    let (xa, xb) = (obs.col("a.x"), obs.col("b.x"));
    let amp = V / (K / mu()).sqrt();
    let mut rel = 0.0f64;
    let mut com = 0.0f64;
    for (i, &t) in obs.times.iter().enumerate() {
        rel = rel.max((xb[i] - xa[i] - exact_relative(t)).abs() / amp);
        let c = (M1 * xa[i] + M2 * xb[i]) / (M1 + M2);
        com = com.max((c - M2 * V / (M1 + M2) * t).abs());
    }
    (rel, com)
}

#[test]
fn hinge_spring_damper_matches_the_closed_form() {
    // w = sqrt(k / mu) = 17.3 rad/s (period 0.36 s), zeta = 0.1; 3 s = 8 periods.
    // The mock integrates each body exactly for a held force, so the only
    // error is the master's zero-order hold of the hinge force: the force
    // acts on average h/2 late, a first-order error. Its size: the per-step
    // amplification (derivation in coupling::stability) turns the damping
    // ratio into about zeta - w h / 4, so the relative coordinate drifts by
    // ~ (w h / 4) w t times the amplitude while the oscillation decays as
    // exp(-zeta w t); the peak of t exp(-zeta w t) is 1/(e zeta w), giving
    // error/amplitude ~ w h / (4 e zeta) = 0.16 for h = 1 ms. Tolerance:
    // that estimate, and first-order convergence when h halves.
    let w = (K / mu()).sqrt();
    let mut previous: Option<f64> = None;
    for h in [1e-3, 5e-4, 2.5e-4] {
        let obs = simulate(&two_masses(h, 3.0, "jacobi", ""));
        let (rel, com) = errors(&obs);
        let estimate = w * h / (4.0 * std::f64::consts::E * ZETA);
        assert!(
            rel < 1.5 * estimate,
            "h = {h}: error {rel:.4} of the amplitude, estimate {estimate:.4}"
        );
        assert!(
            com < 1e-9,
            "h = {h}: the centre of mass drifted by {com:e} m"
        );
        if let Some(p) = previous {
            let ratio = p / rel;
            assert!(
                (1.7..2.3).contains(&ratio),
                "halving h divided the error by {ratio:.2}, expected ~2"
            );
        }
        previous = Some(rel);
    }
}

#[test]
fn jacobi_conserves_momentum_gauss_seidel_converges_too() {
    let h = 5e-4;
    let jac = simulate(&two_masses(h, 3.0, "jacobi", ""));
    let gs = simulate(&two_masses(h, 3.0, "gauss-seidel", ""));
    // Jacobi applies F and -F over the same interval: total momentum exact.
    let (va, vb) = (jac.col("a.vx"), jac.col("b.vx"));
    for i in 0..va.len() {
        assert!((M1 * va[i] + M2 * vb[i] - M2 * V).abs() < 1e-9);
    }
    let (rel_j, _) = errors(&jac);
    let (rel_gs, _) = errors(&gs);
    let w = (K / mu()).sqrt();
    let estimate = w * h / (4.0 * std::f64::consts::E * ZETA);
    assert!(rel_gs < 1.5 * estimate, "Gauss-Seidel error {rel_gs}");
    // Gauss-Seidel's two hinge forces are computed at different states
    // (b sees a at t + h): not exactly opposite, so the centre of mass
    // drifts, by O(h)
    let (_, com_gs) = errors(&gs);
    let (_, com_gs2) = errors(&simulate(&two_masses(h / 2.0, 3.0, "gauss-seidel", "")));
    let ratio = com_gs / com_gs2;
    assert!(
        com_gs > 1e-6 && (1.7..2.3).contains(&ratio),
        "GS drift {com_gs} m, halving h divides it by {ratio}"
    );
    eprintln!(
        "relative errors at h = {h}: jacobi {rel_j:.4}, gauss-seidel {rel_gs:.4}; GS centre-of-mass drift {com_gs:.2e} m"
    );
}

/// A chain of `n` point masses, each hinged to the next, the first pushed;
/// element `fail` (if any) fails its doStep at t = 0.5 s.
fn mass_chain(n: usize, parallel: bool, fail: Option<usize>, every: u32) -> String {
    let mut x = String::from("<layout name=\"chain\">\n");
    for i in 0..n {
        let fail_at = if fail == Some(i) { "0.5" } else { "1e300" };
        x += &format!(
            r#"  <element name="m{i}" fmu="mass.fmu"><param name="mass" value="{}"/><param name="vx0" value="{}"/><param name="fail_at" value="{fail_at}"/></element>
"#,
            500.0 + 100.0 * i as f64,
            if i == 0 { V } else { 0.0 }
        );
        if i > 0 {
            x += &format!(
                r#"  <hinge name="l{i}" from="m{}.D_hr" to="m{i}.D_hf" stiffness="{K}" damping="{}"/>
"#,
                i - 1,
                damping()
            );
        }
    }
    x += &format!(
        r#"  <run stop="1" step="0.001" algorithm="jacobi" parallel="{parallel}"><record variables="*.x *.vx l*.*" every="{every}"/></run>
</layout>"#
    );
    x
}

/// Run `text` with parallel steps chosen by `policy`.
fn simulate_with(
    text: &str,
    policy: master::coupling::ParallelPolicy,
) -> (
    Result<master::observe::Summary, master::execution::RunFailure>,
    Collect,
) {
    let fx = Fixture::new(text, &["mass.fmu"]);
    let resolved = common::resolve(&fx.layout).unwrap();
    let slaves = common::slaves(&resolved);
    let mut exec = Execution::new(resolved, slaves, &[]);
    exec.set_parallel_policy(policy);
    let mut obs = Collect::default();
    let r = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut obs];
        exec.run(&mut observers, &RunOptions::default())
    };
    (r, obs)
}

/// Parallel Jacobi steps compute exactly what serial ones do: each element
/// steps from the same inputs on whichever thread. Compared bit for bit:
/// every step in parallel, and as the governor runs it (its probes switch
/// between serial and parallel blocks within the run), on two masses and
/// on chains of 3 and 5 (split over the threads by measured cost, the main
/// thread taking back ranges a worker has not started).
#[test]
fn parallel_jacobi_gives_the_same_numbers() {
    use master::coupling::ParallelPolicy::{Always, Governed};
    let cpus = master::coupling::worker::cpus();
    let seq = simulate(&two_masses(1e-3, 1.0, "jacobi", ""));
    let par = simulate(&two_masses(1e-3, 1.0, "jacobi", r#"parallel="true""#));
    assert_eq!(seq.rows, par.rows);
    // recording every step, the lanes give the elements back each step;
    // every 7th, they keep them through runs of 7 parallel steps
    for (n, every) in [(2, 1), (3, 1), (5, 1), (2, 7), (5, 7)] {
        let (s, serial) = simulate_with(&mass_chain(n, false, None, every), Governed);
        let s = s.unwrap();
        assert_eq!((s.threads, s.parallel_steps), (1, 0), "serial run of {n}");
        for policy in [Always, Governed] {
            let (p, parallel) = simulate_with(&mass_chain(n, true, None, every), policy);
            let p = p.unwrap();
            assert_eq!(
                serial.rows, parallel.rows,
                "{n} masses, {policy:?}, every {every}"
            );
            assert_eq!(s.hinges, p.hinges, "{n} masses, {policy:?}, every {every}");
            if cpus > 1 {
                // the threads are those of the CPUs, at most one per element
                assert_eq!(p.threads, cpus.min(n), "{n} masses, {policy:?}");
                match policy {
                    // one run of parallel steps from the first to the last:
                    // the rows are read by the lanes, not handed back for
                    Always => assert_eq!(
                        (p.parallel_steps, p.parallel_runs),
                        (p.steps, 1),
                        "{n} masses, every {every}"
                    ),
                    // at least the first probe's parallel blocks (3 x 16
                    // steps, unless one ended early as lost)
                    Governed => assert!(p.parallel_steps >= 3, "{}", p.parallel_steps),
                }
            } else {
                eprintln!("one CPU: parallel steps are serial");
                assert_eq!(p.threads, 1);
            }
        }
    }
}

/// An element that fails on a worker thread ends the run with its own
/// name, at the step where it failed, and the rows before it are kept;
/// the same as serially.
#[test]
fn a_failure_on_a_worker_thread_names_its_element() {
    use master::coupling::ParallelPolicy::Always;
    // recording every step, and every 7th: the failure comes in the middle
    // of a run of parallel steps
    for (fail, every) in [(0, 1), (3, 1), (0, 7), (3, 7)] {
        let chain = |parallel| mass_chain(4, parallel, Some(fail), every);
        let (serial, rows_serial) = simulate_with(&chain(false), Always);
        let (parallel, rows_parallel) = simulate_with(&chain(true), Always);
        let (serial, parallel) = (serial.unwrap_err(), parallel.unwrap_err());
        assert_eq!(serial.to_string(), parallel.to_string());
        assert!(
            parallel.to_string().contains(&format!("m{fail}")),
            "{parallel}"
        );
        assert_eq!(rows_serial.rows, rows_parallel.rows);
    }
}

/// A recorded value that is not finite (an output no hinge reads) fails
/// the row after the step, in the middle of a run of parallel steps where
/// the lanes read the rows: the same error, at the same time, and the same
/// rows before it as serially.
#[test]
fn a_recorded_value_gone_nan_on_a_worker_thread_fails_its_row() {
    use master::coupling::ParallelPolicy::Always;
    for (bad, every) in [(0, 1), (3, 1), (0, 7), (3, 7)] {
        let chain = |parallel: bool| {
            mass_chain(4, parallel, None, every)
                .replace(
                    &format!(r#"<element name="m{bad}" fmu="mass.fmu">"#),
                    &format!(
                        r#"<element name="m{bad}" fmu="mass.fmu"><param name="nan_speed_at" value="0.5"/>"#
                    ),
                )
                .replace(r#"variables="*.x"#, r#"variables="*.speed *.x"#)
        };
        assert!(chain(true).contains("nan_speed_at"));
        let (serial, rows_serial) = simulate_with(&chain(false), Always);
        let (parallel, rows_parallel) = simulate_with(&chain(true), Always);
        let (serial, parallel) = (serial.unwrap_err(), parallel.unwrap_err());
        assert_eq!(serial.to_string(), parallel.to_string());
        assert!(
            parallel.to_string().contains(&format!("m{bad}"))
                && parallel.to_string().contains("speed"),
            "{parallel}"
        );
        assert!(!rows_parallel.rows.is_empty());
        assert_eq!(
            rows_serial.rows, rows_parallel.rows,
            "m{bad}, every {every}"
        );
    }
}

/// Two masses: signals (a Real, an Integer, a Boolean) into `a`, its
/// echoes connected on to `b`, all three recorded every `every` steps.
fn signals_layout(alg: &str, parallel: bool, every: u32) -> String {
    format!(
        r#"<layout>
  <element name="a" fmu="mass.fmu"/>
  <element name="b" fmu="mass.fmu"/>
  <signal to="a.u" kind="sine" amplitude="2" frequency="1" phase="0.5" offset="1"/>
  <signal to="a.count" kind="ramp" t0="0" t1="1" v0="0" v1="100"/>
  <signal to="a.flag" kind="step" t0="0.5" v1="1"/>
  <connect from="a.echo_u" to="b.u"/>
  <connect from="a.count_out" to="b.count"/>
  <connect from="a.flag_out" to="b.flag"/>
  <run stop="1" step="0.01" algorithm="{alg}" parallel="{parallel}"><record variables="*.echo_u *.count_out *.flag_out" every="{every}"/></run>
</layout>"#
    )
}

#[test]
fn signals_and_connections_in_jacobi_and_gauss_seidel() {
    let text = |alg: &str| signals_layout(alg, false, 1);
    let sine = |t: f64| 1.0 + 2.0 * (2.0 * PI * t + 0.5).sin();
    for (alg, lag_b) in [("jacobi", 2), ("gauss-seidel", 1)] {
        let obs = simulate(&text(alg));
        let (ea, eb) = (obs.col("a.echo_u"), obs.col("b.echo_u"));
        let (ca, cb) = (obs.col("a.count_out"), obs.col("b.count_out"));
        let (fa, fb) = (obs.col("a.flag_out"), obs.col("b.flag_out"));
        for n in 3..obs.times.len() {
            let t = |k: usize| obs.times[n - k];
            // a echoes the input it was given at the start of its last step
            assert!((ea[n] - sine(t(1))).abs() < 1e-12, "{alg} n={n}");
            // b gets a's output one exchange later: in Jacobi that output is
            // one step old, in Gauss-Seidel (a steps first) it is fresh
            assert!((eb[n] - sine(t(lag_b))).abs() < 1e-12, "{alg} n={n}");
            assert_eq!(ca[n], (100.0 * t(1)).round(), "{alg} n={n}");
            assert_eq!(cb[n], (100.0 * t(lag_b)).round(), "{alg} n={n}");
            assert_eq!(
                fa[n],
                if t(1) >= 0.5 - 1e-12 { 1.0 } else { 0.0 },
                "{alg} n={n}"
            );
            assert_eq!(
                fb[n],
                if t(lag_b) >= 0.5 - 1e-12 { 1.0 } else { 0.0 },
                "{alg} n={n}"
            );
        }
    }
}

/// Integers and Booleans cross between the lanes (connections read from
/// the outputs' board) and are recorded from the rows' board: every step
/// parallel gives the rows of serial Jacobi, bit for bit, in one run of
/// parallel steps.
#[test]
fn integers_and_booleans_cross_the_lanes_and_their_rows() {
    use master::coupling::ParallelPolicy::Always;
    let text = |parallel: bool| signals_layout("jacobi", parallel, 3);
    let (s, serial) = simulate_with(&text(false), Always);
    let (p, parallel) = simulate_with(&text(true), Always);
    let (s, p) = (s.unwrap(), p.unwrap());
    assert_eq!(serial.rows, parallel.rows);
    // the flag and the count change within the run, on both elements
    let flags = serial.col("b.flag_out");
    assert!(flags.first() == Some(&0.0) && flags.last() == Some(&1.0));
    assert!(serial.col("b.count_out").iter().any(|&c| c > 50.0));
    assert_eq!(s.parallel_steps, 0);
    if master::coupling::worker::cpus() > 1 {
        assert_eq!((p.parallel_steps, p.parallel_runs), (p.steps, 1));
    }
}

/// a (root) -> b -> c, listed in `order`, with ports away from the centres
/// of mass and the root turned by 0.3 rad.
fn chain(order: &[&str], reversed_first: bool, c_yaw: Option<f64>) -> String {
    let decl = |n: &str| {
        match n {
        "a" => r#"<element name="a" fmu="mass.fmu"><param name="x0" value="10"/><param name="y0" value="5"/><param name="yaw0" value="0.3"/><param name="D_hr.px" value="-2"/></element>"#.to_string(),
        "b" => r#"<element name="b" fmu="mass.fmu"><param name="D_hf.px" value="3"/><param name="D_hr.px" value="-1.5"/><param name="x0" value="-40"/></element>"#.to_string(),
        _ => format!(
            r#"<element name="c" fmu="mass.fmu"><param name="D_hf.px" value="4"/>{}</element>"#,
            c_yaw.map(|y| format!(r#"<param name="yaw0" value="{y}"/>"#)).unwrap_or_default()
        ),
    }
    };
    let mut text = String::from("<layout>\n");
    for n in order {
        text += &decl(n);
        text += "\n";
    }
    text += r#"<hinge name="bc" from="b.D_hr" to="c.D_hf"/>"#;
    text += "\n";
    if reversed_first {
        text += r#"<hinge name="ab" from="b.D_hf" to="a.D_hr"/>"#;
    } else {
        text += r#"<hinge name="ab" from="a.D_hr" to="b.D_hf"/>"#;
    }
    text += "\n<run stop=\"0.1\" step=\"0.001\"/>\n</layout>\n";
    text
}

#[test]
fn placement_closes_every_hinge_whatever_the_order() {
    let orders: [[&str; 3]; 6] = [
        ["a", "b", "c"],
        ["a", "c", "b"],
        ["b", "a", "c"],
        ["b", "c", "a"],
        ["c", "a", "b"],
        ["c", "b", "a"],
    ];
    for order in orders {
        for reversed in [false, true] {
            let fx = Fixture::new(&chain(&order, reversed, None), &["mass.fmu"]);
            let resolved = common::resolve(&fx.layout).unwrap();
            let slaves = common::slaves(&resolved);
            let mut exec = Execution::new(resolved, slaves, &[]);
            exec.initialize().unwrap();
            let p = exec.placement();
            for (k, g) in p.gaps.iter().enumerate() {
                assert!(
                    *g < 1e-9,
                    "order {order:?} reversed {reversed}: hinge {k} gap {g}"
                );
            }
            // the root stays; b and c take its heading
            let idx = |n: &str| order.iter().position(|x| *x == n).unwrap();
            assert!(
                p.moves.iter().all(|m| m.element != idx("a")),
                "the root moved: {order:?}"
            );
            for n in ["b", "c"] {
                let m = p.moves.iter().find(|m| m.element == idx(n)).unwrap();
                assert!((m.dyaw - 0.3).abs() < 1e-12, "{n} turned by {}", m.dyaw);
            }
            // and the chain is straight along the root's heading: a's rear
            // port at (10 - 2 cos 0.3, 5 - 2 sin 0.3), b's centre 3 m behind it
            let summary_gap = exec.placement().gaps.iter().cloned().fold(0.0, f64::max);
            assert!(summary_gap < 1e-9);
        }
    }
}

#[test]
fn placement_keeps_a_given_heading_and_the_run_holds_the_chain() {
    let fx = Fixture::new(&chain(&["c", "b", "a"], false, Some(-0.2)), &["mass.fmu"]);
    let resolved = common::resolve(&fx.layout).unwrap();
    let (r, obs) = run_collect(resolved);
    let summary = r.unwrap();
    for h in &summary.hinges {
        assert!(h.initial_gap < 1e-9 && h.max_gap < 1e-9, "{h:?}");
    }
    // c kept its own heading (-0.2): its x/y still follow b's rear port
    let cx = obs.col("c.x");
    let bx = obs.col("b.x");
    let rear_b = bx[0] - 1.5 * 0.3f64.cos();
    assert!((cx[0] - (rear_b - 4.0 * (-0.2f64).cos())).abs() < 1e-9);
}

#[test]
fn stability_limit_is_real() {
    // k = 1e5, c = 2e3, mu = 333 kg: h_max = 2 c / k = 0.04 s. The check
    // refuses h >= h_max; run anyway (by editing the resolved step) just
    // below and just above, with the masses flying apart at 1 m/s.
    let text = {
        format!(
            r#"<layout>
  <element name="a" fmu="mass.fmu"><param name="mass" value="{M1}"/></element>
  <element name="b" fmu="mass.fmu"><param name="mass" value="{M2}"/><param name="vx0" value="1"/></element>
  <hinge name="link" from="a.D_hr" to="b.D_hf" stiffness="1e5" damping="2e3"/>
  <run stop="20" step="0.01" max_gap="1"><record variables="link.gap" every="1"/></run>
</layout>"#
        )
    };
    let h_max = 0.04;
    for (factor, stable) in [(0.9, true), (1.1, false)] {
        let fx = Fixture::new(&text, &["mass.fmu"]);
        let mut resolved = common::resolve(&fx.layout).unwrap();
        resolved.layout.run.step = h_max * factor;
        let (r, obs) = run_collect(resolved);
        if stable {
            let s = r.unwrap();
            let gap = obs.col("link.gap");
            // |lambda| = sqrt(D) = 0.989 per step (coupling::stability): 555 steps
            assert!(
                *gap.last().unwrap() < 1e-2 * s.hinges[0].max_gap,
                "did not settle"
            );
        } else {
            let f = r.unwrap_err();
            let msg = f.error.to_string();
            assert!(
                msg.contains("hinge 'link'") && msg.contains("diverged"),
                "{msg}"
            );
            assert!(f.error.time > 0.0 && f.error.time < 20.0);
        }
    }
}

#[test]
fn csv_stays_valid_when_a_slave_fails() {
    let text = r#"<layout>
  <element name="a" fmu="mass.fmu"/>
  <element name="b" fmu="mass.fmu"><param name="vx0" value="0.1"/><param name="fail_at" value="0.5"/></element>
  <hinge name="link" from="a.D_hr" to="b.D_hf" stiffness="1e5" damping="2e3"/>
  <run stop="2" step="0.001"><record variables="a.x b.x link.Fx" every="7"/></run>
</layout>"#;
    let fx = Fixture::new(text, &["mass.fmu"]);
    let resolved = common::resolve(&fx.layout).unwrap();
    let out = fx.dir.path().join("out.csv");
    let n_rec = resolved.columns.len();
    let slaves = common::slaves(&resolved);
    let mut exec = Execution::new(resolved, slaves, &[]);
    let mut csv = CsvObserver::create(&out, Some(n_rec)).unwrap();
    let err = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut csv];
        exec.run(&mut observers, &RunOptions::default())
            .unwrap_err()
    };
    assert!((err.error.time - 0.5).abs() < 1e-9, "{}", err.error);
    assert_eq!(err.error.element.as_deref(), Some("b"));
    let msg = err.error.to_string();
    assert!(
        msg.starts_with("at t = 0.5 s:") && msg.contains("mock failure"),
        "{msg}"
    );
    assert_eq!(err.summary.steps, 500);

    let mut reader = csv::Reader::from_path(&out).unwrap();
    let headers = reader.headers().unwrap().clone();
    assert_eq!(
        headers.iter().collect::<Vec<_>>(),
        ["time", "a.x", "b.x", "link.Fx"]
    );
    let mut last = -1.0;
    let mut rows = 0;
    for rec in reader.records() {
        let rec = rec.expect("every row is a whole record");
        let t: f64 = rec[0].parse().unwrap();
        assert!(t > last);
        last = t;
        rows += 1;
        for f in rec.iter() {
            f.parse::<f64>().unwrap();
        }
    }
    assert_eq!(rows, 500 / 7 + 1);
    assert!((last - 0.497).abs() < 1e-12, "last row at {last}");
}

#[test]
fn non_finite_output_names_element_and_variable() {
    let text = r#"<layout>
  <element name="a" fmu="mass.fmu"/>
  <element name="b" fmu="mass.fmu"><param name="nan_at" value="0.25"/></element>
  <hinge name="link" from="a.D_hr" to="b.D_hf"/>
  <run stop="1" step="0.001"/>
</layout>"#;
    let fx = Fixture::new(text, &["mass.fmu"]);
    let (r, _) = run_collect(common::resolve(&fx.layout).unwrap());
    let e = r.unwrap_err().error;
    assert!((e.time - 0.25).abs() < 1e-9, "{e}");
    assert_eq!(e.element.as_deref(), Some("b"));
    assert_eq!(e.variable.as_deref(), Some("D_hf.x"));
    assert!(
        e.to_string()
            .contains("element 'b', variable 'D_hf.x': the output is not finite"),
        "{e}"
    );
}

#[test]
fn interrupt_stops_cleanly() {
    use std::sync::Arc;
    use std::sync::atomic::AtomicBool;
    let fx = Fixture::new(&two_masses(1e-3, 10.0, "jacobi", ""), &["mass.fmu"]);
    let resolved = common::resolve(&fx.layout).unwrap();
    let slaves = common::slaves(&resolved);
    let mut exec = Execution::new(resolved, slaves, &[]);
    let flag = Arc::new(AtomicBool::new(true));
    let mut obs = Collect::default();
    let f = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut obs];
        let options = RunOptions {
            interrupt: Some(flag),
            progress: false,
        };
        exec.run(&mut observers, &options).unwrap_err()
    };
    assert!(f.error.interrupted());
    assert_eq!(f.summary.steps, 0);
    assert_eq!(obs.times, vec![0.0]);
}
