//! Errors of the simulators and design tools.

use std::path::PathBuf;

/// Everything that can go wrong in `torso-sim`.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A parameter is out of its allowed range.
    #[error("`{name}`: expected {expected}, found {value}")]
    Param {
        /// The parameter's name (as on the command line where one exists).
        name: String,
        /// The value given.
        value: f64,
        /// What was expected.
        expected: String,
    },
    /// A textual argument could not be understood.
    #[error("`{name}`: {message}")]
    Argument {
        /// The argument's name.
        name: String,
        /// What is wrong with it.
        message: String,
    },
    /// The integrator gave up.
    #[error("integration failed at t = {t} s: {reason}")]
    Integration {
        /// Time reached.
        t: f64,
        /// Why it stopped.
        reason: String,
    },
    /// A sweep was stopped (Ctrl-C) before every run finished.
    #[error("interrupted after {done} of {total} runs")]
    Interrupted {
        /// Runs that finished.
        done: usize,
        /// Runs asked for.
        total: usize,
    },
    /// Reading a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A CSV cell (or row) is malformed.
    #[error("{path}: row {row} (line {line}), column `{column}`: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// Data row number, 1-based, not counting the header.
        row: u64,
        /// Line number in the file, 1-based (the header is line 1).
        line: u64,
        /// The column's header name.
        column: String,
        /// What is wrong.
        message: String,
    },
    /// The file as a whole does not hold what is needed.
    #[error("{path}: {message}")]
    Data {
        /// The file.
        path: PathBuf,
        /// What is missing or wrong.
        message: String,
    },
}

/// Checks that `value` is finite and satisfies `ok`, else a [`SimError::Param`].
pub(crate) fn check(
    name: &str,
    value: f64,
    expected: &str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), SimError> {
    if value.is_finite() && ok(value) {
        Ok(())
    } else {
        Err(SimError::Param {
            name: name.to_string(),
            value,
            expected: expected.to_string(),
        })
    }
}
