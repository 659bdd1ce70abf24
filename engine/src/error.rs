//! Typed errors of the engine library. Binaries map them to exit codes:
//! [`ParamError`] and input errors are the user's (exit 2), the rest are failures while running (exit 1).

use thiserror::Error;

/// A parameter that is not physical or not usable, with the name of the offending field.
#[derive(Debug, Clone, Error, PartialEq)]
#[error("invalid {field}: {reason}")]
pub struct ParamError {
    /// The parameter's name as the user spells it (field or CLI option).
    pub field: &'static str,
    /// What is wrong with it, including the value.
    pub reason: String,
}

impl ParamError {
    /// A new error for `field`.
    pub fn new(field: &'static str, reason: impl Into<String>) -> Self {
        Self { field, reason: reason.into() }
    }
}

/// Everything that can go wrong in the engine.
#[derive(Debug, Error)]
pub enum EngineError {
    /// A non-physical or unusable parameter (user error).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A malformed or unusable input file (user error).
    #[error("{path}: {reason}")]
    Input {
        /// The file.
        path: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The state became non-finite or unphysical during a run.
    #[error("step {step}: grain {grain}: {cause}")]
    Unstable {
        /// The step at which it was detected.
        step: u64,
        /// The grain's id.
        grain: u64,
        /// What was detected.
        cause: String,
    },
    /// File-system trouble while running.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
}

impl EngineError {
    /// True for errors caused by the user's input (exit status 2), false for run failures (1).
    pub fn is_user_error(&self) -> bool {
        matches!(self, EngineError::Param(_) | EngineError::Input { .. })
    }

    /// Wraps an I/O error with what was being done.
    pub fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        EngineError::Io { context: context.into(), source }
    }
}

/// A command-line usage message (as clap renders it) on one line: its message with the lines that
/// name the values (e.g. the missing required options, which clap lists below its first line),
/// without the usage block and the help footer. Shared by `impact` and `sweep`, whose bad-input
/// errors are one line each (DEVELOPERS.md).
pub fn one_line_usage(rendered: &str) -> String {
    let mut out = String::new();
    for l in rendered
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("For more information") && !l.starts_with("Usage:"))
        .map(|l| l.strip_prefix("error: ").unwrap_or(l))
    {
        if !out.is_empty() {
            out += if out.ends_with(':') { " " } else { "; " };
        }
        out += l;
    }
    if out.is_empty() { "invalid arguments".into() } else { out }
}
