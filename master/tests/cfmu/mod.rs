//! Building the tests' own FMUs from C: each `tests/fixtures/<model>/`
//! holds `<model>.c` (on the shared glue `fixtures/fmi2_glue.{h,c}`) and
//! its `modelDescription.xml`; the tests compile it with the system C
//! compiler into an unpacked FMU folder under the target dir, and zip it
//! into a `.fmu` when they need an archive.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

pub fn fixtures_src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// A scratch folder for this test process, under the target dir. Its name
/// has a space, so resource URIs must be percent-encoded. (A static is
/// never dropped, so folders of earlier runs older than an hour are removed
/// here.)
pub fn scratch() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
        for e in std::fs::read_dir(tmp).into_iter().flatten().flatten() {
            let old = e
                .metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age.as_secs() > 3600);
            if old && e.file_name().to_string_lossy().starts_with("fmu fixtures ") {
                let _ = std::fs::remove_dir_all(e.path());
            }
        }
        tempfile::Builder::new()
            .prefix("fmu fixtures ")
            .tempdir_in(env!("CARGO_TARGET_TMPDIR"))
            .expect("scratch dir")
    })
    .path()
}

/// Compile `fixtures/<model>/<model>.c` into `out` with extra `-D` flags.
pub fn compile(model: &str, defines: &[&str], out: &Path) {
    let src = fixtures_src().join(model).join(format!("{model}.c"));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let mut cmd = Command::new(&cc);
    cmd.args(["-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror"])
        .arg("-fvisibility=hidden");
    for d in defines {
        cmd.arg(format!("-D{d}"));
    }
    cmd.arg("-o").arg(out).arg(&src).arg("-lm");
    let status = cmd
        .status()
        .unwrap_or_else(|e| panic!("cannot run {cc}: {e}"));
    assert!(status.success(), "compiling {} failed", src.display());
}

/// An unpacked FMU folder `<scratch>/<name>/` for `model` (identifier
/// `ident`), with its modelDescription.xml passed through `edit_xml`.
pub fn make_folder(
    name: &str,
    model: &str,
    ident: &str,
    defines: &[&str],
    edit_xml: impl Fn(String) -> String,
) -> PathBuf {
    let dir = scratch().join(name);
    let bin = dir.join("binaries/linux64");
    std::fs::create_dir_all(&bin).unwrap();
    compile(model, defines, &bin.join(format!("{ident}.so")));
    let xml =
        std::fs::read_to_string(fixtures_src().join(model).join("modelDescription.xml")).unwrap();
    std::fs::write(dir.join("modelDescription.xml"), edit_xml(xml)).unwrap();
    let res_src = fixtures_src().join(model).join("resources");
    std::fs::create_dir_all(dir.join("resources")).unwrap();
    if res_src.is_dir() {
        for e in std::fs::read_dir(res_src).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), dir.join("resources").join(e.file_name())).unwrap();
        }
    }
    dir
}

/// Zip a folder into `<folder>.fmu` (entries relative to the folder).
pub fn zip_folder(dir: &Path) -> PathBuf {
    let fmu = dir.with_extension("fmu");
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    fn walk(
        zip: &mut zip::ZipWriter<std::fs::File>,
        root: &Path,
        dir: &Path,
        opts: zip::write::SimpleFileOptions,
    ) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            let rel = p
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            if p.is_dir() {
                zip.add_directory(format!("{rel}/"), opts).unwrap();
                walk(zip, root, &p, opts);
            } else {
                zip.start_file(rel, opts).unwrap();
                zip.write_all(&std::fs::read(&p).unwrap()).unwrap();
            }
        }
    }
    walk(&mut zip, dir, dir, opts);
    zip.finish().unwrap();
    fmu
}

/// Write an archive with the given (name, contents) files and symlinks
/// (name, target).
pub fn raw_zip(name: &str, files: &[(&str, &[u8])], symlinks: &[(&str, &str)]) -> PathBuf {
    let path = scratch().join(name);
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    for (n, data) in files {
        zip.start_file(*n, opts).unwrap();
        zip.write_all(data).unwrap();
    }
    for (n, target) in symlinks {
        zip.add_symlink(*n, *target, opts).unwrap();
    }
    zip.finish().unwrap();
    path
}
