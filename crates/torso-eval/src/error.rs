//! Error types: [`DataError`] for problems found in in-memory samples (pointing at a sample
//! index and a column) and [`EvalError`] for problems in files (naming the file, the row, its
//! line number and the column).

use std::fmt;
use std::path::PathBuf;

/// A problem in in-memory data, located by sample index (0-based) and column name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{message}", describe(*.index, column.as_deref()))]
pub struct DataError {
    /// 0-based index of the offending sample, if one is to blame.
    pub index: Option<usize>,
    /// The column (field) to blame, if any.
    pub column: Option<String>,
    /// What is wrong.
    pub message: String,
}

fn describe(index: Option<usize>, column: Option<&str>) -> String {
    match (index, column) {
        (Some(i), Some(c)) => format!("sample {i}, `{c}`: "),
        (Some(i), None) => format!("sample {i}: "),
        (None, Some(c)) => format!("`{c}`: "),
        (None, None) => String::new(),
    }
}

impl DataError {
    /// A problem with the whole data set.
    pub fn whole(message: impl Into<String>) -> Self {
        DataError {
            index: None,
            column: None,
            message: message.into(),
        }
    }

    /// A problem in one cell.
    pub fn at(index: usize, column: &str, message: impl Into<String>) -> Self {
        DataError {
            index: Some(index),
            column: Some(column.to_string()),
            message: message.into(),
        }
    }
}

/// Where in a CSV file a problem is. Rows count data rows from 1 (the header is row 0);
/// `line` is the line number in the file (the header is usually line 1).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Location {
    /// Data row (1-based), if one is to blame.
    pub row: Option<usize>,
    /// Line number in the file of that row.
    pub line: Option<u64>,
    /// Column name, if one is to blame.
    pub column: Option<String>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.row, self.line) {
            (Some(r), Some(l)) => write!(f, "row {r} (line {l})")?,
            (Some(r), None) => write!(f, "row {r}")?,
            _ => {}
        }
        if let Some(c) = &self.column {
            if self.row.is_some() {
                write!(f, ", ")?;
            }
            write!(f, "column `{c}`")?;
        }
        if self.row.is_some() || self.column.is_some() {
            write!(f, ": ")?;
        }
        Ok(())
    }
}

/// An error reading or evaluating input files.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The file could not be read.
    #[error("{}: {error}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error (shown in the message, not repeated as a cause).
        error: std::io::Error,
    },
    /// The file's content is wrong.
    #[error("{}: {at}{message}", file.display())]
    Input {
        /// The file.
        file: PathBuf,
        /// Row, line and column.
        at: Location,
        /// What is wrong.
        message: String,
    },
    /// Two files that must match do not (e.g. unequal row counts for a paired test).
    #[error("{} and {}: {message}", first.display(), second.display())]
    Mismatch {
        /// The first file.
        first: PathBuf,
        /// The second file.
        second: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A statistical test could not be run on valid data (e.g. all differences zero).
    #[error("{0}")]
    Test(String),
}

impl EvalError {
    /// An error in `file` at `at`.
    pub fn input(file: impl Into<PathBuf>, at: Location, message: impl Into<String>) -> Self {
        EvalError::Input {
            file: file.into(),
            at,
            message: message.into(),
        }
    }
}
