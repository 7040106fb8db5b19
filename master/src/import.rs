//! The one way the master opens FMUs for layouts: [`FmuSet`] opens each
//! FMU file once (unpacked and loaded), checks layouts against the opened
//! interfaces, and makes fresh instances for each run. `master run`,
//! `check`, `bench`, `sweep`, `freqresp` and the tests all go through it.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use crate::check;
use crate::fmu::{DEFAULT_CALL_LIMIT, Fmu, FmuError};
use crate::layout::{Layout, LayoutError};
use crate::resolved::Resolved;
use crate::slave::Slave;
use crate::supervise::HostedSlave;

/// Why instances could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The resolved layout names an FMU this set did not open (it was
    /// resolved with another set).
    #[error("{}: not opened", .0.display())]
    NotOpened(PathBuf),
    #[error("the master's own program (to host isolated FMUs): {0}")]
    HostProgram(#[source] std::io::Error),
    #[error("element '{element}': {source}")]
    Instantiate {
        element: String,
        #[source]
        source: FmuError,
    },
}

/// The FMUs opened so far, by path: each is unpacked and loaded once and
/// shared by all runs (every run makes its own instances).
pub struct FmuSet {
    fmus: HashMap<PathBuf, Arc<Fmu>>,
    /// The longest one FMU call may take (the watchdog's limit, when it
    /// runs: `fmu::guard::install`); `None`: no limit. An element's own
    /// `call_timeout` in the layout wins.
    pub call_limit: Option<Duration>,
    /// Host every element in a child process, not only those the layout
    /// marks `isolate="true"`.
    pub isolate_all: bool,
    /// The program that hosts an isolated FMU (`PROGRAM __host FMU NAME`):
    /// the master binary; `None`: this process's own executable.
    pub host_program: Option<PathBuf>,
}

impl Default for FmuSet {
    fn default() -> Self {
        FmuSet {
            fmus: HashMap::new(),
            call_limit: Some(DEFAULT_CALL_LIMIT),
            isolate_all: false,
            host_program: None,
        }
    }
}

impl FmuSet {
    /// The FMU at `path`, opened on first use.
    ///
    /// # Errors
    /// What [`Fmu::open`] fails with.
    pub fn open(&mut self, path: &Path) -> Result<Arc<Fmu>, FmuError> {
        if let Some(f) = self.fmus.get(path) {
            return Ok(Arc::clone(f));
        }
        let fmu = Fmu::open(path)?;
        self.fmus.insert(path.to_path_buf(), Arc::clone(&fmu));
        Ok(fmu)
    }

    /// Check `layout` against its FMUs (opening those not open yet).
    ///
    /// # Errors
    /// Every problem of the layout; an FMU that does not open is one, on
    /// its element.
    pub fn resolve(&mut self, layout: &Layout) -> Result<Resolved, LayoutError> {
        check::resolve(layout, &mut |p: &Path| {
            self.open(p)
                .map(|fmu| Arc::new(fmu.model_description().clone()))
        })
    }

    /// Read the layout file at `path`, let `adjust` change it (command-line
    /// overrides), and check it.
    ///
    /// # Errors
    /// Every problem of the file or of the adjusted layout.
    pub fn load(
        &mut self,
        path: &Path,
        adjust: impl FnOnce(&mut Layout),
    ) -> Result<Resolved, LayoutError> {
        let mut layout = Layout::load(path)?;
        adjust(&mut layout);
        self.resolve(&layout)
    }

    /// Fresh instances of every element of `resolved` (resolved with this
    /// set), in element order; `logging` turns the FMUs' logging on.
    ///
    /// # Errors
    /// The first element that cannot be instantiated.
    pub fn instantiate(
        &self,
        resolved: &Resolved,
        logging: bool,
    ) -> Result<Vec<Box<dyn Slave>>, ImportError> {
        resolved
            .elements
            .iter()
            .zip(&resolved.layout.elements)
            .map(|(e, spec)| {
                let fmu = self
                    .fmus
                    .get(&e.fmu)
                    .ok_or_else(|| ImportError::NotOpened(e.fmu.clone()))?;
                let limit = match spec.call_timeout {
                    Some(s) if s > 0.0 => Duration::try_from_secs_f64(s).ok(),
                    Some(_) => None,
                    None => self.call_limit,
                };
                if self.isolate_all || spec.isolate {
                    let program = match &self.host_program {
                        Some(p) => p.clone(),
                        None => std::env::current_exe().map_err(ImportError::HostProgram)?,
                    };
                    let md = Arc::new(fmu.model_description().clone());
                    let hosted = HostedSlave::spawn(&program, &e.fmu, &e.name, md, logging, limit)
                        .map_err(|source| ImportError::Instantiate {
                            element: e.name.clone(),
                            source,
                        })?;
                    return Ok(Box::new(hosted) as Box<dyn Slave>);
                }
                let mut slave = fmu.instantiate(&e.name, logging).map_err(|source| {
                    ImportError::Instantiate {
                        element: e.name.clone(),
                        source,
                    }
                })?;
                slave.set_call_limit(limit);
                Ok(Box::new(slave) as Box<dyn Slave>)
            })
            .collect()
    }
}
