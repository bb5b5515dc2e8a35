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

/// The same warnings as `warnings`, one line for each message a file repeats: the first place
/// it was found, with how many lines said it and where the first few are (`face has no area;
/// dropped (200 such lines; first at lines 12, 40, 77)`), so 200 zero-area faces make one line.
/// Order is kept by each message's first place.
pub fn summarize(warnings: Vec<InputError>) -> Vec<InputError> {
    const SHOWN: usize = 3;
    let mut order: Vec<(PathBuf, String)> = Vec::new();
    let mut places: std::collections::HashMap<(PathBuf, String), Vec<InputError>> =
        std::collections::HashMap::new();
    for warning in warnings {
        let key = (warning.path.clone(), warning.message.clone());
        let found = places.entry(key.clone()).or_default();
        if found.is_empty() {
            order.push(key);
        }
        found.push(warning);
    }
    order
        .into_iter()
        .filter_map(|key| {
            let mut found = places.remove(&key)?;
            let count = found.len();
            let mut first = found.swap_remove(0);
            if count > 1 {
                let mut lines: Vec<usize> = std::iter::once(&first)
                    .chain(found.iter())
                    .filter_map(|w| w.line)
                    .collect();
                lines.sort_unstable();
                lines.dedup();
                let shown: Vec<String> = lines.iter().take(SHOWN).map(|l| l.to_string()).collect();
                first.line = lines.first().copied().or(first.line);
                first.message = if shown.is_empty() {
                    format!("{} ({count} times)", first.message)
                } else {
                    format!(
                        "{} ({count} such lines; first at lines {})",
                        first.message,
                        shown.join(", ")
                    )
                };
            }
            Some(first)
        })
        .collect()
}

/// Why a scene did not load: every error found, in the order found, and the warnings found
/// beside them, so one run tells the user everything (errors first).
#[derive(Debug, Clone, PartialEq, Default, thiserror::Error)]
pub struct Problems {
    pub errors: Vec<InputError>,
    pub warnings: Vec<InputError>,
}

impl Problems {
    /// Every diagnostic line, errors first.
    pub fn diagnostics(&self) -> Vec<String> {
        let errors = self.errors.iter().map(|e| e.diagnostic(Severity::Error));
        let warnings = self
            .warnings
            .iter()
            .map(|w| w.diagnostic(Severity::Warning));
        errors.chain(warnings).collect()
    }
}

impl fmt::Display for Problems {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diagnostics().join("\n"))
    }
}

impl From<Vec<InputError>> for Problems {
    fn from(errors: Vec<InputError>) -> Self {
        Self {
            errors,
            warnings: Vec::new(),
        }
    }
}

impl From<InputError> for Problems {
    fn from(error: InputError) -> Self {
        vec![error].into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_warning_many_lines_repeat_is_one_line_with_its_count_and_first_places() {
        let at = |line, message: &str| InputError::at_line(Path::new("capsule.obj"), line, message);
        let warnings = vec![
            at(77, "face has no area; dropped"),
            at(12, "face has no area; dropped"),
            InputError::new(Path::new("a.mtl"), "'d': phong does not draw it"),
            at(40, "face has no area; dropped"),
            at(90, "face has no area; dropped"),
            at(5, "s takes a smoothing group number"),
        ];
        let lines: Vec<String> = summarize(warnings)
            .iter()
            .map(ToString::to_string)
            .collect();
        assert_eq!(
            lines,
            [
                "capsule.obj:12: face has no area; dropped (4 such lines; first at lines 12, 40, 77)",
                "a.mtl: 'd': phong does not draw it",
                "capsule.obj:5: s takes a smoothing group number",
            ]
        );
    }
}
