//! A whole study: per task and metric, the values of the two interfaces paired by participant,
//! their summaries and a Wilcoxon signed-rank test.
//!
//! Input: a long-format metrics table `participant,interface,task,metric,value` (one value per
//! row), and optionally SUS questionnaires (`participant,interface,task,q1..q10`), which become
//! the metric `SUS` of their task. Each task must compare exactly two interfaces; the first
//! interface to appear (metrics file first, then SUS) is `x`, the other `y`, so `d = x - y`. Each
//! participant needs exactly one value per interface, task and metric.

use crate::csvio::Table;
use crate::error::EvalError;
use crate::stats::{self, BoxStats};
use crate::sus::SusRow;
use crate::wilcoxon::{self, Options, WilcoxonResult};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One value of the metrics table, with where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricRow {
    /// Participant id.
    pub participant: String,
    /// Interface.
    pub interface: String,
    /// Task.
    pub task: String,
    /// Metric name.
    pub metric: String,
    /// The value.
    pub value: f64,
    /// Source file.
    pub file: PathBuf,
    /// 0-based data row in that file.
    pub row: usize,
    /// Line number in that file.
    pub line: u64,
}

/// Reads a long-format metrics table.
pub fn load_metrics(path: &Path) -> Result<Vec<MetricRow>, EvalError> {
    let t = Table::read(path)?;
    let cols = [
        t.column("participant")?,
        t.column("interface")?,
        t.column("task")?,
        t.column("metric")?,
    ];
    let v = t.column("value")?;
    if t.rows.is_empty() {
        return Err(t.file_error("no values (only a header)"));
    }
    (0..t.rows.len())
        .map(|i| {
            Ok(MetricRow {
                participant: t.text(i, cols[0])?.to_string(),
                interface: t.text(i, cols[1])?.to_string(),
                task: t.text(i, cols[2])?.to_string(),
                metric: t.text(i, cols[3])?.to_string(),
                value: t.number(i, v)?,
                file: path.to_path_buf(),
                row: i,
                line: t.lines[i],
            })
        })
        .collect()
}

/// SUS scores as metric rows (metric `SUS`). Rows need `interface` and `task`.
pub fn sus_rows(path: &Path, scores: &[SusRow]) -> Result<Vec<MetricRow>, EvalError> {
    let t = Table::read(path)?;
    t.column("interface")?;
    t.column("task")?;
    Ok(scores
        .iter()
        .enumerate()
        .map(|(i, s)| MetricRow {
            participant: s.participant.clone(),
            interface: s.interface.clone().unwrap_or_default(),
            task: s.task.clone().unwrap_or_default(),
            metric: "SUS".to_string(),
            value: s.score,
            file: path.to_path_buf(),
            row: i,
            line: t.lines.get(i).copied().unwrap_or(0),
        })
        .collect())
}

/// Summary of one interface's values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Interface.
    pub interface: String,
    /// Values, in participant order.
    pub values: Vec<f64>,
    /// Mean.
    pub mean: f64,
    /// Sample SD.
    pub sd: Option<f64>,
    /// Box-plot numbers.
    pub boxplot: BoxStats,
}

/// One task × metric comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    /// Task.
    pub task: String,
    /// Metric.
    pub metric: String,
    /// Participants, in order of first appearance.
    pub participants: Vec<String>,
    /// `x` then `y`.
    pub groups: [Summary; 2],
    /// The test, or `None` when it is undefined (see `note`).
    pub test: Option<WilcoxonResult>,
    /// Why there is no test.
    pub note: Option<String>,
}

/// The study: all comparisons, tasks in order of first appearance, metrics likewise.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Study {
    /// Comparisons.
    pub comparisons: Vec<Comparison>,
}

fn row_error(r: &MetricRow, column: &str, message: String) -> EvalError {
    EvalError::input(
        &r.file,
        crate::error::Location {
            row: Some(r.row + 1),
            line: Some(r.line),
            column: Some(column.to_string()),
        },
        message,
    )
}

fn first_seen<'a>(items: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in items {
        if !out.iter().any(|o| o == s) {
            out.push(s.to_string());
        }
    }
    out
}

/// Pairs the values and runs the tests.
pub fn build(rows: &[MetricRow], opts: Options) -> Result<Study, EvalError> {
    if rows.is_empty() {
        return Err(EvalError::Test("no metric values to compare".into()));
    }
    let interfaces = first_seen(rows.iter().map(|r| r.interface.as_str()));
    if let Some(r) = rows
        .iter()
        .find(|r| interfaces.len() > 2 && r.interface == interfaces[2])
    {
        return Err(row_error(
            r,
            "interface",
            format!(
                "a third interface `{}` (already `{}` and `{}`): the study compares two",
                r.interface, interfaces[0], interfaces[1]
            ),
        ));
    }
    if interfaces.len() < 2 {
        let r = &rows[0];
        return Err(row_error(
            r,
            "interface",
            format!(
                "only one interface (`{}`): the study compares two",
                r.interface
            ),
        ));
    }
    let tasks = first_seen(rows.iter().map(|r| r.task.as_str()));
    let mut comparisons = Vec::new();
    for task in &tasks {
        let in_task: Vec<&MetricRow> = rows.iter().filter(|r| &r.task == task).collect();
        let metrics = first_seen(in_task.iter().map(|r| r.metric.as_str()));
        for metric in &metrics {
            let sel: Vec<&MetricRow> = in_task
                .iter()
                .copied()
                .filter(|r| &r.metric == metric)
                .collect();
            let participants = first_seen(sel.iter().map(|r| r.participant.as_str()));
            let mut vals = [Vec::new(), Vec::new()];
            for who in &participants {
                let mut pair: [Option<&MetricRow>; 2] = [None, None];
                for r in sel.iter().filter(|r| &r.participant == who) {
                    let k = usize::from(r.interface != interfaces[0]);
                    if let Some(prev) = pair[k] {
                        return Err(row_error(
                            r,
                            "participant",
                            format!(
                                "second value for `{who}`, `{}`, task `{task}`, metric `{metric}` (first in row {} of {})",
                                r.interface,
                                prev.row + 1,
                                prev.file.display()
                            ),
                        ));
                    }
                    pair[k] = Some(r);
                }
                match pair {
                    [Some(a), Some(b)] => {
                        vals[0].push(a.value);
                        vals[1].push(b.value);
                    }
                    [Some(r), None] | [None, Some(r)] => {
                        let missing = if pair[0].is_none() {
                            &interfaces[0]
                        } else {
                            &interfaces[1]
                        };
                        return Err(row_error(
                            r,
                            "interface",
                            format!(
                                "`{who}` has no `{missing}` value for task `{task}`, metric `{metric}`: values are paired by participant"
                            ),
                        ));
                    }
                    [None, None] => {}
                }
            }
            let (test, note) = match wilcoxon::wilcoxon_paired(&vals[0], &vals[1], opts) {
                Ok(t) => (Some(t), None),
                Err(e) => (None, Some(e.to_string())),
            };
            let summary = |k: usize| Summary {
                interface: interfaces[k].clone(),
                mean: stats::mean(&vals[k]),
                sd: stats::sd(&vals[k]),
                boxplot: BoxStats::of(&vals[k]),
                values: vals[k].clone(),
            };
            comparisons.push(Comparison {
                task: task.clone(),
                metric: metric.clone(),
                participants,
                groups: [summary(0), summary(1)],
                test,
                note,
            });
        }
    }
    Ok(Study { comparisons })
}

/// Axis label (with unit) for the metric names torso's tools produce; other names verbatim.
pub fn metric_label(metric: &str) -> String {
    match metric {
        "CT" => "CT: completion time (s)".into(),
        "A_e" => "A_e: mean cross error (m)".into(),
        "A_e_max" => "max cross error (m)".into(),
        "A_a_paper" => "A_a as printed (m/s³ + rad/s³, rate-dependent)".into(),
        "A_a_mean" => "A_a mean (m/s² + rad/s²)/2".into(),
        "SUS" => "SUS score (0–100)".into(),
        "stop_overshoot" => "stop overshoot past the line (m)".into(),
        "unintended_motion" => "unintended motion while standing (m)".into(),
        "T_transfer" => "transfer task time (s)".into(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(p: &str, i: &str, t: &str, m: &str, v: f64, n: usize) -> MetricRow {
        MetricRow {
            participant: p.into(),
            interface: i.into(),
            task: t.into(),
            metric: m.into(),
            value: v,
            file: "m.csv".into(),
            row: n,
            line: n as u64 + 2,
        }
    }

    #[test]
    fn pairs_by_participant_whatever_the_row_order() {
        let rows = vec![
            row("P1", "torso", "path", "CT", 10.0, 0),
            row("P2", "joystick", "path", "CT", 8.0, 1),
            row("P1", "joystick", "path", "CT", 9.0, 2),
            row("P2", "torso", "path", "CT", 12.0, 3),
        ];
        let s = build(&rows, Options::default()).unwrap();
        let c = &s.comparisons[0];
        assert_eq!(c.participants, vec!["P1", "P2"]);
        assert_eq!(c.groups[0].interface, "torso");
        assert_eq!(c.groups[0].values, vec![10.0, 12.0]);
        assert_eq!(c.groups[1].values, vec![9.0, 8.0]);
        let t = c.test.unwrap();
        assert_eq!((t.r_plus, t.r_minus), (3.0, 0.0));
    }

    #[test]
    fn unpaired_and_duplicate_values_name_the_row() {
        let rows = vec![
            row("P1", "torso", "path", "CT", 10.0, 0),
            row("P1", "joystick", "path", "CT", 9.0, 1),
            row("P2", "torso", "path", "CT", 12.0, 2),
        ];
        let e = build(&rows, Options::default()).unwrap_err().to_string();
        assert!(
            e.starts_with("m.csv: row 3 (line 4), column `interface`"),
            "{e}"
        );
        assert!(e.contains("no `joystick` value"), "{e}");
        let mut dup = rows.clone();
        dup[2] = row("P1", "torso", "path", "CT", 12.0, 2);
        let e = build(&dup, Options::default()).unwrap_err().to_string();
        assert!(e.contains("row 3") && e.contains("second value"), "{e}");
        let mut three = rows;
        three[2] = row("P2", "hand", "path", "CT", 1.0, 2);
        assert!(
            build(&three, Options::default())
                .unwrap_err()
                .to_string()
                .contains("third")
        );
    }

    #[test]
    fn all_zero_differences_give_a_note_not_an_error() {
        let rows = vec![
            row("P1", "a", "t", "m", 1.0, 0),
            row("P1", "b", "t", "m", 1.0, 1),
        ];
        let s = build(&rows, Options::default()).unwrap();
        assert!(s.comparisons[0].test.is_none());
        assert!(s.comparisons[0].note.as_deref().unwrap().contains("zero"));
    }
}
