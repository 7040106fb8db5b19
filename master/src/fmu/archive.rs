//! Unpacking a `.fmu` (a zip archive) into a folder, refusing anything
//! that could write outside it or exhaust the disk.

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Component, Path, PathBuf};

use super::FmuError;

/// Bounds on what one archive may unpack to.
#[derive(Debug, Clone)]
pub struct ExtractLimits {
    /// Total uncompressed bytes of all entries.
    pub max_total_size: u64,
    /// Number of entries (files and folders).
    pub max_entries: usize,
}

impl Default for ExtractLimits {
    fn default() -> Self {
        ExtractLimits {
            max_total_size: 2 << 30, // 2 GiB
            max_entries: 100_000,
        }
    }
}

const S_IFMT: u32 = 0o170_000;
const S_IFLNK: u32 = 0o120_000;
const S_IFREG: u32 = 0o100_000;
const S_IFDIR: u32 = 0o040_000;

/// Unpack `archive` into a new temporary folder (deleted when the returned
/// `TempDir` drops). Entries with `..`, absolute paths, drive or UNC
/// prefixes, NUL bytes, symbolic links or special files are refused, as are
/// archives past `limits` and entries that hold more bytes than they
/// declare (the limits count the bytes actually written); every error
/// names the archive and the entry.
pub fn extract_fmu(archive: &Path, limits: &ExtractLimits) -> Result<tempfile::TempDir, FmuError> {
    extract_fmu_in(archive, limits, &std::env::temp_dir())
}

/// [`extract_fmu`] into a new folder inside `parent` (`.unpack-*`).
pub(super) fn extract_fmu_in(
    archive: &Path,
    limits: &ExtractLimits,
    parent: &Path,
) -> Result<tempfile::TempDir, FmuError> {
    let file = File::open(archive).map_err(|source| FmuError::Io {
        path: archive.to_path_buf(),
        source,
    })?;
    let zip_err = |source| FmuError::Zip {
        archive: archive.to_path_buf(),
        source,
    };
    let mut zip = zip::ZipArchive::new(std::io::BufReader::new(file)).map_err(zip_err)?;
    if zip.len() > limits.max_entries {
        return Err(FmuError::TooLarge {
            archive: archive.to_path_buf(),
            message: format!("{} entries, the limit is {}", zip.len(), limits.max_entries),
        });
    }

    // First pass: check every entry's name, kind and declared size before
    // writing anything.
    let mut plan = Vec::with_capacity(zip.len());
    let mut declared: u64 = 0;
    for i in 0..zip.len() {
        let entry = zip.by_index_raw(i).map_err(zip_err)?;
        let name = String::from_utf8_lossy(entry.name_raw()).into_owned();
        let refuse = |reason: &str| FmuError::UnsafeEntry {
            archive: archive.to_path_buf(),
            entry: name.clone(),
            reason: reason.to_string(),
        };
        let relative = safe_relative_path(entry.name_raw()).map_err(&refuse)?;
        let is_dir = entry.is_dir();
        if let Some(mode) = entry.unix_mode() {
            match mode & S_IFMT {
                S_IFLNK => return Err(refuse("symbolic links are not allowed in an FMU")),
                0 | S_IFREG | S_IFDIR => {}
                _ => return Err(refuse("special files are not allowed in an FMU")),
            }
        }
        declared = declared.saturating_add(entry.size());
        if declared > limits.max_total_size {
            return Err(FmuError::TooLarge {
                archive: archive.to_path_buf(),
                message: format!(
                    "uncompressed size exceeds {} bytes (at entry '{name}')",
                    limits.max_total_size
                ),
            });
        }
        plan.push((i, name, relative, is_dir, entry.size()));
    }

    let dir = tempfile::Builder::new()
        .prefix(".unpack-")
        .tempdir_in(parent)
        .map_err(|source| FmuError::Io {
            path: parent.to_path_buf(),
            source,
        })?;
    let mut written: u64 = 0;
    for (i, name, relative, is_dir, declared) in plan {
        let target = dir.path().join(&relative);
        let io_err = |source| FmuError::Io {
            path: PathBuf::from(format!("{}: entry '{name}'", archive.display())),
            source,
        };
        if is_dir {
            std::fs::create_dir_all(&target).map_err(io_err)?;
            continue;
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(io_err)?;
        }
        let mut entry = zip.by_index(i).map_err(zip_err)?;
        let mut out = File::create(&target).map_err(io_err)?;
        // Do not trust the declared sizes: read at most the declared size
        // (or what is left of the budget) plus one byte, and refuse if
        // that byte arrives.
        let budget = limits.max_total_size - written;
        let allowed = declared.min(budget);
        let n = std::io::copy(&mut (&mut entry).take(allowed + 1), &mut out).map_err(io_err)?;
        out.flush().map_err(io_err)?;
        written += n;
        if n > declared {
            return Err(FmuError::UnsafeEntry {
                archive: archive.to_path_buf(),
                entry: name,
                reason: format!("it holds more than the {declared} bytes it declares"),
            });
        }
        if n > budget {
            return Err(FmuError::TooLarge {
                archive: archive.to_path_buf(),
                message: format!(
                    "uncompressed size exceeds {} bytes (at entry '{name}')",
                    limits.max_total_size
                ),
            });
        }
    }
    Ok(dir)
}

/// The entry name as a relative path that stays inside the extraction
/// folder, or why it does not.
fn safe_relative_path(raw: &[u8]) -> Result<PathBuf, &'static str> {
    if raw.contains(&0) {
        return Err("the name contains a NUL byte");
    }
    let name = std::str::from_utf8(raw).map_err(|_| "the name is not UTF-8")?;
    if name.starts_with('/') || name.starts_with('\\') {
        return Err("absolute paths are not allowed");
    }
    let b = name.as_bytes();
    if b.len() >= 2 && b[0].is_ascii_alphabetic() && b[1] == b':' {
        return Err("Windows drive prefixes are not allowed");
    }
    let mut out = PathBuf::new();
    for part in name.split(['/', '\\']) {
        match part {
            "" | "." => {}
            ".." => return Err("the path escapes the extraction folder ('..')"),
            p if p.contains(':') => return Err("':' is not allowed in a path component"),
            p => out.push(p),
        }
    }
    // Belt and braces: what we built must be plain normal components.
    if out.components().any(|c| !matches!(c, Component::Normal(_))) {
        return Err("the path escapes the extraction folder");
    }
    if out.as_os_str().is_empty() {
        return Err("empty entry name");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_are_checked() {
        assert_eq!(
            safe_relative_path(b"binaries/linux64/a.so").unwrap(),
            Path::new("binaries/linux64/a.so")
        );
        assert_eq!(safe_relative_path(b"./a/./b").unwrap(), Path::new("a/b"));
        for bad in [
            &b"../evil"[..],
            b"a/../../evil",
            b"/abs",
            b"\\abs",
            b"C:/x",
            b"c:evil",
            b"a\\..\\..\\evil",
            b"a\0b",
            b"",
            b"./",
        ] {
            assert!(
                safe_relative_path(bad).is_err(),
                "{:?} accepted",
                String::from_utf8_lossy(bad)
            );
        }
    }
}
