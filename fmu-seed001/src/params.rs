//! The paper model's parameters, named after seed 001's symbols.
//!
//! One table ([`PARAMETERS`]) gives each parameter its name, default, unit,
//! bounds and meaning; the FMU declares its variables from it and
//! [`PaperParams`] reads them back by the same names, so the two cannot
//! disagree. The paper gives no masses, inertias or most lengths; the
//! defaults are estimates [E] for the machines it describes (a traction
//! class 1.4 wheeled tractor, a trailed fertiliser distributor and a 3.6 m
//! grain drill of that class), with their reasoning in docs/seed001.md.
//! Only l1 - a1 (tractor centre of mass to its hitch) enters the
//! coefficients; a1 is also the lever of the steered axle when
//! `steer_at_axle` is set.

use mechanics::GRAVITY;

/// Generates [`PaperParams`] (one `f64` field per parameter), its
/// `Default`, and [`PARAMETERS`] from one list.
macro_rules! paper_params {
    ($( $(#[doc = $doc:literal])* $field:ident : $default:expr, $unit:literal, [$min:expr, $max:expr]; )*) => {
        /// Parameters of seed 001's linear plane-parallel model (SI units).
        #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
        #[allow(non_snake_case)] // the paper's symbols: J1, G1f, ...
        pub struct PaperParams {
            $( $(#[doc = $doc])* pub $field: f64, )*
            /// Apply the steering force where the steered wheels are (the
            /// front axle, with its yaw moment and the sign of the wheels'
            /// rolling resistance) instead of as the paper does (a lateral
            /// force `F'rf1 alpha` without a moment). Not in the paper.
            pub steer_at_axle: bool,
        }

        impl Default for PaperParams {
            fn default() -> Self {
                PaperParams { $( $field: $default, )* steer_at_axle: false }
            }
        }

        /// Every Real parameter: name, default, unit, minimum, maximum, meaning.
        pub const PARAMETERS: &[ParamSpec] = &[
            $( ParamSpec {
                name: stringify!($field),
                default: $default,
                unit: $unit,
                min: $min,
                max: $max,
                description: concat!($($doc),*),
            }, )*
        ];

        impl PaperParams {
            /// The value of a Real parameter by its name.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($field) => Some(self.$field), )*
                    _ => None,
                }
            }

            /// Set a Real parameter by its name; `false` for an unknown name.
            pub fn set(&mut self, name: &str, value: f64) -> bool {
                match name {
                    $( stringify!($field) => { self.$field = value; true } )*
                    _ => false,
                }
            }
        }
    };
}

/// One Real parameter of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    pub default: f64,
    pub unit: &'static str,
    pub min: f64,
    pub max: f64,
    pub description: &'static str,
}

paper_params! {
    /// rolling resistance coefficient f of every member's running gear (0.10 firm ... 0.16 loose soil)
    f: 0.12, "", [0.0, 1.0];
    /// m1: mass of the tractor [E: class 1.4 wheeled tractor in working order]
    m1: 3900.0, "kg", [1.0, 1e5];
    /// J1: yaw inertia of the tractor about its centre of mass [E]
    J1: 5500.0, "kg.m2", [0.0, 1e6];
    /// a1: tractor centre of mass to its front (steered) axle [E]
    a1: 1.47, "m", [0.0, 20.0];
    /// l1: tractor front axle to its hitch point O2; l1 - a1 is the lever of the hitch about the centre of mass [E]
    l1: 3.0, "m", [0.0, 20.0];
    /// G1f: load on the tractor's front axle (F'rf1 = f G1f is the rolling resistance of the steered wheels) [E: 40 % of m1 g]
    G1f: 0.40 * 3900.0 * GRAVITY, "N", [0.0, 1e7];
    /// h1: lever of the lateral soil reaction of the tractor's front axle about its centre of mass (in M_C1) [E]
    h1: 1.47, "m", [0.0, 20.0];
    /// h2: lever of the lateral soil reaction of the tractor's rear axle about its centre of mass (in M_C1) [E]
    h2: 0.98, "m", [0.0, 20.0];
    /// m2: mass of the fertiliser distributor, loaded [E]
    m2: 1500.0, "kg", [0.0, 1e5];
    /// J2: yaw inertia of the distributor about its centre of mass [E]
    J2: 1900.0, "kg.m2", [0.0, 1e6];
    /// a2: distributor's hitch point O2 to its centre of mass (seed 001 varies 1.15 ... 3.15 m)
    a2: 2.15, "m", [0.0, 20.0];
    /// l2: distributor's hitch point O2 to its rear joint O3 (seed 001 varies 2.15 ... 4.15 m)
    l2: 3.15, "m", [0.0, 20.0];
    /// h3: lever of the distributor's lateral soil reaction about O2 (in M_O2) [E: at its axle, close to the centre of mass]
    h3: 2.15, "m", [0.0, 20.0];
    /// R2: working resistance of the distributor's fertiliser coulters, along its axis [E]
    R2: 2400.0, "N", [0.0, 1e6];
    /// m3: mass of the trailing arm (0 in the paper's study)
    m3: 0.0, "kg", [0.0, 1e5];
    /// J3: yaw inertia of the trailing arm about its centre of mass (0 in the paper's study)
    J3: 0.0, "kg.m2", [0.0, 1e6];
    /// a3: trailing arm's front joint O3 to its centre of mass (0 in the paper's study)
    a3: 0.0, "m", [0.0, 20.0];
    /// l3: trailing arm's front joint O3 to its rear joint O4 (0 in the paper's study)
    l3: 0.0, "m", [0.0, 20.0];
    /// m4: mass of the grain drill, loaded [E: 3.6 m drill]
    m4: 1800.0, "kg", [0.0, 1e5];
    /// J4: yaw inertia of the drill about its centre of mass [E]
    J4: 2800.0, "kg.m2", [0.0, 1e6];
    /// a4: drill's hitch point O4 to its centre of mass [E]
    a4: 2.15, "m", [0.0, 20.0];
    /// l4: lever of the drill's lateral soil reaction about O4 (M_O4 = F_delta4 l4) [E]
    l4: 2.6, "m", [0.0, 20.0];
    /// R4: working resistance of the drill's openers, along its axis [E]
    R4: 2400.0, "N", [0.0, 1e6];
}

impl PaperParams {
    /// l1 - a1: the tractor's centre of mass to its hitch point O2, m.
    pub fn hitch_lever(&self) -> f64 {
        self.l1 - self.a1
    }

    /// Rolling resistance of the tractor's steered front wheels, F'rf1 = f G1f, N.
    pub fn front_rolling_resistance(&self) -> f64 {
        self.f * self.G1f
    }

    /// Rolling resistance of the tractor's rear wheels, Frf1 = f (m1 g - G1f), N.
    pub fn rear_rolling_resistance(&self) -> f64 {
        self.f * (self.m1 * GRAVITY - self.G1f)
    }

    /// Resistance of each towed member along its axis: (Frf2 + R2, Frf3,
    /// Frf4 + R4), with Frf_i = f m_i g (each member carries its own weight).
    pub fn towed_resistances(&self) -> [f64; 3] {
        let roll = |m: f64| self.f * m * GRAVITY;
        [
            roll(self.m2) + self.R2,
            roll(self.m3),
            roll(self.m4) + self.R4,
        ]
    }

    /// Fk1: the tractor's thrust in steady motion, from B1 = 0 (eq. 15, first
    /// row): Fk1 = Frf1 + F'rf1 + Frf2 + R2 + Frf3 + Frf4 + R4.
    pub fn steady_thrust(&self) -> f64 {
        self.rear_rolling_resistance()
            + self.front_rolling_resistance()
            + self.towed_resistances().iter().sum::<f64>()
    }

    /// Check what the table's bounds cannot: the front axle load against
    /// the tractor's weight, and that the paper's study case (member 3
    /// degenerate) is either whole or absent.
    pub fn validate(&self) -> Result<(), ParamError> {
        for p in PARAMETERS {
            let v = self.get(p.name).unwrap_or(f64::NAN);
            if !(v.is_finite() && v >= p.min && v <= p.max) {
                return Err(ParamError::Range {
                    name: p.name,
                    value: v,
                    min: p.min,
                    max: p.max,
                });
            }
        }
        let weight = self.m1 * GRAVITY;
        if self.G1f > weight {
            return Err(ParamError::FrontLoad {
                g1f: self.G1f,
                weight,
            });
        }
        if self.J1 <= 0.0 {
            return Err(ParamError::TractorInertia);
        }
        if self.m4 <= 0.0 || self.m4 * self.a4 * self.a4 + self.J4 <= 0.0 {
            return Err(ParamError::DrillInertia {
                m4: self.m4,
                j4: self.J4,
                a4: self.a4,
            });
        }
        if self.m2 * self.a2 * self.a2 + self.J2 + (self.m3 + self.m4) * self.l2 * self.l2 <= 0.0 {
            return Err(ParamError::DistributorInertia);
        }
        Ok(())
    }
}

/// Parameters of the paper model it cannot run with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("{name} = {value}: must be finite, within [{min}, {max}]")]
    Range {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("G1f = {g1f} N exceeds the tractor's weight m1 g = {weight} N")]
    FrontLoad { g1f: f64, weight: f64 },
    #[error("J1 = 0: the tractor needs a yaw inertia")]
    TractorInertia,
    #[error(
        "m4 = {m4}, J4 = {j4}, a4 = {a4}: the drill needs a mass and an inertia about its hitch"
    )]
    DrillInertia { m4: f64, j4: f64, a4: f64 },
    #[error("the distributor (m2, J2, a2) and the members behind it (l2) have no inertia about O2")]
    DistributorInertia,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_and_struct_agree() {
        let p = PaperParams::default();
        for spec in PARAMETERS {
            assert_eq!(p.get(spec.name), Some(spec.default), "{}", spec.name);
            assert!(spec.default >= spec.min && spec.default <= spec.max);
            assert!(!spec.description.is_empty());
        }
        let mut q = p;
        assert!(q.set("l2", 4.15) && q.l2 == 4.15);
        assert!(!q.set("nonsense", 1.0));
        p.validate().unwrap();
    }

    #[test]
    fn steady_thrust_balances_every_resistance() {
        let p = PaperParams::default();
        let g = GRAVITY;
        let expected = p.f * (p.m1 + p.m2 + p.m3 + p.m4) * g + p.R2 + p.R4;
        assert!((p.steady_thrust() - expected).abs() < 1e-9 * expected);
    }

    #[test]
    fn validation_names_the_parameter() {
        let p = PaperParams {
            G1f: 1e6,
            ..Default::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("G1f"));
        let p = PaperParams {
            a2: f64::NAN,
            ..Default::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("a2"));
    }
}
