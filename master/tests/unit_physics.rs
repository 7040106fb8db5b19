//! The coupled unit (tractor -> hopper -> seeder, the three real FMUs in
//! target/fmu/) against the analytic truths of docs/models.md and against
//! itself at halved macro steps (issue 4, item 7):
//!
//! - steady drawbar pull = rolling resistance + opener draft of everything
//!   behind the tractor, seeder lifted and lowered;
//! - off-tracking and hitch angles in a steady low-speed turn;
//! - convergence of the trajectories as the macro step halves.
//!
//! Each test writes its own layout text (same FMUs as
//! layouts/tractor-hopper-seeder.xml, run settings and signals of its own) and
//! reads the machines' figures from the FMUs' start values, so a change of a
//! default parameter moves the prediction with it. They need the packaged
//! FMUs and fail (not skip) when the .fmu files are missing.
//!
//! One file: the three studies share the unit they build (`unit_xml`) and
//! its runs; each study is a section of its own.

mod fmus;

use std::collections::HashMap;
use std::path::Path;

use fmus::{Record, fmu_path, require_fmus, run_with};
use master::layout::Layout;
use master::observe::Summary;
use master::resolved::Value;

/// Gravity of the FMUs (mechanics::GRAVITY, docs/conventions.md: 9.81 m/s^2).
const G: f64 = 9.81;

/// A finished run: its rows, summary, the layout's warnings, and every
/// element's parameter values (layout values over FMU start values) as
/// `element.variable`.
struct Outcome {
    trace: Record,
    summary: Summary,
    warnings: Vec<String>,
    params: HashMap<String, f64>,
}

impl Outcome {
    fn p(&self, name: &str) -> f64 {
        *self
            .params
            .get(name)
            .unwrap_or_else(|| panic!("no parameter {name}"))
    }
}

/// Parse, check, instantiate and run a test-local layout.
fn run(label: &str, xml: &str) -> Outcome {
    require_fmus();
    // the name anchors nothing (the FMU paths are absolute); it names the
    // layout in error messages
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join(format!("unit_physics.rs ({label})"));
    let layout = Layout::parse(xml, &path).unwrap_or_else(|e| panic!("{label}: {e}"));
    let (resolved, slaves) = fmus::instantiate(&layout).unwrap_or_else(|e| panic!("{label}: {e}"));
    let warnings: Vec<String> = resolved.warnings.iter().map(|w| w.to_string()).collect();
    let mut params = HashMap::new();
    for e in &resolved.elements {
        for v in &e.md.model_variables.variables {
            if let Some(s) = v.start_value() {
                params.insert(format!("{}.{}", e.name, v.name), s);
            }
        }
        for (_, value, name) in &e.params {
            let x = match value {
                Value::Real(x) => *x,
                Value::Integer(i) => f64::from(*i),
                Value::Boolean(b) => f64::from(u8::from(*b)),
            };
            params.insert(format!("{}.{name}", e.name), x);
        }
    }
    let (trace, summary) = run_with::<Record>(resolved, slaves, label);
    Outcome {
        trace,
        summary,
        warnings,
        params,
    }
}

/// The default unit (tractor -> hopper -> seeder, ball hitches, seed flow
/// wired) with the run settings, signals and extra parameters of a test.
struct Unit<'a> {
    step: f64,
    stop: f64,
    /// parameters of every element (e.g. `v0`)
    params: &'a str,
    /// and of the tractor only
    tractor: &'a str,
    signals: &'a str,
    record: &'a str,
    interval: f64,
}

fn unit_xml(u: &Unit) -> String {
    let (t, h, s) = (fmu_path("tractor"), fmu_path("hopper"), fmu_path("seeder"));
    format!(
        r#"<layout name="unit-physics">
  <element name="tractor" fmu="{t}">{p}{tp}</element>
  <element name="hopper" fmu="{h}">{p}</element>
  <element name="seeder" fmu="{s}">{p}</element>
  <hinge name="drawbar" kind="ball" from="tractor.D_hr" to="hopper.D_hf" stiffness="1e7" damping="2e5"/>
  <hinge name="cart_hitch" kind="ball" from="hopper.D_hr" to="seeder.D_hf" stiffness="1e7" damping="2e5"/>
  <connect from="seeder.seed_demand" to="hopper.seed_outflow"/>
  {sig}
  <run start="0" stop="{stop}" step="{step}" algorithm="jacobi">
    <record interval="{iv}" variables="{rec}"/>
  </run>
</layout>"#,
        t = t.display(),
        h = h.display(),
        s = s.display(),
        p = u.params,
        tp = u.tractor,
        sig = u.signals,
        stop = u.stop,
        step = u.step,
        iv = u.interval,
        rec = u.record,
    )
}

/// Steady drawbar pull on a straight run at 2.8 m/s (docs/models.md, analytic checks:
/// `F_db = sum f_i W_i + opener draft`), with the seeder lifted (t in
/// [50, 60] s) and lowered from t = 60 s (t in [105, 120] s).
///
/// Compared: the drawbar force on the tractor (hinge `drawbar`, `-Fx` on
/// `tractor.D_hr`) against
///
/// 1. `f * sum(Fz of the hopper's and seeder's tires) + draft`, with `f` the
///    FMUs' `ground.f` and the draft from ASAE D497 with the seeder's
///    parameters, `rows * F * (A + B v + C v^2)` (0 while lifted). `W_i` is
///    the load on each element's own tires, not its weight: the ball hitches
///    carry vertical loads (`drawbar.Fz`, here the hopper's tongue lifts the
///    tractor by ~6-10 kN, growing with the pull), which shift `f W` by
///    `f * drawbar.Fz`, ~2% of the pull. So two more checks close the
///    balance with the machines' masses:
/// 2. the tires of the whole unit carry its weight,
///    `sum(all Fz) = (m_tractor + total_mass_hopper + m_seeder) g`;
/// 3. the towed pair's tires carry its weight plus the drawbar's vertical
///    load, `sum(towed Fz) = (total_mass_hopper + m_seeder) g + drawbar.Fz`.
///
/// The hopper's mass falls while the openers are in (seed_demand ->
/// seed_outflow), so its `total_mass` output at the comparison time is used;
/// the seed that left is checked against `seeding_rate x working_width x
/// distance`.
///
/// Tolerances: the window must be steady (speed within 2 mm/s of 2.8 m/s,
/// varying by less than 2 mm/s over it: the towed 32 t then accelerate by
/// less than 2e-4 m/s^2, < 10 N). The pull then matches (1) within 0.1%
/// (30-50 N): what remains are that acceleration, the free wheels' spin
/// transients (zero at steady speed) and the momentum the seed flow
/// (0.37 kg/s) carries, ~1 N; measured ~2 N. (2) and (3) are statics
/// (0.05%, ~200 N; measured < 2 N). The D497 draft within 0.1%.
#[test]
fn steady_drawbar_pull_is_rolling_resistance_plus_draft_of_everything_behind() {
    let xml = unit_xml(&Unit {
        step: 0.001,
        stop: 120.0,
        params: "",
        tractor: "",
        signals: r#"<signal to="tractor.speed_ref" kind="ramp" t0="0" t1="4" v0="0" v1="2.8"/>
  <signal to="tractor.steer" kind="constant" value="0"/>
  <signal to="seeder.lowered" kind="step" t0="60" v0="0" v1="1"/>"#,
        record: "*.x *.speed *.wheel[*].Fz *.wheel[*].Fx drawbar.* tractor.D_hr.Fx \
                 hopper.total_mass seeder.draft seeder.seed_demand",
        interval: 0.01,
    });
    let out = run("drawbar", &xml);
    let tr = &out.trace;
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    let f = out.p("hopper.ground.f");
    assert_eq!(f, out.p("seeder.ground.f"), "one soil under the unit");
    let (m_t, m_s) = (out.p("tractor.mass"), out.p("seeder.mass"));
    let all = [1, 2, 3, 4];
    let d497 = |v: f64| {
        out.p("seeder.rows")
            * out.p("seeder.draft.F")
            * (out.p("seeder.draft.A")
                + out.p("seeder.draft.B") * v
                + out.p("seeder.draft.C") * v * v)
    };
    for (phase, t0, t1, lowered) in [
        ("lifted", 50.0, 60.0, false),
        ("lowered", 105.0, 120.0, true),
    ] {
        let v = tr.mean("tractor.speed", t0, t1);
        let dv = tr.spread("tractor.speed", t0, t1);
        assert!(
            (v - 2.8).abs() < 0.002 && dv < 0.002,
            "{phase}: not steady in [{t0}, {t1}] s: speed {v:.4} m/s, varying by {dv:.4} m/s"
        );
        let pull = -tr.mean("drawbar.Fx", t0, t1);
        let on_tractor = -tr.mean("tractor.D_hr.Fx", t0, t1);
        assert!(
            (on_tractor - pull).abs() < 1e-3 * pull,
            "{phase}: tractor.D_hr.Fx {on_tractor} N is not the hinge force {pull} N"
        );
        let fz_towed =
            tr.wheels("hopper", &all, "Fz", t0, t1) + tr.wheels("seeder", &all, "Fz", t0, t1);
        let fz_tractor = tr.wheels("tractor", &all, "Fz", t0, t1);
        let draft = tr.mean("seeder.draft", t0, t1);
        let draft_d497 = if lowered {
            d497(tr.mean("seeder.speed", t0, t1))
        } else {
            0.0
        };
        let m_h = tr.mean("hopper.total_mass", t0, t1);
        let vertical = tr.mean("drawbar.Fz", t0, t1);
        let predicted = f * fz_towed + draft_d497;
        eprintln!(
            "{phase}: drawbar pull {pull:.1} N; f*sum(towed Fz) + D497 draft = {f} * {fz_towed:.1} + {draft_d497:.1} = {predicted:.1} N \
             (seeder draft output {draft:.1} N); f*(towed weight) + draft = {:.1} N; drawbar.Fz {vertical:.1} N; hopper {m_h:.2} kg",
            f * (m_h + m_s) * G + draft_d497
        );
        assert!(
            (draft - draft_d497).abs() <= 1e-3 * draft_d497.max(1000.0),
            "{phase}: seeder draft {draft} N, ASAE D497 with its parameters {draft_d497} N"
        );
        assert!(
            (pull - predicted).abs() < 1e-3 * pull,
            "{phase}: drawbar pull {pull:.1} N, rolling resistance + draft behind the tractor {predicted:.1} N"
        );
        let weight = (m_t + m_h + m_s) * G;
        assert!(
            (fz_tractor + fz_towed - weight).abs() < 5e-4 * weight,
            "{phase}: the tires carry {:.1} N, the unit weighs {weight:.1} N",
            fz_tractor + fz_towed
        );
        let towed = (m_h + m_s) * G + vertical;
        assert!(
            (fz_towed - towed).abs() < 5e-4 * towed,
            "{phase}: the towed tires carry {fz_towed:.1} N, hopper + seeder weigh {:.1} N and the drawbar adds {vertical:.1} N",
            (m_h + m_s) * G
        );
    }
    // the seed that left the hopper is what the drill sowed on the way
    let sown = out.p("seeder.seeding_rate") * 1e-4 // kg/ha -> kg/m^2
        * out.p("seeder.working_width")
        * (tr.mean("seeder.x", 119.99, 120.0) - tr.mean("seeder.x", 60.0, 60.0));
    let left =
        tr.mean("hopper.total_mass", 60.0, 60.0) - tr.mean("hopper.total_mass", 119.99, 120.0);
    eprintln!("seed: {left:.3} kg left the hopper, {sown:.3} kg sown");
    assert!(
        (left - sown).abs() < 0.01 * sown && sown > 10.0,
        "{left} kg left the hopper, the drill sowed {sown} kg"
    );
    let full = out.p("hopper.mass") + out.p("hopper.product_mass0");
    assert!(
        tr.spread("hopper.total_mass", 0.0, 60.0) == 0.0
            && (tr.mean("hopper.total_mass", 0.0, 60.0) - full).abs() < 1e-9 * full,
        "seed flowed while the drill was lifted"
    );
}

/// Least-squares circle through points (algebraic fit: minimise
/// sum (x^2 + y^2 + D x + E y + F)^2, on coordinates centred on their mean):
/// centre x, centre y, radius, rms distance of the points from the circle.
fn fit_circle(x: &[f64], y: &[f64]) -> (f64, f64, f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut b = nalgebra::Vector3::<f64>::zeros();
    for (&xi, &yi) in x.iter().zip(y) {
        let (u, v) = (xi - mx, yi - my);
        let row = nalgebra::Vector3::new(u, v, 1.0);
        a += row * row.transpose();
        b -= row * (u * u + v * v);
    }
    let s = a.lu().solve(&b).expect("points on a line");
    let (cx, cy) = (-s[0] / 2.0, -s[1] / 2.0);
    let r = (cx * cx + cy * cy - s[2]).sqrt();
    let rms = (x
        .iter()
        .zip(y)
        .map(|(&xi, &yi)| ((xi - mx - cx).hypot(yi - my - cy) - r).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    (cx + mx, cy + my, r, rms)
}

/// Radius at a body point `d` ahead (negative: behind) of a point A that
/// runs on radius `r_a` with slip angle `alpha` (its velocity turned by
/// `alpha` to the outside of the body axis; positive for a tire force
/// towards the centre): exact rigid-body geometry,
/// `R^2 = d^2 cos^2(alpha) + (r_a - d sin(alpha))^2`. With `alpha = 0` this
/// is docs/models.md's `R_h = sqrt(R_r^2 + e^2)`.
fn radius_at(r_a: f64, d: f64, alpha: f64) -> f64 {
    ((d * alpha.cos()).powi(2) + (r_a - d * alpha.sin()).powi(2)).sqrt()
}

/// The inverse: the radius of A from the radius `r_p` of the point `d`
/// ahead of it (docs/models.md's `R_t = sqrt(R_h^2 - L_t^2)` with `alpha = 0`).
fn radius_behind(r_p: f64, d: f64, alpha: f64) -> f64 {
    d * alpha.sin() + (r_p * r_p - (d * alpha.cos()).powi(2)).sqrt()
}

/// Speed of the steady turn, m/s: low, so that the centripetal forces
/// (v^2 / R = 0.03 m/s^2) hardly load the tires.
const TURN_SPEED: f64 = 1.0;

/// Off-tracking in a steady low-speed turn (`TURN_SPEED` = 1 m/s, `tractor.steer` 0.1 rad,
/// seeder lifted, 200 s from v0 = 1 m/s; circles fitted to t in [120, 200] s,
/// 80 m of arc, after the trailers' transients, time constants L_t / v
/// ~ 6 s, have died out).
///
/// Measured: least-squares circles through the trajectories of the
/// tractor's rear-axle centre, its hitch D_hr, the hopper's rear-axle
/// centre (its front wheels are casters, `tire_f.cornering = 0`, so the
/// rear axle alone guides it), its hitch D_hr, and the seeder's effective
/// axle; body points from the port outputs and the heading with the
/// parameters' body offsets (the hopper's `x y` is the centre of mass of
/// cart + product, not its body origin).
///
/// Predicted (docs/models.md, analytic checks), from the measured tractor rear-axle
/// radius `R_r`, down the chain: `R_h = sqrt(R_r^2 + e^2)`,
/// `R_t = sqrt(R_h^2 - L_t^2)`. The seeder has two axles with the same
/// cornering coefficient: a towed body on two axles turns about its
/// zero-side-slip point at `L_eff = sum C_i d_i^2 / sum C_i d_i` behind the
/// hitch (moment balance about the ball hitch, linear tires, C_i = cornering
/// coefficient x axle load). Also the steady hitch angles
/// `gamma = atan(e / R_r) + atan(L_t / R_t)`.
///
/// Tolerances: the formulas are kinematic (no tire slip). The hitch's side
/// pull makes the real axles run at slip angles alpha (here 0.017 rad at the
/// tractor's rear axle, which is also why R_r = 38.3 m and not
/// L / tan(steer) = 30.4 m, and 0.004 rad at the hopper's), and a point d
/// from an axle with slip alpha moves by up to d |sin alpha| in radius. So
/// each predicted radius must hold within 5 mm + the sum of d |alpha| up the
/// chain (~2-6 cm, 0.15% of R, 5% of the ~1 m off-tracking), each hitch
/// angle within 2 mrad + the slip angles of the two bodies; and then, with
/// the slip angles taken from the tire forces (inverting the tire law
/// `Fy = mu Fz tanh(C alpha / mu)`), the exact rigid-body geometry
/// ([`radius_at`]) must hold within 5 mm and the hitch angles within
/// 1 mrad. The fits must be circles (rms < 1 mm, common centre within
/// 1 cm) and the turn steady (first and second half agree within 1 mm).
#[test]
fn in_a_steady_turn_each_towed_axle_tracks_inside_as_the_off_tracking_formula_predicts() {
    let xml = unit_xml(&Unit {
        step: 0.001,
        stop: 200.0,
        params: &format!(r#"<param name="v0" value="{TURN_SPEED}"/>"#),
        tractor: "",
        signals: &format!(
            r#"<signal to="tractor.speed_ref" kind="constant" value="{TURN_SPEED}"/>
  <signal to="tractor.steer" kind="constant" value="0.1"/>
  <signal to="seeder.lowered" kind="constant" value="0"/>"#
        ),
        record: "*.yaw *.D_hr.x *.D_hr.y *.D_hf.x *.D_hf.y *.wheel[*].Fz *.wheel[*].Fy tractor.speed",
        interval: 0.05,
    });
    let out = run("turn", &xml);
    let tr = &out.trace;
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    let p = |n: &str| out.p(n);
    assert_eq!(
        p("hopper.tire_f.cornering"),
        0.0,
        "the hopper's front wheels are casters"
    );
    let (t0, t1) = (120.0, 200.0);
    // steady running first: a fore-aft oscillation of the unit would make
    // every comparison below meaningless
    let dv = tr.spread("tractor.speed", t0, t1);
    assert!(
        dv < 0.01,
        "the unit does not run steadily at {TURN_SPEED} m/s: the tractor's speed varies by {dv:.3} m/s over [{t0}, {t1}] s"
    );

    // a body point `off` ahead of port `port`, fitted over [a, b]
    let circle = |e: &str, port: &str, off: f64, a: f64, b: f64| {
        let (px, py) = (
            tr.pick(&format!("{e}.{port}.x"), a, b),
            tr.pick(&format!("{e}.{port}.y"), a, b),
        );
        let yaw = tr.pick(&format!("{e}.yaw"), a, b);
        let xs: Vec<f64> = (0..px.len()).map(|k| px[k] + off * yaw[k].cos()).collect();
        let ys: Vec<f64> = (0..px.len()).map(|k| py[k] + off * yaw[k].sin()).collect();
        fit_circle(&xs, &ys)
    };
    // slip angle of an axle (wheels), from the tire forces
    let slip = |e: &str, tire: &str, wheels: [usize; 2]| {
        let (c, mu) = (
            p(&format!("{e}.{tire}.cornering")),
            p(&format!("{e}.{tire}.lateral_friction")),
        );
        wheels
            .iter()
            .map(|i| {
                let fy = tr.mean(&format!("{e}.wheel[{i}].Fy"), t0, t1);
                let fz = tr.mean(&format!("{e}.wheel[{i}].Fz"), t0, t1);
                mu / c * (fy / (mu * fz)).atanh()
            })
            .sum::<f64>()
            / 2.0
    };

    // geometry from the parameters
    let e_t = p("tractor.axle_r.x") - p("tractor.D_hr.px"); // hitch behind the rear axle
    let l_h = p("hopper.D_hf.px") - p("hopper.axle_r.x"); // hopper tongue to rear axle
    let e_h = p("hopper.axle_r.x") - p("hopper.D_hr.px");
    let (d_sf, d_sr) = (
        p("seeder.D_hf.px") - p("seeder.axle_f.x"),
        p("seeder.D_hf.px") - p("seeder.axle_r.x"),
    );
    let (fz_sf, fz_sr) = (
        tr.wheels("seeder", &[1, 2], "Fz", t0, t1),
        tr.wheels("seeder", &[3, 4], "Fz", t0, t1),
    );
    let (c_sf, c_sr) = (
        p("seeder.tire_f.cornering") * fz_sf,
        p("seeder.tire_r.cornering") * fz_sr,
    );
    let l_s = (c_sf * d_sf * d_sf + c_sr * d_sr * d_sr) / (c_sf * d_sf + c_sr * d_sr);

    // slip angles: the seeder's side slip is linear along its axis (rigid
    // body), zero at d0 behind the hitch
    let a_t = slip("tractor", "tire_r", [3, 4]);
    let a_h = slip("hopper", "tire_r", [3, 4]);
    let (a_sf, a_sr) = (
        slip("seeder", "tire_f", [1, 2]),
        slip("seeder", "tire_r", [3, 4]),
    );
    let d0 = d_sf + (d_sr - d_sf) * a_sf / (a_sf - a_sr);

    let fits = [
        ("tractor rear axle", circle("tractor", "D_hr", e_t, t0, t1)),
        ("tractor hitch", circle("tractor", "D_hr", 0.0, t0, t1)),
        ("hopper rear axle", circle("hopper", "D_hr", e_h, t0, t1)),
        ("hopper hitch", circle("hopper", "D_hr", 0.0, t0, t1)),
        (
            "seeder effective axle",
            circle("seeder", "D_hf", -l_s, t0, t1),
        ),
        (
            "seeder zero-slip point",
            circle("seeder", "D_hf", -d0, t0, t1),
        ),
    ];
    for (what, (cx, cy, r, rms)) in fits {
        eprintln!("{what}: radius {r:.4} m about ({cx:.4}, {cy:.4}), rms {rms:.1e} m");
        assert!(rms < 1e-3, "{what}: not a circle, rms {rms} m");
        let (cx0, cy0) = (fits[0].1.0, fits[0].1.1);
        assert!(
            (cx - cx0).hypot(cy - cy0) < 0.01,
            "{what}: turns about ({cx}, {cy}), the tractor about ({cx0}, {cy0})"
        );
    }
    for (what, e, port, off) in [
        ("tractor rear axle", "tractor", "D_hr", e_t),
        ("seeder effective axle", "seeder", "D_hf", -l_s),
    ] {
        let (r1, r2) = (
            circle(e, port, off, t0, 160.0).2,
            circle(e, port, off, 160.0, t1).2,
        );
        assert!(
            (r1 - r2).abs() < 1e-3,
            "{what}: not steady, radius {r1} then {r2} m"
        );
    }
    let r = |k: usize| fits[k].1.2;
    let (r_r, r_th, r_ha, r_hh, r_s, r_s0) = (r(0), r(1), r(2), r(3), r(4), r(5));

    // the off-tracking chain of docs/models.md from the measured R_r
    let k_th = radius_at(r_r, -e_t, 0.0);
    let k_ha = radius_behind(k_th, l_h, 0.0);
    let k_hh = radius_at(k_ha, -e_h, 0.0);
    let k_s = radius_behind(k_hh, l_s, 0.0);
    let slack = [e_t * a_t.abs(), l_h * a_h.abs(), e_h * a_h.abs()];
    let tol = |n: usize| 0.005 + slack[..n].iter().sum::<f64>();
    eprintln!(
        "steer 0.1 rad: L/tan(steer) = {:.2} m, measured R_r = {r_r:.4} m; slip angles tractor rear {a_t:.5}, \
         hopper rear {a_h:.5}, seeder front {a_sf:.5} rear {a_sr:.5} rad; seeder L_eff {l_s:.3} m, zero slip at {d0:.3} m",
        (p("tractor.axle_f.x") - p("tractor.axle_r.x")) / 0.1f64.tan()
    );
    for (what, measured, predicted, tol) in [
        ("tractor hitch", r_th, k_th, tol(1)),
        ("hopper rear axle", r_ha, k_ha, tol(2)),
        ("hopper hitch", r_hh, k_hh, tol(3)),
        ("seeder effective axle", r_s, k_s, tol(3)),
    ] {
        eprintln!(
            "{what}: radius {measured:.4} m, kinematic {predicted:.4} m (difference {:+.4}, tolerance {tol:.4}); \
             off-tracking inside the tractor's rear axle {:.4} m, predicted {:.4} m",
            measured - predicted,
            r_r - measured,
            r_r - predicted
        );
        assert!(
            (measured - predicted).abs() < tol,
            "{what}: radius {measured:.4} m, the off-tracking formula says {predicted:.4} m (tolerance {tol:.4} m)"
        );
    }
    assert!(
        r_ha < r_r - 0.4 && r_s < r_ha - 0.4,
        "the towed axles do not track inside: R_r {r_r}, hopper {r_ha}, seeder {r_s}"
    );

    // the same geometry with the slip angles from the tire forces, step by step
    for (what, measured, predicted) in [
        ("tractor hitch", r_th, radius_at(r_r, -e_t, a_t)),
        ("hopper rear axle", r_ha, radius_behind(r_th, l_h, a_h)),
        ("hopper hitch", r_hh, radius_at(r_ha, -e_h, a_h)),
        ("seeder zero-slip point", r_s0, radius_behind(r_hh, d0, 0.0)),
    ] {
        eprintln!("{what}: radius {measured:.4} m, with slip angles {predicted:.4} m");
        assert!(
            (measured - predicted).abs() < 0.005,
            "{what}: radius {measured:.4} m, rigid-body geometry with the tires' slip angles {predicted:.4} m"
        );
    }
    assert!(
        (d0 - l_s).abs() < 0.1,
        "seeder: turns about {d0} m behind its hitch, the linear-tire estimate is {l_s} m"
    );

    // steady hitch angles (leader yaw - follower yaw)
    let yaw = |e: &str| tr.mean(&format!("{e}.yaw"), t1, t1);
    let (g_th, g_hs) = (
        yaw("tractor") - yaw("hopper"),
        yaw("hopper") - yaw("seeder"),
    );
    let k_g_th = (e_t / r_r).atan() + (l_h / r_ha).atan();
    let k_g_hs = (e_h / r_ha).atan() + (l_s / r_s).atan();
    eprintln!(
        "hitch angles: tractor-hopper {g_th:.5} rad, formula {k_g_th:.5}, with slip {:.5}; \
         hopper-seeder {g_hs:.5} rad, formula {k_g_hs:.5}, with slip {:.5}",
        k_g_th + a_t - a_h,
        (e_h / r_ha).atan() + (d0 / r_s0).atan() + a_h
    );
    assert!(
        (g_th - k_g_th).abs() < 0.002 + a_t.abs() + a_h.abs(),
        "tractor-hopper hitch angle {g_th} rad, formula {k_g_th}"
    );
    assert!(
        (g_hs - k_g_hs).abs() < 0.002 + a_h.abs(),
        "hopper-seeder hitch angle {g_hs} rad, formula {k_g_hs}"
    );
    assert!(
        (g_th - (k_g_th + a_t - a_h)).abs() < 1e-3,
        "tractor-hopper hitch angle {g_th} rad, with the slip angles {}",
        k_g_th + a_t - a_h
    );
    let g_hs_slip = (e_h / r_ha).atan() + (d0 / r_s0).atan() + a_h;
    assert!(
        (g_hs - g_hs_slip).abs() < 1e-3,
        "hopper-seeder hitch angle {g_hs} rad, with the slip angles {g_hs_slip}"
    );
}

/// Convergence of the coupling: the default unit (up to 2.8 m/s in 4 s,
/// openers in at 5 s, a 0.1 rad, 0.1 Hz steering sine from 8 s: it weaves
/// across the field) for 30 s at macro steps 2, 1 and 0.5 ms.
///
/// Stability first: the hinges (k = 1e7 N/m, c = 2e5 N s/m) have
/// h_max = min(2c/k, 2 mu/c) = 37 ms (tractor-hopper, mu = 3.7 t empty; more
/// with product), so all three steps are within h_max/2 and the master must
/// not warn.
///
/// Compared: the x, y of every element, their speeds, the seeder's heading
/// and the drawbar pull over the whole run (every 0.01 s), each step against
/// its half. Expected: the explicit (zero-order-hold) coupling and the held
/// input signals are first order in h, so the change halves with the step:
/// the ratio of the 2-vs-1 ms to the 1-vs-0.5 ms change must lie in
/// [1.6, 2.5] (measured 2.00). Tolerance: halving the default 1 ms step must
/// move the trajectories by less than 5 mm (the hitches' own deflection under
/// the working pull, 50 kN / 1e7 N/m; measured 0.6 mm over 67 m of travel),
/// the speeds by less than 1 mm/s and the heading by less than 0.1 mrad.
#[test]
fn halving_the_macro_step_changes_the_trajectories_less_than_the_tolerance() {
    let mut traces = Vec::new();
    for h in [0.002, 0.001, 0.0005] {
        // The tractor's engine is made strong enough never to reach its
        // power limit: the governor's hold logic (slip filter held at the
        // drive limit) would otherwise switch at step-quantised instants, an
        // O(h) event-timing error of its own; this test measures the
        // coupling's.
        let xml = unit_xml(&Unit {
            step: h,
            stop: 30.0,
            params: "",
            tractor: r#"<param name="engine_power" value="2e6"/>"#,
            signals: r#"<signal to="tractor.speed_ref" kind="ramp" t0="0" t1="4" v0="0" v1="2.8"/>
  <signal to="tractor.steer" kind="sine" amplitude="0.1" frequency="0.1" t0="8"/>
  <signal to="seeder.lowered" kind="step" t0="5" v0="0" v1="1"/>"#,
            record: "*.x *.y *.speed seeder.yaw drawbar.Fx",
            interval: 0.01,
        });
        let out = run(&format!("convergence-{h}"), &xml);
        assert!(out.warnings.is_empty(), "h = {h}: {:?}", out.warnings);
        assert_eq!(out.trace.t.len(), 3001);
        for g in &out.summary.hinges {
            assert!(
                g.max_gap < 0.01,
                "h = {h}: hinge {} opened {} m",
                g.name,
                g.max_gap
            );
        }
        traces.push(out.trace);
    }
    let max_change = |v: &str, a: usize, b: usize| {
        let (x, y) = (traces[a].series(v), traces[b].series(v));
        x.iter()
            .zip(&y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    };
    for (v, tol) in [
        ("tractor.x", 5e-3),
        ("tractor.y", 5e-3),
        ("hopper.x", 5e-3),
        ("hopper.y", 5e-3),
        ("seeder.x", 5e-3),
        ("seeder.y", 5e-3),
        ("tractor.speed", 1e-3),
        ("hopper.speed", 1e-3),
        ("seeder.speed", 1e-3),
        ("seeder.yaw", 1e-4),
        ("drawbar.Fx", f64::INFINITY),
    ] {
        let (d1, d2) = (max_change(v, 0, 1), max_change(v, 1, 2));
        eprintln!(
            "{v}: |2 ms - 1 ms| {d1:.3e}, |1 ms - 0.5 ms| {d2:.3e}, ratio {:.3}",
            d1 / d2
        );
        assert!(
            d2 < tol,
            "{v}: halving the 1 ms step moves it by {d2:.3e} (tolerance {tol:e})"
        );
        assert!(
            (1.6..=2.5).contains(&(d1 / d2)),
            "{v}: the change does not halve with the step (first order): {d1:.3e} then {d2:.3e}"
        );
    }
}
