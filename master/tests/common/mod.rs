//! Mock components for the master's tests: a point mass with two hinge
//! ports, implementing `master::slave::Slave` without any FMU.
//!
//! The point mass moves in 3-D under the sum of the forces set on its ports
//! (`D_hf.F*`, `D_hr.F*`), integrated **exactly** for the force held over a
//! macro step (`p += v h + a h^2/2`, `v += a h`): the only error left in a
//! coupled run is then the master's zero-order-hold coupling. Its ports sit
//! at fixed offsets `D_hf.px`, `D_hr.px` along the body x axis, turned by
//! `yaw0`; it does not rotate (orientation outputs are the constant yaw0
//! quaternion, angular velocity zero).
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2_schema::ModelDescription;
use master::slave::{Slave, SlaveError, SlaveResult};

/// (name, causality, variability, type, start, unit)
type VarDecl = (
    &'static str,
    &'static str,
    &'static str,
    &'static str,
    &'static str,
    &'static str,
);

fn point_mass_vars() -> Vec<VarDecl> {
    let mut v: Vec<VarDecl> = vec![
        ("mass", "parameter", "fixed", "Real", "1000", "kg"),
        ("x0", "parameter", "fixed", "Real", "0", "m"),
        ("y0", "parameter", "fixed", "Real", "0", "m"),
        ("yaw0", "parameter", "fixed", "Real", "0", "rad"),
        ("vx0", "parameter", "fixed", "Real", "0", "m/s"),
        ("D_hf.px", "parameter", "fixed", "Real", "0", "m"),
        ("D_hr.px", "parameter", "fixed", "Real", "0", "m"),
        ("fail_at", "parameter", "fixed", "Real", "1e300", "s"),
        ("nan_at", "parameter", "fixed", "Real", "1e300", "s"),
        ("nan_speed_at", "parameter", "fixed", "Real", "1e300", "s"),
        ("x", "output", "continuous", "Real", "", "m"),
        ("y", "output", "continuous", "Real", "", "m"),
        ("z", "output", "continuous", "Real", "", "m"),
        ("vx", "output", "continuous", "Real", "", "m/s"),
        ("vy", "output", "continuous", "Real", "", "m/s"),
        ("vz", "output", "continuous", "Real", "", "m/s"),
        ("speed", "output", "continuous", "Real", "", "m/s"),
        ("u", "input", "continuous", "Real", "0", "m/s"),
        ("force_in", "input", "continuous", "Real", "0", "N"),
        ("echo_u", "output", "continuous", "Real", "", "m/s"),
        ("force_out", "output", "continuous", "Real", "", "N"),
        ("count", "input", "discrete", "Integer", "0", ""),
        ("count_out", "output", "discrete", "Integer", "", ""),
        ("flag", "input", "discrete", "Boolean", "false", ""),
        ("flag_out", "output", "discrete", "Boolean", "", ""),
    ];
    for p in ["D_hf", "D_hr"] {
        let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
        for (s, unit) in [
            ("x", "m"),
            ("y", "m"),
            ("z", "m"),
            ("vx", "m/s"),
            ("vy", "m/s"),
            ("vz", "m/s"),
            ("qw", "1"),
            ("qx", "1"),
            ("qy", "1"),
            ("qz", "1"),
            ("wx", "rad/s"),
            ("wy", "rad/s"),
            ("wz", "rad/s"),
        ] {
            v.push((
                leak(format!("{p}.{s}")),
                "output",
                "continuous",
                "Real",
                "",
                unit,
            ));
        }
        for (s, unit) in [
            ("Fx", "N"),
            ("Fy", "N"),
            ("Fz", "N"),
            ("Mx", "N.m"),
            ("My", "N.m"),
            ("Mz", "N.m"),
        ] {
            v.push((
                leak(format!("{p}.{s}")),
                "input",
                "continuous",
                "Real",
                "0",
                unit,
            ));
        }
    }
    v
}

fn plain_vars() -> Vec<VarDecl> {
    vec![
        ("x", "output", "continuous", "Real", "", "m"),
        ("u", "input", "continuous", "Real", "0", "m/s"),
    ]
}

fn model_description_xml(name: &str, vars: &[VarDecl]) -> String {
    let mut units: Vec<&str> = vars.iter().map(|v| v.5).filter(|u| !u.is_empty()).collect();
    units.sort();
    units.dedup();
    let mut xml = format!(
        "<?xml version=\"1.0\"?>\n<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{name}\" guid=\"{{mock-{name}}}\">\n\
         <CoSimulation modelIdentifier=\"{name}\"/>\n<UnitDefinitions>\n"
    );
    for u in &units {
        let base = match *u {
            "kg" => "kg=\"1\"",
            "m" => "m=\"1\"",
            "rad" => "rad=\"1\"",
            "m/s" => "m=\"1\" s=\"-1\"",
            "s" => "s=\"1\"",
            "N" => "kg=\"1\" m=\"1\" s=\"-2\"",
            "N.m" => "kg=\"1\" m=\"2\" s=\"-2\"",
            "rad/s" => "rad=\"1\" s=\"-1\"",
            _ => "",
        };
        xml += &format!("<Unit name=\"{u}\"><BaseUnit {base}/></Unit>\n");
    }
    xml += "</UnitDefinitions>\n<ModelVariables>\n";
    let mut outputs = Vec::new();
    for (i, (n, caus, var, ty, start, unit)) in vars.iter().enumerate() {
        let initial = match *caus {
            "parameter" => " initial=\"exact\"",
            _ => "",
        };
        let start = if start.is_empty() {
            String::new()
        } else {
            format!(" start=\"{start}\"")
        };
        let unit = if unit.is_empty() || *ty != "Real" {
            String::new()
        } else {
            format!(" unit=\"{unit}\"")
        };
        // declared ranges, for the range checks of parameters and signals
        let unit = match *n {
            "mass" => format!("{unit} min=\"1\""),
            "u" => format!("{unit} min=\"-5\" max=\"5\""),
            _ => unit,
        };
        xml += &format!(
            "<ScalarVariable name=\"{n}\" valueReference=\"{i}\" causality=\"{caus}\" variability=\"{var}\"{initial}><{ty}{start}{unit}/></ScalarVariable>\n"
        );
        if *caus == "output" {
            outputs.push(i + 1);
        }
    }
    xml += "</ModelVariables>\n<ModelStructure><Outputs>";
    for o in outputs {
        xml += &format!("<Unknown index=\"{o}\"/>");
    }
    xml += "</Outputs></ModelStructure>\n</fmiModelDescription>\n";
    xml
}

pub fn point_mass_md() -> Arc<ModelDescription> {
    Arc::new(
        ModelDescription::from_xml(&model_description_xml("PointMass", &point_mass_vars()))
            .unwrap(),
    )
}

pub fn plain_md() -> Arc<ModelDescription> {
    Arc::new(ModelDescription::from_xml(&model_description_xml("Plain", &plain_vars())).unwrap())
}

/// The description for a mock FMU file: `plain*.fmu` has no ports, anything
/// else is a point mass.
pub fn describe(path: &Path) -> Result<Arc<ModelDescription>, String> {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
    Ok(if stem.starts_with("plain") {
        plain_md()
    } else {
        point_mass_md()
    })
}

/// A point mass instance.
pub struct PointMass {
    name: String,
    md: Arc<ModelDescription>,
    vr: HashMap<String, usize>,
    real: Vec<f64>,
    int: Vec<i32>,
    boolean: Vec<bool>,
    p: [f64; 3],
    v: [f64; 3],
    initializing: bool,
    initialized: bool,
    /// Calls to do_step so far.
    pub steps: u64,
}

impl PointMass {
    pub fn new(name: &str, md: Arc<ModelDescription>) -> Self {
        let n = md.model_variables.variables.len();
        let mut vr = HashMap::new();
        let mut real = vec![0.0; n];
        for v in &md.model_variables.variables {
            vr.insert(v.name.clone(), v.value_reference as usize);
            if let Some(s) = v.start_value() {
                real[v.value_reference as usize] = s;
            }
        }
        PointMass {
            name: name.to_string(),
            md,
            vr,
            real,
            int: vec![0; n],
            boolean: vec![false; n],
            p: [0.0; 3],
            v: [0.0; 3],
            initializing: false,
            initialized: false,
            steps: 0,
        }
    }

    fn r(&self, name: &str) -> f64 {
        self.vr.get(name).map_or(0.0, |&i| self.real[i])
    }

    fn set(&mut self, name: &str, value: f64) {
        if let Some(&i) = self.vr.get(name) {
            self.real[i] = value;
        }
    }

    fn err(&self, call: &str, message: String) -> SlaveError {
        SlaveError::refused(&self.name, call, message)
    }

    /// Initial state from the parameters (in initialization mode, after
    /// every parameter change).
    fn init_state(&mut self) {
        self.p = [self.r("x0"), self.r("y0"), 0.0];
        let yaw = self.r("yaw0");
        let vx0 = self.r("vx0");
        self.v = [vx0 * yaw.cos(), vx0 * yaw.sin(), 0.0];
    }

    fn update_outputs(&mut self, t: f64) {
        let yaw = self.r("yaw0");
        let (c, s) = (yaw.cos(), yaw.sin());
        if t >= self.r("nan_at") {
            self.p = [f64::NAN; 3];
        }
        let p = self.p;
        let v = self.v;
        for (i, n) in ["x", "y", "z"].iter().enumerate() {
            self.set(n, p[i]);
        }
        for (i, n) in ["vx", "vy", "vz"].iter().enumerate() {
            self.set(n, v[i]);
        }
        // a recorded output that is no port's goes NaN alone
        let speed = if t >= self.r("nan_speed_at") {
            f64::NAN
        } else {
            v[0] * c + v[1] * s
        };
        self.set("speed", speed);
        let u = self.r("u");
        self.set("echo_u", u);
        if let (Some(&a), Some(&b)) = (self.vr.get("count"), self.vr.get("count_out")) {
            self.int[b] = self.int[a];
        }
        if let (Some(&a), Some(&b)) = (self.vr.get("flag"), self.vr.get("flag_out")) {
            self.boolean[b] = self.boolean[a];
        }
        for port in ["D_hf", "D_hr"] {
            let off = self.r(&format!("{port}.px"));
            let vals = [
                p[0] + off * c,
                p[1] + off * s,
                p[2],
                v[0],
                v[1],
                v[2],
                (yaw / 2.0).cos(),
                0.0,
                0.0,
                (yaw / 2.0).sin(),
                0.0,
                0.0,
                0.0,
            ];
            for (s, x) in [
                "x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz",
            ]
            .iter()
            .zip(vals)
            {
                self.set(&format!("{port}.{s}"), x);
            }
        }
    }
}

impl Slave for PointMass {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn model_description(&self) -> &ModelDescription {
        &self.md
    }
    fn setup_experiment(
        &mut self,
        _start: f64,
        _stop: Option<f64>,
        _tol: Option<f64>,
    ) -> SlaveResult<()> {
        Ok(())
    }
    fn enter_initialization_mode(&mut self) -> SlaveResult<()> {
        self.initializing = true;
        self.init_state();
        self.update_outputs(0.0);
        Ok(())
    }
    fn exit_initialization_mode(&mut self) -> SlaveResult<()> {
        self.initializing = false;
        self.initialized = true;
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64) -> SlaveResult<()> {
        if !self.initialized {
            return Err(self.err("doStep", "not initialized".into()));
        }
        if t + 0.5 * h >= self.r("fail_at") {
            return Err(self.err("doStep", format!("mock failure at t = {t}")));
        }
        let m = self.r("mass");
        let mut f = [0.0; 3];
        for port in ["D_hf", "D_hr"] {
            for (i, s) in ["Fx", "Fy", "Fz"].iter().enumerate() {
                f[i] += self.r(&format!("{port}.{s}"));
            }
        }
        for ((p, v), f) in self.p.iter_mut().zip(self.v.iter_mut()).zip(f) {
            let a = f / m;
            *p += *v * h + 0.5 * a * h * h;
            *v += a * h;
        }
        self.steps += 1;
        self.update_outputs(t + h);
        Ok(())
    }
    fn terminate(&mut self) -> SlaveResult<()> {
        Ok(())
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> SlaveResult<()> {
        for (v, out) in vrs.iter().zip(values.iter_mut()) {
            *out = *self
                .real
                .get(*v as usize)
                .ok_or_else(|| self.err("getReal", format!("bad vr {v}")))?;
        }
        Ok(())
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult<()> {
        for (v, x) in vrs.iter().zip(values) {
            let i = *v as usize;
            if i >= self.real.len() {
                return Err(self.err("setReal", format!("bad vr {v}")));
            }
            self.real[i] = *x;
        }
        if self.initializing {
            self.init_state();
            self.update_outputs(0.0);
        }
        Ok(())
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> SlaveResult<()> {
        for (v, out) in vrs.iter().zip(values.iter_mut()) {
            *out = self.int[*v as usize];
        }
        Ok(())
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult<()> {
        for (v, x) in vrs.iter().zip(values) {
            self.int[*v as usize] = *x;
        }
        Ok(())
    }
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> SlaveResult<()> {
        for (v, out) in vrs.iter().zip(values.iter_mut()) {
            *out = self.boolean[*v as usize];
        }
        Ok(())
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult<()> {
        for (v, x) in vrs.iter().zip(values) {
            self.boolean[*v as usize] = *x;
        }
        Ok(())
    }
}

/// A folder with a layout file and empty mock FMU files.
pub struct Fixture {
    pub dir: tempfile::TempDir,
    pub layout: PathBuf,
}

impl Fixture {
    /// Write `layout_text` as `layout.xml` beside empty files `fmus`.
    pub fn new(layout_text: &str, fmus: &[&str]) -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        for f in fmus {
            std::fs::write(dir.path().join(f), b"").unwrap();
        }
        let layout = dir.path().join("layout.xml");
        std::fs::write(&layout, layout_text).unwrap();
        Fixture { dir, layout }
    }

    pub fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

/// Parse and resolve a layout with the mock descriptions.
pub fn resolve(path: &Path) -> Result<master::resolved::Resolved, master::layout::LayoutError> {
    let layout = master::layout::Layout::load(path)?;
    master::check::resolve(&layout, &mut describe)
}

/// One point mass per element.
pub fn slaves(resolved: &master::resolved::Resolved) -> Vec<Box<dyn Slave>> {
    resolved
        .elements
        .iter()
        .map(|e| Box::new(PointMass::new(&e.name, Arc::clone(&e.md))) as Box<dyn Slave>)
        .collect()
}
