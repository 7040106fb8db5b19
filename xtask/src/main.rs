//! `cargo xtask <task>`:
//!
//! - `package`: build the FMU crates twice, for the x86-64 baseline and
//!   for x86-64-v3 (AVX2, FMA), and write `target/fmu/<id>.fmu` with both
//!   libraries (`binaries/linux64/<id>.so`, which passes its calls on to
//!   `<id>.x86-64-v3.so` where the CPU can run it: fmi2/src/abi/faster.rs),
//!   and regenerate the committed `modelDescription/<id>.xml`;
//! - `package --check`: the same, but fail (writing nothing into
//!   `modelDescription/`) when a committed file differs from what the
//!   variable table generates;
//! - `package --cpu CPU`: one library per FMU, built for one CPU (`rustc
//!   -C target-cpu`, e.g. `native`), into the same `target/fmu`; the same
//!   bits, but it may not load on an older CPU;
//! - `demo`: package, then run the default layout (seed 000's unit) with the
//!   master, writing `results/`;
//! - `test`: every test: `package --check`, the cargo tests (against the
//!   FMUs just packaged), the fmpy tests in a local Python venv (`.venv`),
//!   the default layout with the FMUs' two builds (the same CSV, byte for
//!   byte), and the 3D playback page in headless Chromium (tests/browser:
//!   Debian's chromium, playwright-core from npm);
//! - `bench`: `master bench` on the default layout (steps, recording,
//!   analyses on 1 and 2 threads), then the master against fmpy and against
//!   libcosim on the same FMU (`bench/fmpy_compare.py`,
//!   `bench/libcosim_compare.py`, pinned in `bench/requirements.txt`);
//! - `seed001`: run seed 001's studies and regenerate its figures and
//!   tables (docs/seed001/, docs/seed001.md).
//!
//! Next to each `<id>.fmu` packaging writes `<id>.inputs`: the workspace
//! files the binary was built from (cargo's dep-info of the library, the
//! manifests and the lock file). The tests that run the FMUs refuse an FMU
//! older than any of them, so a stale `target/fmu` cannot pass them.

#![forbid(unsafe_code)]

use std::fmt;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// The FMUs: one row each, (crate, modelIdentifier).
const FMUS: &[(&str, &str)] = &[
    ("fmu-tractor", "tractor"),
    ("fmu-hopper", "hopper"),
    ("fmu-seeder", "seeder"),
    ("fmu-seed001", "seed001"),
];

const DEFAULT_LAYOUT: &str = "layouts/tractor-hopper-seeder.xml";

/// Why a task failed.
#[derive(Debug)]
enum Error {
    /// A command could not start, or failed.
    Command {
        command: String,
        detail: String,
    },
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    Zip {
        path: PathBuf,
        source: zip::result::ZipError,
    },
    /// Committed modelDescription files differ from the generated ones.
    Stale(Vec<PathBuf>),
    Usage,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Command { command, detail } => write!(f, "{command}: {detail}"),
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Zip { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Stale(files) => {
                let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
                let verb = if names.len() == 1 {
                    "differs"
                } else {
                    "differ"
                };
                write!(
                    f,
                    "{} {verb} from what the variable tables generate: run `cargo xtask package` \
                     and commit the result",
                    names.join(", ")
                )
            }
            Error::Usage => write!(
                f,
                "usage: cargo xtask <package [--check | --cpu CPU]|demo|test|bench|seed001>"
            ),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            Error::Zip { source, .. } => Some(source),
            _ => None,
        }
    }
}

type Result<T = ()> = std::result::Result<T, Error>;

fn io<T>(path: &Path, r: std::io::Result<T>) -> Result<T> {
    r.map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the workspace")
        .to_path_buf()
}

fn run(cmd: &mut Command) -> Result {
    eprintln!("+ {cmd:?}");
    let command = format!("{cmd:?}");
    let status = cmd
        .current_dir(root())
        .status()
        .map_err(|e| Error::Command {
            command: command.clone(),
            detail: e.to_string(),
        })?;
    if status.success() {
        Ok(())
    } else {
        Err(Error::Command {
            command,
            detail: format!("failed ({status})"),
        })
    }
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

/// Whether `package` may rewrite the committed modelDescription files.
#[derive(Clone, Copy, PartialEq)]
enum Committed {
    Regenerate,
    Check,
}

fn package(committed: Committed) -> Result {
    package_for(committed, None)
}

/// The CPU of the faster build each FMU carries beside its baseline
/// library, as `<id>.<cpu>.so` (fmi2/src/abi/faster.rs, `SUFFIX`: the
/// baseline library passes its calls on to it where the CPU has the
/// features).
const FASTER_CPU: &str = "x86-64-v3";

/// Build the FMU crates for the CPU `cpu` (`rustc -C target-cpu`, in a
/// target folder of their own, `target/cpu-<cpu>`), else for the x86-64
/// baseline; returns the folder of the libraries.
fn build_fmus(cpu: Option<&str>) -> Result<PathBuf> {
    let mut build = cargo();
    build.args(["build", "--release"]);
    for (krate, _) in FMUS {
        build.args(["-p", krate]);
    }
    let target = match cpu {
        Some(cpu) => {
            let flags = std::env::var("RUSTFLAGS").unwrap_or_default();
            build.env("RUSTFLAGS", format!("{flags} -C target-cpu={cpu}"));
            let target = root().join(format!("target/cpu-{cpu}"));
            build.env("CARGO_TARGET_DIR", &target);
            target
        }
        None => root().join("target"),
    };
    run(&mut build)?;
    Ok(target.join("release"))
}

/// Write the FMUs into `target/fmu`: for the CPU `cpu` one library each;
/// else the baseline library with the faster build beside it.
fn package_for(committed: Committed, cpu: Option<&str>) -> Result {
    let out_dir = &root().join("target/fmu");
    let release = build_fmus(cpu)?;
    let faster = match cpu {
        None => Some(build_fmus(Some(FASTER_CPU))?),
        Some(_) => None,
    };
    io(out_dir, fs::create_dir_all(out_dir))?;
    let mut stale = Vec::new();
    for (krate, id) in FMUS {
        let xml = model_description(&release, id)?;
        let path = root().join(format!("modelDescription/{id}.xml"));
        if fs::read_to_string(&path).ok().as_deref() != Some(xml.as_str()) {
            match committed {
                Committed::Check => stale.push(path),
                Committed::Regenerate => {
                    io(&path, fs::write(&path, &xml))?;
                    eprintln!("updated {} (commit it)", path.display());
                }
            }
        }
        let lib = krate.replace('-', "_");
        let read = |folder: &Path| {
            let library = folder.join(format!("lib{lib}.so"));
            io(&library, fs::read(&library))
        };
        let mut binaries = vec![(format!("{id}.so"), read(&release)?)];
        if let Some(folder) = &faster {
            binaries.push((format!("{id}.{FASTER_CPU}.so"), read(folder)?));
        }
        let fmu = out_dir.join(format!("{id}.fmu"));
        write_fmu(&fmu, &xml, &binaries)?;
        write_inputs(&out_dir.join(format!("{id}.inputs")), &release, &lib)?;
        eprintln!("wrote {}", fmu.display());
    }
    if stale.is_empty() {
        Ok(())
    } else {
        Err(Error::Stale(stale))
    }
}

/// What `<id>-model-description` (built with the FMU) prints.
fn model_description(release: &Path, id: &str) -> Result<String> {
    let describe = release.join(format!("{id}-model-description"));
    let command = describe.display().to_string();
    let output = Command::new(&describe)
        .output()
        .map_err(|e| Error::Command {
            command: command.clone(),
            detail: e.to_string(),
        })?;
    if !output.status.success() {
        return Err(Error::Command {
            command,
            detail: format!("failed ({})", output.status),
        });
    }
    String::from_utf8(output.stdout).map_err(|e| Error::Command {
        command,
        detail: format!("printed no UTF-8: {e}"),
    })
}

/// The archive: the modelDescription and `binaries` (file name, bytes) in
/// `binaries/linux64/`.
fn write_fmu(path: &Path, xml: &str, binaries: &[(String, Vec<u8>)]) -> Result {
    let tmp = path.with_extension(format!("fmu.{}.tmp", std::process::id()));
    let file = io(&tmp, fs::File::create(&tmp))?;
    let mut zip = zip::ZipWriter::new(file);
    let file_options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let exec_options = file_options.unix_permissions(0o755);
    let zip_err = |source| Error::Zip {
        path: tmp.clone(),
        source,
    };
    zip.start_file("modelDescription.xml", file_options)
        .map_err(zip_err)?;
    io(&tmp, zip.write_all(xml.as_bytes()))?;
    for (name, binary) in binaries {
        zip.start_file(format!("binaries/linux64/{name}"), exec_options)
            .map_err(zip_err)?;
        io(&tmp, zip.write_all(binary))?;
    }
    zip.finish().map_err(zip_err)?;
    // rename last, so a reader never sees a half-written archive
    io(path, fs::rename(&tmp, path))
}

/// `<id>.inputs`: the workspace files the library `lib<lib>` was built
/// from, relative to the workspace root, one a line: the sources cargo's
/// dep-info lists, every manifest and the lock file.
fn write_inputs(path: &Path, release: &Path, lib: &str) -> Result {
    let dep_info = release.join(format!("lib{lib}.d"));
    let text = io(&dep_info, fs::read_to_string(&dep_info))?;
    let root = root();
    let mut files: Vec<PathBuf> = text
        .lines()
        .filter_map(|l| l.split_once(": ").map(|(_, deps)| deps))
        .flat_map(dep_info_paths)
        .filter_map(|p| p.strip_prefix(&root).ok().map(Path::to_path_buf))
        .collect();
    files.push("Cargo.toml".into());
    files.push("Cargo.lock".into());
    let crates: Vec<PathBuf> = files
        .iter()
        .filter_map(|f| f.components().next())
        .map(|c| PathBuf::from(c.as_os_str()).join("Cargo.toml"))
        .filter(|m| root.join(m).is_file())
        .collect();
    files.extend(crates);
    files.sort();
    files.dedup();
    let list: String = files.iter().map(|f| format!("{}\n", f.display())).collect();
    io(path, fs::write(path, list))
}

/// The paths of a dep-info line: separated by spaces, `\ ` an escaped one.
fn dep_info_paths(deps: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut current = String::new();
    let mut chars = deps.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&' ') => {
                current.push(' ');
                chars.next();
            }
            ' ' => {
                if !current.is_empty() {
                    out.push(PathBuf::from(std::mem::take(&mut current)));
                }
            }
            c => current.push(c),
        }
    }
    if !current.is_empty() {
        out.push(PathBuf::from(current));
    }
    out
}

fn venv_python() -> Result<PathBuf> {
    venv_with(".venv", "tests/python/requirements.txt")
}

/// The python of the venv `dir` (created when missing) with the pinned
/// packages of `requirements` installed.
fn venv_with(dir: &str, requirements: &str) -> Result<PathBuf> {
    let venv = root().join(dir);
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
        requirements,
    ]))?;
    Ok(python)
}

fn test() -> Result {
    // the tests that run FMUs run these, packaged from the current sources;
    // a committed modelDescription that is out of date fails here
    package(Committed::Check)?;
    run(cargo().args(["test", "--workspace"]))?;
    let python = venv_python()?;
    run(Command::new(python).args(["-m", "pytest", "tests/python", "-q"]))?;
    same_bits_from_both_builds()?;
    browser_test()
}

/// The two builds in each FMU (fmi2/src/abi/faster.rs) give the same
/// bits: the default layout run 20 s with the faster build and with the
/// baseline one (`SOWING_FMI_BASELINE=1`), every recorded value compared
/// byte for byte. Rust forms no fused multiply-add and reorders no sum, so
/// only the instructions may differ, never a result; this checks that it
/// holds for the code as it is (a `mul_add`, or a library that chooses its
/// method by CPU feature, would show here). Each FMU's log says which
/// build ran; a run that did not use the build it was meant to fails (on
/// a CPU without x86-64-v3 the check says it could compare nothing).
fn same_bits_from_both_builds() -> Result {
    run(cargo().args(["build", "--release", "-q", "-p", "master"]))?;
    let master = root().join("target/release/master");
    let dir = root().join("target/same-bits");
    io(&dir, fs::create_dir_all(&dir))?;
    // the default layout for 20 s with `SOWING_FMI_BASELINE=baseline`: its
    // CSV, and how many FMUs said each of `builds` in their log
    let run_with = |baseline: &str, name: &str, builds: &[&str]| -> Result<(Vec<u8>, Vec<usize>)> {
        let out = dir.join(name);
        let mut command = Command::new(&master);
        command
            .args([
                "run",
                DEFAULT_LAYOUT,
                "--stop",
                "20",
                "--log",
                "-q",
                "--out",
            ])
            .arg(&out)
            .env("SOWING_FMI_BASELINE", baseline);
        let command_text = format!("SOWING_FMI_BASELINE={baseline} {command:?}");
        let output = command.output().map_err(|e| Error::Command {
            command: command_text.clone(),
            detail: e.to_string(),
        })?;
        if !output.status.success() {
            return Err(Error::Command {
                command: command_text,
                detail: format!("failed ({})", output.status),
            });
        }
        let log = String::from_utf8_lossy(&output.stderr);
        let said = builds.iter().map(|b| log.matches(b).count()).collect();
        Ok((io(&out, fs::read(&out))?, said))
    };
    let wrong_build = |what: &str| Error::Command {
        command: format!("the default layout with {what}"),
        detail: "not every FMU's log says it ran that build".into(),
    };
    let forced = "runs the baseline x86-64 build (SOWING_FMI_BASELINE is set)";
    let (baseline, said) = run_with("1", "baseline.csv", &[forced])?;
    if said != [3] {
        return Err(wrong_build("SOWING_FMI_BASELINE=1"));
    }
    // the one reason to run the baseline without being asked to is the CPU
    let builds = ["runs the build for x86-64-v3 CPUs", "(this CPU lacks"];
    let (faster, said) = run_with("0", "faster.csv", &builds)?;
    match said[..] {
        [3, 0] => {}
        [0, 3] => {
            eprintln!(
                "same bits: not compared, this CPU lacks x86-64-v3 (both runs used the baseline build)"
            );
            return Ok(());
        }
        _ => return Err(wrong_build("the FMUs' faster build")),
    }
    if baseline != faster {
        return Err(Error::Command {
            command: "the default layout with the FMUs' faster build".into(),
            detail: format!(
                "its CSV differs from the baseline build's ({})",
                dir.display()
            ),
        });
    }
    eprintln!(
        "same bits: the FMUs' x86-64-v3 and baseline builds ran the default layout to the same CSV"
    );
    Ok(())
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
    package(Committed::Regenerate)?;
    run(cargo().args(["build", "--release", "-q", "-p", "master"]))?;
    run(Command::new(root().join("target/release/master")).arg("bench"))?;
    // fmpy and libcosimpy, pinned, in a venv of their own
    let python = venv_with(".venv-bench", "bench/requirements.txt")?;
    run(Command::new(&python).arg("bench/fmpy_compare.py"))?;
    run(Command::new(&python).arg("bench/libcosim_compare.py"))
}

/// Seed 001's studies and figures: the paper model, its FMU and the
/// co-simulated unit through `master freqresp`, drawn beside the paper's
/// values into docs/seed001/ and the tables of docs/seed001.md.
fn seed001() -> Result {
    package(Committed::Regenerate)?;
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
    package(Committed::Regenerate)?;
    let results = root().join("results");
    io(&results, fs::create_dir_all(&results))?;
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
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let result = match args.as_slice() {
        ["package"] => package(Committed::Regenerate),
        ["package", "--check"] => package(Committed::Check),
        ["package", "--cpu", cpu] => package_for(Committed::Check, Some(cpu)),
        ["demo"] => demo(),
        ["test"] => test(),
        ["bench"] => bench(),
        ["seed001"] => seed001(),
        _ => Err(Error::Usage),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask {}: {e}", args.join(" "));
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dep_info_paths_keep_escaped_spaces() {
        assert_eq!(
            dep_info_paths("/a/b.rs /c\\ d/e.rs  /f.rs"),
            vec![
                PathBuf::from("/a/b.rs"),
                PathBuf::from("/c d/e.rs"),
                PathBuf::from("/f.rs")
            ]
        );
    }
}
