//! The paper's air cart: the hopper on one axle (two wheels) towed between
//! the tractor and the drill (layouts/tractor-hopper-seeder-single-axle.xml),
//! checked at rest against rigid-body statics.

mod fmus;

use fmus::{Record, run_with};
use master::layout::Shape;

const G: f64 = 9.81;

#[test]
fn single_axle_cart_at_rest_carries_its_weight_on_its_axle_and_the_drawbar() {
    let mut layout = fmus::load_layout("layouts/tractor-hopper-seeder-single-axle.xml");
    // at rest: no speed command, openers up. Placement puts the whole cart
    // on its axle, level; the drawbar takes up the tongue load at once, and
    // the unit then rocks fore and aft on its free-rolling wheels for a
    // while (the vertical loads swing by +-3 % in the first seconds, +-0.1 %
    // after 10 s): the balances are taken on the means over 10-20 s
    layout.run.stop = 20.0;
    for s in &mut layout.signals {
        s.shape = Shape::Constant { value: 0.0 };
    }
    let extra = "hopper.D_hf.* hopper.D_hr.* hopper.wheel[*].* tractor.wheel[*].Fz";
    layout
        .run
        .record
        .patterns
        .get_or_insert_with(Vec::new)
        .extend(extra.split(' ').map(String::from));
    let (resolved, slaves) = fmus::instantiate(&layout).unwrap_or_else(|e| panic!("{e}"));
    let param = |element: &str, name: &str| -> f64 {
        let e = resolved
            .elements
            .iter()
            .find(|e| e.name == element)
            .unwrap();
        e.params
            .iter()
            .find(|(_, _, n)| n == name)
            .map(|(_, v, _)| match v {
                master::resolved::Value::Real(x) => *x,
                other => panic!("{element}.{name} = {other:?}"),
            })
            .or_else(|| {
                e.md.model_variables
                    .variables
                    .iter()
                    .find(|v| v.name == name)
                    .and_then(|v| v.start_value())
            })
            .unwrap_or_else(|| panic!("no parameter {element}.{name}"))
    };
    let empty = param("hopper", "mass");
    let product = param("hopper", "product_mass0");
    let mass = empty + product;
    let x_com = param("hopper", "tank.x") * product / mass;
    let x_axle = param("hopper", "axle_r.x");
    let x_front = param("hopper", "D_hf.px");
    let x_rear = param("hopper", "D_hr.px");
    let m_tractor = param("tractor", "mass");
    let (rec, _) = run_with::<Record>(resolved, slaves, "single-axle cart at rest");

    let (t0, t1) = (10.0, 20.0);
    let mean = |c: &str| rec.mean(c, t0, t1);
    // nearly settled: the tongue load moves by less than 1 % of m g
    assert!(rec.spread("drawbar.Fz", t0, t1) < 1e-2 * mass * G);
    let wheels = mean("hopper.wheel[3].Fz") + mean("hopper.wheel[4].Fz");
    let front_gone = mean("hopper.wheel[1].Fz").abs() + mean("hopper.wheel[2].Fz").abs();
    // forces on the cart: the tongue's (minus the force on the tractor's
    // drawbar), the drill's hitch (the force on the cart's D_hr)
    let tongue = (-mean("drawbar.Fx"), -mean("drawbar.Fz"));
    let rear = (mean("cart_hitch.Fx"), mean("cart_hitch.Fz"));
    // moments about the axle (the hubs' mean), world x-z, from the model's
    // own recorded positions (so the cart's pitch is in the lever arms):
    // weight at the centre of mass, the hinges at their ports, the tires'
    // longitudinal force on the line r_dyn below the hubs
    let hub = (
        0.5 * (mean("hopper.wheel[3].x") + mean("hopper.wheel[4].x")),
        0.5 * (mean("hopper.wheel[3].z") + mean("hopper.wheel[4].z")),
    );
    let at = |p: &str| {
        (
            mean(&format!("{p}.x")) - hub.0,
            mean(&format!("{p}.z")) - hub.1,
        )
    };
    let (com, front, back) = (at("hopper"), at("hopper.D_hf"), at("hopper.D_hr"));
    let tires_fx: f64 = (3..=4)
        .map(|i| {
            -mean(&format!("hopper.wheel[{i}].r_dyn")) * mean(&format!("hopper.wheel[{i}].Fx"))
        })
        .sum();
    // r_z F_x - r_x F_z summed to zero, solved for the tongue's F_z
    let others =
        com.0 * mass * G + back.1 * rear.0 - back.0 * rear.1 + tires_fx + front.1 * tongue.0;
    let tongue_statics = others / front.0;
    let tractor_tires: f64 = (1..=4)
        .map(|i| mean(&format!("tractor.wheel[{i}].Fz")))
        .sum();
    println!(
        "single-axle cart at rest: m g = {:.1} kN; axle {:.1} kN + tongue {:.2} kN (statics {:.2} kN, {:.1} % of m g) + drill hitch {:.2} kN; hinge Fx {:.0} / {:.0} N; front wheels {front_gone} N; tractor tires {:.1} kN = m g {:.1} kN + tongue",
        mass * G / 1e3,
        wheels / 1e3,
        tongue.1 / 1e3,
        tongue_statics / 1e3,
        100.0 * tongue.1 / (mass * G),
        rear.1 / 1e3,
        tongue.0,
        rear.0,
        tractor_tires / 1e3,
        m_tractor * G / 1e3
    );
    // the level-cart estimate from the parameters alone, for the docs
    let level = (mass * G * (x_com - x_axle) - rear.1 * (x_rear - x_axle)) / (x_front - x_axle);
    println!(
        "  (level cart, lever arms from the parameters: tongue {:.2} kN)",
        level / 1e3
    );
    assert_eq!(front_gone, 0.0, "the front axle is absent");
    // sum of Fz = m g (1e-3: what is left of the rocking in the means)
    assert!(((wheels + tongue.1 + rear.1) / (mass * G) - 1.0).abs() < 1e-3);
    // the tongue load from the moments about the axle; 1 %: the rocking's
    // remainder in the means, ~0.1 % of m g, is ~1 % of the tongue load
    assert!(
        (tongue.1 / tongue_statics - 1.0).abs() < 0.01,
        "tongue {} N vs statics {tongue_statics} N",
        tongue.1
    );
    // the drawbar's load lands on the tractor's tires (0.2 %: as above)
    assert!(((tractor_tires - tongue.1) / (m_tractor * G) - 1.0).abs() < 2e-3);
}
