//! Driving an element from Rust tests, without the C ABI: set parameters and
//! inputs by name, step, read outputs by name. The element crates' physics
//! tests share it, and the check that the committed modelDescription is the
//! one the variable table generates.

use crate::{Element, Physics};
use fmi2::{CoSimModel, Definition, Experiment, Log, ModelError, Values, Vr};
use std::path::Path;
use std::time::{Duration, Instant};

/// One element instance and its variable values.
pub struct Harness<P: Physics> {
    def: &'static Definition<Element<P>>,
    pub values: Values,
    pub model: Element<P>,
    pub time: f64,
    /// Every event the model logged, in order.
    pub events: Vec<String>,
}

impl<P: Physics> Clone for Harness<P> {
    fn clone(&self) -> Self {
        Harness {
            def: self.def,
            values: self.values.clone(),
            model: self.model.clone(),
            time: self.time,
            events: self.events.clone(),
        }
    }
}

impl<P: Physics> Harness<P> {
    /// Instantiate with the start values, `params` set by name, and initialize.
    pub fn new(
        def: &'static Definition<Element<P>>,
        params: &[(&str, f64)],
    ) -> Result<Self, ModelError> {
        let mut values = def.table.start_values();
        for (name, value) in params {
            let vr = vr(def, name);
            def.table.get(vr.0).unwrap().check(*value)?;
            values[vr] = *value;
        }
        let model = Element::<P>::initialize(&def.vars, &values, &Experiment::default())?;
        model.outputs(&def.vars, &mut values);
        Ok(Harness {
            def,
            values,
            model,
            time: 0.0,
            events: Vec::new(),
        })
    }

    pub fn vr(&self, name: &str) -> Vr {
        vr(self.def, name)
    }

    pub fn get(&self, name: &str) -> f64 {
        self.values[self.vr(name)]
    }

    /// Set an input (checked against its bounds).
    pub fn set(&mut self, name: &str, value: f64) {
        let vr = self.vr(name);
        if let Err(e) = self.def.table.get(vr.0).unwrap().check(value) {
            panic!("{e}");
        }
        self.values[vr] = value;
    }

    /// One communication step of `h`.
    pub fn step(&mut self, h: f64) -> Result<(), ModelError> {
        let mut log = Log::default();
        let result = self
            .model
            .do_step(&self.def.vars, &mut self.values, self.time, h, &mut log);
        self.events.extend(log.events().iter().cloned());
        result?;
        // every output, as a tool reading them all after each step has
        // them written (the instance writes them when read)
        self.model.outputs(&self.def.vars, &mut self.values);
        self.time += h;
        Ok(())
    }

    /// `n` steps of `h`; panics if one fails.
    pub fn run(&mut self, n: usize, h: f64) {
        for _ in 0..n {
            if let Err(e) = self.step(h) {
                panic!("step at t = {}: {e}", self.time);
            }
        }
    }
}

/// Steps a benchmark times from one copy of the starting state.
const BENCH_BATCH: u64 = 1000;

impl<P: Physics> Harness<P> {
    /// The wall time of `iters` steps of `h` (a benchmark's measurement):
    /// every `BENCH_BATCH` steps start again from a copy of this state, so
    /// however many steps a benchmark asks for, they all step the state
    /// it was set up in (the copying is not timed).
    pub fn time_steps(&self, iters: u64, h: f64) -> Duration {
        let mut total = Duration::ZERO;
        let mut left = iters;
        while left > 0 {
            let mut running = self.clone();
            let n = left.min(BENCH_BATCH);
            let start = Instant::now();
            running.run(n as usize, h);
            total += start.elapsed();
            std::hint::black_box(&running.values);
            left -= n;
        }
        total
    }
}

impl<P: Physics> Harness<P> {
    /// Checks the body resting on its tires, against statics:
    /// - the normal forces carry the weight: sum Fz = m g (relative 1e-6, the
    ///   residual motion of a settled body);
    /// - each wheel's deflection is its load over its radial stiffness,
    ///   delta = Fz / k (relative 1e-6: Fz = k delta + c d(delta)/dt, and the
    ///   deflection rate of a settled body is ~1e-7 m/s);
    /// - the front/rear split is the lever rule about the centre of mass on
    ///   the contact points of the pitched body, F_f x_f + F_r x_r = 0
    ///   (relative `split_tolerance`).
    ///
    /// Returns the weight share on the front axle.
    pub fn assert_static_equilibrium(&self, split_tolerance: f64) -> f64 {
        let chassis = self.model.chassis();
        let params = chassis.params();
        let weight = params.mass * mechanics::GRAVITY;
        let wheels = chassis.wheels();
        let total: f64 = wheels.iter().map(|w| w.fz).sum();
        assert!(
            ((total - weight) / weight).abs() < 1e-6,
            "sum Fz = {total} N, weight m g = {weight} N"
        );
        for (i, (out, spec)) in wheels.iter().zip(&params.wheels).enumerate() {
            let expected = out.fz / spec.tire.stiffness;
            assert!(
                ((out.deflection - expected) / expected).abs() < 1e-6,
                "wheel[{}]: deflection {} m, load / stiffness {} m",
                i + 1,
                out.deflection,
                expected
            );
        }
        // lever arms (world x from the centre of mass) of the front and rear axle
        let rot = chassis.kinematics().rotation;
        let arm = |i: usize| (rot * (params.wheels[i].position - params.com)).x;
        let (xf, xr) = (0.5 * (arm(0) + arm(1)), 0.5 * (arm(2) + arm(3)));
        let front_share = -xr / (xf - xr);
        let front = (wheels[0].fz + wheels[1].fz) / total;
        assert!(
            ((front - front_share) / front_share).abs() < split_tolerance,
            "front axle carries {front} of the weight, the lever rule says {front_share}"
        );
        front
    }
}

fn vr<M: CoSimModel>(def: &Definition<M>, name: &str) -> Vr {
    def.table
        .find(name)
        .unwrap_or_else(|| panic!("no variable named {name}"))
}

/// Panics unless `modelDescription/<id>.xml` (committed) is `generated`.
pub fn assert_model_description_committed(id: &str, generated: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("modelDescription")
        .join(format!("{id}.xml"));
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "modelDescription/{id}.xml differs from the one the variable table generates \
         (or is missing): run `cargo xtask package` and commit modelDescription/{id}.xml"
    );
}
