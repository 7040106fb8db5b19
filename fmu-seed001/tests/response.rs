//! Seed 001's transfer function against truths that do not come from the
//! model's own output: the paper's determinant form, a limit derived by
//! hand, the structure of its input gain, and the numbers the paper reports.

use fmu_seed001::linear::LinearModel;
use fmu_seed001::params::PaperParams;
use fmu_seed001::response::{afr, omega_unity, pfr_deg, transfer, transfer_by_determinants};

fn model(f: impl FnOnce(&mut PaperParams)) -> LinearModel {
    let mut p = PaperParams::default();
    f(&mut p);
    LinearModel::new(&p)
}

fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..=n).map(move |i| lo + (hi - lo) * i as f64 / n as f64)
}

#[test]
fn the_solution_is_the_papers_ratio_of_determinants() {
    // eq. (18)-(20): W = D_alpha / D. Both are exact in exact arithmetic;
    // 1e-9 allows for rounding in two 5x5 determinants.
    for arm in [false, true] {
        let m = model(|p| {
            if arm {
                (p.m3, p.J3, p.a3, p.l3) = (300.0, 80.0, 0.6, 1.2);
            }
        });
        for w in grid(0.05, 0.8, 15) {
            let (a, b) = (
                transfer(&m, w).unwrap(),
                transfer_by_determinants(&m, w).unwrap(),
            );
            assert!((a - b).abs() <= 1e-9 * a.abs(), "w {w}: {a} vs {b}");
        }
    }
}

#[test]
fn low_frequency_is_a_double_integrator_with_the_hand_derived_gain() {
    // With no velocity terms and two force-free motions of the unit
    // (sliding sideways; turning the aligned unit as one), the steady part
    // of the response to a slow alpha is Q = (c1 e_y + c2 e_rot) / w^2.
    // Projecting M Q'' = b alpha on the left null vectors of K, (l1 - a1, 1,
    // 0, 0, 0) (the moment about the hitch O2) and e_beta4 (the drill's
    // moment about O4), gives by hand, for m3 = l3 = 0,
    //   w^2 W -> -F'rf1 / (J1/d1 + m1 J4/(m4 a4) + m1 (d1 + l2 + a4)),
    // d1 = l1 - a1: the distributor's m2, J2 and a2 do not appear.
    // At w = 1e-3 rad/s the rest of W is O(w^2 / wn^2) ~ 1e-6 of it.
    let p = PaperParams::default();
    let d1 = p.l1 - p.a1;
    let limit =
        -p.f * p.G1f / (p.J1 / d1 + p.m1 * p.J4 / (p.m4 * p.a4) + p.m1 * (d1 + p.l2 + p.a4));
    let w = 1e-3;
    let got = transfer(&LinearModel::new(&p), w).unwrap() * w * w;
    assert!((got / limit - 1.0).abs() < 1e-5, "{got} vs {limit}");
    // and the distributor's inertia indeed drops out of the limit
    let other = model(|p| (p.m2, p.J2, p.a2) = (4000.0, 9000.0, 1.15));
    let got_other = transfer(&other, w).unwrap() * w * w;
    assert!((got_other / limit - 1.0).abs() < 1e-5, "{got_other}");
    // AFR w^2 tends to the constant: at 0.01 rad/s already within 1e-4
    let m = LinearModel::new(&p);
    let near = afr(&m, 0.01).unwrap() * 1e-4;
    assert!((near / limit.abs() - 1.0).abs() < 1e-4, "{near}");
}

#[test]
fn phase_is_minus_180_degrees_over_the_papers_range() {
    // The system matrix K - w^2 M is real (no velocity terms), so W is real;
    // below the first natural frequency's anti-resonance it is negative.
    for f in [0.10, 0.12, 0.14, 0.16] {
        let m = model(|p| p.f = f);
        for w in grid(0.02, 0.6, 58) {
            assert_eq!(pfr_deg(transfer(&m, w).unwrap()), -180.0, "f {f}, w {w}");
        }
    }
}

#[test]
fn afr_is_proportional_to_the_input_gain() {
    // f enters the input gain K = F'rf1 = f G1f and the stiffnesses. The
    // input gain alone scales W exactly (it is a factor of D_alpha):
    // doubling the front axle load doubles AFR to rounding.
    let base = PaperParams::default();
    let double = PaperParams {
        G1f: 2.0 * base.G1f,
        ..base
    };
    let (m1, m2) = (LinearModel::new(&base), LinearModel::new(&double));
    for w in grid(0.05, 0.8, 15) {
        let r = afr(&m2, w).unwrap() / afr(&m1, w).unwrap();
        assert!((r - 2.0).abs() < 1e-9, "w {w}: {r}");
    }
    // The stiffnesses drop out at low frequency (previous test), so AFR
    // goes as f there: from f = 0.10 to 0.16 the ratio tends to 1.6. At 0.2
    // rad/s the stiffness terms still matter by O(w^2 / wn^2) (wn ~ 1.1 rad/s
    // and it rises with f): within 1 % of 1.6 at 0.2 rad/s, 1e-4 at 0.01.
    let at = |w: f64, f: f64| afr(&model(|p| p.f = f), w).unwrap();
    let r02 = at(0.2, 0.16) / at(0.2, 0.10);
    assert!((r02 / 1.6 - 1.0).abs() < 0.01, "ratio at 0.2 rad/s: {r02}");
    let r001 = at(0.01, 0.16) / at(0.01, 0.10);
    assert!(
        (r001 / 1.6 - 1.0).abs() < 1e-4,
        "ratio at 0.01 rad/s: {r001}"
    );
}

/// The paper's reported behaviour (seed 001, Fig. 2-4 and its text).
#[test]
fn the_papers_figures_3_and_4_within_15_percent() {
    let within = |got: f64, paper: f64, what: &str| {
        let d = got / paper - 1.0;
        assert!(d.abs() <= 0.15, "{what}: {got} vs paper {paper} ({d:+.3})");
    };
    let m10 = model(|p| p.f = 0.10);
    let m16 = model(|p| p.f = 0.16);
    within(afr(&m10, 0.2).unwrap(), 1.1, "AFR(0.2) at f = 0.10");
    within(afr(&m16, 0.2).unwrap(), 1.7, "AFR(0.2) at f = 0.16");
    within(
        omega_unity(&m10, 0.05, 0.6, 1000).unwrap(),
        0.210,
        "w0 at f = 0.10",
    );
    within(
        omega_unity(&m16, 0.05, 0.6, 1000).unwrap(),
        0.295,
        "w0 at f = 0.16",
    );
    // AFR < 1 beyond 0.3 s^-1 (the paper's figures end near 0.5-0.6 s^-1)
    for f in [0.10, 0.12, 0.14, 0.16] {
        let m = model(|p| p.f = f);
        for w in grid(0.3, 0.6, 30) {
            assert!(afr(&m, w).unwrap() < 1.0, "f {f}, w {w}");
        }
    }
    let w0: Vec<f64> = [0.10, 0.12, 0.14, 0.16]
        .iter()
        .map(|&f| omega_unity(&model(|p| p.f = f), 0.05, 0.6, 1000).unwrap())
        .collect();
    assert!(w0.windows(2).all(|w| w[1] > w[0]), "{w0:?}");
}

#[test]
fn a_longer_hitch_frame_brings_afr_towards_1_along_a_curve() {
    // Fig. 6 / Fig. 7 graph 2: AFR at 0.2 s^-1 against l2 is curvilinear and
    // greater l2 brings it closer to 1; the near-ideal range spans about
    // 0.23-0.26 s^-1 (the w0 of the three l2). At the study's f = 0.14.
    let at = |l2: f64| model(|p| (p.f, p.l2) = (0.14, l2));
    let afr02: Vec<f64> = [2.15, 3.15, 4.15]
        .iter()
        .map(|&l| afr(&at(l), 0.2).unwrap())
        .collect();
    assert!(afr02[0] > afr02[1] && afr02[1] > afr02[2], "{afr02:?}");
    assert!(
        (afr02[0] - 1.0).abs() > (afr02[1] - 1.0).abs()
            && (afr02[1] - 1.0).abs() > (afr02[2] - 1.0).abs()
    );
    // curvilinear: the first metre lowers AFR more than the second (convex)
    let convexity = afr02[0] - 2.0 * afr02[1] + afr02[2];
    assert!(convexity > 1e-3, "{afr02:?}");
    let w0: Vec<f64> = [2.15, 3.15, 4.15]
        .iter()
        .map(|&l| omega_unity(&at(l), 0.05, 0.6, 1000).unwrap())
        .collect();
    let (lo, hi) = (w0[2], w0[0]);
    assert!(
        (lo / 0.23 - 1.0).abs() < 0.15 && (hi / 0.26 - 1.0).abs() < 0.15,
        "{w0:?}"
    );
}

#[test]
fn natural_frequencies_are_real_and_two() {
    // A conservative system with two force-free motions: of five
    // coordinates (four in the study case) two oscillate.
    let f = LinearModel::new(&PaperParams::default())
        .natural_frequencies()
        .unwrap();
    assert_eq!(f.len(), 2, "{f:?}");
    assert!(
        f[0] > 0.6,
        "{f:?}: the paper's range (< 0.6 rad/s) is below them"
    );
}
