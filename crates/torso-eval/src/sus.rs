//! System Usability Scale scoring (SPEC §5): ten items answered 1 to 5; odd items contribute
//! `x - 1`, even items `5 - x`; the sum times 2.5 gives 0 to 100.

use crate::csvio::Table;
use crate::error::EvalError;
use crate::stats;
use serde::Serialize;
use std::path::Path;

/// The SUS score of ten answers, each 1..=5 (`None` if any is out of range).
pub fn score(answers: &[u8; 10]) -> Option<f64> {
    let mut sum = 0u32;
    for (i, &a) in answers.iter().enumerate() {
        if !(1..=5).contains(&a) {
            return None;
        }
        // Item i + 1: odd items are positively worded.
        sum += if i % 2 == 0 { a - 1 } else { 5 - a } as u32;
    }
    Some(sum as f64 * 2.5)
}

/// One questionnaire.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SusRow {
    /// Participant id.
    pub participant: String,
    /// Interface, when the file has an `interface` column.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interface: Option<String>,
    /// Task, when the file has a `task` column.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub task: Option<String>,
    /// SUS score 0..=100.
    pub score: f64,
}

/// The scores of one interface and task.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SusGroup {
    /// Interface (`None` when the file has no `interface` column).
    pub interface: Option<String>,
    /// Task (`None` when the file has no `task` column).
    pub task: Option<String>,
    /// Questionnaires in the group.
    pub n: usize,
    /// Mean score.
    pub mean: f64,
    /// Sample standard deviation (`None` for one questionnaire).
    pub sd: Option<f64>,
}

impl SusGroup {
    /// `interface / task`, the parts the file has, or `all` when it has neither.
    pub fn label(&self) -> String {
        let parts: Vec<&str> = [&self.interface, &self.task]
            .into_iter()
            .flatten()
            .map(String::as_str)
            .collect();
        if parts.is_empty() {
            "all".to_string()
        } else {
            parts.join(" / ")
        }
    }
}

/// Scores and their summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SusSummary {
    /// One score per row.
    pub scores: Vec<SusRow>,
    /// Mean and SD per interface and task (in order of first appearance); one group of all
    /// scores when the file has neither column.
    pub groups: Vec<SusGroup>,
    /// Mean score over all rows, only when they form one group (`None` when the file mixes
    /// interfaces or tasks, whose scores must not be averaged together).
    pub mean: Option<f64>,
    /// Sample standard deviation over all rows, under the same condition (`None` also for
    /// one questionnaire).
    pub sd: Option<f64>,
}

/// Reads and scores a SUS file: columns `participant,q1..q10` (answers 1..5; `Q1`.. too),
/// optional `interface` and `task`; one questionnaire per row.
pub fn load(path: &Path) -> Result<Vec<SusRow>, EvalError> {
    let t = Table::read(path)?;
    let p = t.column("participant")?;
    let mut q = [0usize; 10];
    for (k, c) in q.iter_mut().enumerate() {
        *c = t.question_column(k + 1)?;
    }
    let iface = t
        .has("interface")
        .then(|| t.column("interface"))
        .transpose()?;
    let task = t.has("task").then(|| t.column("task")).transpose()?;
    if t.rows.is_empty() {
        return Err(t.file_error("no questionnaires (only a header)"));
    }
    let mut out = Vec::with_capacity(t.rows.len());
    for i in 0..t.rows.len() {
        let participant = t.text(i, p)?.to_string();
        let mut a = [0u8; 10];
        for k in 0..10 {
            a[k] = t.answer(i, q[k], 1, 5)?;
        }
        let interface = iface
            .map(|c| t.text(i, c).map(str::to_string))
            .transpose()?;
        let task = task.map(|c| t.text(i, c).map(str::to_string)).transpose()?;
        let score = score(&a).ok_or_else(|| t.file_error("answer out of range"))?;
        out.push(SusRow {
            participant,
            interface,
            task,
            score,
        });
    }
    Ok(out)
}

/// Mean and SD of the scores, per interface and task.
pub fn summarize(scores: Vec<SusRow>) -> SusSummary {
    let mut keys: Vec<(Option<String>, Option<String>)> = Vec::new();
    for s in &scores {
        let k = (s.interface.clone(), s.task.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let groups: Vec<SusGroup> = keys
        .into_iter()
        .map(|(interface, task)| {
            let v: Vec<f64> = scores
                .iter()
                .filter(|s| s.interface == interface && s.task == task)
                .map(|s| s.score)
                .collect();
            SusGroup {
                interface,
                task,
                n: v.len(),
                mean: stats::mean(&v),
                sd: stats::sd(&v),
            }
        })
        .collect();
    let (mean, sd) = match groups.as_slice() {
        [one] => (Some(one.mean), one.sd),
        _ => (None, None),
    };
    SusSummary {
        scores,
        groups,
        mean,
        sd,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_scores() {
        assert_eq!(score(&[3; 10]), Some(50.0));
        assert_eq!(score(&[5, 1, 5, 1, 5, 1, 5, 1, 5, 1]), Some(100.0));
        assert_eq!(score(&[1, 5, 1, 5, 1, 5, 1, 5, 1, 5]), Some(0.0));
        // Odd items 4 (3 each x5 = 15), even items 2 (3 each x5 = 15): 30 * 2.5.
        assert_eq!(score(&[4, 2, 4, 2, 4, 2, 4, 2, 4, 2]), Some(75.0));
        assert_eq!(score(&[0, 3, 3, 3, 3, 3, 3, 3, 3, 3]), None);
        assert_eq!(score(&[3, 3, 3, 3, 3, 3, 3, 3, 3, 6]), None);
    }

    fn row(p: &str, i: Option<&str>, t: Option<&str>, score: f64) -> SusRow {
        SusRow {
            participant: p.into(),
            interface: i.map(Into::into),
            task: t.map(Into::into),
            score,
        }
    }

    #[test]
    fn interfaces_and_tasks_are_summarised_apart() {
        let s = summarize(vec![
            row("P1", Some("torso"), Some("path"), 50.0),
            row("P1", Some("joystick"), Some("path"), 90.0),
            row("P2", Some("torso"), Some("path"), 60.0),
            row("P2", Some("joystick"), Some("path"), 80.0),
            row("P1", Some("torso"), Some("transfer"), 70.0),
        ]);
        let g: Vec<(String, usize, f64)> =
            s.groups.iter().map(|g| (g.label(), g.n, g.mean)).collect();
        assert_eq!(
            g,
            vec![
                ("torso / path".into(), 2, 55.0),
                ("joystick / path".into(), 2, 85.0),
                ("torso / transfer".into(), 1, 70.0)
            ]
        );
        assert_eq!(s.groups[2].sd, None);
        // Mixed groups have no overall mean: averaging them says nothing.
        assert_eq!((s.mean, s.sd), (None, None));
        // One group without interface or task: "all", with the overall mean.
        let s = summarize(vec![
            row("P1", None, None, 50.0),
            row("P2", None, None, 70.0),
        ]);
        assert_eq!(s.groups.len(), 1);
        assert_eq!(s.groups[0].label(), "all");
        assert_eq!(s.mean, Some(60.0));
    }

    #[test]
    fn out_of_range_answer_names_row_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("sus.csv");
        std::fs::write(
            &f,
            "participant,q1,q2,q3,q4,q5,q6,q7,q8,q9,q10\nP1,3,3,3,3,3,3,3,3,3,3\nP2,3,3,3,3,3,3,6,3,3,3\n",
        )
        .unwrap();
        let e = load(&f).unwrap_err().to_string();
        assert!(e.ends_with("sus.csv: row 2 (line 3), column `q7`: expected an answer 1 to 5 (a whole number), found `6`"), "{e}");
    }
}
