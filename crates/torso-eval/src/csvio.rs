//! Reading the study's CSV files: a header row naming the columns, then one record per row.
//! Cells are trimmed; lines starting with `#` are comments; column order does not matter and
//! extra columns are ignored. Every problem names the file, the data row (1-based, with its line
//! number) and the column.

use crate::error::{DataError, EvalError, Location};
use std::path::{Path, PathBuf};

/// A CSV file read into memory.
#[derive(Debug, Clone)]
pub struct Table {
    /// The file it came from (used in error messages).
    pub file: PathBuf,
    /// Column names from the header.
    pub headers: Vec<String>,
    /// Data rows (cells as text).
    pub rows: Vec<Vec<String>>,
    /// The line number of each data row.
    pub lines: Vec<u64>,
}

impl Table {
    /// Reads `path`.
    pub fn read(path: &Path) -> Result<Table, EvalError> {
        let text = std::fs::read(path).map_err(|error| EvalError::Io {
            file: path.to_path_buf(),
            error,
        })?;
        Table::parse(path, &text)
    }

    /// Parses CSV `bytes`, attributing errors to `file`.
    pub fn parse(file: &Path, bytes: &[u8]) -> Result<Table, EvalError> {
        // Spreadsheet exports often start with a UTF-8 byte-order mark.
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .has_headers(true)
            .flexible(true)
            .from_reader(bytes);
        let csv_err = |e: csv::Error| {
            let line = e.position().map(|p| p.line());
            let message = match e.kind() {
                csv::ErrorKind::Utf8 { .. } => "invalid UTF-8".to_string(),
                _ => e.to_string(),
            };
            EvalError::input(
                file,
                Location {
                    line,
                    ..Location::default()
                },
                match line {
                    Some(l) => format!("line {l}: {message}"),
                    None => message,
                },
            )
        };
        let headers: Vec<String> = reader
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(str::to_string)
            .collect();
        if headers.iter().all(|h| h.is_empty()) {
            return Err(EvalError::input(
                file,
                Location::default(),
                "the file is empty: expected a header row naming the columns",
            ));
        }
        let mut rows = Vec::new();
        let mut lines = Vec::new();
        for record in reader.records() {
            let record = record.map_err(csv_err)?;
            let line = record.position().map_or(0, |p| record_line(bytes, p));
            if record.len() != headers.len() {
                return Err(EvalError::input(
                    file,
                    Location::default(),
                    format!(
                        "row {} (line {line}) has {}, the header has {}",
                        rows.len() + 1,
                        cells(record.len()),
                        headers.len()
                    ),
                ));
            }
            lines.push(line);
            rows.push(record.iter().map(str::to_string).collect());
        }
        Ok(Table {
            file: file.to_path_buf(),
            headers,
            rows,
            lines,
        })
    }

    /// The location of data row `index` (0-based) and `column`.
    pub fn at(&self, index: usize, column: Option<&str>) -> Location {
        Location {
            row: Some(index + 1),
            line: self.lines.get(index).copied(),
            column: column.map(str::to_string),
        }
    }

    /// An error at data row `index` (0-based), `column`.
    pub fn error(&self, index: usize, column: &str, message: impl Into<String>) -> EvalError {
        EvalError::input(&self.file, self.at(index, Some(column)), message)
    }

    /// An error about the whole file.
    pub fn file_error(&self, message: impl Into<String>) -> EvalError {
        EvalError::input(&self.file, Location::default(), message)
    }

    /// Attributes a [`DataError`] (sample index = data row index) to this file.
    pub fn locate(&self, e: DataError) -> EvalError {
        let at = match e.index {
            Some(i) => self.at(i, e.column.as_deref()),
            None => Location {
                column: e.column.clone(),
                ..Location::default()
            },
        };
        EvalError::input(&self.file, at, e.message)
    }

    /// Whether the header has `name`.
    pub fn has(&self, name: &str) -> bool {
        self.headers.iter().any(|h| h == name)
    }

    /// The index of column `name`, or an error listing the header.
    pub fn column(&self, name: &str) -> Result<usize, EvalError> {
        self.headers.iter().position(|h| h == name).ok_or_else(|| {
            EvalError::input(
                &self.file,
                Location {
                    row: None,
                    line: Some(1),
                    column: Some(name.to_string()),
                },
                format!(
                    "missing from the header (found: {})",
                    self.headers
                        .iter()
                        .map(|h| format!("`{h}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })
    }

    /// The text cell at data row `index`, column index `col`.
    pub fn cell(&self, index: usize, col: usize) -> &str {
        self.rows[index].get(col).map_or("", String::as_str)
    }

    /// A non-empty text cell.
    pub fn text(&self, index: usize, col: usize) -> Result<&str, EvalError> {
        let s = self.cell(index, col);
        if s.is_empty() {
            return Err(self.error(index, &self.headers[col], "empty cell"));
        }
        Ok(s)
    }

    /// A finite number.
    pub fn number(&self, index: usize, col: usize) -> Result<f64, EvalError> {
        let s = self.cell(index, col);
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.error(
                index,
                &self.headers[col],
                format!("expected a finite number, found `{s}`"),
            )),
        }
    }

    /// A whole column of finite numbers.
    pub fn numbers(&self, name: &str) -> Result<Vec<f64>, EvalError> {
        let col = self.column(name)?;
        (0..self.rows.len()).map(|i| self.number(i, col)).collect()
    }

    /// Several numeric columns, row by row.
    pub fn number_rows<const N: usize>(
        &self,
        names: [&str; N],
    ) -> Result<Vec<[f64; N]>, EvalError> {
        let mut cols = [0usize; N];
        for (k, n) in names.iter().enumerate() {
            cols[k] = self.column(n)?;
        }
        (0..self.rows.len())
            .map(|i| {
                let mut row = [0.0; N];
                for k in 0..N {
                    row[k] = self.number(i, cols[k])?;
                }
                Ok(row)
            })
            .collect()
    }

    /// An integer answer in `lo..=hi` (e.g. a Likert item 1..5).
    pub fn answer(&self, index: usize, col: usize, lo: u8, hi: u8) -> Result<u8, EvalError> {
        let s = self.cell(index, col);
        match s.parse::<u8>() {
            Ok(v) if (lo..=hi).contains(&v) => Ok(v),
            _ => Err(self.error(
                index,
                &self.headers[col],
                format!("expected an answer {lo} to {hi} (a whole number), found `{s}`"),
            )),
        }
    }

    /// The columns `q1`, `q2`, ... in the header (`Q1`, `Q2`, ... too: the letter's case does
    /// not matter): their indices in question order. Errors when there are none, when the
    /// numbering has a gap, or when a question appears twice (`q2` and `Q2`).
    pub fn question_columns(&self) -> Result<Vec<usize>, EvalError> {
        let mut found: Vec<(usize, usize)> = self
            .headers
            .iter()
            .enumerate()
            .filter_map(|(i, h)| question_number(h).map(|k| (k, i)))
            .collect();
        found.sort();
        if let Some(w) = found.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(self.twice(w[0].1, w[1].1));
        }
        if found.is_empty() {
            return Err(self.missing_question(1));
        }
        for (expected, (k, _)) in (1..).zip(&found) {
            if *k != expected {
                return Err(self.missing_question(expected));
            }
        }
        Ok(found.into_iter().map(|(_, i)| i).collect())
    }

    /// The column of question `k`: `qk` or `Qk`.
    pub fn question_column(&self, k: usize) -> Result<usize, EvalError> {
        let cols: Vec<usize> = (0..self.headers.len())
            .filter(|&i| question_number(&self.headers[i]) == Some(k))
            .collect();
        match cols[..] {
            [i] => Ok(i),
            [i, j, ..] => Err(self.twice(i, j)),
            [] => Err(self.missing_question(k)),
        }
    }

    fn twice(&self, i: usize, j: usize) -> EvalError {
        self.file_error(format!(
            "columns `{}` and `{}` are the same question (the letter's case does not matter): keep one",
            self.headers[i], self.headers[j]
        ))
    }

    fn missing_question(&self, k: usize) -> EvalError {
        let name = format!("q{k}");
        self.column(&name)
            .err()
            .unwrap_or_else(|| self.file_error(format!("no column `{name}`")))
    }
}

/// The line a record starts on. The csv reader gives the position where it began looking for
/// the record, before the blank and comment lines it skipped: count those too.
pub fn record_line(bytes: &[u8], pos: &csv::Position) -> u64 {
    let mut line = pos.line();
    let mut at = usize::try_from(pos.byte()).unwrap_or(usize::MAX);
    while let Some(rest) = bytes.get(at..) {
        let Some(end) = rest.iter().position(|&b| b == b'\n') else {
            break;
        };
        let text = &rest[..end];
        let text = text.strip_suffix(b"\r").unwrap_or(text);
        if !(text.is_empty() || text.starts_with(b"#")) {
            break;
        }
        at += end + 1;
        line += 1;
    }
    line
}

/// `n` cells, in words: "1 cell", "3 cells".
fn cells(n: usize) -> String {
    if n == 1 {
        "1 cell".into()
    } else {
        format!("{n} cells")
    }
}

/// The number of a question column `q7` or `Q7`, if `header` is one.
fn question_number(header: &str) -> Option<usize> {
    let digits = header.strip_prefix(['q', 'Q'])?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(s: &str) -> Result<Table, EvalError> {
        Table::parse(Path::new("in.csv"), s.as_bytes())
    }

    #[test]
    fn non_numeric_cell_names_file_row_line_and_column() {
        let t = table("t, x\n# comment\n0, 1\n1, abc\n").unwrap();
        let e = t.numbers("x").unwrap_err().to_string();
        assert_eq!(
            e,
            "in.csv: row 2 (line 4), column `x`: expected a finite number, found `abc`"
        );
    }

    #[test]
    fn line_numbers_count_skipped_comment_and_blank_lines() {
        let t = table("t,x\n# one\n\n# two\n0,abc\n\r\n1,2\n").unwrap();
        assert_eq!(t.lines, vec![5, 7]);
        let e = t.numbers("x").unwrap_err().to_string();
        assert!(e.starts_with("in.csv: row 1 (line 5), column `x`"), "{e}");
    }

    #[test]
    fn missing_column_lists_the_header() {
        let t = table("t,y\n0,1\n").unwrap();
        let e = t.numbers("x").unwrap_err().to_string();
        assert!(e.starts_with("in.csv: column `x`: missing"), "{e}");
        assert!(e.contains("`t`, `y`"), "{e}");
    }

    #[test]
    fn ragged_row_and_nan_are_errors() {
        let e = table("a,b\n1,2\n3\n").unwrap_err().to_string();
        assert_eq!(e, "in.csv: row 2 (line 3) has 1 cell, the header has 2");
        let e = table("a,b\n# c\n1,2,3\n").unwrap_err().to_string();
        assert_eq!(e, "in.csv: row 1 (line 3) has 3 cells, the header has 2");
        let t = table("a\nNaN\n").unwrap();
        assert!(t.numbers("a").is_err());
    }

    #[test]
    fn an_empty_file_is_called_empty() {
        for text in ["", "\n", "\u{feff}", "# only a comment\n"] {
            let e = table(text).unwrap_err().to_string();
            assert!(e.starts_with("in.csv: the file is empty"), "{text:?}: {e}");
        }
    }

    #[test]
    fn byte_order_mark_is_ignored() {
        let t = table("\u{feff}x,y\n1,2\n").unwrap();
        assert_eq!(t.numbers("x").unwrap(), vec![1.0]);
    }

    #[test]
    fn question_columns_must_be_contiguous() {
        let t = table("participant,q1,q3\nP1,1,2\n").unwrap();
        let e = t.question_columns().unwrap_err().to_string();
        assert!(e.contains("`q2`"), "{e}");
        let t = table("q2,participant,q1\n1,P,2\n").unwrap();
        assert_eq!(t.question_columns().unwrap(), vec![2, 0]);
    }

    #[test]
    fn question_columns_ignore_the_letters_case_but_not_duplicates() {
        let t = table("participant,q1,Q2\nP1,1,2\n").unwrap();
        assert_eq!(t.question_columns().unwrap(), vec![1, 2]);
        assert_eq!(t.question_column(2).unwrap(), 2);
        let t = table("participant,q1,q2,Q2\nP1,1,2,3\n").unwrap();
        let e = t.question_columns().unwrap_err().to_string();
        assert!(
            e.contains("columns `q2` and `Q2` are the same question"),
            "{e}"
        );
        assert!(t.question_column(2).is_err());
        // Not questions: no number, or more than digits after the letter.
        let t = table("participant,q1,q,q2b,quality\nP1,1,2,3,4\n").unwrap();
        assert_eq!(t.question_columns().unwrap(), vec![1]);
    }
}
