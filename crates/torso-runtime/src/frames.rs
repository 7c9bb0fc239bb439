//! The recorded-frame CSV format that `torso replay` reads, one control step per row.
//!
//! Columns (any order, all required, no others): `t` (s), `fsr1..fsrN` (divider volts),
//! `bar_qw,bar_qx,bar_qy,bar_qz`, `base_qw,base_qx,base_qy,base_qz`, `button`, `estop`,
//! `reset` (levels 0/1). An empty group (all of a source's cells empty) means that source has
//! no new sample in that row, so staleness is recorded and replayed; a partly empty group is an
//! error. An empty level cell keeps the previous level (0 at the start). Numbers may be `NaN` or
//! `inf` (recorded sensor faults); `t` must be present in every row. Every error names the file,
//! the row and the column.

use csv::StringRecord;
use std::path::{Path, PathBuf};
use torso_core::Channels;
use torso_core::bend::Quat;
use torso_core::controller::{CalibrationKind, Inputs, RemoteLink};

/// One row of a recorded stream.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// The row's timestamp (s).
    pub t: f64,
    /// A new FSR sample (volts), or `None`.
    pub fsr: Option<Channels>,
    /// A new bar IMU orientation, or `None`.
    pub bar: Option<Quat>,
    /// A new base IMU orientation, or `None`.
    pub base: Option<Quat>,
    /// Button level.
    pub button: bool,
    /// E-stop level.
    pub estop: bool,
    /// Reset level.
    pub reset: bool,
    /// The remote e-stop link's heartbeat state (not a CSV column: `unused` in recordings).
    pub remote_link: RemoteLink,
    /// A calibration requested from the display this step (not a CSV column).
    pub calibrate: Option<CalibrationKind>,
}

impl Frame {
    /// The controller inputs this row carries.
    pub fn inputs(&self) -> Inputs<'_> {
        Inputs {
            fsr_volts: self.fsr.as_deref(),
            bar: self.bar,
            base: self.base,
            button: self.button,
            estop: self.estop,
            reset: self.reset,
            remote_link: self.remote_link,
            calibrate: self.calibrate,
            scan: None,
        }
    }
}

/// The frame CSV's text for `frames` with `n_fsr` FSR channels: the header, then a row per
/// frame; a source without a sample that step gets empty cells, levels are `0`/`1`, numbers
/// are written exactly (`NaN`, `inf` as such), so [`FrameReader`] reads back the same inputs.
/// `remote_link` and `calibrate` are not columns and are not written.
pub fn to_csv(frames: &[Frame], n_fsr: usize) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("t");
    for i in 1..=n_fsr {
        let _ = write!(s, ",fsr{i}");
    }
    s.push_str(",bar_qw,bar_qx,bar_qy,bar_qz,base_qw,base_qx,base_qy,base_qz,button,estop,reset\n");
    let q = |s: &mut String, q: Option<Quat>| match q {
        Some(q) => {
            let _ = write!(s, ",{},{},{},{}", q.w, q.x, q.y, q.z);
        }
        None => s.push_str(",,,,"),
    };
    for f in frames {
        let _ = write!(s, "{}", f.t);
        match &f.fsr {
            Some(v) => {
                for x in v.iter() {
                    let _ = write!(s, ",{x}");
                }
            }
            None => {
                for _ in 0..n_fsr {
                    s.push(',');
                }
            }
        }
        q(&mut s, f.bar);
        q(&mut s, f.base);
        let _ = writeln!(
            s,
            ",{},{},{}",
            u8::from(f.button),
            u8::from(f.estop),
            u8::from(f.reset)
        );
    }
    s
}

/// A malformed frame file.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// The file could not be opened or read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The file is empty: not even a header row.
    #[error(
        "{path}: the file is empty: expected a header row (t, fsr1..fsr{n_fsr}, bar_qw..bar_qz, base_qw..base_qz, button, estop, reset), then one frame per row"
    )]
    Empty {
        /// The file.
        path: PathBuf,
        /// The number of FSR columns expected.
        n_fsr: usize,
    },
    /// The header is there, but no frame follows it.
    #[error("{path}: no frames after the header")]
    NoFrames {
        /// The file.
        path: PathBuf,
    },
    /// A row has more or fewer cells than the header has columns.
    #[error("{path}: row {row} (line {line}) has {}, the header has {header}", cell_count(*.cells))]
    Width {
        /// The file.
        path: PathBuf,
        /// Data row, 1-based.
        row: u64,
        /// Line in the file, 1-based.
        line: u64,
        /// Cells in the row.
        cells: usize,
        /// Columns in the header.
        header: usize,
    },
    /// The header lacks a column, has an unknown or repeated one.
    #[error("{path}: header: {message}")]
    Header {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A cell is malformed.
    #[error("{path}: row {row} (line {line}), column `{column}`: {message}")]
    Cell {
        /// The file.
        path: PathBuf,
        /// Data row, 1-based.
        row: u64,
        /// Line in the file, 1-based.
        line: u64,
        /// The column.
        column: String,
        /// What was expected and found.
        message: String,
    },
}

/// `n` cells, in words: "1 cell", "3 cells".
fn cell_count(n: usize) -> String {
    if n == 1 {
        "1 cell".into()
    } else {
        format!("{n} cells")
    }
}

const QUAT: [&str; 4] = ["qw", "qx", "qy", "qz"];

/// Column indices of a frame file.
#[derive(Debug, Clone)]
struct Columns {
    t: usize,
    fsr: Vec<usize>,
    bar: [usize; 4],
    base: [usize; 4],
    button: usize,
    estop: usize,
    reset: usize,
}

/// Reads frames from CSV text.
pub struct FrameReader<R: std::io::Read> {
    path: PathBuf,
    rows: csv::StringRecordsIntoIter<R>,
    cols: Columns,
    names: Vec<String>,
    row: u64,
    levels: [bool; 3],
}

impl FrameReader<std::fs::File> {
    /// Opens a frame file for `n_fsr` sensors.
    pub fn open(path: &Path, n_fsr: usize) -> Result<Self, FrameError> {
        let f = std::fs::File::open(path).map_err(|e| FrameError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Self::new(f, path, n_fsr)
    }
}

impl<R: std::io::Read> FrameReader<R> {
    /// Reads frames from `reader`; `path` is used in error messages.
    pub fn new(reader: R, path: &Path, n_fsr: usize) -> Result<Self, FrameError> {
        let path = path.to_path_buf();
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(reader);
        let header = rdr
            .headers()
            .map_err(|e| FrameError::Header {
                path: path.clone(),
                message: e.to_string(),
            })?
            .clone();
        let names: Vec<String> = header.iter().map(str::to_string).collect();
        if names.iter().all(String::is_empty) {
            return Err(FrameError::Empty { path, n_fsr });
        }
        let mut expected: Vec<String> = vec!["t".into()];
        expected.extend((1..=n_fsr).map(|i| format!("fsr{i}")));
        for dev in ["bar", "base"] {
            expected.extend(QUAT.iter().map(|q| format!("{dev}_{q}")));
        }
        expected.extend(["button", "estop", "reset"].map(String::from));
        let header_err = |message: String| FrameError::Header {
            path: path.clone(),
            message,
        };
        for (i, n) in names.iter().enumerate() {
            if !expected.contains(n) {
                return Err(header_err(format!(
                    "unknown column `{n}` (expected t, fsr1..fsr{n_fsr}, bar_qw..bar_qz, base_qw..base_qz, button, estop, reset)"
                )));
            }
            if names[..i].contains(n) {
                return Err(header_err(format!("column `{n}` appears twice")));
            }
        }
        let find = |name: &str| {
            names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| header_err(format!("missing column `{name}`")))
        };
        let quat = |dev: &str| -> Result<[usize; 4], FrameError> {
            Ok([
                find(&format!("{dev}_qw"))?,
                find(&format!("{dev}_qx"))?,
                find(&format!("{dev}_qy"))?,
                find(&format!("{dev}_qz"))?,
            ])
        };
        let cols = Columns {
            t: find("t")?,
            fsr: (1..=n_fsr)
                .map(|i| find(&format!("fsr{i}")))
                .collect::<Result<_, _>>()?,
            bar: quat("bar")?,
            base: quat("base")?,
            button: find("button")?,
            estop: find("estop")?,
            reset: find("reset")?,
        };
        Ok(FrameReader {
            path,
            rows: rdr.into_records(),
            cols,
            names,
            row: 0,
            levels: [false; 3],
        })
    }

    fn cell_err(&self, line: u64, col: usize, message: String) -> FrameError {
        FrameError::Cell {
            path: self.path.clone(),
            row: self.row,
            line,
            column: self.names.get(col).cloned().unwrap_or_default(),
            message,
        }
    }

    fn number(&self, rec: &StringRecord, line: u64, col: usize) -> Result<Option<f64>, FrameError> {
        let cell = rec.get(col).unwrap_or("");
        if cell.is_empty() {
            return Ok(None);
        }
        cell.parse::<f64>()
            .map(Some)
            .map_err(|_| self.cell_err(line, col, format!("expected a number, found `{cell}`")))
    }

    /// A group of cells that are either all empty (`None`) or all numbers.
    fn group(
        &self,
        rec: &StringRecord,
        line: u64,
        cols: &[usize],
    ) -> Result<Option<Vec<f64>>, FrameError> {
        let vals: Vec<Option<f64>> = cols
            .iter()
            .map(|&c| self.number(rec, line, c))
            .collect::<Result<_, _>>()?;
        if vals.iter().all(Option::is_none) {
            return Ok(None);
        }
        if let Some(k) = vals.iter().position(Option::is_none) {
            return Err(self.cell_err(
                line,
                cols[k],
                "expected a number: this source has values in other columns of the row, so all of its cells must be filled (or all left empty for no new sample)".into(),
            ));
        }
        Ok(Some(vals.into_iter().flatten().collect()))
    }

    fn level(
        &mut self,
        rec: &StringRecord,
        line: u64,
        col: usize,
        k: usize,
    ) -> Result<bool, FrameError> {
        match rec.get(col).unwrap_or("") {
            "" => {}
            "0" => self.levels[k] = false,
            "1" => self.levels[k] = true,
            other => {
                return Err(self.cell_err(line, col, format!("expected 0 or 1, found `{other}`")));
            }
        }
        Ok(self.levels[k])
    }

    fn parse(&mut self, rec: &StringRecord) -> Result<Frame, FrameError> {
        let line = rec.position().map_or(self.row + 1, |p| p.line());
        if rec.len() != self.names.len() {
            return Err(FrameError::Width {
                path: self.path.clone(),
                row: self.row,
                line,
                cells: rec.len(),
                header: self.names.len(),
            });
        }
        let c = self.cols.clone();
        let t = self
            .number(rec, line, c.t)?
            .ok_or_else(|| self.cell_err(line, c.t, "expected a timestamp in every row".into()))?;
        let fsr = self
            .group(rec, line, &c.fsr)?
            .map(|v| Channels::from_slice(&v).unwrap_or_default());
        let q = |v: Vec<f64>| Quat::new(v[0], v[1], v[2], v[3]);
        let bar = self.group(rec, line, &c.bar)?.map(q);
        let base = self.group(rec, line, &c.base)?.map(q);
        Ok(Frame {
            t,
            fsr,
            bar,
            base,
            button: self.level(rec, line, c.button, 0)?,
            estop: self.level(rec, line, c.estop, 1)?,
            reset: self.level(rec, line, c.reset, 2)?,
            ..Default::default()
        })
    }
}

impl<R: std::io::Read> Iterator for FrameReader<R> {
    type Item = Result<Frame, FrameError>;

    fn next(&mut self) -> Option<Self::Item> {
        let rec = self.rows.next()?;
        self.row += 1;
        Some(match rec {
            Ok(rec) => self.parse(&rec),
            Err(e) => Err(FrameError::Cell {
                path: self.path.clone(),
                row: self.row,
                line: e.position().map_or(self.row + 1, |p| p.line()),
                column: String::new(),
                message: e.to_string(),
            }),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "t,fsr1,fsr2,bar_qw,bar_qx,bar_qy,bar_qz,base_qw,base_qx,base_qy,base_qz,button,estop,reset\n";

    #[test]
    fn frames_written_read_back_the_same() {
        let q = Quat {
            w: 0.9,
            x: f64::NAN,
            y: 0.1 + 0.2,
            z: f64::INFINITY,
        };
        let frames = [
            Frame {
                t: 0.01,
                fsr: torso_core::Channels::from_slice(&[0.1, 1.0 / 3.0]).ok(),
                bar: Some(q),
                base: None,
                button: true,
                ..Frame::default()
            },
            Frame {
                t: 0.02,
                fsr: None,
                bar: None,
                base: Some(Quat::IDENTITY),
                estop: true,
                reset: true,
                ..Frame::default()
            },
        ];
        let text = to_csv(&frames, 2);
        let back: Vec<Frame> = FrameReader::new(text.as_bytes(), Path::new("f.csv"), 2)
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[0].fsr, frames[0].fsr);
        let b = back[0].bar.unwrap();
        assert!(b.x.is_nan() && b.z == f64::INFINITY && b.y == 0.1 + 0.2 && b.w == 0.9);
        assert_eq!((back[0].base, back[0].button), (None, true));
        assert_eq!((back[1].fsr.clone(), back[1].bar), (None, None));
        assert_eq!(back[1].base, Some(Quat::IDENTITY));
        assert_eq!(
            (back[1].estop, back[1].reset, back[1].t),
            (true, true, 0.02)
        );
    }

    fn read(body: &str) -> Vec<Result<Frame, FrameError>> {
        let text = format!("{HEAD}{body}");
        FrameReader::new(text.as_bytes(), Path::new("f.csv"), 2)
            .unwrap()
            .collect()
    }

    #[test]
    fn full_and_empty_groups() {
        let rows = read("0.0,1.0,2.0,1,0,0,0,1,0,0,0,0,0,0\n0.01,,,,,,,1,0,0,0,1,,\n");
        let a = rows[0].as_ref().unwrap();
        assert_eq!(a.fsr.as_deref(), Some(&[1.0, 2.0][..]));
        assert_eq!(a.bar, Some(Quat::IDENTITY));
        let b = rows[1].as_ref().unwrap();
        assert_eq!(
            (b.fsr.is_none(), b.bar.is_none(), b.base.is_some()),
            (true, true, true)
        );
        assert!(b.button && !b.estop);
    }

    #[test]
    fn nan_is_a_recorded_fault_not_a_parse_error() {
        let rows = read("0.0,1.0,2.0,NaN,0,0,0,1,0,0,0,0,0,0\n");
        assert!(rows[0].as_ref().unwrap().bar.unwrap().w.is_nan());
    }

    #[test]
    fn errors_name_row_and_column() {
        let rows = read("0.0,1.0,2.0,1,0,0,0,1,0,0,0,0,0,0\n0.01,1.0,x,1,0,0,0,1,0,0,0,0,0,0\n");
        let msg = rows[1].as_ref().unwrap_err().to_string();
        assert!(
            msg.contains("f.csv") && msg.contains("row 2") && msg.contains("`fsr2`"),
            "{msg}"
        );
        let rows = read("0.0,1.0,2.0,1,,0,0,1,0,0,0,0,0,0\n");
        let msg = rows[0].as_ref().unwrap_err().to_string();
        assert!(msg.contains("`bar_qx`"), "{msg}");
        let rows = read("0.0,1.0,2.0,1,0,0,0,1,0,0,0,2,0,0\n");
        let msg = rows[0].as_ref().unwrap_err().to_string();
        assert!(msg.contains("`button`") && msg.contains("0 or 1"), "{msg}");
        let rows = read(",1.0,2.0,1,0,0,0,1,0,0,0,0,0,0\n");
        assert!(rows[0].as_ref().unwrap_err().to_string().contains("`t`"));
        let rows = read("0.0,1.0\n");
        assert_eq!(
            rows[0].as_ref().unwrap_err().to_string(),
            "f.csv: row 1 (line 2) has 2 cells, the header has 14"
        );
        let rows = read("0.0,1.0,2.0,1,0,0,0,1,0,0,0,0,0,0,9\n");
        assert_eq!(
            rows[0].as_ref().unwrap_err().to_string(),
            "f.csv: row 1 (line 2) has 15 cells, the header has 14"
        );
    }

    #[test]
    fn an_empty_file_is_called_empty() {
        for text in ["", "\n", "\n\n", "  \n"] {
            let e = FrameReader::new(text.as_bytes(), Path::new("f.csv"), 2)
                .err()
                .unwrap();
            assert!(matches!(e, FrameError::Empty { .. }), "{text:?}: {e}");
            assert!(e.to_string().starts_with("f.csv: the file is empty"), "{e}");
        }
    }

    #[test]
    fn header_problems_are_named() {
        let bad = "t,fsr1,bar_qw,bar_qx,bar_qy,bar_qz,base_qw,base_qx,base_qy,base_qz,button,estop,reset\n";
        let e = FrameReader::new(bad.as_bytes(), Path::new("f.csv"), 2)
            .err()
            .unwrap();
        assert!(e.to_string().contains("missing column `fsr2`"), "{e}");
        let bad = HEAD.replace("reset", "reset,notes");
        let e = FrameReader::new(bad.as_bytes(), Path::new("f.csv"), 2)
            .err()
            .unwrap();
        assert!(e.to_string().contains("unknown column `notes`"), "{e}");
    }
}
