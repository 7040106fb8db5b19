//! Where results go: never onto a file the run reads (its layout, an FMU,
//! a signal table), and into folders that are checked before the run
//! starts, so an unusable `--plot` folder is not found out only after the
//! whole run.

use std::io;
use std::path::{Path, PathBuf};

use crate::layout::Shape;
use crate::resolved::Resolved;

/// A results path that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error(
        "{what} {} is {input}: refusing to overwrite a file the run reads",
        .path.display()
    )]
    IsAnInput {
        what: String,
        path: PathBuf,
        input: String,
    },
    #[error("{what} {} is also {other}: give them different paths", .path.display())]
    Twice {
        what: String,
        path: PathBuf,
        other: String,
    },
    #[error("{}: cannot write results there: {source}", .path.display())]
    Unusable {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
}

/// The files a run reads, each with what it is ("the layout", "the FMU
/// of element 'tractor'", ...).
pub fn inputs(resolved: &Resolved) -> Vec<(String, PathBuf)> {
    let mut files = vec![("the layout".to_string(), resolved.layout.path.clone())];
    for e in &resolved.elements {
        files.push((format!("the FMU of element '{}'", e.name), e.fmu.clone()));
    }
    for s in &resolved.layout.signals {
        if let Shape::Table { file, .. } = &s.shape {
            files.push((
                format!("the table of the signal at line {}", s.line),
                file.clone(),
            ));
        }
    }
    files
}

/// Whether two paths name one existing file (same device and inode).
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// Refuse results paths (`(what, path)`: "--out", ...) that are an input
/// of the run or one another.
pub fn check_outputs(
    outputs: &[(&str, &Path)],
    inputs: &[(String, PathBuf)],
) -> Result<(), OutputError> {
    for (k, (what, path)) in outputs.iter().enumerate() {
        for (input, file) in inputs {
            if same_file(path, file) {
                return Err(OutputError::IsAnInput {
                    what: what.to_string(),
                    path: path.to_path_buf(),
                    input: input.clone(),
                });
            }
        }
        for (other, p) in &outputs[..k] {
            let same = same_file(path, p) || path.components().eq(p.components());
            if same {
                return Err(OutputError::Twice {
                    what: what.to_string(),
                    path: path.to_path_buf(),
                    other: other.to_string(),
                });
            }
        }
    }
    Ok(())
}

/// Create `dir` (and its parents) and make sure a file can be written in
/// it, before the run starts.
pub fn prepare_dir(dir: &Path) -> Result<(), OutputError> {
    let unusable = |source| OutputError::Unusable {
        path: dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(unusable)?;
    tempfile::Builder::new()
        .prefix(".master-probe-")
        .tempfile_in(dir)
        .map_err(unusable)?;
    Ok(())
}

/// [`prepare_dir`] for the folder a file goes into (none: the current one).
pub fn prepare_parent(file: &Path) -> Result<(), OutputError> {
    match file.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => prepare_dir(dir),
        _ => prepare_dir(Path::new(".")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_onto_inputs_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let layout = dir.path().join("l.xml");
        std::fs::write(&layout, "<layout/>").unwrap();
        let inputs = vec![("the layout".to_string(), layout.clone())];
        // the same file by another path
        let other = dir.path().join(".").join("l.xml");
        let e = check_outputs(&[("--out", &other)], &inputs).unwrap_err();
        assert!(e.to_string().contains("is the layout"), "{e}");
        let fresh = dir.path().join("r.csv");
        check_outputs(&[("--out", &fresh)], &inputs).unwrap();
        let e = check_outputs(&[("--out", &fresh), ("--animate", &fresh)], &inputs).unwrap_err();
        assert!(e.to_string().contains("is also --out"), "{e}");
    }

    #[test]
    fn unusable_folders_are_found_before_the_run() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("f");
        std::fs::write(&file, "x").unwrap();
        assert!(prepare_dir(&file.join("plots")).is_err());
        prepare_dir(&dir.path().join("a/b")).unwrap();
        assert_eq!(
            std::fs::read_dir(dir.path().join("a/b")).unwrap().count(),
            0
        );
    }
}
