//! Loading FMI 2.0 co-simulation FMUs as [`Slave`](crate::slave::Slave)s.
//!
//! - [`archive`]: unpacking a `.fmu` (zip) safely into a folder;
//! - [`cache`]: the content-addressed unpack cache (one folder per
//!   archive's SHA-256, shared by every run and process);
//! - [`guard`]: what a crash, an `exit()` or a hang inside an FMU call
//!   leaves (a message naming element, call and time; a watchdog);
//! - [`binding`]: the table of `fmi2*` functions resolved from
//!   `binaries/linux64/<modelIdentifier>.so` (C types from `fmi2-sys`);
//! - [`instance`]: one instance ([`FmuSlave`]) and the one path every call
//!   into it takes;
//! - [`logging`]: the logger callback, the instance's log and its quoting
//!   in errors ([`LogMessage`]);
//! - [`state`]: FMU states ([`FmuState`]);
//! - [`info`]: the text of `master info FMU`.
//!
//! Any FMU that follows the standard loads, not only this project's: the
//! tests build their own small FMUs in C (tests/fixtures).
//!
//! `unsafe` code lives in `binding`, `guard`, `instance`, `logging` and
//! `state` only; the rest of the crate denies it.

mod archive;
#[allow(unsafe_code)]
mod binding;
pub mod cache;
#[allow(unsafe_code)]
pub mod guard;
mod info;
#[allow(unsafe_code)]
mod instance;
#[allow(unsafe_code)]
mod logging;
#[allow(unsafe_code)]
mod state;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2_schema::ModelDescription;

pub use archive::{ExtractLimits, extract_fmu};
pub use fmi2_sys::Status;
pub use info::info_text;
pub use instance::{DEFAULT_CALL_LIMIT, FmuSlave};
pub use logging::{LOG_STREAM_BYTES, LogMessage, stream_note};
pub use state::FmuState;

/// Anything that can go wrong while opening or instantiating an FMU. Every
/// message names the file it is about; the cause (I/O, zip, XML, dynamic
/// loader) is also kept as the error's source.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{archive}: not a readable .fmu (zip) archive: {source}")]
    Zip {
        archive: PathBuf,
        #[source]
        source: zip::result::ZipError,
    },
    #[error("{archive}: refused entry '{entry}': {reason}")]
    UnsafeEntry {
        archive: PathBuf,
        entry: String,
        reason: String,
    },
    #[error("{archive}: archive too large: {message}")]
    TooLarge { archive: PathBuf, message: String },
    #[error("{path}: no modelDescription.xml in the FMU")]
    MissingModelDescription { path: PathBuf },
    #[error("{path}: modelDescription.xml: not UTF-8: {source}")]
    NotUtf8 {
        path: PathBuf,
        #[source]
        source: std::string::FromUtf8Error,
    },
    #[error("{path}: {source}")]
    ModelDescription {
        path: PathBuf,
        #[source]
        source: fmi2_schema::SchemaError,
    },
    #[error("{path}: the FMU does not support co-simulation (no <CoSimulation> element)")]
    NoCoSimulation { path: PathBuf },
    #[error("{path}: {source}")]
    BadIdentifier {
        path: PathBuf,
        #[source]
        source: InvalidIdentifier,
    },
    #[error("{path}: no binary for this platform: {binary} does not exist")]
    MissingBinary { path: PathBuf, binary: PathBuf },
    #[error("{binary}: cannot load the shared library: {source}")]
    Load {
        binary: PathBuf,
        #[source]
        source: libloading::Error,
    },
    #[error("{binary}: missing FMI 2.0 function(s): {}", .functions.join(", "))]
    MissingFunctions {
        binary: PathBuf,
        functions: Vec<String>,
    },
    #[error("{binary}: {function} returned '{found}', expected '{expected}'")]
    Incompatible {
        binary: PathBuf,
        function: &'static str,
        found: String,
        expected: &'static str,
    },
    #[error("{path}: fmi2Instantiate of '{instance}' failed{}", fmt_log(.log))]
    Instantiate {
        path: PathBuf,
        instance: String,
        log: String,
    },
}

/// A `modelIdentifier` that is not a plain file name (it names the binary).
#[derive(Debug, Clone, thiserror::Error)]
#[error("modelIdentifier '{0}' is not a valid file name")]
pub struct InvalidIdentifier(pub String);

fn fmt_log(log: &str) -> String {
    if log.is_empty() {
        String::new()
    } else {
        format!(": {log}")
    }
}

/// Where the FMU's files are: the unpack cache's folder of the archive, a
/// temporary folder (deleted on drop; only without a cache folder) or the
/// user's own folder.
#[derive(Debug)]
enum Unpacked {
    Cached(PathBuf),
    Temp(tempfile::TempDir),
    Folder(PathBuf),
}

impl Unpacked {
    /// The files of the FMU at `path` (a `.fmu` archive, unpacked into a
    /// temporary folder, or an unpacked folder) and its modelDescription.
    fn open(path: &Path) -> Result<(Unpacked, ModelDescription), FmuError> {
        let meta = std::fs::metadata(path).map_err(|source| FmuError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let limits = ExtractLimits::default();
        let unpacked = if meta.is_dir() {
            Unpacked::Folder(path.to_path_buf())
        } else {
            match cache::cache_dir() {
                Some(dir) => Unpacked::Cached(cache::unpacked(path, &dir, &limits)?),
                None => Unpacked::Temp(extract_fmu(path, &limits)?),
            }
        };
        let md = read_model_description(path, unpacked.dir())?;
        Ok((unpacked, md))
    }

    fn dir(&self) -> &Path {
        match self {
            Unpacked::Temp(t) => t.path(),
            Unpacked::Cached(p) | Unpacked::Folder(p) => p,
        }
    }
}

/// An opened FMU: its unpacked files, its interface and its loaded binary.
/// Shared (`Arc`) by all its instances.
pub struct Fmu {
    path: PathBuf,
    // Field order matters: the library must be unloaded before the folder
    // holding it is deleted, and fields drop in declaration order.
    binding: Arc<binding::Binding>,
    unpacked: Unpacked,
    model_description: ModelDescription,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("path", &self.path)
            .field("unpacked", &self.unpacked.dir())
            .field("model", &self.model_description.model_name)
            .finish()
    }
}

impl Fmu {
    /// Open a `.fmu` archive (unpacked into a temporary folder) or an
    /// unpacked FMU folder: read its modelDescription.xml and load its
    /// co-simulation binary for linux64.
    ///
    /// # Errors
    /// An [`FmuError`] naming the file: unreadable or unsafe archive,
    /// missing or malformed modelDescription.xml, no co-simulation, no
    /// binary for this platform, a library that does not load or lacks
    /// FMI 2.0 functions.
    pub fn open(path: &Path) -> Result<Arc<Fmu>, FmuError> {
        let (unpacked, model_description) = Unpacked::open(path)?;
        let cs =
            model_description
                .co_simulation
                .as_ref()
                .ok_or_else(|| FmuError::NoCoSimulation {
                    path: path.to_path_buf(),
                })?;
        let binary = binary_path(unpacked.dir(), &cs.model_identifier).map_err(|source| {
            FmuError::BadIdentifier {
                path: path.to_path_buf(),
                source,
            }
        })?;
        if !binary.is_file() {
            return Err(FmuError::MissingBinary {
                path: path.to_path_buf(),
                binary,
            });
        }
        let binding = Arc::new(binding::Binding::load(&binary)?);
        Ok(Arc::new(Fmu {
            path: path.to_path_buf(),
            binding,
            unpacked,
            model_description,
        }))
    }

    /// The FMU's interface, as read from its modelDescription.xml.
    pub fn model_description(&self) -> &ModelDescription {
        &self.model_description
    }

    /// The path the FMU was opened from (archive or folder).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The folder holding the unpacked FMU.
    pub fn unpacked_dir(&self) -> &Path {
        self.unpacked.dir()
    }

    /// The `file://` URI of the unpacked `resources/` folder, as passed to
    /// fmi2Instantiate.
    pub fn resource_uri(&self) -> String {
        file_uri(&self.unpacked.dir().join("resources"))
    }

    /// Create one co-simulation instance. Several instances of one FMU may
    /// live at once (unless the FMU declares
    /// `canBeInstantiatedOnlyOncePerProcess`).
    pub fn instantiate(
        self: &Arc<Self>,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<FmuSlave, FmuError> {
        FmuSlave::new(Arc::clone(self), instance_name, logging_on)
    }

    /// The loaded shared library (`binaries/linux64/<id>.so`).
    pub fn binary_path(&self) -> &Path {
        &self.binding.binary
    }

    pub(crate) fn binding(&self) -> &Arc<binding::Binding> {
        &self.binding
    }
}

/// Read and parse `<dir>/modelDescription.xml`; errors name `path` (what the
/// user gave).
fn read_model_description(path: &Path, dir: &Path) -> Result<ModelDescription, FmuError> {
    let file = dir.join("modelDescription.xml");
    let text = match std::fs::read(&file) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(FmuError::MissingModelDescription {
                path: path.to_path_buf(),
            });
        }
        Err(source) => return Err(FmuError::Io { path: file, source }),
    };
    let text = decode_xml(text).map_err(|source| FmuError::NotUtf8 {
        path: path.to_path_buf(),
        source,
    })?;
    ModelDescription::from_xml(&text).map_err(|source| FmuError::ModelDescription {
        path: path.to_path_buf(),
        source,
    })
}

/// The document as text: UTF-8 (with or without a byte order mark), or
/// ISO-8859-1 / Latin-1 when the XML declaration says so (some exporters
/// write that).
fn decode_xml(bytes: Vec<u8>) -> Result<String, std::string::FromUtf8Error> {
    let bytes = match bytes.strip_prefix(b"\xEF\xBB\xBF") {
        Some(rest) => rest.to_vec(),
        None => bytes,
    };
    let head = &bytes[..bytes.len().min(200)];
    let declaration = match head.iter().position(|&b| b == b'>') {
        Some(end) if head.starts_with(b"<?xml") => {
            String::from_utf8_lossy(&head[..end]).to_ascii_lowercase()
        }
        _ => String::new(),
    };
    if declaration.contains("iso-8859-1") || declaration.contains("latin1") {
        // Latin-1 maps each byte to the code point of the same value.
        return Ok(bytes.iter().map(|&b| b as char).collect());
    }
    String::from_utf8(bytes)
}

/// The binary's path inside the FMU, `binaries/linux64/<id>.so`.
fn binary_relative(model_identifier: &str) -> PathBuf {
    Path::new("binaries")
        .join(binding::PLATFORM)
        .join(format!("{model_identifier}{}", binding::LIB_SUFFIX))
}

/// `<dir>/binaries/linux64/<id>.so`, refusing identifiers that are not
/// plain file names.
fn binary_path(dir: &Path, model_identifier: &str) -> Result<PathBuf, InvalidIdentifier> {
    if model_identifier.is_empty()
        || model_identifier.contains(['/', '\\', '\0'])
        || model_identifier.starts_with('.')
    {
        return Err(InvalidIdentifier(model_identifier.to_string()));
    }
    Ok(dir.join(binary_relative(model_identifier)))
}

/// A `file://` URI for an absolute path, percent-encoding every byte outside
/// RFC 3986's unreserved set (and `/`).
pub fn file_uri(path: &Path) -> String {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(path))
            .unwrap_or_else(|_| path.to_path_buf())
    };
    let mut uri = String::from("file://");
    #[cfg(unix)]
    let bytes = {
        use std::os::unix::ffi::OsStrExt;
        abs.as_os_str().as_bytes().to_vec()
    };
    #[cfg(not(unix))]
    let bytes = abs.to_string_lossy().replace('\\', "/").into_bytes();
    for b in bytes {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_percent_encodes() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/ü%/resources")),
            "file:///tmp/a%20b/%C3%BC%25/resources"
        );
    }

    #[test]
    fn latin1_and_byte_order_mark_are_decoded() {
        let latin1 = b"<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?><a d=\"\xFC\"/>".to_vec();
        assert!(decode_xml(latin1).unwrap().ends_with("<a d=\"\u{fc}\"/>"));
        let bom = b"\xEF\xBB\xBF<a/>".to_vec();
        assert_eq!(decode_xml(bom).unwrap(), "<a/>");
        assert!(decode_xml(b"<a d=\"\xFC\"/>".to_vec()).is_err());
    }

    #[test]
    fn binary_path_refuses_odd_identifiers() {
        assert!(binary_path(Path::new("/x"), "../evil").is_err());
        assert!(binary_path(Path::new("/x"), "").is_err());
        assert_eq!(
            binary_path(Path::new("/x"), "Osc").unwrap(),
            Path::new("/x/binaries/linux64/Osc.so")
        );
    }
}
