//! Reading what `bedload analyze` is given: plain-text columns, with the file and line of a bad value.

use std::path::Path;

/// What went wrong, with the file and (where there is one) the line.
#[derive(Debug, thiserror::Error)]
#[error("{path}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct AnalyzeError {
    /// The file.
    pub path: String,
    /// The line, when the error is on one.
    pub line: Option<usize>,
    /// What is wrong and what is expected.
    pub message: String,
}

pub(super) fn error(path: &Path, line: Option<usize>, message: impl Into<String>) -> AnalyzeError {
    AnalyzeError { path: path.display().to_string(), line, message: message.into() }
}

pub(super) fn read(path: &Path) -> Result<String, AnalyzeError> {
    std::fs::read_to_string(path).map_err(|e| error(path, None, format!("cannot read: {e}")))
}

/// One number per line (blank lines skipped); `integers` also requires non-negative integers.
pub(super) fn read_column(path: &Path, integers: bool) -> Result<Vec<f64>, AnalyzeError> {
    let text = read(path)?;
    let mut values = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let value = if integers {
            line.parse::<u64>().map(|v| v as f64).map_err(|_| {
                error(path, Some(k + 1), format!("`{line}` is not a non-negative integer (one count of crossings per line)"))
            })?
        } else {
            line.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| error(path, Some(k + 1), format!("`{line}` is not a finite number ≥ 0")))?
        };
        values.push(value);
    }
    if values.is_empty() {
        return Err(error(path, None, "no values: the file is empty"));
    }
    Ok(values)
}
