//! Errors in the user's input. Every one of them ends `sweep` with exit status 2 and a single line
//! on stderr that names the offending value (interfaces.md); run failures are other error types.

/// Bad input: a spec file, an option, a database that is not ours, an engine that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// A study definition that cannot be read, parsed or validated. `message` names the key and
    /// the value, `path` the file.
    #[error("{path}: {message}")]
    Spec {
        /// The TOML file.
        path: String,
        /// What is wrong, on one line.
        message: String,
    },
    /// A command-line option with a value that cannot be used.
    #[error("{0}")]
    Option(String),
    /// A database path that does not exist or is not a sweep database.
    #[error("{0}")]
    Database(String),
    /// The `impact` binary is missing or does not answer `version --json`.
    #[error("{0}")]
    Engine(String),
}
