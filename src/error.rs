//! Error types of the library. A config error names the key and the allowed range.

use std::path::PathBuf;

/// Everything that can go wrong in brittle.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad setting; the message names the dotted key and what is allowed.
    #[error("invalid setting `{key}`: {msg}")]
    Config {
        /// Dotted config key, e.g. `impact.f_max`.
        key: String,
        /// What is wrong and what is allowed.
        msg: String,
    },
    /// The state of a run went NaN or infinite.
    #[error("the run went unstable: displacements or velocities became non-finite between step {last_finite} and step {step} (state is checked at every observation; try a smaller run.dt or impact.f_max)")]
    NonFinite {
        /// The step at which it was found.
        step: u32,
        /// The last step at which the state was seen finite.
        last_finite: u32,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// GPU adapter, device or validation failure.
    #[error("GPU engine: {0}")]
    Gpu(String),
    /// A run or study stopped on request (a [`crate::engine::Stop`]) before it finished.
    #[error("interrupted before the end (finished study runs are kept; running again resumes)")]
    Interrupted,
    /// Anything else, with a message for the user.
    #[error("{0}")]
    Other(String),
}

impl Error {
    /// Shorthand for a config error.
    pub fn config(key: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Config {
            key: key.into(),
            msg: msg.into(),
        }
    }

    /// Shorthand for an I/O error on a path.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// Exit code for the command line: 2 for bad input, 1 for failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Config { .. } => 2,
            _ => 1,
        }
    }
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A number as a message shows it: plainly at ordinary magnitudes, with an exponent
/// otherwise (`1e300`, not three hundred digits).
pub fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || (1e-4..1e9).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
