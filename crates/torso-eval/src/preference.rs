//! The experiment-specific questionnaire (SPEC §5): per question and participant, the
//! interface scored higher gets one point; a tie gives both interfaces one point.
//!
//! "Higher" is taken literally, also for the paper's negatively worded questions 4
//! (uncomfortable) and 5 (demanding): there a point means the participant agreed *more* with
//! the negative statement. Readers of the report must flip those two themselves.
//!
//! File: columns `participant,interface,q1..qK` (answers 1..5, any number of questions; `Q1`,
//! `Q2`, ... count too: the letter's case does not matter, a question given twice is an error),
//! an optional `task` column; one row per participant, interface (and task). Each participant
//! must answer for exactly the two interfaces of their task.

use crate::csvio::Table;
use crate::error::EvalError;
use serde::Serialize;
use std::path::Path;

/// One interface's points for a question.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Points {
    /// Interface name.
    pub interface: String,
    /// Participants who scored it higher or equal.
    pub count: usize,
}

/// Counts for one question.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct QuestionCount {
    /// Column name (`q1`, ...).
    pub question: String,
    /// Points per interface, in the task's interface order.
    pub counts: Vec<Points>,
    /// How many participants gave both the same score (each tie is counted for both).
    pub ties: usize,
}

/// Counts for one task.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TaskPreference {
    /// Task name (empty when the file has no `task` column).
    pub task: String,
    /// The two interfaces, in order of first appearance.
    pub interfaces: Vec<String>,
    /// Participants counted.
    pub participants: usize,
    /// One entry per question.
    pub questions: Vec<QuestionCount>,
}

struct Answer {
    row: usize,
    participant: String,
    interface: String,
    task: String,
    answers: Vec<u8>,
}

/// Reads a preference file and counts points per task and question.
pub fn load(path: &Path) -> Result<Vec<TaskPreference>, EvalError> {
    let t = Table::read(path)?;
    let p = t.column("participant")?;
    let ic = t.column("interface")?;
    let tc = t.has("task").then(|| t.column("task")).transpose()?;
    let qs = t.question_columns()?;
    if t.rows.is_empty() {
        return Err(t.file_error("no answers (only a header)"));
    }
    let mut rows = Vec::new();
    for i in 0..t.rows.len() {
        let answers = qs
            .iter()
            .map(|&c| t.answer(i, c, 1, 5))
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(Answer {
            row: i,
            participant: t.text(i, p)?.to_string(),
            interface: t.text(i, ic)?.to_string(),
            task: match tc {
                Some(c) => t.text(i, c)?.to_string(),
                None => String::new(),
            },
            answers,
        });
    }
    let mut tasks: Vec<String> = Vec::new();
    for r in &rows {
        if !tasks.contains(&r.task) {
            tasks.push(r.task.clone());
        }
    }
    let mut out = Vec::new();
    for task in tasks {
        let in_task: Vec<&Answer> = rows.iter().filter(|r| r.task == task).collect();
        let mut interfaces: Vec<String> = Vec::new();
        for r in &in_task {
            if !interfaces.contains(&r.interface) {
                interfaces.push(r.interface.clone());
            }
            if interfaces.len() > 2 {
                return Err(t.error(
                    r.row,
                    "interface",
                    format!(
                        "a third interface `{}` (task `{task}` already has `{}` and `{}`): the count compares two",
                        r.interface, interfaces[0], interfaces[1]
                    ),
                ));
            }
        }
        if interfaces.len() < 2 {
            return Err(t.file_error(format!(
                "task `{task}` has answers for one interface only (`{}`): the count compares two",
                interfaces[0]
            )));
        }
        let mut participants: Vec<String> = Vec::new();
        for r in &in_task {
            if !participants.contains(&r.participant) {
                participants.push(r.participant.clone());
            }
        }
        let mut counts = vec![[0usize; 2]; qs.len()];
        let mut ties = vec![0usize; qs.len()];
        for who in &participants {
            let mut pair: [Option<&Answer>; 2] = [None, None];
            for r in in_task.iter().filter(|r| &r.participant == who) {
                let k = usize::from(r.interface != interfaces[0]);
                if pair[k].is_some() {
                    return Err(t.error(
                        r.row,
                        "participant",
                        format!(
                            "`{who}` answered twice for interface `{}`{}",
                            r.interface,
                            task_suffix(&task)
                        ),
                    ));
                }
                pair[k] = Some(r);
            }
            let (Some(a), Some(b)) = (pair[0], pair[1]) else {
                let have = pair[0].or(pair[1]).map_or(0, |r| r.row);
                let missing = if pair[0].is_none() {
                    &interfaces[0]
                } else {
                    &interfaces[1]
                };
                return Err(t.error(
                    have,
                    "interface",
                    format!(
                        "`{who}` has no answers for interface `{missing}`{}",
                        task_suffix(&task)
                    ),
                ));
            };
            for q in 0..qs.len() {
                let (x, y) = (a.answers[q], b.answers[q]);
                if x >= y {
                    counts[q][0] += 1;
                }
                if y >= x {
                    counts[q][1] += 1;
                }
                if x == y {
                    ties[q] += 1;
                }
            }
        }
        out.push(TaskPreference {
            task: task.clone(),
            participants: participants.len(),
            questions: (0..qs.len())
                .map(|q| QuestionCount {
                    question: format!("q{}", q + 1),
                    counts: (0..2)
                        .map(|k| Points {
                            interface: interfaces[k].clone(),
                            count: counts[q][k],
                        })
                        .collect(),
                    ties: ties[q],
                })
                .collect(),
            interfaces,
        });
    }
    Ok(out)
}

fn task_suffix(task: &str) -> String {
    if task.is_empty() {
        String::new()
    } else {
        format!(" in task `{task}`")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(text: &str) -> Result<Vec<TaskPreference>, EvalError> {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("pref.csv");
        std::fs::write(&f, text).unwrap();
        load(&f)
    }

    #[test]
    fn higher_gets_one_and_ties_give_both() {
        let r = run("participant,interface,q1,q2\n\
                     P1,torso,5,2\nP1,joystick,3,2\n\
                     P2,joystick,4,1\nP2,torso,2,5\n\
                     P3,torso,3,3\nP3,joystick,3,4\n")
        .unwrap();
        assert_eq!(r.len(), 1);
        let t = &r[0];
        assert_eq!(t.interfaces, vec!["torso", "joystick"]);
        assert_eq!(t.participants, 3);
        let c = |q: usize| {
            (
                t.questions[q].counts[0].count,
                t.questions[q].counts[1].count,
                t.questions[q].ties,
            )
        };
        // q1: P1 torso, P2 joystick, P3 tie -> torso 2, joystick 2, 1 tie.
        assert_eq!(c(0), (2, 2, 1));
        // q2: P1 tie, P2 torso, P3 joystick -> 2, 2, 1; literal reading.
        assert_eq!(c(1), (2, 2, 1));
    }

    #[test]
    fn tasks_are_counted_separately_and_gaps_are_errors() {
        let r = run("participant,interface,task,q1\nP1,a,t1,5\nP1,b,t1,4\nP1,a,t2,1\nP1,b,t2,4\n")
            .unwrap();
        assert_eq!(r[0].questions[0].counts[0].count, 1);
        assert_eq!(r[1].questions[0].counts[1].count, 1);
        assert_eq!(r[1].questions[0].counts[0].count, 0);
        let e = run("participant,interface,q1\nP1,a,5\nP1,b,4\nP2,a,3\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("row 3 (line 4)") && e.contains("no answers for interface `b`"),
            "{e}"
        );
        let e = run("participant,interface,q1\nP1,a,5\nP1,b,x\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 2 (line 3), column `q1`"), "{e}");
    }
}
