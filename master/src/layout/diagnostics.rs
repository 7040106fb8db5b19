//! Problems found in a layout, each with the file, line, element and
//! variable it is about, and the one collector that reading and checking
//! both report into.

use std::fmt;
use std::path::{Path, PathBuf};

use super::VarRef;

/// One problem in a layout: where it is and what it is about.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    pub file: PathBuf,
    pub line: Option<usize>,
    pub element: Option<String>,
    pub variable: Option<String>,
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ":")?;
        match (&self.element, &self.variable) {
            (Some(e), Some(v)) => write!(f, " element '{e}', variable '{v}':")?,
            (Some(e), None) => write!(f, " element '{e}':")?,
            (None, Some(v)) => write!(f, " variable '{v}':")?,
            (None, None) => {}
        }
        write!(f, " {}", self.message)
    }
}

/// All problems found in a layout (never empty).
#[derive(Debug, Clone)]
pub struct LayoutError(pub Vec<Diagnostic>);

impl fmt::Display for LayoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for LayoutError {}

/// Where a problem is: a line of the layout file, and the element and
/// variable it is about (when it is about one).
#[derive(Debug, Clone, Copy, Default)]
pub struct At<'a> {
    pub line: Option<usize>,
    pub element: Option<&'a str>,
    pub variable: Option<&'a str>,
}

impl<'a> At<'a> {
    /// A line of the file.
    pub fn line(line: usize) -> At<'a> {
        At {
            line: Some(line),
            ..At::default()
        }
    }

    /// The element and variable `r` names, at `line`.
    pub fn var(line: usize, r: &'a VarRef) -> At<'a> {
        At::line(line).element(&r.element).variable(&r.variable)
    }

    pub fn element(self, element: &'a str) -> At<'a> {
        At {
            element: Some(element),
            ..self
        }
    }

    pub fn variable(self, variable: &'a str) -> At<'a> {
        At {
            variable: Some(variable),
            ..self
        }
    }
}

/// Collects the problems of one layout file: errors (the layout cannot
/// run) and warnings (it runs, but the user should know).
#[derive(Debug)]
pub struct Diagnostics {
    file: PathBuf,
    errors: Vec<Diagnostic>,
    warnings: Vec<Diagnostic>,
}

impl Diagnostics {
    pub fn new(file: &Path) -> Diagnostics {
        Diagnostics {
            file: file.to_path_buf(),
            errors: Vec::new(),
            warnings: Vec::new(),
        }
    }

    fn diagnostic(&self, at: At<'_>, message: String) -> Diagnostic {
        Diagnostic {
            file: self.file.clone(),
            line: at.line,
            element: at.element.map(str::to_string),
            variable: at.variable.map(str::to_string),
            message,
        }
    }

    pub fn error(&mut self, at: At<'_>, message: impl Into<String>) {
        let d = self.diagnostic(at, message.into());
        self.errors.push(d);
    }

    pub fn warn(&mut self, at: At<'_>, message: impl Into<String>) {
        let d = self.diagnostic(at, message.into());
        self.warnings.push(d);
    }

    pub fn has_errors(&self) -> bool {
        !self.errors.is_empty()
    }

    /// Every error so far, as one [`LayoutError`].
    pub fn into_error(self) -> LayoutError {
        LayoutError(self.errors)
    }

    /// `value` and the warnings when no error was found, else every error.
    pub fn finish<T>(self, value: T) -> Result<(T, Vec<Diagnostic>), LayoutError> {
        if self.errors.is_empty() {
            Ok((value, self.warnings))
        } else {
            Err(LayoutError(self.errors))
        }
    }
}
