//! The unpack cache: a `.fmu` archive is unpacked once, into a folder
//! named by the SHA-256 of the archive's bytes, and every later run (and
//! every process: the sweep's cases, isolated hosts) loads it from there.
//! No run leaves a temporary folder behind, whatever ends it, and opening
//! an FMU costs a hash instead of an unzip.
//!
//! The cache is `$MASTER_FMU_CACHE`, else `$XDG_CACHE_HOME/sowing-fmi/fmu`,
//! else `~/.cache/sowing-fmi/fmu`. An archive is unpacked into a
//! `.unpack-*` folder beside its entry and renamed into place when
//! complete (atomic: a half-unpacked entry is never seen; of two processes
//! unpacking one archive at once, the first rename wins and the other
//! uses it). `.unpack-*` folders of a process that died while unpacking
//! are removed after an hour. Entries are never changed; deleting the
//! cache folder is always safe between runs.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::Duration;

use sha2::{Digest, Sha256};

use super::FmuError;
use super::archive::{ExtractLimits, extract_fmu_in};

/// The cache folder (see the module documentation); `None` without a home.
pub fn cache_dir() -> Option<PathBuf> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    if let Some(d) = var("MASTER_FMU_CACHE") {
        return Some(d);
    }
    let base = var("XDG_CACHE_HOME").or_else(|| var("HOME").map(|h| h.join(".cache")))?;
    Some(base.join("sowing-fmi").join("fmu"))
}

/// The hex SHA-256 of a file's bytes.
fn digest(path: &Path) -> std::io::Result<String> {
    let mut file = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// The folder holding `archive` unpacked, in `cache` (created when
/// missing).
pub fn unpacked(archive: &Path, cache: &Path, limits: &ExtractLimits) -> Result<PathBuf, FmuError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| FmuError::Io { path, source }
    };
    let hash = digest(archive).map_err(io(archive))?;
    let entry = cache.join(&hash);
    if entry.is_dir() {
        return Ok(entry);
    }
    std::fs::create_dir_all(cache).map_err(io(cache))?;
    remove_stale(cache);
    let tmp = extract_fmu_in(archive, limits, cache)?;
    match std::fs::rename(tmp.path(), &entry) {
        Ok(()) => {
            // renamed away: nothing left for the TempDir to delete
            let _ = tmp.keep();
            Ok(entry)
        }
        // another process was faster: use its entry (ours is deleted)
        Err(_) if entry.is_dir() => Ok(entry),
        Err(source) => Err(FmuError::Io {
            path: entry,
            source,
        }),
    }
}

/// Remove `.unpack-*` folders older than an hour (left by a process that
/// died while unpacking).
fn remove_stale(cache: &Path) {
    let Ok(entries) = std::fs::read_dir(cache) else {
        return;
    };
    for e in entries.flatten() {
        let stale = e.file_name().to_string_lossy().starts_with(".unpack-")
            && e.metadata()
                .and_then(|m| m.modified())
                .ok()
                .and_then(|t| t.elapsed().ok())
                .is_some_and(|age| age > Duration::from_secs(3600));
        if stale {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}
