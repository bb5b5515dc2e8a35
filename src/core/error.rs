//! Errors about input files: every one names the file, the line and column where known, and
//! what is wrong. Loading collects them so `phong check` can print them all at once.

use std::fmt;
use std::path::{Path, PathBuf};

/// One problem found in one input file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct InputError {
    pub path: PathBuf,
    /// 1-based line, where the problem sits on one.
    pub line: Option<usize>,
    /// 1-based column, where known.
    pub column: Option<usize>,
    pub message: String,
}

impl InputError {
    pub fn new(path: &Path, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            line: None,
            column: None,
            message: message.into(),
        }
    }

    pub fn at_line(path: &Path, line: usize, message: impl Into<String>) -> Self {
        Self {
            line: Some(line),
            ..Self::new(path, message)
        }
    }
}

impl InputError {
    /// `FILE:LINE:COL`, as much of it as is known.
    pub fn location(&self) -> String {
        let mut at = self.path.display().to_string();
        if let Some(line) = self.line {
            at.push_str(&format!(":{line}"));
            if let Some(column) = self.column {
                at.push_str(&format!(":{column}"));
            }
        }
        at
    }

    /// The line phong prints for it: `FILE:LINE:COL: error: message`, the form compilers
    /// use, so that editors and terminals jump to the place.
    pub fn diagnostic(&self, severity: Severity) -> String {
        format!("{}: {severity}: {}", self.location(), self.message)
    }
}

/// How bad a problem is: an error stops the scene loading, a warning does not.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    Error,
    Warning,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Error => "error",
            Self::Warning => "warning",
        })
    }
}

/// The log target of diagnostics that are already whole lines ([`InputError::diagnostic`]):
/// the binary's logger prints them as they are.
pub const DIAGNOSTICS: &str = "phong::diagnostics";

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.location(), self.message)
    }
}

/// Every problem found while loading a scene, in the order found.
#[derive(Debug, Clone, PartialEq, Default, thiserror::Error)]
pub struct Problems(pub Vec<InputError>);

impl fmt::Display for Problems {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, problem) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            f.write_str(&problem.diagnostic(Severity::Error))?;
        }
        Ok(())
    }
}

impl From<InputError> for Problems {
    fn from(error: InputError) -> Self {
        Self(vec![error])
    }
}
