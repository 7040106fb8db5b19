//! `cargo xtask <task>`:
//!
//! - `package`: build the FMU crates and write `target/fmu/<id>.fmu` (and the
//!   generated `modelDescription/<id>.xml`, committed, checked by a test);
//! - `demo`: package, then run the default layout (seed 000's unit) with the
//!   master, writing `results/`;
//! - `test`: every test: packaging, cargo tests, the fmpy tests in a
//!   local Python venv (`.venv`), and the 3D playback page in headless
//!   Chromium (tests/browser: Debian's chromium, playwright-core from npm);
//! - `bench`: `master bench` on the default layout, then the master against
//!   fmpy on the same FMU (`bench/fmpy_compare.py`);
//! - `seed001`: run seed 001's studies and regenerate its figures and
//!   tables (docs/seed001/, docs/seed001.md).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// The FMUs: (crate, modelIdentifier).
const FMUS: [(&str, &str); 4] = [
    ("fmu-tractor", "tractor"),
    ("fmu-hopper", "hopper"),
    ("fmu-seeder", "seeder"),
    ("fmu-seed001", "seed001"),
];

const DEFAULT_LAYOUT: &str = "layouts/tractor-hopper-seeder.xml";

type Result<T = ()> = std::result::Result<T, String>;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn run(cmd: &mut Command) -> Result {
    eprintln!("+ {cmd:?}");
    let status = cmd
        .current_dir(root())
        .status()
        .map_err(|e| format!("{cmd:?}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed ({status})"))
    }
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

fn available_fmus() -> Vec<(&'static str, &'static str)> {
    FMUS.iter()
        .copied()
        .filter(|(krate, _)| root().join(krate).join("Cargo.toml").exists())
        .collect()
}

fn package() -> Result {
    let fmus = available_fmus();
    let mut build = cargo();
    build.args(["build", "--release"]);
    for (krate, _) in &fmus {
        build.args(["-p", krate]);
    }
    run(&mut build)?;
    let release = root().join("target/release");
    let out_dir = root().join("target/fmu");
    fs::create_dir_all(&out_dir).map_err(|e| e.to_string())?;
    for (krate, id) in &fmus {
        let describe = release.join(format!("{id}-model-description"));
        let output = Command::new(&describe)
            .output()
            .map_err(|e| format!("{}: {e}", describe.display()))?;
        if !output.status.success() {
            return Err(format!("{} failed", describe.display()));
        }
        let xml = String::from_utf8(output.stdout).map_err(|e| e.to_string())?;
        let committed = root().join(format!("modelDescription/{id}.xml"));
        if fs::read_to_string(&committed).ok().as_deref() != Some(xml.as_str()) {
            fs::write(&committed, &xml).map_err(|e| e.to_string())?;
            eprintln!("updated {} (commit it)", committed.display());
        }
        let library = release.join(format!("lib{}.so", krate.replace('-', "_")));
        let binary = fs::read(&library).map_err(|e| format!("{}: {e}", library.display()))?;
        let fmu = out_dir.join(format!("{id}.fmu"));
        write_fmu(&fmu, id, &xml, &binary)?;
        eprintln!("wrote {}", fmu.display());
    }
    Ok(())
}

fn write_fmu(path: &Path, id: &str, xml: &str, binary: &[u8]) -> Result {
    let tmp = path.with_extension("fmu.tmp");
    let file = fs::File::create(&tmp).map_err(|e| e.to_string())?;
    let mut zip = zip::ZipWriter::new(file);
    let file_options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let exec_options = file_options.unix_permissions(0o755);
    let err = |e: zip::result::ZipError| e.to_string();
    zip.start_file("modelDescription.xml", file_options)
        .map_err(err)?;
    zip.write_all(xml.as_bytes()).map_err(|e| e.to_string())?;
    zip.start_file(format!("binaries/linux64/{id}.so"), exec_options)
        .map_err(err)?;
    zip.write_all(binary).map_err(|e| e.to_string())?;
    zip.finish().map_err(err)?;
    // rename last, so a reader never sees a half-written archive
    fs::rename(&tmp, path).map_err(|e| e.to_string())
}

fn venv_python() -> Result<PathBuf> {
    let venv = root().join(".venv");
    let python = venv.join("bin/python");
    if !python.exists() {
        run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    }
    run(Command::new(&python).args([
        "-m",
        "pip",
        "install",
        "--quiet",
        "--disable-pip-version-check",
        "-r",
        "tests/python/requirements.txt",
    ]))?;
    Ok(python)
}

fn test() -> Result {
    // the master's layout tests run the packaged FMUs: package first
    package()?;
    run(cargo().args(["test", "--workspace"]))?;
    let python = venv_python()?;
    run(Command::new(python).args(["-m", "pytest", "tests/python", "-q"]))?;
    browser_test()
}

/// The playback page in headless Chromium: the release master writes the
/// pages, Debian's chromium (installed when missing) shows them, and
/// playwright-core (npm, pinned by tests/browser/package-lock.json)
/// drives it.
fn browser_test() -> Result {
    run(cargo().args(["build", "--release", "-q", "-p", "master"]))?;
    if !Path::new("/usr/bin/chromium").exists() {
        let apt = |args: &[&str]| {
            let mut c = Command::new("apt-get");
            c.args(args).env("DEBIAN_FRONTEND", "noninteractive");
            run(&mut c)
        };
        apt(&["update", "-q"])?;
        apt(&["install", "-y", "-q", "chromium"])?;
    }
    run(Command::new("npm").args(["ci", "--prefix", "tests/browser", "--no-audit", "--no-fund"]))?;
    run(Command::new("node").args(["--test", "tests/browser/playback.test.mjs"]))
}

fn bench() -> Result {
    package()?;
    run(cargo().args(["build", "--release", "-q", "-p", "master"]))?;
    run(Command::new(root().join("target/release/master")).arg("bench"))?;
    let python = venv_python()?;
    run(Command::new(python).arg("bench/fmpy_compare.py"))
}

/// Seed 001's studies and figures: the paper model, its FMU and the
/// co-simulated unit through `master freqresp`, drawn beside the paper's
/// values into docs/seed001/ and the tables of docs/seed001.md.
fn seed001() -> Result {
    package()?;
    run(cargo().args([
        "build",
        "--release",
        "-q",
        "-p",
        "master",
        "-p",
        "seed001-figures",
    ]))?;
    run(Command::new(root().join("target/release/seed001-figures"))
        .args(["--master", "target/release/master"]))
}

fn demo() -> Result {
    package()?;
    fs::create_dir_all(root().join("results")).map_err(|e| e.to_string())?;
    run(cargo().args([
        "run",
        "--release",
        "-q",
        "-p",
        "master",
        "--",
        "run",
        DEFAULT_LAYOUT,
        "--out",
        "results/tractor-hopper-seeder.csv",
        "--plot",
        "results/plots",
    ]))
}

fn main() -> ExitCode {
    let task = std::env::args().nth(1).unwrap_or_default();
    let result = match task.as_str() {
        "package" => package(),
        "demo" => demo(),
        "test" => test(),
        "bench" => bench(),
        "seed001" => seed001(),
        _ => Err("usage: cargo xtask <package|demo|test|bench|seed001>".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask {task}: {e}");
            ExitCode::FAILURE
        }
    }
}
