//! One tire on the ground.
//!
//! - Vertical: linear radial spring and damper in parallel (Taylor, Bashford &
//!   Schrock 2000), no tension: Fz = max(0, k*delta + c*delta_dot).
//! - Rolling radius: r_dyn = R0 - delta/3, ground speed over spin rate at
//!   zero slip; the slip is measured against it, and it is the traction's
//!   lever about the axle (the chassis applies the traction to the body on
//!   the line r_dyn below the hub, so drive power = traction power + slip
//!   loss). The hub sits R0 - delta over the ground (`hub_height`, seed
//!   000's "dynamic radius"), where the side and normal forces act.
//! - Longitudinal: the Brixius (ASAE D497) gross-traction curve
//!   mu(s) = 0.88 (1 - exp(-0.1 Bn)) (1 - exp(-7.5 s)), odd in s, driven by a
//!   slip state with relaxation length sigma_x (Pacejka, *Tire and Vehicle
//!   Dynamics*, ch. 7): sigma_x ds/dt + |vx| s = omega r_dyn - vx. At speed it
//!   settles to the usual slip (omega r - v)/v in a travelled distance sigma_x;
//!   at standstill it is a spring, so a wheel can start from rest and the wheel
//!   spin mode stays slow enough for an explicit step of 1 ms.
//!   A carcass damper d_x acts on the same transient (zero in steady state).
//! - Rolling resistance: f * Fz opposing motion (seed 001's coefficient f
//!   replaces Brixius' motion-resistance ratio, so the soil is one number the
//!   user chooses); the chassis applies it to the body at the hub (the
//!   normal force's offset inside a free-rolling tire).
//! - Lateral: mu_y * Fz * tanh(C * alpha / mu_y) with alpha from a lateral
//!   relaxation state, saturating at mu_y * Fz; the sum of both horizontal
//!   forces is capped by the friction ellipse.

use crate::GRAVITY;
use crate::ground::Ground;
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul};
use wide::{CmpGt, CmpLe, f64x4};

/// Parameters of one tire (doc comment per field, physical defaults of a large
/// agricultural radial, 710/70R42 class).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tire {
    /// Free (unloaded) radius R0, m.
    pub radius: f64,
    /// Section width b, m.
    pub width: f64,
    /// Section height h, m.
    pub section_height: f64,
    /// Radial stiffness k, N/m (measured rolling, not standing).
    pub stiffness: f64,
    /// Radial damping c, N s/m.
    pub damping: f64,
    /// Spin inertia of wheel and tire about the axle, kg m^2.
    pub spin_inertia: f64,
    /// Cornering stiffness per unit load, 1/rad (C_alpha / Fz; 0 for a caster).
    pub cornering_coefficient: f64,
    /// Peak lateral friction coefficient.
    pub lateral_friction: f64,
    /// Longitudinal relaxation length, m.
    pub relaxation_long: f64,
    /// Lateral relaxation length, m.
    pub relaxation_lat: f64,
    /// Damping ratio of the tread transients (longitudinal and lateral).
    pub transient_damping: f64,
}

impl Default for Tire {
    fn default() -> Self {
        Tire {
            radius: 1.03,
            width: 0.71,
            section_height: 0.497,
            stiffness: 700e3,
            damping: 3.0e3,
            spin_inertia: 120.0,
            cornering_coefficient: 5.0,
            lateral_friction: 0.8,
            relaxation_long: 0.5,
            relaxation_lat: 0.6,
            transient_damping: 0.3,
        }
    }
}

impl Tire {
    /// A tire of the given free radius, section width and height (m), with
    /// the other fields at their defaults; chain the setters below.
    pub fn sized(radius: f64, width: f64, section_height: f64) -> Self {
        Tire {
            radius,
            width,
            section_height,
            ..Tire::default()
        }
    }

    /// Radial stiffness (N/m) and damping (N s/m).
    pub fn radial(self, stiffness: f64, damping: f64) -> Self {
        Tire {
            stiffness,
            damping,
            ..self
        }
    }

    /// Spin inertia of wheel and tire, kg m^2.
    pub fn spin(self, spin_inertia: f64) -> Self {
        Tire {
            spin_inertia,
            ..self
        }
    }

    /// A caster: it swivels, so it takes no side force (cornering coefficient 0).
    pub fn caster(self) -> Self {
        Tire {
            cornering_coefficient: 0.0,
            ..self
        }
    }
}

/// Where the tire meets the ground, in the wheel's ground-plane axes.
#[derive(Debug, Clone, Copy, Default)]
pub struct ContactKinematics {
    /// Radial deflection delta (positive = compressed), m.
    pub deflection: f64,
    /// d(delta)/dt, m/s.
    pub deflection_rate: f64,
    /// Velocity of the contact point along the wheel heading, m/s.
    pub vx: f64,
    /// Velocity of the contact point across the wheel heading, m/s.
    pub vy: f64,
    /// Wheel spin rate, rad/s.
    pub omega: f64,
    /// Longitudinal slip state s (dimensionless).
    pub slip_state: f64,
    /// Lateral slip state (tan of the slip angle, dimensionless).
    pub lateral_state: f64,
}

/// Forces of the ground on the tire, and the rates of the slip states.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TireForces {
    /// Traction along the heading from the slip curve (its moment r_dyn x
    /// traction acts on the wheel), N.
    pub traction: f64,
    /// Rolling resistance along the heading (acts on the body at the hub), N.
    pub rolling: f64,
    /// Lateral force, N.
    pub lateral: f64,
    /// Normal force, N.
    pub normal: f64,
    /// Rolling radius R0 - delta/3, m.
    pub r_dyn: f64,
    /// Kinematic traction slip 1 - v / (omega r_dyn), bounded to [-1, 1].
    pub slip: f64,
    pub slip_state_rate: f64,
    pub lateral_state_rate: f64,
}

/// Speed below which rolling resistance fades to zero (keeps it continuous at rest), m/s.
const ROLLING_FADE_SPEED: f64 = 0.05;

impl Tire {
    /// Brixius mobility number Bn at load `w` and deflection `delta`.
    pub fn mobility_number(&self, ground: &Ground, w: f64, delta: f64) -> f64 {
        let d = 2.0 * self.radius;
        let b = self.width;
        (ground.cone_index * b * d / w.max(1.0)) * (1.0 + 5.0 * delta / self.section_height)
            / (1.0 + 3.0 * b / d)
    }

    /// Peak gross traction coefficient 0.88 (1 - exp(-0.1 Bn)).
    pub fn traction_limit(&self, bn: f64) -> f64 {
        0.88 * (1.0 - (-0.1 * bn).exp())
    }

    /// Normal force and dynamic radius for a deflection and its rate.
    pub fn normal_force(&self, delta: f64, delta_rate: f64) -> f64 {
        let f = normal_force(
            Lanes::splat(self.stiffness),
            Lanes::splat(self.damping),
            Lanes::splat(delta),
            Lanes::splat(delta_rate),
        );
        f.to_array()[0]
    }

    /// Contact forces and slip-state rates (builds a [`TireModel`]; a chassis
    /// keeps its four side by side in a [`TireLanes`] instead).
    pub fn forces(&self, ground: &Ground, c: &ContactKinematics) -> TireForces {
        TireModel::new(self, ground).forces(c)
    }
}

/// A tire on a given soil, with the constants of its force laws worked out
/// once (a chassis gathers its four into a [`TireLanes`], whose law runs
/// four times per element step, once per RK4 stage).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TireModel {
    tire: Tire,
    rolling_resistance: f64,
    /// CI b d / (1 + 3 b / d): Bn = this * (1 + 5 delta / h) / W.
    mobility: f64,
    /// 5 / h.
    five_over_h: f64,
    inv_relaxation_long: f64,
    inv_relaxation_lat: f64,
    /// 2 zeta sigma_x sqrt(7.5 I / sigma_x): the carcass damper on the slip
    /// transient is this * sqrt(mu Fz) / r_dyn (2 zeta sqrt(k_long m_spin) sigma_x,
    /// k_long = 7.5 mu Fz / sigma_x, m_spin = I / r_dyn^2).
    long_damping: f64,
    /// 2 zeta sigma_y sqrt(C / (sigma_y g)): the lateral tread damper is this * Fz
    /// (2 zeta sqrt(k_lat m_corner) sigma_y, k_lat = C Fz / sigma_y, m_corner = Fz / g).
    lat_damping: f64,
    /// C / mu_y.
    cornering_over_mu: f64,
    /// mu_y, at least 1e-6.
    mu_y: f64,
}

impl TireModel {
    pub fn new(tire: &Tire, ground: &Ground) -> Self {
        let d = 2.0 * tire.radius;
        let b = tire.width;
        let mu_y = tire.lateral_friction.max(1e-6);
        TireModel {
            tire: tire.clone(),
            rolling_resistance: ground.rolling_resistance,
            mobility: ground.cone_index * b * d / (1.0 + 3.0 * b / d),
            five_over_h: 5.0 / tire.section_height,
            inv_relaxation_long: 1.0 / tire.relaxation_long,
            inv_relaxation_lat: 1.0 / tire.relaxation_lat,
            long_damping: 2.0
                * tire.transient_damping
                * tire.relaxation_long
                * (7.5 * tire.spin_inertia / tire.relaxation_long).sqrt(),
            lat_damping: 2.0
                * tire.transient_damping
                * tire.relaxation_lat
                * (tire.cornering_coefficient / (tire.relaxation_lat * GRAVITY)).sqrt(),
            cornering_over_mu: tire.cornering_coefficient / mu_y,
            mu_y,
        }
    }

    pub fn tire(&self) -> &Tire {
        &self.tire
    }

    /// Contact forces and slip-state rates (the law of [`TireLanes`], in
    /// every lane, one kept).
    pub fn forces(&self, c: &ContactKinematics) -> TireForces {
        let f = TireLanes::new([self; LANES])
            .stage_forces(&ContactLanes::splat(c), &mut ExpMemo::default());
        let lane = |v: Lanes| v.to_array()[0];
        TireForces {
            traction: lane(f.traction),
            rolling: lane(f.rolling),
            lateral: lane(f.lateral),
            normal: lane(f.normal),
            r_dyn: lane(f.r_dyn),
            slip: self.kinematic_slip(c),
            slip_state_rate: lane(f.slip_state_rate),
            lateral_state_rate: lane(f.lateral_state_rate),
        }
    }

    /// The kinematic slip `1 - v / (omega r_dyn)` (an output only: the force
    /// law uses the slip state).
    pub fn kinematic_slip(&self, c: &ContactKinematics) -> f64 {
        kinematic_slip(Lanes::splat(self.tire.radius), &ContactLanes::splat(c)).to_array()[0]
    }
}

/// The four wheels side by side, one lane each: two pairs of f64 in SSE2
/// registers (x86_64's baseline). `wide` is nalgebra's own dependency
/// (through simba), so it costs no new crate; its types are safe.
pub type Lanes = f64x4;

/// How many lanes.
pub const LANES: usize = 4;

/// The inputs of the tire law, lane by lane (see [`ContactKinematics`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLanes {
    pub deflection: Lanes,
    pub deflection_rate: Lanes,
    pub vx: Lanes,
    pub vy: Lanes,
    pub omega: Lanes,
    pub slip_state: Lanes,
    pub lateral_state: Lanes,
}

impl ContactLanes {
    /// One contact in every lane.
    pub fn splat(c: &ContactKinematics) -> Self {
        ContactLanes {
            deflection: Lanes::splat(c.deflection),
            deflection_rate: Lanes::splat(c.deflection_rate),
            vx: Lanes::splat(c.vx),
            vy: Lanes::splat(c.vy),
            omega: Lanes::splat(c.omega),
            slip_state: Lanes::splat(c.slip_state),
            lateral_state: Lanes::splat(c.lateral_state),
        }
    }
}

/// The outputs of the tire law, lane by lane (see [`TireForces`]; no
/// kinematic slip).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceLanes {
    pub traction: Lanes,
    pub rolling: Lanes,
    pub lateral: Lanes,
    pub normal: Lanes,
    pub r_dyn: Lanes,
    pub slip_state_rate: Lanes,
    pub lateral_state_rate: Lanes,
}

/// The constants of four tire models (one per lane), gathered once: the
/// law of every tire, [`TireLanes::stage_forces`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TireLanes {
    radius: [f64; LANES],
    stiffness: [f64; LANES],
    damping: [f64; LANES],
    cornering_coefficient: [f64; LANES],
    rolling_resistance: [f64; LANES],
    mobility: [f64; LANES],
    five_over_h: [f64; LANES],
    inv_relaxation_long: [f64; LANES],
    inv_relaxation_lat: [f64; LANES],
    long_damping: [f64; LANES],
    lat_damping: [f64; LANES],
    cornering_over_mu: [f64; LANES],
    mu_y: [f64; LANES],
}

/// `max(x, c)` as `f64::max` for a constant (never NaN) `c`: SSE2's
/// `maxpd` returns its second operand when the first is NaN.
#[inline(always)]
fn max_const(x: Lanes, c: f64) -> Lanes {
    x.fast_max(Lanes::splat(c))
}

/// -x (`wide`'s negation is 0 - x, which loses the sign of a zero).
#[inline(always)]
pub(crate) fn neg(x: Lanes) -> Lanes {
    Lanes::splat(-0.0) - x
}

/// +-1 with the sign of x (`f64::signum` of a number).
#[inline(always)]
fn signum(x: Lanes) -> Lanes {
    Lanes::ONE.copysign(x)
}

impl TireLanes {
    pub fn new(models: [&TireModel; LANES]) -> Self {
        let field = |f: fn(&TireModel) -> f64| models.map(f);
        TireLanes {
            radius: field(|m| m.tire.radius),
            stiffness: field(|m| m.tire.stiffness),
            damping: field(|m| m.tire.damping),
            cornering_coefficient: field(|m| m.tire.cornering_coefficient),
            rolling_resistance: field(|m| m.rolling_resistance),
            mobility: field(|m| m.mobility),
            five_over_h: field(|m| m.five_over_h),
            inv_relaxation_long: field(|m| m.inv_relaxation_long),
            inv_relaxation_lat: field(|m| m.inv_relaxation_lat),
            long_damping: field(|m| m.long_damping),
            lat_damping: field(|m| m.lat_damping),
            cornering_over_mu: field(|m| m.cornering_over_mu),
            mu_y: field(|m| m.mu_y),
        }
    }

    /// The free radius of each lane's tire, m.
    pub fn radius(&self) -> Lanes {
        Lanes::new(self.radius)
    }

    /// The tire law of every lane: [`TireModel::forces`] without the
    /// kinematic slip. Branch-free in the lanes (the no-contact, caster and
    /// friction-ellipse cases are selects); only the rare arguments beyond
    /// the polynomials' reach call `exp` / `tanh` for their lane. The
    /// exponentials are expanded about the points kept in `memo`, see
    /// [`ExpNear`]; a lane without contact leaves its points as they are.
    #[inline]
    pub fn stage_forces(&self, c: &ContactLanes, memo: &mut ExpMemo) -> ForceLanes {
        let zero = Lanes::ZERO;
        let radius = Lanes::new(self.radius);
        let r_dyn = rolling_radius(radius, c.deflection);
        let speed = c.vx.abs();
        let slip_state_rate =
            (c.omega * r_dyn - c.vx - speed * c.slip_state) * Lanes::new(self.inv_relaxation_long);
        let lateral_state_rate =
            (neg(c.vy) - speed * c.lateral_state) * Lanes::new(self.inv_relaxation_lat);
        let normal = normal_force(
            Lanes::new(self.stiffness),
            Lanes::new(self.damping),
            c.deflection,
            c.deflection_rate,
        );
        // (never NaN: max(NaN, 0) is 0)
        let contact = normal.cmp_gt(zero);
        let bn = Lanes::new(self.mobility) * (Lanes::new(self.five_over_h) * c.deflection + 1.0)
            / max_const(normal, 1.0);
        // 0.88 (1 - exp(-0.1 Bn)), as traction_limit
        let mu = (Lanes::ONE - memo.limit.exp(bn * -0.1, contact)) * 0.88;
        // Brixius slip is relative to the rim speed: s_b = s / (1 + s).
        let s = c.slip_state;
        let s_b = s.abs() / (s.abs() + 1.0);
        let slip_exp = memo.slip.exp(s_b * -7.5, contact);
        // Carcass damping of the transient, scaled to the spin inertia; zero
        // once the slip state is steady.
        let traction = signum(s) * mu * (Lanes::ONE - slip_exp) * normal
            + Lanes::new(self.long_damping) * (mu * normal).sqrt() / r_dyn * slip_state_rate;
        let side = tanh_lanes(
            Lanes::new(self.cornering_over_mu) * c.lateral_state,
            TANH_POLYNOMIAL_REACH,
        );
        // lateral tread damping, scaled to the load carried by this wheel;
        // none on a caster
        let lateral = Lanes::new(self.cornering_coefficient).cmp_gt(zero).blend(
            Lanes::new(self.mu_y) * side * normal
                + Lanes::new(self.lat_damping) * normal * lateral_state_rate,
            zero,
        );
        // Friction ellipse on the horizontal force.
        let limit = mu.fast_max(Lanes::new(self.mu_y)) * normal;
        let total_sq = traction * traction + lateral * lateral;
        let over = total_sq.cmp_gt(limit * limit);
        // Mostly no tire is at its limit: then no square root and division
        // (a long wait at the end of the law), and a scale of 1 changes no bit.
        let scale = if over.any() {
            over.blend(limit / total_sq.sqrt(), Lanes::ONE)
        } else {
            Lanes::ONE
        };
        // tanh is exactly +-1 in f64 beyond |x| = 19.1: no call at working
        // speeds (and the library's below, no polynomial: reach 0)
        let fade = tanh_lanes(c.vx * (1.0 / ROLLING_FADE_SPEED), 0.0);
        let rolling = neg(Lanes::new(self.rolling_resistance)) * normal * fade;
        ForceLanes {
            traction: contact.blend(traction * scale, zero),
            rolling: contact.blend(rolling, zero),
            lateral: contact.blend(lateral * scale, zero),
            normal: contact.blend(normal, zero),
            r_dyn: contact.blend(r_dyn, radius),
            slip_state_rate,
            lateral_state_rate,
        }
    }
}

/// Rolling radius R0 - delta/3 (R0 without contact), m.
#[inline(always)]
fn rolling_radius(radius: Lanes, deflection: Lanes) -> Lanes {
    radius - max_const(deflection, 0.0) * (1.0 / 3.0)
}

/// The radial spring and damper, never pulling, N.
#[inline(always)]
fn normal_force(stiffness: Lanes, damping: Lanes, delta: Lanes, delta_rate: Lanes) -> Lanes {
    delta.cmp_le(Lanes::ZERO).blend(
        Lanes::ZERO,
        max_const(stiffness * delta + damping * delta_rate, 0.0),
    )
}

/// The kinematic slip `1 - v / (omega r_dyn)`, bounded to [-1, 1], of
/// tires of free radius `radius` (an output only: the force law uses the
/// slip state); 0 below a rim and ground speed of 1 mm/s.
#[inline]
pub fn kinematic_slip(radius: Lanes, c: &ContactLanes) -> Lanes {
    let rim_speed = c.omega * rolling_radius(radius, c.deflection);
    let slip_reference = rim_speed.abs().fast_max(c.vx.abs());
    let slip = ((rim_speed - c.vx) / slip_reference)
        .fast_max(Lanes::splat(-1.0))
        .fast_min(Lanes::ONE);
    slip_reference
        .cmp_gt(Lanes::splat(1e-3))
        .blend(slip, Lanes::ZERO)
}

/// `exp` near a point where it is known, one point per lane. From one RK4
/// stage to the next and from one step to the next, the arguments of the
/// tire law's exponentials move little (the load and the slip state change
/// by well under 1e-3 of their range in 1 ms at work), so `exp(x0 + d)` is
/// taken as `exp(x0) (1 + d + d^2/2 + ... + d^8/8!)` about the last point
/// where `exp` itself was evaluated: for |d| <= 0.03 the truncation
/// d^9/9! < 6e-20 is far below the rounding of `exp`. Farther away it calls
/// `exp` for that lane and keeps the new point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExpNear {
    x: [f64; LANES],
    /// exp(x)
    value: [f64; LANES],
}

impl Default for ExpNear {
    fn default() -> Self {
        ExpNear {
            x: [0.0; LANES],
            value: [1.0; LANES],
        }
    }
}

impl ExpNear {
    /// Largest |d| the polynomial is used for.
    const REACH: f64 = 0.03;

    /// exp(x) in each lane where `active` (a mask), from the kept point or
    /// evaluated (and then kept); the other lanes return their kept value
    /// and keep their point.
    #[inline(always)]
    pub fn exp(&mut self, x: Lanes, active: Lanes) -> Lanes {
        let (x0, value) = (Lanes::new(self.x), Lanes::new(self.value));
        let x = active.blend(x, x0);
        let d = x - x0;
        // Estrin's scheme: the powers and the pairs of terms side by side,
        // about 18 cycles of latency against Horner's 48
        let (d2, d4) = (d * d, d * d * (d * d));
        let low = (d + 1.0) + d2 * (d * (1.0 / 6.0) + 0.5);
        let high = (d * (1.0 / 120.0) + 1.0 / 24.0) + d2 * (d * (1.0 / 5040.0) + 1.0 / 720.0);
        let out = value * (low + d4 * (high + d4 * (1.0 / 40320.0)));
        // (false for NaN)
        let near = d.abs().cmp_le(Lanes::splat(Self::REACH));
        if near.all() {
            return out;
        }
        let (near, x, mut out) = (near.to_array(), x.to_array(), out.to_array());
        for i in 0..LANES {
            if near[i] == 0.0 {
                out[i] = x[i].exp();
                (self.x[i], self.value[i]) = (x[i], out[i]);
            }
        }
        Lanes::new(out)
    }
}

/// The exponentials of the tire laws of four lanes, about the points last
/// evaluated.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ExpMemo {
    /// exp(-0.1 Bn) of the traction limit.
    limit: ExpNear,
    /// exp(-7.5 s_b) of the slip curve.
    slip: ExpNear,
}

/// Largest |x| [`tanh`] takes its polynomial for.
const TANH_POLYNOMIAL_REACH: f64 = 0.02;

/// `tanh(x)`; for |x| <= 0.02 (slip angles up to 3 mrad on the default
/// tire: straight running) its Taylor polynomial
/// `x (1 - x^2/3 + 2x^4/15 - 17x^6/315 + 62x^8/2835)`, whose truncation
/// (1382/155925 x^11) is below 1e-19 of the value, under the rounding of
/// `tanh` itself, at a fifth of its cost (below |x| = 1e-9 the polynomial
/// is x itself: the next term, x^3/3, is under 4e-19 of it); beyond
/// |x| = 19.1 it is +-1, as the library's is exactly in f64
/// (1 - tanh(19.1) = 5e-17 is under half a unit in the last place).
#[inline]
pub fn tanh(x: f64) -> f64 {
    // the choices of `tanh_lanes`, for one number (the seeder's soil forces)
    let a = x.abs();
    if a <= TANH_POLYNOMIAL_REACH {
        tanh_polynomial(x)
    } else if a > 19.1 {
        x.signum()
    } else {
        x.tanh()
    }
}

/// The Taylor polynomial of [`tanh`] (Estrin's scheme, as in
/// `ExpNear::exp`), for a number or lanes.
#[inline(always)]
fn tanh_polynomial<T>(x: T) -> T
where
    T: Copy + Mul<Output = T> + Add<Output = T> + Mul<f64, Output = T> + Add<f64, Output = T>,
{
    let (t, t2) = (x * x, x * x * (x * x));
    let low = t * (-1.0 / 3.0) + 1.0;
    let high = t * (-17.0 / 315.0) + 2.0 / 15.0;
    x * (low + t2 * (high + t2 * (62.0 / 2835.0)))
}

/// [`tanh`] lane by lane, with the polynomial up to |x| <= `reach` (at
/// most 0.02); the library's `tanh` only for the lanes between that and 19.1.
#[inline(always)]
pub fn tanh_lanes(x: Lanes, reach: f64) -> Lanes {
    // With no reach the polynomial serves only x = +-0, where it is x
    // itself: not worked out (the rolling fade's, at every stage)
    let polynomial = if reach > 0.0 { tanh_polynomial(x) } else { x };
    let a = x.abs();
    let saturated = a.cmp_gt(Lanes::splat(19.1));
    let out = saturated.blend(signum(x), polynomial);
    // (a NaN stays NaN from the polynomial)
    let library = a.cmp_gt(Lanes::splat(reach)) & !saturated;
    if library.none() {
        return out;
    }
    let (library, x, mut out) = (library.to_array(), x.to_array(), out.to_array());
    for i in 0..LANES {
        if library[i] != 0.0 {
            out[i] = x[i].tanh();
        }
    }
    Lanes::new(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn contact(deflection: f64) -> ContactKinematics {
        ContactKinematics {
            deflection,
            ..ContactKinematics::default()
        }
    }

    #[test]
    fn normal_force_is_stiffness_times_deflection_and_never_pulls() {
        let t = Tire::default();
        let f = t.forces(&Ground::default(), &contact(0.07));
        assert_relative_eq!(f.normal, 700e3 * 0.07, max_relative = 1e-12);
        assert_relative_eq!(f.r_dyn, 1.03 - 0.07 / 3.0, max_relative = 1e-12);
        // lifting off fast: the damper would pull, the tire does not
        assert_eq!(t.normal_force(0.01, -10.0), 0.0);
        assert_eq!(t.forces(&Ground::default(), &contact(-0.01)).normal, 0.0);
    }

    #[test]
    fn steady_traction_matches_hand_computed_brixius() {
        // Hand computation: CI = 1 MPa, b = 0.71, d = 2.06, W = 49 kN, delta = 0.07, h = 0.497
        // Bn = (1e6*0.71*2.06/49000)*(1+5*0.07/0.497)/(1+3*0.71/2.06) = 29.849*1.70423/2.03398 = 25.010
        // mu = 0.88*(1-exp(-2.5010)) = 0.80785; s = 0.10 -> s_b = 0.090909
        // F = 0.80785*(1-exp(-0.681818))*49000 = 0.80785*0.49430*49000 = 19567 N
        let t = Tire::default();
        let g = Ground::default();
        let delta = 0.07;
        let bn = t.mobility_number(&g, 49_000.0, delta);
        assert_relative_eq!(bn, 25.010, max_relative = 1e-4);
        let r = t.radius - delta / 3.0;
        let v = 2.8;
        // steady state: slip state equals (omega r - v)/v, so the transient terms vanish
        let c = ContactKinematics {
            deflection: delta,
            vx: v,
            omega: v * 1.1 / r,
            slip_state: 0.1,
            ..ContactKinematics::default()
        };
        let f = t.forces(&g, &c);
        assert_relative_eq!(f.normal, 49_000.0, max_relative = 1e-12);
        assert!(f.slip_state_rate.abs() < 1e-9);
        assert_relative_eq!(f.traction, 19567.0, max_relative = 1e-3);
        // rolling resistance f*Fz against the motion
        assert_relative_eq!(f.rolling, -0.10 * 49_000.0, max_relative = 1e-9);
        // kinematic slip 1 - v/(omega r) = 1 - 1/1.1
        assert_relative_eq!(f.slip, 1.0 - 1.0 / 1.1, max_relative = 1e-9);
    }

    #[test]
    fn lateral_force_is_linear_then_saturates() {
        let t = Tire::default();
        let g = Ground::default();
        let small = ContactKinematics {
            deflection: 0.07,
            vx: 3.0,
            omega: 3.0 / (1.03 - 0.07 / 3.0), // rolling freely
            vy: -0.006,
            lateral_state: 0.002,
            ..ContactKinematics::default()
        };
        let f = t.forces(&g, &small);
        // steady (rate zero): Fy = C * alpha * Fz for small alpha; tanh(x)/x = 1 - x^2/3
        // with x = C alpha / mu_y = 0.0125 leaves 5e-5 of nonlinearity
        assert!(f.lateral_state_rate.abs() < 1e-12);
        assert_relative_eq!(f.lateral, 5.0 * 0.002 * f.normal, max_relative = 1e-4);
        let big = ContactKinematics {
            lateral_state: 2.0,
            vy: -6.0,
            ..small
        };
        let f = t.forces(&g, &big);
        assert!(f.lateral <= 0.8 * f.normal + 1e-9 && f.lateral > 0.79 * f.normal);
    }

    #[test]
    fn exp_near_a_known_point_matches_exp_to_rounding() {
        // the polynomial within REACH (0.03) of the kept point, exp itself
        // beyond, which moves the point; both to a few units in the last
        // place (1e-15 relative); each lane on its own, an inactive lane
        // returns its kept value and keeps its point
        let x0 = [-2.5, -0.7, -6.0, -0.02];
        let mut near = ExpNear::default();
        let all = Lanes::ZERO.cmp_le(Lanes::ZERO);
        assert_eq!(near.exp(Lanes::new(x0), all).to_array(), x0.map(f64::exp));
        for d in [
            1e-3, -1e-3, 3e-4, -1e-7, 0.0, 0.01, 0.03, -0.03, -0.029, 0.5, 0.52, -0.5,
        ] {
            let x = x0.map(|x0| x0 + d);
            let got = near.exp(Lanes::new(x), all).to_array();
            for i in 0..LANES {
                let want = x[i].exp();
                assert!(
                    ((got[i] - want) / want).abs() < 1e-15,
                    "exp({}) = {want} from {}: {}",
                    x[i],
                    x0[i],
                    got[i]
                );
            }
        }
        // the last far call kept its point: exact there
        assert_eq!(near.x, x0.map(|x0| x0 - 0.5));
        assert_eq!(near.value, near.x.map(f64::exp));
        // the far point of one lane moves that lane's only
        let kept = near;
        let second = Lanes::new([0.0, 1.0, 0.0, 0.0]).cmp_gt(Lanes::ZERO);
        let got = near.exp(Lanes::splat(10.0), second).to_array();
        assert_eq!(got[0], kept.value[0]);
        assert_eq!(got[1], 10.0f64.exp());
        assert_eq!((near.x[0], near.x[1]), (kept.x[0], 10.0));
    }

    #[test]
    fn tanh_matches_the_library_to_rounding() {
        // the polynomial up to |x| = 0.02 and the library beyond: within 2
        // units in the last place (4.4e-16 relative) of f64::tanh, odd
        for i in -300..=300 {
            let x = i as f64 * 1e-4 + 1e-9;
            let (got, want) = (tanh(x), x.tanh());
            assert!(
                ((got - want) / want).abs() <= 4.5e-16,
                "tanh({x}) = {want}: {got}"
            );
            assert_eq!(tanh(-x), -got);
        }
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(1e-300), 1e-300);
        // +-1 beyond 19.1, exactly as the library (and continuous there)
        for x in [19.1, 19.100001, 20.0, 25.0, 1e3, f64::INFINITY] {
            assert_eq!(tanh(x), x.tanh(), "tanh({x})");
            assert_eq!(tanh(-x), (-x).tanh(), "tanh(-{x})");
        }
    }

    #[test]
    fn caster_has_no_side_force() {
        let t = Tire {
            cornering_coefficient: 0.0,
            ..Tire::default()
        };
        let c = ContactKinematics {
            deflection: 0.05,
            vx: 2.0,
            vy: 0.5,
            lateral_state: -0.2,
            ..ContactKinematics::default()
        };
        assert_eq!(t.forces(&Ground::default(), &c).lateral, 0.0);
    }

    #[test]
    fn each_lane_is_its_own_tire() {
        // Four different tires in four different states side by side: each
        // lane's forces, rates and kept exponential points equal those of
        // that tire alone in every lane, to the bit (the law has no
        // arithmetic across lanes). The cases: driven at work, lifted off
        // (no contact: its points stay), a caster sliding sideways, and
        // wheel spin far beyond the friction ellipse (scaled back).
        let g = Ground::default();
        let tires = [
            Tire::default(),
            Tire::sized(0.8, 0.5, 0.4),
            Tire::sized(0.4, 0.2, 0.15).caster(),
            Tire::default().radial(400e3, 2e3),
        ];
        let contacts = [
            ContactKinematics {
                deflection: 0.07,
                deflection_rate: 0.001,
                vx: 2.8,
                vy: -0.1,
                omega: 3.0,
                slip_state: 0.1,
                lateral_state: 0.035,
            },
            ContactKinematics {
                deflection: -0.02,
                vx: 2.0,
                omega: 2.5,
                slip_state: 0.05,
                lateral_state: 0.01,
                ..ContactKinematics::default()
            },
            ContactKinematics {
                deflection: 0.01,
                vx: 1.0,
                vy: 0.4,
                omega: 2.6,
                lateral_state: -0.3,
                ..ContactKinematics::default()
            },
            ContactKinematics {
                deflection: 0.05,
                deflection_rate: -0.02,
                vx: 0.3,
                vy: 0.2,
                omega: 12.0,
                slip_state: 2.5,
                lateral_state: 0.4,
            },
        ];
        let models = tires.each_ref().map(|t| TireModel::new(t, &g));
        let lane = |v: [f64; LANES], i: usize| v[i];
        let side_by_side = ContactLanes {
            deflection: Lanes::new(contacts.map(|c| c.deflection)),
            deflection_rate: Lanes::new(contacts.map(|c| c.deflection_rate)),
            vx: Lanes::new(contacts.map(|c| c.vx)),
            vy: Lanes::new(contacts.map(|c| c.vy)),
            omega: Lanes::new(contacts.map(|c| c.omega)),
            slip_state: Lanes::new(contacts.map(|c| c.slip_state)),
            lateral_state: Lanes::new(contacts.map(|c| c.lateral_state)),
        };
        // twice: once from the default points, once from the kept ones
        let mut memo = ExpMemo::default();
        let mut alone_memo = [ExpMemo::default(); LANES];
        for _ in 0..2 {
            let f = TireLanes::new(models.each_ref()).stage_forces(&side_by_side, &mut memo);
            for i in 0..LANES {
                let a = TireLanes::new([&models[i]; LANES])
                    .stage_forces(&ContactLanes::splat(&contacts[i]), &mut alone_memo[i]);
                for (got, want) in [
                    (f.traction, a.traction),
                    (f.rolling, a.rolling),
                    (f.lateral, a.lateral),
                    (f.normal, a.normal),
                    (f.r_dyn, a.r_dyn),
                    (f.slip_state_rate, a.slip_state_rate),
                    (f.lateral_state_rate, a.lateral_state_rate),
                ] {
                    assert_eq!(
                        lane(got.to_array(), i),
                        lane(want.to_array(), 0),
                        "lane {i}"
                    );
                }
                for (got, want) in [
                    (memo.limit, alone_memo[i].limit),
                    (memo.slip, alone_memo[i].slip),
                ] {
                    assert_eq!((got.x[i], got.value[i]), (want.x[0], want.value[0]));
                }
            }
        }
        let f = TireLanes::new(models.each_ref()).stage_forces(&side_by_side, &mut memo);
        let (normal, lateral) = (f.normal.to_array(), f.lateral.to_array());
        // lifted off: no force, free radius, its points where they were
        assert_eq!((normal[1], lateral[1]), (0.0, 0.0));
        assert_eq!(f.r_dyn.to_array()[1], 0.8);
        assert_eq!((memo.limit.x[1], memo.slip.x[1]), (0.0, 0.0));
        // the caster takes no side force; the spinning and sliding wheel
        // (unbounded about 1.1 Fz) is held on the ellipse, max(mu, mu_y) Fz:
        // between mu_y = 0.8 and the Brixius ceiling 0.88, to rounding
        assert_eq!(lateral[2], 0.0);
        let total = f.traction.to_array()[3].hypot(lateral[3]) / normal[3];
        assert!((0.8 - 1e-12..=0.88).contains(&total), "{total}");
    }
}
